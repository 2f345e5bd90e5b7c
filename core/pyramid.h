/* pyramid.h: the Max-Min pyramid on the CPU (docs/DESIGN.md section 2, pinned).
 *
 * Level 0 is the map; level k+1 is ceil(w/2) x ceil(h/2) and reduces the
 * children (2x+i, 2y+j) that exist in level k, down to 1 x 1. Two reductions:
 *   ST_REDUCE_GAP   the tightest canonical cover of the children's blocks by at
 *                   most two intervals (never inverted; the default);
 *   ST_REDUCE_PAPER R = max, G = min, B = max, A = min over the children, the
 *                   (0,0) of empty blocks included, as in the paper; may come
 *                   out inverted (B > G) where 4- and 2-layer texels meet.
 * Both are exact in float32: this is the reference the GPU must match bit for
 * bit.
 *
 * A pyramid belongs to a surface model (smooth.h). For the column model,
 * level 0 is the map itself; for the smooth model it is the map's footprint
 * bounds, and the levels above reduce those. The bounds are not stored:
 * each is computed from the map where it is read (st_pyramid_get; its
 * level's px is NULL), which costs a level the size of the map in four
 * channels less (4 GiB at 16384 x 16384) for a few more taps per read.
 *
 * Ownership: the map the pyramid was built on must outlive it and keep its
 * size; a column pyramid borrows its level 0 from the map (no copy). Levels
 * >= 1 are owned by the pyramid. Not thread-safe.
 *
 * Channels: the levels a pyramid owns store 1 channel over a map that stores
 * 1 (a height field's every bound and reduction is [0,h] again), else 4 (two
 * one-block children can reduce to two blocks). A map that widens needs
 * st_pyramid_widen first and st_pyramid_repoint after; one that narrows,
 * st_pyramid_repoint, and st_pyramid_narrow once rebuilt over it.
 */
#ifndef ST_PYRAMID_H
#define ST_PYRAMID_H

#include "map.h"
#include "smooth.h"

#define ST_MAX_LEVELS 16 /* ceil(log2(16384)) + 1 = 15 */

typedef enum st_reduce { ST_REDUCE_GAP = 0, ST_REDUCE_PAPER = 1 } st_reduce;

/* The four pyramids of a map: a surface model and a reduction each. Arrays
 * of them are indexed by this, never [surface][reduce]. */
typedef enum st_pyr {
    ST_PYR_SMOOTH_GAP = 0,
    ST_PYR_SMOOTH_PAPER,
    ST_PYR_COLUMNS_GAP,
    ST_PYR_COLUMNS_PAPER,
    ST_PYR_KINDS
} st_pyr;

static inline st_pyr st_pyr_of(st_surface s, st_reduce r) { return (st_pyr)(2 * (int)s + (int)r); }
static inline st_surface st_pyr_surface(st_pyr k) { return (st_surface)((int)k / 2); }
static inline st_reduce st_pyr_reduce(st_pyr k) { return (st_reduce)((int)k % 2); }
/* The pyramid of the same surface model and the other reduction. */
static inline st_pyr st_pyr_partner(st_pyr k) { return (st_pyr)((int)k ^ 1); }

typedef struct st_level {
    int w, h;
    int ch;    /* channels a texel (map.h): the map's at a column level 0 */
    float *px; /* w * h * ch floats; NULL for the smooth model's level 0,
                * which is computed (st_pyramid_get) */
} st_level;

typedef struct st_pyramid {
    st_reduce reduce;
    st_surface surface;
    int levels;                  /* level 0 .. levels-1; the last is 1 x 1 */
    st_level lv[ST_MAX_LEVELS];
} st_pyramid;

/* Number of levels for a w x h map (1 for 1 x 1). */
int st_pyramid_level_count(int w, int h);

/* Builds the full pyramid of `m` for a surface model. Errors: ST_ERR_NOMEM.
 * The caller owns *out. */
int st_pyramid_create_for(const st_map *m, st_surface surface, st_reduce reduce,
                          st_pyramid **out);

/* The same in two steps: the levels of `m`'s pyramid allocated (level 0 of
 * the column model is the map's own texels), their contents undefined, for
 * a caller that fills them another way (read back from the GPU); and the
 * build of every level from the map. Errors: ST_ERR_NOMEM. */
int st_pyramid_alloc_for(const st_map *m, st_surface surface, st_reduce reduce,
                         st_pyramid **out);
void st_pyramid_build(st_pyramid *p, const st_map *m);

/* The map's own pyramid: the column model's. */
int st_pyramid_create(const st_map *m, st_reduce reduce, st_pyramid **out);

/* The channels the owned levels of a pyramid over a map storing map_ch
 * channels store. */
static inline int st_pyramid_channels_for(int map_ch) { return map_ch == 1 ? 1 : 4; }

/* The bytes of the levels a pyramid owns over a w x h map storing map_ch
 * channels (st_pyramid_alloc_for's allocations); the same for both
 * surface models and reductions. */
size_t st_pyramid_bytes_for(int w, int h, int map_ch);

/* Widens the owned levels for a map about to store map_ch channels (levels
 * already wide enough are left). Errors: ST_ERR_NOMEM; the levels widened
 * so far stay wider, which costs memory only. */
int st_pyramid_widen(st_pyramid *p, int map_ch);

/* The other way, once a pyramid over a map narrowed to map_ch channels is
 * whole again (rebuilt over it): the owned levels keep
 * st_pyramid_channels_for(map_ch) of theirs and drop the rest, which then
 * hold +0. Nothing for levels already that narrow. Cannot fail. */
void st_pyramid_narrow(st_pyramid *p, int map_ch);

/* Points a column pyramid's level 0 at the map's texels again (after they
 * moved or widened); nothing for a smooth one. */
void st_pyramid_repoint(st_pyramid *p, const st_map *m);

/* Frees the owned levels and sets *p to NULL; accepts NULL. */
void st_pyramid_destroy(st_pyramid **p);


/* Reduces one texel of level k+1 from up to four children. */
void st_reduce_texel(st_reduce reduce, const float *const child[4], int n, float out[4]);

/* The rectangle of level k+1 whose texels have a child in rect r of level k. */
st_rect st_rect_parent(st_rect r);

/* The dirty rectangles of one level (tiles.h makes them from dirty tiles). */
typedef struct st_level_rects {
    int n, cap;
    st_rect *r;
} st_level_rects;

void st_level_rects_free(st_level_rects out[ST_MAX_LEVELS]);

typedef struct st_rebuild_info {
    size_t tiles;          /* dirty tiles of level 0 */
    size_t texels_reduced; /* texels recomputed at levels >= 1 */
    int levels_changed;    /* highest level whose values changed (0: none above 0) */
    st_rect bounds;        /* st_doc_rebuild: the texels rebuilt, as one rectangle */
} st_rebuild_info;

/* Brings `p` up to date with its map `m` over the rectangles rects[k],
 * levels >= 1 (for a smooth pyramid, rects[0] must already include the
 * one-texel border of what changed, and rects[1] its parents). A level whose
 * recomputed texels all kept their bits leaves the levels above it
 * untouched: they cannot change. Work follows the dirty area, not the map
 * size. Fills info's texels_reduced and levels_changed. */
void st_pyramid_update_levels(st_pyramid *p, const st_map *m,
                              const st_level_rects rects[ST_MAX_LEVELS], st_rebuild_info *info);

/* Recomputes the texels of rect r of level k (k >= 1) from level k-1 (of
 * map m), and sets *changed when any of them changed its bits (it is never
 * cleared). Returns the number of texels reduced. */
size_t st_pyramid_reduce_rect(st_pyramid *p, const st_map *m, int k, st_rect r, bool *changed);

/* Texels of level k with B > G (only the paper reduction produces them;
 * never at the smooth model's level 0). */
size_t st_pyramid_inversions(const st_pyramid *p, int k);

/* st_pyramid_inversions of every level of the column-model pyramid of `m`
 * with reduction `reduce`, into counts[k] (k < st_pyramid_level_count),
 * without keeping the pyramid: the levels are reduced row by row, and each
 * holds two rows at most (about 1 MiB at 16384 x 16384 where the pyramid
 * would take 1.3 GiB). Errors: ST_ERR_NOMEM. */
int st_pyramid_count_inversions(const st_map *m, st_reduce reduce,
                                size_t counts[ST_MAX_LEVELS]);

/* Texel (x, y) of a level as four heights, and the other way. */
static inline void st_level_get(const st_level *l, int x, int y, float out[4])
{
    st_texels_get(l->px, l->ch, (size_t)y * (size_t)l->w + (size_t)x, out);
}
static inline void st_level_put(st_level *l, int x, int y, const float v[4])
{
    st_texels_put(l->px, l->ch, (size_t)y * (size_t)l->w + (size_t)x, v);
}

/* Texel (x, y) of level k of p, a pyramid of m: stored, or for level 0
 * of the smooth model computed from the map (inline: the trace's every
 * step reads one). */
static inline void st_pyramid_get(const st_pyramid *p, const st_map *m, int k, int x, int y,
                                  float out[4])
{
    if (k == 0 && p->surface == ST_SURFACE_SMOOTH)
        st_smooth_bound(m, x, y, out);
    else
        st_level_get(&p->lv[k], x, y, out);
}

/* Compares w x h texels bit for bit, as four heights each (got stores
 * got_ch channels a texel, ref ref_ch). ST_OK when equal; else ST_ERR_VALUE,
 * the detail naming `what`, the level and the first differing texel. */
int st_level_compare(const char *what, int k, int w, int h, const float *got, int got_ch,
                     const float *ref, int ref_ch);

/* Compares two pyramids of the same map, bit for bit: levels 1.. (level 0
 * is the map, or the bounds computed from it). */
int st_pyramid_compare(const st_pyramid *p, const st_pyramid *ref);

/* Compares a pyramid with a fresh full rebuild of the map. ST_OK when equal
 * bit for bit; else ST_ERR_VALUE with the level and texel in the detail, or
 * ST_ERR_NOMEM. */
int st_pyramid_check(const st_pyramid *p, const st_map *m);

/* The reductions by name, in st_reduce order, NULL-terminated. */
extern const char *const st_reduce_names[];
const char *st_reduce_name(st_reduce r);
/* ST_ERR_ARG for an unknown name. */
int st_reduce_parse(const char *name, st_reduce *out);

#endif
