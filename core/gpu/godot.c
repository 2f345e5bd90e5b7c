/* godot.c: the relief as a Godot 3 project (strata export --shader godot
 * DIR): the scenes, their scripts, the textures and a README around the
 * spatial shader godot_shader.c makes. The textures go out as raw
 * little-endian float32, which the relief's script loads with
 * Image.create_from_data: Godot 3's own EXR loader rounds float32 to half
 * floats, and rounded bounds would no longer bound the surface. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "alloc.h"
#include "gpu/gpu_internal.h"
#include "io.h"
#include "result.h"
#include "text.h"
#include "view.h"

const char *const st_godot_files[] = {"project.godot",
                                      "strata_relief.tscn",
                                      "strata_relief.gd",
                                      "strata_relief.shader",
                                      "strata_atlas.f32",
                                      "strata_leaf.f32",
                                      "strata_view.tscn",
                                      "strata_view.gd",
                                      "README.md",
                                      ST_EXPORT_MANIFEST,
                                      NULL};

/* The size of the window, and of the image the view's camera frames. */
enum { VIEW_W = 512, VIEW_H = 384 };
/* How wide the map is in the scene, in Godot's units (metres): the Box
 * node's scale is this over the map's larger side, a texel a unit in its
 * own space. */
#define SCENE_SIZE 10.0f

static float scene_scale(const st_map *m)
{
    return SCENE_SIZE / (float)(m->w > m->h ? m->w : m->h);
}

/* ---- the project ----------------------------------------------------- */

/* A render target's attachment as raw little-endian float32, its channels
 * interleaved, rows from texel row 0. */
static int write_raw(st_gpu_target *t, const char *dir, const char *name, int *nch)
{
    *nch = t->format == ST_GPU_R32F ? 1 : t->format == ST_GPU_RG32F ? 2 : 4;
    size_t n = (size_t)t->w * (size_t)t->h * (size_t)*nch;
    float *px = st_malloc(n * sizeof *px);
    if (!px)
        return st_fail(ST_ERR_NOMEM, "out of memory for a %dx%d texture", t->w, t->h);
    int rc = st_gpu_target_read(t, 0, px);
    char path[4200];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    if (!rc)
        rc = st_bytes_write(path, px,
                            n * sizeof *px); /* the hosts strata runs on are little-endian */
    free(px);
    return rc;
}

/* Map space (x, y along the rows and columns, z up, from the box's corner)
 * in the scene's space (y up; the box centred on the origin, scaled by
 * scene_scale): x, z, y. */
static void godot_point(const st_map *m, const float p[3], float out[3])
{
    float s = scene_scale(m);
    out[0] = s * (p[0] - 0.5f * (float)m->w);
    out[1] = s * (p[2] - 0.5f * m->depth);
    out[2] = s * (p[1] - 0.5f * (float)m->h);
}

static void godot_vector(const float v[3], float out[3])
{
    out[0] = v[0];
    out[1] = v[2];
    out[2] = v[1];
}

static void say_vector(st_text *t, const char *name, const float v[3])
{
    st_text_add(t, "const %s = Vector3(%.9g, %.9g, %.9g)\n", name, v[0], v[1], v[2]);
}

/* Toward the light of strata's default view, in map space. */
static void default_light(const st_map *m, float l[3])
{
    st_render_params rp = st_render_default_for(m, VIEW_W, VIEW_H);
    const float deg = 3.14159265f / 180.0f;
    l[0] = cosf(rp.light_el * deg) * cosf(rp.light_az * deg);
    l[1] = cosf(rp.light_el * deg) * sinf(rp.light_az * deg);
    l[2] = sinf(rp.light_el * deg);
}

/* The relief's script: loads the textures, from its own folder, into its
 * Box's material. */
static void relief_script(st_text *t, const st_gpu_pyramid *p, bool smooth, int atlas_nch,
                          int leaf_nch)
{
    st_text_add(t, "# The strata relief (strata export --shader godot): loads the textures the "
                   "relief's shader reads,\n# exactly as strata has them, into the Box's "
                   "material. A tool script: the editor shows the\n# relief too.\ntool\n"
                   "extends Spatial\n\n");
    st_text_add(t, "# Each texture: its file beside this script (raw little-endian float32, "
                   "channels interleaved,\n# texel row 0 first), its width, height and "
                   "channels.\nconst TEXTURES = {\n");
    st_text_add(t, "\t\"u_atlas\": [\"strata_atlas.f32\", %d, %d, %d],\n", p->atlas->w, p->atlas->h,
                atlas_nch);
    if (smooth)
        st_text_add(t, "\t\"u_leaf\": [\"strata_leaf.f32\", %d, %d, %d],\n", p->map->w, p->map->h,
                    leaf_nch);
    st_text_add(t, "}\n\n"
                   "func fail(why):\n"
                   "\tpush_error(\"strata: \" + why)\n"
                   "\tif not Engine.editor_hint:\n"
                   "\t\tget_tree().quit(1)\n\n"
                   "func _ready():\n"
                   "\tvar material = $Box.get_surface_material(0)\n"
                   "\tvar folder = get_script().resource_path.get_base_dir()\n"
                   "\tvar formats = [0, Image.FORMAT_RF, Image.FORMAT_RGF, Image.FORMAT_RGBF, "
                   "Image.FORMAT_RGBAF]\n"
                   "\tfor name in TEXTURES:\n"
                   "\t\tvar t = TEXTURES[name]\n"
                   "\t\tvar f = File.new()\n"
                   "\t\tif f.open(folder.plus_file(t[0]), File.READ) != OK:\n"
                   "\t\t\tfail(\"cannot open \" + folder.plus_file(t[0]))\n"
                   "\t\t\treturn\n"
                   "\t\tvar data = f.get_buffer(f.get_len())\n"
                   "\t\tf.close()\n"
                   "\t\tif data.size() != t[1] * t[2] * t[3] * 4:\n"
                   "\t\t\tfail(t[0] + \" is not the size it should be\")\n"
                   "\t\t\treturn\n"
                   "\t\tvar image = Image.new()\n"
                   "\t\timage.create_from_data(t[1], t[2], false, formats[t[3]], data)\n"
                   "\t\tvar texture = ImageTexture.new()\n"
                   "\t\ttexture.create_from_image(image, 0) # no filter, no mipmaps, no repeat\n"
                   "\t\tmaterial.set_shader_param(name, texture)\n");
}

/* The view's script: the camera and the light where strata's default view
 * has them. */
static void view_script(st_text *t, const st_map *m)
{
    st_render_params rp = st_render_default_for(m, VIEW_W, VIEW_H);
    float cam[3], right[3], up[3], fwd[3], back[3], g[3], l[3];
    st_camera_basis(m, &rp, cam, right, up, fwd);
    for (int i = 0; i < 3; i++)
        back[i] = -fwd[i];
    st_text_add(t,
                "# strata's default view of the relief (strata export --shader godot): the "
                "camera and the sun\n# where `strata render` has them for a %dx%d image.\n"
                "tool\nextends Spatial\n\n",
                VIEW_W, VIEW_H);
    godot_point(m, cam, g);
    say_vector(t, "CAMERA_EYE", g);
    godot_vector(right, g);
    say_vector(t, "CAMERA_X", g);
    godot_vector(up, g);
    say_vector(t, "CAMERA_Y", g);
    godot_vector(back, g);
    say_vector(t, "CAMERA_Z", g);
    default_light(m, l);
    godot_vector(l, g);
    st_text_add(t, "# toward the light (the material's u_light is the same, in map space)\n");
    say_vector(t, "LIGHT_TOWARD", g);
    st_text_add(t, "\nfunc _ready():\n"
                   "\tif has_node(\"Camera\"):\n"
                   "\t\t$Camera.transform = Transform(Basis(CAMERA_X, CAMERA_Y, CAMERA_Z), "
                   "CAMERA_EYE)\n"
                   "\tif has_node(\"Sun\"):\n"
                   "\t\tvar z = LIGHT_TOWARD.normalized()\n"
                   "\t\tvar x = Vector3(0, 1, 0).cross(z).normalized()\n"
                   "\t\t$Sun.transform = Transform(Basis(x, z.cross(x), z), Vector3())\n");
}

/* The relief alone, to instance in any scene: a Spatial with the Box, the
 * CubeMesh of the map's volume and the material. */
static void relief_scene(st_text *t, const st_map *m)
{
    float l[3], sc = scene_scale(m);
    default_light(m, l);
    st_text_add(t,
                "[gd_scene load_steps=5 format=2]\n\n"
                "[ext_resource path=\"strata_relief.shader\" type=\"Shader\" id=1]\n"
                "[ext_resource path=\"strata_relief.gd\" type=\"Script\" id=2]\n\n"
                "[sub_resource type=\"ShaderMaterial\" id=1]\n"
                "shader = ExtResource( 1 )\n"
                "shader_param/u_strata_shading = false\n"
                "shader_param/u_view = 0\n"
                "shader_param/u_shadows = 1\n"
                "shader_param/u_floor = 1\n"
                "shader_param/u_light = Vector3( %.9g, %.9g, %.9g )\n\n"
                "[sub_resource type=\"CubeMesh\" id=2]\n"
                "size = Vector3( %d, %.9g, %d )\n\n"
                "[node name=\"Relief\" type=\"Spatial\"]\n"
                "script = ExtResource( 2 )\n\n"
                "[node name=\"Box\" type=\"MeshInstance\" parent=\".\"]\n"
                "transform = Transform( %.9g, 0, 0, 0, %.9g, 0, 0, 0, %.9g, 0, 0, 0 )\n"
                "mesh = SubResource( 2 )\n"
                "material/0 = SubResource( 1 )\n",
                l[0], l[1], l[2], m->w, m->depth, m->h, sc, sc, sc);
}

/* The project's main scene: the relief, a camera, a sun and an
 * environment. */
static void view_scene(st_text *t)
{
    st_text_add(t,
                "[gd_scene load_steps=4 format=2]\n\n"
                "[ext_resource path=\"strata_relief.tscn\" type=\"PackedScene\" id=1]\n"
                "[ext_resource path=\"strata_view.gd\" type=\"Script\" id=2]\n\n"
                "[sub_resource type=\"Environment\" id=1]\n"
                "background_mode = 1\n"
                "background_color = Color( 0.62, 0.69, 0.78, 1 )\n"
                "ambient_light_color = Color( 0.55, 0.6, 0.68, 1 )\n"
                "ambient_light_energy = 0.6\n\n"
                "[node name=\"View\" type=\"Spatial\"]\n"
                "script = ExtResource( 2 )\n\n"
                "[node name=\"Relief\" parent=\".\" instance=ExtResource( 1 )]\n\n"
                "[node name=\"Camera\" type=\"Camera\" parent=\".\"]\n"
                "fov = %g\n"
                "near = %.9g\n"
                "far = %.9g\n\n"
                "[node name=\"Sun\" type=\"DirectionalLight\" parent=\".\"]\n"
                "shadow_enabled = true\n"
                "directional_shadow_max_distance = %.9g\n\n"
                "[node name=\"Environment\" type=\"WorldEnvironment\" parent=\".\"]\n"
                "environment = SubResource( 1 )\n",
                2.0 * ST_CAMERA_HALF_FOV_DEG, 0.01 * SCENE_SIZE, 10.0 * SCENE_SIZE,
                4.0 * SCENE_SIZE);
}

static void godot_readme(st_text *t, const st_map *m, bool smooth)
{
    st_text_add(
        t,
        "# The strata relief, as a Godot project\n\n"
        "Written by `strata export --shader godot` for a %dx%d map (%s surface). Run it with "
        "Godot 3.2\n(`godot3 --path .`), or open it in Godot's editor. Supported: Godot 3.2.3, "
        "the version this export\nwas run with (Debian 12's godot3 package, GLES3). Godot 4 is "
        "not supported.\n\n"
        "- `strata_relief.tscn` and `strata_relief.gd`: the relief alone, to instance in any "
        "scene. `Relief`\n  (a Spatial: move, turn and scale it) holds `Box`, a CubeMesh as "
        "large as the map's volume\n  (a texel a unit in its own space, scaled to make the map "
        "10 units wide) with the material. The\n  script loads `strata_atlas.f32`%s (raw "
        "little-endian float32) from its own folder\n  into the material, with no filtering, no "
        "mipmaps and no repeat: Godot 3's own EXR loader would\n  round the float32 textures to "
        "half floats, and rounded bounds no longer bound the surface.\n"
        "- `strata_relief.shader`: the relief's spatial shader, made from strata's own "
        "renderer (the exact\n  Max-Min search, the same source as `strata render`). It "
        "writes ALBEDO, NORMAL and DEPTH: Godot's\n  lights and fog shade it, it casts "
        "Godot's shadows onto the rest of a scene, and the rest of a\n  scene meets it by the "
        "depth test. It receives no Godot shadows: Godot 3 looks them up at the\n  box's "
        "face, not at the hit. Rays that meet nothing are discarded. Its uniforms: "
        "`u_strata_shading`\n  true draws strata's own lighting and shadows (the image of "
        "`strata render`), `u_light` is the\n  direction toward its light in map space (x, y "
        "along the map, z up), `u_shadows` 0 drops its\n  shadow ray, `u_floor` 0 discards "
        "the floor (h = 0 where no block is).\n"
        "- `strata_view.tscn` and `strata_view.gd`: the project's main scene, the relief with "
        "a camera at\n  strata's default view, a sun that casts shadows and an environment.\n"
        "- `project.godot`: written only where the folder has none. So export into a "
        "folder of its own and\n  copy the files into your project: an export into a "
        "folder of your project writes one there.\n\n"
        "## Into your own project\n\n"
        "Copy `strata_relief.tscn`, `strata_relief.gd`, `strata_relief.shader` and "
        "`strata_atlas.f32`%s\ninto one folder of the project (any folder: the scene and the "
        "script find the others beside\nthem), and instance `strata_relief.tscn` in your scene. "
        "It brings no camera, light or\nenvironment. The material culls front faces (it draws "
        "the faces away from the camera), so the\ncamera may go inside the volume. A new "
        "export into this folder replaces the files an export\nwrote here, and refuses to "
        "replace one you have changed since.\n",
        m->w, m->h, smooth ? "smooth" : "columns", smooth ? " and `strata_leaf.f32`" : "",
        smooth ? " and `strata_leaf.f32`" : "");
}

int st_godot_write(st_gpu_pyramid *p, const st_map *m, bool smooth, const char *dir)
{
    int atlas_nch = 0, leaf_nch = 0;
    int rc = write_raw(p->atlas, dir, "strata_atlas.f32", &atlas_nch);
    if (!rc && smooth)
        rc = write_raw(p->map, dir, "strata_leaf.f32", &leaf_nch);
    enum { N = 7 };
    st_text texts[N] = {{0}};
    if (!rc)
        rc = st_godot_shader(p, m, smooth, &texts[0]);
    if (!rc) {
        relief_script(&texts[1], p, smooth, atlas_nch, leaf_nch);
        relief_scene(&texts[2], m);
        view_script(&texts[3], m);
        view_scene(&texts[4]);
        godot_readme(&texts[5], m, smooth);
        st_text_add(&texts[6],
                    "; Written by strata export --shader godot: the strata relief.\n"
                    "config_version=4\n\n[application]\nconfig/name=\"strata relief\"\n"
                    "run/main_scene=\"res://strata_view.tscn\"\n\n[display]\n"
                    "window/size/width=%d\nwindow/size/height=%d\n\n[rendering]\n"
                    "quality/driver/driver_name=\"GLES3\"\n",
                    VIEW_W, VIEW_H);
    }
    const char *names[N] = {"strata_relief.shader", "strata_relief.gd", "strata_relief.tscn",
                            "strata_view.gd",       "strata_view.tscn", "README.md",
                            "project.godot"};
    for (int i = 0; i < N && !rc; i++) {
        char path[4200];
        struct stat sb;
        snprintf(path, sizeof path, "%s/%s", dir, names[i]);
        /* a project there stays the project's (Godot's editor rewrites it) */
        if (i == N - 1 && stat(path, &sb) == 0)
            continue;
        rc = texts[i].failed ? st_fail(ST_ERR_NOMEM, "out of memory")
                             : st_text_write(path, texts[i].s);
    }
    for (int i = 0; i < N; i++)
        free(texts[i].s);
    return rc;
}
