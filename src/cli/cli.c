/* cli.c - strict option values, memory-limit checks and sibling executables of the subcommands (see
 * cli.h). */
#define _GNU_SOURCE
#include "penumbra/cli/cli.h"

#include <ctype.h>

#include <errno.h>
#include <getopt.h>
#include <limits.h>
#include <math.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "penumbra/scene/scene.h"

int pn_cli_check_long_options(const char *cmd, int argc, char **argv, const struct option *opts, pn_error *err) {
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        if (strcmp(a, "--") == 0) break;
        if (a[0] != '-' || a[1] == '\0') continue;
        if (a[1] != '-') {
            /* A short option; the only ones we have take a value in the next argument. */
            if (a[2] == '\0') ++i;
            continue;
        }
        const char *name = a + 2, *eq = strchr(name, '=');
        size_t len = eq ? (size_t)(eq - name) : strlen(name);
        const struct option *o = opts;
        while (o->name && !(strlen(o->name) == len && strncmp(o->name, name, len) == 0)) ++o;
        if (!o->name)
            return pn_error_set(err, PN_EXIT_BAD_INPUT, "unknown option '%.*s' (see penumbra %s --help)",
                                (int)(len + 2), a, cmd);
        if (o->has_arg == required_argument && !eq) ++i;
    }
    return 0;
}

int pn_cli_int(const char *opt, const char *text, long lo, long hi, int *out, pn_error *err) {
    char *end;
    errno = 0;
    long v = strtol(text, &end, 10);
    if (end == text || *end != '\0' || errno == ERANGE)
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: expected an integer, got '%s'", opt, text);
    if (v < lo || v > hi)
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: must be in [%ld, %ld], got %ld", opt, lo, hi, v);
    *out = (int)v;
    return 0;
}

int pn_cli_u64(const char *opt, const char *text, uint64_t *out, pn_error *err) {
    char *end;
    errno = 0;
    if (text[0] == '-')
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: must be a non-negative integer, got '%s'", opt, text);
    unsigned long long v = strtoull(text, &end, 10);
    if (end == text || *end != '\0' || errno == ERANGE)
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: expected a non-negative integer, got '%s'", opt, text);
    *out = (uint64_t)v;
    return 0;
}

int pn_cli_double(const char *opt, const char *text, double lo, double hi, double *out, pn_error *err) {
    char *end;
    errno = 0;
    double v = strtod(text, &end);
    if (end == text || *end != '\0' || errno == ERANGE || !isfinite(v))
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: expected a finite number, got '%s'", opt, text);
    if (v < lo || v > hi)
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: must be in [%g, %g], got %g", opt, lo, hi, v);
    *out = v;
    return 0;
}

int pn_cli_resolution(const char *opt, const char *text, int *w, int *h, pn_error *err) {
    const char *x = strchr(text, 'x');
    char wbuf[32], name[64];
    size_t len = x ? (size_t)(x - text) : 0;
    if (!x || len == 0 || len >= sizeof wbuf)
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: expected WxH, got '%s'", opt, text);
    memcpy(wbuf, text, len);
    wbuf[len] = '\0';
    snprintf(name, sizeof name, "%s width", opt);
    if (pn_cli_int(name, wbuf, 1, PN_MAX_FILM_DIM, w, err)) return -1;
    snprintf(name, sizeof name, "%s height", opt);
    if (pn_cli_int(name, x + 1, 1, PN_MAX_FILM_DIM, h, err)) return -1;
    if ((uint64_t)*w * (uint64_t)*h > PN_MAX_FILM_PIXELS)
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: %dx%d exceeds %u pixels", opt, *w, *h, PN_MAX_FILM_PIXELS);
    return 0;
}

int pn_cli_size(const char *opt, const char *text, uint64_t *bytes, pn_error *err) {
    if (strcmp(text, "none") == 0) {
        *bytes = 0;
        return 0;
    }
    char *end;
    errno = 0;
    double v = isdigit((unsigned char)text[0]) ? strtod(text, &end) : (end = (char *)text, -1.0);
    double unit = 1.0;
    if (end != text && *end) {
        switch (toupper((unsigned char)*end)) {
        case 'K': unit = 0x1p10; break;
        case 'M': unit = 0x1p20; break;
        case 'G': unit = 0x1p30; break;
        case 'T': unit = 0x1p40; break;
        default: unit = 0.0;
        }
        if (unit > 0.0) {
            ++end;
            if (*end == 'i') ++end;
            if (*end == 'B' || *end == 'b') ++end;
        }
    }
    if (end == text || *end != '\0' || unit == 0.0 || errno == ERANGE || !isfinite(v) || v < 0)
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: expected a size like 512M or 8G (or none), got '%s'", opt,
                            text);
    double b = v * unit;
    if (b < 0x1p20 || b > 0x1p60)
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: must be between 1M and 1024P, got '%s'", opt, text);
    *bytes = (uint64_t)b;
    return 0;
}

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

char *pn_cli_replace_ext(const char *path, const char *new_ext) {
    const char *slash = strrchr(path, '/');
    const char *base = slash ? slash + 1 : path;
    const char *dot = strrchr(base, '.');
    size_t stem = dot && dot != base ? (size_t)(dot - path) : strlen(path);
    char *out = malloc(stem + strlen(new_ext) + 1);
    if (!out) return NULL;
    memcpy(out, path, stem);
    strcpy(out + stem, new_ext);
    return out;
}

int pn_cli_exec_sibling(const char *name, int argc, char **argv, pn_error *err) {
    char self[PATH_MAX];
    ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
    if (n <= 0) return pn_error_set(err, PN_EXIT_RUNTIME, "cannot find my own executable: %s", strerror(errno));
    self[n] = '\0';
    char *slash = strrchr(self, '/');
    if (!slash) return pn_error_set(err, PN_EXIT_RUNTIME, "cannot find my own directory");
    slash[1] = '\0';
    char path[PATH_MAX + 64];
    snprintf(path, sizeof path, "%s%s", self, name);
    if (access(path, X_OK) != 0)
        return pn_error_set(err, PN_EXIT_RUNTIME, "%s: not built (expected next to penumbra at %s)", name, path);
    char **args = calloc((size_t)argc + 1, sizeof *args);
    if (!args) return pn_error_set(err, PN_EXIT_RUNTIME, "out of memory");
    args[0] = path;
    for (int i = 1; i < argc; ++i) args[i] = argv[i];
    execv(path, args);
    free(args);
    return pn_error_set(err, PN_EXIT_RUNTIME, "%s: cannot run: %s", path, strerror(errno));
}

int pn_cli_default_threads(void) {
    cpu_set_t set;
    if (sched_getaffinity(0, sizeof set, &set) == 0) {
        int n = CPU_COUNT(&set);
        if (n > 0) return n;
    }
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n > 0 ? (int)n : 1;
}
