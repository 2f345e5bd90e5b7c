/* The editor's document session (session.h): no window, no GLFW. */
#define _POSIX_C_SOURCE 200809L
#include "session.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "progress.h"
#include "result.h"

const char *st_session_recovery_path(void)
{
    static char path[4096];
    const char *env = getenv("STRATA_RECOVERY");
    if (env && *env)
        return env;
    const char *cache = getenv("XDG_CACHE_HOME"), *home = getenv("HOME");
    char dir[3900];
    if (cache && *cache)
        snprintf(dir, sizeof dir, "%s/strata", cache);
    else
        snprintf(dir, sizeof dir, "%s/.cache/strata", home && *home ? home : "/tmp");
    char parent[3900];
    snprintf(parent, sizeof parent, "%s", dir);
    char *slash = strrchr(parent, '/');
    if (slash) {
        *slash = '\0';
        mkdir(parent, 0755);
    }
    mkdir(dir, 0755);
    snprintf(path, sizeof path, "%s/recovery.exr", dir);
    return path;
}

void st_session_save_path_for(const char *path, bool native, char *out, size_t n)
{
    snprintf(out, n, "%s", path);
    if (native)
        return;
    const char *dot = strrchr(path, '.'), *slash = strrchr(path, '/');
    int stem = dot && (!slash || dot > slash) ? (int)(dot - path) : (int)strlen(path);
    struct stat sb;
    for (int k = 1; k < 1000; k++) {
        char suffix[16] = "";
        if (k > 1)
            snprintf(suffix, sizeof suffix, "-%d", k);
        snprintf(out, n, "%.*s%s.exr", stem, path, suffix);
        if (stat(out, &sb) != 0)
            return;
    }
}

void st_session_message(st_session *s, const char *what, const char *arg)
{
    snprintf(s->message, sizeof s->message, "%.60s%s%.570s", what, what[0] ? " " : "", arg);
    s->changed = true;
}

void st_session_note_changes(st_session *s)
{
    s->dirty = st_history_state(s->doc->hist) != s->saved_state;
    if (s->ask.kind != ST_ASK_NONE && !st_session_asked(s, s->ask.kind))
        s->ask.kind = ST_ASK_NONE; /* asked about other changes: the next try asks again */
    s->changed = true;
}

void st_session_stroke_done(st_session *s, int rc, size_t dropped)
{
    st_session_note_changes(s);
    if (rc) {
        fprintf(stderr, "strata edit: %s\n", st_error_detail());
        st_session_message(s, "", st_error_detail());
    } else if (dropped) {
        snprintf(s->message, sizeof s->message, "undo: the memory cap dropped %zu old steps",
                 dropped);
    }
}

int st_session_texels(st_session *s)
{
    int rc = st_doc_texels(s->doc);
    s->texels_failed_at = rc ? st_seconds() : 0.0;
    if (rc)
        st_session_message(s, "GPU read-back failed:", st_error_detail());
    return rc;
}

int st_session_texels_unasked(st_session *s)
{
    if (s->texels_failed_at > 0.0 && st_seconds() - s->texels_failed_at < 5.0)
        return st_fail(ST_ERR_NOMEM, "the map's texels are still on the GPU only");
    return st_session_texels(s);
}

int st_session_save(st_session *s, const char *path)
{
    int rc = st_doc_texels(s->doc);
    if (!rc)
        rc = st_map_save(path, s->doc->map);
    s->changed = true;
    if (rc) {
        /* the document stays dirty; the panel keeps saying why until a save works */
        fprintf(stderr, "strata edit: %s\n", st_error_detail());
        snprintf(s->save_error, sizeof s->save_error, "not saved: %.230s", st_error_detail());
        return rc;
    }
    s->dirty = false;
    s->saved_state = st_history_state(s->doc->hist);
    if (s->ask.kind == ST_ASK_QUIT)
        s->ask.kind = ST_ASK_NONE; /* nothing is unsaved to ask about */
    s->save_error[0] = '\0';
    st_session_message(s, "saved", path);
    printf("strata edit: saved %s\n", path);
    fflush(stdout);
    return ST_OK;
}

int st_session_save_as(st_session *s, const char *path)
{
    char p[4096], eb[8];
    snprintf(p, sizeof p, "%.4000s%s", path, strcmp(st_path_ext(path, eb), "exr") ? ".exr" : "");
    int rc = st_session_save(s, p);
    if (!rc)
        snprintf(s->save_path, sizeof s->save_path, "%s", p);
    return rc;
}

void st_session_ask(st_session *s, st_ask kind, const char *path)
{
    s->ask.kind = kind;
    s->ask.state = st_history_state(s->doc->hist);
    snprintf(s->ask.path, sizeof s->ask.path, "%s", path ? path : "");
    s->message[0] = '\0'; /* the question is what the panel says now */
    s->changed = true;
}

bool st_session_asked(const st_session *s, st_ask kind)
{
    return s->ask.kind == kind && st_history_state(s->doc->hist) == s->ask.state;
}

int st_session_open(st_session *s, const char *path, unsigned pyramids)
{
    st_map *m = NULL;
    st_doc *d = NULL;
    st_gpu_doc *gd = NULL;
    st_load_info info;
    if (st_map_load(path, &s->load, &m, &info) ||
        st_doc_create(m, pyramids | ST_DOC_UNBUILT, ST_HISTORY_DEFAULT_CAP, &d) ||
        st_gpu_doc_create_releasing(s->gpu, d, &gd)) { /* built on the GPU, read back when needed */
        st_session_message(s, "open failed:", st_error_detail());
        st_doc_destroy(&d);
        return ST_ERR_IO;
    }
    gd->time_later = true; /* a frame never waits for the GPU */
    st_gpu_doc_destroy(&s->gdoc);
    st_doc_destroy(&s->doc);
    s->doc = d;
    s->gdoc = gd;
    s->fills_told = 0;
    s->texels_failed_at = 0.0;
    st_session_save_path_for(path, info.native, s->save_path, sizeof s->save_path);
    s->dirty = false;
    s->ask.kind = ST_ASK_NONE;
    s->saved_state = st_history_state(d->hist);
    s->save_error[0] = '\0'; /* it was about the document before */
    if (s->replaced)
        s->replaced(s->user);
    if (info.how[0]) {
        char msg[640];
        snprintf(msg, sizeof msg, "%.500s; saves go to %.100s", info.how, s->save_path);
        st_session_message(s, "", msg);
    } else {
        st_session_message(s, "opened", path);
    }
    printf("strata edit: opened %s\n", path);
    fflush(stdout);
    return ST_OK;
}

void st_session_request_open(st_session *s, const char *path, unsigned pyramids)
{
    if (s->dirty) {
        st_session_ask(s, ST_ASK_OPEN, path);
        printf("strata edit: unsaved changes; asked before opening %s\n", path);
        fflush(stdout);
    } else {
        st_session_open(s, path, pyramids);
    }
}

void st_session_answer(st_session *s, st_answer a, unsigned pyramids)
{
    st_ask kind = s->ask.kind;
    char path[sizeof s->ask.path];
    snprintf(path, sizeof path, "%s", s->ask.path);
    s->ask.kind = ST_ASK_NONE;
    s->changed = true;
    if (kind == ST_ASK_NONE)
        return;
    if (a == ST_ANSWER_CANCEL) {
        st_session_message(s, kind == ST_ASK_OPEN ? "not opened:" : "not quit:",
                           "the changes are kept");
        return;
    }
    if (a == ST_ANSWER_SAVE && st_session_save(s, s->save_path) != ST_OK)
        return; /* the panel says why; the changes stay */
    if (kind == ST_ASK_QUIT) {
        s->dirty = false; /* saved, or let go */
        s->quit = true;
        return;
    }
    bool had_recovery = s->wrote_recovery;
    if (st_session_open(s, path, pyramids) == ST_OK && a == ST_ANSWER_DISCARD && had_recovery) {
        remove(st_session_recovery_path()); /* what it kept was let go */
        s->wrote_recovery = false;
    }
}

int st_session_write_recovery(st_session *s, const char *failed)
{
    s->last_autosave = st_seconds();
    if (!s->dirty)
        return ST_OK;
    /* for speed: the editor waits for it (a dirty document's texels are
     * here: its edits brought them back) */
    const char *rec = st_session_recovery_path();
    int rc = st_doc_texels(s->doc);
    if (!rc)
        rc = st_map_save_with(rec, s->doc->map, ST_EXR_RLE);
    if (rc && !s->autosave_failing) {
        fprintf(stderr, "strata edit: %s: %s\n", failed, st_error_detail());
        char what[96];
        snprintf(what, sizeof what, "%.90s:", failed);
        st_session_message(s, what, st_error_detail());
    } else if (!rc && s->autosave_failing) {
        st_session_message(s, "autosave works again:", rec);
    }
    s->autosave_failing = rc != ST_OK;
    s->wrote_recovery |= rc == ST_OK;
    return rc;
}

int st_session_autosave(st_session *s, double now)
{
    if (s->autosave_every <= 0.0 || now - s->last_autosave <= s->autosave_every)
        return ST_OK;
    return st_session_write_recovery(s, "autosave failed");
}

void st_session_fills_told(st_session *s)
{
    if (s->doc->stats.fills_failed == s->fills_told)
        return;
    s->fills_told = s->doc->stats.fills_failed; /* only time was lost: said once */
    fprintf(stderr, "strata edit: the pyramid could not be read back from the GPU (%s); "
                    "the CPU built it\n", s->doc->fill_error);
    st_session_message(s, "GPU read-back failed; the CPU built the pyramid:", s->doc->fill_error);
}

void st_session_end(st_session *s, int rc)
{
    bool kept = !s->dirty || (s->doc && st_session_asked(s, ST_ASK_QUIT));
    if (kept && rc == 0 && s->wrote_recovery)
        remove(st_session_recovery_path()); /* nothing is lost on a clean exit */
    st_gpu_doc_destroy(&s->gdoc);
    st_doc_destroy(&s->doc);
}
