#include "pyramid.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "alloc.h"
#include "progress.h"
#include "result.h"

int st_pyramid_level_count(int w, int h)
{
    int n = 1;
    while (w > 1 || h > 1) {
        w = (w + 1) / 2;
        h = (h + 1) / 2;
        n++;
    }
    return n;
}

void st_reduce_texel(st_reduce reduce, const float *const child[4], int n, float out[4])
{
    if (reduce == ST_REDUCE_PAPER) {
        float r = child[0][ST_R], g = child[0][ST_G], b = child[0][ST_B], a = child[0][ST_A];
        for (int i = 1; i < n; i++) {
            const float *c = child[i];
            r = c[ST_R] > r ? c[ST_R] : r;
            g = c[ST_G] < g ? c[ST_G] : g;
            b = c[ST_B] > b ? c[ST_B] : b;
            a = c[ST_A] < a ? c[ST_A] : a;
        }
        out[ST_R] = r;
        out[ST_G] = g;
        out[ST_B] = b;
        out[ST_A] = a;
        return;
    }
    st_interval iv[8];
    int m = 0;
    for (int i = 0; i < n; i++)
        m += st_texel_blocks(child[i], iv + m);
    st_cover_intervals(iv, m, out);
}

/* Texel (x, y) of level `src`: with a map m, src is the smooth model's
 * level 0, the footprint bounds, computed from m; else stored. */
static void source_texel(const st_map *m, const st_level *src, int x, int y, float out[4])
{
    if (m)
        st_smooth_bound(m, x, y, out);
    else
        st_level_get(src, x, y, out);
}

/* The map whose bounds level k of p is (NULL: level k is stored). */
static const st_map *bounds_of(const st_pyramid *p, int k, const st_map *m)
{
    return k == 0 && p->surface == ST_SURFACE_SMOOTH ? m : NULL;
}

/* Reduces rect r of dst from src (the bounds of bounds_map when given). */
static bool reduce_rect(st_reduce reduce, const st_map *bounds_map, const st_level *src,
                        st_level *dst, st_rect r)
{
    bool changed = false;
    for (int y = r.y0; y < r.y1; y++) {
        for (int x = r.x0; x < r.x1; x++) {
            float c[4][4], was[4], v[4];
            const float *child[4] = {c[0], c[1], c[2], c[3]};
            int n = 0;
            for (int j = 0; j < 2; j++)
                for (int i = 0; i < 2; i++) {
                    int cx = 2 * x + i, cy = 2 * y + j;
                    if (cx < src->w && cy < src->h)
                        source_texel(bounds_map, src, cx, cy, c[n++]);
                }
            st_reduce_texel(reduce, child, n, v);
            st_level_get(dst, x, y, was);
            changed |= memcmp(v, was, sizeof v) != 0;
            st_level_put(dst, x, y, v);
        }
    }
    return changed;
}

size_t st_pyramid_reduce_rect(st_pyramid *p, const st_map *m, int k, st_rect r, bool *changed)
{
    r = st_rect_clip(r, p->lv[k].w, p->lv[k].h);
    if (st_rect_empty(r))
        return 0;
    if (reduce_rect(p->reduce, bounds_of(p, k - 1, m), &p->lv[k - 1], &p->lv[k], r))
        *changed = true;
    return (size_t)(r.x1 - r.x0) * (size_t)(r.y1 - r.y0);
}

size_t st_pyramid_bytes_for(int w, int h, int map_ch)
{
    size_t bytes = 0;
    for (int k = 1, n = st_pyramid_level_count(w, h); k < n; k++) {
        w = (w + 1) / 2;
        h = (h + 1) / 2;
        bytes += (size_t)w * (size_t)h * (size_t)st_pyramid_channels_for(map_ch) * sizeof(float);
    }
    return bytes;
}

int st_pyramid_alloc_for(const st_map *m, st_surface surface, st_reduce reduce,
                         st_pyramid **out)
{
    *out = NULL;
    st_pyramid *p = st_calloc(1, sizeof *p);
    if (!p)
        return st_fail(ST_ERR_NOMEM, "out of memory for a pyramid");
    p->reduce = reduce;
    p->surface = surface;
    p->levels = st_pyramid_level_count(m->w, m->h);
    int ch = st_pyramid_channels_for(m->ch);
    /* the smooth model's bounds are computed where they are read */
    p->lv[0] = surface == ST_SURFACE_SMOOTH ? (st_level){m->w, m->h, ch, NULL}
                                            : (st_level){m->w, m->h, m->ch, m->px};
    for (int k = 1; k < p->levels; k++) {
        int w = (p->lv[k - 1].w + 1) / 2, h = (p->lv[k - 1].h + 1) / 2;
        p->lv[k] = (st_level){w, h, ch, st_malloc((size_t)w * (size_t)h * (size_t)ch * sizeof(float))};
        if (!p->lv[k].px) {
            st_pyramid_destroy(&p);
            return st_fail(ST_ERR_NOMEM, "out of memory for pyramid level %d (%dx%d)", k, w, h);
        }
    }
    *out = p;
    return ST_OK;
}

void st_pyramid_build(st_pyramid *p, const st_map *m)
{
    st_progress_begin("building the %s pyramid", p->reduce == ST_REDUCE_GAP ? "gap" : "paper");
    for (int k = 1; k < p->levels; k++) {
        reduce_rect(p->reduce, bounds_of(p, k - 1, m), &p->lv[k - 1], &p->lv[k],
                    (st_rect){0, 0, p->lv[k].w, p->lv[k].h});
        st_progress_step(1.0 - 1.0 / (double)(1 << (2 * k))); /* level k ends 1 - 4^-k of it */
    }
    st_progress_end(1);
}

int st_pyramid_create_for(const st_map *m, st_surface surface, st_reduce reduce,
                          st_pyramid **out)
{
    int rc = st_pyramid_alloc_for(m, surface, reduce, out);
    if (!rc)
        st_pyramid_build(*out, m);
    return rc;
}

int st_pyramid_create(const st_map *m, st_reduce reduce, st_pyramid **out)
{
    return st_pyramid_create_for(m, ST_SURFACE_COLUMNS, reduce, out);
}

int st_pyramid_widen(st_pyramid *p, int map_ch)
{
    int ch = st_pyramid_channels_for(map_ch);
    if (p->surface == ST_SURFACE_SMOOTH && p->lv[0].ch < ch)
        p->lv[0].ch = ch; /* the bounds, computed, come in as many */
    for (int k = 1; k < p->levels; k++) {
        st_level *l = &p->lv[k];
        if (l->ch >= ch)
            continue;
        size_t n = (size_t)l->w * (size_t)l->h;
        float *px = st_realloc(l->px, n * (size_t)ch * sizeof(float));
        if (!px)
            return st_fail(ST_ERR_NOMEM, "out of memory for pyramid level %d in %d channels", k,
                           ch);
        st_texels_convert(px, n, l->ch, ch);
        l->px = px;
        l->ch = ch;
    }
    return ST_OK;
}

void st_pyramid_narrow(st_pyramid *p, int map_ch)
{
    int ch = st_pyramid_channels_for(map_ch);
    if (p->surface == ST_SURFACE_SMOOTH && p->lv[0].ch > ch)
        p->lv[0].ch = ch;
    for (int k = 1; k < p->levels; k++) {
        st_level *l = &p->lv[k];
        if (l->ch <= ch)
            continue;
        size_t n = (size_t)l->w * (size_t)l->h;
        st_texels_convert(l->px, n, l->ch, ch);
        float *px = realloc(l->px, n * (size_t)ch * sizeof(float));
        if (px)
            l->px = px; /* a failed shrink keeps the larger block */
        l->ch = ch;
    }
}

void st_pyramid_repoint(st_pyramid *p, const st_map *m)
{
    if (p->surface == ST_SURFACE_COLUMNS) {
        p->lv[0].px = m->px;
        p->lv[0].ch = m->ch;
    }
}

void st_pyramid_destroy(st_pyramid **p)
{
    if (!p || !*p)
        return;
    for (int k = 1; k < ST_MAX_LEVELS; k++)
        free((*p)->lv[k].px);
    free(*p);
    *p = NULL;
}

st_rect st_rect_parent(st_rect r)
{
    return (st_rect){r.x0 / 2, r.y0 / 2, (r.x1 + 1) / 2, (r.y1 + 1) / 2};
}

/* Of n texels of ch channels, those with B > G (none without B). */
static size_t texels_inverted(const float *px, int ch, size_t n)
{
    size_t count = 0;
    for (size_t i = 0; ch == 4 && i < n; i++)
        count += px[i * 4 + ST_B] > px[i * 4 + ST_G];
    return count;
}

size_t st_pyramid_inversions(const st_pyramid *p, int k)
{
    if (k == 0 && p->surface == ST_SURFACE_SMOOTH)
        return 0; /* the footprint bounds: canonical texels, never inverted */
    return texels_inverted(p->lv[k].px, p->lv[k].ch, (size_t)p->lv[k].w * (size_t)p->lv[k].h);
}

/* The rows in flight: lv[k] (k >= 1) is a buffer of level k's two rows of
 * the pair being filled, row y of the level at row y % 2. */
typedef struct row_stream {
    st_reduce reduce;
    int levels, h[ST_MAX_LEVELS];
    st_level lv[ST_MAX_LEVELS];
    size_t *counts;
} row_stream;

/* Row y of level k, at `row`, has come: counted, then reduced into level
 * k + 1 once it has its pair (or is the last row, alone). `row` - y % 2 rows
 * is where the pair starts. */
static void push_row(row_stream *s, int k, float *row, int y)
{
    int w = s->lv[k].w, ch = s->lv[k].ch;
    s->counts[k] += texels_inverted(row, ch, (size_t)w);
    if (k + 1 >= s->levels || (y % 2 == 0 && y + 1 < s->h[k]))
        return;
    const st_level pair = {w, y % 2 + 1, ch, row - (size_t)(y % 2) * (size_t)w * (size_t)ch};
    st_level *up = &s->lv[k + 1];
    st_level dst = {up->w, 1, up->ch, up->px + (size_t)(y / 2 % 2) * (size_t)up->w * (size_t)up->ch};
    reduce_rect(s->reduce, NULL, &pair, &dst, (st_rect){0, 0, up->w, 1});
    push_row(s, k + 1, dst.px, y / 2);
}

int st_pyramid_count_inversions(const st_map *m, st_reduce reduce, size_t counts[ST_MAX_LEVELS])
{
    row_stream s = {.reduce = reduce, .levels = st_pyramid_level_count(m->w, m->h),
                    .counts = counts};
    int rc = ST_OK;
    for (int k = 0; k < s.levels; k++) {
        s.lv[k].w = k ? (s.lv[k - 1].w + 1) / 2 : m->w;
        s.h[k] = k ? (s.h[k - 1] + 1) / 2 : m->h;
        s.lv[k].h = 2;
        s.lv[k].ch = k ? st_pyramid_channels_for(m->ch) : m->ch;
        counts[k] = 0;
        if (k > 0 && !(s.lv[k].px = st_malloc((size_t)s.lv[k].w * 2 * (size_t)s.lv[k].ch *
                                               sizeof(float))))
            rc = st_fail(ST_ERR_NOMEM, "out of memory for the rows of level %d", k);
    }
    if (!rc) {
        st_progress_begin("counting the inversions of the %s pyramid", st_reduce_name(reduce));
        for (int y = 0; y < m->h; y++) {
            push_row(&s, 0, m->px + (size_t)y * (size_t)m->w * (size_t)m->ch, y);
            if (y % 256 == 255)
                st_progress_step((double)(y + 1) / m->h);
        }
        st_progress_end(1);
    }
    for (int k = 1; k < s.levels; k++)
        free(s.lv[k].px);
    return rc;
}

const char *const st_reduce_names[] = {"gap", "paper", NULL};

const char *st_reduce_name(st_reduce r) { return r == ST_REDUCE_PAPER ? "paper" : "gap"; }

int st_reduce_parse(const char *name, st_reduce *out)
{
    if (!strcmp(name, "gap"))
        *out = ST_REDUCE_GAP;
    else if (!strcmp(name, "paper"))
        *out = ST_REDUCE_PAPER;
    else
        return st_fail(ST_ERR_ARG, "unknown reduction '%s' (expected gap or paper)", name);
    return ST_OK;
}

int st_level_compare(const char *what, int k, int w, int h, const float *got, int got_ch,
                     const float *ref, int ref_ch)
{
    size_t n = (size_t)w * (size_t)h;
    for (size_t i = 0; i < n; i++) {
        float a[4], b[4];
        st_texels_get(got, got_ch, i, a);
        st_texels_get(ref, ref_ch, i, b);
        if (memcmp(a, b, sizeof a))
            return st_fail(ST_ERR_VALUE,
                           "%s level %d texel (%zu,%zu) is (%g,%g,%g,%g), the full CPU rebuild has "
                           "(%g,%g,%g,%g)",
                           what, k, i % (size_t)w, i / (size_t)w, a[0], a[1], a[2], a[3], b[0],
                           b[1], b[2], b[3]);
    }
    return ST_OK;
}

int st_pyramid_compare(const st_pyramid *p, const st_pyramid *ref)
{
    char what[64];
    snprintf(what, sizeof what, "the incremental %s %s pyramid's", st_surface_name(p->surface),
             st_reduce_name(p->reduce));
    for (int k = 1; k < p->levels; k++) {
        int rc = st_level_compare(what, k, p->lv[k].w, p->lv[k].h, p->lv[k].px, p->lv[k].ch,
                                  ref->lv[k].px, ref->lv[k].ch);
        if (rc)
            return rc;
    }
    return ST_OK;
}

void st_level_rects_free(st_level_rects out[ST_MAX_LEVELS])
{
    for (int k = 0; k < ST_MAX_LEVELS; k++) {
        free(out[k].r);
        out[k] = (st_level_rects){0, 0, NULL};
    }
}

void st_pyramid_update_levels(st_pyramid *p, const st_map *m,
                              const st_level_rects rects[ST_MAX_LEVELS], st_rebuild_info *info)
{
    info->texels_reduced = 0;
    info->levels_changed = 0;
    /* level 0 is the map, or bounds computed from it: level 1 is the first
     * that can keep its bits */
    for (int k = 1; k < p->levels; k++) {
        bool changed = false;
        for (int i = 0; i < rects[k].n; i++)
            info->texels_reduced += st_pyramid_reduce_rect(p, m, k, rects[k].r[i], &changed);
        if (!changed)
            break;
        info->levels_changed = k;
    }
}

int st_pyramid_check(const st_pyramid *p, const st_map *m)
{
    st_pyramid *full = NULL;
    int rc = st_pyramid_create_for(m, p->surface, p->reduce, &full);
    if (!rc)
        rc = st_pyramid_compare(p, full);
    st_pyramid_destroy(&full);
    return rc;
}
