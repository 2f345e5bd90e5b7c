/* The paper's two normal maps on the GPU, the twin of core/normals.c: the
 * normals.glsl the renderer evaluates where rays hit, written out for every
 * texel, so that it can be compared with the CPU's. */
#include <glad/gl.h>
#include <stdio.h>
#include <stdlib.h>

#include "gpu/gpu_internal.h"
#include "gpu/shader.h"
#include "alloc.h"
#include "result.h"

void st_gpu_normals_destroy(st_gpu_normals **np)
{
    if (!np || !*np)
        return;
    st_gpu_target_destroy(&(*np)->t);
    free(*np);
    *np = NULL;
}

static int run(st_gpu *g, st_gpu_normals *n, st_gpu_pyramid *p, float depth, const st_rect *r,
               int count)
{
    unsigned *cached = &g->prog_normals[p->lv[0]->pages > 1];
    if (!*cached) {
        const char *src = st_gpu_src_defines(p->lv[0]);
        char def[128];
        snprintf(def, sizeof def, "%s%s", ST_DEFINE_OWN_OUTPUTS, src ? src : "");
        int rc = st_shader_program("rect.vert", ST_FRAG_NORMALS,
                                   def, cached);
        if (rc)
            return rc;
    }
    GLuint prog = *cached;
    glUseProgram(prog);
    st_gpu_bind_pages(g, p->lv[0], prog, "u_src", ST_UNIT_SRC_PAGES);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, p->lv[0]->tex[0]);
    glUniform1i(st_gpu_uniform(g, prog, "u_src"), 0);
    glUniform2i(st_gpu_uniform(g, prog, "u_map"), n->t->w, n->t->h);
    glUniform1f(st_gpu_uniform(g, prog, "u_depth"), depth);
    glUniform2f(st_gpu_uniform(g, prog, "u_size"), (float)n->t->w, (float)n->t->h);
    glBindFramebuffer(GL_FRAMEBUFFER, n->t->fbo[0]);
    glViewport(0, 0, n->t->w, n->t->h);
    return st_gpu_draw_rects(g, r, count);
}

int st_gpu_normals_create(st_gpu *g, st_gpu_pyramid *p, float depth, st_gpu_normals **out)
{
    *out = NULL;
    st_gpu_normals *n = st_calloc(1, sizeof *n);
    if (!n)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    st_gpu_target_desc d = {.width = p->w[0], .height = p->h[0], .format = ST_GPU_RGBA32F,
                            .attachments = 2};
    int rc = st_gpu_target_create(g, &d, &n->t);
    if (!rc) {
        st_gpu_binds b;
        st_gpu_binds_save(g, &b);
        rc = run(g, n, p, depth, &(st_rect){0, 0, p->w[0], p->h[0]}, 1);
        st_gpu_binds_restore(g, &b);
    }
    if (rc) {
        st_gpu_normals_destroy(&n);
        return rc;
    }
    *out = n;
    return ST_OK;
}

int st_gpu_normals_read(st_gpu_normals *n, float *nx, float *ny)
{
    int rc = st_gpu_target_read(n->t, 0, nx);
    return rc ? rc : st_gpu_target_read(n->t, 1, ny);
}
