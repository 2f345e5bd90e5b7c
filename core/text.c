#include "text.h"

#include <stdarg.h>
#include <stdio.h>

#include "alloc.h"

void st_text_add(st_text *t, const char *fmt, ...)
{
    while (!t->failed) {
        va_list ap;
        va_start(ap, fmt);
        size_t room = t->cap - t->n;
        int k = t->s ? vsnprintf(t->s + t->n, room, fmt, ap) : -1;
        va_end(ap);
        if (k >= 0 && (size_t)k < room) {
            t->n += (size_t)k;
            return;
        }
        if (k < 0 && t->s) {
            t->failed = true; /* an encoding error */
            return;
        }
        size_t cap = t->cap ? t->cap * 2 : 256;
        while (k >= 0 && cap < t->n + (size_t)k + 1)
            cap *= 2;
        char *s = st_realloc(t->s, cap);
        if (!s) {
            t->failed = true;
            return;
        }
        if (!t->s)
            s[0] = '\0';
        t->s = s;
        t->cap = cap;
    }
}
