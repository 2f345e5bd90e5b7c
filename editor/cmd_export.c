#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "args.h"
#include "commands.h"
#include "io.h"
#include "normals.h"
#include "result.h"

static const char *const rgba_names[4] = {"R", "G", "B", "A"};

static int write_layers(const char *prefix, const st_map *m, const float *nx, const float *ny,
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

static void warn_precision(const char *cmd, const char *file, bool half)
{
    char eb[8];
    const char *ext = st_path_ext(file, eb);
    if (!strcmp(ext, "exr") && half)
        fprintf(stderr, "strata %s: warning: '%s' stores half floats: heights in [0.5,1] are "
                "rounded to steps of 2^-11 (0.000488)\n", cmd, file);
    else if (!strcmp(ext, "tga"))
        fprintf(stderr, "strata %s: warning: '%s' stores 8 bits: values are rounded to steps of "
                "1/255 (0.0039)\n", cmd, file);
}

int st_cmd_export(int argc, char **argv)
{
    const char *cmd = "export", *path = NULL, *hfile = NULL, *nxfile = NULL, *nyfile = NULL,
               *prefix = NULL, *v;
    bool half = false, depth_conv = false;
    st_normal_conv conv = ST_NORMALS_GL;
    st_argv a = {argc, argv, 0, cmd};
    while (a.i < a.argc) {
        const char *arg = a.argv[a.i++];
        if (!strcmp(arg, "--height")) {
            if (st_arg_value(&a, arg, &hfile)) return st_cmd_error(cmd);
        } else if (!strcmp(arg, "--normals-x")) {
            if (st_arg_value(&a, arg, &nxfile)) return st_cmd_error(cmd);
        } else if (!strcmp(arg, "--normals-y")) {
            if (st_arg_value(&a, arg, &nyfile)) return st_cmd_error(cmd);
        } else if (!strcmp(arg, "--layers")) {
            if (st_arg_value(&a, arg, &prefix)) return st_cmd_error(cmd);
        } else if (!strcmp(arg, "--normals")) {
            if (st_arg_value(&a, arg, &v)) return st_cmd_error(cmd);
            if (!strcmp(v, "gl"))
                conv = ST_NORMALS_GL;
            else if (!strcmp(v, "dx"))
                conv = ST_NORMALS_DX;
            else {
                st_fail(ST_ERR_ARG, "--normals: '%s' is not gl or dx", v);
                return st_cmd_error(cmd);
            }
        } else if (!strcmp(arg, "--half")) {
            half = true;
        } else if (!strcmp(arg, "--depth-map")) {
            depth_conv = true;
        } else if (arg[0] == '-' || path) {
            st_fail(ST_ERR_ARG, "unexpected argument '%s'", arg);
            return st_cmd_error(cmd);
        } else {
            path = arg;
        }
    }
    if (!path || (!hfile && !nxfile && !nyfile && !prefix)) {
        st_fail(ST_ERR_ARG, "needs a MAP and at least one of --height, --normals-x, --normals-y, "
                "--layers");
        return st_cmd_error(cmd);
    }
    st_map *m = NULL;
    if (st_cmd_load_map(cmd, path, depth_conv, &m))
        return st_cmd_error(cmd);
    size_t n = (size_t)m->w * (size_t)m->h;
    float *nx = malloc(n * 4 * sizeof(float)), *ny = malloc(n * 4 * sizeof(float));
    int rc = (nx && ny) ? ST_OK : st_fail(ST_ERR_NOMEM, "out of memory for normal maps");
    if (!rc) {
        st_normals_compute(m, (st_rect){0, 0, m->w, m->h}, nx, ny);
        if (conv == ST_NORMALS_GL)
            for (size_t i = 0; i < n * 4; i++)
                ny[i] = -ny[i];
    }
    if (!rc && hfile) {
        warn_precision(cmd, hfile, half);
        rc = st_write_by_extension(hfile, m->w, m->h, 4, m->px, rgba_names, half, false);
    }
    if (!rc && nxfile) {
        warn_precision(cmd, nxfile, half);
        rc = st_write_by_extension(nxfile, m->w, m->h, 4, nx, rgba_names, half, true);
    }
    if (!rc && nyfile) {
        warn_precision(cmd, nyfile, half);
        rc = st_write_by_extension(nyfile, m->w, m->h, 4, ny, rgba_names, half, true);
    }
    if (!rc && prefix) {
        st_map_stats s;
        st_map_stats_compute(m, &s);
        rc = write_layers(prefix, m, nx, ny, 2 * s.blocks);
        if (!rc)
            printf("wrote %d layer height and normal files with prefix %s\n", 2 * s.blocks,
                   prefix);
    }
    free(nx);
    free(ny);
    st_map_destroy(&m);
    if (rc)
        return st_cmd_error(cmd);
    printf("exported %s\n", path);
    return 0;
}
