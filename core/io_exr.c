#define _POSIX_C_SOURCE 200809L
/* EXR reading through OpenEXRCore: with io_exr_write.c, the only place strata
 * talks to OpenEXR.
 *
 * Reading and the check of every save share one chunk walk: each chunk of
 * level 0 is decoded into planar scratch and handed to a visitor, which either
 * interleaves it into the image (read) or compares it with what was written
 * (the check before a save's rename). No whole-image copy is made for the
 * check. Writing is io_exr_write.c's. */
#include <math.h>
#include <openexr.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

#include "afile.h"
#include "io.h"
#include "io_exr_internal.h"
#include "alloc.h"
#include "progress.h"
#include "result.h"

_Thread_local char st_exr_msg[ST_EXR_MSG];

void st_exr_on_error(exr_const_context_t ctxt, exr_result_t code, const char *msg)
{
    (void)ctxt;
    snprintf(st_exr_msg, sizeof st_exr_msg, "%s", msg ? msg : exr_get_error_code_as_string(code));
}

void st_exr_keep_failure(st_exr_failure *f)
{
    snprintf(f->msg, sizeof f->msg, "%s", st_exr_msg);
    snprintf(f->detail, sizeof f->detail, "%s", st_error_detail());
}

void st_exr_take_failure(const st_exr_failure *f)
{
    if (f->msg[0])
        snprintf(st_exr_msg, sizeof st_exr_msg, "%s", f->msg);
    if (f->detail[0])
        st_fail(ST_OK, "%s", f->detail);
}

static int exr_fail(int rc, const char *path, const char *what, exr_result_t er)
{
    const char *why = st_exr_msg[0] ? st_exr_msg : exr_get_error_code_as_string(er);
    return st_fail(rc, "cannot read '%s': %s (%s)", path, what, why);
}

/* ---- half floats ---- */

uint16_t st_half_from_float(float f)
{
    uint32_t u;
    memcpy(&u, &f, 4);
    uint16_t sign = (uint16_t)((u >> 16) & 0x8000u);
    uint32_t a = u & 0x7fffffffu;
    if (a >= 0x7f800000u) /* inf stays inf, NaN stays a quiet NaN */
        return (uint16_t)(sign | 0x7c00u | (a > 0x7f800000u ? 0x200u : 0u));
    if (a >= 0x477ff000u) /* rounds past the largest half, 65504 */
        return (uint16_t)(sign | 0x7c00u);
    if (a >= 0x38800000u) { /* a normal half: round the mantissa to nearest, ties to even */
        uint32_t v = a - 0x38000000u;
        v = (v + 0x0fffu + ((v >> 13) & 1u)) >> 13;
        return (uint16_t)(sign | v);
    }
    if (a < 0x33000001u) /* under half the smallest subnormal: zero */
        return sign;
    /* a subnormal half */
    uint32_t e = a >> 23, m = (a & 0x7fffffu) | 0x800000u, shift = 126u - e;
    uint32_t v = m >> shift, rest = m << (32u - shift);
    if (rest > 0x80000000u || (rest == 0x80000000u && (v & 1u)))
        v++;
    return (uint16_t)(sign | v);
}

float st_half_to_float(uint16_t h)
{
    uint32_t sign = (uint32_t)(h & 0x8000u) << 16, e = (h >> 10) & 0x1fu, m = h & 0x3ffu, u;
    if (e == 0x1f) {
        u = sign | 0x7f800000u | (m << 13);
    } else if (e) {
        u = sign | ((e + 112u) << 23) | (m << 13);
    } else if (m) { /* subnormal: normalize */
        e = 113u;
        while (!(m & 0x400u)) {
            m <<= 1;
            e--;
        }
        u = sign | (e << 23) | ((m & 0x3ffu) << 13);
    } else {
        u = sign;
    }
    float f;
    memcpy(&f, &u, 4);
    return f;
}

/* ---- the chunk walk ---- */

#define EXR_MAX_CHANNELS 64 /* in a file; an image keeps ST_IMAGE_MAX_CHANNELS */

typedef struct exr_in {
    const char *path;
    exr_context_t ctx;
    exr_storage_t storage;
    int w, h;
    const exr_attr_chlist_t *chl;
    int32_t lpc;    /* scanlines per chunk */
    int32_t tw, th; /* tile size */
    bool skip[EXR_MAX_CHANNELS]; /* not decoded: subsampled, uint, or not asked for */
    bool readable[EXR_MAX_CHANNELS]; /* full-resolution half or float */
} exr_in;

/* A decoded chunk: texels [x, x+w) x [y, y+h) of the data window, one plane
 * per decoded file channel (file order), plane c at planes + off[c],
 * elements of size[c] bytes (4 for float, 2 for half; 0 when skipped). */
typedef struct exr_chunk {
    int x, y, w, h;
    const unsigned char *planes;
    size_t off[EXR_MAX_CHANNELS];
    int size[EXR_MAX_CHANNELS];
} exr_chunk;

typedef int (*chunk_visitor)(void *user, const exr_chunk *c);

static void exr_in_close(exr_in *in)
{
    if (in->ctx)
        exr_finish(&in->ctx);
    in->ctx = NULL;
}

/* Opens part 0 and checks everything strata relies on before any pixel
 * memory is allocated. */
static int exr_in_open(const char *path, exr_in *in)
{
    memset(in, 0, sizeof *in);
    in->path = path;
    int checked = st_check_input(path);
    if (checked)
        return checked;
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = st_exr_on_error;
    init.max_image_width = ST_MAX_DIM;
    init.max_image_height = ST_MAX_DIM;
    init.max_tile_width = ST_MAX_DIM;
    init.max_tile_height = ST_MAX_DIM;
    init.flags = EXR_CONTEXT_FLAG_DISABLE_CHUNK_RECONSTRUCTION;
    init.alloc_fn = st_malloc;
    init.free_fn = free;
    st_exr_msg[0] = '\0';
    exr_result_t er = exr_start_read(&in->ctx, path, &init);
    if (er != EXR_ERR_SUCCESS) {
        exr_in_close(in);
        if (strstr(st_exr_msg, "too large") || strstr(st_exr_msg, "larger than") ||
            strstr(st_exr_msg, "exceed") || er == EXR_ERR_ARGUMENT_OUT_OF_RANGE)
            return exr_fail(ST_ERR_LIMIT, path, "size over the limit", er);
        return exr_fail(ST_ERR_FORMAT, path, "not a valid EXR file", er);
    }
    int rc = ST_OK;
    exr_attr_box2i_t dw;
    if (exr_get_storage(in->ctx, 0, &in->storage) || exr_get_data_window(in->ctx, 0, &dw) ||
        exr_get_channels(in->ctx, 0, &in->chl) || !in->chl) {
        rc = exr_fail(ST_ERR_FORMAT, path, "missing required header attributes", 0);
        goto fail;
    }
    if (in->storage != EXR_STORAGE_SCANLINE && in->storage != EXR_STORAGE_TILED) {
        rc = st_fail(ST_ERR_FORMAT, "cannot read '%s': deep EXR images are not height maps", path);
        goto fail;
    }
    int64_t w = (int64_t)dw.max.x - dw.min.x + 1, h = (int64_t)dw.max.y - dw.min.y + 1;
    if (w < 1 || h < 1 || w > ST_MAX_DIM || h > ST_MAX_DIM) {
        rc = st_fail(ST_ERR_LIMIT, "cannot read '%s': size %lldx%lld is outside 1x1 .. %dx%d",
                     path, (long long)w, (long long)h, ST_MAX_DIM, ST_MAX_DIM);
        goto fail;
    }
    in->w = (int)w;
    in->h = (int)h;
    const exr_attr_chlist_t *chl = in->chl;
    if (chl->num_channels < 1 || chl->num_channels > EXR_MAX_CHANNELS) {
        rc = st_fail(ST_ERR_FORMAT, "cannot read '%s': %d channels (1 to %d are supported)", path,
                     chl->num_channels, EXR_MAX_CHANNELS);
        goto fail;
    }
    for (int c = 0; c < chl->num_channels; c++) {
        const exr_attr_chlist_entry_t *e = &chl->entries[c];
        in->readable[c] = e->x_sampling == 1 && e->y_sampling == 1 &&
                          (e->pixel_type == EXR_PIXEL_HALF || e->pixel_type == EXR_PIXEL_FLOAT);
        in->skip[c] = !in->readable[c];
    }
    if (in->storage == EXR_STORAGE_SCANLINE) {
        if (exr_get_scanlines_per_chunk(in->ctx, 0, &in->lpc) || in->lpc < 1) {
            rc = exr_fail(ST_ERR_FORMAT, path, "bad scanline layout", 0);
            goto fail;
        }
    } else if (exr_get_tile_sizes(in->ctx, 0, 0, 0, &in->tw, &in->th) || in->tw < 1 ||
               in->th < 1) {
        rc = exr_fail(ST_ERR_FORMAT, path, "bad tile layout", 0);
        goto fail;
    }
    return ST_OK;
fail:
    exr_in_close(in);
    return rc;
}

typedef struct chunk_walk {
    exr_decode_pipeline_t dec;
    bool first;
    unsigned char *scratch;
    size_t scratch_n;
} chunk_walk;

/* Decodes one chunk into planar scratch, each channel as float, or as the
 * file stores it when `native`, and hands it to the visitor. */
static exr_result_t decode_chunk(exr_in *in, chunk_walk *cw, exr_chunk_info_t *ci, int x_off,
                                 int y_off, bool native, chunk_visitor visit, void *user,
                                 int *visit_rc)
{
    if (ci->width < 1 || ci->height < 1 || x_off < 0 || y_off < 0 || x_off + ci->width > in->w ||
        y_off + ci->height > in->h)
        return EXR_ERR_CORRUPT_CHUNK;
    exr_chunk c = {x_off, y_off, ci->width, ci->height, NULL, {0}, {0}};
    size_t plane = (size_t)ci->width * (size_t)ci->height, need = 0;
    int nch = in->chl->num_channels;
    for (int k = 0; k < nch; k++) {
        c.off[k] = need;
        c.size[k] = in->skip[k] ? 0
                    : native && in->chl->entries[k].pixel_type == EXR_PIXEL_HALF ? 2 : 4;
        need += plane * (size_t)c.size[k];
    }
    if (!need)
        return EXR_ERR_INVALID_ARGUMENT;
    /* skipped channels are still decoded, into one region thrown away:
     * OpenEXRCore 3.1 crashes on a PIZ chunk whose subsampled channels
     * have nowhere to go */
    size_t discard = need;
    need += plane * 4;
    if (cw->scratch_n < need) {
        unsigned char *p = st_realloc(cw->scratch, need);
        if (!p)
            return EXR_ERR_OUT_OF_MEMORY;
        cw->scratch = p;
        cw->scratch_n = need;
    }
    memset(cw->scratch, 0, need);
    exr_result_t er = cw->first ? exr_decoding_initialize(in->ctx, 0, ci, &cw->dec)
                                : exr_decoding_update(in->ctx, 0, ci, &cw->dec);
    if (er != EXR_ERR_SUCCESS)
        return er;
    for (int k = 0; k < cw->dec.channel_count; k++) {
        exr_coding_channel_info_t *ch = &cw->dec.channels[k];
        int idx = -1;
        for (int j = 0; j < nch && idx < 0; j++)
            if (!strcmp(in->chl->entries[j].name.str, ch->channel_name))
                idx = j;
        if (idx < 0 || in->skip[idx]) {
            bool fp = ch->data_type == EXR_PIXEL_HALF || ch->data_type == EXR_PIXEL_FLOAT;
            ch->decode_to_ptr = idx < 0 ? NULL : cw->scratch + discard;
            ch->user_pixel_stride = ch->bytes_per_element;
            ch->user_line_stride = ch->bytes_per_element * ch->width;
            ch->user_data_type = fp ? ch->data_type : EXR_PIXEL_UINT;
            ch->user_bytes_per_element = ch->bytes_per_element;
            continue;
        }
        /* planar output takes OpenEXRCore 3.1's general unpack path; its
         * fast path for interleaved half-to-float places channels wrongly */
        ch->decode_to_ptr = cw->scratch + c.off[idx];
        ch->user_pixel_stride = c.size[idx];
        ch->user_line_stride = c.size[idx] * ci->width;
        ch->user_data_type = c.size[idx] == 2 ? EXR_PIXEL_HALF : EXR_PIXEL_FLOAT;
        ch->user_bytes_per_element = (int16_t)c.size[idx];
    }
    if (cw->first) {
        er = exr_decoding_choose_default_routines(in->ctx, 0, &cw->dec);
        if (er != EXR_ERR_SUCCESS)
            return er;
        cw->first = false;
    }
    er = exr_decoding_run(in->ctx, 0, &cw->dec);
    if (er != EXR_ERR_SUCCESS)
        return er;
    c.planes = cw->scratch;
    *visit_rc = visit(user, &c);
    return EXR_ERR_SUCCESS;
}

/* The chunk walk runs on several threads for big images: each worker has its
 * own decode pipeline and scratch and takes the next chunk from a shared
 * counter; visitors write disjoint texels. The calling thread is worker 0
 * and the only one that reports progress. */
typedef struct walk_job {
    exr_in *in;
    bool native;
    chunk_visitor visit;
    void *user;
    int32_t y0;             /* data window origin (scanline files) */
    int ntx;                /* tiles per row (tiled files) */
    int n;                  /* chunks */
    atomic_int next, done;  /* chunks taken, chunks finished */
    atomic_bool stop;
} walk_job;

typedef struct walk_worker {
    walk_job *job;
    bool main;
    exr_result_t er;
    int vrc;
    st_exr_failure why; /* where er or vrc is set, on a thread of its own */
} walk_worker;

static void *walk_worker_run(void *arg)
{
    walk_worker *w = arg;
    walk_job *j = w->job;
    exr_in *in = j->in;
    chunk_walk cw = {.dec = EXR_DECODE_PIPELINE_INITIALIZER, .first = true};
    while (!atomic_load(&j->stop)) {
        int i = atomic_fetch_add(&j->next, 1);
        if (i >= j->n)
            break;
        exr_chunk_info_t ci;
        int x_off = 0, y_off;
        exr_result_t er;
        if (in->storage == EXR_STORAGE_SCANLINE) {
            er = exr_read_scanline_chunk_info(in->ctx, 0, j->y0 + i * in->lpc, &ci);
            y_off = (int)(ci.start_y - j->y0);
        } else {
            int tx = i % j->ntx, ty = i / j->ntx;
            er = exr_read_tile_chunk_info(in->ctx, 0, tx, ty, 0, 0, &ci);
            x_off = tx * in->tw;
            y_off = ty * in->th;
        }
        if (!er)
            er = decode_chunk(in, &cw, &ci, x_off, y_off, j->native, j->visit, j->user, &w->vrc);
        if (er || w->vrc) {
            w->er = er;
            if (!w->main)
                st_exr_keep_failure(&w->why);
            atomic_store(&j->stop, true);
            break;
        }
        int done = atomic_fetch_add(&j->done, 1) + 1;
        if (w->main)
            st_progress_step((double)done / j->n);
    }
    free(cw.scratch);
    exr_decoding_destroy(in->ctx, &cw.dec);
    return NULL;
}

static atomic_int asked_threads; /* 0: the processors online */

void st_exr_set_threads(int n)
{
    atomic_store(&asked_threads, n < 0 ? 0 : n > ST_EXR_THREADS ? ST_EXR_THREADS : n);
}

int st_exr_walk_threads(int n, int w, int h)
{
    if (n < 16 || (int64_t)w * h < (1 << 20))
        return 1;
    long t = atomic_load(&asked_threads);
    if (t == 0)
        t = sysconf(_SC_NPROCESSORS_ONLN);
    t = t < 1 ? 1 : t > ST_EXR_THREADS ? ST_EXR_THREADS : t;
    return t < n ? (int)t : n;
}

void st_exr_run_workers(void *(*fn)(void *), void *workers, size_t size, int nt)
{
    pthread_t tid[ST_EXR_THREADS];
    bool started[ST_EXR_THREADS] = {false};
    char *wk = workers;
    for (int t = 1; t < nt && t < ST_EXR_THREADS; t++)
        started[t] = pthread_create(&tid[t], NULL, fn, wk + (size_t)t * size) == 0;
    fn(wk);
    for (int t = 1; t < nt && t < ST_EXR_THREADS; t++)
        if (started[t])
            pthread_join(tid[t], NULL);
}

/* Visits every chunk of level 0. A visitor's non-zero result stops the walk
 * and is returned; a decode failure is ST_ERR_FORMAT or ST_ERR_NOMEM. */
static int walk_chunks(exr_in *in, bool native, chunk_visitor visit, void *user)
{
    exr_attr_box2i_t dw;
    exr_get_data_window(in->ctx, 0, &dw);
    walk_job j = {.in = in, .native = native, .visit = visit, .user = user, .y0 = dw.min.y};
    if (in->storage == EXR_STORAGE_SCANLINE) {
        j.n = (int)((in->h + in->lpc - 1) / in->lpc);
    } else {
        j.ntx = (in->w + in->tw - 1) / in->tw;
        j.n = j.ntx * ((in->h + in->th - 1) / in->th);
    }
    atomic_init(&j.next, 0);
    atomic_init(&j.done, 0);
    atomic_init(&j.stop, false);
    walk_worker workers[ST_EXR_THREADS] = {{0}};
    int nt = st_exr_walk_threads(j.n, in->w, in->h);
    for (int t = 0; t < nt; t++)
        workers[t] = (walk_worker){.job = &j, .main = t == 0};
    st_exr_run_workers(walk_worker_run, workers, sizeof workers[0], nt);
    exr_result_t er = EXR_ERR_SUCCESS;
    int vrc = ST_OK;
    for (int t = 0; t < nt; t++) {
        bool first = (!er && workers[t].er) || (!vrc && workers[t].vrc);
        if (first && !workers[t].main)
            st_exr_take_failure(&workers[t].why);
        if (!er)
            er = workers[t].er;
        if (!vrc)
            vrc = workers[t].vrc;
    }
    if (er == EXR_ERR_OUT_OF_MEMORY)
        return st_fail(ST_ERR_NOMEM, "cannot read '%s': out of memory", in->path);
    if (er)
        return exr_fail(ST_ERR_FORMAT, in->path, "corrupt or truncated pixel data", er);
    return vrc;
}

/* ---- reading ---- */

#define ZERO_CHANNEL (-2) /* read_into.map: a channel the image leaves out, all +0 */

typedef struct read_into {
    st_image *img;
    int map[EXR_MAX_CHANNELS]; /* file channel -> image channel, -1 when skipped */
    atomic_bool not_zero;      /* a ZERO_CHANNEL held something else */
} read_into;

/* Whether n floats are all +0, in a pass without branches. */
static bool all_zero_bits(const float *v, size_t n)
{
    uint32_t any = 0;
    for (size_t i = 0; i < n; i++) {
        uint32_t u;
        memcpy(&u, v + i, sizeof u);
        any |= u;
    }
    return any == 0;
}

static int interleave(void *user, const exr_chunk *c)
{
    read_into *r = user;
    st_image *img = r->img;
    for (int k = 0; k < EXR_MAX_CHANNELS; k++) {
        int dst_c = r->map[k];
        if (dst_c == ZERO_CHANNEL && c->size[k] &&
            !all_zero_bits((const float *)(c->planes + c->off[k]), (size_t)c->w * (size_t)c->h)) {
            atomic_store(&r->not_zero, true);
            return ST_ERR_VALUE; /* stops the walk: exr_read reads every channel again */
        }
        if (dst_c < 0 || !c->size[k])
            continue;
        const float *src = (const float *)(c->planes + c->off[k]);
        for (int y = 0; y < c->h; y++) {
            float *dst = img->px + ((size_t)(c->y + y) * (size_t)img->w + (size_t)c->x) *
                                       (size_t)img->nch + (size_t)dst_c;
            const float *s = src + (size_t)y * (size_t)c->w;
            for (int x = 0; x < c->w; x++)
                dst[(size_t)x * (size_t)img->nch] = s[x];
        }
    }
    return ST_OK;
}

/* Appends to a comma-separated list in buf. */
static void list_add(char *buf, size_t n, const char *item)
{
    size_t len = strlen(buf);
    snprintf(buf + len, n - len, "%s%s", len ? ", " : "", item);
}

/* The channel asked for: the exact name, else the one name that matches
 * ignoring case; -1 when none does. */
static int pick_channel(const exr_attr_chlist_t *chl, const char *name)
{
    int found = -1, matches = 0;
    for (int c = 0; c < chl->num_channels; c++)
        if (!strcmp(chl->entries[c].name.str, name))
            return c;
    for (int c = 0; c < chl->num_channels; c++)
        if (!strcasecmp(chl->entries[c].name.str, name)) {
            found = c;
            matches++;
        }
    return matches == 1 ? found : -1;
}

static const char *why_unreadable(const exr_attr_chlist_entry_t *e)
{
    return e->x_sampling != 1 || e->y_sampling != 1 ? "subsampled" : "uint";
}

/* Notes what the read leaves out: skipped channels, mipmap levels, and a
 * display window that differs from the data window. */
static void note_skipped(exr_in *in, const char *only, st_image *out)
{
    char skipped[160] = "";
    for (int c = 0; c < in->chl->num_channels && !only; c++)
        if (!in->readable[c]) {
            char item[64];
            snprintf(item, sizeof item, "%s (%s)", in->chl->entries[c].name.str,
                     why_unreadable(&in->chl->entries[c]));
            list_add(skipped, sizeof skipped, item);
        }
    if (skipped[0])
        snprintf(out->note, sizeof out->note, "skipped channels %s", skipped);
    int32_t lx = 1, ly = 1;
    if (in->storage == EXR_STORAGE_TILED && !exr_get_tile_levels(in->ctx, 0, &lx, &ly) &&
        (lx > 1 || ly > 1)) {
        char item[64];
        snprintf(item, sizeof item, "level 0 of %d mipmap levels", lx > ly ? lx : ly);
        list_add(out->note, sizeof out->note, item);
    }
    exr_attr_box2i_t dw, disp;
    if (!exr_get_data_window(in->ctx, 0, &dw) && !exr_get_display_window(in->ctx, 0, &disp) &&
        memcmp(&dw, &disp, sizeof dw)) {
        char item[96];
        snprintf(item, sizeof item, "the data window at (%d,%d) (the display window is %lldx%lld)",
                 dw.min.x, dw.min.y, (long long)disp.max.x - disp.min.x + 1,
                 (long long)disp.max.y - disp.min.y + 1);
        list_add(out->note, sizeof out->note, item);
    }
}

/* Reads the channels to keep (`only`, or every readable one), in file
 * order, or with R, G, B, A in layer order when `layers`. With `narrow` too,
 * a file of R, G, B, A that says (strataChannels) its texels need only R, or
 * R and G, is read into those, its other channels checked to be +0 and
 * counted in out->pad; where one is not, the file is read again whole. */
static int exr_read(const char *path, const char *only, bool layers, bool narrow, st_image *out)
{
    memset(out, 0, sizeof *out);
    exr_in in;
    int rc = exr_in_open(path, &in);
    if (rc)
        return rc;
    const exr_attr_chlist_t *chl = in.chl;
    read_into r = {.img = out};
    int nch = 0;
    char names[256] = "";
    for (int c = 0; c < chl->num_channels; c++)
        list_add(names, sizeof names, chl->entries[c].name.str);
    if (only) {
        int c = pick_channel(chl, only);
        if (c < 0) {
            rc = st_fail(ST_ERR_FORMAT, "cannot read '%s': it has no channel %s (it has %s)", path,
                         only, names);
            goto done;
        }
        if (!in.readable[c]) {
            rc = st_fail(ST_ERR_FORMAT, "cannot read '%s': channel %s is %s (strata reads "
                         "full-resolution half or float channels)", path, chl->entries[c].name.str,
                         why_unreadable(&chl->entries[c]));
            goto done;
        }
        for (int k = 0; k < chl->num_channels; k++)
            in.skip[k] = k != c;
    }
    for (int c = 0; c < EXR_MAX_CHANNELS; c++)
        r.map[c] = c < chl->num_channels && !in.skip[c] ? nch++ : -1;
    /* R, G, B and A (which the file lists as A, B, G, R) come in layer
     * order, so that a strata map is read straight into its texels */
    static const char *const rgba[4] = {"R", "G", "B", "A"};
    int at[4] = {-1, -1, -1, -1};
    for (int c = 0; c < chl->num_channels && nch == 4 && layers; c++)
        for (int k = 0; k < 4; k++)
            if (r.map[c] >= 0 && !strcmp(chl->entries[c].name.str, rgba[k]))
                at[k] = c;
    bool rgba_layers = nch == 4 && at[0] >= 0 && at[1] >= 0 && at[2] >= 0 && at[3] >= 0;
    if (rgba_layers)
        for (int k = 0; k < 4; k++)
            r.map[at[k]] = k;
    int32_t need = 4;
    if (rgba_layers && narrow &&
        exr_attr_get_int(in.ctx, 0, "strataChannels", &need) == EXR_ERR_SUCCESS &&
        (need == 1 || need == 2)) {
        for (int k = need; k < 4; k++)
            r.map[at[k]] = ZERO_CHANNEL;
        nch = need;
    }
    if (nch == 0) {
        rc = st_fail(ST_ERR_FORMAT, "cannot read '%s': no channel is full-resolution half or "
                     "float (it has %s)", path, names);
        goto done;
    }
    if (nch > ST_IMAGE_MAX_CHANNELS) {
        rc = st_fail(ST_ERR_FORMAT, "cannot read '%s': %d channels; --channel picks one (it has "
                     "%s)", path, nch, names);
        goto done;
    }
    rc = st_image_alloc(out, in.w, in.h, nch);
    if (rc)
        goto done;
    out->pad = rgba_layers ? 4 - nch : 0;
    bool half = false, full = false;
    for (int c = 0; c < chl->num_channels; c++) {
        /* a channel left out is named too, after the kept ones: layer k of
         * R, G, B, A is names[k] either way */
        int name = r.map[c];
        for (int k = 0; k < 4 && name == ZERO_CHANNEL; k++)
            if (at[k] == c)
                name = k;
        if (name < 0)
            continue;
        snprintf(out->names[name], sizeof out->names[0], "%s", chl->entries[c].name.str);
        if (chl->entries[c].pixel_type == EXR_PIXEL_HALF)
            half = true;
        else
            full = true;
    }
    out->bits = half && !full ? 16 : 32;
    snprintf(out->sample, sizeof out->sample, "%s", half && full ? "half/float32"
                                                     : half      ? "half"
                                                                 : "float32");
    out->unit = 1.0;
    note_skipped(&in, only, out);
    float fv;
    int32_t iv;
    double d0, d1;
    if (exr_attr_get_float(in.ctx, 0, "strataDepth", &fv) == EXR_ERR_SUCCESS)
        out->depth = fv;
    if (exr_attr_get_int(in.ctx, 0, "strataTileSize", &iv) == EXR_ERR_SUCCESS)
        out->tile_size = iv;
    if (exr_attr_get_double(in.ctx, 0, "strataSourceAt0", &d0) == EXR_ERR_SUCCESS &&
        exr_attr_get_double(in.ctx, 0, "strataSourceAt1", &d1) == EXR_ERR_SUCCESS &&
        isfinite(d0) && isfinite(d1) && d0 != d1)
        out->units = (st_units){true, d0, d1};
    out->source_values = out->units.set &&
                         exr_attr_get_int(in.ctx, 0, "strataSourceValues", &iv) ==
                             EXR_ERR_SUCCESS &&
                         iv == 1;
    const char *geo = NULL;
    int32_t geo_len = 0;
    if (exr_attr_get_string(in.ctx, 0, "strataGeoTIFF", &geo_len, &geo) == EXR_ERR_SUCCESS && geo &&
        geo_len > 0) {
        out->geo = st_malloc((size_t)geo_len + 1);
        if (!out->geo) {
            rc = st_fail(ST_ERR_NOMEM, "cannot read '%s': out of memory", path);
            goto done;
        }
        memcpy(out->geo, geo, (size_t)geo_len);
        out->geo[geo_len] = '\0';
        if (memchr(geo, '\0', (size_t)geo_len) || !st_geo_valid(out->geo)) {
            free(out->geo);
            out->geo = NULL;
            size_t len = strlen(out->note);
            snprintf(out->note + len, sizeof out->note - len,
                     "%sits attribute strataGeoTIFF is not well formed and was left out",
                     len ? ", " : "");
        }
    }
    atomic_init(&r.not_zero, false);
    rc = walk_chunks(&in, false, interleave, &r);
done:
    exr_in_close(&in);
    if (rc)
        st_image_free(out);
    if (rc && atomic_load(&r.not_zero)) /* the file's word was wrong */
        return exr_read(path, only, layers, false, out);
    return rc;
}

int st_exr_read(const char *path, st_image *out) { return exr_read(path, NULL, false, false, out); }

int st_exr_read_layers(const char *path, st_image *out)
{
    return exr_read(path, NULL, true, false, out);
}

int st_exr_read_map(const char *path, st_image *out) { return exr_read(path, NULL, true, true, out); }

int st_exr_read_origin(const char *path, char *out, size_t n)
{
    exr_in in;
    int rc = exr_in_open(path, &in);
    if (rc)
        return rc;
    const char *str = NULL;
    int32_t len = 0;
    out[0] = '\0';
    if (exr_attr_get_string(in.ctx, 0, "strataOrigin", &len, &str) == EXR_ERR_SUCCESS && str &&
        len > 0 && (size_t)len < n && !memchr(str, '\0', (size_t)len)) {
        memcpy(out, str, (size_t)len);
        out[len] = '\0';
    }
    exr_in_close(&in);
    return ST_OK;
}

int st_exr_read_channel(const char *path, const char *name, st_image *out)
{
    return exr_read(path, name, false, false, out);
}

/* ---- the check of what was written ---- */

typedef struct verify_ctx {
    const st_image *img;
    st_exr_type type;
    int map[ST_IMAGE_MAX_CHANNELS]; /* file channel -> image channel */
    pthread_mutex_t lock; /* chunks are compared on several threads: the first */
    int bad_x, bad_y;     /* difference found is the one reported */
    const char *bad_channel;
} verify_ctx;

static int compare_chunk(void *user, const exr_chunk *c)
{
    verify_ctx *v = user;
    const st_image *img = v->img;
    for (int k = 0; k < img->nch + img->pad; k++) {
        int sc = v->map[k];
        for (int y = 0; y < c->h; y++)
            for (int x = 0; x < c->w; x++) {
                size_t i = (size_t)y * (size_t)c->w + (size_t)x;
                float want = sc >= img->nch ? 0.0f /* padding */
                             : img->px[((size_t)(c->y + y) * (size_t)img->w +
                                        (size_t)(c->x + x)) * (size_t)img->nch + (size_t)sc];
                bool same;
                if (c->size[k] == 2) {
                    uint16_t got;
                    memcpy(&got, c->planes + c->off[k] + 2 * i, 2);
                    same = v->type == ST_EXR_HALF && got == st_half_from_float(want);
                } else {
                    uint32_t got, w;
                    memcpy(&got, c->planes + c->off[k] + 4 * i, 4);
                    memcpy(&w, &want, 4);
                    same = v->type == ST_EXR_FLOAT && got == w;
                }
                if (!same) {
                    pthread_mutex_lock(&v->lock);
                    if (!v->bad_channel) {
                        v->bad_x = c->x + x;
                        v->bad_y = c->y + y;
                        v->bad_channel = img->names[sc];
                    }
                    pthread_mutex_unlock(&v->lock);
                    return ST_ERR_IO;
                }
            }
    }
    return ST_OK;
}

int st_exr_verify(const char *path, const st_image *img, st_exr_type type)
{
    exr_in in;
    int rc = exr_in_open(path, &in);
    if (rc)
        return st_fail(ST_ERR_IO, "the file read back is unreadable: %s", st_error_detail());
    verify_ctx v = {.img = img, .type = type, .lock = PTHREAD_MUTEX_INITIALIZER};
    int nch = img->nch + img->pad;
    if (in.w != img->w || in.h != img->h || in.chl->num_channels != nch) {
        rc = st_fail(ST_ERR_IO, "the file read back is %dx%d with %d channels, not %dx%d with %d",
                     in.w, in.h, in.chl->num_channels, img->w, img->h, nch);
        goto done;
    }
    for (int c = 0; c < nch; c++) {
        v.map[c] = st_image_channel(img, in.chl->entries[c].name.str);
        if (v.map[c] < 0) {
            rc = st_fail(ST_ERR_IO, "the file read back has a channel '%s' that was not written",
                         in.chl->entries[c].name.str);
            goto done;
        }
    }
    st_progress_begin("checking what was written");
    rc = walk_chunks(&in, true, compare_chunk, &v);
    st_progress_end(!rc);
    if (rc == ST_ERR_IO && v.bad_channel)
        rc = st_fail(ST_ERR_IO, "the file read back differs from what was written (texel (%d,%d) "
                     "channel %s)", v.bad_x, v.bad_y, v.bad_channel);
    else if (rc)
        rc = st_fail(ST_ERR_IO, "the file read back is unreadable: %s", st_error_detail());
done:
    exr_in_close(&in);
    return rc;
}
