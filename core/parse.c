#include "parse.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>

bool st_parse_float_in(const char *s, float lo, float hi, bool lo_open, float *out)
{
    char *end;
    errno = 0;
    float f = strtof(s, &end);
    if (errno || end == s || *end || !isfinite(f) || f < lo || f > hi || (lo_open && f == lo))
        return false;
    *out = f;
    return true;
}

bool st_parse_int_in(const char *s, long lo, long hi, long *out)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (errno || end == s || *end || v < lo || v > hi)
        return false;
    *out = v;
    return true;
}
