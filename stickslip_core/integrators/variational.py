"""The extended system integrated by every step family.

z = (x, v_1, ..., v_m, tau): the state x (n), m tangent vectors v_k (n each, satisfying the
variational equation v' = J(x) v; Benettin et al. 1980) and tau, the integral of tr J(x)
along the same trajectory, quadratured by the same stages so that the sum of all n exponents
and ``divergence_mean`` agree to integration accuracy (Liouville's formula).

Hot-path convention: the system kernels read and write only the first n entries of the arrays
they get, so they can be handed the whole extended vectors. Every function of the step loop is
compiled without reference counting (``_nrt=False``), so a row view such as K[i] is only a
pointer and a shape, and the stages are evaluated straight into the rows of K: with reference
counting every view is an atomic increment and decrement, a large share of a step on a small
system. The two functions here are inlined into the step kernels (numba's
``inline="always"``), as the stage sums of ``erk`` and the norm and controllers of ``control``
are, so that the step loop calls no separately compiled function for them. The systems'
kernels are not: inlined, the dispatch over every system at every call site would multiply the
first compilation time for a small gain per step.
"""
import numba as nb

from ..systems import kernels as sysk


@nb.njit(cache=True, _nrt=False)
def extended_size(n, m):
    return n * (1 + m) + 1


@nb.njit(cache=True, _nrt=False, inline="always")
def matvec4(M, x, off):
    """M x[off:off+4] as four scalars, for M 4 x 4: the small products of the step loops (J v,
    the Rosenbrock solves) with literal indices for the systems of dimension 4 (the stick-slip
    model, the hyperchaotic Rossler system). The generic loops over a runtime n compile to
    scalar code with loop control for every row; these unroll into a few vector multiply-adds
    (docs/stiff.md has the cost of a product either way). x[off:off+4] is read before anything
    is written, so the caller may store the result over it."""
    a0 = x[off]
    a1 = x[off + 1]
    a2 = x[off + 2]
    a3 = x[off + 3]
    return (M[0, 0] * a0 + M[0, 1] * a1 + M[0, 2] * a2 + M[0, 3] * a3,
            M[1, 0] * a0 + M[1, 1] * a1 + M[1, 2] * a2 + M[1, 3] * a3,
            M[2, 0] * a0 + M[2, 1] * a1 + M[2, 2] * a2 + M[2, 3] * a3,
            M[3, 0] * a0 + M[3, 1] * a1 + M[3, 2] * a2 + M[3, 3] * a3)


@nb.njit(cache=True, _nrt=False, inline="always")
def matvec(M, n, x, xo, out, oo, tmp):
    """out[oo:oo+n] = M x[xo:xo+n] (``matvec4`` where n = 4; otherwise through tmp, an n-vector
    scratch that may be out[oo:oo+n] itself when out is not x), so out may be x in place."""
    if n == 4:
        y0, y1, y2, y3 = matvec4(M, x, xo)
        out[oo] = y0
        out[oo + 1] = y1
        out[oo + 2] = y2
        out[oo + 3] = y3
        return
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += M[i, j] * x[xo + j]
        tmp[i] = acc
    for i in range(n):
        out[oo + i] = tmp[i]


@nb.njit(cache=True, _nrt=False, inline="always")
def tangent_rhs(J, z, n, m, out):
    """out[v_k] = J v_k for every tangent vector; J is the Jacobian at z's state."""
    for k in range(m):
        base = n + k * n
        matvec(J, n, z, base, out, base, out[base:base + n])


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
