"""Dense output: the one interpolation routine every step family uses.

With a tableau's polynomial coefficients P ((s+1) x q) the interpolant is
``y(t + theta h) = y0 + h sum_j K_j sum_r P[j, r] theta^(r+1)`` (Hairer et al. 1993, II.6);
with an empty P it is the cubic Hermite interpolant through (y0, f0) and (y1, f1), of local
error O(h^4) (enough for RK4, the paper's scheme and the Rosenbrock methods).
"""
import numba as nb


@nb.njit(cache=True, _nrt=False)
def dense_component(i, theta, h, z0, z1, K, s, P):
    """Component i of the interpolant at theta in [0, 1]. K[0] = f(y0), K[s] = f(y1)."""
    if P.shape[0] == 0:
        t2 = theta * theta
        t3 = t2 * theta
        return ((1.0 - 3.0 * t2 + 2.0 * t3) * z0[i] + (3.0 * t2 - 2.0 * t3) * z1[i]
                + h * ((theta - 2.0 * t2 + t3) * K[0, i] + (t3 - t2) * K[s, i]))
    acc = 0.0
    for j in range(P.shape[0]):
        pj = 0.0
        th = 1.0
        for r in range(P.shape[1]):
            th *= theta
            pj += P[j, r] * th
        acc += K[j, i] * pj
    return z0[i] + h * acc


@nb.njit(cache=True, _nrt=False)
def dense_state(theta, h, z0, z1, K, s, P, n, out):
    for i in range(n):
        out[i] = dense_component(i, theta, h, z0, z1, K, s, P)


@nb.njit(cache=True, _nrt=False)
def locate(k, c, ta, tb, ga, gb, h, z0, z1, K, s, P):
    """Root of the interpolant's component k minus c in [ta, tb], where it changes sign from ga
    to gb (the Illinois method: regula falsi with the stagnant end's value halved)."""
    side = 0
    tr = ta
    for _ in range(100):
        tr = (ta * gb - tb * ga) / (gb - ga)
        gr = dense_component(k, tr, h, z0, z1, K, s, P) - c
        if gr == 0.0 or (tb - ta) < 1e-15:
            break
        if gr * gb > 0.0:
            tb, gb = tr, gr
            if side == -1:
                ga *= 0.5
            side = -1
        else:
            ta, ga = tr, gr
            if side == 1:
                gb *= 0.5
            side = 1
    return tr


@nb.njit(cache=True, _nrt=False)
def restrict(P, th, s, Psub):
    """Psub = the interpolant on [0, th] as one on [0, 1]: theta' = theta / th scales P's column
    r by th^r (rows 0..s; a row s + 1 left zero carries the slope at the cut, weight 0)."""
    for j in range(s + 1):
        for r in range(P.shape[1]):
            Psub[j, r] = P[j, r] * th ** r
