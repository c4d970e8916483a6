"""Error norm and step-size control, written once for every adaptive method.

The norm is Hairer's weighted RMS over the controlled components,
``err = sqrt(mean((e_i / (atol + rtol * max(|y_i|, |y_new_i|)))^2))`` (Hairer, Norsett &
Wanner, Solving ODEs I, 1993, Eq. II.4.11). Controlled are the state and, by default, the
tangent vectors: with the state alone controlled the tangent dynamics of a sticking mass are
integrated far outside their stability region and lambda1 comes out wrong by orders of
magnitude (SPEC, numerical pitfalls; measured in docs/defaults.md).

The tangent components (index >= n_state) have their own tolerances, rtol_t and atol_t =
max(atol, rtol_t), rtol_t = rtol x ``Settings.tangent_tol_factor`` (default 10), both at most
``TANGENT_TOL_MAX`` (below). After each re-orthonormalisation a tangent vector has norm 1, and
what log r_kk needs is its error relative to that norm, not each small component (those along
the contracting directions) to the absolute accuracy of the state; the exponents' statistical
error over the averaging time stays orders of magnitude above the tangent error this leaves,
while the state's atol and rtol cost the sticking cases many more steps for nothing
(docs/defaults.md has the steps and errors for each factor).

The cap: a tangent vector is never controlled more loosely than TANGENT_TOL_MAX, whatever rtol
and atol ask of the state. While a mass sticks, an explicit method's steps sit at the edge of
its stability region (|R(h lambda)| ~ 1 in the stiff direction), and the error norm lets the
tangent vector carry a parasitic stiff component up to its tolerance; once that tolerance is
loose, the component's growth by |R| > 1 per step enters log r_kk at the rate log|R| / h, with
the short steps of a stick, and lambda1 comes out wrong by orders of magnitude at loose rtol,
for the explicit methods and the switch alike (docs/defaults.md: the errors with and without
the cap, and the cap's size). With the default factor 10 and atol <= 1e-4, the cap changes
nothing below rtol = 1e-5 (the default rtol is 1e-8); a factor 100 meets it from rtol 1e-6.

The step factor after an accepted step is the smaller of the PI factor (Gustafsson 1991, as in
DOPRI5) and Gustafsson's predictive factor (1994, as in RADAU5), which follows a trend in the
error; after a rejected step it is the plain I-controller's. The norm and the controllers are
inlined into the step loops (``inline="always"``; see ``variational``).
"""
import math

import numba as nb


SAFETY = 0.9
FAC_MIN = 0.2       # largest shrink per step
FAC_MAX = 10.0      # largest growth per step
PI_BETA = 0.04      # Gustafsson's PI term as in DOPRI5
TANGENT_TOL_MAX = 1e-4   # the tangent vectors' rtol_t and atol_t never exceed this (above)


@nb.njit(cache=True, _nrt=False, inline="always")
def error_norm(err_vec, z_old, z_new, n_controlled, rtol, atol, n_state, rtol_t):
    """The weighted RMS norm over the first n_controlled components: the first n_state of
    them (the state) with (atol, rtol), the rest (tangent vectors) with min(rtol_t, cap) and
    atol_t = min(max(atol, rtol_t), cap), cap = TANGENT_TOL_MAX."""
    s = 0.0
    rtol_t = min(rtol_t, TANGENT_TOL_MAX)
    atol_t = min(max(atol, rtol_t), TANGENT_TOL_MAX)
    for i in range(n_controlled):
        if i < n_state:
            sc = atol + rtol * max(abs(z_old[i]), abs(z_new[i]))
        else:
            sc = atol_t + rtol_t * max(abs(z_old[i]), abs(z_new[i]))
        r = err_vec[i] / sc
        s += r * r
    return math.sqrt(s / n_controlled)


@nb.njit(cache=True, _nrt=False)
def combined_norm(err5, err3):
    """DOP853's error from the norms of its two embedded estimates (Hairer et al. 1993, II.10;
    dop853.f): err5^2 / sqrt(err5^2 + 0.01 err3^2), an estimate of order 8 in h."""
    d = err5 * err5 + 0.01 * err3 * err3
    if d == 0.0:
        return 0.0
    return err5 * err5 / math.sqrt(d)


@nb.njit(cache=True, _nrt=False, inline="always")
def pi_factor(err, err_old, q, accepted):
    """Step factor h_new/h of the PI controller (Gustafsson 1991; Hairer & Wanner's DOPRI5).

    q is the order of the error estimate plus one. A rejected step uses the plain I-controller
    so that repeated rejections shrink the step geometrically.
    """
    if err == 0.0:
        return FAC_MAX
    expo = 1.0 / q - 0.75 * PI_BETA
    # err^(-expo) err_old^beta as one exponential of logarithms: cheaper than two pow calls,
    # and this runs on every step
    if accepted:
        fac = SAFETY * math.exp(PI_BETA * math.log(err_old) - expo * math.log(err))
    else:
        fac = SAFETY * math.exp(-math.log(err) / q)
    return min(FAC_MAX, max(FAC_MIN, fac))


@nb.njit(cache=True, _nrt=False, inline="always")
def predictive_factor(err, err_acc, h, h_acc, q):
    """Gustafsson's predictive step factor (Gustafsson 1994, ACM TOMS 20:496; as in Hairer's
    RADAU5, Hairer & Wanner 1996, IV.8, Eq. 8.21): h_new/h = SAFETY (h/h_acc) (err_acc/err^2)^(1/q),
    err_acc and h_acc those of the previous accepted step. It extrapolates the error's trend,
    where the PI factor assumes the error constant: where the error grows geometrically from
    step to step at a constant h (a mass decelerating into stick, the friction law's
    derivatives growing like 1/|w|^k), the PI controller alone proposes steps that fail every
    second attempt (docs/stiff.md). The driver takes the smaller of the two factors after an
    accepted step."""
    if err == 0.0:
        return FAC_MAX
    fac = SAFETY * (h / h_acc) * math.exp((math.log(err_acc) - 2.0 * math.log(err)) / q)
    return min(FAC_MAX, max(FAC_MIN, fac))


@nb.njit(cache=True, _nrt=False)
def paper_factor(increment, delta):
    """The paper's rule, Eqs. (11)-(12): h_new = 0.95 h (delta/dy)^0.25 if dy < delta (accept),
    else 0.95 h (delta/dy)^0.2 (reject and redo). dy is the largest change of a state
    component over the step, delta the bound (our rtol). Growth is capped at FAC_MAX."""
    if increment == 0.0:
        return FAC_MAX
    if increment < delta:
        return min(FAC_MAX, 0.95 * (delta / increment) ** 0.25)
    return max(FAC_MIN, 0.95 * (delta / increment) ** 0.2)
