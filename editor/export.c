/* export.c: what `strata export` and the editor's export button write. */
#include "export.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "afile.h"
#include "io.h"
#include "stb_image_write.h"
#include "result.h"

static const char *const rgba_names[4] = {"R", "G", "B", "A"};

int st_export_normals(const st_map *m, st_normal_conv conv, float **nx_out, float **ny_out)
{
    size_t n = (size_t)m->w * (size_t)m->h;
    float *nx = malloc(n * 4 * sizeof(float)), *ny = malloc(n * 4 * sizeof(float));
    if (!nx || !ny) {
        free(nx);
        free(ny);
        return st_fail(ST_ERR_NOMEM, "out of memory for normal maps");
    }
    st_normals_compute(m, (st_rect){0, 0, m->w, m->h}, nx, ny);
    if (conv == ST_NORMALS_GL)
        for (size_t i = 0; i < n * 4; i++)
            ny[i] = -ny[i];
    *nx_out = nx;
    *ny_out = ny;
    return ST_OK;
}

int st_export_layers(const char *prefix, const st_map *m, const float *nx, const float *ny,
                     int surfaces)
{
    size_t n = (size_t)m->w * (size_t)m->h;
    float *hbuf = malloc(n * sizeof(float)), *nbuf = malloc(n * 3 * sizeof(float));
    int rc = (hbuf && nbuf) ? ST_OK : st_fail(ST_ERR_NOMEM, "out of memory");
    static const char *const y_name[1] = {"Y"};
    static const char *const n_names[3] = {"R", "G", "B"};
    for (int s = 0; s < surfaces && !rc; s++) {
        for (size_t i = 0; i < n; i++) {
            const float *t = m->px + i * 4;
            bool present = st_surface_present(t, s);
            hbuf[i] = present ? t[s] : 0.0f;
            float x = present ? nx[i * 4 + s] : 0.0f, y = present ? ny[i * 4 + s] : 0.0f;
            nbuf[i * 3 + 0] = x;
            nbuf[i * 3 + 1] = y;
            nbuf[i * 3 + 2] = st_normal_z(x, y, s);
        }
        char file[4096];
        snprintf(file, sizeof file, "%s_layer%d.png", prefix, s);
        rc = st_write_by_extension(file, m->w, m->h, 1, hbuf, y_name, false, false);
        if (!rc) {
            snprintf(file, sizeof file, "%s_layer%d_normal.png", prefix, s);
            rc = st_write_by_extension(file, m->w, m->h, 3, nbuf, n_names, false, true);
        }
    }
    free(hbuf);
    free(nbuf);
    return rc;
}

int st_export_all(const st_map *m, const char *prefix, st_normal_conv conv)
{
    float *nx = NULL, *ny = NULL;
    int rc = st_export_normals(m, conv, &nx, &ny);
    char file[4096];
    if (!rc) {
        snprintf(file, sizeof file, "%s.height.exr", prefix);
        rc = st_write_by_extension(file, m->w, m->h, 4, m->px, rgba_names, false, false);
    }
    if (!rc) {
        snprintf(file, sizeof file, "%s.nx.exr", prefix);
        rc = st_write_by_extension(file, m->w, m->h, 4, nx, rgba_names, false, true);
    }
    if (!rc) {
        snprintf(file, sizeof file, "%s.ny.exr", prefix);
        rc = st_write_by_extension(file, m->w, m->h, 4, ny, rgba_names, false, true);
    }
    if (!rc) {
        st_map_stats s;
        st_map_stats_compute(m, &s);
        rc = st_export_layers(prefix, m, nx, ny, 2 * s.blocks);
    }
    free(nx);
    free(ny);
    return rc;
}

static void write_cb(void *ctx, void *data, int size) { st_afile_write(ctx, data, (size_t)size); }

int st_write_png_rgb8(const char *path, int w, int h, const unsigned char *rgba, bool bottom_up)
{
    unsigned char *rgb = malloc((size_t)w * (size_t)h * 3);
    if (!rgb)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    for (int y = 0; y < h; y++) {
        const unsigned char *src = rgba + (size_t)(bottom_up ? h - 1 - y : y) * (size_t)w * 4;
        for (int x = 0; x < w; x++)
            memcpy(rgb + ((size_t)y * w + x) * 3, src + (size_t)x * 4, 3);
    }
    st_afile f;
    int rc = st_afile_open(&f, path);
    if (!rc) {
        int ok = stbi_write_png_to_func(write_cb, &f, w, h, 3, rgb, w * 3);
        if (!ok && !f.failed) {
            st_afile_abort(&f);
            rc = st_fail(ST_ERR_IO, "cannot write '%s': PNG encoder error", path);
        } else {
            rc = st_afile_commit(&f);
        }
    }
    free(rgb);
    return rc;
}
