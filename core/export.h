/* export.h: the exports of `strata export`, shared with the editor. */
#ifndef ST_EXPORT_H
#define ST_EXPORT_H

#include <stdbool.h>
#include <stddef.h>

#include "map.h"
#include "normals.h"

/* Computes NX and NY in the given convention (caller frees both). */
int st_export_normals(const st_map *m, st_normal_conv conv, float **nx, float **ny);

/* How a height file stores its values. */
typedef struct st_height_opts {
    bool half;         /* an EXR in half floats, not float32 */
    int tiff_bits;     /* a TIFF in 16-bit codes (16) or float32 (32, or 0) */
    bool source_units; /* the values of the imported file (st_units_from_heights) */
} st_height_opts;

/* Writes the heights to `path` by its extension: R,G,B,A as EXR (float32,
 * or half; with the depth and the source units as attributes), TIFF
 * (float32 or 16-bit, with the GeoTIFF tags the map keeps), PNG16 or TGA8
 * (one grey channel for a classic height field in TIFF, PNG and TGA);
 * RAW16 (.r16, .raw) holds one height per texel, the top surface R, and
 * *dropped counts the texels whose other layers it left out. */
int st_export_height(const char *path, const st_map *m, const st_height_opts *o, size_t *dropped);

/* Turns `n` heights into the source units the map keeps (m->units), as the
 * file at `path` stores them: values for EXR and float32 TIFF, codes over
 * 0..65535 (PNG16, RAW16, 16-bit TIFF: `tiff_bits` 16) or 0..255 (TGA8)
 * scaled to [0,1] for the integer writers. Errors: ST_ERR_ARG when the map
 * keeps no units, or they do not fit the file's codes. */
int st_units_from_heights(const st_map *m, const char *path, int tiff_bits, float *v, size_t n);
/* How far a height file at `path` in source units rounds them: the largest
 * distance of a texel's value in source units (every channel, and the
 * floor's) from the whole code an integer format stores; 0 for EXR, float32
 * TIFF and a map that keeps no units, and 0 where that distance is within
 * what float32 itself brings (2^-21 of the largest of the range and its
 * ends: whole codes read in come back to themselves). */
double st_units_rounding(const st_map *m, const char *path, int tiff_bits);

/* Writes one of st_export_normals' maps (4 channels a texel, in -1..1) by
 * the extension of `path`: EXR and float32 TIFF as they are, the integer
 * formats (16-bit TIFF, PNG16, TGA8) as 0.5 + 0.5 x; a TIFF carries the
 * GeoTIFF tags the map keeps. */
int st_export_normal_map(const char *path, const st_map *m, const float *n,
                         const st_height_opts *o);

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
