/* The engine export (strata export --shader glsl): a small GL program of
 * its own, which knows nothing of strata's GPU layer, loads the exported
 * files as the README says, compiles the exported shader, and draws. Its
 * image must match strata's renderer within 1 LSB on 99.9% of pixels. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include <glad/gl.h>

#include "gpu/gpu.h"
#include "headless.h"
#include "io.h"
#include "result.h"
#include "scenes.h"
#include "testutil.h"

static st_gl_context ctx;
static st_gpu *gpu;
static char dir[256];

static char *slurp(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        fail_msg("cannot open %s", path);
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *s = malloc((size_t)n + 1);
    assert_int_equal(fread(s, 1, (size_t)n, f), (size_t)n);
    s[n] = '\0';
    fclose(f);
    return s;
}

static GLuint compile(GLenum type, const char *path)
{
    char *src = slurp(path);
    GLuint sh = glCreateShader(type);
    const char *parts[1] = {src};
    glShaderSource(sh, 1, parts, NULL);
    glCompileShader(sh);
    free(src);
    GLint ok = 0;
    glGetShaderiv(sh, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[2048];
        glGetShaderInfoLog(sh, sizeof log, NULL, log);
        fail_msg("%s does not compile: %s", path, log);
    }
    return sh;
}

/* A float texture from an exported EXR, rows in file order. */
static GLuint load_texture(const char *path)
{
    st_image img;
    if (st_exr_read(path, &img))
        fail_msg("%s", st_error_detail());
    /* EXR stores channels alphabetically; the texture wants R, G, B, A */
    static const char *const order[4] = {"R", "G", "B", "A"};
    float *px = malloc(sizeof(float) * (size_t)img.w * img.h * img.nch);
    for (int c = 0; c < img.nch; c++) {
        int src = -1;
        for (int k = 0; k < img.nch; k++)
            if (!strcmp(img.names[k], order[c]))
                src = k;
        assert_true(src >= 0);
        for (size_t i = 0; i < (size_t)img.w * img.h; i++)
            px[i * img.nch + c] = img.px[i * img.nch + src];
    }
    static const GLenum internal[5] = {0, GL_R32F, GL_RG32F, 0, GL_RGBA32F};
    static const GLenum layout[5] = {0, GL_RED, GL_RG, 0, GL_RGBA};
    assert_true(img.nch == 1 || img.nch == 2 || img.nch == 4);
    GLuint t;
    glGenTextures(1, &t);
    glBindTexture(GL_TEXTURE_2D, t);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexImage2D(GL_TEXTURE_2D, 0, (GLint)internal[img.nch], img.w, img.h, 0, layout[img.nch],
                 GL_FLOAT, px);
    free(px);
    st_image_free(&img);
    return t;
}

/* Sets every uniform of strata_relief.uniforms, loading the samplers'
 * files onto their units. Returns the textures made (up to 8). */
static int set_map_uniforms(GLuint prog, GLuint tex[8])
{
    char path[512];
    snprintf(path, sizeof path, "%s/out/strata_relief.uniforms", dir);
    char *text = slurp(path), *save = NULL;
    int ntex = 0, lines = 0;
    for (char *line = strtok_r(text, "\n", &save); line; line = strtok_r(NULL, "\n", &save)) {
        if (line[0] == '#')
            continue;
        char type[32], name[64];
        int at;
        assert_int_equal(sscanf(line, "%31s %63s %n", type, name, &at), 2);
        const char *v = line + at;
        GLint loc = glGetUniformLocation(prog, name);
        lines++;
        if (!strcmp(type, "sampler2D")) {
            int unit;
            char file[128];
            assert_int_equal(sscanf(v, "%d %127s", &unit, file), 2);
            glUniform1i(loc, unit);
            if (strcmp(file, "-")) {
                snprintf(path, sizeof path, "%s/out/%s", dir, file);
                glActiveTexture(GL_TEXTURE0 + (GLenum)unit);
                tex[ntex++] = load_texture(path);
            }
        } else if (!strcmp(type, "int")) {
            glUniform1i(loc, atoi(v));
        } else if (!strcmp(type, "float")) {
            glUniform1f(loc, strtof(v, NULL));
        } else if (!strcmp(type, "ivec2")) {
            int x, y;
            assert_int_equal(sscanf(v, "%d %d", &x, &y), 2);
            glUniform2i(loc, x, y);
        } else if (!strcmp(type, "vec3") || !strcmp(type, "vec4")) {
            float f[4] = {0};
            char *end = (char *)v;
            for (int i = 0; i < type[3] - '0'; i++)
                f[i] = strtof(end, &end);
            if (type[3] == '3')
                glUniform3f(loc, f[0], f[1], f[2]);
            else
                glUniform4f(loc, f[0], f[1], f[2], f[3]);
        } else if (!strncmp(type, "ivec2[", 6)) {
            int n = atoi(type + 6), vals[64];
            char *end = (char *)v;
            assert_true(n <= 32);
            for (int i = 0; i < 2 * n; i++)
                vals[i] = (int)strtol(end, &end, 10);
            glUniform2iv(loc, n, vals);
        } else {
            fail_msg("unknown uniform type %s", type);
        }
    }
    free(text);
    assert_true(lines > 10);
    return ntex;
}

/* Draws the exported shader as an engine would, into w x h RGBA8 (top row
 * first, like st_gpu_render). */
static unsigned char *engine_draw(const st_map *m, const st_render_params *rp)
{
    char vp[512], fp[512];
    snprintf(vp, sizeof vp, "%s/out/strata_relief.vert", dir);
    snprintf(fp, sizeof fp, "%s/out/strata_relief.frag", dir);
    GLuint prog = glCreateProgram(), vs = compile(GL_VERTEX_SHADER, vp),
           fs = compile(GL_FRAGMENT_SHADER, fp);
    glAttachShader(prog, vs);
    glAttachShader(prog, fs);
    glBindAttribLocation(prog, 0, "a_pos");
    glLinkProgram(prog);
    GLint ok = 0;
    glGetProgramiv(prog, GL_LINK_STATUS, &ok);
    assert_true(ok);
    glUseProgram(prog);
    GLuint tex[8];
    int ntex = set_map_uniforms(prog, tex);
    /* the frame: the camera and light of the render compared against */
    float cam[3], right[3], up[3], fwd[3];
    st_camera_basis(m, rp, cam, right, up, fwd);
    const float deg = 3.14159265f / 180.0f;
    glUniform3fv(glGetUniformLocation(prog, "u_cam"), 1, cam);
    glUniform3fv(glGetUniformLocation(prog, "u_right"), 1, right);
    glUniform3fv(glGetUniformLocation(prog, "u_up"), 1, up);
    glUniform3fv(glGetUniformLocation(prog, "u_fwd"), 1, fwd);
    glUniform3f(glGetUniformLocation(prog, "u_light"),
                cosf(rp->light_el * deg) * cosf(rp->light_az * deg),
                cosf(rp->light_el * deg) * sinf(rp->light_az * deg), sinf(rp->light_el * deg));
    glUniform1f(glGetUniformLocation(prog, "u_tan"), tanf(ST_CAMERA_HALF_FOV_DEG * deg));
    glUniform2f(glGetUniformLocation(prog, "u_size"), (float)rp->width, (float)rp->height);
    glUniform2f(glGetUniformLocation(prog, "u_res"), (float)rp->width, (float)rp->height);
    glUniform2f(glGetUniformLocation(prog, "u_origin"), 0.0f, 0.0f);
    /* a colour target and two triangles over it */
    GLuint fbo, rb, vao, vbo;
    glGenFramebuffers(1, &fbo);
    glGenRenderbuffers(1, &rb);
    glBindRenderbuffer(GL_RENDERBUFFER, rb);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, rp->width, rp->height);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb);
    assert_int_equal(glCheckFramebufferStatus(GL_FRAMEBUFFER), GL_FRAMEBUFFER_COMPLETE);
    float W = (float)rp->width, H = (float)rp->height;
    const float quad[12] = {0, 0, W, 0, W, H, 0, 0, W, H, 0, H};
    glGenVertexArrays(1, &vao);
    glBindVertexArray(vao);
    glGenBuffers(1, &vbo);
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    glBufferData(GL_ARRAY_BUFFER, sizeof quad, quad, GL_STATIC_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 0, NULL);
    glViewport(0, 0, rp->width, rp->height);
    glDrawArrays(GL_TRIANGLES, 0, 6);
    size_t row = (size_t)rp->width * 4;
    unsigned char *px = malloc(row * rp->height), *out = malloc(row * rp->height);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, rp->width, rp->height, GL_RGBA, GL_UNSIGNED_BYTE, px);
    assert_int_equal(glGetError(), GL_NO_ERROR);
    for (int y = 0; y < rp->height; y++)
        memcpy(out + (size_t)y * row, px + (size_t)(rp->height - 1 - y) * row, row);
    free(px);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glBindVertexArray(0);
    glDeleteBuffers(1, &vbo);
    glDeleteVertexArrays(1, &vao);
    glDeleteFramebuffers(1, &fbo);
    glDeleteRenderbuffers(1, &rb);
    glDeleteTextures(ntex, tex);
    glDeleteShader(vs);
    glDeleteShader(fs);
    glDeleteProgram(prog);
    glActiveTexture(GL_TEXTURE0);
    return out;
}

static void test_exported_shader_draws_what_strata_renders(void **state)
{
    (void)state;
    const char *scenes[] = {"default", "seams", "single", "arches"};
    char out[512];
    snprintf(out, sizeof out, "%s/out", dir);
    for (int k = 0; k < 8; k++) {
        st_surface surface = (st_surface)(k % 2);
        st_map *m = NULL;
        assert_int_equal(st_scene_create(scenes[k / 2], 96 + 8 * k, 80, &m), ST_OK);
        if (st_gpu_export_glsl(gpu, m, surface, out))
            fail_msg("export: %s", st_error_detail());
        st_render_params rp = st_render_default(160, 120);
        rp.yaw = 20.0f + 40.0f * (float)k;
        rp.pitch = 25.0f + 5.0f * (float)(k % 3);
        rp.opts.surface = surface;
        st_gpu_pyramid *p = NULL;
        assert_int_equal(st_gpu_pyramid_create(gpu, m,
                                               &(st_gpu_pyramid_desc){.surface = surface,
                                                                      .reduce = ST_REDUCE_GAP,
                                                                      .display = true},
                                               &p),
                         ST_OK);
        size_t n = (size_t)rp.width * rp.height;
        unsigned char *want = malloc(n * 4);
        assert_int_equal(st_gpu_render(gpu, m, p, NULL, &rp, want, NULL), ST_OK);
        st_gpu_pyramid_destroy(&p);
        unsigned char *got = engine_draw(m, &rp);
        size_t off = 0, solid = 0, differ = 0;
        for (size_t i = 0; i < n; i++) {
            differ += memcmp(got + i * 4, want + i * 4, 4) != 0;
            int worst = 0;
            for (int c = 0; c < 4; c++)
                worst = abs((int)got[i * 4 + c] - (int)want[i * 4 + c]) > worst
                            ? abs((int)got[i * 4 + c] - (int)want[i * 4 + c])
                            : worst;
            off += worst > 1;
            solid += want[i * 4 + 3] == 255;
        }
        print_message("%s %s: %zu of %zu pixels differ, %zu beyond 1 LSB (%zu on solid)\n",
                      scenes[k / 2], st_surface_name(surface), differ, n, off, solid);
        assert_true(solid > n / 10);
        assert_true(off * 1000 <= n);
        /* the same shader source and uniforms on the same driver: the same bits */
        assert_int_equal(differ, 0);
        free(want);
        free(got);
        st_map_destroy(&m);
    }
}

/* What the folder holds, and what it says. */
static void test_export_folder(void **state)
{
    (void)state;
    st_map *m = NULL;
    assert_int_equal(st_scene_create("single", 64, 48, &m), ST_OK);
    char out[512], path[600];
    snprintf(out, sizeof out, "%s/cols", dir);
    assert_int_equal(st_gpu_export_glsl(gpu, m, ST_SURFACE_COLUMNS, out), ST_OK);
    const char *files[] = {"strata_relief.vert", "strata_relief.frag", "strata_relief.uniforms",
                           "README.md", "strata_atlas.exr"};
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        snprintf(path, sizeof path, "%s/%s", out, files[i]);
        char *s = slurp(path);
        bool exr = strstr(files[i], ".exr") != NULL;
        /* text files say something; EXR files start with the format's magic */
        assert_true(exr ? !memcmp(s, "\x76\x2f\x31\x01", 4) : strlen(s) > 0);
        if (i == 1) {
            assert_true(!strncmp(s, "#version 330 core\n", 18) || strstr(s, "\n#version 330 core\n"));
            assert_null(strstr(s, "#include"));
        }
        free(s);
    }
    /* a single height field needs one channel */
    st_image img;
    snprintf(path, sizeof path, "%s/strata_atlas.exr", out);
    assert_int_equal(st_exr_read(path, &img), ST_OK);
    assert_int_equal(img.nch, 1);
    st_image_free(&img);
    /* a folder that cannot be made */
    assert_int_equal(st_gpu_export_glsl(gpu, m, ST_SURFACE_COLUMNS, "/proc/strata/x"), ST_ERR_IO);
    st_map_destroy(&m);
}

static int setup(void **state)
{
    (void)state;
    snprintf(dir, sizeof dir, "%s", test_tmpdir("engine"));
    if (st_headless_create(NULL, &ctx) || st_gpu_create(&ctx, &gpu)) {
        fprintf(stderr, "no GL context: %s\n", st_error_detail());
        return -1;
    }
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    st_gpu_destroy(&gpu);
    st_gl_context_destroy(&ctx);
    return test_rmtree(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_exported_shader_draws_what_strata_renders),
        cmocka_unit_test(test_export_folder),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
