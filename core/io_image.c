/* PNG, TGA, BMP and JPEG: read through stb_image; PNG and TGA written
 * through libpng and stb_image_write. */
#include <errno.h>
#include <png.h>
#include <setjmp.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "stb_image.h"
#include "stb_image_write.h"

#include "afile.h"
#include "io.h"
#include "alloc.h"
#include "result.h"

static uint32_t le16(const unsigned char *p) { return (uint32_t)p[0] | (uint32_t)p[1] << 8; }
static uint32_t le32(const unsigned char *p) { return le16(p) | le16(p + 2) << 16; }

/* stb_image reads past the end of a short BMP, TGA or JPEG as zeros; the
 * bytes those formats' headers promise are checked here first. */
static const char *truncated(const unsigned char *b, size_t n)
{
    if (n >= 8 && !memcmp(b, "\x89PNG", 4))
        return NULL; /* stb checks PNG's own lengths and checksums */
    if (n >= 3 && b[0] == 0xff && b[1] == 0xd8 && b[2] == 0xff) {
        for (size_t i = n - 1; i >= 3; i--)
            if (b[i - 1] == 0xff && b[i] == 0xd9)
                return NULL;
        return "the JPEG has no end marker (truncated)";
    }
    if (n >= 2 && b[0] == 'B' && b[1] == 'M') {
        if (n < 30)
            return "the BMP header is cut short";
        uint32_t dib = le32(b + 14);
        uint64_t w = 0, h = 0, bpp = 0, comp = 0;
        if (dib == 12) {
            w = le16(b + 18), h = le16(b + 20), bpp = le16(b + 24);
        } else if (dib >= 40 && n >= 34) {
            int32_t sw = (int32_t)le32(b + 18), sh = (int32_t)le32(b + 22);
            w = (uint64_t)(sw < 0 ? -(int64_t)sw : sw), h = (uint64_t)(sh < 0 ? -(int64_t)sh : sh);
            bpp = le16(b + 28), comp = le32(b + 30);
        }
        uint64_t row = (bpp * w + 31) / 32 * 4;
        if ((comp == 0 || comp == 3) && le32(b + 10) + row * h > n)
            return "the BMP ends before its pixels do (truncated)";
        return NULL;
    }
    /* TGA has no magic: anything else stb takes for one is checked as one */
    if (n < 18)
        return NULL;
    uint64_t w = le16(b + 12), h = le16(b + 14), ppb = ((uint64_t)b[16] + 7) / 8;
    uint64_t pos = 18 + (uint64_t)b[0] + (b[1] ? le16(b + 5) * (((uint64_t)b[7] + 7) / 8) : 0);
    int type = b[2];
    if (type >= 1 && type <= 3)
        return pos + w * h * ppb > n ? "the TGA ends before its pixels do (truncated)" : NULL;
    if (type >= 9 && type <= 11) {
        for (uint64_t count = 0; count < w * h;) {
            if (pos >= n)
                return "the TGA's run-length data ends early (truncated)";
            unsigned hdr = b[pos++];
            uint64_t k = (hdr & 0x7f) + 1u;
            pos += hdr & 0x80 ? ppb : k * ppb;
            count += k;
        }
        return pos > n ? "the TGA's run-length data ends early (truncated)" : NULL;
    }
    return NULL;
}

/* stb_image's reason, in words a user can act on. */
static const char *stb_reason(void)
{
    static const struct {
        const char *stb, *says;
    } words[] = {
        {"outofdata", "the file ends early (truncated or damaged)"},
        {"unknown image type", "not a PNG, TGA, BMP or JPEG that can be read (unknown or damaged header)"},
        {"zlib corrupt", "its compressed data is damaged"},
        {"bad png sig", "not a PNG (bad signature)"},
        {"no IDAT", "the PNG has no image data"},
        {"outofmem", "out of memory"},
        {"too large", "the image is too large"},
        {"not enough pixels", "the file ends before its pixels do (truncated)"},
        {"no SOI", "not a JPEG (no start marker)"},
        {"no SOF", "the JPEG has no frame header"},
    };
    const char *r = stbi_failure_reason();
    for (size_t i = 0; r && i < sizeof words / sizeof words[0]; i++)
        if (!strcmp(r, words[i].stb))
            return words[i].says;
    /* a PNG cut inside a chunk's type: stb names the chunk it read, as much
     * of it as came before a zero byte ("IE", "XXXX PNG chunk not known");
     * some cut files fail with no reason at all */
    if (!r || strlen(r) < 5 || strstr(r, "PNG chunk not known"))
        return "the file is damaged or cut short";
    return r;
}

static int read_all(const char *path, unsigned char **out, size_t *n)
{
    *out = NULL;
    *n = 0;
    FILE *f = fopen(path, "rb");
    if (!f)
        return st_fail(ST_ERR_NOFILE, "cannot read '%s': %s", path, strerror(errno));
    int rc = ST_OK;
    long len = fseek(f, 0, SEEK_END) == 0 ? ftell(f) : -1;
    if (len < 0 || fseek(f, 0, SEEK_SET) != 0)
        rc = st_fail(ST_ERR_NOFILE, "cannot read '%s': %s", path, strerror(errno));
    else if (len > INT32_MAX)
        rc = st_fail(ST_ERR_LIMIT, "cannot read '%s': %ld bytes is too large for an image", path,
                     len);
    else if (!(*out = st_malloc((size_t)len + 1)))
        rc = st_fail(ST_ERR_NOMEM, "cannot read '%s': out of memory", path);
    else if (fread(*out, 1, (size_t)len, f) != (size_t)len)
        rc = st_fail(ST_ERR_NOFILE, "cannot read '%s': %s", path, strerror(errno));
    fclose(f);
    if (rc) {
        free(*out);
        *out = NULL;
    }
    *n = rc ? 0 : (size_t)len;
    return rc;
}

int st_stb_read(const char *path, st_image *out)
{
    memset(out, 0, sizeof *out);
    int checked = st_check_input(path);
    if (checked)
        return checked;
    unsigned char *bytes;
    size_t nbytes;
    int rc = read_all(path, &bytes, &nbytes);
    if (rc)
        return rc;
    int w, h, comp, len = (int)nbytes;
    const char *cut;
    void *data = NULL;
    /* the header alone first: the size is checked before any pixel memory */
    if (!stbi_info_from_memory(bytes, len, &w, &h, &comp)) {
        rc = st_fail(ST_ERR_FORMAT, "cannot read '%s': %s", path, stb_reason());
    } else if (w < 1 || h < 1 || w > ST_MAX_DIM || h > ST_MAX_DIM) {
        rc = st_fail(ST_ERR_LIMIT, "cannot read '%s': size %dx%d is outside 1x1 .. %dx%d", path,
                     w, h, ST_MAX_DIM, ST_MAX_DIM);
    } else if ((cut = truncated(bytes, nbytes))) {
        rc = st_fail(ST_ERR_FORMAT, "cannot read '%s': %s", path, cut);
    }
    int is16 = !rc && stbi_is_16_bit_from_memory(bytes, len);
    /* a grey PNG of 1, 2 or 4 bits, which stb widens to 8 (code x 255 /
     * (2^bits - 1), the same height): said as the file has it */
    int png_bits = nbytes > 25 && !memcmp(bytes, "\x89PNG", 4) && bytes[25] == 0 && bytes[24] < 8
                       ? bytes[24]
                       : 0;
    if (!rc) {
        data = is16 ? (void *)stbi_load_16_from_memory(bytes, len, &w, &h, &comp, 0)
                    : (void *)stbi_load_from_memory(bytes, len, &w, &h, &comp, 0);
        if (!data)
            rc = st_fail(ST_ERR_FORMAT, "cannot read '%s': %s", path, stb_reason());
    }
    free(bytes);
    if (!rc)
        rc = st_image_alloc(out, w, h, comp);
    if (rc) {
        stbi_image_free(data);
        return rc;
    }
    out->bits = is16 ? 16 : 8;
    out->unit = is16 ? 65535.0 : 255.0;
    snprintf(out->sample, sizeof out->sample, "%d-bit", png_bits ? png_bits : out->bits);
    st_image_name_layout(out);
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

static unsigned char quantize8(float v) { return (unsigned char)(clamp01(v) * 255.0f + 0.5f); }

/* Row y of a PNG as stored: samples in [0,1] at 8 or 16 bits, big-endian. */
static void png_make_row(const st_image *img, int y, int bits, unsigned char *row)
{
    const float *src = img->px + (size_t)y * (size_t)img->w * (size_t)img->nch;
    for (size_t i = 0; i < (size_t)img->w * (size_t)img->nch; i++) {
        float v = clamp01(src[i]);
        if (bits == 16) {
            unsigned q = st_code16(v);
            row[2 * i] = (unsigned char)(q >> 8);
            row[2 * i + 1] = (unsigned char)(q & 0xff);
        } else {
            row[i] = (unsigned char)(v * 255.0f + 0.5f);
        }
    }
}

static void png_write_cb(png_structp png, png_bytep data, png_size_t n)
{
    st_afile *f = png_get_io_ptr(png);
    if (st_afile_write(f, data, n) != ST_OK)
        png_error(png, "write failed");
}

static void png_flush_cb(png_structp png) { (void)png; }

static png_voidp png_alloc(png_structp png, png_alloc_size_t n)
{
    (void)png;
    return st_malloc(n);
}

static void png_release(png_structp png, png_voidp p)
{
    (void)png;
    free(p);
}

static const int png_color_types[5] = {0, PNG_COLOR_TYPE_GRAY, PNG_COLOR_TYPE_GRAY_ALPHA,
                                       PNG_COLOR_TYPE_RGB, PNG_COLOR_TYPE_RGB_ALPHA};

typedef struct png_check {
    const st_image *img;
    int bits;
} png_check;

/* Reads the written PNG back through libpng, row by row, and compares every
 * stored sample with the row the writer made. */
static int png_check_file(const char *tmp, void *user)
{
    const png_check *c = user;
    const st_image *img = c->img;
    size_t row_bytes = (size_t)img->w * (size_t)img->nch * (size_t)(c->bits / 8);
    unsigned char *want = st_malloc(row_bytes), *got = st_malloc(row_bytes);
    FILE *fp = fopen(tmp, "rb");
    png_structp png = NULL;
    png_infop info = NULL;
    int rc = ST_OK;
    volatile int bad_row = -1;
    if (!want || !got || !fp) {
        rc = st_fail(fp ? ST_ERR_NOMEM : ST_ERR_IO, "the file cannot be read back");
        goto done;
    }
    png = png_create_read_struct_2(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL, NULL, png_alloc,
                                   png_release);
    info = png ? png_create_info_struct(png) : NULL;
    if (!png || !info) {
        rc = st_fail(ST_ERR_NOMEM, "out of memory");
        goto done;
    }
    if (setjmp(png_jmpbuf(png))) {
        rc = st_fail(ST_ERR_IO, "the file read back is not a valid PNG");
        goto done;
    }
    png_init_io(png, fp);
    png_read_info(png, info);
    if (png_get_image_width(png, info) != (png_uint_32)img->w ||
        png_get_image_height(png, info) != (png_uint_32)img->h ||
        png_get_bit_depth(png, info) != c->bits ||
        png_get_color_type(png, info) != png_color_types[img->nch] ||
        png_get_interlace_type(png, info) != PNG_INTERLACE_NONE) {
        rc = st_fail(ST_ERR_IO, "the file read back has another size or layout");
        goto done;
    }
    for (int y = 0; y < img->h && bad_row < 0; y++) {
        png_read_row(png, got, NULL);
        png_make_row(img, y, c->bits, want);
        if (memcmp(got, want, row_bytes))
            bad_row = y;
    }
    if (bad_row >= 0)
        rc = st_fail(ST_ERR_IO, "the file read back differs from what was written (row %d)",
                     bad_row);
done:
    png_destroy_read_struct(&png, &info, NULL);
    if (fp)
        fclose(fp);
    free(want);
    free(got);
    return rc;
}

int st_png_write(const char *path, const st_image *img, int bits)
{
    if (img->nch < 1 || img->nch > 4 || (bits != 8 && bits != 16))
        return st_fail(ST_ERR_ARG, "cannot write '%s': PNG takes 1 to 4 channels of 8 or 16 bits",
                       path);
    size_t bps = (size_t)bits / 8, row_bytes = (size_t)img->w * (size_t)img->nch * bps;
    unsigned char *row = st_malloc(row_bytes);
    if (!row)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    st_afile f;
    int rc = st_afile_open(&f, path);
    if (rc) {
        free(row);
        return rc;
    }
    png_structp png = png_create_write_struct_2(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL, NULL,
                                                png_alloc, png_release);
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
        png_make_row(img, y, bits, row);
        png_write_row(png, row);
    }
    png_write_end(png, NULL);
    png_destroy_write_struct(&png, &info);
    free(row);
    png_check chk = {img, bits};
    return st_afile_commit_checked(&f, png_check_file, &chk);
}

static void stb_write_cb(void *ctx, void *data, int size)
{
    st_afile_write(ctx, data, (size_t)size); /* a failure is kept in f->failed */
}

typedef struct stb_check {
    const unsigned char *px; /* w * h * nch bytes, top row first */
    int w, h, nch;
} stb_check;

/* Decodes an 8-bit file stb wrote and compares every sample. */
static int stb_check_file(const char *tmp, void *user)
{
    const stb_check *c = user;
    int w, h, comp;
    unsigned char *got = stbi_load(tmp, &w, &h, &comp, c->nch);
    if (!got)
        return st_fail(ST_ERR_IO, "the file read back is unreadable: %s", stbi_failure_reason());
    int rc = ST_OK;
    if (w != c->w || h != c->h)
        rc = st_fail(ST_ERR_IO, "the file read back is %dx%d, not %dx%d", w, h, c->w, c->h);
    else if (memcmp(got, c->px, (size_t)w * (size_t)h * (size_t)c->nch))
        rc = st_fail(ST_ERR_IO, "the file read back differs from what was written");
    stbi_image_free(got);
    return rc;
}

/* Writes 8-bit samples through stb_image_write (`tga` or PNG) atomically,
 * checked by decoding the file again. */
static int stb_write8(const char *path, int w, int h, int nch, const unsigned char *px, bool tga)
{
    st_afile f;
    int rc = st_afile_open(&f, path);
    if (rc)
        return rc;
    stbi_write_tga_with_rle = 0;
    int ok = tga ? stbi_write_tga_to_func(stb_write_cb, &f, w, h, nch, px)
                 : stbi_write_png_to_func(stb_write_cb, &f, w, h, nch, px, w * nch);
    if (!ok && !f.failed) {
        st_afile_abort(&f);
        return st_fail(ST_ERR_IO, "cannot write '%s': %s encoder error", path, tga ? "TGA" : "PNG");
    }
    stb_check chk = {px, w, h, nch};
    return st_afile_commit_checked(&f, stb_check_file, &chk);
}

int st_tga_write(const char *path, const st_image *img)
{
    if (img->nch < 1 || img->nch > 4)
        return st_fail(ST_ERR_ARG, "cannot write '%s': TGA takes 1 to 4 channels", path);
    size_t n = (size_t)img->w * (size_t)img->h * (size_t)img->nch;
    unsigned char *q = st_malloc(n);
    if (!q)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    for (size_t i = 0; i < n; i++)
        q[i] = quantize8(img->px[i]);
    int rc = stb_write8(path, img->w, img->h, img->nch, q, true);
    free(q);
    return rc;
}

/* RGBA pixels as a PNG of `comp` channels (3: RGB, 4: RGBA), top row first. */
static int png_write8(const char *path, int w, int h, const unsigned char *rgba, bool bottom_up,
                      int comp)
{
    unsigned char *out = st_malloc((size_t)w * (size_t)h * (size_t)comp);
    if (!out)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    for (int y = 0; y < h; y++) {
        const unsigned char *src = rgba + (size_t)(bottom_up ? h - 1 - y : y) * (size_t)w * 4;
        for (int x = 0; x < w; x++)
            memcpy(out + ((size_t)y * w + x) * (size_t)comp, src + (size_t)x * 4, (size_t)comp);
    }
    int rc = stb_write8(path, w, h, comp, out, false);
    free(out);
    return rc;
}

int st_png_write_rgb8(const char *path, int w, int h, const unsigned char *rgba, bool bottom_up)
{
    return png_write8(path, w, h, rgba, bottom_up, 3);
}

int st_png_write_rgba8(const char *path, int w, int h, const unsigned char *rgba, bool bottom_up)
{
    return png_write8(path, w, h, rgba, bottom_up, 4);
}
