/* atomic_file.h - crash-safe output files: a temp file in the target directory, renamed over
 * the final name only when complete.
 *
 * Usage:
 *     pn_atomic a;
 *     if (pn_atomic_begin(&a, "out/img.exr", &err)) return -1;
 *     ... write through a.fp (stdio) or to a.tmp_path / fileno(a.fp) (libraries) ...
 *     if (failed) { pn_atomic_abort(&a); return -1; }
 *     return pn_atomic_commit(&a, &err);
 *
 * The temp file "<dir>/.<base>.XXXXXX" (mkstemp) lives in the same directory as the final file,
 * hence on the same filesystem, so rename(2) replaces the final file atomically: a reader sees
 * the old file or the complete new one, never a partial one. An existing final file is left
 * untouched by any failure. Every live temp path is kept in a process-wide registry so that a
 * SIGINT/SIGTERM handler (pn_atomic_install_signal_cleanup) can remove them.
 *
 * Errors: a directory that is missing or not writable gives "PATH: cannot write: <strerror>"
 * with PN_EXIT_BAD_INPUT (the path is what the user gave us); failures while writing, syncing
 * or renaming give PN_EXIT_RUNTIME. */
#ifndef PN_ATOMIC_FILE_H
#define PN_ATOMIC_FILE_H

#include <stdio.h>

#include "penumbra/util/error.h"

#define PN_PATH_MAX 4096
/* Temp files that may be live at once in one process (outputs being written concurrently). */
#define PN_ATOMIC_MAX_LIVE 32

typedef struct pn_atomic {
    char final_path[PN_PATH_MAX];
    char tmp_path[PN_PATH_MAX]; /* the temp file, for libraries that want a file name */
    FILE *fp;                   /* the temp file opened "wb", for stdio writers */
    int slot;                   /* registry slot, -1 when nothing is live */
} pn_atomic;

/* Creates the temp file next to final_path and registers it. On failure nothing is left
 * behind and a->slot == -1 (pn_atomic_abort is then a no-op). */
int pn_atomic_begin(pn_atomic *a, const char *final_path, pn_error *err);

/* Flushes, fsyncs and closes the temp file, gives it the permissions a new file would get
 * (0666 & ~umask, or the mode of the file it replaces), renames it over the final path and
 * fsyncs the directory. Fails if a write through fp failed earlier (ferror) or any step fails;
 * on failure the temp file is removed and the final file is untouched. */
int pn_atomic_commit(pn_atomic *a, pn_error *err);

/* Closes and removes the temp file. Safe to call at any point, also after commit or twice. */
void pn_atomic_abort(pn_atomic *a);

/* Installs SIGINT and SIGTERM handlers that remove every live temp file, print one line on
 * stderr and _exit(PN_EXIT_INTERRUPTED). Idempotent. */
void pn_atomic_install_signal_cleanup(void);

/* The line that handler prints instead (with its newline; "" for none), e.g. for a process that
 * knows better why it is being stopped. A static string: it is read in the handler. */
void pn_atomic_set_signal_line(const char *line);

/* The async-signal-safe part of that handler (unlink only), for code that installs its own
 * signal handler (e.g. to write a partial result first). */
void pn_atomic_unlink_all_live(void);

#endif
