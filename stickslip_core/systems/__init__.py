"""Systems as data: parameter and state names, defaults, constraints and compiled kernels.

A system is its RHS, its analytic Jacobian, its parameter names with defaults and its state
names; the analyses never special-case one. ``get_system(name)`` is the registry: the built-in
systems (``REGISTRY``), then the plugins, by entry point name or module path
(``systems.plugins``, docs/systems.md), which go through the same ``System`` description.
"""
from ..errors import InputError
from . import (bautin, bistable, harmonic, hyperrossler, kernels, lorenz, lure, plugins, stickslip, stickslip_exact,
               torus)
from .description import System

_STICKSLIP_RULES = dict(positive=("xi1", "xi2", "eps"), nonnegative=("gamma", "beta"))
_builtin = System.from_module

REGISTRY = {
    "stickslip": _builtin("stickslip", kernels.STICKSLIP, stickslip,
                          "two-mass belt oscillator, arctan-smoothed friction (paper Eq. 7)", **_STICKSLIP_RULES),
    "stickslip_exact": _builtin("stickslip_exact", kernels.STICKSLIP_EXACT, stickslip_exact,
                                "two-mass belt oscillator, dry friction with true sticking (Filippov, eps -> inf)",
                                positive=("xi1", "xi2"), nonnegative=("gamma", "beta"), exact=True),
    "lorenz": _builtin("lorenz", kernels.LORENZ, lorenz, "Lorenz 1963 (paper Eq. 9)"),
    "hyperrossler": _builtin("hyperrossler", kernels.HYPERROSSLER, hyperrossler, "Rossler 1979 hyperchaos"),
    "harmonic": _builtin("harmonic", kernels.HARMONIC, harmonic, "harmonic oscillator (analytic checks)",
                         positive=("omega",)),
    "lure": _builtin("lure", kernels.LURE, lure, "Lur'e adaptive control system (MatCont adaptx; continuation check)"),
    "bautin": _builtin("bautin", kernels.BAUTIN, bautin, "Bautin normal form: analytic cycles and their fold"),
    "bistable": _builtin("bistable", kernels.BISTABLE, bistable, "bistable gradient flow: an analytic basin boundary",
                         positive=("a",)),
    "torus": _builtin("torus", kernels.TORUS, torus, "a cycle with a Neimark-Sacker bifurcation in closed form"),
}


def get_system(name, field="system"):
    """The system called ``name``: built-in, an installed plugin's entry point name, or a plugin's
    module path ``package.module:ATTRIBUTE``."""
    if name in REGISTRY:
        return REGISTRY[name]
    system = plugins.load(str(name), field) if isinstance(name, str) else None
    if system is None:
        raise InputError(field, f"unknown system {name!r}", ", ".join(system_names())
                         + ", or a plugin's package.module:ATTRIBUTE")
    return system


def system_names():
    """The names of the built-in systems and of the installed plugins (entry points)."""
    return [*REGISTRY, *sorted(n for n in plugins.entry_points() if n not in REGISTRY)]
