/* main.c - `penumbra SUBCOMMAND ...`. Subcommands that need C++ libraries (reference: CGAL;
 * compare: OpenImageIO) are separate executables next to this one, run by exec, so this binary
 * starts fast and links neither. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "penumbra/cli/cli.h"
#include "cli/commands.h"

static const char usage[] =
    "usage: penumbra <command> [options]   (penumbra <command> --help for each)\n"
    "commands:\n"
    "  render      Monte Carlo direct lighting: images (EXR + PNG + JSON) or probes (CSV)\n"
    "  reference   exact irradiance (CGAL-exact visibility, closed forms)\n"
    "  compare     compare two images with calibrated statistical gates (OpenImageIO)\n"
    "  export-pov  write a scene as POV-Ray SDL (native area_light or a grid of spotlights)\n"
    "  pov         render a scene with POV-Ray, as an EXR of our layout\n"
    "  export-cycles  write a scene as a Blender Python script for Cycles\n"
    "  cycles      render a scene with Blender Cycles, as an EXR of our layout\n"
    "  validate    render, reference and compare: the validation report\n";

typedef struct sibling { const char *name, *exe; } sibling;
static const sibling siblings[] = {
    {"reference", "penumbra-reference"},
    {"compare", "penumbra-compare"},
    {"export-pov", "penumbra-export-pov"},
    {"pov", "penumbra-pov"},
    {"export-cycles", "penumbra-export-cycles"},
    {"cycles", "penumbra-cycles"},
    {"validate", "penumbra-validate"},
};

/* The ranks of the MPI job this process was started in by a launcher (mpirun sets
 * OMPI_COMM_WORLD_SIZE, Hydra and Slurm PMI_SIZE), or 0. render and reference then run as one
 * rank each in penumbra-mpi (src/mpi/), so this binary itself never links or starts MPI. */
static int launcher_ranks(void) {
    const char *v = getenv("OMPI_COMM_WORLD_SIZE");
    if (!v) v = getenv("PMI_SIZE");
    return v ? atoi(v) : 0;
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fputs("penumbra: missing command (see penumbra --help)\n", stderr);
        return PN_EXIT_BAD_INPUT;
    }
    if (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0) {
        fputs(usage, stdout);
        return 0;
    }
    pn_error err = {0};
    const char *cmd = argv[1];
    int rc = -1;
    int ranks = (strcmp(cmd, "render") == 0 || strcmp(cmd, "reference") == 0) ? launcher_ranks() : 0;
    if (ranks > 0) {
        pn_cli_exec_sibling("penumbra-mpi", argc, argv, &err); /* returns only when it cannot */
        if (ranks > 1) {
            fprintf(stderr, "penumbra %s: started as %d MPI ranks, but this build has no MPI support (%s); "
                            "every rank would do the whole run\n", cmd, ranks, err.msg);
            return PN_EXIT_BAD_INPUT;
        }
        pn_error_clear(&err); /* one rank: the usual single process */
    }
    if (strcmp(cmd, "render") == 0) {
        rc = pn_cmd_render(argc - 1, argv + 1, &err);
#ifdef PN_TEST_DEFECTS
    } else if (strcmp(cmd, "test-defects") == 0) {
        rc = pn_cmd_test_defects(argc - 1, argv + 1, &err);
#endif
    } else {
        size_t n = sizeof siblings / sizeof siblings[0];
        size_t i = 0;
        while (i < n && strcmp(cmd, siblings[i].name) != 0) ++i;
        if (i == n) {
            fprintf(stderr, "penumbra: unknown command '%s' (see penumbra --help)\n", cmd);
            return PN_EXIT_BAD_INPUT;
        }
        pn_cli_exec_sibling(siblings[i].exe, argc - 1, argv + 1, &err);
    }
    if (rc == 0) return 0;
    fprintf(stderr, "penumbra %s: %s\n", cmd, err.msg);
    return err.status ? err.status : PN_EXIT_RUNTIME;
}
