#include "leaf.h"

#include <math.h>
#include <string.h>

#include "intervals.h"

/* The leaf test, once in float and once in double: leaf_tmpl.c. */
#define LEAF_CAT2(a, b) a##b
#define LEAF_CAT(a, b) LEAF_CAT2(a, b)

#define T float
#define P st_patch
#define SQRT sqrtf
#define FN(name) name
#include "leaf_tmpl.c"
#undef T
#undef P
#undef SQRT
#undef FN

#define T double
#define P st_patch_d
#define SQRT sqrt
#define FN(name) LEAF_CAT(name, _d)
#include "leaf_tmpl.c"
#undef T
#undef P
#undef SQRT
#undef FN

void st_smooth_patch_d(const st_map *m, int i, int j, int qx, int qy, st_patch_d *q)
{
    st_patch f;
    st_smooth_patch(m, i, j, qx, qy, &f);
    q->blocks = f.blocks;
    q->ox = f.ox;
    q->oy = f.oy;
    memcpy(q->col, f.col, sizeof q->col);
    /* the coefficients from the taps themselves, in double */
    float t[4][4];
    int i0, j0;
    st_smooth_taps(m, i, j, qx, qy, t, &i0, &j0);
    const float *t00 = t[0], *t10 = t[1], *t01 = t[2], *t11 = t[3];
    for (int c = 0; c < 4; c++) {
        q->a[c] = t00[c];
        q->b[c] = (double)t10[c] - t00[c];
        q->c[c] = (double)t01[c] - t00[c];
        q->e[c] = (double)t11[c] - t10[c] - t01[c] + t00[c];
        q->hmin[c] = f.hmin[c];
        q->hmax[c] = f.hmax[c];
    }
}
