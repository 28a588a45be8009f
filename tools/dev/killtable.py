#!/usr/bin/python3
"""killtable.py - measures validate's detection power: runs `penumbra validate` with each planted
defect of the test-hooks build (src/include/penumbra/testing/defect.h) and writes the kill table.

    /usr/bin/python3 tools/dev/killtable.py [--build BUILD] [--defects a,b] [--scenes s1,s2]
        [--budget quick|full] [--estimators auto|all|LIST] [--patterns LIST] [--jobs N]
        [--out DIR] [--no-baseline] [--reanalyse] [--require-kill E]

For the baseline (no defect) and then each defect it runs
BUILD/test-hooks/bin/penumbra validate [SCENES] --budget B --cache OUT/cache --skip
experiment,convergence,povray with PENUMBRA_TEST_DEFECT=NAME (one reference cache for all runs),
and reads each run's report.json (docs/report-schema.json):
- killed: some configuration fails (status fail or error) that passed in the baseline run (a
  configuration that already fails without a defect kills nothing; such are listed);
- by which gate(s) and configuration(s);
- CPU seconds of the cheapest killing configuration (its renders, every stage: the report's
  per-render CPU x renders, the first stage scaled by its share of the rays), and of the run;
- effect size: the relative bias +- standard error of the whole image where the defect matters
  most: over every scene and configuration (independent pixels) of the estimators it can bias,
  the largest |bias| resolved at 5 standard errors (else the configuration of largest |z|,
  marked not resolved);
- the smallest |bias| of a killing configuration (how small a bias of this defect was caught).
Writes OUT/killtable.json and OUT/killtable.md (a Markdown table ready for docs/validate.md).
Default OUT: BUILD/killtable. `--estimators auto` restricts validate to the estimators the
defect can bias and `--scenes auto` to the scenes its table entry names (faster; validate's
per-gate alpha then splits the family-wise 1 % over fewer configurations, so the final table is
made with `--estimators all` over validate's default scenes, the defaults).
Exit status: 0 when every run completed (whatever it killed; with --require-kill E, and every
defect whose effect is >= E and > 5 standard errors was killed), 1 otherwise, 2 bad usage.
"""
import argparse
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(os.path.dirname(HERE))
SKIP = "experiment,convergence,povray"


def die(msg, status=2):
    sys.stderr.write("killtable: %s\n" % msg)
    sys.exit(status)


def parse(argv):
    p = argparse.ArgumentParser(prog="killtable.py", allow_abbrev=False)
    p.add_argument("--build", default=os.path.join(SOURCE, "build"))
    p.add_argument("--defects", help="comma list (default: every defect of `penumbra test-defects`)")
    p.add_argument("--scenes", help="comma list of canonical scenes (default: validate's default list), or "
                   "auto: each defect on the scenes its table entry names")
    p.add_argument("--budget", default="quick", choices=("quick", "full"))
    p.add_argument("--estimators", default="all", help="all (default), auto (the defect's), or a comma list")
    p.add_argument("--patterns", help="comma list passed to validate --patterns")
    p.add_argument("--jobs", type=int, help="validate --jobs")
    p.add_argument("--out")
    p.add_argument("--no-baseline", action="store_true", help="do not run the defect-free baseline")
    p.add_argument("--reanalyse", action="store_true",
                   help="run nothing: rebuild the table from the reports already in OUT/runs")
    p.add_argument("--family-size", type=int, metavar="N",
                   help="validate --family-size N: subset runs (--scenes auto) gate at the per-test alpha of "
                        "the whole run (N = its calibrated tests, report.json budget.family_tests)")
    p.add_argument("--require-kill", type=float, metavar="E",
                   help="exit 1 when a defect whose effect is >= E (relative, and > 5 stderr) is not killed")
    a = p.parse_args(argv)
    a.out = os.path.abspath(a.out or os.path.join(a.build, "killtable"))
    a.bin = os.path.join(os.path.abspath(a.build), "test-hooks", "bin", "penumbra")
    if not os.access(a.bin, os.X_OK):
        die("%s: missing (configure with -DPN_TEST_HOOKS=ON and build)" % a.bin)
    return a


def defect_list(bin_path):
    p = subprocess.run([bin_path, "test-defects"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        die("%s test-defects exited %d: %s" % (bin_path, p.returncode, p.stderr.strip()), 1)
    return json.loads(p.stdout)


def run_validate(a, name, estimators, scenes):
    out = os.path.join(a.out, "runs", name)
    if a.reanalyse:
        return load_run(a, name, out)
    cmd = [a.bin, "validate"] + (scenes.split(",") if scenes else []) + [
        "--budget", a.budget, "--out", out, "--cache", os.path.join(a.out, "cache"), "--skip", SKIP, "--quiet"]
    if a.family_size:
        cmd += ["--family-size", str(a.family_size)]
    if estimators:
        cmd += ["--estimators", estimators]
    if a.patterns:
        cmd += ["--patterns", a.patterns]
    if a.jobs:
        cmd += ["--jobs", str(a.jobs)]
    env = dict(os.environ)
    env.pop("PENUMBRA_PLANT_BIAS", None)
    if name == "none":
        env.pop("PENUMBRA_TEST_DEFECT", None)
    else:
        env["PENUMBRA_TEST_DEFECT"] = name
    t0 = time.monotonic()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    wall = time.monotonic() - t0
    shown = ("PENUMBRA_TEST_DEFECT=%s " % name if name != "none" else "") + " ".join(cmd)
    sys.stderr.write("killtable: %s: exit %d, %.1f s wall\n" % (name, p.returncode, wall))
    rep_path = os.path.join(out, "report.json")
    if p.returncode not in (0, 1) or not os.path.isfile(rep_path):
        msg = (p.stderr.strip() or p.stdout.strip()).splitlines()
        return {"command": shown, "exit": p.returncode, "error": msg[-1] if msg else "no output"}, None
    with open(rep_path) as f:
        rep = json.load(f)
    return {"command": shown, "exit": p.returncode, "wall_seconds": wall, "cpu_seconds": rep.get("cpu_seconds"),
            "report": os.path.relpath(rep_path, a.out)}, rep


def load_run(a, name, out):
    """--reanalyse: the report and run record of an earlier run (killtable.json's, if any)."""
    rep_path = os.path.join(out, "report.json")
    if not os.path.isfile(rep_path):
        return {"command": None, "exit": None, "error": "no report from an earlier run"}, None
    with open(rep_path) as f:
        rep = json.load(f)
    run = {"command": None, "exit": rep.get("exit_status"), "wall_seconds": rep.get("wall_seconds"),
           "cpu_seconds": rep.get("cpu_seconds"), "report": os.path.relpath(rep_path, a.out)}
    try:
        with open(os.path.join(a.out, "killtable.json")) as f:
            old = json.load(f)
        prev = old["baseline"] if name == "none" else next(r["run"] for r in old["defects"] if r["name"] == name)
        run.update({k: prev[k] for k in ("command", "exit", "wall_seconds") if k in prev})
    except (OSError, ValueError, KeyError, StopIteration, TypeError):
        pass
    return run, rep


def config_cpu(c):
    """CPU seconds of all renders of a configuration: the report gives the mean per render of the
    gated stage; an earlier stage (two-stage patterns) is scaled by its rays."""
    per = c.get("cpu_seconds")
    if per is None:
        return None
    stages = c.get("stages") or []
    final = c.get("shadow_rays") or 1
    k = c.get("renders") or 1
    rays = sum(s["shadow_rays"] for s in stages) if stages else final
    return per * k * rays / final


def configs(rep):
    for s in rep.get("scenes", []):
        for c in s.get("configs", []):
            yield s["name"], c


def effect(rep, estimators):
    """The defect's bias where it matters most: over every scene and configuration (independent
    pixels) of the estimators it can bias, the largest |bias| among those resolved at 5 standard
    errors; when none is, the configuration of largest |z| (resolved: false)."""
    cands = []
    for scene, c in configs(rep):
        b = c.get("bias") or {}
        if c.get("fixed_pattern") or c["estimator"] not in estimators or b.get("stderr") is None \
                or b.get("relative") is None:
            continue
        z = abs(b["relative"]) / b["stderr"] if b["stderr"] > 0 else (float("inf") if b["relative"] else 0.0)
        cands.append({"scene": scene, "config": c["id"], "relative": b["relative"], "stderr": b["stderr"], "z": z})
    if not cands:
        return None
    resolved = [e for e in cands if e["z"] >= 5]
    e = max(resolved, key=lambda e: abs(e["relative"])) if resolved else max(cands, key=lambda e: e["z"])
    e = dict(e, resolved=bool(resolved))
    e["z"] = e["z"] if e["z"] != float("inf") else None
    return e


def analyse(defect, run, rep, base):
    row = dict(defect)
    row["run"] = run
    if rep is None:
        row.update({"killed": None, "kills": [], "effect": None, "cheapest_kill": None})
        return row
    passed_before = None if base is None else {(s, c["id"]) for s, c in configs(base) if c["status"] == "pass"}
    kills, ignored = [], []
    for s, c in configs(rep):
        if c["status"] == "pass":
            continue
        k = {"scene": s, "config": c["id"], "gates": c.get("failed_gates") or ["run"], "cpu_seconds": config_cpu(c),
             "bias": (c.get("bias") or {}).get("relative")}
        (kills if passed_before is None or (s, c["id"]) in passed_before else ignored).append(k)
    row["kills"] = kills
    row["failed_in_baseline_too"] = ignored
    row["killed"] = bool(kills)
    timed = [k for k in kills if k["cpu_seconds"] is not None]
    row["cheapest_kill"] = min(timed, key=lambda k: k["cpu_seconds"]) if timed else None
    biased = [k for k in kills if k["bias"] is not None]
    row["smallest_killed_bias"] = min(biased, key=lambda k: abs(k["bias"])) if biased else None
    row["effect"] = effect(rep, set(defect["estimators"].split(",")))
    return row


def pct(v):
    return "-" if v is None else "%+.2f %%" % (100 * v)


def markdown(table):
    lines = ["| defect | models | effect: bias +- stderr (scene, config) | killed | by (gate: configurations) | smallest killed bias | CPU-s to kill (cheapest) | run CPU-s |",
             "|---|---|---|---|---|---|---|---|"]
    for r in table["defects"]:
        e = r.get("effect")
        eff = "-" if not e else "%s +- %.2f %% (%s, %s)%s" % (
            pct(e["relative"]), 100 * e["stderr"], e["scene"], e["config"], "" if e["resolved"] else ", not resolved")
        if r.get("killed") is None:
            lines.append("| `%s` | %s | run failed: %s | - | - | - | - | - |" % (r["name"], r["models"], r["run"].get("error")))
            continue
        sk = r.get("smallest_killed_bias")
        sks = "-" if not sk else "%s (%s/%s)" % (pct(sk["bias"]), sk["scene"], sk["config"])
        by = {}
        for k in r["kills"]:
            for g in k["gates"]:
                by.setdefault(g, []).append("%s/%s" % (k["scene"], k["config"]))
        bys = "; ".join("%s: %s" % (g, ", ".join(v[:3]) + (" +%d" % (len(v) - 3) if len(v) > 3 else ""))
                        for g, v in sorted(by.items())) or "-"
        ck = r.get("cheapest_kill")
        lines.append("| `%s` | %s | %s | %s | %s | %s | %s | %s |" % (
            r["name"], r["models"], eff, "**yes**" if r["killed"] else "no", bys, sks,
            "%.2g (%s/%s)" % (ck["cpu_seconds"], ck["scene"], ck["config"]) if ck else "-",
            "%.1f" % r["run"]["cpu_seconds"] if r["run"].get("cpu_seconds") is not None else "-"))
    n = sum(1 for r in table["defects"] if r.get("killed"))
    lines.append("")
    lines.append("%d of %d defects killed; budget %s, scenes: %s; baseline: %s." % (
        n, len(table["defects"]), table["budget"],
        {None: "validate's default list", "auto": "each defect's own (its table entry)"}.get(
            table["scenes"], table["scenes"]),
        table["baseline_note"]))
    lines.append("Command: `%s` (commit %s)." % (table["command"], table["commit"]))
    return "\n".join(lines) + "\n"


def git_commit():
    try:
        return subprocess.run(["git", "-C", SOURCE, "describe", "--always", "--dirty"], stdout=subprocess.PIPE,
                              stderr=subprocess.DEVNULL, text=True).stdout.strip() or None
    except OSError:
        return None


def write(path, text):
    tmp = path + ".tmp%d" % os.getpid()
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def main(argv):
    a = parse(argv)
    known = defect_list(a.bin)
    names = [d["name"] for d in known]
    wanted = a.defects.split(",") if a.defects else names
    for w in wanted:
        if w not in names:
            die("--defects: unknown defect '%s' (one of %s)" % (w, ", ".join(names)))
    os.makedirs(a.out, exist_ok=True)
    command = " ".join(["tools/dev/killtable.py"] + [x for x in argv if x != "--reanalyse"])
    table = {"format": "penumbra-killtable/1", "command": command,
             "commit": git_commit(), "budget": a.budget, "scenes": a.scenes, "estimators": a.estimators,
             "baseline": None, "defects": []}
    chosen = [d for d in known if d["name"] in wanted]

    def union(key):
        return ",".join(sorted({x for d in chosen for x in d[key].split(",") if x}))

    def scenes_of(d):
        return d["scenes"] if a.scenes == "auto" else a.scenes

    def estimators_of(d):
        return {"all": None, "auto": d["estimators"]}.get(a.estimators, a.estimators)
    if a.reanalyse:
        try:
            with open(os.path.join(a.out, "killtable.json")) as f:
                table["commit"] = json.load(f)["commit"]   # the runs' commit, not this one
        except (OSError, ValueError, KeyError):
            pass
    base = None
    if not a.no_baseline:
        # Over every scene and estimator a defect run below uses.
        est = {"all": None, "auto": union("estimators")}.get(a.estimators, a.estimators)
        run, base = run_validate(a, "none", est, union("scenes") if a.scenes == "auto" else a.scenes)
        fails = [] if base is None else ["%s/%s" % (s, c["id"]) for s, c in configs(base) if c["status"] != "pass"]
        table["baseline"] = dict(run, failing=fails)
        table["baseline_note"] = ("every configuration passed" if base is not None and not fails else
                                  "failing without a defect (not counted as kills): " + ", ".join(fails)
                                  if base is not None else "did not run")
        if base is None:
            die("baseline run failed: %s" % run.get("error"), 1)
    else:
        table["baseline_note"] = "not run (every failure counts as a kill)"
    status = 0
    for d in chosen:
        run, rep = run_validate(a, d["name"], estimators_of(d), scenes_of(d))
        if rep is None:
            status = 1
        table["defects"].append(analyse(d, run, rep, base))
        write(os.path.join(a.out, "killtable.json"), json.dumps(table, indent=1) + "\n")
    if a.require_kill is not None:
        for r in table["defects"]:
            e = r.get("effect")
            if e and not r.get("killed") and abs(e["relative"]) >= a.require_kill and abs(e["relative"]) > 5 * e["stderr"]:
                sys.stderr.write("killtable: %s: effect %s not killed\n" % (r["name"], pct(e["relative"])))
                status = 1
    md = markdown(table)
    write(os.path.join(a.out, "killtable.json"), json.dumps(table, indent=1) + "\n")
    write(os.path.join(a.out, "killtable.md"), md)
    sys.stdout.write(md)
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
