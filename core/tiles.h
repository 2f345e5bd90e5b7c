/* tiles.h: dirty tiles of level 0, and the rectangles they dirty per level.
 *
 * Level 0 is split into square tiles (32 x 32 by default; a power of two).
 * An edit marks the tiles it touches. Each pyramid level then gets the
 * rectangles that cover every ancestor of every texel of those tiles: the
 * ancestors of tile (tx, ty) at level k are the parent rectangle of the tile,
 * taken k times (floor at the low edge, ceil at the high edge), so odd sizes
 * leave no gaps. Rectangles are deduplicated per level and adjacent ones in a
 * row are merged.
 *
 * The caller owns a st_tiles and the st_level_rects it fills; not
 * thread-safe.
 */
#ifndef ST_TILES_H
#define ST_TILES_H

#include <stddef.h>
#include <stdint.h>

#include "map.h"
#include "pyramid.h"

typedef struct st_tiles {
    int w, h;       /* map size */
    int size;       /* tile size, a power of two */
    int tw, th;     /* tiles across and down */
    uint8_t *dirty; /* tw * th flags */
    size_t count;   /* dirty tiles */
    int grow;       /* texels every marked rectangle is grown by first (0 after init) */
} st_tiles;

/* Errors: ST_ERR_ARG (size not a power of two in 8..4096), ST_ERR_NOMEM. */
int st_tiles_init(st_tiles *t, int w, int h, int size);
void st_tiles_free(st_tiles *t);

/* Marks the tiles rect r (grown by t->grow, clipped) touches. */
void st_tiles_mark(st_tiles *t, st_rect r);
void st_tiles_clear(st_tiles *t);

/* The level-0 texels of tile (tx, ty), clipped to the map. */
st_rect st_tiles_rect(const st_tiles *t, int tx, int ty);

/* Fills out[k] for k = 0 .. levels-1 with the dirty rectangles of level k
 * (level 0: the dirty tiles themselves). Errors: ST_ERR_NOMEM. */
int st_tiles_level_rects(const st_tiles *t, int levels, st_level_rects out[ST_MAX_LEVELS]);

#endif
