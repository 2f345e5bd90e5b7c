#include "tiles.h"

#include <stdlib.h>
#include <string.h>

#include "alloc.h"
#include "result.h"

int st_tiles_init(st_tiles *t, int w, int h, int size)
{
    memset(t, 0, sizeof *t);
    if (size < 8 || size > 4096 || (size & (size - 1)))
        return st_fail(ST_ERR_ARG, "tile size %d is not a power of two in 8..4096", size);
    t->w = w;
    t->h = h;
    t->size = size;
    t->tw = (w + size - 1) / size;
    t->th = (h + size - 1) / size;
    t->dirty = st_calloc((size_t)t->tw * (size_t)t->th, 1);
    if (!t->dirty)
        return st_fail(ST_ERR_NOMEM, "out of memory for the tile grid");
    return ST_OK;
}

void st_tiles_free(st_tiles *t)
{
    if (!t)
        return;
    free(t->dirty);
    t->dirty = NULL;
    t->count = 0;
}

void st_tiles_mark(st_tiles *t, st_rect r)
{
    r = st_rect_grow(r, t->grow, t->w, t->h);
    if (st_rect_empty(r))
        return;
    for (int ty = r.y0 / t->size; ty <= (r.y1 - 1) / t->size; ty++)
        for (int tx = r.x0 / t->size; tx <= (r.x1 - 1) / t->size; tx++) {
            uint8_t *d = &t->dirty[(size_t)ty * (size_t)t->tw + (size_t)tx];
            t->count += !*d;
            *d = 1;
        }
}

void st_tiles_clear(st_tiles *t)
{
    memset(t->dirty, 0, (size_t)t->tw * (size_t)t->th);
    t->count = 0;
}

st_rect st_tiles_rect(const st_tiles *t, int tx, int ty)
{
    return st_rect_clip((st_rect){tx * t->size, ty * t->size, (tx + 1) * t->size, (ty + 1) * t->size},
                        t->w, t->h);
}

static int push(st_level_rects *l, st_rect r)
{
    /* merge with the previous rectangle when it continues the same row */
    if (l->n > 0) {
        st_rect *p = &l->r[l->n - 1];
        if (p->y0 == r.y0 && p->y1 == r.y1 && p->x1 == r.x0) {
            p->x1 = r.x1;
            return ST_OK;
        }
    }
    if (l->n == l->cap) {
        int cap = l->cap ? l->cap * 2 : 16;
        st_rect *nr = st_realloc(l->r, (size_t)cap * sizeof *nr);
        if (!nr)
            return st_fail(ST_ERR_NOMEM, "out of memory for dirty rectangles");
        l->r = nr;
        l->cap = cap;
    }
    l->r[l->n++] = r;
    return ST_OK;
}

int st_tiles_level_rects(const st_tiles *t, int levels, st_level_rects out[ST_MAX_LEVELS])
{
    for (int k = 0; k < ST_MAX_LEVELS; k++)
        out[k].n = 0;
    if (!t->count)
        return ST_OK;
    /* level k groups the tiles' ancestors into cells of `g` texels (the
     * tile's footprint at that level, at least one texel); a cell is emitted
     * once, scanning in row order so that neighbours in a row merge */
    int lw = t->w, lh = t->h;
    for (int k = 0; k < levels; k++) {
        int shift = k;
        int g = t->size >> k;
        if (g < 1)
            g = 1;
        int cw = (lw + g - 1) / g, ch = (lh + g - 1) / g;
        uint8_t *seen = st_calloc((size_t)cw * (size_t)ch, 1);
        if (!seen)
            return st_fail(ST_ERR_NOMEM, "out of memory for dirty rectangles");
        for (int ty = 0; ty < t->th; ty++)
            for (int tx = 0; tx < t->tw; tx++) {
                if (!t->dirty[(size_t)ty * (size_t)t->tw + (size_t)tx])
                    continue;
                st_rect r = st_tiles_rect(t, tx, ty);
                for (int i = 0; i < shift; i++)
                    r = st_rect_parent(r);
                seen[(size_t)(r.y0 / g) * (size_t)cw + (size_t)(r.x0 / g)] = 1;
            }
        for (int cy = 0; cy < ch; cy++)
            for (int cx = 0; cx < cw; cx++) {
                if (!seen[(size_t)cy * (size_t)cw + (size_t)cx])
                    continue;
                st_rect r = st_rect_clip((st_rect){cx * g, cy * g, (cx + 1) * g, (cy + 1) * g},
                                         lw, lh);
                if (push(&out[k], r)) {
                    free(seen);
                    return ST_ERR_NOMEM;
                }
            }
        free(seen);
        lw = (lw + 1) / 2;
        lh = (lh + 1) / 2;
    }
    return ST_OK;
}
