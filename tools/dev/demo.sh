#!/usr/bin/env bash
# `make demo`: render the canonical soft-shadow scene, then validate it against the analytic
# reference with the quick budget, and say where the images and the report are.
set -euo pipefail
BUILD=${1:-build}
OUT=${OUT:-out/demo}
mkdir -p "$OUT"
"$BUILD/bin/penumbra" render scenes/soft_shadow.json -o "$OUT/soft_shadow.exr" --png "$OUT/soft_shadow.png" \
    --resolution 256x256 --exposure 1
echo "demo: rendered scenes/soft_shadow.json"
echo "  EXR (radiance + variance layer): $OUT/soft_shadow.exr"
echo "  PNG preview:                     $OUT/soft_shadow.png"
echo "  metadata (options, timing):      $OUT/soft_shadow.json"
status=0
"$BUILD/bin/penumbra" validate soft_shadow --budget quick --out "$OUT/validate" || status=$?
echo "demo: validation report: $OUT/validate/report.html (exit status $status: 0 = every gate passed)"
exit "$status"
