#!/usr/bin/python3
"""run_badinput.py - the table-driven bad-input test (the table is cases.toml).

    run_badinput.py --bin BINDIR [--src SRCDIR] [--table FILE] [--only REGEX] [-v]
    run_badinput.py --bin BINDIR --write-doc docs/hardening.md

Each case of the table is one class of bad input: files to create, a command, the exit status
it must end with and a regular expression its error message must match. A case passes when
  - the exit status is the expected one (a run longer than its timeout, 60 s by default, or
    over its `cpu_limit` CPU seconds, fails: bad input must be refused, not worked on);
  - stderr is exactly one non-empty line (the "one-line error" contract) matching the regex;
  - the command left nothing behind in the case's scratch directory: no output, no temp file
    (except paths the case lists in `leaves`).
A case with `requires = "penumbra-reference"` (or another binary) is skipped when that binary
is not built (or PN_TEST_MISSING names it), and then the whole run is a skip (exit 77, which
ctest reports as Skipped, not Passed) or, with CI=true, a failure (tests/support/pn_skip.py). A case with `known_bug` is expected to fail that way (xfail; it is counted and
listed, not failed); if it passes, the run says so, so the mark can be removed.

Prints one line per failure and `N passed, M failed` (plus xfail/skipped counts); exit 0 when
nothing failed and nothing was skipped. --write-doc runs the cases and rewrites the table between the markers
<!-- badinput:begin --> and <!-- badinput:end --> of the given markdown file with the class,
command, the message actually printed and the exit status. The default run checks that the
document lists exactly the table's classes (so the two cannot drift apart).
"""
import argparse
import math
import os
import re
import resource
import shlex
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import tomllib

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "support"))
import pn_skip  # noqa: E402
BEGIN, END = "<!-- badinput:begin -->", "<!-- badinput:end -->"


class Case:
    def __init__(self, d, index):
        unknown = set(d) - {"class", "files", "setup", "run", "status", "message", "leaves",
                            "requires", "known_bug", "timeout", "cpu_limit"}
        if unknown:
            raise ValueError("case %d: unknown keys %s" % (index, sorted(unknown)))
        for k in ("class", "run", "status", "message"):
            if k not in d:
                raise ValueError("case %d: missing %s" % (index, k))
        self.cls = d["class"]
        self.files = d.get("files", {})
        self.setup = d.get("setup", [])
        self.run = d["run"]
        self.status = int(d["status"])
        self.message = d["message"]
        self.leaves = d.get("leaves", [])
        self.requires = d.get("requires")
        self.known_bug = d.get("known_bug")
        # PN_TIMEOUT_SCALE: tools/dev/sanitize.sh sets it for the ASan build, whose binaries start
        # and run 3-5x slower; a limit is about this build's speed, not the wall clock's.
        self.timeout = float(d.get("timeout", 60)) * float(os.environ.get("PN_TIMEOUT_SCALE", "1"))
        # cpu_limit: CPU seconds the command may use (RLIMIT_CPU, same scale), for a row whose
        # point is that bad input is refused before the expensive work: unlike the wall-clock
        # timeout it does not stretch with the machine's load, so it can be tight.
        self.cpu_limit = (math.ceil(float(d["cpu_limit"]) * float(os.environ.get("PN_TIMEOUT_SCALE", "1")))
                          if "cpu_limit" in d else None)
        re.compile(self.message)


def load_table(path):
    with open(path, "rb") as f:
        data = tomllib.load(f)
    cases = [Case(d, i) for i, d in enumerate(data.get("case", []))]
    names = [c.cls for c in cases]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise ValueError("duplicate classes: %s" % sorted(dup))
    return cases


def expand(text, env):
    for k in sorted(env, key=len, reverse=True):
        text = text.replace("$" + k, env[k])
    return text


def make_file(path, spec, src):
    """One fixture: {from, replace}, {text[, repeat, prefix, suffix]}, {hex}, {dir}, {copy}."""
    if spec.get("dir"):
        os.makedirs(path)
        return
    if "copy" in spec:
        shutil.copyfile(os.path.join(src, spec["copy"]), path)
        return
    if "hex" in spec:
        data = bytes.fromhex(spec["hex"])
    elif "from" in spec:
        with open(os.path.join(src, spec["from"]), encoding="utf-8") as f:
            text = f.read()
        for old, new in spec.get("replace", []):
            if old not in text:
                raise ValueError("%s: %r not found in %s" % (path, old, spec["from"]))
            text = text.replace(old, new, 1)
        data = text.encode("utf-8", "surrogatepass")
    elif "text" in spec:
        body = spec["text"] * int(spec.get("repeat", 1))
        data = (spec.get("prefix", "") + body + spec.get("suffix", "")).encode("utf-8", "surrogatepass")
    else:
        raise ValueError("%s: no content in %s" % (path, spec))
    with open(path, "wb") as f:
        f.write(data)


def run_case(case, args, work):
    """Returns (verdict, detail, observed_message, status): verdict is pass, fail or skip."""
    if case.requires and (not os.access(os.path.join(args.bin, case.requires), os.X_OK)
                          or pn_skip.hidden(case.requires)):
        return "skip", "%s not built" % case.requires, "", None
    tmp = tempfile.mkdtemp(prefix="case-", dir=work)
    env = {"T": tmp, "SRC": args.src, "BIN": args.bin,
           "SCENE": os.path.join(args.src, "scenes", "soft_shadow.json")}
    try:
        for name, spec in case.files.items():
            make_file(os.path.join(tmp, expand(name, env)), spec, args.src)
    except (OSError, ValueError) as e:
        return "fail", "fixture: %s" % e, "", None
    penv = dict(os.environ, T=tmp, SRC=args.src, BIN=args.bin, SCENE=env["SCENE"])
    for cmd in case.setup:
        r = subprocess.run(["bash", "-c", cmd], cwd=tmp, env=penv, capture_output=True, text=True)
        if r.returncode != 0:
            return "fail", "setup failed: %s: %s" % (cmd, r.stderr.strip()), "", None
    before = set(os.listdir(tmp))
    argv = [expand(a, env) for a in shlex.split(case.run)]
    if argv[0].startswith("penumbra"):
        argv[0] = os.path.join(args.bin, argv[0])
    t0 = time.monotonic()
    try:
        limit = case.cpu_limit
        r = subprocess.run(argv, cwd=tmp, env=penv, stdin=subprocess.DEVNULL,
                           capture_output=True, timeout=case.timeout,
                           preexec_fn=(lambda: resource.setrlimit(resource.RLIMIT_CPU, (limit, limit + 1)))
                           if limit else None)
    except subprocess.TimeoutExpired:
        return "fail", "no answer within %g s" % case.timeout, "", None
    secs = time.monotonic() - t0
    err = r.stderr.decode("utf-8", "replace")
    lines = [l for l in err.split("\n") if l.strip()]
    msg = lines[0] if len(lines) == 1 else err.strip().replace("\n", " | ")
    problems = []
    if r.returncode == -signal.SIGXCPU:
        problems.append("over its CPU limit of %d s (SIGXCPU)" % case.cpu_limit)
    elif r.returncode != case.status:
        problems.append("exit %d, want %d" % (r.returncode, case.status))
    if len(lines) != 1:
        problems.append("stderr has %d lines, want 1" % len(lines))
    if not re.search(case.message, err):
        problems.append("message does not match /%s/" % case.message)
    left = sorted(set(os.listdir(tmp)) - before - {expand(p, env) for p in case.leaves})
    if left:
        problems.append("left behind: %s" % ", ".join(left))
    shown = msg.replace(tmp, "$T").replace(args.src, "$SRC").replace(args.bin, "$BIN")
    if problems:
        return "fail", "; ".join(problems) + " (%.1f s); stderr: %s" % (secs, shown[:300]), shown, r.returncode
    shutil.rmtree(tmp, ignore_errors=True)
    return "pass", "", shown, r.returncode


def md_escape(s):
    return s.replace("|", "\\|").replace("\n", " ")


def doc_table(cases, results):
    out = [BEGIN, "", "| # | class | command | message (as printed) | exit |", "|---|---|---|---|---|"]
    for i, (c, (verdict, detail, shown, status)) in enumerate(zip(cases, results), 1):
        cls = md_escape(c.cls)
        if c.known_bug:
            cls += " **(known bug: %s)**" % md_escape(c.known_bug)
        msg = md_escape(shown) if shown else "(%s)" % (detail or verdict)
        want = str(c.status) if status in (None, c.status) else "%s (want %d)" % (status, c.status)
        out.append("| %d | %s | `%s` | `%s` | %s |" % (i, cls, md_escape(c.run), msg, want))
    out += ["", END]
    return "\n".join(out)


def doc_classes(path):
    with open(path, encoding="utf-8") as f:
        text = f.read()
    if BEGIN not in text or END not in text:
        return None
    block = text.split(BEGIN, 1)[1].split(END, 1)[0]
    rows = [l for l in block.splitlines() if re.match(r"^\| \d+ \|", l)]
    return [re.sub(r" \*\*\(known bug:.*$", "", r.split(" | ")[1]).replace("\\|", "|") for r in rows]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bin", required=True, help="directory of penumbra, penumbra-reference, ...")
    ap.add_argument("--src", default=os.path.dirname(os.path.dirname(HERE)))
    ap.add_argument("--table", default=os.path.join(HERE, "cases.toml"))
    ap.add_argument("--only", help="run only classes matching this regex")
    ap.add_argument("--write-doc", metavar="MD")
    ap.add_argument("--doc", default=None, help="document checked for drift (default docs/hardening.md)")
    ap.add_argument("-v", "--verbose", action="store_true")
    args = ap.parse_args()
    args.bin = os.path.abspath(args.bin)
    args.src = os.path.abspath(args.src)
    cases = load_table(args.table)
    if args.only:
        cases = [c for c in cases if re.search(args.only, c.cls)]
    work = tempfile.mkdtemp(prefix="pn-badinput-")
    counts = {"pass": 0, "fail": 0, "xfail": 0, "xpass": 0, "skip": 0}
    results = []
    try:
        for c in cases:
            res = run_case(c, args, work)
            results.append(res)
            verdict, detail = res[0], res[1]
            if c.known_bug and verdict == "fail":
                verdict = "xfail"
            elif c.known_bug and verdict == "pass":
                verdict = "xpass"
            counts[verdict] += 1
            if verdict == "fail":
                print("FAIL: %s: %s" % (c.cls, detail))
            elif verdict == "xpass":
                print("XPASS: %s: passes now; remove its known_bug mark" % c.cls)
            elif args.verbose or verdict == "xfail":
                print("%s: %s%s" % (verdict.upper(), c.cls, (": " + detail) if detail else ""))
    finally:
        shutil.rmtree(work, ignore_errors=True)
    doc = args.doc or os.path.join(args.src, "docs", "hardening.md")
    if args.write_doc:
        with open(args.write_doc, encoding="utf-8") as f:
            text = f.read()
        if BEGIN not in text or END not in text:
            sys.exit("%s: no %s ... %s markers" % (args.write_doc, BEGIN, END))
        head, rest = text.split(BEGIN, 1)
        tail = rest.split(END, 1)[1]
        with open(args.write_doc, "w", encoding="utf-8") as f:
            f.write(head + doc_table(cases, results) + tail)
        print("wrote the table of %d classes into %s" % (len(cases), args.write_doc))
    elif not args.only and os.path.exists(doc):
        listed = doc_classes(doc)
        if listed is not None and listed != [c.cls for c in cases]:
            counts["fail"] += 1
            print("FAIL: %s lists other classes than %s: regenerate it with --write-doc" % (doc, args.table))
    print("%d passed, %d failed (%d known bugs, %d skipped%s)" % (
        counts["pass"] + counts["xpass"], counts["fail"], counts["xfail"], counts["skip"],
        ", %d known bugs now pass" % counts["xpass"] if counts["xpass"] else ""))
    if counts["fail"]:
        return 1
    if counts["skip"]:
        lacking = sorted({c.requires for c, r in zip(cases, results) if r[0] == "skip"})
        return pn_skip.missing("badinput", "%s (%d cases not run)" % (", ".join(lacking), counts["skip"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
