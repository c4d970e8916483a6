"""Sweep benchmark (not a timed test): MPI scaling, MPI and I/O overhead, merge memory.

    .venv/bin/python benchmarks/sweep.py            # about two minutes on 2 cores
    .venv/bin/python benchmarks/sweep.py --quick    # a smaller grid and merge

A. 1 rank vs 2 ranks on a heterogeneous grid (the fig. 28 family at eps = 1e2: equilibria,
   periodic and quasi-periodic points whose costs differ by 20x and more), side by side, with
   the dynamic one-sided counter (default) and the cyclic split; floor 1.8x for 2 ranks. The
   chunk files of every run are checked to be bitwise identical.
B. Overhead of MPI and I/O as a fraction of compute: rank-seconds of the sweep (ranks x wall,
   from start to the chunk file written) minus the points' own wall-clock time, over the
   latter; the gather and the write are also shown alone. Process start-up (interpreter,
   imports, loading the compiled kernels) is reported separately.
C. Merge of 1e5 points' chunks (synthetic records with incompressible Poincare data, so no
   integration is needed) in 1, 10 and 40 chunks, each merge in a fresh process: peak RSS
   against the size of one chunk and of the whole atlas.
D. Opening a synthetic 1000 x 1000 atlas (merged by the package's own writer; with --before
   REF also by REF's writer, and the two checked equal by atlas.differences) with xarray,
   eagerly indexed and lazily with dask (``chunks={}``: the file's HDF5 chunks as blocks), each
   in a fresh process: the time and peak RSS of the open, of a reduction over lambda_max and
   of one over the first Poincare crossing, and the dask blocks per variable.

Prints a table and writes CSV files to benchmarks/out/. The machine's load average is printed
with each timing: on a shared machine the 2-rank figure is only as good as the idle cores.
"""
import argparse
import contextlib
import csv
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "benchmarks" / "out"
BIN = Path(sys.executable).parent
sys.path.insert(0, str(ROOT))

from stickslip_core.atlas import Catalogue, differences, write_chunk  # noqa: E402
from stickslip_core.atlas.attributes import VOLATILE_ATTRS  # noqa: E402
from stickslip_core.scene import Scene  # noqa: E402
from stickslip_core.formatting import plain_text  # noqa: E402

FIG28 = dict(beta=21.0, v0=0.2, alpha0=0.0045, alpha1=0.01, alpha2=0.19, beta1=0.12, beta2=0.2, xi1=0.1, eps=100.0)


def hetero_scene(n_xi2, n_gamma, time_avg):
    return {
        "name": "bench_hetero",
        "title": "benchmark: fig28 family, eps=1e2, xi2 x gamma (mixed regimes)",
        "system": "stickslip",
        "params": FIG28,
        "x0": {"y1": -0.1, "y2": 0.2},
        "sweep": [{"param": "xi2", "linspace": [0.3, 1.9, n_xi2]}, {"param": "gamma", "logspace": [0.05, 2.0, n_gamma]}],
        "needs": ["regime", "lambda_max", "poincare", "stick_fraction"],
        "settings": dict(method="dp5", rtol=1e-7, atol=1e-9, transient=50, time=time_avg, n_history=20,
                         max_poincare=256),
    }


def run_sweep(scene_path, out, ranks, schedule):
    cmd = [str(BIN / "mpiexec"), "-n", str(ranks), sys.executable, "-m", "mpi4py", str(BIN / "stickslip"), "sweep",
           str(scene_path), "--out", str(out), "--progress", "none", "--schedule", schedule,
           "--expect-ranks", str(ranks), "--stats", str(out) + ".json"]
    load = os.getloadavg()[0]
    t = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=3600)
    wall_cmd = time.perf_counter() - t
    if proc.returncode:
        raise SystemExit(proc.stdout + proc.stderr)
    import h5netcdf
    timing = json.loads(Path(str(out) + ".json").read_text())
    Path(str(out) + ".json").unlink()
    with h5netcdf.File(out, "r") as f:
        point_s = float(np.sum(f.variables["wall_s"][...]))
        regimes = np.asarray(f.variables["regime"][...])
        steps = np.asarray(f.variables["n_steps"][...])
    return dict(ranks=ranks, schedule=schedule, load_before=load, wall_cmd=wall_cmd, wall_sweep=timing["wall_s"],
                point_s=point_s, compute_s=timing["compute_s"], cpu_s=timing["cpu_s"], idle_s=timing["idle_s"],
                units=timing["units"], write_s=timing["write_s"],
                gather_s=timing["gather_s"], regimes=regimes, steps=steps, path=out)


def part_a_b(args):
    from stickslip_core.regimes import REGIMES
    n_xi2, n_gamma, t_avg = (8, 6, 150) if args.quick else (12, 10, 150)
    scene = Scene(hetero_scene(n_xi2, n_gamma, t_avg))
    path = OUT / "bench_hetero.yaml"
    path.write_text(scene.to_yaml())
    # warm-up: compiles the kernels if their on-disk cache is stale, so no timed run pays for it
    warm = Scene(dict(hetero_scene(1, 1, 10), name="bench_warmup"))
    (OUT / "bench_warmup.yaml").write_text(warm.to_yaml())
    run_sweep(OUT / "bench_warmup.yaml", OUT / "bench_warmup.nc", 1, "counter")
    (OUT / "bench_warmup.nc").unlink()
    runs = []
    for ranks, schedule in ((1, "counter"), (2, "counter"), (2, "cyclic"), (1, "counter"), (2, "counter")):
        r = run_sweep(path, OUT / f"bench_r{ranks}_{schedule}_{len(runs)}.nc", ranks, schedule)
        runs.append(r)
        print(f"  ran {ranks} rank(s), {schedule}: sweep {r['wall_sweep']:.2f} s (load before {r['load_before']:.2f})",
              flush=True)
    for r in runs[1:]:
        diff = differences(runs[0]["path"], r["path"])
        assert diff == [], diff
    ref = runs[0]
    costs = ref["steps"].astype(float)
    counts = {REGIMES[c]: int(n) for c, n in zip(*np.unique(ref["regimes"], return_counts=True))}
    print(f"\nA. {scene.n_points} points, regimes {counts}; steps per point {costs.min():.0f}..{costs.max():.0f} "
          f"({costs.max() / costs.min():.0f}x); point wall-clock {ref['point_s']:.1f} s in all")
    print("   chunk files identical (bitwise, timing aside) for every run: yes")
    rows = []
    # the best of the repeated 1- and 2-rank counter runs, side by side
    best1 = min((r for r in runs if r["ranks"] == 1), key=lambda r: r["wall_sweep"])
    best2 = min((r for r in runs if r["ranks"] == 2 and r["schedule"] == "counter"), key=lambda r: r["wall_sweep"])
    cpu1 = sum(best1["cpu_s"])
    hdr = (f"{'ranks':>5} {'schedule':>8} {'load':>5} {'sweep s':>8} {'speedup':>7} {'cpu s/rank':>11} "
           f"{'cpu speedup':>11} {'balance':>7} {'cmd s':>6} {'points s':>8} {'overhead':>8} {'gather s':>8} {'idle s/rank':>11} "
           f"{'units':>6}")
    print(hdr)
    for r in runs:
        overhead = (r["ranks"] * r["wall_sweep"] - r["point_s"]) / r["point_s"]
        speed = best1["wall_sweep"] / r["wall_sweep"]
        cpu_speed = cpu1 / max(r["cpu_s"])
        balance = sum(r["cpu_s"]) / (r["ranks"] * max(r["cpu_s"]))
        idle = "/".join(f"{x:.2f}" for x in r["idle_s"])
        cpu = "/".join(f"{x:.1f}" for x in r["cpu_s"])
        units = "/".join(str(u) for u in r["units"])
        print(f"{r['ranks']:>5} {r['schedule']:>8} {r['load_before']:>5.2f} {r['wall_sweep']:>8.2f} {speed:>7.2f} "
              f"{cpu:>11} {cpu_speed:>11.2f} {balance:>7.3f} {r['wall_cmd']:>6.2f} {r['point_s']:>8.2f} {100 * overhead:>7.1f}% "
              f"{r['gather_s']:>8.4f} {r['write_s']:>7.3f} {idle:>11} {units:>6}")
        rows.append(dict(ranks=r["ranks"], schedule=r["schedule"], load_before=round(r["load_before"], 2),
                         sweep_wall_s=round(r["wall_sweep"], 4), speedup_vs_best_1=round(speed, 3),
                         cpu_s_per_rank=cpu, cpu_speedup=round(cpu_speed, 3), balance=round(balance, 4),
                         command_wall_s=round(r["wall_cmd"], 4), points_wall_s=round(r["point_s"], 4),
                         overhead_fraction=round(overhead, 4), gather_s=round(r["gather_s"], 5),
                         write_s=round(r["write_s"], 4), idle_s=idle,
                         units=units))
    speedup = best1["wall_sweep"] / best2["wall_sweep"]
    cpu_speedup = cpu1 / max(best2["cpu_s"])
    startup = best1["wall_cmd"] - best1["wall_sweep"]
    print(f"   2 ranks vs 1 (counter, best of 2 each): wall {speedup:.2f}x (floor 1.8x: "
          f"{'met' if speedup >= 1.8 else 'NOT met'}); from CPU time (what two free cores give): {cpu_speedup:.2f}x")
    print("   balance: mean over max of the ranks' CPU time (1: no rank waits for another); cpu speedup: CPU time "
          "of the best 1-rank run over the busiest rank's")
    print(f"   'points s' is the points' own wall-clock time: its growth from 1 to 2 ranks measures how much the "
          f"ranks were descheduled by other load; process start-up outside the sweep: {startup:.2f} s")
    with open(OUT / "sweep_scaling.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    for r in runs:
        Path(r["path"]).unlink()
    return speedup


MERGE_SCRIPT = """
import sys, time
sys.path.insert(0, {root!r})
from stickslip_core.atlas import merge_chunks
import h5netcdf, h5py, numpy, stickslip_core.scene  # noqa: F401  (imported before the baseline)


def status(key):
    for line in open("/proc/self/status"):
        if line.startswith(key):
            return int(line.split()[1])


with open("/proc/self/clear_refs", "w") as fh:    # reset the peak (VmHWM) to the current RSS
    fh.write("5")
base = status("VmRSS:")
t = time.perf_counter()
merge_chunks(sys.argv[2:], sys.argv[1])
print(base, status("VmHWM:"), time.perf_counter() - t)
"""


def synthetic_chunks(scene, n, prefix):
    catalogue = Catalogue(scene)
    rng = np.random.default_rng(1)
    paths = []
    for k in range(n):
        chunk = scene.chunk(k, n)
        recs = []
        for _ in chunk.points:
            r = catalogue.error_record(scene.x0, 0.0, "synthetic")
            r.update(status=0, message="", lambda_max=rng.standard_normal(), lambda_max_stderr=0.01,
                     stick_fraction=rng.random(2), x_final=rng.random(4), n_crossings=catalogue.n_cross,
                     poincare=rng.random((catalogue.n_cross, catalogue.n)), poincare_t=rng.random(catalogue.n_cross))
            recs.append(r)
        paths.append(write_chunk(OUT / f"{prefix}{k}of{n}.nc", scene, chunk, recs))
    return paths


def part_c(args):
    n_side = (100, 100) if args.quick else (400, 250)
    max_poincare = 32
    doc = {"name": "bench_merge", "params": {"eps": 100.0}, "needs": ["regime", "lambda_max", "poincare",
                                                                     "stick_fraction"],
           "sweep": [{"param": "xi2", "linspace": [0.2, 2.0, n_side[0]]},
                     {"param": "gamma", "linspace": [0.1, 2.0, n_side[1]]}],
           "settings": {"max_poincare": max_poincare}}
    scene = Scene(doc)
    rows = []
    print(f"\nC. merge of {scene.n_points} points (Poincare {max_poincare} x 4 per point, float64)")
    print(f"{'chunks':>6} {'chunk MB':>9} {'atlas MB':>9} {'peak RSS MB':>11} {'above start MB':>14} {'merge s':>8} "
          f"{'write chunks s':>14}")
    for n in (1, 10, 40) if not args.quick else (1, 4, 16):
        t = time.perf_counter()
        paths = synthetic_chunks(scene, n, "merge_")
        t_write = time.perf_counter() - t
        chunk_mb = sum(p.stat().st_size for p in paths) / n / 1e6
        atlas = OUT / "bench_merge_atlas.nc"
        proc = subprocess.run([sys.executable, "-c", MERGE_SCRIPT.format(root=str(ROOT)), str(atlas)] +
                              [str(p) for p in paths], capture_output=True, text=True, timeout=3600)
        if proc.returncode:
            raise SystemExit(proc.stderr)
        base_kb, peak_kb, merge_s = proc.stdout.split()
        atlas_mb = atlas.stat().st_size / 1e6
        data_mb = scene.n_points * (max_poincare * 5 + 20) * 8 / 1e6
        peak, above = int(peak_kb) / 1e3, (int(peak_kb) - int(base_kb)) / 1e3
        print(f"{n:>6} {chunk_mb:>9.1f} {atlas_mb:>9.1f} {peak:>11.0f} {above:>14.1f} {float(merge_s):>8.1f} "
              f"{t_write:>14.1f}")
        rows.append(dict(points=scene.n_points, chunks=n, chunk_file_mb=round(chunk_mb, 2), atlas_file_mb=round(atlas_mb, 2),
                         atlas_data_mb=round(data_mb, 1), peak_rss_mb=round(peak, 1), rss_above_start_mb=round(above, 1),
                         merge_s=round(float(merge_s), 2)))
        for p in paths:
            p.unlink()
        atlas.unlink()
    print(f"   uncompressed atlas data: {rows[0]['atlas_data_mb']:.0f} MB; 'above start': the merge's peak RSS over "
          "the process's RSS before it (Linux VmHWM, reset by /proc/self/clear_refs)")
    with open(OUT / "sweep_merge.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


OPEN_SCRIPT = """
import sys, time
sys.path.insert(0, {root!r})
import numpy, xarray as xr
import h5netcdf, h5py  # noqa: F401  (imported before the baseline)
try:
    import dask  # noqa: F401
except ImportError:
    pass


def status(key):
    for line in open("/proc/self/status"):
        if line.startswith(key):
            return int(line.split()[1])


out = [status("VmRSS:")]
t = time.perf_counter()
ds = xr.open_dataset(sys.argv[1], engine="h5netcdf", **({{"chunks": {{}}}} if sys.argv[2] == "dask" else {{}}))
out += [time.perf_counter() - t, status("VmHWM:")]
t = time.perf_counter()
lam = float(ds.lambda_max.mean())
out += [time.perf_counter() - t, status("VmHWM:")]
t = time.perf_counter()
y2 = float(ds.poincare.isel(crossing=0).sel(state="y2").mean())
out += [time.perf_counter() - t, status("VmHWM:")]
blocks = ds.lambda_max.data.npartitions if sys.argv[2] == "dask" else 0
pblocks = ds.poincare.data.npartitions if sys.argv[2] == "dask" else 0
print(*out, blocks, pblocks, lam, y2)
"""


def part_d(args):
    n = (200, 200) if args.quick else (1000, 1000)
    doc = {"name": "bench_open", "params": {"eps": 100.0}, "needs": ["regime", "lambda_max", "poincare"],
           "sweep": [{"param": "xi2", "linspace": [0.2, 2.0, n[0]]},
                     {"param": "gamma", "linspace": [0.1, 2.0, n[1]]}],
           "settings": {"max_poincare": 16}}
    scene = Scene(doc)
    print(f"\nD. opening a {n[0]} x {n[1]} atlas (Poincare 16 x 4 per point, float64)")
    t = time.perf_counter()
    paths = synthetic_chunks(scene, 40, "open_")
    print(f"   40 synthetic chunks written in {time.perf_counter() - t:.0f} s")
    writers = {"this tree": ROOT}
    with contextlib.ExitStack() as stack:
        if args.before:
            sys.path.insert(0, str(ROOT / "benchmarks"))
            from bitwise import _worktree
            writers = {args.before: stack.enter_context(_worktree(args.before, "stickslip-open-"))[1], **writers}
        atlases = {}
        for who, tree in writers.items():
            atlas = OUT / f"bench_open_{len(atlases)}.nc"
            proc = subprocess.run([sys.executable, "-c", MERGE_SCRIPT.format(root=str(tree)), str(atlas)] +
                                  [str(p) for p in paths], capture_output=True, text=True, timeout=3600)
            if proc.returncode:
                raise SystemExit(proc.stderr)
            atlases[who] = atlas
    for p in paths:
        p.unlink()
    if len(atlases) == 2:
        diff = differences(*atlases.values(), ignore_attrs=VOLATILE_ATTRS + ("git_commit",))
        print(f"   {' and '.join(atlases)}: {'identical (atlas.differences)' if not diff else diff}")
    rows = []
    print(f"{'writer':>10} {'file MB':>8} {'open':>6} {'open s':>7} {'open MB':>8} {'mean(lambda) s':>14} "
          f"{'peak MB':>8} {'mean(poincare[0]) s':>19} {'peak MB':>8} {'blocks':>7} {'poincare blocks':>15}")
    for who, atlas in atlases.items():
        for how in ("eager", "dask"):
            proc = subprocess.run([sys.executable, "-c", OPEN_SCRIPT.format(root=str(ROOT)), str(atlas), how],
                                  capture_output=True, text=True, timeout=3600)
            if proc.returncode:
                print(f"{who:>10} {how}: {proc.stderr.strip().splitlines()[-1]}")
                continue
            base, t_open, hwm_open, t_lam, hwm_lam, t_y2, hwm_y2, blocks, pblocks = proc.stdout.split()[:9]
            mb = lambda kb: (int(kb) - int(base)) / 1e3      # noqa: E731  above the process's RSS before the open
            row = dict(writer=who, file_mb=round(atlas.stat().st_size / 1e6, 1), open=how,
                       open_s=round(float(t_open), 3), open_peak_mb=round(mb(hwm_open), 1),
                       mean_lambda_s=round(float(t_lam), 3), mean_lambda_peak_mb=round(mb(hwm_lam), 1),
                       mean_poincare_s=round(float(t_y2), 3), mean_poincare_peak_mb=round(mb(hwm_y2), 1),
                       lambda_blocks=int(blocks), poincare_blocks=int(pblocks))
            rows.append(row)
            print(f"{who[:10]:>10} {row['file_mb']:>8.0f} {how:>6} {row['open_s']:>7.3f} {row['open_peak_mb']:>8.1f} "
                  f"{row['mean_lambda_s']:>14.3f} {row['mean_lambda_peak_mb']:>8.1f} {row['mean_poincare_s']:>19.3f} "
                  f"{row['mean_poincare_peak_mb']:>8.1f} {row['lambda_blocks']:>7} {row['poincare_blocks']:>15}")
    for atlas in atlases.values():
        atlas.unlink()
    print("   MB: peak RSS (Linux VmHWM) above the process's RSS before the open, cumulative along a row")
    with open(OUT / "atlas_open.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def main():
    ap = argparse.ArgumentParser(description=plain_text(__doc__.splitlines()[0]))
    ap.add_argument("--quick", action="store_true", help="smaller grid and merge")
    ap.add_argument("--skip-merge", action="store_true")
    ap.add_argument("--skip-scaling", action="store_true")
    ap.add_argument("--skip-open", action="store_true")
    ap.add_argument("--before", metavar="REF", help="part D: also merge with REF's writer (a git worktree)")
    args = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")
    if not args.skip_scaling:
        part_a_b(args)
    if not args.skip_merge:
        part_c(args)
    if not args.skip_open:
        part_d(args)
    print(f"\nCSV in {OUT}/sweep_scaling.csv, {OUT}/sweep_merge.csv, {OUT}/atlas_open.csv")


if __name__ == "__main__":
    main()
