"""One step of a linearly implicit Rosenbrock(-W) method, for the stiff smoothed friction law.

While a mass sticks, the arctan-smoothed law contracts its velocity at a rate of about
(2/pi) eps F_s / xi (6e3..2e4 at eps = 1e3), so explicit steps fall to ~1e-4 and below; an
L-stable linearly implicit method takes steps set by the slow motion instead.

The method, in the transformed variables of Hairer & Wanner (1996, Solving ODEs II, IV.7,
Eqs. 7.25-7.26), with the coefficients of a ``records.Scheme`` (``tableaus.RosenbrockTableau``):

    (I/(h gamma) - T) u_i = F(z + sum_{j<i} a_ij u_j) + sum_{j<i} (c_ij / h) u_j,   i = 1..s,
    z_new = z + sum_i m_i u_i,   err = sum_i (m_i - m_hat_i) u_i  (filtered for ROS34PW2).

F is the extended right-hand side (state x, tangent vectors v_k with v_k' = J(x) v_k, and
the divergence integral tau' = tr J(x)). Its exact Jacobian is block lower-triangular,

    [[J,        0, ..., 0],
     [H(v_1),   J, ..., 0],        H(v) u = (d/dx [J(x) v]) u  (systems ``hess_vec``),
     [ ...               ],        g = grad tr J(x),
     [g^T,      0, ..., 0]],

and T is one of two matrices, chosen by the scheme (``exact_jacobian``):

* W-methods (ROS34PW2): the block-diagonal approximation diag(J, ..., J, 0), which drops the
  Hessian coupling and g. A W-method keeps its order with any T (Steihaug & Wolfbrandt 1979;
  Rang & Angermann 2005), and T is exact on the state block and on the stiff part of every
  tangent block (d(J v)/dv = J); the tau stage is explicit.
* Rosenbrock methods (Rodas5P): the exact extended Jacobian at z, without which they lose
  their order (for the tangent vectors and tau; the state block is exact either way).

Either way every stage needs only the inverse of one n x n matrix, (I/(h gamma) - J(x)): the solve with
(I/(h gamma) - T) is a block forward substitution, the state block first, then each tangent
block with its right-hand side augmented by H(v_k) w_x, then tau = h gamma (r_tau + g . w_x).
The second derivatives are taken once per step at z's state (``second_derivatives``: the
tensor of ``kernels.hessian``, H(v_k) as n x n matrices, and g), so a stage costs no
second-derivative evaluation, each of which costs the friction law's arctangents.

Where the state lies exactly on the fixed space of a pairwise permutation symmetry of the
field (the subspace y1 = y2 of the symmetric stick-slip model), each solve is symmetrised so
that the step stays on it to the last bit, as an explicit method does (``state_swap``).

Conventions shared with ``erk_step``: on entry K[0] = F(z), and J may be stale (after a
rejected step it belongs to the rejected trial point), so J(x) is re-evaluated here unless
``j_current`` says that J = J(x) already; on exit
z_new is the proposed solution, err the embedded error estimate (same layout as z), K[s] =
F(z_new) and J = J(x_new) when F needs the Jacobian (m > 0 or the divergence), W[i] = u_i
(W[s] is scratch), Minv (n, n) the inverse of the iteration matrix (``invert``), Mw (n + 1,
n) scratch, Hs (n + max(m, 1), n, n) the second-derivative work of ``second_derivatives``;
counts[0] += RHS evaluations, counts[1] += Jacobian evaluations (second-derivative
evaluations are not counted). K[1..s-1] hold the stage derivatives F(stage i), until
``dense_rows`` turns the u_i into the rows of the continuous extension where it is needed.
K[s] is scratch during the stages (g) until F(z_new) is stored there.
On a singular iteration matrix z_new is set to nan, which the driver rejects (step / 10).
"""
import math

import numba as nb

from ..systems import kernels as sysk
from .variational import extended_rhs, matvec


@nb.njit(cache=True, _nrt=False)
def invert(M, n, Minv):
    """Minv = M^-1 by Gauss-Jordan elimination with partial pivoting (M is overwritten; Higham
    2002, Accuracy and Stability of Numerical Algorithms, 14.4: forward stable, with a forward
    error of the order of the LU solve's). Returns False if a pivot is zero or not finite.

    Why the inverse rather than LU factors: a step makes 2 (1 + m) s solves with one matrix, and
    for the n = 2..4 of the systems here a solve by substitution is a chain of dependent
    multiply-adds (and pivot swaps), where the product Minv x has n independent rows."""
    for i in range(n):
        for j in range(n):
            Minv[i, j] = 0.0
        Minv[i, i] = 1.0
    for k in range(n):
        p = k
        big = abs(M[k, k])
        for i in range(k + 1, n):
            a = abs(M[i, k])
            if a > big:
                big = a
                p = i
        if not (big > 0.0 and math.isfinite(big)):
            return False
        if p != k:
            for j in range(n):
                tmp = M[k, j]
                M[k, j] = M[p, j]
                M[p, j] = tmp
                tmp = Minv[k, j]
                Minv[k, j] = Minv[p, j]
                Minv[p, j] = tmp
        inv = 1.0 / M[k, k]
        for j in range(k + 1, n):
            M[k, j] *= inv
        for j in range(n):
            Minv[k, j] *= inv
        for i in range(n):
            if i != k:
                l = M[i, k]
                if l != 0.0:
                    for j in range(k + 1, n):
                        M[i, j] -= l * M[k, j]
                    for j in range(n):
                        Minv[i, j] -= l * Minv[k, j]
    return True


@nb.njit(cache=True, _nrt=False, inline="always")
def apply_inverse(Minv, n, x, off, tmp):
    """The solve: x[off:off+n] = Minv x[off:off+n] in place (tmp: n-vector scratch)."""
    matvec(Minv, n, x, off, x, off, tmp)


@nb.njit(cache=True, _nrt=False)
def state_swap(z, f, J, n, sigma):
    """Find an exact pairwise permutation symmetry of the state: sigma (written as floats into
    ``sigma``) with sigma(sigma(i)) = i, z and f fixed by it (z[sigma(i)] == z[i], bit for
    bit) and J invariant (J[sigma(a), sigma(b)] == J[a, b]). Returns False if there is none
    other than the identity, or if the pairing is ambiguous.

    Why: on an invariant subspace such as y1 = y2 of the symmetric stick-slip model the exact
    step stays on it, and an explicit method keeps it to the last bit (the same operations on
    both halves); the solve with the inverse does not, and on a transversally unstable orbit
    (a symmetric saddle cycle, SPEC pitfalls) its rounding acts as a 1e-16 nudge that grows
    until the orbit leaves the subspace. Symmetrising each solve restores the exact invariance."""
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


@nb.njit(cache=True, _nrt=False, inline="always")
def _tangent_hessian(Hs, z, n, k):
    """Hs[n + k] = H(v_k) = sum_j T[:, j, :] (v_k)_j from the tensor T in Hs[0..n-1]."""
    base = n + k * n
    for i in range(n):
        for l in range(n):
            acc = 0.0
            for j in range(n):
                acc += Hs[i, j, l] * z[base + j]
            Hs[n + k, i, l] = acc


@nb.njit(cache=True, _nrt=False)
def second_derivatives(sid, z, p, n, m, need_div, Hs, g, u, v, out):
    """What the exact extended Jacobian needs of the second derivatives at z's state, once per
    step: the tensor T[i, j, k] = d2 f_i / dx_j dx_k into Hs[0..n-1] (``kernels.hessian``),
    for each tangent vector v_k of z the matrix H(v_k) = sum_j T[:, j, :] (v_k)_j into
    Hs[n + k], and, with the divergence, g = grad tr J (g_k = sum_i T[i, i, k]). Every stage
    then applies H(v_k) to its state block by an n x n product instead of a hess_vec call
    (u, v, out: n-vector scratch for the generic tensor)."""
    sysk.hessian(sid, z, p, Hs, u, v, out)
    for k in range(m):
        if n == 4:
            _tangent_hessian(Hs, z, 4, k)     # a literal size, which the compiler unrolls
        else:
            _tangent_hessian(Hs, z, n, k)
    if need_div:
        for k in range(n):
            acc = 0.0
            for i in range(n):
                acc += Hs[i, i, k]
            g[k] = acc


@nb.njit(cache=True, _nrt=False, inline="always")
def coupled_solve(n, m, exact, need_div, Minv, tmp, x, hg, g, Hs):
    """The tangent and tau blocks of (I/(h gamma) - T) w = x, in place, once the state block
    x[:n] holds w_x: with the exact extended Jacobian each tangent right-hand side gains
    H(v_k) w_x (the matrices of ``second_derivatives``) and tau = h gamma (x_tau + g . w_x);
    with the block-diagonal T the blocks decouple and tau = h gamma x_tau. Inlined into the
    stage loop, so that its arguments are not passed as structs at every stage."""
    last = x.size - 1
    for k in range(m):
        base = n + k * n
        if exact:
            matvec(Hs[n + k], n, x, 0, tmp, 0, tmp)
            for r in range(n):
                x[base + r] += tmp[r]
        apply_inverse(Minv, n, x, base, tmp)
    acc = x[last]
    if exact and need_div:
        for r in range(n):
            acc += g[r] * x[r]
    x[last] = hg * acc


@nb.njit(cache=True, _nrt=False)
def ros_step(sid, p, z, h, sc, n, m, need_div, K, W, z_new, z_tmp, err, J, j_current, Minv, Mw, Hs, counts):
    """One Rosenbrock(-W) step of size h from z with the scheme ``sc`` (``records.Scheme``: a in
    sc.A, c_ij in sc.C, m_i in sc.b, error weights in sc.e); see the module docstring for the
    arrays."""
    A = sc.A
    C = sc.C
    b = sc.b
    e = sc.e
    inc = sc.increments
    s = b.size
    N = z.size
    gam = sc.gamma
    exact = sc.exact_jacobian
    filtered = sc.filtered
    hg = h * gam
    inv_h = 1.0 / h
    # The iteration matrix from the Jacobian at z's state: J on entry is stale after a rejected
    # step (it belongs to the rejected trial point), current after an accepted one whose F
    # needed the Jacobian (j_current; the driver knows which).
    if not j_current:
        sysk.jac(sid, z[:n], p, J)
        counts[1] += 1
    M = Mw[:n]
    tmp = Mw[n]
    for i in range(n):
        for j in range(n):
            M[i, j] = -J[i, j]
        M[i, i] += 1.0 / hg
    if not invert(M, n, Minv):
        for r in range(N):
            z_new[r] = math.nan
            err[r] = math.inf
        return
    # Scratch: W[s] (the stages use W[0..s-1]) holds the state permutation symmetry; K[s]
    # (free until F(z_new)) holds g = grad tr J.
    sigma = W[s]
    symmetric = state_swap(z, K[0], J, n, sigma)
    g = K[s]
    if exact and (m > 0 or need_div):
        second_derivatives(sid, z, p, n, m, need_div, Hs, g, z_tmp, err, z_new)
    for r in range(N):
        z_tmp[r] = z[r]        # stage 0's argument, which an incremental stage 1 would build on
    for i in range(s):
        # Stage sums stage-outer, component-inner (contiguous axpys, zero coefficients skipped),
        # as in ``erk``.
        if i > 0:
            if inc[i] != 0.0:
                for r in range(N):
                    z_tmp[r] += W[i - 1, r]
            else:
                for r in range(N):
                    z_tmp[r] = z[r]
                for j in range(i):
                    a = A[i, j]
                    if a != 0.0:
                        for r in range(N):
                            z_tmp[r] += a * W[j, r]
            counts[1] += extended_rhs(sid, p, z_tmp, n, m, need_div, K[i], J)
            counts[0] += 1
        for r in range(N):
            W[i, r] = K[i, r]
        for j in range(i):
            a = C[i, j] * inv_h
            if a != 0.0:
                for r in range(N):
                    W[i, r] += a * W[j, r]
        apply_inverse(Minv, n, W[i], 0, tmp)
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
        coupled_solve(n, m, exact, need_div, Minv, tmp, W[i], hg, g, Hs)
    if inc[s] != 0.0:
        for r in range(N):
            z_new[r] = z_tmp[r] + W[s - 1, r]
    else:
        for r in range(N):
            z_new[r] = z[r]
        for j in range(s):
            bj = b[j]
            for r in range(N):
                z_new[r] += bj * W[j, r]
    for r in range(N):
        err[r] = 0.0
    for j in range(s):
        ej = e[j]
        if ej != 0.0:
            for r in range(N):
                err[r] += ej * W[j, r]
    if filtered:
        # Filtered estimate (I - h gamma T)^-1 err (Shampine 1980; Hairer & Wanner 1996, IV.8,
        # as in RADAU5): ROS34PW2's embedded formula is not L-stable (|R_hat(-inf)| = 0.48), so
        # the raw difference overstates the error of the stiff, slaved components (a sticking
        # mass's velocity and its tangent components) by up to h*gamma*|lambda|, although the
        # L-stable solution damps those components in the next step. The filter leaves the
        # non-stiff components as they are (factor 1 + O(h gamma |J|)). Rodas5P's embedded
        # solution is stiffly accurate (L-stable) itself and needs no filter.
        apply_inverse(Minv, n, err, 0, tmp)
        coupled_solve(n, m, exact, need_div, Minv, tmp, err, hg, g, Hs)
        for r in range(N):
            err[r] /= hg
    counts[1] += extended_rhs(sid, p, z_new, n, m, need_div, K[s], J)
    counts[0] += 1


@nb.njit(cache=True, _nrt=False)
def dense_rows(H, s, n, h, z, z_new, W, K):
    """The rows of a Rosenbrock method's continuous extension (the scheme's H, q x s) after a
    step, for the state components: K[1] = (z_new - z)/h and K[1 + r] = D_r/h = sum_j H_rj u_j / h
    (W[j] = u_j), which the scheme's P turns into the interpolant in ``dense.dense_component``.
    Computed only where a step may cross the section (``section_may_cross``), the one place the
    interpolant is read. K[1..q+1] hold stage derivatives nobody reads after the step; K[0] and
    K[s] (F(z), F(z_new)) are left alone."""
    n_dense = H.shape[0]
    if n_dense == 0:
        return
    inv_h = 1.0 / h
    for q in range(n_dense):
        for r in range(n):
            acc = 0.0
            for j in range(s):
                acc += H[q, j] * W[j, r]
            K[2 + q, r] = acc * inv_h
    for r in range(n):
        K[1, r] = (z_new[r] - z[r]) * inv_h
