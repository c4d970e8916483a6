"""The extended system integrated by every step family.

z = (x, v_1, ..., v_m, tau): the state x (n), m tangent vectors v_k (n each, satisfying the
variational equation v' = J(x) v; Benettin et al. 1980) and tau, the integral of tr J(x)
along the same trajectory, quadratured by the same stages so that the sum of all n exponents
and ``divergence_mean`` agree to integration accuracy (Liouville's formula).

Hot-path convention: the system kernels read and write only the first n entries of the arrays
they get, so they are handed the whole extended vectors, never slices: in numba every slice
or row view is a new array whose reference count is raised and dropped with atomic operations,
and in the step loop those cost more than the arithmetic (28% of a DP5 step on the stick-slip
model before this convention, measured with perf).
"""
import numba as nb

from ..systems import kernels as sysk


@nb.njit(cache=True, _nrt=False)
def extended_size(n, m):
    return n * (1 + m) + 1


@nb.njit(cache=True, _nrt=False)
def tangent_rhs(J, z, n, m, out):
    """out[v_k] = J v_k for every tangent vector; J is the Jacobian at z's state."""
    for k in range(m):
        base = n + k * n
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += J[i, j] * z[base + j]
            out[base + i] = acc


@nb.njit(cache=True, _nrt=False)
def extended_rhs(sid, p, z, n, m, need_div, out, J):
    """out = F(z). Returns 1 if the Jacobian was evaluated (then J holds J(x)), else 0."""
    last = out.size - 1
    if m == 0 and not need_div:
        sysk.rhs(sid, z, p, out)
        out[last] = 0.0
        return 0
    sysk.rhs_jac(sid, z, p, out, J)
    tangent_rhs(J, z, n, m, out)
    tr = 0.0
    for i in range(n):
        tr += J[i, i]
    out[last] = tr
    return 1


@nb.njit(cache=True, _nrt=False)
def extended_rhs_row(sid, p, z, n, m, need_div, K, row, f, J):
    """K[row] = F(z) through the scratch vector f (no row view, see the module docstring).
    Returns 1 if the Jacobian was evaluated."""
    used = extended_rhs(sid, p, z, n, m, need_div, f, J)
    for r in range(f.size):
        K[row, r] = f[r]
    return used
