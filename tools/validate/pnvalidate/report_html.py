"""report_html.py - DIR/report.html from the report dictionary (the same data as report.json):
self-contained (inline CSS, no script, no network), images as files in DIR referenced by
relative paths.
"""
import html
import os

from . import peers
from .matrix import attribution_text

from .runner import write_text

CSS = """
body{font:14px/1.45 system-ui,sans-serif;margin:24px auto;max-width:1180px;color:#222;padding:0 12px}
h1{font-size:22px}h2{font-size:18px;border-bottom:1px solid #ccc;padding-bottom:3px;margin-top:34px}
h3{font-size:15px;margin-top:22px}
table{border-collapse:collapse;margin:8px 0;font-size:12.5px}
th,td{border:1px solid #ddd;padding:3px 7px;text-align:right}th{background:#f3f3f3}
td.l,th.l{text-align:left}
.pass{color:#0a7d28;font-weight:600}.fail{color:#b00020;font-weight:600}.skip{color:#777}
.badge{display:inline-block;padding:3px 12px;border-radius:4px;color:#fff;font-weight:700}
.badge.pass{background:#0a7d28;color:#fff}.badge.fail{background:#b00020;color:#fff}
.warn{background:#fff3cd;border:1px solid #e0c060;padding:6px 10px;margin:8px 0}
.note{color:#555;font-size:12.5px}
img.strip{max-width:100%;border:1px solid #ccc}
.row{display:flex;flex-wrap:wrap;gap:12px}
figure{margin:0}figcaption{font-size:12px;color:#444;max-width:260px}
img.px{image-rendering:pixelated;width:256px;height:auto;border:1px solid #ccc}
img.plot{max-width:49%;border:1px solid #eee}
code{background:#f5f5f5;padding:0 3px}
details{margin:6px 0}
"""


def e(x):
    return html.escape("" if x is None else str(x))


def num(v, fmt="%.3g"):
    return "n/a" if v is None else fmt % v


def pct(v, signed=False):
    if v is None:
        return "n/a"
    return ("%+.3f%%" if signed else "%.3f%%") % (100 * v)


def status(s):
    cls = {"pass": "pass", "ok": "pass", "fail": "fail", "error": "fail"}.get(s, "skip")
    return '<span class="%s">%s</span>' % (cls, e(s))


def img(src, cls="strip", alt=""):
    return '<img class="%s" src="%s" alt="%s">' % (cls, e(src), e(alt)) if src else ""


def write(report, path):
    parts = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
             "<title>penumbra validate: %s</title>" % e(report["result"]),
             "<style>%s</style></head><body>" % CSS]
    parts += _summary(report)
    if report.get("experiment"):
        parts += _experiment(report["experiment"])
    for s in report["scenes"]:
        parts += _scene(s, report)
    parts += peers.html(report, e, pct, num, img, status)  # peers.py hook
    if report.get("external"):
        parts += _external(report["external"])
    parts += _definitions(report)
    parts.append("</body></html>")
    write_text(path, "\n".join(parts) + "\n")


def _summary(r):
    out = ["<h1>penumbra validate: direct lighting against the exact reference</h1>",
           '<p><span class="badge %s">%s</span> &nbsp; budget <b>%s</b>, %.1f s wall, %.1f s CPU, %d job(s) x %d thread(s)</p>'
           % (r["result"], e(r["result"].upper()), e(r["budget"]["name"]), r["wall_seconds"], r["cpu_seconds"],
              r["jobs"], r["threads"]),
           "<p class=\"note\">command: <code>%s</code><br>version: penumbra %s, git %s; created %s</p>"
           % (e(r["command"]), e(r["version"]["penumbra"]), e(r["version"]["git"]), e(r["created"]))]
    if r.get("planted_bias"):
        out.append('<div class="warn">A planted bias was active: <code>PENUMBRA_PLANT_BIAS=%s</code> '
                   "(a deliberate bug for testing the validator).</div>" % e(r["planted_bias"]))
    if r["failures"]:
        out.append("<h3>Failures</h3><table><tr><th class=l>scene</th><th class=l>estimator / pattern</th>"
                   "<th class=l>gates</th><th class=l>detail</th></tr>")
        for f in r["failures"]:
            what = f["estimator"] + (" / " + f["pattern"] if f["pattern"] else "") + (" (fixed)" if f["fixed_pattern"] else "")
            out.append("<tr><td class=l>%s</td><td class=l>%s</td><td class=l>%s</td><td class=l>%s</td></tr>"
                       % (e(f["scene"]), e(what), e(", ".join(f["gates"])), e(f["detail"])))
        out.append("</table>")
    res = r["resolution"]
    if res["per_scene"]:
        out.append("<h3>Smallest resolvable global bias</h3><p>5 x the relative standard error of the "
                   "global mean, over the configurations with independent pixels (target %s: %s).</p>"
                   % (pct(res["target"]), "met" if res["meets_target"] else "<b>not met</b>"))
        out.append("<table><tr><th class=l>scene</th><th>best</th><th>worst</th></tr>")
        for name, v in res["per_scene"].items():
            out.append("<tr><td class=l>%s</td><td>%s</td><td>%s</td></tr>" % (e(name), pct(v["best"]), pct(v["worst"])))
        out.append("</table>")
        if res["capped"]:
            out.append('<p class="note">Capped at %.3g samples per configuration (so not resolving the target): %s</p>'
                       % (r["budget"]["max_samples"], e(", ".join(res["capped"]))))
    if r["notes"]:
        out.append("<ul class=note>" + "".join("<li>%s</li>" % e(n) for n in r["notes"]) + "</ul>")
    return out


def _experiment(x):
    out = ['<h2 id="experiment">The lecture\'s experiment (soft-shadow scene, %dx%d)</h2>' % tuple(x["resolution"]),
           '<p class="note">%s</p>' % e(x["note"]),
           '<div class="row"><figure>%s<figcaption>exact reference</figcaption></figure></div>'
           % img(x["reference_png"], "px", "reference")]
    for g in x["groups"]:
        out.append("<h3>%s</h3><p>%s</p>" % (e(g["title"]), e(g["sentence"])))
        out.append('<div class="row">')
        for it in g["items"]:
            cap = "%s: rel. MSE %s, %s s, efficiency %s" % (it["label"], num(it["rel_mse"]),
                                                            num(it["cpu_seconds"]), num(it["efficiency"]))
            out.append("<figure>%s<figcaption>%s</figcaption></figure>" % (img(it["image"], "px", it["label"]), e(cap)))
        out.append("</div>")
        out.append("<table><tr><th class=l>configuration</th><th>eye x shadow</th><th>rel. MSE vs exact</th>"
                   "<th>render's own rel. variance</th><th>CPU s</th><th>efficiency</th></tr>")
        for it in g["items"]:
            out.append("<tr><td class=l>%s</td><td>%d x %d</td><td>%s</td><td>%s</td><td>%s</td><td>%s</td></tr>"
                       % (e(it["label"]), it["spp"], it["shadow_rays"], num(it["rel_mse"]),
                          num(it["rel_variance_render"]), num(it["cpu_seconds"]), num(it["efficiency"])))
        out.append("</table>")
    return out


def _config_table(configs):
    out = ["<table><tr><th class=l>estimator / pattern</th><th>spp x rays</th><th>renders</th>"
           "<th>rel. bias +- stderr</th><th>z</th><th>resolves</th><th>relMSE (eps .01)</th>"
           "<th>rel. MSE vs exact</th><th>render's rel. variance</th><th>CPU s / render</th>"
           "<th>efficiency</th><th class=l>gates</th><th class=l>bias by pixel class</th></tr>"]
    for c in configs:
        b = c.get("bias") or {}
        gates = c["error"] if c.get("error") else ", ".join(
            "%s%s" % (g["name"], "" if g["passed"] else " FAILED") for g in c["gates"])
        renders = "%d%s" % (c["renders"], " (2nd batch)" if len(c.get("stages", [])) > 1 else "")
        if c.get("replicates", 1) > 1:
            renders += " x %d replicates" % c["replicates"]
        out.append("<tr><td class=l>%s %s%s</td><td>%d x %d</td><td>%s</td><td>%s +- %s</td><td>%s</td>"
                   "<td>%s</td><td>%s</td><td>%s</td><td>%s</td><td>%s</td><td>%s</td><td class=l>%s</td>"
                   "<td class=l>%s</td></tr>"
                   % (status(c["status"]), e(c["estimator"] + " / " + c["pattern"]),
                      " (fixed)" if c["fixed_pattern"] else "", c["spp"], c["shadow_rays"], renders,
                      pct(b.get("relative"), True), pct(b.get("stderr")), num(b.get("z"), "%.2f"),
                      pct(c.get("resolvable_bias")), num(c.get("relmse")), num(c.get("rel_mse")),
                      num(c.get("rel_variance_render")), num(c.get("cpu_seconds")), num(c.get("efficiency")),
                      e(gates), e(attribution_text(c.get("attribution")))))
    out.append("</table>")
    return out


def _scene(s, r):
    out = ['<h2 id="scene-%s">Scene %s <span class="note">(%dx%d, hash %s)</span></h2>'
           % (e(s["name"]), e(s["name"]), s["width"], s["height"], e(s["scene_hash"]))]
    ref = s["reference"]
    if ref["status"] != "ok":
        out.append('<div class="warn">%s</div>' % e(ref["message"]))
        return out
    out.append('<p class="note">analytic reference: %s</p>'
               % ("from the cache" if ref["cached"] else "computed in %.2f s" % (ref["seconds"] or 0)))
    first = next((c for c in s["configs"] if c.get("strip")), None)
    if first:
        out.append("<p>reference | render | |error| heatmap | block-z map, for %s:</p>%s"
                   % (e(first["estimator"] + " / " + first["pattern"]), img(first["strip"], alt="strip")))
    out += _config_table(s["configs"])
    others = [c for c in s["configs"] if c.get("strip") and c is not first]
    if others:
        out.append("<details><summary>strips of every configuration</summary>")
        for c in others:
            out.append("<p>%s</p>%s" % (e(c["id"]), img(c["strip"], alt=c["id"])))
        out.append("</details>")
    conv = s.get("convergence")
    if conv:
        out.append("<h3>Convergence</h3><p>%s %s</p>" % (img(conv["plot_samples"], "plot", "RMSE vs samples"),
                                                          img(conv["plot_time"], "plot", "RMSE vs time")))
        out.append("<table><tr><th class=l>estimator / pattern</th><th>slope vs samples</th><th>slope vs time</th></tr>")
        for se in conv["series"]:
            out.append("<tr><td class=l>%s / %s</td><td>%s</td><td>%s</td></tr>"
                       % (e(se["estimator"]), e(se["pattern"]), num(se["slope_samples"], "%.2f"),
                          num(se["slope_time"], "%.2f")))
        out.append("</table>")
    out += _povray(s.get("povray"))
    return out


def _povray(p):
    if not p:
        return []
    out = ["<h3>POV-Ray cross-check: %s</h3>" % status(p["status"])]
    if p.get("note"):
        out.append('<p class="note">%s</p>' % e(p["note"]))
    if p["checks"]:
        out.append("<table><tr><th class=l>form</th><th class=l>against</th><th>brightness ratio</th>"
                   "<th>median rel.</th><th>p99 rel.</th><th>frac > 10 %</th><th>POV-Ray s</th><th class=l>result</th></tr>")
        for c in p["checks"]:
            f = c.get("figures", {})
            out.append("<tr><td class=l>%s</td><td class=l>%s</td><td>%s</td><td>%s</td><td>%s</td><td>%s</td>"
                       "<td>%s</td><td class=l>%s</td></tr>"
                       % (e(c["form"]), e(c.get("against")), num(f.get("brightness"), "%.5f"), num(f.get("median")),
                          num(f.get("p99")), num(f.get("frac_large")), num(c.get("pov_seconds"), "%.1f"),
                          e(c.get("error") or ("pass" if c["passed"] else "FAILED: " + ", ".join(c["failed_gates"])))))
        out.append("</table>")
        for c in p["checks"]:
            if c.get("strip"):
                out.append("<p>%s:</p>%s" % (e(c["form"]), img(c["strip"], alt=c["form"])))
    return out


def _external(x):
    out = ['<h2 id="external">External images of %s (%dx%d)</h2>' % (e(x["scene"]), x["width"], x["height"]),
           "<p>%d image(s): %s. Variance of the test image: <b>%s</b>.</p>"
           % (len(x["images"]), e(", ".join(os.path.basename(p) for p in x["images"])), e(x["method"]))]
    if x.get("note"):
        out.append('<div class="warn">Fallback: %s</div>' % e(x["note"]))
    out.append("<table><tr><th class=l>check</th><th>rel. bias +- stderr</th><th>resolves</th>"
               "<th>relMSE</th><th class=l>gates</th><th class=l>bias by pixel class</th></tr>")
    for c in x["checks"]:
        b = c.get("bias") or {}
        gates = c["error"] if c.get("error") else ", ".join(
            "%s%s" % (g["name"], "" if g["passed"] else " FAILED") for g in c["gates"])
        out.append("<tr><td class=l>%s %s</td><td>%s +- %s</td><td>%s</td><td>%s</td><td class=l>%s</td>"
                   "<td class=l>%s</td></tr>"
                   % (status(c["status"]), e(c["id"]), pct(b.get("relative"), True), pct(b.get("stderr")),
                      pct(c.get("resolvable_bias")), num(c.get("relmse")), e(gates),
                      e(attribution_text(c.get("attribution")))))
    out.append("</table>")
    for c in x["checks"]:
        if c.get("strip"):
            out.append("<p>%s:</p>%s" % (e(c["id"]), img(c["strip"], alt=c["id"])))
    return out


def _definitions(r):
    b = r["budget"]
    return ["<h2>How to read this report</h2><ul class=note>",
            "<li><b>Gates</b> are penumbra compare's (docs/compare.md): global bias z, block z (Sidak max "
            "and chi-square over 8x8 blocks; near-dark blocks by the exact Poisson tail), the variance check "
            "(an over- or under-stated variance fails by name), per-pixel gross errors; a configuration "
            "passes when all pass.</li>",
            "<li><b>bias by pixel class</b>: the global statistic restricted to the reference's pixel classes "
            "(lit, penumbra, umbra, unlit, light seen directly), by decreasing |z|: a bias in penumbra pixels "
            "only points at visibility, the same bias everywhere at a pdf or a normalisation.</li>",
            "<li><b>rel. bias +- stderr</b>: sum(test - ref) / sum(ref) with its standard error, channel of "
            "largest |z|. <b>resolves</b>: %g x the largest channel stderr, the smallest global bias this "
            "run detects at %g sigma (target %s).</li>" % (b["sigmas"], b["sigmas"], pct(b["target_bias"])),
            "<li><b>Replicates and batches</b>: a randomised stratified, grid, Halton or Sobol pattern is rendered "
            "as %d independently randomised replicates (render --replicates), whose variance layer is the "
            "variance of their mean (the renderer's own variance is not that of a stratified or QMC estimate); "
            "a fixed pattern correlates the pixels and is rendered with %d seeds, gated with the spread over "
            "the seeds, without block_chi2 and the variance check.</li>" % (b["batch"], b["batch"]),
            "<li><b>rel. MSE vs exact</b>: mean (x - r)^2 / mean(r)^2 of one render, the normalisation of the "
            "renderer's own <i>mean relative variance</i>; <b>efficiency</b> = 1 / (rel. MSE x CPU seconds "
            "of one render). CPU time, not wall time, because validate runs several steps at once.</li>",
            "<li><b>relMSE (eps .01)</b>: compare's per-pixel mean (x - r)^2 / (r^2 + 0.01) of the (batch-mean) image.</li>",
            "<li>Eye rays go through the pixel centre: the analytic reference is the pixel-centre value.</li>",
            "</ul>"]
