"""The description of a system (``System``): names, defaults, ranges, section and kernel id.

Every system, built-in or added from outside the package (``systems.plugins``), is one of these;
the analyses read a system only through it, and the integrators only through its ``sid``.
"""
import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError


@dataclass(frozen=True)
class System:
    """One system as the registry describes it.

    ``sid`` is what the kernels dispatch on (``systems.kernels``): a built-in system's number, or
    for a plugin the address of its compiled C kernel, obtained in each process when first asked
    for (the compilation is then read from the on-disk cache). ``equations`` is the text that
    states the model and ``reference`` where it comes from; ``fingerprint`` identifies a plugin's
    equations (a hash of them or of its source), so that a changed model changes the chunks'
    content keys (built-in systems have none: their keys are the package version's).
    """
    name: str
    summary: str
    state_names: tuple
    param_names: tuple
    default_params: tuple               # ((name, value), ...)
    default_x0: tuple
    default_section: str
    n_contacts: int = 0
    positive: tuple = ()                # parameters that must be > 0
    nonnegative: tuple = ()             # parameters that must be >= 0
    bounds: tuple = ()                  # ((name, low, high), ...): closed intervals
    exact: bool = False                 # event-driven non-smooth model (no smooth RHS kernel)
    builtin_id: int = -1                # the kernels' number of a built-in system
    equations: str = ""
    reference: str = ""
    fingerprint: str = ""
    module: object = field(default=None, repr=False, compare=False)
    kernel: object = field(default=None, repr=False, compare=False)   # plugins.Kernel of a plugin

    @classmethod
    def from_module(cls, name, sid, module, summary, **rules):
        """A built-in system from its module's constants (STATE_NAMES, PARAM_NAMES, DEFAULTS,
        DEFAULT_X0, DEFAULT_SECTION, N_CONTACTS); its docstring states the equations and source."""
        doc = (module.__doc__ or "").strip()
        return cls(name, summary, tuple(module.STATE_NAMES), tuple(module.PARAM_NAMES),
                   tuple(module.DEFAULTS.items()), tuple(module.DEFAULT_X0),
                   module.DEFAULT_SECTION, module.N_CONTACTS, builtin_id=sid, equations=doc,
                   reference=doc.split("\n\n")[0], module=module, **rules)

    @property
    def sid(self):
        return self.builtin_id if self.kernel is None else self.kernel.address()

    @property
    def plugin(self):
        return self.kernel is not None

    @property
    def defaults(self):
        return dict(self.default_params)

    @property
    def dim(self):
        return len(self.state_names)

    def range_text(self, name):
        """The allowed values of parameter ``name``, as ``params`` checks them."""
        parts = []
        if name in self.positive:
            parts.append("> 0")
        if name in self.nonnegative:
            parts.append(">= 0")
        parts += [f"in [{lo:.12g}, {hi:.12g}]" for n, lo, hi in self.bounds if n == name]
        return ", ".join(parts) or "any real"

    def params(self, overrides=None, field_prefix="params"):
        """Full, validated parameter dict: the defaults updated with ``overrides``."""
        out = self.defaults
        for name, value in (overrides or {}).items():
            if name not in out:
                raise InputError(f"{field_prefix}.{name}", f"unknown parameter of system {self.name!r}",
                                 ", ".join(self.param_names))
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise InputError(f"{field_prefix}.{name}", f"not a number: {value!r}", "a finite real number")
            out[name] = value
        for name, value in out.items():
            if not math.isfinite(value):
                raise InputError(f"{field_prefix}.{name}", f"must be finite, got {value}", "a finite real number")
            if name in self.positive and not value > 0:
                raise InputError(f"{field_prefix}.{name}", f"must be > 0, got {value}", "> 0")
            if name in self.nonnegative and not value >= 0:
                raise InputError(f"{field_prefix}.{name}", f"must be >= 0, got {value}", ">= 0")
        for name, lo, hi in self.bounds:
            if not lo <= out[name] <= hi:
                raise InputError(f"{field_prefix}.{name}", f"must be in [{lo:.12g}, {hi:.12g}], got {out[name]}",
                                 f"[{lo:.12g}, {hi:.12g}]")
        return out

    def param_vector(self, params):
        """The float64 vector the kernels index with the module's constants."""
        return np.array([params[n] for n in self.param_names], dtype=np.float64)

    def initial_state(self, x0=None, field_name="x0"):
        x = self.default_x0 if x0 is None else x0
        try:
            x = np.array([float(v) for v in x], dtype=np.float64)
        except (TypeError, ValueError):
            raise InputError(field_name, f"not a list of numbers: {x0!r}", f"{self.dim} comma-separated numbers")
        if x.shape != (self.dim,):
            raise InputError(field_name, f"needs {self.dim} values ({', '.join(self.state_names)}), got {x.size}",
                             f"{self.dim} comma-separated numbers")
        if not np.all(np.isfinite(x)):
            raise InputError(field_name, "must be finite", "finite numbers")
        return x
