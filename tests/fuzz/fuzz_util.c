#define _POSIX_C_SOURCE 200809L
#include "fuzz_util.h"

#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* The last file written, removed at exit: each input overwrites the one
 * before it, and a run leaves nothing behind. */
static char path[128];

static void remove_temp(void)
{
    if (path[0])
        unlink(path);
}

const char *fuzz_write_temp(const uint8_t *data, size_t size, const char *ext)
{
    static bool registered;
    if (!registered && atexit(remove_temp) == 0)
        registered = true;
    if (path[0])
        unlink(path); /* the extension may differ from the last input's */
    snprintf(path, sizeof path, "/tmp/strata-fuzz-%d%s", (int)getpid(), ext);
    FILE *f = fopen(path, "wb");
    if (!f)
        return NULL;
    size_t n = fwrite(data, 1, size, f);
    fclose(f);
    return n == size ? path : NULL;
}

char *fuzz_text(const uint8_t *data, size_t size)
{
    char *text = malloc(size + 1);
    if (text) {
        memcpy(text, data, size);
        text[size] = '\0';
    }
    return text;
}
