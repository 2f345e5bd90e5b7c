/* dialog.c: the desktop's own file dialog, where the machine has one.
 *
 * zenity (GNOME and most others) or kdialog (KDE), found on PATH when the
 * editor asks; $STRATA_DIALOG names another program of zenity's command
 * line, or "none" for the panel's typed path. The program runs without a
 * shell (execvp), so a path is never parsed as a command. */
#define _POSIX_C_SOURCE 200809L
#include "dialog.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

/* The full path of `name` on PATH, or false. */
static bool on_path(const char *name, char *out, size_t n)
{
    if (strchr(name, '/')) {
        snprintf(out, n, "%s", name);
        return access(out, X_OK) == 0;
    }
    const char *path = getenv("PATH");
    if (!path)
        return false;
    while (*path) {
        const char *end = strchr(path, ':');
        size_t len = end ? (size_t)(end - path) : strlen(path);
        snprintf(out, n, "%.*s/%s", (int)len, len ? path : ".", name);
        struct stat sb;
        if (stat(out, &sb) == 0 && S_ISREG(sb.st_mode) && access(out, X_OK) == 0)
            return true;
        path += len + (end ? 1 : 0);
    }
    return false;
}

const char *st_dialog_program(char *buf, size_t n)
{
    const char *forced = getenv("STRATA_DIALOG");
    if (forced && *forced)
        return strcmp(forced, "none") && on_path(forced, buf, n) ? buf : NULL;
    if (on_path("zenity", buf, n) || on_path("kdialog", buf, n))
        return buf;
    return NULL;
}

static const char *const map_patterns = "*.exr *.png *.tga *.bmp *.jpg *.jpeg *.tif *.tiff *.r16 *.raw";

int st_dialog_file(bool save, const char *start, char *out, size_t n)
{
    char prog[4096];
    if (!st_dialog_program(prog, sizeof prog))
        return -1;
    const char *base = strrchr(prog, '/') ? strrchr(prog, '/') + 1 : prog;
    bool kde = !strcmp(base, "kdialog");
    char filter[256], title[64];
    snprintf(title, sizeof title, "strata: %s", save ? "save the map as" : "open a map");
    const char *argv[16];
    int k = 0;
    argv[k++] = prog;
    if (kde) {
        snprintf(filter, sizeof filter, "%s|height maps", save ? "*.exr" : map_patterns);
        argv[k++] = save ? "--getsavefilename" : "--getopenfilename";
        argv[k++] = start && *start ? start : ".";
        argv[k++] = filter;
        argv[k++] = "--title";
        argv[k++] = title;
    } else {
        snprintf(filter, sizeof filter, "height maps | %s", save ? "*.exr" : map_patterns);
        argv[k++] = "--file-selection";
        argv[k++] = "--title";
        argv[k++] = title;
        argv[k++] = "--file-filter";
        argv[k++] = filter;
        if (save) {
            argv[k++] = "--save";
            argv[k++] = "--confirm-overwrite";
        }
        if (start && *start) {
            argv[k++] = "--filename";
            argv[k++] = start;
        }
    }
    argv[k] = NULL;
    int fd[2];
    if (pipe(fd) != 0)
        return -1;
    pid_t pid = fork();
    if (pid < 0) {
        close(fd[0]);
        close(fd[1]);
        return -1;
    }
    if (pid == 0) {
        dup2(fd[1], STDOUT_FILENO);
        close(fd[0]);
        close(fd[1]);
        execv(prog, (char *const *)argv);
        _exit(127);
    }
    close(fd[1]);
    size_t got = 0;
    ssize_t r;
    while ((r = read(fd[0], out + got, n - 1 - got)) > 0 || (r < 0 && errno == EINTR))
        if (r > 0 && (got += (size_t)r) >= n - 1)
            break;
    close(fd[0]);
    out[got] = '\0';
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    char *nl = strchr(out, '\n');
    if (nl)
        *nl = '\0';
    if (!WIFEXITED(status) || WEXITSTATUS(status) == 127)
        return -1; /* it did not run */
    if (WEXITSTATUS(status) != 0 || !out[0])
        return 0; /* cancelled */
    return 1;
}
