#define _POSIX_C_SOURCE 200809L
#include "afile.h"

#include <errno.h>
#include <fcntl.h>
#include <libgen.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "alloc.h"
#include "result.h"

static char *dup_dirname(const char *path)
{
    char *copy = st_strdup(path);
    if (!copy)
        return NULL;
    char *dir = st_strdup(dirname(copy));
    free(copy);
    return dir;
}

static void release(st_afile *f)
{
    free(f->path);
    free(f->tmp);
    free(f->dir);
    f->path = f->tmp = f->dir = NULL;
    f->fd = -1;
}

int st_afile_open(st_afile *f, const char *path)
{
    memset(f, 0, sizeof *f);
    f->fd = -1;
    size_t n = strlen(path);
    f->path = st_strdup(path);
    f->tmp = st_malloc(n + 16);
    f->dir = dup_dirname(path); /* made now: after the rename nothing may fail */
    if (!f->path || !f->tmp || !f->dir) {
        release(f);
        return st_fail(ST_ERR_NOMEM, "out of memory");
    }
    snprintf(f->tmp, n + 16, "%s.tmp-XXXXXX", path);
    f->fd = mkstemp(f->tmp);
    if (f->fd < 0) {
        int e = errno;
        release(f);
        return st_fail(ST_ERR_IO, "cannot write '%s': %s", path, strerror(e));
    }
    /* mkstemp makes 0600 files; documents should be as readable as any other
     * file the user saves */
    mode_t mask = umask(0);
    umask(mask);
    fchmod(f->fd, 0666 & ~mask);
    return ST_OK;
}

int st_afile_pwrite(st_afile *f, const void *buf, size_t n, uint64_t offset)
{
    const char *p = buf;
    while (n > 0 && !f->failed) {
        ssize_t w = pwrite(f->fd, p, n, (off_t)offset);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0) {
            f->failed = errno ? errno : EIO;
            break;
        }
        p += w;
        n -= (size_t)w;
        offset += (uint64_t)w;
    }
    if (f->failed)
        return st_fail(ST_ERR_IO, "cannot write '%s': %s", f->path, strerror(f->failed));
    return ST_OK;
}

int st_afile_write(st_afile *f, const void *buf, size_t n)
{
    off_t at = lseek(f->fd, 0, SEEK_CUR);
    if (at < 0)
        return st_fail(ST_ERR_IO, "cannot write '%s': %s", f->path, strerror(errno));
    int rc = st_afile_pwrite(f, buf, n, (uint64_t)at);
    if (rc == ST_OK)
        lseek(f->fd, at + (off_t)n, SEEK_SET);
    return rc;
}

void st_afile_abort(st_afile *f)
{
    if (f->fd >= 0)
        close(f->fd);
    if (f->tmp)
        unlink(f->tmp);
    release(f);
}

int st_afile_commit_checked(st_afile *f, int (*check)(const char *tmp, void *user), void *user)
{
    if (f->failed) {
        int rc = st_fail(ST_ERR_IO, "cannot write '%s': %s", f->path, strerror(f->failed));
        st_afile_abort(f);
        return rc;
    }
    int e = 0;
    if (fsync(f->fd) != 0)
        e = errno;
    if (close(f->fd) != 0 && !e)
        e = errno;
    f->fd = -1;
    if (e) {
        int rc = st_fail(ST_ERR_IO, "cannot write '%s': %s", f->path, strerror(e));
        st_afile_abort(f);
        return rc;
    }
    if (check) {
        int rc = check(f->tmp, user);
        if (rc) {
            char why[512];
            snprintf(why, sizeof why, "%s", st_error_detail());
            rc = st_fail(rc, "cannot write '%s': %s; the old file is unchanged", f->path, why);
            st_afile_abort(f);
            return rc;
        }
    }
    if (rename(f->tmp, f->path) != 0) {
        int rc = st_fail(ST_ERR_IO, "cannot write '%s': %s", f->path, strerror(errno));
        st_afile_abort(f);
        return rc;
    }
    int dfd = open(f->dir, O_RDONLY | O_DIRECTORY);
    if (dfd >= 0) {
        fsync(dfd);
        close(dfd);
    }
    release(f);
    return ST_OK;
}

int st_afile_commit(st_afile *f) { return st_afile_commit_checked(f, NULL, NULL); }

int st_afile_can_write(const char *path)
{
    st_afile f;
    int rc = st_afile_open(&f, path);
    if (!rc)
        st_afile_abort(&f);
    return rc;
}

int st_check_input(const char *path)
{
    struct stat sb;
    if (stat(path, &sb) != 0)
        return st_fail(ST_ERR_NOFILE, "cannot read '%s': %s", path,
                       errno == ENOENT ? "no such file" : strerror(errno));
    if (!S_ISREG(sb.st_mode))
        return st_fail(ST_ERR_FORMAT, "cannot read '%s': not a regular file", path);
    return ST_OK;
}
