// The relief volume seen by a perspective camera: the box [0,W] x [0,H] x
// [0,D] (D = relief depth in texels), searched with the chosen method, shaded
// with a directional light and a shadow ray: the column model with the
// normal of the surface hit (normals.glsl, the texels the search reads), the
// smooth model with its patch's own.
// Every ray, whatever its direction (rays looking up, shadow rays from a low
// light), is searched on the pyramid (search.glsl).
// Views: 0 shaded, 1 iterations heat map (the camera ray's and the shadow
// ray's together), 2 inverted texels of one level of the paper pyramid, 3
// layer count, 4 the height of one surface, 5 the cost of each pixel as
// numbers (for a float target): the camera ray's iterations, the shadow
// ray's, the texels both fetched, and 1 where the camera ray hit solid, 2 on
// the floor, plus 4 when a ray was capped. Alpha is 1 where a ray hit solid.
uniform sampler2D u_inv;      // one level of the paper pyramid (view 2)
uniform int u_inv_shift;     // its level; -1: level 0 in pages, which never inverts
uniform vec2 u_res; // the viewport's width and height in pixels
uniform vec4 u_cursor; // brush cursor: x, y, h (texture space), radius in texels (0: none)
uniform float u_depth;
#ifdef ST_MESH
// The material on a mesh (mesh.vert): the camera is the engine's matrices
// (with ST_GODOT, the engine's own built-ins: godot.glsl).
uniform int u_floor; // 1: the floor (h = 0 where no block is) is drawn, 0: it is discarded
#ifndef ST_GODOT
uniform mat4 u_model, u_view_matrix, u_projection;
in vec3 v_map;       // the fragment's point on the mesh, in map space
flat in vec4 v_eye;  // the eye in map space (w = 1), or toward it (w = 0, orthographic)
#endif
#else
uniform vec2 u_origin;
uniform vec3 u_cam, u_right, u_up, u_fwd; // the eye and its unit axes, in map space
uniform float u_tan;
#endif
uniform vec3 u_light; // toward the light, in map space (x, y in texels, z = height * u_depth), normalized
uniform int u_view, u_shadows;
uniform int u_layer;       // view 4: the surface whose height is shown
uniform vec3 u_cursor_rgb; // the brush ring's colour (it tells the target layer)
uniform float u_iter_scale;
#ifndef ST_GODOT
layout(location = 0) out vec4 o;
#endif

#ifdef ST_SMOOTH
// the map's texels, which the shading normals' differences read (level 0 of
// the smooth model's pyramid holds footprint bounds)
vec4 level0_texel(ivec2 p) { return leaf_texel(p); }
#else
vec4 level0_texel(ivec2 p) { return fetch(0, p); }
#endif

// The normal of a wall hit at q: the box's own faces first (rays enter the
// volume there), else the face of the nearest grid line (texel edges, or
// quarter edges for the smooth model: `cells` lines per texel).
vec3 wall_normal(vec3 q, vec3 d, float cells)
{
    vec2 e = min(q.xy, vec2(u_map) - q.xy);
    if (e.x < 2e-3 || e.y < 2e-3)
        return e.x < e.y ? vec3(-sign(d.x), 0.0, 0.0) : vec3(0.0, -sign(d.y), 0.0);
    vec2 f = q.xy * cells - floor(q.xy * cells + 0.5);
    return abs(f.x) < abs(f.y) ? vec3(-sign(d.x), 0.0, 0.0) : vec3(0.0, -sign(d.y), 0.0);
}

#ifdef ST_SMOOTH
// The unit normal of surface s of the map's texel t at p, facing up on a
// top and down on a bottom (normals.glsl's, with its z).
vec3 tap_normal(ivec2 p, vec4 t, int s)
{
    vec2 n = texel_normal(p, t, s, u_map, u_depth);
    float z = sqrt(max(0.0, 1.0 - dot(n, n)));
    return vec3(n, s % 2 == 0 ? z : -z);
}

// The shading of a hit on the smooth model: the normal of the surface hit
// (on a patch, the blend of its taps' normals; flat on a column's top or
// bottom; a wall where the solid jumps), in world space (heights scaled by
// u_depth), and the block it belongs to.
vec3 smooth_normal(vec3 q, vec3 d, out int block, out int surf)
{
    vec2 p = clamp(q.xy + d.xy * 1e-4, vec2(0.0), vec2(u_map) - 1e-4);
    ivec2 tex = ivec2(floor(p));
    int qx = p.x - float(tex.x) >= 0.5 ? 1 : 0, qy = p.y - float(tex.y) >= 0.5 ? 1 : 0;
    ivec2 c0 = tex + ivec2(qx - 1, qy - 1);
    vec4 t00 = leaf_texel(c0), t10 = leaf_texel(c0 + ivec2(1, 0));
    vec4 t01 = leaf_texel(c0 + ivec2(0, 1)), t11 = leaf_texel(c0 + ivec2(1, 1));
    vec4 own = leaf_texel(tex);
    int nb = blocks_of(t00);
    bool same_count = blocks_of(t10) == nb && blocks_of(t01) == nb && blocks_of(t11) == nb;
    vec4 pa = t00, pb = t10 - t00, pc = t01 - t00, pe = (t11 - t01) - (t10 - t00);
    float u = p.x - (float(c0.x) + 0.5), v = p.y - (float(c0.y) + 0.5);
    vec4 val = same_count ? pa + pb * u + pc * v + pe * u * v : own;
    int nsurf = same_count ? 2 * nb : blocks_of(own) * 2;
    surf = -1;
    float best = 3e-4;
    for (int i = 0; i < 4; i++)
        if (i < nsurf && abs(q.z - val[i]) < best) {
            best = abs(q.z - val[i]);
            surf = i;
        }
    block = surf >= 0 ? surf / 2 : ((val.x > val.y && q.z >= val.y - 1e-4) || nsurf < 4 ? 0 : 1);
    if (surf < 0) // a wall where the solid jumps
        return wall_normal(q, d, 2.0);
    if (!same_count)
        return vec3(0.0, 0.0, surf % 2 == 0 ? 1.0 : -1.0);
    // the shading normal: the bilinear blend of the four taps' own normals
    // (central differences of the same surface, as the exported normal maps
    // have them), so the patches' creases do not show; the hit stays the
    // patch's. A tap off the map is the texel at the border, as leaf_texel.
    ivec2 lo = ivec2(0), hi = u_map - 1;
    vec3 n00 = tap_normal(clamp(c0, lo, hi), t00, surf), n10 = tap_normal(clamp(c0 + ivec2(1, 0), lo, hi), t10, surf);
    vec3 n01 = tap_normal(clamp(c0 + ivec2(0, 1), lo, hi), t01, surf), n11 = tap_normal(clamp(c0 + ivec2(1, 1), lo, hi), t11, surf);
    return normalize(mix(mix(n00, n10, u), mix(n01, n11, u), v));
}
#endif

// Entry and exit of a world-space ray into the box.
vec2 box(vec3 ro, vec3 rd, vec3 lo, vec3 hi)
{
    vec3 inv = 1.0 / rd;
    vec3 a = (lo - ro) * inv, b = (hi - ro) * inv;
    vec3 mn = min(a, b), mx = max(a, b);
    return vec2(max(max(mn.x, mn.y), mn.z), min(min(mx.x, mx.y), mx.z));
}

// search() for a ray of the pixel: `capped` turns true when it stopped at
// the iteration cap, and `fetches` counts the texels all of them read.
float trace_any(vec3 p, vec3 d, float tmax, out int iters, inout bool capped, inout int fetches)
{
    bool c;
    float t = search(p, d, tmax, iters, c, fetches);
    capped = capped || c;
    return t;
}

vec3 sky(vec3 rd)
{
    return mix(vec3(0.80, 0.85, 0.90), vec3(0.32, 0.47, 0.72), clamp(rd.z * 1.5 + 0.3, 0.0, 1.0));
}

vec3 heat(float x)
{
    x = clamp(x, 0.0, 1.0);
    return clamp(vec3(1.5 * x - 0.2, 1.2 - abs(2.0 * x - 0.9) * 1.4, 1.0 - 2.0 * x), 0.0, 1.0);
}

// The pixel: `col` (linear) for the views of colour, else the cost of the
// pixel's rays (their iterations, texels read, and whether one was capped);
// `what` is 1 for solid, 2 for the floor, 0 for none.
vec4 finish(vec3 col, int what, int iters, int shadow_iters, int fetches, bool capped)
{
    if (u_view == 5)
        return vec4(float(iters), float(shadow_iters), float(fetches), float(what + (capped ? 4 : 0)));
    if (u_view == 1) // iterations of all the pixel's rays, hits and misses alike
        col = heat(float(iters + shadow_iters) / u_iter_scale);
    // gamma 2.2: render --samples averages after undoing it (cmd_render.c)
    return vec4(pow(col, vec3(1.0 / 2.2)), what == 1 ? 1.0 : (what == 2 ? 0.5 : 0.0));
}

// Shades the ray from `cam` along the unit `rd` (map space), through a
// pixel foot.x + foot.y * distance texels high (the floor's grid fades with
// its footprint):
// the pixel, where the ray ended (`hit`, in map space, heights scaled by
// u_depth), and the surface's unit normal there (map space) and albedo
// (linear), for an engine's own lights. Returns what the ray met: 1 solid,
// 2 the floor, 0 nothing (it left the volume, or never entered it).
int shade(vec3 cam, vec3 rd, vec2 foot, out vec4 pixel, out vec3 hit, out vec3 normal,
          out vec3 surface_albedo)
{
    vec3 hi = vec3(float(u_map.x), float(u_map.y), u_depth);
    vec2 tb = box(cam, rd, vec3(0.0), hi);
    vec3 bg = sky(rd);
    hit = cam;
    normal = vec3(0.0, 0.0, 1.0);
    surface_albedo = bg;
    if (tb.y < max(tb.x, 0.0)) {
        pixel = finish(bg, 0, 0, 0, 0, false);
        return 0;
    }
    vec3 pw = cam + rd * max(tb.x, 0.0);
    vec3 p = vec3(pw.xy, pw.z / u_depth);
    vec3 d = vec3(rd.xy, rd.z / u_depth);
    p += d * (1e-4 / max(length(d.xy), 1e-3)); // step inside the box
    p = vec3(clamp(p.xy, vec2(0.0), vec2(u_map) - 1e-3), clamp(p.z, 0.0, 1.0));
    int iters, shadow_iters = 0, fetches = 0;
    bool capped = false;
    float t = trace_any(p, d, INF, iters, capped, fetches);
    // The floor: a descending ray that meets nothing reaches h = 0, inside
    // the map or out of a side of the volume.
    bool on_floor = false;
    if (t < 0.0 && d.z < 0.0) {
        float tf = p.z / -d.z;
        vec2 f = p.xy + tf * d.xy;
        if (all(greaterThanEqual(f, vec2(0.0))) && all(lessThanEqual(f, vec2(u_map)))) {
            t = tf;
            on_floor = true;
        }
    }
    if (t < 0.0) {
        pixel = finish(bg * 0.93, 0, iters, 0, fetches, capped); // out through a side
        return 0;
    }
    vec3 q = p + t * d;
    ivec2 c = clamp(ivec2(floor(q.xy + d.xy * 1e-3)), ivec2(0), u_map - 1);
    vec3 N;
    int s = -1, block;
    vec4 n;
    if (on_floor) {
        q.z = 0.0;
        N = vec3(0.0, 0.0, 1.0);
        n = vec4(0.0);
        block = -1;
    } else {
#ifdef ST_SMOOTH
    n = leaf_texel(c);
    N = smooth_normal(q, d, block, s);
#else
    n = fetch(0, c);
    // which surface: a top or bottom at the hit height, else a side wall
    float best = 2e-4;
    for (int i = 0; i < 4; i++) {
        bool present = i < 2 ? n.x > n.y : n.z > n.w;
        if (present && abs(q.z - n[i]) < best) {
            best = abs(q.z - n[i]);
            s = i;
        }
    }
    block = (n.x > n.y && q.z >= n.y - 1e-4) ? 0 : 1;
    if (s >= 0) {
        vec2 nxy = texel_normal(c, n, s, u_map, u_depth);
        float nx = nxy.x, ny = nxy.y;
        float nz = sqrt(max(0.0, 1.0 - nx * nx - ny * ny));
        N = vec3(nx, ny, (s == 0 || s == 2) ? nz : -nz);
        block = s / 2;
    } else {
        N = wall_normal(q, d, 1.0);
        // Display refinement: the column model turns a slope into steps. A
        // hit just under a block's top (a riser of a texel or two) takes the
        // top's smooth normal; a tall wall keeps the wall's.
        int top = block == 0 ? 0 : 2;
        float below = ((block == 0 ? n.x : n.z) - q.z) * u_depth;
        vec2 tn = texel_normal(c, n, top, u_map, u_depth);
        float tnx = tn.x, tny = tn.y;
        vec3 Nt = vec3(tnx, tny, sqrt(max(0.0, 1.0 - tnx * tnx - tny * tny)));
        N = normalize(mix(Nt, N, clamp((below - 1.0) / 2.0, 0.0, 1.0)));
    }
#endif
    }
    vec3 albedo = block == 0 ? vec3(0.78, 0.64, 0.47) : vec3(0.50, 0.66, 0.40);
    if (n.z <= n.w && block == 0)
        albedo = vec3(0.62, 0.60, 0.52); // one-block texels
    if (s == 1 || s == 3)
        albedo *= 0.75;
    if (s < 0)
        albedo *= 0.85;
    if (on_floor) { // slate ground with a faint texel grid
        // that fades as a pixel covers more of a texel, before the lines
        // could alias: a pixel's footprint on the floor, stretched by the
        // grazing angle, in texels (full at a tenth of a texel, gone at half)
        float reach = foot.x + length(vec3(q.xy, 0.0) - cam) * foot.y;
        float footprint = reach / max(abs(rd.z), 1e-3);
        float fade = clamp((0.5 - footprint) / 0.4, 0.0, 1.0);
        vec2 g = abs(fract(q.xy) - 0.5);
        float line = max(g.x, g.y) > 0.47 ? 1.0 - 0.08 * fade : 1.0;
        albedo = vec3(0.34, 0.37, 0.42) * line;
    }
    hit = vec3(q.xy, q.z * u_depth);
    normal = N;
    surface_albedo = albedo;
    float diffuse = max(dot(N, u_light), 0.0);
    if (u_shadows != 0 && diffuse > 0.0) {
        vec3 lt = vec3(u_light.xy, u_light.z / u_depth);
        if (on_floor)
            q.z = 0.5 / u_depth; // half a texel up: the floor's own texels are empty
#ifdef ST_SMOOTH
        // start just off the surface, along its normal
        else
            q = q + vec3(N.xy, N.z / u_depth) * 0.02;
        q = vec3(clamp(q.xy, vec2(0.0), vec2(u_map) - 1e-3), clamp(q.z, 0.0, 1.0));
#else
        // start a little above the surface: the column model's steps would
        // otherwise shadow the texel next to every riser
        else
            q.z = min(q.z + 1.5 / u_depth, 1.0);
#endif
        // where the light ray from q enters the volume: the top, or a side
        float sx = lt.x > 0.0 ? (float(u_map.x) - q.x) / lt.x : (lt.x < 0.0 ? -q.x / lt.x : INF);
        float sy = lt.y > 0.0 ? (float(u_map.y) - q.y) / lt.y : (lt.y < 0.0 ? -q.y / lt.y : INF);
        float sz = lt.z > 0.0 ? (1.0 - q.z) / lt.z : INF;
        float se = min(min(sx, sy), sz) * (1.0 - 1e-5);
        if (se > 1e-3 && lt.z > 0.0) {
            vec3 e = q + lt * se;
            /* what lies before q, and only that */
            float ts = trace_any(e, -lt, se * (1.0 - 2e-3) - 2e-3, shadow_iters, capped, fetches);
            if (ts >= 0.0)
                diffuse = 0.0;
        }
    }
    vec3 col = albedo * (0.28 + 0.72 * diffuse) + 0.06 * sky(N);
    if (u_view == 3 && !on_floor)
        col = (n.z > n.w ? vec3(0.95, 0.55, 0.15) : vec3(0.25, 0.45, 0.9)) * (0.35 + 0.65 * diffuse);
    if (u_view == 4 && !on_floor) { // the height of one surface, where the column has it
        bool has = u_layer < 2 ? n.x > n.y : n.z > n.w;
        col = has ? heat(n[u_layer]) * (0.45 + 0.55 * diffuse) : vec3(0.18) * (0.5 + 0.5 * diffuse);
    }
    if (u_view == 2) {
        vec4 inv = u_inv_shift < 0 ? vec4(0.0) : texelFetch(u_inv, c >> u_inv_shift, 0);
        float g = 0.3 + 0.6 * diffuse;
        col = inv.z > inv.y ? vec3(0.95, 0.15, 0.1) * (0.5 + 0.5 * diffuse) : vec3(g);
    }
    if (u_cursor.w > 0.0) { // the brush: a ring on the surface, a light tint inside
        float dist = length(q.xy - u_cursor.xy);
        float ring = max(1.0, u_cursor.w * 0.05);
        if (abs(dist - u_cursor.w) < ring)
            col = mix(col, u_cursor_rgb, 0.85);
        else if (dist < u_cursor.w)
            col = mix(col, vec3(1.0, 0.95, 0.6), 0.15);
    }
    pixel = finish(col, on_floor ? 2 : 1, iters, shadow_iters, fetches, capped);
    return on_floor ? 2 : 1;
}

#ifdef ST_MESH
// The material's fragment: the ray of the eye through the mesh's point `at`
// (map space), from where it enters the box (`at` itself on the box's faces
// toward the eye; the eye when it is inside). `eye` is the eye in map space
// (w = 1), or the way toward it (w = 0: an orthographic projection); `mv`
// takes map space to view space and `proj` view space to clip space, for a
// viewport `res_y` pixels high. Returns what shade() returns, or 0 where the
// hit is clipped (nearer than the near plane or past the far one, as GL
// clips a mesh), with the pixel, the hit (map space), its depth (0..1 from
// the near plane to the far one) and its normal and albedo.
int material(vec3 at, vec4 eye, mat4 mv, mat4 proj, float res_y, out vec4 pixel, out vec3 hit,
             out float depth, out vec3 normal, out vec3 albedo)
{
    vec3 cam, rd;
    // a pixel's height in view space: at unit distance (perspective), or
    // everywhere (orthographic; in map space, over its scale in view space)
    float pix = 2.0 / (proj[1][1] * res_y);
    vec2 foot = vec2(0.0, pix);
    if (eye.w != 0.0) {
        cam = eye.xyz / eye.w;
        rd = normalize(at - cam);
    } else { // orthographic: parallel rays, from before the box wherever `at` is
        rd = -normalize(eye.xyz);
        vec3 box_centre = 0.5 * vec3(vec2(u_map), u_depth);
        cam = at - rd * (dot(at - box_centre, rd) + length(vec3(vec2(u_map), u_depth)));
        foot = vec2(pix / length(mv[0].xyz), 0.0);
    }
    int what = shade(cam, rd, foot, pixel, hit, normal, albedo);
    // the hit in view space, as its offset from the eye where there is one
    // (the eye is view space's origin): no large translations cancel, so
    // the depth is as exact near the eye as far from it
    vec4 view = mv * (eye.w != 0.0 ? vec4(hit - cam, 0.0) : vec4(hit, 1.0));
    vec4 clip = proj * (eye.w != 0.0 ? vec4(view.xyz, 1.0) : view);
    float ndc = clip.z / clip.w;
    depth = 0.5 * ndc + 0.5;
    return abs(ndc) > 1.0 ? 0 : what;
}

#ifndef ST_GODOT
// The GL material: its depth written for the depth test, and a discard
// where the ray meets nothing.
void main()
{
    float depth;
    vec3 hit, normal, albedo;
    int what = material(v_map, v_eye, u_view_matrix * u_model, u_projection, u_res.y, o, hit,
                        depth, normal, albedo);
    if (what == 0 || (what == 2 && u_floor == 0))
        discard;
    gl_FragDepth = gl_DepthRange.near + gl_DepthRange.diff * depth;
}
#endif
#else
// The full-screen pass: the ray of strata's own camera through the pixel.
void main()
{
    vec2 uv = (gl_FragCoord.xy - u_origin) / u_res * 2.0 - 1.0;
    vec3 rd = normalize(u_fwd + uv.x * u_tan * (u_res.x / u_res.y) * u_right + uv.y * u_tan * u_up);
    vec3 hit, normal, albedo;
    shade(u_cam, rd, vec2(0.0, 2.0 * u_tan / u_res.y), o, hit, normal, albedo);
}
#endif
