#include "glfw_context.h"

#include <GLFW/glfw3.h>
#include <string.h>

#include "result.h"

static int glfw_current(void *impl)
{
    glfwMakeContextCurrent(impl);
    return glfwGetCurrentContext() == impl ? 0 : -1;
}

static st_gl_proc glfw_proc(void *impl, const char *name)
{
    (void)impl;
    return (st_gl_proc)glfwGetProcAddress(name);
}

void st_glfw_context_wrap(GLFWwindow *win, st_gl_context *out)
{
    *out = (st_gl_context){"glfw", win, glfw_current, glfw_proc, NULL};
}

int st_glfw_window_create(int w, int h, const char *title, int visible, GLFWwindow **out)
{
    glfwDefaultWindowHints();
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    glfwWindowHint(GLFW_VISIBLE, visible ? GLFW_TRUE : GLFW_FALSE);
    *out = glfwCreateWindow(w, h, title, NULL, NULL);
    if (!*out) {
        const char *why = NULL;
        glfwGetError(&why);
        return st_fail(ST_ERR_UNSUPPORTED, "no window with OpenGL 3.3 core: %s",
                       why ? why : "GLFW gave no reason");
    }
    glfwMakeContextCurrent(*out);
    return ST_OK;
}
