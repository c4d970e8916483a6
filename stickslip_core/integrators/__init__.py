"""Integrators: explicit Runge-Kutta methods as tableaus, the Rosenbrock family, one step-size
controller, one dense-output routine, one loop for every family (``driver.advance``), the
event-driven exact model's hooks beside them.

``METHODS`` maps a user-facing name to how the driver runs it, ``SCHEMES`` to the coefficient
record the kernels read (``records.Scheme``).
"""
from dataclasses import dataclass

import numpy as np

from . import layout
from .records import scheme
from .tableaus import DOP853, DP5, RK4, RODAS5P, ROS34PW2, Tableau


@dataclass(frozen=True)
class Method:
    name: str
    tableau: Tableau          # or a RosenbrockTableau
    family: int
    controller: int
    summary: str

    @property
    def q(self):
        """Exponent base of the controller: the error estimate's order plus one."""
        t = self.tableau
        return float(min(t.order, t.error_order) + 1) if t.error_order else float(t.order + 1)


METHODS = {
    "dp5": Method("dp5", DP5, layout.FAMILY_ERK, layout.CTRL_PI,
                  "Dormand-Prince 5(4), PI step control with a predictive bound, 4th-order dense output (default)"),
    "dop853": Method("dop853", DOP853, layout.FAMILY_ERK, layout.CTRL_PI,
                     "Dormand-Prince 8(5,3) (Hairer's DOP853), PI step control with a predictive bound, "
                     "7th-order dense output"),
    "rk4": Method("rk4", RK4, layout.FAMILY_ERK, layout.CTRL_FIXED,
                  "classical Runge-Kutta 4, fixed step h (settings.h)"),
    "paper": Method("paper", RK4, layout.FAMILY_ERK, layout.CTRL_PAPER,
                    "the paper's scheme: RK4 with the increment rule of Eqs. (11)-(12), delta = rtol"),
    "ros34pw2": Method("ros34pw2", ROS34PW2, layout.FAMILY_ROSENBROCK, layout.CTRL_PI,
                       "Rang-Angermann ROS34PW2, L-stable Rosenbrock-W 3(2), analytic Jacobian (stiff friction)"),
    "rodas5p": Method("rodas5p", RODAS5P, layout.FAMILY_ROSENBROCK, layout.CTRL_PI,
                      "Steinebach's Rodas5P, L-stable Rosenbrock 5(4), exact extended Jacobian (stiff friction)"),
}


SCHEMES = {name: scheme(m.tableau, m.q) for name, m in METHODS.items()}
