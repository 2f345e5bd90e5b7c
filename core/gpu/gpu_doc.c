/* The GPU mirror of a document: it listens to the document's rebuilds. */
#include <stdlib.h>

#include "gpu/gpu_internal.h"
#include "alloc.h"
#include "result.h"

static int on_rebuilt(void *user, const st_doc *d, const st_doc_update *u)
{
    st_gpu_doc *gd = user;
    int rc = ST_OK;
    for (int r = 0; r < 2 && !rc; r++) {
        if (!gd->pyr[r] || u->levels_changed[r] < 0)
            continue;
        st_gpu_rebuild_info gi;
        rc = st_gpu_pyramid_update(gd->pyr[r], d->map, u->rects, u->levels_changed[r], &gi);
        gd->passes += (size_t)gi.passes;
        gd->gpu_ms += gi.gpu_ms;
    }
    if (!rc && gd->normals) {
        st_gpu_pyramid *src = gd->pyr[ST_REDUCE_GAP] ? gd->pyr[ST_REDUCE_GAP] : gd->pyr[ST_REDUCE_PAPER];
        rc = st_gpu_normals_update(gd->gpu, gd->normals, src, d->map->depth, &u->rects[0]);
    }
    return rc;
}

static int on_check(void *user, const st_doc *d, st_reduce reduce, const st_pyramid *full)
{
    (void)d;
    st_gpu_doc *gd = user;
    return gd->pyr[reduce] ? st_gpu_pyramid_compare(gd->pyr[reduce], full) : ST_OK;
}

int st_gpu_doc_create(st_gpu *g, st_doc *d, st_gpu_doc **out)
{
    *out = NULL;
    st_gpu_doc *gd = st_calloc(1, sizeof *gd);
    if (!gd)
        return st_fail(ST_ERR_NOMEM, "out of memory");
    gd->gpu = g;
    gd->doc = d;
    int rc = ST_OK;
    st_gpu_pyramid *first = NULL;
    for (int r = 0; r < 2 && !rc; r++)
        if (d->pyr[r]) {
            st_gpu_pyramid_desc desc = {.reduce = (st_reduce)r, .display = true};
            rc = st_gpu_pyramid_create(g, d->map, &desc, &gd->pyr[r]);
            if (!rc && !first)
                first = gd->pyr[r];
        }
    if (!rc && first)
        rc = st_gpu_normals_create(g, first, d->map->depth, &gd->normals);
    if (rc) {
        st_gpu_doc_destroy(&gd);
        return rc;
    }
    st_doc_listen(d, &(st_doc_listener){on_rebuilt, on_check, gd});
    *out = gd;
    return ST_OK;
}

void st_gpu_doc_destroy(st_gpu_doc **gdp)
{
    if (!gdp || !*gdp)
        return;
    st_gpu_doc *gd = *gdp;
    if (gd->doc && gd->doc->listener.user == gd)
        st_doc_listen(gd->doc, NULL);
    for (int r = 0; r < 2; r++)
        st_gpu_pyramid_destroy(&gd->pyr[r]);
    st_gpu_normals_destroy(&gd->normals);
    free(gd);
    *gdp = NULL;
}
