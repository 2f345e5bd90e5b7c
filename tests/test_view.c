/* The camera's math on the CPU (view.h): what one pixel spans, against the
 * rays the renderer casts. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_texels_per_pixel),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
