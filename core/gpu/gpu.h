/* gpu.h: the GPU side of strata on OpenGL 3.3 core: the Max-Min pyramid built
 * and updated by render-to-texture, and the ray search.
 *
 * A st_gpu wraps a context somebody else created (context.h): it loads the GL
 * 3.3 core functions through the context, checks the version, and owns the
 * programs and buffers it makes. Everything here needs that context current,
 * on one thread.
 *
 * The pyramid keeps one RGBA32F texture per level, each with its own FBO made
 * once, so a pass reads level k-1 and writes level k of different textures: no
 * feedback loop and no texture state to change between passes. Level 0 is
 * updated by uploading only the dirty rectangles of the CPU master map; level
 * k >= 1 by drawing the reduce shader over that level's dirty rectangles only,
 * in one draw per level. Nothing outside those rectangles is written or
 * cleared.
 *
 * Every public call leaves the caller's framebuffer bindings, program,
 * viewport and texture bindings as it found them, so a caller can interleave
 * rebuilds, traces and renders with its own drawing.
 */
#ifndef ST_GPU_H
#define ST_GPU_H

#include <stdbool.h>
#include <stddef.h>

#include "gpu/context.h"
#include "map.h"
#include "pyramid.h"
#include "tiles.h"
#include "trace.h"

typedef struct st_gpu {
    st_gl_context *ctx;
    char renderer[160], version[160];
    bool timer_queries;
    int max_texture_size;
    unsigned prog_reduce[2]; /* by st_reduce; 0 until first used */
    /* [0] level textures, [1] atlas RGBA, [2] atlas RG, [3] atlas R */
    unsigned prog_trace[4], prog_render[4];
    unsigned prog_normals, prog_atlas;
    unsigned vao, vbo;
    float *verts;
    size_t verts_cap;
} st_gpu;

/* Errors: ST_ERR_UNSUPPORTED (no GL 3.3 core, or functions missing),
 * ST_ERR_NOMEM. `ctx` must be current and outlive the st_gpu. */
int st_gpu_create(st_gl_context *ctx, st_gpu **out);
void st_gpu_destroy(st_gpu **g);

typedef struct st_gpu_rebuild_info {
    size_t tiles_uploaded; /* level-0 rectangles uploaded */
    size_t texels_reduced;
    int passes;
    double gpu_ms; /* from a timer query when timed, else wall time of glFinish */
    bool timed;
} st_gpu_rebuild_info;

typedef struct st_gpu_pyramid {
    st_gpu *gpu;
    st_reduce reduce;
    int levels;
    int w[ST_MAX_LEVELS], h[ST_MAX_LEVELS];
    unsigned tex[ST_MAX_LEVELS], fbo[ST_MAX_LEVELS];
    /* For the search, every level is also copied into one texture, so that a
     * fetch is one texelFetch at a per-level offset rather than a switch over
     * 15 samplers. Maps too large for it (both sides over 2/3 of the GPU's
     * texture size) search the level textures directly, and so does every map
 * when $STRATA_GPU_NO_ATLAS is set (for tests). */
    unsigned atlas, atlas_fbo;
    int ax[ST_MAX_LEVELS], ay[ST_MAX_LEVELS], aw, ah;
    /* Model no more than the map needs: the atlas holds 1 channel (R) for a
     * classic height field, 2 (R and G) for a map of one block per texel, and
     * 4 otherwise. R holds every height field's node exactly, and R, G every
     * one-block node of the paper pyramid; for the gap pyramid of a one-block
     * map, 2 channels hold the node's hull, which is exact but not tightest,
     * so it is used only when asked for (ST_GPU_DISPLAY). A stroke that needs
     * more channels widens the atlas. */
    int channels;
    unsigned flags;
} st_gpu_pyramid;

#define ST_GPU_DISPLAY 1u /* allow the hull for one-block gap pyramids */
#define ST_GPU_FULL 2u    /* always 4 channels (to measure the saving) */

/* Allocates the level textures and builds the whole pyramid of `m`.
 * Errors: ST_ERR_LIMIT (over the GPU's texture size), ST_ERR_UNSUPPORTED
 * (incomplete framebuffer, shader failure), ST_ERR_NOMEM. */
int st_gpu_pyramid_create(st_gpu *g, const st_map *m, st_reduce reduce, st_gpu_pyramid **out);
int st_gpu_pyramid_create_ex(st_gpu *g, const st_map *m, st_reduce reduce, unsigned flags,
                             st_gpu_pyramid **out);
void st_gpu_pyramid_destroy(st_gpu_pyramid **p);

/* Uploads the level-0 rectangles rects[0] from `m`, then reduces levels
 * 1 .. top over rects[k]. `top` < levels lets the caller skip levels it knows
 * did not change (the CPU pyramid update reports them). */
int st_gpu_pyramid_update(st_gpu_pyramid *p, const st_map *m,
                          const st_level_rects rects[ST_MAX_LEVELS], int top,
                          st_gpu_rebuild_info *info);

/* Uploads all of level 0 and reduces every level: the full rebuild the
 * incremental one is measured against. */
int st_gpu_pyramid_rebuild_full(st_gpu_pyramid *p, const st_map *m, st_gpu_rebuild_info *info);

/* Reads level k back (w*h*4 floats). */
int st_gpu_pyramid_read(st_gpu_pyramid *p, int k, float *out);

/* Reads every level back and compares it with `ref` (a CPU pyramid of the
 * same map and reduction), bit for bit. ST_ERR_VALUE names the first differing
 * level and texel. */
int st_gpu_pyramid_compare(st_gpu_pyramid *p, const st_pyramid *ref);

/* The same against a CPU full rebuild of `m`. */
int st_gpu_pyramid_check(st_gpu_pyramid *p, const st_map *m);

/* Binds the pyramid for a search program (units 0..14) and sets its uniforms
 * (u_atlas/u_off or u_lv, u_lsize, u_levels, u_map). */
void st_gpu_bind_pyramid(st_gpu_pyramid *p, unsigned prog);
void st_gpu_unbind_textures(int units);

/* The search program `vert`+`frag` in the variant that suits `p`. */
int st_gpu_search_program(st_gpu *g, st_gpu_pyramid *p, const char *frag, unsigned progs[4],
                          unsigned *out);

/* The GL state a public call changes, saved on entry and put back on exit. */
typedef struct st_gpu_binds {
    int draw_fb, read_fb, program, active, tex0, viewport[4];
} st_gpu_binds;
void st_gpu_binds_save(st_gpu_binds *b);
void st_gpu_binds_restore(const st_gpu_binds *b);

/* GPU time of what is drawn between begin and end: a GL_TIME_ELAPSED query
 * where the driver has timer queries, else the wall time up to glFinish. */
typedef struct st_gpu_timer {
    unsigned query;
    double t0;
} st_gpu_timer;
void st_gpu_timer_begin(st_gpu *g, st_gpu_timer *t);
/* Returns milliseconds; *timed (may be NULL) says whether a query measured them. */
double st_gpu_timer_end(st_gpu *g, st_gpu_timer *t, bool *timed);

/* Draws a w x h target in bands of 128 rows (short draws for GPU watchdogs)
 * with the bound program, timing them into *gpu_ms when it is not NULL. */
int st_gpu_draw_bands(st_gpu *g, int w, int h, double *gpu_ms);

/* Draws rectangles (texel coordinates of the bound framebuffer) with the
 * bound program, as two triangles each, in one call. */
int st_gpu_draw_rects(st_gpu *g, const st_rect *r, int n);

/* Traces the pinned grid of `dir` (see trace.h) with a method other than
 * exact, on the pyramid of the method's reduction (any for relief). Writes
 * gw*gh*4 floats: x, y, h, iterations; -1 on misses. `stats` may be NULL. */
int st_gpu_trace_grid(st_gpu *g, st_gpu_pyramid *p, const st_trace_opts *opts, const float dir[3],
                      int gw, int gh, float *hits, st_trace_stats *stats, double *gpu_ms);

typedef enum st_view {
    ST_VIEW_SHADED = 0,
    ST_VIEW_ITERATIONS,
    ST_VIEW_INVERSIONS,
    ST_VIEW_LAYERS,
    ST_VIEW_HEIGHT /* the height of surface `layer` as a colour ramp */
} st_view;

typedef struct st_render_params {
    int width, height;
    float yaw, pitch, dist;  /* degrees, degrees, distance in map sizes */
    float light_az, light_el; /* degrees */
    st_view view;
    int inv_level;           /* paper pyramid level shown by ST_VIEW_INVERSIONS */
    bool shadows;
    st_trace_opts opts;      /* the method (not exact), relief's N and K */
    float pan[3];            /* the orbit centre's offset from the volume's centre (texels) */
    float cursor[4];         /* brush cursor: x, y, h in texture space and radius (0: none) */
    float cursor_rgb[3];     /* its colour (black: the default yellow) */
    int layer;               /* surface shown by ST_VIEW_HEIGHT */
} st_render_params;

/* The camera of a render: position and basis in world space (texels, with
 * heights scaled by the relief depth). */
void st_camera_basis(const st_map *m, const st_render_params *rp, float cam[3], float right[3],
                     float up[3], float fwd[3]);
/* The world-space ray through pixel (px, py) of the image, top-left origin. */
void st_camera_ray(const st_map *m, const st_render_params *rp, float px, float py, float ro[3],
                   float rd[3]);



/* The paper's two normal maps on the GPU (NX and NY, RGBA32F), computed
 * from level 0 of a pyramid by one pass with two render targets. */
typedef struct st_gpu_normals {
    int w, h;
    unsigned tex[2]; /* NX, NY */
    unsigned fbo;
} st_gpu_normals;

/* Computes both maps for the whole map. `depth` is the map's relief depth. */
int st_gpu_normals_create(st_gpu *g, st_gpu_pyramid *p, float depth, st_gpu_normals **out);
void st_gpu_normals_destroy(st_gpu_normals **n);

/* Recomputes the texels of the level-0 rectangles grown by one texel (a
 * texel's normal reads its four neighbours). */
int st_gpu_normals_update(st_gpu *g, st_gpu_normals *n, st_gpu_pyramid *p, float depth,
                          const st_level_rects *level0);

/* Reads both maps back (w*h*4 floats each). */
int st_gpu_normals_read(st_gpu_normals *n, float *nx, float *ny);

/* Renders the map's relief volume. `p` is the pyramid of the method's
 * reduction; `paper` (may be NULL unless the view is ST_VIEW_INVERSIONS) the
 * paper pyramid. `normals` (may be NULL: they are then computed on the GPU for
 * this frame) are the map's normal maps. Writes width*height RGBA8,
 * top row first; alpha is 255 where a ray hit solid and 0 on background.
 * `gpu_ms` (may be NULL) gets the GPU time of the frame. */
int st_gpu_render(st_gpu *g, const st_map *m, st_gpu_pyramid *p, st_gpu_pyramid *paper,
                  st_gpu_normals *normals, const st_render_params *rp, unsigned char *rgba,
                  double *gpu_ms);

/* Draws the view into the bound framebuffer at viewport (vx, vy, width,
 * height), leaving the framebuffer binding as it was. */
int st_gpu_render_draw(st_gpu *g, const st_map *m, st_gpu_pyramid *p, st_gpu_pyramid *paper,
                       st_gpu_normals *normals, const st_render_params *rp, int vx, int vy,
                       double *gpu_ms);

#endif
