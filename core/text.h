/* text.h: a growing string that printf-style pieces are appended to, for
 * the text files and attributes strata makes (uniform lists, READMEs, the
 * GeoTIFF tags' text form).
 *
 * A caller-owned value: start from {0}, append, then use t.s (NULL while
 * nothing was added) and free it. A failed growth sets `failed` and keeps
 * what was there; later appends do nothing. Not thread-safe per value. */
#ifndef ST_TEXT_H
#define ST_TEXT_H

#include <stdbool.h>
#include <stddef.h>

typedef struct st_text {
    char *s;
    size_t n, cap; /* n characters before the terminating NUL */
    bool failed;
} st_text;

void st_text_add(st_text *t, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

#endif
