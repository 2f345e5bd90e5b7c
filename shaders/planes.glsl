// The texture a pass reads (u_src) and the one it writes, either of which may
// be stored in planes: a map too big for the driver as one RGBA32F texture is
// kept as four R32F textures, R in u_src and G, B, A in u_src_p, and a pass
// into such a level writes four outputs. The loader defines ST_SRC_PLANES and
// ST_OUT_PLANES; a pass with outputs of its own defines ST_OWN_OUTPUTS.
uniform sampler2D u_src;
#ifdef ST_SRC_PLANES
uniform sampler2D u_src_p[3];
vec4 src_texel(ivec2 p)
{
    return vec4(texelFetch(u_src, p, 0).x, texelFetch(u_src_p[0], p, 0).x,
                texelFetch(u_src_p[1], p, 0).x, texelFetch(u_src_p[2], p, 0).x);
}
#else
vec4 src_texel(ivec2 p) { return texelFetch(u_src, p, 0); }
#endif
#ifndef ST_OWN_OUTPUTS
#ifdef ST_OUT_PLANES
layout(location = 0) out float o_r;
layout(location = 1) out float o_g;
layout(location = 2) out float o_b;
layout(location = 3) out float o_a;
void emit(vec4 v)
{
    o_r = v.x;
    o_g = v.y;
    o_b = v.z;
    o_a = v.w;
}
#else
layout(location = 0) out vec4 o;
void emit(vec4 v) { o = v; }
#endif
#endif
