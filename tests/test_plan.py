"""The workflow's plan (stickslip_core.plan) without Snakemake: the chunk table of the default
config against the sweep command's own keys, what each figure makes a scene compute, dry
friction, the config defaults, and bad configs refused by the key that is wrong."""
import copy
import math
from pathlib import Path

import pytest
import yaml

from stickslip_core import plan
from stickslip_core.cli import main as cli
from stickslip_core.errors import InputError
from stickslip_core.scene import fill_defaults

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
TINY = yaml.safe_load((ROOT / "config" / "test.yaml").read_text())


def build(config, **changes):
    config = copy.deepcopy(config)
    config.update(changes)
    return plan.build(config, ROOT)


def tiny_scene(**entry):
    """The test config's fig28 entry with ``entry`` changed, alone."""
    return {"fig28": dict(TINY["scenes"]["fig28"], **entry)}


@pytest.fixture(scope="module")
def default_plan():
    return plan.build(DEFAULT, ROOT)


def test_the_default_config_cuts_each_scene_into_ceil_points_over_chunk_size_chunks(default_plan):
    for name, entry in DEFAULT["scenes"].items():
        points = math.prod(entry["grid"].values())       # every default scene resizes all its axes
        size = entry.get("chunk_size", DEFAULT["chunk_size"])
        assert len(default_plan.scene_chunks[name]) == math.ceil(points / size), name
    assert len(default_plan.chunks) == 16       # 1 + 2 + 1 + 3 + 1 chunks, smooth and dry apart


def test_chunk_keys_equal_the_keys_stickslip_sweep_computes_from_the_scene_the_job_writes(
        default_plan, tmp_path, capsys):
    for key, c in default_plan.chunks.items():
        path = tmp_path / f"{key}.yaml"
        path.write_text(default_plan.sweep_scene_text(key))
        assert cli(["sweep", str(path), "--chunk", default_plan.sweep_chunk(key), "--key"]) == 0
        assert capsys.readouterr().out.strip() == key, c.scene


def test_each_scenes_chunks_tile_its_units_in_order(default_plan):
    for name, keys in default_plan.scene_chunks.items():
        rows = [default_plan.chunks[k] for k in keys]
        assert [(r.k, r.n) for r in rows] == [(k, len(keys)) for k in range(len(keys))]
        assert rows[0].unit_start == 0 and rows[-1].unit_stop == default_plan.scenes[name].n_units
        assert all(a.unit_stop == b.unit_start for a, b in zip(rows, rows[1:]))
        assert all(r.path == f"results/chunks/{r.key}.nc" for r in rows)


def test_a_chunk_two_scenes_share_is_one_row_produced_by_the_first_scene():
    p = build(TINY, scenes={**tiny_scene(), "twin": TINY["scenes"]["fig28"]}, points=[])
    assert p.scene_chunks["twin"] == p.scene_chunks["fig28"] and len(p.scene_chunks["fig28"]) == 2
    assert len(p.chunks) == 2 and {c.scene for c in p.chunks.values()} == {"fig28"}
    assert p.sweep_about(p.scene_chunks["twin"][1]) == "fig28 chunk 2 of 2 (2 points)"


def test_dry_friction_is_the_exact_model_with_its_own_chunks(default_plan):
    dry, smooth = default_plan.scenes["fig28_dry"], default_plan.scenes["fig28"]
    assert dry.system.name == "stickslip_exact" and dry.settings.method == "exact"
    assert smooth.system.name == "stickslip" and smooth.settings.method != "exact"
    assert dry.document["params"] == smooth.document["params"] and dry.shape == smooth.shape
    assert not set(default_plan.scene_chunks["fig28_dry"]) & set(default_plan.scene_chunks["fig28"])


@pytest.mark.parametrize("figures, needs, stop_when_periodic, exponents", [
    (["bifurcation"], ["poincare"], True, 0),
    (["period_map"], [], True, 0),
    (["chaos_map"], ["lambda_max"], False, 1),
    (["regime_map"], ["regime", {"spectrum": 2}], False, 2),
    (["basin_map"], ["poincare"], True, 0),
    (["bifurcation", "chaos_map", "regime_map"], ["poincare", "lambda_max", "regime", {"spectrum": 2}], False, 2),
])
def test_the_figures_decide_what_a_scene_computes(figures, needs, stop_when_periodic, exponents):
    assert plan.figure_needs(figures, 4) == (needs, exponents)
    scene = build(TINY, scenes=tiny_scene(figures=figures), points=[]).scenes["fig28"]
    assert scene.document["needs"] == needs
    assert scene.settings.stop_when_periodic is stop_when_periodic and scene.settings.exponents == exponents
    # the config's target_stderr applies where exponents are averaged, and only there
    assert scene.settings.target_stderr == (TINY["target_stderr"] if exponents else 0.0)


def test_a_scene_without_figures_computes_what_its_file_says():
    entry = TINY["scenes"]["chaos_map"]
    with_figures = build(TINY, scenes={"m": entry}, points=[]).scenes["m"]
    without = build(TINY, scenes={"m": dict(entry, figures=[])}, points=[]).scenes["m"]
    from_file = yaml.safe_load((ROOT / entry["scene"]).read_text())
    assert without.document["needs"] == from_file["needs"] == ["lambda_max", "regime"]
    assert with_figures.document["needs"] == ["lambda_max", "regime", {"spectrum": 2}]
    assert without.settings.target_stderr == 0 and with_figures.settings.target_stderr == TINY["target_stderr"]


def test_the_entrys_settings_win_over_what_the_figures_imply():
    settings = dict(TINY["scenes"]["fig28"]["settings"], target_stderr=0.02)
    scene = build(TINY, scenes=tiny_scene(figures=["chaos_map"], settings=settings), points=[]).scenes["fig28"]
    assert scene.settings.target_stderr == 0.02


def test_defaults_come_from_the_config_schema_and_stay_out_of_the_overrides():
    minimal = {"scenes": {"fig28": {"scene": "config/scenes/fig28.yaml", "figures": ["bifurcation"],
                                    "grid": {"gamma": 4}}}}
    p = plan.build(minimal, ROOT)
    assert (p.results, p.logs, p.ranks, p.launcher, p.formats) == ("results", "logs", 2, "mpiexec", ["png", "pdf"])
    entry = p.config["scenes"]["fig28"]
    assert entry["friction"] == "smooth" and entry["coordinate"] == "y2"
    assert "settings" not in entry and "params" not in entry       # no scene-schema defaults filled in
    assert p.comparisons == {} and p.continuations == {} and p.points == {}
    assert len(p.scene_chunks["fig28"]) == 1                          # chunk_size 16
    assert "chunk_size" not in minimal and "friction" not in minimal["scenes"]["fig28"]   # the input untouched
    assert p.render_options("fig28", "bifurcation") == "--formats png,pdf --coordinate y2"


def test_fill_defaults_follows_local_references_only_when_given_the_definitions():
    sch = {"properties": {"a": {"$ref": "#/$defs/a"}, "b": {"$ref": "other.yaml#/x"},
                          "m": {"type": "object", "additionalProperties": {"$ref": "#/$defs/item"}}},
           "$defs": {"a": {"default": 1}, "item": {"properties": {"z": {"default": 3}}}}}
    doc = {"m": {"one": {}}}
    fill_defaults(doc, sch)
    assert doc == {"m": {"one": {}}}
    fill_defaults(doc, sch, sch["$defs"])
    assert doc == {"a": 1, "m": {"one": {"z": 3}}}


@pytest.mark.parametrize("change, field", [
    (lambda c: c["scenes"]["fig28"].update(grid={"xi2": 5}), "scenes.fig28.grid.xi2"),
    (lambda c: c["scenes"]["fig28"].update(scene="config/scenes/missing.yaml"), "scenes.fig28.scene"),
    (lambda c: c["scenes"]["fig28"].update(settings={"h_max": -1}), "scenes.fig28"),
    (lambda c: c["scenes"]["fig28"].update(overlay="nowhere"), "scenes.fig28.overlay"),
    (lambda c: c.update(comparisons={"cmp": {"a": "fig28", "b": "nowhere"}}), "comparisons.cmp.b"),
    (lambda c: c.update(comparisons={"fig28": {"a": "fig28", "b": "chaos_map"}}), "comparisons.fig28"),
    (lambda c: c.update(continuations={"c": {"from": "nowhere", "at": {"gamma": 0.2}, "range": [0.1, 0.3]}}),
     "continuations.c.from"),
    (lambda c: c.update(points=["nowhere"]), "points"),
])
def test_a_bad_config_is_refused_naming_its_key(change, field):
    config = copy.deepcopy(TINY)
    change(config)
    with pytest.raises(InputError) as err:
        plan.build(config, ROOT)
    assert err.value.field == field, str(err.value)


def test_a_point_figure_gets_every_parameter_and_its_initial_state_in_state_order():
    p = build(TINY)
    point = p.points["fig10_short"]
    assert point.args.startswith("--system stickslip -p xi1=1.0 ")
    assert "-p gamma=3.0" in point.args and "--x0=0.0,0.0,0.0,0.0" in point.args
    assert "--exponents 4" in point.args and "--set time=50" in point.args
    assert point.outputs[0] == "results/test/fig10_short/point.json" and len(point.outputs) == 9


def test_an_unknown_state_of_a_point_is_refused_naming_the_point(tmp_path):
    points = yaml.safe_load((ROOT / "config" / "scenes" / "points_test.yaml").read_text())
    points["fig10_short"]["x0"] = {"y1": 0, "y3": 1}
    path = tmp_path / "points.yaml"
    path.write_text(yaml.safe_dump(points))
    with pytest.raises(InputError) as err:
        build(TINY, points_file=str(path))
    assert err.value.field == "points_file" and "fig10_short.x0.y3" in str(err.value)


def test_a_broken_points_or_scene_file_is_refused_naming_the_file_and_line(tmp_path):
    points = tmp_path / "points.yaml"
    points.write_text("fig10_short:\n  scene: x\n  params: {gamma: 3\n")
    with pytest.raises(InputError) as err:
        build(TINY, points_file=str(points))
    assert err.value.field == "points_file" and f"{points}, line 4" in str(err.value), str(err.value)
    scene = tmp_path / "scene.yaml"
    scene.write_text("name: s\nsweep:\n  - param: xi2\n    values: [1, 2\n")
    with pytest.raises(InputError) as err:
        build(TINY, scenes=tiny_scene(scene=str(scene)))
    assert err.value.field == "scenes.fig28.scene" and f"{scene}, line 5" in str(err.value), str(err.value)
    assert "<unicode string>" not in str(err.value)


def test_targets_are_every_figure_summary_and_point_file():
    p = build(TINY)
    figures = [f"results/test/{n}/figures/{fig}.png" for n, e in TINY["scenes"].items() for fig in e["figures"]]
    assert set(p.targets()) == set(figures) | {f"results/test/{n}/summary.txt" for n in TINY["scenes"]} | set(
        p.points["fig10_short"].outputs)
    assert p.figure_files() == figures + [f for f in p.points["fig10_short"].outputs if not f.endswith(".json")]


def test_a_continuation_in_two_parameters_is_drawn_over_its_maps_atlas(default_plan):
    assert default_plan.continuation_names(two_parameters=True) == ["fig28_cycles"]
    assert "fig12a_cycles" in default_plan.continuation_names(two_parameters=False)
    opts = default_plan.continuation_options("fig28_cycles")
    assert "--param gamma --range 0.1,0.3" in opts and "--over-map results/chaos_xi2_gamma/atlas.nc" in opts
    assert "results/fig28_cycles/curves.png" in default_plan.continuation_outputs("fig28_cycles")


def test_an_unreadable_chunk_file_is_reported_and_left_where_it_is(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    p = build(TINY, points=[])
    bad = p.scene_chunks["fig28"][1]
    Path(p.chunk_path(bad)).parent.mkdir(parents=True)
    Path(p.chunk_path(bad)).write_bytes(b"not a chunk")
    said = []
    assert p.corrupt_chunks(log=said.append) == {bad}
    assert len(said) == 1 and bad in said[0] and Path(p.chunk_path(bad)).read_bytes() == b"not a chunk"
    assert not list(Path(p.chunk_path(bad)).parent.glob("*.corrupt"))


def _script(path):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("#!/bin/sh\n")
    path.chmod(0o755)
    return path


def test_the_jobs_command_is_the_one_beside_snakemakes_python_before_path(tmp_path):
    venv, other = tmp_path / "venv" / "bin", tmp_path / "other"
    _script(venv / "stickslip")
    _script(other / "stickslip")
    assert plan.command_dir(python=venv / "python", path=str(other)) == str(venv)
    (venv / "stickslip").unlink()                   # a Python without the package: PATH's
    assert plan.command_dir(python=venv / "python", path=str(other)) == str(other)


def test_a_missing_command_names_every_place_it_was_looked_for(tmp_path):
    with pytest.raises(InputError) as info:
        plan.command_dir(python=tmp_path / "bin" / "python", path="/nowhere:/neither")
    text = str(info.value)
    assert "stickslip" in info.value.field and str(tmp_path / "bin") in text and "/nowhere:/neither" in text
