"""peers.py - established renderers as peers in `penumbra validate --peers LIST`: which peers run,
the Blender Cycles check of each scene, and the peer table (scene x peer x light type -> relative
bias +- stderr, z, verdict, seconds, strip) of report.json and report.html. The POV-Ray rows come
from the POV-Ray cross-check (povcheck.py), which is systematic (bands), not statistical.

Cycles (docs/cycles.md): a scene Cycles cannot express exactly is listed as "not expressible by
Cycles" with penumbra export-cycles' reason. Otherwise K = budget.batch seeds are rendered in one
Blender process and gated against the analytic reference with batch means (Cycles writes no
variance). Two stages on disjoint seeds: a pilot batch at PILOT_SPP measures the standard error,
the gated batch (seeds K+1 .. 2K) gets the sample count that resolves the budget's target bias
at its sigmas (variance ~ 1/spp, conservative for Cycles' QMC, which converges faster), capped
at MAX_SAMPLES. Both stages' biases are reported: a bias that is real is the same in both.
"""
import json
import math
import os

from . import steps
from .matrix import attribution
from .runner import StepError

PEERS = ("povray", "cycles")
PILOT_SPP = 16
MAX_SAMPLES = 2e8          # Cycles camera samples per scene and stage: ~140 CPU-s at ~700 ns each
FAMILY_ALPHA = 0.01        # false-alarm rate of all Cycles checks of a run together


def parse(value):
    """--peers: a comma-separated subset of PEERS, 'none', or None (every installed peer).
    Raises ValueError with the message for the usage line."""
    if value is None:
        return None
    items = [v for v in value.split(",") if v]
    if items == ["none"]:
        return []
    for v in items:
        if v not in PEERS:
            raise ValueError("--peers: unknown peer '%s' (one of %s, or none)" % (v, ", ".join(PEERS)))
    return items


def cycles_unavailable(runner):
    """None when the Cycles peer can run, else why not."""
    import shutil
    for exe in ("penumbra-cycles", "penumbra-export-cycles"):
        if not runner.has(exe):
            return "%s is not built" % exe
    if not shutil.which(os.environ.get("PENUMBRA_BLENDER") or "blender"):
        return "Blender is not installed (Debian package blender; tools/dev/setup-deps.sh)"
    return None


def require(requested, runner):
    """Raises BadInput (one line) when --peers names Cycles and it cannot run: before any work."""
    from .runner import BadInput
    why = cycles_unavailable(runner) if requested and "cycles" in requested else None
    if why:
        raise BadInput("--peers cycles: " + why)


def selected(requested, name, unavailable):
    """(run it, note): requested None means every installed peer; a requested peer that is not
    installed is a note (and, for Cycles, a failure in CI: see run.py)."""
    if requested is not None and name not in requested:
        return False, "%s peer not requested (--peers)" % name
    if unavailable:
        return False, "%s peer skipped: %s" % (name, unavailable)
    return True, None


def light_types(scene_path):
    with open(scene_path) as f:
        return [l["type"] for l in json.load(f)["lights"]]


def _alpha_options(n_checks):
    a = 1.0 - (1.0 - FAMILY_ALPHA) ** (1.0 / (3 * max(1, n_checks)))
    s = "%.6g" % a
    return ["--alpha-global", s, "--alpha-block", s, "--p-chi2", s], a


def expressible(runner, sc):
    """(True, None) or (False, export-cycles' one-line reason)."""
    py = os.path.join(sc.dir, "cycles", "scene.py")
    os.makedirs(os.path.dirname(py), exist_ok=True)
    rc, _, err, _ = runner.run([runner.exe("penumbra-export-cycles"), sc.path, "-o", py], expect=(0, 2))
    msg = err.strip().splitlines()[-1] if err.strip() else ""
    if rc == 2:
        return False, msg.split("not expressible by Cycles: ", 1)[-1] or "refused"
    # "penumbra export-cycles: wrote X (1 area lamps, 0 emissive meshes, 2 meshes, 4 triangles)"
    return True, msg[msg.find("(") + 1:msg.rfind(")")] if "(" in msg else None


def _stage(runner, sc, spp, seed0, k, cdir, tag, alpha_opts):
    out = os.path.join(cdir, "%s.exr" % tag)
    args = [runner.exe("penumbra-cycles"), sc.path, "-o", out, "--spp", str(spp), "--seed", str(seed0),
            "--batch", str(k), "--resolution", "%dx%d" % tuple(sc.res), "--threads", str(runner.threads),
            "--quiet"]
    plant = os.environ.get("PENUMBRA_CYCLES_PLANT_POWER")  # test-only: a planted lamp-power error
    if plant:
        args += ["--plant-power-scale", plant]
    runner.run(args)
    with open(os.path.splitext(out)[0] + ".json") as f:
        meta = json.load(f)
    exrs = [o["file"] for o in meta["outputs"]]
    cjson, strip = os.path.join(cdir, "compare_%s.json" % tag), os.path.join(cdir, "strip_%s.png" % tag)
    rc, rep = steps.compare(runner, sc.ref["path"], None, cjson, strip, batch=exrs, extra=alpha_opts,
                            classes=sc.ref.get("classes"))
    return rc, rep, meta, exrs, cjson, strip


def _worst(rep):
    chans = rep.get("statistics", {}).get("channels", [])
    if not chans:
        return {"channel": None, "relative": None, "stderr": None, "z": None}

    def absz(c):
        z = c.get("z")
        return float("inf") if isinstance(z, str) else abs(z or 0.0)
    c = max(chans, key=absz)
    z = c.get("z")
    return {"channel": c["name"], "relative": c.get("rel_bias"), "stderr": c.get("rel_stderr"),
            "z": None if isinstance(z, str) else z}


def run_cycles(runner, sc, budget, outdir, n_checks, keep=False):
    """The report's scene.cycles section (docs/report-schema.json)."""
    entry = {"status": "error", "light_types": light_types(sc.path), "expressible": None, "reason": None,
             "stages": [], "gates": [], "failed_gates": [], "bias": None, "seconds": 0.0, "strip": None,
             "error": None, "planted_power_scale": os.environ.get("PENUMBRA_CYCLES_PLANT_POWER") or None,
             "attribution": None}
    try:
        ok, why = expressible(runner, sc)
        entry["expressible"] = ok
        entry["exported"] = why if ok else None
        if not ok:
            entry["status"] = "not expressible"
            entry["reason"] = why
            runner.progress("cycles %s: not expressible" % sc.name)
            return entry
        if not sc.has_reference:
            entry["status"] = "skipped"
            entry["reason"] = "no analytic reference"
            return entry
        k = budget.batch
        target_se = budget.target_bias / budget.sigmas
        alpha_opts, alpha = _alpha_options(n_checks)
        entry["gate_alpha"] = alpha
        cdir = os.path.join(sc.dir, "cycles")
        cap = max(1, int(MAX_SAMPLES / (sc.npix * k)))
        rc, rep, meta, exrs, cjson, strip = _stage(runner, sc, PILOT_SPP, 1, k, cdir, "pilot", alpha_opts)
        se = _worst(rep)["stderr"] if rc != 2 else None
        entry["stages"].append(_stage_entry(PILOT_SPP, 1, k, rc, rep, meta, budget))
        entry["seconds"] += meta["process_wall_s"]
        _cleanup(exrs, keep)
        spp = PILOT_SPP
        if se and budget.sigmas * se > budget.target_bias:
            spp = 1 << max(0, math.ceil(math.log2(PILOT_SPP * (se / target_se) ** 2 * budget.safety)))
        entry["capped"] = spp > cap
        spp = min(spp, cap)
        rc, rep, meta, exrs, cjson, strip = _stage(runner, sc, spp, k + 1, k, cdir, "gated", alpha_opts)
        entry["stages"].append(_stage_entry(spp, k + 1, k, rc, rep, meta, budget))
        entry["seconds"] += meta["process_wall_s"]
        _cleanup(exrs, keep)
        entry["blender_version"] = meta.get("blender_version")
        entry["cycles_settings"] = meta.get("cycles_settings")
        entry["spp"], entry["renders"] = spp, k
        entry["compare_json"] = os.path.relpath(cjson, outdir)
        entry["strip"] = os.path.relpath(strip, outdir) if os.path.exists(strip) else None
        entry["attribution"] = attribution(rep)
        if rc == 2:
            entry["error"] = rep.get("error", "bad input")
            entry["failed_gates"] = ["input"]
        else:
            entry["gates"] = [{g: x[g] for g in ("name", "passed", "value", "limit")} for x in rep.get("gates", [])]
            for g in entry["gates"]:
                for key in ("value", "limit"):
                    if isinstance(g[key], str):
                        g[key] = None
            entry["failed_gates"] = [g["name"] for g in entry["gates"] if not g["passed"]]
            entry["status"] = "pass" if rc == 0 else "fail"
            entry["bias"] = _worst(rep)
            entry["resolvable_bias"] = entry["stages"][-1]["resolvable_bias"]
    except (StepError, OSError, ValueError, KeyError) as e:
        entry["error"] = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        entry["failed_gates"] = entry["failed_gates"] or ["run"]
    runner.progress("cycles %s: %s" % (sc.name, entry["status"]))
    return entry


def _stage_entry(spp, seed0, k, rc, rep, meta, budget):
    w = _worst(rep) if rc != 2 else {"relative": None, "stderr": None, "z": None, "channel": None}
    return {"spp": spp, "seeds": list(range(seed0, seed0 + k)), "passed": rc == 0, "bias": w,
            "resolvable_bias": budget.sigmas * w["stderr"] if w["stderr"] is not None else None,
            "process_wall_s": meta.get("process_wall_s"), "render_s": meta.get("render_s")}


def _cleanup(exrs, keep):
    if keep:
        return
    for p in exrs:
        steps.remove_render(p)


# ---- the peer table -------------------------------------------------------------------------

def table(report):
    """Rows of report.json's peers.table: one per scene x peer (the light types of the scene)."""
    rows = []
    for s in report["scenes"]:
        types = ", ".join(sorted(set(light_types(s["path"])))) if os.path.exists(s["path"]) else None
        p = s.get("povray") or {}
        for c in p.get("checks", []):
            f = c.get("figures", {})
            b = f.get("brightness")
            rows.append({"scene": s["name"], "peer": "povray-" + c["form"], "light_types": types,
                         "relative_bias": None if b is None else b - 1.0, "stderr": None, "z": None,
                         "verdict": "pass" if c["passed"] else "fail", "seconds": c.get("pov_seconds"),
                         "strip": c.get("strip"), "kind": "systematic (bands)", "note": c.get("error")})
        c = s.get("cycles")
        if c:
            b = c.get("bias") or {}
            note = c.get("reason") or c.get("error")
            if c.get("stages") and len(c["stages"]) > 1:
                p0 = c["stages"][0]["bias"]
                if p0.get("relative") is not None:
                    note = (note + "; " if note else "") + "pilot batch (seeds %d-%d, %d spp): %+.3g%% +- %.2g%%" % (
                        c["stages"][0]["seeds"][0], c["stages"][0]["seeds"][-1], c["stages"][0]["spp"],
                        100 * p0["relative"], 100 * p0["stderr"])
            rows.append({"scene": s["name"], "peer": "cycles",
                         "light_types": types + (" (Cycles: %s)" % c["exported"] if c.get("exported") else ""),
                         "relative_bias": b.get("relative"), "stderr": b.get("stderr"), "z": b.get("z"),
                         "verdict": c["status"], "seconds": c.get("seconds"), "strip": c.get("strip"),
                         "kind": "statistical (batch means over %d seeds)" % c.get("renders", 0)
                         if c.get("renders") else None,
                         "spp": c.get("spp"), "resolvable_bias": c.get("resolvable_bias"), "note": note,
                         "attribution": c.get("attribution")})
    return rows


def failures(report):
    """Failure entries (run.py's _verdict format) of the Cycles checks that ran and failed."""
    out = []
    for s in report["scenes"]:
        c = s.get("cycles")
        if c and c["status"] in ("fail", "error"):
            out.append({"scene": s["name"], "estimator": "cycles", "pattern": None, "fixed_pattern": False,
                        "gates": c["failed_gates"] or ["run"],
                        "detail": c.get("error") or "; ".join(
                            "%s %s (limit %s)" % (g["name"], "inf" if g["value"] is None else "%.4g" % g["value"],
                                                  "-" if g["limit"] is None else "%.4g" % g["limit"])
                            for g in c["gates"] if not g["passed"])})
    return out


def console(report):
    """The peer table's lines for the console summary."""
    lines = []
    for r in (report.get("peers") or {}).get("table") or []:
        if r["relative_bias"] is None:
            lines.append("  %-16s %-28s %s%s" % (r["scene"], r["peer"], r["verdict"],
                                                ": " + r["note"] if r.get("note") else ""))
        else:
            lines.append("  %-16s %-28s %-5s bias %+.3f%%%s%s" % (
                r["scene"], r["peer"], r["verdict"], 100 * r["relative_bias"],
                " +- %.3f%%" % (100 * r["stderr"]) if r.get("stderr") is not None else "",
                " (z %.2f)" % r["z"] if r.get("z") is not None else ""))
    return lines


def html(report, e, pct, num, img, status):
    """The report's peer table section (report_html's helpers passed in)."""
    rows = (report.get("peers") or {}).get("table") or []
    if not rows:
        return []
    out = ['<h2 id="peers">Peers: established renderers against the exact reference</h2>',
           '<p class="note">Cycles: batch means over K seeds (statistical: bias +- stderr, z); POV-Ray: '
           "systematic comparison with calibrated bands (brightness ratio - 1 shown as bias). "
           "docs/cycles.md, docs/povray.md.</p>",
           "<table><tr><th class=l>scene</th><th class=l>peer</th><th class=l>light types</th>"
           "<th>rel. bias +- stderr</th><th>z</th><th>spp</th><th>resolves</th><th class=l>verdict</th>"
           "<th>seconds</th><th class=l>note</th></tr>"]
    for r in rows:
        bias = pct(r["relative_bias"], True) + (" +- " + pct(r["stderr"]) if r.get("stderr") is not None else "")
        out.append("<tr><td class=l>%s</td><td class=l>%s</td><td class=l>%s</td><td>%s</td><td>%s</td>"
                   "<td>%s</td><td>%s</td><td class=l>%s</td><td>%s</td><td class=l>%s</td></tr>"
                   % (e(r["scene"]), e(r["peer"]), e(r["light_types"]), bias, num(r.get("z"), "%.2f"),
                      e(r.get("spp") or ""), pct(r.get("resolvable_bias")), status(r["verdict"]),
                      num(r.get("seconds"), "%.1f"), e(r.get("note"))))
    out.append("</table>")
    for r in rows:
        if r.get("strip") and r["peer"] == "cycles":
            out.append("<p>%s / %s:</p>%s" % (e(r["scene"]), e(r["peer"]), img(r["strip"], alt=r["scene"])))
    return out
