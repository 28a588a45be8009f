#!/usr/bin/python3
"""run_tests.py - tests of penumbra-compare, running the real binary on generated images.

usage: run_tests.py SUITE --bin PATH --work DIR [--seeds N] [--first S]
suites: calibration, controls, power, oiio_agreement, bad_input, modes, modes_stat, real (see
each function).
Exit status 0 when every check passed; each failed check prints one line.
"""
import argparse
import json
import math
import os
import re
import subprocess
import sys

import numpy as np
from scipy import stats

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import synth  # noqa: E402

FAILS = []


def check(cond, what):
    if not cond:
        FAILS.append(what)
        print("FAIL:", what)
    return cond


def run(args, binary, work, name):
    """Runs the tool with --json; returns (exit status, report dict or None, stderr)."""
    jpath = os.path.join(work, name + ".json")
    if os.path.exists(jpath):
        os.remove(jpath)
    p = subprocess.run([binary] + args + ["--quiet", "--json", jpath], capture_output=True,
                       text=True, timeout=120)
    rep = json.load(open(jpath)) if os.path.exists(jpath) else None
    return p.returncode, rep, p.stderr


def failed_gates(rep):
    return sorted(g["name"] for g in rep["gates"] if not g["passed"]) if rep else []


# ---------------------------------------------------------------------------------------------
# Calibration: unbiased renders pass at the stated false-alarm rate.
#
# Nominal per-comparison false-alarm rates (two-sided, Sidak-corrected over channels and
# blocks; the three channels here are perfectly correlated copies, which makes Sidak
# conservative, so the expected rates are lower): global 0.01, block_max 0.01, block_chi2
# 0.001, pixel_gross ~0 (under the null the count beyond the Sidak limit is ~0.01 pixels, the
# gate allows 0.25 % of them). Union bound: 0.021 per comparison.
# The full run checks, per gate and scenario, that the number of rejections in N seeds is not
# improbably high for its nominal alpha: P(Binomial(N, alpha) >= k) >= 1e-3, so this check
# itself false-alarms with probability <= 1e-3 per (gate, scenario): <= 0.04 over the 40 pairs
# checked (fixed seeds make every run reproducible).
# The default run (3 seeds) requires every comparison to pass: with the union bound 0.021 per
# comparison, P(any of its 30 fixed comparisons fails) <= 0.47 a priori, so the seeds were
# drawn once and kept, not tuned; a failure there after a change means look at the gates.
NOMINAL = {"global": 0.01, "block_max": 0.01, "block_chi2": 0.001, "pixel_gross": 0.001}
CAL_CASES = [  # (name, scenario, mode, extra args)
    ("smooth", "smooth", "analytic", []),
    ("shadow", "shadow", "analytic", []),
    ("skewed", "skewed", "analytic", []),
    ("shadow-b16", "shadow", "analytic", ["--block", "16"]),
    ("shadow-mc", "shadow", "mc", []),
    ("skewed-mc", "skewed", "mc", []),
    ("shadow-batch", "shadow", "batch", []),
    ("skewed-batch", "skewed", "batch", []),
    ("shadow-64spp", "shadow", "analytic", []),
    ("smooth-wald", "smooth", "analytic", ["--wald"]),
]
# Negative controls: the configurations docs/validate.md warns about, expected to reject most
# unbiased renders (measured over seeds 1000-1019: shadow-wald 16/20, skewed-nopool 20/20). The
# check asks for at least half of the seeds run, far above the ~1 % a calibrated gate gives.
# They justify the defaults, and fail if the generator stops producing the skew the gates must
# survive.
CONTROLS = [
    ("shadow-wald", "shadow", "analytic", ["--wald"]),  # D_b / sqrt(V_b) with V_b from the run
    ("skewed-nopool", "skewed", "analytic", ["--no-pixel-pool"]),  # pixel z from own s^2
]


def calibration_case(binary, work, name, scen, mode, extra, seed):
    spp = 64 if name.endswith("64spp") else 16
    if mode == "analytic":
        rp, tp = synth.write_case(work, name, scen, seed, spp=spp)
        return run(["--mode", "analytic", rp, tp] + extra, binary, work, name)
    if mode == "mc":
        # two independent renders of the same scene: reference seed and test seed differ
        _, m1, v1 = synth.render(scen, seed, spp=spp)
        _, m2, v2 = synth.render(scen, seed + 7919, spp=spp)
        rp, tp = f"{work}/{name}.a.exr", f"{work}/{name}.b.exr"
        synth.write_exr(rp, m1, v1)
        synth.write_exr(tp, m2, v2)
        return run(["--mode", "mc", rp, tp] + extra, binary, work, name)
    # batch means: 8 independent renders, their variance layers ignored
    ref = None
    files = []
    for k in range(8):
        r, m, v = synth.render(scen, seed * 100 + k, spp=spp)
        ref = r
        f = f"{work}/{name}.{k}.exr"
        synth.write_exr(f, m, v)
        files.append(f)
    rp = f"{work}/{name}.ref.exr"
    synth.write_exr(rp, ref)
    return run(["--mode", "analytic", rp, "--test-batch"] + files + extra, binary, work, name)


def selected(cases, a):
    return [c for c in cases if not a.cases or c[0] in a.cases.split(",")]


def suite_controls(a):
    seeds = range(a.first, a.first + a.seeds)
    for name, scen, mode, extra in selected(CONTROLS, a):
        rej = 0
        for seed in seeds:
            rc, rep, err = calibration_case(a.bin, a.work, name, scen, mode, extra, seed)
            check(rc in (0, 1), f"{name} seed {seed}: exit {rc} {err}")
            rej += rc == 1
        print(f"{name:13s} (not calibrated) rejected {rej}/{len(seeds)} unbiased renders")
        check(rej >= 0.5 * len(seeds), f"{name}: only {rej}/{len(seeds)} rejected; the "
              "negative control no longer shows the miscalibration")


def suite_calibration(a):
    seeds = range(a.first, a.first + a.seeds)
    table = []
    for name, scen, mode, extra in selected(CAL_CASES, a):
        counts = {g: 0 for g in NOMINAL}
        nfail = 0
        for seed in seeds:
            rc, rep, err = calibration_case(a.bin, a.work, name, scen, mode, extra, seed)
            if not check(rc in (0, 1) and rep is not None, f"{name} seed {seed}: exit {rc} {err}"):
                continue
            fg = failed_gates(rep)
            nfail += rc == 1
            for g in fg:
                counts[g] += 1
            if a.seeds <= 5:
                check(rc == 0, f"{name} seed {seed}: unbiased render rejected by {fg}")
        n = len(seeds)
        rates = " ".join(f"{g} {counts[g]}/{n}" for g in NOMINAL)
        table.append(f"{name:13s} rejected {nfail:3d}/{n} ({100.0 * nfail / n:5.2f} %): {rates}")
        if a.seeds > 5:
            for g, alpha in NOMINAL.items():
                p = stats.binom.sf(counts[g] - 1, n, alpha)  # P(X >= k)
                check(p >= 1e-3, f"{name}: {g} rejected {counts[g]}/{n}, improbable for alpha "
                      f"{alpha} (P = {p:.2g})")
    print("\n".join(table))


# ---------------------------------------------------------------------------------------------
# Power: planted errors are detected by the gate that should see them.
#   bias    0.5 % global scale                       -> global
#   region  +3 % on a 32x32 square                   -> block_max
#   cosine  missing cos factor, cos(0.5 rho)         -> global, block_chi2
#   warp    +-2 % radial redistribution, zero net    -> block_chi2 (global cannot see it)
POWER = [("bias", ["global"]), ("region", ["block_max"]), ("cosine", ["global", "block_chi2"]),
         ("warp", ["block_chi2"])]


def suite_power(a):
    seeds = range(a.first, a.first + a.seeds)
    table = []
    for scen, spp in (("shadow", 64), ("smooth", 16)):
        if a.cases and scen not in a.cases.split(","):
            continue
        for mut, gates in POWER:
            hit = {g: 0 for g in gates}
            detected = 0
            for seed in seeds:
                name = f"{scen}-{mut}"
                rp, tp = synth.write_case(a.work, name, scen, seed, mutation=mut, spp=spp)
                rc, rep, err = run([rp, tp], a.bin, a.work, name)
                if not check(rep is not None, f"{name} seed {seed}: no report ({err})"):
                    continue
                fg = failed_gates(rep)
                detected += rc == 1
                for g in gates:
                    hit[g] += g in fg
                if a.seeds <= 5:
                    check(rc == 1, f"{name} seed {seed}: not detected (exit {rc})")
                    for g in gates:
                        check(g in fg, f"{name} seed {seed}: gate {g} did not fail ({fg})")
            n = len(seeds)
            rates = " ".join(f"{g} {hit[g]}/{n}" for g in gates)
            table.append(f"{scen:6s} {spp:3d} spp {mut:7s} detected {detected:3d}/{n}: {rates}")
            if a.seeds > 5:
                check(detected >= 0.9 * n, f"{scen} {mut}: power {detected}/{n} < 0.9")
    print("\n".join(table))


# ---------------------------------------------------------------------------------------------
# OpenImageIO agreement: our mean / RMS / max (pixel, channel, values) equal idiff -v's.
def parse_idiff(text):
    num = r"([-+0-9.eE]+|inf|nan)"
    out = {}
    for key, pat in (("mean", r"Mean error = " + num), ("rms", r"RMS error = " + num)):
        m = re.search(pat, text)
        out[key] = float(m.group(1)) if m else None
    m = re.search(r"Max error\s*=\s*" + num + r" @ \((\d+), (\d+)(?:, \d+)?, (\w+)\)\s+values are "
                  r"(.*) vs (.*)", text)
    if m:
        out["max"] = float(m.group(1))
        out["pixel"] = [int(m.group(2)), int(m.group(3))]
        out["channel"] = m.group(4)
        out["a"] = [float(v) for v in m.group(5).split(",")]
        out["b"] = [float(v) for v in m.group(6).split(",")]
    return out


def suite_oiio_agreement(a):
    rng = np.random.default_rng(20240607)
    for k, (w, h, scale) in enumerate([(16, 12, 1.0), (7, 5, 100.0), (32, 3, 1e-3)]):
        ra = rng.random((h, w, 3)) * scale
        rb = ra + rng.normal(0.0, 0.05 * scale, ra.shape)
        pa, pb = f"{a.work}/agree{k}.a.exr", f"{a.work}/agree{k}.b.exr"
        synth.write_exr(pa, ra)
        synth.write_exr(pb, rb)
        p = subprocess.run(["idiff", "-v", pa, pb], capture_output=True, text=True)
        ref = parse_idiff(p.stdout + p.stderr)
        if not check("max" in ref and ref["mean"] is not None, f"case {k}: cannot parse idiff: "
                     f"{p.stdout}"):
            continue
        rc, rep, err = run(["--mode", "golden", pa, pb], a.bin, a.work, f"agree{k}")
        if not check(rep is not None, f"case {k}: no report: {err}"):
            continue
        o = rep["oiio"]

        def close(x, y):  # idiff prints 6 significant digits
            return abs(x - y) <= 1e-5 * abs(y) + 1e-30

        check(close(o["mean_error"], ref["mean"]), f"case {k}: mean {o['mean_error']} vs idiff "
              f"{ref['mean']}")
        check(close(o["rms_error"], ref["rms"]), f"case {k}: RMS {o['rms_error']} vs {ref['rms']}")
        check(close(o["max_error"], ref["max"]), f"case {k}: max {o['max_error']} vs {ref['max']}")
        check(o["max_pixel"] == ref["pixel"] and o["max_channel"] == ref["channel"],
              f"case {k}: max at {o['max_pixel']} {o['max_channel']} vs idiff {ref['pixel']} "
              f"{ref['channel']}")
        c = "RGB".index(ref["channel"])
        check(close(o["max_reference"], ref["a"][c]) and close(o["max_test"], ref["b"][c]),
              f"case {k}: values {o['max_reference']} {o['max_test']} vs idiff {ref['a'][c]} "
              f"{ref['b'][c]}")
        # and the same figures straight from the arrays (float32 as stored)
        fa, fb = ra.astype(np.float32).astype(np.float64), rb.astype(np.float32).astype(np.float64)
        check(close(o["mean_error"], np.abs(fa - fb).mean()), f"case {k}: mean vs numpy")
        check(close(o["rms_error"], math.sqrt(((fa - fb) ** 2).mean())), f"case {k}: RMS vs numpy")
        print(f"case {k} ({w}x{h}): mean {o['mean_error']:.6g} RMS {o['rms_error']:.6g} max "
              f"{o['max_error']:.6g} at {o['max_pixel']} {o['max_channel']}: agrees with idiff")


# ---------------------------------------------------------------------------------------------
# Bad input: each class gets exit status 2 and a one-line message naming the file.
def suite_bad_input(a):
    w = a.work
    ref, mean, var = synth.render("smooth", 1, 32, 24, 8)
    good_r, good_t = f"{w}/good.ref.exr", f"{w}/good.exr"
    synth.write_exr(good_r, ref)
    synth.write_exr(good_t, mean, var)

    def variant(name, rgb, v, channels=None):
        path = f"{w}/{name}.exr"
        synth.write_exr(path, rgb, v, channels)
        return path

    m = mean.copy()
    m[3, 5, 1] = np.nan
    nan_t = variant("nan", m, var)
    m = mean.copy()
    m[0, 0, 0] = np.inf
    m[1, 1, 2] = np.nan
    inf_t = variant("infnan", m, var)
    v = var.copy()
    v[2, 7, 0] = np.inf
    infvar_t = variant("infvar", mean, v)
    v = var.copy()
    v[4, 4, 2] = -1e-6
    v[5, 5, 2] = -2e-6
    negvar_t = variant("negvar", mean, v)
    small_r = f"{w}/small.ref.exr"
    synth.write_exr(small_r, ref[:, :16])
    gray = f"{w}/gray.exr"
    synth.write_exr(gray, mean[:, :, :1], None, ["Y"])
    rgba = f"{w}/rgba.exr"
    synth.write_exr(rgba, np.concatenate([mean, np.ones_like(mean[:, :, :1])], axis=2), None,
                    ["R", "G", "B", "A"])
    novar = f"{w}/novar.exr"
    synth.write_exr(novar, mean)
    halfvar = f"{w}/halfvar.exr"
    synth.write_exr(halfvar, np.concatenate([mean, var[:, :, :2]], axis=2), None,
                    ["R", "G", "B", "variance.R", "variance.G"])
    garbage = f"{w}/garbage.exr"
    with open(garbage, "wb") as f:
        f.write(b"\x76\x2f\x31\x01 this is not an EXR file")
    missing = f"{w}/does-not-exist.exr"
    misnamed = f"{w}/png-bytes.exr"  # a PNG under an .exr name: refused, not read as PNG
    out = synth.oiio.ImageOutput.create("png")
    out.open(misnamed, synth.oiio.ImageSpec(32, 24, 3, "uint8"))
    out.write_image(np.full((24, 32, 3), 128, np.uint8))
    out.close()
    cases = [  # (what, args, file the message must name, words it must contain)
        ("NaN pixel", [good_r, nan_t], nan_t, ["1 NaN", "pixel (5, 3)", "channel G"]),
        ("NaN and Inf", [good_r, inf_t], inf_t, ["1 NaN and 1 Inf"]),
        ("Inf in variance", [good_r, infvar_t], infvar_t, ["variance", "1 Inf"]),
        ("negative variance", [good_r, negvar_t], negvar_t, ["2 negative", "-1e-06"]),
        ("NaN in reference", [nan_t, good_t], nan_t, ["reference", "NaN"]),
        ("different sizes", [small_r, good_t], good_t, ["size 32x24", "16x24"]),
        ("missing file", [good_r, missing], missing, ["no such file"]),
        ("missing reference", [missing, good_t], missing, ["no such file"]),
        ("unreadable file", [good_r, garbage], garbage, ["cannot read"]),
        ("extension names another format", [good_r, misnamed, "--test-var", good_t], misnamed,
         ["is not an OpenEXR file", "read as openexr", "no other reader is tried"]),
        ("no RGB channels", [good_r, gray], gray, ["no R, G, B", "Y"]),
        ("different channels", [good_r, rgba], rgba, ["channels R,G,B,A differ"]),
        ("no variance (analytic)", [good_r, novar], novar, ["no variance", "--test-var"]),
        ("no reference variance (mc)", ["--mode", "mc", good_r, good_t], good_r, ["no variance"]),
        ("incomplete variance layer", [good_r, halfvar], halfvar, ["variance.B"]),
        ("variance file of other size", [good_r, novar, "--test-var", small_r], small_r,
         ["variance image is 16x24"]),
        ("batch too small", [good_r, "--test-batch", good_t, good_t], "--test-batch",
         ["at least 8"]),
        ("bad option value", [good_r, good_t, "--block", "0"], "--block", ["integer"]),
        ("unknown option", [good_r, good_t, "--frobnicate"], "--frobnicate", ["unknown option"]),
        ("one file only", [good_r], "REFERENCE", ["expected"]),
        ("bad bands file", ["--mode", "pov", good_r, good_t, "--bands", garbage], garbage, []),
    ]
    bands = f"{w}/bands-bad-key.json"
    with open(bands, "w") as f:
        json.dump({"p99_rel": 0.05, "p98_rel": 0.1}, f)
    cases.append(("unknown bands key", ["--mode", "pov", good_r, good_t, "--bands", bands], bands,
                  ["bands.p98_rel", "unknown key"]))
    # two halves, so that each ctest test stays a few seconds (each run is a process start
    # of ~0.5 CPU-s: OpenImageIO loads ~260 shared libraries)
    half = (len(cases) + 1) // 2
    if a.cases == "values":
        cases = cases[:half]
    elif a.cases == "layout":
        cases = cases[half:]
    for what, args, names, words in cases:
        rc, rep, err = run(args, a.bin, w, "bad")
        lines = err.strip().splitlines()
        check(rc == 2, f"{what}: exit {rc}, expected 2 ({err.strip()})")
        check(len(lines) == 1, f"{what}: expected a one-line message, got {lines}")
        msg = lines[0] if lines else ""
        check(names in msg, f"{what}: message does not name {names}: {msg}")
        for word in words:
            check(word in msg, f"{what}: message lacks '{word}': {msg}")
        check(rep is not None and rep.get("result") == "bad_input" and rep.get("exit_status") == 2,
              f"{what}: JSON report not marked bad_input: {rep}")
        print(f"{what:30s} exit {rc}: {msg}")
    rc, rep, err = run([good_r, good_t], a.bin, w, "good")
    check(rc == 0, f"the good pair itself: exit {rc} {err}")


# ---------------------------------------------------------------------------------------------
# Modes and outputs: golden, pov (edge mask, mask file, bands file), mc, batch, strip, JSON.
def suite_modes(a):
    """golden and pov modes."""
    w = a.work
    ref, mean, var = synth.render("shadow", 3, 64, 48, 16)
    rp, tp = f"{w}/m.ref.exr", f"{w}/m.exr"
    synth.write_exr(rp, ref)
    synth.write_exr(tp, mean, var)

    # golden: the same pixels pass --exact; one ulp passes the tolerance but not --exact;
    # 1e-4 relative fails both
    ulp = mean.astype(np.float32).copy()
    ulp[10, 10, 1] = np.nextafter(ulp[10, 10, 1], np.float32(2))
    up = f"{w}/ulp.exr"
    synth.write_exr(up, ulp, var)
    off = mean.astype(np.float32).copy()
    off[20, 30, 2] *= np.float32(1 + 1e-4)
    op = f"{w}/off.exr"
    synth.write_exr(op, off, var)
    rc, rep, _ = run(["--mode", "golden", "--exact", tp, tp], a.bin, w, "g1")
    check(rc == 0 and rep["golden"]["bit_diff"] == 0, f"golden exact, same file: exit {rc}")
    rc, rep, _ = run(["--mode", "golden", "--exact", tp, up], a.bin, w, "g2")
    check(rc == 1 and rep["golden"]["bit_diff"] == 1 and failed_gates(rep) == ["golden"],
          f"golden exact, one ulp: exit {rc}")
    rc, rep, _ = run(["--mode", "golden", tp, up], a.bin, w, "g3")
    check(rc == 0 and rep["golden"]["over_tolerance"] == 0, f"golden tolerance, one ulp: exit {rc}")
    rc, rep, _ = run(["--mode", "golden", tp, op], a.bin, w, "g4")
    check(rc == 1 and rep["golden"]["over_tolerance"] == 1 and
          rep["golden"]["worst"]["pixel"] == [30, 20] and rep["golden"]["worst"]["channel"] == "B",
          f"golden tolerance, 1e-4 off at (30, 20) B: exit {rc} {rep.get('golden')}")
    vv = var.copy()
    vv[1, 60, 0] *= 2  # a lit pixel (its variance is not 0)
    vp = f"{w}/vv.exr"
    synth.write_exr(vp, mean, vv)
    rc, rep, _ = run(["--mode", "golden", tp, vp], a.bin, w, "g5")
    check(rc == 1 and failed_gates(rep) == ["golden_variance"], f"golden variance change: {rc}")

    # pov: a hard-edged disk image vs the same shifted by one pixel: fails without the edge
    # mask, passes with it; a 3 % brightness change fails `brightness` and `median_rel`
    yy, xx = np.mgrid[0:64, 0:64]
    base = 0.5 + 0.3 * xx / 64.0

    def disk(cx):
        img = base * (1.0 - 0.8 * ((xx - cx) ** 2 + (yy - 32) ** 2 < 15 ** 2))
        return np.repeat(img[:, :, None], 3, axis=2)

    p0, p1, p2 = f"{w}/pov0.exr", f"{w}/pov1.exr", f"{w}/pov2.exr"
    synth.write_exr(p0, disk(32))
    synth.write_exr(p1, disk(33))
    synth.write_exr(p2, disk(32) * 1.03)
    rc, rep, _ = run(["--mode", "pov", p0, p1, "--edge-px", "0"], a.bin, w, "p1")
    check(rc == 1 and "frac_large" in failed_gates(rep), f"pov shifted, no mask: {rc} "
          f"{failed_gates(rep) if rep else None}")
    rc, rep, _ = run(["--mode", "pov", p0, p1], a.bin, w, "p2")
    check(rc == 0 and rep["pov"]["masked"] > 0, f"pov shifted, edge mask: {rc} "
          f"{failed_gates(rep) if rep else None}")
    rc, rep, _ = run(["--mode", "pov", p0, p2], a.bin, w, "p3")
    check(rc == 1 and failed_gates(rep) == ["brightness", "median_rel"] and
          abs(rep["pov"]["brightness_ratio"] - 1.03) < 1e-6, f"pov 3 % brighter: {rc} "
          f"{failed_gates(rep) if rep else None}")
    rel = np.full(64 * 64, 0.03)
    check(abs(rep["pov"]["median_rel"] - np.percentile(rel, 50)) < 1e-6, "pov median")
    # a mask file covering the ring where the shift differs also passes
    ring = np.abs(np.hypot(xx - 32.5, yy - 32) - 15) < 2.5
    mp = f"{w}/mask.exr"
    synth.write_exr(mp, np.repeat(ring[:, :, None].astype(float), 3, axis=2))
    rc, rep, _ = run(["--mode", "pov", p0, p1, "--mask", mp], a.bin, w, "p4")
    check(rc == 0 and rep["pov"]["masked"] == int(ring.sum()), f"pov mask file: {rc}")
    # a bands file loosens the bands; a command-line option wins over the file
    bp = f"{w}/bands.json"
    with open(bp, "w") as f:
        json.dump({"_comment": "test", "brightness_tol": 0.05, "median_rel": 0.05}, f)
    rc, rep, _ = run(["--mode", "pov", p0, p2, "--bands", bp], a.bin, w, "p5")
    check(rc == 0 and rep["pov"]["bands"]["brightness_tol"] == 0.05, f"pov bands file: {rc}")
    rc, rep, _ = run(["--mode", "pov", "--ratio-tol", "0.02", p0, p2, "--bands", bp], a.bin, w,
                     "p6")
    check(rc == 1 and failed_gates(rep) == ["brightness"], f"pov option over bands file: {rc}")



def suite_modes_stat(a):
    """mc and batch modes, the strip, the JSON and the text report."""
    w = a.work
    ref, mean, var = synth.render("shadow", 3, 64, 48, 16)
    rp, tp = f"{w}/m.ref.exr", f"{w}/m.exr"
    synth.write_exr(rp, ref)
    synth.write_exr(tp, mean, var)

    # mc: two independent renders pass; a 3 % brighter second render fails
    _, m2, v2 = synth.render("shadow", 4, 64, 48, 16)
    t2 = f"{w}/m2.exr"
    synth.write_exr(t2, m2, v2)
    rc, rep, _ = run(["--mode", "mc", tp, t2], a.bin, w, "mc1")
    check(rc == 0 and rep["statistics"]["form"].startswith("two-sample"), f"mc unbiased: {rc}")
    synth.write_exr(t2, m2 * 1.03, v2 * 1.03**2)
    rc, rep, _ = run(["--mode", "mc", tp, t2], a.bin, w, "mc2")
    check(rc == 1 and "global" in failed_gates(rep), f"mc 3 % bias: {rc}")

    # batch means: 8 renders pass; the same 8 renders 2 % brighter fail globally
    files, biased = [], []
    for k in range(8):
        _, mk, vk = synth.render("shadow", 50 + k, 64, 48, 16)
        files.append(f"{w}/batch{k}.exr")
        biased.append(f"{w}/batchb{k}.exr")
        synth.write_exr(files[-1], mk, vk)
        synth.write_exr(biased[-1], mk * 1.02, vk)
    rc, rep, _ = run([rp, "--test-batch"] + files, a.bin, w, "b1")
    check(rc == 0 and rep["statistics"]["batch"] == 8, f"batch unbiased: {rc} "
          f"{failed_gates(rep) if rep else None}")
    rc, rep, _ = run([rp, "--test-batch"] + biased, a.bin, w, "b2")
    check(rc == 1 and "global" in failed_gates(rep), f"batch 2 % bias: {rc}")
    # a fixed pattern (the same noise in every render, as with a shared QMC pattern): the
    # variance layers claim independence, the batch sees none - its spread is zero, so any
    # difference from the reference is a deterministic mismatch
    for k in range(8):
        synth.write_exr(files[k], mean, var)
    rc, rep, _ = run([rp, "--test-batch"] + files, a.bin, w, "b3")
    check(rc == 1, f"batch of identical renders: {rc}")

    # strip and JSON: the PNG appears (4 panels), no temp files are left, JSON has the fields
    sp = f"{w}/strip.png"
    if os.path.exists(sp):
        os.remove(sp)
    rc, rep, _ = run([rp, tp, "--strip", sp], a.bin, w, "s1")
    import OpenImageIO as oiio
    img = oiio.ImageInput.open(sp)
    check(img is not None and img.spec().width >= 4 * 256 and img.spec().nchannels == 3,
          "strip: not a 4-panel RGB PNG")
    if img:
        px = img.read_image("float")
        img.close()
        check(float(np.std(px)) > 0.05, "strip: looks blank")
    check(not [f for f in os.listdir(w) if ".tmp." in f], "temp files left behind")
    for key in ("oiio", "relmse", "smape", "statistics", "gates", "nan_inf", "result"):
        check(key in rep, f"JSON lacks '{key}'")
    s = rep["statistics"]
    for key in ("chi2_over_m", "worst_block", "pixels", "limits", "channels"):
        check(key in s, f"JSON statistics lacks '{key}'")
    check(rep["relmse"]["eps"] == 0.01 and rep["smape"]["eps"] == 0.01, "eps not stated")
    sp2, tnv = f"{w}/strip-pov.png", f"{w}/m-novar.exr"
    synth.write_exr(tnv, mean)  # no variance: the 4th panel is the relative error
    rc, rep, _ = run(["--mode", "pov", rp, tnv, "--strip", sp2], a.bin, w, "s2")
    check(os.path.exists(sp2), "pov strip (relative-error panel) not written")
    # text report on stdout names every gate and the result
    p = subprocess.run([a.bin, rp, tp], capture_output=True, text=True)
    for word in ("OpenImageIO", "relMSE", "SMAPE", "worst block", "global", "block_max",
                 "block_chi2", "pixel_gross", "result: PASS"):
        check(word in p.stdout, f"text report lacks '{word}'")
    print(p.stdout)


# ---------------------------------------------------------------------------------------------
# Real renders (`penumbra render`, canonical scenes): no analytic reference needed, the mc
# form compares two renders. Unbiased pairs pass; the renderer's planted bugs (--disk-warp
# naive, r = R U; --triangle-warp naive) are caught by the block gates; the same seed with 1
# or 2 threads is bit-identical; a fixed (shared) stratified pattern passes through batch means.
def suite_real(a):
    w = a.work
    scenes = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scenes")

    def render(scene, out, *args):
        p = subprocess.run([a.penumbra, "render", os.path.join(scenes, scene + ".json"), "-o",
                            f"{w}/{out}.exr", "--quiet"] + list(args), capture_output=True,
                           text=True, timeout=300)
        check(p.returncode == 0, f"render {scene} {args}: exit {p.returncode} {p.stderr.strip()}")
        return f"{w}/{out}.exr"

    ind = ["--pattern", "independent"]
    d1 = render("disk_triangle", "d1", "--seed", "1", "--threads", "2", *ind)
    d2 = render("disk_triangle", "d2", "--seed", "2", *ind)
    dn = render("disk_triangle", "dn", "--seed", "2", "--disk-warp", "naive", *ind)
    t1 = render("triangle_square", "t1", "--seed", "1", *ind)
    tn = render("triangle_square", "tn", "--seed", "2", "--triangle-warp", "naive", *ind)
    d1t = render("disk_triangle", "d1t", "--seed", "1", "--threads", "1", *ind)
    rc, rep, err = run(["--mode", "mc", d1, d2], a.bin, w, "r1")
    check(rc == 0, f"disk_triangle, two seeds: exit {rc} {failed_gates(rep)} {err}")
    rc, rep, err = run(["--mode", "mc", d1, dn], a.bin, w, "r2")
    fg = failed_gates(rep)
    check(rc == 1 and "block_max" in fg and "block_chi2" in fg,
          f"disk_triangle, naive disk warp: exit {rc} {fg} {err}")
    print(f"naive disk warp: failed {fg}; worst block z "
          f"{rep['statistics']['worst_block']['z'] if rep else None}")
    p = subprocess.run([a.penumbra, "compare", "--mode", "mc", d1, dn, "--quiet"])
    check(p.returncode == 1, f"`penumbra compare` (exec of penumbra-compare): exit {p.returncode}")
    rc, rep, err = run(["--mode", "mc", t1, tn], a.bin, w, "r3")
    fg = failed_gates(rep)
    check(rc == 1 and "block_max" in fg, f"triangle_square, naive triangle warp: {rc} {fg} {err}")
    print(f"naive triangle warp: failed {fg}")
    rc, rep, err = run(["--mode", "golden", "--exact", d1, d1t], a.bin, w, "r4")
    check(rc == 0, f"same seed, 2 vs 1 threads: not bit-exact ({rc} {err})")
    batch = [render("disk_triangle", f"fix{k}", "--seed", str(11 + k), "--fixed-pattern",
                    "--pattern", "stratified") for k in range(8)]
    rc, rep, err = run(["--mode", "mc", d1, "--test-batch"] + batch, a.bin, w, "r5")
    check(rc == 0, f"fixed stratified pattern, batch of 8 vs independent render: {rc} "
          f"{failed_gates(rep)} {err}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("suite")
    ap.add_argument("--bin", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--first", type=int, default=1)
    ap.add_argument("--cases", default="", help="comma-separated case names (default: all)")
    ap.add_argument("--penumbra", help="the penumbra CLI (suite real)")
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    globals()["suite_" + a.suite](a)
    if FAILS:
        print(f"{len(FAILS)} check(s) failed")
        return 1
    print("all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
