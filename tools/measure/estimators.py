#!/usr/bin/env python3
"""Variance and efficiency of the light-sampling estimators on the canonical scenes (issue 3).

For every scene and estimator: one render (pixel centres, independent pattern, so the variance
layer is the true variance of each pixel estimate), its mean relative variance (mean V / mean
value^2, from the render's metadata), its wall time, and efficiency = 1 / (relvar x time), both as
reported by `penumbra render`, and the same with CPU time (cpu_seconds: less sensitive to other
load on the machine than wall time) and samples per CPU-second. Times are medians of --repeat
runs. Prints a markdown table with each estimator's efficiency relative to area sampling (by CPU
time), the machine's load average and the git commit.

Run with /usr/bin/python3 (only the standard library is needed):
    tools/measure/estimators.py --bin build/bin/penumbra [--resolution 96x96] [--rays 64]
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

SCENES = ["soft_shadow", "disk_triangle", "triangle_square", "sphere_horizon", "two_lights",
          "large_light_near", "cornell_box", "blinds"]
ESTIMATORS = ["area", "solid-angle", "cosine", "hemisphere", "mis"]


def render(binary, scene, est, res, rays, threads, seed, out):
    cmd = [binary, "render", scene, "-o", out, "--quiet", "--resolution", res, "--spp", "1",
           "--pixel-sampling", "center", "--pattern", "independent", "--shadow-rays", str(rays),
           "--light-sampling", est, "--threads", str(threads), "--seed", str(seed)]
    subprocess.run(cmd, check=True)
    with open(out[:-4] + ".json") as f:
        return json.load(f)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", default="build/bin/penumbra")
    ap.add_argument("--scenes-dir", default="scenes")
    ap.add_argument("--resolution", default="96x96")
    ap.add_argument("--rays", type=int, default=64)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", help="also write the figures as JSON")
    a = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in SCENES:
            scene = os.path.join(a.scenes_dir, name + ".json")
            for est in ESTIMATORS:
                runs = [render(a.bin, scene, est, a.resolution, a.rays, a.threads, 1 + r,
                               os.path.join(tmp, "r.exr")) for r in range(a.repeat)]
                relvar = statistics.median(r["mean_relative_variance"] for r in runs)
                wall = statistics.median(r["wall_seconds"] for r in runs)
                cpu = statistics.median(r["cpu_seconds"] for r in runs)
                rows.append({"scene": name, "estimator": est, "relvar": relvar, "wall_s": wall,
                             "cpu_s": cpu, "msamples_per_cpu_s": runs[0]["shadow_rays"] / cpu / 1e6,
                             "efficiency": 1.0 / (relvar * cpu) if relvar > 0 and cpu > 0 else None,
                             "rays": runs[0]["shadow_rays"],
                             "fallbacks": runs[0].get("solid_angle_fallbacks", 0)})
    base = {r["scene"]: r["efficiency"] for r in rows if r["estimator"] == "area"}
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    print(f"resolution {a.resolution}, 1 eye ray at the pixel centre, {a.rays} samples per pixel, "
          f"independent pattern, {a.threads} threads, median of {a.repeat}; commit {commit}, "
          f"load average {os.getloadavg()[0]:.1f}\n")
    print("| scene | estimator | mean rel. variance | wall s | CPU s | M rays/CPU-s | efficiency (CPU) | vs area | SA fallbacks |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        eff = r["efficiency"]
        ratio = eff / base[r["scene"]] if eff and base.get(r["scene"]) else float("nan")
        r["vs_area"] = ratio
        print(f"| {r['scene']} | {r['estimator']} | {r['relvar']:.3e} | {r['wall_s']:.3f} | {r['cpu_s']:.3f} | "
              f"{r['msamples_per_cpu_s']:.1f} | {eff:.3g} | {ratio:.2f} | {r['fallbacks']} |")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    sys.exit(main())
