/* The interactive editor: a GLFW window on the same pipeline as `sculpt` and
 * `render`. Scripted runs (--replay, --screenshot, --quit) drive the same
 * loop. Without a display it renders the map headlessly instead.
 *
 * This room holds the command, the window and the main loop, a list of
 * named steps (run_session); the document is the session's (session.c), the
 * input input.c's, and the panel panel.c's. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include <string.h>
#include <sys/stat.h>

#include "alloc.h"
#include "edit.h"
#include "editor.h"
#include "io.h"
#include "result.h"
#include "scenes.h"

static volatile sig_atomic_t got_signal;
static void on_signal(int sig) { got_signal = sig; }

/* What one pass between frames brings back from the GPU, at most: 16 MiB
 * (on llvmpipe here, 36 to 38 ms a pass on average and 53 ms at worst, on maps
 * of 8192 and 16384 texels a side). */
#define FILL_BUDGET ((size_t)16 << 20)

/* The session whose unsaved changes an exit from under it must keep: Xlib
 * ends the process with exit(1) when the display goes away (the X server
 * stops, the window is destroyed behind the editor's back), and exit runs
 * the atexit handlers. Set while the session runs. */
static st_session *live_session;

static void keep_changes_at_exit(void)
{
    st_session *s = live_session;
    live_session = NULL;
    if (!s || !s->dirty)
        return;
    if (st_session_write_recovery(s, "autosave failed") == ST_OK)
        fprintf(stderr, "strata edit: lost the display; the unsaved changes are in the recovery "
                "file %s\n", s->recovery);
    else
        fprintf(stderr, "strata edit: lost the display, and the unsaved changes could not be "
                "kept: %s\n", st_error_detail());
}

/* What the editor keeps of a document goes when another replaces it. */
static void on_replaced(void *user)
{
    editor *e = user;
    e->previewed = e->shown = e->measured = e->filled = false;
    memset(&e->last_rebuild, 0, sizeof e->last_rebuild);
    e->dab_latency_ms = 0.0;
    editor_frame_map(e);
    /* another map's texels are another size on screen */
    e->radius = editor_preset_radius(e, e->preset);
    st_frame_invalidate(e->frame);
    e->redraw = true;
}

/* What the measured cost of the view depends on. */
typedef struct view_key {
    float yaw, pitch, dist, pan[3], light_az, light_el;
    bool shadows;
    st_trace_opts opts;
    size_t edits;
    int vw, vh;
    const st_doc *doc;
} view_key;

static int write_screenshot(editor *e, const char *path)
{
    int fw, fh;
    glfwGetFramebufferSize(e->win, &fw, &fh);
    unsigned char *px = st_malloc((size_t)fw * fh * 4);
    if (!px)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
    glReadBuffer(GL_BACK);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, fw, fh, GL_RGBA, GL_UNSIGNED_BYTE, px);
    int rc = st_png_write_rgb8(path, fw, fh, px, true);
    free(px);
    return rc;
}

/* No display: render the map headlessly and say where the image is. */
static int headless_view(const char *cmd, st_doc *d, st_surface surface, const char *shot)
{
    const char *out = shot ? shot : "strata-view.png";
    st_gl_context ctx;
    st_gpu *g = NULL;
    st_gpu_pyramid *p = NULL;
    unsigned char *px = st_malloc(1024 * 768 * 4);
    st_render_params rp = st_render_default_for(st_doc_map(d), 1024, 768);
    rp.opts.surface = surface;
    int rc = px ? st_cmd_gpu_open(NULL, &ctx, &g) : st_fail(ST_ERR_NOMEM, "out of memory");
    if (!rc)
        rc = st_gpu_pyramid_create(
            g, st_doc_map(d), &(st_gpu_pyramid_desc){.surface = surface, .display = true}, &p);
    if (!rc)
        rc = st_gpu_render(g, st_doc_map(d), p, NULL, &rp, px, NULL);
    if (!rc)
        rc = st_png_write_rgb8(out, rp.width, rp.height, px, false);
    if (!rc)
        printf("no display: rendered the map headlessly to %s\n", out);
    st_gpu_pyramid_destroy(&p);
    st_cmd_gpu_close(&ctx, &g);
    free(px);
    return rc ? st_cmd_error(cmd) : 0;
}

static char glfw_msg[256]; /* GLFW's last error, reported where a call fails */

static void on_glfw_error(int code, const char *msg)
{
    (void)code;
    snprintf(glfw_msg, sizeof glfw_msg, "%s", msg ? msg : "unknown error");
}

/* GLFW, when there is a display to open. A display that is named but cannot
 * be opened is tried a few times (a busy X server can refuse a connection
 * for a moment) and then said on stderr: the map is rendered headlessly
 * then, but nobody should think that was asked for. */
static bool open_display(void)
{
    const char *x = getenv("DISPLAY"), *wl = getenv("WAYLAND_DISPLAY");
    bool named = (x && *x) || (wl && *wl);
    for (int attempt = 0; attempt < (named ? 5 : 1); attempt++) {
        if (attempt)
            nanosleep(&(struct timespec){.tv_nsec = 200 * 1000 * 1000}, NULL);
        if (glfwInit())
            return true;
    }
    if (named)
        fprintf(stderr, "strata edit: cannot open the display (%s); rendering headlessly\n",
                glfw_msg);
    return false;
}

/* What the main loop carries from one pass to the next. */
typedef struct loop {
    const st_script *script;
    int next_cmd;                 /* the script line next */
    int full_frames_after_replay; /* complete frames shown since the script ended */
    const char *shot, *save_to;   /* --screenshot, --save */
    bool quit;                    /* --quit */
    double fps_t;                 /* since when fps_frames counts */
    int fps_frames;
    view_key last_view;           /* the view whose cost was measured last */
    bool idle;                    /* the last pass drew nothing and has nothing left to do */
    st_frame_info fi;             /* this pass's frame */
    int fw, fh;                   /* the framebuffer's size */
} loop;

/* Waits for input when idle (waking for autosave and signals), else takes
 * what came. */
static void take_input(editor *e, loop *L)
{
    e->clicked = false;
    if (L->idle)
        glfwWaitEventsTimeout(0.25);
    else
        glfwPollEvents();
}

/* SIGINT, SIGTERM: the unsaved changes go to the recovery file, and the
 * editor stops with 128 + the signal. Returns 0 when there was none. */
static int take_signal(editor *e)
{
    if (!got_signal)
        return 0;
    int sig = (int)got_signal;
    if (e->s.dirty && st_session_write_recovery(&e->s, "autosave failed") == ST_OK)
        fprintf(stderr, "strata edit: stopped by signal %d; recovery file at %s\n", sig,
                e->s.recovery);
    else if (e->s.dirty)
        fprintf(stderr, "strata edit: stopped by signal %d; the unsaved changes are lost\n", sig);
    else
        fprintf(stderr, "strata edit: stopped by signal %d; nothing unsaved\n", sig);
    return 128 + sig;
}

/* One script line a pass, through the live pipeline, once what lives only
 * on the GPU is back (as a user's first stroke mostly finds it: a frame on
 * screen first, and the fill between frames). */
static void replay_line(editor *e, loop *L)
{
    if (L->next_cmd >= L->script->n || !e->filled)
        return;
    const st_script_cmd *c = &L->script->cmds[L->next_cmd++];
    int rc = st_doc_apply(e->s.doc, c);
    if (c->op == ST_OP_STROKE)
        st_session_stroke_done(&e->s, rc, 0);
    else
        st_session_note_changes(&e->s);
    if (L->next_cmd == L->script->n) {
        printf("strata edit: replay done (%d line%s)\n", L->script->n,
               L->script->n == 1 ? "" : "s");
        fflush(stdout);
    }
}

/* The pyramids follow the view: a surface model, paper method or
 * inversions view switched on builds its pyramids, and off frees them. When
 * they cannot be made, the view goes back to the last one drawn, whose
 * pyramids are all on the GPU still (a refusal changes none); else to one
 * that a pyramid there can draw: this surface model's gap pyramid, else the
 * other's. */
static void follow_view(editor *e)
{
    st_session *s = &e->s;
    unsigned want = editor_wanted_pyramids(e);
    if (want != st_doc_pyramids(s->doc)) {
        int rc = st_doc_want(s->doc, want | ST_DOC_MIRRORED); /* kept on the GPU alone */
        if (!rc)
            rc = st_gpu_doc_sync(s->gdoc);
        if (rc) {
            fprintf(stderr, "strata edit: %s\n", st_error_detail());
            st_session_message(s, "", st_error_detail());
            st_surface sf = e->rp.opts.surface;
            if (e->drawn) {
                e->rp.opts = e->drawn_opts;
                e->rp.view = e->drawn_view;
            }
            unsigned back = editor_wanted_pyramids(e);
            for (int k = 0; k < ST_PYR_KINDS && e->drawn; k++)
                if ((back & ST_DOC_BIT(k)) && !st_gpu_doc_pyramid(s->gdoc, k))
                    e->drawn = false;
            if (!e->drawn) {
                st_surface other = (st_surface)(1 - sf);
                if (!st_gpu_doc_pyramid(s->gdoc, st_pyr_of(sf, ST_REDUCE_GAP)) &&
                    st_gpu_doc_pyramid(s->gdoc, st_pyr_of(other, ST_REDUCE_GAP)))
                    sf = other;
                e->rp.opts = (st_trace_opts){.method = ST_METHOD_MAXMIN, .surface = sf};
                e->rp.view = ST_VIEW_SHADED;
            }
        }
    }
    if (editor_wanted_pyramids(e) == st_doc_pyramids(s->doc)) {
        e->drawn_opts = e->rp.opts;
        e->drawn_view = e->rp.view;
        e->drawn = true;
    }
}

/* The dirty tiles' pyramid levels, on the GPU. A failure leaves them dirty
 * (the next pass tries again) and is said once, until a rebuild works. */
static void rebuild(editor *e)
{
    st_rebuild_info info;
    int rc = st_doc_rebuild(e->s.doc, &info);
    if (!rc && info.tiles) {
        e->last_rebuild = info;
        st_frame_map_changed(e->frame, info.bounds);
        e->redraw = true;
    }
    if (st_gpu_doc_poll(e->s.gdoc)) /* the GPU time of a rebuild came in */
        e->redraw = true;
    if (rc && !e->rebuild_failing) {
        fprintf(stderr, "strata edit: rebuild failed: %s\n", st_error_detail());
        st_session_message(&e->s, "rebuild failed:", st_error_detail());
    }
    e->rebuild_failing = rc != ST_OK;
}

/* The window's title: the file saves go to, and a mark for unsaved changes. */
static void title(editor *e)
{
    char t[sizeof e->title];
    snprintf(t, sizeof t, "strata - %.4096s%s", e->s.save_path, e->s.dirty ? " *" : "");
    if (strcmp(t, e->title)) {
        glfwSetWindowTitle(e->win, t);
        memcpy(e->title, t, sizeof t);
    }
}

/* The view, redrawn where and as far as something changed: a new view at a
 * quarter of the pixels then refined, a dab over the pixels it can reach. A
 * document's first frame is the quick reduced one; the next finishes it
 * whole, in one update (nothing waits for input yet, and bands would cost a
 * swap each). With no twin to draw from (the GPU could make none) the view
 * waits, the work is kept, and the next pass asks again. Then the view's
 * cost, measured once it has settled and read a frame or more later. */
static int draw_view(editor *e, loop *L)
{
    int vw = L->fw - PANEL_W, vh = L->fh;
    L->fi = (st_frame_info){.complete = true, .settled = true};
    if (vw <= 8 || vh <= 8)
        return ST_OK;
    st_render_params rp = e->rp;
    rp.width = vw;
    rp.height = vh;
    memcpy(rp.cursor, e->cursor, sizeof rp.cursor);
    /* the ring's colour tells the target layer: auto yellow, 0..3 */
    static const float ring[5][3] = {{1.0f, 0.9f, 0.2f}, {1.0f, 0.3f, 0.25f}, {1.0f, 0.6f, 0.1f},
                                     {0.3f, 0.95f, 0.35f}, {0.35f, 0.6f, 1.0f}};
    memcpy(rp.cursor_rgb, ring[e->layer + 1], sizeof rp.cursor_rgb);
    int red = st_method_reduce(rp.opts.method);
    st_surface sf = rp.opts.surface;
    const st_doc *d = e->s.doc;
    st_gpu_pyramid *p =
        st_gpu_doc_pyramid(e->s.gdoc, st_pyr_of(sf, red >= 0 ? (st_reduce)red : ST_REDUCE_GAP));
    st_gpu_pyramid *paper = st_gpu_doc_pyramid(e->s.gdoc, st_pyr_of(sf, ST_REDUCE_PAPER));
    if (!p)
        return ST_OK;
    double budget_ms = e->shown || !e->previewed ? 12.0 : 1e9;
    int rc = st_frame_update(e->frame, st_doc_map(d), p, paper, &rp, budget_ms, &L->fi);
    if (L->fi.samples != e->samples) {
        e->samples = L->fi.samples;
        e->redraw = true; /* the panel says it */
    }
    if (rc) {
        fprintf(stderr, "strata edit: %s\n", st_error_detail());
        return rc;
    }
    /* the cost changes with the camera, the light, the method and the map */
    view_key key;
    memset(&key, 0, sizeof key); /* padding too: the keys are compared bytewise */
    key.yaw = e->rp.yaw;
    key.pitch = e->rp.pitch;
    key.dist = e->rp.dist;
    memcpy(key.pan, e->rp.pan, sizeof key.pan);
    key.light_az = e->rp.light_az;
    key.light_el = e->rp.light_el;
    key.shadows = e->rp.shadows;
    key.opts = e->rp.opts;
    key.edits = st_doc_stats(d)->dabs + st_doc_stats(d)->undos + st_doc_stats(d)->redos;
    key.vw = vw;
    key.vh = vh;
    key.doc = d;
    if (L->fi.complete && e->shown && !e->painting && memcmp(&key, &L->last_view, sizeof key)) {
        if (st_frame_cost_begin(e->frame, st_doc_map(d), p, paper, &rp))
            st_session_message(&e->s, "cannot measure the iterations:", st_error_detail());
        L->last_view = key;
    }
    if (st_frame_cost_poll(e->frame, &e->cost)) {
        e->measured = true;
        e->redraw = true;
    }
    return ST_OK;
}

/* Once a frame is on screen, what lives only on the GPU (the map's texels,
 * the pyramids) comes back between frames, a band of rows at a time
 * through a pixel buffer (asked for in one pass, taken in a later one: no
 * frame waits for the GPU), instead of all at once when the CPU first needs
 * it: the window keeps taking input meanwhile. An edit, a pick or a save
 * before the end brings the rest at once. */
static void fill_between_frames(editor *e, const loop *L)
{
    if (!e->filled && e->shown && L->fi.complete && !e->painting)
        e->filled = st_doc_fill_some(e->s.doc, FILL_BUDGET);
}

/* The view and the panel on screen, when something changed; the screenshot
 * of --screenshot after the first complete frame once the script is done. */
static int present(editor *e, loop *L)
{
    bool replay_done = L->next_cmd >= L->script->n;
    bool shown = L->fi.drawn || e->redraw || (L->shot && replay_done && L->fi.complete);
    L->idle = !shown && L->fi.settled && replay_done && !e->painting && e->filled &&
              !st_frame_cost_running(e->frame);
    if (!shown)
        return ST_OK;
    int rc = ST_OK;
    e->redraw = false;
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glViewport(0, 0, L->fw, L->fh);
    glClearColor(0.1f, 0.1f, 0.12f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT);
    if (L->fw - PANEL_W > 8 && L->fh > 8)
        st_frame_present(e->frame, PANEL_W, 0);
    editor_draw_panel(e, L->fw, L->fh);
    if (replay_done && L->fi.complete)
        L->full_frames_after_replay++;
    if (L->shot && L->full_frames_after_replay == 1) {
        rc = write_screenshot(e, L->shot);
        if (!rc)
            printf("strata edit: wrote %s\n", L->shot);
        else
            fprintf(stderr, "strata edit: %s\n", st_error_detail());
    }
    glfwSwapBuffers(e->win);
    e->previewed = true;
    e->shown |= L->fi.complete;
    if (e->dab_t > 0.0 && L->fi.drawn) {
        e->dab_latency_ms = (st_seconds() - e->dab_t) * 1e3;
        e->dab_t = 0.0;
    }
    L->fps_frames += L->fi.drawn; /* the frames rendered, not the panel's redraws */
    return rc;
}

/* The frame rate, over half a second, and the autosave. */
static void tick(editor *e, loop *L)
{
    double t = st_seconds();
    if (t - L->fps_t > 0.5) {
        e->fps = L->fps_frames / (t - L->fps_t);
        L->fps_t = t;
        L->fps_frames = 0;
    }
    st_session_autosave(&e->s, t);
}

/* Whether the session ends: --quit once the script's result is on screen
 * (saving to --save first: when that fails, the changes go to the recovery
 * file and the editor exits with 1), or closing the window, which asks
 * first about unsaved changes. */
static bool done(editor *e, loop *L, int *rc)
{
    st_session *s = &e->s;
    if (L->quit && L->full_frames_after_replay >= 1) {
        if (L->save_to && st_session_save(s, L->save_to) != ST_OK) {
            *rc = 1;
            if (s->dirty &&
                st_session_write_recovery(s, "nor could the changes go to the recovery file") ==
                    ST_OK)
                fprintf(stderr, "strata edit: the changes are in the recovery file %s\n",
                        s->recovery);
        } else if (!L->save_to && s->dirty) {
            /* scripted, so not asked: said, and the changes go */
            fprintf(stderr, "strata edit: note: --quit without --save: the replay's changes "
                            "are not saved\n");
        }
        return true;
    }
    if (s->quit) /* the question was answered: saved, or let go */
        return true;
    if (glfwWindowShouldClose(e->win)) {
        glfwSetWindowShouldClose(e->win, GLFW_FALSE);
        if (!s->dirty)
            return true;
        /* closed again while asked: quit without saving, but recovered work
         * stays in its recovery file */
        if (st_session_asked(s, ST_ASK_QUIT))
            st_session_answer(s, s->recovered ? ST_ANSWER_KEEP : ST_ANSWER_DISCARD, 0);
        else
            st_session_ask(s, ST_ASK_QUIT, NULL); /* shown now, not at the next input */
        return s->quit;
    }
    return false;
}

/* The session's main loop, until it ends: returns 0, 1 after an error
 * said, or 128 + a signal. */
static int run_session(editor *e, loop *L)
{
    int rc = ST_OK;
    for (;;) {
        take_input(e, L);
        if ((rc = take_signal(e)))
            return rc;
        replay_line(e, L);
        follow_view(e);
        rebuild(e);
        st_session_fills_told(&e->s);
        title(e);
        glfwGetFramebufferSize(e->win, &L->fw, &L->fh);
        if (draw_view(e, L))
            return 1;
        fill_between_frames(e, L);
        if (e->s.changed) {
            e->s.changed = false;
            e->redraw = true;
        }
        if (present(e, L))
            return 1;
        tick(e, L);
        if (done(e, L, &rc))
            return rc;
    }
}

/* The window, the GPU and the panel, and the progress screen while the map
 * opens (ld). */
static int open_window(editor *e, int ww, int wh, editor_loading *ld)
{
    /* the title starts with "strata" once the editor takes input */
    char t[600];
    snprintf(t, sizeof t, "%s - strata", ld->header);
    int rc = st_glfw_window_create(ww, wh, t, 1, &e->win);
    if (!rc) {
        st_glfw_context_wrap(e->win, &e->ctx);
        rc = st_gpu_create(&e->ctx, &e->gpu);
        /* the editor sets the state its own drawing needs: the GPU's calls
         * leave the rest state, and ask GL nothing for it */
        if (!rc)
            st_gpu_keep_state(e->gpu, false);
    }
    if (!rc)
        rc = st_ui_create(&e->ui);
    if (!rc)
        editor_loading_begin(ld);
    return rc;
}

/* The document's mirror on the GPU, the view's program, and the input:
 * the pyramids are built once, on the GPU, and read back when the CPU first
 * needs them (after the first frame, or never if nothing does); so are the
 * map's texels, when nothing has edited them yet. */
static int start_session(editor *e, st_surface surface, float autosave_s)
{
    st_session *s = &e->s;
    int rc = st_gpu_doc_create_releasing(e->gpu, s->doc, &s->gdoc);
    if (!rc)
        st_gpu_doc_time_later(s->gdoc, true); /* a frame never waits for the GPU */
    if (!rc)
        rc = st_frame_create(e->gpu, &e->frame);
    e->rp = st_render_default(0, 0);
    e->rp.opts.surface = surface;
    editor_frame_map(e); /* the whole map in the view */
    if (!rc) {
        /* the view's program and its uniforms, while the window still says
         * what is being opened: the first frame then asks GL nothing */
        st_progress_begin("preparing the view");
        st_gpu_pyramid *p = st_gpu_doc_pyramid(s->gdoc, st_pyr_of(surface, ST_REDUCE_GAP));
        rc = st_frame_prepare(e->frame, st_doc_map(s->doc), p, NULL, &e->rp);
        st_progress_end(!rc);
    }
    if (rc)
        return rc;
    s->gpu = e->gpu;
    s->replaced = on_replaced;
    s->user = e;
    s->last_autosave = st_seconds();
    s->autosave_every = autosave_s;
    editor_listen(e);
    glfwSwapInterval(0);
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    static bool at_exit_set;
    if (!at_exit_set)
        at_exit_set = atexit(keep_changes_at_exit) == 0;
    live_session = s;
    /* the raise brush, at its preset's size */
    e->preset = 0;
    const st_brush *raise = st_presets_find(&e->presets, "raise");
    for (int i = 0; i < e->presets.n; i++)
        if (&e->presets.b[i] == raise)
            e->preset = i;
    editor_use_preset(e, e->preset);
    e->layer = ST_LAYER_AUTO;
    e->redraw = true;
    return ST_OK;
}

/* Whether `path` names a document that is not there yet (an .exr in a
 * folder that is). */
static bool missing_document(const char *path)
{
    char eb[8], dir[4096];
    struct stat sb;
    if (strcmp(st_path_ext(path, eb), "exr") || stat(path, &sb) == 0 || errno != ENOENT)
        return false;
    snprintf(dir, sizeof dir, "%s", path);
    char *slash = strrchr(dir, '/');
    if (!slash)
        return true;
    slash[slash == dir] = '\0'; /* "/a.exr": the folder is "/" */
    return stat(dir, &sb) == 0 && S_ISDIR(sb.st_mode);
}

int st_cmd_edit(int argc, char **argv)
{
    const char *cmd = "edit", *path = NULL, *replay = NULL, *shot = NULL, *save_to = NULL,
               *brush_dir = NULL;
    bool quit = false, recover = false;
    int win[2] = {1280, 800};
    float autosave_s = 60.0f;
    int surface = ST_SURFACE_SMOOTH;
    st_load_opts load = {0};
    const st_opt opts[] = {
        ST_OPT("--replay", ST_OPT_STR, &replay, .arg = "STROKES",
               .help = "Feeds the stroke script STROKES (as sculpt --script reads it) through "
                       "the editor's pipeline, one line a frame."),
        ST_OPT("--screenshot", ST_OPT_STR, &shot, .arg = "PNG",
               .help = "Writes the window to PNG, a .png, after the replay and at least one "
                       "full frame; without a display, the headless render goes there instead "
                       "of strata-view.png."),
        ST_OPT("--save", ST_OPT_STR, &save_to, .arg = "MAP",
               .help = "The document's file, an .exr: saves go there instead of to MAP (or "
                       "untitled.exr), and --quit saves there before it exits (exit status 1, "
                       "the changes in the recovery file, if that save fails)."),
        ST_OPT("--quit", ST_OPT_FLAG, &quit,
               .help = "Exits once the replay is done and a full frame is on screen, after "
                       "--screenshot and --save, without asking: without --save, a note says "
                       "the replay's changes are not saved."),
        ST_OPT("--recover", ST_OPT_FLAG, &recover,
               .help = "Opens the newest recovery file of an earlier session without asking, "
                       "unsaved; it saves to the map the file records, or to MAP or --save."),
        ST_OPT("--brushes", ST_OPT_STR, &brush_dir, .arg = "DIR",
               .dflt = "$STRATA_BRUSHES, else the brushes/ folder strata was built from",
               .help = "The folder of brush presets (NAME.brush files) the panel offers."),
        ST_OPT("--window", ST_OPT_SIZE, win, .lo = 1, .hi = 8192,
               .help = "The window's width and height, in screen pixels."),
        ST_OPT("--autosave", ST_OPT_FLOAT, &autosave_s, .lo = 0.0, .hi = 86400.0, .arg = "SECONDS",
               .help = "How often unsaved changes are written to the recovery file, in seconds "
                       "(also 5 seconds after each change settles, sooner for a shorter "
                       "period); 0 for never. SIGINT and SIGTERM write them regardless."),
        ST_OPTS_SURFACE(&surface),
        ST_OPTS_LOAD(&load),
        ST_OPT_RAW_SIZE(&load),
        {0}};
    if (st_opts_parse(argc, argv, opts, &path))
        return st_cmd_error(cmd);
    /* a save to another format is refused before the session, not after it
     * (whether the file can be written is its own question at save time) */
    char eb[8];
    if (save_to && strcmp(st_path_ext(save_to, eb), "exr")) {
        st_fail(ST_ERR_ARG, "--save '%s': a map document is an .exr file", save_to);
        return st_cmd_error(cmd);
    }
    if (shot && strcmp(st_path_ext(shot, eb), "png")) {
        st_fail(ST_ERR_ARG, "--screenshot '%s': screenshots are written as PNG (name it .png)",
                shot);
        return st_cmd_error(cmd);
    }
    editor e = {.s = {.load = load}};
    st_session *s = &e.s;
    st_load_info info = {.native = true};
    st_script script = {0};
    st_map *m = NULL;
    int rc = st_cmd_load_presets(cmd, brush_dir, &e.presets);
    if (!rc && e.presets.n == 0)
        rc = st_fail(ST_ERR_NOFILE, "no brush presets in %s", st_presets_default_dir());
    if (!rc && replay)
        rc = st_script_load(replay, &e.presets, &script);
    /* the newest recovery file of an earlier session, for --recover */
    char rec[sizeof s->earlier] = "";
    if (recover && st_session_find_earlier(s))
        memcpy(rec, s->earlier, sizeof rec);
    /* With a display the window opens first and shows how far opening the
     * map has come (reading it, building its pyramids) until the first frame. */
    glfwSetErrorCallback(on_glfw_error);
    bool display = !rc && open_display();
    editor_loading ld = {.e = &e};
    snprintf(ld.header, sizeof ld.header, "opening %.400s",
             recover ? "the recovery file" : path ? path : "the default scene");
    if (display)
        rc = open_window(&e, win[0], win[1], &ld);
    if (!rc) {
        if (recover) {
            if (!rec[0])
                rc = st_fail(ST_ERR_NOFILE, "--recover: there is no recovery file at %s",
                             st_session_recovery_path());
            else
                rc = st_cmd_load_map(cmd, rec, NULL, &m, NULL);
        } else if (path && display && !replay && !shot && !quit && missing_document(path)) {
            /* a map that is not there yet: the panel offers to make it,
             * asking its size, over a small empty stand-in */
            rc = st_scene_create("empty", 64, 64, &m);
            e.typing = e.typing_size = e.typed_given = true;
            snprintf(e.typed, sizeof e.typed, "1024x1024");
        } else if (path) {
            rc = st_cmd_load_map(cmd, path, &load, &m, &info);
        } else {
            rc = st_scene_create("default", 512, 512, &m);
        }
    }
    st_cmd_notes_flush(!rc); /* the import's line now */
    if (!rc)
        rc = st_doc_create(m, ST_DOC_PYR(surface, ST_REDUCE_GAP) | ST_DOC_MIRRORED,
                           ST_HISTORY_DEFAULT_CAP, &s->doc); /* its pyramids on the GPU alone */
    else
        st_map_destroy(&m);
    if (rc) {
        editor_loading_end(&ld);
        rc = st_cmd_error(cmd);
        goto end;
    }
    if (save_to)
        snprintf(s->save_path, sizeof s->save_path, "%s", save_to);
    else if (path)
        st_session_save_path_for(path, info.native, s->save_path, sizeof s->save_path);
    else
        snprintf(s->save_path, sizeof s->save_path, "untitled.exr");
    if (info.how[0] && !save_to && path)
        snprintf(s->message, sizeof s->message, "imported; saves go to %.600s", s->save_path);
    /* the recovered changes are unsaved until a save: marked, asked about
     * on close, and the recovery file is this session's own (a save, or
     * discarding them when asked, lets it go); they save where the file
     * says, unless MAP or --save says otherwise */
    if (recover)
        st_session_recovered(s, rec, save_to || path ? s->save_path : NULL);
    if (!display) {
        if (replay && st_doc_run_script(s->doc, &script, false))
            rc = st_cmd_error(cmd);
        if (!rc)
            rc = headless_view(cmd, s->doc, (st_surface)surface, shot);
        if (!rc && save_to && st_map_save(save_to, st_doc_map(s->doc)))
            rc = st_cmd_error(cmd);
        else if (!rc && save_to)
            printf("strata edit: saved %s\n", save_to); /* as a session's save says */
        goto end;
    }
    if (!recover)
        st_session_offer_recovery(s); /* asked in the panel, and said on stdout */
    rc = start_session(&e, (st_surface)surface, autosave_s);
    ld.opening = false; /* from now on, only long work shows */
    e.opened = true;    /* the hook polls no input (the callbacks follow) */
    if (rc) {
        fprintf(stderr, "strata edit: %s\n", st_error_detail());
    } else {
        loop L = {.script = &script, .shot = shot, .save_to = save_to, .quit = quit,
                  .fps_t = st_seconds()};
        rc = run_session(&e, &L);
    }
end:
    live_session = NULL;
    editor_loading_end(&ld);
    st_session_end(s, rc);
    st_frame_destroy(&e.frame);
    st_ui_destroy(&e.ui);
    st_gpu_destroy(&e.gpu);
    if (e.win)
        glfwDestroyWindow(e.win);
    glfwTerminate();
    st_script_free(&script);
    st_presets_free(&e.presets);
    return rc == 0 ? 0 : (rc > 128 ? rc : 1);
}
