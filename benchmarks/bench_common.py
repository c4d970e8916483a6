"""Shared pieces of the speed-against-error benchmarks (``point.py``, ``work_precision.py``).

* ``our_methods()``: every method of ``stickslip_core.integrators.METHODS`` with the knob it is
  run at (rtol for the adaptive controllers, the step h for fixed steps, the increment bound
  delta for the paper's rule), plus ``exact`` when ``stickslip_exact`` is registered, so a method
  added to the registry appears in every table without a change here;
* ``run_ours``: one run of our pipeline (``orbit.run_orbit``), with the largest exponent;
* ``run_scipy``: the same integration by ``scipy.integrate.solve_ivp`` (state plus m tangent
  vectors of the variational equation v' = J(x) v, Benettin et al. 1980), Poincare points by
  its event location (events with direction, dense output off); the tangent vector is
  renormalised at a fixed interval by restarting the solver (``DT_RENORM``);
* ``Jitcode``: the same by JiTCODE's ``jitcode_lyap`` (Ansmann 2018, Chaos 28, 043116), which
  renormalises at every ``integrate`` call, i.e. at the same fixed interval;
* ``bare_costs``: the cost of the bare RHS and Jacobian kernels in a tight numba loop;
* ``cost_at_error`` / ``ratio_at_matched_error``: the cost of reaching a given error along a
  tolerance ladder, interpolated in log-log between the ladder's Pareto-optimal runs.

Every peer gets our compiled kernels (``systems.kernels.rhs``/``jac`` through numba) or, for
JiTCODE, its own generated C code, so the comparison is between integrators, not between
Python and compiled right-hand sides.

Import it as ``bench_common`` (its directory on ``sys.path``), never under another module
name: numba's on-disk cache of its kernels records the module name, and a kernel cached under
one name fails to load under the other.
"""
import math
import os
import statistics
import time

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")      # one core per run: the machine is shared

import stickslip_core  # noqa: F401,E402  first: it points numba's cache at a directory keyed by the kernels' sources
import numba as nb  # noqa: E402
import numpy as np  # noqa: E402

from stickslip_core.integrators import METHODS, SCHEMES, layout as L
from stickslip_core.lyapunov import exponents_from_run
from stickslip_core.orbit import initial_frame, run_orbit, stiffness_ratio
from stickslip_core.sections import Section
from stickslip_core.settings import Settings
from stickslip_core.systems import REGISTRY, get_system
from stickslip_core.systems import kernels as sysk
from stickslip_core.integrators.control import error_norm, pi_factor, predictive_factor
from stickslip_core.integrators.driver import euler_probe, starting_step
from stickslip_core.integrators.variational import tangent_rhs

# Renormalisation interval of the peers' single tangent vector, in time units. With one vector
# the renormalisation only keeps its norm in range (lambda1 is the same for any schedule in
# exact arithmetic); 2 time units keep the norm within a factor e^(2 * local rate) of 1.
DT_RENORM = 2.0

# Our own runs: no step cap beyond the default h_max, all crossings stored.
MAX_STEPS = 2_000_000_000
MAX_POINCARE = 100_000


# ---------------------------------------------------------------------------------------------
# Our methods

class OurMethod:
    """A method of ours with its knob: ``kind`` is rtol, h or delta; ``exact`` runs the
    event-driven Filippov model (system ``stickslip_exact``), a different model."""

    def __init__(self, name, kind, order, exact=False, h_max=None):
        self.name, self.kind, self.order, self.exact, self.h_max = name, kind, order, exact, h_max
        # h_max None: the settings' default (0.1); a variant with another largest step is
        # reported under its own label
        self.label = name if h_max is None else f"{name} (h_max {h_max:g})"

    def settings(self, value, T, m, section, transient=0.0, max_wall=0.0):
        kw = dict(method=self.name, transient=transient, time=T, exponents=m, section=section,
                  n_history=4, n_batches=2, max_steps=MAX_STEPS, max_poincare=MAX_POINCARE, max_wall=max_wall)
        if self.h_max is not None:
            kw["h_max"] = self.h_max
        if self.kind == "h":
            kw.update(h=value, rtol=1e-8, atol=1e-10)
        else:
            # delta of the paper's rule is settings.rtol; atol = rtol / 100 for the others
            kw.update(rtol=value, atol=value * 1e-2)
        return Settings(**kw).validated()

    def __repr__(self):
        return f"OurMethod({self.label!r}, {self.kind})"


def our_methods():
    """Every registered method, the per-step switch, and ``exact`` when the Filippov model is
    registered."""
    out = []
    for name, meth in METHODS.items():
        if meth.controller == L.CTRL_FIXED:
            kind = "h"
        elif meth.controller == L.CTRL_PAPER:
            kind = "delta"
        else:
            kind = "rtol"
        out.append(OurMethod(name, kind, int(meth.tableau.order)))
    out.append(OurMethod("switch", "rtol", 5))      # DP5 / Rodas5P per step (the default on friction models)
    if "stickslip_exact" in REGISTRY:
        out.append(OurMethod("exact", "rtol", 5, exact=True))
    return out


def knob_ladder(method, system_name, params, quick=False):
    """Tolerances (or steps) a method is run at: a ladder spanning loose to tight for its order.

    The fixed step of rk4 starts below the explicit stability limit of a sticking mass
    (~2.8 / contraction rate for RK4, the rate from ``orbit.stiffness_ratio``)."""
    if method.kind == "h":
        rate = stiffness_ratio(get_system(system_name), params)
        h0 = 0.01 if rate == 0 else min(0.01, 2.0 / rate)
        ladder = [h0 / 2 ** k for k in range(4)]
        return ladder[::2] if quick else ladder
    if method.kind == "delta":
        return [1e-2, 1e-3] if quick else [1e-2, 3e-3, 1e-3, 3e-4]
    if method.order >= 5:
        ladder = [10.0 ** -k for k in range(4, 12)]            # 1e-4 .. 1e-11
    else:
        ladder = [10.0 ** -k for k in range(3, 10)]            # 1e-3 .. 1e-9
    return ladder[1:5:3] if quick else ladder


def run_ours(method, system_name, params, x0, T, m, section, value, transient=0.0, max_wall=0.0):
    """One run of ours; returns a dict (lambda1 nan when m = 0). ``max_wall`` > 0 stops it
    after that many seconds (checked at every quarter of the horizon; status ``max_wall``)."""
    system = "stickslip_exact" if method.exact else system_name
    s = method.settings(value, T, m, section, transient, max_wall)
    run = run_orbit(system, params, x0, s)
    lam = float(exponents_from_run(run).values[0]) if m > 0 else float("nan")
    return dict(lambda1=lam, x_final=run.x_final.copy(), poincare=run.poincare[:, 1:].copy(),
                poincare_t=run.poincare[:, 0].copy(), n_steps=run.stats["n_steps"],
                n_rejected=run.stats["n_rejected"], n_rhs=run.stats["n_rhs"], n_jac=run.stats["n_jac"],
                status=run.status, message=run.message, t_end=run.t_end, method=run.method)


# ---------------------------------------------------------------------------------------------
# Timing

def timed(fn, repeats=3, repeat_below=2.0, min_total=0.2, max_repeats=25):
    """Run ``fn()`` at least ``repeats`` times, and more (up to ``max_repeats``) until the runs
    add up to ``min_total`` CPU seconds, so that a run of a few milliseconds is timed as often
    as it takes to beat the noise of a shared machine; once only if the first run takes
    ``repeat_below`` s or more. Returns (result of the last run, median wall s, median CPU s
    of this process, number of runs)."""
    walls, cpus, res = [], [], None
    while True:
        c0, t0 = time.process_time(), time.perf_counter()
        res = fn()
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
        if cpus[0] >= repeat_below or len(cpus) >= max_repeats:
            break
        if len(cpus) >= max(1, repeats) and sum(cpus) >= min_total:
            break
    return res, statistics.median(walls), statistics.median(cpus), len(walls)


def timed_ladder(values, fn, repeats=3, min_total=0.2, repeat_below=2.0, stop=None, max_per_pass=8):
    """Time ``fn(v)`` for each value of a ladder in ``repeats`` interleaved passes (so that a
    burst of load from other processes hits different runs in different passes, not every
    repeat of one run): pass 1 runs each value once, in order, and stops early where
    ``stop(result, cpu)`` says so (tighter values cost more); each further pass runs every
    value again, as often as it takes for all its runs to add up to ``min_total`` CPU s (at
    most ``max_per_pass`` a pass); a value whose first run took ``repeat_below`` s or more is
    not repeated. Returns a list of (value, result, median wall s, median CPU s, runs)."""
    walls, cpus, results, order = {}, {}, {}, []
    for i, v in enumerate(values):
        c0, t0 = time.process_time(), time.perf_counter()
        results[i] = fn(v)
        walls[i], cpus[i] = [time.perf_counter() - t0], [time.process_time() - c0]
        order.append(i)
        if stop is not None and stop(results[i], cpus[i][0]):
            break
    for _ in range(max(repeats, 1) - 1):
        for i in order:
            first = cpus[i][0]
            if first >= repeat_below:
                continue
            k = min(max_per_pass, max(1, math.ceil(min_total / max(repeats, 1) / max(first, 1e-6))))
            for _ in range(k):
                c0, t0 = time.process_time(), time.perf_counter()
                fn(values[i])
                walls[i].append(time.perf_counter() - t0)
                cpus[i].append(time.process_time() - c0)
    return [(values[i], results[i], statistics.median(walls[i]), statistics.median(cpus[i]), len(cpus[i]))
            for i in order]


# ---------------------------------------------------------------------------------------------
# Bare kernel costs

@nb.njit(cache=True)
def _bare_rhs(sid, X, p, N):
    """N evaluations of f over the rows of X in turn (independent evaluations: the throughput
    cost, the least an integrator can pay for them)."""
    k, n = X.shape
    out = np.empty(n)
    s = 0.0
    for it in range(N):
        sysk.rhs(sid, X[it % k], p, out)
        s += out[n - 1]
    return s


@nb.njit(cache=True)
def _bare_jac(sid, X, p, N):
    k, n = X.shape
    J = np.empty((n, n))
    s = 0.0
    for it in range(N):
        sysk.jac(sid, X[it % k], p, J)
        s += J[n - 1, n - 1]
    return s


@nb.njit(cache=True)
def _bare_stage(sid, X, p, m, N):
    """N evaluations of what one stage of the extended system needs: f(x), and for m > 0 also
    J(x), the products J v_k of the m tangent vectors and tr J (for m = 0 the driver evaluates
    f alone), over the rows of X in turn."""
    k, n = X.shape
    f = np.empty(n)
    J = np.empty((n, n))
    V = np.zeros((max(m, 1), n))
    W = np.empty((max(m, 1), n))
    for q in range(m):
        V[q, q % n] = 1.0
    s = 0.0
    for it in range(N):
        x = X[it % k]
        sysk.rhs(sid, x, p, f)
        s += f[n - 1]
        if m > 0:
            sysk.jac(sid, x, p, J)
            for q in range(m):
                for i in range(n):
                    acc = 0.0
                    for j in range(n):
                        acc += J[i, j] * V[q, j]
                    W[q, i] = acc
            tr = 0.0
            for i in range(n):
                tr += J[i, i]
            s += W[m - 1, n - 1] + tr
    return s


@nb.njit(cache=True)
def _bare_stage_chain(sid, X, p, m, N):
    """``_bare_stage`` with each evaluation's input depending on the previous one's output (by
    1e-300 times it): the latency-bound cost, as in an integrator, whose stages each need the
    one before."""
    k, n = X.shape
    y = np.empty(n)
    f = np.empty(n)
    J = np.empty((n, n))
    V = np.zeros((max(m, 1), n))
    W = np.empty((max(m, 1), n))
    for q in range(m):
        V[q, q % n] = 1.0
    carry = 0.0
    for it in range(N):
        x = X[it % k]
        for i in range(n):
            y[i] = x[i]
        y[0] += 1e-300 * carry
        sysk.rhs(sid, y, p, f)
        carry = f[n - 1]
        if m > 0:
            sysk.jac(sid, y, p, J)
            for q in range(m):
                for i in range(n):
                    acc = 0.0
                    for j in range(n):
                        acc += J[i, j] * V[q, j]
                    W[q, i] = acc
            tr = 0.0
            for i in range(n):
                tr += J[i, i]
            carry += W[m - 1, n - 1] + tr
    return carry


def sample_states(system_name, params=None, x0=None, k=64, T=20.0):
    """k states along the orbit from x0 (the kernels' cost can depend on where they are
    evaluated: arctan of a large or of a small argument)."""
    sysm = get_system(system_name)
    s = Settings(method="dp5", transient=0.0, time=T / k, exponents=0, n_history=2, n_batches=2,
                 rtol=1e-6, atol=1e-8)
    X = []
    x = sysm.initial_state(x0)
    for _ in range(k):
        x = run_orbit(system_name, params, x, s).x_final
        X.append(x.copy())
    return np.ascontiguousarray(np.array(X))


def bare_costs(system_name, params=None, m_list=(0, 1, 4), N=2_000_000, repeats=5, x0=None):
    """Nanoseconds per RHS, per Jacobian and per extended stage (RHS, and for m > 0 also the
    Jacobian, m tangent products and the trace) of ``system_name``, evaluated in turn at 64
    states along its orbit, independent (``stage_m{m}_ns``: throughput) and chained
    (``stage_chain_m{m}_ns``: each input depends on the previous output, as in a step); CPU
    time, the best of ``repeats`` tight loops (the minimum is the
    cost with the least interference from other processes)."""
    sysm = get_system(system_name)
    p = sysm.param_vector(sysm.params(params))
    X = sample_states(system_name, params, x0)
    _bare_rhs(sysm.sid, X, p, 10), _bare_jac(sysm.sid, X, p, 10)

    def best(fn, *a):
        ts = []
        for _ in range(repeats):
            t0 = time.process_time()
            fn(*a)
            ts.append(time.process_time() - t0)
        return min(ts) / N * 1e9

    out = dict(rhs_ns=best(_bare_rhs, sysm.sid, X, p, N), jac_ns=best(_bare_jac, sysm.sid, X, p, N))
    for m in m_list:
        if m > sysm.dim:
            continue
        _bare_stage(sysm.sid, X, p, m, 10), _bare_stage_chain(sysm.sid, X, p, m, 10)
        out[f"stage_m{m}_ns"] = best(_bare_stage, sysm.sid, X, p, m, N)
        out[f"stage_chain_m{m}_ns"] = best(_bare_stage_chain, sysm.sid, X, p, m, N)
    return out


# ---------------------------------------------------------------------------------------------
# SciPy solve_ivp

@nb.njit(cache=True)
def _ext_rhs(sid, z, p, n, m):
    out = np.empty(z.size)
    sysk.rhs(sid, z[:n], p, out[:n])
    if m > 0:
        J = np.empty((n, n))
        sysk.jac(sid, z[:n], p, J)
        tangent_rhs(J, z, n, m, out)
    return out


@nb.njit(cache=True)
def _ext_jac(sid, z, p, n, m):
    """Block-diagonal diag(J, ..., J) of the extended system (the Hessian coupling d(J v)/dx is
    left out: it only enters the implicit methods' Newton matrix, not the solution)."""
    N = z.size
    M = np.zeros((N, N))
    J = np.empty((n, n))
    sysk.jac(sid, z[:n], p, J)
    for k in range(1 + m):
        for i in range(n):
            for j in range(n):
                M[k * n + i, k * n + j] = J[i, j]
    return M


class OverBudget(Exception):
    pass


SCIPY_IMPLICIT = ("LSODA", "Radau", "BDF")


def run_scipy(system_name, params, x0, T, m, section, method, rtol, atol, budget_s=math.inf,
              dt_renorm=DT_RENORM):
    """One integration by ``scipy.integrate.solve_ivp``: the state (m = 0) or the state with m
    tangent vectors (renormalised by QR every ``dt_renorm`` time units: the solver restarts
    there, from the last step size), Poincare crossings by its events with direction.

    Returns a dict like ``run_ours``; status ``budget`` if it ran past ``budget_s`` seconds."""
    from scipy.integrate import solve_ivp

    sysm = get_system(system_name)
    n = sysm.dim
    p = sysm.param_vector(sysm.params(params))
    sec = Section.parse(section or sysm.default_section, sysm.state_names)
    z = np.concatenate([sysm.initial_state(x0), initial_frame(n, m).T.ravel()]) if m else sysm.initial_state(x0)
    sid = sysm.sid
    calls = [0]
    start = time.perf_counter()

    def fun(t, y):
        calls[0] += 1
        if calls[0] % 4096 == 0 and time.perf_counter() - start > budget_s:
            raise OverBudget
        return _ext_rhs(sid, y, p, n, m)

    def jac(t, y):
        return _ext_jac(sid, y, p, n, m)

    k, c = sec.index, sec.value

    def event(t, y):
        return y[k] - c
    event.direction = {L.DIR_DOWN: -1.0, L.DIR_UP: 1.0, L.DIR_BOTH: 0.0}[sec.direction]

    t, logs, steps, njev = 0.0, 0.0, 0, 0
    pts, pts_t = [], []
    first = None
    status, message = "ok", ""
    try:
        while t < T:
            t1 = min(T, t + dt_renorm) if m else T
            kw = dict(method=method, rtol=rtol, atol=atol, events=event, dense_output=False)
            if method in SCIPY_IMPLICIT:
                kw["jac"] = jac
            if first:
                kw["first_step"] = min(first, t1 - t)
            res = solve_ivp(fun, (t, t1), z, **kw)
            if res.status < 0:
                status, message = "failed", res.message
                break
            njev += getattr(res, "njev", 0) or 0
            steps += res.t.size - 1
            z = res.y[:, -1].copy()
            if len(res.t_events[0]):
                pts.append(res.y_events[0][:, :n])
                pts_t.append(res.t_events[0])
            if res.t.size >= 3:
                first = res.t[-2] - res.t[-3]
            t = t1
            if m:
                q, r = np.linalg.qr(z[n:].reshape(m, n).T)
                d = np.abs(np.diag(r))
                logs = logs + np.log(d)
                z[n:] = (q * np.sign(np.diag(r))).T.ravel()
            if not np.all(np.isfinite(z)) or np.max(np.abs(z[:n])) > 1e4:
                status, message = "failed", "non-finite or escaped"
                break
    except OverBudget:
        status, message = "budget", f"stopped after {budget_s:g} s at t={t:.4g}"
    lam = float(np.max(np.atleast_1d(logs)) / T) if (m and status == "ok") else float("nan")
    P = np.concatenate(pts) if pts else np.zeros((0, n))
    Pt = np.concatenate(pts_t) if pts_t else np.zeros(0)
    return dict(lambda1=lam, x_final=z[:n].copy(), poincare=P, poincare_t=Pt, n_steps=steps, n_rejected=-1,
                n_rhs=calls[0], n_jac=njev, status=status, message=message, t_end=t, method=method)


# ---------------------------------------------------------------------------------------------
# JiTCODE

def _symbolic_rhs(system_name):
    """The system's equations as SymEngine expressions for JiTCODE, with the parameters as
    control parameters (one compiled module serves every parameter set). |w| is written
    sqrt(w^2 + 1e-300): SymEngine cannot differentiate abs(), and sqrt(w^2) alone has the
    derivative 0/0 at w = 0 exactly (Fig. 27 starts there: y2dot = v0); with 1e-300 the value
    differs from |w| by at most 1e-150 and the derivative is w / |w| = sgn(w), 0 at w = 0, as in
    ``systems.stickslip.friction_slope``."""
    import symengine as se
    from jitcode import y
    sysm = get_system(system_name)
    P = {name: se.Symbol(name) for name in sysm.param_names}
    if system_name == "lorenz":
        f = [P["sigma"] * (y(1) - y(0)), P["r"] * y(0) - y(1) - y(0) * y(2), y(0) * y(1) - P["b"] * y(2)]
    elif system_name == "stickslip":
        def fr(w):
            return 2 / se.pi * se.atan(P["eps"] * w) / (1 + P["gamma"] * se.sqrt(w ** 2 + se.Float(1e-300)))
        w1, w2 = y(1) - P["v0"], y(3) - P["v0"]
        k = 1 + P["beta1"]
        c = P["alpha0"] * (y(1) - y(3))
        f = [y(1), (-fr(w1) - c - P["alpha1"] * y(1) - k * y(0) - P["beta2"] * y(0) ** 3 + y(2)) / P["xi1"],
             y(3), (-P["beta"] * fr(w2) + c - P["alpha2"] * y(3) - k * y(2) - P["beta2"] * y(2) ** 3 + y(0))
             / P["xi2"]]
    else:
        raise KeyError(system_name)
    return f, [P[name] for name in sysm.param_names]


class Jitcode:
    """JiTCODE's ``jitcode_lyap`` for one system, compiled once (``available`` False and
    ``why`` set when it cannot be imported or built)."""

    _cache = {}

    def __init__(self, system_name, m=1):
        self.system_name, self.m = system_name, m
        self.available, self.why, self.compile_s = False, "", float("nan")
        key = (system_name, m)
        if key in Jitcode._cache:
            self.__dict__.update(Jitcode._cache[key])
            return
        try:
            import warnings
            from jitcode import jitcode_lyap
            t0 = time.perf_counter()
            f, pars = _symbolic_rhs(system_name)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ode = jitcode_lyap(f, n_lyap=m, control_pars=pars, verbose=False, simplify=False)
                # SymPy's simplify takes ~40 s on the stick-slip tangent equations and the C
                # compiler does the same work: generate unsimplified code.
                ode.generate_f_C(simplify=False)
                ode.compile_C(omp=False)
            self.ode = ode
            self.compile_s = time.perf_counter() - t0
            self.available = True
        except Exception as exc:  # noqa: BLE001 - any failure to build is reported, not raised
            self.why = f"{type(exc).__name__}: {exc}".splitlines()[0][:300]
        Jitcode._cache[key] = dict(self.__dict__)

    def run(self, params, x0, T, rtol, atol, integrator="dopri5", dt_renorm=DT_RENORM, budget_s=math.inf):
        """lambda1 over [0, T] from x0 with the same initial tangent vector as ours; returns a
        dict like ``run_ours`` (no Poincare points: jitcode has no event location)."""
        import warnings
        from jitcode import jitcode
        from jitcode.integrator_tools import empty_integrator
        sysm = get_system(self.system_name)
        n, m = sysm.dim, self.m
        ode = self.ode
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            # A fresh integrator without the previous run's state (jitcode_lyap would restore it
            # with new random tangent vectors appended); the base class's set_integrator, because
            # jitcode_lyap's passes ``interpolate`` into ``nsteps`` (jitcode 1.7.3).
            ode.integrator = empty_integrator()
            jitcode.set_integrator(ode, integrator, nsteps=10 ** 9, interpolate=False, rtol=rtol, atol=atol)
            # Hairer's stiffness test (IWORK(4) = NSTIFF) aborts dopri5 on the sticking cases
            # ("problem is probably stiff"); NSTIFF < 0 switches it off so the run completes.
            # SciPy rebuilds IWORK at every restart (jitcode restarts at every renormalisation),
            # so the setting goes into its reset, which also collects the evaluation counter
            # IWORK(17) of the finished interval.
            counted = [0]
            dop = getattr(ode.integrator, "_integrator", None)
            if dop is not None and hasattr(dop, "reset"):
                plain_reset = dop.reset

                def reset(n_, has_jac, dop=dop, plain_reset=plain_reset):
                    if getattr(dop, "iwork", None) is not None and len(dop.iwork) > 16:
                        counted[0] += int(dop.iwork[16])
                    plain_reset(n_, has_jac)
                    dop.iwork[3] = -1
                dop.reset = reset
            ode.set_parameters(*sysm.param_vector(sysm.params(params)))
            z0 = np.concatenate([sysm.initial_state(x0), initial_frame(n, m).T.ravel()])
            jitcode.set_initial_value(ode, z0, 0.0)     # our start frame, not a random one
            logs, t, status, message = np.zeros(m), 0.0, "ok", ""
            start = time.perf_counter()
            try:
                while t < T:
                    t1 = min(T, t + dt_renorm)
                    x, lyaps, _ = ode.integrate(t1)
                    logs += np.asarray(lyaps) * (t1 - t)
                    t = t1
                    if time.perf_counter() - start > budget_s:
                        status, message = "budget", f"stopped after {budget_s:g} s at t={t:.4g}"
                        break
            except Exception as exc:  # noqa: BLE001
                status, message = "failed", f"{type(exc).__name__}: {exc}"[:200]
            if dop is not None and hasattr(dop, "reset"):
                counted[0] += int(dop.iwork[16])     # zero unless the last interval failed
                dop.reset = plain_reset
        lam = float(np.max(logs) / T) if status == "ok" else float("nan")
        return dict(lambda1=lam, x_final=np.array(ode.y[:n]), poincare=np.zeros((0, n)), poincare_t=np.zeros(0),
                    n_steps=-1, n_rejected=-1, n_rhs=counted[0] if counted[0] > 0 else -1, n_jac=-1, status=status,
                    message=message, t_end=t, method=f"jitcode_{integrator}")


# ---------------------------------------------------------------------------------------------
# Errors and matched-error ratios

def poincare_error(pts, ref, k_max=None):
    """Largest component difference over the first min(len) section points (in order); nan if
    either has none. A missing or extra crossing misaligns the sequences and shows as a
    large error, which is what it is."""
    k = min(len(pts), len(ref))
    if k_max:
        k = min(k, k_max)
    if k == 0:
        return float("nan")
    return float(np.max(np.abs(np.asarray(pts[:k]) - np.asarray(ref[:k]))))


def pareto(errors, costs):
    """Indices of the Pareto-optimal runs (no other run is both cheaper and at least as
    accurate), sorted by error ascending (so cost descending)."""
    e, c = np.asarray(errors, float), np.asarray(costs, float)
    ok = np.nonzero(np.isfinite(e) & np.isfinite(c) & (e > 0) & (c > 0))[0]
    order = ok[np.lexsort((c[ok], e[ok]))]
    front, best = [], math.inf
    # walk from the most accurate run towards the least: keep a run if it is cheaper than
    # every more accurate run kept so far
    for i in order:
        if c[i] < best:
            front.append(i)
            best = c[i]
    return front


def cost_at_error(errors, costs, target):
    """Cost of reaching error ``target``: log-log interpolation between the two Pareto-optimal
    runs that bracket it. nan outside the ladder's error range."""
    front = pareto(errors, costs)
    if not front:
        return float("nan")
    e = np.log(np.asarray(errors, float)[front])
    c = np.log(np.asarray(costs, float)[front])
    lt = math.log(target)
    if lt < e[0] - 1e-12 or lt > e[-1] + 1e-12:
        return float("nan")
    return float(math.exp(np.interp(lt, e, c)))


def error_range(errors, floor=0.0):
    e = np.asarray(errors, float)
    e = e[np.isfinite(e) & (e >= max(floor, 0.0))]
    return (float(e.min()), float(e.max())) if e.size else (float("nan"), float("nan"))


def cost_to_reach(errors, costs, target):
    """The cheapest run with error <= target (no interpolation); nan if none."""
    e, c = np.asarray(errors, float), np.asarray(costs, float)
    ok = np.isfinite(e) & np.isfinite(c) & (e <= target * (1 + 1e-12))
    return float(c[ok].min()) if ok.any() else float("nan")


def ratio_at_matched_error(ours, peer, floor=0.0, n=9):
    """Cost ratio peer / ours at the same error. ``ours`` and ``peer`` are (errors, costs);
    errors below ``floor`` (the reference's own uncertainty) are taken as ``floor``.

    On a log grid over the overlap of the two ladders' Pareto-front error ranges the costs are
    interpolated in log-log (``cost_at_error``); returns dict(geo = the ratio at the overlap's
    geometric middle, lo, hi = smallest and largest ratio on the grid, e_lo, e_hi = the
    overlap, kind = "interp"). Where the ranges do not overlap, the ratio of the cheapest runs
    that reach the larger of the two smallest errors (kind = "step", geo = lo = hi)."""
    oe = np.maximum(np.asarray(ours[0], float), floor)
    pe = np.maximum(np.asarray(peer[0], float), floor)
    ours, peer = (oe, ours[1]), (pe, peer[1])
    a = error_range(oe[pareto(*ours)], floor)
    b = error_range(pe[pareto(*peer)], floor)
    lo, hi = max(a[0], b[0]), min(a[1], b[1])
    nan = dict(geo=float("nan"), lo=float("nan"), hi=float("nan"), e_lo=lo, e_hi=hi, kind="none")
    if not (lo > 0 and math.isfinite(lo)):
        return nan
    if not hi >= lo:
        g = cost_to_reach(*peer, lo) / cost_to_reach(*ours, lo)
        return dict(geo=g, lo=g, hi=g, e_lo=lo, e_hi=lo, kind="step")
    grid = np.geomspace(lo, hi, n) if hi > lo else np.array([lo])
    r = []
    for e in grid:
        co, cp = cost_at_error(*ours, e), cost_at_error(*peer, e)
        if math.isfinite(co) and math.isfinite(cp):
            r.append(cp / co)
    if not r:
        return nan
    mid = math.sqrt(lo * hi)
    g = cost_at_error(*peer, mid) / cost_at_error(*ours, mid)
    return dict(geo=g, lo=min(r), hi=max(r), e_lo=lo, e_hi=hi, kind="interp")


def fmt(v, spec=".3g"):
    """A number for a table: nan as '-', booleans as yes/no."""
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if v in ("True", "False"):
        return "yes" if v == "True" else "no"
    try:
        if v is None or (isinstance(v, float) and not math.isfinite(v)):
            return "-"
    except TypeError:
        return str(v)
    return format(v, spec) if isinstance(v, (int, float, np.floating, np.integer)) else str(v)


# ---------------------------------------------------------------------------------------------
# The arithmetic of an explicit RK step without its evaluations

@nb.njit(cache=True)
def _rk_arith(A, b, e, N, n_ctl, reps):
    """What ``erk_step`` and the driver do per step besides evaluating F: the stage sums
    z + h sum_j a_ij K_j, the solution and error sums, the error norm and the copy of the
    accepted state; N the extended size, repeated ``reps`` times."""
    s = b.size
    K = np.ones((s + 1, N)) * 1e-3
    z = np.ones(N)
    z_tmp = np.empty(N)
    z_new = np.empty(N)
    err = np.empty(N)
    h = 1e-3
    tot = 0.0
    for _ in range(reps):
        for i in range(1, s):
            for r in range(N):
                acc = 0.0
                for j in range(i):
                    acc += A[i, j] * K[j, r]
                z_tmp[r] = z[r] + h * acc
            K[i, 0] += 1e-300 * z_tmp[N - 1]
        for r in range(N):
            acc = 0.0
            for j in range(s):
                acc += b[j] * K[j, r]
            z_new[r] = z[r] + h * acc
        for r in range(N):
            acc = 0.0
            for j in range(s + 1):
                acc += e[j] * K[j, r]
            err[r] = h * acc
        q = 0.0
        for i in range(n_ctl):
            sc = 1e-10 + 1e-8 * max(abs(z[i]), abs(z_new[i]))
            q += (err[i] / sc) ** 2
        tot += math.sqrt(q / n_ctl)
        for r in range(N):
            z[r] = z_new[r] * (1.0 - 1e-300 * tot)
            K[0, r] = K[s, r]
    return tot


@nb.njit(cache=True)
def _rk_arith_vec(A, b, e, N, n_ctl, reps):
    """``_rk_arith`` with the stage sums ordered stage-outer, component-inner (contiguous
    rows of K, which the compiler vectorises): the same result, a what-if for the driver."""
    s = b.size
    K = np.ones((s + 1, N)) * 1e-3
    z = np.ones(N)
    z_tmp = np.empty(N)
    z_new = np.empty(N)
    err = np.empty(N)
    h = 1e-3
    tot = 0.0
    for _ in range(reps):
        for i in range(1, s):
            for r in range(N):
                z_tmp[r] = z[r]
            for j in range(i):
                cij = h * A[i, j]
                for r in range(N):
                    z_tmp[r] += cij * K[j, r]
            K[i, 0] += 1e-300 * z_tmp[N - 1]
        for r in range(N):
            z_new[r] = z[r]
            err[r] = 0.0
        for j in range(s):
            bj = h * b[j]
            for r in range(N):
                z_new[r] += bj * K[j, r]
        for j in range(s + 1):
            ej = h * e[j]
            for r in range(N):
                err[r] += ej * K[j, r]
        q = 0.0
        for i in range(n_ctl):
            sc = 1e-10 + 1e-8 * max(abs(z[i]), abs(z_new[i]))
            q += (err[i] / sc) ** 2
        tot += math.sqrt(q / n_ctl)
        for r in range(N):
            z[r] = z_new[r] * (1.0 - 1e-300 * tot)
            K[0, r] = K[s, r]
    return tot


def rk_arith_ns(n, m, tableau=None, reps=1_000_000, repeats=5, vectorised=False):
    """Nanoseconds of the RK arithmetic of one step (``_rk_arith``, or ``_rk_arith_vec`` with
    ``vectorised``) for state size n with m tangent vectors (extended size n (1 + m) + 1, all
    but tau in the error norm)."""
    from stickslip_core.integrators.tableaus import DP5
    t = tableau or DP5
    A, b, e = np.ascontiguousarray(t.A), np.ascontiguousarray(t.b), np.ascontiguousarray(t.e)
    N = n * (1 + m) + 1
    fn = _rk_arith_vec if vectorised else _rk_arith
    fn(A, b, e, N, N - 1, 10)
    best = math.inf
    for _ in range(repeats):
        t0 = time.process_time()
        fn(A, b, e, N, N - 1, reps)
        best = min(best, time.process_time() - t0)
    return best / reps * 1e9


# ---------------------------------------------------------------------------------------------
# Tables and files

def table(rows, cols, markdown=False):
    """Text (or Markdown) table of ``rows`` (dicts); ``cols`` is a list of (key, header, format)."""
    head = [h for _, h, _ in cols]
    body = [[fmt(r.get(k), f) if f else fmt(r.get(k)) for k, _, f in cols] for r in rows]
    if markdown:
        lines = ["| " + " | ".join(head) + " |", "| " + " | ".join("---" for _ in head) + " |"]
        lines += ["| " + " | ".join(b) + " |" for b in body]
        return "\n".join(lines)
    w = [max(len(h), *(len(b[i]) for b in body)) if body else len(h) for i, h in enumerate(head)]
    lines = ["  ".join(h.rjust(w[i]) for i, h in enumerate(head))]
    lines += ["  ".join(c.rjust(w[i]) for i, c in enumerate(b)) for b in body]
    return "\n".join(lines)


def keyed_table(rows, keys, markdown=False, digits=4, small=1e-3):
    """``table`` of ``keys`` (headers: the keys with spaces), floats to ``digits`` significant
    digits and those below ``small`` (but 0) to 3, nan as '-'."""
    def cell(v):
        if isinstance(v, float):
            return "-" if v != v else (f"{v:.3g}" if abs(v) < small and v != 0 else f"{v:.{digits}g}")
        return v
    rows = [{k: cell(r[k]) for k in keys} for r in rows]
    return table(rows, [(k, k.replace("_", " "), None) for k in keys], markdown=markdown)


def write_csv(path, rows, fields):
    import csv
    from pathlib import Path
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(fields), extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: _csv_value(r.get(k)) for k in fields})
    return path


def _csv_value(v):
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    if isinstance(v, (np.integer,)):
        return int(v)
    return v


def machine_note():
    import platform
    try:
        load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    except OSError:
        load = "?"
    return f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, load average {load}"


# ---------------------------------------------------------------------------------------------
# A lean DP5 loop: what a step costs without the driver's extras

@nb.njit(cache=True, _nrt=False)
def _lean_F(sid, p, z, n, m, out, J):
    """F(z) on the state and the tangent vectors: f alone for m = 0, else f and J together
    (``rhs_jac``) and the products J v_k, as the driver's ``extended_rhs`` (less the trace)."""
    if m == 0:
        sysk.rhs(sid, z, p, out)
        return
    sysk.rhs_jac(sid, z, p, out, J)
    tangent_rhs(J, z, n, m, out)


@nb.njit(cache=True)
def _lean_dp5(sid, z0, p, m, T, rtol, atol, rtol_t, hmax, A, b, e, q):
    """The least an adaptive DP5 with m tangent vectors must do per step, and the same
    arithmetic as ``integrators.driver.advance`` with method dp5 and no section, in the same
    order (``tests/test_bench.py`` checks steps, logs and final state bitwise): Hairer's
    starting step, 6 new stages (FSAL), the stage sums, the error norm over state and tangent
    vectors, the PI and predictive factors of ``integrators.control``, the last step cut to end
    at T, modified Gram-Schmidt on the tangent vectors after each accepted step. Not done: the
    divergence integral, sections, stick times, segments, status checks (escape, non-finite
    values, max_steps, step underflow). z0: state and m tangent vectors, n (1 + m) values.
    Returns (attempted steps, sum of log r_11, final z). The loop is compiled as the driver's
    is, without reference counting (``_lean_loop``); this allocates its arrays."""
    N = z0.size
    n = N // (1 + m)
    z = z0.copy()
    K = np.empty((b.size + 1, N))
    steps, logs = _lean_loop(sid, z, p, m, n, T, rtol, atol, rtol_t, hmax, A, b, e, q, K, np.empty(N), np.empty(N),
                             np.empty(N), np.empty((n, n)))
    return steps, logs, z


@nb.njit(cache=True, _nrt=False)
def _lean_loop(sid, z, p, m, n, T, rtol, atol, rtol_t, hmax, A, b, e, q, K, zt, zn, err, J):
    """The loop of ``_lean_dp5`` on its work arrays; z is advanced in place."""
    N = z.size
    s = b.size
    _lean_F(sid, p, z, n, m, K[0], J)
    h0, d1 = euler_probe(z, K[0], n, rtol, atol, hmax, zt)
    if h0 > 0.0:
        sysk.rhs(sid, zt[:n], p, err[:n])
        h = starting_step(z, K[0], err[:n], h0, d1, n, q, rtol, atol, hmax)
    else:
        h = min(1e-6, hmax)
    t, err_old, h_acc, err_acc, steps, logs = 0.0, 1e-4, 0.0, 0.0, 0, 0.0
    while t < T:
        h = min(h, hmax)
        final = h >= T - t
        h_try = T - t if final else h
        for i in range(1, s):
            for r in range(N):
                zt[r] = z[r]
            for j in range(i):
                c = h_try * A[i, j]
                if c != 0.0:
                    for r in range(N):
                        zt[r] += c * K[j, r]
            _lean_F(sid, p, zt, n, m, K[i], J)
        for r in range(N):
            zn[r] = z[r]
            err[r] = 0.0
        for j in range(s):
            c = h_try * b[j]
            for r in range(N):
                zn[r] += c * K[j, r]
        _lean_F(sid, p, zn, n, m, K[s], J)
        for j in range(s + 1):
            c = h_try * e[j]
            for r in range(N):
                err[r] += c * K[j, r]
        steps += 1
        en = error_norm(err, z, zn, N, rtol, atol, n, rtol_t)
        accepted = en <= 1.0
        fac = pi_factor(en, err_old, q, accepted)
        if not accepted:
            h = h_try * fac
            continue
        if h_acc > 0.0:
            fac = min(fac, predictive_factor(en, err_acc, h_try, h_acc, q))
        h_acc = h_try
        err_acc = max(en, 1e-2)
        err_old = max(en, 1e-4)
        t = T if final else t + h_try
        for r in range(N):
            z[r] = zn[r]
            K[0, r] = K[s, r]
        if m > 0:
            for k in range(m):
                bk = n + k * n
                for jj in range(k):
                    bj = n + jj * n
                    d = 0.0
                    for i in range(n):
                        d += z[bj + i] * z[bk + i]
                    for i in range(n):
                        z[bk + i] -= d * z[bj + i]
                rr = 0.0
                for i in range(n):
                    rr += z[bk + i] * z[bk + i]
                rr = math.sqrt(rr)
                if k == 0:
                    logs += math.log(rr)
                for i in range(n):
                    z[bk + i] /= rr
            tangent_rhs(J, z, n, m, K[0])
        h = h_try * fac if not final else max(h, h_try * fac)
    return steps, logs


def lean_dp5_start(system_name, params=None, x0=None, m=1):
    """(sid, z0, p) of ``_lean_dp5`` for a system: the state and the start frame of the tangent
    vectors that ``orbit.Stepper`` gives the driver (``orbit.initial_frame``)."""
    sysm = get_system(system_name)
    p = sysm.param_vector(sysm.params(params))
    x = sysm.initial_state(x0)
    n = sysm.dim
    z0 = np.zeros(n * (1 + m))
    z0[:n] = x
    if m:
        z0[n:] = initial_frame(n, m).T.ravel()
    return sysm.sid, z0, p


def lean_dp5(system_name, params=None, x0=None, m=1, T=100.0, rtol=1e-8, atol=1e-10, hmax=0.1):
    """One run of ``_lean_dp5`` from 0 to T: (attempted steps, sum of log r_11, final z)."""
    sid, z0, p = lean_dp5_start(system_name, params, x0, m)
    dp5 = SCHEMES["dp5"]
    return _lean_dp5(sid, z0, p, m, T, rtol, atol, rtol * Settings().tangent_tol_factor, hmax, dp5.A, dp5.b, dp5.e,
                     dp5.q)


def lean_dp5_ns(system_name, params=None, x0=None, m=1, T=100.0, rtol=1e-8, atol=1e-10, hmax=0.1, repeats=3):
    """CPU ns per attempted step of ``_lean_dp5`` (the least of ``repeats``), and its steps."""
    lean_dp5(system_name, params, x0, m, 0.01, rtol, atol, hmax)
    best, steps = math.inf, 0
    for _ in range(repeats):
        c0 = time.process_time()
        steps, _, _ = lean_dp5(system_name, params, x0, m, T, rtol, atol, hmax)
        best = min(best, time.process_time() - c0)
    return best / max(steps, 1) * 1e9, steps
