#!/usr/bin/env bash
# The Embree packet baseline of `make bench` computes what penumbra computes (else the bench's
# ratios compare different work): its `--output` image of soft_shadow (64x64, 256 stratified
# rays, radiance and variance layers) passes `penumbra compare --mode analytic` against the
# analytic reference, gates at alpha 1e-4 each (global, block, chi-square p 1e-5, per-pixel:
# false alarm < 5e-4 for the fixed image; the baseline's seeds are fixed, so the outcome is
# reproducible). The same check must catch a 2 % brighter light (the negative control), so the
# test can fail. The baseline's variance layer is s^2 / n of its stratified samples, the
# independent-pattern variance, which over-states the real one (compare's variance gate says
# so); it only makes the other gates conservative here, so that gate is left out.
# Usage: test_baseline_agrees.sh BASELINE REFERENCE PENUMBRA SOURCE_DIR
set -u
BASE=$1 REF=$2 BIN=$3 SRC=$4
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
GATES=(--alpha-global 1e-4 --alpha-block 1e-4 --p-chi2 1e-5 --alpha-pixel 1e-4 --no-variance-check --quiet)
"$REF" "$SRC/scenes/soft_shadow.json" -o "$T/ref.exr" --resolution 64x64 --threads 2 --quiet || exit 1
"$BASE" "$SRC/scenes/soft_shadow.json" --resolution 64x64 --shadow-rays 256 --threads 2 --output "$T/e.exr" >/dev/null || exit 1
"$BIN" compare --mode analytic "$T/ref.exr" "$T/e.exr" "${GATES[@]}"
got=$?
[ "$got" -eq 0 ] || { echo "FAIL: the baseline disagrees with the reference (compare exit $got)"; exit 1; }
# Negative control: the light's radiance 2 % up, compared with the unchanged reference.
sed 's/"radiance": \[20, 20, 20\]/"radiance": [20.4, 20.4, 20.4]/' "$SRC/scenes/soft_shadow.json" > "$T/bright.json"
grep -q '20.4, 20.4, 20.4' "$T/bright.json" || { echo "FAIL: could not plant the brighter light"; exit 1; }
"$BASE" "$T/bright.json" --resolution 64x64 --shadow-rays 256 --threads 2 --output "$T/b.exr" >/dev/null || exit 1
"$BIN" compare --mode analytic "$T/ref.exr" "$T/b.exr" "${GATES[@]}"
got=$?
[ "$got" -eq 1 ] || { echo "FAIL: a 2 % brighter baseline passed (compare exit $got, want 1)"; exit 1; }
echo "PASS: the baseline agrees with the reference; a 2 % bias is caught"
