"""Two-degree-of-freedom stick-slip oscillator with dry friction and true sticking: the
eps -> infinity limit of ``stickslip``, a Filippov system.

Slip of contact i (relative velocity ``w_i = y_i' - v0 != 0``, or leaving w_i = 0 on the
branch sigma_i = +-1) follows the slip law ``f(w) = sgn(w) / (1 + gamma |w|)``:

    xi1 y1'' = F1(x) - sigma1 / (1 + gamma |w1|),          static limit 1
    xi2 y2'' = F2(x) - beta sigma2 / (1 + gamma |w2|),     static limit beta

with the holding forces (everything but friction)

    F1 = -alpha0 (y1' - y2') - alpha1 y1' - (1+beta1) y1 - beta2 y1^3 + y2,
    F2 = +alpha0 (y1' - y2') - alpha2 y2' - (1+beta1) y2 - beta2 y2^3 + y1.

Contact i sticks (``y_i' = v0``, ``y_i'' = 0``) while ``|F_i| <= limit_i``: friction then
supplies exactly F_i. It releases when |F_i| reaches the limit, in the direction of F_i; the
slip acceleration is then exactly zero (the release is tangential). A slipping contact that
reaches w_i = 0 sticks if |F_i| <= limit_i there, otherwise it passes through to the other
branch. Both contacts may stick at once. This is the switching model of Leine & Nijmeijer
(2004, Dynamics and Bifurcations of Non-Smooth Mechanical Systems, Springer, ch. 2) for
the equations of ``stickslip`` (Awrejcewicz & Olejnik 2003, Eq. 7, printing errors fixed).

A *mode* is one code per contact: ``STICK`` (0), or the slip branch +1 / -1. In each mode
the vector field is smooth; ``rhs``/``jac`` evaluate it (a stuck contact has y_i' = y_i'
(= v0 exactly in the state) and y_i'' = 0, so its velocity row of the Jacobian is zero: the
tangent space is reduced to perturbations that keep the mass stuck). The event-driven
integration and the saltation matrices live in ``integrators.exact``.

Names, parameters and defaults are those of ``stickslip`` (``eps`` is accepted and ignored),
so a parameter set runs unchanged on both models.
"""
import numba as nb

from .stickslip import (ALPHA0, ALPHA1, ALPHA2, BETA, BETA1, BETA2, DEFAULT_SECTION, DEFAULT_X0,  # noqa: F401
                        DEFAULTS, EPS, GAMMA, PARAM_LONG_NAMES, PARAM_NAMES, STATE_NAMES, V0, XI1, XI2)

N_CONTACTS = 2
STICK = 0            # mode code of a stuck contact; slipping contacts carry their branch +1 / -1
VELOCITY = (1, 3)    # state index of contact i's velocity
POSITION = (0, 2)


@nb.njit(cache=True, inline="always")
def velocity_index(i):
    return 1 if i == 0 else 3


@nb.njit(cache=True, inline="always")
def static_limit(i, p):
    """Largest friction force contact i can supply while stuck: 1 (mass 1), beta (mass 2)."""
    return 1.0 if i == 0 else p[BETA]


@nb.njit(cache=True, inline="always")
def inertia(i, p):
    return p[XI1] if i == 0 else p[XI2]


@nb.njit(cache=True, _nrt=False, inline="always")
def holding_force(i, x, p):
    """F_i(x): all forces on mass i except friction (the friction force needed to hold it)."""
    k = 1.0 + p[BETA1]
    c = p[ALPHA0] * (x[1] - x[3])
    if i == 0:
        return -c - p[ALPHA1] * x[1] - k * x[0] - p[BETA2] * x[0] ** 3 + x[2]
    return c - p[ALPHA2] * x[3] - k * x[2] - p[BETA2] * x[2] ** 3 + x[0]


@nb.njit(cache=True, _nrt=False)
def holding_force_rate(i, x, xdot, p):
    """dF_i/dt = grad F_i . x' along the velocity xdot (for the turning test of the events)."""
    k = 1.0 + p[BETA1]
    a0 = p[ALPHA0]
    if i == 0:
        return ((-k - 3.0 * p[BETA2] * x[0] ** 2) * xdot[0] - (a0 + p[ALPHA1]) * xdot[1]
                + xdot[2] + a0 * xdot[3])
    return (xdot[0] + a0 * xdot[1] + (-k - 3.0 * p[BETA2] * x[2] ** 2) * xdot[2]
            - (a0 + p[ALPHA2]) * xdot[3])


@nb.njit(cache=True, inline="always")
def branch_law(u, gamma):
    """phi(u) = 1 / (1 + gamma u) with u = sigma w >= 0 on the branch sigma, and d phi/du.

    Trial stages of a step that straddles a transition evaluate the branch slightly beyond
    w = 0 (u < 0); there it continues analytically down to u = -1/(2 gamma) and linearly
    below, so the field stays finite however far a rejected trial overshoots."""
    gu = gamma * u
    if gu > -0.5:
        d = 1.0 / (1.0 + gu)
        return d, -gamma * d * d
    return -4.0 * gu, -4.0 * gamma


@nb.njit(cache=True, _nrt=False, inline="always")
def slip_acceleration(i, x, p, sigma):
    """y_i'' on the slip branch sigma (+1 or -1) at x: (F_i - limit sigma phi(sigma w)) / xi_i."""
    w = x[velocity_index(i)] - p[V0]
    phi, _ = branch_law(sigma * w, p[GAMMA])
    return (holding_force(i, x, p) - static_limit(i, p) * sigma * phi) / inertia(i, p)


@nb.njit(cache=True, _nrt=False, inline="always")
def rhs(x, p, mode, out):
    """out = f_mode(x): the smooth vector field of the mode (mode[i] = STICK, +1 or -1)."""
    out[0] = x[1]
    out[2] = x[3]
    out[1] = 0.0 if mode[0] == STICK else slip_acceleration(0, x, p, float(mode[0]))
    out[3] = 0.0 if mode[1] == STICK else slip_acceleration(1, x, p, float(mode[1]))


@nb.njit(cache=True, _nrt=False, inline="always")
def jac(x, p, mode, J):
    """J = d f_mode / dx, analytic. A stuck contact's velocity row is zero. Returns tr J."""
    k = 1.0 + p[BETA1]
    a0 = p[ALPHA0]
    J[:, :] = 0.0
    J[0, 1] = 1.0
    J[2, 3] = 1.0
    tr = 0.0
    if mode[0] != STICK:
        s = float(mode[0])
        _, dphi = branch_law(s * (x[1] - p[V0]), p[GAMMA])
        J[1, 0] = (-k - 3.0 * p[BETA2] * x[0] ** 2) / p[XI1]
        J[1, 1] = (-a0 - p[ALPHA1] - dphi) / p[XI1]          # d(-sigma phi(sigma w))/dw = -phi'
        J[1, 2] = 1.0 / p[XI1]
        J[1, 3] = a0 / p[XI1]
        tr += J[1, 1]
    if mode[1] != STICK:
        s = float(mode[1])
        _, dphi = branch_law(s * (x[3] - p[V0]), p[GAMMA])
        J[3, 0] = 1.0 / p[XI2]
        J[3, 1] = a0 / p[XI2]
        J[3, 2] = (-k - 3.0 * p[BETA2] * x[2] ** 2) / p[XI2]
        J[3, 3] = (-a0 - p[ALPHA2] - p[BETA] * dphi) / p[XI2]
        tr += J[3, 3]
    return tr


@nb.njit(cache=True, _nrt=False)
def slip_velocities(x, p, out):
    """Relative velocities w_i = y_i' - v0 of the two contacts."""
    out[0] = x[1] - p[V0]
    out[1] = x[3] - p[V0]
