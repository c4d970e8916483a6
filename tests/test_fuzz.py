"""Bad input, by property-based fuzzing (hypothesis): scene documents and YAML text, the
workflow's config, and the arguments of `stickslip point`, `sweep`, `merge`, `info` and
`render`. The properties:

* every refused input raises ``InputError`` (the CLI: exit code 2) with one line that names the
  field and what is allowed -- never another exception, never a traceback;
* every accepted input is what it says: finite parameters and states, strictly increasing
  finite axes within the size limits, a normalized scene that reads back the same, and the CLI
  runs exactly the parameters, settings and chunk it was given;
* hand-picked cases: NaN, inf and huge values, grids of zero or one point, repeated and
  unsorted values, absurd sizes (refused with an estimate), files that are not ours.

The point kernel is replaced by a recording stub where a run would be accepted (the properties
concern what reaches it). ``benchmarks/faults.py`` runs the same checks with many more examples
and counts them for docs/reliability.md.
"""
import contextlib
import copy
import io
import math
import shlex
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, example, given, settings, strategies as st

from stickslip_core.errors import InputError
from stickslip_core.scene import MAX_AXIS_POINTS, MAX_GRID_POINTS, Scene, example_scene_path, yaml_load

ROOT = Path(__file__).resolve().parents[1]
FUZZ = settings(max_examples=30, deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much,
                                       HealthCheck.function_scoped_fixture])

# --------------------------------------------------------------------------- scene documents

BASES = [
    yaml_load(example_scene_path().read_text()),
    {"name": "follow", "system": "stickslip", "params": {"eps": 100.0, "xi2": 1.3},
     "x0": {"y1": 0.1}, "sweep": [{"param": "v0", "linspace": [2.0, 7.0, 11]}], "mode": "follow",
     "follow": {"axis": "v0", "direction": "both"}, "needs": ["lambda_max", "stick_fraction", "regime"],
     "settings": {"method": "dp5", "transient": 100, "time": 100, "n_history": 20}},
    {"name": "lorenz", "system": "lorenz", "params": {"sigma": 16.0, "b": 4.0},
     "sweep": [{"param": "r", "values": [40.0, 45.0]}], "needs": [{"spectrum": 3}, "regime", "poincare"],
     "settings": {"method": "dp5", "time": 100, "n_history": 20, "max_poincare": 256}},
]
KEYS = ["name", "title", "system", "params", "x0", "sweep", "mode", "follow", "needs", "settings", "param",
        "linspace", "logspace", "values", "axis", "direction", "spectrum", "method", "rtol", "atol", "h", "h_max",
        "transient", "time", "exponents", "section", "max_steps", "max_poincare", "max_wall", "n_history",
        "n_batches", "target_stderr", "stop_when_periodic", "xi1", "xi2", "gamma", "eps", "y1", "bogus", ""]
SPECIAL = [math.nan, math.inf, -math.inf, 0.0, -0.0, 1e308, -1e308, 5e-324, 1e-300, 10 ** 19, 2 ** 63, -1, 1, 0.5,
           3, 1e7 + 1, 10 ** 9, "", "nan", "1e-8", "fixed", "follow", "dp5", "y1dot=0:-", True, False, None]
SCALARS = st.one_of(st.sampled_from(SPECIAL), st.integers(-10 ** 30, 10 ** 30),
                    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8), st.booleans(), st.none())
VALUES = st.one_of(SCALARS, st.lists(SCALARS, max_size=4),
                   st.dictionaries(st.sampled_from(KEYS), SCALARS, max_size=3))


def _paths(doc, prefix=()):
    yield prefix
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield from _paths(v, prefix + (i,))


def _get(doc, path):
    for p in path:
        doc = doc[p]
    return doc


@st.composite
def scene_documents(draw):
    """A valid scene with 1-3 random mutations: a value replaced, a key deleted, a key added."""
    doc = copy.deepcopy(draw(st.sampled_from(BASES)))
    for _ in range(draw(st.integers(1, 3))):
        paths = list(_paths(doc))[1:]
        op = draw(st.sampled_from(["set", "set", "delete", "add"]))
        if op == "add" or not paths:
            holders = [p for p in _paths(doc) if isinstance(_get(doc, p), dict)]
            _get(doc, draw(st.sampled_from(holders)))[draw(st.sampled_from(KEYS))] = draw(VALUES)
            continue
        path = draw(st.sampled_from(paths))
        parent = _get(doc, path[:-1])
        if op == "delete":
            del parent[path[-1]]
        else:
            parent[path[-1]] = draw(VALUES)
    return doc


def one_line(text):
    return "\n" not in text.strip() and text.strip() != ""


def check_scene(doc):
    """The property of scene loading; returns "refused" or "valid" (AssertionError if violated)."""
    try:
        scene = Scene(doc)
    except InputError as exc:
        assert one_line(str(exc)), repr(str(exc))
        assert exc.field and exc.problem and exc.allowed, (exc.field, exc.problem, exc.allowed)
        return "refused"
    n = 1
    for a in scene.axes:
        assert a.values.dtype == np.float64 and np.all(np.isfinite(a.values)), a
        assert len(a.values) <= MAX_AXIS_POINTS and np.all(np.diff(a.values) > 0), a
        n *= len(a.values)
    assert 1 <= n <= MAX_GRID_POINTS and n * max(1, len(scene.directions)) == scene.n_points
    assert all(math.isfinite(v) for v in scene.params.values())
    assert np.all(np.isfinite(scene.x0)) and scene.x0.shape == (scene.system.dim,)
    for k, v in scene.settings.to_dict().items():
        assert not isinstance(v, float) or math.isfinite(v), (k, v)
    again = Scene.from_text(scene.to_yaml())           # the normalized scene reads back the same
    assert again.document == scene.document and again.settings == scene.settings
    return "valid"


@settings(FUZZ, max_examples=150)
@given(scene_documents())
def test_mutated_scenes_are_refused_by_field_or_valid(doc):
    check_scene(doc)


@settings(FUZZ, max_examples=100)
@given(st.one_of(st.text(max_size=200), st.binary(max_size=200).map(lambda b: b.decode("latin-1"))))
@example("{{}}")                    # a mapping as a key (found by this test once)
@example("? [1, 2]\n: 3")            # a sequence as a key
def test_arbitrary_text_is_a_scene_or_one_clear_error(text):
    try:
        doc = yaml_load(text)
    except InputError as exc:
        assert one_line(str(exc)) and exc.field == "scene"
        return
    check_scene(doc)


def _scene_with(**changes):
    doc = copy.deepcopy(BASES[0])
    doc.update(changes)
    return doc


@pytest.mark.parametrize("change, field, words", [
    ({"params": {"eps": math.nan}}, "params.eps", "finite"),
    ({"params": {"xi1": math.inf}}, "params.xi1", "finite"),
    ({"params": {"beta": -1e308}}, "params.beta", ">= 0"),
    ({"x0": [0.4, math.nan, 0, 0]}, "x0", "finite"),
    ({"x0": [1e400, 0, 0, 0]}, "x0", "finite"),
    ({"sweep": [{"param": "xi2", "linspace": [0.5, 1.5, 0]}]}, "sweep[0].linspace", ">= 1"),
    ({"sweep": [{"param": "xi2", "values": []}]}, "sweep[0].values", "at least 1"),
    ({"sweep": []}, "sweep", "at least 1"),
    ({"sweep": [{"param": "xi2", "values": [1.0, 1.0]}]}, "sweep[0].values", "strictly increasing"),
    ({"sweep": [{"param": "xi2", "values": [1.2, 1.0]}]}, "sweep[0].values", "strictly increasing"),
    ({"sweep": [{"param": "xi2", "values": [1.0, math.nan]}]}, "sweep[0].values", "finite"),
    ({"sweep": [{"param": "xi2", "linspace": [1.0, 1.0 + 1e-15, 50]}]}, "sweep[0].linspace", "repeated"),
    ({"sweep": [{"param": "xi2", "linspace": [1.5, 0.5, 3]}]}, "sweep[0].linspace", "start must be < stop"),
    ({"sweep": [{"param": "xi2", "linspace": [-1e308, 1e308, 3]}]}, "sweep[0].linspace", "non-finite"),
    ({"sweep": [{"param": "xi2", "linspace": [0.5, 1.5, 10 ** 12]}]}, "sweep[0].linspace", "points on one axis"),
    ({"sweep": [{"param": "xi2", "logspace": [0, 1, 3]}]}, "sweep[0].logspace", "> 0"),
    ({"sweep": [{"param": "xi2", "values": [1.0]}, {"param": "xi2", "values": [2.0]}]}, "sweep[1].param", "twice"),
    ({"settings": {"max_steps": 1e30}}, "settings.max_steps", "<="),
    ({"settings": {"time": math.inf}}, "settings.time", "finite"),
    ({"settings": {"rtol": math.nan}}, "settings.rtol", "finite"),
    ({"settings": {"max_poincare": 10 ** 9}}, "settings.max_poincare", "<="),
    ({"settings": {"n_history": 10 ** 12}}, "settings.n_history", "<="),
    ({"needs": ["regime", "regime"]}, "needs[1]", "twice"),
])
def test_hand_picked_bad_scenes_name_the_field(change, field, words):
    with pytest.raises(InputError) as err:
        Scene(_scene_with(**change))
    assert err.value.field.startswith(field), str(err.value)
    assert words in str(err.value) and err.value.allowed and one_line(str(err.value))


def test_one_point_grids_are_valid_scenes():
    for axis in ({"param": "xi2", "values": [1.2]}, {"param": "xi2", "linspace": [1.2, 1.2, 1]},
                 {"param": "xi2", "logspace": [0.5, 3.0, 1]}):
        scene = Scene(_scene_with(sweep=[axis]))
        assert scene.shape == (1,) and scene.n_units == 1 and check_scene(_scene_with(sweep=[axis])) == "valid"


@pytest.mark.parametrize("sweep, settings_, field, words", [
    ([{"param": "xi2", "linspace": [0.1, 2.1, 100000]}, {"param": "gamma", "linspace": [0.1, 2.1, 100000]}], {},
     "sweep", "1e+10 points"),
    ([{"param": "xi2", "linspace": [0.1, 2.1, 10 ** 6]}, {"param": "gamma", "linspace": [0.1, 2.1, 10 ** 4]}],
     {"time": 1e6}, "sweep", "CPU-days"),
    ([{"param": "xi2", "linspace": [0.1, 2.1, 10 ** 5]}, {"param": "gamma", "linspace": [0.1, 2.1, 10 ** 3]}],
     {"time": 1e5, "h_max": 0.01}, "settings", "CPU-days"),
])
def test_absurd_sizes_are_refused_with_an_estimate(sweep, settings_, field, words):
    with pytest.raises(InputError) as err:
        Scene(_scene_with(sweep=sweep, settings=dict(BASES[0]["settings"], **settings_)))
    text = str(err.value)
    assert err.value.field == field and words in text, text
    assert "atlas would take at least" in text and "computing it at least" in text


def test_a_chunk_too_large_for_memory_or_disk_is_refused_before_any_point(tmp_path):
    """The estimate (atlas.estimate) against given limits: memory for rank 0's records, disk for
    the part of the file that is not compressible; run_chunk refuses before computing."""
    from stickslip_core.atlas import check_chunk_resources, estimate
    from stickslip_core.sweep import SerialComm, run_chunk
    scene = Scene(_scene_with(settings=dict(BASES[0]["settings"], max_poincare=10 ** 6)))
    est = estimate(scene)
    assert est["bytes_per_point"] > 10 ** 6 * 5 * 8 and est["n_points"] == 25
    with pytest.raises(InputError) as err:
        check_chunk_resources(scene, 0, 1, tmp_path / "c.nc", memory=10 ** 9, free=10 ** 12)
    assert err.value.field == "settings.max_poincare" and "memory" in str(err.value)
    assert "N >= " in err.value.allowed
    check_chunk_resources(scene, 0, 1, tmp_path / "c.nc", memory=10 ** 12, free=10 ** 12)
    small = Scene(BASES[0])
    with pytest.raises(InputError) as err:
        check_chunk_resources(small, 0, 1, tmp_path / "c.nc", memory=10 ** 12, free=100)
    assert err.value.field == "--out" and "on disk" in str(err.value)

    calls = []
    with pytest.raises(InputError):
        run_chunk(Scene(_scene_with(settings=dict(BASES[0]["settings"], max_poincare=10 ** 8))), 0, 1,
                  tmp_path / "c.nc", comm=SerialComm(), progress="none",
                  compute=lambda *a: calls.append(a))
    assert calls == [] and not (tmp_path / "c.nc").exists()


# --------------------------------------------------------------------------- the workflow config

TEST_CONFIG = yaml.safe_load((ROOT / "config" / "test.yaml").read_text())


@st.composite
def configs(draw):
    cfg = copy.deepcopy(TEST_CONFIG)
    for _ in range(draw(st.integers(1, 2))):
        paths = list(_paths(cfg))[1:]
        path = draw(st.sampled_from(paths))
        parent = _get(cfg, path[:-1])
        if draw(st.booleans()):
            parent[path[-1]] = draw(VALUES)
        else:
            del parent[path[-1]]
    return cfg


@settings(FUZZ, max_examples=15)
@given(configs())
def test_mutated_configs_pass_or_fail_validation_with_a_workflow_error(cfg):
    from snakemake.exceptions import WorkflowError
    from snakemake.utils import validate
    try:
        validate(copy.deepcopy(cfg), str(ROOT / "workflow" / "schemas" / "config.schema.yaml"), set_default=False)
    except WorkflowError as exc:
        assert str(exc).strip()


# --------------------------------------------------------------------------- the CLI

class Recorder:
    def __init__(self):
        self.calls = []


def run_cli(argv, monkeypatch_setattr):
    """``stickslip ARGV`` in this process with the point kernel, the sweep and the figures
    stubbed; returns (exit code, stderr, recorder)."""
    from stickslip_core import point as point_mod, render as render_mod, sweep as sweep_mod
    from stickslip_core.cli import main
    rec = Recorder()

    def fake_point(system, params, x0, settings):
        rec.calls.append(("point", system, params, x0, settings))
        raise _Stop()

    def fake_chunk(scene, k, n, out, **kw):
        rec.calls.append(("sweep", scene, k, n, out))
        return None

    monkeypatch_setattr(point_mod, "compute_point", fake_point)
    monkeypatch_setattr(sweep_mod, "run_chunk", fake_chunk)
    monkeypatch_setattr(render_mod, "bifurcation_diagram", lambda *a, **k: [])
    monkeypatch_setattr(render_mod, "ATLAS_FIGURES", {k: (lambda *a, **kw: []) for k in render_mod.ATLAS_FIGURES})
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(list(argv))
        except SystemExit as exc:          # argparse
            code = exc.code
        except _Stop:
            code = 0
    return code, err.getvalue(), rec


class _Stop(Exception):
    """Raised by the stub kernel: the run was accepted and reached it."""


def check_cli_outcome(argv, code, err):
    assert "Traceback" not in err, err
    if code == 0:
        return "accepted"
    assert code in (1, 2), (argv, code, err)
    # progress lines of merge ("merged CHUNK ...") may come before the error
    lines = [ln for ln in err.strip().splitlines() if ln.strip() and not ln.startswith(("merged ", "wrote "))]
    assert len(lines) == 1 and lines[0].startswith("stickslip") and "error: " in lines[0], (argv, err)
    return "refused"


NUMBERS = st.one_of(st.sampled_from(["nan", "inf", "-inf", "1e400", "-1e-6", "0", "1", "2.5", "1e-300", "abc", "",
                                     "1e19", "0x10", " 3 ", "1_000"]),
                    st.floats(allow_nan=True, allow_infinity=True).map(repr), st.integers(-10 ** 20, 10 ** 20).map(str))
NAMES = st.sampled_from(["xi1", "xi2", "alpha0", "gamma", "eps", "beta2", "v0", "sigma", "bogus", "", "xi2 "])
SET_KEYS = st.sampled_from(["max_steps", "max_poincare", "n_history", "n_batches", "max_wall", "h_max", "escape_norm",
                            "stop_when_periodic", "tangent_in_error", "tangent_tol_factor", "exponents", "bogus", ""])
POINT_OPTIONS = st.one_of(
    st.tuples(st.just("-p"), st.tuples(NAMES, NUMBERS).map(lambda t: f"{t[0]}={t[1]}")),
    st.tuples(st.just("--system"), st.sampled_from(["stickslip", "lorenz", "stickslip_exact", "nope", ""])),
    st.tuples(st.just("--x0"), st.lists(NUMBERS, max_size=5).map(",".join)),
    st.tuples(st.sampled_from(["--transient", "--time", "--rtol", "--atol", "--h"]), NUMBERS),
    st.tuples(st.just("--exponents"), NUMBERS),
    st.tuples(st.just("--method"), st.sampled_from(["dp5", "rk4", "auto", "exact", "ros34pw2", "euler", ""])),
    st.tuples(st.just("--section"), st.sampled_from(["y1dot=0:-", "y2=0.1:+", "y1=0:both", "q=0", "y1dot", "=:",
                                                      "y1dot=nan", "z=25:-", "y1dot=0:sideways"])),
    st.tuples(st.just("--set"), st.tuples(SET_KEYS, NUMBERS).map(lambda t: f"{t[0]}={t[1]}")),
    st.tuples(st.sampled_from(["--json", "--bogus", "stray"])),
)


@FUZZ
@given(st.lists(POINT_OPTIONS, max_size=6))
def test_point_arguments_are_run_as_given_or_refused_in_one_line(monkeypatch, options):
    argv = ["point"] + [w for opt in options for w in opt]
    with monkeypatch.context() as m:
        code, err, rec = run_cli(argv, m.setattr)
    outcome = check_cli_outcome(argv, code, err)
    if outcome == "accepted":
        assert len(rec.calls) == 1, (argv, err)
        _, system, params, x0, st_ = rec.calls[0]
        asked = {}
        for opt in options:
            if opt[0] == "-p":
                name, _, value = opt[1].partition("=")
                asked[name.strip()] = float(value)
        for name, value in asked.items():       # the kernel gets exactly what was asked
            assert params[name] == value, (argv, name, params[name])
        assert all(math.isfinite(v) for v in params.values())
        last = {opt[0]: opt[1] for opt in options if len(opt) == 2}
        for flag in ("--transient", "--time", "--rtol", "--atol", "--h"):
            if flag in last:
                assert getattr(st_, flag[2:]) == float(last[flag]), (argv, flag)
        assert x0 is None or np.all(np.isfinite(x0))
    else:
        assert rec.calls == []


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    return make_files(tmp_path_factory.mktemp("files"))


def make_files(d):
    """One of each in directory ``d``: a valid chunk and its atlas, a corrupted and a
    truncated chunk, files that are not ours."""
    import h5py
    import xarray as xr
    from stickslip_core.atlas import merge_chunks
    from stickslip_core.sweep import SerialComm, run_chunk
    d = Path(d)
    scene = Scene(dict(BASES[2], sweep=[{"param": "r", "values": [40.0]}],
                       settings=dict(BASES[2]["settings"], time=2.0, n_history=4, n_batches=2, transient=0)))
    (d / "scene.yaml").write_text(scene.to_yaml())
    run_chunk(scene, 0, 1, d / "chunk.nc", comm=SerialComm(), progress="none")
    merge_chunks([d / "chunk.nc"], d / "atlas.nc")
    (d / "corrupt.nc").write_bytes((d / "chunk.nc").read_bytes())
    with h5py.File(d / "corrupt.nc", "r+") as f:
        f["n_steps"][0] = 12345
    (d / "half.nc").write_bytes((d / "chunk.nc").read_bytes()[:3000])
    (d / "text.nc").write_text("not an atlas\n")
    (d / "empty.nc").write_bytes(b"")
    (d / "binary.yaml").write_bytes(bytes(range(256)))
    with h5py.File(d / "random.h5", "w") as f:
        f["x"] = np.arange(5)
    xr.Dataset({"a": ("x", [1.0, 2.0])}).to_netcdf(d / "other.nc", engine="h5netcdf")
    return d


FILE_NAMES = ["chunk.nc", "atlas.nc", "corrupt.nc", "half.nc", "text.nc", "empty.nc", "random.h5", "other.nc",
              "missing.nc", "scene.yaml", "binary.yaml"]


@pytest.mark.parametrize("command", ["info", "render", "merge", "sweep"])
@pytest.mark.parametrize("name", ["corrupt.nc", "half.nc", "text.nc", "empty.nc", "random.h5", "other.nc", "missing.nc",
                                  "binary.yaml"])
def test_files_that_are_not_ours_are_refused_by_name(monkeypatch, files, command, name):
    argv = {"info": ["info", files / name], "render": ["render", files / name, "--out", files / "figs"],
            "merge": ["merge", files / name, "--out", files / "merged.nc"],
            "sweep": ["sweep", files / name, "--out", files / "swept.nc"]}[command]
    if command in ("info", "render") and name in ("corrupt.nc",):
        argv[1] = files / "chunk.nc"               # a chunk given where an atlas is asked
    code, err, rec = run_cli([str(a) for a in argv], monkeypatch.setattr)
    assert check_cli_outcome(argv, code, err) == "refused" and code == 2, (argv, code, err)
    assert rec.calls == [] and not (files / "merged.nc").exists()


@FUZZ
@given(st.lists(st.sampled_from(FILE_NAMES), min_size=0, max_size=3), st.sampled_from(FILE_NAMES + [None]),
       st.sampled_from(["merge", "info", "render"]),
       st.lists(st.sampled_from(["--quiet", "--json", "--all", "--figures", "chaos_map,bogus", "--formats", "png,gif",
                                 "--dpi", "nan", "-1", "--coordinate", "y7", "--overlay", "text.nc"]), max_size=3))
def test_merge_info_render_arguments(monkeypatch, files, names, scene_name, command, extra):
    paths = [str(files / n) for n in names]
    if command == "merge":
        argv = ["merge", *paths, "--out", str(files / "fuzz_atlas.nc")]
        if scene_name:
            argv += ["--scene", str(files / scene_name)]
    else:
        argv = [command, *paths] + (["--out", str(files / "fuzz_figs")] if command == "render" else [])
    argv += [str(files / e) if e == "text.nc" else e for e in extra]
    out = files / "fuzz_atlas.nc"
    if out.exists():
        out.unlink()
    code, err, _ = run_cli(argv, monkeypatch.setattr)
    if check_cli_outcome(argv, code, err) == "accepted" and command == "merge":
        from stickslip_core.atlas import check_atlas
        check_atlas(out)            # only a complete atlas of ours is ever written
        assert set(names) <= {"chunk.nc"} and names, argv
    elif command == "merge":
        assert not out.exists()


CHUNKS = st.one_of(st.sampled_from(["0/1", "1/2", "0/0", "2/2", "-1/3", "1/", "/", "a/b", "0/1e9", "3/7", " 0/1",
                                    "0/99999999999999999999", "", "0.5/1"]),
                   st.tuples(st.integers(-3, 10), st.integers(-3, 10)).map(lambda t: f"{t[0]}/{t[1]}"))


@FUZZ
@given(st.sampled_from(FILE_NAMES), CHUNKS,
       st.lists(st.sampled_from([("--schedule", "cyclic"), ("--schedule", "random"), ("--progress", "none"),
                                 ("--progress", "loud"), ("--log-every", "nan"), ("--log-every", "x"),
                                 ("--expect-ranks", "2"), ("--expect-ranks", "two"), ("--key",), ("--out",)]),
                max_size=3))
def test_sweep_arguments(monkeypatch, files, name, chunk, extra):
    argv = ["sweep", str(files / name), "--chunk", chunk] + [w for opt in extra for w in opt]
    if ("--out",) not in extra:
        argv += ["--out", str(files / "fuzz_chunk.nc")]
    code, err, rec = run_cli(argv, monkeypatch.setattr)
    outcome = check_cli_outcome(argv, code, err)
    calls = [c for c in rec.calls if c[0] == "sweep"]
    if outcome == "accepted" and ("--key",) not in extra:
        assert len(calls) == 1
        _, scene, k, n, _ = calls[0]
        kk, _, nn = chunk.partition("/")
        assert (k, n) == (int(kk), int(nn)) and 0 <= k < n and scene.name == "lorenz"
    elif outcome == "refused":
        assert calls == []


def test_hand_picked_cli_inputs_name_the_field(monkeypatch, files):
    cases = [
        (["point", "-p", "xi2=nan"], "-p.xi2"), (["point", "-p", "eps=1e400"], "-p.eps"),
        (["point", "--time", "inf"], "settings.time"), (["point", "--transient", "-inf"], "settings.transient"),
        (["point", "--set", "max_steps=1e30"], "settings.max_steps"), (["point", "--x0", "-0.1,nan,0,0"], "--x0"),
        (["point", "--set", "max_poincare=1e12"], "settings.max_poincare"),
        (["sweep", str(files / "scene.yaml"), "--chunk", "0/0", "--out", str(files / "x.nc")], "--chunk"),
        (["sweep", str(files / "scene.yaml"), "--chunk", "5/3", "--out", str(files / "x.nc")], "--chunk"),
        (["merge", str(files / "chunk.nc"), str(files / "chunk.nc"), "--out", str(files / "x.nc")], "overlap"),
        (["render", str(files / "atlas.nc"), "--out", str(files / "f"), "--figures", "pie"], "--figures"),
        (["render", str(files / "atlas.nc"), "--out", str(files / "f"), "--dpi", "nan"], "--dpi"),
        (["render", str(files / "atlas.nc"), "--out", str(files / "f"), "--overlay", str(files / "text.nc")],
         "--overlay"),
    ]
    for argv, field in cases:
        code, err, rec = run_cli(argv, monkeypatch.setattr)
        assert code == 2 and check_cli_outcome(argv, code, err) == "refused", (argv, code, err)
        assert field in err and "(allowed: " in err, (argv, err)
        assert rec.calls == [], argv


def test_cli_errors_are_one_line_in_a_real_process(files):
    """The console script itself (not main() in this process): exit code 2, one line."""
    import subprocess
    import sys
    stickslip = Path(sys.executable).parent / "stickslip"
    for args in (["info", str(files / "random.h5")], ["point", "--rtol", "-1e-6"],
                 ["merge", str(files / "half.nc"), "--out", str(files / "y.nc")]):
        r = subprocess.run([str(stickslip), *args], capture_output=True, text=True, timeout=120)
        assert r.returncode == 2, (args, r.returncode, r.stderr)
        assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr, (args, r.stderr)
        assert shlex.split(r.stderr)[0].startswith("stickslip"), r.stderr
