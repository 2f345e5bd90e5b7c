/* export.c: what `strata export` and the editor's export button write. */
#include "export.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io.h"
#include "alloc.h"
#include "result.h"

static const char *const rgba_names[4] = {"R", "G", "B", "A"};

int st_export_normals(const st_map *m, st_normal_conv conv, float **nx_out, float **ny_out)
{
    size_t n = (size_t)m->w * (size_t)m->h;
    float *nx = st_malloc(n * 4 * sizeof(float)), *ny = st_malloc(n * 4 * sizeof(float));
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
    float *hbuf = st_malloc(n * sizeof(float)), *nbuf = st_malloc(n * 3 * sizeof(float));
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
