#define _POSIX_C_SOURCE 200809L
#include "gpu/gpu.h"

#include <glad/gl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "gpu/shader.h"
#include "result.h"

static GLADapiproc load_proc(void *user, const char *name)
{
    st_gl_context *c = user;
    return (GLADapiproc)c->get_proc(c->impl, name);
}

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + 1e-6 * (double)ts.tv_nsec;
}

int st_gpu_create(st_gl_context *ctx, st_gpu **out)
{
    *out = NULL;
    if (ctx->make_current(ctx->impl))
        return st_fail(ST_ERR_UNSUPPORTED, "%s: cannot make the GL context current", ctx->backend);
    int version = gladLoadGLUserPtr(load_proc, ctx);
    if (!version)
        return st_fail(ST_ERR_UNSUPPORTED, "%s: cannot load the OpenGL functions", ctx->backend);
    if (GLAD_VERSION_MAJOR(version) * 10 + GLAD_VERSION_MINOR(version) < 33)
        return st_fail(ST_ERR_UNSUPPORTED, "%s: OpenGL 3.3 core is needed, the driver gives %d.%d",
                       ctx->backend, GLAD_VERSION_MAJOR(version), GLAD_VERSION_MINOR(version));
    st_gpu *g = calloc(1, sizeof *g);
    if (!g)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    g->ctx = ctx;
    snprintf(g->renderer, sizeof g->renderer, "%s", (const char *)glGetString(GL_RENDERER));
    snprintf(g->version, sizeof g->version, "%s", (const char *)glGetString(GL_VERSION));
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &g->max_texture_size);
    GLint bits = 0;
    glGetQueryiv(GL_TIME_ELAPSED, GL_QUERY_COUNTER_BITS, &bits);
    g->timer_queries = bits > 0;
    glGenVertexArrays(1, &g->vao);
    glGenBuffers(1, &g->vbo);
    glBindVertexArray(g->vao);
    glBindBuffer(GL_ARRAY_BUFFER, g->vbo);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 0, NULL);
    glBindVertexArray(0);
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_BLEND);
    *out = g;
    return ST_OK;
}

void st_gpu_binds_save(st_gpu_binds *b)
{
    glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &b->draw_fb);
    glGetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &b->read_fb);
    glGetIntegerv(GL_CURRENT_PROGRAM, &b->program);
    glGetIntegerv(GL_ACTIVE_TEXTURE, &b->active);
    glActiveTexture(GL_TEXTURE0);
    glGetIntegerv(GL_TEXTURE_BINDING_2D, &b->tex0);
    glActiveTexture((GLenum)b->active);
    glGetIntegerv(GL_VIEWPORT, b->viewport);
}

void st_gpu_binds_restore(const st_gpu_binds *b)
{
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, (GLuint)b->draw_fb);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, (GLuint)b->read_fb);
    glUseProgram((GLuint)b->program);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, (GLuint)b->tex0);
    glActiveTexture((GLenum)b->active);
    glViewport(b->viewport[0], b->viewport[1], b->viewport[2], b->viewport[3]);
}

void st_gpu_destroy(st_gpu **gp)
{
    if (!gp || !*gp)
        return;
    st_gpu *g = *gp;
    for (int r = 0; r < 2; r++)
        if (g->prog_reduce[r])
            glDeleteProgram(g->prog_reduce[r]);
    if (g->prog_normals)
        glDeleteProgram(g->prog_normals);
    if (g->prog_atlas)
        glDeleteProgram(g->prog_atlas);
    for (int i = 0; i < 4; i++) {
        if (g->prog_trace[i])
            glDeleteProgram(g->prog_trace[i]);
        if (g->prog_render[i])
            glDeleteProgram(g->prog_render[i]);
    }
    glDeleteBuffers(1, &g->vbo);
    glDeleteVertexArrays(1, &g->vao);
    free(g->verts);
    free(g);
    *gp = NULL;
}

/* Draws the rectangles (in the current framebuffer's texel coordinates) as
 * two triangles each, in one call. */
int st_gpu_draw_rects(st_gpu *g, const st_rect *r, int n)
{
    size_t need = (size_t)n * 12;
    if (need > g->verts_cap) {
        float *v = realloc(g->verts, need * sizeof(float));
        if (!v)
            return st_fail(ST_ERR_NOMEM, "out of memory");
        g->verts = v;
        g->verts_cap = need;
    }
    float *v = g->verts;
    for (int i = 0; i < n; i++) {
        float x0 = (float)r[i].x0, y0 = (float)r[i].y0, x1 = (float)r[i].x1, y1 = (float)r[i].y1;
        const float q[12] = {x0, y0, x1, y0, x1, y1, x0, y0, x1, y1, x0, y1};
        memcpy(v + 12 * i, q, sizeof q);
    }
    glBindVertexArray(g->vao);
    glBindBuffer(GL_ARRAY_BUFFER, g->vbo);
    glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)(need * sizeof(float)), v, GL_STREAM_DRAW);
    glDrawArrays(GL_TRIANGLES, 0, 6 * n);
    glBindVertexArray(0);
    return ST_OK;
}

void st_gpu_pyramid_destroy(st_gpu_pyramid **pp)
{
    if (!pp || !*pp)
        return;
    st_gpu_pyramid *p = *pp;
    glDeleteFramebuffers(p->levels, p->fbo);
    glDeleteTextures(p->levels, p->tex);
    if (p->atlas)
        glDeleteTextures(1, &p->atlas);
    if (p->atlas_fbo)
        glDeleteFramebuffers(1, &p->atlas_fbo);
    free(p);
    *pp = NULL;
}

static int reduce_program(st_gpu *g, st_reduce r, GLuint *out)
{
    if (!g->prog_reduce[r]) {
        int rc = st_shader_program("rect.vert", r == ST_REDUCE_GAP ? "reduce_gap.frag"
                                                                   : "reduce_paper.frag",
                                   NULL, &g->prog_reduce[r]);
        if (rc)
            return rc;
    }
    *out = g->prog_reduce[r];
    return ST_OK;
}

static void upload_rect(const st_map *m, st_rect r)
{
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glPixelStorei(GL_UNPACK_ROW_LENGTH, m->w);
    glTexSubImage2D(GL_TEXTURE_2D, 0, r.x0, r.y0, r.x1 - r.x0, r.y1 - r.y0, GL_RGBA, GL_FLOAT,
                    st_map_texel_c(m, r.x0, r.y0));
    glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
}

/* Copies rects of level k (or all of it) from its texture into the atlas:
 * a plain copy for 4 channels, a pass of atlas.frag for fewer. */
static void copy_to_atlas(st_gpu_pyramid *p, int k, const st_rect *r, int n)
{
    if (!p->atlas)
        return;
    st_rect whole = {0, 0, p->w[k], p->h[k]};
    if (!r) {
        r = &whole;
        n = 1;
    }
    if (p->channels == 4) {
        glBindFramebuffer(GL_READ_FRAMEBUFFER, p->fbo[k]);
        glReadBuffer(GL_COLOR_ATTACHMENT0);
        glBindTexture(GL_TEXTURE_2D, p->atlas);
        for (int i = 0; i < n; i++)
            glCopyTexSubImage2D(GL_TEXTURE_2D, 0, p->ax[k] + r[i].x0, p->ay[k] + r[i].y0, r[i].x0,
                                r[i].y0, r[i].x1 - r[i].x0, r[i].y1 - r[i].y0);
        glBindTexture(GL_TEXTURE_2D, 0);
        glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
        return;
    }
    st_gpu *g = p->gpu;
    if (!g->prog_atlas && st_shader_program("rect.vert", "atlas.frag", NULL, &g->prog_atlas))
        return; /* the embedded shader compiles wherever the others do */
    GLint prev_prog; /* reduce_levels goes on with its own program */
    glGetIntegerv(GL_CURRENT_PROGRAM, &prev_prog);
    glUseProgram(g->prog_atlas);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, p->tex[k]);
    glUniform1i(glGetUniformLocation(g->prog_atlas, "u_src"), 0);
    glUniform2i(glGetUniformLocation(g->prog_atlas, "u_off"), p->ax[k], p->ay[k]);
    glUniform2f(glGetUniformLocation(g->prog_atlas, "u_size"), (float)p->aw, (float)p->ah);
    glBindFramebuffer(GL_FRAMEBUFFER, p->atlas_fbo);
    glViewport(0, 0, p->aw, p->ah);
    st_rect *moved = malloc((size_t)n * sizeof *moved);
    if (moved) {
        for (int i = 0; i < n; i++)
            moved[i] = (st_rect){r[i].x0 + p->ax[k], r[i].y0 + p->ay[k], r[i].x1 + p->ax[k],
                                 r[i].y1 + p->ay[k]};
        st_gpu_draw_rects(g, moved, n);
        free(moved);
    }
    glBindTexture(GL_TEXTURE_2D, 0);
    glUseProgram((GLuint)prev_prog);
}

/* Level 0 at the origin and the others in a column to its right, or in a row
 * under it, whichever fits the GPU's texture size. */
static void make_atlas(st_gpu_pyramid *p)
{
    const char *off = getenv("STRATA_GPU_NO_ATLAS"); /* tests reach the other path with it */
    if (off && *off && strcmp(off, "0"))
        return;
    int max = p->gpu->max_texture_size, col_h = 0, row_w = 0;
    for (int k = 1; k < p->levels; k++) {
        col_h += p->h[k];
        row_w += p->w[k];
    }
    int aw, ah;
    bool column = p->w[0] + (p->levels > 1 ? p->w[1] : 0) <= max &&
                  (col_h > p->h[0] ? col_h : p->h[0]) <= max;
    bool row = !column && p->h[0] + (p->levels > 1 ? p->h[1] : 0) <= max &&
               (row_w > p->w[0] ? row_w : p->w[0]) <= max;
    if (!column && !row)
        return;
    int at = 0;
    for (int k = 0; k < p->levels; k++) {
        p->ax[k] = k == 0 ? 0 : column ? p->w[0] : at;
        p->ay[k] = k == 0 ? 0 : column ? at : p->h[0];
        if (k > 0)
            at += column ? p->h[k] : p->w[k];
    }
    aw = column ? p->w[0] + (p->levels > 1 ? p->w[1] : 0) : (row_w > p->w[0] ? row_w : p->w[0]);
    ah = column ? (col_h > p->h[0] ? col_h : p->h[0]) : p->h[0] + (p->levels > 1 ? p->h[1] : 0);
    p->aw = aw;
    p->ah = ah;
    static const GLenum formats[5] = {0, GL_R32F, GL_RG32F, 0, GL_RGBA32F};
    static const GLenum layouts[5] = {0, GL_RED, GL_RG, 0, GL_RGBA};
    glGenTextures(1, &p->atlas);
    glBindTexture(GL_TEXTURE_2D, p->atlas);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
    glTexImage2D(GL_TEXTURE_2D, 0, (GLint)formats[p->channels], aw, ah, 0, layouts[p->channels],
                 GL_FLOAT, NULL);
    glBindTexture(GL_TEXTURE_2D, 0);
    bool ok = glGetError() != GL_OUT_OF_MEMORY;
    if (ok && p->channels < 4) {
        glGenFramebuffers(1, &p->atlas_fbo);
        glBindFramebuffer(GL_FRAMEBUFFER, p->atlas_fbo);
        glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, p->atlas, 0);
        ok = glCheckFramebufferStatus(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE;
        glBindFramebuffer(GL_FRAMEBUFFER, 0);
    }
    if (!ok) {
        glDeleteTextures(1, &p->atlas);
        if (p->atlas_fbo)
            glDeleteFramebuffers(1, &p->atlas_fbo);
        p->atlas = p->atlas_fbo = 0;
    }
}

void st_gpu_bind_pyramid(st_gpu_pyramid *p, unsigned prog)
{
    GLint units[15], lsize[30], off[30];
    for (int k = 0; k < 15; k++) {
        int kk = k < p->levels ? k : 0;
        units[k] = kk;
        lsize[2 * k] = p->w[kk];
        lsize[2 * k + 1] = p->h[kk];
        off[2 * k] = p->ax[kk];
        off[2 * k + 1] = p->ay[kk];
    }
    if (p->atlas) {
        glActiveTexture(GL_TEXTURE0);
        glBindTexture(GL_TEXTURE_2D, p->atlas);
        glUniform1i(glGetUniformLocation(prog, "u_atlas"), 0);
        glUniform2iv(glGetUniformLocation(prog, "u_off"), 15, off);
    } else {
        for (int k = 0; k < p->levels; k++) {
            glActiveTexture(GL_TEXTURE0 + (GLenum)k);
            glBindTexture(GL_TEXTURE_2D, p->tex[k]);
        }
        glUniform1iv(glGetUniformLocation(prog, "u_lv"), 15, units);
    }
    glUniform2iv(glGetUniformLocation(prog, "u_lsize"), 15, lsize);
    glUniform1i(glGetUniformLocation(prog, "u_levels"), p->levels);
    glUniform2i(glGetUniformLocation(prog, "u_map"), p->w[0], p->h[0]);
}

void st_gpu_unbind_textures(int units)
{
    for (int k = units - 1; k >= 0; k--) {
        glActiveTexture(GL_TEXTURE0 + (GLenum)k);
        glBindTexture(GL_TEXTURE_2D, 0);
    }
}

int st_gpu_search_program(st_gpu *g, st_gpu_pyramid *p, const char *frag, unsigned progs[4],
                          unsigned *out)
{
    (void)g;
    int v = !p->atlas ? 0 : p->channels == 4 ? 1 : p->channels == 2 ? 2 : 3;
    static const char *const defines[4] = {
        NULL, "#define ST_ATLAS 1\n#define ST_CHANNELS 4\n", "#define ST_ATLAS 1\n#define ST_CHANNELS 2\n",
        "#define ST_ATLAS 1\n#define ST_CHANNELS 1\n"};
    if (!progs[v]) {
        int rc = st_shader_program("rect.vert", frag, defines[v], &progs[v]);
        if (rc)
            return rc;
    }
    *out = progs[v];
    return ST_OK;
}

/* Runs levels 1..top over rects, or over whole levels when rects is NULL. */
static int reduce_levels(st_gpu_pyramid *p, const st_level_rects *rects, int top,
                         st_gpu_rebuild_info *info)
{
    st_gpu *g = p->gpu;
    GLuint prog;
    int rc = reduce_program(g, p->reduce, &prog);
    if (rc)
        return rc;
    glUseProgram(prog);
    GLint u_src = glGetUniformLocation(prog, "u_src"), u_size = glGetUniformLocation(prog, "u_size"),
          u_src_size = glGetUniformLocation(prog, "u_src_size");
    glUniform1i(u_src, 0);
    glActiveTexture(GL_TEXTURE0);
    for (int k = 1; k <= top && k < p->levels; k++) {
        st_rect whole = {0, 0, p->w[k], p->h[k]};
        const st_rect *r = rects ? rects[k].r : &whole;
        int n = rects ? rects[k].n : 1;
        if (n == 0)
            continue;
        glBindFramebuffer(GL_FRAMEBUFFER, p->fbo[k]);
        glViewport(0, 0, p->w[k], p->h[k]);
        glBindTexture(GL_TEXTURE_2D, p->tex[k - 1]);
        glUniform2f(u_size, (float)p->w[k], (float)p->h[k]);
        glUniform2i(u_src_size, p->w[k - 1], p->h[k - 1]);
        rc = st_gpu_draw_rects(g, r, n);
        if (rc)
            break;
        copy_to_atlas(p, k, rects ? r : NULL, n);
        glBindFramebuffer(GL_FRAMEBUFFER, p->fbo[k]);
        info->passes++;
        for (int i = 0; i < n; i++)
            info->texels_reduced += (size_t)(r[i].x1 - r[i].x0) * (size_t)(r[i].y1 - r[i].y0);
    }
    glBindTexture(GL_TEXTURE_2D, 0);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glUseProgram(0);
    return rc;
}

void st_gpu_timer_begin(st_gpu *g, st_gpu_timer *t)
{
    t->query = 0;
    if (g->timer_queries) {
        glGenQueries(1, &t->query);
        glBeginQuery(GL_TIME_ELAPSED, t->query);
    }
    t->t0 = now_ms();
}

double st_gpu_timer_end(st_gpu *g, st_gpu_timer *t, bool *timed)
{
    (void)g;
    double ms;
    if (t->query) {
        glEndQuery(GL_TIME_ELAPSED);
        GLuint64 ns = 0;
        glGetQueryObjectui64v(t->query, GL_QUERY_RESULT, &ns);
        glDeleteQueries(1, &t->query);
        t->query = 0;
        ms = (double)ns * 1e-6;
    } else {
        glFinish();
        ms = now_ms() - t->t0;
    }
    if (timed)
        *timed = g->timer_queries;
    return ms;
}

int st_gpu_draw_bands(st_gpu *g, int w, int h, double *gpu_ms)
{
    st_gpu_timer t;
    if (gpu_ms)
        st_gpu_timer_begin(g, &t);
    int rc = ST_OK;
    for (int y = 0; y < h && !rc; y += 128) {
        st_rect band = {0, y, w, y + 128 < h ? y + 128 : h};
        rc = st_gpu_draw_rects(g, &band, 1);
    }
    if (gpu_ms)
        *gpu_ms = st_gpu_timer_end(g, &t, NULL);
    return rc;
}

/* The channels the search needs for the texels of rect r. */
static int channels_needed(const st_map *m, st_rect r, st_reduce reduce, unsigned flags)
{
    if (flags & ST_GPU_FULL)
        return 4;
    int need = 1;
    for (int y = r.y0; y < r.y1; y++)
        for (int x = r.x0; x < r.x1; x++) {
            const float *t = st_map_texel_c(m, x, y);
            if (t[ST_B] > t[ST_A])
                return 4;
            if (t[ST_G] > 0.0f)
                need = 2;
        }
    if (need == 2 && reduce == ST_REDUCE_GAP && !(flags & ST_GPU_DISPLAY))
        return 4; /* the gap pyramid of one-block texels can have two blocks */
    return need;
}

int st_gpu_pyramid_create(st_gpu *g, const st_map *m, st_reduce reduce, st_gpu_pyramid **out)
{
    return st_gpu_pyramid_create_ex(g, m, reduce, 0, out);
}

static int pyramid_create_ex_impl(st_gpu *g, const st_map *m, st_reduce reduce, unsigned flags,
                             st_gpu_pyramid **out)
{
    *out = NULL;
    if (m->w > g->max_texture_size || m->h > g->max_texture_size)
        return st_fail(ST_ERR_LIMIT, "a %dx%d map is over this GPU's texture size (%d)", m->w, m->h,
                       g->max_texture_size);
    st_gpu_pyramid *p = calloc(1, sizeof *p);
    if (!p)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    p->gpu = g;
    p->reduce = reduce;
    p->flags = flags;
    p->channels = channels_needed(m, (st_rect){0, 0, m->w, m->h}, reduce, flags);
    p->levels = st_pyramid_level_count(m->w, m->h);
    glGenTextures(p->levels, p->tex);
    glGenFramebuffers(p->levels, p->fbo);
    int w = m->w, h = m->h;
    while (glGetError() != GL_NO_ERROR) {
    }
    for (int k = 0; k < p->levels; k++) {
        p->w[k] = w;
        p->h[k] = h;
        glBindTexture(GL_TEXTURE_2D, p->tex[k]);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
        glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, w, h, 0, GL_RGBA, GL_FLOAT, NULL);
        glBindFramebuffer(GL_FRAMEBUFFER, p->fbo[k]);
        glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, p->tex[k], 0);
        GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
        if (status != GL_FRAMEBUFFER_COMPLETE || glGetError() == GL_OUT_OF_MEMORY) {
            glBindFramebuffer(GL_FRAMEBUFFER, 0);
            st_gpu_pyramid_destroy(&p);
            return st_fail(ST_ERR_UNSUPPORTED,
                           "the GPU cannot render into a %dx%d RGBA32F texture (status 0x%x)", w,
                           h, (unsigned)status);
        }
        w = (w + 1) / 2;
        h = (h + 1) / 2;
    }
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    make_atlas(p);
    glBindTexture(GL_TEXTURE_2D, p->tex[0]);
    upload_rect(m, (st_rect){0, 0, m->w, m->h});
    glBindTexture(GL_TEXTURE_2D, 0);
    copy_to_atlas(p, 0, NULL, 0);
    st_gpu_rebuild_info info = {0};
    int rc = reduce_levels(p, NULL, p->levels - 1, &info);
    if (rc) {
        st_gpu_pyramid_destroy(&p);
        return rc;
    }
    *out = p;
    return ST_OK;
}

int st_gpu_pyramid_create_ex(st_gpu *g, const st_map *m, st_reduce reduce, unsigned flags,
                             st_gpu_pyramid **out)
{
    st_gpu_binds b;
    st_gpu_binds_save(&b);
    int rc = pyramid_create_ex_impl(g, m, reduce, flags, out);
    st_gpu_binds_restore(&b);
    return rc;
}

static int pyramid_update_impl(st_gpu_pyramid *p, const st_map *m,
                          const st_level_rects rects[ST_MAX_LEVELS], int top,
                          st_gpu_rebuild_info *info)
{
    memset(info, 0, sizeof *info);
    /* a stroke that made two blocks (or lifted a height field off the floor)
     * widens the atlas, and the whole pyramid is copied into it once */
    bool widen = false;
    for (int i = 0; i < rects[0].n && p->channels < 4; i++) {
        int need = channels_needed(m, rects[0].r[i], p->reduce, p->flags);
        if (need > p->channels) {
            p->channels = need == 2 ? 2 : 4;
            widen = true;
        }
    }
    widen = widen && p->atlas;
    if (widen) {
        glDeleteTextures(1, &p->atlas);
        if (p->atlas_fbo)
            glDeleteFramebuffers(1, &p->atlas_fbo);
        p->atlas = p->atlas_fbo = 0;
        make_atlas(p);
    }
    st_gpu_timer timer;
    st_gpu_timer_begin(p->gpu, &timer);
    glBindTexture(GL_TEXTURE_2D, p->tex[0]);
    for (int i = 0; i < rects[0].n; i++)
        upload_rect(m, rects[0].r[i]);
    glBindTexture(GL_TEXTURE_2D, 0);
    copy_to_atlas(p, 0, widen ? NULL : rects[0].r, rects[0].n);
    info->tiles_uploaded = (size_t)rects[0].n;
    int rc = reduce_levels(p, rects, top, info);
    for (int k = 1; k < p->levels && widen; k++)
        copy_to_atlas(p, k, NULL, 0);
    info->gpu_ms = st_gpu_timer_end(p->gpu, &timer, &info->timed);
    return rc;
}

int st_gpu_pyramid_update(st_gpu_pyramid *p, const st_map *m,
                          const st_level_rects rects[ST_MAX_LEVELS], int top,
                          st_gpu_rebuild_info *info)
{
    st_gpu_binds b;
    st_gpu_binds_save(&b);
    int rc = pyramid_update_impl(p, m, rects, top, info);
    st_gpu_binds_restore(&b);
    return rc;
}

static int pyramid_rebuild_full_impl(st_gpu_pyramid *p, const st_map *m, st_gpu_rebuild_info *info)
{
    memset(info, 0, sizeof *info);
    st_gpu_timer timer;
    st_gpu_timer_begin(p->gpu, &timer);
    glBindTexture(GL_TEXTURE_2D, p->tex[0]);
    upload_rect(m, (st_rect){0, 0, m->w, m->h});
    glBindTexture(GL_TEXTURE_2D, 0);
    copy_to_atlas(p, 0, NULL, 0);
    int rc = reduce_levels(p, NULL, p->levels - 1, info);
    info->gpu_ms = st_gpu_timer_end(p->gpu, &timer, &info->timed);
    return rc;
}

int st_gpu_pyramid_rebuild_full(st_gpu_pyramid *p, const st_map *m, st_gpu_rebuild_info *info)
{
    st_gpu_binds b;
    st_gpu_binds_save(&b);
    int rc = pyramid_rebuild_full_impl(p, m, info);
    st_gpu_binds_restore(&b);
    return rc;
}

static int pyramid_read_impl(st_gpu_pyramid *p, int k, float *out)
{
    glBindFramebuffer(GL_FRAMEBUFFER, p->fbo[k]);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glReadPixels(0, 0, p->w[k], p->h[k], GL_RGBA, GL_FLOAT, out);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    return glGetError() == GL_NO_ERROR ? ST_OK
                                       : st_fail(ST_ERR_UNSUPPORTED, "reading back level %d failed", k);
}

int st_gpu_pyramid_read(st_gpu_pyramid *p, int k, float *out)
{
    st_gpu_binds b;
    st_gpu_binds_save(&b);
    int rc = pyramid_read_impl(p, k, out);
    st_gpu_binds_restore(&b);
    return rc;
}

int st_gpu_pyramid_compare(st_gpu_pyramid *p, const st_pyramid *ref)
{
    float *buf = malloc((size_t)p->w[0] * (size_t)p->h[0] * 4 * sizeof(float));
    if (!buf)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    char what[64];
    snprintf(what, sizeof what, "the GPU %s pyramid's", st_reduce_name(p->reduce));
    int rc = ST_OK;
    for (int k = 0; k < p->levels && !rc; k++) {
        rc = st_gpu_pyramid_read(p, k, buf);
        if (!rc)
            rc = st_level_compare(what, k, p->w[k], p->h[k], buf, ref->lv[k].px);
    }
    free(buf);
    return rc;
}

int st_gpu_pyramid_check(st_gpu_pyramid *p, const st_map *m)
{
    st_pyramid *ref = NULL;
    int rc = st_pyramid_create(m, p->reduce, &ref);
    if (!rc)
        rc = st_gpu_pyramid_compare(p, ref);
    st_pyramid_destroy(&ref);
    return rc;
}

static int trace_grid_impl(st_gpu *g, st_gpu_pyramid *p, const st_trace_opts *opts, const float dir[3],
                      int gw, int gh, float *hits, st_trace_stats *stats, double *gpu_ms)
{
    if (opts->method == ST_METHOD_EXACT)
        return st_fail(ST_ERR_ARG, "the exact walk runs in double precision, on the CPU only");
    int need = st_method_reduce(opts->method);
    if (need >= 0 && need != (int)p->reduce)
        return st_fail(ST_ERR_ARG, "method %s needs the %s pyramid", st_method_name(opts->method),
                       st_reduce_name((st_reduce)need));
    if (gw > g->max_texture_size || gh > g->max_texture_size)
        return st_fail(ST_ERR_LIMIT, "a %dx%d grid is over this GPU's texture size (%d)", gw, gh,
                       g->max_texture_size);
    GLuint prog;
    int rc0 = st_gpu_search_program(g, p, "search.glsl+raysearch.frag", g->prog_trace, &prog);
    if (rc0)
        return rc0;
    GLuint tex, fbo;
    glGenTextures(1, &tex);
    glBindTexture(GL_TEXTURE_2D, tex);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, gw, gh, 0, GL_RGBA, GL_FLOAT, NULL);
    glBindTexture(GL_TEXTURE_2D, 0);
    glGenFramebuffers(1, &fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, tex, 0);
    int rc = ST_OK;
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
        rc = st_fail(ST_ERR_UNSUPPORTED, "the GPU cannot render into a %dx%d RGBA32F target", gw, gh);
    if (!rc) {
        glUseProgram(prog);
        st_gpu_bind_pyramid(p, prog);
        glUniform2i(glGetUniformLocation(prog, "u_grid"), gw, gh);
        glUniform3f(glGetUniformLocation(prog, "u_dir"), dir[0], dir[1], dir[2]);
        int method = opts->method == ST_METHOD_MAXMIN ? 0
                     : opts->method == ST_METHOD_MAXMIN_PAPER ? 1
                     : opts->method == ST_METHOD_MAXMIN_NAIVE ? 2
                                                              : 3;
        glUniform1i(glGetUniformLocation(prog, "u_method"), method);
        glUniform1i(glGetUniformLocation(prog, "u_cap"),
                    opts->max_iter > 0 ? opts->max_iter : ST_TRACE_DEFAULT_CAP);
        glUniform1i(glGetUniformLocation(prog, "u_linear"),
                    opts->linear > 0 ? opts->linear : ST_RELIEF_DEFAULT_LINEAR);
        glUniform1i(glGetUniformLocation(prog, "u_binary"),
                    opts->binary > 0 ? opts->binary : ST_RELIEF_DEFAULT_BINARY);
        glUniform2f(glGetUniformLocation(prog, "u_size"), (float)gw, (float)gh);
        glViewport(0, 0, gw, gh);
        rc = st_gpu_draw_bands(g, gw, gh, gpu_ms);
        st_gpu_unbind_textures(p->levels);
        glUseProgram(0);
        glReadBuffer(GL_COLOR_ATTACHMENT0);
        glPixelStorei(GL_PACK_ALIGNMENT, 4);
        if (!rc)
            glReadPixels(0, 0, gw, gh, GL_RGBA, GL_FLOAT, hits);
    }
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glDeleteFramebuffers(1, &fbo);
    glDeleteTextures(1, &tex);
    if (rc)
        return rc;
    st_trace_stats s = {0};
    size_t n = (size_t)gw * (size_t)gh;
    for (size_t i = 0; i < n; i++) {
        float *px = hits + i * 4;
        bool capped = px[3] < 0.0f;
        if (capped)
            px[3] = -px[3];
        int it = (int)px[3];
        s.rays++;
        s.hits += px[2] >= 0.0f;
        s.capped += capped;
        s.iters_sum += it;
        if (it > s.iters_max)
            s.iters_max = it;
    }
    if (stats)
        *stats = s;
    return ST_OK;
}

int st_gpu_trace_grid(st_gpu *g, st_gpu_pyramid *p, const st_trace_opts *opts, const float dir[3],
                      int gw, int gh, float *hits, st_trace_stats *stats, double *gpu_ms)
{
    st_gpu_binds b;
    st_gpu_binds_save(&b);
    int rc = trace_grid_impl(g, p, opts, dir, gw, gh, hits, stats, gpu_ms);
    st_gpu_binds_restore(&b);
    return rc;
}
