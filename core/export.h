/* export.h: the exports of `strata export`, shared with the editor. */
#ifndef ST_EXPORT_H
#define ST_EXPORT_H

#include <stdbool.h>
#include <stddef.h>

#include "map.h"
#include "normals.h"

/* Computes NX and NY in the given convention (caller frees both). */
int st_export_normals(const st_map *m, st_normal_conv conv, float **nx, float **ny);

/* Writes the heights to `path` by its extension: R,G,B,A as EXR (float32,
 * or half; with the depth and, unless `source_units`, the source units as
 * attributes), PNG16 or TGA8 (one grey channel for a classic height field);
 * RAW16 (.r16, .raw) holds one height per texel, the top surface R, and
 * *dropped counts the texels whose other layers it left out. With
 * `source_units` the values are those of the imported file
 * (st_units_from_heights). */
int st_export_height(const char *path, const st_map *m, bool half, bool source_units,
                     size_t *dropped);

/* Turns `n` heights into the source units the map keeps (m->units), as the
 * file at `path` stores them: values for EXR, codes over 0..65535 (PNG16,
 * RAW16) or 0..255 (TGA8) scaled to [0,1] for the integer writers.
 * Errors: ST_ERR_ARG when the map keeps no units, or they do not fit the
 * file's codes. */
int st_units_from_heights(const st_map *m, const char *path, float *v, size_t n);
/* How far a height file at `path` in source units rounds them: the largest
 * distance of a texel's value in source units (every channel, and the
 * floor's) from the whole code an integer format stores; 0 for EXR and for
 * a map that keeps no units. */
double st_units_rounding(const st_map *m, const char *path);

/* The surfaces worth a file each: two per block in use, one for a classic
 * height field (whose bottom is always the floor). */
int st_export_surfaces(const st_map *m);

/* PREFIX_layerN.png (16-bit height) and PREFIX_layerN_normal.png (16-bit RGB)
 * for the first `surfaces` surfaces; heights in source units when asked. */
int st_export_layers(const char *prefix, const st_map *m, const float *nx, const float *ny,
                     int surfaces, bool source_units);

/* PREFIX.height.exr, PREFIX.nx.exr, PREFIX.ny.exr and the per-layer files
 * (PREFIX_layerN.png and PREFIX_layerN_normal.png for each of
 * st_export_surfaces); *files (may be NULL) says how many were written,
 * also on a failure. */
int st_export_all(const st_map *m, const char *prefix, st_normal_conv conv, int *files);

#endif
