"""The explorer's background work: a cell recomputed, a box scene swept and merged, each in its own
worker process so that it can be cancelled (terminated) without harm to the server, at most
``workers`` at a time, the rest queued. One job per cell: a second click on a cell being computed
gets the job already running, and a click on another cell does not wait for it.

A worker writes its result as ``result.json`` in its own directory (under a temporary name,
renamed when complete) with its figures beside it; the server reads the file when the process
has ended. Nothing a client sends becomes a path or a command: jobs are named by the server
(random hex ids) and their arguments are an atlas the server opened and a grid index.
"""
import json
import multiprocessing
import os
import secrets
import threading
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

from ..atlas import merge_chunks
from ..point import compute_point
from ..render import point_figures
from ..scene import load_scene
from ..sweep import run_chunk
from .views import AtlasView

STATES = ("queued", "running", "done", "failed", "cancelled")
FIGURE_NAMES = ("time_history", "phase_portraits", "poincare_map", "exponents")


def _write_json(path, obj):
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(obj))
    os.replace(tmp, path)


def recompute_cell(atlas_path, index, branch, outdir):
    """Worker: recompute one cell from the atlas's scene and the cell's ``x_start``, compare the
    record with the stored one (``AtlasView.compare_record``) and draw the point's figures
    (``render.point_figures``, PNG) into ``outdir``; the summary goes to ``outdir/result.json``."""
    outdir = Path(outdir)
    try:
        view = AtlasView(atlas_path, "worker")
        params, x_start = view.recompute_inputs(index, branch)
        t = time.perf_counter()
        res = compute_point(view.scene.system, params, x_start, view.scene.settings)
        record = view.catalogue.record(res, x_start, time.perf_counter() - t)
        diffs = view.compare_record(index, branch, record)
        figures = [Path(p).stem for p in point_figures(res, outdir, formats=("png",), dpi=110)]
        point = json.loads(res.to_json())
        view.close()
        _write_json(outdir / "result.json", {
            "ok": True, "same": not diffs, "differences": diffs, "figures": figures,
            "point": {k: point.get(k) for k in ("regime", "period", "status", "message", "exponents",
                                                "exponents_stderr", "kaplan_yorke", "divergence_mean",
                                                "stick_fraction", "n_steps", "wall_s", "method")}})
    except Exception as exc:        # noqa: BLE001 -- reported to the page, the server goes on
        _write_json(outdir / "result.json", {"ok": False, "error": f"{type(exc).__name__}: {exc}",
                                             "traceback": traceback.format_exc()[-2000:]})


def sweep_box(scene_path, atlas_out, outdir):
    """Worker: the box scene swept on one process (``sweep.run_chunk``) and merged into
    ``atlas_out``; the log in ``outdir/log.txt``, the summary in ``outdir/result.json``."""
    outdir = Path(outdir)
    try:
        scene = load_scene(scene_path)
        chunk = Path(atlas_out).with_suffix(".chunk.nc")
        with open(outdir / "log.txt", "w") as log:
            stats = run_chunk(scene, 0, 1, chunk, progress="log", log_every=5.0, stream=log)
        merge_chunks([chunk], atlas_out)
        chunk.unlink()
        _write_json(outdir / "result.json", {"ok": True, "atlas": str(atlas_out), "n_points": stats["n_points"],
                                             "n_failed": stats["n_failed"]})
    except Exception as exc:        # noqa: BLE001
        _write_json(outdir / "result.json", {"ok": False, "error": f"{type(exc).__name__}: {exc}"})


@dataclass
class Job:
    id: str
    kind: str                     # "cell" or "box"
    key: tuple                    # what the job computes: one job per key at a time
    target: object = field(repr=False)
    args: tuple = field(repr=False)
    outdir: Path = None
    state: str = "queued"
    process: object = field(default=None, repr=False)
    submitted: float = field(default_factory=time.time)
    started: float = None
    ended: float = None
    result: dict = None

    def to_dict(self):
        out = {"id": self.id, "kind": self.kind, "state": self.state,
               "elapsed_s": ((self.ended or time.time()) - self.started) if self.started else 0.0}
        if self.result is not None:
            out["result"] = self.result
        return out


class Jobs:
    """Worker processes (``spawn``: a fresh interpreter, no threads or HDF5 handles inherited),
    at most ``workers`` running, under ``root`` (one directory per job)."""

    def __init__(self, root, workers=1):
        self.root = Path(root)
        self.root.mkdir(parents=True, exist_ok=True)
        self.workers = max(1, int(workers))
        self._jobs = {}
        self._lock = threading.RLock()
        self._ctx = multiprocessing.get_context("spawn")
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="explore-jobs", daemon=True)
        self._thread.start()

    def submit(self, kind, key, target, args):
        """The job for ``key``: the one queued or running, else a new one."""
        with self._lock:
            for job in self._jobs.values():
                if job.key == key and job.state in ("queued", "running"):
                    return job
            job_id = secrets.token_hex(8)
            outdir = self.root / job_id
            outdir.mkdir()
            job = Job(job_id, kind, key, target, tuple(args) + (str(outdir),), outdir)
            self._jobs[job_id] = job
            self._schedule()
            return job

    def get(self, job_id):
        with self._lock:
            self._poll()
            return self._jobs.get(job_id) if isinstance(job_id, str) else None

    def cancel(self, job_id):
        with self._lock:
            job = self._jobs.get(job_id) if isinstance(job_id, str) else None
            if job is None:
                return None
            if job.state == "queued":
                job.state, job.ended = "cancelled", time.time()
            elif job.state == "running":
                self._end(job)
                job.state, job.ended = "cancelled", time.time()
            self._schedule()
            return job

    def _end(self, job):
        job.process.terminate()
        job.process.join(2.0)
        if job.process.is_alive():
            job.process.kill()
            job.process.join(2.0)

    def _poll(self):
        for job in self._jobs.values():
            if job.state == "running" and not job.process.is_alive():
                job.process.join()
                job.ended = time.time()
                path = job.outdir / "result.json"
                try:
                    job.result = json.loads(path.read_text())
                except (OSError, ValueError):
                    job.result = {"ok": False, "error": f"the worker ended (exit code {job.process.exitcode}) "
                                                        "without a result"}
                job.state = "done" if job.result.get("ok") else "failed"
        self._schedule()

    def _schedule(self):
        running = sum(j.state == "running" for j in self._jobs.values())
        for job in sorted(self._jobs.values(), key=lambda j: j.submitted):
            if running >= self.workers:
                break
            if job.state == "queued":
                job.process = self._ctx.Process(target=job.target, args=job.args, daemon=True)
                job.process.start()
                job.state, job.started = "running", time.time()
                running += 1

    def _loop(self):
        while not self._stop.wait(0.2):
            with self._lock:
                self._poll()

    def close(self):
        """End every running worker (the server is stopping)."""
        self._stop.set()
        with self._lock:
            for job in self._jobs.values():
                if job.state == "running":
                    self._end(job)
                    job.state = "cancelled"
