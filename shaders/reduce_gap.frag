#version 330 core
// The gap reduction: the tightest canonical cover of the children's blocks by
// at most two intervals (cover.glsl, the twin of st_cover_intervals).
uniform ivec2 u_src_size;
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
            vec4 t = src_texel(c);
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
    emit(cover(lo, hi, n));
}
