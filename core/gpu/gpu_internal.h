/* gpu_internal.h: what the files of core/gpu share and nobody else sees:
 * the objects' fields, the GL state a public call saves and puts back, the
 * timer, and the drawing and binding helpers. Include glad's gl.h before it
 * where GL is called.
 */
#ifndef ST_GPU_INTERNAL_H
#define ST_GPU_INTERNAL_H

#include "gpu/gpu.h"

/* Levels of the largest map (16384 x 16384): the size of the shaders' level
 * arrays, passed to them as the define ST_LEVELS. */
#define ST_LEVELS 15
_Static_assert(ST_LEVELS <= ST_MAX_LEVELS && (1 << (ST_LEVELS - 1)) == ST_MAX_DIM,
               "the shaders' level arrays hold the levels of the largest map");

#define ST_SEARCH_VARIANTS 32

/* The fragment shaders of the programs the GPU half builds (each with
 * rect.vert), named once: where they are built, and where
 * st_gpu_each_program lists them for a strict compiler. */
#define ST_FRAG_REDUCE_GAP "pages.glsl+src.glsl+cover.glsl+reduce_gap.frag"
#define ST_FRAG_REDUCE_PAPER "pages.glsl+src.glsl+reduce_paper.frag"
#define ST_FRAG_BOUND "pages.glsl+src.glsl+cover.glsl+bound.frag"
#define ST_FRAG_NORMALS "pages.glsl+src.glsl+normals.glsl+normals.frag"
#define ST_FRAG_ATLAS "atlas.frag"
#define ST_FRAG_TRACE "pages.glsl+search.glsl+raysearch.frag"
#define ST_FRAG_RENDER "pages.glsl+search.glsl+normals.glsl+render.frag"
/* the engine export's shaders: render.frag without pages.glsl (an export
 * reads one texture of texels), as a full-screen pass or, with
 * ST_DEFINE_MESH, a material */
#define ST_FRAG_ENGINE "search.glsl+normals.glsl+render.frag"
#define ST_DEFINE_SRC_PAGES "#define ST_SRC_PAGES 1\n"
#define ST_DEFINE_OWN_OUTPUTS "#define ST_OWN_OUTPUTS 1\n"
#define ST_DEFINE_ATLAS_ALL "#define ST_ATLAS_ALL 1\n"
/* render.frag as a material on a mesh (mesh.vert): the engine export's */
#define ST_DEFINE_MESH "#define ST_MESH 1\n"
/* ... and in Godot's shading language, with godot.glsl after it */
#define ST_DEFINE_GODOT "#define ST_GODOT 1\n"

/* The uniforms of the engine export that belong to the map and the look,
 * one per line: TYPE NAME VALUE... (a sampler's value is its unit and its
 * file). engine.c */
struct st_text;
void st_engine_uniforms(struct st_text *t, const st_gpu_pyramid *p, const st_map *m, bool smooth);
/* The Godot project's files into DIR, for pyramid p of map m (godot.c);
 * their names, NULL last. */
int st_godot_write(st_gpu_pyramid *p, const st_map *m, bool smooth, const char *dir);
/* The relief's spatial shader for pyramid p of map m, in Godot 3's shading
 * language (godot_shader.c). Errors: ST_ERR_FORMAT, ST_ERR_NOMEM. */
int st_godot_shader(st_gpu_pyramid *p, const st_map *m, bool smooth, struct st_text *out);
extern const char *const st_godot_files[];

/* Units of a paged texture's pages after its first: level 0's and the map
 * copy's for the search (after the pyramid, the leaf, the normals and the
 * inversion level), and a pass's source's (after its own unit 0). */
#define ST_UNIT_LV0_PAGES (ST_LEVELS + 4)
#define ST_UNIT_LEAF_PAGES (ST_LEVELS + 7)
#define ST_UNIT_SRC_PAGES 1

/* Texture units a public call may touch, and therefore saves and restores:
 * up to the leaf's last page. */
#define ST_GPU_UNITS (ST_UNIT_LEAF_PAGES + 3)

#define ST_GPU_UNIFORM_SLOTS 1024

struct st_gpu {
    st_gl_context *ctx;
    st_gpu_info info;
    /* by st_reduce and by whether the level read is in pages; 0 until used,
     * with the locations of the uniforms every pass sets */
    struct {
        unsigned prog;
        int size, src_size;
    } reduce[2][2];
    /* search variants: [0] level textures, [1] atlas RGBA, [2] atlas RG, [3] atlas R,
     * [4..7] the same for the smooth model, +8 with level 0 in pages, +16
     * with the smooth model's map copy in pages */
    unsigned prog_trace[ST_SEARCH_VARIANTS], prog_render[ST_SEARCH_VARIANTS];
    unsigned prog_normals[2], prog_bound[2]; /* [source in pages] */
    unsigned prog_atlas[2]; /* atlas.frag: [0] the channels the search needs, [1] all four */
    size_t texture_limit; /* level-0 textures over this many bytes are made in pages */
    bool rest_state;      /* public calls leave the rest state (st_gpu_keep_state) */
    unsigned vao, vbo;
    float *verts;
    size_t verts_cap;
    /* uniform locations, looked up once per program and name (st_gpu_uniform) */
    struct st_gpu_uniform_slot {
        unsigned prog;
        int loc;
        char name[24];
    } uniforms[ST_GPU_UNIFORM_SLOTS];
};

struct st_gpu_target {
    st_gpu *gpu;
    int w, h, attachments;
    /* 1, or 4 in pages: page i, texture tex[i] drawn through fbo[i], holds
     * st_gpu_page_rect(i) (a page that would be empty has neither); in one
     * piece, tex[0] and tex[1] are the attachments of fbo[0] */
    int pages;
    int sx, sy; /* where the pages split: page (1, 0) starts at x = sx, (0, 1) at y = sy */
    st_gpu_format format;
    unsigned tex[4], fbo[4];
    int sharers; /* owners besides the first (st_gpu_target_share) */
};

/* One more owner of t (a pyramid sharing another's level 0): each owner
 * calls st_gpu_target_destroy, and the last one frees it. */
st_gpu_target *st_gpu_target_share(st_gpu_target *t);

struct st_gpu_pyramid {
    st_gpu *gpu;
    st_gpu_pyramid_desc desc;
    int levels;
    int w[ST_MAX_LEVELS], h[ST_MAX_LEVELS];
    st_gpu_target *lv[ST_MAX_LEVELS]; /* one texture and FBO per level (st_gpu_pyramid_store) */
    /* the smooth model: the map itself (in `texels` channels), where uploads go
     * and which the bound pass and the search's leaf test read; it holds the
     * atlas's channels or more (R for a height field, R and G for one block) */
    st_gpu_target *map;
    /* For the search, every level is also copied into one texture, so that a
     * fetch is one texelFetch at a per-level offset rather than a switch over
     * the level samplers. Maps too large for it (both sides over 2/3 of the
     * GPU's texture size) search the level textures directly. */
    st_gpu_target *atlas;
    int ax[ST_MAX_LEVELS], ay[ST_MAX_LEVELS], aw, ah;
    /* Model no more than the map needs: the atlas holds 1 channel (R) for a
     * classic height field, 2 (R and G) for a map of one block per texel, and
     * 4 otherwise. R holds every height field's node exactly, and R, G every
     * one-block node of the paper pyramid; for the gap pyramid of a one-block
     * map, 2 channels hold the node's hull, which is exact but not tightest,
     * so it is used only where the descriptor allows it. A stroke that needs
     * more channels makes every texture again. */
    int channels;
    /* The channels of the texture the map's texels go to (level 0 of the
     * column model, the smooth model's map copy): 1 (R32F, read as
     * (R, 0, 0, 0)) while every texel is (R, 0, 0, 0), 2 (RG32F) while every
     * texel is one block (B, A +0), else 4. The other level
     * textures store as st_gpu_pyramid_store says. A stroke that needs more
     * makes every texture again. */
    int texels;
    /* The pyramid of the other reduction over the same map and surface model
     * (NULL if none), linked both ways: level 0 and the map copy hold the
     * same texels for both reductions (the map, its footprint bounds), so
     * where their formats agree the two pyramids share those textures
     * (st_gpu_target_share) rather than hold them twice. Each writes them on
     * its updates, with the same values. */
    st_gpu_pyramid *partner;
    /* Level 0 and the map copy are each kept in pages (st_gpu_target) where
     * the driver refuses them in one piece (or the texture limit says so);
     * with level 0 in pages there is no atlas. */
};

/* The channels the level textures store: 1 over a classic height field
 * (both reductions and the footprint bounds keep (R, 0, 0, 0) at every
 * level, and 1-channel textures read back as it), else 4 (one-block texels
 * can reduce to two blocks). */
static inline int st_gpu_pyramid_store(const st_gpu_pyramid *p) { return p->texels == 1 ? 1 : 4; }

struct st_gpu_normals {
    st_gpu_target *t; /* two attachments: NX, NY */
};

/* The GL state a public call changes, saved on entry and put back on exit:
 * framebuffers, program, viewport, the texture of every unit it may use,
 * the active unit, the vertex array and buffer, pixel alignments, and
 * blending, depth and scissor tests (saving turns the three off: every pass
 * here writes its fragments as they are). */
typedef struct st_gpu_binds {
    bool kept; /* saved (the caller's state is kept), else the rest state follows */
    int draw_fb, read_fb, program, active, viewport[4], vao, array_buffer;
    int pack_align, unpack_align, pack_rows, unpack_rows, pack_buffer;
    int tex[ST_GPU_UNITS];
    bool blend, depth, scissor;
} st_gpu_binds;
/* Once per public call: where the st_gpu keeps the caller's state
 * (st_gpu_keep_state), save reads it and restore puts it back; else save
 * reads nothing and restore leaves the rest state of gpu.h. */
void st_gpu_binds_save(st_gpu *g, st_gpu_binds *b);
void st_gpu_binds_restore(st_gpu *g, const st_gpu_binds *b);

/* GPU time of what is drawn between begin and end: a GL_TIME_ELAPSED query
 * where the driver has timer queries, else the wall time up to glFinish. */
typedef struct st_gpu_timer {
    unsigned query;
    double t0;
} st_gpu_timer;
void st_gpu_timer_begin(st_gpu *g, st_gpu_timer *t);
/* Returns milliseconds; *timed (may be NULL) says whether a query measured them. */
double st_gpu_timer_end(st_gpu *g, st_gpu_timer *t, bool *timed);

/* GPU time measured without waiting for it: a lap is a GL_TIME_ELAPSED
 * query around some work, read once the GPU has its result, oldest first.
 * Where the driver has no timer queries (or ST_GPU_LAPS laps wait), a lap
 * measures nothing. Laps must not overlap each other or an st_gpu_timer. */
#define ST_GPU_LAPS 8
typedef struct st_gpu_laps {
    unsigned query[ST_GPU_LAPS];
    double weight[ST_GPU_LAPS];
    int first, count;
    bool running; /* between begin and end, with a query */
} st_gpu_laps;
void st_gpu_lap_begin(st_gpu *g, st_gpu_laps *l);
/* Ends the lap begun last; `weight` goes with it (the pixels it drew, say). */
void st_gpu_lap_end(st_gpu_laps *l, double weight);
/* The oldest lap, when the GPU has its result: true with its milliseconds
 * and weight. Asks GL twice at the most, and never waits. */
bool st_gpu_lap_done(st_gpu_laps *l, double *ms, double *weight);
/* Waits for every lap; returns their milliseconds summed. */
double st_gpu_laps_wait(st_gpu_laps *l);
void st_gpu_laps_free(st_gpu_laps *l);

/* st_gpu_render_draw inside a public call that saved the state already. */
int st_gpu_render_draw_unsaved(st_gpu *g, const st_map *m, st_gpu_pyramid *p,
                               st_gpu_pyramid *paper, const st_render_params *rp,
                               st_gpu_target *target, int vx, int vy, double *gpu_ms);

/* st_gpu_pyramid_update, its time measured as a lap of `laps` (not waited
 * for: info->gpu_ms stays 0) where `laps` is not NULL. */
int st_gpu_pyramid_update_lapped(st_gpu_pyramid *p, const st_map *m,
                                 const st_level_rects rects[ST_MAX_LEVELS], int top,
                                 st_gpu_laps *laps, st_gpu_rebuild_info *info);

/* Draws a w x h target in bands of 128 rows (short draws for GPU watchdogs)
 * with the bound program, timing them into *gpu_ms when it is not NULL. */
int st_gpu_draw_bands(st_gpu *g, int w, int h, double *gpu_ms);
/* The same over the pixels of `r` only. */
int st_gpu_draw_region(st_gpu *g, st_rect r, double *gpu_ms);

/* Draws rectangles (texel coordinates of the bound framebuffer) with the
 * bound program, as two triangles each, in one call. Errors: ST_ERR_NOMEM. */
int st_gpu_draw_rects(st_gpu *g, const st_rect *r, int n);

/* Binds the pyramid for a search program (units 0..ST_LEVELS-1, and the
 * leaf's map texels on unit ST_LEVELS for the smooth model) and sets its
 * uniforms (u_atlas/u_off or u_lv, u_lsize, u_levels, u_map, u_leaf). */
void st_gpu_bind_pyramid(st_gpu_pyramid *p, unsigned prog);
/* Texels as the shaders see them, whatever the target stores (4 channels,
 * or fewer, in one piece or in pages), and `ch` float channels a texel on the CPU's side (the
 * first ch of R, G, B, A, as map.h stores them): uploads rect r from `src`
 * (the texel at r's corner, `stride` texels a row; channels the target lacks
 * are dropped, those src lacks are 0), and reads rows back (absent channels
 * read as 0). Leave texture unit 0's binding changed. */
int st_gpu_target_upload(st_gpu_target *t, st_rect r, const float *src, int stride, int ch);
/* The texture that holds p's copy of the map's texels: the smooth model's
 * map copy, or the column model's level 0. */
static inline st_gpu_target *st_gpu_pyramid_texels(const st_gpu_pyramid *p)
{
    return p->map ? p->map : p->lv[0];
}
/* Rows [y0, y1), row y0 first, into ch channels a texel; and the whole
 * target in four. */
int st_gpu_target_read_rows(st_gpu_target *t, int y0, int y1, float *out, int ch);
int st_gpu_target_read_rgba(st_gpu_target *t, float *out);
/* The same rows read without waiting: begin asks for them into a pixel
 * buffer of the read's own, and end copies them out once a fence says
 * they are there (with `wait`, it waits for them). A read holds the
 * target; it must end or be dropped before the target goes. */
typedef struct st_gpu_read {
    st_gpu_target *t;
    int y0, y1, ch;
    unsigned pbo;
    void *fence; /* GLsync; NULL: no read running */
} st_gpu_read;
int st_gpu_read_begin(st_gpu_target *t, int y0, int y1, int ch, st_gpu_read *r);
/* ST_OK with the rows in `out`, ST_GPU_READ_LATER while they are on their
 * way (without `wait`), or an error; a read that ended is over. */
#define ST_GPU_READ_LATER 1
int st_gpu_read_end(st_gpu_read *r, bool wait, float *out);
/* Forgets the read (running or not) and frees its buffer. */
void st_gpu_read_drop(st_gpu_read *r);
/* The texels page i of t holds, in t's coordinates (empty for a page that
 * is not there). */
st_rect st_gpu_page_rect(const st_gpu_target *t, int i);
/* For a paged target: binds pages 1..3 on units unit..unit+2 and sets the
 * sampler array `name`_p to them and `name`_split to where the pages split
 * (pages.glsl; page 0 is bound by the caller); nothing for a target in one
 * piece. Leaves unit 0 active. */
void st_gpu_bind_pages(st_gpu *g, const st_gpu_target *t, unsigned prog, const char *name,
                       int unit);
/* The defines of a pass that reads `src` (src.glsl): ST_SRC_PAGES or none. */
static inline const char *st_gpu_src_defines(const st_gpu_target *src)
{
    return src->pages > 1 ? ST_DEFINE_SRC_PAGES : NULL;
}
/* Draws rects, in t's texel coordinates, into t with the bound program, page
 * by page: each page's framebuffer and a viewport over it, with the page's
 * size in the vec2 uniform at size_loc and its corner in the ivec2 at
 * origin_loc (the pass adds it to gl_FragCoord). */
int st_gpu_target_draw_rects(st_gpu *g, st_gpu_target *t, const st_rect *r, int n, int size_loc,
                             int origin_loc);

/* The #defines that pick the search's variant for `p` (atlas channels,
 * surface model, leaf channels). */
void st_gpu_search_defines(const st_gpu_pyramid *p, char *out, size_t n);
/* The same for variant v (0 .. ST_SEARCH_VARIANTS - 1). */
void st_gpu_search_variant_defines(int v, char *out, size_t n);

/* The search program `vert`+`frag` in the variant that suits `p`. */
int st_gpu_search_program(st_gpu *g, st_gpu_pyramid *p, const char *frag,
                          unsigned progs[ST_SEARCH_VARIANTS],
                          unsigned *out);

/* The uniforms of the search that come from the trace options. */
void st_gpu_set_search_uniforms(st_gpu *g, unsigned prog, const st_trace_opts *o);

/* The location of uniform `name` of program `prog`: asked of GL the first
 * time only (a table in the st_gpu), so that a frame asks nothing. The
 * st_gpu's programs are deleted only with it, so a location never outlives
 * its program. */
int st_gpu_uniform(st_gpu *g, unsigned prog, const char *name);

/* The GPU mirror of a document (gpu.h). */
struct st_gpu_doc {
    st_gpu *gpu;
    st_doc *doc;
    st_gpu_pyramid *pyr[ST_PYR_KINDS]; /* NULL where the document keeps none */
    size_t passes;          /* reduce passes drawn */
    double gpu_ms;          /* GPU rebuild time, summed (with time_later: as far as it came in) */
    /* a caller that draws every frame (the editor) sets this: rebuilds are
     * timed without waiting for the GPU, their times summed as they come
     * in (at the next rebuilds, or st_gpu_doc_poll), the last in last_ms */
    bool time_later;
    double last_ms;
    struct st_gpu_laps *laps;
    struct st_gpu_doc_fill *fill; /* the rows of a fill on their way (gpu_doc.c) */
};

#endif
