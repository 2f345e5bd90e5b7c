/* Allocation failures (build option STRATA_ALLOC_FAIL): a whole session of
 * load, GPU mirror, strokes, undo, redo and save is run again and again,
 * the n-th allocation failing in run n, until a run needs no more. Every
 * failure must be reported as an error (never a crash), leak nothing (the
 * sanitized build checks at exit), and leave the map in memory and the file
 * on disk either unchanged or wholly new. */
#define _POSIX_C_SOURCE 200809L
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "alloc.h"
#include "doc.h"
#include "gpu/gpu.h"
#include "headless.h"
#include "io.h"
#include "result.h"
#include "testutil.h"

#define W 20
#define H 14
#define MAX_STATES 16

static st_gl_context ctx;
static st_gpu *gpu;
static st_presets presets;
static st_script script;
static char dir[256];

static const char script_text[] = "stroke raise radius=4 : 3,3 15,9\n"
                                  "stroke add radius=3 height=0.7 : 10,2 12,12\n"
                                  "undo\n"
                                  "redo\n"
                                  "stroke carve radius=3 height=0.3 : 2,10 18,4\n"
                                  "stroke smooth radius=5 : 9,7\n"
                                  "undo\n";

/* The states of the map the session goes through without failures: [0] as
 * loaded, [k] after script line k, four floats a texel whatever the map
 * stores. */
static float states[MAX_STATES][W * H * 4];
static unsigned char *old_file;
static size_t old_file_n;
static const char *input = "in.exr"; /* the map the session loads */

static void record_state(const st_map *m, int state)
{
    for (size_t i = 0; i < (size_t)W * H; i++)
        st_texels_get(m->px, m->ch, i, states[state] + 4 * i);
}

static bool same_map(const st_map *m, int state)
{
    for (size_t i = 0; i < (size_t)W * H; i++) {
        float t[4];
        st_texels_get(m->px, m->ch, i, t);
        if (memcmp(t, states[state] + 4 * i, sizeof t))
            return false;
    }
    return true;
}

/* After a failed rebuild the document recovers on the next one: the CPU and
 * GPU pyramids then equal a full rebuild. */
static void check_recovers(st_doc *d, st_gpu_doc *gd)
{
    st_alloc_fail_at(0);
    /* before that, the GPU pyramids draw, or say why not (textures that a
     * failed update could not make again), and never crash */
    for (int s = 0; gd && s < 2; s++) {
        st_gpu_pyramid *p = st_gpu_doc_pyramid(gd, st_pyr_of(s, ST_REDUCE_GAP));
        st_gpu_pyramid *paper = st_gpu_doc_pyramid(gd, st_pyr_of(s, ST_REDUCE_PAPER));
        if (!p || !paper)
            continue;
        st_render_params rp = st_render_default(16, 12);
        rp.opts.surface = (st_surface)s;
        rp.view = ST_VIEW_INVERSIONS;
        unsigned char px[16 * 12 * 4];
        int rc = st_gpu_render(gpu, st_doc_map(d), p, paper, &rp, px, NULL);
        assert_true(rc == ST_OK || (rc == ST_ERR_NOMEM && strstr(st_error_detail(), "missing")));
    }
    assert_int_equal(st_doc_texels(d), ST_OK);
    assert_int_equal(st_doc_build_pyramids(d), ST_OK);
    assert_int_equal(st_doc_rebuild(d, NULL), ST_OK);
    for (int s = 0; s < 2; s++)
        for (int r = 0; r < 2; r++) {
            if (!st_doc_pyramid(d, st_pyr_of(s, r)))
                continue;
            assert_int_equal(st_pyramid_check(st_doc_pyramid(d, st_pyr_of(s, r)), st_doc_map(d)),
                             ST_OK);
            if (gd)
                assert_int_equal(st_gpu_pyramid_check(st_gpu_doc_pyramid(gd, st_pyr_of(s, r)),
                                                      st_doc_map(d)),
                                 ST_OK);
        }
}

typedef enum stage { LOAD, DOC, GPU_DOC, LINE, REBUILD, SAVE, DONE } stage;

/* One session. With `record`, fills `states`; else checks every failure
 * against them. Returns the stage that failed (DONE when none did). With
 * `lazy`, as the editor opens a map: the pyramids are made on the GPU, and
 * they and the map's texels are read back when the CPU needs them. */
static stage session(bool record, bool lazy, int *line)
{
    const char *in = test_path(dir, input), *out = test_path(dir, "out.exr");
    st_map *m = NULL;
    st_doc *d = NULL;
    st_gpu_doc *gd = NULL;
    stage failed = DONE;
    *line = -1;
    if (st_map_load(in, NULL, &m, NULL)) {
        assert_null(m);
        failed = LOAD;
        goto done;
    }
    if (record) {
        record_state(m, 0);
        assert_int_equal(m->ch, strcmp(input, "hf.exr") ? 4 : 1); /* as stored when loaded */
    }
    assert_true(same_map(m, 0));
    unsigned all = ST_DOC_SMOOTH_GAP | ST_DOC_SMOOTH_PAPER | ST_DOC_COLUMNS_GAP | ST_DOC_COLUMNS_PAPER;
    if (st_doc_create(m, all | (lazy ? ST_DOC_UNBUILT : 0), (size_t)16 << 20, &d)) {
        failed = DOC;
        goto done;
    }
    if (lazy ? st_gpu_doc_create_releasing(gpu, d, &gd) : st_gpu_doc_create(gpu, d, &gd)) {
        assert_null(gd);
        /* texels let go before the failure were read back: the map is whole */
        assert_false(st_doc_texels_away(d));
        assert_true(same_map(st_doc_map(d), 0));
        failed = GPU_DOC;
        goto done;
    }
    assert_true(st_doc_texels_away(d) == lazy);
    for (int i = 0; i < script.n; i++) {
        int rc = st_doc_apply(d, &script.cmds[i]);
        if (rc) {
            /* the stroke was refused: the map is as it was before it (and
             * still on the GPU alone if reading it back failed) */
            assert_int_equal(rc, ST_ERR_NOMEM);
            assert_non_null(strstr(st_error_detail(), "refused"));
            if (st_doc_texels_away(d))
                assert_true(lazy && i == 0); /* reading them back failed */
            else
                assert_true(same_map(st_doc_map(d), i));
            check_recovers(d, gd);
            assert_true(same_map(st_doc_map(d), i));
            *line = i + 1;
            failed = LINE;
            goto done;
        }
        if (record)
            record_state(st_doc_map(d), i + 1);
        assert_true(same_map(st_doc_map(d), i + 1));
        if (st_doc_rebuild(d, NULL)) {
            check_recovers(d, gd);
            *line = i + 1;
            failed = REBUILD;
            goto done;
        }
    }
    if (st_map_save(out, st_doc_map(d))) {
        /* the old file is there, whole, and nothing else */
        unsigned char *now;
        size_t n = read_bytes(out, &now);
        assert_int_equal(n, old_file_n);
        assert_int_equal(memcmp(now, old_file, n), 0);
        free(now);
        assert_true(test_no_temporaries(dir));
        failed = SAVE;
        goto done;
    }
done:
    st_alloc_fail_at(0);
    if (failed == DONE) {
        /* a failure the session absorbed must not have cost anything: the
         * pyramids are right, and the history takes the map back to the
         * loaded one and forth again, whole */
        check_recovers(d, gd);
        if (record)
            assert_int_equal(st_doc_map(d)->ch, 4); /* the add stroke widened a height field */
        int steps = st_history_undo_count(st_doc_history(d));
        for (int i = 0; i < steps; i++)
            assert_true(st_doc_undo(d));
        assert_true(same_map(st_doc_map(d), 0));
        for (int i = 0; i < steps; i++)
            assert_true(st_doc_redo(d));
        assert_true(same_map(st_doc_map(d), script.n));
    }
    if (failed == DONE || failed >= SAVE) {
        /* what is on disk is one whole map: the old one or the new one */
        st_map *back = NULL;
        assert_int_equal(st_map_load(out, NULL, &back, NULL), ST_OK);
        bool is_new = d && tu_same_texels(back, st_doc_map(d));
        unsigned char *now;
        size_t n = read_bytes(out, &now);
        bool is_old = n == old_file_n && !memcmp(now, old_file, n);
        free(now);
        assert_true(failed == DONE ? is_new : is_old);
        st_map_destroy(&back);
    }
    st_gpu_doc_destroy(&gd);
    st_doc_destroy(&d);
    if (failed < DOC)
        st_map_destroy(&m);
    return failed;
}

static void every_allocation_failure(bool lazy, const char *map)
{
    input = map;
    int line;
    assert_int_equal(session(true, false, &line), DONE);
    /* the file the save replaces: restore it before every run */
    const char *out = test_path(dir, "out.exr");
    long total = 0, stops[DONE + 1] = {0};
    for (long n = 1;; n++) {
        FILE *f = fopen(out, "wb");
        assert_non_null(f);
        assert_int_equal(fwrite(old_file, 1, old_file_n, f), old_file_n);
        fclose(f);
        st_alloc_fail_at(n);
        stage s = session(false, lazy, &line);
        if (!st_alloc_failed()) {
            assert_int_equal(s, DONE);
            total = n - 1;
            break;
        }
        /* DONE: a failure the session absorbed, where a fallback exists (a
         * pyramid without its search atlas) or inside OpenEXR's header
         * parsing, which recovers by itself */
        stops[s]++;
        assert_true(n < 200000);
    }
    print_message("%s, %s: %ld allocations in a session; a failure stopped it at the load %ld times, the "
                  "document %ld, the GPU mirror %ld, a stroke %ld, a rebuild %ld, the save %ld; "
                  "%ld were absorbed\n",
                  map, lazy ? "texels and pyramids read back" : "built on both sides", total,
                  stops[LOAD], stops[DOC], stops[GPU_DOC], stops[LINE], stops[REBUILD],
                  stops[SAVE], stops[DONE]);
    long failures[DONE + 1];
    memcpy(failures, stops, sizeof failures);
    assert_true(total > 50);
    assert_true(failures[LINE] > 0 && failures[SAVE] > 0 && failures[LOAD] > 0);
}

static void test_every_allocation_failure(void **state)
{
    (void)state;
    every_allocation_failure(false, "in.exr");
}

static void test_every_allocation_failure_reading_back(void **state)
{
    (void)state;
    every_allocation_failure(true, "in.exr");
}

/* A height field, stored in one channel: the add stroke widens the map, the
 * pyramids and the GPU copies, and every allocation of that can fail too. */
static void test_every_allocation_failure_widening(void **state)
{
    (void)state;
    every_allocation_failure(false, "hf.exr");
    every_allocation_failure(true, "hf.exr");
}

static int setup(void **state)
{
    (void)state;
    snprintf(dir, sizeof dir, "%s", test_tmpdir("alloc"));
    if (st_headless_create(NULL, &ctx) || st_gpu_create(&ctx, &gpu))
        return -1;
    if (st_presets_load_dir(st_presets_default_dir(), &presets, NULL) ||
        st_script_parse(script_text, &presets, &script))
        return -1;
    rng r = {8};
    st_map *m = random_map(&r, W, H, 1);
    m->tile_size = 8;
    int rc = st_map_save(test_path(dir, "in.exr"), m);
    /* its tops alone: a height field */
    st_map *hf = NULL;
    rc = rc ? rc : st_map_clone(m, &hf);
    if (!rc)
        tu_keep_channels(hf, 1);
    rc = rc ? rc : st_map_save(test_path(dir, "hf.exr"), hf);
    st_map_destroy(&hf);
    /* the old file of the save: another map */
    for (size_t i = 0; i < (size_t)W * H; i++)
        m->px[i * 4] *= 0.5f;
    st_map_canonicalize(m);
    rc = rc ? rc : st_map_save(test_path(dir, "out.exr"), m);
    st_map_destroy(&m);
    old_file_n = read_bytes(test_path(dir, "out.exr"), &old_file);
    return rc ? -1 : 0;
}

static int teardown(void **state)
{
    (void)state;
    free(old_file);
    st_script_free(&script);
    st_presets_free(&presets);
    st_gpu_destroy(&gpu);
    st_gl_context_destroy(&ctx);
    return test_rmtree(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_allocation_failure),
        cmocka_unit_test(test_every_allocation_failure_reading_back),
        cmocka_unit_test(test_every_allocation_failure_widening),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
