/* export.h: the exports of `strata export`, shared with the editor. */
#ifndef ST_EXPORT_H
#define ST_EXPORT_H

#include <stdbool.h>

#include "map.h"
#include "normals.h"

/* Computes NX and NY in the given convention (caller frees both). */
int st_export_normals(const st_map *m, st_normal_conv conv, float **nx, float **ny);

/* PREFIX_layerN.png (16-bit height) and PREFIX_layerN_normal.png (16-bit RGB)
 * for the first `surfaces` surfaces. */
int st_export_layers(const char *prefix, const st_map *m, const float *nx, const float *ny,
                     int surfaces);

/* PREFIX.height.exr, PREFIX.nx.exr, PREFIX.ny.exr and the per-layer files. */
int st_export_all(const st_map *m, const char *prefix, st_normal_conv conv);

#endif
