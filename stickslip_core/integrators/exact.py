"""Event-driven integration of the exact (Filippov) stick-slip model with Lyapunov exponents
through saltation matrices.

``driver.advance`` integrates it (icfg[FAMILY] = FAMILY_EXACT, the DP5 scheme): the one loop of
every method family, with the same records, layout and status codes (z = (x, m tangent
vectors, tau)). This module holds what is the exact model's own, the hooks that loop calls:
the mode field and step (``mode_rhs``, ``mode_step``), the events (``earliest_event``,
``event_state``) and the transitions with their saltation matrices (``begin``,
``transition``). The system is ``systems.stickslip_exact``; its state never leaves the mode it
is in except at an event, so the integration is

1. **Modes.** Each contact is stuck (``STICK``) or slips on a branch +1 / -1. The mode at the
   start of a call is read off the state (w_i != 0: the branch sgn w_i; w_i == 0 exactly: stuck
   if |F_i| <= limit_i, else the branch sgn F_i), so nothing but z needs to be carried between
   calls. Within a mode the vector field is smooth and is integrated by Dormand-Prince 5(4)
   (``tableaus.DP5``) with the PI controller of ``control`` and the tangent vectors inside the
   error norm, in ``driver``'s loop.
2. **Events** are located on the dense output of every accepted step (root finding on the
   interpolant, the approach of Hairer et al. 1993, II.6, and of Olejnik & Awrejcewicz's
   stick-slip computations, Nonlinear Dyn. 73, 2013): a slipping contact reaches w_i = 0
   (``dense.locate`` on the velocity component); a stuck contact's holding force reaches its
   limit (Illinois iteration on lim_i - |F_i(x(theta))|, which is not a state component). When
   the event function turns back inside a step (both end values on the safe side, end
   slopes of opposite sign), a golden-section probe of the interpolant finds the dip: the
   grazing double crossing that a sign test on the step ends misses. The step is cut at the
   earliest event: the state there comes from the interpolant, sections and stick times are
   taken on the cut step, and the next step starts in the new mode. A mass that passes
   through w = 0 and comes back is therefore caught by the next step's search.
3. **Pitfalls handled.** A release is tangential (the slip acceleration is exactly zero at
   |F_i| = limit_i): the release state is the bracket end *past* the threshold
   (|F_i| > limit_i strictly, so the slip acceleration is strictly outward and the new slip
   mode cannot re-stick at once). A slipping contact starting on w_i = 0 (just released or
   just passed through) is not taken to arrive at theta = 0. A ``settle`` pass after every
   event (and at the start of a call) applies any transition that is already due, so events
   that coincide (the symmetric Fig. 3 release) are all applied at the same instant.
4. **Tangent space and saltation matrices** (Mueller 1995, Chaos Solitons Fractals 5, 1671;
   Leine & Nijmeijer 2004, ch. 7; Dieci & Lopez 2011, Math. Comput. Simul. 81, 932). With
   event function g(x) = w_i, normal n = e_{v_i}, the jump of the tangent vectors is
   ``S = I + (f+ - f-) n^T / (n . f-)``; f+ - f- has only the v_i component here, so
      - passing through w_i = 0: v_i's perturbation is multiplied by a+/a- (the slip
        accelerations on the new and old branch, both of one sign), log|det S| = log|a+/a-|;
      - sticking: S = I - e_{v_i} e_{v_i}^T, the stuck mass's velocity perturbation is zeroed
        and stays zero (the stuck velocity row of the mode's Jacobian is zero): det S = 0;
      - release: the two fields agree at the release point, S = I.
   A stuck contact's projection makes the tangent map singular: the reachable tangent space
   has dimension d = 4 - (number of stuck contacts). When more than d tangent vectors are
   alive, the trailing ones (after projection they are linearly dependent on the first d, so
   QR would give r_kk = 0 for them) are set to zero and marked dead: their log sum is -inf
   exactly, never a round-off residue like log(1e-17). While averaging (``accumulate``) a
   dead vector stays dead and adds -inf to its accumulator in every later segment (the rank of
   the tangent map never grows back). During a transient (not accumulating) a collapsed
   direction is revived at the next release with the released velocity direction, which is
   orthogonal to every live vector (they all have a zero component there), so the exponents
   describe the attractor and not a stick that only occurred during the transient. QR by
   modified Gram-Schmidt every step on the live vectors (``variational.orthonormalise``).
5. **Divergence.** tau integrates tr J_mode (the trace of the mode's Jacobian, i.e. of the
   Jacobian on the reduced tangent space: a stuck velocity contributes 0, not the -eps-sized
   spike of the smoothed law) and adds log|det S| at every event: log|a+/a-| at a pass-through,
   log 0 = -inf at a stick onset, and -inf at the start of a call made while a contact is
   stuck. ``divergence_mean`` is therefore (1/T) log|det Phi(T)| of the Filippov flow, and for
   m = n the identity sum(exponents) == divergence_mean holds exactly as a statement about
   det Phi: finite, and including the saltation terms, on a window in which no mass sticks;
   -inf on both sides as soon as a mass sticks in the window (the phase volume collapses in
   finite time), with exactly n - d_min exponents equal to -inf (d_min the smallest mode
   dimension visited). Between collapses the finite exponents have no trace formula (a
   projection followed by a flow is not volume-like in the surviving subspace), which is why
   the identity is stated on det Phi and not on the finite part.

No hook raises; ``max_steps`` bounds the loop.
"""
import math

import numba as nb

from ..systems import stickslip_exact as sx
from . import layout as L
from .dense import dense_component, dense_state, locate
from .erk import begin_step, end_step, scatter_stage, stage_argument
from .variational import tangent_rhs

_GOLD = 0.3819660112501051          # 2 - golden ratio
NO_EVENT = 2.0                      # theta of "no event in this step" (events lie in (0, 1])
N_CONTACTS = sx.N_CONTACTS
N_STATE = 4                         # (y1, y1dot, y2, y2dot)
_KIND_SLIP, _KIND_STICK = 0, 1


@nb.njit(cache=True, _nrt=False, inline="always")
def mode_rhs(p, mode, z, n, m, out, J):
    """out = F_mode(z) for the extended state; J = J_mode(x) on exit. Inlined into the step,
    as are the model's rhs, jac, holding_force and slip_acceleration (calls between compiled
    functions pass every array as a struct), at the price of a longer first compilation."""
    sx.rhs(z[:n], p, mode, out[:n])
    tr = sx.jac(z[:n], p, mode, J)
    tangent_rhs(J, z, n, m, out)
    out[out.size - 1] = tr


@nb.njit(cache=True, _nrt=False)
def mode_derivative(p, mode, z, n, m, out, J):
    """``mode_rhs`` as a call, for the loop's uses outside the step (kept out of its body)."""
    mode_rhs(p, mode, z, n, m, out, J)


@nb.njit(cache=True, _nrt=False)
def mode_step(p, mode, z, h, A, b, e, n, m, K, z_new, Z, err, J):
    """One explicit RK step of the mode's field, with ``erk.erk_step``'s conventions and its
    sums (K[0] = F(z) on entry; K[s] = F(z_new), J = J(z_new), err = h sum e_j K_j on exit;
    Z[1..s-1] the stage arguments)."""
    s = b.size
    N = z.size
    begin_step(z, s, N, Z, z_new, err, err, False)
    for j in range(s):
        if j + 1 < s:
            stage_argument(h, A, K, j, Z, N)
            mode_rhs(p, mode, Z[j + 1], n, m, K[j + 1], J)
        scatter_stage(h, A, b, e, K, j, s, Z, z_new, err, err, False, N)
    mode_rhs(p, mode, z_new, n, m, K[s], J)
    end_step(h, e, K, s, err, err, False, N)


# ----------------------------------------------------------------------------- event functions

@nb.njit(cache=True, _nrt=False)
def _g(kind, i, sigma, theta, h, z0, z1, K, s, P, p, xw):
    """Event function of contact i on the interpolant at theta, positive while no event is due:
    sigma w_i for a contact slipping on branch sigma, limit_i - |F_i| for a stuck one."""
    if kind == _KIND_SLIP:
        return sigma * (dense_component(sx.velocity_index(i), theta, h, z0, z1, K, s, P) - p[sx.V0])
    dense_state(theta, h, z0, z1, K, s, P, N_STATE, xw)
    return sx.static_limit(i, p) - abs(sx.holding_force(i, xw, p))


@nb.njit(cache=True, _nrt=False)
def _probe(kind, i, sigma, want_positive, h, z0, z1, K, s, P, p, xw):
    """Golden-section search of the interpolated event function on [0, 1] for its maximum
    (want_positive) or minimum, stopping at the first point of the wanted strict sign.
    Returns that theta, or the best point found (then without the wanted sign)."""
    sg = 1.0 if want_positive else -1.0
    a = 0.0
    b = 1.0
    c = a + _GOLD * (b - a)
    d = b - _GOLD * (b - a)
    gc = sg * _g(kind, i, sigma, c, h, z0, z1, K, s, P, p, xw)
    gd = sg * _g(kind, i, sigma, d, h, z0, z1, K, s, P, p, xw)
    for _ in range(60):
        if gc > 0.0:
            return c
        if gd > 0.0:
            return d
        if gc >= gd:
            b = d
            d = c
            gd = gc
            c = a + _GOLD * (b - a)
            gc = sg * _g(kind, i, sigma, c, h, z0, z1, K, s, P, p, xw)
        else:
            a = c
            c = d
            gc = gd
            d = b - _GOLD * (b - a)
            gd = sg * _g(kind, i, sigma, d, h, z0, z1, K, s, P, p, xw)
    return c if gc >= gd else d


@nb.njit(cache=True, _nrt=False)
def _release_root(i, ta, tb, ga, gb, h, z0, z1, K, s, P, p, xw):
    """Root of limit_i - |F_i(x(theta))| in [ta, tb] (ga > 0 > gb) by the Illinois method,
    kept bracketed; returns the bracket end past the threshold (|F_i| > limit_i strictly),
    so that the slip which starts there accelerates away from the belt speed."""
    side = 0
    for _ in range(200):
        if tb - ta <= 1e-15:
            break
        tr = (ta * gb - tb * ga) / (gb - ga)
        if not (ta < tr < tb):
            tr = 0.5 * (ta + tb)
        gr = _g(_KIND_STICK, i, 0.0, tr, h, z0, z1, K, s, P, p, xw)
        if gr > 0.0:
            ta, ga = tr, gr
            if side == 1:
                gb *= 0.5
            side = 1
        else:
            tb, gb = tr, gr
            if side == -1:
                ga *= 0.5
            side = -1
    return tb


@nb.njit(cache=True, _nrt=False)
def _slip_event(i, sigma, h, z0, z1, K, s, P, p, xw):
    """Earliest theta in (0, 1] at which contact i, slipping on branch sigma, reaches w_i = 0."""
    k = sx.velocity_index(i)
    v0 = p[sx.V0]
    g0 = sigma * (z0[k] - v0)
    g1 = sigma * (z1[k] - v0)
    if g1 < 0.0 or (g1 == 0.0 and g0 > 0.0):
        if g1 == 0.0:
            return 1.0
        ta = 0.0
        if not g0 > 0.0:
            # Starting on w = 0 (just released or passed through): the contact must first
            # leave the surface; the root sought is its return, not theta = 0.
            ta = _probe(_KIND_SLIP, i, sigma, True, h, z0, z1, K, s, P, p, xw)
            if not _g(_KIND_SLIP, i, sigma, ta, h, z0, z1, K, s, P, p, xw) > 0.0:
                return ta
        ga = dense_component(k, ta, h, z0, z1, K, s, P) - v0
        return locate(k, v0, ta, 1.0, ga, z1[k] - v0, h, z0, z1, K, s, P)
    if g0 > 0.0 and g1 > 0.0 and sigma * K[0, k] < 0.0 and sigma * K[s, k] > 0.0:
        # w turns back inside the step: probe the dip (a grazing double crossing).
        tn = _probe(_KIND_SLIP, i, sigma, False, h, z0, z1, K, s, P, p, xw)
        gn = dense_component(k, tn, h, z0, z1, K, s, P) - v0
        if sigma * gn < 0.0:
            return locate(k, v0, 0.0, tn, z0[k] - v0, gn, h, z0, z1, K, s, P)
        if gn == 0.0:
            return tn
    return NO_EVENT


@nb.njit(cache=True, _nrt=False)
def _stick_event(i, h, z0, z1, K, s, P, p, xw):
    """Earliest theta in (0, 1] at which stuck contact i's holding force reaches its limit."""
    lim = sx.static_limit(i, p)
    f0 = sx.holding_force(i, z0[:N_STATE], p)
    f1 = sx.holding_force(i, z1[:N_STATE], p)
    g0 = lim - abs(f0)
    g1 = lim - abs(f1)
    if g1 < 0.0:
        ta = 0.0
        ga = g0
        if not g0 > 0.0:
            ta = _probe(_KIND_STICK, i, 0.0, True, h, z0, z1, K, s, P, p, xw)
            ga = _g(_KIND_STICK, i, 0.0, ta, h, z0, z1, K, s, P, p, xw)
            if not ga > 0.0:
                ta = 0.0
                ga = 1e-300
        return _release_root(i, ta, 1.0, ga, g1, h, z0, z1, K, s, P, p, xw)
    if g0 > 0.0 and g1 > 0.0:
        d0 = -math.copysign(1.0, f0) * sx.holding_force_rate(i, z0[:N_STATE], K[0, :N_STATE], p)
        d1 = -math.copysign(1.0, f1) * sx.holding_force_rate(i, z1[:N_STATE], K[s, :N_STATE], p)
        if d0 < 0.0 and d1 > 0.0:
            tn = _probe(_KIND_STICK, i, 0.0, False, h, z0, z1, K, s, P, p, xw)
            gn = _g(_KIND_STICK, i, 0.0, tn, h, z0, z1, K, s, P, p, xw)
            if gn < 0.0:
                return _release_root(i, 0.0, tn, g0, gn, h, z0, z1, K, s, P, p, xw)
    return NO_EVENT


# ----------------------------------------------------------------------------- transitions

@nb.njit(cache=True, _nrt=False, inline="always")
def n_stuck(mode):
    c = 0
    for i in range(mode.size):
        if mode[i] == sx.STICK:
            c += 1
    return c


@nb.njit(cache=True, _nrt=False)
def _project_stuck(i, z, n, m, mode, live, accumulate, acc, mono):
    """Saltation of a stick onset of contact i, S = I - e_v e_v^T: zero the stuck velocity's
    component of every tangent vector; the phase volume collapses (tau = -inf). Tangent
    vectors beyond the reachable dimension d die: zeroed, and -inf logged while averaging.
    Returns the new number of live vectors. ``mono`` (the monodromy): no vector dies, the
    projected vectors stay the columns of the fundamental matrix S Phi."""
    k = sx.velocity_index(i)
    for j in range(m):
        z[n + j * n + k] = 0.0
    z[z.size - 1] = -math.inf
    d = n - n_stuck(mode)
    if live > d and not mono:
        for j in range(d, live):
            for r in range(n):
                z[n + j * n + r] = 0.0
            if accumulate:
                acc[L.ACC_LOG0 + j] = -math.inf
        live = d
    return live


@nb.njit(cache=True, _nrt=False)
def _arrive(i, p, z, n, m, mode, live, accumulate, acc, mono):
    """Contact i, slipping on branch mode[i], has reached w_i = 0 at z: stick if the holding
    force is admissible, else pass through to the other branch (saltation a+/a-)."""
    k = sx.velocity_index(i)
    z[k] = p[sx.V0]
    F = sx.holding_force(i, z[:n], p)
    lim = sx.static_limit(i, p)
    sig = float(mode[i])
    if lim > 0.0 and abs(F) <= lim:
        mode[i] = sx.STICK
        return _project_stuck(i, z, n, m, mode, live, accumulate, acc, mono)
    new = 1.0 if F > 0.0 else (-1.0 if F < 0.0 else -sig)
    if new == sig:
        return live                  # the force points away from w = 0: it leaves on its branch
    if lim > 0.0:
        # a+/a- = (F - lim new) / (F - lim sig); |F| > lim, so both are nonzero and of one sign.
        ratio = (F - lim * new) / (F - lim * sig)
        for j in range(live):
            z[n + j * n + k] *= ratio
        z[z.size - 1] += math.log(abs(ratio))
    mode[i] = int(new)
    return live


@nb.njit(cache=True, _nrt=False)
def _release(i, p, z, n, m, mode, live, accumulate):
    """Stuck contact i releases in the direction of its holding force (S = I). During a
    transient a collapsed tangent direction is revived along the released velocity."""
    F = sx.holding_force(i, z[:n], p)
    mode[i] = 1 if F >= 0.0 else -1
    if not accumulate and live < m:
        k = sx.velocity_index(i)
        base = n + live * n
        for r in range(n):
            z[base + r] = 0.0
        z[base + k] = 1.0
        live += 1
    return live


@nb.njit(cache=True, _nrt=False)
def _settle(p, z, n, m, mode, live, accumulate, acc, f, mono):
    """Apply every transition already due at z: a stuck contact whose holding force is beyond
    its limit (or on it and moving outward) releases; a slipping contact found past w = 0
    arrives. Repeats until nothing changes (coincident events). Returns live."""
    v0 = p[sx.V0]
    for _ in range(8):
        changed = False
        sx.rhs(z[:n], p, mode, f)
        for i in range(sx.N_CONTACTS):
            if mode[i] == sx.STICK:
                F = sx.holding_force(i, z[:n], p)
                lim = sx.static_limit(i, p)
                outward = math.copysign(1.0, F) * sx.holding_force_rate(i, z[:n], f, p) > 0.0
                if abs(F) > lim or (abs(F) == lim and outward):
                    live = _release(i, p, z, n, m, mode, live, accumulate)
                    changed = True
                    break
            elif float(mode[i]) * (z[sx.velocity_index(i)] - v0) < 0.0:
                live = _arrive(i, p, z, n, m, mode, live, accumulate, acc, mono)
                changed = True
                break
        if not changed:
            break
    return live


@nb.njit(cache=True, _nrt=False)
def infer_mode(x, p, mode):
    """Mode of the state x (the Filippov convention): w_i != 0 slips on sgn w_i; w_i == 0
    sticks if |F_i| <= limit_i, else slips on sgn F_i."""
    for i in range(sx.N_CONTACTS):
        w = x[sx.velocity_index(i)] - p[sx.V0]
        if w > 0.0:
            mode[i] = 1
        elif w < 0.0:
            mode[i] = -1
        else:
            F = sx.holding_force(i, x, p)
            lim = sx.static_limit(i, p)
            if lim > 0.0 and abs(F) <= lim:
                mode[i] = sx.STICK
            else:
                mode[i] = 1 if F >= 0.0 else -1


# ----------------------------------------------------------------------------- the loop's hooks

@nb.njit(cache=True, _nrt=False)
def mode_field(p, mode, x, out):
    """out = f_mode(x), the state's field alone (a starting step's probe, a cut step's slope)."""
    sx.rhs(x, p, mode, out)


@nb.njit(cache=True, _nrt=False)
def begin(p, z, n, m, mode, accumulate, acc, mono, f):
    """The start of a call: the live tangent vectors (the leading nonzero ones; all m for the
    monodromy), the mode read off the state (``infer_mode``), the saltation of every contact
    found stuck, and any transition already due (``_settle``). Returns the number live."""
    live = m if mono else 0
    for j in range(0 if mono else m):
        nz = False
        for r in range(n):
            if z[n + j * n + r] != 0.0:
                nz = True
        if not nz:
            break
        live += 1
    infer_mode(z[:n], p, mode)
    for i in range(N_CONTACTS):
        if mode[i] == sx.STICK:
            live = _project_stuck(i, z, n, m, mode, live, accumulate, acc, mono)
    return _settle(p, z, n, m, mode, live, accumulate, acc, f, mono)


@nb.njit(cache=True, _nrt=False, inline="always")
def earliest_event(p, mode, h, z0, z1, K, s, P, xw, th_c):
    """The earliest mode transition in the accepted step z0 -> z1 as theta in (0, 1]
    (``NO_EVENT`` if none); th_c[i] holds contact i's own."""
    th = NO_EVENT
    for i in range(N_CONTACTS):
        if mode[i] == sx.STICK:
            th_c[i] = _stick_event(i, h, z0, z1, K, s, P, p, xw)
        else:
            th_c[i] = _slip_event(i, float(mode[i]), h, z0, z1, K, s, P, p, xw)
        th = min(th, th_c[i])
    return th


@nb.njit(cache=True, _nrt=False)
def event_state(p, mode, th, th_c, h, z0, z1, K, s, P, N, z_ev, hit):
    """The state at the event theta = th on the interpolant (a slipping contact that arrives
    there at exactly the belt speed), and hit[i]: whether contact i's event is this one."""
    for i in range(N_CONTACTS):
        hit[i] = th_c[i] == th
    dense_state(th, h, z0, z1, K, s, P, N, z_ev)
    for i in range(N_CONTACTS):
        if hit[i] and mode[i] != sx.STICK:
            z_ev[sx.velocity_index(i)] = p[sx.V0]


@nb.njit(cache=True, _nrt=False, inline="always")
def add_stick_time(mode, dt, acc):
    """The time each contact spends in stick mode (exact: no threshold)."""
    for i in range(N_CONTACTS):
        if mode[i] == sx.STICK:
            acc[L.ACC_STICK0 + i] += dt


@nb.njit(cache=True, _nrt=False)
def transition(p, z, n, m, mode, hit, live, accumulate, acc, stats, mono, f):
    """Apply the events hit at z (release or arrival, with their saltation) and whatever is then
    due (``_settle``); counts stick onsets while accumulating. Returns (live, whether a stuck
    contact was released)."""
    stuck_before = 0                     # bit i: contact i stuck before the transition
    for i in range(N_CONTACTS):
        if mode[i] == sx.STICK:
            stuck_before |= 1 << i
    for i in range(N_CONTACTS):
        if hit[i]:
            if mode[i] == sx.STICK:
                live = _release(i, p, z, n, m, mode, live, accumulate)
            else:
                live = _arrive(i, p, z, n, m, mode, live, accumulate, acc, mono)
    live = _settle(p, z, n, m, mode, live, accumulate, acc, f, mono)
    released = False
    for i in range(N_CONTACTS):
        released = released or ((stuck_before >> i) & 1 == 1 and mode[i] != sx.STICK)
        if accumulate and (stuck_before >> i) & 1 == 0 and mode[i] == sx.STICK:
            stats[L.N_STICK_ONSETS + i] += 1
    return live, released
