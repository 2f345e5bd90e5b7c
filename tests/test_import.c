/* Import and export in the layouts users really have (docs/DESIGN.md section 6).
 *
 * Every file here is written by the test itself, through the libraries
 * other tools use (libtiff, stb_image_write, libpng through strata's own
 * writer) or byte by byte (TGA variants, RAW16, broken files), and the
 * heights that come in are checked against the values written. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <tiffio.h>

#include <cmocka.h>

#include "stb_image.h"
#include "stb_image_write.h"

#include "export.h"
#include "io.h"
#include "result.h"
#include "testutil.h"

static char dir[256];

static const char *path(const char *name) { return test_path(dir, name); }

/* Loads and expects success; returns the map and fills info. */
static st_map *load(const char *p, const st_load_opts *o, st_load_info *info)
{
    st_map *m = NULL;
    int rc = st_map_load(p, o, &m, info);
    if (rc)
        fail_msg("loading %s: %s", p, st_error_detail());
    assert_int_equal(st_map_validate(m), ST_OK);
    return m;
}

/* Expects the map to be the single height field h[] (one per texel): block
 * 1 = [0, h], empty where h = 0. */
static void expect_heights(const st_map *m, const float *h, float tol)
{
    for (int i = 0; i < m->w * m->h; i++) {
        float t[4];
        st_texels_get(m->px, m->ch, (size_t)i, t);
        float want = h[i];
        bool ok = want <= 0.0f ? st_texel_layers(t) == 0
                               : fabsf(t[ST_R] - want) <= tol && t[ST_G] == 0.0f && t[ST_B] == 0.0f;
        if (!ok)
            fail_msg("texel %d: want height %.9g, read (%g,%g,%g,%g)", i, want, t[0], t[1], t[2],
                     t[3]);
    }
}

static float code_to_h(unsigned code, unsigned max) { return (float)code / (float)max; }

/* ---- PNG: grey, grey + alpha, RGB, RGBA at 8 and 16 bits ---- */

/* ---- a grey PNG of fewer than 8 bits, made by hand (stb writes 8 and 16) ---- */

static uint32_t crc32_of(const unsigned char *b, size_t n)
{
    uint32_t c = 0xffffffffu;
    for (size_t i = 0; i < n; i++) {
        c ^= b[i];
        for (int k = 0; k < 8; k++)
            c = c & 1 ? 0xedb88320u ^ (c >> 1) : c >> 1;
    }
    return c ^ 0xffffffffu;
}

static size_t put_be32(unsigned char *p, uint32_t v)
{
    p[0] = (unsigned char)(v >> 24), p[1] = (unsigned char)(v >> 16);
    p[2] = (unsigned char)(v >> 8), p[3] = (unsigned char)v;
    return 4;
}

/* A chunk at out: length, type, data, CRC. Returns its size. */
static size_t put_chunk(unsigned char *out, const char *type, const unsigned char *d, size_t n)
{
    size_t at = put_be32(out, (uint32_t)n);
    memcpy(out + at, type, 4);
    if (n)
        memcpy(out + at + 4, d, n);
    at += 4 + n;
    return at + put_be32(out + at, crc32_of(out + 4, n + 4));
}

/* A w x h grey PNG of `bits` (1, 2 or 4) bits holding codes[], its pixel
 * data in one stored zlib block. Returns its size in out. */
static size_t make_low_bit_png(unsigned char *out, int w, int h, int bits, const int *codes)
{
    unsigned char raw[512] = {0}, z[600];
    size_t row = ((size_t)w * (size_t)bits + 7) / 8 + 1, n = row * (size_t)h;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            size_t bit = (size_t)x * (size_t)bits;
            raw[(size_t)y * row + 1 + bit / 8] |=
                (unsigned char)(codes[y * w + x] << (8 - bits - (int)(bit % 8)));
        }
    uint32_t a = 1, b2 = 0;
    for (size_t i = 0; i < n; i++)
        a = (a + raw[i]) % 65521u, b2 = (b2 + a) % 65521u;
    size_t zn = 0;
    z[zn++] = 0x78, z[zn++] = 0x01, z[zn++] = 0x01;
    z[zn++] = (unsigned char)n, z[zn++] = (unsigned char)(n >> 8);
    z[zn++] = (unsigned char)~n, z[zn++] = (unsigned char)(~n >> 8);
    memcpy(z + zn, raw, n);
    zn += n;
    zn += put_be32(z + zn, (b2 << 16) | a);
    unsigned char ihdr[13] = {0};
    put_be32(ihdr, (uint32_t)w);
    put_be32(ihdr + 4, (uint32_t)h);
    ihdr[8] = (unsigned char)bits; /* colour type 0: grey */
    memcpy(out, "\x89PNG\r\n\x1a\n", 8);
    size_t at = 8;
    at += put_chunk(out + at, "IHDR", ihdr, sizeof ihdr);
    at += put_chunk(out + at, "IDAT", z, zn);
    return at + put_chunk(out + at, "IEND", NULL, 0);
}

/* 1-, 2- and 4-bit grey: said as the file has it, each code read as
 * code / (2^bits - 1). */
static void test_png_low_bit_grey(void **state)
{
    (void)state;
    rng r = {4};
    for (int bits = 1; bits <= 4; bits *= 2) {
        int w = 7, h = 5, codes[35];
        float want[35];
        for (int i = 0; i < w * h; i++) {
            codes[i] = rng_int(&r, 0, (1 << bits) - 1);
            want[i] = (float)codes[i] / (float)((1 << bits) - 1);
        }
        unsigned char file[1024];
        write_bytes(path("low.png"), file, make_low_bit_png(file, w, h, bits, codes));
        st_load_info info;
        st_map *m = load(path("low.png"), NULL, &info);
        char said[32];
        snprintf(said, sizeof said, "%d-bit grey", bits);
        if (!strstr(info.how, said))
            fail_msg("%d-bit PNG: '%s'", bits, info.how);
        expect_heights(m, want, 1e-6f);
        st_map_destroy(&m);
    }
}

static void test_png_grey_layouts(void **state)
{
    (void)state;
    rng r = {11};
    for (int trial = 0; trial < 24; trial++) {
        int w = rng_int(&r, 1, 40), h = rng_int(&r, 1, 30), nch = 1 + trial % 4;
        int bits = trial / 4 % 2 ? 16 : 8;
        unsigned max = bits == 16 ? 65535u : 255u;
        bool opaque = trial / 8 % 2;
        st_image img;
        assert_int_equal(st_image_alloc(&img, w, h, nch), ST_OK);
        float *want = malloc(sizeof(float) * (size_t)(w * h));
        for (int i = 0; i < w * h; i++) {
            unsigned code = rng_int(&r, 0, 9) == 0 ? 0u : (unsigned)rng_int(&r, 0, (int)max);
            want[i] = code_to_h(code, max);
            for (int c = 0; c < nch; c++)
                img.px[i * nch + c] = want[i];
            if (nch == 2 || nch == 4)
                img.px[i * nch + nch - 1] = opaque ? 1.0f : rng_f(&r);
        }
        assert_int_equal(st_png_write(path("grey.png"), &img, bits), ST_OK);
        st_image_free(&img);
        st_load_info info;
        st_map *m = load(path("grey.png"), NULL, &info);
        assert_true(info.single_channel);
        assert_string_equal(info.format, "png");
        assert_non_null(strstr(info.how, "one height field"));
        if ((nch == 2 || nch == 4) && !opaque && !strstr(info.how, "alpha ignored"))
            fail_msg("%d channels: %s", nch, info.how);
        expect_heights(m, want, 0.0f);
        st_map_destroy(&m);
        free(want);
    }
}

/* ---- normal + height, the parallax-occlusion layout ---- */

/* A height field, its normals in RGB and itself in A, quantized to 8 bits
 * as tools store them. */
static void normal_height_rgba(int w, int h, unsigned char *px, float *height)
{
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            float hv = 0.5f + 0.4f * sinf(0.3f * (float)x) * cosf(0.2f * (float)y);
            float gx = 0.12f * cosf(0.3f * (float)x) * cosf(0.2f * (float)y);
            float gy = -0.08f * sinf(0.3f * (float)x) * sinf(0.2f * (float)y);
            float n[3] = {-gx, -gy, 1.0f}, len = sqrtf(n[0] * n[0] + n[1] * n[1] + 1.0f);
            unsigned char *p = px + ((size_t)y * (size_t)w + (size_t)x) * 4;
            for (int c = 0; c < 3; c++)
                p[c] = (unsigned char)lroundf((n[c] / len * 0.5f + 0.5f) * 255.0f);
            p[3] = (unsigned char)lroundf(hv * 255.0f);
            height[(size_t)y * (size_t)w + (size_t)x] = code_to_h(p[3], 255);
        }
}

/* A TGA written byte by byte: uncompressed or RLE, bottom-left or top-left
 * origin, grey (1 byte) or BGRA (4 bytes) pixels given top row first. */
static size_t make_tga(unsigned char *out, int w, int h, int nch, const unsigned char *px, bool rle,
                       bool top_left)
{
    unsigned char *o = out;
    unsigned char hdr[18] = {0};
    hdr[2] = (unsigned char)((nch == 1 ? 3 : 2) + (rle ? 8 : 0));
    hdr[12] = (unsigned char)(w & 0xff), hdr[13] = (unsigned char)(w >> 8);
    hdr[14] = (unsigned char)(h & 0xff), hdr[15] = (unsigned char)(h >> 8);
    hdr[16] = (unsigned char)(nch * 8);
    hdr[17] = (unsigned char)((nch == 4 ? 8 : 0) | (top_left ? 0x20 : 0));
    memcpy(o, hdr, 18);
    o += 18;
    for (int row = 0; row < h; row++) {
        int y = top_left ? row : h - 1 - row;
        const unsigned char *src = px + (size_t)y * (size_t)w * (size_t)nch;
        unsigned char pix[128][4];
        for (int x = 0; x < w;) {
            int n = 0;
            for (; n < 128 && x + n < w; n++) {
                const unsigned char *s = src + (size_t)(x + n) * (size_t)nch;
                if (nch == 1)
                    pix[n][0] = s[0];
                else
                    pix[n][0] = s[2], pix[n][1] = s[1], pix[n][2] = s[0], pix[n][3] = s[3];
            }
            if (!rle) {
                for (int i = 0; i < n; i++, o += nch)
                    memcpy(o, pix[i], (size_t)nch);
                x += n;
                continue;
            }
            int run = 1;
            while (run < n && !memcmp(pix[run], pix[0], (size_t)nch))
                run++;
            if (run > 1) {
                *o++ = (unsigned char)(0x80 | (run - 1));
                memcpy(o, pix[0], (size_t)nch);
                o += nch;
                x += run;
            } else {
                int raw = 1;
                while (raw < n && memcmp(pix[raw], pix[raw - 1], (size_t)nch))
                    raw++;
                *o++ = (unsigned char)(raw - 1);
                for (int i = 0; i < raw; i++, o += nch)
                    memcpy(o, pix[i], (size_t)nch);
                x += raw;
            }
        }
    }
    return (size_t)(o - out);
}

static void test_normal_height_tga(void **state)
{
    (void)state;
    const int w = 48, h = 40;
    unsigned char px[48 * 40 * 4], file[18 + 48 * 40 * 5];
    float height[48 * 40];
    normal_height_rgba(w, h, px, height);
    for (int variant = 0; variant < 4; variant++) {
        bool rle = variant & 1, top_left = variant & 2;
        write_bytes(path("nh.tga"), file, make_tga(file, w, h, 4, px, rle, top_left));
        /* without --channel: four layers, and a note naming --channel A */
        st_load_info info;
        st_map *m = load(path("nh.tga"), NULL, &info);
        assert_false(info.single_channel);
        assert_non_null(strstr(info.how, "--channel A"));
        assert_true(info.canonicalized > 0);
        st_map_destroy(&m);
        /* with it: the height in A, texel for texel */
        st_load_opts o = {.channel = "A"};
        m = load(path("nh.tga"), &o, &info);
        assert_true(info.single_channel);
        assert_int_equal(info.canonicalized, 0);
        expect_heights(m, height, 0.0f);
        st_map_destroy(&m);
        /* a grey TGA in the same variant */
        unsigned char grey[48 * 40];
        for (int i = 0; i < w * h; i++)
            grey[i] = px[i * 4 + 3];
        write_bytes(path("g.tga"), file, make_tga(file, w, h, 1, grey, rle, top_left));
        m = load(path("g.tga"), NULL, &info);
        expect_heights(m, height, 0.0f);
        st_map_destroy(&m);
    }
    /* the normals alone, as RGB: no height to read */
    unsigned char rgb[48 * 40 * 3];
    for (int i = 0; i < w * h; i++)
        memcpy(rgb + i * 3, px + i * 4, 3);
    assert_true(stbi_write_png(path("n.png"), w, h, 3, rgb, w * 3));
    st_map *m = NULL;
    assert_int_equal(st_map_load(path("n.png"), NULL, &m, NULL), ST_ERR_FORMAT);
    assert_non_null(strstr(st_error_detail(), "unit normals"));
    st_load_opts o = {.channel = "B"};
    m = load(path("n.png"), &o, NULL);
    assert_float_equal(m->px[ST_R], code_to_h(rgb[2], 255), 0.0f);
    st_map_destroy(&m);
}

/* ---- 16-bit DEM with the sea at zero ---- */

static void test_png16_dem_with_zeros(void **state)
{
    (void)state;
    const int w = 64, h = 48;
    st_image img;
    assert_int_equal(st_image_alloc(&img, w, h, 1), ST_OK);
    float want[64 * 48];
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            float d = hypotf((float)x - 30.0f, (float)y - 20.0f);
            unsigned code = d > 18.0f ? 0u : (unsigned)(65535.0f * (1.0f - d / 18.0f) * 0.8f) + 1;
            want[y * w + x] = code_to_h(code, 65535);
            img.px[y * w + x] = want[y * w + x];
        }
    assert_int_equal(st_png_write(path("dem.png"), &img, 16), ST_OK);
    st_image_free(&img);
    st_load_info info;
    st_map *m = load(path("dem.png"), NULL, &info);
    expect_heights(m, want, 0.0f);
    st_map_stats s;
    st_map_stats_compute(m, &s);
    assert_true(s.layers0 > 0 && s.layers2 > 0 && s.heightfield);
    st_map_destroy(&m);
}

/* ---- BMP and JPEG through stb ---- */

static void test_bmp_and_jpeg(void **state)
{
    (void)state;
    const int w = 33, h = 17;
    unsigned char grey[33 * 17], rgb[33 * 17 * 3];
    float want[33 * 17], luma[33 * 17];
    for (int i = 0; i < w * h; i++) {
        grey[i] = (unsigned char)((i * 37) % 256);
        want[i] = code_to_h(grey[i], 255);
        rgb[i * 3] = grey[i], rgb[i * 3 + 1] = (unsigned char)(255 - grey[i]), rgb[i * 3 + 2] = 90;
        luma[i] = 0.2126f * code_to_h(rgb[i * 3], 255) + 0.7152f * code_to_h(rgb[i * 3 + 1], 255) +
                  0.0722f * code_to_h(90, 255);
    }
    /* BMP: grey saved as 24-bit RGB */
    assert_true(stbi_write_bmp(path("g.bmp"), w, h, 1, grey));
    st_load_info info;
    st_map *m = load(path("g.bmp"), NULL, &info);
    assert_string_equal(info.format, "bmp");
    assert_non_null(strstr(info.how, "R = G = B"));
    expect_heights(m, want, 0.0f);
    st_map_destroy(&m);
    /* colour BMP: its luminance */
    assert_true(stbi_write_bmp(path("c.bmp"), w, h, 3, rgb));
    m = load(path("c.bmp"), NULL, &info);
    assert_non_null(strstr(info.how, "luminance"));
    expect_heights(m, luma, 1e-6f);
    st_map_destroy(&m);
    /* --channel G of it */
    st_load_opts o = {.channel = "g"};
    m = load(path("c.bmp"), &o, &info);
    for (int i = 0; i < w * h; i++)
        want[i] = code_to_h(rgb[i * 3 + 1], 255);
    expect_heights(m, want, 0.0f);
    st_map_destroy(&m);
    /* JPEG: lossy, so near the values written; a smooth ramp keeps it close */
    for (int i = 0; i < w * h; i++) {
        grey[i] = (unsigned char)(40 + (i % w) * 5);
        want[i] = code_to_h(grey[i], 255);
    }
    assert_true(stbi_write_jpg(path("g.jpg"), w, h, 1, grey, 100));
    m = load(path("g.jpg"), NULL, &info);
    assert_string_equal(info.format, "jpeg");
    assert_true(info.single_channel);
    expect_heights(m, want, 12.0f / 255.0f);
    st_map_destroy(&m);
}

/* ---- TIFF through libtiff ---- */

typedef struct tiff_spec {
    uint16_t spp, bits, format, photometric, planar;
    bool tiled;
    const char *nodata; /* GDAL_NODATA, or NULL */
    bool geo;           /* write GeoTIFF tags */
} tiff_spec;

/* Writes w x h pixels of spp samples given as doubles (already in the
 * sample's own values). */
static void write_tiff(const char *p, int w, int h, const tiff_spec *s, const double *v)
{
    st_tiff_register_tags();
    TIFF *t = TIFFOpen(p, "w");
    assert_non_null(t);
    TIFFSetField(t, TIFFTAG_IMAGEWIDTH, (uint32_t)w);
    TIFFSetField(t, TIFFTAG_IMAGELENGTH, (uint32_t)h);
    TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, s->spp);
    TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, s->bits);
    TIFFSetField(t, TIFFTAG_SAMPLEFORMAT, s->format);
    TIFFSetField(t, TIFFTAG_PHOTOMETRIC, s->photometric);
    TIFFSetField(t, TIFFTAG_PLANARCONFIG, s->planar);
    TIFFSetField(t, TIFFTAG_COMPRESSION, COMPRESSION_ADOBE_DEFLATE);
    if (s->spp == 2 || s->spp == 4) {
        uint16_t extra = EXTRASAMPLE_UNASSALPHA;
        TIFFSetField(t, TIFFTAG_EXTRASAMPLES, 1, &extra);
    }
    if (s->nodata)
        TIFFSetField(t, 42113, s->nodata);
    static uint16_t map[3][256];
    if (s->photometric == PHOTOMETRIC_PALETTE)
        TIFFSetField(t, TIFFTAG_COLORMAP, map[0], map[1], map[2]);
    if (s->geo) {
        double tie[6] = {0, 0, 0, 500000.0, 4100000.0, 0}, scale[3] = {30, 30, 0};
        uint16_t keys[8] = {1, 1, 0, 1, 1024, 0, 1, 1};
        TIFFSetField(t, 33922, 6, tie);
        TIFFSetField(t, 33550, 3, scale);
        TIFFSetField(t, 34735, 8, keys);
    }
    size_t bps = s->bits / 8u;
    int tw = 16, th = 16;
    if (s->tiled) {
        TIFFSetField(t, TIFFTAG_TILEWIDTH, (uint32_t)tw);
        TIFFSetField(t, TIFFTAG_TILELENGTH, (uint32_t)th);
    } else {
        TIFFSetField(t, TIFFTAG_ROWSPERSTRIP, (uint32_t)3);
    }
    bool contig = s->planar == PLANARCONFIG_CONTIG;
    int planes = contig ? 1 : s->spp, per = contig ? s->spp : 1;
    int bw = s->tiled ? tw : w, bh = s->tiled ? th : 1;
    unsigned char *buf = calloc((size_t)bw * (size_t)bh * (size_t)per, bps);
    for (int pl = 0; pl < planes; pl++)
        for (int y0 = 0; y0 < h; y0 += bh)
            for (int x0 = 0; x0 < w; x0 += bw) {
                memset(buf, 0, (size_t)bw * (size_t)bh * (size_t)per * bps);
                for (int y = 0; y < bh && y0 + y < h; y++)
                    for (int x = 0; x < bw && x0 + x < w; x++)
                        for (int c = 0; c < per; c++) {
                            int sc = contig ? c : pl;
                            double d = v[((size_t)(y0 + y) * (size_t)w + (size_t)(x0 + x)) *
                                             s->spp + (size_t)sc];
                            unsigned char *o = buf + (((size_t)y * (size_t)bw + (size_t)x) *
                                                          (size_t)per + (size_t)c) * bps;
                            if (s->format == SAMPLEFORMAT_IEEEFP && s->bits == 32) {
                                float f = (float)d;
                                memcpy(o, &f, 4);
                            } else if (s->format == SAMPLEFORMAT_IEEEFP) {
                                memcpy(o, &d, 8);
                            } else if (s->bits == 8) {
                                *o = (unsigned char)(int)d;
                            } else if (s->bits == 16) {
                                uint16_t u = (uint16_t)(int32_t)d;
                                memcpy(o, &u, 2);
                            } else {
                                uint32_t u = (uint32_t)(int64_t)d;
                                memcpy(o, &u, 4);
                            }
                        }
                if (s->tiled)
                    assert_true(TIFFWriteTile(t, buf, (uint32_t)x0, (uint32_t)y0, 0,
                                              (uint16_t)pl) >= 0);
                else
                    assert_true(TIFFWriteScanline(t, buf, (uint32_t)y0, (uint16_t)pl) >= 0);
            }
    free(buf);
    TIFFClose(t);
}

static void test_tiff_layouts(void **state)
{
    (void)state;
    const int w = 37, h = 29;
    double *v = malloc(sizeof(double) * w * h * 4);
    float *want = malloc(sizeof(float) * w * h);
    const tiff_spec specs[] = {
        {1, 16, SAMPLEFORMAT_UINT, PHOTOMETRIC_MINISBLACK, PLANARCONFIG_CONTIG, false, NULL, false},
        {1, 8, SAMPLEFORMAT_UINT, PHOTOMETRIC_MINISBLACK, PLANARCONFIG_CONTIG, true, NULL, false},
        {1, 32, SAMPLEFORMAT_IEEEFP, PHOTOMETRIC_MINISBLACK, PLANARCONFIG_CONTIG, true, NULL, true},
        {1, 64, SAMPLEFORMAT_IEEEFP, PHOTOMETRIC_MINISBLACK, PLANARCONFIG_CONTIG, false, NULL, false},
        {2, 16, SAMPLEFORMAT_UINT, PHOTOMETRIC_MINISBLACK, PLANARCONFIG_SEPARATE, false, NULL, false},
        {3, 16, SAMPLEFORMAT_UINT, PHOTOMETRIC_RGB, PLANARCONFIG_SEPARATE, true, NULL, false},
        {4, 8, SAMPLEFORMAT_UINT, PHOTOMETRIC_RGB, PLANARCONFIG_CONTIG, false, NULL, false},
        {1, 16, SAMPLEFORMAT_UINT, PHOTOMETRIC_MINISWHITE, PLANARCONFIG_CONTIG, false, NULL, false},
        {1, 32, SAMPLEFORMAT_UINT, PHOTOMETRIC_MINISBLACK, PLANARCONFIG_CONTIG, false, NULL, false},
    };
    rng r = {5};
    for (size_t k = 0; k < sizeof specs / sizeof specs[0]; k++) {
        const tiff_spec *s = &specs[k];
        bool fp = s->format == SAMPLEFORMAT_IEEEFP;
        double max = fp ? 1.0 : ldexp(1.0, s->bits) - 1.0;
        for (int i = 0; i < w * h; i++) {
            double code = fp ? (double)rng_f(&r) : floor((double)rng_f(&r) * max);
            if (rng_int(&r, 0, 7) == 0)
                code = 0.0;
            for (int c = 0; c < s->spp; c++)
                v[i * s->spp + c] = code; /* grey, whatever the layout */
            if (s->spp == 2 || s->spp == 4)
                v[i * s->spp + s->spp - 1] = max;
            double hv = fp ? (double)(float)code : code / max;
            if (s->photometric == PHOTOMETRIC_MINISWHITE)
                hv = 1.0 - (double)(float)(code / max);
            want[i] = (float)hv;
        }
        write_tiff(path("t.tif"), w, h, s, v);
        st_load_info info;
        st_map *m = load(path("t.tif"), NULL, &info);
        assert_string_equal(info.format, "tiff");
        assert_true(info.single_channel);
        if (s->geo)
            assert_non_null(strstr(info.how, "GeoTIFF tags ModelTiepoint, ModelPixelScale, "
                                             "GeoKeyDirectory kept with the map, not "
                                             "interpreted"));
        expect_heights(m, want, s->bits == 32 && !fp ? 1e-7f : 0.0f);
        st_map_destroy(&m);
    }
    /* a signed 16-bit DEM in metres with a no-data value: an error naming
     * the range, then normalized with the range kept */
    tiff_spec dem = {1, 16, SAMPLEFORMAT_INT, PHOTOMETRIC_MINISBLACK, PLANARCONFIG_CONTIG, false,
                     "-32768", true};
    size_t nodata = 0;
    double lo = 1e9, hi = -1e9;
    for (int i = 0; i < w * h; i++) {
        v[i] = i % 11 == 0 ? -32768.0 : (double)(-40 + (i * 13) % 1200);
        nodata += i % 11 == 0;
        if (i % 11) {
            lo = fmin(lo, v[i]);
            hi = fmax(hi, v[i]);
        }
    }
    char range[64];
    snprintf(range, sizeof range, "[%g, %g]", lo, hi);
    write_tiff(path("dem.tif"), w, h, &dem, v);
    st_map *m = NULL;
    assert_int_equal(st_map_load(path("dem.tif"), NULL, &m, NULL), ST_ERR_VALUE);
    if (!strstr(st_error_detail(), range))
        fail_msg("%s", st_error_detail());
    assert_non_null(strstr(st_error_detail(), "--normalize"));
    st_load_opts o = {.normalize = true};
    st_load_info info;
    m = load(path("dem.tif"), &o, &info);
    assert_int_equal(info.nodata, nodata);
    assert_true(m->units.set && m->units.at0 == lo && m->units.at1 == hi);
    for (int i = 0; i < w * h; i++)
        want[i] = i % 11 == 0 ? 0.0f : (float)((v[i] - lo) / (hi - lo));
    expect_heights(m, want, 1e-7f);
    st_map_destroy(&m);
    free(v);
    free(want);
}

/* ---- RAW16 ---- */

static void test_raw16(void **state)
{
    (void)state;
    rng r = {9};
    for (int trial = 0; trial < 12; trial++) {
        int w = rng_int(&r, 1, 50), h = trial % 2 ? w : rng_int(&r, 1, 50);
        size_t n = (size_t)w * (size_t)h;
        unsigned char *b = malloc(n * 2);
        float *want = malloc(n * sizeof(float));
        for (size_t i = 0; i < n; i++) {
            unsigned code = rng_int(&r, 0, 5) == 0 ? 0u : (unsigned)rng_int(&r, 0, 65535);
            b[2 * i] = (unsigned char)(code & 0xff);
            b[2 * i + 1] = (unsigned char)(code >> 8);
            want[i] = code_to_h(code, 65535);
        }
        write_bytes(path("h.r16"), b, n * 2);
        st_load_opts o = {.raw_size = {w, h}};
        st_map *m = load(path("h.r16"), w == h ? NULL : &o, NULL);
        assert_int_equal(m->w, w);
        assert_int_equal(m->h, h);
        expect_heights(m, want, 0.0f);
        /* written back byte for byte */
        size_t dropped;
        assert_int_equal(st_export_height(path("back.raw"), m,
                                          &(st_height_opts){.half = false, .source_units = false},
                                          &dropped),
                         ST_OK);
        assert_int_equal(dropped, 0);
        unsigned char *got;
        assert_int_equal(read_bytes(path("back.raw"), &got), n * 2);
        assert_memory_equal(got, b, n * 2);
        free(got);
        st_map_destroy(&m);
        free(b);
        free(want);
    }
    /* lengths that fit no square, or not the size given */
    unsigned char z[26] = {0};
    st_map *m = NULL;
    write_bytes(path("bad.r16"), z, 26);
    assert_int_equal(st_map_load(path("bad.r16"), NULL, &m, NULL), ST_ERR_FORMAT);
    assert_non_null(strstr(st_error_detail(), "--size"));
    write_bytes(path("odd.raw"), z, 9);
    assert_int_equal(st_map_load(path("odd.raw"), NULL, &m, NULL), ST_ERR_FORMAT);
    write_bytes(path("sq.raw"), z, 18);
    st_load_opts o = {.raw_size = {4, 2}};
    assert_int_equal(st_map_load(path("sq.raw"), &o, &m, NULL), ST_ERR_FORMAT);
    assert_non_null(strstr(st_error_detail(), "a 4x2 RAW16 map is 16"));
    write_bytes(path("empty.r16"), z, 0);
    assert_int_equal(st_map_load(path("empty.r16"), NULL, &m, NULL), ST_ERR_FORMAT);
    assert_null(m);
}

/* ---- EXR: any channel, by name ---- */

static void test_exr_channels(void **state)
{
    (void)state;
    const int w = 21, h = 13;
    st_image img;
    assert_int_equal(st_image_alloc(&img, w, h, 1), ST_OK);
    snprintf(img.names[0], sizeof img.names[0], "G");
    float want[21 * 13];
    for (int i = 0; i < w * h; i++)
        want[i] = img.px[i] = (float)(i % 17) / 16.0f;
    assert_int_equal(st_exr_write(path("g.exr"), &img, ST_EXR_HALF), ST_OK);
    st_image_free(&img);
    st_load_info info;
    st_map *m = load(path("g.exr"), NULL, &info);
    assert_true(info.single_channel);
    assert_false(info.native);
    expect_heights(m, want, 0.0f);
    st_map_destroy(&m);
    /* several named channels: Y is found; any other is asked for */
    assert_int_equal(st_image_alloc(&img, w, h, 3), ST_OK);
    const char *names[3] = {"height", "mask", "Y"};
    for (int c = 0; c < 3; c++)
        snprintf(img.names[c], sizeof img.names[c], "%s", names[c]);
    for (int i = 0; i < w * h; i++) {
        img.px[i * 3] = want[i];
        img.px[i * 3 + 1] = 1.0f;
        img.px[i * 3 + 2] = 0.5f * want[i];
    }
    assert_int_equal(st_exr_write(path("named.exr"), &img, ST_EXR_FLOAT), ST_OK);
    st_image_free(&img);
    m = load(path("named.exr"), NULL, &info);
    assert_non_null(strstr(info.how, "channel Y"));
    float half_want[21 * 13];
    for (int i = 0; i < w * h; i++)
        half_want[i] = 0.5f * want[i];
    expect_heights(m, half_want, 0.0f);
    st_map_destroy(&m);
    st_load_opts o = {.channel = "height"};
    m = load(path("named.exr"), &o, &info);
    expect_heights(m, want, 0.0f);
    st_map_destroy(&m);
    o.channel = "depth";
    assert_int_equal(st_map_load(path("named.exr"), &o, &m, NULL), ST_ERR_FORMAT);
    assert_non_null(strstr(st_error_detail(), "it has Y, height, mask"));
    /* --channel Y of a colour EXR without a Y: its luminance, as for images */
    assert_int_equal(st_image_alloc(&img, w, h, 3), ST_OK);
    for (int c = 0; c < 3; c++)
        snprintf(img.names[c], sizeof img.names[c], "%c", "BGR"[c]);
    float lum[21 * 13];
    for (int i = 0; i < w * h; i++) {
        float r = want[i], g = 0.5f * want[i], bl = want[(i * 7) % (w * h)];
        img.px[i * 3] = bl;
        img.px[i * 3 + 1] = g;
        img.px[i * 3 + 2] = r;
        lum[i] = 0.2126f * r + 0.7152f * g + 0.0722f * bl;
    }
    assert_int_equal(st_exr_write(path("colour.exr"), &img, ST_EXR_FLOAT), ST_OK);
    st_image_free(&img);
    o.channel = "Y";
    m = load(path("colour.exr"), &o, &info);
    assert_non_null(strstr(info.how, "luminance"));
    expect_heights(m, lum, 0.0f);
    st_map_destroy(&m);
    o.channel = "A";
    assert_int_equal(st_map_load(path("colour.exr"), &o, &m, NULL), ST_ERR_FORMAT);
    assert_non_null(strstr(st_error_detail(), "no channel A"));
    /* images know R, G, B, A and Y only, and A only with an alpha */
    st_image grey;
    assert_int_equal(st_image_alloc(&grey, 2, 2, 1), ST_OK);
    assert_int_equal(st_png_write(path("g.png"), &grey, 8), ST_OK);
    st_image_free(&grey);
    o.channel = "A";
    assert_int_equal(st_map_load(path("g.png"), &o, &m, NULL), ST_ERR_ARG);
    o.channel = "height";
    assert_int_equal(st_map_load(path("g.png"), &o, &m, NULL), ST_ERR_ARG);
    assert_null(m);
}

/* ---- heights outside [0,1], --normalize and source units ---- */

static void test_normalize_and_source_units(void **state)
{
    (void)state;
    rng r = {21};
    for (int trial = 0; trial < 20; trial++) {
        int w = rng_int(&r, 2, 30), h = rng_int(&r, 1, 30);
        bool depth = trial % 3 == 2;
        st_image img;
        assert_int_equal(st_image_alloc(&img, w, h, 1), ST_OK);
        snprintf(img.names[0], sizeof img.names[0], "Y");
        double lo = -500.0 + 1000.0 * rng_f(&r), span = 1.0 + 3000.0 * rng_f(&r);
        for (int i = 0; i < w * h; i++)
            img.px[i] = (float)(lo + span * rng_f(&r));
        img.px[0] = (float)lo;
        img.px[1] = (float)(lo + span);
        float vlo = img.px[0], vhi = img.px[0];
        for (int i = 0; i < w * h; i++)
            vlo = fminf(vlo, img.px[i]), vhi = fmaxf(vhi, img.px[i]);
        assert_int_equal(st_exr_write(path("m.exr"), &img, ST_EXR_FLOAT), ST_OK);
        st_map *m = NULL;
        assert_int_equal(st_map_load(path("m.exr"), NULL, &m, NULL), ST_ERR_VALUE);
        st_load_opts o = {.normalize = true, .depth_convention = depth};
        m = load(path("m.exr"), &o, NULL);
        assert_true(m->units.set);
        assert_true(m->units.at0 == (depth ? vhi : vlo) && m->units.at1 == (depth ? vlo : vhi));
        /* kept through a save */
        assert_int_equal(st_map_save(path("doc.exr"), m), ST_OK);
        st_load_info info;
        st_map *back = load(path("doc.exr"), NULL, &info);
        assert_true(info.native);
        assert_true(back->units.set && back->units.at0 == m->units.at0 &&
                    back->units.at1 == m->units.at1);
        /* and written back in the file's own values */
        size_t dropped;
        assert_int_equal(st_export_height(path("src.exr"), back,
                                          &(st_height_opts){.half = false, .source_units = true},
                                          &dropped),
                         ST_OK);
        st_image out;
        assert_int_equal(st_exr_read(path("src.exr"), &out), ST_OK);
        for (int i = 0; i < w * h; i++) {
            float want = img.px[i], got = out.px[i * 4 + 3]; /* channels A,B,G,R */
            if (fabsf(got - want) > 2e-6f * span + 1e-6f * fabsf(want))
                fail_msg("texel %d: source value %.9g came back as %.9g", i, want, got);
        }
        st_image_free(&out);
        /* which says so: it reopens without --normalize, in its units, as
         * the heights it was written from */
        st_map *again = load(path("src.exr"), NULL, &info);
        assert_false(info.native);
        assert_true(again->units.set && again->units.at0 == back->units.at0 &&
                    again->units.at1 == back->units.at1);
        assert_int_equal(again->w, w);
        assert_int_equal(again->h, h);
        for (int i = 0; i < w * h; i++) {
            float t0[4], t1[4];
            st_texels_get(back->px, back->ch, (size_t)i, t0);
            st_texels_get(again->px, again->ch, (size_t)i, t1);
            for (int c = 0; c < 4; c++)
                if (fabsf(t0[c] - t1[c]) > 4e-6f)
                    fail_msg("texel %d channel %d: height %.9g came back as %.9g", i, c, t0[c],
                             t1[c]);
        }
        st_map_destroy(&again);
        st_map_destroy(&back);
        st_map_destroy(&m);
        st_image_free(&img);
    }
    /* integer codes come back exactly: PNG16 in, RAW16 out */
    const int w = 40, h = 40;
    st_image img;
    assert_int_equal(st_image_alloc(&img, w, h, 1), ST_OK);
    unsigned codes[40 * 40];
    for (int i = 0; i < w * h; i++) {
        codes[i] = 1200u + (unsigned)((i * 7919) % 2201);
        img.px[i] = code_to_h(codes[i], 65535);
    }
    assert_int_equal(st_png_write(path("dem16.png"), &img, 16), ST_OK);
    st_image_free(&img);
    st_load_opts o = {.normalize = true};
    st_map *m = load(path("dem16.png"), &o, NULL);
    assert_true(m->units.at0 == 1200.0 && m->units.at1 == 3400.0);
    size_t dropped;
    assert_int_equal(st_export_height(path("dem.r16"), m,
                                      &(st_height_opts){.half = false, .source_units = true},
                                      &dropped),
                     ST_OK);
    /* whole codes come back whole: no rounding to speak of, into any 16-bit format */
    assert_true(st_units_rounding(m, path("dem.r16"), 0) == 0.0);
    assert_true(st_units_rounding(m, path("dem.tif"), 16) == 0.0);
    assert_true(st_units_rounding(m, path("dem.png"), 0) == 0.0);
    unsigned char *b;
    assert_int_equal(read_bytes(path("dem.r16"), &b), (size_t)w * h * 2);
    for (int i = 0; i < w * h; i++)
        assert_int_equal(b[2 * i] | b[2 * i + 1] << 8, codes[i]);
    free(b);
    /* units that 8 bits cannot hold */
    assert_int_equal(st_export_height(path("dem.tga"), m,
                                      &(st_height_opts){.half = false, .source_units = true},
                                      &dropped),
                     ST_ERR_ARG);
    st_map_destroy(&m);
    /* no units kept: --units source is refused */
    m = load(path("dem16.png"), NULL, NULL);
    assert_int_equal(st_export_height(path("x.exr"), m,
                                      &(st_height_opts){.half = false, .source_units = true},
                                      &dropped),
                     ST_ERR_ARG);
    st_map_destroy(&m);
    /* a flat map has no range */
    assert_int_equal(st_image_alloc(&img, 3, 3, 1), ST_OK);
    snprintf(img.names[0], sizeof img.names[0], "Y");
    for (int i = 0; i < 9; i++)
        img.px[i] = 7.0f;
    assert_int_equal(st_exr_write(path("flat.exr"), &img, ST_EXR_FLOAT), ST_OK);
    st_image_free(&img);
    assert_int_equal(st_map_load(path("flat.exr"), &o, &m, NULL), ST_ERR_VALUE);
}

/* ---- every output format, written and read back ---- */

static void test_output_round_trips(void **state)
{
    (void)state;
    rng r = {33};
    /* the formats: k 0 and 6 exact floats, 1 half, 2, 3 and 7 four-channel
     * integer codes, 4 and 5 one channel */
    const char *exts[] = {"exr", "exr", "png", "tga", "r16", "raw", "tif", "tiff"};
    const float tol[] = {0.0f,          1.0f / 2048.0f,  0.5f / 65535.0f,
                         0.5f / 255.0f, 0.5f / 65535.0f, 0.5f / 65535.0f,
                         0.0f,          0.5f / 65535.0f};
    for (int trial = 0; trial < 80; trial++) {
        int k = trial % 8, w = rng_int(&r, 1, 67), h = rng_int(&r, 1, 64);
        st_map *m = random_map(&r, w, h, trial % 3);
        char name[32];
        snprintf(name, sizeof name, "out.%s", exts[k]);
        size_t dropped;
        st_height_opts ho = {.half = k == 1, .tiff_bits = k == 7 ? 16 : 32};
        assert_int_equal(st_export_height(path(name), m, &ho, &dropped), ST_OK);
        st_load_info info;
        st_load_opts o = {.raw_size = {w, h}};
        st_map *back = load(path(name), &o, &info);
        assert_int_equal(back->w, w);
        assert_int_equal(back->h, h);
        bool one = k == 4 || k == 5, codes = k == 2 || k == 3 || k == 7;
        size_t lost = 0;
        for (int i = 0; i < w * h; i++) {
            float a[4], b[4];
            st_texels_get(m->px, m->ch, (size_t)i, a);
            st_texels_get(back->px, back->ch, (size_t)i, b);
            lost += one && (a[ST_G] > 0.0f || a[ST_B] > 0.0f);
            int used = one ? 1 : 4;
            for (int c = 0; c < used; c++) {
                /* half and the 4-channel integer formats may merge blocks the
                 * rounding made touch; the one-channel ones keep the top
                 * surface always */
                float want = a[c], got = b[c];
                if ((codes || k == 1) && st_texel_layers(b) != st_texel_layers(a))
                    continue;
                /* half a code, and the float rounding of code / max */
                float slack = tol[k] > 0.0f ? 1e-7f : 0.0f;
                if (fabsf(want - got) > tol[k] * (k == 1 ? fmaxf(1.0f, 2.0f * want) : 1.0f) + slack)
                    fail_msg("%s %dx%d texel %d channel %d: wrote %.9g, read %.9g", name, w, h, i,
                             c, want, got);
            }
        }
        assert_int_equal(dropped, lost);
        st_map_destroy(&back);
        st_map_destroy(&m);
    }
}

/* ---- GeoTIFF tags, kept from a GeoTIFF DEM into TIFF exports ---- */

static const double geo_tie[6] = {0, 0, 0, 512345.25, 4100000.125, 0};
static const double geo_scale[3] = {30.0, 29.999999999999996, 0};
static const uint16_t geo_keys[16] = {1, 1, 0, 3, 1024, 0, 1, 1, 1025, 0, 1, 1, 3072, 0, 1, 32633};
static const double geo_doubles[2] = {6378137.0, 298.257223563};
static const char geo_ascii[] = "WGS 84 / UTM zone 33N|back\\slash caf\xe9|";

/* Checks that the TIFF at p carries exactly the tags above. */
static void expect_geo_tags(const char *p)
{
    st_tiff_register_tags();
    TIFF *t = TIFFOpen(p, "r");
    assert_non_null(t);
    const struct {
        uint32_t tag;
        const void *want;
        uint16_t n;
        size_t size;
    } num[] = {{33922, geo_tie, 6, sizeof(double)},
               {33550, geo_scale, 3, sizeof(double)},
               {34735, geo_keys, 16, sizeof(uint16_t)},
               {34736, geo_doubles, 2, sizeof(double)}};
    for (size_t i = 0; i < sizeof num / sizeof num[0]; i++) {
        uint16_t count = 0;
        void *data = NULL;
        assert_true(TIFFGetField(t, num[i].tag, &count, &data));
        assert_int_equal(count, num[i].n);
        assert_memory_equal(data, num[i].want, num[i].n * num[i].size);
    }
    char *ascii = NULL;
    assert_true(TIFFGetField(t, 34737, &ascii));
    assert_string_equal(ascii, geo_ascii);
    uint16_t count = 0;
    void *data = NULL;
    assert_false(TIFFGetField(t, 34264, &count, &data)); /* none that was not there */
    TIFFClose(t);
}

/* The samples of a one-channel TIFF as doubles (n of them), and its kind. */
static double *tiff_samples(const char *p, int w, int h, uint16_t *format, uint16_t *bits)
{
    TIFF *t = TIFFOpen(p, "r");
    assert_non_null(t);
    uint32_t tw = 0, th = 0;
    uint16_t spp = 0;
    TIFFGetField(t, TIFFTAG_IMAGEWIDTH, &tw);
    TIFFGetField(t, TIFFTAG_IMAGELENGTH, &th);
    TIFFGetFieldDefaulted(t, TIFFTAG_SAMPLESPERPIXEL, &spp);
    TIFFGetFieldDefaulted(t, TIFFTAG_BITSPERSAMPLE, bits);
    TIFFGetFieldDefaulted(t, TIFFTAG_SAMPLEFORMAT, format);
    assert_int_equal(tw, w);
    assert_int_equal(th, h);
    assert_int_equal(spp, 1);
    double *v = malloc((size_t)w * (size_t)h * sizeof *v);
    unsigned char *row = malloc((size_t)TIFFScanlineSize(t));
    for (int y = 0; y < h; y++) {
        assert_true(TIFFReadScanline(t, row, (uint32_t)y, 0) >= 0);
        for (int x = 0; x < w; x++) {
            double *o = &v[(size_t)y * (size_t)w + (size_t)x];
            if (*bits == 32) {
                float f;
                memcpy(&f, row + 4 * x, 4);
                *o = f;
            } else {
                uint16_t u;
                memcpy(&u, row + 2 * x, 2);
                *o = u;
            }
        }
    }
    free(row);
    TIFFClose(t);
    return v;
}

static void test_geotiff_out(void **state)
{
    (void)state;
    rng r = {57};
    for (int trial = 0; trial < 6; trial++) {
        int w = rng_int(&r, 1, 53), h = rng_int(&r, 1, 41);
        if (w * h < 2)
            w = 2;
        /* a float32 DEM in metres, with the tags GDAL writes */
        st_tiff_register_tags();
        TIFF *t = TIFFOpen(path("dem.tif"), "w");
        assert_non_null(t);
        TIFFSetField(t, TIFFTAG_IMAGEWIDTH, (uint32_t)w);
        TIFFSetField(t, TIFFTAG_IMAGELENGTH, (uint32_t)h);
        TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, 1);
        TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, 32);
        TIFFSetField(t, TIFFTAG_SAMPLEFORMAT, SAMPLEFORMAT_IEEEFP);
        TIFFSetField(t, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
        TIFFSetField(t, TIFFTAG_ROWSPERSTRIP, (uint32_t)2);
        TIFFSetField(t, 33922, 6, geo_tie);
        TIFFSetField(t, 33550, 3, geo_scale);
        TIFFSetField(t, 34735, 16, geo_keys);
        TIFFSetField(t, 34736, 2, geo_doubles);
        TIFFSetField(t, 34737, geo_ascii);
        float *dem = malloc((size_t)w * (size_t)h * sizeof *dem);
        double lo = 100.0 + 500.0 * rng_f(&r), span = 10.0 + 2000.0 * rng_f(&r);
        for (int i = 0; i < w * h; i++)
            dem[i] = (float)(lo + span * rng_f(&r));
        dem[0] = (float)lo;
        dem[1] = (float)(lo + span);
        for (int y = 0; y < h; y++)
            assert_true(TIFFWriteScanline(t, dem + (size_t)y * (size_t)w, (uint32_t)y, 0) >= 0);
        TIFFClose(t);

        st_load_info info;
        st_load_opts o = {.normalize = true};
        st_map *m = load(path("dem.tif"), &o, &info);
        assert_non_null(m->geo);
        assert_non_null(strstr(info.how, "GeoTIFF tags ModelTiepoint, ModelPixelScale, "
                                         "GeoKeyDirectory, GeoDoubleParams, GeoAsciiParams kept"));
        /* kept through the document: a save, and a read of it */
        assert_int_equal(st_map_save(path("doc.exr"), m), ST_OK);
        st_map *doc = load(path("doc.exr"), NULL, &info);
        assert_true(info.native);
        assert_non_null(doc->geo);
        assert_string_equal(doc->geo, m->geo);
        st_map *copy = NULL;
        assert_int_equal(st_map_clone(doc, &copy), ST_OK);
        assert_string_equal(copy->geo, m->geo);
        /* float32 in source units: the metres, with the tags */
        size_t dropped;
        st_height_opts ho = {.tiff_bits = 32, .source_units = true};
        assert_int_equal(st_export_height(path("out.tif"), copy, &ho, &dropped), ST_OK);
        expect_geo_tags(path("out.tif"));
        uint16_t format, bits;
        double *v = tiff_samples(path("out.tif"), w, h, &format, &bits);
        assert_int_equal(format, SAMPLEFORMAT_IEEEFP);
        assert_int_equal(bits, 32);
        for (int i = 0; i < w * h; i++)
            if (fabs(v[i] - dem[i]) > 2e-6 * span + 1e-6 * fabs(dem[i]))
                fail_msg("texel %d: %.9g m came back as %.9g", i, dem[i], v[i]);
        free(v);
        assert_true(st_units_rounding(copy, path("out.tif"), 32) == 0.0);
        /* an EXR height export carries them too, and reads back with them */
        assert_int_equal(st_export_height(path("h.exr"), copy, &ho, &dropped), ST_OK);
        st_map *hm = load(path("h.exr"), NULL, NULL);
        assert_non_null(hm->geo);
        assert_string_equal(hm->geo, m->geo);
        st_map_destroy(&hm);
        /* 16-bit heights: the codes of the heights, with the tags */
        ho = (st_height_opts){.tiff_bits = 16};
        assert_int_equal(st_export_height(path("out16.tiff"), copy, &ho, &dropped), ST_OK);
        expect_geo_tags(path("out16.tiff"));
        v = tiff_samples(path("out16.tiff"), w, h, &format, &bits);
        assert_int_equal(format, SAMPLEFORMAT_UINT);
        assert_int_equal(bits, 16);
        for (int i = 0; i < w * h; i++) {
            float tx[4];
            st_map_get(copy, i % w, i / w, tx);
            assert_true(v[i] == (double)st_code16(tx[ST_R]));
        }
        free(v);
        /* metres in 16-bit codes: rounded to whole metres, and said so */
        ho.source_units = true;
        assert_int_equal(st_export_height(path("out16.tiff"), copy, &ho, &dropped), ST_OK);
        assert_true(st_units_rounding(copy, path("out16.tiff"), 16) > 0.0);
        /* normal maps carry them too, in both samples */
        float *nx, *ny;
        assert_int_equal(st_export_normals(copy, ST_NORMALS_GL, &nx, &ny), ST_OK);
        for (int b = 16; b <= 32; b += 16) {
            ho = (st_height_opts){.tiff_bits = b};
            assert_int_equal(st_export_normal_map(path("nx.tif"), copy, nx, &ho), ST_OK);
            expect_geo_tags(path("nx.tif"));
            /* the fourth channel is a surface's normal, not an alpha */
            TIFF *nt = TIFFOpen(path("nx.tif"), "r");
            uint16_t extras = 0, *kinds = NULL;
            assert_true(TIFFGetField(nt, TIFFTAG_EXTRASAMPLES, &extras, &kinds));
            assert_int_equal(extras, 1);
            assert_int_equal(kinds[0], EXTRASAMPLE_UNSPECIFIED);
            TIFFClose(nt);
            st_image back;
            assert_int_equal(st_tiff_read(path("nx.tif"), &back), ST_OK);
            assert_int_equal(back.nch, 4);
            for (int i = 0; i < w * h * 4; i++) {
                float want = b == 32 ? nx[i] : (float)st_code16(0.5f + 0.5f * nx[i]) / 65535.0f;
                assert_true(back.px[i] == want);
            }
            st_image_free(&back);
        }
        free(nx);
        free(ny);
        /* a map of other origin has none: none are written */
        free(copy->geo);
        copy->geo = NULL;
        assert_int_equal(st_export_height(path("plain.tif"), copy, &(st_height_opts){0}, &dropped),
                         ST_OK);
        st_image plain;
        assert_int_equal(st_tiff_read(path("plain.tif"), &plain), ST_OK);
        assert_null(plain.geo);
        assert_string_equal(plain.note, "");
        st_image_free(&plain);
        free(dem);
        st_map_destroy(&copy);
        st_map_destroy(&doc);
        st_map_destroy(&m);
    }
}

/* The text form of the tags, and what is not it. */
static void test_geo_text(void **state)
{
    (void)state;
    const char *good[] = {"ModelTiepoint=0,0,0,1,2,3\n",
                          "ModelPixelScale=1e-05,2.5,0\nGeoKeyDirectory=1,1,0,0\n",
                          "GeoAsciiParams=a\\x5Cb\\x0Ac|\n",
                          "ModelTransformation=1,0,0,5,0,-1,0,7,0,0,1,0,0,0,0,1\n"};
    const char *bad[] = {"",
                         "ModelTiepoint=\n",
                         "ModelTiepoint=1,2",
                         "ModelTiepoint=1,,2\n",
                         "ModelTiepoint=1,2,\n",
                         "Nonsense=1\n",
                         "GeoKeyDirectory=65536\n",
                         "GeoKeyDirectory=1.5\n",
                         "GeoKeyDirectory=-1\n",
                         "ModelPixelScale=nan\n",
                         "ModelPixelScale=1e999\n",
                         "GeoAsciiParams=\\x00\n",
                         "GeoAsciiParams=\\q1\n",
                         "GeoAsciiParams=\\x4\n",
                         "=1\n",
                         "ModelTiepoint=1\nModelTiepoint=2\n",
                         "GeoAsciiParams=tab\there\n"};
    for (size_t i = 0; i < sizeof good / sizeof good[0]; i++)
        if (!st_geo_valid(good[i]))
            fail_msg("refused: %s", good[i]);
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++)
        if (st_geo_valid(bad[i]))
            fail_msg("taken: %s", bad[i]);
    /* written and read back as the same text, whatever the values */
    rng r = {58};
    for (int trial = 0; trial < 50; trial++) {
        char geo[4096];
        int n = snprintf(geo, sizeof geo, "ModelTiepoint=");
        int count = rng_int(&r, 1, 12);
        for (int i = 0; i < count; i++) {
            double d = ldexp(rng_f(&r) - 0.5, rng_int(&r, -60, 60));
            n += snprintf(geo + n, sizeof geo - (size_t)n, "%s%.17g", i ? "," : "", d);
        }
        n += snprintf(geo + n, sizeof geo - (size_t)n, "\nGeoKeyDirectory=");
        for (int i = 0; i < count * 4; i++)
            n += snprintf(geo + n, sizeof geo - (size_t)n, "%s%d", i ? "," : "",
                          rng_int(&r, 0, 65535));
        n += snprintf(geo + n, sizeof geo - (size_t)n, "\nGeoAsciiParams=");
        for (int i = 0; i < count; i++) {
            int c = rng_int(&r, 1, 255);
            n += snprintf(geo + n, sizeof geo - (size_t)n,
                          c < 32 || c > 126 || c == '\\' ? "\\x%02X" : "%c", c);
        }
        snprintf(geo + n, sizeof geo - (size_t)n, "\n");
        assert_true(st_geo_valid(geo));
        st_image img;
        assert_int_equal(st_image_alloc(&img, 3, 2, 1), ST_OK);
        img.geo = geo;
        assert_int_equal(st_tiff_write(path("g.tif"), &img, trial % 2 ? 16 : 32), ST_OK);
        img.geo = NULL;
        st_image_free(&img);
        st_image back;
        assert_int_equal(st_tiff_read(path("g.tif"), &back), ST_OK);
        assert_non_null(back.geo);
        assert_string_equal(back.geo, geo);
        st_image_free(&back);
    }
    /* tags that are not well formed are refused, and nothing is written */
    remove(path("g.tif"));
    st_image img;
    assert_int_equal(st_image_alloc(&img, 3, 2, 1), ST_OK);
    img.geo = "ModelTiepoint=1,2,\n";
    assert_int_equal(st_tiff_write(path("g.tif"), &img, 32), ST_ERR_ARG);
    struct stat sb;
    assert_int_not_equal(stat(path("g.tif"), &sb), 0);
    img.geo = NULL;
    st_image_free(&img);
    /* a document whose strataGeoTIFF is not: read, without them, saying so */
    assert_int_equal(st_image_alloc(&img, 3, 2, 4), ST_OK);
    st_image_name_rgba(&img);
    img.geo = "not the tags";
    assert_int_equal(st_exr_write(path("g.exr"), &img, ST_EXR_FLOAT), ST_OK);
    img.geo = NULL;
    st_image_free(&img);
    st_load_info info;
    st_map *m = load(path("g.exr"), NULL, &info);
    assert_null(m->geo);
    assert_false(info.native);
    assert_non_null(strstr(info.how, "strataGeoTIFF is not well formed"));
    st_map_destroy(&m);
}

/* ---- files by their bytes, and broken files of every format ---- */

static void test_magic_and_bad_files(void **state)
{
    (void)state;
    st_image img;
    assert_int_equal(st_image_alloc(&img, 5, 4, 1), ST_OK);
    for (int i = 0; i < 20; i++)
        img.px[i] = (float)i / 19.0f;
    assert_int_equal(st_png_write(path("png.dat"), &img, 16), ST_OK);
    assert_int_equal(st_png_write(path("good.png"), &img, 16), ST_OK);
    st_image_free(&img);
    st_load_info info;
    st_map *m = load(path("png.dat"), NULL, &info);
    assert_string_equal(info.format, "png");
    st_map_destroy(&m);

    unsigned char *png, *jpg, *bmp, *tga;
    size_t n = read_bytes(path("good.png"), &png);
    unsigned char px[32 * 32 * 4];
    for (int i = 0; i < 32 * 32 * 4; i++)
        px[i] = (unsigned char)(i * 7 % 251);
    assert_true(stbi_write_jpg(path("good.jpg"), 32, 32, 3, px, 90));
    assert_true(stbi_write_bmp(path("good.bmp"), 32, 32, 3, px));
    stbi_write_tga_with_rle = 1;
    assert_true(stbi_write_tga(path("good.tga"), 32, 32, 4, px));
    size_t njpg = read_bytes(path("good.jpg"), &jpg), nbmp = read_bytes(path("good.bmp"), &bmp),
           ntga = read_bytes(path("good.tga"), &tga);
    for (int i = 0; i < 3; i++) {
        const char *good[3] = {"good.jpg", "good.bmp", "good.tga"};
        st_map *g = load(path(good[i]), NULL, NULL);
        st_map_destroy(&g);
    }
    unsigned char junk[64];
    memset(junk, 0x5a, sizeof junk);
    struct {
        const char *name;
        const void *data;
        size_t n;
    } bad[] = {
        {"trunc.png", png, n / 2},
        {"half.jpg", jpg, njpg / 2},
        {"half.bmp", bmp, nbmp - 10},
        {"half.tga", tga, ntga / 2},
        {"noise.dat", junk, sizeof junk},
        {"trunc.tga", "\0\0\2\0\0\0\0\0\0\0\0\0\x10\0\x10\0\x20\x08", 18},
        {"trunc.bmp", "BM\x46\0\0\0\0\0\0\0\x36\0\0\0\x28\0\0\0", 18},
        {"nodata.jpg", "\xff\xd8\xff\xd9", 4},
        {"trunc.tif", "II*\0\x08\0\0\0\x01\0\0\x01\x03\0", 14},
        {"notiff.tif", "II*\0\xff\xff\xff\x7f", 8},
        {"bad.r16", junk, 7},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        write_bytes(path(bad[i].name), bad[i].data, bad[i].n);
        int rc = st_map_load(path(bad[i].name), NULL, &m, NULL);
        if (rc == ST_OK)
            fail_msg("%s was read", bad[i].name);
        assert_null(m);
        assert_true(strlen(st_error_detail()) > 0 && !strchr(st_error_detail(), '\n'));
    }
    /* every file cut short (all of a small PNG's lengths, and the last bytes
     * and a spread of the others) is refused with a reason after its name,
     * or, cut only after its pixels (a PNG's end chunk), read as the whole */
    const struct {
        const char *name;
        const unsigned char *data;
        size_t n;
    } whole[] = {{"cut.png", png, n}, {"cut.jpg", jpg, njpg}, {"cut.bmp", bmp, nbmp},
                 {"cut.tga", tga, ntga}};
    size_t cuts = 0, whole_read = 0;
    for (size_t i = 0; i < sizeof whole / sizeof whole[0]; i++)
        for (size_t len = 0; len < whole[i].n; len++) {
            if (i > 0 && len + 40 < whole[i].n && len % 13)
                continue;
            write_bytes(path(whole[i].name), whole[i].data, len);
            if (st_map_load(path(whole[i].name), NULL, &m, NULL) == ST_OK) {
                write_bytes(path(whole[i].name), whole[i].data, whole[i].n);
                st_map *all = load(path(whole[i].name), NULL, NULL);
                if (!tu_same_texels(m, all))
                    fail_msg("%s cut to %zu of %zu bytes was read, and differs", whole[i].name,
                             len, whole[i].n);
                st_map_destroy(&all);
                st_map_destroy(&m);
                whole_read++;
                continue;
            }
            const char *why = strrchr(st_error_detail(), ':');
            if (!why || strlen(why) < 8 || strchr(st_error_detail(), '\n'))
                fail_msg("%s cut to %zu bytes: '%s' gives no reason", whole[i].name, len,
                         st_error_detail());
            cuts++;
        }
    print_message("%zu files cut short refused with a reason, %zu cut after their pixels read "
                  "whole\n", cuts, whole_read);
    free(png);
    free(jpg);
    free(bmp);
    free(tga);
    /* a TIFF with samples strata does not read: 5 per pixel, 1-bit, palette */
    const tiff_spec odd[] = {
        {5, 8, SAMPLEFORMAT_UINT, PHOTOMETRIC_RGB, PLANARCONFIG_CONTIG, false, NULL, false},
        {1, 1, SAMPLEFORMAT_UINT, PHOTOMETRIC_MINISBLACK, PLANARCONFIG_CONTIG, false, NULL, false},
        {1, 8, SAMPLEFORMAT_UINT, PHOTOMETRIC_PALETTE, PLANARCONFIG_CONTIG, false, NULL, false},
    };
    double v[5 * 8 * 8] = {0};
    for (size_t i = 0; i < sizeof odd / sizeof odd[0]; i++) {
        if (odd[i].bits == 1) {
            /* libtiff packs 1-bit rows itself: write one by hand */
            st_tiff_register_tags();
            TIFF *t = TIFFOpen(path("odd.tif"), "w");
            TIFFSetField(t, TIFFTAG_IMAGEWIDTH, 8u);
            TIFFSetField(t, TIFFTAG_IMAGELENGTH, 8u);
            TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, 1);
            TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, 1);
            TIFFSetField(t, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
            unsigned char row[1] = {0xaa};
            for (uint32_t y = 0; y < 8; y++)
                TIFFWriteScanline(t, row, y, 0);
            TIFFClose(t);
        } else {
            write_tiff(path("odd.tif"), 8, 8, &odd[i], v);
        }
        assert_int_equal(st_map_load(path("odd.tif"), NULL, &m, NULL), ST_ERR_FORMAT);
        print_message("odd TIFF %zu: %s\n", i, st_error_detail());
    }
}

/* ---- files nobody here wrote (../shared/data/real; skipped without it) ---- */

static bool real_path(const char *name, char *out, size_t n)
{
    snprintf(out, n, "%s/%s", STRATA_REAL_DATA, name);
    struct stat sb;
    return stat(out, &sb) == 0;
}

static void test_real_files(void **state)
{
    (void)state;
    char p[1024];
    if (!real_path("README.md", p, sizeof p)) {
        print_message("skipped: no real files at %s\n", STRATA_REAL_DATA);
        skip();
    }
    /* normal + height TGAs (two uncompressed, one RLE): four layers with a
     * note, then --channel A gives alpha as stb decodes it, texel for texel */
    const char *nh[3] = {"saint_NM_height.tga", "stones_NM_height.tga", "rockwall_NH.tga"};
    for (int i = 0; i < 3; i++) {
        assert_true(real_path(nh[i], p, sizeof p));
        st_load_info info;
        st_map *m = load(p, NULL, &info);
        assert_non_null(strstr(info.how, "add --channel A"));
        st_map_destroy(&m);
        st_load_opts o = {.channel = "A"};
        m = load(p, &o, &info);
        assert_int_equal(info.canonicalized, 0);
        int w, h, comp;
        unsigned char *px = stbi_load(p, &w, &h, &comp, 4);
        assert_non_null(px);
        float *want = malloc(sizeof(float) * (size_t)w * h);
        for (int k = 0; k < w * h; k++)
            want[k] = code_to_h(px[k * 4 + 3], 255);
        expect_heights(m, want, 0.0f);
        free(want);
        stbi_image_free(px);
        print_message("%s: %s\n", nh[i], info.how);
        st_map_destroy(&m);
    }
    st_load_info info;
    assert_true(real_path("MultiResolution_ColorCodedLevels.exr", p, sizeof p));
    st_map *m = load(p, NULL, &info);
    assert_true(m->w == 512 && m->h == 512);
    assert_non_null(strstr(info.how, "level 0 of 10 mipmap levels"));
    st_map_destroy(&m);
    assert_true(real_path("TestImages_stripes.exr", p, sizeof p));
    m = load(p, NULL, &info);
    assert_true(m->w == 100 && m->h == 50);
    st_map_destroy(&m);
    /* a data window inside a larger display window; colour over 1 */
    assert_true(real_path("DisplayWindow_t08.exr", p, sizeof p));
    assert_int_equal(st_map_load(p, NULL, &m, NULL), ST_ERR_VALUE);
    st_load_opts norm = {.normalize = true};
    m = load(p, &norm, &info);
    assert_true(m->w == 400 && m->h == 300 && m->units.set);
    assert_non_null(strstr(info.how, "display window"));
    st_map_destroy(&m);
    /* luminance with subsampled chroma: Y is read, RY and BY are named */
    assert_true(real_path("Chromaticities_Rec709_YC.exr", p, sizeof p));
    m = load(p, &norm, &info);
    assert_non_null(strstr(info.how, "skipped channels BY (subsampled), RY (subsampled)"));
    st_map_destroy(&m);
    st_load_opts ry = {.channel = "RY", .normalize = true};
    assert_int_equal(st_map_load(p, &ry, &m, NULL), ST_ERR_FORMAT);
    /* damaged headers: refused, one line each */
    const char *damaged[3] = {"damaged/memory_DOS_1.exr", "damaged/null_deref.exr",
                              "damaged/oom.exr"};
    for (int i = 0; i < 3; i++) {
        assert_true(real_path(damaged[i], p, sizeof p));
        assert_true(st_map_load(p, NULL, &m, NULL) != ST_OK);
        assert_null(strchr(st_error_detail(), '\n'));
    }
}

static int setup(void **state)
{
    (void)state;
    snprintf(dir, sizeof dir, "%s", test_tmpdir("import"));
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    return test_rmtree(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_png_grey_layouts),
        cmocka_unit_test(test_png_low_bit_grey),
        cmocka_unit_test(test_normal_height_tga),
        cmocka_unit_test(test_png16_dem_with_zeros),
        cmocka_unit_test(test_bmp_and_jpeg),
        cmocka_unit_test(test_tiff_layouts),
        cmocka_unit_test(test_raw16),
        cmocka_unit_test(test_exr_channels),
        cmocka_unit_test(test_normalize_and_source_units),
        cmocka_unit_test(test_output_round_trips),
        cmocka_unit_test(test_geotiff_out),
        cmocka_unit_test(test_geo_text),
        cmocka_unit_test(test_magic_and_bad_files),
        cmocka_unit_test(test_real_files),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
