"""``stickslip sweep``: one chunk of a scene, run under ``mpiexec -n R`` (or as one process)."""
import json
import logging
import sys

from ..errors import InputError


def add_parser(sub):
    p = sub.add_parser("sweep", help="compute one chunk of a scene's grid (under mpiexec) into a chunk file",
                       description="Compute chunk K of N of a scene's grid on the MPI ranks of this launch "
                                   "(mpiexec -n R stickslip sweep ..., or one process without mpiexec) and write "
                                   "it as one chunk file; `stickslip merge` joins chunks into an atlas.")
    p.add_argument("scene", metavar="SCENE", help="scene file (YAML; see stickslip_core/schemas/scene.schema.yaml), or the name of a "
                        "scene shipped with the package: tiny_map (a 5 x 5 map, about a second)")
    p.add_argument("--chunk", default="0/1", metavar="K/N",
                   help="which slice of the grid: chunk K of N, K in 0..N-1 (default 0/1, the whole grid)")
    p.add_argument("--out", metavar="FILE", help="chunk file to write (netCDF4/HDF5)")
    p.add_argument("--key", action="store_true",
                   help="print the chunk's content key (a hash of its points and settings) and exit")
    p.add_argument("--schedule", default="counter", choices=("counter", "cyclic"),
                   help="counter: dynamic self-scheduling from a one-sided MPI counter (default); "
                        "cyclic: unit u on rank u mod R")
    p.add_argument("--progress", default="auto", choices=("auto", "bar", "log", "none"),
                   help="rank 0's progress: a bar on a terminal, else log lines (default auto)")
    p.add_argument("--log-every", type=float, default=30.0, metavar="S",
                   help="seconds between progress log lines (default 30)")
    p.add_argument("--expect-ranks", type=int, metavar="R",
                   help="fail unless the MPI world has exactly R ranks")
    p.add_argument("--stats", metavar="FILE",
                   help="write the chunk's timings (per rank compute, CPU and idle time, gather, write) as JSON")
    return p


def parse_chunk(text):
    k, slash, n = str(text).partition("/")
    try:
        k, n = int(k), int(n)
    except ValueError:
        raise InputError("--chunk", f"expected K/N, got {text!r}", "K/N with 0 <= K < N") from None
    if not slash or n < 1 or not 0 <= k < n:
        raise InputError("--chunk", f"expected K/N with 0 <= K < N, got {text!r}", "K/N with 0 <= K < N")
    return k, n


def run(args):
    from ..scene import load_scene
    from ..sweep import LaunchError, run_chunk
    scene = load_scene(args.scene)
    k, n = parse_chunk(args.chunk)
    if not args.verbose:            # the chunk's own progress (--progress) speaks for its points
        logging.getLogger("stickslip_core.orbit").setLevel(logging.WARNING)
    if args.key:
        print(scene.chunk_key(k, n))
        return 0
    if not args.out:
        raise InputError("--out", "missing", "the chunk file to write")
    try:
        stats = run_chunk(scene, k, n, args.out, schedule=args.schedule, progress=args.progress,
                          log_every=args.log_every, expect_ranks=args.expect_ranks)
    except LaunchError as exc:
        print(f"stickslip sweep: error: {exc}", file=sys.stderr)
        return 3
    if stats is not None:
        if args.stats:
            with open(args.stats, "w") as fh:
                json.dump(stats, fh, indent=1)
        busy = sum(stats["compute_s"])
        wall = stats["wall_s"] * stats["mpi_size"]
        print(f"wrote {stats['out']}: {stats['n_points']} points of {scene.name} (chunk {k}/{n}) on "
              f"{stats['mpi_size']} rank(s) in {stats['wall_s']:.2f} s; compute {100 * busy / wall if wall else 0:.0f}% "
              f"of rank time; {stats['n_failed']} point(s) not ok", file=sys.stderr)
    return 0
