"""Chunk files: one chunk's records along a ``point`` dimension with every point's full
parameter vector (so that a chunk can be placed into any scene's grid that contains its
points), written durably with its checksums; and reading a chunk's attributes.
"""
import io
from pathlib import Path

import numpy as np

from ..catalogue import Catalogue
from ..errors import InputError
from ..scene import CHUNK_FORMAT, content_key
from .attributes import provenance
from .integrity import check_file_hash, content_digest, file_trailer, var_digest
from .storage import (HDF5_READ_ERRORS, chunk_shape, create_variable, extra_coords, is_lock_error, one_line,
                      remove_stale_tmp, tmp_name, used_extra, var_attrs, write_durably)


def _stack(catalogue, records):
    """Records -> dict name -> array with leading point dimension (Poincare rows padded)."""
    k = len(records)
    out = {}
    for v in catalogue.variables:
        shp = (k,) + catalogue.shape_of(v)
        if v.dtype == "str":
            out[v.name] = np.array([r[v.name] for r in records], dtype=object).reshape(shp)
            continue
        a = np.full(shp, v.fill, dtype=v.dtype) if v.name not in ("poincare", "poincare_t") else np.full(shp, np.nan)
        for i, r in enumerate(records):
            x = np.asarray(r[v.name])
            if v.name in ("poincare", "poincare_t"):
                a[i, :x.shape[0]] = x
            else:
                a[i] = x
        out[v.name] = a
    return out


def write_chunk(path, scene, chunk, records, meta=None):
    """Write chunk ``chunk`` (a ``scene.Chunk``) with one record per point, in the chunk's point
    order, to ``path``: built in memory, written under a temporary name, flushed to disk and
    renamed (``write_durably``), with its content checksum (``content_sha256``) written last.
    ``meta``: extra (volatile) attributes. A full disk raises ``OSError`` (ENOSPC) and leaves
    ``path`` as it was."""
    import h5netcdf
    catalogue = Catalogue(scene)
    points = chunk.points
    if len(records) != len(points):
        raise ValueError(f"{len(records)} records for {len(points)} points")
    data = _stack(catalogue, records)
    path = Path(path)
    remove_stale_tmp(path)
    tmp = tmp_name(path)
    # built in memory, then written with plain file I/O: HDF5 never writes a partial file, and a
    # full disk is one clean OSError (rank 0 holds the chunk's arrays anyway)
    buffer = io.BytesIO()
    try:
        with h5netcdf.File(buffer, "w") as f:
            f.attrs.update(provenance(scene, "stickslip sweep"))
            f.attrs.update(format=CHUNK_FORMAT, chunk_index=np.int64(chunk.k), n_chunks=np.int64(chunk.n),
                           chunk_key=content_key(scene, chunk), unit_start=np.int64(chunk.unit_start),
                           unit_stop=np.int64(chunk.unit_stop))
            for k, v in (meta or {}).items():
                f.attrs[k] = v
            names = scene.system.param_names
            f.dimensions = {"point": len(points), "param": len(names)}
            extra_coords(f, catalogue, used_extra(catalogue))
            v = create_variable(f, "param", ("param",), "str", data=np.array(names, dtype=object))
            v.attrs.update(long_name="system parameter")
            v = create_variable(f, "params", ("point", "param"), "f8",
                                data=np.array([scene.system.param_vector(p.params) for p in points])
                                .reshape(len(points), len(names)))
            v.attrs.update(long_name="full parameter vector of the point", units="1")
            v = create_variable(f, "branch", ("point",), "str", data=np.array([p.branch for p in points], dtype=object))
            v.attrs.update(long_name="continuation branch (up, down; empty in mode fixed)")
            for var in catalogue.variables:
                dims = ("point",) + var.extra
                big = var.name in ("poincare", "poincare_t")
                chunks = chunk_shape((len(points),) + catalogue.shape_of(var), catalogue.shape_of(var)) if big else None
                v = create_variable(f, var.name, dims, var.dtype, data=data[var.name], chunks=chunks, compress=big)
                v.attrs.update(var_attrs(var))
            # the checksum, of the values as stored, written last: a file without it is incomplete
            digests = {"params": var_digest("params", f.variables["params"][...]),
                       "branch": var_digest("branch", f.variables["branch"][...])}
            for var in catalogue.variables:
                stored = data[var.name] if var.dtype == "str" else np.asarray(data[var.name], dtype=var.dtype)
                digests[var.name] = var_digest(var.name, stored)
            f.attrs["content_variables"] = " ".join(digests)
            f.attrs["content_sha256"] = content_digest(digests, dict(f.attrs))
        body = buffer.getvalue()
        write_durably(tmp, body + file_trailer(body), path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def read_chunk_attrs(path):
    """A chunk file's global attributes, after its file hash is checked; ``InputError`` naming the
    file where it is missing or cannot be read as HDF5."""
    import h5netcdf
    if not Path(path).is_file():
        raise InputError("CHUNK", f"no such file: {str(path)!r}", "chunk files of stickslip sweep")
    check_file_hash(path)
    try:
        with h5netcdf.File(path, "r") as f:
            return dict(f.attrs)
    except HDF5_READ_ERRORS as exc:
        if is_lock_error(exc):
            raise OSError(exc.errno, exc.strerror or one_line(exc), str(path)) from None
        raise InputError("CHUNK", f"cannot read {str(path)!r} as a chunk file (truncated, corrupt or not HDF5: "
                         f"{one_line(exc)})", "chunk files of stickslip sweep") from None
