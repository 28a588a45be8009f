#!/usr/bin/python3
"""test_defects.py - the planted-defect switch (src/include/penumbra/testing/defect.h) works in the test-hooks build only.

    test_defects.py BUILD SOURCE_DIR WORK

1. Release build: `penumbra test-defects` is an unknown command (exit 2), and PENUMBRA_TEST_DEFECT
   changes nothing: the image is pixel-identical to one rendered without it and its metadata
   names no defect.
2. Test-hooks build: with no defect it renders the release build's pixels (the fast paths are
   the same code; five scene / estimator / pattern combinations); an unknown defect name is one line and exit 2; a defect is announced in the
   metadata and changes the image.
3. One cheap defect is killed: tools/dev/killtable.py on soft_shadow, area sampling, independent
   pattern (validate's quick budget restricted to that one configuration): the baseline passes
   and light-cos-dropped (+21 % on soft_shadow) fails a gate. validate's family-wise false-alarm
   rate is 1 % per run, so the baseline check fails spuriously at most that often (and, with
   fixed seeds, deterministically for a given build).
Exit 0 when all hold; 1 with the failed checks listed.
"""
import json
import os
import subprocess
import sys

import numpy as np
import OpenImageIO as oiio

BUILD, SOURCE, WORK = sys.argv[1:4]
REL = os.path.join(BUILD, "bin", "penumbra")
TH = os.path.join(BUILD, "test-hooks", "bin", "penumbra")
SCENE = os.path.join(SOURCE, "scenes", "soft_shadow.json")
DEFECT = "light-cos-dropped"
failures = []


def check(ok, what):
    print("%s: %s" % ("ok" if ok else "FAIL", what))
    if not ok:
        failures.append(what)


def render(exe, name, defect=None, scene=SCENE, estimator="area", pattern="independent"):
    env = dict(os.environ)
    env.pop("PENUMBRA_TEST_DEFECT", None)
    env.pop("PENUMBRA_PLANT_BIAS", None)
    if defect:
        env["PENUMBRA_TEST_DEFECT"] = defect
    out = os.path.join(WORK, name + ".exr")
    p = subprocess.run([exe, "render", scene, "-o", out, "--quiet", "--resolution", "32x32", "--spp", "1",
                        "--shadow-rays", "16", "--light-sampling", estimator, "--pattern", pattern,
                        "--threads", "2"], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        return p, None, None
    pix = oiio.ImageBuf(out).get_pixels(oiio.FLOAT)
    with open(os.path.join(WORK, name + ".json")) as f:
        meta = json.load(f)
    return p, pix, meta


os.makedirs(WORK, exist_ok=True)

# 1. the release build
p = subprocess.run([REL, "test-defects"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
check(p.returncode == 2 and "unknown command" in p.stderr, "release: test-defects is an unknown command (exit 2)")
_, plain, _ = render(REL, "release")
_, withvar, meta = render(REL, "release_defect", DEFECT)
check(plain is not None and withvar is not None and np.array_equal(plain, withvar),
      "release: PENUMBRA_TEST_DEFECT=%s leaves the image pixel-identical" % DEFECT)
check(meta is not None and "test_defect" not in meta and "test_hooks" not in meta and "planted_bias" not in meta,
      "release: the metadata names no defect")

# 2. the test-hooks build
p = subprocess.run([TH, "test-defects"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
names = [d["name"] for d in json.loads(p.stdout)] if p.returncode == 0 else []
check(len(names) >= 20 and DEFECT in names, "test-hooks: test-defects lists >= 20 defects (%d)" % len(names))
_, th_plain, th_meta = render(TH, "hooks")
check(th_plain is not None and plain is not None and np.array_equal(th_plain, plain),
      "test-hooks without a defect: the release build's pixels")
for sc, est, pat in (("two_lights", "solid-angle", "sobol"), ("two_lights", "mis", "independent"),
                     ("contact_fin", "cosine", "stratified"), ("cornell_box", "area", "stratified")):
    path = os.path.join(SOURCE, "scenes", sc + ".json")
    _, a, _ = render(REL, "rel_%s_%s" % (sc, est), scene=path, estimator=est, pattern=pat)
    _, b, _ = render(TH, "th_%s_%s" % (sc, est), scene=path, estimator=est, pattern=pat)
    check(a is not None and b is not None and np.array_equal(a, b),
          "test-hooks without a defect: the release pixels (%s, %s/%s)" % (sc, est, pat))
check(th_meta is not None and th_meta.get("test_hooks") is True and "test_defect" not in th_meta,
      "test-hooks without a defect: metadata says test_hooks, no defect")
p, _, _ = render(TH, "bogus", "no-such-defect")
lines = p.stderr.strip().splitlines()
check(p.returncode == 2 and len(lines) == 1 and "no-such-defect" in lines[0],
      "test-hooks: an unknown defect is one line and exit 2")
_, th_def, th_def_meta = render(TH, "hooks_defect", DEFECT)
check(th_def_meta is not None and th_def_meta.get("test_defect") == DEFECT and
      th_def_meta.get("planted_bias") == "test-defect=" + DEFECT, "test-hooks: the defect is in the metadata")
check(th_def is not None and plain is not None and not np.array_equal(th_def, plain),
      "test-hooks: the defect changes the image")

# 3. killed by validate through the kill-table script
out = os.path.join(WORK, "killtable")
p = subprocess.run(["/usr/bin/python3", os.path.join(SOURCE, "tools", "dev", "killtable.py"), "--build", BUILD,
                    "--out", out, "--defects", DEFECT, "--scenes", "soft_shadow", "--estimators", "area",
                    "--patterns", "independent", "--jobs", "2"],
                   stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
check(p.returncode == 0, "killtable.py ran (exit %d: %s)" % (p.returncode, p.stderr.strip()[-300:]))
try:
    with open(os.path.join(out, "killtable.json")) as f:
        table = json.load(f)
    row = table["defects"][0]
    check(table["baseline"]["exit"] == 0 and not table["baseline"]["failing"], "killtable: the baseline passes")
    check(row["name"] == DEFECT and row["killed"] is True and row["kills"][0]["gates"],
          "killtable: %s killed (gates %s)" % (DEFECT, row["kills"][0]["gates"] if row["kills"] else None))
    check(row["effect"] is not None and row["effect"]["relative"] > 0.1,
          "killtable: effect size recorded (%s)" % (row["effect"] and row["effect"]["relative"]))
    check(row["cheapest_kill"] is not None and row["cheapest_kill"]["cpu_seconds"] > 0,
          "killtable: CPU seconds to the kill recorded")
    with open(os.path.join(out, "killtable.md")) as f:
        md = f.read()
    check(("`%s`" % DEFECT) in md and "**yes**" in md, "killtable: the Markdown table has the row")
except (OSError, KeyError, IndexError, ValueError) as e:
    check(False, "killtable output readable: %s" % e)

print("%d check(s) failed" % len(failures) if failures else "all checks passed")
sys.exit(1 if failures else 0)
