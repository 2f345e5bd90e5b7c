/* godot_check: judges a Godot window's screenshot of an exported relief
 * (tests/test_godot.sh) against strata's own.
 *   godot_check near SHOT.png WANT.png LSB
 *       the relief's pixels (alpha 255 in strata render's WANT) whose R, G
 *       and B in SHOT are within LSB of WANT's; fails under 99%
 *   godot_check occlusion MAP SHOT.png X0 Y0 Z0 X1 Y1 Z1
 *       a cube [X0,X1] x [Y0,Y1] x [Z0,Z1] (map space, heights scaled by the
 *       depth) drawn magenta through the relief, with strata's default
 *       camera for SHOT's size: the cube shows exactly where it is nearer
 *       than what strata's own search of the pixel's ray hits, or the floor
 *       h = 0 where it meets nothing (pixels whose
 *       two depths are within 0.02 texel, or whose ray grazes the cube's
 *       outline, are not judged); fails on any other pixel */
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io.h"
#include "map.h"
#include "pyramid.h"
#include "result.h"
#include "trace.h"
#include "testutil.h"
#include "view.h"

static int near_check(const char *shot, const char *want, int lsb)
{
    st_image a, b;
    if (st_stb_read(shot, &a) || st_stb_read(want, &b)) {
        fprintf(stderr, "godot_check: %s\n", st_error_detail());
        return 1;
    }
    if (a.w != b.w || a.h != b.h || b.nch != 4 || a.nch < 3) {
        fprintf(stderr, "godot_check: %s is %dx%d, %s %dx%d\n", shot, a.w, a.h, want, b.w, b.h);
        return 1;
    }
    size_t relief = 0, close = 0;
    int worst = 0;
    for (size_t i = 0; i < (size_t)a.w * a.h; i++) {
        const float *p = a.px + i * a.nch, *q = b.px + i * 4;
        if (q[3] < 1.0f)
            continue;
        relief++;
        int off = 0;
        for (int c = 0; c < 3; c++) {
            int d = abs((int)lroundf(p[c] * 255.0f) - (int)lroundf(q[c] * 255.0f));
            off = d > off ? d : off;
        }
        close += off <= lsb;
        worst = off > worst ? off : worst;
    }
    printf("%zu of %zu relief pixels within %d LSB (%.3f%%), worst %d LSB\n", close, relief, lsb,
           relief ? 100.0 * (double)close / (double)relief : 0.0, worst);
    st_image_free(&a);
    st_image_free(&b);
    return relief > 1000 && close * 100 >= relief * 99 ? 0 : 1;
}

static int occlusion_check(const char *mapfile, const char *shot, char **box)
{
    st_map *m = NULL;
    st_pyramid *p = NULL;
    st_image img;
    if (st_map_load(mapfile, NULL, &m, NULL) ||
        st_pyramid_create_for(m, ST_SURFACE_SMOOTH, ST_REDUCE_GAP, &p) || st_stb_read(shot, &img)) {
        fprintf(stderr, "godot_check: %s\n", st_error_detail());
        return 1;
    }
    double lo[3], hi[3];
    for (int k = 0; k < 3; k++) {
        lo[k] = atof(box[k]);
        hi[k] = atof(box[3 + k]);
    }
    st_render_params rp = st_render_default_for(m, img.w, img.h);
    size_t cube = 0, relief = 0, skipped = 0, wrong = 0;
    for (int y = 0; y < img.h; y++)
        for (int x = 0; x < img.w; x++) {
            float ro[3], rd[3], o[3], d[3];
            st_camera_ray(m, &rp, (float)x + 0.5f, (float)y + 0.5f, ro, rd);
            /* the relief's hit, as a distance along the camera ray */
            double tr = 1e30;
            st_hit h = {0};
            if (st_ray_entry(m, ro, rd, o, d)) {
                st_trace_ray(m, p, &rp.opts, o, d, &h);
                double q[3] = {h.x - ro[0], h.y - ro[1], (double)h.h * m->depth - ro[2]};
                if (h.hit)
                    tr = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
                /* a descending ray that meets nothing reaches the floor, h = 0 */
                double tf = ro[2] / -(double)rd[2];
                double fx = ro[0] + tf * rd[0], fy = ro[1] + tf * rd[1];
                if (!h.hit && rd[2] < 0.0f && fx >= 0 && fy >= 0 && fx <= m->w && fy <= m->h)
                    tr = tf;
            }
            double tc = tu_ray_box(ro, rd, lo, hi, 0.0);
            bool edge = (tu_ray_box(ro, rd, lo, hi, 0.02) < 0.0) !=
                        (tu_ray_box(ro, rd, lo, hi, -0.02) < 0.0);
            if (edge || (tc >= 0.0 && fabs(tc - tr) < 0.02)) {
                skipped++;
                continue;
            }
            bool want = tc >= 0.0 && tc < tr;
            const float *c = img.px + ((size_t)y * img.w + x) * img.nch;
            bool got = c[0] > 0.98f && c[1] < 0.02f && c[2] > 0.98f;
            cube += want;
            relief += !want && tr < 1e30;
            if (want != got) {
                if (wrong < 5)
                    fprintf(stderr,
                            "pixel (%d, %d): the cube %s, and it is %s (cube at %.4f, "
                            "relief at %.4f)\n",
                            x, y, got ? "shows" : "does not show", want ? "nearer" : "not nearer",
                            tc, tr < 1e30 ? tr : -1.0);
                wrong++;
            }
        }
    printf("%zu cube pixels, %zu relief pixels in front of it or beside it, %zu not judged, "
           "%zu wrong\n",
           cube, relief, skipped, wrong);
    st_image_free(&img);
    st_pyramid_destroy(&p);
    st_map_destroy(&m);
    return wrong == 0 && cube > 100 ? 0 : 1;
}

int main(int argc, char **argv)
{
    if (argc == 5 && !strcmp(argv[1], "near"))
        return near_check(argv[2], argv[3], atoi(argv[4]));
    if (argc == 10 && !strcmp(argv[1], "occlusion"))
        return occlusion_check(argv[2], argv[3], argv + 4);
    fprintf(stderr, "usage: godot_check near SHOT WANT LSB | occlusion MAP SHOT X0 Y0 Z0 X1 Y1 "
                    "Z1\n");
    return 2;
}
