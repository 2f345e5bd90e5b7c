/* strata bench: measurements that are reported, not asserted. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "args.h"
#include "bench.h"
#include "doc.h"
#include "gpu/gpu.h"
#include "result.h"
#include "progress.h"
#include "scenes.h"
#include "stroke.h"
#include "tiles.h"

/* Dabs per second, undo bytes per stroke and the CPU rebuild per stroke, for
 * each required preset at each radius, on the default scene. */
int st_bench_brushes(int argc, char **argv)
{
    const char *cmd = "bench brushes", *brush_dir = NULL;
    int size = 4096, nr = 2;
    float seconds = 0.5f;
    int radii[8] = {64, 256};
    const st_opt opts[] = {
        ST_OPT("--size", ST_OPT_INT, &size, .lo = 64, .hi = ST_MAX_DIM,
               .help = "The side of the square default scene the strokes paint, in texels."),
        ST_OPT("--radius", ST_OPT_INTS, radii, .lo = 1, .hi = 4096, .max = 8, .count = &nr,
               .arg = "R[,R...]", .help = "The dab radii to measure each preset at, in texels."),
        ST_OPT("--seconds", ST_OPT_FLOAT, &seconds, .lo = 0.0, .hi = 3600.0, .arg = "S",
               .help = "How long each preset paints at each radius, in seconds of painting "
                       "(3 strokes at least)."),
        ST_OPT("--brushes", ST_OPT_STR, &brush_dir, .arg = "DIR",
               .dflt = "$STRATA_BRUSHES, else the brushes/ folder strata was built from",
               .help = "The folder of brush presets (NAME.brush files): raise, lower, smooth, "
                       "flatten, set, noise, add and carve are measured."),
        {0}};
    if (st_opts_parse(argc, argv, opts, NULL))
        return st_cmd_error(cmd);
    static const char *const names[] = {"raise", "lower",  "smooth", "flatten",
                                        "set",   "noise",  "add",    "carve"};
    st_presets presets;
    if (st_cmd_load_presets(cmd, brush_dir, &presets))
        return st_cmd_error(cmd);
    st_map *m = NULL;
    st_doc *d = NULL;
    if (st_scene_create("default", size, size, &m) ||
        st_doc_create(m, ST_DOC_COLUMNS_GAP, ST_HISTORY_DEFAULT_CAP, &d)) {
        st_presets_free(&presets);
        return st_cmd_error(cmd);
    }
    printf("# default scene %dx%d, one thread; strokes are straight lines 4 radii long at the\n"
           "# preset's spacing; dabs/s includes the undo capture, rebuild is the CPU gap\n"
           "# pyramid update per stroke\n",
           size, size);
    printf("%-8s %6s %12s %12s %16s %14s\n", "brush", "radius", "dabs/s", "dabs/stroke",
           "undo KiB/stroke", "rebuild ms");
    unsigned seed = 1;
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
        const st_brush *preset = st_presets_find(&presets, names[i]);
        if (!preset) {
            printf("%-8s missing preset\n", names[i]);
            continue;
        }
        for (int ri = 0; ri < nr; ri++) {
            st_brush b = *preset;
            b.radius = (float)radii[ri];
            /* strokes along pseudo-random lines 4 radii long, each with its
             * undo capture; the pyramid rebuild is timed apart */
            size_t dabs0 = st_doc_stats(d)->dabs, bytes = 0;
            int strokes = 0;
            double el = 0.0, rebuild = 0.0;
            while (el < seconds || strokes < 3) {
                float pts[4];
                for (int k = 0; k < 4; k++) {
                    seed = seed * 1664525u + 1013904223u;
                    pts[k] = (float)(seed >> 8) / 16777216.0f * size;
                }
                float r = b.radius, dx = pts[2] - pts[0], dy = pts[3] - pts[1];
                float len = sqrtf(dx * dx + dy * dy) + 1e-6f;
                pts[2] = pts[0] + dx / len * 4.0f * r;
                pts[3] = pts[1] + dy / len * 4.0f * r;
                double t0 = st_seconds();
                st_doc_stroke(d, &b, 0, pts, 2);
                double t1 = st_seconds();
                st_doc_rebuild(d, NULL);
                rebuild += st_seconds() - t1;
                el += t1 - t0;
                bytes += st_history_last_step_bytes(st_doc_history(d));
                strokes++;
            }
            size_t dabs = st_doc_stats(d)->dabs - dabs0;
            printf("%-8s %6d %12.1f %12.1f %16.1f %14.2f\n", names[i], radii[ri], (double)dabs / el,
                   (double)dabs / strokes, (double)bytes / strokes / 1024.0, rebuild * 1e3 / strokes);
            fflush(stdout);
        }
    }
    st_doc_destroy(&d);
    st_presets_free(&presets);
    return 0;
}

/* What the GPU benchmarks share: their options (two lists of integers,
 * -o DIR, --backend), a GL context, the presets and the CSV file. */
typedef struct bench_env {
    const char *dir, *backend;
    st_gl_context ctx;
    st_gpu *g;
    st_presets presets;
    const st_brush *raise;
    FILE *csv;
    char path[4096];
} bench_env;

/* The options every GPU benchmark takes: two lists of integers, -o DIR and
 * --backend. */
static int bench_args(int argc, char **argv, const char *opt1, int *l1, int *n1,
                      const char *opt2, int *l2, int *n2, bench_env *b)
{
    const st_opt opts[] = {
        ST_OPT(opt1, ST_OPT_INTS, l1, .lo = 16, .hi = ST_MAX_DIM, .max = 8, .count = n1,
               .help = "The map sizes, in texels a side (square default scenes)."),
        ST_OPT(opt2, ST_OPT_INTS, l2, .lo = 1, .hi = 4096, .max = 8, .count = n2, .arg = "R[,R...]",
               .help = "The dab radii, in texels."),
        ST_OPT("-o", ST_OPT_STR, &b->dir, .arg = "DIR",
               .help = "The folder the CSV file goes to, made when missing."),
        ST_OPT_BACKEND(&b->backend),
        {0}};
    return st_opts_parse(argc, argv, opts, NULL);
}

static int bench_open(const char *cmd, const char *csv_name, bench_env *b)
{
    int rc = st_cmd_load_presets(cmd, NULL, &b->presets);
    if (!rc)
        rc = st_cmd_gpu_open(b->backend, &b->ctx, &b->g);
    if (!rc && !(b->csv = st_bench_csv_open(b->dir, csv_name, b->path, sizeof b->path)))
        rc = ST_ERR_IO;
    b->raise = rc ? NULL : st_presets_find(&b->presets, "raise");
    if (!rc && !b->raise)
        rc = st_fail(ST_ERR_ARG, "the raise preset is missing");
    return rc;
}

static int bench_close(bench_env *b, int rc)
{
    rc = st_bench_csv_close(b->csv, b->path, rc);
    b->csv = NULL;
    if (!rc)
        printf("wrote %s\n", b->path);
    st_presets_free(&b->presets);
    st_cmd_gpu_close(&b->ctx, &b->g);
    return rc;
}

/* The same dab's update of the GPU pyramid again, every level above its
 * dirty tiles reduced: what the GPU costs alone, with no CPU pyramid to say
 * which levels did not change. The tiles are those of the dab's square
 * (with the smooth model's one-texel border), as the document marks them. */
static int update_all_levels(st_gpu_pyramid *p, const st_map *m, float x, float y, float radius,
                             st_gpu_rebuild_info *gi)
{
    st_tiles t;
    int rc = st_tiles_init(&t, m->w, m->h, m->tile_size);
    if (rc)
        return rc;
    t.grow = 1;
    int r = (int)ceilf(radius) + 1;
    st_tiles_mark(&t, (st_rect){(int)floorf(x) - r, (int)floorf(y) - r, (int)floorf(x) + r + 1,
                                (int)floorf(y) + r + 1});
    static st_level_rects rects[ST_MAX_LEVELS];
    int levels = st_pyramid_level_count(m->w, m->h);
    rc = st_tiles_level_rects(&t, levels, rects);
    if (!rc)
        rc = st_gpu_pyramid_update(p, m, rects, levels - 1, gi);
    st_tiles_free(&t);
    return rc;
}

/* Full against incremental GPU rebuilds of the pyramid, by map size and dab
 * radius: DIR/rebuild.csv. Beside them, what residency costs: the CPU
 * pyramid's own update (a CPU-only document given the same strokes) and the
 * GPU update of every level above the dirty tiles, which the GPU would do
 * with no CPU pyramid beside it. */
int st_bench_rebuild(int argc, char **argv)
{
    const char *cmd = "bench rebuild";
    int sizes[8] = {512, 1024, 2048, 4096}, radii[8] = {8, 16, 32, 64, 128, 256}, ns = 4, nr = 6;
    bench_env be = {.dir = "bench"};
    if (bench_args(argc, argv, "--size", sizes, &ns, "--radius", radii, &nr, &be))
        return st_cmd_error(cmd);
    int rc = bench_open(cmd, "rebuild.csv", &be);
    st_gpu *g = be.g;
    FILE *csv = be.csv;
    const st_brush *raise = be.raise;
    if (!rc) {
        fprintf(csv, "size,radius,full_ms,incremental_ms,dirty_tiles,texels,passes,ratio,timer,"
                     "cpu_update_ms,all_levels_ms,all_levels_passes\n");
        printf("# %s; GPU times %s; each incremental figure is the mean of 8 one-dab strokes\n",
               st_gpu_get_info(g)->renderer,
               st_gpu_get_info(g)->timer_queries ? "from timer queries" : "from glFinish");
        printf("%6s %6s %10s %14s %11s %9s %7s %8s %13s %13s %9s\n", "size", "radius", "full_ms",
               "incremental_ms", "dirty_tiles", "texels", "passes", "ratio", "cpu_update_ms",
               "all_levels_ms", "all_pass");
    }
    for (int si = 0; si < ns && !rc; si++) {
        st_map *m = NULL, *m2 = NULL;
        st_doc *d = NULL, *d2 = NULL; /* d2: the CPU pyramid alone */
        rc = st_scene_create("default", sizes[si], sizes[si], &m);
        if (!rc)
            rc = st_doc_create(m, ST_DOC_SMOOTH_GAP, ST_HISTORY_DEFAULT_CAP, &d);
        if (!rc)
            rc = st_scene_create("default", sizes[si], sizes[si], &m2);
        if (!rc) /* takes m2, also on failure */
            rc = st_doc_create(m2, ST_DOC_SMOOTH_GAP, ST_HISTORY_DEFAULT_CAP, &d2);
        st_gpu_doc *gd = NULL;
        if (!rc)
            rc = st_gpu_doc_create(g, d, &gd);
        double full = 0.0;
        for (int i = 0; i < 3 && !rc; i++) {
            st_gpu_rebuild_info info;
            rc = st_gpu_pyramid_rebuild_full(st_gpu_doc_pyramid(gd, ST_PYR_SMOOTH_GAP),
                                             st_doc_map(d), &info);
            full += info.gpu_ms / 3.0;
        }
        unsigned seed = 7;
        for (int ri = 0; ri < nr && !rc; ri++) {
            st_brush b = *raise;
            b.radius = (float)radii[ri];
            double inc = 0.0, cpu = 0.0, all = 0.0;
            size_t tiles = 0, texels = 0, passes = 0, all_passes = 0;
            for (int k = 0; k < 8 && !rc; k++) {
                seed = seed * 1664525u + 1013904223u;
                float pt[2] = {(float)(seed >> 8) / 16777216.0f * sizes[si],
                               (float)((seed * 7u) >> 8) / 16777216.0f * sizes[si]};
                rc = st_doc_stroke(d, &b, 0, pt, 1);
                double ms0 = st_gpu_doc_ms(gd);
                size_t passes0 = st_gpu_doc_passes(gd);
                st_rebuild_info info = {0};
                if (!rc)
                    rc = st_doc_rebuild(d, &info);
                inc += (st_gpu_doc_ms(gd) - ms0) / 8.0;
                tiles += info.tiles;
                texels += info.texels_reduced;
                passes += st_gpu_doc_passes(gd) - passes0;
                st_gpu_rebuild_info gi = {0};
                if (!rc)
                    rc = update_all_levels(st_gpu_doc_pyramid(gd, ST_PYR_SMOOTH_GAP), st_doc_map(d),
                                           pt[0], pt[1], b.radius, &gi);
                all += gi.gpu_ms / 8.0;
                all_passes += (size_t)gi.passes;
                if (!rc)
                    rc = st_doc_stroke(d2, &b, 0, pt, 1);
                double t0 = st_seconds();
                if (!rc)
                    rc = st_doc_rebuild(d2, NULL);
                cpu += (st_seconds() - t0) * 1e3 / 8.0;
            }
            if (rc)
                break;
            fprintf(csv, "%d,%d,%.4f,%.4f,%.1f,%.1f,%.1f,%.1f,%d,%.4f,%.4f,%.1f\n", sizes[si],
                    radii[ri], full, inc, tiles / 8.0, texels / 8.0, passes / 8.0, full / inc,
                    st_gpu_get_info(g)->timer_queries, cpu, all, all_passes / 8.0);
            printf("%6d %6d %10.3f %14.4f %11.1f %9.1f %7.1f %8.1f %13.4f %13.4f %9.1f\n",
                   sizes[si], radii[ri], full, inc, tiles / 8.0, texels / 8.0, passes / 8.0,
                   full / inc, cpu, all, all_passes / 8.0);
            fflush(stdout);
        }
        st_gpu_doc_destroy(&gd);
        st_doc_destroy(&d);
        st_doc_destroy(&d2);
    }
    rc = bench_close(&be, rc);
    return rc ? st_cmd_error(cmd) : 0;
}

/* Trace and render time of one method: the best of 3 after a warm-up run
 * (the first run compiles the shader variant). */
static int time_method(st_gpu *g, const st_map *m, st_gpu_pyramid *p, const st_trace_opts *o,
                       const float dir[3], int size, float *hits,
                       unsigned char *img, st_trace_stats *s, double *trace_ms, double *render_ms)
{
    int rc = ST_OK;
    double t;
    for (int rep = 0; rep < 4 && !rc; rep++) {
        rc = st_gpu_trace_grid(g, p, o, dir, 1.0f, size, size, hits, s, &t);
        if (rep == 1 || (rep > 1 && t < *trace_ms))
            *trace_ms = t;
    }
    st_render_params rp = st_render_default(size, size);
    rp.opts = *o;
    for (int rep = 0; rep < 4 && !rc; rep++) {
        rc = st_gpu_render(g, m, p, NULL, &rp, img, &t);
        if (rep == 1 || (rep > 1 && t < *render_ms))
            *render_ms = t;
    }
    return rc;
}

/* How many of n GPU hits (the trace grid's floats) agree with the exact
 * reference; *see gets the rays that see through solid, *sky those that
 * cover sky. */
static size_t agreement(const float *hits, const st_hit *ref, size_t n, size_t *see, size_t *sky)
{
    size_t agree = 0;
    *see = *sky = 0;
    for (size_t i = 0; i < n; i++) {
        const float *px = hits + i * 4;
        st_hit h = {.hit = px[2] >= 0.0f, .x = px[0], .y = px[1], .h = px[2]};
        agree += st_hit_agree(&h, &ref[i]);
        *see += ref[i].hit && !h.hit;
        *sky += !ref[i].hit && h.hit;
    }
    return agree;
}

/* Trace and render time per method on the GPU, beside iterations and exact
 * agreement: DIR/methods.csv. */
int st_bench_methods(int argc, char **argv)
{
    const char *cmd = "bench methods", *dir = "bench", *backend = NULL;
    int size = 512;
    const st_opt opts[] = {
        ST_OPT("--size", ST_OPT_INT, &size, .lo = 16, .hi = 4096,
               .help = "The side of the square scenes, of the ray grid traced and of the image "
                       "rendered, in texels and pixels."),
        ST_OPT("-o", ST_OPT_STR, &dir, .arg = "DIR",
               .help = "The folder the CSV file goes to, made when missing."),
        ST_OPT_BACKEND(&backend),
        {0},
    };
    if (st_opts_parse(argc, argv, opts, NULL))
        return st_cmd_error(cmd);
    static const struct {
        const char *label;
        st_trace_opts o;
    } methods[] = {{"maxmin", {.method = ST_METHOD_MAXMIN}},
                   {"maxmin-paper", {.method = ST_METHOD_MAXMIN_PAPER}},
                   {"maxmin-naive", {.method = ST_METHOD_MAXMIN_NAIVE}},
                   {"relief-16-6", {.method = ST_METHOD_RELIEF, .linear = 16, .binary = 6}},
                   {"relief-64-6", {.method = ST_METHOD_RELIEF, .linear = 64, .binary = 6}},
                   {"relief-256-8", {.method = ST_METHOD_RELIEF, .linear = 256, .binary = 8}}};
    enum { NM = sizeof methods / sizeof methods[0] };
    static const char *const scenes[] = {"default", "seams", "thin", "single"};
    const float dir3[3] = {0.8f, 0.6f, -0.08f};
    char path[4096];
    st_gl_context ctx = {0};
    st_gpu *g = NULL;
    FILE *csv = NULL;
    int rc = st_cmd_gpu_open(backend, &ctx, &g);
    if (!rc && !(csv = st_bench_csv_open(dir, "methods.csv", path, sizeof path)))
        rc = ST_ERR_IO;
    size_t n = (size_t)size * (size_t)size;
    float *hits = malloc(n * 4 * sizeof(float));
    unsigned char *img = malloc(n * 4);
    st_hit *ref = malloc(n * sizeof *ref);
    if (!rc && (!hits || !img || !ref))
        rc = st_fail(ST_ERR_NOMEM, "out of memory");
    if (!rc) {
        fprintf(csv, "scene,surface,method,trace_ms,render_ms,mean_iterations,max_iterations,"
                     "agree_pct,see_through,covers_sky,render_ratio_to_columns\n");
        printf("# %s; %dx%d maps, a %dx%d ray grid along (0.8,0.6,-0.08), %dx%d renders of the "
               "default view; accuracy against the reference of each surface model\n",
               st_gpu_get_info(g)->renderer, size, size, size, size, size, size);
        printf("%-8s %-8s %-13s %9s %10s %10s %6s %9s %8s %7s\n", "scene", "surface", "method",
               "trace_ms", "render_ms", "iters/ray", "max", "agree%", "see-thru", "ratio");
    }
    for (size_t si = 0; si < sizeof scenes / sizeof scenes[0] && !rc; si++) {
        st_map *m = NULL;
        rc = st_scene_create(scenes[si], size, size, &m);
        double col_render[NM] = {0};
        /* columns first, so that each smooth render has its columns twin */
        for (int sf = 1; sf >= 0 && !rc; sf--) {
            st_gpu_pyramid *gp[2] = {NULL, NULL};
            for (int r = 0; r < 2 && !rc; r++)
                rc = st_gpu_pyramid_create(g, m,
                                           &(st_gpu_pyramid_desc){.surface = (st_surface)sf,
                                                                  .reduce = (st_reduce)r},
                                           &gp[r]);
            if (!rc) {
                st_trace_opts eo = {.method = ST_METHOD_EXACT, .surface = (st_surface)sf};
                st_trace_grid(m, NULL, &eo, dir3, 1.0f, size, size, NULL, ref, NULL);
            }
            for (size_t mi = 0; mi < NM && !rc; mi++) {
                st_trace_opts o = methods[mi].o;
                o.surface = (st_surface)sf;
                int red = st_method_reduce(o.method);
                st_gpu_pyramid *p = gp[red >= 0 ? red : 0];
                st_trace_stats s;
                double trace_ms = 0.0, render_ms = 0.0;
                rc = time_method(g, m, p, &o, dir3, size, hits, img, &s, &trace_ms,
                                 &render_ms);
                if (rc)
                    break;
                size_t see, sky, agree = agreement(hits, ref, n, &see, &sky);
                if (sf == ST_SURFACE_COLUMNS)
                    col_render[mi] = render_ms;
                double ratio = render_ms / col_render[mi];
                double mean = s.iters_sum / (double)s.rays, pct = 100.0 * (double)agree / (double)n;
                fprintf(csv, "%s,%s,%s,%.3f,%.3f,%.3f,%d,%.3f,%zu,%zu,%.3f\n", scenes[si],
                        st_surface_name(o.surface), methods[mi].label, trace_ms, render_ms, mean,
                        s.iters_max, pct, see, sky, ratio);
                printf("%-8s %-8s %-13s %9.2f %10.2f %10.2f %6d %9.3f %8zu %7.2f\n", scenes[si],
                       st_surface_name(o.surface), methods[mi].label, trace_ms, render_ms, mean,
                       s.iters_max, pct, see, ratio);
                fflush(stdout);
            }
            for (int r = 0; r < 2; r++)
                st_gpu_pyramid_destroy(&gp[r]);
        }
        st_map_destroy(&m);
    }
    /* the same search in other storage, side by side: a height field
     * through 1 channel against 4 (model no more than the scene needs), and
     * the level textures with level 0 and the map copy in one piece against
     * pages (the storage of maps too big for the driver in one piece) */
    static const struct {
        const char *scene, *label;
        st_gpu_pyramid_desc d;
        bool pages;
    } variants[] = {{"single", "maxmin-1ch", {0}, false},
                    {"single", "maxmin-4ch", {.full = true}, false},
                    {"default", "maxmin-levels", {.no_atlas = true}, false},
                    {"default", "maxmin-pages", {.no_atlas = true}, true}};
    for (size_t vi = 0; vi < sizeof variants / sizeof variants[0] && !rc; vi++) {
        st_map *m = NULL;
        st_gpu_pyramid *p = NULL;
        rc = st_scene_create(variants[vi].scene, size, size, &m);
        st_gpu_set_texture_limit(g, variants[vi].pages ? 1 : 0);
        st_gpu_rebuild_info bi = {0};
        if (!rc)
            rc = st_gpu_pyramid_create(g, m, &variants[vi].d, &p);
        if (!rc) /* the build's passes again, timed, now that the programs exist */
            rc = st_gpu_pyramid_rebuild_full(p, m, &bi);
        st_gpu_set_texture_limit(g, 0);
        st_trace_opts o = {.method = ST_METHOD_MAXMIN};
        st_trace_stats s;
        double trace_ms = 0.0, render_ms = 0.0;
        if (!rc)
            rc = time_method(g, m, p, &o, dir3, size, hits, img, &s, &trace_ms, &render_ms);
        if (!rc) {
            st_trace_opts eo = {.method = ST_METHOD_EXACT};
            st_trace_grid(m, NULL, &eo, dir3, 1.0f, size, size, NULL, ref, NULL);
            size_t see, sky, agree = agreement(hits, ref, n, &see, &sky);
            double mean = s.iters_sum / (double)s.rays, pct = 100.0 * (double)agree / (double)n;
            fprintf(csv, "%s,smooth,%s,%.3f,%.3f,%.3f,%d,%.3f,,,\n", variants[vi].scene,
                    variants[vi].label, trace_ms, render_ms, mean, s.iters_max, pct);
            printf("%-8s %-8s %-13s %9.2f %10.2f %10.2f %6d %9.3f   (full rebuild %.2f ms)\n",
                   variants[vi].scene, "smooth", variants[vi].label, trace_ms, render_ms, mean,
                   s.iters_max, pct, bi.gpu_ms);
        }
        st_gpu_pyramid_destroy(&p);
        st_map_destroy(&m);
    }
    rc = st_bench_csv_close(csv, path, rc);
    if (!rc)
        printf("wrote %s\n", path);
    free(hits);
    free(img);
    free(ref);
    st_cmd_gpu_close(&ctx, &g);
    return rc ? st_cmd_error(cmd) : 0;
}

/* Frame times of the editor's view: the renderer at full and half
 * resolution, still and while painting (a dab, its rebuild, the frame). */
/* One frame of the editor's: the frame brought up to date and presented
 * (into a target the size of the view), and finished. Returns its ms. */
static double frame_step(st_gpu *g, st_frame *f, st_gpu_doc *gd, const st_doc *d,
                         const st_render_params *rp, st_gpu_target *screen, st_frame_info *fi,
                         int *rc)
{
    double t0 = st_seconds();
    st_gpu_pyramid *p = st_gpu_doc_pyramid(gd, st_pyr_of(rp->opts.surface, ST_REDUCE_GAP));
    *rc = st_frame_update(f, st_doc_map(d), p, NULL, rp, 12.0, fi);
    if (!*rc) {
        st_gpu_target_bind(screen);
        st_frame_present(f, 0, 0);
        st_gpu_finish(g);
    }
    return (st_seconds() - t0) * 1e3;
}

/* Frame times of the editor's view by map and view size: DIR/frames.csv.
 * A still frame (nothing changed); painting (a radius-32 dab, its rebuild
 * and the frame, which redraws what the dab can reach), beside the whole
 * view redrawn at half and at full resolution for every dab as before; the
 * slowest dab's time from input to presented pixels; orbiting (the camera
 * moves every frame, drawn at the reduced resolution the frame picks); and the time from the
 * last orbit step to the full-resolution frame. */
int st_bench_frames(int argc, char **argv)
{
    const char *cmd = "bench frames";
    int maps[8] = {1024, 4096}, views[8] = {512, 1024}, nm = 2, nv = 2,
        surface = ST_SURFACE_SMOOTH;
    bench_env be = {.dir = "bench"};
    const st_opt opts[] = {
        ST_OPT("--map", ST_OPT_INTS, maps, .lo = 16, .hi = ST_MAX_DIM, .max = 8, .count = &nm,
               .help = "The map sizes, in texels a side (square default scenes)."),
        ST_OPT("--view", ST_OPT_INTS, views, .lo = 16, .hi = 4096, .max = 8, .count = &nv,
               .help = "The view sizes, in pixels a side (square views)."),
        ST_OPTS_SURFACE(&surface),
        ST_OPT("-o", ST_OPT_STR, &be.dir, .arg = "DIR",
               .help = "The folder the CSV file goes to, made when missing."),
        ST_OPT_BACKEND(&be.backend),
        {0}};
    if (st_opts_parse(argc, argv, opts, NULL))
        return st_cmd_error(cmd);
    int rc = bench_open(cmd, "frames.csv", &be);
    st_gpu *g = be.g;
    FILE *csv = be.csv;
    const st_brush *raise = be.raise;
    if (!rc) {
        fprintf(csv, "map,view,surface,still_ms,still_fps,painting_ms,painting_fps,"
                     "half_res_painting_ms,full_redraw_painting_ms,dab_latency_ms,orbit_ms,"
                     "orbit_fps,full_res_after_ms,orbit_scale\n");
        printf("# %s; default scene, %s surface, maxmin with shadows; painting = a radius-32 dab, "
               "its rebuild and the frame\n", st_gpu_get_info(g)->renderer,
               st_surface_name((st_surface)surface));
        printf("%6s %6s %9s %11s %12s %10s %10s %11s %9s %10s %12s %5s\n", "map", "view",
               "still_ms", "painting_ms", "painting_fps", "half_ms", "full_ms", "latency_ms",
               "orbit_ms", "orbit_fps", "to_full_ms", "orbit");
    }
    for (int mi = 0; mi < nm && !rc; mi++) {
        st_map *m = NULL;
        st_doc *d = NULL;
        rc = st_scene_create("default", maps[mi], maps[mi], &m);
        if (!rc)
            rc = st_doc_create(m, ST_DOC_PYR(surface, ST_REDUCE_GAP), ST_HISTORY_DEFAULT_CAP, &d);
        st_gpu_doc *gd = NULL;
        if (!rc)
            rc = st_gpu_doc_create(g, d, &gd);
        for (int vi = 0; vi < nv && !rc; vi++) {
            int vs = views[vi];
            st_gpu_target *screen = NULL, *half = NULL;
            st_frame *f = NULL;
            rc = st_gpu_target_create(g, &(st_gpu_target_desc){.width = vs, .height = vs}, &screen);
            if (!rc)
                rc = st_gpu_target_create(
                    g, &(st_gpu_target_desc){.width = vs / 2, .height = vs / 2}, &half);
            if (!rc)
                rc = st_frame_create(g, &f);
            st_render_params rp = st_render_default(vs, vs);
            rp.opts.surface = (st_surface)surface;
            st_frame_info fi = {0};
            /* settle: the first frames compile shaders and refine to full */
            for (int k = 0; k < 200 && !rc && !fi.complete; k++)
                frame_step(g, f, gd, d, &rp, screen, &fi, &rc);
            double still = 0, paint = 0, latency = 0, old[2] = {0, 0}, orbit = 0, to_full = 0;
            const int frames = 8;
            for (int k = 0; k < frames && !rc; k++)
                still += frame_step(g, f, gd, d, &rp, screen, &fi, &rc) / frames;
            st_brush b = *raise;
            b.radius = 32.0f;
            for (int k = 0; k < frames && !rc; k++) {
                double t0 = st_seconds();
                float pt[2] = {maps[mi] * (0.3f + 0.05f * k), maps[mi] * 0.5f};
                st_rebuild_info info;
                rc = st_doc_stroke(d, &b, 0, pt, 1);
                if (!rc)
                    rc = st_doc_rebuild(d, &info);
                if (!rc)
                    st_frame_map_changed(f, info.bounds);
                if (!rc)
                    frame_step(g, f, gd, d, &rp, screen, &fi, &rc);
                double ms = (st_seconds() - t0) * 1e3;
                paint += ms / frames;
                latency = ms > latency ? ms : latency;
            }
            /* as before: every dab redraws the whole view, at half or full size */
            for (int mode = 0; mode < 2 && !rc; mode++) {
                st_render_params r = rp;
                r.width = r.height = mode ? vs : vs / 2;
                for (int k = 0; k < frames && !rc; k++) {
                    double t0 = st_seconds();
                    float pt[2] = {maps[mi] * (0.32f + 0.05f * k), maps[mi] * 0.45f};
                    rc = st_doc_stroke(d, &b, 0, pt, 1);
                    if (!rc)
                        rc = st_doc_rebuild(d, NULL);
                    if (!rc)
                        rc = st_gpu_render_draw(
                            g, st_doc_map(d),
                            st_gpu_doc_pyramid(gd, st_pyr_of(surface, ST_REDUCE_GAP)), NULL, &r,
                            mode ? screen : half, 0, 0, NULL);
                    st_gpu_finish(g);
                    old[mode] += (st_seconds() - t0) * 1e3 / frames;
                }
            }
            st_frame_invalidate(f); /* the old redraws drew past the frame's back */
            fi.complete = false;
            for (int k = 0; k < 200 && !rc && !fi.complete; k++)
                frame_step(g, f, gd, d, &rp, screen, &fi, &rc);
            int orbit_level = 0;
            for (int k = 0; k < frames && !rc; k++) {
                rp.yaw += 3.0f;
                orbit += frame_step(g, f, gd, d, &rp, screen, &fi, &rc) / frames;
                orbit_level = fi.level;
            }
            for (int k = 0; k < 400 && !rc && !fi.complete; k++)
                to_full += frame_step(g, f, gd, d, &rp, screen, &fi, &rc);
            if (!rc && !fi.complete)
                rc = st_fail(ST_ERR_UNSUPPORTED, "the frame did not reach full resolution");
            st_frame_destroy(&f);
            st_gpu_target_destroy(&screen);
            st_gpu_target_destroy(&half);
            if (rc)
                break;
            fprintf(csv, "%d,%d,%s,%.3f,%.1f,%.2f,%.1f,%.2f,%.2f,%.2f,%.2f,%.1f,%.1f,%d\n",
                    maps[mi], vs, st_surface_name((st_surface)surface), still, 1e3 / still, paint,
                    1e3 / paint, old[0], old[1], latency, orbit, 1e3 / orbit, to_full,
                    1 << orbit_level);
            printf("%6d %6d %9.3f %11.2f %12.1f %10.2f %10.2f %11.2f %9.2f %10.1f %12.1f  1/%d\n",
                   maps[mi], vs, still, paint, 1e3 / paint, old[0], old[1], latency, orbit,
                   1e3 / orbit, to_full, 1 << orbit_level);
            fflush(stdout);
        }
        st_gpu_doc_destroy(&gd);
        st_doc_destroy(&d);
    }
    rc = bench_close(&be, rc);
    return rc ? st_cmd_error(cmd) : 0;
}
