"""Integrators: tableau invariants, measured orders, dense output, sections, status codes."""
import math
from dataclasses import replace

import numpy as np
import pytest

from stickslip_core.errors import InputError
from stickslip_core.integrators import METHODS, SCHEMES, layout as L, records
from stickslip_core.integrators.control import FAC_MIN, SAFETY, predictive_factor
from stickslip_core.integrators.driver import advance
from stickslip_core.integrators.tableaus import DOP853, DP5, RK4
from stickslip_core.orbit import poincare_crossings, run_orbit
from stickslip_core.settings import Settings
from stickslip_core.systems import get_system


@pytest.mark.parametrize("tab", [DP5, DOP853, RK4], ids=lambda t: t.name)
def test_tableau_invariants(tab):
    np.testing.assert_allclose(tab.A.sum(axis=1), tab.c, atol=1e-15)   # rows sum to the nodes
    assert tab.b.sum() == pytest.approx(1.0, abs=1e-15)                   # weights sum to one
    s = tab.b.size
    for k in range(tab.e.size // (s + 1)):                               # each estimate: b - bhat
        assert tab.e[k * (s + 1):(k + 1) * (s + 1)].sum() == pytest.approx(0.0, abs=1e-15)
    assert np.all(np.triu(tab.A) == 0)                                    # explicit
    if tab.P.size:  # dense output reproduces the step at theta = 1 (DOP853's D rows are ~1e3)
        tol = 1e-14 * max(1.0, np.abs(tab.P).max())
        np.testing.assert_allclose(tab.P.sum(axis=1)[:s], tab.b, atol=tol)
        np.testing.assert_allclose(tab.P.sum(axis=1)[s:], 0.0, atol=tol)


def _fixed_step_error(tab, h, T=10.0, with_dense=False):
    """Integrate x'' = -x, x(0)=1, v(0)=0 with a fixed step; error at T against cos/sin."""
    sysm = get_system("harmonic")
    p = sysm.param_vector(sysm.params())
    cfg = np.zeros(L.N_CFG)
    cfg[[L.RTOL, L.ATOL, L.H_MAX, L.ESCAPE_NORM, L.H_FIXED]] = [1e-6, 1e-6, 10.0, 1e9, h]
    icfg = np.zeros(L.N_ICFG, dtype=np.int64)
    icfg[L.MAX_STEPS] = 10**8
    icfg[L.CONTROLLER] = L.CTRL_FIXED
    icfg[L.FAMILY] = L.FAMILY_ERK
    icfg[L.SECTION_INDEX] = 0
    icfg[L.SECTION_DIRECTION] = L.DIR_DOWN
    z = np.array([1.0, 0.0, 0.0])
    poinc = np.zeros((16, 3))
    stats = np.zeros(L.N_STATS, dtype=np.int64)
    problem = records.problem(sysm.sid, p, cfg, icfg, records.scheme(tab, 5.0))
    track = records.Track(z, np.zeros(L.ACC_LOG0 + 1), poinc, stats, np.zeros(L.N_CSTATE))
    status, t = advance(problem, track, 0.0, T, True)
    assert status == L.OK and t == T
    err = max(abs(z[0] - math.cos(T)), abs(z[1] + math.sin(T)))
    # section x = 0 downwards: t = pi/2 + 2 pi k, v = -1
    k = stats[L.N_STORED]
    t_exact = np.pi / 2 + 2 * np.pi * np.arange(k)
    sec_err = max(np.max(np.abs(poinc[:k, 0] - t_exact)), np.max(np.abs(poinc[:k, 2] + 1)))
    return err, sec_err


@pytest.mark.parametrize("tab,order,hs", [(RK4, 4, [0.2, 0.1, 0.05]), (DP5, 5, [0.2, 0.1, 0.05]),
                                          (DOP853, 8, [0.8, 0.4, 0.2])], ids=["rk4", "dp5", "dop853"])
def test_measured_order_of_convergence(tab, order, hs):
    errs = [_fixed_step_error(tab, h)[0] for h in hs]
    rates = [math.log2(errs[i] / errs[i + 1]) for i in range(len(hs) - 1)]
    assert abs(rates[-1] - order) < 0.3, rates


@pytest.mark.parametrize("tab,rate,h", [(RK4, 3.7, 0.1), (DP5, 3.7, 0.1), (DOP853, 6.5, 0.4)],
                         ids=["rk4", "dp5", "dop853"])
def test_dense_output_locates_sections_to_its_order(tab, rate, h):
    """Section error of the interpolant shrinks at least like h^4 (Hermite: local O(h^4); DP5's
    interpolant is of order 4), like h^7 for DOP853's (order 7, its three extra stages)."""
    e1 = _fixed_step_error(tab, h)[1]
    e2 = _fixed_step_error(tab, h / 2)[1]
    assert math.log2(e1 / e2) > rate


@pytest.mark.parametrize("method", ["dp5", "dop853"])
def test_poincare_crossings_of_the_harmonic_oscillator_are_exact_to_1e8(method):
    """x = cos(omega t) + ..., section v = 0 downward crossings happen at x = 1, t = 2 pi k / omega
    (velocity v = -omega x0 sin(omega t) goes from + to - at the maxima of x)."""
    omega = 1.7
    s = Settings(method=method, rtol=1e-12, atol=1e-12, transient=0.0, time=40.0, section="v=0:-",
                 n_history=2, n_batches=2, h_max=1.0)
    run = run_orbit("harmonic", {"omega": omega}, (0.3, 0.8), s)
    np.testing.assert_array_equal(poincare_crossings("harmonic", {"omega": omega}, (0.3, 0.8), s), run.poincare)
    amp = math.hypot(0.3, 0.8 / omega)
    phase = math.atan2(0.8 / omega, 0.3)     # x = amp cos(omega t - phase)
    k = np.arange(len(run.poincare))
    t_exact = (phase + 2 * np.pi * (k + (phase < 0))) / omega
    assert len(run.poincare) == int((40.0 * omega - phase) // (2 * np.pi)) + 1
    np.testing.assert_allclose(run.poincare[:, 0], t_exact, atol=1e-8, rtol=0)
    np.testing.assert_allclose(run.poincare[:, 1], amp, atol=1e-8, rtol=0)
    np.testing.assert_allclose(run.poincare[:, 2], 0.0, atol=1e-8)


@pytest.mark.parametrize("method", ["dp5", "dop853"])
def test_double_crossing_within_one_step_is_found(method):
    """Section x = 0.9999 (both directions) of x = cos t is crossed twice within 0.03 time units
    around every maximum; steps are much longer, yet every crossing must be recorded."""
    s = Settings(method=method, rtol=1e-6, atol=1e-8, transient=0.0, time=20 * np.pi, section="x=0.9999:both",
                 n_history=2, n_batches=2, h_max=2.0)
    run = run_orbit("harmonic", {}, (1.0, 0.0), s)
    assert 20 * np.pi / run.stats["n_steps"] > 5 * 2 * math.acos(0.9999)   # steps span both crossings
    t_cross = np.sort(np.concatenate([2 * np.pi * np.arange(1, 11) - math.acos(0.9999),
                                      2 * np.pi * np.arange(0, 10) + math.acos(0.9999)]))
    assert run.n_crossings == len(t_cross)
    # crossing times near a turning point are ill-conditioned (dt = dx / x', x' ~ 0.014)
    np.testing.assert_allclose(run.poincare[:, 0], t_cross, atol=1e-3)


@pytest.mark.parametrize("method,tols", [("dp5", (1e-6, 1e-10)), ("dop853", (1e-6, 1e-10)), ("paper", (1e-2, 1e-3))])
def test_adaptive_error_follows_the_tolerance(method, tols):
    """DP5: rtol; the paper's scheme: its increment bound delta (Eqs. 11-12), so error ~ delta^4."""
    errs = []
    for tol in tols:
        s = Settings(method=method, rtol=tol, atol=tol, transient=0.0, time=30.0, n_history=2, n_batches=2,
                     h_max=10.0)
        run = run_orbit("harmonic", {}, (1.0, 0.0), s)
        assert run.status == "ok"
        errs.append(max(abs(run.x_final[0] - math.cos(30.0)), abs(run.x_final[1] + math.sin(30.0))))
    assert errs[1] < errs[0] / 100, errs


def test_status_codes_instead_of_exceptions():
    base = dict(transient=0.0, time=200.0, n_history=2, n_batches=2)
    run = run_orbit("stickslip", {"beta2": -0.1}, None, Settings(method="dp5", **base))
    assert run.status == "escaped" and "escape_norm" in run.message
    run = run_orbit("lorenz", {}, None, Settings(method="dp5", max_steps=50, **base))
    assert run.status == "max_steps" and run.stats["n_steps"] == 50
    run = run_orbit("lorenz", {}, None, Settings(method="rk4", h=0.5, **base))   # unstable fixed step
    assert run.status in ("nonfinite", "escaped")


def test_every_method_is_registered_with_a_summary():
    for name, m in METHODS.items():
        assert m.name == name and m.summary
        sc = SCHEMES[name]
        assert np.all(np.isfinite(sc.A)) and np.all(np.isfinite(sc.b)) and sc.q == m.q
        if m.family == L.FAMILY_ERK:
            assert abs(sc.b.sum() - 1.0) < 1e-12
        else:   # the Butcher nodes of a Rosenbrock method: its stage matrix alpha's row sums
            np.testing.assert_allclose(sc.c, m.tableau.alpha.sum(axis=1), atol=0)


def test_predictive_factor_extrapolates_a_geometric_error_growth():
    """Gustafsson's predictive factor: with the error growing by r per step at a constant h, the
    proposed step makes the next error SAFETY^q (< 1) if the trend goes on (the PI factor would
    propose as if it stayed); at a steady error it is the plain I-controller."""
    q = 5.0
    for r in (1.0, 3.0, 10.0):
        err = 0.5
        fac = predictive_factor(err, err / r, 1e-3, 1e-3, q)
        assert fac == pytest.approx(SAFETY * (r * err) ** (-1.0 / q), rel=1e-12)
        # the next error at h fac, growing by r again: err r fac^q = SAFETY^q
        assert err * r * fac ** q == pytest.approx(SAFETY ** q, rel=1e-12)
    assert predictive_factor(1e6, 1e-2, 1e-3, 1e-3, q) == FAC_MIN


@pytest.mark.parametrize("method", ["rodas5p", "auto"])
def test_decelerations_into_stick_do_not_fail_every_second_step(method):
    """Chaos-map point xi2 = 0.1, gamma = 1.9 (mass 2 sticks 97% of the time): while a mass
    decelerates into stick the error grows geometrically at a constant step (the friction law's
    derivatives grow like 1/|w|^k), and a controller that assumes a constant error proposed
    steps that failed every second attempt there (14% of all steps rejected). With the
    predictive factor 2-3% are."""
    params = dict(beta=21, v0=0.2, alpha0=0.0045, alpha1=0.01, alpha2=0.19, beta1=0.12, beta2=0.2, xi1=0.1,
                  xi2=0.1, gamma=1.9)
    run = run_orbit("stickslip", params, (-0.1, 0.0, 0.2, 0.0),
                    Settings(method=method, transient=100.0, time=100.0, exponents=1, n_history=2, n_batches=2))
    assert run.status == "ok" and run.stick_time[1] / 100.0 > 0.9
    assert run.stats["n_rejected"] < 0.05 * run.stats["n_steps"], run.stats


def test_an_unknown_system_id_is_refused_before_any_kernel_runs():
    """A system id without a kernel branch would integrate a NaN field; the record refuses it."""
    cfg, icfg = np.zeros(L.N_CFG), np.zeros(L.N_ICFG, dtype=np.int64)
    with pytest.raises(InputError) as err:
        records.problem(99, np.zeros(3), cfg, icfg, SCHEMES["dp5"])
    assert err.value.field == "system" and "99" in str(err.value)
    with pytest.raises(ValueError, match="slots"):
        records.problem(get_system("lorenz").sid, np.zeros(3), cfg[:3], icfg, SCHEMES["dp5"])


def test_a_grown_section_buffer_receives_the_crossings_after_it_grew():
    """With a stop rule the section buffer grows by replacement (``run_orbit``): the crossings
    after the growth must land in the new buffer, each row equal to the same crossing of a run
    whose buffer was large enough from the start (a stale reference would leave those rows
    uninitialised). A segment that fills the buffer before it can grow drops its last crossings."""
    s = Settings(method="dp5", transient=5.0, time=60.0, section="z=27:-", n_history=6, n_batches=2)
    small = run_orbit("lorenz", {}, (1.0, 1.0, 1.0), replace(s, max_poincare=8), stop=lambda *a: False)
    large = run_orbit("lorenz", {}, (1.0, 1.0, 1.0), replace(s, max_poincare=4096))
    assert len(small.poincare) > 8 * 4
    rows = np.searchsorted(large.poincare[:, 0], small.poincare[:, 0])
    np.testing.assert_array_equal(small.poincare, large.poincare[rows])
