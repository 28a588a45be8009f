#!/usr/bin/env bash
# tools/dev/sanitize.sh - the sanitizer suite (docs/hardening.md).
#
#   tools/dev/sanitize.sh [--build-dir DIR] [--plain-dir DIR] [--jobs N] [--no-valgrind] [--no-tests]
#                     [--require-valgrind]
#
# 1. Configures DIR (default build-asan/) with -DPENUMBRA_SANITIZE=ON (AddressSanitizer +
#    UndefinedBehaviorSanitizer, UB not recoverable), -O2 -g and assertions ON (no NDEBUG in C),
#    builds everything and runs the whole default ctest suite there (the labels `make check`
#    leaves out, and `fuzz`: the fuzz run builds its own sanitized clang tree) with leak
#    detection on. Any sanitizer report fails the test that triggered it.
# 2. Runs valgrind (memcheck: invalid accesses, uninitialised values, definite leaks) on one small
#    render and, when penumbra-reference is built, one small reference, using the plain
#    (unsanitized) build in --plain-dir (default build/, the `make check` tree; configured and
#    built when missing). Valgrind cannot run ASan binaries, hence the second tree.
# --require-valgrind (CI): a missing valgrind fails instead of being skipped.
# Prints the time of each step. Exit 0 = clean, 1 = a test failed or valgrind reported an
# error, 2 = bad usage or a failed build.
set -uo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
ASAN_DIR=$ROOT/build-asan
PLAIN_DIR=$ROOT/build
JOBS=2
VALGRIND=1
TESTS=1
REQUIRE_VG=0
while [ $# -gt 0 ]; do
  case $1 in
    --build-dir) ASAN_DIR=$2; shift 2 ;;
    --plain-dir) PLAIN_DIR=$2; shift 2 ;;
    --jobs) JOBS=$2; shift 2 ;;
    --no-valgrind) VALGRIND=0; shift ;;
    --no-tests) TESTS=0; shift ;;
    --require-valgrind) REQUIRE_VG=1; shift ;;
    -h|--help) sed -n '2,18p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "sanitize.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done

t_start=$(date +%s)
elapsed() { echo $(( $(date +%s) - $1 )); }
status=0
summary=()

# ---- 1. ASan + UBSan build and the default suite ----------------------------------------------
if [ "$TESTS" -eq 1 ]; then
  t0=$(date +%s)
  mkdir -p "$ASAN_DIR"
  cmake -S "$ROOT" -B "$ASAN_DIR" -DPENUMBRA_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O2 -g" >"$ASAN_DIR/sanitize-configure.log" 2>&1 ||
    { echo "sanitize.sh: configure failed, see $ASAN_DIR/sanitize-configure.log" >&2; exit 2; }
  if ! cmake --build "$ASAN_DIR" -j "$JOBS" >"$ASAN_DIR/sanitize-build.log" 2>&1; then
    echo "sanitize.sh: build failed, see $ASAN_DIR/sanitize-build.log:" >&2
    grep -m5 -E 'error|Error' "$ASAN_DIR/sanitize-build.log" >&2
    exit 2
  fi
  summary+=("build $(basename "$ASAN_DIR") (ASan+UBSan): $(elapsed "$t0") s")
  t0=$(date +%s)
  # detect_leaks: LeakSanitizer at exit; abort_on_error: a core-style exit that no test
  # mistakes for an ordinary failure status; strict_string_checks: catch unterminated strings.
  export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1}
  export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
  # The bad-input table's per-case time limits (e.g. 5 s for "refused at once") scale with the
  # build: ASan binaries start 3-5x slower (penumbra compare: 0.8 s -> 3.5 s here).
  export PN_TIMEOUT_SCALE=${PN_TIMEOUT_SCALE:-4}
  # The MPI tests (label mpi) are left out here: Open MPI's own allocations, never freed by
  # design, fill LeakSanitizer's report (the ranks' code is the same as the threaded run's).
  (cd "$ASAN_DIR" && ctest --output-on-failure -j "$JOBS" -LE "full|povray-full|fuzz-long|^fuzz$|^mpi$|mpi-scaling|validate-all|falsealarm|killtable|cycles-full") \
    >"$ASAN_DIR/sanitize-ctest.log" 2>&1
  rc=$?
  # A test that only ran out of time (ASan costs 2-5x, and a shared machine more) is run again
  # alone: a timeout is no sanitizer finding, but a second one fails the suite all the same.
  if [ "$rc" -ne 0 ] && grep -q '\*\*\*Timeout' "$ASAN_DIR/sanitize-ctest.log" &&
     ! grep -E 'Test +#' "$ASAN_DIR/sanitize-ctest.log" | grep -E '\*\*\*(Failed|Exception)' >/dev/null; then
    t1=$(date +%s)
    (cd "$ASAN_DIR" && ctest --output-on-failure --rerun-failed -j 1) >"$ASAN_DIR/sanitize-rerun.log" 2>&1
    rc=$?
    summary+=("rerun of the timed-out tests, one at a time: $(grep -E 'tests passed|tests failed' "$ASAN_DIR/sanitize-rerun.log" | tail -1), $(elapsed "$t1") s")
    cat "$ASAN_DIR/sanitize-rerun.log" >>"$ASAN_DIR/sanitize-ctest.log"
  fi
  result=$(grep -E 'tests passed|tests failed' "$ASAN_DIR/sanitize-ctest.log" | head -1)
  reports=$(grep -cE 'ERROR: (AddressSanitizer|LeakSanitizer)|runtime error:' "$ASAN_DIR/sanitize-ctest.log")
  summary+=("ctest under ASan+UBSan: ${result:-no result} ($reports sanitizer reports), $(elapsed "$t0") s")
  if [ "$rc" -ne 0 ]; then
    status=1
    echo "sanitize.sh: failing tests (log $ASAN_DIR/sanitize-ctest.log):" >&2
    sed -n '/The following tests FAILED/,$p' "$ASAN_DIR/sanitize-ctest.log" >&2
    grep -m10 -E -A12 'ERROR: (AddressSanitizer|LeakSanitizer)|runtime error:' "$ASAN_DIR/sanitize-ctest.log" >&2
  fi
fi

# ---- 2. valgrind on the plain build -----------------------------------------------------------
if [ "$VALGRIND" -eq 1 ]; then
  if ! command -v valgrind >/dev/null; then
    if [ "$REQUIRE_VG" -eq 1 ]; then
      status=1
      summary+=("valgrind: NOT INSTALLED (required)")
    else
      summary+=("valgrind: SKIPPED (not installed)")
    fi
  else
    t0=$(date +%s)
    if [ ! -f "$PLAIN_DIR/CMakeCache.txt" ]; then
      cmake -S "$ROOT" -B "$PLAIN_DIR" -DCMAKE_BUILD_TYPE=Release >/dev/null 2>&1 ||
        { echo "sanitize.sh: cannot configure $PLAIN_DIR" >&2; exit 2; }
    fi
    targets="penumbra"
    grep -q 'penumbra-reference' "$PLAIN_DIR/Makefile" 2>/dev/null && targets="$targets penumbra-reference"
    # shellcheck disable=SC2086
    cmake --build "$PLAIN_DIR" -j "$JOBS" --target $targets >"$PLAIN_DIR/sanitize-build.log" 2>&1 ||
      { echo "sanitize.sh: cannot build $targets in $PLAIN_DIR, see $PLAIN_DIR/sanitize-build.log" >&2; exit 2; }
    out=$(mktemp -d)
    # --error-exitcode: any memcheck error (invalid read/write, use of uninitialised values in a
    # branch or a syscall, a definite leak) makes the run fail.
    vg=(valgrind -q --error-exitcode=99 --leak-check=full --errors-for-leak-kinds=definite
        --show-leak-kinds=definite --track-fds=no)
    run_vg() {
      local name=$1; shift
      local t1 rc
      t1=$(date +%s)
      "${vg[@]}" --log-file="$out/$name.vg" "$@" >"$out/$name.out" 2>&1
      rc=$?
      if [ "$rc" -eq 0 ] && [ ! -s "$out/$name.vg" ]; then
        summary+=("valgrind $name: clean, $(elapsed "$t1") s")
      else
        status=1
        summary+=("valgrind $name: FAILED (exit $rc), $(elapsed "$t1") s")
        echo "sanitize.sh: valgrind $name: $*" >&2
        cat "$out/$name.vg" "$out/$name.out" | head -60 >&2
      fi
    }
    run_vg render "$PLAIN_DIR/bin/penumbra" render "$ROOT/scenes/disk_triangle.json" -o "$out/r.exr" \
      --png "$out/r.png" --resolution 24x24 --spp 2 --shadow-rays 4 --light-sampling mis --threads 2 --quiet
    if [ -x "$PLAIN_DIR/bin/penumbra-reference" ]; then
      run_vg reference "$PLAIN_DIR/bin/penumbra-reference" "$ROOT/scenes/disk_triangle.json" \
        -o "$out/ref.exr" --resolution 8x8 --threads 1 --quiet
    else
      summary+=("valgrind reference: SKIPPED ($PLAIN_DIR/bin/penumbra-reference not built)")
    fi
    rm -rf "$out"
    summary+=("valgrind total (incl. build of $(basename "$PLAIN_DIR")): $(elapsed "$t0") s")
  fi
fi

echo "sanitize.sh summary ($(elapsed "$t_start") s in all):"
for s in "${summary[@]}"; do echo "  $s"; done
[ "$status" -eq 0 ] && echo "sanitize.sh: clean" || echo "sanitize.sh: NOT clean"
exit "$status"
