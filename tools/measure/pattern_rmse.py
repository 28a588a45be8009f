#!/usr/bin/env python3
"""Relative RMSE against the analytic reference, per pattern and estimator (issue 3).

For one scene: the analytic reference at the given resolution (`penumbra reference`, cached in
--work), then for every pattern x estimator x shadow-ray count a render at pixel centres (so the
reference is exactly the expectation of each pixel), compared with `penumbra compare --mode
analytic`; the figure is sqrt(relMSE) (relMSE as defined in docs/compare.md: mean over pixels of
squared error over reference squared, with a floor). Several seeds are averaged (mean relMSE).
Prints a markdown table with the least-squares slope of log(rel. RMSE) against log(shadow rays)
per estimator x pattern (about -0.5 for independent sampling; steeper for stratified / QMC
where the integrand is smooth, tending back to -0.5 as visibility edges dominate); --json writes
the rows.

    tools/measure/pattern_rmse.py --bin build/bin/penumbra scenes/two_lights.json
"""
import argparse
import json
import math
import os
import subprocess
import sys

PATTERNS = ["independent", "stratified", "halton", "sobol"]


def run(cmd):
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)


def relmse(binary, scene, ref, res, pattern, est, rays, seed, work):
    out = os.path.join(work, "t.exr")
    run([binary, "render", scene, "-o", out, "--quiet", "--resolution", res, "--spp", "1",
         "--pixel-sampling", "center", "--pattern", pattern, "--shadow-rays", str(rays),
         "--light-sampling", est, "--threads", "1", "--seed", str(seed)])
    rep = os.path.join(work, "c.json")
    subprocess.run([binary, "compare", "--mode", "analytic", ref, out, "--json", rep, "--quiet"],
                   stdout=subprocess.DEVNULL)
    with open(rep) as f:
        r = json.load(f)["relmse"]["value"]
    with open(out[:-4] + ".json") as f:
        meta = json.load(f)
    return r, meta["cpu_seconds"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene")
    ap.add_argument("--bin", default="build/bin/penumbra")
    ap.add_argument("--resolution", default="64x64")
    ap.add_argument("--rays", default="16,64")
    ap.add_argument("--estimators", default="area,solid-angle")
    ap.add_argument("--patterns", default=",".join(PATTERNS))
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--work", default="/tmp/pn_measure")
    ap.add_argument("--json")
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    name = os.path.splitext(os.path.basename(a.scene))[0]
    ref = os.path.join(a.work, f"ref_{name}_{a.resolution}.exr")
    if not os.path.exists(ref):
        run([a.bin, "reference", a.scene, "-o", ref, "--resolution", a.resolution, "--quiet"])
    rows = []
    for est in a.estimators.split(","):
        for pat in a.patterns.split(","):
            for rays in [int(r) for r in a.rays.split(",")]:
                vals = [relmse(a.bin, a.scene, ref, a.resolution, pat, est, rays, 1 + s, a.work)
                        for s in range(a.seeds)]
                m = sum(v[0] for v in vals) / len(vals)
                rows.append({"scene": name, "estimator": est, "pattern": pat, "rays": rays,
                             "rel_rmse": math.sqrt(m), "cpu_s": sum(v[1] for v in vals) / len(vals)})
    print(f"{name}, {a.resolution}, pixel centres, mean relMSE over {a.seeds} seeds\n")
    print("| estimator | pattern | " + " | ".join(f"rel. RMSE @{r}" for r in a.rays.split(",")) +
          " | log-log slope |")
    print("|---|---|" + "---|" * len(a.rays.split(",")) + "---|")
    for est in a.estimators.split(","):
        for pat in a.patterns.split(","):
            sel = [r for r in rows if r["estimator"] == est and r["pattern"] == pat]
            xs = [math.log(r["rays"]) for r in sel]
            ys = [math.log(r["rel_rmse"]) for r in sel]
            mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
            sxx = sum((x - mx) ** 2 for x in xs)
            slope = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx if sxx > 0 else float("nan")
            for r in sel:
                r["slope"] = slope
            print(f"| {est} | {pat} | " + " | ".join(f"{r['rel_rmse']:.4g}" for r in sel) +
                  f" | {slope:.2f} |")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    sys.exit(main())
