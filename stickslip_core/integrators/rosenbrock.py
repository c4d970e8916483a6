"""Linearly implicit (Rosenbrock-W) step family. PLACEHOLDER until the stiff solver lands."""
import numba as nb


@nb.njit(cache=True)
def ros_step(sid, p, z, h, A, b, c, e, n, m, need_div, K, W, z_new, z_tmp, err, J, LU, piv, counts):
    for r in range(z.size):
        z_new[r] = z[r]
        err[r] = 1e300
