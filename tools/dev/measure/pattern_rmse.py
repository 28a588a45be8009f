#!/usr/bin/env python3
"""Relative RMSE against the analytic reference, per pattern and estimator.

For one scene: the analytic reference at the given resolution (`penumbra reference`, cached in
--work), then for every pattern x estimator x shadow-ray count a render at pixel centres (so the
reference is exactly the expectation of each pixel), compared with `penumbra compare --mode
analytic`; the figure is sqrt(relMSE) (relMSE as defined in docs/compare.md: mean over pixels of
squared error over reference squared, with a floor). Several seeds are averaged (mean relMSE).
Prints a markdown table with the least-squares slope of log(rel. RMSE) against log(shadow rays)
per estimator x pattern (about -0.5 for independent sampling; steeper for stratified / QMC
where the integrand is smooth, tending back to -0.5 as visibility edges dominate); --json writes
the rows.

--split also splits the error into fully lit pixels (visibility V = 1: the smooth integrand)
and penumbra pixels (0 < V < 1 strictly), classified exactly from analytic references: V =
E / E_free with E_free the reference of the scene without its occluders (the shapes of material
--occluder-material, "occluder" in the canonical scenes); pixels that see an occluder are found
as those whose reference value changes when the occluders' albedo is halved, and left out. The
class figure is the same relMSE, mean (x - r)^2 / (r^2 + 0.01) over the class's pixels and
channels (docs/compare.md), computed here from the EXRs (numpy and OpenImageIO: run with
/usr/bin/python3).

    tools/dev/measure/pattern_rmse.py --bin build/bin/penumbra scenes/two_lights.json [--split]
"""
import argparse
import copy
import json
import math
import os
import subprocess
import sys

PATTERNS = ["independent", "stratified", "halton", "sobol"]


def run(cmd):
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)


def read_rgb(path):
    import numpy as np
    import OpenImageIO as oiio
    inp = oiio.ImageInput.open(path)
    px = np.asarray(inp.read_image("float"), dtype=np.float64)
    inp.close()
    return px[..., :3]


def reference(binary, scene, res, out):
    if not os.path.exists(out):
        run([binary, "reference", scene, "-o", out, "--resolution", res, "--quiet"])
    return out


def classify(binary, scene, name, res, work, occ_material):
    """Boolean masks (lit, penumbra) of the pixels from exact references (see the top)."""
    import numpy as np
    with open(scene) as f:
        d = json.load(f)
    ref = read_rgb(reference(binary, scene, res, os.path.join(work, f"ref_{name}_{res}.exr")))
    e = ref.mean(axis=2)
    occ = [i for i, sh in enumerate(d["shapes"]) if sh.get("material") == occ_material]
    if not occ or occ_material not in d.get("materials", {}):
        return e >= 0.0, np.zeros(e.shape, dtype=bool)  # nothing occludes: every pixel lit
    variants = {}
    free = copy.deepcopy(d)
    free["shapes"] = [sh for i, sh in enumerate(d["shapes"]) if i not in occ]
    dim = copy.deepcopy(d)
    m = dim["materials"][occ_material]
    m["albedo"] = [0.5 * a for a in m["albedo"]]
    for tag, sc in (("free", free), ("dim", dim)):
        path = os.path.join(work, f"scene_{name}_{tag}.json")
        with open(path, "w") as f:
            json.dump(sc, f)
        # Relative paths in the scene (meshes) stay valid next to the original.
        variants[tag] = read_rgb(reference(binary, path, res, os.path.join(work, f"ref_{name}_{res}_{tag}.exr")))
    e_free = variants["free"].mean(axis=2)
    receiver = np.all(variants["dim"] == ref, axis=2)  # the occluders' albedo does not matter
    lit = receiver & (np.abs(e - e_free) <= 1e-9 * e_free)
    umbra = receiver & (e <= 1e-12 * e_free)
    penumbra = receiver & ~lit & ~umbra & (e_free > 0.0)
    return lit, penumbra


def class_relmse(out, ref_px, masks):
    px = read_rgb(out)
    err = (px - ref_px) ** 2 / (ref_px ** 2 + 0.01)
    return [float(err[mk].mean()) if mk.any() else float("nan") for mk in masks]


def relmse(binary, scene, ref, res, pattern, est, rays, seed, work, split=None, extra=()):
    out = os.path.join(work, "t.exr")
    run([binary, "render", scene, "-o", out, "--quiet", "--resolution", res, "--spp", "1",
         "--pixel-sampling", "center", "--pattern", pattern, "--shadow-rays", str(rays),
         "--light-sampling", est, "--threads", "1", "--seed", str(seed)] + list(extra))
    rep = os.path.join(work, "c.json")
    if os.path.exists(rep):
        os.remove(rep)  # never read a previous comparison's figure (compare's exit status is its verdict)
    subprocess.run([binary, "compare", "--mode", "analytic", ref, out, "--json", rep, "--quiet"],
                   stdout=subprocess.DEVNULL)
    with open(rep) as f:
        r = json.load(f)["relmse"]["value"]
    with open(out[:-4] + ".json") as f:
        meta = json.load(f)
    classes = class_relmse(out, split[0], split[1]) if split else None
    return r, meta["cpu_seconds"], classes


def slope_of(sel, key):
    pts = [(math.log(r["rays"]), math.log(r[key])) for r in sel if r.get(key) and r[key] > 0]
    if len(pts) < 2:
        return float("nan")
    mx, my = sum(p[0] for p in pts) / len(pts), sum(p[1] for p in pts) / len(pts)
    sxx = sum((p[0] - mx) ** 2 for p in pts)
    return sum((p[0] - mx) * (p[1] - my) for p in pts) / sxx if sxx > 0 else float("nan")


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
    ap.add_argument("--split", action="store_true", help="also lit / penumbra pixel classes")
    ap.add_argument("--occluder-material", default="occluder")
    ap.add_argument("--solid-angle-switch", help="passed to the renderer (e.g. 1: pure solid-angle)")
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    name = os.path.splitext(os.path.basename(a.scene))[0]
    ref = os.path.join(a.work, f"ref_{name}_{a.resolution}.exr")
    if not os.path.exists(ref):
        run([a.bin, "reference", a.scene, "-o", ref, "--resolution", a.resolution, "--quiet"])
    split = None
    if a.split:
        lit, pen = classify(a.bin, a.scene, name, a.resolution, a.work, a.occluder_material)
        split = (read_rgb(ref), (lit, pen))
        print(f"pixel classes: {int(lit.sum())} lit (V = 1), {int(pen.sum())} penumbra (0 < V < 1) "
              f"of {lit.size}\n")
    extra = ["--solid-angle-switch", a.solid_angle_switch] if a.solid_angle_switch else []
    rows = []
    for est in a.estimators.split(","):
        for pat in a.patterns.split(","):
            for rays in [int(r) for r in a.rays.split(",")]:
                vals = [relmse(a.bin, a.scene, ref, a.resolution, pat, est, rays, 1 + s, a.work, split, extra)
                        for s in range(a.seeds)]
                m = sum(v[0] for v in vals) / len(vals)
                row = {"scene": name, "estimator": est, "pattern": pat, "rays": rays,
                       "rel_rmse": math.sqrt(m), "cpu_s": sum(v[1] for v in vals) / len(vals)}
                if split:
                    for k, key in enumerate(("rel_rmse_lit", "rel_rmse_penumbra")):
                        row[key] = math.sqrt(sum(v[2][k] for v in vals) / len(vals))
                rows.append(row)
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
    if split:
        print("\n| estimator | pattern | lit @" + " | lit @".join(a.rays.split(",")) + " | slope lit | "
              "penumbra @" + " | penumbra @".join(a.rays.split(",")) + " | slope penumbra |")
        print("|---|---|" + "---|" * (2 * len(a.rays.split(",")) + 2))
        for est in a.estimators.split(","):
            for pat in a.patterns.split(","):
                sel = [r for r in rows if r["estimator"] == est and r["pattern"] == pat]
                sl, sp = slope_of(sel, "rel_rmse_lit"), slope_of(sel, "rel_rmse_penumbra")
                for r in sel:
                    r["slope_lit"], r["slope_penumbra"] = sl, sp
                print(f"| {est} | {pat} | " + " | ".join(f"{r['rel_rmse_lit']:.4g}" for r in sel) +
                      f" | {sl:.2f} | " + " | ".join(f"{r['rel_rmse_penumbra']:.4g}" for r in sel) +
                      f" | {sp:.2f} |")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    sys.exit(main())
