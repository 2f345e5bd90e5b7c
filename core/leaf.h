/* leaf.h: the exact test of a ray against the patch of one quarter of a
 * texel (smooth.h), the leaf of the smooth model's search.
 *
 * Within a quarter, with u = u0 + s dx and v = v0 + s dy, each bilinear
 * height is a quadratic in the ray parameter s; the ray is inside a block
 * where top(s) - h(s) >= 0 and h(s) - bottom(s) >= 0, so the first point
 * inside is s = 0 or a root of one of those quadratics, whichever comes
 * first and satisfies both. Roots use the stable form
 * q = -(B + sign(B) sqrt(B^2 - 4AC)) / 2, roots q/A and C/q.
 *
 * One source makes two versions: float, operation for operation as
 * shaders/search.glsl runs it (the float methods and the GPU must agree ray
 * by ray), and double for the exact reference. Pure functions; thread-safe.
 */
#ifndef ST_LEAF_H
#define ST_LEAF_H

#include "map.h"
#include "smooth.h"

/* The patch of a quarter in double, from the taps themselves. */
typedef struct st_patch_d {
    int blocks;
    double ox, oy;
    double a[4], b[4], c[4], e[4];
    double hmin[4], hmax[4];
    float col[4];
} st_patch_d;

void st_smooth_patch_d(const st_map *m, int i, int j, int qx, int qy, st_patch_d *out);

/* The first s in [0, L] at which the ray (local coordinates u0 + s dx,
 * v0 + s dy, height h0 + s dz) is inside one of the patch's blocks, or -1.
 * *surf gets the surface hit (0..3 as R, G, B, A), or -1 when the ray was
 * inside at s = 0. */
float st_leaf_first(const st_patch *q, float u0, float v0, float h0, float dx, float dy, float dz,
                    float L, int *surf);
double st_leaf_first_d(const st_patch_d *q, double u0, double v0, double h0, double dx,
                       double dy, double dz, double L, int *surf);

#endif
