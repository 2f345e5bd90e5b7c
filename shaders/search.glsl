// The ray search in the column model (DESIGN section 3), the GPU twin of
// core/trace.c: the same loop, the same float expressions in the same order,
// so that CPU and GPU can be compared ray by ray. Shared by raysearch.frag and
// render.frag (the loader puts it after the #version line).
//   u_method: ST_METHOD_MAXMIN (gap pyramid), ST_METHOD_MAXMIN_PAPER,
//   ST_METHOD_MAXMIN_NAIVE (paper pyramid), ST_METHOD_RELIEF (level 0 only);
//   the loader defines these and ST_LEVELS from the C code.
// A ray starts at height g_h0 (1 for the pinned trace: rays enter at the top).
#ifdef ST_ATLAS
uniform sampler2D u_atlas; // every level in one texture, level k at u_off[k]
uniform ivec2 u_off[ST_LEVELS];
#else
uniform sampler2D u_lv[ST_LEVELS]; // one texture per level; GLSL 3.30 indexes them by constants only
#endif
uniform ivec2 u_lsize[ST_LEVELS];
uniform int u_levels;
uniform ivec2 u_map;  // W, H
uniform vec3 u_dir;
uniform int u_method;
uniform int u_cap;
uniform int u_linear;
uniform int u_binary;

float INF = uintBitsToFloat(0x7f800000u);
float g_h0 = 1.0;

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
    switch (k) {
    case 0: return texelFetch(u_lv[0], p, 0);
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

float t_at_height(float v, float dz) { return (g_h0 - v) / -dz; }

float interval_candidate(vec4 n, float h, float t, float dz)
{
    float c = INF;
    if (n.x > n.y) {
        if (h > n.x)
            c = t_at_height(n.x, dz);
        else if (h >= n.y)
            c = t;
    }
    if (n.z > n.w) {
        float c2 = INF;
        if (h > n.z)
            c2 = t_at_height(n.z, dz);
        else if (h >= n.w)
            c2 = t;
        c = c2 < c ? c2 : c;
    }
    return c;
}

bool parity_inside(vec4 n, float h)
{
    int c = int(n.x >= h) + int(n.y > h) + int(n.z >= h) + int(n.w > h);
    return (c & 1) != 0;
}

float nearest_below(vec4 n, float h, float dz)
{
    float best = 0.0;
    for (int i = 0; i < 4; i++)
        if (n[i] < h && n[i] > best)
            best = n[i];
    return best > 0.0 ? t_at_height(best, dz) : INF;
}

bool inside(vec4 t, float h)
{
    return (t.x > t.y && h <= t.x && h >= t.y) || (t.z > t.w && h <= t.z && h >= t.w);
}

// Returns t of the hit (or -1) and writes the iterations; d.z < 0.
float trace_pyramid(vec3 org, vec3 d, out int iters, out bool capped)
{
    float ox = org.x, oy = org.y, dx = d.x, dy = d.y, dz = d.z;
    float tfloor = g_h0 / -dz;
    float tend = min(tfloor, min(map_exit(ox, dx, u_map.x), map_exit(oy, dy, u_map.y)));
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
    while (it < u_cap) {
        it++;
        vec4 n = fetch(k, ivec2(nx, ny));
        float s = float(1 << k);
        float tx = axis_exit(ox, dx, nx, s), ty = axis_exit(oy, dy, ny, s);
        float tcell = min(tx, ty);
        float tlim = min(tcell, tend);
        float h = g_h0 + t * dz;
        float tc;
        if (u_method == ST_METHOD_MAXMIN)
            tc = interval_candidate(n, h, t, dz);
        else if (parity_inside(n, h))
            tc = t;
        else if (u_method == ST_METHOD_MAXMIN_PAPER && n.z > n.y)
            tc = t;
        else
            tc = nearest_below(n, h, dz);
        if (tc <= tlim) {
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
    iters = it;
    capped = it >= u_cap;
    return -1.0;
}

float trace_relief(vec3 org, vec3 d, out int iters)
{
    float tfloor = g_h0 / -d.z;
    float dt = tfloor / float(u_linear);
    float tprev = 0.0, tin = -1.0;
    int it = 0;
    for (int i = 1; i <= u_linear; i++) {
        float ti = float(i) * dt;
        float x = org.x + ti * d.x, y = org.y + ti * d.y, h = g_h0 + ti * d.z;
        if (!(x >= 0.0 && x < float(u_map.x) && y >= 0.0 && y < float(u_map.y)))
            break;
        it++;
        ivec2 c = min(ivec2(int(x), int(y)), u_map - 1);
        if (inside(fetch(0, c), h)) {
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
        float x = org.x + mid * d.x, y = org.y + mid * d.y, h = g_h0 + mid * d.z;
        ivec2 c = min(ivec2(int(x), int(y)), u_map - 1);
        it++;
        if (inside(fetch(0, c), h))
            hi = mid;
        else
            lo = mid;
    }
    iters = it;
    return hi;
}

// Either method family.
float search(vec3 org, vec3 d, out int iters, out bool capped)
{
    g_h0 = org.z;
    capped = false;
    return u_method == ST_METHOD_RELIEF ? trace_relief(org, d, iters) : trace_pyramid(org, d, iters, capped);
}
