"""runner.py - running our executables: their paths, a command log, errors, a job pool.

Every number validate reports comes from one of the project's executables (penumbra render,
penumbra-reference, penumbra-compare, penumbra-pov) or from OpenImageIO reading their files;
this module is the only place that starts them, so every command is logged to DIR/commands.log
and can be rerun by hand.
"""
import concurrent.futures
import json
import math
import os
import shlex
import subprocess
import sys
import threading
import time


class BadInput(Exception):
    """A problem with the user's input (exit status 2): one line naming the file and problem."""


class StepError(RuntimeError):
    """A step that could not run (missing binary, crash, unreadable output): exit status 1."""


class Runner:
    def __init__(self, bindir, log_path=None, quiet=False, threads=1):
        self.bindir = bindir
        self.quiet = quiet
        self.threads = threads
        self._lock = threading.Lock()
        self._log = open(log_path, "a") if log_path else None
        self._done = 0
        self._total = 0
        self._procs = set()
        self.cancelled = False
        self.pool = None  # under MPI (distribute.py): starts each command on some rank

    def exe(self, name):
        return os.path.join(self.bindir, name)

    def has(self, name):
        p = self.exe(name)
        return os.path.isfile(p) and os.access(p, os.X_OK)

    def require(self, name):
        if not self.has(name):
            raise StepError("%s: missing (build the project first: cmake --build BUILD)" % self.exe(name))
        return self.exe(name)

    def run(self, args, expect=(0,), env=None):
        """Runs args; returns (exit status, stdout, stderr, wall seconds). An exit status outside
        `expect` raises StepError with the command and its stderr."""
        if self.cancelled:
            raise StepError("interrupted")
        t0 = time.monotonic()
        try:
            p = (self.pool.popen if self.pool else subprocess.Popen)(
                args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        except OSError as e:
            raise StepError("%s: cannot run: %s" % (args[0], e.strerror))
        with self._lock:
            self._procs.add(p)
        try:
            out, err = p.communicate()
        finally:
            with self._lock:
                self._procs.discard(p)
        dt = time.monotonic() - t0
        self.log("%s  # exit %d, %.2f s" % (" ".join(shlex.quote(a) for a in args), p.returncode, dt))
        if self.cancelled:
            raise StepError("interrupted")
        if expect is not None and p.returncode not in expect:
            msg = (err.strip() or out.strip()).splitlines()
            raise StepError("%s exited %d: %s" % (os.path.basename(args[0]), p.returncode,
                                                  msg[-1] if msg else "no message"))
        return p.returncode, out, err, dt

    def cancel(self):
        """Stops the run: no new step starts, running ones are terminated (SIGTERM/SIGINT)."""
        self.cancelled = True
        with self._lock:
            procs = list(self._procs)
        for p in procs:
            if p.poll() is None:
                p.terminate()

    def log(self, line):
        with self._lock:
            if self._log:
                self._log.write(line + "\n")
                self._log.flush()

    def progress(self, what):
        with self._lock:
            self._done += 1
            if not self.quiet:
                sys.stderr.write("[%d/%d] %s\n" % (self._done, self._total, what))
                sys.stderr.flush()

    def expect_steps(self, n):
        with self._lock:
            self._total += n

    def close(self):
        if self._log:
            self._log.close()
            self._log = None


def load_json(path):
    with open(path) as f:
        return json.load(f)


def _plain(o):
    """numpy scalars (from image arithmetic) as Python numbers."""
    if hasattr(o, "item"):
        return o.item()
    raise TypeError("%s is not JSON serializable" % type(o).__name__)


def _finite(o):
    """NaN and infinities become null (JSON has no such numbers; the schema allows null)."""
    if isinstance(o, float):
        return o if math.isfinite(o) else None
    if isinstance(o, dict):
        return {k: _finite(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_finite(v) for v in o]
    return o


def write_json(path, obj):
    """Writes obj as JSON through a temp file and a rename (never a half-written report)."""
    tmp = "%s.tmp%d" % (path, os.getpid())
    with open(tmp, "w") as f:
        json.dump(_finite(obj), f, indent=1, allow_nan=False, default=_plain)
        f.write("\n")
    os.replace(tmp, path)


def write_text(path, text):
    tmp = "%s.tmp%d" % (path, os.getpid())
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def parallel(jobs, fn, items):
    """fn(item) for every item on `jobs` worker threads (each mostly waits for a child process);
    returns the results in the order of items. The first exception is re-raised after the
    others finished, so no child process is left running."""
    items = list(items)
    if jobs <= 1 or len(items) <= 1:
        return [fn(i) for i in items]
    with concurrent.futures.ThreadPoolExecutor(max_workers=jobs) as pool:
        futures = [pool.submit(fn, i) for i in items]
        concurrent.futures.wait(futures)
    return [f.result() for f in futures]
