/* The ray search on the GPU: the program variants, the pyramid's bindings,
 * and the pinned trace of a grid of rays. */
#include <glad/gl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gpu/gpu_internal.h"
#include "gpu/shader.h"
#include "result.h"

/* The program variant of a pyramid: 0..3 (no atlas; an atlas of 4, 2 or 1
 * channels), +4 for the smooth model, +8 with level 0 in pages, +16 with the
 * smooth model's map copy in pages. */
static int search_variant(const st_gpu_pyramid *p)
{
    int v = !p->atlas ? 0 : p->channels == 4 ? 1 : p->channels == 2 ? 2 : 3;
    return v + (p->desc.surface == ST_SURFACE_SMOOTH ? 4 : 0) + (p->lv[0]->pages > 1 ? 8 : 0) +
           (p->map && p->map->pages > 1 ? 16 : 0);
}

void st_gpu_search_defines(const st_gpu_pyramid *p, char *out, size_t n)
{
    st_gpu_search_variant_defines(search_variant(p), out, n);
}

void st_gpu_each_program(void (*fn)(const char *vert, const char *frag, const char *defines,
                                    void *user),
                         void *user)
{
    static const char *const paged[] = {ST_FRAG_REDUCE_GAP, ST_FRAG_REDUCE_PAPER, ST_FRAG_BOUND,
                                        ST_FRAG_NORMALS};
    char def[256];
    for (int i = 0; i < 4; i++)
        for (int pages = 0; pages < 2; pages++) {
            snprintf(def, sizeof def, "%s%s", i == 3 ? ST_DEFINE_OWN_OUTPUTS : "",
                     pages ? ST_DEFINE_SRC_PAGES : "");
            fn("rect.vert", paged[i], def[0] ? def : NULL, user);
        }
    fn("rect.vert", ST_FRAG_ATLAS, NULL, user);
    fn("rect.vert", ST_FRAG_ATLAS, ST_DEFINE_ATLAS_ALL, user);
    fn("rect.vert", "accum.frag", NULL, user); /* the still view's samples (frame.c) */
    for (int v = 0; v < ST_SEARCH_VARIANTS; v++) {
        st_gpu_search_variant_defines(v, def, sizeof def - sizeof ST_DEFINE_MESH);
        fn("rect.vert", ST_FRAG_TRACE, def, user);
        fn("rect.vert", ST_FRAG_RENDER, def, user);
        /* the renderer as the engine export's material on a mesh (the
         * export itself leaves pages.glsl out: it reads no pages) */
        strcat(def, ST_DEFINE_MESH);
        fn("mesh.vert", ST_FRAG_RENDER, def, user);
    }
}

void st_gpu_search_variant_defines(int v, char *out, size_t n)
{
    static const char *const defines[4] = {
        "#define ST_CHANNELS 4\n", "#define ST_ATLAS 1\n#define ST_CHANNELS 4\n",
        "#define ST_ATLAS 1\n#define ST_CHANNELS 2\n", "#define ST_ATLAS 1\n#define ST_CHANNELS 1\n"};
    /* the leaf reads the map in the atlas's channels (all four without one) */
    static const char *const leaf[4] = {"#define ST_LEAF_CHANNELS 4\n",
                                        "#define ST_LEAF_CHANNELS 4\n",
                                        "#define ST_LEAF_CHANNELS 2\n",
                                        "#define ST_LEAF_CHANNELS 1\n"};
    bool smooth = v & 4;
    snprintf(out, n, "%s%s%s%s%s", defines[v % 4], smooth ? "#define ST_SMOOTH 1\n" : "",
             smooth ? leaf[v % 4] : "", v & 8 ? "#define ST_LV0_PAGES 1\n" : "",
             v & 16 ? "#define ST_LEAF_PAGES 1\n" : "");
}

int st_gpu_search_program(st_gpu *g, st_gpu_pyramid *p, const char *frag,
                          unsigned progs[ST_SEARCH_VARIANTS],
                          unsigned *out)
{
    (void)g;
    /* an update that failed to make the textures again leaves them
     * missing until the next one */
    if (!p->lv[0] || !p->lv[p->levels - 1] || (p->desc.surface == ST_SURFACE_SMOOTH && !p->map))
        return st_fail(ST_ERR_NOMEM, "the GPU pyramid's textures are missing: making them again "
                       "failed (out of memory)");
    int v = search_variant(p);
    if (!progs[v]) {
        char def[256];
        st_gpu_search_defines(p, def, sizeof def);
        int rc = st_shader_program("rect.vert", frag, def, &progs[v]);
        if (rc)
            return rc;
    }
    *out = progs[v];
    return ST_OK;
}

void st_gpu_set_search_uniforms(st_gpu *g, unsigned prog, const st_trace_opts *o)
{
    glUniform1i(st_gpu_uniform(g, prog, "u_method"), (int)o->method);
    glUniform1i(st_gpu_uniform(g, prog, "u_cap"),
                o->max_iter > 0 ? o->max_iter : ST_TRACE_DEFAULT_CAP);
    glUniform1i(st_gpu_uniform(g, prog, "u_linear"), st_trace_linear(o));
    glUniform1i(st_gpu_uniform(g, prog, "u_binary"), st_trace_binary(o));
}

static int trace_grid(st_gpu *g, st_gpu_pyramid *p, const st_trace_opts *opts, const float dir[3],
                      float start, int gw, int gh, float *hits, double *gpu_ms)
{
    GLuint prog;
    int rc = st_gpu_search_program(g, p, ST_FRAG_TRACE, g->prog_trace, &prog);
    st_gpu_target *t = NULL;
    st_gpu_target_desc d = {.width = gw, .height = gh, .format = ST_GPU_RGBA32F};
    if (!rc)
        rc = st_gpu_target_create(g, &d, &t);
    if (!rc) {
        glBindFramebuffer(GL_FRAMEBUFFER, t->fbo[0]);
        glUseProgram(prog);
        st_gpu_bind_pyramid(p, prog);
        glUniform2i(st_gpu_uniform(g, prog, "u_grid"), gw, gh);
        glUniform3f(st_gpu_uniform(g, prog, "u_dir"), dir[0], dir[1], dir[2]);
        glUniform1f(st_gpu_uniform(g, prog, "u_start"), start);
        st_gpu_set_search_uniforms(g, prog, opts);
        glUniform2f(st_gpu_uniform(g, prog, "u_size"), (float)gw, (float)gh);
        glViewport(0, 0, gw, gh);
        rc = st_gpu_draw_bands(g, gw, gh, gpu_ms);
    }
    if (!rc)
        rc = st_gpu_target_read(t, 0, hits);
    st_gpu_target_destroy(&t);
    return rc;
}

int st_gpu_trace_grid(st_gpu *g, st_gpu_pyramid *p, const st_trace_opts *opts, const float dir[3],
                      float start, int gw, int gh, float *hits, st_trace_stats *stats,
                      double *gpu_ms)
{
    if (opts->method == ST_METHOD_EXACT)
        return st_fail(ST_ERR_ARG, "the exact walk runs in double precision, on the CPU only");
    int need = st_method_reduce(opts->method);
    if (need >= 0 && need != (int)p->desc.reduce)
        return st_fail(ST_ERR_ARG, "method %s needs the %s pyramid", st_method_name(opts->method),
                       st_reduce_name((st_reduce)need));
    if (opts->surface != p->desc.surface)
        return st_fail(ST_ERR_ARG, "a %s trace needs the %s model's pyramid",
                       st_surface_name(opts->surface), st_surface_name(opts->surface));
    st_gpu_binds b;
    st_gpu_binds_save(g, &b);
    int rc = trace_grid(g, p, opts, dir, start, gw, gh, hits, gpu_ms);
    st_gpu_binds_restore(g, &b);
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
