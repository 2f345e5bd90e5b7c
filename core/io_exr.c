/* EXR through OpenEXRCore: the only place strata talks to OpenEXR. */
#include <openexr.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "afile.h"
#include "io.h"
#include "result.h"

/* OpenEXR reports errors through a callback; keep the last message so the
 * user sees the library's reason next to ours. */
static char exr_msg[256];

static void on_exr_error(exr_const_context_t ctxt, exr_result_t code, const char *msg)
{
    (void)ctxt;
    snprintf(exr_msg, sizeof exr_msg, "%s", msg ? msg : exr_get_error_code_as_string(code));
}

static int exr_fail(int rc, const char *path, const char *what, exr_result_t er)
{
    const char *why = exr_msg[0] ? exr_msg : exr_get_error_code_as_string(er);
    return st_fail(rc, "cannot read '%s': %s (%s)", path, what, why);
}

static int find_channel(const st_image *img, const char *name)
{
    for (int c = 0; c < img->nch; c++)
        if (!strcmp(img->names[c], name))
            return c;
    return -1;
}

/* Decodes one chunk into a planar float scratch buffer, then interleaves it
 * into the image. (OpenEXRCore 3.1 picks a fast unpack path for interleaved
 * half-to-float output that places the channels wrongly; planar output takes
 * the general path.) */
static int decode_chunk(exr_context_t ctx, exr_chunk_info_t *ci, exr_decode_pipeline_t *dec,
                        bool *first, st_image *img, int x_off, int y_off, float **scratch,
                        size_t *scratch_n)
{
    if (ci->width < 1 || ci->height < 1 || x_off + ci->width > img->w || y_off + ci->height > img->h)
        return EXR_ERR_CORRUPT_CHUNK;
    size_t plane = (size_t)ci->width * (size_t)ci->height;
    if (*scratch_n < plane * (size_t)img->nch) {
        float *p = realloc(*scratch, plane * (size_t)img->nch * sizeof(float));
        if (!p)
            return EXR_ERR_OUT_OF_MEMORY;
        *scratch = p;
        *scratch_n = plane * (size_t)img->nch;
    }
    memset(*scratch, 0, plane * (size_t)img->nch * sizeof(float));
    exr_result_t er = *first ? exr_decoding_initialize(ctx, 0, ci, dec)
                             : exr_decoding_update(ctx, 0, ci, dec);
    if (er != EXR_ERR_SUCCESS)
        return er;
    for (int c = 0; c < dec->channel_count; c++) {
        exr_coding_channel_info_t *ch = &dec->channels[c];
        int idx = find_channel(img, ch->channel_name);
        if (idx < 0) {
            ch->decode_to_ptr = NULL;
            continue;
        }
        ch->decode_to_ptr = (uint8_t *)(*scratch + plane * (size_t)idx);
        ch->user_pixel_stride = (int32_t)sizeof(float);
        ch->user_line_stride = (int32_t)(sizeof(float) * (size_t)ci->width);
        ch->user_data_type = EXR_PIXEL_FLOAT;
        ch->user_bytes_per_element = 4;
    }
    if (*first) {
        er = exr_decoding_choose_default_routines(ctx, 0, dec);
        if (er != EXR_ERR_SUCCESS)
            return er;
        *first = false;
    }
    er = exr_decoding_run(ctx, 0, dec);
    if (er != EXR_ERR_SUCCESS)
        return er;
    for (int y = 0; y < ci->height; y++)
        for (int x = 0; x < ci->width; x++) {
            float *dst = img->px + (((size_t)(y_off + y)) * (size_t)img->w + (size_t)(x_off + x)) *
                                       (size_t)img->nch;
            for (int c = 0; c < img->nch; c++)
                dst[c] = (*scratch)[plane * (size_t)c + (size_t)y * ci->width + x];
        }
    return EXR_ERR_SUCCESS;
}

int st_exr_read(const char *path, st_image *out)
{
    memset(out, 0, sizeof *out);
    int checked = st_check_input(path);
    if (checked)
        return checked;

    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = on_exr_error;
    init.max_image_width = ST_MAX_DIM;
    init.max_image_height = ST_MAX_DIM;
    init.max_tile_width = ST_MAX_DIM;
    init.max_tile_height = ST_MAX_DIM;
    init.flags = EXR_CONTEXT_FLAG_DISABLE_CHUNK_RECONSTRUCTION;
    exr_msg[0] = '\0';
    exr_context_t ctx = NULL;
    exr_result_t er = exr_start_read(&ctx, path, &init);
    if (er != EXR_ERR_SUCCESS) {
        exr_finish(&ctx);
        if (strstr(exr_msg, "too large") || strstr(exr_msg, "larger than") ||
            strstr(exr_msg, "exceed") || er == EXR_ERR_ARGUMENT_OUT_OF_RANGE)
            return exr_fail(ST_ERR_LIMIT, path, "size over the limit", er);
        return exr_fail(ST_ERR_FORMAT, path, "not a valid EXR file", er);
    }

    int rc = ST_OK;
    exr_decode_pipeline_t dec = EXR_DECODE_PIPELINE_INITIALIZER;
    bool first = true;
    float *scratch = NULL;
    size_t scratch_n = 0;
    exr_storage_t storage;
    exr_attr_box2i_t dw;
    const exr_attr_chlist_t *chl = NULL;
    if (exr_get_storage(ctx, 0, &storage) || exr_get_data_window(ctx, 0, &dw) ||
        exr_get_channels(ctx, 0, &chl) || !chl) {
        rc = exr_fail(ST_ERR_FORMAT, path, "missing required header attributes", 0);
        goto done;
    }
    if (storage != EXR_STORAGE_SCANLINE && storage != EXR_STORAGE_TILED) {
        rc = st_fail(ST_ERR_FORMAT, "cannot read '%s': deep EXR images are not height maps", path);
        goto done;
    }
    int64_t w = (int64_t)dw.max.x - dw.min.x + 1, h = (int64_t)dw.max.y - dw.min.y + 1;
    if (w < 1 || h < 1 || w > ST_MAX_DIM || h > ST_MAX_DIM) {
        rc = st_fail(ST_ERR_LIMIT, "cannot read '%s': size %lldx%lld is outside 1x1 .. %dx%d",
                     path, (long long)w, (long long)h, ST_MAX_DIM, ST_MAX_DIM);
        goto done;
    }
    if (chl->num_channels < 1 || chl->num_channels > ST_IMAGE_MAX_CHANNELS) {
        rc = st_fail(ST_ERR_FORMAT, "cannot read '%s': %d channels (1 to %d are supported)", path,
                     chl->num_channels, ST_IMAGE_MAX_CHANNELS);
        goto done;
    }
    for (int c = 0; c < chl->num_channels; c++) {
        const exr_attr_chlist_entry_t *e = &chl->entries[c];
        if (e->x_sampling != 1 || e->y_sampling != 1) {
            rc = st_fail(ST_ERR_FORMAT, "cannot read '%s': channel %s is subsampled", path,
                         e->name.str);
            goto done;
        }
        if (e->pixel_type != EXR_PIXEL_HALF && e->pixel_type != EXR_PIXEL_FLOAT) {
            rc = st_fail(ST_ERR_FORMAT, "cannot read '%s': channel %s is not half or float", path,
                         e->name.str);
            goto done;
        }
    }
    rc = st_image_alloc(out, (int)w, (int)h, chl->num_channels);
    if (rc)
        goto done;
    for (int c = 0; c < chl->num_channels; c++)
        snprintf(out->names[c], sizeof out->names[c], "%s", chl->entries[c].name.str);
    out->bits = chl->entries[0].pixel_type == EXR_PIXEL_HALF ? 16 : 32;
    float fv;
    int32_t iv;
    if (exr_attr_get_float(ctx, 0, "strataDepth", &fv) == EXR_ERR_SUCCESS)
        out->depth = fv;
    if (exr_attr_get_int(ctx, 0, "strataTileSize", &iv) == EXR_ERR_SUCCESS)
        out->tile_size = iv;

    if (storage == EXR_STORAGE_SCANLINE) {
        int32_t lpc = 0;
        if (exr_get_scanlines_per_chunk(ctx, 0, &lpc) || lpc < 1) {
            rc = exr_fail(ST_ERR_FORMAT, path, "bad scanline layout", 0);
            goto done;
        }
        for (int64_t y = dw.min.y; y <= dw.max.y; y += lpc) {
            exr_chunk_info_t ci;
            er = exr_read_scanline_chunk_info(ctx, 0, (int)y, &ci);
            if (er == EXR_ERR_SUCCESS)
                er = decode_chunk(ctx, &ci, &dec, &first, out, 0, (int)(ci.start_y - dw.min.y),
                                  &scratch, &scratch_n);
            if (er != EXR_ERR_SUCCESS) {
                rc = exr_fail(ST_ERR_FORMAT, path, "corrupt or truncated pixel data", er);
                goto done;
            }
        }
    } else {
        int32_t tw = 0, th = 0;
        if (exr_get_tile_sizes(ctx, 0, 0, 0, &tw, &th) || tw < 1 || th < 1) {
            rc = exr_fail(ST_ERR_FORMAT, path, "bad tile layout", 0);
            goto done;
        }
        int nty = (int)((h + th - 1) / th), ntx = (int)((w + tw - 1) / tw);
        for (int ty = 0; ty < nty; ty++)
            for (int tx = 0; tx < ntx; tx++) {
                exr_chunk_info_t ci;
                er = exr_read_tile_chunk_info(ctx, 0, tx, ty, 0, 0, &ci);
                if (er == EXR_ERR_SUCCESS)
                    er = decode_chunk(ctx, &ci, &dec, &first, out, tx * tw, ty * th, &scratch,
                                      &scratch_n);
                if (er != EXR_ERR_SUCCESS) {
                    rc = exr_fail(ST_ERR_FORMAT, path, "corrupt or truncated tile data", er);
                    goto done;
                }
            }
    }
done:
    free(scratch);
    exr_decoding_destroy(ctx, &dec);
    exr_finish(&ctx);
    if (rc)
        st_image_free(out);
    return rc;
}

static int64_t write_cb(exr_const_context_t ctxt, void *user, const void *buf, uint64_t sz,
                        uint64_t offset, exr_stream_error_func_ptr_t err)
{
    (void)ctxt;
    (void)err;
    st_afile *f = user;
    return st_afile_pwrite(f, buf, (size_t)sz, offset) == ST_OK ? (int64_t)sz : -1;
}

int st_exr_write(const char *path, const st_image *img, st_exr_type type)
{
    st_afile f;
    int rc = st_afile_open(&f, path);
    if (rc)
        return rc;
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = on_exr_error;
    init.user_data = &f;
    init.write_fn = write_cb;
    exr_msg[0] = '\0';
    exr_context_t ctx = NULL;
    exr_encode_pipeline_t enc = EXR_ENCODE_PIPELINE_INITIALIZER;
    bool first = true;
    int part = 0;
    exr_result_t er = exr_start_write(&ctx, path, EXR_WRITE_FILE_DIRECTLY, &init);
    if (!er)
        er = exr_add_part(ctx, NULL, EXR_STORAGE_SCANLINE, &part);
    if (!er)
        er = exr_initialize_required_attr_simple(ctx, part, img->w, img->h, EXR_COMPRESSION_ZIP);
    for (int c = 0; c < img->nch && !er; c++)
        er = exr_add_channel(ctx, part, img->names[c],
                             type == ST_EXR_HALF ? EXR_PIXEL_HALF : EXR_PIXEL_FLOAT,
                             EXR_PERCEPTUALLY_LINEAR, 1, 1);
    if (!er && img->depth > 0.0f)
        er = exr_attr_set_float(ctx, part, "strataDepth", img->depth);
    if (!er && img->tile_size > 0)
        er = exr_attr_set_int(ctx, part, "strataTileSize", img->tile_size);
    if (!er)
        er = exr_write_header(ctx);
    int32_t lpc = 1;
    if (!er)
        er = exr_get_scanlines_per_chunk(ctx, part, &lpc);
    for (int y = 0; y < img->h && !er; y += lpc) {
        exr_chunk_info_t ci;
        er = exr_write_scanline_chunk_info(ctx, part, y, &ci);
        if (!er)
            er = first ? exr_encoding_initialize(ctx, part, &ci, &enc)
                       : exr_encoding_update(ctx, part, &ci, &enc);
        for (int c = 0; c < enc.channel_count && !er; c++) {
            exr_coding_channel_info_t *ch = &enc.channels[c];
            int idx = find_channel(img, ch->channel_name);
            size_t at = (size_t)y * (size_t)img->w * (size_t)img->nch + (size_t)(idx < 0 ? 0 : idx);
            ch->encode_from_ptr = (const uint8_t *)(img->px + at);
            ch->user_pixel_stride = (int32_t)(sizeof(float) * img->nch);
            ch->user_line_stride = (int32_t)(sizeof(float) * img->nch * img->w);
            ch->user_data_type = EXR_PIXEL_FLOAT;
            ch->user_bytes_per_element = 4;
        }
        if (!er && first) {
            er = exr_encoding_choose_default_routines(ctx, part, &enc);
            first = false;
        }
        if (!er)
            er = exr_encoding_run(ctx, part, &enc);
    }
    if (ctx)
        exr_encoding_destroy(ctx, &enc);
    exr_result_t fin = exr_finish(&ctx);
    if (!er)
        er = fin;
    if (er || f.failed) {
        int failed = f.failed;
        st_afile_abort(&f);
        if (failed)
            return st_fail(ST_ERR_IO, "cannot write '%s': %s", path, strerror(failed));
        return st_fail(ST_ERR_IO, "cannot write '%s': %s", path,
                       exr_msg[0] ? exr_msg : exr_get_error_code_as_string(er));
    }
    return st_afile_commit(&f);
}
