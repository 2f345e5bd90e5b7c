// The cover rule of core/intervals.c (st_cover_intervals) over eight slots,
// a slot with hi <= lo being empty: sort by bottom, merge what overlaps or
// touches, keep the largest gap open (the upper one on a tie), the same steps
// on the same floats. The sort is a fixed network and the merge a fixed scan,
// with no index that depends on the data: SIMD shading pays for every path
// of such code. Intervals with equal bottoms may sort either way; the merge
// gives the same result for both. Shared by reduce_gap.frag and bound.frag.
void cover_swap(inout float lo[8], inout float hi[8], int a, int b)
{
    bool s = lo[a] > lo[b];
    float l = lo[a], h = hi[a];
    lo[a] = s ? lo[b] : l;
    hi[a] = s ? hi[b] : h;
    lo[b] = s ? l : lo[b];
    hi[b] = s ? h : hi[b];
}

vec4 cover(float lo[8], float hi[8])
{
    // empty slots sort last: no height reaches 2
    for (int i = 0; i < 8; i++)
        if (!(hi[i] > lo[i]))
            lo[i] = hi[i] = 2.0;
    // Batcher's odd-even merge sort of eight
    cover_swap(lo, hi, 0, 1); cover_swap(lo, hi, 2, 3);
    cover_swap(lo, hi, 4, 5); cover_swap(lo, hi, 6, 7);
    cover_swap(lo, hi, 0, 2); cover_swap(lo, hi, 1, 3);
    cover_swap(lo, hi, 4, 6); cover_swap(lo, hi, 5, 7);
    cover_swap(lo, hi, 1, 2); cover_swap(lo, hi, 5, 6);
    cover_swap(lo, hi, 0, 4); cover_swap(lo, hi, 1, 5);
    cover_swap(lo, hi, 2, 6); cover_swap(lo, hi, 3, 7);
    cover_swap(lo, hi, 2, 4); cover_swap(lo, hi, 3, 5);
    cover_swap(lo, hi, 1, 2); cover_swap(lo, hi, 3, 4);
    cover_swap(lo, hi, 5, 6);
    if (!(hi[0] > lo[0]))
        return vec4(0.0);
    float top = hi[0], gap = -1.0, gap_lo = 0.0, gap_hi = 0.0;
    for (int i = 1; i < 8; i++) {
        bool full = hi[i] > lo[i];
        bool apart = full && lo[i] > top;
        float g = lo[i] - top;
        bool best = apart && g >= gap;
        gap = best ? g : gap;
        gap_lo = best ? top : gap_lo;
        gap_hi = best ? lo[i] : gap_hi;
        top = full ? max(top, hi[i]) : top;
    }
    if (gap < 0.0)
        return vec4(top, lo[0] + 0.0, 0.0, 0.0);
    return vec4(top, gap_hi, gap_lo, lo[0] + 0.0);
}
