/* Fuzz target: the stroke-script parser, then running what parses (strokes,
 * undo and redo) on a small map with both pyramids kept. After every line
 * the incremental pyramids must equal a full rebuild (st_doc_run_script's
 * check), and at the end every texel must be canonical; undoing everything
 * must give back the map as it was. Any breach aborts. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "doc.h"
#include "fuzz_util.h"
#include "result.h"
#include "scenes.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static st_presets presets;
    static st_map *start;
    if (!start) {
        st_presets_load_dir(st_presets_default_dir(), &presets, NULL);
        if (st_scene_create("seams", 37, 29, &start))
            abort();
    }
    char *text = fuzz_text(data, size);
    if (!text)
        return 0;
    st_script s;
    if (st_script_parse(text, &presets, &s) == 0) {
        st_map *m = NULL;
        st_doc *d = NULL;
        if (st_map_clone(start, &m) || st_doc_create(m, ST_DOC_COLUMNS_GAP | ST_DOC_COLUMNS_PAPER, (size_t)8 << 20, &d))
            abort();
        /* keep the brushes small: the fuzzer looks for wrong answers, not slow dabs */
        for (int i = 0; i < s.n; i++)
            if (s.cmds[i].brush.radius > 24.0f)
                s.cmds[i].brush.radius = 24.0f;
        if (st_doc_run_script(d, &s, true)) {
            fprintf(stderr, "%s\n", st_error_detail());
            abort();
        }
        if (st_map_validate(st_doc_map(d))) {
            fprintf(stderr, "not canonical: %s\n", st_error_detail());
            abort();
        }
        while (st_doc_undo(d)) {
        }
        /* (unless the memory cap dropped the oldest steps) */
        for (size_t i = 0; !st_doc_stats(d)->dropped_steps && i < (size_t)37 * 29; i++) {
            float a[4], b[4]; /* a stroke may have widened the map: by value */
            st_texels_get(st_doc_map(d)->px, st_doc_map(d)->ch, i, a);
            st_texels_get(start->px, start->ch, i, b);
            if (memcmp(a, b, sizeof a))
                abort();
        }
        st_doc_destroy(&d);
        st_script_free(&s);
    }
    free(text);
    return 0;
}
