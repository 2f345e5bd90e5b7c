/* strata bench soak: random strokes with every preset, seams made and
 * removed, undo and redo, on the live pipeline; after every one the GPU
 * pyramids must equal the CPU's, and the CPU's a full rebuild, bit for bit,
 * for both reductions of both surface models. A soak, not a benchmark: it prints what it did and
 * fails at the first difference. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "args.h"
#include "bench.h"
#include "doc.h"
#include "gpu/gpu.h"
#include "progress.h"
#include "result.h"
#include "scenes.h"

static unsigned next(unsigned *s)
{
    *s = *s * 1664525u + 1013904223u;
    return *s >> 8;
}

static float unit(unsigned *s) { return (float)next(s) / 16777216.0f; }

/* Texels whose layer count went 2 -> 4 and 4 -> 2 between two maps. */
static void count_seams(const st_map *before, const st_map *after, size_t *made, size_t *removed)
{
    size_t n = (size_t)after->w * (size_t)after->h;
    for (size_t i = 0; i < n; i++) {
        float t[4], u[4];
        st_texels_get(before->px, before->ch, i, t);
        st_texels_get(after->px, after->ch, i, u);
        int a = st_texel_layers(t), b = st_texel_layers(u);
        *made += a == 2 && b == 4;
        *removed += a == 4 && b == 2;
    }
}

int st_bench_soak(int argc, char **argv)
{
    const char *cmd = "bench soak", *backend = NULL;
    int strokes = 10000, size[2] = {160, 120};
    int seed = 1;
    const st_opt opts[] = {
        ST_OPT("--strokes", ST_OPT_INT, &strokes, .lo = 1, .hi = 10000000,
               .help = "The random steps to take: strokes, undos (one in ten) and redos."),
        ST_OPT("--size", ST_OPT_SIZE, size, .lo = 1, .hi = 4096,
               .help = "The width and height of the seams scene sculpted, in texels."),
        ST_OPT("--seed", ST_OPT_INT, &seed, .lo = 0, .hi = 1 << 30, .arg = "S",
               .help = "The seed of the random steps: the same seed takes the same steps."),
        ST_OPT_BACKEND(&backend),
        {0}};
    if (st_opts_parse(argc, argv, opts, NULL))
        return st_cmd_error(cmd);
    st_presets presets = {0};
    st_gl_context ctx = {0};
    st_gpu *g = NULL;
    st_map *m = NULL, *prev = NULL;
    st_doc *d = NULL;
    st_gpu_doc *gd = NULL;
    int rc = st_cmd_load_presets(cmd, NULL, &presets);
    if (!rc && !presets.n)
        rc = st_fail(ST_ERR_NOFILE, "no brush presets in %s", st_presets_default_dir());
    if (!rc)
        rc = st_cmd_gpu_open(backend, &ctx, &g);
    if (!rc)
        rc = st_scene_create("seams", size[0], size[1], &m);
    if (!rc)
        rc = st_map_clone(m, &prev);
    if (!rc) {
        rc = st_doc_create(m, ST_DOC_SMOOTH_GAP | ST_DOC_SMOOTH_PAPER | ST_DOC_COLUMNS_GAP |
                                  ST_DOC_COLUMNS_PAPER,
                           (size_t)256 << 20, &d);
        m = NULL;
    }
    if (!rc)
        rc = st_gpu_doc_create(g, d, &gd);
    unsigned s = (unsigned)seed * 2654435761u + 1u;
    size_t done = 0, undos = 0, redos = 0, made = 0, removed = 0;
    double t0 = st_seconds();
    int w = size[0], h = size[1], big = w > h ? w : h;
    for (int i = 0; i < strokes && !rc; i++) {
        unsigned op = next(&s) % 100;
        const char *what;
        if (op < 10) {
            undos += st_doc_undo(d);
            what = "undo";
        } else if (op < 18) {
            redos += st_doc_redo(d);
            what = "redo";
        } else {
            st_brush b = presets.b[next(&s) % (unsigned)presets.n];
            b.radius = 1.0f + unit(&s) * 0.25f * (float)big;
            b.height = unit(&s);
            b.strength = 0.05f + 0.95f * unit(&s);
            float pts[8];
            int n = 1 + (int)(next(&s) % 4);
            for (int k = 0; k < n; k++) {
                pts[2 * k] = unit(&s) * (float)w;
                pts[2 * k + 1] = unit(&s) * (float)h;
            }
            rc = st_doc_stroke(d, &b, (int)(next(&s) % 4), pts, n);
            what = b.name;
            done++;
        }
        if (!rc)
            rc = st_doc_rebuild(d, NULL);
        for (int k = 0; k < ST_PYR_KINDS && !rc; k++) {
            rc = st_pyramid_check(st_doc_pyramid(d, k), st_doc_map(d));
            if (!rc)
                rc = st_gpu_pyramid_compare(st_gpu_doc_pyramid(gd, k), st_doc_pyramid(d, k),
                                            st_doc_map(d));
        }
        if (rc) {
            char why[512];
            snprintf(why, sizeof why, "%s", st_error_detail());
            rc = st_fail(rc, "step %d (%s): %s", i + 1, what, why);
            break;
        }
        count_seams(prev, st_doc_map(d), &made, &removed);
        st_map_destroy(&prev);
        rc = st_map_clone(st_doc_map(d), &prev);
        if (rc)
            break;
        if ((i + 1) % 1000 == 0) {
            printf("soak: %d steps, GPU and CPU pyramids equal after every one\n", i + 1);
            fflush(stdout);
        }
    }
    if (!rc)
        printf("soak: %dx%d map, seed %d: %zu strokes, %zu undos, %zu redos; texels 2->4 layers "
               "%zu, 4->2 %zu; %zu GPU reduce passes; both reductions of both surface models "
               "bit-exact on the GPU after every step (%s, %.1f s)\n",
               w, h, seed, done, undos, redos, made, removed, st_gpu_doc_passes(gd),
               st_gpu_get_info(g)->renderer,
               st_seconds() - t0);
    st_gpu_doc_destroy(&gd);
    st_doc_destroy(&d);
    st_map_destroy(&m);
    st_map_destroy(&prev);
    st_cmd_gpu_close(&ctx, &g);
    st_presets_free(&presets);
    return rc ? st_cmd_error(cmd) : 0;
}
