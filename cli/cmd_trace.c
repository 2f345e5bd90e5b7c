#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "alloc.h"
#include "args.h"
#include "gpu/gpu.h"
#include "commands.h"
#include "io.h"
#include "result.h"
#include "trace.h"

/* The hits file may hold at most this many rays (64 Mi; 1 GiB of floats). */
#define MAX_RAYS (1 << 26)

int st_cmd_trace(int argc, char **argv)
{
    const char *cmd = "trace", *path = NULL, *outp = NULL, *backend = NULL;
    float dir[3] = {0.0f, 0.0f, 0.0f}, start = 1.0f;
    bool have_dir = false, compare = false, gpu = false, have_binary = false;
    int grid[2] = {0, 0}, method = ST_METHOD_MAXMIN, linear = 0, binary = 0, max_iter = 0;
    int surface = ST_SURFACE_SMOOTH;
    st_load_opts lo = {0};
    const st_opt opts[] = {
        ST_OPT("--dir", ST_OPT_VEC3, dir, .given = &have_dir, .form = "DX,DY,DZ",
               .help = "The rays' direction (required): DX and DY in texels, DZ in height units. "
                       "Any direction but 0,0,0: DZ below 0 descends, above 0 rises, 0 stays "
                       "level."),
        ST_OPT("--start-height", ST_OPT_FLOAT, &start, .lo = 0.0, .hi = 1.0, .arg = "S",
               .help = "The height the rays start at, in height units: 1 is the top of the "
                       "volume, where rays enter; below it they start inside the volume, on the "
                       "floor at 0."),
        ST_OPT("--grid", ST_OPT_SIZE, grid, .lo = 1, .hi = ST_MAX_DIM,
               .help = "The grid of rays, W x H of them (required; 64 Mi rays at most): on an "
                       "MW x MH map ray (i, j) starts over the point ((i + 0.5) MW / W, "
                       "(j + 0.5) MH / H), in texels."),
        ST_OPT("--method", ST_OPT_CHOICE, &method, .choices = st_method_names, .arg = "M",
               .help = "The search: maxmin (the interval test on the gap pyramid: exact, fewest "
                       "iterations), maxmin-paper (the paper's, on the paper pyramid), "
                       "maxmin-naive (the paper's without its seam fix: shows holes), relief "
                       "(Policarpo's: N linear then K binary steps) or exact (the "
                       "double-precision reference walk, CPU only)."),
        ST_OPT("--linear", ST_OPT_INT, &linear, .lo = 1, .hi = 100000,
               .dflt = ST_HELP_STR(ST_RELIEF_DEFAULT_LINEAR),
               .help = "Relief's linear steps, spread over the ray's path through the volume "
                       "(--method relief only)."),
        ST_OPT("--binary", ST_OPT_INT, &binary, .lo = 0, .hi = 64, .given = &have_binary,
               .arg = "K", .dflt = ST_HELP_STR(ST_RELIEF_DEFAULT_BINARY),
               .help = "Relief's binary steps after the linear search; 0 for none (--method "
                       "relief only)."),
        ST_OPT("--max-iter", ST_OPT_INT, &max_iter, .lo = 1, .hi = 1 << 24,
               .dflt = ST_HELP_STR(ST_TRACE_DEFAULT_CAP),
               .help = "The iteration cap of a ray: one that reaches it stops, counts as a miss "
                       "and is reported as capped."),
        ST_OPT("--compare", ST_OPT_FLAG, &compare,
               .help = "Also traces the exact reference (double precision, on the CPU) and "
                       "prints how many rays agree with it, see through the solid and cover sky; "
                       "with --gpu also how many agree with the same method on the CPU, in hits "
                       "and in iterations."),
        ST_OPTS_SURFACE(&surface),
        ST_OPT("-o", ST_OPT_STR, &outp, .arg = "HITS.exr",
               .help = "The hits file to write (required), an .exr and never the map traced: "
                       "RGBA float32, one pixel a ray, holding the hit's x and y in texels, its "
                       "height and the ray's iterations (a miss: -1, -1, -1)."),
        ST_OPTS_LOAD(&lo),
        ST_OPT_RAW_SIZE(&lo),
        ST_OPTS_GPU(&gpu, &backend),
        {0}};
    if (st_opts_parse(argc, argv, opts, &path))
        return st_cmd_error(cmd);
    int gw = grid[0], gh = grid[1];
    bool have_grid = gw > 0;
    st_trace_opts topts = {.method = (st_method)method, .surface = (st_surface)surface,
                           .linear = linear,
                           .binary = have_binary && binary == 0 ? -1 : binary, /* -1: none */
                           .max_iter = max_iter};
    if (!path || !have_dir || !have_grid || !outp) {
        st_fail(ST_ERR_ARG, "needs MAP, --dir DX,DY,DZ, --grid WxH and -o HITS.exr");
        return st_cmd_error(cmd);
    }
    if (dir[0] == 0.0f && dir[1] == 0.0f && dir[2] == 0.0f) {
        st_fail(ST_ERR_ARG, "--dir: 0,0,0 is no direction");
        return st_cmd_error(cmd);
    }
    if ((long long)gw * gh > MAX_RAYS) {
        st_fail(ST_ERR_LIMIT, "--grid: %dx%d is more than %d rays", gw, gh, MAX_RAYS);
        return st_cmd_error(cmd);
    }
    if ((linear || have_binary) && topts.method != ST_METHOD_RELIEF) {
        st_fail(ST_ERR_ARG, "--linear and --binary apply to --method relief only");
        return st_cmd_error(cmd);
    }
    if (gpu && topts.method == ST_METHOD_EXACT) {
        st_fail(ST_ERR_ARG, "--gpu: the exact walk runs in double precision, on the CPU only");
        return st_cmd_error(cmd);
    }
    if (st_cmd_check_output("-o", outp, "exr", "the hits file", (const char *const[]){path, NULL}))
        return st_cmd_error(cmd); /* before the work, not after it */

    st_map *m = NULL;
    st_pyramid *p = NULL;
    if (st_cmd_load_map(cmd, path, &lo, &m, NULL))
        return st_cmd_error(cmd);
    int reduce = st_method_reduce(topts.method);
    /* the CPU's pyramid: for the CPU's trace, or the comparison with it */
    if (reduce >= 0 && (!gpu || compare) &&
        st_pyramid_create_for(m, topts.surface, (st_reduce)reduce, &p)) {
        st_map_destroy(&m);
        return st_cmd_error(cmd);
    }
    size_t n = (size_t)gw * (size_t)gh;
    st_image img;
    st_hit *each = compare ? st_malloc(n * sizeof *each) : NULL;
    if (st_image_alloc(&img, gw, gh, 4) || (compare && !each)) {
        st_fail(ST_ERR_NOMEM, "out of memory for %zu rays", n);
        free(each);
        st_image_free(&img);
        st_pyramid_destroy(&p);
        st_map_destroy(&m);
        return st_cmd_error(cmd);
    }
    st_trace_stats s;
    int rc = ST_OK;
    double gpu_ms = 0.0;
    size_t same_hit = 0, same_iters = 0;
    char renderer[160] = "";
    if (gpu) {
        st_gl_context ctx;
        st_gpu *g = NULL;
        st_gpu_pyramid *gp = NULL;
        rc = st_cmd_gpu_open(backend, &ctx, &g);
        if (!rc)
            rc = st_gpu_pyramid_create(
                g, m,
                &(st_gpu_pyramid_desc){.surface = topts.surface,
                                       .reduce = reduce >= 0 ? (st_reduce)reduce : ST_REDUCE_GAP},
                &gp);
        if (!rc)
            rc = st_gpu_trace_grid(g, gp, &topts, dir, start, gw, gh, img.px, &s, &gpu_ms);
        if (!rc)
            snprintf(renderer, sizeof renderer, "%s", st_gpu_get_info(g)->renderer);
        st_gpu_pyramid_destroy(&gp);
        st_cmd_gpu_close(&ctx, &g);
        if (!rc && compare) {
            /* the same method on the CPU, ray by ray */
            st_hit *cpu = st_malloc(n * sizeof *cpu);
            if (!cpu)
                rc = st_fail(ST_ERR_NOMEM, "out of memory");
            else {
                st_trace_grid(m, p, &topts, dir, start, gw, gh, NULL, cpu, NULL);
                for (size_t i = 0; i < n; i++) {
                    const float *px = img.px + i * 4;
                    each[i] = (st_hit){.hit = px[2] >= 0.0f, .x = px[0], .y = px[1], .h = px[2],
                                       .iters = (int)px[3]};
                    same_hit += st_hit_agree(&each[i], &cpu[i]);
                    same_iters += each[i].iters == cpu[i].iters;
                }
                free(cpu);
            }
        }
    } else {
        st_trace_grid(m, p, &topts, dir, start, gw, gh, img.px, each, &s);
    }
    st_image_name_rgba(&img);
    if (!rc)
        rc = st_exr_write(outp, &img, ST_EXR_FLOAT);
    if (!rc) {
        printf("method %s, %s surface: %zu rays, %zu hits, mean %.2f iterations per ray, max %d, "
               "capped %zu\n",
               st_method_name(topts.method), st_surface_name(topts.surface), s.rays, s.hits,
               s.iters_sum / (double)s.rays, s.iters_max, s.capped);
        if (!gpu)
            printf("texels fetched: mean %.2f per ray\n", s.fetches_sum / (double)s.rays);
        if (gpu)
            printf("gpu: %s, %.2f ms\n", renderer, gpu_ms);
        if (gpu && compare)
            printf("against the CPU %s: hits agree on %.3f%%, iterations equal on %.3f%%\n",
                   st_method_name(topts.method), 100.0 * (double)same_hit / (double)n,
                   100.0 * (double)same_iters / (double)n);
        if (compare) {
            st_trace_opts eo = {.method = ST_METHOD_EXACT, .surface = topts.surface};
            size_t agree = 0, see_through = 0, sky = 0;
            double exact_iters = 0.0;
            for (int j = 0; j < gh; j++)
                for (int i = 0; i < gw; i++) {
                    float o[3];
                    st_hit r;
                    st_grid_origin(m->w, m->h, gw, gh, i, j, start, o);
                    st_trace_ray(m, NULL, &eo, o, dir, &r);
                    const st_hit *x = &each[(size_t)j * gw + i];
                    agree += st_hit_agree(x, &r);
                    see_through += r.hit && !x->hit;
                    sky += !r.hit && x->hit;
                    exact_iters += r.iters;
                }
            printf("against exact: %.3f%% agree (%zu of %zu rays), see-through %zu, covers-sky "
                   "%zu; exact walk %.2f cells per ray\n",
                   100.0 * (double)agree / (double)n, agree, n, see_through, sky,
                   exact_iters / (double)n);
        }
    }
    free(each);
    st_image_free(&img);
    st_pyramid_destroy(&p);
    st_map_destroy(&m);
    return rc ? st_cmd_error(cmd) : 0;
}
