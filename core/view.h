/* view.h: what a view of the relief volume is, apart from drawing it: the
 * camera and light of a render, the views, and the camera's math (its basis,
 * the ray through a pixel, where that ray enters the volume, what pixels a
 * change of the map can reach). The renderer (gpu.h) draws these; the
 * editor picks and measures with them on the CPU, with no GL.
 *
 * Plain values and pure functions; thread-safe.
 */
#ifndef ST_VIEW_H
#define ST_VIEW_H

#include <stdbool.h>

#include "map.h"
#include "trace.h"

typedef enum st_view {
    ST_VIEW_SHADED = 0,
    ST_VIEW_ITERATIONS,
    ST_VIEW_INVERSIONS,
    ST_VIEW_LAYERS,
    ST_VIEW_HEIGHT, /* the height of surface `layer` as a colour ramp */
    /* the cost of each pixel as numbers, for an RGBA32F target
     * (st_gpu_render_cost reads them): the camera ray's iterations, the
     * shadow ray's, the texels both fetched, and 1 where the camera ray hit
     * solid, 2 on the floor, plus 4 when a ray was capped */
    ST_VIEW_COST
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
    st_rect region;          /* the pixels to draw (GL's bottom-left origin); empty: all */
    /* where in its pixel each camera ray goes, from the pixel's centre, in
     * pixels (-0.5..0.5, GL's axes): the sub-pixel samples of
     * render --samples; 0, 0 for one sample */
    float jitter[2];
} st_render_params;

/* Element i (from 1) of the Halton sequence of base b, in [0,1): where in
 * its pixel sample i of a still view goes (bases 2 and 3, less a half). */
float st_halton(int i, int b);

/* Half the camera's vertical field of view, in degrees: the one place it
 * is written down (the view is 45 degrees high). */
#define ST_CAMERA_HALF_FOV_DEG 22.5f

/* The default view, the one place it is written down: a width x height
 * image from yaw 35, pitch 35 at 1.4 map sizes, light from azimuth 160 at
 * 35 degrees, shadows on, maxmin, relief at its default N and K, the
 * inversions view at level 1. */
st_render_params st_render_default(int width, int height);

/* The distance, in map sizes, from which view `rp` (its yaw, pitch, orbit
 * centre and image size) frames the whole volume [0,W] x [0,H] x [0,depth]:
 * every corner in front of the eye and at least `margin` (a fraction of the
 * half-image, 0..0.5) inside the image's edges. The least such distance in
 * 0.05..100, found by bisection to 1e-4; 100 where none frames it. */
float st_render_fit_dist(const st_map *m, const st_render_params *rp, float margin);
/* The default view of map m in a width x height image: st_render_default's
 * yaw and pitch, its orbit centre moved across the line of sight so that
 * the volume's picture is centred, from the distance that frames the whole
 * volume 4% of the half-image in from the edges: no corner of the map is cut off, whatever its
 * shape, its depth or the image's. */
st_render_params st_render_default_for(const st_map *m, int width, int height);
#define ST_RENDER_FRAME_MARGIN 0.04f
/* render's rays a pixel when --samples is not given */
#define ST_RENDER_SAMPLES_DEFAULT 1
/* Points the camera at `at` (x and y in texels, h in 0..1 of the volume's
 * height): the orbit centre, which is otherwise the volume's centre at 0.35
 * of its height. With a short distance the eye is inside the volume. */
void st_render_look_at(const st_map *m, st_render_params *rp, const float at[3]);
/* The camera of a render: position and basis in world space (texels, with
 * heights scaled by the relief depth). */
void st_camera_basis(const st_map *m, const st_render_params *rp, float cam[3], float right[3],
                     float up[3], float fwd[3]);
/* The world-space ray through pixel (px, py) of the image, top-left origin. */
void st_camera_ray(const st_map *m, const st_render_params *rp, float px, float py, float ro[3],
                   float rd[3]);
/* The ray through pixel (px, py) as the renderer searches it, in texture
 * space (st_trace_ray's): from where it enters the volume (the eye itself
 * when the eye is inside), nudged a hair inside, with its direction. False
 * when the ray misses the volume. */
bool st_camera_entry(const st_map *m, const st_render_params *rp, float px, float py,
                     float org[3], float dir[3]);
/* The same for any world-space ray ro + t rd (rd a unit vector, t >= 0). */
bool st_ray_entry(const st_map *m, const float ro[3], const float rd[3], float org[3],
                  float dir[3]);

/* The texels one pixel of view `rp` spans at its orbit centre, across the
 * line of sight: what a brush there of radius r is wide on screen is
 * 2 r over this. */
float st_view_texels_per_pixel(const st_map *m, const st_render_params *rp);

/* The pixels of view `rp` (GL origin) that a change of the map over `texels`
 * can reach: the projected columns, grown by two texels, and with `shadows`
 * their shadow volume toward the light down to the floor; the whole view
 * when any of it is behind the eye; empty for an empty rect. */
st_rect st_frame_reach(const st_map *m, const st_render_params *rp, st_rect texels, bool shadows);

#endif
