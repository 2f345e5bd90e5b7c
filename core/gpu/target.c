/* Render targets: a texture (or two) and a framebuffer, checked once. */
#include <glad/gl.h>
#include <stdlib.h>
#include <string.h>

#include "gpu/gpu_internal.h"
#include "alloc.h"
#include "result.h"

static const GLenum internal_formats[] = {GL_RGBA8, GL_RGBA32F, GL_RG32F, GL_R32F};
static const GLenum layouts[] = {GL_RGBA, GL_RGBA, GL_RG, GL_RED};
static const GLenum types[] = {GL_UNSIGNED_BYTE, GL_FLOAT, GL_FLOAT, GL_FLOAT};
static const char *const format_names[] = {"RGBA8", "RGBA32F", "RG32F", "R32F"};

static int target_create(st_gpu *g, const st_gpu_target_desc *d, st_gpu_target **out)
{
    *out = NULL;
    int n = d->attachments ? d->attachments : 1, planes = d->planes ? d->planes : 1;
    if (d->width < 1 || d->height < 1 || n > 2 || (unsigned)d->format > ST_GPU_R32F ||
        (planes != 1 && (planes != 4 || n != 1 || d->format != ST_GPU_RGBA32F)))
        return st_fail(ST_ERR_ARG, "a render target of %dx%d with %d attachments in %d planes",
                       d->width, d->height, n, planes);
    if (d->width > g->info.max_texture_size || d->height > g->info.max_texture_size)
        return st_fail(ST_ERR_LIMIT, "a %dx%d %s texture is over this GPU's texture size (%d)",
                       d->width, d->height, format_names[d->format], g->info.max_texture_size);
    st_gpu_target *t = st_calloc(1, sizeof *t);
    if (!t)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    t->w = d->width;
    t->h = d->height;
    t->attachments = n;
    t->planes = planes;
    t->format = d->format;
    /* each plane is an R32F texture of its own, drawn as one more output */
    st_gpu_format tf = planes > 1 ? ST_GPU_R32F : t->format;
    n *= planes;
    while (glGetError() != GL_NO_ERROR) {
    }
    glGenTextures(n, t->tex);
    glGenFramebuffers(1, &t->fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, t->fbo);
    for (int i = 0; i < n; i++) {
        glBindTexture(GL_TEXTURE_2D, t->tex[i]);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
        /* fewer than four channels read as a canonical texel: the absent ones
         * are 0 (the default would make alpha 1) */
        if (tf == ST_GPU_R32F || tf == ST_GPU_RG32F) {
            static const GLint swz[2][4] = {{GL_RED, GL_GREEN, GL_ZERO, GL_ZERO},
                                            {GL_RED, GL_ZERO, GL_ZERO, GL_ZERO}};
            glTexParameteriv(GL_TEXTURE_2D, GL_TEXTURE_SWIZZLE_RGBA, swz[tf == ST_GPU_R32F]);
        }
        glTexImage2D(GL_TEXTURE_2D, 0, (GLint)internal_formats[tf], t->w, t->h, 0, layouts[tf],
                     types[tf], NULL);
        glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0 + (GLenum)i, GL_TEXTURE_2D,
                               t->tex[i], 0);
    }
    static const GLenum bufs[4] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1,
                                   GL_COLOR_ATTACHMENT2, GL_COLOR_ATTACHMENT3};
    glDrawBuffers(n, bufs);
    GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    GLenum err = glGetError();
    if (status != GL_FRAMEBUFFER_COMPLETE || err == GL_OUT_OF_MEMORY) {
        st_gpu_target_destroy(&t);
        return st_fail(err == GL_OUT_OF_MEMORY ? ST_ERR_NOMEM : ST_ERR_UNSUPPORTED,
                       "the GPU cannot render into a %dx%d %s texture%s (%s)", d->width,
                       d->height, format_names[d->format], planes > 1 ? " in 4 planes" : "",
                       err == GL_OUT_OF_MEMORY ? "out of GPU memory" : "incomplete framebuffer");
    }
    *out = t;
    return ST_OK;
}

int st_gpu_target_create(st_gpu *g, const st_gpu_target_desc *d, st_gpu_target **out)
{
    st_gpu_binds b;
    st_gpu_binds_save(&b);
    int rc = target_create(g, d, out);
    st_gpu_binds_restore(&b);
    return rc;
}

void st_gpu_target_destroy(st_gpu_target **tp)
{
    if (!tp || !*tp)
        return;
    st_gpu_target *t = *tp;
    if (t->fbo)
        glDeleteFramebuffers(1, &t->fbo);
    glDeleteTextures(t->attachments * t->planes, t->tex);
    free(t);
    *tp = NULL;
}

/* The float channels of a target's texture (4 for planes: four of them). */
static int target_channels(const st_gpu_target *t)
{
    return t->format == ST_GPU_R32F ? 1 : t->format == ST_GPU_RG32F ? 2 : 4;
}

static const GLenum channel_layouts[5] = {0, GL_RED, GL_RG, 0, GL_RGBA}; /* by channels */

/* Rows [ya, yb) of the first ch planes of t, interleaved into `out` (ch
 * floats a texel, row ya first), a band of `rows` rows at a time through
 * `band`. */
static void read_planes(st_gpu_target *t, int ya, int yb, float *out, int ch, float *band,
                        int rows)
{
    for (int y0 = ya; y0 < yb; y0 += rows) {
        int n = yb - y0 < rows ? yb - y0 : rows;
        for (int c = 0; c < ch; c++) {
            glReadBuffer(GL_COLOR_ATTACHMENT0 + (GLenum)c);
            glReadPixels(0, y0, t->w, n, GL_RED, GL_FLOAT, band);
            float *o = out + (size_t)(y0 - ya) * (size_t)t->w * (size_t)ch + (size_t)c;
            for (size_t k = 0; k < (size_t)n * (size_t)t->w; k++)
                o[(size_t)ch * k] = band[k];
        }
    }
}

/* Writes rect r of `src` (ch floats a texel, `stride` texels a row, from r's
 * corner) into t in tc channels (the planes, or a texture that stores more
 * than ch), a band of rows at a time through one buffer; absent channels
 * are 0. */
static int upload_bands(st_gpu_target *t, st_rect r, const float *src, int stride, int ch)
{
    int w = r.x1 - r.x0, rows = 64, tc = t->planes > 1 ? 1 : target_channels(t);
    float *band = st_malloc((size_t)w * (size_t)rows * (size_t)tc * sizeof *band);
    if (!band)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    for (int y0 = r.y0; y0 < r.y1; y0 += rows) {
        int n = r.y1 - y0 < rows ? r.y1 - y0 : rows;
        for (int p = 0; p < t->planes; p++) {
            for (int y = 0; y < n; y++) {
                const float *row = src + (size_t)(y0 - r.y0 + y) * (size_t)stride * (size_t)ch;
                float *o = band + (size_t)y * (size_t)w * (size_t)tc;
                for (int x = 0; x < w; x++) {
                    float v[4];
                    st_texels_get(row, ch, (size_t)x, v);
                    for (int c = 0; c < tc; c++)
                        o[(size_t)x * (size_t)tc + (size_t)c] = v[t->planes > 1 ? p : c];
                }
            }
            glBindTexture(GL_TEXTURE_2D, t->tex[p]);
            glTexSubImage2D(GL_TEXTURE_2D, 0, r.x0, y0, w, n, channel_layouts[tc], GL_FLOAT, band);
        }
    }
    free(band);
    return ST_OK;
}

int st_gpu_target_upload(st_gpu_target *t, st_rect r, const float *src, int stride, int ch)
{
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    int rc = ST_OK;
    if (t->planes > 1 || ch < target_channels(t)) {
        rc = upload_bands(t, r, src, stride, ch);
    } else {
        /* GL keeps the channels the texture has and drops the others */
        glBindTexture(GL_TEXTURE_2D, t->tex[0]);
        glPixelStorei(GL_UNPACK_ROW_LENGTH, stride);
        glTexSubImage2D(GL_TEXTURE_2D, 0, r.x0, r.y0, r.x1 - r.x0, r.y1 - r.y0, channel_layouts[ch],
                        GL_FLOAT, src);
        glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
    }
    glBindTexture(GL_TEXTURE_2D, 0);
    return rc;
}

static int read_rows(st_gpu_target *t, int i, int y0, int y1, void *out, int ch);

int st_gpu_target_read_rows(st_gpu_target *t, int y0, int y1, float *out, int ch)
{
    if (y0 < 0 || y1 > t->h || y0 > y1)
        return st_fail(ST_ERR_ARG, "rows %d to %d of a target of %d", y0, y1, t->h);
    int c = t->planes > 1 ? 4 : target_channels(t);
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
    return read_rows(t, i, 0, t->h, out, t->planes > 1 ? 4 : target_channels(t));
}

/* Rows [y0, y1) of attachment i in its first ch channels (1, 2 or 4; at most
 * the target's), in the target's type: float, or bytes for RGBA8. */
static int read_rows(st_gpu_target *t, int i, int y0, int y1, void *out, int ch)
{
    int rows = y1 - y0 < 256 ? (y1 - y0 > 0 ? y1 - y0 : 1) : 256;
    float *band = t->planes > 1 ? st_malloc((size_t)rows * (size_t)t->w * sizeof *band) : NULL;
    if (t->planes > 1 && !band)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    st_gpu_binds b;
    st_gpu_binds_save(&b);
    while (glGetError() != GL_NO_ERROR) {
    }
    glBindFramebuffer(GL_READ_FRAMEBUFFER, t->fbo);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    if (band) {
        read_planes(t, y0, y1, out, ch, band, rows);
        free(band);
    } else if (y1 > y0) {
        glReadBuffer(GL_COLOR_ATTACHMENT0 + (GLenum)i);
        glReadPixels(0, y0, t->w, y1 - y0, channel_layouts[ch], types[t->format], out);
    }
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    int rc = glGetError() == GL_NO_ERROR
                 ? ST_OK
                 : st_fail(ST_ERR_UNSUPPORTED, "reading back a %dx%d render target failed", t->w,
                           t->h);
    st_gpu_binds_restore(&b);
    return rc;
}

void st_gpu_target_blit(st_gpu_target *t, int x, int y, int w, int h)
{
    GLint read_fb;
    glGetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &read_fb);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, t->fbo);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glBlitFramebuffer(0, 0, t->w, t->h, x, y, x + w, y + h, GL_COLOR_BUFFER_BIT, GL_LINEAR);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, (GLuint)read_fb);
}

void st_gpu_target_bind(st_gpu_target *t)
{
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, t->fbo);
    glViewport(0, 0, t->w, t->h);
}

void st_gpu_target_blit_part(st_gpu_target *t, st_rect src, int x, int y)
{
    GLint read_fb;
    glGetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &read_fb);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, t->fbo);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glBlitFramebuffer(src.x0, src.y0, src.x1, src.y1, x + src.x0, y + src.y0, x + src.x1,
                      y + src.y1, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, (GLuint)read_fb);
}
