"""An atlas as the explorer's page sees it: its maps as arrays with their colour keys, one cell's
stored results, the inputs that recompute a cell, the comparison of a recomputed cell with the
stored one, and the finer scene over a box of a map.

A cell is recomputed from what the atlas stores: the scene (its settings), the cell's
parameters and ``x_start``, the state the sweep started that point from (in mode follow, the
previous point's final state). ``point.compute_point`` on those is the computation the sweep
made, so the record it gives is the stored one bit for bit; ``compare_record`` says so, or
names each variable that differs and by how much.
"""
import hashlib
import json
import math
import re
import threading
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.colors import to_hex

from ..atlas import check_atlas, model_name, open_atlas
from ..catalogue import STATUS, TIMING_VARIABLES, Catalogue
from ..compare import AGREEMENT, agreement
from ..errors import InputError
from ..regimes import REGIMES
from ..attractors import basins_dataset
from ..render import (REGIME_COLOURS, attractor_colours, attractor_label, chaos_norm, fixed_params, lambda1,
                      poincare_pair, state_dims, swept_dims)
from ..scene import MAX_AXIS_POINTS, Scene

LAYERS = ("lambda1", "regime", "period", "status", "basin")
MAX_BOX_POINTS = 1_000_000          # cells of a box scene (a 1000 x 1000 grid)
MAX_CELL_POINTS = 4096              # Poincare points of one cell sent to the page
STATUS_COLOURS = {"ok": "#31a354", "escaped": "#7f7f7f", "error": "#000000"}
AGREEMENT_COLOURS = {"agree": "#f0f0f0", "regime": "#d62728", "period": "#ff9896", "lambda1": "#1f77b4",
                     "not_comparable": "#7f7f7f", "lambda1_unresolved": "#9edae5"}
PERIOD_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#bcbd22",
                  "#17becf", "#aec7e8", "#ffbb78", "#98df8a")


def diverging_lut(n=256):
    """The chaos map's colours (matplotlib's RdBu_r, as ``render.make_chaos_map``) as n hex strings."""
    cmap = matplotlib.colormaps["RdBu_r"]
    return [to_hex(cmap(i / (n - 1))) for i in range(n)]


def _finite(v):
    """A float for JSON: None for NaN and infinities (JSON has neither)."""
    v = float(v)
    return v if math.isfinite(v) else None


def _floats(a):
    return [_finite(v) for v in np.ravel(np.asarray(a, float))]


class AtlasView:
    """One atlas named on the command line, under the key the page uses for it (``a0``, ``a1``,
    ...): the page never names a file, only a key the server made."""

    def __init__(self, path, key, field="ATLAS"):
        self.path = Path(path).resolve()
        self.key = key
        check_atlas(self.path, field)
        self._lock = threading.Lock()        # one HDF5 read at a time (h5py serialises them anyway)
        self.ds = open_atlas(self.path)
        self.scene = Scene.from_text(str(self.ds.attrs["scene"]))
        self.catalogue = Catalogue(self.scene)
        self.swept = swept_dims(self.ds)
        if len(self.swept) not in (1, 2):
            raise InputError(field, f"{self.path.name} sweeps {len(self.swept)} dimensions {self.swept}",
                             "an atlas over one or two swept dimensions")
        self.branches = [str(b) for b in self.ds.branch.values] if "branch" in self.ds.dims else []
        self.shape = tuple(int(self.ds.sizes[d]) for d in self.swept)
        self._layers = {}

    @property
    def label(self):
        return f"{self.path.parent.name}/{self.path.name}" if self.path.parent.name else self.path.name

    def close(self):
        self.ds.close()

    # -- what the page draws

    def meta(self):
        """The atlas's description for the page: grid, branches, layers, colour keys."""
        axes = {a.name: a for a in self.scene.axes}
        swept = []
        for d in self.swept:
            a = axes.get(d)
            swept.append({"name": d, "values": _floats(self.ds[d].values),
                          "log": bool(a is not None and "logspace" in a.spec),
                          "kind": a.kind if a is not None else "param"})
        names = list(self.scene.system.state_names)
        section = self.scene.settings.section or self.scene.system.default_section
        sec_name = section.split("=")[0].strip()
        # a planar flow's section is a line: its points are drawn in the plane itself
        pair = poincare_pair(names, names.index(sec_name)) if sec_name in names and len(names) >= 3 else (0, 1)
        return {
            "key": self.key, "label": self.label, "title": self.scene.title, "scene": self.scene.name,
            "system": self.scene.system.name, "model": model_name(self.ds), "swept": swept,
            "branches": self.branches, "layers": self.layers,
            "fixed": {k: _finite(v) for k, v in fixed_params(self.ds, exclude=self.swept).items()
                      if not (k == "eps" and self.scene.system.exact)},     # dry friction ignores eps
            "state_names": names, "section": section, "poincare_pair": list(pair),
            "has_poincare": "poincare" in self.ds, "n_cells": int(np.prod(self.shape)) * max(1, len(self.branches)),
            "mode": self.scene.mode,
        }

    @property
    def layers(self):
        """The layers this atlas has, in ``LAYERS`` order."""
        return [n for n in LAYERS if self._has(n)]

    def _has(self, name):
        if name == "basin":         # a basin map: two swept initial states and their section sets
            return len(self.swept) == 2 and not self.branches and "poincare" in self.ds and \
                len(state_dims(self.ds)[0]) == 2
        if name == "lambda1":
            return "lambda_max" in self.ds or "spectrum" in self.ds
        return name in self.ds

    def layer(self, name, branch=None):
        """(values, key): the layer as float32 over (y, x) for a 2-D atlas ((x,) for 1-D), NaN where
        there is no value, and its colour key (``kind`` "diverging" with vmin, vmax and the colours,
        or "categories" with a name and colour per code)."""
        if name not in LAYERS or not self._has(name):
            raise InputError("layer", f"unknown or absent layer {name!r}", ", ".join(self.layers))
        branch = self._branch(branch)
        cache = (name, branch)
        if cache not in self._layers:
            with self._lock:
                self._layers[cache] = self._compute_layer(name, branch)
        return self._layers[cache]

    def _grid(self, da, branch):
        if branch is not None:
            da = da.sel(branch=branch)
        if len(self.swept) == 2:
            da = da.transpose(self.swept[1], self.swept[0])
        return np.asarray(da.values)

    def _compute_layer(self, name, branch):
        ds = self.ds
        if name == "lambda1":
            v = self._grid(lambda1(ds), branch).astype(np.float32)
            norm = chaos_norm(v)
            return v, {"kind": "diverging", "vmin": float(norm.vmin), "vmax": float(norm.vmax), "vcenter": 0.0,
                       "colours": diverging_lut(), "label": "lambda1"}
        if name == "regime":
            v = self._grid(ds["regime_code"], branch).astype(np.float32)
            return v, {"kind": "categories", "names": list(REGIMES),
                       "colours": [REGIME_COLOURS.get(r, "#cccccc") for r in REGIMES], "label": "regime"}
        if name == "status":
            v = self._grid(ds["status_code"], branch).astype(np.float32)
            return v, {"kind": "categories", "names": list(STATUS),
                       "colours": [STATUS_COLOURS.get(s, "#e41a1c") for s in STATUS], "label": "status"}
        if name == "basin":
            with open_atlas(self.path, decode=False) as raw:
                b = basins_dataset(raw.load())
            v = self._grid(b.attractor_id, None).astype(np.float32)
            v[v < 0] = np.nan
            m = b.sizes["attractor"]
            return v, {"kind": "categories", "label": "basin",
                       "names": [attractor_label(b, j, float(b.fraction.values[j]), float(b.fraction_error.values[j]))
                                 for j in range(m)],
                       "colours": [to_hex(c) for c in attractor_colours(b)]}
        v = self._grid(ds["period"], branch).astype(np.float32)
        top = int(np.nanmax(v)) if np.isfinite(v).any() else 0
        names = ["not periodic"] + [str(k) for k in range(1, top + 1)]
        colours = ["#d9d9d9"] + [PERIOD_COLOURS[(k - 1) % len(PERIOD_COLOURS)] for k in range(1, top + 1)]
        return v, {"kind": "categories", "names": names, "colours": colours, "label": "period"}

    def stderr(self, branch=None):
        """lambda1's standard error over the grid (float32, as ``layer``), or None."""
        name = "lambda_max_stderr" if "lambda_max_stderr" in self.ds else None
        if name is None and "spectrum_stderr" in self.ds:
            name = "spectrum_stderr"
        if name is None:
            return None
        with self._lock:
            da = self.ds[name] if name == "lambda_max_stderr" else self.ds[name].isel(exponent=0)
            return self._grid(da, self._branch(branch)).astype(np.float32)

    def bifurcation(self, coordinate, branch=None):
        """A 1-D atlas's stored section points: (x, y) float32 arrays of every finite point of
        state ``coordinate`` at each value of the swept parameter."""
        if len(self.swept) != 1 or "poincare" not in self.ds:
            raise InputError("coordinate", "a bifurcation diagram needs a 1-D atlas with Poincare sets",
                             "a one-parameter atlas whose scene needs poincare")
        names = list(self.scene.system.state_names)
        if coordinate not in names:
            raise InputError("coordinate", f"unknown state {coordinate!r}", ", ".join(names))
        branch = self._branch(branch)
        with self._lock:
            da = self.ds["poincare"].isel(state=names.index(coordinate))
            if branch is not None:
                da = da.sel(branch=branch)
            y = np.asarray(da.transpose(self.swept[0], "crossing").values, np.float32)
        x = np.broadcast_to(np.asarray(self.ds[self.swept[0]].values, np.float32)[:, None], y.shape)
        ok = np.isfinite(y)
        return x[ok], y[ok]

    def _branch(self, branch):
        if not self.branches:
            return None
        if branch in (None, ""):
            return self.branches[0]
        if branch not in self.branches:
            raise InputError("branch", f"unknown branch {branch!r}", ", ".join(self.branches))
        return branch

    # -- one cell

    def index_of(self, index):
        """A cell's grid index, checked: a list of one integer per swept dimension."""
        if not isinstance(index, (list, tuple)) or len(index) != len(self.swept):
            raise InputError("index", f"needs {len(self.swept)} integers ({', '.join(self.swept)})",
                             f"a list of {len(self.swept)} integers")
        out = []
        for d, i, n in zip(self.swept, index, self.shape):
            if not isinstance(i, int) or isinstance(i, bool) or not 0 <= i < n:
                raise InputError("index", f"{d}: {i!r} is not a grid index", f"an integer 0..{n - 1}")
            out.append(i)
        return tuple(out)

    def nearest(self, at):
        """The grid index nearest to ``at`` ({swept name: value}; every swept name, nothing else)."""
        if set(at) != set(self.swept):
            raise InputError("--at", f"names {sorted(at)} do not match the atlas's swept {self.swept}",
                             ",".join(f"{d}=VALUE" for d in self.swept))
        return tuple(int(np.argmin(np.abs(np.asarray(self.ds[d].values, float) - float(at[d]))))
                     for d in self.swept)

    def _cell(self, index, branch):
        sel = dict(zip(self.swept, self.index_of(index)))
        cell = self.ds.isel(sel)
        branch = self._branch(branch)
        return (cell.sel(branch=branch) if branch is not None else cell), branch

    def cell(self, index, branch=None):
        """The stored results of one cell, as JSON-ready values."""
        with self._lock:
            cell, branch = self._cell(index, branch)
            out = {"key": self.key, "index": list(self.index_of(index)), "branch": branch,
                   "params": self.cell_params(cell), "regime": str(cell.regime.values),
                   "status": str(cell.status.values), "message": str(cell.message.values),
                   "period": int(cell.period.values), "n_crossings": int(cell.n_crossings.values),
                   "x_start": _floats(cell.x_start.values), "x_final": _floats(cell.x_final.values),
                   "wall_s": _finite(cell.wall_s.values), "n_steps": int(cell.n_steps.values),
                   "cycle_time": _finite(cell.cycle_time.values), "floquet": _floats(cell.floquet.values)}
            for name in ("lambda_max", "lambda_max_stderr", "kaplan_yorke", "divergence_mean"):
                if name in cell:
                    out[name] = _finite(cell[name].values)
            for name in ("spectrum", "spectrum_stderr", "stick_fraction"):
                if name in cell:
                    out[name] = _floats(cell[name].values)
            if "poincare" in cell:
                p = np.asarray(cell.poincare.values, float)
                ok = np.isfinite(p).all(axis=1)
                t = np.asarray(cell.poincare_t.values, float)[ok]
                p = p[ok][:MAX_CELL_POINTS]
                out["poincare"] = [_floats(row) for row in p]
                out["poincare_t"] = [_finite(t[0]), _finite(t[-1])] if t.size else []
        return out

    def cell_params(self, cell):
        params = dict(self.scene.params)
        for d in self.swept:
            if d in params:
                params[d] = float(cell[d].values)
        return params

    def recompute_inputs(self, index, branch=None):
        """(params, x_start) of a cell: what ``point.compute_point`` needs beside the scene."""
        with self._lock:
            cell, _ = self._cell(index, branch)
            return self.cell_params(cell), [float(v) for v in cell.x_start.values]

    def stored_record(self, index, branch=None):
        """The cell's stored variables (name -> numpy value), as ``Catalogue.record`` names them."""
        with self._lock:
            cell, _ = self._cell(index, branch)
            out = {}
            for v in self.catalogue.variables:
                a = cell[v.name + "_code"] if v.name in ("regime", "status") else cell[v.name]
                out[v.name] = a.values.astype(object) if v.dtype == "str" else np.asarray(a.values)
            return out

    def compare_record(self, index, branch, record):
        """Differences between a recomputed record and the stored cell, bitwise (a NaN equal to a
        NaN; timing variables left out): a list of {name, stored, recomputed, max_abs} (empty: the
        same)."""
        stored = self.stored_record(index, branch)
        diffs = []
        for v in self.catalogue.variables:
            if v.name in TIMING_VARIABLES:
                continue
            s = stored[v.name]
            r = record[v.name]
            if v.dtype == "str":
                if str(np.asarray(s).item()) != str(r):
                    diffs.append({"name": v.name, "stored": str(np.asarray(s).item()), "recomputed": str(r)})
                continue
            r = _pad_like(np.asarray(r, dtype=float if s.dtype.kind == "f" else s.dtype), s).astype(s.dtype)
            same = _bitwise_equal(s, r)
            if not same:
                with np.errstate(invalid="ignore"):
                    gap = np.abs(s.astype(float) - r.astype(float))
                diffs.append({"name": v.name, "stored": _floats(s)[:8], "recomputed": _floats(r)[:8],
                              "max_abs": _finite(np.nanmax(gap)) if np.isfinite(gap).any() else None})
        return diffs

    # -- a finer scene over a box

    def box_scene(self, box, num):
        """A scene over ``box`` ({swept name: [lo, hi]}) with ``num`` ({swept name: points}) and
        everything else the atlas's scene had (settings, needs, mode, fixed parameters). Log-spaced
        axes stay log-spaced. Returns the validated ``Scene``, named after the atlas's scene and a
        hash of the box (the server's name for the file)."""
        if not isinstance(box, dict) or set(box) != set(self.swept):
            raise InputError("box", f"needs a [lo, hi] for each of {self.swept}", ", ".join(self.swept))
        if not isinstance(num, dict) or set(num) != set(self.swept):
            raise InputError("num", f"needs a number of points for each of {self.swept}", ", ".join(self.swept))
        doc = json.loads(json.dumps(self.scene.document))
        total = 1
        for ax in doc["sweep"]:
            name = ax.get("param", ax.get("state"))
            if name not in box:
                continue
            lo, hi = _pair(box[name], f"box.{name}")
            n = num[name]
            if not isinstance(n, int) or isinstance(n, bool) or not 2 <= n <= MAX_AXIS_POINTS:
                raise InputError(f"num.{name}", f"{n!r} points", f"an integer 2..{MAX_AXIS_POINTS}")
            total *= n
            log = "logspace" in ax
            if log and not lo > 0:
                raise InputError(f"box.{name}", f"a log-spaced axis needs lo > 0, got {lo}", "0 < lo < hi")
            for key in ("linspace", "logspace", "values"):
                ax.pop(key, None)
            ax["logspace" if log else "linspace"] = [lo, hi, n]
        if total * max(1, len(self.branches)) > MAX_BOX_POINTS:
            raise InputError("num", f"{total} cells", f"at most {MAX_BOX_POINTS} cells")
        digest = hashlib.sha256(json.dumps(doc["sweep"], sort_keys=True).encode()).hexdigest()[:10]
        doc["name"] = f"{re.sub(r'[^A-Za-z0-9_.-]', '_', self.scene.name)}_box_{digest}"     # a file name
        doc["title"] = f"{self.scene.title} (box {_box_text(box)})"
        return Scene(doc)


def _pair(v, field):
    try:
        lo, hi = (float(x) for x in v)
    except (TypeError, ValueError):
        raise InputError(field, f"not two numbers: {v!r}", "[lo, hi] with lo < hi") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise InputError(field, f"[{lo}, {hi}]", "finite [lo, hi] with lo < hi")
    return lo, hi


def _box_text(box):
    return ", ".join(f"{k} {lo:.4g}..{hi:.4g}" for k, (lo, hi) in box.items())


def _bitwise_equal(s, r):
    """The same bits, NaN equal to NaN (a stored NaN fill and a computed NaN may differ in payload)."""
    if s.shape != r.shape:
        return False
    if s.dtype.kind != "f":
        return np.ascontiguousarray(s).tobytes() == np.ascontiguousarray(r).tobytes()
    ns, nr = np.isnan(s), np.isnan(r)
    return bool(np.array_equal(ns, nr)) and s[~ns].tobytes() == r[~nr].tobytes()


def _pad_like(r, s):
    """A recomputed record's array padded with NaN to the stored shape (Poincare rows beyond
    the crossings are stored as NaN)."""
    if r.shape == s.shape or r.ndim != s.ndim:
        return r
    out = np.full(s.shape, np.nan if s.dtype.kind == "f" else 0, dtype=float if s.dtype.kind == "f" else s.dtype)
    out[tuple(slice(0, k) for k in r.shape)] = r
    return out


def continuation_curves(path, field="--branches"):
    """A branch file of ``stickslip continue`` as the page draws it: the continuation parameter, the
    system, and per point the parameter, each section crossing's state and the stability."""
    import xarray as xr
    path = Path(path)
    try:
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            if ds.attrs.get("kind") != "branch" or "continuation_parameter" not in ds.attrs:
                raise InputError(field, f"{path.name} is not a branch file", "a branch.nc of stickslip continue")
            par = str(ds.attrs["continuation_parameter"])
            return {"label": f"{path.parent.name}/{path.name}", "system": str(ds.attrs["system"]), "param": par,
                    "period": int(ds.attrs["period_crossings"]), "states": [str(v) for v in ds.state.values],
                    "x": _floats(ds[par].values), "stable": [bool(v) for v in ds.stable.values],
                    "crossings": np.asarray(ds.crossings.transpose("point", "crossing", "state").values, float)}
    except (OSError, ValueError) as exc:
        raise InputError(field, f"cannot read {str(path)!r}: {' '.join(str(exc).split())[:200]}",
                         "a branch.nc of stickslip continue") from None


def curves_for(curves, coordinate):
    """The branches' lines in one state: {label, period, x, y (crossing x point), stable}."""
    out = []
    for c in curves:
        if coordinate not in c["states"]:
            continue
        y = c["crossings"][:, :, c["states"].index(coordinate)].T
        out.append({"label": c["label"], "period": c["period"], "x": c["x"], "stable": c["stable"],
                    "y": [_floats(row) for row in y]})
    return out


def difference(a, b):
    """The cells in which two atlases over the same grid differ (``compare.agreement``): (codes over
    (y, x), colour key), or None when the grids differ."""
    try:
        agr = agreement(a.ds, b.ds)
    except (InputError, KeyError, ValueError, AttributeError):
        return None
    flag = agr["agreement"]
    if len(a.swept) == 2:
        flag = flag.transpose(a.swept[1], a.swept[0])
    return (np.asarray(flag.values, np.float32),
            {"kind": "categories", "names": list(AGREEMENT),
             "colours": [AGREEMENT_COLOURS.get(n, "#cccccc") for n in AGREEMENT], "label": "agreement"})
