"""Atlases: per-point results of a scene's grid in one netCDF4/HDF5 file, and the chunk files
they are merged from.

Everything here is written and read through h5netcdf (h5py underneath), so one process loads
one HDF5 library. Files are written under a temporary name in the target directory and renamed
(``os.replace``, atomic on POSIX): a file that exists was complete when it was written. A chunk
file also carries a SHA-256 of its content (``content_sha256``: every variable the merge reads,
and the attributes that place its points), written last; ``verify_chunk`` and the merge
recompute it, so a chunk truncated or altered afterwards (a full disk, a failing disk or
network file system, a stray write) is refused by name instead of spoiling an atlas. Nothing
here takes HDF5 file locks for correctness: on file systems that refuse them (NFS, Lustre)
set ``HDF5_USE_FILE_LOCKING=FALSE`` (docs/reliability.md).

* ``Catalogue(scene)`` -- the variables a scene stores (``variables``; the names that rendering
  and the workflow rely on), with their extra dimensions (``exponent``, ``mass``, ``crossing``,
  ``state``), units and long names; it turns a ``point.PointResult`` into a record.
* ``write_chunk`` -- one chunk's records along a ``point`` dimension, with every point's full
  parameter vector, so that a chunk can be placed into any scene's grid that contains its points.
* ``merge_chunks`` -- streams chunk by chunk into the atlas (memory: one chunk), placing points
  by exact parameter values, refusing overlaps, gaps, foreign points and mismatched settings.
* ``open_atlas`` / ``poincare_points`` / ``summary`` -- the query side.

Atlas layout: grid dimensions ``(branch,) + swept parameters`` (``branch`` = up/down, in mode
follow only), then per-variable extra dimensions. ``regime`` and ``status`` are int8 flags
(CF ``flag_values``/``flag_meanings``); ``open_atlas`` decodes them to strings.
"""
import datetime as _dt
import hashlib
import io
import json
import os
import socket
from pathlib import Path

import numpy as np

from . import __version__
from .catalogue import STATUS, STATUS_CODE, TIMING_VARIABLES, Catalogue, Var  # noqa: F401 (re-exported)
from .cost import (CHUNK_MEMORY_FACTOR, STEP_SECONDS_FLOOR, STRING_BYTES, bytes_per_point,  # noqa: F401
                   check_chunk_resources, check_merge_resources, estimate, memory_limit_bytes, point_cost)
from .errors import InputError
from .formatting import format_bytes, format_seconds  # noqa: F401 (re-exported)
from .regimes import REGIMES
from .scene import CHUNK_FORMAT, Scene, content_key

# Attributes that depend on how and when an atlas was made, not on the scene: left out when
# atlases are compared for identity.
VOLATILE_ATTRS = ("history", "date_created", "mpi_size", "n_chunks", "chunk_keys", "chunk_index",
                  "chunk_key", "host", "timing", "schedule", "mpi_library",
                  "content_sha256")     # covers wall_s, a timing variable
CONVENTIONS = "CF-1.8"
# What h5py and h5netcdf raise on a damaged file: OSError (truncated, not HDF5, bad filter data),
# KeyError and RuntimeError (damaged object headers: "incorrect metadata checksum"), ValueError
# and TypeError (damaged attributes or types).
HDF5_READ_ERRORS = (OSError, ValueError, KeyError, RuntimeError, TypeError)


# --------------------------------------------------------------------------- file helpers

def _string_dtype():
    import h5py
    return h5py.string_dtype()


def _decode(a):
    a = np.asarray(a, dtype=object)
    return np.array([x.decode() if isinstance(x, bytes) else str(x) for x in a.ravel()], dtype=object).reshape(a.shape)


def _tmp_name(path):
    path = Path(path)
    return path.with_name(f".{path.name}.tmp-{socket.gethostname()}-{os.getpid()}")


def _write_durably(tmp, data, final):
    """Write ``data`` (bytes) to ``tmp`` with plain file I/O, flush it to the disk (fsync), and
    rename it to ``final``, then flush the directory, so that after a crash or power loss the
    name holds the whole file or nothing. A full disk raises a plain ``OSError`` (ENOSPC) before
    ``final`` is touched."""
    try:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror, str(final)) from None
    os.replace(tmp, final)
    _fsync_dir(Path(final).parent)


def write_netcdf(ds, path):
    """An ``xarray.Dataset`` (a comparison, a branch) written as netCDF4 under a temporary name,
    flushed and renamed to ``path``: the name holds the whole file or nothing."""
    path = Path(path)
    tmp = _tmp_name(path)
    try:
        ds.to_netcdf(tmp, engine="h5netcdf")
        _fsync_file(tmp)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise OSError(exc.errno, exc.strerror, str(path)) from None
    os.replace(tmp, path)
    _fsync_dir(path.parent)
    return path


def _fsync_file(path):
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_dir(directory):
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:                 # some file systems refuse fsync on a directory
        pass
    finally:
        os.close(fd)


def _discard(f):
    """Close a netCDF file whose writing failed. Where closing fails too (a full disk), mark it
    closed: h5netcdf would otherwise flush it again when it is garbage-collected, which crashes
    (segfault) on a file that HDF5 could not close; h5py releases the HDF5 objects itself."""
    try:
        f.close()
    except Exception:
        f._closed = True


def _pid_alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:         # exists, owned by another user
        return True
    return True


def remove_stale_tmp(path):
    """Remove temporary files of ``path`` (see ``_tmp_name``) left by a writer on this host that
    was killed (SIGKILL leaves no chance to clean up); those of live writers and of other hosts
    stay. Returns the paths removed."""
    path = Path(path)
    host = socket.gethostname()
    removed = []
    for tmp in path.parent.glob(f".{path.name}.tmp-*"):
        who, _, pid = tmp.name[len(f".{path.name}.tmp-"):].rpartition("-")
        if who == host and pid.isdigit() and int(pid) != os.getpid() and not _pid_alive(int(pid)):
            try:
                tmp.unlink()
                removed.append(tmp)
            except OSError:
                pass
    return removed


def _chunk_shape(shape, inner, target_bytes=1 << 18):
    """HDF5 chunk of a padded per-point variable: whole points (``inner`` trailing dims), as
    many along the last grid (or point) dimension as fit ~256 KiB, one along the others."""
    per_point = 8 * int(np.prod(inner)) if inner else 8
    outer = list(shape[:len(shape) - len(inner)])
    if not outer or 0 in shape:
        return None
    lead = [1] * (len(outer) - 1)
    return tuple(lead + [max(1, min(outer[-1], target_bytes // per_point))] + list(inner))


def _create(f, name, dims, dtype, data=None, chunks=None, compress=False):
    kw = {}
    if compress:
        kw = dict(compression="gzip", compression_opts=1, shuffle=True)
    dt = _string_dtype() if dtype == "str" else np.dtype(dtype)
    if data is not None and dtype == "str":
        data = np.asarray(data, dtype=object)
    return f.create_variable(name, dims, dt, data=data, chunks=chunks, **kw)


def git_commit():
    """Commit of the checkout the package runs from (read from .git, no git process), or ''."""
    try:
        root = Path(__file__).resolve().parent.parent
        git = root / ".git"
        if git.is_file():       # a worktree: "gitdir: PATH"
            git = Path(git.read_text().split(":", 1)[1].strip())
        head = (git / "HEAD").read_text().strip()
        if not head.startswith("ref:"):
            return head
        ref = head.split(":", 1)[1].strip()
        if (git / ref).is_file():
            return (git / ref).read_text().strip()
        packed = git / "packed-refs"
        if packed.is_file():
            for line in packed.read_text().splitlines():
                if line.endswith(" " + ref):
                    return line.split()[0]
    except (OSError, IndexError):
        pass
    return ""


def _now():
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def provenance(scene, command):
    """Global attributes: conventions, title, source, history, the scene, every fixed parameter,
    the settings and what was computed, the git commit, the time made."""
    now = _now()
    attrs = {
        "Conventions": CONVENTIONS,
        "title": scene.title,
        "source": f"stickslip {__version__}",
        "history": f"{now}: {command}",
        "date_created": now,
        "scene_name": scene.name,
        "scene": scene.to_yaml(),
        "system": scene.system.name,
        "mode": scene.mode,
        "swept": " ".join(a.name for a in scene.axes),
        "settings": json.dumps(scene.settings.to_dict(), sort_keys=True),
        "needs": json.dumps(scene.needs.to_list()),
        "exponents": np.int64(scene.settings.exponents),
        "x0": np.asarray(scene.x0, float),
        "state_names": " ".join(scene.system.state_names),
    }
    if scene.mode == "follow":
        attrs["follow_axis"] = scene.follow_axis
        attrs["follow_directions"] = " ".join(scene.directions)
    for k, v in scene.fixed.items():
        attrs[k] = float(v)
    commit = git_commit()
    if commit:
        attrs["git_commit"] = commit
    return attrs


def _var_attrs(var):
    a = {"units": var.units, "long_name": var.long_name}
    a.update(var.attrs)
    return a


def _extra_coords(f, catalogue, names):
    """Coordinate variables of the extra dimensions in use."""
    f.dimensions.update({d: catalogue.extra_sizes[d] for d in names})
    if "state" in names:
        v = _create(f, "state", ("state",), "str", data=np.array(catalogue.state_names, dtype=object))
        v.attrs.update(long_name="state component", units="1")
    if "multiplier" in names:
        v = _create(f, "multiplier", ("multiplier",), "i4", data=np.arange(1, catalogue.n, dtype=np.int32))
        v.attrs.update(long_name="nontrivial Floquet multiplier number (1: largest modulus)", units="1")
    if "exponent" in names:
        v = _create(f, "exponent", ("exponent",), "i4", data=np.arange(1, catalogue.M + 1, dtype=np.int32))
        v.attrs.update(long_name="exponent number (1: largest)", units="1")
    if "mass" in names:
        v = _create(f, "mass", ("mass",), "i4", data=np.arange(1, catalogue.n_mass + 1, dtype=np.int32))
        v.attrs.update(long_name="mass (friction contact) number", units="1")
    if "crossing" in names:
        v = _create(f, "crossing", ("crossing",), "i4", data=np.arange(catalogue.n_cross, dtype=np.int32))
        v.attrs.update(long_name="section crossing number after the transient", units="1")


def _used_extra(catalogue):
    dims = ("state", "multiplier", "exponent", "mass", "crossing")
    return [d for d in dims if any(d in v.extra for v in catalogue.variables)]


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


# --------------------------------------------------------------------------- chunk files

# Attributes covered by a chunk's content checksum: those the merge uses to accept a chunk and to
# place its points (with the variables ``params`` and ``branch``).
CHECKSUM_ATTRS = ("format", "chunk_key", "unit_start", "unit_stop", "scene", "system", "mode", "settings",
                  "needs", "state_names", "x0", "exponents")


def _var_digest(name, values):
    """SHA-256 of one variable as stored: name, kind, shape and little-endian bytes; strings as
    length-prefixed UTF-8 (so h5py's bytes and str read back alike)."""
    a = np.asarray(values)
    h = hashlib.sha256(f"{name}\0{a.shape}\0".encode())
    if a.dtype == object or a.dtype.kind in "SU":
        for x in _decode(a).ravel():
            b = x.encode("utf-8", "surrogatepass")
            h.update(len(b).to_bytes(8, "little"))
            h.update(b)
    else:
        h.update(f"{a.dtype.kind}{a.dtype.itemsize}\0".encode())
        h.update(np.ascontiguousarray(a, dtype=a.dtype.newbyteorder("<")).tobytes())
    return h.hexdigest()


def _attr_digest(attrs):
    def plain(v):
        if isinstance(v, np.ndarray):
            return [plain(x) for x in v.tolist()] if v.ndim else plain(v.item())
        if isinstance(v, np.generic):
            return v.item()
        if isinstance(v, bytes):
            return v.decode("utf-8", "surrogatepass")
        return v
    text = json.dumps({k: plain(attrs.get(k)) for k in CHECKSUM_ATTRS}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def content_digest(var_digests, attrs):
    """The chunk checksum: SHA-256 over the attributes in ``CHECKSUM_ATTRS`` and the digests
    of the variables (``{name: _var_digest}``), independent of the order they were read in."""
    h = hashlib.sha256(_attr_digest(attrs).encode())
    for name in sorted(var_digests):
        h.update(f"{name}={var_digests[name]};".encode())
    return h.hexdigest()


def _chunk_error(path, problem):
    return InputError("CHUNK", f"{str(path)!r} {problem}; delete it and compute it again (the workflow "
                      "recomputes it on its next run)", "complete chunk files of stickslip sweep")


def verify_chunk(path):
    """Check that ``path`` is a complete, unaltered chunk file: it opens as HDF5, is of this
    chunk format, and the content checksum written with it matches what is read now. Returns its
    attributes; raises ``InputError`` naming the file and the problem."""
    import h5netcdf
    path = Path(path)
    if not path.is_file():
        raise InputError("CHUNK", f"no such file: {str(path)!r}", "chunk files of stickslip sweep")
    check_file_hash(path)
    try:
        with h5netcdf.File(path, "r") as f:
            attrs = dict(f.attrs)
            if attrs.get("format") != CHUNK_FORMAT:
                raise InputError("CHUNK", f"{str(path)!r} is not a chunk file of this version (format "
                                 f"{attrs.get('format')!r})", CHUNK_FORMAT)
            if "content_sha256" not in attrs:
                raise _chunk_error(path, "has no content checksum (incomplete, or written before checksums)")
            names = str(attrs.get("content_variables", "")).split()
            digests = {}
            for name in names:
                if name not in f.variables:
                    raise _chunk_error(path, f"lacks variable {name!r}")
                digests[name] = _var_digest(name, f.variables[name][...])
    except InputError:
        raise
    except HDF5_READ_ERRORS as exc:
        if _lock_error(exc):
            raise OSError(exc.errno, exc.strerror or _one_line(exc), str(path)) from None
        raise _chunk_error(path, f"is truncated or corrupt ({type(exc).__name__}: {_one_line(exc)})") from None
    if content_digest(digests, attrs) != attrs["content_sha256"]:
        raise _chunk_error(path, "is corrupt: its content does not match the checksum written with it")
    return attrs


def _lock_error(exc):
    """Whether HDF5 refused to open a file because it could not lock it: another process holds it,
    or the file system refuses locks (NFS, Lustre): not a fault of the file."""
    text = str(exc).lower()
    return isinstance(exc, OSError) and ("unable to lock" in text or "file locking" in text)


def _one_line(exc, limit=200):
    text = " ".join(str(exc).split())
    return text if len(text) <= limit else text[:limit] + "..."


def quarantine_corrupt_chunks(paths, log=None, dry_run=False):
    """Verify the chunk files among ``paths`` that exist; rename each one that fails to
    ``NAME.corrupt`` (kept for inspection) so that a workflow sees it missing and computes it
    again. Temporary files left by killed writers on this host are removed. Returns the list of
    (path, reason) found unusable. ``dry_run``: report only, touch nothing (a dry run of the
    workflow must not change the results directory). Cost: one read of every existing chunk."""
    bad = []
    for p in map(Path, paths):
        if not dry_run:
            remove_stale_tmp(p)
        if not p.exists():
            continue
        try:
            verify_chunk(p)
        except InputError as exc:
            target = p.with_name(p.name + ".corrupt")
            bad.append((p, exc.problem))
            if dry_run:
                if log:
                    log(f"chunk {p} is unusable; a real run moves it to {target.name} (and computes it "
                        f"again where an atlas needs it): {exc.problem}")
                continue
            os.replace(p, target)
            if log:
                log(f"chunk {p} is unusable, moved to {target.name} (computed again where an atlas needs it): "
                    f"{exc.problem}")
    return bad


def write_chunk(path, scene, chunk, records, meta=None):
    """Write chunk ``chunk`` (a ``scene.Chunk``) with one record per point, in the chunk's point
    order, to ``path``: built in memory, written under a temporary name, flushed to disk and
    renamed (``_write_durably``), with its content checksum (``content_sha256``) written last.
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
    tmp = _tmp_name(path)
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
            _extra_coords(f, catalogue, _used_extra(catalogue))
            v = _create(f, "param", ("param",), "str", data=np.array(names, dtype=object))
            v.attrs.update(long_name="system parameter", units="1")
            v = _create(f, "params", ("point", "param"), "f8",
                        data=np.array([scene.system.param_vector(p.params) for p in points]).reshape(len(points),
                                                                                                    len(names)))
            v.attrs.update(long_name="full parameter vector of the point", units="1")
            v = _create(f, "branch", ("point",), "str", data=np.array([p.branch for p in points], dtype=object))
            v.attrs.update(long_name="continuation branch (up, down; empty in mode fixed)", units="1")
            for var in catalogue.variables:
                dims = ("point",) + var.extra
                big = var.name in ("poincare", "poincare_t")
                chunks = _chunk_shape((len(points),) + catalogue.shape_of(var), catalogue.shape_of(var)) if big else None
                v = _create(f, var.name, dims, var.dtype, data=data[var.name], chunks=chunks, compress=big)
                v.attrs.update(_var_attrs(var))
            # the checksum, of the values as stored, written last: a file without it is incomplete
            digests = {"params": _var_digest("params", f.variables["params"][...]),
                       "branch": _var_digest("branch", f.variables["branch"][...])}
            for var in catalogue.variables:
                stored = data[var.name] if var.dtype == "str" else np.asarray(data[var.name], dtype=var.dtype)
                digests[var.name] = _var_digest(var.name, stored)
            f.attrs["content_variables"] = " ".join(digests)
            f.attrs["content_sha256"] = content_digest(digests, dict(f.attrs))
        body = buffer.getvalue()
        _write_durably(tmp, body + _trailer(body), path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


# A chunk file ends with this tag and the SHA-256 of every byte before it (HDF5 ignores bytes past
# its end of file): a damaged file is refused on its raw bytes before HDF5 parses it, since HDF5
# can loop forever on a corrupt heap (a zeroed stretch of a chunk hung the attribute reads).
FILE_HASH_TAG = b"\nstickslip-file-sha256:"
_TRAILER_LEN = len(FILE_HASH_TAG) + 64 + 1


def _trailer(body):
    return FILE_HASH_TAG + hashlib.sha256(body).hexdigest().encode() + b"\n"


def check_file_hash(path):
    """Raise ``InputError`` naming ``path`` if its bytes do not match the SHA-256 in its trailer
    (``write_chunk``); a file without a trailer (truncated, or written before trailers) is left
    to HDF5 and the content checksum."""
    path = Path(path)
    with open(path, "rb") as fh:
        data = fh.read()
    tail = data[-_TRAILER_LEN:]
    if len(data) < _TRAILER_LEN or not tail.startswith(FILE_HASH_TAG):
        return
    want = tail[len(FILE_HASH_TAG):-1].decode("ascii", "replace")
    if hashlib.sha256(data[:-_TRAILER_LEN]).hexdigest() != want:
        raise _chunk_error(path, "is corrupt: its bytes do not match the file checksum written with it")


def read_chunk_attrs(path):
    import h5netcdf
    if not Path(path).is_file():
        raise InputError("CHUNK", f"no such file: {str(path)!r}", "chunk files of stickslip sweep")
    check_file_hash(path)
    try:
        with h5netcdf.File(path, "r") as f:
            return dict(f.attrs)
    except HDF5_READ_ERRORS as exc:
        if _lock_error(exc):
            raise OSError(exc.errno, exc.strerror or _one_line(exc), str(path)) from None
        raise InputError("CHUNK", f"cannot read {str(path)!r} as a chunk file (truncated, corrupt or not HDF5: "
                         f"{_one_line(exc)})", "chunk files of stickslip sweep") from None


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
        digests = {"params": _var_digest("params", params_raw), "branch": _var_digest("branch", branch_raw)}
        params = np.asarray(params_raw, float)
        branch = _decode(branch_raw)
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
            digests[var.name] = _var_digest(var.name, values)
            if var.dtype == "str":
                values = _decode(values)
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
        raise _chunk_error(path, "is corrupt: its content does not match the checksum written with it")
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
    tmp = _tmp_name(out)
    mpi_sizes, keys = [], []
    try:
        f = h5netcdf.File(tmp, "w")
        try:
            f.attrs.update(provenance(scene, "stickslip merge " + " ".join(p.name for p in paths)))
            f.dimensions = dict(zip(scene.dims, grid_shape))
            if scene.mode == "follow":
                v = _create(f, "branch", ("branch",), "str", data=np.array(scene.directions, dtype=object))
                v.attrs.update(long_name="continuation direction", units="1")
            for a in scene.axes:
                v = _create(f, a.name, (a.name,), "f8", data=np.asarray(a.values))
                v.attrs.update(long_name=f"swept {'initial state' if a.kind == 'state' else 'parameter'} {a.name}",
                               units="1")
            _extra_coords(f, catalogue, _used_extra(catalogue))
            targets = {}
            for var in catalogue.variables:
                big = var.name in ("poincare", "poincare_t")
                chunks = _chunk_shape(grid_shape + catalogue.shape_of(var), catalogue.shape_of(var)) if big else None
                v = _create(f, var.name, scene.dims + var.extra, var.dtype, chunks=chunks, compress=big)
                v.attrs.update(_var_attrs(var))
                targets[var.name] = v

            for ci, path in enumerate(paths):
                attrs = read_chunk_attrs(path)
                _check_compatible(path, attrs, scene)
                if "content_sha256" not in attrs:
                    raise _chunk_error(path, "has no content checksum (incomplete, or written before checksums)")
                mpi_sizes.append(int(attrs.get("mpi_size", 0)))
                keys.append(str(attrs.get("chunk_key", "")))
                try:
                    n_merged, n_boxes = _merge_one(path, attrs, scene, catalogue, grid_shape, owner, ci, paths, targets)
                except (InputError, MemoryError):
                    raise
                except HDF5_READ_ERRORS as exc:
                    if _lock_error(exc):
                        raise OSError(exc.errno, exc.strerror or _one_line(exc), str(path)) from None
                    raise _chunk_error(path, f"is truncated or corrupt ({type(exc).__name__}: {_one_line(exc)})") \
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
            _discard(f)
            raise
        try:
            f.close()
        except BaseException:
            f._closed = True        # never close twice: h5netcdf's second flush crashes on it
            raise
        _fsync_file(tmp)
        os.replace(tmp, out)
        _fsync_dir(out.parent)
    finally:
        if tmp.exists():
            tmp.unlink()
    return out


def _point_text(scene, index):
    parts = []
    for d, i in zip(scene.dims, index):
        parts.append(f"{d}={scene.coords[d][int(i)]}" if d == "branch" else f"{d}={scene.coords[d][int(i)]:.6g}")
    return ", ".join(parts) or "the single point"


# --------------------------------------------------------------------------- query side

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
        if _lock_error(exc):
            raise OSError(exc.errno, exc.strerror or _one_line(exc), str(path)) from None
        raise InputError(field, f"{str(path)!r} is not a netCDF4/HDF5 file ({_one_line(exc)})", allowed) from None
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
                                       attrs={"long_name": codes.attrs.get("long_name", name), "units": "1",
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
                if not np.array_equal(_decode(x), _decode(y)):
                    out.append(f"variable {name}: values differ")
            elif np.ascontiguousarray(x).tobytes() != np.ascontiguousarray(y).tobytes():
                out.append(f"variable {name}: values differ (bitwise)")
            for key in sorted(set(va.attrs) | set(vb.attrs)):
                if not (key in va.attrs and key in vb.attrs and _same(va.attrs[key], vb.attrs[key])):
                    out.append(f"variable {name}: attribute {key} differs")
    return out


def _same(x, y):
    if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
        return np.array_equal(np.asarray(x), np.asarray(y))
    return x == y
