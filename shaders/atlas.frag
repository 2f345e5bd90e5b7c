#version 330 core
// Copies a pyramid level into the search atlas in the channels the map needs:
// R alone for a classic height field, or R and the hull's bottom for a map of
// one block per texel. The hull of a node, [bottom of its lowest block, R],
// bounds every leaf under it, as the node does.
uniform sampler2D u_src; // the level texture
uniform ivec2 u_off;     // where the level sits in the atlas
layout(location = 0) out vec4 o;
void main()
{
    vec4 t = texelFetch(u_src, ivec2(gl_FragCoord.xy) - u_off, 0);
#ifdef ST_ATLAS_ALL
    o = t; // all four channels: a level texture that stores fewer, read as four
#else
    o = vec4(t.x, t.z > t.w ? t.w : t.y, 0.0, 0.0);
#endif
}
