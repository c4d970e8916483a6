"""Two-degree-of-freedom stick-slip oscillator with arctan-smoothed friction.

Eq. (7) of Awrejcewicz & Olejnik (2003), "Stick-slip dynamics of a two-degree-of-freedom
system", Int. J. Bifurcation Chaos 13(4), with the two printing errors fixed (see
docs/model.md): the coupling in the fourth equation is ``+alpha0*(y1' - y2')`` as in Eq. (7),
and ``beta2 > 0`` is a hardening cubic spring (the printed softening sign makes every
captioned parameter set escape to infinity; a negative ``beta2`` still gives it).

    xi1 y1'' = -f(w1)      - alpha0 (y1' - y2') - alpha1 y1' - (1+beta1) y1 - beta2 y1^3 + y2
    xi2 y2'' = -beta f(w2) + alpha0 (y1' - y2') - alpha2 y2' - (1+beta1) y2 - beta2 y2^3 + y1

with ``w_i = y_i' - v0`` and ``f(w) = (2/pi) arctan(eps w) / (1 + gamma |w|)``.
State ``x = (y1, y1dot, y2, y2dot)``.
"""
import math

import numba as nb

STATE_NAMES = ("y1", "y1dot", "y2", "y2dot")
PARAM_NAMES = ("xi1", "xi2", "alpha0", "alpha1", "alpha2", "beta", "beta1", "beta2", "gamma", "v0", "eps")
# What each parameter is, for the atlases' long_name (CF): from the equations above.
PARAM_LONG_NAMES = dict(
    xi1="mass xi1 of mass 1 (coefficient of y1'')", xi2="mass xi2 of mass 2 (coefficient of y2'')",
    alpha0="damping alpha0 of the damper between the masses", alpha1="damping alpha1 of mass 1 to the frame",
    alpha2="damping alpha2 of mass 2 to the frame", beta="friction amplitude beta of mass 2 over mass 1's",
    beta1="linear stiffness beta1 of each mass's spring to the frame",
    beta2="cubic stiffness beta2 of the springs (> 0: hardening)",
    gamma="friction decay gamma with sliding speed, f(w) ~ 1 / (1 + gamma |w|)", v0="belt velocity v0",
    eps="friction smoothing eps, f(w) ~ arctan(eps w) (infinite: dry friction)")
# Index constants: numba freezes module globals at compile time, so these cost nothing in
# the kernels; tests check that each constant's name matches PARAM_NAMES at its position.
(XI1, XI2, ALPHA0, ALPHA1, ALPHA2, BETA, BETA1, BETA2, GAMMA, V0, EPS) = range(len(PARAM_NAMES))
# Defaults: the Fig. 9 point of the paper (hyperchaotic in the paper), eps = 1e3.
DEFAULTS = dict(xi1=1.12, xi2=1.0, alpha0=0.01, alpha1=0.0, alpha2=0.03, beta=1.0,
                beta1=1.0, beta2=0.1, gamma=0.03, v0=5.0, eps=1e3)
DEFAULT_X0 = (0.4, -0.56, -0.12, 0.12)
# Two friction contacts: mass i sticks while |y_i' - v0| is below the stick threshold.
DEFAULT_SECTION = "y1dot=0:-"  # Poincare section used when settings.section is empty
N_CONTACTS = 2

_TWO_OVER_PI = 2.0 / math.pi


@nb.njit(cache=True, inline="always")
def _force(a, rd):
    """f from its parts a = arctan(eps w), rd = 1 / (1 + gamma |w|)."""
    return _TWO_OVER_PI * a * rd


@nb.njit(cache=True, inline="always")
def _slope(w, eps, gamma, a, rd):
    """f'(w) from the same parts."""
    sgn = 1.0 if w > 0.0 else (-1.0 if w < 0.0 else 0.0)
    return _TWO_OVER_PI * rd * (eps / (1.0 + (eps * w) ** 2) - a * gamma * sgn * rd)


@nb.njit(cache=True, inline="always")
def friction(w, eps, gamma):
    """Smoothed friction law f(w) = (2/pi) arctan(eps w) / (1 + gamma |w|)."""
    return _force(math.atan(eps * w), 1.0 / (1.0 + gamma * abs(w)))


@nb.njit(cache=True, inline="always")
def friction_slope(w, eps, gamma):
    """f'(w) = (2/pi) [eps / ((1+eps^2 w^2)(1+gamma|w|)) - arctan(eps w) gamma sgn(w) / (1+gamma|w|)^2]."""
    return _slope(w, eps, gamma, math.atan(eps * w), 1.0 / (1.0 + gamma * abs(w)))


@nb.njit(cache=True, inline="always")
def friction_curvature(w, eps, gamma):
    """f''(w) = (2/pi) [A''/d - 2 A' gamma sgn(w) / d^2 + 2 A gamma^2 / d^3] with A = arctan(eps w),
    A' = eps / (1+eps^2 w^2), A'' = -2 eps^3 w / (1+eps^2 w^2)^2, d = 1 + gamma |w|.

    d has a kink at w = 0 (d'' = 2 gamma delta(w)), but it multiplies A(0) = 0, so f'' has no
    delta there; it jumps by -8 eps gamma / pi across w = 0 (f is C^2, not C^3), and takes the
    mean of the two sides at w = 0 exactly (sgn 0 = 0)."""
    d = 1.0 + gamma * abs(w)
    sgn = 1.0 if w > 0.0 else (-1.0 if w < 0.0 else 0.0)
    ew = eps * w
    q = 1.0 + ew * ew
    return 2.0 * _TWO_OVER_PI * (-eps * eps * ew / (q * q * d) - eps * gamma * sgn / (q * d * d)
                                 + math.atan(ew) * gamma * gamma / (d * d * d))


@nb.njit(cache=True, inline="always")
def _rhs_given(x, p, f1, f2, r1, r2, out):
    """Eq. (7) with the friction forces f(w_1) = f1 and f(w_2) = f2 and r_i = 1/xi_i given."""
    y1, v1, y2, v2 = x[0], x[1], x[2], x[3]
    k = 1.0 + p[BETA1]
    c = p[ALPHA0] * (v1 - v2)
    out[0] = v1
    out[1] = (-f1 - c - p[ALPHA1] * v1 - k * y1 - p[BETA2] * y1 ** 3 + y2) * r1
    out[2] = v2
    out[3] = (-p[BETA] * f2 + c - p[ALPHA2] * v2 - k * y2 - p[BETA2] * y2 ** 3 + y1) * r2


@nb.njit(cache=True, inline="always")
def _jac_given(x, p, s1, s2, r1, r2, J):
    """The Jacobian of Eq. (7) with the friction slopes f'(w_1) = s1 and f'(w_2) = s2 and
    r_i = 1/xi_i given. Every entry is written (the six structural zeros too)."""
    y1, y2 = x[0], x[2]
    k = 1.0 + p[BETA1]
    a0 = p[ALPHA0]
    J[0, 0] = 0.0
    J[0, 1] = 1.0
    J[0, 2] = 0.0
    J[0, 3] = 0.0
    J[1, 0] = (-k - 3.0 * p[BETA2] * y1 * y1) * r1
    J[1, 1] = (-s1 - a0 - p[ALPHA1]) * r1
    J[1, 2] = r1
    J[1, 3] = a0 * r1
    J[2, 0] = 0.0
    J[2, 1] = 0.0
    J[2, 2] = 0.0
    J[2, 3] = 1.0
    J[3, 0] = r2
    J[3, 1] = a0 * r2
    J[3, 2] = (-k - 3.0 * p[BETA2] * y2 * y2) * r2
    J[3, 3] = (-p[BETA] * s2 - a0 - p[ALPHA2]) * r2


# The evaluations multiply by 1/xi_i and 1/(1 + gamma |w_i|), each reciprocal computed once per
# call: the divisions that depend on the parameters alone run while the arctangents are computed,
# and one division per contact instead of three stays on the chain state -> friction ->
# acceleration that a Runge-Kutta stage waits for.
@nb.njit(cache=True, _nrt=False)
def rhs(x, p, out):
    eps, gamma = p[EPS], p[GAMMA]
    _rhs_given(x, p, friction(x[1] - p[V0], eps, gamma), friction(x[3] - p[V0], eps, gamma),
               1.0 / p[XI1], 1.0 / p[XI2], out)


@nb.njit(cache=True, _nrt=False)
def jac(x, p, J):
    eps, gamma = p[EPS], p[GAMMA]
    _jac_given(x, p, friction_slope(x[1] - p[V0], eps, gamma), friction_slope(x[3] - p[V0], eps, gamma),
               1.0 / p[XI1], 1.0 / p[XI2], J)


@nb.njit(cache=True, _nrt=False)
def rhs_jac(x, p, out, J):
    """rhs and jac in one call, each arctangent of the friction law evaluated once (they are
    the dearest part of an evaluation); bitwise the values of ``rhs`` and ``jac``."""
    eps, gamma = p[EPS], p[GAMMA]
    r1 = 1.0 / p[XI1]
    r2 = 1.0 / p[XI2]
    w1 = x[1] - p[V0]
    w2 = x[3] - p[V0]
    a1, rd1 = math.atan(eps * w1), 1.0 / (1.0 + gamma * abs(w1))
    a2, rd2 = math.atan(eps * w2), 1.0 / (1.0 + gamma * abs(w2))
    s1 = _slope(w1, eps, gamma, a1, rd1)
    s2 = _slope(w2, eps, gamma, a2, rd2)
    _rhs_given(x, p, _force(a1, rd1), _force(a2, rd2), r1, r2, out)
    _jac_given(x, p, s1, s2, r1, r2, J)


@nb.njit(cache=True, _nrt=False)
def hess_vec(x, p, v, u, out):
    """out = (d/dx [J(x) v]) u, i.e. out_i = sum_jk d2f_i/dx_j dx_k v_j u_k: the friction's
    curvature f''(w_i) on the velocity components and the cubic spring's -6 beta2 y_i on the
    positions; every other second derivative of Eq. (7) is zero."""
    out[0] = 0.0
    out[2] = 0.0
    out[1] = (-friction_curvature(x[1] - p[V0], p[EPS], p[GAMMA]) * v[1] * u[1]
              - 6.0 * p[BETA2] * x[0] * v[0] * u[0]) / p[XI1]
    out[3] = (-p[BETA] * friction_curvature(x[3] - p[V0], p[EPS], p[GAMMA]) * v[3] * u[3]
              - 6.0 * p[BETA2] * x[2] * v[2] * u[2]) / p[XI2]


@nb.njit(cache=True, _nrt=False)
def hessian(x, p, T):
    """T[i, j, k] = d2 f_i / dx_j dx_k (the tensor of ``hess_vec``, whose four nonzero entries
    these are), for i, j, k < 4."""
    for i in range(4):
        for j in range(4):
            for k in range(4):
                T[i, j, k] = 0.0
    T[1, 1, 1] = -friction_curvature(x[1] - p[V0], p[EPS], p[GAMMA]) / p[XI1]
    T[1, 0, 0] = -6.0 * p[BETA2] * x[0] / p[XI1]
    T[3, 3, 3] = -p[BETA] * friction_curvature(x[3] - p[V0], p[EPS], p[GAMMA]) / p[XI2]
    T[3, 2, 2] = -6.0 * p[BETA2] * x[2] / p[XI2]


@nb.njit(cache=True, _nrt=False)
def slip_velocities(x, p, out):
    """Relative velocities w_i = y_i' - v0 of the two contacts (for the stick fraction)."""
    out[0] = x[1] - p[V0]
    out[1] = x[3] - p[V0]
