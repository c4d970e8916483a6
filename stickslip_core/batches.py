"""Batch means: the standard error of a time average from the sums over its segments
(Flyvbjerg & Petersen 1989, J. Chem. Phys. 91, 461), for the exponents and the stop rules.
"""
import numpy as np


def batch_stderr(logs, times, n_batches):
    """Standard error of sum(logs)/sum(times) from ``n_batches`` equal batches of segments."""
    k = len(logs) - len(logs) % n_batches
    if k < n_batches:
        return np.inf
    lb = np.add.reduceat(np.asarray(logs[:k], float), np.arange(0, k, k // n_batches))
    tb = np.add.reduceat(np.asarray(times[:k], float), np.arange(0, k, k // n_batches))
    with np.errstate(invalid="ignore"):
        rates = lb / tb
    if not np.all(np.isfinite(rates)):
        return np.nan
    return float(np.std(rates, ddof=1) / np.sqrt(len(rates)))
