"""Sweeps: the same atlas, bitwise, for 1, 2 and 3 MPI ranks and any number of chunks;
continuation (mode follow) semantics and hysteresis against the linear stability of steady
sliding; failing points flagged with their reason, neighbours intact; the launch check."""
import io
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import fsolve

from stickslip_core.atlas import differences, merge_chunks, open_atlas
from stickslip_core.point import compute_point
from stickslip_core.scene import Scene, example_scene_path, load_scene
from stickslip_core.sweep import LaunchError, SerialComm, check_launch, expected_world_size, run_chunk
from stickslip_core.systems import get_system, kernels

BIN = Path(sys.executable).parent
MPIEXEC = BIN / "mpiexec"
STICKSLIP = BIN / "stickslip"

# Two unequal masses whose steady sliding loses stability in a subcritical Hopf bifurcation as
# the belt speed v0 falls: the friction slope at w = -v0, about -gamma/(1+gamma v0)^2, feeds
# energy in faster than the damping takes it out. Above the Hopf point a stick-slip cycle
# coexists with stable sliding, so continuation up (from stick-slip) and down (from sliding)
# give different branches.
HYSTERESIS = {
    "name": "hysteresis",
    "system": "stickslip",
    "params": dict(eps=100.0, xi1=1.0, xi2=1.3, alpha0=0.01, alpha1=0.05, alpha2=0.06, beta=1.0, beta1=1.0,
                   beta2=0.1, gamma=1.0),
    "x0": [0.0, 0.0, 0.0, 0.0],
    "sweep": [{"param": "v0", "linspace": [2.0, 7.0, 11]}],
    "mode": "follow",
    "follow": {"axis": "v0", "direction": "both"},
    "needs": ["lambda_max", "stick_fraction", "regime"],
    "settings": dict(method="dp5", rtol=1e-7, atol=1e-9, transient=100, time=100, n_history=20),
}


def mpi_sweep(scene_path, out, ranks, chunk="0/1", timeout=240):
    """``mpiexec -n R python -m mpi4py stickslip sweep ...``: an exception on one rank aborts all."""
    cmd = [str(MPIEXEC), "-n", str(ranks), sys.executable, "-m", "mpi4py", str(STICKSLIP), "sweep", str(scene_path),
           "--chunk", chunk, "--out", str(out), "--progress", "none", "--expect-ranks", str(ranks)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return proc


def sweep_and_merge(scene, tmp, n_chunks=1, order=None, **kw):
    paths = []
    for k in range(n_chunks):
        paths.append(tmp / f"{scene.name}-{k}of{n_chunks}.nc")
        run_chunk(scene, k, n_chunks, paths[-1], comm=SerialComm(), progress="none", **kw)
    atlas = tmp / f"{scene.name}-{n_chunks}chunks.nc"
    merge_chunks([paths[i] for i in (order or range(n_chunks))], atlas)
    return atlas


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The example 2-D scene in one process, one chunk."""
    tmp = tmp_path_factory.mktemp("ref")
    return sweep_and_merge(load_scene(example_scene_path()), tmp)


def test_mpi_2_and_3_ranks_give_the_serial_atlas_bitwise(reference, tmp_path):
    for ranks in (2, 3):
        chunk = tmp_path / f"r{ranks}.nc"
        mpi_sweep(example_scene_path(), chunk, ranks)
        atlas = tmp_path / f"a{ranks}.nc"
        merge_chunks([chunk], atlas)
        assert differences(reference, atlas) == []
        with open_atlas(atlas) as ds:
            assert list(np.atleast_1d(ds.attrs["mpi_size"])) == [ranks]
            assert int((ds.status == "ok").sum()) == ds.status.size
    with open_atlas(reference) as ds:       # the comparison is not vacuous: mixed regimes, real values
        assert len(set(ds.regime.values.ravel())) >= 2 and np.all(np.isfinite(ds.lambda_max.values))


def test_three_chunks_merged_in_any_order_equal_one_chunk(reference, tmp_path):
    scene = load_scene(example_scene_path())
    assert differences(reference, sweep_and_merge(scene, tmp_path, 3, order=[2, 0, 1])) == []
    assert differences(reference, sweep_and_merge(scene, tmp_path, 7)) == []


def test_cyclic_schedule_gives_the_same_atlas(reference, tmp_path):
    scene = load_scene(example_scene_path())
    assert differences(reference, sweep_and_merge(scene, tmp_path, schedule="cyclic")) == []


# --------------------------------------------------------------------------- mode follow

def _sliding_state(params):
    """Steady sliding: both masses at rest against the moving belt, springs balancing friction."""
    p = params
    f = (2 / np.pi) * np.arctan(-p["eps"] * p["v0"]) / (1 + p["gamma"] * p["v0"])
    k = 1 + p["beta1"]

    def static(y):
        return [-f - k * y[0] - p["beta2"] * y[0] ** 3 + y[1], -p["beta"] * f - k * y[1] - p["beta2"] * y[1] ** 3 + y[0]]
    y1, y2 = fsolve(static, [0.0, 0.0], xtol=1e-14)
    return np.array([y1, 0.0, y2, 0.0])


def _leading_eigenvalue(params):
    sysm = get_system("stickslip")
    x = _sliding_state(params)
    J = np.zeros((4, 4))
    kernels.jac(sysm.sid, x, sysm.param_vector(sysm.params(params)), J)
    return float(np.max(np.linalg.eigvals(J).real)), x


@pytest.fixture(scope="module")
def follow_atlas(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("follow")
    path = tmp / "hysteresis.yaml"
    path.write_text(Scene(HYSTERESIS).to_yaml())
    serial = sweep_and_merge(load_scene(path), tmp)
    mpi_sweep(path, tmp / "mpi.nc", 2)
    merge_chunks([tmp / "mpi.nc"], tmp / "mpi-atlas.nc")
    assert differences(serial, tmp / "mpi-atlas.nc") == []
    return serial


def test_follow_each_point_starts_from_the_previous_final_state(follow_atlas):
    scene = Scene(HYSTERESIS)
    with open_atlas(follow_atlas) as ds:
        assert ds.regime.dims == ("branch", "v0") and list(ds.branch.values) == ["up", "down"]
        assert np.all(ds.status.values == "ok")
        for branch, order in (("up", slice(None)), ("down", slice(None, None, -1))):
            xs = ds.x_start.sel(branch=branch).values[order]
            xf = ds.x_final.sel(branch=branch).values[order]
            assert xs[0].tobytes() == scene.x0.tobytes()
            assert xs[1:].tobytes() == xf[:-1].tobytes()        # bitwise: exactly the previous final state


def test_follow_up_and_down_show_the_hysteresis_of_a_subcritical_hopf(follow_atlas):
    """Independent truth: the eigenvalues of the Jacobian at the steady sliding state. Where
    sliding is linearly stable the down branch (started from sliding) must stay sliding, with
    lambda_max equal to the leading eigenvalue's real part; the up branch (started in stick-slip)
    must keep sticking over part of that range (the stick-slip cycle coexists: hysteresis); at
    the lowest speed both branches stick-slip, at the highest both slide."""
    base = HYSTERESIS["params"]
    with open_atlas(follow_atlas) as ds:
        v0 = ds.v0.values
        up = ds.sel(branch="up")
        down = ds.sel(branch="down")
        stable = []
        for i, v in enumerate(v0):
            lead, x_slide = _leading_eigenvalue(dict(base, v0=float(v)))
            sticks_up = float(up.stick_fraction[i].max()) > 0.05
            sticks_down = float(down.stick_fraction[i].max()) > 0.0
            if lead < 0:
                stable.append((v, sticks_up))
                assert not sticks_down, f"v0={v}: sliding is stable, the down branch must slide"
                if v >= 5.0:
                    assert abs(float(down.lambda_max[i]) - lead) < 3e-3, (v, float(down.lambda_max[i]), lead)
                    assert str(down.regime[i].values) == "equilibrium"
                    np.testing.assert_allclose(down.x_final[i].values, x_slide, atol=1e-2)
        assert stable and stable[0][0] > v0[0]          # unstable at the lowest speed ...
        assert float(up.stick_fraction[0].max()) > 0.05 and float(down.stick_fraction[0].max()) > 0.05
        coexist = [v for v, sticks in stable if sticks]
        assert coexist, "no speed where stick-slip coexists with stable sliding"
        assert float(up.stick_fraction[-1].max()) == 0.0 and float(down.stick_fraction[-1].max()) == 0.0
        # the branches differ exactly there
        differ = [float(v) for v, a, b in zip(v0, up.stick_fraction.max("mass").values,
                                              down.stick_fraction.max("mass").values) if (a > 0.05) != (b > 0.0)]
        assert set(coexist) <= set(differ)


# --------------------------------------------------------------------------- failing points

def test_failing_points_are_flagged_and_neighbours_intact(reference, tmp_path):
    """A Python exception at one grid point and a step limit hit at another: both flagged with
    their reason; every other point bitwise as in the reference."""
    scene = load_scene(example_scene_path())
    xi2 = scene.coords["xi2"]
    gamma = scene.coords["gamma"]

    def kernel(system, params, x0, settings):
        if params["xi2"] == xi2[1] and params["gamma"] == gamma[2]:
            raise RuntimeError("injected failure")
        if params["xi2"] == xi2[3] and params["gamma"] == gamma[0]:
            from dataclasses import replace
            settings = replace(settings, max_steps=50)
        return compute_point(system, params, x0, settings)

    atlas = sweep_and_merge(scene, tmp_path, 2, compute=kernel)
    with open_atlas(atlas) as ds, open_atlas(reference) as ref:
        assert str(ds.status[1, 2].values) == "error" and str(ds.regime[1, 2].values) == "failed"
        assert "RuntimeError: injected failure" in str(ds.message[1, 2].values)
        assert np.isnan(float(ds.lambda_max[1, 2])) and np.all(np.isnan(ds.poincare[1, 2].values))
        assert str(ds.status[3, 0].values) == "max_steps" and "max_steps=50" in str(ds.message[3, 0].values)
        assert str(ds.regime[3, 0].values) == "failed"
        ok = np.ones(ds.status.shape, bool)
        ok[1, 2] = ok[3, 0] = False
        for name in ds.data_vars:
            if name in ("wall_s",):
                continue
            a, b = ds[name].values[ok], ref[name].values[ok]
            assert a.tobytes() == b.tobytes() if a.dtype != object else np.array_equal(a, b), name
    from stickslip_core.atlas import format_summary, summary
    with open_atlas(atlas) as ds:
        text = format_summary(summary(ds))
    assert "failed points (2)" in text and "injected failure" in text and "max_steps=50" in text


def test_follow_restarts_from_x0_after_a_failed_point(tmp_path):
    doc = dict(HYSTERESIS, follow={"axis": "v0", "direction": "up"}, sweep=[{"param": "v0", "values": [2, 3, 4, 5]}])
    scene = Scene(doc)

    def kernel(system, params, x0, settings):
        if params["v0"] == 3.0:
            raise ValueError("bad point")
        return compute_point(system, params, x0, settings)
    atlas = sweep_and_merge(scene, tmp_path, compute=kernel)
    with open_atlas(atlas) as ds:
        st = ds.status.sel(branch="up").values
        assert list(st) == ["ok", "error", "ok", "ok"]
        xs = ds.x_start.sel(branch="up").values
        xf = ds.x_final.sel(branch="up").values
        assert xs[1].tobytes() == xf[0].tobytes()
        assert xs[2].tobytes() == scene.x0.tobytes()         # restarted after the failure
        assert "restarted from x0 (previous point: error)" in str(ds.message.sel(branch="up").values[2])
        assert xs[3].tobytes() == xf[2].tobytes()


# --------------------------------------------------------------------------- launch and progress

def test_launch_check_refuses_a_world_that_the_launcher_did_not_start():
    comm = SerialComm()
    check_launch(comm, env={})
    check_launch(comm, env={"PMI_SIZE": "1", "PMI_RANK": "0"})
    for env in ({"PMI_SIZE": "2"}, {"OMPI_COMM_WORLD_SIZE": "4"}, {"SLURM_STEP_NUM_TASKS": "8"},
                {"MPI_LOCALNRANKS": "2"}):
        with pytest.raises(LaunchError, match="launcher started"):
            check_launch(comm, env=env)
    with pytest.raises(LaunchError, match="--expect-ranks"):
        check_launch(comm, expect=2, env={})
    with pytest.raises(LaunchError, match="disagree"):
        expected_world_size({"PMI_SIZE": "2", "OMPI_COMM_WORLD_SIZE": "3"})
    # under mpiexec inside SLURM the step counts proxies: the launcher's own size wins
    assert expected_world_size({"PMI_SIZE": "4", "SLURM_STEP_NUM_TASKS": "1"})[0] == 4


def test_foreign_launcher_fails_loudly(tmp_path):
    """A launcher of another MPI (here: Open MPI's variables around an MPICH process) starts
    singletons; the sweep must stop before computing, not compute everything N times."""
    env = dict(os.environ, OMPI_COMM_WORLD_SIZE="2", OMPI_COMM_WORLD_RANK="0")
    proc = subprocess.run([str(STICKSLIP), "sweep", str(example_scene_path()), "--out", str(tmp_path / "c.nc")],
                          env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 3, proc.stderr
    assert "launcher started 2 processes (OMPI_COMM_WORLD_SIZE=2)" in proc.stderr
    assert not (tmp_path / "c.nc").exists()


def test_progress_log_lines_count_points_of_the_chunk(tmp_path):
    scene = Scene(dict(HYSTERESIS, sweep=[{"param": "v0", "values": [6.0, 7.0]}]))
    buf = io.StringIO()
    run_chunk(scene, 0, 1, tmp_path / "c.nc", comm=SerialComm(), progress="log", log_every=0.0, stream=buf)
    lines = buf.getvalue().splitlines()
    assert lines[-1].split(": ", 1)[1].startswith("4/4 points (100%)") and "pt/s" in lines[-1]
    assert any("1/4 points" in ln for ln in lines)
    bar = io.StringIO()
    run_chunk(scene, 0, 1, tmp_path / "c.nc", comm=SerialComm(), progress="bar", stream=bar)
    assert "\r" in bar.getvalue() and "4/4 100%" in bar.getvalue() and "ETA" in bar.getvalue()


def test_follow_along_the_first_of_two_axes_any_chunking(tmp_path):
    """Lines along xi2 (the first axis) of a 2-D grid, both directions: chunks hold whole lines,
    and 1 and 4 chunks (given in reverse) merge to the same atlas."""
    doc = {"name": "f2", "params": {"eps": 100.0}, "mode": "follow", "follow": {"axis": "xi2", "direction": "both"},
           "sweep": [{"param": "xi2", "values": [1.0, 1.2, 1.4]}, {"param": "gamma", "values": [0.1, 0.3, 0.5]}],
           "needs": ["poincare", "stick_fraction"], "settings": dict(method="dp5", transient=5, time=20, n_history=10)}
    scene = Scene(doc)
    one = sweep_and_merge(scene, tmp_path, 1)
    assert differences(one, sweep_and_merge(scene, tmp_path, 4, order=[3, 2, 1, 0])) == []
    with open_atlas(one) as ds:
        assert ds.poincare.dims == ("branch", "xi2", "gamma", "crossing", "state")
        xs, xf = ds.x_start.sel(branch="down").values, ds.x_final.sel(branch="down").values
        for j in range(3):                   # down: xi2 = 1.4 first, then 1.2 from its final state
            assert xs[2, j].tobytes() == scene.x0.tobytes() and xs[1, j].tobytes() == xf[2, j].tobytes()
