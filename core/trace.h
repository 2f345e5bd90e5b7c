/* trace.h: ray search (docs/DESIGN.md sections 3 and 3a, pinned).
 *
 * Texture space: x and y in texels, h in height units. A ray starts at any
 * point (x, y, h) of the volume [0,W) x [0,H) x [0,1] and goes in any
 * direction (dx, dy, dz) but (0, 0, 0): it may descend, rise or stay level.
 * The solid is that of a surface model (smooth.h): in the column model texel
 * (x,y) is the column [x,x+1) x [y,y+1), solid on its closed blocks; in the
 * smooth model the blocks are bilinear patches, quarter by quarter. The hit
 * is the first point of the ray inside the solid (a ray that starts inside
 * hits where it starts); the ray misses when it leaves the volume first,
 * through h = 0, h = 1 or a side.
 *
 * The pyramid methods (maxmin and the paper's two) search it whatever the
 * direction: a node is skipped when the ray's heights over the node's
 * footprint miss the node's solid bounds, whether the ray descends, rises
 * or stays level (the paper's methods advance to the nearest height ahead
 * of the ray, below it or above it). Relief uses no pyramid: it spreads its
 * N samples over the ray's path to the floor or the top (a level ray: to
 * the map's edge).
 *
 * Methods:
 *   ST_METHOD_EXACT         the reference, in double: a texel-by-texel walk
 *                           (columns), or a quarter-by-quarter walk solving
 *                           the ray against each patch's quadratics (smooth);
 *   ST_METHOD_MAXMIN        interval test on the gap pyramid (exact, fewest
 *                           iterations);
 *   ST_METHOD_MAXMIN_PAPER  the paper: sign test on the four heights, advance
 *                           to the nearest height below the ray, descend
 *                           instead where B > G; on the paper pyramid;
 *   ST_METHOD_MAXMIN_NAIVE  the same without the B > G check (shows the holes);
 *   ST_METHOD_RELIEF        linear search of N steps, then K binary steps.
 * The float methods are written as the shaders run them, operation by
 * operation, so that CPU and GPU can be compared ray by ray.
 *
 * On the smooth model the pyramid methods search the pyramid of footprint
 * bounds, and at level 0 test the ray exactly against the texel's quarters
 * (the leaf test, up to nine texels); relief samples the four channels
 * bilinearly, as GL_LINEAR does.
 *
 * One iteration is one pass of the search loop and fetches one node (a leaf
 * pass of the smooth search reads up to nine texels and still counts as one);
 * st_hit.fetches counts the texels read. A ray that reaches the iteration cap
 * stops, counts as a miss and is flagged.
 *
 * All functions only read the map and pyramid: safe to call from many threads.
 */
#ifndef ST_TRACE_H
#define ST_TRACE_H

#include <stdbool.h>
#include <stddef.h>

#include "map.h"
#include "pyramid.h"
#include "smooth.h"

typedef enum st_method {
    ST_METHOD_MAXMIN = 0,
    ST_METHOD_MAXMIN_PAPER,
    ST_METHOD_MAXMIN_NAIVE,
    ST_METHOD_RELIEF,
    ST_METHOD_EXACT,
    ST_METHOD_COUNT
} st_method;

#define ST_TRACE_DEFAULT_CAP 8192
#define ST_RELIEF_DEFAULT_LINEAR 32
#define ST_RELIEF_DEFAULT_BINARY 6

/* Zero fields mean the defaults. */
typedef struct st_trace_opts {
    st_method method;
    st_surface surface; /* the default (0) is smooth */
    int linear;   /* relief: N linear steps over the full depth */
    int binary;   /* relief: K binary steps (negative: none) */
    int max_iter; /* iteration cap */
} st_trace_opts;

typedef struct st_hit {
    bool hit;
    bool capped; /* stopped by the iteration cap (and counted as a miss) */
    float x, y, h;
    float t; /* ray parameter of the hit: p = o + t d */
    int iters;
    int fetches; /* texels read: nodes, leaf taps, relief samples */
    bool floor;  /* picking only: the ray met the floor h = 0 */
} st_hit;

typedef struct st_trace_stats {
    size_t rays, hits, capped;
    double iters_sum, fetches_sum;
    int iters_max;
} st_trace_stats;

/* The methods by name, in st_method order, NULL-terminated. */
extern const char *const st_method_names[];
const char *st_method_name(st_method m);
/* ST_ERR_ARG for an unknown name. */
int st_method_parse(const char *name, st_method *out);

/* The reduction a method's pyramid must use; exact and relief need none
 * (they return -1). */
int st_method_reduce(st_method m);

/* The relief steps of `o` with the defaults filled in (binary may be 0). */
int st_trace_linear(const st_trace_opts *o);
int st_trace_binary(const st_trace_opts *o);

/* Traces one ray from `org` (a point of the volume; outside it the ray
 * misses at once) in direction `dir` (not all zero). `pyr` must be the
 * pyramid of `map` with the method's reduction and the options' surface
 * model (it may be NULL for exact and relief). */
void st_trace_ray(const st_map *map, const st_pyramid *pyr, const st_trace_opts *opts,
                  const float org[3], const float dir[3], st_hit *out);

/* Picking: the exact walk (double precision) of a surface model for a ray
 * that starts anywhere inside the volume, org[2] in [0,1], in any direction
 * (the mouse ray of the editor enters through a side, and may climb). The
 * hit is the first point inside the solid; else, for a descending ray, the
 * point where it meets the floor h = 0 inside the map (out->floor). The ray
 * ends at h = 1 or the map's edge. (st_trace_ray keeps docs/DESIGN.md section 3's
 * semantics: there a ray that reaches h = 0 misses.) */
void st_trace_pick(const st_map *map, st_surface surface, const float org[3], const float dir[3],
                   st_hit *out);

/* The pinned grid origin of ray (i,j): ((i+0.5)W/gw, (j+0.5)H/gh, start),
 * `start` being the height the rays start at (1 for rays that enter at the
 * top). */
void st_grid_origin(int w, int h, int gw, int gh, int i, int j, float start, float out[3]);

/* Traces a gw x gh grid of parallel rays starting at height `start`. Writes
 * `hits` (gw*gh*4 floats, row-major: x, y, h, iterations; a miss is
 * -1,-1,-1) and `each` (gw*gh st_hit, may be NULL). `stats` may be NULL. */
void st_trace_grid(const st_map *map, const st_pyramid *pyr, const st_trace_opts *opts,
                   const float dir[3], float start, int gw, int gh, float *hits, st_hit *each,
                   st_trace_stats *stats);

/* Agreement of a hit with the reference: both miss, or both hit within
 * 1e-3 texels in x and y and 1e-4 in height. */
bool st_hit_agree(const st_hit *a, const st_hit *ref);

#endif
