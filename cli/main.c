/* strata: one binary; the command table is in commands.c. */
#define _POSIX_C_SOURCE 200809L
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "commands.h"

/* A big map's textures live in the GL driver's memory (all of it, with a
 * software rasterizer), which it allocates with malloc and fills once. Faulting
 * that memory in by 4 KiB pages costs about twice as long as by huge pages:
 * on the development machine, building an 8192x8192 map's pyramid took 15.7 s
 * one way and 8.5 s the other. glibc advises huge pages for its own big
 * blocks only when the glibc.malloc.hugetlb tunable is set, and tunables are
 * read when a process starts, so strata starts itself again once with it set.
 * That second start costs as much as the first (77 ms there), so it is made
 * only when the command names a file of BIG_FILE bytes or more: a map that
 * size fills hundreds of MiB of textures. STRATA_HUGEPAGES=0 never restarts,
 * STRATA_HUGEPAGES=1 always does. Other C libraries, and a failed exec,
 * simply go on. */
#define BIG_FILE ((off_t)32 << 20)

static bool names_big_file(int argc, char **argv)
{
    struct stat st;
    for (int i = 1; i < argc; i++)
        if (argv[i][0] != '-' && stat(argv[i], &st) == 0 && S_ISREG(st.st_mode) &&
            st.st_size >= BIG_FILE)
            return true;
    return false;
}

static void huge_pages(int argc, char **argv)
{
#if defined(__linux__) && defined(__GLIBC__)
    const char *mode = getenv("STRATA_HUGEPAGES"), *tun = getenv("GLIBC_TUNABLES");
    if ((mode && !strcmp(mode, "0")) || (tun && strstr(tun, "glibc.malloc.hugetlb")) ||
        (!(mode && !strcmp(mode, "1")) && !names_big_file(argc, argv)))
        return;
    char value[1024];
    int n = snprintf(value, sizeof value, "%s%sglibc.malloc.hugetlb=1", tun ? tun : "",
                     tun && *tun ? ":" : "");
    if (n < 0 || (size_t)n >= sizeof value || setenv("GLIBC_TUNABLES", value, 1))
        return;
    execv("/proc/self/exe", argv);
    /* still here: the tunable stays set for children, which is harmless */
#else
    (void)argc;
    (void)argv;
#endif
}

int main(int argc, char **argv)
{
    huge_pages(argc, argv);
    return st_cli_main(argc, argv);
}
