#include "io.h"

#include <ctype.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "afile.h"
#include "pyramid.h"
#include "alloc.h"
#include "result.h"


const char *st_path_ext(const char *path, char buf[8])
{
    const char *dot = strrchr(path, '.'), *slash = strrchr(path, '/');
    buf[0] = '\0';
    if (!dot || (slash && dot < slash) || strlen(dot + 1) > 7)
        return buf;
    size_t i = 0;
    for (const char *p = dot + 1; *p; p++)
        buf[i++] = (char)tolower((unsigned char)*p);
    buf[i] = '\0';
    return buf;
}

int st_map_save(const char *path, const st_map *m)
{
    return st_map_save_with(path, m, ST_EXR_NATIVE_COMPRESSION);
}

/* The document as an RGBA EXR (st_map_write_rgba), with `origin` where
 * there is one. */
static int write_rgba(const char *path, const st_map *m, st_exr_type type,
                      st_exr_compression compression, bool native, const char *origin);

static int save(const char *path, const st_map *m, st_exr_compression compression,
                const char *origin)
{
    char eb[8];
    if (strcmp(st_path_ext(path, eb), "exr"))
        return st_fail(ST_ERR_ARG, "cannot save '%s': a strata document is an .exr file (export "
                       "writes the other formats)", path);
    return write_rgba(path, m, ST_EXR_FLOAT, compression, true, origin);
}

int st_map_save_with(const char *path, const st_map *m, st_exr_compression compression)
{
    return save(path, m, compression, NULL);
}

int st_map_save_recovery(const char *path, const st_map *m, const char *origin)
{
    return save(path, m, ST_EXR_RLE, origin && *origin ? origin : NULL);
}

int st_map_write_rgba(const char *path, const st_map *m, st_exr_type type,
                      st_exr_compression compression, bool native)
{
    return write_rgba(path, m, type, compression, native, NULL);
}

static int write_rgba(const char *path, const st_map *m, st_exr_type type,
                      st_exr_compression compression, bool native, const char *origin)
{
    /* the channels the map does not store are written as the zeros they are */
    st_image img = {.w = m->w, .h = m->h, .nch = m->ch, .pad = 4 - m->ch, .px = m->px};
    if (native) {
        img.depth = m->depth;
        img.tile_size = m->tile_size;
        img.units = m->units;
        img.need = st_map_channels_needed(m); /* by the texels, not by how they are stored */
        img.origin = origin;
    }
    img.geo = m->geo; /* where the map is placed, in every EXR of it; borrowed: img is not freed */
    st_image_name_rgba(&img); /* the EXR stores them alphabetically */
    return st_exr_write_with(path, &img, type, compression);
}

int st_write_by_extension(const char *path, int w, int h, int n, const float *px,
                          const char *const *names, bool half, bool encode_signed)
{
    return st_write_image(path, w, h, n, px, names,
                          &(st_write_opts){.half = half, .encode_signed = encode_signed});
}

int st_write_image(const char *path, int w, int h, int n, const float *px, const char *const *names,
                   const st_write_opts *o)
{
    char eb[8];
    const char *ext = st_path_ext(path, eb);
    if (!strcmp(ext, "exr")) {
        st_image img = {.w = w, .h = h, .nch = n, .px = (float *)px};
        for (int c = 0; c < n; c++)
            snprintf(img.names[c], sizeof img.names[c], "%s", names[c]);
        return st_exr_write(path, &img, o->half ? ST_EXR_HALF : ST_EXR_FLOAT);
    }
    bool tiff = !strcmp(ext, "tif") || !strcmp(ext, "tiff"), codes16 = tiff && o->tiff_bits == 16;
    bool png = !strcmp(ext, "png"), raw = !strcmp(ext, "r16") || !strcmp(ext, "raw");
    if (!tiff && !png && !raw && strcmp(ext, "tga"))
        return st_fail(ST_ERR_ARG,
                       "cannot write '%s': unknown file type (expected .exr, .tif, "
                       ".tiff, .png, .tga, .r16 or .raw)",
                       path);
    if (raw && n != 1)
        return st_fail(ST_ERR_ARG, "cannot write '%s': RAW16 holds one channel, not %d", path, n);
    /* the values as they are (floats), or signed ones moved into [0,1] in a
     * copy for the formats of codes */
    st_image img = {.w = w, .h = h, .nch = n, .px = (float *)px};
    bool copy = o->encode_signed && (!tiff || codes16);
    if (copy) {
        int rc = st_image_alloc(&img, w, h, n);
        if (rc)
            return rc;
        size_t count = (size_t)w * (size_t)h * (size_t)n;
        for (size_t i = 0; i < count; i++)
            img.px[i] = 0.5f + 0.5f * px[i];
    }
    img.geo = (char *)o->geo; /* borrowed, for the write only */
    int rc = tiff  ? st_tiff_write(path, &img, codes16 ? 16 : 32)
             : png ? st_png_write(path, &img, 16)
             : raw ? st_raw16_write(path, &img)
                   : st_tga_write(path, &img);
    img.geo = NULL;
    if (copy)
        st_image_free(&img);
    return rc;
}

int st_pyramid_save_dir(const st_pyramid *p, const st_map *m, const float *bounds,
                        const char *dir)
{
    if (mkdir(dir, 0777) != 0 && errno != EEXIST)
        return st_fail(ST_ERR_IO, "cannot create directory '%s': %s", dir, strerror(errno));
    /* the bounds, which the pyramid does not store, for the write */
    st_image made = {0};
    const st_level *L0 = &p->lv[0];
    bool smooth = p->surface == ST_SURFACE_SMOOTH;
    if (smooth && !bounds) {
        int rc = st_image_alloc(&made, L0->w, L0->h, L0->ch);
        if (rc)
            return rc;
        st_smooth_bounds(m, made.px, L0->ch);
        bounds = made.px;
    }
    int rc = ST_OK;
    for (int k = 0; k < p->levels && !rc; k++) {
        char file[4096];
        snprintf(file, sizeof file, "%s/level_%02d.exr", dir, k);
        const st_level *L = &p->lv[k];
        st_image img = {.w = L->w, .h = L->h, .nch = L->ch, .pad = 4 - L->ch,
                        .px = k == 0 && smooth ? (float *)bounds : L->px}; /* RGBA, pinned */
        st_image_name_rgba(&img);
        rc = st_exr_write(file, &img, ST_EXR_FLOAT);
    }
    st_image_free(&made);
    return rc;
}

typedef struct bytes {
    const void *buf;
    size_t n;
} bytes;

static int bytes_check(const char *tmp, void *user)
{
    const bytes *want = user;
    FILE *f = fopen(tmp, "rb");
    if (!f)
        return st_fail(ST_ERR_IO, "the file cannot be read back");
    char buf[4096];
    size_t at = 0, got;
    int rc = ST_OK;
    while (!rc && (got = fread(buf, 1, sizeof buf, f)) > 0) {
        if (at + got > want->n || memcmp(buf, (const char *)want->buf + at, got))
            rc = st_fail(ST_ERR_IO, "the file read back differs from what was written");
        at += got;
    }
    fclose(f);
    if (!rc && at != want->n)
        rc = st_fail(ST_ERR_IO, "the file read back is shorter than what was written");
    return rc;
}

int st_bytes_write(const char *path, const void *buf, size_t n)
{
    st_afile f;
    int rc = st_afile_open(&f, path);
    if (!rc)
        rc = st_afile_write(&f, buf, n);
    if (rc) {
        st_afile_abort(&f);
        return rc;
    }
    bytes want = {buf, n};
    return st_afile_commit_checked(&f, bytes_check, &want);
}

int st_text_write(const char *path, const char *text)
{
    return st_bytes_write(path, text, strlen(text));
}
