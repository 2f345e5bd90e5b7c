// The cover rule of core/intervals.c (st_cover_intervals), the same steps in
// the same order: sort by bottom, merge what overlaps or touches, keep the
// largest gap open (the upper one on a tie). At most 8 intervals. Shared by
// reduce_gap.frag and bound.frag.
vec4 cover(float lo[8], float hi[8], int n)
{
    // drop the empty ones
    int m = 0;
    for (int i = 0; i < n; i++)
        if (hi[i] > lo[i]) {
            lo[m] = lo[i];
            hi[m] = hi[i];
            m++;
        }
    for (int i = 1; i < m; i++) {
        float xl = lo[i], xh = hi[i];
        int j = i - 1;
        while (j >= 0 && (lo[j] > xl || (lo[j] == xl && hi[j] > xh))) {
            lo[j + 1] = lo[j];
            hi[j + 1] = hi[j];
            j--;
        }
        lo[j + 1] = xl;
        hi[j + 1] = xh;
    }
    int k = 0;
    for (int i = 0; i < m; i++) {
        if (k > 0 && lo[i] <= hi[k - 1]) {
            if (hi[i] > hi[k - 1])
                hi[k - 1] = hi[i];
        } else {
            lo[k] = lo[i];
            hi[k] = hi[i];
            k++;
        }
    }
    if (k == 0)
        return vec4(0.0);
    if (k == 1)
        return vec4(hi[0], lo[0] + 0.0, 0.0, 0.0);
    int best = 0;
    float best_gap = -1.0;
    for (int i = 0; i + 1 < k; i++) {
        float gap = lo[i + 1] - hi[i];
        if (gap >= best_gap) {
            best_gap = gap;
            best = i;
        }
    }
    return vec4(hi[k - 1], lo[best + 1], hi[best], lo[0] + 0.0);
}
