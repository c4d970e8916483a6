"""One step of an explicit Runge-Kutta method given by its tableau (A, b, c, e).

Convention shared with every step family (so that the driver, the dense output and the
sections never depend on the method): on entry K[0] = F(z); on exit z_new holds the
proposed solution, K[1..s-1] the stages, K[s] = F(z_new) (the Jacobian work array then holds
J at z_new's state) and err the embedded error estimate h * sum_j e_j K_j. The stages are
evaluated straight into the rows of K (``variational``, hot-path convention).

The stage sums are scattered as soon as a stage is known: once K_j is evaluated, its terms
h a_ij K_j are added to every later stage's argument, and h b_j K_j, h e_j K_j to the solution
and the error estimate. Stage j + 1 then waits only for its own last term, h a_{j+1,j} K_j,
instead of the whole sum over the earlier stages: a Runge-Kutta step is a chain of dependent
evaluations, and its length, not the count of multiply-adds (the same either way), sets the cost
on a small system (docs/performance.md measures both forms). The helpers below are inlined into
the step (numba's ``inline="always"``): every call between compiled functions passes each array
as a struct, and nothing stays in registers across it. Each inner loop is a contiguous axpy over
the extended state, and zero coefficients of the tableau cost nothing.
"""
import numba as nb

from .variational import extended_rhs


@nb.njit(cache=True, _nrt=False)
def _combine(z, h, coef, row, K, n_terms, out):
    """out = z + h * sum_{j < n_terms} coef[row, j] K[j] (skipping zero coefficients): a dense
    output's extra stage argument."""
    N = z.size
    for r in range(N):
        out[r] = z[r]
    for j in range(n_terms):
        a = h * coef[row, j]
        if a != 0.0:
            for r in range(N):
                out[r] += a * K[j, r]


@nb.njit(cache=True, _nrt=False, inline="always")
def begin_step(z, s, N, Z, z_new, err, err2, two_estimates):
    """Start the sums of a step: the stage arguments Z[1..s-1] = z on components :N, z_new = z
    (every component: those beyond N are not integrated), err = 0 (and err2 = 0)."""
    for i in range(1, s):
        for r in range(N):
            Z[i, r] = z[r]
    for r in range(z.size):
        z_new[r] = z[r]
        err[r] = 0.0
    if two_estimates:
        for r in range(err2.size):
            err2[r] = 0.0


@nb.njit(cache=True, _nrt=False, inline="always")
def stage_argument(h, A, K, j, Z, N):
    """Complete stage j + 1's argument with its last term: Z[j + 1] += h a_{j+1,j} K_j."""
    a = h * A[j + 1, j]
    if a != 0.0:
        for r in range(N):
            Z[j + 1, r] += a * K[j, r]


@nb.njit(cache=True, _nrt=False, inline="always")
def scatter_stage(h, A, b, e, K, j, s, Z, z_new, err, err2, two_estimates, N):
    """Add stage K_j to the arguments of stages j + 2 .. s - 1, to z_new (weight b_j) and to the
    error estimate(s) (e_j; a second estimate from e[s + 1 + j])."""
    for i in range(j + 2, s):
        a = h * A[i, j]
        if a != 0.0:
            for r in range(N):
                Z[i, r] += a * K[j, r]
    bj = h * b[j]
    ej = h * e[j]
    for r in range(N):
        z_new[r] += bj * K[j, r]
        err[r] += ej * K[j, r]
    if two_estimates:
        ej = h * e[s + 1 + j]
        if ej != 0.0:
            for r in range(N):
                err2[r] += ej * K[j, r]


@nb.njit(cache=True, _nrt=False, inline="always")
def end_step(h, e, K, s, err, err2, two_estimates, N):
    """The error estimates' term in K_s = F(z_new) (the FSAL stage)."""
    es = h * e[s]
    for r in range(N):
        err[r] += es * K[s, r]
    if two_estimates:
        es = h * e[2 * s + 1]
        for r in range(N):
            err2[r] += es * K[s, r]


@nb.njit(cache=True, _nrt=False)
def erk_step(sid, p, z, h, A, b, e, n, m, need_div, K, z_new, Z, err, J, stats_rhs_jac):
    """One step; err = h sum_j e_j K_j, and for a tableau with two estimates (e of size
    2 (s + 1), DOP853) Z[0] the second one, h sum_j e_{s+1+j} K_j. Z[1..s-1] hold the stage
    arguments (Z[s - 1] that of the last stage, which the stiffness switch reads)."""
    s = b.size
    # The divergence integral (the last component) is carried only where it is needed: the
    # state alone (m = 0, no divergence) sums n components, not n + 1 (a fifth of the stage
    # arithmetic of a four-dimensional state).
    N = z.size if (m > 0 or need_div) else z.size - 1
    two = e.size > s + 1
    err2 = Z[0]
    n_jac = 0
    begin_step(z, s, N, Z, z_new, err, err2, two)
    for j in range(s):
        if j + 1 < s:
            stage_argument(h, A, K, j, Z, N)
            n_jac += extended_rhs(sid, p, Z[j + 1], n, m, need_div, K[j + 1], J)
        scatter_stage(h, A, b, e, K, j, s, Z, z_new, err, err2, two, N)
    n_jac += extended_rhs(sid, p, z_new, n, m, need_div, K[s], J)
    end_step(h, e, K, s, err, err2, two, N)
    stats_rhs_jac[0] += s
    stats_rhs_jac[1] += n_jac


@nb.njit(cache=True, _nrt=False)
def dense_stages(sid, p, z, h, A, s, n_rows, n, m, need_div, K, z_tmp, J_scratch, stats_rhs_jac):
    """The extra stages s + 1 .. n_rows - 1 of a dense output that needs them (DOP853's three),
    from the step's stages K[0..s] (K[s] = F(z_new)): only the steps whose interpolant is used
    pay for them. J_scratch receives their Jacobians, so that the driver's J stays J(z_new)."""
    n_jac = 0
    for i in range(s + 1, n_rows):
        _combine(z, h, A, i, K, i, z_tmp)
        n_jac += extended_rhs(sid, p, z_tmp, n, m, need_div, K[i], J_scratch)
    stats_rhs_jac[0] += n_rows - s - 1
    stats_rhs_jac[1] += n_jac
