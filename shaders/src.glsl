// The texture a pass reads, u_src, in one piece or in pages (pages.glsl, put
// before this file): the loader defines ST_SRC_PAGES for pages. A pass into
// a paged texture draws each page in turn, and adds the page's corner,
// u_origin, to gl_FragCoord. A pass with outputs of its own defines
// ST_OWN_OUTPUTS.
uniform sampler2D u_src;
#ifdef ST_SRC_PAGES
uniform sampler2D u_src_p[3];
uniform ivec2 u_src_split;
vec4 src_texel(ivec2 p) { return paged_texel(u_src, u_src_p[0], u_src_p[1], u_src_p[2], u_src_split, p); }
#else
vec4 src_texel(ivec2 p) { return texelFetch(u_src, p, 0); }
#endif
#ifndef ST_OWN_OUTPUTS
layout(location = 0) out vec4 o;
void emit(vec4 v) { o = v; }
#endif
