#!/usr/bin/env bash
# tools/dev/fuzz.sh - build the libFuzzer targets with clang (ASan + UBSan) and run each of them.
#
#   tools/dev/fuzz.sh [--build-dir DIR] [--runs N] [--seed S] [--targets "scene probes exr oiio"] SECONDS
#
# Each target runs for SECONDS (or until N executions with --runs, whichever comes first) on a
# corpus kept in DIR/corpus/<target> (it grows across runs), seeded by tests/fuzz/make_corpus.py;
# --seed fixes libFuzzer's random seed (the test suite's short run uses 1).
# A crash, leak, timeout (> 10 s per input) or out-of-memory (> 2 GiB resident, or one
# allocation > 1 GiB) is saved under
# DIR/artifacts/<target>/ and printed with its stack; copy the input to
# tests/fuzz/regressions/<target>/ so the default suite replays it (docs/hardening.md).
# PN_FUZZ_RING=DIR (a tmpfs such as /dev/shm/ring) makes fuzz_oiio keep its last 8192 inputs
# there, for a stop whose cause is an earlier input (tests/fuzz/replay_ring.sh replays them).
# Prints one line per target: executions, seconds, executions/s, corpus size, crashes.
# Exit: 0 no crash, 1 a crash, 2 bad usage or a failed build, 77 clang/libFuzzer unavailable.
set -uo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
BUILD=$ROOT/build-fuzz
RUNS=0
SEED=0
TARGETS="scene probes exr oiio"
JOBS=${FUZZ_BUILD_JOBS:-2}
usage() { sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//' >&2; exit "${1:-2}"; }
while [ $# -gt 0 ]; do
  case $1 in
    --build-dir) BUILD=$2; shift 2 ;;
    --runs) RUNS=$2; shift 2 ;;
    --seed) SEED=$2; shift 2 ;;
    --targets) TARGETS=$2; shift 2 ;;
    -h|--help) usage 0 ;;
    -*) echo "fuzz.sh: unknown option '$1'" >&2; exit 2 ;;
    *) break ;;
  esac
done
[ $# -eq 1 ] || usage
SECONDS_PER_TARGET=$1
case $SECONDS_PER_TARGET in ''|*[!0-9]*) echo "fuzz.sh: SECONDS must be a positive integer, got '$1'" >&2; exit 2 ;; esac
case $RUNS in ''|*[!0-9]*) echo "fuzz.sh: --runs must be a non-negative integer, got '$RUNS'" >&2; exit 2 ;; esac
case $SEED in ''|*[!0-9]*) echo "fuzz.sh: --seed must be a non-negative integer, got '$SEED'" >&2; exit 2 ;; esac

CC=${FUZZ_CC:-clang}
CXX=${FUZZ_CXX:-clang++}
if ! command -v "$CC" >/dev/null || ! command -v "$CXX" >/dev/null; then
  echo "fuzz.sh: SKIPPED: $CC/$CXX not found (apt-get install clang libclang-rt-14-dev)" >&2
  exit 77
fi
# libFuzzer ships in the compiler-rt package: check that a trivial target links.
probe=$(mktemp -d)
trap 'rm -rf "$probe"' EXIT
printf 'int LLVMFuzzerTestOneInput(const char *d, unsigned long n) { (void)d; (void)n; return 0; }\n' >"$probe/t.c"
if ! "$CC" -fsanitize=fuzzer,address,undefined "$probe/t.c" -o "$probe/t" 2>"$probe/err"; then
  echo "fuzz.sh: SKIPPED: $CC cannot link libFuzzer: $(head -1 "$probe/err")" >&2
  exit 77
fi

# The fuzz tree: the whole project configured with clang, sanitizers on (-DPENUMBRA_SANITIZE),
# coverage instrumentation everywhere (fuzzer-no-link) and assertions kept (-O1 -g, no NDEBUG).
if [ ! -f "$BUILD/CMakeCache.txt" ]; then
  echo "fuzz.sh: configuring $BUILD" >&2
  mkdir -p "$BUILD"
  cmake -S "$ROOT" -B "$BUILD" -DCMAKE_C_COMPILER="$CC" -DCMAKE_CXX_COMPILER="$CXX" \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g" \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" -DCMAKE_C_FLAGS=-fsanitize=fuzzer-no-link \
    -DCMAKE_CXX_FLAGS=-fsanitize=fuzzer-no-link -DPENUMBRA_SANITIZE=ON -DPENUMBRA_FUZZ=ON \
    >"$BUILD/fuzz-configure.log" 2>&1 || { echo "fuzz.sh: configure failed, see $BUILD/fuzz-configure.log" >&2; exit 2; }
fi
build_targets=""
for t in $TARGETS; do build_targets="$build_targets fuzz_$t"; done
# shellcheck disable=SC2086
if ! cmake --build "$BUILD" -j "$JOBS" --target $build_targets >"$BUILD/fuzz-build.log" 2>&1; then
  echo "fuzz.sh: build failed, see $BUILD/fuzz-build.log:" >&2
  grep -m5 -E 'error|Error' "$BUILD/fuzz-build.log" >&2
  exit 2
fi
/usr/bin/python3 "$ROOT/tests/fuzz/make_corpus.py" "$BUILD/seeds" >/dev/null || exit 2

# Leaks are bugs too (LSan); UBSan reports abort (the build uses -fno-sanitize-recover).
PN_USER_ASAN_OPTIONS=${ASAN_OPTIONS:-}
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
crashes_total=0
printf '%-8s %12s %8s %10s %8s %8s\n' target executions seconds exec/s corpus crashes
for t in $TARGETS; do
  exe=$BUILD/fuzz/fuzz_$t
  corpus=$BUILD/corpus/$t
  art=$BUILD/artifacts/$t
  log=$BUILD/fuzz-$t.log
  mkdir -p "$corpus" "$art"
  dict=$ROOT/tests/fuzz/$t.dict
  [ "$t" = oiio ] && dict=$ROOT/tests/fuzz/exr.dict
  args=(-max_total_time="$SECONDS_PER_TARGET" -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=1024
        -print_final_stats=1 -artifact_prefix="$art/" -dict="$dict" -max_len=65536)
  [ "$RUNS" -gt 0 ] && args+=(-runs="$RUNS")
  [ "$SEED" -gt 0 ] && args+=(-seed="$SEED")
  # fuzz_scene makes tens of thousands of small allocations per input (jansson's JSON tree)
  # and ASan's default 256 MB quarantine cycles them through fresh, page-faulting memory: a
  # 16 MB quarantine, still far more than one input allocates, costs 34 % less CPU per input
  # (docs/hardening.md). Only when the caller set no ASAN_OPTIONS of its own.
  target_asan=$ASAN_OPTIONS
  [ "$t" = scene ] && [ -z "${PN_USER_ASAN_OPTIONS}" ] && target_asan=$ASAN_OPTIONS:quarantine_size_mb=16
  before=$(find "$art" -type f | wc -l)
  start=$(date +%s.%N)
  ASAN_OPTIONS=$target_asan "$exe" "${args[@]}" "$corpus" "$BUILD/seeds/$t" >"$log" 2>&1
  rc=$?
  end=$(date +%s.%N)
  after=$(find "$art" -type f | wc -l)
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  [ -n "$execs" ] || execs=$(grep -oE '^#[0-9]+' "$log" | tail -1 | tr -d '#')
  secs=$(awk -v a="$start" -v b="$end" 'BEGIN { printf "%.1f", b - a }')
  ncorpus=$(find "$corpus" -type f | wc -l)
  crashes=$((after - before))
  [ "$rc" -ne 0 ] && [ "$crashes" -eq 0 ] && crashes=1
  printf '%-8s %12s %8s %10s %8s %8s\n' "$t" "${execs:-0}" "$secs" \
    "$(awk -v n="${execs:-0}" -v s="$secs" 'BEGIN { printf "%.0f", (s > 0 ? n / s : 0) }')" "$ncorpus" "$crashes"
  if [ "$crashes" -gt 0 ]; then
    crashes_total=$((crashes_total + crashes))
    echo "fuzz.sh: $t: exit $rc; new artifacts in $art/ (log $log):" >&2
    grep -E -A30 'ERROR: |runtime error|fuzz property violated|deadly signal|out-of-memory|timeout' "$log" | head -60 >&2
  fi
done
if [ "$crashes_total" -gt 0 ]; then
  echo "fuzz.sh: $crashes_total crash(es); copy each input to tests/fuzz/regressions/<target>/" >&2
  exit 1
fi
exit 0
