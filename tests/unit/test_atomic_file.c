/* test_atomic_file.c - crash-safe outputs: temp file + rename, cleanup on abort, on error and
 * on SIGINT/SIGTERM (the kill-mid-write test). Deterministic: no timing assumptions (the child
 * tells the parent through a pipe when it is mid-write). */
#define _POSIX_C_SOURCE 200809L

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <dirent.h>
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "penumbra/util/atomic_file.h"
#include "penumbra/image/exr_io.h"
#include "penumbra/image/image.h"

/* ---- scratch directories ---------------------------------------------------------------------- */

static char *make_dir(void) {
    char *d = strdup("/tmp/pn_atomic_XXXXXX");
    assert_non_null(mkdtemp(d));
    return d;
}

/* Number of entries in dir (without . and ..); names[0] gets the first one if asked. */
static int count_entries(const char *dir, char *first, size_t first_size) {
    DIR *d = opendir(dir);
    assert_non_null(d);
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d))) {
        if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
        if (n == 0 && first) snprintf(first, first_size, "%s", e->d_name);
        ++n;
    }
    closedir(d);
    return n;
}

static void remove_dir(char *dir) {
    DIR *d = opendir(dir);
    if (d) {
        struct dirent *e;
        char p[PN_PATH_MAX];
        while ((e = readdir(d))) {
            if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
            snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
            chmod(p, 0700);
            if (unlink(p) != 0) rmdir(p);
        }
        closedir(d);
    }
    rmdir(dir);
    free(dir);
}

static void write_text(const char *path, const char *text) {
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

static void assert_file_text(const char *path, const char *text) {
    char buf[256] = "";
    FILE *f = fopen(path, "r");
    assert_non_null(f);
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    buf[n] = '\0';
    fclose(f);
    assert_string_equal(buf, text);
}

/* ---- commit / abort --------------------------------------------------------------------------- */

static void test_commit_leaves_only_final(void **state) {
    (void)state;
    char *dir = make_dir();
    char final[PN_PATH_MAX], name[256];
    snprintf(final, sizeof final, "%s/out.txt", dir);
    umask(022);
    pn_atomic a;
    pn_error err = {0};
    assert_int_equal(pn_atomic_begin(&a, final, &err), 0);
    /* While writing: exactly one file, the hidden temp ".out.txt.XXXXXX" in the same dir. */
    assert_int_equal(count_entries(dir, name, sizeof name), 1);
    assert_int_equal(strncmp(name, ".out.txt.", 9), 0);
    assert_int_equal(strlen(name), strlen(".out.txt.XXXXXX"));
    assert_int_equal(strncmp(a.tmp_path, dir, strlen(dir)), 0);
    assert_int_equal(access(final, F_OK), -1);
    fputs("hello\n", a.fp);
    assert_int_equal(pn_atomic_commit(&a, &err), 0);
    assert_int_equal(err.status, 0);
    assert_int_equal(count_entries(dir, name, sizeof name), 1);
    assert_string_equal(name, "out.txt");
    assert_file_text(final, "hello\n");
    /* A new file gets ordinary permissions (0666 & ~umask), not mkstemp's 0600. */
    struct stat st;
    assert_int_equal(stat(final, &st), 0);
    assert_int_equal(st.st_mode & 0777, 0644);
    pn_atomic_abort(&a); /* after commit: a no-op, must not remove the final file */
    assert_file_text(final, "hello\n");
    remove_dir(dir);
}

/* A bare file name: the temp file goes to the current directory. */
static void test_relative_path(void **state) {
    (void)state;
    char *dir = make_dir();
    char cwd[PN_PATH_MAX], name[256];
    assert_non_null(getcwd(cwd, sizeof cwd));
    assert_int_equal(chdir(dir), 0);
    pn_atomic a;
    pn_error err = {0};
    assert_int_equal(pn_atomic_begin(&a, "rel.txt", &err), 0);
    assert_int_equal(strncmp(a.tmp_path, ".rel.txt.", 9), 0);
    fputs("r", a.fp);
    assert_int_equal(pn_atomic_commit(&a, &err), 0);
    assert_int_equal(chdir(cwd), 0);
    assert_int_equal(count_entries(dir, name, sizeof name), 1);
    assert_string_equal(name, "rel.txt");
    remove_dir(dir);
}

static void test_commit_replaces_and_keeps_mode(void **state) {
    (void)state;
    char *dir = make_dir();
    char final[PN_PATH_MAX];
    snprintf(final, sizeof final, "%s/out.txt", dir);
    write_text(final, "old");
    assert_int_equal(chmod(final, 0600), 0);
    pn_atomic a;
    pn_error err = {0};
    assert_int_equal(pn_atomic_begin(&a, final, &err), 0);
    fputs("new", a.fp);
    assert_file_text(final, "old"); /* untouched until commit */
    assert_int_equal(pn_atomic_commit(&a, &err), 0);
    assert_file_text(final, "new");
    struct stat st;
    assert_int_equal(stat(final, &st), 0);
    assert_int_equal(st.st_mode & 0777, 0600);
    assert_int_equal(count_entries(dir, NULL, 0), 1);
    remove_dir(dir);
}

static void test_abort_leaves_nothing(void **state) {
    (void)state;
    char *dir = make_dir();
    char final[PN_PATH_MAX];
    snprintf(final, sizeof final, "%s/out.exr", dir);
    pn_atomic a;
    pn_error err = {0};
    assert_int_equal(pn_atomic_begin(&a, final, &err), 0);
    fputs("partial", a.fp);
    assert_int_equal(count_entries(dir, NULL, 0), 1);
    pn_atomic_abort(&a);
    assert_int_equal(count_entries(dir, NULL, 0), 0);
    pn_atomic_abort(&a); /* twice: harmless */
    assert_int_equal(count_entries(dir, NULL, 0), 0);
    remove_dir(dir);
}

static void test_abort_keeps_existing_final(void **state) {
    (void)state;
    char *dir = make_dir();
    char final[PN_PATH_MAX];
    snprintf(final, sizeof final, "%s/out.exr", dir);
    write_text(final, "old");
    pn_atomic a;
    pn_error err = {0};
    assert_int_equal(pn_atomic_begin(&a, final, &err), 0);
    fputs("half an image", a.fp);
    pn_atomic_abort(&a);
    assert_file_text(final, "old");
    assert_int_equal(count_entries(dir, NULL, 0), 1);
    remove_dir(dir);
}

/* Slots are returned on commit and abort: a long run writing many files never runs out, and
 * more than PN_ATOMIC_MAX_LIVE at once is refused cleanly. */
static void test_registry_capacity(void **state) {
    (void)state;
    char *dir = make_dir();
    static pn_atomic a[PN_ATOMIC_MAX_LIVE + 1];
    char final[PN_PATH_MAX];
    pn_error err = {0};
    for (int round = 0; round < 2; ++round) {
        for (int i = 0; i < PN_ATOMIC_MAX_LIVE; ++i) {
            snprintf(final, sizeof final, "%s/f%d", dir, i);
            assert_int_equal(pn_atomic_begin(&a[i], final, &err), 0);
        }
        snprintf(final, sizeof final, "%s/one-too-many", dir);
        assert_int_equal(pn_atomic_begin(&a[PN_ATOMIC_MAX_LIVE], final, &err), -1);
        assert_non_null(strstr(err.msg, "output files open at once"));
        pn_error_clear(&err);
        /* the live temp files, plus the finals committed in the previous round */
        assert_int_equal(count_entries(dir, NULL, 0),
                         PN_ATOMIC_MAX_LIVE + (round ? PN_ATOMIC_MAX_LIVE / 2 : 0));
        for (int i = 0; i < PN_ATOMIC_MAX_LIVE; ++i) {
            if (i % 2) {
                pn_atomic_abort(&a[i]);
            } else {
                assert_int_equal(pn_atomic_commit(&a[i], &err), 0);
            }
        }
        assert_int_equal(count_entries(dir, NULL, 0), PN_ATOMIC_MAX_LIVE / 2);
    }
    remove_dir(dir);
}

/* ---- unwritable targets ----------------------------------------------------------------------- */

static void expect_cannot_write(const char *path, const char *reason) {
    pn_atomic a;
    pn_error err = {0};
    assert_int_equal(pn_atomic_begin(&a, path, &err), -1);
    char want[PN_PATH_MAX + 128];
    snprintf(want, sizeof want, "%s: cannot write: %s", path, reason);
    assert_string_equal(err.msg, want);
    assert_int_equal(err.status, PN_EXIT_BAD_INPUT);
    assert_int_equal(a.slot, -1);
    pn_atomic_abort(&a); /* safe after a failed begin */
}

static void test_missing_dir(void **state) {
    (void)state;
    char *dir = make_dir();
    char path[PN_PATH_MAX];
    snprintf(path, sizeof path, "%s/no/such/dir/out.exr", dir);
    expect_cannot_write(path, strerror(ENOENT));
    remove_dir(dir);
}

static void test_parent_is_a_file(void **state) {
    (void)state;
    char *dir = make_dir();
    char file[256], path[PN_PATH_MAX];
    snprintf(file, sizeof file, "%s/plain", dir);
    write_text(file, "x");
    snprintf(path, sizeof path, "%s/out.exr", file);
    expect_cannot_write(path, strerror(ENOTDIR));
    /* and a target that is a directory */
    expect_cannot_write(dir, strerror(EISDIR));
    assert_int_equal(count_entries(dir, NULL, 0), 1);
    remove_dir(dir);
}

/* A read-only directory. Root ignores permissions, so the check runs in a child that drops
 * to an unprivileged user when started as root. */
static void test_unwritable_dir(void **state) {
    (void)state;
    char *dir = make_dir();
    char ro[256], path[PN_PATH_MAX];
    snprintf(ro, sizeof ro, "%s/ro", dir);
    assert_int_equal(mkdir(ro, 0555), 0);
    assert_int_equal(chmod(dir, 0755), 0);
    snprintf(path, sizeof path, "%s/out.exr", ro);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        if (geteuid() == 0 && (setgid(65534) != 0 || setuid(65534) != 0)) _exit(3);
        pn_atomic a;
        pn_error err = {0};
        char want[PN_PATH_MAX + 64];
        snprintf(want, sizeof want, "%s: cannot write: %s", path, strerror(EACCES));
        int ok = pn_atomic_begin(&a, path, &err) == -1 && strcmp(err.msg, want) == 0 &&
                 err.status == PN_EXIT_BAD_INPUT;
        if (!ok) fprintf(stderr, "got: %s\n", err.msg);
        _exit(ok ? 0 : 1);
    }
    int st;
    assert_int_equal(waitpid(pid, &st, 0), pid);
    assert_true(WIFEXITED(st));
    assert_int_equal(WEXITSTATUS(st), 0);
    assert_int_equal(count_entries(ro, NULL, 0), 0);
    remove_dir(dir);
}

/* ---- write failures --------------------------------------------------------------------------- */

/* Runs fn in a child whose file size limit is 4 KiB (writes beyond fail with EFBIG instead of
 * SIGXFSZ), so a real write error happens mid-file. Returns the child's exit status. */
static int run_with_small_fsize(int (*fn)(const char *), const char *path) {
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        signal(SIGXFSZ, SIG_IGN);
        struct rlimit rl = {4096, 4096};
        if (setrlimit(RLIMIT_FSIZE, &rl) != 0) _exit(3);
        _exit(fn(path));
    }
    int st;
    assert_int_equal(waitpid(pid, &st, 0), pid);
    assert_true(WIFEXITED(st));
    return WEXITSTATUS(st);
}

static int stdio_big_write(const char *path) {
    pn_atomic a;
    pn_error err = {0};
    if (pn_atomic_begin(&a, path, &err)) return 4;
    static char block[65536];
    memset(block, 'x', sizeof block);
    fwrite(block, 1, sizeof block, a.fp);
    if (pn_atomic_commit(&a, &err) != -1) return 5;
    if (!strstr(err.msg, "cannot write: write failed")) return 6;
    return 0;
}

static int exr_big_write(const char *path) {
    pn_image img;
    pn_error err = {0};
    if (pn_image_alloc(&img, 128, 128, true, &err)) return 4;
    for (size_t i = 0; i < pn_image_plane_floats(&img); ++i) img.rgb[i] = img.var[i] = 0.1f * i;
    int rv = pn_exr_write_compressed(path, &img, NULL, 0, PN_EXR_NONE, &err);
    pn_image_free(&img);
    if (rv != -1) return 5;
    if (!strstr(err.msg, "cannot write EXR: ") || !strstr(err.msg, strerror(EFBIG))) return 6;
    return 0;
}

static void check_failed_write_keeps_old(int (*fn)(const char *)) {
    char *dir = make_dir();
    char final[PN_PATH_MAX];
    snprintf(final, sizeof final, "%s/out.exr", dir);
    write_text(final, "old");
    assert_int_equal(run_with_small_fsize(fn, final), 0);
    assert_file_text(final, "old");
    assert_int_equal(count_entries(dir, NULL, 0), 1); /* no temp file left */
    remove_dir(dir);
}

static void test_failed_stdio_write_keeps_old(void **state) {
    (void)state;
    check_failed_write_keeps_old(stdio_big_write);
}

static void test_failed_exr_write_keeps_old(void **state) {
    (void)state;
    check_failed_write_keeps_old(exr_big_write);
}

/* ---- the kill-mid-write test ------------------------------------------------------------------
 * A child starts an output (pn_atomic_begin), writes part of it, tells the parent and waits;
 * the parent kills it. With the cleanup handler the directory must end empty and the child
 * exit with status 130 after printing one line; without it (control) the temp file remains,
 * which shows that the check can see a leftover. */
typedef struct {
    int status;      /* raw waitpid status */
    int left;        /* entries in the directory after the child died */
    int during;      /* entries while the child was mid-write */
    char line[256];  /* what the child wrote on stderr */
} kill_result;

static kill_result kill_mid_write(int sig, int install_handler) {
    kill_result r;
    memset(&r, 0, sizeof r);
    char *dir = make_dir();
    char final[PN_PATH_MAX];
    snprintf(final, sizeof final, "%s/render.exr", dir);
    int ready[2], errp[2];
    assert_int_equal(pipe(ready), 0);
    assert_int_equal(pipe(errp), 0);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        close(ready[0]);
        close(errp[0]);
        dup2(errp[1], STDERR_FILENO);
        if (install_handler) pn_atomic_install_signal_cleanup();
        pn_atomic a;
        pn_error err = {0};
        if (pn_atomic_begin(&a, final, &err)) _exit(4);
        fputs("first half of the image", a.fp);
        fflush(a.fp);
        if (write(ready[1], "1", 1) != 1) _exit(5);
        for (;;) pause(); /* never reaches commit */
    }
    close(ready[1]);
    close(errp[1]);
    char c;
    assert_int_equal(read(ready[0], &c, 1), 1);
    r.during = count_entries(dir, NULL, 0);
    assert_int_equal(kill(pid, sig), 0);
    assert_int_equal(waitpid(pid, &r.status, 0), pid);
    ssize_t n = read(errp[0], r.line, sizeof r.line - 1);
    r.line[n > 0 ? n : 0] = '\0';
    close(ready[0]);
    close(errp[0]);
    r.left = count_entries(dir, NULL, 0);
    remove_dir(dir);
    return r;
}

static void test_kill_mid_write_sigterm(void **state) {
    (void)state;
    kill_result r = kill_mid_write(SIGTERM, 1);
    assert_int_equal(r.during, 1);
    assert_true(WIFEXITED(r.status));
    assert_int_equal(WEXITSTATUS(r.status), PN_EXIT_INTERRUPTED);
    assert_int_equal(r.left, 0);
    assert_string_equal(r.line, "penumbra: terminated (SIGTERM), incomplete output files removed\n");
}

static void test_kill_mid_write_sigint(void **state) {
    (void)state;
    kill_result r = kill_mid_write(SIGINT, 1);
    assert_int_equal(r.during, 1);
    assert_true(WIFEXITED(r.status));
    assert_int_equal(WEXITSTATUS(r.status), PN_EXIT_INTERRUPTED);
    assert_int_equal(r.left, 0);
    assert_string_equal(r.line, "penumbra: interrupted (SIGINT), incomplete output files removed\n");
}

static void test_kill_without_handler_leaves_temp(void **state) {
    (void)state;
    kill_result r = kill_mid_write(SIGTERM, 0);
    assert_true(WIFSIGNALED(r.status));
    assert_int_equal(r.left, 1);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_commit_leaves_only_final),
        cmocka_unit_test(test_relative_path),
        cmocka_unit_test(test_commit_replaces_and_keeps_mode),
        cmocka_unit_test(test_abort_leaves_nothing),
        cmocka_unit_test(test_abort_keeps_existing_final),
        cmocka_unit_test(test_registry_capacity),
        cmocka_unit_test(test_missing_dir),
        cmocka_unit_test(test_parent_is_a_file),
        cmocka_unit_test(test_unwritable_dir),
        cmocka_unit_test(test_failed_stdio_write_keeps_old),
        cmocka_unit_test(test_failed_exr_write_keeps_old),
        cmocka_unit_test(test_kill_mid_write_sigterm),
        cmocka_unit_test(test_kill_mid_write_sigint),
        cmocka_unit_test(test_kill_without_handler_leaves_temp),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
