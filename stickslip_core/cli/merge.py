"""``stickslip merge``: chunk files into one atlas."""
import sys


def add_parser(sub):
    p = sub.add_parser("merge", help="merge chunk files into one atlas (netCDF4/HDF5)",
                       description="Merge the chunk files of `stickslip sweep` into one atlas, chunk by chunk "
                                   "(memory: one chunk). The chunks must tile the scene's grid exactly once.")
    p.add_argument("chunks", nargs="+", metavar="CHUNK", help="chunk files")
    p.add_argument("--out", required=True, metavar="ATLAS", help="atlas file to write")
    p.add_argument("--scene", metavar="SCENE",
                   help="scene whose grid the atlas covers (default: the scene stored in the first chunk)")
    return p


def run(args):
    from ..atlas import merge_chunks
    from ..scene import load_scene
    scene = load_scene(args.scene) if args.scene else None
    log = None if args.quiet else (lambda msg: print(msg, file=sys.stderr))
    out = merge_chunks(args.chunks, args.out, scene=scene, log=log)
    print(f"wrote {out} from {len(args.chunks)} chunk(s)", file=sys.stderr)
    return 0
