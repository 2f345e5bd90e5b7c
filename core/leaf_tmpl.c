/* leaf_tmpl.c: the leaf test of leaf.h, written once for both of its types,
 * as dav1d writes its *_tmpl.c files (errors and breakpoints land here).
 * leaf.c includes it twice: with T float, P st_patch and no suffix, operation
 * for operation as shaders/search.glsl runs it (block_first, patch_first),
 * and with T double, P st_patch_d and the suffix _d, for the exact
 * reference. It needs T, P, SQRT (sqrtf or sqrt) and FN(name) (the name
 * with its suffix) defined, and undefines none of them. Constants are
 * written (T)x so that the float version computes what the shader
 * computes. Not compiled on its own, and no header: no include guard. */

static int FN(roots_in)(T A, T B, T C, T L, T r[2])
{
    int n = 0;
    T x1 = (T)-1, x2 = (T)-1;
    if (A == (T)0) {
        if (B != (T)0)
            x1 = -C / B;
    } else {
        T disc = B * B - (T)4 * A * C;
        if (disc < (T)0)
            return 0;
        T sq = SQRT(disc);
        T q = (T)-0.5 * (B >= (T)0 ? B + sq : B - sq);
        x1 = q / A;
        x2 = q != (T)0 ? C / q : x1;
    }
    if (x1 > x2) {
        T tmp = x1;
        x1 = x2;
        x2 = tmp;
    }
    if (x1 >= (T)0 && x1 <= L)
        r[n++] = x1;
    if (x2 >= (T)0 && x2 <= L && x2 != x1)
        r[n++] = x2;
    return n;
}

/* one interpolated block: top channel ct, bottom cb */
static void FN(block_first)(const P *q, int ct, int cb, T u0, T v0, T h0, T dx, T dy, T dz,
                             T L, T *best, int *surf)
{
    /* the block lies within its taps' range: a ray that stays above or
     * below it over the segment cannot meet it */
    T hlo = dz < (T)0 ? h0 + L * dz : h0, hhi = dz < (T)0 ? h0 : h0 + L * dz;
    if (hlo > q->hmax[ct] + (T)1e-6 || hhi < q->hmin[cb] - (T)1e-6)
        return;
    T At = q->e[ct] * dx * dy;
    T Bt = q->b[ct] * dx + q->c[ct] * dy + q->e[ct] * (u0 * dy + v0 * dx) - dz;
    T Ct = q->a[ct] + q->b[ct] * u0 + q->c[ct] * v0 + q->e[ct] * u0 * v0 - h0;
    T Ab = -(q->e[cb] * dx * dy);
    T Bb = dz - (q->b[cb] * dx + q->c[cb] * dy + q->e[cb] * (u0 * dy + v0 * dx));
    T Cb = h0 - (q->a[cb] + q->b[cb] * u0 + q->c[cb] * v0 + q->e[cb] * u0 * v0);
    if (Ct >= (T)0 && Cb >= (T)0) {
        *best = (T)0;
        *surf = -1;
        return;
    }
    /* above the top (the bottom lies below it), the ray enters through
     * the top, at the first root of top - h; below the bottom, through
     * the bottom: one quadratic, whose first root in [0, L] is the entry */
    bool above = Ct < (T)0;
    T r[2];
    int n = above ? FN(roots_in)(At, Bt, Ct, L, r) : FN(roots_in)(Ab, Bb, Cb, L, r);
    if (n > 0 && r[0] < *best) {
        *best = r[0];
        *surf = above ? ct : cb;
    }
}

T FN(st_leaf_first)(const P *q, T u0, T v0, T h0, T dx, T dy, T dz, T L, int *surf)
{
    T best = (T)INFINITY;
    if (q->blocks < 0) { /* the texel's own column */
        for (int b = 0; b < 2; b++) {
            T hi = q->col[2 * b], lo = q->col[2 * b + 1];
            if (!(hi > lo))
                continue;
            T c = (T)INFINITY;
            int sc = -1;
            if (h0 >= lo && h0 <= hi)
                c = (T)0;
            else if (h0 > hi && dz < (T)0)
                c = (h0 - hi) / -dz, sc = 2 * b;
            else if (h0 < lo && dz > (T)0)
                c = (lo - h0) / dz, sc = 2 * b + 1;
            if (c <= L && c < best) {
                best = c;
                *surf = sc;
            }
        }
        return best <= L ? best : (T)-1;
    }
    if (q->blocks >= 1)
        FN(block_first)(q, ST_R, ST_G, u0, v0, h0, dx, dy, dz, L, &best, surf);
    if (q->blocks == 2 && best > (T)0)
        FN(block_first)(q, ST_B, ST_A, u0, v0, h0, dx, dy, dz, L, &best, surf);
    return best <= L ? best : (T)-1;
}
