/* glsl_sources DIR: writes every shader source strata compiles, in every
 * variant of its #defines, into DIR (as a strict compiler then checks
 * them, tests/test_glsl.sh): the GPU half's programs (st_gpu_each_program),
 * the editor's panel, and the engine export's shaders as it assembles them
 * (search.glsl, normals.glsl and render.frag without pages.glsl). */
#include <stdio.h>
#include <stdlib.h>

#include "gpu/gpu.h"
#include "gpu/shader.h"
#include "result.h"

static int failed;

static void write_one(const char *dir, const char *names, bool vertex, const char *defines)
{
    char *src = NULL;
    if (st_shader_source(names, defines, &src)) {
        fprintf(stderr, "glsl_sources: %s: %s\n", names, st_error_detail());
        failed = 1;
        return;
    }
    st_shader_write(dir, names, vertex, src);
    free(src);
}

static void each(const char *vert, const char *frag, const char *defines, void *user)
{
    write_one(user, vert, true, defines);
    write_one(user, frag, false, defines);
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: glsl_sources DIR\n");
        return 2;
    }
    st_gpu_each_program(each, argv[1]);
    each("ui.vert", "ui.frag", NULL, argv[1]);
    return failed;
}
