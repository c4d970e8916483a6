"""Hard cases: the smoothed model on its stiff path (``STIFF``), on explicit DP5 where that is
affordable, and the exact (Filippov) model, each asserting the behaviour expected of it.

Two kinds of agreement, with two kinds of tolerance:

* the same model by two integrators (STIFF against DP5 at one eps) differs by integration error
  only: rtol = 1e-8 amplified by the flow over the window, so section points and states agree
  to 1e-5 or better and finite-time exponents to 1e-6 (chaotic windows excepted);
* the smoothed model against the exact one differs by the model error of eps: the smoothed
  law releases below the static limit by about 2 sqrt(2 gamma / (pi eps)) of it and creeps at
  |w| ~ 1/eps instead of sticking, so gaps shrink like eps^(-1/2) (3.2x per decade; measured
  4x-4.6x on these cases, benchmarks/eps.py and docs/eps.md). The tolerances below are that
  rate (a gap must shrink by >= 2.5x per decade, or a stated factor over several) and the size
  of the gap at the largest eps, about twice what was measured. Exponents over a long window
  are compared within 3 combined batch-means standard errors plus the model error.

Every run carries a ``max_steps`` cap far above what it needs: a stall shows as status
``max_steps``, which fails the test. The expensive checks are marked ``extensive``.
"""
import json
import math
from dataclasses import replace

import numpy as np
import pytest

from stickslip_core.integrators import METHODS
from stickslip_core.point import compute_point
from stickslip_core.settings import Settings

STIFF = "rodas5p" if "rodas5p" in METHODS else "ros34pw2"

# Fig. 12 / Fig. 28 family of the paper (scenes fig12a, fig12b, fig28), xi2 and gamma swept.
F12 = dict(xi1=0.1, gamma=2.03, beta=21.0, v0=0.2, alpha0=0.0045, alpha1=0.01, alpha2=0.19, beta1=0.12, beta2=0.2)
X12 = (-0.1, 0.0, 0.2, 0.0)
FIG3 = dict(gamma=3.0, beta=1.0, v0=0.2, alpha0=0.0, alpha1=0.0, alpha2=0.0, beta1=0.1, beta2=0.1, xi1=0.1, xi2=0.1)
FIG7 = dict(gamma=3.0, beta=0.5, v0=0.2, alpha0=0.1, alpha1=0.0, alpha2=0.0, beta1=0.1, beta2=0.1, xi1=0.1, xi2=0.1)
FIG7_X0 = (0.0, 0.0, 0.12, 0.0)
FIG10 = dict(gamma=3.0, beta=1.0, v0=0.2, alpha0=0.1, alpha1=0.1, alpha2=0.1, beta1=0.1, beta2=0.1, xi1=1.0, xi2=1.0)
FIG10_X0 = (0.0, 0.0, 0.0, 0.0)
FIG11 = dict(FIG3, xi1=1.0, xi2=1.0)
FIG11_X0 = (-0.1, 0.0, 0.2, 0.0)


def _settings(method, T, m=0, rtol=1e-8, transient=0.0, section="y1dot=0:-", max_steps=1_000_000, n_history=2,
              n_batches=2, **kw):
    return Settings(method=method, rtol=rtol, atol=rtol * 1e-2, transient=transient, time=T, exponents=m,
                    section=section, max_steps=max_steps, n_history=n_history, n_batches=n_batches, **kw)


def _exact(params, x0, settings, status="ok"):
    r = compute_point("stickslip_exact", params, x0, replace(settings, method="exact"))
    assert r.status == status, r.message
    return r


def _smooth(params, eps, x0, settings, status="ok"):
    r = compute_point("stickslip", dict(params, eps=eps), x0, settings)
    assert r.status == status, (eps, settings.method, r.message)
    return r


def _section_gap(a, b, k):
    """Largest difference of the first k section points (time and state) of two runs."""
    assert len(a.poincare) >= k and len(b.poincare) >= k, (len(a.poincare), len(b.poincare), k)
    return float(np.max(np.abs(a.poincare[:k] - b.poincare[:k])))


def _shrinks(gaps, factor):
    return all(g1 < g0 / factor for g0, g1 in zip(gaps, gaps[1:]))


# ------------------------------------------------------------------------- eps sweep

def test_eps_sweep_on_a_sticking_case_has_bounded_cost_and_converges_to_the_exact_model():
    """Fig. 12 family, xi2 = 1.2 (both masses stick, one with beta = 21: the smoothed law's
    contraction rate is (2/pi) eps beta / xi2 ~ 11 eps), 40 time units from the caption's start,
    eps = 1e1 ... 1e6. The stiff path needs the same few thousand steps at every eps >= 1e3
    (no stall, no growth with the stiffness); its first six section points and finite-time
    lambda1 converge to the exact model's. DP5 agrees with it where it is affordable (eps <= 1e3)
    and needs steps in proportion to eps."""
    params = dict(F12, xi2=1.2)
    s = _settings(STIFF, 40.0, m=1, max_steps=50_000)
    ex = _exact(params, X12, s)
    k = 6
    assert ex.n_crossings == k
    runs = {eps: _smooth(params, eps, X12, s) for eps in (1e1, 1e2, 1e3, 1e4, 1e5, 1e6)}
    steps = {eps: r.n_steps for eps, r in runs.items()}
    assert max(steps[e] for e in (1e4, 1e5, 1e6)) < 2 * steps[1e3], steps
    big = (1e3, 1e4, 1e5, 1e6)
    sec = [_section_gap(runs[e], ex, k) for e in big]
    lam = [abs(runs[e].exponents[0] - ex.exponents[0]) for e in big]
    assert _shrinks(sec, 2.5) and sec[-1] < 0.03, sec           # measured 1.0, 0.23, 0.054, 0.0125
    assert lam[-1] < 1e-4 and lam[-1] < lam[1] < lam[0], lam    # measured 1.3e-3 ... 7.8e-6
    dp5 = {}
    for eps in (1e2, 1e3):
        dp5[eps] = _smooth(params, eps, X12, replace(s, method="dp5", max_steps=1_000_000))
        assert _section_gap(dp5[eps], runs[eps], len(runs[eps].poincare)) < 1e-5
        assert abs(dp5[eps].exponents[0] - runs[eps].exponents[0]) < 1e-6
    assert dp5[1e3].n_steps > 5 * dp5[1e2].n_steps                 # stability-bound: steps ~ eps
    assert dp5[1e3].n_steps > 10 * runs[1e3].n_steps


def _hausdorff(a, b):
    from scipy.spatial import cKDTree
    return float(max(cKDTree(b).query(a)[0].max(), cKDTree(a).query(b)[0].max()))


STUDY = {   # docs/eps.md: one case per regime of the exact model
    "periodic": (dict(F12, xi2=1.2), X12),
    "quasi_periodic": (FIG11, FIG11_X0),
    "chaotic": (dict(F12, xi2=0.7, gamma=0.2), X12),
}


@pytest.mark.extensive
@pytest.mark.parametrize("kind", list(STUDY))
def test_long_windows_of_each_regime_converge_to_the_exact_model(kind):
    """The three cases of docs/eps.md over the paper's times (transient 500, time 2000): at
    eps = 1e6 the smoothed law (STIFF) has the exact model's regime and period; lambda1 and
    lambda2 agree within 3 combined standard errors plus 0.01 (measured: within 1 standard
    error); the last 1000 section points are within 0.05 (Hausdorff; three times the exact
    model's own sampling floor for the chaotic case) and closer than at eps = 1e5; the stick
    fractions measured with |w| < eps^-1/2 agree within 0.02."""
    params, x0 = STUDY[kind]
    s = _settings(STIFF, 2000.0, m=2, transient=500.0, n_history=20, n_batches=10, max_steps=50_000_000,
                  max_poincare=8192)
    ex = _exact(params, x0, s)
    ref = _exact(params, x0, replace(s, rtol=1e-11, atol=1e-13))
    assert ex.regime == kind
    floor = _hausdorff(ex.poincare[-1000:, 1:], ref.poincare[-1000:, 1:])
    runs = {eps: _smooth(params, eps, x0, s) for eps in (1e5, 1e6)}
    r = runs[1e6]
    assert r.regime == ex.regime and r.period == ex.period, (r.regime, r.period, ex.period)
    for k in (0, 1):
        se = math.hypot(r.exponents_stderr[k], ex.exponents_stderr[k])
        assert abs(r.exponents[k] - ex.exponents[k]) < 3 * se + 0.01, (k, r.exponents, ex.exponents)
    d = {e: _hausdorff(runs[e].poincare[-1000:, 1:], ex.poincare[-1000:, 1:]) for e in runs}
    assert d[1e6] < d[1e5] and d[1e6] < max(0.05, 3 * floor), (d, floor)
    sq = _smooth(params, 1e6, x0, replace(s, exponents=0, stick_threshold=math.sqrt(1e6)))
    np.testing.assert_allclose(sq.stick_fraction, ex.stick_fraction, atol=0.02)


# ------------------------------------------------------------------------- escape

def test_softening_spring_escapes_fast_and_is_flagged_by_every_path():
    """beta2 < 0 is the paper's printed (softening) cubic: the Fig. 12 set escapes to infinity
    at t ~ 9.8 (docs/model.md). Every path must stop at |x| > escape_norm within a few hundred
    (stiff, exact) or a few ten thousand (DP5) steps, report status and regime ``escaped`` in
    valid JSON, and agree on the escape time: STIFF and DP5 at one eps to 1e-3 (integration
    error), the smoothed law to the exact one within 0.02 at eps = 1e6 and 5x closer than at
    eps = 1e3 (measured 0.0033 and 0.18)."""
    params = dict(F12, xi2=1.2, beta2=-0.2)
    s = _settings(STIFF, 100.0, max_steps=200_000)
    ex = _exact(params, X12, s, status="escaped")
    r3 = _smooth(params, 1e3, X12, s, status="escaped")
    r6 = _smooth(params, 1e6, X12, s, status="escaped")
    d3 = _smooth(params, 1e3, X12, replace(s, method="dp5"), status="escaped")
    for r in (ex, r3, r6, d3):
        assert r.regime == "escaped" and r.t_end < 15.0 and "escape_norm" in r.message
        d = json.loads(r.to_json())
        assert d["status"] == d["regime"] == "escaped"
    assert ex.n_steps < 1000 and r3.n_steps < 2000 and r6.n_steps < 2000 and d3.n_steps < 100_000
    assert abs(r3.t_end - d3.t_end) < 1e-3
    assert abs(r6.t_end - ex.t_end) < 0.02 and abs(r6.t_end - ex.t_end) < abs(r3.t_end - ex.t_end) / 5


# ------------------------------------------------------------------------- grazing

class Grazing:
    """Mass 2 held on the belt (beta = 50: it sticks while |F2| < 50, i.e. for t < ~60), mass 1
    undamped with gamma = alpha0 = beta2 = 0, linear springs (1 + beta1 = k = 2), v0 = 1/2.
    Started on the belt, mass 1 sticks until its holding force F1 = -k y1 + y2 reaches -1 at
    t_rel = 1 / (v0 (k - 1)); then it slips with w = -(v0 - v0/k)(1 - cos(omega s)),
    omega = sqrt(k), s = t - t_rel: once a period it returns to belt speed tangentially with
    the holding force exactly at the limit, so the orbit grazes w = 0 without crossing it
    (sticking and slipping on give the same motion)."""

    params = dict(xi1=1.0, xi2=1.0, alpha0=0.0, alpha1=0.0, alpha2=0.0, beta=50.0, beta1=1.0, beta2=0.0, gamma=0.0,
                  v0=0.5)
    x0 = (0.0, 0.5, 0.0, 0.5)
    k, v0 = 2.0, 0.5

    def __init__(self, periods=5, extra=0.7):
        k, v0 = self.k, self.v0
        self.omega = math.sqrt(k)
        self.t_rel = 1.0 / (v0 * (k - 1.0))
        self.T = self.t_rel + periods * 2.0 * math.pi / self.omega + extra
        s = self.T - self.t_rel
        self.y1 = 1.0 / k + v0 / k * self.T + (v0 - v0 / k) / self.omega * math.sin(self.omega * s)
        self.v1 = v0 / k + (v0 - v0 / k) * math.cos(self.omega * s)


def test_grazing_orbit_touches_belt_speed_without_crossing_it():
    """Closed form: the exact model to 1e-6; no upward crossing of y1dot = v0 on any path. The
    smoothed law passes through the 1/eps layer around w = 0 five times tangentially: bounded
    steps at every eps, and its state at T converges to the closed form (>= 2.5x per decade;
    measured 4.1x-4.5x, 6e-4 at eps = 1e6). DP5 at eps = 1e3 agrees with STIFF to 1e-6."""
    g = Grazing()
    s = _settings(STIFF, g.T, section="y1dot=0.5:+", max_steps=100_000)
    ex = _exact(g.params, g.x0, s)
    assert abs(ex.x_final[0] - g.y1) < 1e-6 and abs(ex.x_final[1] - g.v1) < 1e-6
    assert ex.n_crossings == 0 and ex.stick_fraction[1] == 1.0
    errs = []
    runs = {}
    for eps in (1e3, 1e4, 1e5, 1e6):
        runs[eps] = r = _smooth(g.params, eps, g.x0, s)
        assert r.n_crossings == 0 and r.n_steps < 2000, (eps, r.n_crossings, r.n_steps)
        errs.append(max(abs(r.x_final[0] - g.y1), abs(r.x_final[1] - g.v1)))
    assert _shrinks(errs, 2.5) and errs[-1] < 2e-3, errs
    d = _smooth(g.params, 1e3, g.x0, replace(s, method="dp5", max_steps=1_000_000))
    assert d.n_crossings == 0 and np.max(np.abs(d.x_final - runs[1e3].x_final)) < 1e-6


# ------------------------------------------------------------------------- a long stick

def test_a_stick_of_100_time_units_costs_few_steps_and_ends_at_the_static_limit():
    """Fig. 3's parameters with v0 = 0.02, both masses started on the belt in the springs'
    equilibrium: they stick together, y1 = y2 = v0 t, until the holding force
    -0.1 y - 0.1 y^3 reaches -1 at y = 2, i.e. for exactly 100 time units. The exact model
    holds them bit for bit and releases at t = 100 (1e-9). The smoothed law creeps at
    |w| ~ 1/eps, comparable with v0 = 0.02 at eps = 1e3 (the release comes 1.6 later there):
    the first section crossing after the release converges to the exact one (each decade
    closer, 10x over three; eps^(-1/2) predicts 32x, measured 22x). STIFF crosses the stick in
    about T / h_max steps at every eps; DP5 (eps = 1e3) needs 100x more and agrees to 1e-5."""
    params = dict(FIG3, v0=0.02)
    x0 = (0.0, 0.02, 0.0, 0.02)
    held = _exact(params, x0, _settings("exact", 99.9))
    assert held.x_final[1] == 0.02 and held.x_final[3] == 0.02
    assert abs(held.x_final[0] - 0.02 * 99.9) < 1e-12 and held.x_final[0] == held.x_final[2]
    assert np.all(held.stick_fraction == 1.0) and held.n_steps < 200
    rel = _exact(params, x0, _settings("exact", 100.05))
    np.testing.assert_allclose(rel.stick_fraction * 100.05, 100.0, rtol=0, atol=1e-9)
    s = _settings(STIFF, 105.0, max_steps=50_000)
    ex = _exact(params, x0, s)
    t_ex = ex.poincare[0, 0]
    assert 100.0 < t_ex < 101.0
    gaps, runs = [], {}
    for eps in (1e3, 1e4, 1e5, 1e6):
        runs[eps] = r = _smooth(params, eps, x0, s)
        assert r.n_steps < 3000 and r.n_crossings >= 1, (eps, r.n_steps)
        gaps.append(abs(r.poincare[0, 0] - t_ex))
    assert _shrinks(gaps, 1.5) and gaps[0] / gaps[-1] > 10 and gaps[-1] < 0.15, gaps
    d = _smooth(params, 1e3, x0, replace(s, method="dp5", max_steps=1_000_000))
    assert abs(d.poincare[0, 0] - runs[1e3].poincare[0, 0]) < 1e-5
    assert d.n_steps > 50 * runs[1e3].n_steps


# ------------------------------------------------------------------------- both masses stuck

def test_both_masses_stuck_at_once_collapse_two_directions_and_the_smoothed_ones_scale_with_eps():
    """Fig. 7 from its caption's start, 30 time units: both masses stick at once. Exact model:
    lambda3 = lambda4 = -inf (the tangent map loses rank 2), divergence -inf, valid JSON.
    Smoothed law: the mean divergence (= lambda1 + ... + lambda4) grows in proportion to eps
    (the stuck velocities contract at ~ (2/pi) eps cos^2(pi F / 2) / xi), so the lower
    exponents have no limit, while finite-time lambda1 and lambda2 converge to the exact ones
    (within 0.01 and 2e-3 at eps = 1e6: measured 6e-3 and 5e-4). At eps = 1e2 DP5 and STIFF
    give the same four exponents (1e-6 relative), which sum to the divergence."""
    s = _settings(STIFF, 30.0, m=2, max_steps=200_000)
    ex = _exact(FIG7, FIG7_X0, replace(s, exponents=4))
    assert np.all(np.isfinite(ex.exponents[:2])) and np.all(ex.exponents[2:] == -np.inf)
    assert ex.divergence_mean == -np.inf
    assert json.loads(ex.to_json())["exponents"][2:] == ["-inf", "-inf"]
    div = {}
    runs = {}
    for eps in (1e2, 1e3, 1e4, 1e5, 1e6):
        runs[eps] = r = _smooth(FIG7, eps, FIG7_X0, s)
        div[eps] = r.divergence_mean
        assert r.n_steps < 20_000
    ratios = [div[10 * e] / div[e] for e in (1e2, 1e3, 1e4, 1e5)]
    assert all(8.0 < q < 12.0 for q in ratios), ratios
    for k, tol in ((0, 0.01), (1, 2e-3)):
        gaps = [abs(runs[e].exponents[k] - ex.exponents[k]) for e in (1e5, 1e6)]
        assert gaps[1] < tol and gaps[1] < gaps[0], (k, gaps)
    full = {m: _smooth(FIG7, 1e2, FIG7_X0, replace(s, method=m, exponents=4, max_steps=1_000_000))
            for m in ("dp5", STIFF)}
    np.testing.assert_allclose(full["dp5"].exponents, full[STIFF].exponents, rtol=1e-6, atol=1e-6)
    for r in full.values():
        assert r.exponents[3] < r.exponents[2] < -100.0
        assert abs(r.exponents.sum() - r.divergence_mean) < 1e-5 * abs(r.divergence_mean)


# ------------------------------------------------------------------------- period doubling

PD_SCAN = (1.07, 1.074, 1.078, 1.082, 1.09)     # xi2 of the Fig. 12 family, across the doubling


def _pd_point(xi2, system="stickslip_exact", eps=None, method="exact", rtol=1e-9, transient=3000.0):
    s = _settings(method, 1000.0, m=2, rtol=rtol, transient=transient, n_history=20, n_batches=10,
                  max_steps=20_000_000)
    params = dict(F12, xi2=xi2)
    if eps is not None:
        params["eps"] = eps
    r = compute_point(system, params, X12, s)
    assert r.status == "ok", r.message
    return r


def _lambda1_is_zero(r):
    return abs(r.exponents[0]) <= max(4 * r.exponents_stderr[0], 5e-3)


def test_period_doubling_in_the_fig12_family_has_a_vanishing_exponent():
    """A 1-D scan of xi2 over the Fig. 12 family (exact model, 3000 time units of transient,
    rtol 1e-9) across a period doubling: period-6 cycles at xi2 >= 1.078, period-12 cycles at
    xi2 <= 1.074 (the doubling lies in between; closer to it the cycles attract too slowly to
    be classified after 3000 time units). On a cycle of a flow lambda1 = 0 (the flow
    direction). At the doubling a Floquet multiplier passes through -1, so the leading
    transversal exponent lambda2 -> 0 from both sides: next to it |lambda2| is below a third of
    its value at the ends of the scan (measured 0.002-0.004 against 0.038)."""
    res = {x: _pd_point(x) for x in PD_SCAN}
    periods = [res[x].period for x in PD_SCAN]
    assert periods == [12, 12, 6, 6, 6], periods
    assert all(res[x].regime == "periodic" and _lambda1_is_zero(res[x]) for x in PD_SCAN), \
        [(x, res[x].exponents, res[x].exponents_stderr) for x in PD_SCAN]
    lam2 = {x: res[x].exponents[1] for x in PD_SCAN}
    far = min(abs(lam2[PD_SCAN[0]]), abs(lam2[PD_SCAN[-1]]))
    assert far > 0.02 and all(v < 0 for v in lam2.values()), lam2
    assert abs(lam2[1.074]) < far / 3 and abs(lam2[1.078]) < far / 3, lam2
    # |lambda2| falls towards the doubling from either side
    assert abs(lam2[1.09]) > abs(lam2[1.082]) > abs(lam2[1.078]), lam2


@pytest.mark.extensive
def test_period_doubling_of_the_smoothed_law_moves_towards_the_exact_one():
    """The same doubling in the smoothed law (STIFF, rtol 1e-9): at eps = 1e6 period 12 at
    xi2 = 1.065 and period 6 at 1.077, with |lambda2| below a third of its value at the ends of
    the scan next to it (measured 4e-4 at 1.07, against 0.078 at 1.05 and 0.082 at 1.09),
    lambda1 = 0 throughout; at eps = 1e5 xi2 = 1.07 is still period 6. So the doubling lies
    below 1.07 at eps = 1e5, in (1.065, 1.077) at 1e6 and in (1.074, 1.078) in the exact model:
    it moves up towards the exact one as eps grows, like the other model errors."""
    res = {x: _pd_point(x, "stickslip", 1e6, STIFF) for x in (1.05, 1.065, 1.07, 1.077, 1.09)}
    assert [res[x].period for x in (1.05, 1.065)] == [12, 12]
    assert [res[x].period for x in (1.077, 1.09)] == [6, 6]
    assert all(_lambda1_is_zero(r) for r in res.values()), [r.exponents for r in res.values()]
    far = min(abs(res[1.05].exponents[1]), abs(res[1.09].exponents[1]))
    assert far > 0.02 and abs(res[1.07].exponents[1]) < far / 3, [r.exponents for r in res.values()]
    r5 = _pd_point(1.07, "stickslip", 1e5, STIFF)
    assert r5.period == 6 and _lambda1_is_zero(r5)
    assert _pd_point(1.074).period == 12                 # the exact model's, as in the fast test


# ------------------------------------------------------------------------- a long transient

def _transient_rate(r, period):
    """Rate of |x_{j+p} - x_j| along the section points (the distance to the cycle decays
    like exp(lambda2 t)), fitted on the decades between 1e-2 and 1e-7 of the span."""
    pts = r.poincare
    d = np.max(np.abs(pts[period:, 1:] - pts[:-period, 1:]), axis=1)
    t = pts[:-period, 0]
    span = float(np.max(np.ptp(pts[:, 1:], axis=0)))
    sel = (d < 1e-2 * span) & (d > 1e-7 * span)
    assert sel.sum() > 20
    return float(np.polyfit(t[sel], np.log(d[sel]), 1)[0])


def test_a_slow_transient_near_the_doubling_is_classified_only_after_it_decays():
    """Next to the doubling (xi2 = 1.078, exact model) the cycle attracts at lambda2 ~ -0.004:
    the distance of the section points to the cycle decays like exp(lambda2 t) over thousands
    of time units. After 200 time units of transient the points do not yet repeat within the
    period tolerance (the exponents alone, lambda2 = -0.005 +- 0.003, cannot tell it from a
    torus), but Newton on the return map (with the saltation matrices) converges from the last
    return to a stable period-6 cycle that the orbit approaches: periodic, period 6, and the
    same cycle after 6000 time units of transient. The decay rate fitted to the section points
    equals lambda2 = log|mu_1| / T of the cycle's Floquet multiplier within 30%."""
    short = _pd_point(1.078, transient=200.0)
    assert short.regime == "periodic" and short.period == 6 and "Newton" in short.message, short.message
    long = _pd_point(1.078, transient=6000.0)
    assert long.regime == "periodic" and long.period == 6 and _lambda1_is_zero(long)
    assert abs(long.cycle.time - short.cycle.time) < 1e-6 * short.cycle.time
    s = _settings("exact", 6000.0, m=2, rtol=1e-10, max_steps=20_000_000, n_history=20, n_batches=10)
    full = _exact(dict(F12, xi2=1.078), X12, s)
    rate = _transient_rate(full, 6)
    lam2 = long.exponents[1]
    assert lam2 < -1e-3 and abs(rate / lam2 - 1.0) < 0.3, (rate, lam2)


@pytest.mark.extensive
def test_the_slow_transient_of_the_smoothed_law_decays_at_its_own_lambda2():
    """The smoothed law at eps = 1e6 next to its doubling (xi2 = 1.077, period 6, lambda2 ~
    -0.012): the section points approach the cycle at the rate lambda2 of the same orbit
    (within 30%), over thousands of time units, with no stall (STIFF, rtol 1e-9)."""
    long = _pd_point(1.077, "stickslip", 1e6, STIFF)
    assert long.period == 6
    s = _settings(STIFF, 3000.0, m=2, rtol=1e-9, max_steps=20_000_000, n_history=20, n_batches=10)
    full = _smooth(dict(F12, xi2=1.077), 1e6, X12, s)
    rate = _transient_rate(full, 6)
    lam2 = long.exponents[1]
    assert lam2 < -1e-3 and abs(rate / lam2 - 1.0) < 0.3, (rate, lam2)


# ------------------------------------------------------------------------- extreme masses

@pytest.mark.parametrize("xi,T,tol", [(1e-3, 20.0, 0.15), (1e2, 400.0, 0.03)], ids=["xi=1e-3", "xi=1e2"])
def test_very_light_and_very_heavy_masses_run_without_stalling(xi, T, tol):
    """Fig. 11 with xi1 = xi2 = 1e-3 (slip frequency ~33, smoothed contraction rate up to
    6e11 at eps = 1e6) and 1e2 (period ~60). Every path finishes with status ok well inside its
    step cap; the section points of the smoothed law converge to the exact ones (>= 2.5x per
    decade from eps = 1e4 to 1e6; at 1e6 within 0.15 for the light masses, whose velocities
    change at a rate ~sqrt(k / xi) = 33 and so turn a time shift into a 30x larger state gap
    (measured 0.077), and within 0.03 for the heavy ones (measured 0.016)); DP5 (eps = 1e2,
    where it is affordable for the light masses: 2.3e5 steps) agrees with STIFF to 1e-5. The
    stick fractions lie in [0, 1] and, measured with |w| < eps^-1/2 (``stick_threshold`` =
    sqrt(eps)), agree with the exact model's within 0.02 at eps = 1e6 (measured 1e-4 and 0.011).
    The default |w| < 10/eps would not: it leaves out the part of each stick where the holding
    force exceeds (2/pi) arctan(10) = 0.94 of its limit, an eps-independent bias (0.07-0.08 for
    the light masses; docs/eps.md)."""
    params = dict(FIG11, xi1=xi, xi2=xi)
    s = _settings(STIFF, T, m=2, max_steps=200_000)
    ex = _exact(params, FIG11_X0, s)
    k = ex.n_crossings
    assert k >= 2 and ex.n_steps < 100_000
    assert np.all((0 <= ex.stick_fraction) & (ex.stick_fraction <= 1))
    gaps, runs = [], {}
    for eps in (1e2, 1e4, 1e5, 1e6):
        runs[eps] = r = _smooth(params, eps, FIG11_X0, s)
        assert r.n_steps < 100_000 and np.all((0 <= r.stick_fraction) & (r.stick_fraction <= 1))
        if eps >= 1e4:
            gaps.append(_section_gap(r, ex, k))
    assert _shrinks(gaps, 2.5) and gaps[-1] < tol, gaps
    sq = _smooth(params, 1e6, FIG11_X0, replace(s, exponents=0, stick_threshold=math.sqrt(1e6)))
    np.testing.assert_allclose(sq.stick_fraction, ex.stick_fraction, atol=0.02)
    d = _smooth(params, 1e2, FIG11_X0, replace(s, method="dp5", max_steps=2_000_000))
    assert _section_gap(d, runs[1e2], len(runs[1e2].poincare)) < 1e-5


# ------------------------------------------------------------------------- the invariant subspace

def test_symmetric_start_is_a_saddle_cycle_and_a_nudge_leaves_it():
    """Fig. 10 (xi1 = xi2, alpha1 = alpha2, beta = 1) started at rest on y1 = y2 stays on the
    invariant subspace: every path finds a period-1 cycle with lambda1 > 0, reported as
    periodic and transversally unstable, not chaotic. lambda1: STIFF and DP5 at eps = 1e3 agree
    within 1e-4 (one trajectory, integration error); the smoothed law at eps = 1e5 and the
    exact model within 3 standard errors plus 0.01 (~3 eps^-1/2, the model error; measured
    0.0897 against 0.0886). A 1e-8 nudge off the subspace lands on another attractor, off the
    subspace, with lambda1 = 0, the same for the exact model and the smoothed law at eps = 1e5."""
    s = _settings(STIFF, 300.0, m=2, transient=100.0, n_history=20, n_batches=10, max_steps=500_000)
    ex = _exact(FIG10, FIG10_X0, s)
    s3 = _smooth(FIG10, 1e3, FIG10_X0, s)
    d3 = _smooth(FIG10, 1e3, FIG10_X0, replace(s, method="dp5", max_steps=2_000_000))
    s5 = _smooth(FIG10, 1e5, FIG10_X0, s)
    for r in (ex, s3, d3, s5):
        assert r.regime == "periodic" and r.period == 1 and r.transversally_unstable, (r.regime, r.message)
        assert np.array_equal(r.poincare[:, 1], r.poincare[:, 3]) and np.array_equal(r.poincare[:, 2],
                                                                                      r.poincare[:, 4])
        assert r.exponents[0] > 0.05
    assert abs(s3.exponents[0] - d3.exponents[0]) < 1e-4
    se = math.hypot(ex.exponents_stderr[0], s5.exponents_stderr[0])
    assert abs(ex.exponents[0] - s5.exponents[0]) < 3 * se + 0.01
    nudged = (0.0, 0.0, 1e-8, 0.0)
    sn = replace(s, transient=300.0)
    a = _exact(FIG10, nudged, sn)
    b = _smooth(FIG10, 1e5, nudged, sn)
    for r in (a, b):
        assert np.min(np.abs(r.poincare[:, 1] - r.poincare[:, 3])) > 0.1      # off the subspace
        assert _lambda1_is_zero(r) and not r.transversally_unstable and r.regime != "chaotic"
    tail = 10
    from scipy.spatial import cKDTree
    dist = cKDTree(a.poincare[-tail:, 1:]).query(b.poincare[-tail:, 1:])[0]
    assert np.max(dist) < 0.02, dist
