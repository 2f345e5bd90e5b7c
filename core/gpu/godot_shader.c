/* godot_shader.c: the relief's Godot 3 spatial shader (strata export
 * --shader godot), made from the renderer's own source, the one `strata
 * render` and the GLSL material compile: render.frag with ST_MESH and
 * ST_GODOT after search.glsl and normals.glsl, then godot.glsl's vertex()
 * and fragment(). Godot 3's shading language has no preprocessor, no
 * uniform or global arrays, no indexing by a variable, no prototypes and no
 * global variables (the sources have none), so the text goes through a
 * small preprocessor and a few rewrites: the map's uniforms become
 * constants (its arrays, functions of the level), a vector component picked
 * by a variable a dot with that index's one-hot vector, a prototype the
 * definition it names, and hexadecimal and unsigned literals uint() casts. */
#define _POSIX_C_SOURCE 200809L
#include <ctype.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "alloc.h"
#include "gpu/gpu_internal.h"
#include "gpu/shader.h"
#include "result.h"
#include "text.h"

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

/* `s` with its macros expanded (nested ones too), and its integer
 * literals in decimal: unsigned ones as uint(N), hexadecimal ones as the
 * int of their bits, octal ones by their value (Godot 3 reads none of
 * those). *bad turns true where a literal is too long to read. */
static void expand(st_text *out, const macros *ms, const char *s, size_t n, int depth, bool *bad)
{
    for (size_t i = 0; i < n;) {
        if (ident_start(s[i])) {
            size_t j = i;
            while (j < n && ident_char(s[j]))
                j++;
            const char *v = depth < 4 ? macro_of(ms, s + i, j - i) : NULL;
            if (v)
                expand(out, ms, v, strlen(v), depth + 1, bad);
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
            if (j - i >= sizeof lit) {
                *bad = true;
                return;
            }
            snprintf(lit, sizeof lit, "%.*s", (int)(j - i), s + i);
            size_t len = strlen(lit);
            bool hex = len > 2 && lit[0] == '0' && (lit[1] == 'x' || lit[1] == 'X');
            bool uns = len > 1 && (lit[len - 1] == 'u' || lit[len - 1] == 'U');
            bool integer = hex || !strpbrk(lit, ".eEfF");
            unsigned long v = integer ? strtoul(lit, NULL, 0) : 0; /* 0x, 0 (octal) or decimal */
            if (integer && uns)
                st_text_add(out, "uint(%lu)", v);
            else if (integer && hex) /* an int of those 32 bits */
                st_text_add(out, "(%d)", (int)(int32_t)(uint32_t)v);
            else if (integer && len > 1 && lit[0] == '0')
                st_text_add(out, "%lu", v);
            else
                st_text_add(out, "%s", lit);
            i = j;
        } else {
            st_text_add(out, "%c", s[i++]);
        }
    }
}

/* #if's expressions: integers, macros, defined, ! ( ) and the comparisons
 * and logic of C (no arithmetic: an expression with any is refused, as
 * anything left over is). */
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
    if (!ms) {
        free(clean.s);
        return st_fail(ST_ERR_NOMEM, "out of memory");
    }
    bool bad_literal = false;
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
                expand(out, ms, line, n, 0, &bad_literal);
                st_text_add(out, "\n");
            }
            if (bad_literal) {
                rc = st_fail(ST_ERR_FORMAT, "shader: a literal too long to read");
                break;
            }
            continue;
        }
        char dir[16] = "", rest[256] = "";
        s++;
        int k = 0;
        while (ident_char(*s) && k < 15)
            dir[k++] = *s++;
        bool long_name = ident_char(*s);
        while (*s == ' ' || *s == '\t')
            s++;
        if (line + n - s >= (long)sizeof rest || long_name) {
            rc = st_fail(ST_ERR_FORMAT, "shader: a directive too long to read");
            break;
        }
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
                skip_space(&e);
                if (e.bad || *e.s)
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
                skip_space(&e);
                if (e.bad || *e.s)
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
            if (strlen(v) >= sizeof ms->value[0]) {
                rc = st_fail(ST_ERR_FORMAT, "shader: '#define %.*s' is too long", (int)len, rest);
                break;
            }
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
    if (!rc && out->failed)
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
        else /* Godot 3 indexes a vector by constants only: a component by its
              * index (the sources index only finite vec4 values so) */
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
    /* definitions moved up to their prototypes, skipped where they were */
    const char *moved[8], *moved_end[8];
    int nmoved = 0;
    for (const char *line = src, *next; line && *line; line = next) {
        next = strchr(line, '\n');
        size_t n = next ? (size_t)(next - line) : strlen(line);
        next = next ? next + 1 : NULL;
        bool skip = false;
        for (int k = 0; k < nmoved; k++)
            skip |= line >= moved[k] && line < moved_end[k];
        if (skip)
            continue;
        /* a prototype (Godot 3 has none): the function's definition, found
         * further on, goes here instead */
        if (ident_start(line[0]) && n > 2 && !strncmp(line + n - 2, ");", 2) &&
            memchr(line, '(', n) && !memchr(line, '=', n) && strncmp(line, "uniform ", 8) &&
            strncmp(line, "const ", 6) && nmoved < 8 && n < 250) {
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
                moved[nmoved] = def + 1;
                moved_end[nmoved] = *e ? e + 1 : e;
                /* the definition is rewritten where it lands, as the rest is */
                godot_rewrite_line(out, moved[nmoved], (size_t)(moved_end[nmoved] - moved[nmoved]),
                                   arrays, narrays);
                st_text_add(out, "\n");
                nmoved++;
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

int st_godot_shader(st_gpu_pyramid *p, const st_map *m, bool smooth, st_text *out)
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
