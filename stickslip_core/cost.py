"""What a scene costs before any point is computed, from its grid, needs and settings alone
(points, bytes of its atlas and chunks, memory of a sweep's rank 0 and of a merge, a lower
bound of CPU time), and the checks that refuse a chunk or a merge this machine cannot hold.
"""
import os
from pathlib import Path

import numpy as np

from .catalogue import Catalogue
from .errors import InputError
from .formatting import format_bytes, format_seconds

# A floor on the CPU time of one accepted step per tangent vector + 1 (state alone: 1), for the
# time estimate of absurd requests: 1 us is below what any machine of today achieves with these
# kernels (benchmarks/faults.py prints the measured cost per step), so the estimate is a lower bound.
STEP_SECONDS_FLOOR = 1e-6
# Rank 0 of a sweep holds the chunk three times over at its peak: the records, their pickled copies
# in the gather, and the padded arrays that are written.
CHUNK_MEMORY_FACTOR = 3
STRING_BYTES = 16               # a variable-length string: its HDF5 reference, the text not counted


def memory_limit_bytes():
    """Memory this process may use: the physical memory, or the cgroup's limit where lower (a
    SLURM job's allocation). None where neither can be read."""
    limits = []
    try:
        limits.append(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        pass
    for f in ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"):
        try:
            text = Path(f).read_text().strip()
        except OSError:
            continue
        if text.isdigit():
            limits.append(int(text))
    return min(limits) if limits else None


def bytes_per_point(catalogue, compressible=True):
    """Bytes one grid point takes in the atlas's (and a chunk's) variables, uncompressed; without
    ``compressible`` only the variables written uncompressed (all but the Poincare sets)."""
    total = 0
    for v in catalogue.variables:
        if not compressible and v.name in ("poincare", "poincare_t"):
            continue
        item = STRING_BYTES if v.dtype == "str" else np.dtype(v.dtype).itemsize
        total += item * int(np.prod(catalogue.shape_of(v), dtype=np.int64))
    return total


def estimate(scene, n_chunks=1):
    """What a scene would cost, from its grid, needs and settings alone (no point computed):
    ``n_points``; ``bytes_per_point``; ``atlas_bytes`` (uncompressed; the Poincare sets are
    compressed on disk, their NaN padding almost entirely); ``chunk_memory_bytes`` (the peak on
    rank 0 of a sweep of the largest of ``n_chunks`` chunks, ``CHUNK_MEMORY_FACTOR`` x its
    padded size); ``merge_memory_bytes`` (the grid's owner index and one chunk); ``cpu_s_min``, a
    lower bound on the CPU time, ``n_points`` x ``point_cost``. Points of the stick-slip family
    at eps = 1e3 take 1e2..1e4 times longer (steps of 1e-5..1e-8 while a mass sticks)."""
    catalogue = Catalogue(scene)
    n_points = 1
    for size in scene.shape:
        n_points *= int(size)               # Python integers: no overflow for absurd grids
    per_point = bytes_per_point(catalogue)
    per_unit = n_points // max(1, scene.n_units)
    units_per_chunk = -(-scene.n_units // max(1, int(n_chunks)))
    cpu_s = n_points * point_cost(scene.settings, scene.system.dim)["cpu_s_min"]
    return {"n_points": n_points, "bytes_per_point": per_point, "atlas_bytes": n_points * per_point,
            "chunk_points": units_per_chunk * per_unit,
            "chunk_memory_bytes": CHUNK_MEMORY_FACTOR * units_per_chunk * per_unit * per_point,
            "chunk_file_bytes_min": units_per_chunk * per_unit * bytes_per_point(catalogue, compressible=False),
            "merge_memory_bytes": 4 * n_points + CHUNK_MEMORY_FACTOR * units_per_chunk * per_unit * per_point,
            "cpu_s_min": cpu_s}


def point_cost(settings, dim):
    """Lower bounds of one point's cost: ``cpu_s_min`` (steps no longer than h_max over the
    transient and the first averaging segment, or the whole time unless the point may stop early,
    and no more than max_steps, at ``STEP_SECONDS_FLOOR`` x (1 + exponents) a step) and
    ``memory_bytes`` (its section buffer, max_poincare rows of 1 + dim float64)."""
    st = settings
    early = st.stop_when_periodic or st.target_stderr > 0
    t_min = st.transient + (st.time / st.n_history if early else st.time)
    steps = min(t_min / st.h_max, float(st.max_steps))
    return {"cpu_s_min": steps * STEP_SECONDS_FLOOR * (1 + st.exponents),
            "memory_bytes": st.max_poincare * (1 + dim) * 8}


def free_bytes(directory):
    """Free bytes on the file system of ``directory`` (or of its nearest existing parent); None
    where that cannot be read."""
    import shutil
    d = Path(directory)
    while not d.exists() and d != d.parent:
        d = d.parent
    try:
        return shutil.disk_usage(d).free
    except OSError:
        return None


def check_chunk_resources(scene, k, n, out, memory=None, free=None):
    """Refuse (``InputError``) a chunk whose records cannot fit this node's memory, or whose file
    cannot fit the free space at ``out`` even without its compressible part, before any point is
    computed. ``memory``/``free``: the limits to check against (default: this machine's)."""
    start, stop = scene.chunk_bounds(k, n)
    est = estimate(scene, 1)
    per_unit = est["n_points"] // max(1, scene.n_units)
    points = (stop - start) * per_unit
    need_mem = CHUNK_MEMORY_FACTOR * points * est["bytes_per_point"]
    memory = memory_limit_bytes() if memory is None else memory
    one = point_cost(scene.settings, scene.system.dim)["memory_bytes"]
    if memory is not None and one > memory:
        raise InputError("settings.max_poincare", f"{scene.settings.max_poincare} section points take "
                         f"{format_bytes(one)} per point, this node has {format_bytes(memory)}",
                         f"max_poincare <= {memory // (8 * (1 + scene.system.dim))}")
    cost = (f"{points} points, at least {format_seconds(est['cpu_s_min'] * points / max(1, est['n_points']))} "
            f"of computing")
    if memory is not None and need_mem > memory:
        smallest = -(-scene.n_units * need_mem // max(1, (stop - start) * memory))
        field = "settings.max_poincare" if scene.needs.poincare else "--chunk"
        raise InputError(field, f"chunk {k}/{n} ({cost}) would need about {format_bytes(need_mem)} of memory on "
                         f"rank 0 (the records and their padded arrays, {format_bytes(est['bytes_per_point'])} "
                         f"a point) but this node has {format_bytes(memory)}",
                         f"more chunks (--chunk K/N with N >= {smallest}), or a smaller settings.max_poincare")
    free = free_bytes(Path(out).parent) if free is None else free
    need_disk = points * bytes_per_point(Catalogue(scene), compressible=False)
    if free is not None and need_disk > free:
        raise InputError("--out", f"chunk {k}/{n} ({cost}) needs at least {format_bytes(need_disk)} on disk, "
                         f"{format_bytes(free)} are free at {str(Path(out).parent)!r}",
                         "a file system with room for it, or more chunks")
    return est


def check_merge_resources(scene, paths, out):
    """Refuse a merge that cannot fit: the atlas takes about what its chunks take on disk (the
    same variables, compressed alike); the merge holds the grid's owner index (4 bytes a point)
    and the largest variable of one chunk in memory."""
    sizes = [p.stat().st_size for p in paths if p.exists()]
    free = free_bytes(Path(out).parent)
    # a margin: HDF5 must not meet a full disk (after a failed write it cannot close the file,
    # and the process crashes at exit), so refuse where the atlas might not fit
    need = int(1.25 * sum(sizes)) + (1 << 20)
    if free is not None and need > free:
        raise InputError("--out", f"the atlas needs about {format_bytes(need)} (its {len(paths)} chunk(s) take "
                         f"{format_bytes(sum(sizes))}), {format_bytes(free)} are free at {str(Path(out).parent)!r}",
                         "a file system with room for the atlas")
    memory = memory_limit_bytes()
    catalogue = Catalogue(scene)
    largest = max((STRING_BYTES if v.dtype == "str" else np.dtype(v.dtype).itemsize)
                  * int(np.prod(catalogue.shape_of(v), dtype=np.int64)) for v in catalogue.variables)
    n_points = estimate(scene)["n_points"]
    need = 4 * n_points + largest * -(-n_points // max(1, len(paths)))     # a lower bound
    if memory is not None and need > memory:
        raise InputError("CHUNK", f"merging needs about {format_bytes(need)} of memory (the grid's index and the "
                         f"largest chunk), this node has {format_bytes(memory)}", "smaller chunks, or a bigger node")
