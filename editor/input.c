/* The editor's input (editor.h): the mouse paints, orbits and pans, the
 * keys run the tools, a typed path opens or saves, a dropped file opens. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "args.h"
#include "dialog.h"
#include "editor.h"
#include "export.h"
#include "result.h"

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
    if (px < 0 || rp.width <= 0 || (asked ? st_session_texels(&e->s) : st_session_texels_unasked(&e->s)))
        return false;
    const st_map *m = st_doc_map(e->s.doc);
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

void editor_frame_map(editor *e)
{
    /* the whole map, centred in the view beside the panel */
    int fw = 0, fh = 0;
    if (e->win)
        glfwGetFramebufferSize(e->win, &fw, &fh);
    st_render_params def = fw - PANEL_W > 8 && fh > 8
                               ? st_render_default_for(st_doc_map(e->s.doc), fw - PANEL_W, fh)
                               : st_render_default(0, 0);
    e->rp.yaw = def.yaw;
    e->rp.pitch = def.pitch;
    e->rp.dist = def.dist;
    memcpy(e->rp.pan, def.pan, sizeof e->rp.pan);
}

/* The pyramids the view needs: the gap pyramid of the surface model shown,
 * and its paper pyramid while a paper method or the inversions view is on. */
unsigned editor_wanted_pyramids(const editor *e)
{
    st_surface s = e->rp.opts.surface;
    bool paper = st_method_reduce(e->rp.opts.method) == ST_REDUCE_PAPER ||
                 e->rp.view == ST_VIEW_INVERSIONS;
    return ST_DOC_PYR(s, ST_REDUCE_GAP) | (paper ? ST_DOC_PYR(s, ST_REDUCE_PAPER) : 0u);
}

/* The open and save buttons: the desktop's dialog, else the typed path. */
float editor_preset_radius(const editor *e, int i)
{
    float r = e->presets.b[i].radius;
    int fw, fh;
    glfwGetFramebufferSize(e->win, &fw, &fh);
    if (!e->s.doc || fw <= PANEL_W || fh <= 0)
        return r;
    st_render_params rp = e->rp;
    rp.width = fw - PANEL_W;
    rp.height = fh;
    /* a preset's radius on a big map can be a dot: the ring is made at
     * least ST_BRUSH_MIN_PIXELS across where the camera looks */
    float least = 0.5f * ST_BRUSH_MIN_PIXELS * st_view_texels_per_pixel(st_doc_map(e->s.doc), &rp);
    return fminf(editor_largest_radius(e), fmaxf(r, ceilf(least)));
}

float editor_largest_radius(const editor *e)
{
    const st_map *m = st_doc_map(e->s.doc);
    int side = m->w > m->h ? m->w : m->h;
    return fminf(ST_BRUSH_MAX_RADIUS, fmaxf(512.0f, 0.25f * (float)side));
}

void editor_use_preset(editor *e, int i)
{
    e->preset = i;
    e->radius = editor_preset_radius(e, i);
    e->strength = e->presets.b[i].strength;
    e->height = e->presets.b[i].height;
}

void editor_export(editor *e)
{
    char prefix[4096], dir[4200], said[4600];
    snprintf(prefix, sizeof prefix, "%s", e->s.save_path);
    char *dot = strrchr(prefix, '.');
    if (dot && !strchr(dot, '/'))
        *dot = '\0';
    snprintf(dir, sizeof dir, "%s_engine", prefix);
    int files = 0, rc = st_session_texels(&e->s);
    const st_map *m = st_doc_map(e->s.doc);
    if (!rc)
        rc = st_export_all(m, prefix, ST_NORMALS_GL, &files);
    if (!rc)
        rc = st_gpu_export_glsl(e->gpu, m, e->rp.opts.surface, dir);
    if (rc) {
        snprintf(said, sizeof said, "%d file%s written, then it failed: %s", files,
                 files == 1 ? "" : "s", st_error_detail());
        st_session_message(&e->s, "export failed:", said);
        fprintf(stderr, "strata edit: export failed: %s\n", said);
        return;
    }
    const char *slash = strrchr(prefix, '/');
    const char *name = slash ? slash + 1 : prefix;
    snprintf(said, sizeof said,
             "%d files beside the map (%.1000s.height.exr, .nx.exr, .ny.exr, "
             "%.1000s_layer*.png) and the %s shader for engines in %.1000s_engine/",
             files, name, name, st_surface_name(e->rp.opts.surface), name);
    st_session_message(&e->s, "exported", said);
    printf("strata edit: exported %s\n", said);
    fflush(stdout);
}

void editor_ask_for_file(editor *e, bool save)
{
    char path[4096];
    int r = st_dialog_file(save, e->s.save_path, path, sizeof path);
    if (r > 0 && save)
        st_session_save_as(&e->s, path);
    else if (r > 0)
        st_session_request_open(&e->s, path, editor_wanted_pyramids(e));
    else if (r == 0)
        st_session_message(&e->s, save ? "save" : "open", "cancelled");
    else {
        e->typing = true;
        e->typing_save = save;
        snprintf(e->typed, sizeof e->typed, "%.1000s", save ? e->s.save_path : "");
        e->typed_given = save;
    }
}

int editor_question(const editor *e, char *text, size_t n, const editor_choice **choices)
{
    static const editor_choice open[] = {
        {"save, then open", "Ctrl+S", ST_ANSWER_SAVE, GLFW_KEY_S, 0, true},
        {"open without saving", "Enter", ST_ANSWER_DISCARD, GLFW_KEY_ENTER, GLFW_KEY_O, false},
        {"cancel", "Esc", ST_ANSWER_CANCEL, GLFW_KEY_ESCAPE, 0, false}};
    static const editor_choice quit[] = {
        {"save, then quit", "Ctrl+S", ST_ANSWER_SAVE, GLFW_KEY_S, 0, true},
        {"quit without saving", "Q", ST_ANSWER_DISCARD, GLFW_KEY_Q, 0, false},
        {"cancel", "Esc", ST_ANSWER_CANCEL, GLFW_KEY_ESCAPE, 0, false}};
    static const editor_choice quit_recovered[] = {
        {"save, then quit", "Ctrl+S", ST_ANSWER_SAVE, GLFW_KEY_S, 0, true},
        {"quit, keep it for later", "Q", ST_ANSWER_KEEP, GLFW_KEY_Q, 0, false},
        {"quit, discard it", "D", ST_ANSWER_DISCARD, GLFW_KEY_D, 0, false},
        {"cancel", "Esc", ST_ANSWER_CANCEL, GLFW_KEY_ESCAPE, 0, false}};
    static const editor_choice recover[] = {
        {"open it", "Enter", ST_ANSWER_OPEN, GLFW_KEY_ENTER, GLFW_KEY_O, false},
        {"discard it", "D", ST_ANSWER_DISCARD, GLFW_KEY_D, 0, false},
        {"not now", "Esc", ST_ANSWER_CANCEL, GLFW_KEY_ESCAPE, 0, false}};
    const st_session *s = &e->s;
    text[0] = '\0';
    if (!st_session_asked(s, s->ask.kind))
        return 0;
    const char *slash = strrchr(s->ask.path, '/');
    const char *name = slash && slash[1] ? slash + 1 : s->ask.path;
    switch (s->ask.kind) {
    case ST_ASK_OPEN:
        snprintf(text, n, "unsaved changes: open %s without them?", name);
        *choices = open;
        return 3;
    case ST_ASK_QUIT:
        if (s->recovered) {
            snprintf(text, n, "recovered work, not saved yet: quit?");
            *choices = quit_recovered;
            return 4;
        }
        snprintf(text, n, "unsaved changes: quit without them?");
        *choices = quit;
        return 3;
    case ST_ASK_RECOVER:
        snprintf(text, n, "work from an earlier session is in a recovery file%s%s: open it?",
                 s->ask.about[0] ? " " : "", s->ask.about);
        *choices = recover;
        return 3;
    default:
        return 0;
    }
}

/* A key that answers the session's question: true when it did. */
static bool key_answers(editor *e, int key, bool ctrl, bool shift)
{
    char text[4200];
    const editor_choice *c;
    int n = editor_question(e, text, sizeof text, &c);
    bool enter = key == GLFW_KEY_ENTER || key == GLFW_KEY_KP_ENTER;
    for (int i = 0; i < n; i++) {
        bool hit = (c[i].key == GLFW_KEY_ENTER ? enter : key == c[i].key) ||
                   (c[i].alt && key == c[i].alt);
        if (hit && ctrl == c[i].ctrl && !shift) {
            editor_answer(e, c[i].answer);
            return true;
        }
    }
    return false;
}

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

/* A stroke begun at map point p over `surface`, as the left button paints. */
static void begin_stroke(editor *e, const float p[3], int surface)
{
    st_brush b = current_brush(e);
    int rc = st_doc_stroke_begin(e->s.doc, &b, e->layer == ST_LAYER_AUTO ? surface : e->layer);
    if (rc) {
        st_session_stroke_done(&e->s, rc, 0);
        return;
    }
    st_doc_stroke_point(e->s.doc, p[0], p[1]);
    e->painting = true;
    if (e->dab_t == 0.0)
        e->dab_t = st_seconds();
    e->s.dirty = true;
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
        if (action == GLFW_PRESS && e->last_x > PANEL_W && !e->typing_size) {
            float p[3];
            int surface;
            if (pick(e, e->last_x, e->last_y, true, p, &surface))
                begin_stroke(e, p, surface);
            else
                e->stroke_waits = true; /* pressed off the map: it paints where it enters */
        } else if (action == GLFW_RELEASE) {
            e->stroke_waits = false;
        }
        if (action == GLFW_RELEASE && e->painting) {
            size_t dropped = 0;
            int rc = st_doc_stroke_end(e->s.doc, &dropped);
            st_session_stroke_done(&e->s, rc, dropped);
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
        const st_map *m = st_doc_map(e->s.doc);
        float s = (float)(m->w > m->h ? m->w : m->h) * e->rp.dist * 0.002f;
        float yaw = e->rp.yaw * 3.14159265f / 180.0f;
        e->rp.pan[0] += (float)(-dx * sinf(yaw) - dy * cosf(yaw)) * s;
        e->rp.pan[1] += (float)(dx * cosf(yaw) - dy * sinf(yaw)) * s;
    }
    float p[3];
    int surface;
    /* while the texels are still coming back between frames, the cursor
     * shows no ring rather than wait for the rest of them (a click does) */
    bool coming = !e->filled && st_doc_texels_away(e->s.doc);
    if (x > PANEL_W && !coming && !e->typing_size &&
        pick(e, x, y, e->painting || e->stroke_waits, p, &surface)) {
        e->cursor[0] = p[0];
        e->cursor[1] = p[1];
        e->cursor[2] = p[2];
        e->cursor[3] = e->radius;
        if (e->stroke_waits) {
            e->stroke_waits = false;
            begin_stroke(e, p, surface);
        } else if (e->painting) {
            st_doc_stroke_point(e->s.doc, p[0], p[1]);
            if (e->dab_t == 0.0)
                e->dab_t = st_seconds();
        }
    } else {
        e->cursor[3] = 0.0f;
    }
}

/* The typed size of the map to create, WxH as --size takes it: the map is
 * made and saved, or the panel says what it takes. */
static void create_typed(editor *e)
{
    int size[2];
    if (st_opts_parse_size("size", e->typed, 1, ST_MAX_DIM, size)) {
        st_session_message(&e->s, "", st_error_detail());
        return;
    }
    if (st_session_create(&e->s, size[0], size[1], e->s.save_path, editor_wanted_pyramids(e)) !=
        ST_ERR_ARG)
        e->typing = e->typing_size = false;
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
        if (key == GLFW_KEY_ESCAPE && e->typing_size) {
            printf("strata edit: %s not made; quitting\n", e->s.save_path);
            fflush(stdout);
            glfwSetWindowShouldClose(w, GLFW_TRUE);
        } else if (key == GLFW_KEY_ESCAPE)
            e->typing = false;
        else if (key == GLFW_KEY_BACKSPACE && n)
            e->typed[n - 1] = '\0';
        else if ((key == GLFW_KEY_ENTER || key == GLFW_KEY_KP_ENTER) && e->typing_size)
            create_typed(e);
        else if ((key == GLFW_KEY_ENTER || key == GLFW_KEY_KP_ENTER) && n) {
            e->typing = false;
            if (e->typing_save)
                st_session_save_as(&e->s, e->typed);
            else
                st_session_request_open(&e->s, e->typed, editor_wanted_pyramids(e));
        }
        return;
    }
    if (key_answers(e, key, ctrl, shift))
        return;
    if (ctrl && key == GLFW_KEY_Q) {
        glfwSetWindowShouldClose(w, GLFW_TRUE); /* as closing the window: asks first when unsaved */
    } else if (ctrl && key == GLFW_KEY_O) {
        editor_ask_for_file(e, false);
    } else if (ctrl && shift && key == GLFW_KEY_S) {
        editor_ask_for_file(e, true);
    } else if (ctrl && key == GLFW_KEY_Z) {
        if (shift ? st_doc_redo(e->s.doc) : st_doc_undo(e->s.doc))
            st_session_note_changes(&e->s);
        else if (st_doc_step_error(e->s.doc))
            st_session_message(&e->s, "", st_error_detail());
    } else if (ctrl && key == GLFW_KEY_S) {
        st_session_save(&e->s, e->s.save_path);
    } else if (key == GLFW_KEY_LEFT_BRACKET) {
        e->radius = fmaxf(1.0f, e->radius / 1.15f);
    } else if (key == GLFW_KEY_RIGHT_BRACKET) {
        e->radius = fminf(editor_largest_radius(e), e->radius * 1.15f);
    } else if (key == GLFW_KEY_MINUS) {
        e->strength = fmaxf(0.0f, e->strength - 0.02f);
    } else if (key == GLFW_KEY_EQUAL) {
        e->strength = fminf(1.0f, e->strength + 0.02f);
    } else if (key == GLFW_KEY_F) {
        editor_frame_map(e);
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
    e->typing = e->typing_size = false;
    st_session_request_open(&e->s, paths[0], editor_wanted_pyramids(e));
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


void editor_answer(editor *e, st_answer a)
{
    st_session_answer(&e->s, a, editor_wanted_pyramids(e));
    e->redraw = true;
}

void editor_listen(editor *e)
{
    glfwSetWindowUserPointer(e->win, e);
    glfwSetScrollCallback(e->win, on_scroll);
    glfwSetMouseButtonCallback(e->win, on_button);
    glfwSetCursorPosCallback(e->win, on_cursor);
    glfwSetKeyCallback(e->win, on_key);
    glfwSetCharCallback(e->win, on_char);
    glfwSetDropCallback(e->win, on_drop);
    glfwSetWindowRefreshCallback(e->win, on_refresh);
}
