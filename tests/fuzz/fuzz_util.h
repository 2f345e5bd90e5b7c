/* fuzz_util.h: helpers for the fuzz targets. */
#ifndef ST_FUZZ_UTIL_H
#define ST_FUZZ_UTIL_H

#include <stddef.h>
#include <stdint.h>

/* Writes the input to a per-process temporary file with the given extension
 * and returns its path (static), or NULL. The file is removed when the next
 * input is written, and at exit. */
const char *fuzz_write_temp(const uint8_t *data, size_t size, const char *ext);

/* A NUL-terminated copy of the input (caller frees), or NULL. */
char *fuzz_text(const uint8_t *data, size_t size);

#endif
