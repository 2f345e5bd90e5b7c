/* normals.h: normals of the four surfaces, the paper's two normal maps.
 *
 * Surface s of a texel: 0 = R (top of block 1), 1 = G (bottom of block 1),
 * 2 = B (top of block 2), 3 = A (bottom of block 2). Tops face up (+z),
 * bottoms face down (-z). NX holds the x component of all four surfaces'
 * normals in its R,G,B,A channels and NY the y components; z is rebuilt as
 * +-sqrt(1 - x^2 - y^2), positive on tops and negative on bottoms.
 *
 * Slopes come from central differences in texel space, with heights scaled
 * by the map's relief depth (texels per height unit). A neighbour's matching
 * surface is the one of the same kind (top or bottom) closest in height; where
 * a neighbour has none (a block edge, an empty texel, a 4-to-2-layer seam that
 * drops the block, or the map border) the difference is one-sided, and flat
 * when neither side matches. Empty surfaces hold (0, 0).
 *
 * Axis convention: texture y grows with the row index (row 0 is the top row of
 * an image file). Computation and the internal maps use that axis; the OpenGL
 * export flips y so that +Y points to the top of the image, the DirectX export
 * keeps it.
 *
 * Pure functions on caller-owned arrays; thread-safe.
 */
#ifndef ST_NORMALS_H
#define ST_NORMALS_H

#include <stdbool.h>

#include "map.h"

typedef enum st_normal_conv { ST_NORMALS_GL = 0, ST_NORMALS_DX = 1 } st_normal_conv;

/* Computes NX and NY (each w*h*4 floats) for the texels of rect r. */
void st_normals_compute(const st_map *m, st_rect r, float *nx, float *ny);

/* Rebuilds z from x and y for surface s (0..3). */
float st_normal_z(float x, float y, int s);

#endif
