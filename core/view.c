#include "view.h"

#include <math.h>
#include <string.h>

static void normalize3(float v[3])
{
    float l = sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    for (int i = 0; i < 3; i++)
        v[i] /= l;
}

static void cross3(const float a[3], const float b[3], float out[3])
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

st_render_params st_render_default(int width, int height)
{
    return (st_render_params){.width = width, .height = height, .yaw = 35.0f, .pitch = 35.0f,
                              .dist = 1.4f, .light_az = 160.0f, .light_el = 35.0f,
                              .shadows = true, .inv_level = 1,
                              .opts = {.method = ST_METHOD_MAXMIN,
                                       .linear = ST_RELIEF_DEFAULT_LINEAR,
                                       .binary = ST_RELIEF_DEFAULT_BINARY}};
}

/* Where the volume's corners project from view rp: the extent of their
 * x and y over the depth (in the tangent of the angle off the line of
 * sight), false when one is behind the eye. */
static bool corner_extent(const st_map *m, const st_render_params *rp, float ext[4])
{
    float cam[3], right[3], up[3], fwd[3];
    st_camera_basis(m, rp, cam, right, up, fwd);
    ext[0] = ext[2] = INFINITY;
    ext[1] = ext[3] = -INFINITY;
    for (int c = 0; c < 8; c++) {
        float p[3] = {c & 1 ? (float)m->w : 0.0f, c & 2 ? (float)m->h : 0.0f,
                      c & 4 ? m->depth : 0.0f};
        float v[3] = {p[0] - cam[0], p[1] - cam[1], p[2] - cam[2]};
        float z = v[0] * fwd[0] + v[1] * fwd[1] + v[2] * fwd[2];
        if (z <= 0.0f)
            return false;
        float x = (v[0] * right[0] + v[1] * right[1] + v[2] * right[2]) / z;
        float y = (v[0] * up[0] + v[1] * up[1] + v[2] * up[2]) / z;
        ext[0] = fminf(ext[0], x);
        ext[1] = fmaxf(ext[1], x);
        ext[2] = fminf(ext[2], y);
        ext[3] = fmaxf(ext[3], y);
    }
    return true;
}

/* Whether every corner of the volume projects inside the image, `margin`
 * of the half-image in from its edges, from distance `dist`. */
static bool frames(const st_map *m, st_render_params rp, float dist, float margin)
{
    rp.dist = dist;
    float t = tanf(ST_CAMERA_HALF_FOV_DEG * 3.14159265f / 180.0f) * (1.0f - margin);
    float aspect = (float)rp.width / (float)(rp.height > 0 ? rp.height : 1), e[4];
    return corner_extent(m, &rp, e) && -e[0] <= t * aspect && e[1] <= t * aspect && -e[2] <= t &&
           e[3] <= t;
}

float st_render_fit_dist(const st_map *m, const st_render_params *rp, float margin)
{
    float lo = 0.05f, hi = 100.0f;
    if (frames(m, *rp, lo, margin))
        return lo;
    if (!frames(m, *rp, hi, margin))
        return hi;
    while (hi - lo > 1e-4f) {
        float mid = 0.5f * (lo + hi);
        if (frames(m, *rp, mid, margin))
            hi = mid;
        else
            lo = mid;
    }
    return hi;
}

st_render_params st_render_default_for(const st_map *m, int width, int height)
{
    st_render_params rp = st_render_default(width, height);
    /* the orbit centre moved across the line of sight until the volume's
     * picture is centred, then the distance that frames it */
    for (int i = 0; i < 3; i++) {
        rp.dist = st_render_fit_dist(m, &rp, ST_RENDER_FRAME_MARGIN);
        float cam[3], right[3], up[3], fwd[3], e[4];
        st_camera_basis(m, &rp, cam, right, up, fwd);
        if (!corner_extent(m, &rp, e))
            break;
        float size = (float)(m->w > m->h ? m->w : m->h), z = rp.dist * size;
        float cx = 0.5f * (e[0] + e[1]) * z, cy = 0.5f * (e[2] + e[3]) * z;
        for (int k = 0; k < 3; k++)
            rp.pan[k] += cx * right[k] + cy * up[k];
    }
    rp.dist = st_render_fit_dist(m, &rp, ST_RENDER_FRAME_MARGIN);
    return rp;
}

void st_render_look_at(const st_map *m, st_render_params *rp, const float at[3])
{
    rp->pan[0] = at[0] - 0.5f * (float)m->w;
    rp->pan[1] = at[1] - 0.5f * (float)m->h;
    rp->pan[2] = (at[2] - 0.35f) * m->depth;
}

void st_camera_basis(const st_map *m, const st_render_params *rp, float cam[3], float right[3],
                     float up[3], float fwd[3])
{
    const float deg = 3.14159265f / 180.0f, D = m->depth;
    float size = (float)(m->w > m->h ? m->w : m->h);
    float c[3] = {0.5f * m->w + rp->pan[0], 0.5f * m->h + rp->pan[1], 0.35f * D + rp->pan[2]};
    float yaw = rp->yaw * deg, pitch = rp->pitch * deg, dist = rp->dist * size;
    cam[0] = c[0] + dist * cosf(pitch) * cosf(yaw);
    cam[1] = c[1] + dist * cosf(pitch) * sinf(yaw);
    cam[2] = c[2] + dist * sinf(pitch);
    float zup[3] = {0, 0, 1};
    for (int i = 0; i < 3; i++)
        fwd[i] = c[i] - cam[i];
    normalize3(fwd);
    /* The map's frame is left-handed: x along a row, y down the rows (as an
     * image shows them), z up. Right = z x fwd keeps a view from above the
     * way the image reads (not mirrored). */
    cross3(zup, fwd, right);
    if (fabsf(right[0]) + fabsf(right[1]) + fabsf(right[2]) < 1e-6f)
        right[0] = 1.0f; /* straight down */
    normalize3(right);
    cross3(fwd, right, up);
}

float st_halton(int i, int b)
{
    float f = 1.0f, r = 0.0f;
    for (; i > 0; i /= b) {
        f /= (float)b;
        r += f * (float)(i % b);
    }
    return r;
}

void st_camera_ray(const st_map *m, const st_render_params *rp, float px, float py, float ro[3],
                   float rd[3])
{
    float right[3], up[3], fwd[3];
    st_camera_basis(m, rp, ro, right, up, fwd);
    float u = px / (float)rp->width * 2.0f - 1.0f, v = 1.0f - py / (float)rp->height * 2.0f;
    float t = tanf(ST_CAMERA_HALF_FOV_DEG * 3.14159265f / 180.0f);
    float aspect = (float)rp->width / (float)rp->height;
    for (int i = 0; i < 3; i++)
        rd[i] = fwd[i] + u * t * aspect * right[i] + v * t * up[i];
    normalize3(rd);
}

float st_view_texels_per_pixel(const st_map *m, const st_render_params *rp)
{
    /* the eye is rp->dist map sizes from the orbit centre (st_camera_basis) */
    float size = (float)(m->w > m->h ? m->w : m->h);
    float t = tanf(ST_CAMERA_HALF_FOV_DEG * 3.14159265f / 180.0f);
    return rp->dist * size * 2.0f * t / (float)(rp->height > 0 ? rp->height : 1);
}

bool st_camera_entry(const st_map *m, const st_render_params *rp, float px, float py,
                     float org[3], float dir[3])
{
    float ro[3], rd[3];
    st_camera_ray(m, rp, px, py, ro, rd);
    return st_ray_entry(m, ro, rd, org, dir);
}

bool st_ray_entry(const st_map *m, const float ro[3], const float rd[3], float org[3], float dir[3])
{
    /* as render.frag: the box [0,W] x [0,H] x [0,D] in world space */
    const float hi[3] = {(float)m->w, (float)m->h, m->depth};
    float t0 = -INFINITY, t1 = INFINITY;
    for (int i = 0; i < 3; i++) {
        float inv = 1.0f / rd[i], a = (0.0f - ro[i]) * inv, b = (hi[i] - ro[i]) * inv;
        t0 = fmaxf(t0, fminf(a, b));
        t1 = fminf(t1, fmaxf(a, b));
    }
    if (t1 < fmaxf(t0, 0.0f))
        return false;
    float t = fmaxf(t0, 0.0f);
    float d[3] = {rd[0], rd[1], rd[2] / m->depth};
    float p[3] = {ro[0] + rd[0] * t, ro[1] + rd[1] * t, (ro[2] + rd[2] * t) / m->depth};
    float step = 1e-4f / fmaxf(sqrtf(d[0] * d[0] + d[1] * d[1]), 1e-3f); /* inside the box */
    for (int i = 0; i < 3; i++)
        p[i] += d[i] * step;
    org[0] = fminf(fmaxf(p[0], 0.0f), (float)m->w - 1e-3f);
    org[1] = fminf(fmaxf(p[1], 0.0f), (float)m->h - 1e-3f);
    org[2] = fminf(fmaxf(p[2], 0.0f), 1.0f);
    memcpy(dir, d, sizeof d);
    return true;
}

/* Grows `r` (GL pixels) to cover the projection of world point p; false
 * when p is behind the eye (then the whole view is reached). */
static bool project(const float cam[3], const float right[3], const float up[3],
                    const float fwd[3], float tan_half, float aspect, int w, int h,
                    const float p[3], float bounds[4])
{
    float v[3] = {p[0] - cam[0], p[1] - cam[1], p[2] - cam[2]};
    float z = v[0] * fwd[0] + v[1] * fwd[1] + v[2] * fwd[2];
    if (z <= 1e-3f)
        return false;
    float x = (v[0] * right[0] + v[1] * right[1] + v[2] * right[2]) / (z * tan_half * aspect);
    float y = (v[0] * up[0] + v[1] * up[1] + v[2] * up[2]) / (z * tan_half);
    float px = (x + 1.0f) * 0.5f * (float)w, py = (y + 1.0f) * 0.5f * (float)h;
    bounds[0] = fminf(bounds[0], px);
    bounds[1] = fminf(bounds[1], py);
    bounds[2] = fmaxf(bounds[2], px);
    bounds[3] = fmaxf(bounds[3], py);
    return true;
}

st_rect st_frame_reach(const st_map *m, const st_render_params *rp, st_rect texels, bool shadows)
{
    st_rect all = {0, 0, rp->width, rp->height}, none = {0, 0, 0, 0};
    if (st_rect_empty(texels))
        return none;
    float cam[3], right[3], up[3], fwd[3];
    st_camera_basis(m, rp, cam, right, up, fwd);
    const float deg = 3.14159265f / 180.0f, tan_half = tanf(ST_CAMERA_HALF_FOV_DEG * deg);
    float aspect = (float)rp->width / (float)rp->height;
    float light[3] = {cosf(rp->light_el * deg) * cosf(rp->light_az * deg),
                      cosf(rp->light_el * deg) * sinf(rp->light_az * deg), sinf(rp->light_el * deg)};
    /* the columns, grown by the two texels around a change whose smooth
     * patches and normals read it */
    float lo[3] = {(float)texels.x0 - 2.0f, (float)texels.y0 - 2.0f, 0.0f};
    float hi[3] = {(float)texels.x1 + 2.0f, (float)texels.y1 + 2.0f, m->depth};
    float b[4] = {INFINITY, INFINITY, -INFINITY, -INFINITY};
    for (int k = 0; k < 8; k++) {
        float p[3] = {k & 1 ? hi[0] : lo[0], k & 2 ? hi[1] : lo[1], k & 4 ? hi[2] : lo[2]};
        if (!project(cam, right, up, fwd, tan_half, aspect, rp->width, rp->height, p, b))
            return all;
        /* the shadow volume: every point whose ray to the light crosses the
         * columns, down to the floor */
        if (shadows && (k & 4) && light[2] > 1e-3f) {
            float s = p[2] / light[2];
            float q[3] = {p[0] - s * light[0], p[1] - s * light[1], 0.0f};
            if (!project(cam, right, up, fwd, tan_half, aspect, rp->width, rp->height, q, b))
                return all;
        }
    }
    st_rect r = {(int)floorf(b[0]) - 2, (int)floorf(b[1]) - 2, (int)ceilf(b[2]) + 2,
                 (int)ceilf(b[3]) + 2};
    return st_rect_clip(r, rp->width, rp->height);
}
