#!/usr/bin/env bash
# `make bench`: shadow-ray throughput of `penumbra render` on the two canonical benchmark scenes
# (soft_shadow.json; bench_heavy.json, a 99,840-triangle occluder), 512x512, 1 eye ray at the pixel
# centre, 64 area-sampled shadow rays, 1 and 2 threads, median of 5, each beside the Embree 3
# packet baseline (tools/dev/bench/embree_baseline.c: the same estimator in float on rtcOccluded16)
# run interleaved with it, so both see the same load. The heavy scene is measured with each
# visibility back-end (auto = Embree there; our BVH) so they are compared side by side.
# Columns: M samples/s wall; M samples per CPU-second (meaningful when other jobs share the cores:
# wall figures then drop, CPU figures much less); cycles per sample = CPU seconds x nominal clock /
# samples (perf's cycle counter is not available on this VM; the clock is read from
# /proc/cpuinfo); ratio = penumbra / Embree baseline, in samples per CPU-second.
# Then the time to a relative RMSE of 1e-2 on the soft-shadow scene (when the reference is built),
# penumbra's and the Embree baseline's.
set -euo pipefail
BUILD=${1:-build}
BIN=$BUILD/bin/penumbra
BASE=$BUILD/bin/penumbra-embree-baseline
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
MHZ=$(awk -F: '/cpu MHz/ {print $2; exit}' /proc/cpuinfo | tr -d ' ')
echo "load: $(uptime | sed 's/.*load average/load average/')"
printf '%-16s %-11s %3s | %9s %9s %9s | %9s %9s %9s | %6s\n' scene visibility thr \
  "M/s wall" "M/CPU-s" "cyc/smp" "E M/s" "E M/CPU-s" "E cyc" ratio
for scene in scenes/soft_shadow.json scenes/bench_heavy.json; do
  vis_list="auto"
  [ "$(basename "$scene")" = bench_heavy.json ] && vis_list="auto bvh"
  for vis in $vis_list; do
    for threads in 1 2; do
      rm -f "$T"/run*.json "$T"/base*.json
      for run in 1 2 3 4 5; do
        "$BIN" render "$scene" -o "$T/b.exr" --resolution 512x512 --spp 1 --pixel-sampling center \
            --shadow-rays 64 --light-sampling area --threads "$threads" --visibility "$vis" --quiet
        cp "$T/b.json" "$T/run$run.json"
        if [ -x "$BASE" ]; then
          "$BASE" "$scene" --resolution 512x512 --shadow-rays 64 --threads "$threads" > "$T/base$run.json"
        fi
      done
      /usr/bin/python3 - "$scene" "$vis" "$threads" "$MHZ" "$T" <<'PY'
import glob, json, os, statistics, sys
scene, vis, threads, mhz, d = sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4]), sys.argv[5]
def stats(paths, rays_key):
    runs = [json.load(open(p)) for p in paths]
    sps = statistics.median(r["samples_per_second"] for r in runs)
    cpu = statistics.median(r["cpu_seconds"] / r[rays_key] for r in runs)  # CPU-s per sample
    return sps, cpu, runs
sps, cpu, runs = stats(sorted(glob.glob(os.path.join(d, "run*.json"))), "shadow_rays")
used = runs[0].get("visibility", vis)
row = f"{os.path.basename(scene):<16} {vis + '=' + used if vis == 'auto' else vis:<11} {threads:>3} | {sps / 1e6:>9.1f} {1e-6 / cpu:>9.1f} {cpu * mhz * 1e6:>9.1f} |"
base = sorted(glob.glob(os.path.join(d, "base*.json")))
if base:
    bsps, bcpu, _ = stats(base, "samples")
    row += f" {bsps / 1e6:>9.1f} {1e-6 / bcpu:>9.1f} {bcpu * mhz * 1e6:>9.1f} | {bcpu / cpu:>6.2f}"
else:
    row += f" {'-':>9} {'-':>9} {'-':>9} | {'-':>6}"
print(row)
PY
    done
  done
done
echo "(E = Embree 3 rtcOccluded16 baseline, same run; ratio = penumbra / E in samples per CPU-second)"

# Time to a relative RMSE of 1e-2 against the analytic reference, soft-shadow scene, 128x128,
# stratified area sampling, 2 threads: the shadow-ray count is doubled until the error is reached
# (relative RMSE = sqrt of compare's relMSE, whose denominator is r^2 + 0.01).
REF=$BUILD/bin/penumbra-reference
# error_row IMAGE RUN_JSON RAYS: compares IMAGE with the reference, prints the row; status 0 once
# the error is <= 1e-2.
error_row() {
  "$BUILD/bin/penumbra-compare" --mode analytic "$T/ref128.exr" "$1" --json "$T/c.json" --quiet || true
  /usr/bin/python3 - "$T/c.json" "$2" "$3" <<'PY'
import json, math, sys
c, r, rays = json.load(open(sys.argv[1])), json.load(open(sys.argv[2])), sys.argv[3]
# relative RMSE = sqrt(relMSE), relMSE = mean (x - r)^2 / (r^2 + 0.01) (docs/compare.md)
rel = math.sqrt(c["relmse"]["value"])
print(f"  {rays:>4} shadow rays/pixel: relative RMSE {rel:.3g}, {r['wall_seconds']:.3f} s wall, {r['cpu_seconds']:.3f} CPU-s")
sys.exit(0 if rel <= 1e-2 else 1)
PY
}
if [ -x "$REF" ]; then
  echo
  echo "time to relative RMSE 1e-2, scenes/soft_shadow.json at 128x128, 2 threads:"
  "$REF" scenes/soft_shadow.json -o "$T/ref128.exr" --resolution 128x128 --threads 2 --quiet
  for rays in 16 32 64 128 256 512 1024 2048; do
    "$BIN" render scenes/soft_shadow.json -o "$T/r.exr" --resolution 128x128 --spp 1 --pixel-sampling center \
        --shadow-rays "$rays" --light-sampling area --threads 2 --quiet
    if error_row "$T/r.exr" "$T/r.json" "$rays"; then break; fi
  done
  # The Embree baseline beside it: its jittered strata need a square ray count.
  if [ -x "$BASE" ]; then
    echo "the Embree baseline, same scene, resolution and threads:"
    for rays in 16 64 256 1024 4096; do
      "$BASE" scenes/soft_shadow.json --resolution 128x128 --shadow-rays "$rays" --threads 2 \
          --output "$T/e.exr" > "$T/e.json"
      if error_row "$T/e.exr" "$T/e.json" "$rays"; then break; fi
    done
  fi
fi

# The analytic reference of the soft-shadow scene at 512x512 (goal < 5 s wall on 2 cores).
if [ -x "$REF" ]; then
  echo
  echo "reference, scenes/soft_shadow.json at 512x512, 2 processes:"
  "$REF" scenes/soft_shadow.json -o "$T/ref.exr" --resolution 512x512 --threads 2 --quiet --stats
fi
