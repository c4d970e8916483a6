"""``stickslip explore``: serve atlases to a web browser on this machine (loopback only, a token
in the URL) to hover, click and recompute cells and to write finer scenes over a box."""
import sys

from ..errors import InputError


def add_parser(sub):
    p = sub.add_parser(
        "explore", help="explore atlases in a web browser: hover, click a cell to recompute it, box a finer scene",
        description="Start a local web server on 127.0.0.1 over the atlases named and print its URL (with a "
                    "random token that every request must carry). The page shows each atlas's maps (lambda1, "
                    "regime, period, status; the bifurcation diagram of a one-parameter atlas); hovering reads "
                    "a cell, clicking shows its stored Poincare set and exponents and recomputes it from the "
                    "stored scene (saying whether the result is bitwise the stored one), dragging a box writes "
                    "a finer scene over it into --scenes (and, on request, computes it). Two atlases over the "
                    "same grid get a map of the cells in which they differ. Ctrl-C stops the server.")
    p.add_argument("atlases", nargs="+", metavar="ATLAS", help="atlas files (as written by 'stickslip merge')")
    p.add_argument("--branches", nargs="+", default=[], metavar="BRANCH",
                   help="branch files of 'stickslip continue' drawn over the bifurcation diagram of the "
                        "one-parameter atlas of the same system and parameter (stable solid, unstable dashed)")
    p.add_argument("--port", type=int, default=0, help="port on 127.0.0.1 (default: a free one)")
    p.add_argument("--scenes", default="explore-scenes", metavar="DIR",
                   help="the only directory the server writes to: box scenes, their atlases, the recomputed "
                        "cells' figures (default ./explore-scenes)")
    p.add_argument("--workers", type=int, default=1,
                   help="recomputations and box sweeps running at once, each in its own process (default 1)")
    p.add_argument("--log-requests", action="store_true", help="log every request (default: refusals and errors)")
    p.add_argument("--no-browser", action="store_true", help="print the URL only; do not open a browser")
    return p


def run(args):
    if not 0 <= args.port <= 65535:
        raise InputError("--port", f"{args.port}", "0 (a free port) or 1..65535")
    if not 1 <= args.workers <= 64:
        raise InputError("--workers", f"{args.workers}", "1..64")
    from ..explore.server import Explorer
    try:
        explorer = Explorer(args.atlases, args.scenes, workers=args.workers, port=args.port,
                            verbose=args.log_requests, branches=args.branches)
    except OSError as exc:
        if exc.filename is None:        # the port, not a file
            raise InputError("--port", f"{args.port}: {exc.strerror}", "a free port, or 0") from None
        raise
    print(f"stickslip explore: serving {len(explorer.views)} atlas(es) at\n    {explorer.url}\n"
          f"(127.0.0.1 only; the token in the URL is needed; Ctrl-C stops)", file=sys.stderr, flush=True)
    # the URL is printed, not logged: -q must not hide the one thing the user needs
    if not args.no_browser:
        import webbrowser
        webbrowser.open(explorer.url)
    try:
        explorer.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        explorer.close()
    return 0
