/* result.h: the one result code of strata, and the last error's detail.
 *
 * Every fallible core function returns ST_OK (0) or a negative st_result.
 * Failures of OpenEXR, stb, libpng and the C library are mapped to these codes
 * at the boundary where they happen. Only programmer errors assert.
 *
 * The detail line (st_error_detail) says what failed in words a user can act
 * on: it names the file, the texel or the argument. Each thread has its own
 * (thread-local storage): a failure on one thread never rewrites the detail
 * another is reading. Code that fails on worker threads hands the detail to
 * the thread that waits for them (io_exr.c's chunk walks do).
 */
#ifndef ST_RESULT_H
#define ST_RESULT_H

/* X(NAME, value, message): one list makes both the enum and st_result_str(). */
#define ST_RESULT_LIST(X)                                         \
    X(OK, 0, "success")                                           \
    X(ERR_ARG, -1, "bad argument")                                \
    X(ERR_NOMEM, -2, "out of memory")                             \
    X(ERR_IO, -3, "input/output error")                           \
    X(ERR_NOFILE, -4, "file not found")                           \
    X(ERR_FORMAT, -5, "unreadable or unsupported file")           \
    X(ERR_LIMIT, -6, "size over the limit")                       \
    X(ERR_VALUE, -7, "NaN or infinite value")                     \
    X(ERR_NONCANONICAL, -8, "texel not in canonical form")        \
    X(ERR_UNSUPPORTED, -9, "not supported in this build")

typedef enum st_result {
#define ST_RESULT_ENUM(name, value, msg) ST_##name = value,
    ST_RESULT_LIST(ST_RESULT_ENUM)
#undef ST_RESULT_ENUM
} st_result;

/* The fixed message of a code; never NULL. */
const char *st_result_str(int result);

/* Records a detail line for the failure in progress and returns `result`, so
 * that a failing path reads `return st_fail(ST_ERR_IO, "cannot write '%s'", p);`.
 * A later st_fail() replaces the detail. */
int st_fail(int result, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* The detail of this thread's last st_fail(), or "" if none. Valid until its
 * next call. */
const char *st_error_detail(void);
/* "a" or "an", as English reads the number n after it: "an 8192x8192
 * map", "an 11x5 map", "a 16384x16384 map". */
const char *st_a(long long n);
void st_error_clear(void);

#endif
