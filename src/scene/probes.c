/* probes.c - the probe file reader (see probes.h). */
#define _POSIX_C_SOURCE 200809L
#include "penumbra/scene/probes.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#define PN_PROBE_MAX_ABS 1e12 /* the scene loader's bound on coordinates */

static int is_space(char ch) {
    return ch == ' ' || ch == '\t' || ch == '\r' || ch == '\v' || ch == '\f';
}

/* One numeric field [b, e). strtod needs a terminated string, so copy it: a field longer than
 * any sensible number is not one. */
static int parse_field(const char *b, const char *e, const char *name, size_t line, double *out,
                       pn_error *err) {
    char buf[64];
    size_t n = (size_t)(e - b);
    int shown = n > 40 ? 40 : (int)n;
    if (n >= sizeof buf)
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s:%zu: not a number: \"%.*s...\"", name, line,
                            shown, b);
    memcpy(buf, b, n);
    buf[n] = '\0';
    char *end;
    double x = strtod(buf, &end);
    if (end == buf || *end != '\0')
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s:%zu: not a number: \"%s\"", name, line, buf);
    if (!isfinite(x) || fabs(x) > PN_PROBE_MAX_ABS)
        return pn_error_set(err, PN_EXIT_BAD_INPUT,
                            "%s:%zu: must be a finite number of magnitude <= 1e12, got %s", name,
                            line, buf);
    *out = x;
    return 0;
}

/* Parses one line [p, end) without its newline. Returns 1 when it holds a probe, 0 when it is
 * blank or a comment, -1 on error. */
static int parse_line(const char *p, const char *end, const char *name, size_t line,
                      pn_probe *probe, pn_error *err) {
    const char *hash = memchr(p, '#', (size_t)(end - p));
    if (hash) end = hash;
    double v[6];
    int nfields = 0;
    int after_comma = 0;
    for (;;) {
        while (p < end && is_space(*p)) ++p;
        if (p == end) break;
        if (*p == ',') {
            /* A comma separates two fields: leading, doubled or trailing ones mean a lost value. */
            if (nfields == 0 || after_comma)
                return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s:%zu: empty field (misplaced ',')",
                                    name, line);
            after_comma = 1;
            ++p;
            continue;
        }
        const char *b = p;
        while (p < end && !is_space(*p) && *p != ',') ++p;
        double x = 0;
        if (parse_field(b, p, name, line, &x, err)) return -1;
        if (nfields < 6) v[nfields] = x;
        ++nfields;
        after_comma = 0;
    }
    if (after_comma)
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s:%zu: empty field (misplaced ',')", name,
                            line);
    if (nfields == 0) return 0;
    if (nfields != 6)
        return pn_error_set(err, PN_EXIT_BAD_INPUT,
                            "%s:%zu: expected 6 numbers (x y z nx ny nz), got %d", name, line,
                            nfields);
    pn_vec3 n = pn_v3(v[3], v[4], v[5]);
    double m = fmax(fabs(n.x), fmax(fabs(n.y), fabs(n.z)));
    if (!(m > 0))
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s:%zu: normal (nx ny nz) must be non-zero",
                            name, line);
    /* Divide by the largest component first: tiny normals then normalise without underflow. */
    probe->p = pn_v3(v[0], v[1], v[2]);
    probe->n = pn_normalize(pn_v3(n.x / m, n.y / m, n.z / m));
    return 1;
}

int pn_probes_parse(const char *data, size_t len, const char *name, pn_probe **out, size_t *count,
                    pn_error *err) {
    *out = NULL;
    *count = 0;
    pn_probe *probes = NULL;
    size_t n = 0, cap = 0, line = 0;
    const char *p = data, *end = data + len;
    while (p < end) {
        ++line;
        const char *nl = memchr(p, '\n', (size_t)(end - p));
        const char *eol = nl ? nl : end;
        if (memchr(p, '\0', (size_t)(eol - p))) {
            pn_error_set(err, PN_EXIT_BAD_INPUT, "%s:%zu: contains a NUL byte (not a text file?)",
                         name, line);
            goto fail;
        }
        pn_probe probe;
        int rc = parse_line(p, eol, name, line, &probe, err);
        if (rc < 0) goto fail;
        if (rc > 0) {
            if (n == PN_MAX_PROBES) {
                pn_error_set(err, PN_EXIT_BAD_INPUT, "%s:%zu: more than %d probes", name, line,
                             PN_MAX_PROBES);
                goto fail;
            }
            if (n == cap) {
                size_t ncap = cap ? 2 * cap : 64;
                pn_probe *grown = realloc(probes, ncap * sizeof *grown);
                if (!grown) {
                    pn_error_set(err, PN_EXIT_RUNTIME, "%s: out of memory", name);
                    goto fail;
                }
                probes = grown;
                cap = ncap;
            }
            probes[n++] = probe;
        }
        p = nl ? nl + 1 : end;
    }
    if (n == 0) {
        pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: no probes (every line is blank or a comment)",
                     name);
        goto fail;
    }
    *out = probes;
    *count = n;
    return 0;
fail:
    free(probes);
    return -1;
}

int pn_probes_load(const char *path, pn_probe **out, size_t *count, pn_error *err) {
    *out = NULL;
    *count = 0;
    FILE *f = fopen(path, "rb");
    if (!f) return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: cannot open: %s", path, strerror(errno));
    struct stat st;
    if (fstat(fileno(f), &st) == 0 && S_ISDIR(st.st_mode)) {
        fclose(f);
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: cannot open: %s", path, strerror(EISDIR));
    }
    /* Read it whole: probe files are small next to the images they replace. */
    char *buf = NULL;
    size_t len = 0, cap = 0;
    for (;;) {
        if (len == cap) {
            size_t ncap = cap ? 2 * cap : 65536;
            char *grown = realloc(buf, ncap);
            if (!grown) {
                free(buf);
                fclose(f);
                return pn_error_set(err, PN_EXIT_RUNTIME, "%s: out of memory", path);
            }
            buf = grown;
            cap = ncap;
        }
        size_t got = fread(buf + len, 1, cap - len, f);
        len += got;
        if (got == 0) break;
    }
    int failed = ferror(f);
    int saved = errno;
    fclose(f);
    if (failed) {
        free(buf);
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: cannot read: %s", path, strerror(saved));
    }
    int rc = pn_probes_parse(buf, len, path, out, count, err);
    free(buf);
    return rc;
}
