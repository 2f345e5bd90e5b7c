/* engine.c: the relief for an engine's own renderer (strata export --shader
 * glsl). It writes the renderer's own fragment shader, self-contained GLSL
 * 330, twice from the one source: as a material on a mesh that encloses the
 * relief (mesh.vert, render.frag with ST_MESH: the engine's matrices, the
 * hit's depth, a discard on a miss) and as the full-screen pass strata draws.
 * Beside them, the textures they read exactly as the renderer binds them
 * (read back from the GPU, stored as float32 EXR), a list of the uniforms
 * that belong to the map, and a README on binding them. An engine that
 * follows it draws what `strata render` draws. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <glad/gl.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "alloc.h"
#include "gpu/gpu_internal.h"
#include "gpu/shader.h"
#include "io.h"
#include "result.h"
#include "text.h"

/* Texture units of the exported program (any would do; these are fixed so
 * that the uniform list can name them). */
enum { UNIT_ATLAS = 0, UNIT_LEAF = 1, UNIT_UNUSED = 2 };

static const char *const channel_names[4] = {"R", "G", "B", "A"};

/* Writes attachment `i` of a render target, as the GPU holds it, to an EXR
 * with the target's channels. */
static int write_target(st_gpu_target *t, int i, const char *path)
{
    int nch = t->format == ST_GPU_R32F ? 1 : t->format == ST_GPU_RG32F ? 2 : 4;
    st_image img;
    int rc = st_image_alloc(&img, t->w, t->h, nch);
    if (rc)
        return rc;
    for (int c = 0; c < nch; c++)
        snprintf(img.names[c], sizeof img.names[c], "%s", channel_names[c]);
    rc = st_gpu_target_read(t, i, img.px);
    if (!rc)
        rc = st_exr_write(path, &img, ST_EXR_FLOAT);
    st_image_free(&img);
    return rc;
}

static void say_ivec2s(st_text *t, const char *name, const int *x, const int *y)
{
    st_text_add(t, "ivec2[%d] %s", ST_LEVELS, name);
    for (int k = 0; k < ST_LEVELS; k++)
        st_text_add(t, " %d %d", x[k], y[k]);
    st_text_add(t, "\n");
}

void st_engine_uniforms(st_text *t, const st_gpu_pyramid *p, const st_map *m, bool smooth)
{
    int ox[ST_LEVELS], oy[ST_LEVELS], lw[ST_LEVELS], lh[ST_LEVELS];
    for (int k = 0; k < ST_LEVELS; k++) {
        int kk = k < p->levels ? k : 0;
        ox[k] = p->ax[kk], oy[k] = p->ay[kk], lw[k] = p->w[kk], lh[k] = p->h[kk];
    }
    st_trace_opts o = {.method = ST_METHOD_MAXMIN};
    st_text_add(t, "# strata relief shader: the uniforms of this map. TYPE NAME VALUE...\n"
                   "# A sampler's value is its texture unit and the file to load into it.\n");
    st_text_add(t, "sampler2D u_atlas %d strata_atlas.exr\n", UNIT_ATLAS);
    say_ivec2s(t, "u_off", ox, oy);
    say_ivec2s(t, "u_lsize", lw, lh);
    st_text_add(t, "int u_levels %d\n", p->levels);
    st_text_add(t, "ivec2 u_map %d %d\n", m->w, m->h);
    if (smooth)
        st_text_add(t, "sampler2D u_leaf %d strata_leaf.exr\n", UNIT_LEAF);
    st_text_add(t, "sampler2D u_inv %d -\n", UNIT_UNUSED);
    st_text_add(t, "float u_depth %.9g\n", m->depth);
    st_text_add(t, "int u_method %d\nint u_cap %d\nint u_linear %d\nint u_binary %d\n",
                (int)o.method, ST_TRACE_DEFAULT_CAP, st_trace_linear(&o), st_trace_binary(&o));
    st_text_add(t, "int u_view 0\nint u_shadows 1\nint u_layer 0\nint u_inv_shift 0\n");
    st_text_add(t, "float u_iter_scale %.9g\n", 8.0 * p->levels);
    st_text_add(t, "vec4 u_cursor 0 0 0 0\nvec3 u_cursor_rgb 1 0.9 0.2\n");
}

static void readme(st_text *t, const st_gpu_pyramid *p, const st_map *m, bool smooth)
{
    st_text_add(t,
                "# The strata relief shader\n\n"
                "Written by `strata export --shader glsl` for a %dx%d map (%s surface, %d pyramid "
                "levels, an atlas of %d channel%s). The files:\n\n",
                m->w, m->h, smooth ? "smooth" : "columns", p->levels, p->channels,
                p->channels == 1 ? "" : "s");
    st_text_add(t,
                "- `strata_material.vert`, `strata_material.frag`: the relief as a material on a "
                "mesh, GLSL 330\n"
                "  core, self-contained. The fragment shader is strata's own renderer (the exact "
                "Max-Min search\n"
                "  on the gap pyramid, shading, shadows and the floor) for the eye's ray through "
                "each fragment;\n"
                "  it writes the depth of what the ray hits and discards a ray that meets "
                "nothing.\n"
                "- `strata_relief.vert`, `strata_relief.frag`: the same renderer as a full-screen "
                "pass with\n"
                "  strata's own camera (for post-processing, or to check an engine's image "
                "against\n"
                "  `strata render`). It writes no depth.\n"
                "- `strata_atlas.exr`: every level of the gap pyramid in one float texture, level "
                "k\n"
                "  at offset `u_off[k]`.\n");
    if (smooth)
        st_text_add(t, "- `strata_leaf.exr`: the map's texels, read by the search's leaf test.\n");
    else
        st_text_add(t, "  The column model's normals are computed where a ray hits, from level 0 "
                       "of the\n"
                       "  atlas: no normal maps to bind.\n");
    st_text_add(t,
                "- `strata_relief.uniforms`: every uniform that belongs to the map, with its "
                "value.\n\n"
                "## Textures\n\n"
                "Load each EXR as a float texture with as many channels as the file has (R32F, "
                "RG32F or RGBA32F),\nnearest filtering, no mipmaps. **Take the channels by name**: "
                "R into red, G into green,\nB into blue, A into alpha (EXR files list them "
                "alphabetically, so A, B, G, R by position).\n**Upload the rows in file "
                "order, without a vertical flip**: the\nfile's first row is texel row 0 "
                "(`texelFetch(t, ivec2(x, 0), 0)`). Bind each to the unit its\nuniform line names "
                "and set the sampler uniform to that unit. `u_inv` is read only by a debug\nview; "
                "leave its unit empty.\n\n"
                "## Uniforms of the map\n\n"
                "Set every line of `strata_relief.uniforms` as written (`ivec2[%d]` is an array of "
                "%d ivec2).\nThe ones that are not data:\n\n"
                "- `u_view`: 0 shades the relief; 1 is a heat map of search iterations (scaled by "
                "`u_iter_scale`), 2 the\n  paper pyramid's inversions (needs `u_inv`), 3 the layer "
                "count, 4 the height of surface `u_layer`;\n"
                "- `u_cursor` (x, y, height, radius in texels; radius 0: none) and `u_cursor_rgb`: "
                "strata's brush ring;\n"
                "- `u_shadows`: 1 casts a second search toward the light from every hit, 0 does "
                "not;\n"
                "- `u_method` and `u_cap`: the exact Max-Min search, and a bound on its iterations "
                "that a correct pyramid\n  never reaches (it only stops a damaged one from "
                "looping).\n\n"
                "## Map space\n\n"
                "The shader works in map space: texel (x, y) covers [x, x+1] x [y, y+1] (x along a "
                "row, y down the rows,\nas the image reads), and height h is at z = h * u_depth, "
                "so "
                "the relief fills the box [0, W] x [0, H] x\n[0, u_depth] with W, H = `u_map` "
                "(this "
                "map: %d x %d x %.9g). The frame is left-handed as an image is:\nseen from +z, x "
                "runs right and y runs down. To put the relief on a quad or a mesh, bring the\n"
                "camera into map space with the inverse of the transform that places that box in "
                "the world (a\nmirror in y, if the world is right-handed).\n\n"
                "## The material on a mesh\n\n"
                "Draw any closed mesh that encloses the box [0, W] x [0, H] x [0, u_depth] of map "
                "space: the box\nitself by default. Attribute 0 (`a_pos`, vec3) is the vertex in "
                "map space. To draw the map's own\nbox, set `u_box` to 1 and draw 36 vertices "
                "(`glDrawArrays(GL_TRIANGLES, 0, 36)`) with no attribute\narray (a core profile "
                "still needs a vertex array object bound): the vertex shader makes them,\n"
                "counter-clockwise seen from outside in map space's x, y, z. Uniforms of the "
                "frame:\n\n"
                "- `u_model`, `u_view_matrix`, `u_projection` (mat4, column-major as GL takes "
                "them): map space to\n  world, world to view, view to clip. The eye is the "
                "centre of the projection, so perspective and\n  orthographic projections both "
                "work. (`u_view` is not the view matrix: it picks the debug view,\n  below.) "
                "Map space has z up and y down the rows; into a y-up world with the box centred "
                "on\n  the origin, a texel a unit, u_model is the columns (1, 0, 0, 0), (0, 0, 1, "
                "0), (0, 1, 0, 0),\n  (-W/2, -u_depth/2, -H/2, 1), times the object's own "
                "transform on the left (this mirrors: see\n  the culling below);\n"
                "- `u_res`: the viewport's width and height in pixels (the floor's grid fades "
                "with a pixel's\n  footprint);\n"
                "- `u_light`: the unit vector toward the light, in map space: a world direction L "
                "is\n  normalize(mat3(inverse(u_model)) * L);\n"
                "- `u_box`: 1 draws the map's box from the vertex index, 0 reads `a_pos`;\n"
                "- `u_floor`: 1 draws the floor (h = 0 where no block is) as strata does, 0 "
                "discards it.\n\n"
                "Each fragment's ray is the eye's ray through it, from where it enters the box: "
                "at the fragment on\nthe faces toward the eye, at the eye itself when the eye is "
                "inside the volume. Culling: the\nsimplest right choice is to cull nothing, since "
                "every face gives the same ray and depth. To halve\nthe cost, draw only the faces "
                "away from the eye, which also works with the eye inside the volume:\n"
                "`glCullFace(GL_FRONT)` where the 3x3 part of u_view_matrix * u_model has a "
                "positive determinant\n(it keeps the box's winding), `glCullFace(GL_BACK)` where "
                "it is negative (it mirrors, as the map\nspace into a y-up world above does, and "
                "the full-screen pass's camera below).\n\n"
                "State: depth test on (`GL_LESS` or `GL_LEQUAL`), depth writes on, no blending. "
                "The shader writes\n`gl_FragDepth` (the hit's depth for `gl_DepthRange`), so the "
                "relief and the rest of the scene meet\nby the depth test, and discards a ray "
                "that leaves the volume without a hit (and a hit\nnearer than the near plane or "
                "past the far one, as GL clips geometry there). The colour `o`\nis already "
                "encoded for sRGB display: draw into a plain (not sRGB) target, or with\n"
                "GL_FRAMEBUFFER_SRGB disabled. Its alpha is 1 on the relief and 0.5 on the "
                "floor.\n\n"
                "The colour is strata's own shading: its light, its shadow ray and its sky. For "
                "an engine's own\nlighting, `material()` in the fragment shader also returns "
                "the hit's normal and albedo (map\nspace, linear) to write into the engine's "
                "buffers instead; `strata export --shader godot` does so\nfor Godot.\n\n"
                "## The full-screen pass\n\n"
                "Uniforms of the frame:\n\n"
                "- `u_size` (vertex shader) and `u_res`: the viewport's width and height in "
                "pixels;\n"
                "- `u_origin`: the viewport's lower-left corner in window pixels (`gl_FragCoord` "
                "is "
                "measured from it);\n"
                "- `u_cam`: the eye in map space; `u_fwd`, `u_right`, `u_up`: its unit forward, "
                "right "
                "and up vectors. strata\n  uses right = normalize(cross((0,0,1), fwd)) and up = "
                "cross(fwd, right), so that up leans to +z;\n"
                "- `u_tan`: the tangent of half the vertical field of view (strata's view is %g "
                "degrees high: tan(%g));\n"
                "- `u_light`: the unit vector toward the light, in map space.\n\n"
                "`strata render --camera YAW,PITCH,DIST` puts the eye at c + DIST * max(W, H) * "
                "(cos PITCH cos YAW,\ncos PITCH sin YAW, sin PITCH), looking at c = (W/2, H/2, "
                "0.35 u_depth); `--light AZ,EL` is\n(cos EL cos AZ, cos EL sin AZ, sin EL). Set "
                "these to compare an engine's image with strata's. The\nmaterial draws the same "
                "image with u_model the identity, u_view_matrix the rows (right, -right.eye),\n"
                "(up, -up.eye), (-fwd, fwd.eye), (0, 0, 0, 1), and a perspective of the same "
                "field of view and\naspect.\n\n"
                "Draw two triangles covering the viewport: attribute 0 (`a_pos`, vec2) runs over "
                "(0,0) .. (width,height)\nin pixels. The output `o` is colour already encoded for "
                "sRGB display. Its alpha is 1 on the relief, 0.5 on the floor (h = 0\ninside the "
                "map) and 0 where the ray leaves the volume, for the engine to blend or discard.\n",
                ST_LEVELS, ST_LEVELS, m->w, m->h, m->depth, 2.0 * ST_CAMERA_HALF_FOV_DEG,
                (double)ST_CAMERA_HALF_FOV_DEG);
}

/* `src` after a line that says where it comes from and what it is. */
static int frame_source(const char *what, const char *src, char **out)
{
    st_text t = {0};
    st_text_add(&t,
                "// The strata relief shader (strata export --shader glsl), %s: the renderer's "
                "own search\n// and shading, self-contained GLSL 330 core. README.md beside it "
                "says how to bind its textures\n// and uniforms.\n%s",
                what, src);
    if (t.failed) {
        free(t.s);
        return st_fail(ST_ERR_NOMEM, "out of memory");
    }
    *out = t.s;
    return ST_OK;
}

static const char *const glsl_files[] = {"strata_atlas.exr",       "strata_leaf.exr",
                                         "strata_material.vert",   "strata_material.frag",
                                         "strata_relief.vert",     "strata_relief.frag",
                                         "strata_relief.uniforms", "README.md",
                                         ST_EXPORT_MANIFEST,       NULL};

const char *const *st_gpu_export_files(st_engine engine)
{
    return engine == ST_ENGINE_GODOT ? st_godot_files : glsl_files;
}

/* DIR's manifest: the files the exports wrote there, a line each, NAME and,
 * for a text file (one a user may edit), the FNV-1a hash of what was
 * written. Godot's project.godot is never replaced once there (Godot's
 * editor rewrites it), so it is neither checked nor hashed. */
enum { MAX_OWNED = 32 };

typedef struct owned {
    char name[64];
    bool hashed;
    uint64_t hash;
} owned;

static bool kept(const char *name) { return !strcmp(name, "project.godot"); }

static bool text_file(const char *name)
{
    const char *dot = strrchr(name, '.');
    return !kept(name) && !(dot && (!strcmp(dot, ".exr") || !strcmp(dot, ".f32")));
}

/* The FNV-1a hash of a file's bytes; false when it cannot be read. */
static bool file_hash(const char *path, uint64_t *out)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return false;
    uint64_t h = 14695981039346656037ull;
    unsigned char buf[4096];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, f)) > 0)
        for (size_t i = 0; i < n; i++)
            h = (h ^ buf[i]) * 1099511628211ull;
    bool ok = !ferror(f);
    fclose(f);
    *out = h;
    return ok;
}

static int read_owned(const char *dir, owned *o)
{
    char path[4200], line[256];
    snprintf(path, sizeof path, "%s/%s", dir, ST_EXPORT_MANIFEST);
    FILE *f = fopen(path, "r");
    int n = 0;
    while (f && n < MAX_OWNED && fgets(line, sizeof line, f)) {
        char hash[32] = "";
        if (sscanf(line, "%63s %31s", o[n].name, hash) < 1)
            continue;
        o[n].hashed = hash[0] != '\0';
        o[n].hash = o[n].hashed ? strtoull(hash, NULL, 16) : 0;
        n++;
    }
    if (f)
        fclose(f);
    return n;
}

static const owned *owner(const owned *o, int n, const char *name)
{
    for (int i = 0; i < n; i++)
        if (!strcmp(o[i].name, name))
            return &o[i];
    return NULL;
}

/* Refuses a folder that holds a file of an export's name that no export
 * wrote (a README.md of the user's, say), or one an export wrote and the
 * user has changed since: nothing of it is replaced. */
static int dir_free_for_export(const char *dir, const char *const *files)
{
    owned o[MAX_OWNED];
    int n = read_owned(dir, o);
    for (int i = 0; files[i]; i++) {
        const char *name = files[i];
        char path[4200];
        struct stat sb;
        snprintf(path, sizeof path, "%s/%s", dir, name);
        if (!strcmp(name, ST_EXPORT_MANIFEST) || kept(name) || stat(path, &sb) != 0)
            continue;
        const owned *w = owner(o, n, name);
        uint64_t h;
        if (!w)
            return st_fail(ST_ERR_IO,
                           "'%s' is there and no export wrote it: export into "
                           "another folder, or move it",
                           path);
        if (w->hashed && text_file(name) && (!file_hash(path, &h) || h != w->hash))
            return st_fail(ST_ERR_IO,
                           "'%s' has changed since an export wrote it: export into "
                           "another folder, or move it",
                           path);
    }
    return ST_OK;
}

/* The manifest after an export of `files`: what the exports before wrote
 * and this one did not (another engine's files), then this one's names
 * that are there, text files with their hashes; with `claim`, before the
 * export writes them, every one of its names, without hashes. */
static int write_owned(const char *dir, const char *const *files, bool claim)
{
    owned o[MAX_OWNED];
    int n = read_owned(dir, o);
    st_text list = {0};
    for (int i = 0; i < n; i++) {
        bool ours = false;
        for (int k = 0; files[k]; k++)
            ours |= !strcmp(files[k], o[i].name);
        char path[4200];
        struct stat sb;
        snprintf(path, sizeof path, "%s/%s", dir, o[i].name);
        /* this export's names come below; a file that has gone is no one's */
        if (ours || !strcmp(o[i].name, ST_EXPORT_MANIFEST) || stat(path, &sb) != 0)
            continue;
        if (o[i].hashed)
            st_text_add(&list, "%s %016llx\n", o[i].name, (unsigned long long)o[i].hash);
        else
            st_text_add(&list, "%s\n", o[i].name);
    }
    for (int k = 0; files[k]; k++) {
        char path[4200];
        struct stat sb;
        uint64_t h;
        snprintf(path, sizeof path, "%s/%s", dir, files[k]);
        if (!strcmp(files[k], ST_EXPORT_MANIFEST) || (!claim && stat(path, &sb) != 0))
            continue;
        if (!claim && text_file(files[k]) && file_hash(path, &h))
            st_text_add(&list, "%s %016llx\n", files[k], (unsigned long long)h);
        else
            st_text_add(&list, "%s\n", files[k]);
    }
    char path[4200];
    snprintf(path, sizeof path, "%s/%s", dir, ST_EXPORT_MANIFEST);
    int rc = list.failed ? st_fail(ST_ERR_NOMEM, "out of memory")
                         : st_text_write(path, list.s ? list.s : "");
    free(list.s);
    return rc;
}

/* The GLSL export's files, into DIR: the textures as float32 EXR, the
 * material's and the full-screen pass's shaders, the uniforms and the
 * README. */
static int write_glsl(st_gpu_pyramid *p, const st_map *m, bool smooth, const char *dir)
{
    char *vert = NULL, *frag = NULL, *mvert = NULL, *mfrag = NULL, file[4096], defines[256],
         mdefines[300];
    st_text uni = {0}, doc = {0};
    snprintf(file, sizeof file, "%s/strata_atlas.exr", dir);
    int rc = write_target(p->atlas, 0, file);
    if (!rc && smooth) {
        snprintf(file, sizeof file, "%s/strata_leaf.exr", dir);
        rc = write_target(p->map, 0, file);
    }
    if (!rc) {
        st_gpu_search_defines(p, defines, sizeof defines);
        rc = st_shader_source("rect.vert", NULL, &vert);
    }
    if (!rc)
        rc = st_shader_source(ST_FRAG_ENGINE, defines, &frag);
    if (!rc) {
        snprintf(mdefines, sizeof mdefines, "%s%s", defines, ST_DEFINE_MESH);
        rc = st_shader_source("mesh.vert", NULL, &mvert);
    }
    if (!rc)
        rc = st_shader_source(ST_FRAG_ENGINE, mdefines, &mfrag);
    if (!rc) {
        st_engine_uniforms(&uni, p, m, smooth);
        readme(&doc, p, m, smooth);
        if (uni.failed || doc.failed)
            rc = st_fail(ST_ERR_NOMEM, "out of memory");
    }
    const char *names[6] = {"strata_material.vert", "strata_material.frag",   "strata_relief.vert",
                            "strata_relief.frag",   "strata_relief.uniforms", "README.md"};
    /* the fragment shaders say where they come from (comments may precede
     * the #version line) */
    char *framed = NULL, *mframed = NULL;
    if (!rc)
        rc = frame_source("the material on a mesh", mfrag, &mframed);
    if (!rc)
        rc = frame_source("the full-screen pass", frag, &framed);
    const char *texts[6] = {mvert, mframed, vert, framed, uni.s, doc.s};
    for (int i = 0; i < 6 && !rc; i++) {
        snprintf(file, sizeof file, "%s/%s", dir, names[i]);
        rc = st_text_write(file, texts[i]);
    }
    free(vert);
    free(frag);
    free(framed);
    free(mvert);
    free(mfrag);
    free(mframed);
    free(uni.s);
    free(doc.s);
    return rc;
}

int st_gpu_export_shader(st_gpu *g, const st_map *m, st_surface surface, st_engine engine,
                         const char *dir)
{
    bool smooth = surface == ST_SURFACE_SMOOTH;
    const char *const *files = st_gpu_export_files(engine);
    st_gpu_pyramid *p = NULL;
    char file[4096];
    int rc = st_gpu_pyramid_create(g, m,
                                   &(st_gpu_pyramid_desc){.surface = surface,
                                                          .reduce = ST_REDUCE_GAP,
                                                          .display = true},
                                   &p);
    /* the engine's shader reads one atlas and one texture of texels, as
     * they are written: a map copy in pages would need the search's paged
     * variant */
    if (!rc && !p->atlas)
        rc = st_fail(ST_ERR_LIMIT, "%s %dx%d map does not fit one atlas texture on this GPU",
                     st_a(m->w), m->w, m->h);
    if (!rc && p->map && p->map->pages > 1)
        rc = st_fail(ST_ERR_LIMIT, "%s %dx%d map's texels do not fit one texture on this GPU",
                     st_a(m->w), m->w, m->h);
    /* the folder is made once the textures are known to fit, and goes
     * again, with what was written in it, when the export fails */
    bool made_dir = false;
    if (!rc)
        rc = dir_free_for_export(dir, files);
    if (!rc && mkdir(dir, 0777) == 0)
        made_dir = true;
    else if (!rc && errno != EEXIST)
        rc = st_fail(ST_ERR_IO, "cannot create directory '%s': %s", dir, strerror(errno));
    /* before any file: the manifest claims every name this export may write
     * (unhashed), so that an export that fails half-way, even on a full
     * disk, leaves a folder the next export may write again */
    bool claimed = false;
    if (!rc)
        claimed = !(rc = write_owned(dir, files, true));
    if (!rc)
        rc = engine == ST_ENGINE_GODOT ? st_godot_write(p, m, smooth, dir)
                                       : write_glsl(p, m, smooth, dir);
    /* the names the exports own here, so that the next may replace them
     * (the leaf's texture too, which a columns export leaves as it was) */
    if (!rc) {
        rc = write_owned(dir, files, false);
    } else if (claimed && !made_dir) {
        /* where there is room, the manifest says what is there now (the
         * claim stands where there is none) */
        char why[1024];
        snprintf(why, sizeof why, "%s", st_error_detail());
        write_owned(dir, files, false);
        st_fail(rc, "%s", why);
    }
    if (rc && made_dir) {
        for (int i = 0; files[i]; i++) {
            snprintf(file, sizeof file, "%s/%s", dir, files[i]);
            remove(file);
        }
        rmdir(dir);
    }
    st_gpu_pyramid_destroy(&p);
    return rc;
}

int st_gpu_export_glsl(st_gpu *g, const st_map *m, st_surface surface, const char *dir)
{
    return st_gpu_export_shader(g, m, surface, ST_ENGINE_GLSL, dir);
}
