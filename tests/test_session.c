/* The editor's session (editor/session.h) with no window, on a headless GL
 * context: random strokes, undos, saves, opens and answers against a model
 * of what must hold (what is on disk, what is unsaved, the recovery file),
 * and the cases one by one. */
#define _POSIX_C_SOURCE 200809L
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "brush.h"
#include "headless.h"
#include "progress.h"
#include "result.h"
#include "scenes.h"
#include "session.h"
#include "testutil.h"

static st_gl_context ctx;
static st_gpu *gpu;
static char dir[4096], rec[4200];
static int replaced_calls;

static void on_replaced(void *user)
{
    (void)user;
    replaced_calls++;
}

static bool exists(const char *path)
{
    struct stat sb;
    return stat(path, &sb) == 0;
}

/* Whether the file at `path` holds the map's texels. */
static bool file_holds(const char *path, const st_map *m)
{
    st_map *f = NULL;
    st_load_opts lo = {0};
    if (st_map_load(path, &lo, &f, NULL))
        return false;
    bool same = f->w == m->w && f->h == m->h && tu_same_texels(f, m);
    st_map_destroy(&f);
    return same;
}

/* Whether the file at `path` holds the document's map (whose texels may be
 * on the GPU only: read back first, as the session's saves do). */
static bool file_holds_doc(const char *path, st_doc *d)
{
    assert_int_equal(st_doc_texels(d), ST_OK);
    return file_holds(path, st_doc_map(d));
}

/* No recovery file in any slot. */
static void clear_recovery(void)
{
    for (int k = 0; k < ST_RECOVERY_SLOTS; k++) {
        char p[4096], mark[4200];
        st_session_recovery_slot(k, p, sizeof p);
        snprintf(mark, sizeof mark, "%s.seen", p);
        remove(p);
        remove(mark);
    }
}

/* A map file of its own in the test's folder. */
static void write_map(rng *r, const char *name, int w, int h, char *path, size_t n)
{
    snprintf(path, n, "%s/%s", dir, name);
    st_map *m = random_map(r, w, h, rng_int(r, 0, 2));
    assert_int_equal(st_map_save(path, m), ST_OK);
    st_map_destroy(&m);
}

/* A session on the map at `path`, as the editor starts one. */
static void start(st_session *s, const char *path)
{
    memset(s, 0, sizeof *s);
    s->gpu = gpu;
    s->replaced = on_replaced;
    s->autosave_every = 60.0;
    s->last_autosave = st_seconds();
    st_map *m = NULL;
    st_load_info info;
    assert_int_equal(st_map_load(path, &s->load, &m, &info), ST_OK);
    assert_int_equal(st_doc_create(m, ST_DOC_SMOOTH_GAP | ST_DOC_UNBUILT, ST_HISTORY_DEFAULT_CAP,
                                   &s->doc),
                     ST_OK);
    assert_int_equal(st_gpu_doc_create_releasing(gpu, s->doc, &s->gdoc), ST_OK);
    st_session_save_path_for(path, info.native, s->save_path, sizeof s->save_path);
    s->saved_state = st_history_state(st_doc_history(s->doc));
}

/* A random stroke on the document, as a drag in the editor makes one. */
static void stroke(rng *r, st_session *s)
{
    static const st_brush_kind kinds[] = {ST_BRUSH_RAISE, ST_BRUSH_LOWER, ST_BRUSH_ADD,
                                          ST_BRUSH_CARVE, ST_BRUSH_SMOOTH};
    st_brush b;
    st_brush_defaults(&b, kinds[rng_int(r, 0, 4)]);
    const st_map *m = st_doc_map(s->doc);
    b.radius = 1.0f + rng_f(r) * 0.3f * (float)(m->w > m->h ? m->w : m->h);
    b.strength = 0.2f + 0.8f * rng_f(r);
    b.height = rng_f(r);
    float pts[6];
    int n = rng_int(r, 1, 3);
    for (int k = 0; k < n; k++) {
        pts[2 * k] = rng_f(r) * (float)m->w;
        pts[2 * k + 1] = rng_f(r) * (float)m->h;
    }
    s->dirty = true; /* as the editor marks a stroke begun */
    int rc = st_doc_stroke(s->doc, &b, rng_int(r, -1, 3), pts, n);
    st_session_stroke_done(s, rc, 0);
    assert_int_equal(rc, ST_OK);
}

/* Random strokes, undos, redos, saves, autosaves, opens and their answers.
 * After each step: unsaved changes are there exactly where the history
 * differs from the state saved last; with none, the file saves go to holds
 * the map; a successful autosave leaves the map in the recovery file; a
 * question never outlives the changes it was asked about; and what was let
 * go on purpose takes the recovery file this session wrote with it. */
static void test_random_sessions(void **state)
{
    (void)state;
    rng r = {0x5e55109};
    for (int trial = 0; trial < 30; trial++) {
        char a[4300], b[4300];
        int w = rng_int(&r, 9, 60), h = rng_int(&r, 9, 60);
        write_map(&r, "a.exr", w, h, a, sizeof a);
        write_map(&r, "b.exr", rng_int(&r, 9, 60), rng_int(&r, 9, 60), b, sizeof b);
        clear_recovery();
        st_session s;
        start(&s, a);
        replaced_calls = 0;
        int opens = 0;
        for (int step = 0; step < 60; step++) {
            int op = rng_int(&r, 0, 99);
            if (op < 35) {
                stroke(&r, &s);
            } else if (op < 45) {
                if (st_doc_undo(s.doc))
                    st_session_note_changes(&s);
            } else if (op < 52) {
                if (st_doc_redo(s.doc))
                    st_session_note_changes(&s);
            } else if (op < 62) {
                assert_int_equal(st_session_save(&s, s.save_path), ST_OK);
                assert_false(s.dirty);
                assert_string_equal(s.save_error, "");
                assert_false(exists(rec)); /* the recovery file goes with the saved work */
            } else if (op < 72) {
                s.last_autosave = 0.0; /* due */
                s.autosave_every = 1.0;
                bool had = exists(rec);
                assert_int_equal(st_session_autosave(&s, st_seconds()), ST_OK);
                /* only unsaved changes are written */
                assert_true(s.dirty ? file_holds_doc(rec, s.doc) : exists(rec) == had);
            } else {
                bool dirty = s.dirty;
                const char *other = rng_int(&r, 0, 1) ? a : b;
                st_session_request_open(&s, other, ST_DOC_SMOOTH_GAP);
                if (!dirty) {
                    opens++; /* opened at once */
                    assert_int_equal(s.ask.kind, ST_ASK_NONE);
                    continue;
                }
                assert_true(st_session_asked(&s, ST_ASK_OPEN));
                assert_int_equal(replaced_calls, opens);
                int pick = rng_int(&r, 0, 3);
                if (pick == 3) { /* another stroke voids the question */
                    stroke(&r, &s);
                    if (st_history_state(st_doc_history(s.doc)) != s.ask.state)
                        assert_int_equal(s.ask.kind, ST_ASK_NONE);
                    continue;
                }
                const st_map *before = st_doc_map(s.doc);
                bool own_recovery = s.wrote_recovery && exists(rec);
                st_answer ans = pick == 0 ? ST_ANSWER_SAVE : pick == 1 ? ST_ANSWER_DISCARD
                                                                      : ST_ANSWER_CANCEL;
                char saved_to[4096];
                snprintf(saved_to, sizeof saved_to, "%s", s.save_path);
                st_map *kept = NULL;
                assert_int_equal(st_doc_texels(s.doc), ST_OK);
                assert_int_equal(st_map_clone(before, &kept), ST_OK);
                st_session_answer(&s, ans, ST_DOC_SMOOTH_GAP);
                assert_int_equal(s.ask.kind, ST_ASK_NONE);
                if (ans == ST_ANSWER_CANCEL) {
                    assert_ptr_equal(st_doc_map(s.doc), before); /* kept, still unsaved */
                    assert_true(s.dirty);
                    assert_int_equal(replaced_calls, opens);
                } else {
                    opens++;
                    assert_int_equal(replaced_calls, opens);
                    assert_false(s.dirty);
                    assert_string_equal(s.save_path, other);
                    if (ans == ST_ANSWER_SAVE) /* the changes are on disk */
                        assert_true(file_holds(saved_to, kept));
                    if (ans == ST_ANSWER_DISCARD && own_recovery) /* let go on purpose */
                        assert_false(exists(rec));
                    if (ans == ST_ANSWER_DISCARD)
                        assert_false(s.wrote_recovery);
                }
                st_map_destroy(&kept);
            }
            assert_int_equal(s.dirty, st_history_state(st_doc_history(s.doc)) != s.saved_state);
            if (!s.dirty)
                assert_true(file_holds_doc(s.save_path, s.doc));
            if (s.ask.kind != ST_ASK_NONE)
                assert_int_equal(s.ask.state, st_history_state(st_doc_history(s.doc)));
        }
        assert_int_equal(replaced_calls, opens);
        st_session_end(&s, 0);
        assert_null(s.doc);
        assert_null(s.gdoc);
    }
}

/* Quit asks when there are unsaved changes: cancel keeps them, save writes
 * them, and quitting without them lets this session's recovery file go;
 * a session that ends with changes nobody let go keeps it. */
static void test_quit(void **state)
{
    (void)state;
    rng r = {77};
    char a[4300];
    write_map(&r, "q.exr", 31, 23, a, sizeof a);
    for (int ans = 0; ans < 4; ans++) {
        clear_recovery();
        st_session s;
        start(&s, a);
        stroke(&r, &s);
        s.last_autosave = 0.0;
        s.autosave_every = 1.0;
        assert_int_equal(st_session_autosave(&s, st_seconds()), ST_OK);
        assert_true(exists(rec) && s.wrote_recovery);
        if (ans == 3) { /* no question answered: the changes stay in the recovery file */
            st_map *kept = NULL;
            assert_int_equal(st_doc_texels(s.doc), ST_OK);
            assert_int_equal(st_map_clone(st_doc_map(s.doc), &kept), ST_OK);
            st_session_end(&s, 0);
            assert_true(file_holds(rec, kept));
            st_map_destroy(&kept);
            continue;
        }
        st_session_ask(&s, ST_ASK_QUIT, NULL);
        assert_true(st_session_asked(&s, ST_ASK_QUIT));
        assert_string_equal(s.message, ""); /* the question is what the panel says */
        st_map *kept = NULL;
        assert_int_equal(st_doc_texels(s.doc), ST_OK);
        assert_int_equal(st_map_clone(st_doc_map(s.doc), &kept), ST_OK);
        st_session_answer(&s, ans == 0 ? ST_ANSWER_CANCEL : ans == 1 ? ST_ANSWER_SAVE
                                                                     : ST_ANSWER_DISCARD,
                          ST_DOC_SMOOTH_GAP);
        assert_int_equal(s.quit, ans != 0);
        assert_int_equal(s.dirty, ans == 0);
        if (ans == 0)
            assert_non_null(strstr(s.message, "not quit"));
        if (ans == 1)
            assert_true(file_holds(a, kept));
        st_session_end(&s, 0);
        /* cancelled: the changes are unsaved still, and kept */
        assert_int_equal(exists(rec), ans == 0);
        st_map_destroy(&kept);
    }
}

/* A save that fails keeps the changes and says why until one works; an
 * open that fails keeps the document; a name without .exr gets it. */
static void test_failures(void **state)
{
    (void)state;
    rng r = {99};
    char a[4300], bad[4300], nowhere[4300];
    write_map(&r, "f.exr", 17, 40, a, sizeof a);
    st_session s;
    start(&s, a);
    stroke(&r, &s);
    snprintf(nowhere, sizeof nowhere, "%s/no/such/dir/x.exr", dir);
    assert_int_not_equal(st_session_save(&s, nowhere), ST_OK);
    assert_true(s.dirty);
    assert_non_null(strstr(s.save_error, "not saved"));
    /* a broken file: the document stays as it was */
    snprintf(bad, sizeof bad, "%s/broken.exr", dir);
    FILE *f = fopen(bad, "wb");
    assert_non_null(f);
    fputs("not an image at all", f);
    fclose(f);
    st_doc *before = s.doc;
    replaced_calls = 0;
    assert_int_not_equal(st_session_open(&s, bad, ST_DOC_SMOOTH_GAP), ST_OK);
    assert_ptr_equal(s.doc, before);
    assert_int_equal(replaced_calls, 0);
    assert_non_null(strstr(s.message, "open failed"));
    assert_true(s.dirty);
    /* save as: .exr added, and saves go there from then on */
    char as[4300], want[4400];
    snprintf(as, sizeof as, "%s/renamed", dir);
    snprintf(want, sizeof want, "%s.exr", as);
    assert_int_equal(st_session_save_as(&s, as), ST_OK);
    assert_string_equal(s.save_path, want);
    assert_string_equal(s.save_error, ""); /* a save worked */
    assert_true(file_holds_doc(want, s.doc));
    /* a save that failed is about its document: another one opened clears it */
    stroke(&r, &s);
    assert_int_not_equal(st_session_save(&s, nowhere), ST_OK);
    assert_int_equal(st_session_save(&s, s.save_path), ST_OK);
    assert_int_not_equal(st_session_save(&s, nowhere), ST_OK);
    assert_int_equal(st_session_open(&s, a, ST_DOC_SMOOTH_GAP), ST_OK);
    assert_string_equal(s.save_error, "");
    st_session_end(&s, 0);
}

/* A map asked for that is not there yet: st_session_create makes it empty,
 * of the size asked, and saves it where it was asked for (passed as the
 * save path itself, as the editor does); where that save fails the new map
 * stays, unsaved, and the panel says why. */
static void test_create(void **state)
{
    (void)state;
    rng r = {314};
    char a[4300];
    write_map(&r, "c.exr", 20, 9, a, sizeof a);
    for (int i = 0; i < 6; i++) {
        st_session s;
        start(&s, a);
        int w = rng_int(&r, 1, 300), h = rng_int(&r, 1, 300);
        bool fails = i % 2;
        snprintf(s.save_path, sizeof s.save_path, "%.3000s/%s/made%d.exr", dir,
                 fails ? "no/such" : ".", i);
        replaced_calls = 0;
        int rc = st_session_create(&s, w, h, s.save_path, ST_DOC_SMOOTH_GAP);
        assert_int_equal(replaced_calls, 1);
        const st_map *m = st_doc_map(s.doc);
        assert_int_equal(m->w, w);
        assert_int_equal(m->h, h);
        assert_non_null(strstr(s.save_path, "made"));
        if (fails) {
            assert_int_not_equal(rc, ST_OK);
            assert_true(s.dirty);
            assert_non_null(strstr(s.save_error, "not saved"));
        } else {
            assert_int_equal(rc, ST_OK);
            assert_false(s.dirty);
            assert_true(file_holds_doc(s.save_path, s.doc));
            st_map *empty = NULL;
            assert_int_equal(st_scene_create("empty", w, h, &empty), ST_OK);
            assert_true(file_holds(s.save_path, empty));
            st_map_destroy(&empty);
        }
        /* a file there by now is never replaced */
        if (!fails) {
            st_doc *before = s.doc;
            assert_int_equal(st_session_create(&s, 7, 7, s.save_path, ST_DOC_SMOOTH_GAP),
                             ST_ERR_ARG);
            assert_ptr_equal(s.doc, before);
            assert_non_null(strstr(s.message, "there now"));
            assert_true(file_holds_doc(s.save_path, s.doc));
        }
        st_session_end(&s, 0);
    }
}

/* An autosave that fails is said once, and again when it works. */
static void test_autosave_failing(void **state)
{
    (void)state;
    rng r = {5};
    char a[4300], unwritable[4300];
    write_map(&r, "g.exr", 20, 20, a, sizeof a);
    st_session s;
    start(&s, a);
    stroke(&r, &s);
    snprintf(unwritable, sizeof unwritable, "%s/none/recovery.exr", dir);
    setenv("STRATA_RECOVERY", unwritable, 1);
    s.autosave_every = 1.0;
    for (int i = 0; i < 3; i++) {
        s.last_autosave = 0.0;
        s.message[0] = '\0';
        assert_int_not_equal(st_session_autosave(&s, st_seconds()), ST_OK);
        assert_true(s.autosave_failing);
        /* said the first time only */
        assert_int_equal(strstr(s.message, "autosave failed") != NULL, i == 0);
    }
    /* not due: nothing is tried */
    s.last_autosave = st_seconds();
    assert_int_equal(st_session_autosave(&s, s.last_autosave + 0.5), ST_OK);
    setenv("STRATA_RECOVERY", rec, 1);
    s.last_autosave = 0.0;
    assert_int_equal(st_session_autosave(&s, st_seconds()), ST_OK);
    assert_non_null(strstr(s.message, "autosave works again"));
    assert_true(file_holds_doc(s.recovery, s.doc));
    char own[4096];
    snprintf(own, sizeof own, "%s", s.recovery);
    st_session_end(&s, 0);
    assert_true(exists(own)); /* unsaved, and not let go: kept */
    clear_recovery();
}

/* Autosaves the session's changes now. */
/* A change goes to the recovery file ST_AUTOSAVE_SETTLED seconds after it,
 * not a minute later; once kept, nothing is written again until the next
 * change; with autosave off, never. */
static void test_autosave_settled(void **state)
{
    (void)state;
    rng r = {8};
    char a[4300];
    write_map(&r, "h.exr", 24, 16, a, sizeof a);
    clear_recovery();
    st_session s;
    start(&s, a); /* every 60 s, as the editor's default */
    stroke(&r, &s);
    double t = s.changed_at;
    assert_int_equal(st_session_autosave(&s, t + ST_AUTOSAVE_SETTLED - 0.5), ST_OK);
    assert_false(s.wrote_recovery);
    assert_int_equal(st_session_autosave(&s, t + ST_AUTOSAVE_SETTLED + 0.1), ST_OK);
    assert_true(s.wrote_recovery);
    assert_true(file_holds_doc(s.recovery, s.doc));
    double kept = s.last_autosave;
    assert_int_equal(st_session_autosave(&s, t + 30.0), ST_OK);
    assert_true(s.last_autosave == kept);
    stroke(&r, &s);
    assert_int_equal(st_session_autosave(&s, s.changed_at + ST_AUTOSAVE_SETTLED + 0.1), ST_OK);
    assert_true(s.last_autosave > kept);
    assert_true(file_holds_doc(s.recovery, s.doc));
    s.autosave_every = 0.0;
    kept = s.last_autosave;
    stroke(&r, &s);
    assert_int_equal(st_session_autosave(&s, s.changed_at + 1000.0), ST_OK);
    assert_true(s.last_autosave == kept);
    st_session_end(&s, 0);
    clear_recovery();
}

/* With two earlier sessions' files, "not now" on the newest asks about the
 * next; the question says how many more wait; answered both, a new
 * session asks nothing, and --recover's search still finds both. */
static void test_recovery_not_now(void **state)
{
    (void)state;
    rng r = {77};
    clear_recovery();
    char a[4300], slot[2][4096];
    write_map(&r, "n.exr", 12, 10, a, sizeof a);
    st_map *m = random_map(&r, 12, 10, 1);
    for (int k = 0; k < 2; k++) {
        st_session_recovery_slot(k, slot[k], sizeof slot[k]);
        assert_int_equal(st_map_save_recovery(slot[k], m, a), ST_OK);
    }
    st_map_destroy(&m);
    /* slot 0 the older */
    struct timespec old[2] = {{1000000000, 0}, {1000000000, 0}};
    assert_int_equal(utimensat(AT_FDCWD, slot[0], old, 0), 0);
    st_session s;
    start(&s, a);
    st_session_offer_recovery(&s);
    assert_true(st_session_asked(&s, ST_ASK_RECOVER));
    assert_string_equal(s.ask.path, slot[1]);
    assert_non_null(strstr(s.ask.about, "1 more"));
    st_session_answer(&s, ST_ANSWER_CANCEL, ST_DOC_SMOOTH_GAP);
    assert_true(st_session_asked(&s, ST_ASK_RECOVER));
    assert_string_equal(s.ask.path, slot[0]);
    st_session_answer(&s, ST_ANSWER_CANCEL, ST_DOC_SMOOTH_GAP);
    assert_int_equal(s.ask.kind, ST_ASK_NONE);
    st_session_end(&s, 0);
    start(&s, a);
    st_session_offer_recovery(&s);
    assert_int_equal(s.ask.kind, ST_ASK_NONE);
    assert_int_equal(st_session_find_earlier(&s), 2);
    assert_string_equal(s.earlier, slot[1]); /* --recover: the newest */
    st_session_end(&s, 0);
    clear_recovery();
}

static void autosave_now(st_session *s)
{
    s->last_autosave = 0.0;
    s->autosave_every = 1.0;
    assert_int_equal(st_session_autosave(s, st_seconds()), ST_OK);
}

/* Recovery files: an earlier session's is never written over, its question
 * is asked until answered ("not now" holds until the file changes), and
 * recovered work saves where it came from, stays in its file when kept, and
 * goes with a save or on purpose. */
static void test_recovery_files(void **state)
{
    (void)state;
    rng r = {0xeca1};
    clear_recovery();
    char a[4300], b[4300], slot2[4096], copy[4300];
    write_map(&r, "work.exr", 40, 33, a, sizeof a);
    write_map(&r, "other.exr", 25, 19, b, sizeof b);
    st_session_recovery_slot(1, slot2, sizeof slot2);
    assert_non_null(strstr(slot2, "recovery-2.exr"));
    /* a session on a.exr leaves its work in the first recovery file */
    st_session s;
    start(&s, a);
    stroke(&r, &s);
    autosave_now(&s);
    assert_string_equal(s.recovery, rec);
    st_map *work = NULL;
    assert_int_equal(st_map_clone(st_doc_map(s.doc), &work), ST_OK);
    st_session_end(&s, 143); /* stopped by a signal */
    assert_true(file_holds(rec, work));
    char origin[4096];
    assert_int_equal(st_exr_read_origin(rec, origin, sizeof origin), ST_OK);
    assert_string_equal(origin, a); /* where the work saves to */
    snprintf(copy, sizeof copy, "%s/kept.exr", dir);
    {
        st_map *m = NULL;
        assert_int_equal(st_map_load(rec, NULL, &m, NULL), ST_OK);
        assert_int_equal(st_map_save(copy, m), ST_OK);
        st_map_destroy(&m);
    }
    /* the next session is asked about it, and its own autosave goes to the
     * next file: the earlier work is never written over */
    start(&s, b);
    st_session_offer_recovery(&s);
    assert_true(st_session_asked(&s, ST_ASK_RECOVER));
    assert_string_equal(s.ask.path, rec);
    assert_non_null(strstr(s.ask.about, "work.exr"));
    stroke(&r, &s); /* painting instead of answering: asked again next time */
    assert_false(st_session_asked(&s, ST_ASK_RECOVER));
    assert_non_null(strstr(s.message, "kept"));
    autosave_now(&s);
    assert_string_equal(s.recovery, slot2);
    assert_true(file_holds(rec, work));
    assert_int_equal(st_session_save(&s, b), ST_OK); /* its own goes with the save */
    assert_false(exists(slot2));
    st_session_end(&s, 0);
    assert_true(file_holds(rec, work));
    /* "not now" is remembered for that file */
    start(&s, b);
    st_session_offer_recovery(&s);
    assert_true(st_session_asked(&s, ST_ASK_RECOVER));
    st_session_answer(&s, ST_ANSWER_SAVE, ST_DOC_SMOOTH_GAP); /* not an answer it takes */
    assert_true(st_session_asked(&s, ST_ASK_RECOVER));
    st_session_answer(&s, ST_ANSWER_CANCEL, ST_DOC_SMOOTH_GAP);
    assert_int_equal(s.ask.kind, ST_ASK_NONE);
    st_session_end(&s, 0);
    start(&s, b);
    st_session_offer_recovery(&s);
    assert_int_equal(s.ask.kind, ST_ASK_NONE);
    assert_int_equal(st_session_find_earlier(&s), 1); /* still there */
    st_session_end(&s, 0);
    /* ... until the file is written again */
    {
        st_map *m = NULL;
        assert_int_equal(st_map_load(copy, NULL, &m, NULL), ST_OK);
        assert_int_equal(st_map_save_recovery(rec, m, a), ST_OK);
        st_map_destroy(&m);
    }
    start(&s, b);
    st_session_offer_recovery(&s);
    assert_true(st_session_asked(&s, ST_ASK_RECOVER));
    /* opened: the earlier work, unsaved, saving where it came from, and its
     * file this session's own */
    replaced_calls = 0;
    st_session_answer(&s, ST_ANSWER_OPEN, ST_DOC_SMOOTH_GAP);
    assert_int_equal(replaced_calls, 1);
    assert_true(s.recovered && s.dirty);
    assert_string_equal(s.save_path, a);
    assert_string_equal(s.recovery, rec);
    assert_true(file_holds_doc(rec, s.doc) && file_holds(rec, work));
    stroke(&r, &s);
    autosave_now(&s); /* into its own file, the same */
    assert_string_equal(s.recovery, rec);
    assert_true(file_holds_doc(rec, s.doc));
    assert_false(exists(slot2));
    /* quitting asks; kept for later, the file holds the work as it is now */
    stroke(&r, &s);
    st_map *now = NULL;
    assert_int_equal(st_doc_texels(s.doc), ST_OK);
    assert_int_equal(st_map_clone(st_doc_map(s.doc), &now), ST_OK);
    st_session_ask(&s, ST_ASK_QUIT, NULL);
    st_session_answer(&s, ST_ANSWER_KEEP, 0);
    assert_true(s.quit);
    st_session_end(&s, 0);
    assert_true(file_holds(rec, now));
    st_map_destroy(&now);
    /* recovered again (as --recover does, to another path), then discarded
     * on purpose when quitting: the file goes */
    start(&s, b);
    assert_int_equal(st_session_find_earlier(&s), 1);
    assert_string_equal(s.earlier, rec);
    char elsewhere[4300];
    snprintf(elsewhere, sizeof elsewhere, "%s/elsewhere.exr", dir);
    assert_int_equal(st_session_open(&s, rec, ST_DOC_SMOOTH_GAP), ST_OK);
    st_session_recovered(&s, rec, elsewhere);
    assert_string_equal(s.save_path, elsewhere);
    st_session_ask(&s, ST_ASK_QUIT, NULL);
    st_session_answer(&s, ST_ANSWER_DISCARD, 0);
    assert_true(s.quit && !s.dirty);
    st_session_end(&s, 0);
    assert_false(exists(rec));
    /* two earlier files: the newest is offered; discarding it offers the
     * next; saving the recovered work lets its file go */
    start(&s, a);
    stroke(&r, &s);
    autosave_now(&s);
    st_session_end(&s, 1);
    start(&s, b);
    stroke(&r, &s);
    autosave_now(&s);
    assert_string_equal(s.recovery, slot2);
    st_session_end(&s, 1);
    assert_true(exists(rec) && exists(slot2));
    start(&s, b);
    assert_int_equal(st_session_find_earlier(&s), 2);
    st_session_offer_recovery(&s);
    assert_string_equal(s.ask.path, slot2); /* the newest */
    st_session_answer(&s, ST_ANSWER_DISCARD, ST_DOC_SMOOTH_GAP);
    assert_false(exists(slot2));
    assert_true(st_session_asked(&s, ST_ASK_RECOVER));
    assert_string_equal(s.ask.path, rec);
    st_session_answer(&s, ST_ANSWER_OPEN, ST_DOC_SMOOTH_GAP);
    assert_string_equal(s.save_path, a);
    char saved[4300];
    snprintf(saved, sizeof saved, "%s/saved.exr", dir);
    assert_int_equal(st_session_save_as(&s, saved), ST_OK);
    assert_false(exists(rec) || s.recovered || s.wrote_recovery);
    st_session_end(&s, 0);
    /* every file held by earlier work: the autosave says so, and writes
     * over none of them */
    for (int k = 0; k < ST_RECOVERY_SLOTS; k++) {
        char p[4096];
        st_session_recovery_slot(k, p, sizeof p);
        assert_int_equal(st_map_save_recovery(p, work, a), ST_OK);
    }
    char last[4096];
    st_session_recovery_slot(ST_RECOVERY_SLOTS - 1, last, sizeof last);
    start(&s, b);
    stroke(&r, &s);
    s.last_autosave = 0.0;
    assert_int_not_equal(st_session_autosave(&s, st_seconds()), ST_OK);
    assert_non_null(strstr(s.message, "earlier sessions"));
    assert_true(file_holds(last, work) && file_holds(rec, work));
    st_session_end(&s, 0);
    clear_recovery();
    /* a claimed file never written goes at the end */
    start(&s, b);
    stroke(&r, &s);
    {
        int fd = open(rec, O_WRONLY | O_CREAT | O_EXCL, 0644); /* as a claim leaves it */
        assert_true(fd >= 0);
        close(fd);
    }
    snprintf(s.recovery, sizeof s.recovery, "%.4000s", rec);
    st_session_ask(&s, ST_ASK_QUIT, NULL);
    st_session_answer(&s, ST_ANSWER_DISCARD, 0);
    st_session_end(&s, 0);
    assert_false(exists(rec));
    st_map_destroy(&work);
}

/* Where an imported map is saved: beside it, never over it. */
static void test_save_path(void **state)
{
    (void)state;
    char src[4300], out[4096], want[4400];
    snprintf(src, sizeof src, "%s/hills.png", dir);
    st_session_save_path_for(src, true, out, sizeof out);
    assert_string_equal(out, src);
    st_session_save_path_for(src, false, out, sizeof out);
    snprintf(want, sizeof want, "%s/hills.exr", dir);
    assert_string_equal(out, want);
    FILE *f = fopen(want, "wb"); /* taken: the next name */
    assert_non_null(f);
    fclose(f);
    st_session_save_path_for(src, false, out, sizeof out);
    snprintf(want, sizeof want, "%s/hills-2.exr", dir);
    assert_string_equal(out, want);
    /* a dot in a folder's name is not an extension */
    char odd[4300];
    snprintf(odd, sizeof odd, "%s/a.b/height", dir);
    st_session_save_path_for(odd, false, out, sizeof out);
    snprintf(want, sizeof want, "%s/a.b/height.exr", dir);
    assert_string_equal(out, want);
}

static int setup(void **state)
{
    (void)state;
    snprintf(dir, sizeof dir, "%s", test_tmpdir("session"));
    snprintf(rec, sizeof rec, "%s/recovery.exr", dir);
    setenv("STRATA_RECOVERY", rec, 1);
    if (st_headless_create(NULL, &ctx) || st_gpu_create(&ctx, &gpu)) {
        fprintf(stderr, "no GL context: %s\n", st_error_detail());
        return -1;
    }
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    st_gpu_destroy(&gpu);
    st_gl_context_destroy(&ctx);
    return test_rmtree(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_random_sessions),  cmocka_unit_test(test_quit),
        cmocka_unit_test(test_failures),         cmocka_unit_test(test_create),
        cmocka_unit_test(test_autosave_failing), cmocka_unit_test(test_autosave_settled),
        cmocka_unit_test(test_recovery_files),   cmocka_unit_test(test_recovery_not_now),
        cmocka_unit_test(test_save_path),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
