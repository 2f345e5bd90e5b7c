/* strata bench views: what the views users have cost, and how exact they
 * are. A fixed set of cameras over each scene (the default view; 15, 5 and
 * 1 degrees from outside; first person inside the volume, at eye height,
 * looking at the horizon; under an overhang looking up; a side view and a
 * top view; the default view under a high and a low light), for both
 * surface models and every method. Each row renders the view on the GPU
 * (the best of three, after a run that makes the program) and its cost
 * view (every camera and shadow ray's iterations and texels, per pixel),
 * and traces a grid of the same camera rays on the CPU with the method and
 * with the exact reference: views.csv. A second table follows the default
 * scene over map sizes for the default view, the 1-degree view and first
 * person (views_scale.csv). Then the chart, and the targets read off the
 * tables. Measurements only: nothing is asserted. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "alloc.h"
#include "args.h"
#include "bench.h"
#include "gpu/gpu.h"
#include "progress.h"
#include "result.h"
#include "scenes.h"

/* Where the eye is: orbiting outside, at eye height over the ground, or
 * in the gap under an overhang. */
typedef enum eye { EYE_ORBIT, EYE_GROUND, EYE_GAP } eye;

typedef struct view {
    const char *name;
    float yaw, pitch, dist; /* dist in map sizes; for an eye inside, its distance to the point
                             * it orbits */
    eye eye;
    float light_az, light_el;
} view;

static const view views[] = {
    {"default", 35, 35, 1.4f, EYE_ORBIT, 160, 35},
    {"outside-15", 35, 15, 1.2f, EYE_ORBIT, 160, 35},
    {"outside-5", 35, 5, 1.0f, EYE_ORBIT, 160, 35},
    {"outside-1", 35, 1, 0.8f, EYE_ORBIT, 160, 35},
    {"first-person", 35, 1, 0.05f, EYE_GROUND, 160, 35},
    {"under-overhang", 35, -40, 0.05f, EYE_GAP, 160, 35},
    {"side", 90, 3, 1.0f, EYE_ORBIT, 160, 35},
    {"top", 90, 89.5f, 1.3f, EYE_ORBIT, 160, 35},
    {"light-high", 35, 35, 1.4f, EYE_ORBIT, 160, 80},
    {"light-low", 35, 35, 1.4f, EYE_ORBIT, 160, 5},
};
enum { NV = sizeof views / sizeof views[0] };

typedef struct method {
    const char *label;
    st_trace_opts o;
} method;

static const method methods[] = {{"maxmin", {.method = ST_METHOD_MAXMIN}},
                                 {"maxmin-paper", {.method = ST_METHOD_MAXMIN_PAPER}},
                                 {"maxmin-naive", {.method = ST_METHOD_MAXMIN_NAIVE}},
                                 {"relief-16-6", {.method = ST_METHOD_RELIEF, .linear = 16,
                                                  .binary = 6}},
                                 {"relief-32-6", {.method = ST_METHOD_RELIEF, .linear = 32,
                                                  .binary = 6}}};
enum { NM = sizeof methods / sizeof methods[0] };

/* The top of the solid in texel (x, y), or 0. */
static float column_top(const st_map *m, int x, int y)
{
    float t[4];
    st_map_get(m, x, y, t);
    return t[ST_R] > t[ST_G] ? t[ST_R] : 0.0f;
}

/* The gap of texel (x, y) under its upper block: [ground, roof], the
 * ground being the lower block's top (or the floor); false where no block
 * floats over one. */
static bool gap_at(const st_map *m, int x, int y, float *ground, float *roof)
{
    float t[4];
    st_map_get(m, x < 0 ? 0 : x >= m->w ? m->w - 1 : x, y < 0 ? 0 : y >= m->h ? m->h - 1 : y, t);
    *ground = t[ST_B] > t[ST_A] ? t[ST_B] : 0.0f;
    *roof = t[ST_G];
    return t[ST_R] > t[ST_G] && *roof > *ground;
}

/* Where an eye inside goes: over the texels of the map's middle half, the
 * one nearest the centre that suits it. At eye height over the ground: the
 * ground's top there plus 0.06 of the volume, where that is below 0.9. In a
 * gap: the middle of a gap of a tenth of the volume or more under a block,
 * under a roof that reaches a 32nd of the map around it (so that an eye
 * looking up sees it), nearest the centre. False when no texel suits. */
static bool place_eye(const st_map *m, eye kind, float out[3])
{
    int reach = (m->w < m->h ? m->w : m->h) / 32;
    reach = reach < 2 ? 2 : reach;
    float best = INFINITY;
    for (int y = m->h / 4; y < m->h - m->h / 4; y++)
        for (int x = m->w / 4; x < m->w - m->w / 4; x++) {
            float dx = (float)x + 0.5f - 0.5f * m->w, dy = (float)y + 0.5f - 0.5f * m->h;
            float d2 = dx * dx + dy * dy, h;
            /* the eye sits clear of its neighbours too: the highest top of
             * the 3 x 3 texels around it */
            if (kind == EYE_GROUND) {
                float top = 0.0f;
                for (int j = -1; j <= 1; j++)
                    for (int i = -1; i <= 1; i++) {
                        int cx = x + i < 0 ? 0 : x + i >= m->w ? m->w - 1 : x + i;
                        int cy = y + j < 0 ? 0 : y + j >= m->h ? m->h - 1 : y + j;
                        top = fmaxf(top, column_top(m, cx, cy));
                    }
                h = top + 0.06f;
                if (h > 0.9f)
                    continue;
            } else {
                float lo, hi;
                if (!gap_at(m, x, y, &lo, &hi) || hi - lo < 0.1f)
                    continue;
                h = 0.5f * (lo + hi);
                bool roofed = true;
                for (int j = -reach; j <= reach && roofed; j++)
                    for (int i = -reach; i <= reach && roofed; i++) {
                        float g, r;
                        roofed = gap_at(m, x + i, y + j, &g, &r) && g < h - 0.02f && r > h + 0.02f;
                    }
                if (!roofed)
                    continue;
            }
            if (d2 < best) {
                best = d2;
                out[0] = (float)x + 0.5f;
                out[1] = (float)y + 0.5f;
                out[2] = h;
            }
        }
    return best < INFINITY;
}

/* The render parameters of view v over m at w x h pixels; *placed says
 * where the eye went ("orbit", "ground", "gap", or "none": no texel suited,
 * and the eye went to the ground). */
static st_render_params view_params(const st_map *m, const view *v, int w, int h,
                                    const char **placed)
{
    st_render_params rp = st_render_default(w, h);
    rp.yaw = v->yaw;
    rp.pitch = v->pitch;
    rp.dist = v->dist;
    rp.light_az = v->light_az;
    rp.light_el = v->light_el;
    *placed = "orbit";
    if (v->eye == EYE_ORBIT)
        return rp;
    float e[3];
    bool ok = place_eye(m, v->eye, e);
    *placed = ok ? (v->eye == EYE_GAP ? "gap" : "ground") : "none";
    if (!ok && !place_eye(m, EYE_GROUND, e)) { /* no ground under 0.9 either */
        e[0] = 0.5f * m->w;
        e[1] = 0.5f * m->h;
        e[2] = 0.95f;
    }
    /* the orbit centre that puts the eye at e (the camera sits at the
     * centre plus dist map sizes along yaw and pitch) */
    const float deg = 3.14159265f / 180.0f, size = (float)(m->w > m->h ? m->w : m->h);
    float d = v->dist * size, p = v->pitch * deg, y = v->yaw * deg;
    float at[3] = {e[0] - d * cosf(p) * cosf(y), e[1] - d * cosf(p) * sinf(y),
                   e[2] - d * sinf(p) / m->depth};
    st_render_look_at(m, &rp, at);
    return rp;
}

/* What the CPU finds on a grid of the view's camera rays. */
typedef struct agreement {
    size_t rays, agree, see_through, covers_sky, capped, rising, rising_agree;
} agreement;

/* The camera rays of a gx x gy grid over the view, entered into the
 * volume as the renderer enters them: *n of them, origins and directions. */
static int camera_rays(const st_map *m, const st_render_params *rp, int gx, int gy, float **o,
                       float **d, size_t *n)
{
    *o = st_malloc((size_t)gx * gy * 3 * sizeof(float));
    *d = st_malloc((size_t)gx * gy * 3 * sizeof(float));
    *n = 0;
    if (!*o || !*d)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    for (int j = 0; j < gy; j++)
        for (int i = 0; i < gx; i++) {
            float px = ((float)i + 0.5f) * (float)rp->width / (float)gx;
            float py = ((float)j + 0.5f) * (float)rp->height / (float)gy;
            if (st_camera_entry(m, rp, px, py, *o + 3 * *n, *d + 3 * *n))
                ++*n;
        }
    return ST_OK;
}

static agreement agree_on(const st_map *m, const st_pyramid *p, const st_trace_opts *o,
                          const float *org, const float *dir, const st_hit *ref, size_t n)
{
    agreement a = {.rays = n};
    for (size_t i = 0; i < n; i++) {
        st_hit h;
        st_trace_ray(m, p, o, org + 3 * i, dir + 3 * i, &h);
        bool ok = st_hit_agree(&h, &ref[i]);
        a.agree += ok;
        a.see_through += ref[i].hit && !h.hit;
        a.covers_sky += !ref[i].hit && h.hit;
        a.capped += h.capped;
        if (dir[3 * i + 2] > 0.0f) {
            a.rising++;
            a.rising_agree += ok;
        }
    }
    return a;
}

static double pct(size_t k, size_t n) { return n ? 100.0 * (double)k / (double)n : 100.0; }

/* A share for the CSV: empty where there is nothing to share out. */
static const char *pct_field(size_t k, size_t n, char buf[32])
{
    if (!n)
        return "";
    snprintf(buf, 32, "%.3f", pct(k, n));
    return buf;
}

/* The render time of rp: the best of 3 after a run that makes the program. */
static int best_ms(st_gpu *g, const st_map *m, st_gpu_pyramid *p, st_gpu_pyramid *paper,
                   const st_render_params *rp, unsigned char *img, double *ms)
{
    int rc = ST_OK;
    for (int rep = 0; rep < 4 && !rc; rep++) {
        double t = 0.0;
        rc = st_gpu_render(g, m, p, paper, rp, img, &t);
        if (rep == 1 || (rep > 1 && t < *ms))
            *ms = t;
    }
    return rc;
}

/* One row: the method on one view of one map and surface model. */
typedef struct row {
    double ms, px_iters, cam_iters, shadow_iters, fetches;
    int max_iters;
    size_t capped_px;
    agreement a;
    float camera[6]; /* as render takes it: --camera YAW,PITCH,DIST --look-at X,Y,H */
} row;

typedef struct bench_views {
    st_gpu *g;
    int iw, ih, gx, gy;
    unsigned char *img;
} bench_views;

/* Measures every method of `mset` (indices into methods, -1 ended) on view
 * v of m, both surface models, into rows[surface][method]. */
static int measure(bench_views *b, const st_map *m, const view *v, const int *mset,
                   row rows[2][NM], const char **placed)
{
    int rc = ST_OK;
    for (int sf = 0; sf < 2 && !rc; sf++) {
        st_gpu_pyramid *gp[2] = {NULL, NULL};
        st_pyramid *cp[2] = {NULL, NULL};
        for (int r = 0; r < 2 && !rc; r++) {
            rc = st_gpu_pyramid_create(
                b->g, m, &(st_gpu_pyramid_desc){.surface = (st_surface)sf, .reduce = (st_reduce)r},
                &gp[r]);
            if (!rc)
                rc = st_pyramid_create_for(m, (st_surface)sf, (st_reduce)r, &cp[r]);
        }
        st_render_params rp = view_params(m, v, b->iw, b->ih, placed);
        rp.opts.surface = (st_surface)sf;
        float *org = NULL, *dir = NULL;
        size_t n = 0;
        st_hit *ref = NULL;
        if (!rc)
            rc = camera_rays(m, &rp, b->gx, b->gy, &org, &dir, &n);
        if (!rc && !(ref = st_malloc((n ? n : 1) * sizeof *ref)))
            rc = st_fail(ST_ERR_NOMEM, "out of memory");
        st_trace_opts eo = {.method = ST_METHOD_EXACT, .surface = (st_surface)sf};
        for (size_t i = 0; i < n && !rc; i++)
            st_trace_ray(m, NULL, &eo, org + 3 * i, dir + 3 * i, &ref[i]);
        for (int k = 0; mset[k] >= 0 && !rc; k++) {
            const method *me = &methods[mset[k]];
            rp.opts = me->o;
            rp.opts.surface = (st_surface)sf;
            int red = st_method_reduce(rp.opts.method);
            st_gpu_pyramid *p = gp[red >= 0 ? red : 0];
            row *r = &rows[sf][mset[k]];
            memset(r, 0, sizeof *r);
            float cam[6] = {rp.yaw, rp.pitch, rp.dist, rp.pan[0] + 0.5f * m->w,
                            rp.pan[1] + 0.5f * m->h, rp.pan[2] / m->depth + 0.35f};
            memcpy(r->camera, cam, sizeof cam);
            rc = best_ms(b->g, m, p, NULL, &rp, b->img, &r->ms);
            st_render_cost c;
            if (!rc)
                rc = st_gpu_render_cost(b->g, m, p, NULL, &rp, &c, NULL);
            if (rc)
                break;
            double px = (double)c.pixels;
            r->px_iters = (c.camera_iters + c.shadow_iters) / px;
            r->cam_iters = c.entered ? c.camera_iters / (double)c.entered : 0.0;
            r->shadow_iters = c.shadow_iters / px;
            r->fetches = c.fetches / px;
            r->max_iters = c.pixel_max;
            r->capped_px = c.capped;
            r->a = agree_on(m, red >= 0 ? cp[red] : NULL, &rp.opts, org, dir, ref, n);
        }
        free(org);
        free(dir);
        free(ref);
        for (int r = 0; r < 2; r++) {
            st_gpu_pyramid_destroy(&gp[r]);
            st_pyramid_destroy(&cp[r]);
        }
    }
    return rc;
}

static void write_row(FILE *csv, const char *scene, int size, int sf, int mi, const view *v,
                      const char *placed, const row *r)
{
    char b1[32], b2[32];
    fprintf(csv,
            "%s,%d,%s,%s,%s,%s,%.3f,%.3f,%.3f,%.3f,%d,%.3f,%zu,%zu,%s,%zu,%s,%zu,%zu,%zu,"
            "%g,%g,%g,%.2f,%.2f,%.4f\n",
            scene, size, st_surface_name((st_surface)sf), methods[mi].label, v->name, placed, r->ms,
            r->px_iters, r->cam_iters, r->shadow_iters, r->max_iters, r->fetches, r->capped_px,
            r->a.rays, pct_field(r->a.agree, r->a.rays, b1), r->a.rising,
            pct_field(r->a.rising_agree, r->a.rising, b2), r->a.see_through, r->a.covers_sky,
            r->a.capped, r->camera[0], r->camera[1], r->camera[2], r->camera[3], r->camera[4],
            r->camera[5]);
}

static const char *header =
    "scene,size,surface,method,view,eye,ms,iterations_per_pixel,camera_iterations_per_ray,"
    "shadow_iterations_per_pixel,max_pixel_iterations,texels_per_pixel,capped_pixels,cpu_rays,"
    "agree_pct,rising_rays,rising_agree_pct,see_through,covers_sky,cpu_capped,"
    "yaw,pitch,dist,look_x,look_y,look_h\n";

/* What the targets of the views say, read off the rows measured. */
typedef struct targets {
    double worst_smooth_ratio, worst_relief_ratio, worst_rising_agree;
    const char *smooth_at, *relief_at, *rising_at;
    size_t see_through, capped;
} targets;

static void note_targets(targets *t, const char *scene, const view *v, row rows[2][NM])
{
    double s = rows[0][0].ms / rows[1][0].ms; /* smooth over columns, maxmin */
    if (s > t->worst_smooth_ratio) {
        t->worst_smooth_ratio = s;
        t->smooth_at = v->name;
    }
    for (int sf = 0; sf < 2; sf++) {
        double q = rows[sf][3].ms / rows[sf][0].ms; /* relief-16 over maxmin */
        if (q > t->worst_relief_ratio) {
            t->worst_relief_ratio = q;
            t->relief_at = v->name;
        }
        for (int mi = 0; mi < 2; mi++) { /* the exact methods */
            const agreement *a = &rows[sf][mi].a;
            double r = pct(a->rising_agree, a->rising);
            if (r < t->worst_rising_agree) {
                t->worst_rising_agree = r;
                t->rising_at = scene;
            }
            t->see_through += a->see_through;
            t->capped += a->capped + rows[sf][mi].capped_px;
        }
    }
}

int st_bench_views(int argc, char **argv)
{
    const char *cmd = "bench views", *dir = "bench", *backend = NULL;
    int size = 512, image[2] = {512, 384}, sizes[8] = {256, 1024, 4096}, nsizes = 3;
    bool quick = false;
    const st_opt opts[] = {
        ST_OPT("--size", ST_OPT_INT, &size, .lo = 16, .hi = 8192,
               .help = "The side of the five square scenes whose views are measured, in "
                       "texels."),
        ST_OPT("--sizes", ST_OPT_INTS, sizes, .lo = 16, .hi = 8192, .max = 8, .count = &nsizes,
               .help = "The sizes of the default scene, in texels a side, over which three of "
                       "the views are measured again (views_scale.csv)."),
        ST_OPT("--image", ST_OPT_SIZE, image, .lo = 16, .hi = 4096,
               .help = "The size of the images rendered, in pixels."),
        ST_OPT("--quick", ST_OPT_FLAG, &quick,
               .help = "Small maps, images and ray grids, for the tests: the tables' shape, not "
                       "their figures. It overrides --size, --sizes and --image."),
        ST_OPT("-o", ST_OPT_STR, &dir, .arg = "DIR",
               .help = "The folder the CSV files and charts go to, made when missing."),
        ST_OPT_BACKEND(&backend),
        {0}};
    if (st_opts_parse(argc, argv, opts, NULL))
        return st_cmd_error(cmd);
    static const char *const scenes[] = {"default", "arches", "weave", "seams", "single"};
    if (quick) { /* small, for the tests: the tables' shape, not their figures */
        size = 96;
        image[0] = 96;
        image[1] = 72;
        sizes[0] = 64;
        sizes[1] = 128;
        nsizes = 2;
    }
    bench_views b = {.iw = image[0], .ih = image[1], .gx = quick ? 24 : 96,
                     .gy = quick ? 18 : 72};
    st_gl_context ctx = {0};
    char path[4096], spath[4096];
    FILE *csv = NULL, *scsv = NULL;
    int rc = st_cmd_gpu_open(backend, &ctx, &b.g);
    if (!rc && !(b.img = st_malloc((size_t)b.iw * b.ih * 4)))
        rc = st_fail(ST_ERR_NOMEM, "out of memory");
    if (!rc && !(csv = st_bench_csv_open(dir, "views.csv", path, sizeof path)))
        rc = ST_ERR_IO;
    if (!rc && !(scsv = st_bench_csv_open(dir, "views_scale.csv", spath, sizeof spath)))
        rc = ST_ERR_IO;
    targets t = {.worst_rising_agree = 100.0};
    if (!rc) {
        fputs(header, csv);
        fputs(header, scsv);
        printf("# %s; %dx%d maps, %dx%d images, shadows on; agreement on a %dx%d grid of the "
               "same camera rays, against the exact reference of each surface model\n",
               st_gpu_get_info(b.g)->renderer, size, size, b.iw, b.ih, b.gx, b.gy);
        printf("%-8s %-8s %-13s %-15s %8s %8s %8s %7s %8s %8s\n", "scene", "surface", "method",
               "view", "ms", "it/px", "it/ray", "tex/px", "agree%", "rising%");
    }
    static const int all_methods[] = {0, 1, 2, 3, 4, -1};
    for (size_t si = 0; si < sizeof scenes / sizeof scenes[0] && !rc; si++) {
        st_map *m = NULL;
        rc = st_scene_create(scenes[si], size, size, &m);
        for (int vi = 0; vi < NV && !rc; vi++) {
            row rows[2][NM];
            const char *placed;
            st_progress_begin(views[vi].name);
            rc = measure(&b, m, &views[vi], all_methods, rows, &placed);
            st_progress_end(!rc);
            if (rc)
                break;
            note_targets(&t, scenes[si], &views[vi], rows);
            for (int sf = 0; sf < 2; sf++)
                for (int mi = 0; mi < NM; mi++) {
                    const row *r = &rows[sf][mi];
                    write_row(csv, scenes[si], size, sf, mi, &views[vi], placed, r);
                    printf("%-8s %-8s %-13s %-15s %8.2f %8.2f %8.2f %7.2f %8.3f %8.3f\n",
                           scenes[si], st_surface_name((st_surface)sf), methods[mi].label,
                           views[vi].name, r->ms, r->px_iters, r->cam_iters, r->fetches,
                           pct(r->a.agree, r->a.rays), pct(r->a.rising_agree, r->a.rising));
                }
            fflush(stdout);
        }
        st_map_destroy(&m);
    }
    /* the default scene over map sizes: the default view, 1 degree from
     * outside, first person; maxmin and relief-16 */
    static const int scale_methods[] = {0, 3, -1};
    static const int scale_views[] = {0, 3, 4};
    double first_ratio_worst = 0.0, growth[2] = {0.0, 0.0}, first_ms[2][8] = {{0}};
    for (int k = 0; k < nsizes && !rc; k++) {
        st_map *m = NULL;
        rc = st_scene_create("default", sizes[k], sizes[k], &m);
        double def_ms[2] = {0, 0};
        for (int j = 0; j < 3 && !rc; j++) {
            const view *v = &views[scale_views[j]];
            row rows[2][NM];
            const char *placed;
            st_progress_begin(v->name);
            rc = measure(&b, m, v, scale_methods, rows, &placed);
            st_progress_end(!rc);
            for (int sf = 0; sf < 2 && !rc; sf++) {
                for (int q = 0; scale_methods[q] >= 0; q++)
                    write_row(scsv, "default", sizes[k], sf, scale_methods[q], v, placed,
                              &rows[sf][scale_methods[q]]);
                if (j == 0)
                    def_ms[sf] = rows[sf][0].ms;
                if (j == 1) {
                    first_ms[sf][k] = rows[sf][0].ms;
                    first_ratio_worst = fmax(first_ratio_worst, rows[sf][0].ms / def_ms[sf]);
                }
                printf("%-8s %5d %-8s %-13s %-15s %8.2f ms %8.2f it/px\n", "default", sizes[k],
                       st_surface_name((st_surface)sf), "maxmin", v->name, rows[sf][0].ms,
                       rows[sf][0].px_iters);
            }
        }
        st_map_destroy(&m);
    }
    for (int sf = 0; sf < 2 && nsizes > 1; sf++)
        growth[sf] = first_ms[sf][nsizes - 1] / first_ms[sf][0];
    rc = st_bench_csv_close(csv, path, rc);
    rc = st_bench_csv_close(scsv, spath, rc);
    if (!rc) {
        static const char *const verdict[2] = {"missed", "met"};
        printf("targets, as measured here:\n");
        printf("  %s: outside-1 (35,1,0.8) against the default view, maxmin, worst over sizes "
               "and models: %.2f times (target: at most 3)\n", verdict[first_ratio_worst <= 3.0],
               first_ratio_worst);
        printf("  %s: outside-1 from %d to %d texels a side: %.2f times smooth, %.2f times "
               "columns (target: at most 2)\n", verdict[growth[0] <= 2.0 && growth[1] <= 2.0],
               sizes[0], sizes[nsizes - 1], growth[0], growth[1]);
        printf("  %s: smooth against columns, maxmin, worst view: %.2f times at %s (target: at "
               "most 1.5)\n", verdict[t.worst_smooth_ratio <= 1.5], t.worst_smooth_ratio,
               t.smooth_at ? t.smooth_at : "-");
        printf("  %s: relief-16-6 against maxmin, worst view: %.2f times at %s (target: below "
               "1)\n", verdict[t.worst_relief_ratio < 1.0], t.worst_relief_ratio,
               t.relief_at ? t.relief_at : "-");
        printf("  %s: rising camera rays of maxmin and maxmin-paper that agree with the exact "
               "reference, worst: %.3f%% (%s) (target: 99.9%%); see-through %zu, capped %zu "
               "(target: 0)\n",
               verdict[t.worst_rising_agree >= 99.9 && !t.see_through && !t.capped],
               t.worst_rising_agree, t.rising_at ? t.rising_at : "on every scene", t.see_through,
               t.capped);
        char machine[256];
        snprintf(machine, sizeof machine, "machine='%.200s'", st_gpu_get_info(b.g)->renderer);
        for (char *c = machine + 9; *c && c[1]; c++)
            if (*c == '\'' || *c == '"')
                *c = ' ';
        rc = st_bench_gnuplot(dir, "views.gp", machine);
    }
    if (!rc)
        printf("wrote %s, %s and the charts views_cost and views_scale (.png and .svg)\n", path,
               spath);
    free(b.img);
    st_cmd_gpu_close(&ctx, &b.g);
    return rc ? st_cmd_error(cmd) : 0;
}
