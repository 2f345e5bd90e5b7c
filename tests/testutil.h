/* testutil.h: seeded random maps for the property tests. */
#ifndef ST_TESTUTIL_H
#define ST_TESTUTIL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "doc.h"
#include "map.h"
#include "pyramid.h"

typedef struct rng {
    uint64_t s;
} rng;

uint32_t rng_u32(rng *r);
float rng_f(rng *r);                 /* [0,1) */
int rng_int(rng *r, int lo, int hi); /* [lo,hi] */

/* A random canonical map: kind 0 = independent texels, 1 = smooth blobs with
 * seams between 2- and 4-layer regions, 2 = a mix of both. */
st_map *random_map(rng *r, int w, int h, int kind);

/* Stops the test (cmocka reports the abort) where a test reaches into the
 * texels of an array stored in fewer than four channels. */
static inline void tu_need_four(int ch)
{
    if (ch != 4) {
        fprintf(stderr, "a test reads a %d-channel array as four: use st_map_get\n", ch);
        abort();
    }
}

/* Texel (x, y) of a map, or of a pyramid level, that stores four channels
 * (the tests' own maps, made by st_map_create); one stored in fewer must be
 * read with st_map_get. */
static inline float *tu_texel(st_map *m, int x, int y)
{
    tu_need_four(m->ch);
    return m->px + ((size_t)y * (size_t)m->w + (size_t)x) * 4;
}
static inline const float *tu_texel_c(const st_map *m, int x, int y)
{
    tu_need_four(m->ch);
    return m->px + ((size_t)y * (size_t)m->w + (size_t)x) * 4;
}

static inline const float *tu_level_texel(const st_level *l, int x, int y)
{
    tu_need_four(l->ch);
    return l->px + ((size_t)y * (size_t)l->w + (size_t)x) * 4;
}

/* A random ray of a w x h map's volume, for the searches of any ray: it
 * starts anywhere inside (on the top, the floor or a side now and then) and
 * rises, stays level or descends, steeply or at a grazing angle, or goes
 * straight up or down; `kind` (may be NULL) gets which: 0 rises, 1 is level,
 * 2 descends. */
void tu_random_ray(rng *r, int w, int h, float o[3], float d[3], int *kind);

/* Makes a map stored in four channels one whose texels need at most `keep`
 * (1: a height field, 2: one block, 4: anything): the channels from keep on
 * become +0, and the texels are canonicalized again. */
void tu_keep_channels(st_map *m, int keep);

/* Whether two maps of one size hold the same texels, bit for bit, whatever
 * channels each stores. */
bool tu_same_texels(const st_map *a, const st_map *b);

/* The first pyramid the document keeps (an st_pyr) that
 * differs from a full build from its map, st_error_detail saying where; -1
 * when every one equals its full build. */
int doc_pyramid_differing(const st_doc *d);

/* Makes a temporary directory for a test; returns its path (static buffer). */
const char *test_tmpdir(const char *name);

/* DIR/NAME in one of four rotating static buffers (so a call can take two). */
const char *test_path(const char *dir, const char *name);

/* True when DIR holds no temporary file of an atomic save (".tmp-"). */
bool test_no_temporaries(const char *dir);

/* Writes n bytes to PATH; false on any failure. */
bool test_write_bytes(const char *path, const void *data, size_t n);

/* The whole file, malloc'd with a NUL after its last byte, its size in *n;
 * NULL on any failure. */
unsigned char *test_read_bytes(const char *path, size_t *n);

/* Removes DIR and everything below it (a teardown); 0 on success. */
int test_rmtree(const char *dir);

/* Where the ray ro + t rd (t >= 0) enters the box [lo, hi] grown by `grow`
 * on every side (shrunk where it is negative); -1 where it misses. */
double tu_ray_box(const float ro[3], const float rd[3], const double lo[3], const double hi[3],
                  double grow);

#ifdef cmocka_unit_test
/* In cmocka tests: the same, failing the test on an error. */
static inline void write_bytes(const char *path, const void *data, size_t n)
{
    assert_true(test_write_bytes(path, data, n));
}

static inline size_t read_bytes(const char *path, unsigned char **out)
{
    size_t n = 0;
    *out = test_read_bytes(path, &n);
    assert_non_null(*out);
    return n;
}
#endif

#endif
