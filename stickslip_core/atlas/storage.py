"""Files written whole or not at all: netCDF4/HDF5 through h5netcdf under a temporary name,
flushed (fsync) and renamed (``os.replace``, atomic on POSIX), temporary files of killed writers
removed; and the helpers that create an atlas's or a chunk's variables in such a file.
"""
import os
import socket
from pathlib import Path

import numpy as np

# What h5py and h5netcdf raise on a damaged file: OSError (truncated, not HDF5, bad filter data),
# KeyError and RuntimeError (damaged object headers: "incorrect metadata checksum"), ValueError
# and TypeError (damaged attributes or types).
HDF5_READ_ERRORS = (OSError, ValueError, KeyError, RuntimeError, TypeError)


def _string_dtype():
    import h5py
    return h5py.string_dtype()


def decode_strings(a):
    """An array of strings as read back (h5py gives bytes or str) as an object array of str."""
    a = np.asarray(a, dtype=object)
    return np.array([x.decode() if isinstance(x, bytes) else str(x) for x in a.ravel()], dtype=object).reshape(a.shape)


def tmp_name(path):
    """The temporary name ``path`` is written under: hidden, beside it, with host and process id
    (``remove_stale_tmp`` reads them)."""
    path = Path(path)
    return path.with_name(f".{path.name}.tmp-{socket.gethostname()}-{os.getpid()}")


def write_durably(tmp, data, final):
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
    fsync_dir(Path(final).parent)


def write_netcdf(ds, path):
    """An ``xarray.Dataset`` (a comparison, a branch) written as netCDF4 under a temporary name,
    flushed and renamed to ``path``: the name holds the whole file or nothing."""
    path = Path(path)
    tmp = tmp_name(path)
    try:
        ds.to_netcdf(tmp, engine="h5netcdf")
        fsync_file(tmp)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise OSError(exc.errno, exc.strerror, str(path)) from None
    os.replace(tmp, path)
    fsync_dir(path.parent)
    return path


def fsync_file(path):
    """Flush a written file's data to the disk."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def fsync_dir(directory):
    """Flush a directory (a rename in it) to the disk, where the file system allows it."""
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


def discard(f):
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
    """Remove temporary files of ``path`` (see ``tmp_name``) left by a writer on this host that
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


def is_lock_error(exc):
    """Whether HDF5 refused to open a file because it could not lock it: another process holds it,
    or the file system refuses locks (NFS, Lustre): not a fault of the file."""
    text = str(exc).lower()
    return isinstance(exc, OSError) and ("unable to lock" in text or "file locking" in text)


def one_line(exc, limit=200):
    """An exception's text on one line, cut at ``limit`` characters, for an error message."""
    text = " ".join(str(exc).split())
    return text if len(text) <= limit else text[:limit] + "..."


def chunk_shape(shape, inner, target_bytes=1 << 18, itemsize=8):
    """HDF5 chunk of a per-point variable: whole points (``inner`` trailing dims) and, of the grid
    (or point) dims, as many points as fit ~256 KiB, taken from the last dim backwards (a chunk is
    a run of the grid in C order, so a row of the last axis is one read). Dask takes these chunks
    as its blocks (``xr.open_dataset(path, chunks={})``), so that a 1000 x 1000 atlas opens and
    reduces lazily block by block; 256 KiB is a quarter of HDF5's default chunk cache. None
    (contiguous) for a variable with no grid dims or a dim of size 0."""
    n_inner = len(inner)
    outer = list(shape[:len(shape) - n_inner])
    if not outer or 0 in shape:
        return None
    room = max(1, target_bytes // (itemsize * int(np.prod(inner, dtype=np.int64))))
    chunk = []
    for size in reversed(outer):
        take = max(1, min(size, room))
        chunk.append(take)
        room //= size if take == size else room
    return tuple(reversed(chunk)) + tuple(inner)


def create_variable(f, name, dims, dtype, data=None, chunks=None, compress=False):
    """A variable in the h5netcdf file ``f``; ``dtype`` "str" is a variable-length string,
    ``compress`` gzip level 1 with shuffle."""
    kw = {}
    if compress:
        kw = dict(compression="gzip", compression_opts=1, shuffle=True)
    dt = _string_dtype() if dtype == "str" else np.dtype(dtype)
    if data is not None and dtype == "str":
        data = np.asarray(data, dtype=object)
    return f.create_variable(name, dims, dt, data=data, chunks=chunks, **kw)


def var_attrs(var):
    """The netCDF attributes of a catalogue variable (``catalogue.Var``): no ``units`` on strings
    and flags (CF: dimensionless numbers take "1", other variables none)."""
    a = {"units": var.units, "long_name": var.long_name} if var.units else {"long_name": var.long_name}
    a.update(var.attrs)
    return a


def extra_coords(f, catalogue, names):
    """Coordinate variables of the extra dimensions in use."""
    f.dimensions.update({d: catalogue.extra_sizes[d] for d in names})
    if "state" in names:
        v = create_variable(f, "state", ("state",), "str", data=np.array(catalogue.state_names, dtype=object))
        v.attrs.update(long_name="state component")
    if "multiplier" in names:
        v = create_variable(f, "multiplier", ("multiplier",), "i4",
                            data=np.arange(1, catalogue.n, dtype=np.int32))
        v.attrs.update(long_name="nontrivial Floquet multiplier number (1: largest modulus)", units="1")
    if "exponent" in names:
        v = create_variable(f, "exponent", ("exponent",), "i4",
                            data=np.arange(1, catalogue.M + 1, dtype=np.int32))
        v.attrs.update(long_name="exponent number (1: largest)", units="1")
    if "mass" in names:
        v = create_variable(f, "mass", ("mass",), "i4",
                            data=np.arange(1, catalogue.n_mass + 1, dtype=np.int32))
        v.attrs.update(long_name="mass (friction contact) number", units="1")
    if "crossing" in names:
        v = create_variable(f, "crossing", ("crossing",), "i4",
                            data=np.arange(catalogue.n_cross, dtype=np.int32))
        v.attrs.update(long_name="section crossing number after the transient", units="1")


def used_extra(catalogue):
    """The extra dimensions the catalogue's variables use, in the order they are written."""
    dims = ("state", "multiplier", "exponent", "mass", "crossing")
    return [d for d in dims if any(d in v.extra for v in catalogue.variables)]
