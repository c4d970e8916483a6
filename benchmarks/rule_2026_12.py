"""The regime rule of 2026-12-18 (before the decision rule of ``stickslip_core.regimes``), kept
only so that ``benchmarks/regimes.py`` can measure it beside the new one on the same cells: a
fixed band of 4 standard errors (at least 5e-3) around zero, periods from repeating section
points, and "converging" cycles from three blocks of returns."""
import numpy as np

from stickslip_core.cycles import repeating_period

ZERO_ABS = 5e-3


def zero_tolerance(se):
    return max(4.0 * se, ZERO_ABS) if np.isfinite(se) else ZERO_ABS


def find_period(points, settings):
    """Periods from repeating section points: the same test as today's early stop."""
    return repeating_period(points, settings)


def converging_period(points, settings, contraction=0.9, near=1e-2):
    pts = np.asarray(points, float)
    k = len(pts)
    if k < 2:
        return 0
    span = max(1.0, float(np.max(np.ptp(pts, axis=0))))
    for p in range(1, settings.max_period + 1):
        if k < 4 * p:
            break
        d = np.max(np.abs(pts[k - 3 * p:] - pts[k - 4 * p:k - p]), axis=1)
        blocks = d.reshape(3, p).max(axis=1)
        if (blocks[2] < near * span and blocks[1] > 0 and blocks[1] <= contraction * blocks[0]
                and blocks[2] <= contraction * blocks[1]):
            return p
    return 0


def classify(run, lam, se):
    """(regime, period) of an ``OrbitRun`` by the old rule, exponents lam with errors se."""
    if run.status == "escaped":
        return "escaped", 0
    if run.status != "ok":
        return "failed", 0
    m = len(lam)
    if m and lam[0] < -zero_tolerance(se[0]):
        return "equilibrium", 0
    period = find_period(run.poincare[:, 1:], run.settings)
    if period:
        return "periodic", period
    t1 = zero_tolerance(se[0]) if m else 0.0
    if m == 0 or abs(lam[0]) <= t1:
        p = converging_period(run.poincare[:, 1:], run.settings)
        if p:
            return "periodic", p
    if m == 0:
        return "aperiodic", 0
    if lam[0] > t1:
        if m >= 2 and lam[1] > zero_tolerance(se[1]):
            return "hyperchaotic", 0
        return "chaotic", 0
    if m >= 2 and abs(lam[1]) <= zero_tolerance(se[1]):
        return "quasi_periodic", 0
    return "periodic", 0
