"""``stickslip render``: figures from an atlas (bifurcation diagram, chaos, regime and period maps)."""
import sys

from ..errors import InputError

FIGURES = ("bifurcation", "chaos_map", "regime_map", "period_map", "basin_map", "basin_fractions")


def add_parser(sub):
    p = sub.add_parser(
        "render", help="figures from an atlas: bifurcation diagram, chaos map, regime map, period map",
        description="Render figures from an atlas file (as written by 'stickslip merge'). Each figure is "
                    "written as DIR/PREFIXNAME.png and .pdf. A bifurcation diagram needs an atlas of one swept "
                    "parameter; the maps take one or two. Without --figures, every figure that applies to the "
                    "atlas is written.")
    p.add_argument("atlas", metavar="ATLAS", help="atlas file (netCDF4/HDF5)")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (created if missing)")
    p.add_argument("--figures", metavar="LIST",
                   help="comma-separated subset of " + ",".join(FIGURES) + " (default: all that apply)")
    p.add_argument("--overlay", metavar="OTHER_ATLAS",
                   help="a second atlas over the same parameter drawn on the bifurcation diagram in another "
                        "colour (e.g. follow runs over a fixed-initial-condition run)")
    p.add_argument("--coordinate", default="y2",
                   help="state plotted on the bifurcation diagram (default y2, the paper's choice)")
    p.add_argument("--sel", action="append", default=[], metavar="NAME=VALUE[,NAME=VALUE]",
                   help="a slice: the grid line nearest to these values of swept parameters (a 2-D atlas "
                        "with one of its two fixed gives 1-D figures, the sliced value in the title)")
    p.add_argument("--formats", default="png,pdf", help="comma-separated file formats (default png,pdf)")
    p.add_argument("--dpi", type=float, default=150.0, help="PNG resolution (default 150)")
    p.add_argument("--prefix", default="", help="prefix of the file names (default none)")
    return p


def _figures(text):
    if not text:
        return None
    names = [s.strip() for s in text.split(",") if s.strip()]
    for name in names:
        if name not in FIGURES:
            raise InputError("--figures", f"unknown figure {name!r}", ", ".join(FIGURES))
    return names


def run(args):
    from pathlib import Path

    import xarray as xr

    from .. import render

    wanted = _figures(args.figures)
    formats = tuple(s.strip().lower() for s in args.formats.split(",") if s.strip())
    for fmt in formats:
        if fmt not in ("png", "pdf", "svg"):
            raise InputError("--formats", f"unknown format {fmt!r}", "png, pdf, svg")
    if not (args.dpi > 0):
        raise InputError("--dpi", f"must be > 0, got {args.dpi}", "> 0")
    from ..atlas import HDF5_READ_ERRORS, check_atlas

    def open_checked(p, field):
        check_atlas(p, field)
        try:
            return xr.open_dataset(p, engine="h5netcdf")
        except HDF5_READ_ERRORS as exc:
            raise InputError(field, f"cannot read {str(p)!r} (damaged?): {' '.join(str(exc).split())[:300]}",
                             "an atlas written by stickslip merge") from None
    path = Path(args.atlas)
    ds = slice_atlas(open_checked(path, "ATLAS"), args.sel)
    overlay = open_checked(args.overlay, "--overlay") if args.overlay else None
    n_swept = len(render.swept_dims(ds))
    n_states = len(render.state_dims(ds)[0]) if "regime" in ds else 0
    names = wanted or [f for f in FIGURES if _applies(f, ds, n_swept, n_states)]
    out = Path(args.out)
    written = []
    for name in names:
        stem = out / f"{args.prefix}{name}"
        if name == "bifurcation":
            written += render.bifurcation_diagram(ds, stem, coordinate=args.coordinate, overlay=overlay,
                                                  formats=formats, dpi=args.dpi)
        elif name == "basin_fractions":
            written += render.basin_fractions(ds, stem, overlay=overlay, coordinate=args.coordinate, formats=formats,
                                              dpi=args.dpi)
        else:
            written += render.ATLAS_FIGURES[name](ds, stem, formats=formats, dpi=args.dpi)
    for p in written:
        print(f"wrote {p}", file=sys.stderr)
    if not names:
        print("stickslip render: no figure applies to this atlas", file=sys.stderr)
        return 1
    return 0


def slice_atlas(ds, items):
    """The atlas at the grid values nearest to ``items`` (NAME=VALUE strings) of its swept
    parameters; each sliced value becomes a fixed parameter of the titles."""
    import numpy as np

    from ..render import swept_dims
    from .point import _pairs
    pairs = {}
    for name, value in _pairs([i for text in items for i in text.split(",") if i.strip()], "--sel").items():
        try:
            pairs[name] = float(value)
        except ValueError:
            raise InputError("--sel", f"expected NAME=VALUE with a number, got {name}={value}", "NAME=VALUE") from None
    if not pairs:
        return ds
    swept = swept_dims(ds)
    for name in pairs:
        if name not in swept:
            raise InputError("--sel", f"{name!r} is not a swept parameter of the atlas", ", ".join(swept))
    if len(pairs) >= len(swept):
        raise InputError("--sel", f"slices every swept parameter {swept}", "at most all but one of them")
    ds = ds.sel(pairs, method="nearest")
    for name in pairs:
        ds.attrs[name] = float(np.asarray(ds[name].values))
    ds.attrs["slice"] = ", ".join(f"{name} = {ds.attrs[name]:.6g}" for name in pairs)
    return ds


def _applies(name, ds, n_swept, n_states):
    if name == "basin_map":
        return n_swept == 2 and n_states == 2 and "poincare" in ds
    if name == "basin_fractions":
        return n_states >= 1 and n_swept - n_states == 1 and "poincare" in ds
    if name == "bifurcation":
        return n_swept == 1 and "poincare" in ds
    if name == "chaos_map":
        if n_swept not in (1, 2) or not ("lambda_max" in ds or "spectrum" in ds):
            return False
        import numpy as np
        lam = ds["lambda_max"] if "lambda_max" in ds else ds["spectrum"]
        return bool(np.isfinite(lam.values).any())
    if name == "regime_map":
        return n_swept in (1, 2) and "regime" in ds
    return n_swept in (1, 2) and "period" in ds
