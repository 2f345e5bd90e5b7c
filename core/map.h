/* map.h: the multi-layer height map (docs/DESIGN.md section 1, pinned).
 *
 * A map is W x H texels, 1 <= W, H <= ST_MAX_DIM, each four float32 heights
 * RGBA in canonical form (see intervals.h). The map owns its texel array; the
 * CPU map is the master copy that pyramids, tracing, saving and exporting
 * read. Not thread-safe: one writer at a time.
 *
 * The array stores only the channels the map needs (st_texel_channels): 1
 * (R) for a classic height field, 2 (R, G) for one block, 4 for two. The
 * channels it leaves out are +0 in every texel, so a height field costs what
 * a single-layer map costs. Read and write texels through st_map_get and
 * st_map_put; st_map_fit widens the array before a write that needs more.
 */
#ifndef ST_MAP_H
#define ST_MAP_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "intervals.h"

#define ST_MAX_DIM 16384

/* A half-open rectangle of texels [x0,x1) x [y0,y1). */
typedef struct st_rect {
    int x0, y0, x1, y1;
} st_rect;

static inline bool st_rect_empty(st_rect r) { return r.x1 <= r.x0 || r.y1 <= r.y0; }

/* r clipped to [0,w) x [0,h); may come out empty. */
static inline st_rect st_rect_clip(st_rect r, int w, int h)
{
    if (r.x0 < 0) r.x0 = 0;
    if (r.y0 < 0) r.y0 = 0;
    if (r.x1 > w) r.x1 = w;
    if (r.y1 > h) r.y1 = h;
    return r;
}

/* The texels a and b share; may come out empty. */
static inline st_rect st_rect_meet(st_rect a, st_rect b)
{
    return (st_rect){a.x0 > b.x0 ? a.x0 : b.x0, a.y0 > b.y0 ? a.y0 : b.y0,
                     a.x1 < b.x1 ? a.x1 : b.x1, a.y1 < b.y1 ? a.y1 : b.y1};
}

/* The smallest rectangle holding a and b (an empty one adds nothing). */
static inline st_rect st_rect_union(st_rect a, st_rect b)
{
    if (st_rect_empty(a))
        return b;
    if (st_rect_empty(b))
        return a;
    return (st_rect){a.x0 < b.x0 ? a.x0 : b.x0, a.y0 < b.y0 ? a.y0 : b.y0,
                     a.x1 > b.x1 ? a.x1 : b.x1, a.y1 > b.y1 ? a.y1 : b.y1};
}

/* r grown by n texels on every side, then clipped to [0,w) x [0,h). */
static inline st_rect st_rect_grow(st_rect r, int n, int w, int h)
{
    return st_rect_clip((st_rect){r.x0 - n, r.y0 - n, r.x1 + n, r.y1 + n}, w, h);
}

/* The source units of a map imported with --normalize: height 0 was the
 * value at0 of the file, height 1 the value at1 (at1 < at0 for a depth map),
 * in the file's own sample values (the integer codes of an integer file). */
typedef struct st_units {
    bool set;
    double at0, at1;
} st_units;

/* The channels a canonical texel needs: 1 when G, B and A are +0 (a height
 * field's [0,h], or empty), 2 when B and A are (one block), else 4. */
static inline int st_texel_channels(const float t[4])
{
    uint32_t u[4];
    memcpy(u, t, sizeof u);
    return (u[ST_G] | u[ST_B] | u[ST_A]) == 0 ? 1 : (u[ST_B] | u[ST_A]) == 0 ? 2 : 4;
}

/* Texel i of an array storing `ch` channels a texel, as four heights (the
 * channels not stored are 0), and the other way. put keeps only the first
 * ch channels of v: the caller has made sure the others are +0. */
static inline void st_texels_get(const float *px, int ch, size_t i, float out[4])
{
    const float *s = px + i * (size_t)ch;
    out[0] = s[0];
    out[1] = ch > 1 ? s[1] : 0.0f;
    out[2] = ch > 2 ? s[2] : 0.0f;
    out[3] = ch > 2 ? s[3] : 0.0f;
}
static inline void st_texels_put(float *px, int ch, size_t i, const float v[4])
{
    float *d = px + i * (size_t)ch;
    for (int c = 0; c < ch; c++)
        d[c] = v[c];
}

/* Rewrites n texels of `px` from `from` to `to` channels a texel, in place
 * (the array must hold n * max(from, to) floats). Narrowing drops channels
 * the caller knows are +0; widening fills them with +0. */
void st_texels_convert(float *px, size_t n, int from, int to);

typedef struct st_map {
    int w, h;
    int ch;         /* channels stored a texel: 1, 2 or 4 */
    float *px;      /* w * h * ch floats, row-major */
    float depth;    /* relief depth: texels per height unit, for normals and views */
    int tile_size;  /* edit tile size stored with the document */
    st_units units; /* the source range kept with the document */
    /* the GeoTIFF tags of the file the map was imported from, kept for TIFF
     * exports and in the document (st_geo_valid's text form), or NULL;
     * owned by the map */
    char *geo;
} st_map;

typedef struct st_map_stats {
    size_t layers0, layers2, layers4; /* texels with 0, 2 and 4 layers */
    int blocks;        /* the most blocks any texel uses: 0, 1 or 2 */
    bool heightfield;  /* every block is [0,h]: a classic height field */
} st_map_stats;

/* Computes w*h*ch*sizeof(float) into *bytes; ST_ERR_LIMIT when w or h is out
 * of [1, ST_MAX_DIM] (checked before any allocation is attempted). */
int st_map_bytes(int w, int h, int ch, size_t *bytes);

/* Creates a map of empty texels storing four channels (st_map_narrow drops
 * those it does not need). Errors: ST_ERR_LIMIT, ST_ERR_NOMEM.
 * The caller owns *out and frees it with st_map_destroy. */
int st_map_create(int w, int h, st_map **out);

/* The same, storing `ch` channels (1, 2 or 4). */
int st_map_create_ch(int w, int h, int ch, st_map **out);

/* The fewest channels that hold every texel of the map (1, 2 or 4). */
int st_map_channels_needed(const st_map *m);

/* Stores the map in st_map_channels_needed channels, giving back the memory
 * the others took. Texels move: pointers into px are stale afterwards. */
void st_map_narrow(st_map *m);

/* Widens the map to store at least `ch` channels (nothing when it already
 * does). Texels move. Errors: ST_ERR_NOMEM, and the map is unchanged. */
int st_map_fit(st_map *m, int ch);

/* Frees the texels of `m` and leaves px NULL: what is left (the size, depth,
 * tile size and units) describes a map whose texels now live elsewhere (on
 * the GPU). Only st_map_destroy may follow on the texels' side. */
void st_map_release_texels(st_map *m);

/* A map that takes over px (w * h * ch floats from st_malloc, in RGBA texel
 * order) without copying it; on success the map frees it, on failure the
 * caller still owns it. Errors: ST_ERR_LIMIT, ST_ERR_NOMEM. */
int st_map_adopt(int w, int h, int ch, float *px, st_map **out);

/* Frees the map and sets *m to NULL; accepts NULL and *m == NULL. */
void st_map_destroy(st_map **m);

/* A deep copy. Errors: ST_ERR_NOMEM. */
int st_map_clone(const st_map *m, st_map **out);

/* Texel (x, y) as four heights, and the other way: put needs a texel that
 * fits the map's channels (st_map_fit first). */
static inline void st_map_get(const st_map *m, int x, int y, float out[4])
{
    st_texels_get(m->px, m->ch, (size_t)y * (size_t)m->w + (size_t)x, out);
}
static inline void st_map_put(st_map *m, int x, int y, const float v[4])
{
    st_texels_put(m->px, m->ch, (size_t)y * (size_t)m->w + (size_t)x, v);
}

/* ST_ERR_VALUE for the first NaN or infinite height (the detail names the
 * texel), ST_ERR_NONCANONICAL for the first non-canonical texel, else ST_OK. */
int st_map_validate(const st_map *m);

/* Canonicalizes every texel in place. Every height must be finite (call
 * st_map_validate's NaN check first, via st_map_check_finite). Returns how
 * many texels changed. */
size_t st_map_canonicalize(st_map *m);

/* ST_ERR_VALUE (detail names the texel) when any height is NaN or infinite. */
int st_map_check_finite(const st_map *m);

void st_map_stats_compute(const st_map *m, st_map_stats *out);

/* The default relief depth for a map of this size: max(w,h) / 8 texels. */
float st_map_default_depth(int w, int h);

#endif
