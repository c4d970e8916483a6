"""One step of an explicit Runge-Kutta method given by its tableau (A, b, c, e).

Convention shared with every step family (so that the driver, the dense output and the
sections never depend on the method): on entry K[0] = F(z); on exit z_new holds the
proposed solution, K[1..s-1] the stages, K[s] = F(z_new) (the Jacobian work array then holds
J at z_new's state) and err the embedded error estimate h * sum_j e_j K_j.
"""
import numba as nb

from .variational import extended_rhs


@nb.njit(cache=True)
def erk_step(sid, p, z, h, A, b, e, n, m, need_div, K, z_new, z_tmp, err, J, stats_rhs_jac):
    s = b.size
    N = z.size
    for i in range(1, s):
        for r in range(N):
            acc = 0.0
            for j in range(i):
                acc += A[i, j] * K[j, r]
            z_tmp[r] = z[r] + h * acc
        stats_rhs_jac[1] += extended_rhs(sid, p, z_tmp, n, m, need_div, K[i], J)
    for r in range(N):
        acc = 0.0
        for j in range(s):
            acc += b[j] * K[j, r]
        z_new[r] = z[r] + h * acc
    stats_rhs_jac[1] += extended_rhs(sid, p, z_new, n, m, need_div, K[s], J)
    stats_rhs_jac[0] += s
    for r in range(N):
        acc = 0.0
        for j in range(s + 1):
            acc += e[j] * K[j, r]
        err[r] = h * acc
