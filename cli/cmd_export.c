#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "afile.h"
#include "args.h"
#include "commands.h"
#include "export.h"
#include "gpu/gpu.h"
#include "headless.h"
#include "io.h"
#include "normals.h"
#include "result.h"

/* The rounding a file's samples bring, as a warning at the command's end.
 * `largest` is the largest magnitude written (1 for heights). */
static void warn_precision(const char *cmd, const char *file, bool half, double largest)
{
    char eb[8];
    const char *ext = st_path_ext(file, eb);
    if (!strcmp(ext, "exr") && half) {
        /* a half float near v has 10 bits after its leading one */
        double step = ldexp(1.0, (int)floor(log2(largest > 0.0 ? largest : 1.0)) - 10);
        st_cmd_note(cmd, "warning", "'%s' stores half floats: values near %g are rounded to steps "
                    "of %g", file, largest, step);
    } else if (!strcmp(ext, "tga")) {
        st_cmd_note(cmd, "warning", "'%s' stores 8 bits: values are rounded to steps of 1/255 "
                    "(0.0039)", file);
    }
}

/* Takes "--shader KIND DIR" out of argv (the option table has one value per
 * option). Returns ST_ERR_ARG when it is incomplete or given twice. */
static int take_shader(int *argc, char **argv, const char **kind, const char **dir)
{
    for (int i = 0; i < *argc; i++) {
        if (strcmp(argv[i], "--shader"))
            continue;
        if (*kind)
            return st_fail(ST_ERR_ARG, "--shader is given twice");
        if (i + 2 >= *argc || argv[i + 1][0] == '-' || argv[i + 2][0] == '-')
            return st_fail(ST_ERR_ARG, "--shader takes a kind and a folder: --shader glsl|godot "
                                       "DIR");
        *kind = argv[i + 1];
        *dir = argv[i + 2];
        for (int k = i; k + 3 < *argc; k++)
            argv[k] = argv[k + 3];
        *argc -= 3;
        i--;
    }
    if (*kind && strcmp(*kind, "glsl") && strcmp(*kind, "godot"))
        return st_fail(ST_ERR_ARG, "--shader: unknown kind '%s' (expected glsl or godot)", *kind);
    return ST_OK;
}

/* --shader in the table, for its help: take_shader has taken every
 * "--shader KIND DIR" out of argv before the table is parsed. */
static int shader_in_table(const char *opt, const char *value, void *out)
{
    (void)value;
    (void)out;
    return st_fail(ST_ERR_ARG, "%s takes a kind and a folder: --shader glsl|godot DIR", opt);
}

/* The folder of a --layers PREFIX (out/ of out/default), made when it is
 * missing, as --shader makes its own. */
static int make_prefix_dir(const char *prefix)
{
    const char *slash = strrchr(prefix, '/');
    if (!slash || slash == prefix)
        return ST_OK;
    char dir[4096];
    snprintf(dir, sizeof dir, "%.*s", (int)(slash - prefix), prefix);
    if (mkdir(dir, 0777) != 0 && errno != EEXIST)
        return st_fail(ST_ERR_IO, "--layers: cannot create the folder '%s': %s", dir,
                       strerror(errno));
    return ST_OK;
}

/* Before the work: the folder of --shader is one, or can be made in a
 * folder there is (the export makes it only once its textures fit). */
static int shader_dir_usable(const char *dir)
{
    struct stat sb;
    if (stat(dir, &sb) == 0)
        return S_ISDIR(sb.st_mode) ? ST_OK
                                   : st_fail(ST_ERR_IO, "--shader: '%s' is not a folder", dir);
    char parent[4096];
    snprintf(parent, sizeof parent, "%s", dir);
    size_t n = strlen(parent);
    while (n > 1 && parent[n - 1] == '/')
        parent[--n] = '\0';
    char *slash = strrchr(parent, '/');
    if (!slash)
        snprintf(parent, sizeof parent, ".");
    else
        slash[slash == parent ? 1 : 0] = '\0';
    if (stat(parent, &sb) != 0 || !S_ISDIR(sb.st_mode))
        return st_fail(ST_ERR_IO, "--shader: cannot create the folder '%s': '%s' is not a folder",
                       dir, parent);
    return ST_OK;
}

int st_cmd_export(int argc, char **argv)
{
    const char *cmd = "export", *path = NULL, *hfile = NULL, *nxfile = NULL, *nyfile = NULL,
               *prefix = NULL;
    bool half = false;
    int conv = ST_NORMALS_GL, units = 0, surface = ST_SURFACE_SMOOTH, tiff = 0;
    const char *shader = NULL, *shader_dir = NULL, *backend = NULL;
    static const char *const unit_names[] = {"heights", "source", NULL};
    static const char *const tiff_names[] = {"float32", "uint16", NULL};
    st_load_opts lo = {0};
    static const char *const convs[] = {"gl", "dx", NULL}; /* st_normal_conv order */
    const st_opt opts[] = {
        ST_OPT("--height", ST_OPT_STR, &hfile, .arg = "FILE",
               .help = "Writes the height map as its extension says: .exr float32 (half with "
                       "--half), .tif float32 (16 bits with --tiff uint16, and the GeoTIFF tags "
                       "of a map imported from a GeoTIFF), .png 16 bits, .tga 8 bits, or RAW16 "
                       "(.r16, .raw: one height per texel, the top surface). A classic height "
                       "field goes into TIFF, PNG and TGA as one grey channel, a multi-layer "
                       "map as R,G,B,A."),
        ST_OPT("--normals-x", ST_OPT_STR, &nxfile, .arg = "FILE",
               .help = "Writes the x components of the paper's normal maps, one channel per "
                       "surface (R: top of block 1, G: its bottom, B: top of block 2, A: its "
                       "bottom): an .exr or float32 .tif holds them in -1..1, a .png or uint16 "
                       ".tif (16 bits) or .tga (8 bits) as 0.5 + 0.5 x."),
        ST_OPT("--normals-y", ST_OPT_STR, &nyfile, .arg = "FILE",
               .help = "Writes the y components of the normal maps, as --normals-x writes the "
                       "x."),
        ST_OPT("--layers", ST_OPT_STR, &prefix, .arg = "PREFIX",
               .help = "Writes PREFIX_layerN.png (a 16-bit grey height, 0 where the surface is "
                       "absent) and PREFIX_layerN_normal.png (a 16-bit RGB normal) for each "
                       "surface the map uses; PREFIX's folder is made when missing."),
        ST_OPT("--normals", ST_OPT_CHOICE, &conv, .choices = convs,
               .help = "The normals' y convention: gl (+Y toward the top of the image, as "
                       "OpenGL) or dx (+Y down the image, as DirectX)."),
        ST_OPT("--half", ST_OPT_FLAG, &half,
               .help = "Writes the EXR height and normal maps in half floats instead of float32 "
                       "(a warning says the rounding step); the textures of --shader stay "
                       "float32."),
        ST_OPT("--tiff", ST_OPT_CHOICE, &tiff, .choices = tiff_names,
               .help = "The samples of the TIFF files written: float32 (heights as they are, "
                       "source units as floats) or uint16 (heights in 0..1 as codes 0..65535, "
                       "or whole source units with --units source)."),
        ST_OPT("--units", ST_OPT_CHOICE, &units, .choices = unit_names,
               .help = "The values of the height files: heights (in 0..1) or source (a map "
                       "imported with --normalize in the file's own values: metres into EXR or "
                       "float32 TIFF, the original integer codes into 16-bit TIFF, PNG16 or "
                       "RAW16)."),
        ST_OPT("--shader", ST_OPT_FN, NULL, .fn = shader_in_table, .arg = "glsl|godot DIR",
               .help = "Writes what an engine needs to draw the relief as strata does into "
                       "DIR, made when missing. glsl: the renderer as a GLSL 330 core material on "
                       "a "
                       "mesh (strata_material.vert and .frag: model, view and projection "
                       "matrices, the hit's depth written, a miss discarded) and as a "
                       "full-screen pass (strata_relief.vert and .frag), the textures they read "
                       "as float32 EXR, the map's uniforms (strata_relief.uniforms) and a README "
                       "on drawing them. godot: a Godot 3 project folder that runs as it is "
                       "(godot3 --path DIR): the relief on a box with strata's default camera "
                       "and a light, its spatial shader made from the same source, and a "
                       "script that loads the textures as float32. Runs on the GPU "
                       "(--backend); the atlas texture has to fit the GPU in one piece."),
        ST_OPTS_LOAD(&lo),
        ST_OPT_RAW_SIZE(&lo),
        ST_OPTS_SURFACE(&surface),
        ST_OPT_BACKEND(&backend),
        {0}};
    if (take_shader(&argc, argv, &shader, &shader_dir) || st_opts_parse(argc, argv, opts, &path))
        return st_cmd_error(cmd);
    if (!path || (!hfile && !nxfile && !nyfile && !prefix && !shader)) {
        st_fail(ST_ERR_ARG, "needs a MAP and at least one of --height, --normals-x, --normals-y, "
                            "--layers, --shader glsl|godot DIR");
        return st_cmd_error(cmd);
    }
    if (prefix && (!prefix[0] || prefix[strlen(prefix) - 1] == '/')) {
        st_fail(ST_ERR_ARG, "--layers '%s': the prefix needs a name (out/rock writes "
                "out/rock_layer0.png ..)", prefix);
        return st_cmd_error(cmd);
    }
    char eb[8];
    bool any_exr = false, any_tiff = false;
    for (int i = 0; i < 3; i++) {
        const char *f = i == 0 ? hfile : i == 1 ? nxfile : nyfile;
        const char *ext = f ? st_path_ext(f, eb) : "";
        any_exr |= !strcmp(ext, "exr");
        any_tiff |= !strcmp(ext, "tif") || !strcmp(ext, "tiff");
    }
    bool tiff_given = false;
    for (int i = 1; i < argc; i++)
        tiff_given |= !strcmp(argv[i], "--tiff") || !strncmp(argv[i], "--tiff=", 7);
    if (tiff_given && !any_tiff) {
        st_fail(ST_ERR_ARG, "--tiff applies to the height and normal maps written as .tif, and "
                            "this export writes none");
        return st_cmd_error(cmd);
    }
    st_height_opts ho = {
        .half = half, .tiff_bits = tiff == 1 ? 16 : 32, .source_units = units == 1};
    if (half && !any_exr) {
        st_fail(ST_ERR_ARG, "--half applies to the height and normal maps written as EXR, and this "
                "export writes none%s", shader ? " (the textures of --shader stay float32)" : "");
        return st_cmd_error(cmd);
    }
    /* no file written twice, and none over the map it is made from */
    const char *names[3] = {"--height", "--normals-x", "--normals-y"};
    const char *files[3] = {hfile, nxfile, nyfile};
    for (int i = 0; i < 3; i++) {
        if (files[i] && st_cmd_same_file(files[i], path)) {
            st_fail(ST_ERR_ARG, "%s '%s' is the input map: it would be written over", names[i],
                    files[i]);
            return st_cmd_error(cmd);
        }
        for (int j = 0; j < i; j++)
            if (files[i] && files[j] && st_cmd_same_file(files[i], files[j])) {
                st_fail(ST_ERR_ARG, "%s and %s both name '%s'", names[j], names[i], files[i]);
                return st_cmd_error(cmd);
            }
    }
    if (shader && shader_dir_usable(shader_dir))
        return st_cmd_error(cmd);
    /* nor over the files of --shader, nor over the map with them */
    st_engine engine = shader && !strcmp(shader, "godot") ? ST_ENGINE_GODOT : ST_ENGINE_GLSL;
    const char *const *shader_files = st_gpu_export_files(engine);
    for (int k = 0; shader && shader_files[k]; k++) {
        char f[4200];
        size_t len = strlen(shader_dir);
        while (len > 1 && shader_dir[len - 1] == '/')
            len--;
        snprintf(f, sizeof f, "%.*s/%s", (int)len, shader_dir, shader_files[k]);
        for (int i = 0; i < 3; i++)
            if (files[i] && st_cmd_same_file(files[i], f)) {
                st_fail(ST_ERR_ARG, "%s '%s' is a file --shader writes", names[i], files[i]);
                return st_cmd_error(cmd);
            }
        if (st_cmd_same_file(path, f)) {
            st_fail(ST_ERR_ARG, "--shader would write over the input map '%s'", path);
            return st_cmd_error(cmd);
        }
    }
    /* every file can be written, before the first is */
    for (int i = 0; i < 3; i++)
        if (files[i] && st_afile_can_write(files[i]))
            return st_cmd_error(cmd);
    st_map *m = NULL;
    if (st_cmd_load_map(cmd, path, &lo, &m, NULL))
        return st_cmd_error(cmd);
    /* the shader first: where the GPU cannot hold its textures, nothing is
     * written */
    int rc = ST_OK;
    if (shader) {
        st_gl_context ctx;
        st_gpu *g = NULL;
        rc = st_cmd_gpu_open(backend, &ctx, &g);
        if (!rc) {
            rc = st_gpu_export_shader(g, m, (st_surface)surface, engine, shader_dir);
            st_cmd_gpu_close(&ctx, &g);
        }
        size_t len = strlen(shader_dir);
        while (len > 1 && shader_dir[len - 1] == '/')
            len--; /* engine/ says engine/, not engine// */
        if (!rc && engine == ST_ENGINE_GODOT)
            printf("wrote a Godot 3 project of the %s relief to %.*s/ (run it with godot3 "
                   "--path %.*s; README.md says how to use it in your own)\n",
                   st_surface_name((st_surface)surface), (int)len, shader_dir, (int)len,
                   shader_dir);
        else if (!rc)
            printf("wrote the %s relief material, its textures and uniforms to %.*s/ "
                   "(README.md says how to draw it)\n",
                   st_surface_name((st_surface)surface), (int)len, shader_dir);
    }
    float *nx = NULL, *ny = NULL; /* only when a file takes them */
    if (!rc && (nxfile || nyfile || prefix))
        rc = st_export_normals(m, (st_normal_conv)conv, &nx, &ny);
    double largest = 1.0; /* the largest value a height file holds */
    if (units == 1 && m->units.set)
        largest = fmax(fabs(m->units.at0), fabs(m->units.at1));
    if (!rc && hfile) {
        size_t dropped = 0;
        rc = st_export_height(hfile, m, &ho, &dropped);
        if (!rc) {
            warn_precision(cmd, hfile, half, largest);
            printf("wrote %s\n", hfile);
            double rounded = units == 1 ? st_units_rounding(m, hfile, ho.tiff_bits) : 0.0;
            if (rounded > 0.0)
                st_cmd_note(cmd, "warning",
                            "'%s' stores whole source units: values were "
                            "rounded by up to %.3g (an .exr or a float32 .tif keeps "
                            "them as floats)",
                            hfile, rounded);
            char eb[8];
            const char *ext = st_path_ext(hfile, eb);
            /* RAW16 holds no size: a square one reads back by its length */
            if (m->w != m->h && (!strcmp(ext, "r16") || !strcmp(ext, "raw")))
                st_cmd_note(cmd, "note",
                            "'%s' is %dx%d, which RAW16 does not record: read it "
                            "back with --raw-size %dx%d",
                            hfile, m->w, m->h, m->w, m->h);
        }
        if (!rc && dropped)
            st_cmd_note(cmd, "note", "'%s' holds one height per texel, the top surface; %zu "
                        "texels have more layers (--layers writes each)", hfile, dropped);
    }
    const char *nfiles[2] = {nxfile, nyfile};
    float *nmaps[2] = {nx, ny};
    for (int i = 0; i < 2 && !rc; i++) {
        if (!nfiles[i])
            continue;
        rc = st_export_normal_map(nfiles[i], m, nmaps[i], &ho);
        if (!rc) {
            warn_precision(cmd, nfiles[i], half, 1.0);
            printf("wrote %s\n", nfiles[i]);
        }
    }
    if (!rc && prefix) {
        int surfaces = st_export_surfaces(m);
        rc = make_prefix_dir(prefix);
        if (!rc)
            rc = st_export_layers(prefix, m, nx, ny, surfaces, units == 1);
        double rounded = !rc && units == 1 ? st_units_rounding(m, "layer.png", 0) : 0.0;
        if (rounded > 0.0)
            st_cmd_note(cmd, "warning",
                        "'%s_layerN.png' store whole source units: values were rounded by up "
                        "to %.3g (--height FILE.exr keeps them as floats)",
                        prefix, rounded);
        if (!rc && surfaces == 0)
            printf("the map is empty: no layer files\n");
        else if (!rc)
            printf("wrote %s_layer0.png .. %s_layer%d_normal.png: %d surface%s, a 16-bit height "
                   "and an RGB normal each\n", prefix, prefix, surfaces - 1, surfaces,
                   surfaces == 1 ? "" : "s");
    }
    free(nx);
    free(ny);
    st_map_destroy(&m);
    if (rc)
        return st_cmd_error(cmd);
    return 0;
}
