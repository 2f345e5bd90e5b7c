#define _POSIX_C_SOURCE 200809L
#include "progress.h"

#include <stdarg.h>
#include <stdio.h>
#include <time.h>

static st_progress_fn hook;
static void *hook_user;
static char stage[160];
static double stage_t0;
static int open_stage;

void st_progress_hook(st_progress_fn fn, void *user)
{
    hook = fn;
    hook_user = user;
}

void st_progress_current(st_progress_fn *fn, void **user)
{
    *fn = hook;
    *user = hook_user;
}

bool st_progress_shown(void) { return hook != NULL; }

double st_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void st_progress_begin(const char *fmt, ...)
{
    if (!hook)
        return;
    if (open_stage)
        st_progress_end(1);
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(stage, sizeof stage, fmt, ap);
    va_end(ap);
    stage_t0 = st_seconds();
    open_stage = 1;
    hook(hook_user, ST_PROGRESS_BEGIN, stage, 0.0, 0.0);
}

void st_progress_step(double done)
{
    if (!hook || !open_stage)
        return;
    hook(hook_user, ST_PROGRESS_STEP, stage, done < 0.0 ? 0.0 : done > 1.0 ? 1.0 : done,
         st_seconds() - stage_t0);
}

void st_progress_end(int ok)
{
    if (!hook || !open_stage)
        return;
    open_stage = 0;
    hook(hook_user, ST_PROGRESS_END, stage, ok ? 1.0 : -1.0, st_seconds() - stage_t0);
}
