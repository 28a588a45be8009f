/* peer_run.h - running an established renderer (POV-Ray, Blender) as a child process in a fresh
 * work directory: its output goes to a log file, its wall and CPU time are measured, and the
 * log line that explains a failure is picked out. */
#ifndef PN_PEER_RUN_H
#define PN_PEER_RUN_H

#include <stdbool.h>
#include <stddef.h>

#include "penumbra/util/error.h"

/* Monotonic seconds. */
double pn_peer_now(void);

/* Creates $TMPDIR/PREFIX.XXXXXX (or /tmp/...) into dir. */
int pn_peer_mkdtemp(char *dir, size_t size, const char *prefix, pn_error *err);

/* Removes the directory tree dir (best effort). */
void pn_peer_remove_tree(const char *dir);

/* The whole file as a NUL-terminated string (malloc'd), NULL when unreadable. */
char *pn_peer_read_text(const char *path);

/* The log line that explains a failure: the first mentioning an error, else the last one. */
void pn_peer_failure_line(const char *log, char *out, size_t size);

typedef struct pn_peer_result {
    int status;          /* wait status */
    double wall_s, cpu_s; /* the child's wall and CPU time (user + system, children included) */
} pn_peer_result;

/* Runs argv (argv[0] looked up on PATH) in dir with stdout and stderr to log_path and stdin from
 * /dev/null; with home_is_dir, HOME is dir (no user configuration). Exit status 127 means the
 * program could not be started. Fails only when fork or wait fail. */
int pn_peer_run(char *const argv[], const char *dir, const char *log_path, bool home_is_dir, pn_peer_result *r,
                pn_error *err);

/* True when the child exited with status 0. */
bool pn_peer_ok(const pn_peer_result *r);

#endif
