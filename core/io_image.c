/* PNG and TGA: read through stb_image, write through libpng and stb_image_write. */
#include <png.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "stb_image.h"
#include "stb_image_write.h"

#include "afile.h"
#include "io.h"
#include "result.h"

int st_stb_read(const char *path, st_image *out)
{
    memset(out, 0, sizeof *out);
    int checked = st_check_input(path);
    if (checked)
        return checked;
    int w, h, comp;
    /* the header alone first: the size is checked before any pixel memory */
    if (!stbi_info(path, &w, &h, &comp))
        return st_fail(ST_ERR_FORMAT, "cannot read '%s': %s", path, stbi_failure_reason());
    if (w < 1 || h < 1 || w > ST_MAX_DIM || h > ST_MAX_DIM)
        return st_fail(ST_ERR_LIMIT, "cannot read '%s': size %dx%d is outside 1x1 .. %dx%d", path,
                       w, h, ST_MAX_DIM, ST_MAX_DIM);
    int is16 = stbi_is_16_bit(path);
    void *data = is16 ? (void *)stbi_load_16(path, &w, &h, &comp, 0)
                      : (void *)stbi_load(path, &w, &h, &comp, 0);
    if (!data)
        return st_fail(ST_ERR_FORMAT, "cannot read '%s': %s", path, stbi_failure_reason());
    int rc = st_image_alloc(out, w, h, comp);
    if (rc) {
        stbi_image_free(data);
        return rc;
    }
    out->bits = is16 ? 16 : 8;
    size_t n = (size_t)w * (size_t)h * (size_t)comp;
    if (is16) {
        const stbi_us *s = data;
        for (size_t i = 0; i < n; i++)
            out->px[i] = (float)s[i] / 65535.0f;
    } else {
        const stbi_uc *s = data;
        for (size_t i = 0; i < n; i++)
            out->px[i] = (float)s[i] / 255.0f;
    }
    stbi_image_free(data);
    return ST_OK;
}

static float clamp01(float v) { return v < 0.0f ? 0.0f : (v > 1.0f ? 1.0f : v); }

static void png_write_cb(png_structp png, png_bytep data, png_size_t n)
{
    st_afile *f = png_get_io_ptr(png);
    if (st_afile_write(f, data, n) != ST_OK)
        png_error(png, "write failed");
}

static void png_flush_cb(png_structp png) { (void)png; }

static const int png_color_types[5] = {0, PNG_COLOR_TYPE_GRAY, PNG_COLOR_TYPE_GRAY_ALPHA,
                                       PNG_COLOR_TYPE_RGB, PNG_COLOR_TYPE_RGB_ALPHA};

int st_png_write(const char *path, const st_image *img, int bits)
{
    if (img->nch < 1 || img->nch > 4 || (bits != 8 && bits != 16))
        return st_fail(ST_ERR_ARG, "cannot write '%s': PNG takes 1 to 4 channels of 8 or 16 bits",
                       path);
    size_t bps = (size_t)bits / 8, row_bytes = (size_t)img->w * (size_t)img->nch * bps;
    unsigned char *row = malloc(row_bytes);
    if (!row)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    st_afile f;
    int rc = st_afile_open(&f, path);
    if (rc) {
        free(row);
        return rc;
    }
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    if (!png || !info) {
        png_destroy_write_struct(&png, &info);
        st_afile_abort(&f);
        free(row);
        return st_fail(ST_ERR_NOMEM, "out of memory");
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        int failed = f.failed;
        st_afile_abort(&f);
        free(row);
        return st_fail(ST_ERR_IO, "cannot write '%s': %s", path,
                       failed ? strerror(failed) : "PNG encoder error");
    }
    png_set_write_fn(png, &f, png_write_cb, png_flush_cb);
    png_set_IHDR(png, info, (png_uint_32)img->w, (png_uint_32)img->h, bits,
                 png_color_types[img->nch], PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (int y = 0; y < img->h; y++) {
        const float *src = img->px + (size_t)y * (size_t)img->w * (size_t)img->nch;
        for (size_t i = 0; i < (size_t)img->w * (size_t)img->nch; i++) {
            float v = clamp01(src[i]);
            if (bits == 16) {
                unsigned q = (unsigned)(v * 65535.0f + 0.5f);
                row[2 * i] = (unsigned char)(q >> 8); /* PNG is big-endian */
                row[2 * i + 1] = (unsigned char)(q & 0xff);
            } else {
                row[i] = (unsigned char)(v * 255.0f + 0.5f);
            }
        }
        png_write_row(png, row);
    }
    png_write_end(png, NULL);
    png_destroy_write_struct(&png, &info);
    free(row);
    return st_afile_commit(&f);
}

static void stb_write_cb(void *ctx, void *data, int size)
{
    st_afile_write(ctx, data, (size_t)size); /* a failure is kept in f->failed */
}

int st_tga_write(const char *path, const st_image *img)
{
    if (img->nch < 1 || img->nch > 4)
        return st_fail(ST_ERR_ARG, "cannot write '%s': TGA takes 1 to 4 channels", path);
    size_t n = (size_t)img->w * (size_t)img->h * (size_t)img->nch;
    unsigned char *q = malloc(n);
    if (!q)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    for (size_t i = 0; i < n; i++)
        q[i] = (unsigned char)(clamp01(img->px[i]) * 255.0f + 0.5f);
    st_afile f;
    int rc = st_afile_open(&f, path);
    if (rc) {
        free(q);
        return rc;
    }
    stbi_write_tga_with_rle = 0;
    int ok = stbi_write_tga_to_func(stb_write_cb, &f, img->w, img->h, img->nch, q);
    free(q);
    if (!ok && !f.failed) {
        st_afile_abort(&f);
        return st_fail(ST_ERR_IO, "cannot write '%s': TGA encoder error", path);
    }
    return st_afile_commit(&f);
}
