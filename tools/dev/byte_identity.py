#!/usr/bin/python3
"""byte_identity.py - the same outputs from two builds: a refactoring changes no result.

usage: byte_identity.py OLD_BINDIR NEW_BINDIR SOURCE_DIR WORKDIR [--quick]

Runs the canonical commands with the programs of both build directories (bin/ of two builds,
e.g. one of the commit before a refactoring and one after) and compares what they wrote:
  - renders (every estimator x pattern on every canonical scene but bench_heavy, images and
    probes), references (images, probes, --classes), POV-Ray and Cycles exports: byte for byte,
    except the fields of the JSON sidecars that are not results (wall and CPU times, speeds,
    threads, the command line and output paths, which name the build);
  - penumbra compare's JSON report of one render against its reference: byte for byte after
    the same fields are removed.
Prints one line per difference and exits 1 if there is any, 0 when every output is identical.
--quick: soft_shadow and two_lights only.
"""
import glob
import json
import os
import shutil
import subprocess
import sys

VOLATILE = {"wall_seconds", "cpu_seconds", "samples_per_second", "efficiency", "threads", "command",
            "outputs", "path", "variance", "reference_seconds", "seconds", "cpu_s", "wall_s"}
ESTIMATORS = ["area", "solid-angle", "mis", "cosine", "hemisphere", "projected-solid-angle"]
PATTERNS = ["independent", "stratified", "grid", "halton", "sobol"]


def run(cmd, cwd):
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=cwd)
    return p.returncode, p.stdout + p.stderr


def strip(o):
    if isinstance(o, dict):
        return {k: strip(v) for k, v in o.items() if k not in VOLATILE}
    if isinstance(o, list):
        return [strip(v) for v in o]
    return o


def same_file(a, b):
    if a.endswith(".json") or a.endswith(".json.cmp"):
        with open(a) as fa, open(b) as fb:
            return strip(json.load(fa)) == strip(json.load(fb))
    with open(a, "rb") as fa, open(b, "rb") as fb:
        return fa.read() == fb.read()


def commands(src, quick):
    scenes = sorted(glob.glob(os.path.join(src, "scenes", "*.json")))
    scenes = [s for s in scenes if ".bands." not in s and not s.endswith("bench_heavy.json")]
    if quick:
        scenes = [s for s in scenes if os.path.basename(s) in ("soft_shadow.json", "two_lights.json")]
    probes = os.path.join(src, "tests", "data", "probes")
    probe = sorted(glob.glob(os.path.join(probes, "*.txt")))[:1]
    out = []
    for s in scenes:
        n = os.path.splitext(os.path.basename(s))[0]
        small = ["--resolution", "32x32", "--quiet", "--threads", "2"]
        for e in ESTIMATORS:
            for p in PATTERNS:
                out.append(("penumbra", ["render", s, "-o", "%s_%s_%s.exr" % (n, e, p), "--light-sampling", e,
                                         "--pattern", p, "--shadow-rays", "16"] + small))
        out.append(("penumbra", ["render", s, "-o", "%s_rep.exr" % n, "--pattern", "sobol", "--replicates", "4",
                                 "--spp", "2", "--pixel-sampling", "jittered"] + small))
        out.append(("penumbra", ["render", s, "-o", "%s_fixed.exr" % n, "--fixed-pattern"] + small))
        out.append(("penumbra-reference", [s, "-o", "%s_ref.exr" % n, "--classes", "%s_cls.exr" % n] + small))
        out.append(("penumbra-export-pov", [s, "-o", "%s.pov" % n, "--quiet"]))
        out.append(("penumbra-export-pov", [s, "-o", "%s_native.pov" % n, "--form", "native", "--quiet"]))
        out.append(("penumbra-export-cycles", [s, "-o", "%s_cycles.py" % n, "--quiet"]))
        out.append(("penumbra-compare", ["--mode", "analytic", "%s_ref.exr" % n, "%s_area_stratified.exr" % n,
                                         "--classes", "%s_cls.exr" % n, "--json", "%s.json.cmp" % n, "--quiet"]))
        for pr in probe:
            out.append(("penumbra", ["render", s, "--probes", pr, "-o", "%s_probes.csv" % n, "--quiet",
                                     "--shadow-rays", "64"]))
            out.append(("penumbra-reference", [s, "--probes", pr, "-o", "%s_refprobes.csv" % n, "--quiet"]))
    return out


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    if len(args) != 4:
        sys.exit(__doc__)
    old, new, src, work = (os.path.abspath(a) for a in args)
    quick = "--quick" in sys.argv
    shutil.rmtree(work, ignore_errors=True)
    dirs = {}
    for tag, b in (("old", old), ("new", new)):
        d = os.path.join(work, tag)
        os.makedirs(d)
        dirs[tag] = d
    bad = 0
    cmds = commands(src, quick)
    for prog, argv in cmds:
        rcs = []
        for tag, b in (("old", old), ("new", new)):
            exe = os.path.join(b, prog)
            # outputs by relative name in a directory of each build's own, so that the paths
            # recorded in the files (the EXR's penumbra:command, compare's JSON) are the same
            rc, msg = run([os.path.abspath(exe)] + argv, dirs[tag])
            rcs.append((rc, msg))
        if rcs[0][0] != rcs[1][0]:
            print("exit status differs (%d vs %d): %s %s" % (rcs[0][0], rcs[1][0], prog, " ".join(argv)))
            bad += 1
    for f in sorted(os.listdir(dirs["old"])):
        a, b = os.path.join(dirs["old"], f), os.path.join(dirs["new"], f)
        if not os.path.exists(b):
            print("only the old build wrote %s" % f)
            bad += 1
        elif not same_file(a, b):
            print("differs: %s" % f)
            bad += 1
    for f in sorted(os.listdir(dirs["new"])):
        if not os.path.exists(os.path.join(dirs["old"], f)):
            print("only the new build wrote %s" % f)
            bad += 1
    n = len(os.listdir(dirs["old"]))
    print("%d commands, %d files compared: %s" % (len(cmds), n, "identical" if not bad else "%d differences" % bad))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
