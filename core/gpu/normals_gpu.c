#include <glad/gl.h>
#include <stdlib.h>

#include "gpu/gpu.h"
#include "gpu/shader.h"
#include "result.h"

void st_gpu_normals_destroy(st_gpu_normals **np)
{
    if (!np || !*np)
        return;
    st_gpu_normals *n = *np;
    glDeleteFramebuffers(1, &n->fbo);
    glDeleteTextures(2, n->tex);
    free(n);
    *np = NULL;
}

static int run(st_gpu *g, st_gpu_normals *n, st_gpu_pyramid *p, float depth, const st_rect *r,
               int count)
{
    if (!g->prog_normals) {
        int rc = st_shader_program("rect.vert", "normals.frag", NULL, &g->prog_normals);
        if (rc)
            return rc;
    }
    GLuint prog = g->prog_normals;
    glUseProgram(prog);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, p->tex[0]);
    glUniform1i(glGetUniformLocation(prog, "u_src"), 0);
    glUniform2i(glGetUniformLocation(prog, "u_map"), n->w, n->h);
    glUniform1f(glGetUniformLocation(prog, "u_depth"), depth);
    glUniform2f(glGetUniformLocation(prog, "u_size"), (float)n->w, (float)n->h);
    glBindFramebuffer(GL_FRAMEBUFFER, n->fbo);
    static const GLenum bufs[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
    glDrawBuffers(2, bufs);
    glViewport(0, 0, n->w, n->h);
    int rc = st_gpu_draw_rects(g, r, count);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glBindTexture(GL_TEXTURE_2D, 0);
    glUseProgram(0);
    return rc;
}

static int normals_create_impl(st_gpu *g, st_gpu_pyramid *p, float depth, st_gpu_normals **out)
{
    *out = NULL;
    st_gpu_normals *n = calloc(1, sizeof *n);
    if (!n)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    n->w = p->w[0];
    n->h = p->h[0];
    glGenTextures(2, n->tex);
    glGenFramebuffers(1, &n->fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, n->fbo);
    for (int i = 0; i < 2; i++) {
        glBindTexture(GL_TEXTURE_2D, n->tex[i]);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
        glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, n->w, n->h, 0, GL_RGBA, GL_FLOAT, NULL);
        glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0 + (GLenum)i, GL_TEXTURE_2D,
                               n->tex[i], 0);
    }
    glBindTexture(GL_TEXTURE_2D, 0);
    GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    if (status != GL_FRAMEBUFFER_COMPLETE) {
        st_gpu_normals_destroy(&n);
        return st_fail(ST_ERR_UNSUPPORTED, "the GPU cannot render the normal maps (0x%x)",
                       (unsigned)status);
    }
    st_rect all = {0, 0, n->w, n->h};
    int rc = run(g, n, p, depth, &all, 1);
    if (rc) {
        st_gpu_normals_destroy(&n);
        return rc;
    }
    *out = n;
    return ST_OK;
}

int st_gpu_normals_create(st_gpu *g, st_gpu_pyramid *p, float depth, st_gpu_normals **out)
{
    st_gpu_binds b;
    st_gpu_binds_save(&b);
    int rc = normals_create_impl(g, p, depth, out);
    st_gpu_binds_restore(&b);
    return rc;
}

static int normals_update_impl(st_gpu *g, st_gpu_normals *n, st_gpu_pyramid *p, float depth,
                          const st_level_rects *level0)
{
    if (!level0->n)
        return ST_OK;
    st_rect *grown = malloc((size_t)level0->n * sizeof *grown);
    if (!grown)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    for (int i = 0; i < level0->n; i++) {
        st_rect r = level0->r[i];
        grown[i] = (st_rect){r.x0 > 0 ? r.x0 - 1 : 0, r.y0 > 0 ? r.y0 - 1 : 0,
                             r.x1 < n->w ? r.x1 + 1 : n->w, r.y1 < n->h ? r.y1 + 1 : n->h};
    }
    /* grown rectangles may overlap; drawing a texel twice writes the same value */
    int rc = run(g, n, p, depth, grown, level0->n);
    free(grown);
    return rc;
}

int st_gpu_normals_update(st_gpu *g, st_gpu_normals *n, st_gpu_pyramid *p, float depth,
                          const st_level_rects *level0)
{
    st_gpu_binds b;
    st_gpu_binds_save(&b);
    int rc = normals_update_impl(g, n, p, depth, level0);
    st_gpu_binds_restore(&b);
    return rc;
}

static int normals_read_impl(st_gpu_normals *n, float *nx, float *ny)
{
    glBindFramebuffer(GL_FRAMEBUFFER, n->fbo);
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    for (int i = 0; i < 2; i++) {
        glReadBuffer(GL_COLOR_ATTACHMENT0 + (GLenum)i);
        glReadPixels(0, 0, n->w, n->h, GL_RGBA, GL_FLOAT, i ? ny : nx);
    }
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    return glGetError() == GL_NO_ERROR ? ST_OK
                                       : st_fail(ST_ERR_UNSUPPORTED, "reading the normal maps failed");
}

int st_gpu_normals_read(st_gpu_normals *n, float *nx, float *ny)
{
    st_gpu_binds b;
    st_gpu_binds_save(&b);
    int rc = normals_read_impl(n, nx, ny);
    st_gpu_binds_restore(&b);
    return rc;
}
