/* mpi_main.c - `penumbra-mpi`, one rank of `mpirun -n N penumbra render|reference ...`: penumbra
 * execs it when it finds itself started by an MPI launcher. Checks that every rank runs the same
 * binary with the same command line, then runs the command on the shared loop (dist.h). */
#define _GNU_SOURCE
#include <fcntl.h>
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "penumbra/util/atomic_file.h"
#include "penumbra/cli/cli.h"
#include "cli/commands.h"
#include "dist_mpi.h"
#include "ref_cmd.h"

#ifndef PN_VERSION
#define PN_VERSION "unknown"
#endif
/* Test builds only (tests/cmake/mpi.cmake): a binary that says it is another version. */
#ifdef PN_MPI_TEST_VERSION_SUFFIX
#define PN_BUILD_VERSION PN_VERSION PN_MPI_TEST_VERSION_SUFFIX
#else
#define PN_BUILD_VERSION PN_VERSION
#endif

#define DEFAULT_TIMEOUT_S 60.0

static const char usage[] =
    "usage: mpirun [-n N] penumbra render|reference ARGS... [--mpi-timeout S] [--mpi-schedule X]\n"
    "  the command's own options (penumbra render --help, penumbra reference --help), plus\n"
    "  --mpi-timeout S   end the run when a rank gives no sign of life for S seconds\n"
    "                    (also bounds the check-ins while the scene loads; default 60)\n"
    "  --mpi-schedule X  dynamic (default: rank 0 hands out guided chunks) | static (rank r\n"
    "                    takes tiles / point blocks r, r+N, ...; no hand-out, no balancing)\n";

/* The executable's bytes, hashed: ranks must run the very same build. */
static uint64_t exe_digest(void) {
    int fd = open("/proc/self/exe", O_RDONLY);
    if (fd < 0) return 0;
    static char buf[1 << 16];
    uint64_t h = 1469598103934665603ull;
    ssize_t n;
    while ((n = read(fd, buf, sizeof buf)) > 0)
        for (ssize_t i = 0; i < n; ++i) h = (h ^ (unsigned char)buf[i]) * 1099511628211ull;
    close(fd);
    return h;
}

/* SIGINT/SIGTERM: under mpirun mostly its way of ending the job when another rank failed
 * (its own message names the rank). Rank 0 removes its temp files and says so in one line;
 * the others have no file and stay quiet. */
static void install_signal_line(int rank, const char *cmd) {
    static char line[256];
    if (rank == 0)
        snprintf(line, sizeof line, "penumbra %s: stopped by a signal (mpirun ends every rank when one fails or "
                 "the job is cancelled): no output written\n", cmd);
    pn_atomic_set_signal_line(line);
    pn_atomic_install_signal_cleanup(); /* the commands' own later call is then a no-op */
}

static bool mpi_up;

static void finalize_at_exit(void) {
    int fin = 0;
    if (mpi_up && (MPI_Finalized(&fin), !fin)) MPI_Finalize();
}

int main(int argc, char **argv) {
    if (argc < 2 || (strcmp(argv[1], "render") != 0 && strcmp(argv[1], "reference") != 0)) {
        fputs(usage, stderr);
        return PN_EXIT_BAD_INPUT;
    }
    const char *cmd = argv[1];
    /* --mpi-timeout is ours: taken out, so the command (and its recorded command line) sees
     * exactly what one process would. */
    double timeout = DEFAULT_TIMEOUT_S;
    bool static_split = false;
    char **args = calloc((size_t)argc + 1, sizeof *args);
    int nargs = 0;
    pn_error err;
    pn_error_clear(&err);
    if (!args) return PN_EXIT_RUNTIME;
    for (int i = 1; i < argc; ++i) {
        if (strcmp(argv[i], "--mpi-timeout") == 0 || strncmp(argv[i], "--mpi-timeout=", 14) == 0) {
            const char *v = argv[i][13] == '=' ? argv[i] + 14 : (i + 1 < argc ? argv[++i] : NULL);
            if (!v || pn_cli_double("--mpi-timeout", v, 0.1, 1e6, &timeout, &err)) {
                fprintf(stderr, "penumbra %s: %s\n", cmd, v ? err.msg : "option --mpi-timeout needs a value");
                return PN_EXIT_BAD_INPUT;
            }
            continue;
        }
        if (strcmp(argv[i], "--mpi-schedule") == 0) {
            const char *v = i + 1 < argc ? argv[++i] : "";
            if (strcmp(v, "static") != 0 && strcmp(v, "dynamic") != 0) {
                fprintf(stderr, "penumbra %s: --mpi-schedule: unknown value '%s' (expected dynamic|static)\n", cmd, v);
                return PN_EXIT_BAD_INPUT;
            }
            static_split = strcmp(v, "static") == 0;
            continue;
        }
        args[nargs++] = argv[i];
    }
    int provided = 0;
    if (MPI_Init_thread(NULL, NULL, MPI_THREAD_SERIALIZED, &provided) != MPI_SUCCESS) {
        fprintf(stderr, "penumbra %s: MPI_Init_thread failed\n", cmd);
        return PN_EXIT_RUNTIME;
    }
    mpi_up = true;
    atexit(finalize_at_exit); /* --help exits from the option parser */
    if (provided < MPI_THREAD_SERIALIZED) {
        fprintf(stderr, "penumbra %s: this MPI library gives no MPI_THREAD_SERIALIZED\n", cmd);
        MPI_Abort(MPI_COMM_WORLD, PN_EXIT_RUNTIME);
    }
    pn_dist d;
    if (pn_dist_mpi_init(&d, cmd, timeout, static_split)) {
        fprintf(stderr, "penumbra %s: out of memory\n", cmd);
        MPI_Abort(MPI_COMM_WORLD, PN_EXIT_RUNTIME);
    }
    install_signal_line(d.rank, cmd);
    /* Same build, same command line on every rank (MPMD launches can mix them). */
    char lib[MPI_MAX_LIBRARY_VERSION_STRING];
    int liblen = 0;
    MPI_Get_library_version(lib, &liblen);
    lib[strcspn(lib, ",\n")] = '\0';
    uint64_t cmdline = 1469598103934665603ull;
    for (int i = 0; i < nargs; ++i) cmdline = (cmdline ^ pn_dist_hash(args[i], strlen(args[i]) + 1)) * 1099511628211ull;
    char identity[256];
    snprintf(identity, sizeof identity, "penumbra %s, %.60s, binary %016llx, command line %016llx", PN_BUILD_VERSION,
             lib, (unsigned long long)exe_digest(), (unsigned long long)cmdline);
    int rc = pn_dist_check(&d, "the binary and command line", 0, identity, &err);
    if (!rc) rc = strcmp(cmd, "render") == 0 ? pn_cmd_render_dist(nargs, args, &d, &err)
                                             : pn_ref_cmd_dist(nargs, args, &d, &err);
    /* The run's outcome is decided: a signal from here on (mpirun stopping the job because a
     * rank exited non-zero) has nothing to add. */
    pn_atomic_set_signal_line("");
    if (rc && err.msg[0]) {
        const char *msg = strncmp(err.msg, "reference: ", 11) == 0 ? err.msg + 11 : err.msg;
        if (d.rank == 0) fprintf(stderr, "penumbra %s: %s\n", cmd, msg);
        else fprintf(stderr, "penumbra %s (rank %d): %s\n", cmd, d.rank, msg);
    }
    int status = rc ? (err.status ? err.status : PN_EXIT_RUNTIME) : 0;
    /* A failure of the whole run (the other ranks' err has no message) is rank 0's to report:
     * its status is mpirun's; the others end normally rather than race it to the exit. */
    if (rc && d.rank != 0 && !err.msg[0]) status = 0;
    pn_dist_mpi_free(&d);
    free(args);
    MPI_Finalize();
    return status;
}
