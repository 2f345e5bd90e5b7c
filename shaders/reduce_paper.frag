#version 330 core
// The paper's reduction: R = max, G = min, B = max, A = min over the children
// that exist, the (0,0) of empty blocks included. Exact in float32.
uniform ivec2 u_src_size;
void main()
{
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec4 r = src_texel(2 * p);
    for (int j = 0; j < 2; j++)
        for (int i = 0; i < 2; i++) {
            ivec2 c = 2 * p + ivec2(i, j);
            if ((i | j) == 0 || c.x >= u_src_size.x || c.y >= u_src_size.y)
                continue;
            vec4 t = src_texel(c);
            r.x = t.x > r.x ? t.x : r.x;
            r.y = t.y < r.y ? t.y : r.y;
            r.z = t.z > r.z ? t.z : r.z;
            r.w = t.w < r.w ? t.w : r.w;
        }
    emit(r);
}
