/* Sculpting (docs/DESIGN.md section 5): brushes, strokes, dirty tiles, incremental
 * rebuilds and undo, against brute-force references. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <cmocka.h>

#include "doc.h"
#include "result.h"
#include "scenes.h"
#include "testutil.h"

static st_presets presets;

static const st_brush *preset(const char *name)
{
    const st_brush *b = st_presets_find(&presets, name);
    assert_non_null(b);
    return b;
}

static st_map *flat_map(int w, int h, float top)
{
    st_map *m = NULL;
    assert_int_equal(st_map_create(w, h, &m), ST_OK);
    for (int i = 0; i < w * h; i++)
        m->px[i * 4] = top;
    return m;
}

static size_t map_bytes(const st_map *m) { return (size_t)m->w * m->h * 4 * sizeof(float); }

static void test_random_strokes_with_undo(void **state)
{
    (void)state;
    static const char *const kinds[] = {"raise", "lower", "smooth", "flatten", "set",
                                        "noise", "add",   "carve",  "add-box", "carve-box"};
    rng r = {77};
    const int sizes[][2] = {{1, 1}, {7, 3}, {33, 65}, {97, 61}, {128, 128}, {150, 41}, {257, 129}};
    size_t two_to_four = 0, four_to_two = 0, gaps_closed = 0;
    for (size_t si = 0; si < sizeof sizes / sizeof sizes[0]; si++) {
        int w = sizes[si][0], h = sizes[si][1];
        st_map *m = random_map(&r, w, h, si % 2 ? 1 : 2);
        if (si == 4) { /* seams: 4-layer and 2-layer stripes */
            st_map_destroy(&m);
            assert_int_equal(st_scene_create("seams", w, h, &m), ST_OK);
        }
        st_doc *d = NULL;
        assert_int_equal(st_doc_create(m, ST_DOC_COLUMNS_GAP | ST_DOC_COLUMNS_PAPER | ST_DOC_SMOOTH_GAP | ST_DOC_SMOOTH_PAPER, (size_t)64 << 20, &d), ST_OK);
        /* snapshots[i] = the map after i applied steps */
        enum { MAXS = 64 };
        float *snap[MAXS] = {0};
        int applied = 0, top = 0;
        snap[0] = malloc(map_bytes(st_doc_map(d)));
        memcpy(snap[0], st_doc_map(d)->px, map_bytes(st_doc_map(d)));
        for (int step = 0; step < 60; step++) {
            int op = rng_int(&r, 0, 9);
            if (op == 0 && applied > 0) {
                assert_true(st_doc_undo(d));
                applied--;
                assert_int_equal(memcmp(st_doc_map(d)->px, snap[applied], map_bytes(st_doc_map(d))),
                                 0);
            } else if (op == 1 && applied < top) {
                assert_true(st_doc_redo(d));
                applied++;
                assert_int_equal(memcmp(st_doc_map(d)->px, snap[applied], map_bytes(st_doc_map(d))),
                                 0);
            } else {
                st_brush b = *preset(kinds[rng_int(&r, 0, 9)]);
                b.radius = 1.0f + rng_f(&r) * (float)(w > h ? w : h) * 0.3f;
                b.height = rng_f(&r);
                /* carve and add inside and above the ground: tunnels and bridges */
                if (b.kind == ST_BRUSH_CARVE)
                    b.height = 0.05f + 0.3f * rng_f(&r);
                int layer = rng_int(&r, 0, 3);
                float pts[8];
                int n = rng_int(&r, 1, 4);
                for (int i = 0; i < n; i++) {
                    pts[2 * i] = rng_f(&r) * (w + 10) - 5;
                    pts[2 * i + 1] = rng_f(&r) * (h + 10) - 5;
                }
                int before_steps = st_history_undo_count(st_doc_history(d));
                assert_int_equal(st_doc_stroke(d, &b, layer, pts, n), ST_OK);
                for (int i = 0; i < w * h; i++) {
                    int was = st_texel_layers(snap[applied] + i * 4),
                        now = st_texel_layers(st_doc_map(d)->px + i * 4);
                    two_to_four += was == 2 && now == 4;
                    four_to_two += was == 4 && now == 2;
                }
                if (st_history_undo_count(st_doc_history(d)) >
                    before_steps) { /* it changed something */
                    applied++;
                    top = applied;
                    free(snap[applied]);
                    snap[applied] = malloc(map_bytes(st_doc_map(d)));
                    memcpy(snap[applied], st_doc_map(d)->px, map_bytes(st_doc_map(d)));
                } else {
                    assert_int_equal(
                        memcmp(st_doc_map(d)->px, snap[applied], map_bytes(st_doc_map(d))), 0);
                }
                assert_int_equal(st_history_redo_count(st_doc_history(d)), top - applied);
            }
            assert_int_equal(st_map_validate(st_doc_map(d)), ST_OK);
            assert_int_equal(st_doc_rebuild(d, NULL), ST_OK);
            for (int k = 0; k < ST_PYR_KINDS; k++)
                if (st_pyramid_check(st_doc_pyramid(d, k), st_doc_map(d)) != ST_OK)
                    fail_msg("size %dx%d step %d: %s", w, h, step, st_error_detail());
        }
        for (int i = 0; i < MAXS; i++)
            free(snap[i]);
        gaps_closed += st_doc_stats(d)->gaps_closed;
        st_doc_destroy(&d);
    }
    /* the strokes really made and removed seams, and met the three-block rule */
    print_message("texels 2->4 layers: %zu, 4->2: %zu, gaps closed: %zu\n", two_to_four,
                  four_to_two, gaps_closed);
    assert_true(two_to_four > 100 && four_to_two > 100 && gaps_closed > 100);
}

/* A map stored in fewer channels (a height field in one, one block in two)
 * sculpts exactly as the same map in four: random strokes, undos and redos
 * leave the same texels and the same pyramids, bit for bit, on both. The
 * narrow map widens when a stroke needs it (a block added, a bottom
 * lifted), and an undo or redo that pastes narrower texels narrows it again
 * to what they need: undoing every stroke gives the channels it began
 * with. */
static void test_narrow_maps_sculpt_as_wide_ones(void **state)
{
    (void)state;
    static const char *const kinds[] = {"raise", "lower", "smooth", "flatten", "set",
                                        "noise", "add",   "carve",  "add-box", "carve-box"};
    rng r = {2024};
    unsigned all = ST_DOC_COLUMNS_GAP | ST_DOC_COLUMNS_PAPER | ST_DOC_SMOOTH_GAP |
                   ST_DOC_SMOOTH_PAPER;
    int widened[5] = {0}, narrowed = 0;
    for (int trial = 0; trial < 12; trial++) {
        int w = rng_int(&r, 1, 70), h = rng_int(&r, 1, 50), kind = trial % 2; /* hf, one block */
        st_map *m = random_map(&r, w, h, 1), *wide = NULL;
        tu_keep_channels(m, kind == 0 ? 1 : 2);
        assert_int_equal(st_map_clone(m, &wide), ST_OK);
        st_map_narrow(m);
        assert_int_equal(m->ch, st_map_channels_needed(wide));
        assert_true(m->ch <= (kind == 0 ? 1 : 2));
        assert_true(tu_same_texels(m, wide));
        st_doc *d = NULL, *dw = NULL;
        assert_int_equal(st_doc_create(m, all, (size_t)64 << 20, &d), ST_OK);
        assert_int_equal(st_doc_create(wide, all, (size_t)64 << 20, &dw), ST_OK);
        int most = st_doc_map(d)->ch, first = most;
        for (int step = 0; step < 25; step++) {
            int op = rng_int(&r, 0, 9), before = st_doc_map(d)->ch;
            if (op == 0) {
                assert_true(st_doc_undo(d) == st_doc_undo(dw));
                if (!st_history_undo_count(st_doc_history(d)))
                    assert_int_equal(st_doc_map(d)->ch, first); /* all undone */
            } else if (op == 1) {
                assert_true(st_doc_redo(d) == st_doc_redo(dw));
            } else {
                /* mostly the brushes that keep a height field one; now and
                 * then one that adds a block or lifts a bottom */
                st_brush b = *preset(kinds[rng_int(&r, 0, op < 8 ? 5 : 9)]);
                b.radius = 1.0f + rng_f(&r) * (float)(w > h ? w : h) * 0.3f;
                b.height = rng_f(&r);
                int layer = op < 8 ? 0 : rng_int(&r, 0, 3);
                float pts[8];
                int n = rng_int(&r, 1, 4);
                for (int i = 0; i < n; i++) {
                    pts[2 * i] = rng_f(&r) * (w + 10) - 5;
                    pts[2 * i + 1] = rng_f(&r) * (h + 10) - 5;
                }
                assert_int_equal(st_doc_stroke(d, &b, layer, pts, n), ST_OK);
                assert_int_equal(st_doc_stroke(dw, &b, layer, pts, n), ST_OK);
            }
            /* wide enough, never narrower after a stroke (a later dab of a
             * stroke may take back what an earlier one needed the channels
             * for), and narrower after an undo or redo only as its texels
             * need */
            int now = st_doc_map(d)->ch;
            assert_true(now >= st_map_channels_needed(st_doc_map(d)));
            assert_true(op <= 1 || now >= before);
            assert_true(now >= before || now == st_map_channels_needed(st_doc_map(d)));
            narrowed += now < before;
            most = now > most ? now : most;
            assert_int_equal(st_doc_map(dw)->ch, 4);
            if (!tu_same_texels(st_doc_map(d), st_doc_map(dw)))
                fail_msg("trial %d step %d: the %d-channel map differs from the 4-channel one",
                         trial, step, st_doc_map(d)->ch);
            assert_int_equal(st_doc_rebuild(d, NULL), ST_OK);
            assert_int_equal(st_doc_rebuild(dw, NULL), ST_OK);
            for (int k = 0; k < ST_PYR_KINDS; k++) {
                st_pyramid *p = st_doc_pyramid(d, k);
                /* level 0 is the map itself (columns), or bounds computed in
                 * the channels the map allows and never stored (smooth) */
                bool cols = st_pyr_surface((st_pyr)k) == ST_SURFACE_COLUMNS;
                assert_int_equal(p->lv[0].ch, cols ? st_doc_map(d)->ch
                                                   : st_pyramid_channels_for(st_doc_map(d)->ch));
                assert_ptr_equal(p->lv[0].px, cols ? st_doc_map(d)->px : NULL);
                if (st_pyramid_compare(p, st_doc_pyramid(dw, k)) ||
                    st_pyramid_check(p, st_doc_map(d)))
                    fail_msg("trial %d step %d pyramid %d: %s", trial, step, k,
                             st_error_detail());
            }
        }
        widened[first] += most > first;
        st_doc_destroy(&d);
        st_doc_destroy(&dw);
    }
    /* the strokes did widen maps of both kinds, and undos narrowed some */
    assert_true(widened[1] > 0 && widened[2] > 0);
    assert_true(narrowed > 0);
    /* each way a stroke widens a height field, on its own: a surface brush
     * that lifts the bottom (layer 1) makes it one block, a volume brush
     * that adds a block above makes it two */
    st_map *m = NULL, *wide = NULL;
    assert_int_equal(st_scene_create("single", 40, 30, &m), ST_OK);
    assert_int_equal(m->ch, 1);
    assert_int_equal(st_map_clone(m, &wide), ST_OK);
    assert_int_equal(st_map_fit(wide, 4), ST_OK);
    st_doc *d = NULL, *dw = NULL;
    assert_int_equal(st_doc_create(m, all, (size_t)16 << 20, &d), ST_OK);
    assert_int_equal(st_doc_create(wide, all, (size_t)16 << 20, &dw), ST_OK);
    const char *const ways[2] = {"raise", "add"};
    for (int i = 0; i < 2; i++) {
        st_brush b = *preset(ways[i]);
        b.radius = 6.0f;
        b.height = 0.97f;
        float pts[4] = {8, 8, 30, 20};
        assert_int_equal(st_doc_stroke(d, &b, i == 0 ? 1 : 0, pts, 2), ST_OK);
        assert_int_equal(st_doc_stroke(dw, &b, i == 0 ? 1 : 0, pts, 2), ST_OK);
        assert_int_equal(st_doc_map(d)->ch, i == 0 ? 2 : 4);
        assert_int_equal(st_map_channels_needed(st_doc_map(d)), i == 0 ? 2 : 4);
        assert_true(tu_same_texels(st_doc_map(d), st_doc_map(dw)));
        assert_int_equal(st_doc_rebuild(d, NULL), ST_OK);
        for (int k = 0; k < ST_PYR_KINDS; k++)
            assert_int_equal(st_pyramid_check(st_doc_pyramid(d, k), st_doc_map(d)), ST_OK);
    }
    st_doc_destroy(&d);
    st_doc_destroy(&dw);
}

/* The falloff curves as brush.h documents them, written apart from brush.c:
 * u is the distance over the radius; nothing at or beyond it. */
static double falloff_reference(int f, double dx, double dy, double r)
{
    double u = sqrt(dx * dx + dy * dy) / r;
    if (u >= 1.0)
        return 0.0;
    switch (f) {
    case ST_FALLOFF_SMOOTH: return 1.0 - (3.0 * u * u - 2.0 * u * u * u);
    case ST_FALLOFF_LINEAR: return 1.0 - u;
    case ST_FALLOFF_CONSTANT: return 1.0;
    default: return exp(-u * u / 0.32); /* gaussian, sigma 0.4 of the radius */
    }
}

static void test_raise_lifts_by_strength_times_falloff(void **state)
{
    (void)state;
    st_map *m = flat_map(40, 30, 0.3f);
    st_brush b = *preset("raise");
    b.radius = 9.0f;
    b.strength = 0.2f;
    for (int f = 0; f < 4; f++) {
        b.falloff = (st_falloff)f;
        st_map *c = NULL;
        assert_int_equal(st_map_clone(m, &c), ST_OK);
        st_dab_result res;
        st_brush_dab(c, &b, 0, 20.0f, 15.0f, 0, NULL, NULL, &res);
        assert_true(res.changed > 0);
        assert_true(res.rect.x0 <= 11 && res.rect.x1 >= 29);
        for (int y = 0; y < 30; y++)
            for (int x = 0; x < 40; x++) {
                double w = falloff_reference(f, x + 0.5 - 20.0, y + 0.5 - 15.0, 9.0);
                double got = tu_texel(c, x, y)[ST_R];
                if (fabs(got - (0.3 + 0.2 * w)) > 2e-7)
                    fail_msg("falloff %d at (%d,%d): %.9g, expected %.9g", f, x, y, got,
                             0.3 + 0.2 * w);
                assert_true(tu_texel(c, x, y)[ST_G] == 0.0f);
            }
        st_map_destroy(&c);
    }
    /* falloff shapes: 1 at the centre (but gaussian), 0 at the radius */
    for (int f = 0; f < 4; f++) {
        b.falloff = (st_falloff)f;
        assert_true(st_brush_weight(&b, 0, 0) == 1.0f);
        assert_true(st_brush_weight(&b, 9.0f, 0) == 0.0f);
        assert_true(st_brush_weight(&b, 4.5f, 0) > 0.0f);
    }
    st_map_destroy(&m);
}

/* An empty map sculpted from nothing: surface brushes on the floor grow
 * blocks from 0; lower leaves the floor alone. */
static void test_sculpt_from_nothing(void **state)
{
    (void)state;
    st_map *m = NULL;
    assert_int_equal(st_map_create(30, 20, &m), ST_OK);
    st_brush b = *preset("lower");
    b.radius = 6.0f;
    st_dab_result res;
    assert_int_equal(st_brush_dab(m, &b, 0, 15.0f, 10.0f, 0, NULL, NULL, &res), ST_OK);
    assert_int_equal(res.changed, 0);
    b = *preset("raise");
    b.radius = 6.0f;
    b.strength = 0.25f;
    assert_int_equal(st_brush_dab(m, &b, 0, 15.0f, 10.0f, 0, NULL, NULL, &res), ST_OK);
    assert_true(res.changed > 0);
    for (int y = 0; y < 20; y++)
        for (int x = 0; x < 30; x++) {
            const float *t = tu_texel(m, x, y);
            double want = 0.25 * falloff_reference(b.falloff, x + 0.5 - 15.0, y + 0.5 - 10.0, 6.0);
            bool grown = fabs(t[ST_R] - want) <= 2e-7 && t[ST_G] == 0.0f;
            bool empty = st_texel_layers(t) == 0; /* what a weight within float of 0 leaves */
            if (!(want > 2e-7 ? grown : empty || grown))
                fail_msg("(%d,%d): (%g,%g,%g,%g), expected [0, %g]", x, y, t[0], t[1], t[2], t[3],
                         want);
        }
    /* the other surface brushes too; and only surface 0 is the floor */
    const char *kinds[] = {"flatten", "smooth", "noise"};
    for (int k = 0; k < 3; k++) {
        st_map *e = NULL;
        assert_int_equal(st_map_create(30, 20, &e), ST_OK);
        st_brush c = *preset(kinds[k]);
        c.radius = 6.0f;
        c.height = 0.5f;
        c.strength = 1.0f;
        assert_int_equal(st_brush_dab(e, &c, 2, 15.0f, 10.0f, 0, NULL, NULL, &res), ST_OK);
        assert_int_equal(res.changed, 0);
        if (k == 1) { /* smooth needs something to smooth towards */
            st_map_destroy(&e);
            continue;
        }
        assert_int_equal(st_brush_dab(e, &c, 0, 15.0f, 10.0f, 7, NULL, NULL, &res), ST_OK);
        assert_true(res.changed > 0);
        assert_int_equal(st_map_validate(e), ST_OK);
        st_map_destroy(&e);
    }
    st_map_destroy(&m);
}

static void test_flatten_converges_and_smooth_lowers_variance(void **state)
{
    (void)state;
    rng r = {5};
    st_map *m = flat_map(64, 64, 0.5f);
    for (int i = 0; i < 64 * 64; i++)
        m->px[i * 4] = 0.3f + 0.4f * rng_f(&r);
    st_map *s = NULL;
    assert_int_equal(st_map_clone(m, &s), ST_OK);
    st_brush fl = *preset("flatten");
    fl.height = 0.45f;
    fl.radius = 10.0f;
    float prev = 1.0f;
    st_dab_result res;
    for (int i = 0; i < 60; i++) {
        st_brush_dab(m, &fl, 0, 32.0f, 32.0f, 0, NULL, NULL, &res);
        float err = fabsf(tu_texel(m, 32, 32)[ST_R] - 0.45f);
        assert_true(err <= prev);
        prev = err;
    }
    assert_true(prev < 1e-4f);

    st_brush sm = *preset("smooth");
    sm.radius = 12.0f;
    double var[2];
    for (int pass = 0; pass < 2; pass++) {
        double sum = 0, sum2 = 0;
        int n = 0;
        for (int y = 26; y < 38; y++)
            for (int x = 26; x < 38; x++) {
                double v = tu_texel(s, x, y)[ST_R];
                sum += v;
                sum2 += v * v;
                n++;
            }
        var[pass] = sum2 / n - (sum / n) * (sum / n);
        if (pass == 0)
            for (int i = 0; i < 5; i++)
                st_brush_dab(s, &sm, 0, 32.0f, 32.0f, 0, NULL, NULL, &res);
    }
    print_message("smooth: variance %.5f -> %.5f\n", var[0], var[1]);
    assert_true(var[1] < var[0] * 0.5);
    st_map_destroy(&m);
    st_map_destroy(&s);
}

static void test_volume_brushes(void **state)
{
    (void)state;
    /* carve opens a gap at its centre height */
    st_map *m = flat_map(32, 32, 0.8f);
    m->depth = 40.0f;
    st_brush cv = *preset("carve");
    cv.radius = 6.0f;
    cv.height = 0.4f;
    st_dab_result res;
    st_brush_dab(m, &cv, 0, 16.0f, 16.0f, 0, NULL, NULL, &res);
    const float *t = tu_texel(m, 16, 16);
    assert_int_equal(st_texel_layers(t), 4);
    assert_true(t[ST_B] < 0.4f && t[ST_G] > 0.4f);
    assert_true(fabsf((t[ST_G] - t[ST_B]) - 2.0f * sqrtf(36.0f - 0.5f) / 40.0f) < 1e-5f);
    assert_false(st_texel_inside(t, 0.4f));
    assert_true(st_texel_inside(t, 0.79f) && st_texel_inside(t, 0.01f));
    assert_int_equal(st_texel_layers(tu_texel(m, 2, 2)), 2); /* untouched outside */
    assert_int_equal(res.gaps_closed, 0);
    st_map_destroy(&m);

    /* add makes a floating block */
    m = flat_map(32, 32, 0.2f);
    m->depth = 40.0f;
    st_brush ad = *preset("add");
    ad.radius = 6.0f;
    ad.height = 0.6f;
    st_brush_dab(m, &ad, 0, 16.0f, 16.0f, 0, NULL, NULL, &res);
    t = tu_texel(m, 16, 16);
    assert_int_equal(st_texel_layers(t), 4);
    assert_true(t[ST_G] < 0.6f && t[ST_R] > 0.6f && t[ST_B] == 0.2f && t[ST_A] == 0.0f);
    assert_int_equal(res.gaps_closed, 0);
    /* a third block closes the smallest gap */
    float g1 = t[ST_G] - t[ST_B]; /* ground to floating block */
    float top1 = t[ST_R];
    ad.height = top1 + 0.12f + 0.04f;
    ad.radius = 1.6f; /* a small sphere: 0.04 of half height */
    st_brush_dab(m, &ad, 0, 16.5f, 16.5f, 0, NULL, NULL, &res);
    t = tu_texel(m, 16, 16);
    assert_true(res.gaps_closed >= 1);
    assert_int_equal(st_texel_layers(t), 4);
    /* the gap above the floating block (0.12) was smaller than g1: it closed */
    assert_true(g1 > 0.12f);
    assert_true(t[ST_B] == 0.2f && t[ST_R] > top1 + 0.12f);
    st_map_destroy(&m);
}

/* The dab centres a stroke places (st_stroke_path, as st_doc does). */
typedef struct centres {
    int n;
    float x[512], y[512];
} centres;

static void log_centre(void *user, float x, float y)
{
    centres *c = user;
    if (c->n < 512) {
        c->x[c->n] = x;
        c->y[c->n] = y;
        c->n++;
    }
}

/* The volume brushes sweep: a random stroke of add (a sphere or a box) on
 * an empty map, and of carve through a slab, leaves every texel as the
 * analytic union of the capsules (the squares slid) between successive dab
 * centres says, to 1e-5: one block [h - e, h + e], or the slab with that
 * gap, e the largest half-extent of any segment's shape at the texel's
 * centre. The tube's underside along its path is flat, not scalloped: a
 * row of spheres at the same centres leaves it up to a sagitta higher. */
static void test_volume_strokes_sweep(void **state)
{
    (void)state;
    rng seed = {77};
    double worst_sphere_row = 0.0;
    for (int trial = 0; trial < 24; trial++) {
        bool carve = trial % 3 == 2, box = trial % 4 == 1;
        st_map *m = carve ? flat_map(61, 47, 0.9f) : NULL;
        if (!m)
            assert_int_equal(st_map_create(61, 47, &m), ST_OK);
        m->depth = 30.0f + (float)(trial % 5) * 7.0f;
        st_brush b = *preset(carve ? "carve" : "add");
        b.shape = box ? ST_SHAPE_BOX : ST_SHAPE_SPHERE;
        b.radius = 2.5f + (float)(rng_u32(&seed) % 60) / 10.0f;
        b.height = 0.35f + (float)(rng_u32(&seed) % 30) / 100.0f;
        b.spacing = 0.3f + (float)(rng_u32(&seed) % 40) / 40.0f;
        float pts[8];
        int npts = 2 + (int)(rng_u32(&seed) % 3);
        for (int i = 0; i < npts; i++) {
            pts[2 * i] = 4.0f + (float)(rng_u32(&seed) % 530) / 10.0f;
            pts[2 * i + 1] = 4.0f + (float)(rng_u32(&seed) % 390) / 10.0f;
        }
        st_doc *d = NULL;
        st_map *ref = NULL;
        assert_int_equal(st_map_clone(m, &ref), ST_OK);
        assert_int_equal(st_doc_create(m, ST_DOC_COLUMNS_GAP, (size_t)64 << 20, &d), ST_OK);
        assert_int_equal(st_doc_stroke(d, &b, 0, pts, npts), ST_OK);
        centres c = {0};
        st_stroke_path path;
        st_stroke_path_begin(&path, st_brush_spacing_texels(&b));
        for (int i = 0; i < npts; i++)
            st_stroke_path_add(&path, pts[2 * i], pts[2 * i + 1], log_centre, &c);
        assert_true(c.n >= 1 && c.n < 512);
        const st_map *got = st_doc_map(d);
        size_t inside = 0;
        for (int y = 0; y < m->h; y++)
            for (int x = 0; x < m->w; x++) {
                float px = (float)x + 0.5f, py = (float)y + 0.5f, e = -1.0f;
                for (int k = 0; k < c.n; k++) {
                    int a = k > 0 ? k - 1 : 0;
                    float ek;
                    if (box) {
                        /* inside the square slid from a to k: some centre on
                         * the segment within r on both axes, in double; a
                         * texel within 1e-3 of the outline is not judged */
                        double ux = c.x[k] - c.x[a], uy = c.y[k] - c.y[a];
                        int in[2];
                        for (int g = 0; g < 2; g++) {
                            double r = b.radius + (g ? 1e-3 : -1e-3), lo = 0.0, hi = 1.0;
                            double o[2] = {px - c.x[a], py - c.y[a]}, u[2] = {ux, uy};
                            for (int q = 0; q < 2; q++) {
                                if (u[q] == 0.0) {
                                    if (fabs(o[q]) >= r)
                                        lo = 1.0, hi = 0.0;
                                    continue;
                                }
                                double t0 = (o[q] - r) / u[q], t1 = (o[q] + r) / u[q];
                                lo = fmax(lo, fmin(t0, t1));
                                hi = fmin(hi, fmax(t0, t1));
                            }
                            in[g] = lo < hi;
                        }
                        ek = in[0] != in[1] ? -2.0f : in[0] ? b.radius : -1.0f;
                    } else { /* the capsule: the distance to the segment */
                        double ux = c.x[k] - c.x[a], uy = c.y[k] - c.y[a], l2 = ux * ux + uy * uy;
                        double t = l2 > 0 ? ((px - c.x[a]) * ux + (py - c.y[a]) * uy) / l2 : 0.0;
                        t = t < 0 ? 0 : t > 1 ? 1 : t;
                        double ddx = px - (c.x[a] + t * ux), ddy = py - (c.y[a] + t * uy);
                        double d2 = ddx * ddx + ddy * ddy, r2 = (double)b.radius * b.radius;
                        ek = d2 < r2 ? (float)sqrt(r2 - d2) : -1.0f;
                    }
                    if (ek == -2.0f) {
                        e = -2.0f;
                        break;
                    }
                    e = ek > e ? ek : e;
                }
                if (e == -2.0f)
                    continue;
                float t[4], want[4];
                st_map_get(got, x, y, t);
                st_map_get(ref, x, y, want);
                if (e > 0.0f) {
                    float ext = e / m->depth, lo = b.height - ext, hi = b.height + ext;
                    lo = lo < 0.0f ? 0.0f : lo;
                    hi = hi > 1.0f ? 1.0f : hi;
                    st_interval iv[4];
                    int n = st_texel_blocks(want, iv), k = 0;
                    st_interval out[4];
                    if (carve) {
                        for (int i = 0; i < n; i++) {
                            if (iv[i].hi <= lo || iv[i].lo >= hi) {
                                out[k++] = iv[i];
                                continue;
                            }
                            if (iv[i].lo < lo)
                                out[k++] = (st_interval){iv[i].lo, lo};
                            if (iv[i].hi > hi)
                                out[k++] = (st_interval){hi, iv[i].hi};
                        }
                    } else {
                        memcpy(out, iv, sizeof iv);
                        k = n;
                        out[k++] = (st_interval){lo, hi};
                    }
                    st_cover_intervals(out, k, want);
                    inside++;
                }
                for (int ch = 0; ch < 4; ch++)
                    if (fabsf(t[ch] - want[ch]) > 1e-5f)
                        fail_msg("trial %d (%s %s, r %.1f): texel (%d, %d) channel %d is %.6f, the "
                                 "union of the sweeps %.6f",
                                 trial, carve ? "carve" : "add", box ? "box" : "sphere", b.radius,
                                 x, y, ch, t[ch], want[ch]);
            }
        assert_true(inside > 0);
        /* a row of spheres at the same centres would leave the underside
         * higher between dabs: somewhere the tube's bottom is lower than
         * any of the spheres' by more than 1e-3 */
        if (!carve && !box) {
            for (int y = 0; y < m->h; y++)
                for (int x = 0; x < m->w; x++) {
                    float t[4], px = (float)x + 0.5f, py = (float)y + 0.5f;
                    st_map_get(got, x, y, t);
                    if (t[ST_R] <= t[ST_G])
                        continue;
                    double es = -1.0;
                    for (int k = 0; k < c.n; k++) {
                        double dx = px - c.x[k], dy = py - c.y[k];
                        double d2 = dx * dx + dy * dy, r2 = (double)b.radius * b.radius;
                        es = d2 < r2 && sqrt(r2 - d2) > es ? sqrt(r2 - d2) : es;
                    }
                    if (es <= 0.0 || b.height - es / m->depth <= 0.0)
                        continue; /* no sphere's, or one down to the floor */
                    double sphere_bottom = b.height - es / m->depth;
                    if (sphere_bottom - t[ST_G] > worst_sphere_row)
                        worst_sphere_row = sphere_bottom - t[ST_G];
                }
        }
        st_doc_destroy(&d);
        st_map_destroy(&ref);
    }
    print_message("the tubes' undersides lie up to %.4f below a row of spheres' at the same "
                  "centres\n",
                  worst_sphere_row);
    assert_true(worst_sphere_row > 1e-3);
}

typedef struct dab_log {
    int count;
    float xs[64];
} dab_log;

static void record_dab(void *u, float x, float y)
{
    dab_log *c = u;
    (void)y;
    if (c->count < 64)
        c->xs[c->count] = x;
    c->count++;
}

static void test_stroke_spacing(void **state)
{
    (void)state;
    st_stroke_path p;
    dab_log log = {0};
    st_stroke_path_begin(&p, 10.0f);
    st_stroke_path_add(&p, 0, 0, record_dab, &log);
    st_stroke_path_add(&p, 35, 0, record_dab, &log); /* the carry crosses this point */
    st_stroke_path_add(&p, 35, 0, record_dab, &log); /* a repeated point adds nothing */
    st_stroke_path_add(&p, 100, 0, record_dab, &log);
    assert_int_equal(log.count, 11);
    for (int i = 0; i < log.count; i++)
        assert_true(fabsf(log.xs[i] - 10.0f * i) < 1e-4f);
}

static void test_bad_scripts(void **state)
{
    (void)state;
    static const char *const bad[] = {
        "stroke raise : 1,1\nfrobnicate\n",
        "stroke raise 1,1\n",
        "stroke nosuch : 1,1\n",
        "stroke raise strength=2 : 1,1\n",
        "stroke raise radius=0 : 1,1\n",
        "stroke raise layer=5 : 1,1\n",
        "stroke raise height=-1 : 1,1\n",
        "stroke raise size=3 : 1,1\n",
        "stroke raise strength : 1,1\n",
        "stroke raise : 1,\n",
        "stroke raise : a,b\n",
        "stroke raise : 1;2\n",
        "stroke raise :\n",
        "undo now\n",
        "stroke : 1,1\n",
        "stroke raise : 1,1 nan,2\n",
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        char text[512];
        /* the bad line is line 4, after a comment, a blank line and a good stroke */
        snprintf(text, sizeof text, "# header\n\nstroke raise : 5,5 6,6\n%s", bad[i]);
        int line = strncmp(bad[i], "stroke raise : 1,1\nfrob", 23) ? 4 : 5;
        st_script s;
        assert_int_equal(st_script_parse(text, &presets, &s), ST_ERR_FORMAT);
        char want[32];
        snprintf(want, sizeof want, "line %d:", line);
        if (!strstr(st_error_detail(), want))
            fail_msg("script %zu: '%s' does not name %s", i, st_error_detail(), want);
        assert_null(s.cmds);
    }
    st_script s;
    assert_int_equal(st_script_parse("# ok\nstroke carve layer=auto radius=3 strength=0.5 "
                                     "height=0.25 : 1,2 3.5,4\nundo\nredo\n",
                                     &presets, &s),
                     ST_OK);
    assert_int_equal(s.n, 3);
    assert_int_equal(s.cmds[0].npts, 2);
    assert_true(s.cmds[0].brush.radius == 3.0f && s.cmds[0].brush.height == 0.25f);
    assert_int_equal(s.cmds[0].layer, 0);
    assert_int_equal(s.cmds[1].op, ST_OP_UNDO);
    assert_int_equal(s.cmds[2].line, 4);
    st_script_free(&s);
}

static int warnings;
static char last_warning[512];
static void on_warn(const char *msg)
{
    warnings++;
    snprintf(last_warning, sizeof last_warning, "%s", msg);
}

static void test_bad_presets(void **state)
{
    (void)state;
    static const struct {
        const char *text, *want;
    } bad[] = {
        {"kind = raise\nradus = 3\n", "p.brush:2: unknown key 'radus'"},
        {"kind = raise\n\nstrength = 3\n", "p.brush:3: bad value"},
        {"radius = 3\n", "missing 'kind"},
        {"kind = sculpt\n", "p.brush:1: unknown kind"},
        {"kind = raise\nfalloff = cubic\n", "p.brush:2: bad value"},
        {"kind = add\nshape = cone\n", "p.brush:2: bad value"},
        {"kind = raise\nradius 3\n", "p.brush:2: expected 'key = value'"},
        {"kind = raise\ntip = no-such-tip.png\n", "p.brush:2: tip"},
        {"kind = raise\nlayer = 4\n", "p.brush:2: bad value"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        st_brush b;
        assert_int_not_equal(st_brush_parse(bad[i].text, "p.brush", "/nonexistent", &b), ST_OK);
        if (!strstr(st_error_detail(), bad[i].want))
            fail_msg("preset %zu: '%s' lacks '%s'", i, st_error_detail(), bad[i].want);
    }
    /* a folder with good and bad presets: the good ones load */
    const char *dir = test_tmpdir("presets");
    char path[512];
    snprintf(path, sizeof path, "%s/good.brush", dir);
    FILE *f = fopen(path, "w");
    fputs("# fine\nkind = carve\nradius = 5\nshape = box\n", f);
    fclose(f);
    snprintf(path, sizeof path, "%s/broken.brush", dir);
    f = fopen(path, "w");
    fputs("kind = raise\nstrength = lots\n", f);
    fclose(f);
    st_presets p;
    warnings = 0;
    assert_int_equal(st_presets_load_dir(dir, &p, on_warn), ST_OK);
    assert_int_equal(p.n, 1);
    assert_int_equal(warnings, 1);
    assert_non_null(strstr(last_warning, "broken.brush:2"));
    const st_brush *g = st_presets_find(&p, "good");
    assert_non_null(g);
    assert_int_equal(g->kind, ST_BRUSH_CARVE);
    assert_int_equal(g->shape, ST_SHAPE_BOX);
    assert_true(g->radius == 5.0f);
    st_presets_free(&p);
    assert_int_equal(test_rmtree(dir), 0);
    assert_int_equal(st_presets_load_dir("/nonexistent/brushes", &p, on_warn), ST_ERR_NOFILE);
}

static void test_history_cap_and_redo(void **state)
{
    (void)state;
    st_map *m = flat_map(256, 256, 0.3f);
    st_doc *d = NULL;
    /* each stroke below touches 4 tiles: 4 x 2 x 16 KiB = 128 KiB */
    assert_int_equal(st_doc_create(m, ST_DOC_COLUMNS_GAP, (size_t)300 << 10, &d), ST_OK);
    st_brush b = *preset("raise");
    b.radius = 4.0f;
    for (int i = 0; i < 5; i++) {
        float pt[2] = {32.0f + 48.0f * i, 32.0f};
        assert_int_equal(st_doc_stroke(d, &b, 0, pt, 1), ST_OK);
        assert_true(st_history_bytes(st_doc_history(d)) <= ((size_t)300 << 10));
    }
    assert_int_equal(st_history_last_step_bytes(st_doc_history(d)), 4 * 2 * 32 * 32 * 16);
    assert_int_equal(st_history_undo_count(st_doc_history(d)), 2);
    assert_int_equal(st_doc_stats(d)->dropped_steps, 3);
    assert_true(st_doc_undo(d));
    assert_int_equal(st_history_redo_count(st_doc_history(d)), 1);
    float pt[2] = {10.0f, 200.0f};
    assert_int_equal(st_doc_stroke(d, &b, 0, pt, 1), ST_OK);
    assert_int_equal(st_history_redo_count(st_doc_history(d)), 0); /* a new stroke clears redo */
    assert_false(st_doc_redo(d));
    st_doc_destroy(&d);
    /* undo images are kept in the channels the map stores: a height field's
     * in one, a step that widened it in one before and two after */
    m = flat_map(256, 256, 0.3f);
    st_map_narrow(m);
    assert_int_equal(m->ch, 1);
    assert_int_equal(st_doc_create(m, ST_DOC_COLUMNS_GAP, (size_t)300 << 10, &d), ST_OK);
    float at[2] = {32.0f, 32.0f};
    assert_int_equal(st_doc_stroke(d, &b, 0, at, 1), ST_OK);
    assert_int_equal(st_history_last_step_bytes(st_doc_history(d)), 4 * 2 * 32 * 32 * 4);
    assert_int_equal(st_doc_stroke(d, &b, 1, at, 1), ST_OK); /* lifts the bottom */
    assert_int_equal(st_doc_map(d)->ch, 2);
    assert_int_equal(st_history_last_step_bytes(st_doc_history(d)), 4 * (1 + 2) * 32 * 32 * 4);
    float t[4];
    st_map_get(st_doc_map(d), 32, 32, t);
    assert_true(t[ST_G] > 0.0f);
    assert_true(st_doc_undo(d)); /* back into the widened map, exactly */
    st_map_get(st_doc_map(d), 32, 32, t);
    assert_true(t[ST_G] == 0.0f && t[ST_R] > 0.3f);
    /* the undo took away the only lifted bottom: a height field again, in
     * one channel */
    assert_int_equal(st_doc_map(d)->ch, 1);
    assert_true(st_doc_undo(d));
    st_map_get(st_doc_map(d), 32, 32, t);
    assert_true(t[ST_G] == 0.0f && t[ST_R] == 0.3f);
    assert_int_equal(st_doc_map(d)->ch, 1);
    assert_true(st_doc_redo(d) && st_doc_redo(d)); /* widened again for the redo */
    assert_int_equal(st_doc_map(d)->ch, 2);
    st_map_get(st_doc_map(d), 32, 32, t);
    assert_true(t[ST_G] > 0.0f);
    assert_int_equal(st_doc_rebuild(d, NULL), ST_OK);
    assert_int_equal(st_pyramid_check(st_doc_pyramid(d, ST_PYR_COLUMNS_GAP), st_doc_map(d)), ST_OK);
    st_doc_destroy(&d);
}

/* The history's state id tells unsaved changes from none: over random
 * strokes, undos and redos (with a cap that drops steps), whenever the id
 * is one seen before, the map is the one it was then; and a stroke that
 * changed the map gives an id never seen. */
static void test_history_state_follows_the_map(void **state)
{
    (void)state;
    rng r = {2024};
    const int w = 96, h = 64;
    enum { MAXSEEN = 256 };
    unsigned long ids[MAXSEEN];
    float *maps[MAXSEEN];
    int seen = 0;
    size_t returns = 0, drops = 0;
    for (int trial = 0; trial < 6; trial++) {
        st_map *m = flat_map(w, h, 0.3f);
        st_doc *d = NULL;
        /* about three strokes' worth: old steps fall off */
        assert_int_equal(st_doc_create(m, ST_DOC_COLUMNS_GAP, (size_t)(trial % 2 ? 400 : 64) << 10, &d),
                         ST_OK);
        seen = 0;
        for (int step = 0; step < 40; step++) {
            int op = rng_int(&r, 0, 5);
            unsigned long before = st_history_state(st_doc_history(d));
            bool changed_map = false;
            if (op <= 1) {
                if (op == 0 ? st_doc_undo(d) : st_doc_redo(d))
                    assert_true(st_history_state(st_doc_history(d)) != before);
                else
                    assert_true(st_history_state(st_doc_history(d)) == before);
            } else {
                st_brush b = *preset(op == 5 ? "smooth" : "raise");
                b.radius = 2.0f + rng_f(&r) * 10.0f;
                float pt[2] = {rng_f(&r) * (w + 8) - 4, rng_f(&r) * (h + 8) - 4};
                float *was = malloc(map_bytes(st_doc_map(d)));
                memcpy(was, st_doc_map(d)->px, map_bytes(st_doc_map(d)));
                size_t dropped0 = st_doc_stats(d)->dropped_steps;
                assert_int_equal(st_doc_stroke(d, &b, 0, pt, 1), ST_OK);
                drops += st_doc_stats(d)->dropped_steps - dropped0;
                changed_map = memcmp(was, st_doc_map(d)->px, map_bytes(st_doc_map(d))) != 0;
                free(was);
                /* a stroke that changed the map leads somewhere new; one
                 * that changed nothing stays */
                if (!changed_map)
                    assert_true(st_history_state(st_doc_history(d)) == before);
            }
            unsigned long now = st_history_state(st_doc_history(d));
            int k = 0;
            while (k < seen && ids[k] != now)
                k++;
            if (k < seen) {
                assert_false(changed_map);
                if (memcmp(maps[k], st_doc_map(d)->px, map_bytes(st_doc_map(d))))
                    fail_msg("trial %d step %d: state %lu came back with another map", trial,
                             step, now);
                returns += now != before;
            } else if (seen < MAXSEEN) {
                ids[seen] = now;
                maps[seen] = malloc(map_bytes(st_doc_map(d)));
                memcpy(maps[seen++], st_doc_map(d)->px, map_bytes(st_doc_map(d)));
            }
        }
        for (int k = 0; k < seen; k++)
            free(maps[k]);
        st_doc_destroy(&d);
    }
    print_message("states came back %zu times; the cap dropped %zu steps\n", returns, drops);
    assert_true(returns > 20 && drops > 5);
}

/* Pyramids left unbuilt (for the GPU to fill) are built on the CPU by the
 * first call that edits, before the map changes, or when asked: a stroke on
 * such a document ends with the pyramids a full rebuild makes, every one of
 * the four. An undo with nothing to take back edits nothing, and builds
 * nothing. */
static void test_unbuilt_pyramids_are_built_before_an_edit(void **state)
{
    (void)state;
    unsigned all = ST_DOC_COLUMNS_GAP | ST_DOC_COLUMNS_PAPER | ST_DOC_SMOOTH_GAP |
                   ST_DOC_SMOOTH_PAPER;
    for (int first = 0; first < 3; first++) { /* a stroke, an undo and a redo, a rebuild first */
        st_map *m = NULL;
        assert_int_equal(st_scene_create("weave", 70, 45, &m), ST_OK);
        st_doc *d = NULL;
        assert_int_equal(st_doc_create(m, all | ST_DOC_UNBUILT, (size_t)16 << 20, &d), ST_OK);
        assert_int_equal(st_doc_unbuilt(d), all);
        if (first == 0) {
            float pts[4] = {4, 4, 60, 30};
            assert_int_equal(st_doc_stroke(d, preset("raise"), 0, pts, 2), ST_OK);
        } else if (first == 1) {
            assert_false(st_doc_undo(d));
            assert_false(st_doc_redo(d));
        }
        assert_int_equal(st_doc_unbuilt(d), first == 0 ? 0u : all);
        /* a rebuild with nothing to reduce needs no pyramid */
        assert_int_equal(st_doc_rebuild(d, NULL), ST_OK);
        assert_int_equal(st_doc_unbuilt(d), first == 0 ? 0u : all);
        /* no listener to fill them: the CPU builds */
        assert_int_equal(st_doc_build_pyramids(d), ST_OK);
        assert_int_equal(st_doc_unbuilt(d), 0u);
        int k = doc_pyramid_differing(d);
        if (k >= 0)
            fail_msg("%d, pyramid %d: %s", first, k, st_error_detail());
        st_doc_destroy(&d);
    }
}

/* A listener that says it holds the pyramid, fills its level 0 with
 * garbage, and fails at level 1. */
static bool holds_all(void *user, const st_doc *d, unsigned which)
{
    (void)user;
    (void)d;
    (void)which;
    return true;
}

static int failing_fill(void *user, const st_doc *d, unsigned which, int level, int y0, int y1,
                        float *dst, int ch, bool wait)
{
    (void)wait;
    (void)user;
    (void)which;
    if (level > 0)
        return st_fail(ST_ERR_UNSUPPORTED, "no read-back today");
    memset(dst, 0x7f, (size_t)st_doc_map(d)->w * (size_t)(y1 - y0) * (size_t)ch * sizeof(float));
    return ST_OK;
}

/* A fill that fails costs only time: the CPU builds what it did not fill,
 * and the document counts the failure and keeps its detail, for the editor
 * to say. */
static void test_failed_fill_is_counted_and_built(void **state)
{
    (void)state;
    st_map *m = NULL;
    assert_int_equal(st_scene_create("seams", 53, 37, &m), ST_OK);
    st_doc *d = NULL;
    assert_int_equal(st_doc_create(m, ST_DOC_SMOOTH_GAP | ST_DOC_UNBUILT, (size_t)16 << 20, &d),
                     ST_OK);
    st_doc_listen(d, &(st_doc_listener){.holds = holds_all, .fill_rows = failing_fill});
    assert_int_equal(st_doc_build_pyramids(d), ST_OK);
    assert_int_equal(st_doc_stats(d)->fills_failed, 1);
    assert_non_null(strstr(st_doc_fill_error(d), "no read-back today"));
    assert_int_equal(st_doc_unbuilt(d), 0u);
    int k = doc_pyramid_differing(d);
    if (k >= 0)
        fail_msg("pyramid %d: %s", k, st_error_detail());
    assert_int_equal(st_doc_build_pyramids(d), ST_OK); /* nothing left to fill */
    assert_int_equal(st_doc_stats(d)->fills_failed, 1);
    st_doc_destroy(&d);
}

/* A mirror that holds the texels, and fails to give them back while told to. */
typedef struct holder {
    const st_map *copy;
    bool fail;
    int fills;
} holder;

static bool holds_map(void *user, const st_doc *d, unsigned which)
{
    (void)user;
    (void)d;
    return which == ST_DOC_MAP;
}

static int hold_fill_rows(void *user, const st_doc *d, unsigned which, int level, int y0, int y1,
                          float *dst, int ch, bool wait)
{
    (void)wait;
    holder *h = user;
    h->fills++;
    assert_int_equal(which, ST_DOC_MAP);
    assert_int_equal(level, 0);
    if (h->fail)
        return st_fail(ST_ERR_NOMEM, "no room today");
    assert_int_equal(ch, h->copy->ch);
    size_t row = (size_t)st_doc_map(d)->w * (size_t)ch;
    memcpy(dst, h->copy->px + (size_t)y0 * row, (size_t)(y1 - y0) * row * sizeof(float));
    return ST_OK;
}

/* While the texels are away and cannot come back, nothing that needs them
 * changes anything: a pyramid added, every pyramid dropped, a stroke. What
 * needs none of them goes on: dropping one of two pyramids, an undo with
 * nothing to take back. Once they can come back, they do, whole, once. */
static void test_texels_away_until_they_can_come_back(void **state)
{
    (void)state;
    st_map *m = NULL, *copy = NULL;
    assert_int_equal(st_scene_create("seams", 45, 31, &m), ST_OK);
    assert_int_equal(st_map_clone(m, &copy), ST_OK);
    st_doc *d = NULL;
    unsigned two = ST_DOC_SMOOTH_GAP | ST_DOC_COLUMNS_GAP;
    assert_int_equal(st_doc_create(m, two, (size_t)16 << 20, &d), ST_OK);
    holder h = {.copy = copy, .fail = true};
    st_doc_listen(d, &(st_doc_listener){.holds = holds_map, .fill_rows = hold_fill_rows, .user = &h});
    st_map_release_texels(st_doc_map(d));
    st_doc_texels_moved(d);
    assert_true(st_doc_texels_away(d));
    assert_null(st_doc_pyramid(d, ST_PYR_COLUMNS_GAP)->lv[0].px);
    unsigned all = two | ST_DOC_SMOOTH_PAPER | ST_DOC_COLUMNS_PAPER;
    assert_int_equal(st_doc_want(d, all | ST_DOC_UNBUILT), ST_ERR_NOMEM);
    assert_int_equal(st_doc_want(d, 0), ST_ERR_NOMEM);
    assert_int_equal(st_doc_pyramids(d), two);
    float pt[2] = {20, 15};
    int rc = st_doc_stroke(d, preset("raise"), 0, pt, 1);
    assert_int_equal(rc, ST_ERR_NOMEM);
    assert_non_null(strstr(st_error_detail(), "refused"));
    assert_non_null(strstr(st_error_detail(), "no room today"));
    assert_false(st_doc_undo(d));
    assert_int_equal(st_doc_want(d, ST_DOC_SMOOTH_GAP), ST_OK);
    assert_true(st_doc_texels_away(d));
    assert_int_equal(h.fills, 3);
    h.fail = false;
    assert_int_equal(st_doc_stroke(d, preset("raise"), 0, pt, 1), ST_OK);
    assert_int_equal(h.fills, 4);
    assert_true(st_doc_undo(d));
    assert_int_equal(st_doc_rebuild(d, NULL), ST_OK);
    assert_int_equal(memcmp(st_doc_map(d)->px, copy->px, 45 * 31 * 4 * sizeof(float)), 0);
    int k = doc_pyramid_differing(d);
    if (k >= 0)
        fail_msg("pyramid %d: %s", k, st_error_detail());
    assert_int_equal(h.fills, 4);
    st_doc_destroy(&d);
    st_map_destroy(&copy);
}

static void test_level_rects_cover_ancestors(void **state)
{
    (void)state;
    rng r = {1234};
    for (int trial = 0; trial < 60; trial++) {
        int w = rng_int(&r, 1, 300), h = rng_int(&r, 1, 300), size = 8 << rng_int(&r, 0, 2);
        st_tiles t;
        assert_int_equal(st_tiles_init(&t, w, h, size), ST_OK);
        for (int i = rng_int(&r, 1, 6); i > 0; i--) {
            int x = rng_int(&r, 0, w - 1), y = rng_int(&r, 0, h - 1);
            st_tiles_mark(&t, (st_rect){x, y, x + rng_int(&r, 1, 40), y + rng_int(&r, 1, 40)});
        }
        int levels = st_pyramid_level_count(w, h);
        st_level_rects lr[ST_MAX_LEVELS] = {{0}};
        assert_int_equal(st_tiles_level_rects(&t, levels, lr), ST_OK);
        /* brute force: mark every ancestor of every texel of the dirty tiles */
        int lw = w, lh = h;
        for (int k = 0; k < levels; k++) {
            uint8_t *need = calloc((size_t)lw * lh, 1), *have = calloc((size_t)lw * lh, 1);
            for (int y = 0; y < h; y++)
                for (int x = 0; x < w; x++)
                    if (t.dirty[(y / size) * t.tw + x / size])
                        need[(size_t)(y >> k) * lw + (x >> k)] = 1;
            for (int i = 0; i < lr[k].n; i++) {
                st_rect q = lr[k].r[i];
                assert_true(q.x0 >= 0 && q.y0 >= 0 && q.x1 <= lw && q.y1 <= lh && !st_rect_empty(q));
                for (int y = q.y0; y < q.y1; y++)
                    for (int x = q.x0; x < q.x1; x++) {
                        assert_false(have[(size_t)y * lw + x]); /* no texel twice */
                        have[(size_t)y * lw + x] = 1;
                    }
            }
            for (size_t i = 0; i < (size_t)lw * lh; i++)
                if (need[i])
                    assert_true(have[i]);
            free(need);
            free(have);
            lw = (lw + 1) / 2;
            lh = (lh + 1) / 2;
        }
        st_level_rects_free(lr);
        st_tiles_free(&t);
    }
}

static int setup(void **state)
{
    (void)state;
    return st_presets_load_dir(st_presets_default_dir(), &presets, NULL) == ST_OK ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    st_presets_free(&presets);
    return 0;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_random_strokes_with_undo),
        cmocka_unit_test(test_narrow_maps_sculpt_as_wide_ones),
        cmocka_unit_test(test_raise_lifts_by_strength_times_falloff),
        cmocka_unit_test(test_sculpt_from_nothing),
        cmocka_unit_test(test_flatten_converges_and_smooth_lowers_variance),
        cmocka_unit_test(test_volume_brushes),
        cmocka_unit_test(test_volume_strokes_sweep),
        cmocka_unit_test(test_stroke_spacing),
        cmocka_unit_test(test_bad_scripts),
        cmocka_unit_test(test_bad_presets),
        cmocka_unit_test(test_history_cap_and_redo),
        cmocka_unit_test(test_history_state_follows_the_map),
        cmocka_unit_test(test_level_rects_cover_ancestors),
        cmocka_unit_test(test_unbuilt_pyramids_are_built_before_an_edit),
        cmocka_unit_test(test_failed_fill_is_counted_and_built),
        cmocka_unit_test(test_texels_away_until_they_can_come_back),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
