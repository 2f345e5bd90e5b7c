// The ray search in the column model (docs/DESIGN.md section 3), the GPU twin of
// core/trace.c: the same loop, the same float expressions in the same order,
// so that CPU and GPU can be compared ray by ray. Shared by raysearch.frag and
// render.frag (the loader puts it after the #version line, and pages.glsl
// before it).
//   u_method: ST_METHOD_MAXMIN (gap pyramid), ST_METHOD_MAXMIN_PAPER,
//   ST_METHOD_MAXMIN_NAIVE (paper pyramid), ST_METHOD_RELIEF (level 0 only);
//   the loader defines these and ST_LEVELS from the C code.
// A ray starts at height org.z anywhere in the volume, in any direction but
// (0, 0, 0): it may descend, rise or stay level.
// With ST_SMOOTH the pyramid is the smooth model's (footprint bounds), and a
// leaf of the search tests the ray against the texel's quarters themselves,
// reading the map's texels from u_leaf in ST_LEAF_CHANNELS channels
// (core/trace.c's smooth_leaf, expression for expression).
#ifdef ST_ATLAS
uniform sampler2D u_atlas; // every level in one texture, level k at u_off[k]
uniform ivec2 u_off[ST_LEVELS];
#else
uniform sampler2D u_lv[ST_LEVELS]; // one texture per level; GLSL 3.30 indexes them by constants only
#ifdef ST_LV0_PAGES
uniform sampler2D u_lv0_p[3]; // level 0's pages after the first (in u_lv[0]), pages.glsl
uniform ivec2 u_lv0_split;
#endif
#endif
uniform ivec2 u_lsize[ST_LEVELS];
uniform int u_levels;
uniform ivec2 u_map;  // W, H
uniform vec3 u_dir;
uniform int u_method;
uniform int u_cap;
uniform int u_linear;
uniform int u_binary;

// No variables outside functions, only constants and uniforms (so that
// the engine export can turn this into a Godot shader, which has none).
// GLSL 330 takes no call in a constant's value: INF is a macro.
#define INF uintBitsToFloat(0x7f800000u)

vec4 fetch(int k, ivec2 p)
{
#ifdef ST_ATLAS
    vec4 t = texelFetch(u_atlas, u_off[k] + p, 0);
#if ST_CHANNELS == 1
    return vec4(t.x, 0.0, 0.0, 0.0); // a classic height field: [0, R]
#elif ST_CHANNELS == 2
    return vec4(t.xy, 0.0, 0.0); // one block: [G, R]
#else
    return t;
#endif
#else
    // a case per level: the C code's ST_LEVELS (the loader defines it)
#if ST_LEVELS != 15
#error "fetch() has a case for each of 15 levels: ST_LEVELS changed"
#endif
    switch (k) {
#ifdef ST_LV0_PAGES
    case 0: return paged_texel(u_lv[0], u_lv0_p[0], u_lv0_p[1], u_lv0_p[2], u_lv0_split, p);
#else
    case 0: return texelFetch(u_lv[0], p, 0);
#endif
    case 1: return texelFetch(u_lv[1], p, 0);
    case 2: return texelFetch(u_lv[2], p, 0);
    case 3: return texelFetch(u_lv[3], p, 0);
    case 4: return texelFetch(u_lv[4], p, 0);
    case 5: return texelFetch(u_lv[5], p, 0);
    case 6: return texelFetch(u_lv[6], p, 0);
    case 7: return texelFetch(u_lv[7], p, 0);
    case 8: return texelFetch(u_lv[8], p, 0);
    case 9: return texelFetch(u_lv[9], p, 0);
    case 10: return texelFetch(u_lv[10], p, 0);
    case 11: return texelFetch(u_lv[11], p, 0);
    case 12: return texelFetch(u_lv[12], p, 0);
    case 13: return texelFetch(u_lv[13], p, 0);
    case 14: return texelFetch(u_lv[14], p, 0);
    }
    return vec4(0.0);
#endif
}

float axis_exit(float o, float d, int n, float s)
{
    if (d > 0.0)
        return (float(n + 1) * s - o) / d;
    if (d < 0.0)
        return (float(n) * s - o) / d;
    return INF;
}

float map_exit(float o, float d, int size)
{
    if (d > 0.0)
        return (float(size) - o) / d;
    if (d < 0.0)
        return (0.0 - o) / d;
    return INF;
}

int child_of(float o, float d, float t, int n, float cs)
{
    int lo = 2 * n, hi = 2 * n + 1;
    float mid = float(hi) * cs;
    if (d == 0.0)
        return o >= mid ? hi : lo;
    float tm = (mid - o) / d;
    if (d > 0.0)
        return t >= tm ? hi : lo;
    return t >= tm ? lo : hi;
}

float t_at_height(float h0, float v, float dz) { return (h0 - v) / -dz; }

float vertical_exit(float h0, float dz)
{
    if (dz < 0.0)
        return h0 / -dz;
    if (dz > 0.0)
        return (1.0 - h0) / dz;
    return INF;
}

float enter_interval(float h0, float lo, float hi, float h, float t, float dz)
{
    if (h > hi)
        return dz < 0.0 ? t_at_height(h0, hi, dz) : INF;
    if (h >= lo)
        return t;
    return dz > 0.0 ? t_at_height(h0, lo, dz) : INF;
}

float interval_candidate(float h0, vec4 n, float h, float t, float dz)
{
    float c = INF;
    if (n.x > n.y)
        c = enter_interval(h0, n.y, n.x, h, t, dz);
    if (n.z > n.w) {
        float c2 = enter_interval(h0, n.w, n.z, h, t, dz);
        c = c2 < c ? c2 : c;
    }
    return c;
}

bool parity_inside(vec4 n, float h)
{
    bool b1 = n.x > n.y, b2 = n.z > n.w;
    int c = int(b1 && n.x >= h) + int(b1 && n.y > h) + int(b2 && n.z >= h) + int(b2 && n.w > h);
    return (c & 1) != 0;
}

float nearest_ahead(float h0, vec4 n, float h, float dz)
{
    if (dz < 0.0) {
        float best = 0.0;
        for (int i = 0; i < 4; i++)
            if (n[i] < h && n[i] > best)
                best = n[i];
        return best > 0.0 ? t_at_height(h0, best, dz) : INF;
    }
    if (dz > 0.0) {
        float best = INF;
        for (int i = 0; i < 4; i++)
            if (n[i] > h && n[i] < best)
                best = n[i];
        return best < INF ? t_at_height(h0, best, dz) : INF;
    }
    return INF;
}

bool inside(vec4 t, float h)
{
    return (t.x > t.y && h <= t.x && h >= t.y) || (t.z > t.w && h <= t.z && h >= t.w);
}

#ifdef ST_SMOOTH
uniform sampler2D u_leaf; // the map's texels
#ifdef ST_LEAF_PAGES
uniform sampler2D u_leaf_p[3]; // their pages after the first (in u_leaf), pages.glsl
uniform ivec2 u_leaf_split;
#endif

vec4 leaf_texel(ivec2 p)
{
    ivec2 c = clamp(p, ivec2(0), u_map - 1);
#ifdef ST_LEAF_PAGES
    vec4 t = paged_texel(u_leaf, u_leaf_p[0], u_leaf_p[1], u_leaf_p[2], u_leaf_split, c);
#else
    vec4 t = texelFetch(u_leaf, c, 0);
#endif
#if ST_LEAF_CHANNELS == 1
    return vec4(t.x, 0.0, 0.0, 0.0);
#elif ST_LEAF_CHANNELS == 2
    return vec4(t.xy, 0.0, 0.0);
#else
    return t;
#endif
}

int blocks_of(vec4 t) { return t.x > t.y ? (t.z > t.w ? 2 : 1) : 0; }

// Roots of A s^2 + B s + C in [0, L], in the stable form; returns how many.
int roots_in(float A, float B, float C, float L, out float r0, out float r1)
{
    int n = 0;
    float x1 = -1.0, x2 = -1.0;
    r0 = -1.0;
    r1 = -1.0;
    if (A == 0.0) {
        if (B != 0.0)
            x1 = -C / B;
    } else {
        float disc = B * B - 4.0 * A * C;
        if (disc < 0.0)
            return 0;
        float sq = sqrt(disc);
        float q = -0.5 * (B >= 0.0 ? B + sq : B - sq);
        x1 = q / A;
        x2 = q != 0.0 ? C / q : x1;
    }
    if (x1 > x2) {
        float tmp = x1;
        x1 = x2;
        x2 = tmp;
    }
    if (x1 >= 0.0 && x1 <= L) {
        r0 = x1;
        n = 1;
    }
    if (x2 >= 0.0 && x2 <= L && x2 != x1) {
        if (n == 0)
            r0 = x2;
        else
            r1 = x2;
        n++;
    }
    return n;
}

// One interpolated block: its top has coefficients (at, bt, ct, et) and range
// max hmax, its bottom (ab, bb, cbt, eb) and range min hmin. Lowers best to
// the first s in [0, L] inside it (block_first in core/leaf_tmpl.c).
void block_first(float at, float bt, float ct, float et, float hmax, float ab, float bb, float cbt,
                 float eb, float hmin, int st, float u0, float v0, float h0, vec3 d, float L,
                 inout float best, inout int surf)
{
    float hlo = d.z < 0.0 ? h0 + L * d.z : h0, hhi = d.z < 0.0 ? h0 : h0 + L * d.z;
    if (hlo > hmax + 1e-6 || hhi < hmin - 1e-6)
        return;
    float At = et * d.x * d.y;
    float Bt = bt * d.x + ct * d.y + et * (u0 * d.y + v0 * d.x) - d.z;
    float Ct = at + bt * u0 + ct * v0 + et * u0 * v0 - h0;
    float Ab = -(eb * d.x * d.y);
    float Bb = d.z - (bb * d.x + cbt * d.y + eb * (u0 * d.y + v0 * d.x));
    float Cb = h0 - (ab + bb * u0 + cbt * v0 + eb * u0 * v0);
    if (Ct >= 0.0 && Cb >= 0.0) {
        best = 0.0;
        surf = -1;
        return;
    }
    // above the top (the bottom lies below it), the ray enters through the
    // top, at the first root of top - h; below the bottom, through the
    // bottom: one quadratic, whose first root in [0, L] is the entry
    bool above = Ct < 0.0;
    float r0, r1;
    int n = above ? roots_in(At, Bt, Ct, L, r0, r1) : roots_in(Ab, Bb, Cb, L, r0, r1);
    if (n > 0 && r0 < best) {
        best = r0;
        surf = above ? st : st + 1;
    }
}

// The first s in [0, L] inside one of the patch's blocks, or -1: its C twin
// is st_leaf_first (core/leaf_tmpl.c), on the patch st_smooth_patch makes of
// the same four taps (core/smooth.c); here the patch is made from the taps
// as the shader fetched them.
float patch_first(vec4 t00, vec4 t10, vec4 t01, vec4 t11, vec4 own, float u0, float v0,
                  float h0, vec3 d, float L, inout int surf)
{
    float best = INF;
    int nb = blocks_of(t00);
    bool same_count = blocks_of(t10) == nb && blocks_of(t01) == nb && blocks_of(t11) == nb;
    if (!same_count) {
        for (int b = 0; b < 2; b++) {
            float hi = b == 0 ? own.x : own.z, lo = b == 0 ? own.y : own.w;
            if (!(hi > lo))
                continue;
            float c = INF;
            int sc = -1;
            if (h0 >= lo && h0 <= hi)
                c = 0.0;
            else if (h0 > hi && d.z < 0.0) {
                c = (h0 - hi) / -d.z;
                sc = 2 * b;
            } else if (h0 < lo && d.z > 0.0) {
                c = (lo - h0) / d.z;
                sc = 2 * b + 1;
            }
            if (c <= L && c < best) {
                best = c;
                surf = sc;
            }
        }
        return best <= L ? best : -1.0;
    }
    vec4 pa = t00, pb = t10 - t00, pc = t01 - t00, pe = (t11 - t01) - (t10 - t00);
    vec4 hmin = min(min(t00, t10), min(t01, t11)), hmax = max(max(t00, t10), max(t01, t11));
    if (nb >= 1)
        block_first(pa.x, pb.x, pc.x, pe.x, hmax.x, pa.y, pb.y, pc.y, pe.y, hmin.y, 0, u0, v0, h0,
                    d, L, best, surf);
    if (nb == 2 && best > 0.0)
        block_first(pa.z, pb.z, pc.z, pe.z, hmax.z, pa.w, pb.w, pc.w, pe.w, hmin.w, 2, u0, v0, h0,
                    d, L, best, surf);
    return best <= L ? best : -1.0;
}

// The leaf test of texel (i, j) for the part [ta, tb] of the ray: the ray
// against the patches of the quarters it crosses, in order. Returns the t of
// the first point inside, or -1.
float smooth_leaf(int i, int j, vec3 o, vec3 d, float h0, float ta, float tb)
{
    float mx = float(i) + 0.5, my = float(j) + 0.5, cx = INF, cy = INF;
    if (d.x != 0.0) {
        float t = (mx - o.x) / d.x;
        if (t > ta && t < tb)
            cx = t;
    }
    if (d.y != 0.0) {
        float t = (my - o.y) / d.y;
        if (t > ta && t < tb)
            cy = t;
    }
    float c1 = min(cx, cy), c2 = max(cx, cy), p0 = ta;
    int surf; // the surface hit: 0..3 as R, G, B, A; -1 a wall
    for (int k = 0; k < 3; k++) {
        float p1 = k == 0 ? min(c1, tb) : (k == 1 ? min(c2, tb) : tb);
        float tm = 0.5 * (p0 + p1);
        int qx = o.x + tm * d.x >= mx ? 1 : 0, qy = o.y + tm * d.y >= my ? 1 : 0;
        ivec2 c0 = ivec2(i + qx - 1, j + qy - 1);
        vec4 t00 = leaf_texel(c0), t10 = leaf_texel(c0 + ivec2(1, 0));
        vec4 t01 = leaf_texel(c0 + ivec2(0, 1)), t11 = leaf_texel(c0 + ivec2(1, 1));
        // the texel itself is the tap at (1 - qx, 1 - qy)
        vec4 own = qx == 1 ? (qy == 1 ? t00 : t01) : (qy == 1 ? t10 : t11);
        float u0 = o.x + p0 * d.x - (float(c0.x) + 0.5), v0 = o.y + p0 * d.y - (float(c0.y) + 0.5);
        float s = patch_first(t00, t10, t01, t11, own, u0, v0, h0 + p0 * d.z, d, p1 - p0, surf);
        if (s >= 0.0)
            return p0 + s;
        if (p1 >= tb)
            break;
        p0 = p1;
    }
    return -1.0;
}

// Relief under the smooth model: the four channels filtered as GL_LINEAR
// filters them (the same taps and weights), then the interval test.
bool relief_inside(float x, float y, float h)
{
    ivec2 c = min(ivec2(int(x), int(y)), u_map - 1);
    int qx = x - float(c.x) >= 0.5 ? 1 : 0, qy = y - float(c.y) >= 0.5 ? 1 : 0;
    ivec2 c0 = c + ivec2(qx - 1, qy - 1);
    vec4 t00 = leaf_texel(c0), t10 = leaf_texel(c0 + ivec2(1, 0));
    vec4 t01 = leaf_texel(c0 + ivec2(0, 1)), t11 = leaf_texel(c0 + ivec2(1, 1));
    vec4 pa = t00, pb = t10 - t00, pc = t01 - t00, pe = (t11 - t01) - (t10 - t00);
    float u = x - (float(c0.x) + 0.5), v = y - (float(c0.y) + 0.5);
    vec4 f = pa + pb * u + pc * v + pe * u * v;
    return inside(f, h);
}
#else
bool relief_inside(float x, float y, float h)
{
    return inside(fetch(0, min(ivec2(int(x), int(y)), u_map - 1)), h);
}
#endif

// Returns t of the hit (or -1) and writes the iterations, and adds the
// texels read to `fetches`; any direction. The search ends at tmax (see
// search()).
float trace_pyramid(vec3 org, vec3 d, float tmax, out int iters, out bool capped, inout int fetches)
{
    float ox = org.x, oy = org.y, dx = d.x, dy = d.y, dz = d.z, h0 = org.z;
    float tvert = min(vertical_exit(h0, dz), tmax);
    float tend = min(tvert, min(map_exit(ox, dx, u_map.x), map_exit(oy, dy, u_map.y)));
    int sx = dx > 0.0 ? 1 : -1, sy = dy > 0.0 ? 1 : -1;
    int top = u_levels - 1;
    int k = top, nx = 0, ny = 0, it = 0;
    float t = 0.0;
    capped = false;
    if (u_method == ST_METHOD_MAXMIN) { // maxmin starts at the level as wide as the ray's path
        float reach2 = tend * tend * (dx * dx + dy * dy);
        int k0 = 0;
        while (k0 < top && float(1 << k0) * float(1 << k0) < reach2)
            k0++;
        k = k0;
        nx = int(floor(ox)) >> k0;
        ny = int(floor(oy)) >> k0;
    }
    // a ray that starts on the lower face of its cell and heads out through
    // it is in that cell at its start only: tested first (starts_leaving and
    // inside_at_start in core/trace.c)
#ifdef ST_SMOOTH
    float per = 2.0;
#else
    float per = 1.0;
#endif
    if ((dx < 0.0 && per * ox == floor(per * ox)) || (dy < 0.0 && per * oy == floor(per * oy))) {
        it++;
        ivec2 c = ivec2(int(floor(ox)), int(floor(oy)));
#ifdef ST_SMOOTH
        fetches += 4;
        int qx = ox - float(c.x) >= 0.5 ? 1 : 0, qy = oy - float(c.y) >= 0.5 ? 1 : 0;
        ivec2 c0 = ivec2(c.x + qx - 1, c.y + qy - 1);
        vec4 t00 = leaf_texel(c0), t10 = leaf_texel(c0 + ivec2(1, 0));
        vec4 t01 = leaf_texel(c0 + ivec2(0, 1)), t11 = leaf_texel(c0 + ivec2(1, 1));
        vec4 own = qx == 1 ? (qy == 1 ? t00 : t01) : (qy == 1 ? t10 : t11);
        float u0 = ox - (float(c0.x) + 0.5), v0 = oy - (float(c0.y) + 0.5);
        int surf;
        bool in_start = patch_first(t00, t10, t01, t11, own, u0, v0, h0, d, 0.0, surf) >= 0.0;
#else
        fetches += 1;
        bool in_start = inside(fetch(0, c), h0);
#endif
        if (in_start) {
            iters = it;
            return 0.0;
        }
    }
    // With ST_SMOOTH the leaf test runs outside the walk: the walk (the inner
    // loop) stops at a leaf, the leaf is tested, and the walk goes on from it.
    // On SIMD hardware this runs the long leaf code once for all the rays of
    // a group that reached a leaf, instead of at every step in which any ray
    // of the group did. The steps and their count are those of core/trace.c.
    bool done = false;
    while (!done) {
        bool leaf = false;
        float tl0 = 0.0, tl1 = 0.0, ltx = 0.0, lty = 0.0, ltcell = 0.0;
        done = true;
        while (it < u_cap) {
            it++;
            fetches++;
            vec4 n = fetch(k, ivec2(nx, ny));
            float s = float(1 << k);
            float tx = axis_exit(ox, dx, nx, s), ty = axis_exit(oy, dy, ny, s);
            float tcell = min(tx, ty);
            float tlim = min(tcell, tend);
            float h = h0 + t * dz;
            float tc;
            if (u_method == ST_METHOD_MAXMIN)
                tc = interval_candidate(h0, n, h, t, dz);
            else if (parity_inside(n, h))
                tc = t;
            else if (u_method == ST_METHOD_MAXMIN_PAPER && n.z > n.y)
                tc = t;
            else
                tc = nearest_ahead(h0, n, h, dz);
#ifdef ST_SMOOTH
            if (tc <= tlim && k > 0) {
#else
            if (tc <= tlim) {
#endif
                t = tc > t ? tc : t;
                if (k == 0) {
                    iters = it;
                    return t;
                }
                float cs = float(1 << (k - 1));
                nx = child_of(ox, dx, t, nx, cs);
                ny = child_of(oy, dy, t, ny, cs);
                k--;
                nx = min(nx, u_lsize[k].x - 1);
                ny = min(ny, u_lsize[k].y - 1);
                continue;
            }
            if (tc <= tlim) { // a leaf of the smooth search: the bound allows solid here
                leaf = true;
                tl0 = tc > t ? tc : t;
                tl1 = tlim;
                ltx = tx;
                lty = ty;
                ltcell = tcell;
                break;
            }
            if (tcell >= tend)
                break;
            t = tcell;
            if (tx <= ty)
                nx += sx;
            if (ty <= tx)
                ny += sy;
            if (nx < 0 || ny < 0 || nx >= u_lsize[k].x || ny >= u_lsize[k].y)
                break;
            if (k < top) {
                k++;
                nx >>= 1;
                ny >>= 1;
            }
        }
#ifdef ST_SMOOTH
        if (leaf) {
            fetches += 9;
            float th = smooth_leaf(nx, ny, org, d, h0, tl0, tl1);
            if (th >= 0.0) {
                iters = it;
                return th;
            }
            // nothing in the leaf: leave it as from an empty node, and walk on
            if (ltcell < tend) {
                t = ltcell;
                if (ltx <= lty)
                    nx += sx;
                if (lty <= ltx)
                    ny += sy;
                if (nx >= 0 && ny >= 0 && nx < u_lsize[k].x && ny < u_lsize[k].y) {
                    if (k < top) {
                        k++;
                        nx >>= 1;
                        ny >>= 1;
                    }
                    done = false;
                }
            }
        }
#endif
    }
    iters = it;
    capped = it >= u_cap;
    return -1.0;
}

#ifdef ST_SMOOTH
const int RELIEF_TAPS = 4; // texels a relief sample reads
#else
const int RELIEF_TAPS = 1;
#endif

float trace_relief(vec3 org, vec3 d, float tmax, out int iters, inout int fetches)
{
    float h0 = org.z;
    float span = vertical_exit(h0, d.z);
    if (d.z == 0.0)
        span = min(map_exit(org.x, d.x, u_map.x), map_exit(org.y, d.y, u_map.y));
    span = min(span, tmax);
    float dt = span / float(u_linear);
    float tprev = 0.0, tin = -1.0;
    int it = 0;
    for (int i = 1; i <= u_linear; i++) {
        float ti = float(i) * dt;
        float x = org.x + ti * d.x, y = org.y + ti * d.y, h = h0 + ti * d.z;
        if (!(x >= 0.0 && x < float(u_map.x) && y >= 0.0 && y < float(u_map.y)))
            break;
        it++;
        fetches += RELIEF_TAPS;
        if (relief_inside(x, y, h)) {
            tin = ti;
            break;
        }
        tprev = ti;
    }
    iters = it;
    if (tin < 0.0)
        return -1.0;
    float lo = tprev, hi = tin;
    for (int i = 0; i < u_binary; i++) {
        float mid = 0.5 * (lo + hi);
        float x = org.x + mid * d.x, y = org.y + mid * d.y, h = h0 + mid * d.z;
        it++;
        fetches += RELIEF_TAPS;
        if (relief_inside(x, y, h))
            hi = mid;
        else
            lo = mid;
    }
    iters = it;
    return hi;
}

// Either method family, for the ray from org (its height org.z) along d.
// The search ends at tmax, as a miss, if it has found nothing before: a
// shadow ray needs to know only whether something lies before the point it
// lights. INF for every other ray, which is what core/trace.c searches (it
// has no such end). The texels read are added to `fetches`
// (st_hit.fetches).
float search(vec3 org, vec3 d, float tmax, out int iters, out bool capped, inout int fetches)
{
    capped = false;
    return u_method == ST_METHOD_RELIEF ? trace_relief(org, d, tmax, iters, fetches)
                                        : trace_pyramid(org, d, tmax, iters, capped, fetches);
}
