#include <stdio.h>
#include <string.h>

#include "args.h"
#include "gpu/gpu.h"
#include "commands.h"
#include "io.h"
#include "pyramid.h"
#include "result.h"

int st_cmd_pyramid(int argc, char **argv)
{
    const char *cmd = "pyramid", *path = NULL, *dir = NULL, *v;
    st_reduce reduce = ST_REDUCE_GAP;
    bool depth_conv = false, gpu = false;
    const char *backend = NULL;
    st_argv a = {argc, argv, 0};
    const st_shared_args shared = {&path, &depth_conv, &gpu, &backend};
    while (a.i < a.argc) {
        const char *arg = a.argv[a.i++];
        if (!strcmp(arg, "--reduce")) {
            if (st_arg_value(&a, arg, &v) || st_reduce_parse(v, &reduce)) return st_cmd_error(cmd);
        } else if (!strcmp(arg, "-o")) {
            if (st_arg_value(&a, arg, &dir)) return st_cmd_error(cmd);
        } else if (!st_arg_shared(&a, arg, &shared)) {
            return st_cmd_error(cmd);
        }
    }
    if (!path || !dir) {
        st_fail(ST_ERR_ARG, "needs a MAP and -o DIR");
        return st_cmd_error(cmd);
    }
    st_map *m = NULL;
    st_pyramid *p = NULL;
    if (st_cmd_load_map(cmd, path, depth_conv, &m) || st_pyramid_create(m, reduce, &p)) {
        st_map_destroy(&m);
        return st_cmd_error(cmd);
    }
    int rc = ST_OK;
    if (gpu) {
        /* build it on the GPU and read every level back over the CPU one */
        st_gl_context ctx;
        st_gpu *g = NULL;
        st_gpu_pyramid *gp = NULL;
        rc = st_cmd_gpu_open(backend, &ctx, &g);
        if (!rc)
            rc = st_gpu_pyramid_create(g, m, &(st_gpu_pyramid_desc){.reduce = reduce}, &gp);
        for (int k = 1; k < p->levels && !rc; k++)
            rc = st_gpu_pyramid_read(gp, k, p->lv[k].px);
        if (!rc)
            printf("built on the GPU: %s\n", st_gpu_get_info(g)->renderer);
        st_gpu_pyramid_destroy(&gp);
        st_cmd_gpu_close(&ctx, &g);
    }
    if (!rc)
        rc = st_pyramid_save_dir(p, dir);
    if (!rc)
        printf("wrote %d levels (%s reduction) to %s\n", p->levels, st_reduce_name(reduce), dir);
    st_pyramid_destroy(&p);
    st_map_destroy(&m);
    return rc ? st_cmd_error(cmd) : 0;
}
