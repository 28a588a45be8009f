/* probes.h - the probe file: points at which irradiance is wanted (docs/scene-format.md "Probes").
 *
 * One probe per line: `x y z nx ny nz`, separated by spaces, tabs or single commas; `#` starts a
 * comment that runs to the end of the line; blank lines are ignored. The normal must be non-zero
 * and is normalised on reading. Every value must be finite with magnitude <= 1e12. Errors name
 * the line: "probes.txt:7: expected 6 numbers (x y z nx ny nz), got 5". */
#ifndef PN_PROBES_H
#define PN_PROBES_H

#include <stddef.h>

#include "penumbra/util/error.h"
#include "penumbra/util/vec.h"

#define PN_MAX_PROBES 10000000 /* keeps a runaway file from exhausting memory */

typedef struct pn_probe {
    pn_vec3 p; /* the point */
    pn_vec3 n; /* unit receiver normal */
} pn_probe;

/* Reads a probe file. On success *out is a malloc'ed array of *count probes (at least one) that
 * the caller frees with free(). On failure returns -1, sets err (status PN_EXIT_BAD_INPUT, also
 * for a missing file) and leaves *out NULL and *count 0. */
int pn_probes_load(const char *path, pn_probe **out, size_t *count, pn_error *err);

/* The same from `len` bytes in memory (they need not be NUL-terminated; a NUL byte inside is an
 * error); `name` stands for the file name in messages. */
int pn_probes_parse(const char *data, size_t len, const char *name, pn_probe **out, size_t *count,
                    pn_error *err);

#endif
