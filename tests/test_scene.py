"""Scenes: schema validation (every error names its field and what is allowed), defaults, the
grid, units and chunks, the needs -> settings mapping and the chunk content key."""
import copy
import dataclasses

import numpy as np
import pytest

from stickslip_core.errors import InputError
from stickslip_core.scene import Scene, example_scene_path, load_scene, schema, yaml_load
from stickslip_core.settings import METHOD_NAMES, Settings

BASE = {
    "name": "t",
    "system": "stickslip",
    "params": {"eps": 100.0},
    "sweep": [{"param": "xi2", "linspace": [0.8, 1.6, 5]}, {"param": "gamma", "values": [0.1, 0.3]}],
    "settings": {"method": "dp5", "transient": 20, "time": 100, "n_history": 20},
}


def scene(**changes):
    doc = copy.deepcopy(BASE)
    for k, v in changes.items():
        if v is None:
            doc.pop(k, None)
        else:
            doc[k] = v
    return Scene(doc)


# --------------------------------------------------------------------------- schema and defaults

def test_schema_settings_match_the_settings_dataclass():
    """The schema (shared with the workflow) lists every setting with Settings' own default, and
    the method enum is the library's; `exponents` is refused (needs decides it)."""
    props = schema()["properties"]["settings"]["properties"]
    defaults = Settings().to_dict()
    assert set(props) == set(defaults)
    for name, sub in props.items():
        if name == "exponents":
            assert sub["not"] == {}
            continue
        assert sub["default"] == defaults[name], name
        assert "description" in sub
    assert tuple(props["method"]["enum"]) == METHOD_NAMES


def test_defaults_filled_in_and_normalized_yaml_round_trips():
    s = Scene({"sweep": [{"param": "xi2", "values": [1.0]}]}, name="minimal")
    assert s.name == "minimal" and s.system.name == "stickslip" and s.mode == "fixed"
    # regime and lambda_max: one tangent vector; the system's default section named explicitly
    assert s.settings == dataclasses.replace(Settings(), exponents=1, section="y1dot=0:-")
    assert s.document["needs"] == ["poincare", "lambda_max", "stick_fraction", "regime"]
    np.testing.assert_array_equal(s.x0, s.system.default_x0)
    again = Scene.from_text(s.to_yaml())
    assert again.document == s.document and again.chunk_key(0, 1) == s.chunk_key(0, 1)


def test_example_scene_loads_and_yaml_reads_exponent_floats():
    s = load_scene(example_scene_path())
    assert s.dims == ("xi2", "gamma") and s.shape == (5, 5) and s.n_points == 25
    np.testing.assert_array_equal(s.coords["gamma"], np.geomspace(0.03, 3.0, 5))
    assert yaml_load("rtol: 1e-8\nn: 3\n") == {"rtol": 1e-8, "n": 3}


def test_a_yaml_syntax_error_names_the_file_and_the_line(tmp_path, capsys):
    """A scene file with a bracket left open: the error names the file and the line (not PyYAML's
    "<unicode string>"), as one InputError the CLI prints in one line with exit code 2."""
    from stickslip_core.cli import main
    path = tmp_path / "broken.yaml"
    path.write_text("name: broken\nparams:\n  eps: [1, 2\nsweep: []\n")
    with pytest.raises(InputError) as err:
        load_scene(path)
    assert err.value.field == "scene"
    assert f"{path}, line 4" in str(err.value) and "<unicode string>" not in str(err.value)
    assert main(["sweep", str(path), "--out", str(tmp_path / "c.nc")]) == 2
    line = capsys.readouterr().err.strip()
    assert "\n" not in line and f"{path}, line 4" in line
    path.write_text("name: a\nname: b\n")
    with pytest.raises(InputError) as err:
        load_scene(path)
    assert f"duplicate key ({path}, line 2" in str(err.value)
    with pytest.raises(InputError, match=r"not valid YAML: line 1, column 5"):      # text from no file
        yaml_load("a: b: c")


def test_x0_as_mapping_fills_zeros():
    s = scene(x0={"y1": -0.1, "y2": 0.2})
    np.testing.assert_array_equal(s.x0, [-0.1, 0.0, 0.2, 0.0])


# --------------------------------------------------------------------------- every validation error

def _axis(**kw):
    return [dict({"param": "xi2"}, **kw)]


ERRORS = [
    # (changes, expected field, text expected in the problem or the allowed values)
    (dict(colour="red"), "colour", "sweep"),
    (dict(sweep=None), "sweep", "missing"),
    (dict(name="a b"), "name", "letters"),
    (dict(system="duffing"), "system", "stickslip"),
    (dict(params={"foo": 1.0}), "params.foo", "xi1"),
    (dict(params={"gamma": "abc"}), "params.gamma", "number"),
    (dict(params={"xi1": -1.0}), "params.xi1", "> 0"),
    (dict(params={"xi2": 1.0}), "params.xi2", "swept"),
    (dict(sweep=[]), "sweep", "at least 1"),
    (dict(sweep=[{"param": "foo", "values": [1.0]}]), "sweep[0].param", "xi1"),
    (dict(sweep=_axis()), "sweep[0]", "exactly one of linspace, logspace, values"),
    (dict(sweep=_axis(values=[1.0], linspace=[1, 2, 3])), "sweep[0]", "exactly one of"),
    (dict(sweep=_axis(step=0.1, values=[1.0])), "sweep[0].step", "linspace"),
    (dict(sweep=_axis(linspace=[0.5, 1.5])), "sweep[0].linspace", "[start, stop, num]"),
    (dict(sweep=_axis(linspace=[1.5, 0.5, 3])), "sweep[0].linspace", "start < stop"),
    (dict(sweep=_axis(linspace=[0.5, 1.5, 0])), "sweep[0].linspace[2]", ">= 1"),
    (dict(sweep=_axis(logspace=[0.0, 1.0, 3])), "sweep[0].logspace[0]", "> 0"),
    (dict(sweep=_axis(values=[1.0, 0.9])), "sweep[0].values", "strictly increasing"),
    (dict(sweep=_axis(values=[])), "sweep[0].values", "non-empty"),
    (dict(sweep=_axis(linspace=[-1.0, 1.0, 3])), "sweep[0].linspace", "xi2=-1: must be > 0"),
    (dict(sweep=_axis(values=[1.0]) + _axis(values=[2.0])), "sweep[1].param", "once"),
    (dict(mode="sideways"), "mode", "fixed, follow"),
    (dict(follow={"axis": "xi2"}), "follow", "mode: follow"),
    (dict(mode="follow", follow={"axis": "beta"}), "follow.axis", "xi2, gamma"),
    (dict(mode="follow", follow={"direction": "left"}), "follow.direction", "up, down, both"),
    (dict(mode="follow", follow={"axis": "xi2", "speed": 1}), "follow.speed", "direction"),
    (dict(needs=["lyapunov"]), "needs[0]", "poincare, lambda_max, spectrum"),
    (dict(needs=[{"spectrum": 0}]), "needs[0]", "M >= 1"),
    (dict(needs=[{"spectrum": 5}]), "needs.spectrum", "1..4"),
    (dict(needs=["poincare", "poincare"]), "needs[1]", "once"),
    (dict(needs="poincare"), "needs", "array"),
    (dict(settings={"foo": 1}), "settings.foo", "rtol"),
    (dict(settings={"method": "euler"}), "settings.method", "dp5"),
    (dict(settings={"rtol": -1e-8}), "settings.rtol", "> 0"),
    (dict(settings={"rtol": 2.0}), "settings.rtol", "< 1"),
    (dict(settings={"transient": "long"}), "settings.transient", "number"),
    (dict(settings={"max_poincare": 0}), "settings.max_poincare", ">= 1"),
    (dict(settings={"tangent_in_error": "maybe"}), "settings.tangent_in_error", "boolean"),
    (dict(settings={"tangent_tol_factor": 0}), "settings.tangent_tol_factor", "> 0"),
    (dict(settings={"exponents": 2}), "settings.exponents", "needs"),
    (dict(settings={"n_history": 15}), "settings.n_history", "multiple of n_batches"),
    (dict(settings={"section": "y3=0:-"}), "settings.section", "y1, y1dot, y2, y2dot"),
    (dict(settings={"section": "y1dot=0:sideways"}), "settings.section", "+, -, both"),
    (dict(settings={"stop_when_periodic": True}), "settings.stop_when_periodic", "poincare"),
    (dict(needs=["poincare"], settings={"target_stderr": 0.01}), "settings.target_stderr", "0 when"),
    (dict(settings={"method": "exact"}), "settings.method", "stickslip_exact"),
    (dict(x0=[1.0, 2.0]), "x0", "4 comma-separated"),
    (dict(x0={"y3": 1.0}), "x0.y3", "y1, y1dot"),
    (dict(x0="origin"), "x0", "a list of numbers"),
    (dict(x0=[0.0, float("nan"), 0.0, 0.0]), "x0", "finite"),
]


@pytest.mark.parametrize("changes, field, text", ERRORS, ids=[e[1] + ":" + e[2] for e in ERRORS])
def test_every_validation_error_names_field_and_allowed(changes, field, text):
    with pytest.raises(InputError) as info:
        scene(**changes)
    err = info.value
    assert err.field == field, str(err)
    assert str(err).startswith(f"{field}: ")
    assert text in str(err), str(err)


def test_yaml_level_errors():
    with pytest.raises(InputError) as info:
        Scene.from_text("sweep:\n  - {param: xi2, values: [1.0]}\nparams: {gamma: 0.3, gamma: 0.4}\n")
    assert info.value.field == "gamma" and "duplicate key" in str(info.value)
    with pytest.raises(InputError) as info:
        Scene.from_text("- just\n- a list\n")
    assert info.value.field == "scene" and "mapping" in str(info.value)
    with pytest.raises(InputError) as info:
        Scene.from_text("sweep: [unclosed\n")
    assert info.value.field == "scene" and "YAML" in str(info.value)
    with pytest.raises(InputError) as info:
        load_scene("/nonexistent/scene.yaml")
    assert info.value.field == "scene"


def test_section_defaults_to_the_systems_and_is_checked_against_its_states():
    doc = {"system": "lorenz", "sweep": [{"param": "r", "values": [28.0]}], "needs": ["lambda_max"]}
    from stickslip_core.systems import get_system
    assert Scene(doc).settings.section == get_system("lorenz").default_section
    assert Scene(dict(doc, settings={"section": "z=27:-"})).settings.section == "z=27:-"
    with pytest.raises(InputError) as info:
        Scene(dict(doc, settings={"section": "y1dot=0:-"}))
    assert info.value.field == "settings.section" and "x, y, z" in str(info.value)


# --------------------------------------------------------------------------- needs -> settings

@pytest.mark.parametrize("needs, exponents, spectrum", [
    (["poincare"], 0, 0),
    (["poincare", "stick_fraction"], 0, 0),
    (["lambda_max"], 1, 0),
    (["regime"], 1, 0),
    (["spectrum"], 4, 4),
    ([{"spectrum": 2}, "regime"], 2, 2),
])
def test_needs_map_onto_tangent_vectors(needs, exponents, spectrum):
    s = scene(needs=needs)
    assert s.settings.exponents == exponents and s.needs.spectrum == spectrum


def test_bifurcation_only_scene_may_stop_when_periodic():
    s = scene(needs=["poincare"], settings=dict(BASE["settings"], stop_when_periodic=True))
    assert s.settings.stop_when_periodic and s.settings.exponents == 0


# --------------------------------------------------------------------------- grid, units, chunks

def test_grid_points_cover_the_product_once_with_full_parameters():
    s = scene()
    pts = list(s.points())
    assert len(pts) == s.n_points == 10 and len({p.index for p in pts}) == 10
    for p in pts:
        assert p.params["xi2"] == s.coords["xi2"][p.index[0]] and p.params["gamma"] == s.coords["gamma"][p.index[1]]
        assert p.params["eps"] == 100.0 and p.params["v0"] == s.system.defaults["v0"] and p.branch == ""


@pytest.mark.parametrize("n", [1, 2, 3, 7, 10, 13])
def test_chunks_tile_the_units_exactly_once(n):
    s = scene()
    chunks = [s.chunk(k, n) for k in range(n)]
    units = [u.index for c in chunks for u in c.units]
    assert units == list(range(s.n_units))
    sizes = [len(c.units) for c in chunks]
    assert max(sizes) - min(sizes) <= 1
    assert sorted(p.index for c in chunks for p in c.points) == sorted(p.index for p in s.points())


def test_follow_units_are_whole_lines_in_continuation_order():
    s = scene(mode="follow", follow={"axis": "xi2", "direction": "both"})
    assert s.dims == ("branch", "xi2", "gamma") and s.shape == (2, 5, 2) and s.unit_shape == (2, 2)
    units = list(s.units())
    assert len(units) == 4
    for u in units:
        xs = [p.params["xi2"] for p in u.points]
        assert len(xs) == 5 and len({p.params["gamma"] for p in u.points}) == 1
        assert xs == (sorted(xs) if u.points[0].branch == "up" else sorted(xs, reverse=True))
        assert all(p.index[0] == ("up", "down").index(p.branch) for p in u.points)
    # a chunk never splits a line
    for n in (1, 2, 3, 4):
        for k in range(n):
            assert all(len(u.points) == 5 for u in s.chunk(k, n).units)


def test_chunk_bounds_are_checked():
    s = scene()
    for k, n in ((3, 3), (-1, 2), (0, 0)):
        with pytest.raises(InputError) as info:
            s.chunk(k, n)
        assert info.value.field == "--chunk"


def test_chunk_key_is_a_content_hash():
    a = scene()
    assert a.chunk_key(0, 2) == scene().chunk_key(0, 2)
    assert a.chunk_key(0, 2) != a.chunk_key(1, 2)
    assert scene(settings=dict(BASE["settings"], rtol=1e-9)).chunk_key(0, 2) != a.chunk_key(0, 2)
    assert scene(needs=["lambda_max"]).chunk_key(0, 2) != a.chunk_key(0, 2)
    assert scene(x0=[0.1, 0, 0, 0]).chunk_key(0, 2) != a.chunk_key(0, 2)
    # a one-parameter scene (gamma fixed) and a two-parameter scene whose first chunk holds the
    # same points in the same order, with another name and title: the same key
    one = scene(name="one", title="other", params={"eps": 100.0, "gamma": 0.1},
                sweep=[{"param": "xi2", "linspace": [0.8, 1.6, 5]}])
    two = scene(name="two", sweep=[{"param": "xi2", "linspace": [0.8, 1.6, 5]}, {"param": "gamma", "values": [0.1]}])
    assert one.chunk_key(0, 1) == two.chunk_key(0, 1)
    assert scene(mode="follow", follow={"axis": "xi2"}).chunk_key(0, 1) != a.chunk_key(0, 1)


def test_sweep_cli_prints_the_chunk_key(capsys):
    from stickslip_core.cli import main
    assert main(["sweep", str(example_scene_path()), "--chunk", "1/3", "--key"]) == 0
    assert capsys.readouterr().out.strip() == load_scene(example_scene_path()).chunk_key(1, 3)
    assert main(["sweep", str(example_scene_path()), "--chunk", "3/3", "--key"]) == 2
    assert "--chunk" in capsys.readouterr().err
