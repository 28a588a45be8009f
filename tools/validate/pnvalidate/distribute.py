"""distribute.py - `penumbra validate` over MPI (mpi4py): the steps' commands spread over ranks.

Started under mpirun (or with --mpi), rank 0 runs the validation exactly as one process would,
and every command it starts (references, pilots, renders, compares, POV-Ray) goes to a free
slot of some rank: --jobs slots on each rank (rank 0 included), so the validation's thread pool
has ranks x jobs of them. The other ranks only run the commands they are sent and send back the
exit status, stdout and stderr; every file is written to the output directory, which all ranks
must share (one machine, or a shared file system). A command's output is a function of its
arguments alone, so the report and every verdict are those of a single-process run.

Waits poll (Iprobe and a sleep) rather than block: Open MPI's blocking receives spin a core.
"""
import os
import queue
import resource
import subprocess
import sys
import threading
import time

from .runner import StepError

TAG_CMD, TAG_RESULT, TAG_STATS = 21, 22, 23
POLL_S = 0.005

_pool = None  # rank 0's Pool, once attach() set it up
_started = False  # main() runs: the validation inside it is rank 0's


def wanted(argv):
    """--mpi, or started by an MPI launcher (the variables mpirun, Hydra and Slurm set)."""
    if _started:
        return False
    return "--mpi" in argv or "OMPI_COMM_WORLD_SIZE" in os.environ or "PMI_SIZE" in os.environ


def child_env(env=None, penumbra=None):
    """The environment of a command: without the launcher's variables, so that a `penumbra
    render` started by a rank is an ordinary single process, not a rank of its own. penumbra:
    rank 0's PENUMBRA_* variables (test hooks such as PENUMBRA_PLANT_BIAS), which replace this
    rank's, so that every rank's commands see what rank 0's would."""
    env = dict(os.environ if env is None else env)
    for k in list(env):
        if k.startswith(("OMPI_", "PMIX_", "PMI_")) or (penumbra is not None and k.startswith("PENUMBRA_")):
            del env[k]
    env.update(penumbra or {})
    return env


def _comm():
    try:
        from mpi4py import MPI
    except ImportError:
        sys.stderr.write("penumbra validate: --mpi needs mpi4py (Debian: python3-mpi4py)\n")
        sys.exit(2)
    return MPI, MPI.COMM_WORLD


def _cpu_children():
    u = resource.getrusage(resource.RUSAGE_CHILDREN)
    return u.ru_utime + u.ru_stime


class _Step:
    """What Runner.run holds of a started command (the subset of Popen it uses: communicate,
    returncode, poll, terminate), run in a slot of rank 0 (a local Popen) or of another rank."""

    def __init__(self, pool, rank, args, env):
        self.pool, self.rank, self.returncode, self.stopped = pool, rank, None, False
        self.p = None
        if rank == 0:
            self.p = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                      env=child_env(env))
            return
        with pool.lock:
            pool.next_id += 1
            self.uid = TAG_RESULT + 100 * pool.next_id  # the reply's tag names the command
            mine = {k: v for k, v in os.environ.items() if k.startswith("PENUMBRA_")}
            pool.comm.send((self.uid, list(args), None if env is None else dict(env), mine), dest=rank, tag=TAG_CMD)

    def communicate(self):
        try:
            if self.p is not None:
                out, err = self.p.communicate()
                self.returncode = self.p.returncode
                return out, err
            comm = self.pool.comm
            while True:
                with self.pool.lock:
                    if comm.Iprobe(source=self.rank, tag=self.uid):
                        self.returncode, out, err = comm.recv(source=self.rank, tag=self.uid)
                        return out, err
                if self.stopped:
                    self.returncode = -15
                    return "", "interrupted"
                time.sleep(POLL_S)
        finally:
            self.pool.free.put(self.rank)

    def poll(self):
        return self.p.poll() if self.p is not None else self.returncode

    def terminate(self):
        if self.p is not None:
            self.p.terminate()
            return
        self.stopped = True
        with self.pool.lock:
            self.pool.comm.send(("kill", self.uid), dest=self.rank, tag=TAG_CMD)


class Pool:
    """Rank 0's slots: `jobs` on every rank (its own included)."""

    def __init__(self, comm, jobs):
        self.comm = comm
        self.size = comm.Get_size()
        self.jobs = jobs
        self.lock = threading.Lock()  # every MPI call of rank 0's threads
        self.free = queue.Queue()
        for k in range(jobs):
            for r in range(self.size):
                self.free.put(r)
        self.next_id = 0
        self.per_rank = [0] * self.size

    def popen(self, args, stdout=None, stderr=None, text=True, env=None):
        """Runner.run's Popen: waits for a free slot, starts args there."""
        r = self.free.get()
        self.per_rank[r] += 1
        try:
            return _Step(self, r, args, env)
        except BaseException:
            self.free.put(r)
            raise

    def stats(self):
        """For the report: ranks, slots, commands per rank, the CPU seconds of every rank's
        commands (rank 0's included)."""
        cpu = [_cpu_children()]
        with self.lock:
            for r in range(1, self.size):
                self.comm.send(("stats",), dest=r, tag=TAG_CMD)
        for r in range(1, self.size):
            while True:
                with self.lock:
                    if self.comm.Iprobe(source=r, tag=TAG_STATS):
                        cpu.append(self.comm.recv(source=r, tag=TAG_STATS))
                        break
                time.sleep(POLL_S)
        return {"transport": "mpi", "ranks": self.size, "jobs_per_rank": self.jobs,
                "rank_commands": list(self.per_rank), "rank_cpu_seconds": cpu}

    def close(self):
        with self.lock:
            for r in range(1, self.size):
                self.comm.send(None, dest=r, tag=TAG_CMD)


def _serve(MPI, comm):
    """Ranks >= 1: run what rank 0 sends, until it says stop (None)."""
    lock = threading.Lock()
    running = {}  # uid -> Popen
    threads = []

    def one(uid, args, env, penumbra):
        try:
            p = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                 env=child_env(env, penumbra))
            with lock:
                running[uid] = p
            out, err = p.communicate()
            res = (p.returncode, out, err)
        except OSError as e:
            res = (127, "", "%s: cannot run: %s" % (args[0], e.strerror))
        with lock:
            running.pop(uid, None)
            comm.send(res, dest=0, tag=uid)

    st = MPI.Status()
    while True:
        with lock:
            got = comm.Iprobe(source=0, tag=TAG_CMD, status=st)
            msg = comm.recv(source=0, tag=TAG_CMD) if got else None
        if not got:
            time.sleep(POLL_S)
            continue
        if msg is None:
            for t in threads:
                t.join()
            return 0
        if msg[0] == "stats":
            with lock:
                comm.send(_cpu_children(), dest=0, tag=TAG_STATS)
        elif msg[0] == "kill":
            with lock:
                p = running.get(msg[1])
            if p is not None and p.poll() is None:
                p.terminate()
        else:
            t = threading.Thread(target=one, args=msg, daemon=True)
            t.start()
            threads.append(t)


def main(argv, run_main):
    """The validation under MPI: run_main(argv without --mpi) on rank 0, the command service on
    the others. Returns the exit status of this rank."""
    global _pool, _started
    _started = True
    argv = [a for a in argv if a != "--mpi"]
    MPI, comm = _comm()
    # MPI is up; from here on nothing this process starts may take itself for a rank: the steps
    # that start programs directly, not through Runner (the POV-Ray pipeline, git), inherit
    # os.environ.
    for k in list(os.environ):
        if k.startswith(("OMPI_", "PMIX_", "PMI_")):
            del os.environ[k]
    if comm.Get_rank() != 0:
        return _serve(MPI, comm)
    try:
        return run_main(argv)
    finally:
        if _pool:
            _pool.close()
        else:  # the validation ended before it started any command (--help, a usage error)
            for r in range(1, comm.Get_size()):
                comm.send(None, dest=r, tag=TAG_CMD)


def attach(runner, args):
    """Rank 0, once the validation has its runner: under MPI the runner's commands go to the
    pool, and the validation's thread pool gets a thread per slot of every rank. Otherwise
    nothing."""
    global _pool
    if not _started:
        return
    MPI, comm = _comm()
    _pool = Pool(comm, args.jobs)
    runner.pool = _pool
    args.jobs *= comm.Get_size()
