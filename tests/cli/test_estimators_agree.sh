#!/usr/bin/env bash
# Every estimator agrees with area sampling on every canonical scene: two independent
# renders (different seeds, independent pattern, pixel centres, so the variance layers are
# calibrated) compared by `penumbra compare --mode mc` (two-sample global, block and per-pixel
# gates, docs/validate.md). Gates are run at family alpha 1e-4 each (4 gates x 24 comparisons: a
# correct renderer fails a given seed set with probability < 1e-2; the seeds are fixed, so the
# outcome is reproducible). Mutations (the naive disk and triangle warps, a planted bias) must be
# caught at the same alphas.
# Cosine sampling finds a small light with a few per cent of its rays (cornell_box: ~2 %), so at
# 256 rays a pixel holds a handful of hits, its per-pixel mean is far from normal and the
# per-pixel gates' nominal rates do not hold (5 false alarms in 20 seed pairs on cornell_box,
# 1 in 10 here); at 4096 rays (~80 hits per pixel) 0 in 10. So directional estimators get 4096.
# Usage: test_estimators_agree.sh PENUMBRA SOURCE_DIR
set -u
BIN=$1
SRC=$2
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
pass=0 fail=0
GATES=(--alpha-global 1e-4 --alpha-block 1e-4 --p-chi2 1e-5 --alpha-pixel 1e-4 --quiet)
R=(--quiet --resolution 32x32 --spp 1 --pixel-sampling center --pattern independent)

compare() { # want_status name ref test
  "$BIN" compare --mode mc "$3" "$4" "${GATES[@]}" --json "$T/c.json" >/dev/null 2>"$T/err"
  local got=$?
  if [ "$got" -eq "$1" ]; then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL: $2: compare exit $got, want $1 $(cat "$T/err")"; fi
}

for s in soft_shadow disk_triangle triangle_square sphere_horizon two_lights large_light_near cornell_box blinds; do
  "$BIN" render "$SRC/scenes/$s.json" -o "$T/area.exr" "${R[@]}" --shadow-rays 256 --light-sampling area --seed 11 || { fail=$((fail + 1)); continue; }
  for est in solid-angle mis cosine; do
    rays=256
    [ "$est" = cosine ] && rays=4096
    "$BIN" render "$SRC/scenes/$s.json" -o "$T/$est.exr" "${R[@]}" --shadow-rays $rays --light-sampling "$est" --seed 12 || { fail=$((fail + 1)); continue; }
    compare 0 "$s $est vs area" "$T/area.exr" "$T/$est.exr"
  done
done
# Mutations: planted biases are detected (exit 1).
"$BIN" render "$SRC/scenes/disk_triangle.json" -o "$T/naive.exr" "${R[@]}" --shadow-rays 256 --light-sampling area --disk-warp naive --seed 13
"$BIN" render "$SRC/scenes/disk_triangle.json" -o "$T/sa.exr" "${R[@]}" --shadow-rays 256 --light-sampling solid-angle --seed 14
compare 1 "naive disk warp" "$T/sa.exr" "$T/naive.exr"
"$BIN" render "$SRC/scenes/triangle_square.json" -o "$T/naive.exr" "${R[@]}" --shadow-rays 256 --light-sampling area --triangle-warp naive --seed 15
"$BIN" render "$SRC/scenes/triangle_square.json" -o "$T/sa.exr" "${R[@]}" --shadow-rays 256 --light-sampling solid-angle --seed 16
compare 1 "naive triangle warp" "$T/sa.exr" "$T/naive.exr"
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
