/* context.h: the GL context interface the GPU code uses.
 *
 * The core never creates a GL context. Whoever owns one (the GLFW window of
 * the editor, or an OSMesa or EGL headless context from glue/headless.h) fills
 * this small table, and the GPU code only ever makes it current and asks it for
 * function addresses. The table does not own the context: destroy is called by
 * the owner through st_gl_context_destroy.
 */
#ifndef ST_GPU_CONTEXT_H
#define ST_GPU_CONTEXT_H

typedef void (*st_gl_proc)(void);

typedef struct st_gl_context {
    const char *backend; /* "osmesa", "egl", "glfw" */
    void *impl;
    /* Returns 0 on success. */
    int (*make_current)(void *impl);
    st_gl_proc (*get_proc)(void *impl, const char *name);
    void (*destroy)(void *impl);
} st_gl_context;

/* Calls the owner's destroy and clears the table; accepts a zeroed table. */
void st_gl_context_destroy(st_gl_context *c);

#endif
