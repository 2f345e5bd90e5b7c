/* glfw_context.h: the GPU code on a GLFW window's GL context (the editor's).
 *
 * The window's owner keeps it: the table only makes the context current and
 * looks functions up through GLFW, and its destroy does nothing.
 */
#ifndef ST_GLFW_CONTEXT_H
#define ST_GLFW_CONTEXT_H

#include "gpu/context.h"

typedef struct GLFWwindow GLFWwindow;

/* Fills `out` for `win`, whose context must be OpenGL 3.3 core or later. */
void st_glfw_context_wrap(GLFWwindow *win, st_gl_context *out);

/* Creates a window with a GL 3.3 core context (hidden when !visible), after
 * glfwInit. Errors: ST_ERR_UNSUPPORTED with GLFW's reason. */
int st_glfw_window_create(int w, int h, const char *title, int visible, GLFWwindow **out);

#endif
