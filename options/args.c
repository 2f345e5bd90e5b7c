#include "args.h"

#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "afile.h"
#include "gpu/gpu.h"
#include "headless.h"
#include "io.h"
#include "parse.h"
#include "result.h"
#include "stroke.h"

int st_opts_parse_size(const char *opt, const char *s, long lo, long hi, int out[2])
{
    const char *x = strpbrk(s, "xX");
    char a[32];
    long w, h;
    if (!x || (size_t)(x - s) >= sizeof a)
        goto bad;
    memcpy(a, s, (size_t)(x - s));
    a[x - s] = '\0';
    if (!st_parse_int_in(a, lo, hi, &w) || !st_parse_int_in(x + 1, lo, hi, &h))
        goto bad;
    out[0] = (int)w;
    out[1] = (int)h;
    return ST_OK;
bad:
    return st_fail(ST_ERR_ARG, "%s: '%s' is not a size WxH with %ld <= W,H <= %ld", opt, s, lo, hi);
}

/* Splits "A,B,C" into fields of at most 63 characters; returns how many, or
 * -1 when there are more than `max` or a field is too long. */
static int split(const char *s, char fields[][64], int max)
{
    int n = 0;
    for (const char *p = s;; n++) {
        const char *c = strchr(p, ',');
        size_t len = c ? (size_t)(c - p) : strlen(p);
        if (n == max || len >= 64)
            return -1;
        memcpy(fields[n], p, len);
        fields[n][len] = '\0';
        if (!c)
            return n + 1;
        p = c + 1;
    }
}

static int parse_value(const st_opt *o, const char *v)
{
    long l;
    float f;
    switch (o->type) {
    case ST_OPT_STR:
        *(const char **)o->out = v;
        return ST_OK;
    case ST_OPT_INT:
        if (!st_parse_int_in(v, (long)o->lo, (long)o->hi, &l))
            return st_fail(ST_ERR_ARG, "%s: '%s' must be an integer in %ld..%ld", o->name, v,
                           (long)o->lo, (long)o->hi);
        *(int *)o->out = (int)l;
        return ST_OK;
    case ST_OPT_FLOAT:
        if (!st_parse_float_in(v, (float)o->lo, (float)o->hi, false, &f))
            return st_fail(ST_ERR_ARG, "%s: '%s' is not a number in %g..%g", o->name, v, o->lo,
                           o->hi);
        *(float *)o->out = f;
        return ST_OK;
    case ST_OPT_SIZE: return st_opts_parse_size(o->name, v, (long)o->lo, (long)o->hi, o->out);
    case ST_OPT_VEC3: {
        char fields[3][64];
        float *out = o->out, tmp[3];
        const char *form = o->form ? o->form : "X,Y,Z";
        if (split(v, fields, 3) != 3)
            return st_fail(ST_ERR_ARG, "%s: '%s' is not three finite numbers %s", o->name, v, form);
        for (int i = 0; i < 3; i++)
            if (!st_parse_float_in(fields[i], -1e30f, 1e30f, false, &tmp[i]))
                return st_fail(ST_ERR_ARG, "%s: '%s' is not three finite numbers %s", o->name, v,
                               form);
        memcpy(out, tmp, sizeof tmp);
        return ST_OK;
    }
    case ST_OPT_INTS: {
        char(*fields)[64] = malloc((size_t)o->max * sizeof *fields);
        if (!fields)
            return st_fail(ST_ERR_NOMEM, "out of memory");
        int n = split(v, fields, o->max), rc = ST_OK;
        if (n < 0)
            rc = st_fail(ST_ERR_ARG, "%s: '%s' is not a list of at most %d integers", o->name, v,
                         o->max);
        for (int i = 0; i < n && !rc; i++) {
            if (st_parse_int_in(fields[i], (long)o->lo, (long)o->hi, &l))
                ((int *)o->out)[i] = (int)l;
            else
                rc = st_fail(ST_ERR_ARG, "%s: '%s' must be an integer in %ld..%ld", o->name,
                             fields[i], (long)o->lo, (long)o->hi);
        }
        free(fields);
        if (!rc)
            *o->count = n;
        return rc;
    }
    case ST_OPT_CHOICE: {
        char list[256] = "";
        for (int i = 0; o->choices[i]; i++) {
            if (!strcmp(v, o->choices[i])) {
                *(int *)o->out = i;
                return ST_OK;
            }
            snprintf(list + strlen(list), sizeof list - strlen(list), "%s%s",
                     i ? (o->choices[i + 1] ? ", " : " or ") : "", o->choices[i]);
        }
        return st_fail(ST_ERR_ARG, "%s: '%s' is not %s", o->name, v, list);
    }
    case ST_OPT_FN:
        return o->fn(o->name, v, o->out);
    default:
        return st_fail(ST_ERR_ARG, "%s: takes no value", o->name);
    }
}

static const st_opt *find_opt(const st_opt *opts, const char *arg)
{
    for (const st_opt *p = opts; p && p->name; p++)
        if (!strcmp(arg, p->name))
            return p;
    return NULL;
}

/* ---- help: what --help and the man page say, from the table ---- */

const char *const st_cmd_backend_names[] = {"osmesa", "egl", NULL};

/* A growing string; a failed allocation only cuts the help short. */
typedef struct sbuf {
    char *p;
    size_t n, cap;
} sbuf;

static void sb_printf(sbuf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void sb_printf(sbuf *b, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int k = vsnprintf(NULL, 0, fmt, ap);
    va_end(ap);
    if (k < 0)
        return;
    if (b->n + (size_t)k + 1 > b->cap) {
        size_t cap = (b->n + (size_t)k + 1) * 2;
        char *grown = realloc(b->p, cap);
        if (!grown)
            return;
        b->p = grown;
        b->cap = cap;
    }
    va_start(ap, fmt);
    vsnprintf(b->p + b->n, b->cap - b->n, fmt, ap);
    va_end(ap);
    b->n += (size_t)k;
}

static const char *sb_str(const sbuf *b) { return b->p ? b->p : ""; }

static void sb_free(sbuf *b)
{
    free(b->p);
    *b = (sbuf){0};
}

/* The groups of shared options, as the man page titles them. */
static const struct {
    const char *group, *title;
} group_titles[] = {{"map", "Map options"}, {"gpu", "GPU options"}};

static const char *group_title(const char *group)
{
    for (size_t i = 0; i < sizeof group_titles / sizeof group_titles[0]; i++)
        if (!strcmp(group, group_titles[i].group))
            return group_titles[i].title;
    return group;
}

enum { MAX_GROUPS = 8 };
static struct {
    const st_cmd_doc *doc;
    st_help_mode mode;
    bool shown;
    /* ST_HELP_MAN: each group's options described, the options seen (one
     * name a line) and the commands that take them */
    int ngroups;
    struct {
        const char *name;
        sbuf text, seen, commands;
    } groups[MAX_GROUPS];
} help;

void st_opts_help_for(const st_cmd_doc *doc, st_help_mode mode)
{
    help.doc = doc;
    help.mode = mode;
    help.shown = false;
}

bool st_opts_help_shown(void) { return help.shown; }

/* A number as a user types it: 16384 and 1000000, not 16384 and 1e+06;
 * 0.001; 1e+30. */
static void fmt_num(char *buf, size_t n, double v)
{
    if (v > -1e15 && v < 1e15 && v == (double)(long long)v)
        snprintf(buf, n, "%lld", (long long)v);
    else
        snprintf(buf, n, "%g", v);
}

/* The value's name: .arg, else one its type implies. */
static void opt_arg(const st_opt *o, sbuf *b)
{
    if (o->arg) {
        sb_printf(b, "%s", o->arg);
        return;
    }
    switch (o->type) {
    case ST_OPT_FLAG: return;
    case ST_OPT_INT: sb_printf(b, "N"); return;
    case ST_OPT_FLOAT: sb_printf(b, "X"); return;
    case ST_OPT_SIZE: sb_printf(b, "WxH"); return;
    case ST_OPT_VEC3: sb_printf(b, "%s", o->form ? o->form : "X,Y,Z"); return;
    case ST_OPT_INTS: sb_printf(b, "N[,N...]"); return;
    case ST_OPT_CHOICE:
        for (int i = 0; o->choices && o->choices[i]; i++)
            sb_printf(b, "%s%s", i ? "|" : "", o->choices[i]);
        return;
    default: sb_printf(b, "VALUE"); return;
    }
}

/* The default as *out holds it at parse time; false when there is none to
 * say (a flag, an unset string or size, a value outside the range, which
 * means "unset"). */
static bool opt_default(const st_opt *o, sbuf *b)
{
    if (o->dflt) {
        sb_printf(b, "%s", o->dflt);
        return o->dflt[0] != '\0';
    }
    if (!o->out)
        return false;
    char x[3][32];
    switch (o->type) {
    case ST_OPT_STR: {
        const char *v = *(const char *const *)o->out;
        if (v)
            sb_printf(b, "%s", v);
        return v != NULL;
    }
    case ST_OPT_INT: {
        int v = *(const int *)o->out;
        if (v < o->lo || v > o->hi)
            return false;
        sb_printf(b, "%d", v);
        return true;
    }
    case ST_OPT_FLOAT: {
        float v = *(const float *)o->out;
        if (!(v >= o->lo && v <= o->hi))
            return false;
        fmt_num(x[0], sizeof x[0], v);
        sb_printf(b, "%s", x[0]);
        return true;
    }
    case ST_OPT_SIZE: {
        const int *v = o->out;
        if (v[0] < o->lo || v[0] > o->hi || v[1] < o->lo || v[1] > o->hi)
            return false;
        sb_printf(b, "%dx%d", v[0], v[1]);
        return true;
    }
    case ST_OPT_VEC3: {
        const float *v = o->out;
        if (v[0] == 0.0f && v[1] == 0.0f && v[2] == 0.0f)
            return false; /* unset: the command's own default goes in .dflt */
        for (int i = 0; i < 3; i++)
            fmt_num(x[i], sizeof x[i], v[i]);
        sb_printf(b, "%s,%s,%s", x[0], x[1], x[2]);
        return true;
    }
    case ST_OPT_INTS: {
        const int *v = o->out;
        int n = o->count ? *o->count : 0;
        for (int i = 0; i < n && i < o->max; i++)
            sb_printf(b, "%s%d", i ? "," : "", v[i]);
        return n > 0;
    }
    case ST_OPT_CHOICE: {
        int v = *(const int *)o->out, n = 0;
        while (o->choices && o->choices[n])
            n++;
        if (v < 0 || v >= n)
            return false;
        sb_printf(b, "%s", o->choices[v]);
        return true;
    }
    default: return false;
    }
}

/* The option's help with its range and default after it. */
static void opt_text(const st_opt *o, sbuf *b)
{
    const char *sep = o->help && o->help[0] ? " " : "";
    char lo[32], hi[32];
    fmt_num(lo, sizeof lo, o->lo);
    fmt_num(hi, sizeof hi, o->hi);
    if (o->help)
        sb_printf(b, "%s", o->help);
    if (o->choices) {
        sb_printf(b, "%sOne of: ", sep);
        for (int i = 0; o->choices[i]; i++)
            sb_printf(b, "%s%s", i ? ", " : "", o->choices[i]);
        sb_printf(b, ".");
        sep = " ";
    } else if (o->type == ST_OPT_INT || o->type == ST_OPT_FLOAT) {
        sb_printf(b, "%sRange: %s..%s.", sep, lo, hi);
        sep = " ";
    } else if (o->type == ST_OPT_SIZE) {
        sb_printf(b, "%sW and H in %s..%s.", sep, lo, hi);
        sep = " ";
    } else if (o->type == ST_OPT_INTS) {
        sb_printf(b, "%sUp to %d values, each in %s..%s.", sep, o->max, lo, hi);
        sep = " ";
    }
    sbuf d = {0};
    if (opt_default(o, &d))
        sb_printf(b, "%sDefault: %s.", sep, sb_str(&d));
    sb_free(&d);
}

/* `text` filled to `width` columns, each line after `indent` spaces. */
static void wrap(const char *text, int indent, int width)
{
    const char *p = text;
    while (*p) {
        while (*p == ' ')
            p++;
        if (!*p)
            break;
        /* the longest run of words that fits (one word at least) */
        const char *end = p, *q = p;
        int avail = width - indent;
        while (*q) {
            const char *w = q;
            while (*w && *w != ' ')
                w++;
            if (end != p && w - p > avail)
                break;
            end = w;
            q = w;
            while (*q == ' ')
                q++;
            if (w - p > avail)
                break;
        }
        printf("%*s%.*s\n", indent, "", (int)(end - p), p);
        p = end;
    }
}

/* Appends `s` for troff: backslashes as \e, every hyphen as \- (options and
 * values are typed as they read), a leading dot or quote of a line guarded
 * by \&, and in a quoted macro argument (`quoted`) a double quote as \(dq. */
static void man_esc(sbuf *b, const char *s, bool quoted)
{
    bool line_start = true;
    for (const char *p = s; *p; p++) {
        if (line_start && (*p == '.' || *p == '\''))
            sb_printf(b, "\\&");
        line_start = *p == '\n';
        if (*p == '\\')
            sb_printf(b, "\\e");
        else if (*p == '-')
            sb_printf(b, "\\-");
        else if (*p == '"' && quoted)
            sb_printf(b, "\\(dq");
        else
            sb_printf(b, "%c", *p);
    }
}

void st_man_text(const char *text)
{
    sbuf b = {0};
    man_esc(&b, text, false);
    fputs(sb_str(&b), stdout);
    sb_free(&b);
}

/* The .TP entry of one option. */
static void man_opt(const st_opt *o, sbuf *b)
{
    sbuf arg = {0}, text = {0};
    opt_arg(o, &arg);
    sb_printf(b, ".TP\n");
    if (arg.n) {
        sb_printf(b, ".BI \"");
        man_esc(b, o->name, true);
        sb_printf(b, " \" \"");
        man_esc(b, sb_str(&arg), true);
        sb_printf(b, "\"\n");
    } else {
        sb_printf(b, ".B \"");
        man_esc(b, o->name, true);
        sb_printf(b, "\"\n");
    }
    opt_text(o, &text);
    man_esc(b, sb_str(&text), false);
    if (text.n)
        sb_printf(b, "\n");
    sb_free(&arg);
    sb_free(&text);
}

static bool has_line(const sbuf *b, const char *line)
{
    size_t n = strlen(line);
    for (const char *p = sb_str(b); (p = strstr(p, line)); p++)
        if ((p == b->p || p[-1] == '\n') && p[n] == '\n')
            return true;
    return false;
}

/* ST_HELP_MAN: a group option of the table, kept for st_opts_man_groups;
 * returns the group's index (-1: no room). */
static int man_keep(const st_opt *o)
{
    int g = 0;
    while (g < help.ngroups && strcmp(help.groups[g].name, o->group))
        g++;
    if (g == help.ngroups) {
        if (g == MAX_GROUPS)
            return -1;
        help.groups[help.ngroups++].name = o->group;
    }
    if (!has_line(&help.groups[g].seen, o->name)) {
        sb_printf(&help.groups[g].seen, "%s\n", o->name);
        man_opt(o, &help.groups[g].text);
    }
    if (help.doc && !has_line(&help.groups[g].commands, help.doc->name))
        sb_printf(&help.groups[g].commands, "%s\n", help.doc->name);
    return g;
}

static void print_man(const st_opt *opts)
{
    const st_cmd_doc *d = help.doc;
    sbuf b = {0};
    sb_printf(&b, ".SS \"strata ");
    man_esc(&b, d->name, true);
    sb_printf(&b, "\"\n.nf\n");
    man_esc(&b, d->synopsis, false);
    sb_printf(&b, "\n.fi\n.PP\n");
    man_esc(&b, d->about, false);
    sb_printf(&b, "\n");
    /* the command's own options, then those of each group, by name */
    bool grouped[MAX_GROUPS] = {false};
    for (const st_opt *o = opts; o && o->name; o++) {
        int g = o->group ? man_keep(o) : -1;
        if (g >= 0)
            grouped[g] = true;
        else
            man_opt(o, &b);
    }
    for (int g = 0; g < help.ngroups; g++) {
        if (!grouped[g])
            continue;
        sb_printf(&b, ".PP\nIt also takes these \\fI%s\\fR (see OPTIONS):\n",
                  group_title(help.groups[g].name));
        int n = 0, k = 0;
        for (const st_opt *o = opts; o->name; o++)
            n += o->group && !strcmp(o->group, help.groups[g].name);
        for (const st_opt *o = opts; o->name; o++) {
            if (!o->group || strcmp(o->group, help.groups[g].name))
                continue;
            sbuf arg = {0};
            opt_arg(o, &arg);
            sb_printf(&b, ".BR \"");
            man_esc(&b, o->name, true);
            if (arg.n) {
                sb_printf(&b, "\\ "); /* unbreakable */
                man_esc(&b, sb_str(&arg), true);
            }
            sb_printf(&b, "\" \"%s\"\n", k == n - 1 ? "." : k == n - 2 ? " and" : ",");
            sb_free(&arg);
            k++;
        }
    }
    fputs(sb_str(&b), stdout);
    sb_free(&b);
}

void st_opts_man_groups(void)
{
    for (int g = 0; g < help.ngroups; g++) {
        sbuf b = {0};
        sb_printf(&b, ".SS \"%s\"\nTaken by", group_title(help.groups[g].name));
        for (const char *c = sb_str(&help.groups[g].commands); *c;) {
            const char *e = strchr(c, '\n');
            sb_printf(&b, "%s strata ", c == help.groups[g].commands.p ? "" : ",");
            sbuf name = {0};
            sb_printf(&name, "%.*s", (int)(e - c), c);
            man_esc(&b, sb_str(&name), false);
            sb_free(&name);
            c = e + 1;
        }
        sb_printf(&b, ".");
        sb_printf(&b, "\n");
        fputs(sb_str(&b), stdout);
        fputs(sb_str(&help.groups[g].text), stdout);
        sb_free(&b);
        sb_free(&help.groups[g].text);
        sb_free(&help.groups[g].seen);
        sb_free(&help.groups[g].commands);
    }
    help.ngroups = 0;
}

static void print_help(const st_opt *opts)
{
    const st_cmd_doc *d = help.doc;
    /* the synopsis, its continuation lines under its first */
    for (const char *p = d->synopsis; *p;) {
        const char *e = strchr(p, '\n');
        int n = e ? (int)(e - p) : (int)strlen(p);
        printf("%s%.*s\n", p == d->synopsis ? "usage: " : "       ", n, p);
        p += n + (e != NULL);
    }
    printf("\n");
    wrap(d->about, 0, 79);
    printf("\noptions:\n");
    for (const st_opt *o = opts; o && o->name; o++) {
        sbuf arg = {0}, text = {0};
        opt_arg(o, &arg);
        printf("  %s%s%s\n", o->name, arg.n ? " " : "", sb_str(&arg));
        opt_text(o, &text);
        wrap(sb_str(&text), 6, 79);
        sb_free(&arg);
        sb_free(&text);
    }
    printf("  -h, --help\n      Prints this help.\n");
}

/* Whether argv asks for help: -h or --help where an option is expected
 * (not as an option's value), and not an option of the table. */
static bool wants_help(int argc, char **argv, const st_opt *opts)
{
    for (int i = 0; i < argc; i++) {
        const st_opt *o = find_opt(opts, argv[i]);
        if (o)
            i += o->type != ST_OPT_FLAG;
        else if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h"))
            return true;
    }
    return false;
}

int st_opts_parse(int argc, char **argv, const st_opt *opts, const char **positional)
{
    if (help.doc && wants_help(argc, argv, opts)) {
        if (help.mode == ST_HELP_MAN)
            print_man(opts);
        else
            print_help(opts);
        fflush(stdout);
        help.shown = true;
        return st_fail(ST_ERR_ARG, "--help: printed the help");
    }
    /* the value each option took, by its index in the table: one that
     * takes a value takes one, so a second is refused, not dropped */
    enum { MOST = 128 };
    const char *took[MOST] = {NULL};
    for (int i = 0; i < argc; i++) {
        const char *arg = argv[i];
        const st_opt *o = find_opt(opts, arg);
        if (!o) {
            if (arg[0] != '-' && positional && !*positional) {
                *positional = arg;
                continue;
            }
            return st_fail(ST_ERR_ARG, "unexpected argument '%s'", arg);
        }
        if (o->given)
            *o->given = true;
        if (o->type == ST_OPT_FLAG) {
            *(bool *)o->out = true;
            continue;
        }
        if (i + 1 >= argc)
            return st_fail(ST_ERR_ARG, "%s needs a value", arg);
        ptrdiff_t k = o - opts;
        if (k < MOST && took[k])
            return st_fail(ST_ERR_ARG, "%s given twice ('%s', then '%s'): it takes one value", arg,
                           took[k], argv[i + 1]);
        if (k < MOST)
            took[k] = argv[i + 1];
        int rc = parse_value(o, argv[++i]);
        if (rc)
            return rc;
    }
    return ST_OK;
}

/* Notes and warnings wait for the command's end: printed when it succeeds,
 * dropped when it fails, so that a failure is one line. */
static char *notes;
static size_t notes_len;

void st_cmd_note(const char *cmd, const char *kind, const char *fmt, ...)
{
    char line[1200];
    int k = snprintf(line, sizeof line, "strata %s: %s: ", cmd, kind);
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(line + k, sizeof line - (size_t)k, fmt, ap);
    va_end(ap);
    size_t n = strlen(line);
    char *grown = realloc(notes, notes_len + n + 2);
    if (!grown) {
        fprintf(stderr, "%s\n", line); /* no room to wait: say it now */
        return;
    }
    notes = grown;
    memcpy(notes + notes_len, line, n);
    notes[notes_len + n] = '\n';
    notes_len += n + 1;
    notes[notes_len] = '\0';
}

void st_cmd_notes_flush(bool print)
{
    if (print && notes_len)
        fputs(notes, stderr);
    free(notes);
    notes = NULL;
    notes_len = 0;
}

int st_cmd_error(const char *cmd)
{
    if (help.shown) /* st_opts_parse printed the help: that was the command */
        return 0;
    const char *d = st_error_detail();
    fprintf(stderr, "strata %s: %s\n", cmd, d[0] ? d : "failed");
    return 1;
}

int st_cmd_load_map(const char *cmd, const char *path, const st_load_opts *opts, st_map **out,
                    st_load_info *info)
{
    st_load_info mine;
    if (!info)
        info = &mine;
    int rc = st_map_load(path, opts, out, info);
    if (rc)
        return rc;
    if (info->how[0])
        st_cmd_note(cmd, "note", "%s", info->how);
    if (opts && opts->raw_size[0] && strcmp(info->format, "raw16"))
        st_cmd_note(cmd, "warning", "a RAW16 size (--raw-size, or --size) does not apply to "
                    "'%s', which holds its own", path);
    return ST_OK;
}

int st_cmd_gpu_open(const char *backend, st_gl_context *ctx, st_gpu **gpu)
{
    *gpu = NULL;
    int rc = st_headless_create(backend, ctx);
    if (rc)
        return rc;
    rc = st_gpu_create(ctx, gpu);
    if (rc)
        st_gl_context_destroy(ctx);
    return rc;
}

void st_cmd_gpu_close(st_gl_context *ctx, st_gpu **gpu)
{
    st_gpu_destroy(gpu);
    st_gl_context_destroy(ctx);
}

static const char *warn_cmd = "sculpt";

static void warn_preset(const char *msg)
{
    st_cmd_note(warn_cmd, "warning", "skipped a preset: %s", msg);
}

bool st_cmd_same_file(const char *a, const char *b)
{
    struct stat sa, sb;
    if (!strcmp(a, b))
        return true;
    return stat(a, &sa) == 0 && stat(b, &sb) == 0 && sa.st_dev == sb.st_dev &&
           sa.st_ino == sb.st_ino;
}

int st_cmd_check_output(const char *opt, const char *path, const char *ext, const char *what,
                        const char *const *inputs)
{
    char eb[8];
    if (strcmp(st_path_ext(path, eb), ext))
        return st_fail(ST_ERR_ARG, "%s '%s': %s is an .%s file", opt, path, what, ext);
    for (int i = 0; inputs && inputs[i]; i++)
        if (st_cmd_same_file(path, inputs[i]))
            return st_fail(ST_ERR_ARG, "%s '%s' is the input '%s': it would be written over", opt,
                           path, inputs[i]);
    return st_afile_can_write(path);
}

int st_cmd_load_presets(const char *cmd, const char *dir, st_presets *out)
{
    warn_cmd = cmd;
    return st_presets_load_dir(dir ? dir : st_presets_default_dir(), out, warn_preset);
}
