#!/usr/bin/python3
"""reference_classes.py - `penumbra reference --classes` labels every pixel with a class that
agrees with the exact values and with the scene's geometry.

usage: reference_classes.py BINDIR SOURCE_DIR WORKDIR

Checks, at 64 x 64 (each can fail; none uses the class code's own logic to make its expectation):
  - every canonical scene: umbra, unlit and background pixels have the value 0, lit and penumbra
    pixels a positive value, emitter pixels a light's radiance (cornell_box sees its light);
  - soft_shadow has lit and penumbra pixels and the penumbra ring surrounds the occluder's shadow
    (every penumbra pixel within the light's projection through the occluder's bounding square);
  - soft_shadow without its occluder: every pixel lit;
  - the class map is refused for probes and named as a duplicate output (exit 2);
  - the visible-fraction map (--visible-fraction): in [0, 1] everywhere, 1 in lit pixels, 0 in
    umbra pixels, positive in penumbra pixels (and below 1 in some); on soft_shadow it equals the reference
    value over the value of the same scene without its occluder (an independent run: the
    unoccluded irradiance E0), to 1e-6; without the occluder it is 1 everywhere; refused for
    probes (exit 2, the message names the option).
"""
import json
import os
import subprocess
import sys

import numpy as np
import OpenImageIO as oiio

NAMES = ("background", "lit", "penumbra", "umbra", "unlit", "emitter")


def run(args, want=0):
    p = subprocess.run(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != want:
        sys.exit("FAIL: %s exited %d (want %d): %s" % (" ".join(args), p.returncode, want, p.stderr.strip()))
    return p.stderr


def read(path):
    buf = oiio.ImageBuf(path)
    return np.asarray(buf.get_pixels(oiio.FLOAT))[..., :3]


def main():
    bindir, src, work = sys.argv[1:4]
    os.makedirs(work, exist_ok=True)
    pen = os.path.join(bindir, "penumbra")
    fails = []

    vis = {}

    def ref(scene, tag):
        e, c = os.path.join(work, tag + ".exr"), os.path.join(work, tag + ".classes.exr")
        v = os.path.join(work, tag + ".visible.exr")
        run([pen, "reference", scene, "-o", e, "--classes", c, "--visible-fraction", v,
             "--resolution", "64x64", "--quiet"])
        vis[tag] = read(v)[..., 0]
        return read(e), read(c)[..., 0].astype(int)

    scenes = sorted(f[:-5] for f in os.listdir(os.path.join(src, "scenes"))
                    if f.endswith(".json") and "." not in f[:-5] and f != "bench_heavy.json")
    for name in scenes:
        path = os.path.join(src, "scenes", name + ".json")
        val, cls = ref(path, name)
        lum = val.max(axis=2)
        counts = {NAMES[k]: int((cls == k).sum()) for k in range(6) if (cls == k).any()}
        print("%-18s %s" % (name, counts))
        for k in (0, 3, 4):
            if (lum[cls == k] != 0).any():
                fails.append("%s: %s pixels with a non-zero value" % (name, NAMES[k]))
        for k in (1, 2):
            if (lum[cls == k] <= 0).any():
                fails.append("%s: %s pixels with value 0" % (name, NAMES[k]))
        q = vis[name]
        if not ((q >= 0) & (q <= 1)).all():
            fails.append("%s: visible fraction outside [0, 1]" % name)
        if (abs(q[cls == 1] - 1) > 1e-6).any():
            fails.append("%s: lit pixels with visible fraction %s" % (name, q[cls == 1][abs(q[cls == 1] - 1) > 1e-6][:3]))
        if (q[cls == 3] != 0).any():
            fails.append("%s: umbra pixels with a non-zero visible fraction" % name)
        # Penumbra pixels have some light hidden or seen partly; a Boolean evaluation whose
        # hidden part has no measure (an occluder touching the light's outline edge-on, as
        # cornell_box's walls do) leaves q = 1 to float precision, so only q > 0 holds for all.
        if (cls == 2).any() and ((q[cls == 2] <= 0).any() or not (q[cls == 2] < 1).any()):
            fails.append("%s: penumbra pixels with visible fraction 0, or none below 1" % name)
        if (cls == 5).any():
            rad = {tuple(l["radiance"]) for l in json.load(open(path))["lights"]}
            got = {tuple(np.round(v, 4)) for v in val[cls == 5]}
            if not got <= {tuple(np.round(r, 4)) for r in rad} | {(0.0, 0.0, 0.0)}:
                fails.append("%s: emitter pixels %s are not a light's radiance %s" % (name, sorted(got)[:3], rad))
        if name == "cornell_box" and not (cls == 5).any():
            fails.append("cornell_box: the camera sees its light, but no pixel is classed emitter")
        if name == "soft_shadow":
            if counts.get("lit", 0) < 1000 or counts.get("penumbra", 0) < 100:
                fails.append("soft_shadow: expected lit and penumbra pixels, got %s" % counts)
            # A ground point g is shadowed when the line from a light point l (z = 2) through an
            # occluder point o (z = 1) reaches it: g = 2 o - l, o in [-0.0129, 0.4871] x
            # [-0.2363, 0.2637], l in [-0.5, 0.5]^2; the view is [-2, 2]^2, row 0 at y = +2.
            ys, xs = np.nonzero(cls == 2)
            px, py = -2 + (xs + 0.5) * 4 / 64, 2 - (ys + 0.5) * 4 / 64
            m = 0.5 + 4 / 64
            out = ~((px > -0.0258 - m) & (px < 0.9742 + m) & (py > -0.4726 - m) & (py < 0.5274 + m))
            if out.any():
                fails.append("soft_shadow: %d penumbra pixels outside the occluder's penumbra bound" % out.sum())
    sc = json.load(open(os.path.join(src, "scenes", "soft_shadow.json")))
    sc["shapes"] = [s for s in sc["shapes"] if s.get("material") != "occluder"]
    free = os.path.join(work, "soft_shadow_free.json")
    json.dump(sc, open(free, "w"))
    val_free, cls = ref(free, "free")
    if not (cls == 1).all():
        fails.append("soft_shadow without its occluder: %d pixels not lit" % int((cls != 1).sum()))
    if (abs(vis["free"] - 1) > 1e-6).any():
        fails.append("soft_shadow without its occluder: visible fraction not 1 everywhere")
    val_ss = read(os.path.join(work, "soft_shadow.exr"))
    want = val_ss.sum(axis=2) / val_free.sum(axis=2)
    dq = abs(vis["soft_shadow"] - want).max()
    print("soft_shadow visible fraction against E / E0 of the occluder-free run: max |difference| %.2g" % dq)
    if dq > 1e-6:
        fails.append("soft_shadow: visible fraction differs from E / E0 by up to %g" % dq)
    probes = os.path.join(work, "p.txt")
    open(probes, "w").write("0 0 0 0 0 1\n")
    err = run([pen, "reference", free, "--probes", probes, "-o", os.path.join(work, "p.csv"),
               "--classes", os.path.join(work, "c.exr"), "--quiet"], want=2)
    if "--classes" not in err:
        fails.append("--classes with --probes: message does not name the option: %s" % err.strip())
    err = run([pen, "reference", free, "--probes", probes, "-o", os.path.join(work, "p.csv"),
               "--visible-fraction", os.path.join(work, "v.exr"), "--quiet"], want=2)
    if "--visible-fraction" not in err:
        fails.append("--visible-fraction with --probes: message does not name the option: %s" % err.strip())
    e = os.path.join(work, "same.exr")
    run([pen, "reference", free, "-o", e, "--classes", e, "--quiet", "--resolution", "8x8"], want=2)
    if fails:
        print("FAIL: " + "; ".join(fails))
        return 1
    print("PASS")
    return 0


if __name__ == "__main__":
    sys.exit(main())
