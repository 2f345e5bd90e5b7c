#include "doc.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "alloc.h"
#include "progress.h"
#include "result.h"

struct st_doc {
    st_map *map;
    st_pyramid *pyr[ST_PYR_KINDS]; /* NULL when not kept */
    unsigned unbuilt;      /* ST_DOC_PYR bits of pyramids allocated but not built yet */
    unsigned mirrored;     /* ST_DOC_PYR bits kept by the listener alone (ST_DOC_MIRRORED) */
    st_tiles dirty;        /* tiles changed since the last rebuild (with the border
                            * the smooth bounds need, when smooth pyramids are kept) */
    st_history *hist;
    st_sculpt_stats stats;
    char fill_error[256];
    /* fills in progress (st_doc_fill_some): the level and row each unbuilt
     * pyramid's has come to, and the texels being brought back (rows
     * [0, back_rows) of back_px) while map->px is still NULL */
    int fill_level[ST_PYR_KINDS], fill_row[ST_PYR_KINDS];
    float *back_px;
    int back_rows;
    st_doc_listener listener;
    int unheard[ST_PYR_KINDS]; /* highest changed level the listener has not taken */
    /* stroke in progress */
    bool in_stroke;
    bool swept;           /* the stroke has placed a dab: the next sweeps from it */
    float last_x, last_y; /* where that dab was */
    int stroke_rc; /* the first error of the stroke in progress */
    int step_rc;   /* why the last undo or redo was refused, or ST_OK */
    st_brush brush;
    int layer;
    st_stroke_path path;
    st_level_rects rects[ST_MAX_LEVELS];
};

st_map *st_doc_map(const st_doc *d) { return d->map; }
st_pyramid *st_doc_pyramid(const st_doc *d, st_pyr k) { return d->pyr[k]; }
st_history *st_doc_history(const st_doc *d) { return d->hist; }
const st_sculpt_stats *st_doc_stats(const st_doc *d) { return &d->stats; }
unsigned st_doc_unbuilt(const st_doc *d) { return d->unbuilt; }
const char *st_doc_fill_error(const st_doc *d) { return d->fill_error; }
bool st_doc_has_dirty(const st_doc *d) { return d->dirty.count > 0; }
void *st_doc_listener_user(const st_doc *d) { return d->listener.user; }

int st_doc_create(st_map *map, unsigned pyramids, size_t undo_cap, st_doc **out)
{
    *out = NULL;
    st_doc *d = st_calloc(1, sizeof *d);
    if (!d) {
        st_map_destroy(&map);
        return st_fail(ST_ERR_NOMEM, "out of memory");
    }
    d->map = map;
    int rc = st_tiles_init(&d->dirty, map->w, map->h, map->tile_size);
    if (!rc)
        rc = st_history_create(map, map->tile_size, undo_cap, &d->hist);
    for (int k = 0; k < ST_PYR_KINDS; k++)
        d->unheard[k] = -1;
    if (!rc)
        rc = st_doc_want(d, pyramids);
    if (rc) {
        st_doc_destroy(&d);
        return rc;
    }
    *out = d;
    return ST_OK;
}

/* Level 0 of a column pyramid is the map's own texel array. */
static void point_level0(st_doc *d)
{
    for (int k = 0; k < ST_PYR_KINDS; k++)
        if (d->pyr[k] && st_pyr_surface((st_pyr)k) == ST_SURFACE_COLUMNS)
            st_pyramid_repoint(d->pyr[k], d->map);
}

void st_doc_texels_moved(st_doc *d)
{
    point_level0(d);
    free(d->back_px); /* rows brought back of the texels as they were */
    d->back_px = NULL;
    d->back_rows = 0;
}

bool st_doc_texels_away(const st_doc *d) { return d->map->px == NULL; }

bool st_doc_unedited(const st_doc *d)
{
    /* by the counts, not the history, whose cap may have dropped every step */
    return !d->in_stroke && !d->dirty.count && !d->stats.dabs && !d->stats.undos &&
           !d->stats.redos;
}

/* Rows of a band: about 4 MiB of floats in ch channels, or the budget when
 * that is less, at least one row. */
static int band_rows(int w, int ch, size_t budget)
{
    size_t bytes = budget < ((size_t)4 << 20) ? budget : ((size_t)4 << 20);
    size_t n = bytes / ((size_t)w * (size_t)ch * sizeof(float));
    return n < 1 ? 1 : n > (size_t)ST_MAX_DIM ? ST_MAX_DIM : (int)n;
}

/* The fraction of pyramid p's stored texels that come before row `row` of
 * level k, in the order a fill reads them. */
static double pyramid_fraction(const st_pyramid *p, int k, int row)
{
    double all = 0.0, done = 0.0;
    for (int j = 1; j < p->levels; j++) { /* level 0 is the map, or computed from it */
        double n = (double)p->lv[j].w * p->lv[j].h;
        all += n;
        done += j < k ? n : j == k ? (double)p->lv[j].w * row : 0.0;
    }
    return all > 0.0 ? done / all : 1.0;
}

/* Reads bands of level `k` of `which` (w x h texels of ch channels into px)
 * from row *row on, until the level is done or *spent reaches the budget.
 * With a progress range [lo, hi] (lo >= 0), each band steps the stage
 * through it. */
static int fill_level_rows(st_doc *d, unsigned which, int k, st_level L, int *row, size_t budget,
                           size_t *spent, double lo, double hi, bool wait)
{
    size_t row_bytes = (size_t)L.w * (size_t)L.ch * sizeof(float);
    while (*row < L.h && *spent < budget) {
        int n = band_rows(L.w, L.ch, budget);
        n = n < L.h - *row ? n : L.h - *row;
        int rc = d->listener.fill_rows(d->listener.user, d, which, k, *row, *row + n,
                                       L.px + (size_t)*row * (size_t)L.w * (size_t)L.ch, L.ch,
                                       wait);
        if (rc) /* an error, or (not waiting) the rows on their way */
            return rc;
        *spent += (size_t)n * row_bytes;
        *row += n;
        if (lo >= 0.0)
            st_progress_step(lo + (hi - lo) * (double)*row / L.h);
    }
    return ST_OK;
}

/* Goes on with the fill of the unbuilt pyramid (s, r) for about `budget`
 * bytes; *done once it has every level. With `steps`, the caller waits
 * for it, and the progress stage steps; else ST_DOC_FILL_LATER may say that
 * the next rows are on their way. */
static int fill_pyramid(st_doc *d, st_pyr kind, size_t budget, bool steps, bool *done)
{
    st_pyramid *p = d->pyr[kind];
    int *k = &d->fill_level[kind], *row = &d->fill_row[kind];
    if (*k < 1)
        *k = 1; /* the first level a CPU pyramid stores */
    size_t spent = 0;
    while (*k < p->levels && spent < budget) {
        st_level *L = &p->lv[*k];
        /* the level's share of the stage */
        double lo = steps ? pyramid_fraction(p, *k, 0) : -1.0, hi = pyramid_fraction(p, *k, L->h);
        int rc = fill_level_rows(d, ST_DOC_BIT(kind), *k, *L, row, budget, &spent, lo, hi, steps);
        if (rc)
            return rc;
        if (*row >= L->h) {
            ++*k;
            *row = 0;
        }
    }
    *done = *k >= p->levels;
    return ST_OK;
}

/* Goes on bringing the texels back for about `budget` bytes; *done once
 * they are all here (map->px is set then, not before). `steps` as for
 * fill_pyramid. */
static int fill_texels(st_doc *d, size_t budget, bool steps, bool *done)
{
    st_map *m = d->map;
    if (!d->back_px) {
        size_t bytes;
        int rc = st_map_bytes(m->w, m->h, m->ch, &bytes);
        if (rc)
            return rc;
        d->back_px = st_malloc(bytes);
        if (!d->back_px)
            return st_fail(ST_ERR_NOMEM, "out of memory bringing the %dx%d map back from the GPU",
                           m->w, m->h);
        d->back_rows = 0;
    }
    size_t spent = 0;
    int rc = fill_level_rows(d, ST_DOC_MAP, 0, (st_level){m->w, m->h, m->ch, d->back_px},
                             &d->back_rows, budget, &spent, steps ? 0.0 : -1.0, 1.0, steps);
    if (rc)
        return rc;
    *done = d->back_rows >= m->h;
    if (*done) {
        m->px = d->back_px;
        d->back_px = NULL;
        point_level0(d);
    }
    return ST_OK;
}

/* A fill of a pyramid failed: counted, its detail kept (the editor says it). */
static void fill_failed(st_doc *d)
{
    d->stats.fills_failed++;
    snprintf(d->fill_error, sizeof d->fill_error, "%s", st_error_detail());
}

static bool holds(const st_doc *d, unsigned which)
{
    return d->listener.fill_rows && d->listener.holds &&
           d->listener.holds(d->listener.user, d, which);
}

/* Whether pyramid k (2 * surface + reduce) is unbuilt and the mirror holds
 * a copy to fill it from. */
static bool fillable(const st_doc *d, int k)
{
    unsigned bit = ST_DOC_BIT(k);
    return (d->unbuilt & bit) && holds(d, bit);
}

int st_doc_texels(st_doc *d)
{
    if (d->map->px)
        return ST_OK;
    if (!holds(d, ST_DOC_MAP))
        return st_fail(ST_ERR_UNSUPPORTED, "the map's texels went with the GPU copy that held them");
    st_progress_begin("reading the map back from the GPU");
    bool done = false;
    int rc = fill_texels(d, SIZE_MAX, true, &done);
    st_progress_end(!rc);
    return rc; /* on an error, the rows read so far stay for the next try */
}

int st_doc_build_pyramids(st_doc *d)
{
    for (int k = 0; k < ST_PYR_KINDS && d->unbuilt; k++) {
        if (!fillable(d, k))
            continue;
        st_progress_begin("reading the pyramid back from the GPU");
        bool done = false;
        int rc = fill_pyramid(d, (st_pyr)k, SIZE_MAX, true, &done);
        st_progress_end(!rc);
        if (rc) { /* what it could not fill is built below */
            fill_failed(d);
            d->fill_level[k] = d->fill_row[k] = 0;
        } else {
            d->unbuilt &= ~ST_DOC_BIT(k);
        }
    }
    if (!d->unbuilt)
        return ST_OK;
    int rc = st_doc_texels(d);
    if (rc)
        return rc;
    for (int k = 0; k < ST_PYR_KINDS; k++)
        if (d->unbuilt & ST_DOC_BIT(k)) {
            st_pyramid_build(d->pyr[k], d->map);
            d->fill_level[k] = d->fill_row[k] = 0;
        }
    d->unbuilt = 0;
    return ST_OK;
}

bool st_doc_fill_some(st_doc *d, size_t budget)
{
    bool done = true;
    if (!d->map->px) {
        if (!holds(d, ST_DOC_MAP))
            return true;
        int rc = fill_texels(d, budget, false, &done);
        if (rc && rc != ST_DOC_FILL_LATER)
            return true; /* st_doc_texels goes on from the failed band when asked */
        return false;    /* the rest of them, or the pyramids, next time */
    }
    for (int k = 0; k < ST_PYR_KINDS; k++) {
        if (!fillable(d, k))
            continue;
        int rc = fill_pyramid(d, (st_pyr)k, budget, false, &done);
        if (rc == ST_DOC_FILL_LATER)
            return false; /* the rows come next time */
        if (rc) {
            /* said as a failed fill; st_doc_build_pyramids goes on from the
             * failed band (the twins cannot have changed since), and builds
             * on the CPU what it cannot fill */
            fill_failed(d);
            return true;
        }
        if (done)
            d->unbuilt &= ~ST_DOC_BIT(k);
        return false;
    }
    return true;
}

void st_doc_destroy(st_doc **dp)
{
    if (!dp || !*dp)
        return;
    st_doc *d = *dp;
    for (int k = 0; k < ST_PYR_KINDS; k++)
        st_pyramid_destroy(&d->pyr[k]);
    st_history_destroy(&d->hist);
    st_tiles_free(&d->dirty);
    st_level_rects_free(d->rects);
    st_brush_free(&d->brush);
    st_map_destroy(&d->map);
    free(d->back_px);
    free(d);
    *dp = NULL;
}

unsigned st_doc_pyramids(const st_doc *d)
{
    unsigned mask = d->mirrored;
    for (int k = 0; k < ST_PYR_KINDS; k++)
        mask |= d->pyr[k] ? ST_DOC_BIT(k) : 0u;
    return mask;
}

unsigned st_doc_mirrored(const st_doc *d) { return d->mirrored; }

/* ST_OK when the pyramids `pyramids` adds fit in free memory, with what
 * their mirror takes and what is allocated but not filled yet (pyramids
 * unbuilt, texels away), which free memory does not show. */
static int memory_for(const st_doc *d, unsigned pyramids)
{
    size_t map_bytes = 0, need = 0;
    st_map_bytes(d->map->w, d->map->h, d->map->ch, &map_bytes);
    if (st_doc_texels_away(d))
        need += map_bytes - (size_t)d->back_rows * (size_t)d->map->w * (size_t)d->map->ch *
                                sizeof(float);
    /* kept by the mirror alone, a pyramid takes only what the mirror takes */
    bool mirrored = (pyramids & ST_DOC_MIRRORED) != 0;
    size_t level_bytes = mirrored ? 0 : st_pyramid_bytes_for(d->map->w, d->map->h, d->map->ch);
    unsigned adding = 0;
    int adds = 0, last = 0;
    for (int k = 0; k < ST_PYR_KINDS; k++) {
        unsigned bit = ST_DOC_BIT(k);
        if ((pyramids & bit) && !(st_doc_pyramids(d) & bit)) {
            need += level_bytes;
            adding |= bit;
            adds++;
            last = k;
        } else if ((pyramids & bit) && (d->unbuilt & bit)) {
            need += level_bytes; /* allocated, not filled: not yet taken */
        }
    }
    if (d->listener.host_bytes)
        need += d->listener.host_bytes(d->listener.user, d, adding);
    char what[96];
    if (adds == 1)
        snprintf(what, sizeof what, "the %s pyramid of the %s model",
                 st_pyr_reduce((st_pyr)last) == ST_REDUCE_PAPER ? "paper" : "gap",
                 st_surface_name(st_pyr_surface((st_pyr)last)));
    else
        snprintf(what, sizeof what, "adding %d pyramids", adds);
    return st_memory_check(need, what);
}

int st_doc_want(st_doc *d, unsigned pyramids)
{
    st_pyramid *made[ST_PYR_KINDS] = {NULL};
    /* Texels that are away come back first, so that a failure changes
     * nothing, when a pyramid is added (built now, or made by the mirror
     * from the texels) or when none is left (the mirror's last copy of them
     * would go with it); dropping some of several needs none of them. */
    bool adding = false, kept = false, mirrored = (pyramids & ST_DOC_MIRRORED) != 0;
    for (int k = 0; k < ST_PYR_KINDS; k++) {
        bool wanted = (pyramids & ST_DOC_BIT(k)) != 0;
        adding |= wanted && !(st_doc_pyramids(d) & ST_DOC_BIT(k));
        kept |= wanted;
    }
    int rc = adding ? memory_for(d, pyramids) : ST_OK;
    if (!rc && (adding || !kept))
        rc = st_doc_texels(d);
    if (rc)
        return rc;
    if (mirrored) {
        /* none on the CPU: the listener makes and follows them */
        for (int k = 0; k < ST_PYR_KINDS; k++) {
            if ((pyramids & ST_DOC_BIT(k)) && !(d->mirrored & ST_DOC_BIT(k)))
                d->unheard[k] = -1;
            st_pyramid_destroy(&d->pyr[k]);
        }
        d->unbuilt = 0;
        d->mirrored = pyramids & ((1u << ST_PYR_KINDS) - 1u);
        d->dirty.grow = (pyramids & (ST_DOC_SMOOTH_GAP | ST_DOC_SMOOTH_PAPER)) ? 1 : 0;
        return ST_OK;
    }
    /* on the CPU: what the mirror alone kept is built here now */
    unsigned was_mirrored = d->mirrored;
    d->mirrored = 0;
    for (int k = 0; k < ST_PYR_KINDS; k++)
        if ((pyramids & ST_DOC_BIT(k)) && !d->pyr[k]) {
            st_surface s = st_pyr_surface((st_pyr)k);
            st_reduce r = st_pyr_reduce((st_pyr)k);
            rc = pyramids & ST_DOC_UNBUILT ? st_pyramid_alloc_for(d->map, s, r, &made[k])
                                           : st_pyramid_create_for(d->map, s, r, &made[k]);
            if (rc) {
                for (int j = 0; j < ST_PYR_KINDS; j++)
                    st_pyramid_destroy(&made[j]);
                d->mirrored = was_mirrored;
                return rc;
            }
        }
    for (int k = 0; k < ST_PYR_KINDS; k++) {
        if (made[k]) {
            d->pyr[k] = made[k];
            d->unheard[k] = -1;
            d->fill_level[k] = d->fill_row[k] = 0;
            if (pyramids & ST_DOC_UNBUILT)
                d->unbuilt |= ST_DOC_BIT(k);
        } else if (!(pyramids & ST_DOC_BIT(k))) {
            st_pyramid_destroy(&d->pyr[k]);
            d->unbuilt &= ~ST_DOC_BIT(k);
        }
    }
    /* a texel's footprint bound reads its neighbours: an edit dirties a
     * one-texel border too */
    d->dirty.grow = (pyramids & (ST_DOC_SMOOTH_GAP | ST_DOC_SMOOTH_PAPER)) ? 1 : 0;
    return ST_OK;
}

void st_doc_listen(st_doc *d, const st_doc_listener *l)
{
    d->listener = l ? *l : (st_doc_listener){0};
}

/* What the CPU needs before it changes or reads the whole map: every kept
 * pyramid built and the texels here. */
static int all_here(st_doc *d)
{
    int rc = st_doc_build_pyramids(d);
    return rc ? rc : st_doc_texels(d);
}

int st_doc_stroke_begin(st_doc *d, const st_brush *b, int layer)
{
    int rc = all_here(d); /* before the map changes */
    if (rc) {
        char why[256];
        snprintf(why, sizeof why, "%s", st_error_detail());
        d->stats.refused++;
        return st_fail(rc, "the stroke was refused and nothing changed: %s", why);
    }
    if (d->in_stroke)
        st_doc_stroke_end(d, NULL);
    st_brush_free(&d->brush);
    rc = st_brush_copy(&d->brush, b);
    if (rc)
        return rc;
    d->layer = layer < 0 || layer > 3 ? 0 : layer;
    st_stroke_path_begin(&d->path, st_brush_spacing_texels(b));
    st_history_begin(d->hist);
    d->in_stroke = true;
    d->swept = false;
    d->stroke_rc = ST_OK;
    d->stats.strokes++;
    return ST_OK;
}

/* Before a dab: its tiles into the history, and the pyramids widened first
 * when the map is about to (st_pyramid_widen). */
static int save_before(void *user, st_rect r, int ch)
{
    st_doc *d = user;
    int rc = st_history_touch(d->hist, d->map, r);
    for (int i = 0; i < 4 && !rc && ch > d->map->ch; i++)
        if (d->pyr[i])
            rc = st_pyramid_widen(d->pyr[i], ch);
    return rc;
}

static void place_dab(void *user, float x, float y)
{
    st_doc *d = user;
    if (d->stroke_rc)
        return; /* the stroke is refused already: no more dabs */
    st_dab_result res;
    /* a volume brush sweeps its shape from the stroke's last dab */
    float ax = d->swept ? d->last_x : x, ay = d->swept ? d->last_y : y;
    d->stroke_rc = st_brush_sweep(d->map, &d->brush, d->layer, ax, ay, x, y,
                                  (unsigned)d->stats.dabs, save_before, d, &res);
    d->swept = true;
    d->last_x = x;
    d->last_y = y;
    point_level0(d); /* a dab that widened the map moved its texels */
    d->stats.dabs++;
    d->stats.gaps_closed += res.gaps_closed;
    if (res.changed)
        st_tiles_mark(&d->dirty, res.rect);
}

void st_doc_stroke_point(st_doc *d, float x, float y)
{
    if (d->in_stroke)
        st_stroke_path_add(&d->path, x, y, place_dab, d);
}

int st_doc_stroke_end(st_doc *d, size_t *dropped)
{
    size_t n = 0;
    int rc = ST_OK;
    if (d->in_stroke) {
        d->in_stroke = false;
        rc = d->stroke_rc;
        if (!rc)
            rc = st_history_end(d->hist, d->map, &n);
        if (rc) {
            /* all or nothing: the dabs made so far are taken back */
            char why[256];
            snprintf(why, sizeof why, "%s", st_error_detail());
            st_history_abort(d->hist, d->map, &d->dirty);
            d->stats.refused++;
            rc = st_fail(rc, "the stroke was refused and nothing changed: %s", why);
        }
        d->stats.dropped_steps += n;
    }
    if (dropped)
        *dropped = n;
    return rc;
}

int st_doc_stroke(st_doc *d, const st_brush *b, int layer, const float *pts, int npts)
{
    int rc = st_doc_stroke_begin(d, b, layer);
    if (rc)
        return rc;
    for (int i = 0; i < npts; i++)
        st_doc_stroke_point(d, pts[2 * i], pts[2 * i + 1]);
    return st_doc_stroke_end(d, NULL);
}

/* One undo or redo. The map widens first where the images it pastes need
 * more channels than it stores, and narrows after to the channels its
 * texels need where it may now need fewer: an undo that takes away the last
 * second block gives back what it cost. */
static bool step(st_doc *d, bool undo)
{
    if (d->in_stroke)
        st_doc_stroke_end(d, NULL);
    /* before the map changes; with nothing to step over, the texels may stay
     * away */
    int count = undo ? st_history_undo_count(d->hist) : st_history_redo_count(d->hist);
    d->step_rc = ST_OK;
    if (!count)
        return false;
    int rc = all_here(d);
    if (rc) {
        d->step_rc = rc;
        return false;
    }
    int least, most;
    st_history_next_channels(d->hist, undo, &least, &most);
    if (most > d->map->ch) {
        for (int i = 0; i < ST_PYR_KINDS && !rc; i++)
            if (d->pyr[i])
                rc = st_pyramid_widen(d->pyr[i], most);
        if (!rc)
            rc = st_map_fit(d->map, most);
        point_level0(d);
        if (rc) { /* nothing changed but the room made */
            char why[256];
            snprintf(why, sizeof why, "%s", st_error_detail());
            d->step_rc = st_fail(rc, "the %s was refused and nothing changed: %s",
                                 undo ? "undo" : "redo", why);
            return false;
        }
    }
    bool done = undo ? st_history_undo(d->hist, d->map, &d->dirty)
                     : st_history_redo(d->hist, d->map, &d->dirty);
    if (done && least < d->map->ch) {
        /* the pyramids narrow after the next rebuild (st_doc_rebuild): until
         * then their old values are what tells the rebuild which levels
         * changed, for the GPU's twins too */
        st_map_narrow(d->map);
        point_level0(d);
    }
    if (undo)
        d->stats.undos += done;
    else
        d->stats.redos += done;
    return done;
}

bool st_doc_undo(st_doc *d) { return step(d, true); }

bool st_doc_redo(st_doc *d) { return step(d, false); }

int st_doc_step_error(const st_doc *d) { return d->step_rc; }

int st_doc_rebuild(st_doc *d, st_rebuild_info *info)
{
    st_rebuild_info total = {.tiles = d->dirty.count};
    if (d->dirty.count) {
        /* the updates below start from them (dirty tiles come from edits,
         * which brought the texels back already) */
        int rc = all_here(d);
        if (rc)
            return rc;
        int levels = st_pyramid_level_count(d->map->w, d->map->h);
        rc = st_tiles_level_rects(&d->dirty, levels, d->rects);
        if (rc)
            return rc;
        st_doc_update u = {d->rects, {-1, -1, -1, -1}};
        for (int i = 0; i < d->rects[0].n; i++)
            total.bounds = st_rect_union(i == 0 ? (st_rect){0, 0, 0, 0} : total.bounds,
                                         d->rects[0].r[i]);
        for (int k = 0; k < ST_PYR_KINDS; k++) {
            st_pyramid *p = d->pyr[k];
            if (d->mirrored & ST_DOC_BIT(k))
                u.levels_changed[k] = levels - 1; /* every level above the dirty tiles */
            if (!p)
                continue;
            st_rebuild_info one;
            st_pyramid_update_levels(p, d->map, d->rects, &one);
            /* levels a failed listener did not take are still owed to it:
             * the CPU pyramid has them already, so this update may not see
             * them */
            int owed = d->unheard[k];
            u.levels_changed[k] = one.levels_changed > owed ? one.levels_changed : owed;
            d->unheard[k] = u.levels_changed[k];
            total.texels_reduced += one.texels_reduced;
            if (one.levels_changed > total.levels_changed)
                total.levels_changed = one.levels_changed;
        }
        if (d->listener.rebuilt) {
            rc = d->listener.rebuilt(d->listener.user, d, &u);
            if (rc)
                return rc; /* the tiles stay dirty, and the levels owed */
        }
        for (int k = 0; k < ST_PYR_KINDS; k++)
            d->unheard[k] = -1;
        d->stats.dirty_tiles += d->dirty.count;
        d->stats.texels_reduced += total.texels_reduced;
        st_tiles_clear(&d->dirty);
        /* a map an undo or redo narrowed: the pyramids, whole again, hold
         * +0 in the channels it no longer needs, and give them back */
        for (int k = 0; k < ST_PYR_KINDS; k++)
            if (d->pyr[k])
                st_pyramid_narrow(d->pyr[k], d->map->ch);
    }
    if (info)
        *info = total;
    return ST_OK;
}

int st_doc_apply(st_doc *d, const st_script_cmd *c)
{
    if (c->op == ST_OP_STROKE)
        return st_doc_stroke(d, &c->brush, c->layer, c->pts, c->npts);
    if (c->op == ST_OP_UNDO)
        st_doc_undo(d);
    else
        st_doc_redo(d);
    return d->step_rc;
}

int st_doc_run_script(st_doc *d, const st_script *s, bool check)
{
    for (int i = 0; i < s->n; i++) {
        const st_script_cmd *c = &s->cmds[i];
        size_t steps = d->stats.undos + d->stats.redos;
        int rc = st_doc_apply(d, c);
        if (!rc && c->op != ST_OP_STROKE && d->stats.undos + d->stats.redos == steps) {
            d->stats.idle_lines++;
            if (!d->stats.first_idle_line)
                d->stats.first_idle_line = c->line;
        }
        if (!rc)
            rc = st_doc_rebuild(d, NULL);
        if (!rc && check)
            rc = all_here(d); /* a script may not have built them; the full rebuilds read the map */
        for (int k = 0; k < ST_PYR_KINDS && check && !rc; k++) {
            const st_pyramid *p = d->pyr[k];
            if (!p && !(d->mirrored & ST_DOC_BIT(k)))
                continue;
            /* one full rebuild is the reference for the CPU and the mirror */
            st_pyramid *full = NULL;
            rc = st_pyramid_create_for(d->map, st_pyr_surface((st_pyr)k), st_pyr_reduce((st_pyr)k),
                                       &full);
            if (!rc && p)
                rc = st_pyramid_compare(p, full);
            if (!rc && d->listener.check)
                rc = d->listener.check(d->listener.user, d, full);
            st_pyramid_destroy(&full);
            if (rc) {
                char why[512];
                snprintf(why, sizeof why, "%s", st_error_detail());
                rc = st_fail(rc, "--check failed after line %d: %s", c->line, why);
            }
        }
        if (rc)
            return rc;
    }
    return ST_OK;
}
