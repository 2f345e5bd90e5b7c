/* doc.h: the editing pipeline shared by the editor, --replay and `sculpt`.
 *
 * A document owns the CPU master map, the dirty tiles, the incremental CPU
 * pyramids (gap and/or paper, as asked) and the undo history. Strokes edit
 * the map dab by dab and mark the tiles they touch; st_doc_rebuild brings the
 * pyramids up to date over those tiles only, and clears them.
 *
 * Not thread-safe.
 */
#ifndef ST_DOC_H
#define ST_DOC_H

#include <stdbool.h>
#include <stddef.h>

#include "brush.h"
#include "gpu/gpu.h"
#include "history.h"
#include "map.h"
#include "pyramid.h"
#include "stroke.h"
#include "tiles.h"

typedef struct st_sculpt_stats {
    size_t strokes, dabs, undos, redos;
    size_t dirty_tiles;     /* summed over rebuilds */
    size_t texels_reduced;  /* summed over rebuilds, per pyramid kept */
    size_t gaps_closed;     /* texels where the three-block rule closed a gap */
    size_t dropped_steps;   /* undo steps the memory cap dropped */
    size_t gpu_passes;      /* reduce passes drawn on the GPU */
    double gpu_ms;          /* GPU rebuild time, summed */
} st_sculpt_stats;

#define ST_DOC_GAP (1u << ST_REDUCE_GAP)
#define ST_DOC_PAPER (1u << ST_REDUCE_PAPER)

typedef struct st_doc {
    st_map *map;
    st_pyramid *pyr[2]; /* indexed by st_reduce; NULL when not kept */
    st_gpu_pyramid *gpu_pyr[2]; /* GPU copies, after st_doc_attach_gpu */
    st_gpu_normals *gpu_normals; /* NX and NY on the GPU, rebuilt with the pyramid */
    st_gpu *gpu;
    st_tiles dirty;     /* tiles changed since the last rebuild */
    st_history *hist;
    st_sculpt_stats stats;
    /* stroke in progress */
    bool in_stroke;
    st_brush brush;
    int layer;
    st_stroke_path path;
    st_level_rects rects[ST_MAX_LEVELS];
} st_doc;

/* Takes ownership of `map` (also on failure). `reduce_mask` is a set of
 * ST_DOC_GAP / ST_DOC_PAPER. Errors: ST_ERR_NOMEM, ST_ERR_ARG (tile size). */
int st_doc_create(st_map *map, unsigned reduce_mask, size_t undo_cap, st_doc **out);
void st_doc_destroy(st_doc **d);

/* A stroke: begin, add points (dabs are placed at the brush spacing), end.
 * `layer` is 0..3 for surface brushes. The brush is copied. */
int st_doc_stroke_begin(st_doc *d, const st_brush *b, int layer);
void st_doc_stroke_point(st_doc *d, float x, float y);
/* Ends the stroke; *dropped gets the undo steps the cap dropped (may be NULL). */
int st_doc_stroke_end(st_doc *d, size_t *dropped);

/* The whole stroke at once. */
int st_doc_stroke(st_doc *d, const st_brush *b, int layer, const float *pts, int npts);

/* Builds a GPU pyramid beside each kept CPU pyramid, and the GPU normal maps;
 * from then on every rebuild also uploads the dirty tiles, reduces the dirty
 * rectangles on the GPU (skipping the levels the CPU update found unchanged)
 * and recomputes the normals of the dirty tiles plus a one-texel border. */
int st_doc_attach_gpu(st_doc *d, st_gpu *g);

bool st_doc_undo(st_doc *d);
bool st_doc_redo(st_doc *d);

/* Updates the kept pyramids over the dirty tiles and clears them.
 * Errors: ST_ERR_NOMEM. `info` may be NULL. */
int st_doc_rebuild(st_doc *d, st_rebuild_info *info);

/* Runs a parsed script command by command, rebuilding after each. When
 * `check` is set, compares every kept pyramid (and its GPU copy) with a full
 * rebuild after each command, and fails with ST_ERR_VALUE naming the line, level and texel of the
 * first difference. */
int st_doc_run_script(st_doc *d, const st_script *s, bool check);

/* Compares a pyramid with a fresh full rebuild of the map. ST_OK when equal
 * bit for bit; else ST_ERR_VALUE with the level and texel in the detail. */
int st_pyramid_check(const st_pyramid *p, const st_map *m);

#endif
