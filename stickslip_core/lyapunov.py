"""Lyapunov exponents by the standard method: the variational equations integrated beside the
orbit and re-orthonormalised by QR (Benettin, Galgani, Giorgilli & Strelcyn 1980, Meccanica
15, 9; Shimada & Nagashima 1979, Prog. Theor. Phys. 61, 1605), lambda_k = (1/T) sum log r_kk.

The QR is done on every accepted step inside the driver. Here the accumulated logs of an
``OrbitRun`` become exponents, a standard error by batch means over equal blocks of the
averaging time (Flyvbjerg & Petersen 1989), the running history for convergence plots, the
Kaplan-Yorke dimension, and the mean divergence (time-average of tr J on the same
trajectory), which the sum of all n exponents must equal.
"""
from dataclasses import dataclass, replace

import numpy as np
from scipy.stats import t as student_t

from .batches import batch_stderr
from .orbit import run_orbit
from .settings import Settings
from .systems import get_system


@dataclass
class Exponents:
    values: np.ndarray          # (m,), descending
    stderr: np.ndarray          # (m,)
    history_t: np.ndarray       # (k,) averaged time at the end of each segment
    history: np.ndarray         # (k, m) running estimates, same column order as values
    kaplan_yorke: float         # nan when it is not determined by the exponents computed
    divergence_mean: float      # nan when not computed (m = 0)


def recent_rate(run, fraction=0.5):
    """lambda1 over the most recent ``fraction`` of an ``OrbitRun``'s averaging segments, and its
    batch-means standard error (inf when there are too few segments)."""
    logs, times = run.seg_logs, run.seg_time
    k = len(times)
    if logs is None or logs.shape[1] == 0 or k == 0:
        return float("nan"), float("inf")
    j = k - max(1, int(round(fraction * k)))
    T = float(np.sum(times[j:]))
    lam = float(np.sum(logs[j:, 0]) / T) if T > 0 else float("nan")
    return lam, batch_stderr(logs[j:, 0], times[j:], run.settings.n_batches)


def quantile(settings):
    """Student's t for the two-sided ``settings.confidence`` with n_batches - 1 degrees of
    freedom: the half-width of an exponent's confidence interval in standard errors."""
    return float(student_t.ppf(0.5 + 0.5 * settings.confidence, settings.n_batches - 1))


def kaplan_yorke(exponents, complete=True, zero_band=None):
    """Kaplan-Yorke (Lyapunov) dimension D = j + S_j / |lambda_{j+1}|, where S_j is the largest
    non-negative partial sum (Kaplan & Yorke 1979; the paper's Eq. (10)). With fewer exponents
    than the dimension (``complete=False``) it is nan unless the partial sums turn negative
    within the exponents given. ``zero_band`` (per exponent): a bounded orbit of a flow other than
    an equilibrium has exactly one zero exponent (the flow direction), so the estimate nearest zero,
    if it lies within its band, is taken as exactly 0 -- a cycle whose zero exponent comes out as
    -1e-5 then has D = 1, not 0. Other small exponents are left as estimated."""
    lam = np.asarray(exponents, float).copy()
    if zero_band is not None and lam.size:
        band = np.nan_to_num(np.asarray(zero_band, float), nan=0.0, posinf=0.0)
        i = int(np.argmin(np.abs(np.nan_to_num(lam, nan=np.inf))))
        if abs(lam[i]) <= band[i]:
            lam[i] = 0.0
    lam = np.sort(lam)[::-1]
    if lam.size == 0 or not np.isfinite(lam[0]):
        return float("nan")
    if lam[0] < 0:
        return 0.0
    s = np.cumsum(lam)
    j = int(np.max(np.nonzero(s >= 0)[0])) + 1     # number of exponents in the partial sum
    if j == lam.size:
        return float(lam.size) if complete else float("nan")
    return float(j + s[j - 1] / abs(lam[j])) if np.isfinite(lam[j]) else float(j)


def exponents_from_run(run):
    """Exponents, errors, history and dimensions of an ``OrbitRun`` with tangent vectors."""
    m = run.seg_logs.shape[1]
    n = run.system.dim
    T = run.averaged_time
    with np.errstate(invalid="ignore", divide="ignore"):
        cum_t = np.cumsum(run.seg_time)
        hist = np.cumsum(run.seg_logs, axis=0) / cum_t[:, None]
        values = run.seg_logs.sum(axis=0) / T if T > 0 else np.full(m, np.nan)
    se = np.array([batch_stderr(run.seg_logs[:, k], run.seg_time, run.settings.n_batches) for k in range(m)])
    order = np.argsort(-np.nan_to_num(values, nan=-np.inf, neginf=-np.inf), kind="stable")
    values, se, hist = values[order], se[order], hist[:, order]
    div = run.trace_integral / T if (m > 0 and T > 0) else float("nan")
    band = quantile(run.settings) * np.asarray(se, float)
    return Exponents(values, se, cum_t, hist, kaplan_yorke(values, complete=(m == n), zero_band=band), div)


def lyapunov_spectrum(system, params=None, x0=None, settings=None, m=None):
    """Lyapunov spectrum of one point: ``Exponents`` with m exponents (default: all n).

    Example: ``lyapunov_spectrum("lorenz", settings=Settings(transient=100, time=1000))``.
    """
    settings = settings or Settings()
    if m is None:
        m = get_system(system).dim if isinstance(system, str) else system.dim
    run = run_orbit(system, params, x0, replace(settings, exponents=m))
    return exponents_from_run(run)


def lyapunov_max(system, params=None, x0=None, settings=None):
    """The largest exponent alone (one tangent vector) with its standard error."""
    ex = lyapunov_spectrum(system, params, x0, settings, m=1)
    return float(ex.values[0]), float(ex.stderr[0])
