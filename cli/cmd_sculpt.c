#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "args.h"
#include "commands.h"
#include "doc.h"
#include "gpu/gpu.h"
#include "io.h"
#include "result.h"
#include "stroke.h"

static const char *warn_cmd = "sculpt";

static void warn_preset(const char *msg)
{
    fprintf(stderr, "strata %s: warning: skipped a preset: %s\n", warn_cmd, msg);
}

int st_cmd_load_presets(const char *cmd, const char *dir, st_presets *out)
{
    warn_cmd = cmd;
    return st_presets_load_dir(dir ? dir : st_presets_default_dir(), out, warn_preset);
}

int st_cmd_sculpt(int argc, char **argv)
{
    const char *cmd = "sculpt", *path = NULL, *script_path = NULL, *outp = NULL, *pyr_dir = NULL,
               *brush_dir = NULL, *v;
    st_reduce reduce = ST_REDUCE_GAP;
    bool check = false, depth_conv = false, gpu = false;
    const char *backend = NULL;
    int cap_mib = (int)(ST_HISTORY_DEFAULT_CAP >> 20);
    st_argv a = {argc, argv, 0};
    const st_shared_args shared = {&path, &depth_conv, &gpu, &backend};
    while (a.i < a.argc) {
        const char *arg = a.argv[a.i++];
        if (!strcmp(arg, "--script")) {
            if (st_arg_value(&a, arg, &script_path)) return st_cmd_error(cmd);
        } else if (!strcmp(arg, "--reduce")) {
            if (st_arg_value(&a, arg, &v) || st_reduce_parse(v, &reduce)) return st_cmd_error(cmd);
        } else if (!strcmp(arg, "--check")) {
            check = true;
        } else if (!strcmp(arg, "-o")) {
            if (st_arg_value(&a, arg, &outp)) return st_cmd_error(cmd);
        } else if (!strcmp(arg, "--pyramid-out")) {
            if (st_arg_value(&a, arg, &pyr_dir)) return st_cmd_error(cmd);
        } else if (!strcmp(arg, "--brushes")) {
            if (st_arg_value(&a, arg, &brush_dir)) return st_cmd_error(cmd);
        } else if (!strcmp(arg, "--undo-cap")) {
            if (st_arg_value(&a, arg, &v) || st_parse_int(arg, v, 0, 1 << 20, &cap_mib))
                return st_cmd_error(cmd);
        } else if (!st_arg_shared(&a, arg, &shared)) {
            return st_cmd_error(cmd);
        }
    }
    if (!path || !script_path || !outp) {
        st_fail(ST_ERR_ARG, "needs MAP, --script STROKES and -o OUT.exr");
        return st_cmd_error(cmd);
    }
    char eb[8];
    if (strcmp(st_path_ext(outp, eb), "exr")) {
        st_fail(ST_ERR_ARG, "-o '%s': a map document is an .exr file", outp);
        return st_cmd_error(cmd);
    }
    st_presets presets = {0};
    st_script script = {0};
    st_map *m = NULL;
    st_doc *d = NULL;
    int rc = st_cmd_load_presets(cmd, brush_dir, &presets);
    if (!rc)
        rc = st_script_load(script_path, &presets, &script);
    if (!rc)
        rc = st_cmd_load_map(cmd, path, depth_conv, &m);
    if (!rc) {
        rc = st_doc_create(m, 1u << reduce, (size_t)cap_mib << 20, &d);
        m = NULL; /* the document owns it now */
    }
    st_gl_context ctx = {0};
    st_gpu *g = NULL;
    st_gpu_doc *gd = NULL;
    if (!rc && gpu) {
        rc = st_cmd_gpu_open(backend, &ctx, &g);
        if (!rc)
            rc = st_gpu_doc_create(g, d, &gd);
    }
    if (!rc)
        rc = st_doc_run_script(d, &script, check);
    if (!rc)
        rc = st_map_save(outp, d->map);
    if (!rc && pyr_dir) {
        /* with --gpu, what the GPU's incremental rebuild left, read back */
        st_pyramid *p = d->pyr[reduce];
        for (int k = 1; k < p->levels && !rc && gpu; k++)
            rc = st_gpu_pyramid_read(gd->pyr[reduce], k, p->lv[k].px);
        if (!rc)
            rc = st_pyramid_save_dir(p, pyr_dir);
    }
    if (!rc) {
        const st_sculpt_stats *s = &d->stats;
        printf("strokes %zu, dabs %zu, dirty tiles %zu, texels reduced %zu, gaps closed %zu, "
               "undo %zu, redo %zu\n",
               s->strokes, s->dabs, s->dirty_tiles, s->texels_reduced, s->gaps_closed, s->undos,
               s->redos);
        printf("undo history: %d steps, %.2f MiB", st_history_undo_count(d->hist),
               (double)st_history_bytes(d->hist) / (1 << 20));
        if (s->dropped_steps)
            printf(" (the %d MiB cap dropped the %zu oldest)", cap_mib, s->dropped_steps);
        printf("\n");
        if (gpu)
            printf("gpu: %s, %zu reduce passes, %.2f ms\n", st_gpu_get_info(g)->renderer, gd->passes,
                   gd->gpu_ms);
        if (check)
            printf("check: the incremental %s pyramid%s equalled a full rebuild after every line\n",
                   st_reduce_name(reduce), gpu ? " (CPU and GPU)" : "");
    }
    st_gpu_doc_destroy(&gd);
    st_doc_destroy(&d);
    st_cmd_gpu_close(&ctx, &g);
    st_script_free(&script);
    st_presets_free(&presets);
    return rc ? st_cmd_error(cmd) : 0;
}
