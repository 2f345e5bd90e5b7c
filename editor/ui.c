#include "ui.h"

#include <glad/gl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gpu/shader.h"
#include "result.h"
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmissing-braces"
#pragma GCC diagnostic ignored "-Wunused-function"
#include "stb_easy_font.h"
#pragma GCC diagnostic pop

typedef struct vertex {
    float x, y;
    float rgba[4];
} vertex;

struct st_ui {
    unsigned prog, vao, vbo;
    int u_win; /* the location of the window size */
    vertex *v;
    int n, cap;
    int w, h;
    float mx, my;
    bool clicked, down;
    float active_y; /* the slider being dragged, by its row, or -1 */
};

int st_ui_create(st_ui **out)
{
    *out = NULL;
    st_ui *ui = calloc(1, sizeof *ui);
    if (!ui)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    int rc = st_shader_program("ui.vert", "ui.frag", NULL, &ui->prog);
    if (rc) {
        free(ui);
        return rc;
    }
    ui->u_win = glGetUniformLocation(ui->prog, "u_win");
    glGenVertexArrays(1, &ui->vao);
    glGenBuffers(1, &ui->vbo);
    glBindVertexArray(ui->vao);
    glBindBuffer(GL_ARRAY_BUFFER, ui->vbo);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, sizeof(vertex), (void *)0);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 4, GL_FLOAT, GL_FALSE, sizeof(vertex), (void *)(2 * sizeof(float)));
    glBindVertexArray(0);
    ui->active_y = -1.0f;
    *out = ui;
    return ST_OK;
}

void st_ui_destroy(st_ui **up)
{
    if (!up || !*up)
        return;
    st_ui *ui = *up;
    glDeleteProgram(ui->prog);
    glDeleteBuffers(1, &ui->vbo);
    glDeleteVertexArrays(1, &ui->vao);
    free(ui->v);
    free(ui);
    *up = NULL;
}

void st_ui_begin(st_ui *ui, int w, int h, float mx, float my, bool clicked, bool down)
{
    ui->down = down;
    if (!down)
        ui->active_y = -1.0f;
    ui->n = 0;
    ui->w = w;
    ui->h = h;
    ui->mx = mx;
    ui->my = my;
    ui->clicked = clicked;
}

void st_ui_take_clicks(st_ui *ui, bool clicked) { ui->clicked = clicked; }

static void quad(st_ui *ui, float x0, float y0, float x1, float y1, const float c[4])
{
    if (ui->n + 6 > ui->cap) {
        int cap = ui->cap ? ui->cap * 2 : 4096;
        vertex *v = realloc(ui->v, (size_t)cap * sizeof *v);
        if (!v)
            return;
        ui->v = v;
        ui->cap = cap;
    }
    const float p[6][2] = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y0}, {x1, y1}, {x0, y1}};
    for (int i = 0; i < 6; i++) {
        vertex *v = &ui->v[ui->n++];
        v->x = p[i][0];
        v->y = p[i][1];
        memcpy(v->rgba, c, sizeof v->rgba);
    }
}

void st_ui_rect(st_ui *ui, float x, float y, float w, float h, const float rgba[4])
{
    quad(ui, x, y, x + w, y + h, rgba);
}

void st_ui_text(st_ui *ui, float x, float y, const char *text, const float rgba[4])
{
    static char buf[64 * 1024];
    char copy[512];
    strncpy(copy, text, sizeof copy - 1);
    copy[sizeof copy - 1] = '\0';
    int quads = stb_easy_font_print(0, 0, copy, NULL, buf, sizeof buf);
    /* each quad: 4 vertices of x, y, z and 4 colour bytes; drawn at scale 1.5 */
    for (int q = 0; q < quads; q++) {
        const float *a = (const float *)(buf + (size_t)q * 64);
        const float *c = (const float *)(buf + (size_t)q * 64 + 32);
        quad(ui, x + a[0] * 1.5f, y + a[1] * 1.5f, x + c[0] * 1.5f, y + c[1] * 1.5f, rgba);
    }
}

float st_ui_text_width(const char *text, size_t n)
{
    char copy[512];
    snprintf(copy, sizeof copy, "%.*s", (int)(n < sizeof copy - 1 ? n : sizeof copy - 1), text);
    return (float)stb_easy_font_width(copy) * 1.5f; /* drawn at scale 1.5 */
}

bool st_ui_row(st_ui *ui, float x, float y, float w, const char *text, bool on)
{
    static const float hi[4] = {0.30f, 0.42f, 0.62f, 1.0f}, hover[4] = {0.22f, 0.25f, 0.30f, 1.0f},
                       fg[4] = {0.92f, 0.93f, 0.95f, 1.0f};
    bool over = ui->mx >= x && ui->mx < x + w && ui->my >= y - 3 && ui->my < y + 15;
    if (on || over)
        st_ui_rect(ui, x, y - 3, w, 18, on ? hi : hover);
    st_ui_text(ui, x + 6, y, text, fg);
    return over && ui->clicked;
}

bool st_ui_slider(st_ui *ui, float x, float y, float w, const char *label, float *v, float lo,
                  float hi, bool log_scale)
{
    static const float track[4] = {0.22f, 0.25f, 0.30f, 1.0f}, fill[4] = {0.30f, 0.42f, 0.62f, 1.0f},
                       fg[4] = {0.92f, 0.93f, 0.95f, 1.0f};
    bool over = ui->mx >= x && ui->mx < x + w && ui->my >= y - 3 && ui->my < y + 15;
    if (over && ui->clicked)
        ui->active_y = y;
    bool dragging = ui->down && ui->active_y == y;
    if (dragging) {
        float f = (ui->mx - x) / w;
        f = f < 0.0f ? 0.0f : (f > 1.0f ? 1.0f : f);
        *v = log_scale ? lo * powf(hi / lo, f) : lo + f * (hi - lo);
    }
    float f = log_scale ? logf(*v / lo) / logf(hi / lo) : (*v - lo) / (hi - lo);
    f = f < 0.0f ? 0.0f : (f > 1.0f ? 1.0f : f);
    st_ui_rect(ui, x, y - 3, w, 18, track);
    st_ui_rect(ui, x, y - 3, w * f, 18, fill);
    st_ui_text(ui, x + 6, y, label, fg);
    return dragging;
}

void st_ui_end(st_ui *ui)
{
    if (!ui->n)
        return;
    glUseProgram(ui->prog);
    glUniform2f(ui->u_win, (float)ui->w, (float)ui->h);
    glViewport(0, 0, ui->w, ui->h);
    glEnable(GL_BLEND);
    glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    glBindVertexArray(ui->vao);
    glBindBuffer(GL_ARRAY_BUFFER, ui->vbo);
    glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)((size_t)ui->n * sizeof(vertex)), ui->v,
                 GL_STREAM_DRAW);
    glDrawArrays(GL_TRIANGLES, 0, ui->n);
    glBindVertexArray(0);
    glDisable(GL_BLEND);
    glUseProgram(0);
}
