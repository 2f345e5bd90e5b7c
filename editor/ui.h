/* ui.h: the editor's immediate-mode panel: rectangles and stb_easy_font text,
 * batched into one draw per frame. Rows remember their rectangles so a click
 * can be matched to the row under the mouse. Needs the editor's GL context.
 */
#ifndef ST_UI_H
#define ST_UI_H

#include <stdbool.h>
#include <stddef.h>

typedef struct st_ui st_ui;

int st_ui_create(st_ui **out);
void st_ui_destroy(st_ui **ui);

/* Starts a frame for a window of w x h pixels; the mouse is at (mx, my) and
 * `clicked` says whether the left button went down this frame. */
void st_ui_begin(st_ui *ui, int w, int h, float mx, float my, bool clicked, bool down);
/* Whether the rows drawn from now on take this frame's click (the panel's
 * rows under its message take none). */
void st_ui_take_clicks(st_ui *ui, bool clicked);
void st_ui_rect(st_ui *ui, float x, float y, float w, float h, const float rgba[4]);
void st_ui_text(st_ui *ui, float x, float y, const char *text, const float rgba[4]);
/* The width in pixels st_ui_text draws the first n characters of text in. */
float st_ui_text_width(const char *text, size_t n);
/* A text row that can be clicked; returns true when it was clicked this frame.
 * `on` draws it highlighted. */
bool st_ui_row(st_ui *ui, float x, float y, float w, const char *text, bool on);
/* A horizontal slider for *v in [lo, hi] (logarithmic when `log_scale`):
 * pressing on it and dragging sets the value from the mouse position.
 * Returns true while it is being dragged. */
bool st_ui_slider(st_ui *ui, float x, float y, float w, const char *label, float *v, float lo,
                  float hi, bool log_scale);

/* Draws what the frame collected. */
void st_ui_end(st_ui *ui);

#endif
