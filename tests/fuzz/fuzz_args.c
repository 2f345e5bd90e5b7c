/* Fuzz target: the option tables every command parses with, on
 * NUL-separated arguments: every option type, and the name parsers. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_util.h"

#include "args.h"
#include "pyramid.h"
#include "result.h"
#include "trace.h"

static int odd_only(const char *opt, const char *v, void *out)
{
    size_t n = strlen(v);
    if (n % 2 == 0)
        return st_fail(ST_ERR_ARG, "%s: '%s' has an even length", opt, v);
    *(size_t *)out = n;
    return ST_OK;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char *buf = fuzz_text(data, size);
    if (!buf)
        return 0;
    char *argv[64];
    int argc = 0;
    for (char *arg = buf; arg < buf + size && argc < 64; arg += strlen(arg) + 1)
        argv[argc++] = arg;
    bool flag = false;
    const char *str = NULL, *positional = NULL;
    int i = 0, wh[2] = {0, 0}, list[8], count = 0, choice = 0;
    float f = 0.0f, v[3] = {0, 0, 0};
    size_t odd = 0;
    const st_opt opts[] = {
        ST_OPT("--flag", ST_OPT_FLAG, &flag),
        ST_OPT("-o", ST_OPT_STR, &str),
        ST_OPT("--n", ST_OPT_INT, &i, .lo = -5, .hi = 100),
        ST_OPT("--x", ST_OPT_FLOAT, &f, .lo = 0.0, .hi = 1.0),
        ST_OPT("--size", ST_OPT_SIZE, wh, .lo = 1, .hi = 16384),
        ST_OPT("--dir", ST_OPT_VEC3, v),
        ST_OPT("--list", ST_OPT_INTS, list, .lo = 1, .hi = 4096, .max = 8, .count = &count),
        ST_OPT("--method", ST_OPT_CHOICE, &choice, .choices = st_method_names),
        ST_OPT("--odd", ST_OPT_FN, &odd, .fn = odd_only),
        {0}};
    if (st_opts_parse(argc, argv, opts, &positional) == ST_OK) {
        /* what the table promised */
        if (i < -5 || i > 100 || !(f >= 0.0f && f <= 1.0f) || count < 0 || count > 8 ||
            choice < 0 || choice >= ST_METHOD_COUNT || (wh[0] && (wh[0] < 1 || wh[0] > 16384 || wh[1] < 1 || wh[1] > 16384)))
            abort();
        for (int k = 0; k < count; k++)
            if (list[k] < 1 || list[k] > 4096)
                abort();
    }
    for (int k = 0; k < argc; k++) {
        st_method m;
        st_reduce r;
        st_method_parse(argv[k], &m);
        st_reduce_parse(argv[k], &r);
    }
    free(buf);
    return 0;
}
