"""Point benchmark: the cost of one parameter point, and the error it is bought at.

For the Fig. 9 point of the paper (the ``stickslip`` defaults, eps = 1e3; slip only, chaotic)
and Lorenz (sigma = 16, r = 40, b = 4) it measures

A. **Kernels.** Nanoseconds per RHS and per Jacobian evaluation (a tight numba loop over
   ``systems.kernels.rhs``/``jac`` at 64 states along the orbit), per *stage* of the extended
   system (RHS, and with tangent vectors also the Jacobian, m products J v and the trace),
   independent (throughput) and chained (each input depending on the previous output, as the
   stages of a step do: latency); the arithmetic of one DP5 step without its evaluations
   (stage sums, error norm, copies) in the driver's loop order and in a vectorisable one; a
   lean DP5 loop (``bench_common._lean_dp5``: the driver's DP5 steps to the last bit, tested in
   ``tests/test_bench.py``, without sections, stick times, divergence integral and segments);
   and the measured CPU time per DP5 step in the driver with m = 0, 1, 4 tangent vectors (3 for
   Lorenz). A DP5 step makes 6 new evaluations (FSAL), so its bare cost is 6 stages; the floor
   is step <= 1.5 x bare.
B. **Time per point** at the default settings (``stickslip point``: transient 500, time 2000,
   rtol 1e-8, atol 1e-10) for every adaptive method of ``integrators.METHODS`` (and the exact
   model where it applies), for the state alone and with 1 and 4 tangent vectors; steps/s.
C. **Against SciPy at matched error.** The state alone with Poincare crossings (the
   system's default section) over a horizon of ``HORIZON`` time units: every method of ours
   over its tolerance ladder, and ``scipy.integrate.solve_ivp`` RK45, DOP853 and LSODA (events
   with direction, dense output off) over theirs, with our compiled RHS. Errors: the final
   state and the section points (max abs difference) against a reference, our DP5 at
   rtol 1e-13 cross-checked by SciPy's DOP853 at 1e-13 (their difference is the floor below
   which errors are not resolved). The horizon is short because the orbits are chaotic:
   errors grow like exp(lambda1 t) and at 10 (Lorenz, lambda1 = 1.37) and 50 (Fig. 9,
   lambda1 ~ 0.02) time units the two references still agree to 1e-6 and 1e-11. The ratio
   SciPy / ours is the CPU time of SciPy over ours at the same error, interpolated in log-log
   along each ladder's Pareto-optimal runs (``bench_common.ratio_at_matched_error``); the
   issue's floor is 100x against RK45.
D. **Start-up.** The whole process ``stickslip point --time 10 --transient 0``, twice (the
   first may compile or load the numba cache; the second should be under 2 s).

Times are CPU seconds of this process (``time.process_time``, the median of at least 3 repeats
and of as many as make 0.2 s, see ``bench_common.timed``) because
the machine is shared; wall-clock medians are in the CSV files too. Prints the tables and
writes ``point_kernels.csv``, ``point_time.csv``, ``point_ladder.csv``, ``point_ratio.csv``,
``point_startup.csv`` to ``benchmarks/out/`` (``--out``).

    nice .venv/bin/python benchmarks/point.py [--quick]      # or: stickslip bench point
"""
import argparse
import math
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402

import bench_common as bc  # noqa: E402
from stickslip_core.integrators import METHODS, layout as L  # noqa: E402
from stickslip_core.orbit import resolve_method, run_orbit  # noqa: E402
from stickslip_core.settings import Settings  # noqa: E402
from stickslip_core.systems import REGISTRY, get_system  # noqa: E402
from stickslip_core.formatting import plain_text  # noqa: E402

OUT = Path(__file__).resolve().parent / "out"

# name: (system, params, horizon of part C, quick horizon)
CASES = {
    "fig09": ("stickslip", {}, 50.0, 10.0),
    "lorenz": ("lorenz", dict(sigma=16.0, r=40.0, b=4.0), 10.0, 5.0),
}
SCIPY_METHODS = ("RK45", "DOP853", "LSODA")
SCIPY_LADDER = {"RK45": [10.0 ** -k for k in range(3, 11)], "DOP853": [10.0 ** -k for k in range(4, 13)],
                "LSODA": [10.0 ** -k for k in range(4, 12)]}
REF_RTOL = 1e-13
H_MAX_FREE = 1e3        # longer than every horizon here: no limit on the step, as solve_ivp's default

KERNEL_FIELDS = ("system", "m", "rhs_ns", "jac_ns", "stage_ns", "stage_chain_ns", "bare_step_ns", "bare_step_chain_ns",
                 "arith_ns", "arith_vec_ns", "lean_step_ns", "step_ns", "step_over_bare", "step_over_bare_chain",
                 "step_over_lean", "n_steps_measured")
KERNEL_COLUMNS = [("system", "system", ""), ("m", "m", "d"), ("rhs_ns", "RHS", ".1f"), ("jac_ns", "Jacobian", ".1f"),
                  ("stage_ns", "stage", ".0f"), ("stage_chain_ns", "stage chained", ".0f"),
                  ("bare_step_ns", "6 stages", ".0f"), ("bare_step_chain_ns", "6 chained", ".0f"),
                  ("arith_ns", "RK arith", ".0f"), ("arith_vec_ns", "arith (vec)", ".0f"),
                  ("lean_step_ns", "lean DP5 step", ".0f"), ("step_ns", "driver step", ".0f"),
                  ("step_over_bare", "step / 6 stages", ".2f"), ("step_over_bare_chain", "step / 6 chained", ".2f"),
                  ("step_over_lean", "step / lean", ".2f")]
TIME_FIELDS = ("case", "system", "method", "m", "transient", "time", "cpu_s", "wall_s", "n_repeat", "n_steps",
               "n_rejected", "steps_per_s", "ns_per_step", "status")
LADDER_FIELDS = ("case", "solver", "method", "knob", "value", "horizon", "cpu_s", "wall_s", "n_repeat", "n_steps",
                 "n_rhs", "final_err", "poincare_err", "n_crossings", "n_crossings_ref", "status")
RATIO_FIELDS = ("case", "peer", "ours", "metric", "ratio", "ratio_min", "ratio_max", "err_lo", "err_hi", "kind",
                "floor")
STARTUP_FIELDS = ("run", "command", "wall_s", "cpu_s", "returncode")


def build_parser():
    ap = argparse.ArgumentParser(prog="stickslip bench point", description=plain_text(__doc__.split("\n\n")[0]))
    ap.add_argument("--quick", action="store_true", help="short horizons and ladders (a smoke run)")
    ap.add_argument("--out", default=str(OUT), help="directory of the CSV files (default benchmarks/out)")
    ap.add_argument("--repeats", type=int, default=3, help="timing repeats, the median is kept (default 3)")
    ap.add_argument("--no-startup", action="store_true", help="skip the start-up measurement (part D)")
    return ap


def _ours_m(system, m):
    return min(m, get_system(system).dim)


# ---------------------------------------------------------------------------------------------
# A. kernels

def kernel_rows(quick):
    rows = []
    for name, (system, params, _, _) in CASES.items():
        sysm = get_system(system)
        ms = sorted({0, 1, _ours_m(system, 4)})
        bare = bc.bare_costs(system, params, m_list=ms, N=100_000 if quick else 2_000_000, repeats=2 if quick else 5)
        for m in ms:
            # a DP5 run long enough for ~2e5 steps (2e4 quick), timed on CPU
            s = Settings(method="dp5", transient=0.0, time=20.0, exponents=m, n_history=2, n_batches=2)
            probe = run_orbit(system, params, None, s)
            rate = probe.stats["n_steps"] / 20.0
            T = max(20.0, (2e4 if quick else 2e5) / rate)
            s = Settings(method="dp5", transient=0.0, time=T, exponents=m, n_history=2, n_batches=2)
            cpu = math.inf
            for _ in range(1 if quick else 3):    # the least CPU time: the cost without interference
                c0 = time.process_time()
                run = run_orbit(system, params, None, s)
                cpu = min(cpu, time.process_time() - c0)
            step_ns = cpu / run.stats["n_steps"] * 1e9
            stage = bare[f"stage_m{m}_ns"]
            chain = bare[f"stage_chain_m{m}_ns"]
            reps, rep = (50_000, 2) if quick else (1_000_000, 5)
            arith = bc.rk_arith_ns(sysm.dim, m, reps=reps, repeats=rep)
            arith_vec = bc.rk_arith_ns(sysm.dim, m, reps=reps, repeats=rep, vectorised=True)
            lean, _ = bc.lean_dp5_ns(system, params, None, m, T=T, repeats=1 if quick else 3)
            rows.append(dict(system=system, m=m, rhs_ns=bare["rhs_ns"], jac_ns=bare["jac_ns"], stage_ns=stage,
                             stage_chain_ns=chain, bare_step_ns=6 * stage, bare_step_chain_ns=6 * chain,
                             arith_ns=arith, arith_vec_ns=arith_vec, lean_step_ns=lean, step_ns=step_ns,
                             step_over_bare=step_ns / (6 * stage), step_over_bare_chain=step_ns / (6 * chain),
                             step_over_lean=step_ns / lean, n_steps_measured=run.stats["n_steps"]))
    return rows


# ---------------------------------------------------------------------------------------------
# B. time per point at the defaults

def time_rows(quick, repeats):
    rows = []
    d = Settings()
    transient, T = (50.0, 200.0) if quick else (d.transient, d.time)
    for name, (system, params, _, _) in CASES.items():
        sysm = get_system(system)
        auto = resolve_method(sysm, sysm.params(params), d)
        names = [k for k, meth in METHODS.items() if meth.controller == L.CTRL_PI] + ["switch"]
        methods = [(system, k) for k in names if k == auto or not quick]
        if system == "stickslip" and "stickslip_exact" in REGISTRY:
            methods.append(("stickslip_exact", "exact"))
        for sys_name, method in methods:
            for m in sorted({0, 1, _ours_m(system, 4)}):
                s = Settings(method=method, transient=transient, time=T, exponents=m,
                             max_wall=5.0 if quick else 15.0)
                run, wall, cpu, nrep = bc.timed(lambda: run_orbit(sys_name, params, None, s),
                                                repeats=1 if quick else repeats, repeat_below=30.0,
                                                min_total=0.0 if quick else 0.2)
                st = run.stats
                label = method + (" (auto)" if method == auto and sys_name == system else "")
                rows.append(dict(case=name, system=sys_name, method=label, m=m, transient=transient, time=T,
                                 cpu_s=cpu, wall_s=wall, n_repeat=nrep, n_steps=st["n_steps"],
                                 n_rejected=st["n_rejected"], steps_per_s=st["n_steps"] / cpu,
                                 ns_per_step=cpu / st["n_steps"] * 1e9, status=run.status))
    return rows


# ---------------------------------------------------------------------------------------------
# C. ladders against SciPy

def _errors(res, ref):
    return (float(np.max(np.abs(res["x_final"] - ref["x_final"]))) if res["status"] == "ok" else float("nan"),
            bc.poincare_error(res["poincare"], ref["poincare"]) if res["status"] == "ok" else float("nan"))


def ladder_rows(quick, repeats):
    rows, refs = [], {}
    ours = [m for m in bc.our_methods() if not m.exact]
    # DP5 with the step-size freedom solve_ivp has by default (max_step = inf): our default
    # h_max = 0.1 keeps sections and stick times resolved and costs steps in slow phases
    ours.append(bc.OurMethod("dp5", "rtol", 5, h_max=H_MAX_FREE))
    for name, (system, params, horizon, qh) in CASES.items():
        T = qh if quick else horizon
        dp5 = next(m for m in ours if m.name == "dp5")
        ref = bc.run_ours(dp5, system, params, None, T, 0, "", REF_RTOL)
        chk = bc.run_scipy(system, params, None, T, 0, "", "DOP853", REF_RTOL, REF_RTOL * 1e-2)
        floor_x, floor_p = _errors(chk, ref)
        refs[name] = dict(T=T, floor_final=max(floor_x, 1e-15), floor_poincare=max(floor_p, 1e-15)
                          if math.isfinite(floor_p) else 1e-15, n_crossings=len(ref["poincare"]))
        reps, tot = (1, 0.0) if quick else (repeats, 0.2)
        for meth in ours:
            vals = bc.knob_ladder(meth, system, get_system(system).params(params), quick)
            for v, res, wall, cpu, nrep in bc.timed_ladder(
                    vals, lambda v, meth=meth: bc.run_ours(meth, system, params, None, T, 0, "", v),
                    repeats=reps, min_total=tot):
                fe, pe = _errors(res, ref)
                rows.append(dict(case=name, solver="ours", method=meth.label, knob=meth.kind, value=v, horizon=T,
                                 cpu_s=cpu, wall_s=wall, n_repeat=nrep, n_steps=res["n_steps"], n_rhs=res["n_rhs"],
                                 final_err=fe, poincare_err=pe, n_crossings=len(res["poincare"]),
                                 n_crossings_ref=len(ref["poincare"]), status=res["status"]))
        for meth in SCIPY_METHODS:
            ladder = SCIPY_LADDER[meth][::3] if quick else SCIPY_LADDER[meth]
            for rtol, res, wall, cpu, nrep in bc.timed_ladder(
                    ladder, lambda v, meth=meth: bc.run_scipy(system, params, None, T, 0, "", meth, v, v * 1e-2,
                                                              budget_s=10.0 if quick else 120.0),
                    repeats=reps, min_total=tot):
                fe, pe = _errors(res, ref)
                rows.append(dict(case=name, solver="scipy", method=meth, knob="rtol", value=rtol, horizon=T,
                                 cpu_s=cpu, wall_s=wall, n_repeat=nrep, n_steps=res["n_steps"], n_rhs=res["n_rhs"],
                                 final_err=fe, poincare_err=pe, n_crossings=len(res["poincare"]),
                                 n_crossings_ref=len(ref["poincare"]), status=res["status"]))
    return rows, refs


def ratio_rows(ladder, refs):
    out = []
    for name in CASES:
        rows = [r for r in ladder if r["case"] == name and r["status"] == "ok"]
        for metric, floor_key in (("final_err", "floor_final"), ("poincare_err", "floor_poincare")):
            floor = 2.0 * refs[name][floor_key]

            def pts(sel):
                return ([max(r[metric], 0.0) for r in sel], [r["cpu_s"] for r in sel])
            free = bc.OurMethod("dp5", "rtol", 5, h_max=H_MAX_FREE).label
            ours_sets = {"dp5": pts([r for r in rows if r["solver"] == "ours" and r["method"] == "dp5"]),
                         free: pts([r for r in rows if r["solver"] == "ours" and r["method"] == free]),
                         "ours (all methods)": pts([r for r in rows if r["solver"] == "ours"])}
            for peer in SCIPY_METHODS:
                p = pts([r for r in rows if r["solver"] == "scipy" and r["method"] == peer])
                for label, o in ours_sets.items():
                    q = bc.ratio_at_matched_error(o, p, floor)
                    out.append(dict(case=name, peer=peer, ours=label, metric=metric, ratio=q["geo"],
                                    ratio_min=q["lo"], ratio_max=q["hi"], err_lo=q["e_lo"], err_hi=q["e_hi"],
                                    kind=q["kind"], floor=floor))
    return out


# ---------------------------------------------------------------------------------------------
# D. start-up

def startup_rows():
    exe = Path(sys.executable).parent / "stickslip"
    cmd = [str(exe)] if exe.exists() else ([shutil.which("stickslip")] if shutil.which("stickslip") else
                                          [sys.executable, "-m", "stickslip_core.cli"])
    cmd = cmd + ["point", "--time", "10", "--transient", "0"]
    import resource
    rows = []
    for k in (1, 2):
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        p = subprocess.run(cmd, capture_output=True, text=True, env=dict(os.environ))
        wall = time.perf_counter() - t0
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
        rows.append(dict(run=k, command=" ".join(["stickslip"] + cmd[-5:]), wall_s=wall, cpu_s=cpu,
                         returncode=p.returncode))
    return rows


# ---------------------------------------------------------------------------------------------

def warm_up():
    """Compile or load every kernel before anything is timed."""
    for system, params, _, _ in CASES.values():
        for meth in bc.our_methods():
            if meth.exact and system != "stickslip":
                continue
            v = bc.knob_ladder(meth, system, get_system(system).params(params), True)[0]
            bc.run_ours(meth, system, params, None, 0.05, 1, "", v)
            bc.run_ours(meth, system, params, None, 0.05, 0, "", v)
        for meth in SCIPY_METHODS:
            bc.run_scipy(system, params, None, 0.05, 0, "", meth, 1e-6, 1e-8)
        sysm = get_system(system)
        z = sysm.initial_state()
        p = sysm.param_vector(sysm.params(params))
        for m in (0, 1):
            bc._ext_jac(sysm.sid, np.concatenate([z] * (1 + m)), p, sysm.dim, m)


def main(argv=None):
    args = build_parser().parse_args(argv)
    out = Path(args.out)
    t_start = time.process_time()
    print(f"point benchmark ({'quick' if args.quick else 'full'}); {bc.machine_note()}", flush=True)
    warm_up()

    kern = kernel_rows(args.quick)
    bc.write_csv(out / "point_kernels.csv", kern, KERNEL_FIELDS)
    print("\nA. kernels (ns; best of 5 tight loops; step: CPU time per attempted DP5 step in the driver)")
    print(bc.table(kern, KERNEL_COLUMNS), flush=True)

    tim = time_rows(args.quick, args.repeats)
    bc.write_csv(out / "point_time.csv", tim, TIME_FIELDS)
    print("\nB. time per point at the default settings (CPU s, median)")
    print(bc.table(tim, [("case", "case", ""), ("method", "method", ""), ("m", "m", "d"), ("cpu_s", "CPU s", ".3f"),
                         ("n_steps", "steps", "d"), ("steps_per_s", "steps/s", ".3g"),
                         ("ns_per_step", "ns/step", ".0f"), ("status", "status", "")]), flush=True)

    lad, refs = ladder_rows(args.quick, args.repeats)
    bc.write_csv(out / "point_ladder.csv", lad, LADDER_FIELDS)
    print("\nC. state alone with Poincare crossings, against the reference (DP5 rtol 1e-13; cross-check DOP853)")
    for name, r in refs.items():
        print(f"  {name}: horizon {r['T']:g}, {r['n_crossings']} crossings, reference agreement: final state "
              f"{r['floor_final']:.1e}, section points {r['floor_poincare']:.1e}")
    print(bc.table(lad, [("case", "case", ""), ("solver", "solver", ""), ("method", "method", ""),
                         ("value", "tol/h", ".0e"), ("cpu_s", "CPU s", ".2e"), ("n_steps", "steps", "d"),
                         ("final_err", "final err", ".1e"), ("poincare_err", "section err", ".1e"),
                         ("n_crossings", "cross", "d"), ("status", "status", "")]), flush=True)
    rat = ratio_rows(lad, refs)
    bc.write_csv(out / "point_ratio.csv", rat, RATIO_FIELDS)
    print("\n   SciPy / ours, CPU time at the same error (geometric middle of the common error range; min..max)")
    print(bc.table(rat, [("case", "case", ""), ("peer", "peer", ""), ("ours", "ours", ""), ("metric", "error", ""),
                         ("ratio", "ratio", ".0f"), ("ratio_min", "min", ".0f"), ("ratio_max", "max", ".0f"),
                         ("err_lo", "from err", ".0e"), ("err_hi", "to err", ".0e")]), flush=True)

    if not args.no_startup:
        st = startup_rows()
        bc.write_csv(out / "point_startup.csv", st, STARTUP_FIELDS)
        print("\nD. start-up: " + "; ".join(f"run {r['run']}: {r['wall_s']:.2f} s wall, {r['cpu_s']:.2f} s CPU "
                                          f"(rc {r['returncode']})" for r in st)
              + "  [floor: second run < 2 s]")
    print(f"\nwritten to {out}; benchmark CPU {time.process_time() - t_start:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
