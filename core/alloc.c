#include "alloc.h"

#include <stdlib.h>
#include <string.h>

#ifdef STRATA_ALLOC_FAIL
static long fail_at, count;
static int failed;

static int inject(void)
{
    count++;
    if (fail_at && count == fail_at) {
        failed = 1;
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

void *st_malloc(size_t n) { return inject() ? NULL : malloc(n); }
void *st_calloc(size_t count_, size_t size) { return inject() ? NULL : calloc(count_, size); }
void *st_realloc(void *p, size_t n) { return inject() ? NULL : realloc(p, n); }

char *st_strdup(const char *s)
{
    size_t n = strlen(s) + 1;
    char *c = st_malloc(n);
    if (c)
        memcpy(c, s, n);
    return c;
}
