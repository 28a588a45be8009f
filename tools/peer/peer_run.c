/* peer_run.c - runs a peer renderer as a child process in a fresh work directory, timed and logged
 * (see peer_run.h). */
#define _GNU_SOURCE
#include "peer_run.h"

#include <errno.h>
#include <fcntl.h>
#include <ftw.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

double pn_peer_now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int pn_peer_mkdtemp(char *dir, size_t size, const char *prefix, pn_error *err) {
    const char *tmp = getenv("TMPDIR");
    snprintf(dir, size, "%s/%s.XXXXXX", tmp && *tmp ? tmp : "/tmp", prefix);
    if (!mkdtemp(dir)) return pn_error_set(err, PN_EXIT_RUNTIME, "%s: cannot create: %s", dir, strerror(errno));
    return 0;
}

static int rm_entry(const char *path, const struct stat *st, int flag, struct FTW *ftw) {
    (void)st, (void)flag, (void)ftw;
    return remove(path);
}

void pn_peer_remove_tree(const char *dir) { nftw(dir, rm_entry, 16, FTW_DEPTH | FTW_PHYS); }

char *pn_peer_read_text(const char *path) {
    FILE *fp = fopen(path, "rb");
    if (!fp) return NULL;
    size_t cap = 1 << 16, len = 0, n;
    char *s = malloc(cap + 1);
    while (s && (n = fread(s + len, 1, cap - len, fp)) > 0) {
        len += n;
        if (len == cap) {
            char *t = realloc(s, 2 * cap + 1);
            if (!t) free(s);
            s = t, cap *= 2;
        }
    }
    fclose(fp);
    if (s) s[len] = '\0';
    return s;
}

void pn_peer_failure_line(const char *log, char *out, size_t size) {
    const char *best = NULL, *last = NULL;
    for (const char *p = log; p && *p;) {
        const char *eol = strchr(p, '\n');
        size_t len = eol ? (size_t)(eol - p) : strlen(p);
        if (len > 0) last = p;
        if (!best && len > 0 && (strstr(p, "rror") && (!eol || strstr(p, "rror") < eol))) best = p;
        p = eol ? eol + 1 : NULL;
    }
    const char *l = best ? best : last;
    size_t len = l ? strcspn(l, "\n") : 0;
    snprintf(out, size, "%.*s", (int)(len < size ? len : size - 1), l ? l : "(no output)");
}

int pn_peer_run(char *const argv[], const char *dir, const char *log_path, bool home_is_dir, pn_peer_result *r,
                pn_error *err) {
    double t0 = pn_peer_now();
    pid_t pid = fork();
    if (pid < 0) return pn_error_set(err, PN_EXIT_RUNTIME, "fork: %s", strerror(errno));
    if (pid == 0) {
        int fd = open(log_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fd < 0 || chdir(dir) || (home_is_dir && setenv("HOME", dir, 1))) _exit(126);
        dup2(fd, 1), dup2(fd, 2), close(fd);
        int devnull = open("/dev/null", O_RDONLY);
        if (devnull >= 0) dup2(devnull, 0), close(devnull);
        execvp(argv[0], argv);
        fprintf(stderr, "cannot run %s: %s\n", argv[0], strerror(errno));
        _exit(127);
    }
    struct rusage ru;
    while (wait4(pid, &r->status, 0, &ru) < 0)
        if (errno != EINTR) return pn_error_set(err, PN_EXIT_RUNTIME, "wait: %s", strerror(errno));
    r->wall_s = pn_peer_now() - t0;
    r->cpu_s = (double)ru.ru_utime.tv_sec + 1e-6 * (double)ru.ru_utime.tv_usec + (double)ru.ru_stime.tv_sec +
               1e-6 * (double)ru.ru_stime.tv_usec;
    return 0;
}

bool pn_peer_ok(const pn_peer_result *r) { return WIFEXITED(r->status) && WEXITSTATUS(r->status) == 0; }
