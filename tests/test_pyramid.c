/* The Max-Min pyramid on the CPU (docs/DESIGN.md section 2). */
#define _POSIX_C_SOURCE 200809L /* setenv */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "alloc.h"
#include "pyramid.h"
#include "tiles.h"
#include "result.h"
#include "scenes.h"
#include "testutil.h"

static const int sizes[][2] = {{1, 1},  {1, 7},   {9, 1},   {2, 2},   {3, 5},   {16, 16},
                               {17, 33}, {64, 1}, {1, 100}, {63, 65}, {100, 37}, {128, 128},
                               {255, 3}, {300, 200}, {16384, 2}, {1, 16384}};

/* Covered length of [a0,a1] u [b0,b1]. */
static float union_length(float a0, float a1, float b0, float b1)
{
    float la = a1 > a0 ? a1 - a0 : 0.0f, lb = b1 > b0 ? b1 - b0 : 0.0f;
    float ov = (a1 > a0 && b1 > b0) ? fminf(a1, b1) - fmaxf(a0, b0) : 0.0f;
    return la + lb - (ov > 0.0f ? ov : 0.0f);
}

/* Is [lo,hi] inside the union of [a0,a1] and [b0,b1] (either may be empty)? */
static bool inside_union(float lo, float hi, float a0, float a1, float b0, float b1)
{
    bool ea = a1 > a0, eb = b1 > b0;
    if (ea && lo >= a0 && hi <= a1)
        return true;
    if (eb && lo >= b0 && hi <= b1)
        return true;
    if (ea && eb && fmaxf(a0, b0) <= fminf(a1, b1)) /* overlapping: one interval */
        return lo >= fminf(a0, b0) && hi <= fmaxf(a1, b1);
    return false;
}

static void check_pyramid(const st_map *m)
{
    st_pyramid *g = NULL, *p = NULL;
    assert_int_equal(st_pyramid_create(m, ST_REDUCE_GAP, &g), ST_OK);
    assert_int_equal(st_pyramid_create(m, ST_REDUCE_PAPER, &p), ST_OK);
    assert_int_equal(g->levels, st_pyramid_level_count(m->w, m->h));
    int w = m->w, h = m->h;
    for (int k = 0; k < g->levels; k++) {
        assert_int_equal(g->lv[k].w, w);
        assert_int_equal(g->lv[k].h, h);
        w = (w + 1) / 2;
        h = (h + 1) / 2;
    }
    assert_int_equal(g->lv[g->levels - 1].w, 1);
    assert_int_equal(g->lv[g->levels - 1].h, 1);

    /* gap never looser than paper. From the same children (level 1) the gap
     * node covers no more height than the paper node, always. Higher up, each
     * reduction works from its own level below, and the greedy gap cover can
     * lose to the paper channels at a rare node; the test pins that down as
     * rare, and requires every level as a whole to be no looser. Every gap
     * node also stays inside the paper node's hull. */
    size_t worse = 0, nodes = 0;
    for (int k = 1; k < g->levels; k++) {
        const st_level *gl = &g->lv[k], *pl = &p->lv[k];
        assert_int_equal(st_pyramid_inversions(g, k), 0);
        double sum_g = 0.0, sum_p = 0.0;
        for (int y = 0; y < gl->h; y++)
            for (int x = 0; x < gl->w; x++) {
                float gn[4], pn[4];
                st_level_get(gl, x, y, gn);
                st_level_get(pl, x, y, pn);
                assert_true(st_texel_is_canonical(gn)); /* gap: never inverted */
                float lg = union_length(gn[ST_G], gn[ST_R], gn[ST_A], gn[ST_B]);
                float lp = union_length(pn[ST_G], pn[ST_R], pn[ST_A], pn[ST_B]);
                sum_g += lg;
                sum_p += lp;
                nodes++;
                if (lg > lp + 1e-6f) {
                    assert_true(k > 1);
                    worse++;
                }
                if (st_block1(gn)) {
                    float lo = st_block2(gn) ? gn[ST_A] : gn[ST_G];
                    assert_true(gn[ST_R] <= pn[ST_R]);
                    assert_true(lo >= fminf(pn[ST_A], pn[ST_G]));
                }
            }
        assert_true(sum_g <= sum_p + 1e-3);
    }
    assert_true(worse * 200 <= nodes + 1);
    /* every node bounds every leaf interval beneath it */
    for (int y = 0; y < m->h; y++)
        for (int x = 0; x < m->w; x++) {
            st_interval lb[2];
            float t[4];
            st_map_get(m, x, y, t);
            int nb = st_texel_blocks(t, lb);
            for (int k = 1; k < g->levels; k++) {
                float gn[4], pn[4];
                st_level_get(&g->lv[k], x >> k, y >> k, gn);
                st_level_get(&p->lv[k], x >> k, y >> k, pn);
                for (int i = 0; i < nb; i++) {
                    bool in_gap = (st_block1(gn) && lb[i].lo >= gn[ST_G] && lb[i].hi <= gn[ST_R]) ||
                                  (st_block2(gn) && lb[i].lo >= gn[ST_A] && lb[i].hi <= gn[ST_B]);
                    assert_true(in_gap);
                    assert_true(inside_union(lb[i].lo, lb[i].hi, pn[ST_G], pn[ST_R], pn[ST_A],
                                             pn[ST_B]));
                }
                /* the paper's channel bounds hold channel by channel */
                assert_true(t[ST_R] <= pn[ST_R] && t[ST_G] >= pn[ST_G]);
                assert_true(t[ST_B] <= pn[ST_B] && t[ST_A] >= pn[ST_A]);
            }
        }
    st_pyramid_destroy(&g);
    st_pyramid_destroy(&p);
    assert_null(g);
}

static void test_bounds_on_random_maps(void **state)
{
    (void)state;
    rng r = {42};
    for (size_t i = 0; i < sizeof sizes / sizeof sizes[0]; i++)
        for (int kind = 0; kind < 3; kind++) {
            st_map *m = random_map(&r, sizes[i][0], sizes[i][1], kind);
            assert_non_null(m);
            check_pyramid(m);
            st_map_destroy(&m);
        }
}

static void test_scenes_pyramids(void **state)
{
    (void)state;
    for (int i = 0; st_scene_names[i]; i++) {
        st_map *m = NULL;
        assert_int_equal(st_scene_create(st_scene_names[i], 97, 61, &m), ST_OK);
        assert_int_equal(st_map_validate(m), ST_OK);
        check_pyramid(m);
        st_map_destroy(&m);
    }
}

static void test_paper_inverts_on_seams(void **state)
{
    (void)state;
    st_map *m = NULL;
    assert_int_equal(st_scene_create("seams", 128, 64, &m), ST_OK);
    st_pyramid *g = NULL, *p = NULL;
    assert_int_equal(st_pyramid_create(m, ST_REDUCE_PAPER, &p), ST_OK);
    assert_int_equal(st_pyramid_create(m, ST_REDUCE_GAP, &g), ST_OK);
    size_t total = 0;
    for (int k = 1; k < p->levels; k++) {
        total += st_pyramid_inversions(p, k);
        assert_int_equal(st_pyramid_inversions(g, k), 0);
    }
    assert_int_equal(st_pyramid_inversions(p, 0), 0);
    assert_true(st_pyramid_inversions(p, 1) > 0);
    assert_true(total > 100);
    st_pyramid_destroy(&p);
    st_pyramid_destroy(&g);
    st_map_destroy(&m);
}

/* Inversions counted row by row (info's path, no pyramid kept) equal the
 * full pyramid's, level by level, on random maps and seams of odd sizes. */
static void test_streamed_inversions(void **state)
{
    (void)state;
    rng r = {7};
    const int dims[][2] = {{1, 1}, {1, 9}, {13, 1}, {2, 3}, {5, 7}, {64, 64}, {77, 50}, {129, 33}};
    size_t total = 0;
    for (size_t i = 0; i < sizeof dims / sizeof dims[0]; i++)
        for (int kind = 0; kind < 4; kind++) {
            st_map *m = NULL;
            if (kind == 3)
                assert_int_equal(st_scene_create("seams", dims[i][0], dims[i][1], &m), ST_OK);
            else
                m = random_map(&r, dims[i][0], dims[i][1], kind);
            for (int red = 0; red < 2; red++) {
                st_pyramid *p = NULL;
                assert_int_equal(st_pyramid_create(m, (st_reduce)red, &p), ST_OK);
                size_t got[ST_MAX_LEVELS];
                assert_int_equal(st_pyramid_count_inversions(m, (st_reduce)red, got), ST_OK);
                for (int k = 0; k < p->levels; k++) {
                    if (got[k] != st_pyramid_inversions(p, k))
                        fail_msg("%dx%d kind %d %s, level %d: %zu counted, %zu in the pyramid",
                                 m->w, m->h, kind, st_reduce_name((st_reduce)red), k, got[k],
                                 st_pyramid_inversions(p, k));
                    total += got[k];
                }
                st_pyramid_destroy(&p);
            }
            st_map_destroy(&m);
        }
    assert_true(total > 100); /* the paper pyramids did invert */
}

/* The production path of an edit: mark the dirty tiles, make the per-level
 * rectangles, update the levels. After every random edit (making and
 * removing 4-layer texels) the pyramid equals a full rebuild, and the work
 * follows the dirty tiles. */
static void test_dirty_rect_rebuild(void **state)
{
    (void)state;
    rng r = {7};
    size_t stopped_early = 0;
    for (size_t i = 0; i < sizeof sizes / sizeof sizes[0]; i++)
        for (int red = 0; red < 2; red++) {
            st_map *m = random_map(&r, sizes[i][0], sizes[i][1], 2);
            st_pyramid *inc = NULL;
            assert_int_equal(st_pyramid_create(m, (st_reduce)red, &inc), ST_OK);
            st_tiles tiles;
            assert_int_equal(st_tiles_init(&tiles, m->w, m->h, 8 << rng_int(&r, 0, 2)), ST_OK);
            st_level_rects rects[ST_MAX_LEVELS] = {{0}};
            for (int step = 0; step < 25; step++) {
                st_rect d;
                d.x0 = rng_int(&r, 0, m->w - 1);
                d.y0 = rng_int(&r, 0, m->h - 1);
                d.x1 = rng_int(&r, d.x0 + 1, m->w);
                d.y1 = rng_int(&r, d.y0 + 1, m->h);
                /* edits that make and remove 4-layer texels inside the rect;
                 * one step in five changes nothing */
                bool edit = step % 5 != 4;
                for (int y = d.y0; y < d.y1 && edit; y++)
                    for (int x = d.x0; x < d.x1; x++) {
                        if (rng_u32(&r) % 3)
                            continue;
                        float *t = tu_texel(m, x, y);
                        st_interval iv[2] = {{0.0f, rng_f(&r) * 0.5f},
                                             {0.6f, 0.6f + rng_f(&r) * 0.4f}};
                        st_cover_intervals(iv, rng_int(&r, 0, 2), t);
                    }
                st_tiles_mark(&tiles, d);
                assert_int_equal(st_tiles_level_rects(&tiles, inc->levels, rects), ST_OK);
                st_rebuild_info info;
                st_pyramid_update_levels(inc, m, rects, &info);
                if (!edit)
                    assert_int_equal(info.levels_changed, 0);
                stopped_early += info.levels_changed < inc->levels - 1;
                /* the work follows the dirty tiles: at most every rectangle of
                 * every level once */
                size_t bound = 0;
                for (int k = 1; k < inc->levels; k++)
                    for (int j = 0; j < rects[k].n; j++)
                        bound += (size_t)(rects[k].r[j].x1 - rects[k].r[j].x0) *
                                 (size_t)(rects[k].r[j].y1 - rects[k].r[j].y0);
                assert_true(info.texels_reduced <= bound);
                /* and is bounded by the edit itself: the tiles d touches, and
                 * above them the nodes over those tiles, level by level */
                int ts = tiles.size;
                int x0 = d.x0 / ts * ts, y0 = d.y0 / ts * ts;
                int x1 = (d.x1 + ts - 1) / ts * ts, y1 = (d.y1 + ts - 1) / ts * ts;
                size_t from_edit = 0;
                for (int k = 1; k < inc->levels; k++) {
                    int s = 1 << k, lw = inc->lv[k].w, lh = inc->lv[k].h;
                    int ax1 = (x1 + s - 1) / s, ay1 = (y1 + s - 1) / s;
                    from_edit += (size_t)((ax1 < lw ? ax1 : lw) - x0 / s) *
                                 (size_t)((ay1 < lh ? ay1 : lh) - y0 / s);
                }
                assert_true(info.texels_reduced <= from_edit);
                assert_int_equal(st_pyramid_check(inc, m), ST_OK);
                st_tiles_clear(&tiles);
            }
            st_level_rects_free(rects);
            st_tiles_free(&tiles);
            st_pyramid_destroy(&inc);
            st_map_destroy(&m);
        }
    /* the update did stop below the top where a level came out unchanged */
    assert_true(stopped_early > 0);
}

/* One texel changed in a 1024 x 1024 map with 8 x 8 tiles: the tile's 16, 4
 * and 1 ancestors, then one texel per level up to the top. */
static void test_small_update_is_local(void **state)
{
    (void)state;
    st_map *m = NULL;
    assert_int_equal(st_scene_create("default", 1024, 1024, &m), ST_OK);
    st_pyramid *p = NULL;
    assert_int_equal(st_pyramid_create(m, ST_REDUCE_GAP, &p), ST_OK);
    tu_texel(m, 500, 600)[ST_R] = 1.0f;
    st_tiles tiles;
    assert_int_equal(st_tiles_init(&tiles, m->w, m->h, 8), ST_OK);
    st_tiles_mark(&tiles, (st_rect){500, 600, 501, 601});
    st_level_rects rects[ST_MAX_LEVELS] = {{0}};
    assert_int_equal(st_tiles_level_rects(&tiles, p->levels, rects), ST_OK);
    st_rebuild_info info;
    st_pyramid_update_levels(p, m, rects, &info);
    assert_int_equal(info.texels_reduced, 16 + 4 + 1 + (size_t)(p->levels - 4));
    assert_int_equal(info.levels_changed, p->levels - 1);
    assert_true(tu_level_texel(&p->lv[p->levels - 1], 0, 0)[ST_R] == 1.0f);
    assert_int_equal(st_pyramid_check(p, m), ST_OK);
    st_level_rects_free(rects);
    st_tiles_free(&tiles);
    st_pyramid_destroy(&p);
    st_map_destroy(&m);
}

/* What a pyramid will take is what its levels take, for every size, depth,
 * model and reduction. */
static void test_bytes_for_are_the_levels(void **state)
{
    (void)state;
    for (size_t i = 0; i < sizeof sizes / sizeof sizes[0]; i++)
        for (int keep = 1; keep <= 4; keep *= 2) {
            int w = sizes[i][0], h = sizes[i][1];
            st_map *m = NULL;
            assert_int_equal(st_map_create(w, h, &m), ST_OK);
            tu_keep_channels(m, keep);
            st_map_narrow(m);
            for (int k = 0; k < ST_PYR_KINDS; k++) {
                st_pyramid *p = NULL;
                st_pyr kind = (st_pyr)k;
                assert_int_equal(st_pyramid_alloc_for(m, st_pyr_surface(kind), st_pyr_reduce(kind), &p),
                                 ST_OK);
                size_t sum = 0;
                for (int l = 1; l < p->levels; l++)
                    sum += (size_t)p->lv[l].w * p->lv[l].h * (size_t)p->lv[l].ch * sizeof(float);
                assert_int_equal(st_pyramid_bytes_for(w, h, m->ch), sum);
                st_pyramid_destroy(&p);
            }
            st_map_destroy(&m);
        }
}

/* A big allocation that does not fit in free memory is refused (the kernel
 * would grant it and stop the process when it is touched); free memory as
 * STRATA_MEMORY_FREE_MIB says. A small one is never refused. */
static void test_big_allocations_need_free_memory(void **state)
{
    (void)state;
    const size_t big = (size_t)96 << 20;
    void *p = st_malloc(big);
    assert_non_null(p);
    free(p);
    setenv("STRATA_MEMORY_FREE_MIB", "95", 1);
    assert_int_equal(st_memory_free(), (size_t)95 << 20);
    assert_null(st_malloc(big));
    assert_null(st_calloc(big / 16, 16));
    p = st_malloc(1 << 20);
    assert_non_null(p);
    assert_null(st_realloc(p, big));
    free(p);
    assert_int_equal(st_memory_check((size_t)95 << 20, "this"), ST_OK);
    assert_int_equal(st_memory_check(((size_t)95 << 20) + 1, "this"), ST_ERR_NOMEM);
    assert_string_equal(st_error_detail(), "this needs 95.0 MiB of memory, and 95.0 MiB is free");
    setenv("STRATA_MEMORY_FREE_MIB", "97", 1);
    p = st_calloc(big / 16, 16);
    assert_non_null(p);
    free(p);
    /* a knob that is not a number is ignored */
    setenv("STRATA_MEMORY_FREE_MIB", "lots", 1);
    assert_true(st_memory_free() > ((size_t)95 << 20));
    unsetenv("STRATA_MEMORY_FREE_MIB");
    char w[32];
    st_memory_words((size_t)5 << 30, w, sizeof w);
    assert_string_equal(w, "5.00 GiB");
    st_memory_words(1500, w, sizeof w);
    assert_string_equal(w, "2 KiB");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bounds_on_random_maps),
        cmocka_unit_test(test_scenes_pyramids),
        cmocka_unit_test(test_paper_inverts_on_seams),
        cmocka_unit_test(test_streamed_inversions),
        cmocka_unit_test(test_dirty_rect_rebuild),
        cmocka_unit_test(test_small_update_is_local),
        cmocka_unit_test(test_bytes_for_are_the_levels),
        cmocka_unit_test(test_big_allocations_need_free_memory),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
