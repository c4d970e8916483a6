"""Densely sampled trajectories for time histories and phase portraits.

``point.compute_point`` keeps only what the analyses need (section points, exponents, stick
times), so the hot path never stores a trajectory. The figures re-integrate a short window
with the same method, tolerances and step limit as the point, state alone (no tangent
vectors) and no section, calling ``integrators.driver.advance`` once per sampling interval:
the driver carries its step-size controller in ``cstate`` between calls, so the samples cost
only the steps that end exactly on a sampling time (Hairer, Norsett & Wanner 1993, II.4: a
step truncated to hit an output point keeps the method's accuracy; no interpolation error is
added to the samples).
"""
from dataclasses import dataclass, replace

import numpy as np

from .integrators import layout as L
from .orbit import Stepper, resolve_method
from .settings import Settings
from .systems import get_system


@dataclass
class Trajectory:
    t: np.ndarray            # (k,) sample times
    x: np.ndarray            # (k, n) states at t
    state_names: tuple
    status: str              # "ok" or the driver's status name where it stopped early
    message: str


def sample_trajectory(system, params=None, x0=None, settings=None, duration=100.0, dt=None, skip=0.0, t0=0.0):
    """States of one trajectory at equal time steps.

    Integrates from ``x0`` at time ``t0`` for ``skip`` time units unrecorded, then records the
    state every ``dt`` (default ``duration / 4000``) for ``duration`` time units: k = round(
    duration / dt) + 1 samples at t0 + skip + j dt. Method, rtol, atol and h_max come from
    ``settings`` (h_max is lowered to dt). Never raises on numerical failure: an escaped or
    failed trajectory returns the samples up to the failure, with the status and a message.
    """
    sysm = get_system(system) if isinstance(system, str) else system
    settings = replace((settings or Settings()), exponents=0).validated()
    params = sysm.params(params)
    x = sysm.initial_state(x0)
    if not (duration > 0 and np.isfinite(duration)):
        raise ValueError(f"duration must be a finite number > 0, got {duration!r}")
    dt = duration / 4000.0 if dt is None else float(dt)
    if not (dt > 0 and np.isfinite(dt)):
        raise ValueError(f"dt must be a finite number > 0, got {dt!r}")
    n = sysm.dim
    method = resolve_method(sysm, params, settings)
    st = Stepper(sysm, params, x, settings, method, 0, section=None, h_max=min(settings.h_max, dt))
    z = st.z

    def step_to(ta, tb):
        return st.step_to(ta, tb, False)

    code, t = L.OK, t0
    if skip > 0:
        code, t = step_to(t0, t0 + skip)
    k = int(round(duration / dt)) + 1
    times = t0 + skip + dt * np.arange(k)
    xs = np.full((k, n), np.nan)
    j = 0
    if code == L.OK:
        xs[0] = z[:n]
        j = 1
        while j < k:
            code, t = step_to(times[j - 1], times[j])
            if code != L.OK:
                break
            xs[j] = z[:n]
            j += 1
    status = L.STATUS_NAMES[code]
    message = "" if code == L.OK else f"trajectory stopped ({status}) at t={t:.6g}"
    return Trajectory(times[:j], xs[:j], tuple(sysm.state_names), status, message)


def point_trajectory(result, duration=None, dt=None, from_start=False):
    """A sampled window of the trajectory of a ``point.PointResult``.

    By default the window continues the point's own orbit from ``x_final`` at ``t_end`` (on
    the attractor, and nothing is recomputed); with ``from_start`` (or when the point did not
    finish with status ``ok``) it starts from ``x0`` at t = 0, which shows the transient.
    ``duration`` defaults to about 20 mean section-return times, clipped to [5, 100], or to
    ``t_end`` from the start of a failed point.
    """
    settings = Settings.from_dict(result.settings)
    if duration is None:
        ret = result.averaged_time / result.n_crossings if result.n_crossings > 0 else 5.0
        duration = float(np.clip(20.0 * ret, 5.0, 100.0))
    if from_start or result.status != "ok":
        if result.status != "ok" and result.t_end > 0:
            duration = min(duration, result.t_end)
        return sample_trajectory(result.system, result.params, result.x0, settings, duration, dt)
    return sample_trajectory(result.system, result.params, result.x_final, settings, duration, dt, t0=result.t_end)
