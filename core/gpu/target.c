/* Render targets: a texture (or two) and a framebuffer, checked once. */
#include <glad/gl.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gpu/gpu_internal.h"
#include "alloc.h"
#include "result.h"

static const GLenum internal_formats[] = {GL_RGBA8, GL_RGBA32F, GL_RG32F, GL_R32F};
static const GLenum layouts[] = {GL_RGBA, GL_RGBA, GL_RG, GL_RED};
static const GLenum types[] = {GL_UNSIGNED_BYTE, GL_FLOAT, GL_FLOAT, GL_FLOAT};
static const char *const format_names[] = {"RGBA8", "RGBA32F", "RG32F", "R32F"};
static const size_t texel_bytes[] = {4, 16, 8, 4};

st_rect st_gpu_page_rect(const st_gpu_target *t, int i)
{
    if (t->pages == 1)
        return (st_rect){0, 0, t->w, t->h};
    int px = i % 2, py = i / 2;
    return (st_rect){px ? t->sx : 0, py ? t->sy : 0, px ? t->w : t->sx, py ? t->h : t->sy};
}

/* Makes texture `tex` of w x h in format f, attached to the bound
 * framebuffer as colour attachment `i`. */
static void make_texture(unsigned tex, int w, int h, st_gpu_format f, int i)
{
    glBindTexture(GL_TEXTURE_2D, tex);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
    /* fewer than four channels read as a canonical texel: the absent ones
     * are 0 (the default would make alpha 1) */
    if (f == ST_GPU_R32F || f == ST_GPU_RG32F) {
        static const GLint swz[2][4] = {{GL_RED, GL_GREEN, GL_ZERO, GL_ZERO},
                                        {GL_RED, GL_ZERO, GL_ZERO, GL_ZERO}};
        glTexParameteriv(GL_TEXTURE_2D, GL_TEXTURE_SWIZZLE_RGBA, swz[f == ST_GPU_R32F]);
    }
    glTexImage2D(GL_TEXTURE_2D, 0, (GLint)internal_formats[f], w, h, 0, layouts[f], types[f], NULL);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0 + (GLenum)i, GL_TEXTURE_2D, tex, 0);
}

static int target_create(st_gpu *g, const st_gpu_target_desc *d, st_gpu_target **out)
{
    *out = NULL;
    int n = d->attachments ? d->attachments : 1, pages = d->pages ? d->pages : 1;
    if (d->width < 1 || d->height < 1 || n > 2 || (unsigned)d->format > ST_GPU_R32F ||
        (pages != 1 && (pages != 4 || n != 1)))
        return st_fail(ST_ERR_ARG, "a render target of %dx%d with %d attachments in %d pages",
                       d->width, d->height, n, pages);
    int sx = pages > 1 ? (d->width + 1) / 2 : d->width, sy = pages > 1 ? (d->height + 1) / 2 : d->height;
    if (sx > g->info.max_texture_size || sy > g->info.max_texture_size)
        return st_fail(ST_ERR_LIMIT, "%s %dx%d %s texture is over this GPU's texture size (%d)",
                       st_a(d->width), d->width, d->height, format_names[d->format], g->info.max_texture_size);
    /* a big texture of a software renderer is system memory: checked as a
     * big buffer is */
    size_t bytes = (size_t)d->width * (size_t)d->height * texel_bytes[d->format] * (size_t)n;
    char what[96];
    snprintf(what, sizeof what, "%s %dx%d %s texture", st_a(d->width), d->width, d->height,
             format_names[d->format]);
    if (g->info.host_memory && bytes >= ST_BIG_BYTES && st_memory_check(bytes, what))
        return ST_ERR_NOMEM;
    st_gpu_target *t = st_calloc(1, sizeof *t);
    if (!t)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    t->gpu = g;
    t->w = d->width;
    t->h = d->height;
    t->attachments = n;
    t->pages = pages;
    t->sx = sx;
    t->sy = sy;
    t->format = d->format;
    while (glGetError() != GL_NO_ERROR) {
    }
    GLenum status = GL_FRAMEBUFFER_COMPLETE, err = GL_NO_ERROR;
    /* a page is a texture and a framebuffer of its own; one piece can have
     * two attachments */
    for (int i = 0; i < pages && status == GL_FRAMEBUFFER_COMPLETE && err == GL_NO_ERROR; i++) {
        st_rect r = st_gpu_page_rect(t, i);
        if (st_rect_empty(r))
            continue;
        glGenFramebuffers(1, &t->fbo[i]);
        glBindFramebuffer(GL_FRAMEBUFFER, t->fbo[i]);
        glGenTextures(pages > 1 ? 1 : n, &t->tex[i]);
        for (int a = 0; a < (pages > 1 ? 1 : n); a++)
            make_texture(t->tex[i + a], r.x1 - r.x0, r.y1 - r.y0, t->format, a);
        static const GLenum bufs[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
        glDrawBuffers(pages > 1 ? 1 : n, bufs);
        status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
        err = glGetError();
    }
    /* any error leaves pages unmade: the target is not made either */
    if (status != GL_FRAMEBUFFER_COMPLETE || err != GL_NO_ERROR) {
        st_gpu_target_destroy(&t);
        return st_fail(err == GL_OUT_OF_MEMORY ? ST_ERR_NOMEM : ST_ERR_UNSUPPORTED,
                       "the GPU cannot render into %s %dx%d %s texture%s (%s)", st_a(d->width), d->width,
                       d->height, format_names[d->format], pages > 1 ? " in 4 pages" : "",
                       err == GL_OUT_OF_MEMORY       ? "out of GPU memory"
                       : status != GL_FRAMEBUFFER_COMPLETE ? "incomplete framebuffer"
                                                           : "a GL error");
    }
    *out = t;
    return ST_OK;
}

int st_gpu_target_create(st_gpu *g, const st_gpu_target_desc *d, st_gpu_target **out)
{
    st_gpu_binds b;
    st_gpu_binds_save(g, &b);
    int rc = target_create(g, d, out);
    st_gpu_binds_restore(g, &b);
    return rc;
}

st_gpu_target *st_gpu_target_share(st_gpu_target *t)
{
    t->sharers++;
    return t;
}

void st_gpu_target_destroy(st_gpu_target **tp)
{
    if (!tp || !*tp)
        return;
    st_gpu_target *t = *tp;
    if (t->sharers > 0) {
        t->sharers--;
        *tp = NULL;
        return;
    }
    for (int i = 0; i < 4; i++) {
        if (t->fbo[i])
            glDeleteFramebuffers(1, &t->fbo[i]);
        if (t->tex[i])
            glDeleteTextures(1, &t->tex[i]);
    }
    free(t);
    *tp = NULL;
}

/* The channels of a target's texture. */
static int target_channels(const st_gpu_target *t)
{
    return t->format == ST_GPU_R32F ? 1 : t->format == ST_GPU_RG32F ? 2 : 4;
}

size_t st_gpu_target_bytes(const st_gpu_target *t)
{
    if (!t)
        return 0;
    return (size_t)t->w * (size_t)t->h * texel_bytes[t->format] * (size_t)t->attachments;
}

static const GLenum channel_layouts[5] = {0, GL_RED, GL_RG, 0, GL_RGBA}; /* by channels */

/* Writes rect r of `src` (ch floats a texel, `stride` texels a row, from r's
 * corner) into texture `tex` at (x, y) in the target's tc channels, more
 * than ch, a band of rows at a time through one buffer; absent channels are
 * 0. */
static int upload_bands(unsigned tex, int x, int y, st_rect r, const float *src, int stride,
                        int ch, int tc)
{
    int w = r.x1 - r.x0, rows = 64;
    float *band = st_malloc((size_t)w * (size_t)rows * (size_t)tc * sizeof *band);
    if (!band)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    glBindTexture(GL_TEXTURE_2D, tex);
    for (int y0 = r.y0; y0 < r.y1; y0 += rows) {
        int n = r.y1 - y0 < rows ? r.y1 - y0 : rows;
        for (int j = 0; j < n; j++) {
            const float *row = src + (size_t)(y0 - r.y0 + j) * (size_t)stride * (size_t)ch;
            float *o = band + (size_t)j * (size_t)w * (size_t)tc;
            for (int i = 0; i < w; i++) {
                float v[4];
                st_texels_get(row, ch, (size_t)i, v);
                memcpy(o + (size_t)i * (size_t)tc, v, (size_t)tc * sizeof(float));
            }
        }
        glTexSubImage2D(GL_TEXTURE_2D, 0, x, y + (y0 - r.y0), w, n, channel_layouts[tc], GL_FLOAT,
                        band);
    }
    free(band);
    return ST_OK;
}

int st_gpu_target_upload(st_gpu_target *t, st_rect r, const float *src, int stride, int ch)
{
    /* within a public call, whose save keeps the caller's row length */
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
    int rc = ST_OK, tc = target_channels(t);
    for (int i = 0; i < t->pages && !rc; i++) {
        /* the part of r on page i, from its own corner of src */
        st_rect page = st_gpu_page_rect(t, i), s = st_rect_meet(r, page);
        if (st_rect_empty(s))
            continue;
        const float *from =
            src + ((size_t)(s.y0 - r.y0) * (size_t)stride + (size_t)(s.x0 - r.x0)) * (size_t)ch;
        int x = s.x0 - page.x0, y = s.y0 - page.y0;
        if (ch < tc) {
            rc = upload_bands(t->tex[i], x, y, s, from, stride, ch, tc);
            continue;
        }
        /* GL keeps the channels the texture has and drops the others */
        glBindTexture(GL_TEXTURE_2D, t->tex[i]);
        glPixelStorei(GL_UNPACK_ROW_LENGTH, stride);
        glTexSubImage2D(GL_TEXTURE_2D, 0, x, y, s.x1 - s.x0, s.y1 - s.y0, channel_layouts[ch],
                        GL_FLOAT, from);
        glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
    }
    glBindTexture(GL_TEXTURE_2D, 0);
    return rc;
}

static int read_rows(st_gpu_target *t, int i, int y0, int y1, void *out, int ch);
static int read_rows_to(st_gpu_target *t, int i, int y0, int y1, void *out, unsigned pbo, int ch);

int st_gpu_target_read_rows(st_gpu_target *t, int y0, int y1, float *out, int ch)
{
    if (y0 < 0 || y1 > t->h || y0 > y1)
        return st_fail(ST_ERR_ARG, "rows %d to %d of a target of %d", y0, y1, t->h);
    int c = target_channels(t);
    int rc = read_rows(t, 0, y0, y1, out, ch < c ? ch : c);
    if (rc || c >= ch)
        return rc;
    /* read into the front of `out`; spread from the back, absent channels 0 */
    st_texels_convert(out, (size_t)t->w * (size_t)(y1 - y0), c, ch);
    return ST_OK;
}

int st_gpu_target_read_rgba(st_gpu_target *t, float *out)
{
    return st_gpu_target_read_rows(t, 0, t->h, out, 4);
}

int st_gpu_target_read(st_gpu_target *t, int i, void *out)
{
    return read_rows(t, i, 0, t->h, out, target_channels(t));
}

static int read_rows(st_gpu_target *t, int i, int y0, int y1, void *out, int ch)
{
    return read_rows_to(t, i, y0, y1, out, 0, ch);
}

int st_gpu_read_begin(st_gpu_target *t, int y0, int y1, int ch, st_gpu_read *r)
{
    st_gpu_read_drop(r);
    if (y0 < 0 || y1 > t->h || y0 > y1)
        return st_fail(ST_ERR_ARG, "rows %d to %d of a target of %d", y0, y1, t->h);
    int c = target_channels(t);
    *r = (st_gpu_read){.t = t, .y0 = y0, .y1 = y1, .ch = ch};
    glGenBuffers(1, &r->pbo);
    int rc = read_rows_to(t, 0, y0, y1, NULL, r->pbo, ch < c ? ch : c);
    if (!rc && !(r->fence = glFenceSync(GL_SYNC_GPU_COMMANDS_COMPLETE, 0)))
        rc = st_fail(ST_ERR_UNSUPPORTED, "the GPU made no fence for a read-back");
    if (rc)
        st_gpu_read_drop(r);
    else
        glFlush(); /* on its way, without waiting */
    return rc;
}

int st_gpu_read_end(st_gpu_read *r, bool wait, float *out)
{
    if (!r->fence)
        return st_fail(ST_ERR_ARG, "no read-back is running");
    GLenum s = glClientWaitSync(r->fence, wait ? GL_SYNC_FLUSH_COMMANDS_BIT : 0,
                                wait ? GL_TIMEOUT_IGNORED : 0);
    if (s == GL_TIMEOUT_EXPIRED)
        return ST_GPU_READ_LATER;
    int c = target_channels(r->t), got = r->ch < c ? r->ch : c, rc = ST_OK;
    size_t n = (size_t)r->t->w * (size_t)(r->y1 - r->y0), bytes = n * (size_t)got * sizeof(float);
    glBindBuffer(GL_PIXEL_PACK_BUFFER, r->pbo);
    const void *px = s == GL_WAIT_FAILED ? NULL
                     : glMapBufferRange(GL_PIXEL_PACK_BUFFER, 0, (GLsizeiptr)bytes, GL_MAP_READ_BIT);
    if (px) {
        memcpy(out, px, bytes);
        glUnmapBuffer(GL_PIXEL_PACK_BUFFER);
        if (got < r->ch) /* spread from the back, absent channels 0 */
            st_texels_convert(out, n, got, r->ch);
    } else {
        rc = st_fail(ST_ERR_UNSUPPORTED, "reading back a %dx%d render target failed", r->t->w,
                     r->t->h);
    }
    glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
    st_gpu_read_drop(r);
    return rc;
}

void st_gpu_read_drop(st_gpu_read *r)
{
    if (r->fence)
        glDeleteSync(r->fence);
    if (r->pbo)
        glDeleteBuffers(1, &r->pbo);
    *r = (st_gpu_read){0};
}

/* Rows [y0, y1) of attachment i in its first ch channels (1, 2 or 4; at most
 * the target's), in the target's type: float, or bytes for RGBA8; each page
 * into its own columns of the rows: into `out`, or, where `pbo` is not 0,
 * into that pixel buffer (made big enough), from its start. */
static int read_rows_to(st_gpu_target *t, int i, int y0, int y1, void *out, unsigned pbo, int ch)
{
    size_t texel = (size_t)ch * (t->format == ST_GPU_RGBA8 ? 1 : sizeof(float));
    st_gpu_binds b;
    st_gpu_binds_save(t->gpu, &b);
    if (pbo) {
        glBindBuffer(GL_PIXEL_PACK_BUFFER, pbo);
        glBufferData(GL_PIXEL_PACK_BUFFER,
                     (GLsizeiptr)((size_t)t->w * (size_t)(y1 - y0) * texel), NULL, GL_STREAM_READ);
    }
    while (glGetError() != GL_NO_ERROR) {
    }
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glPixelStorei(GL_PACK_ROW_LENGTH, t->w);
    for (int pg = 0; pg < t->pages; pg++) {
        st_rect page = st_gpu_page_rect(t, pg), s = st_rect_meet(page, (st_rect){0, y0, t->w, y1});
        if (st_rect_empty(s))
            continue;
        glBindFramebuffer(GL_READ_FRAMEBUFFER, t->fbo[pg]);
        glReadBuffer(GL_COLOR_ATTACHMENT0 + (GLenum)i);
        size_t at = ((size_t)(s.y0 - y0) * (size_t)t->w + (size_t)s.x0) * texel;
        /* an offset into the pixel buffer, or a pointer into out */
        void *o = pbo ? (void *)(uintptr_t)at : (void *)((unsigned char *)out + at);
        glReadPixels(0, s.y0 - page.y0, s.x1 - s.x0, s.y1 - s.y0, channel_layouts[ch],
                     types[t->format], o);
        glReadBuffer(GL_COLOR_ATTACHMENT0);
    }
    glPixelStorei(GL_PACK_ROW_LENGTH, 0);
    int rc = glGetError() == GL_NO_ERROR
                 ? ST_OK
                 : st_fail(ST_ERR_UNSUPPORTED, "reading back a %dx%d render target failed", t->w,
                           t->h);
    st_gpu_binds_restore(t->gpu, &b);
    return rc;
}

/* The read framebuffer a blit found, to put back: asked of GL only where
 * the st_gpu keeps the caller's state. */
static GLint read_fb_before(const st_gpu_target *t)
{
    GLint read_fb = 0;
    if (!t->gpu->rest_state)
        glGetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &read_fb);
    return read_fb;
}

void st_gpu_target_blit(st_gpu_target *t, int x, int y, int w, int h)
{
    GLint read_fb = read_fb_before(t);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, t->fbo[0]);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glBlitFramebuffer(0, 0, t->w, t->h, x, y, x + w, y + h, GL_COLOR_BUFFER_BIT, GL_LINEAR);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, (GLuint)read_fb);
}

void st_gpu_target_bind(st_gpu_target *t)
{
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, t->fbo[0]);
    glViewport(0, 0, t->w, t->h);
}

void st_gpu_target_blit_part(st_gpu_target *t, st_rect src, int x, int y)
{
    GLint read_fb = read_fb_before(t);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, t->fbo[0]);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glBlitFramebuffer(src.x0, src.y0, src.x1, src.y1, x + src.x0, y + src.y0, x + src.x1,
                      y + src.y1, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, (GLuint)read_fb);
}

int st_gpu_target_draw_rects(st_gpu *g, st_gpu_target *t, const st_rect *r, int n, int size_loc,
                             int origin_loc)
{
    st_rect *on = st_malloc((size_t)(n > 0 ? n : 1) * sizeof *on);
    if (!on)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    int rc = ST_OK;
    for (int pg = 0; pg < t->pages && !rc; pg++) {
        st_rect page = st_gpu_page_rect(t, pg);
        int m = 0;
        for (int i = 0; i < n; i++) {
            st_rect s = st_rect_meet(r[i], page);
            if (!st_rect_empty(s))
                on[m++] = (st_rect){s.x0 - page.x0, s.y0 - page.y0, s.x1 - page.x0, s.y1 - page.y0};
        }
        if (!m)
            continue;
        glBindFramebuffer(GL_FRAMEBUFFER, t->fbo[pg]);
        glViewport(0, 0, page.x1 - page.x0, page.y1 - page.y0);
        glUniform2f(size_loc, (float)(page.x1 - page.x0), (float)(page.y1 - page.y0));
        glUniform2i(origin_loc, page.x0, page.y0);
        rc = st_gpu_draw_rects(g, on, m);
    }
    free(on);
    return rc;
}
