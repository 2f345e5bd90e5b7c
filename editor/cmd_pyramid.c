#include <stdio.h>
#include <string.h>

#include "args.h"
#include "commands.h"
#include "io.h"
#include "pyramid.h"
#include "result.h"

int st_cmd_pyramid(int argc, char **argv)
{
    const char *cmd = "pyramid", *path = NULL, *dir = NULL, *v;
    st_reduce reduce = ST_REDUCE_GAP;
    bool depth_conv = false;
    st_argv a = {argc, argv, 0, cmd};
    while (a.i < a.argc) {
        const char *arg = a.argv[a.i++];
        if (!strcmp(arg, "--reduce")) {
            if (st_arg_value(&a, arg, &v) || st_reduce_parse(v, &reduce)) return st_cmd_error(cmd);
        } else if (!strcmp(arg, "-o")) {
            if (st_arg_value(&a, arg, &dir)) return st_cmd_error(cmd);
        } else if (!strcmp(arg, "--gpu")) {
            st_fail(ST_ERR_UNSUPPORTED, "--gpu: this build has no GPU pipeline yet");
            return st_cmd_error(cmd);
        } else if (!strcmp(arg, "--depth-map")) {
            depth_conv = true;
        } else if (arg[0] == '-' || path) {
            st_fail(ST_ERR_ARG, "unexpected argument '%s'", arg);
            return st_cmd_error(cmd);
        } else {
            path = arg;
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
    int rc = st_pyramid_save_dir(p, dir);
    if (!rc)
        printf("wrote %d levels (%s reduction) to %s\n", p->levels, st_reduce_name(reduce), dir);
    st_pyramid_destroy(&p);
    st_map_destroy(&m);
    return rc ? st_cmd_error(cmd) : 0;
}
