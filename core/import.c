/* import.c: how a file becomes a map (st_map_load).
 *
 * Three steps. The file's format is found (its extension, or its first
 * bytes), and its reader gives an st_image of named float channels. The
 * channels that hold heights are chosen: the one asked for, or by what the
 * image looks like (grey, four layers, a normal map, colour). The heights
 * are checked (finite, in [0,1] unless normalized), turned from depth when
 * asked, and become canonical texels. Every step adds to the one line that
 * tells the user how the file was read. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "afile.h"
#include "io.h"
#include "progress.h"
#include "result.h"

typedef enum file_format { F_UNKNOWN, F_EXR, F_PNG, F_TGA, F_BMP, F_JPEG, F_TIFF, F_RAW16 } file_format;

static const char *const format_names[] = {"", "EXR", "PNG", "TGA", "BMP", "JPEG", "TIFF", "RAW16"};
static const char *const format_ids[] = {"", "exr", "png", "tga", "bmp", "jpeg", "tiff", "raw16"};

static file_format format_of_ext(const char *ext)
{
    static const struct {
        const char *ext;
        file_format f;
    } exts[] = {{"exr", F_EXR},  {"png", F_PNG},   {"tga", F_TGA},  {"bmp", F_BMP},
                {"jpg", F_JPEG}, {"jpeg", F_JPEG}, {"tif", F_TIFF}, {"tiff", F_TIFF},
                {"r16", F_RAW16}, {"raw", F_RAW16}};
    for (size_t i = 0; i < sizeof exts / sizeof exts[0]; i++)
        if (!strcmp(ext, exts[i].ext))
            return exts[i].f;
    return F_UNKNOWN;
}

/* The format the first bytes announce, or F_UNKNOWN (TGA and RAW16 announce
 * nothing). */
static file_format format_of_magic(const char *path)
{
    unsigned char b[4] = {0};
    FILE *f = fopen(path, "rb");
    if (!f)
        return F_UNKNOWN;
    size_t n = fread(b, 1, sizeof b, f);
    fclose(f);
    if (n < 2)
        return F_UNKNOWN;
    if (n == 4 && b[0] == 0x76 && b[1] == 0x2f && b[2] == 0x31 && b[3] == 0x01)
        return F_EXR;
    if (n == 4 && b[0] == 0x89 && b[1] == 'P' && b[2] == 'N' && b[3] == 'G')
        return F_PNG;
    if (n >= 3 && b[0] == 0xff && b[1] == 0xd8 && b[2] == 0xff)
        return F_JPEG;
    if (b[0] == 'B' && b[1] == 'M')
        return F_BMP;
    if (n == 4 && ((b[0] == 'I' && b[1] == 'I' && b[2] == 42 && b[3] == 0) ||
                   (b[0] == 'M' && b[1] == 'M' && b[2] == 0 && b[3] == 42)))
        return F_TIFF;
    return F_UNKNOWN;
}

/* RAW16 is taken by its name alone (its samples could spell any magic);
 * any other file whose bytes name a format is read as that format. */
static file_format format_of(const char *path)
{
    char eb[8];
    file_format by_ext = format_of_ext(st_path_ext(path, eb));
    if (by_ext == F_RAW16)
        return by_ext;
    file_format by_magic = format_of_magic(path);
    return by_magic != F_UNKNOWN ? by_magic : by_ext;
}

/* An EXR asked for --channel Y without one: its R, G, B when it has them
 * (the luminance, as for the other formats), read whole into img. */
static bool exr_luminance(const char *path, const char *channel, st_image *img)
{
    if (strcmp(channel, "Y") && strcmp(channel, "y"))
        return false;
    if (st_exr_read_layers(path, img))
        return false;
    if (st_image_channel(img, "R") >= 0 && st_image_channel(img, "G") >= 0 &&
        st_image_channel(img, "B") >= 0)
        return true;
    st_image_free(img);
    return false;
}

/* Reads the file; *named is set when img holds only the EXR channel
 * --channel names. */
static int read_file(const char *path, file_format f, const st_load_opts *o, st_image *img,
                     bool *named)
{
    *named = false;
    switch (f) {
    /* a map's file, read into the channels it says its texels need, where
     * the values go in as they are */
    case F_EXR:
        if (o->channel) {
            int rc = st_exr_read_channel(path, o->channel, img);
            if (rc != ST_ERR_FORMAT) {
                *named = rc == ST_OK;
                return rc;
            }
            char why[512];
            snprintf(why, sizeof why, "%s", st_error_detail());
            return exr_luminance(path, o->channel, img) ? ST_OK
                                                        : st_fail(ST_ERR_FORMAT, "%s", why);
        }
        return !o->normalize && !o->depth_convention ? st_exr_read_map(path, img)
                                                     : st_exr_read_layers(path, img);
    case F_PNG:
    case F_TGA:
    case F_BMP:
    case F_JPEG: return st_stb_read(path, img);
    case F_TIFF: return st_tiff_read(path, img);
    case F_RAW16: return st_raw16_read(path, o->raw_size[0], o->raw_size[1], img);
    default:
        return st_fail(ST_ERR_FORMAT, "cannot read '%s': unknown file type (expected .exr, .png, "
                       ".tga, .bmp, .jpg, .tif, .r16 or .raw)", path);
    }
}

/* ---- which channels hold the heights ---- */

#define LUMINANCE (-1) /* a "channel": the Rec. 709 luminance of R, G, B */

typedef struct choice {
    bool single;
    int src[4];       /* four layers: image channels of R, G, B, A */
    int ch;           /* one height field: an image channel, or LUMINANCE */
    int rgb[3];       /* R, G, B for LUMINANCE */
    char how[160];    /* "as four layers R,G,B,A", ... */
    char hint[200];   /* advice for the user, or "" */
} choice;

static void channel_list(const st_image *img, char *buf, size_t n)
{
    buf[0] = '\0';
    for (int c = 0; c < img->nch + img->pad; c++) {
        size_t len = strlen(buf);
        snprintf(buf + len, n - len, "%s%s", c ? "," : "", img->names[c]);
    }
}

static float value_at(const st_image *img, const choice *ch, size_t i)
{
    const float *s = img->px + i * (size_t)img->nch;
    if (ch->ch == LUMINANCE)
        return 0.2126f * s[ch->rgb[0]] + 0.7152f * s[ch->rgb[1]] + 0.0722f * s[ch->rgb[2]];
    return s[ch->ch];
}

static bool all_grey(const st_image *img, int r, int g, int b)
{
    size_t n = (size_t)img->w * (size_t)img->h;
    for (size_t i = 0; i < n; i++) {
        const float *s = img->px + i * (size_t)img->nch;
        if (s[r] != s[g] || s[g] != s[b])
            return false;
    }
    return true;
}

static bool all_canonical(const st_image *img, int r, int g, int b, int a)
{
    size_t n = (size_t)img->w * (size_t)img->h;
    for (size_t i = 0; i < n; i++) {
        const float *s = img->px + i * (size_t)img->nch;
        float t[4] = {s[r], s[g], s[b], s[a]};
        if (!st_texel_is_canonical(t))
            return false;
    }
    return true;
}

static bool all_one(const st_image *img, int c)
{
    size_t n = (size_t)img->w * (size_t)img->h;
    for (size_t i = 0; i < n; i++)
        if (img->px[i * (size_t)img->nch + (size_t)c] != 1.0f)
            return false;
    return true;
}

/* R, G, B read as 2v - 1 are unit vectors facing up: a normal map. Tools
 * filter and quantize them, so most (not all) are near unit length. */
static bool unit_normals(const st_image *img, int r, int g, int b)
{
    /* at least 80 % unit length and 95 % facing up; the scan stops as soon
     * as either can no longer hold (at once, for a height map) */
    size_t n = (size_t)img->w * (size_t)img->h, not_unit = 0, down = 0;
    double most_not_unit = 0.2 * (double)n, most_down = 0.05 * (double)n;
    for (size_t i = 0; i < n && n >= 4; i++) {
        const float *s = img->px + i * (size_t)img->nch;
        float x = 2.0f * s[r] - 1.0f, y = 2.0f * s[g] - 1.0f, z = 2.0f * s[b] - 1.0f;
        not_unit += !(fabsf(sqrtf(x * x + y * y + z * z) - 1.0f) < 0.2f);
        down += !(z > 0.0f);
        if ((double)not_unit > most_not_unit || (double)down > most_down)
            return false;
    }
    return n >= 4;
}

/* --channel NAME. An EXR read with that channel alone (`named`) gives it;
 * an image's R, G, B, A and Y (an EXR's too, read whole for a Y it lacks)
 * are found by its layout. */
static int choose_named(const char *path, const st_image *img, bool named, const char *name,
                        choice *ch)
{
    ch->single = true;
    if (named) {
        ch->ch = 0;
        snprintf(ch->how, sizeof ch->how, "as one height field from channel %s", img->names[0]);
        return ST_OK;
    }
    int y = st_image_channel(img, "Y"), r = st_image_channel(img, "R"), a = st_image_channel(img, "A");
    char upper[4] = "";
    if (strlen(name) == 1)
        upper[0] = (char)(name[0] & ~0x20);
    int g = st_image_channel(img, "G"), b = st_image_channel(img, "B");
    const int missing = -2;
    ch->ch = missing;
    if (upper[0] == 'A' && a >= 0)
        ch->ch = a;
    else if (upper[0] == 'R' || upper[0] == 'G' || upper[0] == 'B') {
        int c = st_image_channel(img, upper);
        ch->ch = y >= 0 ? y : c >= 0 ? c : missing;
    } else if (upper[0] == 'Y' && y >= 0)
        ch->ch = y;
    else if (upper[0] == 'Y' && r >= 0 && g >= 0 && b >= 0) {
        ch->ch = LUMINANCE;
        ch->rgb[0] = r, ch->rgb[1] = g, ch->rgb[2] = b;
    }
    if (ch->ch == missing) {
        char list[64];
        channel_list(img, list, sizeof list);
        return st_fail(ST_ERR_ARG, "cannot read '%s' with --channel %s: it has channels %s "
                       "(images take R, G, B, A or Y)", path, name, list);
    }
    if (ch->ch == LUMINANCE)
        snprintf(ch->how, sizeof ch->how, "as one height field: the luminance of its R,G,B");
    else if (y >= 0 && upper[0] != 'A' && upper[0] != 'Y')
        snprintf(ch->how, sizeof ch->how, "as one height field from its grey (%s)", upper);
    else
        snprintf(ch->how, sizeof ch->how, "as one height field from channel %s", upper);
    return ST_OK;
}

/* No --channel: what the image looks like decides. */
static int choose_detect(const char *path, const st_image *img, choice *ch)
{
    int r = st_image_channel(img, "R"), g = st_image_channel(img, "G"), b = st_image_channel(img, "B"),
        a = st_image_channel(img, "A"), y = st_image_channel(img, "Y");
    bool rgb = r >= 0 && g >= 0 && b >= 0;
    const char *alpha = a >= 0 && !all_one(img, a) ? ", its alpha ignored" : "";
    /* grey: R = G = B everywhere, unless the texels are already canonical
     * four layers (then R = G = B only where they are empty) */
    if (rgb && all_grey(img, r, g, b) && !(a >= 0 && all_canonical(img, r, g, b, a))) {
        ch->single = true;
        ch->ch = r;
        snprintf(ch->how, sizeof ch->how, "as one height field: its grey (R = G = B)%s", alpha);
        return ST_OK;
    }
    if (rgb && a >= 0) {
        ch->single = false;
        ch->src[0] = r, ch->src[1] = g, ch->src[2] = b, ch->src[3] = a;
        snprintf(ch->how, sizeof ch->how, "as four layers R,G,B,A");
        if (unit_normals(img, r, g, b))
            snprintf(ch->hint, sizeof ch->hint, "its R,G,B hold unit normals: if A is the height, "
                     "add --channel A");
        return ST_OK;
    }
    ch->single = true;
    if (img->nch == 1 || y >= 0) {
        ch->ch = y >= 0 ? y : 0;
        if (img->nch == 1 && !strcmp(img->names[0], "Y"))
            snprintf(ch->how, sizeof ch->how, "as one height field");
        else
            snprintf(ch->how, sizeof ch->how, "as one height field from channel %s%s",
                     img->names[ch->ch], img->nch > 1 && a >= 0 ? alpha : "");
        return ST_OK;
    }
    if (rgb) {
        if (unit_normals(img, r, g, b))
            return st_fail(ST_ERR_FORMAT, "cannot read '%s': its R,G,B hold unit normals and no "
                           "height (--channel reads one channel anyway)", path);
        ch->ch = LUMINANCE;
        ch->rgb[0] = r, ch->rgb[1] = g, ch->rgb[2] = b;
        snprintf(ch->how, sizeof ch->how, "as one height field: the luminance of its colour R,G,B "
                 "(--channel reads one channel)");
        return ST_OK;
    }
    char list[256];
    channel_list(img, list, sizeof list);
    return st_fail(ST_ERR_FORMAT, "cannot read '%s': its channels %s hold no R,G,B,A and no Y "
                   "(--channel NAME reads the one that holds heights)", path, list);
}

/* ---- the heights ---- */

/* The line's description of the file: "PNG, 256x256, 16-bit grey". */
static void describe(const st_image *img, file_format f, char *buf, size_t n)
{
    char list[128];
    static const char *const layouts[5] = {"", "grey", "grey + alpha", "RGB", "RGBA"};
    if (f == F_EXR)
        channel_list(img, list, sizeof list);
    else
        snprintf(list, sizeof list, "%s", img->nch <= 4 ? layouts[img->nch] : "?");
    snprintf(buf, n, "%s, %dx%d, %s %s", format_names[f], img->w, img->h, img->sample, list);
}

static void line_add(char *line, size_t n, const char *fmt, const char *arg)
{
    size_t len = strlen(line);
    if (arg && arg[0])
        snprintf(line + len, n - len, fmt, arg);
}

/* Fills the map's texels with the chosen values (still unchecked): one
 * channel for a single height field, else four. */
static void fill(st_map *m, const st_image *img, const choice *ch)
{
    size_t n = (size_t)m->w * (size_t)m->h;
    for (size_t i = 0; i < n; i++) {
        float *t = m->px + i * (size_t)m->ch;
        if (ch->single) {
            t[ST_R] = value_at(img, ch, i);
        } else {
            const float *s = img->px + i * (size_t)img->nch;
            for (int c = 0; c < 4; c++)
                t[c] = s[ch->src[c]];
        }
    }
}

typedef struct range {
    double lo, hi;
    size_t nodata;
    bool finite; /* no NaN or infinite value among the heights */
} range;

static bool is_nodata(const st_image *img, const choice *ch, float v)
{
    return ch->single && img->has_nodata && v == img->nodata;
}

/* The range of the values that are heights (no-data texels excluded). */
static range value_range(const st_map *m, const st_image *img, const choice *ch)
{
    range r = {INFINITY, -INFINITY, 0, true};
    size_t n = (size_t)m->w * (size_t)m->h;
    int used = m->ch;
    if (!ch->single) {
        /* no no-data: one pass without branches over every float, which
         * also finds any NaN or infinity (an exponent of all ones) */
        float lo = INFINITY, hi = -INFINITY;
        uint32_t bad = 0;
        for (size_t i = 0; i < n * (size_t)used; i++) {
            uint32_t u;
            memcpy(&u, &m->px[i], sizeof u);
            bad |= (u & 0x7f800000u) == 0x7f800000u;
            lo = m->px[i] < lo ? m->px[i] : lo;
            hi = m->px[i] > hi ? m->px[i] : hi;
        }
        r.lo = lo;
        r.hi = hi;
        r.finite = bad == 0;
        return r;
    }
    r.finite = st_map_check_finite(m) == ST_OK;
    for (size_t i = 0; i < n; i++)
        for (int c = 0; c < used; c++) {
            float v = m->px[i * (size_t)used + (size_t)c];
            if (is_nodata(img, ch, v)) {
                r.nodata++;
                continue;
            }
            r.lo = v < r.lo ? v : r.lo;
            r.hi = v > r.hi ? v : r.hi;
        }
    return r;
}

/* Checks, normalizes and converts the values into heights. */
static int make_heights(const char *path, st_map *m, const st_image *img, const choice *ch,
                        const st_load_opts *o, st_load_info *info)
{
    range r = value_range(m, img, ch);
    int rc = r.finite ? ST_OK : st_map_check_finite(m); /* the detail names the texel */
    if (rc) {
        char why[256];
        snprintf(why, sizeof why, "%s", st_error_detail());
        return st_fail(rc, "cannot read '%s': %s", path, why);
    }
    info->nodata = r.nodata;
    if (r.lo > r.hi)
        r.lo = r.hi = 0.0; /* every texel is no-data */
    double unit = img->unit > 1.0 ? img->unit : 1.0;
    /* a file in source units that says which (export --units source): its
     * values go back onto [0,1] by those units, and the map keeps them */
    if (img->source_values && !o->normalize) {
        size_t all = (size_t)m->w * (size_t)m->h * (size_t)m->ch;
        double at0 = img->units.at0, span = img->units.at1 - img->units.at0;
        for (size_t i = 0; i < all; i++) {
            double h = ((double)m->px[i] - at0) / span;
            h = h < 0.0 ? 0.0 : h > 1.0 ? 1.0 : h;
            m->px[i] = (float)(o->depth_convention ? 1.0 - h : h);
        }
        m->units = img->units;
        return ST_OK;
    }
    if (o->normalize && r.hi == r.lo)
        return st_fail(ST_ERR_VALUE, "cannot read '%s' with --normalize: every height is %g, so "
                       "there is no range to map onto [0,1]", path, r.lo * unit);
    if (!o->normalize && (r.lo < 0.0 || r.hi > 1.0))
        return st_fail(ST_ERR_VALUE, "cannot read '%s' %s: its heights span [%g, %g], outside "
                       "[0,1] (--normalize maps that range onto [0,1])", path, ch->how,
                       r.lo * unit, r.hi * unit);
    size_t n = (size_t)m->w * (size_t)m->h;
    int used = m->ch;
    if (!r.nodata && !o->normalize && !o->depth_convention)
        n = 0; /* the values are the heights */
    for (size_t i = 0; i < n; i++)
        for (int c = 0; c < used; c++) {
            float *v = &m->px[i * (size_t)used + (size_t)c];
            if (is_nodata(img, ch, *v)) {
                *v = 0.0f; /* floor */
                continue;
            }
            if (o->normalize) {
                double h = ((double)*v - r.lo) / (r.hi - r.lo);
                *v = (float)(h < 0.0 ? 0.0 : h > 1.0 ? 1.0 : h);
            }
            if (o->depth_convention)
                *v = 1.0f - *v;
        }
    if (o->normalize) {
        /* the range in the file's own values: its integer codes, or the
         * units the file already kept */
        double lo = unit > 1.0 ? round(r.lo * unit) : r.lo, hi = unit > 1.0 ? round(r.hi * unit) : r.hi;
        if (img->units.set) {
            double span = img->units.at1 - img->units.at0;
            lo = img->units.at0 + r.lo * span;
            hi = img->units.at0 + r.hi * span;
        }
        m->units = o->depth_convention ? (st_units){true, hi, lo} : (st_units){true, lo, hi};
    } else {
        m->units = img->units;
    }
    return ST_OK;
}

/* The one line. */
static void tell(const char *path, const st_image *img, file_format f, const choice *ch,
                 const st_load_opts *o, const st_map *m, st_load_info *info)
{
    char desc[160], part[160];
    describe(img, f, desc, sizeof desc);
    char *line = info->how;
    size_t n = sizeof info->how;
    /* four channels that hold one height field are called one */
    bool four = !strcmp(ch->how, "as four layers R,G,B,A");
    snprintf(line, n, "read '%s' (%s) %s", path, desc,
             four && m->ch == 1 ? "as one height field (R; G, B and A empty)" : ch->how);
    if (img->source_values && !o->normalize) {
        snprintf(part, sizeof part, "; from its source units, [%g, %g] onto [0,1]", m->units.at0,
                 m->units.at1);
        line_add(line, n, "%s", part);
    }
    if (o->normalize) {
        double lo = m->units.at0 < m->units.at1 ? m->units.at0 : m->units.at1;
        double hi = m->units.at0 < m->units.at1 ? m->units.at1 : m->units.at0;
        snprintf(part, sizeof part, "; normalized [%g, %g] onto [0,1]", lo, hi);
        line_add(line, n, "%s", part);
    }
    if (o->depth_convention)
        line_add(line, n, "%s", img->tile_size > 0
                                    ? "; depth map: height = 1 - depth, though a strata "
                                      "document holds heights (without --depth-map it reads "
                                      "as saved)"
                                    : "; depth map: height = 1 - depth");
    if (info->nodata) {
        snprintf(part, sizeof part, "; %zu no-data texels (GDAL_NODATA %g) read as floor",
                 info->nodata, img->nodata * (img->unit > 1.0 ? img->unit : 1.0));
        line_add(line, n, "%s", part);
    }
    if (info->canonicalized) {
        snprintf(part, sizeof part, "; canonicalized %zu texel%s", info->canonicalized,
                 info->canonicalized == 1 ? "" : "s");
        line_add(line, n, "%s", part);
    }
    line_add(line, n, "; %s", img->note);
    line_add(line, n, "; %s", ch->hint);
}

int st_map_load(const char *path, const st_load_opts *opts, st_map **out, st_load_info *info)
{
    *out = NULL;
    st_load_info dummy;
    st_load_opts none = {0};
    if (!info)
        info = &dummy;
    if (!opts)
        opts = &none;
    memset(info, 0, sizeof *info);
    int rc = st_check_input(path);
    if (rc)
        return rc;
    file_format f = format_of(path);
    st_image img;
    bool named;
    st_progress_begin("reading %s", path);
    rc = read_file(path, f, opts, &img, &named);
    st_progress_end(!rc);
    if (rc)
        return rc;
    info->format = format_ids[f];
    choice ch = {.src = {0, 1, 2, 3}};
    if (img.pad) /* R, G, B, A, read into the channels that are not all +0 */
        snprintf(ch.how, sizeof ch.how, "as four layers R,G,B,A");
    else
        rc = opts->channel ? choose_named(path, &img, named, opts->channel, &ch)
                           : choose_detect(path, &img, &ch);
    /* four channels in layer order are the map's texels as they are */
    bool as_is = !rc && !ch.single && img.nch + img.pad == 4 && ch.src[0] == 0 &&
                 ch.src[1] == 1 && ch.src[2] == 2 && ch.src[3] == 3;
    if (as_is) {
        rc = st_map_adopt(img.w, img.h, img.nch, img.px, out);
        if (!rc)
            img.px = NULL;
    } else if (!rc) {
        rc = st_map_create_ch(img.w, img.h, ch.single ? 1 : 4, out);
    }
    if (rc) {
        st_image_free(&img);
        return rc;
    }
    info->single_channel = ch.single;
    if (!as_is)
        fill(*out, &img, &ch);
    rc = make_heights(path, *out, &img, &ch, opts, info);
    if (rc) {
        st_image_free(&img);
        st_map_destroy(out);
        return rc;
    }
    if (img.depth > 0.0f && img.depth < 1e9f)
        (*out)->depth = img.depth;
    if (img.tile_size >= 8 && img.tile_size <= 4096)
        (*out)->tile_size = img.tile_size;
    (*out)->geo = img.geo; /* the map keeps the GeoTIFF tags */
    img.geo = NULL;
    info->canonicalized = st_map_canonicalize(*out);
    st_map_narrow(*out); /* stored in the channels its texels need */
    info->native = f == F_EXR && !ch.single && img.nch + img.pad == 4 && !opts->normalize &&
                   !opts->depth_convention && !img.note[0] && !img.source_values;
    if (!info->native || info->canonicalized)
        tell(path, &img, f, &ch, opts, *out, info);
    st_image_free(&img);
    return ST_OK;
}
