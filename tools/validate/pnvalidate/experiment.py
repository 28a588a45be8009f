"""experiment.py - the lecture's experiment, reproduced from scratch on the soft-shadow scene:
each configuration rendered once, measured against the exact reference (relative MSE, CPU
time, efficiency = 1 / (relative MSE x time)), with its image and a sentence written from the
measured numbers.

Every eye ray goes through the pixel centre (--pixel-sampling center), so each render
estimates exactly the pixel-centre value the reference computes; N eye rays then differ from
shadow rays in cost and in how the pattern is laid out (one shadow pattern per eye ray).
"""
import os

from . import budget as bud
from . import images, steps
from .runner import BadInput, StepError


def _key(item):
    _, est, pat, fixed, spp, m = item
    return (est, pat, fixed, spp, m)


def run(runner, scene, ref, res, outdir, seed=1):
    """ref: a ReferenceCache.get() result at `res`. Returns the report's experiment section."""
    edir = os.path.join(outdir, "experiment")
    os.makedirs(edir, exist_ok=True)
    ref_rgb, _ = images.read(ref["path"])
    scale = images.exposure_scale(ref_rgb)
    ref_png = os.path.join(edir, "reference.png")
    images.write_png(ref_rgb, ref_png, scale)
    measured = {}
    groups = []
    for gid, title, items in bud.EXPERIMENT:
        out_items = []
        for item in items:
            k = _key(item)
            if k not in measured:
                measured[k] = _measure(runner, scene, item, res, edir, ref_rgb, scale, outdir, seed)
            m = dict(measured[k])
            m["label"] = item[0]
            out_items.append(m)
        groups.append({"id": gid, "title": title, "items": out_items,
                       "sentence": _sentence(gid, out_items)})
    return {"scene": os.path.basename(scene), "resolution": list(res),
            "reference_png": os.path.relpath(ref_png, outdir), "groups": groups,
            "note": "Eye rays through the pixel centre (the reference's quantity); time = CPU "
                    "seconds of the render; efficiency = 1 / (relative MSE x time)."}


def _measure(runner, scene, item, res, edir, ref_rgb, scale, outdir, seed=1):
    label, est, pat, fixed, spp, m = item
    name = "%s-%s%s-%dx%d" % (est, pat, "-fixed" if fixed else "", spp, m)
    exr = os.path.join(edir, name + ".exr")
    png = os.path.join(edir, name + ".png")
    entry = {"estimator": est, "pattern": pat, "fixed_pattern": fixed, "spp": spp,
             "shadow_rays": m, "image": None, "rel_mse": None, "rel_variance_render": None,
             "cpu_seconds": None, "efficiency": None, "error": None}
    try:
        meta = steps.render(runner, scene, exr, spp, m, est, pat, fixed, seed=seed, res=res)
        rgb, _ = images.read(exr)
        steps.remove_render(exr)
        images.write_png(rgb, png, scale)
        entry["image"] = os.path.relpath(png, outdir)
        entry["rel_mse"] = images.rel_mse(rgb, ref_rgb)
        entry["rel_variance_render"] = meta["mean_relative_variance"]
        entry["cpu_seconds"] = meta["cpu_seconds"]
        den = entry["rel_mse"] * entry["cpu_seconds"]
        entry["efficiency"] = 1.0 / den if den > 0 else None
    except (StepError, BadInput) as e:
        entry["error"] = str(e)
    runner.progress("experiment %s" % label)
    return entry


def _ratio(a, b):
    """'3.2x lower' / '1.5x higher' for a relative to b."""
    if not a or not b:
        return "n/a"
    r = a / b
    return "%.3gx lower" % (1 / r) if r < 1 else "%.3gx higher" % r


def _g(e, k):
    v = e.get(k)
    return "%.3g" % v if isinstance(v, (int, float)) else "n/a"


def _sentence(gid, it):
    if any(e["error"] for e in it):
        return "Not measured: " + "; ".join(e["error"] for e in it if e["error"])
    if gid == "fixed_vs_random":
        f, r = it
        return ("Both use 4 samples per pixel. With one pattern for every pixel the same 4 light "
                "points serve all pixels, so the penumbra becomes 4 overlapping hard-edged shadows: "
                "a structured error that no number of pixels averages away (rel. MSE %s); a random "
                "pattern per pixel turns it into noise (rel. MSE %s, %s)."
                % (_g(f, "rel_mse"), _g(r, "rel_mse"), _ratio(r["rel_mse"], f["rel_mse"])))
    if gid == "grid_vs_stratified":
        parts = []
        for g, s in zip(it[0::2], it[1::2]):
            parts.append("at %d shadow rays stratified's rel. MSE is %s than the grid's (%s vs %s)"
                         % (s["shadow_rays"], _ratio(s["rel_mse"], g["rel_mse"]),
                            _g(s, "rel_mse"), _g(g, "rel_mse")))
        return ("The uniform grid puts the same regular points on the light for every pixel, so the "
                "penumbra breaks into hard-edged bands (aliasing) whose error is a bias; stratified "
                "sampling jitters one point in each cell, keeping the grid's even coverage while "
                "turning the bands into noise that averages away: " + "; ".join(parts) + ".")
    if gid == "eye_vs_shadow":
        a, b = it
        return ("The same 64 samples per pixel: 4 x 16 stratifies each eye ray's 16 shadow rays "
                "over the light, 64 x 1 gives each eye ray a single shadow ray, which cannot be "
                "stratified, and traces 16 times as many eye rays. 4 x 16: rel. MSE %s in %s s; "
                "64 x 1: rel. MSE %s in %s s; efficiency of 64 x 1 %s."
                % (_g(a, "rel_mse"), _g(a, "cpu_seconds"), _g(b, "rel_mse"), _g(b, "cpu_seconds"),
                   _ratio(b["efficiency"], a["efficiency"])))
    if gid == "area_vs_cosine":
        a, c = it
        return ("Sampling directions by projected solid angle sends most shadow rays past a small "
                "light, while area sampling puts every sample on it: at 4 x 100 the cosine "
                "estimator's rel. MSE is %s than area sampling's (%s vs %s), its efficiency %s."
                % (_ratio(c["rel_mse"], a["rel_mse"]), _g(c, "rel_mse"), _g(a, "rel_mse"),
                   _ratio(c["efficiency"], a["efficiency"])))
    return ""
