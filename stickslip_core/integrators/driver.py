"""The one integration loop of every method family: steps, step control, events, sections,
re-orthonormalisation, accumulators.

``advance(problem, track, t0, t1, accumulate)`` integrates the extended system (state, m tangent
vectors, divergence integral) from t0 to t1 with the records of ``records`` (``Problem``: system,
parameters, settings, the schemes; ``Track``: the arrays it updates), whatever the family:
explicit Runge-Kutta (``erk``), Rosenbrock (``rosenbrock``), the per-step switch between the two,
or the exact model's mode steps (``exact``, whose events cut a step and whose transitions are
hooks of this loop). On every accepted step it

* locates crossings of the section ``x[k] = c`` on the dense output (Illinois root finding on
  the interpolant, so each crossing is as accurate as the integrator; a double crossing inside
  one step is caught by sampling where the section coordinate turns back);
* re-orthonormalises the tangent vectors by modified Gram-Schmidt and adds log r_kk to the
  accumulators (QR every step: while a mass sticks the tangent dynamics contract at rates of
  1e2..1e4, and a coarser schedule lets the vectors collapse; Benettin et al. 1980, Shimada &
  Nagashima 1979);
* accumulates the time each friction contact spends stuck (|w| below the stick threshold; in
  stick mode for the exact model).

Step control is ``control``'s (the error norm, PI and predictive factors) and the starting step
is Hairer et al.'s (1993, II.4), both written once here for every family. It is called in
segments by ``orbit.Stepper`` (transient, then blocks of the averaging time), carrying its
controller state in ``cstate``; it never raises and returns a status code.
"""
import math
from collections import namedtuple

import numba as nb
import numpy as np

from ..systems import kernels as sysk
from . import exact as ex
from . import layout as L
from .control import combined_norm, error_norm, paper_factor, pi_factor, predictive_factor
from .dense import dense_component, dense_state, locate, restrict
from .erk import dense_stages, erk_step
from .rosenbrock import dense_rows, ros_step
from .variational import extended_rhs, tangent_rhs

# The step floor: no step below 4 ulp of t, nor below _H_TINY at t = 0 (where eps |t| vanishes:
# repeated rejections would otherwise shrink h to zero and loop until max_steps).
_EPS_T = 4.0 * 2.220446049250313e-16
_H_TINY = 1e-300

_Work = namedtuple("_Work", "K Psub z_new z_tmp z_ev err J W Minv Mw Hs w counts mode hit th_c")


@nb.njit(cache=True, _nrt=False, inline="always")
def euler_probe(z, K0, n, rtol, atol, hmax, work):
    """First half of the starting step of Hairer et al. (1993, II.4), from the state part:
    returns (h0, d1), h0 = 0.01 |x| / |f| (norms weighted as the error norm's state part),
    and sets work[:n] = z + h0 f, where the caller evaluates f1 for ``starting_step``.
    h0 <= 0 when |x| or |f| is not finite (no probe to make)."""
    d0 = 0.0
    d1 = 0.0
    for i in range(n):
        sc = atol + rtol * abs(z[i])
        d0 += (z[i] / sc) ** 2
        d1 += (K0[i] / sc) ** 2
    d0 = math.sqrt(d0 / n)
    d1 = math.sqrt(d1 / n)
    if not (math.isfinite(d0) and math.isfinite(d1)):
        return -1.0, d1
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, hmax)
    for i in range(n):
        work[i] = z[i] + h0 * K0[i]
    return h0, d1


@nb.njit(cache=True, _nrt=False, inline="always")
def starting_step(z, K0, f1, h0, d1, n, q, rtol, atol, hmax):
    """Second half (Hairer et al. 1993, II.4): d2 = |f1 - f| / h0 estimates the second
    derivative, and h = min(100 h0, (0.01 / max(d1, d2))^(1/q), hmax)."""
    d2 = 0.0
    for i in range(n):
        sc = atol + rtol * abs(z[i])
        d2 += ((f1[i] - K0[i]) / sc) ** 2
    d2 = math.sqrt(d2 / n) / h0
    if not math.isfinite(d2):
        return h0
    if max(d1, d2) <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / q)
    return min(100.0 * h0, h1, hmax)


@nb.njit(cache=True, _nrt=False)
def _field(sid, p, mode, x, out):
    """out = f(x), the state's field: the system's, or the exact model's in its mode."""
    if sid == sysk.STICKSLIP_EXACT:
        ex.mode_field(p, mode, x, out)
    else:
        sysk.rhs(sid, x, p, out)


@nb.njit(cache=True, _nrt=False)
def _initial_step(sid, p, mode, z, K0, n, q, rtol, atol, hmax, work, f1):
    """Starting step of Hairer et al. (1993, II.4) from the state part."""
    h0, d1 = euler_probe(z, K0, n, rtol, atol, hmax, work)
    if not h0 > 0.0:
        # f(x0) (or x0) is not finite in float64: any positive step will do, the first step
        # is then non-finite and the driver's rejections end the run with status nonfinite.
        return min(1e-6, hmax)
    _field(sid, p, mode, work[:n], f1)
    return starting_step(z, K0, f1, h0, d1, n, q, rtol, atol, hmax)


@nb.njit(cache=True, _nrt=False)
def _record(theta, t, h, z0, z1, K, s, P, n, poinc, stats):
    stats[L.N_CROSSINGS] += 1
    j = stats[L.N_STORED]
    if j < poinc.shape[0]:
        poinc[j, 0] = t + theta * h
        dense_state(theta, h, z0, z1, K, s, P, n, poinc[j, 1:])
        stats[L.N_STORED] = j + 1


@nb.njit(cache=True, _nrt=False)
def _wanted(ga, gb, direction):
    if direction == L.DIR_DOWN:
        return ga > 0.0 and gb <= 0.0
    if direction == L.DIR_UP:
        return ga < 0.0 and gb >= 0.0
    return (ga > 0.0 and gb <= 0.0) or (ga < 0.0 and gb >= 0.0)


@nb.njit(cache=True, _nrt=False)
def _turning_point(g0, g1, d0, d1):
    """theta in (0, 1) where the cubic Hermite fit through (g0, d0), (g1, d1) is stationary
    (d0 * d1 < 0 guarantees one root of its derivative in the interval)."""
    # g'(theta) = a theta^2 + b theta + d0 with the Hermite basis derivatives
    a = 6.0 * (g0 - g1) + 3.0 * (d0 + d1)
    b = 6.0 * (g1 - g0) - 4.0 * d0 - 2.0 * d1
    lo, hi = 0.0, 1.0
    for _ in range(60):   # bisection on the sign change of g' (robust for any a, b)
        mid = 0.5 * (lo + hi)
        if (a * mid * mid + b * mid + d0) * d0 > 0.0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@nb.njit(cache=True, _nrt=False)
def section_may_cross(k, c, z0, z1, K, s):
    """Whether the step may cross x[k] = c: a sign change of x[k] - c at its ends, or x[k]
    turning back inside it (the cases in which ``_sections`` reads the interpolant)."""
    g0 = z0[k] - c
    g1 = z1[k] - c
    return g0 * g1 <= 0.0 or K[0, k] * K[s, k] < 0.0


@nb.njit(cache=True, _nrt=False)
def _sections(k, c, direction, t, h, z0, z1, K, s, P, n, poinc, stats):
    g0 = z0[k] - c
    g1 = z1[k] - c
    if g0 * g1 > 0.0 and K[0, k] * K[s, k] < 0.0:
        # The coordinate turns back inside the step, so it may cross c twice: split the step
        # at the turning point, estimated from the cubic Hermite fit of g (end values and
        # slopes), and test both halves on the interpolant.
        tm = _turning_point(g0, g1, h * K[0, k], h * K[s, k])
        gm = dense_component(k, tm, h, z0, z1, K, s, P) - c
        if gm * g0 < 0.0:
            if _wanted(g0, gm, direction):
                _record(locate(k, c, 0.0, tm, g0, gm, h, z0, z1, K, s, P), t, h, z0, z1, K, s, P, n, poinc, stats)
            if _wanted(gm, g1, direction):
                _record(locate(k, c, tm, 1.0, gm, g1, h, z0, z1, K, s, P), t, h, z0, z1, K, s, P, n, poinc, stats)
        return
    if _wanted(g0, g1, direction):
        theta = 1.0 if g1 == 0.0 else locate(k, c, 0.0, 1.0, g0, g1, h, z0, z1, K, s, P)
        _record(theta, t, h, z0, z1, K, s, P, n, poinc, stats)


# Per-step stiffness switch (as LSODA switches between Adams and BDF, Petzold 1983; the explicit
# side's test is Hairer's in DOPRI5, Hairer & Wanner 1996, IV.2): after SWITCH_AFTER consecutive
# accepted steps that call for it, an explicit run moves to the Rosenbrock method where h |lambda|
# exceeds TO_STIFF, and a Rosenbrock run moves back where h rho(J) stays below TO_EXPLICIT, a step
# the explicit method takes stably at a fraction of the cost. TO_STIFF is below DP5's real
# stability bound (3.3): where a mass creeps DP5 otherwise runs held at its stability limit while
# Rosenbrock steps are several times longer (docs/stiff.md measures both thresholds' cost).
TO_STIFF = 2.0
TO_EXPLICIT = 1.5
SWITCH_AFTER = 3


@nb.njit(cache=True, _nrt=False)
def _stiffness_switch(family, h, z_new, y_s, K, s, J, n, cstate):
    """The family of the next step. Explicit: h |lambda| ~ h |F(z_new) - F(y_s)| / |z_new - y_s|
    from the last two stages, both at t + h (y_s the last stage's argument: DP5's c_6 = c_7 =
    1). Rosenbrock: h times the infinity norm of J (an upper bound of its spectral radius; J is
    the Jacobian at z_new or z). Counts consecutive calls in cstate."""
    if family == L.FAMILY_ERK:
        num = 0.0
        den = 0.0
        for r in range(n):
            d = K[s, r] - K[s - 1, r]
            num += d * d
            d = z_new[r] - y_s[r]
            den += d * d
        want = den > 0.0 and h * math.sqrt(num / den) > TO_STIFF
    else:
        rho = 0.0
        for i in range(n):
            row = 0.0
            for j in range(n):
                row += abs(J[i, j])
            rho = max(rho, row)
        want = h * rho < TO_EXPLICIT
    if not want:
        cstate[L.C_SWITCH_COUNT] = 0.0
        return family
    cstate[L.C_SWITCH_COUNT] += 1.0
    if cstate[L.C_SWITCH_COUNT] < SWITCH_AFTER:
        return family
    cstate[L.C_SWITCH_COUNT] = 0.0
    return L.FAMILY_ROSENBROCK if family == L.FAMILY_ERK else L.FAMILY_ERK


@nb.njit(cache=True, _nrt=False)
def start_status(z, n, escape):
    """Status of a start state: ESCAPED beyond the escape bound, NONFINITE if not finite, else
    OK (checked before the first step, so that no kernel steps from where it has escaped)."""
    big = 0.0
    for r in range(n):
        big = max(big, abs(z[r]))
    if big <= escape:
        return L.OK
    return L.ESCAPED if big > escape else L.NONFINITE


@nb.njit(cache=True, _nrt=False)
def orthonormalise(z, n, m, acc, accumulate):
    """Modified Gram-Schmidt on the tangent vectors in z; adds log r_kk to acc[ACC_LOG0 + k].
    Returns False if a vector has collapsed to zero or is not finite."""
    for k in range(m):
        bk = n + k * n
        for j in range(k):
            bj = n + j * n
            d = 0.0
            for i in range(n):
                d += z[bj + i] * z[bk + i]
            for i in range(n):
                z[bk + i] -= d * z[bj + i]
        r = 0.0
        for i in range(n):
            r += z[bk + i] * z[bk + i]
        r = math.sqrt(r)
        if not (r > 0.0 and math.isfinite(r)):
            return False
        if accumulate:
            acc[L.ACC_LOG0 + k] += math.log(r)
        for i in range(n):
            z[bk + i] /= r
    return True


@nb.njit(cache=True, _nrt=False)
def _cut_step(p, mode, th, t, h, z, z_new, K, s, P, N, n, sections, sec_k, sec_c, sec_dir, wk, poinc, stats):
    """The exact model's step cut at its event theta = th: the state there (wk.z_ev, wk.hit),
    and the sections of the cut step on the interpolant restricted to [0, th] (with the slope at
    the cut in row s + 1, for the turning test)."""
    ex.event_state(p, mode, th, wk.th_c, h, z, z_new, K, s, P, N, wk.z_ev, wk.hit)
    if sections:
        restrict(P, th, s, wk.Psub)
        ex.mode_field(p, mode, wk.z_ev[:n], K[s + 1, :n])
        _sections(sec_k, sec_c, sec_dir, t, th * h, z, wk.z_ev, K, s + 1, wk.Psub, n, poinc, stats)


@nb.njit(cache=True)
def advance(problem, track, t0, t1, accumulate):
    """Integrate track.z from t0 to t1 as ``problem`` says (``records``); returns (status, t
    reached). accumulate: whether this segment counts (sections, logs, stick times,
    divergence). Allocates the work arrays once per call and runs ``_loop`` on them."""
    n = track.poinc.shape[1] - 1
    m = problem.icfg[L.N_TANGENT]
    a, b = problem.explicit, problem.stiff
    s = max(a.b.size, b.b.size)
    N = track.z.size
    rows = max(s + 2, a.P.shape[0], b.P.shape[0])      # P's rows beyond s + 1: extra dense stages
    wk = _Work(np.zeros((rows, N)), np.zeros((s + 2, max(a.P.shape[1], 1))), np.empty(N), np.empty(N),
               np.empty(N), np.empty(N), np.zeros((n, n)),
               np.empty((s + 1, N)),           # stage arguments (ERK), increments u_i (Rosenbrock)
               np.empty((n, n)), np.empty((n + 1, n)),      # the inverse iteration matrix, a solve's
               np.empty((n + max(m, 1), n, n)),            # scratch, Rosenbrock second derivatives
               np.empty(L.MAX_CONTACTS), np.zeros(2, dtype=np.int64),
               np.zeros(ex.N_CONTACTS, dtype=np.int64), np.zeros(ex.N_CONTACTS, dtype=np.bool_),
               np.empty(ex.N_CONTACTS))
    return _loop(problem, track, wk, float(t0), float(t1), bool(accumulate))


@nb.njit(cache=True, _nrt=False)
def _loop(pb, tr, wk, t0, t1, accumulate):
    """The loop of ``advance`` on its work arrays. Compiled without numba's reference counting
    (``_nrt=False``), as is everything it calls: it allocates nothing, and the atomic reference
    count updates at every call and array view would cost a sizeable share of a step."""
    sid, p, cfg, icfg = pb.sid, pb.p, pb.cfg, pb.icfg
    z, acc, poinc, stats, cstate = tr.z, tr.acc, tr.poinc, tr.stats, tr.cstate
    K, z_new, z_tmp, err, J, W = wk.K, wk.z_new, wk.z_tmp, wk.err, wk.J, wk.W
    counts, mode = wk.counts, wk.mode
    n = poinc.shape[1] - 1
    m = icfg[L.N_TANGENT]
    family = icfg[L.FAMILY]
    exact = family == L.FAMILY_EXACT
    ctrl = icfg[L.CONTROLLER]
    need_div = icfg[L.NEED_DIVERGENCE] != 0
    sec_k = icfg[L.SECTION_INDEX]
    sec_dir = icfg[L.SECTION_DIRECTION]
    sec_c = cfg[L.SECTION_VALUE]
    tan_err = icfg[L.TANGENT_IN_ERROR] != 0
    rtol = cfg[L.RTOL]
    atol = cfg[L.ATOL]
    rtol_t = cfg[L.TANGENT_RTOL] if cfg[L.TANGENT_RTOL] > 0.0 else rtol
    hmax = cfg[L.H_MAX]
    stick_thr = cfg[L.STICK_THRESHOLD]
    escape = cfg[L.ESCAPE_NORM]
    switching = icfg[L.SWITCHING] != 0
    mono = icfg[L.MONODROMY] != 0
    if switching and cstate[L.C_FAMILY] > 0.0:
        family = int(cstate[L.C_FAMILY]) - 1
    # the explicit scheme (the exact model's DP5) and the Rosenbrock one; the same unless switching
    sa, sb = pb.explicit, pb.stiff
    s = sa.b.size
    N = z.size
    two_estimates = family == L.FAMILY_ERK and sa.e.size > s + 1
    live = m                      # tangent vectors alive (the exact model's collapse below m)

    z[N - 1] = 0.0
    start = start_status(z, n, escape)
    if start != L.OK:
        return start, t0
    status = L.OK
    if exact:
        live = ex.begin(p, z, n, m, mode, accumulate, acc, mono, err[:n])
        if live > 0 and not (mono or orthonormalise(z, n, live, acc, accumulate)):
            status = L.NONFINITE
        ex.mode_derivative(p, mode, z, n, m, K[0], J)
        counts[1] += 1
    else:
        counts[1] += extended_rhs(sid, p, z, n, m, need_div, K[0], J)
    counts[0] += 1
    # J = J(z) after every evaluation of F at z when F needs the Jacobian; a rejected step leaves
    # it at the rejected trial point (the Rosenbrock step then evaluates it again)
    j_fresh = m > 0 or need_div
    j_current = j_fresh
    if ctrl == L.CTRL_FIXED:
        h = cfg[L.H_FIXED]
    else:
        h = cstate[L.C_H]
        if not h > 0.0:
            h = cfg[L.H_INIT]
            if not h > 0.0:
                h = _initial_step(sid, p, mode, z, K[0], n, sa.q, rtol, atol, hmax, z_tmp, err[:n])
                counts[0] += 1
    err_old = cstate[L.C_ERR_OLD] if cstate[L.C_ERR_OLD] > 0.0 else 1e-4
    h_acc = cstate[L.C_H_ACC]            # the last accepted step (0: none of this family or mode yet)
    err_acc = cstate[L.C_ERR_ACC]
    t = t0
    last_nonfinite = False
    while t < t1 and status == L.OK:
        if stats[L.N_STEPS] >= icfg[L.MAX_STEPS]:
            status = L.MAX_STEPS_REACHED
            break
        # With every contact stuck the exact model's field is linear (y' = v0, v' = 0): DP5 and
        # its dense output are exact, the holding forces cubics of t and the sections crossings
        # of linear functions, all found exactly on a step of any length, so h_max (which exists
        # to resolve sections and stick times) is not applied in that mode.
        all_stuck = exact and ex.n_stuck(mode) == ex.N_CONTACTS
        if not all_stuck:
            h = min(h, hmax)
        final = h >= t1 - t
        h_try = t1 - t if final else h
        if h_try < max(cfg[L.H_MIN], _EPS_T * abs(t), _H_TINY) and not final:
            status = L.NONFINITE if last_nonfinite else L.STEP_UNDERFLOW
            break
        n_ctl = n * (1 + live) if tan_err else n

        # (the scheme's fields are read per family: a whole Scheme chosen by a branch would be
        # an aggregate carried around the loop)
        if family == L.FAMILY_ERK:
            erk_step(sid, p, z, h_try, sa.A, sa.b, sa.e, n, m, need_div, K, z_new, W, err, J, counts)
            s, Ps, qs = sa.b.size, sa.P, sa.q
        elif family == L.FAMILY_ROSENBROCK:
            ros_step(sid, p, z, h_try, sb, n, m, need_div, K, W, z_new, z_tmp, err, J, j_current, wk.Minv, wk.Mw,
                     wk.Hs, counts)
            stats[L.N_DECOMP] += 1
            s, Ps, qs = sb.b.size, sb.P, sb.q
        else:
            ex.mode_step(p, mode, z, h_try, sa.A, sa.b, sa.e, n, m, K, z_new, W, err, J)
            s, Ps, qs = sa.b.size, sa.P, sa.q
            counts[0] += s
            counts[1] += s
        stats[L.N_STEPS] += 1

        finite = True
        for r in range(n_ctl):
            if not math.isfinite(z_new[r]):
                finite = False
                break
        if ctrl == L.CTRL_FIXED:
            accepted = finite
            fac = 1.0
        elif ctrl == L.CTRL_PAPER:
            incr = 0.0
            for r in range(n):
                incr = max(incr, abs(z_new[r] - z[r]))
            accepted = finite and incr < rtol
            fac = paper_factor(incr, rtol) if finite else 0.1
        else:
            en = error_norm(err, z, z_new, n_ctl, rtol, atol, n, rtol_t) if finite else math.inf
            if two_estimates and finite:
                en = combined_norm(en, error_norm(W[0], z, z_new, n_ctl, rtol, atol, n, rtol_t))
            finite = finite and math.isfinite(en)
            accepted = finite and en <= 1.0
            fac = pi_factor(en, err_old, qs, accepted) if finite else 0.1
            if accepted:
                if h_acc > 0.0:
                    fac = min(fac, predictive_factor(en, err_acc, h_try, h_acc, qs))
                h_acc = h_try
                err_acc = max(en, 1e-2)
                err_old = max(en, 1e-4)
        j_current = accepted and j_fresh
        if not accepted:
            last_nonfinite = not finite
            stats[L.N_REJECTED] += 1
            if ctrl == L.CTRL_FIXED:
                status = L.NONFINITE
                break
            h = h_try * fac
            continue
        last_nonfinite = False

        # The exact model's earliest transition inside the step cuts it there.
        th = ex.earliest_event(p, mode, h_try, z, z_new, K, s, Ps, wk.z_ev[:n], wk.th_c) if exact else ex.NO_EVENT
        if th <= 1.0:
            dt = th * h_try
            _cut_step(p, mode, th, t, h_try, z, z_new, K, s, Ps, N, n, sec_k >= 0 and accumulate, sec_k, sec_c,
                      sec_dir, wk, poinc, stats)
            t_next = t1 if (final and th == 1.0) else t + dt
        else:
            dt = h_try
            # the cheap test first: the interpolant is read only on a step that may cross
            if sec_k >= 0 and accumulate and section_may_cross(sec_k, sec_c, z, z_new, K, s):
                if family == L.FAMILY_ROSENBROCK:
                    dense_rows(sb.H, s, n, h_try, z, z_new, W, K)
                elif Ps.shape[0] > s + 1:
                    dense_stages(sid, p, z, h_try, sa.A, s, Ps.shape[0], n, m, need_div, K, z_tmp, wk.Minv, counts)
                _sections(sec_k, sec_c, sec_dir, t, h_try, z, z_new, K, s, Ps, n, poinc, stats)
            t_next = t1 if final else t + h_try
        if accumulate:
            if exact:
                ex.add_stick_time(mode, dt, acc)
            else:
                nc = sysk.slip_velocities(sid, z_new, p, wk.w)
                for i in range(nc):
                    if abs(wk.w[i]) < stick_thr:
                        acc[L.ACC_STICK0 + i] += dt
            acc[L.ACC_TIME] += dt
        t = t_next
        if switching:
            # W[s - 1]: the explicit step's last stage argument (unused on the Rosenbrock side)
            family_next = _stiffness_switch(family, h_try, z_new, W[s - 1], K, s, J, n, cstate)
            if family_next != family:
                family = family_next
                h_acc = 0.0      # the other method's error constants: no trend to extrapolate
        if th <= 1.0:
            for r in range(N):
                z[r] = wk.z_ev[r]
        else:
            for r in range(N):
                z[r] = z_new[r]
                K[0, r] = K[s, r]
        big = 0.0
        for r in range(n):
            big = max(big, abs(z[r]))
        if big > escape:
            status = L.ESCAPED
            break
        released = False
        if th <= 1.0:
            live, released = ex.transition(p, z, n, m, mode, wk.hit, live, accumulate, acc, stats, mono, err[:n])
            if live > 0 and not (mono or orthonormalise(z, n, live, acc, accumulate)):
                status = L.NONFINITE
                break
            ex.mode_derivative(p, mode, z, n, m, K[0], J)     # FSAL is broken by the new mode
            counts[0] += 1
            counts[1] += 1
            h_acc = 0.0                                 # and the error's trend with it
            if all_stuck and ex.n_stuck(mode) < ex.N_CONTACTS:
                h_try = min(h_try, hmax)                # released: back under h_max (below)
        elif live > 0:
            if not (mono or orthonormalise(z, n, live, acc, accumulate)):
                status = L.NONFINITE
                break
            tangent_rhs(J, z, n, m, K[0])      # J is the Jacobian at z (last evaluation)
        if ctrl != L.CTRL_FIXED:
            h = h_try * fac if not final else max(h, h_try * fac)
        if released:
            # The step the stuck mode grew to is no guide to the slip that starts at rest
            # relative to the belt and accelerates away: a fresh starting step in the new mode
            # (one evaluation) instead of the rejections that would follow.
            h = min(h, _initial_step(sid, p, mode, z, K[0], n, sa.q, rtol, atol, hmax, z_tmp, err[:n]))
            counts[0] += 1
    if accumulate:
        acc[L.ACC_TRACE] += z[N - 1]
        for j in range(live, m):
            acc[L.ACC_LOG0 + j] = -math.inf
    cstate[L.C_H] = h
    cstate[L.C_ERR_OLD] = err_old
    cstate[L.C_H_ACC] = h_acc
    cstate[L.C_ERR_ACC] = err_acc
    if switching:
        cstate[L.C_FAMILY] = family + 1
    stats[L.N_RHS] += counts[0]
    stats[L.N_JAC] += counts[1]
    return status, t
