/* Fuzz target: the stroke-script parser, then running what parses on a small
 * map (so the strokes' points and keys reach the brushes too). */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "doc.h"
#include "fuzz_util.h"
#include "scenes.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static st_presets presets;
    static int loaded;
    if (!loaded) {
        st_presets_load_dir(st_presets_default_dir(), &presets, NULL);
        loaded = 1;
    }
    char *text = fuzz_text(data, size);
    if (!text)
        return 0;
    st_script s;
    if (st_script_parse(text, &presets, &s) == 0) {
        st_map *m = NULL;
        st_doc *d = NULL;
        if (st_scene_create("seams", 37, 29, &m) == 0 &&
            st_doc_create(m, ST_DOC_GAP, (size_t)8 << 20, &d) == 0) {
            /* keep the brushes small: the fuzzer looks for crashes, not slow dabs */
            for (int i = 0; i < s.n; i++)
                if (s.cmds[i].brush.radius > 64.0f)
                    s.cmds[i].brush.radius = 64.0f;
            st_doc_run_script(d, &s, 0);
        }
        st_doc_destroy(&d);
        st_script_free(&s);
    }
    free(text);
    return 0;
}
