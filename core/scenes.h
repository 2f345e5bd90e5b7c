/* scenes.h: procedural scenes at any size.
 *
 *   default  a showcase: arches, an overhang and a tunnel over rippled ground
 *   arches   arches of several spans over a flat floor
 *   weave    strips that pass over and under each other, no ground
 *   seams    4-layer and 2-layer stripes side by side (the paper's inversions)
 *   single   a classic height field (one block [0,h] per texel)
 *   empty    nothing
 *   thin     one-texel walls and thin floating plates (where linear search fails)
 *   random   independent random texels with 0, 1 or 2 blocks (fixed seed)
 * Every texel comes out canonical. Deterministic: the same name and size give
 * the same bits.
 */
#ifndef ST_SCENES_H
#define ST_SCENES_H

#include "map.h"

/* Creates the scene. Errors: ST_ERR_ARG (unknown name; the detail lists the
 * names), ST_ERR_LIMIT, ST_ERR_NOMEM. */
int st_scene_create(const char *name, int w, int h, st_map **out);

/* The scene names, NULL-terminated. */
extern const char *const st_scene_names[];

#endif
