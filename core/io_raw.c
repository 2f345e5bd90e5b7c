/* RAW16: the height format terrain tools trade (.r16, .raw). Nothing but
 * little-endian unsigned 16-bit samples, one channel, top row first; the
 * size is not stored, so a square one is found from the length. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "afile.h"
#include "alloc.h"
#include "io.h"
#include "result.h"

int st_raw16_read(const char *path, int w, int h, st_image *out)
{
    memset(out, 0, sizeof *out);
    int rc = st_check_input(path);
    if (rc)
        return rc;
    struct stat sb;
    if (stat(path, &sb) != 0)
        return st_fail(ST_ERR_NOFILE, "cannot read '%s': %s", path, strerror(errno));
    uint64_t bytes = (uint64_t)sb.st_size;
    if (w > 0 && h > 0) {
        uint64_t want = 2u * (uint64_t)w * (uint64_t)h;
        if (w > ST_MAX_DIM || h > ST_MAX_DIM)
            return st_fail(ST_ERR_LIMIT, "cannot read '%s': size %dx%d is outside 1x1 .. %dx%d",
                           path, w, h, ST_MAX_DIM, ST_MAX_DIM);
        if (bytes != want)
            return st_fail(ST_ERR_FORMAT, "cannot read '%s': it is %llu bytes, and %s %dx%d RAW16 "
                           "map is %llu", path, (unsigned long long)bytes, st_a(w), w, h,
                           (unsigned long long)want);
    } else {
        uint64_t n = bytes / 2, side = (uint64_t)sqrt((double)n);
        while (side * side > n)
            side--;
        while ((side + 1) * (side + 1) <= n)
            side++;
        if (bytes == 0 || bytes % 2 || side * side != n)
            return st_fail(ST_ERR_FORMAT, "cannot read '%s': %llu bytes is no square RAW16 map "
                           "(give its size with --size WxH, or --raw-size WxH on render)", path, (unsigned long long)bytes);
        if (side > ST_MAX_DIM)
            return st_fail(ST_ERR_LIMIT, "cannot read '%s': size %llux%llu is outside 1x1 .. "
                           "%dx%d", path, (unsigned long long)side, (unsigned long long)side,
                           ST_MAX_DIM, ST_MAX_DIM);
        w = h = (int)side;
    }
    rc = st_image_alloc(out, w, h, 1);
    if (rc)
        return rc;
    out->names[0][0] = 'Y';
    out->bits = 16;
    out->unit = 65535.0;
    snprintf(out->sample, sizeof out->sample, "16-bit");
    FILE *f = fopen(path, "rb");
    unsigned char *row = st_malloc((size_t)w * 2);
    rc = ST_OK;
    if (!f || !row)
        rc = f ? st_fail(ST_ERR_NOMEM, "out of memory")
               : st_fail(ST_ERR_NOFILE, "cannot read '%s': %s", path, strerror(errno));
    for (int y = 0; y < h && !rc; y++) {
        if (fread(row, 2, (size_t)w, f) != (size_t)w) {
            rc = st_fail(ST_ERR_FORMAT, "cannot read '%s': the file ended early", path);
            break;
        }
        float *dst = out->px + (size_t)y * (size_t)w;
        for (int x = 0; x < w; x++)
            dst[x] = (float)(row[2 * x] | row[2 * x + 1] << 8) / 65535.0f;
    }
    free(row);
    if (f)
        fclose(f);
    if (rc)
        st_image_free(out);
    return rc;
}

/* Row y as stored. */
static void raw_row(const st_image *img, int y, unsigned char *row)
{
    const float *src = img->px + (size_t)y * (size_t)img->w;
    for (int x = 0; x < img->w; x++) {
        uint16_t q = st_code16(src[x]);
        row[2 * x] = (unsigned char)(q & 0xff);
        row[2 * x + 1] = (unsigned char)(q >> 8);
    }
}

/* Reads the written file back and compares every row with the one meant. */
static int raw_check(const char *tmp, void *user)
{
    const st_image *img = user;
    size_t n = (size_t)img->w * 2;
    unsigned char *want = st_malloc(n), *got = st_malloc(n);
    FILE *f = fopen(tmp, "rb");
    int rc = ST_OK;
    if (!want || !got || !f)
        rc = st_fail(f ? ST_ERR_NOMEM : ST_ERR_IO, "the file cannot be read back");
    for (int y = 0; y < img->h && !rc; y++) {
        raw_row(img, y, want);
        if (fread(got, 1, n, f) != n || memcmp(got, want, n))
            rc = st_fail(ST_ERR_IO, "the file read back differs from what was written (row %d)", y);
    }
    if (!rc && f && fgetc(f) != EOF)
        rc = st_fail(ST_ERR_IO, "the file read back is longer than what was written");
    if (f)
        fclose(f);
    free(want);
    free(got);
    return rc;
}

int st_raw16_write(const char *path, const st_image *img)
{
    if (img->nch != 1)
        return st_fail(ST_ERR_ARG, "cannot write '%s': RAW16 holds one channel", path);
    unsigned char *row = st_malloc((size_t)img->w * 2);
    if (!row)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    st_afile f;
    int rc = st_afile_open(&f, path);
    for (int y = 0; y < img->h && !rc; y++) {
        raw_row(img, y, row);
        rc = st_afile_write(&f, row, (size_t)img->w * 2);
    }
    free(row);
    if (rc) {
        st_afile_abort(&f);
        return rc;
    }
    return st_afile_commit_checked(&f, raw_check, (void *)img);
}
