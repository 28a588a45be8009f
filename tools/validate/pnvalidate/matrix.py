"""matrix.py - the estimator x pattern matrix of one scene: pilot renders, sample allocation,
the renders (K seeds where the gates need batch means), penumbra compare's gates, and the
descriptive figures of the report's table.
"""
import math
import os

from . import budget as bud
from . import images, steps
from .runner import BadInput, StepError


class SceneRun:
    """One scene of a run: where its files go and its (cached) analytic reference."""

    def __init__(self, name, path, scene_hash, res, outdir):
        self.name, self.path, self.hash, self.res = name, path, scene_hash, res
        self.dir = os.path.join(outdir, "scenes", name)
        os.makedirs(self.dir, exist_ok=True)
        self.ref = None          # ReferenceCache.get() result
        self.pilots = {}         # estimator -> relative variance per sample
        self._ref_rgb = None

    @property
    def npix(self):
        return self.res[0] * self.res[1]

    @property
    def has_reference(self):
        return self.ref is not None and self.ref["status"] == "ok"

    def ref_rgb(self):
        if self._ref_rgb is None:
            self._ref_rgb, _ = images.read(self.ref["path"])
        return self._ref_rgb


def pilot(runner, sc, estimator, budget):
    """Relative variance per sample of an estimator on this scene, s2 = P n V_g / S^2 for the
    channel with the largest relative global variance (S = sum of the pilot's pixel values,
    V_g = sum of their variances from its variance layer, P pixels, n samples per pixel): the
    global relative standard error of an image with N samples per pixel is then sqrt(s2 / (P N)).
    Per channel, because a coloured scene's channels differ (two_lights)."""
    out = os.path.join(sc.dir, "pilot_%s.exr" % estimator)
    steps.render(runner, sc.path, out, 1, budget.pilot_rays, estimator, "independent",
                 seed=bud.seed(budget, 9001), res=sc.res)
    rgb, var = images.read(out, want_variance=True)
    steps.remove_render(out)
    runner.progress("pilot %s %s" % (sc.name, estimator))
    sums, vsums = rgb.reshape(-1, 3).sum(axis=0), var.reshape(-1, 3).sum(axis=0)
    rel = [v / (x * x) for x, v in zip(sums, vsums) if x > 0]
    return float(max(rel)) * sc.npix * budget.pilot_rays if rel else float("nan")


def _worst_channel(rep):
    chans = rep.get("statistics", {}).get("channels", [])
    if not chans:
        return None
    def absz(c):
        z = c.get("z")
        return float("inf") if z in ("inf", "-inf") else abs(z or 0.0)
    c = max(chans, key=absz)
    return {"channel": c["name"], "relative": c.get("rel_bias"), "stderr": c.get("rel_stderr"),
            "z": c.get("z") if not isinstance(c.get("z"), str) else None}


def _max_stderr(rep):
    vals = [c.get("rel_stderr") for c in rep.get("statistics", {}).get("channels", [])]
    vals = [v for v in vals if isinstance(v, (int, float)) and math.isfinite(v)]
    return max(vals) if vals else None


def _rel(path, outdir):
    return os.path.relpath(path, outdir) if path else None


def _render_all(runner, sc, cfg, rays, seeds, cdir, exrs, metas, budget):
    """The renders of one stage: with a replicated pattern, one render of K replicates (its
    seed is the stage's first; the replicates' seeds derive from it), else one per seed."""
    if cfg.replicated:
        seeds = seeds[:1]
    for seed in seeds:
        exr = os.path.join(cdir, "render_s%d.exr" % seed)
        metas.append(steps.render(runner, sc.path, exr, 1, rays, cfg.estimator, cfg.pattern,
                                  cfg.fixed, bud.seed(budget, seed), sc.res,
                                  replicates=budget.batch if cfg.replicated else 1))
        exrs.append(exr)


def _gate(runner, sc, cfg, budget, exrs, cdir, rays):
    cjson, strip = os.path.join(cdir, "compare.json"), os.path.join(cdir, "strip.png")
    classes = sc.ref.get("classes")
    extra = bud.gate_options(budget, cfg)
    if cfg.replicated and sc.ref.get("visible"):
        # the rare-event floor of a replicate's variance (docs/compare.md): samples per pixel
        # of one replicate (one eye ray at the pixel centre) and the visible fractions
        extra += ["--replicate-samples", str(rays), "--visible-fraction", sc.ref["visible"]]
    if cfg.correlated:
        rc, rep = steps.compare(runner, sc.ref["path"], None, cjson, strip, batch=exrs,
                                extra=extra, classes=classes)
    else:
        rc, rep = steps.compare(runner, sc.ref["path"], exrs[0], cjson, strip,
                                extra=extra, classes=classes)
    return rc, rep, cjson, strip


def run_config(runner, sc, cfg, budget, outdir, keep=False):
    """Renders one configuration, gates it with penumbra compare and measures it. Returns the
    report entry (docs/report-schema.json, scene.configs[]).

    Independent pattern: one render with the pilot's sample count. Randomised stratified, grid
    and QMC patterns (one render of K replicates): their variance is below the independent
    pattern's by a factor the pilot cannot know (often 10-100x), so they start with 1/16 of that
    count per replicate. For both, if compare's standard error of that first stage does not
    resolve the target, a second, independent stage (new seeds) gets the count extrapolated from
    it (variance ~ 1/n, which over-estimates the need of a pattern whose variance falls faster)
    and is the one gated; the decision reads the first stage's variance, never its mean.
    Fixed patterns correlate the pixels: one batch of K seeds at the pilot's count / K,
    resolution reported."""
    s2 = sc.pilots.get(cfg.estimator, float("nan"))
    if not math.isfinite(s2) or s2 <= 0:
        s2 = 1.0  # a black or exact image: any count resolves it; keep the minimum
    rays, k, capped = bud.plan(budget, cfg, s2, sc.npix)
    # Every configuration with independent pixels gets a second stage when its first does not
    # resolve the target: the pilot's 16-ray variance can under-state an estimator's (measured:
    # sphere_horizon area/independent resolved 0.501 % from the pilot's count).
    two_stage = not cfg.fixed
    if cfg.replicated:
        rays = bud.round_for_pattern(cfg.pattern, max(budget.min_rays, rays / 16.0))
        capped = False
    entry = {"id": cfg.id, "estimator": cfg.estimator, "pattern": cfg.pattern,
             "fixed_pattern": cfg.fixed, "spp": 1, "shadow_rays": rays,
             "renders": 1 if cfg.replicated else k, "replicates": k if cfg.replicated else 1,
             "seeds": [bud.seed(budget, s) for s in range(1, k + 1)], "stages": [], "gated": True,
             "status": "error",
             "variance_source": ("batch means over %d seeds" % k if cfg.correlated else
                                 "variance layer of %d replicates" % k if cfg.replicated else
                                 "variance layer"),
             "correlated_pixels": cfg.correlated, "capped": capped, "gates": [], "failed_gates": [],
             "error": None, "planted_bias": None}
    cdir = os.path.join(sc.dir, cfg.id)
    os.makedirs(cdir, exist_ok=True)
    exrs, metas = [], []
    try:
        _render_all(runner, sc, cfg, rays, list(range(1, k + 1)), cdir, exrs, metas, budget)
        rc, rep, cjson, strip = _gate(runner, sc, cfg, budget, exrs, cdir, rays)
        se = _max_stderr(rep) if rc != 2 else None
        entry["stages"].append({"shadow_rays": rays, "seeds": list(entry["seeds"]),
                                "resolvable_bias": budget.sigmas * se if se is not None else None})
        # Further stages, each on fresh seeds, while the last does not resolve the target (at
        # most MAX_STAGES): the count is extrapolated from the last stage's standard error with
        # variance ~ n^-beta, beta = 1 for the second stage and, for a third, the exponent the
        # first two measured, clamped to [0.5, 1] (a pattern whose variance fell slower than
        # 1/n: many_lights area/grid went from 1.98 % at 16 rays to 0.71 % at 324).
        hist = [(rays, se)]
        while (two_stage and se is not None and budget.sigmas * se > budget.target_bias
               and len(entry["stages"]) < bud.MAX_STAGES):
            beta = 1.0
            if len(hist) >= 2 and hist[-2][1] and hist[-1][1] and hist[-1][0] > hist[-2][0]:
                beta = math.log((hist[-2][1] / hist[-1][1]) ** 2) / math.log(hist[-1][0] / hist[-2][0])
                beta = min(1.0, max(0.5, beta))
            cur = hist[-1][0]
            want = cur * (se / budget.target_stderr) ** (2.0 / beta) * budget.safety
            cap = budget.max_samples / (sc.npix * k)
            entry["capped"] = want > cap
            rays2 = bud.round_for_pattern(cfg.pattern, min(want, cap))
            if rays2 <= cur:
                break
            if not keep:
                for exr in exrs:
                    steps.remove_render(exr)
            exrs, metas = [], []
            stage = len(entry["stages"])
            seeds = list(range(stage * k + 1, (stage + 1) * k + 1))
            entry["seeds"] = [bud.seed(budget, s) for s in seeds]
            entry["shadow_rays"] = rays2
            _render_all(runner, sc, cfg, rays2, seeds, cdir, exrs, metas, budget)
            rc, rep, cjson, strip = _gate(runner, sc, cfg, budget, exrs, cdir, rays2)
            se = _max_stderr(rep) if rc != 2 else None
            entry["stages"].append({"shadow_rays": rays2, "seeds": list(entry["seeds"]),
                                    "resolvable_bias": budget.sigmas * se if se is not None else None})
            hist.append((rays2, se))
        if cfg.replicated:
            entry["seeds"] = entry["seeds"][:1]
            for st in entry["stages"]:
                st["seeds"] = st["seeds"][:1]
        entry["planted_bias"] = metas[0].get("planted_bias")
        entry["compare_json"] = _rel(cjson, outdir)
        entry["strip"] = _rel(strip, outdir) if os.path.exists(strip) else None
        _fill(entry, rc, rep, exrs, metas, sc, budget)
    except (StepError, BadInput) as e:   # an output that cannot be read is this step's failure
        entry["error"] = str(e)
        entry["failed_gates"] = ["run"]
    finally:
        if not keep:
            for exr in exrs:
                steps.remove_render(exr)
    runner.progress("%s %s: %s" % (sc.name, cfg.label, entry["status"]))
    return entry


def gate_summary(entry, rc, rep, budget):
    """Copies compare's verdict into a report entry: gates, the worst channel's relative bias
    +- standard error, the smallest resolvable bias (sigmas x the largest channel stderr) and
    relMSE. Returns False when compare found bad input (nothing else to fill)."""
    if rc == 2:
        entry["status"] = "error"
        entry["error"] = rep.get("error", "bad input")
        entry["failed_gates"] = ["input"]
        return False
    entry["gates"] = [{k: g[k] for k in ("name", "passed", "value", "limit", "rule")}
                      for g in rep.get("gates", [])]
    for g in entry["gates"]:
        for k in ("value", "limit"):
            if isinstance(g[k], str):       # compare writes infinities as "inf"
                g[k] = None
    entry["failed_gates"] = [g["name"] for g in entry["gates"] if not g["passed"]]
    entry["status"] = "pass" if rc == 0 else "fail"
    entry["bias"] = _worst_channel(rep)
    se = _max_stderr(rep)
    entry["resolvable_bias"] = budget.sigmas * se if se is not None else None
    entry["resolves_target"] = se is not None and budget.sigmas * se <= budget.target_bias
    entry["relmse"] = rep.get("relmse", {}).get("value")
    entry["relmse_eps"] = rep.get("relmse", {}).get("eps")
    entry["attribution"] = attribution(rep)
    vc = rep.get("statistics", {}).get("variance_check")
    entry["variance_check"] = {k: vc.get(k) for k in ("checked", "blocks", "mean_z2", "p_low")} if vc else None
    return True


def attribution(rep):
    """compare's per-class statistics (reference --classes), the channel of largest |z| per
    class: [{"class", "pixels", "relative", "stderr", "z"}] for the classes with pixels and a
    non-zero reference sum, or None when compare had no class map."""
    out = []
    for c in rep.get("statistics", {}).get("classes", []) or []:
        if not c.get("pixels"):
            continue
        chans = [ch for ch in c["channels"] if isinstance(ch.get("sum_ref"), (int, float)) and ch["sum_ref"] > 0]
        if not chans:
            continue
        def absz(ch):
            z = ch.get("z")
            return float("inf") if isinstance(z, str) else abs(z or 0.0)
        ch = max(chans, key=absz)
        z = ch.get("z")
        out.append({"class": c["class"], "pixels": c["pixels"], "channel": ch["name"],
                    "relative": ch.get("rel_bias"), "stderr": ch.get("rel_stderr"),
                    "z": None if isinstance(z, str) else z})
    return out or None


def attribution_text(attr, limit=None):
    """'penumbra +3.10 % (z 8.2), lit +0.01 % (z 0.3)': classes by decreasing |z|."""
    if not attr:
        return ""
    items = sorted(attr, key=lambda a: -(abs(a["z"]) if a["z"] is not None else float("inf")))
    parts = []
    for a in items[:limit]:
        rel = "%+.2f %%" % (100 * a["relative"]) if a["relative"] is not None else "?"
        z = "%.1f" % a["z"] if a["z"] is not None else "inf"
        parts.append("%s %s (z %s)" % (a["class"], rel, z))
    return ", ".join(parts)


def _fill(entry, rc, rep, exrs, metas, sc, budget):
    if not gate_summary(entry, rc, rep, budget):
        return
    ref = sc.ref_rgb()
    mses = [images.rel_mse(images.read(p)[0], ref) for p in exrs]
    cpu = [m["cpu_seconds"] for m in metas]
    entry["rel_mse"] = sum(mses) / len(mses)
    entry["rel_variance_render"] = sum(m["mean_relative_variance"] for m in metas) / len(metas)
    entry["cpu_seconds"] = sum(cpu) / len(cpu)
    entry["wall_seconds"] = sum(m["wall_seconds"] for m in metas) / len(metas)
    entry["shadow_rays_cast"] = metas[0]["shadow_rays"]
    den = entry["rel_mse"] * entry["cpu_seconds"]
    entry["efficiency"] = 1.0 / den if den > 0 else None
    entry["solid_angle_fallbacks"] = metas[0].get("solid_angle_fallbacks")
