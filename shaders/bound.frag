#version 330 core
// The footprint bounds of the smooth model (docs/DESIGN.md section 3a), the twin of
// st_smooth_bound (core/smooth.c): for each quarter of the texel, the blocks
// its four taps share, each as [min of the bottoms, max of the tops], or the
// texel's own blocks where the taps disagree; then the cover rule.
uniform ivec2 u_map;
uniform ivec2 u_origin; // the corner of the page drawn (src.glsl)

int blocks_of(vec4 t) { return t.x > t.y ? (t.z > t.w ? 2 : 1) : 0; }

void main()
{
    ivec2 p = ivec2(gl_FragCoord.xy) + u_origin;
    // the 3x3 texels around p, clamped to the map: quarter (qx, qy) has the
    // taps t[3 * (qy + j) + qx + i], i, j in {0, 1}; t[4] is the texel itself
    vec4 t[9];
    int b[9];
    for (int j = 0; j < 3; j++)
        for (int i = 0; i < 3; i++) {
            t[3 * j + i] = src_texel(clamp(p + ivec2(i - 1, j - 1), ivec2(0), u_map - 1));
            b[3 * j + i] = blocks_of(t[3 * j + i]);
        }
    // quarter q gives slots 2q (block 1) and 2q + 1 (block 2). Taps that share
    // their blocks give the channel-wise min of the bottoms and max of the
    // tops, where a block they all lack stays (0, 0), an empty slot.
    float lo[8], hi[8];
    for (int qy = 0; qy < 2; qy++)
        for (int qx = 0; qx < 2; qx++) {
            int c = 3 * qy + qx;
            bool same_count = b[c + 1] == b[c] && b[c + 3] == b[c] && b[c + 4] == b[c];
            vec4 l = min(min(t[c], t[c + 1]), min(t[c + 3], t[c + 4]));
            vec4 h = max(max(t[c], t[c + 1]), max(t[c + 3], t[c + 4]));
            if (!same_count)
                l = h = t[4];
            int s = 2 * (2 * qy + qx);
            lo[s] = l.y;
            hi[s] = h.x;
            lo[s + 1] = l.w;
            hi[s + 1] = h.z;
        }
    emit(cover(lo, hi));
}
