#!/usr/bin/env python3
"""Variance and efficiency of the light-sampling estimators on the canonical scenes.

For every scene and estimator: one render (pixel centres, independent pattern, so the variance
layer is the true variance of each pixel estimate), its mean relative variance (mean V / mean
value^2, from the render's metadata), its wall time, and efficiency = 1 / (relvar x time), both as
reported by `penumbra render`, and the same with CPU time (cpu_seconds: less sensitive to other
load on the machine than wall time) and samples per CPU-second. Times are medians of --repeat
runs. Prints a markdown table with each estimator's efficiency relative to area sampling (by CPU
time), the machine's load average and the git commit.

Run with /usr/bin/python3 (only the standard library is needed):
    tools/dev/measure/estimators.py --bin build/bin/penumbra [--resolution 96x96] [--rays 64]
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


def render(binary, scene, est, res, rays, threads, seed, out, sa_switch=None):
    cmd = [binary, "render", scene, "-o", out, "--quiet", "--resolution", res, "--spp", "1",
           "--pixel-sampling", "center", "--pattern", "independent", "--shadow-rays", str(rays),
           "--light-sampling", est, "--threads", str(threads), "--seed", str(seed)]
    if sa_switch is not None:
        cmd += ["--solid-angle-switch", sa_switch]
    subprocess.run(cmd, check=True)
    with open(out[:-4] + ".json") as f:
        return json.load(f)


def variants(estimators, sa_switches):
    """(label, estimator, --solid-angle-switch value or None): solid-angle once per R."""
    out = []
    for est in estimators:
        if est == "solid-angle" and sa_switches:
            out += [(f"solid-angle R={r}", est, r) for r in sa_switches]
        else:
            out.append((est, est, None))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", default="build/bin/penumbra")
    ap.add_argument("--scenes-dir", default="scenes")
    ap.add_argument("--scenes", default=",".join(SCENES))
    ap.add_argument("--estimators", default=",".join(ESTIMATORS))
    ap.add_argument("--sa-switch", default="",
                    help="comma-separated --solid-angle-switch values: one solid-angle row per value "
                         "(default: the renderer's default only)")
    ap.add_argument("--resolution", default="96x96")
    ap.add_argument("--rays", type=int, default=64)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", help="also write the figures as JSON")
    a = ap.parse_args()
    sa_switches = [v for v in a.sa_switch.split(",") if v]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in a.scenes.split(","):
            scene = os.path.join(a.scenes_dir, name + ".json")
            # Interleaved: repeat r renders every variant once before repeat r + 1, so a drift of
            # the machine's speed (frequency, other load, the VM's steal) hits all variants alike.
            vs = list(variants(a.estimators.split(","), sa_switches))
            all_runs = [[] for _ in vs]
            for r in range(a.repeat):
                for i, (label, est, r_switch) in enumerate(vs):
                    all_runs[i].append(render(a.bin, scene, est, a.resolution, a.rays, a.threads, 1 + r,
                                              os.path.join(tmp, "r.exr"), r_switch))
            for (label, est, r_switch), runs in zip(vs, all_runs):
                relvar = statistics.median(r["mean_relative_variance"] for r in runs)
                wall = statistics.median(r["wall_seconds"] for r in runs)
                cpu = statistics.median(r["cpu_seconds"] for r in runs)
                cpus = [r["cpu_seconds"] for r in runs]
                rows.append({"scene": name, "estimator": label, "relvar": relvar, "wall_s": wall,
                             "cpu_s": cpu, "cpu_s_min": min(cpus), "cpu_s_max": max(cpus),
                             "msamples_per_cpu_s": runs[0]["shadow_rays"] / cpu / 1e6,
                             "efficiency": 1.0 / (relvar * cpu) if relvar > 0 and cpu > 0 else None,
                             "rays": runs[0]["shadow_rays"],
                             "fallbacks": runs[0].get("solid_angle_fallbacks", 0),
                             "switched_points": runs[0].get("solid_angle_switched_points"),
                             "eye_rays": runs[0].get("eye_rays")})
    base = {r["scene"]: r for r in rows if r["estimator"] == "area"}
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    print(f"resolution {a.resolution}, 1 eye ray at the pixel centre, {a.rays} samples per pixel, "
          f"independent pattern, {a.threads} threads, median of {a.repeat}; commit {commit}, "
          f"load average {os.getloadavg()[0]:.1f}\n")
    print("| scene | estimator | mean rel. variance | wall s | CPU s (min-max) | M rays/CPU-s | efficiency (CPU) "
          "| vs area (range) | SA fallbacks | switched points |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        eff, b = r["efficiency"], base.get(r["scene"])
        ratio = eff / b["efficiency"] if eff and b and b["efficiency"] else float("nan")
        # The range of the ratio from the CPU-time spread of both renders (variance: medians).
        lo = b["cpu_s_min"] / r["cpu_s_max"] * b["relvar"] / r["relvar"] if b and eff else float("nan")
        hi = b["cpu_s_max"] / r["cpu_s_min"] * b["relvar"] / r["relvar"] if b and eff else float("nan")
        r["vs_area"], r["vs_area_lo"], r["vs_area_hi"] = ratio, lo, hi
        sw = r["switched_points"]
        sw_s = "-" if sw is None else f"{sw / r['eye_rays']:.0%}" if r["eye_rays"] else str(sw)
        print(f"| {r['scene']} | {r['estimator']} | {r['relvar']:.3e} | {r['wall_s']:.3f} | "
              f"{r['cpu_s']:.3f} ({r['cpu_s_min']:.3f}-{r['cpu_s_max']:.3f}) | {r['msamples_per_cpu_s']:.1f} | "
              f"{eff:.3g} | {ratio:.2f} ({lo:.2f}-{hi:.2f}) | {r['fallbacks']} | {sw_s} |")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    sys.exit(main())
