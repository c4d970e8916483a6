"""The Snakemake workflow end to end on the tiny config (config/test.yaml), in a scratch
working directory: figures, atlases, what each scene computes, chunks shared between scenes,
a second run that does nothing, a killed run that resumes, config validation and --lint.

One full run (module fixture, ~30 s on 2 cores) serves most tests; each Snakemake call
starts a fresh interpreter, so the calls are few.
"""
import os
import re
import signal
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
SNAKEFILE = ROOT / "Snakefile"
TEST_CONFIG = ROOT / "config" / "test.yaml"
TINY = yaml.safe_load(TEST_CONFIG.read_text())
RESULTS = TINY["results"]

pytestmark = pytest.mark.timeout(600)


def _env():
    env = dict(os.environ)
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    return env


def snakemake_cmd(workdir, *args, config=TEST_CONFIG):
    return [sys.executable, "-m", "snakemake", "-s", str(SNAKEFILE), "--directory", str(workdir),
            "--configfile", str(config), "--cores", "2", *map(str, args)]


def snakemake(workdir, *args, config=TEST_CONFIG, check=True, timeout=400):
    r = subprocess.run(snakemake_cmd(workdir, *args, config=config), capture_output=True, text=True,
                       env=_env(), timeout=timeout)
    if check and r.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(map(str, args))} failed ({r.returncode}):\n"
                             f"{r.stdout[-4000:]}\n{r.stderr[-6000:]}")
    return r


def jobs_run(output):
    """Jobs per rule that a Snakemake run (or dry run) scheduled: its "Job stats" table."""
    counts, lines = {}, output.splitlines()
    for i, line in enumerate(lines):
        if line.strip() == "Job stats:":
            for row in lines[i + 3:]:
                parts = row.split()
                if len(parts) != 2 or not parts[1].isdigit() or parts[0] == "total":
                    break
                counts[parts[0]] = int(parts[1])
            break
    return counts


def write_config(path, **changes):
    cfg = yaml.safe_load(TEST_CONFIG.read_text())
    cfg.update(changes)
    path.write_text(yaml.safe_dump(cfg))
    return path


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    work = tmp_path_factory.mktemp("workflow")
    r = snakemake(work)
    return work, r.stdout + r.stderr


def test_figures_exist_and_are_not_blank(tiny_run):
    import matplotlib.image as mpimg
    work, log = tiny_run
    paths = [work / RESULTS / name / "figures" / f"{fig}.png"
             for name, entry in TINY["scenes"].items() for fig in entry["figures"]]
    paths += [work / RESULTS / name / f"{fig}.png" for name in TINY["points"]
              for fig in ("time_history", "phase_portraits", "poincare_map", "exponents")]
    for path in paths:
        assert path.is_file(), f"missing {path}"
        img = mpimg.imread(path)[..., :3]
        not_white = np.any(img < 0.95, axis=-1).mean()
        assert not_white > 0.02, f"{path} is blank ({100 * not_white:.2f}% drawn)"
        rgb = (np.round(img * 255).astype(np.int64) * [65536, 256, 1]).sum(axis=-1)
        assert len(np.unique(rgb)) > 8, f"{path} has almost no colours"
    assert "Figures (" in log and f"{RESULTS}/fig28/figures/bifurcation.png" in log


def test_point_figure_result(tiny_run):
    """A point figure's JSON: the full spectrum, whose sum is the mean divergence on the same
    trajectory (an identity of the QR method, independent of the averaging time)."""
    import json
    work, _ = tiny_run
    for name in TINY["points"]:
        r = json.loads((work / RESULTS / name / "point.json").read_text())
        assert r["status"] == "ok" and len(r["exponents"]) == 4
        assert r["exponents"] == sorted(r["exponents"], reverse=True)
        assert abs(sum(r["exponents"]) - r["divergence_mean"]) <= 1e-6 * abs(r["divergence_mean"])
        assert r["settings"]["time"] == 50 and r["params"]["gamma"] == 3


def test_atlases_open_and_hold_what_the_figures_need(tiny_run):
    import xarray as xr
    work, _ = tiny_run
    bif = xr.open_dataset(work / RESULTS / "fig28" / "atlas.nc")
    assert bif.sizes["gamma"] == TINY["scenes"]["fig28"]["grid"]["gamma"]
    # A bifurcation diagram needs no tangent vectors: no exponents computed or stored.
    assert "poincare" in bif and not ({"lambda_max", "spectrum"} & set(bif.data_vars))
    stored = np.isfinite(bif["poincare"].isel(state=0)).sum("crossing").values
    assert np.all(stored == np.minimum(bif["n_crossings"].values, bif.sizes["crossing"]))
    assert np.all(stored > 0)

    cmap = xr.open_dataset(work / RESULTS / "chaos_map" / "atlas.nc")
    xi2_spec, gamma_spec = TINY["scenes"]["chaos_map"]["grid"]["xi2"], TINY["scenes"]["chaos_map"]["grid"]["gamma"]
    assert cmap["lambda_max"].dims == ("xi2", "gamma")
    assert cmap["lambda_max"].shape == (xi2_spec[2], gamma_spec[2])
    np.testing.assert_allclose(cmap["xi2"].values, np.linspace(*xi2_spec))
    np.testing.assert_allclose(cmap["gamma"].values, np.linspace(*gamma_spec))
    # regime_map asks for two exponents (hyperchaos told from chaos); no section points stored.
    assert cmap.sizes["exponent"] == 2 and "poincare" not in cmap
    reg = cmap["regime"]
    failed = reg.values == reg.attrs["flag_values"][reg.attrs["flag_meanings"].split().index("failed")]
    lam = cmap["lambda_max"].values
    assert np.all(np.isfinite(lam[~failed])), lam
    assert np.all(np.isfinite(cmap["spectrum"].values[~failed]))
    # The exponents come out in descending order, lambda1 the first of the spectrum.
    spec = cmap["spectrum"].values[~failed]
    assert np.all(spec[:, 0] >= spec[:, 1] - 1e-12)


def test_atlas_point_equals_the_library_point(tiny_run):
    """The MPI sweep of the workflow gives bit for bit what compute_point gives for the resolved
    scene (the settings the workflow derived are the ones used)."""
    import xarray as xr
    from stickslip_core.point import compute_point
    from stickslip_core.scene import load_scene
    work, _ = tiny_run
    scene = load_scene(work / RESULTS / "fig28" / "scene.yaml")
    assert scene.settings.stop_when_periodic and scene.settings.exponents == 0
    assert scene.settings.transient == 20 and scene.settings.time == 40
    ds = xr.open_dataset(work / RESULTS / "fig28" / "atlas.nc")
    i = 2
    params = dict(scene.params, gamma=float(ds["gamma"].values[i]))
    r = compute_point(scene.system, params, scene.x0, scene.settings)
    assert int(ds["n_crossings"].values[i]) == r.n_crossings
    got = ds["poincare"].values[i, :r.poincare.shape[0]]
    np.testing.assert_array_equal(got, r.poincare[:, 1:])


def test_second_run_is_a_no_op(tiny_run):
    work, _ = tiny_run
    atlases = sorted((work / RESULTS).glob("*/atlas.nc"))
    before = {p: p.stat().st_mtime_ns for p in atlases}
    r = snakemake(work)
    out = r.stdout + r.stderr
    assert "Nothing to be done" in out, out[-3000:]
    assert jobs_run(out) == {}
    assert {p: p.stat().st_mtime_ns for p in atlases} == before


def test_killed_run_resumes_computing_only_missing_chunks(tiny_run, tmp_path):
    """A run killed (SIGKILL to its process group: a crash, an OOM kill, a cancelled batch job)
    once the first chunk's job has finished, as the second starts; after `--unlock`, the next
    run computes only the chunk not written and ends with the same atlas, bit for bit."""
    from stickslip_core.atlas import differences
    work_done, _ = tiny_run
    work = tmp_path / "killed"
    target = f"{RESULTS}/fig28/atlas.nc"
    chunks = work / RESULTS / "chunks"
    # Each sweep of the killed run waits 3 s before its ranks start, so that the kill surely
    # comes while the second one runs (the launcher is not part of a chunk's content: the run
    # that resumes uses the plain one and keeps the chunk written).
    slow = ["--config", "mpi={launcher: 'sleep 3 && mpiexec'}"]
    proc = subprocess.Popen(snakemake_cmd(work, target, *slow), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, env=_env(), start_new_session=True)
    lines, finished, started = [], threading.Event(), threading.Event()

    def read():
        for line in proc.stdout:
            lines.append(line)
            if "(Rule: sweep)" in line and line.startswith("Finished"):
                finished.set()
            elif finished.is_set() and ": sweep fig28 chunk" in line:
                started.set()

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    try:
        assert started.wait(240), "the second sweep did not start in time:\n" + "".join(lines)[-3000:]
        assert proc.poll() is None, "the run ended before it could be killed"
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(60)
    reader.join(10)
    first_out = "".join(lines)
    assert not (work / target).exists()
    kept = {p.name: p.stat().st_mtime_ns for p in chunks.glob("*.nc")}
    total = 2                              # fig28: 4 points, chunk_size 2
    assert len(kept) == 1, f"{len(kept)} chunk(s) kept:\n" + first_out[-2500:]
    snakemake(work, target, "--unlock")
    r = snakemake(work, target, "--rerun-incomplete")
    assert jobs_run(r.stdout + r.stderr).get("sweep") == total - len(kept), (r.stdout + r.stderr)[-3000:]
    assert {n: (chunks / n).stat().st_mtime_ns for n in kept} == kept
    assert differences(work / target, work_done / target) == []


def test_a_corrupt_chunk_is_moved_aside_and_computed_again_in_the_same_run(tiny_run, tmp_path):
    """A chunk file damaged after it was written (truncated) while its atlas is gone: a dry run
    reports it and leaves it; the run moves it to KEY.nc.corrupt, sweeps that chunk alone again
    and merges the same atlas, bit for bit."""
    import shutil
    from stickslip_core.atlas import differences
    from stickslip_core.scene import load_scene
    work_done, _ = tiny_run
    work = tmp_path / "corrupt"
    shutil.copytree(work_done, work, symlinks=True)
    target = f"{RESULTS}/fig28/atlas.nc"
    (work / target).unlink()
    key = load_scene(work / RESULTS / "fig28" / "scene.yaml").chunk_key(1, 2)
    victim = work / RESULTS / "chunks" / f"{key}.nc"
    data = victim.read_bytes()
    victim.write_bytes(data[: len(data) // 2])
    out = "".join(snakemake(work, target, "-n").stdout)
    assert f"{victim.name} is unusable; a real run moves it to {victim.name}.corrupt" in out, out[-3000:]
    assert victim.stat().st_size == len(data) // 2 and not list(victim.parent.glob("*.corrupt"))
    r = snakemake(work, target)
    out = r.stdout + r.stderr
    assert f"moved to {victim.name}.corrupt" in out, out[-3000:]
    assert len(re.findall(r"Finished jobid: \d+ \(Rule: sweep\)", out)) == 1, out[-3000:]
    assert (victim.parent / f"{victim.name}.corrupt").stat().st_size == len(data) // 2
    assert differences(work / target, work_done / target) == []


@pytest.fixture(scope="module")
def dry_run(tmp_path_factory):
    """A dry run (commands printed) of one scene per kind of figure, plus a twin of one."""
    cfg = yaml.safe_load(TEST_CONFIG.read_text())
    fig28, cmap = cfg["scenes"]["fig28"], cfg["scenes"]["chaos_map"]
    scenes = {
        "bif": dict(fig28, figures=["bifurcation"]),
        "twin": dict(fig28, figures=["bifurcation"]),     # same points and settings as bif
        "lam": dict(cmap, figures=["chaos_map"]),
        "lam1d": dict(fig28, figures=["chaos_map"]),
        "reg": dict(cmap, figures=["regime_map"]),
        "per": dict(fig28, figures=["period_map"]),
        "dry": dict(fig28, figures=["bifurcation"], friction="dry"),
        "own": dict(cmap, figures=["chaos_map"], settings=dict(cmap["settings"], target_stderr=0.02)),
    }
    tmp = tmp_path_factory.mktemp("dry")
    continuations = {"cont": {"from": "bif", "at": {"gamma": 0.2}, "range": [0.1, 0.3]},
                     "cont2": {"from": "bif", "at": {"gamma": 0.2}, "range": [0.1, 0.3],
                               "param2": {"name": "xi2", "range": [0.5, 1.5], "map": "lam"}}}
    config = write_config(tmp / "kinds.yaml", scenes=scenes, points=[], continuations=continuations)
    r = snakemake(tmp / "work", "-n", "--printshellcmds", config=config)
    return cfg, scenes, r.stdout + r.stderr


def test_figures_decide_what_each_scene_computes(dry_run):
    """The scenes the sweeps would run (printed by the dry run): needs and settings from the
    figures, the exact model for dry friction, the scene's own target_stderr kept."""
    import shlex
    cfg, scenes, out = dry_run
    docs = {}
    for piece in out.split("Shell command: ")[1:]:
        words = shlex.split(piece.split(" && ")[0])
        if words[:2] == ["printf", "%s"] and re.fullmatch(r".*/chunks/[0-9a-f]{20}\.yaml", words[-1]):
            doc = yaml.safe_load(words[2])
            docs[doc["name"]] = doc
    assert set(docs) == set(scenes) - {"twin"}          # twin's chunks are bif's
    assert docs["bif"]["needs"] == ["poincare"] and docs["bif"]["settings"]["stop_when_periodic"] is True
    assert docs["lam"]["needs"] == ["lambda_max"]
    assert docs["lam"]["settings"]["stop_when_periodic"] is False
    # The scene file's own settings (chaos_xi2_gamma.yaml: averaging up to max_time 12800) kept;
    # it sets no target_stderr, so the config's default applies.
    assert docs["lam"]["settings"]["max_time"] == 12800
    assert docs["lam"]["settings"]["target_stderr"] == cfg["target_stderr"]
    assert docs["lam1d"]["settings"]["target_stderr"] == cfg["target_stderr"]
    assert docs["reg"]["needs"] == ["regime", {"spectrum": 2}]
    assert docs["per"]["needs"] == [] and docs["per"]["settings"]["stop_when_periodic"] is True
    assert docs["dry"]["system"] == "stickslip_exact" and docs["dry"]["settings"]["method"] == "exact"
    assert docs["own"]["settings"]["target_stderr"] == 0.02
    assert all("title" not in d for d in docs.values())


def test_continuations_run_stickslip_continue_from_their_scenes_atlas(dry_run):
    """A continuation entry is one `stickslip continue` job from its scene's atlas; with param2 it
    continues the special points in two parameters over the map scene's atlas."""
    _, _, out = dry_run
    jobs = jobs_run(out)
    assert jobs.get("continuation") == 1 and jobs.get("continuation_two_parameters") == 1, jobs
    cmds = [c for c in out.split("Shell command: ")[1:] if c.startswith("stickslip continue")]
    assert len(cmds) == 2
    one = next(c for c in cmds if "/cont/" in c)
    two = next(c for c in cmds if "/cont2/" in c)
    assert "--from results/test/bif/atlas.nc --over results/test/bif/atlas.nc" in one and "--param gamma" in one
    assert "--param2 xi2" in two and "--over-map results/test/lam/atlas.nc" in two and "--range2 0.5,1.5" in two


def test_chunks_two_scenes_share_are_computed_once(dry_run):
    _, scenes, out = dry_run
    jobs = jobs_run(out)
    # bif and twin: 2 chunks in all; 1-D scenes of fig28's 4 points: 2 chunks each; the 3 x 3
    # maps: 1 chunk each.
    n_1d = sum(1 for n in scenes if n not in ("twin", "lam", "reg", "own"))
    assert jobs["sweep"] == 2 * n_1d + 3, jobs
    assert jobs["merge"] == len(scenes), jobs


@pytest.mark.parametrize("change, field", [
    ({"figures": ["bifurcation", "phase_portrait"]}, "figures"),
    ({"settings": {"rtol": 2}}, "rtol"),
    ({"grid": {"gamma": 0}}, "gamma"),
    ({"colour": "red"}, "colour"),
])
def test_schema_rejects_bad_scene_entries_naming_the_field(change, field):
    from snakemake.exceptions import WorkflowError
    from snakemake.utils import validate
    cfg = yaml.safe_load(TEST_CONFIG.read_text())
    cfg["scenes"]["fig28"].update(change)
    with pytest.raises(WorkflowError) as err:
        validate(cfg, str(ROOT / "workflow" / "schemas" / "config.schema.yaml"), set_default=False)
    text = str(err.value) + "".join(str(a) for a in err.value.args)
    assert field in text and "fig28" in text, text


def test_workflow_rejects_bad_config_naming_the_field(tmp_path):
    cfg = yaml.safe_load(TEST_CONFIG.read_text())
    cfg["scenes"]["fig28"]["grid"] = {"xi2": 5}          # fig28 sweeps gamma, not xi2
    config = tmp_path / "bad.yaml"
    config.write_text(yaml.safe_dump(cfg))
    r = snakemake(tmp_path / "work", "-n", config=config, check=False)
    assert r.returncode != 0
    assert "scenes.fig28.grid.xi2" in r.stdout + r.stderr, (r.stdout + r.stderr)[-3000:]


def test_lint_is_clean():
    r = subprocess.run([sys.executable, "-m", "snakemake", "-s", str(SNAKEFILE), "--directory", str(ROOT),
                        "--lint"], capture_output=True, text=True, env=_env(), timeout=300)
    out = r.stdout + r.stderr
    assert r.returncode == 0 and "good condition" in out, out[-4000:]


def test_the_workflow_runs_its_environments_stickslip_with_no_environment_on_path(tmp_path):
    """`.venv/bin/snakemake` in a shell that never activated .venv: --lint and a sweep job (which
    runs `mpiexec ... stickslip sweep`) find the commands beside the Python running Snakemake."""
    from stickslip_core import plan
    env = dict(os.environ, PATH=os.pathsep.join(p for p in os.environ.get("PATH", "").split(os.pathsep)
                                                if Path(p).resolve() != Path(sys.executable).parent.resolve()))
    assert plan.command_dir(path=env["PATH"]) == str(Path(sys.executable).parent)
    lint = subprocess.run([sys.executable, "-m", "snakemake", "-s", str(SNAKEFILE), "--directory", str(ROOT),
                           "--lint"], capture_output=True, text=True, env=env, timeout=300)
    assert lint.returncode == 0 and "good condition" in lint.stdout + lint.stderr, lint.stderr[-3000:]
    chunk = plan.build(TINY, ROOT).scene_chunk_paths("fig28")[0]
    r = subprocess.run(snakemake_cmd(tmp_path, chunk), capture_output=True, text=True, env=env, timeout=400)
    assert r.returncode == 0, (r.stdout + r.stderr)[-4000:]
    assert (tmp_path / chunk).stat().st_size > 0
