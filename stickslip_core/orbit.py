"""One trajectory of one parameter point, run in segments: the transient, then ``n_history``
equal blocks of the averaging time. Everything the analyses need (section points, block sums of
the tangent-vector logs, the divergence integral, stick times, counters) is gathered on the
same trajectory; ``lyapunov``, ``regimes`` and ``point`` only read an ``OrbitRun``.
``poincare_crossings`` is the one-call section of a run.

Segments make three things cheap: the running history and the batch-means error of the
exponents, stopping once lambda1's standard error reaches a target or once the orbit is
found periodic, and a wall-clock limit per point.
"""
import functools
import logging
import math
import time as _time
from dataclasses import dataclass, field, replace

import numpy as np

from .errors import InputError
from .integrators import METHODS, SCHEMES, layout as L, records
from .integrators.driver import advance
from .batches import batch_stderr
from .sections import Section
from .settings import Settings
from .systems import get_system

log = logging.getLogger(__name__)
PROGRESS_EVERY_S = 10.0     # a point running longer says how far it is, at INFO, this often


@dataclass
class OrbitRun:
    system: object
    params: dict
    x0: np.ndarray
    settings: Settings
    method: str
    status: str = "ok"
    message: str = ""
    t_end: float = 0.0
    x_final: np.ndarray = None
    seg_time: np.ndarray = None      # (k,) averaged time of each completed segment
    seg_logs: np.ndarray = None      # (k, m) sum of log r_kk in each segment
    samples: np.ndarray = None       # (k, n) the state every SAMPLE_DT of the averaging time
    trace_integral: float = 0.0
    averaged_time: float = 0.0
    stick_time: np.ndarray = None    # (n_contacts,)
    poincare: np.ndarray = None      # (stored, 1 + n): t, x at each crossing
    n_crossings: int = 0
    stats: dict = field(default_factory=dict)
    wall_s: float = 0.0
    stopped_early: str = ""


# The averaging time's stroboscopic samples (the Birkhoff test of regimes) are SAMPLE_DT apart:
# on a torus a sampling at any fixed step is a rotation, and 2 is a few samples per slip cycle
# of the paper's families.
SAMPLE_DT = 2.0
WALL_PIECES = 20       # kernel calls per averaging segment when a wall-clock limit is set


def resolve_method(system, params, settings):
    """The method a point runs with; ``auto`` picks by model and stiffness (benchmarks/stiff.py)."""
    name = settings.method
    if system.exact:
        if name not in ("auto", "exact"):
            raise InputError("settings.method", f"system {system.name!r} is event-driven and runs only with 'exact'",
                             "auto, exact")
        return "exact"
    if name == "exact":
        raise InputError("settings.method", f"'exact' needs system stickslip_exact, not {system.name!r}",
                         ", ".join(m for m in METHODS) + ", auto")
    if name == "auto":
        # The per-step switch between DP5 and Rodas5P (``driver._stiffness_switch``) on the
        # friction models, for up to dim - n_contacts exponents; DP5 otherwise. The switch is the
        # cheaper of the three on the default scenes' points (benchmarks/scene_points.py,
        # docs/stiff.md), and DP5 to the last bit where nothing is stiff. With more exponents the
        # lower tangent vectors lie in the stiff directions (one per contact): re-normalised every
        # step they restart the fast transient exp(-rate t) at unit size, which any method must
        # resolve to get log r_kk, so Rodas5P would take DP5-like steps at a higher cost.
        if system.n_contacts and settings.exponents <= system.dim - system.n_contacts:
            return "switch"
        return "dp5"
    if name == "switch":
        return name
    if name not in METHODS:
        raise InputError("settings.method", f"method {name!r} is not available", ", ".join(METHODS) + ", auto")
    return name


def starts_stiff(system, params, settings):
    """Whether a switching run starts with the Rosenbrock method: where a mass sticks at a high
    contraction rate and the law's velocity weakening gamma makes the masses stick much of the
    time, or above a rate of 5e4, where DP5's steps shrink like 1/eps whatever gamma (the
    thresholds come from benchmarks/stiff.py, docs/stiff.md). Only the first steps depend on it."""
    rate = stiffness_ratio(system, params)
    return ((rate > 5e4 or (rate > 2000.0 and params.get("gamma", 0.0) >= 0.2))
            and settings.exponents <= system.dim - system.n_contacts)


def stiffness_ratio(system, params):
    """Contraction rate of a sticking mass, (2/pi) eps F_s / xi, over the slip time scale ~1.

    Zero for systems without friction contacts, or without the stick-slip model's names (a
    plugin's, which then starts explicit)."""
    if system.n_contacts == 0 or not {"eps", "xi1", "xi2", "beta"} <= params.keys():
        return 0.0
    return (2.0 / np.pi) * params["eps"] * max(1.0 / params["xi1"], params["beta"] / params["xi2"])


def initial_frame(n, m):
    """m orthonormal start vectors: a fixed pseudo-random frame (not the coordinate axes, which
    can lie in invariant subspaces), the same in every process so results are reproducible.
    A fresh copy of the cached frame (its QR was a sixth of a point's fixed cost)."""
    return _frame(n)[:, :m].copy()


@functools.lru_cache(maxsize=None)
def _frame(n):
    rng = np.random.default_rng(20031001)
    q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    q.setflags(write=False)
    return q


class Stepper:
    """The arrays and the ``integrators.records.Problem`` one trajectory's kernel calls share,
    and ``step_to(t0, t1, accumulate)``.

    z: extended state (x, m tangent vectors from ``initial_frame``, divergence integral);
    acc, poinc, stats, cstate: accumulators, section buffer, counters, controller state
    (``integrators.layout``). ``method``: a name of ``METHODS``, ``switch`` or ``exact``;
    ``section`` None disables sections; ``h_max`` overrides the settings' largest step.
    """

    def __init__(self, sysm, params, x, settings, method, m, section=None, h_max=None):
        n = sysm.dim
        self.p = sysm.param_vector(params)
        cfg = self.cfg = np.zeros(L.N_CFG)
        cfg[L.RTOL] = settings.rtol
        cfg[L.ATOL] = settings.atol
        cfg[L.H_MAX] = settings.h_max if h_max is None else h_max
        cfg[L.ESCAPE_NORM] = settings.escape_norm
        cfg[L.SECTION_VALUE] = section.value if section else 0.0
        cfg[L.STICK_THRESHOLD] = settings.stick_threshold / params["eps"] if "eps" in params else 0.0
        cfg[L.H_FIXED] = min(settings.h, cfg[L.H_MAX])
        cfg[L.TANGENT_RTOL] = settings.rtol * settings.tangent_tol_factor
        icfg = self.icfg = np.zeros(L.N_ICFG, dtype=np.int64)
        icfg[L.N_TANGENT] = m
        icfg[L.MAX_STEPS] = settings.max_steps
        icfg[L.SECTION_INDEX] = section.index if section else -1
        icfg[L.SECTION_DIRECTION] = section.direction if section else L.DIR_DOWN
        icfg[L.TANGENT_IN_ERROR] = 1 if settings.tangent_in_error else 0
        icfg[L.NEED_DIVERGENCE] = 1 if m > 0 else 0
        self.z = np.zeros(n * (1 + m) + 1)
        self.z[:n] = x
        if m:
            self.z[n:n + n * m] = initial_frame(n, m).T.ravel()
        # only the rows the kernel stores (stats[N_STORED]) are ever read: no need to zero them
        self.poinc = np.empty((settings.max_poincare if section else 1, 1 + n))
        self.stats = np.zeros(L.N_STATS, dtype=np.int64)
        self.cstate = np.zeros(L.N_CSTATE)
        self.acc = np.zeros(L.ACC_LOG0 + max(m, 1))
        if method == "exact":
            icfg[L.FAMILY] = L.FAMILY_EXACT
            icfg[L.CONTROLLER] = L.CTRL_PI
            explicit = stiff = "dp5"
        elif method == "switch":
            explicit, stiff = "dp5", "rodas5p"
            icfg[L.FAMILY] = L.FAMILY_ROSENBROCK if starts_stiff(sysm, params, settings) else L.FAMILY_ERK
            icfg[L.CONTROLLER] = L.CTRL_PI
            icfg[L.SWITCHING] = 1
        else:
            explicit = stiff = method
            icfg[L.FAMILY] = METHODS[method].family
            icfg[L.CONTROLLER] = METHODS[method].controller
        self.problem = records.problem(sysm.sid, self.p, cfg, icfg, SCHEMES[explicit], SCHEMES[stiff])

    def step_to(self, t0, t1, accumulate):
        """Advance z from t0 to t1; returns (status code, t reached). The track record is made
        at each call from the arrays as they are then: a caller may replace one (the section
        buffer grows by replacement)."""
        track = records.Track(self.z, self.acc, self.poinc, self.stats, self.cstate)
        return advance(self.problem, track, float(t0), float(t1), bool(accumulate))


def checkpoints(settings):
    """Segment counts at which a ``stop`` rule is asked: the end of ``time``, then every doubling
    of the averaging time up to ``max_time`` (the cap), so that a point decided late costs at
    most twice the time it needed."""
    k = settings.n_history
    cap = max(k, int(math.ceil(k * settings.max_time / settings.time - 1e-9)))
    out = [k]
    while k < cap:
        k = min(2 * k, cap)
        out.append(k)
    return out


def run_orbit(system, params=None, x0=None, settings=None, stop=None, periodic=None):
    """Integrate one point per ``settings``; returns an ``OrbitRun``. Never raises on numerical
    failure (the status says it); raises ``InputError`` on bad input before any work.

    stop: a rule ``stop(run) -> bool`` asked at each of ``checkpoints(settings)`` with the run so
    far (an ``OrbitRun``); True ends the averaging there. Without it the averaging time is
    ``time``; with it up to ``max_time``. periodic: ``periodic(points) -> int`` (the period of
    section points, 0 if none) for ``stop_when_periodic``."""
    sysm = get_system(system) if isinstance(system, str) else system
    settings = (settings or Settings()).validated()
    params = sysm.params(params)
    x = sysm.initial_state(x0)
    n = sysm.dim
    m = settings.exponents
    if m > n:
        raise InputError("settings.exponents", f"at most {n} for system {sysm.name!r}, got {m}", f"0..{n}")
    section = Section.parse(settings.section or sysm.default_section, sysm.state_names, "settings.section")
    method = resolve_method(sysm, params, settings)
    st = Stepper(sysm, params, x, settings, method, m, section)
    z, acc, poinc, stats, step_to = st.z, st.acc, st.poinc, st.stats, st.step_to

    run = OrbitRun(sysm, params, x.copy(), settings, method)
    kernel_step_to = step_to

    def step_to(t0, t1, accumulate):
        # numba keeps Python's semantics for float division: x / 0.0 raises ZeroDivisionError
        # inside the kernel (e.g. where the vector field overflows float64 at extreme
        # parameters); that is a non-finite failure of this point, not of the program
        try:
            return kernel_step_to(t0, t1, accumulate)
        except ArithmeticError as exc:
            run.message = (f"{type(exc).__name__} in the integrator ({exc}) between t={t0:.6g} and t={t1:.6g}: "
                           "the vector field is not finite in float64 here")
            return L.NONFINITE, t0

    t_start = _time.perf_counter()
    t_logged = [t_start]
    seg_time, seg_logs, samples = [], [], []
    stick = np.zeros(sysm.n_contacts)
    trace = 0.0
    code, t = L.OK, 0.0
    dt = settings.time / settings.n_history
    # The wall-clock limit can be checked only between calls of the kernel: with one set, every
    # call (the transient, each averaging segment) is cut into pieces of dt / WALL_PIECES, so a
    # point overshoots the limit by at most one piece (and makes at most ~2000 calls: pieces are
    # at least 1/2000 of the whole time). More step ends, so results with a limit differ in the
    # last bits from those without one; they depend on the machine anyway.
    piece = (max(dt / WALL_PIECES, (settings.transient + settings.time) / 2000.0) if settings.max_wall > 0
             else np.inf)

    t_avg = settings.transient
    j_sample = [1]              # the next sample is at t_avg + j SAMPLE_DT

    def run_to(t, t1, accumulate):
        while True:
            t_next = t1 if t1 - t <= piece * (1 + 1e-9) else t + piece
            t_sample = t_avg + j_sample[0] * SAMPLE_DT
            if accumulate and t_sample < t_next:
                t_next = t_sample
            code, t = step_to(t, t_next, accumulate)
            if code == L.OK and accumulate and t == t_sample:
                samples.append(z[:n].copy())
                j_sample[0] += 1
            if code != L.OK or t_next == t1:
                return code, t
            if piece < np.inf and _time.perf_counter() - t_start > settings.max_wall:
                return L.MAX_WALL, t

    if settings.transient > 0:
        code, t = run_to(0.0, settings.transient, False)
    t0 = settings.transient
    k = 0
    asks = checkpoints(settings) if stop is not None else [settings.n_history]
    crossings_before = stats[L.N_CROSSINGS]
    n_seg = asks[-1]
    while code == L.OK and k < n_seg:
        acc[:] = 0.0
        t1 = t0 + settings.time if k == settings.n_history - 1 else t0 + (k + 1) * dt
        code, t = run_to(t, t1, True)
        seg_time.append(acc[L.ACC_TIME])
        seg_logs.append(acc[L.ACC_LOG0:L.ACC_LOG0 + m].copy())
        stick += acc[L.ACC_STICK0:L.ACC_STICK0 + sysm.n_contacts]
        trace += acc[L.ACC_TRACE]
        k += 1
        if _time.perf_counter() - t_logged[0] > PROGRESS_EVERY_S:
            t_logged[0] = _time.perf_counter()
            log.info("%s point: t = %.6g of at most %.6g (%d steps, %.0f s)", sysm.name, t,
                     settings.transient + (max(settings.max_time, settings.time) if stop is not None else settings.time),
                     stats[L.N_STEPS], t_logged[0] - t_start)
        if code == L.OK and settings.max_wall > 0 and _time.perf_counter() - t_start > settings.max_wall:
            code = L.MAX_WALL
        if code != L.OK:
            break
        if settings.stop_when_periodic and periodic is not None and stats[L.N_STORED] >= 8:
            per = periodic(poinc[:stats[L.N_STORED], 1:])
            if per and (m == 0):
                run.stopped_early = f"periodic (period {per}) at t={t:.6g}"
                break
        if settings.target_stderr > 0 and m > 0 and k >= 2 * settings.n_batches and k % settings.n_batches == 0:
            se = batch_stderr(np.array(seg_logs)[:, 0], np.array(seg_time), settings.n_batches)
            if se <= settings.target_stderr:
                run.stopped_early = f"stderr(lambda1)={se:.3g} <= target at t={t:.6g}"
                break
        if stop is not None:
            # The rule reads the latest returns: the section buffer grows ahead of the crossings
            # (the atlas keeps its first max_poincare rows all the same).
            per_seg = stats[L.N_CROSSINGS] - crossings_before
            crossings_before = stats[L.N_CROSSINGS]
            if stats[L.N_STORED] + 2 * per_seg + 16 > poinc.shape[0]:
                grown = np.empty((2 * poinc.shape[0] + 4 * per_seg + 16, poinc.shape[1]))
                grown[:stats[L.N_STORED]] = poinc[:stats[L.N_STORED]]
                poinc = st.poinc = grown
        if stop is not None and k in asks and k < n_seg:
            _fill(run, code, t, z, n, m, seg_time, seg_logs, samples, stick, trace, stats, poinc, settings)
            if stop(run):
                run.stopped_early = f"regime decided at t={t:.6g}"
                break
    run.wall_s = _time.perf_counter() - t_start
    if code == L.MAX_WALL:
        run.status = L.STATUS_NAMES[code]
        run.message = (f"wall-clock limit {settings.max_wall:g} s reached at t={t:.6g}"
                       + (" (in the transient)" if t < settings.transient else ""))
    elif run.status == "ok":
        run.status = L.STATUS_NAMES[code]
        if code != L.OK and not run.message:
            run.message = _failure_message(code, t, settings)
    _fill(run, code, t, z, n, m, seg_time, seg_logs, samples, stick, trace, stats, poinc, settings)
    return run


def _fill(run, code, t, z, n, m, seg_time, seg_logs, samples, stick, trace, stats, poinc, settings):
    """The run's fields from the loop's accumulators (at a checkpoint and at the end)."""
    run.t_end = t
    run.x_final = z[:n].copy()
    run.seg_time = np.array(seg_time)
    run.seg_logs = np.array(seg_logs).reshape(len(seg_logs), m)
    run.samples = np.array(samples).reshape(len(samples), n)
    run.trace_integral = trace
    run.averaged_time = float(run.seg_time.sum())
    run.stick_time = stick.copy()
    run.n_crossings = int(stats[L.N_CROSSINGS])
    run.poincare = poinc[:stats[L.N_STORED]].copy()
    run.stats = {"n_steps": int(stats[L.N_STEPS]), "n_rejected": int(stats[L.N_REJECTED]),
                 "n_rhs": int(stats[L.N_RHS]), "n_jac": int(stats[L.N_JAC]),
                 "n_decompositions": int(stats[L.N_DECOMP])}


def _failure_message(code, t, settings):
    if code == L.ESCAPED:
        return f"|x| exceeded escape_norm={settings.escape_norm:g} at t={t:.6g}"
    if code == L.MAX_STEPS_REACHED:
        return f"max_steps={settings.max_steps} reached at t={t:.6g}"
    if code == L.STEP_UNDERFLOW:
        return f"step size underflow at t={t:.6g}"
    return f"non-finite state or tangent vectors at t={t:.6g}"


def poincare_crossings(system, params=None, x0=None, settings=None, section=None):
    """Crossings of a section after the transient: array (k, 1 + n) of rows (t, x), the run's
    section points (located on each accepted step's dense output by the driver); ``section``
    overrides ``settings.section``."""
    settings = settings or Settings()
    if section is not None:
        settings = replace(settings, section=section)
    return run_orbit(system, params, x0, settings).poincare
