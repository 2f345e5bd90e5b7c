#include "result.h"

#include <stdarg.h>
#include <stdio.h>

/* each thread has its own: a failure on one never rewrites another's */
static _Thread_local char detail[512];

const char *st_result_str(int result)
{
    switch (result) {
#define ST_RESULT_CASE(name, value, msg) \
    case value:                          \
        return msg;
        ST_RESULT_LIST(ST_RESULT_CASE)
#undef ST_RESULT_CASE
    }
    return "unknown error";
}

int st_fail(int result, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(detail, sizeof detail, fmt, ap);
    va_end(ap);
    return result;
}

const char *st_error_detail(void) { return detail; }

void st_error_clear(void) { detail[0] = '\0'; }

const char *st_a(long long n)
{
    if (n < 0)
        return "a";
    while (n >= 1000)
        n /= 1000; /* the words begin with the leading group: "eleven thousand" */
    long long lead = n;
    while (lead >= 10)
        lead /= 10;
    return lead == 8 || n == 11 || n == 18 ? "an" : "a";
}
