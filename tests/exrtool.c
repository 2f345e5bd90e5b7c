/* exrtool: a helper for the command-line tests. It makes the hostile EXR
 * files a user could hand strata, and reads pixels back from its outputs.
 *   exrtool nan OUT.exr        a 4x4 map with a NaN height
 *   exrtool huge OUT.exr       a valid file whose header claims 99999x99999
 *   exrtool pixel FILE X Y     prints the channels of one pixel, by name
 *   exrtool size FILE          prints WxH and the channel names
 *   exrtool pngcolors PNG X0   distinct colours in columns X0 and right
 *   exrtool pngdiff A B X0     pixels that differ in columns X0 and right
 *   exrtool pngcount PNG X0 X1 R G B  pixels in columns [X0,X1) within 24 of R,G,B
 *   exrtool pngisolated PNG    the pixels unlike all 8 neighbours (some channel
 *                              of R, G, B more than 24 of 255 apart from each)
 *                              among those with 8, and how many those are
 *                              ($EXRTOOL_LIST: each one on stderr)
 *   exrtool random OUT W H SEED a random canonical map (testutil's random_map)
 *   exrtool metres OUT W H LO HI a DEM in [LO, HI] units: an EXR, or a
 *                              float32 GeoTIFF with tags when OUT ends .tif
 *   exrtool geotags FILE       prints the GeoTIFF tags a TIFF or EXR keeps
 *   exrtool same A B [half]    exit 0 when B holds A's values bit for bit, by
 *                              channel name (with `half`: A's values rounded
 *                              to half); else prints the first difference
 */
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io.h"
#include "result.h"
#include "testutil.h"

static int patch_huge(const char *p)
{
    FILE *f = fopen(p, "r+b");
    if (!f)
        return 1;
    unsigned char buf[4096];
    size_t n = fread(buf, 1, sizeof buf, f);
    for (size_t i = 0; i + 40 < n; i++)
        if (!memcmp(buf + i, "dataWindow", 11)) {
            int32_t big = 99998;
            fseek(f, (long)(i + 11 + 6 + 4 + 8), SEEK_SET);
            fwrite(&big, 4, 1, f);
            fwrite(&big, 4, 1, f);
            fclose(f);
            return 0;
        }
    fclose(f);
    return 1;
}

static int same(const char *pa, const char *pb, bool half)
{
    st_image a, b;
    if (st_exr_read(pa, &a))
        return fprintf(stderr, "exrtool: %s\n", st_error_detail()), 2;
    if (st_exr_read(pb, &b)) {
        st_image_free(&a);
        return fprintf(stderr, "exrtool: %s\n", st_error_detail()), 2;
    }
    int rc = 0;
    if (a.w != b.w || a.h != b.h || a.nch != b.nch) {
        printf("%dx%dx%d against %dx%dx%d\n", a.w, a.h, a.nch, b.w, b.h, b.nch);
        rc = 1;
    }
    for (int c = 0; c < a.nch && !rc; c++) {
        int bc = -1;
        for (int k = 0; k < b.nch; k++)
            if (!strcmp(a.names[c], b.names[k]))
                bc = k;
        if (bc < 0) {
            printf("no channel %s in %s\n", a.names[c], pb);
            rc = 1;
            break;
        }
        for (size_t i = 0; i < (size_t)a.w * a.h && !rc; i++) {
            float va = a.px[i * a.nch + c], vb = b.px[i * b.nch + bc];
            if (half)
                va = st_half_to_float(st_half_from_float(va));
            if (memcmp(&va, &vb, sizeof va)) {
                printf("texel (%zu,%zu) channel %s: %.9g against %.9g\n", i % (size_t)a.w,
                       i / (size_t)a.w, a.names[c], va, vb);
                rc = 1;
            }
        }
    }
    st_image_free(&a);
    st_image_free(&b);
    return rc;
}

static bool is_tiff(const char *p)
{
    char eb[8];
    const char *ext = st_path_ext(p, eb);
    return !strcmp(ext, "tif") || !strcmp(ext, "tiff");
}

/* One channel of an EXR, or the first of a TIFF (named Y). */
static int read_channel(const char *p, const char *c, st_image *out)
{
    if (!is_tiff(p))
        return st_exr_read_channel(p, c, out);
    int rc = st_tiff_read(p, out);
    if (!rc && (out->nch != 1 || strcmp(c, "Y"))) {
        st_image_free(out);
        return st_fail(ST_ERR_ARG, "%s: only the Y of a one-channel TIFF", p);
    }
    return rc;
}

/* Channel ca of file pa against channel cb of pb, each value within tol. */
static int near(const char *pa, const char *ca, const char *pb, const char *cb, double tol)
{
    st_image a, b;
    if (read_channel(pa, ca, &a))
        return fprintf(stderr, "exrtool: %s\n", st_error_detail()), 2;
    if (read_channel(pb, cb, &b)) {
        st_image_free(&a);
        return fprintf(stderr, "exrtool: %s\n", st_error_detail()), 2;
    }
    int rc = a.w != b.w || a.h != b.h;
    double worst = 0.0;
    for (size_t i = 0; i < (size_t)a.w * a.h && !rc; i++)
        worst = fmax(worst, fabs((double)a.px[i] - (double)b.px[i]));
    printf("largest difference %.9g\n", worst);
    st_image_free(&a);
    st_image_free(&b);
    return rc || worst > tol;
}

/* A one-channel (Y) float EXR of heights in [lo, hi] units: a DEM in metres,
 * with lo and hi both present. */
static int metres(const char *out, int w, int h, float lo, float hi)
{
    st_image img;
    if (st_image_alloc(&img, w, h, 1))
        return 1;
    snprintf(img.names[0], sizeof img.names[0], "Y");
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            float t = 0.5f + 0.5f * sinf(0.37f * (float)x) * cosf(0.23f * (float)y);
            img.px[(size_t)y * w + x] = lo + (hi - lo) * t;
        }
    img.px[0] = lo;
    img.px[1] = hi;
    static char geo[] = "ModelTiepoint=0,0,0,512000,4101830,0\nModelPixelScale=30,30,0\n"
                        "GeoKeyDirectory=1,1,0,2,1024,0,1,1,3072,0,1,32633\n";
    img.geo = is_tiff(out) ? geo : NULL;
    int rc = img.geo ? st_tiff_write(out, &img, 32) : st_exr_write(out, &img, ST_EXR_FLOAT);
    img.geo = NULL;
    st_image_free(&img);
    return rc ? 1 : 0;
}

static int geotags(const char *p)
{
    st_image img;
    int rc = is_tiff(p) ? st_tiff_read(p, &img) : st_exr_read(p, &img);
    if (rc)
        return fprintf(stderr, "exrtool: %s\n", st_error_detail()), 2;
    printf("%s", img.geo ? img.geo : "");
    st_image_free(&img);
    return 0;
}

/* Speckles: pixels unlike each of their 8 neighbours. */
static int isolated(const char *path)
{
    st_image a;
    if (st_stb_read(path, &a))
        return fprintf(stderr, "exrtool: %s\n", st_error_detail()), 2;
    size_t count = 0, all = 0;
    int rgb = a.nch < 3 ? 1 : 3;
    for (int y = 1; y + 1 < a.h; y++)
        for (int x = 1; x + 1 < a.w; x++) {
            const float *p = a.px + ((size_t)y * a.w + x) * a.nch;
            bool alone = true;
            for (int dy = -1; dy <= 1 && alone; dy++)
                for (int dx = -1; dx <= 1 && alone; dx++) {
                    if (!dx && !dy)
                        continue;
                    const float *q = a.px + ((size_t)(y + dy) * a.w + (x + dx)) * a.nch;
                    bool apart = false;
                    for (int c = 0; c < rgb; c++)
                        apart |= fabsf(p[c] - q[c]) > 24.5f / 255.0f;
                    alone = apart;
                }
            if (alone && getenv("EXRTOOL_LIST"))
                fprintf(stderr, "isolated %d %d: %.0f %.0f %.0f\n", x, y, p[0] * 255.0f,
                        p[rgb - 1 > 0 ? 1 : 0] * 255.0f, p[rgb - 1] * 255.0f);
            count += alone;
            all++;
        }
    printf("%zu of %zu pixels isolated (%.4f%%)\n", count, all,
           all ? 100.0 * (double)count / (double)all : 0.0);
    st_image_free(&a);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc == 7 && !strcmp(argv[1], "near"))
        return near(argv[2], argv[3], argv[4], argv[5], atof(argv[6]));
    if (argc == 3 && !strcmp(argv[1], "geotags"))
        return geotags(argv[2]);
    if (argc == 7 && !strcmp(argv[1], "metres"))
        return metres(argv[2], atoi(argv[3]), atoi(argv[4]), (float)atof(argv[5]),
                      (float)atof(argv[6]));
    if (argc == 6 && !strcmp(argv[1], "random")) {
        rng r = {(uint64_t)strtoull(argv[5], NULL, 10) * 2654435761u + 1};
        st_map *m = random_map(&r, atoi(argv[3]), atoi(argv[4]), rng_int(&r, 0, 2));
        int rc = m ? st_map_save(argv[2], m) : 1;
        st_map_destroy(&m);
        return rc ? 1 : 0;
    }
    if (argc == 8 && !strcmp(argv[1], "pngcount")) {
        st_image a;
        if (st_stb_read(argv[2], &a))
            return fprintf(stderr, "exrtool: %s\n", st_error_detail()), 1;
        int x0 = atoi(argv[3]), x1 = atoi(argv[4]), want[3] = {atoi(argv[5]), atoi(argv[6]),
                                                              atoi(argv[7])};
        size_t count = 0;
        for (int y = 0; y < a.h; y++)
            for (int x = x0; x < x1 && x < a.w; x++) {
                const float *p = a.px + ((size_t)y * a.w + x) * a.nch;
                bool near = true;
                for (int c = 0; c < 3 && c < a.nch; c++)
                    near &= abs((int)(p[c] * 255.0f + 0.5f) - want[c]) <= 24;
                count += near;
            }
        st_image_free(&a);
        printf("%zu\n", count);
        return 0;
    }
    if (argc == 3 && !strcmp(argv[1], "pngalpha")) { /* pixels of alpha 255, 128, 0, other */
        st_image a;
        if (st_stb_read(argv[2], &a))
            return fprintf(stderr, "exrtool: %s\n", st_error_detail()), 1;
        size_t n[4] = {0};
        for (size_t i = 0; i < (size_t)a.w * a.h; i++) {
            int v = a.nch == 4 ? (int)(a.px[i * 4 + 3] * 255.0f + 0.5f) : -1;
            n[v == 255 ? 0 : v == 128 ? 1 : v == 0 ? 2 : 3]++;
        }
        st_image_free(&a);
        printf("%zu %zu %zu %zu\n", n[0], n[1], n[2], n[3]);
        return 0;
    }
    if ((argc == 4 || argc == 5) && !strcmp(argv[1], "same"))
        return same(argv[2], argv[3], argc == 5 && !strcmp(argv[4], "half"));
    if (argc >= 3 && (!strcmp(argv[1], "nan") || !strcmp(argv[1], "huge"))) {
        st_map *m = NULL;
        if (st_map_create(4, 4, &m))
            return 1;
        for (int i = 0; i < 16; i++)
            m->px[i * 4] = 0.5f;
        if (!strcmp(argv[1], "nan"))
            m->px[5 * 4 + 1] = NAN;
        int rc = st_map_save(argv[2], m);
        st_map_destroy(&m);
        if (rc)
            return 1;
        return strcmp(argv[1], "huge") ? 0 : patch_huge(argv[2]);
    }
    if (argc == 3 && !strcmp(argv[1], "pngisolated"))
        return isolated(argv[2]);
    if ((argc == 4 && !strcmp(argv[1], "pngcolors")) || (argc == 5 && !strcmp(argv[1], "pngdiff"))) {
        bool diff = argv[1][3] == 'd';
        st_image a, b;
        if (st_stb_read(argv[2], &a) || (diff && st_stb_read(argv[3], &b))) {
            fprintf(stderr, "exrtool: %s\n", st_error_detail());
            return 1;
        }
        int x0 = atoi(argv[diff ? 4 : 3]);
        size_t count = 0;
        if (diff) {
            if (a.w != b.w || a.h != b.h || a.nch != b.nch) {
                printf("size differs\n");
                return 1;
            }
            for (int y = 0; y < a.h; y++)
                for (int x = x0; x < a.w; x++) {
                    size_t i = ((size_t)y * a.w + x) * a.nch;
                    count += memcmp(a.px + i, b.px + i, sizeof(float) * a.nch) != 0;
                }
            st_image_free(&b);
        } else {
            /* colours as 24-bit keys in a bitmap */
            unsigned char *seen = calloc(1 << 21, 1);
            for (int y = 0; y < a.h && seen; y++)
                for (int x = x0; x < a.w; x++) {
                    size_t i = ((size_t)y * a.w + x) * a.nch;
                    unsigned k = 0;
                    for (int c = 0; c < 3 && c < a.nch; c++)
                        k = k << 8 | (unsigned)(a.px[i + c] * 255.0f + 0.5f);
                    if (!(seen[k >> 3] & (1 << (k & 7)))) {
                        seen[k >> 3] |= (unsigned char)(1 << (k & 7));
                        count++;
                    }
                }
            free(seen);
        }
        st_image_free(&a);
        printf("%zu\n", count);
        return 0;
    }
    st_image img;
    if (argc >= 3 && st_exr_read(argv[2], &img)) {
        fprintf(stderr, "exrtool: %s\n", st_error_detail());
        return 1;
    }
    if (argc == 3 && !strcmp(argv[1], "size")) {
        printf("%dx%d", img.w, img.h);
        for (int c = 0; c < img.nch; c++)
            printf(" %s", img.names[c]);
        printf("\n");
        st_image_free(&img);
        return 0;
    }
    if (argc == 5 && !strcmp(argv[1], "pixel")) {
        int x = atoi(argv[3]), y = atoi(argv[4]), rc = 1;
        if (x >= 0 && y >= 0 && x < img.w && y < img.h) {
            for (int c = 0; c < img.nch; c++)
                printf("%s=%.9g ", img.names[c], img.px[((size_t)y * img.w + x) * img.nch + c]);
            printf("\n");
            rc = 0;
        }
        st_image_free(&img);
        return rc;
    }
    if (argc >= 3)
        st_image_free(&img);
    fprintf(stderr, "usage: exrtool nan|huge OUT | pixel FILE X Y | size FILE\n");
    return 1;
}
