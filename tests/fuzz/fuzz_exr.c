/* Fuzz target: EXR import (OpenEXRCore through st_map_load). */
#define _POSIX_C_SOURCE 200809L
#include <stdint.h>
#include <stdio.h>
#include <unistd.h>

#include "fuzz_util.h"
#include "io.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_write_temp(data, size, ".exr");
    st_map *m = NULL;
    if (path && st_map_load(path, NULL, &m, NULL) == 0)
        st_map_destroy(&m);
    return 0;
}
