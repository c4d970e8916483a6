"""Checksums of chunk files and what is done with a chunk that fails them: the content digest
of the variables the merge reads and the attributes that place its points, the file hash
trailer, ``verify_chunk``, and ``quarantine_corrupt_chunks`` for the workflow.
"""
import hashlib
import json
import os
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..scene import CHUNK_FORMAT
from .storage import HDF5_READ_ERRORS, decode_strings, is_lock_error, one_line, remove_stale_tmp

# Attributes covered by a chunk's content checksum: those the merge uses to accept a chunk and to
# place its points (with the variables ``params`` and ``branch``).
CHECKSUM_ATTRS = ("format", "chunk_key", "unit_start", "unit_stop", "scene", "system", "mode", "settings",
                  "needs", "state_names", "x0", "exponents")


def var_digest(name, values):
    """SHA-256 of one variable as stored: name, kind, shape and little-endian bytes; strings as
    length-prefixed UTF-8 (so h5py's bytes and str read back alike)."""
    a = np.asarray(values)
    h = hashlib.sha256(f"{name}\0{a.shape}\0".encode())
    if a.dtype == object or a.dtype.kind in "SU":
        for x in decode_strings(a).ravel():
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
    of the variables (``{name: var_digest}``), independent of the order they were read in."""
    h = hashlib.sha256(_attr_digest(attrs).encode())
    for name in sorted(var_digests):
        h.update(f"{name}={var_digests[name]};".encode())
    return h.hexdigest()



# A chunk file ends with this tag and the SHA-256 of every byte before it (HDF5 ignores bytes past
# its end of file): a damaged file is refused on its raw bytes before HDF5 parses it, since HDF5
# can loop forever on a corrupt heap (a zeroed stretch of a chunk hung the attribute reads).
FILE_HASH_TAG = b"\nstickslip-file-sha256:"
_TRAILER_LEN = len(FILE_HASH_TAG) + 64 + 1


def file_trailer(body):
    """The bytes appended to a chunk file's ``body``: ``FILE_HASH_TAG`` and its SHA-256."""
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
        raise chunk_error(path, "is corrupt: its bytes do not match the file checksum written with it")


def chunk_error(path, problem):
    """The ``InputError`` for an unusable chunk file: its name, the problem, and what to do."""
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
                raise chunk_error(path, "has no content checksum (incomplete, or written before checksums)")
            names = str(attrs.get("content_variables", "")).split()
            digests = {}
            for name in names:
                if name not in f.variables:
                    raise chunk_error(path, f"lacks variable {name!r}")
                digests[name] = var_digest(name, f.variables[name][...])
    except InputError:
        raise
    except HDF5_READ_ERRORS as exc:
        if is_lock_error(exc):
            raise OSError(exc.errno, exc.strerror or one_line(exc), str(path)) from None
        raise chunk_error(path, f"is truncated or corrupt ({type(exc).__name__}: {one_line(exc)})") from None
    if content_digest(digests, attrs) != attrs["content_sha256"]:
        raise chunk_error(path, "is corrupt: its content does not match the checksum written with it")
    return attrs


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
