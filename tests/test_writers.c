/* Every writer against its reader: thousands of random images of every size
 * from 1x1 to 64x64, random contents of several kinds, float and half, read
 * back bit for bit. Also the half conversion, and the read-back check that
 * every save makes before its rename. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmocka.h>

#include "afile.h"
#include "export.h"
#include "intervals.h"
#include "io.h"
#include "pyramid.h"
#include "result.h"
#include "scenes.h"
#include "testutil.h"

static char dir[256];

static const char *path(const char *name) { return test_path(dir, name); }

static bool no_temporaries(void) { return test_no_temporaries(dir); }

/* Values of several kinds: uniform, sparse (mostly zero), a few levels
 * (compressible), signed (normal maps), and tiny or large magnitudes. */
static float random_value(rng *r, int kind)
{
    switch (kind) {
    case 0: return rng_f(r);
    case 1: return rng_u32(r) % 4 ? 0.0f : rng_f(r);
    case 2: return (float)rng_int(r, 0, 16) / 16.0f;
    case 3: return 2.0f * rng_f(r) - 1.0f;
    case 4: return rng_u32(r) % 8 ? 0.5f : rng_f(r);
    default: return ldexpf(rng_f(r), rng_int(r, -30, 20)) * (rng_u32(r) % 2 ? 1.0f : -1.0f);
    }
}

static uint32_t bits_of(float f)
{
    uint32_t u;
    memcpy(&u, &f, 4);
    return u;
}

static void random_image(rng *r, st_image *img, int w, int h, int nch)
{
    static const char *const names[] = {"R", "G", "B", "A", "Y", "height", "NX", "Z"};
    assert_int_equal(st_image_alloc(img, w, h, nch), ST_OK);
    int first = rng_int(r, 0, 7);
    for (int c = 0; c < nch; c++)
        snprintf(img->names[c], sizeof img->names[c], "%s", names[(first + c) % 8]);
    int kind = rng_int(r, 0, 5);
    for (size_t i = 0; i < (size_t)w * h * nch; i++)
        img->px[i] = random_value(r, kind);
}

/* `back` holds every channel of `img` by name, bit for bit (as halves
 * round them when `half`). */
static void expect_read_back(const st_image *img, const st_image *back, bool half,
                             const char *label)
{
    int w = img->w, h = img->h, nch = img->nch;
    assert_int_equal(back->w, w);
    assert_int_equal(back->h, h);
    assert_int_equal(back->nch, nch);
    for (int c = 0; c < nch; c++) {
        int bc = st_image_channel(back, img->names[c]);
        assert_true(bc >= 0);
        for (size_t i = 0; i < (size_t)w * h; i++) {
            float want = img->px[i * nch + c], got = back->px[i * nch + bc];
            if (half)
                want = st_half_to_float(st_half_from_float(want));
            if (bits_of(got) != bits_of(want))
                fail_msg("%s %dx%dx%d %s: texel %zu channel %s reads %.9g, wrote %.9g", label, w,
                         h, nch, half ? "half" : "float", i, img->names[c], got, want);
        }
    }
}

/* The EXR writer in float and half against the reader, and against the
 * check the writer itself made. */
static void test_exr_writer_round_trips(void **state)
{
    (void)state;
    rng r = {2024};
    size_t raw0 = st_exr_raw_chunks();
    int files = 0;
    for (int it = 0; it < 2500; it++) {
        int w = rng_int(&r, 1, 64), h = rng_int(&r, 1, 64), nch = rng_int(&r, 1, 4);
        bool half = rng_u32(&r) % 2;
        st_image img, back;
        random_image(&r, &img, w, h, nch);
        assert_int_equal(st_exr_write(path("w.exr"), &img, half ? ST_EXR_HALF : ST_EXR_FLOAT),
                         ST_OK);
        assert_int_equal(st_exr_read(path("w.exr"), &back), ST_OK);
        assert_int_equal(back.bits, half ? 16 : 32);
        expect_read_back(&img, &back, half, "native");
        st_image_free(&back);
        st_image_free(&img);
        files++;
    }
    size_t raw = st_exr_raw_chunks() - raw0;
    print_message("%d EXR files; %zu chunks compressed to exactly their raw size were stored raw\n",
                  files, raw);
    /* the case that corrupted small maps did occur, and read back right */
    assert_true(raw > 0);
    assert_true(no_temporaries());
}

/* Every compression strata can write, at small and odd sizes and at a size
 * read on several threads, float and half. */
static void test_every_compression(void **state)
{
    (void)state;
    rng r = {99};
    for (int c = 0; c < ST_EXR_COMPRESSIONS; c++)
        for (int it = 0; it < 40; it++) {
            bool big = it == 0;
            int w = big ? 1031 : rng_int(&r, 1, 64), h = big ? 1029 : rng_int(&r, 1, 64);
            int nch = big ? 4 : rng_int(&r, 1, 4);
            bool half = rng_u32(&r) % 2;
            st_image img, back;
            random_image(&r, &img, w, h, nch);
            assert_int_equal(st_exr_write_with(path("c.exr"), &img, half ? ST_EXR_HALF : ST_EXR_FLOAT,
                                               (st_exr_compression)c), ST_OK);
            assert_int_equal(st_exr_read(path("c.exr"), &back), ST_OK);
            char label[32];
            snprintf(label, sizeof label, "compression %d", c);
            expect_read_back(&img, &back, half, label);
            st_image_free(&back);
            st_image_free(&img);
        }
    assert_int_equal(st_exr_write_with(path("c.exr"), &(st_image){0}, ST_EXR_FLOAT,
                                       ST_EXR_COMPRESSIONS), ST_ERR_ARG);
    assert_true(no_temporaries());
}

/* Big images are encoded on several threads and written in order: the file
 * is the same bytes as the one the calling thread alone writes, in every
 * compression, float and half, at odd sizes, with 2, 3 and 8 threads. */
static void test_threaded_writes_are_the_same_bytes(void **state)
{
    (void)state;
    rng r = {4242};
    for (int k = 0; k < 2 * ST_EXR_COMPRESSIONS; k++) {
        int c = k / 2, w = 1025 + 2 * rng_int(&r, 0, 20), h = 1025 + 2 * rng_int(&r, 0, 20);
        bool half = k % 2;
        st_image img;
        random_image(&r, &img, w, h, 4);
        st_exr_type type = half ? ST_EXR_HALF : ST_EXR_FLOAT;
        st_exr_set_threads(1);
        assert_int_equal(st_exr_write_with(path("t1.exr"), &img, type, (st_exr_compression)c),
                         ST_OK);
        assert_int_equal(st_exr_write_threads(), 1);
        size_t n1 = 0, nt = 0;
        unsigned char *one = test_read_bytes(path("t1.exr"), &n1);
        for (int t = 0; t < 3; t++) {
            st_exr_set_threads(t == 0 ? 2 : t == 1 ? 3 : 8);
            assert_int_equal(st_exr_write_with(path("tn.exr"), &img, type, (st_exr_compression)c),
                             ST_OK);
            assert_int_equal(st_exr_write_threads(), t == 0 ? 2 : t == 1 ? 3 : 8);
            unsigned char *many = test_read_bytes(path("tn.exr"), &nt);
            if (nt != n1 || memcmp(one, many, n1))
                fail_msg("compression %d, %dx%d %s: %zu bytes on one thread, %zu on several, "
                         "not the same", c, w, h, half ? "half" : "float", n1, nt);
            free(many);
            st_image back;
            assert_int_equal(st_exr_read(path("tn.exr"), &back), ST_OK);
            expect_read_back(&img, &back, half, "threaded");
            st_image_free(&back);
        }
        free(one);
        st_image_free(&img);
    }
    st_exr_set_threads(0);
    assert_true(no_temporaries());
}

static void expect_same_files(const char *a, const char *b, const char *what)
{
    size_t na = 0, nb = 0;
    unsigned char *x = test_read_bytes(a, &na), *y = test_read_bytes(b, &nb);
    assert_non_null(x);
    assert_non_null(y);
    if (na != nb || memcmp(x, y, na))
        fail_msg("%s: %zu bytes, not the %zu of the same map in four channels", what, na, nb);
    free(x);
    free(y);
}

/* The native document (what save and `sculpt -o` write) and the pyramid dump. */
static void test_map_and_pyramid_round_trips(void **state)
{
    (void)state;
    rng r = {77};
    size_t raw0 = st_exr_raw_chunks();
    for (int it = 0; it < 500; it++) {
        int w = rng_int(&r, 1, 64), h = rng_int(&r, 1, 64);
        st_map *m = random_map(&r, w, h, rng_int(&r, 0, 2)), *back = NULL;
        m->depth = 1.0f + 50.0f * rng_f(&r);
        m->tile_size = 8 << rng_int(&r, 0, 3);
        /* two in three: one block, or a height field, in fewer channels */
        int keep = it % 3 == 0 ? 4 : it % 3 == 1 ? 2 : 1;
        tu_keep_channels(m, keep);
        st_map *wide = NULL;
        assert_int_equal(st_map_clone(m, &wide), ST_OK);
        st_map_narrow(m);
        assert_true(m->ch <= keep);
        /* the native compression, and each other one (the recovery file's RLE) */
        st_exr_compression c = it % 2 ? ST_EXR_NATIVE_COMPRESSION
                                       : (st_exr_compression)(it / 2 % ST_EXR_COMPRESSIONS);
        assert_int_equal(st_map_save_with(path("m.exr"), m, c), ST_OK);
        /* a map in fewer channels writes the bytes of the same map in four
         * (the channels it leaves out are written as their zeros), in
         * float and in half */
        assert_int_equal(st_map_save_with(path("w.exr"), wide, c), ST_OK);
        expect_same_files(path("m.exr"), path("w.exr"), "a narrow map's file");
        if (it % 7 == 0) {
            assert_int_equal(st_map_write_rgba(path("mh.exr"), m, ST_EXR_HALF, c, false), ST_OK);
            assert_int_equal(st_map_write_rgba(path("wh.exr"), wide, ST_EXR_HALF, c, false), ST_OK);
            expect_same_files(path("mh.exr"), path("wh.exr"), "a narrow map's half file");
        }
        st_load_info info;
        assert_int_equal(st_map_load(path("m.exr"), NULL, &back, &info), ST_OK);
        assert_int_equal(info.canonicalized, 0);
        assert_int_equal(back->w, w);
        assert_int_equal(back->h, h);
        assert_int_equal(back->ch, m->ch); /* loaded in the channels it needs */
        assert_true(tu_same_texels(back, m));
        assert_true(back->depth == m->depth);
        assert_int_equal(back->tile_size, m->tile_size);
        st_map_destroy(&back);
        if (it % 5 == 0) {
            /* both models: the smooth one's level 0, the bounds, is computed for the dump */
            st_surface sf = (st_surface)(it / 10 % 2);
            st_reduce red = (st_reduce)(it / 5 % 2);
            st_pyramid *p = NULL;
            assert_int_equal(st_pyramid_create_for(m, sf, red, &p), ST_OK);
            assert_int_equal(st_pyramid_save_dir(p, m, NULL, path("pyr")), ST_OK);
            for (int k = 0; k < p->levels; k++) {
                char name[64];
                snprintf(name, sizeof name, "pyr/level_%02d.exr", k);
                st_image img;
                assert_int_equal(st_exr_read(path(name), &img), ST_OK);
                assert_int_equal(img.w, p->lv[k].w);
                assert_int_equal(img.h, p->lv[k].h);
                int ch[4] = {st_image_channel(&img, "R"), st_image_channel(&img, "G"), st_image_channel(&img, "B"),
                             st_image_channel(&img, "A")};
                for (size_t i = 0; i < (size_t)img.w * img.h; i++) {
                    float t[4];
                    st_pyramid_get(p, m, k, (int)(i % (size_t)img.w), (int)(i / (size_t)img.w), t);
                    for (int c = 0; c < 4; c++)
                        assert_int_equal(bits_of(img.px[i * 4 + ch[c]]), bits_of(t[c]));
                }
                st_image_free(&img);
            }
            /* and the pyramid of the narrow map dumps as the wide one's */
            st_pyramid *pw = NULL;
            assert_int_equal(st_pyramid_create_for(wide, sf, red, &pw), ST_OK);
            assert_int_equal(st_pyramid_save_dir(pw, wide, NULL, path("pyrw")), ST_OK);
            for (int k = 0; k < p->levels; k++) {
                char a[64], b[64];
                snprintf(a, sizeof a, "pyr/level_%02d.exr", k);
                snprintf(b, sizeof b, "pyrw/level_%02d.exr", k);
                expect_same_files(path(a), path(b), "a narrow map's pyramid level");
            }
            st_pyramid_destroy(&pw);
            st_pyramid_destroy(&p);
        }
        st_map_destroy(&wide);
        st_map_destroy(&m);
    }
    print_message("%zu equal-size chunks stored raw in maps and pyramid dumps\n",
                  st_exr_raw_chunks() - raw0);
    assert_true(no_temporaries());
}

/* A random map of up to max_w x max_h texels that needs at most 1, 2 or 4
 * channels (a height field, one block, anything) as `it` goes round. */
static st_map *random_kept(rng *r, int it, int max_w, int max_h)
{
    int w = rng_int(r, 1, max_w), h = rng_int(r, 1, max_h);
    st_map *m = random_map(r, w, h, 2);
    tu_keep_channels(m, it % 3 == 0 ? 1 : it % 3 == 1 ? 2 : 4);
    return m;
}

/* A map's file says the channels its texels need (strataChannels), and a
 * load reads only those: a height field into one, one block into two. A
 * file that says too few (written by hand, or damaged) is read whole, with
 * every value, wherever its first texel that says otherwise sits. */
static void test_map_files_say_their_channels(void **state)
{
    (void)state;
    rng r = {99};
    for (int it = 0; it < 60; it++) {
        st_map *m = random_kept(&r, it, 300, 90);
        int w = m->w, h = m->h;
        int need = st_map_channels_needed(m);
        /* saved from four channels: the file says what the texels need */
        assert_int_equal(st_map_save(path("n.exr"), m), ST_OK);
        st_image img;
        assert_int_equal(st_exr_read_map(path("n.exr"), &img), ST_OK);
        assert_int_equal(img.nch, need);
        assert_int_equal(img.pad, 4 - need);
        static const char *const rgba[4] = {"R", "G", "B", "A"};
        for (int c = 0; c < 4; c++) /* the channels left out are named, in layer order */
            assert_string_equal(img.names[c], rgba[c]);
        st_image_free(&img);
        st_map *back = NULL;
        st_load_info info;
        assert_int_equal(st_map_load(path("n.exr"), NULL, &back, &info), ST_OK);
        assert_int_equal(back->ch, need);
        assert_true(info.native);
        assert_true(tu_same_texels(back, m));
        st_map_destroy(&back);
        /* a file that says fewer channels than one of its texels needs */
        if (need < 4) {
            size_t at = (size_t)rng_int(&r, 0, w * h - 1);
            float *t = m->px + 4 * at;
            st_interval iv[2] = {{0.05f, 0.1f}, {0.5f, 0.9f}};
            st_cover_intervals(iv, 2, t); /* two blocks, and a bottom off the floor */
            st_image lie = {.w = w, .h = h, .nch = 4, .px = m->px, .need = need};
            st_image_name_rgba(&lie);
            assert_int_equal(st_exr_write(path("lie.exr"), &lie, ST_EXR_FLOAT), ST_OK);
            assert_int_equal(st_exr_read_map(path("lie.exr"), &img), ST_OK);
            assert_int_equal(img.nch, 4);
            assert_int_equal(img.pad, 0);
            st_image_free(&img);
            assert_int_equal(st_map_load(path("lie.exr"), NULL, &back, &info), ST_OK);
            assert_int_equal(back->ch, 4);
            assert_true(tu_same_texels(back, m));
            st_map_destroy(&back);
        }
        st_map_destroy(&m);
    }
    /* big enough for several threads, in float and half: a file whose one
     * texel that says otherwise sits near its end is read whole, as the
     * plain read of every channel gives it */
    st_map *big = NULL;
    assert_int_equal(st_scene_create("single", 1100, 1000, &big), ST_OK);
    assert_int_equal(st_map_fit(big, 4), ST_OK);
    float t[4];
    st_interval iv[2] = {{0.05f, 0.1f}, {0.5f, 0.9f}};
    st_cover_intervals(iv, 2, t);
    st_map_put(big, 1000, 997, t);
    for (int half = 0; half < 2; half++) {
        st_image lie = {.w = big->w, .h = big->h, .nch = 4, .px = big->px, .need = 1};
        st_image_name_rgba(&lie);
        assert_int_equal(st_exr_write(path("big.exr"), &lie, half ? ST_EXR_HALF : ST_EXR_FLOAT),
                         ST_OK);
        st_image a, b;
        assert_int_equal(st_exr_read_map(path("big.exr"), &a), ST_OK);
        assert_int_equal(st_exr_read_layers(path("big.exr"), &b), ST_OK);
        assert_int_equal(a.nch, 4);
        assert_int_equal(a.pad, 0);
        assert_int_equal(memcmp(a.px, b.px, (size_t)big->w * big->h * 4 * sizeof(float)), 0);
        assert_string_equal(a.sample, half ? "half" : "float32");
        st_image_free(&a);
        st_image_free(&b);
        /* and without the texel, the file is read into one channel */
        st_map *hf = NULL;
        assert_int_equal(st_scene_create("single", 1100, 1000, &hf), ST_OK);
        lie.nch = 1;
        lie.pad = 3;
        lie.px = hf->px;
        assert_int_equal(st_exr_write(path("big.exr"), &lie, half ? ST_EXR_HALF : ST_EXR_FLOAT),
                         ST_OK);
        assert_int_equal(st_exr_read_map(path("big.exr"), &a), ST_OK);
        assert_int_equal(a.nch, 1);
        assert_string_equal(a.sample, half ? "half" : "float32");
        for (size_t i = 0; i < (size_t)hf->w * hf->h; i++)
            if (half ? a.px[i] != st_half_to_float(st_half_from_float(hf->px[i]))
                     : memcmp(&a.px[i], &hf->px[i], sizeof(float)))
                fail_msg("texel %zu: %g read as %g", i, hf->px[i], a.px[i]);
        st_image_free(&a);
        st_map_destroy(&hf);
        lie.nch = 4;
        lie.pad = 0;
    }
    st_map_destroy(&big);
    assert_true(no_temporaries());
}

/* The editor's export button (st_export_all) writes the height as RGBA,
 * whatever channels the map stores: read back, it holds the map's texels bit
 * for bit, at odd sizes, and says nothing of the channels (strataChannels is
 * the document's), so every channel is read. */
static void test_export_all_writes_the_texels(void **state)
{
    (void)state;
    rng r = {515};
    for (int it = 0; it < 12; it++) {
        st_map *m = random_kept(&r, it, 90, 70);
        int w = m->w, h = m->h;
        st_map_narrow(m);
        int files = -1, surfaces = st_export_surfaces(m);
        assert_int_equal(st_export_all(m, path("ex"), ST_NORMALS_GL, &files), ST_OK);
        /* as many as it says, each there */
        assert_int_equal(files, 3 + 2 * surfaces);
        for (int k = 0; k < surfaces; k++) {
            char name[64];
            snprintf(name, sizeof name, "ex_layer%d_normal.png", k);
            assert_int_equal(access(path(name), F_OK), 0);
            remove(path(name));
        }
        st_image img;
        assert_int_equal(st_exr_read_map(path("ex.height.exr"), &img), ST_OK);
        assert_int_equal(img.nch, 4);
        assert_int_equal(img.pad, 0);
        assert_int_equal(img.w, w);
        assert_int_equal(img.h, h);
        for (size_t i = 0; i < (size_t)w * (size_t)h; i++) {
            float t[4];
            st_texels_get(m->px, m->ch, i, t);
            if (memcmp(t, img.px + 4 * i, sizeof t))
                fail_msg("%dx%d in %d channels: texel %zu written wrong", w, h, m->ch, i);
        }
        st_image_free(&img);
        st_map_destroy(&m);
    }
    assert_true(no_temporaries());
}

/* PNG at 8 and 16 bits and TGA at 8: the samples read back are the rounded
 * values, exactly. */
static void test_png_and_tga_round_trips(void **state)
{
    (void)state;
    rng r = {5};
    for (int it = 0; it < 600; it++) {
        int w = rng_int(&r, 1, 64), h = rng_int(&r, 1, 64), nch = rng_int(&r, 1, 4);
        int fmt = rng_int(&r, 0, 2); /* png16, png8, tga */
        st_image img, back;
        random_image(&r, &img, w, h, nch);
        const char *file = path(fmt == 2 ? "w.tga" : "w.png");
        int rc = fmt == 2 ? st_tga_write(file, &img) : st_png_write(file, &img, fmt ? 8 : 16);
        assert_int_equal(rc, ST_OK);
        assert_int_equal(st_stb_read(file, &back), ST_OK);
        assert_int_equal(back.w, w);
        assert_int_equal(back.h, h);
        assert_int_equal(back.nch, nch);
        float scale = fmt == 0 ? 65535.0f : 255.0f;
        for (size_t i = 0; i < (size_t)w * h * nch; i++) {
            float v = img.px[i] < 0.0f ? 0.0f : img.px[i] > 1.0f ? 1.0f : img.px[i];
            long want = lroundf(v * scale), got = lroundf(back.px[i] * scale);
            if (want != got)
                fail_msg("%s %dx%dx%d: sample %zu reads %ld, wrote %ld", fmt == 2 ? "tga" : "png",
                         w, h, nch, i, got, want);
        }
        st_image_free(&back);
        st_image_free(&img);
    }
    /* the RGB screenshots and renders */
    for (int it = 0; it < 100; it++) {
        int w = rng_int(&r, 1, 64), h = rng_int(&r, 1, 64);
        bool up = rng_u32(&r) % 2;
        unsigned char *px = malloc((size_t)w * h * 4);
        for (size_t i = 0; i < (size_t)w * h * 4; i++)
            px[i] = (unsigned char)rng_u32(&r);
        assert_int_equal(st_png_write_rgb8(path("s.png"), w, h, px, up), ST_OK);
        st_image back;
        assert_int_equal(st_stb_read(path("s.png"), &back), ST_OK);
        assert_int_equal(back.nch, 3);
        for (int y = 0; y < h; y++)
            for (int x = 0; x < w; x++)
                for (int c = 0; c < 3; c++) {
                    unsigned char want = px[((size_t)(up ? h - 1 - y : y) * w + x) * 4 + c];
                    assert_int_equal(lroundf(back.px[((size_t)y * w + x) * 3 + c] * 255.0f), want);
                }
        st_image_free(&back);
        /* and as RGBA, the alpha kept (render's images) */
        assert_int_equal(st_png_write_rgba8(path("s4.png"), w, h, px, up), ST_OK);
        assert_int_equal(st_stb_read(path("s4.png"), &back), ST_OK);
        assert_int_equal(back.nch, 4);
        for (int y = 0; y < h; y++)
            for (int x = 0; x < w; x++)
                for (int c = 0; c < 4; c++) {
                    unsigned char want = px[((size_t)(up ? h - 1 - y : y) * w + x) * 4 + c];
                    assert_int_equal(lroundf(back.px[((size_t)y * w + x) * 4 + c] * 255.0f), want);
                }
        st_image_free(&back);
        free(px);
    }
    assert_true(no_temporaries());
}

/* 16-bit codes of values in [0,1], as every 16-bit writer rounds them. */
static long code16(float v) { return lroundf((v < 0.0f ? 0.0f : v > 1.0f ? 1.0f : v) * 65535.0f); }

/* The other writers, over the same sizes: RAW16, signed values (normal
 * maps) moved into [0,1], text, and the per-surface layer files. */
static void test_raw16_signed_text_and_layer_round_trips(void **state)
{
    (void)state;
    rng r = {17};
    for (int it = 0; it < 200; it++) {
        int w = rng_int(&r, 1, 64), h = rng_int(&r, 1, 64);
        st_image img, back;
        random_image(&r, &img, w, h, 1);
        assert_int_equal(st_raw16_write(path("w.r16"), &img), ST_OK);
        assert_int_equal(st_raw16_read(path("w.r16"), w, h, &back), ST_OK);
        for (size_t i = 0; i < (size_t)w * h; i++)
            if (code16(back.px[i]) != code16(img.px[i]))
                fail_msg("raw16 %dx%d: sample %zu reads %ld, wrote %ld", w, h, i,
                         code16(back.px[i]), code16(img.px[i]));
        st_image_free(&back);
        st_image_free(&img);
    }
    for (int it = 0; it < 100; it++) {
        int w = rng_int(&r, 1, 64), h = rng_int(&r, 1, 64), nch = rng_int(&r, 1, 4);
        float *v = malloc((size_t)w * h * nch * sizeof *v);
        for (size_t i = 0; i < (size_t)w * h * nch; i++)
            v[i] = 2.0f * rng_f(&r) - 1.0f;
        static const char *const names[4] = {"R", "G", "B", "A"};
        assert_int_equal(st_write_by_extension(path("n.png"), w, h, nch, v, names, false, true),
                         ST_OK);
        st_image back;
        assert_int_equal(st_stb_read(path("n.png"), &back), ST_OK);
        assert_int_equal(back.nch, nch);
        for (size_t i = 0; i < (size_t)w * h * nch; i++)
            if (code16(back.px[i]) != code16(0.5f + 0.5f * v[i]))
                fail_msg("signed %dx%dx%d: sample %zu reads %ld, wrote %g", w, h, nch, i,
                         code16(back.px[i]), v[i]);
        st_image_free(&back);
        free(v);
    }
    for (int it = 0; it < 100; it++) {
        size_t n = (size_t)rng_int(&r, 0, 5000);
        char *text = malloc(n + 1);
        for (size_t i = 0; i < n; i++)
            text[i] = (char)rng_int(&r, 1, 255);
        text[n] = '\0';
        assert_int_equal(st_text_write(path("t.txt"), text), ST_OK);
        size_t got_n = 0;
        unsigned char *got = test_read_bytes(path("t.txt"), &got_n);
        assert_non_null(got);
        assert_int_equal(got_n, n);
        assert_int_equal(memcmp(got, text, n), 0);
        free(got);
        free(text);
    }
    for (int it = 0; it < 30; it++) {
        int w = rng_int(&r, 1, 64), h = rng_int(&r, 1, 64);
        st_map *m = random_map(&r, w, h, 2);
        float *nx = NULL, *ny = NULL;
        assert_int_equal(st_export_normals(m, ST_NORMALS_GL, &nx, &ny), ST_OK);
        int surfaces = st_export_surfaces(m);
        assert_int_equal(st_export_layers(path("lay"), m, nx, ny, surfaces, false), ST_OK);
        for (int s = 0; s < surfaces; s++) {
            char name[32];
            snprintf(name, sizeof name, "lay_layer%d.png", s);
            st_image back;
            assert_int_equal(st_stb_read(path(name), &back), ST_OK);
            assert_int_equal(back.nch, 1);
            for (size_t i = 0; i < (size_t)w * h; i++) {
                const float *t = m->px + i * 4;
                float want = st_surface_present(t, s) ? t[s] : 0.0f;
                if (code16(back.px[i]) != code16(want))
                    fail_msg("layer %d of %dx%d: texel %zu reads %ld, holds %g", s, w, h, i,
                             code16(back.px[i]), want);
            }
            st_image_free(&back);
        }
        free(nx);
        free(ny);
        st_map_destroy(&m);
    }
    assert_true(no_temporaries());
}

/* Every half value converts to float and back to itself; every float rounds
 * to the nearest half (ties to even), checked against a search in double. */
static void test_half_conversion(void **state)
{
    (void)state;
    for (uint32_t h = 0; h < 65536; h++) {
        float f = st_half_to_float((uint16_t)h);
        if (isnan(f)) {
            assert_true(isnan(st_half_to_float(st_half_from_float(f))));
            continue;
        }
        assert_int_equal(st_half_from_float(f), h);
    }
    rng r = {9};
    for (int i = 0; i < 200000; i++) {
        float f = ldexpf(rng_f(&r), rng_int(&r, -27, 15)) * (rng_u32(&r) % 2 ? 1.0f : -1.0f);
        uint16_t h = st_half_from_float(f);
        double got = st_half_to_float(h), err = fabs(got - f);
        /* neighbours of the chosen half are no closer */
        for (int d = -1; d <= 1; d += 2) {
            uint16_t n = (uint16_t)(h + d);
            if ((n & 0x7fffu) > 0x7bffu || ((h ^ n) & 0x8000u))
                continue;
            double en = fabs((double)st_half_to_float(n) - f);
            assert_true(err <= en);
            if (err == en)
                assert_int_equal(h & 1u, 0); /* a tie goes to the even half */
        }
    }
    assert_int_equal(st_half_from_float(70000.0f), 0x7c00);
    assert_int_equal(st_half_from_float(-INFINITY), 0xfc00);
}

static int refuse(const char *tmp, void *user)
{
    (void)user;
    struct stat sb;
    assert_int_equal(stat(tmp, &sb), 0); /* the check sees the finished file */
    assert_int_equal(sb.st_size, 7);
    return st_fail(ST_ERR_IO, "the file read back differs from what was written");
}

/* The check before the rename finds a damaged file; a failed check keeps the
 * old file and says so. */
static void test_save_check(void **state)
{
    (void)state;
    rng r = {31};
    st_image img;
    random_image(&r, &img, 33, 17, 4);
    assert_int_equal(st_exr_write(path("v.exr"), &img, ST_EXR_FLOAT), ST_OK);
    assert_int_equal(st_exr_verify(path("v.exr"), &img, ST_EXR_FLOAT), ST_OK);
    /* what the file holds is float: the half check does not accept it */
    assert_int_equal(st_exr_verify(path("v.exr"), &img, ST_EXR_HALF), ST_ERR_IO);
    /* change one value in memory: the check names the texel */
    float keep = img.px[(5 * 33 + 7) * 4 + 2];
    img.px[(5 * 33 + 7) * 4 + 2] = keep + 1.0f;
    assert_int_equal(st_exr_verify(path("v.exr"), &img, ST_EXR_FLOAT), ST_ERR_IO);
    assert_non_null(strstr(st_error_detail(), "(7,5)"));
    img.px[(5 * 33 + 7) * 4 + 2] = keep;
    /* damage the last byte of the file (inside the last chunk) */
    FILE *f = fopen(path("v.exr"), "r+b");
    assert_non_null(f);
    fseek(f, -1, SEEK_END);
    int c = fgetc(f);
    fseek(f, -1, SEEK_END);
    fputc(c ^ 0x5a, f);
    fclose(f);
    assert_int_equal(st_exr_verify(path("v.exr"), &img, ST_EXR_FLOAT), ST_ERR_IO);

    /* a check that fails: the old file stays, nothing is left behind */
    assert_int_equal(st_exr_write(path("keep.exr"), &img, ST_EXR_FLOAT), ST_OK);
    st_afile af;
    assert_int_equal(st_afile_open(&af, path("keep.exr")), ST_OK);
    assert_int_equal(st_afile_write(&af, "garbage", 7), ST_OK);
    assert_int_equal(st_afile_commit_checked(&af, refuse, NULL), ST_ERR_IO);
    assert_non_null(strstr(st_error_detail(), "old file is unchanged"));
    assert_int_equal(st_exr_verify(path("keep.exr"), &img, ST_EXR_FLOAT), ST_OK);
    assert_true(no_temporaries());
    st_image_free(&img);
}

static int setup(void **state)
{
    (void)state;
    snprintf(dir, sizeof dir, "%s", test_tmpdir("writers"));
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    return test_rmtree(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_half_conversion),
        cmocka_unit_test(test_exr_writer_round_trips),
        cmocka_unit_test(test_every_compression),
        cmocka_unit_test(test_threaded_writes_are_the_same_bytes),
        cmocka_unit_test(test_map_and_pyramid_round_trips),
        cmocka_unit_test(test_map_files_say_their_channels),
        cmocka_unit_test(test_export_all_writes_the_texels),
        cmocka_unit_test(test_png_and_tga_round_trips),
        cmocka_unit_test(test_raw16_signed_text_and_layer_round_trips),
        cmocka_unit_test(test_save_check),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
