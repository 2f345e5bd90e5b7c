#version 330 core
// The paper's two normal maps in one pass (normals.glsl for each surface):
// NX holds x of the normals of R, G, B, A and NY their y.
uniform ivec2 u_map;
uniform float u_depth;
layout(location = 0) out vec4 o_nx;
layout(location = 1) out vec4 o_ny;

vec4 level0_texel(ivec2 p) { return src_texel(p); }

void main()
{
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec4 t = src_texel(p);
    vec4 nx = vec4(0.0), ny = vec4(0.0);
    for (int s = 0; s < 4; s++) {
        vec2 n = texel_normal(p, t, s, u_map, u_depth);
        nx[s] = n.x;
        ny[s] = n.y;
    }
    o_nx = nx;
    o_ny = ny;
}
