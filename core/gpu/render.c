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

static void normalize3(float v[3])
{
    float l = sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    for (int i = 0; i < 3; i++)
        v[i] /= l;
}

static void cross3(const float a[3], const float b[3], float out[3])
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

st_render_params st_render_default(int width, int height)
{
    return (st_render_params){.width = width, .height = height, .yaw = 35.0f, .pitch = 35.0f,
                              .dist = 1.4f, .light_az = 160.0f, .light_el = 35.0f,
                              .shadows = true, .inv_level = 1,
                              .opts = {.method = ST_METHOD_MAXMIN,
                                       .linear = ST_RELIEF_DEFAULT_LINEAR,
                                       .binary = ST_RELIEF_DEFAULT_BINARY}};
}

void st_render_look_at(const st_map *m, st_render_params *rp, const float at[3])
{
    rp->pan[0] = at[0] - 0.5f * (float)m->w;
    rp->pan[1] = at[1] - 0.5f * (float)m->h;
    rp->pan[2] = (at[2] - 0.35f) * m->depth;
}

void st_camera_basis(const st_map *m, const st_render_params *rp, float cam[3], float right[3],
                     float up[3], float fwd[3])
{
    const float deg = 3.14159265f / 180.0f, D = m->depth;
    float size = (float)(m->w > m->h ? m->w : m->h);
    float c[3] = {0.5f * m->w + rp->pan[0], 0.5f * m->h + rp->pan[1], 0.35f * D + rp->pan[2]};
    float yaw = rp->yaw * deg, pitch = rp->pitch * deg, dist = rp->dist * size;
    cam[0] = c[0] + dist * cosf(pitch) * cosf(yaw);
    cam[1] = c[1] + dist * cosf(pitch) * sinf(yaw);
    cam[2] = c[2] + dist * sinf(pitch);
    float zup[3] = {0, 0, 1};
    for (int i = 0; i < 3; i++)
        fwd[i] = c[i] - cam[i];
    normalize3(fwd);
    /* The map's frame is left-handed: x along a row, y down the rows (as an
     * image shows them), z up. Right = z x fwd keeps a view from above the
     * way the image reads (not mirrored). */
    cross3(zup, fwd, right);
    if (fabsf(right[0]) + fabsf(right[1]) + fabsf(right[2]) < 1e-6f)
        right[0] = 1.0f; /* straight down */
    normalize3(right);
    cross3(fwd, right, up);
}

void st_camera_ray(const st_map *m, const st_render_params *rp, float px, float py, float ro[3],
                   float rd[3])
{
    float right[3], up[3], fwd[3];
    st_camera_basis(m, rp, ro, right, up, fwd);
    float u = px / (float)rp->width * 2.0f - 1.0f, v = 1.0f - py / (float)rp->height * 2.0f;
    float t = tanf(ST_CAMERA_HALF_FOV_DEG * 3.14159265f / 180.0f);
    float aspect = (float)rp->width / (float)rp->height;
    for (int i = 0; i < 3; i++)
        rd[i] = fwd[i] + u * t * aspect * right[i] + v * t * up[i];
    normalize3(rd);
}

bool st_camera_entry(const st_map *m, const st_render_params *rp, float px, float py,
                     float org[3], float dir[3])
{
    float ro[3], rd[3];
    st_camera_ray(m, rp, px, py, ro, rd);
    /* as render.frag: the box [0,W] x [0,H] x [0,D] in world space */
    const float hi[3] = {(float)m->w, (float)m->h, m->depth};
    float t0 = -INFINITY, t1 = INFINITY;
    for (int i = 0; i < 3; i++) {
        float inv = 1.0f / rd[i], a = (0.0f - ro[i]) * inv, b = (hi[i] - ro[i]) * inv;
        t0 = fmaxf(t0, fminf(a, b));
        t1 = fminf(t1, fmaxf(a, b));
    }
    if (t1 < fmaxf(t0, 0.0f))
        return false;
    float t = fmaxf(t0, 0.0f);
    float d[3] = {rd[0], rd[1], rd[2] / m->depth};
    float p[3] = {ro[0] + rd[0] * t, ro[1] + rd[1] * t, (ro[2] + rd[2] * t) / m->depth};
    float step = 1e-4f / fmaxf(sqrtf(d[0] * d[0] + d[1] * d[1]), 1e-3f); /* inside the box */
    for (int i = 0; i < 3; i++)
        p[i] += d[i] * step;
    org[0] = fminf(fmaxf(p[0], 0.0f), (float)m->w - 1e-3f);
    org[1] = fminf(fmaxf(p[1], 0.0f), (float)m->h - 1e-3f);
    org[2] = fminf(fmaxf(p[2], 0.0f), 1.0f);
    memcpy(dir, d, sizeof d);
    return true;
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
    glUniform2f(st_gpu_uniform(g, prog, "u_origin"), (float)vx, (float)vy);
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
