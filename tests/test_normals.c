/* Normals of the four surfaces (normals.h). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "export.h"
#include "normals.h"
#include "result.h"
#include "scenes.h"
#include "testutil.h"

typedef struct nmaps {
    float *nx, *ny;
} nmaps;

static nmaps compute(const st_map *m)
{
    size_t n = (size_t)m->w * m->h * 4;
    nmaps r = {calloc(n, sizeof(float)), calloc(n, sizeof(float))};
    st_normals_compute(m, (st_rect){0, 0, m->w, m->h}, r.nx, r.ny);
    return r;
}

static void set(st_map *m, int x, int y, float r, float g, float b, float a)
{
    float *t = tu_texel(m, x, y);
    t[0] = r, t[1] = g, t[2] = b, t[3] = a;
}

static void test_flat_and_sloped_surfaces(void **state)
{
    (void)state;
    st_map *m = NULL;
    assert_int_equal(st_map_create(16, 8, &m), ST_OK);
    m->depth = 10.0f;
    const float slope = 0.01f; /* height units per texel along x */
    for (int y = 0; y < 8; y++)
        for (int x = 0; x < 16; x++)
            /* a ramp on top, a flat floating slab with a sloped underside */
            set(m, x, y, 0.9f, 0.6f - slope * x, 0.2f + slope * x, 0.0f);
    nmaps n = compute(m);
    float s = slope * m->depth, len = sqrtf(1.0f + s * s);
    for (int y = 0; y < 8; y++)
        for (int x = 0; x < 16; x++) {
            size_t at = ((size_t)y * 16 + x) * 4;
            /* flat top of block 1 */
            assert_true(n.nx[at + ST_R] == 0.0f && n.ny[at + ST_R] == 0.0f);
            assert_true(st_normal_z(n.nx[at + ST_R], n.ny[at + ST_R], ST_R) == 1.0f);
            /* the ramp top of block 2 rises along +x: its normal leans to -x */
            assert_true(fabsf(n.nx[at + ST_B] - (-s / len)) < 1e-5f);
            assert_true(fabsf(n.ny[at + ST_B]) < 1e-6f);
            /* the underside of block 1 falls along +x: it faces down and to -x */
            assert_true(fabsf(n.nx[at + ST_G] - (-s / len)) < 1e-5f);
            assert_true(st_normal_z(n.nx[at + ST_G], n.ny[at + ST_G], ST_G) < -0.9f);
            /* the floor (A = 0) faces down, flat */
            assert_true(n.nx[at + ST_A] == 0.0f && n.ny[at + ST_A] == 0.0f);
        }
    free(n.nx);
    free(n.ny);
    st_map_destroy(&m);
}

static void test_edges_seams_and_empty(void **state)
{
    (void)state;
    st_map *m = NULL;
    assert_int_equal(st_map_create(5, 1, &m), ST_OK);
    m->depth = 1.0f;
    set(m, 0, 0, 0.0f, 0.0f, 0.0f, 0.0f);   /* empty */
    set(m, 1, 0, 0.3f, 0.0f, 0.0f, 0.0f);   /* ground */
    set(m, 2, 0, 0.8f, 0.6f, 0.4f, 0.0f);   /* slab over ground: a seam */
    set(m, 3, 0, 0.8f, 0.5f, 0.0f, 0.0f);   /* a floating block */
    set(m, 4, 0, 0.0f, 0.0f, 0.0f, 0.0f);
    nmaps n = compute(m);
    /* empty surfaces hold (0,0) */
    for (int s = 0; s < 4; s++)
        assert_true(n.nx[s] == 0.0f && n.ny[s] == 0.0f);
    assert_true(n.nx[1 * 4 + ST_B] == 0.0f && n.nx[3 * 4 + ST_B] == 0.0f);
    /* ground at x=1: left is empty, so the slope is one-sided to the right,
     * where the closest top is block 2's top (0.4), not the slab (0.8) */
    float g = 0.4f - 0.3f;
    assert_true(fabsf(n.nx[1 * 4 + ST_R] - (-g / sqrtf(1 + g * g))) < 1e-5f);
    /* the slab's top at x=2 matches the floating block's top at x=3 (0.8):
     * flat on the right, and the ground's 0.3 on the left is the closest top */
    float c = 0.5f * (0.8f - 0.3f);
    assert_true(fabsf(n.nx[2 * 4 + ST_R] - (-c / sqrtf(1 + c * c))) < 1e-5f);
    /* the floating block at x=3: the right side is empty, one-sided to the left */
    assert_true(n.nx[3 * 4 + ST_R] == 0.0f);
    float b = 0.5f - 0.6f; /* bottoms: 0.6 at x=2 is the closest bottom */
    assert_true(fabsf(n.nx[3 * 4 + ST_G] - (b / sqrtf(1 + b * b))) < 1e-5f);
    free(n.nx);
    free(n.ny);
    st_map_destroy(&m);
}

static void test_rect_matches_full(void **state)
{
    (void)state;
    st_map *m = NULL;
    assert_int_equal(st_scene_create("default", 70, 50, &m), ST_OK);
    nmaps full = compute(m);
    size_t n = (size_t)70 * 50 * 4;
    float *nx = calloc(n, sizeof(float)), *ny = calloc(n, sizeof(float));
    st_rect r = {13, 7, 41, 30};
    st_normals_compute(m, r, nx, ny);
    for (int y = 0; y < 50; y++)
        for (int x = 0; x < 70; x++) {
            size_t at = ((size_t)y * 70 + x) * 4;
            bool in = x >= r.x0 && x < r.x1 && y >= r.y0 && y < r.y1;
            for (int s = 0; s < 4; s++) {
                if (in) {
                    assert_true(nx[at + s] == full.nx[at + s] && ny[at + s] == full.ny[at + s]);
                } else {
                    assert_true(nx[at + s] == 0.0f && ny[at + s] == 0.0f);
                }
                float len2 = full.nx[at + s] * full.nx[at + s] + full.ny[at + s] * full.ny[at + s];
                assert_true(len2 <= 1.0f + 1e-6f);
            }
        }
    free(nx);
    free(ny);
    free(full.nx);
    free(full.ny);
    st_map_destroy(&m);
}

/* The export computes its normal maps in bands of rows: on random maps of
 * odd sizes, more and fewer rows than a band, they are bit for bit the
 * whole-map normals, NY negated for the OpenGL convention. */
static void test_export_bands_match_full(void **state)
{
    (void)state;
    rng r = {515};
    const int sizes[][2] = {{1, 1}, {3, 255}, {17, 256}, {9, 257}, {31, 600}, {200, 5}};
    for (size_t i = 0; i < sizeof sizes / sizeof sizes[0]; i++) {
        int w = sizes[i][0], h = sizes[i][1];
        st_map *m = random_map(&r, w, h, 2);
        nmaps full = compute(m);
        for (int conv = 0; conv < 2; conv++) {
            float *nx = NULL, *ny = NULL;
            assert_int_equal(st_export_normals(m, (st_normal_conv)conv, &nx, &ny), ST_OK);
            for (size_t k = 0; k < (size_t)w * h * 4; k++) {
                float want = conv == ST_NORMALS_GL ? -full.ny[k] : full.ny[k];
                assert_memory_equal(&nx[k], &full.nx[k], sizeof(float));
                assert_memory_equal(&ny[k], &want, sizeof(float));
            }
            free(nx);
            free(ny);
        }
        free(full.nx);
        free(full.ny);
        st_map_destroy(&m);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_flat_and_sloped_surfaces),
        cmocka_unit_test(test_edges_seams_and_empty),
        cmocka_unit_test(test_rect_matches_full),
        cmocka_unit_test(test_export_bands_match_full),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
