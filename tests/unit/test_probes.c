/* test_probes.c - the probe file reader: accepted layouts, normalisation, and one test per
 * rejected input class, each asserting the exact "FILE:LINE: problem" message. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "penumbra/scene/probes.h"

static void expect_probe(const pn_probe *p, double x, double y, double z, double nx, double ny,
                         double nz) {
    assert_true(p->p.x == x && p->p.y == y && p->p.z == z);
    /* normals are compared after normalisation of the expected value, to 1 ulp-ish */
    assert_true(fabs(p->n.x - nx) < 1e-15 && fabs(p->n.y - ny) < 1e-15 && fabs(p->n.z - nz) < 1e-15);
}

static void file_with_every_layout(void **state) {
    (void)state;
    pn_probe *p;
    size_t n;
    pn_error err = {0};
    int rc = pn_probes_load(PN_SOURCE_DIR "/tests/data/probes/sample.txt", &p, &n, &err);
    if (rc) fail_msg("%s", err.msg);
    assert_int_equal(n, 4);
    expect_probe(&p[0], 0, 0, 0, 0, 0, 1);
    expect_probe(&p[1], 1.5, -2.25, 0.125, 0, 0, 1);
    expect_probe(&p[2], -1, 0.5, 0.3, 0.6, 0, -0.8);
    /* a normal of 1e-200: tiny but not zero, normalises exactly */
    expect_probe(&p[3], 1e-3, 200, 0, 0, -1, 0);
    assert_true(signbit(p[3].p.z)); /* -0 read as written */
    free(p);
}

static void many_probes_grow(void **state) {
    (void)state;
    /* more probes than the first allocation holds */
    enum { N = 1000 };
    static char buf[N * 32];
    size_t len = 0;
    for (int i = 0; i < N; ++i) len += (size_t)snprintf(buf + len, sizeof buf - len, "%d 0 0 0 1 0\n", i);
    pn_probe *p;
    size_t n;
    pn_error err = {0};
    assert_int_equal(pn_probes_parse(buf, len, "m.txt", &p, &n, &err), 0);
    assert_int_equal(n, N);
    for (int i = 0; i < N; ++i) expect_probe(&p[i], i, 0, 0, 0, 1, 0);
    free(p);
}

static void parse_without_terminator(void **state) {
    (void)state;
    /* the length bounds the data: the bytes after it are never read */
    const char data[] = "1 2 3 0 0 1\n4 5 6 0 0 1 GARBAGE";
    pn_probe *p;
    size_t n;
    pn_error err = {0};
    assert_int_equal(pn_probes_parse(data, 23, "t.txt", &p, &n, &err), 0);
    assert_int_equal(n, 2);
    expect_probe(&p[1], 4, 5, 6, 0, 0, 1);
    free(p);
}

static void expect_error_len(const char *text, size_t len, const char *expected) {
    pn_probe *p = (pn_probe *)&p; /* must come back NULL */
    size_t n = 99;
    pn_error err = {0};
    assert_int_equal(pn_probes_parse(text, len, "p.txt", &p, &n, &err), -1);
    assert_int_equal(err.status, PN_EXIT_BAD_INPUT);
    assert_string_equal(err.msg, expected);
    assert_null(p);
    assert_int_equal(n, 0);
}

static void expect_error(const char *text, const char *expected) {
    expect_error_len(text, strlen(text), expected);
}

static void too_few_numbers(void **state) {
    (void)state;
    expect_error("0 0 0 0 0 1\n1 2 3 0 0\n", "p.txt:2: expected 6 numbers (x y z nx ny nz), got 5");
}

static void too_many_numbers(void **state) {
    (void)state;
    expect_error("1 2 3 0 0 1 7\n", "p.txt:1: expected 6 numbers (x y z nx ny nz), got 7");
}

static void not_a_number(void **state) {
    (void)state;
    expect_error("# header\n1 2 abc 0 0 1\n", "p.txt:2: not a number: \"abc\"");
}

static void trailing_junk_on_number(void **state) {
    (void)state;
    expect_error("1 2 3.5x 0 0 1\n", "p.txt:1: not a number: \"3.5x\"");
}

static void overlong_field(void **state) {
    (void)state;
    char line[200];
    memset(line, '1', 100);
    strcpy(line + 100, " 0 0 0 0 1\n");
    expect_error(line, "p.txt:1: not a number: \"1111111111111111111111111111111111111111...\"");
}

static void nan_rejected(void **state) {
    (void)state;
    expect_error("1 2 nan 0 0 1\n", "p.txt:1: must be a finite number of magnitude <= 1e12, got nan");
}

static void infinity_rejected(void **state) {
    (void)state;
    expect_error("1 2 3 0 0 -inf\n", "p.txt:1: must be a finite number of magnitude <= 1e12, got -inf");
}

static void overflow_rejected(void **state) {
    (void)state;
    expect_error("1e400 2 3 0 0 1\n", "p.txt:1: must be a finite number of magnitude <= 1e12, got 1e400");
}

static void huge_value_rejected(void **state) {
    (void)state;
    expect_error("1 2 3 0 0 1\n1 2 -2e12 0 0 1\n",
                 "p.txt:2: must be a finite number of magnitude <= 1e12, got -2e12");
}

static void zero_normal(void **state) {
    (void)state;
    expect_error("1 2 3 0 0 0\n", "p.txt:1: normal (nx ny nz) must be non-zero");
}

static void doubled_comma(void **state) {
    (void)state;
    expect_error("1,2,,3,0,0,1\n", "p.txt:1: empty field (misplaced ',')");
}

static void leading_comma(void **state) {
    (void)state;
    expect_error(", 1 2 3 0 0 1\n", "p.txt:1: empty field (misplaced ',')");
}

static void trailing_comma(void **state) {
    (void)state;
    expect_error("1,2,3,0,0,1,\n", "p.txt:1: empty field (misplaced ',')");
}

static void nul_byte(void **state) {
    (void)state;
    expect_error_len("1 2 3 0 0 1\n1 2 3\0 0 0 1\n", 25, "p.txt:2: contains a NUL byte (not a text file?)");
}

static void no_probes(void **state) {
    (void)state;
    expect_error("# only a comment\n\n   \n", "p.txt: no probes (every line is blank or a comment)");
}

static void empty_file(void **state) {
    (void)state;
    expect_error("", "p.txt: no probes (every line is blank or a comment)");
}

static void comment_hides_values(void **state) {
    (void)state;
    /* the comment starts at '#', so the normal is cut off */
    expect_error("1 2 3 # 0 0 1\n", "p.txt:1: expected 6 numbers (x y z nx ny nz), got 3");
}

static void missing_file(void **state) {
    (void)state;
    pn_probe *p;
    size_t n;
    pn_error err = {0};
    assert_int_equal(pn_probes_load("/nonexistent/probes.txt", &p, &n, &err), -1);
    assert_int_equal(err.status, PN_EXIT_BAD_INPUT);
    assert_string_equal(err.msg, "/nonexistent/probes.txt: cannot open: No such file or directory");
    assert_null(p);
}

static void directory(void **state) {
    (void)state;
    pn_probe *p;
    size_t n;
    pn_error err = {0};
    assert_int_equal(pn_probes_load(PN_SOURCE_DIR "/tests", &p, &n, &err), -1);
    assert_string_equal(err.msg, PN_SOURCE_DIR "/tests: cannot open: Is a directory");
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(file_with_every_layout),
        cmocka_unit_test(many_probes_grow),
        cmocka_unit_test(parse_without_terminator),
        cmocka_unit_test(too_few_numbers),
        cmocka_unit_test(too_many_numbers),
        cmocka_unit_test(not_a_number),
        cmocka_unit_test(trailing_junk_on_number),
        cmocka_unit_test(overlong_field),
        cmocka_unit_test(nan_rejected),
        cmocka_unit_test(infinity_rejected),
        cmocka_unit_test(overflow_rejected),
        cmocka_unit_test(huge_value_rejected),
        cmocka_unit_test(zero_normal),
        cmocka_unit_test(doubled_comma),
        cmocka_unit_test(leading_comma),
        cmocka_unit_test(trailing_comma),
        cmocka_unit_test(nul_byte),
        cmocka_unit_test(no_probes),
        cmocka_unit_test(empty_file),
        cmocka_unit_test(comment_hides_values),
        cmocka_unit_test(missing_file),
        cmocka_unit_test(directory),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
