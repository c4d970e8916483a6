"""Poincare sections: the hyperplane x[k] = c crossed in a given direction.

The crossings themselves are located inside the integration driver on the dense output of
every accepted step (``integrators.driver``), to the integrator's accuracy, with the time and
the full state recorded. This module parses and describes sections; ``orbit.poincare_crossings``
is the one-call section of a run.
"""
from dataclasses import dataclass

from .errors import InputError
from .integrators import layout as L

_DIRS = {"-": L.DIR_DOWN, "+": L.DIR_UP, "both": L.DIR_BOTH}


@dataclass(frozen=True)
class Section:
    index: int          # state component k
    value: float        # c
    direction: int      # layout.DIR_DOWN, DIR_UP or DIR_BOTH
    text: str

    @classmethod
    def parse(cls, text, state_names, field_name="section"):
        """Parse ``NAME=VALUE[:DIR]`` with DIR ``+``, ``-`` or ``both`` (default ``-``)."""
        body, _, d = str(text).partition(":")
        d = d or "-"
        name, eq, val = body.partition("=")
        if not eq:
            raise InputError(field_name, f"expected NAME=VALUE[:DIR], got {text!r}", "e.g. y1dot=0:-")
        if name not in state_names:
            raise InputError(field_name, f"unknown state {name!r}", ", ".join(state_names))
        try:
            value = float(val)
        except ValueError:
            raise InputError(field_name, f"value is not a number: {val!r}", "a finite number") from None
        if value != value or abs(value) == float("inf"):
            raise InputError(field_name, f"value must be finite, got {val!r}", "a finite number")
        if d not in _DIRS:
            raise InputError(field_name, f"unknown direction {d!r}", "+, -, both")
        return cls(state_names.index(name), value, _DIRS[d], f"{name}={value:g}:{d}")
