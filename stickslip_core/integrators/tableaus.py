"""Butcher tableaus as data. Adding an explicit method means adding a tableau here and a row
in ``integrators.METHODS``; the step kernel, the controller and the dense output are shared.

Each tableau gives ``A`` (s x s, strictly lower), ``b`` (s), ``c`` (s), ``e`` (s + 1: weights
of the error estimate over the s stages and f(y_new); zeros for a method with no embedded
pair) and ``P`` ((s + 1) x q: dense-output polynomial coefficients in theta, theta^2, ...,
theta^q over the same stages; an empty array selects cubic Hermite interpolation).
"""
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Tableau:
    name: str
    A: np.ndarray
    b: np.ndarray
    c: np.ndarray
    e: np.ndarray
    P: np.ndarray
    order: int          # order of the propagated solution
    error_order: int    # order of the embedded solution (0: no error estimate)
    reference: str


def _f(rows):
    return np.array(rows, dtype=np.float64)


# Dormand & Prince (1980), J. Comput. Appl. Math. 6, 19: RK5(4)7M, FSAL. Dense output of order 4
# from Shampine (1986), Math. Comp. 46, 135 (the coefficients used by Hairer's DOPRI5 and SciPy).
DP5 = Tableau(
    name="dp5",
    A=_f([[0, 0, 0, 0, 0, 0],
          [1 / 5, 0, 0, 0, 0, 0],
          [3 / 40, 9 / 40, 0, 0, 0, 0],
          [44 / 45, -56 / 15, 32 / 9, 0, 0, 0],
          [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0, 0],
          [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656, 0]]),
    b=_f([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84]),
    c=_f([0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1]),
    e=_f([-71 / 57600, 0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40]),
    P=_f([[1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
          [0, 0, 0, 0],
          [0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
          [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
          [0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
          [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
          [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423]]),
    order=5, error_order=4,
    reference="Dormand & Prince 1980; dense output Shampine 1986",
)

# The classical fourth-order Runge-Kutta method (Kutta 1901); no embedded estimate.
RK4 = Tableau(
    name="rk4",
    A=_f([[0, 0, 0, 0], [0.5, 0, 0, 0], [0, 0.5, 0, 0], [0, 0, 1, 0]]),
    b=_f([1 / 6, 1 / 3, 1 / 3, 1 / 6]),
    c=_f([0, 0.5, 0.5, 1]),
    e=np.zeros(5),
    P=np.zeros((0, 0)),
    order=4, error_order=0,
    reference="Kutta 1901",
)
