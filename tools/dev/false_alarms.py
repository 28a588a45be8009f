#!/usr/bin/python3
"""false_alarms.py - the measured false-alarm rate of penumbra compare's gates on unbiased renders.

usage: false_alarms.py BINDIR SOURCE_DIR WORKDIR [--per-class N] [--alpha A] [--jobs J]

For every estimator x pattern class (5 estimators x independent, stratified, grid, Halton, Sobol
and a fixed stratified pattern = 30 classes), N disjoint seeds (default 34: 1020 comparisons), each
an unbiased render of a 64 x 64 canonical scene gated against the exact reference exactly as
`penumbra validate` gates it (independent: the variance layer; randomised patterns: one render
of --replicates 8; fixed: a batch of 8 seeds with --correlated-pixels), with every gate at the
nominal per-gate alpha A (default 0.05, so that a rate is measurable from ~1000 trials; validate
runs the same gates at its Sidak-split alpha of ~1e-4).

Counted per gate and per scene kind: how many comparisons it failed, with the binomial 99 % band
of the nominal rate for that many trials. The nominal rate depends on the scene's channels: the
gates take Sidak over channels, which is exact for independent channels and gives
1 - (1 - alpha)^(1/3) = alpha / 3 (about) when the three channels are one image three times (a
grey scene: every light and albedo grey), so grey scenes are checked against that rate and
coloured ones (two_lights) against "at most alpha". global, block_max and block_chi2 are exact
tests at those rates; the variance gate is two one-sided tests (at most twice the rate), and
fails only when mean z_b^2 is also outside [0.8, 1.25]; blocks scored by the exact Poisson tail
are conservative. Writes WORKDIR/false_alarms.json and WORKDIR/false_alarms.md; exit 1 when a
rate is above its band's upper end (or an exact gate of the grey scenes below its lower end),
2 on bad usage. --reanalyse rebuilds the table from WORKDIR/false_alarms.json without running.
"""
import argparse
import concurrent.futures as cf
import json
import math
import os
import subprocess
import sys
import time

ESTIMATORS = ("area", "solid-angle", "mis", "cosine", "hemisphere")
PATTERNS = ("independent", "stratified", "grid", "halton", "sobol", "stratified-fixed")
# A scene per estimator class that exercises it (cosine and hemisphere need a large light).
SCENES = {"area": "soft_shadow", "solid-angle": "two_lights", "mis": "large_light_near",
          "cosine": "large_light_near", "hemisphere": "large_light_near"}
RES = (64, 64)
RAYS = 16
K = 8
EXACT_GATES = ("global", "block_max", "block_chi2")
GREY = {"soft_shadow": True, "large_light_near": True, "two_lights": False}


def sh(args):
    p = subprocess.run(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return p.returncode, p.stderr


def binom_band(n, p, q=0.99):
    """Central q band [lo, hi] of Binomial(n, p): lo the smallest k with P(X <= k) >= (1-q)/2,
    hi the smallest k with P(X <= k) >= 1 - (1-q)/2."""
    c, lo = 0.0, None
    for k in range(n + 1):
        c += math.comb(n, k) * p ** k * (1 - p) ** (n - k)
        if lo is None and c >= (1 - q) / 2:
            lo = k
        if c >= 1 - (1 - q) / 2:
            return lo, k
    return lo, n


def one(args, est, pat, seed, ref):
    pen = os.path.join(args.bindir, "penumbra")
    scene = os.path.join(args.src, "scenes", SCENES[est] + ".json")
    fixed = pat.endswith("-fixed")
    base = pat.replace("-fixed", "")
    tag = "%s_%s_%d" % (est, pat, seed)
    d = os.path.join(args.work, "r")
    common = ["--quiet", "--threads", "1", "--resolution", "%dx%d" % RES, "--shadow-rays", str(RAYS),
              "--light-sampling", est, "--pattern", base, "--pixel-sampling", "center"]
    if est == "solid-angle":
        common += ["--solid-angle-switch", "1"]
    outs = []
    if fixed:
        common.append("--fixed-pattern")
        for k in range(K):
            o = os.path.join(d, "%s_%d.exr" % (tag, k))
            rc, err = sh([pen, "render", scene, "-o", o, "--seed", str(1000 * seed + k)] + common)
            if rc:
                return tag, None, err
            outs.append(o)
    else:
        o = os.path.join(d, tag + ".exr")
        extra = ["--replicates", str(K)] if base != "independent" else []
        rc, err = sh([pen, "render", scene, "-o", o, "--seed", str(1000 * seed)] + common + extra)
        if rc:
            return tag, None, err
        outs.append(o)
    a = "%g" % args.alpha
    cj = os.path.join(d, tag + ".json.cmp")
    cmd = [os.path.join(args.bindir, "penumbra-compare"), "--mode", "analytic", ref["exr"]]
    cmd += (["--test-batch"] + outs + ["--correlated-pixels"]) if fixed else outs
    if not fixed and base != "independent":
        # as validate gates replicates (budget.gate_options, matrix._gate)
        cmd += ["--variance-dof", str(K - 1), "--replicate-samples", str(RAYS), "--visible-fraction", ref["visible"]]
    cmd += ["--classes", ref["classes"], "--json", cj, "--quiet", "--threads", "1",
            "--alpha-global", a, "--alpha-block", a, "--p-chi2", a, "--alpha-var", a]
    rc, err = sh(cmd)
    if rc not in (0, 1):
        return tag, None, err
    with open(cj) as f:
        rep = json.load(f)
    for o in outs + [cj]:
        for p in (o, os.path.splitext(o)[0] + ".json"):
            if os.path.exists(p) and p.startswith(d):
                os.remove(p)
    return tag, {g["name"]: bool(g["passed"]) for g in rep["gates"]}, None


def main():
    ap = argparse.ArgumentParser(usage=__doc__)
    ap.add_argument("bindir")
    ap.add_argument("src")
    ap.add_argument("work")
    ap.add_argument("--per-class", type=int, default=34)
    ap.add_argument("--alpha", type=float, default=0.05)
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--reanalyse", action="store_true")
    args = ap.parse_args()
    if args.reanalyse:
        with open(os.path.join(args.work, "false_alarms.json")) as f:
            old = json.load(f)
        return report(args, old["per_class_failures"], old["per_class"], old["errors"], old["seconds"], old["alpha"])
    os.makedirs(os.path.join(args.work, "r"), exist_ok=True)
    t0 = time.time()
    refs = {}
    for name in sorted(set(SCENES.values())):
        exr = os.path.join(args.work, "ref_%s.exr" % name)
        cls = os.path.join(args.work, "ref_%s.classes.exr" % name)
        vis = os.path.join(args.work, "ref_%s.visible.exr" % name)
        if not (os.path.exists(exr) and os.path.exists(cls) and os.path.exists(vis)):
            rc, err = sh([os.path.join(args.bindir, "penumbra"), "reference",
                          os.path.join(args.src, "scenes", name + ".json"), "-o", exr, "--classes", cls,
                          "--visible-fraction", vis, "--resolution", "%dx%d" % RES, "--quiet"])
            if rc:
                sys.exit("reference %s failed: %s" % (name, err.strip()))
        refs[name] = {"exr": exr, "classes": cls, "visible": vis}
    trials = [(e, p, s) for e in ESTIMATORS for p in PATTERNS for s in range(1, args.per_class + 1)]
    per_class, errors = {}, []
    with cf.ThreadPoolExecutor(args.jobs) as ex:
        futs = [ex.submit(one, args, e, p, s, refs[SCENES[e]]) for e, p, s in trials]
        for (e, p, s), f in zip(trials, futs):
            tag, gates, err = f.result()
            if gates is None:
                errors.append("%s: %s" % (tag, (err or "").strip().splitlines()[-1:]))
                continue
            for g, ok in gates.items():
                pc = per_class.setdefault("%s/%s" % (e, p), {})
                pc[g] = pc.get(g, 0) + (0 if ok else 1)
    return report(args, per_class, args.per_class, errors, time.time() - t0, args.alpha)


def report(args, per_class, per, errors, seconds, alpha):
    """The table: per gate and scene kind (grey / coloured), false alarms against the band of
    the nominal rate (see the module doc)."""
    counts, n = {}, {}
    for cls, gates in per_class.items():
        est, pat = cls.split("/")
        kind = "grey" if GREY[SCENES[est]] else "coloured"
        for g, k in gates.items():
            # block_chi2 and variance are not gated for fixed patterns (correlated pixels)
            counts[(g, kind)] = counts.get((g, kind), 0) + k
            n[(g, kind)] = n.get((g, kind), 0) + per
    a3 = 1.0 - (1.0 - alpha) ** (1.0 / 3.0)
    rows, bad = [], []
    for (g, kind) in sorted(n):
        if g == "pixel_gross":
            nominal, exact = None, False   # a fraction rule with its own fixed limit
        else:
            nominal = a3 if kind == "grey" else alpha
            if g == "variance":
                nominal *= 2.0
            exact = g in EXACT_GATES and kind == "grey"
        c, m = counts[(g, kind)], n[(g, kind)]
        lo, hi = binom_band(m, nominal) if nominal else (0, m)
        ok = c <= hi and (c >= lo or not exact)
        rows.append({"gate": g, "scenes": kind, "trials": m, "false_alarms": c, "rate": c / m,
                     "nominal": nominal, "exact_test": exact, "band99": [lo, hi], "ok": ok})
        if not ok:
            bad.append("%s (%s)" % (g, kind))
    out = {"alpha": alpha, "per_class": per, "resolution": list(RES), "shadow_rays": RAYS,
           "replicates_or_batch": K, "scenes": SCENES, "gates": rows, "per_class_failures": per_class,
           "errors": errors, "seconds": seconds}
    with open(os.path.join(args.work, "false_alarms.json"), "w") as f:
        json.dump(out, f, indent=2)
    md = ["| gate | scenes | comparisons | false alarms | rate | nominal | binomial 99 % band | |",
          "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        nom = "-" if r["nominal"] is None else ("%.4f" % r["nominal"]) + ("" if r["exact_test"] else " (at most)")
        md.append("| %s | %s | %d | %d | %.4f | %s | %d-%d | %s |" % (
            r["gate"], r["scenes"], r["trials"], r["false_alarms"], r["rate"], nom,
            r["band99"][0], r["band99"][1], "ok" if r["ok"] else "OUT"))
    with open(os.path.join(args.work, "false_alarms.md"), "w") as f:
        f.write("\n".join(md) + "\n")
    print("\n".join(md))
    print("%d comparisons, %d errors, %.0f s" % (sum(per for _ in per_class), len(errors), seconds))
    for e in errors[:5]:
        print("error: " + e)
    if bad or errors:
        print("FAIL: " + ", ".join(bad + (["%d errors" % len(errors)] if errors else [])))
        return 1
    print("PASS")
    return 0


if __name__ == "__main__":
    sys.exit(main())
