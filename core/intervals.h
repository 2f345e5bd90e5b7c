/* intervals.h: the interval algebra of one texel column.
 *
 * A texel is four float32 heights (R, G, B, A) that describe at most two solid
 * blocks, block 1 = [G, R] above block 2 = [A, B] (docs/DESIGN.md section 1). This
 * module turns any set of closed intervals into that canonical form. The gap
 * reduction of the pyramid, the procedural scenes and the volume brushes all
 * use the same cover rule, so there is one implementation of it.
 *
 * Pure functions on caller-owned arrays; thread-safe.
 */
#ifndef ST_INTERVALS_H
#define ST_INTERVALS_H

#include <stdbool.h>
#include <stdint.h>
#include <string.h>

enum { ST_R = 0, ST_G = 1, ST_B = 2, ST_A = 3 };

/* The largest interval set a cover accepts at once: 4 children x 2 blocks, or
 * a texel's two blocks plus a few brush shapes. */
#define ST_MAX_INTERVALS 16

typedef struct st_interval {
    float lo, hi;
} st_interval;

/* A block is non-empty when its top is strictly above its bottom. */
static inline bool st_block1(const float t[4]) { return t[ST_R] > t[ST_G]; }
static inline bool st_block2(const float t[4]) { return t[ST_B] > t[ST_A]; }

/* Layers of a canonical texel: 0, 2 or 4. */
static inline int st_texel_layers(const float t[4])
{
    return st_block1(t) ? (st_block2(t) ? 4 : 2) : 0;
}

/* Writes the tightest cover of `n` intervals by at most two, canonically:
 * intervals with hi <= lo are ignored; those that overlap or touch are merged;
 * if more than two remain, only the largest gap stays open (on a tie, the upper
 * gap) and the rest is merged. Returns the number of gaps that had to be
 * closed (0 when the intervals fit in two blocks). n <= ST_MAX_INTERVALS. */
int st_cover_intervals(const st_interval *iv, int n, float out[4]);

/* Reads the non-empty blocks of a canonical texel, top block first.
 * Returns how many (0, 1 or 2). */
int st_texel_blocks(const float t[4], st_interval out[2]);

/* True when the texel satisfies every rule of docs/DESIGN.md section 1 (finite values
 * in [0,1], order, empty blocks stored as (0,0) with +0, real gap), and holds
 * no denormal values (they are stored as 0). */
bool st_texel_is_canonical(const float t[4]);

/* st_texel_is_canonical (1 or 0) on the bits and without branches, for the
 * loops over whole maps, which the compiler can then vectorize. The heights
 * a canonical texel may hold are +0 and the normal floats in (0, 1], whose
 * bit patterns are 0 and [FLT_MIN's, 1's] and order as the values do; -0,
 * negatives, denormals, NaN and infinities fall outside. */
static inline uint32_t st_texel_canonical_bits(const float t[4])
{
    const uint32_t min_bits = 0x00800000u, one_bits = 0x3f800000u;
    uint32_t u[4];
    memcpy(u, t, sizeof u);
    uint32_t height = 1;
    for (int c = 0; c < 4; c++)
        height &= (u[c] == 0) | (u[c] - min_bits <= one_bits - min_bits);
    uint32_t ordered = (u[ST_R] >= u[ST_G]) & (u[ST_G] >= u[ST_B]) & (u[ST_B] >= u[ST_A]);
    /* block 1 empty: all (0,0); else block 2 empty: (0,0); else a real gap */
    uint32_t blocks = u[ST_R] == u[ST_G] ? (u[ST_R] | u[ST_G] | u[ST_B] | u[ST_A]) == 0
                      : u[ST_B] == u[ST_A] ? (u[ST_B] | u[ST_A]) == 0
                                     : u[ST_G] > u[ST_B];
    return height & ordered & blocks;
}

/* Canonicalizes any four finite floats: values are clamped to [0,1] (denormals
 * become 0), [G,R] and [A,B] are read as intervals (empty when top <= bottom)
 * and covered as above.
 * Returns true when the bits of the texel changed. */
bool st_texel_canonicalize(float t[4]);

/* The surface of texel q that matches a surface of kind `top` (a top when
 * true, a bottom when false) at height v: the same kind, closest in height.
 * Returns false when q has no surface of that kind. Used wherever a
 * neighbour's "same" surface is needed (normals, smoothing), so that a seam
 * between a 2-layer and a 4-layer texel pairs the nearest surfaces. */
bool st_texel_match_surface(const float q[4], bool top, float v, float *out);

/* Whether surface s (0..3) of a canonical texel exists. */
static inline bool st_surface_present(const float t[4], int s)
{
    return s < 2 ? st_block1(t) : st_block2(t);
}

/* Is height h inside the solid of a canonical texel (closed intervals)? */
static inline bool st_texel_inside(const float t[4], float h)
{
    return (st_block1(t) && h <= t[ST_R] && h >= t[ST_G]) ||
           (st_block2(t) && h <= t[ST_B] && h >= t[ST_A]);
}

#endif
