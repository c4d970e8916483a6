"""Butcher tableaus and Rosenbrock-W tableaus as data. Adding a method means adding a tableau here
and a row in ``integrators.METHODS``; the step kernels (one per family), the controller and the
dense output are shared.

Each explicit tableau gives ``A`` (s x s, strictly lower), ``b`` (s), ``c`` (s), ``e`` (s + 1: weights
of the error estimate over the s stages and f(y_new); zeros for a method with no embedded
pair) and ``P`` ((s + 1) x q: dense-output polynomial coefficients in theta, theta^2, ...,
theta^q over the same stages; an empty array selects cubic Hermite interpolation). A
``RosenbrockTableau`` packs its coefficients into the same five arrays (see its docstring).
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


@dataclass(frozen=True)
class RosenbrockTableau:
    """A Rosenbrock(-W) method in the form of Hairer & Wanner (1996, IV.7, Eq. 7.4):

        (I - h gamma T) k_i = h f(y0 + sum_{j<i} alpha_ij k_j) + h T sum_{j<i} gamma_ij k_j,
        y1 = y0 + sum_i b_i k_i,   y1_hat = y0 + sum_i b_hat_i k_i,

    with T = f'(y0) or, for a W-method, any approximation of it. ``alpha`` (s x s, strictly
    lower) and ``gamma_matrix`` (s x s, lower, diagonal gamma) are the published coefficients.

    The properties ``A, b, c, e, P`` give the arrays the driver passes to ``ros_step``, in the
    transformed variables u_i = sum_{j<=i} gamma_ij k_j that save the matrix-vector products
    (Hairer & Wanner 1996, Eqs. 7.25-7.26):

        (I/(h gamma) - T) u_i = f(y0 + sum_{j<i} a_ij u_j) + sum_{j<i} (c_ij / h) u_j,
        y1 = y0 + sum_i m_i u_i,

    a = alpha Gamma^-1, C = diag(1/gamma) - Gamma^-1, m = Gamma^-T b. Packed as
    ``A`` = [a; C] ((2s) x s), ``b`` = m (s), ``c`` = (stage nodes alpha_i (s), gamma) (s + 1),
    ``e`` = (m - m_hat (s), 0) (s + 1: the slot of f(y1) as in the explicit tableaus), and an
    empty ``P`` (cubic Hermite dense output, of the method's local order for order <= 3).
    """
    name: str
    alpha: np.ndarray
    gamma_matrix: np.ndarray
    b_sol: np.ndarray
    b_emb: np.ndarray
    order: int
    error_order: int
    reference: str

    @property
    def stages(self):
        return self.b_sol.size

    @property
    def gamma(self):
        return float(self.gamma_matrix[0, 0])

    def _gamma_inv(self):
        return np.linalg.inv(self.gamma_matrix)

    @property
    def A(self):
        gi = self._gamma_inv()
        a = np.tril(self.alpha @ gi, -1)
        cm = np.tril(np.diag(1.0 / np.diag(self.gamma_matrix)) - gi, -1)
        return np.vstack([a, cm])

    @property
    def b(self):
        return np.linalg.solve(self.gamma_matrix.T, self.b_sol)

    @property
    def c(self):
        return np.concatenate([self.alpha.sum(axis=1), [self.gamma]])

    @property
    def e(self):
        m_hat = np.linalg.solve(self.gamma_matrix.T, self.b_emb)
        return np.concatenate([self.b - m_hat, [0.0]])

    @property
    def P(self):
        return np.zeros((0, 0))


# Rang & Angermann (2005), "New Rosenbrock W-methods of order 3 for partial differential
# algebraic equations of index 1", BIT Numer. Math. 45, 761, method ROS34PW2: 4 stages, order 3
# as a W-method (any T), embedded order 2, stiffly accurate (b = last row of alpha + Gamma), so
# L-stable. Coefficients as printed in the paper (16 digits; also PETSc's TSROSWRA34PW2).
_G_ROS34PW2 = 4.3586652150845900e-01
ROS34PW2 = RosenbrockTableau(
    name="ros34pw2",
    alpha=_f([[0, 0, 0, 0],
              [8.7173304301691801e-01, 0, 0, 0],
              [8.4457060015369423e-01, -1.1299064236484185e-01, 0, 0],
              [0, 0, 1.0, 0]]),
    gamma_matrix=_f([[_G_ROS34PW2, 0, 0, 0],
                     [-8.7173304301691801e-01, _G_ROS34PW2, 0, 0],
                     [-9.0338057013044082e-01, 5.4180672388095326e-02, _G_ROS34PW2, 0],
                     [2.4212380706095346e-01, -1.2232505839045147e+00, 5.4526025533510214e-01, _G_ROS34PW2]]),
    b_sol=_f([2.4212380706095346e-01, -1.2232505839045147e+00, 1.5452602553351020e+00, _G_ROS34PW2]),
    b_emb=_f([3.7810903145819369e-01, -9.6042292212423178e-02, 0.5, 2.1793326075422950e-01]),
    order=3, error_order=2,
    reference="Rang & Angermann 2005, BIT 45, 761 (ROS34PW2)",
)
