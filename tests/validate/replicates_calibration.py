#!/usr/bin/python3
"""replicates_calibration.py - the probe stderr of `penumbra render --replicates K` is calibrated
for every pattern: z = (E - E_exact) / stderr over many probes has RMS within [0.8, 1.25].

usage: replicates_calibration.py BINDIR SOURCE_DIR WORKDIR

Probes: 1200 points on the soft-shadow scene's ground (a 40 x 30 grid over the lit region and the
penumbra), 16 shadow rays, 1 eye ray, area sampling, K = 16 replicates. Each probe's z is then
Student t with 15 dof (RMS sqrt(15/13) = 1.074 for an exact stderr). False-alarm rate: the mean
of z^2 over 1200 independent probes has standard deviation ~0.053 (Var(t_15^2) = 3.39), so the
band [0.64, 1.5625] for mean z^2 lies 9.5 and 7.7 standard deviations from 1.154: far below 1e-6
per pattern for five patterns (fixed seeds make the outcome deterministic for a build).
Negative controls (each must fall outside the band, or the test fails):
  - the render's own stderr of a stratified pattern, without replicates (over-stated: RMS < 0.8);
  - the replicated stderr scaled by 2 and by 1/2 (the variance check's x4 / x0.25).
"""
import os
import subprocess
import sys

import numpy as np

PATTERNS = ("independent", "stratified", "grid", "halton", "sobol")
K, M = 16, 16
BAND = (0.8, 1.25)


def run(args):
    p = subprocess.run(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        sys.exit("FAIL: %s exited %d: %s" % (" ".join(args), p.returncode, p.stderr.strip()))


def read_csv(path):
    with open(path) as f:
        head = f.readline().strip().split(",")
        rows = [list(map(float, line.split(","))) for line in f if line.strip()]
    a = np.array(rows)
    col = {n: i for i, n in enumerate(head)}
    return a[:, col["E_r"]], a[:, col["stderr_r"]]


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    bindir, src, work = sys.argv[1:]
    os.makedirs(work, exist_ok=True)
    pen = os.path.join(bindir, "penumbra")
    scene = os.path.join(src, "scenes", "soft_shadow.json")
    probes = os.path.join(work, "probes.txt")
    with open(probes, "w") as f:
        for x in np.linspace(-0.9, 1.3, 40):
            for y in np.linspace(-1.1, 1.1, 30):
                f.write("%.6f %.6f 0 0 0 1\n" % (x, y))
    ref = os.path.join(work, "ref.csv")
    run([pen, "reference", scene, "--probes", probes, "-o", ref, "--quiet"])
    e_ref, _ = read_csv(ref)
    failures = []

    def rms_z(est, se):
        ok = se > 0
        if not ok.all():
            failures.append("%d probes with stderr 0" % int((~ok).sum()))
        return float(np.sqrt(np.mean(((est - e_ref) / np.where(ok, se, 1.0)) ** 2)))

    print("pattern      replicates  RMS z   (band [%.2f, %.2f])" % BAND)
    for pat in PATTERNS:
        out = os.path.join(work, "%s.csv" % pat)
        run([pen, "render", scene, "--probes", probes, "-o", out, "--quiet", "--shadow-rays", str(M),
             "--pattern", pat, "--replicates", str(K), "--seed", "7", "--threads", "2"])
        est, se = read_csv(out)
        r = rms_z(est, se)
        ok = BAND[0] <= r <= BAND[1]
        print("%-12s %5d      %.4f  %s" % (pat, K, r, "ok" if ok else "OUT OF BAND"))
        if not ok:
            failures.append("%s: RMS z %.4f outside [%.2f, %.2f]" % (pat, r, BAND[0], BAND[1]))
        if pat == "stratified":
            for f, what in ((2.0, "stderr x2"), (0.5, "stderr x0.5")):
                rc = rms_z(est, se * f)
                inside = BAND[0] <= rc <= BAND[1]
                print("%-12s %5d      %.4f  negative control (%s): %s" % (pat, K, rc, what,
                      "NOT CAUGHT" if inside else "caught"))
                if inside:
                    failures.append("negative control %s not caught (RMS z %.4f)" % (what, rc))
    out = os.path.join(work, "stratified_plain.csv")
    run([pen, "render", scene, "--probes", probes, "-o", out, "--quiet", "--shadow-rays", str(K * M),
         "--pattern", "stratified", "--seed", "7", "--threads", "2"])
    est, se = read_csv(out)
    r = rms_z(est, se)
    inside = BAND[0] <= r <= BAND[1]
    print("%-12s %5d      %.4f  negative control (the render's own stderr): %s"
          % ("stratified", 1, r, "NOT CAUGHT" if inside else "caught (over-stated)"))
    if inside:
        failures.append("the unreplicated stratified stderr was not over-stated (RMS z %.4f)" % r)
    if failures:
        print("FAIL: " + "; ".join(failures))
        return 1
    print("PASS")
    return 0


if __name__ == "__main__":
    sys.exit(main())
