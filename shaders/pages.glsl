// A texture too big for the driver in one piece is kept in pages: 2 x 2
// textures that split it at `split`, page (1, 0) right of page (0, 0) and
// (0, 1) above it. A texel of it is one fetch from the page that holds it.
vec4 paged_texel(sampler2D p00, sampler2D p10, sampler2D p01, sampler2D p11, ivec2 split, ivec2 p)
{
    if (p.y < split.y) {
        if (p.x < split.x)
            return texelFetch(p00, p, 0);
        return texelFetch(p10, p - ivec2(split.x, 0), 0);
    }
    if (p.x < split.x)
        return texelFetch(p01, p - ivec2(0, split.y), 0);
    return texelFetch(p11, p - split, 0);
}
