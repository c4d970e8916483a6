"""Lorenz (1963) system, the paper's check of its Lyapunov code (Eq. (9)).

    x' = sigma (y - x),  y' = r x - y - x z,  z' = x y - b z.

Reference spectra: Wolf et al. (1985), Physica D 16, 285: (1.37, 0.00, -22.37) for
sigma=16, r=40, b=4; sigma=10, r=28, b=8/3 gives lambda1 = 0.9056 (Viswanath 1998).
The divergence is exactly -(sigma + 1 + b).
"""
import numba as nb

STATE_NAMES = ("x", "y", "z")
PARAM_NAMES = ("sigma", "r", "b")
(SIGMA, R, B) = range(len(PARAM_NAMES))
DEFAULTS = dict(sigma=16.0, r=40.0, b=4.0)
DEFAULT_X0 = (1.0, 1.0, 20.0)
DEFAULT_SECTION = "z=25:-"  # Poincare section used when settings.section is empty
N_CONTACTS = 0


@nb.njit(cache=True, _nrt=False)
def rhs(x, p, out):
    out[0] = p[SIGMA] * (x[1] - x[0])
    out[1] = p[R] * x[0] - x[1] - x[0] * x[2]
    out[2] = x[0] * x[1] - p[B] * x[2]


@nb.njit(cache=True, _nrt=False)
def jac(x, p, J):
    J[0, 0] = -p[SIGMA]
    J[0, 1] = p[SIGMA]
    J[0, 2] = 0.0
    J[1, 0] = p[R] - x[2]
    J[1, 1] = -1.0
    J[1, 2] = -x[0]
    J[2, 0] = x[1]
    J[2, 1] = x[0]
    J[2, 2] = -p[B]


@nb.njit(cache=True, _nrt=False)
def hess_vec(x, p, v, u, out):
    """out = (d/dx [J(x) v]) u: the constant bilinear terms -x z and x y."""
    out[0] = 0.0
    out[1] = -(v[0] * u[2] + v[2] * u[0])
    out[2] = v[0] * u[1] + v[1] * u[0]
