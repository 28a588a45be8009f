/* cyc_cli.c - the option parser penumbra-export-cycles and penumbra-cycles share (see cyc_cli.h). */
#include "cyc_cli.h"

#include <stdint.h>

#include "penumbra/cli/cli.h"

int pn_cyc_shared_option(int c, const char *v, pn_cyc_opts *o, pn_error *err) {
    uint64_t seed = 0;
    switch (c) {
    case PN_CYC_OPT_RES: return pn_cli_resolution("--resolution", v, &o->width, &o->height, err) ? -1 : 0;
    case PN_CYC_OPT_SPP: return pn_cli_int("--spp", v, 1, PN_MAX_SAMPLES, &o->spp, err) ? -1 : 0;
    case PN_CYC_OPT_SEED:
        if (pn_cli_u64("--seed", v, &seed, err)) return -1;
        if (seed > PN_CYC_SEED_MAX)
            return pn_error_set(err, PN_EXIT_BAD_INPUT, "--seed: at most %u (Cycles' seed is an int)", PN_CYC_SEED_MAX);
        o->seed = (unsigned long)seed;
        return 0;
    case PN_CYC_OPT_PATTERN:
        if (pn_cyc_pattern_parse(v, &o->pattern))
            return pn_error_set(err, PN_EXIT_BAD_INPUT, "--pattern: unknown value '%s' (expected pmj|sobol)", v);
        return 0;
    case PN_CYC_OPT_BRANCH:
        if (pn_cyc_branch_parse(v, &o->branch))
            return pn_error_set(err, PN_EXIT_BAD_INPUT, "--branch: unknown value '%s' (expected mis|nee|bsdf)", v);
        return 0;
    case PN_CYC_OPT_PLANT:
        return pn_cli_double("--plant-power-scale", v, 1e-6, 1e6, &o->plant_power_scale, err) ? -1 : 0;
    case PN_CYC_OPT_SPHERE_POINT: o->sphere_as_point = true; return 0;
    default: return 1;
    }
}
