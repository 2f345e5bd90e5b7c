/* The command table of the strata binary. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "args.h"
#include "bench.h"
#include "commands.h"
#include "edit.h"
#include "parse.h"
#include "progress.h"

/* Every command's synopsis and what it does: with its option table, what
 * `strata CMD --help` prints and the man page says (st_opts_help_for). */
static const st_cmd_doc docs[] = {
    {"edit",
     "strata [edit] [MAP] [--replay STROKES] [--screenshot PNG] [--quit]\n"
     "    [--save MAP] [--recover] [--window WxH] [--autosave SECONDS]\n"
     "    [--surface smooth|columns] [--brushes DIR]",
     "the editor (without MAP, the built-in default scene)",
     "The editor: a window with the live view of MAP's relief volume and a panel of brushes, "
     "views and files. Without MAP it opens the built-in default scene, and without a display it "
     "renders the map headlessly to strata-view.png and says so; a MAP that is not there yet "
     "the panel offers to make. --replay, --screenshot, --quit and --save script a session. A "
     "first argument that starts with - or holds a dot, or none, runs the editor too."},
    {"new", "strata new --scene NAME --size WxH [--depth D] -o MAP",
     "a map document from a built-in scene",
     "Makes a map document, an EXR file, from one of the built-in procedural scenes, at any "
     "size; the same scene and size give the same bits."},
    {"info", "strata info MAP", "what a map holds",
     "Prints what MAP holds: its size, relief depth and source units, how many texels have 0, 2 "
     "and 4 layers, its blocks, the memory it takes, its pyramid levels and, level by level, how "
     "many texels the paper's reduction inverts."},
    {"pyramid",
     "strata pyramid MAP [--reduce gap|paper] [--surface columns|smooth]\n"
     "    [--gpu] -o DIR",
     "the map's Max-Min pyramid, one EXR a level",
     "Builds the map's Max-Min pyramid and writes each level as DIR/level_00.exr, level_01.exr, "
     "... (RGBA float32): the map's own pyramid (the column model), or the smooth model's "
     "pyramid of footprint bounds. With --gpu it is built on the GPU and read back."},
    {"trace",
     "strata trace MAP --dir DX,DY,DZ --grid WxH [--start-height S]\n"
     "    [--method M] [--linear N --binary K] [--max-iter N] [--compare]\n"
     "    [--surface smooth|columns] [--gpu] -o HITS.exr",
     "a grid of parallel rays searched through the relief",
     "Traces a grid of parallel rays through the map's relief volume with one search method and "
     "writes where each ray hits to HITS.exr. Prints the hits, the iterations and texels fetched "
     "per ray and the rays stopped by the cap; --compare also traces the exact reference and "
     "prints how many rays agree with it."},
    {"export",
     "strata export MAP [--height FILE] [--normals-x FILE] [--normals-y FILE]\n"
     "    [--layers PREFIX] [--normals gl|dx] [--half] [--tiff float32|uint16]\n"
     "    [--units heights|source] [--shader glsl|godot DIR] [--surface smooth|columns]",
     "height, normal and layer maps and the relief shader, for engines",
     "Writes what engines use, each file in the format its extension names: the height map, the "
     "paper's two normal maps, a height and a normal PNG per surface, and the relief shader with "
     "its textures (of the surface model --surface names). It needs at least one of --height, "
     "--normals-x, --normals-y, --layers and --shader, and writes no file twice and none over "
     "MAP."},
    {"sculpt",
     "strata sculpt MAP --script STROKES [--reduce gap|paper]\n"
     "    [--surface columns|smooth] [--check] [--gpu] -o OUT.exr\n"
     "    [--pyramid-out DIR] [--brushes DIR] [--undo-cap MIB]",
     "a stroke script run on a map",
     "Runs a stroke script (stroke, undo and redo lines) on MAP through the editor's pipeline, "
     "updating the pyramid incrementally after every line, and writes the sculpted map. Prints "
     "the strokes, dabs, dirty tiles, texels reduced and gaps closed, and the undo history."},
    {"render",
     "strata render MAP -o PNG [--method M] [--size WxH]\n"
     "    [--camera YAW,PITCH,DIST] [--look-at X,Y,H] [--light AZ,EL]\n"
     "    [--view shaded|iterations|inversions|layers|height]\n"
     "    [--level K] [--layer S] [--surface smooth|columns]\n"
     "    [--no-shadows] [--samples N] [--linear N --binary K] [--cost]",
     "a perspective view, rendered on the GPU",
     "Renders a perspective view of the relief volume on the GPU, without a window, to a PNG: the "
     "volume drawn as a box over a sky, lit by a directional light with a shadow ray toward it, "
     "or a debug view of the search (--view). Prints the shares of pixels on solid and on the "
     "floor, and the GPU time."},
    {"bench", "strata bench [--quick] [-o DIR]", "speed against accuracy, CSVs and charts",
     "Speed against accuracy of every search method on both surface models, on the same rays "
     "against the exact reference; then the rebuild, frames and views benchmarks: CSV files and "
     "gnuplot charts in DIR. Measurements are reported, never asserted. Each KIND of "
     "strata bench KIND (rebuild, methods, views, frames, brushes, scale, soak) has a --help of "
     "its own."},
    {"bench rebuild", "strata bench rebuild [--size N[,N...]] [--radius R[,R...]] [-o DIR]",
     "incremental against full GPU pyramid rebuilds",
     "Times full against incremental GPU rebuilds of the smooth model's gap pyramid, by map size "
     "and dab radius, on the default scene: each incremental figure is the mean of 8 one-dab "
     "strokes. Beside them, the CPU pyramid's own update for the same strokes and the GPU "
     "update of every level above the dirty tiles (with no CPU pyramid to stop it early). "
     "Writes DIR/rebuild.csv."},
    {"bench methods", "strata bench methods [--size N] [-o DIR]",
     "trace and render time per method",
     "Trace and render time of every method on both surface models on the GPU, beside its "
     "iterations and its agreement with the exact reference, on four scenes; then the same "
     "search in other storage. Writes DIR/methods.csv."},
    {"bench views",
     "strata bench views [--size N] [--sizes N[,N...]] [--image WxH] [--quick]\n"
     "    [-o DIR]",
     "what the views users have cost, and how exact they are",
     "What the views users have cost (the default view, low views from outside, first person, "
     "under an overhang, side and top views, low lights) and how exact they are, on five scenes, "
     "then over map sizes of the default scene. Writes DIR/views.csv, DIR/views_scale.csv and "
     "their charts."},
    {"bench frames",
     "strata bench frames [--map N[,N...]] [--view N[,N...]]\n"
     "    [--surface smooth|columns] [-o DIR]",
     "the editor's frame times",
     "Frame times of the editor's view by map and view size: a still frame, painting (a dab, its "
     "rebuild and the frame), the whole view redrawn for every dab, orbiting, and the time back "
     "to full resolution. Writes DIR/frames.csv."},
    {"bench brushes",
     "strata bench brushes [--size N] [--radius R[,R...]] [--seconds S]\n"
     "    [--brushes DIR]",
     "brush speed and undo size",
     "Dabs per second, dabs and undo bytes per stroke, and the CPU pyramid update per stroke, of "
     "every required brush preset at each radius, on the default scene, on one thread. Prints a "
     "table."},
    {"bench scale", "strata bench scale [--size N[,N...]] [--no-compression] [-o DIR]",
     "time and peak memory of commands on big maps",
     "Time and peak memory of strata's own commands (info, render, sculpt, and the editor where "
     "there is a display) on big maps of three kinds, run as child processes, against a plain "
     "decode of the same file; and size and speed of every EXR compression. Writes "
     "DIR/scale.csv, DIR/compression.csv and their charts."},
    {"bench soak", "strata bench soak [--strokes N] [--size WxH] [--seed S]",
     "GPU pyramids checked after every random stroke, undo and redo",
     "Random strokes with every preset, undos and redos on the GPU pipeline: after every step "
     "the GPU pyramids of both reductions and both surface models must equal the CPU's, and the "
     "CPU's a full rebuild, bit for bit. Not a benchmark: it fails at the first difference."},
};
enum { NDOCS = sizeof docs / sizeof docs[0] };

static const struct {
    const char *name;
    int (*fn)(int, char **);
} cmds[] = {{"new", st_cmd_new},     {"info", st_cmd_info},     {"pyramid", st_cmd_pyramid},
            {"trace", st_cmd_trace}, {"export", st_cmd_export}, {"sculpt", st_cmd_sculpt},
            {"bench", st_cmd_bench}, {"render", st_cmd_render}, {"edit", st_cmd_edit}};
enum { NCMDS = sizeof cmds / sizeof cmds[0] };

/* The doc of command `name`, of `name kind` when there is one (bench's). */
static const st_cmd_doc *doc_of(const char *name, const char *kind)
{
    const st_cmd_doc *found = NULL;
    for (int i = 0; i < NDOCS; i++) {
        const char *d = docs[i].name;
        size_t n = strlen(name);
        if (!strcmp(d, name) && !found)
            found = &docs[i];
        else if (kind && !strncmp(d, name, n) && d[n] == ' ' && !strcmp(d + n + 1, kind))
            return &docs[i];
    }
    return found;
}

static const char notes[] =
    "  MAP is an EXR document; .png, .tga, .bmp, .jpg, .tif and RAW16 .r16/.raw maps\n"
    "  are imported, and one line says how. Every command that reads a map takes\n"
    "  --channel NAME (one channel as a height field), --normalize (map the file's\n"
    "  range onto [0,1]), --depth-map (depth = 1 - height) and --raw-size WxH for RAW16\n"
    "  (or --size WxH, except on render, whose --size is the image's).\n"
    "  --gpu commands, render and export --shader take --backend osmesa|egl, or $STRATA_GL.\n"
    "  STRATA_PROGRESS=lines prints every long stage's time, =off none;\n"
    "  STRATA_HUGEPAGES=0|1: glibc's huge-page tunable never, or for every command\n"
    "  (by default for a command naming a file of 32 MiB or more; USER_GUIDE, Big maps).\n";

/* strata --help: every command's synopsis and what it is, then the notes
 * that hold for all. */
static void print_overview(void)
{
    printf("usage: strata COMMAND [ARGS...]   (strata COMMAND --help: what COMMAND takes;\n"
           "       strata help COMMAND says the same)\n\n");
    for (int i = 0; i < NDOCS; i++) {
        for (const char *p = docs[i].synopsis; *p;) {
            const char *e = strchr(p, '\n');
            int n = e ? (int)(e - p) : (int)strlen(p);
            printf("  %s%.*s\n", p == docs[i].synopsis ? "" : "       ", n, p);
            p += n + (e != NULL);
        }
        printf("      %s\n", docs[i].brief);
    }
    printf("\n");
    fputs(notes, stdout);
}

/* Prints the help of `doc` in `mode` through its command's own table: the
 * command runs with --help and its st_opts_parse prints it. */
static int run_help(const st_cmd_doc *doc, st_help_mode mode)
{
    char name[64], help[] = "--help";
    snprintf(name, sizeof name, "%s", doc->name);
    char *kind = strchr(name, ' ');
    if (kind)
        *kind++ = '\0';
    int (*fn)(int, char **) = NULL;
    for (int i = 0; i < NCMDS && !fn; i++)
        if (!strcmp(cmds[i].name, name))
            fn = cmds[i].fn;
    char *args[3] = {kind ? kind : help, kind ? help : NULL, NULL};
    st_opts_help_for(doc, mode);
    int rc = fn ? fn(kind ? 2 : 1, args) : 1;
    bool shown = st_opts_help_shown();
    st_opts_help_for(NULL, ST_HELP_TEXT);
    st_cmd_notes_flush(false);
    if (!shown) {
        fprintf(stderr,
                "strata: 'strata %s' printed no help: its command must parse its "
                "options before anything else\n",
                doc->name);
        return 1;
    }
    return rc;
}

static void man_par(const char *text)
{
    printf(".PP\n");
    st_man_text(text);
    printf("\n");
}

/* "TAG: TEXT" as a .TP entry. */
static void man_entry(const char *entry)
{
    const char *colon = strstr(entry, ": ");
    char tag[64];
    snprintf(tag, sizeof tag, "%.*s", (int)(colon - entry), entry);
    printf(".TP\n.B \"");
    st_man_text(tag);
    printf("\"\n");
    st_man_text(colon + 2);
    printf("\n");
}

/* strata --man: the man page, strata(1), from the same docs and option
 * tables as --help. docs/strata.1 is its output (tests/test_cli.sh checks). */
static int print_man(void)
{
    printf(".\\\" strata(1): generated by 'strata --man' from the option tables; do not edit.\n"
           ".\\\" Regenerate: cmake --build BUILD --target man (or strata --man > docs/strata.1)\n"
           ".TH STRATA 1 \"\" \"strata\" \"User Commands\"\n.nh\n"
           ".SH NAME\nstrata \\- edit, render and export multi\\-layer height maps\n"
           ".SH SYNOPSIS\n.nf\n");
    for (int i = 0; i < NDOCS; i++) {
        st_man_text(docs[i].synopsis);
        printf("\n");
    }
    printf(".fi\n.SH DESCRIPTION\n");
    man_par("strata edits multi-layer height maps: each texel holds up to two solid blocks, so one "
            "map can carry overhangs, arches and tunnels. One binary holds the editor, the "
            "command-line tools, the benchmarks and a headless GPU renderer.");
    man_par("MAP is an EXR document: R, G, B and A hold the four heights of each texel's two "
            "blocks. PNG, TGA, BMP, JPEG, TIFF and RAW16 (.r16, .raw) files, and EXR files laid "
            "out otherwise, are imported, and a note line says how each was read (see Map options "
            "under OPTIONS). An imported file is never written over.");
    man_par("Units: x and y are in texels, row 0 being the top row of an image file; heights are "
            "in height units, 0 being the floor of the relief volume and 1 its top, where rays "
            "enter. A map's relief depth, in texels per height unit (by default the larger side / "
            "8), scales heights into world space for normals, views and volume brushes.");
    man_par("A command that fails prints one line, strata CMD: DETAIL, on stderr and exits with "
            "status 1, leaving existing files as they were; notes and warnings are printed only "
            "when it succeeds. Every file strata writes is read back and compared before it "
            "replaces the old one.");
    man_par("strata --help lists the commands. strata CMD --help (or strata help CMD) prints what "
            "one command does and every option it takes, with its range and default, as this "
            "page does.");
    printf(".SH COMMANDS\n");
    int rc = 0;
    for (int i = 0; i < NDOCS && !rc; i++)
        rc = run_help(&docs[i], ST_HELP_MAN);
    printf(".SH OPTIONS\n");
    printf(".TP\n.BR \\-h \", \" \\-\\-help\n");
    st_man_text("Prints the command's synopsis, what it does and every option it takes, with its "
                "range and default, on stdout, and exits 0; nothing else is done.");
    printf("\n");
    st_opts_man_groups();
    printf(".SH ENVIRONMENT\n");
    man_entry("STRATA_GL: The headless GL backend, osmesa or egl, where --backend is not given "
              "(default: osmesa).");
    man_entry("STRATA_PROGRESS: lines prints every long stage's time as a line on stderr, even "
              "without a terminal; off prints none. By default a stage that takes over a second "
              "shows its progress on a terminal only.");
    man_entry("STRATA_HUGEPAGES: 0: never restart with glibc's glibc.malloc.hugetlb=1 tunable; "
              "1: always. By default strata restarts itself once with it when a file on its "
              "command line is 32 MiB or more, so that the GL driver's big allocations use huge "
              "pages.");
    man_entry("STRATA_BRUSHES: The folder of brush presets (NAME.brush) where --brushes is not "
              "given; else the brushes/ folder of the source tree strata was built from.");
    man_entry("STRATA_RECOVERY: The editor's recovery file (default: "
              "$XDG_CACHE_HOME/strata/recovery.exr, else ~/.cache/strata/recovery.exr).");
    man_entry("STRATA_DIALOG: The file dialog the editor runs (a program with zenity's command "
              "line), or none for the panel's typed path; by default zenity or kdialog, found on "
              "PATH.");
    man_entry("STRATA_MEMORY_FREE_MIB: Makes every memory check take at most this many MiB as "
              "free: for tests, and to see what a smaller machine would refuse.");
    man_entry("STRATA_SHADER_DIR: For developers: loads the shaders from this folder instead of "
              "the copies built into the binary.");
    man_entry("DISPLAY, WAYLAND_DISPLAY: Without either the editor renders its map headlessly "
              "instead of opening a window.");
    printf(".SH FILES\n");
    man_entry("~/.cache/strata/recovery.exr: The editor's recovery file ($STRATA_RECOVERY): "
              "unsaved work is written there every --autosave seconds, once changes settle, and "
              "on SIGINT or SIGTERM. A session started while another's file is there uses "
              "recovery-2.exr beside it, up to recovery-8.exr.");
    man_entry("brushes/NAME.brush: A brush preset: key = value lines (kind, radius, strength, "
              "height, falloff, spacing, shape, layer, tip).");
    printf(".SH SEE ALSO\n");
    st_man_text("In the source tree, docs/USER_GUIDE.md (the editor and every command), "
                "docs/FORMATS.md (the files strata reads and writes), docs/DESIGN.md (the models "
                "and conventions) and docs/BENCHMARKS.md.");
    printf("\n");
    fflush(stdout);
    return rc;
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
    if ((argc == 2 && !strcmp(argv[1], "--man")) ||
        (argc == 3 && !strcmp(argv[1], "help") && !strcmp(argv[2], "--man")))
        return print_man();                      /* hidden: docs/strata.1 */
    if (argc >= 3 && !strcmp(argv[1], "help")) { /* strata help CMD [KIND] */
        const st_cmd_doc *doc = doc_of(argv[2], argc >= 4 ? argv[3] : NULL);
        if (!doc) {
            fprintf(stderr, "strata help: unknown command '%s' (try 'strata --help')\n", argv[2]);
            return 1;
        }
        return run_help(doc, ST_HELP_TEXT);
    }
    if (argc >= 2 && (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") ||
                      !strcmp(argv[1], "help"))) {
        print_overview();
        return 0;
    }
    /* the command, its arguments, and the name progress lines are headed with */
    int (*fn)(int, char **) = NULL;
    int skip = 2;
    const char *name = "edit";
    for (int i = 0; argc >= 2 && i < NCMDS && !fn; i++)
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
    /* the memory knob, where it is set, is a number of MiB: one that is not
     * would be ignored by every check it is meant for */
    const char *cap = getenv("STRATA_MEMORY_FREE_MIB");
    long mib;
    if (cap && !st_parse_int_in(cap, 0, 1L << 40, &mib)) {
        fprintf(stderr,
                "strata: STRATA_MEMORY_FREE_MIB='%s' is not a whole number of MiB "
                "(as 4096)\n",
                cap);
        return 1;
    }
    /* strata CMD --help: the command's st_opts_parse prints its help */
    st_opts_help_for(doc_of(name, skip < argc ? argv[skip] : NULL), ST_HELP_TEXT);
    term_progress tp;
    progress_start(&tp, name);
    int rc = fn(argc - skip, argv + skip);
    bool helped = st_opts_help_shown();
    st_opts_help_for(NULL, ST_HELP_TEXT);
    if (helped)
        rc = 0;
    st_cmd_notes_flush(rc == 0 && !helped);
    st_progress_hook(NULL, NULL); /* tp ends here */
    return rc;
}
