"""Atlas files: round trip against the point kernel, CF metadata and provenance, the merge's
tiling checks and bounded memory, the query helpers, `stickslip info`, and the examples of
README.md ("Querying an atlas")."""
import json
import re
import shlex
import subprocess
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from stickslip_core import __version__, open_atlas
from stickslip_core.atlas import (STATUS, Catalogue, differences, format_summary, git_commit, merge_chunks,
                                  poincare_points, summary, write_chunk)
from stickslip_core.cli import main
from stickslip_core.errors import InputError
from stickslip_core.point import compute_point
from stickslip_core.regimes import REGIMES
from stickslip_core.scene import Scene, example_scene_path, load_scene
from stickslip_core.sweep import SerialComm, run_chunk

ROOT = Path(__file__).resolve().parent.parent

LORENZ = {
    "name": "lorenz_spectrum",
    "system": "lorenz",
    "params": {"sigma": 16.0, "b": 4.0},
    "sweep": [{"param": "r", "values": [40.0, 45.0]}],
    "needs": ["spectrum", "regime", "poincare"],
    "settings": dict(method="dp5", rtol=1e-9, atol=1e-11, transient=20, time=100, n_history=20, max_poincare=256),
}


def sweep(scene, out, k=0, n=1, **kw):
    return run_chunk(scene, k, n, out, comm=SerialComm(), progress="none", **kw)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("tiny")
    scene = load_scene(example_scene_path())
    sweep(scene, tmp / "c.nc")
    merge_chunks([tmp / "c.nc"], tmp / "tiny_map.nc")
    return tmp / "tiny_map.nc"


@pytest.fixture(scope="module")
def lorenz(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("lorenz")
    scene = Scene(LORENZ)
    sweep(scene, tmp / "c.nc")
    merge_chunks([tmp / "c.nc"], tmp / "lorenz.nc")
    return scene, tmp / "lorenz.nc"


def test_round_trip_equals_the_point_kernel_and_sum_of_exponents_is_the_divergence(lorenz):
    """Each stored value is bitwise what compute_point returns for that point; and the stored
    spectrum sums to the Lorenz flow's constant divergence -(sigma + 1 + b)."""
    scene, path = lorenz
    with open_atlas(path) as ds:
        assert ds.spectrum.dims == ("r", "exponent") and ds.sizes["exponent"] == 3
        for r in scene.coords["r"]:
            res = compute_point(scene.system, dict(scene.params, r=float(r)), scene.x0, scene.settings)
            at = ds.sel(r=r)
            assert at.spectrum.values.tobytes() == res.exponents.tobytes()
            assert at.spectrum_stderr.values.tobytes() == res.exponents_stderr.tobytes()
            assert float(at.lambda_max) == res.exponents[0]
            assert str(at.regime.values) == res.regime and int(at.regime_code) == REGIMES.index(res.regime)
            assert int(at.period) == res.period and int(at.n_crossings) == res.n_crossings
            assert float(at.kaplan_yorke) == res.kaplan_yorke and float(at.divergence_mean) == res.divergence_mean
            assert at.x_final.values.tobytes() == res.x_final.tobytes()
            assert at.x_start.values.tobytes() == scene.x0.tobytes()
            assert int(at.n_steps) == res.n_steps and float(at.averaged_time) == res.averaged_time
            k = min(res.n_crossings, scene.settings.max_poincare)
            assert k > 10
            assert at.poincare.values[:k].tobytes() == res.poincare[:k, 1:].tobytes()
            assert at.poincare_t.values[:k].tobytes() == res.poincare[:k, 0].tobytes()
            assert np.all(np.isnan(at.poincare.values[k:]))
            assert str(at.status.values) == "ok"
            np.testing.assert_allclose(float(at.spectrum.sum()), -(16.0 + 1.0 + 4.0), rtol=1e-6)
            assert abs(float(at.divergence_mean) + 21.0) < 1e-9
        # Wolf et al. (1985): 1.37, 0.00, -22.37 at sigma=16, r=40, b=4 (a short average: stderr ~0.02)
        np.testing.assert_allclose(ds.spectrum.sel(r=40.0).values, [1.37, 0.0, -22.37], atol=0.1)
        assert str(ds.regime.sel(r=40.0).values) == "chaotic"


LORENZ_CYCLES = {
    "name": "lorenz_cycles",
    "system": "lorenz",
    "params": {"sigma": 10.0, "b": 8.0 / 3.0},
    "sweep": [{"param": "r", "values": [28.0, 350.0]}],
    "needs": ["spectrum", "regime"],
    "settings": dict(transient=200, time=100, section="x=0:-"),
}


def test_cycle_variables_round_trip_through_the_atlas(tmp_path):
    """A Lorenz sweep over a chaotic (r = 28) and a periodic (r = 350) point: the periodic one's
    cycle (period in time, section point, Floquet moduli and arguments on the ``multiplier``
    dimension) is stored bitwise as compute_point returns it, the chaotic one's is NaN; the
    product of the stored moduli is exp(-(sigma + 1 + b) T) (Liouville)."""
    scene = Scene(LORENZ_CYCLES)
    sweep(scene, tmp_path / "c.nc")
    merge_chunks([tmp_path / "c.nc"], tmp_path / "a.nc")
    with open_atlas(tmp_path / "a.nc") as ds:
        assert ds.floquet.dims == ("r", "multiplier") and ds.sizes["multiplier"] == 2
        assert ds.floquet.attrs["units"] == "1" and ds.floquet_argument.attrs["units"] == "rad"
        assert str(ds.regime.sel(r=28.0).values) == "chaotic"
        assert np.all(np.isnan(ds.floquet.sel(r=28.0).values)) and np.isnan(float(ds.cycle_time.sel(r=28.0)))
        res = compute_point(scene.system, dict(scene.params, r=350.0), scene.x0, scene.settings)
        at = ds.sel(r=350.0)
        assert str(at.regime.values) == "periodic" and int(at.period) == res.period
        assert float(at.cycle_time) == res.cycle.time
        assert at.cycle_point.values.tobytes() == res.cycle.point.tobytes()
        assert at.floquet.values.tobytes() == np.abs(res.cycle.multipliers).tobytes()
        assert at.floquet_argument.values.tobytes() == np.angle(res.cycle.multipliers).tobytes()
        want = np.exp(-(10.0 + 1.0 + 8.0 / 3.0) * float(at.cycle_time))
        assert abs(float(np.prod(at.floquet.values)) / want - 1.0) < 1e-6


def test_cf_metadata_and_provenance(tiny):
    scene = load_scene(example_scene_path())
    raw = xr.open_dataset(tiny)                   # no engine argument (SPEC)
    with raw:
        for name, var in raw.variables.items():
            assert "long_name" in var.attrs, name
        assert raw.regime.dtype == np.int8 and raw.status.dtype == np.int8
        assert list(raw.regime.attrs["flag_values"]) == list(range(len(REGIMES)))
        assert raw.regime.attrs["flag_meanings"].split() == list(REGIMES)
        assert raw.status.attrs["flag_meanings"].split() == list(STATUS)
        assert raw.transversally_unstable.dtype == bool
        assert raw.poincare.dims == ("xi2", "gamma", "crossing", "state")
        assert list(raw.state.values) == ["y1", "y1dot", "y2", "y2dot"]
        a = raw.attrs
        assert a["Conventions"].startswith("CF-") and a["title"] == scene.title
        assert a["source"] == f"stickslip {__version__}" and "stickslip merge" in a["history"]
        assert re.match(r"\d{4}-\d\d-\d\dT", a["date_created"])
        assert Scene.from_text(a["scene"]).chunk_key(0, 1) == scene.chunk_key(0, 1)
        for name, value in scene.fixed.items():
            assert a[name] == value, name
        assert "xi2" not in a and "gamma" not in a
        assert json.loads(a["settings"]) == scene.settings.to_dict()
        assert int(np.atleast_1d(a["mpi_size"])[0]) == 1
        if (ROOT / ".git").exists():
            assert re.fullmatch(r"[0-9a-f]{40}", a["git_commit"])
    assert not list(tiny.parent.glob(".*tmp-*"))     # written under a temporary name, renamed


def _chunks(scene, tmp, n, prefix="c"):
    paths = []
    for k in range(n):
        paths.append(tmp / f"{prefix}{k}of{n}.nc")
        sweep(scene, paths[-1], k, n)
    return paths


def test_merge_refuses_overlaps_gaps_foreign_points_and_other_settings(tmp_path):
    doc = {"name": "small", "params": {"eps": 100.0}, "sweep": [{"param": "xi2", "values": [1.0, 1.2, 1.4]}],
           "needs": ["poincare"], "settings": dict(method="dp5", transient=5, time=20, n_history=10)}
    scene = Scene(doc)
    c = _chunks(scene, tmp_path, 2)
    out = tmp_path / "atlas.nc"
    cases = [
        ([c[0], c[0], c[1]], "overlap"),
        ([c[0]], "uncovered"),
    ]
    other = Scene(dict(doc, settings=dict(doc["settings"], rtol=1e-9)))
    sweep(other, tmp_path / "other.nc")
    cases.append(([c[0], tmp_path / "other.nc"], "rtol"))
    foreign = Scene(dict(doc, sweep=[{"param": "xi2", "values": [2.0]}]))
    sweep(foreign, tmp_path / "foreign.nc")
    cases.append((c + [tmp_path / "foreign.nc"], "xi2=2.0, not on the grid"))
    fixed = Scene(dict(doc, params={"eps": 100.0, "v0": 4.0}))
    sweep(fixed, tmp_path / "fixed.nc", 1, 2)
    cases.append(([c[0], tmp_path / "fixed.nc"], "not the fixed parameters"))
    for paths, text in cases:
        with pytest.raises(InputError) as info:
            merge_chunks(paths, out, scene=scene)
        assert text in str(info.value), str(info.value)
        assert not out.exists() and not list(tmp_path.glob(".*tmp-*"))
    assert main(["merge", str(c[0]), str(c[0]), "--out", str(out)]) == 2
    merge_chunks(c, out)
    with open_atlas(out) as ds:
        assert ds.sizes["xi2"] == 3 and np.all(ds.status.values == "ok")


def test_a_chunk_shared_by_two_scenes_fits_both(tmp_path):
    """A 1-D scene (gamma fixed) and a 2-D scene with one gamma value share their points, so the
    same chunk key; the chunk computed for one merges into the other's atlas, bitwise."""
    base = {"params": {"eps": 100.0}, "needs": ["poincare", "lambda_max"],
            "settings": dict(method="dp5", transient=5, time=20, n_history=10)}
    one = Scene(dict(base, name="one", params={"eps": 100.0, "gamma": 0.1},
                     sweep=[{"param": "xi2", "values": [1.0, 1.2]}]))
    two = Scene(dict(base, name="two", sweep=[{"param": "xi2", "values": [1.0, 1.2]}, {"param": "gamma", "values": [0.1]}]))
    assert one.chunk_key(0, 1) == two.chunk_key(0, 1)
    sweep(one, tmp_path / "one.nc")
    sweep(two, tmp_path / "two.nc")
    merge_chunks([tmp_path / "one.nc"], tmp_path / "a.nc", scene=two)
    merge_chunks([tmp_path / "two.nc"], tmp_path / "b.nc")
    assert differences(tmp_path / "a.nc", tmp_path / "b.nc") == []


def _synthetic_chunks(scene, tmp, n, seed=5, fill=None):
    """Chunk files with random Poincare data (incompressible), no integration; ``fill(record,
    rng, catalogue)`` changes each record further."""
    catalogue = Catalogue(scene)
    rng = np.random.default_rng(seed)
    paths = []
    for k in range(n):
        chunk = scene.chunk(k, n)
        recs = []
        for _ in chunk.points:
            r = catalogue.error_record(scene.x0, 0.0, "synthetic")
            r["poincare"] = rng.random((catalogue.n_cross, catalogue.n))
            r["poincare_t"] = rng.random(catalogue.n_cross)
            if fill:
                fill(r, rng, catalogue)
            recs.append(r)
        paths.append(write_chunk(tmp / f"s{k}of{n}.nc", scene, chunk, recs))
    return paths


def test_merge_memory_is_bounded_by_one_chunk(tmp_path):
    """Peak memory of a merge (numpy buffers, tracemalloc) scales with the chunk, not the atlas."""
    doc = {"name": "mem", "params": {"eps": 100.0}, "needs": ["poincare"],
           "sweep": [{"param": "xi2", "linspace": [0.5, 1.5, 20]}, {"param": "gamma", "linspace": [0.1, 1.0, 24]}],
           "settings": {"max_poincare": 128}}
    scene = Scene(doc)
    atlas_bytes = scene.n_points * 128 * 5 * 8               # poincare + poincare_t
    peaks = {}
    for n in (1, 4):
        paths = _synthetic_chunks(scene, tmp_path, n)
        tracemalloc.start()
        merge_chunks(paths, tmp_path / f"m{n}.nc")
        peaks[n] = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    assert differences(tmp_path / "m1.nc", tmp_path / "m4.nc", ignore_attrs=("history", "date_created", "n_chunks",
                                                                             "chunk_keys", "mpi_size")) == []
    assert peaks[1] > atlas_bytes                             # one chunk holds the whole grid
    assert peaks[4] < 0.45 * peaks[1], peaks                   # a quarter of it per chunk, plus overhead


def test_query_helpers(tiny):
    with open_atlas(tiny) as ds:
        p = poincare_points(ds, xi2=1.19, gamma=0.31)
        at = ds.sel(xi2=1.2, gamma=0.3, method="nearest")
        k = min(int(at.n_crossings), ds.sizes["crossing"])
        assert p.dims == ("crossing", "state") and p.sizes["crossing"] == k and not np.any(np.isnan(p.values))
        assert p.values.tobytes() == at.poincare.values[:k].tobytes()
        assert p.t.values.tobytes() == at.poincare_t.values[:k].tobytes()
        with pytest.raises(InputError):
            poincare_points(ds, xi2=1.2)              # gamma left open: not one point
        s = summary(ds)
    assert s["n_points"] == 25 and sum(s["regimes"]["all"].values()) == 25
    assert s["grid"]["gamma"] == {"size": 5, "min": 0.03, "max": 3.0}
    assert s["status"] == {"ok": 25} and s["failed"] == []
    assert s["cost"]["n_steps"]["max"] >= s["cost"]["n_steps"]["median"] > 0


def test_info_cli(tiny, capsys):
    assert main(["info", str(tiny)]) == 0
    out = capsys.readouterr().out
    assert "grid: xi2 5  x  gamma 5 = 25 points" in out and "regimes" in out and "cost wall_s" in out
    assert main(["info", str(tiny), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["n_points"] == 25
    assert main(["info", str(tiny.parent / "missing.nc")]) == 2


def test_follow_atlas_summary_counts_per_branch(tmp_path):
    doc = {"name": "f", "params": {"eps": 100.0}, "sweep": [{"param": "xi2", "values": [1.0, 1.2, 1.4]}],
           "mode": "follow", "follow": {"direction": "both"}, "needs": ["poincare"],
           "settings": dict(method="dp5", transient=5, time=20, n_history=10)}
    scene = Scene(doc)
    paths = _chunks(scene, tmp_path, 2)
    merge_chunks(paths, tmp_path / "f.nc")
    with open_atlas(tmp_path / "f.nc") as ds:
        assert ds.regime.dims == ("branch", "xi2")
        s = summary(ds)
        text = format_summary(s)
    assert set(s["regimes"]) == {"up", "down"} and all(sum(c.values()) == 3 for c in s["regimes"].values())
    assert "branch: up, down" in text


def test_docs_querying_examples_run(tiny, tmp_path, monkeypatch, capsys):
    """README.md's "Querying an atlas": its `stickslip` commands and Python blocks, in order, as written."""
    readme = (ROOT / "README.md").read_text()
    text = readme[readme.index("## Querying an atlas"):]
    text = text[:text.find("\n## ", 1)] if "\n## " in text[1:] else text
    assert 'ds.lambda_max.sel(xi2=1.2, gamma=0.3, method="nearest")' in text
    monkeypatch.chdir(tmp_path)
    blocks = re.findall(r"```(sh|python)\n(.*?)```", text, re.S)
    assert sum(1 for kind, _ in blocks if kind == "python") >= 6
    sh = [line for kind, b in blocks if kind == "sh" for line in b.splitlines()]
    for line in sh[:3]:                                        # the one-process commands
        args = shlex.split(line)
        assert args[0] == "stickslip"
        args = [str(ROOT / a) if a.endswith(".yaml") else a for a in args[1:]]
        assert main(args) == 0, line
    assert differences(tmp_path / "tiny_map.nc", tiny) == []
    namespace = {}
    for kind, code in blocks:
        if kind == "python":
            exec(compile(code, "README.md", "exec"), namespace)
    out = capsys.readouterr().out
    assert "chaotic points" in out and "points not ok" in out
    assert int(namespace["chaotic"].sum()) > 0            # the example has a non-empty chaotic subset
    assert namespace["diagram"].dims == ("xi2", "crossing")   # the bifurcation-diagram slice


def test_git_commit_is_read_from_a_branch_checkout_and_from_a_linked_worktree(tmp_path):
    """The provenance commit comes from .git without a git process: a branch's ref file, and in
    a linked worktree (whose .git is a file) the branch ref kept in the main repository."""
    def git(*args, cwd=tmp_path / "repo"):
        return subprocess.run(["git", *args], cwd=cwd, check=True, capture_output=True, text=True).stdout.strip()
    (tmp_path / "repo").mkdir()
    git("init", "-q", "-b", "main")
    (tmp_path / "repo" / "f").write_text("x")
    git("add", "f")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "c")
    head = git("rev-parse", "HEAD")
    assert git_commit(tmp_path / "repo") == head
    git("worktree", "add", "-q", "-b", "side", str(tmp_path / "wt"))
    assert (tmp_path / "wt" / ".git").is_file() and git_commit(tmp_path / "wt") == head
    assert git_commit(tmp_path / "nothing") == ""


def test_a_file_with_a_nan_fill_value_does_not_differ_from_its_copy(tmp_path):
    """``differences`` compares attributes by value, NaN equal to NaN: a float variable's
    _FillValue is NaN in every map xarray writes, and a file is identical to its copy."""
    ds = xr.Dataset({"v": ("x", np.array([1.0, np.nan]))}, coords={"x": [0.1, 0.2]})
    ds.to_netcdf(tmp_path / "a.nc", engine="h5netcdf")
    ds.to_netcdf(tmp_path / "b.nc", engine="h5netcdf")
    assert differences(tmp_path / "a.nc", tmp_path / "b.nc") == []
    ds.assign(v=("x", np.array([1.0, 2.0]))).to_netcdf(tmp_path / "c.nc", engine="h5netcdf")
    assert differences(tmp_path / "a.nc", tmp_path / "c.nc") == ["variable v: values differ (bitwise)"]


def _synthetic_atlas(tmp, shape=(3, 20), max_poincare=1024, n_chunks=3):
    """An atlas merged from chunks of synthetic records (random values, no integration)."""
    doc = {"name": "synthetic", "params": {"eps": 100.0}, "needs": ["regime", "lambda_max", "poincare"],
           "sweep": [{"param": "xi2", "linspace": [0.2, 2.0, shape[0]]},
                     {"param": "gamma", "linspace": [0.1, 2.0, shape[1]]}],
           "settings": {"max_poincare": max_poincare}}
    scene = Scene(doc)

    def fill(r, rng, catalogue):
        m = int(rng.integers(0, max_poincare + 1))           # crossings stored: some of the rows NaN
        r.update(status=0, lambda_max=rng.standard_normal(), n_crossings=m, x_final=rng.random(4),
                 poincare=r["poincare"][:m], poincare_t=r["poincare_t"][:m])
    paths = _synthetic_chunks(scene, tmp, n_chunks, seed=7, fill=fill)
    catalogue = Catalogue(scene)
    merge_chunks(paths, tmp / "synthetic.nc")
    return scene, catalogue, tmp / "synthetic.nc"


def test_chunks_hold_whole_points_fit_the_target_and_are_c_order_runs_of_the_grid():
    from hypothesis import given, settings, strategies as st
    from stickslip_core.atlas.storage import chunk_shape

    @settings(max_examples=200, deadline=None)
    @given(st.lists(st.integers(1, 3000), min_size=1, max_size=3), st.lists(st.integers(1, 300), max_size=2),
           st.sampled_from([1, 4, 8, 16]))
    def check(outer, inner, itemsize):
        c = chunk_shape(tuple(outer + inner), tuple(inner), itemsize=itemsize)
        assert c[len(outer):] == tuple(inner)                       # whole points
        grid = c[:len(outer)]
        assert all(1 <= g <= o for g, o in zip(grid, outer))
        point_bytes = itemsize * int(np.prod(inner))
        n = int(np.prod(grid))
        assert n == 1 or n * point_bytes <= 1 << 18                  # within the target, or one point
        partial = [i for i, (g, o) in enumerate(zip(grid, outer)) if g < o]
        if partial:                                                  # a run in C order: ones before it
            assert all(g == 1 for g in grid[:partial[-1]])
        if n * point_bytes * 2 <= 1 << 18:                           # room left: the whole grid
            assert grid == tuple(outer) or (partial and grid[partial[-1]] * point_bytes * 2 > 1 << 18)
    check()
    assert chunk_shape((0, 5), ()) is None and chunk_shape((4,), (4,)) is None


def test_every_per_point_variable_is_chunked_on_disk_and_dask_opens_it_lazily_in_those_blocks(tmp_path):
    """`xr.open_dataset(path, chunks={})` (the `dask` extra): the HDF5 chunks as dask blocks,
    values equal to an eager read bitwise, reductions equal to numpy's."""
    import h5py
    from stickslip_core.atlas.storage import chunk_shape
    scene, catalogue, path = _synthetic_atlas(tmp_path)
    with h5py.File(path, "r") as f:
        for var in catalogue.variables:
            shape = scene.shape + catalogue.shape_of(var)
            assert f[var.name].chunks is not None and f[var.name].chunks[:2] == \
                chunk_shape(shape, catalogue.shape_of(var), itemsize=f[var.name].dtype.itemsize)[:2], var.name
    assert h5py.File(path, "r")["poincare"].chunks == (1, 8, 1024, 4)     # 32 KiB a point: 8 in 256 KiB
    with xr.open_dataset(path, engine="h5netcdf") as eager, \
            xr.open_dataset(path, engine="h5netcdf", chunks={}) as lazy:
        assert lazy.poincare.chunks[:2] == ((1, 1, 1), (8, 8, 4))
        assert lazy.lambda_max.chunks == ((3,), (20,))
        for name in ("poincare", "lambda_max", "x_final", "n_crossings"):
            a, b = eager[name].values, lazy[name].compute().values
            assert a.tobytes() == b.tobytes(), name
        y2 = lazy.poincare.isel(crossing=0).sel(state="y2").mean()
        ref = np.nanmean(eager.poincare.isel(crossing=0).sel(state="y2").values)
        assert float(y2.compute()) == pytest.approx(float(ref), rel=1e-12)


def test_atlas_attributes_follow_cf_numbers_take_units_strings_none_flags_are_declared(tiny):
    """CF-1.10: a dimensionless number has units "1", a string variable and a flag none; each
    flag variable's flag_values and flag_meanings pair up and cover the stored codes; the swept
    axes' long names are the system's descriptions; references cite the paper and the methods."""
    import h5netcdf
    from stickslip_core.systems import get_system
    from stickslip_core.systems.stickslip import PARAM_LONG_NAMES
    scene = load_scene(example_scene_path())
    with h5netcdf.File(tiny, "r") as f:
        assert f.attrs["Conventions"] == "CF-1.10"
        refs = f.attrs["references"]
        assert "Awrejcewicz" in refs and "Olejnik" in refs and "2003" in refs and "Benettin" in refs
        method = scene.settings.method
        assert any(m in refs for m in ("Dormand & Prince", "Steinebach", "Rang & Angermann", "Kutta",
                                       "Leine")), (method, refs)
        flags = 0
        for name, v in f.variables.items():
            a = dict(v.attrs)
            assert a.get("long_name"), name
            if v.dtype.kind in "OSU":
                assert "units" not in a, f"string variable {name} has units {a.get('units')!r}"
            elif "flag_meanings" in a:
                flags += 1
                meanings, values = a["flag_meanings"].split(), np.asarray(a["flag_values"])
                assert "units" not in a and len(meanings) == len(values) == len(set(values.tolist())), name
                assert values.dtype == v.dtype and set(np.unique(v[...]).tolist()) <= set(values.tolist()), name
            else:
                assert a.get("units") in ("1", "rad", "s"), name
        assert flags == 3                                      # regime, status, transversally_unstable
        for axis in scene.axes:
            assert f.variables[axis.name].attrs["long_name"] == PARAM_LONG_NAMES[axis.name]
            assert axis.name in PARAM_LONG_NAMES[axis.name] and "swept" not in PARAM_LONG_NAMES[axis.name]
    assert set(PARAM_LONG_NAMES) == set(get_system("stickslip").param_names)
