/* shader.h: the GLSL 330 core shaders of shaders/, embedded at build time.
 *
 * With $STRATA_SHADER_DIR set, sources are read from that folder instead, so
 * shaders can be edited without rebuilding. A compile or link failure is an
 * ST_ERR_UNSUPPORTED whose detail names the file and carries the driver's log.
 * Needs a current GL context; not thread-safe.
 */
#ifndef ST_GPU_SHADER_H
#define ST_GPU_SHADER_H

#include <stdbool.h>

typedef struct st_embedded_shader {
    const char *name;
    const char *source;
} st_embedded_shader;

/* The generated table, terminated by {NULL, NULL}. */
extern const st_embedded_shader st_embedded_shaders[];

/* Builds a program from a vertex and a fragment shader of shaders/, with
 * `defines` (may be NULL) inserted after the #version line. A shader may be
 * several files joined by '+' ("search.glsl+render.frag"), concatenated in
 * that order. Returns the program name in *out. */
int st_shader_program(const char *vert, const char *frag, const char *defines, unsigned *out);

/* The whole source a shader compiles from, as one malloc'ed string: the
 * "#version 330 core" line, the constants shared with the C code, `defines`
 * (may be NULL), then the files of `names` ('+'-joined) without their own
 * #version lines. Needs no GL context. Errors: ST_ERR_NOFILE, ST_ERR_NOMEM. */
int st_shader_source(const char *names, const char *defines, char **out);

/* Writes `src` (a vertex or fragment shader made from `names`) into folder
 * `dir` as NAMES-HASH.vert or .frag, the hash being of the text, unless a
 * file of that name is there: for a strict compiler's check. Every shader
 * compiled is written so where $STRATA_SHADER_DUMP names a folder. Errors
 * are ignored (a check of the folder finds what is missing). */
void st_shader_write(const char *dir, const char *names, bool vertex, const char *src);

#endif
