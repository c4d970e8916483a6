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
"""
import math
import os
import statistics
import time

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")      # one core per run: the machine is shared

import numba as nb
import numpy as np

from stickslip_core.integrators import METHODS, layout as L
from stickslip_core.lyapunov import exponents_from_run
from stickslip_core.orbit import initial_frame, run_orbit, stiffness_ratio
from stickslip_core.sections import Section
from stickslip_core.settings import Settings
from stickslip_core.systems import REGISTRY, get_system
from stickslip_core.systems import kernels as sysk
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

    def __init__(self, name, kind, order, exact=False):
        self.name, self.kind, self.order, self.exact = name, kind, order, exact

    def settings(self, value, T, m, section, transient=0.0):
        kw = dict(method=self.name, transient=transient, time=T, exponents=m, section=section,
                  n_history=2, n_batches=2, max_steps=MAX_STEPS, max_poincare=MAX_POINCARE)
        if self.kind == "h":
            kw.update(h=value, rtol=1e-8, atol=1e-10)
        else:
            # delta of the paper's rule is settings.rtol; atol = rtol / 100 for the others
            kw.update(rtol=value, atol=value * 1e-2)
        return Settings(**kw).validated()

    def __repr__(self):
        return f"OurMethod({self.name!r}, {self.kind})"


def our_methods():
    """Every registered method, plus ``exact`` when the Filippov model is registered."""
    out = []
    for name, meth in METHODS.items():
        if meth.controller == L.CTRL_FIXED:
            kind = "h"
        elif meth.controller == L.CTRL_PAPER:
            kind = "delta"
        else:
            kind = "rtol"
        out.append(OurMethod(name, kind, int(meth.tableau.order)))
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
    return ladder[1::3] if quick else ladder


def run_ours(method, system_name, params, x0, T, m, section, value, transient=0.0):
    """One run of ours; returns a dict (lambda1 nan when m = 0)."""
    system = "stickslip_exact" if method.exact else system_name
    s = method.settings(value, T, m, section, transient)
    run = run_orbit(system, params, x0, s)
    lam = float(exponents_from_run(run).values[0]) if m > 0 else float("nan")
    return dict(lambda1=lam, x_final=run.x_final.copy(), poincare=run.poincare[:, 1:].copy(),
                poincare_t=run.poincare[:, 0].copy(), n_steps=run.stats["n_steps"],
                n_rejected=run.stats["n_rejected"], n_rhs=run.stats["n_rhs"], n_jac=run.stats["n_jac"],
                status=run.status, message=run.message, t_end=run.t_end, method=run.method)


# ---------------------------------------------------------------------------------------------
# Timing

def timed(fn, repeats=3, repeat_below=2.0):
    """Run ``fn()`` ``repeats`` times (once if the first run takes >= ``repeat_below`` s);
    returns (result of the last run, median wall s, median CPU s of this process, runs)."""
    walls, cpus, res = [], [], None
    for k in range(max(1, repeats)):
        c0, t0 = time.process_time(), time.perf_counter()
        res = fn()
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
        if k == 0 and walls[0] >= repeat_below:
            break
    return res, statistics.median(walls), statistics.median(cpus), len(walls)


# ---------------------------------------------------------------------------------------------
# Bare kernel costs

@nb.njit(cache=True)
def _bare_rhs(sid, x, p, N):
    n = x.size
    out = np.empty(n)
    y = x.copy()
    s = 0.0
    for _ in range(N):
        sysk.rhs(sid, y, p, out)
        y[0] += 1e-300 * out[0]      # a data dependence, so the loop cannot be hoisted
        s += out[n - 1]
    return s


@nb.njit(cache=True)
def _bare_jac(sid, x, p, N):
    n = x.size
    J = np.empty((n, n))
    y = x.copy()
    s = 0.0
    for _ in range(N):
        sysk.jac(sid, y, p, J)
        y[0] += 1e-300 * J[n - 1, 0]
        s += J[n - 1, n - 1]
    return s


@nb.njit(cache=True)
def _bare_stage(sid, x, p, m, N):
    """N evaluations of what one stage of the extended system needs: f(x), J(x), J v_k for the
    m tangent vectors and tr J."""
    n = x.size
    z = np.zeros(n * (1 + m) + 1)
    z[:n] = x
    for k in range(m):
        z[n + k * n + k % n] = 1.0
    out = np.empty(z.size)
    J = np.empty((n, n))
    s = 0.0
    for _ in range(N):
        sysk.rhs(sid, z[:n], p, out[:n])
        sysk.jac(sid, z[:n], p, J)
        tangent_rhs(J, z, n, m, out)
        tr = 0.0
        for i in range(n):
            tr += J[i, i]
        z[0] += 1e-300 * (out[0] + tr)
        s += out[z.size - 2]
    return s


def bare_costs(system_name, params=None, x=None, m_list=(0, 1, 4), N=2_000_000, repeats=5):
    """Nanoseconds per RHS, per Jacobian and per extended stage (RHS + Jacobian + m tangent
    products + trace) of ``system_name``, the best of ``repeats`` tight loops (the minimum is the
    cost without interference from other processes)."""
    sysm = get_system(system_name)
    p = sysm.param_vector(sysm.params(params))
    x = sysm.initial_state(x)
    _bare_rhs(sysm.sid, x, p, 10), _bare_jac(sysm.sid, x, p, 10)

    def best(fn, *a):
        ts = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            fn(*a)
            ts.append(time.perf_counter() - t0)
        return min(ts) / N * 1e9

    out = dict(rhs_ns=best(_bare_rhs, sysm.sid, x, p, N), jac_ns=best(_bare_jac, sysm.sid, x, p, N))
    for m in m_list:
        if m > sysm.dim:
            continue
        _bare_stage(sysm.sid, x, p, m, 10)
        out[f"stage_m{m}_ns"] = best(_bare_stage, sysm.sid, x, p, m, N)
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
    sqrt(w^2): SymEngine cannot differentiate abs(); the values agree and the derivative
    w / sqrt(w^2) = sgn(w) is undefined only at w = 0 exactly, which no benchmark case hits."""
    import symengine as se
    from jitcode import y
    sysm = get_system(system_name)
    P = {name: se.Symbol(name) for name in sysm.param_names}
    if system_name == "lorenz":
        f = [P["sigma"] * (y(1) - y(0)), P["r"] * y(0) - y(1) - y(0) * y(2), y(0) * y(1) - P["b"] * y(2)]
    elif system_name == "stickslip":
        def fr(w):
            return 2 / se.pi * se.atan(P["eps"] * w) / (1 + P["gamma"] * se.sqrt(w ** 2))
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
        sysm = get_system(self.system_name)
        n, m = sysm.dim, self.m
        ode = self.ode
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ode.set_integrator(integrator, rtol=rtol, atol=atol)
            ode.set_parameters(*sysm.param_vector(sysm.params(params)))
            z0 = np.concatenate([sysm.initial_state(x0), initial_frame(n, m).T.ravel()])
            jitcode.set_initial_value(ode, z0, 0.0)     # our start frame, not a random one
            logs, t, nfev, status, message = np.zeros(m), 0.0, 0, "ok", ""
            start = time.perf_counter()
            try:
                while t < T:
                    t1 = min(T, t + dt_renorm)
                    x, lyaps, _ = ode.integrate(t1)
                    logs += np.asarray(lyaps) * (t1 - t)
                    nfev += int(_dopri_nfev(ode))
                    t = t1
                    if time.perf_counter() - start > budget_s:
                        status, message = "budget", f"stopped after {budget_s:g} s at t={t:.4g}"
                        break
            except Exception as exc:  # noqa: BLE001
                status, message = "failed", f"{type(exc).__name__}: {exc}"[:200]
        lam = float(np.max(logs) / T) if status == "ok" else float("nan")
        return dict(lambda1=lam, x_final=np.array(ode.y[:n]), poincare=np.zeros((0, n)), poincare_t=np.zeros(0),
                    n_steps=-1, n_rejected=-1, n_rhs=nfev if nfev > 0 else -1, n_jac=-1, status=status,
                    message=message, t_end=t, method=f"jitcode_{integrator}")


def _dopri_nfev(ode):
    """RHS evaluations of SciPy's dopri5/dop853 in the last call (IWORK(17)), or -1."""
    try:
        return int(ode.integrator._integrator.iwork[16])
    except (AttributeError, IndexError, TypeError):
        return -1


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
    e = e[np.isfinite(e) & (e > max(floor, 0.0))]
    return (float(e.min()), float(e.max())) if e.size else (float("nan"), float("nan"))


def ratio_at_matched_error(ours, peer, floor=0.0, n=9):
    """Cost ratio peer / ours at the same error, on a log grid over the overlap of the two
    ladders' error ranges above ``floor``. ``ours`` and ``peer`` are (errors, costs).
    Returns dict(geo=ratio at the overlap's geometric middle, lo, hi = smallest and largest
    ratio over the grid, e_lo, e_hi = the overlap) or nans when the ranges do not overlap."""
    a = error_range(ours[0], floor)
    b = error_range(peer[0], floor)
    lo, hi = max(a[0], b[0]), min(a[1], b[1])
    nan = dict(geo=float("nan"), lo=float("nan"), hi=float("nan"), e_lo=lo, e_hi=hi)
    if not (lo > 0 and hi >= lo):
        return nan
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
    return dict(geo=g, lo=min(r), hi=max(r), e_lo=lo, e_hi=hi)


def fmt(v, spec=".3g"):
    """A number for a table: nan as '-'."""
    try:
        if v is None or (isinstance(v, float) and not math.isfinite(v)):
            return "-"
    except TypeError:
        return str(v)
    return format(v, spec) if isinstance(v, (int, float, np.floating, np.integer)) else str(v)
