/* The st_gpu itself: loading GL through the caller's context, the state a
 * public call saves and restores, drawing rectangles, and timing. */
#include <glad/gl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gpu/gpu_internal.h"
#include "progress.h"
#include "alloc.h"
#include "result.h"

static GLADapiproc load_proc(void *user, const char *name)
{
    st_gl_context *c = user;
    return (GLADapiproc)c->get_proc(c->impl, name);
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
    st_gpu *g = st_calloc(1, sizeof *g);
    if (!g)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    g->ctx = ctx;
    snprintf(g->info.renderer, sizeof g->info.renderer, "%s", (const char *)glGetString(GL_RENDERER));
    snprintf(g->info.version, sizeof g->info.version, "%s", (const char *)glGetString(GL_VERSION));
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &g->info.max_texture_size);
    g->info.host_memory = strstr(g->info.renderer, "llvmpipe") || strstr(g->info.renderer, "softpipe");
    GLint bits = 0;
    glGetQueryiv(GL_TIME_ELAPSED, GL_QUERY_COUNTER_BITS, &bits);
    g->info.timer_queries = bits > 0;
    GLint vao, buf;
    glGetIntegerv(GL_VERTEX_ARRAY_BINDING, &vao);
    glGetIntegerv(GL_ARRAY_BUFFER_BINDING, &buf);
    glGenVertexArrays(1, &g->vao);
    glGenBuffers(1, &g->vbo);
    glBindVertexArray(g->vao);
    glBindBuffer(GL_ARRAY_BUFFER, g->vbo);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 0, NULL);
    glBindVertexArray((GLuint)vao);
    glBindBuffer(GL_ARRAY_BUFFER, (GLuint)buf);
    *out = g;
    return ST_OK;
}

void st_gpu_destroy(st_gpu **gp)
{
    if (!gp || !*gp)
        return;
    st_gpu *g = *gp;
    for (int i = 0; i < 2; i++) {
        for (int r = 0; r < 2; r++)
            if (g->reduce[r][i].prog)
                glDeleteProgram(g->reduce[r][i].prog);
        if (g->prog_normals[i])
            glDeleteProgram(g->prog_normals[i]);
        if (g->prog_bound[i])
            glDeleteProgram(g->prog_bound[i]);
    }
    for (int i = 0; i < 2; i++)
        if (g->prog_atlas[i])
            glDeleteProgram(g->prog_atlas[i]);
    for (int i = 0; i < ST_SEARCH_VARIANTS; i++) {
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

const st_gpu_info *st_gpu_get_info(const st_gpu *g) { return &g->info; }

void st_gpu_set_texture_limit(st_gpu *g, size_t bytes) { g->texture_limit = bytes; }

void st_gpu_set_texture_size(st_gpu *g, int size)
{
    GLint max = 0;
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &max);
    g->info.max_texture_size = size > 0 && size < max ? size : max;
}

static unsigned uniform_hash(unsigned prog, const char *name)
{
    unsigned h = 2166136261u ^ prog;
    for (; *name; name++)
        h = (h ^ (unsigned char)*name) * 16777619u;
    return h;
}

int st_gpu_uniform(st_gpu *g, unsigned prog, const char *name)
{
    size_t n = strlen(name);
    if (n >= sizeof g->uniforms[0].name)
        return glGetUniformLocation(prog, name); /* no name of strata's is that long */
    for (unsigned i = uniform_hash(prog, name), probe = 0; probe < ST_GPU_UNIFORM_SLOTS;
         probe++, i++) {
        struct st_gpu_uniform_slot *s = &g->uniforms[i % ST_GPU_UNIFORM_SLOTS];
        if (s->prog == prog && !strcmp(s->name, name))
            return s->loc;
        if (s->prog == 0) {
            s->prog = prog;
            s->loc = glGetUniformLocation(prog, name);
            memcpy(s->name, name, n + 1);
            return s->loc;
        }
    }
    return glGetUniformLocation(prog, name); /* full: asked every time */
}

void st_gpu_bind_pages(st_gpu *g, const st_gpu_target *t, unsigned prog, const char *name,
                       int unit)
{
    if (t->pages < 2)
        return;
    GLint units[3];
    for (int i = 0; i < 3; i++) {
        units[i] = unit + i;
        glActiveTexture(GL_TEXTURE0 + (GLenum)(unit + i));
        glBindTexture(GL_TEXTURE_2D, t->tex[1 + i]);
    }
    char u[64];
    snprintf(u, sizeof u, "%s_p", name);
    glUniform1iv(st_gpu_uniform(g, prog, u), 3, units);
    snprintf(u, sizeof u, "%s_split", name);
    glUniform2i(st_gpu_uniform(g, prog, u), t->sx, t->sy);
    glActiveTexture(GL_TEXTURE0);
}

void st_gpu_finish(st_gpu *g)
{
    (void)g;
    glFinish();
}

void st_gpu_keep_state(st_gpu *g, bool keep) { g->rest_state = !keep; }

static void save_state(st_gpu_binds *b);

void st_gpu_binds_save(st_gpu *g, st_gpu_binds *b)
{
    b->kept = !g->rest_state;
    if (b->kept)
        save_state(b);
    /* every pass here writes its fragments as they are */
    glDisable(GL_BLEND);
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_SCISSOR_TEST);
}

static void save_state(st_gpu_binds *b)
{
    glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &b->draw_fb);
    glGetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &b->read_fb);
    glGetIntegerv(GL_CURRENT_PROGRAM, &b->program);
    glGetIntegerv(GL_ACTIVE_TEXTURE, &b->active);
    for (int i = 0; i < ST_GPU_UNITS; i++) {
        glActiveTexture(GL_TEXTURE0 + (GLenum)i);
        glGetIntegerv(GL_TEXTURE_BINDING_2D, &b->tex[i]);
    }
    glActiveTexture((GLenum)b->active);
    glGetIntegerv(GL_VIEWPORT, b->viewport);
    glGetIntegerv(GL_VERTEX_ARRAY_BINDING, &b->vao);
    glGetIntegerv(GL_ARRAY_BUFFER_BINDING, &b->array_buffer);
    glGetIntegerv(GL_PACK_ALIGNMENT, &b->pack_align);
    glGetIntegerv(GL_UNPACK_ALIGNMENT, &b->unpack_align);
    glGetIntegerv(GL_PACK_ROW_LENGTH, &b->pack_rows);
    glGetIntegerv(GL_UNPACK_ROW_LENGTH, &b->unpack_rows);
    glGetIntegerv(GL_PIXEL_PACK_BUFFER_BINDING, &b->pack_buffer);
    glBindBuffer(GL_PIXEL_PACK_BUFFER, 0); /* reads here go to client memory unless said */
    b->blend = glIsEnabled(GL_BLEND);
    b->depth = glIsEnabled(GL_DEPTH_TEST);
    b->scissor = glIsEnabled(GL_SCISSOR_TEST);
}

static void set_enabled(GLenum cap, bool on)
{
    if (on)
        glEnable(cap);
    else
        glDisable(cap);
}

void st_gpu_binds_restore(st_gpu *g, const st_gpu_binds *b)
{
    (void)g;
    if (!b->kept) { /* the rest state (gpu.h) */
        glBindFramebuffer(GL_FRAMEBUFFER, 0);
        glUseProgram(0);
        glActiveTexture(GL_TEXTURE0);
        glBindVertexArray(0);
        glBindBuffer(GL_ARRAY_BUFFER, 0);
        glPixelStorei(GL_PACK_ALIGNMENT, 4);
        glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
        glPixelStorei(GL_PACK_ROW_LENGTH, 0);
        glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
        glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
        return;
    }
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, (GLuint)b->draw_fb);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, (GLuint)b->read_fb);
    glUseProgram((GLuint)b->program);
    for (int i = 0; i < ST_GPU_UNITS; i++) {
        glActiveTexture(GL_TEXTURE0 + (GLenum)i);
        glBindTexture(GL_TEXTURE_2D, (GLuint)b->tex[i]);
    }
    glActiveTexture((GLenum)b->active);
    glViewport(b->viewport[0], b->viewport[1], b->viewport[2], b->viewport[3]);
    glBindVertexArray((GLuint)b->vao);
    glBindBuffer(GL_ARRAY_BUFFER, (GLuint)b->array_buffer);
    glPixelStorei(GL_PACK_ALIGNMENT, b->pack_align);
    glPixelStorei(GL_UNPACK_ALIGNMENT, b->unpack_align);
    glPixelStorei(GL_PACK_ROW_LENGTH, b->pack_rows);
    glPixelStorei(GL_UNPACK_ROW_LENGTH, b->unpack_rows);
    glBindBuffer(GL_PIXEL_PACK_BUFFER, (GLuint)b->pack_buffer);
    set_enabled(GL_BLEND, b->blend);
    set_enabled(GL_DEPTH_TEST, b->depth);
    set_enabled(GL_SCISSOR_TEST, b->scissor);
}

int st_gpu_draw_rects(st_gpu *g, const st_rect *r, int n)
{
    size_t need = (size_t)n * 12;
    if (need > g->verts_cap) {
        float *v = st_realloc(g->verts, need * sizeof(float));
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
    return ST_OK;
}

void st_gpu_timer_begin(st_gpu *g, st_gpu_timer *t)
{
    t->query = 0;
    if (g->info.timer_queries) {
        glGenQueries(1, &t->query);
        glBeginQuery(GL_TIME_ELAPSED, t->query);
    }
    t->t0 = (1e3 * st_seconds());
}

double st_gpu_timer_end(st_gpu *g, st_gpu_timer *t, bool *timed)
{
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
        ms = (1e3 * st_seconds()) - t->t0;
    }
    if (timed)
        *timed = g->info.timer_queries;
    return ms;
}

void st_gpu_lap_begin(st_gpu *g, st_gpu_laps *l)
{
    l->running = g->info.timer_queries && l->count < ST_GPU_LAPS;
    if (!l->running)
        return;
    unsigned *q = &l->query[(l->first + l->count) % ST_GPU_LAPS];
    if (!*q)
        glGenQueries(1, q);
    glBeginQuery(GL_TIME_ELAPSED, *q);
}

void st_gpu_lap_end(st_gpu_laps *l, double weight)
{
    if (!l->running)
        return;
    glEndQuery(GL_TIME_ELAPSED);
    l->weight[(l->first + l->count) % ST_GPU_LAPS] = weight;
    l->count++;
    l->running = false;
}

/* The oldest lap's result, waiting for it only with `wait`. */
static bool lap_take(st_gpu_laps *l, bool wait, double *ms, double *weight)
{
    if (!l->count)
        return false;
    unsigned q = l->query[l->first];
    GLint ready = 1;
    if (!wait)
        glGetQueryObjectiv(q, GL_QUERY_RESULT_AVAILABLE, &ready);
    if (!ready)
        return false;
    GLuint64 ns = 0;
    glGetQueryObjectui64v(q, GL_QUERY_RESULT, &ns);
    *ms = (double)ns * 1e-6;
    *weight = l->weight[l->first];
    l->first = (l->first + 1) % ST_GPU_LAPS;
    l->count--;
    return true;
}

bool st_gpu_lap_done(st_gpu_laps *l, double *ms, double *weight)
{
    return lap_take(l, false, ms, weight);
}

double st_gpu_laps_wait(st_gpu_laps *l)
{
    double sum = 0.0, ms, w;
    while (lap_take(l, true, &ms, &w))
        sum += ms;
    return sum;
}

void st_gpu_laps_free(st_gpu_laps *l)
{
    for (int i = 0; i < ST_GPU_LAPS; i++)
        if (l->query[i])
            glDeleteQueries(1, &l->query[i]);
    memset(l, 0, sizeof *l);
}

int st_gpu_draw_region(st_gpu *g, st_rect r, double *gpu_ms)
{
    st_gpu_timer t;
    if (gpu_ms)
        st_gpu_timer_begin(g, &t);
    int rc = ST_OK;
    for (int y = r.y0; y < r.y1 && !rc; y += 128) {
        st_rect band = {r.x0, y, r.x1, y + 128 < r.y1 ? y + 128 : r.y1};
        rc = st_gpu_draw_rects(g, &band, 1);
    }
    if (gpu_ms)
        *gpu_ms = st_gpu_timer_end(g, &t, NULL);
    return rc;
}

int st_gpu_draw_bands(st_gpu *g, int w, int h, double *gpu_ms)
{
    return st_gpu_draw_region(g, (st_rect){0, 0, w, h}, gpu_ms);
}

void st_gpu_preserving(st_gpu *g, void (*fn)(void *user), void *user)
{
    /* kept whatever st_gpu_keep_state says: the state may be a build's own */
    st_gpu_binds b = {.kept = true};
    save_state(&b);
    fn(user);
    st_gpu_binds_restore(g, &b);
}
