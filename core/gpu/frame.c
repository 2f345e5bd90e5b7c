/* frame.c: a view whose cost follows what changed.
 *
 * The frame keeps the image of the view at full resolution and at a half,
 * a quarter and an eighth of it. A new view (the camera, the light, the
 * method, the view mode, the size: anything but the brush cursor) is drawn
 * at once at the finest of the reduced resolutions that the last ones say
 * fits the motion budget, and shown; later updates then draw the full
 * resolution band by band, as the time budget allows, and until it is
 * complete the finished bands are shown over the reduced image. A change of
 * the map is drawn again only over the pixels it can reach: the projection
 * of the changed columns (grown by the texels whose surface or normal reads
 * them) and of their shadow volume toward the light; the search is exact, so
 * no other pixel can change. A moved cursor redraws its old and new rings.
 * Nothing changed, once the full resolution is done: the still view
 * gathers samples, one an update, each ray moved within its pixel (the
 * Halton points, as render --samples moves them), up to ST_FRAME_SAMPLES,
 * and shows their mean in linear light; any change starts again from the
 * one exact sample at the pixels' centres. Then nothing is drawn.
 *
 * Nothing here waits for the GPU: what a pixel costs is measured by timer
 * queries read a frame or more later (laps), and the budget of an update is
 * spent by that estimate; the cost of a view (its iterations) comes back
 * through a pixel buffer, read once a fence says it is there. */
#include <glad/gl.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "alloc.h"
#include "gpu/gpu_internal.h"
#include "gpu/shader.h"
#include "progress.h"
#include "result.h"

#define FRAME_LEVELS 4   /* full, half, quarter, eighth */
#define BAND 32          /* full-resolution rows drawn at a time while refining */
#define MOTION_MS 10.0   /* what a new view may take on the GPU, drawn at once */
#define GUESS_NS 200.0   /* a pixel's cost before any is measured (llvmpipe's, about) */
#define ACCUM_FRAG "accum.frag"

struct st_frame {
    st_gpu *gpu;
    st_render_params rp; /* the view the images show */
    bool have_view;
    st_gpu_target *img[FRAME_LEVELS];
    int w[FRAME_LEVELS], h[FRAME_LEVELS];
    int shown;       /* the complete level shown (0 once refined), or -1 */
    int next_row;    /* full-resolution rows done while refining (refined: h[0]) */
    double ns_per_px; /* what a pixel costs to draw, lately (0: not known yet) */
    st_rect pending; /* texels changed since the last update (empty: none) */
    st_gpu_laps laps; /* the GPU time of the updates' draws, weighed by their pixels */
    /* the still view's samples: their sum in linear light (two float
     * targets, each update adding one sample to the other's sum), the
     * sample being drawn, and their mean shown; `samples` of them so far
     * (0: none gathered, img[0] is shown) */
    int samples, max_samples, sum_at, sample_row; /* rows of the sample being drawn done */
    st_gpu_target *sum[2], *one, *mean;
    unsigned prog_accum;
    /* the cost view being read back (st_frame_cost_begin) */
    st_gpu_target *cost;
    unsigned cost_pbo;
    GLsync cost_fence;
    size_t cost_pixels;
};

int st_frame_create(st_gpu *g, st_frame **out)
{
    st_frame *f = st_calloc(1, sizeof *f);
    if (!f)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    f->gpu = g;
    f->shown = -1;
    f->max_samples = ST_FRAME_SAMPLES;
    *out = f;
    return ST_OK;
}

void st_frame_destroy(st_frame **fp)
{
    if (!fp || !*fp)
        return;
    st_frame *f = *fp;
    for (int l = 0; l < FRAME_LEVELS; l++)
        st_gpu_target_destroy(&f->img[l]);
    for (int i = 0; i < 2; i++)
        st_gpu_target_destroy(&f->sum[i]);
    st_gpu_target_destroy(&f->one);
    st_gpu_target_destroy(&f->mean);
    if (f->prog_accum)
        glDeleteProgram(f->prog_accum);
    st_gpu_laps_free(&f->laps);
    st_gpu_target_destroy(&f->cost);
    if (f->cost_fence)
        glDeleteSync(f->cost_fence);
    if (f->cost_pbo)
        glDeleteBuffers(1, &f->cost_pbo);
    free(f);
    *fp = NULL;
}

void st_frame_invalidate(st_frame *f) { f->have_view = false; }

void st_frame_map_changed(st_frame *f, st_rect texels)
{
    f->pending = st_rect_union(f->pending, texels);
}

/* Everything that decides the image but the cursor. */
static bool same_view(const st_render_params *a, const st_render_params *b)
{
    return a->width == b->width && a->height == b->height && a->yaw == b->yaw &&
           a->pitch == b->pitch && a->dist == b->dist && a->light_az == b->light_az &&
           a->light_el == b->light_el && a->view == b->view && a->inv_level == b->inv_level &&
           a->shadows == b->shadows && a->opts.method == b->opts.method &&
           a->opts.surface == b->opts.surface && a->opts.linear == b->opts.linear &&
           a->opts.binary == b->opts.binary && a->opts.max_iter == b->opts.max_iter &&
           !memcmp(a->pan, b->pan, sizeof a->pan) && a->layer == b->layer;
}

static bool same_cursor(const st_render_params *a, const st_render_params *b)
{
    return !memcmp(a->cursor, b->cursor, sizeof a->cursor) &&
           !memcmp(a->cursor_rgb, b->cursor_rgb, sizeof a->cursor_rgb);
}

/* The texels a cursor's ring can colour. */
static st_rect cursor_texels(const st_render_params *rp)
{
    if (rp->cursor[3] <= 0.0f)
        return (st_rect){0, 0, 0, 0};
    float r = rp->cursor[3] + fmaxf(1.0f, rp->cursor[3] * 0.05f) + 1.0f;
    return (st_rect){(int)floorf(rp->cursor[0] - r), (int)floorf(rp->cursor[1] - r),
                     (int)ceilf(rp->cursor[0] + r), (int)ceilf(rp->cursor[1] + r)};
}

static int make_targets(st_frame *f, int w, int h)
{
    for (int l = 0; l < FRAME_LEVELS; l++) {
        int lw = (w + (1 << l) - 1) >> l, lh = (h + (1 << l) - 1) >> l;
        if (f->img[l] && f->w[l] == lw && f->h[l] == lh)
            continue;
        st_gpu_target_destroy(&f->img[l]);
        int rc = st_gpu_target_create(f->gpu, &(st_gpu_target_desc){.width = lw, .height = lh},
                                      &f->img[l]);
        if (rc)
            return rc;
        f->w[l] = lw;
        f->h[l] = lh;
    }
    return ST_OK;
}

/* Draws `region` (pixels of level l) of the view at level l, inside the
 * update's one save of the caller's state; returns the pixels drawn in *px. */
static int draw_level(st_frame *f, const st_map *m, st_gpu_pyramid *p, st_gpu_pyramid *paper,
                      const st_render_params *rp, int l, st_rect region, double *px)
{
    st_render_params r = *rp;
    r.width = f->w[l];
    r.height = f->h[l];
    r.region = region;
    st_rect all = {0, 0, r.width, r.height};
    st_rect drawn = st_rect_empty(region) ? all : st_rect_clip(region, r.width, r.height);
    if (!f->laps.running) /* the update's first draw: its lap begins */
        st_gpu_lap_begin(f->gpu, &f->laps);
    *px += (double)(drawn.x1 - drawn.x0) * (double)(drawn.y1 - drawn.y0);
    return st_gpu_render_draw_unsaved(f->gpu, m, p, paper, &r, f->img[l], 0, 0, NULL);
}

/* Takes in what earlier updates' draws cost, as far as the GPU has it. */
static void take_laps(st_frame *f)
{
    double ms, px;
    while (st_gpu_lap_done(&f->laps, &ms, &px))
        if (px > 0.0) {
            double ns = ms * 1e6 / px;
            f->ns_per_px = f->ns_per_px > 0.0 ? 0.5 * f->ns_per_px + 0.5 * ns : ns;
        }
}

/* A pixel rect of the full view at level l, rounded outward. */
static st_rect at_level(st_rect r, int l)
{
    int s = 1 << l;
    return (st_rect){r.x0 / s, r.y0 / s, (r.x1 + s - 1) / s, (r.y1 + s - 1) / s};
}

/* The level a new view is drawn at: the finest reduced one whose cost, at
 * the lately measured cost per pixel, fits the motion budget. */
static int motion_level(const st_frame *f)
{
    if (f->ns_per_px <= 0.0)
        return 2;
    for (int l = 1; l < FRAME_LEVELS - 1; l++)
        if ((double)f->w[l] * f->h[l] * f->ns_per_px * 1e-6 <= MOTION_MS)
            return l;
    return FRAME_LEVELS - 1;
}

/* What the pixels drawn so far in this update cost, in ms: by the estimate,
 * or, on a driver without timer queries, by the wall clock once the GPU has
 * finished them (the one wait left, where nothing else can measure). */
static double spent_ms(st_frame *f, double px, double t0)
{
    if (st_gpu_get_info(f->gpu)->timer_queries)
        return (f->ns_per_px > 0.0 ? f->ns_per_px : GUESS_NS) * px * 1e-6;
    st_gpu_finish(f->gpu);
    double ms = 1e3 * st_seconds() - t0;
    if (px > 0.0)
        f->ns_per_px = ms * 1e6 / px;
    return ms;
}

/* One pass of accum.frag over the full view into `dst`: mode 0 adds
 * `src` to the sum in `acc` (none: the first), mode 1 writes the mean of
 * n samples of the sum `src`. */
static int accum_pass(st_frame *f, int mode, st_gpu_target *src, st_gpu_target *acc,
                      st_gpu_target *dst, int n)
{
    st_gpu *g = f->gpu;
    if (!f->prog_accum) {
        int rc = st_shader_program("rect.vert", ACCUM_FRAG, NULL, &f->prog_accum);
        if (rc)
            return rc;
    }
    glUseProgram(f->prog_accum);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, src->tex[0]);
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_2D, acc ? acc->tex[0] : src->tex[0]);
    glActiveTexture(GL_TEXTURE0);
    glUniform1i(st_gpu_uniform(g, f->prog_accum, "u_src"), 0);
    glUniform1i(st_gpu_uniform(g, f->prog_accum, "u_acc"), 1);
    glUniform1i(st_gpu_uniform(g, f->prog_accum, "u_mode"), mode);
    glUniform1i(st_gpu_uniform(g, f->prog_accum, "u_first"), acc == NULL);
    glUniform1f(st_gpu_uniform(g, f->prog_accum, "u_n"), (float)n);
    glUniform2f(st_gpu_uniform(g, f->prog_accum, "u_size"), (float)dst->w, (float)dst->h);
    glBindFramebuffer(GL_FRAMEBUFFER, dst->fbo[0]);
    glViewport(0, 0, dst->w, dst->h);
    return st_gpu_draw_region(g, (st_rect){0, 0, dst->w, dst->h}, NULL);
}

/* The still view's samples, while the budget lasts: sample k (from 1),
 * each ray moved within its pixel by the Halton (2, 3) point k, drawn band
 * by band, then added to the sum (which sample 0, the exact image at the
 * pixels' centres, starts) and the mean made. True in *shown when a
 * sample was finished, and the image shown changed. */
static int gather_samples(st_frame *f, const st_map *m, st_gpu_pyramid *p, st_gpu_pyramid *paper,
                          const st_render_params *rp, double budget_ms, double t0, double *px,
                          bool *shown)
{
    int w = f->w[0], h = f->h[0], rc = ST_OK;
    st_gpu_target **t[4] = {&f->sum[0], &f->sum[1], &f->one, &f->mean};
    for (int i = 0; i < 4 && !rc; i++)
        if (!*t[i] || (*t[i])->w != w || (*t[i])->h != h) {
            st_gpu_target_destroy(t[i]);
            st_gpu_target_desc d = {
                .width = w, .height = h, .format = i < 2 ? ST_GPU_RGBA32F : ST_GPU_RGBA8};
            rc = st_gpu_target_create(f->gpu, &d, t[i]);
        }
    if (!rc && f->samples == 0) { /* the exact image starts the sum */
        rc = accum_pass(f, 0, f->img[0], NULL, f->sum[0], 0);
        f->sum_at = 0;
        f->samples = 1;
        f->sample_row = 0;
    }
    st_render_params r = *rp;
    r.jitter[0] = st_halton(f->samples, 2) - 0.5f;
    r.jitter[1] = st_halton(f->samples, 3) - 0.5f;
    bool drew = false;
    while (!rc && f->sample_row < h) {
        if (drew && spent_ms(f, *px, t0) >= budget_ms)
            return ST_OK;
        r.region = (st_rect){0, f->sample_row, w, f->sample_row + BAND};
        if (!f->laps.running)
            st_gpu_lap_begin(f->gpu, &f->laps);
        *px += (double)w * BAND;
        rc = st_gpu_render_draw_unsaved(f->gpu, m, p, paper, &r, f->one, 0, 0, NULL);
        f->sample_row += BAND;
        drew = true;
    }
    if (!rc)
        rc = accum_pass(f, 0, f->one, f->sum[f->sum_at], f->sum[1 - f->sum_at], 0);
    if (!rc) {
        f->sum_at = 1 - f->sum_at;
        f->samples++;
        f->sample_row = 0;
        rc = accum_pass(f, 1, f->sum[f->sum_at], NULL, f->mean, f->samples);
        *shown = true;
    }
    if (rc)
        f->samples = 0;
    return rc;
}

static int frame_update(st_frame *f, const st_map *m, st_gpu_pyramid *p, st_gpu_pyramid *paper,
                        const st_render_params *rp, double budget_ms, st_frame_info *info)
{
    double t0 = 1e3 * st_seconds(), px = 0.0;
    take_laps(f);
    bool local = rp->view == ST_VIEW_SHADED || rp->view == ST_VIEW_LAYERS ||
                 rp->view == ST_VIEW_HEIGHT;
    bool new_view = !f->have_view || !same_view(rp, &f->rp) ||
                    (!local && !st_rect_empty(f->pending));
    bool refining = f->have_view && f->next_row < f->h[0];
    int rc = ST_OK;
    if (new_view) {
        /* at once, at a reduced resolution; then refined */
        int l = motion_level(f);
        rc = draw_level(f, m, p, paper, rp, l, (st_rect){0, 0, 0, 0}, &px);
        f->rp = *rp;
        f->have_view = !rc;
        f->shown = rc ? -1 : l;
        f->next_row = 0;
        f->pending = (st_rect){0, 0, 0, 0};
        info->drawn = true;
        info->pixels = (st_rect){0, 0, f->w[l], f->h[l]};
        refining = true;
    } else {
        /* what the map and the cursor changed: on the level shown, and while
         * refining on the full resolution too */
        st_rect reach = st_frame_reach(m, rp, f->pending, rp->shadows);
        if (!same_cursor(rp, &f->rp)) {
            reach = st_rect_union(reach, st_frame_reach(m, rp, cursor_texels(&f->rp), false));
            reach = st_rect_union(reach, st_frame_reach(m, rp, cursor_texels(rp), false));
        }
        f->rp = *rp;
        if (!st_rect_empty(reach)) {
            st_rect r = at_level(reach, f->shown);
            rc = draw_level(f, m, p, paper, rp, f->shown, r, &px);
            /* at full resolution only the bands already drawn: the rest is
             * drawn, as it now is, when refining reaches it */
            st_rect done = st_rect_clip(reach, f->w[0], f->next_row);
            if (!rc && refining && !st_rect_empty(done))
                rc = draw_level(f, m, p, paper, rp, 0, done, &px);
            info->drawn = true;
            info->pixels = r;
        }
        f->pending = (st_rect){0, 0, 0, 0};
    }
    /* refine the full resolution while the budget lasts, by what the pixels
     * cost lately; not in the update of a new view (a moving camera draws
     * only the reduced view, and refines once it stops) */
    while (!rc && refining) {
        if (info->drawn && (new_view || spent_ms(f, px, t0) >= budget_ms))
            break;
        st_rect band = {0, f->next_row, f->w[0], f->next_row + BAND};
        rc = draw_level(f, m, p, paper, rp, 0, band, &px);
        info->drawn = true;
        f->next_row += BAND;
        if (f->next_row >= f->h[0]) {
            f->next_row = f->h[0];
            f->shown = 0;
            refining = false;
        }
    }
    /* anything drawn above changed the image: its samples start again; a
     * still, finished view gathers its next one */
    if (info->drawn)
        f->samples = 0;
    else if (!rc && f->shown == 0 && f->max_samples > 1 && f->samples < f->max_samples)
        rc = gather_samples(f, m, p, paper, rp, budget_ms, t0, &px, &info->drawn);
    st_gpu_lap_end(&f->laps, px); /* where one began */
    info->level = f->shown;
    info->complete = f->shown == 0;
    info->samples = f->shown == 0 ? (f->samples > 1 ? f->samples : 1) : 0;
    info->settled = info->complete && info->samples >= (f->max_samples > 1 ? f->max_samples : 1);
    return rc;
}

int st_frame_update(st_frame *f, const st_map *m, st_gpu_pyramid *p, st_gpu_pyramid *paper,
                    const st_render_params *rp, double budget_ms, st_frame_info *info)
{
    memset(info, 0, sizeof *info);
    if (rp->width < 1 || rp->height < 1)
        return st_fail(ST_ERR_ARG, "a frame of %dx%d pixels", rp->width, rp->height);
    int rc = make_targets(f, rp->width, rp->height);
    if (rc)
        return rc;
    st_gpu_binds b;
    st_gpu_binds_save(f->gpu, &b); /* once for all the update's draws */
    rc = frame_update(f, m, p, paper, rp, budget_ms, info);
    st_gpu_binds_restore(f->gpu, &b);
    return rc;
}

void st_frame_set_samples(st_frame *f, int n)
{
    f->max_samples = n < 1 ? 1 : n > ST_FRAME_SAMPLES ? ST_FRAME_SAMPLES : n;
    if (f->samples > f->max_samples)
        f->samples = 0;
}

void st_frame_present(st_frame *f, int x, int y)
{
    if (f->shown < 0)
        return;
    if (f->shown == 0 && f->samples > 1) { /* the still view's mean */
        st_gpu_target_blit(f->mean, x, y, f->rp.width, f->rp.height);
        return;
    }
    st_gpu_target_blit(f->img[f->shown], x, y, f->rp.width, f->rp.height);
    if (f->shown > 0 && f->next_row > 0) /* the full-resolution bands done so far */
        st_gpu_target_blit_part(f->img[0], (st_rect){0, 0, f->w[0], f->next_row}, x, y);
}

int st_frame_read(st_frame *f, unsigned char *rgba)
{
    if (f->shown != 0)
        return st_fail(ST_ERR_ARG, "the frame is not at full resolution yet");
    return st_gpu_target_read(f->samples > 1 ? f->mean : f->img[0], 0, rgba);
}

/* Draws the cost view of `rp` at w x h pixels into f->cost (made to fit),
 * inside a saved state. */
static int draw_cost(st_frame *f, const st_map *m, st_gpu_pyramid *p, st_gpu_pyramid *paper,
                     const st_render_params *rp, int w, int h, st_render_params *r)
{
    *r = *rp;
    r->width = w;
    r->height = h;
    r->view = ST_VIEW_COST;
    r->region = (st_rect){0, 0, 0, 0};
    memset(r->cursor, 0, sizeof r->cursor);
    if (!f->cost || f->cost->w != w || f->cost->h != h) {
        st_gpu_target_destroy(&f->cost);
        int rc = st_gpu_target_create(
            f->gpu, &(st_gpu_target_desc){.width = w, .height = h, .format = ST_GPU_RGBA32F},
            &f->cost);
        if (rc)
            return rc;
    }
    return st_gpu_render_draw_unsaved(f->gpu, m, p, paper, r, f->cost, 0, 0, NULL);
}

int st_frame_prepare(st_frame *f, const st_map *m, st_gpu_pyramid *p, st_gpu_pyramid *paper,
                     const st_render_params *rp)
{
    st_render_params r;
    st_gpu_binds b;
    st_gpu_binds_save(f->gpu, &b);
    int rc = draw_cost(f, m, p, paper, rp, 1, 1, &r);
    st_gpu_binds_restore(f->gpu, &b);
    return rc;
}

int st_frame_cost_begin(st_frame *f, const st_map *m, st_gpu_pyramid *p, st_gpu_pyramid *paper,
                        const st_render_params *rp)
{
    if (f->cost_fence) { /* the one before is of no use now */
        glDeleteSync(f->cost_fence);
        f->cost_fence = NULL;
    }
    int side = rp->width > rp->height ? rp->width : rp->height;
    int s = (side + ST_FRAME_COST_SIDE - 1) / ST_FRAME_COST_SIDE;
    st_render_params r;
    st_gpu_binds b;
    st_gpu_binds_save(f->gpu, &b);
    int rc = draw_cost(f, m, p, paper, rp, (rp->width + s - 1) / s, (rp->height + s - 1) / s, &r);
    if (!rc) {
        f->cost_pixels = (size_t)r.width * (size_t)r.height;
        GLsizeiptr bytes = (GLsizeiptr)(f->cost_pixels * 4 * sizeof(float));
        if (!f->cost_pbo)
            glGenBuffers(1, &f->cost_pbo);
        glBindBuffer(GL_PIXEL_PACK_BUFFER, f->cost_pbo);
        glBufferData(GL_PIXEL_PACK_BUFFER, bytes, NULL, GL_STREAM_READ);
        glBindFramebuffer(GL_READ_FRAMEBUFFER, f->cost->fbo[0]);
        glReadBuffer(GL_COLOR_ATTACHMENT0);
        glPixelStorei(GL_PACK_ALIGNMENT, 4);
        glReadPixels(0, 0, r.width, r.height, GL_RGBA, GL_FLOAT, NULL); /* into the buffer */
        glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
        f->cost_fence = glFenceSync(GL_SYNC_GPU_COMMANDS_COMPLETE, 0);
        glFlush(); /* on its way, without waiting */
        if (!f->cost_fence)
            rc = st_fail(ST_ERR_UNSUPPORTED, "the GPU made no fence for the cost's read-back");
    }
    st_gpu_binds_restore(f->gpu, &b);
    return rc;
}

bool st_frame_cost_running(const st_frame *f) { return f->cost_fence != NULL; }

bool st_frame_cost_poll(st_frame *f, st_render_cost *out)
{
    if (!f->cost_fence)
        return false;
    GLenum r = glClientWaitSync(f->cost_fence, 0, 0); /* asks, never waits */
    if (r == GL_TIMEOUT_EXPIRED)
        return false;
    glDeleteSync(f->cost_fence);
    f->cost_fence = NULL;
    if (r == GL_WAIT_FAILED)
        return false;
    glBindBuffer(GL_PIXEL_PACK_BUFFER, f->cost_pbo);
    const float *px = glMapBufferRange(GL_PIXEL_PACK_BUFFER, 0,
                                       (GLsizeiptr)(f->cost_pixels * 4 * sizeof(float)),
                                       GL_MAP_READ_BIT);
    memset(out, 0, sizeof *out);
    if (px) {
        st_render_cost_add(out, px, f->cost_pixels);
        glUnmapBuffer(GL_PIXEL_PACK_BUFFER);
    }
    glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
    return px != NULL;
}
