/* The command table of the strata binary. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "args.h"
#include "bench.h"
#include "commands.h"
#include "edit.h"
#include "progress.h"

static const char usage[] =
    "usage:\n"
    "  strata [edit] [MAP] [--replay STROKES] [--screenshot PNG] [--quit] [--save MAP]\n"
    "               [--recover] [--window WxH] [--autosave SECONDS] [--surface smooth|columns]\n"
    "               [--brushes DIR]\n"
    "                                                 the editor (built-in default scene)\n"
    "  strata new --scene NAME --size WxH [--depth D] -o MAP\n"
    "      scenes: default, arches, weave, seams, single, empty, thin, random\n"
    "  strata info MAP\n"
    "  strata pyramid MAP [--reduce gap|paper] [--surface columns|smooth] [--gpu] -o DIR\n"
    "  strata trace MAP --dir DX,DY,DZ --grid WxH [--start-height S] [--method M]\n"
    "               [--linear N --binary K] [--max-iter N] [--compare]\n"
    "               [--surface smooth|columns] [--gpu] -o HITS.exr\n"
    "      methods: maxmin (default), maxmin-paper, maxmin-naive, relief, exact\n"
    "  strata export MAP [--height FILE] [--normals-x FILE] [--normals-y FILE]\n"
    "               [--layers PREFIX] [--normals gl|dx] [--half] [--units heights|source]\n"
    "               [--shader glsl DIR]\n"
    "  strata sculpt MAP --script STROKES [--reduce gap|paper] [--surface columns|smooth]\n"
    "               [--check] [--gpu] -o OUT.exr\n"
    "               [--pyramid-out DIR] [--brushes DIR] [--undo-cap MIB]\n"
    "  strata render MAP -o PNG [--method M] [--size WxH] [--camera YAW,PITCH,DIST]\n"
    "               [--look-at X,Y,H] [--light AZ,EL]\n"
    "               [--view shaded|iterations|inversions|layers|height]\n"
    "               [--level K] [--layer S] [--surface smooth|columns]\n"
    "               [--no-shadows] [--linear N --binary K] [--cost]\n"
    "  strata bench [--quick] [-o DIR]   speed against accuracy, CSVs and charts\n"
    "  strata bench rebuild [--size N[,N...]] [--radius R[,R...]] [-o DIR]\n"
    "  strata bench methods [--size N] [-o DIR]\n"
    "  strata bench views [--size N] [--sizes N[,N...]] [--image WxH] [--quick] [-o DIR]\n"
    "               what the views users have cost (first person, looking up, a low\n"
    "               light...), and how exact they are\n"
    "  strata bench frames [--map N[,N]] [--view N[,N]] [-o DIR]\n"
    "  strata bench brushes [--size N] [--radius R[,R...]] [--seconds S] [--brushes DIR]\n"
    "  strata bench scale [--size N[,N...]] [--no-compression] [-o DIR]   time and peak\n"
    "               memory of commands on big maps (the editor too, with a display),\n"
    "               and of every EXR compression\n"
    "  strata bench soak [--strokes N] [--size WxH] [--seed S]   GPU pyramids checked after\n"
    "               every random stroke, undo and redo\n"
    "  (--gpu commands and render take --backend osmesa|egl, or $STRATA_GL)\n"
    "  MAP is an EXR document; .png, .tga, .bmp, .jpg, .tif and RAW16 .r16/.raw maps\n"
    "  are imported, and one line says how. Every command that reads a map takes\n"
    "  --channel NAME (one channel as a height field), --normalize (map the file's\n"
    "  range onto [0,1]), --depth-map (depth = 1 - height) and --raw-size WxH for RAW16\n"
    "  (or --size WxH, except on render, whose --size is the image's).\n"
    "  STRATA_PROGRESS=lines prints every long stage's time, =off none;\n"
    "  STRATA_HUGEPAGES=0|1: glibc's huge-page tunable never, or for every command\n"
    "  (by default for a command naming a file of 32 MiB or more; USER_GUIDE, Big maps).\n";

/* The usage of one command (`sub` narrows bench to one of its kinds): its
 * lines and their continuations, then the notes that hold for every
 * command. */
static void print_usage_of(const char *name, const char *sub)
{
    char head[64];
    snprintf(head, sizeof head, "  strata %s%s%s", strcmp(name, "edit") ? name : "[edit]",
             sub ? " " : "", sub ? sub : "");
    size_t hn = strlen(head);
    bool in = false;
    for (const char *p = usage; *p;) {
        const char *e = strchr(p, '\n');
        size_t n = e ? (size_t)(e - p) + 1 : strlen(p);
        if (!strncmp(p, "  strata ", 9)) /* a command's first line */
            in = !strncmp(p, head, hn) && (p[hn] == ' ' || p[hn] == '\n');
        else if (strncmp(p, "    ", 4)) /* "usage:" and the notes, not a continuation */
            in = true;
        if (in)
            fwrite(p, 1, n, stdout);
        p += n;
    }
}

/* Progress on the terminal: a stage that runs over a second shows its
 * percentage on one line of stderr, rewritten in place, and ends with its
 * time. STRATA_PROGRESS=lines prints every stage's time as a line instead
 * (for logs and measurements), =off nothing; without a terminal nothing is
 * shown by default. */
typedef struct term_progress {
    const char *cmd;
    bool lines, shown;
    double last;
} term_progress;

static void on_progress(void *user, st_progress_event ev, const char *what, double done,
                        double seconds)
{
    term_progress *t = user;
    if (t->lines) {
        if (ev == ST_PROGRESS_END)
            fprintf(stderr, "strata %s: %s: %s%.3f s\n", t->cmd, what, done < 0 ? "failed after "
                    : "", seconds);
        return;
    }
    if (ev == ST_PROGRESS_BEGIN) {
        t->shown = false;
        t->last = 0.0;
    } else if (ev == ST_PROGRESS_STEP && seconds >= 1.0 && seconds - t->last >= 0.1) {
        fprintf(stderr, "\rstrata %s: %s %3.0f%%\x1b[K", t->cmd, what, 100.0 * done);
        t->shown = true;
        t->last = seconds;
    } else if (ev == ST_PROGRESS_END && (t->shown || seconds >= 1.0)) {
        fprintf(stderr, "\rstrata %s: %s: %s in %.1f s\x1b[K\n", t->cmd, what,
                done < 0 ? "failed" : "done", seconds);
    }
}

static void progress_start(term_progress *t, const char *cmd)
{
    const char *mode = getenv("STRATA_PROGRESS");
    *t = (term_progress){.cmd = cmd};
    t->lines = mode && !strcmp(mode, "lines");
    if (mode && mode[0] && !t->lines && strcmp(mode, "off"))
        fprintf(stderr, "strata %s: warning: STRATA_PROGRESS=%s is not 'lines' or 'off'; "
                "progress shows on a terminal only\n", cmd, mode);
    bool live = !t->lines && !(mode && !strcmp(mode, "off")) && isatty(2);
    if (t->lines || live)
        st_progress_hook(on_progress, t);
}

int st_cli_main(int argc, char **argv)
{
    static const struct {
        const char *name;
        int (*fn)(int, char **);
    } cmds[] = {{"new", st_cmd_new},
                {"info", st_cmd_info},
                {"pyramid", st_cmd_pyramid},
                {"trace", st_cmd_trace},
                {"export", st_cmd_export},
                {"sculpt", st_cmd_sculpt},
                {"bench", st_cmd_bench},
                {"render", st_cmd_render},
                {"edit", st_cmd_edit}};
    if (argc >= 2 && (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") ||
                      !strcmp(argv[1], "help"))) {
        fputs(usage, stdout);
        return 0;
    }
    /* the command, its arguments, and the name progress lines are headed with */
    int (*fn)(int, char **) = NULL;
    int skip = 2;
    const char *name = "edit";
    for (size_t i = 0; argc >= 2 && i < sizeof cmds / sizeof cmds[0] && !fn; i++)
        if (!strcmp(argv[1], cmds[i].name)) {
            fn = cmds[i].fn;
            name = cmds[i].name;
        }
    if (!fn && (argc < 2 || argv[1][0] == '-' || strchr(argv[1], '.'))) {
        fn = st_cmd_edit; /* strata, strata MAP [options], strata --replay ... */
        skip = argc < 2 ? argc : 1;
    }
    if (!fn) {
        fprintf(stderr, "strata: unknown command '%s' (try 'strata --help')\n", argv[1]);
        return 1;
    }
    for (int i = skip; i < argc; i++)
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) { /* strata CMD --help */
            bool kind = fn == st_cmd_bench && skip < argc && argv[skip][0] != '-';
            print_usage_of(name, kind ? argv[skip] : NULL);
            return 0;
        }
    term_progress tp;
    progress_start(&tp, name);
    int rc = fn(argc - skip, argv + skip);
    st_cmd_notes_flush(rc == 0);
    st_progress_hook(NULL, NULL); /* tp ends here */
    return rc;
}
