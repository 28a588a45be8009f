/* commands.h - the subcommands of the `penumbra` CLI. Each parses its own arguments (argv[0] is
 * the subcommand's name) and returns 0, or -1 with err set (err->status is the exit status). */
#ifndef PN_COMMANDS_H
#define PN_COMMANDS_H

#include "penumbra/util/error.h"

int pn_cmd_render(int argc, char **argv, pn_error *err);
#ifdef PN_TEST_DEFECTS
/* Test-hooks build only: `penumbra test-defects` prints the planted defects (defect.h) as JSON. */
int pn_cmd_test_defects(int argc, char **argv, pn_error *err);
#endif

/* The same, as one rank of a distributed run (dist.h; NULL: one process, as pn_cmd_render). */
struct pn_dist;
int pn_cmd_render_dist(int argc, char **argv, struct pn_dist *d, pn_error *err);

#endif
