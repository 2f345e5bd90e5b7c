#include "gpu/shader.h"

#include <glad/gl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gpu/gpu_internal.h"
#include "alloc.h"
#include "result.h"
#include "trace.h"

/* Returns a malloc'ed copy of the source of `name`. */
static char *load_source(const char *name)
{
    const char *dir = getenv("STRATA_SHADER_DIR");
    if (dir && *dir) {
        char path[4096];
        snprintf(path, sizeof path, "%s/%s", dir, name);
        FILE *f = fopen(path, "rb");
        if (!f) {
            st_fail(ST_ERR_NOFILE, "cannot read shader '%s' (STRATA_SHADER_DIR)", path);
            return NULL;
        }
        char *buf = st_malloc(1 << 20);
        size_t n = buf ? fread(buf, 1, (1 << 20) - 1, f) : 0;
        fclose(f);
        if (buf)
            buf[n] = '\0';
        return buf;
    }
    for (const st_embedded_shader *s = st_embedded_shaders; s->name; s++)
        if (!strcmp(s->name, name)) {
            char *copy = st_malloc(strlen(s->source) + 1);
            if (copy)
                strcpy(copy, s->source);
            return copy;
        }
    st_fail(ST_ERR_NOFILE, "no shader named '%s' in this build", name);
    return NULL;
}

int st_shader_source(const char *names, const char *defines, char **out)
{
    *out = NULL;
    /* the constants the shaders share with the C code, from the C code */
    char common[256];
    snprintf(common, sizeof common,
             "#define ST_LEVELS %d\n#define ST_METHOD_MAXMIN %d\n#define ST_METHOD_MAXMIN_PAPER %d\n"
             "#define ST_METHOD_MAXMIN_NAIVE %d\n#define ST_METHOD_RELIEF %d\n",
             ST_LEVELS, ST_METHOD_MAXMIN, ST_METHOD_MAXMIN_PAPER, ST_METHOD_MAXMIN_NAIVE,
             ST_METHOD_RELIEF);
    const char *head = "#version 330 core\n";
    if (!defines)
        defines = "";
    char *src[8] = {0};
    const char *body[8];
    size_t len = strlen(head) + strlen(common) + strlen(defines) + 1;
    int k = 0, rc = ST_OK;
    char list[256];
    snprintf(list, sizeof list, "%s", names);
    for (char *name = strtok(list, "+"); name && k < 8; name = strtok(NULL, "+")) {
        if (!(src[k] = load_source(name))) {
            rc = ST_ERR_NOFILE;
            break;
        }
        body[k] = src[k];
        if (!strncmp(src[k], "#version", 8)) { /* each file's own #version line goes */
            const char *nl = strchr(src[k], '\n');
            body[k] = nl ? nl + 1 : src[k] + strlen(src[k]);
        }
        len += strlen(body[k]);
        k++;
    }
    char *all = rc ? NULL : st_malloc(len);
    if (!rc && !all)
        rc = st_fail(ST_ERR_NOMEM, "out of memory");
    if (all) {
        snprintf(all, len, "%s%s%s", head, common, defines);
        for (int i = 0; i < k; i++)
            strcat(all, body[i]);
    }
    for (int i = 0; i < k; i++)
        free(src[i]);
    *out = all;
    return rc;
}

void st_shader_write(const char *dir, const char *names, bool vertex, const char *src)
{
    unsigned h = 2166136261u;
    for (const char *c = src; *c; c++)
        h = (h ^ (unsigned char)*c) * 16777619u;
    char name[256], path[4096];
    snprintf(name, sizeof name, "%s", names);
    for (char *c = name; *c; c++)
        if (*c == '+' || *c == '.')
            *c = '_';
    snprintf(path, sizeof path, "%s/%s-%08x.%s", dir, name, h, vertex ? "vert" : "frag");
    FILE *f = fopen(path, "wx"); /* once: an existing one is the same text */
    if (f) {
        fputs(src, f);
        fclose(f);
    }
}

/* With $STRATA_SHADER_DUMP naming a folder, every source compiled is
 * written there too (tests/test_glsl.sh). */
static void dump(const char *names, GLenum type, const char *src)
{
    const char *dir = getenv("STRATA_SHADER_DUMP");
    if (dir && *dir)
        st_shader_write(dir, names, type == GL_VERTEX_SHADER, src);
}

static int compile(const char *names, GLenum type, const char *defines, GLuint *out)
{
    char *all;
    int rc = st_shader_source(names, defines, &all);
    if (rc)
        return rc;
    dump(names, type, all);
    GLuint sh = glCreateShader(type);
    const char *parts[1] = {all};
    glShaderSource(sh, 1, parts, NULL);
    glCompileShader(sh);
    free(all);
    GLint ok = 0;
    glGetShaderiv(sh, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[2048] = "";
        glGetShaderInfoLog(sh, sizeof log, NULL, log);
        for (char *p = log; *p; p++)
            if (*p == '\n')
                *p = ' ';
        glDeleteShader(sh);
        return st_fail(ST_ERR_UNSUPPORTED, "shader %s does not compile: %s", names, log);
    }
    *out = sh;
    return ST_OK;
}

int st_shader_program(const char *vert, const char *frag, const char *defines, unsigned *out)
{
    GLuint vs = 0, fs = 0;
    int rc = compile(vert, GL_VERTEX_SHADER, defines, &vs);
    if (!rc)
        rc = compile(frag, GL_FRAGMENT_SHADER, defines, &fs);
    if (rc) {
        if (vs)
            glDeleteShader(vs);
        return rc;
    }
    GLuint p = glCreateProgram();
    glAttachShader(p, vs);
    glAttachShader(p, fs);
    glLinkProgram(p);
    glDeleteShader(vs);
    glDeleteShader(fs);
    GLint ok = 0;
    glGetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[2048] = "";
        glGetProgramInfoLog(p, sizeof log, NULL, log);
        for (char *c = log; *c; c++)
            if (*c == '\n')
                *c = ' ';
        glDeleteProgram(p);
        return st_fail(ST_ERR_UNSUPPORTED, "shaders %s + %s do not link: %s", vert, frag, log);
    }
    *out = p;
    return ST_OK;
}
