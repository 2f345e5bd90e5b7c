#include "smooth.h"

#include <math.h>
#include <string.h>

#include "intervals.h"

const char *const st_surface_names[] = {"smooth", "columns", NULL};

const char *st_surface_name(st_surface s) { return s == ST_SURFACE_COLUMNS ? "columns" : "smooth"; }

static int clampi(int v, int lo, int hi) { return v < lo ? lo : v > hi ? hi : v; }

void st_smooth_taps(const st_map *m, int i, int j, int qx, int qy, float t[4][4], int *i0,
                    int *j0)
{
    *i0 = qx ? i : i - 1;
    *j0 = qy ? j : j - 1;
    int x0 = clampi(*i0, 0, m->w - 1), x1 = clampi(*i0 + 1, 0, m->w - 1);
    int y0 = clampi(*j0, 0, m->h - 1), y1 = clampi(*j0 + 1, 0, m->h - 1);
    st_map_get(m, x0, y0, t[0]);
    st_map_get(m, x1, y0, t[1]);
    st_map_get(m, x0, y1, t[2]);
    st_map_get(m, x1, y1, t[3]);
}

/* The block count the four taps share, or -1. */
static int shared_blocks(float t[4][4])
{
    int n = st_texel_layers(t[0]) / 2;
    for (int k = 1; k < 4; k++)
        if (st_texel_layers(t[k]) / 2 != n)
            return -1;
    return n;
}

void st_smooth_patch(const st_map *m, int i, int j, int qx, int qy, st_patch *out)
{
    float t[4][4];
    int i0, j0;
    st_smooth_taps(m, i, j, qx, qy, t, &i0, &j0);
    memset(out, 0, sizeof *out);
    out->ox = (float)i0 + 0.5f;
    out->oy = (float)j0 + 0.5f;
    out->blocks = shared_blocks(t);
    st_map_get(m, i, j, out->col);
    for (int c = 0; c < 4; c++) {
        out->a[c] = t[0][c];
        out->b[c] = t[1][c] - t[0][c];
        out->c[c] = t[2][c] - t[0][c];
        out->e[c] = (t[3][c] - t[2][c]) - (t[1][c] - t[0][c]);
        out->hmin[c] = fminf(fminf(t[0][c], t[1][c]), fminf(t[2][c], t[3][c]));
        out->hmax[c] = fmaxf(fmaxf(t[0][c], t[1][c]), fmaxf(t[2][c], t[3][c]));
    }
}

void st_smooth_bound(const st_map *m, int i, int j, float out[4])
{
    st_interval iv[8];
    int n = 0;
    float col[4];
    st_map_get(m, i, j, col);
    for (int qy = 0; qy < 2; qy++)
        for (int qx = 0; qx < 2; qx++) {
            float t[4][4];
            int i0, j0;
            st_smooth_taps(m, i, j, qx, qy, t, &i0, &j0);
            int blocks = shared_blocks(t);
            if (blocks < 0) {
                n += st_texel_blocks(col, iv + n);
                continue;
            }
            /* block b is [G, R] or [A, B]: its bottom channel is 2b+1, its top 2b */
            for (int b = 0; b < blocks; b++) {
                float lo = t[0][2 * b + 1], hi = t[0][2 * b];
                for (int k = 1; k < 4; k++) {
                    lo = t[k][2 * b + 1] < lo ? t[k][2 * b + 1] : lo;
                    hi = t[k][2 * b] > hi ? t[k][2 * b] : hi;
                }
                iv[n++] = (st_interval){lo, hi};
            }
        }
    st_cover_intervals(iv, n, out);
}

void st_smooth_bounds(const st_map *m, float *dst, int ch)
{
    for (int y = 0; y < m->h; y++)
        for (int x = 0; x < m->w; x++) {
            float v[4];
            st_smooth_bound(m, x, y, v);
            st_texels_put(dst, ch, (size_t)y * (size_t)m->w + (size_t)x, v);
        }
}

int st_smooth_solid_at(const st_map *m, double x, double y, double lo[2], double hi[2])
{
    int i = clampi((int)floor(x), 0, m->w - 1), j = clampi((int)floor(y), 0, m->h - 1);
    int qx = x - i >= 0.5, qy = y - j >= 0.5;
    float t[4][4];
    int i0, j0;
    st_smooth_taps(m, i, j, qx, qy, t, &i0, &j0);
    int blocks = shared_blocks(t);
    if (blocks < 0) {
        st_interval iv[2];
        float col[4];
        st_map_get(m, i, j, col);
        int n = st_texel_blocks(col, iv);
        for (int k = 0; k < n; k++) {
            lo[n - 1 - k] = iv[k].lo; /* st_texel_blocks gives the top block first */
            hi[n - 1 - k] = iv[k].hi;
        }
        return n;
    }
    double u = x - 0.5 - i0, v = y - 0.5 - j0;
    double w[4] = {(1 - u) * (1 - v), u * (1 - v), (1 - u) * v, u * v};
    for (int b = 0; b < blocks; b++) {
        double l = 0, h = 0;
        for (int k = 0; k < 4; k++) {
            l += w[k] * t[k][2 * b + 1];
            h += w[k] * t[k][2 * b];
        }
        lo[blocks - 1 - b] = l;
        hi[blocks - 1 - b] = h;
    }
    return blocks;
}
