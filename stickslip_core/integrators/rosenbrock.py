"""One step of a linearly implicit Rosenbrock-W method, for the stiff smoothed friction law.

While a mass sticks, the arctan-smoothed law contracts its velocity at a rate of about
(2/pi) eps F_s / xi (6e3..2e4 at eps = 1e3), so explicit steps fall to ~1e-4 and below; an
L-stable linearly implicit method takes steps set by the slow motion instead.

The method, in the transformed variables of Hairer & Wanner (1996, Solving ODEs II, IV.7,
Eqs. 7.25-7.26), with the coefficients packed by ``tableaus.RosenbrockTableau``:

    (I/(h gamma) - T) u_i = F(z + sum_{j<i} a_ij u_j) + sum_{j<i} (c_ij / h) u_j,   i = 1..s,
    z_new = z + sum_i m_i u_i,   err = (I - h gamma T)^-1 sum_i (m_i - m_hat_i) u_i,

the error estimate filtered as in Shampine (1980) and RADAU5 (see ``ros_step``).

F is the extended right-hand side (state x, tangent vectors v_k with v_k' = J(x) v_k, and
the divergence integral tau' = tr J(x)). T is the block-diagonal approximation
diag(J(x), ..., J(x), 0) of the extended Jacobian: it drops the Hessian coupling d(J v)/dx and
the gradient of tr J. A W-method keeps its order with any T (Steihaug & Wolfbrandt 1979; Rang
& Angermann 2005), and T is exact on the state block and on the stiff part of every tangent
block (d(J v)/dv = J), so one n x n LU of (I/(h gamma) - J) serves the state and all tangent
vectors, and the tau component is explicit (its block of T is zero).

Where the state lies exactly on the fixed space of a pairwise permutation symmetry of the
field (the subspace y1 = y2 of the symmetric stick-slip model), each solve is symmetrised so
that the step stays on it to the last bit, as an explicit method does (``state_swap``).

Conventions shared with ``erk_step``: on entry K[0] = F(z), and J may be stale (after a
rejected step it belongs to the rejected trial point), so J(x) is re-evaluated here; on exit
z_new is the proposed solution, err the embedded error estimate (same layout as z), K[i] =
F(stage i) for i < s, K[s] = F(z_new) and J = J(x_new) when F needs the Jacobian (m > 0 or
the divergence), W[i] = u_i (W[s] is scratch); counts[0] += RHS evaluations, counts[1] +=
Jacobian evaluations.
On a singular iteration matrix z_new is set to nan, which the driver rejects (step / 10).
"""
import math

import numba as nb

from ..systems import kernels as sysk
from .variational import extended_rhs


@nb.njit(cache=True)
def lu_factor(M, n, piv):
    """In-place LU factorisation with partial pivoting (Golub & Van Loan 2013, Alg. 3.4.1):
    on exit M holds L (unit lower, below the diagonal) and U, piv[k] the row swapped with
    row k. Returns False if a pivot is zero or not finite."""
    for k in range(n):
        p = k
        big = abs(M[k, k])
        for i in range(k + 1, n):
            a = abs(M[i, k])
            if a > big:
                big = a
                p = i
        piv[k] = p
        if not (big > 0.0 and math.isfinite(big)):
            return False
        if p != k:
            for j in range(n):
                tmp = M[k, j]
                M[k, j] = M[p, j]
                M[p, j] = tmp
        inv = 1.0 / M[k, k]
        for i in range(k + 1, n):
            l = M[i, k] * inv
            M[i, k] = l
            if l != 0.0:
                for j in range(k + 1, n):
                    M[i, j] -= l * M[k, j]
    return True


@nb.njit(cache=True)
def lu_solve(LU, n, piv, x, off):
    """Solve (LU) y = x[off:off+n] in place with the factors of ``lu_factor``."""
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = x[off + k]
            x[off + k] = x[off + p]
            x[off + p] = tmp
    for i in range(1, n):
        acc = x[off + i]
        for j in range(i):
            acc -= LU[i, j] * x[off + j]
        x[off + i] = acc
    for i in range(n - 1, -1, -1):
        acc = x[off + i]
        for j in range(i + 1, n):
            acc -= LU[i, j] * x[off + j]
        x[off + i] = acc / LU[i, i]


@nb.njit(cache=True)
def state_swap(z, f, J, n, sigma):
    """Find an exact pairwise permutation symmetry of the state: sigma (written as floats into
    ``sigma``) with sigma(sigma(i)) = i, z and f fixed by it (z[sigma(i)] == z[i], bit for
    bit) and J invariant (J[sigma(a), sigma(b)] == J[a, b]). Returns False if there is none
    other than the identity, or if the pairing is ambiguous.

    Why: on an invariant subspace such as y1 = y2 of the symmetric stick-slip model the exact
    step stays on it, and an explicit method keeps it to the last bit (the same operations on
    both halves); the LU solve does not, and on a transversally unstable orbit (a symmetric
    saddle cycle, SPEC pitfalls) its rounding acts as a 1e-16 nudge that grows until the
    orbit leaves the subspace. Symmetrising each solve restores the exact invariance."""
    nontrivial = False
    for i in range(n):
        sigma[i] = i
        count = 0
        for j in range(n):
            if j != i and z[j] == z[i] and f[j] == f[i] and J[j, j] == J[i, i]:
                count += 1
                sigma[i] = j
        if count > 1:
            return False
        if count == 1:
            nontrivial = True
    if not nontrivial:
        return False
    for i in range(n):
        if int(sigma[int(sigma[i])]) != i:
            return False
    for a in range(n):
        sa = int(sigma[a])
        for bb in range(n):
            if J[sa, int(sigma[bb])] != J[a, bb]:
                return False
    return True


@nb.njit(cache=True)
def ros_step(sid, p, z, h, A, b, c, e, n, m, need_div, K, W, z_new, z_tmp, err, J, LU, piv, counts):
    """One Rosenbrock-W step of size h from z; see the module docstring for the arrays.

    A: (2s) x s, rows 0..s-1 the stage coefficients a_ij, rows s..2s-1 the coupling c_ij;
    b: (s,) solution weights m_i; c: (s + 1,), c[s] = gamma; e: (s + 1,) error weights."""
    s = b.size
    N = z.size
    gam = c[s]
    hg = h * gam
    inv_h = 1.0 / h
    # The iteration matrix from the Jacobian at z's state (J on entry may be stale).
    sysk.jac(sid, z[:n], p, J)
    counts[1] += 1
    for i in range(n):
        for j in range(n):
            LU[i, j] = -J[i, j]
        LU[i, i] += 1.0 / hg
    if not lu_factor(LU, n, piv):
        for r in range(N):
            z_new[r] = math.nan
            err[r] = math.inf
        return
    n_blocks = 1 + m
    last = N - 1
    # W[s] is free (the stages use W[0..s-1]): it holds the state permutation symmetry.
    sigma = W[s]
    symmetric = state_swap(z, K[0], J, n, sigma)
    for i in range(s):
        if i > 0:
            for r in range(N):
                acc = 0.0
                for j in range(i):
                    acc += A[i, j] * W[j, r]
                z_tmp[r] = z[r] + acc
            counts[1] += extended_rhs(sid, p, z_tmp, n, m, need_div, K[i], J)
            counts[0] += 1
        for r in range(N):
            acc = K[i, r]
            for j in range(i):
                acc += A[s + i, j] * W[j, r] * inv_h
            W[i, r] = acc
        for blk in range(n_blocks):
            lu_solve(LU, n, piv, W[i], blk * n)
        if symmetric:
            # The stage equation is sigma-invariant only if the stage derivative is too.
            for a in range(n):
                if K[i, int(sigma[a])] != K[i, a]:
                    symmetric = False
                    break
        if symmetric:
            for a in range(n):
                sa = int(sigma[a])
                if sa > a:
                    mean = 0.5 * (W[i, a] + W[i, sa])
                    W[i, a] = mean
                    W[i, sa] = mean
        # The divergence integral: its block of T is zero, so the stage is explicit.
        W[i, last] *= hg
    for r in range(N):
        acc = 0.0
        ae = 0.0
        for j in range(s):
            acc += b[j] * W[j, r]
            ae += e[j] * W[j, r]
        z_new[r] = z[r] + acc
        err[r] = ae
    # Filtered estimate (I - h gamma T)^-1 err (Shampine 1980; Hairer & Wanner 1996, IV.8,
    # as in RADAU5): the embedded formula is not L-stable (|R_hat(-inf)| = 0.48), so the raw
    # difference overstates the error of the stiff, slaved components (a sticking mass's
    # velocity and its tangent components) by up to h*gamma*|lambda|, although the
    # L-stable solution damps those components in the next step. The filter leaves the
    # non-stiff components as they are (factor 1 + O(h gamma |J|)).
    for blk in range(n_blocks):
        lu_solve(LU, n, piv, err, blk * n)
        for r in range(blk * n, blk * n + n):
            err[r] /= hg
    counts[1] += extended_rhs(sid, p, z_new, n, m, need_div, K[s], J)
    counts[0] += 1
