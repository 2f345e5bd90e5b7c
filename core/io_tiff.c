/* TIFF through libtiff: the first image of a file, as height data.
 *
 * DEMs come as TIFF more than as anything else: 16-bit unsigned, 16-bit
 * signed metres, float32, often with GeoTIFF tags and GDAL's no-data tag.
 * strata reads the samples and names the tags; it does not georeference. */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <tiffio.h>
#include <unistd.h>

#include "afile.h"
#include "alloc.h"
#include "io.h"
#include "result.h"
#include "text.h"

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

/* ---- the GeoTIFF tags as text ----
 *
 * One line a tag, "Name=values": the doubles and shorts of the numeric tags
 * separated by commas (doubles as %.17g, so that they read back exactly),
 * and GeoAsciiParams as its characters, a backslash and the bytes below 32
 * or above 126 written \xHH. The order is that of geo_tags. */

typedef struct geo_tag {
    uint32_t tag;
    const char *name;
    int type; /* TIFF_DOUBLE, TIFF_SHORT or TIFF_ASCII */
} geo_tag;

static const geo_tag geo_tags[] = {
    {TAG_TIEPOINT, "ModelTiepoint", TIFF_DOUBLE},
    {TAG_PIXEL_SCALE, "ModelPixelScale", TIFF_DOUBLE},
    {TAG_TRANSFORMATION, "ModelTransformation", TIFF_DOUBLE},
    {TAG_GEOKEYS, "GeoKeyDirectory", TIFF_SHORT},
    {TAG_GEO_DOUBLES, "GeoDoubleParams", TIFF_DOUBLE},
    {TAG_GEO_ASCII, "GeoAsciiParams", TIFF_ASCII},
};
enum { GEO_TAGS = sizeof geo_tags / sizeof geo_tags[0] };

/* The tags of an open TIFF as text (NULL when it has none); *names gets
 * their names, comma separated. Errors: ST_ERR_NOMEM. */
static int geo_from_tiff(TIFF *tif, char **out, char *names, size_t names_size)
{
    st_text t = {0};
    names[0] = '\0';
    for (int g = 0; g < GEO_TAGS; g++) {
        const geo_tag *gt = &geo_tags[g];
        uint16_t count = 0;
        void *data = NULL;
        char *ascii = NULL;
        bool has = gt->type == TIFF_ASCII
                       ? TIFFGetField(tif, gt->tag, &ascii) && ascii && ascii[0]
                       : TIFFGetField(tif, gt->tag, &count, &data) && count && data;
        if (!has)
            continue;
        size_t nl = strlen(names);
        snprintf(names + nl, names_size - nl, "%s%s", nl ? ", " : "", gt->name);
        st_text_add(&t, "%s=", gt->name);
        for (uint32_t i = 0; gt->type != TIFF_ASCII && i < count; i++) {
            if (gt->type == TIFF_DOUBLE)
                st_text_add(&t, "%s%.17g", i ? "," : "", ((const double *)data)[i]);
            else
                st_text_add(&t, "%s%u", i ? "," : "", (unsigned)((const uint16_t *)data)[i]);
        }
        for (const unsigned char *c = (const unsigned char *)ascii; c && *c; c++)
            st_text_add(&t, *c < 32 || *c > 126 || *c == '\\' ? "\\x%02X" : "%c", *c);
        st_text_add(&t, "\n");
    }
    if (t.failed) {
        free(t.s);
        return st_fail(ST_ERR_NOMEM, "out of memory for the GeoTIFF tags");
    }
    *out = t.s;
    return ST_OK;
}

/* The values of one line of the text form, parsed: doubles or shorts into
 * `nums` (count in *n), or the characters of GeoAsciiParams into `ascii`.
 * Both buffers hold as many items as the line has characters. */
static bool geo_parse_line(const char *line, size_t len, const geo_tag **tag, double *nums,
                           size_t *n, char *ascii)
{
    const char *eq = memchr(line, '=', len);
    *tag = NULL;
    for (int g = 0; eq && g < GEO_TAGS; g++)
        if ((size_t)(eq - line) == strlen(geo_tags[g].name) &&
            !memcmp(line, geo_tags[g].name, (size_t)(eq - line)))
            *tag = &geo_tags[g];
    if (!*tag)
        return false;
    const char *p = eq + 1, *end = line + len;
    *n = 0;
    if ((*tag)->type == TIFF_ASCII) {
        for (; p < end; p++) {
            unsigned v = (unsigned char)*p;
            if (v < 32 || v > 126)
                return false;
            if (v == '\\') {
                if (end - p < 4 || p[1] != 'x' || !isxdigit((unsigned char)p[2]) ||
                    !isxdigit((unsigned char)p[3]))
                    return false;
                char hex[3] = {p[2], p[3], 0};
                v = (unsigned)strtoul(hex, NULL, 16);
                if (!v)
                    return false;
                p += 3;
            }
            ascii[(*n)++] = (char)v;
        }
        ascii[*n] = '\0';
        return *n > 0;
    }
    while (p < end) {
        char buf[40];
        const char *comma = memchr(p, ',', (size_t)(end - p));
        size_t l = (size_t)((comma ? comma : end) - p);
        if (l == 0 || l >= sizeof buf)
            return false;
        memcpy(buf, p, l);
        buf[l] = '\0';
        char *stop;
        errno = 0;
        double v = strtod(buf, &stop);
        if (*stop || errno == ERANGE || !isfinite(v))
            return false;
        if ((*tag)->type == TIFF_SHORT && (v != floor(v) || v < 0.0 || v > 65535.0))
            return false;
        if (*n == 65535)
            return false; /* a TIFF count is 16 bits */
        nums[(*n)++] = v;
        p += l;
        if (comma && ++p == end)
            return false; /* a trailing comma */
    }
    return *n > 0;
}

/* Walks the text form: calls `use` for each line (when not NULL). Returns
 * false on the first line that is not well formed, or a tag given twice. */
static bool geo_walk(const char *geo, TIFF *use)
{
    size_t total = strlen(geo);
    if (total == 0)
        return false;
    double *nums = st_malloc((total + 1) * sizeof(double));
    char *ascii = st_malloc(total + 1);
    uint16_t *shorts = st_malloc((total + 1) * sizeof(uint16_t));
    bool ok = nums && ascii && shorts, seen[GEO_TAGS] = {false};
    for (const char *line = geo; ok && *line;) {
        const char *nl = strchr(line, '\n');
        if (!nl) {
            ok = false; /* every line ends */
            break;
        }
        const geo_tag *tag;
        size_t n;
        ok = geo_parse_line(line, (size_t)(nl - line), &tag, nums, &n, ascii);
        if (ok && seen[tag - geo_tags])
            ok = false;
        if (ok)
            seen[tag - geo_tags] = true;
        if (ok && use && tag->type == TIFF_ASCII)
            ok = TIFFSetField(use, tag->tag, ascii) == 1;
        else if (ok && use && tag->type == TIFF_DOUBLE)
            ok = TIFFSetField(use, tag->tag, (uint16_t)n, nums) == 1;
        else if (ok && use) {
            for (size_t i = 0; i < n; i++)
                shorts[i] = (uint16_t)nums[i];
            ok = TIFFSetField(use, tag->tag, (uint16_t)n, shorts) == 1;
        }
        line = nl + 1;
    }
    free(nums);
    free(ascii);
    free(shorts);
    return ok;
}

bool st_geo_valid(const char *geo) { return geo && geo_walk(geo, NULL); }

/* The note: further images, and the GeoTIFF tags kept. */
static void note_tags(TIFF *tif, st_image *img, const char *names)
{
    if (names[0])
        snprintf(img->note, sizeof img->note, "GeoTIFF tags %s kept with the map, not interpreted",
                 names);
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
    char names[120];
    rc = geo_from_tiff(tif, &out->geo, names, sizeof names);
    if (!rc)
        note_tags(tif, out, names);
done:
    if (tif)
        TIFFClose(tif);
    TIFFSetErrorHandler(old_err);
    TIFFSetWarningHandler(old_warn);
    if (rc)
        st_image_free(out);
    return rc;
}

/* ---- the writer ---- */

typedef struct tiff_check {
    const st_image *img;
    int bits;
} tiff_check;

/* Reads the written file back through st_tiff_read and compares its layout,
 * every sample and the GeoTIFF tags with what was meant. */
static int tiff_check_file(const char *tmp, void *user)
{
    const tiff_check *c = user;
    const st_image *img = c->img;
    st_image back;
    int rc = st_tiff_read(tmp, &back);
    if (rc)
        return st_fail(ST_ERR_IO, "the file cannot be read back (%s)", st_error_detail());
    if (back.w != img->w || back.h != img->h || back.nch != img->nch || back.bits != c->bits)
        rc = st_fail(ST_ERR_IO, "the file read back has another size or layout");
    size_t n = (size_t)img->w * (size_t)img->h * (size_t)img->nch;
    for (size_t i = 0; !rc && i < n; i++) {
        float want = c->bits == 16 ? (float)st_code16(img->px[i]) / 65535.0f : img->px[i];
        if (memcmp(&want, &back.px[i], sizeof want))
            rc = st_fail(ST_ERR_IO,
                         "the file read back differs from what was written (texel "
                         "%zu)",
                         i / (size_t)img->nch);
    }
    if (!rc && (img->geo ? !back.geo || strcmp(img->geo, back.geo) : back.geo != NULL))
        rc = st_fail(ST_ERR_IO, "the GeoTIFF tags read back differ from those written");
    st_image_free(&back);
    return rc;
}

/* The header and the rows, into an open TIFF. */
static int write_tiff(TIFF *tif, const st_image *img, int bits, unsigned char *row)
{
    bool grey = img->nch <= 2;
    TIFFSetField(tif, TIFFTAG_IMAGEWIDTH, (uint32_t)img->w);
    TIFFSetField(tif, TIFFTAG_IMAGELENGTH, (uint32_t)img->h);
    TIFFSetField(tif, TIFFTAG_SAMPLESPERPIXEL, (uint16_t)img->nch);
    TIFFSetField(tif, TIFFTAG_BITSPERSAMPLE, (uint16_t)bits);
    TIFFSetField(tif, TIFFTAG_SAMPLEFORMAT,
                 (uint16_t)(bits == 16 ? SAMPLEFORMAT_UINT : SAMPLEFORMAT_IEEEFP));
    TIFFSetField(tif, TIFFTAG_PHOTOMETRIC,
                 (uint16_t)(grey ? PHOTOMETRIC_MINISBLACK : PHOTOMETRIC_RGB));
    TIFFSetField(tif, TIFFTAG_PLANARCONFIG, (uint16_t)PLANARCONFIG_CONTIG);
    if (img->nch == 2 || img->nch == 4) {
        /* strata's channels past grey or RGB are layers or normals, not an
         * alpha a viewer should apply */
        uint16_t extra = EXTRASAMPLE_UNSPECIFIED;
        TIFFSetField(tif, TIFFTAG_EXTRASAMPLES, (uint16_t)1, &extra);
    }
    if (TIFFIsCODECConfigured(COMPRESSION_ADOBE_DEFLATE)) {
        TIFFSetField(tif, TIFFTAG_COMPRESSION, (uint16_t)COMPRESSION_ADOBE_DEFLATE);
        TIFFSetField(tif, TIFFTAG_PREDICTOR,
                     (uint16_t)(bits == 16 ? PREDICTOR_HORIZONTAL : PREDICTOR_FLOATINGPOINT));
    }
    TIFFSetField(tif, TIFFTAG_ROWSPERSTRIP, TIFFDefaultStripSize(tif, 0));
    TIFFSetField(tif, TIFFTAG_SOFTWARE, "strata");
    if (img->geo && !geo_walk(img->geo, tif))
        return st_fail(ST_ERR_ARG, "the GeoTIFF tags kept with the map are not well formed");
    size_t per_row = (size_t)img->w * (size_t)img->nch;
    for (int y = 0; y < img->h; y++) {
        const float *src = img->px + (size_t)y * per_row;
        for (size_t i = 0; i < per_row; i++) {
            if (bits == 16) {
                uint16_t v = st_code16(src[i]);
                memcpy(row + 2 * i, &v, 2);
            } else {
                memcpy(row + 4 * i, &src[i], 4);
            }
        }
        if (TIFFWriteScanline(tif, row, (uint32_t)y, 0) < 0)
            return ST_ERR_IO;
    }
    return TIFFFlush(tif) == 1 ? ST_OK : ST_ERR_IO;
}

int st_tiff_write(const char *path, const st_image *img, int bits)
{
    if (img->nch < 1 || img->nch > 4 || (bits != 16 && bits != 32))
        return st_fail(ST_ERR_ARG,
                       "cannot write '%s': strata writes TIFF as 1 to 4 channels of "
                       "16-bit integers or float32",
                       path);
    size_t per_row = (size_t)img->w * (size_t)img->nch;
    unsigned char *row = st_malloc(per_row * (size_t)(bits / 8));
    if (!row)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    st_afile f;
    int rc = st_afile_open(&f, path);
    if (rc) {
        free(row);
        return rc;
    }
    st_tiff_register_tags();
    TIFFErrorHandler old_err = TIFFSetErrorHandler(on_tiff_error);
    TIFFErrorHandler old_warn = TIFFSetWarningHandler(NULL);
    tiff_msg[0] = '\0';
    /* past 4 GiB of samples a classic TIFF cannot point at its strips */
    double raw = (double)per_row * (double)img->h * (double)(bits / 8);
    int fd = dup(f.fd);
    TIFF *tif = fd < 0 ? NULL : TIFFFdOpen(fd, f.tmp, raw > 3.5e9 ? "w8" : "w");
    if (!tif && fd >= 0)
        close(fd);
    rc = tif ? write_tiff(tif, img, bits, row) : ST_ERR_IO;
    if (tif)
        TIFFClose(tif);
    TIFFSetErrorHandler(old_err);
    TIFFSetWarningHandler(old_warn);
    free(row);
    if (rc) {
        st_afile_abort(&f);
        return rc == ST_ERR_IO ? st_fail(ST_ERR_IO, "cannot write '%s': %s", path,
                                         tiff_msg[0] ? tiff_msg : strerror(errno))
                               : rc;
    }
    tiff_check chk = {img, bits};
    return st_afile_commit_checked(&f, tiff_check_file, &chk);
}
