#include <stdio.h>
#include <string.h>

#include "afile.h"
#include "args.h"
#include "commands.h"
#include "io.h"
#include "result.h"
#include "scenes.h"

int st_cmd_new(int argc, char **argv)
{
    const char *cmd = "new", *scene = NULL, *outp = NULL;
    float depth = 0.0f;
    int size[2] = {0, 0};
    const st_opt opts[] = {
        ST_OPT("--scene", ST_OPT_STR, &scene, .arg = "NAME", .choices = st_scene_names,
               .help = "The procedural scene to make (required): default has arches, an "
                       "overhang and a tunnel over rippled ground; weave, strips over and under "
                       "each other; seams, 4-layer and 2-layer stripes side by side; single, a "
                       "classic height field; thin, one-texel walls and thin plates; random, "
                       "random texels of 0, 1 or 2 blocks."),
        ST_OPT("--size", ST_OPT_SIZE, size, .lo = 1, .hi = ST_MAX_DIM,
               .help = "The map's width and height, in texels (required)."),
        ST_OPT("-o", ST_OPT_STR, &outp, .arg = "MAP",
               .help = "The map document to write, an .exr file (required)."),
        ST_OPT("--depth", ST_OPT_FLOAT, &depth, .lo = 1e-3, .hi = 1e6, .arg = "D",
               .dflt = "the larger side / 8",
               .help = "The relief depth, in texels per height unit: how tall a height of 1 "
                       "stands in world space, which shapes the normals, the views and the "
                       "volume brushes (the search never uses it)."),
        {0}};
    if (st_opts_parse(argc, argv, opts, NULL))
        return st_cmd_error(cmd);
    if (!scene || !size[0] || !outp) {
        st_fail(ST_ERR_ARG, "needs --scene NAME, --size WxH and -o MAP");
        return st_cmd_error(cmd);
    }
    int w = size[0], h = size[1];
    if (st_cmd_check_output("-o", outp, "exr", "a map document", NULL))
        return st_cmd_error(cmd); /* before the work, not after it */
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
