"""Bitwise before/after: the default run's atlases and the paper's points, at two commits.

A refactor that says "results unchanged" shows it here. ``capture`` computes, in one source tree
(the package imported from that tree), the default workflow run (``config/config.yaml``, every
atlas, branch and map it writes) and a set of points: every case of the paper table
(``docs/paper.md``, the table's settings and shortened times) and Fig. 9's point by every method
family (each explicit tableau, each Rosenbrock method, the stiffness switch, the exact model).
Every number is stored as its IEEE bytes. ``compare`` reads two captures and lists each file
and point, identical or the variables that differ; only provenance and timings are skipped
(``atlas.differences`` for the files, ``SKIP_POINT`` for the points). ``run --before REF`` does both for a commit
(checked out in a temporary git worktree) against the working tree, side by side on one machine,
and prints the wall time of each capture.

``speed --before REF`` times the same kernels side by side: a set of points by every family
(``SPEED_CASES``) computed in alternating processes of the two trees (each warmed up first, so
compilation is not timed), the CPU time of each in-process, medians over ``--repeats``.

Run from the repository root:
``nice .venv/bin/python benchmarks/bitwise.py run --before main~3 [--cores 2] [--quick]``
(``--quick``: the points only, no workflow run); writes ``benchmarks/out/bitwise.csv``;
``nice .venv/bin/python benchmarks/bitwise.py speed --before main~3 [--repeats 5]`` writes
``benchmarks/out/bitwise_speed.csv``.
"""
import argparse
import contextlib
import csv
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import yaml

# this script also runs with the --before tree's package: it imports only what every tree has
from stickslip_core.atlas import VOLATILE_ATTRS, differences
from stickslip_core.point import compute_point
from stickslip_core.settings import Settings

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "benchmarks" / "out"

SKIP_POINT = {"wall_s", "message"}
PROVENANCE = (*VOLATILE_ATTRS, "git_commit")              # the commit differs by design

# Fig. 9's point (the stickslip defaults) by each method family; short, so all stay cheap.
FAMILY_METHODS = ("dp5", "dop853", "rk4", "paper", "ros34pw2", "rodas5p", "auto")
FAMILY_SETTINGS = dict(transient=50.0, time=200.0, exponents=2, h=1e-3)


# name: (system, params as a paper case or {}, method, settings); CPU seconds of a few each
_FIG7 = dict(gamma=3.0, beta=0.5, v0=0.2, alpha0=0.1, alpha1=0.0, alpha2=0.0, beta1=0.1, beta2=0.1, xi1=0.1, xi2=0.1)
SPEED_CASES = {
    "fig09 dp5 m=4": ("stickslip", None, "dp5", dict(transient=100.0, time=2000.0, exponents=4)),
    "fig09 dop853 m=4": ("stickslip", None, "dop853", dict(transient=100.0, time=2000.0, exponents=4)),
    "fig09 rodas5p m=2": ("stickslip", None, "rodas5p", dict(transient=50.0, time=400.0, exponents=2)),
    "fig09 ros34pw2 m=2": ("stickslip", None, "ros34pw2", dict(transient=50.0, time=400.0, exponents=2)),
    "fig07 switch m=1": ("stickslip", _FIG7, "auto", dict(transient=10.0, time=40.0, exponents=1)),
    "fig07 exact m=4": ("stickslip_exact", _FIG7, "exact", dict(transient=100.0, time=1000.0, exponents=4)),
    "fig09 exact m=4": ("stickslip_exact", None, "exact", dict(transient=100.0, time=1000.0, exponents=4)),
}


def time_points(out, scale=1.0):
    """CPU seconds of each ``SPEED_CASES`` point in this process (averaging time times ``scale``),
    after one warm-up call each."""
    fig9 = _paper_module().case("fig05")
    x7 = (0.0, 0.0, 0.12, 0.0)
    res = {}
    for name, (system, params, method, kw) in SPEED_CASES.items():
        s = Settings(method=method, section="y2dot=0:-", n_history=20, n_batches=10,
                     **dict(kw, time=kw["time"] * scale))
        args = (system, params or fig9.params, x7 if params else fig9.x0)
        compute_point(*args, replace(s, transient=1.0, time=2.0))
        c0 = time.process_time()
        r = compute_point(*args, s)
        res[name] = {"cpu_s": time.process_time() - c0, "n_steps": int(r.n_steps)}
    Path(out).write_text(json.dumps(res))


@contextlib.contextmanager
def _worktree(ref, prefix, keep=False):
    """(a scratch directory, a detached git worktree of ``ref`` inside it), removed on exit."""
    work = Path(tempfile.mkdtemp(prefix=prefix))
    tree = work / "tree"
    subprocess.run(["git", "worktree", "add", "--detach", str(tree), ref], cwd=ROOT, check=True, capture_output=True)
    try:
        yield work, tree
    finally:
        subprocess.run(["git", "worktree", "remove", "--force", str(tree)], cwd=ROOT, capture_output=True)
        if keep:
            print(f"captures kept in {work}")
        else:
            shutil.rmtree(work, ignore_errors=True)


def speed(args):
    with _worktree(args.before, "stickslip-speed-") as (work, tree):
        runs = {"before": [], "after": []}
        for r in range(args.repeats):
            for label, src in (("before", tree), ("after", ROOT)):
                out = work / f"{label}{r}.json"
                env = dict(os.environ, PYTHONPATH=str(src), STICKSLIP_TREE=str(src))
                subprocess.run([sys.executable, str(Path(__file__).resolve()), "time-points", str(out),
                                "--scale", str(args.scale)], cwd=src, env=env, check=True)
                runs[label].append(json.loads(out.read_text()))
        rows = []
        for name in SPEED_CASES:
            b = statistics.median(x[name]["cpu_s"] for x in runs["before"])
            a = statistics.median(x[name]["cpu_s"] for x in runs["after"])
            steps = (runs["before"][0][name]["n_steps"], runs["after"][0][name]["n_steps"])
            rows.append((name, steps[0], steps[1], f"{b:.3f}", f"{a:.3f}", f"{a / b:.3f}"))
        OUT.mkdir(parents=True, exist_ok=True)
        head = ("case", "steps_before", "steps_after", "cpu_before_s", "cpu_after_s", "after/before")
        with open(OUT / "bitwise_speed.csv", "w", newline="") as f:
            csv.writer(f).writerows([head, *rows])
        print(f"median CPU seconds over {args.repeats} alternating runs of each tree, {args.before} vs working tree")
        print(" | ".join(head))
        for row in rows:
            print(" | ".join(str(x) for x in row))
        return 0


def _exact(a):
    """An array as (dtype, shape, hex of its bytes): equal exactly when bitwise equal."""
    a = np.ascontiguousarray(np.asarray(a))
    if a.dtype.kind in "OU":
        return [str(a.dtype), list(a.shape), json.dumps(a.tolist())]
    return [str(a.dtype), list(a.shape), a.tobytes().hex()]


def _point_record(res):
    rec = {}
    for key, val in vars(res).items():
        if key in SKIP_POINT or key.startswith("history") or key == "cycle":
            continue
        if isinstance(val, dict):
            val = {k: v for k, v in val.items() if "wall" not in k and "cpu" not in k}
            rec[key] = json.dumps(val, sort_keys=True, default=str)
        elif isinstance(val, (np.ndarray, float, int, bool, np.generic)) and not isinstance(val, str):
            rec[key] = _exact(val)
        else:
            rec[key] = repr(val)
    if res.cycle is not None:
        rec["cycle"] = {k: _exact(v) for k, v in vars(res.cycle).items()
                        if isinstance(v, (np.ndarray, float, int, np.generic))}
    return rec


def _paper_module():
    """The paper's cases: the tree's ``reproduce/paper.py``, or in a tree from before it moved
    there, the package module ``stickslip_core.paper``."""
    reproduce = Path(os.environ.get("STICKSLIP_TREE", ROOT)) / "reproduce"
    if (reproduce / "paper.py").is_file():
        sys.path.insert(0, str(reproduce))
        import paper
    else:
        import stickslip_core.paper as paper
    return paper


def capture_points(out):
    paper = _paper_module()
    records = {}
    base = Settings(method="auto", exponents=4)
    for c in paper.CASES:
        s = base
        if c.name in paper.BUDGET:
            s = replace(s, transient=paper.BUDGET[c.name][0], time=paper.BUDGET[c.name][1])
        o = paper.compute_case(c, s)
        records[f"paper/{c.name}"] = _point_record(o.result)
        if o.other is not None:
            records[f"paper/{c.name}/other"] = _point_record(o.other)
    fig9 = paper.case("fig05")
    for m in FAMILY_METHODS:
        s = Settings(method=m, section=fig9.section, **FAMILY_SETTINGS)
        records[f"family/{m}"] = _point_record(compute_point("stickslip", fig9.params, fig9.x0, s))
    s = Settings(method="exact", section=fig9.section, **FAMILY_SETTINGS)
    records["family/exact"] = _point_record(compute_point("stickslip_exact", fig9.params, fig9.x0, s))
    (out / "points.json").write_text(json.dumps(records, indent=0, sort_keys=True))


def capture_workflow(tree, out, cores, config):
    cfg = yaml.safe_load((tree / config).read_text())
    cfg["results"] = str(out / "results")
    cfg["logs"] = str(out / "logs")
    cfile = out / "config.yaml"
    cfile.write_text(yaml.safe_dump(cfg, sort_keys=False))
    env = dict(os.environ, PYTHONPATH=str(tree), PATH=f"{Path(sys.executable).parent}:{os.environ['PATH']}")
    subprocess.run([str(Path(sys.executable).parent / "snakemake"), "--cores", str(cores), "--configfile",
                    str(cfile), "--quiet"], cwd=tree, env=env, check=True)


def capture(args):
    out = Path(args.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    tree = Path(args.tree).resolve()
    t0 = time.perf_counter()
    capture_points(out)
    t_points = time.perf_counter() - t0
    t_flow = 0.0
    if not args.quick:
        t0 = time.perf_counter()
        capture_workflow(tree, out, args.cores, args.config)
        t_flow = time.perf_counter() - t0
    (out / "timing.json").write_text(json.dumps({"points_s": t_points, "workflow_s": t_flow}))


def compare(before, after):
    """Rows (item, kind, outcome, detail) and whether every item is identical."""
    before, after = Path(before), Path(after)
    rows = []
    pa = json.loads((before / "points.json").read_text())
    pb = json.loads((after / "points.json").read_text())
    for key in sorted(set(pa) | set(pb)):
        if key not in pa or key not in pb:
            rows.append((key, "point", "missing", "before" if key not in pa else "after"))
            continue
        diff = sorted(k for k in set(pa[key]) | set(pb[key]) if pa[key].get(k) != pb[key].get(k))
        rows.append((key, "point", "identical" if not diff else "differs", " ".join(diff)))
    ra, rb = before / "results", after / "results"
    if ra.is_dir() and rb.is_dir():
        fa = {p.relative_to(ra) for p in ra.rglob("*.nc")}
        fb = {p.relative_to(rb) for p in rb.rglob("*.nc")}
        for rel in sorted(fa | fb):
            kind = "chunk" if rel.parts[0] == "chunks" else "atlas"
            if rel not in fa or rel not in fb:
                rows.append((str(rel), kind, "missing", "before" if rel not in fa else "after"))
                continue
            diff = differences(ra / rel, rb / rel, ignore_attrs=PROVENANCE)
            rows.append((str(rel), kind, "identical" if not diff else "differs", "; ".join(diff)))
    return rows, all(r[2] == "identical" for r in rows)


def report(rows, ok, timing=None):
    OUT.mkdir(parents=True, exist_ok=True)
    with open(OUT / "bitwise.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(("item", "kind", "outcome", "differing"))
        w.writerows(rows)
    width = max(len(r[0]) for r in rows)
    for r in rows:
        print(f"{r[0]:<{width}}  {r[1]:<6} {r[2]:<9} {r[3]}")
    counts = {}
    for r in rows:
        counts.setdefault((r[1], r[2]), 0)
        counts[(r[1], r[2])] += 1
    print("\n" + ", ".join(f"{k[0]} {k[1]}: {v}" for k, v in sorted(counts.items())))
    if timing:
        print("capture wall time (s): " + ", ".join(f"{k} {v['points_s']:.0f} points + {v['workflow_s']:.0f} "
                                                    "workflow" for k, v in timing.items()))
    print("BITWISE IDENTICAL" if ok else "DIFFERENCES FOUND")


def run(args):
    with _worktree(args.before, "stickslip-bitwise-", keep=args.keep) as (work, tree):
        timing = {}
        for label, src in (("before", tree), ("after", ROOT)):
            cmd = [sys.executable, str(Path(__file__).resolve()), "capture", str(work / label), "--tree", str(src),
                   "--cores", str(args.cores), "--config", args.config] + (["--quick"] if args.quick else [])
            env = dict(os.environ, PYTHONPATH=str(src), STICKSLIP_TREE=str(src))
            subprocess.run(cmd, cwd=src, env=env, check=True)
            timing[label] = json.loads((work / label / "timing.json").read_text())
        rows, ok = compare(work / "before", work / "after")
        report(rows, ok, timing)
        return 0 if ok else 1


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("capture", help="compute the points and the default run in one tree")
    c.add_argument("out")
    c.add_argument("--tree", default=str(ROOT))
    r = sub.add_parser("run", help="capture at REF and in the working tree, and compare")
    r.add_argument("--before", required=True, help="the commit to compare with (any git revision)")
    r.add_argument("--keep", action="store_true", help="keep both captures")
    for p in (c, r):
        p.add_argument("--cores", type=int, default=2)
        p.add_argument("--config", default="config/config.yaml")
        p.add_argument("--quick", action="store_true", help="the points only")
    sp = sub.add_parser("speed", help="time the kernels at REF and in the working tree, side by side")
    sp.add_argument("--before", required=True)
    sp.add_argument("--repeats", type=int, default=5)
    sp.add_argument("--scale", type=float, default=1.0, help="multiply each case's averaging time")
    tp = sub.add_parser("time-points", help=argparse.SUPPRESS)
    tp.add_argument("out")
    tp.add_argument("--scale", type=float, default=1.0)
    k = sub.add_parser("compare", help="compare two captures")
    k.add_argument("before")
    k.add_argument("after")
    args = ap.parse_args(argv)
    if args.cmd == "capture":
        capture(args)
        return 0
    if args.cmd == "speed":
        return speed(args)
    if args.cmd == "time-points":
        time_points(args.out, args.scale)
        return 0
    if args.cmd == "compare":
        rows, ok = compare(args.before, args.after)
        report(rows, ok)
        return 0 if ok else 1
    return run(args)


if __name__ == "__main__":
    sys.exit(main())
