"""Fault injection: kill, corrupt, fill and feed garbage to the pipeline many times, and count.

The harness of ``tests/test_reliability.py`` (a few trials of each function here) and of
``benchmarks/faults.py``, which runs ``main`` below with many:

    python benchmarks/faults.py                    # every fault, the default trial counts
    python benchmarks/faults.py --write-docs       # ... and regenerate docs/reliability.md
    python benchmarks/faults.py --only rank,workflow --trials 5 --seed 3

Faults (each a function here; tests/test_reliability.py runs a few trials of the same functions):

* ``rank``: ``kill -9`` of one MPI rank (0 and 1 in turn) at a random moment of a chunk, under
  MPICH's hydra ``mpiexec`` (which kills the other ranks itself, even with
  ``-disable-auto-cleanup``), and under ``srun --mpi=pmi2`` of a one-node SLURM cluster on
  loopback where the machine can run one (workflow/scripts/local_slurm.py): srun without
  ``--kill-on-bad-exit`` lets the survivors run on, and their watchdog must end the job. Counted: jobs that ended (and how fast), files left that
  look complete (must be 0), processes left (must be 0); a rerun must give the reference chunk.
* ``workflow``: the Snakemake workflow of a small scene killed at a uniformly random moment of
  its run, by SIGINT, SIGTERM or SIGKILL to its process group or SIGKILL to the main process
  alone (its running jobs, orphaned, then end by themselves: they watch it, ``STICKSLIP_OWNER``),
  every other round from a cold numba cache, with a busy process beside it. The killed run and
  its jobs must be gone within ``END_WITHIN_S``; the rerun (``--unlock`` where a lock was left,
  then ``--rerun-incomplete``) must compute exactly the chunks that were not finished and end
  with an atlas identical to an uninterrupted run's.
* ``signals``: ``mpiexec -n 2 stickslip sweep`` ended at a uniformly random moment of its start
  or its points, by a Ctrl-C (SIGINT to mpiexec's process group, as a terminal sends it) or by
  the death of the workflow that started it (SIGKILL of the process named in its
  ``STICKSLIP_OWNER``), half of the trials with an empty numba cache (the moment then falls into
  the kernels' compilation, as in a fresh clone), with busy processes beside it. Counted: jobs
  that ended within ``END_WITHIN_S`` with no process left and no file that is not whole.
* ``corrupt``: a chunk file truncated, bytes flipped, a block zeroed, a value changed through
  HDF5 (a valid file with a wrong number), its checksum removed, emptied, replaced by another
  chunk; the merge must refuse it by name or, where the bytes hit were unused, give the
  reference atlas; silent wrong atlases must be 0. Two trials through the workflow: the corrupt
  chunk is moved aside and computed again, the atlas equals the reference.
* ``disk``: ``stickslip sweep`` and ``stickslip merge`` writing into a small tmpfs (root only)
  of every size from nothing to enough: a clean one-line error or a complete file, never a
  crash or a traceback, the files already there intact, no temporary file left.
* ``locking``: HDF5's file locks against a file held by another process, with and without
  ``HDF5_USE_FILE_LOCKING=FALSE``. Every other run of this script has the variable set (the
  workflow sets it for its jobs), i.e. the fault tests double as runs without HDF5 locks.
* ``numerical``: a sweep whose points overflow, divide by zero in the integrator, pass
  max_steps or max_wall, raise, or return NaN: each flagged with its reason, the rest exact.
* ``input``: the property-based checks of tests/test_fuzz.py with many more examples, and
  absurd sizes refused with an estimate.

Results go to benchmarks/out/faults.json; ``--write-docs`` renders docs/reliability.md from it.
"""
import argparse
import base64
import contextlib
import copy
import datetime
import hashlib
import json
import os
import platform
import random
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent
STICKSLIP = BIN / "stickslip"
MPIEXEC = BIN / "mpiexec"
SNAKEFILE = ROOT / "Snakefile"
OUT_JSON = ROOT / "benchmarks" / "out" / "faults.json"
DOCS = ROOT / "docs" / "reliability.md"
END_WITHIN_S = 10.0         # a job with a dead rank, a Ctrl-C or a dead workflow must end within this time

# Eight points of the tiny example map, long enough (about 1-5 s each on one core, with the
# load) that a rank can be killed in the middle of the chunk.
SLOW_SCENE = {
    "name": "slow_map", "system": "stickslip", "params": {"eps": 100.0}, "x0": [0.4, -0.56, -0.12, 0.12],
    "sweep": [{"param": "xi2", "linspace": [0.8, 1.6, 4]}, {"param": "gamma", "logspace": [0.03, 3.0, 2]}],
    "needs": ["regime", "lambda_max", "poincare", "stick_fraction"],
    "settings": {"method": "dp5", "rtol": 1e-7, "atol": 1e-9, "transient": 50, "time": 100000, "n_history": 20,
                 "max_poincare": 64},
}

# The workflow of the kill trials: Fig. 28's scene on six values of gamma, one point a chunk.
WORKFLOW_CONFIG = {
    "results": "results", "logs": "logs", "mpi": {"launcher": "mpiexec", "ranks": 2}, "chunk_size": 1,
    "target_stderr": 0.05, "formats": ["png"], "points": [],
    "scenes": {"fig28": {"scene": str(ROOT / "config" / "scenes" / "fig28.yaml"), "figures": ["bifurcation"],
                         "grid": {"gamma": 6},
                         "settings": {"transient": 20, "time": 40, "n_history": 10, "n_batches": 5}}},
}
WORKFLOW_TARGET = "results/fig28/atlas.nc"
KILLS = ("SIGINT-group", "SIGTERM-group", "SIGKILL-group", "SIGKILL-main")


def env(locking=False):
    """Environment of every process started here: this interpreter's bin first, and HDF5 file
    locking off (the setting for network file systems) unless ``locking``."""
    e = dict(os.environ)
    e["PATH"] = f"{BIN}{os.pathsep}{e.get('PATH', '')}"
    e.pop("HDF5_USE_FILE_LOCKING", None)
    if not locking:
        e["HDF5_USE_FILE_LOCKING"] = "FALSE"
    return e


def log(msg):
    print(msg, file=sys.stderr, flush=True)


def same(a, b):
    """Whether two atlases or chunk files hold the same results, bitwise: ``atlas.differences``,
    which leaves out timing and how and when a file was made; here also the git commit (the
    repository may get a commit while this script runs)."""
    from stickslip_core.atlas import VOLATILE_ATTRS, differences
    return differences(a, b, ignore_attrs=VOLATILE_ATTRS + ("git_commit",)) == []


# --------------------------------------------------------------------------- processes

def _stat_fields(pid):
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return text.rsplit(")", 1)[1].split()     # state, ppid, pgrp, session, ...


def session_pids(sid):
    """Live (non-zombie) processes of session ``sid``."""
    out = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            f = _stat_fields(d)
            if f and f[0] not in ("Z", "X") and int(f[3]) == sid:
                out.append(int(d))
    return out


def pids_under(directory):
    """Live processes whose working directory is ``directory`` or below (the jobs of a workflow
    run with --directory, orphaned or not)."""
    directory = str(Path(directory).resolve())
    out = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                cwd = os.readlink(f"/proc/{d}/cwd")
            except OSError:
                continue
            f = _stat_fields(d)
            if f and f[0] not in ("Z", "X") and (cwd == directory or cwd.startswith(directory + os.sep)):
                out.append(int(d))
    return out


def pids_with(word):
    """Live processes whose command line contains ``word`` (a file name unique to one trial:
    found wherever the launcher started them, e.g. by slurmstepd outside our session)."""
    out = []
    word = str(word).encode()
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                cmd = Path(f"/proc/{d}/cmdline").read_bytes()
            except OSError:
                continue
            f = _stat_fields(d)
            if word in cmd and f and f[0] not in ("Z", "X"):
                out.append(int(d))
    return out


def rank_pids(word):
    """{rank: pid} of the MPI ranks (Python processes with PMI_RANK or SLURM_PROCID) whose command
    line contains ``word``."""
    ranks = {}
    for pid in pids_with(word):
        try:
            environ = Path(f"/proc/{pid}/environ").read_bytes().split(b"\0")
            cmd = Path(f"/proc/{pid}/cmdline").read_bytes()
        except OSError:
            continue
        if b"python" not in cmd:
            continue
        for item in environ:
            if item.startswith((b"PMI_RANK=", b"SLURM_PROCID=")):
                ranks.setdefault(int(item.split(b"=", 1)[1]), pid)
    return ranks


def wait_gone(pids_fn, timeout):
    """Wait until ``pids_fn()`` is empty; returns what is left after ``timeout`` seconds."""
    t_end = time.monotonic() + timeout
    left = pids_fn()
    while left and time.monotonic() < t_end:
        time.sleep(0.2)
        left = pids_fn()
    return left


class Run:
    """A command in its own session, its output collected by a thread; ``wait_for(pattern)``
    waits for a line that matches."""

    def __init__(self, cmd, cwd=None, environ=None, log_path=None):
        self.lines = []
        self.cond = threading.Condition()
        self.proc = subprocess.Popen([str(c) for c in cmd], cwd=cwd, env=environ or env(), stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, text=True, start_new_session=True)
        self.log_path = log_path
        self.t0 = time.monotonic()
        self.thread = threading.Thread(target=self._read, daemon=True)
        self.thread.start()

    def _read(self):
        for line in self.proc.stdout:
            with self.cond:
                self.lines.append(line)
                self.cond.notify_all()

    def wait_for(self, pattern, timeout, count=1):
        """Wait until ``count`` lines match ``pattern``; False after ``timeout`` s or the end."""
        rx = re.compile(pattern)
        t_end = time.monotonic() + timeout
        with self.cond:
            while True:
                if sum(1 for ln in self.lines if rx.search(ln)) >= count:
                    return True
                left = t_end - time.monotonic()
                if left <= 0 or self.proc.poll() is not None:
                    return sum(1 for ln in self.lines if rx.search(ln)) >= count
                self.cond.wait(min(left, 0.2))

    def wait(self, timeout):
        try:
            self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            return None
        self.thread.join(5)
        if self.log_path:
            Path(self.log_path).write_text(self.text)
        return self.proc.returncode

    def kill_all(self):
        """SIGKILL the session's process group and every process left in the session."""
        with contextlib.suppress(ProcessLookupError):
            os.killpg(self.proc.pid, signal.SIGKILL)
        for pid in session_pids(self.proc.pid):
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        self.wait(30)

    @property
    def text(self):
        return "".join(self.lines)


# --------------------------------------------------------------------------- fault: a rank dies

def slow_scene_file(work):
    from stickslip_core.scene import Scene
    path = Path(work) / "slow_map.yaml"
    if not path.exists():
        path.write_text(Scene(SLOW_SCENE).to_yaml())
    return path


def reference_chunk(work):
    """The slow scene's chunk computed in this process, serially (the rank-kill reference)."""
    from stickslip_core.scene import load_scene
    from stickslip_core.sweep import SerialComm, run_chunk
    path = Path(work) / "slow_map-reference.nc"
    if not path.exists():
        t0 = time.perf_counter()
        run_chunk(load_scene(slow_scene_file(work)), 0, 1, path, comm=SerialComm(), progress="none")
        path.with_suffix(".seconds").write_text(str(time.perf_counter() - t0))
    return path


def kill_window(reference):
    """Seconds after the ranks appear within which a kill falls in the middle of the chunk: they
    need ~2 s to start (imports, the kernels' cache), then about half the serial time."""
    seconds = reference.with_suffix(".seconds") if reference is not None else None
    if seconds is None or not seconds.exists():
        return 2.5, 5.0
    half = float(seconds.read_text()) / 2
    return 1.0, 1.5 + 0.8 * half


def sweep_command(scene_path, out, ranks=2, launcher="mpiexec", flags=()):
    # no progress lines: a rank that writes to a launcher which stopped forwarding output (hydra
    # with -disable-auto-cleanup, after the first death) dies of the broken pipe, which would
    # hide what the watchdog does
    tail = [sys.executable, "-m", "mpi4py", STICKSLIP, "sweep", scene_path, "--out", out, "--progress", "none",
            "--expect-ranks", str(ranks)]
    if launcher == "srun":
        return ["srun", "-n", str(ranks), "--mpi=pmi2", *flags, *tail]
    return [MPIEXEC, *flags, "-n", str(ranks), *tail]


def kill_rank_trial(work, rng, reference, launcher="mpiexec", flags=(), rerun=False, environ=None, victim=None):
    """One trial: start a two-rank sweep of the slow scene, wait until its ranks run and a
    random further 2.5..5 s (the middle of the chunk), SIGKILL rank ``victim`` (default: a random one); measure how long the job takes to end, look
    for files and processes left (a file there must be complete and, given ``reference``, the
    chunk computed serially); with ``rerun`` run the chunk again and compare it with ``reference``."""
    from stickslip_core.atlas import verify_chunk
    work = Path(work)
    out = work / f"chunk-{rng.randrange(10 ** 9)}.nc"
    run = Run(sweep_command(slow_scene_file(work), out, launcher=launcher, flags=flags), cwd=work, environ=environ)
    result = {"launcher": launcher + (" " + " ".join(flags) if flags else ""), "victim": None}
    try:
        t_end = time.monotonic() + 90
        while len(rank_pids(out.name)) < 2 and run.proc.poll() is None and time.monotonic() < t_end:
            time.sleep(0.05)
        time.sleep(rng.uniform(*kill_window(reference)))
        ranks = rank_pids(out.name)
        if len(ranks) < 2 or run.proc.poll() is not None:
            result.update(outcome="finished before the kill", rc=run.proc.poll())
            return result
        victim = rng.choice(sorted(ranks)) if victim is None else victim
        result["victim"] = victim
        t_kill = time.monotonic()
        os.kill(ranks[victim], signal.SIGKILL)
        rc = run.wait(60)
        if rc is None:
            result.update(outcome="HANG: still running 60 s after the kill", output=run.text[-2000:])
            return result
        result["rc"] = rc
        # the end: the launcher has exited and no rank of the job runs any more (a launcher that
        # does not clean up may exit first and leave the survivors to the watchdog)
        left = wait_gone(lambda: pids_with(out.name), 30)
        result["end_s"] = time.monotonic() - t_kill
        result["processes_left"] = len(left)
        result["watchdog"] = "ended before the chunk was done" in run.text
        # a file there must be the whole chunk (the kill came after the write): the same as the reference
        result["complete_looking_files"] = 0
        written = False
        if out.exists():
            try:
                verify_chunk(out)
                written = reference is None or same(out, reference)
            except Exception:          # noqa: BLE001
                written = False
            result["complete_looking_files"] = 0 if written else 1
        if written:
            result["outcome"] = "finished before the kill"
            return result
        result["outcome"] = ("ended" if rc != 0 and result["end_s"] <= END_WITHIN_S and not left and not out.exists()
                             else "FAILED")
        if rerun and result["outcome"] == "ended":
            again = Run(sweep_command(slow_scene_file(work), out, launcher=launcher, flags=flags), cwd=work,
                        environ=environ)
            rc2 = again.wait(300)
            if rc2 is None:
                again.kill_all()
            ok = rc2 == 0 and out.exists()
            if ok:
                verify_chunk(out)
                ok = same(out, reference)
            tmp_left = list(work.glob(f".{out.name}.tmp-*"))
            result["rerun_equal"] = bool(ok and not tmp_left)
            if not result["rerun_equal"]:
                result["outcome"] = "FAILED"
                result["output"] = again.text[-2000:]
        return result
    finally:
        if run.proc.poll() is None:
            run.kill_all()
        with contextlib.suppress(FileNotFoundError):
            out.unlink()


def fault_rank(work, trials, rng):
    work = Path(work)
    work.mkdir(parents=True, exist_ok=True)
    ref = reference_chunk(work)
    out = {"trials": [], "slurm": None}
    for i in range(trials):
        r = kill_rank_trial(work, rng, ref, rerun=i % 4 < 2, victim=i % 2)
        log(f"rank {i + 1}/{trials}: {r['launcher']}: victim {r.get('victim')}: {r['outcome']} "
            f"in {r.get('end_s', float('nan')):.2f} s")
        out["trials"].append(r)
    out["slurm"] = rank_under_slurm(work, max(4, trials // 4), rng, ref)
    if out["slurm"].get("skipped"):
        log(f"rank under srun: skipped: {out['slurm']['skipped']}")
    return out


def rank_under_slurm(work, trials, rng, ref):
    """Rank kills under ``srun --mpi=pmi2`` of a one-node SLURM cluster on loopback, which (unlike
    hydra) does not end the job when a task dies: the survivors' watchdog must. Returns
    ``{"trials": [...]}`` or ``{"skipped": reason}`` where the machine cannot run the cluster."""
    sys.path.insert(0, str(ROOT / "workflow" / "scripts"))
    try:
        import local_slurm
    except ImportError as exc:
        return {"skipped": f"workflow/scripts/local_slurm.py: {exc}"}
    if os.geteuid() != 0 or local_slurm.missing_programs():
        return {"skipped": "needs root and Debian's slurm-wlm and munge"}
    results = []
    try:
        with local_slurm.LocalSlurm(Path(tempfile.mkdtemp(prefix="slurm-", dir=work))) as cluster:
            for attempt in range(3):        # MPI_Init under srun fails now and then on this machine
                probe = Run(["srun", "-n", "2", "--mpi=pmi2", sys.executable, "-c",
                             "from mpi4py import MPI; MPI.COMM_WORLD.Barrier(); print('ready')"],
                            environ=cluster.env(env()))
                if probe.wait(60) == 0 and "ready" in probe.text:
                    break
                probe.kill_all()
                time.sleep(10)
            else:
                return {"skipped": "srun could not start two MPI ranks here (MPI_Init failed or hung 3 times): "
                                   + " ".join(probe.text.split())[-200:]}
            for i in range(trials):
                r = kill_rank_trial(work, rng, ref, "srun", (), rerun=i == 0, environ=cluster.env(env()), victim=i % 2)
                log(f"rank srun {i + 1}/{trials}: victim {r.get('victim')}: {r['outcome']} in "
                    f"{r.get('end_s', float('nan')):.2f} s")
                results.append(r)
    except (local_slurm.Unavailable, RuntimeError) as exc:
        return {"skipped": f"no SLURM cluster on this machine: {' '.join(str(exc).split())[:200]}", "trials": results}
    return {"trials": results}


# --------------------------------------------------------------------------- added load

@contextlib.contextmanager
def busy(n=1, limit_s=3600):
    """``n`` processes that spin a core each while the block runs (the "one other process busy"
    of a shared laptop); each also stops by itself after ``limit_s`` seconds."""
    code = f"import time\nt = time.monotonic() + {float(limit_s)}\nwhile time.monotonic() < t:\n    pass\n"
    procs = [subprocess.Popen([sys.executable, "-c", code]) for _ in range(n)]
    try:
        yield procs
    finally:
        for p in procs:
            p.kill()
            p.wait()


# --------------------------------------------------------------------------- fault: Ctrl-C, a dead workflow

SIGNALS = ("SIGINT", "owner")


def table(trials, keys=("how", "cold", "at_s", "end_s", "rc", "processes_left", "file", "outcome")):
    """The trials as a text table (the report of a test that fails)."""
    rows = [[str(t.get(k, "")) for k in keys] for t in trials]
    width = [max([len(k)] + [len(r[i]) for r in rows]) for i, k in enumerate(keys)]
    line = lambda cells: "  ".join(c.ljust(w) for c, w in zip(cells, width))  # noqa: E731
    return "\n".join([line(keys)] + [line(r) for r in rows])


def signal_sweep_trial(work, rng, how, window=(0.2, 8.0), cold=False):
    """One trial: ``mpiexec -n 2 stickslip sweep`` of the slow scene (as the workflow's sweep rule
    runs it), ended ``how`` at a uniform moment of ``window`` seconds after its start: "SIGINT" to
    mpiexec's process group (a Ctrl-C at the terminal; hydra forwards it to the ranks once), or
    "owner", SIGKILL of the process that its ``STICKSLIP_OWNER`` names (the workflow dying).
    With ``cold``, a fresh numba cache: the moment falls into the kernels' compilation. The job
    must end within ``END_WITHIN_S`` of the signal, leave no process and no chunk file that is
    not whole (a temporary file of the killed writer is allowed: the next write removes it)."""
    import socket
    from stickslip_core.atlas import verify_chunk
    from stickslip_core.errors import InputError
    work = Path(work)
    out = work / f"chunk-{rng.randrange(10 ** 9)}.nc"
    environ = env()
    if cold:
        cache = work / f"numba-cache-{out.stem}"
        shutil.rmtree(cache, ignore_errors=True)
        environ["NUMBA_CACHE_DIR"] = str(cache)
    owner = None
    if how == "owner":
        owner = subprocess.Popen(["sleep", "3600"])
        environ["STICKSLIP_OWNER"] = f"{socket.gethostname()}:{owner.pid}"
    cmd = [MPIEXEC, "-n", "2", STICKSLIP, "sweep", slow_scene_file(work), "--out", out, "--progress", "none",
           "--expect-ranks", "2"]
    delay = rng.uniform(*window)
    run = Run(cmd, cwd=work, environ=environ)
    result = {"how": how, "cold": cold, "at_s": round(delay, 2)}
    try:
        time.sleep(delay)
        if run.proc.poll() is not None:
            result.update(outcome="finished before the signal", rc=run.proc.returncode)
            return result
        t_sig = time.monotonic()
        if how == "SIGINT":
            os.killpg(run.proc.pid, signal.SIGINT)
        else:
            owner.kill()
            owner.wait()
        rc = run.wait(120)
        left = wait_gone(lambda: pids_with(out.name), END_WITHIN_S if rc is not None else 0)
        result["end_s"] = round(time.monotonic() - t_sig, 2)
        result["rc"] = rc
        result["processes_left"] = len(left)
        if out.exists():
            try:
                verify_chunk(out)
                result["file"] = "whole"
            except InputError:
                result["file"] = "BROKEN"
        else:
            result["file"] = "none"
        result["tmp_left"] = len(list(work.glob(f".{out.name}.tmp-*")))
        if rc is None:
            result["outcome"] = "HANG: still running 120 s after the signal"
        elif result["end_s"] > END_WITHIN_S or left or result["file"] == "BROKEN":
            result["outcome"] = "FAILED"
        else:
            result["outcome"] = "ended"
        if result["outcome"] != "ended":
            result["output"] = run.text[-2000:]
        return result
    finally:
        if run.proc.poll() is None:
            run.kill_all()
        for pid in pids_with(out.name):
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        if owner is not None and owner.poll() is None:
            owner.kill()
            owner.wait()
        for p in [out, *work.glob(f".{out.name}.tmp-*")]:
            with contextlib.suppress(FileNotFoundError):
                p.unlink()
        if cold:
            shutil.rmtree(work / f"numba-cache-{out.stem}", ignore_errors=True)


def fault_signals(work, trials, rng, load=1, budget_s=None):
    """``trials`` trials of each way (SIGNALS), every other round with a cold numba cache, with
    ``load`` busy processes beside them; no trial starts after ``budget_s`` seconds (the first
    round always runs)."""
    work = Path(work)
    work.mkdir(parents=True, exist_ok=True)
    out = {"trials": [], "load": load}
    t_end = time.monotonic() + budget_s if budget_s else None
    with busy(load):
        for i in range(trials * len(SIGNALS)):
            if t_end is not None and i >= len(SIGNALS) and time.monotonic() > t_end:
                break
            how, cold = SIGNALS[i % len(SIGNALS)], (i // len(SIGNALS)) % 2 == 1
            r = signal_sweep_trial(work, rng, how, window=(2.0, 40.0) if cold else (0.2, 12.0), cold=cold)
            log(f"signals {i + 1}/{trials * len(SIGNALS)}: {how}{' (cold cache)' if cold else ''} at {r['at_s']} s: "
                f"{r['outcome']} in {r.get('end_s', float('nan')):.2f} s")
            out["trials"].append(r)
    return out


# --------------------------------------------------------------------------- fault: the workflow is killed

def snakemake_cmd(work, config_path, *args):
    return [sys.executable, "-m", "snakemake", "-s", SNAKEFILE, "--directory", work, "--configfile", config_path,
            "--cores", "2", *args]


def write_workflow_config(directory):
    import yaml
    path = Path(directory) / "faults-config.yaml"
    path.write_text(yaml.safe_dump(WORKFLOW_CONFIG))
    return path


def finished_jobs(text, rule):
    return len(re.findall(rf"Finished jobid: \d+ \(Rule: {rule}\)", text))


def reference_workflow(base):
    """An uninterrupted run: (work directory, atlas, seconds it took, config path)."""
    base = Path(base)
    base.mkdir(parents=True, exist_ok=True)
    config = write_workflow_config(base)
    work = base / "reference"
    atlas = work / WORKFLOW_TARGET
    if not atlas.exists():
        t0 = time.monotonic()
        run = Run(snakemake_cmd(work, config, WORKFLOW_TARGET), log_path=base / "reference.log")
        rc = run.wait(900)
        if rc != 0:
            run.kill_all()
            raise RuntimeError(f"the reference workflow run failed ({rc}):\n{run.text[-3000:]}")
        (base / "reference.seconds").write_text(str(time.monotonic() - t0))
    return work, atlas, float((base / "reference.seconds").read_text()), config


def _incomplete(work):
    """Outputs that Snakemake marked incomplete (base64 names in .snakemake/incomplete)."""
    out = set()
    d = Path(work) / ".snakemake" / "incomplete"
    for f in d.glob("*") if d.is_dir() else ():
        with contextlib.suppress(ValueError, UnicodeDecodeError):
            out.add(base64.urlsafe_b64decode(f.name.encode()).decode())
    return out


def _chunk_state(work, n_chunks_expected):
    """After a kill: chunk files done (complete, valid, not marked incomplete), bad ones."""
    from stickslip_core.atlas import verify_chunk
    from stickslip_core.errors import InputError
    work = Path(work)
    incomplete = _incomplete(work)
    done, bad = {}, []
    for nc in sorted((work / "results" / "chunks").glob("*.nc")):
        rel = str(nc.relative_to(work))
        try:
            verify_chunk(nc)
        except InputError as exc:
            bad.append(f"{rel}: {exc.problem}")
            continue
        yaml_rel = rel[:-3] + ".yaml"
        if rel not in incomplete and yaml_rel not in incomplete and (work / yaml_rel).exists():
            done[nc.name] = nc.stat().st_mtime_ns
    return done, bad, incomplete


def kill_workflow_trial(base, rng, how, reference, t_full, config, index=0, cold=False):
    """One trial: a fresh run killed ``how`` at a uniform moment of [0.3, t_full] s; then the
    rerun. The killed run and its jobs (orphaned ones included: SIGKILL-main) must be gone within
    ``END_WITHIN_S`` of the kill. With ``cold``, the first run has an empty numba cache (a fresh
    clone: the kill then falls into the kernels' compilation). Returns a dict with the counts,
    the times and the outcome."""
    from stickslip_core.atlas import check_atlas
    work = Path(base) / f"trial-{index:03d}"
    if work.exists():
        shutil.rmtree(work)
    environ = env()
    if cold:
        environ["NUMBA_CACHE_DIR"] = str(work) + ".numba-cache"
        shutil.rmtree(environ["NUMBA_CACHE_DIR"], ignore_errors=True)
    delay = rng.uniform(0.3, t_full)
    run = Run(snakemake_cmd(work, config, WORKFLOW_TARGET), environ=environ, log_path=work.with_suffix(".first.log"))
    result = {"how": how, "cold": cold, "kill_at_s": round(delay, 2)}
    time.sleep(delay)
    t_kill = time.monotonic()
    if run.proc.poll() is not None:
        result["killed"] = False            # the run finished first
    else:
        result["killed"] = True
        sig = getattr(signal, how.split("-")[0])
        with contextlib.suppress(ProcessLookupError):
            if how.endswith("group"):
                os.killpg(run.proc.pid, sig)
            else:
                os.kill(run.proc.pid, sig)
    rc = run.wait(120)
    if cold:
        shutil.rmtree(environ["NUMBA_CACHE_DIR"], ignore_errors=True)
    if rc is None:
        result["outcome"] = "HANG: the killed run did not end in 120 s"
        result["output"] = run.text[-1500:]
        run.kill_all()
        return result
    result["run_end_s"] = round(time.monotonic() - t_kill, 2)
    left = wait_gone(lambda: pids_under(work), END_WITHIN_S)   # orphaned jobs end (SIGKILL-main)
    result["end_s"] = round(time.monotonic() - t_kill, 2)
    result["orphans_left"] = len(left)
    for pid in left:
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGKILL)
    total = len(list((reference / "results" / "chunks").glob("*.nc")))
    done, bad, _ = _chunk_state(work, total)
    result["chunks_done_before"] = len(done)
    result["bad_files_left"] = bad                         # complete-looking but broken: must be none
    atlas = work / WORKFLOW_TARGET
    if atlas.exists():
        check_atlas(atlas)
        result["atlas_before"] = "identical" if same(atlas, reference / WORKFLOW_TARGET) else "DIFFERENT"
    locked = any((work / ".snakemake" / "locks").glob("*")) if (work / ".snakemake" / "locks").is_dir() else False
    result["lock_left"] = locked
    if locked:
        Run(snakemake_cmd(work, config, "--unlock")).wait(300)
    again = Run(snakemake_cmd(work, config, WORKFLOW_TARGET, "--rerun-incomplete"),
                log_path=work.with_suffix(".rerun.log"))
    rc2 = again.wait(900)
    if rc2 is None:
        again.kill_all()
    result["rerun_rc"] = rc2
    result["rerun_sweeps"] = finished_jobs(again.text, "sweep")
    result["expected_sweeps"] = total - len(done)
    kept = all((work / "results" / "chunks" / n).exists() and (work / "results" / "chunks" / n).stat().st_mtime_ns == t
               for n, t in done.items())
    result["finished_chunks_kept"] = kept
    equal = rc2 == 0 and atlas.exists() and same(atlas, reference / WORKFLOW_TARGET)
    result["atlas_identical"] = equal
    ok = (equal and kept and not bad and result["rerun_sweeps"] == result["expected_sweeps"]
          and result.get("atlas_before", "identical") == "identical" and not left
          and (not result["killed"] or result["end_s"] <= END_WITHIN_S))
    result["outcome"] = "resumed" if ok else "FAILED"
    if not ok:
        result["output"] = (run.text[-1500:] + "\n----\n" + again.text[-2500:])
    else:
        shutil.rmtree(work, ignore_errors=True)
    return result


def fault_workflow(base, trials, rng, load=1, budget_s=None):
    """``trials`` kills (KILLS in turn; in every other round the first run has a cold numba
    cache) with ``load`` busy processes beside them; no trial starts after ``budget_s`` seconds
    (the first round always runs)."""
    reference, atlas, t_full, config = reference_workflow(base)
    out = {"reference_s": t_full, "trials": [], "load": load}
    t_end = time.monotonic() + budget_s if budget_s else None
    with busy(load):
        for i in range(trials):
            if t_end is not None and i >= len(KILLS) and time.monotonic() > t_end:
                break
            how, cold = KILLS[i % len(KILLS)], (i // len(KILLS)) % 2 == 1
            r = kill_workflow_trial(base, rng, how, reference, t_full, config, index=i, cold=cold)
            out["trials"].append(r)
            log(f"workflow {i + 1}/{trials}: {how}{' (cold cache)' if cold else ''} at {r['kill_at_s']} s: "
                f"{r['outcome']} (ended in {r.get('end_s')} s; "
                f"chunks done {r.get('chunks_done_before')}, rerun sweeps {r.get('rerun_sweeps')}/"
                f"{r.get('expected_sweeps')})")
    return out


# --------------------------------------------------------------------------- fault: corrupt chunks

def _corrupt(path, kind, rng, other=None):
    """Damage the file at ``path`` in the way ``kind`` names; returns a description."""
    import h5py
    import numpy as np
    data = bytearray(path.read_bytes())
    if kind == "truncate":
        n = rng.randrange(0, len(data))
        path.write_bytes(bytes(data[:n]))
        return f"truncated to {n} of {len(data)} bytes"
    if kind in ("flip1", "flip16"):
        where = [rng.randrange(len(data)) for _ in range(1 if kind == "flip1" else 16)]
        for i in where:
            data[i] ^= 1 << rng.randrange(8)
        path.write_bytes(bytes(data))
        return f"{len(where)} bit(s) flipped at {where[:4]}"
    if kind == "zero-block":
        i = rng.randrange(0, max(1, len(data) - 4096))
        data[i:i + 4096] = bytes(min(4096, len(data) - i))
        path.write_bytes(bytes(data))
        return f"4 kB zeroed at {i}"
    if kind == "value":
        with h5py.File(path, "r+") as f:
            names = [n for n in f if isinstance(f[n], h5py.Dataset) and f[n].dtype.kind in "fi" and f[n].size
                     and n not in ("param", "state", "exponent", "mass", "crossing", "point")]
            name = rng.choice(names)
            flat = f[name][...]
            idx = tuple(rng.randrange(s) for s in flat.shape)
            flat[idx] = flat[idx] + 1 if flat.dtype.kind == "i" else (np.nan_to_num(flat[idx]) + 0.5)
            f[name][...] = flat
        return f"{name}{list(idx)} changed through HDF5 (the file stays valid)"
    if kind == "drop-checksum":
        with h5py.File(path, "r+") as f:
            del f.attrs["content_sha256"]
        return "checksum attribute deleted"
    if kind == "empty":
        path.write_bytes(b"")
        return "emptied"
    if kind == "swap":
        shutil.copyfile(other, path)
        return f"replaced by {other.name}"
    raise ValueError(kind)


CORRUPTIONS = ("truncate", "flip1", "flip16", "zero-block", "value", "drop-checksum", "empty", "swap")


def corrupt_chunk_trial(chunks, scene_path, ref_atlas, rng, kind, tmp):
    """Copy the chunks, damage one, merge: "refused" (InputError naming it), "harmless" (the
    merge gives the reference atlas), "SILENT" (a different atlas: must never happen) or
    "CRASH" (another exception)."""
    from stickslip_core.atlas import merge_chunks, verify_chunk
    from stickslip_core.errors import InputError
    from stickslip_core.scene import load_scene
    tmp = Path(tmp)
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    paths = []
    for c in chunks:
        shutil.copyfile(c, tmp / c.name)
        paths.append(tmp / c.name)
    victim = rng.choice(paths)
    other = rng.choice([p for p in paths if p != victim])
    what = _corrupt(victim, kind, rng, other)
    out = tmp / "atlas.nc"
    result = {"kind": kind, "what": what}
    try:
        verify_chunk(victim)
        result["verify"] = "passed"
    except InputError:
        result["verify"] = "refused"
    try:
        merge_chunks(paths, out, scene=load_scene(scene_path))
    except InputError as exc:
        named = victim.name in str(exc) or (kind == "swap" and other.name in str(exc))
        result["outcome"] = "refused" if named and "\n" not in str(exc) else "REFUSED WITHOUT NAMING IT"
        result["message"] = str(exc)[:300]
        result["atlas_left"] = out.exists()
        return result
    except Exception as exc:          # noqa: BLE001 -- counted, must be zero
        result["outcome"] = f"CRASH: {type(exc).__name__}: {exc}"[:300]
        return result
    result["outcome"] = "harmless" if same(out, ref_atlas) else "SILENT"
    return result


def fault_corrupt(base, trials, rng, workflow_trials=2):
    reference, ref_atlas, _, config = reference_workflow(base)
    chunks = sorted((reference / "results" / "chunks").glob("*.nc"))
    scene_path = reference / "results" / "fig28" / "scene.yaml"
    out = {"trials": [], "workflow": []}
    for i in range(trials):
        kind = CORRUPTIONS[i % len(CORRUPTIONS)]
        r = corrupt_chunk_trial(chunks, scene_path, ref_atlas, rng, kind, Path(base) / "corrupt")
        out["trials"].append(r)
    log(f"corrupt: {_counts([r['outcome'] for r in out['trials']])}")
    for i in range(workflow_trials):
        r = corrupt_workflow_trial(base, rng, reference, config, index=i)
        log(f"corrupt workflow {i + 1}/{workflow_trials}: {r['outcome']}")
        out["workflow"].append(r)
    return out


def corrupt_workflow_trial(base, rng, reference, config, index=0):
    """A finished run whose atlas is gone and two of whose chunks are damaged (one truncated,
    one altered through HDF5): the next run moves them aside, computes exactly those two
    again, and the atlas equals the reference."""
    work = Path(base) / f"corrupt-workflow-{index}"
    shutil.rmtree(work, ignore_errors=True)
    shutil.copytree(reference, work, symlinks=True)
    (work / WORKFLOW_TARGET).unlink()
    chunks = sorted((work / "results" / "chunks").glob("*.nc"))
    a, b = rng.sample(chunks, 2)
    _corrupt(a, "truncate", rng)
    _corrupt(b, "value", rng)
    run = Run(snakemake_cmd(work, config, WORKFLOW_TARGET), log_path=work.with_suffix(".log"))
    rc = run.wait(900)
    if rc is None:
        run.kill_all()
    moved = sorted(p.name for p in (work / "results" / "chunks").glob("*.corrupt"))
    equal = rc == 0 and same(work / WORKFLOW_TARGET, reference / WORKFLOW_TARGET)
    result = {"damaged": [a.name, b.name], "moved_aside": moved, "rerun_sweeps": finished_jobs(run.text, "sweep"),
              "atlas_identical": equal}
    ok = equal and moved == sorted(p.name + ".corrupt" for p in (a, b)) and result["rerun_sweeps"] == 2
    result["outcome"] = "recomputed" if ok else "FAILED"
    if ok:
        shutil.rmtree(work, ignore_errors=True)
    else:
        result["output"] = run.text[-3000:]
    return result


# --------------------------------------------------------------------------- fault: a full disk

@contextlib.contextmanager
def tmpfs(directory, size_bytes):
    """A tmpfs of ``size_bytes`` mounted at ``directory`` (root only), unmounted afterwards."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={max(4096, size_bytes)}", "tmpfs", str(directory)],
                   check=True, capture_output=True)
    try:
        yield directory
    finally:
        subprocess.run(["umount", "-l", str(directory)], capture_output=True)


def can_mount():
    if os.geteuid() != 0 or shutil.which("mount") is None:
        return False
    d = Path(tempfile.mkdtemp(prefix="mount-probe-"))
    try:
        with tmpfs(d, 1 << 16):
            return os.path.ismount(d)
    except (subprocess.CalledProcessError, OSError):
        return False
    finally:
        with contextlib.suppress(OSError):
            d.rmdir()


def _sha(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def full_disk_trial(base, command, free_bytes, reference, config_scene, chunk_key_yaml):
    """One write (``sweep`` of one chunk, or ``merge`` of the reference chunks) into a tmpfs
    with about ``free_bytes`` free and an earlier result on it. Returns the outcome."""
    from stickslip_core.atlas import check_atlas, verify_chunk
    base = Path(base)
    mnt = base / "tmpfs"
    earlier_src = sorted((reference / "results" / "chunks").glob("*.nc"))[0]
    with tmpfs(mnt, 4 << 20) as d:
        earlier = d / "earlier.nc"
        shutil.copyfile(earlier_src, earlier)
        before = _sha(earlier)
        st = os.statvfs(d)
        fill = max(0, st.f_bavail * st.f_frsize - free_bytes)
        with open(d / "filler", "wb") as fh:
            with contextlib.suppress(OSError):
                fh.write(b"\0" * fill)
        if command == "sweep":
            target = d / "new.nc"
            cmd = [STICKSLIP, "sweep", chunk_key_yaml, "--out", target, "--progress", "none"]
        else:
            target = d / "atlas.nc"
            cmd = [STICKSLIP, "merge", *sorted((reference / "results" / "chunks").glob("*.nc")), "--out", target,
                   "--scene", config_scene, "--quiet"]
        r = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, env=env(), timeout=300)
        lines = [ln for ln in r.stderr.strip().splitlines() if ln.strip() and not ln.startswith(("wrote ", "merged "))]
        res = {"command": command, "free_bytes": free_bytes, "rc": r.returncode}
        res["earlier_intact"] = _sha(earlier) == before
        res["tmp_left"] = sorted(p.name for p in d.glob(".*tmp-*"))
        if r.returncode == 0:
            try:
                verify_chunk(target) if command == "sweep" else check_atlas(target)
                res["outcome"] = "written"
            except Exception as exc:       # noqa: BLE001
                res["outcome"] = f"BROKEN FILE: {exc}"[:200]
        elif r.returncode in (1, 2) and len(lines) == 1 and "Traceback" not in r.stderr and not target.exists():
            res["outcome"] = "refused before writing" if r.returncode == 2 else "clean error while writing"
            res["message"] = lines[0][:300]
        else:
            res["outcome"] = f"UNCLEAN (rc {r.returncode})"
            res["stderr"] = r.stderr[-1500:]
        if not res["earlier_intact"] or res["tmp_left"]:
            res["outcome"] = "FAILED: " + res["outcome"]
    return res


def fault_disk(base, rng):
    if not can_mount():
        return {"skipped": "needs root to mount a tmpfs (tests/test_reliability.py covers a full disk by "
                           "making writes fail with ENOSPC instead)"}
    reference, _, _, _ = reference_workflow(base)
    scene = reference / "results" / "fig28" / "scene.yaml"
    one_chunk = sorted((reference / "results" / "chunks").glob("*.yaml"))[0]
    sizes = [p.stat().st_size for p in (reference / "results" / "chunks").glob("*.nc")]
    trials = []
    for command in ("sweep", "merge"):
        # up to twice what is needed: a chunk; the merge's margin, 1.25 x its chunks + 1 MB
        top = 2 * sizes[0] if command == "sweep" else int(1.25 * sum(sizes)) + (1 << 20) + 200_000
        for frac in (0.0, 0.02, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 0.9, 1.0):
            r = full_disk_trial(base, command, int(frac * top), reference, scene, one_chunk)
            log(f"disk {command} free {r['free_bytes']} B: {r['outcome']}")
            trials.append(r)
    return {"trials": trials}


# --------------------------------------------------------------------------- fault: HDF5 file locks

def fault_locking(base):
    """Another process holds an exclusive lock on a chunk (as HDF5 does while writing; on NFS and
    Lustre every lock fails the same way): with locking the merge fails with a one-line error
    that names the setting; with HDF5_USE_FILE_LOCKING=FALSE it gives the reference atlas."""
    import fcntl
    reference, ref_atlas, _, _ = reference_workflow(base)
    chunks = sorted((reference / "results" / "chunks").glob("*.nc"))
    scene = reference / "results" / "fig28" / "scene.yaml"
    out = {}
    fd = os.open(chunks[0], os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        for name, locking in (("locking on", True), ("HDF5_USE_FILE_LOCKING=FALSE", False)):
            target = Path(base) / f"locking-{int(locking)}.nc"
            r = subprocess.run([str(STICKSLIP), "merge", *map(str, chunks), "--out", str(target), "--scene", str(scene),
                                "--quiet"], capture_output=True, text=True, env=env(locking=locking), timeout=300)
            lines = [ln for ln in r.stderr.strip().splitlines() if ln.strip() and not ln.startswith("wrote ")]
            if r.returncode == 0:
                outcome = "identical atlas" if same(target, ref_atlas) else "DIFFERENT ATLAS"
            else:
                outcome = ("one-line error naming HDF5_USE_FILE_LOCKING" if len(lines) == 1
                           and "HDF5_USE_FILE_LOCKING=FALSE" in lines[0] else "UNCLEAR ERROR")
            out[name] = {"rc": r.returncode, "outcome": outcome, "message": (lines[0] if lines else "")[:300]}
            log(f"locking: {name}: {outcome}")
    finally:
        os.close(fd)
    return out


# --------------------------------------------------------------------------- fault: numerical failures

NUMERICAL_SCENE = {
    "name": "numerical_faults", "system": "stickslip",
    "params": {"beta": 21, "v0": 0.2, "alpha0": 0.0045, "alpha1": 0.01, "alpha2": 0.19, "beta1": 0.12, "xi2": 0.7,
               "gamma": 0.2},
    "x0": [-0.1, 0.0, 0.2, 0.0],
    # beta2 < 0: the softening spring of the printed equation, whose orbit overflows float64 when
    # escape_norm does not stop it; xi1 = 1e-300: a vector field at the edge of float64 (time scales
    # of 1e-150: the steps shrink to that until the step limit); eps = 1e4: stiff sticking, many more steps than max_steps allows.
    "sweep": [{"param": "beta2", "values": [-0.5, 0.2]}, {"param": "xi1", "values": [1e-300, 0.1]},
              {"param": "eps", "values": [300.0, 1e4]}],
    "needs": ["lambda_max", "regime", "poincare", "stick_fraction"],
    "settings": {"method": "dp5", "transient": 0, "time": 60, "n_history": 10, "max_steps": 50000,
                 "escape_norm": 1e300, "max_poincare": 64},
}


def numerical_sweep(work, wall=False):
    """The numerical-fault scene swept serially, with two more faults injected by a wrapper of
    the point kernel: a Python exception and a result that claims ok but carries NaN. With
    ``wall``: max_wall = 1 s instead of the step limit. Returns (scene, atlas, injected)."""
    import dataclasses
    from stickslip_core.atlas import merge_chunks
    from stickslip_core.point import compute_point
    from stickslip_core.scene import Scene
    from stickslip_core.sweep import SerialComm, run_chunk
    doc = copy.deepcopy(NUMERICAL_SCENE)
    if wall:
        doc["settings"].update(max_steps=10 ** 9, max_wall=1.0, time=1000)
        doc["sweep"] = [{"param": "beta2", "values": [0.2]}, {"param": "xi1", "values": [0.1]},
                        {"param": "eps", "values": [30.0, 1e4]}]
    scene = Scene(doc)
    raise_at = {"beta2": 0.2, "xi1": 1e-300, "eps": 1e4}
    nan_at = {"beta2": -0.5, "xi1": 0.1, "eps": 1e4}

    def kernel(system, params, x0, settings):
        if not wall and all(params[k] == v for k, v in raise_at.items()):
            raise MemoryError("injected: no memory for this point")
        res = compute_point(system, params, x0, settings)
        if not wall and all(params[k] == v for k, v in nan_at.items()):
            return dataclasses.replace(res, status="ok", message="", exponents=res.exponents * float("nan"))
        return res

    work = Path(work)
    chunk = work / f"{scene.name}{'-wall' if wall else ''}.nc"
    run_chunk(scene, 0, 2, chunk, comm=SerialComm(), progress="none", compute=kernel)
    run_chunk(scene, 1, 2, chunk.with_suffix(".1.nc"), comm=SerialComm(), progress="none", compute=kernel)
    atlas = chunk.with_suffix(".atlas.nc")
    merge_chunks([chunk, chunk.with_suffix(".1.nc")], atlas)
    return scene, atlas, {"raise": raise_at, "nan": nan_at}


def fault_numerical(base):
    import numpy as np
    from stickslip_core.atlas import open_atlas
    from stickslip_core.point import compute_point
    out = {}
    for wall in (False, True):
        scene, atlas, injected = numerical_sweep(base, wall)
        rows = []
        with open_atlas(atlas) as ds:
            for idx in np.ndindex(ds.status.shape):
                p = ds.isel(dict(zip(ds.status.dims, idx)))
                params = {d: float(p[d]) for d in ds.status.dims}
                row = {"params": params, "status": str(p.status.values), "regime": str(p.regime.values),
                       "message": str(p.message.values)[:160], "wall_s": round(float(p.wall_s), 3)}
                if row["status"] == "ok":   # the rest of the chunk: bitwise what the point gives alone
                    res = compute_point(scene.system, dict(scene.params, **params), scene.x0, scene.settings)
                    row["exact"] = (float(p.lambda_max) == float(res.exponents[0]) and
                                    p.x_final.values.tobytes() == res.x_final.tobytes())
                rows.append(row)
        out["max_wall" if wall else "faults"] = rows
        log(f"numerical ({'max_wall' if wall else 'faults'}): {_counts([r['status'] for r in rows])}")
    return out


# --------------------------------------------------------------------------- fault: bad input

def fault_input(examples):
    """The properties of tests/test_fuzz.py with ``examples`` examples each, counted."""
    from hypothesis import HealthCheck, given, settings
    import test_fuzz as tf          # tests/ is on sys.path wherever this package is importable
    counts = {}
    cfg = settings(max_examples=examples, deadline=None, database=None,
                   suppress_health_check=list(HealthCheck))

    def tally(name, outcome):
        counts.setdefault(name, {}).setdefault(outcome, 0)
        counts[name][outcome] += 1

    @cfg
    @given(tf.scene_documents())
    def scenes(doc):
        tally("scene documents (mutated)", tf.check_scene(doc))

    @cfg
    @given(tf.st.one_of(tf.st.text(max_size=300), tf.st.binary(max_size=300).map(lambda b: b.decode("latin-1"))))
    def texts(text):
        from stickslip_core.errors import InputError
        try:
            doc = tf.yaml_load(text)
        except InputError:
            tally("scene text (arbitrary)", "refused")
            return
        tally("scene text (arbitrary)", tf.check_scene(doc))

    class Patch:
        def __init__(self):
            self.saved = []

        def setattr(self, obj, name, value):
            self.saved.append((obj, name, getattr(obj, name)))
            setattr(obj, name, value)

        def undo(self):
            for obj, name, value in reversed(self.saved):
                setattr(obj, name, value)
            self.saved = []

    @cfg
    @given(tf.st.lists(tf.POINT_OPTIONS, max_size=6))
    def point_args(options):
        argv = ["point"] + [w for opt in options for w in opt]
        patch = Patch()
        try:
            code, err, _ = tf.run_cli(argv, patch.setattr)
        finally:
            patch.undo()
        tally("stickslip point arguments", tf.check_cli_outcome(argv, code, err))

    t0 = time.monotonic()
    scenes()
    texts()
    point_args()
    tmp = Path(tempfile.mkdtemp(prefix="fuzz-files-"))

    files = tf.make_files(tmp)

    @cfg
    @given(tf.st.sampled_from(tf.FILE_NAMES), tf.CHUNKS)
    def sweep_args(name, chunk):
        argv = ["sweep", str(files / name), "--chunk", chunk, "--out", str(files / "c.nc")]
        patch = Patch()
        try:
            code, err, _ = tf.run_cli(argv, patch.setattr)
        finally:
            patch.undo()
        tally("stickslip sweep arguments", tf.check_cli_outcome(argv, code, err))

    @cfg
    @given(tf.st.lists(tf.st.sampled_from(tf.FILE_NAMES), max_size=3), tf.st.sampled_from(["merge", "info", "render"]))
    def file_args(names, command):
        argv = [command, *[str(files / n) for n in names]]
        argv += ["--out", str(files / ("m.nc" if command == "merge" else "figs"))] if command != "info" else []
        if command == "merge" and (files / "m.nc").exists():
            (files / "m.nc").unlink()
        patch = Patch()
        try:
            code, err, _ = tf.run_cli(argv, patch.setattr)
        finally:
            patch.undo()
        tally(f"stickslip {command} files", tf.check_cli_outcome(argv, code, err))

    sweep_args()
    file_args()
    shutil.rmtree(tmp, ignore_errors=True)
    absurd = _absurd_sizes()
    return {"counts": counts, "absurd": absurd, "seconds": round(time.monotonic() - t0, 1)}


def _absurd_sizes():
    from stickslip_core.errors import InputError
    from stickslip_core.scene import Scene
    base = {"system": "stickslip", "needs": ["regime", "lambda_max", "poincare"],
            "settings": {"transient": 500, "time": 2000}}
    cases = {
        "a 1e5 x 1e5 grid": {"sweep": [{"param": "xi2", "linspace": [0.1, 2.1, 100000]},
                                       {"param": "gamma", "linspace": [0.1, 2.1, 100000]}]},
        "an axis of 1e12 values": {"sweep": [{"param": "xi2", "linspace": [0.1, 2.1, 10 ** 12]}]},
        "1e4 x 1e4 points of time 1e5 at h_max 1e-3": {
            "sweep": [{"param": "xi2", "linspace": [0.1, 2.1, 10 ** 4]}, {"param": "gamma", "linspace": [0.1, 2, 10 ** 4]}],
            "settings": {"time": 1e5, "h_max": 1e-3}},
        "max_poincare 1e12": {"sweep": [{"param": "xi2", "linspace": [0.1, 2.1, 10]}],
                              "settings": {"max_poincare": 10 ** 12}},
    }
    out = {}
    for name, change in cases.items():
        doc = dict(copy.deepcopy(base), **{k: v for k, v in change.items() if k != "settings"})
        doc["settings"] = dict(base["settings"], **change.get("settings", {}))
        t0 = time.monotonic()
        try:
            Scene(doc)
            out[name] = {"outcome": "ACCEPTED"}
        except InputError as exc:
            out[name] = {"outcome": "refused", "message": str(exc), "seconds": round(time.monotonic() - t0, 3)}
    return out


# --------------------------------------------------------------------------- report

def _counts(items):
    out = {}
    for x in items:
        out[x] = out.get(x, 0) + 1
    return out


def summarize(results):
    """Rows (fault, injected, trials, outcomes, lost) of the table in docs/reliability.md."""
    rows = []
    r = results.get("rank")
    if r:
        for launcher in sorted({t["launcher"] for t in r["trials"]}):
            ts = [t for t in r["trials"] if t["launcher"] == launcher]
            ends = [t["end_s"] for t in ts if "end_s" in t]
            rows.append(("kill -9 of one MPI rank mid-chunk", f"`{launcher}`", len(ts), _counts(t["outcome"] for t in ts),
                         f"ended in {min(ends):.2f}..{max(ends):.2f} s; " if ends else "",
                         sum(t.get("complete_looking_files", 0) for t in ts)))
        s = r.get("slurm") or {}
        if s.get("trials"):
            ts = s["trials"]
            ends = [t["end_s"] for t in ts if "end_s" in t]
            rows.append(("kill -9 of one MPI rank mid-chunk", "`srun --mpi=pmi2` (loopback SLURM)", len(ts),
                         _counts(t["outcome"] for t in ts), f"ended in {min(ends):.2f}..{max(ends):.2f} s; " if ends
                         else "", sum(t.get("complete_looking_files", 0) for t in ts)))
    sg = results.get("signals")
    if sg:
        for how in SIGNALS:
            for cold in (False, True):
                ts = [t for t in sg["trials"] if t["how"] == how and t["cold"] == cold]
                if ts:
                    ends = [t["end_s"] for t in ts if "end_s" in t]
                    way = ("Ctrl-C (SIGINT to mpiexec's process group)" if how == "SIGINT"
                           else "its workflow killed (SIGKILL of STICKSLIP_OWNER)")
                    rows.append(("`mpiexec -n 2 stickslip sweep` at a random moment", way + (
                        ", cold numba cache" if cold else ""), len(ts), _counts(t["outcome"] for t in ts),
                        f"ended in {min(ends):.2f}..{max(ends):.2f} s; " if ends else "",
                        sum(1 for t in ts if t.get("file") == "BROKEN")))
    w = results.get("workflow")
    if w:
        for how in KILLS:
            ts = [t for t in w["trials"] if t["how"] == how]
            if ts:
                ends = [t["end_s"] for t in ts if t.get("killed") and "end_s" in t]
                rows.append(("Snakemake run killed at a random moment", how, len(ts), _counts(t["outcome"] for t in ts),
                             (f"ended in {min(ends):.2f}..{max(ends):.2f} s; " if ends else "") +
                             f"chunks recomputed {sum(t.get('rerun_sweeps', 0) for t in ts)} = missing "
                             f"{sum(t.get('expected_sweeps', 0) for t in ts)}; ",
                             sum(0 if t.get("atlas_identical") else 1 for t in ts)))
    c = results.get("corrupt")
    if c:
        for kind in CORRUPTIONS:
            ts = [t for t in c["trials"] if t["kind"] == kind]
            if ts:
                rows.append(("damaged chunk file, then merge", kind, len(ts), _counts(t["outcome"] for t in ts), "",
                             sum(1 for t in ts if t["outcome"] not in ("refused", "harmless"))))
        if c.get("workflow"):
            ts = c["workflow"]
            rows.append(("damaged chunks (truncated + altered), then the workflow", "rerun", len(ts),
                         _counts(t["outcome"] for t in ts), "", sum(0 if t["atlas_identical"] else 1 for t in ts)))
    d = results.get("disk")
    if d and d.get("trials"):
        for command in ("sweep", "merge"):
            ts = [t for t in d["trials"] if t["command"] == command]
            rows.append(("full disk (tmpfs, free space 0..enough)", f"`stickslip {command}`", len(ts),
                         _counts(t["outcome"] for t in ts), "", sum(0 if t["earlier_intact"] else 1 for t in ts)))
    lk = results.get("locking")
    if lk:
        for name, t in lk.items():
            rows.append(("HDF5 file lock held by another process", name, 1, {t["outcome"]: 1}, "", 0))
    n = results.get("numerical")
    if n:
        for key, rows_ in n.items():
            rows.append(("numerical faults inside a sweep", key, len(rows_), _counts(x["status"] for x in rows_),
                         f"ok points exact: {sum(1 for x in rows_ if x.get('exact'))}/"
                         f"{sum(1 for x in rows_ if x['status'] == 'ok')}; ",
                         sum(1 for x in rows_ if x["status"] == "ok" and not x.get("exact"))))
    i = results.get("input")
    if i:
        for name, cnt in i["counts"].items():
            rows.append(("bad input (hypothesis)", name, sum(cnt.values()), cnt, "", 0))
        rows.append(("absurd sizes", "scenes", len(i["absurd"]), _counts(x["outcome"] for x in i["absurd"].values()),
                     "", 0))
    return rows


DOC_HEAD = """# Reliability: what was tried, and what was lost

Generated by `python benchmarks/faults.py --write-docs` ({date}, {machine}; {seconds:.0f} s).
Every fault below was injected on purpose, many times; the last column counts results lost or
silently wrong, which must be 0. The same functions, a few trials each, run in
`tests/test_reliability.py` (and `tests/test_fuzz.py` for bad input).

Outcomes: *ended*, the job ended with no chunk file and no process left (after a Ctrl-C or the
workflow's death: within 10 s of it, no process left, a chunk file there only if whole);
*finished before the kill* (or *signal*), the chunk was complete and equal to the reference
when the kill came; *resumed*, the killed run and its jobs were gone within 10 s, and the
rerun computed exactly the missing chunks and gave the reference atlas; *refused*, the merge
refused the damaged chunk naming it; *harmless*, the damage hit bytes nothing reads (the merged
atlas equals the reference bitwise); *recomputed*, the workflow moved the damaged chunks aside
and computed exactly them again; *accepted*, a valid input run exactly as given.

| fault | how | trials | outcomes | results lost or wrong |
| --- | --- | ---: | --- | ---: |
"""

DOC_BODY = """
Bad inputs tried: {n_inputs}. Faults injected: {n_faults}. Results lost: {n_lost}.

## How the pipeline makes this so

* **A file that exists is complete.** Chunk files are built in memory and written with plain
  file I/O under a temporary name (`.NAME.tmp-HOST-PID`), flushed to disk (`fsync`), renamed
  (`os.replace`, atomic) and the directory flushed; the atlas is written by HDF5 under a
  temporary name and renamed the same way. Temporary files of killed writers on the same host are
  removed by the next write of the same file.
* **A chunk carries a checksum of its content** (`content_sha256`: SHA-256 over every variable
  the merge reads and the attributes that place its points), written last. `merge` recomputes
  it on the values it reads and refuses a chunk that is truncated, altered or lacks it, naming
  the file. At its start the workflow verifies every chunk file present and moves a bad one aside
  as `KEY.nc.corrupt`, so the same run computes it again (`atlas.quarantine_corrupt_chunks`;
  cost: one read of each chunk file present).
* **A dead rank ends the job.** MPICH's hydra `mpiexec` kills the other ranks within 0.1 s
  when one dies (even with `-disable-auto-cleanup`). `srun` does not unless asked
  (`--kill-on-bad-exit`, or `KillOnBadExit` in `slurm.conf`): measured on a loopback SLURM 22.05
  before the watchdog existed, the surviving rank computed the whole chunk alone and then waited
  in the final barrier, still there 60 s later (until the job's time limit). So every rank runs
  a watchdog thread that checks once a second that the ranks on its node are alive (process id
  and start time from `/proc`) and calls `MPI_Abort` when one is gone (`sweep.PeerWatchdog`; the
  srun rows, where the machine could run them, are the watchdog at work). A rank alone on its
  node is covered by the launcher only: use `srun --kill-on-bad-exit=1` (the SLURM profile does).
  Records reach the file only after every rank has delivered them, so a job that dies leaves no
  chunk file.
* **One Ctrl-C ends the run, within seconds.** Snakemake prints "Terminating processes on user
  request, this might take some time." and waits for its running jobs, so each job must end by
  itself. In a process that an MPI launcher started, SIGINT takes its default action: the kernel
  ends the rank wherever it is (inside MPI, a numba kernel, an import) and hydra's `mpiexec`,
  seeing a rank killed by a signal, ends the others ("BAD TERMINATION ... Interrupt (signal 2)"
  in the job's log). Any other `stickslip` command gets its `KeyboardInterrupt` (one line
  "interrupted", exit code 130), and should it still run 5 s later, SIGALRM's default action
  ends it (`lifetime.Interrupts`). Python's own handling hung a run (issue 20; reproduced with an
  empty numba cache and a busy process beside it, 1 trial in 12): the interrupt is raised only
  when the main thread is back in the interpreter, never in a rank waiting inside MPI (MPICH
  busy-polls); raised inside a ctypes callback it is dropped ("Exception ignored on calling ctypes
  callback function: ExecutionEngine._raw_object_cache_notify", numba's compiler); and a rank
  that does take it leaves through `MPI_Finalize`, an orderly exit, for which hydra goes on
  waiting for the rank still computing, while `mpiexec` forwards only the first Ctrl-C.
* **A job whose workflow dies ends too.** When Snakemake's main process is killed alone (SIGKILL,
  the out-of-memory killer, a login session that is gone), its running jobs are orphaned. The
  workflow exports `STICKSLIP_OWNER=HOST:PID` (bash's `$HOSTNAME:$PPID`: the process that started
  the job's shell) to every job, and every `stickslip` process on that host checks once a second
  that it still runs and otherwise exits 129 (under `mpiexec` hydra then ends the other ranks;
  `lifetime.watch_owner`, the thread that also watches a sweep's ranks). So no chunk goes on
  computing unseen, racing the rerun; what the job had computed is lost and computed again.
  Under the SLURM executor the owner is Snakemake's job step on the compute node: a dead login
  node does not end the cluster's jobs, which finish and write their chunks for the rerun.
* **A killed workflow resumes.** Chunks are named by their content key, so a rerun with
  `--rerun-incomplete` computes exactly the chunks that were not finished (after a SIGKILL,
  `snakemake --unlock` first: Snakemake leaves its lock behind). To resume by hand:

      snakemake --unlock                     # with the same --configfile/--profile as the run
      snakemake --cores 2 --rerun-incomplete

  A chunk file is there whole or not at all; a killed writer's `.KEY.nc.tmp-HOST-PID` is removed
  by the next write of that chunk. The resumed atlas is bitwise the uninterrupted run's (the
  workflow rows above).
* **A full disk is one clear error.** Before any point is computed, `stickslip sweep` refuses a
  chunk whose records cannot fit this node's memory (the cgroup limit where lower) or whose
  uncompressible part cannot fit the free disk, and `merge` an atlas that may not fit (1.25 x its
  chunks + 1 MB: HDF5 must not meet a full disk, after which it cannot close the file and
  crashes at exit). A write that still meets one fails with one line naming the file and
  `No space left on device`; the files already there are untouched.
* **HDF5 file locks are not needed.** Every file is written under a temporary name and renamed,
  and no file is read while it is written, so locks protect nothing here; on file systems that
  refuse them (NFS, Lustre, GPFS without flock: "unable to lock file, errno = 38") set
  `export HDF5_USE_FILE_LOCKING=FALSE`. The workflow sets it for every job; every run of
  `benchmarks/faults.py` except the row "locking on" has it set. When a lock fails, the CLI's
  one-line error names the setting.
* **One bad point never spoils an atlas.** A point's failure is its status with the reason
  (`escaped`, `max_steps`, `step_underflow`, `nonfinite`, `max_wall`, `error`) and regime
  `failed`; it reports no exponents (NaN), its Poincare points and counters are what its
  integration reached; the other points are bitwise what they are alone. Besides the
  integrator's own checks: an arithmetic exception inside the numba kernel (a float division
  by zero) becomes status `nonfinite`; a result that claims `ok`
  but carries NaN becomes `nonfinite`; a Python exception becomes `error` with its text.
  `max_steps` is checked on every step; `max_wall` between calls of the kernel, which a set
  limit cuts into pieces of time/n_history/20 (at least 1/2000 of transient + time), so a point
  overshoots the limit by at most one piece (the max_wall row: 1 s allowed, {wall_used} used).
* **Bad input is refused before any work, in one line naming the field and what is allowed**
  (`InputError`, exit code 2; argparse's usage errors are one line too). Absurd sizes are
  refused with an estimate (`atlas.estimate`: bytes per point from the layout, a lower bound of
  the CPU time from steps no longer than h_max at 1 us a step): grids beyond 1e9 points, axes
  beyond 1e7 values, scenes whose lower bound passes 1e9 CPU-seconds, chunks that cannot fit
  memory or disk. Integer settings have upper limits (max_steps an int64, max_poincare 1e8,
  n_history 1e6). YAML that nests too deeply or expands through aliases past 1e6 nodes is
  refused.

## Absurd sizes, as refused

{absurd}

## Limits

* The owner's and the ranks' watchdogs are threads: while a point's numba kernel holds the GIL
  they wait for its segment to end (a piece of a second to a few seconds), and the owner check
  runs only on the owner's host (a rank on another node of an `mpiexec` job is ended by hydra
  when the ranks on the owner's host end). A process killed by SIGINT reports no "interrupted"
  line; `mpiexec` exits with its own code.
* The watchdog sees the ranks of its own node only; a rank alone on a node that dies under an
  `srun` without `--kill-on-bad-exit` leaves the others waiting until the time limit.
* After the chunk file is written, the ranks meet once more and finalize MPI: rank 0 killed in
  that moment (milliseconds) can leave the others waiting in `MPI_Finalize` under an `srun`
  without `--kill-on-bad-exit` (seen when killing it exactly as it prints "wrote ..."); the
  chunk file is complete then, and the SLURM profile's `--kill-on-bad-exit=1` ends the step.
* Failed points (any status but `ok`) report no exponents (NaN, `null` in JSON) even where
  the integration ran part of the way: a partial average is not lambda1, and a map must not
  show it as one. Their Poincare points, `t_end`, counters and message are kept for diagnosis.
  `max_steps` counts attempted steps, rejected ones included (as DifferentialEquations.jl's
  `maxiters` does): a point whose steps are rejected over and over stops there too.
* A point's wall-clock limit cannot interrupt the numba kernel inside one piece; results of
  a scene with max_wall set differ in the last bits from the same scene without (more step ends).
* The chunk checksum does not cover the volatile attributes (timing, host, history).
* A rank that crashes deterministically (a segfault in a kernel) fails its chunk on every rerun;
  the job's log says where.
"""


def write_docs(results, seconds):
    rows = summarize(results)
    date = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d")
    machine = f"{platform.node()}, {os.cpu_count()} cores, Python {platform.python_version()}"
    text = DOC_HEAD.format(date=date, machine=machine, seconds=seconds)
    n_faults = n_inputs = n_lost = 0
    for fault, how, trials, outcomes, note, lost in rows:
        outcome = note + ", ".join(f"{k}: {v}" for k, v in sorted(outcomes.items()))
        text += f"| {fault} | {how} | {trials} | {outcome} | {lost} |\n"
        n_lost += lost
        if fault.startswith(("bad input", "absurd")):
            n_inputs += trials
        else:
            n_faults += trials
    skipped = [f"* {name}: skipped ({r['skipped']})" for name, r in results.items()
               if isinstance(r, dict) and r.get("skipped")]
    s = (results.get("rank") or {}).get("slurm") or {}
    if s.get("skipped"):
        skipped.append(f"* rank under srun: skipped ({s['skipped']})")
    if skipped:
        text += "\n" + "\n".join(skipped) + "\n"
    absurd = "\n".join(f"* {name}: `{r.get('message', r['outcome'])}`"
                       for name, r in (results.get("input") or {}).get("absurd", {}).items()) or "(not run)"
    walls = [r["wall_s"] for r in (results.get("numerical") or {}).get("max_wall", []) if r["status"] == "max_wall"]
    wall_used = f"{max(walls):.2f} s" if walls else "not measured"
    text += DOC_BODY.format(n_inputs=n_inputs, n_faults=n_faults, n_lost=n_lost, absurd=absurd, wall_used=wall_used)
    DOCS.write_text(text)
    return DOCS


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--only", help="comma-separated subset of rank, signals, workflow, corrupt, disk, locking, "
                                  "numerical, input")
    p.add_argument("--trials", type=int, help="trials of the rank and workflow faults (default 20 each)")
    p.add_argument("--examples", type=int, default=500, help="hypothesis examples per bad-input property")
    p.add_argument("--seed", type=int, default=20260101)
    p.add_argument("--work", help="working directory (default: a new temporary one, removed at the end)")
    p.add_argument("--write-docs", action="store_true", help="regenerate docs/reliability.md")
    p.add_argument("--update", action="store_true",
                   help="keep the results of the faults not run now from benchmarks/out/faults.json")
    args = p.parse_args(argv)
    rng = random.Random(args.seed)
    only = set(args.only.split(",")) if args.only else {"rank", "signals", "workflow", "corrupt", "disk", "locking",
                                                        "numerical", "input"}
    trials = args.trials or 20
    work = Path(args.work) if args.work else Path(tempfile.mkdtemp(prefix="stickslip-faults-"))
    work.mkdir(parents=True, exist_ok=True)
    results, seconds = {}, {}
    if args.update and OUT_JSON.exists():
        old = json.loads(OUT_JSON.read_text())
        results = {k: v for k, v in old["results"].items() if k not in only}
        before = old.get("seconds", {})
        seconds = {k: v for k, v in before.items() if k not in only} if isinstance(before, dict) else {}
    # the corrupt, disk and locking faults reuse the workflow's reference run
    steps = [("input", lambda: fault_input(args.examples)), ("numerical", lambda: fault_numerical(work / "numerical")),
             ("rank", lambda: fault_rank(work / "rank", trials, rng)),
             ("signals", lambda: fault_signals(work / "signals", max(2, trials // 2), rng)),
             ("workflow", lambda: fault_workflow(work / "workflow", trials, rng)),
             ("corrupt", lambda: fault_corrupt(work / "workflow", max(8 * trials, 40), rng)),
             ("disk", lambda: fault_disk(work / "workflow", rng)), ("locking", lambda: fault_locking(work / "workflow"))]
    try:
        for name, step in steps:
            if name in only:
                t0 = time.monotonic()
                results[name] = step()
                seconds[name] = time.monotonic() - t0
    finally:
        OUT_JSON.parent.mkdir(parents=True, exist_ok=True)
        OUT_JSON.write_text(json.dumps({"seconds": seconds, "results": results}, indent=1, default=str))
        if not args.work:
            shutil.rmtree(work, ignore_errors=True)
    rows = summarize(results)
    for fault, how, n, outcomes, note, lost in rows:
        print(f"{fault:<52} {how:<40} {n:>5}  lost {lost}  {note}{outcomes}")
    if args.write_docs:
        print(f"wrote {write_docs(results, sum(seconds.values()))}")
    bad = sum(r[5] for r in rows)
    failed = [o for r in rows for o in r[3] if o.isupper() or o.startswith(("FAILED", "HANG", "SILENT", "CRASH",
                                                                              "UNCLEAN", "BROKEN", "REFUSED W"))]
    return 1 if bad or failed else 0


if __name__ == "__main__":
    sys.exit(main())
