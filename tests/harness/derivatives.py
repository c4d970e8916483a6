"""Central differences of a system's right-hand side: the independent check of its Jacobian."""
import numpy as np

from stickslip_core.systems import kernels


def fd_jacobian(system, x, p, h=1e-6):
    """df/dx at x by central differences, step h max(1, |x_j|) in each coordinate."""
    n = system.dim
    Jfd = np.empty((n, n))
    fp, fm = np.empty(n), np.empty(n)
    for j in range(n):
        step = h * max(1.0, abs(x[j]))
        xp, xm = x.copy(), x.copy()
        xp[j] += step
        xm[j] -= step
        kernels.rhs(system.sid, xp, p, fp)
        kernels.rhs(system.sid, xm, p, fm)
        Jfd[:, j] = (fp - fm) / (2 * step)
    return Jfd
