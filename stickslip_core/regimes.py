"""Regime of a point from its exponents (with their errors) and its Poincare set.

The codes are the atlas's CF flag values. Periodicity is read off the section points (the
period is the number of distinct points, to a tolerance tied to the integrator's), and it
wins over the sign of lambda1: an orbit on the invariant subspace y1 = y2 of a symmetric
parameter set can be periodic in the section and transversally unstable (lambda1 > 0), a
saddle cycle rather than chaos (SPEC, numerical pitfalls); it is reported as periodic with
``transversally_unstable`` set.
"""
from dataclasses import dataclass

import numpy as np

REGIMES = ("failed", "escaped", "equilibrium", "periodic", "quasi_periodic", "chaotic", "hyperchaotic",
           "aperiodic")
CODE = {name: i for i, name in enumerate(REGIMES)}
ZERO_ABS = 5e-3     # |lambda| below this (or below 4 standard errors) counts as zero


@dataclass
class Regime:
    name: str
    period: int                 # section points per period (0: not periodic)
    transversally_unstable: bool
    note: str

    @property
    def code(self):
        return CODE[self.name]


def period_tolerance(points, settings):
    span = float(np.max(np.ptp(points, axis=0))) if len(points) else 0.0
    # Section points of a cycle repeat to about 100-1000 rtol (global error, located crossings);
    # capped at 1e-3 of the span so that a torus at loose rtol is not read as a long cycle
    # (at 1e-2 the Fig. 11 torus passed for period 46).
    return min(1e-3, max(1e-6, 1e3 * settings.rtol)) * max(1.0, span)


def find_period(points, settings, tol=None):
    """Smallest p <= max_period such that the last 3p section points repeat with period p
    (|x_i - x_{i+p}|_inf <= tol for the last 2p pairs); 0 if none. ``points``: (k, n)."""
    pts = np.asarray(points, float)
    k = len(pts)
    if tol is None:
        tol = period_tolerance(pts, settings)
    for p in range(1, settings.max_period + 1):
        if k < 3 * p:
            break
        a = pts[k - 3 * p:k - p]
        b = pts[k - 2 * p:k]
        if np.all(np.abs(a - b) <= tol):
            return p
    return 0


def converging_period(points, settings, contraction=0.9, near=1e-2):
    """(p, factor, distance) for the smallest p <= max_period such that the section points
    approach a period-p cycle geometrically: over the last three blocks of p returns, the
    largest distance |x_i - x_{i-p}|_inf of each block falls by at least ``contraction`` from
    block to block, and the last is below ``near`` of the set's span; (0, nan, nan) if none.

    A stable cycle whose Floquet multipliers are close to 1 (near a bifurcation, or slowly
    attracting while a mass sticks) is still approached, not reached, after the transient;
    ``find_period``'s tolerance then fails while its exponents cannot tell it from a torus
    (lambda2 ~ -1e-2 with standard errors of the same size). A torus or chaos gives no
    sustained geometric decay. ``factor`` is the contraction per p returns, ``distance`` the
    last block's largest distance."""
    pts = np.asarray(points, float)
    k = len(pts)
    if k < 2:
        return 0, float("nan"), float("nan")
    span = max(1.0, float(np.max(np.ptp(pts, axis=0))))
    for p in range(1, settings.max_period + 1):
        if k < 4 * p:
            break
        d = np.max(np.abs(pts[k - 3 * p:] - pts[k - 4 * p:k - p]), axis=1)   # the last 3p distances
        blocks = d.reshape(3, p).max(axis=1)
        if (blocks[2] < near * span and blocks[1] > 0 and blocks[1] <= contraction * blocks[0]
                and blocks[2] <= contraction * blocks[1]):
            return p, float(blocks[2] / blocks[1]), float(blocks[2])
    return 0, float("nan"), float("nan")


def zero_tolerance(se):
    """Half-width of the band around 0 within which an exponent with standard error se counts as
    zero: 4 standard errors, at least ZERO_ABS."""
    return max(4.0 * se, ZERO_ABS) if np.isfinite(se) else ZERO_ABS


def classify(run, exponents=None, at_rest=False):
    """Regime of an ``OrbitRun`` (and its ``lyapunov.Exponents`` when computed).

    at_rest: the vector field vanishes at the final state (an equilibrium was reached).
    """
    if run.status == "escaped":
        return Regime("escaped", 0, False, run.message)
    if run.status != "ok":
        return Regime("failed", 0, False, run.message)
    if at_rest:
        # Crossings may go on at round-off amplitude around a focus: the field decides.
        return Regime("equilibrium", 0, False, "the vector field vanishes at the final state")
    lam = exponents.values if exponents is not None else np.zeros(0)
    se = exponents.stderr if exponents is not None else np.zeros(0)
    m = lam.size
    if m and lam[0] < -zero_tolerance(se[0]):
        # An attractor of a flow other than a fixed point has a zero exponent; section points
        # converging along a spiral must not be read as a period-1 cycle.
        return Regime("equilibrium", 0, False, "all exponents negative: converging to a fixed point")
    period = find_period(run.poincare[:, 1:], run.settings)
    if period:
        unstable = bool(m and lam[0] > zero_tolerance(se[0]))
        note = (f"period-{period} cycle, transversally unstable (lambda1={lam[0]:.3g} > 0): a saddle cycle, "
                "e.g. on the invariant subspace y1 = y2; a small perturbation leaves it") if unstable else ""
        return Regime("periodic", period, unstable, note)
    t1 = zero_tolerance(se[0]) if m else 0.0
    if m == 0 or abs(lam[0]) <= t1:
        p, factor, dist = converging_period(run.poincare[:, 1:], run.settings)
        if p:
            return Regime("periodic", p, False, f"converging to a period-{p} cycle: the returns approach it by "
                                                f"a factor {factor:.2f} per period (last distance {dist:.1e})")
    if m == 0:
        return Regime("aperiodic", 0, False, "not periodic within max_period; no exponents computed")
    if lam[0] > t1:
        if m >= 2 and lam[1] > zero_tolerance(se[1]):
            return Regime("hyperchaotic", 0, False, "")
        note = "" if m >= 2 else "one exponent computed: hyperchaos not tested"
        return Regime("chaotic", 0, False, note)
    if abs(lam[0]) <= t1:
        if m >= 2 and abs(lam[1]) <= zero_tolerance(se[1]):
            return Regime("quasi_periodic", 0, False, "two zero exponents (torus)")
        if m == 1:
            return Regime("quasi_periodic", 0, False, "lambda1 = 0 and no period found: torus inferred")
        if run.n_crossings < 3:
            return Regime("periodic", 0, False, "lambda1 = 0, no section crossings: a cycle off the section")
        return Regime("periodic", 0, False,
                      f"lambda1 = 0 but section points not yet periodic within tolerance "
                      f"(slow convergence or period > {run.settings.max_period}); period unresolved")
    return Regime("failed", 0, False, f"exponents not finite: lambda1={lam[0]}")
