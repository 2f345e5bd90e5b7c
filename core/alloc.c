#define _DEFAULT_SOURCE /* madvise */
#include "alloc.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>

#include "result.h"

#ifdef STRATA_ALLOC_FAIL
#include <stdatomic.h>

/* atomic: big files are read and written on several threads */
static atomic_long fail_at, count;
static atomic_int failed;

static int inject(void)
{
    long n = atomic_fetch_add(&count, 1) + 1;
    long at = atomic_load(&fail_at);
    if (at && n == at) {
        atomic_store(&failed, 1);
        return 1;
    }
    return 0;
}

void st_alloc_fail_at(long n)
{
    fail_at = n;
    if (n > 0) {
        count = 0;
        failed = 0;
    }
}

long st_alloc_count(void) { return count; }
int st_alloc_failed(void) { return failed; }
#else
static int inject(void) { return 0; }
void st_alloc_fail_at(long n) { (void)n; }
long st_alloc_count(void) { return 0; }
int st_alloc_failed(void) { return 0; }
#endif

/* Big buffers (maps, images, pyramid levels) ask for transparent huge
 * pages: where the kernel pays for every page touched the first time (on
 * virtual machines, markedly), a 4 KiB page per fault makes filling a
 * 1 GiB map take seconds. Advice only: it changes no content. */

static void *advise_big(void *p, size_t n)
{
#ifdef MADV_HUGEPAGE
    if (p && n >= ST_BIG_BYTES) {
        const uintptr_t huge = (uintptr_t)2 << 20;
        uintptr_t a = ((uintptr_t)p + huge - 1) & ~(huge - 1), e = ((uintptr_t)p + n) & ~(huge - 1);
        if (e > a)
            madvise((void *)a, e - a, MADV_HUGEPAGE);
    }
#else
    (void)n;
#endif
    return p;
}

#define RESERVE_BYTES ((size_t)256 << 20)

/* MemAvailable in bytes, or SIZE_MAX where /proc/meminfo does not say. */
static size_t mem_available(void)
{
    FILE *f = fopen("/proc/meminfo", "r");
    if (!f)
        return SIZE_MAX;
    char line[256];
    size_t kib = SIZE_MAX;
    while (fgets(line, sizeof line, f)) {
        unsigned long long v;
        if (sscanf(line, "MemAvailable: %llu kB", &v) == 1) {
            kib = (size_t)v;
            break;
        }
    }
    fclose(f);
    return kib == SIZE_MAX ? SIZE_MAX : kib * 1024;
}

size_t st_memory_free(void)
{
    size_t free_ = mem_available();
    if (free_ != SIZE_MAX)
        free_ = free_ > RESERVE_BYTES ? free_ - RESERVE_BYTES : 0;
    const char *cap = getenv("STRATA_MEMORY_FREE_MIB");
    char *end;
    unsigned long long mib = cap && *cap ? strtoull(cap, &end, 10) : 0;
    if (cap && *cap && !*end && mib < (SIZE_MAX >> 20) && ((size_t)mib << 20) < free_)
        free_ = (size_t)mib << 20;
    return free_;
}

void st_memory_words(size_t bytes, char *out, size_t n)
{
    double b = (double)bytes;
    if (bytes >= (size_t)1 << 30)
        snprintf(out, n, "%.2f GiB", b / (double)(1u << 30));
    else if (bytes >= (size_t)1 << 20)
        snprintf(out, n, "%.1f MiB", b / (double)(1u << 20));
    else
        snprintf(out, n, "%zu KiB", (bytes + 1023) / 1024);
}

int st_memory_check(size_t bytes, const char *what)
{
    size_t free_ = st_memory_free();
    if (bytes <= free_)
        return ST_OK;
    char need[32], have[32];
    st_memory_words(bytes, need, sizeof need);
    st_memory_words(free_, have, sizeof have);
    return st_fail(ST_ERR_NOMEM, "%s needs %s of memory, and %s is free", what, need, have);
}

int st_memory_fail(size_t bytes, const char *what)
{
    if (bytes >= ST_BIG_BYTES && st_memory_check(bytes, what))
        return ST_ERR_NOMEM;
    return st_fail(ST_ERR_NOMEM, "out of memory for %s", what);
}

/* A big allocation that would not fit is refused before the kernel grants it. */
static int refuse(size_t n) { return n >= ST_BIG_BYTES && n > st_memory_free(); }

void *st_malloc(size_t n) { return inject() || refuse(n) ? NULL : advise_big(malloc(n), n); }
void *st_calloc(size_t count_, size_t size)
{
    if (inject() || (size && count_ > SIZE_MAX / size) || refuse(count_ * size))
        return NULL;
    void *p = calloc(count_, size);
    return p ? advise_big(p, count_ * size) : NULL;
}
void *st_realloc(void *p, size_t n) { return inject() || refuse(n) ? NULL : realloc(p, n); }

char *st_strdup(const char *s)
{
    size_t n = strlen(s) + 1;
    char *c = st_malloc(n);
    if (c)
        memcpy(c, s, n);
    return c;
}
