/* TIFF through libtiff: the first image of a file, as height data.
 *
 * DEMs come as TIFF more than as anything else: 16-bit unsigned, 16-bit
 * signed metres, float32, often with GeoTIFF tags and GDAL's no-data tag.
 * strata reads the samples and names the tags; it does not georeference. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <tiffio.h>

#include "afile.h"
#include "alloc.h"
#include "io.h"
#include "result.h"

static char tiff_msg[256];

static void on_tiff_error(const char *module, const char *fmt, va_list ap)
{
    (void)module;
    vsnprintf(tiff_msg, sizeof tiff_msg, fmt, ap);
}

/* The GeoTIFF and GDAL tags, made known to libtiff so that it reads them
 * as fields (and does not warn about unknown tags). */
enum {
    TAG_PIXEL_SCALE = 33550,
    TAG_TIEPOINT = 33922,
    TAG_TRANSFORMATION = 34264,
    TAG_GEOKEYS = 34735,
    TAG_GEO_DOUBLES = 34736,
    TAG_GEO_ASCII = 34737,
    TAG_GDAL_METADATA = 42112,
    TAG_GDAL_NODATA = 42113
};

static const TIFFFieldInfo geo_fields[] = {
    {TAG_PIXEL_SCALE, TIFF_VARIABLE, TIFF_VARIABLE, TIFF_DOUBLE, FIELD_CUSTOM, 1, 1,
     "ModelPixelScale"},
    {TAG_TIEPOINT, TIFF_VARIABLE, TIFF_VARIABLE, TIFF_DOUBLE, FIELD_CUSTOM, 1, 1, "ModelTiepoint"},
    {TAG_TRANSFORMATION, TIFF_VARIABLE, TIFF_VARIABLE, TIFF_DOUBLE, FIELD_CUSTOM, 1, 1,
     "ModelTransformation"},
    {TAG_GEOKEYS, TIFF_VARIABLE, TIFF_VARIABLE, TIFF_SHORT, FIELD_CUSTOM, 1, 1, "GeoKeyDirectory"},
    {TAG_GEO_DOUBLES, TIFF_VARIABLE, TIFF_VARIABLE, TIFF_DOUBLE, FIELD_CUSTOM, 1, 1,
     "GeoDoubleParams"},
    {TAG_GEO_ASCII, -1, -1, TIFF_ASCII, FIELD_CUSTOM, 1, 0, "GeoAsciiParams"},
    {TAG_GDAL_METADATA, -1, -1, TIFF_ASCII, FIELD_CUSTOM, 1, 0, "GDAL_METADATA"},
    {TAG_GDAL_NODATA, -1, -1, TIFF_ASCII, FIELD_CUSTOM, 1, 0, "GDAL_NODATA"},
};

static TIFFExtendProc parent_extender;

static void extend_tags(TIFF *tif)
{
    TIFFMergeFieldInfo(tif, geo_fields, sizeof geo_fields / sizeof geo_fields[0]);
    if (parent_extender)
        parent_extender(tif);
}

void st_tiff_register_tags(void)
{
    static bool done;
    if (done)
        return;
    parent_extender = TIFFSetTagExtender(extend_tags);
    done = true;
}

/* How one sample is stored. */
typedef struct sample_kind {
    uint16_t format, bits;
} sample_kind;

static bool kind_supported(sample_kind k)
{
    if (k.format == SAMPLEFORMAT_UINT || k.format == SAMPLEFORMAT_INT)
        return k.bits == 8 || k.bits == 16 || k.bits == 32;
    return k.format == SAMPLEFORMAT_IEEEFP && (k.bits == 32 || k.bits == 64);
}

static const char *format_name(uint16_t format)
{
    switch (format) {
    case SAMPLEFORMAT_UINT: return "unsigned";
    case SAMPLEFORMAT_INT: return "signed";
    case SAMPLEFORMAT_IEEEFP: return "float";
    default: return "complex or undefined";
    }
}

static const char *photometric_name(uint16_t p)
{
    switch (p) {
    case PHOTOMETRIC_MINISWHITE: return "white-is-zero grey";
    case PHOTOMETRIC_MINISBLACK: return "grey";
    case PHOTOMETRIC_RGB: return "RGB";
    case PHOTOMETRIC_PALETTE: return "palette colour";
    case PHOTOMETRIC_SEPARATED: return "CMYK";
    case PHOTOMETRIC_YCBCR: return "YCbCr";
    case PHOTOMETRIC_CIELAB: return "CIE Lab";
    default: return "an unusual photometric interpretation";
    }
}

/* Sample i of a row buffer: unsigned integers as code / max, the rest as
 * they are. */
static float sample_at(const unsigned char *buf, size_t i, sample_kind k)
{
    const unsigned char *p = buf + i * (k.bits / 8u);
    switch (k.format * 100 + k.bits) {
    case SAMPLEFORMAT_UINT * 100 + 8: return (float)p[0] / 255.0f;
    case SAMPLEFORMAT_UINT * 100 + 16: {
        uint16_t v;
        memcpy(&v, p, 2);
        return (float)v / 65535.0f;
    }
    case SAMPLEFORMAT_UINT * 100 + 32: {
        uint32_t v;
        memcpy(&v, p, 4);
        return (float)((double)v / 4294967295.0);
    }
    case SAMPLEFORMAT_INT * 100 + 8: return (float)(int8_t)p[0];
    case SAMPLEFORMAT_INT * 100 + 16: {
        int16_t v;
        memcpy(&v, p, 2);
        return (float)v;
    }
    case SAMPLEFORMAT_INT * 100 + 32: {
        int32_t v;
        memcpy(&v, p, 4);
        return (float)v;
    }
    case SAMPLEFORMAT_IEEEFP * 100 + 32: {
        float v;
        memcpy(&v, p, 4);
        return v;
    }
    default: {
        double v;
        memcpy(&v, p, 8);
        return (float)v;
    }
    }
}

/* GDAL_NODATA's value as sample_at gives it, when the samples can hold it
 * exactly. */
static bool encode_nodata(const char *text, sample_kind k, float *out)
{
    char *end;
    double v = strtod(text, &end);
    if (end == text || !isfinite(v))
        return false;
    unsigned char buf[8];
    if (k.format == SAMPLEFORMAT_IEEEFP && k.bits == 32) {
        float f = (float)v;
        memcpy(buf, &f, 4);
    } else if (k.format == SAMPLEFORMAT_IEEEFP) {
        memcpy(buf, &v, 8);
    } else {
        bool u = k.format == SAMPLEFORMAT_UINT;
        double lo = u ? 0.0 : -ldexp(1.0, k.bits - 1), hi = ldexp(1.0, u ? k.bits : k.bits - 1) - 1;
        if (v != floor(v) || v < lo || v > hi)
            return false;
        int64_t iv = (int64_t)v;
        uint32_t u32 = (uint32_t)iv;
        uint16_t u16 = (uint16_t)iv;
        uint8_t u8 = (uint8_t)iv;
        if (k.bits == 8)
            memcpy(buf, &u8, 1);
        else if (k.bits == 16)
            memcpy(buf, &u16, 2);
        else
            memcpy(buf, &u32, 4);
    }
    *out = sample_at(buf, 0, k);
    return true;
}

typedef struct tiff_layout {
    uint32_t w, h;
    uint16_t spp, photometric, planar;
    sample_kind kind;
    bool tiled;
    uint32_t tw, th;
} tiff_layout;

/* Reads the header fields strata relies on and checks them before any
 * pixel memory is allocated. */
static int read_layout(TIFF *tif, const char *path, tiff_layout *l)
{
    memset(l, 0, sizeof *l);
    uint16_t compression = COMPRESSION_NONE;
    if (!TIFFGetField(tif, TIFFTAG_IMAGEWIDTH, &l->w) ||
        !TIFFGetField(tif, TIFFTAG_IMAGELENGTH, &l->h))
        return st_fail(ST_ERR_FORMAT, "cannot read '%s': the TIFF has no image size", path);
    if (l->w < 1 || l->h < 1 || l->w > ST_MAX_DIM || l->h > ST_MAX_DIM)
        return st_fail(ST_ERR_LIMIT, "cannot read '%s': size %ux%u is outside 1x1 .. %dx%d", path,
                       (unsigned)l->w, (unsigned)l->h, ST_MAX_DIM, ST_MAX_DIM);
    TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLESPERPIXEL, &l->spp);
    TIFFGetFieldDefaulted(tif, TIFFTAG_BITSPERSAMPLE, &l->kind.bits);
    TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLEFORMAT, &l->kind.format);
    TIFFGetFieldDefaulted(tif, TIFFTAG_PLANARCONFIG, &l->planar);
    TIFFGetFieldDefaulted(tif, TIFFTAG_COMPRESSION, &compression);
    if (!TIFFGetField(tif, TIFFTAG_PHOTOMETRIC, &l->photometric))
        l->photometric = l->spp >= 3 ? PHOTOMETRIC_RGB : PHOTOMETRIC_MINISBLACK;
    bool grey = l->photometric == PHOTOMETRIC_MINISBLACK || l->photometric == PHOTOMETRIC_MINISWHITE;
    bool rgb = l->photometric == PHOTOMETRIC_RGB;
    if (!((grey && l->spp >= 1 && l->spp <= 2) || (rgb && l->spp >= 3 && l->spp <= 4)))
        return st_fail(ST_ERR_FORMAT, "cannot read '%s': %u sample%s per pixel as %s (strata "
                       "reads grey, grey + alpha, RGB and RGBA)", path, (unsigned)l->spp,
                       l->spp == 1 ? "" : "s", photometric_name(l->photometric));
    if (!kind_supported(l->kind))
        return st_fail(ST_ERR_FORMAT, "cannot read '%s': %u-bit %s samples (strata reads 8, 16 "
                       "and 32-bit integers and 32 and 64-bit floats)", path,
                       (unsigned)l->kind.bits, format_name(l->kind.format));
    if (l->photometric == PHOTOMETRIC_MINISWHITE && l->kind.format != SAMPLEFORMAT_UINT)
        return st_fail(ST_ERR_FORMAT, "cannot read '%s': white-is-zero %s samples", path,
                       format_name(l->kind.format));
    if (!TIFFIsCODECConfigured(compression))
        return st_fail(ST_ERR_FORMAT, "cannot read '%s': compression %u is not available", path,
                       (unsigned)compression);
    l->tiled = TIFFIsTiled(tif);
    if (l->tiled && (!TIFFGetField(tif, TIFFTAG_TILEWIDTH, &l->tw) ||
                     !TIFFGetField(tif, TIFFTAG_TILELENGTH, &l->th) || l->tw < 1 || l->th < 1 ||
                     l->tw > ST_MAX_DIM || l->th > ST_MAX_DIM))
        return st_fail(ST_ERR_FORMAT, "cannot read '%s': bad tile size", path);
    return ST_OK;
}

/* Copies `n` samples of sample plane `s` (or every sample when contig)
 * from a decoded buffer into image row y starting at column x. */
static void put_samples(st_image *img, const tiff_layout *l, const unsigned char *buf, int s,
                        uint32_t y, uint32_t x, uint32_t n)
{
    bool contig = l->planar == PLANARCONFIG_CONTIG;
    float *row = img->px + ((size_t)y * (size_t)img->w + x) * (size_t)img->nch;
    for (uint32_t i = 0; i < n; i++)
        if (contig)
            for (int c = 0; c < img->nch; c++)
                row[(size_t)i * (size_t)img->nch + (size_t)c] =
                    sample_at(buf, (size_t)i * (size_t)img->nch + (size_t)c, l->kind);
        else
            row[(size_t)i * (size_t)img->nch + (size_t)s] = sample_at(buf, i, l->kind);
}

static int read_pixels(TIFF *tif, const char *path, const tiff_layout *l, st_image *img)
{
    int planes = l->planar == PLANARCONFIG_CONTIG ? 1 : l->spp;
    tmsize_t size = l->tiled ? TIFFTileSize(tif) : TIFFScanlineSize(tif);
    size_t spp_row = l->planar == PLANARCONFIG_CONTIG ? l->spp : 1;
    size_t need = (size_t)(l->tiled ? l->tw : l->w) * (l->tiled ? l->th : 1) * spp_row *
                  (l->kind.bits / 8u);
    if (size <= 0 || (size_t)size < need)
        return st_fail(ST_ERR_FORMAT, "cannot read '%s': inconsistent TIFF layout", path);
    unsigned char *buf = st_malloc((size_t)size);
    if (!buf)
        return st_fail(ST_ERR_NOMEM, "cannot read '%s': out of memory", path);
    int rc = ST_OK;
    for (int s = 0; s < planes && !rc; s++) {
        if (!l->tiled) {
            for (uint32_t y = 0; y < l->h && !rc; y++) {
                if (TIFFReadScanline(tif, buf, y, (uint16_t)s) < 0)
                    rc = ST_ERR_FORMAT;
                else
                    put_samples(img, l, buf, s, y, 0, l->w);
            }
            continue;
        }
        for (uint32_t ty = 0; ty < l->h && !rc; ty += l->th)
            for (uint32_t tx = 0; tx < l->w && !rc; tx += l->tw) {
                if (TIFFReadTile(tif, buf, tx, ty, 0, (uint16_t)s) < 0) {
                    rc = ST_ERR_FORMAT;
                    break;
                }
                uint32_t cw = l->w - tx < l->tw ? l->w - tx : l->tw;
                uint32_t ch = l->h - ty < l->th ? l->h - ty : l->th;
                for (uint32_t y = 0; y < ch; y++)
                    put_samples(img, l, buf + (size_t)y * l->tw * spp_row * (l->kind.bits / 8u), s,
                                ty + y, tx, cw);
            }
    }
    free(buf);
    if (rc)
        return st_fail(ST_ERR_FORMAT, "cannot read '%s': corrupt or truncated pixel data (%s)",
                       path, tiff_msg[0] ? tiff_msg : "libtiff");
    return ST_OK;
}

/* The note: further images, and the GeoTIFF tags left uninterpreted. */
static void note_tags(TIFF *tif, st_image *img)
{
    static const struct {
        uint32_t tag;
        const char *name;
    } geo[] = {{TAG_TIEPOINT, "ModelTiepoint"},
               {TAG_PIXEL_SCALE, "ModelPixelScale"},
               {TAG_TRANSFORMATION, "ModelTransformation"},
               {TAG_GEOKEYS, "GeoKeyDirectory"}};
    char names[120] = "";
    for (size_t i = 0; i < sizeof geo / sizeof geo[0]; i++) {
        uint16_t count = 0;
        void *data = NULL;
        if (TIFFGetField(tif, geo[i].tag, &count, &data) && count) {
            size_t len = strlen(names);
            snprintf(names + len, sizeof names - len, "%s%s", len ? ", " : "", geo[i].name);
        }
    }
    if (names[0])
        snprintf(img->note, sizeof img->note, "GeoTIFF tags %s not interpreted", names);
    tdir_t dirs = TIFFNumberOfDirectories(tif);
    if (dirs > 1) {
        size_t len = strlen(img->note);
        snprintf(img->note + len, sizeof img->note - len, "%sthe first of %u images",
                 len ? ", " : "", (unsigned)dirs);
    }
}

int st_tiff_read(const char *path, st_image *out)
{
    memset(out, 0, sizeof *out);
    int rc = st_check_input(path);
    if (rc)
        return rc;
    st_tiff_register_tags();
    TIFFErrorHandler old_err = TIFFSetErrorHandler(on_tiff_error);
    TIFFErrorHandler old_warn = TIFFSetWarningHandler(NULL);
    tiff_msg[0] = '\0';
    TIFF *tif = TIFFOpen(path, "r");
    tiff_layout l;
    if (!tif) {
        rc = st_fail(ST_ERR_FORMAT, "cannot read '%s': not a valid TIFF file (%s)", path,
                     tiff_msg[0] ? tiff_msg : "libtiff");
        goto done;
    }
    rc = read_layout(tif, path, &l);
    if (!rc)
        rc = st_image_alloc(out, (int)l.w, (int)l.h, l.spp);
    if (rc)
        goto done;
    st_image_name_layout(out);
    bool uint = l.kind.format == SAMPLEFORMAT_UINT;
    out->bits = l.kind.bits;
    out->unit = uint ? ldexp(1.0, l.kind.bits) - 1.0 : 1.0;
    snprintf(out->sample, sizeof out->sample, "%s%u%s",
             uint ? "" : l.kind.format == SAMPLEFORMAT_INT ? "int" : "float",
             (unsigned)l.kind.bits, uint ? "-bit" : "");
    rc = read_pixels(tif, path, &l, out);
    if (rc)
        goto done;
    if (l.photometric == PHOTOMETRIC_MINISWHITE) {
        size_t n = (size_t)out->w * (size_t)out->h * (size_t)out->nch;
        for (size_t i = 0; i < n; i += (size_t)out->nch)
            out->px[i] = 1.0f - out->px[i]; /* the grey; an alpha stays */
    }
    char *nodata = NULL;
    if (TIFFGetField(tif, TAG_GDAL_NODATA, &nodata) && nodata)
        out->has_nodata = encode_nodata(nodata, l.kind, &out->nodata);
    note_tags(tif, out);
done:
    if (tif)
        TIFFClose(tif);
    TIFFSetErrorHandler(old_err);
    TIFFSetWarningHandler(old_warn);
    if (rc)
        st_image_free(out);
    return rc;
}
