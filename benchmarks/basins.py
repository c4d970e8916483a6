"""Basins of attraction (``stickslip basins``, config/basins.yaml): the matching thresholds
measured, the cost of the matching against the sweep's, and what the basin scenes show.

A. Thresholds: on each basin map, for cycles the relative difference of a cell's period in time
   from its attractor's (within one attractor) against that between different cycles of the same
   period (between attractors); for sets, the distance (``attractors.set_distance`` on the
   normalised section sets) from every cell's settled set to its attractor's representative
   against the distances between different attractors of the same kind. The thresholds
   CYCLE_TOL and SET_TOL must lie between.
B. Cost: the sweep's wall-clock seconds per cell (the atlas's ``wall_s``) against the matching's
   (``attractors.basins_dataset``, median of 3) per cell.
C. The scenes: the catalogue with fractions and errors, the basin entropy and boundary basin
   entropy; along gamma, the fractions per value.

Needs the atlases of ``snakemake --cores 2 --configfile config/basins.yaml``. Prints the tables,
writes ``benchmarks/out/basins_*.csv`` and ``docs/basins.md``. Run from the repository root:
``nice .venv/bin/python benchmarks/basins.py``.
"""
import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_common as bc  # noqa: E402

from stickslip_core import attractors as A  # noqa: E402
from stickslip_core.atlas import open_atlas  # noqa: E402
from stickslip_core.formatting import plain_text  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "benchmarks" / "out"
MAPS = ("basins_fig28", "basins_fig10")
ALONG = ("basin_fractions_fig28", "gamma")


def _table(rows, keys, markdown=False):
    return bc.keyed_table(rows, keys, markdown, digits=4, small=0.001)


def thresholds(ds, name):
    kinds, period, settled, xf, shape, T, fl = A._features(ds)
    ids, cat = A.identify(ds)
    flat = ids.ravel()
    rows = []
    for kind in sorted({a.kind for a in cat} - {"escaped", "failed"}):
        within = []
        for c in range(flat.size):
            a = cat[flat[c]]
            if a.kind != kind:
                continue
            if kind == "cycle":
                within.append(abs(T[c] - a.time) / a.time)
            else:
                within.append(A.set_distance(xf[c:c + 1] if kind == "equilibrium" else settled[c], a.points))
        reps = [a for a in cat if a.kind == kind]
        if kind == "cycle":
            between = [abs(x.time - y.time) / y.time for i, x in enumerate(reps) for y in reps[i + 1:]
                       if x.period == y.period]
        else:
            between = [A.set_distance(x.points, y.points) for i, x in enumerate(reps) for y in reps[i + 1:]]
        tol = A.CYCLE_TOL if kind in ("cycle", "equilibrium") else A.SET_TOL
        rows.append(dict(scene=name, kind=kind, attractors=len(reps), within_max=max(within) if within else np.nan,
                         within_median=float(np.median(within)) if within else np.nan,
                         between_min=min(between) if between else np.nan, threshold=tol))
    return rows


def between_along(ds, name, along):
    """Between attractors of one kind that the linking along the parameter kept apart: cycles of
    one period (relative difference of their periods in time) and sets (their distance), each
    pair at the first value where both appear."""
    ids, cat = A.identify_along(ds, along)
    rows = []
    for kind in ("cycle", "aperiodic", "chaotic", "torus"):
        reps = [a for a in cat if a.kind == kind]
        if kind == "cycle":
            d = [abs(x.time - y.time) / y.time for i, x in enumerate(reps) for y in reps[i + 1:] if x.period == y.period]
        else:
            d = [A.set_distance(x.points, y.points) for i, x in enumerate(reps) for y in reps[i + 1:]]
        if d:
            rows.append(dict(scene=f"{name} (along {along})", kind=kind, attractors=len(reps), within_max=np.nan,
                             within_median=np.nan, between_min=min(d),
                             threshold=A.CYCLE_TOL if kind == "cycle" else A.LINK_TOL))
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=plain_text(__doc__.split("\n\n")[0]))
    ap.add_argument("--results", default=str(ROOT / "results" / "basins"))
    ap.add_argument("--docs", default=str(ROOT / "docs" / "basins.md"))
    a = ap.parse_args(argv)
    OUT.mkdir(parents=True, exist_ok=True)
    res = Path(a.results)
    t_rows, c_rows, s_rows, f_rows, ent = [], [], [], [], {}
    for name in MAPS + (ALONG[0],):
        path = res / name / "atlas.nc"
        if not path.exists():
            sys.exit(f"{path} missing: run snakemake --cores 2 --configfile config/basins.yaml first")
        with open_atlas(path, decode=False) as ds:
            ds = ds.load()
        along = ALONG[1] if name == ALONG[0] else None
        if not along:
            t_rows += thresholds(ds, name)
        else:
            t_rows += between_along(ds, name, along)
        times = []
        for _ in range(3):
            t0 = time.perf_counter()
            b = A.basins_dataset(ds, along=along)
            times.append(time.perf_counter() - t0)
        n = int(np.prod([ds.sizes[d] for d in ds.regime.dims]))
        sweep = float(np.nanmean(ds.wall_s.values))
        match = float(np.median(times)) / n
        c_rows.append(dict(scene=name, cells=n, sweep_s_per_cell=sweep, matching_s_per_cell=match,
                           matching_share=match / sweep))
        for j in range(b.sizes["attractor"]):
            row = dict(scene=name, attractor=j, kind=str(b.attractor_kind.values[j]),
                       period=int(b.attractor_period.values[j]), cells=int(b.attractor_cells.values[j]))
            if not along:
                row.update(fraction=float(b.fraction.values[j]), error=float(b.fraction_error.values[j]))
            s_rows.append(row)
        if along:
            for i, g in enumerate(b[along].values):
                f_rows.append({along: float(g), **{f"#{j} {b.attractor_kind.values[j]}": float(b.fraction.values[i, j])
                                                   for j in range(b.sizes["attractor"])}})
        else:
            ent[name] = {k: b.attrs[k] for k in ("basin_entropy", "boundary_basin_entropy", "boxes", "boundary_boxes",
                                                 "fractal_boundary")}
    t_keys = ["scene", "kind", "attractors", "within_max", "within_median", "between_min", "threshold"]
    c_keys = ["scene", "cells", "sweep_s_per_cell", "matching_s_per_cell", "matching_share"]
    s_keys = ["scene", "attractor", "kind", "period", "cells", "fraction", "error"]
    f_keys = list(f_rows[0]) if f_rows else []
    for r in s_rows:
        r.setdefault("fraction", float("nan"))
        r.setdefault("error", float("nan"))
    print(bc.machine_note())
    print("\nA. Distances within and between attractors (normalised section sets)")
    print(_table(t_rows, t_keys))
    print("\nB. Cost per cell: the sweep's and the matching's")
    print(_table(c_rows, c_keys))
    print("\nC. Catalogues")
    print(_table(s_rows, s_keys))
    for k, v in ent.items():
        print(f"  {k}: S_b = {v['basin_entropy']:.4f}, S_bb = {v['boundary_basin_entropy']:.4f} "
              f"({v['boundary_boxes']} of {v['boxes']} boxes on a boundary)")
    print(_table(f_rows, f_keys))
    bc.write_csv(OUT / "basins_thresholds.csv", t_rows, t_keys)
    bc.write_csv(OUT / "basins_cost.csv", c_rows, c_keys)
    bc.write_csv(OUT / "basins_catalogue.csv", s_rows, s_keys)
    if f_rows:
        bc.write_csv(OUT / "basins_fractions.csv", f_rows, f_keys)
    ent_lines = [f"* {k}: basin entropy S_b = {v['basin_entropy']:.4f}, boundary basin entropy S_bb = "
                 f"{v['boundary_basin_entropy']:.4f} ({v['boundary_boxes']} of {v['boxes']} boxes of 5 x 5 cells on a "
                 f"boundary){'; S_bb > log 2 = 0.693: the boundary is fractal' if v['fractal_boundary'] else ''}."
                 for k, v in ent.items()]
    md = ["# Basins of attraction: attractors matched, fractions, basin entropy", "",
          f"Generated by `python benchmarks/basins.py` on {time.strftime('%Y-%m-%d %H:%M')} ({bc.machine_note()}) "
          "from the atlases of `snakemake --cores 2 --configfile config/basins.yaml`; the script's docstring "
          "defines every table, the raw numbers are in `benchmarks/out/basins_*.csv`.", "",
          "A scene sweeps initial states as it sweeps parameters (`{state: y1, linspace: [...]}`, mode fixed; "
          "the other states at `x0`). `stickslip basins ATLAS` (and the figures `basin_map`, "
          "`basin_fractions`) match every cell to a catalogue of attractors (`stickslip_core/attractors.py`): "
          "a confirmed cycle by its invariants (period in crossings; period in time to 1e-5 relative; leading "
          "Floquet multiplier to 1e-3: they do not depend on which crossing Newton converged to; a cycle "
          "with a multiplier outside the unit circle is marked unstable), a torus, chaotic or aperiodic set by "
          "the median "
          "nearest-neighbour distance of its settled section set (the last 256 points) to the attractor's, "
          "both ways, on section coordinates scaled by their extent over the atlas; equilibria by their final "
          "state; escape and failure as entries of their own. The catalogue is built in grid order from the "
          "merged atlas, so it is the same for any split into chunks and ranks. Along a swept parameter, an "
          "attractor keeps its id while its representative moves by less than 0.2 from one value to the "
          "next. Fractions carry the binomial error sqrt(f (1 - f) / N); the basin entropy S_b and boundary "
          "basin entropy S_bb are those of Daza et al. (2016, Sci. Rep. 6, 31416), boxes of 5 x 5 cells.", "",
          "## A. The thresholds, measured", "",
          _table(t_rows, t_keys, True), "",
          "A threshold must exceed every distance within one attractor and stay below every distance between "
          "two: `within max` < `threshold` < `between min` wherever there are two attractors of a kind. "
          "A cycle's period in time is Newton-refined (to about 1e-9 relative), so cells on one cycle agree "
          "far below 1e-5; chaotic and aperiodic sets are sampled by 256 settled points, whose median nearest "
          "distance to another sample of the same set is a few percent of its extent. The basin maps here "
          "hold one attractor of each kind; the rows `along gamma` give the smallest distance between two "
          "attractors of one kind that the linking kept apart across the parameter (against the linking "
          "tolerance 0.2 for sets).", "",
          "## B. Cost", "",
          _table(c_rows, c_keys, True), "",
          "The matching is the catalogue and fractions over the merged atlas, once, against the sweep's "
          "seconds per cell.", "",
          "## C. What the scenes show", "",
          _table(s_rows, s_keys, True), "",
          *ent_lines, "",
          "Basin fractions of the Fig. 28 family across its hysteresis window (7 x 7 initial displacements per "
          "gamma):", "",
          _table(f_rows, f_keys, True) if f_rows else "", ""]
    Path(a.docs).write_text("\n".join(md))
    print(f"\nwrote {a.docs}")


if __name__ == "__main__":
    main()
