#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "args.h"
#include "gpu/gpu.h"
#include "commands.h"
#include "io.h"
#include "pyramid.h"
#include "result.h"

int st_cmd_pyramid(int argc, char **argv)
{
    const char *cmd = "pyramid", *path = NULL, *dir = NULL, *backend = NULL;
    int reduce = ST_REDUCE_GAP, surface = ST_SURFACE_COLUMNS; /* the map's own pyramid */
    bool gpu = false;
    st_load_opts lo = {0};
    const st_opt opts[] = {
        ST_OPT("--reduce", ST_OPT_CHOICE, &reduce, .choices = st_reduce_names,
               .help = "How a level reduces the 2x2 texels under each of its own: gap (their "
                       "blocks through the cover rule: canonical, never inverted, never looser "
                       "than paper) or paper (per channel max and min, as in the paper: inverted "
                       "where 4-layer and 2-layer texels meet)."),
        ST_OPT("-o", ST_OPT_STR, &dir, .arg = "DIR",
               .help = "The folder to write the levels to, DIR/level_00.exr, level_01.exr, ... "
                       "(required)."),
        ST_OPTS_SURFACE(&surface),
        ST_OPTS_LOAD(&lo),
        ST_OPT_RAW_SIZE(&lo),
        ST_OPTS_GPU(&gpu, &backend),
        {0}};
    if (st_opts_parse(argc, argv, opts, &path))
        return st_cmd_error(cmd);
    if (!path || !dir) {
        st_fail(ST_ERR_ARG, "needs a MAP and -o DIR");
        return st_cmd_error(cmd);
    }
    st_map *m = NULL;
    st_pyramid *p = NULL;
    /* with --gpu the levels are read back from the GPU: the CPU allocates
     * them and builds nothing */
    if (st_cmd_load_map(cmd, path, &lo, &m, NULL) ||
        (gpu ? st_pyramid_alloc_for : st_pyramid_create_for)(m, (st_surface)surface,
                                                              (st_reduce)reduce, &p)) {
        st_map_destroy(&m);
        return st_cmd_error(cmd);
    }
    int rc = ST_OK;
    float *bounds = NULL; /* with --gpu, the GPU's footprint bounds */
    if (gpu) {
        /* build it on the GPU and read every level back over the CPU one */
        st_gl_context ctx;
        st_gpu *g = NULL;
        st_gpu_pyramid *gp = NULL;
        rc = st_cmd_gpu_open(backend, &ctx, &g);
        if (!rc)
            rc = st_gpu_pyramid_create(g, m,
                                       &(st_gpu_pyramid_desc){.surface = (st_surface)surface,
                                                              .reduce = (st_reduce)reduce},
                                       &gp);
        if (!rc)
            rc = st_gpu_pyramid_read_all(gp, p, &bounds);
        if (!rc)
            printf("built on the GPU: %s\n", st_gpu_get_info(g)->renderer);
        st_gpu_pyramid_destroy(&gp);
        st_cmd_gpu_close(&ctx, &g);
    }
    if (!rc)
        rc = st_pyramid_save_dir(p, m, bounds, dir);
    free(bounds);
    if (!rc)
        printf("wrote %d levels (%s reduction%s) to %s\n", p->levels,
               st_reduce_name((st_reduce)reduce),
               surface == ST_SURFACE_SMOOTH ? ", footprint bounds of the smooth model" : "", dir);
    st_pyramid_destroy(&p);
    st_map_destroy(&m);
    return rc ? st_cmd_error(cmd) : 0;
}
