#version 330 core
// The gap reduction: the tightest canonical cover of the children's blocks by
// at most two intervals. The same steps as st_cover_intervals (core/intervals.c):
// sort by bottom, merge what overlaps or touches, keep the largest gap open
// (the upper one on a tie).
uniform sampler2D u_src; // level k-1
uniform ivec2 u_src_size;
layout(location = 0) out vec4 o;
void main()
{
    ivec2 p = ivec2(gl_FragCoord.xy);
    float lo[8], hi[8];
    int n = 0;
    for (int j = 0; j < 2; j++)
        for (int i = 0; i < 2; i++) {
            ivec2 c = 2 * p + ivec2(i, j);
            if (c.x >= u_src_size.x || c.y >= u_src_size.y)
                continue;
            vec4 t = texelFetch(u_src, c, 0);
            if (t.x > t.y) {
                lo[n] = t.y;
                hi[n] = t.x;
                n++;
                if (t.z > t.w) {
                    lo[n] = t.w;
                    hi[n] = t.z;
                    n++;
                }
            }
        }
    for (int i = 1; i < n; i++) {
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
    for (int i = 0; i < n; i++) {
        if (k > 0 && lo[i] <= hi[k - 1]) {
            if (hi[i] > hi[k - 1])
                hi[k - 1] = hi[i];
        } else {
            lo[k] = lo[i];
            hi[k] = hi[i];
            k++;
        }
    }
    if (k == 0) {
        o = vec4(0.0);
    } else if (k == 1) {
        o = vec4(hi[0], lo[0], 0.0, 0.0);
    } else {
        int best = 0;
        float best_gap = -1.0;
        for (int i = 0; i + 1 < k; i++) {
            float gap = lo[i + 1] - hi[i];
            if (gap >= best_gap) {
                best_gap = gap;
                best = i;
            }
        }
        o = vec4(hi[k - 1], lo[best + 1], hi[best], lo[0]);
    }
}
