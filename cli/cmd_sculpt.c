#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "afile.h"
#include "args.h"
#include "commands.h"
#include "doc.h"
#include "gpu/gpu.h"
#include "io.h"
#include "result.h"
#include "stroke.h"

int st_cmd_sculpt(int argc, char **argv)
{
    const char *cmd = "sculpt", *path = NULL, *script_path = NULL, *outp = NULL, *pyr_dir = NULL,
               *brush_dir = NULL, *backend = NULL;
    int reduce = ST_REDUCE_GAP, surface = ST_SURFACE_COLUMNS; /* the map's own pyramid */
    bool check = false, gpu = false;
    int cap_mib = (int)(ST_HISTORY_DEFAULT_CAP >> 20);
    st_load_opts lo = {0};
    const st_opt opts[] = {
        ST_OPT("--script", ST_OPT_STR, &script_path, .arg = "STROKES",
               .help = "The stroke script to run (required): one line each, 'stroke PRESET "
                       "[key=value ...] : x,y x,y ...', 'undo' or 'redo', points in texels. A "
                       "malformed line stops the command, with its number, before anything "
                       "changes."),
        ST_OPT("--reduce", ST_OPT_CHOICE, &reduce, .choices = st_reduce_names,
               .help = "The reduction of the pyramid kept and updated: gap (the cover rule, "
                       "never inverted) or paper (per channel max and min, as in the paper)."),
        ST_OPT("--check", ST_OPT_FLAG, &check,
               .help = "Compares the incrementally updated pyramid with a full rebuild after "
                       "every line (with --gpu, the GPU's too, bit for bit) and stops at the "
                       "first difference."),
        ST_OPTS_SURFACE(&surface),
        ST_OPT("-o", ST_OPT_STR, &outp, .arg = "OUT.exr",
               .help = "The sculpted map, an .exr (required); it may be MAP itself, which is "
                       "then replaced atomically."),
        ST_OPT("--pyramid-out", ST_OPT_STR, &pyr_dir, .arg = "DIR",
               .help = "Also writes the pyramid as the incremental updates left it (with --gpu, "
                       "read back from the GPU) to DIR/level_00.exr, level_01.exr, ..."),
        ST_OPT("--brushes", ST_OPT_STR, &brush_dir, .arg = "DIR",
               .dflt = "$STRATA_BRUSHES, else the brushes/ folder strata was built from",
               .help = "The folder of brush presets (NAME.brush files) the script's strokes "
                       "name. A bad preset is reported and skipped."),
        ST_OPT("--undo-cap", ST_OPT_INT, &cap_mib, .lo = 0, .hi = 1 << 20, .arg = "MIB",
               .help = "The undo history's memory, in MiB: past it the oldest steps are dropped "
                       "(and the command says so); 0 keeps none."),
        ST_OPTS_LOAD(&lo),
        ST_OPT_RAW_SIZE(&lo),
        ST_OPTS_GPU(&gpu, &backend),
        {0}};
    if (st_opts_parse(argc, argv, opts, &path))
        return st_cmd_error(cmd);
    if (!path || !script_path || !outp) {
        st_fail(ST_ERR_ARG, "needs MAP, --script STROKES and -o OUT.exr");
        return st_cmd_error(cmd);
    }
    if (st_cmd_check_output("-o", outp, "exr", "a map document", NULL))
        return st_cmd_error(cmd); /* before the work, not after it */
    st_presets presets = {0};
    st_script script = {0};
    st_map *m = NULL;
    st_doc *d = NULL;
    int rc = st_cmd_load_presets(cmd, brush_dir, &presets);
    if (!rc)
        rc = st_script_load(script_path, &presets, &script);
    if (!rc)
        rc = st_cmd_load_map(cmd, path, &lo, &m, NULL);
    if (!rc) {
        /* the pyramid is built when the first stroke needs it (with --gpu,
         * read back from the GPU's), or for --pyramid-out: a script
         * without strokes builds none */
        rc = st_doc_create(m, ST_DOC_PYR(surface, reduce) | ST_DOC_UNBUILT,
                           (size_t)cap_mib << 20, &d);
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
    if (!rc) {
        /* a stroke whose points all lie off the map is most likely a script
         * for another size: said, though its dabs may still reach in */
        const st_map *dm = st_doc_map(d);
        for (int i = 0; i < script.n; i++) {
            const st_script_cmd *c = &script.cmds[i];
            bool inside = c->op != ST_OP_STROKE;
            for (int k = 0; k < c->npts && !inside; k++)
                inside = c->pts[2 * k] >= 0.0f && c->pts[2 * k] <= (float)dm->w &&
                         c->pts[2 * k + 1] >= 0.0f && c->pts[2 * k + 1] <= (float)dm->h;
            if (!inside)
                st_cmd_note(cmd, "warning",
                            "%s: line %d: every point of the stroke lies outside "
                            "the %dx%d map",
                            script_path, c->line, dm->w, dm->h);
        }
        rc = st_doc_run_script(d, &script, check);
    }
    if (!rc)
        rc = st_map_save(outp, st_doc_map(d));
    if (!rc && pyr_dir) {
        /* with --gpu, what the GPU's incremental rebuild left, read back */
        st_pyramid *p = st_doc_pyramid(d, st_pyr_of(surface, reduce));
        float *bounds = NULL; /* the GPU's footprint bounds, with --gpu */
        if (gpu)
            rc = st_gpu_pyramid_read_all(st_gpu_doc_pyramid(gd, st_pyr_of(surface, reduce)), p,
                                         &bounds);
        else
            rc = st_doc_build_pyramids(d);
        if (!rc)
            rc = st_pyramid_save_dir(p, st_doc_map(d), bounds, pyr_dir);
        free(bounds);
    }
    if (!rc) {
        const st_sculpt_stats *s = st_doc_stats(d);
        printf("wrote %s\n", outp);
        printf("strokes %zu, dabs %zu, dirty tiles %zu, texels reduced %zu, gaps closed %zu, "
               "undo %zu, redo %zu\n",
               s->strokes, s->dabs, s->dirty_tiles, s->texels_reduced, s->gaps_closed, s->undos,
               s->redos);
        int steps = st_history_undo_count(st_doc_history(d));
        printf("undo history: %d step%s", steps, steps == 1 ? "" : "s");
        if (st_history_redo_count(st_doc_history(d)))
            printf(" and %d to redo", st_history_redo_count(st_doc_history(d)));
        printf(", %.2f MiB", (double)st_history_bytes(st_doc_history(d)) / (1 << 20));
        if (s->dropped_steps)
            printf(" (the %d MiB cap dropped the %zu oldest)", cap_mib, s->dropped_steps);
        printf("\n");
        /* what the map costs now: a stroke widens it, an undo that takes the
         * channels away again narrows it */
        const st_map *dm = st_doc_map(d);
        printf("map: %d channel%s a texel, %.2f MiB\n", dm->ch, dm->ch == 1 ? "" : "s",
               (double)dm->w * dm->h * dm->ch * sizeof(float) / (1 << 20));
        if (s->idle_lines)
            st_cmd_note(cmd, "warning", "%zu undo or redo line%s had nothing to undo or redo "
                        "(the first: line %d)%s", s->idle_lines, s->idle_lines == 1 ? "" : "s",
                        s->first_idle_line,
                        s->dropped_steps ? "; the undo cap dropped steps (--undo-cap MIB)" : "");
        if (gpu)
            printf("gpu: %s, %zu reduce passes, %.2f ms\n", st_gpu_get_info(g)->renderer,
                   st_gpu_doc_passes(gd), st_gpu_doc_ms(gd));
        if (check)
            printf("check: the incremental %s %s pyramid%s equalled a full rebuild after every line\n",
                   st_surface_name((st_surface)surface), st_reduce_name((st_reduce)reduce),
                   gpu ? " (CPU and GPU)" : "");
    }
    st_gpu_doc_destroy(&gd);
    st_doc_destroy(&d);
    st_cmd_gpu_close(&ctx, &g);
    st_script_free(&script);
    st_presets_free(&presets);
    return rc ? st_cmd_error(cmd) : 0;
}
