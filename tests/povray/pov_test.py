#!/usr/bin/python3
"""pov_test.py - ctest driver of the POV-Ray cross-check (label povray; docs/povray.md).

  pov_test.py case  --bin DIR --work DIR --scene S.json --form spotgrid|native|native-lambertian
                    [--plant ITEMS --expect-fail GATE[,GATE]]
      Runs the comparison of tools/povray/pov_pipeline.py with the bands and the configuration
      (_test) stored in tools/povray/bands/S.<form>.bands.json. Passes when penumbra compare
      passes; with --plant (a deliberately wrong export) passes only when compare fails and at
      least the listed gates fail: the bands catch that mistake.
  pov_test.py claim --bin DIR --work DIR --res R --grid N --max-brightness B --max-median M S...
      The stated accuracy of the spotgrid form (~1e-3 relative at N = 64 away from edges), with
      one threshold for every scene (label povray-full).
  pov_test.py cli   --bin DIR --work DIR
      The command-line contracts of penumbra export-pov, pov and pov-mask: bad input is exit 2
      with one line naming the problem, POV-Ray failures exit 1, nothing half-written is left.

Exit 77 (ctest SKIP_RETURN_CODE) when POV-Ray is not installed: skipped, never a silent pass;
with CI=true a failure (tests/support/pn_skip.py).
"""
import argparse
import os
import shutil
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "tools", "povray"))
import pov_pipeline as P  # noqa: E402
sys.path.insert(0, os.path.join(HERE, "..", "support"))
import pn_skip  # noqa: E402

SKIP = pn_skip.SKIP


def have_povray():
    return shutil.which(os.environ.get("PENUMBRA_POVRAY") or "povray") is not None and not pn_skip.hidden("povray")


def show(tag, rep):
    f = P.figures(rep)
    print("%s: brightness %.6f, median %.3g, p99 %.3g, max %.3g, > large %.4f, %d px compared, %d masked"
          % (tag, f["brightness"], f["median"], f["p99"], f["max"], f["frac_large"], f["compared"],
             f["masked"]))
    for g in rep["gates"]:
        print("  %s %-12s %.6g (limit %.6g)" % ("PASS" if g["passed"] else "FAIL", g["name"], g["value"],
                                               g["limit"]))


def cmd_case(a):
    if not have_povray():
        return pn_skip.missing("pov_test.py %s" % sys.argv[1], "povray (Debian package povray)")
    bands = P.bands_path(a.scene, a.form)
    cfg = P.test_config(bands)
    work = os.path.join(a.work, os.path.splitext(os.path.basename(a.scene))[0] + "_" + a.form)
    if a.form == "spotgrid":
        rc, rep, meta = P.spotgrid_case(a.bin, a.scene, work, cfg["resolution"], cfg["grid"], bands=bands,
                                        plant=a.plant)
    elif a.form == "native":
        rc, rep, meta, counts, _ = P.native_case(a.bin, a.scene, work, cfg["resolution"], cfg["grid"],
                                                 cfg["spp"], cfg["shadow_rays"], bands=bands, plant=a.plant)
        print("mask: %s" % counts)
    else:
        rc, rep, meta, counts = P.native_lambertian_case(a.bin, a.scene, work, cfg["resolution"], cfg["grid"],
                                                         bands=bands, plant=a.plant)
        print("mask: %s" % counts)
    print("%s %s, %dx%d, grid %d: POV-Ray %.2f s wall%s" % (os.path.basename(a.scene), a.form, cfg["resolution"],
                                                           cfg["resolution"], cfg["grid"], meta["wall_s"],
                                                           ", PLANTED " + a.plant if a.plant else ""))
    show("figures", rep)
    if not a.plant:
        return 0 if rc == 0 else 1
    want = set(filter(None, (a.expect_fail or "").split(",")))
    failed = set(P.failed_gates(rep))
    if rc == 1 and want <= failed:
        print("ok: the planted bias is caught (failed: %s)" % ", ".join(sorted(failed)))
        return 0
    print("NOT CAUGHT: expected %s to fail, failed: %s" % (sorted(want), sorted(failed)))
    return 1


def cmd_claim(a):
    if not have_povray():
        return pn_skip.missing("pov_test.py %s" % sys.argv[1], "povray (Debian package povray)")
    bad = 0
    for scene in a.scenes:
        name = os.path.splitext(os.path.basename(scene))[0]
        # compare's default bands would fail the wide penumbra tails; only the claim is gated here.
        rc, rep, meta = P.spotgrid_case(a.bin, scene, os.path.join(a.work, name), a.res, a.grid)
        f = P.figures(rep)
        if f["median"] is None or "coverage" in P.failed_gates(rep):  # (nearly) all masked: no evidence
            bad += 1
            print("FAIL %-18s too few pixels compared (%d, %d masked)" % (name, f["compared"], f["masked"]))
            continue
        ok = abs(f["brightness"] - 1) <= a.max_brightness and f["median"] <= a.max_median
        bad += not ok
        print("%s %-18s brightness %.6f median %.3g p99 %.3g, %d px (POV-Ray %.1f s)"
              % ("PASS" if ok else "FAIL", name, f["brightness"], f["median"], f["p99"], f["compared"],
                 meta["wall_s"]))
    return 1 if bad else 0


# ---- command-line contracts ----------------------------------------------------------------

def expect(cmd, status, needle, checks):
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    err = p.stderr.strip()
    ok = p.returncode == status and needle in err and (status == 0 or len(err.splitlines()) == 1)
    checks.append(ok)
    print("%s exit %d (want %d): %s" % ("ok  " if ok else "FAIL", p.returncode, status, err or "(no message)"))
    return p


def check(what, ok, checks):
    checks.append(ok)
    print("%s %s" % ("ok  " if ok else "FAIL", what))


def cmd_cli(a):
    shutil.rmtree(a.work, ignore_errors=True)  # "nothing left behind" must see a fresh directory
    os.makedirs(a.work)
    scene = os.path.join(HERE, "..", "..", "scenes", "soft_shadow.json")
    exp, pov, mask = (P.exe(a.bin, n) for n in ("penumbra-export-pov", "penumbra-pov", "penumbra-pov-mask"))
    out = os.path.join(a.work, "x.pov")
    c = []
    expect([exp, scene], 2, "missing -o SCENE.pov", c)
    expect([exp, "-o", out], 2, "missing SCENE.json", c)
    expect([exp, scene, "-o", out, "--form", "nativ"], 2, "--form: unknown value 'nativ'", c)
    expect([exp, scene, "-o", out, "--grid", "0"], 2, "--grid: must be in [1, 2048], got 0", c)
    expect([exp, scene, "-o", out, "--form", "native", "--grid", "1"], 2, "native area_light size must be in [2, 257]", c)
    expect([exp, scene, "-o", out, "--gri", "4"], 2, "unknown option '--gri'", c)
    expect([exp, scene, "-o", out, "--resolution", "64"], 2, "--resolution: expected WxH, got '64'", c)
    expect([exp, scene, "-o", out, "--plant-bias", "scale=-1"], 2, "scale=F needs F > 0", c)
    expect([exp, scene, "-o", out, "--grid"], 2, "option '--grid' needs a value", c)
    expect([exp, "/nonexistent/s.json", "-o", out], 2, "/nonexistent/s.json", c)
    expect([exp, scene, "-o", "/nonexistent/dir/x.pov"], 2, "/nonexistent/dir/x.pov", c)
    check("no .pov left by the failed exports", not os.path.exists(out), c)
    expect([exp, scene, "-o", out, "--grid", "3"], 0, "", c)
    with open(out) as f:
        check("header line", f.readline().startswith("// penumbra-export-pov form=spotgrid grid=3 film=128x128"), c)
    exr = os.path.join(a.work, "x.exr")
    expect([pov, scene], 2, "missing -o POV.exr", c)
    expect([pov, out, "-o", exr, "--form", "native"], 2, "apply to a SCENE.json only", c)
    expect([pov, scene, "-o", exr, "--threads", "0"], 2, "--threads: must be in [1, 512], got 0", c)
    expect([pov, scene, "-o", exr, "--povray", "/nonexistent/povray", "--grid", "2", "--resolution", "8x8"], 1,
           "cannot run /nonexistent/povray", c)
    headless = os.path.join(a.work, "headless.pov")
    with open(headless, "w") as f:
        f.write("#version 3.7;\ncamera { location <0, 0, -1> }\n")
    expect([pov, headless, "-o", exr], 2, "no film size in its first line", c)
    broken = os.path.join(a.work, "broken.pov")
    with open(broken, "w") as f:
        f.write("// penumbra-export-pov form=spotgrid grid=1 film=8x8 scene_hash=0\n#version 3.7;\nsphere { <0,0,0> }\n")
    if have_povray():
        expect([pov, broken, "-o", exr], 1, "failed (exit", c)
    check("no .exr left by the failed runs", not os.path.exists(exr), c)
    expect([mask, scene], 2, "expected SCENE.json and -o MASK.exr", c)
    expect([mask, scene, "-o", exr, "--dilate", "-1"], 2, "--dilate: must be in [0, 64], got -1", c)
    bad = c.count(False)
    print("%d of %d checks failed%s" % (bad, len(c), "" if bad else " (all ok)"))
    if not bad and not have_povray():  # the POV-Ray failure check did not run
        return pn_skip.missing("pov_test.py cli", "povray (Debian package povray)")
    return 1 if bad else 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("what", choices=["case", "claim", "cli"])
    ap.add_argument("--bin", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--scene")
    ap.add_argument("--form", choices=P.FORMS)
    ap.add_argument("--plant")
    ap.add_argument("--expect-fail")
    ap.add_argument("--res", type=int, default=128)
    ap.add_argument("--grid", type=int, default=64)
    ap.add_argument("--max-brightness", type=float, default=1e-3)
    ap.add_argument("--max-median", type=float, default=1e-3)
    ap.add_argument("scenes", nargs="*")
    a = ap.parse_intermixed_args()  # the scenes follow the options
    try:
        return {"case": cmd_case, "claim": cmd_claim, "cli": cmd_cli}[a.what](a)
    except P.StepError as e:
        print("step failed: %s" % e)
        return 1


if __name__ == "__main__":
    sys.exit(main())
