#include "trace.h"

#include <assert.h>
#include <math.h>
#include <string.h>

#include "leaf.h"
#include "result.h"

const char *const st_method_names[ST_METHOD_COUNT + 1] = {
    "maxmin", "maxmin-paper", "maxmin-naive", "relief", "exact", NULL};

const char *st_method_name(st_method m) { return m < ST_METHOD_COUNT ? st_method_names[m] : "?"; }

int st_method_parse(const char *name, st_method *out)
{
    for (int i = 0; i < ST_METHOD_COUNT; i++)
        if (!strcmp(name, st_method_names[i])) {
            *out = (st_method)i;
            return ST_OK;
        }
    return st_fail(ST_ERR_ARG,
                   "unknown method '%s' (expected maxmin, maxmin-paper, maxmin-naive, relief "
                   "or exact)",
                   name);
}

int st_method_reduce(st_method m)
{
    switch (m) {
    case ST_METHOD_MAXMIN: return ST_REDUCE_GAP;
    case ST_METHOD_MAXMIN_PAPER:
    case ST_METHOD_MAXMIN_NAIVE: return ST_REDUCE_PAPER;
    default: return -1;
    }
}

int st_trace_linear(const st_trace_opts *o)
{
    return o->linear > 0 ? o->linear : ST_RELIEF_DEFAULT_LINEAR;
}

int st_trace_binary(const st_trace_opts *o)
{
    return o->binary > 0 ? o->binary : o->binary < 0 ? 0 : ST_RELIEF_DEFAULT_BINARY;
}

/* ---- shared float helpers (mirrored by the shaders) ---- */

/* Ray parameter where the ray leaves cell n of size s along one axis. */
static inline float axis_exit(float o, float d, int n, float s)
{
    if (d > 0.0f)
        return ((float)(n + 1) * s - o) / d;
    if (d < 0.0f)
        return ((float)n * s - o) / d;
    return INFINITY;
}

static inline float map_exit(float o, float d, int size)
{
    if (d > 0.0f)
        return ((float)size - o) / d;
    if (d < 0.0f)
        return (0.0f - o) / d;
    return INFINITY;
}

/* The child (along one axis) of cell n that holds the ray at parameter t.
 * The comparison uses the same expression as axis_exit, so a ray that has just
 * crossed a face is always placed on the far side of it: no ray can step back
 * into a cell it left, which is what rules out endless loops. */
static inline int child_of(float o, float d, float t, int n, float child_size)
{
    int lo = 2 * n, hi = 2 * n + 1;
    float mid = (float)hi * child_size;
    if (d == 0.0f)
        return o >= mid ? hi : lo;
    float tm = (mid - o) / d;
    if (d > 0.0f)
        return t >= tm ? hi : lo;
    return t >= tm ? lo : hi;
}

/* Ray parameter where the ray, from height h0, reaches height v (dz != 0). */
static inline float t_at_height(float h0, float v, float dz) { return (h0 - v) / -dz; }

/* Ray parameter where the ray leaves the volume through its floor or its
 * top; a level ray never does. */
static inline float vertical_exit(float h0, float dz)
{
    if (dz < 0.0f)
        return h0 / -dz;
    if (dz > 0.0f)
        return (1.0f - h0) / dz;
    return INFINITY;
}

/* maxmin: the earliest t >= now at which the ray, at height h now, is inside
 * the interval [lo, hi]: now, or where it comes down to hi, or up to lo. */
static inline float enter_interval(float lo, float hi, float h0, float h, float t, float dz)
{
    if (h > hi)
        return dz < 0.0f ? t_at_height(h0, hi, dz) : INFINITY;
    if (h >= lo)
        return t;
    return dz > 0.0f ? t_at_height(h0, lo, dz) : INFINITY;
}

/* maxmin: the earliest t >= now at which the ray is inside a block. */
static inline float interval_candidate(const float n[4], float h0, float h, float t, float dz)
{
    float c = INFINITY;
    if (n[ST_R] > n[ST_G])
        c = enter_interval(n[ST_G], n[ST_R], h0, h, t, dz);
    if (n[ST_B] > n[ST_A]) {
        float c2 = enter_interval(n[ST_A], n[ST_B], h0, h, t, dz);
        c = c2 < c ? c2 : c;
    }
    return c;
}

/* paper: inside or outside from the signs of the four differences. Counting
 * the heights above the ray (tops inclusive, bottoms exclusive) gives an odd
 * number inside a block of an ordered texel. An empty block, stored (0,0),
 * counts for nothing: above the floor neither of its heights is above the
 * ray anyway, and a ray on the floor (h = 0, where rays that rise may start)
 * must not count its top. */
static inline bool parity_inside(const float n[4], float h)
{
    bool b1 = n[ST_R] > n[ST_G], b2 = n[ST_B] > n[ST_A];
    int c = (b1 && n[ST_R] >= h) + (b1 && n[ST_G] > h) + (b2 && n[ST_B] >= h) +
            (b2 && n[ST_A] > h);
    return (c & 1) != 0;
}

/* paper: parameter of the nearest height strictly ahead of the ray: below
 * it when it descends (heights of 0 are the floor, where the ray ends
 * anyway), above it when it rises; a level ray meets none. */
static inline float nearest_ahead(const float n[4], float h0, float h, float dz)
{
    if (dz < 0.0f) {
        float best = 0.0f;
        for (int i = 0; i < 4; i++)
            if (n[i] < h && n[i] > best)
                best = n[i];
        return best > 0.0f ? t_at_height(h0, best, dz) : INFINITY;
    }
    if (dz > 0.0f) {
        float best = INFINITY;
        for (int i = 0; i < 4; i++)
            if (n[i] > h && n[i] < best)
                best = n[i];
        return best < INFINITY ? t_at_height(h0, best, dz) : INFINITY;
    }
    return INFINITY;
}

/* ---- the smooth leaf (mirrored by search.glsl) ---- */

/* The leaf test of texel (i, j) for the part [ta, tb] of the ray o + t d
 * (h = h0 + t dz): the ray against the patches of the quarters it crosses,
 * in order (at most three: the texel's mid lines cut the part at c1 <= c2).
 * Returns the t of the first point inside, or -1. */
static float smooth_leaf(const st_map *m, int i, int j, const float o[3], const float d[3],
                         float h0, float ta, float tb, int *surf)
{
    float mx = (float)i + 0.5f, my = (float)j + 0.5f, cx = INFINITY, cy = INFINITY;
    if (d[0] != 0.0f) {
        float t = (mx - o[0]) / d[0];
        if (t > ta && t < tb)
            cx = t;
    }
    if (d[1] != 0.0f) {
        float t = (my - o[1]) / d[1];
        if (t > ta && t < tb)
            cy = t;
    }
    float c1 = fminf(cx, cy), c2 = fmaxf(cx, cy), p0 = ta;
    for (int k = 0; k < 3; k++) {
        float p1 = k == 0 ? fminf(c1, tb) : k == 1 ? fminf(c2, tb) : tb;
        float tm = 0.5f * (p0 + p1);
        int qx = o[0] + tm * d[0] >= mx, qy = o[1] + tm * d[1] >= my;
        st_patch q;
        st_smooth_patch(m, i, j, qx, qy, &q);
        float u0 = o[0] + p0 * d[0] - q.ox, v0 = o[1] + p0 * d[1] - q.oy;
        float s = st_leaf_first(&q, u0, v0, h0 + p0 * d[2], d[0], d[1], d[2], p1 - p0, surf);
        if (s >= 0.0f)
            return p0 + s;
        if (p1 >= tb)
            break;
        p0 = p1;
    }
    return -1.0f;
}

/* Policarpo under the smooth model: the four channels filtered as GL_LINEAR
 * filters them (the same taps and weights), then the interval test. */
static bool relief_inside(const st_map *m, st_surface surface, float x, float y, float h)
{
    int cx = (int)x, cy = (int)y;
    if (cx >= m->w) cx = m->w - 1;
    if (cy >= m->h) cy = m->h - 1;
    if (surface == ST_SURFACE_COLUMNS) {
        float t[4];
        st_map_get(m, cx, cy, t);
        return st_texel_inside(t, h);
    }
    st_patch q;
    st_smooth_patch(m, cx, cy, x - (float)cx >= 0.5f, y - (float)cy >= 0.5f, &q);
    float u = x - q.ox, v = y - q.oy, f[4];
    for (int c = 0; c < 4; c++)
        f[c] = q.a[c] + q.b[c] * u + q.c[c] * v + q.e[c] * u * v;
    return st_texel_inside(f, h);
}

static void set_hit(st_hit *out, const float o[3], const float d[3], float t)
{
    out->hit = true;
    out->t = t;
    out->x = o[0] + t * d[0];
    out->y = o[1] + t * d[1];
    out->h = o[2] + t * d[2];
}

/* Cells are half-open (a texel's column, or the smooth model's quarter of
 * a texel, holds its lower faces): a ray that starts on the lower face of
 * its cell and heads out through it is in that cell at its start only, and
 * the walk, which follows the ray into the cell it enters, never tests it.
 * Such a start is tested first (inside_at_start), in one iteration of its
 * own. */
static inline bool starts_leaving(float ox, float oy, float dx, float dy, bool smooth)
{
    const float per = smooth ? 2.0f : 1.0f;
    return (dx < 0.0f && per * ox == floorf(per * ox)) ||
           (dy < 0.0f && per * oy == floorf(per * oy));
}

/* Whether the ray's start is in the solid of its own cell: the texel's
 * column, or the patch of the quarter it lies in. */
static bool inside_at_start(const st_map *m, bool smooth, const float o[3], const float d[3])
{
    int cx = (int)floorf(o[0]), cy = (int)floorf(o[1]);
    if (!smooth) {
        float t[4];
        st_map_get(m, cx, cy, t);
        return st_texel_inside(t, o[2]);
    }
    st_patch q;
    int surf;
    st_smooth_patch(m, cx, cy, o[0] - (float)cx >= 0.5f, o[1] - (float)cy >= 0.5f, &q);
    return st_leaf_first(&q, o[0] - q.ox, o[1] - q.oy, o[2], d[0], d[1], d[2], 0.0f, &surf) >=
           0.0f;
}

static void trace_pyramid(const st_map *m, const st_pyramid *p, st_method method, int cap,
                          const float o[3], const float d[3], st_hit *out)
{
    const bool smooth = p->surface == ST_SURFACE_SMOOTH;
    const float ox = o[0], oy = o[1], h0 = o[2], dx = d[0], dy = d[1], dz = d[2];
    const int W = p->lv[0].w, H = p->lv[0].h;
    const float tvert = vertical_exit(h0, dz);
    const float tend = fminf(tvert, fminf(map_exit(ox, dx, W), map_exit(oy, dy, H)));
    const int sx = dx > 0.0f ? 1 : -1, sy = dy > 0.0f ? 1 : -1;
    const int top = p->levels - 1;
    int k = top, nx = 0, ny = 0, it = 0;
    float t = 0.0f;
    if (method == ST_METHOD_MAXMIN) {
        /* Start at the smallest level whose node is as wide as the ray's whole
         * path over the map: the nodes above it can only say that the path is
         * empty, which two or three nodes of this level say as well, and the
         * descent from the root costs an iteration per level. (The paper's
         * methods start at the root, as the paper does.) */
        float reach2 = tend * tend * (dx * dx + dy * dy);
        int k0 = 0;
        while (k0 < top && (float)(1 << k0) * (float)(1 << k0) < reach2)
            k0++;
        k = k0;
        nx = (int)floorf(ox) >> k0;
        ny = (int)floorf(oy) >> k0;
    }
    if (starts_leaving(ox, oy, dx, dy, smooth)) {
        /* in the start's own cell at the start only: tested first */
        it++;
        out->fetches += smooth ? 4 : 1;
        if (inside_at_start(m, smooth, o, d)) {
            set_hit(out, o, d, 0.0f);
            out->iters = it;
            return;
        }
    }

    while (it < cap) {
        it++;
        out->fetches++;
        const st_level *L = &p->lv[k];
        float n[4];
        st_pyramid_get(p, m, k, nx, ny, n); /* level 0 of the smooth model: computed */
        const float s = (float)(1 << k);
        const float tx = axis_exit(ox, dx, nx, s), ty = axis_exit(oy, dy, ny, s);
        const float tcell = fminf(tx, ty);
        const float tlim = fminf(tcell, tend);
        const float h = h0 + t * dz;
        float tc;
        if (method == ST_METHOD_MAXMIN) {
            tc = interval_candidate(n, h0, h, t, dz);
        } else if (parity_inside(n, h)) {
            tc = t;
        } else if (method == ST_METHOD_MAXMIN_PAPER && n[ST_B] > n[ST_G]) {
            tc = t; /* inverted: refuse to advance, look closer */
        } else {
            tc = nearest_ahead(n, h0, h, dz);
        }
        if (tc <= tlim && (k > 0 || !smooth)) {
            t = tc > t ? tc : t;
            if (k == 0) {
                set_hit(out, o, d, t);
                out->iters = it;
                return;
            }
            const float cs = (float)(1 << (k - 1));
            nx = child_of(ox, dx, t, nx, cs);
            ny = child_of(oy, dy, t, ny, cs);
            k--;
            if (nx >= p->lv[k].w) nx = p->lv[k].w - 1;
            if (ny >= p->lv[k].h) ny = p->lv[k].h - 1;
            continue;
        }
        if (tc <= tlim) {
            /* a leaf of the smooth search: the bound allows solid here, and
             * the ray is tested against the texel's quarters themselves */
            int surf;
            out->fetches += 9;
            float th = smooth_leaf(m, nx, ny, o, d, h0, tc > t ? tc : t, tlim, &surf);
            if (th >= 0.0f) {
                set_hit(out, o, d, th);
                out->iters = it;
                return;
            }
        }
        if (tcell >= tend)
            break; /* floor or map edge before the next cell */
        t = tcell;
        if (tx <= ty) nx += sx;
        if (ty <= tx) ny += sy;
        if (nx < 0 || ny < 0 || nx >= L->w || ny >= L->h)
            break;
        if (k < top) {
            k++;
            nx >>= 1;
            ny >>= 1;
        }
    }
    out->iters = it;
    out->capped = it >= cap;
}

/* Policarpo's search: N samples over the ray's path from its start to where
 * it leaves through the floor or the top (for a level ray, through a side),
 * then K binary steps between the last sample outside and the first inside. */
static void trace_relief(const st_map *m, st_surface surface, int n_lin, int n_bin,
                         const float o[3], const float d[3], st_hit *out)
{
    const int per_sample = surface == ST_SURFACE_SMOOTH ? 4 : 1; /* texels a sample reads */
    float span = vertical_exit(o[2], d[2]);
    if (d[2] == 0.0f)
        span = fminf(map_exit(o[0], d[0], m->w), map_exit(o[1], d[1], m->h));
    const float dt = span / (float)n_lin;
    float tprev = 0.0f, tin = -1.0f;
    int it = 0;
    for (int i = 1; i <= n_lin; i++) {
        float ti = (float)i * dt;
        float x = o[0] + ti * d[0], y = o[1] + ti * d[1], h = o[2] + ti * d[2];
        if (!(x >= 0.0f && x < (float)m->w && y >= 0.0f && y < (float)m->h))
            break;
        it++;
        out->fetches += per_sample;
        if (relief_inside(m, surface, x, y, h)) {
            tin = ti;
            break;
        }
        tprev = ti;
    }
    out->iters = it;
    if (tin < 0.0f)
        return;
    float lo = tprev, hi = tin;
    for (int i = 0; i < n_bin; i++) {
        float mid = 0.5f * (lo + hi);
        float x = o[0] + mid * d[0], y = o[1] + mid * d[1], h = o[2] + mid * d[2];
        it++;
        out->fetches += per_sample;
        if (relief_inside(m, surface, x, y, h))
            hi = mid;
        else
            lo = mid;
    }
    set_hit(out, o, d, hi);
    out->iters = it;
}

/* The exact walks, in double precision, from a point at any height in [0,1]
 * in any direction: every cell the ray crosses (a texel's column, or a
 * quarter of a texel under the smooth model), each tested exactly. The ray
 * ends at h = 0, at h = 1 when it climbs, or at the map's edge. They are the
 * reference for the trace (from h = 1, descending) and the editor's picking.
 *
 * A cell test gets the ray (o, d), the cell, and the part [t, tlim] of the
 * ray inside it; it returns the first time in that part where the ray is in
 * solid, or -1. */
typedef double (*cell_test)(const st_map *m, int cx, int cy, const double o[3],
                            const double d[3], double t, double tlim);

/* A column: its blocks as closed intervals. */
static double column_test(const st_map *m, int cx, int cy, const double o[3], const double d[3],
                          double t, double tlim)
{
    float n[4];
    st_map_get(m, cx, cy, n);
    double h = o[2] + t * d[2], tc = INFINITY;
    st_interval b[2];
    int nb = st_texel_blocks(n, b);
    for (int i = 0; i < nb; i++) {
        if (h >= b[i].lo && h <= b[i].hi)
            tc = fmin(tc, t);
        else if (h > b[i].hi && d[2] < 0)
            tc = fmin(tc, (o[2] - b[i].hi) / -d[2]);
        else if (h < b[i].lo && d[2] > 0)
            tc = fmin(tc, (b[i].lo - o[2]) / d[2]);
    }
    return tc <= tlim ? fmax(t, tc) : -1.0;
}

/* A quarter of the smooth model: one fixed patch, solved as quadratics. */
static double quarter_test(const st_map *m, int qx, int qy, const double o[3], const double d[3],
                           double t, double tlim)
{
    st_patch_d q;
    st_smooth_patch_d(m, qx >> 1, qy >> 1, qx & 1, qy & 1, &q);
    int surf;
    double s = st_leaf_first_d(&q, o[0] + t * d[0] - q.ox, o[1] + t * d[1] - q.oy, o[2] + t * d[2],
                               d[0], d[1], d[2], tlim - t, &surf);
    return s >= 0.0 ? t + s : -1.0;
}

/* Walks the cells of `surface` (1 per texel side, or 2 for the quarters)
 * with its test. A cap of 2 (W + H) + 16 cells only guards: a ray crosses at
 * most per * (W + H) + 1. */
static void walk_exact(const st_map *m, st_surface surface, const float of[3], const float df[3],
                       st_hit *out)
{
    const int per = surface == ST_SURFACE_SMOOTH ? 2 : 1, cap = 2 * (m->w + m->h) + 16;
    const int fetches = surface == ST_SURFACE_SMOOTH ? 4 : 1;
    const cell_test test = surface == ST_SURFACE_SMOOTH ? quarter_test : column_test;
    const double o[3] = {of[0], of[1], of[2]}, d[3] = {df[0], df[1], df[2]};
    const double size = 1.0 / per; /* a cell's side, in texels (exact) */
    double tmx = d[0] > 0 ? (m->w - o[0]) / d[0] : d[0] < 0 ? -o[0] / d[0] : INFINITY;
    double tmy = d[1] > 0 ? (m->h - o[1]) / d[1] : d[1] < 0 ? -o[1] / d[1] : INFINITY;
    double tmz = d[2] < 0 ? o[2] / -d[2] : d[2] > 0 ? (1.0 - o[2]) / d[2] : INFINITY;
    const double tend = fmin(tmz, fmin(tmx, tmy));
    int cx = (int)floor(per * o[0]), cy = (int)floor(per * o[1]), it = 0;
    if (cx > per * m->w - 1) cx = per * m->w - 1;
    if (cy > per * m->h - 1) cy = per * m->h - 1;
    double t = 0.0;
    while (it < cap) {
        it++;
        out->fetches += fetches;
        double tx = d[0] > 0 ? (size * (cx + 1) - o[0]) / d[0]
                    : d[0] < 0 ? (size * cx - o[0]) / d[0] : INFINITY;
        double ty = d[1] > 0 ? (size * (cy + 1) - o[1]) / d[1]
                    : d[1] < 0 ? (size * cy - o[1]) / d[1] : INFINITY;
        double tcell = fmin(tx, ty), tlim = fmin(tcell, tend);
        double th = test(m, cx, cy, o, d, t, tlim);
        if (th >= 0.0) {
            out->hit = true;
            out->t = (float)th;
            out->x = (float)(o[0] + th * d[0]);
            out->y = (float)(o[1] + th * d[1]);
            out->h = (float)(o[2] + th * d[2]);
            out->iters = it;
            return;
        }
        if (tcell >= tend)
            break;
        t = tcell;
        if (tx <= ty) cx += d[0] > 0 ? 1 : -1;
        if (ty <= tx) cy += d[1] > 0 ? 1 : -1;
        if (cx < 0 || cy < 0 || cx >= per * m->w || cy >= per * m->h)
            break;
    }
    out->iters = it;
    out->capped = it >= cap;
}

void st_trace_pick(const st_map *m, st_surface surface, const float of[3], const float df[3],
                   st_hit *out)
{
    memset(out, 0, sizeof *out);
    out->x = out->y = out->h = -1.0f;
    if (!(of[0] >= 0 && of[0] < m->w && of[1] >= 0 && of[1] < m->h && of[2] >= 0 && of[2] <= 1))
        return;
    walk_exact(m, surface, of, df, out);
    if (!out->hit && df[2] < 0.0f) {
        double t = (double)of[2] / -(double)df[2];
        double x = (double)of[0] + t * df[0], y = (double)of[1] + t * df[1];
        if (x >= 0.0 && y >= 0.0 && x < (double)m->w && y < (double)m->h) {
            out->hit = out->floor = true;
            out->x = (float)x;
            out->y = (float)y;
            out->h = 0.0f;
            out->t = (float)t;
        }
    }
    if (!out->hit)
        out->x = out->y = out->h = -1.0f;
}

void st_trace_ray(const st_map *map, const st_pyramid *pyr, const st_trace_opts *opts,
                  const float org[3], const float dir[3], st_hit *out)
{
    assert(dir[0] != 0.0f || dir[1] != 0.0f || dir[2] != 0.0f);
    memset(out, 0, sizeof *out);
    out->x = out->y = out->h = -1.0f;
    if (!(org[0] >= 0.0f && org[0] < (float)map->w && org[1] >= 0.0f && org[1] < (float)map->h &&
          org[2] >= 0.0f && org[2] <= 1.0f))
        return;
    int cap = opts->max_iter > 0 ? opts->max_iter : ST_TRACE_DEFAULT_CAP;
    switch (opts->method) {
    case ST_METHOD_EXACT:
        walk_exact(map, opts->surface, org, dir, out); /* its own cap only guards */
        break;
    case ST_METHOD_RELIEF:
        trace_relief(map, opts->surface, st_trace_linear(opts), st_trace_binary(opts), org, dir,
                     out);
        break;
    default:
        assert(pyr && (int)pyr->reduce == st_method_reduce(opts->method) &&
               pyr->surface == opts->surface);
        trace_pyramid(map, pyr, opts->method, cap, org, dir, out);
        break;
    }
    if (!out->hit)
        out->x = out->y = out->h = -1.0f;
}

void st_grid_origin(int w, int h, int gw, int gh, int i, int j, float start, float out[3])
{
    out[0] = ((float)i + 0.5f) * (float)w / (float)gw;
    out[1] = ((float)j + 0.5f) * (float)h / (float)gh;
    out[2] = start;
}

void st_trace_grid(const st_map *map, const st_pyramid *pyr, const st_trace_opts *opts,
                   const float dir[3], float start, int gw, int gh, float *hits, st_hit *each,
                   st_trace_stats *stats)
{
    st_trace_stats s = {0};
    for (int j = 0; j < gh; j++)
        for (int i = 0; i < gw; i++) {
            float o[3];
            st_hit r;
            st_grid_origin(map->w, map->h, gw, gh, i, j, start, o);
            st_trace_ray(map, pyr, opts, o, dir, &r);
            size_t idx = (size_t)j * (size_t)gw + (size_t)i;
            if (hits) {
                float *px = hits + idx * 4;
                px[0] = r.x;
                px[1] = r.y;
                px[2] = r.h;
                px[3] = (float)r.iters;
            }
            if (each)
                each[idx] = r;
            s.rays++;
            s.hits += r.hit;
            s.capped += r.capped;
            s.iters_sum += r.iters;
            s.fetches_sum += r.fetches;
            if (r.iters > s.iters_max)
                s.iters_max = r.iters;
        }
    if (stats)
        *stats = s;
}

bool st_hit_agree(const st_hit *a, const st_hit *ref)
{
    if (a->hit != ref->hit)
        return false;
    if (!a->hit)
        return true;
    return fabsf(a->x - ref->x) <= 1e-3f && fabsf(a->y - ref->y) <= 1e-3f &&
           fabsf(a->h - ref->h) <= 1e-4f;
}
