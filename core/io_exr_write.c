#define _POSIX_C_SOURCE 200809L
/* EXR writing through OpenEXRCore: the chunks are encoded on several threads
 * and written in order through an atomic file (afile.h), which the check of
 * what was written (st_exr_verify, io_exr.c) reads back before the rename. */
#include <openexr.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "afile.h"
#include "alloc.h"
#include "io.h"
#include "io_exr_internal.h"
#include "progress.h"
#include "result.h"

static int64_t write_cb(exr_const_context_t ctxt, void *user, const void *buf, uint64_t sz,
                        uint64_t offset, exr_stream_error_func_ptr_t err)
{
    (void)ctxt;
    (void)err;
    st_afile *f = user;
    return st_afile_pwrite(f, buf, (size_t)sz, offset) == ST_OK ? (int64_t)sz : -1;
}

/* chunks that would have been stored compressed under their raw size (for
 * tests) */
static atomic_size_t raw_chunks; /* atomic: written beside threaded reads */

size_t st_exr_raw_chunks(void) { return atomic_load(&raw_chunks); }

/* A threaded write: chunks are taken in order by whichever thread is free,
 * packed (under the context's lock) and compressed (outside it, on every
 * thread at once), and each waits for its turn to be written, so that the
 * file is the same bytes as a write on one thread. */
typedef struct enc_job {
    exr_context_t ctx;
    int part, lpc, n;
    const st_image *img;
    bool half;
    atomic_int next;
    pthread_mutex_t lock;
    pthread_cond_t turn;
    int written;     /* chunks written, in order (under lock) */
    exr_result_t er; /* the first failure (under lock): every thread stops */
    st_exr_failure why;     /* what its thread knew of it */
} enc_job;

typedef struct enc_worker {
    enc_job *job;
    exr_encode_pipeline_t enc;
    exr_result_t (*library)(exr_encode_pipeline_t *); /* the library's compress step */
    uint16_t *hbuf;
    float *zeros; /* a chunk of +0 (also half +0) for the padding channels */
    int chunk; /* the chunk in the pipeline */
    bool main, started;
} enc_worker;

/* The compress step: the library's own, then the raw bytes wherever the
 * compressed chunk is not smaller. A reader takes a chunk whose stored size
 * equals its raw size as uncompressed; OpenEXRCore 3.1 stores the compressed
 * bytes when the two sizes are equal, and that chunk reads back as garbage. */
static exr_result_t compress_or_store(exr_encode_pipeline_t *enc)
{
    exr_result_t (*library)(exr_encode_pipeline_t *) =
        ((enc_worker *)enc->encoding_user_data)->library;
    exr_result_t er = library(enc);
    if (er == EXR_ERR_SUCCESS && enc->compressed_bytes >= enc->packed_bytes &&
        memcmp(enc->compressed_buffer, enc->packed_buffer, enc->packed_bytes)) {
        memcpy(enc->compressed_buffer, enc->packed_buffer, enc->packed_bytes);
        enc->compressed_bytes = enc->packed_bytes;
        atomic_fetch_add(&raw_chunks, 1);
    }
    return er;
}

/* The file's half values, made here rather than by the library so that the
 * check compares against exactly what was meant to be stored. */
static void chunk_to_half(const st_image *img, int y0, int lines, uint16_t *out)
{
    size_t n = (size_t)lines * (size_t)img->w * (size_t)img->nch;
    const float *src = img->px + (size_t)y0 * (size_t)img->w * (size_t)img->nch;
    for (size_t i = 0; i < n; i++)
        out[i] = st_half_from_float(src[i]);
}

/* Waits until every chunk before this worker's is written (or a chunk
 * failed): the pipeline's step between compressing and writing. */
static exr_result_t wait_turn(exr_encode_pipeline_t *enc)
{
    enc_worker *w = enc->encoding_user_data;
    enc_job *j = w->job;
    pthread_mutex_lock(&j->lock);
    while (j->written != w->chunk && !j->er)
        pthread_cond_wait(&j->turn, &j->lock);
    exr_result_t er = j->er ? EXR_ERR_UNKNOWN : EXR_ERR_SUCCESS;
    pthread_mutex_unlock(&j->lock);
    return er;
}

/* Sets up the pipeline of chunk ci: the channels' source (the image, or its
 * halves), and on its first chunk the library's routines with ours in the
 * compress and wait steps. */
static exr_result_t encode_setup(enc_worker *w, const exr_chunk_info_t *ci, int y)
{
    enc_job *j = w->job;
    const st_image *img = j->img;
    bool first = !w->started;
    exr_result_t er = first ? exr_encoding_initialize(j->ctx, j->part, ci, &w->enc)
                            : exr_encoding_update(j->ctx, j->part, ci, &w->enc);
    if (!er && j->half)
        chunk_to_half(img, y, ci->height, w->hbuf);
    for (int c = 0; c < w->enc.channel_count && !er; c++) {
        exr_coding_channel_info_t *ch = &w->enc.channels[c];
        int idx = st_image_channel(img, ch->channel_name);
        if (idx < 0)
            idx = 0;
        size_t es = j->half ? 2 : 4;
        bool pad = idx >= img->nch;
        size_t stride = pad ? 1 : (size_t)img->nch;
        ch->encode_from_ptr =
            pad       ? (const uint8_t *)w->zeros
            : j->half ? (const uint8_t *)(w->hbuf + idx)
                      : (const uint8_t *)(img->px + (size_t)y * (size_t)img->w * (size_t)img->nch +
                                          (size_t)idx);
        ch->user_pixel_stride = (int32_t)(es * stride);
        ch->user_line_stride = (int32_t)(es * stride * (size_t)img->w);
        ch->user_data_type = j->half ? EXR_PIXEL_HALF : EXR_PIXEL_FLOAT;
        ch->user_bytes_per_element = (int16_t)es;
    }
    if (!er && first) {
        er = exr_encoding_choose_default_routines(j->ctx, j->part, &w->enc);
        w->enc.encoding_user_data = w;
        w->enc.yield_until_ready_fn = wait_turn;
        if (!er && w->enc.compress_fn) {
            w->library = w->enc.compress_fn;
            w->enc.compress_fn = compress_or_store;
        }
        w->started = true;
    }
    return er;
}

static void *encode_worker_run(void *arg)
{
    enc_worker *w = arg;
    enc_job *j = w->job;
    for (;;) {
        int c = atomic_fetch_add(&j->next, 1);
        if (c >= j->n)
            break;
        int y = c * j->lpc;
        exr_chunk_info_t ci;
        exr_result_t er = exr_write_scanline_chunk_info(j->ctx, j->part, y, &ci);
        w->chunk = c;
        if (!er)
            er = encode_setup(w, &ci, y);
        if (!er)
            er = exr_encoding_run(j->ctx, j->part, &w->enc);
        pthread_mutex_lock(&j->lock);
        if (er && !j->er) {
            j->er = er;
            st_exr_keep_failure(&j->why);
        } else if (!er)
            j->written++;
        int written = j->written;
        bool stop = j->er != EXR_ERR_SUCCESS;
        pthread_cond_broadcast(&j->turn);
        pthread_mutex_unlock(&j->lock);
        if (w->main)
            st_progress_step((double)written / j->n);
        if (stop)
            break;
    }
    if (w->started)
        exr_encoding_destroy(j->ctx, &w->enc);
    return NULL;
}

static atomic_int write_threads; /* of the last write */

int st_exr_write_threads(void) { return atomic_load(&write_threads); }

/* Encodes and writes every chunk of the image, on st_exr_walk_threads threads. */
static exr_result_t encode_chunks(exr_context_t ctx, int part, const st_image *img, bool half,
                                  int lpc)
{
    enc_job j = {.ctx = ctx, .part = part, .lpc = lpc, .n = (img->h + lpc - 1) / lpc,
                 .img = img, .half = half};
    atomic_init(&j.next, 0);
    pthread_mutex_init(&j.lock, NULL);
    pthread_cond_init(&j.turn, NULL);
    enc_worker w[ST_EXR_THREADS];
    int nt = st_exr_walk_threads(j.n, img->w, img->h);
    atomic_store(&write_threads, nt);
    exr_result_t er = EXR_ERR_SUCCESS;
    for (int t = 0; t < nt; t++) {
        w[t] = (enc_worker){.job = &j, .enc = EXR_ENCODE_PIPELINE_INITIALIZER, .main = t == 0};
        if (img->pad && !(w[t].zeros = st_calloc((size_t)lpc * (size_t)img->w, sizeof(float))))
            er = EXR_ERR_OUT_OF_MEMORY;
        if (half) {
            w[t].hbuf = st_malloc((size_t)lpc * (size_t)img->w * (size_t)img->nch *
                                  sizeof *w[t].hbuf);
            if (!w[t].hbuf)
                er = EXR_ERR_OUT_OF_MEMORY;
        }
    }
    if (!er)
        st_exr_run_workers(encode_worker_run, w, sizeof w[0], nt);
    for (int t = 0; t < nt; t++) {
        free(w[t].hbuf);
        free(w[t].zeros);
    }
    if (!er && (er = j.er))
        st_exr_take_failure(&j.why);
    pthread_cond_destroy(&j.turn);
    pthread_mutex_destroy(&j.lock);
    return er;
}

typedef struct check_args {
    const st_image *img;
    st_exr_type type;
} check_args;

static int check_written(const char *tmp, void *user)
{
    const check_args *c = user;
    return st_exr_verify(tmp, c->img, c->type);
}

static const exr_compression_t compressions[] = {EXR_COMPRESSION_ZIP, EXR_COMPRESSION_ZIPS,
                                                  EXR_COMPRESSION_PIZ, EXR_COMPRESSION_RLE,
                                                  EXR_COMPRESSION_NONE}; /* by st_exr_compression */

int st_exr_write(const char *path, const st_image *img, st_exr_type type)
{
    return st_exr_write_with(path, img, type, ST_EXR_NATIVE_COMPRESSION);
}

int st_exr_write_with(const char *path, const st_image *img, st_exr_type type,
                      st_exr_compression compression)
{
    if ((unsigned)compression >= sizeof compressions / sizeof compressions[0])
        return st_fail(ST_ERR_ARG, "cannot write '%s': unknown compression", path);
    st_afile f;
    int rc = st_afile_open(&f, path);
    if (rc)
        return rc;
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = st_exr_on_error;
    init.user_data = &f;
    init.write_fn = write_cb;
    init.alloc_fn = st_malloc;
    init.free_fn = free;
    st_exr_msg[0] = '\0';
    exr_context_t ctx = NULL;
    bool half = type == ST_EXR_HALF;
    int part = 0;
    st_progress_begin("writing %s", path);
    exr_result_t er = exr_start_write(&ctx, path, EXR_WRITE_FILE_DIRECTLY, &init);
    if (!er)
        er = exr_add_part(ctx, NULL, EXR_STORAGE_SCANLINE, &part);
    if (!er)
        er = exr_initialize_required_attr_simple(ctx, part, img->w, img->h,
                                                 compressions[compression]);
    for (int c = 0; c < img->nch + img->pad && !er; c++)
        er = exr_add_channel(ctx, part, img->names[c], half ? EXR_PIXEL_HALF : EXR_PIXEL_FLOAT,
                             EXR_PERCEPTUALLY_LINEAR, 1, 1);
    if (!er && img->depth > 0.0f)
        er = exr_attr_set_float(ctx, part, "strataDepth", img->depth);
    if (!er && img->tile_size > 0)
        er = exr_attr_set_int(ctx, part, "strataTileSize", img->tile_size);
    if (!er && img->units.set)
        er = exr_attr_set_double(ctx, part, "strataSourceAt0", img->units.at0);
    if (!er && img->units.set)
        er = exr_attr_set_double(ctx, part, "strataSourceAt1", img->units.at1);
    if (!er && img->units.set && img->source_values)
        er = exr_attr_set_int(ctx, part, "strataSourceValues", 1);
    if (!er && img->need)
        er = exr_attr_set_int(ctx, part, "strataChannels", img->need);
    if (!er && img->origin)
        er = exr_attr_set_string(ctx, part, "strataOrigin", img->origin);
    if (!er && img->geo)
        er = exr_attr_set_string(ctx, part, "strataGeoTIFF", img->geo);
    if (!er)
        er = exr_write_header(ctx);
    int32_t lpc = 1;
    if (!er)
        er = exr_get_scanlines_per_chunk(ctx, part, &lpc);
    if (!er)
        er = encode_chunks(ctx, part, img, half, lpc);
    exr_result_t fin = exr_finish(&ctx);
    if (!er)
        er = fin;
    st_progress_end(!er && !f.failed);
    if (er || f.failed) {
        int failed = f.failed;
        st_afile_abort(&f);
        if (failed)
            return st_fail(ST_ERR_IO, "cannot write '%s': %s", path, strerror(failed));
        if (er == EXR_ERR_OUT_OF_MEMORY)
            return st_fail(ST_ERR_NOMEM, "cannot write '%s': out of memory", path);
        return st_fail(ST_ERR_IO, "cannot write '%s': %s", path,
                       st_exr_msg[0] ? st_exr_msg : exr_get_error_code_as_string(er));
    }
    check_args chk = {img, type};
    return st_afile_commit_checked(&f, check_written, &chk);
}
