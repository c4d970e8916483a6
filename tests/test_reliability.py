"""Reliability under faults: a rank killed in the middle of a chunk, a Ctrl-C, a workflow that
dies under its jobs, a killed workflow, damaged chunk files, a full disk, HDF5 file locks,
numerical failures inside a sweep.

The faults are injected by the functions of tests/harness/faults.py (which benchmarks/faults.py
repeats many times to write docs/reliability.md); here a few trials each. Independent truth: the
chunk or atlas that the same scene gives when nothing goes wrong, compared bitwise
(``atlas.differences``).
"""
import contextlib
import errno
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from harness import faults
from stickslip_core.atlas import (check_atlas, merge_chunks, open_atlas, quarantine_corrupt_chunks,
                                  remove_stale_tmp, verify_chunk)
from stickslip_core import lifetime
from stickslip_core.errors import InputError
from stickslip_core.lifetime import process_start
from stickslip_core.scene import Scene, load_scene
from stickslip_core.sweep import PeerWatchdog, SerialComm, run_chunk

pytestmark = pytest.mark.timeout(600)
EXTENSIVE = pytest.mark.skipif(not os.environ.get("STICKSLIP_EXTENSIVE"), reason="set STICKSLIP_EXTENSIVE=1")

# A cheap scene for the file faults: Lorenz at two values of r, short.
LORENZ = {"name": "lorenz_small", "system": "lorenz", "params": {"sigma": 16.0, "b": 4.0},
          "sweep": [{"param": "r", "values": [40.0, 45.0, 50.0, 55.0]}], "needs": ["lambda_max", "regime", "poincare"],
          "settings": {"method": "dp5", "transient": 1, "time": 10, "n_history": 10, "max_poincare": 32}}


@pytest.fixture(scope="module")
def chunks(tmp_path_factory):
    """The small scene in two chunks, their atlas (the reference) and the scene file."""
    d = tmp_path_factory.mktemp("chunks")
    scene = Scene(LORENZ)
    (d / "scene.yaml").write_text(scene.to_yaml())
    paths = [d / f"c{k}.nc" for k in range(2)]
    for k, p in enumerate(paths):
        run_chunk(scene, k, 2, p, comm=SerialComm(), progress="none")
    merge_chunks(paths, d / "atlas.nc")
    return d, paths, d / "atlas.nc"


def copies(paths, where):
    where.mkdir(parents=True, exist_ok=True)
    out = []
    for p in paths:
        (where / p.name).write_bytes(p.read_bytes())
        out.append(where / p.name)
    return out


# --------------------------------------------------------------------------- a rank dies

def test_a_killed_rank_ends_the_job_and_leaves_no_chunk(tmp_path):
    """kill -9 of rank 1 in the middle of a chunk under hydra's mpiexec: the job ends within
    seconds (hydra kills the other rank), no chunk file, no process left."""
    r = faults.kill_rank_trial(tmp_path, random.Random(1), None, victim=1)
    assert r["outcome"] in ("ended", "finished before the kill"), r
    if r["outcome"] == "ended":
        assert r["end_s"] < faults.END_WITHIN_S and r["processes_left"] == 0, r
        assert r["complete_looking_files"] == 0 and r["rc"] != 0
    assert not list(tmp_path.glob("chunk-*.nc")) and not list(tmp_path.glob(".chunk-*.tmp-*"))


def test_every_rank_watches_the_other_ranks_of_its_node(tmp_path):
    """Under mpiexec each rank's watchdog gets every other rank of the node, by pid and start
    time (what PeerWatchdog checks; srun, which does not end a job whose task died, relies on it)."""
    script = tmp_path / "peers.py"
    script.write_text("import json, os, sys\nfrom stickslip_core.sweep import world, process_start\n"
                      "c = world()\nrow = [c.rank, os.getpid(), process_start(os.getpid()), c.node_peers()]\n"
                      "open(os.path.join(sys.argv[1], f'peers{c.rank}.json'), 'w').write(json.dumps(row))\n")
    r = subprocess.run([str(faults.MPIEXEC), "-n", "3", sys.executable, str(script), str(tmp_path)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    import json
    rows = [json.loads(f.read_text()) for f in sorted(tmp_path.glob("peers*.json"))]
    assert sorted(row[0] for row in rows) == [0, 1, 2]
    me = {row[0]: (row[1], row[2]) for row in rows}
    for rank, pid, start, peers in rows:
        assert sorted(p[0] for p in peers) == sorted(set(me) - {rank})
        assert all((p[1], p[2]) == me[p[0]] for p in peers)


def test_watchdog_notices_a_peer_that_is_gone_and_only_then():
    peer = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        start = process_start(peer.pid)
        assert start is not None and process_start(peer.pid) == start
        lost = []
        dog = PeerWatchdog(None, [(1, peer.pid, start)], interval=0.1, on_lost=lambda *a: lost.append(a),
                           stream=open(os.devnull, "w"))
        dog.start()
        time.sleep(0.5)
        assert lost == [] and dog.check() is None
        peer.kill()
        peer.wait()
        t0 = time.monotonic()
        while not lost and time.monotonic() - t0 < 5:
            time.sleep(0.05)
        assert lost == [(1, peer.pid)] and process_start(peer.pid) is None
        dog.stop()
    finally:
        if peer.poll() is None:
            peer.kill()
            peer.wait()
    # a recycled pid (another start time) counts as gone
    assert PeerWatchdog(None, [(1, os.getpid(), "0")]).check() == (1, os.getpid())


@pytest.mark.extensive
@EXTENSIVE
def test_killed_ranks_many_trials_then_the_rerun_gives_the_reference_chunk(tmp_path):
    """Both ranks in turn under hydra, then under srun of a loopback SLURM cluster (where the
    machine can run one), whose survivors only their watchdog ends."""
    rng = random.Random(7)
    ref = faults.reference_chunk(tmp_path)
    for victim in (0, 1):
        r = faults.kill_rank_trial(tmp_path, rng, ref, victim=victim, rerun=True)
        assert r["outcome"] in ("ended", "finished before the kill"), r
        if r["outcome"] == "ended":
            assert r["rerun_equal"] and r["end_s"] < faults.END_WITHIN_S, r
    slurm = faults.rank_under_slurm(tmp_path, 2, rng, ref)
    if "skipped" in slurm:
        pytest.skip(slurm["skipped"])
    for r in slurm["trials"]:
        assert r["outcome"] in ("ended", "finished before the kill"), r
        if r["outcome"] == "ended":
            assert r["watchdog"] and r["end_s"] < faults.END_WITHIN_S, r


# --------------------------------------------------------------------------- Ctrl-C, a dead workflow

# A KeyboardInterrupt that Python drops: raised inside a ctypes callback (as numba's compiler runs
# llvmlite's object-cache callback from LLVM) it is printed as "Exception ignored" and lost; the
# loop drops one raised between callbacks too, so that the case does not depend on the moment.
DROPS_INTERRUPTS = """
import ctypes, time
def drop_interrupts(seconds):
    libc = ctypes.CDLL(None)
    cmp = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p)(lambda a, b: time.sleep(0.05) or 0)
    data = (ctypes.c_int * 2)()
    t_end = time.monotonic() + seconds
    while time.monotonic() < t_end:
        try:
            libc.qsort(data, 2, ctypes.sizeof(ctypes.c_int), cmp)
        except KeyboardInterrupt:
            pass
"""


def _ranks_script(tmp_path):
    """Rank 0 waits inside MPI_Barrier, rank 1 drops its KeyboardInterrupts for 60 s; with the
    argument "ours", SIGINT is first set as the command line sets it (lifetime.Interrupts)."""
    script = tmp_path / "ranks.py"
    script.write_text(DROPS_INTERRUPTS + """
import os, sys
if sys.argv[1] == "ours":
    from stickslip_core.lifetime import Interrupts
    Interrupts().__enter__()
from mpi4py import MPI
comm = MPI.COMM_WORLD
open(os.path.join(sys.argv[2], f"up{comm.rank}"), "w").close()
if comm.rank == 1:
    drop_interrupts(60)
comm.Barrier()
""")
    return script


def test_one_ctrl_c_ends_ranks_that_python_alone_leaves_running(tmp_path):
    """The hang of issue 20, reduced: one SIGINT to mpiexec's process group (a Ctrl-C; hydra
    forwards it to the ranks once and waits) while rank 0 waits in MPI_Barrier and rank 1 loses
    its KeyboardInterrupt. With Python's own handler the job is still there 5 s later; with the
    command line's (SIGINT's default action under a launcher) it ends within seconds, no process
    left."""
    script = _ranks_script(tmp_path)
    outcome = {}
    for mode in ("python", "ours"):
        d = tmp_path / mode
        d.mkdir()
        run = faults.Run([faults.MPIEXEC, "-n", "2", sys.executable, script, mode, d], cwd=d)
        try:
            assert faults.wait_gone(lambda: [r for r in (0, 1) if not (d / f"up{r}").exists()], 60) == [], run.text
            time.sleep(0.5)
            t0 = time.monotonic()
            os.killpg(run.proc.pid, signal.SIGINT)
            rc = run.wait(5 if mode == "python" else faults.END_WITHIN_S)
            left = faults.wait_gone(lambda: faults.pids_with(d), 2 if rc is not None else 0)
            outcome[mode] = (rc, round(time.monotonic() - t0, 2), left)
        finally:
            if run.proc.poll() is None:
                run.kill_all()
            for pid in faults.pids_with(d):         # the ranks run in sessions of their own
                os.kill(pid, signal.SIGKILL)
    assert outcome["python"][0] is None, outcome            # the failure this guards against is real here
    rc, end_s, left = outcome["ours"]
    assert rc is not None and end_s < faults.END_WITHIN_S and left == [], outcome


def test_a_dropped_ctrl_c_still_ends_a_command_outside_mpi_by_its_deadline(tmp_path):
    """Outside a launcher the first Ctrl-C raises KeyboardInterrupt (the command cleans up and
    exits 130); should the interrupt be lost, SIGALRM's default action ends the process
    ``grace`` seconds later. Python alone runs on."""
    script = tmp_path / "serial.py"
    script.write_text(DROPS_INTERRUPTS + """
import sys
if sys.argv[1] == "ours":
    from stickslip_core.lifetime import Interrupts
    Interrupts(grace=1.0).__enter__()
print("up", flush=True)
drop_interrupts(30)
print("ran on", flush=True)
""")
    result = {}
    for mode in ("python", "ours"):
        run = faults.Run([sys.executable, script, mode])
        try:
            assert run.wait_for("^up", 60), run.text
            time.sleep(0.3)
            t0 = time.monotonic()
            os.kill(run.proc.pid, signal.SIGINT)
            rc = run.wait(4)
            result[mode] = (rc, round(time.monotonic() - t0, 2))
        finally:
            if run.proc.poll() is None:
                run.kill_all()
    assert result["python"][0] is None, result
    rc, end_s = result["ours"]
    assert rc == -signal.SIGALRM and 1.0 <= end_s < 4, result


def test_interrupts_restore_the_handlers_outside_mpi_and_take_the_default_under_a_launcher():
    """In-process (as a test calls the CLI) the previous handlers come back on leaving; under a
    launcher SIGINT keeps its default action after leaving (MPI_Finalize at exit must not be
    waited for either)."""
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGALRM)
    try:
        with lifetime.Interrupts(env={}):
            assert signal.getsignal(signal.SIGINT) not in (before[0], signal.SIG_DFL)
        assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGALRM)) == before
        with lifetime.Interrupts(env={"PMI_RANK": "0"}):
            assert signal.getsignal(signal.SIGINT) == signal.SIG_DFL
        assert signal.getsignal(signal.SIGINT) == signal.SIG_DFL
    finally:
        signal.signal(signal.SIGINT, before[0])


def test_the_owner_is_read_on_its_own_host_only_and_a_gone_owner_is_noticed():
    import socket
    host = socket.gethostname()
    assert lifetime.owner({"STICKSLIP_OWNER": f"{host}:123"}) == 123
    for text in ("elsewhere:123", f"{host}:", f"{host}:12a", "123", ""):
        assert lifetime.owner({"STICKSLIP_OWNER": text}) is None, text
    assert lifetime.owner({}) is None
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()
    lost = []
    assert lifetime.watch_owner({"STICKSLIP_OWNER": f"{host}:{gone.pid}"}, on_lost=lambda *a: lost.append(a)) is None
    assert lost == [("owner", gone.pid)]
    alive = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        dog = lifetime.watch_owner({"STICKSLIP_OWNER": f"{host}:{alive.pid}"}, interval=0.05,
                                   on_lost=lambda *a: lost.append(a))
        time.sleep(0.3)
        assert len(lost) == 1
        alive.kill()
        alive.wait()
        assert faults.wait_gone(lambda: [] if len(lost) == 2 else [1], 5) == [] and lost[1] == ("owner", alive.pid)
        dog.stop()
    finally:
        if alive.poll() is None:
            alive.kill()
            alive.wait()


def _signal_trials(tmp_path, ways, seed, **kw):
    rng = random.Random(seed)
    trials = [faults.signal_sweep_trial(tmp_path, rng, how, **kw) for how in ways]
    bad = [t for t in trials if t["outcome"] not in ("ended", "finished before the signal")]
    assert not bad, "\n" + faults.table(trials) + "\n" + "\n----\n".join(t.get("output", "") for t in bad)
    return trials


def test_ctrl_c_ends_a_sweep_at_random_moments_within_seconds(tmp_path):
    """SIGINT to `mpiexec -n 2 stickslip sweep`'s process group at random moments of its start
    and its points: the job ends within END_WITHIN_S, no process left, no chunk file unless it
    is whole."""
    _signal_trials(tmp_path, ["SIGINT"] * 3, 20)


def test_a_sweep_whose_workflow_is_killed_ends_within_seconds(tmp_path):
    """SIGKILL of the process its STICKSLIP_OWNER names (Snakemake's main process, or a login
    session that died), at random moments: the orphaned job ends within END_WITHIN_S, no
    process left, no chunk file unless it is whole."""
    _signal_trials(tmp_path, ["owner"] * 2, 21)


@pytest.mark.extensive
@EXTENSIVE
@pytest.mark.timeout(1500)
def test_ctrl_c_and_a_killed_workflow_end_a_sweep_every_time_under_load(tmp_path):
    """Both ways many times with a busy process beside them, every other round from a cold numba
    cache (the moment then falls into the kernels' compilation, where the hang was seen); at most
    about 15 minutes of trials."""
    r = faults.fault_signals(tmp_path, 8, random.Random(22), load=1, budget_s=900)
    trials = r["trials"]
    bad = [t for t in trials if t["outcome"] not in ("ended", "finished before the signal")]
    assert not bad and sum(t["outcome"] == "ended" for t in trials) >= len(trials) // 2, \
        "\n" + faults.table(trials) + "\n" + "\n----\n".join(t.get("output", "") for t in bad)


# --------------------------------------------------------------------------- the workflow is killed

def _one_rank_workflow(tmp_path, n_chunks):
    """The fault config's Fig. 28 scene on ``n_chunks`` values of gamma, one rank a job, started:
    (config path, work directory, the run)."""
    cfg = dict(faults.WORKFLOW_CONFIG, mpi={"launcher": "mpiexec", "ranks": 1})
    cfg["scenes"] = {"fig28": dict(cfg["scenes"]["fig28"], grid={"gamma": n_chunks})}
    config = tmp_path / "config.yaml"
    config.write_text(yaml.safe_dump(cfg))
    work = tmp_path / "work"
    return config, work, faults.Run(faults.snakemake_cmd(work, config, faults.WORKFLOW_TARGET))


def test_workflow_killed_by_sigkill_resumes_with_only_the_missing_chunks(tmp_path):
    """SIGKILL to the whole process group as soon as the second chunk's job has finished (a
    power cut, or a scheduler killing the job); the rerun (--unlock, --rerun-incomplete) computes
    exactly the chunks that are not there and gives the atlas that the scene gives when nothing
    goes wrong."""
    config, work, run = _one_rank_workflow(tmp_path, 4)      # two jobs at a time
    try:
        assert run.wait_for(r"Finished jobid: \d+ \(Rule: sweep\)", 300, count=2), run.text[-3000:]
        os.killpg(run.proc.pid, signal.SIGKILL)
        run.wait(60)
    finally:
        if run.proc.poll() is None:
            run.kill_all()
    assert not faults.wait_gone(lambda: faults.pids_under(work), 60)
    done, bad, _ = faults._chunk_state(work, 4)
    assert bad == [] and len(done) >= 2 and not (work / faults.WORKFLOW_TARGET).exists()
    _resume_gives_the_reference(tmp_path, work, config, done, 4)


def _resume_gives_the_reference(tmp_path, work, config, done, n_chunks):
    """The rerun (--unlock, --rerun-incomplete) computes exactly the chunks not ``done``, keeps
    those, and gives the atlas that the scene gives when nothing goes wrong (computed here)."""
    faults.Run(faults.snakemake_cmd(work, config, "--unlock")).wait(300)
    again = faults.Run(faults.snakemake_cmd(work, config, faults.WORKFLOW_TARGET, "--rerun-incomplete"))
    assert again.wait(600) == 0, again.text[-3000:]
    assert faults.finished_jobs(again.text, "sweep") == n_chunks - len(done), again.text[-3000:]
    for name, mtime in done.items():
        assert (work / "results" / "chunks" / name).stat().st_mtime_ns == mtime
    scene = load_scene(work / "results" / "fig28" / "scene.yaml")
    ref = []
    for k in range(n_chunks):
        ref.append(tmp_path / f"ref{k}.nc")
        run_chunk(scene, k, n_chunks, ref[-1], comm=SerialComm(), progress="none")
    merge_chunks(ref, tmp_path / "ref.nc", scene=scene)
    assert faults.same(work / faults.WORKFLOW_TARGET, tmp_path / "ref.nc")


def test_a_workflow_killed_alone_leaves_no_job_running_and_resumes(tmp_path):
    """SIGKILL of Snakemake's main process alone (its login session gone) while a one-rank sweep
    job runs: the job, which the workflow names as its owner (STICKSLIP_OWNER, host:pid of
    Snakemake), ends within END_WITHIN_S, orphaned; the rerun resumes and gives the reference."""
    import socket
    config, work, run = _one_rank_workflow(tmp_path, 2)
    try:
        t_end, owner = time.monotonic() + 300, None
        while owner is None and run.proc.poll() is None and time.monotonic() < t_end:
            for pid in faults.pids_under(work):
                with contextlib.suppress(OSError):
                    environ = Path(f"/proc/{pid}/environ").read_bytes().split(b"\0")
                    if b"PMI_RANK=0" in environ:
                        owner = next((e.split(b"=", 1)[1].decode() for e in environ
                                      if e.startswith(b"STICKSLIP_OWNER=")), "")
            time.sleep(0.05)
        assert owner == f"{socket.gethostname()}:{run.proc.pid}", (owner, run.text[-3000:])
        time.sleep(random.Random(23).uniform(0.5, 3.0))
        t_kill = time.monotonic()
        os.kill(run.proc.pid, signal.SIGKILL)
        run.wait(60)
        left = faults.wait_gone(lambda: faults.pids_under(work), faults.END_WITHIN_S)
        end_s = time.monotonic() - t_kill
    finally:
        if run.proc.poll() is None:
            run.kill_all()
        for pid in faults.pids_under(work):
            os.kill(pid, signal.SIGKILL)
    assert left == [] and end_s < faults.END_WITHIN_S, (left, end_s)
    done, bad, _ = faults._chunk_state(work, 2)
    assert bad == [] and not (work / faults.WORKFLOW_TARGET).exists()
    _resume_gives_the_reference(tmp_path, work, config, done, 2)


@pytest.mark.extensive
@EXTENSIVE
@pytest.mark.timeout(2700)
def test_workflow_killed_at_random_moments_resumes(tmp_path):
    """Each way of KILLS twice, the second round from a cold numba cache (a fresh clone), with a
    busy process beside the runs: the killed run and its jobs are gone within END_WITHIN_S and
    the rerun gives the reference atlas; no trial starts after 20 minutes."""
    rng = random.Random(11)
    r = faults.fault_workflow(tmp_path, 2 * len(faults.KILLS), rng, load=1, budget_s=1200)
    trials = r["trials"]
    keys = ("how", "cold", "kill_at_s", "killed", "run_end_s", "end_s", "orphans_left", "chunks_done_before",
            "rerun_sweeps", "expected_sweeps", "outcome")
    bad = [t for t in trials if t["outcome"] != "resumed"]
    assert not bad, "\n" + faults.table(trials, keys) + "\n" + "\n----\n".join(t.get("output", "") for t in bad)
    reference, _, _, config = faults.reference_workflow(tmp_path)
    c = faults.corrupt_workflow_trial(tmp_path, rng, reference, config)
    assert c["outcome"] == "recomputed", c


# --------------------------------------------------------------------------- damaged chunk files

def test_damaged_chunks_are_refused_by_name_and_intact_ones_merge(chunks, tmp_path):
    import h5py
    d, paths, ref = chunks
    for p in paths:
        assert verify_chunk(p)["content_sha256"]
    def value(p):               # a valid HDF5 file with one wrong number
        with h5py.File(p, "r+") as f:
            f["lambda_max"][0] = 0.123

    def no_checksum(p):
        with h5py.File(p, "r+") as f:
            del f.attrs["content_sha256"]

    def zeroed(p):              # a stretch zeroed: found by HDF5's own checks or by the checksum
        data = bytearray(p.read_bytes())
        data[len(data) // 2:len(data) // 2 + 2048] = bytes(2048)
        p.write_bytes(bytes(data))

    cases = {"value": value, "checksum": no_checksum, "zeroed": zeroed,
             "truncate": lambda p: p.write_bytes(p.read_bytes()[: p.stat().st_size // 2]),
             "empty": lambda p: p.write_bytes(b"")}
    for name, damage in cases.items():
        work = copies(paths, tmp_path / name)
        damage(work[1])
        with pytest.raises(InputError) as err:
            merge_chunks(work, work[0].parent / "atlas.nc")
        assert work[1].name in str(err.value) and "\n" not in str(err.value), (name, str(err.value))
        assert not (work[0].parent / "atlas.nc").exists()
        with pytest.raises(InputError):
            verify_chunk(work[1])
        verify_chunk(work[0])
        seen = quarantine_corrupt_chunks(work, dry_run=True)      # a dry run reports, moves nothing
        assert [m[0] for m in seen] == [work[1]] and work[1].exists()
        moved = quarantine_corrupt_chunks(work)
        assert [m[0] for m in moved] == [work[1]] and (work[1].parent / (work[1].name + ".corrupt")).exists()
        assert work[0].exists() and not work[1].exists()
    merge_chunks(copies(paths, tmp_path / "intact"), tmp_path / "intact" / "atlas.nc")
    assert faults.same(tmp_path / "intact" / "atlas.nc", ref)


def test_merge_refuses_a_random_byte_flip_or_is_unharmed(chunks, tmp_path):
    """Random damage of many kinds (harness/faults.py: corrupt_chunk_trial): never a silent
    wrong atlas, never another exception."""
    d, paths, ref = chunks
    rng = random.Random(3)
    outcomes = [faults.corrupt_chunk_trial(paths, d / "scene.yaml", ref, rng, kind, tmp_path / "t")["outcome"]
                for kind in faults.CORRUPTIONS]
    assert set(outcomes) <= {"refused", "harmless"}, outcomes
    assert outcomes.count("refused") >= len(faults.CORRUPTIONS) - 3     # flips may hit unused bytes


def test_a_killed_writer_leaves_only_a_temporary_file_that_the_next_write_removes(chunks, tmp_path):
    import socket
    d, paths, _ = chunks
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    target = tmp_path / "c.nc"
    stale = tmp_path / f".c.nc.tmp-{socket.gethostname()}-{dead.pid}"
    live = tmp_path / f".c.nc.tmp-{socket.gethostname()}-{os.getppid()}"
    other_host = tmp_path / ".c.nc.tmp-elsewhere-1"
    for p in (stale, live, other_host):
        p.write_bytes(b"partial")
    scene = Scene(LORENZ)
    run_chunk(scene, 0, 2, target, comm=SerialComm(), progress="none")
    assert not stale.exists() and live.exists() and other_host.exists()
    assert verify_chunk(target) and remove_stale_tmp(target) == []


# --------------------------------------------------------------------------- a full disk

def _enospc(*args, **kwargs):
    raise OSError(errno.ENOSPC, "No space left on device")


def test_a_full_disk_is_one_clear_error_and_earlier_results_stay(chunks, tmp_path, monkeypatch, capsys):
    """Writes that fail with ENOSPC (the chunk's file write, the atlas's HDF5 writes): exit code
    1, one line naming the cause, no temporary file, the files written before untouched."""
    from stickslip_core.atlas import merge as merge_mod, storage as storage_mod
    from stickslip_core.cli import main
    d, paths, ref = chunks
    scene_path = d / "scene.yaml"
    earlier = tmp_path / "chunk.nc"
    earlier.write_bytes(paths[0].read_bytes())
    before = earlier.read_bytes()
    real_open = open

    def full_open(file, mode="r", *a, **k):
        if "w" in mode and ".tmp-" in str(file):
            _enospc()
        return real_open(file, mode, *a, **k)
    monkeypatch.setattr("builtins.open", full_open)
    code = main(["sweep", str(scene_path), "--chunk", "0/2", "--out", str(earlier), "--progress", "none"])
    monkeypatch.undo()
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1 and len(err) == 1 and "No space left on device" in err[0] and str(earlier) in err[0], err
    assert earlier.read_bytes() == before and not list(tmp_path.glob(".*tmp-*"))

    atlas = tmp_path / "atlas.nc"
    atlas.write_bytes(ref.read_bytes())
    before = atlas.read_bytes()
    real_create = storage_mod.create_variable
    calls = []

    def failing_create(f, name, *a, **k):
        calls.append(name)
        if len(calls) > 5:
            _enospc()
        return real_create(f, name, *a, **k)
    for mod in (merge_mod, storage_mod):        # the merge's variables and their coordinates
        monkeypatch.setattr(mod, "create_variable", failing_create)
    code = main(["merge", *map(str, paths), "--out", str(atlas), "--quiet"])
    monkeypatch.undo()
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1 and len(err) == 1 and "No space left on device" in err[0], err
    assert atlas.read_bytes() == before and not list(tmp_path.glob(".*tmp-*"))


def test_a_real_full_file_system(chunks, tmp_path):
    """On a tmpfs that is too small (root only; elsewhere the test above makes the writes fail):
    the sweep fails cleanly while writing or is refused before computing, the merge is refused
    before writing; the earlier file on it is intact."""
    if not faults.can_mount():
        return                                  # covered by the monkeypatched test above
    d, paths, _ = chunks
    with faults.tmpfs(tmp_path / "mnt", 256 * 1024) as mnt:
        earlier = mnt / "earlier.nc"
        earlier.write_bytes(paths[0].read_bytes())
        before = earlier.read_bytes()
        st = os.statvfs(mnt)
        (mnt / "filler").write_bytes(b"\0" * max(0, st.f_bavail * st.f_frsize - 12 * 1024))
        for cmd in (["sweep", d / "scene.yaml", "--out", mnt / "new.nc", "--progress", "none"],
                    ["merge", *paths, "--out", mnt / "atlas.nc", "--quiet"]):
            r = subprocess.run([str(faults.STICKSLIP), *map(str, cmd)], capture_output=True, text=True,
                               env=faults.env(), timeout=300)
            lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
            assert r.returncode in (1, 2) and len(lines) == 1 and "Traceback" not in r.stderr, (cmd, r.stderr)
            assert "No space left on device" in lines[0] or "free" in lines[0], lines
        assert earlier.read_bytes() == before and verify_chunk(earlier)
        assert not list(mnt.glob(".*tmp-*")) and not (mnt / "new.nc").exists() and not (mnt / "atlas.nc").exists()


# --------------------------------------------------------------------------- HDF5 file locks

def test_hdf5_file_locking_can_be_switched_off(chunks, tmp_path):
    """A chunk locked by another process (as HDF5 locks a file it writes; on NFS/Lustre every
    lock fails alike): with locking the merge fails in one line that names the setting; with
    HDF5_USE_FILE_LOCKING=FALSE it gives the reference atlas."""
    import fcntl
    d, paths, ref = chunks
    fd = os.open(paths[0], os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        results = {}
        for locking in (True, False):
            out = tmp_path / f"atlas-{locking}.nc"
            r = subprocess.run([str(faults.STICKSLIP), "merge", *map(str, paths), "--out", str(out), "--quiet"],
                               capture_output=True, text=True, env=faults.env(locking=locking), timeout=300)
            results[locking] = (r, out)
    finally:
        os.close(fd)
    r, out = results[True]
    assert r.returncode == 1 and "HDF5_USE_FILE_LOCKING=FALSE" in r.stderr and not out.exists(), r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and str(paths[0]) in r.stderr
    r, out = results[False]
    assert r.returncode == 0, r.stderr
    assert faults.same(out, ref)


# --------------------------------------------------------------------------- numerical faults

def test_numerical_faults_are_contained_and_flagged_with_their_reason(tmp_path):
    """One chunk pair with: a float64 overflow (softening spring, no escape bound), a vector
    field at the edge of float64 (xi1 = 1e-300), the step limit, a Python exception and a
    result that claims ok but carries NaN. Each flagged with its reason and regime failed; the
    point that works is bitwise what it is alone."""
    from stickslip_core.point import compute_point
    scene, atlas, injected = faults.numerical_sweep(tmp_path)
    check_atlas(atlas)
    with open_atlas(atlas) as ds:
        status = {tuple(float(ds[d].values[i]) for d, i in zip(ds.status.dims, idx)): str(ds.status.values[idx])
                  for idx in np.ndindex(ds.status.shape)}
        message = {tuple(float(ds[d].values[i]) for d, i in zip(ds.status.dims, idx)): str(ds.message.values[idx])
                   for idx in np.ndindex(ds.status.shape)}
        assert ds.status.dims == ("beta2", "xi1", "eps")
        assert np.all((ds.status.values == "ok") == (ds.regime.values != "failed"))
        ok = ds.sel(beta2=0.2, xi1=0.1, eps=300.0)
        res = compute_point(scene.system, dict(scene.params, beta2=0.2, xi1=0.1, eps=300.0), scene.x0, scene.settings)
        assert float(ok.lambda_max) == res.exponents[0] and ok.x_final.values.tobytes() == res.x_final.tobytes()
        assert ok.poincare.values[:res.poincare.shape[0]].tobytes() == res.poincare[:, 1:].tobytes()
    key = lambda d: (d["beta2"], d["xi1"], d["eps"])  # noqa: E731
    assert status[(0.2, 0.1, 300.0)] == "ok"
    assert status[(-0.5, 0.1, 300.0)] in ("step_underflow", "nonfinite", "escaped")        # overflow
    # xi1 = 1e-300: time scales of 1e-150; the steps shrink to that and the step limit ends it
    assert status[(0.2, 1e-300, 300.0)] in ("nonfinite", "max_steps", "step_underflow")
    assert status[(0.2, 0.1, 1e4)] == "max_steps" and "max_steps=50000" in message[(0.2, 0.1, 1e4)]
    assert status[key(injected["raise"])] == "error" and "MemoryError: injected" in message[key(injected["raise"])]
    assert status[key(injected["nan"])] == "nonfinite" and "non-finite result" in message[key(injected["nan"])]
    assert all(message[k] for k, s in status.items() if s != "ok")
    with open_atlas(atlas) as ds:     # failed points report no exponents (docs/reliability.md)
        failed = ds.status.values != "ok"
        assert failed.any() and np.all(np.isnan(ds.lambda_max.values[failed]))
        assert np.all(np.isfinite(ds.lambda_max.values[~failed]))


def test_max_wall_stops_a_point_inside_a_sweep_within_its_limit(tmp_path):
    """A stiff point (eps = 1e4, about 10 s of steps) under max_wall = 1 s stops at about 1 s
    (the limit is checked between pieces of an averaging segment); the cheap point beside it
    completes (or, on a machine this loaded, stops at its limit too)."""
    scene, atlas, _ = faults.numerical_sweep(tmp_path, wall=True)
    with open_atlas(atlas) as ds:
        stiff = ds.sel(eps=1e4).squeeze()
        assert str(stiff.status.values) == "max_wall" and "wall-clock limit 1 s" in str(stiff.message.values)
        assert 1.0 <= float(stiff.wall_s) < 3.0, float(stiff.wall_s)
        assert str(stiff.regime.values) == "failed"
        cheap = ds.sel(eps=30.0).squeeze()
        assert str(cheap.status.values) in ("ok", "max_wall")


def test_a_start_beyond_float64_or_the_escape_bound_is_flagged_before_stepping():
    """x0 beyond escape_norm: escaped with no step taken; f(x0) overflowing float64 (y1^3 at
    y1 = 1e110): status nonfinite from the kernel's own checks (not an exception), no exponents."""
    from stickslip_core.point import compute_point
    from stickslip_core.settings import Settings
    r = compute_point("stickslip", {}, [2e4, 0.0, 0.0, 0.0], Settings(time=10, transient=0, exponents=1))
    assert r.status == "escaped" and r.stats["n_steps"] == 0 and "escape_norm" in r.message
    r = compute_point("stickslip", {}, [1e110, 0.0, 0.0, 0.0],
                      Settings(time=10, transient=0, exponents=1, escape_norm=1e300))
    assert r.status == "nonfinite" and "Error" not in r.message and np.isnan(r.exponents).all()
    assert r.regime == "failed"
    r = compute_point("stickslip_exact", {}, [2e4, 0.0, 0.0, 0.0], Settings(time=10, transient=0, exponents=1))
    assert r.status == "escaped" and r.stats["n_steps"] == 0
