"""Regimes from exponents and section points, on stick-slip cases of known kind."""
import json

import numpy as np
import pytest

from stickslip_core.point import compute_point
from stickslip_core.regimes import converging_period, find_period
from stickslip_core.settings import Settings

FIG12 = dict(gamma=2.03, beta=21, v0=0.2, alpha0=0.0045, alpha1=0.01, alpha2=0.19, beta1=0.12, beta2=0.2, xi1=0.1)
FIG24 = dict(gamma=0.03, beta=0.77, v0=0.2, alpha0=0.0, alpha1=0.01, alpha2=0.0, beta1=0.12, beta2=0.2, xi1=0.1,
             xi2=0.7)


def test_find_period_on_synthetic_sections():
    s = Settings()
    cycle = np.array([[0.0, 1.0], [0.5, -1.0], [0.2, 0.3]])
    pts = np.tile(cycle, (6, 1)) + 1e-9
    assert find_period(pts, s) == 3
    theta = 2 * np.pi * 0.5 * (np.sqrt(5) - 1) * np.arange(200)   # irrational rotation: a torus
    assert find_period(np.c_[np.cos(theta), np.sin(theta)], s) == 0


def test_periodic_sticking_cycle_has_one_zero_exponent_and_a_stable_period():
    """Fig. 12 family at xi2 = 1.2: a period-6 stick-slip cycle (the paper's window)."""
    r = compute_point("stickslip", dict(FIG12, xi2=1.2), (-0.1, 0, 0.2, 0),
                      Settings(transient=500, time=4000, exponents=2, rtol=1e-6, atol=1e-8))
    assert r.status == "ok" and r.regime == "periodic" and r.period == 6
    assert abs(r.exponents[0]) < 2e-3
    assert r.exponents[1] < -4 * r.exponents_stderr[1]
    assert min(r.stick_fraction) > 0.1


def test_quasi_periodic_point_has_two_zero_exponents():
    """Fig. 24: the paper's quasi-periodic orbit (the torus survives in our model)."""
    r = compute_point("stickslip", FIG24, (0, 0, 0.2, 0), Settings(transient=500, time=2000, exponents=2))
    assert r.regime == "quasi_periodic" and r.period == 0
    assert np.all(np.abs(r.exponents) < 2e-3)


def test_equilibrium_has_all_exponents_negative():
    """The Fig. 9 set with enough damping (alpha1 = alpha2 = 0.1 > the friction's negative slope):
    steady sliding is stable."""
    r = compute_point("stickslip", dict(alpha1=0.1, alpha2=0.1), None, Settings(transient=100, time=400,
                                                                                 exponents=4))
    assert r.regime == "equilibrium" and r.period == 0
    assert np.all(r.exponents < -0.01)
    assert json.loads(r.to_json())["regime"] == "equilibrium"


def test_converging_period_finds_a_cycle_approached_geometrically_and_nothing_else():
    """Section points x_k = c_{k mod 3} + 0.8^(k/3) u_k (a period-3 cycle approached at a
    contraction 0.8 per period): period 3, factor 0.8; the same with the offsets frozen (a
    cycle not yet reached, no decay), an irrational rotation on a circle (a torus) and a
    chaotic map (Henon) give none."""
    s = Settings()
    rng = np.random.default_rng(3)
    cycle = rng.standard_normal((3, 4))
    k = np.arange(120)
    u = rng.standard_normal((120, 4)) * 0.1
    pts = cycle[k % 3] + (0.8 ** (k // 3))[:, None] * u[k % 3]
    p, factor, _ = converging_period(pts, s)
    assert p == 3 and abs(factor - 0.8) < 1e-9
    frozen = cycle[k % 3] + 1e-3 * u[k % 3] * (1 + 0.01 * np.sin(k))[:, None]
    assert converging_period(frozen, s)[0] == 0
    theta = 2 * np.pi * (np.sqrt(5) - 1) / 2 * k
    assert converging_period(np.c_[np.cos(theta), np.sin(theta)], s)[0] == 0
    x, y, henon = 0.1, 0.1, []
    for _ in range(400):
        x, y = 1 - 1.4 * x * x + y, 0.3 * x
        henon.append((x, y))
    assert converging_period(np.array(henon[100:]), s)[0] == 0


def test_a_slowly_attracting_cycle_of_the_default_map_is_periodic_not_a_torus():
    """The default chaos map's point xi2 = 1.2, gamma = 2 (the Fig. 12(a) line, period 6 there)
    at the map's settings (transient 300, time 400, target_stderr 0.01): after the transient the
    section points are 1e-4 from the cycle (more than the period tolerance) and lambda2 =
    -0.012 +- 0.004 is within 4 standard errors of zero, so exponents and find_period alone
    called it a torus; the returns contract by 0.62 per period, and it is periodic, period 6.
    With a transient of 1000 the points repeat and find_period alone gives the same period."""
    params = dict(xi1=0.1, beta=21, v0=0.2, alpha0=0.0045, alpha1=0.01, alpha2=0.19, beta1=0.12, beta2=0.2,
                  eps=1e3, gamma=2.0, xi2=1.2)
    x0 = [-0.1, 0.0, 0.2, 0.0]
    r = compute_point("stickslip", params, x0, Settings(transient=300, time=400, exponents=2, target_stderr=0.01))
    assert r.regime == "periodic" and r.period == 6 and "converging" in r.message, r.message
    assert find_period(r.poincare[:, 1:], Settings()) == 0
    long = compute_point("stickslip", params, x0, Settings(transient=1000, time=400, exponents=2))
    assert long.regime == "periodic" and long.period == 6 and "converging" not in long.message
