#version 330 core
// The footprint bounds of the smooth model (DESIGN section 3a), the twin of
// st_smooth_bound (core/smooth.c): for each quarter of the texel, the blocks
// its four taps share, each as [min of the bottoms, max of the tops], or the
// texel's own blocks where the taps disagree; then the cover rule.
uniform ivec2 u_map;

int blocks_of(vec4 t) { return t.x > t.y ? (t.z > t.w ? 2 : 1) : 0; }

void main()
{
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec4 own = src_texel(p);
    float lo[8], hi[8];
    int n = 0;
    for (int qy = 0; qy < 2; qy++)
        for (int qx = 0; qx < 2; qx++) {
            ivec2 c0 = p + ivec2(qx - 1, qy - 1);
            vec4 t[4];
            t[0] = src_texel(clamp(c0, ivec2(0), u_map - 1));
            t[1] = src_texel(clamp(c0 + ivec2(1, 0), ivec2(0), u_map - 1));
            t[2] = src_texel(clamp(c0 + ivec2(0, 1), ivec2(0), u_map - 1));
            t[3] = src_texel(clamp(c0 + ivec2(1, 1), ivec2(0), u_map - 1));
            int b = blocks_of(t[0]);
            bool shared = blocks_of(t[1]) == b && blocks_of(t[2]) == b && blocks_of(t[3]) == b;
            if (!shared) {
                if (own.x > own.y) {
                    lo[n] = own.y;
                    hi[n] = own.x;
                    n++;
                    if (own.z > own.w) {
                        lo[n] = own.w;
                        hi[n] = own.z;
                        n++;
                    }
                }
                continue;
            }
            if (b >= 1) {
                lo[n] = min(min(t[0].y, t[1].y), min(t[2].y, t[3].y));
                hi[n] = max(max(t[0].x, t[1].x), max(t[2].x, t[3].x));
                n++;
            }
            if (b == 2) {
                lo[n] = min(min(t[0].w, t[1].w), min(t[2].w, t[3].w));
                hi[n] = max(max(t[0].z, t[1].z), max(t[2].z, t[3].z));
                n++;
            }
        }
    emit(cover(lo, hi, n));
}
