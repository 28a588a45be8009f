/* cyc_cli.h - the options penumbra-export-cycles and penumbra-cycles share (--resolution, --spp,
 * --seed, --pattern, --branch, --plant-power-scale, --sphere-as-point): one parser for both. */
#ifndef PN_CYC_CLI_H
#define PN_CYC_CLI_H

#include "cyc_writer.h"
#include "penumbra/util/error.h"

/* Seeds up to this (Cycles' seed is an int; a batch adds up to 30). */
#define PN_CYC_SEED_MAX 2147483615u

enum { PN_CYC_OPT_RES = 256, PN_CYC_OPT_SPP, PN_CYC_OPT_SEED, PN_CYC_OPT_PATTERN, PN_CYC_OPT_BRANCH,
       PN_CYC_OPT_PLANT, PN_CYC_OPT_SPHERE_POINT, PN_CYC_OPT_FIRST_OWN };

/* The getopt_long entries of the shared options (followed by the command's own). */
#define PN_CYC_SHARED_LONG_OPTS                                                                                    \
    {"resolution", required_argument, 0, PN_CYC_OPT_RES}, {"spp", required_argument, 0, PN_CYC_OPT_SPP},          \
        {"seed", required_argument, 0, PN_CYC_OPT_SEED}, {"pattern", required_argument, 0, PN_CYC_OPT_PATTERN},   \
        {"branch", required_argument, 0, PN_CYC_OPT_BRANCH},                                                       \
        {"plant-power-scale", required_argument, 0, PN_CYC_OPT_PLANT},                                         \
        {"sphere-as-point", no_argument, 0, PN_CYC_OPT_SPHERE_POINT}

/* Handles option c (value v) into o: 0 done, -1 bad value (err set), 1 not a shared option. */
int pn_cyc_shared_option(int c, const char *v, pn_cyc_opts *o, pn_error *err);

#endif
