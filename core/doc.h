/* doc.h: the editing pipeline shared by the editor, --replay and `sculpt`.
 *
 * A document owns the CPU master map, the dirty tiles, the incremental CPU
 * pyramids (gap and/or paper, as asked) and the undo history. Until the
 * first edit, the map's texels may live only in the GPU mirror
 * (st_gpu_doc_create_releasing); st_doc_texels brings them back. Strokes edit
 * the map dab by dab and mark the tiles they touch; st_doc_rebuild brings the
 * pyramids up to date over those tiles only, and clears them.
 *
 * A stroke is all or nothing: when one of its dabs cannot be recorded for
 * undo (out of memory), the stroke is refused, every dab it made is taken
 * back, and st_doc_stroke_end says why.
 *
 * Whatever mirrors the pyramids elsewhere (the GPU copy, gpu.h's
 * st_gpu_doc) listens to the document: it hears of every rebuild with the
 * rectangles that changed, and takes part in --check. The document itself
 * knows nothing of GL.
 *
 * Not thread-safe.
 */
#ifndef ST_DOC_H
#define ST_DOC_H

#include <stdbool.h>
#include <stddef.h>

#include "brush.h"
#include "history.h"
#include "map.h"
#include "pyramid.h"
#include "smooth.h"
#include "stroke.h"
#include "tiles.h"

typedef struct st_sculpt_stats {
    size_t strokes, dabs, undos, redos;
    size_t refused;         /* strokes refused (and taken back) */
    size_t dirty_tiles;     /* summed over rebuilds */
    size_t texels_reduced;  /* summed over rebuilds, per pyramid kept */
    size_t gaps_closed;     /* texels where the three-block rule closed a gap */
    size_t dropped_steps;   /* undo steps the memory cap dropped */
    size_t fills_failed;    /* fills of unbuilt pyramids that failed (the CPU built
                             * them instead); the last one's detail is fill_error */
    size_t idle_lines;      /* st_doc_run_script: undo and redo lines with nothing
                             * to undo or redo (a step the cap dropped, say) */
    int first_idle_line;    /* the first of them (0: none) */
} st_sculpt_stats;

/* Which pyramids a document keeps: a set of these bits. */
/* The bit of pyramid k (st_pyr). */
#define ST_DOC_BIT(k) (1u << (unsigned)(k))
#define ST_DOC_PYR(surface, reduce) ST_DOC_BIT(st_pyr_of((surface), (reduce)))
#define ST_DOC_SMOOTH_GAP ST_DOC_PYR(ST_SURFACE_SMOOTH, ST_REDUCE_GAP)
#define ST_DOC_SMOOTH_PAPER ST_DOC_PYR(ST_SURFACE_SMOOTH, ST_REDUCE_PAPER)
#define ST_DOC_COLUMNS_GAP ST_DOC_PYR(ST_SURFACE_COLUMNS, ST_REDUCE_GAP)
#define ST_DOC_COLUMNS_PAPER ST_DOC_PYR(ST_SURFACE_COLUMNS, ST_REDUCE_PAPER)

/* With st_doc_create: the pyramids are allocated, not built, until the CPU
 * needs them. st_doc_build_pyramids then asks the listener to fill them (the
 * GPU mirror reads its pyramids back) and builds what is left on the CPU;
 * every call that edits does so first, and so does a rebuild with tiles to
 * reduce. Until then, only st_doc_fill_some fills them, a band at a time,
 * for a caller with idle time. */
#define ST_DOC_UNBUILT (1u << 4)

/* With st_doc_create or st_doc_want: the pyramids are kept by the listener
 * alone (the GPU mirror), never on the CPU: st_doc_pyramid gives NULL for
 * them, st_doc_pyramids names them, and every rebuild tells the listener
 * that every level above the dirty tiles changed (no CPU pyramid says which
 * did not). What the editor asks for: the GPU reduces every level in about
 * what it takes to reduce those that changed (BENCHMARKS.md, "What
 * residency costs"), and the CPU keeps no pyramid memory and no update. */
#define ST_DOC_MIRRORED (1u << 6)

typedef struct st_doc st_doc;

/* What one rebuild changed. */
typedef struct st_doc_update {
    const st_level_rects *rects; /* rects[k]: the dirty rectangles of level k */
    int levels_changed[ST_PYR_KINDS]; /* highest level that changed, or -1 */
} st_doc_update;

/* With st_doc_listener.fill_rows: the map's texels, beside the ST_DOC_PYR bits. */
#define ST_DOC_MAP (1u << 5)

/* What fill_rows returns for rows on their way (not an error). */
#define ST_DOC_FILL_LATER 1

/* Callbacks of whoever mirrors the document; any may be NULL. A non-zero
 * result of `rebuilt` or `check` is the error of the rebuild or check that
 * called it; a failed fill of a pyramid costs only time (the CPU builds what
 * was not filled). */
typedef struct st_doc_listener {
    /* after the CPU pyramids are up to date, before the dirty tiles clear */
    int (*rebuilt)(void *user, const st_doc *d, const st_doc_update *u);
    /* compare the mirror of the pyramid `full` is a full rebuild of with it */
    int (*check)(void *user, const st_doc *d, const st_pyramid *full);
    /* whether the mirror holds a copy of `which` (an ST_DOC_PYR bit, or
     * ST_DOC_MAP) to fill from */
    bool (*holds)(void *user, const st_doc *d, unsigned which);
    /* fill rows [y0, y1) of level `level` of `which` (of the map itself for
     * ST_DOC_MAP), `ch` floats a texel into dst (map.h: the first ch of R,
     * G, B, A; the CPU level's channels), from the mirror's copy: for an
     * unbuilt pyramid, the pyramid of the map as it was when that copy was
     * made (every change since is in the dirty tiles, which the next rebuild
     * reduces); for the map while its texels live only in the mirror
     * (st_doc_texels_moved), the map, which nothing has edited since.
     * Without `wait` (st_doc_fill_some), it may ask for the rows and return
     * ST_DOC_FILL_LATER: the document asks for the same rows again later,
     * and they are filled then. */
    int (*fill_rows)(void *user, const st_doc *d, unsigned which, int level, int y0, int y1,
                     float *dst, int ch, bool wait);
    /* the bytes of system memory the mirror will take to follow the
     * pyramids `adding` (ST_DOC_PYR bits) once the document adds them:
     * st_doc_want refuses pyramids that do not fit with their mirror */
    size_t (*host_bytes)(void *user, const st_doc *d, unsigned adding);
    void *user;
} st_doc_listener;

/* What the document holds, for its callers (the fields are doc.c's). */
st_map *st_doc_map(const st_doc *d);
/* Pyramid k, or NULL where the document keeps none. */
st_pyramid *st_doc_pyramid(const st_doc *d, st_pyr k);
st_history *st_doc_history(const st_doc *d);
/* The work its edits did so far (brush.h). */
const st_sculpt_stats *st_doc_stats(const st_doc *d);
/* The ST_DOC_PYR bits of pyramids allocated but not built yet. */
unsigned st_doc_unbuilt(const st_doc *d);
/* Why the last fill of an unbuilt pyramid failed, or "". */
const char *st_doc_fill_error(const st_doc *d);
/* Whether tiles changed since the last rebuild. */
bool st_doc_has_dirty(const st_doc *d);
/* The `user` of the listener it has (st_doc_listen), or NULL. */
void *st_doc_listener_user(const st_doc *d);


/* Takes ownership of `map` (also on failure). `pyramids` is a set of
 * ST_DOC_PYR bits. Errors: ST_ERR_NOMEM, ST_ERR_ARG (tile size). */
int st_doc_create(st_map *map, unsigned pyramids, size_t undo_cap, st_doc **out);
void st_doc_destroy(st_doc **d);

/* Keeps exactly the pyramids of `pyramids` (ST_DOC_PYR bits): builds the
 * missing ones from the map as it is (with ST_DOC_UNBUILT: only allocates
 * them, for st_doc_build_pyramids to fill when needed), frees the others. Errors: ST_ERR_NOMEM (the
 * pyramids kept before are kept). */
int st_doc_want(st_doc *d, unsigned pyramids);

/* Makes the pyramids still unbuilt (ST_DOC_UNBUILT): the listener fills
 * what it can, the CPU builds the rest (also what a failed fill left).
 * Errors: those of st_doc_texels, when the CPU must build and the texels
 * cannot come back (what is not built stays unbuilt). */
int st_doc_build_pyramids(st_doc *d);

/* The map's texel array was freed (st_map_release_texels, once a mirror
 * held the texels) or replaced behind the document's back: what aliases it
 * (a column pyramid's level 0) follows map->px, NULL included. While px is
 * NULL, st_doc_texels brings the texels back through the listener's
 * fill_rows. Only for a document with no edits (st_doc_unedited): nothing
 * is then unsaved that the mirror alone holds, since
 * every edit brings the texels back first. */
void st_doc_texels_moved(st_doc *d);

/* Whether nothing has edited the map since the document was made: no dab,
 * undo or redo, no stroke in progress and no dirty tile. Only such a
 * document's texels may be let go (st_doc_texels_moved). */
bool st_doc_unedited(const st_doc *d);

/* Whether the map's texels live only in the listener's mirror (also while
 * st_doc_fill_some is bringing them back). */
bool st_doc_texels_away(const st_doc *d);

/* Brings the map's texels back from the mirror when they are away (ST_OK at
 * once when they are here). Every call of the document that reads or edits
 * the map does so first; whoever else reads d->map's texels (saving,
 * picking, tracing) calls it before. Errors: ST_ERR_NOMEM,
 * ST_ERR_UNSUPPORTED (no listener fills them: the mirror that held them is
 * gone), or the fill's error; the texels then stay in the mirror, and a
 * later call tries again. */
int st_doc_texels(st_doc *d);

/* Brings back, for about `budget` bytes, part of what lives only in the
 * mirror: the map's texels first, then the unbuilt pyramids, level by level,
 * in bands of rows. For a caller with idle time (the editor between frames),
 * so that the work that needs it all finds it done, or only the rest to
 * bring. Returns true when nothing is left to bring back this way (also
 * when a band could not be filled: st_doc_texels and st_doc_build_pyramids
 * then do the rest, when asked). Reports no progress. */
bool st_doc_fill_some(st_doc *d, size_t budget);

/* The ST_DOC_PYR bits of the pyramids kept, on the CPU or by the listener
 * alone (ST_DOC_MIRRORED). */
unsigned st_doc_pyramids(const st_doc *d);
/* The ST_DOC_PYR bits of those the listener alone keeps. */
unsigned st_doc_mirrored(const st_doc *d);

/* Sets the listener (NULL: none). It must stay valid while it is set. */
void st_doc_listen(st_doc *d, const st_doc_listener *l);

/* A stroke: begin, add points (dabs are placed at the brush spacing), end.
 * `layer` is 0..3 for surface brushes. The brush is copied. Errors of begin:
 * ST_ERR_NOMEM. */
int st_doc_stroke_begin(st_doc *d, const st_brush *b, int layer);
void st_doc_stroke_point(st_doc *d, float x, float y);
/* Ends the stroke; *dropped gets the undo steps the cap dropped (may be
 * NULL). Errors: ST_ERR_NOMEM when the stroke could not be recorded: it was
 * refused, the map is as it was before it, and the detail says so. */
int st_doc_stroke_end(st_doc *d, size_t *dropped);

/* The whole stroke at once; errors as st_doc_stroke_end. */
int st_doc_stroke(st_doc *d, const st_brush *b, int layer, const float *pts, int npts);

/* One step back or forth in the history: true when the map changed. An
 * undo or redo that must widen the map first (it pastes texels the map
 * once stored in more channels) can be refused for memory, and one whose
 * texels are on the GPU alone when they cannot come back: nothing changed,
 * and st_doc_step_error says why. After one, the map is narrowed to the
 * channels its texels need where it may need fewer. */
bool st_doc_undo(st_doc *d);
bool st_doc_redo(st_doc *d);
/* Why the last undo or redo was refused (the error, its detail set then),
 * or ST_OK. */
int st_doc_step_error(const st_doc *d);

/* Updates the kept pyramids over the dirty tiles, tells the listener, and
 * clears the tiles. Errors: ST_ERR_NOMEM, or the listener's error (the tiles
 * then stay dirty). `info` may be NULL. */
int st_doc_rebuild(st_doc *d, st_rebuild_info *info);

/* Applies one script command: a stroke (its result is st_doc_stroke's), an
 * undo or a redo (nothing when there is none; st_doc_step_error's error
 * when it was refused). Does not rebuild. */
int st_doc_apply(st_doc *d, const st_script_cmd *c);

/* Runs a parsed script command by command, rebuilding after each. When
 * `check` is set, compares every kept pyramid (and, through the listener,
 * its mirror) with a full rebuild after each command, and fails with
 * ST_ERR_VALUE naming the line, level and texel of the first difference. */
int st_doc_run_script(st_doc *d, const st_script *s, bool check);

#endif
