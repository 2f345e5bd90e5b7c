#include "history.h"

#include <stdlib.h>
#include <string.h>

#include "alloc.h"
#include "result.h"

/* A tile's images before and after a stroke, each in the channels the map
 * stored when it was taken (map.h): the map only widens while it has a
 * history (st_map_fit), and narrows only after an undo or redo, which widens
 * it first where the images it pastes need more (st_history_next_channels),
 * so every image fits the map it is pasted back into. */
typedef struct tile_image {
    int tile; /* index in the tile grid */
    float *before, *after;
    int ch_before, ch_after;
} tile_image;

typedef struct step {
    int n;
    tile_image *tiles;
    size_t bytes;
    unsigned long id; /* the state the step leads to (st_history_state) */
} step;

struct st_history {
    st_tiles grid;      /* which tiles the stroke in progress has saved */
    size_t cap, bytes;
    step *steps;        /* steps[0 .. done) can be undone, [done .. count) redone */
    int count, done, alloc;
    bool recording;
    step cur;
    int cur_alloc;
    size_t last_bytes;
    /* states: the next id, and the state below steps[0] (0: the map the
     * history began with, else the last step the cap dropped) */
    unsigned long next_id, base_id;
};

/* Texels of a tile. */
static size_t tile_texels(const st_tiles *g, int tile)
{
    st_rect r = st_tiles_rect(g, tile % g->tw, tile / g->tw);
    return (size_t)(r.x1 - r.x0) * (size_t)(r.y1 - r.y0);
}

/* The tile's texels, in the map's channels. */
static void copy_tile(const st_tiles *g, int tile, const st_map *m, float *dst)
{
    st_rect r = st_tiles_rect(g, tile % g->tw, tile / g->tw);
    size_t row = (size_t)(r.x1 - r.x0) * (size_t)m->ch;
    for (int y = r.y0; y < r.y1; y++)
        memcpy(dst + (size_t)(y - r.y0) * row,
               m->px + ((size_t)y * (size_t)m->w + (size_t)r.x0) * (size_t)m->ch,
               row * sizeof(float));
}

/* An image of the tile in ch <= m->ch channels back into the map: row by
 * row where the map stores as many (every image but a step's before-images
 * from before the map widened). */
static void paste_tile(const st_tiles *g, int tile, st_map *m, const float *src, int ch)
{
    st_rect r = st_tiles_rect(g, tile % g->tw, tile / g->tw);
    size_t w = (size_t)(r.x1 - r.x0);
    for (int y = r.y0; y < r.y1 && ch == m->ch; y++)
        memcpy(m->px + ((size_t)y * (size_t)m->w + (size_t)r.x0) * (size_t)ch,
               src + (size_t)(y - r.y0) * w * (size_t)ch, w * (size_t)ch * sizeof(float));
    for (int y = r.y0; y < r.y1 && ch != m->ch; y++)
        for (int x = r.x0; x < r.x1; x++) {
            float t[4];
            st_texels_get(src, ch, (size_t)(y - r.y0) * w + (size_t)(x - r.x0), t);
            st_map_put(m, x, y, t);
        }
}

/* Whether two images of n texels hold the same heights. */
static bool same_image(const float *a, int ach, const float *b, int bch, size_t n)
{
    if (ach == bch)
        return !memcmp(a, b, n * (size_t)ach * sizeof(float));
    for (size_t i = 0; i < n; i++) {
        float s[4], t[4];
        st_texels_get(a, ach, i, s);
        st_texels_get(b, bch, i, t);
        if (memcmp(s, t, sizeof s))
            return false;
    }
    return true;
}

static void free_step(step *s)
{
    for (int i = 0; i < s->n; i++) {
        free(s->tiles[i].before);
        free(s->tiles[i].after);
    }
    free(s->tiles);
    *s = (step){0, NULL, 0, 0};
}

int st_history_create(const st_map *m, int tile_size, size_t cap, st_history **out)
{
    *out = NULL;
    st_history *h = st_calloc(1, sizeof *h);
    if (!h)
        return st_fail(ST_ERR_NOMEM, "out of memory for the undo history");
    int rc = st_tiles_init(&h->grid, m->w, m->h, tile_size);
    if (rc) {
        free(h);
        return rc;
    }
    h->cap = cap;
    *out = h;
    return ST_OK;
}

static void drop_redo(st_history *h)
{
    for (int i = h->done; i < h->count; i++) {
        h->bytes -= h->steps[i].bytes;
        free_step(&h->steps[i]);
    }
    h->count = h->done;
}

void st_history_destroy(st_history **hp)
{
    if (!hp || !*hp)
        return;
    st_history *h = *hp;
    for (int i = 0; i < h->count; i++)
        free_step(&h->steps[i]);
    free(h->steps);
    free_step(&h->cur);
    st_tiles_free(&h->grid);
    free(h);
    *hp = NULL;
}

void st_history_begin(st_history *h)
{
    free_step(&h->cur);
    h->cur_alloc = 0;
    st_tiles_clear(&h->grid);
    h->recording = true;
}

int st_history_touch(st_history *h, const st_map *m, st_rect r)
{
    if (!h->recording)
        return ST_OK;
    st_tiles *g = &h->grid;
    r = st_rect_clip(r, g->w, g->h);
    if (st_rect_empty(r))
        return ST_OK;
    for (int ty = r.y0 / g->size; ty <= (r.y1 - 1) / g->size; ty++)
        for (int tx = r.x0 / g->size; tx <= (r.x1 - 1) / g->size; tx++) {
            int tile = ty * g->tw + tx;
            if (g->dirty[tile])
                continue;
            if (h->cur.n == h->cur_alloc) {
                int na = h->cur_alloc ? h->cur_alloc * 2 : 16;
                tile_image *nt = st_realloc(h->cur.tiles, (size_t)na * sizeof *nt);
                if (!nt)
                    return st_fail(ST_ERR_NOMEM, "out of memory for undo");
                h->cur.tiles = nt;
                h->cur_alloc = na;
            }
            float *before = st_malloc(tile_texels(g, tile) * (size_t)m->ch * sizeof(float));
            if (!before)
                return st_fail(ST_ERR_NOMEM, "out of memory for undo");
            copy_tile(g, tile, m, before);
            h->cur.tiles[h->cur.n++] = (tile_image){tile, before, NULL, m->ch, 0};
            g->dirty[tile] = 1;
        }
    return ST_OK;
}

int st_history_end(st_history *h, const st_map *m, size_t *dropped)
{
    if (dropped)
        *dropped = 0;
    if (!h->recording)
        return ST_OK;
    /* everything the step needs is allocated first: on failure the stroke
     * is still recorded, and st_history_abort can take it back */
    step *s = &h->cur;
    float **after = s->n ? st_calloc((size_t)s->n, sizeof *after) : NULL;
    bool ok = !s->n || after;
    for (int i = 0; i < s->n && ok; i++)
        ok = (after[i] = st_malloc(tile_texels(&h->grid, s->tiles[i].tile) * (size_t)m->ch *
                                   sizeof(float))) != NULL;
    if (ok && h->count == h->alloc) {
        int na = h->alloc ? h->alloc * 2 : 32;
        step *ns = st_realloc(h->steps, (size_t)na * sizeof *ns);
        if (ns) {
            h->steps = ns;
            h->alloc = na;
        }
        ok = ns != NULL;
    }
    if (!ok) {
        for (int i = 0; after && i < s->n; i++)
            free(after[i]);
        free(after);
        return st_fail(ST_ERR_NOMEM, "out of memory for the stroke's undo step");
    }
    h->recording = false;
    /* keep only the tiles the stroke really changed */
    int k = 0;
    for (int i = 0; i < s->n; i++) {
        tile_image *t = &s->tiles[i];
        size_t n = tile_texels(&h->grid, t->tile);
        copy_tile(&h->grid, t->tile, m, after[i]);
        if (same_image(after[i], m->ch, t->before, t->ch_before, n)) {
            free(after[i]);
            free(t->before);
            continue;
        }
        t->after = after[i];
        t->ch_after = m->ch;
        s->bytes += n * (size_t)(t->ch_before + t->ch_after) * sizeof(float);
        s->tiles[k] = *t;
        k++;
    }
    free(after);
    s->n = k;
    step done = *s;
    done.id = ++h->next_id;
    h->cur = (step){0, NULL, 0, 0};
    h->cur_alloc = 0;
    if (!k) {
        free_step(&done);
        return ST_OK;
    }
    drop_redo(h);
    h->steps[h->count++] = done;
    h->done = h->count;
    h->bytes += done.bytes;
    h->last_bytes = done.bytes;
    size_t n_drop = 0;
    while (h->bytes > h->cap && h->count > 0) {
        h->bytes -= h->steps[0].bytes;
        h->base_id = h->steps[0].id; /* undoing all that is left gets there */
        free_step(&h->steps[0]);
        memmove(h->steps, h->steps + 1, (size_t)(h->count - 1) * sizeof *h->steps);
        h->count--;
        h->done--;
        n_drop++;
    }
    if (dropped)
        *dropped = n_drop;
    return ST_OK;
}

void st_history_abort(st_history *h, st_map *m, st_tiles *dirty)
{
    if (!h->recording)
        return;
    for (int i = 0; i < h->cur.n; i++) {
        int tile = h->cur.tiles[i].tile;
        paste_tile(&h->grid, tile, m, h->cur.tiles[i].before, h->cur.tiles[i].ch_before);
        if (dirty)
            st_tiles_mark(dirty, st_tiles_rect(&h->grid, tile % h->grid.tw, tile / h->grid.tw));
    }
    free_step(&h->cur);
    h->cur_alloc = 0;
    h->recording = false;
}

static void apply(st_history *h, const step *s, st_map *m, st_tiles *dirty, bool undo)
{
    for (int i = 0; i < s->n; i++) {
        int tile = s->tiles[i].tile;
        const tile_image *t = &s->tiles[i];
        paste_tile(&h->grid, tile, m, undo ? t->before : t->after, undo ? t->ch_before : t->ch_after);
        if (dirty)
            st_tiles_mark(dirty, st_tiles_rect(&h->grid, tile % h->grid.tw, tile / h->grid.tw));
    }
}

void st_history_next_channels(const st_history *h, bool undo, int *least, int *most)
{
    *least = 4;
    *most = 1;
    if (h->recording || (undo ? h->done == 0 : h->done == h->count)) {
        *least = *most = 0;
        return;
    }
    const step *s = &h->steps[undo ? h->done - 1 : h->done];
    for (int i = 0; i < s->n; i++) {
        int ch = undo ? s->tiles[i].ch_before : s->tiles[i].ch_after;
        *least = ch < *least ? ch : *least;
        *most = ch > *most ? ch : *most;
    }
}

bool st_history_undo(st_history *h, st_map *m, st_tiles *dirty)
{
    if (h->recording || h->done == 0)
        return false;
    h->done--;
    apply(h, &h->steps[h->done], m, dirty, true);
    return true;
}

bool st_history_redo(st_history *h, st_map *m, st_tiles *dirty)
{
    if (h->recording || h->done == h->count)
        return false;
    apply(h, &h->steps[h->done], m, dirty, false);
    h->done++;
    return true;
}

size_t st_history_bytes(const st_history *h) { return h->bytes; }
int st_history_undo_count(const st_history *h) { return h->done; }
unsigned long st_history_state(const st_history *h)
{
    return h->done ? h->steps[h->done - 1].id : h->base_id;
}
int st_history_redo_count(const st_history *h) { return h->count - h->done; }
size_t st_history_last_step_bytes(const st_history *h) { return h->last_bytes; }
