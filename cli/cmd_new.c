#include <stdio.h>
#include <string.h>

#include "args.h"
#include "commands.h"
#include "io.h"
#include "result.h"
#include "scenes.h"

int st_cmd_new(int argc, char **argv)
{
    const char *cmd = "new", *scene = NULL, *size = NULL, *outp = NULL, *v;
    float depth = 0.0f;
    st_argv a = {argc, argv, 0};
    while (a.i < a.argc) {
        const char *arg = a.argv[a.i++];
        if (!strcmp(arg, "--scene")) {
            if (st_arg_value(&a, arg, &scene)) return st_cmd_error(cmd);
        } else if (!strcmp(arg, "--size")) {
            if (st_arg_value(&a, arg, &size)) return st_cmd_error(cmd);
        } else if (!strcmp(arg, "-o")) {
            if (st_arg_value(&a, arg, &outp)) return st_cmd_error(cmd);
        } else if (!strcmp(arg, "--depth")) {
            if (st_arg_value(&a, arg, &v) || st_parse_float(arg, v, 1e-3f, 1e6f, &depth))
                return st_cmd_error(cmd);
        } else {
            st_fail(ST_ERR_ARG, "unexpected argument '%s'", arg);
            return st_cmd_error(cmd);
        }
    }
    if (!scene || !size || !outp) {
        st_fail(ST_ERR_ARG, "needs --scene NAME, --size WxH and -o MAP");
        return st_cmd_error(cmd);
    }
    int w, h;
    char eb[8];
    if (st_parse_size("--size", size, ST_MAX_DIM, &w, &h))
        return st_cmd_error(cmd);
    if (strcmp(st_path_ext(outp, eb), "exr")) {
        st_fail(ST_ERR_ARG, "-o '%s': a map document is an .exr file (use export for others)", outp);
        return st_cmd_error(cmd);
    }
    st_map *m = NULL;
    if (st_scene_create(scene, w, h, &m))
        return st_cmd_error(cmd);
    if (depth > 0.0f)
        m->depth = depth;
    int rc = st_map_save(outp, m);
    st_map_destroy(&m);
    if (rc)
        return st_cmd_error(cmd);
    printf("wrote %s: scene %s, %dx%d\n", outp, scene, w, h);
    return 0;
}
