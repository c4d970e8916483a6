"""One chunk of a scene, computed by the MPI ranks of one launch, written as one chunk file.

Work is shared by dynamic self-scheduling from a one-sided MPI counter: rank 0 exposes two
int64 slots in an RMA window (``MPI.Win.Allocate``); every rank, rank 0 included, draws the next
unit with an atomic fetch-and-add (``MPI_Fetch_and_op``, passive target, one ``Lock_all``
epoch; MPI-3, Gropp, Hoefler, Thakur & Lusk 2014, "Using Advanced MPI", ch. 4) and computes
it, until the counter passes the number of units. There is no master rank: no core waits in a
blocking receive (which busy-polls in MPICH), and the draw costs microseconds against points
that cost milliseconds to minutes and differ by 100x and more. The second slot counts points
done, which gives rank 0's progress display for the whole chunk. ``schedule="cyclic"`` (unit
u to rank u mod R, no communication) is kept for comparison: on the heterogeneous grid of
benchmarks/sweep.py (costs 27x apart) the counter leaves the two ranks' CPU times within 1%
of each other, the cyclic split 6% apart (one rank idle for 1.7 s of 17 s); a draw costs ~6 us.

Within shared memory the atomics need no progress from the target; across nodes they rely on
the network's atomics (UCX/OFI provide them on InfiniBand, Slingshot, Omni-Path; over plain
TCP a fetch-and-add may wait until rank 0 next enters MPI, i.e. up to one point).

Ranks that run out of work wait in a non-blocking barrier polled with growing sleeps, not in a
spinning collective; then rank 0 gathers the records and writes the chunk file (so rank 0 holds
the whole chunk: about 2 x points x max_poincare x (n + 1) x 8 bytes with Poincare points;
size chunks accordingly). Results are a
function of the scene and the point alone (a unit is computed start to end by one rank, the
kernels are deterministic), so the chunk is bitwise the same for any number of ranks.

mpi4py is imported only when a launcher started the process (or mpi4py is already loaded, as
under ``python -m mpi4py``); a plain ``stickslip sweep`` runs serially without MPI.
"""
import json
import os
import socket
import sys
import time
import traceback
from pathlib import Path

import numpy as np

from .atlas import STATUS, STATUS_CODE, Layout, write_chunk

# Environment variables through which launchers state the world size they started.
WORLD_SIZE_VARS = ("PMI_SIZE", "OMPI_COMM_WORLD_SIZE")
LAUNCHER_VARS = WORLD_SIZE_VARS + ("PMI_RANK", "PMIX_RANK", "OMPI_COMM_WORLD_RANK", "MPI_LOCALNRANKS",
                                   "SLURM_STEP_NUM_TASKS")
SCHEDULES = ("counter", "cyclic")
PROGRESS = ("auto", "bar", "log", "none")


class LaunchError(RuntimeError):
    """The MPI world does not match what the launcher started (or what was asked for)."""


# --------------------------------------------------------------------------- communicators

class SerialComm:
    """Stand-in for ``MPI.COMM_WORLD`` in a process started without a launcher."""
    rank = 0
    size = 1

    def gather(self, obj, root=0):
        return [obj]

    def node_size(self):
        return 1

    def barrier_nonspinning(self):
        pass

    def abort(self, code=1):
        raise SystemExit(code)

    def library(self):
        return "none (serial)"


class MPIComm:
    """The few operations the sweep needs, on an mpi4py communicator."""

    def __init__(self, comm):
        from mpi4py import MPI
        self.MPI = MPI
        self.comm = comm
        self.rank = comm.Get_rank()
        self.size = comm.Get_size()

    def gather(self, obj, root=0):
        return self.comm.gather(obj, root=root)

    def node_size(self):
        local = self.comm.Split_type(self.MPI.COMM_TYPE_SHARED)
        n = local.Get_size()
        local.Free()
        return n

    def barrier_nonspinning(self):
        """Wait for every rank without spinning a core: ``Ibarrier`` polled with growing sleeps."""
        if self.size == 1:
            return
        req = self.comm.Ibarrier()
        delay = 1e-3
        while not req.Test():
            time.sleep(delay)
            delay = min(1.5 * delay, 0.05)

    def abort(self, code=1):
        self.comm.Abort(code)

    def library(self):
        return self.MPI.Get_library_version().splitlines()[0].strip()


def launched():
    """Whether an MPI launcher (or ``python -m mpi4py``) started this process."""
    return "mpi4py.MPI" in sys.modules or any(v in os.environ for v in LAUNCHER_VARS)


def world():
    """``MPIComm(MPI.COMM_WORLD)`` under a launcher, else ``SerialComm()`` (mpi4py not loaded)."""
    if launched():
        from mpi4py import MPI
        return MPIComm(MPI.COMM_WORLD)
    return SerialComm()


def expected_world_size(env=None):
    """(size, source) that the launcher states, or (None, '') when it states none.

    PMI_SIZE (MPICH hydra, Intel MPI, srun --mpi=pmi2) and OMPI_COMM_WORLD_SIZE (Open MPI) are
    the launcher's world size and must all agree; only without them SLURM_STEP_NUM_TASKS of a
    direct ``srun`` launch is used (under mpiexec inside SLURM it counts proxies, not ranks)."""
    env = os.environ if env is None else env
    found = {v: int(env[v]) for v in WORLD_SIZE_VARS if v in env}
    if found:
        sizes = set(found.values())
        if len(sizes) > 1:
            raise LaunchError(f"the launcher's variables disagree: {found}")
        return sizes.pop(), ", ".join(f"{k}={v}" for k, v in found.items())
    if "SLURM_STEP_NUM_TASKS" in env:
        return int(env["SLURM_STEP_NUM_TASKS"]), f"SLURM_STEP_NUM_TASKS={env['SLURM_STEP_NUM_TASKS']}"
    return None, ""


def check_launch(comm, expect=None, env=None):
    """Fail loudly if COMM_WORLD is not what the launcher started: a launcher that does not
    belong to the MPI library mpi4py was built against starts N singletons, each rank 0 of a
    world of 1, each computing everything. ``expect``: the size asked for on the command line."""
    env = os.environ if env is None else env
    size, source = expected_world_size(env)
    hint = (f"MPI.COMM_WORLD has {comm.size} process(es) (library: {comm.library()}). Launch with the mpiexec "
            f"of the same MPI library as mpi4py (here {Path(sys.executable).parent / 'mpiexec'}).")
    if size is not None and size != comm.size:
        raise LaunchError(f"the launcher started {size} processes ({source}) but {hint}")
    if "MPI_LOCALNRANKS" in env:
        local = comm.node_size() if comm.size > 1 else 1
        if int(env["MPI_LOCALNRANKS"]) != local:
            raise LaunchError(f"the launcher started {env['MPI_LOCALNRANKS']} processes on this node "
                              f"(MPI_LOCALNRANKS) but {local} share this node's MPI memory; {hint}")
    if expect is not None and expect != comm.size:
        raise LaunchError(f"{expect} ranks were asked for (--expect-ranks) but {hint}")


class LocalCounter:
    """Counters of a serial run."""

    def __init__(self, n_slots=2):
        self.v = [0] * n_slots

    def fetch_add(self, slot, value=1):
        old = self.v[slot]
        self.v[slot] += value
        return old

    def read(self, slot):
        return self.v[slot]

    def close(self):
        pass


class SharedCounter:
    """int64 counters on rank 0, updated atomically by every rank (MPI one-sided, passive target)."""

    def __init__(self, mcomm, n_slots=2):
        MPI = mcomm.MPI
        self.MPI = MPI
        item = MPI.INT64_T.Get_size()
        self.win = MPI.Win.Allocate(n_slots * item if mcomm.rank == 0 else 0, item, comm=mcomm.comm)
        if mcomm.rank == 0:
            self.win.Lock(0, MPI.LOCK_EXCLUSIVE)
            self.win.Put(np.zeros(n_slots, dtype=np.int64), 0)
            self.win.Unlock(0)
        mcomm.comm.Barrier()
        self.win.Lock_all()
        self._one = np.ones(1, dtype=np.int64)
        self._out = np.zeros(1, dtype=np.int64)

    def fetch_add(self, slot, value=1):
        self._one[0] = value
        self.win.Fetch_and_op(self._one, self._out, 0, slot, self.MPI.SUM)
        self.win.Flush(0)
        return int(self._out[0])

    def read(self, slot):
        self.win.Fetch_and_op(self._one, self._out, 0, slot, self.MPI.NO_OP)
        self.win.Flush(0)
        return int(self._out[0])

    def close(self):
        self.win.Unlock_all()
        self.win.Free()


def _draws(schedule, counter, rank, size, n_units):
    if schedule == "cyclic":
        yield from range(rank, n_units, size)
        return
    while True:
        u = counter.fetch_add(0, 1)
        if u >= n_units:
            return
        yield u


# --------------------------------------------------------------------------- progress

def _fmt_time(s):
    if not np.isfinite(s):
        return "--"
    s = int(round(s))
    h, r = divmod(s, 3600)
    m, s = divmod(r, 60)
    return f"{h}h{m:02d}m" if h else (f"{m}m{s:02d}s" if m else f"{s}s")


def launcher_has_tty():
    """Under mpiexec a rank's stderr is a pipe to the launcher, which forwards it: look whether the
    launcher's own stderr is a terminal (Linux /proc; False where that cannot be told)."""
    pid, last = os.getppid(), None
    for _ in range(4):
        try:
            name = Path(f"/proc/{pid}/comm").read_text().strip()
            if not name.startswith(("hydra_pmi_proxy", "mpiexec", "mpirun", "orted", "prted", "prterun")):
                break
            last = pid
            pid = int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            break
    if last is None:
        return False
    try:
        return os.readlink(f"/proc/{last}/fd/2").startswith(("/dev/pts/", "/dev/tty"))
    except OSError:
        return False


class Progress:
    """Points done of total, rate and ETA, on rank 0: a bar on a terminal, else a one-line log
    record every ``log_every`` seconds."""

    def __init__(self, total, label, mode="auto", stream=None, log_every=30.0):
        self.stream = stream or sys.stderr
        if mode == "auto":
            tty = getattr(self.stream, "isatty", lambda: False)()
            mode = "bar" if (tty or (launched() and launcher_has_tty())) else "log"
        self.mode, self.total, self.label, self.log_every = mode, total, label, log_every
        self.t0 = time.perf_counter()
        self.last = -np.inf
        self.done = 0

    def _line(self, done):
        el = time.perf_counter() - self.t0
        rate = done / el if el > 0 else 0.0
        eta = (self.total - done) / rate if rate > 0 else np.inf
        pct = 100.0 * done / self.total if self.total else 100.0
        return done, pct, rate, eta, el

    def update(self, done, force=False):
        self.done = done
        if self.mode == "none":
            return
        now = time.perf_counter()
        interval = 0.2 if self.mode == "bar" else self.log_every
        if not force and now - self.last < interval:
            return
        self.last = now
        done, pct, rate, eta, el = self._line(done)
        if self.mode == "bar":
            width = 30
            fill = int(width * done / self.total) if self.total else width
            self.stream.write(f"\r{self.label} [{'#' * fill}{'.' * (width - fill)}] {done}/{self.total} "
                              f"{pct:3.0f}% {rate:.3g} pt/s ETA {_fmt_time(eta)}  ")
        else:
            stamp = time.strftime("%Y-%m-%dT%H:%M:%S")
            self.stream.write(f"{stamp} {self.label}: {done}/{self.total} points ({pct:.0f}%), {rate:.3g} pt/s, "
                              f"elapsed {_fmt_time(el)}, ETA {_fmt_time(eta)}\n")
        self.stream.flush()

    def close(self):
        if self.mode == "bar":
            self.update(self.done, force=True)
            self.stream.write("\n")
            self.stream.flush()


# --------------------------------------------------------------------------- computing

def compute_unit(scene, layout, unit, compute=None, on_point=None):
    """Records of one unit's points, in order. Mode follow: each point starts from the previous
    point's final state; after a point that did not end with status ok (or with a non-finite
    state) the line restarts from the scene's x0, and that point's message says so. A Python
    exception in the point kernel is caught and recorded as status ``error`` with its reason.
    ``compute``: the point kernel, default ``point.compute_point``."""
    if compute is None:
        from .point import compute_point as compute
    records = []
    x = scene.x0
    note = ""
    for p in unit.points:
        t = time.perf_counter()
        try:
            res = compute(scene.system, p.params, x, scene.settings)
            rec = layout.record(res, x, time.perf_counter() - t)
        except Exception as exc:        # a failing point never takes the sweep down
            rec = layout.error_record(x, time.perf_counter() - t, f"{type(exc).__name__}: {exc}")
        if note:
            rec["message"] = note + ("; " + rec["message"] if rec["message"] else "")
        records.append(rec)
        if scene.mode == "follow":
            ok = rec["status"] == STATUS_CODE["ok"] and bool(np.all(np.isfinite(rec["x_final"])))
            x = rec["x_final"] if ok else scene.x0
            note = "" if ok else f"continuation restarted from x0 (previous point: {STATUS[rec['status']]})"
        if on_point is not None:
            on_point()
    return records


def run_chunk(scene, k, n, out, comm=None, schedule="counter", progress="auto", log_every=30.0,
              expect_ranks=None, compute=None, stream=None):
    """Compute chunk k of n of ``scene`` on the ranks of ``comm`` (default: ``world()``) and write
    it to ``out`` (rank 0). Returns a dict of timings and counts on rank 0, None elsewhere.

    Raises ``LaunchError`` before any work if the MPI world is not what the launcher started."""
    if schedule not in SCHEDULES:
        from .errors import InputError
        raise InputError("--schedule", f"unknown schedule {schedule!r}", ", ".join(SCHEDULES))
    comm = comm or world()
    check_launch(comm, expect_ranks)
    t_start = time.perf_counter()
    chunk = scene.chunk(k, n)
    layout = Layout(scene)
    counter = SharedCounter(comm) if comm.size > 1 else LocalCounter()
    stream = stream or sys.stderr
    prog = Progress(chunk.n_points, f"{scene.name} chunk {k}/{n}", progress if comm.rank == 0 else "none",
                    stream, log_every)

    def on_point():
        done = counter.fetch_add(1, 1) + 1
        if comm.rank == 0:
            prog.update(done)

    mine = {}
    compute_s = 0.0
    cpu0 = time.process_time()
    try:
        for u in _draws(schedule, counter, comm.rank, comm.size, len(chunk.units)):
            t = time.perf_counter()
            mine[u] = compute_unit(scene, layout, chunk.units[u], compute, on_point)
            compute_s += time.perf_counter() - t
        t_done = time.perf_counter()
        cpu_s = time.process_time() - cpu0
        comm.barrier_nonspinning()
        t_all = time.perf_counter()
        if comm.rank == 0:
            prog.update(counter.read(1), force=True)
            prog.close()
    except BaseException:
        if comm.size > 1:       # one rank's failure must not leave the others waiting forever
            traceback.print_exc()
            sys.stderr.flush()
            comm.abort(1)
        raise
    gathered = comm.gather({"records": mine, "compute_s": compute_s, "cpu_s": cpu_s, "idle_s": t_all - t_done,
                            "units": len(mine)}, root=0)
    counter.close()
    if comm.rank != 0:
        return None
    t_gathered = time.perf_counter()
    by_unit = {}
    for g in gathered:
        by_unit.update(g["records"])
    records = [r for u in range(len(chunk.units)) for r in by_unit[u]]
    timing = {"wall_s": 0.0, "compute_s": [g["compute_s"] for g in gathered], "cpu_s": [g["cpu_s"] for g in gathered],
              "idle_s": [g["idle_s"] for g in gathered], "units": [g["units"] for g in gathered],
              "gather_s": t_gathered - t_all}
    meta = {"mpi_size": np.int64(comm.size), "schedule": schedule, "host": socket.gethostname(),
            "mpi_library": comm.library()}
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    t_w = time.perf_counter()
    timing["wall_s"] = t_w - t_start       # up to the write
    meta["timing"] = json.dumps(timing)
    write_chunk(out, scene, chunk, records, meta)
    timing["write_s"] = time.perf_counter() - t_w
    timing["wall_s"] = time.perf_counter() - t_start
    n_failed = sum(1 for r in records if r["status"] != STATUS_CODE["ok"])
    return {"out": str(out), "k": k, "n": n, "n_points": len(records), "n_units": len(chunk.units),
            "n_failed": n_failed, "mpi_size": comm.size, "schedule": schedule, **timing,
            "point_s": float(sum(r["wall_s"] for r in records))}
