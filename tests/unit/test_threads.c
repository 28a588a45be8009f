/* test_threads.c - threads.h: the placement hint's choice of CPU, and a started thread running
 * its function unpinned (with its creator's mask). */
#define _GNU_SOURCE
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include <sched.h>
#include <string.h>

#include "threads.h"

static cpu_set_t set_of(const int *cpus, int n) {
    cpu_set_t s;
    CPU_ZERO(&s);
    for (int i = 0; i < n; ++i) CPU_SET(cpus[i], &s);
    return s;
}

static void test_pick_cpu(void **st) {
    (void)st;
    cpu_set_t two = set_of((const int[]){0, 1}, 2);
    assert_int_equal(pn_thread_pick_cpu(&two, 0, 0), 1);
    assert_int_equal(pn_thread_pick_cpu(&two, 0, 1), 1); /* only one other CPU */
    assert_int_equal(pn_thread_pick_cpu(&two, 1, 0), 0);
    cpu_set_t four = set_of((const int[]){0, 1, 2, 3}, 4);
    const int want[5] = {0, 1, 3, 0, 1}; /* round robin, skipping the creator's CPU 2 */
    for (int k = 0; k < 5; ++k) assert_int_equal(pn_thread_pick_cpu(&four, 2, k), want[k]);
    cpu_set_t sparse = set_of((const int[]){5, 9, 700}, 3);
    assert_int_equal(pn_thread_pick_cpu(&sparse, 9, 0), 5);
    assert_int_equal(pn_thread_pick_cpu(&sparse, 9, 1), 700);
    assert_int_equal(pn_thread_pick_cpu(&sparse, 3, 2), 700); /* a creator outside the mask */
    cpu_set_t one = set_of((const int[]){3}, 1);
    assert_int_equal(pn_thread_pick_cpu(&one, 3, 0), -1); /* no other CPU: no hint */
    assert_int_equal(pn_thread_pick_cpu(&one, 0, 4), 3);
}

typedef struct seen {
    int ran;
    int mask_ok;
} seen;

static cpu_set_t creator_mask;

static void *record(void *p) {
    seen *s = p;
    cpu_set_t m;
    s->ran = 1;
    s->mask_ok = pthread_getaffinity_np(pthread_self(), sizeof m, &m) == 0 && CPU_EQUAL(&m, &creator_mask);
    return p;
}

/* Workers beyond the CPU count too (round robin). With one allowed CPU the hint is off and
 * only the plain start is checked; with two or more, removing the trampoline's unpinning
 * makes mask_ok fail. */
static void test_started_threads_unpinned(void **st) {
    (void)st;
    assert_int_equal(sched_getaffinity(0, sizeof creator_mask, &creator_mask), 0);
    enum { N = 5 };
    pthread_t t[N];
    seen s[N];
    memset(s, 0, sizeof s);
    for (int k = 0; k < N; ++k) assert_int_equal(pn_thread_start(&t[k], k, record, &s[k]), 0);
    for (int k = 0; k < N; ++k) {
        void *r = NULL;
        assert_int_equal(pthread_join(t[k], &r), 0);
        assert_ptr_equal(r, &s[k]);
        assert_int_equal(s[k].ran, 1);
        assert_int_equal(s[k].mask_ok, 1);
    }
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pick_cpu),
        cmocka_unit_test(test_started_threads_unpinned),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
