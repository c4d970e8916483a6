"""Harmonic oscillator x'' = -omega^2 x, the analytic check of integrators and sections:
x(t) = x0 cos(omega t) + (v0/omega) sin(omega t). Exponents are exactly (0, 0) and the
divergence is 0.
"""
import numba as nb

STATE_NAMES = ("x", "v")
PARAM_NAMES = ("omega",)
(OMEGA,) = range(len(PARAM_NAMES))
DEFAULTS = dict(omega=1.0)
DEFAULT_X0 = (1.0, 0.0)
DEFAULT_SECTION = "v=0:-"  # Poincare section used when settings.section is empty
N_CONTACTS = 0


@nb.njit(cache=True, _nrt=False)
def rhs(x, p, out):
    out[0] = x[1]
    out[1] = -p[OMEGA] ** 2 * x[0]


@nb.njit(cache=True, _nrt=False)
def jac(x, p, J):
    J[0, 0] = 0.0
    J[0, 1] = 1.0
    J[1, 0] = -p[OMEGA] ** 2
    J[1, 1] = 0.0


@nb.njit(cache=True, _nrt=False)
def hess_vec(x, p, v, u, out):
    """out = (d/dx [J(x) v]) u = 0: the field is linear."""
    out[0] = 0.0
    out[1] = 0.0
