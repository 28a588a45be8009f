/* atomic_file.c - temp file + rename, and a signal-safe registry of live temp files. */
#define _POSIX_C_SOURCE 200809L

#include "penumbra/util/atomic_file.h"

#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* ---- registry of live temp files ------------------------------------------------------------
 * A fixed array, because the signal handler may neither allocate nor lock. A slot's state is
 * FREE, CLAIMED (being filled in: the handler must not read the path) or LIVE. Lock-free
 * atomics are async-signal-safe. */
enum { SLOT_FREE = 0, SLOT_CLAIMED = 1, SLOT_LIVE = 2 };
_Static_assert(ATOMIC_INT_LOCK_FREE == 2, "the signal handler needs lock-free atomic_int");

static atomic_int live_state[PN_ATOMIC_MAX_LIVE];
static char live_path[PN_ATOMIC_MAX_LIVE][PN_PATH_MAX];

static int registry_add(const char *path) {
    for (int i = 0; i < PN_ATOMIC_MAX_LIVE; ++i) {
        int expected = SLOT_FREE;
        if (atomic_compare_exchange_strong(&live_state[i], &expected, SLOT_CLAIMED)) {
            memcpy(live_path[i], path, strlen(path) + 1);
            atomic_store(&live_state[i], SLOT_LIVE);
            return i;
        }
    }
    return -1;
}

static void registry_remove(int slot) {
    if (slot >= 0 && slot < PN_ATOMIC_MAX_LIVE) atomic_store(&live_state[slot], SLOT_FREE);
}

void pn_atomic_unlink_all_live(void) {
    for (int i = 0; i < PN_ATOMIC_MAX_LIVE; ++i)
        if (atomic_load(&live_state[i]) == SLOT_LIVE) unlink(live_path[i]);
}

static void write_str(const char *s) {
    size_t n = strlen(s); /* strlen is async-signal-safe (POSIX.1-2016) */
    while (n > 0) {
        ssize_t w = write(STDERR_FILENO, s, n);
        if (w <= 0) return;
        s += w;
        n -= (size_t)w;
    }
}

static const char *volatile signal_line; /* pn_atomic_set_signal_line; NULL: the usual lines */

void pn_atomic_set_signal_line(const char *line) { signal_line = line; }

static void on_signal(int sig) {
    pn_atomic_unlink_all_live();
    const char *line = signal_line;
    write_str(line ? line
              : sig == SIGINT ? "penumbra: interrupted (SIGINT), incomplete output files removed\n"
                              : "penumbra: terminated (SIGTERM), incomplete output files removed\n");
    _exit(PN_EXIT_INTERRUPTED);
}

void pn_atomic_install_signal_cleanup(void) {
    static atomic_flag installed = ATOMIC_FLAG_INIT;
    if (atomic_flag_test_and_set(&installed)) return;
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    /* One cleanup at a time: a second signal waits until the first handler has exited. */
    sigaddset(&sa.sa_mask, SIGINT);
    sigaddset(&sa.sa_mask, SIGTERM);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

/* ---- helpers --------------------------------------------------------------------------------- */

/* Errors that mean "the path the user gave cannot be written", as opposed to the machine
 * running out of something. */
static int status_for_errno(int e) {
    switch (e) {
    case EACCES: case EPERM: case ENOENT: case ENOTDIR: case EROFS: case EISDIR:
    case ENAMETOOLONG: case ELOOP:
        return PN_EXIT_BAD_INPUT;
    default:
        return PN_EXIT_RUNTIME;
    }
}

/* The process umask without changing it (umask(2) can only be read by setting it, which races
 * with other threads creating files): Linux reports it in /proc/self/status. */
static mode_t current_umask(void) {
    mode_t mask = 022;
    FILE *f = fopen("/proc/self/status", "r");
    if (!f) return mask;
    char line[256];
    while (fgets(line, sizeof line, f)) {
        if (strncmp(line, "Umask:", 6) == 0) {
            mask = (mode_t)strtol(line + 6, NULL, 8) & 0777;
            break;
        }
    }
    fclose(f);
    return mask;
}

/* Splits path into its directory ("." when none) and base name. */
static int split_path(const char *path, char *dir, size_t dir_size, const char **base) {
    const char *slash = strrchr(path, '/');
    if (!slash) {
        *base = path;
        if (dir_size < 2) return -1;
        strcpy(dir, ".");
        return 0;
    }
    *base = slash + 1;
    size_t n = (size_t)(slash - path);
    if (n == 0) n = 1; /* "/name": the root directory */
    if (n + 1 > dir_size) return -1;
    memcpy(dir, path, n);
    dir[n] = '\0';
    return 0;
}

static void fsync_dir(const char *dir) {
    /* Durability of the rename itself; a failure here loses nothing already visible, so it is
     * not reported. */
    int fd = open(dir, O_RDONLY | O_DIRECTORY);
    if (fd < 0) return;
    fsync(fd);
    close(fd);
}

/* ---- public API ------------------------------------------------------------------------------ */

int pn_atomic_begin(pn_atomic *a, const char *final_path, pn_error *err) {
    memset(a, 0, sizeof *a);
    a->slot = -1;
    if (!final_path || !final_path[0])
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "output path is empty");
    char dir[PN_PATH_MAX];
    const char *base;
    size_t len = strlen(final_path);
    /* "<dir>/.<base>.XXXXXX" is at most len + 8 characters. */
    if (len + 9 > PN_PATH_MAX || split_path(final_path, dir, sizeof dir, &base))
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: cannot write: path too long", final_path);
    if (!base[0] || strcmp(base, ".") == 0 || strcmp(base, "..") == 0)
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: cannot write: %s", final_path,
                            strerror(EISDIR));
    struct stat st;
    if (stat(final_path, &st) == 0 && S_ISDIR(st.st_mode))
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: cannot write: %s", final_path,
                            strerror(EISDIR));

    memcpy(a->final_path, final_path, len + 1);
    snprintf(a->tmp_path, sizeof a->tmp_path, "%.*s.%s.XXXXXX", (int)(base - final_path),
             final_path, base);

    /* Block SIGINT/SIGTERM in this thread between creating the file and registering it, so a
     * signal cannot fall into the gap and leave an unregistered temp file. */
    sigset_t block, old;
    sigemptyset(&block);
    sigaddset(&block, SIGINT);
    sigaddset(&block, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &block, &old);
    int fd = mkstemp(a->tmp_path);
    int e = errno;
    if (fd >= 0) a->slot = registry_add(a->tmp_path);
    pthread_sigmask(SIG_SETMASK, &old, NULL);

    if (fd < 0)
        return pn_error_set(err, status_for_errno(e), "%s: cannot write: %s", final_path,
                            strerror(e));
    if (a->slot < 0) {
        close(fd);
        unlink(a->tmp_path);
        return pn_error_set(err, PN_EXIT_RUNTIME,
                            "%s: cannot write: more than %d output files open at once", final_path,
                            PN_ATOMIC_MAX_LIVE);
    }
    a->fp = fdopen(fd, "wb");
    if (!a->fp) {
        e = errno;
        close(fd);
        pn_atomic_abort(a);
        return pn_error_set(err, PN_EXIT_RUNTIME, "%s: cannot write: %s", final_path,
                            strerror(e));
    }
    return 0;
}

int pn_atomic_commit(pn_atomic *a, pn_error *err) {
    if (a->slot < 0 || !a->fp)
        return pn_error_set(err, PN_EXIT_RUNTIME, "%s: internal error: commit without begin",
                            a->final_path[0] ? a->final_path : "(output)");
    const char *step = NULL;
    int e = 0;
    if (ferror(a->fp)) {
        step = "write failed"; /* errno of the failed fwrite is gone by now */
    } else if (fflush(a->fp) != 0) {
        step = "write failed";
        e = errno;
    } else if (fsync(fileno(a->fp)) != 0) {
        step = "fsync failed";
        e = errno;
    } else {
        struct stat st;
        mode_t mode = (stat(a->final_path, &st) == 0 && S_ISREG(st.st_mode))
                          ? (st.st_mode & 07777)
                          : (0666 & ~current_umask());
        if (fchmod(fileno(a->fp), mode) != 0) {
            step = "chmod failed";
            e = errno;
        }
    }
    FILE *fp = a->fp;
    a->fp = NULL;
    if (fclose(fp) != 0 && !step) {
        step = "close failed";
        e = errno;
    }
    if (!step && rename(a->tmp_path, a->final_path) != 0) {
        step = "rename failed";
        e = errno;
    }
    if (step) {
        pn_atomic_abort(a);
        return pn_error_set(err, PN_EXIT_RUNTIME, "%s: cannot write: %s%s%s", a->final_path,
                            step, e ? ": " : "", e ? strerror(e) : "");
    }
    registry_remove(a->slot);
    a->slot = -1;
    char dir[PN_PATH_MAX];
    const char *base;
    if (split_path(a->final_path, dir, sizeof dir, &base) == 0) fsync_dir(dir);
    return 0;
}

void pn_atomic_abort(pn_atomic *a) {
    if (a->fp) {
        fclose(a->fp);
        a->fp = NULL;
    }
    if (a->slot >= 0) {
        unlink(a->tmp_path);
        registry_remove(a->slot);
        a->slot = -1;
    }
}
