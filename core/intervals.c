#include "intervals.h"

#include <assert.h>
#include <float.h>
#include <math.h>
#include <string.h>

static void sort_by_lo(st_interval *v, int n)
{
    for (int i = 1; i < n; i++) {
        st_interval x = v[i];
        int j = i - 1;
        while (j >= 0 && (v[j].lo > x.lo || (v[j].lo == x.lo && v[j].hi > x.hi))) {
            v[j + 1] = v[j];
            j--;
        }
        v[j + 1] = x;
    }
}

int st_cover_intervals(const st_interval *iv, int n, float out[4])
{
    assert(n >= 0 && n <= ST_MAX_INTERVALS);
    st_interval v[ST_MAX_INTERVALS];
    int m = 0;
    for (int i = 0; i < n; i++)
        if (iv[i].hi > iv[i].lo)
            v[m++] = iv[i];
    sort_by_lo(v, m);

    /* merge overlapping or touching intervals */
    int k = 0;
    for (int i = 0; i < m; i++) {
        if (k > 0 && v[i].lo <= v[k - 1].hi) {
            if (v[i].hi > v[k - 1].hi)
                v[k - 1].hi = v[i].hi;
        } else {
            v[k++] = v[i];
        }
    }

    out[0] = out[1] = out[2] = out[3] = 0.0f;
    if (k == 0)
        return 0;
    if (k == 1) {
        out[ST_R] = v[0].hi;
        out[ST_G] = v[0].lo + 0.0f; /* a -0 bottom is stored as +0 */
        return 0;
    }
    /* keep the largest gap open; scanning upward with >= makes a tie go to the
     * upper gap */
    int best = 0;
    float best_gap = -1.0f;
    for (int i = 0; i + 1 < k; i++) {
        float gap = v[i + 1].lo - v[i].hi;
        if (gap >= best_gap) {
            best_gap = gap;
            best = i;
        }
    }
    out[ST_A] = v[0].lo + 0.0f;
    out[ST_B] = v[best].hi;
    out[ST_G] = v[best + 1].lo;
    out[ST_R] = v[k - 1].hi;
    return k - 2;
}

int st_texel_blocks(const float t[4], st_interval out[2])
{
    int n = 0;
    if (st_block1(t)) {
        out[n++] = (st_interval){t[ST_G], t[ST_R]};
        if (st_block2(t))
            out[n++] = (st_interval){t[ST_A], t[ST_B]};
    }
    return n;
}

bool st_texel_is_canonical(const float t[4]) { return st_texel_canonical_bits(t) != 0; }

bool st_texel_canonicalize(float t[4])
{
    float c[4];
    for (int i = 0; i < 4; i++) {
        float v = t[i];
        /* denormals become 0: GPUs may flush them, and the pyramid must come
         * out the same bits on both */
        c[i] = v < FLT_MIN ? 0.0f : (v > 1.0f ? 1.0f : v);
    }
    st_interval iv[2] = {{c[ST_G], c[ST_R]}, {c[ST_A], c[ST_B]}};
    float out[4];
    st_cover_intervals(iv, 2, out);
    bool changed = memcmp(out, t, sizeof out) != 0;
    memcpy(t, out, sizeof out);
    return changed;
}

bool st_texel_match_surface(const float q[4], bool top, float v, float *out)
{
    bool found = false;
    float best = 0.0f;
    for (int s = top ? 0 : 1; s < 4; s += 2) {
        if (!st_surface_present(q, s))
            continue;
        if (!found || fabsf(q[s] - v) < fabsf(best - v)) {
            best = q[s];
            found = true;
        }
    }
    *out = best;
    return found;
}
