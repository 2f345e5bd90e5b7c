/* stroke.h: brush preset sets, stroke scripts, and dab spacing along a stroke.
 *
 * Stroke scripts (docs/DESIGN.md section 5, pinned):
 *     # comment
 *     stroke PRESET [key=value ...] : x,y x,y ...
 *     undo
 *     redo
 * Keys: layer=auto|0|1|2|3, radius= (texels), strength= (0..1), height= (0..1).
 * Points are in texels. A malformed line is an error naming its line number;
 * st_script_parse checks the whole script before anything runs, so a bad
 * script changes nothing. In scripts, layer=auto is the top of block 1.
 *
 * Ownership: st_presets and st_script own their arrays; free them with the
 * matching _free. Not thread-safe.
 */
#ifndef ST_STROKE_H
#define ST_STROKE_H

#include <stdbool.h>
#include <stddef.h>

#include "brush.h"

#define ST_SCRIPT_MAX_BYTES ((size_t)64 << 20)
#define ST_STROKE_MAX_POINTS 1000000

typedef struct st_presets {
    int n;
    st_brush *b;
} st_presets;

/* Reads every *.brush file of `dir`, in name order. A bad preset is reported
 * through `warn` (its name and line) and skipped; the others load. Errors:
 * ST_ERR_NOFILE when the folder cannot be read, ST_ERR_NOMEM. */
int st_presets_load_dir(const char *dir, st_presets *out, void (*warn)(const char *msg));

/* The folder the presets come from: $STRATA_BRUSHES, else the brushes/ folder
 * of the source tree strata was built from. */
const char *st_presets_default_dir(void);

void st_presets_free(st_presets *p);

/* The preset named `name`, or NULL. */
const st_brush *st_presets_find(const st_presets *p, const char *name);

typedef enum st_script_op { ST_OP_STROKE = 0, ST_OP_UNDO, ST_OP_REDO } st_script_op;

typedef struct st_script_cmd {
    st_script_op op;
    int line;
    st_brush brush; /* the preset with the line's keys applied; borrows its tip */
    int layer;      /* resolved: 0..3 */
    int npts;
    float *pts;     /* 2 * npts */
} st_script_cmd;

typedef struct st_script {
    int n;
    st_script_cmd *cmds;
    size_t strokes;
} st_script;

/* Errors: ST_ERR_FORMAT with "line N: ..." in the detail, ST_ERR_NOMEM. */
int st_script_parse(const char *text, const st_presets *presets, st_script *out);

/* Reads and parses a script file (at most ST_SCRIPT_MAX_BYTES). */
int st_script_load(const char *path, const st_presets *presets, st_script *out);

void st_script_free(st_script *s);

/* Dab placement along a stroke: the first point gets a dab, then one every
 * `spacing` texels of path length, carried across segments. */
typedef struct st_stroke_path {
    bool started;
    float x, y;  /* last point */
    float carry; /* path length since the last dab */
    float spacing;
} st_stroke_path;

void st_stroke_path_begin(st_stroke_path *p, float spacing);

/* Adds a point; calls dab(user, x, y) for each dab it places. */
void st_stroke_path_add(st_stroke_path *p, float x, float y,
                        void (*dab)(void *user, float x, float y), void *user);

/* The spacing in texels a brush uses: spacing x radius, at least 0.5. */
float st_brush_spacing_texels(const st_brush *b);

#endif
