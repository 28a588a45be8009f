/* cli.h - helpers shared by the subcommands: strict option values, sibling executables.
 *
 * Every option value is checked in full (no trailing garbage, in range); a bad one is a one-line
 * error naming the option and exits PN_EXIT_BAD_INPUT, so a typo never silently changes a run. */
#ifndef PN_CLI_H
#define PN_CLI_H

#include <stdbool.h>
#include <stdint.h>

#include "penumbra/util/error.h"
#include "penumbra/util/memory.h"

struct option;
/* getopt_long accepts unambiguous abbreviations (--sp for --spp): a typo of one option could
 * then silently set another. This refuses any long option that is not spelled out in full
 * ("unknown option '--sp' (see penumbra CMD --help)"). Call before getopt_long. */
int pn_cli_check_long_options(const char *cmd, int argc, char **argv, const struct option *opts, pn_error *err);

int pn_cli_int(const char *opt, const char *text, long lo, long hi, int *out, pn_error *err);
int pn_cli_u64(const char *opt, const char *text, uint64_t *out, pn_error *err);
int pn_cli_double(const char *opt, const char *text, double lo, double hi, double *out, pn_error *err);

/* "WxH" (e.g. "640x480"), each side in [1, PN_MAX_FILM_DIM] and W*H <= PN_MAX_FILM_PIXELS (the
 * film limits of scene.h). opt names the option in messages ("--resolution"). The one parser of
 * a resolution for every tool (render, reference, export-pov, pov, pov-mask). */
int pn_cli_resolution(const char *opt, const char *text, int *w, int *h, pn_error *err);

/* A memory size: a number (fractions allowed) with an optional binary suffix K, M, G or T
 * (KiB, MiB, GiB, TiB; case-insensitive, an optional trailing "B" or "iB"), e.g. "512M",
 * "8G", "1.5G", "1073741824"; must be >= 1 MiB. "none" means no limit (*bytes = 0). */
int pn_cli_size(const char *opt, const char *text, uint64_t *bytes, pn_error *err);

/* The default --max-memory: half of the memory this process may use, i.e. of the smaller of
 * the physical memory and the cgroup limit (/sys/fs/cgroup/memory.max, v2, when set). Half,
 * because the validator runs several renders and references side by side (validate --jobs)
 * and a run that wants more than half the machine is nearly always a typo in a resolution or a
 * sample count; refusing it up front beats being killed by the OOM killer an hour in. */
uint64_t pn_cli_default_max_memory(void);

/* "1.5 GiB", "640.0 MiB", "12.0 KiB", "512 B" into buf. */
const char *pn_cli_format_bytes(uint64_t bytes, char buf[32]);

/* Refuses (PN_EXIT_BAD_INPUT, one line) when m->total exceeds limit (0: no limit):
 * "needs about 1.6 GiB (image planes 1.5 GiB, ...), more than --max-memory 512.0 MiB
 * (the default: half of 24.0 GiB) ...". given: the limit came from --max-memory. */
int pn_mem_check(const pn_mem_estimate *m, uint64_t limit, int given, pn_error *err);

/* "dir/name.exr" -> "dir/name" + new_ext (the extension, if any, of the last component replaced). */
char *pn_cli_replace_ext(const char *path, const char *new_ext);

/* Runs `<directory of this executable>/<name>` with argv (argv[0] replaced by the full path);
 * returns only on failure, with err set. */
int pn_cli_exec_sibling(const char *name, int argc, char **argv, pn_error *err);

/* Number of threads to use when the user gives none: the CPUs this process may run on. */
int pn_cli_default_threads(void);

#endif
