"""external.py - `penumbra validate --image THEIRS.exr [--image ...] --scene SCENE.json`: another
renderer's image(s) of a canonical scene against the analytic reference at the image's size,
with penumbra compare's gates. How the variance of the test image is obtained:

  batch      >= 8 images: their mean, with the spread over the images (batch means; any
             variance layers are not used). Needs independent renders (different seeds).
  layer      fewer images, each with a variance layer (variance.R/G/B of the pixel mean):
             each image is gated on its own.
  fallback   fewer than 8 images, some without a variance layer: their mean, with a variance
             estimated from the spread of the residual (image - reference) over each 8 x 8
             block (images.residual_variance). It detects a global bias and biases constant
             over blocks (scaled light, missing cosine, regional errors); it cannot detect an
             error that varies from pixel to pixel like noise, and it assumes independent
             pixels: denoised, filtered or shared-pattern images have correlated noise whose
             block spread underestimates the variance of block sums (false alarms), and the
             per-pixel gate tests pixels against their own block's spread (weak).
Every input is first rewritten as float32 R,G,B (+ variance layer when present), so an RGBA
or half-float file from another renderer compares like ours.
"""
import os

import numpy as np

from . import budget as bud
from . import images, steps
from .matrix import SceneRun, gate_summary
from .runner import BadInput

FALLBACK_NOTE = ("single image without a variance layer: variance estimated from the residual's "
                 "spread over 8x8 blocks. Detects a global bias and biases constant over blocks; "
                 "cannot detect pixel-to-pixel errors that look like noise; assumes independent "
                 "pixels (denoised, filtered or shared-pattern images give false alarms). Give 8 "
                 "or more independent renders (repeat --image) or a variance layer for full gates.")


def run(runner, cache, paths, scene, outdir, budget, resolution=None):
    """Returns (report scene entry, entries); raises BadInput for unusable inputs: integer or
    non-linear pixels, and an image whose size is not the scene's film (or `resolution`, the
    size the user says the images were rendered at): a resampled image is a footprint average,
    not the pixel-centre values the reference holds."""
    for p in paths:
        why = images.encoding_problem(p)
        if why:
            raise BadInput(why)
    sizes = [images.size(p) for p in paths]
    for p, s in zip(paths, sizes):
        if s != sizes[0]:
            raise BadInput("%s: size %dx%d differs from %s (%dx%d)"
                           % (p, s[0], s[1], paths[0], sizes[0][0], sizes[0][1]))
    res = sizes[0]
    scene_hash, film = steps.scene_info(runner, scene, outdir)
    want = tuple(resolution) if resolution else tuple(film)
    if tuple(res) != want:
        raise BadInput("%s: size %dx%d is not the %s %dx%d; a resized image is not the pixel-centre "
                       "values the reference holds (render at that size, or pass --resolution %dx%d "
                       "if the image was rendered at %dx%d)"
                       % (paths[0], res[0], res[1], "--resolution" if resolution else "scene's film",
                          want[0], want[1], res[0], res[1], res[0], res[1]))
    name = os.path.splitext(os.path.basename(scene))[0]
    sc = SceneRun(name, scene, scene_hash, res, outdir)
    sc.ref = cache.get(scene, scene_hash, res)
    if not sc.has_reference:
        raise BadInput("%s: no analytic reference for this scene: %s" % (scene, sc.ref["message"]))
    xdir = os.path.join(outdir, "external")
    os.makedirs(xdir, exist_ok=True)
    rgbs, vars_ = [], []
    norm = []
    for i, p in enumerate(paths):
        rgb, var = images.read(p, want_variance=True)
        q = os.path.join(xdir, "input_%d.exr" % (i + 1))
        images.write_exr(q, rgb, var)
        rgbs.append(rgb)
        vars_.append(var)
        norm.append(q)
    k = len(paths)
    bud.set_family(budget, k if k < budget.batch and all(v is not None for v in vars_) else 1)
    entries = []
    if k >= budget.batch:
        method = "batch"
        entries.append(_gate(runner, sc, budget, "images-batch", paths, xdir, outdir, batch=norm))
    elif all(v is not None for v in vars_):
        method = "layer"
        for i, q in enumerate(norm):
            entries.append(_gate(runner, sc, budget, "image-%d" % (i + 1), [paths[i]], xdir, outdir, test=q))
    else:
        method = "fallback"
        mean = np.mean(rgbs, axis=0)
        var = images.residual_variance(mean, sc.ref_rgb(), block=8)
        m_path = os.path.join(xdir, "mean.exr") if k > 1 else norm[0]
        if k > 1:
            images.write_exr(m_path, mean)
        v_path = os.path.join(xdir, "fallback_variance.exr")
        images.write_exr(v_path, var)
        entries.append(_gate(runner, sc, budget, "images-fallback" if k > 1 else "image-fallback",
                             paths, xdir, outdir, test=m_path, test_var=v_path,
                             extra=["--no-variance-check"]))
    runner.progress("external images: %s" % method)
    section = {"scene": name, "scene_path": scene, "scene_hash": scene_hash, "width": res[0],
               "height": res[1], "images": [os.path.abspath(p) for p in paths], "method": method,
               "note": FALLBACK_NOTE if method == "fallback" else None,
               "reference": {k2: sc.ref[k2] for k2 in ("status", "cached", "seconds", "message")},
               "checks": entries}
    return section, entries


def _gate(runner, sc, budget, cid, inputs, xdir, outdir, test=None, batch=None, test_var=None, extra=()):
    """One comparison. The fallback variance comes from the residual itself, so checking the
    variance's calibration against that residual would be circular: it passes
    --no-variance-check."""
    cjson = os.path.join(xdir, "compare_%s.json" % cid)
    strip = os.path.join(xdir, "strip_%s.png" % cid)
    rc, rep = steps.compare(runner, sc.ref["path"], test, cjson, strip, batch=batch, test_var=test_var,
                            extra=bud.gate_options(budget) + list(extra), classes=sc.ref.get("classes"))
    entry = {"id": cid, "inputs": [os.path.abspath(p) for p in inputs], "gated": True,
             "status": "error", "gates": [], "failed_gates": [], "error": None,
             "compare_json": os.path.relpath(cjson, outdir),
             "strip": os.path.relpath(strip, outdir) if os.path.exists(strip) else None}
    if gate_summary(entry, rc, rep, budget):
        ref = sc.ref_rgb()
        t, _ = images.read(batch[0] if batch else test)
        if batch:
            t = np.mean([images.read(b)[0] for b in batch], axis=0)
        entry["rel_mse"] = images.rel_mse(t, ref)
    return entry
