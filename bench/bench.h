/* bench.h: what the benchmarks of `strata bench` share. Measurements are
 * reported, never asserted; every file they write is checked. */
#ifndef ST_BENCH_H
#define ST_BENCH_H

#include <stddef.h>
#include <stdio.h>

/* `strata bench ...`: the arguments after "bench"; returns the exit code
 * (0, or 1 after one error line), as the commands of cli/commands.h. */
int st_cmd_bench(int argc, char **argv);
/* The report: speed against accuracy and every sub-benchmark (report.c). */
int st_cmd_bench_report(int argc, char **argv);

/* Creates DIR when needed and opens DIR/NAME for writing; its path goes to
 * `path`. Errors (NULL): the detail names the directory or file. */
FILE *st_bench_csv_open(const char *dir, const char *name, char *path, size_t n);

/* Closes a CSV file, turning any write error (a full disk, say) into
 * ST_ERR_IO naming `path`; returns `rc` when it is already an error. */
int st_bench_csv_close(FILE *f, const char *path, int rc);

/* Runs bench/SCRIPT with gnuplot in `dir`, after the gnuplot statements
 * `vars` (its errors go to dir/gnuplot.log). */
int st_bench_gnuplot(const char *dir, const char *script, const char *vars);

/* What big maps cost in time and memory (scale.csv, compression.csv). */
int st_bench_scale(int argc, char **argv);

/* Dabs per second, undo bytes and CPU rebuild per stroke (brushes.csv). */
int st_bench_brushes(int argc, char **argv);
/* Trace and render time per method on the GPU (methods.csv). */
int st_bench_methods(int argc, char **argv);

/* The sub-benchmarks the report runs. */
int st_bench_rebuild(int argc, char **argv);
int st_bench_frames(int argc, char **argv);
/* What the views users have cost, and how exact they are (views.csv,
 * views_scale.csv). */
int st_bench_views(int argc, char **argv);
/* Random strokes with the GPU pyramids checked after each (not in the report). */
int st_bench_soak(int argc, char **argv);

#endif
