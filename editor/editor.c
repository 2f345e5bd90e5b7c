/* The interactive editor: a GLFW window on the same pipeline as `sculpt` and
 * `render`. Scripted runs (--replay, --screenshot, --quit) drive the same
 * loop. Without a display it renders the map headlessly instead. */
#define _POSIX_C_SOURCE 200809L
#include <glad/gl.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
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
#include "args.h"
#include "edit.h"
#include "doc.h"
#include "dialog.h"
#include "export.h"
#include "glfw_context.h"
#include "gpu/gpu.h"
#include "io.h"
#include "result.h"
#include "progress.h"
#include "scenes.h"
#include "ui.h"

#define PANEL_W 250

static volatile sig_atomic_t got_signal;
static void on_signal(int sig) { got_signal = sig; }

/* Where the recovery file lives: $STRATA_RECOVERY, else
 * ${XDG_CACHE_HOME:-$HOME/.cache}/strata/recovery.exr. */
static const char *recovery_path(void)
{
    static char path[4096];
    const char *env = getenv("STRATA_RECOVERY");
    if (env && *env)
        return env;
    const char *cache = getenv("XDG_CACHE_HOME"), *home = getenv("HOME");
    char dir[3900];
    if (cache && *cache)
        snprintf(dir, sizeof dir, "%s/strata", cache);
    else
        snprintf(dir, sizeof dir, "%s/.cache/strata", home && *home ? home : "/tmp");
    char parent[3900];
    snprintf(parent, sizeof parent, "%s", dir);
    char *slash = strrchr(parent, '/');
    if (slash) {
        *slash = '\0';
        mkdir(parent, 0755);
    }
    mkdir(dir, 0755);
    snprintf(path, sizeof path, "%s/recovery.exr", dir);
    return path;
}

/* What one pass between frames brings back from the GPU, at most: 16 MiB
 * (on llvmpipe here, 36 to 38 ms a pass on average and 53 ms at worst, on maps
 * of 8192 and 16384 texels a side). */
#define FILL_BUDGET ((size_t)16 << 20)

/* What the panel asks about unsaved changes before doing it. */
typedef enum ask_kind { ASK_NONE, ASK_QUIT, ASK_OPEN } ask_kind;

typedef struct editor {
    GLFWwindow *win;
    st_gl_context ctx;
    st_gpu *gpu;
    st_ui *ui;
    st_doc *doc;
    st_gpu_doc *gdoc;   /* the document's GPU mirror */
    size_t fills_told;  /* the document's failed read-backs said so far */
    double texels_failed_at; /* when bringing the texels back last failed (0: never) */
    st_presets presets;
    char save_path[4096];
    st_render_params rp;
    int preset;         /* index into presets */
    /* the panel's rows scroll (the wheel over the panel) when the window is
     * shorter than they are: how far down they are scrolled, and their
     * height (with what the bottom of the panel says) at the last frame */
    float panel_scroll, panel_h;
    /* the last view whose pyramids were all there: a view whose pyramids
     * cannot be made (memory) goes back to it */
    st_trace_opts drawn_opts;
    st_view drawn_view;
    bool drawn;
    float radius, strength, height;
    int layer;          /* ST_LAYER_AUTO or 0..3 */
    bool painting, orbiting, panning;
    double last_x, last_y;
    bool clicked;
    bool dirty;         /* changes since the last save */
    unsigned long saved_state; /* the history's state (st_history_state) saved last */
    /* closing, or opening another map, with unsaved changes asks first:
     * the question holds for the history's state it was asked at (a change
     * or a save since voids it, and the next try asks again) */
    struct {
        ask_kind kind;
        unsigned long state;
        char path[4096]; /* ASK_OPEN: the map to open */
    } ask;
    double last_autosave, autosave_every; /* seconds; 0: never */
    bool wrote_recovery; /* the recovery file is this session's: its autosave made
                          * it, or the session recovered from it */
    bool autosave_failing, rebuild_failing; /* reported once, until they work again */
    char save_error[256]; /* why the last save failed, until one succeeds */
    bool title_dirty;     /* the window title shows unsaved changes */
    char message[640];
    st_load_opts load;    /* how maps are read: --channel, --normalize, ... */
    st_rebuild_info last_rebuild;
    double fps;
    /* what the view costs, from its cost view a frame or more later
     * (st_frame_cost_begin), for this document */
    st_render_cost cost;
    bool measured;
    bool previewed;       /* a frame of this document is on screen */
    bool shown;           /* a complete frame of this document is on screen */
    bool filled;          /* nothing of it is left on the GPU alone to bring back */
    float cursor[4];
    bool typing;       /* the typed path is up: open, or save as (typing_save) */
    bool typing_save;
    char typed[1024];
    bool typed_given;  /* typed holds the name offered (save as), which the
                        * first character typed replaces and Backspace edits */
    st_frame *frame;      /* the view, redrawn where and as far as something changed */
    bool redraw;          /* input arrived or the panel changed: present and swap */
    bool opened;          /* past opening: progress drawn mid-work polls no input */
    double dab_t;         /* when the oldest dab not yet on screen was made (0: none) */
    double dab_latency_ms; /* from the last dab's input to the swap that showed it */
} editor;

static void set_message(editor *e, const char *what, const char *arg)
{
    snprintf(e->message, sizeof e->message, "%.60s%s%.570s", what, what[0] ? " " : "", arg);
    e->redraw = true;
}

/* Where a map read from `path` is saved: the file itself when it is a
 * document; beside it as NAME.exr (or NAME-2.exr, ... when that exists)
 * when it was imported, so that a save never overwrites the file imported. */
static void save_path_for(const char *path, bool native, char *out, size_t n)
{
    snprintf(out, n, "%s", path);
    if (native)
        return;
    const char *dot = strrchr(path, '.'), *slash = strrchr(path, '/');
    int stem = dot && (!slash || dot > slash) ? (int)(dot - path) : (int)strlen(path);
    struct stat sb;
    for (int k = 1; k < 1000; k++) {
        char suffix[16] = "";
        if (k > 1)
            snprintf(suffix, sizeof suffix, "-%d", k);
        snprintf(out, n, "%.*s%s.exr", stem, path, suffix);
        if (stat(out, &sb) != 0)
            return;
    }
}

/* The map's texels, for the CPU: read back from the GPU the first time
 * (the editor lets them go once they are there, until something on the CPU
 * reads them). A failure is said in the panel; the texels stay on the GPU. */
static int texels(editor *e)
{
    int rc = st_doc_texels(e->doc);
    e->texels_failed_at = rc ? st_seconds() : 0.0;
    if (rc)
        set_message(e, "GPU read-back failed:", st_error_detail());
    return rc;
}

/* The same for what happens without being asked (picking under the moving
 * cursor, the iterations measure): after a failure, tried again only some
 * seconds later, not at every event. */
static int texels_unasked(editor *e)
{
    if (e->texels_failed_at > 0.0 && st_seconds() - e->texels_failed_at < 5.0)
        return st_fail(ST_ERR_NOMEM, "the map's texels are still on the GPU only");
    return texels(e);
}

static int save_map(editor *e, const char *path)
{
    int rc = st_doc_texels(e->doc);
    if (!rc)
        rc = st_map_save(path, e->doc->map);
    if (rc) {
        /* the document stays dirty; the panel keeps saying why until a save works */
        fprintf(stderr, "strata edit: %s\n", st_error_detail());
        snprintf(e->save_error, sizeof e->save_error, "not saved: %.230s", st_error_detail());
        return rc;
    }
    e->dirty = false;
    e->saved_state = st_history_state(e->doc->hist);
    if (e->ask.kind == ASK_QUIT)
        e->ask.kind = ASK_NONE; /* nothing is unsaved to ask about */
    e->save_error[0] = '\0';
    e->title_dirty = !e->dirty; /* the title names the file saved to */
    set_message(e, "saved", path);
    printf("strata edit: saved %s\n", path);
    fflush(stdout);
    return ST_OK;
}

/* Asks what to do with the unsaved changes before quitting, or before
 * opening `path`: the panel shows the question and its answers until one is
 * given, or the map changes. */
static void ask(editor *e, ask_kind kind, const char *path)
{
    e->ask.kind = kind;
    e->ask.state = st_history_state(e->doc->hist);
    snprintf(e->ask.path, sizeof e->ask.path, "%s", path ? path : "");
    e->message[0] = '\0'; /* the question is what the panel says now */
    e->redraw = true;
}

/* Whether `kind` was asked about and the question still holds: for these
 * changes, not for any made or saved since. */
static bool asked(const editor *e, ask_kind kind)
{
    return e->ask.kind == kind && st_history_state(e->doc->hist) == e->ask.state;
}

static bool quit_confirmed(const editor *e) { return asked(e, ASK_QUIT); }

static int write_recovery(editor *e, const char *failed);
static int autosave(editor *e) { return write_recovery(e, "autosave failed"); }

/* The editor whose unsaved changes an exit from under the session must
 * keep: Xlib ends the process with exit(1) when the display goes away (the
 * X server stops, the window is destroyed behind the editor's back), and
 * exit runs the atexit handlers. Set while the session runs. */
static editor *live_editor;

static void keep_changes_at_exit(void)
{
    editor *e = live_editor;
    live_editor = NULL;
    if (!e || !e->dirty)
        return;
    if (autosave(e) == ST_OK)
        fprintf(stderr, "strata edit: lost the display; the unsaved changes are in the recovery "
                "file %s\n", recovery_path());
    else
        fprintf(stderr, "strata edit: lost the display, and the unsaved changes could not be "
                "kept: %s\n", st_error_detail());
}

/* Writes the recovery file when there are unsaved changes. A failure is
 * reported once (as `failed`: what was tried), on stderr and in the panel,
 * not at every attempt. */
static int write_recovery(editor *e, const char *failed)
{
    e->last_autosave = st_seconds();
    if (!e->dirty)
        return ST_OK;
    /* for speed: the editor waits for it (a dirty document's texels are
     * here: its edits brought them back) */
    int rc = st_doc_texels(e->doc);
    if (!rc)
        rc = st_map_save_with(recovery_path(), e->doc->map, ST_EXR_RLE);
    if (rc && !e->autosave_failing) {
        fprintf(stderr, "strata edit: %s: %s\n", failed, st_error_detail());
        char what[96];
        snprintf(what, sizeof what, "%s:", failed);
        set_message(e, what, st_error_detail());
    } else if (!rc && e->autosave_failing) {
        set_message(e, "autosave works again:", recovery_path());
    }
    e->autosave_failing = rc != ST_OK;
    e->wrote_recovery |= rc == ST_OK;
    return rc;
}

/* Reports a stroke the document refused (out of memory): nothing changed. */
/* Whether the map differs from what was saved last, as the history tells
 * it: undo and redo back to the saved state leave nothing unsaved, and a
 * stroke that changed nothing (or was refused) changes nothing. */
static void note_changes(editor *e)
{
    e->dirty = st_history_state(e->doc->hist) != e->saved_state;
    if (e->ask.kind != ASK_NONE && !asked(e, e->ask.kind))
        e->ask.kind = ASK_NONE; /* asked about other changes: the next try asks again */
}

static void stroke_done(editor *e, int rc, size_t dropped)
{
    note_changes(e);
    if (rc) {
        fprintf(stderr, "strata edit: %s\n", st_error_detail());
        set_message(e, "", st_error_detail());
    } else if (dropped) {
        snprintf(e->message, sizeof e->message, "undo: the memory cap dropped %zu old steps",
                 dropped);
    }
}

/* The brush the user has now, with Ctrl inverting and Shift smoothing. */
static st_brush current_brush(editor *e)
{
    st_brush b = e->presets.b[e->preset];
    bool ctrl = glfwGetKey(e->win, GLFW_KEY_LEFT_CONTROL) == GLFW_PRESS ||
                glfwGetKey(e->win, GLFW_KEY_RIGHT_CONTROL) == GLFW_PRESS;
    bool shift = glfwGetKey(e->win, GLFW_KEY_LEFT_SHIFT) == GLFW_PRESS ||
                 glfwGetKey(e->win, GLFW_KEY_RIGHT_SHIFT) == GLFW_PRESS;
    const char *swap = NULL;
    if (shift)
        swap = "smooth";
    else if (ctrl)
        swap = b.kind == ST_BRUSH_RAISE ? "lower" : b.kind == ST_BRUSH_LOWER ? "raise"
               : b.kind == ST_BRUSH_ADD ? "carve" : b.kind == ST_BRUSH_CARVE ? "add" : NULL;
    const st_brush *alt = swap ? st_presets_find(&e->presets, swap) : NULL;
    if (alt)
        b = *alt;
    b.radius = e->radius;
    b.strength = e->strength;
    b.height = e->height;
    return b;
}

/* Picks the mouse ray against the map exactly; returns the hit and the
 * surface under it (the closest one to the hit height). */
static bool pick(editor *e, double mx, double my, bool asked, float out[3], int *surface)
{
    int fw, fh, ww, wh;
    glfwGetFramebufferSize(e->win, &fw, &fh);
    glfwGetWindowSize(e->win, &ww, &wh);
    float sx = (float)fw / (float)(ww > 0 ? ww : 1), sy = (float)fh / (float)(wh > 0 ? wh : 1);
    float px = (float)mx * sx - PANEL_W, py = (float)my * sy;
    st_render_params rp = e->rp;
    rp.width = fw - PANEL_W;
    rp.height = fh;
    if (px < 0 || rp.width <= 0 || (asked ? texels(e) : texels_unasked(e)))
        return false;
    const st_map *m = e->doc->map;
    /* the mouse ray as the renderer enters the volume with it, then the
     * exact walk in texture space */
    float o[3], d[3];
    if (!st_camera_entry(m, &rp, px, py, o, d))
        return false;
    st_hit h;
    st_trace_pick(m, e->rp.opts.surface, o, d, &h);
    if (!h.hit)
        return false;
    out[0] = h.x;
    out[1] = h.y;
    out[2] = h.h;
    int cx = (int)fminf(fmaxf(h.x, 0.0f), (float)m->w - 1), cy = (int)fminf(fmaxf(h.y, 0.0f), (float)m->h - 1);
    float t[4];
    st_map_get(m, cx, cy, t);
    int best = 0;
    float bd = 2.0f;
    for (int s = 0; s < 4; s++)
        if (st_surface_present(t, s) && fabsf(t[s] - h.h) < bd) {
            bd = fabsf(t[s] - h.h);
            best = s;
        }
    *surface = best;
    return true;
}

static void frame_map(editor *e)
{
    st_render_params def = st_render_default(0, 0);
    e->rp.yaw = def.yaw;
    e->rp.pitch = def.pitch;
    e->rp.dist = def.dist;
    e->rp.pan[0] = e->rp.pan[1] = e->rp.pan[2] = 0.0f;
}

static int open_document(editor *e, const char *path);
static void request_open(editor *e, const char *path);
static void answer(editor *e, char a);
static void save_as(editor *e, const char *path);
static void ask_for_file(editor *e, bool save);

static void on_scroll(GLFWwindow *w, double dx, double dy)
{
    (void)dx;
    editor *e = glfwGetWindowUserPointer(w);
    e->redraw = true;
    double mx, my;
    glfwGetCursorPos(w, &mx, &my);
    if (mx <= PANEL_W) /* clamped to the rows' height where the panel is drawn */
        e->panel_scroll = fmaxf(e->panel_scroll - 40.0f * (float)dy, 0.0f);
    else
        e->rp.dist = fminf(fmaxf(e->rp.dist * powf(0.9f, (float)dy), 0.1f), 20.0f);
}

static void on_button(GLFWwindow *w, int button, int action, int mods)
{
    editor *e = glfwGetWindowUserPointer(w);
    e->redraw = true;
    glfwGetCursorPos(w, &e->last_x, &e->last_y);
    if (button == GLFW_MOUSE_BUTTON_MIDDLE) {
        e->orbiting = action == GLFW_PRESS && !(mods & GLFW_MOD_SHIFT);
        e->panning = action == GLFW_PRESS && (mods & GLFW_MOD_SHIFT);
    } else if (button == GLFW_MOUSE_BUTTON_LEFT) {
        if (action == GLFW_PRESS)
            e->clicked = true;
        if (action == GLFW_PRESS && e->last_x > PANEL_W) {
            float p[3];
            int surface;
            if (pick(e, e->last_x, e->last_y, true, p, &surface)) {
                st_brush b = current_brush(e);
                int rc = st_doc_stroke_begin(e->doc, &b,
                                             e->layer == ST_LAYER_AUTO ? surface : e->layer);
                if (rc) {
                    stroke_done(e, rc, 0);
                    return;
                }
                st_doc_stroke_point(e->doc, p[0], p[1]);
                e->painting = true;
                if (e->dab_t == 0.0)
                    e->dab_t = st_seconds();
                e->dirty = true;
            }
        } else if (action == GLFW_RELEASE && e->painting) {
            size_t dropped = 0;
            int rc = st_doc_stroke_end(e->doc, &dropped);
            stroke_done(e, rc, dropped);
            e->painting = false;
        }
    }
}

static void on_cursor(GLFWwindow *w, double x, double y)
{
    editor *e = glfwGetWindowUserPointer(w);
    e->redraw = true;
    double dx = x - e->last_x, dy = y - e->last_y;
    e->last_x = x;
    e->last_y = y;
    if (e->orbiting) {
        e->rp.yaw += (float)dx * 0.4f;
        e->rp.pitch = fminf(fmaxf(e->rp.pitch + (float)dy * 0.3f, -80.0f), 89.5f);
        } else if (e->panning) {
        float s = (float)(e->doc->map->w > e->doc->map->h ? e->doc->map->w : e->doc->map->h) *
                  e->rp.dist * 0.002f;
        float yaw = e->rp.yaw * 3.14159265f / 180.0f;
        e->rp.pan[0] += (float)(-dx * sinf(yaw) - dy * cosf(yaw)) * s;
        e->rp.pan[1] += (float)(dx * cosf(yaw) - dy * sinf(yaw)) * s;
        }
    float p[3];
    int surface;
    /* while the texels are still coming back between frames, the cursor
     * shows no ring rather than wait for the rest of them (a click does) */
    bool coming = !e->filled && st_doc_texels_away(e->doc);
    if (x > PANEL_W && !coming && pick(e, x, y, e->painting, p, &surface)) {
        e->cursor[0] = p[0];
        e->cursor[1] = p[1];
        e->cursor[2] = p[2];
        e->cursor[3] = e->radius;
        if (e->painting) {
            st_doc_stroke_point(e->doc, p[0], p[1]);
            if (e->dab_t == 0.0)
                e->dab_t = st_seconds();
        }
    } else {
        e->cursor[3] = 0.0f;
    }
}

static void on_key(GLFWwindow *w, int key, int scancode, int action, int mods)
{
    (void)scancode;
    if (action == GLFW_RELEASE)
        return;
    editor *e = glfwGetWindowUserPointer(w);
    e->redraw = true;
    bool ctrl = mods & GLFW_MOD_CONTROL, shift = mods & GLFW_MOD_SHIFT;
    if (e->typing) {
        size_t n = strlen(e->typed);
        if (key == GLFW_KEY_BACKSPACE)
            e->typed_given = false; /* editing the name offered */
        if (key == GLFW_KEY_ESCAPE)
            e->typing = false;
        else if (key == GLFW_KEY_BACKSPACE && n)
            e->typed[n - 1] = '\0';
        else if ((key == GLFW_KEY_ENTER || key == GLFW_KEY_KP_ENTER) && n) {
            e->typing = false;
            if (e->typing_save)
                save_as(e, e->typed);
            else
                request_open(e, e->typed);
        }
        return;
    }
    bool enter = key == GLFW_KEY_ENTER || key == GLFW_KEY_KP_ENTER;
    if (asked(e, ASK_OPEN) && (enter || (key == GLFW_KEY_O && !ctrl) ||
                               (ctrl && !shift && key == GLFW_KEY_S) || key == GLFW_KEY_ESCAPE)) {
        answer(e, key == GLFW_KEY_ESCAPE ? 'c' : key == GLFW_KEY_S ? 's' : 'd');
        return;
    }
    if (asked(e, ASK_QUIT) && (key == GLFW_KEY_ESCAPE || (ctrl && !shift && key == GLFW_KEY_S))) {
        answer(e, key == GLFW_KEY_ESCAPE ? 'c' : 's');
        return;
    }
    if (ctrl && key == GLFW_KEY_Q) {
        glfwSetWindowShouldClose(w, GLFW_TRUE); /* as closing the window: asks first when unsaved */
    } else if (ctrl && key == GLFW_KEY_O) {
        ask_for_file(e, false);
    } else if (ctrl && shift && key == GLFW_KEY_S) {
        ask_for_file(e, true);
    } else if (ctrl && key == GLFW_KEY_Z) {
        if (shift ? st_doc_redo(e->doc) : st_doc_undo(e->doc))
            note_changes(e);
    } else if (ctrl && key == GLFW_KEY_S) {
        save_map(e, e->save_path);
    } else if (key == GLFW_KEY_LEFT_BRACKET) {
        e->radius = fmaxf(1.0f, e->radius / 1.15f);
    } else if (key == GLFW_KEY_RIGHT_BRACKET) {
        e->radius = fminf(ST_BRUSH_MAX_RADIUS, e->radius * 1.15f);
    } else if (key == GLFW_KEY_MINUS) {
        e->strength = fmaxf(0.0f, e->strength - 0.02f);
    } else if (key == GLFW_KEY_EQUAL) {
        e->strength = fminf(1.0f, e->strength + 0.02f);
    } else if (key == GLFW_KEY_F) {
        frame_map(e);
    } else if (key == GLFW_KEY_M) {
        e->rp.opts.surface = e->rp.opts.surface == ST_SURFACE_SMOOTH ? ST_SURFACE_COLUMNS
                                                                     : ST_SURFACE_SMOOTH;
    } else if (key == GLFW_KEY_KP_1) {
        e->rp.yaw = 90.0f, e->rp.pitch = 5.0f; /* front: the image's bottom edge */
    } else if (key == GLFW_KEY_KP_3) {
        e->rp.yaw = 0.0f, e->rp.pitch = 5.0f; /* right */
    } else if (key == GLFW_KEY_KP_7) {
        e->rp.yaw = 90.0f, e->rp.pitch = 89.5f; /* top: as the image reads */
    } else if (key == GLFW_KEY_LEFT || key == GLFW_KEY_RIGHT) {
        e->rp.light_az += key == GLFW_KEY_LEFT ? -10.0f : 10.0f;
    } else if (key == GLFW_KEY_UP || key == GLFW_KEY_DOWN) {
        e->rp.light_el = fminf(fmaxf(e->rp.light_el + (key == GLFW_KEY_UP ? 5.0f : -5.0f), 5.0f), 90.0f);
    } else if (key == GLFW_KEY_Q && !ctrl && quit_confirmed(e)) {
        answer(e, 'd');
    }
}

/* A file dropped on the window opens, as the open button's would (the
 * first, when there are several). */
static void on_drop(GLFWwindow *w, int count, const char **paths)
{
    editor *e = glfwGetWindowUserPointer(w);
    e->redraw = true;
    if (count < 1 || e->painting)
        return;
    if (count > 1)
        printf("strata edit: %d files dropped; opening the first\n", count);
    e->typing = false;
    request_open(e, paths[0]);
}

static void on_refresh(GLFWwindow *w)
{
    editor *e = glfwGetWindowUserPointer(w);
    e->redraw = true; /* uncovered or resized: the window needs its pixels again */
}

static void on_char(GLFWwindow *w, unsigned int cp)
{
    editor *e = glfwGetWindowUserPointer(w);
    e->redraw = true;
    if (e->typing && e->typed_given && cp >= 32 && cp < 127) {
        e->typed[0] = '\0'; /* a new name instead of the one offered */
        e->typed_given = false;
    }
    size_t n = strlen(e->typed);
    if (e->typing && cp >= 32 && cp < 127 && n + 1 < sizeof e->typed) {
        e->typed[n] = (char)cp;
        e->typed[n + 1] = '\0';
    }
}

/* The pyramids the view needs: the gap pyramid of the surface model shown,
 * and its paper pyramid while a paper method or the inversions view is on. */
static unsigned wanted_pyramids(const editor *e)
{
    st_surface s = e->rp.opts.surface;
    bool paper = st_method_reduce(e->rp.opts.method) == ST_REDUCE_PAPER ||
                 e->rp.view == ST_VIEW_INVERSIONS;
    return ST_DOC_PYR(s, ST_REDUCE_GAP) | (paper ? ST_DOC_PYR(s, ST_REDUCE_PAPER) : 0u);
}

/* Replaces the document with a map from disk (same size or not), whatever
 * it holds: request_open asks first where changes would be lost. On a
 * failure the document stays as it was, and the panel says why. */
static int open_document(editor *e, const char *path)
{
    st_map *m = NULL;
    st_doc *d = NULL;
    st_gpu_doc *gd = NULL;
    st_load_info info;
    if (st_map_load(path, &e->load, &m, &info) ||
        st_doc_create(m, wanted_pyramids(e) | ST_DOC_UNBUILT, ST_HISTORY_DEFAULT_CAP, &d) ||
        st_gpu_doc_create_releasing(e->gpu, d, &gd)) { /* built on the GPU, read back when needed */
        set_message(e, "open failed:", st_error_detail());
        st_doc_destroy(&d);
        return ST_ERR_IO;
    }
    gd->time_later = true;
    e->previewed = e->shown = e->measured = e->filled = false;
    /* the figures of the document before go with it */
    memset(&e->last_rebuild, 0, sizeof e->last_rebuild);
    e->dab_latency_ms = 0.0;
    e->fills_told = 0;
    st_gpu_doc_destroy(&e->gdoc);
    st_doc_destroy(&e->doc);
    e->doc = d;
    e->gdoc = gd;
    save_path_for(path, info.native, e->save_path, sizeof e->save_path);
    e->dirty = false;
    e->ask.kind = ASK_NONE;
    e->saved_state = st_history_state(d->hist);
    e->title_dirty = !e->dirty; /* the title names the file opened */
    frame_map(e);
    st_frame_invalidate(e->frame);
    if (info.how[0]) {
        char msg[640];
        snprintf(msg, sizeof msg, "%.500s; saves go to %.100s", info.how, e->save_path);
        set_message(e, "", msg);
    } else {
        set_message(e, "opened", path);
    }
    printf("strata edit: opened %s\n", path);
    fflush(stdout);
    return ST_OK;
}

/* Opens `path`; with unsaved changes, asks first (answer). */
static void request_open(editor *e, const char *path)
{
    if (e->dirty) {
        ask(e, ASK_OPEN, path);
        printf("strata edit: unsaved changes; asked before opening %s\n", path);
        fflush(stdout);
    } else {
        open_document(e, path);
    }
}

/* The answer to the question the panel asks (ask): 's' saves the changes,
 * then quits or opens where the save worked; 'd' lets them go (on purpose:
 * with the recovery file this session wrote of them); 'c' keeps them and
 * does neither. */
static void answer(editor *e, char a)
{
    ask_kind kind = e->ask.kind;
    char path[sizeof e->ask.path];
    snprintf(path, sizeof path, "%s", e->ask.path);
    e->ask.kind = ASK_NONE;
    e->redraw = true;
    if (a == 'c') {
        set_message(e, kind == ASK_OPEN ? "not opened:" : "not quit:", "the changes are kept");
        return;
    }
    if (a == 's' && save_map(e, e->save_path) != ST_OK)
        return; /* the panel says why; the changes stay */
    if (kind == ASK_QUIT) {
        e->dirty = false;
        glfwSetWindowShouldClose(e->win, GLFW_TRUE);
        return;
    }
    bool had_recovery = e->wrote_recovery;
    if (open_document(e, path) == ST_OK && a == 'd' && had_recovery) {
        remove(recovery_path()); /* what it kept was let go */
        e->wrote_recovery = false;
    }
}

/* Saves to `path` chosen by the user; a name without .exr gets it (the
 * document is an EXR), and the document is saved there from then on. */
static void save_as(editor *e, const char *path)
{
    char p[4096], eb[8];
    snprintf(p, sizeof p, "%s%s", path, strcmp(st_path_ext(path, eb), "exr") ? ".exr" : "");
    if (save_map(e, p) == ST_OK)
        snprintf(e->save_path, sizeof e->save_path, "%s", p);
}

/* The open and save buttons: the desktop's dialog, else the typed path. */
static void ask_for_file(editor *e, bool save)
{
    char path[4096];
    int r = st_dialog_file(save, e->save_path, path, sizeof path);
    if (r > 0 && save)
        save_as(e, path);
    else if (r > 0)
        request_open(e, path);
    else if (r == 0)
        set_message(e, save ? "save" : "open", "cancelled");
    else {
        e->typing = true;
        e->typing_save = save;
        snprintf(e->typed, sizeof e->typed, "%.1000s", save ? e->save_path : "");
        e->typed_given = save;
    }
}

/* Text in the panel's width, broken at spaces (a word wider than the
 * panel where it must be); returns the y under it. With no ui, only
 * measures. */
static float panel_text(st_ui *ui, float y, const char *text, const float rgba[4])
{
    const float room = (float)(PANEL_W - 16);
    char line[256];
    while (*text) {
        size_t n = strlen(text), fit = 1;
        while (fit < n && fit < sizeof line - 1 && st_ui_text_width(text, fit + 1) <= room)
            fit++;
        if (fit < n) {
            size_t at = fit;
            while (at > fit / 2 && text[at] != ' ')
                at--;
            n = text[at] == ' ' ? at : fit;
        }
        snprintf(line, sizeof line, "%.*s", (int)n, text);
        if (ui)
            st_ui_text(ui, 10, y, line, rgba);
        y += 14;
        text += n;
        while (*text == ' ')
            text++;
    }
    return y;
}

static void draw_panel(editor *e, int fw, int fh)
{
    static const float bg[4] = {0.12f, 0.13f, 0.15f, 0.97f}, dim[4] = {0.62f, 0.65f, 0.70f, 1.0f},
                       fg[4] = {0.92f, 0.93f, 0.95f, 1.0f}, warn[4] = {1.0f, 0.75f, 0.3f, 1.0f};
    double mx, my;
    glfwGetCursorPos(e->win, &mx, &my);
    int ww, wh;
    glfwGetWindowSize(e->win, &ww, &wh);
    float scale = (float)fw / (float)(ww > 0 ? ww : 1);
    st_ui_begin(e->ui, fw, fh, (float)mx * scale, (float)my * scale, e->clicked,
                glfwGetMouseButton(e->win, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS);
    st_ui_rect(e->ui, 0, 0, PANEL_W, (float)fh, bg);
    /* rows that do not fit scroll: at most until the last is in the window */
    e->panel_scroll = fminf(e->panel_scroll, fmaxf(e->panel_h - (float)fh, 0.0f));
    float y = 12 - e->panel_scroll;
    char line[256];
    st_ui_text(e->ui, 10, y, "BRUSH", dim);
    y += 20;
    for (int i = 0; i < e->presets.n; i++, y += 18)
        if (st_ui_row(e->ui, 6, y, PANEL_W - 12, e->presets.b[i].name, i == e->preset)) {
            e->preset = i;
            e->radius = e->presets.b[i].radius;
            e->strength = e->presets.b[i].strength;
            e->height = e->presets.b[i].height;
        }
    y += 6;
    snprintf(line, sizeof line, "radius %.1f   [ ]", e->radius);
    st_ui_slider(e->ui, 6, y, PANEL_W - 12, line, &e->radius, 1.0f, 512.0f, true);
    y += 20;
    snprintf(line, sizeof line, "strength %.2f   - =", e->strength);
    st_ui_slider(e->ui, 6, y, PANEL_W - 12, line, &e->strength, 0.0f, 1.0f, false);
    y += 20;
    snprintf(line, sizeof line, "height %.2f", e->height);
    st_ui_slider(e->ui, 6, y, PANEL_W - 12, line, &e->height, 0.0f, 1.0f, false);
    y += 26;
    st_ui_text(e->ui, 10, y, "LAYER", dim);
    y += 18;
    static const char *const layers[5] = {"auto", "0", "1", "2", "3"};
    for (int i = 0; i < 5; i++)
        if (st_ui_row(e->ui, 6 + 46.0f * i, y, 44, layers[i], e->layer == i - 1))
            e->layer = i - 1;
    y += 26;
    st_ui_text(e->ui, 10, y, "SURFACE   M", dim);
    y += 18;
    for (int i = 0; i < 2; i++)
        if (st_ui_row(e->ui, 6 + 118.0f * i, y, 114, st_surface_names[i],
                      (int)e->rp.opts.surface == i))
            e->rp.opts.surface = (st_surface)i;
    y += 26;
    st_ui_text(e->ui, 10, y, "METHOD", dim);
    y += 18;
    static const st_method methods[4] = {ST_METHOD_MAXMIN, ST_METHOD_MAXMIN_PAPER,
                                         ST_METHOD_MAXMIN_NAIVE, ST_METHOD_RELIEF};
    for (int i = 0; i < 4; i++, y += 18)
        if (st_ui_row(e->ui, 6, y, PANEL_W - 12, st_method_name(methods[i]),
                      e->rp.opts.method == methods[i]))
            e->rp.opts.method = methods[i];
    if (e->rp.opts.method == ST_METHOD_RELIEF) {
        snprintf(line, sizeof line, "relief N %d (click: x2)", e->rp.opts.linear);
        if (st_ui_row(e->ui, 6, y, PANEL_W - 12, line, false))
            e->rp.opts.linear = e->rp.opts.linear >= 512 ? 4 : e->rp.opts.linear * 2;
        y += 18;
        snprintf(line, sizeof line, "relief K %d (click: +1)", e->rp.opts.binary);
        if (st_ui_row(e->ui, 6, y, PANEL_W - 12, line, false))
            e->rp.opts.binary = e->rp.opts.binary >= 12 ? 0 : e->rp.opts.binary + 1;
        y += 18;
    }
    y += 6;
    st_ui_text(e->ui, 10, y, "VIEW", dim);
    y += 18;
    static const char *const views[5] = {"shaded", "iterations", "inversions", "layers", "height"};
    for (int i = 0; i < 5; i++, y += 18) {
        char label[64];
        if (i == ST_VIEW_INVERSIONS)
            snprintf(label, sizeof label, "inversions, level %d", e->rp.inv_level);
        else if (i == ST_VIEW_HEIGHT)
            snprintf(label, sizeof label, "height of surface %d", e->rp.layer);
        else
            snprintf(label, sizeof label, "%s", views[i]);
        if (st_ui_row(e->ui, 6, y, PANEL_W - 12, label, (int)e->rp.view == i)) {
            /* a second click steps the level or the surface */
            if ((int)e->rp.view == i && i == ST_VIEW_INVERSIONS)
                e->rp.inv_level = e->rp.inv_level + 1 >= st_pyramid_level_count(e->doc->map->w,
                                                                                  e->doc->map->h)
                                      ? 1 : e->rp.inv_level + 1;
            if ((int)e->rp.view == i && i == ST_VIEW_HEIGHT)
                e->rp.layer = (e->rp.layer + 1) % 4;
            e->rp.view = (st_view)i;
        }
    }
    y += 6;
    if (st_ui_row(e->ui, 6, y, 70, "save", false))
        ask_for_file(e, true);
    if (st_ui_row(e->ui, 80, y, 80, "export", false)) {
        /* everything `strata export` writes, next to the document */
        char prefix[4096];
        snprintf(prefix, sizeof prefix, "%s", e->save_path);
        char *dot = strrchr(prefix, '.');
        if (dot && !strchr(dot, '/'))
            *dot = '\0';
        if (texels(e) == ST_OK && st_export_all(e->doc->map, prefix, ST_NORMALS_GL) == ST_OK)
            set_message(e, "exported", prefix);
        else
            set_message(e, "export failed:", st_error_detail());
    }
    if (st_ui_row(e->ui, 166, y, 76, "open", false))
        ask_for_file(e, false);
    y += 28;
    const st_sculpt_stats *s = &e->doc->stats;
    snprintf(line, sizeof line, "%.1f fps", e->fps);
    st_ui_text(e->ui, 10, y, line, fg);
    y += 16;
    snprintf(line, sizeof line, "rebuild: %zu tiles, %.2f ms", e->last_rebuild.tiles,
             e->gdoc->last_ms);
    st_ui_text(e->ui, 10, y, line, fg);
    y += 16;
    snprintf(line, sizeof line, "dab to pixels: %.1f ms", e->dab_latency_ms);
    st_ui_text(e->ui, 10, y, line, fg);
    y += 16;
    /* every ray of a pixel counts: the camera's, whichever way it looks, and
     * the shadow's */
    double px = e->cost.pixels ? (double)e->cost.pixels : 1.0;
    if (e->measured)
        snprintf(line, sizeof line, "iterations per pixel %.1f",
                 (e->cost.camera_iters + e->cost.shadow_iters) / px);
    else
        snprintf(line, sizeof line, "iterations per pixel");
    st_ui_text(e->ui, 10, y, line, fg);
    y += 16;
    if (e->measured)
        snprintf(line, sizeof line, "  camera %.1f + shadow %.1f", e->cost.camera_iters / px,
                 e->cost.shadow_iters / px);
    else
        snprintf(line, sizeof line, "  measuring");
    st_ui_text(e->ui, 10, y, line, dim);
    y += 16;
    snprintf(line, sizeof line, "gaps closed: %zu", s->gaps_closed);
    st_ui_text(e->ui, 10, y, line, fg);
    y += 16;
    snprintf(line, sizeof line, "undo %d  redo %d", st_history_undo_count(e->doc->hist),
             st_history_redo_count(e->doc->hist));
    st_ui_text(e->ui, 10, y, line, fg);
    y += 22;
    /* what the user must read (a question, an error, the path typed) stays
     * in the window when the panel is taller than it: over the rows above */
    char question[4200] = "";
    if (e->ask.kind == ASK_OPEN) {
        const char *slash = strrchr(e->ask.path, '/');
        snprintf(question, sizeof question, "unsaved changes: open %s without them?",
                 slash && slash[1] ? slash + 1 : e->ask.path);
    } else if (e->ask.kind == ASK_QUIT) {
        snprintf(question, sizeof question, "unsaved changes: quit without them?");
    }
    float need = e->typing ? 32.0f
                 : question[0] ? panel_text(NULL, 0, question, warn) + 3 * 18.0f + 4
                 : (e->save_error[0] ? panel_text(NULL, 0, e->save_error, warn) + 4 : 0) +
                       (e->message[0] ? panel_text(NULL, 0, e->message, dim) : 0);
    e->panel_h = y + e->panel_scroll + need + 4;
    if (y + need + 4 > (float)fh) {
        y = fmaxf((float)fh - need - 4, 0.0f);
        st_ui_rect(e->ui, 0, y - 6, PANEL_W, (float)fh - y + 6, bg);
    }
    if (e->panel_h > (float)fh) { /* where the rows are, of all of them */
        static const float bar[4] = {0.40f, 0.43f, 0.48f, 1.0f};
        float len = (float)fh * (float)fh / e->panel_h;
        st_ui_rect(e->ui, PANEL_W - 4, e->panel_scroll / e->panel_h * (float)fh, 3, len, bar);
    }
    if (e->typing) {
        /* a path too long for the panel shows its end, where the typing is */
        const char *what = e->typing_save ? "save as: " : "open: ", *tail = e->typed;
        const float room = (float)(PANEL_W - 20) - st_ui_text_width(what, strlen(what));
        while (*tail && st_ui_text_width(tail, strlen(tail)) + st_ui_text_width("..._", 4) > room)
            tail++;
        snprintf(line, sizeof line, "%s%s%.200s_", what, tail != e->typed ? "..." : "", tail);
        st_ui_text(e->ui, 10, y, line, warn);
        st_ui_text(e->ui, 10, y + 16, !e->typing_save ? "Enter opens, Esc cancels"
                                      : e->typed_given ? "typing replaces, Enter saves"
                                                       : "Enter saves, Esc cancels", dim);
    } else if (question[0]) {
        /* the answers, as buttons and keys (answer) */
        bool open = e->ask.kind == ASK_OPEN;
        y = panel_text(e->ui, y, question, warn) + 2;
        static const char *const rows[2][3][2] = {
            {{"save, then quit", "Ctrl+S"}, {"quit without saving", "Q"}, {"cancel", "Esc"}},
            {{"save, then open", "Ctrl+S"}, {"open without saving", "Enter"}, {"cancel", "Esc"}}};
        static const char answers[3] = {'s', 'd', 'c'};
        char a = 0;
        for (int i = 0; i < 3; i++, y += 18) {
            const char *const *r = rows[open][i];
            if (st_ui_row(e->ui, 6, y, PANEL_W - 12, r[0], false))
                a = answers[i];
            st_ui_text(e->ui, PANEL_W - 12 - st_ui_text_width(r[1], strlen(r[1])), y, r[1], dim);
        }
        if (a)
            answer(e, a);
    } else {
        if (e->save_error[0])
            y = panel_text(e->ui, y, e->save_error, warn) + 4;
        if (e->message[0])
            panel_text(e->ui, y, e->message,
                       e->autosave_failing || e->rebuild_failing ? warn : dim);
    }
    st_ui_end(e->ui);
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

/* While a map opens, the window shows the stage and how far it has come:
 * a progress hook, chained to the one the command line installed. After
 * that, work that goes on for over half a second (a save of a big map) shows
 * its stage and progress over the view the same way, until it ends. */
typedef struct loading {
    editor *e;
    char header[512]; /* "opening NAME" */
    st_progress_fn prev;
    void *prev_user;
    double last;
    bool on, opening, shown;
} loading;

/* One frame of the progress screen: `header` above the stage's name (NULL
 * for none), and a bar. */
typedef struct loading_frame {
    editor *e;
    const char *header, *what;
    double done;
} loading_frame;

static void draw_loading_frame(void *user)
{
    const loading_frame *f = user;
    editor *e = f->e;
    GLfloat clear[4];
    glGetFloatv(GL_COLOR_CLEAR_VALUE, clear);
    int fw, fh;
    glfwGetFramebufferSize(e->win, &fw, &fh);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
    glViewport(0, 0, fw, fh);
    glClearColor(0.16f, 0.17f, 0.19f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT);
    static const float text[4] = {0.9f, 0.9f, 0.9f, 1.0f}, track[4] = {0.3f, 0.3f, 0.33f, 1.0f},
                       bar[4] = {0.85f, 0.7f, 0.3f, 1.0f};
    float x = 0.2f * (float)fw, w = 0.6f * (float)fw, y = 0.5f * (float)fh;
    double done = f->done < 0.0 ? 0.0 : f->done > 1.0 ? 1.0 : f->done;
    st_ui_begin(e->ui, fw, fh, -1.0f, -1.0f, false, false);
    if (f->header)
        st_ui_text(e->ui, x, y - 40.0f, f->header, text);
    st_ui_text(e->ui, x, y - 20.0f, f->what, text);
    st_ui_rect(e->ui, x, y, w, 10.0f, track);
    st_ui_rect(e->ui, x, y, w * (float)done, 10.0f, bar);
    st_ui_end(e->ui);
    glfwSwapBuffers(e->win);
    /* while opening, the window stays alive (the input callbacks come later);
     * later, input waits until the work is done */
    if (!e->opened)
        glfwPollEvents();
    glClearColor(clear[0], clear[1], clear[2], clear[3]);
}

/* The stage may be GPU work of the same context: the GL state it had is
 * put back after the frame. */
static void draw_loading(editor *e, const char *header, const char *what, double done)
{
    loading_frame f = {e, header, what, done};
    st_gpu_preserving(e->gpu, draw_loading_frame, &f);
}

static void on_loading(void *user, st_progress_event ev, const char *what, double done,
                       double seconds)
{
    loading *l = user;
    if (l->prev)
        l->prev(l->prev_user, ev, what, done, seconds);
    double now = st_seconds();
    if (!l->opening) {
        if (ev == ST_PROGRESS_BEGIN)
            l->shown = false;
        if (ev == ST_PROGRESS_END && l->shown)
            l->e->redraw = true; /* the view again, over the progress */
        if (ev != ST_PROGRESS_STEP || seconds < 0.5)
            return;
    }
    if (ev == ST_PROGRESS_STEP && now - l->last < 0.05)
        return; /* at most 20 frames a second of it */
    l->last = now;
    l->shown = true;
    draw_loading(l->e, l->opening ? l->header : NULL, what,
                 ev == ST_PROGRESS_BEGIN ? 0.0 : ev == ST_PROGRESS_END ? 1.0 : done);
}

static void loading_begin(loading *l)
{
    st_progress_current(&l->prev, &l->prev_user);
    st_progress_hook(on_loading, l);
    l->on = l->opening = true;
    draw_loading(l->e, l->header, "", 0.0);
}

static void loading_end(loading *l)
{
    if (l->on)
        st_progress_hook(l->prev, l->prev_user);
    l->on = false;
}

/* No display: render the map headlessly and say where the image is. */
static int headless_view(const char *cmd, st_doc *d, st_surface surface, const char *shot)
{
    const char *out = shot ? shot : "strata-view.png";
    st_gl_context ctx;
    st_gpu *g = NULL;
    st_gpu_pyramid *p = NULL;
    unsigned char *px = st_malloc(1024 * 768 * 4);
    st_render_params rp = st_render_default(1024, 768);
    rp.opts.surface = surface;
    int rc = px ? st_cmd_gpu_open(NULL, &ctx, &g) : st_fail(ST_ERR_NOMEM, "out of memory");
    if (!rc)
        rc = st_gpu_pyramid_create(
            g, d->map, &(st_gpu_pyramid_desc){.surface = surface, .display = true}, &p);
    if (!rc)
        rc = st_gpu_render(g, d->map, p, NULL, &rp, px, NULL);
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
        ST_OPT("--replay", ST_OPT_STR, &replay),
        ST_OPT("--screenshot", ST_OPT_STR, &shot),
        ST_OPT("--save", ST_OPT_STR, &save_to),
        ST_OPT("--quit", ST_OPT_FLAG, &quit),
        ST_OPT("--recover", ST_OPT_FLAG, &recover),
        ST_OPT("--brushes", ST_OPT_STR, &brush_dir),
        ST_OPT("--window", ST_OPT_SIZE, win, .lo = 1, .hi = 8192),
        ST_OPT("--autosave", ST_OPT_FLOAT, &autosave_s, .lo = 0.0, .hi = 86400.0),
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
    int ww = win[0], wh = win[1];
    editor e = {.load = load};
    st_load_info info = {.native = true};
    st_script script = {0};
    st_map *m = NULL;
    int rc = st_cmd_load_presets(cmd, brush_dir, &e.presets);
    if (!rc && e.presets.n == 0)
        rc = st_fail(ST_ERR_NOFILE, "no brush presets in %s", st_presets_default_dir());
    if (!rc && replay)
        rc = st_script_load(replay, &e.presets, &script);
    const char *rec = recovery_path();
    struct stat sb;
    bool has_recovery = stat(rec, &sb) == 0;
    /* With a display the window opens first and shows how far opening the
     * map has come (reading it, building its pyramids) until the first frame. */
    glfwSetErrorCallback(on_glfw_error);
    bool display = !rc && open_display();
    loading ld = {.e = &e};
    snprintf(ld.header, sizeof ld.header, "opening %.400s",
             recover ? "the recovery file" : path ? path : "the default scene");
    if (display) {
        /* the title starts with "strata" once the editor takes input */
        char title[600];
        snprintf(title, sizeof title, "%s - strata", ld.header);
        rc = st_glfw_window_create(ww, wh, title, 1, &e.win);
        if (!rc) {
            st_glfw_context_wrap(e.win, &e.ctx);
            rc = st_gpu_create(&e.ctx, &e.gpu);
            /* the editor sets the state its own drawing needs: the GPU's
             * calls leave the rest state, and ask GL nothing for it */
            if (!rc)
                st_gpu_keep_state(e.gpu, false);
        }
        if (!rc)
            rc = st_ui_create(&e.ui);
        if (!rc)
            loading_begin(&ld);
    }
    if (!rc) {
        if (recover) {
            if (!has_recovery)
                rc = st_fail(ST_ERR_NOFILE, "--recover: there is no recovery file at %s", rec);
            else
                rc = st_cmd_load_map(cmd, rec, NULL, &m, NULL);
        } else if (path) {
            rc = st_cmd_load_map(cmd, path, &load, &m, &info);
        } else {
            rc = st_scene_create("default", 512, 512, &m);
        }
    }
    st_cmd_notes_flush(!rc); /* the import's line now */
    if (!rc)
        rc = st_doc_create(m, ST_DOC_PYR(surface, ST_REDUCE_GAP) | (display ? ST_DOC_UNBUILT : 0),
                           ST_HISTORY_DEFAULT_CAP, &e.doc);
    else
        st_map_destroy(&m);
    if (rc) {
        loading_end(&ld);
        rc = st_cmd_error(cmd);
        goto done;
    }
    if (save_to)
        snprintf(e.save_path, sizeof e.save_path, "%s", save_to);
    else if (path)
        save_path_for(path, info.native, e.save_path, sizeof e.save_path);
    else
        snprintf(e.save_path, sizeof e.save_path, "untitled.exr");
    if (info.how[0] && !save_to && path)
        snprintf(e.message, sizeof e.message, "imported; saves go to %.600s", e.save_path);
    if (recover) {
        /* the recovered changes are unsaved until a save: marked, asked
         * about on close, and the recovery file is this session's own (a
         * save, or quitting without one when asked, lets it go) */
        e.saved_state = ULONG_MAX;
        e.dirty = e.wrote_recovery = true;
        snprintf(e.message, sizeof e.message, "recovered, not saved yet: Ctrl+S saves to %.500s",
                 e.save_path);
    }
    if (!display) {
        if (replay && st_doc_run_script(e.doc, &script, false))
            rc = st_cmd_error(cmd);
        if (!rc)
            rc = headless_view(cmd, e.doc, (st_surface)surface, shot);
        if (!rc && save_to && st_map_save(save_to, e.doc->map))
            rc = st_cmd_error(cmd);
        goto done;
    }
    if (has_recovery && !recover)
        printf("strata: a recovery file from an earlier session is at %s; "
               "'strata edit --recover' opens it\n", rec);
    /* the pyramids are built once, on the GPU, and read back when the CPU
     * first needs them: after the first frame, or never if nothing does; so
     * are the map's texels, when nothing has edited them yet */
    rc = st_gpu_doc_create_releasing(e.gpu, e.doc, &e.gdoc);
    if (!rc)
        e.gdoc->time_later = true; /* a frame never waits for the GPU */
    if (!rc)
        rc = st_frame_create(e.gpu, &e.frame);
    e.rp = st_render_default(0, 0);
    e.rp.opts.surface = (st_surface)surface;
    if (!rc) {
        /* the view's program and its uniforms, while the window still says
         * what is being opened: the first frame then asks GL nothing */
        st_progress_begin("preparing the view");
        rc = st_frame_prepare(e.frame, e.doc->map,
                              e.gdoc->pyr[st_pyr_of(surface, ST_REDUCE_GAP)], NULL, &e.rp);
        st_progress_end(!rc);
    }
    ld.opening = false; /* from now on, only long work shows */
    e.opened = true;   /* the hook polls no input (the callbacks follow) */
    if (rc) {
        fprintf(stderr, "strata edit: %s\n", st_error_detail());
        goto done;
    }
    glfwSetWindowUserPointer(e.win, &e);
    glfwSetScrollCallback(e.win, on_scroll);
    glfwSetMouseButtonCallback(e.win, on_button);
    glfwSetCursorPosCallback(e.win, on_cursor);
    glfwSetKeyCallback(e.win, on_key);
    glfwSetCharCallback(e.win, on_char);
    glfwSetDropCallback(e.win, on_drop);
    glfwSetWindowRefreshCallback(e.win, on_refresh);
    glfwSwapInterval(0);
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    static bool at_exit_set;
    if (!at_exit_set)
        at_exit_set = atexit(keep_changes_at_exit) == 0;
    live_editor = &e;
    e.preset = 0;
    const st_brush *raise = st_presets_find(&e.presets, "raise");
    for (int i = 0; i < e.presets.n; i++)
        if (&e.presets.b[i] == raise)
            e.preset = i;
    e.radius = e.presets.b[e.preset].radius;
    e.strength = e.presets.b[e.preset].strength;
    e.height = e.presets.b[e.preset].height;
    e.layer = ST_LAYER_AUTO;
    e.last_autosave = st_seconds();
    e.autosave_every = autosave_s;
    e.title_dirty = !e.dirty; /* the first frame sets the title */
    int next_cmd = 0, full_frames_after_replay = 0;
    double fps_t = st_seconds();
    int fps_frames = 0;
    view_key last_view;
    memset(&last_view, 0, sizeof last_view);
    bool idle = false; /* the last pass drew nothing and has nothing left to do */
    e.redraw = true;
    while (!rc) {
        e.clicked = false;
        /* an idle editor waits for input (waking for autosave and signals) */
        if (idle)
            glfwWaitEventsTimeout(0.25);
        else
            glfwPollEvents();
        if (got_signal) {
            if (e.dirty && autosave(&e) == ST_OK) {
                fprintf(stderr, "strata edit: stopped by signal %d; recovery file at %s\n",
                        (int)got_signal, rec);
            } else if (e.dirty) {
                fprintf(stderr, "strata edit: stopped by signal %d; the unsaved changes are lost\n",
                        (int)got_signal);
            } else {
                fprintf(stderr, "strata edit: stopped by signal %d; nothing unsaved\n",
                        (int)got_signal);
            }
            rc = 128 + (int)got_signal;
            break;
        }
        /* one script line per frame, through the live pipeline, once what
         * lives only on the GPU is back (as a user's first stroke mostly
         * finds it: a frame on screen first, and the fill between frames) */
        if (next_cmd < script.n && e.filled) {
            const st_script_cmd *c = &script.cmds[next_cmd++];
            int arc = st_doc_apply(e.doc, c);
            if (c->op == ST_OP_STROKE)
                stroke_done(&e, arc, 0);
            else
                note_changes(&e);
            if (next_cmd == script.n)
                printf("strata edit: replay done (%d lines)\n", script.n), fflush(stdout);
        }
        /* the pyramids follow the view (a surface model, paper method or
         * inversions view switched on builds its pyramids, and off frees them) */
        unsigned want = wanted_pyramids(&e);
        if (want != st_doc_pyramids(e.doc)) {
            int wrc = st_doc_want(e.doc, want | ST_DOC_UNBUILT); /* filled by the GPU */
            if (!wrc)
                wrc = st_gpu_doc_sync(e.gdoc); /* what it did not make, the CPU builds */
            if (!wrc)
                e.filled = false; /* the new pyramids come back between frames too */
            if (wrc) {
                fprintf(stderr, "strata edit: %s\n", st_error_detail());
                set_message(&e, "", st_error_detail());
                /* back to the view before, where its pyramids are all on the
                 * GPU still (a refusal changes none); else to one that a
                 * pyramid there can draw: this surface model's gap pyramid,
                 * else the other's */
                st_surface sf = e.rp.opts.surface;
                if (e.drawn) {
                    e.rp.opts = e.drawn_opts;
                    e.rp.view = e.drawn_view;
                }
                unsigned back = wanted_pyramids(&e);
                for (int k = 0; k < ST_PYR_KINDS && e.drawn; k++)
                    if ((back & ST_DOC_BIT(k)) && !e.gdoc->pyr[k])
                        e.drawn = false;
                if (!e.drawn) {
                    st_surface other = (st_surface)(1 - sf);
                    if (!e.gdoc->pyr[st_pyr_of(sf, ST_REDUCE_GAP)] &&
                        e.gdoc->pyr[st_pyr_of(other, ST_REDUCE_GAP)])
                        sf = other;
                    e.rp.opts = (st_trace_opts){.method = ST_METHOD_MAXMIN, .surface = sf};
                    e.rp.view = ST_VIEW_SHADED;
                }
            }
        }
        if (wanted_pyramids(&e) == st_doc_pyramids(e.doc)) {
            e.drawn_opts = e.rp.opts;
            e.drawn_view = e.rp.view;
            e.drawn = true;
        }
        st_rebuild_info info;
        int rrc = st_doc_rebuild(e.doc, &info);
        if (!rrc && info.tiles) {
            e.last_rebuild = info;
            st_frame_map_changed(e.frame, info.bounds);
            e.redraw = true;
        }
        if (st_gpu_doc_poll(e.gdoc)) /* the GPU time of a rebuild came in */
            e.redraw = true;
        if (rrc && !e.rebuild_failing) { /* the tiles stay dirty: the next frame tries again */
            fprintf(stderr, "strata edit: rebuild failed: %s\n", st_error_detail());
            set_message(&e, "rebuild failed:", st_error_detail());
        }
        e.rebuild_failing = rrc != ST_OK;
        if (e.doc->stats.fills_failed != e.fills_told) { /* only time was lost: said once */
            e.fills_told = e.doc->stats.fills_failed;
            fprintf(stderr, "strata edit: the pyramid could not be read back from the GPU (%s); "
                            "the CPU built it\n", e.doc->fill_error);
            set_message(&e, "GPU read-back failed; the CPU built the pyramid:", e.doc->fill_error);
        }
        if (e.title_dirty != e.dirty) {
            char title[4200];
            snprintf(title, sizeof title, "strata - %s%s", e.save_path, e.dirty ? " *" : "");
            glfwSetWindowTitle(e.win, title);
            e.title_dirty = e.dirty;
        }
        int fw, fh;
        glfwGetFramebufferSize(e.win, &fw, &fh);
        int vw = fw - PANEL_W, vh = fh;
        st_frame_info fi = {.complete = true};
        if (vw > 8 && vh > 8) {
            st_render_params rp = e.rp;
            rp.width = vw;
            rp.height = vh;
            memcpy(rp.cursor, e.cursor, sizeof rp.cursor);
            /* the ring's colour tells the target layer: auto yellow, 0..3 */
            static const float ring[5][3] = {{1.0f, 0.9f, 0.2f}, {1.0f, 0.3f, 0.25f},
                                             {1.0f, 0.6f, 0.1f}, {0.3f, 0.95f, 0.35f},
                                             {0.35f, 0.6f, 1.0f}};
            memcpy(rp.cursor_rgb, ring[e.layer + 1], sizeof rp.cursor_rgb);
            int red = st_method_reduce(rp.opts.method);
            st_surface sf = rp.opts.surface;
            st_gpu_pyramid *p =
                e.gdoc->pyr[st_pyr_of(sf, red >= 0 ? (st_reduce)red : ST_REDUCE_GAP)];
            st_gpu_pyramid *paper = e.gdoc->pyr[st_pyr_of(sf, ST_REDUCE_PAPER)];
            /* what changed, and only that: a new view at a quarter of the
             * pixels then refined, a dab over the pixels it can reach */
            /* a document's first frame is the quick reduced one; the next
             * finishes it whole, in one update: nothing waits for input yet,
             * and bands would cost a swap each */
            /* no twin to draw from (the GPU could make none): the view waits,
             * the work is kept, and the next frame asks again */
            rc = p ? st_frame_update(e.frame, e.doc->map, p, paper, &rp,
                                     e.shown || !e.previewed ? 12.0 : 1e9, &fi)
                   : ST_OK;
            if (rc) {
                fprintf(stderr, "strata edit: %s\n", st_error_detail());
                break;
            }
            /* the cost changes with the camera, the light, the method and
             * the map: measured once the view has settled, and read a frame
             * or more later */
            view_key key;
            memset(&key, 0, sizeof key); /* padding too: the keys are compared bytewise */
            key.yaw = e.rp.yaw;
            key.pitch = e.rp.pitch;
            key.dist = e.rp.dist;
            memcpy(key.pan, e.rp.pan, sizeof key.pan);
            key.light_az = e.rp.light_az;
            key.light_el = e.rp.light_el;
            key.shadows = e.rp.shadows;
            key.opts = e.rp.opts;
            key.edits = e.doc->stats.dabs + e.doc->stats.undos + e.doc->stats.redos;
            key.vw = vw;
            key.vh = vh;
            key.doc = e.doc;
            if (p && fi.complete && e.shown && !e.painting &&
                memcmp(&key, &last_view, sizeof key)) {
                if (st_frame_cost_begin(e.frame, e.doc->map, p, paper, &rp))
                    set_message(&e, "cannot measure the iterations:", st_error_detail());
                last_view = key;
            }
            if (st_frame_cost_poll(e.frame, &e.cost)) {
                e.measured = true;
                e.redraw = true;
            }
        }
        bool replay_done = next_cmd >= script.n;
        /* Once a frame is on screen, what lives only on the GPU (the map's
         * texels, the pyramids) comes back between frames, a band of rows
         * at a time through a pixel buffer (asked for in one pass, taken in
         * a later one: no frame waits for the GPU), instead of all at once
         * when the CPU first needs it: the window keeps taking input
         * meanwhile. An edit, a pick or a save before the end brings the
         * rest at once. */
        if (!e.filled && e.shown && fi.complete && !e.painting)
            e.filled = st_doc_fill_some(e.doc, FILL_BUDGET);
        bool present = fi.drawn || e.redraw || (shot && replay_done && fi.complete);
        idle = !present && fi.complete && replay_done && !e.painting && e.filled &&
               !st_frame_cost_running(e.frame);
        if (present) {
            e.redraw = false;
            glBindFramebuffer(GL_FRAMEBUFFER, 0);
            glViewport(0, 0, fw, fh);
            glClearColor(0.1f, 0.1f, 0.12f, 1.0f);
            glClear(GL_COLOR_BUFFER_BIT);
            if (vw > 8 && vh > 8)
                st_frame_present(e.frame, PANEL_W, 0);
            draw_panel(&e, fw, fh);
            if (replay_done && fi.complete)
                full_frames_after_replay++;
            if (shot && full_frames_after_replay == 1) {
                if (write_screenshot(&e, shot) == ST_OK)
                    printf("strata edit: wrote %s\n", shot);
                else {
                    fprintf(stderr, "strata edit: %s\n", st_error_detail());
                    rc = 1;
                }
            }
            glfwSwapBuffers(e.win);
            e.previewed = true;
            e.shown |= fi.complete;
            if (e.dab_t > 0.0 && fi.drawn) {
                e.dab_latency_ms = (st_seconds() - e.dab_t) * 1e3;
                e.dab_t = 0.0;
            }
            fps_frames += fi.drawn; /* the frames rendered, not the panel's redraws */
        }
        double t = st_seconds();
        if (t - fps_t > 0.5) {
            e.fps = fps_frames / (t - fps_t);
            fps_t = t;
            fps_frames = 0;
        }
        if (e.autosave_every > 0.0 && t - e.last_autosave > e.autosave_every)
            autosave(&e);
        if (quit && full_frames_after_replay >= 1) {
            if (save_to && save_map(&e, save_to) != ST_OK) {
                /* nothing is lost: the changes go to the recovery file */
                rc = 1;
                if (e.dirty &&
                    write_recovery(&e, "nor could the changes go to the recovery file") == ST_OK)
                    fprintf(stderr, "strata edit: the changes are in the recovery file %s\n", rec);
            }
            break;
        }
        if (glfwWindowShouldClose(e.win)) {
            if (e.dirty && !quit_confirmed(&e)) {
                ask(&e, ASK_QUIT, NULL); /* shown now, not at the next input */
                glfwSetWindowShouldClose(e.win, GLFW_FALSE);
            } else {
                break;
            }
        }
    }
done:
    live_editor = NULL;
    loading_end(&ld);
    if ((!e.dirty || (e.doc && quit_confirmed(&e))) && rc == 0 && e.wrote_recovery)
        remove(rec); /* this session's own recovery file: nothing is lost on a clean exit */
    st_frame_destroy(&e.frame);
    st_ui_destroy(&e.ui);
    st_gpu_doc_destroy(&e.gdoc);
    st_doc_destroy(&e.doc);
    st_gpu_destroy(&e.gpu);
    if (e.win)
        glfwDestroyWindow(e.win);
    glfwTerminate();
    st_script_free(&script);
    st_presets_free(&e.presets);
    return rc == 0 ? 0 : (rc > 128 ? rc : 1);
}
