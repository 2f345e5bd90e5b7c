#define _DEFAULT_SOURCE /* madvise */
#include "alloc.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>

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
#define BIG_BYTES ((size_t)64 << 20)

static void *advise_big(void *p, size_t n)
{
#ifdef MADV_HUGEPAGE
    if (p && n >= BIG_BYTES) {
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

void *st_malloc(size_t n) { return inject() ? NULL : advise_big(malloc(n), n); }
void *st_calloc(size_t count_, size_t size)
{
    if (inject())
        return NULL;
    void *p = calloc(count_, size);
    return p ? advise_big(p, count_ * size) : NULL;
}
void *st_realloc(void *p, size_t n) { return inject() ? NULL : realloc(p, n); }

char *st_strdup(const char *s)
{
    size_t n = strlen(s) + 1;
    char *c = st_malloc(n);
    if (c)
        memcpy(c, s, n);
    return c;
}
