/* main.c - `penumbra-reference` (run by `penumbra reference ...`): the analytic reference image
 * of a scene, or exact irradiance at probe points. Exit 0 ok, 2 bad input (unsupported inputs
 * included: the tool refuses rather than approximate), 1 runtime failure. */
#include <stdio.h>
#include <string.h>

#include "ref_cmd.h"

int main(int argc, char **argv) {
    pn_error err;
    pn_error_clear(&err);
    if (pn_ref_cmd_dist(argc, argv, NULL, &err)) {
        /* Messages from the reference modules may start with "reference: " themselves. */
        const char *msg = strncmp(err.msg, "reference: ", 11) == 0 ? err.msg + 11 : err.msg;
        fprintf(stderr, "penumbra reference: %s\n", msg);
        return err.status ? err.status : PN_EXIT_RUNTIME;
    }
    return 0;
}
