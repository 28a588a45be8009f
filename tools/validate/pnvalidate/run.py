"""run.py - one validation run: scenes -> references and pilots -> the gated matrix ->
convergence series -> the lecture's experiment -> POV-Ray cross-check -> report.json,
report.html and the console summary.
"""
import datetime
import glob
import math
import os
import resource
import signal
import subprocess
import sys
import time

from . import budget as bud
from . import convergence, distribute, experiment, external, peers, plots, povcheck, report_html, steps
from . import matrix
from .matrix import SceneRun, pilot, run_config
from .runner import BadInput, Runner, parallel, write_json

EXCLUDED_BY_DEFAULT = ("bench_heavy",)   # a 99k-triangle benchmark scene, not a validation case
EXPERIMENT_SCENE = "soft_shadow"


def canonical_scenes(source_dir):
    paths = sorted(glob.glob(os.path.join(source_dir, "scenes", "*.json")))
    return [p for p in paths if not p.endswith(".bands.json")
            and os.path.splitext(os.path.basename(p))[0] not in EXCLUDED_BY_DEFAULT]


def resolve_scene(name, source_dir):
    if os.path.isfile(name):
        return os.path.abspath(name)
    p = os.path.join(source_dir, "scenes", name + ("" if name.endswith(".json") else ".json"))
    if os.path.isfile(p):
        return p
    names = [os.path.splitext(os.path.basename(q))[0] for q in canonical_scenes(source_dir)]
    raise BadInput("%s: no such scene file or canonical scene (canonical: %s)" % (name, ", ".join(names)))


def git_version(source_dir):
    try:
        p = subprocess.run(["git", "-C", source_dir, "describe", "--always", "--dirty"],
                           stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, timeout=10)
        return p.stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


def validate(args, argv, bindir, source_dir, version):
    t0 = time.monotonic()
    out = os.path.abspath(args.out)
    os.makedirs(out, exist_ok=True)
    log = os.path.join(out, "commands.log")
    open(log, "w").close()
    runner = Runner(bindir, log, args.quiet, args.threads)
    distribute.attach(runner, args)  # under MPI: the commands spread over the ranks

    def stop(signum, frame):
        runner.cancel()
        raise KeyboardInterrupt
    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    for exe in ("penumbra", "penumbra-reference", "penumbra-compare"):
        runner.require(exe)
    peers.require(getattr(args, "peers", None), runner)  # peers.py hook
    cache_dir = os.path.abspath(args.cache or os.path.join(os.path.dirname(out), ".penumbra-cache"))
    # References use every CPU: they are few, and the longest (blinds) is on the critical path.
    cache = steps.ReferenceCache(runner, cache_dir, threads=args.cpus)
    budget = bud.restrict(bud.get(args.budget), args.estimators, args.patterns)
    budget.seed_offset = args.seed_offset
    budget.family_size = args.family_size or 0
    report = {
        "format": "penumbra-validate/1",
        "command": " ".join(["penumbra", "validate"] + list(argv)),
        "version": {"penumbra": version, "git": git_version(source_dir)},
        "created": datetime.datetime.now(datetime.timezone.utc).replace(microsecond=0).isoformat(),
        "mode": "image" if args.image else "canonical",
        "budget": {"name": budget.name, "target_bias": budget.target_bias, "sigmas": budget.sigmas,
                   "batch": budget.batch, "safety": budget.safety, "max_samples": budget.max_samples,
                   "seed_offset": budget.seed_offset,
                   "resolution": "%dx%d" % args.resolution if args.resolution else None},
        "jobs": args.jobs, "threads": args.threads, "cache": cache_dir,
        "planted_bias": os.environ.get("PENUMBRA_PLANT_BIAS") or None,
        "notes": [], "scenes": [], "experiment": None, "external": None,
    }
    if args.image:
        section, _ = external.run(runner, cache, args.image, os.path.abspath(args.scene), out, budget,
                                  resolution=args.resolution)
        report["external"] = section
    else:
        _canonical(args, runner, cache, budget, source_dir, out, report)
    report["budget"]["family_alpha"] = budget.family_alpha
    report["budget"]["gate_alpha"] = budget.gate_alpha
    report["budget"]["family_tests"] = round(math.log(1.0 - budget.family_alpha) / math.log(1.0 - budget.gate_alpha)) \
        if 0 < budget.gate_alpha < 1 else None
    report["wall_seconds"] = time.monotonic() - t0
    # CPU time of every step (children): the run's cost independent of other load on the machine
    report["cpu_seconds"] = resource.getrusage(resource.RUSAGE_CHILDREN).ru_utime + \
        resource.getrusage(resource.RUSAGE_CHILDREN).ru_stime
    if runner.pool:  # under MPI: every rank's commands
        report["distributed"] = runner.pool.stats()
        report["cpu_seconds"] = sum(report["distributed"]["rank_cpu_seconds"])
    _verdict(report)
    write_json(os.path.join(out, "report.json"), report)
    report_html.write(report, os.path.join(out, "report.html"))
    runner.close()
    _console(report, out, args.quiet)
    return report["exit_status"]


def _canonical(args, runner, cache, budget, source_dir, out, report):
    paths = [resolve_scene(s, source_dir) for s in args.scenes] or canonical_scenes(source_dir)
    scs = []
    for p in paths:
        h, film = steps.scene_info(runner, p, out)
        name = os.path.splitext(os.path.basename(p))[0]
        if any(sc.name == name for sc in scs):
            raise BadInput("%s: scene named twice" % name)
        scs.append(SceneRun(name, p, h, args.resolution or film, out))
    ests = sorted({c.estimator for c in budget.matrix})
    # 1. references (cached) and pilot renders
    tasks = [("ref", sc, None) for sc in scs] + [("pilot", sc, e) for sc in scs for e in ests]
    runner.expect_steps(len(tasks))

    def phase1(t):
        kind, sc, est = t
        if kind == "ref":
            sc.ref = cache.get(sc.path, sc.hash, sc.res)
            runner.progress("reference %s: %s%s" % (sc.name, sc.ref["status"], " (cached)" if sc.ref["cached"] else ""))
        else:
            sc.pilots[est] = pilot(runner, sc, est, budget)
    parallel(args.jobs, phase1, tasks)
    # 2. the gated matrix; the most expensive configurations first (better load balance)
    jobs = [(sc, c) for sc in scs if sc.has_reference for c in budget.matrix]
    bud.set_family(budget, [c for _, c in jobs])
    jobs.sort(key=lambda j: -j[0].pilots.get(j[1].estimator, 0))
    runner.expect_steps(len(jobs))
    results = parallel(args.jobs, lambda j: run_config(runner, j[0], j[1], budget, out, args.keep_renders), jobs)
    by_scene = {sc.name: [] for sc in scs}
    for (sc, c), r in zip(jobs, results):
        by_scene[sc.name].append(r)
    order = {c.id: i for i, c in enumerate(budget.matrix)}
    # 3. convergence series
    conv = {}
    if "convergence" not in args.skip:
        cj = [(sc, e, p) for sc in scs if sc.has_reference for e, p in budget.convergence]
        runner.expect_steps(len(cj))
        cres = parallel(args.jobs, lambda j: convergence.run_series(runner, j[0], j[1], j[2], budget.conv_counts,
                                                                       seed=bud.seed(budget, 1)), cj)
        for (sc, e, p), r in zip(cj, cres):
            conv.setdefault(sc.name, []).append(r)
    # 4. the lecture's experiment on the soft-shadow scene
    exp_sc = next((sc for sc in scs if sc.name == EXPERIMENT_SCENE), None)
    if "experiment" in args.skip:
        report["notes"].append("experiment skipped (--skip experiment)")
    elif exp_sc is None:
        report["notes"].append("experiment not run: it is defined on the soft_shadow scene, which is not in this run")
    else:
        ref = cache.get(exp_sc.path, exp_sc.hash, budget.experiment_res)
        if ref["status"] == "ok":
            runner.expect_steps(sum(len(g[2]) for g in bud.EXPERIMENT))
            report["experiment"] = experiment.run(runner, exp_sc.path, ref, budget.experiment_res, out,
                                                  seed=bud.seed(budget, 1))
        else:
            report["notes"].append("experiment not run: no reference: %s" % ref["message"])
    # 5. POV-Ray cross-check
    pov = {}
    run_pov, pov_note = peers.selected(getattr(args, "peers", None), "povray", None)  # peers.py hook
    if not run_pov:
        report["notes"].append(pov_note)
    elif "povray" in args.skip:
        report["notes"].append("POV-Ray cross-check skipped (--skip povray)")
    else:
        why = povcheck.unavailable_reason(runner, source_dir)
        if why:
            report["notes"].append("POV-Ray cross-check skipped: " + why)
        else:
            runner.expect_steps(len(povcheck.FORMS) * len(scs))
            pres = parallel(args.jobs, lambda sc: povcheck.run(runner, sc, source_dir, out), scs)
            pov = {sc.name: r for sc, r in zip(scs, pres)}
    cyc = _peer_cycles(args, runner, scs, budget, out, report)  # peers.py hook
    for sc in scs:
        report["scenes"].append(_scene_entry(sc, sorted(by_scene[sc.name], key=lambda r: order[r["id"]]),
                                             conv.get(sc.name), pov.get(sc.name), out))
        if sc.name in cyc:
            report["scenes"][-1]["cycles"] = cyc[sc.name]
    report["peers"] = {"requested": getattr(args, "peers", None), "table": peers.table(report)}


def _peer_cycles(args, runner, scs, budget, out, report):
    """6. Blender Cycles as a peer (peers.py); {scene name: report section}."""
    run_cyc, note = peers.selected(getattr(args, "peers", None), "cycles", peers.cycles_unavailable(runner))
    if not run_cyc:
        report["notes"].append(note)
        return {}
    runner.expect_steps(len(scs))
    res = parallel(args.jobs, lambda sc: peers.run_cycles(runner, sc, budget, out, len(scs), args.keep_renders), scs)
    return {sc.name: r for sc, r in zip(scs, res)}


def _scene_entry(sc, configs, series, pov, out):
    entry = {"name": sc.name, "path": sc.path, "scene_hash": sc.hash, "width": sc.res[0],
             "height": sc.res[1],
             "reference": {k: sc.ref[k] for k in ("status", "cached", "seconds", "message")},
             "configs": configs, "convergence": None,
             "povray": pov or {"status": "skipped", "note": "not run", "checks": []}}
    if not sc.has_reference:
        entry["reference"]["message"] = ("no analytic reference for this scene (%s): not gated"
                                         % sc.ref["message"])
    if sc.has_reference:
        entry["reference_png"] = os.path.relpath(_ref_png(sc), out)
    if series:
        ps = os.path.join(sc.dir, "convergence_samples.png")
        pt = os.path.join(sc.dir, "convergence_time.png")
        plots.convergence(series, "samples", "shadow rays per pixel (1 eye ray)", ps,
                          "%s: RMSE vs samples" % sc.name)
        plots.convergence(series, "cpu_seconds", "render CPU seconds", pt, "%s: RMSE vs time" % sc.name)
        entry["convergence"] = {"series": series, "plot_samples": os.path.relpath(ps, out),
                                "plot_time": os.path.relpath(pt, out)}
    return entry


def _ref_png(sc):
    from . import images
    p = os.path.join(sc.dir, "reference.png")
    rgb = sc.ref_rgb()
    images.write_png(rgb, p, images.exposure_scale(rgb))
    return p


def _verdict(report):
    """Every gated configuration must pass, every POV-Ray check that ran, and every peer check
    asked for with --peers."""
    fails = []
    for s in report["scenes"]:
        for c in s["configs"]:
            if c["status"] != "pass":
                fails.append({"scene": s["name"], "estimator": c["estimator"], "pattern": c["pattern"],
                              "fixed_pattern": c["fixed_pattern"], "gates": c["failed_gates"] or ["run"],
                              "detail": _detail(c)})
        for chk in (s.get("povray") or {}).get("checks", []):
            if not chk["passed"]:
                fails.append({"scene": s["name"], "estimator": "povray-" + chk["form"], "pattern": None,
                              "fixed_pattern": False, "gates": chk["failed_gates"] or ["run"],
                              "detail": chk.get("error") or _detail(chk)})
    # A peer's disagreement is a finding about that renderer: it fails the run when the peer
    # was asked for (--peers cycles), and is reported as a finding when it ran only because it
    # is installed (the default), so penumbra's own verdict stays its own.
    peer_fails = peers.failures(report)  # peers.py hook
    if (report.get("peers") or {}).get("requested") is None:
        for f in peer_fails:
            report["notes"].append("peer finding (not gated: --peers not given): %s / %s: %s: %s"
                                   % (f["scene"], f["estimator"], ", ".join(f["gates"]), f["detail"]))
    else:
        fails += peer_fails
    x = report.get("external")
    if x:
        for c in x["checks"]:
            if c["status"] != "pass":
                fails.append({"scene": x["scene"], "estimator": "external", "pattern": c["id"],
                              "fixed_pattern": False, "gates": c["failed_gates"] or ["run"],
                              "detail": _detail(c)})
    report["failures"] = fails
    ran = any(s["configs"] for s in report["scenes"]) or bool(x and x["checks"])
    if not ran:
        report["notes"].append("nothing was gated (no reference for any scene, or an empty matrix)")
    report["result"] = "pass" if ran and not fails else "fail"
    report["exit_status"] = 0 if report["result"] == "pass" else 1
    report["resolution"] = _resolution(report)


def _detail(c):
    """The failed gates with value and limit, then where the bias is (the pixel classes by
    decreasing |z|): 'bias by class: penumbra +3.10 % (z 8.2), lit +0.01 % (z 0.3)'."""
    if c.get("error"):
        return c["error"]
    parts = []
    for g in c.get("gates", []):
        if not g["passed"]:
            v = "inf" if g["value"] is None else "%.4g" % g["value"]
            parts.append("%s %s (limit %s)" % (g["name"], v, "%.4g" % g["limit"] if g["limit"] is not None else "-"))
    attr = matrix.attribution_text(c.get("attribution"), limit=3)
    if attr:
        parts.append("bias by class: " + attr)
    return "; ".join(parts)


def _resolution(report):
    """Smallest resolvable global bias = sigmas x the relative standard error of the global mean,
    per scene over the configurations with independent pixels (a fixed pattern correlates the
    pixels and is listed separately)."""
    tgt = report["budget"]["target_bias"]
    per, worst, capped = {}, None, []
    for s in report["scenes"]:
        vals = [c["resolvable_bias"] for c in s["configs"]
                if not c["fixed_pattern"] and c.get("resolvable_bias") is not None]
        if vals:
            per[s["name"]] = {"best": min(vals), "worst": max(vals)}
            worst = max(vals) if worst is None else max(worst, max(vals))
        capped += ["%s/%s" % (s["name"], c["id"]) for c in s["configs"] if c.get("capped")]
    x = report.get("external")
    if x:
        vals = [c["resolvable_bias"] for c in x["checks"] if c.get("resolvable_bias") is not None]
        if vals:
            per[x["scene"]] = {"best": min(vals), "worst": max(vals)}
            worst = max(vals)
    return {"target": tgt, "per_scene": per, "worst": worst, "capped": capped,
            "meets_target": worst is not None and worst <= tgt}


def _pct(v):
    return "n/a" if v is None else "%+.3f%%" % (100 * v)


def _console(report, out, quiet):
    """The summary on stdout; --quiet leaves out the per-configuration lines."""
    lines = []
    n = sum(len(s["configs"]) for s in report["scenes"])
    if report["mode"] == "image":
        lines.append("penumbra validate: external images, %.1f s wall, %.1f s CPU"
                     % (report["wall_seconds"], report["cpu_seconds"]))
    else:
        lines.append("penumbra validate: %s budget, %d scene(s), %d configuration(s), %.1f s wall, %.1f s CPU"
                     % (report["budget"]["name"], len(report["scenes"]), n, report["wall_seconds"],
                        report["cpu_seconds"]))
    if report["planted_bias"]:
        lines.append("  PLANTED BIAS in the environment: PENUMBRA_PLANT_BIAS=%s" % report["planted_bias"])
    for s in report["scenes"]:
        if s["reference"]["status"] != "ok":
            lines.append("  %-16s %s" % (s["name"], s["reference"]["message"]))
        for c in [] if quiet else s["configs"]:
            b = c.get("bias") or {}
            lines.append("  %-16s %-28s %-5s bias %s +- %s  resolves %s"
                         % (s["name"], "%s/%s%s" % (c["estimator"], c["pattern"], "/fixed" if c["fixed_pattern"] else ""),
                            c["status"], _pct(b.get("relative")), _pct(b.get("stderr")).lstrip("+"),
                            _pct(c.get("resolvable_bias")).lstrip("+")))
    x = report.get("external")
    if x:
        lines.append("  external images (%d) of %s: variance by %s" % (len(x["images"]), x["scene"], x["method"]))
        for c in x["checks"]:
            b = c.get("bias") or {}
            lines.append("  %-28s %-5s bias %s +- %s" % (c["id"], c["status"], _pct(b.get("relative")),
                                                        _pct(b.get("stderr")).lstrip("+")))
        if x["note"]:
            lines.append("note: " + x["note"])
    lines += peers.console(report)  # peers.py hook
    r = report["resolution"]
    if r["worst"] is not None:
        lines.append("smallest resolvable global bias (5 x relative stderr): %.3f%% worst, target %.2f%%: %s"
                     % (100 * r["worst"], 100 * r["target"], "met" if r["meets_target"] else "NOT met"))
        if r["capped"]:
            lines.append("  capped at %.3g samples per configuration: %s" % (report["budget"]["max_samples"], ", ".join(r["capped"])))
    for note in report["notes"]:
        lines.append("note: " + note)
    for f in report["failures"]:
        what = f["estimator"] + ("/" + f["pattern"] if f["pattern"] else "") + ("/fixed" if f["fixed_pattern"] else "")
        lines.append("FAIL %s / %s: gate %s: %s" % (f["scene"], what, ", ".join(f["gates"]), f["detail"]))
    lines.append("report: %s" % os.path.join(out, "report.html"))
    lines.append("result: %s" % report["result"].upper())
    sys.stdout.write("\n".join(lines) + "\n")
