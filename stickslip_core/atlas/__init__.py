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

By concern:

* ``storage`` -- durable files (temporary name, fsync, rename; stale temporary files) and the
  helpers that create variables in them; ``write_netcdf``.
* ``attributes`` -- the global attributes: ``provenance``, ``git_commit``, ``VOLATILE_ATTRS``.
* ``integrity`` -- chunk checksums (content digest, file hash trailer), ``verify_chunk``,
  ``quarantine_corrupt_chunks``.
* ``chunks`` -- ``write_chunk``: one chunk's records along a ``point`` dimension, with every
  point's full parameter vector, so that a chunk can be placed into any scene's grid that
  contains its points; ``read_chunk_attrs``.
* ``merge`` -- ``merge_chunks`` streams chunk by chunk into the atlas (memory: one chunk),
  placing points by exact parameter values, refusing overlaps, gaps, foreign points and
  mismatched settings.
* ``query`` -- ``check_atlas``, ``open_atlas``, ``poincare_points``, ``summary``,
  ``differences``: the query side.

The variables a scene stores are ``catalogue.Catalogue(scene)``, what a scene costs is
``cost.estimate`` (both below the scene, which checks its size with them); this package
re-exports their names, and ``formatting``'s ``format_bytes`` and ``format_seconds``.

Atlas layout: grid dimensions ``(branch,) + swept parameters`` (``branch`` = up/down, in mode
follow only), then per-variable extra dimensions. ``regime`` and ``status`` are int8 flags
(CF ``flag_values``/``flag_meanings``); ``open_atlas`` decodes them to strings.
"""
from ..catalogue import STATUS, STATUS_CODE, TIMING_VARIABLES, Catalogue, Var
from ..cost import (CHUNK_MEMORY_FACTOR, STEP_SECONDS_FLOOR, STRING_BYTES, bytes_per_point, check_chunk_resources,
                    check_merge_resources, estimate, memory_limit_bytes, point_cost)
from ..formatting import format_bytes, format_seconds
from .attributes import CONVENTIONS, VOLATILE_ATTRS, git_commit, provenance
from .chunks import read_chunk_attrs, write_chunk
from .integrity import (CHECKSUM_ATTRS, FILE_HASH_TAG, check_file_hash, content_digest, quarantine_corrupt_chunks,
                        verify_chunk)
from .merge import merge_chunks
from .query import (ATLAS_VARIABLES, check_atlas, differences, format_summary, model_name, open_atlas,
                    poincare_points, summary)
from .storage import HDF5_READ_ERRORS, remove_stale_tmp, write_netcdf

__all__ = [
    "ATLAS_VARIABLES", "CHECKSUM_ATTRS", "CHUNK_MEMORY_FACTOR", "CONVENTIONS", "Catalogue", "FILE_HASH_TAG",
    "HDF5_READ_ERRORS", "STATUS", "STATUS_CODE", "STEP_SECONDS_FLOOR", "STRING_BYTES", "TIMING_VARIABLES",
    "VOLATILE_ATTRS", "Var", "bytes_per_point", "check_atlas", "check_chunk_resources", "check_file_hash",
    "check_merge_resources", "content_digest", "differences", "estimate", "format_bytes", "format_seconds",
    "format_summary", "git_commit", "memory_limit_bytes", "merge_chunks", "model_name", "open_atlas",
    "point_cost", "poincare_points", "provenance", "quarantine_corrupt_chunks", "read_chunk_attrs",
    "remove_stale_tmp", "summary", "verify_chunk", "write_chunk", "write_netcdf",
]
