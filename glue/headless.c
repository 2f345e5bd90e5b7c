#include "headless.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/osmesa.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

#include "result.h"

/* ---- OSMesa ---- */

typedef struct osm {
    OSMesaContext ctx;
    unsigned char buf[16 * 16 * 4]; /* the context renders into FBOs; this only backs it */
} osm;

static int osm_current(void *impl)
{
    osm *o = impl;
    return OSMesaMakeCurrent(o->ctx, o->buf, GL_UNSIGNED_BYTE, 16, 16) ? 0 : -1;
}

static st_gl_proc osm_proc(void *impl, const char *name)
{
    (void)impl;
    return (st_gl_proc)OSMesaGetProcAddress(name);
}

static void osm_destroy(void *impl)
{
    osm *o = impl;
    if (o->ctx)
        OSMesaDestroyContext(o->ctx);
    free(o);
}

static int create_osmesa(st_gl_context *out)
{
    static const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 0,
                                  OSMESA_STENCIL_BITS, 0, OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                                  OSMESA_CONTEXT_MAJOR_VERSION, 3, OSMESA_CONTEXT_MINOR_VERSION, 3,
                                  0};
    osm *o = calloc(1, sizeof *o);
    if (!o)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    o->ctx = OSMesaCreateContextAttribs(attribs, NULL);
    if (!o->ctx) {
        free(o);
        return st_fail(ST_ERR_UNSUPPORTED, "OSMesa cannot create a GL 3.3 core context here");
    }
    *out = (st_gl_context){"osmesa", o, osm_current, osm_proc, osm_destroy};
    if (osm_current(o)) {
        st_gl_context_destroy(out);
        return st_fail(ST_ERR_UNSUPPORTED, "OSMesa cannot make its context current");
    }
    return ST_OK;
}

/* ---- EGL ---- */

typedef struct egl {
    EGLDisplay dpy;
    EGLContext ctx;
} egl;

static int egl_current(void *impl)
{
    egl *e = impl;
    return eglMakeCurrent(e->dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, e->ctx) ? 0 : -1;
}

static st_gl_proc egl_proc(void *impl, const char *name)
{
    (void)impl;
    return (st_gl_proc)eglGetProcAddress(name);
}

static void egl_destroy(void *impl)
{
    egl *e = impl;
    if (e->dpy != EGL_NO_DISPLAY) {
        eglMakeCurrent(e->dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        if (e->ctx != EGL_NO_CONTEXT)
            eglDestroyContext(e->dpy, e->ctx);
        eglTerminate(e->dpy);
    }
    free(e);
}

static bool has_ext(const char *list, const char *ext)
{
    size_t n = strlen(ext);
    for (const char *p = list; p && (p = strstr(p, ext)); p += n)
        if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0'))
            return true;
    return false;
}

/* A display without a window system: the first GPU device when the driver
 * lists devices, else Mesa's surfaceless platform. */
static EGLDisplay open_display(void)
{
    const char *client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    PFNEGLGETPLATFORMDISPLAYEXTPROC get_display =
        (PFNEGLGETPLATFORMDISPLAYEXTPROC)eglGetProcAddress("eglGetPlatformDisplayEXT");
    if (!get_display)
        return EGL_NO_DISPLAY;
    if (has_ext(client, "EGL_EXT_platform_device")) {
        PFNEGLQUERYDEVICESEXTPROC query =
            (PFNEGLQUERYDEVICESEXTPROC)eglGetProcAddress("eglQueryDevicesEXT");
        EGLDeviceEXT devs[8];
        EGLint n = 0;
        if (query && query(8, devs, &n) && n > 0) {
            for (EGLint i = 0; i < n; i++) {
                EGLDisplay d = get_display(EGL_PLATFORM_DEVICE_EXT, devs[i], NULL);
                if (d != EGL_NO_DISPLAY && eglInitialize(d, NULL, NULL))
                    return d;
            }
        }
    }
    if (has_ext(client, "EGL_MESA_platform_surfaceless")) {
        EGLDisplay d = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, NULL);
        if (d != EGL_NO_DISPLAY && eglInitialize(d, NULL, NULL))
            return d;
    }
    return EGL_NO_DISPLAY;
}

static int create_egl(st_gl_context *out)
{
    egl *e = calloc(1, sizeof *e);
    if (!e)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    e->dpy = open_display();
    e->ctx = EGL_NO_CONTEXT;
    *out = (st_gl_context){"egl", e, egl_current, egl_proc, egl_destroy};
    if (e->dpy == EGL_NO_DISPLAY) {
        st_gl_context_destroy(out);
        return st_fail(ST_ERR_UNSUPPORTED,
                       "EGL has neither a GPU device nor Mesa's surfaceless platform here");
    }
    static const EGLint cfg_attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE,
                                         EGL_PBUFFER_BIT, EGL_NONE};
    static const EGLint ctx_attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 3,
                                         EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                         EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    EGLConfig cfg;
    EGLint n = 0;
    if (!eglBindAPI(EGL_OPENGL_API) || !eglChooseConfig(e->dpy, cfg_attribs, &cfg, 1, &n) ||
        n < 1) {
        /* the surfaceless platform may offer configs without pbuffers */
        static const EGLint any[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
        if (!eglChooseConfig(e->dpy, any, &cfg, 1, &n) || n < 1) {
            st_gl_context_destroy(out);
            return st_fail(ST_ERR_UNSUPPORTED, "EGL offers no desktop OpenGL configuration");
        }
    }
    e->ctx = eglCreateContext(e->dpy, cfg, EGL_NO_CONTEXT, ctx_attribs);
    if (e->ctx == EGL_NO_CONTEXT || egl_current(e)) {
        st_gl_context_destroy(out);
        return st_fail(ST_ERR_UNSUPPORTED, "EGL cannot create a GL 3.3 core context here (0x%x)",
                       (unsigned)eglGetError());
    }
    return ST_OK;
}

int st_headless_create(const char *backend, st_gl_context *out)
{
    memset(out, 0, sizeof *out);
    if (!backend || !*backend)
        backend = getenv("STRATA_GL");
    if (!backend || !*backend)
        backend = "osmesa";
    if (!strcmp(backend, "osmesa"))
        return create_osmesa(out);
    if (!strcmp(backend, "egl"))
        return create_egl(out);
    return st_fail(ST_ERR_ARG, "unknown GL backend '%s' (expected osmesa or egl)", backend);
}
