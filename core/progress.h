/* progress.h: long work says how far it has come.
 *
 * Code that may take over a second (reading and writing big files, building
 * pyramids, uploading them) reports stages: st_progress_begin names one,
 * st_progress_step says what fraction of it is done, st_progress_end closes
 * it. The front end installs one hook that shows them (the terminal for
 * commands, the window for the editor); with no hook they cost a branch.
 * Stages do not nest: a stage begun inside another is reported as its own.
 * Not thread-safe: report from the thread that began the stage.
 */
#ifndef ST_PROGRESS_H
#define ST_PROGRESS_H

#include <stdbool.h>

typedef enum st_progress_event {
    ST_PROGRESS_BEGIN, /* `what` started; done is 0 */
    ST_PROGRESS_STEP,  /* done in (0, 1) of `what` */
    ST_PROGRESS_END,   /* `what` finished (done 1) or failed (done < 0) */
} st_progress_event;

/* `seconds` is the time since the stage began. */
typedef void (*st_progress_fn)(void *user, st_progress_event ev, const char *what, double done,
                               double seconds);

/* Installs the hook (NULL removes it). */
void st_progress_hook(st_progress_fn fn, void *user);
/* The hook installed now (NULL if none), for a front end that chains to it. */
void st_progress_current(st_progress_fn *fn, void **user);

/* printf-style stage name, at most 160 bytes. */
void st_progress_begin(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
void st_progress_step(double done);
/* ok false: the stage failed. */
void st_progress_end(int ok);

/* Whether a hook is installed: work done only so that a stage's time is
 * true (waiting for the GPU, say) is skipped without one. */
bool st_progress_shown(void);

/* Seconds on the monotonic clock. */
double st_seconds(void);

#endif
