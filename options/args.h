/* args.h: the command line of every strata program, parsed in one place.
 *
 * Each command declares its options once, as a table of st_opt (the
 * pattern of dav1d's long_opts[]), and st_opts_parse reads argv against
 * it: it finds each option, takes its value, checks its type and range, and
 * stores it. A bad or unknown argument is ST_ERR_ARG with a detail that
 * names the option and says what was expected.
 *
 * Also here: what every command shares (the error line, loading a map,
 * opening a headless GPU, the presets).
 */
#ifndef ST_ARGS_H
#define ST_ARGS_H

#include <stdbool.h>

#include "io.h"
#include "map.h"
#include "smooth.h"

typedef enum st_opt_type {
    ST_OPT_FLAG = 0, /* bool *: true when present */
    ST_OPT_STR,      /* const char **: the value */
    ST_OPT_INT,      /* int *: in [lo, hi] */
    ST_OPT_FLOAT,    /* float *: in [lo, hi] */
    ST_OPT_SIZE,     /* int[2]: "WxH", each in [lo, hi] */
    ST_OPT_VEC3,     /* float[3]: "X,Y,Z", all finite */
    ST_OPT_INTS,     /* int[max]: "A,B,C", each in [lo, hi]; *count gets how many */
    ST_OPT_CHOICE,   /* int *: the index of the value in `choices` */
    ST_OPT_FN        /* parsed by fn(option, value, out) */
} st_opt_type;

typedef struct st_opt {
    const char *name; /* "--size", "-o" */
    st_opt_type type;
    void *out;
    double lo, hi;                 /* INT, FLOAT, SIZE, INTS */
    const char *const *choices;    /* CHOICE: NULL-terminated */
    int max;                       /* INTS: capacity of out */
    int *count;                    /* INTS */
    int (*fn)(const char *opt, const char *value, void *out); /* FN: ST_OK or ST_ERR_ARG */
    bool *given;                   /* set true when the option appears (may be NULL) */
    const char *form;              /* VEC3: the value's form in messages ("X,Y,Z" if NULL) */
} st_opt;

/* One entry of a table: ST_OPT("--size", ST_OPT_INT, &size, .lo = 1, .hi = 64). */
#define ST_OPT(option, kind, where, ...) {.name = option, .type = kind, .out = where, __VA_ARGS__}

/* The options every command that reads a map takes (into a st_load_opts),
 * and those of every command that can run on the GPU. A RAW16 map's size is
 * --raw-size WxH everywhere, and --size WxH on the commands that have no
 * size of their own (ST_OPT_RAW_SIZE). */
#define ST_OPTS_LOAD(o)                                                                           \
    ST_OPT("--depth-map", ST_OPT_FLAG, &(o)->depth_convention),                                  \
        ST_OPT("--channel", ST_OPT_STR, &(o)->channel),                                          \
        ST_OPT("--normalize", ST_OPT_FLAG, &(o)->normalize),                                     \
        ST_OPT("--raw-size", ST_OPT_SIZE, (o)->raw_size, .lo = 1, .hi = ST_MAX_DIM)
#define ST_OPT_RAW_SIZE(o) ST_OPT("--size", ST_OPT_SIZE, (o)->raw_size, .lo = 1, .hi = ST_MAX_DIM)
/* --surface smooth|columns into an int holding a st_surface. */
#define ST_OPTS_SURFACE(surface) ST_OPT("--surface", ST_OPT_CHOICE, surface, .choices = st_surface_names)
#define ST_OPTS_GPU(gpu, backend)                                                                  \
    ST_OPT("--gpu", ST_OPT_FLAG, gpu), ST_OPT("--backend", ST_OPT_STR, backend)

/* Parses argv[0 .. argc) against `opts`, terminated by an entry whose name
 * is NULL. A bare argument (not starting with '-') goes to *positional
 * when it is not NULL and still unset; any other is an error. An option may
 * repeat: the last value holds. Errors: ST_ERR_ARG. */
int st_opts_parse(int argc, char **argv, const st_opt *opts, const char **positional);

/* Queues "strata CMD: KIND: ..." (a note or a warning) for the end of the
 * command: st_cli_main prints the queue when the command succeeds and drops
 * it when it fails, so that a failure says one line. */
void st_cmd_note(const char *cmd, const char *kind, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
void st_cmd_notes_flush(bool print);

/* Prints "strata CMD: DETAIL" as one line on stderr and returns 1. */
int st_cmd_error(const char *cmd);

/* Loads a map for a command, queueing the import's line (how it read the
 * file) as a note. `info` may be NULL. */
int st_cmd_load_map(const char *cmd, const char *path, const st_load_opts *opts, st_map **out,
                    st_load_info *info);

struct st_gl_context;
struct st_gpu;

/* Opens a headless GL context (`backend`: osmesa, egl, or NULL for
 * $STRATA_GL / osmesa) and the GPU layer on it. On failure both are released
 * and the detail says why. */
int st_cmd_gpu_open(const char *backend, struct st_gl_context *ctx, struct st_gpu **gpu);
void st_cmd_gpu_close(struct st_gl_context *ctx, struct st_gpu **gpu);

/* Whether two paths name one file: the same string, or one existing file
 * under two names. */
bool st_cmd_same_file(const char *a, const char *b);

/* Checks an output file before the work that makes it: its extension is
 * `ext` (`what` says what such a file is, for the error), it is none of
 * the NULL-terminated `inputs` (the same file under any name), and it can
 * be written. Errors: ST_ERR_ARG, those of st_afile_can_write. */
int st_cmd_check_output(const char *opt, const char *path, const char *ext, const char *what,
                        const char *const *inputs);

struct st_presets;
/* Loads the brush presets from `dir` (NULL: the default folder), warning on
 * stderr about each bad one. */
int st_cmd_load_presets(const char *cmd, const char *dir, struct st_presets *out);

#endif
