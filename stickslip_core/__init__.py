"""stickslip: bifurcation atlases of a two-degree-of-freedom stick-slip friction oscillator.

Importing the package fixes two process-wide numba settings before numba is loaded:

* the on-disk cache goes to a directory under ``cache_root()`` keyed by a hash of the kernel
  sources (``systems/`` and ``integrators/``; ``NUMBA_CACHE_DIR``), because numba re-validates a cached kernel
  against its own file only, not against the kernels it calls in other modules; an edit of
  any kernel therefore starts a fresh cache instead of running stale machine code;
* under an MPI launcher one numba thread per rank, so ranks do not oversubscribe cores.
"""
import hashlib
import os
from pathlib import Path

__version__ = "0.1.0"


def _source_hash():
    h = hashlib.sha1(__version__.encode())
    root = Path(__file__).parent
    for path in sorted([*root.glob("systems/*.py"), *root.glob("integrators/*.py")]):
        h.update(path.relative_to(root).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def cache_root():
    """The directory of the package's on-disk caches (numba's, the plugin systems' generated
    kernels): ``$STICKSLIP_CACHE``, else ``$XDG_CACHE_HOME/stickslip`` or ``~/.cache/stickslip``."""
    return os.environ.get("STICKSLIP_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "stickslip")


if "NUMBA_CACHE_DIR" not in os.environ:
    os.environ["NUMBA_CACHE_DIR"] = os.path.join(cache_root(), "numba-" + _source_hash())
if any(k in os.environ for k in ("PMI_RANK", "PMI_SIZE", "OMPI_COMM_WORLD_SIZE", "MPI_LOCALNRANKS", "SLURM_STEP_ID")):
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")


def kernel_cache():
    """(the directory numba caches the compiled kernels in, whether it holds none yet): a cold
    cache means the first command compiles them, for tens of seconds."""
    path = Path(os.environ["NUMBA_CACHE_DIR"])
    return str(path), not (path.is_dir() and any(path.rglob("*.nbi")))


def open_atlas(path, decode=True):
    """Open an atlas as an ``xarray.Dataset``, with the regimes decoded unless ``decode`` is
    False (see ``atlas.open_atlas``)."""
    from .atlas import open_atlas as _open
    return _open(path, decode=decode)
