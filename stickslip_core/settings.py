"""Numerical settings of one point: method, tolerances, times, exponents, section, limits.

One validated dataclass shared by the CLI, scenes and the sweep; every check names the field.
"""
import math
from dataclasses import dataclass, fields, replace

from .errors import InputError

METHOD_NAMES = ("auto", "dp5", "dop853", "rk4", "paper", "ros34pw2", "rodas5p", "switch", "exact")
# Upper limits of the integer settings: max_steps is an int64 in the kernels; max_poincare rows of
# (1 + n) float64 are allocated per point (1e8: 4 GB); each of n_history segments is a Python-level
# call; max_period bounds the period search.
INT_LIMITS = {"exponents": 64, "max_steps": 2 ** 63 - 1, "max_poincare": 10 ** 8, "n_history": 10 ** 6,
              "n_batches": 10 ** 6, "max_period": 10 ** 6}


@dataclass(frozen=True)
class Settings:
    method: str = "auto"          # auto: switch on the friction models, else dp5 (orbit.resolve_method);
    #                               switch: dp5 or rodas5p per step (driver._stiffness_switch)
    rtol: float = 1e-8
    atol: float = 1e-10
    h: float = 1e-4               # fixed step of rk4 (the adaptive methods choose their first step)
    h_max: float = 0.1            # largest step: keeps sections and stick times resolved
    transient: float = 500.0      # discarded first
    time: float = 2000.0          # averaging and recording time after the transient
    exponents: int = 0            # tangent vectors; 0 = state alone
    section: str = ""             # NAME=VALUE[:DIR]; empty: the system's default (stickslip: y1dot=0:-)
    tangent_in_error: bool = True
    tangent_tol_factor: float = 10.0  # the tangent vectors' rtol (and atol) = rtol x this (docs/defaults.md)
    escape_norm: float = 1e4      # max |x_i| beyond which the orbit has escaped
    max_steps: int = 500_000_000
    max_poincare: int = 4096      # stored section points (all are counted)
    stick_threshold: float = 10.0  # a mass sticks while |w| < stick_threshold / eps
    n_history: int = 100          # segments of the averaging time (history and batch means)
    n_batches: int = 10           # batches for the standard error (batch means)
    target_stderr: float = 0.0    # > 0: stop averaging once stderr(lambda1) reaches it
    max_time: float = 0.0         # > time: average on, doubling, up to this until the regime is decided
    confidence: float = 0.999     # of each regime decision (two-sided, on the exponents)
    lambda_floor: float = 1e-3    # chaos needs lambda1's lower confidence bound above this
    lambda_precision: float = 0.0  # > 0: a chaotic point averages on until lambda1's half-width <= this x lambda1
    stop_when_periodic: bool = False  # stop once the section points repeat (bifurcation diagrams)
    max_period: int = 64
    max_wall: float = 0.0         # > 0: per-point wall-clock limit in seconds

    def validated(self):
        if self.method not in METHOD_NAMES:
            raise InputError("settings.method", f"unknown method {self.method!r}", ", ".join(METHOD_NAMES))
        for name in ("rtol", "atol", "h", "h_max", "time", "escape_norm", "stick_threshold", "tangent_tol_factor"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InputError(f"settings.{name}", f"must be a finite number > 0, got {v!r}", "> 0")
        if not (isinstance(self.confidence, (int, float)) and 0.5 <= self.confidence < 1):
            raise InputError("settings.confidence", f"must be in [0.5, 1), got {self.confidence!r}",
                             "0.5 <= confidence < 1")
        if not (isinstance(self.lambda_precision, (int, float)) and 0 <= self.lambda_precision < 1):
            raise InputError("settings.lambda_precision", f"must be in [0, 1), got {self.lambda_precision!r}",
                             "0 (off) or a relative half-width 0 < lambda_precision < 1")
        if self.rtol >= 1:
            raise InputError("settings.rtol", f"must be < 1, got {self.rtol}", "0 < rtol < 1")
        for name in ("transient", "target_stderr", "max_wall", "max_time", "lambda_floor"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise InputError(f"settings.{name}", f"must be a finite number >= 0, got {v!r}", ">= 0")
        for name, lo in (("exponents", 0), ("max_steps", 1), ("max_poincare", 1), ("n_history", 1),
                         ("n_batches", 2), ("max_period", 1)):
            v = getattr(self, name)
            if not (isinstance(v, int) and not isinstance(v, bool) and v >= lo):
                raise InputError(f"settings.{name}", f"must be an integer >= {lo}, got {v!r}", f"integer >= {lo}")
            if v > INT_LIMITS[name]:        # beyond: int64 overflow in the kernels, or memory/loops no run finishes
                raise InputError(f"settings.{name}", f"must be <= {INT_LIMITS[name]}, got {v!r}",
                                 f"integer {lo}..{INT_LIMITS[name]}")
        if self.n_history % self.n_batches:
            raise InputError("settings.n_history", f"{self.n_history} is not a multiple of n_batches={self.n_batches}",
                             "a multiple of n_batches")
        return self

    def to_dict(self):
        # every field is a scalar or a string: a shallow dict is what asdict gives, without its
        # field-by-field deep copy (this is on every point's fixed cost)
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_dict(cls, d, field_prefix="settings"):
        known = {f.name: f for f in fields(cls)}
        kw = {}
        for k, v in (d or {}).items():
            if k not in known:
                raise InputError(f"{field_prefix}.{k}", "unknown setting", ", ".join(known))
            kw[k] = _coerce(known[k].type, v, f"{field_prefix}.{k}")
        return replace(cls(), **kw).validated()


def _coerce(typ, v, name):
    t = {"str": str, "float": float, "int": int, "bool": bool}[typ if isinstance(typ, str) else typ.__name__]
    if t is bool:
        if isinstance(v, bool):
            return v
        if isinstance(v, str) and v.lower() in ("true", "false", "1", "0", "yes", "no"):
            return v.lower() in ("true", "1", "yes")
        raise InputError(name, f"not a boolean: {v!r}", "true, false")
    if t is int:
        try:
            f = float(v)
        except (TypeError, ValueError):
            raise InputError(name, f"not an integer: {v!r}", "an integer") from None
        if not (math.isfinite(f) and f == int(f)):
            raise InputError(name, f"not an integer: {v!r}", "an integer")
        return int(f)
    if t is float:
        try:
            return float(v)
        except (TypeError, ValueError):
            raise InputError(name, f"not a number: {v!r}", "a number") from None
    return str(v)
