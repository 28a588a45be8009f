#!/usr/bin/env bash
# mpi_scaling.sh - wall time and efficiency of `mpirun -n N penumbra render|reference` against the
# threaded single process on the same CPUs (threads x ranks = 2 on this 2-core machine; 3 and 4
# ranks run one thread each, oversubscribed), and the outputs' byte identity (docs/scaling.md).
# Usage: tools/dev/measure/mpi_scaling.sh BUILD_DIR [CASE...]   CASE: soft_shadow bench_heavy reference
#        startup schedule validate (default: all but validate). One run per figure; the load
#        average beside each.
set -u
BIN=$(cd "$1" && pwd)/bin
SRC=$(cd "$(dirname "$0")/../../.." && pwd)
shift
CASES=${*:-soft_shadow bench_heavy reference startup schedule}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
MPI=(mpirun --oversubscribe --bind-to none)
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
now() { date +%s.%N; }
load() { cut -d' ' -f1 /proc/loadavg; }
# json FILE KEY...: the value of a key path
json() { /usr/bin/python3 -c "import json,sys; d=json.load(open(sys.argv[1]))
for k in sys.argv[2:]: d=d[k]
print(d if not isinstance(d, float) else '%.3f' % d)" "$@"; }

same_pixels() { /usr/bin/python3 "$SRC/tests/mpi/same_pixels.py" "$1" "$2"; }

# case NAME OUT ARGS...: the single process with 2 threads, then N = 1..4 ranks.
measure() {
  local name=$1 out=$2 key=$3
  shift 3
  rm -rf "$T/one" && mkdir -p "$T/one"
  local l=$(load) t0=$(now)
  (cd "$T/one" && "$BIN/penumbra" "$@" --threads 2 --quiet) || { echo "$name: single process failed"; return; }
  local one=$(echo "$(now) - $t0" | bc)
  printf '| %s | 1 process | 2 | %.2f | %s | 1.00 | - | - | %s |\n' "$name" "$one" "$(json "$T/one/$out.json" $key)" "$l"
  for n in 1 2 3 4; do
    local th=$((n == 1 ? 2 : 1))
    rm -rf "$T/mpi" && mkdir -p "$T/mpi"
    l=$(load)
    t0=$(now)
    (cd "$T/mpi" && "${MPI[@]}" -n $n "$BIN/penumbra" "$@" --threads $th --quiet) || { echo "$name n=$n failed"; continue; }
    local t=$(echo "$(now) - $t0" | bc)
    # Byte-identical, or (the EXR records the command line, whose --threads differs) the
    # same pixels bit for bit.
    local same="identical bytes"
    for f in "$T/one"/*; do
      case $f in *.json) continue ;; esac
      cmp -s "$f" "$T/mpi/$(basename "$f")" && continue
      if same_pixels "$f" "$T/mpi/$(basename "$f")"; then same="identical pixels"; else same=DIFFERENT; break; fi
    done
    printf '| %s | %d ranks | %d | %.2f | %s | %.2f | %s | %s | %s |\n' "$name" $n $th "$t" "$(json "$T/mpi/$out.json" $key)" \
      "$(echo "$one / $t" | bc -l)" "$(json "$T/mpi/$out.json" distributed rank_seconds | /usr/bin/python3 -c "import sys, ast; print(' '.join('%.2f' % x for x in ast.literal_eval(sys.stdin.read())))")" \
      "$same, gather $(json "$T/mpi/$out.json" distributed gather_seconds) s" "$l"
  done
}

echo "| case | run | threads/rank | wall s (launch to exit) | loop s (JSON) | efficiency (wall) | rank seconds | outputs | load |"
echo "|---|---|---|---|---|---|---|---|---|"
for c in $CASES; do
  case $c in
  soft_shadow)
    measure "soft_shadow 2048x2048 x 64 rays" o wall_seconds render "$SRC/scenes/soft_shadow.json" -o o.exr \
      --resolution 2048x2048 --spp 1 --pixel-sampling center --shadow-rays 64 --light-sampling area ;;
  bench_heavy)
    measure "bench_heavy 1024x1024 x 64 rays" o wall_seconds render "$SRC/scenes/bench_heavy.json" -o o.exr \
      --resolution 1024x1024 --spp 1 --pixel-sampling center --shadow-rays 64 --light-sampling area ;;
  reference)
    measure "reference soft_shadow 1024x1024" r "stats wall_seconds" reference "$SRC/scenes/soft_shadow.json" -o r.exr \
      --resolution 1024x1024 --json r.json ;;
  startup)
    # What launching costs: a 16x16 render (0.1 ms of work) by penumbra and by mpirun -n N.
    mkdir -p "$T/s" && cd "$T/s"
    for n in 0 1 2 4; do
      l=$(load) t0=$(now)
      if [ $n -eq 0 ]; then "$BIN/penumbra" render "$SRC/scenes/soft_shadow.json" -o s.exr --resolution 16x16 --quiet --threads 1
      else "${MPI[@]}" -n $n "$BIN/penumbra" render "$SRC/scenes/soft_shadow.json" -o s.exr --resolution 16x16 --quiet --threads 1; fi
      echo "startup: ranks=$n (0: plain penumbra) wall $(echo "$(now) - $t0" | bc) s, load $l"
    done
    cd - >/dev/null ;;
  validate)
    # The quick validation of soft_shadow (what make check runs): one process with 2 jobs, then
    # 2 ranks x 1 job (1 thread per step both ways).
    mkdir -p "$T/v" && cd "$T/v"
    for n in 0 2; do
      rm -rf out
      l=$(load) t0=$(now)
      if [ $n -eq 0 ]; then "$BIN/penumbra" validate soft_shadow --out out --quiet --jobs 2 --threads 1 --cache "$T/v/cache$n" >/dev/null
      else "${MPI[@]}" -n $n "$BIN/penumbra" validate soft_shadow --out out --quiet --jobs 1 --threads 1 --cache "$T/v/cache$n" >/dev/null; fi
      echo "validate quick soft_shadow: ranks=$n (0: one process, 2 jobs) exit $? wall $(echo "$(now) - $t0" | bc) s, report cpu $(json out/report.json cpu_seconds) s, load $l"
    done
    cd - >/dev/null ;;
  schedule)
    # A slow rank: rank 1 shares its CPU with a busy loop (both ranks bound to a core). Dynamic
    # hand-out against the static interleaved split, soft_shadow 1024x1024 x 256 rays.
    mkdir -p "$T/h" && cd "$T/h"
    for sched in dynamic static; do
      taskset -c 1 sh -c 'while :; do :; done' &
      hog=$!
      l=$(load) t0=$(now)
      mpirun --bind-to core -n 2 "$BIN/penumbra" render "$SRC/scenes/soft_shadow.json" -o h.exr --resolution 1024x1024 --spp 1 \
        --shadow-rays 256 --light-sampling area --threads 1 --quiet --mpi-schedule $sched
      t=$(echo "$(now) - $t0" | bc)
      kill $hog
      echo "schedule $sched, rank 1 slowed: wall $t s, rank seconds $(json h.json distributed rank_seconds | tr -d ' '), rank items $(json h.json distributed rank_items | tr -d ' '), load $l"
    done
    cd - >/dev/null ;;
  esac
done
