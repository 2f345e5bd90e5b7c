/* args.h: the small command-line helpers every subcommand shares.
 *
 * Parsers return ST_OK or ST_ERR_ARG with a detail that names the option and
 * says what was expected. Nothing here allocates.
 */
#ifndef ST_ARGS_H
#define ST_ARGS_H

#include <stdbool.h>

#include "map.h"

typedef struct st_argv {
    int argc;
    char **argv;
    int i; /* next argument */
} st_argv;

/* The value after option argv[i-1]; ST_ERR_ARG when missing. */
int st_arg_value(st_argv *a, const char *opt, const char **out);

/* "WxH" with 1 <= W, H <= max. */
int st_parse_size(const char *opt, const char *s, int max, int *w, int *h);
/* "X,Y,Z", all finite. */
int st_parse_vec3(const char *opt, const char *s, float v[3]);
/* An integer in [lo, hi]. */
int st_parse_int(const char *opt, const char *s, int lo, int hi, int *out);
/* A finite float in [lo, hi]. */
int st_parse_float(const char *opt, const char *s, float lo, float hi, float *out);

/* The arguments map commands share: the MAP itself, --depth-map, --gpu and
 * --backend NAME. A NULL field means the command does not take it. */
typedef struct st_shared_args {
    const char **path;
    bool *depth_map, *gpu;
    const char **backend;
} st_shared_args;

/* Takes `arg` when it is one of the shared arguments and returns true; else
 * sets the detail ("unexpected argument", or a missing value) and returns
 * false. Call it for whatever a command's own options did not take. */
bool st_arg_shared(st_argv *a, const char *arg, const st_shared_args *s);

/* Prints "strata CMD: DETAIL" as one line on stderr and returns 1. */
int st_cmd_error(const char *cmd);

/* Loads a map for a command, printing the import note when the import had to
 * canonicalize texels. */
int st_cmd_load_map(const char *cmd, const char *path, bool depth_convention, st_map **out);

struct st_gl_context;
struct st_gpu;

/* Opens a headless GL context (`backend`: osmesa, egl, or NULL for
 * $STRATA_GL / osmesa) and the GPU layer on it. On failure both are released
 * and the detail says why. */
int st_cmd_gpu_open(const char *backend, struct st_gl_context *ctx, struct st_gpu **gpu);
void st_cmd_gpu_close(struct st_gl_context *ctx, struct st_gpu **gpu);

#endif
