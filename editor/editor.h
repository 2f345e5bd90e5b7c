/* editor.h: the editor's state, shared by its rooms (not a public header):
 *   - session.c: the document, saving, the questions, recovery (no GLFW);
 *   - input.c: the window's input: mouse, keys, typed paths, drops;
 *   - panel.c: the panel at the window's left;
 *   - loading.c: the progress screen while a map opens or long work runs;
 *   - editor.c: the command, the window, and the main loop's steps.
 * Every room but the session runs on the GLFW window's thread. */
#ifndef ST_EDITOR_H
#define ST_EDITOR_H

#include <glad/gl.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include "args.h"
#include "gpu/gpu.h"
#include "glfw_context.h"
#include "progress.h"
#include "session.h"
#include "ui.h"

#define PANEL_W 250

typedef struct editor {
    GLFWwindow *win;
    st_gl_context ctx;
    st_gpu *gpu;
    st_ui *ui;
    st_session s;         /* the document, borrowing gpu */
    st_presets presets;
    st_render_params rp;
    int preset;           /* index into presets */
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
    int layer;            /* ST_LAYER_AUTO or 0..3 */
    bool painting, orbiting, panning;
    double last_x, last_y;
    bool clicked;
    bool rebuild_failing; /* reported once, until it works again */
    char title[4200];     /* the window's title, as set last */
    st_rebuild_info last_rebuild;
    double fps;
    int samples; /* the samples a pixel the view shown has (1: the exact one; 0: not full yet) */
    /* what the view costs, from its cost view a frame or more later
     * (st_frame_cost_begin), for this document */
    st_render_cost cost;
    bool measured;
    bool previewed;       /* a frame of this document is on screen */
    bool shown;           /* a complete frame of this document is on screen */
    bool filled;          /* nothing of it is left on the GPU alone to bring back */
    float cursor[4];
    bool typing;          /* the typed path is up: open, or save as (typing_save) */
    bool typing_save;
    bool typing_size;     /* the size of a map to create (the file asked for is not there) */
    bool stroke_waits;    /* the left button went down off the map: the stroke begins where
                           * the drag meets it */
    float overlay_top;    /* where the panel's message covers its rows (no clicks below), or 0 */
    char typed[1024];
    bool typed_given;     /* typed holds the name offered (save as), which the
                           * first character typed replaces and Backspace edits */
    st_frame *frame;      /* the view, redrawn where and as far as something changed */
    bool redraw;          /* input arrived or the panel changed: present and swap */
    bool opened;          /* past opening: progress drawn mid-work polls no input */
    double dab_t;         /* when the oldest dab not yet on screen was made (0: none) */
    double dab_latency_ms; /* from the last dab's input to the swap that showed it */
} editor;

/* One answer to the session's question: the panel's row and what it says
 * of its key, and the keys that give it. */
typedef struct editor_choice {
    const char *label, *key_name;
    st_answer answer;
    int key, alt; /* GLFW keys (Enter means either Enter key; 0: none) */
    bool ctrl;    /* with Ctrl */
} editor_choice;

/* input.c */
/* The question the session asks now: its text into `text` and its answers;
 * returns how many (0: none is asked). */
int editor_question(const editor *e, char *text, size_t n, const editor_choice **choices);
/* Routes the window's input to the editor. */
void editor_listen(editor *e);
/* The camera back to the default view of the map. */
void editor_frame_map(editor *e);
/* The pyramids the view needs (ST_DOC_* bits). */
unsigned editor_wanted_pyramids(const editor *e);
/* Brush preset i: its strength and height, and its radius, but at least
 * ST_BRUSH_MIN_PIXELS wide at the centre of the view. */
void editor_use_preset(editor *e, int i);
/* The radius of preset i as editor_use_preset sets it, on the map as it is. */
float editor_preset_radius(const editor *e, int i);
/* The largest radius the slider and `]` give: a quarter of the map, at
 * least 512 texels, at most ST_BRUSH_MAX_RADIUS. */
float editor_largest_radius(const editor *e);
#define ST_BRUSH_MIN_PIXELS 24.0f
/* The export button: everything `strata export` writes, beside the
 * document, and the relief shader for engines in NAME_engine/; the panel
 * and stdout say how many files, and where. */
void editor_export(editor *e);
/* The open and save buttons: the desktop's dialog, else the typed path. */
void editor_ask_for_file(editor *e, bool save);
/* The answer to the session's question, for the view's pyramids. */
void editor_answer(editor *e, st_answer a);

/* panel.c */
void editor_draw_panel(editor *e, int fw, int fh);

/* loading.c: while a map opens, the window shows the stage and how far it
 * has come: a progress hook, chained to the one the command line installed.
 * After that, work that goes on for over half a second (a save of a big
 * map) shows its stage and progress over the view the same way. */
typedef struct editor_loading {
    editor *e;
    char header[512]; /* "opening NAME" */
    st_progress_fn prev;
    void *prev_user;
    double last;
    bool on, opening, shown;
} editor_loading;

void editor_loading_begin(editor_loading *l);
void editor_loading_end(editor_loading *l);

#endif
