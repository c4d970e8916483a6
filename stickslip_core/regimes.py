"""The regime of a point as a decision under uncertainty: each label is taken only when the
evidence for it holds at the stated confidence, and ``undetermined`` (with the estimates kept)
when the averaging time runs out first.

The codes are the atlas's CF flag values. At each checkpoint of the averaging (``decide``):

1. ``failed`` / ``escaped`` from the integration's status; ``equilibrium`` where the field
   vanishes at the final state, or where lambda1's upper confidence bound is below minus the
   resolution floor.
2. ``periodic`` only for a cycle confirmed by Newton on the return map (``cycles``): stable and
   approached by the orbit, or a saddle that the orbit stays on (the symmetric-subspace cycles
   of the paper's Figs. 3, 6, 10: ``transversally_unstable``, not chaos, whatever lambda1 says).
3. ``chaotic`` once lambda1's lower confidence bound is above the floor over the whole window
   and over its recent half (a chaotic transient that ends in a cycle fails the second;
   ``hyperchaotic``: lambda2's bound too). The bounds are mean -+ t s, s the batch-means
   standard error (Flyvbjerg & Petersen 1989) and t Student's quantile with n_batches - 1
   degrees of freedom. No absolute band decides: an exponent many standard errors above zero
   is positive however small; the floor can only leave a point undetermined.
4. ``quasi_periodic`` once the weighted Birkhoff average of the orbit converges at the rate only
   quasi-periodic motion gives (``birkhoff_digits``, Das, Saiki, Sander & Yorke 2017), or
   converges less far while the 0-1 test finds the motion regular (``zero_one_k``, Gottwald &
   Melbourne 2009), and the exponents computed are all consistent with zero (two of them for a
   2-torus).
5. Otherwise the point is not decided; at the cap it is ``undetermined``.
"""
import math
from dataclasses import dataclass

import numpy as np

from .cycles import Cycle, cycle_of_orbit, section_of
from .lyapunov import quantile, recent_rate

REGIMES = ("failed", "escaped", "equilibrium", "periodic", "quasi_periodic", "chaotic", "hyperchaotic",
           "aperiodic", "undetermined")
CODE = {name: i for i, name in enumerate(REGIMES)}
# Digits of agreement between the weighted Birkhoff averages of the two halves of the orbit above
# which it is taken as quasi-periodic; between TORUS_DIGITS_01 and it, the 0-1 test's K must also
# be below K_REGULAR (slowly converging tori). Chosen by measurement: docs/regimes.md.
TORUS_DIGITS = 4.5
TORUS_DIGITS_01 = 3.0
K_REGULAR = 0.15
# Fewest stroboscopic samples a Birkhoff average (and the 0-1 test) is taken over, per half.
MIN_SAMPLES = 100


@dataclass
class Regime:
    name: str
    period: int                 # section points per period (0: not periodic)
    transversally_unstable: bool
    note: str
    decided: bool = True
    cycle: Cycle = None          # the Newton-confirmed cycle of a periodic point
    digits: float = float("nan")  # the Birkhoff test's digits (nan: not computed)

    @property
    def code(self):
        return CODE[self.name]


def birkhoff_digits(samples):
    """Digits to which the weighted Birkhoff averages of the two halves of a sampled orbit agree:
    -log10 max_f |WB_N(f)(x_0) - WB_N(f)(x_N)|, the observables f the state components scaled
    to [0, 1] and the cosine of the first, the weight the bump exp(-1/(s(1-s)))
    (Das, Saiki, Sander & Yorke 2017, Nonlinearity 30, 4111; Das & Yorke 2018, Nonlinearity 31,
    491). On a quasi-periodic orbit sampled at a fixed time step (a rotation of the torus) the
    difference falls faster than any power of N; on chaos like N^(-1/2), on a cycle sampled at a
    step commensurate with its period not at all. samples: (k, n); nan for k < 2 MIN_SAMPLES."""
    x = np.asarray(samples, float)
    N = len(x) // 2
    if N < MIN_SAMPLES or not np.all(np.isfinite(x)):
        return float("nan")
    span = np.ptp(x, axis=0)
    y = (x - x.min(axis=0)) / np.where(span > 0, span, 1.0)
    obs = np.column_stack([y, np.cos(np.pi * y[:, 0])])
    s = np.arange(1, N + 1) / (N + 1.0)
    w = np.exp(-1.0 / (s * (1.0 - s)))
    w /= w.sum()
    d = float(np.max(np.abs(w @ obs[:N] - w @ obs[N:2 * N])))
    return -math.log10(d) if d > 0 else 16.0


def zero_one_k(samples, n_freq=12, n_lags=40):
    """Gottwald & Melbourne's 0-1 test for chaos (correlation method: Gottwald & Melbourne 2009,
    SIAM J. Appl. Dyn. Syst. 8, 129): for a sampled observable phi (the first state component),
    the translation variables p, q of phi rotated at frequency c, their mean-square displacement
    M(n), and K = corr(n, M(n)), the median over ``n_freq`` frequencies c in (pi/5, 4 pi/5)
    (fixed, so results are reproducible) and ``n_lags`` lags up to N/10. K ~ 0 for regular
    motion (M bounded), ~ 1 for chaotic (M ~ n). nan for fewer than 2 MIN_SAMPLES samples."""
    x = np.asarray(samples, float)
    if len(x) < 2 * MIN_SAMPLES or not np.all(np.isfinite(x)):
        return float("nan")
    phi = x[:, 0] - np.mean(x[:, 0])
    N = len(phi)
    j = np.arange(N)
    lags = np.unique(np.linspace(1, N // 10, n_lags).astype(int))
    ks = []
    for c in np.pi / 5 + (3 * np.pi / 5) * (np.arange(n_freq) + 0.5) / n_freq * (1 + 1e-3 * np.sqrt(2)):
        p = np.cumsum(phi * np.cos(j * c))
        q = np.cumsum(phi * np.sin(j * c))
        M = np.array([np.mean((p[k:] - p[:-k]) ** 2 + (q[k:] - q[:-k]) ** 2) for k in lags])
        if np.ptp(M) == 0:
            ks.append(0.0)
            continue
        ks.append(float(np.corrcoef(lags, M)[0, 1]))
    return float(np.median(ks))


def decide(run, exponents=None, at_rest=False, confirm_cycles=True):
    """The regime of an ``OrbitRun`` so far (and its ``lyapunov.Exponents``): a ``Regime``
    whose ``decided`` says whether it holds at ``run.settings.confidence`` (module docstring);
    an undecided one is named ``undetermined``. Never raises on a failed run."""
    st = run.settings
    if run.status == "escaped":
        return Regime("escaped", 0, False, run.message)
    if run.status != "ok":
        return Regime("failed", 0, False, run.message)
    if at_rest:
        # Crossings may go on at round-off amplitude around a focus: the field decides.
        return Regime("equilibrium", 0, False, "the vector field vanishes at the final state")
    lam = exponents.values if exponents is not None else np.zeros(0)
    se = exponents.stderr if exponents is not None else np.zeros(0)
    m = lam.size
    tq = quantile(st)
    floor = st.lambda_floor
    finite = m == 0 or (np.all(np.isfinite(lam[:1])) and np.isfinite(se[0]))
    if m and finite and lam[0] + tq * se[0] < -floor:
        # An attractor of a flow other than a fixed point has a zero exponent (below the floor
        # only: on a cycle the average of lambda1 is a tiny negative bias with a tinier error).
        return Regime("equilibrium", 0, False, f"lambda1 = {lam[0]:.3g} +- {tq * se[0]:.2g} < -{floor:g}: "
                                               "converging to a fixed point")
    if confirm_cycles and len(run.poincare) >= 3:
        cyc = cycle_of_orbit(run.system, run.params, run.poincare, st, section_of(run.system, st))
        if cyc is not None:
            unstable = cyc.unstable_dimension > 0
            note = (f"period-{cyc.period} cycle (T = {cyc.time:.6g}), Newton: {cyc.message}; max |mu| = "
                    f"{np.max(np.abs(cyc.multipliers)):.3g}")
            if unstable:
                note += ("; a saddle cycle the orbit stays on (e.g. the invariant subspace y1 = y2): a small "
                         "perturbation leaves it")
            return Regime("periodic", cyc.period, unstable, note, cycle=cyc)
    if m and not finite:
        return Regime("failed", 0, False, f"exponents not finite: lambda1={lam[0]}")
    if m:
        lo1 = lam[0] - tq * se[0]
        lam_r, se_r = recent_rate(run)
        # Chaos is a statement about the attractor: the recent half of the window must show it
        # too, or a chaotic transient that has just settled onto a cycle is called chaotic.
        if lo1 > floor and lam_r - tq * se_r > floor:
            if m >= 2 and np.isfinite(se[1]) and lam[1] - tq * se[1] > floor:
                return Regime("hyperchaotic", 0, False, f"lambda1, lambda2 > {floor:g} at {st.confidence:g}")
            return Regime("chaotic", 0, False, f"lambda1 = {lam[0]:.3g} +- {tq * se[0]:.2g} > {floor:g} at "
                                               f"confidence {st.confidence:g}" +
                          ("; one exponent computed: hyperchaos not tested" if m == 1 else ""))
    digits = birkhoff_digits(run.samples) if run.samples is not None else float("nan")
    zeros = all(abs(lam[i]) <= tq * se[i] for i in range(min(m, 2)))
    k01 = zero_one_k(run.samples) if zeros and TORUS_DIGITS_01 <= digits < TORUS_DIGITS else float("nan")
    if zeros and (digits >= TORUS_DIGITS or k01 <= K_REGULAR):
        why = f"0-1 test K = {k01:.2f}, " if k01 <= K_REGULAR else ""
        return Regime("quasi_periodic", 0, False, f"weighted Birkhoff averages agree to {digits:.1f} digits, {why}"
                      f"{min(m, 2)} exponent(s) consistent with zero, no cycle found: a torus", digits=digits)
    if m == 0:
        return Regime("aperiodic", 0, False, "no cycle confirmed, not quasi-periodic; no exponents computed "
                      "(chaos is not tested)", digits=digits)
    est = (f"lambda1 = {lam[0]:.3g} +- {tq * se[0]:.2g} ({st.confidence:g})" if m else "no exponents")
    return Regime("undetermined", 0, False,
                  f"not decided after {run.averaged_time:.6g} time units: {est}, Birkhoff {digits:.1f} digits, "
                  "no cycle confirmed", decided=False, digits=digits)
