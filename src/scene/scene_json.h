/* scene_json.h - strict, path-tracking readers of jansson values (private to the scene loader).
 *
 * Every reader knows where it is in the document (a JSON path such as "shapes[2].radius") so that
 * each failure becomes one line "FILE: PATH: problem, got VALUE". Readers return 0 on success and
 * -1 after setting the error; the first error wins (pn_error_set never overwrites). */
#ifndef PN_SCENE_JSON_H
#define PN_SCENE_JSON_H

#include <jansson.h>
#include <stdbool.h>
#include <stddef.h>

#include "penumbra/util/error.h"
#include "penumbra/util/vec.h"

/* Largest magnitude accepted for any number: far beyond any sensible scene, far below the range
 * where squares and cross products of coordinates could overflow. */
#define PN_JSON_MAX_ABS 1e12

typedef struct pn_jctx {
    const char *file; /* name used in messages */
    pn_error *err;
    char path[512];   /* current JSON path, "" at the top level */
    size_t len;
} pn_jctx;

void pn_jctx_init(pn_jctx *c, const char *file, pn_error *err);

/* Path bookkeeping: push returns the previous length, to be handed back to pop. */
size_t pn_jpush_key(pn_jctx *c, const char *key);
size_t pn_jpush_index(pn_jctx *c, size_t index);
void pn_jpop(pn_jctx *c, size_t mark);

/* "FILE: PATH: <problem>[, got VALUE]" with status PN_EXIT_BAD_INPUT; got may be NULL. */
int pn_jfail(pn_jctx *c, const json_t *got, const char *fmt, ...) PN_PRINTF(3, 4);
/* Same at PATH.key without touching the current path. */
int pn_jfail_at(pn_jctx *c, const char *key, const json_t *got, const char *fmt, ...) PN_PRINTF(4, 5);
/* Out of memory and other failures that are not the input's fault. */
int pn_jfail_runtime(pn_jctx *c, const char *what);

/* A short rendering of a value for messages (numbers in shortest round-trip form). */
void pn_jformat(const json_t *v, char *buf, size_t size);
/* The shortest %g form of x that reads back as x. */
void pn_jformat_double(double x, char *buf, size_t size);

/* Checks obj is an object whose keys all appear in the NULL-terminated list `allowed`. */
int pn_jobject(pn_jctx *c, const json_t *obj);
int pn_jkeys(pn_jctx *c, const json_t *obj, const char *const *allowed);

/* Looks up key; a missing required key is an error, a missing optional key returns NULL with
 * no error (check c->err->status to tell them apart). */
json_t *pn_jget(pn_jctx *c, const json_t *obj, const char *key, bool required);

/* Value readers at the current path. */
int pn_jnumber_value(pn_jctx *c, const json_t *v, double *out);
int pn_jvec3_value(pn_jctx *c, const json_t *v, pn_vec3 *out);
/* An integer in [min, max] (max == LLONG_MAX: no upper bound). */
int pn_jint_value(pn_jctx *c, const json_t *v, long long min, long long max, long long *out);

/* Keyed readers: read obj[key] into *out. Optional readers leave *out untouched when the key is
 * absent, so the caller sets the default first. */
int pn_jnumber(pn_jctx *c, const json_t *obj, const char *key, bool required, double *out);
int pn_jvec3(pn_jctx *c, const json_t *obj, const char *key, bool required, pn_vec3 *out);
int pn_jint(pn_jctx *c, const json_t *obj, const char *key, bool required, long long min,
            long long max, long long *out);
int pn_jbool(pn_jctx *c, const json_t *obj, const char *key, bool required, bool *out);
/* *out points into the JSON document (valid while it lives). */
int pn_jstring(pn_jctx *c, const json_t *obj, const char *key, bool required, const char **out);
/* A string that must be one of names[0..count-1]; *out receives its index. */
int pn_jenum(pn_jctx *c, const json_t *obj, const char *key, bool required,
             const char *const *names, int count, int *out);

/* Scales v by its largest component before normalising, so tiny but non-zero vectors (1e-200)
 * normalise exactly instead of underflowing. Returns -1 for the zero vector. */
int pn_safe_normalize(pn_vec3 v, pn_vec3 *out);

/* A planar element spanned by a and b is degenerate when twice its area |a x b| is below
 * PN_DEGENERATE_REL times the square of its longest edge (`longest2`), or below
 * PN_MIN_AREA absolutely (so 1/area stays finite). */
#define PN_DEGENERATE_REL 1e-12
#define PN_MIN_AREA 1e-24
#define PN_MIN_LENGTH 1e-12
bool pn_degenerate_span(pn_vec3 a, pn_vec3 b, double longest2);

#endif
