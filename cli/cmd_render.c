#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "alloc.h"
#include "afile.h"
#include "args.h"
#include "commands.h"
#include "export.h"
#include "gpu/gpu.h"
#include "io.h"
#include "parse.h"
#include "progress.h"
#include "result.h"

/* "AZ,EL" with 0 < EL <= 90 degrees. */
static int parse_light(const char *opt, const char *v, void *out)
{
    float *light = out;
    const char *comma = strchr(v, ',');
    char az[64];
    if (!comma || (size_t)(comma - v) >= sizeof az)
        goto bad;
    memcpy(az, v, (size_t)(comma - v));
    az[comma - v] = '\0';
    if (!st_parse_float_in(az, -1e6f, 1e6f, false, &light[0]) ||
        !st_parse_float_in(comma + 1, 0.0f, 90.0f, true, &light[1]))
        goto bad;
    return ST_OK;
bad:
    return st_fail(ST_ERR_ARG, "%s: '%s' is not AZ,EL with 0 < EL <= 90 degrees", opt, v);
}

/* The renderer's colour encoding, both ways: render.frag's finish() writes
 * pow(linear, 1 / 2.2). */
#define RENDER_GAMMA 2.2f

static float to_linear(float c) { return powf(c, RENDER_GAMMA); }

static float from_linear(float c) { return powf(c, 1.0f / RENDER_GAMMA); }

/* The pixels of an image on solid (alpha 255) and on the floor (128). */
static void count_hits(const unsigned char *px, size_t pixels, double *solid, double *floor)
{
    for (size_t i = 0; i < pixels; i++) {
        *solid += px[4 * i + 3] == 255;
        *floor += px[4 * i + 3] > 0 && px[4 * i + 3] < 255;
    }
}

/* n renders, each ray of each moved within its pixel by the Halton (2, 3)
 * points, into px with straight alpha: the colour the mean in linear light
 * of the samples that hit relief or floor (of the sky's where none did),
 * the alpha the samples' mean; *ms sums
 * their GPU time, *solid and *floor the pixels on solid and floor over the
 * samples, over n. */
static int render_samples(st_gpu *g, const st_map *m, st_gpu_pyramid *p, st_gpu_pyramid *paper,
                          const st_render_params *rp0, int n, unsigned char *px, double *ms,
                          double *solid, double *floor)
{
    size_t count = (size_t)rp0->width * (size_t)rp0->height * 4;
    float *sum = st_calloc(count, sizeof(float)), *sky = st_calloc(count, sizeof(float));
    int *hits = st_calloc(count / 4, sizeof(int));
    if (!sum || !sky || !hits) {
        free(sum);
        free(sky);
        free(hits);
        return st_fail(ST_ERR_NOMEM, "out of memory for %d samples", n);
    }
    float linear[256];
    for (int i = 0; i < 256; i++)
        linear[i] = to_linear((float)i / 255.0f);
    st_render_params rp = *rp0;
    int rc = ST_OK;
    *ms = 0.0;
    for (int s = 0; s < n && !rc; s++) {
        rp.jitter[0] = st_halton(s + 1, 2) - 0.5f;
        rp.jitter[1] = st_halton(s + 1, 3) - 0.5f;
        double one = 0.0;
        rc = st_gpu_render(g, m, p, paper, &rp, px, &one);
        *ms += one;
        if (!rc)
            count_hits(px, count / 4, solid, floor);
        /* straight alpha: the colour of what the samples hit (relief or
         * floor), apart from the sky's; the alpha their coverage */
        for (size_t i = 0; !rc && i < count; i += 4) {
            bool hit = px[i + 3] > 0;
            for (int c = 0; c < 3; c++)
                (hit ? sum : sky)[i + (size_t)c] += linear[px[i + (size_t)c]];
            sum[i + 3] += (float)px[i + 3];
            hits[i / 4] += hit;
        }
        st_progress_step((double)(s + 1) / n);
    }
    for (size_t i = 0; !rc && i < count; i += 4) {
        int k = hits[i / 4];
        for (int c = 0; c < 3; c++) {
            float v = k ? sum[i + (size_t)c] / (float)k : sky[i + (size_t)c] / (float)n;
            px[i + (size_t)c] = (unsigned char)lrintf(fminf(fmaxf(255.0f * from_linear(v), 0.0f),
                                                            255.0f));
        }
        px[i + 3] = (unsigned char)lrintf(fminf(fmaxf(sum[i + 3] / (float)n, 0.0f), 255.0f));
    }
    free(sum);
    free(sky);
    free(hits);
    *solid /= n;
    *floor /= n;
    return rc;
}

int st_cmd_render(int argc, char **argv)
{
    const char *cmd = "render", *path = NULL, *outp = NULL, *backend = NULL;
    bool full = false, no_shadows = false, have_camera = false, have_light = false,
         have_level = false, have_layer = false, have_look = false, cost = false;
    int size[2] = {512, 512}, method = ST_METHOD_MAXMIN, view = ST_VIEW_SHADED,
        samples = ST_RENDER_SAMPLES_DEFAULT;
    int surface = ST_SURFACE_SMOOTH;
    st_render_params rp = st_render_default(512, 512);
    rp.opts.linear = rp.opts.binary = 0; /* set only by --linear and --binary */
    /* the defaults, for --help; used only when given */
    float cam[3] = {rp.yaw, rp.pitch, rp.dist}, light[2] = {rp.light_az, rp.light_el},
          look[3] = {0, 0, 0};
    char light_default[64];
    snprintf(light_default, sizeof light_default, "%g,%g", rp.light_az, rp.light_el);
    st_load_opts lo = {0};
    /* every method but the last, exact, which runs on the CPU only */
    static const char *const methods[] = {"maxmin", "maxmin-paper", "maxmin-naive", "relief",
                                          NULL};
    static const char *const views[] = {"shaded", "iterations", "inversions", "layers", "height",
                                        NULL}; /* st_view order */
    const st_opt opts[] = {
        ST_OPT("-o", ST_OPT_STR, &outp, .arg = "PNG",
               .help = "The image to write, a .png (RGBA, 8 bits a channel, the alpha 255 on "
                       "relief, 128 on the floor and 0 elsewhere; required)."),
        ST_OPT("--method", ST_OPT_CHOICE, &method, .choices = methods, .arg = "M",
               .help = "The search of every camera and shadow ray: maxmin (the interval test on "
                       "the gap pyramid: exact, fewest iterations), maxmin-paper (the paper's), "
                       "maxmin-naive (the paper's without its seam fix: shows holes) or relief "
                       "(N linear then K binary steps). exact runs on the CPU only: trace has "
                       "it."),
        ST_OPT("--size", ST_OPT_SIZE, size, .lo = 1, .hi = 8192,
               .help = "The image's width and height, in pixels."),
        ST_OPT("--camera", ST_OPT_VEC3, cam, .given = &have_camera, .form = "YAW,PITCH,DIST",
               .dflt = "35,35, centred on the map from the distance that frames it whole",
               .help = "Orbits the point looked at (--look-at): yaw and pitch in degrees, the "
                       "pitch in -89..89.9 (below 0: from below, looking up), and the distance "
                       "in map sizes (the larger side), in 0.05..100. Yaw 90 looks from the "
                       "image's bottom edge; 90,89.9,1.2 is the top view."),
        ST_OPT("--look-at", ST_OPT_VEC3, look, .given = &have_look, .form = "X,Y,H",
               .dflt = "the volume's centre, at 0.35 of its height",
               .help = "The point the camera orbits and looks at: X and Y in texels, H a height "
                       "of the volume in 0..1. With a short distance the eye is inside the "
                       "volume, between features, as a player's is."),
        ST_OPT("--samples", ST_OPT_INT, &samples, .lo = 1, .hi = 64, .arg = "N",
               .help = "Rays a pixel, each an exact search, spread over the pixel (a Halton "
                       "pattern): the colour is the mean, in linear light, of what they hit, "
                       "the alpha their coverage (straight alpha; 128 is then no longer only "
                       "the floor). Edges, rims and thin walls lose their jaggies at N times "
                       "the cost; 4 is where the speckles of a close-up stop falling. 1 sends "
                       "one ray through the pixel's centre: the image trace and the engine "
                       "export match pixel for pixel."),
        ST_OPT("--cost", ST_OPT_FLAG, &cost,
               .help = "Also prints what the view cost: iterations per pixel (camera and shadow "
                       "rays apart), the most of one pixel and of one camera ray, texels fetched "
                       "per pixel and rays stopped by the cap."),
        ST_OPT("--light", ST_OPT_FN, light, .fn = parse_light, .given = &have_light, .arg = "AZ,EL",
               .dflt = light_default,
               .help = "The directional light: azimuth and elevation in degrees, "
                       "0 < EL <= 90."),
        ST_OPT("--view", ST_OPT_CHOICE, &view, .choices = views,
               .help = "What the pixels show: shaded (the lit relief), iterations (a heat map "
                       "of the search's iterations, camera and shadow rays together: blue none, "
                       "red 8 per pyramid level), inversions (in red, the inverted texels of the "
                       "paper pyramid's level --level), layers (blue: 2 layers, orange: 4) or "
                       "height (surface --layer's height as a colour ramp)."),
        ST_OPTS_SURFACE(&surface),
        ST_OPT("--layer", ST_OPT_INT, &rp.layer, .lo = 0, .hi = 3, .given = &have_layer, .arg = "S",
               .help = "The surface --view height shows: 0 the top of block 1, 1 its bottom, 2 "
                       "the top of block 2, 3 its bottom (--view height only)."),
        ST_OPT("--level", ST_OPT_INT, &rp.inv_level, .lo = 0, .hi = ST_MAX_LEVELS - 1,
               .given = &have_level, .arg = "K",
               .help = "The level of the paper pyramid --view inversions shows; the map must "
                       "have it (--view inversions only)."),
        ST_OPT("--linear", ST_OPT_INT, &rp.opts.linear, .lo = 1, .hi = 100000,
               .dflt = ST_HELP_STR(ST_RELIEF_DEFAULT_LINEAR),
               .help = "Relief's linear steps, spread over a ray's path through the volume "
                       "(--method relief only)."),
        ST_OPT("--binary", ST_OPT_INT, &rp.opts.binary, .lo = 1, .hi = 64, .arg = "K",
               .dflt = ST_HELP_STR(ST_RELIEF_DEFAULT_BINARY),
               .help = "Relief's binary steps after the linear search (--method relief only)."),
        ST_OPT("--four-channels", ST_OPT_FLAG, &full, /* measures the saving */
               .help = "Keeps the GPU pyramid in four channels a texel, and searches all four, "
                       "whatever the map holds: by default a map with fewer blocks gets "
                       "narrower textures and the search may read a two-channel hull. To "
                       "measure what that saves."),
        ST_OPT("--no-shadows", ST_OPT_FLAG, &no_shadows,
               .help = "Drops the shadow rays, the second search from each lit pixel toward "
                       "the light."),
        ST_OPTS_LOAD(&lo),
        ST_OPT_BACKEND(&backend),
        {0}};
    if (st_opts_parse(argc, argv, opts, &path))
        return st_cmd_error(cmd);
    if (have_camera && (cam[1] < -89.0f || cam[1] > 89.9f)) {
        st_fail(ST_ERR_ARG, "--camera: the pitch %g is not in -89..89.9 degrees", cam[1]);
        return st_cmd_error(cmd);
    }
    if (have_camera && (cam[2] < 0.05f || cam[2] > 100.0f)) {
        st_fail(ST_ERR_ARG, "--camera: the distance %g is not in 0.05..100 map sizes", cam[2]);
        return st_cmd_error(cmd);
    }
    rp.width = size[0];
    rp.height = size[1];
    rp.opts.method = (st_method)method;
    rp.opts.surface = (st_surface)surface;
    rp.view = (st_view)view;
    rp.shadows = !no_shadows;
    if (have_camera) {
        rp.yaw = cam[0];
        rp.pitch = cam[1];
        rp.dist = cam[2];
    }
    if (have_light) {
        rp.light_az = light[0];
        rp.light_el = light[1];
    }
    if (have_look && !(look[2] >= 0.0f && look[2] <= 1.0f)) {
        st_fail(ST_ERR_ARG, "--look-at: H is a height of the volume, in 0..1");
        return st_cmd_error(cmd);
    }
    char eb[8];
    if (!path || !outp) {
        st_fail(ST_ERR_ARG, "needs a MAP and -o IMAGE.png");
        return st_cmd_error(cmd);
    }
    if (strcmp(st_path_ext(outp, eb), "png")) {
        st_fail(ST_ERR_ARG, "-o '%s': renders are written as PNG (name it .png)", outp);
        return st_cmd_error(cmd);
    }
    if ((rp.opts.linear || rp.opts.binary) && rp.opts.method != ST_METHOD_RELIEF) {
        st_fail(ST_ERR_ARG, "--linear and --binary apply to --method relief only");
        return st_cmd_error(cmd);
    }
    const char *stray = have_level && rp.view != ST_VIEW_INVERSIONS ? "--level applies to --view inversions"
                        : have_layer && rp.view != ST_VIEW_HEIGHT   ? "--layer applies to --view height"
                                                                    : NULL;
    if (stray) {
        st_fail(ST_ERR_ARG, "%s only", stray);
        return st_cmd_error(cmd);
    }
    if (st_afile_can_write(outp)) /* before the work, not after it */
        return st_cmd_error(cmd);
    st_map *m = NULL;
    if (st_cmd_load_map(cmd, path, &lo, &m, NULL))
        return st_cmd_error(cmd);
    if (have_look) /* the point orbited, from the volume's centre at 0.35 of its height */
        st_render_look_at(m, &rp, look);
    if (!have_camera && !have_look) { /* the whole map, centred in the picture */
        st_render_params def = st_render_default_for(m, rp.width, rp.height);
        rp.dist = def.dist;
        memcpy(rp.pan, def.pan, sizeof rp.pan);
    } else if (!have_camera) { /* every corner of the map in the picture */
        rp.dist = st_render_fit_dist(m, &rp, ST_RENDER_FRAME_MARGIN);
    }
    /* an eye inside the solid sees nothing but it: said, not refused */
    float eye[3], right[3], up[3], fwd[3];
    st_camera_basis(m, &rp, eye, right, up, fwd);
    float e[3] = {eye[0], eye[1], eye[2] / m->depth}, dn[3] = {0.0f, 0.0f, -1.0f};
    st_hit at_eye;
    if (e[0] >= 0 && e[1] >= 0 && e[0] < (float)m->w && e[1] < (float)m->h && e[2] >= 0 &&
        e[2] <= 1) {
        st_trace_pick(m, rp.opts.surface, e, dn, &at_eye);
        if (at_eye.hit && !at_eye.floor && at_eye.t == 0.0f)
            fprintf(stderr, "strata render: note: the eye, at (%.1f, %.1f, %.3f), is inside the "
                    "solid: every ray hits where it starts\n", e[0], e[1], e[2]);
    }
    st_gl_context ctx = {0};
    st_gpu *g = NULL;
    st_gpu_pyramid *p = NULL, *paper = NULL;
    unsigned char *px = st_malloc((size_t)rp.width * (size_t)rp.height * 4);
    int red = st_method_reduce(rp.opts.method);
    int rc = px ? ST_OK : st_fail(ST_ERR_NOMEM, "out of memory");
    if (!rc)
        rc = st_cmd_gpu_open(backend, &ctx, &g);
    /* the inversions view also needs the paper pyramid: it is built first,
     * while the map's texels are still here */
    if (!rc && rp.view == ST_VIEW_INVERSIONS) {
        int levels = st_pyramid_level_count(m->w, m->h);
        if (rp.inv_level >= levels)
            rc = st_fail(ST_ERR_ARG, "--level: the map has levels 0..%d", levels - 1);
        else if (red != ST_REDUCE_PAPER)
            rc = st_gpu_pyramid_create(
                g, m, &(st_gpu_pyramid_desc){.surface = rp.opts.surface, .reduce = ST_REDUCE_PAPER},
                &paper);
    }
    /* the render reads only the map's size and depth after this */
    if (!rc)
        rc = st_gpu_pyramid_create_releasing(
            g, m, &(st_gpu_pyramid_desc){.surface = rp.opts.surface,
                                         .reduce = red >= 0 ? (st_reduce)red : ST_REDUCE_GAP,
                                         .display = !full, .full = full, .share = paper,
                                         .share_current = true},
            &p);
    if (!rc && rp.view == ST_VIEW_INVERSIONS && red == ST_REDUCE_PAPER)
        paper = p;
    st_gpu_pyramid_info pi = {0};
    if (!rc)
        st_gpu_pyramid_get_info(p, &pi);
    double ms = 0.0, hits = 0.0, floor = 0.0; /* alpha 255 on solid, 128 on the floor */
    if (!rc) {
        st_progress_begin("rendering");
        rc = samples > 1 ? render_samples(g, m, p, paper, &rp, samples, px, &ms, &hits, &floor)
                         : st_gpu_render(g, m, p, paper, &rp, px, &ms);
        if (!rc && samples == 1)
            count_hits(px, (size_t)rp.width * rp.height, &hits, &floor);
        st_progress_end(!rc);
    }
    if (!rc)
        rc = st_png_write_rgba8(outp, rp.width, rp.height, px, false);
    if (!rc) {
        double all = (double)rp.width * rp.height;
        printf("wrote %s: %dx%d, method %s, %s surface, %.1f%% of pixels on solid, %.1f%% on the "
               "floor, %d-channel search, %d sample%s a pixel, %.2f ms on %s\n",
               outp, rp.width, rp.height, st_method_name(rp.opts.method),
               st_surface_name(rp.opts.surface), 100.0 * hits / all, 100.0 * floor / all,
               pi.channels, samples, samples == 1 ? "" : "s", ms, st_gpu_get_info(g)->renderer);
    }
    if (!rc && (cost || rp.view == ST_VIEW_ITERATIONS)) {
        st_render_cost c;
        rc = st_gpu_render_cost(g, m, p, paper, &rp, &c, NULL);
        if (!rc) {
            double n = (double)c.pixels;
            printf("iterations per pixel: %.2f (camera rays %.2f, shadow rays %.2f), most %d; "
                   "per camera ray in the volume %.2f, most %d; texels fetched per pixel %.2f; "
                   "capped %zu\n",
                   (c.camera_iters + c.shadow_iters) / n, c.camera_iters / n, c.shadow_iters / n,
                   c.pixel_max, c.entered ? c.camera_iters / (double)c.entered : 0.0,
                   c.camera_max, c.fetches / n, c.capped);
        }
    }
    if (paper != p)
        st_gpu_pyramid_destroy(&paper);
    st_gpu_pyramid_destroy(&p);
    st_cmd_gpu_close(&ctx, &g);
    st_map_destroy(&m);
    free(px);
    return rc ? st_cmd_error(cmd) : 0;
}
