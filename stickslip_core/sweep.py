"""One chunk of a scene, computed by the MPI ranks of one launch, written as one chunk file.

Work is shared by dynamic self-scheduling from a one-sided MPI counter: rank 0 exposes two
int64 slots in an RMA window (``MPI.Win.Allocate``); every rank, rank 0 included, draws the next
unit with an atomic fetch-and-add (``MPI_Fetch_and_op``, passive target, one ``Lock_all``
epoch; MPI-3, Gropp, Hoefler, Thakur & Lusk 2014, "Using Advanced MPI", ch. 4) and computes
it, until the counter passes the number of units. There is no master rank: no core waits in a
blocking receive (which busy-polls in MPICH), and a draw is cheap against a point, while the
points of one grid differ in cost by orders of magnitude, which a fixed split cannot balance.
The second slot counts points done, which gives rank 0's progress display for the whole chunk.
``schedule="cyclic"`` (unit u to rank u mod R, no communication) is kept for comparison
(``benchmarks/sweep.py`` measures the ranks' balance under both on a heterogeneous grid).

Within shared memory the atomics need no progress from the target; across nodes they rely on
the network's atomics (UCX/OFI provide them on InfiniBand, Slingshot, Omni-Path; over plain
TCP a fetch-and-add may wait until rank 0 next enters MPI, i.e. up to one point).

A rank that dies (killed, out of memory) must not leave the others waiting for it forever: under
MPICH's hydra ``mpiexec`` the launcher kills the whole job within a second, but ``srun`` without
``--kill-on-bad-exit`` lets the survivors run on, finish alone and wait in the final barrier until
the job's time limit (docs/reliability.md). So every rank also runs a watchdog thread
(``PeerWatchdog``) that checks once a second that the ranks sharing its node are still alive (by
process id and start time, from /proc) and aborts the job (``MPI_Abort``) when one is gone; the
chunk file is written only after every rank has delivered its records, so nothing that looks
complete is left behind. Once the records are gathered only rank 0 works on (it writes the
file); the other ranks then watch rank 0 alone and, should it vanish, leave at once: with
success if the chunk file is there whole (rank 0 died after writing it), else aborting. Ranks
on other nodes are covered by the launcher (``srun --kill-on-bad-exit=1`` in the SLURM
profile) and by the watchdogs of their own node.

A Ctrl-C must end a chunk at once too: a rank takes SIGINT's default action (the command line
sets it before MPI starts, ``lifetime.Interrupts``), since a ``KeyboardInterrupt`` waits while
a rank is inside MPI, is dropped inside numba's compiler, and where raised leaves through
``MPI_Finalize`` while the other ranks wait for it. A rank whose workflow is gone
(``STICKSLIP_OWNER``) ends too (``lifetime.watch_owner``).

Ranks that run out of work wait in a non-blocking barrier polled with growing sleeps, not in a
spinning collective; then rank 0 gathers the records and writes the chunk file (so rank 0 holds
the whole chunk: up to 3 x points x max_poincare x (n + 1) x 8 bytes with Poincare points,
``cost.estimate``; a chunk that cannot fit this node's memory, or its file the free disk, is
refused before any point is computed, ``cost.check_chunk_resources``). Results are a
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

from .atlas import verify_chunk, write_chunk
from .catalogue import STATUS, STATUS_CODE, Catalogue
from .cost import check_chunk_resources
from .errors import InputError
from .formatting import format_duration
from .lifetime import WORLD_SIZE_VARS, Watchdog, process_start, under_launcher
from .point import compute_point
from .regimes import CODE as REGIME_CODE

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

    def bcast(self, obj, root=0):
        return obj

    def node_peers(self):
        return []

    def node_size(self):
        return 1

    def barrier_nonspinning(self, check=None, check_every=0.5):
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

    def bcast(self, obj, root=0):
        return self.comm.bcast(obj, root=root)

    def node_peers(self):
        """(world rank, pid, start time) of the other ranks that share this node's memory."""
        local = self.comm.Split_type(self.MPI.COMM_TYPE_SHARED)
        everyone = local.allgather((self.rank, os.getpid(), process_start(os.getpid())))
        local.Free()
        return [e for e in everyone if e[0] != self.rank]

    def node_size(self):
        local = self.comm.Split_type(self.MPI.COMM_TYPE_SHARED)
        n = local.Get_size()
        local.Free()
        return n

    def barrier_nonspinning(self, check=None, check_every=0.5):
        """Wait for every rank without spinning a core: ``Ibarrier`` polled with growing sleeps;
        ``check()`` is called every ``check_every`` seconds meanwhile."""
        if self.size == 1:
            return
        req = self.comm.Ibarrier()
        delay = 1e-3
        t_check = time.monotonic() + check_every
        while not req.Test():
            time.sleep(delay)
            delay = min(1.5 * delay, 0.05)
            if check is not None and time.monotonic() > t_check:
                check()
                t_check = time.monotonic() + check_every

    def abort(self, code=1):
        self.comm.Abort(code)

    def library(self):
        return self.MPI.Get_library_version().splitlines()[0].strip()


class PeerWatchdog(Watchdog):
    """``lifetime.Watchdog`` on the other ranks of this node (``node_peers``): on the first that
    is gone, by default one line on stderr and ``MPI_Abort`` of COMM_WORLD, which the launcher
    turns into the end of every rank."""

    def __init__(self, mcomm, peers, interval=1.0, on_lost=None, stream=None):
        self.mcomm = mcomm
        self.stream = stream or sys.stderr
        super().__init__(peers, on_lost or self._abort, interval, name="stickslip-peer-watchdog")

    def _abort(self, rank, pid):
        report_lost(rank, pid, self.stream)
        self.mcomm.abort(EXIT_RANK_LOST)


EXIT_RANK_LOST = 5


def report_lost(rank, pid, stream=None):
    stream = stream or sys.stderr
    stream.write(f"stickslip sweep: error: rank {rank} (pid {pid}) on this node ended before the chunk was done; "
                 f"ending every rank (no chunk file is written; run the chunk again)\n")
    stream.flush()


def launched():
    """Whether an MPI launcher (or ``python -m mpi4py``) started this process."""
    return "mpi4py.MPI" in sys.modules or under_launcher()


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
                              f"{pct:3.0f}% {rate:.3g} pt/s ETA {format_duration(eta)}  ")
        else:
            stamp = time.strftime("%Y-%m-%dT%H:%M:%S")
            self.stream.write(f"{stamp} {self.label}: {done}/{self.total} points ({pct:.0f}%), {rate:.3g} pt/s, "
                              f"elapsed {format_duration(el)}, ETA {format_duration(eta)}\n")
        self.stream.flush()

    def close(self):
        if self.mode == "bar":
            self.update(self.done, force=True)
            self.stream.write("\n")
            self.stream.flush()


# --------------------------------------------------------------------------- computing

def compute_unit(scene, catalogue, unit, compute=None, on_point=None):
    """Records of one unit's points, in order. Mode follow: each point starts from the previous
    point's final state; after a point that did not end with status ok (or with a non-finite
    state) the line restarts from the scene's x0, and that point's message says so. A Python
    exception in the point kernel is caught and recorded as status ``error`` with its reason.
    ``compute``: the point kernel, default ``point.compute_point``."""
    if compute is None:
        compute = compute_point
    records = []
    x = scene.x0
    note = ""
    for p in unit.points:
        if p.x0 is not None:            # a swept initial state (mode fixed)
            x = np.asarray(p.x0, float)
        t = time.perf_counter()
        try:
            res = compute(scene.system, p.params, x, scene.settings)
            rec = catalogue.record(res, x, time.perf_counter() - t)
        except Exception as exc:        # a failing point never takes the sweep down
            rec = catalogue.error_record(x, time.perf_counter() - t, f"{type(exc).__name__}: {exc}")
        bad = _nan_outputs(rec) if rec["status"] == STATUS_CODE["ok"] else ""
        if bad:                         # an "ok" that carries NaN is a failure, said so, never a value
            rec["status"], rec["regime"] = STATUS_CODE["nonfinite"], REGIME_CODE["failed"]
            rec["message"] = f"non-finite result ({bad}) though the integration ended ok" + \
                ("; " + rec["message"] if rec["message"] else "")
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


def _check_root(comm, root, scene, k, n, out):
    """Called while waiting for rank 0 to write the file: if rank 0 (on this node) is gone, exit 0
    where it wrote the chunk whole (the file verifies and is this chunk), else abort the job."""
    if not root or process_start(root[0][1]) == root[0][2]:
        return
    try:
        done = verify_chunk(out).get("chunk_key") == scene.chunk_key(k, n)
    except Exception:                   # noqa: BLE001 -- anything short of a whole chunk
        done = False
    if done:
        sys.stderr.flush()
        os._exit(0)
    report_lost(0, "?")
    comm.abort(EXIT_RANK_LOST)


def _nan_outputs(rec):
    """Names of a record's results that are NaN (or a non-finite final state). -inf exponents
    are not among them: a tangent direction that collapses in finite time (both masses sticking
    in the exact model) has exponent -inf."""
    bad = []
    if "x_final" in rec and not np.all(np.isfinite(rec["x_final"])):
        bad.append("x_final")
    for name in ("lambda_max", "spectrum", "stick_fraction", "averaged_time"):
        if name in rec and np.any(np.isnan(np.asarray(rec[name], float))):
            bad.append(name)
    return ", ".join(bad)


def _warm_up(scene, point):
    """One time unit of the chunk's first point, untimed: compiles (or loads from the cache) every
    kernel the points will use, so that a cold cache's compile time is not booked as the first
    points' cost in the atlas. A failure here is left to the point itself to report."""
    from dataclasses import replace

    try:
        compute_point(scene.system, point.params, scene.x0,
                      replace(scene.settings, transient=0.0, time=1.0, target_stderr=0.0, stop_when_periodic=False,
                              max_wall=0.0))
    except Exception:       # noqa: BLE001 - the timed computation of the point reports it
        pass


def run_chunk(scene, k, n, out, comm=None, schedule="counter", progress="auto", log_every=30.0,
              expect_ranks=None, compute=None, stream=None):
    """Compute chunk k of n of ``scene`` on the ranks of ``comm`` (default: ``world()``) and write
    it to ``out`` (rank 0). Returns a dict of timings and counts on rank 0, None elsewhere.

    Raises ``LaunchError`` before any work if the MPI world is not what the launcher started."""
    if schedule not in SCHEDULES:
        raise InputError("--schedule", f"unknown schedule {schedule!r}", ", ".join(SCHEDULES))
    comm = comm or world()
    check_launch(comm, expect_ranks)
    t_start = time.perf_counter()
    # sizes checked on rank 0 (its memory holds the chunk, its file system takes the file), before
    # any work, and the verdict shared so that every rank stops alike
    refusal = None
    if comm.rank == 0:
        try:
            check_chunk_resources(scene, k, n, out)
        except InputError as exc:
            refusal = (exc.field, exc.problem, exc.allowed)
    refusal = comm.bcast(refusal, root=0)
    if refusal is not None:
        if comm.rank != 0:          # rank 0 reports it, once
            raise SystemExit(2)
        raise InputError(*refusal)
    chunk = scene.chunk(k, n)
    catalogue = Catalogue(scene)
    counter = SharedCounter(comm) if comm.size > 1 else LocalCounter()
    watchdog = PeerWatchdog(comm, comm.node_peers()).start() if comm.size > 1 else None
    stream = stream or sys.stderr
    prog = Progress(chunk.n_points, f"{scene.name} chunk {k}/{n}", progress if comm.rank == 0 else "none",
                    stream, log_every)

    def on_point():
        done = counter.fetch_add(1, 1) + 1
        if comm.rank == 0:
            prog.update(done)

    mine = {}
    if compute is None and chunk.units:
        _warm_up(scene, chunk.units[0].points[0])
    compute_s = 0.0
    cpu0 = time.process_time()
    try:
        for u in _draws(schedule, counter, comm.rank, comm.size, len(chunk.units)):
            t = time.perf_counter()
            mine[u] = compute_unit(scene, catalogue, chunk.units[u], compute, on_point)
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
    # every rank has delivered its records; only rank 0 works on (it writes the file)
    root = [w for w in watchdog.peers if w[0] == 0] if watchdog is not None else []
    if watchdog is not None:
        watchdog.stop()
    counter.close()
    if comm.rank != 0:
        # wait, sleeping, until rank 0 has written the file: were it to die meanwhile, this rank
        # would otherwise wait for it in MPI_Finalize; it leaves at once instead, with success if
        # the chunk was written whole
        comm.barrier_nonspinning(check=lambda: _check_root(comm, root, scene, k, n, out))
        return None
    try:
        return _write_gathered(scene, chunk, k, n, out, comm, schedule, gathered, t_start, t_all)
    finally:
        comm.barrier_nonspinning()      # lets the other ranks go


def _write_gathered(scene, chunk, k, n, out, comm, schedule, gathered, t_start, t_all):
    """Rank 0: the gathered records in chunk order, written as the chunk file; the stats."""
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
