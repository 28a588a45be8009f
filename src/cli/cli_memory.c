/* cli_memory.c - the --max-memory policy of the commands: the default limit (half of the
 * physical memory or of the cgroup limit) and the one-line refusal of a run that needs more. */
#define _GNU_SOURCE
#include "penumbra/cli/cli.h"

#include <stdio.h>
#include <string.h>
#include <unistd.h>

/* The memory this process may use: physical memory, or the cgroup v2 limit when smaller. */
static uint64_t usable_memory(void) {
    long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
    uint64_t phys = pages > 0 && page > 0 ? (uint64_t)pages * (uint64_t)page : (uint64_t)4 << 30;
    FILE *f = fopen("/sys/fs/cgroup/memory.max", "r");
    if (f) {
        unsigned long long lim;
        if (fscanf(f, "%llu", &lim) == 1 && lim > 0 && lim < phys) phys = lim; /* "max" = none */
        fclose(f);
    }
    return phys;
}

uint64_t pn_cli_default_max_memory(void) { return usable_memory() / 2; }

const char *pn_cli_format_bytes(uint64_t bytes, char buf[32]) {
    static const char *units[] = {"KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
    if (bytes < 1024) {
        snprintf(buf, 32, "%llu B", (unsigned long long)bytes);
        return buf;
    }
    double v = (double)bytes / 1024.0;
    int u = 0;
    while (v >= 1024.0 && u < 5) v /= 1024.0, ++u;
    snprintf(buf, 32, "%.1f %s", v, units[u]);
    return buf;
}

int pn_mem_check(const pn_mem_estimate *m, uint64_t limit, int given, pn_error *err) {
    if (limit == 0 || m->total <= limit) return 0;
    char parts[512] = "", a[32], b[32], c[32];
    for (int i = 0; i < m->n; ++i) {
        size_t k = strlen(parts);
        snprintf(parts + k, sizeof parts - k, "%s%s %s", i ? ", " : "", m->name[i], pn_cli_format_bytes(m->bytes[i], a));
    }
    if (given)
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "needs about %s (%s), more than --max-memory %s",
                            pn_cli_format_bytes(m->total, a), parts, pn_cli_format_bytes(limit, b));
    return pn_error_set(err, PN_EXIT_BAD_INPUT,
                        "needs about %s (%s), more than the default --max-memory %s (half of %s): give a larger "
                        "--max-memory to run it anyway",
                        pn_cli_format_bytes(m->total, a), parts, pn_cli_format_bytes(limit, b),
                        pn_cli_format_bytes(usable_memory(), c));
}
