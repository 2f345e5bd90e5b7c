/* headless.h: GL 3.3 core contexts without a window, for the headless commands
 * and the GL tests.
 *
 *   osmesa  Mesa's off-screen renderer (llvmpipe on the CPU); the default.
 *   egl     EGL without a display: the device platform (a real GPU) or Mesa's
 *           surfaceless platform.
 * `backend` NULL means $STRATA_GL, else osmesa. The context is made current
 * on creation. Errors: ST_ERR_ARG (unknown backend), ST_ERR_UNSUPPORTED (the
 * backend cannot give a GL 3.3 core context here), with a detail saying why.
 */
#ifndef ST_HEADLESS_H
#define ST_HEADLESS_H

#include "gpu/context.h"

int st_headless_create(const char *backend, st_gl_context *out);

#endif
