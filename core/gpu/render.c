#define _POSIX_C_SOURCE 200809L
#include <glad/gl.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "gpu/gpu_internal.h"
#include "gpu/shader.h"
#include "alloc.h"
#include "result.h"

static void uniform_v3(st_gpu *g, GLuint prog, const char *name, const float v[3])
{
    glUniform3f(st_gpu_uniform(g, prog, name), v[0], v[1], v[2]);
}

static int check_params(st_gpu *g, st_gpu_pyramid *p, st_gpu_pyramid *paper,
                        const st_render_params *rp)
{
    if (rp->opts.method == ST_METHOD_EXACT)
        return st_fail(ST_ERR_ARG, "render: the exact walk runs on the CPU only");
    int need = st_method_reduce(rp->opts.method);
    if (need >= 0 && need != (int)p->desc.reduce)
        return st_fail(ST_ERR_ARG, "method %s needs the %s pyramid", st_method_name(rp->opts.method),
                       st_reduce_name((st_reduce)need));
    if (rp->opts.surface != p->desc.surface)
        return st_fail(ST_ERR_ARG, "a %s render needs the %s model's pyramid",
                       st_surface_name(rp->opts.surface), st_surface_name(rp->opts.surface));
    if (rp->view == ST_VIEW_INVERSIONS && (!paper || rp->inv_level < 0 ||
                                           rp->inv_level >= paper->levels))
        return st_fail(ST_ERR_ARG, "the inversions view needs a paper pyramid level in 0..%d",
                       paper ? paper->levels - 1 : 0);
    if (rp->width > g->info.max_texture_size || rp->height > g->info.max_texture_size)
        return st_fail(ST_ERR_LIMIT, "%s %dx%d image is over this GPU's texture size", st_a(rp->width), rp->width,
                       rp->height);
    return ST_OK;
}

static int render_draw(st_gpu *g, const st_map *m, st_gpu_pyramid *p, st_gpu_pyramid *paper,
                       const st_render_params *rp, st_gpu_target *target, int vx, int vy,
                       double *gpu_ms)
{
    GLuint prog;
    if (rp->view == ST_VIEW_INVERSIONS && !paper->lv[rp->inv_level])
        return st_fail(ST_ERR_NOMEM, "the GPU paper pyramid's textures are missing: making them "
                       "again failed (out of memory)");
    int rc = st_gpu_search_program(g, p, ST_FRAG_RENDER,
                                   g->prog_render, &prog);
    if (rc)
        return rc;
    if (target)
        glBindFramebuffer(GL_FRAMEBUFFER, target->fbo[0]);
    glUseProgram(prog);
    /* the pyramid on units 0..ST_LEVELS-1 (and the leaf's map on ST_LEVELS),
     * then the inversion level; the column model's normals are computed
     * where rays hit (normals.glsl), the smooth model's from its patches */
    st_gpu_bind_pyramid(p, prog);
    /* the view reads the level in one texture; a level in pages can only be
     * level 0, whose texels (or footprint bounds) are canonical and never
     * invert, so nothing is read for it (u_inv_shift -1) */
    bool inv = rp->view == ST_VIEW_INVERSIONS && paper->lv[rp->inv_level]->pages == 1;
    if (inv) {
        glActiveTexture(GL_TEXTURE0 + ST_LEVELS + 3);
        glBindTexture(GL_TEXTURE_2D, paper->lv[rp->inv_level]->tex[0]);
    }
    glUniform1i(st_gpu_uniform(g, prog, "u_inv"), ST_LEVELS + 3);
    glUniform1i(st_gpu_uniform(g, prog, "u_inv_shift"), inv ? rp->inv_level : -1);
    st_gpu_set_search_uniforms(g, prog, &rp->opts);
    /* the rectangle drawn covers the viewport; the fragment shader measures
     * its pixels from the viewport's corner */
    glUniform2f(st_gpu_uniform(g, prog, "u_size"), (float)rp->width, (float)rp->height);
    glUniform2f(st_gpu_uniform(g, prog, "u_res"), (float)rp->width, (float)rp->height);
    /* a sample off the pixel's centre: the image moved under the pixels */
    glUniform2f(st_gpu_uniform(g, prog, "u_origin"), (float)vx - rp->jitter[0],
                (float)vy - rp->jitter[1]);
    float cam[3], right[3], up[3], fwd[3];
    st_camera_basis(m, rp, cam, right, up, fwd);
    const float deg = 3.14159265f / 180.0f;
    float light[3] = {cosf(rp->light_el * deg) * cosf(rp->light_az * deg),
                      cosf(rp->light_el * deg) * sinf(rp->light_az * deg), sinf(rp->light_el * deg)};
    uniform_v3(g, prog, "u_cam", cam);
    uniform_v3(g, prog, "u_right", right);
    uniform_v3(g, prog, "u_up", up);
    uniform_v3(g, prog, "u_fwd", fwd);
    uniform_v3(g, prog, "u_light", light);
    glUniform4f(st_gpu_uniform(g, prog, "u_cursor"), rp->cursor[0], rp->cursor[1], rp->cursor[2],
                rp->cursor[3]);
    bool black = rp->cursor_rgb[0] + rp->cursor_rgb[1] + rp->cursor_rgb[2] == 0.0f;
    glUniform3f(st_gpu_uniform(g, prog, "u_cursor_rgb"), black ? 1.0f : rp->cursor_rgb[0],
                black ? 0.9f : rp->cursor_rgb[1], black ? 0.2f : rp->cursor_rgb[2]);
    glUniform1i(st_gpu_uniform(g, prog, "u_layer"), rp->layer < 0 || rp->layer > 3 ? 0 : rp->layer);
    glUniform1f(st_gpu_uniform(g, prog, "u_tan"), tanf(ST_CAMERA_HALF_FOV_DEG * deg));
    glUniform1f(st_gpu_uniform(g, prog, "u_depth"), m->depth);
    glUniform1i(st_gpu_uniform(g, prog, "u_view"), (int)rp->view);
    glUniform1i(st_gpu_uniform(g, prog, "u_shadows"), rp->shadows);
    glUniform1f(st_gpu_uniform(g, prog, "u_iter_scale"), 8.0f * (float)p->levels);
    glViewport(vx, vy, rp->width, rp->height);
    st_rect all = {0, 0, rp->width, rp->height};
    rc = st_gpu_draw_region(g, st_rect_empty(rp->region) ? all
                                                         : st_rect_clip(rp->region, rp->width, rp->height),
                            gpu_ms);
    return rc;
}

int st_gpu_render_draw_unsaved(st_gpu *g, const st_map *m, st_gpu_pyramid *p,
                               st_gpu_pyramid *paper, const st_render_params *rp,
                               st_gpu_target *target, int vx, int vy, double *gpu_ms)
{
    int rc = check_params(g, p, paper, rp);
    return rc ? rc : render_draw(g, m, p, paper, rp, target, vx, vy, gpu_ms);
}

int st_gpu_render_draw(st_gpu *g, const st_map *m, st_gpu_pyramid *p, st_gpu_pyramid *paper,
                       const st_render_params *rp, st_gpu_target *target, int vx, int vy,
                       double *gpu_ms)
{
    st_gpu_binds b;
    st_gpu_binds_save(g, &b);
    int rc = st_gpu_render_draw_unsaved(g, m, p, paper, rp, target, vx, vy, gpu_ms);
    st_gpu_binds_restore(g, &b);
    return rc;
}

void st_render_cost_add(st_render_cost *c, const float *px, size_t n)
{
    for (size_t i = 0; i < n; i++, px += 4) {
        int cam = (int)px[0], shadow = (int)px[1], what = (int)px[3];
        c->pixels++;
        c->entered += cam > 0;
        c->solid += (what & 3) == 1;
        c->floor += (what & 3) == 2;
        c->capped += (what & 4) != 0;
        c->shadowed += shadow > 0;
        c->camera_iters += cam;
        c->shadow_iters += shadow;
        c->fetches += px[2];
        if (cam > c->camera_max)
            c->camera_max = cam;
        if (cam + shadow > c->pixel_max)
            c->pixel_max = cam + shadow;
    }
}

int st_gpu_render_cost(st_gpu *g, const st_map *m, st_gpu_pyramid *p, st_gpu_pyramid *paper,
                       const st_render_params *rp, st_render_cost *out, double *gpu_ms)
{
    memset(out, 0, sizeof *out);
    st_render_params r = *rp;
    r.view = ST_VIEW_COST;
    int rc = check_params(g, p, paper, &r);
    if (rc)
        return rc;
    size_t n = (size_t)r.width * (size_t)r.height;
    float *px = st_malloc(n * 4 * sizeof *px);
    if (!px)
        return st_fail(ST_ERR_NOMEM, "out of memory for the cost of %zu pixels", n);
    st_gpu_target *t = NULL;
    st_gpu_target_desc d = {.width = r.width, .height = r.height, .format = ST_GPU_RGBA32F};
    rc = st_gpu_target_create(g, &d, &t);
    if (!rc)
        rc = st_gpu_render_draw(g, m, p, paper, &r, t, 0, 0, gpu_ms);
    if (!rc)
        rc = st_gpu_target_read(t, 0, px);
    if (!rc)
        st_render_cost_add(out, px, n);
    st_gpu_target_destroy(&t);
    free(px);
    return rc;
}

int st_gpu_render(st_gpu *g, const st_map *m, st_gpu_pyramid *p, st_gpu_pyramid *paper,
                  const st_render_params *rp, unsigned char *rgba, double *gpu_ms)
{
    int rc = check_params(g, p, paper, rp);
    if (rc)
        return rc;
    unsigned char *flip = st_malloc((size_t)rp->width * 4);
    if (!flip)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    st_gpu_target *t = NULL;
    st_gpu_target_desc d = {.width = rp->width, .height = rp->height};
    rc = st_gpu_target_create(g, &d, &t);
    if (!rc)
        rc = st_gpu_render_draw(g, m, p, paper, rp, t, 0, 0, gpu_ms);
    if (!rc)
        rc = st_gpu_target_read(t, 0, rgba);
    if (!rc) {
        /* GL's first row is the bottom of the image */
        size_t row = (size_t)rp->width * 4;
        for (int y = 0; y < rp->height / 2; y++) {
            unsigned char *a = rgba + (size_t)y * row, *b = rgba + (size_t)(rp->height - 1 - y) * row;
            memcpy(flip, a, row);
            memcpy(a, b, row);
            memcpy(b, flip, row);
        }
    }
    st_gpu_target_destroy(&t);
    free(flip);
    return rc;
}
