#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "args.h"
#include "commands.h"
#include "export.h"
#include "gpu/gpu.h"
#include "io.h"
#include "result.h"

int st_cmd_render(int argc, char **argv)
{
    const char *cmd = "render", *path = NULL, *outp = NULL, *backend = NULL, *v;
    bool depth_conv = false, full = false;
    float cam[3] = {35.0f, 35.0f, 1.4f}, light[3] = {160.0f, 35.0f, 0.0f};
    st_render_params rp = st_render_default(512, 512);
    rp.opts.linear = rp.opts.binary = 0; /* set only by --linear and --binary */
    st_argv a = {argc, argv, 0};
    const st_shared_args shared = {&path, &depth_conv, NULL, &backend};
    while (a.i < a.argc) {
        const char *arg = a.argv[a.i++];
        if (!strcmp(arg, "-o")) {
            if (st_arg_value(&a, arg, &outp)) return st_cmd_error(cmd);
        } else if (!strcmp(arg, "--method")) {
            if (st_arg_value(&a, arg, &v) || st_method_parse(v, &rp.opts.method))
                return st_cmd_error(cmd);
        } else if (!strcmp(arg, "--size")) {
            if (st_arg_value(&a, arg, &v) || st_parse_size(arg, v, 8192, &rp.width, &rp.height))
                return st_cmd_error(cmd);
        } else if (!strcmp(arg, "--camera")) {
            if (st_arg_value(&a, arg, &v) || st_parse_vec3(arg, v, cam)) return st_cmd_error(cmd);
            if (cam[1] < -89.0f || cam[1] > 89.9f || cam[2] <= 0.05f || cam[2] > 100.0f) {
                st_fail(ST_ERR_ARG, "--camera: pitch must be in -89..89.9 degrees and the distance "
                        "in 0.05..100 map sizes");
                return st_cmd_error(cmd);
            }
        } else if (!strcmp(arg, "--light")) {
            char buf[128];
            if (st_arg_value(&a, arg, &v)) return st_cmd_error(cmd);
            snprintf(buf, sizeof buf, "%s,0", v);
            if (st_parse_vec3(arg, buf, light) || light[1] <= 0.0f || light[1] > 90.0f) {
                st_fail(ST_ERR_ARG, "--light: '%s' is not AZ,EL with 0 < EL <= 90 degrees", v);
                return st_cmd_error(cmd);
            }
        } else if (!strcmp(arg, "--view")) {
            if (st_arg_value(&a, arg, &v)) return st_cmd_error(cmd);
            static const char *const views[] = {"shaded", "iterations", "inversions", "layers",
                                                "height"};
            int found = -1;
            for (int i = 0; i < 5; i++)
                if (!strcmp(v, views[i]))
                    found = i;
            if (found < 0) {
                st_fail(ST_ERR_ARG,
                        "--view: '%s' is not shaded, iterations, inversions, layers or height", v);
                return st_cmd_error(cmd);
            }
            rp.view = (st_view)found;
        } else if (!strcmp(arg, "--layer")) {
            if (st_arg_value(&a, arg, &v) || st_parse_int(arg, v, 0, 3, &rp.layer))
                return st_cmd_error(cmd);
        } else if (!strcmp(arg, "--level")) {
            if (st_arg_value(&a, arg, &v) || st_parse_int(arg, v, 0, ST_MAX_LEVELS - 1, &rp.inv_level))
                return st_cmd_error(cmd);
        } else if (!strcmp(arg, "--linear")) {
            if (st_arg_value(&a, arg, &v) || st_parse_int(arg, v, 1, 100000, &rp.opts.linear))
                return st_cmd_error(cmd);
        } else if (!strcmp(arg, "--binary")) {
            if (st_arg_value(&a, arg, &v) || st_parse_int(arg, v, 1, 64, &rp.opts.binary))
                return st_cmd_error(cmd);
        } else if (!strcmp(arg, "--four-channels")) {
            full = true; /* measure the saving of the lighter paths */
        } else if (!strcmp(arg, "--no-shadows")) {
            rp.shadows = false;
        } else if (!st_arg_shared(&a, arg, &shared)) {
            return st_cmd_error(cmd);
        }
    }
    char eb[8];
    if (!path || !outp || strcmp(st_path_ext(outp, eb), "png")) {
        st_fail(ST_ERR_ARG, "needs a MAP and -o IMAGE.png");
        return st_cmd_error(cmd);
    }
    if (rp.opts.method == ST_METHOD_EXACT) {
        st_fail(ST_ERR_ARG, "--method exact: the exact walk runs on the CPU only; render uses the "
                "GPU methods");
        return st_cmd_error(cmd);
    }
    rp.yaw = cam[0];
    rp.pitch = cam[1];
    rp.dist = cam[2];
    rp.light_az = light[0];
    rp.light_el = light[1];
    st_map *m = NULL;
    if (st_cmd_load_map(cmd, path, depth_conv, &m))
        return st_cmd_error(cmd);
    st_gl_context ctx = {0};
    st_gpu *g = NULL;
    st_gpu_pyramid *p = NULL, *paper = NULL;
    unsigned char *px = malloc((size_t)rp.width * (size_t)rp.height * 4);
    int red = st_method_reduce(rp.opts.method);
    int rc = px ? ST_OK : st_fail(ST_ERR_NOMEM, "out of memory");
    if (!rc)
        rc = st_cmd_gpu_open(backend, &ctx, &g);
    if (!rc)
        rc = st_gpu_pyramid_create(g, m, &(st_gpu_pyramid_desc){
                                               .reduce = red >= 0 ? (st_reduce)red : ST_REDUCE_GAP,
                                               .display = !full, .full = full},
                                   &p);
    st_gpu_pyramid_info pi = {0};
    if (!rc)
        st_gpu_pyramid_get_info(p, &pi);
    if (!rc && rp.view == ST_VIEW_INVERSIONS) {
        if (rp.inv_level >= pi.levels)
            rc = st_fail(ST_ERR_ARG, "--level: the map has levels 0..%d", pi.levels - 1);
        else if (red == ST_REDUCE_PAPER)
            paper = p;
        else
            rc = st_gpu_pyramid_create(g, m, &(st_gpu_pyramid_desc){.reduce = ST_REDUCE_PAPER},
                                       &paper);
    }
    double ms = 0.0;
    if (!rc)
        rc = st_gpu_render(g, m, p, paper, NULL, &rp, px, &ms);
    if (!rc)
        rc = st_png_write_rgb8(outp, rp.width, rp.height, px, false);
    if (!rc) {
        size_t hits = 0;
        for (size_t i = 0; i < (size_t)rp.width * rp.height; i++)
            hits += px[4 * i + 3] != 0;
        printf("wrote %s: %dx%d, method %s, %.1f%% of pixels on solid, %d-channel search, %.2f ms "
               "on %s\n",
               outp, rp.width, rp.height, st_method_name(rp.opts.method),
               100.0 * (double)hits / ((double)rp.width * rp.height), pi.channels, ms,
               st_gpu_get_info(g)->renderer);
    }
    if (paper != p)
        st_gpu_pyramid_destroy(&paper);
    st_gpu_pyramid_destroy(&p);
    st_cmd_gpu_close(&ctx, &g);
    st_map_destroy(&m);
    free(px);
    return rc ? st_cmd_error(cmd) : 0;
}
