/* pov_cli.c - the command-line pieces shared by the POV-Ray tools (see pov_cli.h). */
#include "pov_cli.h"

#include <stdio.h>
#include <string.h>


int pn_pov_fail(const char *cmd, const pn_error *err) {
    const char *msg = err->msg[0] ? err->msg : "failed";
    size_t n = strlen(cmd);
    if (strncmp(msg, cmd, n) == 0 && msg[n] == ':' && msg[n + 1] == ' ') msg += n + 2; /* no "cmd: cmd: " */
    fprintf(stderr, "penumbra %s: %s\n", cmd, msg);
    return err->status ? err->status : PN_EXIT_RUNTIME;
}
