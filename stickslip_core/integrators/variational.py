"""The extended system integrated by every step family.

z = (x, v_1, ..., v_m, tau): the state x (n), m tangent vectors v_k (n each, satisfying the
variational equation v' = J(x) v; Benettin et al. 1980) and tau, the integral of tr J(x)
along the same trajectory, quadratured by the same stages so that the sum of all n exponents
and ``divergence_mean`` agree to integration accuracy (Liouville's formula).

Hot-path convention: the system kernels read and write only the first n entries of the arrays
they get, so they can be handed the whole extended vectors. Every function of the step loop is
compiled without reference counting (``_nrt=False``), so a row view such as K[i] is only a
pointer and a shape: the stages are evaluated straight into the rows of K. (With reference
counting every view was an atomic increment and decrement, 28% of a DP5 step on the stick-slip
model, measured with perf; evaluating into a scratch vector and copying it into K, the
workaround of that time, cost 8-18% of a step once the counting was gone.) The two functions
here are inlined into the step kernels (numba's ``inline="always"``), as the stage sums of
``erk`` are: together with ``control``'s they took 7-15% off a DP5 step on the stick-slip model
(A/B in alternating processes). The systems' kernels are not: inlined, the dispatch over every
system at every call site doubled the first compilation (29 -> 57 s) for another 5-10%.
"""
import numba as nb

from ..systems import kernels as sysk


@nb.njit(cache=True, _nrt=False)
def extended_size(n, m):
    return n * (1 + m) + 1


@nb.njit(cache=True, _nrt=False, inline="always")
def tangent_rhs(J, z, n, m, out):
    """out[v_k] = J v_k for every tangent vector; J is the Jacobian at z's state."""
    for k in range(m):
        base = n + k * n
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += J[i, j] * z[base + j]
            out[base + i] = acc


@nb.njit(cache=True, _nrt=False, inline="always")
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
