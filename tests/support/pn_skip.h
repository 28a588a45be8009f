/* pn_skip.h - a missing test dependency is a skip, never a pass (cmocka's skip() alone exits 0,
 * which ctest reports as Passed), and with CI=true a failure: the rule of pn_skip.sh.
 *
 * In a test: PN_REQUIRE(have, "key", "what") skips the case (cmocka SKIPPED) when !have, or
 * when PN_TEST_MISSING lists "key" (a space- or comma-separated list: run as if it were not
 * installed); "what" names the package for the message. pn_skip_have(have, key, what) is the
 * same test without the skip, for a case that drops only the part needing it. In main(): return pn_skip_exit("test_x", cmocka_run_group_tests(...)): 1 when any
 * case failed; else, when a case lacked its dependency, one line naming it and 77 (the test's
 * SKIP_RETURN_CODE: ctest reports Skipped), or 1 with CI=true; else 0. */
#ifndef PN_TEST_SKIP_H
#define PN_TEST_SKIP_H

#include <ctype.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *pn_skip_missing_what; /* the first missing dependency, NULL when none */

/* CI=true (or 1, yes; any case), as tools/cycles/cyc_pipeline.py reads it. */
static inline bool pn_skip_ci(void) {
    const char *c = getenv("CI");
    if (!c || strlen(c) > 4) return false;
    char v[5] = {0};
    for (size_t i = 0; c[i]; i++) v[i] = (char)tolower((unsigned char)c[i]);
    return !strcmp(v, "1") || !strcmp(v, "true") || !strcmp(v, "yes");
}

/* True when PN_TEST_MISSING names WHAT. */
static inline bool pn_skip_hidden(const char *what) {
    const char *l = getenv("PN_TEST_MISSING");
    size_t n = strlen(what);
    for (const char *p = l; p && *p;) {
        p += strspn(p, " ,");
        size_t k = strcspn(p, " ,");
        if (k == n && !strncmp(p, what, n)) return true;
        p += k;
    }
    return false;
}

/* The exit status of a test program lacking WHAT (prints the reason). */
static inline int pn_skip_missing(const char *name, const char *what) {
    if (pn_skip_ci()) {
        printf("%s: FAILED: missing dependency %s (CI=true: a skip is a failure)\n", name, what);
        return 1;
    }
    printf("%s: SKIPPED: missing dependency %s\n", name, what);
    return 77;
}

static inline bool pn_skip_have(bool have, const char *key, const char *what) {
    if (have && !pn_skip_hidden(key)) return true;
    if (!pn_skip_missing_what) pn_skip_missing_what = what;
    return false;
}

#define PN_REQUIRE(have, key, what)                                                                \
    do {                                                                                           \
        if (!pn_skip_have((have), (key), (what))) {                                                \
            print_message("missing dependency %s: this case is skipped\n", (what));               \
            skip();                                                                                \
        }                                                                                          \
    } while (0)

static inline int pn_skip_exit(const char *name, int failed) {
    if (failed) return 1;
    if (pn_skip_missing_what) return pn_skip_missing(name, pn_skip_missing_what);
    return 0;
}

#endif
