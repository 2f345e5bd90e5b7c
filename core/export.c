/* export.c: what `strata export` and the editor's export button write. */
#include "export.h"
#include "progress.h"

#include <math.h>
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
    /* in bands of rows, for the progress of a big map */
    st_progress_begin("computing the normal maps");
    for (int y0 = 0; y0 < m->h; y0 += 256) {
        int y1 = y0 + 256 < m->h ? y0 + 256 : m->h;
        st_normals_compute(m, (st_rect){0, y0, m->w, y1}, nx, ny);
        if (conv == ST_NORMALS_GL)
            for (size_t i = (size_t)y0 * (size_t)m->w * 4; i < (size_t)y1 * (size_t)m->w * 4; i++)
                ny[i] = -ny[i];
        st_progress_step((double)y1 / (double)m->h);
    }
    st_progress_end(1);
    *nx_out = nx;
    *ny_out = ny;
    return ST_OK;
}

static bool is_tiff(const char *ext) { return !strcmp(ext, "tif") || !strcmp(ext, "tiff"); }

/* The largest value a file of this extension stores in its integer codes
 * (0 for float files). */
static double code_max(const char *path, int tiff_bits)
{
    char eb[8];
    const char *ext = st_path_ext(path, eb);
    if (!strcmp(ext, "exr") || (is_tiff(ext) && tiff_bits != 16))
        return 0.0;
    return !strcmp(ext, "tga") ? 255.0 : 65535.0;
}

int st_units_from_heights(const st_map *m, const char *path, int tiff_bits, float *v, size_t n)
{
    if (!m->units.set)
        return st_fail(ST_ERR_ARG, "cannot write '%s' in source units: the map keeps none (they are "
                       "kept when a map is imported with --normalize)", path);
    double max = code_max(path, tiff_bits), span = m->units.at1 - m->units.at0;
    double lo = m->units.at0 < m->units.at1 ? m->units.at0 : m->units.at1;
    double hi = m->units.at0 < m->units.at1 ? m->units.at1 : m->units.at0;
    if (max > 0.0 && (lo < 0.0 || hi > max))
        return st_fail(ST_ERR_ARG,
                       "cannot write '%s' in source units: they span [%g, %g], and the "
                       "file stores 0 to %g (write an .exr or a float32 .tif)",
                       path, lo, hi, max);
    for (size_t i = 0; i < n; i++) {
        double u = m->units.at0 + (double)v[i] * span;
        v[i] = (float)(max > 0.0 ? u / max : u);
    }
    return ST_OK;
}

double st_units_rounding(const st_map *m, const char *path, int tiff_bits)
{
    if (!m->units.set || code_max(path, tiff_bits) <= 0.0)
        return 0.0;
    double span = m->units.at1 - m->units.at0, worst = 0.0;
    size_t n = (size_t)m->w * (size_t)m->h;
    for (size_t i = 0; i < n; i++) {
        float t[4];
        st_texels_get(m->px, m->ch, i, t);
        for (int c = 0; c < 4; c++) {
            double u = m->units.at0 + (double)t[c] * span;
            worst = fmax(worst, fabs(u - round(u)));
        }
    }
    /* what float32 itself brings (the codes read in as floats, the heights
     * made of them: a whole code comes back a little off, and rounds back
     * to itself) is not a rounding */
    double scale = fmax(fabs(span), fmax(fabs(m->units.at0), fabs(m->units.at1)));
    return worst > scale * 0x1p-21 ? worst : 0.0;
}

int st_export_height(const char *path, const st_map *m, const st_height_opts *o, size_t *dropped)
{
    char eb[8];
    const char *ext = st_path_ext(path, eb);
    bool raw = !strcmp(ext, "r16") || !strcmp(ext, "raw"), exr = !strcmp(ext, "exr");
    bool source_units = o->source_units;
    /* a classic height field is one grey channel in the image formats: the
     * image a viewer or a terrain tool expects (and what import reads back
     * as one height field) */
    int nch = 4;
    if (raw) {
        nch = 1;
    } else if (!exr) {
        st_map_stats stats;
        st_map_stats_compute(m, &stats);
        nch = stats.heightfield ? 1 : 4;
    }
    size_t texels = (size_t)m->w * (size_t)m->h, n = texels * (size_t)nch;
    *dropped = 0;
    st_image img;
    int rc = st_image_alloc(&img, m->w, m->h, nch);
    if (rc)
        return rc;
    float *v = img.px;
    for (size_t i = 0; i < texels; i++) {
        float t[4];
        st_texels_get(m->px, m->ch, i, t);
        if (nch == 4) {
            memcpy(v + i * 4, t, 4 * sizeof(float));
            continue;
        }
        v[i] = t[ST_R]; /* the top surface */
        *dropped += t[ST_G] > 0.0f || t[ST_B] > 0.0f;
    }
    rc = source_units ? st_units_from_heights(m, path, o->tiff_bits, v, n) : ST_OK;
    if (!rc && exr) {
        /* heights keep what they mean: the depth, and the source units */
        for (int c = 0; c < 4; c++)
            snprintf(img.names[c], sizeof img.names[c], "%s", rgba_names[c]);
        img.depth = m->depth;
        img.units = m->units; /* with source units, what the values are in */
        img.source_values = source_units;
        img.geo = m->geo; /* borrowed, for the write only */
        rc = st_exr_write(path, &img, o->half ? ST_EXR_HALF : ST_EXR_FLOAT);
        img.geo = NULL;
    } else if (!rc) {
        static const char *const grey[1] = {"Y"};
        rc = st_write_image(path, m->w, m->h, nch, v, nch == 1 ? grey : rgba_names,
                            &(st_write_opts){.tiff_bits = o->tiff_bits, .geo = m->geo});
    }
    st_image_free(&img);
    return rc;
}

int st_export_normal_map(const char *path, const st_map *m, const float *n, const st_height_opts *o)
{
    return st_write_image(path, m->w, m->h, 4, n, rgba_names,
                          &(st_write_opts){.half = o->half,
                                           .tiff_bits = o->tiff_bits,
                                           .encode_signed = true,
                                           .geo = m->geo});
}

int st_export_surfaces(const st_map *m)
{
    st_map_stats s;
    st_map_stats_compute(m, &s);
    return s.heightfield ? s.blocks : 2 * s.blocks; /* a height field's bottom is the floor */
}

int st_export_layers(const char *prefix, const st_map *m, const float *nx, const float *ny,
                     int surfaces, bool source_units)
{
    size_t n = (size_t)m->w * (size_t)m->h;
    float *hbuf = st_malloc(n * sizeof(float)), *nbuf = st_malloc(n * 3 * sizeof(float));
    int rc = (hbuf && nbuf) ? ST_OK : st_fail(ST_ERR_NOMEM, "out of memory");
    static const char *const y_name[1] = {"Y"};
    static const char *const n_names[3] = {"R", "G", "B"};
    for (int s = 0; s < surfaces && !rc; s++) {
        for (size_t i = 0; i < n; i++) {
            float t[4];
            st_texels_get(m->px, m->ch, i, t);
            bool present = st_surface_present(t, s);
            hbuf[i] = present ? t[s] : 0.0f;
            float x = present ? nx[i * 4 + s] : 0.0f, y = present ? ny[i * 4 + s] : 0.0f;
            nbuf[i * 3 + 0] = x;
            nbuf[i * 3 + 1] = y;
            nbuf[i * 3 + 2] = st_normal_z(x, y, s);
        }
        char file[4096];
        snprintf(file, sizeof file, "%s_layer%d.png", prefix, s);
        if (source_units)
            rc = st_units_from_heights(m, file, 0, hbuf, n);
        if (!rc)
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

int st_export_all(const st_map *m, const char *prefix, st_normal_conv conv, int *files)
{
    float *nx = NULL, *ny = NULL;
    int rc = st_export_normals(m, conv, &nx, &ny), written = 0;
    char file[4096];
    if (!rc) {
        snprintf(file, sizeof file, "%s.height.exr", prefix);
        rc = st_map_write_rgba(file, m, ST_EXR_FLOAT, ST_EXR_NATIVE_COMPRESSION, false);
        written += !rc;
    }
    if (!rc) {
        snprintf(file, sizeof file, "%s.nx.exr", prefix);
        rc = st_write_by_extension(file, m->w, m->h, 4, nx, rgba_names, false, true);
        written += !rc;
    }
    if (!rc) {
        snprintf(file, sizeof file, "%s.ny.exr", prefix);
        rc = st_write_by_extension(file, m->w, m->h, 4, ny, rgba_names, false, true);
        written += !rc;
    }
    if (!rc) {
        int surfaces = st_export_surfaces(m);
        rc = st_export_layers(prefix, m, nx, ny, surfaces, false);
        written += rc ? 0 : 2 * surfaces;
    }
    if (files)
        *files = written;
    free(nx);
    free(ny);
    return rc;
}
