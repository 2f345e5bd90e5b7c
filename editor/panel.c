/* The editor's panel (editor.h): the brushes, the layer, the surface
 * model, the method and the view, the buttons, the figures, and what the
 * session says or asks. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "editor.h"
#include "export.h"
#include "result.h"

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
            /* at a space, else after a path's slash (or a comma), so that
             * no word or file name is cut; a name longer than a line is cut
             * after a dash or underscore, else a dot */
            static const char *const after[] = {"/,", "-_", "."};
            size_t at = fit, cut = 0;
            while (at > fit / 3 && text[at] != ' ')
                at--;
            if (text[at] == ' ')
                cut = at;
            for (int k = 0; k < 3 && !cut; k++)
                for (at = fit; at > fit / 3 && !cut; at--)
                    if (strchr(after[k], text[at - 1]))
                        cut = at;
            n = cut ? cut : fit;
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

void editor_draw_panel(editor *e, int fw, int fh)
{
    static const float bg[4] = {0.12f, 0.13f, 0.15f, 0.97f}, dim[4] = {0.62f, 0.65f, 0.70f, 1.0f},
                       fg[4] = {0.92f, 0.93f, 0.95f, 1.0f}, warn[4] = {1.0f, 0.75f, 0.3f, 1.0f};
    double mx, my;
    glfwGetCursorPos(e->win, &mx, &my);
    int ww, wh;
    glfwGetWindowSize(e->win, &ww, &wh);
    float scale = (float)fw / (float)(ww > 0 ? ww : 1);
    /* while the size of a map to create is asked, the rows take no clicks,
     * nor do those the message covers (where the last frame drew it) */
    bool covered = e->overlay_top > 0.0f && (float)my * scale >= e->overlay_top;
    st_ui_begin(e->ui, fw, fh, (float)mx * scale, (float)my * scale,
                e->clicked && !e->typing_size && !covered,
                glfwGetMouseButton(e->win, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS);
    st_ui_rect(e->ui, 0, 0, PANEL_W, (float)fh, bg);
    /* rows that do not fit scroll: at most until the last is in the window */
    e->panel_scroll = fminf(e->panel_scroll, fmaxf(e->panel_h - (float)fh, 0.0f));
    float y = 12 - e->panel_scroll;
    char line[256];
    st_ui_text(e->ui, 10, y, "BRUSH", dim);
    y += 20;
    for (int i = 0; i < e->presets.n; i++, y += 18)
        if (st_ui_row(e->ui, 6, y, PANEL_W - 12, e->presets.b[i].name, i == e->preset))
            editor_use_preset(e, i);
    y += 6;
    /* in texels, and as a share of the map's width */
    const st_map *map = st_doc_map(e->s.doc);
    double share = 100.0 * e->radius / (map->w > map->h ? map->w : map->h);
    snprintf(line, sizeof line, "radius %.*f, %.*f%% of map  [ ]", e->radius < 10.0f ? 1 : 0,
             e->radius, share < 10.0 ? 1 : 0, share);
    st_ui_slider(e->ui, 6, y, PANEL_W - 12, line, &e->radius, 1.0f, editor_largest_radius(e), true);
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
            if ((int)e->rp.view == i && i == ST_VIEW_INVERSIONS) {
                const st_map *m = st_doc_map(e->s.doc);
                e->rp.inv_level = e->rp.inv_level + 1 >= st_pyramid_level_count(m->w, m->h)
                                      ? 1 : e->rp.inv_level + 1;
            }
            if ((int)e->rp.view == i && i == ST_VIEW_HEIGHT)
                e->rp.layer = (e->rp.layer + 1) % 4;
            e->rp.view = (st_view)i;
        }
    }
    y += 6;
    if (st_ui_row(e->ui, 6, y, 70, "save", false))
        editor_ask_for_file(e, true);
    if (st_ui_row(e->ui, 80, y, 80, "export", false))
        editor_export(e);
    if (st_ui_row(e->ui, 166, y, 76, "open", false))
        editor_ask_for_file(e, false);
    y += 28;
    const st_sculpt_stats *s = st_doc_stats(e->s.doc);
    if (e->samples > 1)
        snprintf(line, sizeof line, "%.1f fps, %d samples/pixel", e->fps, e->samples);
    else
        snprintf(line, sizeof line, "%.1f fps", e->fps);
    st_ui_text(e->ui, 10, y, line, fg);
    y += 16;
    snprintf(line, sizeof line, "rebuild: %zu tiles, %.2f ms", e->last_rebuild.tiles,
             st_gpu_doc_last_ms(e->s.gdoc));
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
    snprintf(line, sizeof line, "undo %d  redo %d", st_history_undo_count(st_doc_history(e->s.doc)),
             st_history_redo_count(st_doc_history(e->s.doc)));
    st_ui_text(e->ui, 10, y, line, fg);
    y += 22;
    /* what the user must read (a question, an error, the path typed) stays
     * in the window when the panel is taller than it: over the rows above */
    char question[4200];
    const editor_choice *choices = NULL;
    int nchoices = editor_question(e, question, sizeof question, &choices);
    /* a map asked for that is not there yet: what the size is for */
    char missing[4200] = "";
    if (e->typing_size)
        snprintf(missing, sizeof missing, "%.4000s is not there yet: a new, empty map of this "
                 "size?", e->s.save_path);
    float need = e->typing_size ? panel_text(NULL, 0, missing, warn) + 34.0f +
                                      (e->s.message[0] ? panel_text(NULL, 0, e->s.message, dim) : 0)
                 : e->typing ? 32.0f
                 : nchoices ? panel_text(NULL, 0, question, warn) + (float)nchoices * 18.0f + 4
                 : (e->s.save_error[0] ? panel_text(NULL, 0, e->s.save_error, warn) + 4 : 0) +
                       (e->s.message[0] ? panel_text(NULL, 0, e->s.message, dim) : 0);
    e->panel_h = y + e->panel_scroll + need + 4;
    e->overlay_top = 0.0f;
    if (y + need + 4 > (float)fh) {
        y = fmaxf((float)fh - need - 4, 0.0f);
        st_ui_rect(e->ui, 0, y - 6, PANEL_W, (float)fh - y + 6, bg);
        e->overlay_top = y - 6;
    }
    st_ui_take_clicks(e->ui, e->clicked && !e->typing_size); /* the message's own rows */
    if (e->panel_h > (float)fh) { /* where the rows are, of all of them */
        static const float bar[4] = {0.40f, 0.43f, 0.48f, 1.0f};
        float len = (float)fh * (float)fh / e->panel_h;
        st_ui_rect(e->ui, PANEL_W - 4, e->panel_scroll / e->panel_h * (float)fh, 3, len, bar);
    }
    if (e->typing) {
        if (missing[0])
            y = panel_text(e->ui, y, missing, warn) + 2;
        /* a path too long for the panel shows its end, where the typing is */
        const char *what = e->typing_size ? "size: " : e->typing_save ? "save as: " : "open: ",
                   *tail = e->typed;
        const float room = (float)(PANEL_W - 20) - st_ui_text_width(what, strlen(what));
        while (*tail && st_ui_text_width(tail, strlen(tail)) + st_ui_text_width("..._", 4) > room)
            tail++;
        snprintf(line, sizeof line, "%s%s%.200s_", what, tail != e->typed ? "..." : "", tail);
        st_ui_text(e->ui, 10, y, line, warn);
        st_ui_text(e->ui, 10, y + 16, e->typing_size   ? "Enter creates it, Esc quits"
                                      : !e->typing_save ? "Enter opens, Esc cancels"
                                      : e->typed_given  ? "typing replaces, Enter saves"
                                                        : "Enter saves, Esc cancels", dim);
        if (missing[0] && e->s.message[0]) /* why the size was refused */
            panel_text(e->ui, y + 34, e->s.message, dim);
    } else if (nchoices) {
        /* the answers, as buttons and keys (st_session_answer) */
        y = panel_text(e->ui, y, question, warn) + 2;
        const editor_choice *chosen = NULL;
        for (int i = 0; i < nchoices; i++, y += 18) {
            const editor_choice *c = &choices[i];
            if (st_ui_row(e->ui, 6, y, PANEL_W - 12, c->label, false))
                chosen = c;
            st_ui_text(e->ui, PANEL_W - 12 - st_ui_text_width(c->key_name, strlen(c->key_name)), y,
                       c->key_name, dim);
        }
        if (chosen)
            editor_answer(e, chosen->answer);
    } else {
        if (e->s.save_error[0])
            y = panel_text(e->ui, y, e->s.save_error, warn) + 4;
        if (e->s.message[0])
            panel_text(e->ui, y, e->s.message,
                       e->s.autosave_failing || e->rebuild_failing ? warn : dim);
    }
    st_ui_end(e->ui);
}

