"""Dispatch from an integer system id to the system's compiled RHS, Jacobian and Hessian
directional derivative.

The integrators receive the id as a plain integer and call ``rhs(sid, ...)``: a jitted
function passed as an argument, or a jitclass, would make numba miss its on-disk cache in
every new process, so the selection is a branch on a compile-time table instead.
Adding a system means adding one branch to each of rhs, jac and hess_vec here (and to
rhs_jac or hessian where the system has a cheaper way than the generic one) and one registry
entry, and its id in ``IDS``. ``integrators.records.problem`` refuses an id not in ``IDS``
(``systems.get_system`` refuses unknown names before that); a kernel reached with one anyway
gives a NaN field, which every integrator stops on (status nonfinite).
"""
import numba as nb

from . import bautin, bistable, harmonic, hyperrossler, lorenz, lure, stickslip, torus

STICKSLIP, LORENZ, HYPERROSSLER = 0, 1, 2
STICKSLIP_EXACT = 3  # event-driven: its mode fields are the hooks of integrators.exact
HARMONIC = 4  # 3 is the exact stick-slip model, which has its own kernel
LURE, BAUTIN, BISTABLE, TORUS = 5, 6, 7, 8
IDS = (STICKSLIP, LORENZ, HYPERROSSLER, STICKSLIP_EXACT, HARMONIC, LURE, BAUTIN, BISTABLE, TORUS)
NAN = float("nan")


@nb.njit(cache=True, _nrt=False)
def rhs(sid, x, p, out):
    """out[:] = f(x; p)."""
    if sid == STICKSLIP:
        stickslip.rhs(x, p, out)
    elif sid == LORENZ:
        lorenz.rhs(x, p, out)
    elif sid == HARMONIC:
        harmonic.rhs(x, p, out)
    elif sid == HYPERROSSLER:
        hyperrossler.rhs(x, p, out)
    elif sid == LURE:
        lure.rhs(x, p, out)
    elif sid == BAUTIN:
        bautin.rhs(x, p, out)
    elif sid == BISTABLE:
        bistable.rhs(x, p, out)
    elif sid == TORUS:
        torus.rhs(x, p, out)
    else:                       # no such system: a non-finite field stops the integration
        out[:] = NAN


@nb.njit(cache=True, _nrt=False)
def jac(sid, x, p, J):
    """J[:, :] = df/dx (x; p), analytic."""
    if sid == STICKSLIP:
        stickslip.jac(x, p, J)
    elif sid == LORENZ:
        lorenz.jac(x, p, J)
    elif sid == HARMONIC:
        harmonic.jac(x, p, J)
    elif sid == HYPERROSSLER:
        hyperrossler.jac(x, p, J)
    elif sid == LURE:
        lure.jac(x, p, J)
    elif sid == BAUTIN:
        bautin.jac(x, p, J)
    elif sid == BISTABLE:
        bistable.jac(x, p, J)
    elif sid == TORUS:
        torus.jac(x, p, J)
    else:                       # no such system: a non-finite field stops the integration
        J[:, :] = NAN


@nb.njit(cache=True, _nrt=False)
def rhs_jac(sid, x, p, out, J):
    """out[:] = f(x; p) and J = df/dx in one call: a system that shares work between the two
    (the stick-slip model's arctangents) has its own ``rhs_jac``; the others are rhs, then jac."""
    if sid == STICKSLIP:
        stickslip.rhs_jac(x, p, out, J)
    else:
        rhs(sid, x, p, out)
        jac(sid, x, p, J)


@nb.njit(cache=True, _nrt=False)
def hess_vec(sid, x, p, v, u, out):
    """out[:] = (d/dx [J(x) v]) u = sum_jk d2f/dx_j dx_k v_j u_k, analytic: the Hessian
    coupling of the variational equation, the off-diagonal block of the extended Jacobian."""
    if sid == STICKSLIP:
        stickslip.hess_vec(x, p, v, u, out)
    elif sid == LORENZ:
        lorenz.hess_vec(x, p, v, u, out)
    elif sid == HARMONIC:
        harmonic.hess_vec(x, p, v, u, out)
    elif sid == HYPERROSSLER:
        hyperrossler.hess_vec(x, p, v, u, out)
    elif sid == LURE:
        lure.hess_vec(x, p, v, u, out)
    elif sid == BAUTIN:
        bautin.hess_vec(x, p, v, u, out)
    elif sid == BISTABLE:
        bistable.hess_vec(x, p, v, u, out)
    elif sid == TORUS:
        torus.hess_vec(x, p, v, u, out)
    else:                       # no such system: a non-finite field stops the integration
        out[:] = NAN


@nb.njit(cache=True, _nrt=False)
def hessian(sid, x, p, T, u, v, out):
    """T[i, j, k] = d2 f_i / dx_j dx_k at x, for i, j, k < n = T.shape[1] (T may have more
    slabs: only the first n are written). The stick-slip model writes its four nonzero second
    derivatives directly; any other system is probed with hess_vec on pairs of unit vectors,
    n (n + 1) / 2 calls (the derivatives are symmetric in j, k); u, v, out are n-vector scratch."""
    if sid == STICKSLIP:
        stickslip.hessian(x, p, T)
        return
    n = T.shape[1]
    for r in range(n):
        u[r] = 0.0
        v[r] = 0.0
    for j in range(n):
        u[j] = 1.0
        for k in range(j, n):
            v[k] = 1.0
            hess_vec(sid, x, p, u, v, out)
            for i in range(n):
                T[i, j, k] = out[i]
                T[i, k, j] = out[i]
            v[k] = 0.0
        u[j] = 0.0


@nb.njit(cache=True, _nrt=False)
def slip_velocities(sid, x, p, out):
    """Relative velocity of each friction contact into out; returns the number of contacts."""
    if sid == STICKSLIP:
        stickslip.slip_velocities(x, p, out)
        return stickslip.N_CONTACTS
    return 0
