"""cli.py - `penumbra validate` options (docs/validate.md). Errors are one line and exit 2."""
import argparse
import os
import sys

from . import budget as bud
from . import peers
from .runner import BadInput, StepError

USAGE = """usage: penumbra validate [SCENES...] --out DIR [--budget quick|full] [--jobs N] [--threads T]
                         [--estimators LIST] [--patterns LIST] [--skip PARTS] [--resolution WxH]
                         [--cache DIR] [--keep-renders] [--seed-offset N] [--family-size N]
                         [--peers LIST] [--quiet]
       penumbra validate --image THEIRS.exr [--image ...] --scene SCENE.json --out DIR [options]
Renders every canonical scene (default: all in scenes/ except bench_heavy) with every estimator
x pattern of the budget, gates each against the analytic reference with penumbra compare, runs
the POV-Ray cross-check where POV-Ray is installed, and writes DIR/report.html, DIR/report.json
and the images. Exit 0: every gate passed; 1: a gate failed (the summary names scene,
estimator and gate); 2: bad input.
  SCENES            canonical scene names (soft_shadow) or scene files
  --out DIR         output directory (created)
  --budget B        quick (default) or full: both resolve a 0.5 %% global bias at 5 sigma
  --jobs N          concurrent steps (default: the number of CPUs)
  --threads T       threads per render/compare/reference (default: CPUs / jobs)
  --estimators L    comma-separated subset of: %s
  --patterns L      comma-separated subset of: %s
  --skip PARTS      comma-separated: experiment, convergence, povray
  --resolution WxH  render and reference size (default: each scene's film)
  --cache DIR       reference cache (default: DIR/../.penumbra-cache)
  --keep-renders    keep the rendered EXR files (default: removed once measured)
  --seed-offset N   add N >= 0 to every seed of the run (pilots, renders, convergence,
                    experiment): the same run on disjoint random streams (default 0)
  --family-size N   split the family-wise 1 %% false-alarm rate over N tests when N exceeds the
                    run's own count, so a run over a subset gates exactly like a larger run
                    (e.g. the quick budget over every scene: its report gives the count)
  --peers LIST      established renderers to gate: povray, cycles (comma-separated), or none
                    (default: every installed peer); see docs/cycles.md
  --image FILE      external-image mode: another renderer's image (repeat for several)
  --scene FILE      the scene the --image files show
  --quiet           no progress lines (the summary and the report path are still printed)
  --mpi             spread the steps over MPI ranks (also when started under mpirun):
                    --jobs slots on every rank, the same report (docs/validate.md)
See docs/validate.md.
""" % (", ".join(bud.ESTIMATORS), ", ".join(bud.PATTERNS))

SKIPPABLE = ("experiment", "convergence", "povray")


class Usage(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise Usage(message)


def _list(value, allowed, what):
    items = [v for v in value.split(",") if v]
    for v in items:
        if v not in allowed:
            raise Usage("%s: unknown value '%s' (one of %s)" % (what, v, ", ".join(allowed)))
    return items


def _res(value):
    try:
        w, h = value.lower().split("x")
        w, h = int(w), int(h)
        if w < 1 or h < 1 or w > 8192 or h > 8192:
            raise ValueError
        return (w, h)
    except ValueError:
        raise Usage("--resolution: expected WxH with 1 <= W, H <= 8192, got '%s'" % value)


def _positive(name):
    def conv(v):
        try:
            n = int(v)
        except ValueError:
            raise argparse.ArgumentTypeError("expected a positive integer, got '%s'" % v)
        if n < 1:
            raise argparse.ArgumentTypeError("expected a positive integer, got '%s'" % v)
        return n
    return conv


def parse(argv):
    p = _Parser(prog="penumbra validate", add_help=False, allow_abbrev=False)
    p.add_argument("scenes", nargs="*")
    p.add_argument("--out")
    p.add_argument("--budget", default="quick")
    p.add_argument("--jobs", type=_positive("--jobs"))
    p.add_argument("--threads", type=_positive("--threads"))
    p.add_argument("--estimators")
    p.add_argument("--patterns")
    p.add_argument("--skip", default="")
    p.add_argument("--resolution")
    p.add_argument("--cache")
    p.add_argument("--keep-renders", action="store_true")
    p.add_argument("--seed-offset", default="0")
    p.add_argument("--family-size", type=_positive("--family-size"))
    p.add_argument("--image", action="append", default=[])
    p.add_argument("--scene")
    p.add_argument("--quiet", action="store_true")
    p.add_argument("--peers")  # peers.py
    p.add_argument("--help", "-h", action="store_true")
    a = p.parse_args(argv)
    if a.help:
        return a
    if not a.out:
        raise Usage("--out DIR is required")
    if a.budget not in ("quick", "full"):
        raise Usage("--budget: unknown value '%s' (quick or full)" % a.budget)
    a.estimators = _list(a.estimators, bud.ESTIMATORS, "--estimators") if a.estimators else None
    a.patterns = _list(a.patterns, bud.PATTERNS, "--patterns") if a.patterns else None
    a.skip = set(_list(a.skip, SKIPPABLE, "--skip"))
    a.resolution = _res(a.resolution) if a.resolution else None
    try:
        a.seed_offset = int(a.seed_offset)
        if a.seed_offset < 0 or a.seed_offset > 2 ** 62:
            raise ValueError
    except ValueError:
        raise Usage("--seed-offset: expected an integer 0 <= N <= 2^62, got '%s'" % a.seed_offset)
    try:  # peers.py: None = every installed peer
        a.peers = peers.parse(a.peers)
    except ValueError as e:
        raise Usage(str(e))
    if a.image and not a.scene:
        raise Usage("--image needs --scene SCENE.json (the scene the image shows)")
    if a.scene and not a.image:
        raise Usage("--scene is for external images: give --image FILE")
    if a.image and a.scenes:
        raise Usage("--image mode takes no SCENES arguments (got '%s')" % a.scenes[0])
    cpus = os.cpu_count() or 1
    a.jobs = a.jobs or cpus
    a.threads = a.threads or max(1, cpus // a.jobs)
    a.cpus = cpus
    return a


def main(argv, bindir, source_dir, version):
    from . import distribute
    if distribute.wanted(argv):  # --mpi or under mpirun: rank 0 validates, the others run steps
        return distribute.main(argv, lambda a: main(a, bindir, source_dir, version))
    try:
        args = parse(argv)
    except Usage as e:
        sys.stderr.write("penumbra validate: %s\n" % e)
        return 2
    if args.help:
        sys.stdout.write(USAGE)
        return 0
    from . import run  # imports OpenImageIO and matplotlib: not needed for --help or a usage error
    try:
        return run.validate(args, argv, bindir, source_dir, version)
    except BadInput as e:
        sys.stderr.write("penumbra validate: %s\n" % e)
        return 2
    except StepError as e:
        sys.stderr.write("penumbra validate: %s\n" % e)
        return 1
    except KeyboardInterrupt:
        sys.stderr.write("penumbra validate: interrupted\n")
        return 130
