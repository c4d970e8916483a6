"""Work counter benchmark (not a timed test): the sweep's hand-written one-sided counter
(sweep.SharedCounter: one RMA window, Lock_all, Fetch_and_op + Flush) against mpi4py's
mpi4py.util.sync.Counter (one window per counter, a lock per draw), both on 2 ranks.

    .venv/bin/python benchmarks/counter.py              # ~20 s: 2 ranks, 3 rounds of 20000 draws
    .venv/bin/python benchmarks/counter.py --draws 2000 --rounds 1

Semantics first: in each round every rank draws units until the counter passes the total, as
the sweep's scheduler does (sweep._draws); the units drawn over all ranks must be 0..N-1, each
once, for either counter. Then the cost: wall time per draw on each rank, the slower rank's,
the median over the rounds. The counters alternate within a run, so both see the same load.
Prints a table and writes benchmarks/out/counter.csv.
"""
import argparse
import csv
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "benchmarks" / "out"
BIN = Path(sys.executable).parent
sys.path.insert(0, str(ROOT))

from stickslip_core.formatting import plain_text  # noqa: E402


class SyncCounter:
    """mpi4py.util.sync.Counter behind the interface of sweep.SharedCounter (slots, fetch_add,
    read, close): one Counter per slot; a read is a draw of 0."""

    def __init__(self, mcomm, n_slots=2):
        from mpi4py.util.sync import Counter
        self.counters = [Counter(0, comm=mcomm.comm, typecode="q") for _ in range(n_slots)]

    def fetch_add(self, slot, value=1):
        return int(self.counters[slot].next(value))

    def read(self, slot):
        return int(self.counters[slot].next(0))

    def close(self):
        for c in self.counters:
            c.free()


def worker(draws, rounds):
    from mpi4py import MPI
    from stickslip_core.sweep import MPIComm, SharedCounter, _draws
    mcomm = MPIComm(MPI.COMM_WORLD)
    kinds = {"sweep.SharedCounter": SharedCounter, "mpi4py.util.sync.Counter": SyncCounter}
    rows = []
    for r in range(rounds):
        for name, cls in kinds.items():
            counter = cls(mcomm)
            mcomm.comm.Barrier()
            t = time.perf_counter()
            mine = list(_draws("counter", counter, mcomm.rank, mcomm.size, draws))
            dt = time.perf_counter() - t
            counter.fetch_add(1, len(mine))                 # the second slot: points done
            mcomm.comm.Barrier()
            total = counter.read(1)
            counter.close()
            got = mcomm.comm.gather((mine, dt), root=0)
            if mcomm.rank == 0:
                units = sorted(u for g in got for u in g[0])
                rows.append(dict(counter=name, round=r, ranks=mcomm.size, draws=draws,
                                 exact_cover=units == list(range(draws)) and total == draws,
                                 per_rank=" ".join(str(len(g[0])) for g in got),
                                 us_per_draw=max(g[1] / max(1, len(g[0]) + 1) for g in got) * 1e6))
    if mcomm.rank == 0:
        print(json.dumps(rows))


def main(argv=None):
    ap = argparse.ArgumentParser(prog="stickslip bench counter", description=plain_text(__doc__.split("\n\n")[0]))
    ap.add_argument("--draws", type=int, default=20000, help="units per round (default 20000)")
    ap.add_argument("--rounds", type=int, default=3, help="rounds, each counter once per round (default 3)")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        return worker(args.draws, args.rounds)
    OUT.mkdir(parents=True, exist_ok=True)
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")
    cmd = [str(BIN / "mpiexec"), "-n", "2", sys.executable, str(Path(__file__).resolve()), "--worker",
           "--draws", str(args.draws), "--rounds", str(args.rounds)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600,
                          env=dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])))
    if proc.returncode:
        raise SystemExit(proc.stderr[-3000:])
    rows = json.loads(proc.stdout.strip().splitlines()[-1])
    print(f"\n{'counter':>26} {'ranks':>5} {'draws':>6} {'exact cover':>11} {'median us/draw':>14} "
          f"{'min':>7} {'max':>7}  per rank (last round)")
    for name in dict.fromkeys(r["counter"] for r in rows):
        mine = [r for r in rows if r["counter"] == name]
        us = [r["us_per_draw"] for r in mine]
        print(f"{name:>26} {mine[0]['ranks']:>5} {mine[0]['draws']:>6} {str(all(r['exact_cover'] for r in mine)):>11} "
              f"{statistics.median(us):>14.2f} {min(us):>7.2f} {max(us):>7.2f}  {mine[-1]['per_rank']}")
    with open(OUT / "counter.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"\nCSV in {OUT}/counter.csv")


if __name__ == "__main__":
    main()
