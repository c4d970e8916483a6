"""The records of a kernel call: what to integrate (``Problem``, with one ``Scheme`` per step
family it may use) and the arrays the call updates (``Track``).

Every method family (explicit Runge-Kutta, Rosenbrock, the per-step switch between them, the
event-driven exact model) runs through ``driver.advance(problem, track, t0, t1, accumulate)``
with these two records; numba passes named tuples of arrays as structs, so the kernels read
``scheme.A`` instead of twenty positional arrays. Python builds a Scheme and a Problem here only
(``scheme``, ``problem``, which check what they get), a Track with its constructor.
"""
from collections import namedtuple

import numpy as np

from ..errors import InputError
from ..systems import kernels
from . import layout as L
from .tableaus import RosenbrockTableau

Scheme = namedtuple("Scheme", "A b c e P q C H gamma exact_jacobian filtered increments")
Scheme.__doc__ = """One method's coefficients as the kernels read them.

A, b, c, e, P: Butcher matrix (explicit) or stage matrix a (Rosenbrock, transformed variables of
Hairer & Wanner 1996, IV.7, Eqs. 7.25-7.26), weights, nodes, error weights (size s + 1, or
2 (s + 1) with a second estimate), dense-output polynomials; q: the controller's exponent base
(error order + 1). Rosenbrock only (empty or zero otherwise): C the stage coupling c_ij, H the
rows of the continuous extension, gamma the diagonal, exact_jacobian (its order needs the exact
extended Jacobian), filtered (error estimate filtered, Shampine 1980), increments ((s + 1) flags,
``RosenbrockTableau.increments``)."""

Problem = namedtuple("Problem", "sid p cfg icfg explicit stiff")
Problem.__doc__ = """What one call integrates: system id (``systems.kernels``: a built-in system's
number, or a plugin's C kernel address, valid in this process only), parameter vector,
float and integer settings (``layout``), and the schemes of the two families a run may use
(the same scheme twice unless icfg[SWITCHING] is set; DP5 for the exact model)."""

Track = namedtuple("Track", "z acc poinc stats cstate")
Track.__doc__ = """The arrays a call updates in place: extended state z (x, m tangent vectors,
divergence integral), accumulators, Poincare buffer (rows t, x), counters, controller state
(positions in ``layout``)."""

_EMPTY1 = np.zeros(0)
_EMPTY2 = np.zeros((0, 0))


def scheme(t, q):
    """The ``Scheme`` of a tableau (``tableaus.Tableau`` or ``RosenbrockTableau``) with the
    controller's exponent base q (``integrators.Method.q``)."""
    P = np.ascontiguousarray(t.P, dtype=np.float64).reshape(t.P.shape)
    if isinstance(t, RosenbrockTableau):
        return Scheme(np.ascontiguousarray(t.A), np.ascontiguousarray(t.b), np.ascontiguousarray(t.c),
                      np.ascontiguousarray(t.e), P, float(q), np.ascontiguousarray(t.coupling),
                      np.ascontiguousarray(t.dense_rows), t.gamma, not t.w_method, t.filtered_error,
                      np.ascontiguousarray(t.increments))
    return Scheme(np.ascontiguousarray(t.A), np.ascontiguousarray(t.b), np.ascontiguousarray(t.c),
                  np.ascontiguousarray(t.e), P, float(q), _EMPTY2, _EMPTY2, 0.0, False, False, _EMPTY1)


def problem(sid, p, cfg, icfg, explicit, stiff=None):
    """The ``Problem`` record; ``stiff`` defaults to ``explicit`` (a run with one method). An
    unknown system id is an error here, before any kernel runs."""
    if int(sid) not in kernels.IDS and int(sid) not in kernels.PLUGIN_IDS:
        raise InputError("system", f"no system has id {sid}", ", ".join(str(i) for i in kernels.IDS)
                         + " or the id a plugin system was given in this process (systems.plugins)")
    if len(cfg) != L.N_CFG or len(icfg) != L.N_ICFG:
        raise ValueError(f"cfg and icfg must have {L.N_CFG} and {L.N_ICFG} slots (integrators.layout)")
    return Problem(int(sid), np.ascontiguousarray(p, dtype=np.float64), cfg, icfg, explicit,
                   explicit if stiff is None else stiff)
