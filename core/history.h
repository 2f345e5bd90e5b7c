/* history.h: undo and redo per stroke, storing only the tiles a stroke touched.
 *
 * A step holds, for each level-0 tile the stroke changed, the tile's texels
 * before and after. Before-images are captured the first time a stroke
 * touches a tile (st_history_touch, called before the texels change); the
 * after-images when the stroke ends. The history keeps at most `cap` bytes:
 * when a new step pushes it over, the oldest steps are dropped (and counted);
 * a step larger than the cap on its own is dropped too. A new stroke clears the
 * redo list.
 *
 * The history owns its steps; it borrows the map only during calls.
 * Not thread-safe.
 */
#ifndef ST_HISTORY_H
#define ST_HISTORY_H

#include <stdbool.h>
#include <stddef.h>

#include "map.h"
#include "tiles.h"

#define ST_HISTORY_DEFAULT_CAP ((size_t)512 << 20)

typedef struct st_history st_history;

/* Errors: ST_ERR_NOMEM. The tile grid must match the map the history edits. */
int st_history_create(const st_map *m, int tile_size, size_t cap, st_history **out);
void st_history_destroy(st_history **h);

/* Starts recording a stroke (ends any stroke in progress first). */
void st_history_begin(st_history *h);

/* Saves the before-image of every tile of rect r not yet saved in this stroke.
 * Errors: ST_ERR_NOMEM (the stroke is then not undoable; the map is fine). */
int st_history_touch(st_history *h, const st_map *m, st_rect r);

/* Ends the stroke: keeps the tiles whose bits changed, with their after-images,
 * as one step; *dropped (may be NULL) gets how many old steps the cap made it
 * drop. A stroke that changed nothing adds no step. Errors: ST_ERR_NOMEM, and
 * the stroke is then still being recorded: st_history_abort takes it back. */
int st_history_end(st_history *h, const st_map *m, size_t *dropped);

/* Takes back the stroke being recorded: every tile it saved gets its
 * before-image again (and is marked in `dirty`, which may be NULL), and the
 * stroke leaves no step. Nothing happens when no stroke is recorded. */
void st_history_abort(st_history *h, st_map *m, st_tiles *dirty);

/* Restore the previous / next step into the map, marking its tiles in `dirty`.
 * Return true when there was a step. */
/* The fewest and the most channels a texel of the images the next undo
 * (or redo) pastes is stored in: the map must store `most` before it (the
 * paste keeps only the channels the map stores), and may need fewer than
 * it stores after it only where `least` is below them. 0 and 0 when there
 * is nothing to undo (redo). */
void st_history_next_channels(const st_history *h, bool undo, int *least, int *most);

bool st_history_undo(st_history *h, st_map *m, st_tiles *dirty);
bool st_history_redo(st_history *h, st_map *m, st_tiles *dirty);

/* The map's state as the history knows it: an id that changes with every
 * step recorded, undone or redone, and comes back when undo or redo returns
 * to a state (a save remembers it, to tell unsaved changes from none). A
 * state whose way back the cap dropped, or that a new stroke cut off from
 * the redo list, never comes back. 0: the map the history began with. */
unsigned long st_history_state(const st_history *h);

size_t st_history_bytes(const st_history *h);
int st_history_undo_count(const st_history *h);
int st_history_redo_count(const st_history *h);
/* Bytes of the last step pushed (0 if none). */
size_t st_history_last_step_bytes(const st_history *h);

#endif
