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

int st_gpu_render(st_gpu *g, const st_map *m, st_gpu_pyramid *p, st_gpu_pyramid *paper,
                  st_gpu_normals *normals, const st_render_params *rp, unsigned char *rgba,
                  double *gpu_ms)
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
    GLuint prog;
    int rc0 = st_gpu_search_program(g, p, "search.glsl+render.frag", g->prog_render, &prog);
    if (rc0)
        return rc0;
    st_gpu_normals *own = NULL;
    if (!normals) {
        int rc = st_gpu_normals_create(g, p, m->depth, &own);
        if (rc)
            return rc;
        normals = own;
    }
    unsigned char *flip = malloc((size_t)rp->width * 4);
    if (!flip) {
        st_gpu_normals_destroy(&own);
        return st_fail(ST_ERR_NOMEM, "out of memory");
    }
    GLuint tnx = normals->tex[0], tny = normals->tex[1];
    GLuint target, fbo;
    glGenTextures(1, &target);
    glBindTexture(GL_TEXTURE_2D, target);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, rp->width, rp->height, 0, GL_RGBA, GL_UNSIGNED_BYTE,
                 NULL);
    glGenFramebuffers(1, &fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, target, 0);
    int rc = glCheckFramebufferStatus(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE
                 ? ST_OK
                 : st_fail(ST_ERR_UNSUPPORTED, "the GPU cannot render a %dx%d image", rp->width,
                           rp->height);
    if (!rc) {
        glUseProgram(prog);
        /* the pyramid on units 0..14, then normals and the inversion level */
        st_gpu_bind_pyramid(p, prog);
        glActiveTexture(GL_TEXTURE0 + 15);
        glBindTexture(GL_TEXTURE_2D, tnx);
        glActiveTexture(GL_TEXTURE0 + 16);
        glBindTexture(GL_TEXTURE_2D, tny);
        glActiveTexture(GL_TEXTURE0 + 17);
        glBindTexture(GL_TEXTURE_2D, rp->view == ST_VIEW_INVERSIONS ? paper->tex[rp->inv_level] : tnx);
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
        glUniform2f(glGetUniformLocation(prog, "u_size"), (float)rp->width, (float)rp->height);
        glUniform2f(glGetUniformLocation(prog, "u_res"), (float)rp->width, (float)rp->height);
        /* an orbit camera around the centre of the volume */
        const float deg = 3.14159265f / 180.0f, D = m->depth;
        float size = (float)(m->w > m->h ? m->w : m->h);
        float c[3] = {0.5f * m->w, 0.5f * m->h, 0.35f * D};
        float yaw = rp->yaw * deg, pitch = rp->pitch * deg, dist = rp->dist * size;
        float cam[3] = {c[0] + dist * cosf(pitch) * cosf(yaw), c[1] + dist * cosf(pitch) * sinf(yaw),
                        c[2] + dist * sinf(pitch)};
        float fwd[3] = {c[0] - cam[0], c[1] - cam[1], c[2] - cam[2]}, zup[3] = {0, 0, 1}, right[3],
              up[3];
        normalize3(fwd);
        cross3(fwd, zup, right);
        if (fabsf(right[0]) + fabsf(right[1]) + fabsf(right[2]) < 1e-6f)
            right[0] = 1.0f; /* straight down */
        normalize3(right);
        cross3(right, fwd, up);
        float light[3] = {cosf(rp->light_el * deg) * cosf(rp->light_az * deg),
                          cosf(rp->light_el * deg) * sinf(rp->light_az * deg),
                          sinf(rp->light_el * deg)};
        uniform_v3(prog, "u_cam", cam);
        uniform_v3(prog, "u_right", right);
        uniform_v3(prog, "u_up", up);
        uniform_v3(prog, "u_fwd", fwd);
        uniform_v3(prog, "u_light", light);
        glUniform1f(glGetUniformLocation(prog, "u_tan"), tanf(22.5f * deg));
        glUniform1f(glGetUniformLocation(prog, "u_depth"), D);
        glUniform1i(glGetUniformLocation(prog, "u_view"), (int)rp->view);
        glUniform1i(glGetUniformLocation(prog, "u_shadows"), rp->shadows);
        glUniform1f(glGetUniformLocation(prog, "u_iter_scale"), 8.0f * (float)p->levels);
        glViewport(0, 0, rp->width, rp->height);
        GLuint q = 0;
        struct timespec t0, t1;
        clock_gettime(CLOCK_MONOTONIC, &t0);
        if (g->timer_queries) {
            glGenQueries(1, &q);
            glBeginQuery(GL_TIME_ELAPSED, q);
        }
        for (int y = 0; y < rp->height && !rc; y += 128) {
            st_rect band = {0, y, rp->width, y + 128 < rp->height ? y + 128 : rp->height};
            rc = st_gpu_draw_rects(g, &band, 1);
        }
        if (q) {
            glEndQuery(GL_TIME_ELAPSED);
            GLuint64 ns = 0;
            glGetQueryObjectui64v(q, GL_QUERY_RESULT, &ns);
            glDeleteQueries(1, &q);
            if (gpu_ms)
                *gpu_ms = (double)ns * 1e-6;
        } else {
            glFinish();
            clock_gettime(CLOCK_MONOTONIC, &t1);
            if (gpu_ms)
                *gpu_ms = (t1.tv_sec - t0.tv_sec) * 1e3 + (t1.tv_nsec - t0.tv_nsec) * 1e-6;
        }
        st_gpu_unbind_textures(18);
        glUseProgram(0);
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
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glDeleteFramebuffers(1, &fbo);
    glDeleteTextures(1, &target);
    st_gpu_normals_destroy(&own);
    free(flip);
    return rc;
}
