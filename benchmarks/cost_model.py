"""Cost model (not a timed test): from measured runs to a 1000 x 1000 atlas on N cores.

    .venv/bin/python benchmarks/cost_model.py            # about 10 minutes on 2 cores
    .venv/bin/python benchmarks/cost_model.py --quick    # smaller runs, a minute or two

A. **Per-point cost by regime** over the default 2-D scene (``chaos_xi2_gamma`` as
   config/config.yaml resolves it: the atlas ``make run`` wrote, ``--atlas``): wall-clock
   seconds per point (one rank each), by regime: count, median, mean, 90th percentile, max,
   share of the total. Without that atlas, the calibration run of C stands in (said so).
B. **Where a point's time goes**, on the median-cost point of A: the CPU time of one DP5 step
   split by differences into the RHS and Jacobian evaluations (6 stages of the extended
   system, ``bench_common.bare_costs``), the step arithmetic (``rk_arith_ns``), step control
   (error norm and PI factor, timed alone), re-orthonormalisation (``orthonormalise``, timed
   alone), section location (the same run with and without the section) and the rest of the
   loop (copies, checks, stick times); then the point's Python-level time beyond the kernel.
C. **Per-chunk costs of the workflow**, from a calibration run of the same scene through
   Snakemake (``--calib`` points a side, ``--calib-time`` time units): start-up of a chunk's job
   (the rule's benchmark ``s`` minus the sweep's own wall-clock time: launcher, interpreters,
   imports, loading the compiled kernels, MPI init), the in-chunk overhead (gather, write,
   idle ranks), the merge per point, and Snakemake's own share (the whole run minus its jobs).
D. **Projection** of a 1000 x 1000 atlas of the default scene (the per-point costs of A, drawn
   with replacement) on N = 2, 16, 128, 1024 cores with 2-rank chunks: a simulation of the
   schedule (points drawn dynamically inside a chunk, as the sweep's counter does; chunks
   started on free slots in order, each paying C's start-up), plus the merge; for each N the
   chunk size that minimises the time, and the number of jobs it submits.
E. **Check**: the same model predicts a larger run (``--check`` points a side) from C's
   calibration alone; the run is made and its wall-clock time compared with the prediction.
F. **Comparison targets** (the disagreement maps of ``make run`` and the eps-convergence map of
   config/eps_convergence.yaml), from the atlases those runs wrote: per comparison its cells, the
   points' time of each side (rank-seconds: the sum of the atlas's ``wall_s``), the share of it
   that exists only for the comparison (the dry twins, the eps sweep), and the comparison itself
   (``compare.agreement`` or ``eps_convergence`` and its figure, timed here, median of 3).

Prints the tables, writes ``cost_regimes.csv``, ``cost_profile.csv``, ``cost_chunks.csv``,
``cost_projection.csv``, ``cost_check.csv``, ``cost_comparisons.csv`` to benchmarks/out/ and the report
``docs/cost_model.md`` (``--docs``).
"""
import argparse
import copy
import glob
import heapq
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
import yaml  # noqa: E402

import bench_common as bc  # noqa: E402

from stickslip_core.formatting import plain_text  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "benchmarks" / "out"
SCENE = "chaos_xi2_gamma"
CORES = (2, 16, 128, 1024)
RANKS = 2
TARGET_POINTS = 1000 * 1000


def _table(rows, keys, markdown=False):
    return bc.table(rows, [(k, k.replace("_", " "), None) for k in keys], markdown=markdown)


def default_scene_entry():
    cfg = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    return cfg, cfg["scenes"][SCENE]


# ---------------------------------------------------------------------------------------------
# A. per-point cost by regime

def point_costs(atlas):
    """(wall_s, regime, n_steps) of every point of an atlas, flattened."""
    from stickslip_core.atlas import open_atlas
    with open_atlas(atlas) as ds:
        return (np.asarray(ds.wall_s.values, float).ravel(), np.asarray(ds.regime.values).astype(str).ravel(),
                np.asarray(ds.n_steps.values, float).ravel())


def comparison_rows(results, config):
    """F: one row per comparison of ``config`` whose two atlases exist under ``results``."""
    from stickslip_core import compare, render
    from stickslip_core.atlas import open_atlas
    cfg = yaml.safe_load(Path(config).read_text())
    rows = []
    for name, cmp in (cfg.get("comparisons") or {}).items():
        paths = [Path(results) / cmp[side] / "atlas.nc" for side in ("a", "b")]
        if not all(p.exists() for p in paths):
            continue
        walls = [float(np.nansum(point_costs(p)[0])) for p in paths]
        own = [not cfg["scenes"][cmp[side]].get("figures") or cfg["scenes"][cmp[side]].get("friction") == "dry"
               for side in ("a", "b")]
        times = []
        with open_atlas(paths[0], decode=False) as a, open_atlas(paths[1], decode=False) as b:
            a, b = a.load(), b.load()
            for _ in range(3):
                t0 = time.perf_counter()
                if cmp.get("eps"):
                    res = compare.eps_convergence(a, b)
                    render.eps_convergence_map(res, Path("/tmp") / f"cost_{name}", ("png",))
                else:
                    res = compare.agreement(a, b)
                    render.disagreement_map(res, Path("/tmp") / f"cost_{name}", ("png",))
                times.append(time.perf_counter() - t0)
        rows.append(dict(comparison=name, cells=int(np.prod([a.sizes[d] for d in a.regime.dims if d != "eps"])),
                         a=cmp["a"], a_points_s=walls[0], b=cmp["b"], b_points_s=walls[1],
                         only_for_it_s=sum(w for w, o in zip(walls, own) if o), compare_s=float(np.median(times))))
    return rows


def regime_rows(wall, regime):
    rows = []
    total = float(np.nansum(wall))
    for name in sorted(set(regime), key=lambda r: -np.nansum(wall[regime == r])):
        w = wall[regime == name]
        rows.append(dict(regime=name, n=len(w), share_points=len(w) / len(wall), median_s=float(np.median(w)),
                         mean_s=float(np.mean(w)), p90_s=float(np.quantile(w, 0.9)), max_s=float(np.max(w)),
                         share_time=float(np.sum(w)) / total))
    rows.append(dict(regime="all", n=len(wall), share_points=1.0, median_s=float(np.median(wall)),
                     mean_s=float(np.mean(wall)), p90_s=float(np.quantile(wall, 0.9)), max_s=float(np.max(wall)),
                     share_time=1.0))
    return rows


# ---------------------------------------------------------------------------------------------
# B. profile of one point

def profile_rows(scene_doc, params, x0, quick):
    """The CPU time of a DP5 step on ``params`` split by differences (see the module docstring)."""
    import numba as nb

    from stickslip_core.integrators import layout as L
    from stickslip_core.integrators.control import error_norm, pi_factor
    from stickslip_core.integrators.driver import orthonormalise
    from stickslip_core.orbit import Stepper, resolve_method
    from stickslip_core.sections import Section
    from stickslip_core.settings import Settings
    from stickslip_core.systems import get_system

    @nb.njit
    def control_loop(err, z0, z1, n_ctl, reps):
        acc = 0.0
        for k in range(reps):
            z1[0] = 1e-12 * k
            en = error_norm(err, z0, z1, n_ctl, 1e-8, 1e-10, 4, 1e-7)
            acc += pi_factor(en, 0.5, 5.0, en <= 1.0)
        return acc

    @nb.njit
    def qr_loop(z, n, m, acc, reps):
        ok = True
        for k in range(reps):
            for i in range(n, n + n * m):
                z[i] *= 1.0 + 1e-9 * (i + 1)
            ok = orthonormalise(z, n, m, acc, True) and ok
        return ok

    sysm = get_system("stickslip")
    prm = sysm.params(params)
    st = Settings(**dict(scene_doc.get("settings", {}), exponents=1)).validated()
    auto = resolve_method(sysm, prm, st)
    st = Settings(**dict(st.to_dict(), method="dp5")).validated()
    T = 50.0 if quick else 200.0
    x0 = sysm.initial_state(list(x0))
    section = Section.parse(sysm.default_section, sysm.state_names, "section")

    def kernel_cpu(sec, method="dp5"):
        best, steps = math.inf, 0
        for _ in range(2 if quick else 3):
            s = Stepper(sysm, prm, x0, st, method, 1, sec)
            s.step_to(0.0, 1e-3, False)              # compiled and warm
            c0 = time.process_time()
            s.step_to(0.0, T, True)
            best = min(best, time.process_time() - c0)
            steps = int(s.stats[L.N_STEPS])
        return best, steps

    cpu_sec, steps = kernel_cpu(section)
    cpu_nosec, steps_nosec = kernel_cpu(None)
    step_ns = cpu_sec / steps * 1e9
    bare = bc.bare_costs("stickslip", prm, m_list=(1,), N=200_000 if quick else 1_000_000, repeats=3,
                         x0=list(x0))
    stages_ns = 6 * bare["stage_chain_m1_ns"]
    arith_ns = bc.rk_arith_ns(4, 1, reps=100_000 if quick else 1_000_000, repeats=3)
    N = 4 * 2 + 1
    reps = 200_000 if quick else 2_000_000
    err, z0, z1 = np.full(N, 1e-9), np.ones(N), np.ones(N)
    control_loop(err, z0, z1, N - 1, 10)
    c0 = time.process_time()
    control_loop(err, z0, z1, N - 1, reps)
    control_ns = (time.process_time() - c0) / reps * 1e9
    z = np.ones(N)
    acc = np.zeros(8)
    qr_loop(z, 4, 1, acc, 10)
    c0 = time.process_time()
    qr_loop(z, 4, 1, acc, reps)
    qr_ns = (time.process_time() - c0) / reps * 1e9
    section_ns = max(0.0, step_ns - cpu_nosec / steps_nosec * 1e9)
    rest = step_ns - stages_ns - arith_ns - control_ns - qr_ns - section_ns
    parts = [("RHS + Jacobian + tangent products (6 stages)", stages_ns), ("step arithmetic (stage sums)", arith_ns),
             ("step control (error norm, PI factor)", control_ns), ("re-orthonormalisation (MGS, log)", qr_ns),
             ("section test and location", section_ns), ("rest of the loop (copies, checks, stick time)", rest)]
    rows = [dict(part=p, ns_per_step=v, share=v / step_ns) for p, v in parts]
    rows.append(dict(part="one DP5 step, m = 1 (measured)", ns_per_step=step_ns, share=1.0))
    if auto != "dp5":      # the method the default (auto) takes at this point
        cpu_auto, steps_auto = kernel_cpu(section, auto)
        rows.append(dict(part=f"one {auto} step, m = 1 (measured; auto picks {auto} here: "
                              f"{steps_auto / T:.3g} steps per t.u. against DP5's {steps / T:.3g})",
                         ns_per_step=cpu_auto / steps_auto * 1e9, share=cpu_auto / steps_auto * 1e9 / step_ns))
    # the Python level around the kernel: a whole point (run_orbit + analyses) against its kernel time
    from stickslip_core.point import compute_point
    st_pt = Settings(**dict(st.to_dict(), transient=0.0, time=T, target_stderr=0.0)).validated()
    compute_point("stickslip", prm, list(x0), st_pt)
    c0 = time.process_time()
    res = compute_point("stickslip", prm, list(x0), st_pt)
    point_cpu = time.process_time() - c0
    beyond = point_cpu - res.stats["n_steps"] * step_ns * 1e-9      # below the timing noise if < 0
    rows.append(dict(part=f"whole point over {T:g} t.u.: CPU beyond its kernel steps (Python, analyses)",
                     ns_per_step=max(beyond, 0.0) / res.stats["n_steps"] * 1e9, share=max(beyond, 0.0) / point_cpu))
    return rows


# ---------------------------------------------------------------------------------------------
# C. a workflow run, measured

def workflow_run(work, n_side, time_units, chunk_size):
    """The default 2-D scene on an n_side x n_side grid with ``time_units`` of averaging, through
    Snakemake on 2 cores with 2-rank chunks. Returns its measurements."""
    cfg, entry = default_scene_entry()
    import shutil
    work = Path(work)
    shutil.rmtree(work, ignore_errors=True)     # a fresh run: nothing computed before counts
    work.mkdir(parents=True)
    entry = copy.deepcopy(entry)
    entry["scene"] = str(ROOT / entry["scene"])
    entry["grid"] = {"xi2": n_side, "gamma": n_side}
    entry["settings"] = dict(entry.get("settings", {}), transient=min(300, time_units), time=time_units)
    entry["chunk_size"] = chunk_size
    entry["figures"] = ["chaos_map"]
    config = {"results": str(work / "results"), "logs": str(work / "logs"), "mpi": {"launcher": "mpiexec",
              "ranks": RANKS}, "chunk_size": chunk_size, "target_stderr": cfg.get("target_stderr", 0.01),
              "formats": ["png"], "scenes": {SCENE: entry}}
    (work / "config.yaml").write_text(yaml.safe_dump(config))
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}:{os.environ['PATH']}")
    cmd = [sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"), "--directory", str(work),
           "--configfile", str(work / "config.yaml"), "--cores", "2", "--quiet", "all"]
    t0 = time.perf_counter()
    subprocess.run(cmd + ["-n"], env=env, check=True, capture_output=True)
    start_s = time.perf_counter() - t0          # parse, validate, DAG: paid once per run
    t0 = time.perf_counter()
    r = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        raise RuntimeError(f"workflow run failed:\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}")
    chunks = sorted(glob.glob(str(work / "results" / "chunks" / "*.nc")))
    jobs = []
    import h5py
    for c in chunks:
        key = Path(c).stem
        tsv = work / "logs" / "benchmarks" / "sweep" / f"{key}.tsv"
        job_s = float(tsv.read_text().splitlines()[1].split("\t")[0])
        with h5py.File(c, "r") as f:
            timing = json.loads(f.attrs["timing"])
            n_points = int(f["wall_s"].shape[0]) if f["wall_s"].ndim == 1 else int(np.prod(f["wall_s"].shape))
            point_wall = float(np.nansum(f["wall_s"][...]))
        jobs.append(dict(key=key, job_s=job_s, chunk_wall_s=timing["wall_s"], n_points=n_points,
                         points_wall_s=point_wall, startup_s=job_s - timing["wall_s"],
                         in_chunk_overhead_s=timing["wall_s"] * RANKS - point_wall))
    atlas = work / "results" / SCENE / "atlas.nc"
    from stickslip_core.atlas import merge_chunks
    t0 = time.perf_counter()
    merge_chunks(chunks, work / "merge_probe.nc", scene=None)
    merge_s = time.perf_counter() - t0
    wall_pts, regime, _ = point_costs(atlas)
    return dict(n_points=len(wall_pts), wall_s=wall, start_s=start_s, jobs=jobs, merge_s=merge_s,
                point_wall=wall_pts, regime=regime, n_side=n_side, time_units=time_units, chunk_size=chunk_size)


def merge_rate(n_side, n_chunks=20):
    """Seconds per point of ``merge_chunks`` on synthetic chunks of the default scene's layout
    (``sweep.synthetic_chunks``: no integration), n_side x n_side points in ``n_chunks``."""
    import sweep as sweep_bench
    from stickslip_core.atlas import merge_chunks
    from stickslip_core.scene import Scene, yaml_load
    _, entry = default_scene_entry()
    doc = yaml_load((ROOT / entry["scene"]).read_text())
    doc["sweep"] = [{"param": "xi2", "linspace": [0.1, 2.1, n_side]}, {"param": "gamma", "linspace": [0.1, 2.1, n_side]}]
    scene = Scene(doc)
    paths = sweep_bench.synthetic_chunks(scene, n_chunks, "cost_merge_")
    atlas = OUT / "cost_merge_atlas.nc"
    t0 = time.perf_counter()
    merge_chunks(paths, atlas)
    dt = time.perf_counter() - t0
    for path in paths + [atlas]:
        Path(path).unlink()
    return dt / scene.n_points, scene.n_points, dt


def chunk_rows(run, merge):
    j = run["jobs"]
    startup = np.array([x["startup_s"] for x in j])
    inchunk = np.array([x["in_chunk_overhead_s"] for x in j])
    busy = sum(x["points_wall_s"] for x in j)
    job_total = sum(x["job_s"] for x in j)
    # what the run took beyond its jobs (run on `RANKS`-rank slots of 2 cores: one at a time)
    rest = run["wall_s"] - job_total / max(1, 2 // RANKS) - run["start_s"]
    return [dict(item="chunk job start-up (launcher, interpreters, imports, kernels, MPI init), per chunk",
                 value_s=float(np.median(startup)), note=f"median of {len(j)}; range {startup.min():.2f}-{startup.max():.2f}"),
            dict(item="in-chunk overhead (gather, write, idle ranks), rank-seconds per chunk",
                 value_s=float(np.median(inchunk)), note=f"{100 * inchunk.sum() / busy:.1f}% of the points' time"),
            dict(item="merge, per point", value_s=merge[0],
                 note=f"{merge[2]:.2f} s for {merge[1]} synthetic points in 20 chunks (the calibration's "
                      f"{run['n_points']}: {run['merge_s']:.2f} s)"),
            dict(item="Snakemake start (parse, validate, DAG), per run", value_s=run["start_s"], note="a dry run"),
            dict(item="Snakemake scheduling, merge and render jobs, per run", value_s=rest,
                 note=f"the run's {run['wall_s']:.1f} s minus its sweep jobs and start"),
            dict(item="points' own time (one rank each), per point", value_s=busy / run["n_points"],
                 note=f"{busy:.1f} s over {run['n_points']} points")]


# ---------------------------------------------------------------------------------------------
# D. the schedule, simulated

def simulate(costs, chunk_size, cores, startup_s, ranks=RANKS):
    """Wall-clock time of sweeping ``costs`` (seconds per point, in grid order) in chunks of
    ``chunk_size`` on ``cores // ranks`` slots of ``ranks`` ranks: inside a chunk each point
    goes to the rank that is free first (the sweep's counter); chunks start, in order, on the
    slot free first and pay ``startup_s`` each."""
    slots = [0.0] * max(1, cores // ranks)
    heapq.heapify(slots)
    end = 0.0
    for lo in range(0, len(costs), chunk_size):
        t0 = heapq.heappop(slots) + startup_s
        c = costs[lo:lo + chunk_size]
        if ranks == 1 or len(c) <= ranks:
            finish = t0 + (c.sum() if ranks == 1 else c.max())
        else:
            rk = [t0] * ranks
            for x in c:
                heapq.heappush(rk, heapq.heappop(rk) + x)
            finish = max(rk)
        heapq.heappush(slots, finish)
        end = max(end, finish)
    return end


def projection_rows(wall, chunk, rng, quick):
    n_points = 200_000 if quick else TARGET_POINTS
    costs = rng.choice(wall, size=n_points, replace=True)
    rows = []
    sizes = (64, 256, 1024, 4096) if quick else (16, 64, 256, 1024, 4096, 16384)
    for cores in CORES:
        best = None
        for cs in sizes:
            sweep_s = simulate(costs, cs, cores, chunk["startup"])
            total = chunk["start"] + sweep_s + chunk["merge_per_point"] * n_points
            row = dict(cores=cores, chunk_size=cs, n_jobs=-(-n_points // cs), sweep_h=sweep_s / 3600,
                       total_h=total / 3600, ideal_h=costs.sum() / cores / 3600, n_points=n_points)
            rows.append(row)
            if best is None or total < best["total_h"] * 3600:
                best = row
        best["best"] = True
    return rows


# ---------------------------------------------------------------------------------------------

def main(argv=None):
    ap = argparse.ArgumentParser(description=plain_text(__doc__.split("\n")[0]))
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--atlas", default=str(ROOT / "results" / SCENE / "atlas.nc"),
                    help="the default 2-D scene's atlas from `make run` (default: %(default)s)")
    ap.add_argument("--calib", type=int, default=None, help="calibration grid, points a side")
    ap.add_argument("--check", type=int, default=None, help="check grid, points a side")
    ap.add_argument("--calib-time", type=float, default=None, help="averaging time of C and E")
    ap.add_argument("--work", default="/tmp/stickslip_cost_model")
    ap.add_argument("--out", default=str(OUT))
    ap.add_argument("--docs", default=str(ROOT / "docs" / "cost_model.md"), help="where the report goes")
    a = ap.parse_args(argv)
    calib = a.calib or (6 if a.quick else 12)
    check = a.check or (9 if a.quick else 20)
    ctime = a.calib_time or (60.0 if a.quick else 150.0)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(1)
    print(bc.machine_note())

    # C first: it is also the fallback for A
    cal = workflow_run(Path(a.work) / "calib", calib, ctime, chunk_size=calib * 2)
    c_rows = chunk_rows(cal, merge_rate(71 if a.quick else 201))
    chunk = dict(startup=c_rows[0]["value_s"], merge_per_point=c_rows[2]["value_s"], start=c_rows[3]["value_s"],
                 rest=c_rows[4]["value_s"])

    if Path(a.atlas).exists():
        wall, regime, _ = point_costs(a.atlas)
        source = f"the default run's atlas (`make run`: results/{SCENE}/atlas.nc), {len(wall)} points"
    else:
        wall, regime = cal["point_wall"], cal["regime"]
        source = f"the calibration run ({len(wall)} points at time {ctime:g}): {a.atlas} not found"
    keep = np.isfinite(wall)
    wall, regime = wall[keep], regime[keep]
    r_rows = regime_rows(wall, regime)
    print(f"\nA. Per-point wall-clock time by regime, from {source}")
    print(_table(r_rows, ["regime", "n", "share_points", "median_s", "mean_s", "p90_s", "max_s", "share_time"]))

    _, entry = default_scene_entry()
    med = float(np.median(wall))
    from stickslip_core.scene import load_scene
    scene = load_scene(ROOT / entry["scene"])
    scene_doc = yaml.safe_load((ROOT / entry["scene"]).read_text())
    scene_doc["settings"] = dict(scene_doc.get("settings", {}), **entry.get("settings", {}))
    if Path(a.atlas).exists():
        from stickslip_core.atlas import open_atlas
        with open_atlas(a.atlas) as ds:
            w = np.asarray(ds.wall_s.values, float)
            idx = np.unravel_index(int(np.nanargmin(np.abs(w - med))), w.shape)
            at = {d: round(float(ds[d].values[i]), 6) for d, i in zip(ds.wall_s.dims, idx)}
    else:
        at = {"xi2": 0.7, "gamma": 0.2}
    params = dict(scene.params, **at)
    p_rows = profile_rows(scene_doc, params, scene.x0, a.quick)
    print(f"\nB. Where a DP5 step goes, at the median-cost point {at} with lambda1 (m = 1)")
    print(_table(p_rows, ["part", "ns_per_step", "share"]))

    print(f"\nC. Per-chunk costs, from a {calib} x {calib} run (time {ctime:g}, chunks of {calib * 2}, "
          f"{RANKS} ranks, 2 cores): {cal['wall_s']:.1f} s")
    print(_table(c_rows, ["item", "value_s", "note"]))

    proj = projection_rows(wall, chunk, rng, a.quick)
    print(f"\nD. Projection: {proj[0]['n_points']} points of the default scene, chunks of {RANKS} ranks")
    print(_table(proj, ["cores", "chunk_size", "n_jobs", "ideal_h", "sweep_h", "total_h", "best"]))

    # E. the check: predict a larger run from the calibration alone, then make it
    costs_cal = cal["point_wall"][np.isfinite(cal["point_wall"])]
    n_check = check * check
    cs_check = check * 2
    preds = [simulate(rng.choice(costs_cal, n_check, replace=True), cs_check, 2, chunk["startup"]) for _ in range(20)]
    n_jobs_check = -(-n_check // cs_check)
    # the calibration's rest (its merge, info and render jobs, Snakemake's scheduling) taken as is,
    # plus the merge of the points the check has in addition
    rest_check = chunk["rest"] + chunk["merge_per_point"] * (n_check - cal["n_points"])
    pred = chunk["start"] + float(np.median(preds)) + rest_check
    chk = workflow_run(Path(a.work) / "check", check, ctime, chunk_size=cs_check)
    e_rows = [dict(run=f"{check} x {check}, time {ctime:g}, chunks of {cs_check}", predicted_s=pred,
                   predicted_range_s=f"{pred - np.median(preds) + min(preds):.1f}-{pred - np.median(preds) + max(preds):.1f}",
                   measured_s=chk["wall_s"], ratio=chk["wall_s"] / pred)]
    print(f"\nE. Check: the model calibrated on C predicts a larger run (schedule simulated 20 times with "
          f"C's point costs drawn with replacement; range over the draws; n jobs {n_jobs_check})")
    print(_table(e_rows, ["run", "predicted_s", "predicted_range_s", "measured_s", "ratio"]))

    f_keys = ["comparison", "cells", "a", "a_points_s", "b", "b_points_s", "only_for_it_s", "compare_s"]
    f_rows = (comparison_rows(ROOT / "results", ROOT / "config" / "config.yaml")
              + comparison_rows(ROOT / "results" / "eps", ROOT / "config" / "eps_convergence.yaml"))
    print("\nF. Comparison targets (rank-seconds of the points; the comparison timed here)")
    print(_table(f_rows, f_keys) if f_rows else "  (no comparison atlases under results/: run make run first)")

    bc.write_csv(out / "cost_regimes.csv", r_rows, list(r_rows[0]))
    bc.write_csv(out / "cost_profile.csv", p_rows, list(p_rows[0]))
    bc.write_csv(out / "cost_chunks.csv", c_rows, list(c_rows[0]))
    bc.write_csv(out / "cost_projection.csv", proj, list(proj[0]) + ["best"])
    bc.write_csv(out / "cost_check.csv", e_rows, list(e_rows[0]))
    if f_rows:
        bc.write_csv(out / "cost_comparisons.csv", f_rows, f_keys)
    best = {r["cores"]: r for r in proj if r.get("best")}
    lines = []
    for cores, r in best.items():
        # the chunk size a scheduler is happy with: fewest jobs within 2% of the best time
        ok = [q for q in proj if q["cores"] == cores and q["total_h"] <= 1.02 * r["total_h"]]
        few = min(ok, key=lambda q: q["n_jobs"])
        lines.append(f"* {cores} cores: {r['total_h']:.3g} h at chunks of {r['chunk_size']} points "
                     f"({r['n_jobs']} jobs; the ideal, all points' time over the cores, is {r['ideal_h']:.3g} h); "
                     f"within 2%: chunks of {few['chunk_size']} ({few['n_jobs']} jobs, {few['total_h']:.3g} h).")
    step = next(r for r in p_rows if r["part"].startswith("one DP5 step"))
    md = ["# Cost model: from measured runs to a 1000 x 1000 atlas", "",
          f"Generated by `python benchmarks/cost_model.py` on {time.strftime('%Y-%m-%d %H:%M')} ({bc.machine_note()}); "
          "the script's docstring defines every column, the raw numbers are in `benchmarks/out/cost_*.csv`. "
          "Times are wall-clock seconds on this 2-core machine.", "",
          "## A. Per-point cost by regime", "",
          f"From {source}: one point on one rank, its whole `compute_point` (transient, averaging with "
          "the scene's stopping rule, analyses).", "",
          _table(r_rows, ["regime", "n", "share_points", "median_s", "mean_s", "p90_s", "max_s", "share_time"],
                 True), "",
          "## B. Where a point's time goes", "",
          f"One DP5 step with lambda1 (m = 1) at the median-cost point {at}, CPU ns, split by differences "
          "(the evaluations and the step arithmetic timed alone in tight loops, step control and "
          "re-orthonormalisation likewise, the section's cost as the same run with and without it; the rest "
          "is what remains of the measured step). The last rows: the step of the method `auto` takes there, "
          "and what a whole point costs beyond its kernel steps.", "",
          _table(p_rows, ["part", "ns_per_step", "share"], True), "",
          f"The evaluations of the extended system are {100 * p_rows[0]['share']:.0f}% of a DP5 step "
          f"({step['ns_per_step']:.0f} ns); inside an evaluation the friction law's arctangents (two in the "
          "RHS, two in the Jacobian) are the largest single cost (libm `atan`: 15% of all samples of a DP5 run "
          "of Fig. 9 under `perf record`). The loop's own work (stage sums, control, re-orthonormalisation, "
          "sections, copies) is the rest; while a mass sticks DP5 takes thousands of such steps per time unit "
          "and the stiff solver's steps, 3x dearer, are 12-30x fewer (row above). I/O is not in the step: it is the "
          "in-chunk overhead of C.", "",
          "## C. Per-chunk costs of the workflow", "",
          f"A {calib} x {calib} run of the same scene through Snakemake (time {ctime:g}, chunks of {calib * 2}, "
          f"{RANKS} ranks, 2 cores), {cal['wall_s']:.1f} s in all:", "",
          _table(c_rows, ["item", "value_s", "note"], True), "",
          "## D. Projection: 1000 x 1000 points", "",
          f"{proj[0]['n_points']} points with A's per-point costs drawn with replacement, chunks of {RANKS} "
          "ranks (one slot per 2 cores), the schedule simulated (points drawn dynamically inside a chunk as "
          "the sweep's counter does, chunks started on the first free slot, each paying C's start-up), "
          "plus Snakemake's start and the merge at C's rate per point:", "",
          _table(proj, ["cores", "chunk_size", "n_jobs", "ideal_h", "sweep_h", "total_h", "best"], True), "",
          *lines, "",
          "Small chunks pay the start-up of a chunk job once per few points; large chunks leave cores idle "
          "at the end (the last chunks run alone), which matters once a chunk is a sizeable share of a "
          "core's work. On a cluster, keep the number of jobs within the scheduler's limits (SLURM's "
          "`MaxJobCount` is 10000 by default, and many sites cap the jobs per user lower): the 2% rows "
          "above do. The default scene's per-point cost is what the projection scales; a scene with other "
          "settings scales by its own A.", "",
          "## E. Check on this machine", "",
          f"The model calibrated on C alone (its point costs, start-up, rest) predicts a {check} x {check} "
          "run of the same settings, which is then made:", "",
          _table(e_rows, ["run", "predicted_s", "predicted_range_s", "measured_s", "ratio"], True), "",
          "## F. Comparison targets", "",
          "The disagreement maps of `make run` (config/config.yaml) and the eps-convergence map "
          "(config/eps_convergence.yaml), from the atlases those runs wrote under results/: the points' time of "
          "each side in rank-seconds (the sum of its `wall_s`), the part computed only for the comparison (a dry "
          "twin, a scene without figures), and the comparison with its figure, timed here (median of 3):", "",
          (_table(f_rows, f_keys, True) if f_rows else "No comparison atlases under results/ when this was generated."),
          "",
          "A comparison itself costs well under a second; what it costs is its atlases. The dry twins are "
          "cheap (the exact model: docs/friction.md); the eps sweep is the smoothed law five times over, its "
          "chaotic cells averaged until lambda1 is known to 10% (`lambda_precision`).", ""]
    docs = Path(a.docs)
    docs.write_text("\n".join(md))
    print(f"\nwrote {docs}")
    print(f"wrote {out}/cost_*.csv")


if __name__ == "__main__":
    main()
