/* Files (docs/DESIGN.md section 6): round trips, import rules and bad input. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <openexr.h>
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cmocka.h>

#include "afile.h"
#include "io.h"
#include "result.h"
#include "scenes.h"
#include "testutil.h"

static char dir[256];

static const char *path(const char *name) { return test_path(dir, name); }

static bool no_temporaries(void) { return test_no_temporaries(dir); }

/* Writes an EXR through OpenEXRCore directly, in the layouts strata must read:
 * scanline or tiled, half or float, any channel names, any data window. */
static void write_test_exr(const char *p, int w, int h, int nch, const char *const *names,
                           const float *px, bool tiled, bool half, int ox, int oy)
{
    exr_context_t ctx;
    exr_context_initializer_t init = {.size = sizeof init, .zip_level = -2, .dwa_quality = -1.0f};
    int part;
    assert_int_equal(exr_start_write(&ctx, p, EXR_WRITE_FILE_DIRECTLY, &init), 0);
    assert_int_equal(exr_add_part(ctx, "test", tiled ? EXR_STORAGE_TILED : EXR_STORAGE_SCANLINE,
                                  &part), 0);
    assert_int_equal(exr_initialize_required_attr_simple(ctx, part, w, h, EXR_COMPRESSION_ZIP), 0);
    exr_attr_box2i_t dw;
    dw.min.x = ox;
    dw.min.y = oy;
    dw.max.x = ox + w - 1;
    dw.max.y = oy + h - 1;
    assert_int_equal(exr_set_data_window(ctx, part, &dw), 0);
    if (tiled)
        assert_int_equal(exr_set_tile_descriptor(ctx, part, 16, 8, EXR_TILE_ONE_LEVEL,
                                                 EXR_TILE_ROUND_DOWN), 0);
    for (int c = 0; c < nch; c++)
        assert_int_equal(exr_add_channel(ctx, part, names[c], half ? EXR_PIXEL_HALF : EXR_PIXEL_FLOAT,
                                         EXR_PERCEPTUALLY_LINEAR, 1, 1), 0);
    assert_int_equal(exr_write_header(ctx), 0);
    exr_encode_pipeline_t enc = EXR_ENCODE_PIPELINE_INITIALIZER;
    bool first = true;
    int lpc = 1, nx = 1, ny = h;
    if (tiled) {
        nx = (w + 15) / 16;
        ny = (h + 7) / 8;
    } else {
        exr_get_scanlines_per_chunk(ctx, part, &lpc);
        ny = (h + lpc - 1) / lpc;
    }
    for (int ty = 0; ty < ny; ty++)
        for (int tx = 0; tx < nx; tx++) {
            exr_chunk_info_t ci;
            int x0 = tiled ? tx * 16 : 0, y0 = tiled ? ty * 8 : ty * lpc;
            if (tiled)
                assert_int_equal(exr_write_tile_chunk_info(ctx, part, tx, ty, 0, 0, &ci), 0);
            else
                assert_int_equal(exr_write_scanline_chunk_info(ctx, part, oy + y0, &ci), 0);
            assert_int_equal(first ? exr_encoding_initialize(ctx, part, &ci, &enc)
                                   : exr_encoding_update(ctx, part, &ci, &enc), 0);
            for (int c = 0; c < enc.channel_count; c++) {
                int idx = 0;
                for (int k = 0; k < nch; k++)
                    if (!strcmp(names[k], enc.channels[c].channel_name))
                        idx = k;
                enc.channels[c].encode_from_ptr =
                    (const uint8_t *)(px + ((size_t)y0 * w + x0) * nch + idx);
                enc.channels[c].user_pixel_stride = 4 * nch;
                enc.channels[c].user_line_stride = 4 * nch * w;
                enc.channels[c].user_data_type = EXR_PIXEL_FLOAT;
                enc.channels[c].user_bytes_per_element = 4;
            }
            if (first)
                assert_int_equal(exr_encoding_choose_default_routines(ctx, part, &enc), 0);
            first = false;
            assert_int_equal(exr_encoding_run(ctx, part, &enc), 0);
        }
    exr_encoding_destroy(ctx, &enc);
    assert_int_equal(exr_finish(&ctx), 0);
}

static void test_exr_round_trip_exact(void **state)
{
    (void)state;
    rng r = {11};
    const int sz[][2] = {{1, 1}, {1, 9}, {37, 23}, {128, 64}};
    for (int i = 0; i < 4; i++) {
        st_map *m = random_map(&r, sz[i][0], sz[i][1], 2), *back = NULL;
        m->depth = 12.5f;
        m->tile_size = 64;
        assert_int_equal(st_map_save(path("rt.exr"), m), ST_OK);
        st_load_info info;
        assert_int_equal(st_map_load(path("rt.exr"), NULL, &back, &info), ST_OK);
        assert_int_equal(back->w, m->w);
        assert_int_equal(back->h, m->h);
        assert_int_equal(info.canonicalized, 0);
        assert_false(info.single_channel);
        assert_true(tu_same_texels(back, m));
        assert_true(back->depth == 12.5f);
        assert_int_equal(back->tile_size, 64);
        st_map_destroy(&back);
        st_map_destroy(&m);
    }
    assert_true(no_temporaries());
}

static void test_png16_and_tga8_round_trips(void **state)
{
    (void)state;
    rng r = {12};
    st_map *m = random_map(&r, 45, 31, 0);
    static const char *const names[4] = {"R", "G", "B", "A"};
    const char *files[2] = {path("rt.png"), path("rt.tga")};
    const float tol[2] = {0.5f / 65535.0f + 1e-7f, 0.5f / 255.0f + 1e-7f};
    for (int f = 0; f < 2; f++) {
        assert_int_equal(st_write_by_extension(files[f], m->w, m->h, 4, m->px, names, false, false),
                         ST_OK);
        st_image img;
        assert_int_equal(st_stb_read(files[f], &img), ST_OK);
        assert_int_equal(img.bits, f == 0 ? 16 : 8);
        assert_int_equal(img.nch, 4);
        float worst = 0.0f;
        for (size_t i = 0; i < (size_t)m->w * m->h * 4; i++)
            worst = fmaxf(worst, fabsf(img.px[i] - m->px[i]));
        assert_true(worst <= tol[f]);
        assert_true(worst > 0.0f); /* the quantization is really there */
        st_image_free(&img);
        /* as a map: canonical after import, whatever the rounding did */
        st_map *back = NULL;
        assert_int_equal(st_map_load(files[f], NULL, &back, NULL), ST_OK);
        assert_int_equal(st_map_validate(back), ST_OK);
        st_map_destroy(&back);
    }
    st_map_destroy(&m);
}

static void test_import_layouts(void **state)
{
    (void)state;
    const int w = 37, h = 21;
    float *rgba = malloc(sizeof(float) * w * h * 4), *y1 = malloc(sizeof(float) * w * h);
    for (int i = 0; i < w * h; i++) {
        float v = (float)(i % 97) / 128.0f; /* exact in half */
        rgba[i * 4 + 0] = v + 0.25f;
        rgba[i * 4 + 1] = v;
        rgba[i * 4 + 2] = (i % 3) ? 0.0f : v * 0.5f;
        rgba[i * 4 + 3] = 0.0f;
        y1[i] = v;
    }
    static const char *const rgba_names[4] = {"R", "G", "B", "A"};
    static const char *const y_name[1] = {"Y"}, *const r_name[1] = {"R"};
    for (int tiled = 0; tiled < 2; tiled++)
        for (int half = 0; half < 2; half++) {
            write_test_exr(path("in.exr"), w, h, 4, rgba_names, rgba, tiled, half, -5, 7);
            st_map *m = NULL;
            st_load_info info;
            assert_int_equal(st_map_load(path("in.exr"), NULL, &m, &info), ST_OK);
            assert_int_equal(m->w, w);
            assert_int_equal(m->h, h);
            for (int i = 0; i < w * h; i++) {
                float t[4];
                memcpy(t, rgba + i * 4, sizeof t);
                st_texel_canonicalize(t);
                float g[4];
                st_texels_get(m->px, m->ch, (size_t)i, g);
                if (memcmp(t, g, sizeof t))
                    fail_msg("tiled %d half %d texel %d: (%g,%g,%g,%g) read as (%g,%g,%g,%g)", tiled,
                             half, i, t[0], t[1], t[2], t[3], g[0], g[1], g[2], g[3]);
            }
            st_map_destroy(&m);
        }
    for (int which = 0; which < 2; which++) {
        write_test_exr(path("one.exr"), w, h, 1, which ? r_name : y_name, y1, which, false, 3, 3);
        st_map *m = NULL;
        st_load_info info;
        assert_int_equal(st_map_load(path("one.exr"), NULL, &m, &info), ST_OK);
        assert_true(info.single_channel);
        for (int i = 0; i < w * h; i++) {
            float t[4];
            st_texels_get(m->px, m->ch, (size_t)i, t);
            if (y1[i] > 0.0f)
                assert_true(t[ST_R] == y1[i] && t[ST_G] == 0.0f && t[ST_B] == 0.0f);
            else
                assert_int_equal(st_texel_layers(t), 0);
        }
        st_map_destroy(&m);
    }
    free(rgba);
    free(y1);
}

static void test_canonicalize_on_import_reports_count(void **state)
{
    (void)state;
    const int w = 8, h = 4;
    float px[8 * 4 * 4] = {0};
    for (int i = 0; i < w * h; i++) {
        px[i * 4 + 0] = 0.5f;
        px[i * 4 + 1] = 0.25f;
    }
    px[3 * 4 + 0] = 0.2f; /* R < G */
    px[3 * 4 + 1] = 0.6f;
    px[9 * 4 + 2] = 0.9f; /* block 2 above block 1 */
    px[9 * 4 + 3] = 0.7f;
    px[17 * 4 + 1] = 0.5f; /* an empty block stored as (0.5, 0.5) */
    px[20 * 4 + 2] = 0.4f; /* overlapping blocks */
    px[20 * 4 + 3] = 0.1f;
    static const char *const names[4] = {"R", "G", "B", "A"};
    write_test_exr(path("nc.exr"), w, h, 4, names, px, false, false, 0, 0);
    st_map *m = NULL;
    st_load_info info;
    assert_int_equal(st_map_load(path("nc.exr"), NULL, &m, &info), ST_OK);
    assert_int_equal(info.canonicalized, 4);
    assert_int_equal(st_map_validate(m), ST_OK);
    st_map_destroy(&m);

    /* Policarpo's TGA convention: depth = 1 - height */
    st_image img;
    assert_int_equal(st_image_alloc(&img, 2, 1, 4), ST_OK);
    const float depths[8] = {0.2f, 0.4f, 0.6f, 0.8f, 0.0f, 1.0f, 1.0f, 1.0f};
    memcpy(img.px, depths, sizeof depths);
    assert_int_equal(st_tga_write(path("pol.tga"), &img), ST_OK);
    st_image_free(&img);
    st_load_opts opts = {.depth_convention = true};
    assert_int_equal(st_map_load(path("pol.tga"), &opts, &m, &info), ST_OK);
    float t[4];
    st_map_get(m, 0, 0, t);
    assert_true(fabsf(t[ST_R] - 0.8f) < 0.003f && fabsf(t[ST_G] - 0.6f) < 0.003f);
    assert_true(fabsf(t[ST_B] - 0.4f) < 0.003f && fabsf(t[ST_A] - 0.2f) < 0.003f);
    st_map_get(m, 1, 0, t);
    assert_true(t[ST_R] == 1.0f && t[ST_G] == 0.0f && st_texel_layers(t) == 2);
    st_map_destroy(&m);
}

/* Replaces the first dataWindow value of an EXR header. */
static void patch_data_window(const char *p, int32_t xmax, int32_t ymax)
{
    unsigned char *b;
    size_t n = read_bytes(p, &b);
    unsigned char *at = NULL;
    for (size_t i = 0; i + 11 < n; i++)
        if (!memcmp(b + i, "dataWindow", 11)) {
            at = b + i + 11 + 6 + 4; /* name, "box2i\0", size */
            break;
        }
    assert_non_null(at);
    memcpy(at + 8, &xmax, 4); /* little-endian on the machines strata runs on */
    memcpy(at + 12, &ymax, 4);
    write_bytes(p, b, n);
    free(b);
}

static void test_bad_files(void **state)
{
    (void)state;
    st_map *m = NULL;
    assert_int_equal(st_map_load(path("missing.exr"), NULL, &m, NULL), ST_ERR_NOFILE);
    assert_non_null(strstr(st_error_detail(), "missing.exr"));
    write_bytes(path("empty.exr"), "", 0);
    assert_int_equal(st_map_load(path("empty.exr"), NULL, &m, NULL), ST_ERR_FORMAT);
    write_bytes(path("garbage.exr"), "this is not an image at all, not even close", 43);
    assert_int_equal(st_map_load(path("garbage.exr"), NULL, &m, NULL), ST_ERR_FORMAT);
    write_bytes(path("garbage.png"), "\x89PNG\r\n\x1a\nnonsense", 16);
    assert_int_equal(st_map_load(path("garbage.png"), NULL, &m, NULL), ST_ERR_FORMAT);
    write_bytes(path("empty.tga"), "", 0);
    assert_int_equal(st_map_load(path("empty.tga"), NULL, &m, NULL), ST_ERR_FORMAT);
    assert_int_equal(st_map_load(dir, NULL, &m, NULL), ST_ERR_FORMAT); /* unknown type */
    assert_null(m);

    /* truncated at every fraction of a real file */
    st_map *good = NULL;
    assert_int_equal(st_scene_create("default", 64, 64, &good), ST_OK);
    assert_int_equal(st_map_save(path("good.exr"), good), ST_OK);
    unsigned char *b;
    size_t n = read_bytes(path("good.exr"), &b);
    for (int k = 1; k < 16; k++) {
        write_bytes(path("trunc.exr"), b, n * k / 16);
        int rc = st_map_load(path("trunc.exr"), NULL, &m, NULL);
        assert_int_equal(rc, ST_ERR_FORMAT);
        assert_null(m);
    }
    /* flipped bytes in the pixel data */
    for (size_t i = n / 2; i < n; i += 97)
        b[i] ^= 0x5a;
    write_bytes(path("flipped.exr"), b, n);
    int rc = st_map_load(path("flipped.exr"), NULL, &m, NULL);
    assert_true(rc == ST_ERR_FORMAT || rc == ST_ERR_VALUE || rc == ST_OK);
    if (rc == ST_OK) /* whatever survives decoding is a canonical map */
        assert_int_equal(st_map_validate(m), ST_OK);
    else
        assert_null(m);
    st_map_destroy(&m);
    free(b);

    /* a header that claims huge dimensions is refused before allocation */
    assert_int_equal(st_map_save(path("huge.exr"), good), ST_OK);
    patch_data_window(path("huge.exr"), 99999, 99999);
    rc = st_map_load(path("huge.exr"), NULL, &m, NULL);
    assert_true(rc == ST_ERR_LIMIT || rc == ST_ERR_FORMAT);
    assert_null(m);
    /* a PNG header claiming a width over the limit */
    static const unsigned char png_hdr[] = {
        0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n', 0, 0, 0, 13, 'I', 'H', 'D', 'R',
        0, 0, 0x4e, 0x20, 0, 0, 0, 20, 8, 0, 0, 0, 0, 0, 0, 0, 0}; /* 20000 x 20 */
    write_bytes(path("huge.png"), png_hdr, sizeof png_hdr);
    assert_int_equal(st_map_load(path("huge.png"), NULL, &m, NULL), ST_ERR_LIMIT);

    /* NaN and infinite heights */
    tu_texel(good, 5, 6)[ST_G] = NAN;
    assert_int_equal(st_map_save(path("nan.exr"), good), ST_OK);
    assert_int_equal(st_map_load(path("nan.exr"), NULL, &m, NULL), ST_ERR_VALUE);
    assert_non_null(strstr(st_error_detail(), "(5,6)"));
    tu_texel(good, 5, 6)[ST_G] = INFINITY;
    assert_int_equal(st_map_save(path("inf.exr"), good), ST_OK);
    assert_int_equal(st_map_load(path("inf.exr"), NULL, &m, NULL), ST_ERR_VALUE);
    st_map_destroy(&good);
}

static void test_failed_saves_leave_the_old_file(void **state)
{
    (void)state;
    st_map *a = NULL, *b = NULL;
    assert_int_equal(st_scene_create("arches", 200, 150, &a), ST_OK);
    assert_int_equal(st_scene_create("weave", 200, 150, &b), ST_OK);
    assert_int_equal(st_map_save(path("doc.exr"), a), ST_OK);
    unsigned char *before;
    size_t n = read_bytes(path("doc.exr"), &before);

    /* a write that fails part-way (a file size limit stands in for a full disk) */
    pid_t pid = fork();
    if (pid == 0) {
        signal(SIGXFSZ, SIG_IGN);
        struct rlimit rl = {4096, 4096};
        setrlimit(RLIMIT_FSIZE, &rl);
        int rc = st_map_save(path("doc.exr"), b);
        _exit(rc == ST_ERR_IO ? 0 : 1);
    }
    int status;
    waitpid(pid, &status, 0);
    assert_true(WIFEXITED(status) && WEXITSTATUS(status) == 0);
    unsigned char *after;
    size_t m = read_bytes(path("doc.exr"), &after);
    assert_int_equal(m, n);
    assert_int_equal(memcmp(before, after, n), 0);
    free(after);
    assert_true(no_temporaries());

    /* a target that cannot be replaced, and a directory that does not exist */
    mkdir(path("adir.exr"), 0777);
    assert_int_equal(st_map_save(path("adir.exr"), b), ST_ERR_IO);
    assert_int_equal(st_map_save(path("no/such/dir.exr"), b), ST_ERR_IO);
    assert_non_null(strstr(st_error_detail(), "no/such/dir.exr"));
    assert_true(no_temporaries());
    free(before);
    st_map_destroy(&a);
    st_map_destroy(&b);
}

/* SIGKILL in the middle of saves: the file is always whole, the old map or
 * the new one, never a mix and never truncated. */
static void test_sigkill_during_save(void **state)
{
    (void)state;
    st_map *a = NULL, *b = NULL;
    assert_int_equal(st_scene_create("default", 400, 300, &a), ST_OK);
    assert_int_equal(st_scene_create("random", 400, 300, &b), ST_OK);
    const char *doc = path("killed.exr");
    assert_int_equal(st_map_save(doc, a), ST_OK);
    rng r = {606};
    int saw_a = 0, saw_b = 0;
    for (int round = 0; round < 12; round++) {
        pid_t pid = fork();
        if (pid == 0) {
            for (int i = 0;; i++)
                st_map_save(doc, (i & 1) ? a : b);
        }
        struct timespec ts = {0, (long)rng_int(&r, 20, 600) * 1000000L};
        nanosleep(&ts, NULL);
        kill(pid, SIGKILL);
        int status;
        waitpid(pid, &status, 0);
        st_map *m = NULL;
        assert_int_equal(st_map_load(doc, NULL, &m, NULL), ST_OK);
        bool is_a = tu_same_texels(m, a), is_b = tu_same_texels(m, b);
        assert_true(is_a || is_b);
        saw_a += is_a;
        saw_b += is_b;
        st_map_destroy(&m);
    }
    print_message("after 12 kills the file held the first map %d times, the second %d\n", saw_a,
                  saw_b);
    st_map_destroy(&a);
    st_map_destroy(&b);
    /* the killed writers leave temporaries behind, never the document half-written */
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -f '%s'/killed.exr.tmp-*", dir);
    assert_int_equal(system(cmd), 0);
}

static int setup(void **state)
{
    (void)state;
    snprintf(dir, sizeof dir, "%s", test_tmpdir("io"));
    return 0;
}

/* Big images are read on several threads: every layout reads the same bits
 * on 1 thread, on the default number and on 7 (whatever the processors), and
 * a 4-channel strata map comes straight into its texels. */
static void test_threaded_reads(void **state)
{
    (void)state;
    rng r = {77};
    static const char *const rgba[] = {"R", "G", "B", "A"};
    static const char *const other[] = {"height", "Z", "Y"};
    const int sz[][2] = {{1100, 1000}, {1024, 1031}, {1601, 701}};
    for (int i = 0; i < 3; i++) {
        int w = sz[i][0], h = sz[i][1], nch = i == 2 ? 3 : 4;
        bool tiled = i != 1, half = i == 2;
        size_t n = (size_t)w * h * nch;
        float *px = malloc(n * sizeof *px);
        assert_non_null(px);
        for (size_t k = 0; k < n; k++)
            px[k] = rng_u32(&r) % 3 ? rng_f(&r) : 0.0f;
        write_test_exr(path("big.exr"), w, h, nch, nch == 4 ? rgba : other, px, tiled, half, 0, 0);
        st_image one, many;
        st_exr_set_threads(1);
        assert_int_equal(st_exr_read(path("big.exr"), &one), ST_OK);
        for (int t = 0; t < 2; t++) {
            st_exr_set_threads(t == 0 ? 0 : 7);
            assert_int_equal(st_exr_read(path("big.exr"), &many), ST_OK);
            assert_int_equal(many.nch, one.nch);
            assert_int_equal(memcmp(many.px, one.px, n * sizeof(float)), 0);
            st_image_free(&many);
        }
        /* float files read exactly what was written (st_exr_read_layers puts
         * R, G, B, A in that order; the file lists them A, B, G, R) */
        if (nch == 4) {
            st_image_free(&one);
            assert_int_equal(st_exr_read_layers(path("big.exr"), &one), ST_OK);
            assert_string_equal(one.names[0], "R");
            assert_string_equal(one.names[3], "A");
        }
        for (size_t k = 0; k < (size_t)w * h && !half; k++)
            for (int c = 0; c < nch; c++)
                if (memcmp(&one.px[k * nch + c], &px[k * nch + c], 4))
                    fail_msg("%dx%d: texel %zu channel %d differs", w, h, k, c);
        st_image_free(&one);
        /* a file cut short fails in one error, on any number of threads */
        FILE *f = fopen(path("big.exr"), "r+");
        assert_non_null(f);
        fseek(f, 0, SEEK_END);
        long len = ftell(f);
        fclose(f);
        assert_int_equal(truncate(path("big.exr"), len * 2 / 3), 0);
        /* with the library's reason, found on whichever thread met it: it
         * names the chunk or line (its bare error code names no number) */
        for (int t = 0; t < 2; t++) {
            st_exr_set_threads(t == 0 ? 1 : 7);
            st_error_clear();
            assert_int_equal(st_exr_read(path("big.exr"), &many), ST_ERR_FORMAT);
            const char *why = strstr(st_error_detail(), "pixel data (");
            assert_non_null(strstr(st_error_detail(), "big.exr"));
            if (!why || !strpbrk(why, "0123456789"))
                fail_msg("on %d threads: %s", t == 0 ? 1 : 7, st_error_detail());
        }
        free(px);
    }
    st_exr_set_threads(0);
    /* a strata map round-trips through the direct read */
    st_map *m = random_map(&r, 1030, 1040, 2), *back = NULL;
    assert_int_equal(st_map_save(path("bigmap.exr"), m), ST_OK);
    st_load_info info;
    assert_int_equal(st_map_load(path("bigmap.exr"), NULL, &back, &info), ST_OK);
    assert_true(info.native);
    assert_true(tu_same_texels(back, m));
    st_map_destroy(&back);
    st_map_destroy(&m);
}

static int teardown(void **state)
{
    (void)state;
    return test_rmtree(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_exr_round_trip_exact),
        cmocka_unit_test(test_threaded_reads),
        cmocka_unit_test(test_png16_and_tga8_round_trips),
        cmocka_unit_test(test_import_layouts),
        cmocka_unit_test(test_canonicalize_on_import_reports_count),
        cmocka_unit_test(test_bad_files),
        cmocka_unit_test(test_failed_saves_leave_the_old_file),
        cmocka_unit_test(test_sigkill_during_save),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
