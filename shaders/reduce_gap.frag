#version 330 core
// The gap reduction: the tightest canonical cover of the children's blocks by
// at most two intervals (cover.glsl, the twin of st_cover_intervals). Child c
// gives slots 2c (block 1) and 2c + 1 (block 2); a missing child and an empty
// block, stored as (0, 0), give empty slots.
uniform ivec2 u_src_size;
void main()
{
    ivec2 p = ivec2(gl_FragCoord.xy);
    float lo[8], hi[8];
    for (int j = 0; j < 2; j++)
        for (int i = 0; i < 2; i++) {
            ivec2 c = 2 * p + ivec2(i, j);
            vec4 t = c.x < u_src_size.x && c.y < u_src_size.y ? src_texel(c) : vec4(0.0);
            int s = 2 * (2 * j + i);
            lo[s] = t.y;
            hi[s] = t.x;
            lo[s + 1] = t.w;
            hi[s + 1] = t.z;
        }
    emit(cover(lo, hi));
}
