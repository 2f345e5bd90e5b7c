#define _XOPEN_SOURCE 700 /* nftw */
#include "testutil.h"

#include <dirent.h>
#include <ftw.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

uint32_t rng_u32(rng *r)
{
    r->s ^= r->s << 13;
    r->s ^= r->s >> 7;
    r->s ^= r->s << 17;
    return (uint32_t)(r->s >> 32);
}

float rng_f(rng *r) { return (float)(rng_u32(r) >> 8) / 16777216.0f; }

int rng_int(rng *r, int lo, int hi) { return lo + (int)(rng_u32(r) % (uint32_t)(hi - lo + 1)); }

static void random_texel(rng *r, float t[4])
{
    st_interval iv[3];
    int n = rng_int(r, 0, 3);
    for (int i = 0; i < n; i++) {
        float a = rng_f(r), b = rng_f(r);
        iv[i] = (st_interval){fminf(a, b), fmaxf(a, b)};
    }
    st_cover_intervals(iv, n, t);
}

void tu_random_ray(rng *r, int w, int h, float o[3], float d[3], int *kind)
{
    o[0] = rng_f(r) * (float)w;
    o[1] = rng_f(r) * (float)h;
    o[2] = rng_f(r);
    switch (rng_int(r, 0, 7)) { /* on a face of the volume */
    case 0: o[2] = 1.0f; break;
    case 1: o[2] = 0.0f; break;
    case 2: o[0] = 0.0f; break;
    case 3: o[1] = (float)h - 1e-3f; break;
    default: break;
    }
    float a = rng_f(r) * 6.2831853f, dz;
    int k = rng_int(r, 0, 9);
    if (k < 2)
        dz = 0.002f + 0.03f * rng_f(r); /* rising, grazing */
    else if (k < 4)
        dz = 0.05f + 2.0f * rng_f(r); /* rising, steep */
    else if (k < 6)
        dz = 0.0f; /* level */
    else if (k < 8)
        dz = -(0.002f + 0.03f * rng_f(r));
    else
        dz = -(0.05f + 2.0f * rng_f(r));
    d[0] = cosf(a);
    d[1] = sinf(a);
    d[2] = dz;
    if (rng_int(r, 0, 19) == 0) { /* straight up or down */
        d[0] = d[1] = 0.0f;
        d[2] = dz >= 0.0f ? 1.0f : -1.0f;
    }
    if (kind)
        *kind = d[2] > 0.0f ? 0 : d[2] == 0.0f ? 1 : 2;
}

st_map *random_map(rng *r, int w, int h, int kind)
{
    st_map *m = NULL;
    if (st_map_create(w, h, &m))
        return NULL;
    /* blob parameters: a few bridges over rolling ground */
    float fx = 1.0f + 5.0f * rng_f(r), fy = 1.0f + 5.0f * rng_f(r), ph = 6.28f * rng_f(r);
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            float *t = tu_texel(m, x, y);
            int k = kind == 2 ? (int)(rng_u32(r) % 4 == 0 ? 0 : 1) : kind;
            if (k == 0) {
                random_texel(r, t);
                continue;
            }
            float u = (float)x / w, v = (float)y / h;
            float g = 0.3f + 0.25f * sinf(fx * 6.28f * u + ph) * cosf(fy * 6.28f * v);
            st_interval iv[2] = {{0.0f, g}, {0.0f, 0.0f}};
            int n = 1;
            float s = sinf(fy * 9.0f * u + 1.3f) * sinf(fx * 7.0f * v + ph);
            if (s > 0.2f) {
                float lo = 0.55f + 0.3f * s * rng_f(r) * 0.1f + 0.2f * s;
                iv[n++] = (st_interval){lo, lo + 0.05f + 0.1f * s};
            }
            if (rng_u32(r) % 16 == 0)
                n = 0; /* holes: empty texels */
            st_cover_intervals(iv, n, t);
        }
    return m;
}

const char *test_tmpdir(const char *name)
{
    static char buf[256];
    snprintf(buf, sizeof buf, "/tmp/strata-%s-XXXXXX", name);
    if (!mkdtemp(buf)) {
        perror("mkdtemp");
        exit(2);
    }
    return buf;
}

const char *test_path(const char *dir, const char *name)
{
    static char buf[4][512];
    static int i;
    i = (i + 1) % 4;
    snprintf(buf[i], sizeof buf[i], "%s/%s", dir, name);
    return buf[i];
}

bool test_no_temporaries(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d)
        return false;
    struct dirent *e;
    bool clean = true;
    while ((e = readdir(d)))
        if (strstr(e->d_name, ".tmp-"))
            clean = false;
    closedir(d);
    return clean;
}

bool test_write_bytes(const char *path, const void *data, size_t n)
{
    FILE *f = fopen(path, "wb");
    if (!f)
        return false;
    bool ok = fwrite(data, 1, n, f) == n;
    return fclose(f) == 0 && ok;
}

unsigned char *test_read_bytes(const char *path, size_t *n)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    long len = fseek(f, 0, SEEK_END) == 0 ? ftell(f) : -1;
    unsigned char *b = len >= 0 && fseek(f, 0, SEEK_SET) == 0 ? malloc((size_t)len + 1) : NULL;
    if (b && fread(b, 1, (size_t)len, f) != (size_t)len) {
        free(b);
        b = NULL;
    }
    fclose(f);
    if (b) {
        b[len] = 0;
        *n = (size_t)len;
    }
    return b;
}

static int remove_one(const char *path, const struct stat *st, int flag, struct FTW *ftw)
{
    (void)st;
    (void)flag;
    (void)ftw;
    return remove(path);
}

int test_rmtree(const char *dir)
{
    return nftw(dir, remove_one, 16, FTW_DEPTH | FTW_PHYS) == 0 ? 0 : -1;
}

int doc_pyramid_differing(const st_doc *d)
{
    for (int k = 0; k < ST_PYR_KINDS; k++) {
        const st_pyramid *p = st_doc_pyramid(d, k);
        if (!p)
            continue;
        st_pyramid *ref = NULL;
        if (st_pyramid_create_for(st_doc_map(d), p->surface, p->reduce, &ref))
            return k;
        int rc = st_pyramid_compare(p, ref);
        st_pyramid_destroy(&ref);
        if (rc)
            return k;
    }
    return -1;
}

bool tu_same_texels(const st_map *a, const st_map *b)
{
    if (a->w != b->w || a->h != b->h)
        return false;
    for (size_t i = 0; i < (size_t)a->w * (size_t)a->h; i++) {
        float s[4], t[4];
        st_texels_get(a->px, a->ch, i, s);
        st_texels_get(b->px, b->ch, i, t);
        if (memcmp(s, t, sizeof s))
            return false;
    }
    return true;
}

void tu_keep_channels(st_map *m, int keep)
{
    tu_need_four(m->ch);
    for (size_t i = 0; keep < 4 && i < (size_t)m->w * (size_t)m->h; i++)
        for (int c = keep; c < 4; c++)
            m->px[4 * i + (size_t)c] = 0.0f;
    st_map_canonicalize(m);
}

double tu_ray_box(const float ro[3], const float rd[3], const double lo[3], const double hi[3],
                  double grow)
{
    double t0 = 0.0, t1 = 1e30;
    for (int k = 0; k < 3; k++) {
        double a = (lo[k] - grow - ro[k]) / rd[k], b = (hi[k] + grow - ro[k]) / rd[k];
        t0 = fmax(t0, fmin(a, b));
        t1 = fmin(t1, fmax(a, b));
    }
    return t0 <= t1 ? t0 : -1.0;
}
