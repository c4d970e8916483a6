"""One step of an explicit Runge-Kutta method given by its tableau (A, b, c, e).

Convention shared with every step family (so that the driver, the dense output and the
sections never depend on the method): on entry K[0] = F(z); on exit z_new holds the
proposed solution, K[1..s-1] the stages, K[s] = F(z_new) (the Jacobian work array then holds
J at z_new's state) and err the embedded error estimate h * sum_j e_j K_j. The stages are
evaluated straight into the rows of K (``variational``, hot-path convention).

The stage sums run stage-outer, component-inner: each inner loop is a contiguous axpy over
the extended state that the compiler vectorises, and zero coefficients of the tableau (a
third of DP5's) cost nothing. Component-outer order (one dot product over j per component)
measured 1.2-2.4x slower on the step arithmetic (benchmarks/point.py, part A).
"""
import numba as nb

from .variational import extended_rhs


@nb.njit(cache=True, _nrt=False)
def _accumulate(h, w, off, K, n_terms, out, N):
    """out[:N] += h * sum_{j < n_terms} w[off + j] K[j, :N] (skipping zero weights)."""
    for j in range(n_terms):
        a = h * w[off + j]
        if a != 0.0:
            for r in range(N):
                out[r] += a * K[j, r]


@nb.njit(cache=True, _nrt=False)
def _combine(z, h, coef, row, K, n_terms, out, N):
    """out[:N] = z[:N] + h * sum_{j < n_terms} coef[row, j] K[j, :N] (skipping zero coefficients)."""
    for r in range(N):
        out[r] = z[r]
    _accumulate(h, coef[row], 0, K, n_terms, out, N)


@nb.njit(cache=True, _nrt=False)
def step_solution(z, h, b, K, s, N, z_new):
    """z_new = z + h sum_{j < s} b_j K_j on components :N (the rest copied from z); shared by
    every explicit kernel."""
    for r in range(z.size):
        z_new[r] = z[r]
    _accumulate(h, b, 0, K, s, z_new, N)


@nb.njit(cache=True, _nrt=False)
def step_error(h, e, K, s, N, err, err2):
    """err = h sum_{j <= s} e_j K_j on components :N (zero beyond), and for a tableau with two
    estimates (e of size 2 (s + 1)) err2 from e's second half."""
    for r in range(err.size):
        err[r] = 0.0
    _accumulate(h, e, 0, K, s + 1, err, N)
    if e.size > s + 1:
        for r in range(err2.size):
            err2[r] = 0.0
        _accumulate(h, e, s + 1, K, s + 1, err2, N)


@nb.njit(cache=True, _nrt=False)
def erk_step(sid, p, z, h, A, b, e, n, m, need_div, K, z_new, z_tmp, err, err2, J, stats_rhs_jac):
    """One step; err = h sum_j e_j K_j, and for a tableau with two estimates (e of size
    2 (s + 1), DOP853) err2 the second one, h sum_j e_{s+1+j} K_j."""
    s = b.size
    # The divergence integral (the last component) is carried only where it is needed: the
    # state alone (m = 0, no divergence) sums n components, not n + 1 (a fifth of the stage
    # arithmetic of a four-dimensional state).
    N = z.size if (m > 0 or need_div) else z.size - 1
    n_jac = 0
    for i in range(1, s):
        _combine(z, h, A, i, K, i, z_tmp, N)
        n_jac += extended_rhs(sid, p, z_tmp, n, m, need_div, K[i], J)
    step_solution(z, h, b, K, s, N, z_new)
    n_jac += extended_rhs(sid, p, z_new, n, m, need_div, K[s], J)
    step_error(h, e, K, s, N, err, err2)
    stats_rhs_jac[0] += s
    stats_rhs_jac[1] += n_jac


@nb.njit(cache=True, _nrt=False)
def dense_stages(sid, p, z, h, A, s, n_rows, n, m, need_div, K, z_tmp, J_scratch, stats_rhs_jac):
    """The extra stages s + 1 .. n_rows - 1 of a dense output that needs them (DOP853's three),
    from the step's stages K[0..s] (K[s] = F(z_new)): only the steps whose interpolant is used
    pay for them. J_scratch receives their Jacobians, so that the driver's J stays J(z_new)."""
    n_jac = 0
    for i in range(s + 1, n_rows):
        _combine(z, h, A, i, K, i, z_tmp, z.size)
        n_jac += extended_rhs(sid, p, z_tmp, n, m, need_div, K[i], J_scratch)
    stats_rhs_jac[0] += n_rows - s - 1
    stats_rhs_jac[1] += n_jac
