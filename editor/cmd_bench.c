/* strata bench: measurements that are reported, not asserted. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "args.h"
#include "commands.h"
#include "doc.h"
#include "result.h"
#include "scenes.h"
#include "stroke.h"

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Dabs per second, undo bytes per stroke and the CPU rebuild per stroke, for
 * each required preset at each radius, on the default scene. */
static int bench_brushes(int argc, char **argv)
{
    const char *cmd = "bench brushes", *brush_dir = NULL, *v;
    int size = 4096, nr = 2;
    float seconds = 0.5f;
    int radii[8] = {64, 256};
    st_argv a = {argc, argv, 0, cmd};
    while (a.i < a.argc) {
        const char *arg = a.argv[a.i++];
        if (!strcmp(arg, "--size")) {
            if (st_arg_value(&a, arg, &v) || st_parse_int(arg, v, 64, ST_MAX_DIM, &size))
                return st_cmd_error(cmd);
        } else if (!strcmp(arg, "--radius")) {
            if (st_arg_value(&a, arg, &v)) return st_cmd_error(cmd);
            nr = 0;
            char buf[256];
            snprintf(buf, sizeof buf, "%s", v);
            for (char *tok = strtok(buf, ","); tok && nr < 8; tok = strtok(NULL, ","))
                if (st_parse_int(arg, tok, 1, 4096, &radii[nr++]))
                    return st_cmd_error(cmd);
        } else if (!strcmp(arg, "--seconds")) {
            if (st_arg_value(&a, arg, &v) || st_parse_float(arg, v, 0.0f, 3600.0f, &seconds))
                return st_cmd_error(cmd);
        } else if (!strcmp(arg, "--brushes")) {
            if (st_arg_value(&a, arg, &brush_dir)) return st_cmd_error(cmd);
        } else {
            st_fail(ST_ERR_ARG, "unexpected argument '%s'", arg);
            return st_cmd_error(cmd);
        }
    }
    static const char *const names[] = {"raise", "lower",  "smooth", "flatten",
                                        "set",   "noise",  "add",    "carve"};
    st_presets presets;
    if (st_cmd_load_presets(cmd, brush_dir, &presets))
        return st_cmd_error(cmd);
    st_map *m = NULL;
    st_doc *d = NULL;
    if (st_scene_create("default", size, size, &m) ||
        st_doc_create(m, ST_DOC_GAP, ST_HISTORY_DEFAULT_CAP, &d)) {
        st_presets_free(&presets);
        return st_cmd_error(cmd);
    }
    printf("# default scene %dx%d, one thread; strokes are straight lines 4 radii long at the\n"
           "# preset's spacing; dabs/s includes the undo capture, rebuild is the CPU gap\n"
           "# pyramid update per stroke\n",
           size, size);
    printf("%-8s %6s %12s %12s %16s %14s\n", "brush", "radius", "dabs/s", "dabs/stroke",
           "undo KiB/stroke", "rebuild ms");
    unsigned seed = 1;
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
        const st_brush *preset = st_presets_find(&presets, names[i]);
        if (!preset) {
            printf("%-8s missing preset\n", names[i]);
            continue;
        }
        for (int ri = 0; ri < nr; ri++) {
            st_brush b = *preset;
            b.radius = (float)radii[ri];
            /* strokes along pseudo-random lines 4 radii long, each with its
             * undo capture; the pyramid rebuild is timed apart */
            size_t dabs0 = d->stats.dabs, bytes = 0;
            int strokes = 0;
            double el = 0.0, rebuild = 0.0;
            while (el < seconds || strokes < 3) {
                float pts[4];
                for (int k = 0; k < 4; k++) {
                    seed = seed * 1664525u + 1013904223u;
                    pts[k] = (float)(seed >> 8) / 16777216.0f * size;
                }
                float r = b.radius, dx = pts[2] - pts[0], dy = pts[3] - pts[1];
                float len = sqrtf(dx * dx + dy * dy) + 1e-6f;
                pts[2] = pts[0] + dx / len * 4.0f * r;
                pts[3] = pts[1] + dy / len * 4.0f * r;
                double t0 = now_s();
                st_doc_stroke(d, &b, 0, pts, 2);
                double t1 = now_s();
                st_doc_rebuild(d, NULL);
                rebuild += now_s() - t1;
                el += t1 - t0;
                bytes += st_history_last_step_bytes(d->hist);
                strokes++;
            }
            size_t dabs = d->stats.dabs - dabs0;
            printf("%-8s %6d %12.1f %12.1f %16.1f %14.2f\n", names[i], radii[ri], (double)dabs / el,
                   (double)dabs / strokes, (double)bytes / strokes / 1024.0, rebuild * 1e3 / strokes);
            fflush(stdout);
        }
    }
    st_doc_destroy(&d);
    st_presets_free(&presets);
    return 0;
}

int st_cmd_bench(int argc, char **argv)
{
    if (argc >= 1 && !strcmp(argv[0], "brushes"))
        return bench_brushes(argc - 1, argv + 1);
    st_fail(ST_ERR_ARG, "expected a benchmark: brushes");
    return st_cmd_error("bench");
}
