"""povcheck.py - the POV-Ray cross-check of a scene, through the POV-Ray work's own steps
(tools/povray/pov_pipeline.py: export, POV-Ray run, shadow mask) and penumbra compare --mode pov
with the per-scene bands of the POV-Ray work (tools/povray/bands/NAME.FORM.bands.json, whose
`_test` block names the configuration they were calibrated for). Skipped, with the reason, when POV-Ray,
penumbra-pov, the pipeline module or a scene's bands are missing.
"""
import importlib
import os
import shutil
import sys

from . import steps
from .runner import StepError

FORMS = ("spotgrid", "native", "native-lambertian")


def unavailable_reason(runner, source_dir):
    """None when the cross-check can run, else why not (one line for the report)."""
    for exe in ("penumbra-pov", "penumbra-pov-mask"):
        if not runner.has(exe):
            return "%s is not built" % exe
    pov = os.environ.get("PENUMBRA_POVRAY") or shutil.which("povray")
    if not pov:
        return "POV-Ray is not installed (apt-get install povray)"
    if not os.path.exists(os.path.join(source_dir, "tools", "povray", "pov_pipeline.py")):
        return "tools/povray/pov_pipeline.py is missing"
    return None


def _pipeline(source_dir):
    d = os.path.join(source_dir, "tools", "povray")
    if d not in sys.path:
        sys.path.insert(0, d)
    return importlib.import_module("pov_pipeline")


def _res(cfg, default):
    r = cfg.get("resolution", cfg.get("res"))
    if isinstance(r, int):
        return (r, r)
    if isinstance(r, str) and "x" in r:
        w, h = r.split("x")
        return (int(w), int(h))
    if isinstance(r, (list, tuple)) and len(r) == 2:
        return (int(r[0]), int(r[1]))
    return default


def run(runner, sc, source_dir, outdir):
    """Returns the report's scene.povray section; status ok | fail | skipped | error."""
    why = unavailable_reason(runner, source_dir)
    if why:
        return {"status": "skipped", "note": why, "checks": []}
    pp = _pipeline(source_dir)
    work = os.path.join(sc.dir, "povray")
    os.makedirs(work, exist_ok=True)
    checks, notes = [], []
    for form in FORMS:
        bands = pp.bands_path(sc.path, form)
        if not os.path.exists(bands):
            notes.append("%s: no calibrated bands for this scene" % form)
            continue
        try:
            checks.append(_check(runner, pp, sc, form, bands, os.path.join(work, form), outdir))
        except (StepError, pp.StepError, KeyError, ValueError, OSError) as e:
            checks.append({"form": form, "passed": False, "error": str(e).strip().splitlines()[0],
                           "failed_gates": ["run"], "figures": {}, "strip": None})
        runner.progress("povray %s %s" % (sc.name, form))
    if not checks:
        return {"status": "skipped", "note": "; ".join(notes), "checks": []}
    status = "ok" if all(c["passed"] for c in checks) else "fail"
    return {"status": status, "note": "; ".join(notes) or None, "checks": checks}


def _check(runner, pp, sc, form, bands, work, outdir):
    """One comparison through the POV-Ray work's own case function (its verdict is the one
    reported), then the same penumbra compare call again with --strip for the picture."""
    cfg = pp.test_config(bands)
    res = "%dx%d" % _res(cfg, sc.res)
    b = runner.bindir
    if form == "spotgrid":
        grid = int(cfg.get("grid", 64))
        rc, rep, meta = pp.spotgrid_case(b, sc.path, work, res, grid, bands=bands)
        base, test, mask = os.path.join(work, "ref.exr"), os.path.join(work, "pov_spotgrid.exr"), None
        against = "analytic reference (compare's edge mask)"
    elif form == "native":
        grid = int(cfg.get("grid", 17))
        rc, rep, meta, _, paths = pp.native_case(b, sc.path, work, res, grid, int(cfg.get("spp", 4)),
                                                 int(cfg.get("shadow_rays", 1024)), bands=bands)
        base, test, mask = paths["ours"], paths["pov"], paths["mask"]
        against = "our render of the isotropic-emission copy, penumbrae and silhouettes masked"
    else:
        grid = int(cfg.get("grid", 17))
        rc, rep, meta, _ = pp.native_lambertian_case(b, sc.path, work, res, grid, bands=bands)
        base, test = os.path.join(work, "ref.exr"), os.path.join(work, "pov_native_lambertian.exr")
        mask = os.path.join(work, "mask_lambertian.exr")
        against = "analytic reference, penumbrae and silhouettes masked"
    strip = os.path.join(work, "strip.png")
    extra = ["--bands", bands] + (["--mask", mask] if mask else [])
    steps.compare(runner, base, test, os.path.join(work, "compare_strip.json"), strip, mode="pov", extra=extra)
    return {"form": form, "passed": rc == 0, "error": rep.get("error") if rc == 2 else None,
            "grid": grid, "resolution": [int(v) for v in res.split("x")], "against": against,
            "failed_gates": pp.failed_gates(rep) if rep.get("gates") else (["input"] if rc else []),
            "gates": [{k: g[k] for k in ("name", "passed", "value", "limit", "rule")} for g in rep.get("gates", [])],
            "figures": {k: v for k, v in pp.figures(rep).items() if isinstance(v, (int, float))} if "pov" in rep else {},
            "pov_seconds": meta.get("wall_s", meta.get("trace_s")),
            "strip": os.path.relpath(strip, outdir) if os.path.exists(strip) else None}
