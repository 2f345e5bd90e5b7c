/* gpu.h: the GPU side of strata on OpenGL 3.3 core: the Max-Min pyramid built
 * and updated by render-to-texture, the ray search, the renderer, render
 * targets, and the GPU mirror of a document.
 *
 * A st_gpu wraps a context somebody else created (context.h): it loads the GL
 * 3.3 core functions through the context, checks the version, and owns the
 * programs and buffers it makes. Everything here needs that context current,
 * on one thread. Objects are opaque; each has a create that writes *out and
 * a destroy that takes a pointer to it, accepts NULL and sets it to NULL.
 * Every object must be destroyed before the st_gpu it was made with.
 *
 * The pyramid keeps one RGBA32F texture per level, each with its own FBO made
 * once, so a pass reads level k-1 and writes level k of different textures: no
 * feedback loop and no texture state to change between passes. Level 0 is
 * updated by uploading only the dirty rectangles of the CPU master map; level
 * k >= 1 by drawing the reduce shader over that level's dirty rectangles only,
 * in one draw per level. Nothing outside those rectangles is written or
 * cleared.
 *
 * GL state contract: every public call leaves the caller's framebuffer
 * bindings, program, viewport, active texture unit, the textures bound on
 * units 0..24, the vertex array and array buffer, the pixel pack buffer,
 * the pixel pack and unpack alignments and row lengths, and the blend,
 * depth and scissor tests as it
 * found them, so a caller can interleave rebuilds, traces and renders with
 * its own drawing.
 *
 * Errors: ST_ERR_UNSUPPORTED (the driver lacks something, an incomplete
 * framebuffer, a shader that does not compile), ST_ERR_LIMIT (over the GPU's
 * texture size), ST_ERR_NOMEM, ST_ERR_ARG (a method the call cannot run).
 */
#ifndef ST_GPU_H
#define ST_GPU_H

#include <stdbool.h>
#include <stddef.h>

#include "doc.h"
#include "gpu/context.h"
#include "map.h"
#include "pyramid.h"
#include "trace.h"
#include "view.h"

typedef struct st_gpu st_gpu;

typedef struct st_gpu_info {
    char renderer[160], version[160];
    bool timer_queries;
    int max_texture_size;
    /* textures live in system memory (a software renderer: llvmpipe,
     * softpipe): their bytes are checked against free memory before they
     * are made (alloc.h, st_memory_free), as the driver would grant them
     * and the kernel then stop the process */
    bool host_memory;
} st_gpu_info;

/* Level-0 textures (and the smooth model's map copy) of more than `bytes` are
 * made in four pages (2 x 2 textures, each a quarter of the map) rather than
 * one; 0, the default, splits only those the driver refuses in one piece.
 * For tests, and for drivers that accept textures they cannot hold. */
void st_gpu_set_texture_limit(st_gpu *g, size_t bytes);
/* Makes the GPU's largest texture side `size` where that is less than the
 * driver's, as on an older GPU (0: the driver's). A map's level 0 (and map
 * copy) wider or taller than it is made in pages; a map more than twice as
 * wide or tall is refused. For tests. */
void st_gpu_set_texture_size(st_gpu *g, int size);

/* `ctx` must be current and outlive the st_gpu. */
int st_gpu_create(st_gl_context *ctx, st_gpu **out);
void st_gpu_destroy(st_gpu **g);

/* Runs fn(user) and then puts back the state of the contract above, for
 * drawing of the caller's own in the middle of GPU work (a progress hook
 * that draws while a pyramid is being built); whatever st_gpu_keep_state
 * says, since the state then is the work's. */
void st_gpu_preserving(st_gpu *g, void (*fn)(void *user), void *user);

/* Whether public calls keep the caller's GL state as the contract above
 * says (`keep`, the default: each saves it once, which costs some 40
 * glGet calls, and puts it back), or leave the rest state instead, which
 * costs no glGet: both framebuffers 0, program 0, texture unit 0 active,
 * vertex array, array buffer and pixel pack buffer 0, pixel pack and unpack
 * alignments 4 and row lengths 0, blend, depth and scissor tests off; the
 * textures bound as the call left them. For a caller that sets the state
 * its own drawing needs before it draws, and draws every frame: the
 * editor. */
void st_gpu_keep_state(st_gpu *g, bool keep);
const st_gpu_info *st_gpu_get_info(const st_gpu *g);
/* Waits until the GPU has finished everything drawn so far (for timing). */
void st_gpu_finish(st_gpu *g);

/* Calls fn for every program the GPU half may build, in every variant of
 * its #defines (vertex and fragment shaders as st_shader_program takes
 * them; `defines` may be NULL): for a strict compiler's check of what the
 * driver alone would accept. Needs no GL context. */
void st_gpu_each_program(void (*fn)(const char *vert, const char *frag, const char *defines,
                                    void *user),
                         void *user);

/* ---- render targets ---- */

typedef enum st_gpu_format {
    ST_GPU_RGBA8 = 0,
    ST_GPU_RGBA32F,
    ST_GPU_RG32F,
    ST_GPU_R32F
} st_gpu_format;

/* Zero fields mean the defaults: RGBA8, one colour attachment. */
typedef struct st_gpu_target_desc {
    int width, height;
    st_gpu_format format;
    int attachments; /* 1 or 2 colour textures of the same format */
    /* one attachment only: 4 keeps it in pages, 2 x 2 textures that split
     * it at the middle of each side (the first page of a side has the extra
     * texel of an odd one), for a texture too big for the driver in one
     * piece */
    int pages;
} st_gpu_target_desc;

typedef struct st_gpu_target st_gpu_target;

/* A texture (or two) and a framebuffer drawing into it, checked complete
 * once here. Errors: ST_ERR_LIMIT, ST_ERR_UNSUPPORTED, ST_ERR_NOMEM. */
int st_gpu_target_create(st_gpu *g, const st_gpu_target_desc *d, st_gpu_target **out);
void st_gpu_target_destroy(st_gpu_target **t);
/* The bytes of a target's textures (0 for NULL). */
size_t st_gpu_target_bytes(const st_gpu_target *t);
/* Reads attachment `i` back: w*h*4 bytes (RGBA8) or floats (RGBA32F, pages
 * put together), or w*h*2 / w*h floats for RG32F / R32F, bottom row first as
 * GL stores it. */
int st_gpu_target_read(st_gpu_target *t, int i, void *out);
/* The three calls below act on a target in one piece (a paged target's
 * first page only): renders and frames, never pages. */
/* Copies the pixels `src` of the target, unscaled, onto the bound draw
 * framebuffer with the target's corner at (x, y). */
void st_gpu_target_blit_part(st_gpu_target *t, st_rect src, int x, int y);
/* Makes the target the draw framebuffer, with a viewport over all of it. */
void st_gpu_target_bind(st_gpu_target *t);
/* Copies the target onto the bound draw framebuffer's rectangle (x, y, w, h),
 * filtered linearly (the editor's reduced-resolution frames). */
void st_gpu_target_blit(st_gpu_target *t, int x, int y, int w, int h);

/* ---- the pyramid ---- */

typedef struct st_gpu_pyramid st_gpu_pyramid;

/* Zero fields mean the defaults: the smooth model's pyramid of footprint
 * bounds, the gap reduction, an atlas in as few channels as the map allows,
 * exact for every method. A smooth pyramid also keeps the map's texels for
 * the search's leaf test (in as few channels as they need), and computes its
 * bounds on the GPU from them. */
typedef struct st_gpu_pyramid_desc {
    st_surface surface;
    st_reduce reduce;
    bool display;   /* the search may use the one-block hull (2 channels) for the gap pyramid */
    bool full;      /* always 4 channels (to measure the saving) */
    bool no_atlas;  /* search the level textures directly (the path of the largest maps) */
    /* a pyramid of the other reduction over the same map and surface model,
     * kept up to date beside this one: the two share level 0 and the map
     * copy where their formats agree; NULL: none. Either may be destroyed
     * first. */
    st_gpu_pyramid *share;
    /* `share` holds the map as it is now (nothing changed since it was made
     * or last updated): the shared textures are not written again, nor the
     * footprint bounds computed again. Without it they are, from the map. */
    bool share_current;
} st_gpu_pyramid_desc;

typedef struct st_gpu_pyramid_info {
    int levels;
    bool atlas;   /* the search reads one atlas texture */
    int channels; /* channels the search reads */
    int store;    /* channels each level texture holds: 1 for a classic height field, else 4 */
    int texels;   /* channels of the texture the map's texels go to: as store, or 2 for one block */
    int pages;    /* 4 when level 0 is kept in pages, else 1 */
    int texel_pages; /* the same for the texture the map's texels go to */
} st_gpu_pyramid_info;

typedef struct st_gpu_rebuild_info {
    size_t tiles_uploaded; /* level-0 rectangles uploaded */
    size_t texels_reduced;
    int passes;
    double gpu_ms; /* from a timer query when timed, else wall time of glFinish */
    bool timed;
} st_gpu_rebuild_info;

/* Allocates the level textures and builds the whole pyramid of `m`
 * (`d` may be NULL: the defaults). */
int st_gpu_pyramid_create(st_gpu *g, const st_map *m, const st_gpu_pyramid_desc *d,
                          st_gpu_pyramid **out);
/* The same, for a caller that has no more use for the map's texels: they
 * are freed as soon as they are on the GPU (st_map_release_texels; `m` keeps
 * its size and depth), which lowers the peak by one copy of the map. A
 * failure after that reads them back into `m` where memory allows. */
int st_gpu_pyramid_create_releasing(st_gpu *g, st_map *m, const st_gpu_pyramid_desc *d,
                                    st_gpu_pyramid **out);
void st_gpu_pyramid_destroy(st_gpu_pyramid **p);
void st_gpu_pyramid_get_info(const st_gpu_pyramid *p, st_gpu_pyramid_info *out);
/* The bytes of the pyramid's textures. */
size_t st_gpu_pyramid_bytes(const st_gpu_pyramid *p);
/* Of system memory, the most that st_gpu_pyramid_create would take over m
 * for its textures: 0 on a GPU with memory of its own, else their bytes as
 * if every texel needed every channel the map stores (its texels may be
 * released). */
size_t st_gpu_pyramid_host_bytes(st_gpu *g, const st_map *m, const st_gpu_pyramid_desc *d);
/* The same for a pyramid that will share level 0 and the map copy with a
 * partner made before it (d->share is not made yet): its levels above. */
size_t st_gpu_pyramid_host_bytes_above(st_gpu *g, const st_map *m, const st_gpu_pyramid_desc *d);

/* Uploads the level-0 rectangles rects[0] from `m` (for a smooth pyramid:
 * into its copy of the map, then the bounds of rects[0] are recomputed; the
 * rectangles must include the one-texel border of what changed), then
 * reduces levels 1 .. top over rects[k]. `top` < levels lets the caller skip
 * levels it knows did not change (the CPU pyramid update reports them). */
int st_gpu_pyramid_update(st_gpu_pyramid *p, const st_map *m,
                          const st_level_rects rects[ST_MAX_LEVELS], int top,
                          st_gpu_rebuild_info *info);

/* Uploads all of level 0 and reduces every level: the full rebuild the
 * incremental one is measured against. */
int st_gpu_pyramid_rebuild_full(st_gpu_pyramid *p, const st_map *m, st_gpu_rebuild_info *info);

/* Reads level k back (w*h*ch floats: the first ch of R, G, B, A). */
int st_gpu_pyramid_read(st_gpu_pyramid *p, int k, float *out, int ch);
/* Every level the CPU pyramid `out` stores (levels >= 1: level 0 is the
 * map, or the footprint bounds the CPU computes from it), read back into
 * it; `out` has the GPU pyramid's sizes. With `bounds`, the smooth model's
 * level 0 is read back too, into a new array of out->lv[0].ch channels a
 * texel that the caller frees (NULL for the column model). Errors:
 * ST_ERR_NOMEM, those of the read. */
int st_gpu_pyramid_read_all(st_gpu_pyramid *p, st_pyramid *out, float **bounds);

/* Reads every level back and compares it with `ref` (a CPU pyramid of m,
 * with the same surface model and reduction), bit for bit, and the search
 * atlas with the channels it keeps of them; the smooth model's level 0 with
 * the bounds computed from m. ST_ERR_VALUE names the first differing level
 * and texel. */
int st_gpu_pyramid_compare(st_gpu_pyramid *p, const st_pyramid *ref, const st_map *m);

/* The same against a CPU full rebuild of `m`, and for the smooth model also
 * the map texels its leaf test reads. */
int st_gpu_pyramid_check(st_gpu_pyramid *p, const st_map *m);

/* ---- the search ---- */

/* Traces the pinned grid of `dir` from height `start` (see trace.h) with a
 * method other than exact, on the pyramid of the method's reduction (any
 * for relief). Writes gw*gh*4 floats: x, y, h, iterations; -1 on misses.
 * `stats` and `gpu_ms` may be NULL. */
int st_gpu_trace_grid(st_gpu *g, st_gpu_pyramid *p, const st_trace_opts *opts, const float dir[3],
                      float start, int gw, int gh, float *hits, st_trace_stats *stats,
                      double *gpu_ms);

/* ---- normals ---- */

/* The paper's two normal maps on the GPU (NX and NY, RGBA32F), computed
 * from level 0 of a pyramid by one pass with two render targets, with the
 * code the renderer runs where a ray hits (shaders/normals.glsl): the way
 * that code is checked against core/normals.c. */
typedef struct st_gpu_normals st_gpu_normals;

/* Computes both maps for the whole map. `depth` is the map's relief depth. */
int st_gpu_normals_create(st_gpu *g, st_gpu_pyramid *p, float depth, st_gpu_normals **out);
void st_gpu_normals_destroy(st_gpu_normals **n);

/* Reads both maps back (w*h*4 floats each). */
int st_gpu_normals_read(st_gpu_normals *n, float *nx, float *ny);

/* ---- the renderer ---- */

/* Renders the map's relief volume. `p` is the pyramid of the method's
 * reduction; `paper` (may be NULL unless the view is ST_VIEW_INVERSIONS) the
 * paper pyramid. The column model's normals are computed where rays hit,
 * from the texels of level 0 (no normal maps). Writes width*height RGBA8,
 * top row first; alpha is 255 where a ray hit solid, 128 on the floor (h = 0
 * inside the map) and 0 elsewhere.
 * `gpu_ms` (may be NULL) gets the GPU time of the frame. */
int st_gpu_render(st_gpu *g, const st_map *m, st_gpu_pyramid *p, st_gpu_pyramid *paper,
                  const st_render_params *rp, unsigned char *rgba, double *gpu_ms);

/* What a view costs, over its pixels, as the renderer counts it. */
typedef struct st_render_cost {
    size_t pixels;
    size_t entered;       /* pixels whose camera ray enters the volume */
    size_t solid, floor;  /* pixels whose camera ray hit solid, the floor */
    size_t capped;        /* pixels with a ray stopped by the iteration cap */
    size_t shadowed;      /* pixels that traced a shadow ray */
    double camera_iters, shadow_iters, fetches; /* sums over the pixels */
    int camera_max, pixel_max; /* the most iterations of one camera ray, of one pixel */
} st_render_cost;
/* Adds n pixels of an ST_VIEW_COST image (4 floats a pixel) to `c`. */
void st_render_cost_add(st_render_cost *c, const float *px, size_t n);
/* Renders view `rp` as ST_VIEW_COST (rp->view is ignored) and sums it into
 * `out` (zeroed first). `gpu_ms` may be NULL. */
int st_gpu_render_cost(st_gpu *g, const st_map *m, st_gpu_pyramid *p, st_gpu_pyramid *paper,
                       const st_render_params *rp, st_render_cost *out, double *gpu_ms);
/* Draws the view into `target` (NULL: the bound draw framebuffer) at
 * (vx, vy), rp->width x rp->height pixels (ST_VIEW_COST needs a target of
 * RGBA32F). */
int st_gpu_render_draw(st_gpu *g, const st_map *m, st_gpu_pyramid *p, st_gpu_pyramid *paper,
                       const st_render_params *rp, st_gpu_target *target, int vx, int vy,
                       double *gpu_ms);

/* ---- the GPU mirror of a document ---- */

/* A GPU pyramid beside each pyramid the document keeps. It listens to the
 * document (doc.h): every st_doc_rebuild uploads the dirty tiles and reduces
 * the dirty rectangles on the GPU (skipping the levels the CPU update found
 * unchanged); --check compares it with the full rebuild.
 * The document must outlive it. */
typedef struct st_gpu_doc st_gpu_doc;

int st_gpu_doc_create(st_gpu *g, st_doc *d, st_gpu_doc **out);
/* The same, for a document with no edits yet (a map just opened): the map's
 * texels are freed as soon as they are on the GPU, and read back from it
 * when the CPU first needs them (st_doc_texels), so that until then the map
 * is held once, not twice. A document with edits keeps its texels. On a
 * failure after the texels were freed, they are read back from the GPU
 * before its textures go, where memory allows; else the document has none
 * left and must be destroyed. If the mirror goes while they are away, they
 * go with it: destroy the document too, or call st_doc_texels first. */
int st_gpu_doc_create_releasing(st_gpu *g, st_doc *d, st_gpu_doc **out);
/* Follows the document's set of pyramids after st_doc_want: builds the GPU
 * copies of new ones, frees those of pyramids it dropped. The document's
 * unbuilt pyramids are read back from these copies when the CPU first needs
 * them (st_doc_build_pyramids). Texels that are away come back first when a
 * copy is made or freed. */
int st_gpu_doc_sync(st_gpu_doc *gd);
/* With time_later: takes in the rebuild times the GPU has by now, without
 * waiting; true when a time came in. */
bool st_gpu_doc_poll(st_gpu_doc *gd);
/* Stops listening to the document and frees the GPU objects. */
void st_gpu_doc_destroy(st_gpu_doc **gd);
/* The GPU pyramid beside the document's pyramid k, or NULL. */
st_gpu_pyramid *st_gpu_doc_pyramid(const st_gpu_doc *gd, st_pyr k);
/* Reduce passes drawn, and the GPU time of the rebuilds summed (with
 * st_gpu_doc_time_later: as far as the times came in), in ms. */
size_t st_gpu_doc_passes(const st_gpu_doc *gd);
double st_gpu_doc_ms(const st_gpu_doc *gd);
/* For a caller that draws every frame (the editor): rebuilds are timed
 * without waiting for the GPU, their times summed as they come in (at the
 * next rebuilds, or st_gpu_doc_poll); st_gpu_doc_last_ms is the last one. */
void st_gpu_doc_time_later(st_gpu_doc *gd, bool later);
double st_gpu_doc_last_ms(const st_gpu_doc *gd);

/* ---- frames whose cost follows what changed (frame.c) ---- */

typedef struct st_frame st_frame;

typedef struct st_frame_info {
    bool drawn;     /* anything was rendered by this update */
    int level;      /* the resolution shown: 0 full, 1 half, 2 quarter, 3 eighth (-1: none yet) */
    st_rect pixels; /* the last region rendered, in that level's pixels (GL origin) */
    bool complete;  /* full resolution, nothing left to refine or redraw */
    int samples;    /* at full resolution, the samples a pixel its image has (1: the exact one) */
    bool settled;   /* complete, and every sample gathered: nothing left to draw */
} st_frame_info;

/* The samples a pixel a still view gathers at most (st_frame_set_samples). */
#define ST_FRAME_SAMPLES 16

int st_frame_create(st_gpu *g, st_frame **out);
void st_frame_destroy(st_frame **f);

/* Everything changed (another document): the next update starts anew. */
void st_frame_invalidate(st_frame *f);

/* The map changed over `texels` since the last update (accumulated). */
void st_frame_map_changed(st_frame *f, st_rect texels);

/* Brings the view up to date, doing as little as the changes need: a new
 * view (anything in rp but the cursor differs from the last update) is drawn
 * at once at a half, a quarter or an eighth of the resolution, the finest
 * that takes 10 ms of GPU time or less at what a pixel has cost lately;
 * each later update draws the full resolution band by band while
 * `budget_ms` lasts by that cost (the bands done are shown over the reduced
 * image). A changed map or cursor redraws only the pixels it can reach
 * (st_frame_reach). Nothing changed and nothing to refine: the still view
 * gathers one more sample a pixel (up to st_frame_set_samples), each ray
 * moved within its pixel by a Halton point, and shows their mean in linear
 * light; any change starts from the exact one again. Then nothing is
 * drawn. The cost of a pixel comes from timer queries read a frame or more
 * later: no update waits for the GPU (where the driver has no timer
 * queries, the wall time up to glFinish stands in). `p` and `paper` as for
 * st_gpu_render_draw. */
int st_frame_update(st_frame *f, const st_map *m, st_gpu_pyramid *p, st_gpu_pyramid *paper,
                    const st_render_params *rp, double budget_ms, st_frame_info *info);

/* How many samples a pixel a still view gathers, 1 .. ST_FRAME_SAMPLES (1:
 * none but the exact one; ST_FRAME_SAMPLES by default). */
void st_frame_set_samples(st_frame *f, int n);

/* Copies the image shown onto the bound draw framebuffer at (x, y), scaled
 * to the view's size. */
void st_frame_present(st_frame *f, int x, int y);

/* Reads the full-resolution image shown, the samples' mean once there are
 * several (bottom row first); ST_ERR_ARG until the frame has one. */
int st_frame_read(st_frame *f, unsigned char *rgba);
/* Starts measuring what view `rp` costs: its cost view (ST_VIEW_COST) at
 * most ST_FRAME_COST_SIDE pixels a side (the same camera), read back
 * through a pixel buffer without waiting; a measure still running is
 * dropped. st_frame_cost_poll gives the result once the GPU has it. */
#define ST_FRAME_COST_SIDE 160
int st_frame_cost_begin(st_frame *f, const st_map *m, st_gpu_pyramid *p, st_gpu_pyramid *paper,
                        const st_render_params *rp);
/* True once the measure begun last is in (then *out has it), false while
 * it runs or when none does; never waits. */
bool st_frame_cost_poll(st_frame *f, st_render_cost *out);
/* Whether a measure is running. */
bool st_frame_cost_running(const st_frame *f);
/* Makes ready what drawing `rp` first needs (its program, the locations of
 * its uniforms), by drawing one pixel of its cost view: for a caller that
 * would rather spend that while it opens than in its first frame. */
int st_frame_prepare(st_frame *f, const st_map *m, st_gpu_pyramid *p, st_gpu_pyramid *paper,
                     const st_render_params *rp);

/* The relief for an engine's own renderer: writes DIR/strata_material.vert
 * and .frag (the renderer as a material on a mesh that encloses the relief,
 * writing the hit's depth) and DIR/strata_relief.vert and .frag (the same
 * renderer as a full-screen pass), one self-contained GLSL 330 file each,
 * the textures they read as float32 EXR (the gap pyramid's atlas; the leaf
 * texels for the smooth model), the uniforms of the map
 * (strata_relief.uniforms) and a README on drawing them; DIR is created
 * when missing. Errors: ST_ERR_IO, ST_ERR_LIMIT (no
 * atlas fits this GPU), ST_ERR_NOMEM, ST_ERR_UNSUPPORTED. */
int st_gpu_export_glsl(st_gpu *g, const st_map *m, st_surface surface, const char *dir);
/* The engines an export writes for: GLSL 330 (st_gpu_export_glsl), or a
 * Godot 3 project folder that opens and runs as it is: project.godot, a
 * scene with the relief on its box, a camera at strata's default view and
 * a light, the relief's spatial shader (made from the renderer's own
 * source), and a script that loads the textures as float32 (from raw
 * files: Godot 3's EXR loader rounds them to half floats). */
typedef enum { ST_ENGINE_GLSL, ST_ENGINE_GODOT } st_engine;
int st_gpu_export_shader(st_gpu *g, const st_map *m, st_surface surface, st_engine engine,
                         const char *dir);
/* The names of the files an export for `engine` may write, NULL last.
 * Each export writes DIR/ST_EXPORT_MANIFEST too, the names the exports
 * wrote (with text files' hashes), and never replaces a file of those names
 * that no export wrote, or that changed since (ST_ERR_IO). */
const char *const *st_gpu_export_files(st_engine engine);
#define ST_EXPORT_MANIFEST "strata_export.list"

#endif
