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
#include "pyramid.h"
#include "result.h"
#include "scenes.h"
#include "testutil.h"
#include "trace.h"
#include "view.h"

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

/* A shader of `src` (named `what` in a failure). */
static GLuint compile_text(GLenum type, const char *src, const char *what)
{
    GLuint sh = glCreateShader(type);
    glShaderSource(sh, 1, &src, NULL);
    glCompileShader(sh);
    GLint ok = 0;
    glGetShaderiv(sh, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[2048];
        glGetShaderInfoLog(sh, sizeof log, NULL, log);
        fail_msg("%s does not compile: %s", what, log);
    }
    return sh;
}

static GLuint compile(GLenum type, const char *path)
{
    char *src = slurp(path);
    GLuint sh = compile_text(type, src, path);
    free(src);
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

/* A vertex array with one buffer of `bytes` of vertices as attribute 0, of
 * `n` floats each, bound. */
static void vertices(const float *v, size_t bytes, int n, GLuint *vao, GLuint *vbo)
{
    glGenVertexArrays(1, vao);
    glBindVertexArray(*vao);
    glGenBuffers(1, vbo);
    glBindBuffer(GL_ARRAY_BUFFER, *vbo);
    glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)bytes, v, GL_STATIC_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, n, GL_FLOAT, GL_FALSE, 0, NULL);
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
    vertices(quad, sizeof quad, 2, &vao, &vbo);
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

/* strata render's image of view rp (RGBA8, top row first), on the gap
 * pyramid of rp's surface model. */
static unsigned char *strata_render(const st_map *m, const st_render_params *rp)
{
    st_gpu_pyramid *p = NULL;
    st_gpu_pyramid_desc d = {.surface = rp->opts.surface, .reduce = ST_REDUCE_GAP, .display = true};
    assert_int_equal(st_gpu_pyramid_create(gpu, m, &d, &p), ST_OK);
    unsigned char *px = malloc((size_t)rp->width * rp->height * 4);
    assert_int_equal(st_gpu_render(gpu, m, p, NULL, rp, px, NULL), ST_OK);
    st_gpu_pyramid_destroy(&p);
    return px;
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
        size_t n = (size_t)rp.width * rp.height;
        unsigned char *want = strata_render(m, &rp);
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

/* A program from two sources. */
static GLuint link_program(GLuint vs, GLuint fs)
{
    GLuint prog = glCreateProgram();
    glAttachShader(prog, vs);
    glAttachShader(prog, fs);
    glLinkProgram(prog);
    GLint ok = 0;
    glGetProgramiv(prog, GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[2048];
        glGetProgramInfoLog(prog, sizeof log, NULL, log);
        fail_msg("link: %s", log);
    }
    glDeleteShader(vs);
    glDeleteShader(fs);
    return prog;
}

/* a = b c, 4 x 4, column-major */
static void mat_mul(float a[16], const float b[16], const float c[16])
{
    float r[16];
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) {
            double sum = 0.0;
            for (int k = 0; k < 4; k++)
                sum += (double)b[k * 4 + i] * c[j * 4 + k];
            r[j * 4 + i] = (float)sum;
        }
    memcpy(a, r, sizeof r);
}

/* The matrices an engine would give the material for strata's camera of
 * `rp`: the map in the world as it is, the view of st_camera_basis, and a
 * perspective of strata's field of view from `near` to `far`. */
static void camera_matrices(const st_map *m, const st_render_params *rp, float near, float far,
                            float view[16], float proj[16])
{
    float cam[3], right[3], up[3], fwd[3];
    st_camera_basis(m, rp, cam, right, up, fwd);
    const float *rows[3] = {right, up, fwd};
    memset(view, 0, 16 * sizeof *view);
    for (int r = 0; r < 3; r++) {
        float sgn = r == 2 ? -1.0f : 1.0f, dot = 0.0f;
        for (int c = 0; c < 3; c++) {
            view[c * 4 + r] = sgn * rows[r][c];
            dot += sgn * rows[r][c] * cam[c];
        }
        view[12 + r] = -dot;
    }
    view[15] = 1.0f;
    float f = 1.0f / tanf(ST_CAMERA_HALF_FOV_DEG * 3.14159265f / 180.0f);
    float aspect = (float)rp->width / (float)rp->height;
    memset(proj, 0, 16 * sizeof *proj);
    proj[0] = f / aspect;
    proj[5] = f;
    proj[10] = (far + near) / (near - far);
    proj[11] = -1.0f;
    proj[14] = 2.0f * far * near / (near - far);
}

/* The window depth (glDepthRange 0..1) of world point p under clip = mvp p. */
static double window_depth(const float mvp[16], const double p[3])
{
    double clip[4];
    for (int i = 0; i < 4; i++)
        clip[i] = mvp[i] * p[0] + mvp[4 + i] * p[1] + mvp[8 + i] * p[2] + mvp[12 + i];
    return 0.5 * (clip[2] / clip[3]) + 0.5;
}

static const char cube_vs[] = "#version 330 core\n"
                              "layout(location = 0) in vec3 a_pos;\n"
                              "uniform mat4 u_mvp;\n"
                              "void main() { gl_Position = u_mvp * vec4(a_pos, 1.0); }\n";
static const char cube_fs[] = "#version 330 core\n"
                              "out vec4 o;\n"
                              "void main() { o = vec4(1.0, 0.0, 1.0, 0.2); }\n";

/* The material on its box, as an engine draws it, with a cube cutting
 * through the relief: every pixel's depth is that of what strata's own
 * search of the pixel's ray hits (st_camera_entry, st_trace_ray on the
 * CPU), the relief, the floor or the cube, whichever is nearest, to 1e-5
 * of the depth range, and the cube shows exactly where it is nearer. The
 * relief's colour is strata render's within 1 LSB. From outside, with both
 * sides of the box drawn, and with the eye inside the volume between
 * features, drawing only the faces away from it; with the map in the world
 * as it is, and mirrored into a right-handed world; with a perspective and
 * an orthographic projection. */
static void test_material_meets_the_scene_by_depth(void **state)
{
    (void)state;
    const char *scenes[] = {"arches", "default", "seams", "weave"};
    char out[512], vp[600], fp[600];
    snprintf(out, sizeof out, "%s/out", dir);
    snprintf(vp, sizeof vp, "%s/strata_material.vert", out);
    snprintf(fp, sizeof fp, "%s/strata_material.frag", out);
    size_t judged = 0, clipped = 0, cube_px = 0, relief_px = 0, floor_px = 0, tied = 0,
           worst_lsb_off = 0;
    double worst = 0.0;
    for (int k = 0; k < 10; k++) {
        st_surface surface = (st_surface)(k % 2);
        bool inside = k == 6 || k == 7, ortho = k >= 8;
        st_map *m = NULL;
        assert_int_equal(st_scene_create(scenes[k / 2 % 4], 89 + 6 * k, 73, &m), ST_OK);
        if (st_gpu_export_glsl(gpu, m, surface, out))
            fail_msg("export: %s", st_error_detail());
        st_render_params rp = st_render_default(160, 120);
        rp.yaw = 25.0f + 50.0f * (float)k;
        rp.pitch = 20.0f + 7.0f * (float)(k % 3);
        rp.opts.surface = surface;
        float size = (float)(m->w > m->h ? m->w : m->h), near = 0.05f * size, far = 4.0f * size;
        if (inside) { /* the eye a little over the ground, near the middle */
            const float at[3] = {0.45f * (float)m->w, 0.55f * (float)m->h, 0.3f};
            rp.pitch = 8.0f;
            rp.dist = 0.05f;
            st_render_look_at(m, &rp, at);
            near = 0.002f * size;
        }
        /* strata's own image of the same camera */
        size_t n = (size_t)rp.width * rp.height;
        unsigned char *want = strata_render(m, &rp);

        /* the engine's frame: colour and a float depth buffer */
        GLuint fbo, rb[2], vao, vbo;
        glGenFramebuffers(1, &fbo);
        glGenRenderbuffers(2, rb);
        glBindRenderbuffer(GL_RENDERBUFFER, rb[0]);
        glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, rp.width, rp.height);
        glBindRenderbuffer(GL_RENDERBUFFER, rb[1]);
        glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, rp.width, rp.height);
        glBindFramebuffer(GL_FRAMEBUFFER, fbo);
        glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb[0]);
        glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, rb[1]);
        assert_int_equal(glCheckFramebufferStatus(GL_FRAMEBUFFER), GL_FRAMEBUFFER_COMPLETE);
        glViewport(0, 0, rp.width, rp.height);
        glClearColor(0, 0, 0, 0);
        glClearDepth(1.0);
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        glEnable(GL_DEPTH_TEST);
        glDepthFunc(GL_LESS);

        float view[16], proj[16], mvp[16];
        camera_matrices(m, &rp, near, far, view, proj);
        /* orthographic: a view `half` texels high at the orbit centre */
        float half = 0.45f * size, aspect = (float)rp.width / (float)rp.height;
        if (ortho) {
            memset(proj, 0, sizeof proj);
            proj[0] = 1.0f / (half * aspect);
            proj[5] = 1.0f / half;
            proj[10] = -2.0f / (far - near);
            proj[14] = -(far + near) / (far - near);
            proj[15] = 1.0f;
        }
        mat_mul(mvp, proj, view);
        /* the cube: a third of the map wide, through the middle, out of its top
         * (inside: beside the eye, across its view) */
        /* (float values: the cube's vertices are floats) */
        double lo[3] = {(float)(0.35 * m->w), (float)(0.3 * m->h), -1.0},
               hi[3] = {(float)(0.65 * m->w), (float)(0.62 * m->h), (float)(1.3 * m->depth)};
        if (inside) {
            float cam[3], right[3], up[3], fwd[3];
            st_camera_basis(m, &rp, cam, right, up, fwd);
            for (int c = 0; c < 2; c++) {
                float centre = cam[c] + 12.0f * fwd[c] + 4.0f * right[c];
                lo[c] = centre - 3.0f;
                hi[c] = centre + 3.0f;
            }
        }
        float cube[36 * 3];
        for (int f = 0; f < 6; f++) { /* two triangles a face */
            static const int quad[6][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 0}, {1, 1}, {0, 1}};
            int axis = f / 2, a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
            for (int v = 0; v < 6; v++) {
                float *pt = cube + (f * 6 + v) * 3;
                pt[axis] = (float)(f % 2 ? hi[axis] : lo[axis]);
                pt[a1] = (float)(quad[v][0] ? hi[a1] : lo[a1]);
                pt[a2] = (float)(quad[v][1] ? hi[a2] : lo[a2]);
            }
        }
        GLuint cprog = link_program(compile_text(GL_VERTEX_SHADER, cube_vs, "the cube"),
                                    compile_text(GL_FRAGMENT_SHADER, cube_fs, "the cube"));
        glUseProgram(cprog);
        glUniformMatrix4fv(glGetUniformLocation(cprog, "u_mvp"), 1, GL_FALSE, mvp);
        vertices(cube, sizeof cube, 3, &vao, &vbo);
        glDrawArrays(GL_TRIANGLES, 0, 36);
        glDisableVertexAttribArray(0);

        /* the material on the map's own box */
        GLuint prog = link_program(compile(GL_VERTEX_SHADER, vp), compile(GL_FRAGMENT_SHADER, fp));
        glUseProgram(prog);
        GLuint tex[8];
        int ntex = set_map_uniforms(prog, tex);
        /* the map in the world as it is, or (every other case) mirrored in
         * y into a right-handed world, a hundredth of the size and moved,
         * with the world's view of the same camera: the same picture */
        float model[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}, wview[16];
        memcpy(wview, view, sizeof wview);
        if (k % 2) {
            const float s = 0.01f, move[3] = {3.0f, -2.0f, 0.5f};
            const float inv[16] = {
                1 / s,        0, 0, 0, 0, -1 / s, 0, 0, 0, 0, 1 / s, 0, -move[0] / s, move[1] / s,
                -move[2] / s, 1};
            memset(model, 0, sizeof model);
            model[0] = s, model[5] = -s, model[10] = s, model[15] = 1;
            memcpy(model + 12, move, sizeof move);
            mat_mul(wview, view, inv);
        }
        const float deg = 3.14159265f / 180.0f;
        glUniformMatrix4fv(glGetUniformLocation(prog, "u_model"), 1, GL_FALSE, model);
        glUniformMatrix4fv(glGetUniformLocation(prog, "u_view_matrix"), 1, GL_FALSE, wview);
        glUniformMatrix4fv(glGetUniformLocation(prog, "u_projection"), 1, GL_FALSE, proj);
        glUniform3f(glGetUniformLocation(prog, "u_light"),
                    cosf(rp.light_el * deg) * cosf(rp.light_az * deg),
                    cosf(rp.light_el * deg) * sinf(rp.light_az * deg), sinf(rp.light_el * deg));
        glUniform2f(glGetUniformLocation(prog, "u_res"), (float)rp.width, (float)rp.height);
        glUniform1i(glGetUniformLocation(prog, "u_box"), 1);
        glUniform1i(glGetUniformLocation(prog, "u_floor"), 1);
        if (inside) { /* the view mirrors map space: the faces away from the eye are GL's front */
            glEnable(GL_CULL_FACE);
            glCullFace(GL_BACK);
        }
        glDrawArrays(GL_TRIANGLES, 0, 36);
        glDisable(GL_CULL_FACE);
        unsigned char *rgba = malloc(n * 4);
        float *depth = malloc(n * sizeof *depth);
        glPixelStorei(GL_PACK_ALIGNMENT, 1);
        glReadPixels(0, 0, rp.width, rp.height, GL_RGBA, GL_UNSIGNED_BYTE, rgba);
        glReadPixels(0, 0, rp.width, rp.height, GL_DEPTH_COMPONENT, GL_FLOAT, depth);
        assert_int_equal(glGetError(), GL_NO_ERROR);
        glDisable(GL_DEPTH_TEST);
        glBindFramebuffer(GL_FRAMEBUFFER, 0);
        glBindVertexArray(0);
        glDeleteBuffers(1, &vbo);
        glDeleteVertexArrays(1, &vao);
        glDeleteFramebuffers(1, &fbo);
        glDeleteRenderbuffers(2, rb);
        glDeleteTextures(ntex, tex);
        glDeleteProgram(prog);
        glDeleteProgram(cprog);
        glActiveTexture(GL_TEXTURE0);

        /* strata's own search of every pixel's ray, on the CPU */
        st_pyramid *cp = NULL;
        assert_int_equal(st_pyramid_create_for(m, surface, ST_REDUCE_GAP, &cp), ST_OK);
        size_t cubes = 0, reliefs = 0, floors = 0, lsb_off = 0;
        for (int y = 0; y < rp.height; y++)
            for (int x = 0; x < rp.width; x++) {
                size_t i = (size_t)y * rp.width + x;
                float px = (float)x + 0.5f, py = (float)rp.height - 0.5f - (float)y;
                float ro[3], rd[3], o[3], d[3];
                st_camera_ray(m, &rp, px, py, ro, rd);
                if (ortho) { /* parallel rays from the image plane through the eye */
                    float cam[3], right[3], up[3];
                    st_camera_basis(m, &rp, cam, right, up, rd);
                    float u = (px / (float)rp.width * 2.0f - 1.0f) * half * aspect,
                          v = (1.0f - py / (float)rp.height * 2.0f) * half;
                    for (int c = 0; c < 3; c++)
                        ro[c] = cam[c] + u * right[c] + v * up[c];
                }
                /* the relief: what the search hits, else the floor */
                double rz = 2.0, pt[3];
                st_hit h = {0};
                bool entered = st_ray_entry(m, ro, rd, o, d);
                if (entered)
                    st_trace_ray(m, cp, &rp.opts, o, d, &h);
                int what = 0;
                if (h.hit) {
                    pt[0] = h.x, pt[1] = h.y, pt[2] = (double)h.h * m->depth;
                    what = 1;
                } else if (entered && d[2] < 0.0f) {
                    double tf = (double)o[2] / -d[2];
                    pt[0] = o[0] + tf * d[0], pt[1] = o[1] + tf * d[1], pt[2] = 0.0;
                    if (pt[0] >= 0 && pt[1] >= 0 && pt[0] <= m->w && pt[1] <= m->h)
                        what = 2;
                }
                if (what)
                    rz = window_depth(mvp, pt);
                /* the cube, and whether its outline runs through the pixel's centre */
                double tc = tu_ray_box(ro, rd, lo, hi, 0.0), cz = 2.0;
                bool edge = (tu_ray_box(ro, rd, lo, hi, 1e-3) < 0.0) !=
                            (tu_ray_box(ro, rd, lo, hi, -1e-3) < 0.0);
                /* where the box's own outline runs through the pixel's
                 * centre, GL's coverage of the box decides, not the search */
                const double box_lo[3] = {0, 0, 0}, box_hi[3] = {m->w, m->h, m->depth};
                edge = edge || (tu_ray_box(ro, rd, box_lo, box_hi, 1e-3) < 0.0) !=
                                   (tu_ray_box(ro, rd, box_lo, box_hi, -1e-3) < 0.0);
                if (tc > 0.0) {
                    double q[3] = {ro[0] + tc * rd[0], ro[1] + tc * rd[1], ro[2] + tc * rd[2]};
                    cz = window_depth(mvp, q);
                }
                if (what && (rz < 0.0 || rz > 1.0)) { /* clipped: the material discards it */
                    clipped++;
                    continue;
                }
                bool cube_near = cz < rz;
                double want_z = fmin(fmin(rz, cz), 1.0);
                const unsigned char *c = rgba + i * 4;
                bool got_cube = c[0] == 255 && c[1] == 0 && c[2] == 255 && c[3] == 51;
                if (edge || (rz <= 1.0 && fabs(rz - cz) < 1e-5)) {
                    tied++;
                    continue;
                }
                judged++;
                double err = fabs((double)depth[i] - want_z);
                if (err > worst)
                    worst = err;
                if (err > 1e-5 || got_cube != (cube_near && cz <= 1.0))
                    fail_msg("%s %s%s pixel (%d, %d): depth %.7f, strata's %.7f (relief %.7f, "
                             "what %d; cube %.7f); %s",
                             scenes[k / 2 % 4], st_surface_name(surface),
                             inside  ? " inside"
                             : ortho ? " orthographic"
                                     : "",
                             x, y, depth[i], want_z, rz, what, cz,
                             got_cube ? "the cube shows" : "the cube does not show");
                if (cube_near && cz <= 1.0) {
                    cubes++;
                    continue;
                }
                if (!what) {
                    assert_int_equal(c[3], 0); /* nothing drawn */
                    continue;
                }
                reliefs += what == 1;
                floors += what == 2;
                if (ortho) /* strata render has no orthographic camera */
                    continue;
                /* strata render's colour: GL's row y is its row height - 1 - y */
                const unsigned char *w = want + ((size_t)(rp.height - 1 - y) * rp.width + x) * 4;
                int off = 0;
                for (int ch = 0; ch < 4; ch++)
                    off = abs((int)c[ch] - (int)w[ch]) > off ? abs((int)c[ch] - (int)w[ch]) : off;
                lsb_off += off > 1;
            }
        print_message("%s %s%s%s: %zu relief, %zu floor, %zu cube pixels; %zu relief pixels off "
                      "strata render by more than 1 LSB\n",
                      scenes[k / 2 % 4], st_surface_name(surface), inside ? " inside" : "",
                      ortho ? " orthographic" : "", reliefs, floors, cubes, lsb_off);
        assert_true(cubes > n / 50 && reliefs > n / 20);
        assert_true(lsb_off * 1000 <= reliefs + floors);
        cube_px += cubes, relief_px += reliefs, floor_px += floors, worst_lsb_off += lsb_off;
        st_pyramid_destroy(&cp);
        free(rgba);
        free(depth);
        free(want);
        st_map_destroy(&m);
    }
    print_message("%zu pixels judged (%zu relief, %zu floor, %zu cube), %zu on a tie or an "
                  "outline, %zu nearer than the near plane; worst depth error %.3g\n",
                  judged, relief_px, floor_px, cube_px, tied, clipped, worst);
}

/* The Godot export's raw textures hold what the GLSL export's EXR textures
 * hold, bit for bit, and the sizes its script says: random maps of odd
 * sizes and random contents, both surface models. */
static void test_godot_textures_are_the_exr_ones(void **state)
{
    (void)state;
    rng r = {913};
    char ga[512], gg[512], path[700];
    snprintf(ga, sizeof ga, "%s/ga", dir);
    snprintf(gg, sizeof gg, "%s/gg", dir);
    size_t texels = 0;
    for (int k = 0; k < 4; k++) {
        st_surface surface = (st_surface)(k % 2);
        st_map *m = random_map(&r, 37 + 14 * k, 23 + 9 * k, k % 3);
        assert_int_equal(st_gpu_export_shader(gpu, m, surface, ST_ENGINE_GLSL, ga), ST_OK);
        assert_int_equal(st_gpu_export_shader(gpu, m, surface, ST_ENGINE_GODOT, gg), ST_OK);
        snprintf(path, sizeof path, "%s/strata_relief.gd", gg);
        char *script = slurp(path);
        const char *names[2] = {"atlas", "leaf"};
        for (int t = 0; t < (surface == ST_SURFACE_SMOOTH ? 2 : 1); t++) {
            st_image img;
            snprintf(path, sizeof path, "%s/strata_%s.exr", ga, names[t]);
            assert_int_equal(st_exr_read(path, &img), ST_OK);
            /* the script's line for it: file, width, height, channels */
            char key[64];
            int w = 0, h = 0, nch = 0;
            snprintf(key, sizeof key, "\"strata_%s.f32\", ", names[t]);
            const char *line = strstr(script, key);
            assert_non_null(line);
            assert_int_equal(sscanf(line + strlen(key), "%d, %d, %d", &w, &h, &nch), 3);
            assert_true(w == img.w && h == img.h && nch == img.nch);
            snprintf(path, sizeof path, "%s/strata_%s.f32", gg, names[t]);
            size_t bytes = 0;
            unsigned char *raw = test_read_bytes(path, &bytes);
            assert_int_equal(bytes, (size_t)w * h * nch * sizeof(float));
            static const char *const order[4] = {"R", "G", "B", "A"};
            for (int c = 0; c < nch; c++) {
                int e = -1;
                for (int q = 0; q < img.nch; q++)
                    if (!strcmp(img.names[q], order[c]))
                        e = q;
                assert_true(e >= 0);
                for (size_t i = 0; i < (size_t)w * h; i++)
                    assert_memory_equal(raw + (i * nch + c) * sizeof(float),
                                        &img.px[i * img.nch + e], sizeof(float));
            }
            texels += (size_t)w * h;
            free(raw);
            st_image_free(&img);
        }
        free(script);
        st_map_destroy(&m);
    }
    print_message("%zu texels of the Godot export's raw textures, bit for bit as the EXR ones\n",
                  texels);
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
        cmocka_unit_test(test_material_meets_the_scene_by_depth),
        cmocka_unit_test(test_godot_textures_are_the_exr_ones),
        cmocka_unit_test(test_export_folder),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
