/* The GPU mirror of a document: it listens to the document's rebuilds. */
#include <stdlib.h>

#include "gpu/gpu_internal.h"
#include "alloc.h"
#include "progress.h"
#include "result.h"

bool st_gpu_doc_poll(st_gpu_doc *gd)
{
    double ms, weight;
    bool any = false;
    while (gd->laps && st_gpu_lap_done(gd->laps, &ms, &weight)) {
        gd->gpu_ms += ms;
        gd->last_ms = ms;
        any = true;
    }
    return any;
}

static int on_rebuilt(void *user, const st_doc *d, const st_doc_update *u)
{
    st_gpu_doc *gd = user;
    if (gd->time_later && !gd->laps && !(gd->laps = st_calloc(1, sizeof *gd->laps)))
        return st_fail(ST_ERR_NOMEM, "out of memory");
    st_gpu_doc_poll(gd);
    int rc = ST_OK;
    for (int k = 0; k < ST_PYR_KINDS && !rc; k++) {
        if (!gd->pyr[k] || u->levels_changed[k] < 0)
            continue;
        st_gpu_rebuild_info gi;
        rc = st_gpu_pyramid_update_lapped(gd->pyr[k], st_doc_map(d), u->rects, u->levels_changed[k],
                                          gd->time_later ? gd->laps : NULL, &gi);
        gd->passes += (size_t)gi.passes;
        gd->gpu_ms += gi.gpu_ms;
    }
    return rc;
}

static int on_check(void *user, const st_doc *d, const st_pyramid *full)
{
    st_gpu_doc *gd = user;
    st_gpu_pyramid *p = gd->pyr[st_pyr_of(full->surface, full->reduce)];
    return p ? st_gpu_pyramid_compare(p, full, st_doc_map(d)) : ST_OK;
}

/* The twin that holds `which` (an ST_DOC_PYR bit, or ST_DOC_MAP: any twin,
 * since each holds the map), or NULL. */
static st_gpu_pyramid *holder(st_gpu_doc *gd, unsigned which)
{
    for (int k = 0; k < ST_PYR_KINDS; k++)
        if (gd->pyr[k] && (which == ST_DOC_MAP || which == ST_DOC_BIT(k)))
            return gd->pyr[k];
    return NULL;
}

static bool on_holds(void *user, const st_doc *d, unsigned which)
{
    (void)d;
    return holder(user, which) != NULL;
}

/* The listener's fill, from the twin of a pyramid, or from any twin for the
 * map (the column model's level 0, the smooth model's copy of the map): the
 * same bits as the CPU's own (the tests compare them). A twin is made from
 * the map as it is, beside a CPU pyramid that exists from then on (sync
 * frees twins before it makes any), and follows every rebuild: so it is the
 * pyramid of the map as of the last rebuild, or of its making if that came
 * later, and every change since is in the dirty tiles, which the next
 * rebuild reduces on both sides. */
/* A fill's rows on their way: which rows of what, and the read. */
struct st_gpu_doc_fill {
    unsigned which;
    int level;
    st_gpu_read read;
};

static int on_fill_rows(void *user, const st_doc *d, unsigned which, int level, int y0, int y1,
                        float *dst, int ch, bool wait)
{
    (void)d;
    st_gpu_doc *gd = user;
    st_gpu_pyramid *p = holder(gd, which);
    if (!p)
        return st_fail(ST_ERR_UNSUPPORTED, "the GPU holds no copy to read back");
    st_gpu_target *t = which == ST_DOC_MAP ? st_gpu_pyramid_texels(p)
                       : level >= 0 && level < p->levels ? p->lv[level] : NULL;
    if (!t)
        return st_fail(ST_ERR_ARG, "the GPU pyramid has no level %d", level);
    /* the rows asked for before: copied out once they are here */
    struct st_gpu_doc_fill *f = gd->fill;
    if (f && f->read.fence && f->which == which && f->level == level && f->read.t == t &&
        f->read.y0 == y0 && f->read.y1 == y1 && f->read.ch == ch) {
        int rc = st_gpu_read_end(&f->read, wait, dst);
        return rc == ST_GPU_READ_LATER ? ST_DOC_FILL_LATER : rc;
    }
    if (f)
        st_gpu_read_drop(&f->read); /* other rows are wanted now */
    if (wait)
        return st_gpu_target_read_rows(t, y0, y1, dst, ch);
    if (!f && !(f = gd->fill = st_calloc(1, sizeof *f)))
        return st_fail(ST_ERR_NOMEM, "out of memory");
    f->which = which;
    f->level = level;
    int rc = st_gpu_read_begin(t, y0, y1, ch, &f->read);
    return rc ? rc : ST_DOC_FILL_LATER;
}

/* The twin of pyramid k: it shares level 0 and the
 * map copy with the twin of the other reduction, where there is one (which
 * holds the map as it is when no tile is dirty). */
static st_gpu_pyramid_desc twin_desc(const st_gpu_doc *gd, st_pyr k)
{
    return (st_gpu_pyramid_desc){.surface = st_pyr_surface(k), .reduce = st_pyr_reduce(k),
                                 .display = true, .share = gd->pyr[st_pyr_partner(k)],
                                 .share_current = !st_doc_has_dirty(gd->doc)};
}

static size_t on_host_bytes(void *user, const st_doc *d, unsigned adding)
{
    st_gpu_doc *gd = user;
    size_t bytes = 0;
    for (int k = 0; k < ST_PYR_KINDS; k++) {
        if (!(adding & ST_DOC_BIT(k)))
            continue;
        st_gpu_pyramid_desc desc = twin_desc(gd, (st_pyr)k);
        /* the paper twin made beside a gap twin made just before it */
        bool after_partner = st_pyr_reduce((st_pyr)k) == ST_REDUCE_PAPER &&
                             (adding & ST_DOC_BIT(st_pyr_partner((st_pyr)k)));
        bytes += after_partner ? st_gpu_pyramid_host_bytes_above(gd->gpu, st_doc_map(d), &desc)
                               : st_gpu_pyramid_host_bytes(gd->gpu, st_doc_map(d), &desc);
    }
    return bytes;
}

/* With `release`, the last twin made frees the map's texels once they are
 * on the GPU (the document then reads them back when it needs them). */
static int sync(st_gpu_doc *gd, bool release)
{
    st_doc *d = gd->doc;
    if (gd->fill) /* its target may go now */
        st_gpu_read_drop(&gd->fill->read);
    /* the document's pyramids: on the CPU beside their twins, or the
     * twins alone (ST_DOC_MIRRORED) */
    unsigned kept = st_doc_pyramids(d);
    int making = 0;
    bool staying = false;
    for (int k = 0; k < ST_PYR_KINDS; k++) {
        bool wanted = (kept & ST_DOC_BIT(k)) != 0;
        making += wanted && !gd->pyr[k];
        staying |= wanted && gd->pyr[k];
    }
    /* texels that live only in the twins come back before a new twin is
     * made of them, and before the last twin that holds them goes; when
     * they cannot, nothing changes (st_doc_want brought them back already
     * where it added or dropped every pyramid) */
    int rc = making || !staying ? st_doc_texels(d) : ST_OK;
    if (rc)
        return rc;
    /* first free the twins of pyramids the document dropped: a make that
     * fails below must not leave one, unfollowed, for a pyramid asked for
     * again later */
    for (int k = 0; k < ST_PYR_KINDS; k++)
        if (!(kept & ST_DOC_BIT(k)))
            st_gpu_pyramid_destroy(&gd->pyr[k]);
    for (int k = 0; k < ST_PYR_KINDS && !rc; k++) {
        if (!(kept & ST_DOC_BIT(k)) || gd->pyr[k])
            continue;
        st_gpu_pyramid_desc desc = twin_desc(gd, (st_pyr)k);
        rc = release && --making == 0 /* the last one made */
                 ? st_gpu_pyramid_create_releasing(gd->gpu, st_doc_map(d), &desc, &gd->pyr[k])
                 : st_gpu_pyramid_create(gd->gpu, st_doc_map(d), &desc, &gd->pyr[k]);
    }
    return rc;
}

int st_gpu_doc_sync(st_gpu_doc *gd) { return sync(gd, false); }

static int doc_create(st_gpu *g, st_doc *d, bool release, st_gpu_doc **out)
{
    *out = NULL;
    st_gpu_doc *gd = st_calloc(1, sizeof *gd);
    if (!gd)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    gd->gpu = g;
    gd->doc = d;
    release &= st_doc_unedited(d) && !st_doc_texels_away(d);
    int rc = sync(gd, release);
    if (release)
        st_doc_texels_moved(d); /* freed, or on a failure read back anew */
    if (rc) {
        st_gpu_doc_destroy(&gd);
        return rc;
    }
    st_doc_listen(d, &(st_doc_listener){on_rebuilt, on_check, on_holds, on_fill_rows, on_host_bytes, gd});
    *out = gd;
    return ST_OK;
}

int st_gpu_doc_create(st_gpu *g, st_doc *d, st_gpu_doc **out)
{
    return doc_create(g, d, false, out);
}

int st_gpu_doc_create_releasing(st_gpu *g, st_doc *d, st_gpu_doc **out)
{
    return doc_create(g, d, true, out);
}

void st_gpu_doc_destroy(st_gpu_doc **gdp)
{
    if (!gdp || !*gdp)
        return;
    st_gpu_doc *gd = *gdp;
    if (gd->doc && st_doc_listener_user(gd->doc) == gd)
        st_doc_listen(gd->doc, NULL);
    if (gd->fill)
        st_gpu_read_drop(&gd->fill->read); /* before the targets it reads */
    free(gd->fill);
    for (int k = 0; k < ST_PYR_KINDS; k++)
        st_gpu_pyramid_destroy(&gd->pyr[k]);
    if (gd->laps)
        st_gpu_laps_free(gd->laps);
    free(gd->laps);
    free(gd);
    *gdp = NULL;
}

st_gpu_pyramid *st_gpu_doc_pyramid(const st_gpu_doc *gd, st_pyr k) { return gd->pyr[k]; }
size_t st_gpu_doc_passes(const st_gpu_doc *gd) { return gd->passes; }
double st_gpu_doc_ms(const st_gpu_doc *gd) { return gd->gpu_ms; }
void st_gpu_doc_time_later(st_gpu_doc *gd, bool later) { gd->time_later = later; }
double st_gpu_doc_last_ms(const st_gpu_doc *gd) { return gd->last_ms; }
