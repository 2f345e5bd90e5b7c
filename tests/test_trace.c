/* Ray search (docs/DESIGN.md section 3): the exact walk against a dense march, and
 * every method against the exact walk. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "pyramid.h"
#include "result.h"
#include "scenes.h"
#include "testutil.h"
#include "trace.h"

/* A map, its surface model and its two pyramids of that model. */
typedef struct tracer {
    st_map *m;
    st_surface surface;
    st_pyramid *gap, *paper;
} tracer;

static tracer make_tracer_for(st_map *m, st_surface surface)
{
    tracer t = {m, surface, NULL, NULL};
    assert_int_equal(st_pyramid_create_for(m, surface, ST_REDUCE_GAP, &t.gap), ST_OK);
    assert_int_equal(st_pyramid_create_for(m, surface, ST_REDUCE_PAPER, &t.paper), ST_OK);
    return t;
}

static tracer make_tracer(st_map *m) { return make_tracer_for(m, ST_SURFACE_COLUMNS); }

static void free_tracer(tracer *t)
{
    st_pyramid_destroy(&t->gap);
    st_pyramid_destroy(&t->paper);
    st_map_destroy(&t->m);
}

static void trace(const tracer *t, st_trace_opts o, const float org[3], const float dir[3],
                  st_hit *out)
{
    int red = st_method_reduce(o.method);
    const st_pyramid *p = red == ST_REDUCE_GAP ? t->gap : red == ST_REDUCE_PAPER ? t->paper : NULL;
    o.surface = t->surface;
    st_trace_ray(t->m, p, &o, org, dir, out);
}

static void dir_from(float az_deg, float dz, float out[3])
{
    float a = az_deg * 3.14159265f / 180.0f;
    out[0] = cosf(a);
    out[1] = sinf(a);
    out[2] = dz;
}

/* Counts over a grid of rays. */
typedef struct tally {
    size_t rays, agree, see_through, covers_sky, capped;
    double iters;
} tally;

static tally compare_grid(const tracer *t, st_trace_opts o, const float dir[3], int g)
{
    tally c = {0};
    st_trace_opts eo = {.method = ST_METHOD_EXACT};
    for (int j = 0; j < g; j++)
        for (int i = 0; i < g; i++) {
            float org[3];
            st_hit a, ref;
            st_grid_origin(t->m->w, t->m->h, g, g, i, j, 1.0f, org);
            trace(t, o, org, dir, &a);
            trace(t, eo, org, dir, &ref);
            c.rays++;
            c.agree += st_hit_agree(&a, &ref);
            c.see_through += ref.hit && !a.hit;
            c.covers_sky += !ref.hit && a.hit;
            c.capped += a.capped;
            c.iters += a.iters;
        }
    return c;
}

/* Is the point (x,y,h) on the solid of the column it lies in, allowing for it
 * lying on a face between two columns? */
static bool on_solid(const st_map *m, float x, float y, float h)
{
    for (int dy = -1; dy <= 1; dy++)
        for (int dx = -1; dx <= 1; dx++) {
            int cx = (int)floorf(x + dx * 1e-4f), cy = (int)floorf(y + dy * 1e-4f);
            if (cx < 0 || cy < 0 || cx >= m->w || cy >= m->h)
                continue;
            const float *t = tu_texel_c(m, cx, cy);
            if (st_texel_inside(t, h + 1e-5f) || st_texel_inside(t, h - 1e-5f) ||
                st_texel_inside(t, h))
                return true;
        }
    return false;
}

static void test_exact_against_dense_march(void **state)
{
    (void)state;
    rng r = {2024};
    size_t rays = 0, close = 0;
    for (int trial = 0; trial < 12; trial++) {
        st_map *m = random_map(&r, rng_int(&r, 1, 40), rng_int(&r, 1, 40), trial % 3);
        for (int k = 0; k < 400; k++) {
            /* half from the top, descending (the pinned trace), half any ray */
            float o[3] = {rng_f(&r) * m->w, rng_f(&r) * m->h, 1.0f};
            float d[3];
            dir_from(rng_f(&r) * 360.0f, -(0.01f + rng_f(&r) * 2.0f), d);
            if (k & 1)
                tu_random_ray(&r, m->w, m->h, o, d, NULL);
            st_hit ref;
            st_trace_opts eo = {.method = ST_METHOD_EXACT, .surface = ST_SURFACE_COLUMNS};
            st_trace_ray(m, NULL, &eo, o, d, &ref);
            assert_false(ref.capped);
            /* march in small steps to where the ray leaves the volume: the
             * first inside sample */
            double tv = d[2] < 0 ? o[2] / -(double)d[2] : d[2] > 0 ? (1.0 - o[2]) / d[2] : 1e30;
            double tx = d[0] > 0 ? (m->w - o[0]) / d[0] : d[0] < 0 ? -o[0] / (double)d[0] : 1e30;
            double ty = d[1] > 0 ? (m->h - o[1]) / d[1] : d[1] < 0 ? -o[1] / (double)d[1] : 1e30;
            double step = fmin(tv, fmin(tx, ty)) / 20000.0, ts = -1.0;
            for (int s = 0; s <= 20000; s++) {
                double t = s * step;
                double x = o[0] + t * d[0], y = o[1] + t * d[1], h = o[2] + t * d[2];
                if (x < 0 || y < 0 || x >= m->w || y >= m->h || h < 0 || h > 1)
                    break;
                if (st_texel_inside(tu_texel_c(m, (int)x, (int)y), (float)h)) {
                    ts = t;
                    break;
                }
            }
            rays++;
            if (ts >= 0.0) {
                /* nothing inside before the exact hit */
                assert_true(ref.hit);
                assert_true(ref.t <= ts + 1e-4 * (1.0 + ts));
            }
            if (ref.hit) /* the exact hit lies on the solid */
                assert_true(on_solid(m, ref.x, ref.y, ref.h));
            if ((ts < 0.0 && !ref.hit) || (ts >= 0.0 && ts - ref.t <= step * 1.01 + 1e-5))
                close++;
        }
        st_map_destroy(&m);
    }
    /* slivers thinner than the march step are all the walk may find alone */
    assert_true(close >= rays * 99 / 100);
}

static const float steep_dz = -1.5f, grazing_dz = -0.005f;

static void check_exact_methods(tracer *t, const char *label)
{
    const st_method methods[2] = {ST_METHOD_MAXMIN, ST_METHOD_MAXMIN_PAPER};
    const float dzs[3] = {steep_dz, -0.08f, grazing_dz};
    for (int mi = 0; mi < 2; mi++)
        for (int di = 0; di < 3; di++)
            for (int az = 0; az < 360; az += 37) {
                float d[3];
                dir_from((float)az + 0.5f, dzs[di], d);
                st_trace_opts o = {.method = methods[mi]};
                tally c = compare_grid(t, o, d, 48);
                if (c.agree * 1000 < c.rays * 999 || c.capped)
                    fail_msg("%s %s dz=%g az=%d: agree %zu of %zu, capped %zu", label,
                             st_method_name(methods[mi]), dzs[di], az, c.agree, c.rays,
                             c.capped);
            }
}

static void test_pyramid_methods_exact_on_scenes(void **state)
{
    (void)state;
    const char *scenes[] = {"seams", "thin", "arches", "default", "weave", "random"};
    for (size_t i = 0; i < sizeof scenes / sizeof scenes[0]; i++) {
        st_map *m = NULL;
        assert_int_equal(st_scene_create(scenes[i], 131, 77, &m), ST_OK);
        tracer t = make_tracer(m);
        check_exact_methods(&t, scenes[i]);
        free_tracer(&t);
    }
}

static void test_pyramid_methods_exact_on_random_maps(void **state)
{
    (void)state;
    rng r = {555};
    for (int trial = 0; trial < 6; trial++) {
        tracer t = make_tracer(random_map(&r, rng_int(&r, 1, 90), rng_int(&r, 1, 90), trial % 3));
        check_exact_methods(&t, "random map");
        free_tracer(&t);
    }
}

static void test_naive_shows_seam_holes(void **state)
{
    (void)state;
    st_map *m = NULL;
    assert_int_equal(st_scene_create("seams", 256, 128, &m), ST_OK);
    tracer t = make_tracer(m);
    float d[3];
    dir_from(20.0f, -0.5f, d);
    tally naive = compare_grid(&t, (st_trace_opts){.method = ST_METHOD_MAXMIN_NAIVE}, d, 96);
    tally paper = compare_grid(&t, (st_trace_opts){.method = ST_METHOD_MAXMIN_PAPER}, d, 96);
    print_message("maxmin-naive on seams: %zu of %zu rays see through the seams "
                  "(maxmin-paper: %zu)\n",
                  naive.see_through, naive.rays, paper.see_through);
    assert_true(naive.see_through > naive.rays / 50); /* the holes are there */
    assert_int_equal(paper.see_through, 0);           /* and the B > G check closes them */
    assert_int_equal(paper.covers_sky, 0);
    free_tracer(&t);
}

static void test_relief_misses_thin_walls_at_grazing(void **state)
{
    (void)state;
    st_map *m = NULL;
    assert_int_equal(st_scene_create("thin", 128, 128, &m), ST_OK);
    tracer t = make_tracer(m);
    float d[3];
    dir_from(3.0f, -0.02f, d);
    tally relief =
        compare_grid(&t, (st_trace_opts){.method = ST_METHOD_RELIEF, .linear = 16, .binary = 6}, d, 64);
    tally mm = compare_grid(&t, (st_trace_opts){.method = ST_METHOD_MAXMIN}, d, 64);
    print_message("relief N=16 on thin walls at dz=-0.02: %zu of %zu rays see through "
                  "(maxmin: %zu)\n",
                  relief.see_through, relief.rays, mm.see_through);
    assert_true(relief.agree * 2 < relief.rays); /* most rays are wrong */
    assert_true(relief.see_through > relief.rays / 10);
    assert_int_equal(mm.see_through, 0);
    /* a very fine linear search converges to the exact answer on smooth relief */
    st_map *s = NULL;
    assert_int_equal(st_scene_create("single", 64, 64, &s), ST_OK);
    tracer ts = make_tracer(s);
    dir_from(30.0f, -0.7f, d);
    size_t ok = 0, n = 0;
    for (int j = 0; j < 32; j++)
        for (int i = 0; i < 32; i++) {
            float o[3];
            st_hit a, ref;
            st_grid_origin(64, 64, 32, 32, i, j, 1.0f, o);
            trace(&ts, (st_trace_opts){.method = ST_METHOD_RELIEF, .linear = 8192, .binary = 16},
                  o, d, &a);
            trace(&ts, (st_trace_opts){.method = ST_METHOD_EXACT}, o, d, &ref);
            n++;
            ok += a.hit == ref.hit && (!a.hit || fabsf(a.t - ref.t) < 1e-3f);
        }
    assert_true(ok >= n * 98 / 100);
    free_tracer(&ts);
    free_tracer(&t);
}

static void test_gap_needs_fewer_iterations_on_seams(void **state)
{
    (void)state;
    st_map *m = NULL;
    assert_int_equal(st_scene_create("seams", 200, 200, &m), ST_OK);
    tracer t = make_tracer(m);
    float d[3];
    dir_from(10.0f, -0.05f, d);
    tally gap = compare_grid(&t, (st_trace_opts){.method = ST_METHOD_MAXMIN}, d, 64);
    tally paper = compare_grid(&t, (st_trace_opts){.method = ST_METHOD_MAXMIN_PAPER}, d, 64);
    print_message("seams, dz=-0.05: maxmin %.2f, maxmin-paper %.2f iterations per ray\n",
                  gap.iters / gap.rays, paper.iters / paper.rays);
    assert_true(gap.iters < paper.iters);
    free_tracer(&t);
}

static void test_boundaries_and_axis_rays(void **state)
{
    (void)state;
    rng r = {31337};
    size_t rays = 0, ties = 0;
    const char *scenes[] = {"seams", "thin", "random"};
    for (size_t si = 0; si < 3; si++) {
        st_map *m = NULL;
        assert_int_equal(st_scene_create(scenes[si], 64, 48, &m), ST_OK);
        tracer t = make_tracer(m);
        const float dirs[][3] = {{1, 0, -0.05f}, {-1, 0, -0.05f}, {0, 1, -0.05f}, {0, -1, -0.05f},
                                 {0, 0, -1},     {1, 1, -0.05f},  {-1, 1, -0.3f}, {1, -1, -0.01f},
                                 {-1, -1, -2}, {0.5f, 0, -0.005f}};
        for (size_t di = 0; di < sizeof dirs / sizeof dirs[0]; di++)
            for (int k = 0; k < 300; k++) {
                /* origins on texel corners and node boundaries (multiples of 8, 16, ...) */
                int step = 1 << rng_int(&r, 0, 4);
                float o[3] = {(float)(step * rng_int(&r, 0, (m->w - 1) / step)),
                              (float)(step * rng_int(&r, 0, (m->h - 1) / step)), 1.0f};
                if (k & 1)
                    o[1] += 0.5f; /* on a vertical face only */
                st_hit ref;
                trace(&t, (st_trace_opts){.method = ST_METHOD_EXACT}, o, dirs[di], &ref);
                for (int mi = 0; mi < 2; mi++) {
                    st_hit a;
                    st_method meth = mi ? ST_METHOD_MAXMIN_PAPER : ST_METHOD_MAXMIN;
                    trace(&t, (st_trace_opts){.method = meth}, o, dirs[di], &a);
                    assert_false(a.capped);
                    rays++;
                    if (st_hit_agree(&a, &ref))
                        continue;
                    /* A ray that starts on a boundary can graze an edge or a
                     * corner exactly; float rounding then decides which side it
                     * passes. Accept the answer when the exact walk gives it
                     * for a ray moved by 1e-3 texel. */
                    bool tie = false;
                    for (int p = 0; p < 4 && !tie; p++) {
                        float q[3] = {o[0] + ((p & 1) ? 1e-3f : -1e-3f),
                                      o[1] + ((p & 2) ? 1e-3f : -1e-3f), 1.0f};
                        st_hit e;
                        trace(&t, (st_trace_opts){.method = ST_METHOD_EXACT}, q, dirs[di], &e);
                        tie = e.hit == a.hit &&
                              (!a.hit || (fabsf(e.x - a.x) < 2e-3f && fabsf(e.y - a.y) < 2e-3f));
                    }
                    if (!tie)
                        fail_msg("%s %s o=(%g,%g) d=(%g,%g,%g): %d (%g,%g,%g) vs exact %d "
                                 "(%g,%g,%g)",
                                 scenes[si], st_method_name(meth), o[0], o[1], dirs[di][0],
                                 dirs[di][1], dirs[di][2], a.hit, a.x, a.y, a.h, ref.hit, ref.x,
                                 ref.y, ref.h);
                    ties++;
                }
            }
        free_tracer(&t);
    }
    print_message("boundary and axis rays: %zu rays, %zu exact ties on edges\n", rays, ties);
    assert_true(ties * 50 <= rays);
}

/* Picking from the top along a descending ray is the exact walk; from inside
 * the volume, climbing rays find the underside of what is above. */
static void test_pick(void **state)
{
    (void)state;
    rng r = {8080};
    st_map *m = random_map(&r, 50, 40, 2);
    for (int k = 0; k < 2000; k++) {
        float o[3] = {rng_f(&r) * 50, rng_f(&r) * 40, 1.0f}, d[3];
        dir_from(rng_f(&r) * 360.0f, -(0.01f + rng_f(&r)), d);
        st_hit a, b;
        st_trace_pick(m, ST_SURFACE_COLUMNS, o, d, &a);
        st_trace_ray(m, NULL, &(st_trace_opts){.method = ST_METHOD_EXACT, .surface = ST_SURFACE_COLUMNS},
                     o, d, &b);
        /* where the trace misses (pinned: h = 0 is a miss), the pick is on
         * the floor, where the ray reaches h = 0 inside the map */
        assert_int_equal(a.hit && !a.floor, b.hit);
        if (b.hit)
            assert_true(fabsf(a.x - b.x) < 1e-4f && fabsf(a.y - b.y) < 1e-4f);
        float tf = o[2] / -d[2], fx = o[0] + tf * d[0], fy = o[1] + tf * d[1];
        bool inside = fx >= 0.0f && fy >= 0.0f && fx < 50.0f && fy < 40.0f;
        if (!b.hit && a.floor != inside && fabsf(fx) > 1e-3f && fabsf(fy) > 1e-3f &&
            fabsf(fx - 50.0f) > 1e-3f && fabsf(fy - 40.0f) > 1e-3f)
            fail_msg("ray %d: the floor at (%g,%g) is %s the map, picked %d", k, fx, fy,
                     inside ? "inside" : "outside", a.floor);
        if (a.floor)
            assert_true(a.h == 0.0f && fabsf(a.x - fx) < 1e-3f && fabsf(a.y - fy) < 1e-3f);
    }
    st_map_destroy(&m);
    /* an empty map: every descending ray from the top picks the floor */
    assert_int_equal(st_map_create(16, 12, &m), ST_OK);
    for (int s = 0; s < 2; s++) {
        float o[3] = {3.25f, 4.5f, 1.0f}, d[3] = {0.5f, 0.25f, -0.25f};
        st_hit a;
        st_trace_pick(m, (st_surface)s, o, d, &a);
        assert_true(a.hit && a.floor && a.h == 0.0f);
        assert_true(fabsf(a.x - 5.25f) < 1e-5f && fabsf(a.y - 5.5f) < 1e-5f);
    }
    st_map_destroy(&m);
    /* a bridge [0.6,0.8] over nothing: a ray from below, climbing, meets 0.6 */
    m = NULL;
    assert_int_equal(st_map_create(8, 8, &m), ST_OK);
    for (int i = 0; i < 64; i++) {
        m->px[i * 4] = 0.8f;
        m->px[i * 4 + 1] = 0.6f;
    }
    float o[3] = {0.5f, 4.5f, 0.2f}, d[3] = {1.0f, 0.0f, 0.1f};
    st_hit h;
    st_trace_pick(m, ST_SURFACE_COLUMNS, o, d, &h);
    assert_true(h.hit && fabsf(h.h - 0.6f) < 1e-6f && fabsf(h.x - 4.5f) < 1e-4f);
    st_map_destroy(&m);
}

/* Stability where other methods fail: every scene, view elevations from 60
 * degrees down to 1 (in world units, with the map's relief depth), azimuths
 * all around. The exact pyramid methods never see through, never cover sky,
 * and no ray reaches the cap. */
static void test_stability_sweep(void **state)
{
    (void)state;
    static const float els[] = {60, 30, 15, 5, 2, 1};
    size_t rays = 0, ties = 0;
    for (int si = 0; st_scene_names[si]; si++) {
        st_map *m = NULL;
        assert_int_equal(st_scene_create(st_scene_names[si], 97, 71, &m), ST_OK);
        tracer t = make_tracer(m);
        for (size_t ei = 0; ei < sizeof els / sizeof els[0]; ei++)
            for (int az = 7; az < 360; az += 45) {
                float a = (float)az * 3.14159265f / 180.0f, e = els[ei] * 3.14159265f / 180.0f;
                float d[3] = {cosf(e) * cosf(a), cosf(e) * sinf(a), -sinf(e) / m->depth};
                for (int mi = 0; mi < 2; mi++) {
                    st_trace_opts o = {.method = mi ? ST_METHOD_MAXMIN_PAPER : ST_METHOD_MAXMIN};
                    tally c = compare_grid(&t, o, d, 24);
                    rays += c.rays;
                    ties += c.rays - c.agree;
                    if (c.capped || c.see_through || c.covers_sky)
                        fail_msg("%s %s elevation %g azimuth %d: see-through %zu, covers-sky %zu, "
                                 "capped %zu",
                                 st_scene_names[si], st_method_name(o.method), els[ei], az,
                                 c.see_through, c.covers_sky, c.capped);
                }
            }
        free_tracer(&t);
    }
    print_message("stability sweep: %zu rays, %zu hit positions off by more than the tolerance\n",
                  rays, ties);
    assert_true(ties * 1000 <= rays);
}

/* Any ray (tu_random_ray: rising, level or descending, from anywhere in the
 * volume, its faces included) on every scene and on random maps at odd
 * sizes, both surface models: maxmin and maxmin-paper search the pyramid
 * and agree with the exact walk, never see through, never cover sky and
 * never reach the cap, and cost far fewer steps than the walk. */
static void test_any_ray_on_the_pyramid(void **state)
{
    (void)state;
    rng r = {8086};
    size_t rays = 0, ties = 0;
    double iters[3] = {0, 0, 0}, cells[3] = {0, 0, 0};
    for (int si = 0; si <= 8; si++) {
        st_map *m = NULL;
        if (st_scene_names[si])
            assert_int_equal(st_scene_create(st_scene_names[si], 97, 71, &m), ST_OK);
        else
            m = random_map(&r, rng_int(&r, 1, 90), rng_int(&r, 1, 90), si % 3);
        const char *name = st_scene_names[si] ? st_scene_names[si] : "random map";
        for (int sf = 0; sf < 2; sf++) {
            tracer t = make_tracer_for(m, (st_surface)sf);
            for (int mi = 0; mi < 2; mi++) {
                tally c = {0};
                rng rr = {(uint64_t)(si * 10 + sf + 1)};
                for (int k = 0; k < 1500; k++) {
                    float o[3], d[3];
                    int kind;
                    tu_random_ray(&rr, m->w, m->h, o, d, &kind);
                    st_hit a, ref;
                    trace(&t, (st_trace_opts){.method = mi ? ST_METHOD_MAXMIN_PAPER
                                                           : ST_METHOD_MAXMIN},
                          o, d, &a);
                    trace(&t, (st_trace_opts){.method = ST_METHOD_EXACT}, o, d, &ref);
                    c.rays++;
                    c.agree += st_hit_agree(&a, &ref);
                    c.see_through += ref.hit && !a.hit;
                    c.covers_sky += !ref.hit && a.hit;
                    c.capped += a.capped;
                    if (mi == 0) {
                        iters[kind] += a.iters;
                        cells[kind] += ref.iters;
                    }
                }
                rays += c.rays;
                ties += c.rays - c.agree;
                if (c.agree * 1000 < c.rays * 999 || c.capped || c.see_through || c.covers_sky)
                    fail_msg("%s %dx%d, %s model, %s: agree %zu of %zu, see-through %zu, "
                             "covers-sky %zu, capped %zu",
                             name, m->w, m->h, st_surface_name((st_surface)sf),
                             mi ? "maxmin-paper" : "maxmin", c.agree, c.rays, c.see_through,
                             c.covers_sky, c.capped);
            }
            t.m = NULL; /* the map is this loop's */
            free_tracer(&t);
        }
        st_map_destroy(&m);
    }
    print_message("any ray: %zu rays, %zu off by more than the tolerance; maxmin steps per ray "
                  "against the exact walk's cells: rising %.2f / %.2f, level %.2f / %.2f, "
                  "descending %.2f / %.2f\n",
                  rays, ties, iters[0], cells[0], iters[1], cells[1], iters[2], cells[2]);
    for (int k = 0; k < 3; k++)
        assert_true(iters[k] * 2 < cells[k]);
}

/* Rays that start on the faces of cells inside the volume (texel corners
 * and edges, and the smooth model's quarter lines), in every quadrant, at
 * any height: a start is in its own cell (cells are half-open), whichever
 * way the ray heads, as the exact walk has it; the pyramid methods agree
 * with it, the start tested first where the ray heads out of its cell. */
static void test_rays_from_cell_faces(void **state)
{
    (void)state;
    size_t rays = 0, agree = 0, at_start = 0;
    for (int si = 0; st_scene_names[si]; si++) {
        st_map *m = NULL;
        assert_int_equal(st_scene_create(st_scene_names[si], 67, 45, &m), ST_OK);
        for (int sf = 0; sf < 2; sf++) {
            tracer t = make_tracer_for(m, (st_surface)sf);
            rng r = {(uint64_t)(900 + si * 2 + sf)};
            for (int k = 0; k < 1200; k++) {
                float step = sf == ST_SURFACE_SMOOTH && (k & 1) ? 0.5f : 1.0f;
                float o[3] = {step * (float)rng_int(&r, 0, (int)((m->w - 1) / step)),
                              step * (float)rng_int(&r, 0, (int)((m->h - 1) / step)), rng_f(&r)};
                if (k % 3 == 0)
                    o[1] += 0.37f * rng_f(&r); /* on an x face only */
                float a = (0.05f + 0.9f * rng_f(&r)) * 1.5707963f + (float)(k % 4) * 1.5707963f;
                float d[3] = {cosf(a), sinf(a), (rng_f(&r) - 0.5f) * 0.4f * (float)(k % 3)};
                st_hit ref;
                trace(&t, (st_trace_opts){.method = ST_METHOD_EXACT}, o, d, &ref);
                at_start += ref.hit && ref.t == 0.0f;
                for (int mi = 0; mi < 2; mi++) {
                    st_hit h;
                    trace(&t, (st_trace_opts){.method = mi ? ST_METHOD_MAXMIN_PAPER : ST_METHOD_MAXMIN},
                          o, d, &h);
                    rays++;
                    agree += st_hit_agree(&h, &ref);
                    if (ref.hit && !h.hit)
                        fail_msg("%s %s, %s: the ray from (%g, %g, %g) along (%g, %g, %g) sees "
                                 "through: the exact walk hits at (%g, %g, %g)",
                                 st_scene_names[si], st_surface_name((st_surface)sf),
                                 mi ? "maxmin-paper" : "maxmin", o[0], o[1], o[2], d[0], d[1],
                                 d[2], ref.x, ref.y, ref.h);
                }
            }
            t.m = NULL;
            free_tracer(&t);
        }
        st_map_destroy(&m);
    }
    print_message("rays from cell faces: %zu, %zu agree; %zu start inside\n", rays, agree,
                  at_start);
    assert_true(agree * 1000 >= rays * 999);
    assert_true(at_start * 10 >= rays / 2 / 10); /* many start in the solid */
}

/* The plain search of the column model on the gap pyramid, written apart
 * from core/trace.c: from the root, a node whose two intervals the ray's
 * segment over it meets neither is skipped to its exit, one level up;
 * otherwise the ray advances to its first entry and descends. Returns the
 * iterations (nodes visited), in double precision. */
static int plain_search(const st_map *m, const st_pyramid *p, const float of[3],
                        const float df[3])
{
    const double o[3] = {of[0], of[1], of[2]}, d[3] = {df[0], df[1], df[2]};
    const int top = p->levels - 1, W = p->lv[0].w, H = p->lv[0].h;
    double tend = d[2] > 0 ? (1 - o[2]) / d[2] : d[2] < 0 ? o[2] / -d[2] : INFINITY;
    for (int a = 0; a < 2; a++)
        if (d[a] != 0)
            tend = fmin(tend, ((d[a] > 0 ? (a ? H : W) : 0) - o[a]) / d[a]);
    double t = 0;
    int k = top, it = 0, x = 0, y = 0;
    while (it < 100000) {
        it++;
        double s = (double)(1 << k), ex[2];
        int n[2] = {x, y};
        for (int a = 0; a < 2; a++)
            ex[a] = d[a] > 0 ? ((n[a] + 1) * s - o[a]) / d[a] : d[a] < 0 ? (n[a] * s - o[a]) / d[a]
                                                                          : INFINITY;
        double t1 = fmin(fmin(ex[0], ex[1]), tend), first = INFINITY;
        float v[4];
        st_pyramid_get(p, m, k, x, y, v);
        for (int b = 0; b < 2; b++) {
            double hi = v[2 * b], lo = v[2 * b + 1];
            if (!(hi > lo))
                continue;
            /* the segment [t, t1] against [lo, hi] */
            double h0 = o[2] + t * d[2], h1 = o[2] + t1 * d[2];
            if (fmax(h0, h1) >= lo && fmin(h0, h1) <= hi)
                first = fmin(first, h0 >= lo && h0 <= hi ? t : (h0 > hi ? hi - o[2] : lo - o[2]) / d[2]);
        }
        if (first <= t1) {
            if (k == 0)
                return it;
            t = fmax(t, first);
            k--;
            double cs = (double)(1 << k);
            /* the child the ray is in from t on: by when it crosses the mid
             * line, so that a ray on the line goes where it is heading */
            for (int a = 0; a < 2; a++) {
                int *c = a ? &y : &x;
                double mid = (2 * *c + 1) * cs, tm = d[a] != 0 ? (mid - o[a]) / d[a] : 0;
                bool hi = d[a] > 0 ? t >= tm : d[a] < 0 ? t < tm : o[a] >= mid;
                *c = 2 * *c + hi;
            }
            x = x < p->lv[k].w ? x : p->lv[k].w - 1;
            y = y < p->lv[k].h ? y : p->lv[k].h - 1;
            continue;
        }
        if (t1 >= tend)
            return it;
        t = t1;
        x += ex[0] <= ex[1] ? (d[0] > 0 ? 1 : -1) : 0;
        y += ex[1] <= ex[0] ? (d[1] > 0 ? 1 : -1) : 0;
        if (x < 0 || y < 0 || x >= p->lv[k].w || y >= p->lv[k].h)
            return it;
        if (k < top) {
            k++;
            x >>= 1;
            y >>= 1;
        }
    }
    return it;
}

/* A rising ray on the column model costs no more iterations than the plain
 * search (plain_search) does, on every scene: over the same rays, the mean
 * of maxmin's iterations is at most the plain search's. The empty map is
 * the exception: there the plain search's first node, the root, says that
 * nothing is anywhere, while maxmin starts at the level as wide as the
 * ray's path and needs two or three of its nodes to say so. */
static void test_rising_rays_cost_no_more_than_the_plain_search(void **state)
{
    (void)state;
    for (int si = 0; st_scene_names[si]; si++) {
        st_map *m = NULL;
        assert_int_equal(st_scene_create(st_scene_names[si], 203, 157, &m), ST_OK);
        tracer t = make_tracer(m);
        rng r = {(uint64_t)(700 + si)};
        double ours = 0, plain = 0;
        int n = 0;
        while (n < 2000) {
            float o[3], d[3];
            int kind;
            tu_random_ray(&r, m->w, m->h, o, d, &kind);
            if (kind != 0)
                continue;
            st_hit a;
            trace(&t, (st_trace_opts){.method = ST_METHOD_MAXMIN}, o, d, &a);
            ours += a.iters;
            plain += plain_search(m, t.gap, o, d);
            n++;
        }
        print_message("%s: rising rays, maxmin %.2f iterations per ray, the plain search %.2f\n",
                      st_scene_names[si], ours / n, plain / n);
        if (strcmp(st_scene_names[si], "empty"))
            assert_true(ours <= plain);
        else
            assert_true(ours <= 2.0 * plain);
        free_tracer(&t);
    }
}

static void test_misses_cap_and_empty(void **state)
{
    (void)state;
    st_map *m = NULL;
    assert_int_equal(st_scene_create("empty", 33, 17, &m), ST_OK);
    tracer t = make_tracer(m);
    /* an empty map: every method, the exact walk too, misses every ray */
    float d[3] = {1.0f, 0.3f, -0.2f};
    for (int mi = 0; mi < ST_METHOD_COUNT; mi++)
        for (int j = 0; j < 16; j++)
            for (int i = 0; i < 16; i++) {
                float org[3];
                st_hit a;
                st_grid_origin(33, 17, 16, 16, i, j, 1.0f, org);
                trace(&t, (st_trace_opts){.method = (st_method)mi}, org, d, &a);
                assert_false(a.hit);
                assert_false(a.capped);
                assert_true(a.x == -1.0f && a.y == -1.0f && a.h == -1.0f);
            }
    free_tracer(&t);

    assert_int_equal(st_scene_create("thin", 256, 256, &m), ST_OK);
    t = make_tracer(m);
    float o[3] = {0.5f, 128.5f, 1.0f}, g[3] = {1.0f, 0.001f, -0.001f};
    st_hit a;
    trace(&t, (st_trace_opts){.method = ST_METHOD_MAXMIN, .max_iter = 3}, o, g, &a);
    assert_true(a.capped);
    assert_false(a.hit);
    assert_int_equal(a.iters, 3);
    trace(&t, (st_trace_opts){.method = ST_METHOD_MAXMIN}, o, g, &a);
    assert_false(a.capped);
    assert_true(a.hit);
    /* a ray that starts outside the map misses at once */
    float out[3] = {-1.0f, 5.0f, 1.0f};
    trace(&t, (st_trace_opts){.method = ST_METHOD_MAXMIN}, out, g, &a);
    assert_false(a.hit);
    assert_int_equal(a.iters, 0);
    free_tracer(&t);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_exact_against_dense_march),
        cmocka_unit_test(test_pyramid_methods_exact_on_scenes),
        cmocka_unit_test(test_pyramid_methods_exact_on_random_maps),
        cmocka_unit_test(test_naive_shows_seam_holes),
        cmocka_unit_test(test_relief_misses_thin_walls_at_grazing),
        cmocka_unit_test(test_gap_needs_fewer_iterations_on_seams),
        cmocka_unit_test(test_boundaries_and_axis_rays),
        cmocka_unit_test(test_stability_sweep),
        cmocka_unit_test(test_pick),
        cmocka_unit_test(test_misses_cap_and_empty),
        cmocka_unit_test(test_any_ray_on_the_pyramid),
        cmocka_unit_test(test_rays_from_cell_faces),
        cmocka_unit_test(test_rising_rays_cost_no_more_than_the_plain_search),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
