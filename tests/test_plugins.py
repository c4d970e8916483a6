"""Systems from outside the package (systems.plugins, systems.symbolic): the example Stribeck
system against an independent SciPy integration and its SymPy derivatives, the plugin path
against the built-in one bit for bit, the registry's errors, entry points, the on-disk cache."""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from harness.derivatives import fd_jacobian
from stickslip_core.errors import InputError
from stickslip_core.lyapunov import lyapunov_spectrum
from stickslip_core.settings import Settings
from stickslip_core.systems import get_system, kernels, lorenz, plugins, system_names
from stickslip_core.systems.plugins import compiled_system
from stickslip_core.systems.symbolic import jacobian, symbolic_system
from stickslip_core.trajectory import sample_trajectory

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "stribeck"
sys.path.insert(0, str(EXAMPLE))
import stickslip_stribeck  # noqa: E402  (the example's own module, as a user's would be)

REF = "stickslip_stribeck:SYSTEM"
# A soft contact (stick contraction rate (2/pi) eps / xi1 ~ 640) in the Fig. 12 family, where the
# Stribeck law gives stick-slip: stiff enough to test the friction terms, cheap for plain numpy.
PARAMS = dict(xi1=0.1, xi2=0.7, beta=21, v0=0.2, alpha0=0.0045, alpha1=0.01, alpha2=0.19, beta1=0.12, beta2=0.2,
              mu_c=0.5, v_s=0.5, eps=100.0)
X0 = (-0.1, 0.0, 0.2, 0.0)


def stribeck_numpy(t, x, p):
    """The example's equations written again by hand in plain numpy (docstring of stickslip_stribeck)."""
    def f(w):
        return 2 / np.pi * np.arctan(p["eps"] * w) * (p["mu_c"] + (1 - p["mu_c"]) * np.exp(-abs(w) / p["v_s"]))
    y1, v1, y2, v2 = x
    c = p["alpha0"] * (v1 - v2)
    k = 1 + p["beta1"]
    return [v1,
            (-f(v1 - p["v0"]) - c - p["alpha1"] * v1 - k * y1 - p["beta2"] * y1 ** 3 + y2) / p["xi1"],
            v2,
            (-p["beta"] * f(v2 - p["v0"]) + c - p["alpha2"] * v2 - k * y2 - p["beta2"] * y2 ** 3 + y1) / p["xi2"]]


def test_the_stribeck_trajectory_agrees_with_an_independent_scipy_integration():
    """DOP853 here and SciPy's DOP853 (rtol 1e-10, atol 1e-12) on the plain-numpy equations over
    20 time units of stick-slip. The tolerance is the independent one's own error: SciPy at rtol
    1e-10 against SciPy at rtol 1e-13 (the reference) bounds what a correct run at 1e-10 may
    differ by; ours must sit within 10 times that of the reference."""
    from scipy.integrate import solve_ivp
    system = get_system(REF)
    T, dt = 20.0, 0.5
    ours = sample_trajectory(system, PARAMS, X0, Settings(method="dop853", rtol=1e-10, atol=1e-12), duration=T, dt=dt)
    assert ours.status == "ok"
    t = ours.t

    def scipy_run(rtol, atol):
        sol = solve_ivp(stribeck_numpy, (0, T), X0, method="DOP853", rtol=rtol, atol=atol, t_eval=t, args=(PARAMS,))
        assert sol.success
        return sol.y.T

    ref, loose = scipy_run(1e-13, 1e-15), scipy_run(1e-10, 1e-12)
    scale = np.max(np.abs(ref), axis=0)
    err_scipy = np.max(np.abs(loose - ref) / scale)
    err_ours = np.max(np.abs(ours.x - ref) / scale)
    assert err_scipy < 1e-6                         # the reference is converged to what we test
    assert err_ours <= 10 * max(err_scipy, 1e-10), (err_ours, err_scipy)
    sticks = np.abs(ref[:, 1] - PARAMS["v0"]) < 1e-2
    assert sticks.any() and not sticks.all()        # the window holds both stick and slip


def _states(rng, k=25):
    """States on both sides of the belt velocity, away from the kink w = 0 by more than 1e-3."""
    out = []
    while len(out) < k:
        x = np.array(X0) + rng.uniform(-1, 1, 4) * [0.5, 1.0, 0.5, 1.0]
        if min(abs(x[1] - PARAMS["v0"]), abs(x[3] - PARAMS["v0"])) > 1e-3:
            out.append(x)
    return out


def test_the_generated_jacobian_equals_sympys_and_finite_differences():
    system = get_system(REF)
    p = system.param_vector(system.params(PARAMS))
    Jsym = sp.lambdify([sp.symbols("y1 y1dot y2 y2dot"), sp.symbols(" ".join(system.param_names))],
                       jacobian(system.state_names, system.param_names, stickslip_stribeck.RHS), "numpy")
    J = np.zeros((4, 4))
    for x in _states(np.random.default_rng(3)):
        kernels.jac(system.sid, x, p, J)
        Js = np.array(Jsym(x, p), dtype=float)
        assert np.allclose(J, Js, rtol=1e-13, atol=1e-13 * np.abs(Js).max())
        Jfd = fd_jacobian(system, x, p)
        assert np.max(np.abs(J - Jfd)) <= 1e-6 * max(1.0, np.abs(J).max())


def test_the_generated_second_derivatives_are_the_jacobians_derivative():
    """hess_vec(v, u) against the central difference of J(x) v along u, and symmetric in v, u."""
    system = get_system(REF)
    p = system.param_vector(system.params(PARAMS))
    rng = np.random.default_rng(4)
    out, out2, Jp, Jm = np.empty(4), np.empty(4), np.zeros((4, 4)), np.zeros((4, 4))
    for x in _states(rng):
        v, u = rng.standard_normal(4), rng.standard_normal(4)
        kernels.hess_vec(system.sid, x, p, v, u, out)
        kernels.hess_vec(system.sid, x, p, u, v, out2)
        h = 1e-6
        kernels.jac(system.sid, x + h * u, p, Jp)
        kernels.jac(system.sid, x - h * u, p, Jm)
        fd = (Jp - Jm) @ v / (2 * h)
        assert np.max(np.abs(out - fd)) <= 1e-5 * max(1.0, np.abs(fd).max()), (x, out, fd)
        assert np.allclose(out, out2, rtol=1e-12, atol=1e-12 * np.abs(out).max())


def test_the_generated_hessian_tensor_is_the_probed_one():
    """The tensor the symbolic plugin writes in one call equals hess_vec on pairs of unit vectors
    (what kernels.hessian does for a system without one), entry by entry."""
    system = get_system(REF)
    p = system.param_vector(system.params(PARAMS))
    T, u, v, out = np.full((6, 4, 4), np.nan), np.zeros(4), np.zeros(4), np.empty(4)
    for x in _states(np.random.default_rng(7), k=10):
        kernels.hessian(system.sid, x, p, T, u, v, out)
        for j in range(4):
            for k in range(4):
                e_j, e_k = np.eye(4)[j], np.eye(4)[k]
                kernels.hess_vec(system.sid, x, p, e_j, e_k, out)
                assert np.allclose(T[:4, j, k], out, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(out).max()))
        assert np.isnan(T[4:]).all()          # only the first n slabs are written


def test_the_fused_evaluation_is_rhs_and_jac_bitwise():
    system = get_system(REF)
    p = system.param_vector(system.params(PARAMS))
    for x in _states(np.random.default_rng(5)) + [np.array([0.1, PARAMS["v0"], -0.2, PARAMS["v0"]])]:
        f, J, f2, J2 = np.empty(4), np.zeros((4, 4)), np.empty(4), np.full((4, 4), np.nan)
        kernels.rhs(system.sid, x, p, f)
        kernels.jac(system.sid, x, p, J)
        kernels.rhs_jac(system.sid, x, p, f2, J2)
        assert f.tobytes() == f2.tobytes() and J.tobytes() == J2.tobytes()


def test_the_stribeck_exponents_sum_to_the_mean_divergence():
    """The trace identity of the QR method: the sum of all four exponents is the time average of
    tr J on the same trajectory, whatever the averaging time (Rodas5P, which uses hess_vec, and
    DOP853); and the autonomous flow's zero exponent is there."""
    system = get_system(REF)
    for method in ("rodas5p", "dop853"):
        ex = lyapunov_spectrum(system, PARAMS, X0, Settings(method=method, transient=20, time=100, rtol=1e-9,
                                                            atol=1e-11))
        assert np.all(np.isfinite(ex.values))
        assert abs(ex.values.sum() - ex.divergence_mean) <= 1e-6 * abs(ex.divergence_mean), (method, ex.values)
        assert np.min(np.abs(ex.values)) < 0.05          # the flow direction


def _lorenz_copy():
    """The built-in Lorenz kernels registered as a hand-written plugin: the same machine code
    behind the C entry point instead of the kernels' branch."""
    return compiled_system("lorenz_copy", lorenz.STATE_NAMES, lorenz.PARAM_NAMES, rhs=lorenz.rhs, jac=lorenz.jac,
                           hess_vec=lorenz.hess_vec, defaults=lorenz.DEFAULTS, x0=lorenz.DEFAULT_X0,
                           section=lorenz.DEFAULT_SECTION, summary="Lorenz through the plugin path")


@pytest.mark.parametrize("method", ["dp5", "rodas5p"])
def test_a_hand_written_plugin_gives_the_builtin_results_bit_for_bit(method):
    plugin, builtin = _lorenz_copy(), get_system("lorenz")
    assert plugin.sid >= kernels.PLUGIN_MIN_ID and plugin.sid in kernels.PLUGIN_IDS
    s = Settings(method=method, transient=5, time=20)
    a, b = lyapunov_spectrum(plugin, settings=s), lyapunov_spectrum(builtin, settings=s)
    assert a.values.tobytes() == b.values.tobytes() and a.divergence_mean == b.divergence_mean
    assert abs(a.divergence_mean + 21.0) < 1e-9        # -(sigma + 1 + b), exactly in theory


def test_a_symbolic_lorenz_equals_the_builtin_kernels():
    x, y, z, sigma, r, b = sp.symbols("x y z sigma r b")
    system = symbolic_system("lorenz_sym", (x, y, z), (sigma, r, b),
                             [sigma * (y - x), r * x - y - x * z, x * y - b * z],
                             defaults=lorenz.DEFAULTS, x0=lorenz.DEFAULT_X0, section=lorenz.DEFAULT_SECTION)
    builtin = get_system("lorenz")
    p = builtin.param_vector(builtin.defaults)
    rng = np.random.default_rng(6)
    outs = [np.empty(3) for _ in range(4)]
    Ja, Jb = np.zeros((3, 3)), np.zeros((3, 3))
    for _ in range(10):
        s, v, u = rng.standard_normal(3) * 10, rng.standard_normal(3), rng.standard_normal(3)
        kernels.rhs(system.sid, s, p, outs[0])
        kernels.rhs(builtin.sid, s, p, outs[1])
        kernels.hess_vec(system.sid, s, p, v, u, outs[2])
        kernels.hess_vec(builtin.sid, s, p, v, u, outs[3])
        kernels.jac(system.sid, s, p, Ja)
        kernels.jac(builtin.sid, s, p, Jb)
        assert np.allclose(outs[0], outs[1], rtol=1e-14, atol=1e-13)
        assert np.allclose(outs[2], outs[3], rtol=1e-14, atol=1e-14)
        assert np.array_equal(Ja, Jb)


@pytest.mark.parametrize("ref, problem", [
    ("no_such_package.mod:SYSTEM", "cannot import 'no_such_package.mod'"),
    ("stickslip_stribeck:NOPE", "has no attribute 'NOPE'"),
    ("stickslip_stribeck:DEFAULTS", "is a dict, not a System"),
    ("stickslip_stribeck:", "is not a module path"),
    ("no_such_system", "unknown system 'no_such_system'"),
])
def test_a_bad_system_reference_is_refused_naming_the_field(ref, problem):
    with pytest.raises(InputError, match="^system: .*" + problem.replace("(", r"\(")):
        get_system(ref)


@pytest.mark.parametrize("change, field", [
    (dict(rhs=["y1dot"]), "bad.rhs: 1 expressions for 4 states"),
    (dict(rhs=["y1dot", "q", "y2dot", "0"]), r"bad.rhs\[1\]: symbols q are neither"),
    (dict(defaults=dict(k=1.0, extra=2.0)), "bad.defaults"),
    (dict(defaults=dict(k=-1.0)), "bad.defaults.k: must be > 0"),
    (dict(x0=(0, 0)), "bad.x0: needs 4 values"),
    (dict(states=("a", "a", "b", "c")), "bad.states"),
])
def test_a_bad_symbolic_system_is_refused_naming_the_field(change, field):
    kw = dict(states=("y1", "y1dot", "y2", "y2dot"), params=("k",), rhs=["y1dot", "-k*y1", "y2dot", "-k*y2"],
              defaults=dict(k=1.0), x0=(1, 0, 0, 0), section="y1=0:+", positive=("k",))
    kw.update(change)
    with pytest.raises(InputError, match=field):
        symbolic_system("bad", **kw)


def test_a_hand_written_plugin_must_be_numba_functions_at_module_level():
    with pytest.raises(InputError, match="lorenz_x.rhs: is not a numba-compiled function"):
        compiled_system("lorenz_x", lorenz.STATE_NAMES, lorenz.PARAM_NAMES, rhs=lambda x, p, o: None,
                        jac=lorenz.jac, hess_vec=lorenz.hess_vec, defaults=lorenz.DEFAULTS, x0=lorenz.DEFAULT_X0,
                        section="z=25:-")


def test_an_installed_entry_point_is_found_by_name(tmp_path, monkeypatch):
    """A distribution's entry point in group stickslip.systems (a dist-info on the path, as pip
    installs one) makes the name known to get_system and to the listing."""
    dist = tmp_path / "stickslip_stribeck_demo-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: stickslip-stribeck-demo\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text(f"[{plugins.ENTRY_POINT_GROUP}]\nstribeck_demo = {REF}\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    assert "stribeck_demo" in system_names()
    system = get_system("stribeck_demo")
    assert system.name == "stribeck_demo" and system.state_names == ("y1", "y1dot", "y2", "y2dot")
    assert system.fingerprint == get_system(REF).fingerprint


def test_a_pickled_plugin_carries_its_source_and_no_address():
    """A System crosses processes by name; pickled anyway, its kernel brings the generated source
    and compiles (or loads) on first use there, never reusing this process's address."""
    import pickle
    system = get_system(REF)
    system.sid
    copy = pickle.loads(pickle.dumps(system))
    assert copy.kernel._module is None and copy.kernel.source == system.kernel.source
    assert copy.sid == system.sid           # the same process: the same module, loaded once


def _env(**extra):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), str(EXAMPLE)]), **extra)
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    return env


def test_a_new_process_loads_the_plugin_and_the_driver_from_the_disk_cache():
    """The second of two processes that integrate the plugin compiles nothing: numba's cache
    debug output has loads only (the driver, compiled once for every system, and the plugin's C
    kernel among them)."""
    cmd = [sys.executable, "-m", "stickslip_core.cli", "point", "--system", REF, "--json", "--transient", "1",
           "--time", "5", "--exponents", "1"] + [a for k, v in PARAMS.items() for a in ("-p", f"{k}={v}")]
    runs = [subprocess.run(cmd, capture_output=True, text=True, env=_env(NUMBA_DEBUG_CACHE="1"), timeout=900)
            for _ in range(2)]
    for r in runs:
        assert r.returncode == 0, r.stderr[-2000:]
    log = runs[1].stdout + runs[1].stderr
    assert "data saved" not in log and "index saved" not in log, [ln for ln in log.splitlines() if "saved" in ln]
    loaded = [ln for ln in log.splitlines() if "data loaded" in ln]
    assert any("driver.advance" in ln for ln in loaded) and any(".kernel-" in ln for ln in loaded), loaded
    assert json.loads(_json_line(runs[1].stdout))["system"] == REF


def _json_line(text):
    return next(ln for ln in text.splitlines() if ln.startswith("{"))


def test_the_systems_command_lists_plugins_and_describes_one(tmp_path):
    dist = tmp_path / "demo-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: demo\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text(f"[{plugins.ENTRY_POINT_GROUP}]\nstribeck = {REF}\n")
    env = _env()
    env["PYTHONPATH"] += os.pathsep + str(tmp_path)
    cli = [sys.executable, "-m", "stickslip_core.cli", "systems"]
    listing = subprocess.run(cli, capture_output=True, text=True, env=env, timeout=300)
    assert listing.returncode == 0, listing.stderr
    rows = {ln.split()[0]: ln for ln in listing.stdout.split("\n\n")[0].splitlines()}
    assert "built-in" in rows["stickslip"] and f"plugin {REF}" in rows["stribeck"]
    one = subprocess.run(cli + ["stribeck", "--json"], capture_output=True, text=True, env=env, timeout=300)
    assert one.returncode == 0, one.stderr
    d = json.loads(one.stdout)
    params = {p["name"]: p for p in d["params"]}
    assert params["mu_c"]["range"] == "in [0, 1]" and params["v_s"]["range"] == "> 0"
    assert params["mu_c"]["default"] == stickslip_stribeck.DEFAULTS["mu_c"]
    assert d["section"] == "y1dot=0:-" and d["contacts"] == 2 and "Stribeck" in d["reference"]
    assert "atan(eps*(-v0 + y1dot))" in d["equations"]
    bad = subprocess.run(cli + ["nope.mod:X"], capture_output=True, text=True, env=env, timeout=300)
    assert bad.returncode == 2 and "error: system: cannot import 'nope.mod'" in bad.stderr


def test_a_plugins_equations_enter_the_chunks_content_key():
    """A chunk of a plugin system is named by its equations too: the same names and numbers with
    another fingerprint (an edited model) make another chunk."""
    from dataclasses import replace

    from stickslip_core.scene import Scene
    scene = Scene.from_text((EXAMPLE / "scene.yaml").read_text())
    assert scene.system.name == REF and scene.system.fingerprint
    key = scene.chunk_key(0, 4)
    scene.system = replace(scene.system, fingerprint="0" * 20)
    assert scene.chunk_key(0, 4) != key


@pytest.mark.timeout(600)
def test_the_example_atlas_runs_through_the_workflow_and_renders(tmp_path):
    """examples/stribeck/config.yaml, cut to one chunk of 6 points, through Snakemake: the plugin
    system is named by module path in the scene, each job imports it from PYTHONPATH, and the
    atlas records which equations made it."""
    import matplotlib.image as mpimg
    import xarray as xr
    import yaml
    cfg = yaml.safe_load((EXAMPLE / "config.yaml").read_text())
    cfg["scenes"]["stribeck_xi2"]["grid"] = {"xi2": [0.3, 1.8, 6]}
    cfg["chunk_size"] = 6
    config = tmp_path / "config.yaml"
    config.write_text(yaml.safe_dump(cfg))
    r = subprocess.run([sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"), "--directory",
                        str(tmp_path / "work"), "--cores", "2", "--configfile", str(config), "--quiet"],
                       capture_output=True, text=True, env=_env(), timeout=580)
    assert r.returncode == 0, (r.stdout + r.stderr)[-4000:]
    out = tmp_path / "work" / cfg["results"] / "stribeck_xi2"
    ds = xr.open_dataset(out / "atlas.nc")
    assert ds.attrs["system"] == REF and ds.attrs["system_fingerprint"] == get_system(REF).fingerprint
    assert ds.attrs["mu_c"] == 0.5 and ds.attrs["eps"] == 100 and ds.sizes["xi2"] == 6
    assert (ds["status"].values == 0).all()            # flag 0: ok
    for fig in ("bifurcation", "period_map"):
        img = mpimg.imread(out / "figures" / f"{fig}.png")[..., :3]
        assert np.any(img < 0.95, axis=-1).mean() > 0.02, f"{fig} is blank"
