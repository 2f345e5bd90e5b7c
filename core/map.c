#include "map.h"

#include <math.h>
#include <stdlib.h>
#include <stdint.h>
#include <string.h>

#include "alloc.h"
#include "result.h"

int st_map_bytes(int w, int h, size_t *bytes)
{
    if (w < 1 || h < 1 || w > ST_MAX_DIM || h > ST_MAX_DIM)
        return st_fail(ST_ERR_LIMIT, "map size %dx%d is outside 1x1 .. %dx%d", w, h,
                       ST_MAX_DIM, ST_MAX_DIM);
    /* ST_MAX_DIM^2 * 16 fits in 64 bits; the check keeps that true if the
     * limit is ever raised */
    size_t n = (size_t)w * (size_t)h;
    if (n > SIZE_MAX / (4 * sizeof(float)))
        return st_fail(ST_ERR_LIMIT, "map size %dx%d overflows memory sizes", w, h);
    *bytes = n * 4 * sizeof(float);
    return ST_OK;
}

float st_map_default_depth(int w, int h) { return (float)(w > h ? w : h) / 8.0f; }

int st_map_create(int w, int h, st_map **out)
{
    *out = NULL;
    size_t bytes;
    int rc = st_map_bytes(w, h, &bytes);
    if (rc)
        return rc;
    float *px = st_calloc(1, bytes);
    if (!px)
        return st_fail(ST_ERR_NOMEM, "out of memory for a %dx%d map (%zu MiB)", w, h,
                       bytes >> 20);
    rc = st_map_adopt(w, h, px, out);
    if (rc)
        free(px);
    return rc;
}

int st_map_adopt(int w, int h, float *px, st_map **out)
{
    *out = NULL;
    size_t bytes;
    int rc = st_map_bytes(w, h, &bytes);
    if (rc)
        return rc;
    st_map *m = st_calloc(1, sizeof *m);
    if (!m)
        return st_fail(ST_ERR_NOMEM, "out of memory for a map header");
    m->px = px;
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
    free(*m);
    *m = NULL;
}

int st_map_clone(const st_map *m, st_map **out)
{
    int rc = st_map_create(m->w, m->h, out);
    if (rc)
        return rc;
    memcpy((*out)->px, m->px, (size_t)m->w * (size_t)m->h * 4 * sizeof(float));
    (*out)->depth = m->depth;
    (*out)->tile_size = m->tile_size;
    (*out)->units = m->units;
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
    if (all_finite(m->px, n * 4))
        return ST_OK;
    for (size_t i = 0; i < n; i++)
        for (int c = 0; c < 4; c++)
            if (!isfinite(m->px[i * 4 + c]))
                return st_fail(ST_ERR_VALUE, "height %s at texel (%zu,%zu) channel %c",
                               isnan(m->px[i * 4 + c]) ? "NaN" : "infinite",
                               i % (size_t)m->w, i / (size_t)m->w, "RGBA"[c]);
    return ST_OK;
}

int st_map_validate(const st_map *m)
{
    int rc = st_map_check_finite(m);
    if (rc)
        return rc;
    size_t n = (size_t)m->w * (size_t)m->h;
    for (size_t i = 0; i < n; i++) {
        const float *t = m->px + i * 4;
        if (!st_texel_is_canonical(t))
            return st_fail(ST_ERR_NONCANONICAL,
                           "texel (%zu,%zu) = (%g,%g,%g,%g) is not canonical",
                           i % (size_t)m->w, i / (size_t)m->w, t[0], t[1], t[2], t[3]);
    }
    return ST_OK;
}

/* Whether every texel is canonical, in a pass without branches. */
static bool all_canonical(const float *px, size_t n)
{
    uint32_t good = 1;
    for (size_t i = 0; i < n; i++)
        good &= st_texel_canonical_bits(px + i * 4);
    return good != 0;
}

size_t st_map_canonicalize(st_map *m)
{
    size_t n = (size_t)m->w * (size_t)m->h, changed = 0;
    if (all_canonical(m->px, n))
        return 0;
    for (size_t i = 0; i < n; i++)
        changed += st_texel_canonicalize(m->px + i * 4);
    return changed;
}

void st_map_stats_compute(const st_map *m, st_map_stats *s)
{
    memset(s, 0, sizeof *s);
    s->heightfield = true;
    size_t n = (size_t)m->w * (size_t)m->h;
    for (size_t i = 0; i < n; i++) {
        const float *t = m->px + i * 4;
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
