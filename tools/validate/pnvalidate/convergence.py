"""convergence.py - RMSE against the exact reference as the sample count grows, per estimator x
pattern, and the fitted log-log slope (Monte Carlo: -1/2; stratified and QMC patterns steeper
where the integrand is smooth).
"""
import math
import os

from . import images, steps
from .runner import BadInput, StepError


def _slope(xs, ys):
    """Least-squares slope of log y on log x (None with fewer than 2 usable points)."""
    pts = [(math.log(x), math.log(y)) for x, y in zip(xs, ys) if x > 0 and y > 0]
    if len(pts) < 2:
        return None
    mx = sum(p[0] for p in pts) / len(pts)
    my = sum(p[1] for p in pts) / len(pts)
    sxx = sum((p[0] - mx) ** 2 for p in pts)
    return sum((p[0] - mx) * (p[1] - my) for p in pts) / sxx if sxx > 0 else None


def run_series(runner, sc, estimator, pattern, counts, seed=1):
    """Renders the scene at every shadow-ray count (1 eye ray at the pixel centre, seed 1) and
    measures RMSE and relative RMSE against the reference, with the render's CPU time."""
    cdir = os.path.join(sc.dir, "convergence")
    os.makedirs(cdir, exist_ok=True)
    ref = sc.ref_rgb()
    mean_ref = float(ref.mean())
    pts = []
    try:
        for m in counts:
            exr = os.path.join(cdir, "%s-%s-%d.exr" % (estimator, pattern, m))
            meta = steps.render(runner, sc.path, exr, 1, m, estimator, pattern, seed=seed, res=sc.res)
            rgb, _ = images.read(exr)
            steps.remove_render(exr)
            e = images.rmse(rgb, ref)
            pts.append({"samples": m, "cpu_seconds": meta["cpu_seconds"], "rmse": e,
                        "rel_rmse": e / mean_ref if mean_ref > 0 else None})
        error = None
    except (StepError, BadInput) as e:
        error = str(e)
    runner.progress("convergence %s %s/%s" % (sc.name, estimator, pattern))
    return {"estimator": estimator, "pattern": pattern, "points": pts, "error": error,
            "slope_samples": _slope([p["samples"] for p in pts], [p["rmse"] for p in pts]),
            "slope_time": _slope([p["cpu_seconds"] for p in pts], [p["rmse"] for p in pts])}
