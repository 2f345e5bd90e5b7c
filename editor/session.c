/* The editor's document session (session.h): no window, no GLFW. */
#define _POSIX_C_SOURCE 200809L
#include "session.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "progress.h"
#include "scenes.h"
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

void st_session_recovery_slot(int k, char *out, size_t n)
{
    const char *base = st_session_recovery_path();
    if (k <= 0) {
        snprintf(out, n, "%s", base);
        return;
    }
    size_t len = strlen(base);
    if (len > 4 && !strcmp(base + len - 4, ".exr"))
        len -= 4;
    snprintf(out, n, "%.*s-%d.exr", (int)len, base, k + 1);
}

/* Claims this session's recovery file, the first that is not there, by
 * making it (empty) before anything is written to it: two sessions never
 * write the same one. */
static int claim_recovery(st_session *s)
{
    if (s->recovery[0])
        return ST_OK;
    char path[sizeof s->recovery];
    for (int k = 0; k < ST_RECOVERY_SLOTS; k++) {
        st_session_recovery_slot(k, path, sizeof path);
        int fd = open(path, O_WRONLY | O_CREAT | O_EXCL, 0644);
        if (fd >= 0) {
            close(fd);
            memcpy(s->recovery, path, sizeof path);
            return ST_OK;
        }
        if (errno != EEXIST)
            return st_fail(ST_ERR_IO, "cannot write '%s': %s", path, strerror(errno));
    }
    return st_fail(ST_ERR_IO, "the %d recovery files beside %s all hold earlier sessions' "
                   "work: open ('strata edit --recover') or discard some", ST_RECOVERY_SLOTS,
                   st_session_recovery_path());
}

/* The mark that the question about recovery file `path` was answered "not
 * now": its time and size then, in NAME.seen beside it. */
static void seen_path(const char *path, char *out, size_t n) { snprintf(out, n, "%s.seen", path); }

static bool seen(const char *path)
{
    char mark[4200], text[64] = "", want[64];
    struct stat sb;
    if (stat(path, &sb))
        return false;
    seen_path(path, mark, sizeof mark);
    FILE *f = fopen(mark, "r");
    if (!f)
        return false;
    size_t n = fread(text, 1, sizeof text - 1, f);
    fclose(f);
    text[n] = '\0';
    snprintf(want, sizeof want, "%lld.%09ld %lld\n", (long long)sb.st_mtim.tv_sec,
             (long)sb.st_mtim.tv_nsec, (long long)sb.st_size);
    return !strcmp(text, want);
}

static void mark_seen(const char *path)
{
    char mark[4200];
    struct stat sb;
    if (stat(path, &sb))
        return;
    seen_path(path, mark, sizeof mark);
    FILE *f = fopen(mark, "w");
    if (!f)
        return; /* asked again next time: nothing is lost */
    fprintf(f, "%lld.%09ld %lld\n", (long long)sb.st_mtim.tv_sec, (long)sb.st_mtim.tv_nsec,
            (long long)sb.st_size);
    fclose(f);
}

static int find_earlier(st_session *s, bool unseen);

/* Removes recovery file `path` and its mark. */
static void remove_recovery(const char *path)
{
    char mark[4200];
    seen_path(path, mark, sizeof mark);
    remove(path);
    remove(mark);
}

int st_session_find_earlier(st_session *s) { return find_earlier(s, false); }

/* find_earlier, of the files whose question was never answered "not now"
 * when `unseen` (the count is still of all of them). */
static int find_earlier(st_session *s, bool unseen)
{
    int count = 0;
    struct timespec newest = {0, 0};
    s->earlier[0] = '\0';
    for (int k = 0; k < ST_RECOVERY_SLOTS; k++) {
        char path[sizeof s->earlier];
        st_session_recovery_slot(k, path, sizeof path);
        struct stat sb;
        /* empty: claimed by a session that has written nothing yet */
        if (stat(path, &sb) || sb.st_size == 0 || !strcmp(path, s->recovery))
            continue;
        count++;
        if (unseen && seen(path))
            continue;
        if (!s->earlier[0] || sb.st_mtim.tv_sec > newest.tv_sec ||
            (sb.st_mtim.tv_sec == newest.tv_sec && sb.st_mtim.tv_nsec > newest.tv_nsec)) {
            newest = sb.st_mtim;
            memcpy(s->earlier, path, sizeof path);
        }
    }
    return count;
}

void st_session_offer_recovery(st_session *s)
{
    int n = find_earlier(s, true);
    if (!s->earlier[0])
        return; /* none, or each answered "not now" */
    st_session_ask(s, ST_ASK_RECOVER, s->earlier);
    /* what the panel says of it: the map it saves to, and when */
    char origin[4096] = "", when[64] = "";
    struct stat sb;
    struct tm tm;
    if (!stat(s->earlier, &sb) && localtime_r(&sb.st_mtim.tv_sec, &tm))
        strftime(when, sizeof when, "%Y-%m-%d %H:%M", &tm);
    st_exr_read_origin(s->earlier, origin, sizeof origin);
    const char *slash = strrchr(origin, '/');
    const char *name = slash ? slash + 1 : origin[0] ? origin : "untitled";
    if (n > 1)
        snprintf(s->ask.about, sizeof s->ask.about, "(%.200s, %s; %d more wait)", name, when,
                 n - 1);
    else
        snprintf(s->ask.about, sizeof s->ask.about, "(%.200s, %s)", name, when);
    if (n > 1)
        printf("strata: a recovery file from an earlier session is at %s (and %d more beside "
               "it); 'strata edit --recover' opens it\n", s->earlier, n - 1);
    else
        printf("strata: a recovery file from an earlier session is at %s; "
               "'strata edit --recover' opens it\n", s->earlier);
    fflush(stdout);
}

void st_session_recovered(st_session *s, const char *path, const char *save_to)
{
    char to[sizeof s->save_path] = "untitled.exr"; /* save_to may be save_path itself */
    if (save_to)
        snprintf(to, sizeof to, "%s", save_to);
    else if (st_exr_read_origin(path, to, sizeof to) != ST_OK || !to[0])
        snprintf(to, sizeof to, "untitled.exr");
    memcpy(s->save_path, to, sizeof to);
    snprintf(s->recovery, sizeof s->recovery, "%s", path);
    char mark[4200];
    seen_path(path, mark, sizeof mark);
    remove(mark); /* this session's own now */
    s->recovered = s->dirty = s->wrote_recovery = true;
    s->saved_state = ULONG_MAX; /* unsaved until a save */
    s->earlier[0] = '\0';
    snprintf(s->message, sizeof s->message, "recovered, not saved yet: Ctrl+S saves to %.500s",
             s->save_path);
    s->changed = true;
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
    s->dirty = st_history_state(st_doc_history(s->doc)) != s->saved_state;
    s->changed_at = st_seconds();
    if (!s->autosave_failing) /* which stays said until autosave works again */
        s->message[0] = '\0'; /* what it said (saved, exported) was of the map before */
    if (s->ask.kind != ST_ASK_NONE && !st_session_asked(s, s->ask.kind)) {
        /* asked about other changes: the next try asks again; an earlier
         * session's work stays where it is, unanswered, for the next start */
        if (s->ask.kind == ST_ASK_RECOVER)
            st_session_message(s, "the earlier session's recovery file is kept ('strata edit "
                               "--recover' opens it):", s->ask.path);
        s->ask.kind = ST_ASK_NONE;
    }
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
        rc = st_map_save(path, st_doc_map(s->doc));
    s->changed = true;
    if (rc) {
        /* the document stays dirty; the panel keeps saying why until a save works */
        fprintf(stderr, "strata edit: %s\n", st_error_detail());
        snprintf(s->save_error, sizeof s->save_error, "not saved: %.230s", st_error_detail());
        return rc;
    }
    s->dirty = false;
    s->saved_state = st_history_state(st_doc_history(s->doc));
    if (s->ask.kind == ST_ASK_QUIT)
        s->ask.kind = ST_ASK_NONE; /* nothing is unsaved to ask about */
    s->save_error[0] = '\0';
    if (s->wrote_recovery) { /* what it kept is saved */
        remove_recovery(s->recovery);
        s->recovery[0] = '\0';
        s->wrote_recovery = false;
    }
    s->recovered = false;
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
    s->ask.state = st_history_state(st_doc_history(s->doc));
    snprintf(s->ask.path, sizeof s->ask.path, "%s", path ? path : "");
    s->ask.about[0] = '\0';
    s->message[0] = '\0'; /* the question is what the panel says now */
    s->changed = true;
}

bool st_session_asked(const st_session *s, st_ask kind)
{
    return s->ask.kind == kind && st_history_state(st_doc_history(s->doc)) == s->ask.state;
}

/* Map m (taken) as the document, with its GPU mirror: false, with the
 * panel's message, when it cannot be; the document before stays then. */
static bool adopt(st_session *s, st_map *m, unsigned pyramids, const char *failed)
{
    st_doc *d = NULL;
    st_gpu_doc *gd = NULL;
    /* the pyramids on the GPU alone, and the texels there too until they
     * are needed */
    if (st_doc_create(m, pyramids | ST_DOC_MIRRORED, ST_HISTORY_DEFAULT_CAP, &d) ||
        st_gpu_doc_create_releasing(s->gpu, d, &gd)) {
        st_session_message(s, failed, st_error_detail());
        st_doc_destroy(&d);
        return false;
    }
    st_gpu_doc_time_later(gd, true); /* a frame never waits for the GPU */
    st_gpu_doc_destroy(&s->gdoc);
    st_doc_destroy(&s->doc);
    s->doc = d;
    s->gdoc = gd;
    s->fills_told = 0;
    s->texels_failed_at = 0.0;
    s->dirty = s->recovered = false;
    s->saved_state = st_history_state(st_doc_history(d));
    /* a question about the document before goes with it; one about an
     * earlier session's work stays */
    if (s->ask.kind == ST_ASK_RECOVER)
        s->ask.state = s->saved_state;
    else
        s->ask.kind = ST_ASK_NONE;
    s->save_error[0] = '\0'; /* it was about the document before */
    return true;
}

int st_session_open(st_session *s, const char *path, unsigned pyramids)
{
    st_map *m = NULL;
    st_load_info info;
    if (st_map_load(path, &s->load, &m, &info)) {
        st_session_message(s, "open failed:", st_error_detail());
        return ST_ERR_IO;
    }
    if (!adopt(s, m, pyramids, "open failed:"))
        return ST_ERR_IO;
    st_session_save_path_for(path, info.native, s->save_path, sizeof s->save_path);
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

int st_session_create(st_session *s, int w, int h, const char *path_in, unsigned pyramids)
{
    char path[sizeof s->save_path]; /* path_in may be save_path itself */
    snprintf(path, sizeof path, "%s", path_in);
    struct stat sb;
    if (stat(path, &sb) == 0) { /* made by something else while the size was asked */
        st_session_message(s, "not created: it is there now (open it with Ctrl+O):", path);
        return st_fail(ST_ERR_ARG, "%s is there now", path);
    }
    st_map *m = NULL;
    if (st_scene_create("empty", w, h, &m)) {
        st_session_message(s, "not created:", st_error_detail());
        return ST_ERR_NOMEM;
    }
    if (!adopt(s, m, pyramids, "not created:"))
        return ST_ERR_IO;
    snprintf(s->save_path, sizeof s->save_path, "%s", path);
    s->saved_state = ULONG_MAX; /* not on disk yet: unsaved until the save below works */
    s->dirty = true;
    if (s->replaced)
        s->replaced(s->user);
    printf("strata edit: created a new %dx%d map for %s\n", w, h, path);
    fflush(stdout);
    return st_session_save(s, path); /* on a failure the panel says why; the map stays */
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

/* The answers to "an earlier session's work is in a recovery file". */
static void answer_recover(st_session *s, st_answer a, const char *path, unsigned pyramids)
{
    if (a == ST_ANSWER_OPEN) {
        if (st_session_open(s, path, pyramids) == ST_OK)
            st_session_recovered(s, path, NULL);
    } else if (a == ST_ANSWER_DISCARD) {
        remove_recovery(path);
        st_session_message(s, "discarded the recovery file", path);
        st_session_offer_recovery(s); /* the next one, if there is one */
    } else {
        mark_seen(path);
        st_session_message(s, "kept for later ('strata edit --recover' opens it):", path);
        st_session_offer_recovery(s); /* the next one, if one is not answered yet */
    }
}

void st_session_answer(st_session *s, st_answer a, unsigned pyramids)
{
    st_ask kind = s->ask.kind;
    char path[sizeof s->ask.path];
    snprintf(path, sizeof path, "%s", s->ask.path);
    bool takes = kind == ST_ASK_RECOVER
                     ? a == ST_ANSWER_OPEN || a == ST_ANSWER_DISCARD || a == ST_ANSWER_CANCEL
                     : a == ST_ANSWER_SAVE || a == ST_ANSWER_DISCARD || a == ST_ANSWER_CANCEL ||
                           (a == ST_ANSWER_KEEP && kind == ST_ASK_QUIT);
    if (kind == ST_ASK_NONE || !takes)
        return;
    s->ask.kind = ST_ASK_NONE;
    s->changed = true;
    if (kind == ST_ASK_RECOVER) {
        answer_recover(s, a, path, pyramids);
        return;
    }
    if (a == ST_ANSWER_CANCEL) {
        st_session_message(s, kind == ST_ASK_OPEN ? "not opened:" : "not quit:",
                           "the changes are kept");
        return;
    }
    if (a == ST_ANSWER_SAVE && st_session_save(s, s->save_path) != ST_OK)
        return; /* the panel says why; the changes stay */
    if (a == ST_ANSWER_KEEP) {
        /* the recovery file holds the changes as they are now, or nothing quits */
        s->last_autosave = 0.0;
        if (st_session_write_recovery(s, "cannot keep the changes") != ST_OK)
            return;
        printf("strata edit: the unsaved changes are kept in the recovery file %s\n",
               s->recovery);
        fflush(stdout);
        s->quit = true;
        return;
    }
    /* what the recovery file kept is let go, once the quit or the open is sure */
    bool let_go = a == ST_ANSWER_DISCARD && s->wrote_recovery;
    if (kind == ST_ASK_QUIT) {
        s->dirty = false; /* saved, or let go */
        s->quit = true;
    } else if (st_session_open(s, path, pyramids) != ST_OK) {
        let_go = false; /* the document stays, and so do its changes */
    }
    if (let_go) {
        remove_recovery(s->recovery);
        s->recovery[0] = '\0';
        s->wrote_recovery = false;
    }
}

int st_session_write_recovery(st_session *s, const char *failed)
{
    s->last_autosave = st_seconds();
    if (!s->dirty)
        return ST_OK;
    /* for speed: the editor waits for it (a dirty document's texels are
     * here: its edits brought them back); the file says where the work
     * saves to, from anywhere */
    char origin[4096 + 4096 + 2] = "";
    if (s->save_path[0] == '/') {
        snprintf(origin, sizeof origin, "%s", s->save_path);
    } else {
        char cwd[4096];
        if (getcwd(cwd, sizeof cwd))
            snprintf(origin, sizeof origin, "%s/%s", cwd, s->save_path);
    }
    int rc = claim_recovery(s);
    if (!rc)
        rc = st_doc_texels(s->doc);
    if (!rc)
        rc = st_map_save_recovery(s->recovery, st_doc_map(s->doc), origin);
    if (rc && !s->autosave_failing) {
        fprintf(stderr, "strata edit: %s: %s\n", failed, st_error_detail());
        char what[96];
        snprintf(what, sizeof what, "%.90s:", failed);
        st_session_message(s, what, st_error_detail());
    } else if (!rc && s->autosave_failing) {
        st_session_message(s, "autosave works again:", s->recovery);
    }
    s->autosave_failing = rc != ST_OK;
    s->wrote_recovery |= rc == ST_OK;
    return rc;
}

int st_session_autosave(st_session *s, double now)
{
    if (s->autosave_every <= 0.0)
        return ST_OK;
    double settled = s->autosave_every < ST_AUTOSAVE_SETTLED ? s->autosave_every
                                                             : ST_AUTOSAVE_SETTLED;
    bool unkept = s->dirty && s->changed_at > s->last_autosave && now - s->changed_at >= settled;
    if (!unkept && now - s->last_autosave <= s->autosave_every)
        return ST_OK;
    return st_session_write_recovery(s, "autosave failed");
}

void st_session_fills_told(st_session *s)
{
    if (st_doc_stats(s->doc)->fills_failed == s->fills_told)
        return;
    s->fills_told = st_doc_stats(s->doc)->fills_failed; /* only time was lost: said once */
    fprintf(stderr, "strata edit: the pyramid could not be read back from the GPU (%s); "
                    "the CPU built it\n", st_doc_fill_error(s->doc));
    st_session_message(
        s, "GPU read-back failed; the CPU built the pyramid:", st_doc_fill_error(s->doc));
}

void st_session_end(st_session *s, int rc)
{
    struct stat sb;
    if (!s->dirty && rc == 0 && s->wrote_recovery)
        remove_recovery(s->recovery); /* nothing is lost on a clean exit */
    else if (s->recovery[0] && !s->wrote_recovery && !stat(s->recovery, &sb) && sb.st_size == 0)
        remove(s->recovery); /* claimed, never written */
    st_gpu_doc_destroy(&s->gdoc);
    st_doc_destroy(&s->doc);
}
