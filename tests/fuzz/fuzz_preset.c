/* Fuzz target: the brush-preset parser. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_util.h"

#include "brush.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char *text = fuzz_text(data, size);
    if (!text)
        return 0;
    st_brush b;
    if (st_brush_parse(text, "fuzz.brush", "/nonexistent", &b) == 0)
        st_brush_free(&b);
    free(text);
    return 0;
}
