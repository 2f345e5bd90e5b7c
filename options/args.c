#include "args.h"

#include <stdarg.h>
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

static int parse_size(const char *opt, const char *s, long lo, long hi, int out[2])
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
            return st_fail(ST_ERR_ARG, "%s: '%s' is not an integer in %ld..%ld", o->name, v,
                           (long)o->lo, (long)o->hi);
        *(int *)o->out = (int)l;
        return ST_OK;
    case ST_OPT_FLOAT:
        if (!st_parse_float_in(v, (float)o->lo, (float)o->hi, false, &f))
            return st_fail(ST_ERR_ARG, "%s: '%s' is not a number in %g..%g", o->name, v, o->lo,
                           o->hi);
        *(float *)o->out = f;
        return ST_OK;
    case ST_OPT_SIZE:
        return parse_size(o->name, v, (long)o->lo, (long)o->hi, o->out);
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
                rc = st_fail(ST_ERR_ARG, "%s: '%s' is not an integer in %ld..%ld", o->name,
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

int st_opts_parse(int argc, char **argv, const st_opt *opts, const char **positional)
{
    for (int i = 0; i < argc; i++) {
        const char *arg = argv[i];
        const st_opt *o = NULL;
        for (const st_opt *p = opts; p && p->name && !o; p++)
            if (!strcmp(arg, p->name))
                o = p;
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
