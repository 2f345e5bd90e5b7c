#include "normals.h"

#include <math.h>

float st_normal_z(float x, float y, int s)
{
    float zz = 1.0f - x * x - y * y;
    float z = zz > 0.0f ? sqrtf(zz) : 0.0f;
    return (s == ST_R || s == ST_B) ? z : -z;
}

static float slope(const st_map *m, int x, int y, int ax, int ay, bool top, float v)
{
    float lo = v, hi = v;
    bool has_lo = false, has_hi = false;
    int x0 = x - ax, y0 = y - ay, x1 = x + ax, y1 = y + ay;
    float t[4];
    if (x0 >= 0 && y0 >= 0) {
        st_map_get(m, x0, y0, t);
        has_lo = st_texel_match_surface(t, top, v, &lo);
    }
    if (x1 < m->w && y1 < m->h) {
        st_map_get(m, x1, y1, t);
        has_hi = st_texel_match_surface(t, top, v, &hi);
    }
    if (has_lo && has_hi)
        return 0.5f * (hi - lo);
    if (has_hi)
        return hi - v;
    if (has_lo)
        return v - lo;
    return 0.0f;
}

void st_normals_compute(const st_map *m, st_rect r, float *nx, float *ny)
{
    for (int y = r.y0; y < r.y1; y++)
        for (int x = r.x0; x < r.x1; x++) {
            float t[4];
            st_map_get(m, x, y, t);
            size_t at = ((size_t)y * (size_t)m->w + (size_t)x) * 4;
            for (int s = 0; s < 4; s++) {
                if (!st_surface_present(t, s)) {
                    nx[at + s] = ny[at + s] = 0.0f;
                    continue;
                }
                bool top = (s == ST_R || s == ST_B);
                float gx = slope(m, x, y, 1, 0, top, t[s]) * m->depth;
                float gy = slope(m, x, y, 0, 1, top, t[s]) * m->depth;
                /* top: n ~ (-gx, -gy, 1); bottom (solid above): n ~ (gx, gy, -1) */
                float sx = top ? -gx : gx, sy = top ? -gy : gy;
                float len = sqrtf(sx * sx + sy * sy + 1.0f);
                nx[at + s] = sx / len;
                ny[at + s] = sy / len;
            }
        }
}
