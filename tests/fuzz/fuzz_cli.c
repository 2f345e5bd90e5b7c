/* Fuzz target: whole command lines through the real command table
 * (st_cli_main), as NUL-separated arguments. The harness keeps each run
 * small and inside its own folder: the command must be one of the headless
 * CPU commands (new, info, pyramid, trace, export, sculpt), no argument may
 * hold a '/', '..' or a number above 300, and every run starts from the same
 * files (a map, a PNG, two stroke scripts), anything it wrote being removed
 * afterwards. The GPU paths are tested by the GL tests and `bench soak`. */
#define _POSIX_C_SOURCE 200809L
#include <ctype.h>
#include <dirent.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "commands.h"
#include "fuzz_util.h"
#include "io.h"
#include "scenes.h"

static const char *const fixtures[] = {"a.exr", "b.png", "s.strokes", "e.strokes", NULL};

static int is_fixture(const char *name)
{
    for (int i = 0; fixtures[i]; i++)
        if (!strcmp(name, fixtures[i]))
            return 1;
    return !strcmp(name, ".") || !strcmp(name, "..");
}

static void remove_tree(const char *path)
{
    struct stat sb;
    if (lstat(path, &sb))
        return;
    if (S_ISDIR(sb.st_mode)) {
        DIR *d = opendir(path);
        struct dirent *e;
        char sub[4096];
        while (d && (e = readdir(d)))
            if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) {
                snprintf(sub, sizeof sub, "%s/%s", path, e->d_name);
                remove_tree(sub);
            }
        if (d)
            closedir(d);
        rmdir(path);
    } else {
        unlink(path);
    }
}

static void clean(void)
{
    DIR *d = opendir(".");
    struct dirent *e;
    while (d && (e = readdir(d)))
        if (!is_fixture(e->d_name))
            remove_tree(e->d_name);
    if (d)
        closedir(d);
}

static char dir[] = "/tmp/strata-fuzz-cli-XXXXXX";

static void remove_dir(void)
{
    if (chdir("/") == 0)
        remove_tree(dir);
}

static int setup(void)
{
    if (!mkdtemp(dir) || chdir(dir))
        return -1;
    atexit(remove_dir);
    st_map *m = NULL;
    if (st_scene_create("seams", 20, 16, &m) || st_map_save("a.exr", m))
        return -1;
    st_image img = {.w = m->w, .h = m->h, .nch = 1};
    float *px = malloc((size_t)m->w * m->h * sizeof(float));
    for (int i = 0; i < m->w * m->h; i++)
        px[i] = m->px[(size_t)i * (size_t)m->ch]; /* R */
    img.px = px;
    int rc = st_png_write("b.png", &img, 8);
    free(px);
    st_map_destroy(&m);
    FILE *f = fopen("s.strokes", "w");
    if (!f)
        return -1;
    fputs("stroke raise radius=3 : 4,4 12,9\nstroke carve height=0.3 : 10,8\nundo\nredo\n", f);
    fclose(f);
    f = fopen("e.strokes", "w");
    if (!f)
        return -1;
    fclose(f);
    return rc; /* the commands print; scripts/fuzz.sh runs this with -close_fd_mask=3 */
}

static int allowed(char **argv, int argc)
{
    static const char *const cmds[] = {"new", "info", "pyramid", "trace", "export", "sculpt", NULL};
    int ok = 0;
    for (int i = 0; cmds[i]; i++)
        ok |= argc >= 2 && !strcmp(argv[1], cmds[i]);
    for (int i = 1; i < argc && ok; i++) {
        const char *a = argv[i];
        if (strchr(a, '/') || strstr(a, "..") || strlen(a) > 64 || !strcmp(a, "--gpu"))
            return 0;
        for (const char *p = a; *p;) {
            if (isdigit((unsigned char)*p)) {
                long v = strtol(p, (char **)&p, 10);
                if (v > 300)
                    return 0;
            } else {
                p++;
            }
        }
    }
    return ok;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static int ready;
    if (!ready) {
        if (setup())
            abort();
        ready = 1;
    }
    char *buf = fuzz_text(data, size);
    if (!buf)
        return 0;
    char *argv[33] = {"strata"};
    int argc = 1;
    for (char *arg = buf; arg < buf + size && argc < 32; arg += strlen(arg) + 1)
        argv[argc++] = arg;
    argv[argc] = NULL;
    if (allowed(argv, argc))
        st_cli_main(argc, argv);
    clean();
    free(buf);
    return 0;
}
