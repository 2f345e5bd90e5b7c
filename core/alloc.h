/* alloc.h: every heap allocation of strata's own code goes through here.
 *
 * st_malloc, st_calloc, st_realloc and st_strdup behave as their C library
 * namesakes; memory they return is released with free(). They exist so that
 * a build with the CMake option STRATA_ALLOC_FAIL can make any one
 * allocation fail on purpose, as dav1d's allocation-failure fuzzer does:
 * st_alloc_fail_at(n) makes the n-th allocation from that call on return
 * NULL (once), and tests then check that every failure is reported, leaks
 * nothing, and leaves maps and files unchanged or wholly new. OpenEXR's
 * allocations are routed here too; stb's and the GL driver's are not.
 * The counter is atomic (big files are read and written on several threads),
 * but which thread meets the n-th allocation there is not fixed: the
 * injection tests use maps small enough to be read on one.
 * Allocations of 64 MiB or more ask the kernel for transparent huge pages,
 * and are refused (NULL) when they do not fit in st_memory_free(): the
 * kernel would grant them and then stop the process when their pages are
 * touched, where a refusal is an error the caller reports.
 */
#ifndef ST_ALLOC_H
#define ST_ALLOC_H

#include <stddef.h>

void *st_malloc(size_t n);
void *st_calloc(size_t count, size_t size);
void *st_realloc(void *p, size_t n);
char *st_strdup(const char *s);

/* Buffers of this many bytes or more are big: they ask for huge pages,
 * and are checked against free memory before they are made. */
#define ST_BIG_BYTES ((size_t)64 << 20)

/* Memory free for strata, in bytes: the system's estimate of what can be
 * allocated without swapping (MemAvailable) less a reserve of 256 MiB for
 * everything else, or STRATA_MEMORY_FREE_MIB mebibytes where that is set
 * and less (for tests, and to try what a smaller machine would refuse:
 * every check compares its own request with it, so it is not a budget
 * for all of strata's memory); SIZE_MAX where neither is known. Read anew
 * on every call. */
size_t st_memory_free(void);
/* ST_OK when `bytes` more fit in st_memory_free(); else ST_ERR_NOMEM with
 * the detail "<what> needs 9.3 GiB of memory, and 6.4 GiB is free". */
int st_memory_check(size_t bytes, const char *what);
/* The error of an allocation of `bytes` for `what` that failed: the
 * detail of st_memory_check where it did not fit in free memory, else "out
 * of memory for <what>". Returns ST_ERR_NOMEM. */
int st_memory_fail(size_t bytes, const char *what);
/* `bytes` in words: "512 KiB", "81.0 MiB", "9.31 GiB". */
void st_memory_words(size_t bytes, char *out, size_t n);

/* n >= 1: the n-th allocation from now fails, and the count starts again;
 * 0: nothing fails from now (the count and st_alloc_failed stay). Does
 * nothing unless the build has STRATA_ALLOC_FAIL. */
void st_alloc_fail_at(long n);
/* Allocations made since the last st_alloc_fail_at(n >= 1) (0 without the
 * option). */
long st_alloc_count(void);
/* Whether the injected failure has happened since then. */
int st_alloc_failed(void);

#endif
