#include "args.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gpu/gpu.h"
#include "headless.h"
#include "io.h"
#include "result.h"

int st_arg_value(st_argv *a, const char *opt, const char **out)
{
    if (a->i >= a->argc)
        return st_fail(ST_ERR_ARG, "%s needs a value", opt);
    *out = a->argv[a->i++];
    return ST_OK;
}

int st_parse_int(const char *opt, const char *s, int lo, int hi, int *out)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (errno || end == s || *end || v < lo || v > hi)
        return st_fail(ST_ERR_ARG, "%s: '%s' is not an integer in %d..%d", opt, s, lo, hi);
    *out = (int)v;
    return ST_OK;
}

int st_parse_float(const char *opt, const char *s, float lo, float hi, float *out)
{
    char *end;
    errno = 0;
    float v = strtof(s, &end);
    if (errno || end == s || *end || !isfinite(v) || v < lo || v > hi)
        return st_fail(ST_ERR_ARG, "%s: '%s' is not a number in %g..%g", opt, s, lo, hi);
    *out = v;
    return ST_OK;
}

int st_parse_size(const char *opt, const char *s, int max, int *w, int *h)
{
    char *end;
    errno = 0;
    long a = strtol(s, &end, 10);
    if (errno || end == s || (*end != 'x' && *end != 'X'))
        goto bad;
    const char *p = end + 1;
    long b = strtol(p, &end, 10);
    if (errno || end == p || *end || a < 1 || b < 1 || a > max || b > max)
        goto bad;
    *w = (int)a;
    *h = (int)b;
    return ST_OK;
bad:
    return st_fail(ST_ERR_ARG, "%s: '%s' is not a size WxH with 1 <= W,H <= %d", opt, s, max);
}

int st_parse_vec3(const char *opt, const char *s, float v[3])
{
    const char *p = s;
    for (int i = 0; i < 3; i++) {
        char *end;
        errno = 0;
        v[i] = strtof(p, &end);
        if (errno || end == p || !isfinite(v[i]) || (i < 2 && *end != ',') || (i == 2 && *end))
            return st_fail(ST_ERR_ARG, "%s: '%s' is not three finite numbers X,Y,Z", opt, s);
        p = end + 1;
    }
    return ST_OK;
}

bool st_arg_shared(st_argv *a, const char *arg, const st_shared_args *s)
{
    if (s->depth_map && !strcmp(arg, "--depth-map")) {
        *s->depth_map = true;
        return true;
    }
    if (s->gpu && !strcmp(arg, "--gpu")) {
        *s->gpu = true;
        return true;
    }
    if (s->backend && !strcmp(arg, "--backend"))
        return st_arg_value(a, arg, s->backend) == ST_OK;
    if (s->path && arg[0] != '-' && !*s->path) {
        *s->path = arg;
        return true;
    }
    st_fail(ST_ERR_ARG, "unexpected argument '%s'", arg);
    return false;
}

int st_cmd_error(const char *cmd)
{
    const char *d = st_error_detail();
    fprintf(stderr, "strata %s: %s\n", cmd, d[0] ? d : "failed");
    return 1;
}

int st_cmd_load_map(const char *cmd, const char *path, bool depth_convention, st_map **out)
{
    st_load_opts opts = {.depth_convention = depth_convention};
    st_load_info info;
    int rc = st_map_load(path, &opts, out, &info);
    if (rc)
        return rc;
    if (info.canonicalized)
        fprintf(stderr, "strata %s: note: canonicalized %zu texel%s of '%s' on import\n", cmd,
                info.canonicalized, info.canonicalized == 1 ? "" : "s", path);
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
