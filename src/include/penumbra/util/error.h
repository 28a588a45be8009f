/* error.h - one error value for the whole program.
 *
 * Every failure a user can cause is reported as one line naming the file, the JSON path (or
 * option) and the problem, e.g. "scenes/disk.json: lights[0].radius: must be > 0, got -1".
 * The status says how the process exits: PN_EXIT_BAD_INPUT for what the user gave us,
 * PN_EXIT_RUNTIME for what went wrong while working (I/O, memory). */
#ifndef PN_ERROR_H
#define PN_ERROR_H

enum {
    PN_EXIT_OK = 0,
    PN_EXIT_RUNTIME = 1,   /* runtime failure (and, for compare/validate, a failed gate) */
    PN_EXIT_BAD_INPUT = 2, /* malformed or invalid input, bad option */
    PN_EXIT_INTERRUPTED = 130
};

typedef struct pn_error {
    int status;     /* 0 when no error */
    char msg[1024]; /* one line, no trailing newline */
} pn_error;

#if defined(__GNUC__)
#define PN_PRINTF(a, b) __attribute__((format(printf, a, b)))
#else
#define PN_PRINTF(a, b)
#endif

/* Sets the error (first error wins: later calls do not overwrite). Returns -1 for
 * "return pn_error_set(...)" convenience. */
int pn_error_set(pn_error *err, int status, const char *fmt, ...) PN_PRINTF(3, 4);
void pn_error_clear(pn_error *err);

#endif
