#!/usr/bin/python3
"""calibrate.py - the figures of docs/cycles.md: Cycles' relative bias against the exact reference
on disjoint seed batches, per scene and sampling branch.

  calibrate.py --bin build/bin --work DIR [--res 32] [--spp 64] [--batch 8] [--batches 2]
               [--branch mis|nee|bsdf] [--set GROUP.KEY=VALUE ...] [--markdown] SCENE.json ...

For each scene: `penumbra reference` once, then B batches of K seeds (batch b has seeds
b K + 1 .. (b + 1) K, one Blender process each), each gated with
`penumbra compare --mode analytic --test-batch` (batch means). Prints per batch the worst
channel's relative bias +- standard error and z, and the inverse-variance mean over the batches.
A real bias is the same in every batch; noise is not.
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cyc_pipeline as P  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bin", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--res", type=int, default=32)
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--batch", type=int, default=8)
    ap.add_argument("--batches", type=int, default=2)
    ap.add_argument("--branch", default="mis")
    ap.add_argument("--markdown", action="store_true")
    ap.add_argument("--set", action="append", default=[], help="a Cycles setting changed (penumbra cycles --set)")
    ap.add_argument("scenes", nargs="+")
    a = ap.parse_args()
    if not P.have_blender():
        return P.missing_blender("calibrate.py")
    if a.markdown:
        print("| scene | branch | %dx%d, spp | batch: seeds | rel. bias +- stderr | z | passed | Blender s |"
              % (a.res, a.res))
        print("|---|---|---|---|---|---|---|---|")
    for scene in a.scenes:
        name = os.path.splitext(os.path.basename(scene))[0]
        tag = a.branch + ("" if not a.set else " " + " ".join(a.set))
        work = os.path.join(a.work, name + "_" + a.branch + "".join("_" + x.replace("=", "-").replace("'", "") for x in a.set))
        os.makedirs(work, exist_ok=True)
        ref = P.reference(a.bin, scene, os.path.join(work, "ref.exr"), a.res)
        num = den = 0.0
        for b in range(a.batches):
            seed = b * a.batch + 1
            exrs, meta = P.cycles_batch(a.bin, scene, os.path.join(work, "b%d.exr" % b), a.spp, seed, a.batch,
                                        a.res, extra=["--branch", a.branch] + sum((["--set", x] for x in a.set), []))
            rc, rep = P.compare_batch(a.bin, ref, exrs, os.path.join(work, "b%d_compare.json" % b),
                                      os.path.join(work, "b%d_strip.png" % b))
            bias, se, z = P.worst_channel(rep)
            for p in exrs:
                os.remove(p)
            if se:
                num += bias / se ** 2
                den += 1 / se ** 2
            row = (name, tag, a.spp, "%d-%d" % (seed, seed + a.batch - 1), bias, se, z, rc == 0,
                   meta["process_wall_s"])
            if a.markdown:
                print("| %s | %s | %d | %s | %+.2e +- %.1e | %+.2f | %s | %.1f |" % row)
            else:
                print("%-18s %-4s %5d spp seeds %-7s bias %+.3e +- %.2e z %+6.2f %s (%.1f s)"
                      % (row[:7] + ("pass" if row[7] else "FAIL", row[8])))
            sys.stdout.flush()
        if den > 0:
            m, s = num / den, den ** -0.5
            line = "%s: mean over %d batches %+.3e +- %.2e (%.1f sigma)" % (name, a.batches, m, s, m / s)
            print(("| %s | %s | %d | all | **%+.2e +- %.1e** | %+.1f | | |" % (name, tag, a.spp, m, s, m / s))
                  if a.markdown else line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
