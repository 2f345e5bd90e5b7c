/* godot.c: the relief as a Godot 3 project (strata export --shader godot
 * DIR). The spatial shader is made from the renderer's own source, the one
 * `strata render` and the GLSL material compile: render.frag with ST_MESH
 * and ST_GODOT after search.glsl and normals.glsl, then godot.glsl's
 * vertex() and fragment(). Godot 3's shading language has no preprocessor,
 * no uniform arrays and no global variables (the sources have none), so
 * the text goes through a small preprocessor and three rewrites: the map's
 * uniforms become constants (its arrays, functions of the level), and
 * hexadecimal and unsigned literals become uint() casts. The textures go
 * out as raw little-endian float32, which the project's script loads with
 * Image.create_from_data: Godot 3's own EXR loader rounds float32 to half
 * floats, and rounded bounds would no longer bound the surface. */
#define _POSIX_C_SOURCE 200809L
#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "alloc.h"
#include "gpu/gpu_internal.h"
#include "gpu/shader.h"
#include "io.h"
#include "result.h"
#include "text.h"
#include "view.h"

const char *const st_godot_files[] = {"project.godot",
                                      "strata_relief.tscn",
                                      "strata_relief.gd",
                                      "strata_relief.shader",
                                      "strata_atlas.f32",
                                      "strata_leaf.f32",
                                      "README.md",
                                      ST_EXPORT_MANIFEST,
                                      NULL};

/* The size of the window, and of the image the scene's camera frames. */
enum { VIEW_W = 512, VIEW_H = 384 };
/* How wide the map is in the scene, in Godot's units (metres): the Relief
 * node's scale is this over the map's larger side, a texel a unit in its
 * own space. */
#define SCENE_SIZE 10.0f

static float scene_scale(const st_map *m)
{
    return SCENE_SIZE / (float)(m->w > m->h ? m->w : m->h);
}

/* ---- a preprocessor for the subset the shaders use ------------------- */

enum { MAX_MACROS = 64, MAX_DEPTH = 16 };

typedef struct macros {
    char name[MAX_MACROS][48];
    char value[MAX_MACROS][160];
    int n;
} macros;

static const char *macro_of(const macros *ms, const char *name, size_t len)
{
    for (int i = ms->n - 1; i >= 0; i--)
        if (strlen(ms->name[i]) == len && !strncmp(ms->name[i], name, len))
            return ms->value[i];
    return NULL;
}

static bool ident_start(char c) { return isalpha((unsigned char)c) || c == '_'; }
static bool ident_char(char c) { return isalnum((unsigned char)c) || c == '_'; }

/* `s` with its macros expanded (nested ones too), and its hexadecimal and
 * unsigned integer literals written as uint(N): Godot 3 reads neither. */
static void expand(st_text *out, const macros *ms, const char *s, size_t n, int depth)
{
    for (size_t i = 0; i < n;) {
        if (ident_start(s[i])) {
            size_t j = i;
            while (j < n && ident_char(s[j]))
                j++;
            const char *v = depth < 4 ? macro_of(ms, s + i, j - i) : NULL;
            if (v)
                expand(out, ms, v, strlen(v), depth + 1);
            else
                st_text_add(out, "%.*s", (int)(j - i), s + i);
            i = j;
        } else if (isdigit((unsigned char)s[i])) {
            size_t j = i;
            while (j < n &&
                   (ident_char(s[j]) || s[j] == '.' ||
                    ((s[j] == '-' || s[j] == '+') && (s[j - 1] == 'e' || s[j - 1] == 'E') &&
                     !(s[i] == '0' && (s[i + 1] == 'x' || s[i + 1] == 'X')))))
                j++;
            char lit[64];
            snprintf(lit, sizeof lit, "%.*s", (int)(j - i), s + i);
            size_t len = strlen(lit);
            bool hex = len > 2 && lit[0] == '0' && (lit[1] == 'x' || lit[1] == 'X');
            bool uns = len > 1 && (lit[len - 1] == 'u' || lit[len - 1] == 'U');
            if (hex || (uns && !strpbrk(lit, ".eE")))
                st_text_add(out, uns ? "uint(%lu)" : "%lu", strtoul(lit, NULL, hex ? 16 : 10));
            else
                st_text_add(out, "%s", lit);
            i = j;
        } else {
            st_text_add(out, "%c", s[i++]);
        }
    }
}

/* #if's expressions: integers, macros, defined, ! ( ) and the comparisons
 * and logic of C. */
typedef struct expr {
    const char *s;
    const macros *ms;
    bool bad;
} expr;

static void skip_space(expr *e)
{
    while (*e->s == ' ' || *e->s == '\t')
        e->s++;
}

static long expr_or(expr *e);

static long expr_primary(expr *e)
{
    skip_space(e);
    if (*e->s == '(') {
        e->s++;
        long v = expr_or(e);
        skip_space(e);
        if (*e->s != ')')
            e->bad = true;
        else
            e->s++;
        return v;
    }
    if (*e->s == '!') {
        e->s++;
        return !expr_primary(e);
    }
    if (isdigit((unsigned char)*e->s)) {
        char *end;
        long v = strtol(e->s, &end, 0);
        e->s = end;
        return v;
    }
    if (ident_start(*e->s)) {
        const char *a = e->s;
        while (ident_char(*e->s))
            e->s++;
        if (e->s - a == 7 && !strncmp(a, "defined", 7)) {
            skip_space(e);
            bool paren = *e->s == '(';
            e->s += paren;
            skip_space(e);
            const char *b = e->s;
            while (ident_char(*e->s))
                e->s++;
            bool def = macro_of(e->ms, b, (size_t)(e->s - b)) != NULL;
            skip_space(e);
            if (paren && *e->s++ != ')')
                e->bad = true;
            return def;
        }
        const char *v = macro_of(e->ms, a, (size_t)(e->s - a));
        if (!v)
            return 0;
        expr sub = {v, e->ms, false};
        long r = expr_or(&sub);
        e->bad |= sub.bad;
        return r;
    }
    e->bad = true;
    return 0;
}

static long expr_cmp(expr *e)
{
    long a = expr_primary(e);
    for (;;) {
        skip_space(e);
        const char *s = e->s;
        int op = !strncmp(s, "==", 2)   ? 1
                 : !strncmp(s, "!=", 2) ? 2
                 : !strncmp(s, "<=", 2) ? 3
                 : !strncmp(s, ">=", 2) ? 4
                 : *s == '<'            ? 5
                 : *s == '>'            ? 6
                                        : 0;
        if (!op)
            return a;
        e->s += op <= 4 ? 2 : 1;
        long b = expr_primary(e);
        a = op == 1   ? a == b
            : op == 2 ? a != b
            : op == 3 ? a <= b
            : op == 4 ? a >= b
            : op == 5 ? a < b
                      : a > b;
    }
}

static long expr_and(expr *e)
{
    long a = expr_cmp(e);
    for (skip_space(e); !strncmp(e->s, "&&", 2); skip_space(e)) {
        e->s += 2;
        long b = expr_cmp(e);
        a = a && b;
    }
    return a;
}

static long expr_or(expr *e)
{
    long a = expr_and(e);
    for (skip_space(e); !strncmp(e->s, "||", 2); skip_space(e)) {
        e->s += 2;
        long b = expr_and(e);
        a = a || b;
    }
    return a;
}

/* `src` without comments: a comment becomes a space, its newlines stay. */
static void strip_comments(st_text *out, const char *src)
{
    for (const char *s = src; *s;) {
        if (s[0] == '/' && s[1] == '/') {
            while (*s && *s != '\n')
                s++;
        } else if (s[0] == '/' && s[1] == '*') {
            s += 2;
            while (*s && !(s[0] == '*' && s[1] == '/'))
                st_text_add(out, "%s", *s++ == '\n' ? "\n" : "");
            s += *s ? 2 : 0;
            st_text_add(out, " ");
        } else {
            st_text_add(out, "%c", *s++);
        }
    }
}

/* Runs the directives of `src` (#define of constants, #if, #ifdef,
 * #ifndef, #elif, #else, #endif, #error; #version goes) and expands the
 * macros of the lines that stay. Errors: ST_ERR_FORMAT (a directive it does
 * not know, an #error, unbalanced #if), ST_ERR_NOMEM. */
static int preprocess(const char *src, st_text *out)
{
    st_text clean = {0};
    strip_comments(&clean, src);
    if (clean.failed) {
        free(clean.s);
        return st_fail(ST_ERR_NOMEM, "out of memory");
    }
    macros *ms = st_calloc(1, sizeof *ms);
    struct {
        bool active, taken;
    } stack[MAX_DEPTH];
    int depth = 0, rc = ST_OK;
    bool active = true;
    for (char *line = clean.s, *next; !rc && line && *line; line = next) {
        next = strchr(line, '\n');
        size_t n = next ? (size_t)(next - line) : strlen(line);
        next = next ? next + 1 : NULL;
        const char *s = line;
        while (s < line + n && isspace((unsigned char)*s))
            s++;
        if (s == line + n || *s != '#') {
            if (active && s < line + n) {
                expand(out, ms, line, n, 0);
                st_text_add(out, "\n");
            }
            continue;
        }
        char dir[16] = "", rest[256] = "";
        s++;
        int k = 0;
        while (ident_char(*s) && k < 15)
            dir[k++] = *s++;
        while (*s == ' ' || *s == '\t')
            s++;
        snprintf(rest, sizeof rest, "%.*s", (int)(line + n - s), s);
        if (!strcmp(dir, "if") || !strcmp(dir, "ifdef") || !strcmp(dir, "ifndef")) {
            if (depth == MAX_DEPTH) {
                rc = st_fail(ST_ERR_FORMAT, "shader: #if nested too deep");
                break;
            }
            bool v;
            if (dir[2] == '\0') {
                expr e = {rest, ms, false};
                v = expr_or(&e) != 0;
                if (e.bad)
                    rc = st_fail(ST_ERR_FORMAT, "shader: cannot read '#if %s'", rest);
            } else {
                size_t len = 0;
                while (ident_char(rest[len]))
                    len++;
                v = (macro_of(ms, rest, len) != NULL) == (dir[2] == 'd');
            }
            stack[depth].active = active;
            stack[depth].taken = v;
            depth++;
            active = active && v;
        } else if (!strcmp(dir, "elif") || !strcmp(dir, "else")) {
            if (!depth) {
                rc = st_fail(ST_ERR_FORMAT, "shader: #%s without #if", dir);
                break;
            }
            bool v = true;
            if (dir[1] == 'l' && dir[2] == 'i') {
                expr e = {rest, ms, false};
                v = expr_or(&e) != 0;
                if (e.bad)
                    rc = st_fail(ST_ERR_FORMAT, "shader: cannot read '#elif %s'", rest);
            }
            active = stack[depth - 1].active && !stack[depth - 1].taken && v;
            stack[depth - 1].taken |= v;
        } else if (!strcmp(dir, "endif")) {
            if (!depth) {
                rc = st_fail(ST_ERR_FORMAT, "shader: #endif without #if");
                break;
            }
            active = stack[--depth].active;
        } else if (!active) {
            continue;
        } else if (!strcmp(dir, "define")) {
            size_t len = 0;
            while (ident_char(rest[len]))
                len++;
            if (ms->n == MAX_MACROS || len == 0 || len >= sizeof ms->name[0] || rest[len] == '(') {
                rc = st_fail(ST_ERR_FORMAT, "shader: cannot take '#define %s'", rest);
                break;
            }
            snprintf(ms->name[ms->n], sizeof ms->name[0], "%.*s", (int)len, rest);
            const char *v = rest + len;
            while (*v == ' ' || *v == '\t')
                v++;
            snprintf(ms->value[ms->n], sizeof ms->value[0], "%s", v);
            ms->n++;
        } else if (!strcmp(dir, "error")) {
            rc = st_fail(ST_ERR_FORMAT, "shader: #error %s", rest);
        } else if (strcmp(dir, "version")) {
            rc = st_fail(ST_ERR_FORMAT, "shader: #%s is not one the Godot export can take", dir);
        }
    }
    if (!rc && depth)
        rc = st_fail(ST_ERR_FORMAT, "shader: #if without #endif");
    if (!rc && (out->failed || !ms))
        rc = st_fail(ST_ERR_NOMEM, "out of memory");
    free(ms);
    free(clean.s);
    return rc;
}

/* ---- Godot's shading language ---------------------------------------- */

/* A float as a GLSL literal that round-trips float32: digits and a point,
 * no exponent. */
static void float_literal(char *buf, size_t n, double v)
{
    snprintf(buf, n, "%.9g", v);
    if (strpbrk(buf, "eE"))
        snprintf(buf, n, "%.12f", v);
    else if (!strpbrk(buf, ".ni"))
        snprintf(buf + strlen(buf), n - strlen(buf), ".0");
}

/* The constant that map uniform `name` of type `type` becomes: its value in
 * st_engine_uniforms' list, written as `type`'s constructor; NULL where
 * the list has none, or the uniform stays one (the views and shadows, which
 * the material may switch). */
static bool baked_value(const char *list, const char *type, const char *name, char *out, size_t n)
{
    if (!strcmp(name, "u_view") || !strcmp(name, "u_shadows"))
        return false;
    for (const char *line = list; line && *line; line = strchr(line, '\n'), line += line != NULL) {
        char t[32], nm[64];
        int at = 0;
        if (line[0] == '#' || sscanf(line, "%31s %63s %n", t, nm, &at) != 2 || strcmp(nm, name))
            continue;
        const char *v = line + at;
        int count = !strcmp(t, "int") || !strcmp(t, "float") ? 1 : t[strlen(t) - 1] - '0';
        bool is_int = t[0] == 'i';
        if (strcmp(t, type) || count < 1 || count > 4)
            return false;
        size_t len = 0;
        if (count > 1)
            len += (size_t)snprintf(out, n, "%s(", type);
        for (int i = 0; i < count && len < n; i++) {
            char *end;
            double x = strtod(v, &end);
            v = end;
            char lit[40];
            if (is_int)
                snprintf(lit, sizeof lit, "%d", (int)x);
            else
                float_literal(lit, sizeof lit, x);
            len += (size_t)snprintf(out + len, n - len, "%s%s", i ? ", " : "", lit);
        }
        if (count > 1 && len < n)
            snprintf(out + len, n - len, ")");
        return true;
    }
    return false;
}

/* An ivec2 array of the list (u_off, u_lsize) as a function of its index:
 * Godot 3 has no uniform or global arrays. */
static void array_function(st_text *out, const char *list, const char *name)
{
    const char *line = strstr(list, name);
    while (line && (line[-1] != ' ' || line[strlen(name)] != ' '))
        line = strstr(line + 1, name);
    /* Godot 3 indexes arrays by constants only */
    st_text_add(out, "ivec2 %s_at(int k)\n{\n", name);
    const char *v = line ? line + strlen(name) : "";
    for (int k = 0; k < ST_LEVELS; k++) {
        char *end;
        long x = strtol(v, &end, 10);
        long y = strtol(end, &end, 10);
        v = end;
        if (k + 1 < ST_LEVELS)
            st_text_add(out, "    if (k == %d)\n        return ivec2(%ld, %ld);\n", k, x, y);
        else
            st_text_add(out, "    return ivec2(%ld, %ld);\n}\n", x, y);
    }
}

/* Line `line` (n characters, or several lines of a moved definition) with
 * the uses of arrays NAME[i] as NAME_at(i), and other indices that are not
 * constants as a component chosen by its index. */
static void godot_rewrite_line(st_text *out, const char *line, size_t n, char arrays[][32],
                               int narrays)
{
    for (size_t i = 0; i < n;) {
        if (!ident_start(line[i]) || (i > 0 && (ident_char(line[i - 1]) || line[i - 1] == '.'))) {
            st_text_add(out, "%c", line[i++]);
            continue;
        }
        size_t j = i;
        while (j < n && ident_char(line[j]))
            j++;
        if (j == n || line[j] != '[') {
            st_text_add(out, "%.*s", (int)(j - i), line + i);
            i = j;
            continue;
        }
        /* NAME[index]: the index up to its ']' */
        size_t k = j + 1;
        int level = 1;
        while (k < n && level) {
            level += line[k] == '[' ? 1 : line[k] == ']' ? -1 : 0;
            k += level != 0;
        }
        const char *index = line + j + 1;
        int ilen = (int)(k - j - 1);
        bool literal = ilen > 0 && strspn(index, "0123456789") == (size_t)ilen;
        bool array = false;
        for (int a = 0; a < narrays; a++)
            array |= strlen(arrays[a]) == j - i && !strncmp(line + i, arrays[a], j - i);
        if (array)
            st_text_add(out, "%.*s_at(%.*s)", (int)(j - i), line + i, ilen, index);
        else if (literal)
            st_text_add(out, "%.*s[%.*s]", (int)(j - i), line + i, ilen, index);
        else /* Godot 3 indexes a vector by constants only: a component by its index */
            st_text_add(out, "dot(%.*s, vec4(equal(ivec4(%.*s), ivec4(0, 1, 2, 3))))", (int)(j - i),
                        line + i, ilen, index);
        i = k + 1;
    }
}

/* Rewrites the preprocessed source for Godot: the uniform lines of the map
 * into constants, its arrays into functions and their uses NAME[i] into
 * NAME_at(i). */
static void godot_rewrite(st_text *out, const char *src, const char *list)
{
    char arrays[4][32];
    int narrays = 0;
    const char *moved = NULL, *moved_end = NULL; /* a definition moved up to its prototype */
    for (const char *line = src, *next; line && *line; line = next) {
        next = strchr(line, '\n');
        size_t n = next ? (size_t)(next - line) : strlen(line);
        next = next ? next + 1 : NULL;
        if (moved && line >= moved && line < moved_end)
            continue;
        /* a prototype (Godot 3 has none): the function's definition, found
         * further on, goes here instead */
        if (ident_start(line[0]) && n > 2 && !strncmp(line + n - 2, ");", 2) &&
            memchr(line, '(', n) && !memchr(line, '=', n) && strncmp(line, "uniform ", 8) &&
            strncmp(line, "const ", 6) && !moved) {
            char sig[256];
            snprintf(sig, sizeof sig, "\n%.*s", (int)(n - 1), line);
            const char *def = strstr(line + n, sig);
            const char *open = def ? strchr(def, '{') : NULL;
            if (open) {
                int level = 0;
                const char *e = open;
                for (; *e; e++) {
                    level += *e == '{' ? 1 : *e == '}' ? -1 : 0;
                    if (!level)
                        break;
                }
                moved = def + 1;
                moved_end = *e ? e + 1 : e;
                /* the definition is rewritten where it lands, as the rest is */
                godot_rewrite_line(out, moved, (size_t)(moved_end - moved), arrays, narrays);
                continue;
            }
        }
        char type[32], names[256];
        if (!strncmp(line, "uniform ", 8) && !memchr(line, '=', n) &&
            sscanf(line, "uniform %31s %255[^;]", type, names) == 2) {
            for (char *save = NULL, *nm = strtok_r(names, ", ", &save); nm;
                 nm = strtok_r(NULL, ", ", &save)) {
                char value[200];
                char *bracket = strchr(nm, '[');
                if (bracket && narrays < 4) {
                    *bracket = '\0';
                    snprintf(arrays[narrays++], sizeof arrays[0], "%s", nm);
                    array_function(out, list, nm);
                } else if (baked_value(list, type, nm, value, sizeof value)) {
                    st_text_add(out, "const %s %s = %s;\n", type, nm, value);
                } else {
                    st_text_add(out, "uniform %s %s;\n", type, nm);
                }
            }
            continue;
        }
        godot_rewrite_line(out, line, n, arrays, narrays);
        st_text_add(out, "\n");
    }
}

/* The relief's spatial shader for pyramid p of map m. */
static int godot_shader(st_gpu_pyramid *p, const st_map *m, bool smooth, st_text *out)
{
    char defines[400];
    st_gpu_search_defines(p, defines,
                          sizeof defines - sizeof ST_DEFINE_MESH - sizeof ST_DEFINE_GODOT);
    strcat(defines, ST_DEFINE_MESH);
    strcat(defines, ST_DEFINE_GODOT);
    char *src = NULL;
    st_text pre = {0}, list = {0};
    int rc = st_shader_source(ST_FRAG_ENGINE "+godot.glsl", defines, &src);
    if (!rc)
        rc = preprocess(src, &pre);
    if (!rc) {
        st_engine_uniforms(&list, p, m, smooth);
        st_text_add(out,
                    "// The strata relief as a Godot 3 spatial material (strata export --shader "
                    "godot): made from\n// strata's own renderer, the same source as strata "
                    "render's and the GLSL material's.\nshader_type spatial;\n"
                    "// back faces: the eye may be inside the box. No shadows received: Godot 3\n"
                    "// looks them up at the mesh's point (fragment() cannot move VERTEX to the\n"
                    "// hit), and a light() cannot see the hit either: under Godot's lights the\n"
                    "// relief receives no shadows (u_strata_shading draws strata's own). It\n"
                    "// casts them onto the rest of the scene.\n"
                    "render_mode cull_front, shadows_disabled;\n\n");
        godot_rewrite(out, pre.s, list.s ? list.s : "");
        if (list.failed || out->failed)
            rc = st_fail(ST_ERR_NOMEM, "out of memory");
    }
    free(src);
    free(pre.s);
    free(list.s);
    return rc;
}

/* ---- the project ----------------------------------------------------- */

/* A render target's attachment as raw little-endian float32, its channels
 * interleaved, rows from texel row 0. */
static int write_raw(st_gpu_target *t, const char *dir, const char *name, int *nch)
{
    *nch = t->format == ST_GPU_R32F ? 1 : t->format == ST_GPU_RG32F ? 2 : 4;
    size_t n = (size_t)t->w * (size_t)t->h * (size_t)*nch;
    float *px = st_malloc(n * sizeof *px);
    if (!px)
        return st_fail(ST_ERR_NOMEM, "out of memory for a %dx%d texture", t->w, t->h);
    int rc = st_gpu_target_read(t, 0, px);
    char path[4200];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    if (!rc)
        rc = st_bytes_write(path, px,
                            n * sizeof *px); /* the hosts strata runs on are little-endian */
    free(px);
    return rc;
}

/* Map space (x, y along the rows and columns, z up, from the box's corner)
 * in the scene's space (y up; the box centred on the origin, scaled by
 * scene_scale): x, z, y. */
static void godot_point(const st_map *m, const float p[3], float out[3])
{
    float s = scene_scale(m);
    out[0] = s * (p[0] - 0.5f * (float)m->w);
    out[1] = s * (p[2] - 0.5f * m->depth);
    out[2] = s * (p[1] - 0.5f * (float)m->h);
}

static void godot_vector(const float v[3], float out[3])
{
    out[0] = v[0];
    out[1] = v[2];
    out[2] = v[1];
}

static void say_vector(st_text *t, const char *name, const float v[3])
{
    st_text_add(t, "const %s = Vector3(%.9g, %.9g, %.9g)\n", name, v[0], v[1], v[2]);
}

/* The script: loads the textures into the material, and puts the camera
 * and the light where strata's default view has them. */
static void godot_script(st_text *t, const st_gpu_pyramid *p, const st_map *m, bool smooth,
                         int atlas_nch, int leaf_nch)
{
    st_render_params rp = st_render_default_for(m, VIEW_W, VIEW_H);
    float cam[3], right[3], up[3], fwd[3], back[3], g[3];
    st_camera_basis(m, &rp, cam, right, up, fwd);
    for (int i = 0; i < 3; i++)
        back[i] = -fwd[i];
    st_text_add(t,
                "# The strata relief (strata export --shader godot): loads the textures the "
                "relief's shader\n# reads, exactly as strata has them, and puts the camera and "
                "the light where strata's\n# default view has them (strata render's image of "
                "this map at %dx%d).\n# A tool script: the editor shows the relief "
                "too.\ntool\nextends Spatial\n\n",
                VIEW_W, VIEW_H);
    st_text_add(t, "# Each texture: its file (raw little-endian float32, channels interleaved, "
                   "texel row 0 first),\n# its width, height and channels.\nconst TEXTURES = {\n");
    st_text_add(t, "\t\"u_atlas\": [\"strata_atlas.f32\", %d, %d, %d],\n", p->atlas->w, p->atlas->h,
                atlas_nch);
    if (smooth)
        st_text_add(t, "\t\"u_leaf\": [\"strata_leaf.f32\", %d, %d, %d],\n", p->map->w, p->map->h,
                    leaf_nch);
    st_text_add(t, "}\n\n# strata's default view, in this scene's space\n");
    godot_point(m, cam, g);
    say_vector(t, "CAMERA_EYE", g);
    godot_vector(right, g);
    say_vector(t, "CAMERA_X", g);
    godot_vector(up, g);
    say_vector(t, "CAMERA_Y", g);
    godot_vector(back, g);
    say_vector(t, "CAMERA_Z", g);
    const float deg = 3.14159265f / 180.0f;
    float l[3] = {cosf(rp.light_el * deg) * cosf(rp.light_az * deg),
                  cosf(rp.light_el * deg) * sinf(rp.light_az * deg), sinf(rp.light_el * deg)};
    godot_vector(l, g);
    st_text_add(t, "# toward the light (the material's u_light is the same in map space)\n");
    say_vector(t, "LIGHT_TOWARD", g);
    st_text_add(t, "\nfunc fail(why):\n"
                   "\tpush_error(\"strata: \" + why)\n"
                   "\tif not Engine.editor_hint:\n"
                   "\t\tget_tree().quit(1)\n"
                   "\nfunc _ready():\n"
                   "\tvar material = $Relief.get_surface_material(0)\n"
                   "\tfor name in TEXTURES:\n"
                   "\t\tvar t = TEXTURES[name]\n"
                   "\t\tvar f = File.new()\n"
                   "\t\tif f.open(\"res://\" + t[0], File.READ) != OK:\n"
                   "\t\t\tfail(\"cannot open \" + t[0])\n"
                   "\t\t\treturn\n"
                   "\t\tvar data = f.get_buffer(f.get_len())\n"
                   "\t\tf.close()\n"
                   "\t\tvar formats = [0, Image.FORMAT_RF, Image.FORMAT_RGF, Image.FORMAT_RGBF, "
                   "Image.FORMAT_RGBAF]\n"
                   "\t\tif data.size() != t[1] * t[2] * t[3] * 4:\n"
                   "\t\t\tfail(t[0] + \" is not the size it should be\")\n"
                   "\t\t\treturn\n"
                   "\t\tvar image = Image.new()\n"
                   "\t\timage.create_from_data(t[1], t[2], false, formats[t[3]], data)\n"
                   "\t\tvar texture = ImageTexture.new()\n"
                   "\t\ttexture.create_from_image(image, 0) # no filter, no mipmaps, no repeat\n"
                   "\t\tmaterial.set_shader_param(name, texture)\n"

                   "\t$Camera.transform = Transform(Basis(CAMERA_X, CAMERA_Y, CAMERA_Z), "
                   "CAMERA_EYE)\n"
                   "\tvar z = LIGHT_TOWARD.normalized()\n"
                   "\tvar x = Vector3(0, 1, 0).cross(z).normalized()\n"
                   "\t$Sun.transform = Transform(Basis(x, z.cross(x), z), Vector3())\n");
}

static void godot_scene(st_text *t, const st_map *m)
{
    st_render_params rp = st_render_default_for(m, VIEW_W, VIEW_H);
    const float deg = 3.14159265f / 180.0f;
    float l[3] = {cosf(rp.light_el * deg) * cosf(rp.light_az * deg),
                  cosf(rp.light_el * deg) * sinf(rp.light_az * deg), sinf(rp.light_el * deg)};
    float sc = scene_scale(m);
    st_text_add(t,
                "[gd_scene load_steps=6 format=2]\n\n"
                "[ext_resource path=\"res://strata_relief.shader\" type=\"Shader\" id=1]\n"
                "[ext_resource path=\"res://strata_relief.gd\" type=\"Script\" id=2]\n\n"
                "[sub_resource type=\"ShaderMaterial\" id=1]\n"
                "shader = ExtResource( 1 )\n"
                "shader_param/u_strata_shading = false\n"
                "shader_param/u_view = 0\n"
                "shader_param/u_shadows = 1\n"
                "shader_param/u_floor = 1\n"
                "shader_param/u_light = Vector3( %.9g, %.9g, %.9g )\n\n",
                l[0], l[1], l[2]);
    st_text_add(t,
                "[sub_resource type=\"CubeMesh\" id=2]\n"
                "size = Vector3( %d, %.9g, %d )\n\n",
                m->w, m->depth, m->h);
    st_text_add(t, "[sub_resource type=\"Environment\" id=3]\n"
                   "background_mode = 1\n"
                   "background_color = Color( 0.62, 0.69, 0.78, 1 )\n"
                   "ambient_light_color = Color( 0.55, 0.6, 0.68, 1 )\n"
                   "ambient_light_energy = 0.6\n\n");
    st_text_add(t,
                "[node name=\"Strata\" type=\"Spatial\"]\n"
                "script = ExtResource( 2 )\n\n"
                "[node name=\"Relief\" type=\"MeshInstance\" parent=\".\"]\n"
                "transform = Transform( %.9g, 0, 0, 0, %.9g, 0, 0, 0, %.9g, 0, 0, 0 )\n"
                "mesh = SubResource( 2 )\n"
                "material/0 = SubResource( 1 )\n\n"
                "[node name=\"Camera\" type=\"Camera\" parent=\".\"]\n"
                "fov = %g\n"
                "near = %.9g\n"
                "far = %.9g\n\n"
                "[node name=\"Sun\" type=\"DirectionalLight\" parent=\".\"]\n"
                "shadow_enabled = true\n"
                "directional_shadow_max_distance = %.9g\n\n"
                "[node name=\"Environment\" type=\"WorldEnvironment\" parent=\".\"]\n"
                "environment = SubResource( 3 )\n",
                sc, sc, sc, 2.0 * ST_CAMERA_HALF_FOV_DEG, 0.01 * SCENE_SIZE, 10.0 * SCENE_SIZE,
                4.0 * SCENE_SIZE);
}

static void godot_readme(st_text *t, const st_map *m, bool smooth)
{
    st_text_add(
        t,
        "# The strata relief, as a Godot project\n\n"
        "Written by `strata export --shader godot` for a %dx%d map (%s surface). Run it with "
        "Godot 3.2\n(`godot3 --path .`), or open it in Godot's editor. Supported: Godot 3.2.3, "
        "the version this export\nwas run with (Debian 12's godot3 package, GLES3). Godot 4 is "
        "not supported.\n\n"
        "- `strata_relief.tscn`: the relief on a box (`Relief`, a CubeMesh as large as the "
        "map's volume, a texel\n  a unit in its own space, scaled to make the map 10 units "
        "wide), a camera at strata's default\n  view, a directional light and an "
        "environment.\n"
        "- `strata_relief.shader`: the relief's spatial shader, made from strata's own "
        "renderer (the exact\n  Max-Min search, the same source as `strata render`). It "
        "writes ALBEDO, NORMAL and DEPTH, so\n  Godot's lights, shadows and fog shade it and "
        "the rest of a scene meets it by the depth test;\n  rays that meet nothing are "
        "discarded. `u_strata_shading` on draws strata's own lighting instead\n  (the "
        "image of `strata render` of this map), `u_shadows` 0 drops the relief's own shadow "
        "ray, and\n  `u_floor` 0 discards the floor (h = 0 where no block is).\n"
        "- `strata_relief.gd`: loads `strata_atlas.f32`%s (raw little-endian float32) "
        "into\n  the material with no filtering, no mipmaps and no repeat, and places the "
        "camera and the light.\n  Godot 3's own EXR loader would round the float32 "
        "textures to half floats, and rounded bounds\n  no longer bound the surface.\n\n"
        "## Into your own project\n\n"
        "Copy the folder's files into the project (keep them together: the script loads the "
        "textures from\n`res://`; change the paths in `TEXTURES` if you move them). Instance "
        "`strata_relief.tscn`, or\nput `Relief` with its material into your scene and load "
        "the textures as `_ready()` does. Move,\nturn and scale `Relief` as any MeshInstance: "
        "the shader follows its transform. Keep its mesh\nthe CubeMesh of the map's size, or "
        "any mesh that encloses that box, centred on the origin. The\nmaterial culls front "
        "faces (it draws the faces away from the camera), so the camera may go\ninside the "
        "volume.\n",
        m->w, m->h, smooth ? "smooth" : "columns", smooth ? " and `strata_leaf.f32`" : "");
}

int st_godot_write(st_gpu_pyramid *p, const st_map *m, bool smooth, const char *dir)
{
    int atlas_nch = 0, leaf_nch = 0;
    int rc = write_raw(p->atlas, dir, "strata_atlas.f32", &atlas_nch);
    if (!rc && smooth)
        rc = write_raw(p->map, dir, "strata_leaf.f32", &leaf_nch);
    st_text texts[5] = {{0}};
    if (!rc)
        rc = godot_shader(p, m, smooth, &texts[0]);
    if (!rc) {
        godot_script(&texts[1], p, m, smooth, atlas_nch, leaf_nch);
        godot_scene(&texts[2], m);
        godot_readme(&texts[3], m, smooth);
        st_text_add(&texts[4],
                    "; Written by strata export --shader godot: the strata relief.\n"
                    "config_version=4\n\n[application]\nconfig/name=\"strata relief\"\n"
                    "run/main_scene=\"res://strata_relief.tscn\"\n\n[display]\n"
                    "window/size/width=%d\nwindow/size/height=%d\n\n[rendering]\n"
                    "quality/driver/driver_name=\"GLES3\"\n",
                    VIEW_W, VIEW_H);
    }
    const char *names[5] = {"strata_relief.shader", "strata_relief.gd", "strata_relief.tscn",
                            "README.md", "project.godot"};
    for (int i = 0; i < 5 && !rc; i++) {
        char path[4200];
        snprintf(path, sizeof path, "%s/%s", dir, names[i]);
        rc = texts[i].failed ? st_fail(ST_ERR_NOMEM, "out of memory")
                             : st_text_write(path, texts[i].s);
    }
    for (int i = 0; i < 5; i++)
        free(texts[i].s);
    return rc;
}
