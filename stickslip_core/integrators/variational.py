"""The extended system integrated by every step family.

z = (x, v_1, ..., v_m, tau): the state x (n), m tangent vectors v_k (n each, satisfying the
variational equation v' = J(x) v; Benettin et al. 1980) and tau, the integral of tr J(x)
along the same trajectory, quadratured by the same stages so that the sum of all n exponents
and ``divergence_mean`` agree to integration accuracy (Liouville's formula).
"""
import numba as nb

from ..systems import kernels as sysk


@nb.njit(cache=True)
def extended_size(n, m):
    return n * (1 + m) + 1


@nb.njit(cache=True)
def tangent_rhs(J, z, n, m, out):
    """out[v_k] = J v_k for every tangent vector; J is the Jacobian at z's state."""
    for k in range(m):
        base = n + k * n
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += J[i, j] * z[base + j]
            out[base + i] = acc


@nb.njit(cache=True)
def extended_rhs(sid, p, z, n, m, need_div, out, J):
    """out = F(z). Returns 1 if the Jacobian was evaluated (then J holds J(x)), else 0."""
    sysk.rhs(sid, z[:n], p, out[:n])
    last = out.size - 1
    if m == 0 and not need_div:
        out[last] = 0.0
        return 0
    sysk.jac(sid, z[:n], p, J)
    tangent_rhs(J, z, n, m, out)
    tr = 0.0
    for i in range(n):
        tr += J[i, i]
    out[last] = tr
    return 1
