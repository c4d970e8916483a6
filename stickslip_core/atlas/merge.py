"""Chunk files into one atlas, streamed chunk by chunk (memory: one chunk), each point placed
by its exact parameter values; overlaps, gaps, foreign points and other settings are refused.
"""
import os
from pathlib import Path

import numpy as np

from ..catalogue import Catalogue
from ..cost import check_merge_resources
from ..errors import InputError
from ..scene import CHUNK_FORMAT, Scene
from .attributes import long_name, provenance
from .chunks import read_chunk_attrs
from .integrity import chunk_error, content_digest, var_digest
from .storage import (HDF5_READ_ERRORS, chunk_shape, create_variable, decode_strings, discard, extra_coords,
                      fsync_dir, fsync_file, is_lock_error, one_line, remove_stale_tmp, tmp_name, used_extra,
                      var_attrs)

_MUST_MATCH = ("system", "mode", "settings", "needs", "state_names")


def _check_compatible(path, attrs, scene):
    if attrs.get("format") != CHUNK_FORMAT:
        raise InputError("CHUNK", f"{str(path)!r} is not a chunk file of this version (format "
                         f"{attrs.get('format')!r})", CHUNK_FORMAT)
    ref = provenance(scene, "")
    for key in _MUST_MATCH:
        if str(attrs.get(key)) != str(ref[key]):
            raise InputError("CHUNK", f"{str(path)!r} was computed with {key}={attrs.get(key)!s}, the scene "
                             f"{scene.name!r} has {key}={ref[key]!s}", "chunks of the same scene")
    if not np.array_equal(np.asarray(attrs.get("x0"), float), scene.x0):
        raise InputError("CHUNK", f"{str(path)!r} starts from x0={list(attrs.get('x0'))}, the scene from "
                         f"{list(scene.x0)}", "chunks of the same scene")


def _grid_index(path, scene, params, branch, x_start=None):
    """Grid index (k, ndim) of each chunk point by exact parameter values (and, for a swept
    initial state, by the exact value the point started from)."""
    names = list(scene.system.param_names)
    k = params.shape[0]
    fixed_cols = [names.index(p) for p in scene.fixed]
    fixed_vals = np.array([scene.fixed[p] for p in scene.fixed])
    if k and fixed_cols and not np.all(params[:, fixed_cols] == fixed_vals):
        bad = int(np.nonzero(np.any(params[:, fixed_cols] != fixed_vals, axis=1))[0][0])
        diff = {p: params[bad, names.index(p)] for p in scene.fixed if params[bad, names.index(p)] != scene.fixed[p]}
        raise InputError("CHUNK", f"{str(path)!r}: point {bad} has {diff}, not the fixed parameters of scene "
                         f"{scene.name!r}", "chunks of the same scene")
    cols = []
    if scene.mode == "follow":
        lookup = {d: i for i, d in enumerate(scene.directions)}
        try:
            cols.append(np.array([lookup[b] for b in branch], dtype=np.int64))
        except KeyError as exc:
            raise InputError("CHUNK", f"{str(path)!r} holds branch {exc.args[0]!r}, the scene has "
                             f"{', '.join(scene.directions)}", "chunks of the same scene") from None
    for a in scene.axes:
        lookup = {float(v): i for i, v in enumerate(a.values)}
        col = (x_start[:, scene.system.state_names.index(a.name)] if a.kind == "state"
               else params[:, names.index(a.name)])
        idx = np.array([lookup.get(float(v), -1) for v in col], dtype=np.int64)
        if np.any(idx < 0):
            v = col[np.nonzero(idx < 0)[0][0]]
            raise InputError("CHUNK", f"{str(path)!r} holds a point with {a.name}={float(v)!r}, not on the grid of scene "
                             f"{scene.name!r}", "chunks of the same scene")
        cols.append(idx)
    return np.stack(cols, axis=1) if cols else np.zeros((k, 0), dtype=np.int64)


def _boxes(idx):
    """Cover the distinct multi-indices ``idx`` (k, d) exactly by few boxes (lo, hi): split along
    the first axis the set spans until each part fills its bounding box, then join neighbours
    along the split axis that have the same extent in every other axis."""
    lo, hi = idx.min(axis=0), idx.max(axis=0) + 1
    if int(np.prod(hi - lo)) == len(idx):
        return [(lo, hi)]
    a = int(np.nonzero(hi - lo > 1)[0][0])
    out = []
    for v in np.unique(idx[:, a]):
        out += _boxes(idx[idx[:, a] == v])
    joined = []
    for blo, bhi in out:
        if joined:
            plo, phi = joined[-1]
            same = np.delete(plo, a) == np.delete(blo, a)
            if np.all(same) and np.all(np.delete(phi, a) == np.delete(bhi, a)) and phi[a] == blo[a]:
                phi = phi.copy()
                phi[a] = bhi[a]
                joined[-1] = (plo, phi)
                continue
        joined.append((blo, bhi))
    return joined


def _merge_one(path, attrs, scene, catalogue, grid_shape, owner, ci, paths, targets):
    """Place one chunk's points into the atlas variables ``targets`` (boxes of the grid), marking
    them in ``owner``; verify its content checksum on the values read. Returns (points, boxes)."""
    import h5netcdf
    with h5netcdf.File(path, "r") as cf:
        params_raw = cf.variables["params"][...]
        branch_raw = cf.variables["branch"][...]
        digests = {"params": var_digest("params", params_raw), "branch": var_digest("branch", branch_raw)}
        params = np.asarray(params_raw, float)
        branch = decode_strings(branch_raw)
        states = any(a.kind == "state" for a in scene.axes)
        x_start = np.asarray(cf.variables["x_start"][...], float) if states else None
        idx = _grid_index(path, scene, params, branch, x_start)
        boxes = []
        if len(idx):         # an empty chunk (more chunks than units) places nothing
            flat = np.ravel_multi_index(tuple(idx.T), grid_shape)
            if len(np.unique(flat)) != len(flat):
                raise InputError("CHUNK", f"{str(path)!r} holds a grid point twice", "chunks without repeats")
            seen = owner.ravel()[flat] >= 0
            if np.any(seen):
                j = int(np.nonzero(seen)[0][0])
                where = _point_text(scene, idx[j])
                first = paths[owner.ravel()[flat[j]]]
                raise InputError("CHUNK", f"chunks overlap: {where} is in {str(first)!r} "
                                 f"and {str(path)!r}", "chunks that tile the grid exactly once")
            owner.ravel()[flat] = ci
            for lo, hi in _boxes(idx):
                shape = tuple(int(x) for x in hi - lo)
                rows = np.nonzero(np.all((idx >= lo) & (idx < hi), axis=1))[0]
                local = tuple((idx[rows] - lo).T)
                # the usual case (mode fixed): the box's points are consecutive in the chunk and in
                # C order, so the box is a reshaped slice of the chunk's arrays, no copy
                in_order = (rows[-1] - rows[0] + 1 == len(rows) and
                            np.array_equal(np.ravel_multi_index(local, shape), np.arange(len(rows))))
                boxes.append((tuple(slice(int(a), int(b)) for a, b in zip(lo, hi)), shape,
                              slice(int(rows[0]), int(rows[-1]) + 1) if in_order else rows, local, in_order))
        for var in catalogue.variables:
            values = cf.variables[var.name][...]
            digests[var.name] = var_digest(var.name, values)
            if var.dtype == "str":
                values = decode_strings(values)
            for where, shape, rows, local, in_order in boxes:
                if in_order:
                    block = values[rows].reshape(shape + catalogue.shape_of(var))
                else:
                    block = np.empty(shape + catalogue.shape_of(var), dtype=values.dtype)
                    block[local] = values[rows]
                targets[var.name][where] = block
            del values
    if set(digests) != set(str(attrs.get("content_variables", "")).split()) or \
            content_digest(digests, attrs) != attrs["content_sha256"]:
        raise chunk_error(path, "is corrupt: its content does not match the checksum written with it")
    return len(idx), len(boxes)


def merge_chunks(paths, out, scene=None, log=None):
    """Merge chunk files into the atlas ``out``.

    Streams: one chunk is in memory at a time, written into the atlas's variables by boxes. The
    target grid is ``scene`` (default: the scene stored in the first chunk); points are placed by
    their exact parameter values, so chunks computed for another scene that shares points fit.
    Raises ``InputError`` (and leaves no file) if the chunks do not tile the grid exactly once,
    hold foreign points, or were computed with other settings."""
    import h5netcdf
    paths = [Path(p) for p in paths]
    if not paths:
        raise InputError("CHUNK", "no chunk files given", "one or more chunk files")
    attrs0 = read_chunk_attrs(paths[0])
    if scene is None:
        if "scene" not in attrs0:
            raise InputError("CHUNK", f"{str(paths[0])!r} holds no scene", "chunk files of stickslip sweep")
        scene = Scene.from_text(attrs0["scene"])
    catalogue = Catalogue(scene)
    grid_shape = scene.shape
    check_merge_resources(scene, paths, out)
    owner = np.full(grid_shape, -1, dtype=np.int32)     # chunk number of each grid point
    out = Path(out)
    remove_stale_tmp(out)
    tmp = tmp_name(out)
    mpi_sizes, keys = [], []
    try:
        f = h5netcdf.File(tmp, "w")
        try:
            f.attrs.update(provenance(scene, "stickslip merge " + " ".join(p.name for p in paths)))
            f.dimensions = dict(zip(scene.dims, grid_shape))
            if scene.mode == "follow":
                v = create_variable(f, "branch", ("branch",), "str", data=np.array(scene.directions, dtype=object))
                v.attrs.update(long_name="continuation direction")
            for a in scene.axes:
                v = create_variable(f, a.name, (a.name,), "f8", data=np.asarray(a.values))
                v.attrs.update(long_name=long_name(scene.system, a.name, a.kind), units="1")
            extra_coords(f, catalogue, used_extra(catalogue))
            targets = {}
            for var in catalogue.variables:
                # every per-point variable in chunks of the grid (lazy, dask-friendly reads of a
                # large atlas); the Poincare points, most of the file, also compressed
                big = var.name in ("poincare", "poincare_t")
                chunks = chunk_shape(grid_shape + catalogue.shape_of(var), catalogue.shape_of(var),
                                     itemsize=16 if var.dtype == "str" else np.dtype(var.dtype).itemsize)
                v = create_variable(f, var.name, scene.dims + var.extra, var.dtype, chunks=chunks, compress=big)
                v.attrs.update(var_attrs(var))
                targets[var.name] = v

            for ci, path in enumerate(paths):
                attrs = read_chunk_attrs(path)
                _check_compatible(path, attrs, scene)
                if "content_sha256" not in attrs:
                    raise chunk_error(path, "has no content checksum (incomplete, or written before checksums)")
                mpi_sizes.append(int(attrs.get("mpi_size", 0)))
                keys.append(str(attrs.get("chunk_key", "")))
                try:
                    n_merged, n_boxes = _merge_one(path, attrs, scene, catalogue, grid_shape, owner, ci, paths, targets)
                except (InputError, MemoryError):
                    raise
                except HDF5_READ_ERRORS as exc:
                    if is_lock_error(exc):
                        raise OSError(exc.errno, exc.strerror or one_line(exc), str(path)) from None
                    raise chunk_error(path, f"is truncated or corrupt ({type(exc).__name__}: {one_line(exc)})") \
                        from None
                if log:
                    log(f"merged {path} ({n_merged} points, {n_boxes} boxes)")
            missing = np.argwhere(owner < 0)
            if len(missing):
                show = "; ".join(_point_text(scene, i) for i in missing[:5])
                raise InputError("CHUNK", f"the chunks leave {len(missing)} of {owner.size} grid points uncovered "
                                 f"(e.g. {show})", "chunks that tile the grid exactly once")
            f.attrs.update(n_chunks=np.int64(len(paths)), chunk_keys=" ".join(keys),
                           mpi_size=np.array(mpi_sizes, dtype=np.int64))
        except BaseException:
            discard(f)
            raise
        try:
            f.close()
        except BaseException:
            f._closed = True        # never close twice: h5netcdf's second flush crashes on it
            raise
        fsync_file(tmp)
        os.replace(tmp, out)
        fsync_dir(out.parent)
    finally:
        if tmp.exists():
            tmp.unlink()
    return out


def _point_text(scene, index):
    parts = []
    for d, i in zip(scene.dims, index):
        parts.append(f"{d}={scene.coords[d][int(i)]}" if d == "branch" else f"{d}={scene.coords[d][int(i)]:.6g}")
    return ", ".join(parts) or "the single point"
