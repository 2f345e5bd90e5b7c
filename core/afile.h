/* afile.h: atomic file replacement.
 *
 * Every file strata writes goes through here: the bytes go to a temporary
 * file in the target's directory, which is flushed to disk (fsync), read
 * back and compared with what was meant (where the writer gives a check),
 * and then renamed over the target, and the directory is flushed. A failure at any step
 * removes the temporary file and leaves the old target untouched, so a crash
 * or a full disk never leaves a half-written file under the real name.
 *
 * One st_afile per file being written; not shared between threads. Beside
 * it, the check a reader makes of a file before it opens it.
 */
#ifndef ST_AFILE_H
#define ST_AFILE_H

#include <stddef.h>
#include <stdint.h>

typedef struct st_afile {
    int fd;
    int failed; /* a write failed: commit will refuse */
    char *path;
    char *tmp;
    char *dir; /* the target's directory, flushed after the rename */
} st_afile;

/* Checks that `path` is an existing regular file before a reader opens it.
 * Errors: ST_ERR_NOFILE (missing or unreachable), ST_ERR_FORMAT (a directory
 * or device). */
int st_check_input(const char *path);

/* Creates the temporary file next to `path`. Errors: ST_ERR_IO (the detail
 * names the directory and the reason), ST_ERR_NOMEM. On error nothing is left
 * on disk and `f` needs no cleanup. */
int st_afile_open(st_afile *f, const char *path);

/* Appends bytes. Errors: ST_ERR_IO (e.g. a full disk). */
int st_afile_write(st_afile *f, const void *buf, size_t n);

/* Writes at an absolute offset (for writers that seek). Errors: ST_ERR_IO. */
int st_afile_pwrite(st_afile *f, const void *buf, size_t n, uint64_t offset);

/* Flushes, closes and renames over the target. On any failure the temporary
 * file is removed and the target is unchanged. Always releases `f`. */
int st_afile_commit(st_afile *f);

/* The same, with a check between the flush and the rename: `check` reads the
 * finished temporary file (its path is `tmp`) and returns ST_OK when it holds
 * what was meant to be written. A failed check is the save's error (its
 * detail says why, and that the old file is unchanged). */
int st_afile_commit_checked(st_afile *f, int (*check)(const char *tmp, void *user), void *user);

/* Whether `path` can be written, found before any work: makes the temporary
 * file a write would make, then removes it. Errors as st_afile_open. */
int st_afile_can_write(const char *path);

/* Abandons the write: closes and removes the temporary file. Safe to call on a
 * released or zeroed st_afile. */
void st_afile_abort(st_afile *f);

#endif
