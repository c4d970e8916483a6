"""Butcher tableaus and Rosenbrock-W tableaus as data. Adding a method means adding a tableau here
and a row in ``integrators.METHODS``; the step kernels (one per family), the controller and the
dense output are shared.

Each explicit tableau gives ``A`` (s x s, strictly lower; more rows for the extra stages of a
dense output), ``b`` (s), ``c`` (s, or one per row of A), ``e`` (s + 1: weights of the error
estimate over the s stages and f(y_new); zeros for a method with no embedded pair; 2 (s + 1)
for a method with two estimates, combined by ``control.combined_norm``) and ``P`` ((s + 1) x q,
or one row per stage of A when the dense output has extra stages: dense-output polynomial
coefficients in theta, theta^2, ..., theta^q; an empty array selects cubic Hermite
interpolation). A ``RosenbrockTableau`` gives the same five (in its transformed variables, ``c``
the Butcher nodes) and its own: ``coupling``, ``dense_rows``, ``gamma`` and the flags. The
kernels read either as a ``records.Scheme``.
"""
from dataclasses import dataclass

import numpy as np

from . import dop853_coefficients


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

def _dop853_dense(B, D, n_rows):
    """P of DOP853's 7th-order dense output over its 16 stages. Hairer's interpolant is the nested
    form y0 + F0 x + F1 x(1-x) + F2 x^2(1-x) + F3 x^2(1-x)^2 + ... + F6 x^4(1-x)^3 with
    F0 = dy = h B.K, F1 = h f0 - dy, F2 = 2 dy - h (f0 + f1), F3..F6 = h D.K (dop853.f, CONTD8);
    every F is linear in the stages, so collecting the powers of x gives P row by row."""
    from numpy.polynomial import polynomial as npoly
    c = np.zeros((7, n_rows))
    c[0, :B.size] = B
    c[1, :B.size] = -B
    c[1, 0] += 1.0
    c[2, :B.size] = 2.0 * B
    c[2, 0] -= 1.0
    c[2, B.size] -= 1.0            # f1 = f(y_new), the stage of row 12
    c[3:] = D
    weights = []
    for i in range(7):             # x^ceil((i+1)/2) (1-x)^floor((i+1)/2)
        w = npoly.polymul(npoly.polypow([0.0, 1.0], (i + 2) // 2), npoly.polypow([1.0, -1.0], (i + 1) // 2))
        weights.append(np.pad(w, (0, 8 - w.size)))
    W = np.array(weights)          # (7, 8): coefficients of x^0..x^7
    P = c.T @ W                    # (n_rows, 8)
    assert np.allclose(P[:, 0], 0.0)
    return np.ascontiguousarray(P[:, 1:])


def _dop853():
    d = dop853_coefficients
    return Tableau(
        name="dop853",
        A=np.ascontiguousarray(d.A), b=np.ascontiguousarray(d.B), c=np.ascontiguousarray(d.C),
        e=np.concatenate([d.E5, d.E3]),
        P=_dop853_dense(d.B, d.D, d.N_STAGES_EXTENDED),
        order=8, error_order=7,
        reference="Dormand & Prince 1980 / Hairer et al. 1993, II.10 (DOP853): 8(5,3), dense output of order 7",
    )


# Hairer's DOP853: 12 stages, FSAL, order 8. Two embedded estimates (e = E5 then E3, each over the
# stages and f(y_new)), combined as err5^2 / sqrt(err5^2 + 0.01 err3^2) (``control``), which
# behaves like the error of an order-7 estimate, hence error_order 7 (DOP853's exponent 1/8).
# The dense output needs three more stages (A rows 13..15), evaluated only on the steps whose
# interpolant is used (``erk.dense_stages``).
DOP853 = _dop853()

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

    with T = f'(y0) (a Rosenbrock method, ``w_method=False``: its order needs the exact
    Jacobian) or, for a W-method (``w_method=True``), any approximation of it. ``alpha``
    (s x s, strictly lower) and ``gamma_matrix`` (s x s, lower, diagonal gamma) are the
    coefficients; ``from_transformed`` builds them from the transformed ones.

    The properties give the kernel's coefficients (``records.Scheme``) in the transformed
    variables u_i = sum_{j<=i} gamma_ij k_j that save the matrix-vector products (Hairer &
    Wanner 1996, Eqs. 7.25-7.26):

        (I/(h gamma) - T) u_i = f(y0 + sum_{j<i} a_ij u_j) + sum_{j<i} (c_ij / h) u_j,
        y1 = y0 + sum_i m_i u_i,

    ``A`` = a = alpha Gamma^-1, ``coupling`` = C = diag(1/gamma) - Gamma^-1, ``b`` = m =
    Gamma^-T b, ``c`` the stage nodes alpha_i (the Butcher c), ``e`` = (m - m_hat, 0) (s + 1:
    the slot of f(y1) as in the explicit tableaus), ``dense_rows`` = H and ``P``.

    Dense output: with ``dense`` = H (q x s) the continuous extension is (as in Rodas,
    Hairer & Wanner 1996, IV.7; Steinebach 2023)

        y(t0 + theta h) = (1 - theta) y0 + theta [y1 + (1 - theta) sum_r theta^(r-1) D_r],
        D_r = sum_j H_rj u_j,

    which ``dense.dense_component`` evaluates unchanged: ``rosenbrock.dense_rows`` (called by
    the driver only on a step the section may cross) leaves the state's (y1 - y0)/h in K[1]
    and D_r/h in K[1 + r], and ``P`` ((q + 2) x (q + 1), rows K[0..q+1]) holds the
    polynomials theta and theta^r - theta^(r+1). Without ``dense``, ``P`` is empty (cubic
    Hermite, of the method's local order for order <= 3).
    """
    name: str
    alpha: np.ndarray
    gamma_matrix: np.ndarray
    b_sol: np.ndarray
    b_emb: np.ndarray
    order: int
    error_order: int
    reference: str
    w_method: bool = True          # order kept for any T (False: T must be the exact Jacobian)
    filtered_error: bool = True    # estimate (I - h gamma T)^-1 (y1 - y1_hat) (Shampine 1980)
    dense: np.ndarray = None       # (q, s) continuous-extension coefficients H in the u variables
    dense_order: int = 3           # order of the dense output (cubic Hermite: 3)

    @classmethod
    def from_transformed(cls, name, a, C, gamma, m, m_hat, **kw):
        """The method from its coefficients in the transformed variables (as implementations
        print them): Gamma = (diag(1/gamma) - C)^-1, alpha = a Gamma, b = Gamma^T m."""
        a, C, m, m_hat = (np.asarray(x, dtype=np.float64) for x in (a, C, m, m_hat))
        G = np.linalg.inv(np.diag(np.full(m.size, 1.0 / gamma)) - np.tril(C, -1))
        return cls(name=name, alpha=np.tril(a @ G, -1), gamma_matrix=np.tril(G), b_sol=G.T @ m,
                   b_emb=G.T @ m_hat, **kw)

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
        return np.tril(self.alpha @ self._gamma_inv(), -1)

    @property
    def coupling(self):
        return np.tril(np.diag(1.0 / np.diag(self.gamma_matrix)) - self._gamma_inv(), -1)

    @property
    def dense_rows(self):
        """H (q x s), the continuous extension's rows (none: (0, s), cubic Hermite)."""
        if self.dense is None:
            return np.zeros((0, self.stages))
        return np.asarray(self.dense, dtype=np.float64)

    @property
    def b(self):
        return np.linalg.solve(self.gamma_matrix.T, self.b_sol)

    @property
    def c(self):
        return self.alpha.sum(axis=1)

    @property
    def increments(self):
        """(s + 1) flags, stages counted from 0: flag i (1 <= i < s) is 1 where stage i's argument
        is stage i - 1's plus u_{i-1} (a_i = a_{i-1} + e_{i-1}), flag s where the solution is the
        last stage's argument plus u_{s-1} (stiffly accurate, m = a_{s-1} + e_{s-1}): Rodas5P's
        stages 7 and 8 (counted from 1) and its solution, each one axpy instead of a sum over the
        previous stages."""
        a, m = self.A, self.b
        rows = list(a[1:]) + [m]
        flags = [0.0]
        for i, row in enumerate(rows, start=1):
            step = a[i - 1].copy()
            step[i - 1] += 1.0
            flags.append(1.0 if np.allclose(row, step, rtol=1e-13, atol=1e-13) else 0.0)
        return np.array(flags, dtype=np.float64)

    @property
    def e(self):
        m_hat = np.linalg.solve(self.gamma_matrix.T, self.b_emb)
        return np.concatenate([self.b - m_hat, [0.0]])

    @property
    def P(self):
        if self.dense is None:
            return np.zeros((0, 0))
        q = self.dense.shape[0]
        P = np.zeros((q + 2, q + 1))
        P[1, 0] = 1.0                      # (y1 - y0)/h:  theta
        for r in range(1, q + 1):          # D_r / h:      theta^r - theta^(r+1)
            P[1 + r, r - 1] = 1.0
            P[1 + r, r] = -1.0
        return P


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

# Steinebach (2023), "Construction of Rosenbrock-Wanner method Rodas5P and numerical benchmarks
# within the Julia Differential Equations package", BIT Numer. Math. 63:27: 8 stages, order 5
# with the exact Jacobian (not a W-method), embedded order 4, both stiffly accurate (so
# L-stable; the error estimate is u_8 and needs no filter), dense output of order 4 from three
# H rows. Coefficients in the transformed variables, 16 digits, as in the author's
# implementation in OrdinaryDiffEq.jl (Rodas5PTableau); stages 7 and 8 are evaluated at the
# previous stage value plus its increment (a_7 = a_6 + e_6, a_8 = a_7 + e_7, m = a_8 + e_8).
# tests/test_rosenbrock.py checks all 17 order conditions of order 5 on the B-series, the 8 of
# the embedded method, stiff accuracy, A- and L-stability and the dense output's order.
_G_RODAS5P = 0.21193756319429014
_A6_RODAS5P = [-7.502846399306121, 2.561846144803919, -11.627539656261098, -0.18268767659942256,
               0.030198172008377946]
RODAS5P = RosenbrockTableau.from_transformed(
    name="rodas5p",
    a=_f([[0, 0, 0, 0, 0, 0, 0, 0],
          [3.0, 0, 0, 0, 0, 0, 0, 0],
          [2.849394379747939, 0.45842242204463923, 0, 0, 0, 0, 0, 0],
          [-6.954028509809101, 2.489845061869568, -10.358996098473584, 0, 0, 0, 0, 0],
          [2.8029986275628964, 0.5072464736228206, -0.3988312541770524, -0.04721187230404641, 0, 0, 0, 0],
          _A6_RODAS5P + [0, 0, 0],
          _A6_RODAS5P + [1.0, 0, 0],
          _A6_RODAS5P + [1.0, 1.0, 0]]),
    C=_f([[0, 0, 0, 0, 0, 0, 0, 0],
          [-14.155112264123755, 0, 0, 0, 0, 0, 0, 0],
          [-17.97296035885952, -2.859693295451294, 0, 0, 0, 0, 0, 0],
          [147.12150275711716, -1.41221402718213, 71.68940251302358, 0, 0, 0, 0, 0],
          [165.43517024871676, -0.4592823456491126, 42.90938336958603, -5.961986721573306, 0, 0, 0, 0],
          [24.854864614690072, -3.0009227002832186, 47.4931110020768, 5.5814197821558125, -0.6610691825249471,
           0, 0, 0],
          [30.91273214028599, -3.1208243349937974, 77.79954646070892, 34.28646028294783, -19.097331116725623,
           -28.087943162872662, 0, 0],
          [37.80277123390563, -3.2571969029072276, 112.26918849496327, 66.9347231244047, -40.06618937091002,
           -54.66780262877968, -9.48861652309627, 0]]),
    gamma=_G_RODAS5P,
    m=_f(_A6_RODAS5P + [1.0, 1.0, 1.0]),
    m_hat=_f(_A6_RODAS5P + [1.0, 1.0, 0.0]),
    dense=_f([[25.948786856663858, -2.5579724845846235, 10.433815404888879, -2.3679251022685204,
               0.524948541321073, 1.1241088310450404, 0.4272876194431874, -0.17202221070155493],
              [-9.91568850695171, -0.9689944594115154, 3.0438037242978453, -24.495224566215796,
               20.176138334709044, 15.98066361424651, -6.789040303419874, -6.710236069923372],
              [11.419903575922262, 2.8879645146136994, 72.92137995996029, 80.12511834622643,
               -52.072871366152654, -59.78993625266729, -0.15582684282751913, 4.883087185713722]]),
    dense_order=4,
    order=5, error_order=4,
    w_method=False, filtered_error=False,
    reference="Steinebach 2023, BIT Numer. Math. 63:27 (Rodas5P)",
)
