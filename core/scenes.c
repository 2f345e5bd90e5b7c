#include "scenes.h"

#include <math.h>
#include <stdint.h>
#include <string.h>

#include "progress.h"
#include "result.h"
#include "stb_perlin.h"

const char *const st_scene_names[] = {"default", "arches", "weave", "seams", "single",
                                      "empty",   "thin",   "random", NULL};

/* A small set of solid intervals for one column, built by union and carving. */
typedef struct column {
    st_interval iv[ST_MAX_INTERVALS];
    int n;
} column;

static void col_add(column *c, float lo, float hi)
{
    if (hi > lo && c->n < ST_MAX_INTERVALS)
        c->iv[c->n++] = (st_interval){lo < 0.0f ? 0.0f : lo, hi > 1.0f ? 1.0f : hi};
}

/* Removes the open interval (lo, hi) from every interval. */
static void col_carve(column *c, float lo, float hi)
{
    if (!(hi > lo))
        return;
    column out = {.n = 0};
    for (int i = 0; i < c->n; i++) {
        st_interval v = c->iv[i];
        if (v.hi <= lo || v.lo >= hi) {
            col_add(&out, v.lo, v.hi);
            continue;
        }
        col_add(&out, v.lo, lo);
        col_add(&out, hi, v.hi);
    }
    *c = out;
}

typedef void (*scene_fn)(column *c, int x, int y, int w, int h);

static float ripple_ground(float u, float v)
{
    return 0.12f + 0.025f * sinf(6.2831853f * 7.0f * u) * sinf(6.2831853f * 5.0f * v) +
           0.03f * stb_perlin_noise3(u * 6.0f, v * 6.0f, 0.5f, 0, 0, 0);
}

/* An arch along x centred at cu: outer and inner half-ellipses in (u, h). */
static void add_arch(column *c, float u, float cu, float ro, float ri, float ho, float hi)
{
    float du = fabsf(u - cu);
    if (du >= ro)
        return;
    float top = ho * sqrtf(1.0f - (du / ro) * (du / ro));
    float bottom = du < ri ? hi * sqrtf(1.0f - (du / ri) * (du / ri)) : 0.0f;
    col_add(c, bottom, top);
}

static void scene_default(column *c, int x, int y, int w, int h)
{
    float u = (x + 0.5f) / w, v = (y + 0.5f) / h;
    float g = ripple_ground(u, v);
    col_add(c, 0.0f, g);
    /* an arch */
    if (v > 0.12f && v < 0.26f)
        add_arch(c, u, 0.28f, 0.18f, 0.125f, 0.62f, 0.47f);
    /* a plateau whose ledge overhangs the ground in front of it */
    if (v > 0.1f && v < 0.45f) {
        if (u > 0.62f && u < 0.92f)
            col_add(c, 0.0f, 0.5f);
        else if (u > 0.52f && u <= 0.62f)
            col_add(c, 0.41f, 0.5f);
    }
    /* a mound with a tunnel through it along x */
    float du = (u - 0.5f) / 0.36f, dv = (v - 0.74f) / 0.16f;
    float r2 = du * du + dv * dv;
    if (r2 < 1.0f) {
        /* flat where it meets the ground (r = 1): a rim that blends in */
        float mound = g + 0.45f * (1.0f - r2) * (1.0f - r2);
        col_add(c, 0.0f, mound);
        float tv = (v - 0.74f) / 0.055f;
        if (fabsf(tv) < 1.0f)
            col_carve(c, g, g + 0.2f * sqrtf(1.0f - tv * tv));
    }
}

static void scene_arches(column *c, int x, int y, int w, int h)
{
    float u = (x + 0.5f) / w, v = (y + 0.5f) / h;
    col_add(c, 0.0f, 0.08f);
    if (v > 0.1f && v < 0.22f)
        add_arch(c, u, 0.25f, 0.2f, 0.15f, 0.7f, 0.55f);
    if (v > 0.35f && v < 0.42f)
        add_arch(c, u, 0.6f, 0.3f, 0.27f, 0.5f, 0.44f);
    if (v > 0.55f && v < 0.9f) /* a wide, low vault */
        add_arch(c, u, 0.5f, 0.42f, 0.36f, 0.35f, 0.27f);
    if (u > 0.82f && u < 0.92f) /* an arch along y */
        add_arch(c, v, 0.3f, 0.16f, 0.1f, 0.8f, 0.6f);
}

static void scene_weave(column *c, int x, int y, int w, int h)
{
    float u = (x + 0.5f) / w, v = (y + 0.5f) / h;
    const float strips = 6.0f, half_width = 0.3f, thick = 0.09f;
    const float k = 6.2831853f * strips / 2.0f;
    float fu = u * strips, fv = v * strips;
    float cu = fu - floorf(fu) - 0.5f, cv = fv - floorf(fv) - 0.5f;
    int iu = (int)floorf(fu), iv = (int)floorf(fv);
    /* strips along x (one per row band) and along y (one per column band),
     * with opposite phases so that each passes over one and under the next */
    if (fabsf(cv) < half_width) {
        float hc = 0.5f + 0.16f * sinf(k * u + 3.14159265f * (iv & 1));
        col_add(c, hc - thick, hc + thick);
    }
    if (fabsf(cu) < half_width) {
        float hc = 0.5f - 0.16f * sinf(k * v + 3.14159265f * (iu & 1));
        col_add(c, hc - thick, hc + thick);
    }
}

static void scene_seams(column *c, int x, int y, int w, int h)
{
    (void)w;
    float v = (y + 0.5f) / h;
    /* stripes of odd widths so that seams fall on every pyramid level */
    static const int widths[] = {3, 5, 2, 7, 4, 9, 1, 6};
    int band = 0, at = 0;
    while (at + widths[band % 8] <= x) {
        at += widths[band % 8];
        band++;
    }
    if (band & 1) { /* ground and a slab over it: 4 layers */
        col_add(c, 0.0f, 0.3f + 0.05f * v);
        col_add(c, 0.6f + 0.1f * v, 0.8f + 0.1f * v);
    } else { /* low ground only: 2 layers, below the neighbours' ground */
        col_add(c, 0.0f, 0.14f + 0.08f * sinf(6.2831853f * 2.0f * v + 0.3f * band));
    }
}

static void scene_single(column *c, int x, int y, int w, int h)
{
    float u = (x + 0.5f) / w, v = (y + 0.5f) / h;
    float n = stb_perlin_ridge_noise3(u * 4.0f, v * 4.0f, 0.25f, 2.0f, 0.5f, 1.0f, 4);
    col_add(c, 0.0f, 0.15f + 0.5f * n);
}

static void scene_empty(column *c, int x, int y, int w, int h)
{
    (void)c, (void)x, (void)y, (void)w, (void)h;
}

static void scene_thin(column *c, int x, int y, int w, int h)
{
    float u = (x + 0.5f) / w;
    col_add(c, 0.0f, 0.05f);
    if (x % 9 == 4) /* one-texel walls across the map */
        col_add(c, 0.0f, 0.7f + 0.2f * u);
    if (y % 13 == 6) /* one-texel walls the other way, lower */
        col_add(c, 0.0f, 0.45f);
    if ((x / 5 + y / 5) % 3 == 0 && x % 9 != 4 && y % 13 != 6) /* thin plates */
        col_add(c, 0.6f, 0.615f);
    (void)h;
}

static uint32_t hash32(uint32_t v)
{
    v ^= v >> 16;
    v *= 0x7feb352dU;
    v ^= v >> 15;
    v *= 0x846ca68bU;
    v ^= v >> 16;
    return v;
}

static float rand01(uint32_t *s)
{
    *s = hash32(*s + 0x9e3779b9U);
    return (float)(*s >> 8) / 16777216.0f;
}

static void scene_random(column *c, int x, int y, int w, int h)
{
    (void)h;
    uint32_t s = hash32((uint32_t)y * (uint32_t)w + (uint32_t)x + 12345u);
    int blocks = (int)(rand01(&s) * 3.0f);
    for (int i = 0; i < blocks; i++) {
        float a = rand01(&s), b = rand01(&s);
        col_add(c, fminf(a, b), fmaxf(a, b));
    }
}

static const scene_fn scene_fns[] = {scene_default, scene_arches, scene_weave, scene_seams,
                                     scene_single,  scene_empty,  scene_thin,  scene_random};

int st_scene_create(const char *name, int w, int h, st_map **out)
{
    *out = NULL;
    int which = -1;
    for (int i = 0; st_scene_names[i]; i++)
        if (!strcmp(name, st_scene_names[i]))
            which = i;
    if (which < 0)
        return st_fail(ST_ERR_ARG,
                       "unknown scene '%s' (expected default, arches, weave, seams, single, "
                       "empty, thin or random)",
                       name);
    /* in one channel, widened at the first texel that needs more */
    int rc = st_map_create_ch(w, h, 1, out);
    if (rc)
        return rc;
    st_progress_begin("making the %s scene", name);
    for (int y = 0; y < h && !rc; y++) {
        for (int x = 0; x < w && !rc; x++) {
            column c = {.n = 0};
            float t[4];
            scene_fns[which](&c, x, y, w, h);
            st_cover_intervals(c.iv, c.n, t);
            rc = st_map_fit(*out, st_texel_channels(t));
            if (!rc)
                st_map_put(*out, x, y, t);
        }
        if (y % 256 == 255)
            st_progress_step((double)(y + 1) / h);
    }
    st_progress_end(!rc);
    if (rc)
        st_map_destroy(out);
    return rc;
}
