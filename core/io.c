#include "io.h"

#include <ctype.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "pyramid.h"
#include "alloc.h"
#include "result.h"

int st_check_input(const char *path)
{
    struct stat sb;
    if (stat(path, &sb) != 0)
        return st_fail(ST_ERR_NOFILE, "cannot read '%s': %s", path,
                       errno == ENOENT ? "no such file" : strerror(errno));
    if (!S_ISREG(sb.st_mode))
        return st_fail(ST_ERR_FORMAT, "cannot read '%s': not a regular file", path);
    return ST_OK;
}

void st_image_name_rgba(st_image *img)
{
    static const char names[4][2] = {"R", "G", "B", "A"};
    for (int c = 0; c < 4; c++)
        memcpy(img->names[c], names[c], 2);
}

void st_image_free(st_image *img)
{
    if (!img)
        return;
    free(img->px);
    img->px = NULL;
    img->w = img->h = img->nch = 0;
}

int st_image_alloc(st_image *img, int w, int h, int nch)
{
    memset(img, 0, sizeof *img);
    if (w < 1 || h < 1 || w > ST_MAX_DIM || h > ST_MAX_DIM || nch < 1 ||
        nch > ST_IMAGE_MAX_CHANNELS)
        return st_fail(ST_ERR_LIMIT, "image size %dx%dx%d is outside the limits", w, h, nch);
    size_t n = (size_t)w * (size_t)h * (size_t)nch;
    img->px = st_calloc(n, sizeof(float));
    if (!img->px)
        return st_fail(ST_ERR_NOMEM, "out of memory for a %dx%d image", w, h);
    img->w = w;
    img->h = h;
    img->nch = nch;
    return ST_OK;
}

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

static int channel_of(const st_image *img, const char *name)
{
    for (int c = 0; c < img->nch; c++)
        if (!strcmp(img->names[c], name))
            return c;
    return -1;
}

/* Fills the map from an image: four channels are R, G, B, A heights; one
 * height field otherwise. */
static int map_from_image(const st_image *img, const int src[4], bool single, bool depth_conv,
                          st_map **out)
{
    int rc = st_map_create(img->w, img->h, out);
    if (rc)
        return rc;
    size_t n = (size_t)img->w * (size_t)img->h;
    for (size_t i = 0; i < n; i++) {
        const float *s = img->px + i * (size_t)img->nch;
        float *t = (*out)->px + i * 4;
        if (single) {
            float v = s[src[0]];
            t[ST_R] = depth_conv ? 1.0f - v : v;
            t[ST_G] = t[ST_B] = t[ST_A] = 0.0f;
        } else {
            for (int c = 0; c < 4; c++)
                t[c] = depth_conv ? 1.0f - s[src[c]] : s[src[c]];
        }
    }
    return ST_OK;
}

int st_map_load(const char *path, const st_load_opts *opts, st_map **out, st_load_info *info)
{
    *out = NULL;
    st_load_info dummy;
    if (!info)
        info = &dummy;
    memset(info, 0, sizeof *info);
    bool depth_conv = opts && opts->depth_convention;
    char eb[8];
    const char *ext = st_path_ext(path, eb);
    st_image img;
    int rc, src[4] = {0, 1, 2, 3};
    bool single;
    if (!strcmp(ext, "exr")) {
        info->format = "exr";
        rc = st_exr_read(path, &img);
        if (rc)
            return rc;
        int r = channel_of(&img, "R"), g = channel_of(&img, "G"), b = channel_of(&img, "B"),
            a = channel_of(&img, "A"), y = channel_of(&img, "Y");
        if (r >= 0 && g >= 0 && b >= 0 && a >= 0) {
            single = false;
            src[0] = r, src[1] = g, src[2] = b, src[3] = a;
        } else if (img.nch == 1 && (y >= 0 || r >= 0)) {
            single = true;
            src[0] = 0;
        } else {
            st_image_free(&img);
            return st_fail(ST_ERR_FORMAT,
                           "cannot read '%s': expected channels R,G,B,A, or a single Y or R "
                           "channel",
                           path);
        }
        depth_conv = false; /* EXR maps always hold heights */
    } else if (!strcmp(ext, "png") || !strcmp(ext, "tga")) {
        info->format = ext[0] == 'p' ? "png" : "tga";
        rc = st_stb_read(path, &img);
        if (rc)
            return rc;
        single = img.nch != 4;
    } else {
        return st_fail(ST_ERR_FORMAT, "cannot read '%s': unknown file type (expected .exr, .png "
                       "or .tga)", path);
    }
    info->single_channel = single;
    rc = map_from_image(&img, src, single, depth_conv, out);
    float depth = img.depth;
    int tile = img.tile_size;
    st_image_free(&img);
    if (rc)
        return rc;
    rc = st_map_check_finite(*out);
    if (rc) {
        char why[256];
        snprintf(why, sizeof why, "%s", st_error_detail());
        st_map_destroy(out);
        return st_fail(rc, "cannot read '%s': %s", path, why);
    }
    if (depth > 0.0f && depth < 1e9f)
        (*out)->depth = depth;
    if (tile >= 8 && tile <= 4096)
        (*out)->tile_size = tile;
    info->canonicalized = st_map_canonicalize(*out);
    return ST_OK;
}

int st_map_save(const char *path, const st_map *m)
{
    st_image img = {.w = m->w, .h = m->h, .nch = 4, .px = m->px, .depth = m->depth,
                    .tile_size = m->tile_size};
    st_image_name_rgba(&img); /* the EXR stores them alphabetically */
    return st_exr_write(path, &img, ST_EXR_FLOAT);
}

int st_write_by_extension(const char *path, int w, int h, int n, const float *px,
                          const char *const *names, bool half, bool encode_signed)
{
    char eb[8];
    const char *ext = st_path_ext(path, eb);
    if (!strcmp(ext, "exr")) {
        st_image img = {.w = w, .h = h, .nch = n, .px = (float *)px};
        for (int c = 0; c < n; c++)
            snprintf(img.names[c], sizeof img.names[c], "%s", names[c]);
        return st_exr_write(path, &img, half ? ST_EXR_HALF : ST_EXR_FLOAT);
    }
    bool png = !strcmp(ext, "png");
    if (!png && strcmp(ext, "tga"))
        return st_fail(ST_ERR_ARG, "cannot write '%s': unknown file type (expected .exr, .png or "
                       ".tga)", path);
    st_image img;
    int rc = st_image_alloc(&img, w, h, n);
    if (rc)
        return rc;
    size_t count = (size_t)w * (size_t)h * (size_t)n;
    for (size_t i = 0; i < count; i++)
        img.px[i] = encode_signed ? 0.5f + 0.5f * px[i] : px[i];
    rc = png ? st_png_write(path, &img, 16) : st_tga_write(path, &img);
    st_image_free(&img);
    return rc;
}

int st_pyramid_save_dir(const st_pyramid *p, const char *dir)
{
    if (mkdir(dir, 0777) != 0 && errno != EEXIST)
        return st_fail(ST_ERR_IO, "cannot create directory '%s': %s", dir, strerror(errno));
    for (int k = 0; k < p->levels; k++) {
        char file[4096];
        snprintf(file, sizeof file, "%s/level_%02d.exr", dir, k);
        st_image img = {.w = p->lv[k].w, .h = p->lv[k].h, .nch = 4, .px = p->lv[k].px};
        st_image_name_rgba(&img);
        int rc = st_exr_write(file, &img, ST_EXR_FLOAT);
        if (rc)
            return rc;
    }
    return ST_OK;
}
