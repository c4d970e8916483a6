"""``stickslip info``: summary of an atlas."""
import json


def add_parser(sub):
    p = sub.add_parser("info", help="summary of an atlas: grid, regimes, failed points, cost",
                       description="Print an atlas's grid, the counts per regime (per branch), the points that "
                                   "failed with their reasons and the distribution of the cost per point.")
    p.add_argument("atlas", metavar="ATLAS", help="atlas file")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("--all", action="store_true", help="list every failed point (default: the first 20)")
    return p


def run(args):
    from ..atlas import format_summary, open_atlas, summary
    from ..errors import InputError
    try:
        ds = open_atlas(args.atlas)
    except (OSError, ValueError) as exc:
        raise InputError("ATLAS", f"cannot open {args.atlas!r}: {exc}", "an atlas written by stickslip merge") \
            from None
    with ds:
        s = summary(ds)
    if args.json:
        print(json.dumps(s))
    else:
        print(format_summary(s, max_failed=None if args.all else 20))
    return 0
