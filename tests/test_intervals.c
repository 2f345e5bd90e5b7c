/* The canonical texel model and the cover rule (docs/DESIGN.md section 1). */
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "intervals.h"
#include "map.h"
#include "result.h"
#include "testutil.h"

/* Brute force: merge sorted intervals that overlap or touch. */
static int merged(const st_interval *in, int n, st_interval *out)
{
    st_interval v[ST_MAX_INTERVALS];
    int m = 0;
    for (int i = 0; i < n; i++)
        if (in[i].hi > in[i].lo)
            v[m++] = in[i];
    for (int i = 0; i < m; i++)
        for (int j = i + 1; j < m; j++)
            if (v[j].lo < v[i].lo) {
                st_interval t = v[i];
                v[i] = v[j];
                v[j] = t;
            }
    int k = 0;
    for (int i = 0; i < m; i++) {
        if (k && v[i].lo <= out[k - 1].hi)
            out[k - 1].hi = fmaxf(out[k - 1].hi, v[i].hi);
        else
            out[k++] = v[i];
    }
    return k;
}

static void test_cover_properties(void **state)
{
    (void)state;
    rng r = {0x1234567ULL};
    for (int trial = 0; trial < 200000; trial++) {
        st_interval iv[8];
        int n = rng_int(&r, 0, 8);
        for (int i = 0; i < n; i++) {
            /* quantized values make touching and tied gaps common */
            float a = (float)rng_int(&r, 0, 20) / 20.0f, b = (float)rng_int(&r, 0, 20) / 20.0f;
            iv[i] = (st_interval){fminf(a, b), fmaxf(a, b)};
        }
        float out[4];
        int closed = st_cover_intervals(iv, n, out);
        assert_true(st_texel_is_canonical(out));
        st_interval mg[ST_MAX_INTERVALS];
        int k = merged(iv, n, mg);
        assert_int_equal(closed, k > 2 ? k - 2 : 0);
        /* covers every input interval */
        for (int i = 0; i < n; i++) {
            if (!(iv[i].hi > iv[i].lo))
                continue;
            bool in1 = st_block1(out) && iv[i].lo >= out[ST_G] && iv[i].hi <= out[ST_R];
            bool in2 = st_block2(out) && iv[i].lo >= out[ST_A] && iv[i].hi <= out[ST_B];
            assert_true(in1 || in2);
        }
        if (k == 0) {
            assert_int_equal(st_texel_layers(out), 0);
        } else if (k <= 2) { /* exact union */
            assert_true(out[ST_R] == mg[k - 1].hi && out[ST_G] == mg[k - 1].lo);
            if (k == 2)
                assert_true(out[ST_B] == mg[0].hi && out[ST_A] == mg[0].lo);
        } else { /* the gap kept open is the largest, the upper one on a tie */
            float best = -1.0f;
            int bi = 0;
            for (int i = 0; i + 1 < k; i++)
                if (mg[i + 1].lo - mg[i].hi >= best) {
                    best = mg[i + 1].lo - mg[i].hi;
                    bi = i;
                }
            assert_true(out[ST_B] == mg[bi].hi && out[ST_G] == mg[bi + 1].lo);
            assert_true(out[ST_A] == mg[0].lo && out[ST_R] == mg[k - 1].hi);
        }
    }
}

static int descending(const void *a, const void *b)
{
    float x = *(const float *)a, y = *(const float *)b;
    return (x < y) - (x > y);
}

static void test_canonicalize(void **state)
{
    (void)state;
    rng r = {99};
    int canonical_before = 0;
    for (int trial = 0; trial < 100000; trial++) {
        float t[4];
        /* the edges too: zeros of both signs, denormals, 1 and just past
         * it, and equal heights (empty and touching blocks) */
        static const float edge[] = {0.0f, -0.0f, 1.0f, 1.0000001f, 1e-40f, FLT_MIN, 0.5f, 0.25f};
        bool edges = trial % 2 == 1;
        for (int c = 0; c < 4; c++)
            t[c] = edges ? edge[rng_int(&r, 0, 7)] : rng_f(&r) * 1.4f - 0.2f;
        if (edges && rng_u32(&r) % 2)
            qsort(t, 4, sizeof t[0], descending); /* ordered: canonical more often */
        if (rng_u32(&r) % 8 == 0)
            t[rng_int(&r, 0, 3)] = -0.0f;
        float before[4];
        memcpy(before, t, sizeof t);
        bool changed = st_texel_canonicalize(t);
        assert_true(st_texel_is_canonical(t));
        assert_int_equal(changed, memcmp(before, t, sizeof t) != 0);
        /* canonical exactly when canonicalizing changes nothing */
        assert_int_equal(st_texel_is_canonical(before), !changed);
        canonical_before += !changed;
        float again[4];
        memcpy(again, t, sizeof t);
        assert_false(st_texel_canonicalize(again)); /* idempotent */
    }
    assert_true(canonical_before > 1000); /* both sides of the property were met */
    /* reversed block 1 is empty, so block 2 moves up */
    float t[4] = {0.2f, 0.5f, 0.4f, 0.1f};
    assert_true(st_texel_canonicalize(t));
    assert_true(t[ST_R] == 0.4f && t[ST_G] == 0.1f && t[ST_B] == 0.0f && t[ST_A] == 0.0f);
    /* touching blocks merge */
    float u[4] = {0.8f, 0.5f, 0.5f, 0.1f};
    assert_true(st_texel_canonicalize(u));
    assert_true(u[ST_R] == 0.8f && u[ST_G] == 0.1f && st_texel_layers(u) == 2);
    /* a block 2 above block 1 is swapped */
    float s[4] = {0.3f, 0.1f, 0.9f, 0.6f};
    assert_true(st_texel_canonicalize(s));
    assert_true(s[ST_R] == 0.9f && s[ST_G] == 0.6f && s[ST_B] == 0.3f && s[ST_A] == 0.1f);
    /* -0 is stored as +0 */
    float z[4] = {0.5f, -0.0f, 0.0f, 0.0f};
    assert_false(st_texel_is_canonical(z));
    assert_true(st_texel_canonicalize(z));
    assert_false(signbit(z[ST_G]));
}

static void test_map_stats_and_validate(void **state)
{
    (void)state;
    st_map *m = NULL;
    assert_int_equal(st_map_create(3, 2, &m), ST_OK);
    float one[4] = {0.5f, 0.0f, 0.0f, 0.0f}, floating[4] = {0.9f, 0.6f, 0.0f, 0.0f},
          two[4] = {0.9f, 0.6f, 0.3f, 0.0f};
    memcpy(tu_texel(m, 0, 0), one, sizeof one);
    memcpy(tu_texel(m, 1, 0), one, sizeof one);
    st_map_stats s;
    st_map_stats_compute(m, &s);
    assert_int_equal(s.layers0, 4);
    assert_int_equal(s.layers2, 2);
    assert_int_equal(s.blocks, 1);
    assert_true(s.heightfield);
    memcpy(tu_texel(m, 2, 0), floating, sizeof floating);
    st_map_stats_compute(m, &s);
    assert_false(s.heightfield);
    assert_int_equal(s.blocks, 1);
    memcpy(tu_texel(m, 0, 1), two, sizeof two);
    st_map_stats_compute(m, &s);
    assert_int_equal(s.layers4, 1);
    assert_int_equal(s.blocks, 2);
    assert_int_equal(st_map_validate(m), ST_OK);

    tu_texel(m, 1, 1)[ST_B] = 0.7f; /* B > G on an empty block 1 */
    assert_int_equal(st_map_validate(m), ST_ERR_NONCANONICAL);
    assert_non_null(strstr(st_error_detail(), "(1,1)"));
    assert_int_equal(st_map_canonicalize(m), 1);
    assert_int_equal(st_map_validate(m), ST_OK);
    tu_texel(m, 2, 1)[ST_A] = NAN;
    assert_int_equal(st_map_validate(m), ST_ERR_VALUE);
    assert_non_null(strstr(st_error_detail(), "NaN"));
    st_map_destroy(&m);
    assert_null(m);
    st_map_destroy(&m); /* NULL is accepted */
}

static void test_map_limits(void **state)
{
    (void)state;
    st_map *m = NULL;
    assert_int_equal(st_map_create(0, 5, &m), ST_ERR_LIMIT);
    assert_int_equal(st_map_create(ST_MAX_DIM + 1, 1, &m), ST_ERR_LIMIT);
    assert_int_equal(st_map_create(-3, 1, &m), ST_ERR_LIMIT);
    assert_null(m);
    size_t b;
    assert_int_equal(st_map_bytes(ST_MAX_DIM, ST_MAX_DIM, 4, &b), ST_OK);
    assert_true(b == (size_t)ST_MAX_DIM * ST_MAX_DIM * 16);
    assert_int_equal(st_map_bytes(ST_MAX_DIM, ST_MAX_DIM, 1, &b), ST_OK);
    assert_true(b == (size_t)ST_MAX_DIM * ST_MAX_DIM * 4);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cover_properties),
        cmocka_unit_test(test_canonicalize),
        cmocka_unit_test(test_map_stats_and_validate),
        cmocka_unit_test(test_map_limits),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
