"""The exact (Filippov) stick-slip model: events, saltation matrices, exponents, limits.

Independent truths used here: closed-form piecewise solutions of a single mass on a moving
spring anchor (mass 2 held by a huge static limit, gamma = 0, linear springs), the Fig. 3
stick/stick phase (y1 = y2 = v0 t until 0.1 y + 0.1 y^3 = 1, i.e. t = 10), finite differences
of the flow map (for the tangent vectors through stick, release and pass-through), the
eigenvalues at a sliding equilibrium, and the smoothed law at eps = 1e5..1e6, which
converges to the exact model like eps^(-1/2) (the smoothed law releases below the static
limit by about 2 sqrt(2 gamma / (pi eps)) of it).
"""
import json
import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.optimize import brentq

from stickslip_core.errors import InputError
from stickslip_core.integrators import METHODS
from stickslip_core.orbit import initial_frame, run_orbit
from stickslip_core.point import compute_point
from stickslip_core.settings import Settings
from stickslip_core.systems import get_system, kernels, stickslip, stickslip_exact

FIG3 = dict(gamma=3, beta=1, v0=0.2, alpha0=0, alpha1=0, alpha2=0, beta1=0.1, beta2=0.1, xi1=0.1, xi2=0.1)
FIG3_X0 = (0.0, 0.2, 0.0, 0.2)
FIG7 = dict(gamma=3, beta=0.5, v0=0.2, alpha0=0.1, alpha1=0, alpha2=0, beta1=0.1, beta2=0.1, xi1=0.1, xi2=0.1)
FIG7_X0 = (0.0, 0.0, 0.12, 0.0)
FIG17 = dict(gamma=3, beta=0.04, v0=0.2, alpha0=0.1, alpha1=0.03, alpha2=0, beta1=0.31, beta2=0.1, xi1=0.12, xi2=2)
FIG17_X0 = (0.0, 0.7, 0.0, 0.0)

MAX_STEPS = 2_000_000     # every run here is bounded; none needs more than ~1e5 steps


def _settings(T, m=0, rtol=1e-10, section="y1dot=0:-", n_history=2, **kw):
    return Settings(method="exact", rtol=rtol, atol=rtol * 1e-2, transient=kw.pop("transient", 0.0), time=T,
                    exponents=m, section=section, n_history=n_history, n_batches=2, max_steps=MAX_STEPS, **kw)


def _exact(params, x0, settings):
    run = run_orbit("stickslip_exact", params, x0, settings)
    assert run.status == "ok", run.message
    return run


# ------------------------------------------------------------------------- registry and model

def test_registered_with_the_names_of_the_smoothed_model():
    ex, sm = get_system("stickslip_exact"), get_system("stickslip")
    assert ex.exact and ex.sid == kernels.STICKSLIP_EXACT == 3
    assert ex.param_names == sm.param_names and ex.state_names == sm.state_names
    assert ex.defaults == sm.defaults and ex.default_x0 == sm.default_x0 and ex.n_contacts == 2
    for name in ("XI1", "XI2", "ALPHA0", "ALPHA1", "ALPHA2", "BETA", "BETA1", "BETA2", "GAMMA", "V0", "EPS"):
        assert getattr(stickslip_exact, name) == getattr(stickslip, name)
    ex.params({"eps": 0.0})                       # eps is ignored, so not required positive
    with pytest.raises(InputError, match="xi1"):
        ex.params({"xi1": 0.0})
    with pytest.raises(InputError, match="settings.method"):
        run_orbit("stickslip_exact", None, None, Settings(method="dp5", time=1.0))


def test_eps_is_ignored():
    a = _exact(dict(FIG7, eps=1e3), FIG7_X0, _settings(30.0))
    b = _exact(dict(FIG7, eps=7.0), FIG7_X0, _settings(30.0))
    assert np.array_equal(a.poincare, b.poincare) and np.array_equal(a.x_final, b.x_final)


def test_mode_field_is_the_slip_law_and_its_jacobian_matches_differences():
    s = get_system("stickslip_exact")
    p = s.param_vector(s.params(dict(FIG7, alpha1=0.07, alpha2=0.05, gamma=1.3)))
    rng = np.random.default_rng(3)
    f, fp, fm = np.empty(4), np.empty(4), np.empty(4)
    J = np.empty((4, 4))
    for mode in ([1, 1], [-1, 1], [0, -1], [1, 0], [0, 0]):
        mode = np.array(mode, dtype=np.int64)
        for _ in range(5):
            x = rng.uniform(-1, 1, 4)
            for i, k in enumerate((1, 3)):          # put every slipping contact on its branch
                if mode[i] != 0:
                    x[k] = p[stickslip.V0] + mode[i] * rng.uniform(0.05, 1.0)
                else:
                    x[k] = p[stickslip.V0]
            stickslip_exact.rhs(x, p, mode, f)
            for i, k in enumerate((1, 3)):
                lim = 1.0 if i == 0 else p[stickslip.BETA]
                xi = p[stickslip.XI1] if i == 0 else p[stickslip.XI2]
                w = x[k] - p[stickslip.V0]
                F = stickslip_exact.holding_force(i, x, p)
                expect = 0.0 if mode[i] == 0 else (F - lim * np.sign(w) / (1 + p[stickslip.GAMMA] * abs(w))) / xi
                assert f[k] == pytest.approx(expect, rel=1e-13, abs=1e-13)
            tr = stickslip_exact.jac(x, p, mode, J)
            assert tr == pytest.approx(np.trace(J), rel=1e-14)
            for j in range(4):
                h = 1e-6
                xp, xm = x.copy(), x.copy()
                xp[j] += h
                xm[j] -= h
                stickslip_exact.rhs(xp, p, mode, fp)
                stickslip_exact.rhs(xm, p, mode, fm)
                np.testing.assert_allclose(J[:, j], (fp - fm) / (2 * h), atol=1e-7)


# ------------------------------------------------------------------------- sticking and release

def test_fig3_stick_phase_is_exact_and_releases_at_the_static_limit():
    """Both masses start stuck at rest in the springs' equilibrium: y1 = y2 = v0 t exactly, until
    the holding force -0.1 y - 0.1 y^3 reaches -1 at y = 2, t = 10; both release together."""
    s = get_system("stickslip_exact")
    p = s.param_vector(s.params(FIG3))
    run = _exact(FIG3, FIG3_X0, _settings(9.99))
    v0 = 0.2
    assert run.x_final[1] == v0 and run.x_final[3] == v0                 # bit for bit
    assert abs(run.x_final[0] - v0 * 9.99) < 1e-13 and run.x_final[0] == run.x_final[2]
    assert np.all(np.abs(run.stick_time - 9.99) < 1e-12)
    run = _exact(FIG3, FIG3_X0, _settings(10.5))
    np.testing.assert_allclose(run.stick_time, 10.0, rtol=0, atol=1e-10)  # release at |F| = 1
    assert stickslip_exact.holding_force(0, np.array([2.0, v0, 2.0, v0]), p) == pytest.approx(-1.0, abs=1e-15)
    assert run.x_final[1] < v0 and run.x_final[0] == run.x_final[2]       # slipping back, symmetric


class SingleMass:
    """Mass 2 held by a huge static limit moves with the belt, y2 = v0 t; mass 1 with gamma = 0,
    alpha0 = beta2 = 0 and negative damping a1 < 0 obeys, slipping backwards,
    xi1 y'' + a1 y' + k y = v0 t + 1, a damped oscillator about a ramp; stuck, its holding force
    F1 = -a1 v0 - k y1 + y2 falls at v0 (1 - k) until F1 = -1. The cycle from the first release
    is periodic (the release state is the same in the frame of the ramp)."""

    xi1, a1, k, v0 = 1.0, -0.1, 2.0, 0.5
    params = dict(xi1=1.0, xi2=1.0, alpha0=0.0, alpha1=-0.1, alpha2=0.0, beta=1e6, beta1=1.0, beta2=0.0,
                  gamma=0.0, v0=0.5)
    x0 = (0.0, 0.5, 0.0, 0.5)

    def __init__(self):
        xi1, a1, k, v0 = self.xi1, self.a1, self.k, self.v0
        self.t_release = (1 - a1 * v0) / (v0 * (k - 1))
        b = v0 / k
        a = (1 - a1 * b) / k
        z = a1 / (2 * xi1)
        wd = math.sqrt(k / xi1 - z * z)
        A = v0 * self.t_release - (a + b * self.t_release)
        B = (v0 - b + z * A) / wd
        self.y = lambda s: a + b * (self.t_release + s) + math.exp(-z * s) * (A * math.cos(wd * s) + B * math.sin(wd * s))
        self.w = lambda s: b - v0 + math.exp(-z * s) * ((-z * A + wd * B) * math.cos(wd * s)
                                                         + (-z * B - wd * A) * math.sin(wd * s))
        grid = np.linspace(0.01, 3 * math.pi / wd, 4001)
        wg = np.array([self.w(s) for s in grid])
        j = int(np.argmax(wg > 0))
        self.slip = brentq(self.w, grid[j - 1], grid[j], xtol=1e-15, rtol=1e-15)
        self.F_stick = -a1 * v0 - k * self.y(self.slip) + v0 * (self.t_release + self.slip)
        self.stick = (self.F_stick + 1) / (v0 * (k - 1))
        self.period = self.slip + self.stick

    def onsets(self, n):
        return self.t_release + self.slip + self.period * np.arange(n)


def test_single_mass_stick_slip_cycle_matches_the_closed_form():
    sm = SingleMass()
    assert -1 < sm.F_stick < 1                       # the return to belt speed is a stick
    T = sm.t_release + 8 * sm.period + 0.4 * sm.slip
    # many segments: the mode is re-read from the state at every call boundary
    run = _exact(sm.params, sm.x0, _settings(T, m=2, section="y1dot=0.5:+", n_history=20))
    onsets = sm.onsets(8)
    assert len(run.poincare) == 8                    # y1dot = v0 upwards: the stick onsets, only
    np.testing.assert_allclose(run.poincare[:, 0], onsets, rtol=0, atol=1e-8)
    np.testing.assert_allclose(run.poincare[:, 2], sm.v0, rtol=0, atol=1e-12)
    assert abs(run.stick_time[0] - (sm.t_release + 8 * sm.stick)) < 1e-8
    assert abs(run.stick_time[1] - T) < 1e-9         # mass 2 never leaves the belt


def test_event_times_converge_under_tolerance_refinement():
    sm = SingleMass()
    T = sm.t_release + 6 * sm.period + 0.3 * sm.slip
    errs = []
    for rtol in (1e-6, 1e-8, 1e-10):
        # h_max far above the steps: the tolerance alone sets them (at the default h_max = 0.1
        # the steps of rtol >= 1e-7 are all h_max here, and so are the errors)
        run = _exact(sm.params, sm.x0, _settings(T, m=1, rtol=rtol, section="y1dot=0.5:+", h_max=10.0))
        assert len(run.poincare) == 6
        errs.append(max(np.max(np.abs(run.poincare[:, 0] - sm.onsets(6))),
                        abs(run.stick_time[0] - (sm.t_release + 6 * sm.stick))))
    assert errs[0] < 1e-4 and errs[2] < 1e-8, errs
    assert errs[1] < errs[0] / 5 and errs[2] < errs[1] / 5, errs


def test_grazing_periodic_slip_is_followed_without_looping():
    """Undamped, the single mass released at F1 = -1 slips with w = -(v0 - v0/k)(1 - cos wt):
    every period it returns to belt speed tangentially, with the holding force exactly at the
    limit (a grazing orbit: sticking and slipping on give the same motion)."""
    sm = SingleMass()
    params = dict(sm.params, alpha1=0.0)
    k, v0 = sm.k, sm.v0
    om = math.sqrt(k / sm.xi1)
    t_rel = 1 / (v0 * (k - 1))
    T = t_rel + 20 * 2 * math.pi / om + 0.7
    run = _exact(params, sm.x0, _settings(T, m=1, rtol=1e-9, section="y1dot=0.5:+"))
    s = T - t_rel
    y_exact = 1 / k + v0 / k * T + (v0 - v0 / k) / om * math.sin(om * s)
    v_exact = v0 / k + (v0 - v0 / k) * math.cos(om * s)
    assert abs(run.x_final[0] - y_exact) < 1e-7 and abs(run.x_final[1] - v_exact) < 1e-7
    assert abs(run.stick_time[0] - t_rel) < 1e-6
    assert run.stats["n_steps"] < 20_000
    assert np.isfinite(run.seg_logs).all()


@pytest.mark.parametrize("phase0", [-math.pi, -2.5, -1.9])
def test_shallow_double_crossing_inside_one_step_is_found(phase0):
    """Mass 1 slips backwards, y1 - y_p = R sin(omega t + phase0), with an amplitude that lifts
    w above 0 by delta = 1e-6 for 2 sqrt(2 delta / (v0 - v0/k)) / omega = 0.004 time units,
    a tenth of a step: w is negative at both ends of the step that holds the excursion. At the
    first zero the holding force is admissible and the mass sticks for -k e / (v0 (k - 1)); a
    sign test on step ends misses the excursion and the stick altogether."""
    sm = SingleMass()
    params = dict(sm.params, alpha1=0.0)
    k, v0, delta = sm.k, sm.v0, 1e-6
    b = v0 / k
    om = math.sqrt(k / sm.xi1)
    R = (v0 - b + delta) / om
    psi = -math.acos((v0 - b) / (om * R))          # phase of the first w = 0
    t_hit = (psi - phase0) / om
    stick = -k * R * math.sin(psi) / (v0 * (k - 1))
    width = 2 * math.sqrt(2 * delta / (v0 - b)) / om
    assert width < 0.005 and 0 < stick < width
    x0 = (1 / k + R * math.sin(phase0), b + om * R * math.cos(phase0), 0.0, v0)
    # end well past the excursion, the stick and the release (then a grazing slip as above)
    T = t_hit + 0.3
    run = _exact(params, x0, _settings(T, rtol=1e-9, section="y1dot=0.5:+", h_max=5.0))
    assert T / run.stats["n_steps"] > 8 * width      # the excursion lies inside one step
    assert abs(run.stick_time[0] - stick) < 1e-6
    assert len(run.poincare) == 1 and abs(run.poincare[0, 0] - t_hit) < 1e-6


# ------------------------------------------------------------------------- tangent space

def _fd_flow_map(params, x0, T, Q, d=1e-6):
    cols = []
    for q in Q.T:
        xp = _exact(params, np.add(x0, d * q), _settings(T, rtol=1e-12)).x_final
        xm = _exact(params, np.subtract(x0, d * q), _settings(T, rtol=1e-12)).x_final
        cols.append((xp - xm) / (2 * d))
    return np.array(cols).T


def test_tangent_vectors_through_passing_through_match_finite_differences():
    """Fig. 7's parameters started far from the belt speed: both masses pass w = 0 four times in
    5 time units and never stick. The saltation a+/a- at each reversal is in the tangent map
    and in tau: every log r_kk agrees with the QR of the finite-difference flow map, and the sum
    of exponents, the divergence and log|det Phi| are one number."""
    x0, T = (3.0, 0.0, 3.0, 0.0), 5.0
    run = _exact(FIG7, x0, _settings(T, m=4, rtol=1e-12, section="y1dot=0.2:both"))
    assert run.n_crossings == 4 and np.all(run.stick_time == 0)
    Phi = _fd_flow_map(FIG7, x0, T, initial_frame(4, 4))
    r_fd = np.log(np.abs(np.diag(np.linalg.qr(Phi)[1])))
    logs = run.seg_logs.sum(axis=0)
    # differencing noise: ~1e-6 of the largest singular value (e^3.5) in the weakest direction
    np.testing.assert_allclose(logs, r_fd, rtol=0, atol=2e-5)
    assert abs(logs.sum() - run.trace_integral) < 1e-8
    assert abs(run.trace_integral - math.log(abs(np.linalg.det(Phi)))) < 2e-5


def test_tangent_vectors_through_stick_and_release_match_finite_differences():
    """Fig. 7 from its caption's start: stick onsets (velocity perturbation projected out),
    releases (S = I) and both masses stuck at once. The two surviving directions agree with the
    finite-difference flow map; the collapsed ones are -inf exactly, and the finite-difference
    map has rank 2 (its other singular values are at the differencing noise)."""
    T = 30.0
    run = _exact(FIG7, FIG7_X0, _settings(T, m=4, rtol=1e-12))
    assert np.all(run.stick_time > 10)
    Phi = _fd_flow_map(FIG7, FIG7_X0, T, initial_frame(4, 4))
    r_fd = np.log(np.abs(np.diag(np.linalg.qr(Phi)[1])))
    logs = run.seg_logs.sum(axis=0)
    np.testing.assert_allclose(logs[:2], r_fd[:2], rtol=0, atol=1e-6)
    assert np.all(logs[2:] == -np.inf) and run.trace_integral == -np.inf
    sv = np.linalg.svd(Phi, compute_uv=False)
    assert sv[1] > 1.0 and sv[2] < 1e-6 * sv[0]


def test_sum_of_exponents_is_the_divergence_and_infinite_count_is_the_rank_loss():
    # No stick in the window: finite, with the reversal saltations (checked above against det Phi).
    s = _settings(5.0, m=4)
    pr = compute_point("stickslip_exact", FIG7, (3.0, 0.0, 3.0, 0.0), s)
    assert np.all(np.isfinite(pr.exponents))
    # to ten times the tangent vectors' tolerance (integration error of log |det Phi|)
    assert pr.exponents.sum() == pytest.approx(pr.divergence_mean, rel=10 * s.rtol * s.tangent_tol_factor)
    # Fig. 17: mass 2 never sticks (beta = 0.04, xi2 = 2), mass 1 does: one direction collapses.
    pr = compute_point("stickslip_exact", FIG17, FIG17_X0, _settings(300.0, m=4, rtol=1e-8, section="y2dot=0:-"))
    assert pr.stick_fraction[1] == 0 and pr.stick_fraction[0] > 0.5
    assert np.all(np.isfinite(pr.exponents[:3])) and pr.exponents[3] == -np.inf
    assert pr.divergence_mean == -np.inf == pr.exponents.sum()


def test_both_masses_stuck_gives_minus_inf_in_valid_json():
    pr = compute_point("stickslip_exact", FIG3, FIG3_X0, _settings(60.0, m=4))
    assert pr.status == "ok"
    assert np.all(np.isfinite(pr.exponents[:2])) and np.all(pr.exponents[2:] == -np.inf)
    text = pr.to_json()
    assert "NaN" not in text and "Infinity" not in text
    d = json.loads(text)
    assert d["exponents"][2:] == ["-inf", "-inf"] and d["divergence_mean"] == "-inf"
    assert all(isinstance(v, float) for v in d["exponents"][:2])


def test_a_stick_in_the_transient_only_does_not_collapse_the_spectrum():
    """Started stuck, the masses release and settle on steady sliding (w = -v0), a stable
    focus of the slip field: with a transient the four exponents are Re(eig J) there (two
    pairs); without it the stick at t = 0 is in the window and two are -inf."""
    params = dict(gamma=0.1, beta=1.0, v0=1.0, alpha0=0.1, alpha1=0.5, alpha2=0.5, beta1=0.1, beta2=0.1, xi1=0.5,
                  xi2=0.7)
    x0 = (0.0, 1.0, 0.0, 1.0)
    st = _settings(400.0, m=4, rtol=1e-8, transient=30.0)
    pr = compute_point("stickslip_exact", params, x0, st)
    s = get_system("stickslip_exact")
    J = np.zeros((4, 4))
    trace = stickslip_exact.jac(pr.x_final, s.param_vector(s.params(params)), np.array([-1, -1]), J)
    re = np.sort(np.linalg.eigvals(J).real)[::-1]
    np.testing.assert_allclose(pr.exponents, re, atol=4e-3)
    assert pr.divergence_mean == pytest.approx(trace, rel=1e-8)
    assert pr.exponents.sum() == pytest.approx(pr.divergence_mean, rel=10 * st.rtol * st.tangent_tol_factor)
    pr0 = compute_point("stickslip_exact", params, x0, _settings(40.0, m=4, rtol=1e-8))
    assert np.all(pr0.exponents[2:] == -np.inf) and np.all(np.isfinite(pr0.exponents[:2]))


@pytest.mark.parametrize("params, x0, bound", [(FIG7, FIG7_X0, 0.035), (FIG17, FIG17_X0, 0.02)])
def test_few_steps_are_rejected_after_releases(params, x0, bound):
    """A release starts a slip that accelerates away from the belt speed at up to gamma limit /
    xi (25 on Fig. 17), from a state the stuck mode's long steps reached: the step that mode had
    grown to was rejected one to three times after every release (rejections 4.9% of the steps on
    Fig. 7 and 2.9% on Fig. 17 over 2000 time units at rtol 1e-8); a fresh starting step in the
    new mode takes that to 2.4% and 1.1%."""
    run = _exact(params, x0, _settings(2000.0, m=1, rtol=1e-8))
    assert run.stats["n_rejected"] < bound * run.stats["n_steps"], run.stats


def test_max_steps_bounds_the_loop():
    run = run_orbit("stickslip_exact", FIG7, FIG7_X0, replace(_settings(1e6, m=4, rtol=1e-8), max_steps=500))
    assert run.status == "max_steps" and run.stats["n_steps"] == 500


# ------------------------------------------------------------------------- the smoothed law's limit

SMOOTH_METHOD = "ros34pw2" if "ros34pw2" in METHODS else "dp5"


def _smoothed(params, x0, eps, T, m=1):
    s = Settings(method=SMOOTH_METHOD, rtol=1e-10, atol=1e-12, transient=0.0, time=T, exponents=m, n_history=2,
                 n_batches=2, max_steps=MAX_STEPS)
    pr = compute_point("stickslip", dict(params, eps=eps), x0, s, confirm_cycles=False)   # finite-time averages
    assert pr.status == "ok", pr.message
    return pr


def _gap(a, b, k):
    assert len(a.poincare) >= k and len(b.poincare) >= k
    d = np.abs(a.poincare[:k] - b.poincare[:k])
    return d[:, 0].max(), d[:, 1:].max()


@pytest.mark.parametrize("params,x0,T,k", [(FIG3, FIG3_X0, 60.0, 3), (FIG7, FIG7_X0, 60.0, 5)],
                         ids=["fig3", "fig7"])
def test_smoothed_law_converges_to_the_exact_model(params, x0, T, k):
    """Stated tolerance at eps = 1e6: section times within 0.3, section points within 3e-3,
    finite-time lambda1 within 3e-3; from eps = 1e5 to 1e6 every gap shrinks by >= 2.5
    (eps^(-1/2) predicts 3.2)."""
    ex = compute_point("stickslip_exact", params, x0, _settings(T, m=1), confirm_cycles=False)
    gaps = []
    for eps in (1e5, 1e6):
        sm = _smoothed(params, x0, eps, T)
        gaps.append((*_gap(ex, sm, k), abs(ex.exponents[0] - sm.exponents[0])))
    (dt5, dx5, dl5), (dt6, dx6, dl6) = gaps
    assert dt6 < 0.3 and dx6 < 3e-3 and dl6 < 3e-3, gaps
    assert dt5 > 2.5 * dt6 and dx5 > 2.5 * dx6, gaps


@pytest.mark.extensive
def test_smoothed_law_with_dp5_at_eps_1e5_agrees():
    """Fig. 3 as in the fast test, with explicit DP5 at eps = 1e5 (the stiff solver is not
    involved): section times within 0.3, points within 1e-2, finite-time lambda1 within 5e-3."""
    ex = compute_point("stickslip_exact", FIG3, FIG3_X0, _settings(60.0, m=1))
    s = Settings(method="dp5", rtol=1e-9, atol=1e-11, transient=0.0, time=60.0, exponents=1, n_history=2,
                 n_batches=2, max_steps=10**9)
    sm = compute_point("stickslip", dict(FIG3, eps=1e5), FIG3_X0, s)
    dt, dx = _gap(ex, sm, 3)
    assert dt < 0.3 and dx < 1e-2 and abs(ex.exponents[0] - sm.exponents[0]) < 5e-3


@pytest.mark.extensive
def test_fig7_lambda1_agrees_with_the_smoothed_law_over_2000():
    s = Settings(method="exact", transient=0.0, time=2000.0, exponents=1, n_history=20, n_batches=10,
                 max_steps=MAX_STEPS)
    ex = compute_point("stickslip_exact", FIG7, FIG7_X0, s)
    sm = compute_point("stickslip", dict(FIG7, eps=1e6), FIG7_X0,
                       replace(s, method=SMOOTH_METHOD, max_steps=10**9))
    se = math.hypot(ex.exponents_stderr[0], sm.exponents_stderr[0])
    assert abs(ex.exponents[0] - sm.exponents[0]) < max(3 * se, 2e-3)
    assert np.allclose(ex.stick_fraction, sm.stick_fraction, atol=0.05)
