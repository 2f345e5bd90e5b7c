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
    const char *const *choices;    /* CHOICE: NULL-terminated; STR: the values help lists
                                    * (the command checks them) */
    int max;                       /* INTS: capacity of out */
    int *count;                    /* INTS */
    int (*fn)(const char *opt, const char *value, void *out); /* FN: ST_OK or ST_ERR_ARG */
    bool *given;                   /* set true when the option appears (may be NULL) */
    const char *form;              /* VEC3: the value's form in messages ("X,Y,Z" if NULL) */
    /* What --help and the man page say (st_opts_help_for). */
    const char *help;  /* what it does and its units, a sentence or two: the range (lo..hi, the
                        * choices) and the default (*out at parse time) are added to it */
    const char *arg;   /* the value's name ("FILE", "DIR"); NULL: by type (N, X, WxH, form,
                        * the choices a|b) */
    const char *dflt;  /* the default in words, where *out does not hold it (a value meaning
                        * "unset", one computed later); "" says none */
    const char *group; /* the shared options' group ("map", "gpu"): the man page describes
                        * them once, under OPTIONS */
} st_opt;

/* A number macro as a string, for .dflt: ST_HELP_STR(ST_TRACE_DEFAULT_CAP). */
#define ST_HELP_STR_(x) #x
#define ST_HELP_STR(x) ST_HELP_STR_(x)

/* One entry of a table: ST_OPT("--size", ST_OPT_INT, &size, .lo = 1, .hi = 64,
 * .help = "..."). */
#define ST_OPT(option, kind, where, ...) {.name = option, .type = kind, .out = where, __VA_ARGS__}

/* The options every command that reads a map takes (into a st_load_opts),
 * and those of every command that can run on the GPU. A RAW16 map's size is
 * --raw-size WxH everywhere, and --size WxH on the commands that have no
 * size of their own (ST_OPT_RAW_SIZE). */
#define ST_OPTS_LOAD(o)                                                                            \
    ST_OPT("--depth-map", ST_OPT_FLAG, &(o)->depth_convention, .group = "map",                     \
           .help = "The file stores depth, 1 - height (Policarpo's convention): each value v "     \
                   "is read as the height 1 - v."),                                                \
        ST_OPT("--channel", ST_OPT_STR, &(o)->channel, .group = "map", .arg = "NAME",              \
               .help = "Reads this one channel of the file as a single height field: R, G, B, "    \
                       "A or Y (the grey, or a colour image's luminance) of an image, any "        \
                       "channel by its name of an EXR. Without it the file's layout decides "      \
                       "(grey: one height field, RGBA: the four layers)."),                        \
        ST_OPT("--normalize", ST_OPT_FLAG, &(o)->normalize, .group = "map",                        \
               .help = "Maps the file's range [min, max] onto the heights [0, 1] (a DEM in "       \
                       "metres, say; without it values outside [0, 1] are an error) and keeps "    \
                       "that range with the document as its source units."),                       \
        ST_OPT("--raw-size", ST_OPT_SIZE, (o)->raw_size, .lo = 1, .hi = ST_MAX_DIM,                \
               .group = "map",                                                                     \
               .help = "The width and height, in texels, of a RAW16 file (.r16, .raw: "            \
                       "little-endian unsigned 16 bits). Without it the map is square, its "       \
                       "side taken from the file's length.")
#define ST_OPT_RAW_SIZE(o)                                                                         \
    ST_OPT("--size", ST_OPT_SIZE, (o)->raw_size, .lo = 1, .hi = ST_MAX_DIM, .group = "map",        \
           .help = "The same as --raw-size, on a command with no size of its own: a RAW16 "        \
                   "file's width and height in texels.")
/* --surface smooth|columns into an int holding a st_surface. */
#define ST_OPTS_SURFACE(surface)                                                                   \
    ST_OPT("--surface", ST_OPT_CHOICE, surface, .choices = st_surface_names,                       \
           .help = "The surface model: smooth (a block's top and bottom interpolated "             \
                   "bilinearly between texel centres where the texels around hold as many "        \
                   "blocks, sharp edges elsewhere) or columns (every texel a column with a "       \
                   "flat top and bottom, as in the paper).")
/* --backend osmesa|egl: the headless GL context (st_cmd_gpu_open). */
#define ST_OPT_BACKEND(backend)                                                                    \
    ST_OPT("--backend", ST_OPT_STR, backend, .choices = st_cmd_backend_names, .group = "gpu",      \
           .arg = "osmesa|egl", .dflt = "$STRATA_GL, else osmesa",                                 \
           .help = "The headless OpenGL 3.3 core context the GPU work runs on: osmesa (Mesa's "    \
                   "llvmpipe, on the CPU) or egl (a GPU through EGL's device platform, or "        \
                   "Mesa's surfaceless one).")
#define ST_OPTS_GPU(gpu, backend)                                                                  \
    ST_OPT("--gpu", ST_OPT_FLAG, gpu, .group = "gpu",                                              \
           .help = "Does the work on the GPU (see --backend): builds the pyramid there and "       \
                   "writes what it reads back (pyramid), rebuilds it there after every stroke "    \
                   "(sculpt), or runs the search there (trace, any method but exact)."),           \
        ST_OPT_BACKEND(backend)

/* The values of --backend (ST_OPT_BACKEND), NULL-terminated. */
extern const char *const st_cmd_backend_names[];

/* "WxH" into out, each in [lo, hi] (ST_OPT_SIZE's parse); otherwise
 * ST_ERR_ARG, its detail naming `opt` and the bounds. */
int st_opts_parse_size(const char *opt, const char *s, long lo, long hi, int out[2]);

/* Parses argv[0 .. argc) against `opts`, terminated by an entry whose name
 * is NULL. A bare argument (not starting with '-') goes to *positional
 * when it is not NULL and still unset; any other is an error. An option
 * that takes a value takes it once ("-o given twice" is an error); a flag
 * may repeat. Errors: ST_ERR_ARG. */
int st_opts_parse(int argc, char **argv, const st_opt *opts, const char **positional);

/* What --help says about a command beside its options. */
typedef struct st_cmd_doc {
    const char *name;     /* "new", "bench rebuild" */
    const char *synopsis; /* its usage, "strata new ...": lines that continue one start with
                           * spaces */
    const char *brief;    /* a few words, for the list of commands */
    const char *about;    /* what it does, a sentence or two */
} st_cmd_doc;

typedef enum st_help_mode {
    ST_HELP_TEXT = 0, /* for a terminal: strata CMD --help */
    ST_HELP_MAN       /* troff, man(7) macros: the command's part of the man page */
} st_help_mode;

/* Makes st_opts_parse answer -h and --help (when its table has no such
 * option, and not as an option's value) for command `doc` (NULL: they are
 * unknown arguments again): it prints the command's synopsis, what it does
 * and every option of its table, with its help, range and default, on
 * stdout, and returns ST_ERR_ARG without parsing anything. st_cmd_error then
 * prints nothing and returns 0, so a command that parses its options before
 * anything else (as every command must) answers --help with exit status 0.
 * In ST_HELP_MAN the options of a group are named, not described: the man
 * page describes them once (st_opts_man_groups). */
void st_opts_help_for(const st_cmd_doc *doc, st_help_mode mode);
/* Whether st_opts_parse printed a help since st_opts_help_for. */
bool st_opts_help_shown(void);
/* Prints every group the tables printed in ST_HELP_MAN showed, with its
 * options described (as .SS and .TP entries), and forgets them. */
void st_opts_man_groups(void);
/* Writes `text` for troff: backslashes escaped, the hyphens of options and
 * negative numbers as \-, a line's leading dot or quote guarded. */
void st_man_text(const char *text);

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
