#include "result.h"

#include <stdarg.h>
#include <stdio.h>

static char detail[512];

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
