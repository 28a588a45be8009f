/* pov_cli.h - small command-line pieces shared by penumbra-export-pov, penumbra-pov and
 * penumbra-pov-mask (the rest comes from src/include/penumbra/cli/cli.h). */
#ifndef PN_POV_CLI_H
#define PN_POV_CLI_H

#include "penumbra/util/error.h"

/* Prints "penumbra CMD: MESSAGE" on stderr and returns the exit status of err. */
int pn_pov_fail(const char *cmd, const pn_error *err);

#endif
