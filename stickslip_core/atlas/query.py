"""Reading atlases: the check that a file is one, the dataset with decoded flags, a point's
Poincare set, the model's name, the summary and its text, and bitwise differences of two files.
"""
import json
from pathlib import Path

import numpy as np

from ..catalogue import STATUS, TIMING_VARIABLES
from ..errors import InputError
from ..regimes import REGIMES
from ..scene import CHUNK_FORMAT
from .attributes import VOLATILE_ATTRS
from .storage import HDF5_READ_ERRORS, decode_strings, is_lock_error, one_line

ATLAS_VARIABLES = ("regime", "status", "message", "n_steps", "wall_s")


def check_atlas(path, field="ATLAS"):
    """Raise ``InputError`` (naming ``field``) unless ``path`` is an atlas of ``stickslip merge``:
    an HDF5 file with the package's provenance, a scene and the variables every atlas has. A chunk
    file, another netCDF/HDF5 file, a text or an empty file are refused by name. Returns the
    file's global attributes."""
    import h5netcdf
    path = Path(path)
    allowed = "an atlas written by stickslip merge"
    if not path.is_file():
        raise InputError(field, f"no such file: {str(path)!r}", allowed)
    try:
        with h5netcdf.File(path, "r") as f:
            attrs, names = dict(f.attrs), set(f.variables)
    except HDF5_READ_ERRORS as exc:
        if is_lock_error(exc):
            raise OSError(exc.errno, exc.strerror or one_line(exc), str(path)) from None
        raise InputError(field, f"{str(path)!r} is not a netCDF4/HDF5 file ({one_line(exc)})", allowed) from None
    if attrs.get("format") == CHUNK_FORMAT:
        raise InputError(field, f"{str(path)!r} is a chunk file, not an atlas",
                         "an atlas: stickslip merge CHUNK... --out ATLAS makes one")
    missing = [v for v in ATLAS_VARIABLES if v not in names]
    if missing or not str(attrs.get("source", "")).startswith("stickslip") or "scene" not in attrs:
        why = f"no variable {missing[0]!r}" if missing else "no stickslip source and scene attributes"
        raise InputError(field, f"{str(path)!r} is not a stickslip atlas ({why})", allowed)
    return attrs


def open_atlas(path, decode=True):
    """The atlas as an ``xarray.Dataset`` (engine h5netcdf, lazily loaded).

    With ``decode`` the flags become strings: ``regime`` (e.g. "chaotic") and ``status``
    (e.g. "ok"); the integer codes stay as ``regime_code`` and ``status_code`` with their CF
    flag attributes. ``transversally_unstable`` is boolean."""
    import xarray as xr
    ds = xr.open_dataset(path, engine="h5netcdf")
    if decode:
        for name, labels in (("regime", REGIMES), ("status", STATUS)):
            if name in ds:
                codes = ds[name]
                table = np.array(labels)
                decoded = xr.DataArray(table[codes.values.astype(np.int64)], dims=codes.dims,
                                       attrs={"long_name": codes.attrs.get("long_name", name),
                                              "comment": f"decoded from {name}_code"})
                ds = ds.rename({name: f"{name}_code"})
                ds[name] = decoded
    return ds


def poincare_points(ds, method="nearest", **coords):
    """The stored Poincare points of one grid point, selected by coordinates (``method`` as in
    ``Dataset.sel``; ``branch`` must be given for a follow-both atlas): a DataArray
    (crossing, state) without the NaN padding, with ``poincare_t`` as a coordinate."""
    if "poincare" not in ds:
        raise InputError("poincare", "this atlas stores no Poincare points", "a scene whose needs list poincare")
    exact = {k: v for k, v in coords.items() if k == "branch"}
    near = {k: v for k, v in coords.items() if k != "branch"}
    sel = ds[["poincare", "poincare_t"]]
    if exact:
        sel = sel.sel(exact)
    if near:
        sel = sel.sel(near, method=method)
    extra = [d for d in sel.poincare.dims if d not in ("crossing", "state")]
    if extra:
        raise InputError(extra[0], "not selected: give it to pick one grid point", ", ".join(map(str, extra)))
    p = sel.poincare.assign_coords(t=("crossing", sel.poincare_t.values))
    return p.dropna("crossing", how="all")


def model_name(ds):
    """How an atlas's friction is modelled, for titles and summaries: "dry friction (exact)" or
    "smoothed, eps = ..." (other systems: their name)."""
    system = ds.attrs.get("system", "")
    if system == "stickslip_exact":
        return "dry friction (exact)"
    if system == "stickslip":
        if "eps" in ds.coords:
            return "smoothed, eps swept"
        eps = ds.attrs.get("eps")
        return f"smoothed, eps = {float(eps):g}" if eps is not None else "smoothed"
    return system


def summary(ds):
    """Summary of an atlas (from ``open_atlas``): grid, counts per regime (per branch), failed
    points with their reasons, the cost distribution. A dict of plain Python values."""
    grid_dims = [d for d in ds.regime.dims]
    out = {"title": ds.attrs.get("title", ""), "source": ds.attrs.get("source", ""),
           "system": ds.attrs.get("system", ""), "mode": ds.attrs.get("mode", ""),
           "date_created": ds.attrs.get("date_created", ""), "n_points": int(ds.regime.size), "grid": {},
           "model": model_name(ds)}
    for d in grid_dims:
        c = ds[d].values
        if d == "branch":
            out["grid"][d] = {"size": int(c.size), "values": [str(x) for x in c]}
        else:
            out["grid"][d] = {"size": int(c.size), "min": float(c.min()), "max": float(c.max())}
    regimes = ds.regime.values
    if "branch" in grid_dims:
        out["regimes"] = {str(b): _counts(ds.regime.sel(branch=b).values) for b in ds.branch.values}
    else:
        out["regimes"] = {"all": _counts(regimes)}
    out["status"] = _counts(ds.status.values)
    bad = np.argwhere(ds.status.values != "ok")
    failed = []
    for i in bad:
        where = {d: (str(ds[d].values[j]) if d == "branch" else float(ds[d].values[j])) for d, j in zip(grid_dims, i)}
        failed.append({"point": where, "status": str(ds.status.values[tuple(i)]),
                       "message": str(ds.message.values[tuple(i)])})
    out["failed"] = failed
    try:
        st = json.loads(ds.attrs.get("settings", "{}"))
    except ValueError:
        st = {}
    if "confidence" in st:
        out["regime_rule"] = {k: st[k] for k in ("confidence", "lambda_floor", "time", "max_time", "n_batches")}
    if "averaged_time" in ds:
        a = np.asarray(ds.averaged_time.values, float).ravel()
        a = a[np.isfinite(a)]
        if a.size:
            out["averaged_time"] = {"min": float(a.min()), "median": float(np.median(a)), "max": float(a.max())}
    w = np.asarray(ds.wall_s.values, float).ravel()
    s = np.asarray(ds.n_steps.values, float).ravel()
    cost = {}
    for name, a in (("wall_s", w), ("n_steps", s)):
        a = a[np.isfinite(a)]
        if a.size:
            top = np.sort(a)[::-1]
            k1 = max(1, int(np.ceil(0.01 * a.size)))
            cost[name] = {"total": float(a.sum()), "min": float(a.min()), "median": float(np.median(a)),
                          "p90": float(np.percentile(a, 90)), "p99": float(np.percentile(a, 99)),
                          "max": float(a.max()),
                          "top1pct_share": float(top[:k1].sum() / a.sum()) if a.sum() > 0 else 0.0}
    if w.size and np.any(np.isfinite(w)):
        j = np.unravel_index(int(np.nanargmax(ds.wall_s.values)), ds.wall_s.shape)
        cost["costliest_point"] = {d: (str(ds[d].values[k]) if d == "branch" else float(ds[d].values[k]))
                                   for d, k in zip(grid_dims, j)}
    out["cost"] = cost
    return out


def _counts(a):
    names, counts = np.unique(np.asarray(a).astype(str).ravel(), return_counts=True)
    return {str(n): int(c) for n, c in zip(names, counts)}


def format_summary(s, max_failed=20):
    """Plain-text rendering of ``summary``."""
    lines = [f"{s['title']}  ({s['source']}, system {s['system']}, mode {s['mode']}, made {s['date_created']})"]
    if s.get("model") and s["model"] != s["system"]:
        lines.append(f"model: {s['model']}")
    grid = "  x  ".join(f"{d} {g['size']}" for d, g in s["grid"].items())
    lines.append(f"grid: {grid} = {s['n_points']} points")
    for d, g in s["grid"].items():
        if "min" in g:
            lines.append(f"  {d}: {g['size']} values in [{g['min']:.6g}, {g['max']:.6g}]")
        else:
            lines.append(f"  {d}: {', '.join(g['values'])}")
    cols = list(s["regimes"])
    names = sorted({n for c in s["regimes"].values() for n in c}, key=lambda n: REGIMES.index(n)
                   if n in REGIMES else 99)
    lines.append(f"{'regimes':<18}" + "".join(f"{c:>10}" for c in cols))
    for n in names:
        lines.append(f"  {n:<16}" + "".join(f"{s['regimes'][c].get(n, 0):>10}" for c in cols))
    if "regime_rule" in s:
        r = s["regime_rule"]
        top = max(r["time"], r["max_time"])
        lines.append(f"regimes decided at confidence {r['confidence']:g} (lambda floor {r['lambda_floor']:g}, "
                     f"{r['n_batches']} batches), averaging {r['time']:g}" + (f"..{top:g}" if top > r["time"] else ""))
    if "averaged_time" in s:
        a = s["averaged_time"]
        lines.append(f"averaged time: min {a['min']:.4g}, median {a['median']:.4g}, max {a['max']:.4g}")
    lines.append("status: " + ", ".join(f"{k} {v}" for k, v in sorted(s["status"].items(), key=lambda kv:
                                                                         STATUS.index(kv[0]) if kv[0] in STATUS else 99)))
    if s["failed"]:
        lines.append(f"failed points ({len(s['failed'])}):")
        for f in s["failed"][:max_failed]:   # max_failed None: all
            where = ", ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}" for k, v in f["point"].items())
            lines.append(f"  {where}: {f['status']}: {f['message']}")
        if max_failed is not None and len(s["failed"]) > max_failed:
            lines.append(f"  ... and {len(s['failed']) - max_failed} more (--all lists them)")
    for name, c in s["cost"].items():
        if name == "costliest_point":
            where = ", ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}" for k, v in c.items())
            lines.append(f"  costliest point: {where}")
            continue
        fmt = "{:.3g}".format
        lines.append(f"cost {name}: total {fmt(c['total'])}, min {fmt(c['min'])}, median {fmt(c['median'])}, "
                     f"p90 {fmt(c['p90'])}, p99 {fmt(c['p99'])}, max {fmt(c['max'])}; "
                     f"top 1% of points: {100 * c['top1pct_share']:.0f}% of the total")
    return "\n".join(lines)


def differences(path_a, path_b, ignore_variables=TIMING_VARIABLES, ignore_attrs=VOLATILE_ATTRS):
    """Differences between two atlases (or two chunk files), bitwise: every variable's bytes,
    dimensions and attributes, and the global attributes, except timing variables and the
    attributes that record how and when the file was made. Returns a list of strings (empty:
    identical)."""
    import h5netcdf
    out = []
    with h5netcdf.File(path_a, "r") as a, h5netcdf.File(path_b, "r") as b:
        da = {k: d.size for k, d in a.dimensions.items()}
        db = {k: d.size for k, d in b.dimensions.items()}
        if da != db:
            out.append(f"dimensions {da} != {db}")
        for key in sorted(set(a.attrs) | set(b.attrs)):
            if key in ignore_attrs:
                continue
            if key not in a.attrs or key not in b.attrs:
                out.append(f"attribute {key} only in one file")
            elif not _same(a.attrs[key], b.attrs[key]):
                out.append(f"attribute {key}: {a.attrs[key]!r} != {b.attrs[key]!r}")
        for name in sorted(set(a.variables) | set(b.variables)):
            if name in ignore_variables:
                continue
            if name not in a.variables or name not in b.variables:
                out.append(f"variable {name} only in one file")
                continue
            va, vb = a.variables[name], b.variables[name]
            if va.dimensions != vb.dimensions or va.dtype != vb.dtype:
                out.append(f"variable {name}: dims/dtype {va.dimensions} {va.dtype} != {vb.dimensions} {vb.dtype}")
                continue
            x, y = va[...], vb[...]
            if x.dtype == object:
                if not np.array_equal(decode_strings(x), decode_strings(y)):
                    out.append(f"variable {name}: values differ")
            elif np.ascontiguousarray(x).tobytes() != np.ascontiguousarray(y).tobytes():
                out.append(f"variable {name}: values differ (bitwise)")
            for key in sorted(set(va.attrs) | set(vb.attrs)):
                if not (key in va.attrs and key in vb.attrs and _same(va.attrs[key], vb.attrs[key])):
                    out.append(f"variable {name}: attribute {key} differs")
    return out


def _same(x, y):
    """Attribute values equal, a NaN (a float variable's _FillValue) equal to a NaN."""
    x, y = np.asarray(x), np.asarray(y)
    if x.dtype.kind in "fc" and y.dtype.kind in "fc":
        return x.shape == y.shape and np.array_equal(x, y, equal_nan=True)
    return x.shape == y.shape and bool(np.all(x == y))
