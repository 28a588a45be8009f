#!/usr/bin/python3
"""cycles_test.py - ctest driver of the Blender Cycles peer (labels cycles, cycles-full; docs/cycles.md).

  cycles_test.py export --bin DIR --work DIR
      No Blender: the exported script's scene (PN_SCENE) for every light type, read back and
      checked against the scene's geometry: lamp shape, size, frame and energy = 4 A L; emissive
      meshes' vertices, faces, one-sidedness and radiance; the camera; the planted power scale;
      and the refusal of what Cycles cannot express (exit 2, one line naming the reason).
  cycles_test.py cli --bin DIR --work DIR
      Command-line contracts of penumbra export-cycles and cycles; a missing Blender is one line
      naming the Debian package.
  cycles_test.py emitters --bin DIR --work DIR --scene S.json
      Camera-visible emitters of radiance 1 read exactly what the exact reference reads (1 on
      their front sides, 0 from behind): colour management, film exposure, lamp units, pixel
      centres.
  cycles_test.py validate --bin DIR --work DIR --scene S.json --res N
      penumbra validate --peers cycles passes on the scene, and fails naming Cycles with a
      planted 1 % lamp-power error.
  cycles_test.py case --bin DIR --work DIR --scene S.json --res N --spp N [--batch K] [--seed S]
                      [--plant F] [--expect-fail GATE[,GATE]]
      K Cycles renders (one Blender process) gated against the analytic reference with batch
      means. With --plant F (every lamp's power x F) passes only when the gates catch it; with
      --expect-fail alone (a documented finding) only while those gates fail.

Exit 77 (skip) when Blender is missing, except with CI=true: then a failure.
"""
import argparse
import os
import shutil
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
SRC = os.path.join(HERE, "..", "..")
sys.path.insert(0, os.path.join(SRC, "tools", "cycles"))
import cyc_pipeline as P  # noqa: E402
sys.path.insert(0, os.path.join(HERE, "..", "povray"))
from pov_test import check, expect  # noqa: E402  (the POV-Ray tests' one-line-error checks)

SCENES = os.path.join(SRC, "scenes")


def close(a, b, tol=1e-12):
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(close(x, y, tol) for x, y in zip(a, b))
    return abs(a - b) <= tol * max(1.0, abs(a), abs(b))


def sub(a, b):
    return [x - y for x, y in zip(a, b)]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def norm(a):
    return sum(x * x for x in a) ** 0.5


# ---- the exporter, no Blender ---------------------------------------------------------------

def cmd_export(a):
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    c = []
    py = os.path.join(a.work, "x.py")
    # rectangle lamp: soft_shadow's light, origin (-0.5,-0.5,2), e1 (0,1,0), e2 (1,0,0), L 20
    d = P.exported_scene(a.bin, os.path.join(SCENES, "soft_shadow.json"), py)
    lamp = d["lamps"][0]
    check("soft_shadow: one RECTANGLE lamp, no emissive mesh, 2 meshes",
          len(d["lamps"]) == 1 and lamp["shape"] == "RECTANGLE" and len(d["meshes"]) == 2, c)
    check("rectangle size 1 x 1, energy 4 A L = 80, colour white",
          close([lamp["size_x"], lamp["size_y"], lamp["energy"]], [1, 1, 80]) and close(lamp["color"], [1, 1, 1]), c)
    f = lamp["frame"]
    check("rectangle centre (0,0,2), local x along edge1, local -z along edge1 x edge2 (down)",
          close(f["origin"], [0, 0, 2]) and close(f["x"], [0, 1, 0]) and close(f["z"], [0, 0, 1]), c)
    check("rectangle frame right-handed (y = z x x)", close(f["y"], cross(f["z"], f["x"])), c)
    g = d["meshes"][0]
    check("ground: quad as two triangles in edge order, material 0",
          close(g["vertices"], [[-2, -2, 0], [2, -2, 0], [2, 2, 0], [-2, 2, 0]]) and g["faces"] == [[0, 1, 2], [0, 2, 3]]
          and g["material"] == 0 and g["visible_to_camera"], c)
    check("occluder hidden from the camera", d["meshes"][1]["visible_to_camera"] is False, c)
    cam = d["camera"]
    check("orthographic camera: ORTHO, scale 4, at the eye, looking down -z, up +y",
          cam["type"] == "ORTHO" and close(cam["ortho_scale"], 4) and close(cam["frame"]["origin"], [0, 0, 10])
          and close(cam["frame"]["z"], [0, 0, 1]) and close(cam["frame"]["y"], [0, 1, 0]) and close(cam["frame"]["x"], [1, 0, 0]), c)
    st = d["settings"]
    check("script defaults: 64 spp, seed 1, PMJ, no planted scale",
          st["samples"] == 64 and st["seed"] == 1 and st["sampling_pattern"] == "PROGRESSIVE_MULTI_JITTER"
          and st["plant_power_scale"] == 1.0, c)
    with open(py) as fp:
        head = fp.readline()
    check("header line names film and scene hash",
          head.startswith("# penumbra-export-cycles film=128x128 spp=64 seed=1 scene_hash="), c)
    # disk lamp: disk_triangle's light, centre (0,0,2), normal (0,0,-1), R 0.5, L 20
    d = P.exported_scene(a.bin, os.path.join(SCENES, "disk_triangle.json"), py, ["--spp", "16", "--seed", "7"])
    lamp = d["lamps"][0]
    check("disk: DISK lamp of diameter 1, energy 4 (pi R^2) L = 20 pi",
          lamp["shape"] == "DISK" and close([lamp["size_x"], lamp["size_y"]], [1, 1])
          and close(lamp["energy"], 20 * 3.141592653589793), c)
    f = lamp["frame"]
    check("disk: local -z along the normal, x in its plane, at the centre",
          close(f["z"], [0, 0, 1]) and abs(sum(p * q for p, q in zip(f["x"], [0, 0, 1]))) < 1e-12
          and close(norm(f["x"]), 1) and close(f["origin"], [0, 0, 2]), c)
    check("--spp/--seed become the script's defaults", d["settings"]["samples"] == 16 and d["settings"]["seed"] == 7, c)
    # two lights, coloured: colour x energy = 4 A L per channel
    d = P.exported_scene(a.bin, os.path.join(SCENES, "two_lights.json"), py)
    r, k = d["lamps"]
    check("two_lights: rectangle colour (1, 10/14, 6/14), energy 4 x 0.96 x 14",
          close(r["color"], [1, 10 / 14, 6 / 14]) and close(r["energy"], 4 * 0.8 * 1.2 * 14), c)
    check("two_lights: disk colour (25, 45, 140)/140, energy pi d^2 x 140 with d = 0.3",
          close(k["color"], [25 / 140, 45 / 140, 1]) and close(k["energy"], 3.141592653589793 * 0.09 * 140), c)
    nrm = [-0.480581, 0.351209, -0.803551]
    n = norm(nrm)
    check("two_lights: tilted disk faces its normal", close([-x for x in k["frame"]["z"]], [x / n for x in nrm], 1e-9), c)
    # triangle light: emissive one-sided mesh with the light's vertices and radiance
    d = P.exported_scene(a.bin, os.path.join(SCENES, "triangle_square.json"), py)
    em = [m for m in d["meshes"] if "emission" in m]
    check("triangle light: no lamp, one emissive mesh", not d["lamps"] and len(em) == 1, c)
    check("triangle light: its vertices in order (front = (v1-v0) x (v2-v0)), radiance 25, one-sided",
          close(em[0]["vertices"], [[-0.55, -0.45, 2], [0.05, 0.65, 2], [0.6, -0.35, 2]]) and em[0]["faces"] == [[0, 1, 2]]
          and close(em[0]["emission"]["radiance"], [25, 25, 25]) and em[0]["emission"]["two_sided"] is False, c)
    # mesh light: every triangle kept
    d = P.exported_scene(a.bin, os.path.join(SCENES, "blinds.json"), py)
    em = [m for m in d["meshes"] if "emission" in m]
    src = P.load_json(os.path.join(SCENES, "blinds.json"))["lights"][0]
    check("mesh light: positions and indices as in the scene (256 triangles)",
          len(em) == 1 and close(em[0]["vertices"], src["positions"]) and em[0]["faces"] == src["indices"]
          and len(src["indices"]) == 256, c)
    # skewed parallelogram: an emissive mesh of two triangles
    d = P.exported_scene(a.bin, os.path.join(HERE, "calib_skewed.json"), py)
    em = [m for m in d["meshes"] if "emission" in m]
    o, e1, e2 = [-0.6, -0.4, 1], [0.3, 0.9, 0], [0.9, 0, 0]
    quad = [o, [o[i] + e1[i] for i in range(3)], [o[i] + e1[i] + e2[i] for i in range(3)], [o[i] + e2[i] for i in range(3)]]
    check("skewed parallelogram light: emissive mesh o, o+e1, o+e1+e2, o+e2, radiance [10,6,3]",
          not d["lamps"] and len(em) == 1 and close(em[0]["vertices"], quad) and close(em[0]["emission"]["radiance"], [10, 6, 3]), c)
    # perspective camera: Cornell box
    d = P.exported_scene(a.bin, os.path.join(SCENES, "cornell_box.json"), py)
    cs = P.load_json(os.path.join(SCENES, "cornell_box.json"))["camera"]
    fwd = sub(cs["look_at"], cs["eye"])
    fn = norm(fwd)
    check("perspective camera: PERSP, vertical angle = fov_y, looking along look_at - eye",
          d["camera"]["type"] == "PERSP" and close(d["camera"]["angle_y"], cs["fov_y"] * 3.141592653589793 / 180)
          and close([-x for x in d["camera"]["frame"]["z"]], [x / fn for x in fwd], 1e-12), c)
    check("cornell_box: its light is a camera-visible RECTANGLE lamp",
          len(d["lamps"]) == 1 and d["lamps"][0]["visible_to_camera"] is True, c)
    # the planted power error (test only)
    d = P.exported_scene(a.bin, os.path.join(SCENES, "soft_shadow.json"), py, ["--plant-power-scale", "1.01"])
    with open(py) as fp:
        lines = [fp.readline() for _ in range(2)]
    check("--plant-power-scale 1.01: energy 80.8, recorded, and the script says so",
          close(d["lamps"][0]["energy"], 80.8) and d["settings"]["plant_power_scale"] == 1.01
          and "DELIBERATELY WRONG" in lines[1], c)
    d = P.exported_scene(a.bin, os.path.join(SCENES, "triangle_square.json"), py, ["--plant-power-scale", "1.01"])
    em = [m for m in d["meshes"] if "emission" in m]
    check("--plant-power-scale scales emissive meshes too", close(em[0]["emission"]["radiance"], [25.25] * 3), c)
    # --sphere-as-point (not exact, for measuring): a POINT lamp of the sphere's radius, far-field units
    d = P.exported_scene(a.bin, os.path.join(SCENES, "sphere_horizon.json"), py, ["--sphere-as-point"])
    lamp = d["lamps"][0]
    check("--sphere-as-point: POINT lamp, radius 0.5 at (0,0,0.3), energy 4 pi^2 R^2 L = 4 pi^2",
          lamp["type"] == "POINT" and close(lamp["radius"], 0.5) and close(lamp["frame"]["origin"], [0, 0, 0.3])
          and close(lamp["energy"], 4 * 3.141592653589793 ** 2), c)
    # refusals: exit 2, one line, the reason, nothing written
    exp = P.exe(a.bin, "penumbra-export-cycles")
    if os.path.exists(py):
        os.remove(py)
    expect([exp, os.path.join(SCENES, "sphere_horizon.json"), "-o", py], 2,
           "lights[0]: not expressible by Cycles: Cycles 3.4 has no sphere light", c)
    for name, text, needle in [
            ("iso.json", '"emission": "isotropic", ', "lights[0].emission: not expressible by Cycles: isotropic"),
            ("diskshape.json", None, "shapes[1]: not expressible by Cycles: a disk shape"),
            ("aspect.json", None, "camera: not expressible by Cycles: the view's aspect"),
            ("twosided.json", '"two_sided": true, "visible_to_camera": true, ', "a two-sided lamp seen by the camera")]:
        s = P.load_json(os.path.join(SCENES, "soft_shadow.json"))
        if name == "iso.json":
            s["lights"][0]["emission"] = "isotropic"
        elif name == "diskshape.json":
            s["shapes"][1] = {"type": "disk", "center": [0.2, 0, 1], "normal": [0, 0, 1], "radius": 0.2,
                              "material": "occluder"}
        elif name == "aspect.json":
            s["camera"]["width"] = 3
        else:
            s["lights"][0]["two_sided"] = True
            s["lights"][0]["visible_to_camera"] = True
        p = os.path.join(a.work, name)
        with open(p, "w") as fp:
            import json
            json.dump(s, fp)
        expect([exp, p, "-o", py], 2, needle, c)
    check("no script left by the refused exports", not os.path.exists(py), c)
    bad = c.count(False)
    print("%d of %d checks failed%s" % (bad, len(c), "" if bad else " (all ok)"))
    return 1 if bad else 0


# ---- command line -----------------------------------------------------------------------------

def cmd_cli(a):
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    scene = os.path.join(SCENES, "soft_shadow.json")
    exp, cyc = P.exe(a.bin, "penumbra-export-cycles"), P.exe(a.bin, "penumbra-cycles")
    py, exr = os.path.join(a.work, "x.py"), os.path.join(a.work, "x.exr")
    c = []
    expect([exp, scene], 2, "missing -o SCENE.py", c)
    expect([exp, "-o", py], 2, "missing SCENE.json", c)
    expect([exp, scene, "-o", py, "--spp", "0"], 2, "--spp: must be in [1,", c)
    expect([exp, scene, "-o", py, "--pattern", "halton"], 2, "--pattern: unknown value 'halton'", c)
    expect([exp, scene, "-o", py, "--plant-power-scale", "0"], 2, "--plant-power-scale", c)
    expect([exp, scene, "-o", py, "--sp", "4"], 2, "unknown option '--sp'", c)
    expect([exp, "/nonexistent/s.json", "-o", py], 2, "/nonexistent/s.json", c)
    expect([exp, scene, "-o", "/nonexistent/dir/x.py"], 2, "/nonexistent/dir/x.py", c)
    check("no script left by the failed exports", not os.path.exists(py), c)
    expect([cyc, scene], 2, "missing -o OUT.exr", c)
    expect([cyc, scene, "-o", exr, "--batch", "0"], 2, "--batch: must be in [1, 30], got 0", c)
    expect([cyc, scene, "-o", exr, "--threads", "0"], 2, "--threads: must be in [1, 512], got 0", c)
    expect([cyc, os.path.join(SCENES, "sphere_horizon.json"), "-o", exr], 2, "not expressible by Cycles", c)
    expect([cyc, scene, "-o", exr, "--blender", "/nonexistent/blender", "--resolution", "8x8"], 1,
           "cannot run Blender '/nonexistent/blender': not found (install the Debian package blender", c)
    check("no EXR or JSON left by the failed runs", not os.path.exists(exr) and not os.path.exists(exr[:-4] + ".json"), c)
    val = [P.exe(a.bin, "penumbra"), "validate", "soft_shadow", "--out", os.path.join(a.work, "v")]
    expect(val + ["--peers", "cycles,maya"], 2, "--peers: unknown peer 'maya' (one of povray, cycles, or none)", c)
    expect(val + ["--peers", "none,cycles"], 2, "--peers: unknown peer 'none'", c)
    # a missing Blender: these tests skip (77) locally and fail with CI=true; validate --peers cycles
    # is bad input naming the package
    for ci, want in (("", P.SKIP), ("true", 1)):
        env = dict(os.environ, PENUMBRA_BLENDER="/nonexistent/blender", CI=ci)
        p = subprocess.run([sys.executable, os.path.abspath(__file__), "emitters", "--bin", a.bin, "--work",
                            os.path.join(a.work, "nb"), "--scene", os.path.join(HERE, "emitters_seen.json")],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
        check("missing Blender, CI=%r: exit %d (want %d), names the package: %s" % (ci, p.returncode, want, p.stdout.strip()),
              p.returncode == want and "Debian package blender" in p.stdout, c)
    env = dict(os.environ, PENUMBRA_BLENDER="/nonexistent/blender")
    p = subprocess.run(val + ["--peers", "cycles", "--resolution", "8x8", "--estimators", "area", "--patterns",
                              "independent", "--skip", "experiment,convergence", "--quiet"],
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    check("validate --peers cycles without Blender: exit 2, one line naming the package: %s" % p.stderr.strip(),
          p.returncode == 2 and "Debian package blender" in p.stderr and len(p.stderr.strip().splitlines()) == 1, c)
    bad = c.count(False)
    print("%d of %d checks failed%s" % (bad, len(c), "" if bad else " (all ok)"))
    return 1 if bad else 0


# ---- with Blender ---------------------------------------------------------------------------------

def cmd_emitters(a):
    if not P.have_blender():
        return P.missing_blender("cycles_emitters")
    os.makedirs(a.work, exist_ok=True)
    import numpy as np  # noqa: only here: the other commands need the standard library only
    sys.path.insert(0, os.path.join(SRC, "tools", "validate"))
    res = P.load_json(a.scene)["film"]
    res = "%dx%d" % (res["width"], res["height"])
    ref = P.reference(a.bin, a.scene, os.path.join(a.work, "ref.exr"), res)
    exrs, meta = P.cycles_batch(a.bin, a.scene, os.path.join(a.work, "cycles.exr"), 4, 1, 1, res)
    t, r = read_rgb(exrs[0]), read_rgb(ref)
    diff = float(np.max(np.abs(t - r)))
    c = []
    check("reference has emitters (max %.3g) and black (min %.3g)" % (r.max(), r.min()), r.max() == 1.0 and r.min() == 0.0, c)
    check("Cycles reads the reference's values at every pixel: max |diff| %.3g <= 1e-6" % diff, diff <= 1e-6, c)
    check("metadata: Blender version, settings, timing",
          meta["blender_version"].startswith("3.") and meta["cycles_settings"]["cycles.use_denoising"] is False
          and meta["cycles_settings"]["cycles.pixel_filter_type"] == "GAUSSIAN" and meta["process_wall_s"] > 0, c)
    bad = c.count(False)
    print("%d of %d checks failed%s" % (bad, len(c), "" if bad else " (all ok)"))
    return 1 if bad else 0


def read_rgb(path):
    import OpenImageIO as oiio
    inp = oiio.ImageInput.open(path)
    if not inp:
        raise P.StepError("cannot read %s" % path)
    a = inp.read_image(format="float")
    inp.close()
    return a[:, :, :3]


def cmd_case(a):
    if not P.have_blender():
        return P.missing_blender("cycles case %s" % os.path.basename(a.scene))
    name = os.path.splitext(os.path.basename(a.scene))[0]
    extra = ["--plant-power-scale", a.plant] if a.plant else []
    rc, rep, meta = P.case(a.bin, a.scene, os.path.join(a.work, name), a.res, a.spp, a.seed, a.batch, extra)
    b, se, z = P.worst_channel(rep)
    print("%s %dx%d, %d spp x %d seeds: relative bias %+.3e +- %.2e (z %.2f), Blender %.2f s wall, render %.2f s%s"
          % (name, a.res, a.res, a.spp, a.batch, b, se, z, meta["process_wall_s"], meta["render_s"],
             ", PLANTED power x " + a.plant if a.plant else ""))
    for g in rep.get("gates", []):
        print("  %s %-12s %s (limit %s)" % ("PASS" if g["passed"] else "FAIL", g["name"], g["value"], g["limit"]))
    if rc == 2:
        print("compare: bad input: %s" % rep.get("error"))
        return 1
    if not a.plant and not a.expect_fail:
        return 0 if rc == 0 else 1
    want = set(filter(None, (a.expect_fail or "").split(",")))
    failed = set(P.failed_gates(rep))
    if rc == 1 and want <= failed:
        print("ok: %s (failed: %s)" % ("the planted power error is caught" if a.plant else
                                       "the known deviation is still there", ", ".join(sorted(failed))))
        return 0
    print("NOT CAUGHT: expected %s to fail, failed: %s" % (sorted(want), sorted(failed)))
    return 1


def cmd_validate(a):
    """penumbra validate --peers cycles on a scene at 32x32: passes as it is, and fails naming Cycles
    with a planted 1 % lamp-power error (PENUMBRA_CYCLES_PLANT_POWER, test only)."""
    if not P.have_blender():
        return P.missing_blender("cycles_validate")
    c = []
    for plant in (None, "1.01"):
        out = os.path.join(a.work, "plant" if plant else "clean")
        shutil.rmtree(out, ignore_errors=True)
        env = dict(os.environ)
        env.pop("PENUMBRA_CYCLES_PLANT_POWER", None)
        if plant:
            env["PENUMBRA_CYCLES_PLANT_POWER"] = plant
        cmd = [P.exe(a.bin, "penumbra"), "validate", a.scene, "--out", out, "--resolution", "%dx%d" % (a.res, a.res),
               "--estimators", "area", "--patterns", "independent", "--skip", "experiment,convergence",
               "--peers", "cycles", "--jobs", "1", "--threads", "1", "--quiet"]
        p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        print(p.stdout.strip())
        rep = P.load_json(os.path.join(out, "report.json")) if os.path.exists(os.path.join(out, "report.json")) else {}
        rows = [r for r in rep.get("peers", {}).get("table", []) if r["peer"] == "cycles"]
        with open(os.path.join(out, "report.html")) if os.path.exists(os.path.join(out, "report.html")) else open(os.devnull) as f:
            html = f.read()
        if plant:
            check("planted x1.01: validate exits 1 (got %d)" % p.returncode, p.returncode == 1, c)
            check("planted: the failure names cycles", any(f["estimator"] == "cycles" for f in rep.get("failures", [])), c)
            check("planted: the peer row reads about +1 %%: %s" % (rows[0]["relative_bias"] if rows else None),
                  rows and rows[0]["verdict"] == "fail" and abs(rows[0]["relative_bias"] - 0.01) < 0.002, c)
        else:
            check("clean: validate exits 0 (got %d)" % p.returncode, p.returncode == 0, c)
            check("clean: one cycles row, pass, with strip and seconds",
                  len(rows) == 1 and rows[0]["verdict"] == "pass" and rows[0]["strip"] and rows[0]["seconds"] > 0, c)
            check("clean: report.html has the peer table", 'id="peers"' in html, c)
    bad = c.count(False)
    print("%d of %d checks failed%s" % (bad, len(c), "" if bad else " (all ok)"))
    return 1 if bad else 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("what", choices=["export", "cli", "emitters", "case", "validate"])
    ap.add_argument("--bin", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--scene")
    ap.add_argument("--res", type=int, default=32)
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--batch", type=int, default=8)
    ap.add_argument("--plant")
    ap.add_argument("--expect-fail")
    a = ap.parse_args()
    try:
        return {"export": cmd_export, "cli": cmd_cli, "emitters": cmd_emitters, "case": cmd_case,
                "validate": cmd_validate}[a.what](a)
    except P.StepError as e:
        print("step failed: %s" % e)
        return 1


if __name__ == "__main__":
    sys.exit(main())
