// The normal of one of a texel's four surfaces, the GPU twin of
// core/normals.c: central differences of the matching surface (same kind,
// closest height) of each neighbour, one-sided where a neighbour has none,
// scaled by the relief depth. The renderer calls it where a ray hits (no
// normal maps are kept for it); normals.frag writes the paper's two maps with
// it. The including shader defines level0_texel, the map's texel at p.
vec4 level0_texel(ivec2 p);

bool nrm_present(vec4 t, int s) { return s < 2 ? t.x > t.y : t.z > t.w; }

bool nrm_match(vec4 q, bool top, float v, out float best)
{
    bool found = false;
    best = 0.0;
    for (int s = top ? 0 : 1; s < 4; s += 2) {
        if (!nrm_present(q, s))
            continue;
        if (!found || abs(q[s] - v) < abs(best - v)) {
            best = q[s];
            found = true;
        }
    }
    return found;
}

float nrm_slope(ivec2 p, ivec2 ax, bool top, float v, ivec2 size)
{
    float lo = v, hi = v;
    bool has_lo = false, has_hi = false;
    ivec2 a = p - ax, b = p + ax;
    if (a.x >= 0 && a.y >= 0)
        has_lo = nrm_match(level0_texel(a), top, v, lo);
    if (b.x < size.x && b.y < size.y)
        has_hi = nrm_match(level0_texel(b), top, v, hi);
    if (has_lo && has_hi)
        return 0.5 * (hi - lo);
    if (has_hi)
        return hi - v;
    if (has_lo)
        return v - lo;
    return 0.0;
}

// x and y of the unit normal of surface s of texel t at p (0, 0 where the
// surface is absent) on a map of `size` texels and relief `depth`
vec2 texel_normal(ivec2 p, vec4 t, int s, ivec2 size, float depth)
{
    if (!nrm_present(t, s))
        return vec2(0.0);
    bool top = s == 0 || s == 2;
    float gx = nrm_slope(p, ivec2(1, 0), top, t[s], size) * depth;
    float gy = nrm_slope(p, ivec2(0, 1), top, t[s], size) * depth;
    float sx = top ? -gx : gx, sy = top ? -gy : gy;
    float len = sqrt(sx * sx + sy * sy + 1.0);
    return vec2(sx / len, sy / len);
}
