/* session.h: the editor's document session, with no window: the document
 * and its GPU mirror, where it is saved, whether it has unsaved changes,
 * the question asked before they would be lost (quit, open another map),
 * the recovery file and autosave, and the message the panel shows.
 *
 * The window (editor.c, input.c, panel.c) calls these functions for what
 * the user asks, and shows what the session says; the session needs no
 * GLFW, and test_session drives it on a headless GL context. It keeps the
 * caller's GPU (borrowed) for the mirrors of the documents it opens.
 *
 * Recovery files: the first is $STRATA_RECOVERY, else
 * ${XDG_CACHE_HOME:-$HOME/.cache}/strata/recovery.exr, and when it holds an
 * earlier session's work, NAME-2.exr to NAME-8.exr beside it. A session
 * writes its own, the first free one (claimed when first written), when
 * there are unsaved changes (autosave, a signal, a lost display, a save that
 * failed at the end of a scripted run), and never another session's. It
 * removes its own when what it kept is saved or let go on purpose. Each
 * holds, in its attribute strataOrigin, where the work saves to. */
#ifndef ST_SESSION_H
#define ST_SESSION_H

#include <stdbool.h>
#include <stddef.h>

#include "doc.h"
#include "gpu/gpu.h"
#include "io.h"

/* What the session asks about unsaved changes before doing it. */
typedef enum st_ask {
    ST_ASK_NONE,
    ST_ASK_QUIT,
    ST_ASK_OPEN,
    ST_ASK_RECOVER /* an earlier session's work is in a recovery file: open it? */
} st_ask;

/* The answers to the question (st_session_answer). */
typedef enum st_answer {
    ST_ANSWER_SAVE = 's',    /* save the changes, then quit or open */
    ST_ANSWER_DISCARD = 'd', /* let them go, on purpose (the recovery file too) */
    ST_ANSWER_CANCEL = 'c',  /* keep them, and do neither (recover: not now) */
    ST_ANSWER_KEEP = 'k',    /* quit a recovered session, keeping its recovery file */
    ST_ANSWER_OPEN = 'o'     /* recover: open the earlier session's work */
} st_answer;

/* The most recovery files kept side by side. */
#define ST_RECOVERY_SLOTS 8

typedef struct st_session {
    st_gpu *gpu;       /* borrowed: the mirrors are made on it */
    st_doc *doc;
    st_gpu_doc *gdoc;  /* the document's GPU mirror (NULL: none, headless) */
    st_load_opts load; /* how maps are read: --channel, --normalize, ... */
    char save_path[4096];
    bool dirty;                /* changes since the last save */
    unsigned long saved_state; /* the history's state (st_history_state) saved last */
    /* the question holds for the history's state it was asked at (a change
     * or a save since voids it, and the next try asks again) */
    struct {
        st_ask kind;
        unsigned long state;
        char path[4096]; /* ST_ASK_OPEN: the map to open; ST_ASK_RECOVER: the file */
        char about[512]; /* ST_ASK_RECOVER: where its work saves, and when it was written */
    } ask;
    bool quit;              /* the question was answered: quit now */
    double last_autosave, autosave_every; /* seconds; 0: never */
    double changed_at;                    /* when the document last changed (st_seconds), or 0 */
    char recovery[4096];    /* this session's recovery file ("" until it claims one) */
    bool wrote_recovery;    /* it holds this session's work: written, or the
                             * session recovered from it */
    bool recovered;         /* the document is an earlier session's work */
    char earlier[4096];     /* the newest recovery file of an earlier session, or "" */
    bool autosave_failing;  /* reported once, until it works again */
    char save_error[256];   /* why the last save failed, until one succeeds */
    char message[640];      /* what the panel says last */
    bool changed;           /* what the panel shows changed: the caller redraws */
    double texels_failed_at; /* when bringing the texels back last failed (0: never) */
    size_t fills_told;      /* the document's failed read-backs said so far */
    /* called when a map from disk replaced the document (st_session_open),
     * for what the caller keeps of the document before */
    void (*replaced)(void *user);
    void *user;
} st_session;

/* Where the first recovery file lives (made the directory it is in, where it
 * can), and recovery file k (0 .. ST_RECOVERY_SLOTS - 1) into out. */
const char *st_session_recovery_path(void);
void st_session_recovery_slot(int k, char *out, size_t n);

/* Looks for the work of earlier sessions: the newest recovery file that is
 * not this session's into `earlier`; returns how many there are. */
int st_session_find_earlier(st_session *s);
/* At the start of a session: when an earlier session's recovery file is
 * there and its question was never answered, asks about it (the panel, and
 * a line on stdout). "Not now" is remembered for that file
 * (NAME.exr.seen beside it), until it is written again. */
void st_session_offer_recovery(st_session *s);
/* The document is the work in the recovery file `path`: unsaved until a
 * save, saved to `save_to` (NULL: where the file's strataOrigin says, else
 * untitled.exr), and `path` is this session's recovery file from now on. */
void st_session_recovered(st_session *s, const char *path, const char *save_to);

/* Where a map read from `path` is saved: the file itself when it is a
 * document (`native`); beside it as NAME.exr (or NAME-2.exr, ... when that
 * exists) when it was imported, so that a save never overwrites the file
 * imported. */
void st_session_save_path_for(const char *path, bool native, char *out, size_t n);

/* Sets the panel's message: `what`, a space, `arg`. */
void st_session_message(st_session *s, const char *what, const char *arg);

/* The document from the history's point of view: unsaved changes where its
 * state differs from the one saved last (undo and redo back to it leave
 * none), and a question about other changes than these is void. */
void st_session_note_changes(st_session *s);
/* After a stroke: the changes, and why the document refused it (rc), or
 * how many old steps the undo cap dropped. */
void st_session_stroke_done(st_session *s, int rc, size_t dropped);

/* The map's texels, for the CPU: read back from the GPU the first time. A
 * failure is said in the panel. The unasked variant is for what happens
 * without the user asking (picking under the moving cursor): after a
 * failure, it tries again only seconds later. */
int st_session_texels(st_session *s);
int st_session_texels_unasked(st_session *s);

/* Saves to `path`; on success the changes are saved. On a failure the
 * document stays unsaved and the panel says why until a save works. */
int st_session_save(st_session *s, const char *path);
/* Saves to `path` the user chose (with .exr added where it lacks it) and
 * from then on saves there. */
int st_session_save_as(st_session *s, const char *path);

/* Asks what to do with the unsaved changes before quitting or opening
 * `path`: the question holds until it is answered or the changes change. */
void st_session_ask(st_session *s, st_ask kind, const char *path);
/* Whether `kind` was asked about and the question still holds. */
bool st_session_asked(const st_session *s, st_ask kind);
/* The answer to the question: saves (and goes on only where the save
 * worked), lets the changes go (with the recovery file this session wrote
 * of them), or keeps them. Quitting sets `quit`: a recovered session's
 * changes can be kept in its recovery file (ST_ANSWER_KEEP, written again
 * first). Opening, or recovering, opens with the pyramids `pyramids`
 * (ST_DOC_* bits). An answer a question does not take is ignored. */
void st_session_answer(st_session *s, st_answer a, unsigned pyramids);

/* Replaces the document with the map at `path`, keeping the pyramids
 * `pyramids`, built on the GPU and read back when needed. On a failure the
 * document stays as it was and the panel says why. */
int st_session_open(st_session *s, const char *path, unsigned pyramids);
/* Opens `path`, asking first when there are unsaved changes. */
void st_session_request_open(st_session *s, const char *path, unsigned pyramids);
/* A new, empty w x h map as the document, saved to `path` at once (a map
 * the editor was asked to open that is not there yet). When the save fails,
 * the map stays, unsaved, and the panel says why. A file at `path` by now
 * is never replaced: ST_ERR_ARG, and the document stays. */
int st_session_create(st_session *s, int w, int h, const char *path, unsigned pyramids);

/* Writes the recovery file when there are unsaved changes. A failure is said
 * once (as `failed`: what was tried), on stderr and in the panel, until it
 * works again. */
int st_session_write_recovery(st_session *s, const char *failed);
/* The recovery file, when `autosave_every` seconds passed since the last,
 * or once ST_AUTOSAVE_SETTLED seconds (at most autosave_every) passed
 * since a change it does not hold yet: a crash loses at most the last few
 * seconds of work, not a minute. */
int st_session_autosave(st_session *s, double now);
#define ST_AUTOSAVE_SETTLED 5.0

/* Says a read-back from the GPU that failed (once each; the CPU built what
 * it could not bring back). */
void st_session_fills_told(st_session *s);

/* At the end of the session: removes this session's own recovery file when
 * nothing is lost (nothing unsaved: saved, or let go on purpose; and `rc`
 * 0), then frees the mirror and the document. */
void st_session_end(st_session *s, int rc);

#endif
