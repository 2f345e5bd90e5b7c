#define _POSIX_C_SOURCE 200809L
#include "brush.h"

#include <ctype.h>
#include <float.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io.h"
#include "parse.h"
#include "alloc.h"
#include "result.h"
#include "stb_perlin.h"

static const char *const kind_names[ST_BRUSH_KIND_COUNT] = {
    "raise", "lower", "smooth", "flatten", "set", "noise", "add", "carve"};
static const char *const falloff_names[4] = {"smooth", "linear", "constant", "gaussian"};

const char *st_brush_kind_name(st_brush_kind k)
{
    return k < ST_BRUSH_KIND_COUNT ? kind_names[k] : "?";
}

bool st_brush_is_volume(st_brush_kind k) { return k == ST_BRUSH_ADD || k == ST_BRUSH_CARVE; }

void st_brush_defaults(st_brush *b, st_brush_kind kind)
{
    memset(b, 0, sizeof *b);
    snprintf(b->name, sizeof b->name, "%s", st_brush_kind_name(kind));
    b->kind = kind;
    b->radius = 16.0f;
    b->strength = st_brush_is_volume(kind) || kind == ST_BRUSH_SET ? 1.0f : 0.1f;
    b->height = 0.5f;
    b->spacing = 0.25f;
    b->falloff = ST_FALLOFF_SMOOTH;
    b->shape = ST_SHAPE_SPHERE;
    b->layer = ST_LAYER_AUTO;
}

void st_brush_free(st_brush *b)
{
    if (!b)
        return;
    free(b->tip.px);
    b->tip.px = NULL;
    b->tip.w = b->tip.h = 0;
}

int st_brush_copy(st_brush *dst, const st_brush *src)
{
    *dst = *src;
    dst->tip.px = NULL;
    if (src->tip.px) {
        size_t n = (size_t)src->tip.w * (size_t)src->tip.h;
        dst->tip.px = st_malloc(n * sizeof(float));
        if (!dst->tip.px)
            return st_fail(ST_ERR_NOMEM, "out of memory for a brush tip");
        memcpy(dst->tip.px, src->tip.px, n * sizeof(float));
    }
    return ST_OK;
}

/* ---- preset files ---- */

static char *trim(char *s)
{
    while (isspace((unsigned char)*s))
        s++;
    char *e = s + strlen(s);
    while (e > s && isspace((unsigned char)e[-1]))
        *--e = '\0';
    return s;
}

static int load_tip(const char *dir, const char *file, const char *where, st_tip *tip)
{
    char path[4096];
    if (file[0] == '/' || !dir)
        snprintf(path, sizeof path, "%s", file);
    else
        snprintf(path, sizeof path, "%s/%s", dir, file);
    st_image img;
    int rc = st_stb_read(path, &img);
    if (rc) {
        char why[300];
        snprintf(why, sizeof why, "%s", st_error_detail());
        return st_fail(ST_ERR_FORMAT, "%s: tip: %s", where, why);
    }
    size_t n = (size_t)img.w * (size_t)img.h;
    tip->px = st_malloc(n * sizeof(float));
    if (!tip->px) {
        st_image_free(&img);
        return st_fail(ST_ERR_NOMEM, "%s: out of memory for the tip", where);
    }
    for (size_t i = 0; i < n; i++)
        tip->px[i] = img.px[i * (size_t)img.nch]; /* gray: the first channel */
    tip->w = img.w;
    tip->h = img.h;
    st_image_free(&img);
    return ST_OK;
}

int st_brush_parse(const char *text, const char *name, const char *dir, st_brush *out)
{
    st_brush b;
    st_brush_defaults(&b, ST_BRUSH_RAISE);
    bool have_kind = false;
    char tipfile[1024] = "";
    int tipline = 0;
    /* the kind sets the defaults, so read it first, then the rest */
    for (int pass = 0; pass < 2; pass++) {
        const char *p = text;
        int line = 0;
        while (*p) {
            line++;
            const char *nl = strchr(p, '\n');
            size_t len = nl ? (size_t)(nl - p) : strlen(p);
            char buf[1100];
            char where[160];
            snprintf(where, sizeof where, "%s:%d", name, line);
            if (len >= sizeof buf - 1)
                return st_fail(ST_ERR_FORMAT, "%s: line too long", where);
            memcpy(buf, p, len);
            buf[len] = '\0';
            p = nl ? nl + 1 : p + len;
            char *s = trim(buf);
            if (!*s || *s == '#')
                continue;
            char *eq = strchr(s, '=');
            if (!eq)
                return st_fail(ST_ERR_FORMAT, "%s: expected 'key = value', got '%s'", where, s);
            *eq = '\0';
            char *key = trim(s), *val = trim(eq + 1);
            bool is_kind = !strcmp(key, "kind");
            if (pass == 0) {
                if (is_kind) {
                    int k = -1;
                    for (int i = 0; i < ST_BRUSH_KIND_COUNT; i++)
                        if (!strcmp(val, kind_names[i]))
                            k = i;
                    if (k < 0)
                        return st_fail(ST_ERR_FORMAT,
                                       "%s: unknown kind '%s' (expected raise, lower, smooth, "
                                       "flatten, set, noise, add or carve)",
                                       where, val);
                    st_brush_defaults(&b, (st_brush_kind)k);
                    have_kind = true;
                }
                continue;
            }
            bool ok = true;
            const char *range = ""; /* what the key takes, for the error */
            if (is_kind) {
            } else if (!strcmp(key, "radius")) {
                range = " (texels, over 0 and at most " ST_BRUSH_MAX_RADIUS_TEXT ")";
                ok = st_parse_float_in(val, 0.0f, ST_BRUSH_MAX_RADIUS, true, &b.radius);
            } else if (!strcmp(key, "strength")) {
                range = " (0..1)";
                ok = st_parse_float_in(val, 0.0f, 1.0f, false, &b.strength);
            } else if (!strcmp(key, "height")) {
                range = " (0..1)";
                ok = st_parse_float_in(val, 0.0f, 1.0f, false, &b.height);
            } else if (!strcmp(key, "spacing")) {
                range = " (a share of the radius, over 0 and at most 100)";
                ok = st_parse_float_in(val, 0.0f, 100.0f, true, &b.spacing);
            } else if (!strcmp(key, "falloff")) {
                range = " (smooth, linear, constant or gaussian)";
                ok = false;
                for (int i = 0; i < 4; i++)
                    if (!strcmp(val, falloff_names[i])) {
                        b.falloff = (st_falloff)i;
                        ok = true;
                    }
            } else if (!strcmp(key, "shape")) {
                range = " (sphere or box)";
                ok = !strcmp(val, "sphere") || !strcmp(val, "box");
                b.shape = !strcmp(val, "box") ? ST_SHAPE_BOX : ST_SHAPE_SPHERE;
            } else if (!strcmp(key, "layer")) {
                range = " (auto or 0..3)";
                ok = !strcmp(val, "auto") || (val[0] >= '0' && val[0] <= '3' && !val[1]);
                b.layer = !strcmp(val, "auto") ? ST_LAYER_AUTO : val[0] - '0';
            } else if (!strcmp(key, "tip")) {
                snprintf(tipfile, sizeof tipfile, "%s", val);
                tipline = line;
            } else {
                return st_fail(ST_ERR_FORMAT, "%s: unknown key '%s'", where, key);
            }
            if (!ok)
                return st_fail(ST_ERR_FORMAT, "%s: bad value '%s' for %s%s", where, val, key,
                               range);
        }
        if (pass == 0 && !have_kind)
            return st_fail(ST_ERR_FORMAT, "%s: missing 'kind = ...'", name);
    }
    snprintf(b.name, sizeof b.name, "%s", name);
    char *dot = strrchr(b.name, '.');
    if (dot && !strcmp(dot, ".brush"))
        *dot = '\0';
    if (tipfile[0]) {
        char where[160];
        snprintf(where, sizeof where, "%s:%d", name, tipline);
        int rc = load_tip(dir, tipfile, where, &b.tip);
        if (rc)
            return rc;
    }
    *out = b;
    return ST_OK;
}

int st_brush_load(const char *path, st_brush *out)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return st_fail(ST_ERR_NOFILE, "cannot read preset '%s': %s", path, strerror(errno));
    char *text = st_malloc(65537);
    size_t n = text ? fread(text, 1, 65536, f) : 0;
    bool too_big = text && fgetc(f) != EOF;
    fclose(f);
    if (!text)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    if (too_big || memchr(text, '\0', n)) {
        free(text);
        return st_fail(ST_ERR_FORMAT, "preset '%s' is not a small text file", path);
    }
    text[n] = '\0';
    const char *slash = strrchr(path, '/');
    char dir[4096];
    if (slash)
        snprintf(dir, sizeof dir, "%.*s", (int)(slash - path), path);
    else
        snprintf(dir, sizeof dir, ".");
    int rc = st_brush_parse(text, slash ? slash + 1 : path, dir, out);
    free(text);
    return rc;
}

/* ---- dabs ---- */

static float falloff(st_falloff f, float u)
{
    if (u >= 1.0f)
        return 0.0f;
    switch (f) {
    case ST_FALLOFF_LINEAR: return 1.0f - u;
    case ST_FALLOFF_CONSTANT: return 1.0f;
    case ST_FALLOFF_GAUSSIAN: return expf(-u * u / (2.0f * 0.4f * 0.4f));
    default: return 1.0f - u * u * (3.0f - 2.0f * u);
    }
}

static float tip_at(const st_tip *t, float dx, float dy, float r)
{
    if (!t->px)
        return 1.0f;
    float u = (dx / r + 1.0f) * 0.5f, v = (dy / r + 1.0f) * 0.5f;
    if (u < 0.0f || v < 0.0f || u >= 1.0f || v >= 1.0f)
        return 0.0f;
    int x = (int)(u * (float)t->w), y = (int)(v * (float)t->h);
    return t->px[(size_t)y * (size_t)t->w + (size_t)x];
}

float st_brush_weight(const st_brush *b, float dx, float dy)
{
    float u = sqrtf(dx * dx + dy * dy) / b->radius;
    float w = falloff(b->falloff, u);
    return w > 0.0f ? w * tip_at(&b->tip, dx, dy, b->radius) : 0.0f;
}

/* The vertical half-extent of a volume brush at offset (dx, dy), in height
 * units; negative outside the shape. */
static float volume_extent(const st_brush *b, float dx, float dy, float depth)
{
    float r = b->radius, e;
    if (b->shape == ST_SHAPE_BOX) {
        if (fabsf(dx) >= r || fabsf(dy) >= r)
            return -1.0f;
        e = r;
    } else {
        float d2 = dx * dx + dy * dy;
        if (d2 >= r * r)
            return -1.0f;
        e = sqrtf(r * r - d2);
    }
    return e / depth * b->strength * tip_at(&b->tip, dx, dy, r);
}

static float clamp01(float v) { return v < FLT_MIN ? 0.0f : (v > 1.0f ? 1.0f : v); }

/* Average of the matching surface over the 3x3 neighbourhood in `snap`, a copy
 * of the texels of rect `sr`. */
static float neighbourhood_mean(const float *snap, st_rect sr, int x, int y, int s, float v)
{
    bool top = (s == ST_R || s == ST_B);
    float sum = 0.0f;
    int n = 0;
    for (int j = -1; j <= 1; j++)
        for (int i = -1; i <= 1; i++) {
            int qx = x + i, qy = y + j;
            if (qx < sr.x0 || qy < sr.y0 || qx >= sr.x1 || qy >= sr.y1)
                continue;
            const float *q = snap + ((size_t)(qy - sr.y0) * (size_t)(sr.x1 - sr.x0) + (qx - sr.x0)) * 4;
            float m;
            if (st_texel_match_surface(q, top, v, &m)) {
                sum += m;
                n++;
            }
        }
    return n ? sum / (float)n : v;
}

/* What one dab needs to decide a texel's new value. A volume brush's dab
 * sweeps its shape from (ax, ay) to (cx, cy). */
typedef struct dab {
    const st_brush *b;
    int layer;
    float ax, ay, cx, cy, depth, noise_freq, noise_z;
    const float *snap; /* the texels of sr before the dab (smoothing) */
    st_rect sr;
} dab;

/* The dab's new value of texel (x, y), t on entry: whether the dab touches
 * it at all, and the number of gaps its cover closed in *closed. */
static bool dab_texel(const dab *d, int x, int y, float t[4], int *closed)
{
    const st_brush *b = d->b;
    float dx = (float)x + 0.5f - d->cx, dy = (float)y + 0.5f - d->cy;
    st_interval iv[4];
    int n = st_texel_blocks(t, iv);
    if (st_brush_is_volume(b->kind)) {
        st_sweep_offset(b, d->ax, d->ay, d->cx, d->cy, (float)x + 0.5f, (float)y + 0.5f, &dx, &dy);
        float e = volume_extent(b, dx, dy, d->depth);
        if (e <= 0.0f)
            return false;
        float lo = clamp01(b->height - e), hi = clamp01(b->height + e);
        if (b->kind == ST_BRUSH_ADD) {
            iv[n++] = (st_interval){lo, hi};
        } else {
            int k = 0;
            st_interval cut[4];
            for (int i = 0; i < n; i++) {
                if (iv[i].hi <= lo || iv[i].lo >= hi) {
                    cut[k++] = iv[i];
                    continue;
                }
                if (iv[i].lo < lo)
                    cut[k++] = (st_interval){iv[i].lo, lo};
                if (iv[i].hi > hi)
                    cut[k++] = (st_interval){hi, iv[i].hi};
            }
            memcpy(iv, cut, sizeof cut);
            n = k;
        }
    } else {
        float w = st_brush_weight(b, dx, dy);
        if (w <= 0.0f)
            return false;
        int layer = d->layer;
        if (!st_surface_present(t, layer)) {
            /* an empty texel's top is the floor: a brush that can
             * raise it grows a block from 0 */
            if (layer != 0 || n != 0 || b->kind == ST_BRUSH_LOWER)
                return false;
            iv[n++] = (st_interval){0.0f, 0.0f};
        }
        float v = t[layer], nv = v, a = b->strength * w;
        switch (b->kind) {
        case ST_BRUSH_RAISE: nv = v + a; break;
        case ST_BRUSH_LOWER: nv = v - a; break;
        case ST_BRUSH_FLATTEN: nv = v + a * (b->height - v); break;
        case ST_BRUSH_SET: nv = v + fminf(1.0f, w) * (b->height - v); break;
        case ST_BRUSH_NOISE:
            nv = v + a * stb_perlin_noise3((float)x * d->noise_freq, (float)y * d->noise_freq,
                                           d->noise_z, 0, 0, 0);
            break;
        case ST_BRUSH_SMOOTH: nv = v + a * (neighbourhood_mean(d->snap, d->sr, x, y, layer, v) - v); break;
        default: break;
        }
        nv = clamp01(nv);
        /* surface s is an end of block s/2: tops are the his */
        st_interval *blk = &iv[layer / 2];
        if (layer % 2 == 0)
            blk->hi = nv;
        else
            blk->lo = nv;
    }
    *closed = st_cover_intervals(iv, n, t);
    return true;
}

void st_sweep_offset(const st_brush *b, float ax, float ay, float cx, float cy, float px, float py,
                     float *dx, float *dy)
{
    float ux = cx - ax, uy = cy - ay, len2 = ux * ux + uy * uy, t = 1.0f;
    if (len2 > 0.0f && b->shape == ST_SHAPE_BOX) {
        /* the square slid along the segment: where on it the point is
         * inside the square on both axes (the middle of that span), else
         * the nearer end */
        float lo = 0.0f, hi = 1.0f, r = b->radius;
        float o[2] = {px - ax, py - ay}, u[2] = {ux, uy};
        for (int k = 0; k < 2; k++) {
            if (u[k] == 0.0f) {
                if (fabsf(o[k]) >= r)
                    lo = 1.0f, hi = 0.0f;
                continue;
            }
            float t0 = (o[k] - r) / u[k], t1 = (o[k] + r) / u[k];
            lo = fmaxf(lo, fminf(t0, t1));
            hi = fminf(hi, fmaxf(t0, t1));
        }
        t = lo <= hi                                          ? 0.5f * (lo + hi)
            : ((px - ax) * ux + (py - ay) * uy) / len2 > 0.5f ? 1.0f
                                                              : 0.0f;
    } else if (len2 > 0.0f) { /* the nearest point of the segment */
        t = ((px - ax) * ux + (py - ay) * uy) / len2;
        t = t < 0.0f ? 0.0f : t > 1.0f ? 1.0f : t;
    }
    *dx = px - (ax + t * ux);
    *dy = py - (ay + t * uy);
}

int st_brush_dab(st_map *m, const st_brush *b, int layer, float cx, float cy, unsigned seed,
                 int (*before)(void *user, st_rect r, int ch), void *user, st_dab_result *out)
{
    return st_brush_sweep(m, b, layer, cx, cy, cx, cy, seed, before, user, out);
}

int st_brush_sweep(st_map *m, const st_brush *b, int layer, float ax, float ay, float cx, float cy,
                   unsigned seed, int (*before)(void *user, st_rect r, int ch), void *user,
                   st_dab_result *out)
{
    memset(out, 0, sizeof *out);
    float r = b->radius;
    if (!st_brush_is_volume(b->kind))
        ax = cx, ay = cy; /* a surface brush's dab is where it is */
    st_rect rect = st_rect_clip((st_rect){(int)floorf(fminf(ax, cx) - r),
                                          (int)floorf(fminf(ay, cy) - r),
                                          (int)ceilf(fmaxf(ax, cx) + r) + 1,
                                          (int)ceilf(fmaxf(ay, cy) + r) + 1},
                                m->w, m->h);
    if (st_rect_empty(rect))
        return ST_OK;
    dab d = {.b = b,
             .layer = layer,
             .ax = ax,
             .ay = ay,
             .cx = cx,
             .cy = cy,
             .depth = m->depth,
             .noise_freq = 1.0f / fmaxf(2.0f, r * 0.35f),
             .noise_z = (float)(seed % 4096u) * 0.618f,
             .sr = st_rect_grow(rect, 1, m->w, m->h)};
    /* smoothing reads the texels as they were before the dab */
    float *snap = NULL;
    if (b->kind == ST_BRUSH_SMOOTH) {
        size_t rw = (size_t)(d.sr.x1 - d.sr.x0);
        snap = st_malloc(rw * (size_t)(d.sr.y1 - d.sr.y0) * 4 * sizeof(float));
        if (!snap)
            return st_fail(ST_ERR_NOMEM, "out of memory for a smoothing dab");
        for (int y = d.sr.y0; y < d.sr.y1; y++)
            for (int x = d.sr.x0; x < d.sr.x1; x++)
                st_map_get(m, x, y, snap + ((size_t)(y - d.sr.y0) * rw + (size_t)(x - d.sr.x0)) * 4);
        d.snap = snap;
    }
    /* a map in fewer than four channels: the channels the dab's texels
     * need, found before any of them changes. A surface brush moves one end
     * of a block it finds (or grows [0, h] from the floor with layer 0), so
     * only a bottom it lifts (layer 1) can need more than the map stores;
     * a volume brush can add a block anywhere. */
    int ch = m->ch, closed;
    bool may_widen = st_brush_is_volume(b->kind) || (layer == 1 && m->ch == 1);
    for (int y = rect.y0; y < rect.y1 && ch < 4 && may_widen; y++)
        for (int x = rect.x0; x < rect.x1 && ch < 4; x++) {
            float t[4];
            st_map_get(m, x, y, t);
            if (dab_texel(&d, x, y, t, &closed) && st_texel_channels(t) > ch)
                ch = st_texel_channels(t);
        }
    int rc = before ? before(user, rect, ch) : ST_OK;
    if (!rc)
        rc = st_map_fit(m, ch);
    if (rc) {
        free(snap);
        return rc;
    }
    out->rect = rect;
    for (int y = rect.y0; y < rect.y1; y++)
        for (int x = rect.x0; x < rect.x1; x++) {
            float t[4], old[4];
            st_map_get(m, x, y, t);
            memcpy(old, t, sizeof old);
            if (!dab_texel(&d, x, y, t, &closed))
                continue;
            st_map_put(m, x, y, t);
            out->gaps_closed += closed > 0;
            out->changed += memcmp(old, t, sizeof old) != 0;
        }
    free(snap);
    return ST_OK;
}
