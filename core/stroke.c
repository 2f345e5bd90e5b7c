#define _POSIX_C_SOURCE 200809L
#include "stroke.h"

#include <ctype.h>
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "parse.h"
#include "alloc.h"
#include "result.h"

#ifndef STRATA_SOURCE_BRUSHES
#define STRATA_SOURCE_BRUSHES "brushes"
#endif

const char *st_presets_default_dir(void)
{
    const char *env = getenv("STRATA_BRUSHES");
    return env && *env ? env : STRATA_SOURCE_BRUSHES;
}

void st_presets_free(st_presets *p)
{
    if (!p)
        return;
    for (int i = 0; i < p->n; i++)
        st_brush_free(&p->b[i]);
    free(p->b);
    p->b = NULL;
    p->n = 0;
}

static int cmp_names(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

int st_presets_load_dir(const char *dir, st_presets *out, void (*warn)(const char *msg))
{
    out->n = 0;
    out->b = NULL;
    DIR *d = opendir(dir);
    if (!d)
        return st_fail(ST_ERR_NOFILE, "cannot read the brush folder '%s': %s", dir,
                       strerror(errno));
    char **names = NULL;
    int n = 0, cap = 0, rc = ST_OK;
    struct dirent *e;
    while ((e = readdir(d))) {
        size_t len = strlen(e->d_name);
        if (len < 7 || strcmp(e->d_name + len - 6, ".brush"))
            continue;
        if (n == cap) {
            cap = cap ? cap * 2 : 16;
            char **nn = st_realloc(names, (size_t)cap * sizeof *nn);
            if (!nn) {
                rc = st_fail(ST_ERR_NOMEM, "out of memory");
                break;
            }
            names = nn;
        }
        if (!(names[n] = st_strdup(e->d_name))) {
            rc = st_fail(ST_ERR_NOMEM, "out of memory");
            break;
        }
        n++;
    }
    closedir(d);
    if (!rc && n) {
        qsort(names, (size_t)n, sizeof *names, cmp_names);
        out->b = st_calloc((size_t)n, sizeof *out->b);
        if (!out->b)
            rc = st_fail(ST_ERR_NOMEM, "out of memory");
    }
    for (int i = 0; i < n && !rc; i++) {
        char path[4096];
        snprintf(path, sizeof path, "%s/%s", dir, names[i]);
        if (st_brush_load(path, &out->b[out->n]) == ST_OK)
            out->n++;
        else if (warn)
            warn(st_error_detail());
    }
    for (int i = 0; i < n; i++)
        free(names[i]);
    free(names);
    if (rc)
        st_presets_free(out);
    return rc;
}

const st_brush *st_presets_find(const st_presets *p, const char *name)
{
    for (int i = 0; i < p->n; i++)
        if (!strcmp(p->b[i].name, name))
            return &p->b[i];
    return NULL;
}

void st_script_free(st_script *s)
{
    if (!s)
        return;
    for (int i = 0; i < s->n; i++)
        free(s->cmds[i].pts);
    free(s->cmds);
    s->cmds = NULL;
    s->n = 0;
}

/* Splits off the next whitespace-separated word of *s. */
static char *word(char **s)
{
    char *p = *s;
    while (isspace((unsigned char)*p))
        p++;
    if (!*p)
        return NULL;
    char *w = p;
    while (*p && !isspace((unsigned char)*p))
        p++;
    if (*p)
        *p++ = '\0';
    *s = p;
    return w;
}

static int parse_stroke(char *rest, int line, const st_presets *presets, st_script_cmd *c)
{
    char *colon = strchr(rest, ':');
    if (!colon)
        return st_fail(ST_ERR_FORMAT, "line %d: a stroke needs ' : ' before its points", line);
    *colon = '\0';
    char *head = rest, *pts = colon + 1;
    char *name = word(&head);
    if (!name)
        return st_fail(ST_ERR_FORMAT, "line %d: a stroke needs a preset name", line);
    const st_brush *preset = st_presets_find(presets, name);
    if (!preset)
        return st_fail(ST_ERR_FORMAT, "line %d: no brush preset named '%s'", line, name);
    c->brush = *preset; /* the tip stays the preset's */
    c->layer = preset->layer == ST_LAYER_AUTO ? 0 : preset->layer;
    char *kv;
    while ((kv = word(&head))) {
        char *eq = strchr(kv, '=');
        if (!eq)
            return st_fail(ST_ERR_FORMAT, "line %d: expected key=value, got '%s'", line, kv);
        *eq = '\0';
        const char *k = kv, *v = eq + 1, *range = "";
        bool ok;
        if (!strcmp(k, "layer")) {
            range = "auto or 0..3";
            ok = !strcmp(v, "auto") || (v[0] >= '0' && v[0] <= '3' && !v[1]);
            c->layer = !strcmp(v, "auto") ? 0 : v[0] - '0';
        } else if (!strcmp(k, "radius")) {
            range = "texels, over 0 and at most " ST_BRUSH_MAX_RADIUS_TEXT;
            ok = st_parse_float_in(v, 0.0f, ST_BRUSH_MAX_RADIUS, true, &c->brush.radius);
        } else if (!strcmp(k, "strength")) {
            range = "0..1";
            ok = st_parse_float_in(v, 0.0f, 1.0f, false, &c->brush.strength);
        } else if (!strcmp(k, "height")) {
            range = "0..1";
            ok = st_parse_float_in(v, 0.0f, 1.0f, false, &c->brush.height);
        } else {
            return st_fail(ST_ERR_FORMAT,
                           "line %d: unknown key '%s' (expected layer, radius, strength, height)",
                           line, k);
        }
        if (!ok)
            return st_fail(ST_ERR_FORMAT, "line %d: bad value '%s' for %s (%s)", line, v, k, range);
    }
    int cap = 0;
    char *p;
    while ((p = word(&pts))) {
        char *comma = strchr(p, ',');
        float x, y;
        if (!comma)
            return st_fail(ST_ERR_FORMAT, "line %d: point '%s' is not x,y", line, p);
        *comma = '\0';
        if (!st_parse_float_in(p, -1e7f, 1e7f, false, &x) || !st_parse_float_in(comma + 1, -1e7f, 1e7f, false, &y))
            return st_fail(ST_ERR_FORMAT, "line %d: point '%s,%s' is not two numbers", line, p,
                           comma + 1);
        if (c->npts >= ST_STROKE_MAX_POINTS)
            return st_fail(ST_ERR_FORMAT, "line %d: more than %d points", line,
                           ST_STROKE_MAX_POINTS);
        if (c->npts == cap) {
            cap = cap ? cap * 2 : 16;
            float *np = st_realloc(c->pts, (size_t)cap * 2 * sizeof(float));
            if (!np)
                return st_fail(ST_ERR_NOMEM, "out of memory");
            c->pts = np;
        }
        c->pts[2 * c->npts] = x;
        c->pts[2 * c->npts + 1] = y;
        c->npts++;
    }
    if (!c->npts)
        return st_fail(ST_ERR_FORMAT, "line %d: a stroke needs at least one point", line);
    return ST_OK;
}

int st_script_parse(const char *text, const st_presets *presets, st_script *out)
{
    memset(out, 0, sizeof *out);
    int cap = 0, line = 0, rc = ST_OK;
    const char *p = text;
    while (*p && !rc) {
        line++;
        const char *nl = strchr(p, '\n');
        size_t len = nl ? (size_t)(nl - p) : strlen(p);
        char *buf = st_malloc(len + 1);
        if (!buf) {
            rc = st_fail(ST_ERR_NOMEM, "out of memory");
            break;
        }
        memcpy(buf, p, len);
        buf[len] = '\0';
        p = nl ? nl + 1 : p + len;
        char *s = buf;
        char *cmd = word(&s);
        if (!cmd || cmd[0] == '#') {
            free(buf);
            continue;
        }
        if (out->n == cap) {
            cap = cap ? cap * 2 : 32;
            st_script_cmd *nc = st_realloc(out->cmds, (size_t)cap * sizeof *nc);
            if (!nc) {
                free(buf);
                rc = st_fail(ST_ERR_NOMEM, "out of memory");
                break;
            }
            out->cmds = nc;
        }
        st_script_cmd *c = &out->cmds[out->n];
        memset(c, 0, sizeof *c);
        c->line = line;
        out->n++;
        if (!strcmp(cmd, "stroke")) {
            c->op = ST_OP_STROKE;
            rc = parse_stroke(s, line, presets, c);
            out->strokes++;
        } else if (!strcmp(cmd, "undo") || !strcmp(cmd, "redo")) {
            c->op = cmd[0] == 'u' ? ST_OP_UNDO : ST_OP_REDO;
            if (word(&s))
                rc = st_fail(ST_ERR_FORMAT, "line %d: '%s' takes no arguments", line, cmd);
        } else {
            rc = st_fail(ST_ERR_FORMAT, "line %d: unknown command '%s' (expected stroke, undo, "
                         "redo or #)", line, cmd);
        }
        free(buf);
    }
    if (rc)
        st_script_free(out);
    return rc;
}

int st_script_load(const char *path, const st_presets *presets, st_script *out)
{
    memset(out, 0, sizeof *out);
    FILE *f = fopen(path, "rb");
    if (!f)
        return st_fail(errno == ENOENT ? ST_ERR_NOFILE : ST_ERR_IO, "cannot read script '%s': %s",
                       path, strerror(errno));
    size_t cap = 1 << 16, n = 0;
    char *text = st_malloc(cap + 1);
    int rc = text ? ST_OK : st_fail(ST_ERR_NOMEM, "out of memory");
    while (!rc) {
        if (n == cap) {
            if (cap >= ST_SCRIPT_MAX_BYTES) {
                rc = st_fail(ST_ERR_LIMIT, "script '%s' is larger than %zu MiB", path,
                             ST_SCRIPT_MAX_BYTES >> 20);
                break;
            }
            cap *= 2;
            char *nt = st_realloc(text, cap + 1);
            if (!nt) {
                rc = st_fail(ST_ERR_NOMEM, "out of memory");
                break;
            }
            text = nt;
        }
        size_t got = fread(text + n, 1, cap - n, f);
        n += got;
        if (got == 0)
            break;
    }
    if (!rc && ferror(f))
        rc = st_fail(ST_ERR_IO, "cannot read script '%s': %s", path, strerror(errno));
    fclose(f);
    if (!rc && memchr(text, '\0', n))
        rc = st_fail(ST_ERR_FORMAT, "script '%s' is not a text file", path);
    if (!rc) {
        text[n] = '\0';
        rc = st_script_parse(text, presets, out);
        if (rc) {
            char why[400];
            snprintf(why, sizeof why, "%s", st_error_detail());
            rc = st_fail(rc, "%s: %s", path, why);
        }
    }
    free(text);
    return rc;
}

float st_brush_spacing_texels(const st_brush *b)
{
    float s = b->spacing * b->radius;
    return s < 0.5f ? 0.5f : s;
}

void st_stroke_path_begin(st_stroke_path *p, float spacing)
{
    *p = (st_stroke_path){.spacing = spacing};
}

void st_stroke_path_add(st_stroke_path *p, float x, float y,
                        void (*dab)(void *user, float x, float y), void *user)
{
    if (!p->started) {
        p->started = true;
        p->x = x;
        p->y = y;
        p->carry = 0.0f;
        dab(user, x, y);
        return;
    }
    float dx = x - p->x, dy = y - p->y, len = sqrtf(dx * dx + dy * dy);
    float at = p->spacing - p->carry; /* distance along this segment of the next dab */
    while (at <= len) {
        float f = at / len;
        dab(user, p->x + f * dx, p->y + f * dy);
        at += p->spacing;
    }
    p->carry = len - (at - p->spacing);
    p->x = x;
    p->y = y;
}
