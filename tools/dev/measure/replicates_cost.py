#!/usr/bin/python3
"""replicates_cost.py - what `render --replicates` costs in efficiency: K = 8 randomised
replicates of an M = 16-ray pattern against one pattern of K x M = 128 rays, same total samples.

usage: replicates_cost.py BINDIR SOURCE_DIR [--seeds N]

For soft_shadow and two_lights (128 x 128, 1 eye ray at the pixel centre, area sampling, one
thread) and the stratified, Sobol, Halton and grid patterns: the relative MSE against the exact
reference (mean (x - r)^2 / mean(r)^2, averaged over N seeds) and the CPU seconds, and the
efficiency ratio (replicated / plain) = (MSE x CPU)_plain / (MSE x CPU)_replicated. A ratio
below 1 is the price of a calibrated variance: K small patterns stratify less than one large one.
"""
import json
import os
import subprocess
import sys
import tempfile

import numpy as np
import OpenImageIO as oiio


def rd(p):
    return np.asarray(oiio.ImageBuf(p).get_pixels(oiio.FLOAT))[..., :3].astype(np.float64)


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    bindir, src = sys.argv[1:3]
    seeds = int(sys.argv[sys.argv.index("--seeds") + 1]) if "--seeds" in sys.argv else 5
    pen = os.path.join(bindir, "penumbra")
    tmp = tempfile.mkdtemp()
    print("| scene | pattern | rel. MSE, 128 rays | rel. MSE, 8 x 16 replicated | CPU s, plain / replicated | efficiency ratio |")
    print("|---|---|---|---|---|---|")
    for sc in ("soft_shadow", "two_lights"):
        scene = os.path.join(src, "scenes", sc + ".json")
        ref_p = os.path.join(tmp, "ref.exr")
        subprocess.run([pen, "reference", scene, "-o", ref_p, "--quiet"], check=True)
        ref = rd(ref_p)
        for pat in ("stratified", "sobol", "halton", "grid"):
            res = {}
            for mode, args in (("plain", ["--shadow-rays", "128"]),
                               ("rep", ["--shadow-rays", "16", "--replicates", "8"])):
                mse, cpu = [], []
                for seed in range(1, seeds + 1):
                    out = os.path.join(tmp, "r.exr")
                    subprocess.run([pen, "render", scene, "-o", out, "--pattern", pat, "--seed", str(seed),
                                    "--quiet", "--threads", "1"] + args, check=True)
                    x = rd(out)
                    with open(os.path.join(tmp, "r.json")) as f:
                        cpu.append(json.load(f)["cpu_seconds"])
                    mse.append(np.mean((x - ref) ** 2) / np.mean(ref) ** 2)
                res[mode] = (np.mean(mse), np.mean(cpu))
            (m1, c1), (m2, c2) = res["plain"], res["rep"]
            print("| %s | %s | %.3g | %.3g | %.4f / %.4f | %.2f |" % (sc, pat, m1, m2, c1, c2, (m1 * c1) / (m2 * c2)))


if __name__ == "__main__":
    main()
