/* scene_json.c - strict, path-tracking readers of jansson values (see scene_json.h). */
#include "scene/scene_json.h"

#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void pn_jctx_init(pn_jctx *c, const char *file, pn_error *err) {
    c->file = file;
    c->err = err;
    c->path[0] = '\0';
    c->len = 0;
}

/* Appends to the path; a path too long for the buffer is cut (messages stay one bounded line). */
static size_t jpush(pn_jctx *c, const char *fmt, const char *s, size_t i) {
    size_t mark = c->len;
    size_t room = sizeof c->path - c->len;
    int n = s ? snprintf(c->path + c->len, room, fmt, s) : snprintf(c->path + c->len, room, fmt, i);
    if (n < 0) n = 0;
    c->len = (size_t)n < room ? c->len + (size_t)n : sizeof c->path - 1;
    return mark;
}

size_t pn_jpush_key(pn_jctx *c, const char *key) {
    return jpush(c, c->len ? ".%s" : "%s", key, 0);
}

size_t pn_jpush_index(pn_jctx *c, size_t index) { return jpush(c, "[%zu]", NULL, index); }

void pn_jpop(pn_jctx *c, size_t mark) {
    c->len = mark;
    c->path[mark] = '\0';
}

void pn_jformat_double(double x, char *buf, size_t size) {
    /* 15 digits reads nicely ("0.1", "-1"); fall back to 17 only when needed to round-trip. */
    for (int prec = 15; prec <= 17; ++prec) {
        snprintf(buf, size, "%.*g", prec, x);
        if (strtod(buf, NULL) == x) return;
    }
}

void pn_jformat(const json_t *v, char *buf, size_t size) {
    if (size == 0) return;
    if (!v) {
        snprintf(buf, size, "nothing");
    } else if (json_is_integer(v)) {
        snprintf(buf, size, "%lld", (long long)json_integer_value(v));
    } else if (json_is_real(v)) {
        /* Keep a real looking like one: "must be an integer, got 1.0", not "got 1". */
        pn_jformat_double(json_real_value(v), buf, size);
        if (!strpbrk(buf, ".eEn") && strlen(buf) + 2 < size) strcat(buf, ".0");
    } else {
        char *s = json_dumps(v, JSON_COMPACT | JSON_ENCODE_ANY | JSON_REAL_PRECISION(15));
        if (!s) {
            snprintf(buf, size, "(unprintable)");
            return;
        }
        /* A whole mesh in an error line helps nobody: keep the head of it. */
        const size_t keep = 60;
        if (strlen(s) > keep && size > keep + 4)
            snprintf(buf, size, "%.*s...", (int)keep, s);
        else
            snprintf(buf, size, "%s", s);
        free(s);
    }
}

static int jvfail(pn_jctx *c, const char *path, const json_t *got, const char *fmt, va_list ap) {
    char problem[512], value[128];
    vsnprintf(problem, sizeof problem, fmt, ap);
    if (got) pn_jformat(got, value, sizeof value);
    return pn_error_set(c->err, PN_EXIT_BAD_INPUT, "%s: %s: %s%s%s", c->file,
                        path[0] ? path : "top level", problem, got ? ", got " : "",
                        got ? value : "");
}

int pn_jfail(pn_jctx *c, const json_t *got, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    jvfail(c, c->path, got, fmt, ap);
    va_end(ap);
    return -1;
}

int pn_jfail_at(pn_jctx *c, const char *key, const json_t *got, const char *fmt, ...) {
    size_t mark = pn_jpush_key(c, key);
    va_list ap;
    va_start(ap, fmt);
    jvfail(c, c->path, got, fmt, ap);
    va_end(ap);
    pn_jpop(c, mark);
    return -1;
}

int pn_jfail_runtime(pn_jctx *c, const char *what) {
    return pn_error_set(c->err, PN_EXIT_RUNTIME, "%s: %s: %s", c->file,
                        c->path[0] ? c->path : "top level", what);
}

int pn_jobject(pn_jctx *c, const json_t *obj) {
    if (!json_is_object(obj)) return pn_jfail(c, obj, "must be an object");
    return 0;
}

int pn_jkeys(pn_jctx *c, const json_t *obj, const char *const *allowed) {
    if (pn_jobject(c, obj)) return -1;
    const char *key;
    json_t *value;
    json_object_foreach((json_t *)obj, key, value) {
        bool ok = false;
        for (const char *const *a = allowed; *a && !ok; ++a) ok = strcmp(*a, key) == 0;
        if (ok) continue;
        /* Name the allowed keys: the usual cause is a typo, and this shows the right spelling. */
        char list[400];
        size_t n = 0;
        list[0] = '\0';
        for (const char *const *a = allowed; *a && n < sizeof list; ++a) {
            int w = snprintf(list + n, sizeof list - n, "%s%s", n ? ", " : "", *a);
            if (w < 0) break;
            n += (size_t)w;
        }
        return pn_jfail_at(c, key, NULL, "unknown key (allowed: %s)", list);
    }
    return 0;
}

json_t *pn_jget(pn_jctx *c, const json_t *obj, const char *key, bool required) {
    json_t *v = json_object_get(obj, key);
    if (!v && required) pn_jfail_at(c, key, NULL, "missing required key");
    return v;
}

int pn_jnumber_value(pn_jctx *c, const json_t *v, double *out) {
    if (!json_is_number(v)) return pn_jfail(c, v, "must be a number");
    double x = json_number_value(v);
    /* jansson cannot produce NaN or Inf from text, but a value built in memory could hold one. */
    if (!isfinite(x) || fabs(x) > PN_JSON_MAX_ABS)
        return pn_jfail(c, v, "must be a finite number of magnitude <= 1e12");
    *out = x;
    return 0;
}

int pn_jvec3_value(pn_jctx *c, const json_t *v, pn_vec3 *out) {
    if (!json_is_array(v) || json_array_size(v) != 3)
        return pn_jfail(c, v, "must be an array of 3 numbers");
    double x[3];
    for (size_t i = 0; i < 3; ++i) {
        size_t mark = pn_jpush_index(c, i);
        int rc = pn_jnumber_value(c, json_array_get(v, i), &x[i]);
        pn_jpop(c, mark);
        if (rc) return -1;
    }
    *out = pn_v3(x[0], x[1], x[2]);
    return 0;
}

/* The keyed readers share one shape: look up, descend, read, come back. */
#define PN_KEYED(c, obj, key, required, call)          \
    do {                                               \
        json_t *v_ = pn_jget(c, obj, key, required);   \
        if (!v_) return (c)->err->status ? -1 : 0;     \
        size_t mark_ = pn_jpush_key(c, key);           \
        int rc_ = (call);                              \
        pn_jpop(c, mark_);                             \
        return rc_;                                    \
    } while (0)

int pn_jnumber(pn_jctx *c, const json_t *obj, const char *key, bool required, double *out) {
    PN_KEYED(c, obj, key, required, pn_jnumber_value(c, v_, out));
}

int pn_jvec3(pn_jctx *c, const json_t *obj, const char *key, bool required, pn_vec3 *out) {
    PN_KEYED(c, obj, key, required, pn_jvec3_value(c, v_, out));
}

int pn_jint_value(pn_jctx *c, const json_t *v, long long min, long long max, long long *out) {
    if (!json_is_integer(v)) return pn_jfail(c, v, "must be an integer");
    long long x = (long long)json_integer_value(v);
    if (x < min || x > max) {
        if (max == LLONG_MAX) return pn_jfail(c, v, "must be >= %lld", min);
        return pn_jfail(c, v, "must be in [%lld, %lld]", min, max);
    }
    *out = x;
    return 0;
}

int pn_jint(pn_jctx *c, const json_t *obj, const char *key, bool required, long long min,
            long long max, long long *out) {
    PN_KEYED(c, obj, key, required, pn_jint_value(c, v_, min, max, out));
}

static int jbool_value(pn_jctx *c, const json_t *v, bool *out) {
    if (!json_is_boolean(v)) return pn_jfail(c, v, "must be true or false");
    *out = json_is_true(v);
    return 0;
}

int pn_jbool(pn_jctx *c, const json_t *obj, const char *key, bool required, bool *out) {
    PN_KEYED(c, obj, key, required, jbool_value(c, v_, out));
}

static int jstring_value(pn_jctx *c, const json_t *v, const char **out) {
    if (!json_is_string(v)) return pn_jfail(c, v, "must be a string");
    *out = json_string_value(v);
    return 0;
}

int pn_jstring(pn_jctx *c, const json_t *obj, const char *key, bool required, const char **out) {
    PN_KEYED(c, obj, key, required, jstring_value(c, v_, out));
}

static int jenum_value(pn_jctx *c, const json_t *v, const char *const *names, int count, int *out) {
    const char *s = NULL;
    if (jstring_value(c, v, &s)) return -1;
    for (int i = 0; i < count; ++i) {
        if (strcmp(s, names[i]) == 0) {
            *out = i;
            return 0;
        }
    }
    char list[256];
    size_t n = 0;
    list[0] = '\0';
    for (int i = 0; i < count && n < sizeof list; ++i) {
        int w = snprintf(list + n, sizeof list - n, "%s%s", i ? "|" : "", names[i]);
        if (w < 0) break;
        n += (size_t)w;
    }
    return pn_jfail(c, v, "must be one of %s", list);
}

int pn_jenum(pn_jctx *c, const json_t *obj, const char *key, bool required,
             const char *const *names, int count, int *out) {
    PN_KEYED(c, obj, key, required, jenum_value(c, v_, names, count, out));
}

int pn_safe_normalize(pn_vec3 v, pn_vec3 *out) {
    double m = fmax(fabs(v.x), fmax(fabs(v.y), fabs(v.z)));
    if (!(m > 0)) return -1;
    /* Divide (not multiply by 1/m): 1/m overflows for subnormal m. */
    *out = pn_normalize(pn_v3(v.x / m, v.y / m, v.z / m));
    return 0;
}

bool pn_degenerate_span(pn_vec3 a, pn_vec3 b, double longest2) {
    double twice_area = pn_length(pn_cross(a, b));
    return !(twice_area > PN_DEGENERATE_REL * longest2) || !(twice_area >= PN_MIN_AREA);
}
