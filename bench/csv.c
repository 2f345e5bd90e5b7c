/* What the benchmarks' files share: CSV files that are checked when they
 * close, and the gnuplot run that draws their charts. */
#include <errno.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "bench.h"
#include "result.h"

FILE *st_bench_csv_open(const char *dir, const char *name, char *path, size_t n)
{
    if (mkdir(dir, 0777) != 0 && errno != EEXIST) {
        st_fail(ST_ERR_IO, "cannot create directory '%s': %s", dir, strerror(errno));
        return NULL;
    }
    snprintf(path, n, "%s/%s", dir, name);
    FILE *f = fopen(path, "w");
    if (!f)
        st_fail(ST_ERR_IO, "cannot write '%s': %s", path, strerror(errno));
    return f;
}

int st_bench_gnuplot(const char *dir, const char *script, const char *vars)
{
    char cmd[8192];
    int n = snprintf(cmd, sizeof cmd, "cd '%s' && gnuplot -e \"%s\" '%s/%s' 2>gnuplot.log", dir,
                     vars, STRATA_BENCH_DIR, script);
    if (n < 0 || (size_t)n >= sizeof cmd || strchr(dir, '\''))
        return st_fail(ST_ERR_ARG, "the output folder '%s' cannot be passed to gnuplot", dir);
    if (system(cmd) != 0)
        return st_fail(ST_ERR_IO, "gnuplot failed (see %s/gnuplot.log)", dir);
    return ST_OK;
}

int st_bench_csv_close(FILE *f, const char *path, int rc)
{
    if (!f)
        return rc;
    bool bad = ferror(f) != 0;
    bad |= fclose(f) != 0;
    if (bad && !rc)
        rc = st_fail(ST_ERR_IO, "cannot write '%s': %s", path, strerror(errno ? errno : EIO));
    return rc;
}
