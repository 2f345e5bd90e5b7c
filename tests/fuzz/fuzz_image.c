/* Fuzz target: PNG and TGA import (stb_image through st_map_load); the first
 * byte picks the format and Policarpo's depth convention. Inputs whose
 * header claims more than 128 x 128 texels are skipped: decoding them in
 * full is correct but slow, and the fuzzer would spend its time there
 * instead of exploring (the size limits themselves are fuzzed by fuzz_exr
 * and tested by test_io). */
#include <stdint.h>

#include "stb_image.h"

#include "fuzz_util.h"
#include "io.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1 || size > (1u << 22))
        return 0;
    int w, h, comp;
    if (stbi_info_from_memory(data + 1, (int)(size - 1), &w, &h, &comp) &&
        (long long)w * h > 128 * 128)
        return 0;
    const char *path = fuzz_write_temp(data + 1, size - 1, (data[0] & 1) ? ".tga" : ".png");
    st_load_opts opts = {.depth_convention = (data[0] & 2) != 0};
    st_map *m = NULL;
    if (path && st_map_load(path, &opts, &m, NULL) == 0)
        st_map_destroy(&m);
    return 0;
}
