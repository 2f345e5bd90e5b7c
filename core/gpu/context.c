#include "gpu/context.h"

#include <string.h>

void st_gl_context_destroy(st_gl_context *c)
{
    if (!c)
        return;
    if (c->destroy && c->impl)
        c->destroy(c->impl);
    memset(c, 0, sizeof *c);
}
