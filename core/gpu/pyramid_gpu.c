/* The Max-Min pyramid on the GPU: level textures, the search atlas, full and
 * incremental rebuilds by render-to-texture, and read-back. */
#include <glad/gl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gpu/gpu_internal.h"
#include "gpu/shader.h"
#include "alloc.h"
#include "progress.h"
#include "result.h"

/* The format of a texture of 1, 2 or 4 channels. */
static const st_gpu_format texture_formats[5] = {0, ST_GPU_R32F, ST_GPU_RG32F, 0, ST_GPU_RGBA32F};

void st_gpu_pyramid_destroy(st_gpu_pyramid **pp)
{
    if (!pp || !*pp)
        return;
    st_gpu_pyramid *p = *pp;
    if (p->partner)
        p->partner->partner = NULL;
    for (int k = 0; k < p->levels; k++)
        st_gpu_target_destroy(&p->lv[k]);
    st_gpu_target_destroy(&p->atlas);
    st_gpu_target_destroy(&p->map);
    free(p);
    *pp = NULL;
}

void st_gpu_pyramid_get_info(const st_gpu_pyramid *p, st_gpu_pyramid_info *out)
{
    out->levels = p->levels;
    out->atlas = p->atlas != NULL;
    out->store = st_gpu_pyramid_store(p);
    out->channels = p->atlas ? p->channels : out->store; /* without an atlas: the level textures */
    out->texels = p->texels;
    out->pages = p->lv[0] ? p->lv[0]->pages : 1;
    st_gpu_target *t = st_gpu_pyramid_texels(p);
    out->texel_pages = t ? t->pages : 1;
}

/* The reduce program for reading `src`, made the first time it is asked
 * for, in use, with its sampler set. */
static int use_reduce_program(st_gpu *g, st_reduce r, const st_gpu_target *src, GLuint *out)
{
    unsigned paged = src->pages > 1;
    unsigned *prog = &g->reduce[r][paged].prog;
    if (!*prog) {
        int rc = st_shader_program(
            "rect.vert",
            r == ST_REDUCE_GAP ? ST_FRAG_REDUCE_GAP : ST_FRAG_REDUCE_PAPER,
            st_gpu_src_defines(src), prog);
        if (rc)
            return rc;
        g->reduce[r][paged].size = st_gpu_uniform(g, *prog, "u_size");
        g->reduce[r][paged].src_size = st_gpu_uniform(g, *prog, "u_src_size");
        glUseProgram(*prog);
        glUniform1i(st_gpu_uniform(g, *prog, "u_src"), 0); /* kept by the program */
    }
    glUseProgram(*prog);
    *out = *prog;
    return ST_OK;
}

/* Uploads texels of the map: into level 0 (columns), or into the map copy
 * the bounds are computed from (smooth). */
static int upload_rect(st_gpu_pyramid *p, const st_map *m, st_rect r)
{
    return st_gpu_target_upload(st_gpu_pyramid_texels(p), r,
                                m->px + ((size_t)r.y0 * (size_t)m->w + (size_t)r.x0) * (size_t)m->ch,
                                m->w, m->ch);
}

/* Draws atlas.frag over rects of level k into its place in the atlas: the
 * texels in the channels the search needs, or all four for a 4-channel
 * atlas. */
static int compact(st_gpu_pyramid *p, int k, const st_rect *r, int n)
{
    st_gpu *g = p->gpu;
    st_gpu_target *src = p->lv[k], *dst = p->atlas;
    int ox = p->ax[k], oy = p->ay[k];
    bool all = p->channels == 4;
    unsigned *prog = &g->prog_atlas[all];
    if (!*prog) {
        int rc = st_shader_program("rect.vert", ST_FRAG_ATLAS, all ? ST_DEFINE_ATLAS_ALL : NULL,
                                   prog);
        if (rc)
            return rc;
    }
    st_rect *moved = st_malloc((size_t)n * sizeof *moved);
    if (!moved)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    for (int i = 0; i < n; i++)
        moved[i] = (st_rect){r[i].x0 + ox, r[i].y0 + oy, r[i].x1 + ox, r[i].y1 + oy};
    glUseProgram(*prog);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, src->tex[0]);
    glUniform1i(st_gpu_uniform(g, *prog, "u_src"), 0);
    glUniform2i(st_gpu_uniform(g, *prog, "u_off"), ox, oy);
    glUniform2f(st_gpu_uniform(g, *prog, "u_size"), (float)dst->w, (float)dst->h);
    glBindFramebuffer(GL_FRAMEBUFFER, dst->fbo[0]);
    glViewport(0, 0, dst->w, dst->h);
    int rc = st_gpu_draw_rects(g, moved, n);
    free(moved);
    glBindTexture(GL_TEXTURE_2D, 0);
    return rc;
}

/* Copies rects of level k (or all of it) from its texture into the atlas:
 * a plain copy for 4 channels from a 4-channel texture, a pass of atlas.frag
 * otherwise (a copy would make an absent alpha 1). Leaves the program,
 * framebuffer and texture bindings changed (callers restore them). */
static int copy_to_atlas(st_gpu_pyramid *p, int k, const st_rect *r, int n)
{
    st_rect whole = {0, 0, p->w[k], p->h[k]};
    if (!r) {
        r = &whole;
        n = 1;
    }
    if (!p->atlas)
        return ST_OK;
    if (p->channels == 4 && p->lv[k]->format == ST_GPU_RGBA32F) {
        glBindFramebuffer(GL_READ_FRAMEBUFFER, p->lv[k]->fbo[0]);
        glReadBuffer(GL_COLOR_ATTACHMENT0);
        glActiveTexture(GL_TEXTURE0);
        glBindTexture(GL_TEXTURE_2D, p->atlas->tex[0]);
        for (int i = 0; i < n; i++)
            glCopyTexSubImage2D(GL_TEXTURE_2D, 0, p->ax[k] + r[i].x0, p->ay[k] + r[i].y0, r[i].x0,
                                r[i].y0, r[i].x1 - r[i].x0, r[i].y1 - r[i].y0);
        glBindTexture(GL_TEXTURE_2D, 0);
        return ST_OK;
    }
    return compact(p, k, r, n);
}

/* The smooth model's level 0: the footprint bounds of rects (or the whole
 * map), computed by bound.frag from the map copy, page by page where level 0
 * is in pages. */
static int bounds_pass(st_gpu_pyramid *p, const st_rect *r, int n)
{
    st_gpu *g = p->gpu;
    st_rect whole = {0, 0, p->w[0], p->h[0]};
    if (!r) {
        r = &whole;
        n = 1;
    }
    unsigned *prog = &g->prog_bound[p->map->pages > 1];
    if (!*prog) {
        int rc = st_shader_program("rect.vert", ST_FRAG_BOUND,
                                   st_gpu_src_defines(p->map), prog);
        if (rc)
            return rc;
    }
    glUseProgram(*prog);
    st_gpu_bind_pages(g, p->map, *prog, "u_src", ST_UNIT_SRC_PAGES);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, p->map->tex[0]);
    glUniform1i(st_gpu_uniform(g, *prog, "u_src"), 0);
    glUniform2i(st_gpu_uniform(g, *prog, "u_map"), p->w[0], p->h[0]);
    int rc = st_gpu_target_draw_rects(g, p->lv[0], r, n, st_gpu_uniform(g, *prog, "u_size"),
                                      st_gpu_uniform(g, *prog, "u_origin"));
    glBindTexture(GL_TEXTURE_2D, 0);
    return rc;
}

/* The atlas's place for each level: level 0 at the origin and the others
 * in a column to its right, or in a row under it, whichever fits the GPU's
 * texture size; false without room for either. */
static bool atlas_layout(st_gpu_pyramid *p)
{
    int max = p->gpu->info.max_texture_size, col_h = 0, row_w = 0;
    for (int k = 1; k < p->levels; k++) {
        col_h += p->h[k];
        row_w += p->w[k];
    }
    int w1 = p->levels > 1 ? p->w[1] : 0, h1 = p->levels > 1 ? p->h[1] : 0;
    bool column = p->w[0] + w1 <= max && (col_h > p->h[0] ? col_h : p->h[0]) <= max;
    bool row = !column && p->h[0] + h1 <= max && (row_w > p->w[0] ? row_w : p->w[0]) <= max;
    if (!column && !row)
        return false;
    int at = 0;
    for (int k = 0; k < p->levels; k++) {
        p->ax[k] = k == 0 ? 0 : column ? p->w[0] : at;
        p->ay[k] = k == 0 ? 0 : column ? at : p->h[0];
        if (k > 0)
            at += column ? p->h[k] : p->w[k];
    }
    p->aw = column ? p->w[0] + w1 : (row_w > p->w[0] ? row_w : p->w[0]);
    p->ah = column ? (col_h > p->h[0] ? col_h : p->h[0]) : p->h[0] + h1;
    return true;
}

/* Without room, when the descriptor asks or with level 0 in pages, there is
 * no atlas, and the search reads the levels. */
static int make_atlas(st_gpu_pyramid *p)
{
    if (p->desc.no_atlas || p->lv[0]->pages > 1 || !atlas_layout(p))
        return ST_OK;
    st_gpu_target_desc d = {.width = p->aw, .height = p->ah, .format = texture_formats[p->channels]};
    int rc = st_gpu_target_create(p->gpu, &d, &p->atlas);
    if (rc == ST_ERR_NOMEM || rc == ST_ERR_UNSUPPORTED) {
        p->atlas = NULL; /* too big for this GPU: search the level textures */
        return ST_OK;
    }
    return rc;
}

void st_gpu_bind_pyramid(st_gpu_pyramid *p, unsigned prog)
{
    st_gpu *g = p->gpu;
    GLint units[ST_LEVELS], lsize[2 * ST_LEVELS], off[2 * ST_LEVELS];
    for (int k = 0; k < ST_LEVELS; k++) {
        int kk = k < p->levels ? k : 0;
        units[k] = kk;
        lsize[2 * k] = p->w[kk];
        lsize[2 * k + 1] = p->h[kk];
        off[2 * k] = p->ax[kk];
        off[2 * k + 1] = p->ay[kk];
    }
    if (p->map) {
        glActiveTexture(GL_TEXTURE0 + ST_LEVELS);
        glBindTexture(GL_TEXTURE_2D, p->map->tex[0]);
        glUniform1i(st_gpu_uniform(g, prog, "u_leaf"), ST_LEVELS);
        st_gpu_bind_pages(g, p->map, prog, "u_leaf", ST_UNIT_LEAF_PAGES);
    }
    st_gpu_bind_pages(g, p->lv[0], prog, "u_lv0", ST_UNIT_LV0_PAGES);
    if (p->atlas) {
        glActiveTexture(GL_TEXTURE0);
        glBindTexture(GL_TEXTURE_2D, p->atlas->tex[0]);
        glUniform1i(st_gpu_uniform(g, prog, "u_atlas"), 0);
        glUniform2iv(st_gpu_uniform(g, prog, "u_off"), ST_LEVELS, off);
    } else {
        for (int k = 0; k < p->levels; k++) {
            glActiveTexture(GL_TEXTURE0 + (GLenum)k);
            glBindTexture(GL_TEXTURE_2D, p->lv[k]->tex[0]);
        }
        glUniform1iv(st_gpu_uniform(g, prog, "u_lv"), ST_LEVELS, units);
    }
    glUniform2iv(st_gpu_uniform(g, prog, "u_lsize"), ST_LEVELS, lsize);
    glUniform1i(st_gpu_uniform(g, prog, "u_levels"), p->levels);
    glUniform2i(st_gpu_uniform(g, prog, "u_map"), p->w[0], p->h[0]);
}

/* Runs levels 1..top over rects, or over whole levels when rects is NULL,
 * copying each into the atlas. */
static int reduce_levels(st_gpu_pyramid *p, const st_level_rects *rects, int top,
                         st_gpu_rebuild_info *info)
{
    st_gpu *g = p->gpu;
    int rc = ST_OK;
    for (int k = 1; k <= top && k < p->levels && !rc; k++) {
        st_rect whole = {0, 0, p->w[k], p->h[k]};
        const st_rect *r = rects ? rects[k].r : &whole;
        int n = rects ? rects[k].n : 1;
        if (n == 0)
            continue;
        GLuint prog; /* again each level: the atlas copy uses its own */
        rc = use_reduce_program(g, p->desc.reduce, p->lv[k - 1], &prog);
        if (rc)
            break;
        unsigned paged = p->lv[k - 1]->pages > 1;
        glUniform2f(g->reduce[p->desc.reduce][paged].size, (float)p->w[k], (float)p->h[k]);
        glUniform2i(g->reduce[p->desc.reduce][paged].src_size, p->w[k - 1], p->h[k - 1]);
        glBindFramebuffer(GL_FRAMEBUFFER, p->lv[k]->fbo[0]);
        glViewport(0, 0, p->w[k], p->h[k]);
        st_gpu_bind_pages(g, p->lv[k - 1], prog, "u_src", ST_UNIT_SRC_PAGES);
        glBindTexture(GL_TEXTURE_2D, p->lv[k - 1]->tex[0]);
        rc = st_gpu_draw_rects(g, r, n);
        if (!rc)
            rc = copy_to_atlas(p, k, rects ? r : NULL, n);
        info->passes++;
        for (int i = 0; i < n; i++)
            info->texels_reduced += (size_t)(r[i].x1 - r[i].x0) * (size_t)(r[i].y1 - r[i].y0);
    }
    return rc;
}

/* What the texels of rect r need, found in one pass over them: the
 * channels the search reads (`channels`) and those of the texture the texels
 * go to (`texels`, st_gpu_pyramid.texels). */
typedef struct texel_needs {
    int channels, texels;
} texel_needs;

/* The needs of texels that take c channels (map.h). */
static texel_needs needs_of(int c, const st_gpu_pyramid_desc *d)
{
    const texel_needs all = {4, 4};
    if (d->full || c == 4)
        return all;
    /* the gap pyramid of one-block texels can have two blocks, and so can the
     * footprint bounds of one-block texels; the hull (2 channels) is used only
     * where the descriptor allows it */
    int need = c == 2 && (d->reduce == ST_REDUCE_GAP || d->surface == ST_SURFACE_SMOOTH) &&
                       !d->display
                   ? 4
                   : c;
    return (texel_needs){need, c};
}

static texel_needs texels_need(const st_map *m, st_rect r, const st_gpu_pyramid_desc *d)
{
    if (d->full)
        return needs_of(4, d);
    /* the channels the texels need (map.h), up to what the map stores */
    if (r.x0 == 0 && r.y0 == 0 && r.x1 == m->w && r.y1 == m->h)
        return needs_of(st_map_channels_needed(m), d);
    int c = 1;
    for (int y = r.y0; y < r.y1 && c < m->ch; y++)
        for (int x = r.x0; x < r.x1 && c < m->ch; x++) {
            float t[4];
            st_map_get(m, x, y, t);
            int n = st_texel_channels(t);
            c = n > c ? n : c;
        }
    return needs_of(c, d);
}

static size_t level_bytes(const st_gpu_pyramid *p, int k, int ch)
{
    return (size_t)p->w[k] * (size_t)p->h[k] * (size_t)ch * sizeof(float);
}

/* Whether level k (or the map copy) in ch channels is made in pages from
 * the start: over the texture limit, or wider or taller than the GPU's
 * largest texture. */
static bool starts_in_pages(const st_gpu_pyramid *p, int k, int ch)
{
    size_t limit = p->gpu->texture_limit;
    int max = p->gpu->info.max_texture_size;
    return (limit && level_bytes(p, k, ch) > limit) || p->w[k] > max || p->h[k] > max;
}

/* Whether q can be the partner of a pyramid of d over m. */
static bool can_partner(const st_gpu_pyramid *q, const st_gpu_pyramid_desc *d, const st_map *m)
{
    return q && !q->partner && q->desc.surface == d->surface && q->w[0] == m->w &&
           q->h[0] == m->h;
}

/* The partner's texture that `slot` (level 0 or the map copy of p) can
 * share: the same texels in the same format; NULL if none. */
static st_gpu_target *shareable(const st_gpu_pyramid *p, st_gpu_target *const *slot,
                                st_gpu_format f)
{
    const st_gpu_pyramid *q = p->partner;
    st_gpu_target *t = !q ? NULL : slot == &p->map ? q->map : slot == &p->lv[0] ? q->lv[0] : NULL;
    return t && t->format == f ? t : NULL;
}

/* Creates level k's texture in *slot (or the smooth model's map copy), or
 * shares the partner's where it can: the texture the texels go to in
 * p->texels channels, the others in st_gpu_pyramid_store's. */
static int make_level(st_gpu_pyramid *p, int k, st_gpu_target **slot)
{
    bool texels = slot == &p->map || (slot == &p->lv[0] && p->desc.surface == ST_SURFACE_COLUMNS);
    int ch = texels ? p->texels : st_gpu_pyramid_store(p);
    st_gpu_target *same = shareable(p, slot, texture_formats[ch]);
    if (same) {
        *slot = st_gpu_target_share(same);
        return ST_OK;
    }
    bool big = starts_in_pages(p, k, ch);
    st_gpu_target_desc d = {.width = p->w[k], .height = p->h[k], .format = texture_formats[ch],
                            .pages = k == 0 && big ? 4 : 1};
    int rc = st_gpu_target_create(p->gpu, &d, slot);
    /* a level-0 texture the driver refuses in one piece is made in pages
     * (the levels above are a quarter of it or less) */
    if ((rc == ST_ERR_NOMEM || rc == ST_ERR_UNSUPPORTED) && k == 0 && d.pages == 1) {
        d.pages = 4;
        rc = st_gpu_target_create(p->gpu, &d, slot);
    }
    return rc;
}

/* The level textures not made yet and, for the smooth model, the map copy. */
static int make_levels(st_gpu_pyramid *p)
{
    int rc = ST_OK;
    if (p->desc.surface == ST_SURFACE_SMOOTH && !p->map)
        rc = make_level(p, 0, &p->map);
    for (int k = 0; k < p->levels && !rc; k++)
        if (!p->lv[k])
            rc = make_level(p, k, &p->lv[k]);
    return rc;
}

/* The textures not made yet: levels (and map copy), atlas. */
static int make_textures(st_gpu_pyramid *p)
{
    int rc = make_levels(p);
    if (!rc)
        rc = make_atlas(p);
    return rc;
}

static void drop_textures(st_gpu_pyramid *p)
{
    for (int k = 0; k < p->levels; k++)
        st_gpu_target_destroy(&p->lv[k]);
    st_gpu_target_destroy(&p->map);
    st_gpu_target_destroy(&p->atlas);
}

/* A step of the build's progress stage, which then waits for the GPU to
 * get there; nothing without a progress hook. The fractions are rough
 * shares of an 8192 x 8192 build on llvmpipe. */
static void build_step(double done)
{
    if (st_progress_shown()) {
        glFinish();
        st_progress_step(done);
    }
}

/* Everything from the map's texels up: level 0 (or the bounds), the atlas,
 * and the levels above. */
static int build_from_level0(st_gpu_pyramid *p, st_gpu_rebuild_info *info, bool steps,
                             bool bounds)
{
    int rc = p->map && bounds ? bounds_pass(p, NULL, 0) : ST_OK;
    if (steps)
        build_step(0.85);
    if (!rc)
        rc = copy_to_atlas(p, 0, NULL, 0);
    if (!rc)
        rc = reduce_levels(p, NULL, p->levels - 1, info);
    return rc;
}

/* After a failure past the release: the texels back from the texture they
 * were uploaded to, where memory allows (the error reported stays the
 * first one). */
static void restore_texels(st_gpu_pyramid *p, st_map *m)
{
    char why[512];
    snprintf(why, sizeof why, "%s", st_error_detail());
    size_t bytes;
    st_gpu_target *t = st_gpu_pyramid_texels(p);
    float *px = st_map_bytes(m->w, m->h, m->ch, &bytes) ? NULL : st_malloc(bytes);
    if (px && st_gpu_target_read_rows(t, 0, t->h, px, m->ch) == ST_OK)
        m->px = px;
    else
        free(px);
    st_fail(ST_OK, "%s", why);
}

/* The pyramid's shape over m: its levels' sizes and channels. */
static void plan(st_gpu_pyramid *p, const st_map *m, texel_needs need)
{
    p->channels = need.channels;
    p->texels = need.texels;
    p->levels = st_pyramid_level_count(m->w, m->h);
    for (int k = 0, w = m->w, h = m->h; k < p->levels; k++, w = (w + 1) / 2, h = (h + 1) / 2) {
        p->w[k] = w;
        p->h[k] = h;
    }
}

size_t st_gpu_pyramid_bytes(const st_gpu_pyramid *p)
{
    size_t bytes = st_gpu_target_bytes(p->map) + st_gpu_target_bytes(p->atlas);
    for (int k = 0; k < p->levels; k++)
        bytes += st_gpu_target_bytes(p->lv[k]);
    return bytes;
}

/* The bytes of the textures p would make over m for texels that take c
 * channels, without level 0 and the map copy where p's partner holds them
 * in the same format, or, with `above`, wherever (a partner made first
 * will hold them). */
static size_t planned_bytes(st_gpu_pyramid *p, const st_map *m, int c, bool above)
{
    plan(p, m, needs_of(c, &p->desc));
    int store = st_gpu_pyramid_store(p);
    bool columns = p->desc.surface == ST_SURFACE_COLUMNS;
    bool map_shared = above || shareable(p, &p->map, texture_formats[p->texels]);
    bool lv0_shared = above || shareable(p, &p->lv[0], texture_formats[columns ? p->texels : store]);
    size_t bytes = columns || map_shared ? 0 : level_bytes(p, 0, p->texels); /* the map copy */
    for (int k = lv0_shared ? 1 : 0; k < p->levels; k++)
        bytes += level_bytes(p, k, k == 0 && columns ? p->texels : store);
    if (!p->desc.no_atlas && !starts_in_pages(p, 0, columns ? p->texels : store) && atlas_layout(p))
        bytes += (size_t)p->aw * (size_t)p->ah * (size_t)p->channels * sizeof(float);
    return bytes;
}

/* With `c` > 0, the texels are known to need c channels. */
static size_t host_bytes(st_gpu *g, const st_map *m, const st_gpu_pyramid_desc *d, bool above,
                         int c_known)
{
    if (!g->info.host_memory)
        return 0;
    st_gpu_pyramid p = {.gpu = g};
    if (d)
        p.desc = *d;
    if (can_partner(p.desc.share, &p.desc, m))
        p.partner = p.desc.share; /* one way: p is not made */
    /* the texels may need fewer channels than the map stores (a map stays
     * wide after an undo), and then share nothing with a wider partner: the
     * channels they need, read from the map; while its texels are on the
     * GPU only (nothing has edited it since), the partner's, which was made
     * of it; else the most over every count they may need */
    int lo = 1, hi = m->ch;
    if (c_known > 0 || m->px)
        lo = hi = c_known > 0 ? c_known : st_map_channels_needed(m);
    else if (p.partner)
        lo = hi = p.partner->texels;
    size_t most = 0;
    for (int c = lo; c <= hi; c *= 2) {
        size_t b = planned_bytes(&p, m, c, above);
        most = b > most ? b : most;
    }
    return most;
}

size_t st_gpu_pyramid_host_bytes(st_gpu *g, const st_map *m, const st_gpu_pyramid_desc *d)
{
    return host_bytes(g, m, d, false, 0);
}

size_t st_gpu_pyramid_host_bytes_above(st_gpu *g, const st_map *m, const st_gpu_pyramid_desc *d)
{
    return host_bytes(g, m, d, true, 0);
}

/* The texture the map's texels are uploaded into is made and filled first,
 * so that `release` can free the CPU copy before the other textures exist:
 * the peak holds the map once on each side, not once plus every level. */
static int pyramid_create(st_gpu *g, st_map *m, const st_gpu_pyramid_desc *d, bool release,
                          int c, st_gpu_pyramid **out)
{
    st_gpu_pyramid *p = st_calloc(1, sizeof *p);
    if (!p)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    p->gpu = g;
    p->desc = *d;
    st_rect whole = {0, 0, m->w, m->h};
    plan(p, m, needs_of(c, d));
    p->desc.share = NULL;
    if (can_partner(d->share, d, m)) {
        p->partner = d->share;
        d->share->partner = p;
    }
    /* the texture the texels go to first: the map copy, or level 0; one
     * shared with a partner that holds the map as it is now holds them
     * already, and so does a level 0 shared beside it (the footprint
     * bounds); a partner behind the map gets them written anew, which its
     * own next update does again over what changed */
    st_gpu_target **first = d->surface == ST_SURFACE_SMOOTH ? &p->map : &p->lv[0];
    int rc = make_level(p, 0, first);
    bool uploaded = !rc && d->share_current && (*first)->sharers > 0;
    if (!rc && !uploaded)
        rc = upload_rect(p, m, whole);
    build_step(0.4);
    if (!rc) {
        if (release)
            st_map_release_texels(m);
        rc = make_textures(p);
    }
    build_step(0.6);
    st_gpu_rebuild_info info = {0};
    if (!rc)
        rc = build_from_level0(p, &info, true, !uploaded || p->lv[0]->sharers == 0);
    if (rc) {
        if (!m->px)
            restore_texels(p, m);
        st_gpu_pyramid_destroy(&p);
        return rc;
    }
    *out = p;
    return ST_OK;
}

static int pyramid_create_top(st_gpu *g, st_map *m, const st_gpu_pyramid_desc *d, bool release,
                              st_gpu_pyramid **out)
{
    *out = NULL;
    st_gpu_pyramid_desc def = {0};
    /* level 0 can be paged; level 1 is one texture */
    int max = g->info.max_texture_size;
    if ((m->w + 1) / 2 > max || (m->h + 1) / 2 > max)
        return st_fail(ST_ERR_LIMIT, "%s %dx%d map is over twice this GPU's texture size (%d)",
                       st_a(m->w), m->w, m->h, max);
    const st_gpu_pyramid_desc *desc = d ? d : &def;
    char what[96];
    snprintf(what, sizeof what, "the %s pyramid of the %s model on the GPU%s",
             desc->reduce == ST_REDUCE_GAP ? "gap" : "paper", st_surface_name(desc->surface),
             g->info.host_memory ? " (software, in system memory)" : "");
    /* the channels the texels need, read once for the check and the build */
    int c = st_map_channels_needed(m);
    int rc = st_memory_check(host_bytes(g, m, desc, false, c), what);
    if (rc)
        return rc;
    st_gpu_binds b;
    st_gpu_binds_save(g, &b);
    st_progress_begin("building the pyramid on the GPU");
    rc = pyramid_create(g, m, desc, release, c, out);
    if (!rc && st_progress_shown())
        glFinish(); /* the stage's time is then the GPU's */
    st_progress_end(!rc);
    st_gpu_binds_restore(g, &b);
    return rc;
}

int st_gpu_pyramid_create(st_gpu *g, const st_map *m, const st_gpu_pyramid_desc *d,
                          st_gpu_pyramid **out)
{
    return pyramid_create_top(g, (st_map *)m, d, false, out); /* m is only read */
}

int st_gpu_pyramid_create_releasing(st_gpu *g, st_map *m, const st_gpu_pyramid_desc *d,
                                    st_gpu_pyramid **out)
{
    return pyramid_create_top(g, m, d, true, out);
}

static int pyramid_update(st_gpu_pyramid *p, const st_map *m,
                          const st_level_rects rects[ST_MAX_LEVELS], int top, st_gpu_laps *laps,
                          st_gpu_rebuild_info *info)
{
    /* texels that need more channels than the textures hold (a stroke that
     * lifted a height field's bottom or added a second block), or textures
     * missing after a remake that failed: every texture is made again for
     * the map as it is and the whole pyramid rebuilt */
    bool remake = !p->lv[0] || !p->lv[p->levels - 1] ||
                  (p->desc.surface == ST_SURFACE_SMOOTH && !p->map);
    for (int i = 0; i < rects[0].n && !remake && p->texels < 4; i++) {
        texel_needs need = texels_need(m, rects[0].r[i], &p->desc);
        remake = need.channels > p->channels || need.texels > p->texels;
    }
    int rc = ST_OK;
    if (remake) {
        drop_textures(p);
        texel_needs need = texels_need(m, (st_rect){0, 0, m->w, m->h}, &p->desc);
        p->channels = need.channels;
        p->texels = need.texels;
        rc = make_textures(p);
    }
    st_gpu_timer timer;
    if (laps)
        st_gpu_lap_begin(p->gpu, laps);
    else
        st_gpu_timer_begin(p->gpu, &timer);
    if (remake) {
        if (!rc)
            rc = upload_rect(p, m, (st_rect){0, 0, m->w, m->h});
        if (!rc)
            rc = build_from_level0(p, info, false, true);
        /* textures made but not filled would pass for built: without them
         * the next update makes them again and builds them whole */
        if (rc)
            drop_textures(p);
    } else {
        for (int i = 0; i < rects[0].n && !rc; i++)
            rc = upload_rect(p, m, rects[0].r[i]);
        if (!rc && p->map && rects[0].n)
            rc = bounds_pass(p, rects[0].r, rects[0].n);
        if (!rc)
            rc = copy_to_atlas(p, 0, rects[0].r, rects[0].n);
        if (!rc)
            rc = reduce_levels(p, rects, top, info);
    }
    info->tiles_uploaded = (size_t)rects[0].n;
    if (laps)
        st_gpu_lap_end(laps, 0.0);
    else
        info->gpu_ms = st_gpu_timer_end(p->gpu, &timer, &info->timed);
    return rc;
}

int st_gpu_pyramid_update(st_gpu_pyramid *p, const st_map *m,
                          const st_level_rects rects[ST_MAX_LEVELS], int top,
                          st_gpu_rebuild_info *info)
{
    return st_gpu_pyramid_update_lapped(p, m, rects, top, NULL, info);
}

int st_gpu_pyramid_update_lapped(st_gpu_pyramid *p, const st_map *m,
                                 const st_level_rects rects[ST_MAX_LEVELS], int top,
                                 st_gpu_laps *laps, st_gpu_rebuild_info *info)
{
    memset(info, 0, sizeof *info);
    st_gpu_binds b;
    st_gpu_binds_save(p->gpu, &b);
    int rc = pyramid_update(p, m, rects, top, laps, info);
    st_gpu_binds_restore(p->gpu, &b);
    return rc;
}

int st_gpu_pyramid_rebuild_full(st_gpu_pyramid *p, const st_map *m, st_gpu_rebuild_info *info)
{
    memset(info, 0, sizeof *info);
    st_gpu_binds b;
    st_gpu_binds_save(p->gpu, &b);
    st_gpu_timer timer;
    st_gpu_timer_begin(p->gpu, &timer);
    int rc = upload_rect(p, m, (st_rect){0, 0, m->w, m->h});
    if (!rc)
        rc = build_from_level0(p, info, false, true);
    info->gpu_ms = st_gpu_timer_end(p->gpu, &timer, &info->timed);
    st_gpu_binds_restore(p->gpu, &b);
    return rc;
}

int st_gpu_pyramid_read_all(st_gpu_pyramid *p, st_pyramid *out, float **bounds)
{
    int rc = ST_OK;
    for (int k = 1; k < out->levels && !rc; k++)
        rc = st_gpu_pyramid_read(p, k, out->lv[k].px, out->lv[k].ch);
    if (!bounds)
        return rc;
    *bounds = NULL;
    const st_level *L = &out->lv[0];
    if (!rc && out->surface == ST_SURFACE_SMOOTH) {
        *bounds = st_malloc((size_t)L->w * (size_t)L->h * (size_t)L->ch * sizeof(float));
        rc = *bounds ? st_gpu_pyramid_read(p, 0, *bounds, L->ch)
                     : st_fail(ST_ERR_NOMEM, "out of memory for the footprint bounds");
        if (rc) {
            free(*bounds);
            *bounds = NULL;
        }
    }
    return rc;
}

int st_gpu_pyramid_read(st_gpu_pyramid *p, int k, float *out, int ch)
{
    if (k < 0 || k >= p->levels)
        return st_fail(ST_ERR_ARG, "the pyramid has no level %d", k);
    return st_gpu_target_read_rows(p->lv[k], 0, p->h[k], out, ch);
}

/* What atlas.frag keeps of texel t in c channels: R alone, or R and the
 * hull's bottom (the first c floats of `out` count). */
static void compacted(const float *t, int c, float out[4])
{
    memcpy(out, t, 4 * sizeof(float));
    if (c == 2)
        out[1] = t[2] > t[3] ? t[3] : t[1];
}

/* Compares texels [ox, ox+w) x [oy, oy+h) of a c-channel image `got` that is
 * `stride` texels wide with the texels `ref` (ref_ch channels each) as the
 * search sees them. */
static int compare_compacted(const char *what, int k, const float *got, int stride, int ox,
                             int oy, int w, int h, int c, const float *ref, int ref_ch)
{
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            float t[4], want[4];
            st_texels_get(ref, ref_ch, (size_t)y * (size_t)w + (size_t)x, t);
            compacted(t, c, want);
            const float *g = got + ((size_t)(oy + y) * (size_t)stride + (size_t)(ox + x)) * (size_t)c;
            if (memcmp(g, want, (size_t)c * sizeof(float)))
                return st_fail(ST_ERR_VALUE, "%s level %d texel (%d,%d): the GPU holds %g,%g in "
                               "%d channels, the full CPU rebuild %g,%g", what, k, x, y, g[0],
                               c > 1 ? g[1] : 0.0f, c, want[0], c > 1 ? want[1] : 0.0f);
        }
    return ST_OK;
}

/* The texels of level k of the reference: ref's own, or at level 0 of the
 * smooth model `bounds`. */
static const float *ref_texels(const st_pyramid *ref, int k, const float *bounds)
{
    return k == 0 && ref->surface == ST_SURFACE_SMOOTH ? bounds : ref->lv[k].px;
}

/* The search atlas against `ref`, level by level. */
static int compare_atlas(st_gpu_pyramid *p, const st_pyramid *ref, const float *bounds,
                         const char *what)
{
    float *buf = st_malloc((size_t)p->aw * (size_t)p->ah * (size_t)p->channels * sizeof(float));
    if (!buf)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    char atlas[96];
    snprintf(atlas, sizeof atlas, "%s atlas", what);
    int rc = st_gpu_target_read(p->atlas, 0, buf);
    for (int k = 0; k < p->levels && !rc; k++)
        rc = compare_compacted(atlas, k, buf, p->aw, p->ax[k], p->ay[k], p->w[k], p->h[k],
                               p->channels, ref_texels(ref, k, bounds), ref->lv[k].ch);
    free(buf);
    return rc;
}

int st_gpu_pyramid_compare(st_gpu_pyramid *p, const st_pyramid *ref, const st_map *m)
{
    size_t n = (size_t)p->w[0] * (size_t)p->h[0];
    const st_level *L0 = &ref->lv[0];
    /* the footprint bounds, which the CPU pyramid computes where it reads them */
    float *buf = st_malloc(n * 4 * sizeof(float));
    bool smooth = ref->surface == ST_SURFACE_SMOOTH;
    float *bounds = smooth ? st_malloc(n * (size_t)L0->ch * sizeof(float)) : NULL;
    if (!buf || (smooth && !bounds)) {
        free(buf);
        free(bounds);
        return st_fail(ST_ERR_NOMEM, "out of memory");
    }
    if (bounds)
        st_smooth_bounds(m, bounds, L0->ch);
    char what[64];
    snprintf(what, sizeof what, "the GPU %s %s pyramid's", st_surface_name(p->desc.surface),
             st_reduce_name(p->desc.reduce));
    int rc = ST_OK;
    for (int k = 0; k < p->levels && !rc; k++) {
        rc = st_gpu_pyramid_read(p, k, buf, 4);
        if (!rc)
            rc = st_level_compare(what, k, p->w[k], p->h[k], buf, 4, ref_texels(ref, k, bounds),
                                  ref->lv[k].ch);
    }
    free(buf);
    if (!rc && p->atlas)
        rc = compare_atlas(p, ref, bounds, what);
    free(bounds);
    return rc;
}

/* The smooth model's map copy, which the bound pass and the leaf test read,
 * against the map. */
static int compare_map_copy(st_gpu_pyramid *p, const st_map *m)
{
    float *buf = st_malloc((size_t)m->w * (size_t)m->h * 4 * sizeof(float));
    if (!buf)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    int rc = st_gpu_target_read_rgba(p->map, buf);
    if (!rc)
        rc = st_level_compare("the GPU map copy of the", 0, m->w, m->h, buf, 4, m->px, m->ch);
    free(buf);
    return rc;
}

int st_gpu_pyramid_check(st_gpu_pyramid *p, const st_map *m)
{
    st_pyramid *ref = NULL;
    int rc = st_pyramid_create_for(m, p->desc.surface, p->desc.reduce, &ref);
    if (!rc)
        rc = st_gpu_pyramid_compare(p, ref, m);
    if (!rc && p->map)
        rc = compare_map_copy(p, m);
    st_pyramid_destroy(&ref);
    return rc;
}
