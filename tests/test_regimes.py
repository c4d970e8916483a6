"""Regimes from exponents and section points, on stick-slip cases of known kind."""
import json

import numpy as np
import pytest

from stickslip_core.point import compute_point
from stickslip_core.regimes import find_period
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
