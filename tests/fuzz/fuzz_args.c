/* Fuzz target: the command-line value parsers every command uses (sizes,
 * vectors, numbers, methods, reductions), on NUL-separated arguments. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_util.h"

#include "args.h"
#include "pyramid.h"
#include "trace.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char *buf = fuzz_text(data, size);
    if (!buf)
        return 0;
    for (char *arg = buf; arg < buf + size; arg += strlen(arg) + 1) {
        int w, h, i;
        float v[3], f;
        st_method m;
        st_reduce r;
        st_parse_size("--size", arg, 16384, &w, &h);
        st_parse_vec3("--dir", arg, v);
        st_parse_int("--n", arg, -5, 100, &i);
        st_parse_float("--x", arg, 0.0f, 1.0f, &f);
        st_method_parse(arg, &m);
        st_reduce_parse(arg, &r);
        char *argv[3] = {"--size", arg, NULL};
        st_argv a = {2, argv, 1};
        const char *val;
        st_arg_value(&a, "--size", &val);
    }
    free(buf);
    return 0;
}
