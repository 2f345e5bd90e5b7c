/* strata bench [--quick] [-o DIR]: speed against accuracy on the same rays,
 * for every method, scene and view elevation; where each method breaks; the
 * paper's comparisons; rebuild scaling; CSV files and gnuplot charts. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "args.h"
#include "bench.h"
#include "doc.h"
#include "gpu/gpu.h"
#include "result.h"
#include "scenes.h"

typedef struct method_cfg {
    char label[32];
    st_trace_opts o;
    float cost_class; /* for sorting the curves */
} method_cfg;

static int cmp_float(const void *a, const void *b)
{
    float x = *(const float *)a, y = *(const float *)b;
    return x < y ? -1 : x > y;
}

/* The direction of a view at `el_deg` above the surface, in texture units
 * (heights scaled by the map's relief depth). */
static void view_dir(float az_deg, float el_deg, float depth, float d[3])
{
    float az = az_deg * 3.14159265f / 180.0f, el = el_deg * 3.14159265f / 180.0f;
    d[0] = cosf(el) * cosf(az);
    d[1] = cosf(el) * sinf(az);
    d[2] = -sinf(el) / depth;
}

typedef struct metrics {
    double see_through, covers_sky, err_median, err_p95, flips, coherence, mean_it, mean_fetch;
    int max_it;
    size_t capped;
} metrics;

/* Every metric of one method against the exact walk on one grid of rays. */
static void measure(const st_map *m, const st_pyramid *p, const st_trace_opts *o, const float d[3],
                    const float d2[3], int g, const st_hit *ref, const st_hit *ref2, st_hit *a,
                    st_hit *b, float *errs, metrics *out)
{
    st_trace_grid(m, p, o, d, 1.0f, g, g, NULL, a, NULL);
    st_trace_grid(m, p, o, d2, 1.0f, g, g, NULL, b, NULL);
    size_t n = (size_t)g * g, see = 0, sky = 0, ne = 0, flips = 0, coherent = 0, inner = 0;
    double it = 0;
    memset(out, 0, sizeof *out);
    for (size_t i = 0; i < n; i++) {
        see += ref[i].hit && !a[i].hit;
        sky += !ref[i].hit && a[i].hit;
        if (ref[i].hit && a[i].hit)
            errs[ne++] = hypotf(a[i].x - ref[i].x, a[i].y - ref[i].y);
        /* a flip the exact walk does not make under the same tiny move */
        flips += (a[i].hit != b[i].hit) && (ref[i].hit == ref2[i].hit);
        it += a[i].iters;
        out->mean_fetch += a[i].fetches;
        if (a[i].iters > out->max_it)
            out->max_it = a[i].iters;
        out->capped += a[i].capped;
        int x = (int)(i % (size_t)g), y = (int)(i / (size_t)g);
        if (x > 0 && y > 0 && x < g - 1 && y < g - 1) {
            /* 3x3 coherence: the ray's hit/miss decision agrees with the
             * exact one wherever all nine exact decisions agree */
            bool uniform = true;
            for (int j = -1; j <= 1; j++)
                for (int k = -1; k <= 1; k++)
                    uniform &= ref[(size_t)(y + j) * g + x + k].hit == ref[i].hit;
            if (uniform) {
                inner++;
                coherent += a[i].hit == ref[i].hit;
            }
        }
    }
    qsort(errs, ne, sizeof *errs, cmp_float);
    out->see_through = 100.0 * see / n;
    out->covers_sky = 100.0 * sky / n;
    out->err_median = ne ? errs[ne / 2] : 0.0;
    out->err_p95 = ne ? errs[(size_t)(0.95 * (ne - 1))] : 0.0;
    out->flips = 100.0 * flips / n;
    out->coherence = inner ? 100.0 * coherent / inner : 100.0;
    out->mean_it = it / n;
    out->mean_fetch /= (double)n;
}

/* Draws the charts of bench/charts.gp in `dir`, from its CSV files. */
static int gnuplot(const char *dir, const char *machine, const char *els, const char *sizes,
                   const char *views)
{
    char vars[6144];
    int n = snprintf(vars, sizeof vars, "machine='%s'; els='%s'; sizes='%s'; views='%s'", machine,
                     els, sizes, views);
    if (n < 0 || (size_t)n >= sizeof vars)
        return st_fail(ST_ERR_ARG, "the chart settings are too long for gnuplot");
    return st_bench_gnuplot(dir, "charts.gp", vars);
}

/* The sums the summary charts average over scenes, by surface model,
 * elevation and method. */
typedef struct acc {
    double it, err, ms, fetch;
    int n;
} acc;

int st_cmd_bench_report(int argc, char **argv)
{
    const char *cmd = "bench", *dir = "bench", *backend = NULL;
    bool quick = false;
    const st_opt opts[] = {
        ST_OPT("--quick", ST_OPT_FLAG, &quick,
               .help = "The short run the tests make: three smaller scenes, three elevations, "
                       "fewer relief settings, a 48 x 48 ray grid and smaller sub-benchmarks."),
        ST_OPT("-o", ST_OPT_STR, &dir, .arg = "DIR",
               .help = "The folder the CSV files and charts go to, made when missing."),
        ST_OPT_BACKEND(&backend),
        {0}};
    if (st_opts_parse(argc, argv, opts, NULL))
        return st_cmd_error(cmd);
    if (mkdir(dir, 0777) != 0 && errno != EEXIST) {
        st_fail(ST_ERR_IO, "cannot create directory '%s': %s", dir, strerror(errno));
        return st_cmd_error(cmd);
    }
    static const struct {
        const char *scene;
        int w, h;
    } scenes_full[] = {{"default", 256, 256}, {"arches", 256, 256}, {"weave", 256, 256},
                       {"seams", 256, 256},   {"thin", 256, 256},   {"random", 256, 256},
                       {"default", 300, 200}},
      scenes_quick[] = {{"seams", 128, 128}, {"thin", 128, 128}, {"default", 150, 100}};
    const int nsc = quick ? 3 : 7, grid = quick ? 48 : 128;
    static const float els_full[] = {60, 30, 15, 5, 2, 1}, els_quick[] = {45, 10, 1};
    const int nel = quick ? 3 : 6;
    const float *els = quick ? els_quick : els_full;
    method_cfg methods[32];
    int nm = 0;
    static const int Ns[] = {8, 16, 32, 64, 128, 256}, Ks[] = {4, 6, 8};
    for (int i = 0; i < 3; i++)
        methods[nm++] = (method_cfg){"", {.method = (st_method)i}, 0};
    snprintf(methods[0].label, 32, "maxmin");
    snprintf(methods[1].label, 32, "maxmin-paper");
    snprintf(methods[2].label, 32, "maxmin-naive");
    for (int ni = 0; ni < 6; ni++)
        for (int ki = 0; ki < 3; ki++) {
            if (quick && (ki != 1 || (ni % 2)))
                continue;
            method_cfg c = {"", {.method = ST_METHOD_RELIEF, .linear = Ns[ni], .binary = Ks[ki]}, 0};
            snprintf(c.label, sizeof c.label, "relief-%d-%d", Ns[ni], Ks[ki]);
            methods[nm++] = c;
        }
    st_gl_context ctx = {0};
    st_gpu *g = NULL;
    bool gpu = st_cmd_gpu_open(backend, &ctx, &g) == ST_OK;
    char path[4200];
    FILE *csv = st_bench_csv_open(dir, "accuracy.csv", path, sizeof path);
    if (!csv) {
        st_cmd_gpu_close(&ctx, &g);
        return st_cmd_error(cmd);
    }
    fprintf(csv, "surface,scene,size,elevation,method,linear,binary,see_through_pct,"
                 "covers_sky_pct,err_median,err_p95,flips_pct,coherence_pct,mean_iterations,"
                 "max_iterations,capped,gpu_ms,mean_texels_fetched\n");
    static acc table[2][8][32];
    memset(table, 0, sizeof table);
    size_t n = (size_t)grid * grid;
    st_hit *ref = malloc(n * sizeof *ref), *ref2 = malloc(n * sizeof *ref2),
           *ha = malloc(n * sizeof *ha), *hb = malloc(n * sizeof *hb);
    float *errs = malloc(n * sizeof *errs), *hits = malloc(n * 4 * sizeof *hits);
    int rc = (ref && ref2 && ha && hb && errs && hits) ? ST_OK : st_fail(ST_ERR_NOMEM, "out of memory");
    for (int si = 0; si < nsc && !rc; si++) {
        const char *sc = quick ? scenes_quick[si].scene : scenes_full[si].scene;
        int w = quick ? scenes_quick[si].w : scenes_full[si].w, h = quick ? scenes_quick[si].h
                                                                           : scenes_full[si].h;
        st_map *m = NULL;
        rc = st_scene_create(sc, w, h, &m);
        /* the same rays on both surface models, each against its own reference */
        for (int sf = 0; sf < 2 && !rc; sf++) {
            st_pyramid *pyr[2] = {NULL, NULL};
            st_gpu_pyramid *gp[2] = {NULL, NULL};
            for (int r = 0; r < 2 && !rc; r++) {
                rc = st_pyramid_create_for(m, (st_surface)sf, (st_reduce)r, &pyr[r]);
                st_gpu_pyramid_desc gd = {.surface = (st_surface)sf, .reduce = (st_reduce)r};
                if (!rc && gpu && st_gpu_pyramid_create(g, m, &gd, &gp[r]))
                    gpu = false;
            }
            for (int ei = 0; ei < nel && !rc; ei++) {
                float d[3], d2[3];
                view_dir(23.0f, els[ei], m->depth, d);
                view_dir(23.05f, els[ei], m->depth, d2); /* a tiny camera move */
                st_trace_opts eo = {.method = ST_METHOD_EXACT, .surface = (st_surface)sf};
                st_trace_grid(m, NULL, &eo, d, 1.0f, grid, grid, NULL, ref, NULL);
                st_trace_grid(m, NULL, &eo, d2, 1.0f, grid, grid, NULL, ref2, NULL);
                for (int mi = 0; mi < nm; mi++) {
                    st_trace_opts o = methods[mi].o;
                    o.surface = (st_surface)sf;
                    int red = st_method_reduce(o.method);
                    const st_pyramid *p = red >= 0 ? pyr[red] : NULL;
                    metrics mt;
                    measure(m, p, &o, d, d2, grid, ref, ref2, ha, hb, errs, &mt);
                    double ms = -1.0;
                    if (gpu) { /* the second run: the first compiles the shader variant */
                        st_gpu_pyramid *q = gp[red >= 0 ? red : 0];
                        for (int rep = 0; rep < 2; rep++)
                            st_gpu_trace_grid(g, q, &o, d, 1.0f, grid, grid, hits, NULL, &ms);
                    }
                    fprintf(csv,
                            "%s,%s,%dx%d,%g,%s,%d,%d,%.4f,%.4f,%.5f,%.5f,%.4f,%.3f,%.3f,%d,%zu,%.3f,"
                            "%.2f\n",
                            st_surface_name((st_surface)sf), sc, w, h, els[ei], methods[mi].label,
                            o.linear, o.binary, mt.see_through, mt.covers_sky, mt.err_median,
                            mt.err_p95, mt.flips, mt.coherence, mt.mean_it, mt.max_it, mt.capped, ms,
                            mt.mean_fetch);
                    acc *c = &table[sf][ei][mi];
                    c->it += mt.mean_it;
                    c->err += mt.see_through + mt.covers_sky;
                    c->ms += ms;
                    c->fetch += mt.mean_fetch;
                    c->n++;
                }
            }
            for (int r = 0; r < 2; r++) {
                st_pyramid_destroy(&pyr[r]);
                st_gpu_pyramid_destroy(&gp[r]);
            }
        }
        st_map_destroy(&m);
        printf("bench: %s %dx%d done\n", sc, w, h);
        fflush(stdout);
    }
    rc = st_bench_csv_close(csv, path, rc);
    free(ref);
    free(ref2);
    free(ha);
    free(hb);
    free(errs);
    free(hits);
    char machine[200];
    snprintf(machine, sizeof machine, "%s", gpu ? st_gpu_get_info(g)->renderer : "CPU only");
    for (char *c = machine; *c; c++)
        if (*c == '"' || *c == '\'' || *c == '\\' || *c == '$' || *c == '`')
            *c = ' ';
    st_cmd_gpu_close(&ctx, &g);
    if (rc)
        return st_cmd_error(cmd);

    /* summary.csv: elevation, family, label, mean iterations, error, GPU ms,
     * averaged over the scenes; elevation.csv: error at a fixed budget */
    char sum_path[4200], el_path[4200];
    FILE *sum = st_bench_csv_open(dir, "summary.csv", sum_path, sizeof sum_path);
    FILE *elf = sum ? st_bench_csv_open(dir, "elevation.csv", el_path, sizeof el_path) : NULL;
    if (!sum || !elf) {
        st_bench_csv_close(sum, sum_path, ST_ERR_IO);
        return st_cmd_error(cmd);
    }
    fprintf(sum, "surface,elevation,family,label,mean_iterations,error_pct,gpu_ms,"
                 "mean_texels_fetched\n");
    fprintf(elf, "elevation,relief_32_6,maxmin,maxmin_paper,maxmin_naive,columns_relief_32_6,"
                 "columns_maxmin,columns_maxmin_paper,columns_maxmin_naive,maxmin_iterations,"
                 "columns_maxmin_iterations,maxmin_gpu_ms,columns_maxmin_gpu_ms\n");
    for (int ei = 0; ei < nel; ei++) {
        double at[2][4] = {{0}}, mm_it[2] = {0, 0}, mm_ms[2] = {0, 0};
        for (int sf = 0; sf < 2; sf++)
            for (int mi = 0; mi < nm; mi++) {
                const acc *c = &table[sf][ei][mi];
                const st_trace_opts *o = &methods[mi].o;
                if (!c->n)
                    continue;
                if (o->method == ST_METHOD_MAXMIN) {
                    mm_it[sf] = c->it / c->n;
                    mm_ms[sf] = c->ms / c->n;
                }
                /* the relief curve: K = 6 only, so it is one line over N */
                if (o->method == ST_METHOD_RELIEF && o->binary != 6)
                    continue;
                const char *family = o->method == ST_METHOD_RELIEF ? "relief" : methods[mi].label;
                fprintf(sum, "%s,%g,%s,%s,%.3f,%.4f,%.4f,%.2f\n", st_surface_name((st_surface)sf),
                        els[ei], family, methods[mi].label, c->it / c->n, c->err / c->n,
                        c->ms / c->n, c->fetch / c->n);
                if (o->method == ST_METHOD_RELIEF && o->linear == 32)
                    at[sf][0] = c->err / c->n;
                if (o->method != ST_METHOD_RELIEF)
                    at[sf][1 + o->method] = c->err / c->n;
            }
        fprintf(elf, "%g,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.3f,%.3f,%.4f,%.4f\n", els[ei],
                at[0][0], at[0][1], at[0][2], at[0][3], at[1][0], at[1][1], at[1][2], at[1][3],
                mm_it[0], mm_it[1], mm_ms[0], mm_ms[1]);
    }
    rc = st_bench_csv_close(sum, sum_path, ST_OK);
    rc = st_bench_csv_close(elf, el_path, rc);
    if (rc)
        return st_cmd_error(cmd);
    /* rebuild scaling and frame times, with the subcommands' own code */
    const char *sizes = quick ? "256,512,1024" : "512,1024,2048,4096";
    const char *views = quick ? "256,512" : "512,1024";
    /* on the backend the rest of the report used */
    int nb = backend ? 8 : 6;
    char *rb[] = {"--size", (char *)sizes, "--radius", quick ? "8,32,128" : "8,16,32,64,128,256",
                  "-o", (char *)dir, "--backend", (char *)backend, NULL};
    char *fr[] = {"--map", quick ? "256,1024" : "512,1024,2048,4096", "--view", (char *)views,
                  "-o", (char *)dir, "--backend", (char *)backend, NULL};
    char *vw[] = {"-o", (char *)dir, quick ? "--quick" : NULL, NULL, NULL, NULL};
    if (backend) {
        vw[quick ? 3 : 2] = "--backend";
        vw[quick ? 4 : 3] = (char *)backend;
    }
    int nv = 0;
    while (vw[nv])
        nv++;
    if (st_bench_rebuild(nb, rb) || st_bench_frames(nb, fr) || st_bench_views(nv, vw))
        return 1;
    char els_list[64] = "", sizes_list[64], views_list[64];
    for (int i = 0; i < nel; i++)
        snprintf(els_list + strlen(els_list), sizeof els_list - strlen(els_list), "%s%g",
                 i ? " " : "", els[i]);
    snprintf(sizes_list, sizeof sizes_list, "%s", sizes);
    snprintf(views_list, sizeof views_list, "%s", views);
    for (char *c = sizes_list; *c; c++)
        *c = *c == ',' ? ' ' : *c;
    for (char *c = views_list; *c; c++)
        *c = *c == ',' ? ' ' : *c;
    rc = gnuplot(dir, machine, els_list, sizes_list, views_list);
    if (rc)
        return st_cmd_error(cmd);
    printf("wrote %s: accuracy.csv, summary.csv, elevation.csv, rebuild.csv, frames.csv, "
           "views.csv, views_scale.csv and the charts error_vs_iterations_el*, error_vs_ms_el*, "
           "error_vs_elevation, rebuild_vs_area, frame_vs_map, views_cost, views_scale (.png and "
           ".svg)\n",
           dir);
    return 0;
}
