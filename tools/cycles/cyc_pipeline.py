"""cyc_pipeline.py - the Cycles peer's steps, shared by tests/cycles and calibrate.py.

Every step runs one of our executables (bin/penumbra-*) and returns what it wrote; nothing here
computes an image. The gate (docs/cycles.md): K >= 8 Cycles renders with different seeds of a
scene, one Blender process, against the exact analytic reference with
`penumbra compare --mode analytic --test-batch` (batch means: Cycles writes no variance, and its
QMC pattern correlates the samples of a pixel).

Runs with /usr/bin/python3 or any python3: standard library only.
"""
import json
import os
import shutil
import sys

# The step runner, executable paths and JSON reading of the POV-Ray peer's pipeline: one copy.
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "povray"))
from pov_pipeline import StepError, exe, load_json, res_arg, run  # noqa: E402,F401

SKIP = 77


def blender_path():
    return os.environ.get("PENUMBRA_BLENDER") or "blender"


def have_blender():
    return shutil.which(blender_path()) is not None


def missing_blender(what):
    """A missing Blender: a skip (exit 77) locally, a failure in CI (CI=true)."""
    if os.environ.get("CI", "").lower() in ("1", "true", "yes"):
        print("FAIL: %s needs Blender (Debian package blender; tools/dev/setup-deps.sh installs it), "
              "and CI=true: a missing peer is a failure, not a skip" % what)
        return 1
    print("SKIP: %s needs Blender (Debian package blender; tools/dev/setup-deps.sh installs it)" % what)
    return SKIP


def exported_scene(bindir, scene, out_py, extra=()):
    """penumbra export-cycles SCENE -o OUT.py; returns the PN_SCENE document in the script."""
    run([exe(bindir, "penumbra-export-cycles"), scene, "-o", out_py, "--quiet"] + list(extra))
    return read_script_scene(out_py)


def read_script_scene(py):
    """The PN_SCENE JSON document embedded in a script written by export-cycles."""
    with open(py) as f:
        text = f.read()
    start = text.index("PN_SCENE = json.loads(r'''") + len("PN_SCENE = json.loads(r'''")
    return json.loads(text[start:text.index("''')", start)])


def reference(bindir, scene, out, res, threads=2):
    if not os.path.exists(out):
        run([exe(bindir, "penumbra-reference"), scene, "-o", out, "--resolution", res_arg(res),
             "--threads", str(threads), "--quiet"])
    return out


def cycles_batch(bindir, scene, out, spp, seed, batch, res, threads=1, extra=()):
    """penumbra cycles --batch: returns (list of EXR paths, metadata)."""
    run([exe(bindir, "penumbra-cycles"), scene, "-o", out, "--spp", str(spp), "--seed", str(seed),
         "--batch", str(batch), "--resolution", res_arg(res), "--threads", str(threads), "--quiet"]
        + list(extra))
    meta = load_json(os.path.splitext(out)[0] + ".json")
    return [o["file"] for o in meta["outputs"]], meta


def compare_batch(bindir, ref, exrs, json_out, strip=None, extra=()):
    """penumbra compare --mode analytic --test-batch; returns (exit status, report)."""
    cmd = [exe(bindir, "penumbra-compare"), "--mode", "analytic", ref, "--test-batch"] + list(exrs) + \
        ["--json", json_out, "--quiet"] + list(extra)
    if strip:
        cmd += ["--strip", strip]
    rc, _, err, _ = run(cmd, expect=(0, 1, 2))
    if not os.path.exists(json_out):
        raise StepError("penumbra compare wrote no report (exit %d): %s" % (rc, err.strip()))
    return rc, load_json(json_out)


def worst_channel(rep):
    """(relative bias, its standard error, z) of the channel with the largest |z|."""
    chans = rep.get("statistics", {}).get("channels", [])
    def absz(c):
        z = c.get("z")
        return float("inf") if isinstance(z, str) else abs(z or 0.0)
    c = max(chans, key=absz)
    z = c.get("z")
    return c.get("rel_bias"), c.get("rel_stderr"), (float(z.replace("inf", "1e999")) if isinstance(z, str) else z)


def failed_gates(rep):
    return [g["name"] for g in rep.get("gates", []) if not g["passed"]]


def case(bindir, scene, work, res, spp, seed, batch, extra=()):
    """Renders K seeds and gates their batch mean against the reference. Returns
    (compare exit status, report, Cycles metadata)."""
    os.makedirs(work, exist_ok=True)
    name = os.path.splitext(os.path.basename(scene))[0]
    ref = reference(bindir, scene, os.path.join(work, "%s_ref_%s.exr" % (name, res_arg(res))), res)
    exrs, meta = cycles_batch(bindir, scene, os.path.join(work, "%s_cycles.exr" % name), spp, seed, batch,
                              res, extra=extra)
    rc, rep = compare_batch(bindir, ref, exrs, os.path.join(work, "%s_compare.json" % name),
                            os.path.join(work, "%s_strip.png" % name))
    return rc, rep, meta
