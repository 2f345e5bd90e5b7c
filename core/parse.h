/* parse.h: the one strict number parser of strata, for command-line values,
 * brush presets and stroke scripts alike.
 *
 * A value is accepted only when the whole string is one finite number in
 * range: no trailing text, no NaN or infinity, no overflow. Pure functions;
 * thread-safe (errno aside).
 */
#ifndef ST_PARSE_H
#define ST_PARSE_H

#include <stdbool.h>

/* A float in [lo, hi], or (lo, hi] when `lo_open`. */
bool st_parse_float_in(const char *s, float lo, float hi, bool lo_open, float *out);

/* A decimal integer in [lo, hi]. */
bool st_parse_int_in(const char *s, long lo, long hi, long *out);

#endif
