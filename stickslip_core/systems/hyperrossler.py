"""Rössler's (1979) hyperchaotic system, Phys. Lett. A 71, 155: the 4-D check with two
positive Lyapunov exponents.

    x' = -y - z,  y' = x + a y + w,  z' = b + x z,  w' = -c z + d w,

a=0.25, b=3, c=0.5, d=0.05. Published spectrum: (0.112, 0.019, 0, -25.19) in Sprott,
"Chaos and Time-Series Analysis" (Oxford 2003), Appendix A; Wolf et al. (1985, Table 1)
give (0.11, 0.02, 0.00, -25) for the same flow. The divergence is a + x + d.
"""
import numba as nb

STATE_NAMES = ("x", "y", "z", "w")
PARAM_NAMES = ("a", "b", "c", "d")
(A, B, C, D) = range(len(PARAM_NAMES))
DEFAULTS = dict(a=0.25, b=3.0, c=0.5, d=0.05)
DEFAULT_X0 = (-10.0, -6.0, 0.0, 10.0)
DEFAULT_SECTION = "x=0:-"  # Poincare section used when settings.section is empty
N_CONTACTS = 0


@nb.njit(cache=True, _nrt=False)
def rhs(x, p, out):
    out[0] = -x[1] - x[2]
    out[1] = x[0] + p[A] * x[1] + x[3]
    out[2] = p[B] + x[0] * x[2]
    out[3] = -p[C] * x[2] + p[D] * x[3]


@nb.njit(cache=True, _nrt=False)
def jac(x, p, J):
    J[:, :] = 0.0
    J[0, 1] = -1.0
    J[0, 2] = -1.0
    J[1, 0] = 1.0
    J[1, 1] = p[A]
    J[1, 3] = 1.0
    J[2, 0] = x[2]
    J[2, 2] = x[0]
    J[3, 2] = -p[C]
    J[3, 3] = p[D]


@nb.njit(cache=True, _nrt=False)
def hess_vec(x, p, v, u, out):
    """out = (d/dx [J(x) v]) u: the one bilinear term x z."""
    out[0] = 0.0
    out[1] = 0.0
    out[2] = v[0] * u[2] + v[2] * u[0]
    out[3] = 0.0
