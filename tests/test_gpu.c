/* The GPU pyramid on a real GL 3.3 core context (OSMesa's llvmpipe in CI):
 * built and incrementally rebuilt by render-to-texture, and compared with the
 * CPU reference bit for bit. */
#define _POSIX_C_SOURCE 200809L /* setenv */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include <glad/gl.h>

#include "doc.h"
#include "gpu/gpu.h"
#include "gpu/gpu_internal.h"
#include "headless.h"
#include "normals.h"
#include "progress.h"
#include "result.h"
#include "scenes.h"
#include "testutil.h"

static st_gl_context ctx;
static st_gpu *gpu;
static st_presets presets;
static bool no_atlas; /* --no-atlas: every pyramid searches its level textures */
static bool pages;    /* --pages: every level-0 texture (and map copy) is kept in pages */

static bool twins_share(const st_gpu_doc *gd, int sf);
static void stroke_and_rebuild(st_doc *d, const char *preset, float radius, float height,
                               const float pts[4]);

static st_gpu_pyramid *make_pyramid(const st_map *m, st_surface surface, st_reduce reduce)
{
    st_gpu_pyramid *p = NULL;
    st_gpu_pyramid_desc d = {.surface = surface, .reduce = reduce, .no_atlas = no_atlas};
    if (st_gpu_pyramid_create(gpu, m, &d, &p))
        fail_msg("GPU pyramid: %s", st_error_detail());
    return p;
}

static int gpu_channels(const st_gpu_pyramid *p)
{
    st_gpu_pyramid_info info;
    st_gpu_pyramid_get_info(p, &info);
    return info.channels;
}

static int gpu_store(const st_gpu_pyramid *p)
{
    st_gpu_pyramid_info info;
    st_gpu_pyramid_get_info(p, &info);
    /* pages are made where asked, and never with an atlas */
    assert_int_equal(info.pages, pages ? 4 : 1);
    assert_int_equal(info.texel_pages, pages ? 4 : 1);
    assert_false(info.pages > 1 && info.atlas);
    return info.store;
}

static int gpu_texels(const st_gpu_pyramid *p)
{
    st_gpu_pyramid_info info;
    st_gpu_pyramid_get_info(p, &info);
    return info.texels;
}

static void test_full_build_matches_cpu(void **state)
{
    (void)state;
    const int sizes[][2] = {{1, 1}, {1, 13}, {17, 1}, {2, 2}, {37, 23}, {64, 64}, {301, 203}};
    for (size_t i = 0; i < sizeof sizes / sizeof sizes[0]; i++)
        for (int s = 0; st_scene_names[s]; s++)
            for (int k = 0; k < ST_PYR_KINDS; k++) {
                st_map *m = NULL;
                assert_int_equal(st_scene_create(st_scene_names[s], sizes[i][0], sizes[i][1], &m),
                                 ST_OK);
                st_surface sf = st_pyr_surface((st_pyr)k);
                st_reduce r = st_pyr_reduce((st_pyr)k);
                st_gpu_pyramid *p = make_pyramid(m, sf, r);
                /* the height fields' level textures hold R alone */
                st_map_stats stats;
                st_map_stats_compute(m, &stats);
                assert_int_equal(gpu_store(p), stats.heightfield ? 1 : 4);
                if (st_gpu_pyramid_check(p, m))
                    fail_msg("%s %dx%d: %s", st_scene_names[s], sizes[i][0], sizes[i][1],
                             st_error_detail());
                /* read back over a CPU pyramid, with the smooth model's bounds,
                 * which the CPU computes and does not keep (the dumps' level 0) */
                st_pyramid *back = NULL, *ref = NULL;
                assert_int_equal(st_pyramid_alloc_for(m, sf, r, &back), ST_OK);
                assert_int_equal(st_pyramid_create_for(m, sf, r, &ref), ST_OK);
                float *bounds = (float *)&back; /* must be set */
                assert_int_equal(st_gpu_pyramid_read_all(p, back, &bounds), ST_OK);
                assert_int_equal(st_pyramid_compare(back, ref), ST_OK);
                if (sf == ST_SURFACE_SMOOTH) {
                    int ch = back->lv[0].ch;
                    float *want = malloc((size_t)m->w * m->h * (size_t)ch * sizeof(float));
                    assert_non_null(want);
                    assert_non_null(bounds);
                    st_smooth_bounds(m, want, ch);
                    if (st_level_compare("read-back bounds", 0, m->w, m->h, bounds, ch, want, ch))
                        fail_msg("%s %dx%d: %s", st_scene_names[s], sizes[i][0], sizes[i][1],
                                 st_error_detail());
                    free(want);
                } else {
                    assert_null(bounds);
                }
                free(bounds);
                st_pyramid_destroy(&back);
                st_pyramid_destroy(&ref);
                st_gpu_pyramid_destroy(&p);
                st_map_destroy(&m);
            }
}

/* The texture transfers under every pyramid: random floats uploaded as two
 * sub-rectangles of a larger source (the row stride the map's texels have),
 * in 1, 2 or 4 channels a texel (as a map stores them), come back bit for
 * bit from every format in 1, 2 or 4 channels: those both the source and the
 * texture keep, the others as 0; in pages too (split where the uploads
 * and reads are not, one upload starting inside the left pages), over sizes
 * that leave partial bands. */
static void test_target_transfers_round_trip(void **state)
{
    (void)state;
    rng r = {31};
    const int sizes[][2] = {{1, 1}, {37, 300}, {301, 203}, {5, 513}};
    const int chans[3] = {1, 2, 4};
    const struct {
        st_gpu_format format;
        int pages, channels;
    } kinds[] = {{ST_GPU_R32F, 1, 1}, {ST_GPU_RG32F, 1, 2}, {ST_GPU_RGBA32F, 1, 4},
                 {ST_GPU_R32F, 4, 1}, {ST_GPU_RG32F, 4, 2}, {ST_GPU_RGBA32F, 4, 4}};
    for (size_t si = 0; si < sizeof sizes / sizeof sizes[0]; si++)
        for (size_t ki = 0; ki < sizeof kinds / sizeof kinds[0]; ki++)
            for (int sc = 0; sc < 3; sc++)
                for (int rc = 0; rc < 3; rc++) {
                    int w = sizes[si][0], h = sizes[si][1], sw = w + 3; /* the source is wider */
                    int sch = chans[sc], rch = chans[rc];
                    float *src = malloc(sizeof(float) * (size_t)sch * (size_t)sw * (size_t)h);
                    float *back = malloc(sizeof(float) * (size_t)rch * (size_t)w * (size_t)h);
                    for (size_t i = 0; i < (size_t)sch * (size_t)sw * (size_t)h; i++)
                        src[i] = rng_f(&r) * 3.0f - 1.0f;
                    st_gpu_target *t = NULL;
                    st_gpu_target_desc d = {.width = w, .height = h, .format = kinds[ki].format,
                                            .pages = kinds[ki].pages};
                    assert_int_equal(st_gpu_target_create(gpu, &d, &t), ST_OK);
                    /* the top rows whole; the others in two pieces side by
                     * side, the right one from column cx on (across the
                     * pages' split, which is at neither) */
                    int split = h / 2, cx = w / 3;
                    const st_rect up[3] = {{0, 0, w, split}, {0, split, cx, h}, {cx, split, w, h}};
                    for (int u = 0; u < 3; u++)
                        assert_int_equal(
                            st_gpu_target_upload(t, up[u],
                                                 src + ((size_t)up[u].y0 * (size_t)sw +
                                                        (size_t)up[u].x0) * (size_t)sch,
                                                 sw, sch),
                            ST_OK);
                    /* in two reads, the second one from the middle */
                    assert_int_equal(st_gpu_target_read_rows(t, 0, split, back, rch), ST_OK);
                    assert_int_equal(st_gpu_target_read_rows(t, split, h,
                                                             back + (size_t)split * (size_t)w *
                                                                        (size_t)rch,
                                                             rch),
                                     ST_OK);
                    for (int y = 0; y < h; y++)
                        for (int x = 0; x < w; x++)
                            for (int c = 0; c < rch; c++) {
                                float want =
                                    c < kinds[ki].channels && c < sch
                                        ? src[((size_t)y * (size_t)sw + (size_t)x) * (size_t)sch +
                                              (size_t)c]
                                        : 0.0f;
                                float got =
                                    back[((size_t)y * (size_t)w + (size_t)x) * (size_t)rch +
                                         (size_t)c];
                                if (memcmp(&want, &got, sizeof got))
                                    fail_msg("%dx%d, kind %zu, %d channels up, %d down: texel "
                                             "(%d,%d) channel %d: %g, not %g",
                                             w, h, ki, sch, rch, x, y, c, got, want);
                            }
                    st_gpu_target_destroy(&t);
                    free(src);
                    free(back);
                }
}

/* Heights on a grid of eighths: children and footprints then meet every
 * tie the cover rule settles (equal gaps, blocks that touch, equal bottoms),
 * which random floats almost never give. */
static void test_quantized_maps_match_cpu(void **state)
{
    (void)state;
    rng r = {777};
    const int sizes[][2] = {{2, 2}, {7, 5}, {64, 48}, {129, 67}};
    size_t texels = 0;
    for (size_t i = 0; i < sizeof sizes / sizeof sizes[0]; i++) {
        st_map *m = NULL;
        assert_int_equal(st_map_create(sizes[i][0], sizes[i][1], &m), ST_OK);
        for (int y = 0; y < m->h; y++)
            for (int x = 0; x < m->w; x++) {
                st_interval iv[3];
                int n = rng_int(&r, 0, 3);
                for (int k = 0; k < n; k++) {
                    float a = (float)rng_int(&r, 0, 8) / 8.0f, b = (float)rng_int(&r, 0, 8) / 8.0f;
                    iv[k] = (st_interval){fminf(a, b), fmaxf(a, b)};
                }
                st_cover_intervals(iv, n, tu_texel(m, x, y));
            }
        texels += (size_t)m->w * (size_t)m->h;
        for (int k = 0; k < ST_PYR_KINDS; k++) {
            st_gpu_pyramid *p = make_pyramid(m, st_pyr_surface((st_pyr)k), st_pyr_reduce((st_pyr)k));
            if (st_gpu_pyramid_check(p, m))
                fail_msg("%dx%d, pyramid %d: %s", m->w, m->h, k, st_error_detail());
            st_gpu_pyramid_destroy(&p);
        }
        st_map_destroy(&m);
    }
    print_message("%zu quantized texels, every level bit-exact\n", texels);
}

/* The normals the renderer computes where a ray hits (normals.glsl), written
 * out as the paper's two maps from the incrementally rebuilt column pyramid,
 * agree with the CPU's (export's) to float rounding. */
static void check_normals(const st_doc *d, const st_gpu_doc *gd)
{
    size_t n = (size_t)st_doc_map(d)->w * st_doc_map(d)->h * 4;
    float *gx = malloc(n * sizeof(float)), *gy = malloc(n * sizeof(float));
    float *cx = malloc(n * sizeof(float)), *cy = malloc(n * sizeof(float));
    st_gpu_normals *gn = NULL;
    assert_int_equal(st_gpu_normals_create(gpu, gd->pyr[ST_PYR_COLUMNS_GAP],
                                           st_doc_map(d)->depth, &gn),
                     ST_OK);
    assert_int_equal(st_gpu_normals_read(gn, gx, gy), ST_OK);
    st_gpu_normals_destroy(&gn);
    st_normals_compute(st_doc_map(d), (st_rect){0, 0, st_doc_map(d)->w, st_doc_map(d)->h}, cx, cy);
    float worst = 0.0f;
    for (size_t i = 0; i < n; i++)
        worst = fmaxf(worst, fmaxf(fabsf(gx[i] - cx[i]), fabsf(gy[i] - cy[i])));
    if (worst > 1e-5f)
        fail_msg("GPU normals differ from the CPU's by %g", worst);
    free(gx);
    free(gy);
    free(cx);
    free(cy);
}

static void test_incremental_rebuild_after_every_stroke(void **state)
{
    (void)state;
    static const char *const kinds[] = {"raise", "lower", "smooth", "flatten", "set",
                                        "noise", "add",   "carve",  "add-box", "carve-box"};
    const int sizes[][2] = {{5, 3}, {45, 77}, {128, 96}, {201, 131}};
    const unsigned all = ST_DOC_COLUMNS_GAP | ST_DOC_COLUMNS_PAPER | ST_DOC_SMOOTH_GAP |
                         ST_DOC_SMOOTH_PAPER;
    size_t passes[2] = {0, 0};
    /* beside CPU pyramids, which say which levels changed; then with none
     * (ST_DOC_MIRRORED, as the editor keeps them), every level above the
     * dirty tiles reduced: the same strokes, the same pyramids */
    for (int mirror = 0; mirror < 2; mirror++) {
        rng r = {4242};
        size_t strokes = 0;
        for (size_t si = 0; si < sizeof sizes / sizeof sizes[0]; si++) {
            int w = sizes[si][0], h = sizes[si][1];
            st_map *m = NULL;
            if (si == 2)
                assert_int_equal(st_scene_create("seams", w, h, &m), ST_OK);
            else
                m = random_map(&r, w, h, 2);
            st_doc *d = NULL;
            assert_int_equal(st_doc_create(m, all | (mirror ? ST_DOC_MIRRORED : 0),
                                           (size_t)64 << 20, &d),
                             ST_OK);
            assert_int_equal(st_doc_pyramids(d), all);
            assert_int_equal(st_doc_mirrored(d), mirror ? all : 0);
            st_gpu_doc *gd = NULL;
            assert_int_equal(st_gpu_doc_create(gpu, d, &gd), ST_OK);
            for (int step = 0; step < 30; step++) {
                int op = rng_int(&r, 0, 7);
                if (op == 0) {
                    st_doc_undo(d);
                } else if (op == 1) {
                    st_doc_redo(d);
                } else {
                    st_brush b = *st_presets_find(&presets, kinds[rng_int(&r, 0, 9)]);
                    b.radius = 1.0f + rng_f(&r) * 0.25f * (float)(w > h ? w : h);
                    b.height = b.kind == ST_BRUSH_CARVE ? 0.05f + 0.3f * rng_f(&r) : rng_f(&r);
                    float pts[6];
                    int n = rng_int(&r, 1, 3);
                    for (int i = 0; i < 2 * n; i++)
                        pts[i] = rng_f(&r) * (float)(i % 2 ? h : w);
                    assert_int_equal(st_doc_stroke(d, &b, rng_int(&r, 0, 3), pts, n), ST_OK);
                    strokes++;
                }
                assert_int_equal(st_doc_rebuild(d, NULL), ST_OK);
                for (int k = 0; k < ST_PYR_KINDS; k++) {
                    assert_true(mirror ? st_doc_pyramid(d, k) == NULL
                                       : st_doc_pyramid(d, k) != NULL);
                    if (st_gpu_pyramid_check(gd->pyr[k], st_doc_map(d)))
                        fail_msg("%s %dx%d step %d: %s", mirror ? "mirrored" : "beside the CPU", w,
                                 h, step, st_error_detail());
                }
                if (step % 5 == 4)
                    check_normals(d, gd);
            }
            passes[mirror] += gd->passes;
            st_gpu_doc_destroy(&gd);
            st_doc_destroy(&d);
        }
        print_message("%s: %zu strokes, %zu GPU reduce passes, every one bit-exact\n",
                      mirror ? "GPU pyramids alone" : "beside CPU pyramids", strokes,
                      passes[mirror]);
    }
    /* every level, where the CPU stopped the GPU early */
    assert_true(passes[0] > 0 && passes[1] > passes[0]);
}

/* How many of n GPU hits (the trace grid's floats) agree with the CPU's;
 * *same_it gets how many took as many iterations, and *hit (may be NULL)
 * grows by the rays that hit. */
static size_t agreement(const float *hits, const st_hit *cpu, size_t n, size_t *same_it,
                        size_t *hit)
{
    size_t same_hit = 0;
    *same_it = 0;
    for (size_t i = 0; i < n; i++) {
        const float *px = hits + i * 4;
        st_hit g = {.hit = px[2] >= 0.0f, .x = px[0], .y = px[1], .h = px[2], .iters = (int)px[3]};
        same_hit += st_hit_agree(&g, &cpu[i]);
        *same_it += g.iters == cpu[i].iters;
        if (hit)
            *hit += g.hit;
    }
    return same_hit;
}

/* Every scene (and one block a texel), both surface models, every method:
 * the GPU's trace equals the CPU's ray by ray, for rays from the top that
 * descend and for rays from inside the volume (start heights below 1, the
 * floor among them) that rise, stay level or descend. */
static void test_trace_matches_cpu(void **state)
{
    (void)state;
    const char *scenes[] = {"seams", "thin", "random", "arches", "single", "one-block", "default",
                            "weave"};
    const float dirs[][3] = {{0.8f, 0.6f, -0.5f},   {-0.3f, 0.9f, -1.5f},  {0.8f, 0.6f, -0.005f},
                             {-1.0f, -0.2f, -0.01f}, {0.0f, 1.0f, -0.05f},  {0.8f, 0.6f, 0.05f},
                             {-0.3f, 0.9f, 0.0f},    {0.2f, -1.0f, 1.5f},   {1.0f, 0.1f, 0.01f},
                             {-0.5f, -0.5f, -0.03f}, {0.0f, 0.0f, 1.0f},    {1.0f, 0.0f, 0.0f}};
    const float starts[] = {1.0f, 1.0f, 1.0f, 1.0f, 1.0f, 0.1f, 0.4f, 0.0f, 0.6f, 0.5f, 0.25f, 0.3f};
    const st_method methods[] = {ST_METHOD_MAXMIN, ST_METHOD_MAXMIN_PAPER, ST_METHOD_MAXMIN_NAIVE,
                                 ST_METHOD_RELIEF};
    const int gw = 96, gh = 80;
    float *hits = malloc(sizeof(float) * 4 * gw * gh);
    st_hit *cpu = malloc(sizeof *cpu * gw * gh);
    size_t agree = 0, agree_it = 0, rays = 0;
    for (size_t si = 0; si < sizeof scenes / sizeof scenes[0]; si++) {
        st_map *m = NULL;
        if (si == 5) { /* one block per texel, floating: the 2-channel path */
            rng r = {99};
            m = random_map(&r, 157, 111, 0);
            for (int i = 0; i < 157 * 111; i++)
                m->px[i * 4 + ST_B] = m->px[i * 4 + ST_A] = 0.0f;
        } else {
            assert_int_equal(st_scene_create(scenes[si], 157, 111, &m), ST_OK);
        }
        for (int sf = 0; sf < 2; sf++) {
        st_pyramid *cp[2];
        st_gpu_pyramid *gp[2];
        for (int r = 0; r < 2; r++) {
            assert_int_equal(st_pyramid_create_for(m, (st_surface)sf, (st_reduce)r, &cp[r]), ST_OK);
            gp[r] = make_pyramid(m, (st_surface)sf, (st_reduce)r);
        }
        for (size_t di = 0; di < sizeof dirs / sizeof dirs[0]; di++)
            for (size_t mi = 0; mi < 4; mi++) {
                st_trace_opts o = {.method = methods[mi], .surface = (st_surface)sf, .linear = 24,
                                   .binary = 5};
                int red = st_method_reduce(o.method);
                if (red < 0)
                    red = ST_REDUCE_GAP;
                st_trace_stats gs;
                assert_int_equal(st_gpu_trace_grid(gpu, gp[red], &o, dirs[di], starts[di], gw, gh,
                                                   hits, &gs, NULL),
                                 ST_OK);
                st_trace_grid(m, cp[red], &o, dirs[di], starts[di], gw, gh, NULL, cpu, NULL);
                size_t n = (size_t)gw * gh, same_it, same_hit = agreement(hits, cpu, n, &same_it, NULL);
                if (same_hit * 1000 < n * 999 || same_it * 100 < n * 99)
                    fail_msg("%s %s %s dir %zu: hits agree %zu of %zu, iterations %zu", scenes[si],
                             st_surface_name(o.surface), st_method_name(o.method), di, same_hit, n,
                             same_it);
                agree += same_hit;
                agree_it += same_it;
                rays += n;
            }
        for (int r = 0; r < 2; r++) {
            st_pyramid_destroy(&cp[r]);
            st_gpu_pyramid_destroy(&gp[r]);
        }
        }
        st_map_destroy(&m);
    }
    print_message("GPU against CPU, both surface models, every method: hits agree on %zu of %zu "
                  "rays, iterations on %zu\n", agree, rays, agree_it);
    free(hits);
    free(cpu);
}

/* Grid origins on texel corners (a 64 x 48 grid over a 128 x 96 map puts
 * every start on odd integers), heading out of their cells in every
 * quadrant, from inside the volume: the GPU tests the start first as the
 * CPU does, and both agree with the exact walk. */
static void test_trace_from_cell_faces_matches_cpu(void **state)
{
    (void)state;
    const char *scenes[] = {"random", "default", "arches"};
    const float dirs[][3] = {{-0.8123f, -0.5834f, 0.0f}, {0.8123f, -0.5834f, 0.05f},
                             {-0.8123f, 0.5834f, -0.05f}, {-0.3f, -0.9f, 0.4f}};
    const int gw = 64, gh = 48;
    float *hits = malloc(sizeof(float) * 4 * gw * gh);
    st_hit *cpu = malloc(sizeof *cpu * gw * gh), *ref = malloc(sizeof *ref * gw * gh);
    size_t starts = 0;
    for (size_t si = 0; si < 3; si++) {
        st_map *m = NULL;
        assert_int_equal(st_scene_create(scenes[si], 128, 96, &m), ST_OK);
        for (int sf = 0; sf < 2; sf++) {
            st_pyramid *cp = NULL;
            assert_int_equal(st_pyramid_create_for(m, (st_surface)sf, ST_REDUCE_GAP, &cp), ST_OK);
            st_gpu_pyramid *gp = make_pyramid(m, (st_surface)sf, ST_REDUCE_GAP);
            st_trace_opts o = {.method = ST_METHOD_MAXMIN, .surface = (st_surface)sf};
            st_trace_opts eo = {.method = ST_METHOD_EXACT, .surface = (st_surface)sf};
            for (size_t di = 0; di < 4; di++) {
                assert_int_equal(
                    st_gpu_trace_grid(gpu, gp, &o, dirs[di], 0.3f, gw, gh, hits, NULL, NULL), ST_OK);
                st_trace_grid(m, cp, &o, dirs[di], 0.3f, gw, gh, NULL, cpu, NULL);
                st_trace_grid(m, NULL, &eo, dirs[di], 0.3f, gw, gh, NULL, ref, NULL);
                size_t n = (size_t)gw * gh, same_it, same = agreement(hits, cpu, n, &same_it, NULL),
                       exact = 0;
                for (size_t i = 0; i < n; i++) {
                    exact += st_hit_agree(&cpu[i], &ref[i]);
                    starts += ref[i].hit && ref[i].t == 0.0f;
                }
                if (same != n || same_it != n || exact != n)
                    fail_msg("%s %s dir %zu: GPU and CPU agree on %zu of %zu (iterations %zu), "
                             "CPU and exact on %zu", scenes[si], st_surface_name((st_surface)sf),
                             di, same, n, same_it, exact);
            }
            st_gpu_pyramid_destroy(&gp);
            st_pyramid_destroy(&cp);
        }
        st_map_destroy(&m);
    }
    print_message("rays from texel corners: every one as the CPU and the exact walk have it, "
                  "%zu of them inside at their start\n", starts);
    assert_true(starts > 1000);
    free(hits);
    free(cpu);
    free(ref);
}

/* A GPU whose largest texture is 64 texels wide, as an older GPU's is
 * smaller than the maps it is given: level 0 and the map copy of a map wider
 * or taller than that go to pages, which build bit for bit as the CPU's
 * pyramid and trace as the CPU does; so does a pyramid with level 0 in
 * pages and its map copy in one piece; the inversions view shows level 0 in
 * pages as in one piece; a map more than twice as wide is refused with a
 * reason. */
static void test_pages_past_the_texture_size(void **state)
{
    (void)state;
    st_gpu_set_texture_size(gpu, 64);
    const struct {
        const char *scene;
        int w, h;
    } maps[] = {{"default", 100, 90}, {"seams", 127, 128}, {"single", 65, 3}, {"random", 3, 70}};
    const float dirs[][3] = {{0.8f, 0.6f, -0.5f}, {-0.3f, 0.9f, -0.02f}};
    const int gw = 48, gh = 40;
    float *hits = malloc(sizeof(float) * 4 * gw * gh);
    st_hit *cpu = malloc(sizeof *cpu * gw * gh);
    for (size_t i = 0; i < sizeof maps / sizeof maps[0]; i++) {
        st_map *m = NULL;
        size_t hit = 0;
        assert_int_equal(st_scene_create(maps[i].scene, maps[i].w, maps[i].h, &m), ST_OK);
        if (i == 3) { /* one block a texel: 2-channel texels in pages */
            for (int k = 0; k < m->w * m->h; k++)
                m->px[k * 4 + ST_B] = m->px[k * 4 + ST_A] = 0.0f;
            st_map_narrow(m);
            assert_int_equal(m->ch, 2);
        }
        for (int sf = 0; sf < 2; sf++)
            for (int r = 0; r < 2; r++) {
                st_gpu_pyramid *gp = make_pyramid(m, (st_surface)sf, (st_reduce)r);
                st_gpu_pyramid_info info;
                st_gpu_pyramid_get_info(gp, &info);
                assert_int_equal(info.pages, 4);
                assert_int_equal(info.texel_pages, 4);
                assert_false(info.atlas);
                if (st_gpu_pyramid_check(gp, m))
                    fail_msg("%s %dx%d in pages: %s", maps[i].scene, m->w, m->h,
                             st_error_detail());
                st_pyramid *cp = NULL;
                assert_int_equal(st_pyramid_create_for(m, (st_surface)sf, (st_reduce)r, &cp),
                                 ST_OK);
                for (size_t di = 0; di < 2; di++) {
                    st_trace_opts o = {.method = r == ST_REDUCE_GAP ? ST_METHOD_MAXMIN
                                                                    : ST_METHOD_MAXMIN_PAPER,
                                       .surface = (st_surface)sf};
                    st_trace_stats gs;
                    assert_int_equal(st_gpu_trace_grid(gpu, gp, &o, dirs[di], 1.0f, gw, gh, hits, &gs,
                                                       NULL),
                                     ST_OK);
                    st_trace_grid(m, cp, &o, dirs[di], 1.0f, gw, gh, NULL, cpu, NULL);
                    size_t n = (size_t)gw * gh, same_it,
                           same_hit = agreement(hits, cpu, n, &same_it, &hit);
                    if (same_hit * 1000 < n * 999 || same_it * 100 < n * 99)
                        fail_msg("%s %dx%d %s in pages, dir %zu: hits agree %zu of %zu, "
                                 "iterations %zu", maps[i].scene, m->w, m->h,
                                 st_method_name(o.method), di, same_hit, n, same_it);
                }
                st_pyramid_destroy(&cp);
                st_gpu_pyramid_destroy(&gp);
            }
        if (!hit)
            fail_msg("%s %dx%d: no ray hit the map", maps[i].scene, maps[i].w, maps[i].h);
        st_map_destroy(&m);
    }
    /* the inversions view of level 0 in pages reads nothing, since texels
     * and footprint bounds never invert: the image is the one the view
     * draws reading level 0 in one piece, on every scene and both models */
    {
        const char *scenes[] = {"seams", "default", "random", "weave"};
        st_render_params rp = st_render_default(64, 48);
        rp.view = ST_VIEW_INVERSIONS;
        size_t bytes = (size_t)rp.width * (size_t)rp.height * 4, red = 0;
        unsigned char *img[2] = {malloc(bytes), malloc(bytes)};
        for (size_t si = 0; si < 4; si++)
            for (int sf = 0; sf < 2; sf++) {
                st_map *m = NULL;
                assert_int_equal(st_scene_create(scenes[si], 100, 90, &m), ST_OK);
                rp.opts.surface = (st_surface)sf;
                for (rp.inv_level = 0; rp.inv_level < 2; rp.inv_level++)
                    for (int v = 0; v < 2; v++) { /* [0] level 0 in pages, [1] in one piece */
                        st_gpu_set_texture_size(gpu, v ? 0 : 64);
                        st_gpu_set_texture_limit(gpu, v ? 0 : 1);
                        st_gpu_pyramid *gp = make_pyramid(m, (st_surface)sf, ST_REDUCE_GAP);
                        st_gpu_pyramid *paper = make_pyramid(m, (st_surface)sf, ST_REDUCE_PAPER);
                        st_gpu_pyramid_info info;
                        st_gpu_pyramid_get_info(paper, &info);
                        assert_int_equal(info.pages, v ? 1 : 4);
                        if (st_gpu_render(gpu, m, gp, paper, &rp, img[v], NULL))
                            fail_msg("inversions view: %s", st_error_detail());
                        st_gpu_pyramid_destroy(&gp);
                        st_gpu_pyramid_destroy(&paper);
                        if (v && memcmp(img[0], img[1], bytes))
                            fail_msg("%s %s inversions view of level %d: in pages and in one "
                                     "piece differ", scenes[si], st_surface_name(rp.opts.surface),
                                     rp.inv_level);
                    }
                /* level 1 (the last drawn) shows inversions: red */
                for (size_t k = 0; k < bytes; k += 4)
                    red += img[1][k] > 200 && img[1][k + 1] < 120 && img[1][k + 2] < 120;
                st_map_destroy(&m);
            }
        assert_true(red > 0);
        free(img[0]);
        free(img[1]);
    }
    /* a limit between the two textures' bytes: a one-block map's bounds
     * (16 bytes a texel) in pages, its map copy (8) in one piece */
    st_gpu_set_texture_size(gpu, 0);
    rng rr = {5};
    st_map *ob = random_map(&rr, 77, 45, 0);
    for (int k = 0; k < ob->w * ob->h; k++)
        ob->px[k * 4 + ST_B] = ob->px[k * 4 + ST_A] = 0.0f;
    st_map_narrow(ob);
    st_gpu_set_texture_limit(gpu, (size_t)12 * 77 * 45);
    for (int r = 0; r < 2; r++) {
        st_gpu_pyramid *gp = make_pyramid(ob, ST_SURFACE_SMOOTH, (st_reduce)r);
        st_gpu_pyramid_info info;
        st_gpu_pyramid_get_info(gp, &info);
        assert_int_equal(info.pages, 4);
        assert_int_equal(info.texel_pages, 1);
        if (st_gpu_pyramid_check(gp, ob))
            fail_msg("one block, bounds in pages, map copy whole: %s", st_error_detail());
        st_pyramid *cp = NULL;
        assert_int_equal(st_pyramid_create_for(ob, ST_SURFACE_SMOOTH, (st_reduce)r, &cp), ST_OK);
        st_trace_opts o = {.method = r == ST_REDUCE_GAP ? ST_METHOD_MAXMIN : ST_METHOD_MAXMIN_PAPER,
                           .surface = ST_SURFACE_SMOOTH};
        st_trace_stats gs;
        assert_int_equal(st_gpu_trace_grid(gpu, gp, &o, dirs[1], 1.0f, gw, gh, hits, &gs, NULL), ST_OK);
        st_trace_grid(ob, cp, &o, dirs[1], 1.0f, gw, gh, NULL, cpu, NULL);
        size_t n = (size_t)gw * gh, same_it, hit = 0, same_hit = agreement(hits, cpu, n, &same_it, &hit);
        if (same_hit * 1000 < n * 999 || same_it * 100 < n * 99 || !hit)
            fail_msg("one block, bounds in pages: hits agree %zu of %zu (%zu hit), iterations %zu",
                     same_hit, n, hit, same_it);
        st_pyramid_destroy(&cp);
        st_gpu_pyramid_destroy(&gp);
    }
    st_map_destroy(&ob);
    st_gpu_set_texture_size(gpu, 64);
    /* more than twice the largest texture: level 1 would not fit either */
    st_map *wide = NULL;
    assert_int_equal(st_map_create(129, 10, &wide), ST_OK);
    st_gpu_pyramid *p = NULL;
    assert_int_equal(st_gpu_pyramid_create(gpu, wide, NULL, &p), ST_ERR_LIMIT);
    assert_null(p);
    assert_non_null(strstr(st_error_detail(), "over twice this GPU's texture size (64)"));
    st_map_destroy(&wide);
    free(hits);
    free(cpu);
}

/* The driver's largest texture and the run's texture limit again,
 * whatever a test left. */
static int driver_texture_size(void **state)
{
    (void)state;
    st_gpu_set_texture_size(gpu, 0);
    st_gpu_set_texture_limit(gpu, pages ? 1 : 0);
    return 0;
}

static unsigned char *render(st_map *m, st_method method, st_render_params rp)
{
    int red = st_method_reduce(method);
    st_gpu_pyramid *p = make_pyramid(m, rp.opts.surface, red >= 0 ? (st_reduce)red : ST_REDUCE_GAP);
    unsigned char *px = malloc((size_t)rp.width * rp.height * 4);
    rp.opts.method = method;
    if (st_gpu_render(gpu, m, p, NULL, &rp, px, NULL))
        fail_msg("render: %s", st_error_detail());
    st_gpu_pyramid_destroy(&p);
    return px;
}

/* The cost view counts every step of every camera ray, whatever its
 * direction: from outside, from above, and with the eye inside the volume
 * between features looking at the horizon or up at an arch, on both surface
 * models, the iterations of each pixel's camera ray are those of the CPU's
 * search of the same ray (st_camera_entry), and so is what it hit. */
static void test_render_counts_every_ray(void **state)
{
    (void)state;
    const struct {
        float yaw, pitch, dist, at[3]; /* at[2] < 0: the default orbit centre */
    } cams[] = {{35, 35, 1.4f, {0, 0, -1}},       {120, 3, 0.6f, {0, 0, -1}},
                {60, 1, 0.05f, {48, 35, 0.45f}},  {200, -40, 0.03f, {30, 40, 0.15f}},
                {90, 89.5f, 1.3f, {0, 0, -1}},    {0, 5, 0.8f, {0, 0, -1}}};
    const char *scenes[] = {"arches", "default", "weave"};
    size_t pixels = 0, same = 0, rising = 0, rising_steps = 0;
    for (size_t si = 0; si < 3; si++) {
        st_map *m = NULL;
        assert_int_equal(st_scene_create(scenes[si], 97, 71, &m), ST_OK);
        for (int sf = 0; sf < 2; sf++) {
            st_pyramid *cp = NULL;
            assert_int_equal(st_pyramid_create_for(m, (st_surface)sf, ST_REDUCE_GAP, &cp), ST_OK);
            st_gpu_pyramid *gp = make_pyramid(m, (st_surface)sf, ST_REDUCE_GAP);
            for (size_t ci = 0; ci < sizeof cams / sizeof cams[0]; ci++) {
                st_render_params rp = st_render_default(120, 90);
                rp.yaw = cams[ci].yaw;
                rp.pitch = cams[ci].pitch;
                rp.dist = cams[ci].dist;
                rp.shadows = false;
                rp.view = ST_VIEW_COST;
                rp.opts.surface = (st_surface)sf;
                if (cams[ci].at[2] >= 0.0f)
                    st_render_look_at(m, &rp, cams[ci].at);
                st_gpu_target *t = NULL;
                st_gpu_target_desc d = {.width = 120, .height = 90, .format = ST_GPU_RGBA32F};
                assert_int_equal(st_gpu_target_create(gpu, &d, &t), ST_OK);
                float *px = malloc(sizeof(float) * 4 * 120 * 90);
                assert_int_equal(st_gpu_render_draw(gpu, m, gp, NULL, &rp, t, 0, 0, NULL), ST_OK);
                assert_int_equal(st_gpu_target_read(t, 0, px), ST_OK);
                size_t n_same = 0;
                for (int y = 0; y < 90; y++)
                    for (int x = 0; x < 120; x++) {
                        const float *c = px + ((size_t)y * 120 + x) * 4;
                        float o[3], dir[3];
                        st_hit h = {0};
                        /* GL's row y is row 89 - y from the top */
                        if (st_camera_entry(m, &rp, x + 0.5f, 89.5f - y, o, dir))
                            st_trace_ray(m, cp, &rp.opts, o, dir, &h);
                        bool solid = ((int)c[3] & 3) == 1;
                        n_same += (int)c[0] == h.iters && solid == h.hit;
                        if (dir[2] > 0.0f && h.iters > 0) {
                            rising++;
                            rising_steps += (size_t)c[0];
                        }
                    }
                pixels += 120 * 90;
                same += n_same;
                if (n_same * 100 < 120 * 90 * 99)
                    fail_msg("%s %s camera %zu: the GPU's camera rays match the CPU's on %zu of "
                             "%d pixels", scenes[si], st_surface_name((st_surface)sf), ci, n_same,
                             120 * 90);
                free(px);
                st_gpu_target_destroy(&t);
            }
            st_gpu_pyramid_destroy(&gp);
            st_pyramid_destroy(&cp);
        }
        st_map_destroy(&m);
    }
    print_message("the cost view: %zu of %zu pixels as the CPU counts them; %zu rising camera "
                  "rays took %zu steps\n", same, pixels, rising, rising_steps);
    assert_true(rising > 1000 && rising_steps >= rising);
}

/* Whether the ray o + t l, t > 0, passes through the box [lo, hi]. */
static bool ray_meets_box(const float o[3], const float l[3], const float lo[3], const float hi[3])
{
    float t0 = 0.0f, t1 = 1e30f;
    for (int k = 0; k < 3; k++) {
        float a = (lo[k] - o[k]) / l[k], b = (hi[k] - o[k]) / l[k];
        t0 = fmaxf(t0, fminf(a, b));
        t1 = fminf(t1, fmaxf(a, b));
    }
    return t0 < t1;
}

/* The floor: h = 0 inside the map is ground, never sky, lit and shadowed.
 * A pillar on an empty map, seen from straight above: every pixel over the
 * map off the pillar is floor, and it is in shadow exactly where the ray
 * from its floor point to the light meets the pillar (pixels whose ray
 * passes within 1.5 texels of the pillar's outline are left out). */
static void test_floor_is_ground(void **state)
{
    (void)state;
    st_map *m = NULL;
    assert_int_equal(st_map_create(64, 64, &m), ST_OK);
    for (int y = 26; y < 38; y++)
        for (int x = 26; x < 38; x++)
            tu_texel(m, x, y)[ST_R] = 1.0f;
    st_render_params rp = {.width = 128, .height = 128, .yaw = -90.0f, .pitch = 89.5f, .dist = 1.4f,
                           .light_az = 30.0f, .light_el = 25.0f, .shadows = true};
    const float deg = 3.14159265f / 180.0f, top = m->depth, e = 1.5f;
    float l[3] = {cosf(rp.light_el * deg) * cosf(rp.light_az * deg),
                  cosf(rp.light_el * deg) * sinf(rp.light_az * deg), sinf(rp.light_el * deg)};
    const float lo[3] = {26, 26, -1}, hi[3] = {38, 38, top};
    const float lo_out[3] = {26 - e, 26 - e, -1}, hi_out[3] = {38 + e, 38 + e, top + e};
    const float lo_in[3] = {26 + e, 26 + e, -1}, hi_in[3] = {38 - e, 38 - e, top - e};
    size_t n = (size_t)rp.width * rp.height;
    float *lum = malloc(n * sizeof *lum);
    signed char *want = malloc(n); /* 1 lit, 0 shadowed, -1 not judged */
    for (int sf = 0; sf < 2; sf++) {
        rp.opts.surface = (st_surface)sf;
        unsigned char *px = render(m, ST_METHOD_MAXMIN, rp);
        size_t floor = 0, sky = 0, count[2] = {0, 0};
        double sum[2] = {0, 0};
        for (size_t i = 0; i < n; i++) {
            want[i] = -1;
            float ro[3], rd[3];
            st_camera_ray(m, &rp, (float)(i % rp.width) + 0.5f, (float)(i / rp.width) + 0.5f, ro,
                          rd);
            float t = ro[2] / -rd[2], o[3] = {ro[0] + t * rd[0], ro[1] + t * rd[1], 0.0f};
            if (o[0] < 1.0f || o[1] < 1.0f || o[0] > 63.0f || o[1] > 63.0f ||
                (o[0] > 25.0f && o[0] < 39.0f && o[1] > 25.0f && o[1] < 39.0f))
                continue;
            const unsigned char *c = px + i * 4;
            bool on_floor = c[3] > 0 && c[3] < 255;
            floor += on_floor;
            sky += c[3] == 0;
            bool shadowed = ray_meets_box(o, l, lo, hi);
            if (!on_floor || ray_meets_box(o, l, lo_out, hi_out) != shadowed ||
                ray_meets_box(o, l, lo_in, hi_in) != shadowed)
                continue;
            want[i] = !shadowed;
            lum[i] = (float)(c[0] + c[1] + c[2]);
            count[want[i]]++;
            sum[want[i]] += lum[i];
        }
        double mean[2] = {sum[0] / (double)(count[0] ? count[0] : 1),
                          sum[1] / (double)(count[1] ? count[1] : 1)};
        size_t wrong = 0;
        for (size_t i = 0; i < n; i++)
            if (want[i] >= 0)
                wrong += (lum[i] > 0.5 * (mean[0] + mean[1])) != (want[i] == 1);
        print_message("%s: %zu floor pixels, %zu sky; %zu lit (mean %.0f), %zu in shadow (mean "
                      "%.0f), %zu on the wrong side\n", st_surface_name(rp.opts.surface), floor, sky,
                      count[1], mean[1], count[0], mean[0], wrong);
        assert_int_equal(sky, 0);
        assert_true(floor > 5000);
        assert_true(count[0] > 100 && count[1] > 1000);
        assert_true(mean[0] < 0.85 * mean[1]); /* ambient alone, against sun and ambient */
        assert_int_equal(wrong, 0);
        free(px);
    }
    free(lum);
    free(want);
    st_map_destroy(&m);
}

/* A sample off the pixel's centre (render --samples) is the exact ray
 * through that point: a W x H render whose rays all go a quarter pixel
 * toward the lower left equals, pixel for pixel and bit for bit, every
 * other pixel of the 2W x 2H render through the centres (GL's pixel (2i,
 * 2j)), on both surface models, from random cameras. */
static void test_jittered_rays_are_the_rays_through_their_points(void **state)
{
    (void)state;
    rng r = {77};
    const char *scenes[] = {"default", "single", "arches"};
    for (int t = 0; t < 6; t++) {
        st_map *m = NULL;
        assert_int_equal(st_scene_create(scenes[t % 3], 57, 43, &m), ST_OK);
        st_render_params big = st_render_default(2 * 41, 2 * 29), small = big;
        big.yaw = small.yaw = rng_f(&r) * 360.0f;
        big.pitch = small.pitch = 15.0f + rng_f(&r) * 60.0f;
        big.dist = small.dist = 0.8f + rng_f(&r);
        big.opts.surface = small.opts.surface = (st_surface)(t % 2);
        small.width = 41;
        small.height = 29;
        small.jitter[0] = small.jitter[1] = -0.25f;
        unsigned char *a = render(m, ST_METHOD_MAXMIN, small),
                      *b = render(m, ST_METHOD_MAXMIN, big);
        size_t differ = 0, solid = 0;
        for (int j = 0; j < 29; j++) /* rows top first: GL row 28 - j is big's 2 (28 - j) */
            for (int i = 0; i < 41; i++) {
                const unsigned char *pa = a + ((size_t)j * 41 + i) * 4;
                const unsigned char *pb = b + ((size_t)(2 * j + 1) * 82 + 2 * i) * 4;
                differ += memcmp(pa, pb, 4) != 0;
                solid += pa[3] == 255;
            }
        if (differ)
            fail_msg("%s, %s: %zu of %d pixels differ", scenes[t % 3],
                     st_surface_name(big.opts.surface), differ, 41 * 29);
        assert_true(solid > 100);
        /* and the quarter pixel moved the image: the centred render differs */
        small.jitter[0] = small.jitter[1] = 0.0f;
        unsigned char *c = render(m, ST_METHOD_MAXMIN, small);
        assert_true(memcmp(a, c, (size_t)41 * 29 * 4) != 0);
        free(a);
        free(b);
        free(c);
        st_map_destroy(&m);
    }
}

/* Seen from above (the top view), the map reads as its image does, not
 * mirrored: a block at the image's top-left is at the render's top-left,
 * one at its bottom-left at the render's bottom-left. And from the front
 * (the image's bottom edge), x runs to the right. */
static void test_render_is_not_mirrored(void **state)
{
    (void)state;
    st_map *m = NULL;
    assert_int_equal(st_map_create(64, 64, &m), ST_OK);
    for (int y = 4; y < 20; y++)
        for (int x = 4; x < 20; x++)
            tu_texel(m, x, y)[ST_R] = 0.5f; /* top-left */
    for (int y = 44; y < 60; y++)
        for (int x = 4; x < 12; x++)
            tu_texel(m, x, y)[ST_R] = 0.5f; /* bottom-left, narrower */
    st_render_params rp = {.width = 64, .height = 64, .yaw = 90.0f, .pitch = 89.9f, .dist = 1.3f,
                           .light_az = 30.0f, .light_el = 50.0f};
    for (int sf = 0; sf < 2; sf++) {
        rp.opts.surface = (st_surface)sf;
        unsigned char *px = render(m, ST_METHOD_MAXMIN, rp);
        size_t q[4] = {0}; /* solid pixels: top-left, top-right, bottom-left, bottom-right */
        for (int y = 0; y < 64; y++)
            for (int x = 0; x < 64; x++)
                q[(y >= 32) * 2 + (x >= 32)] += px[((size_t)y * 64 + x) * 4 + 3] == 255;
        print_message("%s from above: solid %zu %zu / %zu %zu\n", st_surface_name((st_surface)sf),
                      q[0], q[1], q[2], q[3]);
        assert_true(q[0] > 100 && q[2] > 30 && q[0] > 1.5 * q[2]);
        assert_true(q[1] == 0 && q[3] == 0);
        free(px);
    }
    /* the camera's frame: right is +x from the front, up is -y (row 0) from above */
    float cam[3], right[3], up[3], fwd[3];
    rp.pitch = 5.0f;
    st_camera_basis(m, &rp, cam, right, up, fwd);
    assert_true(right[0] > 0.99f && up[2] > 0.99f);
    rp.pitch = 89.9f;
    st_camera_basis(m, &rp, cam, right, up, fwd);
    assert_true(right[0] > 0.99f && up[1] < -0.99f);
    st_map_destroy(&m);
}

/* A frame whose cost follows what changed must show what a full render
 * shows: random strokes, undos, cursor moves and views, each followed by
 * updates until the frame is complete, against st_gpu_render of the same
 * view, pixel for pixel. And it must do little: nothing when nothing
 * changed, a small region for a small dab. */
static void test_frame_follows_changes(void **state)
{
    (void)state;
    static const char *const kinds[] = {"raise", "lower", "add", "carve", "smooth", "flatten"};
    rng r = {4242};
    size_t regions = 0, region_px = 0, all_px = 0, checks = 0;
    for (int trial = 0; trial < 4; trial++) {
        st_surface surface = (st_surface)(trial % 2);
        st_map *m = NULL;
        assert_int_equal(st_scene_create(trial < 2 ? "default" : "seams", 96, 80, &m), ST_OK);
        st_doc *d = NULL;
        assert_int_equal(st_doc_create(m, ST_DOC_PYR(surface, ST_REDUCE_GAP), (size_t)64 << 20, &d),
                         ST_OK);
        st_gpu_doc *gd = NULL;
        assert_int_equal(st_gpu_doc_create(gpu, d, &gd), ST_OK);
        st_frame *f = NULL;
        assert_int_equal(st_frame_create(gpu, &f), ST_OK);
        st_frame_set_samples(f, 1); /* the exact image only: test_still_view_gathers_samples */
        st_render_params rp = st_render_default(120, 90);
        rp.opts.surface = surface;
        rp.yaw = 20.0f + 70.0f * (float)trial;
        rp.light_el = 20.0f + 10.0f * (float)trial;
        size_t n = (size_t)rp.width * rp.height;
        unsigned char *got = malloc(n * 4), *want = malloc(n * 4);
        for (int step = 0; step < 14; step++) {
            int op = rng_int(&r, 0, 9);
            st_rebuild_info info = {0};
            if (op <= 5) {
                st_brush b = *st_presets_find(&presets, kinds[rng_int(&r, 0, 5)]);
                b.radius = 2.0f + 8.0f * rng_f(&r);
                b.height = 0.2f + 0.6f * rng_f(&r);
                float pts[4] = {rng_f(&r) * 96, rng_f(&r) * 80, rng_f(&r) * 96, rng_f(&r) * 80};
                assert_int_equal(st_doc_stroke(d, &b, 0, pts, 1 + (op & 1)), ST_OK);
            } else if (op == 6) {
                st_doc_undo(d);
            } else if (op == 7) {
                rp.cursor[0] = rng_f(&r) * 96, rp.cursor[1] = rng_f(&r) * 80;
                rp.cursor[3] = 3.0f + 6.0f * rng_f(&r);
            } else if (op == 8) {
                rp.yaw += 15.0f;
            }
            assert_int_equal(st_doc_rebuild(d, &info), ST_OK);
            if (info.tiles)
                st_frame_map_changed(f, info.bounds);
            st_gpu_pyramid *p = gd->pyr[st_pyr_of(surface, ST_REDUCE_GAP)];
            st_frame_info fi;
            int updates = 0;
            do {
                assert_int_equal(st_frame_update(f, st_doc_map(d), p, NULL, &rp, 5.0, &fi),
                                 ST_OK);
                if (updates == 0 && fi.drawn && fi.level == 0 && !st_rect_empty(fi.pixels)) {
                    regions++;
                    region_px += (size_t)(fi.pixels.x1 - fi.pixels.x0) *
                                 (size_t)(fi.pixels.y1 - fi.pixels.y0);
                    all_px += n;
                }
                updates++;
            } while (!fi.complete && updates < 100);
            assert_true(fi.complete);
            /* complete and unchanged: nothing more to draw */
            assert_int_equal(st_frame_update(f, st_doc_map(d), p, NULL, &rp, 5.0, &fi), ST_OK);
            assert_false(fi.drawn);
            assert_int_equal(st_frame_read(f, got), ST_OK);
            assert_int_equal(st_gpu_render(gpu, st_doc_map(d), p, NULL, &rp, want, NULL), ST_OK);
            /* st_frame_read is bottom row first, st_gpu_render top row first */
            size_t differ = 0;
            for (int y = 0; y < rp.height; y++)
                differ += memcmp(got + (size_t)y * rp.width * 4,
                                 want + (size_t)(rp.height - 1 - y) * rp.width * 4,
                                 (size_t)rp.width * 4) != 0;
            if (differ)
                fail_msg("%s trial %d step %d (op %d): %zu rows differ from a full render",
                         st_surface_name(surface), trial, step, op, differ);
            checks++;
        }
        free(got);
        free(want);
        st_frame_destroy(&f);
        st_gpu_doc_destroy(&gd);
        st_doc_destroy(&d);
    }
    print_message("%zu frames identical to a full render; %zu partial redraws covered %.1f%% of "
                  "their views\n", checks, regions, 100.0 * (double)region_px / (double)(all_px ? all_px : 1));
    assert_true(regions > 10);
    assert_true(region_px * 2 < all_px); /* a dab's redraw is well under half the view */
}

/* A still view gathers samples: once complete, its updates add one sample a
 * pixel at a time, each an exact search of rays moved within the pixel by
 * the Halton (2, 3) points, until ST_FRAME_SAMPLES, and then draw nothing.
 * The image is the mean in linear light of st_gpu_render's images of the
 * same jitters (the first at the pixels' centres), within 1 LSB; a change
 * (the cursor) shows the exact image again, pixel for pixel, and gathers
 * anew. */
static void test_still_view_gathers_samples(void **state)
{
    (void)state;
    const char *scenes[] = {"default", "arches"};
    size_t pixels = 0, close = 0, smoothed = 0;
    for (int k = 0; k < 4; k++) {
        st_surface surface = (st_surface)(k % 2);
        st_map *m = NULL;
        assert_int_equal(st_scene_create(scenes[k / 2], 97, 71, &m), ST_OK);
        st_gpu_pyramid *p = make_pyramid(m, surface, ST_REDUCE_GAP);
        st_frame *f = NULL;
        assert_int_equal(st_frame_create(gpu, &f), ST_OK);
        st_render_params rp = st_render_default(120, 90);
        rp.opts.surface = surface;
        rp.yaw = 30.0f + 80.0f * (float)k;
        size_t n = (size_t)rp.width * rp.height;
        st_frame_info fi;
        int updates = 0, finished = 0, last = 0;
        do {
            assert_int_equal(st_frame_update(f, m, p, NULL, &rp, 5.0, &fi), ST_OK);
            /* the samples count up, one at a time */
            if (fi.complete) {
                assert_true(fi.samples == last || fi.samples == last + 1 || last == 0);
                finished += fi.samples > last && last > 0;
                last = fi.samples;
            }
            updates++;
        } while (!fi.settled && updates < 2000);
        assert_true(fi.settled);
        assert_int_equal(fi.samples, ST_FRAME_SAMPLES);
        assert_int_equal(finished, ST_FRAME_SAMPLES - 1);
        assert_int_equal(st_frame_update(f, m, p, NULL, &rp, 5.0, &fi), ST_OK);
        assert_false(fi.drawn); /* settled: nothing more */
        unsigned char *got = malloc(n * 4), *one = malloc(n * 4);
        double *sum = calloc(n * 4, sizeof *sum);
        assert_int_equal(st_frame_read(f, got), ST_OK);
        unsigned char *exact = malloc(n * 4);
        for (int s = 0; s < ST_FRAME_SAMPLES; s++) {
            st_render_params r = rp;
            r.jitter[0] = s ? st_halton(s, 2) - 0.5f : 0.0f;
            r.jitter[1] = s ? st_halton(s, 3) - 0.5f : 0.0f;
            assert_int_equal(st_gpu_render(gpu, m, p, NULL, &r, one, NULL), ST_OK);
            if (s == 0)
                memcpy(exact, one, n * 4);
            for (size_t i = 0; i < n * 4; i++)
                sum[i] += i % 4 == 3 ? one[i] / 255.0 : pow(one[i] / 255.0, 2.2);
        }
        for (int y = 0; y < rp.height; y++)
            for (int x = 0; x < rp.width; x++) {
                /* st_frame_read is bottom row first, st_gpu_render top row first */
                size_t g = ((size_t)y * rp.width + x) * 4,
                       w = ((size_t)(rp.height - 1 - y) * rp.width + x) * 4;
                int off = 0;
                for (int c = 0; c < 4; c++) {
                    double mean = sum[w + c] / ST_FRAME_SAMPLES;
                    double want = 255.0 * (c == 3 ? mean : pow(mean, 1.0 / 2.2));
                    int d = abs((int)lround(want) - (int)got[g + c]);
                    off = d > off ? d : off;
                }
                close += off <= 1;
                smoothed += memcmp(got + g, exact + w, 4) != 0;
                pixels++;
            }
        /* a change shows the exact image again, and gathers anew */
        rp.cursor[0] = 40.0f, rp.cursor[1] = 30.0f, rp.cursor[3] = 6.0f;
        assert_int_equal(st_frame_update(f, m, p, NULL, &rp, 5.0, &fi), ST_OK);
        assert_true(fi.drawn && fi.complete && fi.samples == 1);
        assert_int_equal(st_frame_read(f, got), ST_OK);
        assert_int_equal(st_gpu_render(gpu, m, p, NULL, &rp, exact, NULL), ST_OK);
        for (int y = 0; y < rp.height; y++)
            assert_memory_equal(got + (size_t)y * rp.width * 4,
                                exact + (size_t)(rp.height - 1 - y) * rp.width * 4,
                                (size_t)rp.width * 4);
        assert_int_equal(st_frame_update(f, m, p, NULL, &rp, 1e9, &fi), ST_OK);
        assert_true(fi.samples == 2 && !fi.settled);
        free(got);
        free(one);
        free(exact);
        free(sum);
        st_frame_destroy(&f);
        st_gpu_pyramid_destroy(&p);
        st_map_destroy(&m);
    }
    print_message("still views: %zu of %zu pixels within 1 LSB of the mean of %d renders; %zu "
                  "differ from the one exact sample\n",
                  close, pixels, ST_FRAME_SAMPLES, smoothed);
    assert_true(close * 1000 >= pixels * 999);
    assert_true(smoothed * 100 > pixels); /* the edges are smoothed */
}

static void test_render_hits_solid_and_background(void **state)
{
    (void)state;
    /* solid on the left half of the map, nothing on the right */
    st_map *m = NULL;
    assert_int_equal(st_map_create(64, 64, &m), ST_OK);
    for (int y = 0; y < 64; y++)
        for (int x = 0; x < 32; x++)
            tu_texel(m, x, y)[ST_R] = 0.3f + 0.004f * (float)(x + y);
    st_render_params rp = {.width = 96, .height = 96, .yaw = 90.0f, .pitch = 89.5f, .dist = 1.6f,
                           .light_az = 30.0f, .light_el = 50.0f, .shadows = true};
    for (int k = 0; k < 8; k++) {
        int mi = k % 4;
        rp.opts.surface = (st_surface)(k / 4);
        unsigned char *px = render(m, (st_method)mi, rp);
        size_t left_hit = 0, left = 0, right_bg = 0, right = 0, colours = 0;
        unsigned last = 0;
        for (int y = 20; y < 76; y++)
            for (int x = 20; x < 76; x++) {
                const unsigned char *c = px + ((size_t)y * 96 + x) * 4;
                unsigned rgb = (unsigned)c[0] << 16 | (unsigned)c[1] << 8 | c[2];
                colours += rgb != last;
                last = rgb;
                if (x < 44) {
                    left++;
                    left_hit += c[3] == 255;
                } else if (x > 52) {
                    right++;
                    right_bg += c[3] > 0 && c[3] < 255; /* the floor */
                }
            }
        /* looking straight down, the map as its image reads: x to the right */
        if (left_hit * 100 < left * 99 || right_bg * 100 < right * 99)
            fail_msg("%s %s: left %zu of %zu hit, right %zu of %zu floor",
                     st_surface_name(rp.opts.surface), st_method_name((st_method)mi), left_hit, left,
                     right_bg, right);
        assert_true(colours > 50); /* shaded, not flat */
        free(px);
    }
    st_map_destroy(&m);
}

static void test_render_shows_naive_holes(void **state)
{
    (void)state;
    st_map *m = NULL;
    assert_int_equal(st_scene_create("seams", 192, 192, &m), ST_OK);
    st_render_params rp = {.width = 256, .height = 256, .yaw = 30.0f, .pitch = 50.0f, .dist = 1.2f,
                           .light_az = 150.0f, .light_el = 40.0f, .shadows = false,
                           .opts.surface = ST_SURFACE_COLUMNS};
    unsigned char *naive = render(m, ST_METHOD_MAXMIN_NAIVE, rp);
    unsigned char *paper = render(m, ST_METHOD_MAXMIN_PAPER, rp);
    unsigned char *mm = render(m, ST_METHOD_MAXMIN, rp);
    size_t holes = 0, filled_by_naive = 0, differ = 0, n = (size_t)rp.width * rp.height;
    for (size_t i = 0; i < n; i++) {
        /* alpha: 255 on solid, 128 on the floor, 0 off the map */
        holes += naive[4 * i + 3] != 255 && paper[4 * i + 3] == 255;
        filled_by_naive += naive[4 * i + 3] == 255 && paper[4 * i + 3] != 255;
        differ += paper[4 * i + 3] != mm[4 * i + 3];
    }
    print_message("seams render: %zu background pixels in maxmin-naive that maxmin-paper fills; "
                  "maxmin and maxmin-paper differ on %zu of %zu\n", holes, differ, n);
    assert_true(holes > 20);
    assert_int_equal(filled_by_naive, 0);
    assert_true(differ * 1000 <= n);
    free(naive);
    free(paper);
    free(mm);
    st_map_destroy(&m);
}

/* Stages reported through the progress hook. */
typedef struct stages {
    int read_back, map_back, cpu_builds;
} stages;
static stages stages_seen;

static void count_stages(void *user, st_progress_event ev, const char *what, double done,
                         double seconds)
{
    (void)done;
    (void)seconds;
    stages *s = user;
    if (ev != ST_PROGRESS_BEGIN)
        return;
    s->read_back += strcmp(what, "reading the pyramid back from the GPU") == 0;
    s->map_back += strcmp(what, "reading the map back from the GPU") == 0;
    s->cpu_builds += strncmp(what, "building the gap", 16) == 0 ||
                     strncmp(what, "building the paper", 18) == 0;
}

/* A document whose pyramids are built once, on the GPU, and read back when
 * the CPU first needs them: the same bits as the CPU's own build, on every
 * scene and every pyramid, and still after strokes and their incremental
 * rebuilds. */
static void test_doc_pyramids_read_back_from_gpu(void **state)
{
    (void)state;
    for (int s = 0; st_scene_names[s]; s++)
        for (int k = 0; k < ST_PYR_KINDS; k++) {
            st_surface sf = st_pyr_surface((st_pyr)k);
            st_reduce r = st_pyr_reduce((st_pyr)k);
            st_map *m = NULL;
            assert_int_equal(st_scene_create(st_scene_names[s], 77, 50, &m), ST_OK);
            st_doc *d = NULL;
            assert_int_equal(st_doc_create(m, ST_DOC_PYR(sf, r) | ST_DOC_UNBUILT, (size_t)16 << 20,
                                           &d),
                             ST_OK);
            assert_int_equal(st_doc_unbuilt(d), ST_DOC_PYR(sf, r));
            st_gpu_doc *gd = NULL;
            assert_int_equal(st_gpu_doc_create(gpu, d, &gd), ST_OK);
            /* nothing read back until the CPU needs the pyramid, then read
             * back, never built on the CPU */
            stages_seen = (stages){0};
            st_progress_hook(count_stages, &stages_seen);
            assert_int_equal(st_doc_rebuild(d, NULL), ST_OK); /* nothing to reduce */
            assert_int_equal(st_doc_unbuilt(d), ST_DOC_PYR(sf, r));
            st_doc_build_pyramids(d);
            assert_int_equal(st_doc_unbuilt(d), 0);
            assert_int_equal(stages_seen.read_back, 1);
            assert_int_equal(stages_seen.cpu_builds, 0);
            for (int pass = 0; pass < 2; pass++) {
                if (pass == 1) { /* a stroke that adds a block, then its rebuild */
                    st_brush b = *st_presets_find(&presets, "carve");
                    b.radius = 6.0f;
                    float pts[4] = {5, 5, 60, 40};
                    assert_int_equal(st_doc_stroke(d, &b, 0, pts, 2), ST_OK);
                    assert_int_equal(st_doc_rebuild(d, NULL), ST_OK);
                }
                st_pyramid *ref = NULL;
                assert_int_equal(st_pyramid_create_for(st_doc_map(d), sf, r, &ref), ST_OK);
                if (st_pyramid_compare(st_doc_pyramid(d, st_pyr_of(sf, r)), ref))
                    fail_msg("%s, %s %s, pass %d: %s", st_scene_names[s], st_surface_name(sf),
                             st_reduce_name(r), pass, st_error_detail());
                assert_int_equal(st_gpu_pyramid_check(gd->pyr[st_pyr_of(sf, r)], st_doc_map(d)),
                                 ST_OK);
                st_pyramid_destroy(&ref);
            }
            /* the other three pyramids asked for later (a view switched on):
             * allocated, made on the GPU by the mirror's sync, read back at
             * the next edit */
            unsigned all = ST_DOC_COLUMNS_GAP | ST_DOC_COLUMNS_PAPER | ST_DOC_SMOOTH_GAP |
                           ST_DOC_SMOOTH_PAPER;
            stages_seen = (stages){0}; /* the references above were built on the CPU */
            assert_int_equal(st_doc_want(d, all | ST_DOC_UNBUILT), ST_OK);
            assert_int_equal(st_doc_unbuilt(d), all & ~ST_DOC_PYR(sf, r));
            assert_int_equal(st_gpu_doc_sync(gd), ST_OK);
            assert_int_equal(st_doc_unbuilt(d), all & ~ST_DOC_PYR(sf, r));
            float pts[2] = {30, 20}; /* an edit reads them back first */
            assert_int_equal(st_doc_stroke(d, st_presets_find(&presets, "raise"), 0, pts, 1),
                             ST_OK);
            assert_int_equal(st_doc_unbuilt(d), 0);
            assert_int_equal(st_doc_rebuild(d, NULL), ST_OK);
            assert_int_equal(stages_seen.read_back, 3);
            assert_int_equal(stages_seen.cpu_builds, 0);
            st_progress_hook(NULL, NULL);
            int q = doc_pyramid_differing(d);
            if (q >= 0)
                fail_msg("%s, wanted later %d: %s", st_scene_names[s], q, st_error_detail());
            st_gpu_doc_destroy(&gd);
            st_doc_destroy(&d);
        }
}

/* The map of a document that lets its texels go (st_gpu_doc_create_releasing)
 * comes back from the GPU bit for bit, only when something reads or edits
 * it: height fields (one channel on the CPU and the GPU), maps of one block
 * (two: R, G, and RG32F texels on the GPU), and of two, at odd sizes, in both surface
 * models. A stroke after it ends where the same stroke ends on a document
 * that never let go, on the CPU and on the GPU. */
static void test_doc_texels_come_back_from_gpu(void **state)
{
    (void)state;
    rng rg = {4242};
    for (int trial = 0; trial < 6; trial++) {
        int w = 2 * rng_int(&rg, 10, 60) + 1, h = 2 * rng_int(&rg, 5, 40) + 1;
        int kind = trial % 3; /* height field, one block, two blocks */
        st_surface sf = (st_surface)(trial / 3);
        st_map *m = NULL;
        if (kind == 0) {
            assert_int_equal(st_scene_create("single", w, h, &m), ST_OK);
        } else {
            m = random_map(&rg, w, h, 2);
            assert_non_null(m);
            if (kind == 1)
                tu_keep_channels(m, 2); /* block 2 gone */
            st_map_narrow(m); /* stored in two channels, as a load would */
            assert_int_equal(m->ch, kind == 1 ? 2 : 4);
        }
        st_map *m2 = NULL;
        assert_int_equal(st_map_clone(m, &m2), ST_OK);
        st_doc *d = NULL, *kept = NULL;
        unsigned want = ST_DOC_PYR(sf, ST_REDUCE_GAP);
        assert_int_equal(st_doc_create(m, want | ST_DOC_UNBUILT, (size_t)16 << 20, &d), ST_OK);
        assert_int_equal(st_doc_create(m2, want, (size_t)16 << 20, &kept), ST_OK);
        st_gpu_doc *gd = NULL;
        stages_seen = (stages){0};
        st_progress_hook(count_stages, &stages_seen);
        assert_int_equal(st_gpu_doc_create_releasing(gpu, d, &gd), ST_OK);
        assert_true(st_doc_texels_away(d));
        assert_null(st_doc_map(d)->px);
        if (sf == ST_SURFACE_COLUMNS)
            assert_null(st_doc_pyramid(d, st_pyr_of(sf, ST_REDUCE_GAP))->lv[0].px);
        /* what reads neither the map nor the pyramid lets them stay away */
        assert_false(st_doc_undo(d));
        assert_false(st_doc_redo(d));
        assert_int_equal(st_doc_rebuild(d, NULL), ST_OK);
        assert_true(st_doc_texels_away(d));
        /* the pyramid comes back from the GPU without the texels */
        assert_int_equal(st_doc_build_pyramids(d), ST_OK);
        assert_true(st_doc_texels_away(d));
        assert_int_equal(stages_seen.map_back, 0);
        assert_int_equal(stages_seen.cpu_builds, 0);
        /* then the texels, once */
        assert_int_equal(st_doc_texels(d), ST_OK);
        assert_int_equal(st_doc_texels(d), ST_OK);
        assert_int_equal(stages_seen.map_back, 1);
        st_progress_hook(NULL, NULL);
        assert_false(st_doc_texels_away(d));
        assert_int_equal(st_doc_map(d)->ch, st_doc_map(kept)->ch);
        if (!tu_same_texels(st_doc_map(d), st_doc_map(kept)))
            fail_msg("trial %d (%dx%d, kind %d): the map came back changed", trial, w, h, kind);
        if (sf == ST_SURFACE_COLUMNS)
            assert_ptr_equal(st_doc_pyramid(d, st_pyr_of(sf, ST_REDUCE_GAP))->lv[0].px,
                             st_doc_map(d)->px);
        st_pyr gap = st_pyr_of(sf, ST_REDUCE_GAP);
        assert_int_equal(st_pyramid_compare(st_doc_pyramid(d, gap), st_doc_pyramid(kept, gap)),
                         ST_OK);
        /* a stroke that adds a block, on both documents */
        st_brush b = *st_presets_find(&presets, "add");
        b.radius = 4.0f;
        b.height = 0.8f;
        float pts[4] = {2, 2, (float)w - 3, (float)h - 3};
        assert_int_equal(st_doc_stroke(d, &b, 0, pts, 2), ST_OK);
        assert_int_equal(st_doc_stroke(kept, &b, 0, pts, 2), ST_OK);
        assert_int_equal(st_doc_map(d)->ch, 4); /* the stroke widened both maps alike */
        assert_int_equal(st_doc_map(kept)->ch, 4);
        assert_int_equal(st_doc_rebuild(d, NULL), ST_OK);
        assert_int_equal(st_doc_rebuild(kept, NULL), ST_OK);
        if (memcmp(st_doc_map(d)->px, st_doc_map(kept)->px,
                   (size_t)w * (size_t)h * 4 * sizeof(float)))
            fail_msg("trial %d: the stroke ends elsewhere", trial);
        int q = doc_pyramid_differing(d);
        if (q >= 0)
            fail_msg("trial %d, pyramid %d: %s", trial, q, st_error_detail());
        assert_int_equal(st_gpu_pyramid_check(gd->pyr[st_pyr_of(sf, ST_REDUCE_GAP)], st_doc_map(d)),
                         ST_OK);
        st_gpu_doc_destroy(&gd);
        st_doc_destroy(&d);
        st_doc_destroy(&kept);
    }
}

/* What lives only on the GPU comes back in bands of rows, a few at a time
 * (st_doc_fill_some, as the editor does between frames): the texels first,
 * then each pyramid, level by level. Whether the bands run to the end, or a
 * read-back that cannot wait (an edit, the measure) brings the rest, the CPU
 * ends with the bits of a full read-back; the bands report no stage, and
 * nothing is built on the CPU. */
static void test_doc_fills_in_bands(void **state)
{
    (void)state;
    rng rg = {777};
    for (int trial = 0; trial < 12; trial++) {
        int w = rng_int(&rg, 20, 260), h = rng_int(&rg, 20, 180);
        st_surface sf = (st_surface)(trial % 2);
        st_map *m = NULL, *ref = NULL;
        if (trial % 3 == 2) /* a height field: one channel on the GPU */
            assert_int_equal(st_scene_create("single", w, h, &m), ST_OK);
        else
            m = random_map(&rg, w, h, 2);
        assert_non_null(m);
        assert_int_equal(st_map_clone(m, &ref), ST_OK);
        st_doc *d = NULL;
        unsigned two = ST_DOC_PYR(sf, ST_REDUCE_GAP) | ST_DOC_PYR(sf, ST_REDUCE_PAPER);
        assert_int_equal(st_doc_create(m, two | ST_DOC_UNBUILT, (size_t)16 << 20, &d), ST_OK);
        st_gpu_doc *gd = NULL;
        assert_int_equal(st_gpu_doc_create_releasing(gpu, d, &gd), ST_OK);
        assert_true(st_doc_texels_away(d));
        stages_seen = (stages){0};
        st_progress_hook(count_stages, &stages_seen);
        size_t budget = (size_t)w * 16 * (size_t)rng_int(&rg, 1, 30); /* a few rows a call */
        /* every third trial runs the bands to their end, which must come:
         * each call that says there is more has read a band */
        int calls = trial % 3 == 0 ? 1 << 20 : rng_int(&rg, 1, 60), made = 0;
        bool done = false;
        while (!done && made < calls) {
            done = st_doc_fill_some(d, budget);
            made++;
        }
        assert_true(done || trial % 3 != 0);
        assert_int_equal(stages_seen.map_back + stages_seen.read_back, 0);
        assert_int_equal(st_doc_stats(d)->fills_failed, 0);
        /* what is left comes back whole, when it is needed: each pyramid
         * left in a stage of its own */
        bool left_texels = st_doc_texels_away(d);
        int left_pyramids = !!(st_doc_unbuilt(d) & ST_DOC_PYR(sf, ST_REDUCE_GAP)) +
                            !!(st_doc_unbuilt(d) & ST_DOC_PYR(sf, ST_REDUCE_PAPER));
        assert_true(!done || (!left_texels && !left_pyramids));
        assert_int_equal(st_doc_build_pyramids(d), ST_OK);
        assert_int_equal(st_doc_texels(d), ST_OK);
        assert_int_equal(stages_seen.map_back, left_texels ? 1 : 0);
        assert_int_equal(stages_seen.read_back, left_pyramids);
        assert_int_equal(stages_seen.cpu_builds, 0);
        assert_true(st_doc_fill_some(d, budget));
        st_progress_hook(NULL, NULL);
        assert_int_equal(st_doc_map(d)->ch, ref->ch);
        if (!tu_same_texels(st_doc_map(d), ref))
            fail_msg("trial %d (%dx%d, %d calls): the map came back changed", trial, w, h, made);
        int q = doc_pyramid_differing(d);
        if (q >= 0)
            fail_msg("trial %d (%dx%d, %d calls), pyramid %d: %s", trial, w, h, made, q,
                     st_error_detail());
        if (sf == ST_SURFACE_COLUMNS)
            assert_ptr_equal(st_doc_pyramid(d, st_pyr_of(sf, ST_REDUCE_GAP))->lv[0].px,
                             st_doc_map(d)->px);
        st_gpu_doc_destroy(&gd);
        st_doc_destroy(&d);
        st_map_destroy(&ref);
    }
}

/* Twins come and go with the pyramids a view asks for; texels that only
 * the twins hold come back before the last of those goes. A document with
 * an edit keeps its texels. */
static void test_doc_texels_survive_a_change_of_pyramids(void **state)
{
    (void)state;
    for (int sf = 0; sf < 2; sf++) {
        st_map *m = NULL, *ref = NULL;
        assert_int_equal(st_scene_create("seams", 61, 43, &m), ST_OK);
        assert_int_equal(st_map_clone(m, &ref), ST_OK);
        st_doc *d = NULL;
        assert_int_equal(st_doc_create(m, ST_DOC_PYR(sf, ST_REDUCE_GAP) | ST_DOC_UNBUILT,
                                       (size_t)16 << 20, &d),
                         ST_OK);
        st_gpu_doc *gd = NULL;
        assert_int_equal(st_gpu_doc_create_releasing(gpu, d, &gd), ST_OK);
        assert_true(st_doc_texels_away(d));
        /* the other surface model only: its twin is made of the texels, and
         * the only twin that held them goes */
        unsigned other = ST_DOC_PYR(1 - sf, ST_REDUCE_GAP);
        assert_int_equal(st_doc_want(d, other | ST_DOC_UNBUILT), ST_OK);
        assert_int_equal(st_gpu_doc_sync(gd), ST_OK);
        assert_false(st_doc_texels_away(d));
        assert_null(gd->pyr[st_pyr_of(sf, ST_REDUCE_GAP)]);
        assert_int_equal(memcmp(st_doc_map(d)->px, ref->px, 61 * 43 * 4 * sizeof(float)), 0);
        assert_int_equal(st_doc_build_pyramids(d), ST_OK);
        int q = doc_pyramid_differing(d);
        if (q >= 0)
            fail_msg("surface %d, pyramid %d: %s", sf, q, st_error_detail());
        /* with an edit, a new mirror lets nothing go */
        st_gpu_doc_destroy(&gd);
        float pts[2] = {30, 20};
        assert_int_equal(st_doc_stroke(d, st_presets_find(&presets, "raise"), 0, pts, 1), ST_OK);
        assert_int_equal(st_doc_rebuild(d, NULL), ST_OK);
        assert_int_equal(st_gpu_doc_create_releasing(gpu, d, &gd), ST_OK);
        assert_false(st_doc_texels_away(d));
        st_gpu_doc_destroy(&gd);
        st_doc_destroy(&d);
        /* nor with an edit whose undo step the cap dropped */
        st_map *m2 = NULL;
        assert_int_equal(st_map_clone(ref, &m2), ST_OK);
        assert_int_equal(st_doc_create(m2, ST_DOC_PYR(sf, ST_REDUCE_GAP), 1, &d), ST_OK);
        size_t dropped = 0;
        assert_int_equal(st_doc_stroke_begin(d, st_presets_find(&presets, "raise"), 0), ST_OK);
        st_doc_stroke_point(d, 30, 20);
        assert_int_equal(st_doc_stroke_end(d, &dropped), ST_OK);
        assert_int_equal(st_doc_rebuild(d, NULL), ST_OK);
        assert_int_equal(st_history_undo_count(st_doc_history(d)), 0);
        assert_true(dropped > 0);
        assert_int_equal(st_gpu_doc_create_releasing(gpu, d, &gd), ST_OK);
        assert_false(st_doc_texels_away(d));
        st_gpu_doc_destroy(&gd);
        st_doc_destroy(&d);
        st_map_destroy(&ref);
    }
}

/* Tests of what a GPU in system memory (llvmpipe) takes of it stop here on
 * a GPU with memory of its own. */
static void skip_own_memory(void)
{
    print_message("skipped: this GPU keeps its textures in memory of its own\n");
    skip();
}

/* STRATA_MEMORY_FREE_MIB, the stand-in for free memory, set to `mib`. */
static void free_mib(size_t mib)
{
    char v[32];
    snprintf(v, sizeof v, "%zu", mib);
    setenv("STRATA_MEMORY_FREE_MIB", v, 1);
}

/* llvmpipe keeps textures in system memory: what a GPU pyramid will take of
 * it is what its textures take, for random maps of each depth, both models
 * and reductions, with and without an atlas, whole and in pages. */
static void test_host_bytes_are_the_textures(void **state)
{
    (void)state;
    if (!st_gpu_get_info(gpu)->host_memory)
        skip_own_memory();
    rng r = {77};
    for (int it = 0; it < 24; it++) {
        int w = rng_int(&r, 1, 128), h = rng_int(&r, 1, 128), keep = (int[]){1, 2, 4}[it % 3];
        st_map *m = random_map(&r, w, h, 2);
        tu_keep_channels(m, keep);
        st_map_narrow(m);
        bool small = it % 4 == 3;
        if (small)
            st_gpu_set_texture_size(gpu, 64);
        st_gpu_pyramid_desc d = {.surface = (st_surface)(it % 2), .reduce = (st_reduce)(it / 2 % 2),
                                 .display = it % 5 == 0, .no_atlas = it % 7 == 0 || no_atlas};
        st_gpu_pyramid *p = NULL;
        size_t est = st_gpu_pyramid_host_bytes(gpu, m, &d);
        int rc = st_gpu_pyramid_create(gpu, m, &d, &p);
        st_gpu_set_texture_size(gpu, 0);
        if (rc)
            fail_msg("%dx%d: %s", w, h, st_error_detail());
        st_gpu_pyramid_info info;
        st_gpu_pyramid_get_info(p, &info);
        /* the estimate takes every channel the map stores as needed */
        if (info.texels == m->ch)
            assert_int_equal(est, st_gpu_pyramid_bytes(p));
        else
            assert_true(est > st_gpu_pyramid_bytes(p));
        /* the textures: the map copy or level 0 in the texels' channels,
         * the other levels in the store's, and the atlas */
        size_t sum = 0;
        for (int k = 0, lw = w, lh = h; k < info.levels; k++, lw = (lw + 1) / 2, lh = (lh + 1) / 2)
            sum += (size_t)lw * lh * sizeof(float) *
                   (size_t)(k == 0 && d.surface == ST_SURFACE_COLUMNS ? info.texels : info.store);
        if (d.surface == ST_SURFACE_SMOOTH)
            sum += (size_t)w * h * sizeof(float) * (size_t)info.texels;
        if (info.atlas)
            assert_true(st_gpu_pyramid_bytes(p) > sum);
        else
            assert_int_equal(st_gpu_pyramid_bytes(p), sum);
        st_gpu_pyramid_destroy(&p);
        st_map_destroy(&m);
    }
}

/* STRATA_MEMORY_FREE_MIB as the memory free: a pyramid whose textures do
 * not fit is refused before anything is made, with what it needs; one
 * that fits is made. */
static void test_pyramid_refused_past_free_memory(void **state)
{
    (void)state;
    if (!st_gpu_get_info(gpu)->host_memory)
        skip_own_memory();
    st_map *m = NULL;
    assert_int_equal(st_scene_create("default", 700, 600, &m), ST_OK);
    st_gpu_pyramid_desc d = {.surface = ST_SURFACE_SMOOTH};
    size_t need = st_gpu_pyramid_host_bytes(gpu, m, &d);
    assert_true(need > ((size_t)8 << 20));
    free_mib(need / ((size_t)1 << 20));
    st_gpu_pyramid *p = NULL;
    assert_int_equal(st_gpu_pyramid_create(gpu, m, &d, &p), ST_ERR_NOMEM);
    assert_null(p);
    assert_non_null(strstr(st_error_detail(), "the gap pyramid of the smooth model on the GPU"));
    assert_non_null(strstr(st_error_detail(), "is free"));
    free_mib(need / ((size_t)1 << 20) + 1);
    assert_int_equal(st_gpu_pyramid_create(gpu, m, &d, &p), ST_OK);
    st_gpu_pyramid_destroy(&p);
    /* the releasing create keeps the texels when it refuses */
    free_mib(need / ((size_t)1 << 20) - 1);
    assert_int_equal(st_gpu_pyramid_create_releasing(gpu, m, &d, &p), ST_ERR_NOMEM);
    assert_non_null(m->px);
    unsetenv("STRATA_MEMORY_FREE_MIB");
    st_map_destroy(&m);
}

/* A document refuses a pyramid that does not fit with its GPU mirror and
 * the texels that must come back for it, and then changes nothing: the
 * pyramids it keeps, its mirror and its texels away stay as they were. */
static void test_doc_refuses_what_does_not_fit(void **state)
{
    (void)state;
    if (!st_gpu_get_info(gpu)->host_memory)
        skip_own_memory();
    st_map *m = NULL;
    assert_int_equal(st_scene_create("default", 640, 512, &m), ST_OK);
    size_t map_bytes = (size_t)m->w * m->h * (size_t)m->ch * sizeof(float);
    size_t cpu = st_pyramid_bytes_for(m->w, m->h, m->ch);
    st_gpu_pyramid_desc twin = {.surface = ST_SURFACE_SMOOTH, .reduce = ST_REDUCE_PAPER,
                                .display = true};
    size_t alone = st_gpu_pyramid_host_bytes(gpu, m, &twin);
    st_doc *d = NULL;
    assert_int_equal(st_doc_create(m, ST_DOC_SMOOTH_GAP | ST_DOC_UNBUILT, (size_t)16 << 20, &d),
                     ST_OK);
    st_gpu_doc *gd = NULL;
    assert_int_equal(st_gpu_doc_create_releasing(gpu, d, &gd), ST_OK);
    assert_true(st_doc_texels_away(d));
    /* beside the gap pyramid's twin, the paper pyramid's shares its map
     * copy and level 0 */
    twin.share = gd->pyr[ST_PYR_SMOOTH_GAP];
    size_t gpu_need = st_gpu_pyramid_host_bytes(gpu, m, &twin);
    assert_int_equal(alone - gpu_need, st_gpu_target_bytes(twin.share->map) +
                                           st_gpu_target_bytes(twin.share->lv[0]));
    /* the paper pyramid needs its own levels and its twin's textures, and
     * the texels back; the unbuilt gap pyramid's levels are not filled yet */
    size_t need = cpu + gpu_need + map_bytes + cpu;
    free_mib((need - 1) >> 20);
    assert_int_equal(st_doc_want(d, ST_DOC_SMOOTH_GAP | ST_DOC_SMOOTH_PAPER | ST_DOC_UNBUILT),
                     ST_ERR_NOMEM);
    assert_non_null(strstr(st_error_detail(), "the paper pyramid of the smooth model needs"));
    assert_int_equal(st_doc_pyramids(d), ST_DOC_SMOOTH_GAP);
    assert_true(st_doc_texels_away(d));
    assert_int_equal(st_gpu_doc_sync(gd), ST_OK);
    assert_non_null(gd->pyr[ST_PYR_SMOOTH_GAP]);
    assert_null(gd->pyr[ST_PYR_SMOOTH_PAPER]);
    /* with a mebibyte more, it is made */
    free_mib((need >> 20) + 1);
    assert_int_equal(st_doc_want(d, ST_DOC_SMOOTH_GAP | ST_DOC_SMOOTH_PAPER | ST_DOC_UNBUILT),
                     ST_OK);
    assert_int_equal(st_gpu_doc_sync(gd), ST_OK);
    unsetenv("STRATA_MEMORY_FREE_MIB");
    assert_non_null(gd->pyr[ST_PYR_SMOOTH_PAPER]);
    assert_int_equal(st_doc_build_pyramids(d), ST_OK);
    int q = doc_pyramid_differing(d);
    if (q >= 0)
        fail_msg("pyramid %d: %s", q, st_error_detail());
    /* both reductions of the other model at once: the paper twin is counted
     * as sharing with the gap twin made just before it */
    st_gpu_pyramid_desc cg = {.surface = ST_SURFACE_COLUMNS, .display = true};
    st_gpu_pyramid_desc cp = {.surface = ST_SURFACE_COLUMNS, .reduce = ST_REDUCE_PAPER,
                              .display = true};
    size_t pair = 2 * cpu + st_gpu_pyramid_host_bytes(gpu, st_doc_map(d), &cg) +
                  st_gpu_pyramid_host_bytes_above(gpu, st_doc_map(d), &cp);
    assert_true(st_gpu_pyramid_host_bytes_above(gpu, st_doc_map(d), &cp) <
                st_gpu_pyramid_host_bytes(gpu, st_doc_map(d), &cp));
    unsigned all = ST_DOC_SMOOTH_GAP | ST_DOC_SMOOTH_PAPER | ST_DOC_COLUMNS_GAP | ST_DOC_COLUMNS_PAPER;
    free_mib((pair - 1) >> 20);
    assert_int_equal(st_doc_want(d, all), ST_ERR_NOMEM);
    assert_non_null(strstr(st_error_detail(), "adding 2 pyramids needs"));
    free_mib((pair >> 20) + 1);
    assert_int_equal(st_doc_want(d, all), ST_OK);
    assert_int_equal(st_gpu_doc_sync(gd), ST_OK);
    unsetenv("STRATA_MEMORY_FREE_MIB");
    assert_true(twins_share(gd, ST_SURFACE_COLUMNS));
    st_gpu_doc_destroy(&gd);
    st_doc_destroy(&d);
}

/* A document of a scene with the pyramids asked for, and its GPU mirror. */
static void open_doc(const char *scene, int w, int h, unsigned pyramids, st_doc **d,
                     st_gpu_doc **gd)
{
    st_map *m = NULL;
    assert_int_equal(st_scene_create(scene, w, h, &m), ST_OK);
    assert_int_equal(st_doc_create(m, pyramids, (size_t)64 << 20, d), ST_OK);
    assert_int_equal(st_gpu_doc_create(gpu, *d, gd), ST_OK);
}

/* Whether the two reductions' pyramids of surface sf share level 0 and the
 * map copy, as one texture each with two owners. */
static bool twins_share(const st_gpu_doc *gd, int sf)
{
    const st_gpu_pyramid *a = gd->pyr[st_pyr_of(sf, ST_REDUCE_GAP)];
    const st_gpu_pyramid *b = gd->pyr[st_pyr_of(sf, ST_REDUCE_PAPER)];
    return a->lv[0] == b->lv[0] && a->lv[0]->sharers == 1 && a->map == b->map &&
           (!a->map || a->map->sharers == 1);
}

/* The gap and the paper pyramid of one surface model share level 0 and the
 * map copy on the GPU: random strokes that widen a height field to one
 * block and then two, undo, and either pyramid dropped and made again, keep
 * both bit for bit equal to the CPU's, and sharing again once both are
 * remade in the new channels. */
static void test_reductions_share_level0(void **state)
{
    (void)state;
    static const char *const kinds[] = {"raise", "add", "carve", "smooth", "add-box", "lower"};
    rng r = {909};
    for (int sf = 0; sf < 2; sf++) {
        unsigned both = ST_DOC_PYR(sf, ST_REDUCE_GAP) | ST_DOC_PYR(sf, ST_REDUCE_PAPER);
        st_doc *d = NULL;
        st_gpu_doc *gd = NULL;
        open_doc("single", 83, 61, both, &d, &gd);
        assert_int_equal(st_doc_map(d)->ch, 1);
        assert_true(twins_share(gd, sf));
        int shared_after_widening = 0;
        for (int step = 0; step < 24; step++) {
            int op = rng_int(&r, 0, 9);
            if (op == 0) {
                st_doc_undo(d);
            } else if (op == 1) {
                /* one reduction dropped and made again beside the other */
                unsigned keep = ST_DOC_PYR(sf, rng_int(&r, 0, 1));
                assert_int_equal(st_doc_want(d, keep), ST_OK);
                assert_int_equal(st_gpu_doc_sync(gd), ST_OK);
                st_reduce kr = keep == ST_DOC_PYR(sf, 0) ? ST_REDUCE_GAP : ST_REDUCE_PAPER;
                assert_int_equal(st_gpu_pyramid_check(gd->pyr[st_pyr_of(sf, kr)], st_doc_map(d)),
                                 ST_OK);
                assert_int_equal(st_doc_want(d, both), ST_OK);
                assert_int_equal(st_gpu_doc_sync(gd), ST_OK);
                assert_true(twins_share(gd, sf));
            } else {
                st_brush b = *st_presets_find(&presets, kinds[rng_int(&r, 0, 5)]);
                b.radius = 3.0f + 12.0f * rng_f(&r);
                b.height = b.kind == ST_BRUSH_CARVE ? 0.05f + 0.3f * rng_f(&r) : rng_f(&r);
                float pts[4] = {rng_f(&r) * 83, rng_f(&r) * 61, rng_f(&r) * 83, rng_f(&r) * 61};
                int ch = st_doc_map(d)->ch;
                assert_int_equal(st_doc_stroke(d, &b, rng_int(&r, 0, 3), pts, 2), ST_OK);
                assert_int_equal(st_doc_rebuild(d, NULL), ST_OK);
                if (st_doc_map(d)->ch > ch)
                    shared_after_widening += twins_share(gd, sf);
            }
            assert_int_equal(st_doc_rebuild(d, NULL), ST_OK);
            for (int red = 0; red < 2; red++)
                if (st_gpu_pyramid_check(gd->pyr[st_pyr_of(sf, red)], st_doc_map(d)))
                    fail_msg("surface %d, step %d, reduction %d: %s", sf, step, red,
                             st_error_detail());
        }
        assert_true(shared_after_widening > 0);
        st_gpu_doc_destroy(&gd);
        st_doc_destroy(&d);
    }
    /* a pyramid added after a stroke but before the rebuild that takes it,
     * built by the CPU from the map as it is now: its twin is too (the gap
     * twin it shares with is behind the map), and the rebuild after leaves
     * both equal to the CPU's */
    for (int sf = 0; sf < 2; sf++) {
        st_doc *d = NULL;
        st_gpu_doc *gd = NULL;
        open_doc("seams", 64, 48, ST_DOC_PYR(sf, ST_REDUCE_GAP), &d, &gd);
        stroke_and_rebuild(d, "raise", 8.0f, 0.5f, (const float[4]){10, 10, 50, 30});
        float pts[2] = {20, 20};
        assert_int_equal(st_doc_stroke(d, st_presets_find(&presets, "raise"), 0, pts, 1), ST_OK);
        assert_int_equal(st_doc_want(d, ST_DOC_PYR(sf, 0) | ST_DOC_PYR(sf, 1)), ST_OK);
        assert_int_equal(st_gpu_doc_sync(gd), ST_OK);
        assert_true(twins_share(gd, sf));
        assert_int_equal(st_doc_rebuild(d, NULL), ST_OK);
        for (int red = 0; red < 2; red++)
            if (st_gpu_pyramid_check(gd->pyr[st_pyr_of(sf, red)], st_doc_map(d)))
                fail_msg("surface %d, reduction %d after a pending stroke: %s", sf, red,
                         st_error_detail());
        st_gpu_doc_destroy(&gd);
        st_doc_destroy(&d);
    }
    /* a map stored in four channels whose texels need one, beside a pyramid
     * in four: nothing is shared, and the estimate says so */
    for (int sf = 0; sf < 2; sf++) {
        st_map *wide = NULL;
        assert_int_equal(st_scene_create("single", 90, 70, &wide), ST_OK);
        assert_int_equal(st_map_fit(wide, 4), ST_OK);
        st_gpu_pyramid *q = NULL, *p = NULL;
        st_gpu_pyramid_desc qd = {.surface = (st_surface)sf, .reduce = ST_REDUCE_PAPER, .full = true,
                                  .no_atlas = true};
        assert_int_equal(st_gpu_pyramid_create(gpu, wide, &qd, &q), ST_OK);
        st_gpu_pyramid_desc pd = {.surface = (st_surface)sf, .share = q, .no_atlas = true};
        size_t est = st_gpu_pyramid_host_bytes(gpu, wide, &pd);
        assert_int_equal(st_gpu_pyramid_create(gpu, wide, &pd, &p), ST_OK);
        assert_true(p->lv[0] != q->lv[0]);
        assert_true(est >= st_gpu_pyramid_bytes(p) || !st_gpu_get_info(gpu)->host_memory);
        st_gpu_pyramid_destroy(&p);
        st_gpu_pyramid_destroy(&q);
        st_map_destroy(&wide);
    }
    /* on their own: the pyramid shared with goes first, and the other still
     * searches as the CPU does */
    st_map *m = NULL;
    assert_int_equal(st_scene_create("seams", 70, 50, &m), ST_OK);
    for (int sf = 0; sf < 2; sf++) {
        st_gpu_pyramid *paper = NULL, *gap = NULL;
        st_gpu_pyramid_desc pd = {.surface = (st_surface)sf, .reduce = ST_REDUCE_PAPER};
        assert_int_equal(st_gpu_pyramid_create(gpu, m, &pd, &paper), ST_OK);
        st_gpu_pyramid_desc gdsc = {.surface = (st_surface)sf, .share = paper,
                                    .share_current = true};
        size_t est = st_gpu_pyramid_host_bytes(gpu, m, &gdsc);
        assert_int_equal(st_gpu_pyramid_create(gpu, m, &gdsc, &gap), ST_OK);
        assert_ptr_equal(gap->lv[0], paper->lv[0]);
        if (st_gpu_get_info(gpu)->host_memory)
            assert_int_equal(est, st_gpu_pyramid_bytes(gap) - st_gpu_target_bytes(gap->lv[0]) -
                                      st_gpu_target_bytes(gap->map));
        st_gpu_pyramid_destroy(&paper);
        assert_null(gap->partner);
        assert_int_equal(gap->lv[0]->sharers, 0);
        assert_int_equal(st_gpu_pyramid_check(gap, m), ST_OK);
        st_pyramid *cpu_gap = NULL;
        assert_int_equal(st_pyramid_create_for(m, (st_surface)sf, ST_REDUCE_GAP, &cpu_gap), ST_OK);
        assert_int_equal(st_gpu_pyramid_compare(gap, cpu_gap, m), ST_OK);
        st_pyramid_destroy(&cpu_gap);
        st_gpu_pyramid_destroy(&gap);
    }
    st_map_destroy(&m);
}


/* What the mirror cannot fill, the CPU builds; pyramids asked for in the
 * middle of a stroke are filled from twins made then, and the next rebuild
 * brings every one up to the map, on both sides. */
static void test_fill_leaves_the_rest_to_the_cpu(void **state)
{
    (void)state;
    st_doc *d = NULL;
    st_gpu_doc *gd = NULL;
    open_doc("weave", 90, 70, ST_DOC_SMOOTH_GAP | ST_DOC_UNBUILT, &d, &gd);
    st_brush b = *st_presets_find(&presets, "carve");
    b.radius = 5.0f;
    assert_int_equal(st_doc_stroke_begin(d, &b, 0), ST_OK); /* reads the smooth gap back */
    st_doc_stroke_point(d, 10, 10);
    st_doc_stroke_point(d, 50, 30);
    unsigned all = ST_DOC_COLUMNS_GAP | ST_DOC_COLUMNS_PAPER | ST_DOC_SMOOTH_GAP |
                   ST_DOC_SMOOTH_PAPER;
    assert_int_equal(st_doc_want(d, all | ST_DOC_UNBUILT), ST_OK); /* a view, mid-stroke */
    assert_int_equal(st_gpu_doc_sync(gd), ST_OK);
    st_gpu_pyramid_destroy(&gd->pyr[ST_PYR_COLUMNS_PAPER]); /* one twin lost */
    st_doc_stroke_point(d, 80, 60);
    assert_int_equal(st_doc_stroke_end(d, NULL), ST_OK);
    stages_seen = (stages){0};
    st_progress_hook(count_stages, &stages_seen);
    assert_int_equal(st_doc_rebuild(d, NULL), ST_OK);
    st_progress_hook(NULL, NULL);
    assert_int_equal(st_doc_unbuilt(d), 0);
    assert_int_equal(stages_seen.read_back, 2);
    assert_int_equal(stages_seen.cpu_builds, 1);
    int differ = doc_pyramid_differing(d);
    if (differ >= 0)
        fail_msg("pyramid %d: %s", differ, st_error_detail());
    for (int k = 0; k < ST_PYR_KINDS; k++)
        if (gd->pyr[k] && st_gpu_pyramid_check(gd->pyr[k], st_doc_map(d)))
            fail_msg("GPU pyramid %d: %s", k, st_error_detail());
    st_gpu_doc_destroy(&gd);
    st_doc_destroy(&d);
}

/* One stroke of a preset from one point to another on layer 0, then the
 * rebuild. */
static void stroke_and_rebuild(st_doc *d, const char *preset, float radius, float height,
                               const float pts[4])
{
    st_brush b = *st_presets_find(&presets, preset);
    b.radius = radius;
    b.height = height;
    assert_int_equal(st_doc_stroke(d, &b, 0, pts, 2), ST_OK);
    assert_int_equal(st_doc_rebuild(d, NULL), ST_OK);
}

/* A height field searched through one channel, then carved into two blocks:
 * the atlas widens and the GPU search still matches the CPU. */
static void test_channels_widen_after_carving(void **state)
{
    (void)state;
    st_doc *d = NULL;
    st_gpu_doc *gd = NULL;
    open_doc("single", 120, 90, ST_DOC_COLUMNS_GAP | ST_DOC_SMOOTH_GAP, &d, &gd);
    /* the document's pyramids have atlases */
    assert_int_equal(gpu_channels(gd->pyr[ST_PYR_COLUMNS_GAP]), 1);
    for (int sf = 0; sf < 2; sf++)
        assert_int_equal(gpu_store(gd->pyr[st_pyr_of(sf, ST_REDUCE_GAP)]), 1);
    const int gw = 60, gh = 45;
    float *hits = malloc(sizeof(float) * 4 * gw * gh);
    st_hit *cpu = malloc(sizeof *cpu * gw * gh);
    const float dir[3] = {0.7f, 0.5f, -0.05f};
    for (int pass = 0; pass < 2; pass++) {
        if (pass == 1) {
            stroke_and_rebuild(d, "carve", 10.0f, 0.12f, (const float[4]){10, 10, 100, 70});
            assert_int_equal(gpu_channels(gd->pyr[ST_PYR_COLUMNS_GAP]), 4);
            /* the level textures are made again in 4 channels, on both models */
            for (int sf = 0; sf < 2; sf++)
                assert_int_equal(gpu_store(gd->pyr[st_pyr_of(sf, ST_REDUCE_GAP)]), 4);
        }
        if (st_gpu_pyramid_check(gd->pyr[ST_PYR_SMOOTH_GAP], st_doc_map(d)))
            fail_msg("smooth, pass %d: %s", pass, st_error_detail());
        st_trace_opts o = {.method = ST_METHOD_MAXMIN, .surface = ST_SURFACE_COLUMNS};
        assert_int_equal(st_gpu_trace_grid(gpu, gd->pyr[ST_PYR_COLUMNS_GAP], &o, dir, 1.0f, gw, gh, hits,
                                           NULL, NULL),
                         ST_OK);
        st_trace_grid(st_doc_map(d), st_doc_pyramid(d, ST_PYR_COLUMNS_GAP), &o, dir, 1.0f, gw, gh,
                      NULL, cpu, NULL);
        size_t same = 0;
        for (int i = 0; i < gw * gh; i++) {
            const float *px = hits + i * 4;
            st_hit g = {.hit = px[2] >= 0.0f, .x = px[0], .y = px[1], .h = px[2], .iters = (int)px[3]};
            same += st_hit_agree(&g, &cpu[i]) && g.iters == cpu[i].iters;
        }
        assert_true(same * 1000 >= (size_t)gw * gh * 999);
        /* the atlas holds exactly what the search needs, before and after */
        assert_int_equal(st_gpu_pyramid_check(gd->pyr[ST_PYR_COLUMNS_GAP], st_doc_map(d)),
                         ST_OK);
    }
    /* one block off the floor, drawn for display: a 2-channel atlas (R and the
     * hull's bottom) on both surface models, both reductions */
    st_map *lifted = NULL;
    assert_int_equal(st_map_clone(st_doc_map(d), &lifted), ST_OK);
    for (int y = 0; y < lifted->h; y++)
        for (int x = 0; x < lifted->w; x++) {
            float *t = tu_texel(lifted, x, y);
            t[ST_R] = 0.3f + 0.5f * (float)((x * 7 + y * 3) % 11) / 11.0f;
            t[ST_G] = 0.05f + 0.2f * (float)((x + y) % 5) / 5.0f;
            t[ST_B] = t[ST_A] = 0.0f;
        }
    st_map_narrow(lifted);
    assert_int_equal(lifted->ch, 2);
    for (int k = 0; k < 8; k++) {
        st_gpu_pyramid *p = NULL;
        st_gpu_pyramid_desc pd = {.surface = (st_surface)(k / 2 % 2), .reduce = (st_reduce)(k % 2),
                                  .display = k < 4};
        assert_int_equal(st_gpu_pyramid_create(gpu, lifted, &pd, &p), ST_OK);
        assert_int_equal(gpu_store(p), 4);
        if (pd.display) /* pages: no atlas, 4 channels */
            assert_int_equal(gpu_channels(p), pages ? 4 : 2);
        /* the texels go to a 2-channel texture (R, G), beside 4-channel
         * levels, in pages too */
        assert_int_equal(gpu_texels(p), 2);
        if (st_gpu_pyramid_check(p, lifted))
            fail_msg("one block, pyramid %d: %s", k, st_error_detail());
        st_gpu_pyramid_destroy(&p);
    }
    /* and a second block added to it makes them 4 channels, exactly */
    st_doc *ld = NULL;
    st_gpu_doc *lgd = NULL;
    assert_int_equal(st_doc_create(lifted, ST_DOC_COLUMNS_GAP | ST_DOC_SMOOTH_PAPER,
                                   (size_t)64 << 20, &ld), ST_OK);
    assert_int_equal(st_gpu_doc_create(gpu, ld, &lgd), ST_OK);
    assert_int_equal(gpu_texels(lgd->pyr[ST_PYR_COLUMNS_GAP]), 2);
    stroke_and_rebuild(ld, "add", 4.0f, 0.95f, (const float[4]){20, 20, 60, 40});
    assert_int_equal(st_doc_map(ld)->ch, 4);
    for (int sf = 0; sf < 2; sf++) {
        st_reduce r = sf == ST_SURFACE_COLUMNS ? ST_REDUCE_GAP : ST_REDUCE_PAPER;
        st_gpu_pyramid *p = lgd->pyr[st_pyr_of(sf, r)];
        assert_int_equal(gpu_texels(p), 4);
        if (st_gpu_pyramid_check(p, st_doc_map(ld)))
            fail_msg("one block widened, surface %d: %s", sf, st_error_detail());
    }
    st_gpu_doc_destroy(&lgd);
    st_doc_destroy(&ld);
    free(hits);
    free(cpu);
    st_gpu_doc_destroy(&gd);
    st_doc_destroy(&d);
}

/* Pixels in the middle of the view that differ from the pixel to their right
 * or below by more than 3 grey levels (any channel), over a plane rendered
 * with a surface model. */


static double ramp_steps(st_surface surface, size_t *count)
{
    st_map *m = NULL;
    assert_int_equal(st_map_create(128, 128, &m), ST_OK);
    for (int y = 0; y < 128; y++)
        for (int x = 0; x < 128; x++)
            tu_texel(m, x, y)[ST_R] = 0.1f + 0.4f * ((float)x + (float)y + 1.0f) / 128.0f;
    m->depth = 48.0f; /* a slope of 0.15 to 0.3 texel per texel in the world */
    st_render_params rp = st_render_default(512, 384);
    rp.opts.surface = surface;
    rp.shadows = false;
    rp.dist = 0.8f;
    unsigned char *px = render(m, ST_METHOD_MAXMIN, rp);
    size_t steps = 0, n = 0;
    for (int y = 140; y < 250; y++)
        for (int x = 180; x < 330; x++) {
            const unsigned char *c = px + ((size_t)y * 512 + x) * 4;
            if (c[3] != 255 || c[4 + 3] != 255 || c[512 * 4 + 3] != 255)
                continue;
            bool step = false;
            for (int k = 0; k < 3; k++)
                step |= abs(c[k] - c[4 + k]) > 3 || abs(c[k] - c[512 * 4 + k]) > 3;
            steps += step;
            n++;
        }
    free(px);
    st_map_destroy(&m);
    *count = n;
    return n ? (double)steps / (double)n : 1.0;
}

/* A tilted plane renders with uniform shading on the smooth model (the
 * column model's steps, softened by its riser refinement, are printed for
 * comparison). */
static void test_tilted_plane_is_smooth(void **state)
{
    (void)state;
    size_t ns, nc;
    double smooth = ramp_steps(ST_SURFACE_SMOOTH, &ns), columns = ramp_steps(ST_SURFACE_COLUMNS, &nc);
    print_message("a 128x128 ramp in a 512x384 view: %.2f%% of %zu pixels step by more than 3 "
                  "levels on the smooth model, %.2f%% of %zu on columns\n",
                  100.0 * smooth, ns, 100.0 * columns, nc);
    assert_true(ns > 5000 && nc > 5000);
    assert_true(smooth < 0.002);
}

/* Shading on the smooth model blends the taps' own normals: rough ground
 * seen close shades without the bilinear patches' creases. Counted as
 * kinks, pixels whose shading's second difference across or down exceeds
 * 3 levels (among solid pixels with solid neighbours): on the `single`
 * scene at 48 x 48 from (40, 35, 0.9), 29.9 % of the pixels with the
 * patches' own normals, 2.5 % blended. */
static void test_smooth_shading_has_no_creases(void **state)
{
    (void)state;
    st_map *m = NULL;
    assert_int_equal(st_scene_create("single", 48, 48, &m), ST_OK);
    st_render_params rp = st_render_default(400, 300);
    rp.yaw = 40.0f;
    rp.pitch = 35.0f;
    rp.dist = 0.9f;
    rp.shadows = false;
    rp.opts.surface = ST_SURFACE_SMOOTH;
    unsigned char *px = render(m, ST_METHOD_MAXMIN, rp);
    size_t kinks = 0, n = 0;
    for (int y = 1; y < 299; y++)
        for (int x = 1; x < 399; x++) {
            const unsigned char *c = px + ((size_t)y * 400 + x) * 4;
            const int dx = 4, dy = 400 * 4;
            if (c[3] != 255 || c[dx + 3] != 255 || c[-dx + 3] != 255 || c[dy + 3] != 255 ||
                c[-dy + 3] != 255)
                continue;
            bool kink = false;
            for (int k = 0; k < 3; k++)
                kink |= abs(c[dx + k] - 2 * c[k] + c[-dx + k]) > 3 ||
                        abs(c[dy + k] - 2 * c[k] + c[-dy + k]) > 3;
            kinks += kink;
            n++;
        }
    print_message("smooth shading of rough ground, close: %.2f%% of %zu pixels kink\n",
                  100.0 * (double)kinks / (double)n, n);
    assert_true(n > 50000);
    assert_true(kinks < n * 6 / 100);
    free(px);
    st_map_destroy(&m);
}

/* The GL state a caller has set up, as gpu.h's contract lists it. */
typedef struct gl_state {
    GLint draw_fb, read_fb, program, active, viewport[4], vao, array_buffer, pack, unpack;
    GLint pack_len, unpack_len;
    GLint tex[25]; /* every unit a public call may use (ST_GPU_UNITS) */
    GLboolean blend, scissor, depth;
} gl_state;

static void read_state(gl_state *s)
{
    memset(s, 0, sizeof *s); /* the struct is compared bytewise, padding too */
    glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &s->draw_fb);
    glGetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &s->read_fb);
    glGetIntegerv(GL_CURRENT_PROGRAM, &s->program);
    glGetIntegerv(GL_ACTIVE_TEXTURE, &s->active);
    for (int i = 0; i < 25; i++) {
        glActiveTexture(GL_TEXTURE0 + (GLenum)i);
        glGetIntegerv(GL_TEXTURE_BINDING_2D, &s->tex[i]);
    }
    glActiveTexture((GLenum)s->active);
    glGetIntegerv(GL_VIEWPORT, s->viewport);
    glGetIntegerv(GL_VERTEX_ARRAY_BINDING, &s->vao);
    glGetIntegerv(GL_ARRAY_BUFFER_BINDING, &s->array_buffer);
    glGetIntegerv(GL_PACK_ALIGNMENT, &s->pack);
    glGetIntegerv(GL_UNPACK_ALIGNMENT, &s->unpack);
    glGetIntegerv(GL_PACK_ROW_LENGTH, &s->pack_len);
    glGetIntegerv(GL_UNPACK_ROW_LENGTH, &s->unpack_len);
    s->blend = glIsEnabled(GL_BLEND);
    s->scissor = glIsEnabled(GL_SCISSOR_TEST);
    s->depth = glIsEnabled(GL_DEPTH_TEST);
}

/* NULL for `want` in assert_state: the rest state of st_gpu_keep_state(false),
 * whatever the textures bound and the viewport. */
static void assert_state(const gl_state *want, const char *after)
{
    gl_state now, rest;
    read_state(&now);
    if (!want) {
        memset(&rest, 0, sizeof rest);
        memcpy(rest.tex, now.tex, sizeof rest.tex);
        memcpy(rest.viewport, now.viewport, sizeof rest.viewport);
        rest.active = GL_TEXTURE0;
        rest.pack = rest.unpack = 4;
        want = &rest;
    }
    if (memcmp(&now, want, sizeof now))
        fail_msg("%s changed the caller's GL state (draw fb %d/%d, program %d/%d, unit %d/%d, "
                 "unit 2 texture %d/%d, viewport x %d/%d, vao %d/%d, pack %d/%d, blend %d/%d)",
                 after, now.draw_fb, want->draw_fb, now.program, want->program, now.active,
                 want->active, now.tex[2], want->tex[2], now.viewport[0], want->viewport[0],
                 now.vao, want->vao, now.pack, want->pack, now.blend, want->blend);
}

/* Makes every kind of public call, checking the state against `want`
 * after each. */
static void every_public_call(const gl_state *want)
{
    st_map *m = NULL;
    assert_int_equal(st_scene_create("seams", 40, 30, &m), ST_OK);
    st_gpu_pyramid *p = make_pyramid(m, ST_SURFACE_SMOOTH, ST_REDUCE_GAP);
    assert_state(want, "st_gpu_pyramid_create");
    st_render_params rp = st_render_default(32, 24);
    unsigned char px[32 * 24 * 4];
    assert_int_equal(st_gpu_render(gpu, m, p, NULL, &rp, px, NULL), ST_OK);
    assert_state(want, "st_gpu_render");
    float hits[16 * 16 * 4], dir[3] = {0.6f, 0.5f, -0.1f};
    assert_int_equal(st_gpu_trace_grid(gpu, p, &rp.opts, dir, 1.0f, 16, 16, hits, NULL, NULL), ST_OK);
    assert_state(want, "st_gpu_trace_grid");
    st_doc *d = NULL;
    assert_int_equal(st_doc_create(m, ST_DOC_COLUMNS_GAP | ST_DOC_SMOOTH_GAP | ST_DOC_SMOOTH_PAPER,
                                   (size_t)16 << 20, &d),
                     ST_OK);
    st_gpu_doc *gd = NULL;
    assert_int_equal(st_gpu_doc_create(gpu, d, &gd), ST_OK);
    assert_state(want, "st_gpu_doc_create");
    st_brush b = *st_presets_find(&presets, "add");
    float pt[2] = {20, 15};
    assert_int_equal(st_doc_stroke(d, &b, 0, pt, 1), ST_OK);
    assert_int_equal(st_doc_rebuild(d, NULL), ST_OK);
    assert_state(want, "a rebuild through st_gpu_doc");
    rp.view = ST_VIEW_INVERSIONS;
    assert_int_equal(st_gpu_render_draw(gpu, st_doc_map(d), gd->pyr[ST_PYR_SMOOTH_GAP],
                                        gd->pyr[ST_PYR_SMOOTH_PAPER],
                                        &rp, NULL, 0, 0, NULL),
                     ST_OK);
    assert_state(want, "st_gpu_render_draw");
    float *lv = malloc(40 * 30 * 16);
    assert_int_equal(st_gpu_pyramid_read(gd->pyr[ST_PYR_SMOOTH_GAP], 0, lv, 4), ST_OK);
    free(lv);
    assert_state(want, "st_gpu_pyramid_read");
    st_gpu_target *t = NULL;
    assert_int_equal(st_gpu_target_create(gpu, &(st_gpu_target_desc){.width = 9, .height = 7}, &t),
                     ST_OK);
    assert_state(want, "st_gpu_target_create");
    st_gpu_target_destroy(&t);
    st_gpu_doc_destroy(&gd);
    st_doc_destroy(&d); /* it owned the map */
    st_gpu_pyramid_destroy(&p);
}

/* gpu.h's GL state contract: whatever the caller bound (a texture on unit 2,
 * its own framebuffer, program, vertex array, viewport, alignments, blending)
 * survives every public call. */
static void test_gl_state_survives_every_call(void **state)
{
    (void)state;
    GLuint tex[3], vao, buf, fbo, prog = glCreateProgram();
    glGenTextures(3, tex);
    for (int i = 0; i < 3; i++) {
        glActiveTexture(GL_TEXTURE0 + (GLenum)(2 * i));
        glBindTexture(GL_TEXTURE_2D, tex[i]);
        glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, 8, 8, 0, GL_RGBA, GL_UNSIGNED_BYTE, NULL);
    }
    glActiveTexture(GL_TEXTURE0 + 2);
    glGenFramebuffers(1, &fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, tex[0], 0);
    glGenVertexArrays(1, &vao);
    glBindVertexArray(vao);
    glGenBuffers(1, &buf);
    glBindBuffer(GL_ARRAY_BUFFER, buf);
    glViewport(3, 4, 5, 6);
    glPixelStorei(GL_PACK_ALIGNMENT, 2);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 8);
    glPixelStorei(GL_PACK_ROW_LENGTH, 7);
    glPixelStorei(GL_UNPACK_ROW_LENGTH, 9);
    glEnable(GL_BLEND);
    glEnable(GL_SCISSOR_TEST);
    /* a program of the caller's own: link a trivial one so that it is valid */
    const char *vs = "#version 330 core\nvoid main() { gl_Position = vec4(0.0); }\n";
    const char *fs = "#version 330 core\nout vec4 o; void main() { o = vec4(1.0); }\n";
    GLuint shaders[2] = {glCreateShader(GL_VERTEX_SHADER), glCreateShader(GL_FRAGMENT_SHADER)};
    glShaderSource(shaders[0], 1, &vs, NULL);
    glShaderSource(shaders[1], 1, &fs, NULL);
    for (int i = 0; i < 2; i++) {
        glCompileShader(shaders[i]);
        glAttachShader(prog, shaders[i]);
    }
    glLinkProgram(prog);
    glUseProgram(prog);
    gl_state want;
    read_state(&want);
    assert_int_equal(want.tex[2], (GLint)tex[1]);

    every_public_call(&want);

    glUseProgram(0);
    glDeleteProgram(prog);
    glDeleteShader(shaders[0]);
    glDeleteShader(shaders[1]);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glDeleteFramebuffers(1, &fbo);
    glBindVertexArray(0);
    glDeleteVertexArrays(1, &vao);
    glDeleteBuffers(1, &buf);
    glDeleteTextures(3, tex);
    glDisable(GL_BLEND);
    glDisable(GL_SCISSOR_TEST);
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glActiveTexture(GL_TEXTURE0);
}

/* With st_gpu_keep_state(false), every public call leaves the rest state,
 * whatever the caller had bound before it. */
static void test_gl_rest_state_after_every_call(void **state)
{
    (void)state;
    st_gpu_keep_state(gpu, false);
    GLuint vao, buf;
    glGenVertexArrays(1, &vao);
    glBindVertexArray(vao);
    glGenBuffers(1, &buf);
    glBindBuffer(GL_ARRAY_BUFFER, buf);
    glActiveTexture(GL_TEXTURE0 + 3);
    glPixelStorei(GL_PACK_ALIGNMENT, 2);
    glPixelStorei(GL_UNPACK_ROW_LENGTH, 9);
    glEnable(GL_BLEND);
    glEnable(GL_DEPTH_TEST);
    every_public_call(NULL);
    st_gpu_keep_state(gpu, true);
    glDeleteVertexArrays(1, &vao);
    glDeleteBuffers(1, &buf);
}

static int setup(void **state)
{
    (void)state;
    if (st_headless_create(NULL, &ctx) || st_gpu_create(&ctx, &gpu)) {
        fprintf(stderr, "no GL context: %s\n", st_error_detail());
        return -1;
    }
    if (pages)
        st_gpu_set_texture_limit(gpu, 1);
    print_message("GL: %s, %s%s\n", st_gpu_get_info(gpu)->renderer, st_gpu_get_info(gpu)->version,
                  no_atlas ? " (no atlas)" : pages ? " (level 0 in pages)" : "");
    return st_presets_load_dir(st_presets_default_dir(), &presets, NULL) == ST_OK ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    st_presets_free(&presets);
    st_gpu_destroy(&gpu);
    st_gl_context_destroy(&ctx);
    return 0;
}

int main(int argc, char **argv)
{
    no_atlas = argc > 1 && !strcmp(argv[1], "--no-atlas");
    pages = argc > 1 && !strcmp(argv[1], "--pages");
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_full_build_matches_cpu),
        cmocka_unit_test(test_target_transfers_round_trip),
        cmocka_unit_test(test_quantized_maps_match_cpu),
        cmocka_unit_test(test_incremental_rebuild_after_every_stroke),
        cmocka_unit_test(test_trace_matches_cpu),
        cmocka_unit_test(test_trace_from_cell_faces_matches_cpu),
        cmocka_unit_test_teardown(test_pages_past_the_texture_size, driver_texture_size),
        cmocka_unit_test(test_channels_widen_after_carving),
        cmocka_unit_test(test_doc_pyramids_read_back_from_gpu),
        cmocka_unit_test(test_fill_leaves_the_rest_to_the_cpu),
        cmocka_unit_test(test_doc_texels_come_back_from_gpu),
        cmocka_unit_test(test_doc_texels_survive_a_change_of_pyramids),
        cmocka_unit_test(test_doc_fills_in_bands),
        cmocka_unit_test_teardown(test_host_bytes_are_the_textures, driver_texture_size),
        cmocka_unit_test(test_pyramid_refused_past_free_memory),
        cmocka_unit_test(test_doc_refuses_what_does_not_fit),
        cmocka_unit_test(test_reductions_share_level0),
        cmocka_unit_test(test_render_hits_solid_and_background),
        cmocka_unit_test(test_floor_is_ground),
        cmocka_unit_test(test_render_is_not_mirrored),
        cmocka_unit_test(test_render_counts_every_ray),
        cmocka_unit_test(test_frame_follows_changes),
        cmocka_unit_test(test_still_view_gathers_samples),
        cmocka_unit_test(test_render_shows_naive_holes),
        cmocka_unit_test(test_gl_state_survives_every_call),
        cmocka_unit_test(test_gl_rest_state_after_every_call),
        cmocka_unit_test(test_tilted_plane_is_smooth),
        cmocka_unit_test(test_smooth_shading_has_no_creases),
        cmocka_unit_test(test_jittered_rays_are_the_rays_through_their_points),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
