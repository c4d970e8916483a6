"""Figures: every figure is written (PNG and PDF) and not blank; the bifurcation diagram plots
exactly the stored Poincare points; the chaos map's colour norm is centred on lambda1 = 0; the
regime map's colours follow the CF flags; ``stickslip point --plot`` and ``stickslip render``
end to end; sampled trajectories against an independent integrator (SciPy's DOP853)."""
import numpy as np
import pytest
import xarray as xr

from stickslip_core import render
from stickslip_core.cli import main
from stickslip_core.errors import InputError
from stickslip_core.regimes import REGIMES
from stickslip_core.settings import Settings

STATES = ["y1", "y1dot", "y2", "y2dot"]
FIXED = dict(xi1=0.1, alpha0=0.0045, alpha1=0.01, alpha2=0.19, beta=21.0, beta1=0.12, beta2=0.2, gamma=2.03,
             v0=0.2, eps=1000.0)
FLAGS = {"flag_values": np.arange(len(REGIMES), dtype=np.int8), "flag_meanings": " ".join(REGIMES)}


# --------------------------------------------------------------------------------------------
# Synthetic atlases with the names of the catalogue: the logistic map stands in for the Poincare
# sets (period doubling to chaos), with ragged NaN-padded counts and one escaped point.

def _logistic(r, k, x=0.3, skip=300):
    for _ in range(skip):
        x = r * x * (1 - x)
    out = np.empty(k)
    for i in range(k):
        x = r * x * (1 - x)
        out[i] = x
    return out


def atlas_1d(n=40, k=30, branches=False):
    xi2 = np.linspace(0.1, 2.1, n)
    r = 2.9 + 1.1 * (xi2 - 0.1) / 2.0
    nb = 2 if branches else 1
    shape = (n, nb) if branches else (n,)
    poinc = np.full(shape + (k, 4), np.nan)
    ncross = np.zeros(shape, dtype=np.int32)
    lam = np.zeros(shape)
    reg = np.zeros(shape, dtype=np.int8)
    per = np.zeros(shape, dtype=np.int32)
    for i in range(n):
        for b in range(nb):
            kk = k - (i % 7)
            pts = _logistic(r[i], kk, 0.3 + 0.1 * b)
            idx = (i, b) if branches else (i,)
            poinc[idx + (slice(0, kk), 2)] = pts
            poinc[idx + (slice(0, kk), 0)] = pts ** 2
            ncross[idx] = kk
            lam[idx] = np.log(np.abs(r[i] * (1 - 2 * pts))).mean()
            nuniq = len(np.unique(np.round(pts, 6)))
            reg[idx] = REGIMES.index("periodic") if nuniq <= 8 else REGIMES.index("chaotic")
            per[idx] = nuniq if nuniq <= 8 else 0
    reg[3], lam[3], poinc[3], ncross[3] = REGIMES.index("escaped"), np.nan, np.nan, 0
    dims = ("xi2", "branch") if branches else ("xi2",)
    coords = {"xi2": xi2, "crossing": np.arange(k), "state": STATES}
    if branches:
        coords["branch"] = ["up", "down"]
    return xr.Dataset(
        {"poincare": (dims + ("crossing", "state"), poinc, {"long_name": "Poincare points"}),
         "n_crossings": (dims, ncross, {"units": "1"}),
         "lambda_max": (dims, lam, {"units": "1/time", "long_name": "largest Lyapunov exponent"}),
         "lambda_max_stderr": (dims, np.full(shape, 0.02), {"units": "1/time"}),
         "regime": (dims, reg, dict(FLAGS)),
         "period": (dims, per, {"units": "section points"})},
        coords=coords, attrs=dict(FIXED, scene="fig12a", system="stickslip", section="y1dot=0:-"))


def atlas_2d(nx=14, ny=11, branches=False):
    xi2 = np.linspace(0.1, 2.1, nx)
    gamma = np.linspace(0.1, 3.0, ny)
    X, G = np.meshgrid(xi2, gamma, indexing="ij")
    lam = 0.3 * np.sin(3 * X) * np.cos(2 * G) + 0.04
    reg = np.where(lam > 0.02, REGIMES.index("chaotic"), REGIMES.index("periodic")).astype(np.int8)
    reg[lam > 0.25] = REGIMES.index("hyperchaotic")
    per = np.where(reg == REGIMES.index("periodic"), 1 + (np.floor(4 * (X + G)) % 6), 0).astype(np.int32)
    reg[0, 0], lam[0, 0] = REGIMES.index("failed"), np.nan
    dims = ("xi2", "gamma")
    coords = {"xi2": xi2, "gamma": gamma}
    if branches:
        lam, reg, per = (np.stack([a, a[::-1]], -1) for a in (lam, reg, per))
        dims, coords["branch"] = dims + ("branch",), ["up", "down"]
    return xr.Dataset(
        {"lambda_max": (dims, lam, {"units": "1/time"}), "regime": (dims, reg, dict(FLAGS)),
         "period": (dims, per, {"units": "section points"})},
        coords=coords, attrs={k: v for k, v in FIXED.items() if k != "gamma"} | {"scene": "chaos_map"})


# --------------------------------------------------------------------------------------------

def assert_not_blank(path):
    """PNG: many distinct colours and a real share of non-white pixels; PDF: a PDF with content."""
    if path.suffix == ".pdf":
        data = path.read_bytes()
        assert data.startswith(b"%PDF") and len(data) > 3000, path
        return
    import matplotlib.image as mpimg
    img = mpimg.imread(path)[..., :3]
    colours = np.unique((img * 255).astype(np.uint8).reshape(-1, 3), axis=0)
    nonwhite = np.mean(np.any(img < 0.95, axis=-1))
    assert len(colours) > 16, (path, len(colours))
    assert nonwhite > 0.02, (path, nonwhite)


def _written(paths, stem_names, formats=("png", "pdf")):
    names = sorted(p.name for p in paths)
    assert names == sorted(f"{s}.{f}" for s in stem_names for f in formats)
    for p in paths:
        assert p.is_file()
        assert_not_blank(p)


def _scatter_points(fig):
    ax = fig.axes[0]
    return [c.get_offsets() for c in ax.collections if c.get_gid() == "poincare"]


def test_tex_names_follow_the_papers_notation():
    assert render.tex("y1dot") == r"$\dot y_{1}$"
    assert render.tex("y2") == r"$y_{2}$"
    assert render.tex("xi2") == r"$\xi_{2}$"
    assert render.tex("gamma") == r"$\gamma$"
    assert render.tex("alpha0") == r"$\alpha_{0}$"
    assert render.tex("eps") == r"$\varepsilon$"
    assert render.tex("v0") == r"$V_0$"


@pytest.mark.parametrize("branches", [False, True])
def test_bifurcation_plots_exactly_the_stored_points(branches):
    ds = atlas_1d(branches=branches)
    fig = render.make_bifurcation(ds, "y2")
    offsets = _scatter_points(fig)
    assert len(offsets) == (2 if branches else 1)
    stored = ds["poincare"].sel(state="y2")
    assert sum(len(o) for o in offsets) == int(np.isfinite(stored.values).sum())
    runs = [stored.sel(branch=b) for b in ("up", "down")] if branches else [stored]
    for off, run in zip(offsets, runs):
        y = run.transpose("xi2", "crossing").values
        x = np.broadcast_to(ds["xi2"].values[:, None], y.shape)
        ok = np.isfinite(y)
        np.testing.assert_array_equal(np.asarray(off)[:, 1], y[ok])
        np.testing.assert_array_equal(np.asarray(off)[:, 0], x[ok])


def test_bifurcation_overlay_adds_the_second_atlas_in_another_colour():
    ds, other = atlas_1d(), atlas_1d(branches=True)
    fig = render.make_bifurcation(ds, "y1", overlay=other)
    cols = [c for c in fig.axes[0].collections if c.get_gid() == "poincare"]
    assert len(cols) == 3
    n = [len(c.get_offsets()) for c in cols]
    assert n[0] == int(np.isfinite(ds["poincare"].sel(state="y1").values).sum())
    assert sum(n[1:]) == int(np.isfinite(other["poincare"].sel(state="y1").values).sum())
    colours = {tuple(np.round(c.get_facecolor()[0][:3], 3)) for c in cols}
    assert len(colours) == 3


def test_bifurcation_rejects_what_it_cannot_draw():
    with pytest.raises(InputError, match="coordinate"):
        render.make_bifurcation(atlas_1d(), "y3")
    ds2 = atlas_2d()
    with pytest.raises(InputError, match="one swept parameter"):
        render.make_bifurcation(ds2.assign(poincare=(("xi2", "gamma", "crossing", "state"),
                                                     np.zeros((14, 11, 2, 4)))))


@pytest.mark.parametrize("ds", [atlas_2d(), atlas_2d(branches=True), atlas_1d()], ids=["2d", "2d-branch", "1d"])
def test_chaos_map_norm_is_centred_on_zero(ds):
    fig = render.make_chaos_map(ds)
    mappables = [a for ax in fig.axes for a in ax.collections if a.get_gid() == "lambda_max"]
    assert mappables
    for m in mappables:
        norm = m.norm
        assert norm.vcenter == 0.0 and norm.vmin < 0.0 < norm.vmax
        assert norm(0.0) == pytest.approx(0.5)
        # Red for lambda1 > 0: the colour of a positive cell is redder than blue.
        r, _, b, _ = m.cmap(norm(0.5 * norm.vmax))
        assert r > b


def test_chaos_norm_stays_centred_for_one_signed_data():
    norm = render.chaos_norm(np.linspace(0.1, 2.0, 30))
    assert norm.vmin < 0.0 == norm.vcenter < norm.vmax and norm(0.0) == pytest.approx(0.5)
    norm = render.chaos_norm(np.array([np.nan, -3.0, -1.0]))
    assert norm.vmin <= -3.0 and norm.vmax > 0.0


def test_chaos_map_outlines_the_cells_decided_chaotic():
    """The line on the chaos map is the edge of the cells whose regime is decided chaotic (a
    level 0.5 contour of that indicator), not a lambda1 = 0 contour of averages; without a
    regime variable there is none."""
    ds = atlas_2d()
    fig = render.make_chaos_map(ds)
    from matplotlib.contour import ContourSet
    contours = [c for c in fig.axes[0].get_children() if isinstance(c, ContourSet)]
    chaotic = np.isin(ds["regime"].values, [REGIMES.index("chaotic"), REGIMES.index("hyperchaotic")])
    assert 0 < chaotic.sum() < chaotic.size
    assert len(contours) == 1 and list(contours[0].levels) == [0.5]
    fig = render.make_chaos_map(ds.drop_vars("regime"))
    assert not [c for c in fig.axes[0].get_children() if isinstance(c, ContourSet)]


def test_regime_map_colours_follow_the_cf_flags():
    ds = atlas_2d()
    fig = render.make_regime_map(ds)
    mesh = [c for c in fig.axes[0].collections if c.get_gid() == "regime"][0]
    codes = ds["regime"].transpose("gamma", "xi2").values.ravel()
    faces = mesh.to_rgba(np.ma.masked_invalid(np.asarray(mesh.get_array(), float)).ravel())
    import matplotlib.colors as mcolors
    for k in np.unique(codes):
        want = mcolors.to_rgba(render.REGIME_COLOURS[REGIMES[k]])
        np.testing.assert_allclose(faces[codes == k][0], want, atol=1e-6)
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    for k in np.unique(codes):
        assert f"{REGIMES[k].replace('_', '-')} ({int(np.sum(codes == k))})" in labels


def test_regime_map_writes_each_cycles_period_in_its_cell():
    ds = atlas_2d()
    fig = render.make_regime_map(ds)
    texts = [t for t in fig.axes[0].texts if t.get_gid() == "period_label"]
    per = ds["period"].values
    assert len(texts) == int(np.sum(per > 0)) > 0
    assert sorted(int(t.get_text()) for t in texts) == sorted(int(p) for p in per[per > 0])


def test_regime_codes_read_flag_meanings_not_positions():
    ds = atlas_1d()
    # Same regimes, stored with a permuted code table.
    perm = np.arange(len(REGIMES))[::-1]
    names = [REGIMES[i] for i in perm]
    stored = np.array([names.index(REGIMES[c]) for c in ds["regime"].values], dtype=np.int8)
    ds2 = ds.assign(regime=("xi2", stored, {"flag_values": np.arange(len(REGIMES)), "flag_meanings": " ".join(names)}))
    np.testing.assert_array_equal(render._regime_codes(ds2), ds["regime"].values)


def test_follow_branch_maps_are_drawn_side_by_side_and_not_blank(tmp_path):
    # Every figure type in PNG and PDF is covered by the CLI test below; here the branch variants.
    ds1, ds2 = atlas_1d(branches=True), atlas_2d(branches=True)
    paths = render.chaos_map(ds2, tmp_path / "chaos", formats=("png",), dpi=60)
    paths += render.regime_map(ds1, tmp_path / "regime", formats=("png",), dpi=60)
    paths += render.period_map(ds2, tmp_path / "period", formats=("png",), dpi=60)
    _written(paths, ["chaos", "regime", "period"], ("png",))
    fig = render.make_chaos_map(ds2)
    assert [ax.get_title() for ax in fig.axes[:2]] == ["follow, up", "follow, down"]


def test_log_spaced_axes_get_log_scale_and_geometric_cells():
    ds = atlas_2d().assign_coords(gamma=np.geomspace(0.03, 3.0, 11))
    fig = render.make_regime_map(ds)
    assert fig.axes[0].get_yscale() == "log" and fig.axes[0].get_xscale() == "linear"
    edges = render._edges(ds["gamma"].values)
    np.testing.assert_allclose(np.sqrt(edges[1:] * edges[:-1]), ds["gamma"].values, rtol=1e-12)


def _write_as_atlas(ds, path):
    """Write a synthetic atlas with what ``atlas.check_atlas`` asks of a file of stickslip merge:
    the per-point bookkeeping variables and the provenance attributes."""
    dims = ds["regime"].dims
    shape = ds["regime"].shape
    ds = ds.assign(status=(dims, np.zeros(shape, dtype=np.int8)), message=(dims, np.full(shape, "", dtype=object)),
                   n_steps=(dims, np.zeros(shape, dtype=np.int64)), wall_s=(dims, np.zeros(shape)))
    ds.attrs.update(source="stickslip test", scene=f"name: {ds.attrs.get('scene', 'synthetic')}\n",
                    scene_name=ds.attrs.get("scene", "synthetic"))
    ds.to_netcdf(path, engine="h5netcdf")


def test_render_cli_end_to_end(tmp_path, capsys):
    a1, a2 = tmp_path / "one.nc", tmp_path / "two.nc"
    _write_as_atlas(atlas_1d(), a1)
    _write_as_atlas(atlas_1d(branches=True), tmp_path / "follow.nc")
    _write_as_atlas(atlas_2d(), a2)
    assert main(["render", str(a1), "--out", str(tmp_path / "f1"), "--overlay", str(tmp_path / "follow.nc")]) == 0
    _written(list((tmp_path / "f1").iterdir()), ["bifurcation", "chaos_map", "regime_map", "period_map"])
    assert main(["render", str(a2), "--out", str(tmp_path / "f2"), "--formats", "png", "--dpi", "60"]) == 0
    _written(list((tmp_path / "f2").iterdir()), ["chaos_map", "regime_map", "period_map"], ("png",))
    assert main(["render", str(a2), "--out", str(tmp_path / "f3"), "--figures", "bifurcation"]) == 2
    assert "one swept parameter" in capsys.readouterr().err
    assert main(["render", str(a1), "--out", str(tmp_path / "f4"), "--figures", "nope"]) == 2
    assert main(["render", str(tmp_path / "missing.nc"), "--out", str(tmp_path)]) == 2


def test_render_help_documents_the_options(capsys):
    with pytest.raises(SystemExit):
        main(["render", "--help"])
    out = capsys.readouterr().out
    for opt in ("ATLAS", "--out", "--figures", "--overlay", "--coordinate", "--formats"):
        assert opt in out


# --------------------------------------------------------------------------------------------
# Point figures and trajectories

def test_sampled_trajectory_matches_scipy_dop853():
    from scipy.integrate import solve_ivp

    from stickslip_core.trajectory import sample_trajectory
    s, r, b = 16.0, 40.0, 4.0

    def f(t, x):
        return [s * (x[1] - x[0]), r * x[0] - x[1] - x[0] * x[2], x[0] * x[1] - b * x[2]]

    tr = sample_trajectory("lorenz", None, (1.0, 1.0, 20.0), Settings(rtol=1e-11, atol=1e-11), duration=2.0,
                           dt=0.01, skip=0.5)
    assert tr.status == "ok" and tr.x.shape == (201, 3)
    np.testing.assert_allclose(tr.t, 0.5 + 0.01 * np.arange(201), rtol=0, atol=1e-12)
    ref = solve_ivp(f, (0.0, 2.5), [1.0, 1.0, 20.0], method="DOP853", rtol=1e-12, atol=1e-12, t_eval=tr.t)
    # Chaotic flow: the two integrators part at the accumulated rounding level times e^(1.4 t).
    np.testing.assert_allclose(tr.x, ref.y.T, rtol=0, atol=1e-6)


def test_trajectory_of_an_escaping_orbit_stops_with_its_status():
    from stickslip_core.trajectory import sample_trajectory
    # Softening cubic (the printed sign of Eq. 7): the Fig. 3 point escapes within t < 45.
    p = dict(gamma=3, beta=1, v0=0.2, alpha0=0, alpha1=0, alpha2=0, beta1=0.1, beta2=-0.1, xi1=0.1, xi2=0.1, eps=100)
    tr = sample_trajectory("stickslip", p, (0, 0.2, 0, 0.2), Settings(escape_norm=50.0), duration=200.0, dt=0.5)
    assert tr.status == "escaped"
    assert 0 < len(tr.t) < 401 and np.all(np.isfinite(tr.x))
    assert np.max(np.abs(tr.x[-1])) <= 50.0


def test_point_plot_end_to_end_lorenz(tmp_path, capsys):
    out = tmp_path / "fig"
    rc = main(["point", "--system", "lorenz", "--exponents", "3", "--transient", "5", "--time", "40",
               "--section", "z=39:-", "--json", "--plot", str(out)])
    assert rc == 0
    _written(list(out.iterdir()), ["time_history", "phase_portraits", "poincare_map", "exponents"])
    import json
    res = json.loads(capsys.readouterr().out)
    assert res["poincare"]["n_crossings"] > 10


@pytest.fixture(scope="module")
def stickslip_point():
    from stickslip_core.point import compute_point
    # The default (Fig. 9) parameter set, briefly: slip only, cheap at eps = 1e3.
    return compute_point("stickslip", None, None, Settings(transient=0.0, time=30.0, exponents=2, n_history=20))


def test_phase_portraits_overlay_the_stored_poincare_points(stickslip_point):
    from stickslip_core.trajectory import point_trajectory
    res = stickslip_point
    traj = point_trajectory(res, duration=20.0)
    assert traj.t[0] == pytest.approx(res.t_end)
    np.testing.assert_allclose(traj.x[0], res.x_final, rtol=0, atol=0)
    fig = render.make_phase_portraits(res, traj)
    for ax, (i, j) in zip(fig.axes, [(0, 1), (2, 3)]):
        squares = [ln for ln in ax.get_lines() if ln.get_marker() == "s"][0]
        np.testing.assert_array_equal(squares.get_xdata(), res.poincare[:, 1 + i])
        np.testing.assert_array_equal(squares.get_ydata(), res.poincare[:, 1 + j])
        assert ax.get_xlabel() == render.tex(res.state_names[i])
        assert ax.get_ylabel() == render.tex(res.state_names[j])
    # The section is y1dot = 0: the map shows the other mass, (y2, y2dot).
    fig = render.make_poincare_map(res)
    assert (fig.axes[0].get_xlabel(), fig.axes[0].get_ylabel()) == (r"$y_{2}$", r"$\dot y_{2}$")


def _exponent_legend(fig):
    legend = fig.axes[0].get_legend()
    return [t.get_text() for t in legend.get_texts()], legend.get_title().get_text()


def test_exponent_figure_shows_the_final_values(stickslip_point, tmp_path):
    """Each exponent to the digits its standard error justifies (the error to two significant
    digits, the value to the same decimal place); no sum beside two of the four exponents."""
    res = stickslip_point
    fig = render.make_exponents(res)
    labels, title = _exponent_legend(fig)
    for k, (lam, se) in enumerate(zip(res.exponents, res.exponents_stderr)):
        value, err = labels[k].removeprefix(rf"$\lambda_{{{k + 1}}}$ = ").split(" ± ")
        assert 0 < se and 10 <= float(err.replace(".", "").lstrip("0") or 0) < 100, labels[k]  # two digits
        assert len(value.partition(".")[2]) == len(err.partition(".")[2]), labels[k]      # same place
        assert abs(float(value) - lam) <= 0.5 * 10.0 ** -len(value.partition(".")[2]), labels[k]
    assert len(res.exponents) == 2 < len(res.state_names) == 4
    assert "sum" not in title and "divergence" not in title, title
    lines = fig.axes[0].get_lines()
    np.testing.assert_array_equal(lines[0].get_ydata(), res.history[:, 0])
    paths = render.point_figures(res, tmp_path, prefix="f9_", formats=("png",), dpi=80)
    _written(paths, ["f9_time_history", "f9_phase_portraits", "f9_poincare_map", "f9_exponents"], ("png",))


def test_the_exponent_legend_compares_the_sum_with_the_divergence_only_for_the_whole_spectrum():
    from stickslip_core.point import compute_point
    settings = dict(method="dp5", transient=5.0, time=40.0, n_history=20)
    full = compute_point("lorenz", None, None, Settings(exponents=3, **settings))
    part = compute_point("lorenz", None, None, Settings(exponents=2, **settings))
    _, title = _exponent_legend(render.make_exponents(full))
    assert f"sum = {full.exponents.sum():.4g}, mean divergence = {full.divergence_mean:.4g}" in title
    _, title = _exponent_legend(render.make_exponents(part))
    assert "sum" not in title and "divergence" not in title, title


def test_figures_of_a_real_tiny_atlas(tmp_path):
    """A real atlas (sweep + merge of a 6-point follow scene, both directions) through
    ``stickslip render``: every figure written, the diagram shows exactly the stored points."""
    from stickslip_core.atlas import merge_chunks, open_atlas
    from stickslip_core.scene import Scene
    from stickslip_core.sweep import run_chunk
    scene = Scene.from_text("""
name: tiny_follow
title: tiny follow scene of the render tests
system: stickslip
params: {eps: 100.0}
x0: [0.4, -0.56, -0.12, 0.12]
sweep:
  - {param: xi2, linspace: [0.8, 1.3, 6]}
mode: fixed
follow: {axis: xi2, direction: both}
needs: [regime, lambda_max, poincare]
settings: {method: dp5, rtol: 1.0e-7, atol: 1.0e-9, transient: 20, time: 60, n_history: 10, max_poincare: 32}
""".replace("mode: fixed", "mode: follow"))
    run_chunk(scene, 0, 1, tmp_path / "c0.h5", progress="none")
    merge_chunks([tmp_path / "c0.h5"], tmp_path / "atlas.nc")
    ds = xr.open_dataset(tmp_path / "atlas.nc")
    assert list(ds["branch"].values) == ["up", "down"]
    out = tmp_path / "figs"
    assert main(["render", str(tmp_path / "atlas.nc"), "--out", str(out), "--formats", "png", "--dpi", "60"]) == 0
    _written(list(out.iterdir()), ["bifurcation", "chaos_map", "regime_map", "period_map"], ("png",))
    offsets = _scatter_points(render.make_bifurcation(ds, "y2"))
    assert [len(o) for o in offsets] == [int(np.isfinite(ds["poincare"].sel(state="y2", branch=b).values).sum())
                                         for b in ("up", "down")]
    assert sum(len(o) for o in offsets) > 0
    # The decoded form (regime as strings) gives the same regime map.
    dec = open_atlas(tmp_path / "atlas.nc")
    np.testing.assert_array_equal(render._regime_codes(dec), ds["regime"].values)
    title = render.make_chaos_map(ds)._suptitle.get_text()
    assert title.startswith("tiny_follow: ") and r"$\varepsilon$=100" in title


def test_paper_cases_are_valid_points_and_their_sections_follow_the_papers_rule(paper):
    from stickslip_core.systems import get_system
    system = get_system("stickslip")
    numbers = sorted(f.number for c in paper.CASES for f in c.figures)
    assert numbers == [3, 4, 5, 6, 7, 9, 10, 11, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25]
    for c in paper.CASES:
        p = system.params(c.params)
        assert p["eps"] == 1000.0 and len(c.x0) == 4
        assert set(c.params) == set(system.param_names) - {"eps"}, c.name
        # A map of mass 1 is taken where mass 2's velocity vanishes, and vice versa.
        for f in c.figures:
            if "poincare" in f.kind:
                assert paper.SECTION_FOR_MAP[f.mass] in (c.section, c.other_section)
    assert paper.case("fig18").other_section == "y1dot=0:-" and paper.case("fig18").section == "y2dot=0:-"


def test_paper_differences_name_the_violated_identities(paper):
    from types import SimpleNamespace

    fig = paper.case("fig15").figures[0]          # printed 0.23, -0.01, -0.15, -0.28: no zero, sum -0.21
    res = SimpleNamespace(exponents=np.array([0.05, 0.0, -0.1, -0.3]), exponents_stderr=np.full(4, 0.001),
                          regime="chaotic", period=0, transversally_unstable=False, status="ok", message="",
                          divergence_mean=-0.35)
    text = paper.differences(fig, res)
    assert "no zero exponent" in text and "mean divergence" in text and "lambda_1" in text
    res.exponents = np.array([0.23, -0.01, -0.15, -0.28])
    res.divergence_mean = -0.21
    assert "mean divergence" not in paper.differences(fig, res)


def _sticking_result():
    """A periodic sticking point as the paper's Fig. 3 gives it (exponents 0.129, 0, -4691, -4691,
    the last two with standard errors of 72): running estimates that settle on the final values."""
    from types import SimpleNamespace
    ex, se = np.array([0.128777, 0.0, -4691.285, -4691.416]), np.array([0.0, 0.0, 71.9, 71.9])
    t = np.linspace(2.0, 200.0, 100)
    hist = ex + (np.array([0.05, 0.02, 300.0, 300.0]) / t[:, None]) * np.cos(t)[:, None]
    params = dict(gamma=3.0, beta=1.0, v0=0.2, alpha0=0.0, alpha1=0.0, alpha2=0.0, beta1=0.1, beta2=0.1,
                  xi1=0.1, xi2=0.1, eps=1e3)
    return SimpleNamespace(history_t=t, history=hist, exponents=ex, exponents_stderr=se, system="stickslip",
                           divergence_mean=float(ex.sum()), kaplan_yorke=2.0, regime="periodic", period=1,
                           transversally_unstable=True, status="ok", params=params)


def test_the_exponent_axis_gives_lambda1_and_lambda2_room_beside_the_sticking_ones():
    """The symlog axis is linear only below lambda1's and lambda2's own scale: lambda1 = 0.129
    stands clear of lambda2 = 0 (a tenth of the panel and more), the sticking exponents still show."""
    res = _sticking_result()
    ax = render.make_exponents(res).axes[0]
    assert ax.get_yscale() == "symlog"
    height = [float(ax.transAxes.inverted().transform(ax.transData.transform((0.0, v)))[1]) for v in res.exponents]
    assert height[0] - height[1] > 0.1, height
    assert all(0.0 <= h <= 1.0 for h in height), height
    assert ax.get_yaxis().get_transform().linthresh < res.exponents[0]


@pytest.mark.parametrize("ex, se, want", [
    ((0.129, 0.0, -4691.0), (0.0, 0.0, 72.0), 1e-3),      # lambda2 exact zero: the floor
    ((0.129, 0.021, -4691.0), (0.001, 0.002, 72.0), 1e-2),  # both resolved: the smaller
    ((0.5, 0.001, -30.0), (0.01, 0.01, 1.0), 1e-2),         # lambda2 within its error: its noise
    ((3.0, 2.0, -3000.0), (0.01, 0.01, 1.0), 1.0),
])
def test_the_linear_band_is_the_power_of_ten_below_the_first_two_exponents_scale(ex, se, want):
    assert render.exponents_linthresh(np.array(ex), np.array(se)) == pytest.approx(want)
