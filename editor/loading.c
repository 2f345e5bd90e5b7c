/* The editor's progress screen (editor.h). */
#include "editor.h"
#include "result.h"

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
    editor_loading *l = user;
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

void editor_loading_begin(editor_loading *l)
{
    st_progress_current(&l->prev, &l->prev_user);
    st_progress_hook(on_loading, l);
    l->on = l->opening = true;
    draw_loading(l->e, l->header, "", 0.0);
}

void editor_loading_end(editor_loading *l)
{
    if (l->on)
        st_progress_hook(l->prev, l->prev_user);
    l->on = false;
}

