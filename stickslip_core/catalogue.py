"""The variables an atlas stores for a scene: names, dtypes, extra dimensions, units, long
names, fill values and CF flags, and how a point's result becomes a record of them.

``Catalogue(scene)`` lists them (``variables``, the names that rendering and the workflow rely
on) with the sizes of their extra dimensions (``exponent``, ``mass``, ``crossing``, ``state``,
``multiplier``); ``record`` turns a ``point.PointResult`` into a record. The status codes and
names are ``integrators.layout``'s table; ``regime`` and ``status`` are stored as int8 flags
(CF ``flag_values``/``flag_meanings``).
"""
from dataclasses import dataclass, field

import numpy as np

from .integrators import layout as L
from .regimes import CODE as REGIME_CODE, REGIMES

STATUS = L.STATUS_NAMES         # a point's status, stored as its index (integrators.layout)
STATUS_CODE = {s: i for i, s in enumerate(STATUS)}
TIMING_VARIABLES = ("wall_s",)


@dataclass(frozen=True)
class Var:
    name: str
    dtype: str                  # numpy dtype, or "str" for a variable-length string
    extra: tuple                # extra dimensions after the grid (or point) dimensions
    units: str                  # CF: "1" for a dimensionless number; "" (none) for strings and flags
    long_name: str
    fill: object                # value of a point that failed before producing it
    attrs: dict = field(default_factory=dict)


def _flags(names):
    return {"flag_values": np.arange(len(names), dtype=np.int8), "flag_meanings": " ".join(names)}


def _variables(m, M, n_mass, n_cross):
    """The stored variables: always the first block, the rest as needs ask."""
    v = [
        Var("regime", "i1", (), "", "dynamical regime", REGIME_CODE["failed"], _flags(REGIMES)),
        Var("period", "i4", (), "1", "period in section crossings (0: not periodic)", 0),
        Var("transversally_unstable", "i1", (), "",
            "periodic in the section but lambda_max > 0 (saddle cycle)", 0, {"dtype": "bool", **_flags(("no", "yes"))}),
        Var("n_crossings", "i8", (), "1", "section crossings after the transient (all counted)", 0),
        Var("cycle_time", "f8", (), "1", "period in time of the Newton-confirmed cycle (nan: no cycle)", np.nan),
        Var("cycle_point", "f8", ("state",), "1", "section point of the Newton-confirmed cycle", np.nan),
        Var("floquet", "f8", ("multiplier",), "1",
            "moduli of the cycle's nontrivial Floquet multipliers, descending (nan: no cycle)", np.nan),
        Var("floquet_argument", "f8", ("multiplier",), "rad",
            "arguments of the cycle's nontrivial Floquet multipliers, in the order of floquet", np.nan),
        Var("x_start", "f8", ("state",), "1", "state the point started from", np.nan),
        Var("x_final", "f8", ("state",), "1", "state at the end of the integration", np.nan),
        Var("averaged_time", "f8", (), "1", "averaging time actually integrated after the transient", np.nan),
        Var("n_steps", "i8", (), "1", "accepted integration steps", 0),
        Var("wall_s", "f8", (), "s", "wall-clock time of the point", np.nan),
        Var("status", "i1", (), "", "status of the point's computation", STATUS_CODE["error"], _flags(STATUS)),
        Var("message", "str", (), "", "reason of a non-ok status, or the classifier's note", ""),
    ]
    if m >= 1:
        v += [
            Var("lambda_max", "f8", (), "1", "largest Lyapunov exponent (per unit of dimensionless time)", np.nan),
            Var("lambda_max_stderr", "f8", (), "1", "standard error of lambda_max (batch means)", np.nan),
            Var("kaplan_yorke", "f8", (), "1",
                "Kaplan-Yorke dimension (nan when not determined by the exponents computed)", np.nan),
            Var("divergence_mean", "f8", (), "1", "time average of the Jacobian's trace (sum of all exponents)",
                np.nan),
        ]
    if M:
        v += [Var("spectrum", "f8", ("exponent",), "1", "Lyapunov exponents, descending", np.nan),
              Var("spectrum_stderr", "f8", ("exponent",), "1", "standard errors of the exponents", np.nan)]
    if n_mass:
        v.append(Var("stick_fraction", "f8", ("mass",), "1", "fraction of the averaging time each mass sticks",
                     np.nan))
    if n_cross:
        v += [Var("poincare", "f8", ("crossing", "state"), "1",
                  "Poincare section points (state at each crossing; NaN-padded beyond n_crossings)", np.nan),
              Var("poincare_t", "f8", ("crossing",), "1", "time of each section crossing (NaN-padded)", np.nan)]
    return tuple(v)


class Catalogue:
    """What a scene stores, and how a point's result becomes a record of it."""

    def __init__(self, scene):
        self.scene = scene
        sysm = scene.system
        self.state_names = tuple(sysm.state_names)
        self.n = sysm.dim
        self.m = scene.settings.exponents
        self.M = scene.needs.spectrum
        self.n_mass = sysm.n_contacts if scene.needs.stick_fraction else 0
        self.n_cross = scene.settings.max_poincare if scene.needs.poincare else 0
        self.variables = _variables(self.m, self.M, self.n_mass, self.n_cross)
        self.extra_sizes = {"state": self.n, "multiplier": self.n - 1, "exponent": self.M, "mass": self.n_mass,
                            "crossing": self.n_cross}

    def shape_of(self, var):
        return tuple(self.extra_sizes[d] for d in var.extra)

    def record(self, result, x_start, wall_s):
        """A record (dict name -> value) of a ``PointResult``; Poincare rows are not padded."""
        r = {
            "regime": result.regime_code, "period": result.period,
            "transversally_unstable": int(bool(result.transversally_unstable)),
            "n_crossings": result.n_crossings, "x_start": np.asarray(x_start, float),
            **_cycle_record(result.cycle, self.n),
            "x_final": np.asarray(result.x_final, float), "averaged_time": result.averaged_time,
            "n_steps": result.n_steps, "wall_s": wall_s,
            "status": STATUS_CODE.get(result.status, STATUS_CODE["error"]),
            "message": result.message if result.status in STATUS_CODE else
            f"unknown status {result.status!r}: {result.message}",
        }
        ex, se = np.asarray(result.exponents, float), np.asarray(result.exponents_stderr, float)
        if self.m >= 1:
            r["lambda_max"] = float(ex[0]) if ex.size else np.nan
            r["lambda_max_stderr"] = float(se[0]) if se.size else np.nan
            r["kaplan_yorke"] = result.kaplan_yorke
            r["divergence_mean"] = result.divergence_mean
        if self.M:
            r["spectrum"] = _pad(ex[:self.M], self.M)
            r["spectrum_stderr"] = _pad(se[:self.M], self.M)
        if self.n_mass:
            r["stick_fraction"] = np.asarray(result.stick_fraction, float)
        if self.n_cross:
            r["poincare"] = np.asarray(result.poincare[:self.n_cross, 1:], float)
            r["poincare_t"] = np.asarray(result.poincare[:self.n_cross, 0], float)
        return r

    def error_record(self, x_start, wall_s, message, status="error"):
        """The record of a point whose computation raised: fill values, the status and the reason."""
        r = {v.name: (np.full(self.shape_of(v), v.fill) if v.extra else v.fill) for v in self.variables}
        r.update(x_start=np.asarray(x_start, float), wall_s=wall_s, status=STATUS_CODE[status], message=message)
        if self.n_cross:
            r["poincare"] = np.zeros((0, self.n))
            r["poincare_t"] = np.zeros(0)
        return r


def _cycle_record(cycle, n):
    """The confirmed cycle's variables (fill values when there is none)."""
    if cycle is None:
        return {"cycle_time": np.nan, "cycle_point": np.full(n, np.nan), "floquet": np.full(n - 1, np.nan),
                "floquet_argument": np.full(n - 1, np.nan)}
    mu = np.asarray(cycle.multipliers)
    return {"cycle_time": float(cycle.time), "cycle_point": np.asarray(cycle.point, float),
            "floquet": _pad(np.abs(mu), n - 1), "floquet_argument": _pad(np.angle(mu), n - 1)}


def _pad(a, k):
    out = np.full(k, np.nan)
    out[:a.size] = a
    return out

