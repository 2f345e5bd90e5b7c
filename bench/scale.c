/* strata bench scale: what big maps cost. For each size and kind of map
 * (a height field, the same lifted into one floating block a texel, and the
 * 4-layer default scene) it writes the map, then
 * runs strata's own commands on it as child processes and records their
 * wall time and peak resident memory (scale.csv); beside them a plain
 * single-threaded decode of the same file, the floor any reader pays. For
 * the largest 4-layer map it also writes the file in every compression
 * strata can write and records size, write time and decode time on one and
 * on all threads (compression.csv). Measurements only: nothing is asserted. */
#define _DEFAULT_SOURCE /* wait4 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "args.h"
#include "bench.h"
#include "io.h"
#include "progress.h"
#include "result.h"
#include "scenes.h"

/* The height field lifted off the floor: each column [0, h] becomes the
 * block [h / 4, h], one block a texel in two channels. */
static int lift(st_map *m)
{
    int rc = st_map_fit(m, 2);
    for (size_t i = 0; !rc && i < (size_t)m->w * (size_t)m->h; i++)
        m->px[2 * i + 1] = 0.25f * m->px[2 * i];
    return rc;
}

/* Runs this program with args (NULL-terminated, args[0] is the command),
 * its output to `log`; the wall seconds and peak RSS in MiB come back. */
static int run_child(const char *log, char *const args[], double *wall_s, double *peak_mib)
{
    char self[4096];
    ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
    if (n <= 0)
        return st_fail(ST_ERR_IO, "cannot find the strata binary: %s", strerror(errno));
    self[n] = '\0';
    char *argv[16] = {self};
    for (int i = 0; args[i] && i < 14; i++)
        argv[i + 1] = args[i];
    fflush(NULL);
    double t0 = st_seconds();
    pid_t pid = fork();
    if (pid < 0)
        return st_fail(ST_ERR_IO, "cannot start a command: %s", strerror(errno));
    if (pid == 0) {
        FILE *o = freopen(log, "a", stdout);
        if (!o || dup2(fileno(stdout), 2) < 0)
            _exit(127);
        setenv("STRATA_PROGRESS", "lines", 1);
        execv(self, argv);
        _exit(127);
    }
    int status = 0;
    struct rusage ru;
    if (wait4(pid, &status, 0, &ru) != pid)
        return st_fail(ST_ERR_IO, "lost a command: %s", strerror(errno));
    *wall_s = st_seconds() - t0;
    *peak_mib = (double)ru.ru_maxrss / 1024.0;
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
        return st_fail(ST_ERR_IO, "'strata %s' failed (see %s)", args[0], log);
    return ST_OK;
}

/* Whether `log` says `what` after its first `from` bytes (what a child wrote). */
static bool log_says(const char *log, long from, const char *what)
{
    FILE *f = fopen(log, "r");
    if (!f)
        return false;
    bool says = false;
    char line[1024];
    if (fseek(f, from > 0 ? from : 0, SEEK_SET) == 0)
        while (!says && fgets(line, sizeof line, f))
            says = strstr(line, what) != NULL;
    fclose(f);
    return says;
}

/* The decode baseline (strata bench scale --decode FILE [--threads N]):
 * reads the EXR and does nothing else. */
static int decode_only(const char *path, int threads)
{
    st_exr_set_threads(threads);
    st_image img;
    int rc = st_exr_read(path, &img);
    if (!rc)
        st_image_free(&img);
    return rc;
}

static const char *const compression_names[ST_EXR_COMPRESSIONS] = {"zip", "zips", "piz", "rle",
                                                                    "none"};

static long file_bytes(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 ? (long)st.st_size : -1;
}

/* compression.csv: the map written in each compression, then decoded. */
static int compressions(const char *dir, const st_map *m, const char *log)
{
    char path[4096], file[4096];
    FILE *csv = st_bench_csv_open(dir, "compression.csv", path, sizeof path);
    if (!csv)
        return ST_ERR_IO;
    fprintf(csv, "compression,size,bytes,ratio,write_s,decode_1thread_s,decode_s,"
                 "decode_1thread_mib_s,decode_mib_s\n");
    printf("%-5s %12s %7s %8s %10s %9s %12s %10s\n", "comp", "bytes", "ratio", "write_s",
           "decode1_s", "decode_s", "decode1_MB/s", "decode_MB/s");
    st_image img = {.w = m->w, .h = m->h, .nch = m->ch, .pad = 4 - m->ch, .px = m->px,
                    .depth = m->depth, .tile_size = m->tile_size};
    st_image_name_rgba(&img);
    double raw = (double)m->w * m->h * 16.0;
    int rc = ST_OK;
    for (int c = 0; c < ST_EXR_COMPRESSIONS && !rc; c++) {
        snprintf(file, sizeof file, "%s/scale-%s.exr", dir, compression_names[c]);
        double t0 = st_seconds();
        rc = st_exr_write_with(file, &img, ST_EXR_FLOAT, (st_exr_compression)c);
        double write_s = st_seconds() - t0, d1 = 0, dn = 0, mib;
        char *one[] = {"bench", "scale", "--decode", file, "--threads", "1", NULL};
        char *all[] = {"bench", "scale", "--decode", file, NULL};
        if (!rc)
            rc = run_child(log, one, &d1, &mib);
        if (!rc)
            rc = run_child(log, all, &dn, &mib);
        long bytes = file_bytes(file);
        if (!rc) {
            fprintf(csv, "%s,%d,%ld,%.3f,%.3f,%.3f,%.3f,%.1f,%.1f\n", compression_names[c], m->w,
                    bytes, raw / (double)bytes, write_s, d1, dn, raw / 1048576.0 / d1,
                    raw / 1048576.0 / dn);
            printf("%-5s %12ld %7.2f %8.2f %10.2f %9.2f %12.1f %10.1f\n", compression_names[c],
                   bytes, raw / (double)bytes, write_s, d1, dn, raw / 1048576.0 / d1,
                   raw / 1048576.0 / dn);
        }
        remove(file);
    }
    return st_bench_csv_close(csv, path, rc);
}

int st_bench_scale(int argc, char **argv)
{
    const char *cmd = "bench scale", *dir = "bench", *decode = NULL;
    int sizes[8] = {1024, 2048, 4096, 8192}, ns = 4, threads = 0;
    bool no_compression = false;
    const st_opt opts[] = {
        ST_OPT("--size", ST_OPT_INTS, sizes, .lo = 16, .hi = ST_MAX_DIM, .max = 8, .count = &ns,
               .help = "The map sizes, in texels a side (square maps)."),
        ST_OPT("-o", ST_OPT_STR, &dir, .arg = "DIR",
               .help = "The folder the CSV files, the charts, the children's log (scale.log) "
                       "and the maps measured go to, made when missing."),
        ST_OPT("--no-compression", ST_OPT_FLAG, &no_compression,
               .help = "Leaves out the EXR compressions (compression.csv), measured on the "
                       "largest 4-layer map."),
        ST_OPT("--decode", ST_OPT_STR, &decode, .arg = "FILE",
               .help = "Only decodes the EXR file FILE and exits: the baseline the benchmark "
                       "runs as a child process."),
        ST_OPT("--threads", ST_OPT_INT, &threads, .lo = 1, .hi = 64,
               .dflt = "the processors online, at most 8",
               .help = "The threads --decode reads on (a file of a megatexel or more)."),
        {0}};
    if (st_opts_parse(argc, argv, opts, NULL))
        return st_cmd_error(cmd);
    if (decode)
        return decode_only(decode, threads) ? st_cmd_error(cmd) : 0;
    char csv_path[4096], log[4096], map[4096], out[4096], script[4096];
    FILE *csv = st_bench_csv_open(dir, "scale.csv", csv_path, sizeof csv_path);
    if (!csv)
        return st_cmd_error(cmd);
    snprintf(log, sizeof log, "%s/scale.log", dir);
    snprintf(map, sizeof map, "%s/scale-map.exr", dir);
    snprintf(out, sizeof out, "%s/scale-out", dir);
    snprintf(script, sizeof script, "%s/scale-empty.strokes", dir);
    remove(log);
    FILE *sf = fopen(script, "w");
    int rc = sf && fclose(sf) == 0 ? ST_OK
                                   : st_fail(ST_ERR_IO, "cannot write '%s': %s", script,
                                             strerror(errno));
    const char *dpy = getenv("DISPLAY");
    bool display = dpy && dpy[0];
    if (!display)
        printf("no DISPLAY: the editor is not measured\n");
    fprintf(csv, "size,layers,command,wall_s,peak_rss_mib\n");
    printf("%6s %6s %-16s %8s %10s\n", "size", "layers", "command", "wall_s", "peak_MiB");
    st_map *largest = NULL;
    static const struct {
        const char *scene;
        int layers;
    } kinds[] = {{"single", 1}, {"single", 2}, {"default", 4}};
    for (int si = 0; si < ns && !rc; si++)
        for (int ki = 0; ki < 3 && !rc; ki++) {
            st_map *m = NULL;
            rc = st_scene_create(kinds[ki].scene, sizes[si], sizes[si], &m);
            if (!rc && kinds[ki].layers == 2)
                rc = lift(m);
            if (!rc)
                rc = st_map_save(map, m);
            char png[4200], exr[4200];
            snprintf(png, sizeof png, "%s.png", out);
            snprintf(exr, sizeof exr, "%s.exr", out);
            char *decode1[] = {"bench", "scale", "--decode", map, "--threads", "1", NULL};
            char *info[] = {"info", map, NULL};
            char *render[] = {"render", map, "-o", png, NULL};
            char *sculpt[] = {"sculpt", map, "--script", script, "-o", exr, NULL};
            /* the editor, where there is a display: opening the map to its
             * finished first frame, the screenshot of it, and exit */
            char *edit[] = {"edit", map, "--screenshot", png, "--quit", NULL};
            struct {
                const char *name;
                char **args;
            } runs[] = {{"decode-1-thread", decode1}, {"info", info}, {"render", render},
                        {"sculpt", sculpt}, {"edit", edit}};
            size_t nruns = sizeof runs / sizeof runs[0] - (display ? 0 : 1);
            for (size_t r = 0; r < nruns && !rc; r++) {
                double wall, mib;
                long from = file_bytes(log);
                rc = run_child(log, runs[r].args, &wall, &mib);
                /* an editor that cannot open its window renders headlessly
                 * instead: its row would time that */
                if (!rc && runs[r].args == edit && log_says(log, from, "no display:"))
                    rc = st_fail(ST_ERR_IO, "the editor could not open a window on DISPLAY=%.100s "
                                 "(see %s)", dpy, log);
                if (!rc) {
                    fprintf(csv, "%d,%d,%s,%.3f,%.1f\n", sizes[si], kinds[ki].layers,
                            runs[r].name, wall, mib);
                    printf("%6d %6d %-16s %8.2f %10.1f\n", sizes[si], kinds[ki].layers,
                           runs[r].name, wall, mib);
                }
            }
            remove(png);
            remove(exr);
            if (kinds[ki].layers == 4 && si == ns - 1 && !no_compression)
                largest = m;
            else
                st_map_destroy(&m);
        }
    remove(map);
    remove(script);
    rc = st_bench_csv_close(csv, csv_path, rc);
    if (!rc)
        printf("wrote %s\n", csv_path);
    if (!rc && largest)
        rc = compressions(dir, largest, log);
    st_map_destroy(&largest);
    char vars[64];
    snprintf(vars, sizeof vars, "machine='%ld cores'", sysconf(_SC_NPROCESSORS_ONLN));
    if (!rc)
        rc = st_bench_gnuplot(dir, "scale.gp", vars);
    return rc ? st_cmd_error(cmd) : 0;
}
