/* The camera's math on the CPU (view.h): what one pixel spans, against the
 * rays the renderer casts. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdbool.h>
#include <stdint.h>

#include <cmocka.h>

#include "map.h"
#include "testutil.h"
#include "view.h"

/* Where the ray (o, d) meets the plane through c with normal n. */
static void meet(const float o[3], const float d[3], const double c[3], const float n[3],
                 double out[3])
{
    double num = 0.0, den = 0.0;
    for (int i = 0; i < 3; i++) {
        num += (c[i] - o[i]) * n[i];
        den += (double)d[i] * n[i];
    }
    for (int i = 0; i < 3; i++)
        out[i] = o[i] + d[i] * (num / den);
}

/* Over random maps and views, two rays through neighbouring pixels at the
 * middle of the view meet the plane through the orbit centre, across the
 * line of sight, st_view_texels_per_pixel apart: so a brush of radius
 * 12 of those is 24 pixels wide there. */
static void test_texels_per_pixel(void **state)
{
    (void)state;
    rng r = {2026};
    for (int n = 0; n < 500; n++) {
        st_map m = {.w = rng_int(&r, 1, 16384), .h = rng_int(&r, 1, 16384)};
        m.depth = 1.0f + rng_f(&r) * (float)(m.w > m.h ? m.w : m.h) / 4.0f;
        st_render_params rp = st_render_default(rng_int(&r, 16, 2000), rng_int(&r, 16, 2000));
        rp.yaw = rng_f(&r) * 360.0f;
        rp.pitch = -85.0f + rng_f(&r) * 170.0f;
        rp.dist = 0.2f + rng_f(&r) * 3.0f;
        float cam[3], right[3], up[3], fwd[3];
        st_camera_basis(&m, &rp, cam, right, up, fwd);
        double size = m.w > m.h ? m.w : m.h, c[3];
        for (int i = 0; i < 3; i++)
            c[i] = cam[i] + (double)fwd[i] * rp.dist * size;
        float px = 0.5f * (float)rp.width, py = 0.5f * (float)rp.height;
        float o0[3], d0[3], o1[3], d1[3];
        st_camera_ray(&m, &rp, px, py, o0, d0);
        st_camera_ray(&m, &rp, px + 1.0f, py, o1, d1);
        double a[3], b[3], span = 0.0;
        meet(o0, d0, c, fwd, a);
        meet(o1, d1, c, fwd, b);
        for (int i = 0; i < 3; i++)
            span += (b[i] - a[i]) * (b[i] - a[i]);
        span = sqrt(span);
        double got = st_view_texels_per_pixel(&m, &rp);
        if (fabs(got - span) > 2e-3 * span)
            fail_msg("%dx%d, %dx%d view at %.2f map sizes: %.6f texels a pixel, the rays "
                     "say %.6f", m.w, m.h, rp.width, rp.height, rp.dist, got, span);
    }
}

/* Where the corners of map m's volume project from view rp, in pixels
 * (st_camera_ray's image: u = 2 px / W - 1, rd = fwd + u t aspect right +
 * v t up), as the extent {x0, x1, y0, y1}; false when one is behind the eye. */
static bool corners_in_pixels(const st_map *m, const st_render_params *rp, double ext[4])
{
    float cam[3], right[3], up[3], fwd[3];
    st_camera_basis(m, rp, cam, right, up, fwd);
    double t = tan(ST_CAMERA_HALF_FOV_DEG * 3.14159265358979 / 180.0);
    double aspect = (double)rp->width / rp->height;
    ext[0] = ext[2] = INFINITY;
    ext[1] = ext[3] = -INFINITY;
    for (int c = 0; c < 8; c++) {
        double p[3] = {c & 1 ? m->w : 0.0, c & 2 ? m->h : 0.0, c & 4 ? m->depth : 0.0}, z = 0,
               x = 0, y = 0;
        for (int i = 0; i < 3; i++) {
            z += (p[i] - cam[i]) * fwd[i];
            x += (p[i] - cam[i]) * right[i];
            y += (p[i] - cam[i]) * up[i];
        }
        if (z <= 0.0)
            return false;
        double px = (x / z / (t * aspect) + 1.0) * 0.5 * rp->width;
        double py = (1.0 - y / z / t) * 0.5 * rp->height;
        ext[0] = fmin(ext[0], px);
        ext[1] = fmax(ext[1], px);
        ext[2] = fmin(ext[2], py);
        ext[3] = fmax(ext[3], py);
    }
    return true;
}

/* The default view of any map frames all of it, centred: every corner of
 * the volume in the image, 4% of the half-image in from the edges, no
 * farther than it needs (a little closer cuts into the margin), and the
 * picture's middle at the image's middle. */
static void test_default_view_frames_the_map(void **state)
{
    (void)state;
    rng r = {2027};
    for (int n = 0; n < 400; n++) {
        st_map m = {.w = rng_int(&r, 1, 16384), .h = rng_int(&r, 1, 16384)};
        if (n % 4 == 0)
            m.h = rng_int(&r, 1, 8); /* a strip */
        m.depth = 1.0f + rng_f(&r) * (float)(m.w > m.h ? m.w : m.h) / 4.0f;
        /* images of any shape up to 8 to 1 (narrower ones need more than the
         * 100 map sizes a distance may be) */
        int w = rng_int(&r, 16, 2000), h = rng_int(&r, 16, 2000);
        h = h > 8 * w ? 8 * w : h < w / 8 ? w / 8 + 1 : h;
        st_render_params rp = st_render_default_for(&m, w, h);
        double e[4], mx = ST_RENDER_FRAME_MARGIN * 0.5 * w, my = ST_RENDER_FRAME_MARGIN * 0.5 * h;
        assert_true(corners_in_pixels(&m, &rp, e));
        if (e[0] < mx - 0.01 * w || e[1] > w - mx + 0.01 * w || e[2] < my - 0.01 * h ||
            e[3] > h - my + 0.01 * h)
            fail_msg("%dx%d map, depth %g, %dx%d image: corners span x %.1f..%.1f, y %.1f..%.1f",
                     m.w, m.h, m.depth, w, h, e[0], e[1], e[2], e[3]);
        /* centred: the same room on both sides, in the direction that is tight */
        double gap_x = e[0] - (w - e[1]), gap_y = e[2] - (h - e[3]);
        if (fabs(gap_x) > 0.02 * w || fabs(gap_y) > 0.02 * h)
            fail_msg("%dx%d map, %dx%d image: not centred (x %.1f..%.1f, y %.1f..%.1f)", m.w, m.h,
                     w, h, e[0], e[1], e[2], e[3]);
        /* and tight: 2% closer, a corner is in the margin or out */
        st_render_params near = rp;
        near.dist *= 0.98f;
        double f[4];
        bool in = corners_in_pixels(&m, &near, f) && f[0] >= mx && f[1] <= w - mx && f[2] >= my &&
                  f[3] <= h - my;
        if (in)
            fail_msg("%dx%d map, %dx%d image: %.4f map sizes is not the closest that frames it",
                     m.w, m.h, w, h, rp.dist);
    }
    /* any camera: the distance that frames it leaves every corner inside */
    for (int n = 0; n < 400; n++) {
        st_map m = {.w = rng_int(&r, 1, 4096), .h = rng_int(&r, 1, 4096)};
        m.depth = 1.0f + rng_f(&r) * (float)(m.w > m.h ? m.w : m.h) / 4.0f;
        int w = rng_int(&r, 16, 2000), h = rng_int(&r, 16, 2000);
        h = h > 8 * w ? 8 * w : h < w / 8 ? w / 8 + 1 : h;
        st_render_params rp = st_render_default(w, h);
        rp.yaw = rng_f(&r) * 360.0f;
        rp.pitch = -85.0f + rng_f(&r) * 170.0f;
        rp.dist = st_render_fit_dist(&m, &rp, ST_RENDER_FRAME_MARGIN);
        double e[4];
        assert_true(rp.dist > 0.05f && rp.dist < 100.0f);
        assert_true(corners_in_pixels(&m, &rp, e));
        if (e[0] < -0.5 || e[1] > rp.width + 0.5 || e[2] < -0.5 || e[3] > rp.height + 0.5)
            fail_msg("yaw %.1f pitch %.1f: corners span x %.1f..%.1f of %d, y %.1f..%.1f of %d",
                     rp.yaw, rp.pitch, e[0], e[1], rp.width, e[2], e[3], rp.height);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_texels_per_pixel),
        cmocka_unit_test(test_default_view_frames_the_map),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
