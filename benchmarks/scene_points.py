"""CPU time per point of the default scenes, with lambda1 over 2000 time units.

The issue's floor: no point of the default scenes (those of ``config/config.yaml``: Figs. 28,
12(a), 12(b) and the xi2 x gamma chaos map, at eps = 1e3) takes more than 1 s of CPU for 2000
time units with lambda1. For an evenly spaced sample of each scene file's grid (``--per-axis``
points per swept axis) it runs ``compute_point`` with the scene's parameters and initial
condition, the default settings (rtol 1e-8, atol 1e-10, h_max 0.1, tangent vector in the
error control) and exponents = 1, transient 500, time 2000 (no early stop), by ``auto`` and,
side by side, by ``dp5`` and ``rodas5p`` (``--methods``, each stopped after ``--max-wall``
seconds, status ``max_wall``): so the table also shows where the automatic choice is not the
cheaper of the two. ``--repeats`` runs each point that many times and keeps the median CPU time
(the machine's timings scatter by 10-30% between runs). ``--rtols 1e-8,1e-7`` runs each method at each tolerance (atol = rtol / 100)
and compares every looser one with the first: lambda1 on the regular points (integration error),
on the chaotic ones in units of their standard error (sampling), regimes, periods and CPU time.

Prints the table and a summary per scene and method (median, largest, share of points over
1 s) and writes ``benchmarks/out/scene_points.csv``. Run from the repository root:
``nice .venv/bin/python benchmarks/scene_points.py [--per-axis 5] [--scenes fig28,chaos_xi2_gamma]``.
"""
import argparse
import os
import platform
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_common as bc  # noqa: E402
from stickslip_core.point import compute_point  # noqa: E402
from stickslip_core.scene import load_scene  # noqa: E402
from stickslip_core.formatting import plain_text  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
FIELDS = ("scene", "point", "method", "rtol", "atol", "method_used", "cpu_s", "wall_s", "n_steps", "status", "regime",
          "lambda1", "stderr", "stick1", "stick2", "n_section", "period")
FLOOR_S = 1.0


def default_scenes():
    """name -> scene path of the default run (config/config.yaml)."""
    cfg = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    return {name: ROOT / entry["scene"] for name, entry in cfg["scenes"].items()}


def sample(scene, per_axis):
    """Evenly spaced grid indices, per_axis per swept axis (all of a shorter axis)."""
    picks = [sorted({int(round(i)) for i in np.linspace(0, len(a) - 1, min(per_axis, len(a)))}) for a in scene.axes]
    wanted = {tuple(ix) for ix in np.array(np.meshgrid(*picks, indexing="ij")).reshape(len(picks), -1).T}
    return [pt for pt in scene.points() if tuple(pt.index) in wanted]


def compare_tolerances(rows, base):
    """Each looser tolerance against ``base`` (rtol), point by point and method by method: the
    largest |lambda1 - lambda1_base| over the non-chaotic points (there it is integration error)
    and over the chaotic ones as a multiple of their standard error (there trajectories separate
    and the difference is sampling), the regimes and periods that differ, and the CPU ratio."""
    print(f"\nAgainst rtol {base:g} (same scene, point and method):")
    print(f"{'scene':16s} {'method':8s} {'rtol':>7s} {'max |dl1| regular':>18s} {'max |dl1|/stderr chaotic':>25s} "
          f"{'regime differs':>14s} {'period differs':>14s} {'cpu ratio':>9s}")
    key = lambda r: (r["scene"], r["point"], r["method"])  # noqa: E731
    ref = {key(r): r for r in rows if r["rtol"] == base}
    for scene, meth, rtol in sorted({(r["scene"], r["method"], r["rtol"]) for r in rows if r["rtol"] != base}):
        sel = [(r, ref[key(r)]) for r in rows if (r["scene"], r["method"], r["rtol"]) == (scene, meth, rtol)
               and key(r) in ref]
        reg = [abs(r["lambda1"] - b["lambda1"]) for r, b in sel if b["regime"] != "chaotic"]
        cha = [abs(r["lambda1"] - b["lambda1"]) / max(b["stderr"], 1e-300) for r, b in sel if b["regime"] == "chaotic"]
        print(f"{scene:16s} {meth:8s} {rtol:7.0e} {max(reg, default=float('nan')):18.1e} "
              f"{max(cha, default=float('nan')):25.2f} {sum(r['regime'] != b['regime'] for r, b in sel):14d} "
              f"{sum(r['period'] != b['period'] for r, b in sel):14d} "
              f"{sum(r['cpu_s'] for r, _ in sel) / sum(b['cpu_s'] for _, b in sel):9.2f}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=plain_text(__doc__.split("\n\n")[0]))
    ap.add_argument("--per-axis", type=int, default=5)
    ap.add_argument("--max-wall", type=float, default=10.0,
                    help="wall-clock limit per run of the side-by-side methods (not of auto), s")
    ap.add_argument("--scenes", default="", help="comma-separated names (default: every scene of config.yaml)")
    ap.add_argument("--methods", default="auto,dp5,rodas5p")
    ap.add_argument("--rtols", default="", help="comma-separated rtols, atol = rtol / 100 (default: the scene's "
                    "settings); with more than one, the summary compares each with the first (the tightest first)")
    ap.add_argument("--repeats", type=int, default=1, help="runs per point and method; the median CPU time is kept")
    ap.add_argument("--transient", type=float, default=500.0)
    ap.add_argument("--time", type=float, default=2000.0)
    ap.add_argument("--out", default=str(Path(__file__).parent / "out" / "scene_points.csv"))
    args = ap.parse_args(argv)
    scenes = default_scenes()
    names = [s for s in args.scenes.split(",") if s] or list(scenes)
    methods = [m for m in args.methods.split(",") if m]
    rtols = [float(r) for r in args.rtols.split(",") if r] or [None]
    rows = []
    first = load_scene(scenes[names[0]])
    for meth in methods:      # compile or load every kernel (integrator, sections, regimes) outside the timings
        compute_point(first.system, first.params, first.x0, replace(first.settings, method=meth, exponents=1,
                                                                    transient=0.0, time=50.0))
    for name in names:
        scene = load_scene(scenes[name])
        pts = sample(scene, args.per_axis)
        for pt in pts:
            label = " ".join(f"{a.name}={pt.params[a.name]:.4g}" for a in scene.axes)
            for meth in methods:
                for rtol in rtols:
                    tol = {} if rtol is None else dict(rtol=rtol, atol=rtol * 1e-2)
                    s = replace(scene.settings, method=meth, exponents=1, transient=args.transient, time=args.time,
                                target_stderr=0.0, stop_when_periodic=False,
                                max_wall=0.0 if meth == "auto" else args.max_wall, **tol)
                    cpus, walls = [], []
                    for _ in range(args.repeats):
                        c0, w0 = time.process_time(), time.perf_counter()
                        res = compute_point(scene.system, pt.params, scene.x0, s)
                        cpus.append(time.process_time() - c0)
                        walls.append(time.perf_counter() - w0)
                    cpu, wall = statistics.median(cpus), statistics.median(walls)
                    rows.append(dict(scene=name, point=label, method=meth, rtol=s.rtol, atol=s.atol,
                                     method_used=res.method, cpu_s=cpu, wall_s=wall, n_steps=res.stats["n_steps"],
                                     status=res.status, regime=res.regime, lambda1=float(res.exponents[0]),
                                     stderr=float(res.exponents_stderr[0]), stick1=float(res.stick_fraction[0]),
                                     stick2=float(res.stick_fraction[1]), n_section=len(res.poincare),
                                     period=res.period or 0))
                    r = rows[-1]
                    print(f"{name:16s} {label:24s} {meth:8s} {s.rtol:7.0e} -> {r['method_used']:8s} {cpu:7.3f} s "
                          f"{r['n_steps']:9d} steps {r['regime']:15s} lambda1 {r['lambda1']:+.5f} "
                          f"+- {r['stderr']:.1e} stick {r['stick1']:.2f}/{r['stick2']:.2f}", flush=True)
    print(f"\nCPU s per point, exponents 1, transient {args.transient:g} + time {args.time:g}; floor {FLOOR_S:g} s; "
          f"{platform.machine()}, {os.cpu_count()} cpus")
    print(f"{'scene':16s} {'method':8s} {'rtol':>7s} {'points':>6s} {'median':>8s} {'max':>8s} {'> floor':>8s} "
          f"{'auto/best':>9s}")
    for name in names:
        for meth in methods:
            for rtol in sorted({r["rtol"] for r in rows}):
                sel = [r for r in rows if r["scene"] == name and r["method"] == meth and r["rtol"] == rtol]
                if not sel:
                    continue
                cpus = [r["cpu_s"] for r in sel]
                ratio = ""
                if meth == "auto" and {"dp5", "rodas5p"} <= set(methods):
                    best = [min(r["cpu_s"] for r in rows if r["scene"] == name and r["point"] == a["point"]
                                and r["rtol"] == rtol and r["method"] in ("dp5", "rodas5p")) for a in sel]
                    ratio = f"{sum(cpus) / sum(best):9.2f}"
                print(f"{name:16s} {meth:8s} {rtol:7.0e} {len(sel):6d} {statistics.median(cpus):8.3f} "
                      f"{max(cpus):8.3f} {sum(c > FLOOR_S for c in cpus):8d} {ratio}")
    if len(rtols) > 1:
        compare_tolerances(rows, rtols[0])
    bc.write_csv(Path(args.out), rows, FIELDS)
    print(f"written {args.out}")


if __name__ == "__main__":
    main()
