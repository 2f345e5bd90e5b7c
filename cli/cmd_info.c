#include <stdio.h>
#include <string.h>

#include "args.h"
#include "commands.h"
#include "pyramid.h"
#include "result.h"

int st_cmd_info(int argc, char **argv)
{
    const char *cmd = "info", *path = NULL;
    st_load_opts lo = {0};
    const st_opt opts[] = {ST_OPTS_LOAD(&lo), ST_OPT_RAW_SIZE(&lo), {0}};
    if (st_opts_parse(argc, argv, opts, &path))
        return st_cmd_error(cmd);
    if (!path) {
        st_fail(ST_ERR_ARG, "needs a MAP");
        return st_cmd_error(cmd);
    }
    st_map *m = NULL;
    if (st_cmd_load_map(cmd, path, &lo, &m, NULL))
        return st_cmd_error(cmd);
    st_map_stats s;
    st_map_stats_compute(m, &s);
    /* counted level by level, row by row: the pyramid itself is not kept */
    size_t inv[ST_MAX_LEVELS];
    if (st_pyramid_count_inversions(m, ST_REDUCE_PAPER, inv)) {
        st_map_destroy(&m);
        return st_cmd_error(cmd);
    }
    int levels = st_pyramid_level_count(m->w, m->h);
    printf("map: %s\n", path);
    printf("size: %dx%d\n", m->w, m->h);
    printf("depth: %g texels per height unit\n", m->depth);
    if (m->units.set)
        printf("source units: height 0 is %.17g, height 1 is %.17g\n", m->units.at0, m->units.at1);
    if (m->geo) {
        /* the names before each '=' of the text form */
        printf("GeoTIFF tags:");
        for (const char *line = m->geo; *line;) {
            const char *eq = strchr(line, '='), *nl = strchr(line, '\n');
            if (!eq || !nl)
                break;
            printf("%s %.*s", line == m->geo ? "" : ",", (int)(eq - line), line);
            line = nl + 1;
        }
        printf(" (kept from the file it was imported from, and written into its TIFF and EXR "
               "exports)\n");
    }
    printf("texels: 0-layer %zu, 2-layer %zu, 4-layer %zu\n", s.layers0, s.layers2, s.layers4);
    printf("blocks: %d%s\n", s.blocks, s.heightfield && s.blocks ? " (a classic height field)" : "");
    static const char *const stored[5] = {"", "R", "R, G", "", "R, G, B, A"};
    printf("memory: %d channel%s a texel (%s), %.1f MiB\n", m->ch, m->ch == 1 ? "" : "s",
           stored[m->ch], (double)m->w * m->h * m->ch * sizeof(float) / 1048576.0);
    printf("levels: %d\n", levels);
    printf("inversions per level (paper reduction; gap has none):\n");
    for (int k = 0, w = m->w, h = m->h; k < levels; k++, w = (w + 1) / 2, h = (h + 1) / 2)
        printf("  level %2d  %5dx%-5d  %zu\n", k, w, h, inv[k]);
    st_map_destroy(&m);
    return 0;
}
