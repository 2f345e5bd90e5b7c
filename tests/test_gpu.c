/* The GPU pyramid on a real GL 3.3 core context (OSMesa's llvmpipe in CI):
 * built and incrementally rebuilt by render-to-texture, and compared with the
 * CPU reference bit for bit. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "doc.h"
#include "gpu/gpu.h"
#include "headless.h"
#include "result.h"
#include "scenes.h"
#include "testutil.h"

static st_gl_context ctx;
static st_gpu *gpu;
static st_presets presets;

static void test_full_build_matches_cpu(void **state)
{
    (void)state;
    const int sizes[][2] = {{1, 1}, {1, 13}, {17, 1}, {2, 2}, {37, 23}, {64, 64}, {301, 203}};
    for (size_t i = 0; i < sizeof sizes / sizeof sizes[0]; i++)
        for (int s = 0; st_scene_names[s]; s++)
            for (int red = 0; red < 2; red++) {
                st_map *m = NULL;
                assert_int_equal(st_scene_create(st_scene_names[s], sizes[i][0], sizes[i][1], &m),
                                 ST_OK);
                st_gpu_pyramid *p = NULL;
                assert_int_equal(st_gpu_pyramid_create(gpu, m, (st_reduce)red, &p), ST_OK);
                if (st_gpu_pyramid_check(p, m))
                    fail_msg("%s %dx%d: %s", st_scene_names[s], sizes[i][0], sizes[i][1],
                             st_error_detail());
                st_gpu_pyramid_destroy(&p);
                st_map_destroy(&m);
            }
}

static void test_incremental_rebuild_after_every_stroke(void **state)
{
    (void)state;
    static const char *const kinds[] = {"raise", "lower", "smooth", "flatten", "set",
                                        "noise", "add",   "carve",  "add-box", "carve-box"};
    rng r = {4242};
    const int sizes[][2] = {{5, 3}, {45, 77}, {128, 96}, {201, 131}};
    size_t strokes = 0, passes = 0;
    for (size_t si = 0; si < sizeof sizes / sizeof sizes[0]; si++) {
        int w = sizes[si][0], h = sizes[si][1];
        st_map *m = NULL;
        if (si == 2)
            assert_int_equal(st_scene_create("seams", w, h, &m), ST_OK);
        else
            m = random_map(&r, w, h, 2);
        st_doc *d = NULL;
        assert_int_equal(st_doc_create(m, ST_DOC_GAP | ST_DOC_PAPER, (size_t)64 << 20, &d), ST_OK);
        assert_int_equal(st_doc_attach_gpu(d, gpu), ST_OK);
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
            for (int red = 0; red < 2; red++)
                if (st_gpu_pyramid_check(d->gpu_pyr[red], d->map))
                    fail_msg("%dx%d step %d: %s", w, h, step, st_error_detail());
        }
        passes += d->stats.gpu_passes;
        st_doc_destroy(&d);
    }
    print_message("%zu strokes, %zu GPU reduce passes, every one bit-exact\n", strokes, passes);
    assert_true(passes > 0);
}

static void test_trace_matches_cpu(void **state)
{
    (void)state;
    const char *scenes[] = {"seams", "thin", "random", "arches"};
    const float dirs[][3] = {{0.8f, 0.6f, -0.5f}, {-0.3f, 0.9f, -1.5f}, {0.8f, 0.6f, -0.005f},
                             {-1.0f, -0.2f, -0.01f}, {0.0f, 1.0f, -0.05f}};
    const st_method methods[] = {ST_METHOD_MAXMIN, ST_METHOD_MAXMIN_PAPER, ST_METHOD_MAXMIN_NAIVE,
                                 ST_METHOD_RELIEF};
    const int gw = 96, gh = 80;
    float *hits = malloc(sizeof(float) * 4 * gw * gh);
    st_hit *cpu = malloc(sizeof *cpu * gw * gh);
    for (size_t si = 0; si < 4; si++) {
        st_map *m = NULL;
        assert_int_equal(st_scene_create(scenes[si], 157, 111, &m), ST_OK);
        st_pyramid *cp[2];
        st_gpu_pyramid *gp[2];
        for (int r = 0; r < 2; r++) {
            assert_int_equal(st_pyramid_create(m, (st_reduce)r, &cp[r]), ST_OK);
            assert_int_equal(st_gpu_pyramid_create(gpu, m, (st_reduce)r, &gp[r]), ST_OK);
        }
        for (size_t di = 0; di < sizeof dirs / sizeof dirs[0]; di++)
            for (size_t mi = 0; mi < 4; mi++) {
                st_trace_opts o = {.method = methods[mi], .linear = 24, .binary = 5};
                int red = st_method_reduce(o.method);
                if (red < 0)
                    red = ST_REDUCE_GAP;
                st_trace_stats gs;
                assert_int_equal(st_gpu_trace_grid(gpu, gp[red], &o, dirs[di], gw, gh, hits, &gs,
                                                   NULL),
                                 ST_OK);
                st_trace_grid(m, cp[red], &o, dirs[di], gw, gh, NULL, cpu, NULL);
                size_t n = (size_t)gw * gh, same_hit = 0, same_it = 0;
                for (size_t i = 0; i < n; i++) {
                    const float *px = hits + i * 4;
                    st_hit g = {.hit = px[2] >= 0.0f, .x = px[0], .y = px[1], .h = px[2],
                                .iters = (int)px[3]};
                    same_hit += st_hit_agree(&g, &cpu[i]);
                    same_it += g.iters == cpu[i].iters;
                }
                if (same_hit * 1000 < n * 999 || same_it * 100 < n * 99)
                    fail_msg("%s %s dir %zu: hits agree %zu of %zu, iterations %zu", scenes[si],
                             st_method_name(o.method), di, same_hit, n, same_it);
            }
        for (int r = 0; r < 2; r++) {
            st_pyramid_destroy(&cp[r]);
            st_gpu_pyramid_destroy(&gp[r]);
        }
        st_map_destroy(&m);
    }
    free(hits);
    free(cpu);
}

static int setup(void **state)
{
    (void)state;
    if (st_headless_create(NULL, &ctx) || st_gpu_create(&ctx, &gpu)) {
        fprintf(stderr, "no GL context: %s\n", st_error_detail());
        return -1;
    }
    print_message("GL: %s, %s\n", gpu->renderer, gpu->version);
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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_full_build_matches_cpu),
        cmocka_unit_test(test_incremental_rebuild_after_every_stroke),
        cmocka_unit_test(test_trace_matches_cpu),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
