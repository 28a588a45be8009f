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

Counted per gate: how many comparisons it failed. Reported with the binomial 99 % band of the
nominal rate for that many trials. global, block_max and block_chi2 are exact tests at their
alpha (Sidak over channels or blocks), so each rate should sit inside the band; the variance gate
fails only when mean z_b^2 is outside [0.8, 1.25] AND improbable at alpha, and blocks scored by the
exact Poisson tail are conservative, so their rate may sit below the band (never above).
Writes WORKDIR/false_alarms.json and WORKDIR/false_alarms.md; exit 1 when a rate is above its
band's upper end (or a calibrated gate below its lower end), 2 on bad usage.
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
    args = ap.parse_args()
    os.makedirs(os.path.join(args.work, "r"), exist_ok=True)
    t0 = time.time()
    refs = {}
    for name in sorted(set(SCENES.values())):
        exr = os.path.join(args.work, "ref_%s.exr" % name)
        cls = os.path.join(args.work, "ref_%s.classes.exr" % name)
        if not (os.path.exists(exr) and os.path.exists(cls)):
            rc, err = sh([os.path.join(args.bindir, "penumbra"), "reference",
                          os.path.join(args.src, "scenes", name + ".json"), "-o", exr, "--classes", cls,
                          "--resolution", "%dx%d" % RES, "--quiet"])
            if rc:
                sys.exit("reference %s failed: %s" % (name, err.strip()))
        refs[name] = {"exr": exr, "classes": cls}
    trials = [(e, p, s) for e in ESTIMATORS for p in PATTERNS for s in range(1, args.per_class + 1)]
    counts, n, per_class, errors = {}, {}, {}, []
    with cf.ThreadPoolExecutor(args.jobs) as ex:
        futs = [ex.submit(one, args, e, p, s, refs[SCENES[e]]) for e, p, s in trials]
        for (e, p, s), f in zip(trials, futs):
            tag, gates, err = f.result()
            if gates is None:
                errors.append("%s: %s" % (tag, (err or "").strip().splitlines()[-1:]))
                continue
            for g, ok in gates.items():
                n[g] = n.get(g, 0) + 1
                counts[g] = counts.get(g, 0) + (0 if ok else 1)
                pc = per_class.setdefault("%s/%s" % (e, p), {})
                pc[g] = pc.get(g, 0) + (0 if ok else 1)
    rows, bad = [], []
    for g in sorted(n):
        lo, hi = binom_band(n[g], args.alpha)
        rate = counts[g] / n[g]
        exact = g in EXACT_GATES
        ok = counts[g] <= hi and (counts[g] >= lo or not exact)
        if g == "pixel_gross":  # a fraction rule with its own fixed limit, not an alpha-level test
            ok = True
        rows.append({"gate": g, "trials": n[g], "false_alarms": counts[g], "rate": rate,
                     "nominal": args.alpha, "band99": [lo, hi], "exact_test": exact, "ok": ok})
        if not ok:
            bad.append(g)
    out = {"alpha": args.alpha, "per_class": args.per_class, "resolution": list(RES), "shadow_rays": RAYS,
           "replicates_or_batch": K, "scenes": SCENES, "gates": rows, "per_class_failures": per_class,
           "errors": errors, "seconds": time.time() - t0}
    with open(os.path.join(args.work, "false_alarms.json"), "w") as f:
        json.dump(out, f, indent=2)
    md = ["| gate | comparisons | false alarms | rate | nominal | binomial 99 % band | |",
          "|---|---|---|---|---|---|---|"]
    for r in rows:
        md.append("| %s | %d | %d | %.4f | %.3g%s | %d-%d | %s |" % (
            r["gate"], r["trials"], r["false_alarms"], r["rate"], r["nominal"],
            "" if r["exact_test"] else " (at most)", r["band99"][0], r["band99"][1],
            "ok" if r["ok"] else "OUT"))
    with open(os.path.join(args.work, "false_alarms.md"), "w") as f:
        f.write("\n".join(md) + "\n")
    print("\n".join(md))
    print("%d comparisons, %d errors, %.0f s" % (len(trials), len(errors), out["seconds"]))
    for e in errors[:5]:
        print("error: " + e)
    if bad or errors:
        print("FAIL: " + ", ".join(bad + (["%d errors" % len(errors)] if errors else [])))
        return 1
    print("PASS")
    return 0


if __name__ == "__main__":
    sys.exit(main())
