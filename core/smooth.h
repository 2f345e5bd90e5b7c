/* smooth.h: the smooth surface model (docs/DESIGN.md section 3a, pinned).
 *
 * A texel's heights are samples at its centre. At a point p of the map the
 * taps are the four texels whose centres surround p, clamped at the edges
 * (the texels GL_LINEAR with CLAMP_TO_EDGE reads). Where the four hold the
 * same number of blocks, the solid at p is those blocks with bottoms and tops
 * interpolated bilinearly; elsewhere (a 4-to-2 seam, an edge between solid
 * and empty) it is the column of the texel p lies in. Inside one quarter of a
 * texel the surface is therefore one fixed patch: a bilinear patch per block,
 * or a column.
 *
 * The pyramid of the smooth model reduces footprint bounds instead of the
 * map: the bound of texel (i,j) covers every solid point over its footprint,
 * from the patches of its four quarters, reduced to one canonical texel by
 * the gap rule. A texel's bound reads its 3x3 neighbourhood, so an edit
 * changes the bounds of a one-texel border around it.
 *
 * Everything here reads the map only: thread-safe.
 */
#ifndef ST_SMOOTH_H
#define ST_SMOOTH_H

#include <stdbool.h>

#include "map.h"

typedef enum st_surface { ST_SURFACE_SMOOTH = 0, ST_SURFACE_COLUMNS = 1 } st_surface;

/* "smooth", "columns", NULL: st_surface order. */
extern const char *const st_surface_names[];
const char *st_surface_name(st_surface s);

/* The patch of one quarter: for channel c (R, G, B, A) the height at local
 * coordinates (u, v) is a[c] + b[c] u + c[c] v + e[c] u v, with u = x - ox and
 * v = y - oy, over `blocks` interpolated blocks; or, when blocks < 0, the
 * constant column `col` (the texel's own). */
typedef struct st_patch {
    int blocks;
    float ox, oy;
    float a[4], b[4], c[4], e[4];
    float hmin[4], hmax[4]; /* the range of each channel over the four taps */
    float col[4];
} st_patch;

/* The patch of quarter (qx, qy) of texel (i, j), qx and qy in {0, 1} (0: the
 * half nearer the texel's low edge). The coefficients are computed in float,
 * operation for operation as the shaders compute them. */
void st_smooth_patch(const st_map *m, int i, int j, int qx, int qy, st_patch *out);

/* The four taps of quarter (qx, qy) of texel (i, j), clamped to the map:
 * t[0..3] = 00, 10, 01, 11, and the unclamped index (*i0, *j0) of tap 00. */
void st_smooth_taps(const st_map *m, int i, int j, int qx, int qy, float t[4][4], int *i0,
                    int *j0);

/* The footprint bound of texel (i, j), exact in float32. */
void st_smooth_bound(const st_map *m, int i, int j, float out[4]);

/* Writes every texel's footprint bound into dst, w x h texels of `ch`
 * channels, row-major like the map (ch holds them: 1 when the map stores 1,
 * else 4). */
void st_smooth_bounds(const st_map *m, float *dst, int ch);

/* The solid at the point (x, y), x in [0, W), y in [0, H), evaluated in
 * double: up to two closed intervals, lowest first. Returns how many. */
int st_smooth_solid_at(const st_map *m, double x, double y, double lo[2], double hi[2]);

#endif
