#include "map.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "alloc.h"
#include "result.h"

int st_map_bytes(int w, int h, int ch, size_t *bytes)
{
    if (w < 1 || h < 1 || w > ST_MAX_DIM || h > ST_MAX_DIM)
        return st_fail(ST_ERR_LIMIT, "map size %dx%d is outside 1x1 .. %dx%d", w, h,
                       ST_MAX_DIM, ST_MAX_DIM);
    /* ST_MAX_DIM^2 * 16 fits in 64 bits; the check keeps that true if the
     * limit is ever raised */
    size_t n = (size_t)w * (size_t)h;
    if (n > SIZE_MAX / (4 * sizeof(float)))
        return st_fail(ST_ERR_LIMIT, "map size %dx%d overflows memory sizes", w, h);
    *bytes = n * (size_t)ch * sizeof(float);
    return ST_OK;
}

float st_map_default_depth(int w, int h) { return (float)(w > h ? w : h) / 8.0f; }

int st_map_create(int w, int h, st_map **out) { return st_map_create_ch(w, h, 4, out); }

int st_map_create_ch(int w, int h, int ch, st_map **out)
{
    *out = NULL;
    size_t bytes;
    int rc = st_map_bytes(w, h, ch, &bytes);
    if (rc)
        return rc;
    float *px = st_calloc(1, bytes);
    if (!px) {
        char what[64];
        snprintf(what, sizeof what, "%s %dx%d map", st_a(w), w, h);
        return st_memory_fail(bytes, what);
    }
    rc = st_map_adopt(w, h, ch, px, out);
    if (rc)
        free(px);
    return rc;
}

int st_map_adopt(int w, int h, int ch, float *px, st_map **out)
{
    *out = NULL;
    size_t bytes;
    int rc = st_map_bytes(w, h, ch, &bytes);
    if (rc)
        return rc;
    st_map *m = st_calloc(1, sizeof *m);
    if (!m)
        return st_fail(ST_ERR_NOMEM, "out of memory for a map header");
    m->px = px;
    m->ch = ch;
    m->w = w;
    m->h = h;
    m->depth = st_map_default_depth(w, h);
    m->tile_size = 32;
    *out = m;
    return ST_OK;
}

void st_map_release_texels(st_map *m)
{
    free(m->px);
    m->px = NULL;
}

void st_map_destroy(st_map **m)
{
    if (!m || !*m)
        return;
    free((*m)->px);
    free((*m)->geo);
    free(*m);
    *m = NULL;
}

int st_map_clone(const st_map *m, st_map **out)
{
    int rc = st_map_create_ch(m->w, m->h, m->ch, out);
    if (rc)
        return rc;
    memcpy((*out)->px, m->px, (size_t)m->w * (size_t)m->h * (size_t)m->ch * sizeof(float));
    (*out)->depth = m->depth;
    (*out)->tile_size = m->tile_size;
    (*out)->units = m->units;
    if (m->geo && !((*out)->geo = st_strdup(m->geo))) {
        st_map_destroy(out);
        return st_fail(ST_ERR_NOMEM, "out of memory");
    }
    return ST_OK;
}

void st_texels_convert(float *px, size_t n, int from, int to)
{
    if (to < from) {
        /* front to back: each texel lands at or before where it was */
        for (size_t i = 0; i < n; i++)
            for (int c = 0; c < to; c++)
                px[i * (size_t)to + (size_t)c] = px[i * (size_t)from + (size_t)c];
    } else if (to > from) {
        /* back to front: each texel lands at or after where it was */
        for (size_t i = n; i-- > 0;) {
            float v[4] = {0.0f, 0.0f, 0.0f, 0.0f};
            memcpy(v, px + i * (size_t)from, (size_t)from * sizeof(float));
            memcpy(px + i * (size_t)to, v, (size_t)to * sizeof(float));
        }
    }
}

int st_map_channels_needed(const st_map *m)
{
    if (m->ch == 1)
        return 1;
    /* the bits of the channels beyond R and beyond G, or-ed over the map a
     * row at a time, until a row shows that all four are needed */
    uint32_t g = 0, ba = 0;
    for (size_t y = 0; y < (size_t)m->h && !ba; y++)
        for (size_t i = y * (size_t)m->w; i < (y + 1) * (size_t)m->w; i++) {
            const float *t = m->px + i * (size_t)m->ch;
            uint32_t u[4] = {0, 0, 0, 0};
            memcpy(u, t, (size_t)m->ch * sizeof(float));
            g |= u[ST_G];
            ba |= u[ST_B] | u[ST_A];
        }
    return ba ? 4 : g ? 2 : 1;
}

void st_map_narrow(st_map *m)
{
    int ch = st_map_channels_needed(m);
    if (ch >= m->ch)
        return;
    size_t n = (size_t)m->w * (size_t)m->h;
    st_texels_convert(m->px, n, m->ch, ch);
    float *px = realloc(m->px, n * (size_t)ch * sizeof(float));
    if (px)
        m->px = px; /* a failed shrink keeps the larger block */
    m->ch = ch;
}

int st_map_fit(st_map *m, int ch)
{
    if (ch <= m->ch)
        return ST_OK;
    size_t bytes;
    int rc = st_map_bytes(m->w, m->h, ch, &bytes);
    if (rc)
        return rc;
    float *px = st_realloc(m->px, bytes);
    if (!px) {
        char what[64];
        snprintf(what, sizeof what, "%s %dx%d map in %d channels", st_a(m->w), m->w, m->h, ch);
        return st_memory_fail(bytes, what);
    }
    st_texels_convert(px, (size_t)m->w * (size_t)m->h, m->ch, ch);
    m->px = px;
    m->ch = ch;
    return ST_OK;
}

/* Whether every float is finite: a pass without branches, which the
 * compiler can vectorize (a load runs it over every height). */
static bool all_finite(const float *v, size_t n)
{
    uint32_t bad = 0;
    for (size_t i = 0; i < n; i++) {
        uint32_t u;
        memcpy(&u, v + i, sizeof u);
        bad |= (u & 0x7f800000u) == 0x7f800000u; /* exponent all ones: NaN or infinite */
    }
    return bad == 0;
}

int st_map_check_finite(const st_map *m)
{
    size_t n = (size_t)m->w * (size_t)m->h;
    if (all_finite(m->px, n * (size_t)m->ch))
        return ST_OK;
    for (size_t i = 0; i < n; i++)
        for (int c = 0; c < m->ch; c++) {
            float v = m->px[i * (size_t)m->ch + (size_t)c];
            if (!isfinite(v))
                return st_fail(ST_ERR_VALUE, "height %s at texel (%zu,%zu) channel %c",
                               isnan(v) ? "NaN" : "infinite", i % (size_t)m->w, i / (size_t)m->w,
                               "RGBA"[c]);
        }
    return ST_OK;
}

int st_map_validate(const st_map *m)
{
    int rc = st_map_check_finite(m);
    if (rc)
        return rc;
    size_t n = (size_t)m->w * (size_t)m->h;
    for (size_t i = 0; i < n; i++) {
        float t[4];
        st_texels_get(m->px, m->ch, i, t);
        if (!st_texel_is_canonical(t))
            return st_fail(ST_ERR_NONCANONICAL,
                           "texel (%zu,%zu) = (%g,%g,%g,%g) is not canonical",
                           i % (size_t)m->w, i / (size_t)m->w, t[0], t[1], t[2], t[3]);
    }
    return ST_OK;
}

/* Whether every texel is canonical, in a pass without branches. */
static bool all_canonical(const st_map *m, size_t n)
{
    uint32_t good = 1;
    if (m->ch == 4) {
        for (size_t i = 0; i < n; i++)
            good &= st_texel_canonical_bits(m->px + i * 4);
        return good != 0;
    }
    for (size_t i = 0; i < n; i++) {
        float t[4];
        st_texels_get(m->px, m->ch, i, t);
        good &= st_texel_canonical_bits(t);
    }
    return good != 0;
}

size_t st_map_canonicalize(st_map *m)
{
    size_t n = (size_t)m->w * (size_t)m->h, changed = 0;
    if (all_canonical(m, n))
        return 0;
    for (size_t i = 0; i < n; i++) {
        float t[4];
        st_texels_get(m->px, m->ch, i, t);
        /* a texel in fewer channels canonicalizes into as few: [0,h]
         * stays [0,h'] and one block stays one */
        if (st_texel_canonicalize(t)) {
            changed++;
            st_texels_put(m->px, m->ch, i, t);
        }
    }
    return changed;
}

void st_map_stats_compute(const st_map *m, st_map_stats *s)
{
    memset(s, 0, sizeof *s);
    s->heightfield = true;
    size_t n = (size_t)m->w * (size_t)m->h;
    for (size_t i = 0; i < n; i++) {
        float t[4];
        st_texels_get(m->px, m->ch, i, t);
        int layers = st_texel_layers(t);
        if (layers == 0)
            s->layers0++;
        else if (layers == 2)
            s->layers2++;
        else
            s->layers4++;
        if (layers == 4 || (layers == 2 && t[ST_G] != 0.0f))
            s->heightfield = false;
    }
    s->blocks = s->layers4 ? 2 : (s->layers2 ? 1 : 0);
}
