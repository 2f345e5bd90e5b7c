#version 330 core
// Normals of the four surfaces, the GPU twin of core/normals.c: central
// differences of the matching surface (same kind, closest height) of each
// neighbour, one-sided where a neighbour has none, scaled by the relief depth.
// Writes the paper's two maps at once: NX (x of R,G,B,A) and NY (y).
uniform ivec2 u_map;
uniform float u_depth;
layout(location = 0) out vec4 o_nx;
layout(location = 1) out vec4 o_ny;

bool present(vec4 t, int s) { return s < 2 ? t.x > t.y : t.z > t.w; }

bool match(vec4 q, bool top, float v, out float best)
{
    bool found = false;
    best = 0.0;
    for (int s = top ? 0 : 1; s < 4; s += 2) {
        if (!present(q, s))
            continue;
        if (!found || abs(q[s] - v) < abs(best - v)) {
            best = q[s];
            found = true;
        }
    }
    return found;
}

float slope(ivec2 p, ivec2 ax, bool top, float v)
{
    float lo = v, hi = v;
    bool has_lo = false, has_hi = false;
    ivec2 a = p - ax, b = p + ax;
    if (a.x >= 0 && a.y >= 0)
        has_lo = match(src_texel(a), top, v, lo);
    if (b.x < u_map.x && b.y < u_map.y)
        has_hi = match(src_texel(b), top, v, hi);
    if (has_lo && has_hi)
        return 0.5 * (hi - lo);
    if (has_hi)
        return hi - v;
    if (has_lo)
        return v - lo;
    return 0.0;
}

void main()
{
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec4 t = src_texel(p);
    vec4 nx = vec4(0.0), ny = vec4(0.0);
    for (int s = 0; s < 4; s++) {
        if (!present(t, s))
            continue;
        bool top = s == 0 || s == 2;
        float gx = slope(p, ivec2(1, 0), top, t[s]) * u_depth;
        float gy = slope(p, ivec2(0, 1), top, t[s]) * u_depth;
        float sx = top ? -gx : gx, sy = top ? -gy : gy;
        float len = sqrt(sx * sx + sy * sy + 1.0);
        nx[s] = sx / len;
        ny[s] = sy / len;
    }
    o_nx = nx;
    o_ny = ny;
}
