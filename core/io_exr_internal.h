/* io_exr_internal.h: what the EXR reader (io_exr.c) and writer
 * (io_exr_write.c) share, and nobody else sees: the library's last message,
 * the hand-over of a worker thread's failure, and the threads of a chunk
 * walk.
 */
#ifndef ST_IO_EXR_INTERNAL_H
#define ST_IO_EXR_INTERNAL_H

#include <openexr.h>
#include <stddef.h>

/* OpenEXR reports errors through a callback (st_exr_on_error, every
 * context's); the last message is kept so the user sees the library's
 * reason next to ours. Each thread has its own: the chunk walks are
 * threaded, and hand their workers' message, with their error detail,
 * back to the thread that asked for them (st_exr_take_failure). */
#define ST_EXR_MSG 256
extern _Thread_local char st_exr_msg[ST_EXR_MSG];
void st_exr_on_error(exr_const_context_t ctxt, exr_result_t code, const char *msg);

/* What a worker thread knew of its failure: the library's message and the
 * error detail (result.h), both its thread's own. */
typedef struct st_exr_failure {
    char msg[ST_EXR_MSG];
    char detail[512];
} st_exr_failure;

/* Keeps this thread's message and detail in f (on the worker). */
void st_exr_keep_failure(st_exr_failure *f);
/* Makes what a worker knew of its failure this thread's (on the waiter). */
void st_exr_take_failure(const st_exr_failure *f);

#define ST_EXR_THREADS 8 /* the most threads a walk uses */

/* Threads for a walk of n chunks over w x h texels: one for small images;
 * for big ones the number st_exr_set_threads asked for, or the processors
 * online, at most ST_EXR_THREADS and at most one per chunk. */
int st_exr_walk_threads(int n, int w, int h);
/* Runs fn on workers [0, nt) of an array of `size`-byte workers: worker 0
 * on the calling thread, the others on threads of their own, and returns
 * when all are done. The workers take their work from a shared counter, so
 * worker 0 also does what a thread that failed to start leaves. */
void st_exr_run_workers(void *(*fn)(void *), void *workers, size_t size, int nt);

#endif
