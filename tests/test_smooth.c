/* The smooth surface model (docs/DESIGN.md section 3a): the worked examples, the
 * footprint bound against the solid at sampled points, the exact reference
 * against a dense march, every method against the reference from 60 degrees
 * down to 1, and picking. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "io.h"
#include "pyramid.h"
#include "result.h"
#include "scenes.h"
#include "smooth.h"
#include "testutil.h"
#include "trace.h"

/* ---- the worked examples of ../shared (skipped without them) ---- */

static void test_worked_examples(void **state)
{
    (void)state;
    static const char *const names[] = {"hills-9x9", "mixed-7x5", "seams-12x10"};
    char path[1024];
    snprintf(path, sizeof path, "%s/hills-9x9.exr", STRATA_SMOOTH_EXAMPLES);
    if (access(path, R_OK) != 0) {
        print_message("skipped: no worked examples at %s\n", STRATA_SMOOTH_EXAMPLES);
        skip();
    }
    size_t bounds = 0, rays = 0;
    for (int k = 0; k < 3; k++) {
        snprintf(path, sizeof path, "%s/%s.exr", STRATA_SMOOTH_EXAMPLES, names[k]);
        st_map *m = NULL;
        assert_int_equal(st_map_load(path, NULL, &m, NULL), ST_OK);
        /* every footprint bound, bit for bit (the file prints 9 digits) */
        snprintf(path, sizeof path, "%s/%s.bounds.csv", STRATA_SMOOTH_EXAMPLES, names[k]);
        FILE *f = fopen(path, "r");
        assert_non_null(f);
        char line[1024];
        while (fgets(line, sizeof line, f)) {
            int x, y;
            float t[4], b[4];
            if (sscanf(line, "%d,%d,%f,%f,%f,%f,%f,%f,%f,%f", &x, &y, &t[0], &t[1], &t[2], &t[3],
                       &b[0], &b[1], &b[2], &b[3]) != 10)
                continue;
            float got[4];
            st_smooth_bound(m, x, y, got);
            if (memcmp(got, b, sizeof got))
                fail_msg("%s bound (%d,%d): (%g,%g,%g,%g), the example has (%g,%g,%g,%g)",
                         names[k], x, y, got[0], got[1], got[2], got[3], b[0], b[1], b[2], b[3]);
            bounds++;
        }
        fclose(f);
        /* every ray, in both models */
        snprintf(path, sizeof path, "%s/%s.csv", STRATA_SMOOTH_EXAMPLES, names[k]);
        f = fopen(path, "r");
        assert_non_null(f);
        while (fgets(line, sizeof line, f)) {
            float v[11];
            if (sscanf(line, "%f,%f,%f,%f,%f,%f,%f,%f,%f,%f,%f", &v[0], &v[1], &v[2], &v[3], &v[4],
                       &v[5], &v[6], &v[7], &v[8], &v[9], &v[10]) != 11)
                continue;
            float o[3] = {v[0], v[1], 1.0f}, d[3] = {v[2], v[3], v[4]};
            for (int s = 0; s < 2; s++) {
                st_hit h;
                st_trace_opts eo = {.method = ST_METHOD_EXACT, .surface = (st_surface)s};
                st_trace_ray(m, NULL, &eo, o, d, &h);
                const float *want = v + 5 + 3 * s;
                bool ok = want[0] == -1.0f ? !h.hit
                                           : h.hit && fabsf(h.x - want[0]) < 1e-4f &&
                                                 fabsf(h.y - want[1]) < 1e-4f &&
                                                 fabsf(h.h - want[2]) < 1e-4f;
                if (!ok)
                    fail_msg("%s %s ray from (%g,%g): (%g,%g,%g), the example has (%g,%g,%g)",
                             names[k], st_surface_name((st_surface)s), o[0], o[1], h.x, h.y, h.h,
                             want[0], want[1], want[2]);
            }
            rays++;
        }
        fclose(f);
        st_map_destroy(&m);
    }
    print_message("worked examples: %zu footprint bounds and %zu rays in both models agree\n",
                  bounds, rays);
    assert_true(bounds == 81 + 35 + 120 && rays == 120);
}

/* ---- the bound holds every solid point of its texel ---- */

static st_map *some_map(rng *r, int trial)
{
    int w = rng_int(r, 1, 45), h = rng_int(r, 1, 45);
    if (trial % 4 == 3) {
        st_map *m = NULL;
        assert_int_equal(st_scene_create(st_scene_names[(trial / 4) % 8], w, h, &m), ST_OK);
        return m;
    }
    return random_map(r, w, h, trial % 3);
}

static void test_bound_holds_the_solid(void **state)
{
    (void)state;
    rng r = {31};
    size_t points = 0;
    for (int trial = 0; trial < 40; trial++) {
        st_map *m = some_map(&r, trial);
        for (int j = 0; j < m->h; j++)
            for (int i = 0; i < m->w; i++) {
                float b[4];
                st_smooth_bound(m, i, j, b);
                assert_true(st_texel_is_canonical(b));
                for (int k = 0; k < 12; k++) {
                    double x = i + rng_f(&r), y = j + rng_f(&r), lo[2], hi[2];
                    int n = st_smooth_solid_at(m, x, y, lo, hi);
                    for (int q = 0; q < n; q++) {
                        bool in1 = b[ST_R] > b[ST_G] && lo[q] >= b[ST_G] - 1e-6 &&
                                   hi[q] <= b[ST_R] + 1e-6;
                        bool in2 = b[ST_B] > b[ST_A] && lo[q] >= b[ST_A] - 1e-6 &&
                                   hi[q] <= b[ST_B] + 1e-6;
                        if (!in1 && !in2)
                            fail_msg("%dx%d texel (%d,%d) at (%g,%g): solid [%g,%g] is outside "
                                     "its bound (%g,%g,%g,%g)",
                                     m->w, m->h, i, j, x, y, lo[q], hi[q], b[0], b[1], b[2], b[3]);
                    }
                    points++;
                }
            }
        st_map_destroy(&m);
    }
    print_message("the footprint bound held the solid at %zu sampled points\n", points);
}

/* ---- the exact reference against a dense march ---- */

static bool inside_at(const st_map *m, double x, double y, double h)
{
    double lo[2], hi[2];
    int n = st_smooth_solid_at(m, x, y, lo, hi);
    for (int k = 0; k < n; k++)
        if (h >= lo[k] && h <= hi[k])
            return true;
    return false;
}

static void test_reference_against_dense_march(void **state)
{
    (void)state;
    rng r = {77};
    size_t rays = 0, close = 0, hits = 0;
    for (int trial = 0; trial < 40; trial++) {
        st_map *m = some_map(&r, trial);
        for (int k = 0; k < 150; k++) {
            /* half from the top, descending (the pinned trace), half any ray */
            float o[3] = {rng_f(&r) * m->w, rng_f(&r) * m->h, 1.0f};
            float a = rng_f(&r) * 6.2831853f, dz = -(0.01f + rng_f(&r) * 2.0f);
            float d[3] = {cosf(a), sinf(a), dz};
            if (k & 1)
                tu_random_ray(&r, m->w, m->h, o, d, NULL);
            st_hit ref;
            st_trace_opts eo = {.method = ST_METHOD_EXACT, .surface = ST_SURFACE_SMOOTH};
            st_trace_ray(m, NULL, &eo, o, d, &ref);
            assert_false(ref.capped);
            /* march in steps of 1/200 texel of path: the first inside sample */
            double len = sqrt((double)d[0] * d[0] + (double)d[1] * d[1] + (double)d[2] * d[2]);
            double step = 0.005 / len, t = 0.0, first = -1.0;
            for (;; t += step) {
                double x = o[0] + t * d[0], y = o[1] + t * d[1], h = o[2] + t * d[2];
                if (h < 0.0 || h > 1.0 || x < 0.0 || y < 0.0 || x >= m->w || y >= m->h)
                    break;
                if (inside_at(m, x, y, h)) {
                    first = t;
                    break;
                }
            }
            /* nothing the march found lies before the reference's hit */
            if (first >= 0.0) {
                assert_true(ref.hit);
                assert_true(first >= ref.t - 1e-3 * step);
            }
            if (ref.hit) {
                hits++;
                /* the reference's hit lies on the solid */
                assert_true(inside_at(m, ref.x, ref.y, ref.h + 2e-5) ||
                            inside_at(m, ref.x, ref.y, ref.h - 2e-5) ||
                            inside_at(m, ref.x + 1e-4 * d[0], ref.y + 1e-4 * d[1], ref.h));
                /* and the march finds it within a step (slivers aside) */
                close += first >= 0.0 && first - ref.t <= 1.01 * step;
            } else {
                close += first < 0.0;
            }
            rays++;
        }
        st_map_destroy(&m);
    }
    print_message("smooth reference against a dense march: %zu rays (%zu hits), %zu within a "
                  "step\n", rays, hits, close);
    assert_true(close * 100 >= rays * 99);
}

/* ---- every method against the reference ---- */

typedef struct tally {
    size_t rays, agree, see_through, covers_sky, capped;
    double iters, fetches;
} tally;

static tally compare(const st_map *m, const st_pyramid *pyr[2], st_trace_opts o, const float d[3],
                     int g)
{
    tally c = {0};
    st_trace_opts eo = {.method = ST_METHOD_EXACT, .surface = o.surface};
    int red = st_method_reduce(o.method);
    for (int j = 0; j < g; j++)
        for (int i = 0; i < g; i++) {
            float org[3];
            st_hit a, ref;
            st_grid_origin(m->w, m->h, g, g, i, j, 1.0f, org);
            st_trace_ray(m, red >= 0 ? pyr[red] : NULL, &o, org, d, &a);
            st_trace_ray(m, NULL, &eo, org, d, &ref);
            c.rays++;
            c.agree += st_hit_agree(&a, &ref);
            c.see_through += ref.hit && !a.hit;
            c.covers_sky += !ref.hit && a.hit;
            c.capped += a.capped;
            c.iters += a.iters;
            c.fetches += a.fetches;
        }
    return c;
}

/* Every scene, elevations from 60 degrees down to 1, eight azimuths: maxmin
 * and maxmin-paper agree with the reference (float ties aside), never see
 * through, never cover sky, never reach the cap; maxmin-naive and relief
 * show their failures. */
static void test_methods_against_reference(void **state)
{
    (void)state;
    static const float els[] = {60, 30, 15, 5, 2, 1};
    size_t rays = 0, ties = 0, naive_holes = 0, relief_wrong = 0, relief_rays = 0;
    for (int si = 0; st_scene_names[si]; si++) {
        st_map *m = NULL;
        assert_int_equal(st_scene_create(st_scene_names[si], 97, 71, &m), ST_OK);
        const st_pyramid *pyr[2];
        st_pyramid *own[2];
        for (int r = 0; r < 2; r++) {
            assert_int_equal(st_pyramid_create_for(m, ST_SURFACE_SMOOTH, (st_reduce)r, &own[r]),
                             ST_OK);
            pyr[r] = own[r];
        }
        for (size_t ei = 0; ei < sizeof els / sizeof els[0]; ei++)
            for (int az = 7; az < 360; az += 45) {
                float a = (float)az * 3.14159265f / 180.0f, e = els[ei] * 3.14159265f / 180.0f;
                float d[3] = {cosf(e) * cosf(a), cosf(e) * sinf(a), -sinf(e) / m->depth};
                for (int mi = 0; mi < 2; mi++) {
                    st_trace_opts o = {.method = mi ? ST_METHOD_MAXMIN_PAPER : ST_METHOD_MAXMIN,
                                       .surface = ST_SURFACE_SMOOTH};
                    tally c = compare(m, pyr, o, d, 20);
                    rays += c.rays;
                    ties += c.rays - c.agree;
                    if (c.capped || c.agree * 1000 < c.rays * 999)
                        fail_msg("%s %s elevation %g azimuth %d: agree %zu of %zu, see-through %zu, "
                                 "covers-sky %zu, capped %zu",
                                 st_scene_names[si], st_method_name(o.method), els[ei], az, c.agree,
                                 c.rays, c.see_through, c.covers_sky, c.capped);
                }
                tally nv = compare(
                    m, pyr, (st_trace_opts){.method = ST_METHOD_MAXMIN_NAIVE}, d, 20);
                naive_holes += nv.see_through;
                if (els[ei] <= 15) {
                    tally rl = compare(m, pyr,
                                       (st_trace_opts){.method = ST_METHOD_RELIEF, .linear = 32,
                                                       .binary = 6},
                                       d, 20);
                    relief_wrong += rl.rays - rl.agree;
                    relief_rays += rl.rays;
                }
            }
        for (int r = 0; r < 2; r++)
            st_pyramid_destroy(&own[r]);
        st_map_destroy(&m);
    }
    print_message("smooth model, every scene, 60 to 1 degrees: maxmin and maxmin-paper on %zu rays, "
                  "%zu float ties; maxmin-naive sees through on %zu rays; relief-32-6 is wrong on "
                  "%zu of %zu rays at 15 degrees and below\n",
                  rays, ties, naive_holes, relief_wrong, relief_rays);
    assert_true(ties * 1000 <= rays);
    assert_true(naive_holes > 0);
    assert_true(relief_wrong * 50 >= relief_rays); /* 2 % or more */
}

/* ---- picking ---- */

static void test_pick_on_the_smooth_surface(void **state)
{
    (void)state;
    rng r = {5};
    for (int trial = 0; trial < 20; trial++) {
        st_map *m = some_map(&r, trial);
        for (int k = 0; k < 100; k++) {
            /* from the top, descending: the same as the reference trace */
            float o[3] = {rng_f(&r) * m->w, rng_f(&r) * m->h, 1.0f};
            float a = rng_f(&r) * 6.2831853f, d[3] = {cosf(a), sinf(a), -(0.02f + rng_f(&r))};
            st_hit p, t;
            st_trace_pick(m, ST_SURFACE_SMOOTH, o, d, &p);
            st_trace_ray(m, NULL, &(st_trace_opts){.method = ST_METHOD_EXACT}, o, d, &t);
            assert_int_equal(p.hit && !p.floor, t.hit); /* a trace's miss is a pick on the floor */
            if (t.hit)
                assert_true(st_hit_agree(&p, &t));
            /* climbing from below a solid point (just past the hit along the
             * ray, so that a hit on a texel's face is inside that texel): it is
             * found on the way up */
            float bx = t.x + 1e-3f * d[0], by = t.y + 1e-3f * d[1];
            if (t.hit && t.h > 0.05f && bx >= 0 && by >= 0 && bx < m->w && by < m->h) {
                float below[3] = {bx, by, t.h * 0.5f}, up[3] = {0.0f, 0.0f, 1.0f};
                double lo[2], hi[2];
                int n = st_smooth_solid_at(m, bx, by, lo, hi);
                bool in_solid = false;
                for (int q = 0; q < n; q++)
                    in_solid |= below[2] >= lo[q] && below[2] <= hi[q];
                st_trace_pick(m, ST_SURFACE_SMOOTH, below, up, &p);
                if (!p.hit)
                    fail_msg("%dx%d: climbing from (%.9g,%.9g,%.9g) found nothing; the hit from "
                             "the top was at %.9g (in solid below: %d, n %d)",
                             m->w, m->h, below[0], below[1], below[2], t.h, in_solid, n);
                if (in_solid)
                    assert_true(p.h == below[2]); /* already inside: the start */
                else
                    assert_true(p.h > below[2] && p.h <= t.h + 2e-3f);
            }
        }
        st_map_destroy(&m);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_worked_examples),
        cmocka_unit_test(test_bound_holds_the_solid),
        cmocka_unit_test(test_reference_against_dense_march),
        cmocka_unit_test(test_methods_against_reference),
        cmocka_unit_test(test_pick_on_the_smooth_surface),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
