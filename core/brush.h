/* brush.h: brush presets and dabs on the CPU master map (docs/DESIGN.md section 5).
 *
 * Surface brushes (raise, lower, smooth, flatten, set, noise) move one surface
 * of each texel under the dab: 0 = top of block 1 (R), 1 = bottom of block 1
 * (G), 2 = top of block 2 (B), 3 = bottom of block 2 (A). They act only where
 * that surface exists. Volume brushes (add, carve) do CSG with a sphere or a
 * box centred at a height: add takes the union, carve removes the open shape.
 * A texel never holds more than two blocks: when a result would need three, the
 * smallest gap is closed (the cover rule of intervals.h) and counted.
 *
 * Every dab leaves every texel canonical and reports the rectangle it touched.
 *
 * A preset is a plain-text file `NAME.brush` of `key = value` lines:
 *   kind      raise | lower | smooth | flatten | set | noise | add | carve
 *   radius    texels (> 0)            strength  0..1
 *   height    0..1                    falloff   smooth | linear | constant | gaussian
 *             (with u = distance / radius, 0 at u >= 1: smooth 1 - 3u^2 + 2u^3,
 *             linear 1 - u, constant 1, gaussian exp(-u^2 / (2 * 0.4^2)))
 *   spacing   dab spacing as a fraction of the radius (> 0)
 *   shape     sphere | box (volume brushes)
 *   layer     auto | 0 | 1 | 2 | 3
 *   tip       a grayscale PNG, relative to the preset's folder, that multiplies
 *             the falloff
 * Lines starting with # are comments.
 *
 * Ownership: a st_brush owns its tip image; st_brush_free releases it. Dabs
 * write the map in place; not thread-safe.
 */
#ifndef ST_BRUSH_H
#define ST_BRUSH_H

#include <stdbool.h>
#include <stddef.h>

#include "map.h"

typedef enum st_brush_kind {
    ST_BRUSH_RAISE = 0,
    ST_BRUSH_LOWER,
    ST_BRUSH_SMOOTH,
    ST_BRUSH_FLATTEN,
    ST_BRUSH_SET,
    ST_BRUSH_NOISE,
    ST_BRUSH_ADD,
    ST_BRUSH_CARVE,
    ST_BRUSH_KIND_COUNT
} st_brush_kind;

typedef enum st_falloff {
    ST_FALLOFF_SMOOTH = 0,
    ST_FALLOFF_LINEAR,
    ST_FALLOFF_CONSTANT,
    ST_FALLOFF_GAUSSIAN
} st_falloff;

typedef enum st_shape { ST_SHAPE_SPHERE = 0, ST_SHAPE_BOX } st_shape;

#define ST_LAYER_AUTO (-1)
#define ST_BRUSH_MAX_RADIUS 4096.0f
#define ST_BRUSH_MAX_RADIUS_TEXT "4096"

typedef struct st_tip {
    int w, h;
    float *px; /* w * h gray values in [0,1] */
} st_tip;

typedef struct st_brush {
    char name[64];
    st_brush_kind kind;
    float radius, strength, height, spacing;
    st_falloff falloff;
    st_shape shape;
    int layer; /* ST_LAYER_AUTO or 0..3 */
    st_tip tip; /* px == NULL: no tip */
} st_brush;

/* Fills a brush with the defaults for its kind. */
void st_brush_defaults(st_brush *b, st_brush_kind kind);

void st_brush_free(st_brush *b);

/* A deep copy (the tip is duplicated). Errors: ST_ERR_NOMEM. */
int st_brush_copy(st_brush *dst, const st_brush *src);

bool st_brush_is_volume(st_brush_kind k);
const char *st_brush_kind_name(st_brush_kind k);

/* Parses a preset from text. `name` is used in messages and as the brush
 * name; `dir` resolves a relative tip path (may be NULL). On error the detail
 * names the preset and the line: "raise.brush:3: unknown key 'radus'".
 * Errors: ST_ERR_FORMAT, ST_ERR_NOMEM, and the tip's read errors. */
int st_brush_parse(const char *text, const char *name, const char *dir, st_brush *out);

/* Reads a preset file; the brush is named after the file without .brush. */
int st_brush_load(const char *path, st_brush *out);

/* The falloff weight at distance d from the centre (0 outside the radius),
 * times the tip when there is one. dx, dy are offsets in texels. */
float st_brush_weight(const st_brush *b, float dx, float dy);

typedef struct st_dab_result {
    st_rect rect;       /* texels the dab visited (clipped to the map) */
    size_t changed;     /* texels whose bits changed */
    size_t gaps_closed; /* texels where the three-block rule closed a gap */
} st_dab_result;

/* Applies one dab centred at (cx, cy) in texels. `layer` must be resolved
 * (0..3) for surface brushes. On an empty texel, surface 0 is the floor:
 * every surface brush but lower grows a block [0, h] there, so an empty map
 * can be sculpted from nothing. `seed` varies the noise brush from dab to dab.
 * `before` (may be NULL) is called with the dab's rectangle and the channels
 * the map will store afterwards (more than m->ch when the dab adds a block,
 * or lifts a height field's bottom), before any texel changes (for undo,
 * and to widen what follows the map); a non-zero result refuses the dab and
 * is returned. The map then widens itself (st_map_fit): its texels move.
 * Errors: ST_ERR_NOMEM, or what `before` returned; the map is then
 * unchanged and out->changed is 0. */
int st_brush_dab(st_map *m, const st_brush *b, int layer, float cx, float cy, unsigned seed,
                 int (*before)(void *user, st_rect r, int ch), void *user, st_dab_result *out);

/* A dab of a volume brush (add, carve) that sweeps its shape along the
 * segment from (ax, ay) to (cx, cy): the sphere becomes the capsule between
 * the two centres (at the brush's height), the box the square slid along
 * it. A stroke sweeps each dab from the one before, so that it adds or
 * carves the union of those capsules: a tube with a smooth underside, not
 * a row of spheres. A tip image is read at the offset st_sweep_offset
 * gives (the nearest point of the segment), not at its best along the
 * segment: a tipped sweep is close to the union of tipped dabs, not that
 * union. A surface brush's sweep is its dab at (cx, cy). The rest as
 * st_brush_dab, which is the sweep from (cx, cy) to itself. */
int st_brush_sweep(st_map *m, const st_brush *b, int layer, float ax, float ay, float cx, float cy,
                   unsigned seed, int (*before)(void *user, st_rect r, int ch), void *user,
                   st_dab_result *out);
/* The offset (dx, dy) of point (px, py) from the place on the sweep from
 * (ax, ay) to (cx, cy) that decides its extent: the segment's nearest point
 * for a sphere; for a box, the middle of the stretch of centres whose
 * square holds the point (or the nearer end, where none does). */
void st_sweep_offset(const st_brush *b, float ax, float ay, float cx, float cy, float px, float py,
                     float *dx, float *dy);

#endif
