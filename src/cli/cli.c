/* cli.c - strict option values of every subcommand: whole-token numbers in range, resolutions,
 * memory sizes, and the check that no long option is abbreviated (see cli.h). */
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
