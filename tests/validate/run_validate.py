#!/usr/bin/python3
"""run_validate.py - ctest cases for `penumbra validate` (tests/cmake/validate.cmake).

usage: run_validate.py BINDIR SOURCE_DIR WORKDIR CASE

Cases:
  quick           the quick budget on the soft-shadow scene (what `make check` runs): exit 0, the
                  report is well-formed and schema-valid, the smallest resolvable bias meets
                  0.5 % at 5 sigma, every section (matrix, experiment, convergence) is present.
  planted-scale   PENUMBRA_PLANT_BIAS=scale=1.01 (a 1 % global bias): exit 1, every configuration
                  fails and the summary names soft_shadow, the estimator and the global gate.
  planted-region  region=1.03 (+3 % where x > 0): exit 1, a block gate fails in every configuration.
  planted-cos     drop-light-cos (area sampling forgets the emitter cosine): exit 1, the area
                  configurations fail, the solid-angle ones (which never use that cosine) pass.
  external        --image: our render passes (exit 0), a copy scaled by 1.01 fails (exit 1); the
                  same two without their variance layer go through the documented fallback.
  bad-input       unknown scene, bad option values, --image without --scene: exit 2, one line.
  quick-all       the quick budget on every canonical scene (what .ci/run adds to `make check`):
                  exit 0, every scene and configuration present and passing, 0.5 % resolved.
  offsets         the quick budget on every scene at --seed-offset 1000 and 2000 (label full).
  full-offsets    the full budget on every scene at --seed-offset 0, 1000, ..., 9000: every run
                  passes and resolves 0.5 % (the family-wise 1 % over ten disjoint runs; label
                  full, about ten full runs of CPU).
  inputs          --image refusals: an 8-bit sRGB PNG, a float image of the wrong size (exit 2,
                  one line saying why); the same size accepted with --resolution.
  full            the full budget, every canonical scene (label full).

The planted cases restrict the matrix to area and solid-angle sampling with the independent
and stratified patterns (6 configurations) to stay fast. False-alarm rate: validate splits a
family-wise 1 % over all its gates (Sidak, docs/validate.md); with the fixed seeds of a run the
outcome is deterministic for a given build.
"""
import json
import os
import shutil
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))


class Fail(Exception):
    pass


def expect(cond, what):
    if not cond:
        raise Fail(what)


def validate(bindir, args, env_extra=None):
    env = dict(os.environ)
    env.pop("PENUMBRA_PLANT_BIAS", None)
    env.update(env_extra or {})
    cmd = [os.path.join(bindir, "penumbra"), "validate"] + args
    print("$ " + " ".join(cmd) + ("  # env %s" % env_extra if env_extra else ""), flush=True)
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    sys.stdout.write(p.stdout)
    if p.returncode not in (0, 1):
        sys.stdout.write(p.stderr)
    return p.returncode, p.stdout, p.stderr


def check_report(src, out):
    p = subprocess.run([sys.executable, os.path.join(HERE, "check_report.py"), out,
                        os.path.join(src, "docs", "report-schema.json")],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    sys.stdout.write(p.stdout)
    expect(p.returncode == 0, "report in %s is not well-formed or not schema-valid" % out)
    with open(os.path.join(out, "report.json")) as f:
        return json.load(f)


def fresh(work, name):
    d = os.path.join(work, name)
    if os.path.exists(d):
        shutil.rmtree(d)
    return d


def expect_pass(rc, so, what):
    """A failed run prints its summary's FAIL lines, so a red CI says which gate failed."""
    if rc != 0:
        fails = [l for l in so.splitlines() if l.startswith("FAIL ")]
        raise Fail("%s exited %d:\n  %s" % (what, rc, "\n  ".join(fails) or so[-2000:]))


def canonical(src):
    import glob
    return sorted(os.path.splitext(os.path.basename(p))[0] for p in glob.glob(os.path.join(src, "scenes", "*.json"))
                  if not p.endswith(".bands.json") and not p.endswith("bench_heavy.json"))


def check_all_scenes(src, out, rep):
    names = [s["name"] for s in rep["scenes"]]
    expect(sorted(names) == canonical(src), "scenes %s, expected %s" % (names, canonical(src)))
    for s in rep["scenes"]:
        expect(s["reference"]["status"] == "ok", "%s: no reference" % s["name"])
        expect(len(s["configs"]) == 14, "%s: %d configurations, expected 14" % (s["name"], len(s["configs"])))
        bad = [c["id"] for c in s["configs"] if c["status"] != "pass"]
        expect(not bad, "%s: %s did not pass" % (s["name"], bad))
    expect(rep["resolution"]["meets_target"], "smallest resolvable bias %s > 0.5 %%" % rep["resolution"]["worst"])


def case_quick_all(b, src, work, offsets=(0,)):
    for off in offsets:
        out = fresh(work, "quick-all-%d" % off)
        rc, so, _ = validate(b, ["--budget", "quick", "--out", out, "--quiet", "--seed-offset", str(off),
                                 "--peers", "povray"])  # Cycles: its own tests (label cycles)
        expect_pass(rc, so, "quick validation of every scene at seed offset %d" % off)
        rep = check_report(src, out)
        expect(rep["budget"]["seed_offset"] == off, "seed offset %s recorded, expected %d" % (rep["budget"]["seed_offset"], off))
        check_all_scenes(src, out, rep)
        print("quick, all scenes, seed offset %d: PASS, worst resolvable %.3f %%, %.0f s CPU"
              % (off, 100 * rep["resolution"]["worst"], rep["cpu_seconds"]))


def case_full_offsets(b, src, work):
    for off in range(0, 10000, 1000):
        out = fresh(work, "full-%d" % off)
        rc, so, _ = validate(b, ["--budget", "full", "--out", out, "--quiet", "--seed-offset", str(off),
                                 "--peers", "povray"])
        expect_pass(rc, so, "full validation at seed offset %d" % off)
        rep = check_report(src, out)
        expect(rep["resolution"]["meets_target"], "offset %d: full budget does not resolve 0.5 %%" % off)
        print("full, seed offset %d: PASS, worst resolvable %.3f %%, %.0f s CPU"
              % (off, 100 * rep["resolution"]["worst"], rep["cpu_seconds"]))


def case_inputs(b, src, work):
    """validate --image refuses what a verdict cannot rest on (docs/validate.md)."""
    sys.path.insert(0, os.path.join(os.path.dirname(b), "lib"))
    from pnvalidate import images
    import numpy as np
    import OpenImageIO as oiio
    d = fresh(work, "inputs")
    os.makedirs(d)
    scene = os.path.join(src, "scenes", "soft_shadow.json")
    exr = os.path.join(d, "r64.exr")
    subprocess.run([os.path.join(b, "penumbra"), "render", scene, "-o", exr, "--shadow-rays", "64",
                    "--pattern", "independent", "--resolution", "64x64", "--png", os.path.join(d, "r64.png"),
                    "--quiet"], check=True)
    # a 32x32 box-filtered copy: another size than the film (128x128), and resampled
    rgb, _ = images.read(exr)
    small = rgb.reshape(32, 2, 32, 2, 3).mean(axis=(1, 3))
    images.write_exr(os.path.join(d, "box32.exr"), small)
    cases = [("r64.png", "8-bit"), ("box32.exr", "is not the scene's film")]
    for name, needle in cases:
        rc, so, se = validate(b, ["--image", os.path.join(d, name), "--scene", scene, "--out", os.path.join(d, "o"), "--quiet"])
        lines = se.strip().splitlines()
        expect(rc == 2, "--image %s: exit %d, expected 2" % (name, rc))
        expect(len(lines) == 1 and needle in lines[0] and name in lines[0],
               "--image %s: stderr is not one line naming the file and %r: %r" % (name, needle, se))
    # the right size given explicitly is accepted (and the unresampled render passes)
    rc, so, se = validate(b, ["--image", exr, "--scene", scene, "--resolution", "64x64", "--out", os.path.join(d, "o64"), "--quiet"])
    expect_pass(rc, so, "--image r64.exr --resolution 64x64")
    # a 16-bit integer TIFF is refused too
    buf = oiio.ImageBuf(oiio.ImageSpec(64, 64, 3, oiio.UINT16))
    buf.set_pixels(oiio.ROI(0, 64, 0, 64, 0, 1, 0, 3), np.clip(rgb / rgb.max(), 0, 1).astype(np.float32))
    tif = os.path.join(d, "r64.tif")
    buf.write(tif)
    rc, so, se = validate(b, ["--image", tif, "--scene", scene, "--resolution", "64x64", "--out", os.path.join(d, "o16"), "--quiet"])
    expect(rc == 2 and "integer" in se, "--image r64.tif (uint16): exit %d: %r" % (rc, se))


def case_quick(b, src, work):
    out = fresh(work, "quick")
    rc, so, _ = validate(b, ["soft_shadow", "--budget", "quick", "--out", out, "--quiet"])
    expect_pass(rc, so, "quick validation of the correct renderer")
    expect("result: PASS" in so, "summary does not say PASS")
    rep = check_report(src, out)
    expect(rep["result"] == "pass" and rep["exit_status"] == 0, "report.json result is not pass")
    s = rep["scenes"][0]
    expect(s["name"] == "soft_shadow" and len(s["configs"]) >= 10, "matrix incomplete")
    ests = {c["estimator"] for c in s["configs"]}
    expect(ests == {"area", "solid-angle", "hemisphere", "cosine", "mis"}, "estimators missing: %s" % ests)
    expect(all(c["status"] == "pass" for c in s["configs"]), "a configuration did not pass")
    expect(rep["resolution"]["meets_target"] and rep["resolution"]["worst"] <= 0.005,
           "smallest resolvable bias %.4f > 0.5 %%" % rep["resolution"]["worst"])
    expect(rep["experiment"] is not None and len(rep["experiment"]["groups"]) == 4, "experiment missing")
    expect(s["convergence"] is not None, "convergence plots missing")
    # the -1/2 law: independent sampling's fitted slope vs sample count (5 counts, 1..256)
    for se in s["convergence"]["series"]:
        if se["pattern"] == "independent":
            expect(-0.6 < se["slope_samples"] < -0.4, "%s independent slope %.3f is not about -1/2"
                   % (se["estimator"], se["slope_samples"]))


PLANT_ARGS = ["soft_shadow", "--budget", "quick", "--estimators", "area,solid-angle",
              "--patterns", "independent,stratified", "--skip", "experiment,convergence,povray", "--peers", "none",
              "--quiet"]


def failing_lines(so):
    return [l for l in so.splitlines() if l.startswith("FAIL ")]


def case_planted(b, src, work, bias, check):
    out = fresh(work, "planted-" + bias.split("=")[0])
    rc, so, _ = validate(b, PLANT_ARGS + ["--out", out], {"PENUMBRA_PLANT_BIAS": bias})
    expect(rc == 1, "validate with planted bias %s exited %d, expected 1" % (bias, rc))
    rep = check_report(src, out)
    expect(rep["planted_bias"] == bias, "report does not record the planted bias")
    check(rep, failing_lines(so))


def _named(lines, est, gates):
    """A summary line naming scene, estimator and one of the gates."""
    return any(l.startswith("FAIL soft_shadow / %s/" % est) and any(g in l for g in gates) for l in lines)


def check_scale(rep, lines):
    cfgs = rep["scenes"][0]["configs"]
    expect(all(c["status"] == "fail" for c in cfgs), "a configuration passed a 1 % global bias")
    expect(all("global" in c["failed_gates"] for c in cfgs), "the global gate missed a 1 % bias")
    for est in ("area", "solid-angle"):
        expect(_named(lines, est, ["global"]), "summary does not name soft_shadow / %s / global" % est)


def check_region(rep, lines):
    cfgs = rep["scenes"][0]["configs"]
    expect(all(c["status"] == "fail" for c in cfgs), "a configuration passed a 3 % regional bias")
    expect(all({"block_max", "block_chi2"} & set(c["failed_gates"]) for c in cfgs),
           "no block gate caught the regional bias")
    for est in ("area", "solid-angle"):
        expect(_named(lines, est, ["block_max", "block_chi2"]), "summary does not name %s / a block gate" % est)


def check_cos(rep, lines):
    cfgs = rep["scenes"][0]["configs"]
    area = [c for c in cfgs if c["estimator"] == "area"]
    other = [c for c in cfgs if c["estimator"] != "area"]
    expect(area and all(c["status"] == "fail" for c in area), "an area configuration passed without the emitter cosine")
    expect(other and all(c["status"] == "pass" for c in other), "a solid-angle configuration failed (it has no emitter cosine)")
    expect(_named(lines, "area", ["global", "block_max", "block_chi2", "pixel_gross"]), "summary does not name area")
    expect(not any("solid-angle" in l for l in lines), "summary blames solid-angle")


def case_external(b, src, work):
    sys.path.insert(0, os.path.join(os.path.dirname(b), "lib"))
    from pnvalidate import images
    d = fresh(work, "external")
    os.makedirs(d)
    scene = os.path.join(src, "scenes", "soft_shadow.json")
    exr = os.path.join(d, "theirs.exr")
    subprocess.run([os.path.join(b, "penumbra"), "render", scene, "-o", exr, "--spp", "1", "--shadow-rays", "64",
                    "--pattern", "independent", "--seed", "11", "--quiet"], check=True)
    rgb, var = images.read(exr, want_variance=True)
    images.write_exr(os.path.join(d, "scaled.exr"), rgb * 1.01, var * 1.01 ** 2)
    images.write_exr(os.path.join(d, "novar.exr"), rgb)
    images.write_exr(os.path.join(d, "novar_scaled.exr"), rgb * 1.01)
    for name, want, method in (("theirs", 0, "layer"), ("scaled", 1, "layer"),
                               ("novar", 0, "fallback"), ("novar_scaled", 1, "fallback")):
        out = os.path.join(d, "out_" + name)
        rc, so, _ = validate(b, ["--image", os.path.join(d, name + ".exr"), "--scene", scene, "--out", out, "--quiet"])
        expect(rc == want, "--image %s.exr exited %d, expected %d" % (name, rc, want))
        rep = check_report(src, out)
        expect(rep["external"]["method"] == method, "%s: variance method %s" % (name, rep["external"]["method"]))
        if want:
            expect("global" in rep["external"]["checks"][0]["failed_gates"], "%s: global gate did not fail" % name)
            expect(any(l.startswith("FAIL soft_shadow / external") for l in so.splitlines()), "summary names no failure")


def case_bad_input(b, src, work):
    out = os.path.join(work, "bad")
    cases = [(["no_such_scene", "--out", out], "no_such_scene"),
             (["soft_shadow", "--out", out, "--budget", "huge"], "--budget"),
             (["soft_shadow", "--out", out, "--estimators", "area,magic"], "magic"),
             (["soft_shadow", "--out", out, "--jobs", "0"], "--jobs"),
             (["soft_shadow"], "--out"),
             (["--image", "x.exr", "--out", out], "--scene"),
             (["--image", os.path.join(work, "missing.exr"), "--scene", os.path.join(src, "scenes", "soft_shadow.json"),
               "--out", out], "missing.exr"),
             (["soft_shadow", "--out", out, "--bud", "quick"], "--bud")]
    for args, needle in cases:
        rc, so, se = validate(b, args)
        lines = se.strip().splitlines()
        expect(rc == 2, "%s: exit %d, expected 2" % (args, rc))
        expect(len(lines) == 1 and lines[0].startswith("penumbra validate: ") and needle in lines[0],
               "%s: stderr is not one line naming %r: %r" % (args, needle, se))


def case_full(b, src, work):
    out = fresh(work, "full")
    rc, so, _ = validate(b, ["--budget", "full", "--out", out, "--quiet"])
    expect_pass(rc, so, "full validation")
    rep = check_report(src, out)
    import glob
    canon = [p for p in glob.glob(os.path.join(src, "scenes", "*.json"))
             if not p.endswith(".bands.json") and not p.endswith("bench_heavy.json")]
    expect(len(rep["scenes"]) == len(canon), "expected the %d canonical scenes, got %d" % (len(canon), len(rep["scenes"])))
    expect(all(c["status"] == "pass" for s in rep["scenes"] for c in s["configs"]), "a configuration failed")
    expect(rep["resolution"]["meets_target"], "full budget does not resolve 0.5 %")


def main(argv):
    if len(argv) != 5:
        sys.stderr.write(__doc__)
        return 2
    b, src, work, case = argv[1:]
    os.makedirs(work, exist_ok=True)
    cases = {"quick": case_quick, "external": case_external, "bad-input": case_bad_input, "full": case_full,
             "quick-all": case_quick_all, "inputs": case_inputs, "full-offsets": case_full_offsets,
             "offsets": lambda *a: case_quick_all(*a, offsets=(1000, 2000)),
             "planted-scale": lambda *a: case_planted(*a, "scale=1.01", check_scale),
             "planted-region": lambda *a: case_planted(*a, "region=1.03", check_region),
             "planted-cos": lambda *a: case_planted(*a, "drop-light-cos", check_cos)}
    if case not in cases:
        sys.stderr.write("unknown case %s\n" % case)
        return 2
    try:
        cases[case](b, src, work)
    except Fail as e:
        print("FAILED: %s" % e)
        return 1
    print("ok: %s" % case)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
