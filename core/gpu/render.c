#define _POSIX_C_SOURCE 200809L
#include <glad/gl.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "gpu/gpu.h"
#include "gpu/shader.h"
#include "result.h"

static void uniform_v3(GLuint prog, const char *name, const float v[3])
{
    glUniform3f(glGetUniformLocation(prog, name), v[0], v[1], v[2]);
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
    cross3(fwd, zup, right);
    if (fabsf(right[0]) + fabsf(right[1]) + fabsf(right[2]) < 1e-6f)
        right[0] = 1.0f; /* straight down */
    normalize3(right);
    cross3(right, fwd, up);
}

void st_camera_ray(const st_map *m, const st_render_params *rp, float px, float py, float ro[3],
                   float rd[3])
{
    float right[3], up[3], fwd[3];
    st_camera_basis(m, rp, ro, right, up, fwd);
    float u = px / (float)rp->width * 2.0f - 1.0f, v = 1.0f - py / (float)rp->height * 2.0f;
    float t = tanf(22.5f * 3.14159265f / 180.0f), aspect = (float)rp->width / (float)rp->height;
    for (int i = 0; i < 3; i++)
        rd[i] = fwd[i] + u * t * aspect * right[i] + v * t * up[i];
    normalize3(rd);
}

static int check_params(st_gpu *g, st_gpu_pyramid *p, st_gpu_pyramid *paper,
                        const st_render_params *rp)
{
    if (rp->opts.method == ST_METHOD_EXACT)
        return st_fail(ST_ERR_ARG, "render: the exact walk runs on the CPU only");
    int need = st_method_reduce(rp->opts.method);
    if (need >= 0 && need != (int)p->reduce)
        return st_fail(ST_ERR_ARG, "method %s needs the %s pyramid", st_method_name(rp->opts.method),
                       st_reduce_name((st_reduce)need));
    if (rp->view == ST_VIEW_INVERSIONS && (!paper || rp->inv_level < 0 ||
                                           rp->inv_level >= paper->levels))
        return st_fail(ST_ERR_ARG, "the inversions view needs a paper pyramid level in 0..%d",
                       paper ? paper->levels - 1 : 0);
    if (rp->width > g->max_texture_size || rp->height > g->max_texture_size)
        return st_fail(ST_ERR_LIMIT, "a %dx%d image is over this GPU's texture size", rp->width,
                       rp->height);
    return ST_OK;
}

int st_gpu_render_draw(st_gpu *g, const st_map *m, st_gpu_pyramid *p, st_gpu_pyramid *paper,
                       st_gpu_normals *normals, const st_render_params *rp, int vx, int vy,
                       double *gpu_ms)
{
    int rc = check_params(g, p, paper, rp);
    if (rc)
        return rc;
    GLuint prog;
    rc = st_gpu_search_program(g, p, "search.glsl+render.frag", g->prog_render, &prog);
    if (rc)
        return rc;
    st_gpu_binds binds;
    st_gpu_binds_save(&binds);
    st_gpu_normals *own = NULL;
    if (!normals) {
        rc = st_gpu_normals_create(g, p, m->depth, &own);
        if (rc)
            return rc;
        normals = own;
    }
    glUseProgram(prog);
    /* the pyramid on units 0..14, then normals and the inversion level */
    st_gpu_bind_pyramid(p, prog);
    glActiveTexture(GL_TEXTURE0 + 15);
    glBindTexture(GL_TEXTURE_2D, normals->tex[0]);
    glActiveTexture(GL_TEXTURE0 + 16);
    glBindTexture(GL_TEXTURE_2D, normals->tex[1]);
    glActiveTexture(GL_TEXTURE0 + 17);
    glBindTexture(GL_TEXTURE_2D,
                  rp->view == ST_VIEW_INVERSIONS ? paper->tex[rp->inv_level] : normals->tex[0]);
    glUniform1i(glGetUniformLocation(prog, "u_nx"), 15);
    glUniform1i(glGetUniformLocation(prog, "u_ny"), 16);
    glUniform1i(glGetUniformLocation(prog, "u_inv"), 17);
    glUniform1i(glGetUniformLocation(prog, "u_inv_shift"), rp->inv_level);
    int method = rp->opts.method == ST_METHOD_MAXMIN ? 0
                 : rp->opts.method == ST_METHOD_MAXMIN_PAPER ? 1
                 : rp->opts.method == ST_METHOD_MAXMIN_NAIVE ? 2
                                                             : 3;
    glUniform1i(glGetUniformLocation(prog, "u_method"), method);
    glUniform1i(glGetUniformLocation(prog, "u_cap"),
                rp->opts.max_iter > 0 ? rp->opts.max_iter : ST_TRACE_DEFAULT_CAP);
    glUniform1i(glGetUniformLocation(prog, "u_linear"),
                rp->opts.linear > 0 ? rp->opts.linear : ST_RELIEF_DEFAULT_LINEAR);
    glUniform1i(glGetUniformLocation(prog, "u_binary"),
                rp->opts.binary > 0 ? rp->opts.binary : ST_RELIEF_DEFAULT_BINARY);
    /* the rectangle drawn covers the viewport; the fragment shader measures
     * its pixels from the viewport's corner */
    glUniform2f(glGetUniformLocation(prog, "u_size"), (float)rp->width, (float)rp->height);
    glUniform2f(glGetUniformLocation(prog, "u_res"), (float)rp->width, (float)rp->height);
    glUniform2f(glGetUniformLocation(prog, "u_origin"), (float)vx, (float)vy);
    float cam[3], right[3], up[3], fwd[3];
    st_camera_basis(m, rp, cam, right, up, fwd);
    const float deg = 3.14159265f / 180.0f;
    float light[3] = {cosf(rp->light_el * deg) * cosf(rp->light_az * deg),
                      cosf(rp->light_el * deg) * sinf(rp->light_az * deg), sinf(rp->light_el * deg)};
    uniform_v3(prog, "u_cam", cam);
    uniform_v3(prog, "u_right", right);
    uniform_v3(prog, "u_up", up);
    uniform_v3(prog, "u_fwd", fwd);
    uniform_v3(prog, "u_light", light);
    glUniform4f(glGetUniformLocation(prog, "u_cursor"), rp->cursor[0], rp->cursor[1], rp->cursor[2],
                rp->cursor[3]);
    bool black = rp->cursor_rgb[0] + rp->cursor_rgb[1] + rp->cursor_rgb[2] == 0.0f;
    glUniform3f(glGetUniformLocation(prog, "u_cursor_rgb"), black ? 1.0f : rp->cursor_rgb[0],
                black ? 0.9f : rp->cursor_rgb[1], black ? 0.2f : rp->cursor_rgb[2]);
    glUniform1i(glGetUniformLocation(prog, "u_layer"), rp->layer < 0 || rp->layer > 3 ? 0 : rp->layer);
    glUniform1f(glGetUniformLocation(prog, "u_tan"), tanf(22.5f * deg));
    glUniform1f(glGetUniformLocation(prog, "u_depth"), m->depth);
    glUniform1i(glGetUniformLocation(prog, "u_view"), (int)rp->view);
    glUniform1i(glGetUniformLocation(prog, "u_shadows"), rp->shadows);
    glUniform1f(glGetUniformLocation(prog, "u_iter_scale"), 8.0f * (float)p->levels);
    glViewport(vx, vy, rp->width, rp->height);
    rc = st_gpu_draw_bands(g, rp->width, rp->height, gpu_ms);
    st_gpu_unbind_textures(18);
    st_gpu_normals_destroy(&own);
    st_gpu_binds_restore(&binds);
    return rc;
}

int st_gpu_render(st_gpu *g, const st_map *m, st_gpu_pyramid *p, st_gpu_pyramid *paper,
                  st_gpu_normals *normals, const st_render_params *rp, unsigned char *rgba,
                  double *gpu_ms)
{
    int rc = check_params(g, p, paper, rp);
    if (rc)
        return rc;
    st_gpu_binds binds;
    st_gpu_binds_save(&binds);
    unsigned char *flip = malloc((size_t)rp->width * 4);
    if (!flip)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    GLuint target, fbo;
    glGenTextures(1, &target);
    glBindTexture(GL_TEXTURE_2D, target);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, rp->width, rp->height, 0, GL_RGBA, GL_UNSIGNED_BYTE,
                 NULL);
    glBindTexture(GL_TEXTURE_2D, 0);
    glGenFramebuffers(1, &fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, target, 0);
    rc = glCheckFramebufferStatus(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE
             ? ST_OK
             : st_fail(ST_ERR_UNSUPPORTED, "the GPU cannot render a %dx%d image", rp->width,
                       rp->height);
    if (!rc)
        rc = st_gpu_render_draw(g, m, p, paper, normals, rp, 0, 0, gpu_ms);
    if (!rc) {
        glBindFramebuffer(GL_FRAMEBUFFER, fbo);
        glReadBuffer(GL_COLOR_ATTACHMENT0);
        glPixelStorei(GL_PACK_ALIGNMENT, 1);
        glReadPixels(0, 0, rp->width, rp->height, GL_RGBA, GL_UNSIGNED_BYTE, rgba);
        /* GL's first row is the bottom of the image */
        size_t row = (size_t)rp->width * 4;
        for (int y = 0; y < rp->height / 2; y++) {
            unsigned char *a = rgba + (size_t)y * row, *b = rgba + (size_t)(rp->height - 1 - y) * row;
            memcpy(flip, a, row);
            memcpy(a, b, row);
            memcpy(b, flip, row);
        }
    }
    st_gpu_binds_restore(&binds);
    glDeleteFramebuffers(1, &fbo);
    glDeleteTextures(1, &target);
    free(flip);
    return rc;
}
