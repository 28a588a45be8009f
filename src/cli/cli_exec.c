/* cli_exec.c - the commands' process helpers: output names, running a sibling executable (the
 * subcommands that live in their own programs), and the default thread count. */
#define _GNU_SOURCE
#include "penumbra/cli/cli.h"

#include <errno.h>
#include <limits.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

char *pn_cli_replace_ext(const char *path, const char *new_ext) {
    const char *slash = strrchr(path, '/');
    const char *base = slash ? slash + 1 : path;
    const char *dot = strrchr(base, '.');
    size_t stem = dot && dot != base ? (size_t)(dot - path) : strlen(path);
    char *out = malloc(stem + strlen(new_ext) + 1);
    if (!out) return NULL;
    memcpy(out, path, stem);
    strcpy(out + stem, new_ext);
    return out;
}

int pn_cli_exec_sibling(const char *name, int argc, char **argv, pn_error *err) {
    char self[PATH_MAX];
    ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
    if (n <= 0) return pn_error_set(err, PN_EXIT_RUNTIME, "cannot find my own executable: %s", strerror(errno));
    self[n] = '\0';
    char *slash = strrchr(self, '/');
    if (!slash) return pn_error_set(err, PN_EXIT_RUNTIME, "cannot find my own directory");
    slash[1] = '\0';
    char path[PATH_MAX + 64];
    snprintf(path, sizeof path, "%s%s", self, name);
    if (access(path, X_OK) != 0)
        return pn_error_set(err, PN_EXIT_RUNTIME, "%s: not built (expected next to penumbra at %s)", name, path);
    char **args = calloc((size_t)argc + 1, sizeof *args);
    if (!args) return pn_error_set(err, PN_EXIT_RUNTIME, "out of memory");
    args[0] = path;
    for (int i = 1; i < argc; ++i) args[i] = argv[i];
    execv(path, args);
    free(args);
    return pn_error_set(err, PN_EXIT_RUNTIME, "%s: cannot run: %s", path, strerror(errno));
}

int pn_cli_default_threads(void) {
    cpu_set_t set;
    if (sched_getaffinity(0, sizeof set, &set) == 0) {
        int n = CPU_COUNT(&set);
        if (n > 0) return n;
    }
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n > 0 ? (int)n : 1;
}
