/* Fuzz target: PNG and TGA import (stb_image through st_map_load); the first
 * byte picks the format and Policarpo's depth convention. */
#include <stdint.h>

#include "fuzz_util.h"
#include "io.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1)
        return 0;
    const char *path = fuzz_write_temp(data + 1, size - 1, (data[0] & 1) ? ".tga" : ".png");
    st_load_opts opts = {.depth_convention = (data[0] & 2) != 0};
    st_map *m = NULL;
    if (path && st_map_load(path, &opts, &m, NULL) == 0)
        st_map_destroy(&m);
    return 0;
}
