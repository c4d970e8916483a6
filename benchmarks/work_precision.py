"""Work-precision suite: CPU time against the error of lambda1 and of the Poincare points.

Cases (``CASES``): Lorenz (sigma = 16, r = 40, b = 4); the paper's chaotic (Figs. 5/9),
periodic (Fig. 20), quasi-periodic (Fig. 24) and sticking (Fig. 7, stick-slip chaos) points
with the captions' parameters (``CASES`` of ``reproduce/paper.py``); and one point of each
bifurcation family of the scene table, the middle of its swept range (``config/scenes``:
Fig. 12(b) at xi2 = 1.2, Fig. 27 at gamma = 0.3, Fig. 28 at gamma = 0.2), all at eps = 1e3.

Each case integrates the state and one tangent vector over a fixed horizon from the case's
initial condition (no transient), with the case's Poincare section, by

* every method of ``integrators.METHODS`` over its ladder (``bench_common.knob_ladder``: rtol
  for the adaptive methods with atol = rtol / 100, the step h for rk4, delta for the paper's
  rule), and the exact Filippov model (method ``exact``) on the stick-slip cases;
* SciPy's ``solve_ivp`` RK45, DOP853, LSODA and Radau with our compiled RHS (Jacobian
  diag(J, J) for the implicit ones), events with direction, the tangent vector renormalised
  every ``bench_common.DT_RENORM`` time units by restarting the solver;
* JiTCODE's ``jitcode_lyap`` (dopri5, its generated C code), renormalised at the same
  interval (it has no event location: no Poincare error).

Errors are against a reference: our DP5 at rtol 1e-13 (atol 1e-15), cross-checked by SciPy's
DOP853 at the same tolerance; their difference is the floor below which an error is not
resolved (errors are clipped to it). What is compared is the exponent over the horizon from
the same start and the same initial tangent vector: a deterministic number whose error is
integration error only. (The exponent of the attractor differs from it by a sampling error
that shrinks only with the horizon and is the same for every method; for the chaotic cases
the horizon is also bounded by the divergence of nearby orbits, which the floor shows.) The
exact model is a different model: its errors are against its own reference (``exact`` at
rtol 1e-13, checked against rtol 1e-12: the same method, as no second one exists).

Costs are CPU seconds of this process (median over ``--repeats`` interleaved passes over each
ladder, with as many runs as add up to 0.2 s; a run of 2 s or more is timed once,
``bench_common.timed_ladder``), because the machine is shared;
wall-clock medians are in the CSV. Costs at the same error are interpolated in log-log along
each ladder's Pareto-optimal runs (``bench_common.ratio_at_matched_error``).

Floors checked (the issue's): >= 100x SciPy RK45 and >= 10x JiTCODE at the same lambda1 error;
one DP5 step within 1.5x of the bare cost of its 6 stages (RHS + Jacobian + tangent product,
measured in a tight loop at states of the case's orbit); our default settings (method auto,
rtol 1e-8, atol 1e-10) on the Pareto front.

Writes ``wp_runs.csv``, ``wp_summary.csv`` and ``wp_<case>.png`` to ``benchmarks/out/``;
``--write-docs`` also runs the point benchmark and writes ``docs/performance.md`` with the
figures in ``docs/figures/``.

    nice .venv/bin/python benchmarks/work_precision.py [--quick] [--cases lorenz,fig07] [--write-docs]
    stickslip bench work-precision --write-docs
"""
import argparse
import datetime
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402

import bench_common as bc  # noqa: E402
from stickslip_core import __version__  # noqa: E402
from stickslip_core.orbit import resolve_method  # noqa: E402
from stickslip_core.settings import Settings  # noqa: E402
from stickslip_core.systems import get_system  # noqa: E402
from stickslip_core.formatting import plain_text  # noqa: E402

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "reproduce"))
import paper  # noqa: E402  reproduce/paper.py: the captions as data
OUT = HERE / "out"
DOCS = ROOT / "docs"

REF_RTOL = 1e-13
SCIPY_METHODS = ("RK45", "DOP853", "LSODA", "Radau")
SCIPY_LADDER = {"RK45": [1e-4, 1e-6, 1e-8, 1e-10], "DOP853": [1e-5, 1e-7, 1e-9, 1e-11],
                "LSODA": [1e-4, 1e-6, 1e-8, 1e-10], "Radau": [1e-3, 1e-5, 1e-7, 1e-9]}
SCIPY_QUICK = {"RK45": [1e-4, 1e-8], "DOP853": [1e-5, 1e-9], "LSODA": [1e-4, 1e-8], "Radau": [1e-3, 1e-6]}
JITCODE_LADDER = [10.0 ** -k for k in range(4, 12)]
JITCODE_QUICK = [1e-5, 1e-9]
LADDER_STOP_S = 10.0      # a ladder stops at its first run costing more (tighter runs cost more)

RUN_FIELDS = ("case", "solver", "method", "model", "knob", "value", "horizon", "cpu_s", "wall_s", "n_repeat",
              "n_steps", "n_rhs", "n_jac", "lambda1", "lambda1_err", "poincare_err", "final_err", "n_crossings",
              "n_crossings_ref", "default", "status", "message")
SUMMARY_FIELDS = ("case", "label", "horizon", "lambda1_ref", "floor_lambda1", "floor_poincare", "n_crossings_ref",
                  "auto_method", "default_cpu_s", "default_lambda1_err", "default_on_front", "dominated_by",
                  "rk45_ratio", "rk45_at_err", "rk45_ratio_min", "rk45_ratio_max", "rk45_ratio_auto", "dop853_ratio",
                  "lsoda_ratio", "radau_ratio", "jitcode_ratio", "jitcode_at_err", "jitcode_ratio_min",
                  "jitcode_ratio_max", "jitcode_ratio_auto", "dop853_at_err", "lsoda_at_err", "radau_at_err",
                  "stage_ns", "stage_chain_ns", "lean_step_ns", "step_ns", "step_over_bare", "step_over_bare_chain",
                  "step_over_lean", "overhead_ms", "rk45_us_per_step", "dp5_ns_per_rhs",
                  "jitcode_ns_per_rhs", "reference_cpu_s", "suite_cpu_s")


# ---------------------------------------------------------------------------------------------
# Cases

def _paper(name):
    c = paper.case(name)
    return dict(params=dict(c.params), x0=tuple(c.x0), section=c.section)


def _scene_point(scene_name):
    """The middle of the scene's first swept range, with the scene's fixed parameters and IC."""
    from stickslip_core.scene import load_scene
    sc = load_scene(ROOT / "config" / "scenes" / f"{scene_name}.yaml")
    ax = sc.axes[0]
    lo, hi = float(np.min(ax.values)), float(np.max(ax.values))
    value = round(0.5 * (lo + hi), 10)
    params = dict(sc.params)
    params[ax.name] = value
    return dict(params=params, x0=tuple(float(v) for v in sc.x0), section=sc.settings.section or "",
                label_value=f"{ax.name} = {value:g}")


def build_cases():
    """name -> dict(label, system, params, x0, section, horizon, quick horizon)."""
    cases = {
        "lorenz": dict(label="Lorenz, sigma 16, r 40, b 4 (chaotic)", system="lorenz",
                       params=dict(sigma=16.0, r=40.0, b=4.0), x0=None, section="", horizon=10.0, quick=2.0),
        "fig09": dict(label="Figs. 5/9 (the defaults): chaotic, slip only", system="stickslip",
                      **_paper("fig05"), horizon=50.0, quick=5.0),
        "fig20": dict(label="Fig. 20: periodic, sticking", system="stickslip", **_paper("fig20"), horizon=20.0,
                      quick=2.0),
        "fig24": dict(label="Fig. 24: quasi-periodic, sticking", system="stickslip", **_paper("fig24"),
                      horizon=20.0, quick=2.0),
        "fig07": dict(label="Fig. 7: stick-slip chaos (sticking)", system="stickslip", **_paper("fig07"),
                      horizon=10.0, quick=1.0),
    }
    for scene, horizon in (("fig12b", 10.0), ("fig27", 20.0), ("fig28", 10.0)):
        p = _scene_point(scene)
        lv = p.pop("label_value")
        cases[scene] = dict(label=f"{scene} family at {lv}", system="stickslip", **p, horizon=horizon,
                            quick=1.0)
    return cases


QUICK_CASES = ("lorenz", "fig07")


# ---------------------------------------------------------------------------------------------
# Runs

def _errs(res, ref):
    if res["status"] != "ok":
        return float("nan"), float("nan"), float("nan")
    return (abs(res["lambda1"] - ref["lambda1"]), bc.poincare_error(res["poincare"], ref["poincare"]),
            float(np.max(np.abs(res["x_final"] - ref["x_final"]))))


def reference(case):
    """Our DP5 at REF_RTOL, cross-checked by DOP853 at REF_RTOL; the floors are their
    differences (at least 1e-15 relative)."""
    T, sysname = case["horizon_used"], case["system"]
    c0 = time.process_time()
    dp5 = next(m for m in bc.our_methods() if m.name == "dp5")
    ref = bc.run_ours(dp5, sysname, case["params"], case["x0"], T, 1, case["section"], REF_RTOL)
    chk = bc.run_scipy(sysname, case["params"], case["x0"], T, 1, case["section"], "DOP853", REF_RTOL,
                       REF_RTOL * 1e-2)
    dl, dp, dx = _errs(chk, ref)
    tiny = 1e-15 * max(1.0, abs(ref["lambda1"]))
    out = dict(ref=ref, floor_lambda1=max(dl, tiny) if math.isfinite(dl) else tiny,
               floor_poincare=max(dp, 1e-14) if math.isfinite(dp) else 1e-14,
               cpu_s=time.process_time() - c0, check_status=chk["status"])
    ex = [m for m in bc.our_methods() if m.exact]
    if ex and sysname == "stickslip":
        eref = bc.run_ours(ex[0], sysname, case["params"], case["x0"], T, 1, case["section"], REF_RTOL)
        echk = bc.run_ours(ex[0], sysname, case["params"], case["x0"], T, 1, case["section"], REF_RTOL * 10)
        el, ep, _ = _errs(echk, eref)
        out.update(exact_ref=eref, exact_floor_lambda1=max(el, tiny) if math.isfinite(el) else tiny,
                   exact_floor_poincare=max(ep, 1e-14) if math.isfinite(ep) else 1e-14)
    return out


def _row(name, case, solver, method, model, knob, value, res, wall, cpu, nrep, ref):
    rr = ref["exact_ref"] if model == "exact" else ref["ref"]
    le, pe, fe = _errs(res, rr)
    return dict(case=name, solver=solver, method=method, model=model, knob=knob, value=value,
                horizon=case["horizon_used"], cpu_s=cpu, wall_s=wall, n_repeat=nrep, n_steps=res["n_steps"],
                n_rhs=res["n_rhs"], n_jac=res["n_jac"], lambda1=res["lambda1"], lambda1_err=le, poincare_err=pe,
                final_err=fe, n_crossings=len(res["poincare"]), n_crossings_ref=len(rr["poincare"]), default=False,
                status=res["status"], message=res.get("message", ""))


def run_case(name, case, args, jit):
    rows = []
    quick = args.quick
    budget = 2.0 if quick else 30.0
    ref = reference(case)
    T, sysname, params, x0, sec = case["horizon_used"], case["system"], case["params"], case["x0"], case["section"]
    sysm = get_system(sysname)
    full_params = sysm.params(params)
    auto = resolve_method(sysm, full_params, Settings(exponents=1))

    def ladder(values, fn, solver, method, model, knob):
        timed = bc.timed_ladder(values, fn, repeats=1 if quick else args.repeats, min_total=0.0 if quick else 0.2,
                                stop=lambda res, cpu: res["status"] in ("budget", "max_wall") or cpu > LADDER_STOP_S)
        for v, res, wall, cpu, nrep in timed:
            rows.append(_row(name, case, solver, method, model, knob, v, res, wall, cpu, nrep, ref))

    for meth in bc.our_methods():
        if meth.exact and sysname != "stickslip":
            continue
        vals = bc.knob_ladder(meth, sysname, full_params, quick)
        if meth.name == auto and not any(abs(v - 1e-8) < 1e-20 for v in vals):
            vals = sorted(vals + [1e-8], reverse=True)       # the default settings' run
        ladder(vals, lambda v, meth=meth: bc.run_ours(meth, sysname, params, x0, T, 1, sec, v, max_wall=budget),
               "ours", meth.name, "exact" if meth.exact else "smoothed", meth.kind)
    for i, r in enumerate(rows):
        if r["method"] == auto and r["knob"] == "rtol" and abs(r["value"] - 1e-8) < 1e-20:
            rows[i]["default"] = True
    for meth in SCIPY_METHODS:
        vals = (SCIPY_QUICK if quick else SCIPY_LADDER)[meth]
        ladder(vals, lambda v, meth=meth: bc.run_scipy(sysname, params, x0, T, 1, sec, meth, v, v * 1e-2,
                                                       budget_s=budget),
               "scipy", meth, "smoothed", "rtol")
    if jit is not None and jit.get(sysname) is not None and jit[sysname].available:
        J = jit[sysname]
        ladder(JITCODE_QUICK if quick else JITCODE_LADDER,
               lambda v: J.run(params, x0, T, v, v * 1e-2, budget_s=budget), "jitcode", "jitcode_dopri5",
               "smoothed", "rtol")
    return rows, ref, auto


def summarise(name, case, rows, ref, auto, bare):
    fl, fp = ref["floor_lambda1"], ref["floor_poincare"]
    sm = [r for r in rows if r["model"] == "smoothed" and r["status"] == "ok" and math.isfinite(r["lambda1_err"])]

    def pts(sel):
        return [r["lambda1_err"] for r in sel], [r["cpu_s"] for r in sel]
    ours = pts([r for r in sm if r["solver"] == "ours"])
    ours_auto = pts([r for r in sm if r["solver"] == "ours" and r["method"] == auto])
    out = dict(case=name, label=case["label"], horizon=case["horizon_used"], lambda1_ref=ref["ref"]["lambda1"],
               floor_lambda1=fl, floor_poincare=fp, n_crossings_ref=len(ref["ref"]["poincare"]), auto_method=auto,
               reference_cpu_s=ref["cpu_s"])
    for peer, key in (("RK45", "rk45"), ("DOP853", "dop853"), ("LSODA", "lsoda"), ("Radau", "radau"),
                      ("jitcode_dopri5", "jitcode")):
        p = pts([r for r in sm if r["method"] == peer])
        q = bc.ratio_at_matched_error(ours, p, 2 * fl)
        out[f"{key}_ratio"] = q["geo"]
        out[f"{key}_at_err"] = math.sqrt(q["e_lo"] * q["e_hi"]) if q["kind"] != "none" else float("nan")
        if key in ("rk45", "jitcode"):
            out[f"{key}_ratio_min"], out[f"{key}_ratio_max"] = q["lo"], q["hi"]
            out[f"{key}_ratio_auto"] = bc.ratio_at_matched_error(ours_auto, p, 2 * fl)["geo"]
    # the default run and the Pareto front of every smoothed-model run
    d = [r for r in rows if r["default"]]
    if d:
        d = d[0]
        out.update(default_cpu_s=d["cpu_s"], default_lambda1_err=d["lambda1_err"])
        e_d = max(d["lambda1_err"], 2 * fl)
        # dominated: as accurate and 25% cheaper, or 10x more accurate and 10% cheaper (margins
        # for the timing noise of a shared machine)
        dom = [r for r in sm if r is not d and
               ((max(r["lambda1_err"], 2 * fl) <= e_d and r["cpu_s"] < d["cpu_s"] / 1.25) or
                (max(r["lambda1_err"], 2 * fl) < e_d / 10 and r["cpu_s"] < d["cpu_s"] / 1.1))]
        out["default_on_front"] = bool(d["status"] == "ok" and not dom)
        out["dominated_by"] = "; ".join(f"{r['method']} {r['knob']}={r['value']:.0e} ({r['cpu_s']:.2g} s, "
                                        f"err {r['lambda1_err']:.1e})" for r in dom[:3])
    if bare:
        out.update(stage_ns=bare["stage_ns"], stage_chain_ns=bare["stage_chain_ns"], step_ns=bare["step_ns"],
                   lean_step_ns=bare["lean_ns"], step_over_bare=bare["step_ns"] / (6 * bare["stage_ns"]),
                   step_over_bare_chain=bare["step_ns"] / (6 * bare["stage_chain_ns"]),
                   step_over_lean=bare["step_ns"] / bare["lean_ns"], overhead_ms=bare["overhead_ms"])

    def per(sel, key):
        v = [r["cpu_s"] / r[key] for r in sel if r["status"] == "ok" and r[key] > 0]
        return float(np.median(v)) if v else float("nan")
    out["rk45_us_per_step"] = per([r for r in rows if r["method"] == "RK45"], "n_steps") * 1e6
    out["dp5_ns_per_rhs"] = per([r for r in rows if r["method"] == "dp5"], "n_rhs") * 1e9
    out["jitcode_ns_per_rhs"] = per([r for r in rows if r["method"] == "jitcode_dopri5"], "n_rhs") * 1e9
    return out


def step_cost(case, quick):
    """CPU ns per attempted DP5 step (one tangent vector, rtol 1e-8) on a run of ~1e5 steps
    (1e4 quick), the least of 3; and the bare cost of one stage at states of the same orbit."""
    from stickslip_core.orbit import run_orbit
    sysname, params, x0 = case["system"], case["params"], case["x0"]
    target = 1e4 if quick else 1e5
    s = Settings(method="dp5", transient=0.0, time=1.0, exponents=1, n_history=2, n_batches=2)
    probe = run_orbit(sysname, params, x0, s)
    T = max(1.0, target / max(probe.stats["n_steps"], 1))
    s = Settings(method="dp5", transient=0.0, time=T, exponents=1, n_history=2, n_batches=2)
    best = math.inf
    for _ in range(1 if quick else 3):
        c0 = time.process_time()
        run = run_orbit(sysname, params, x0, s)
        best = min(best, time.process_time() - c0)
    bare = bc.bare_costs(sysname, params, m_list=(1,), N=100_000 if quick else 1_000_000, x0=x0,
                         repeats=2 if quick else 5)
    lean, _ = bc.lean_dp5_ns(sysname, params, x0, 1, T=T, repeats=1 if quick else 3)
    # the fixed cost of one point (set-up, segments, exponents), from a run of a few steps
    dp5 = next(m for m in bc.our_methods() if m.name == "dp5")
    _, _, c_fixed, _ = bc.timed(lambda: bc.run_ours(dp5, sysname, params, x0, 1e-6, 1, case["section"], 1e-8),
                                repeats=3 if quick else 9, min_total=0.0)
    return dict(stage_ns=bare["stage_m1_ns"], stage_chain_ns=bare["stage_chain_m1_ns"], lean_ns=lean,
                step_ns=best / run.stats["n_steps"] * 1e9, overhead_ms=c_fixed * 1e3)


# ---------------------------------------------------------------------------------------------
# Figures

STYLE = {"ours": dict(ls="-", lw=1.8), "scipy": dict(ls="--", lw=1.2), "jitcode": dict(ls=":", lw=1.6)}


def plot_case(name, case, rows, ref, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.6))
    methods = []
    for r in rows:
        key = (r["solver"], r["method"], r["model"])
        if key not in methods:
            methods.append(key)
    colours = [plt.get_cmap("tab20")(i) for i in (0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 1, 3, 5, 7, 9, 11, 13, 15)]

    def cmap(i):
        return colours[i % len(colours)]
    for k, (solver, method, model) in enumerate(methods):
        sel = [r for r in rows if (r["solver"], r["method"], r["model"]) == (solver, method, model)
               and r["status"] == "ok"]
        if not sel:
            continue
        fl = (ref.get("exact_floor_lambda1") or 1e-15) if model == "exact" else ref["floor_lambda1"]
        fp = (ref.get("exact_floor_poincare") or 1e-14) if model == "exact" else ref["floor_poincare"]
        style = dict(STYLE[solver])
        if model == "exact":
            style.update(ls="-.", lw=1.2)
        label = method + (" (exact model, own reference)" if model == "exact" else "") + \
            ("" if solver == "ours" else f" [{solver}]")
        for ax, key, floor in ((axes[0], "lambda1_err", fl), (axes[1], "poincare_err", fp)):
            e = np.array([max(r[key], floor) for r in sel])
            c = np.array([r["cpu_s"] for r in sel])
            if not np.any(np.isfinite(e)):
                continue
            ax.loglog(e, c, marker="o", ms=4, color=cmap(k), label=label, **style)
            for r in sel:
                if r["default"]:
                    ax.loglog([max(r[key], floor)], [r["cpu_s"]], marker="*", ms=16, color=cmap(k),
                              mec="k", ls="none", zorder=5)
    for ax, floor, what in ((axes[0], ref["floor_lambda1"], "lambda1"), (axes[1], ref["floor_poincare"],
                                                                         "Poincare points")):
        ax.axvline(floor, color="0.6", ls=":", lw=1)
        ax.set_xlabel(f"error of {what} (max abs; the dotted line: reference agreement)")
        ax.set_ylabel("CPU s (median)")
        ax.grid(True, which="major", alpha=0.3)
    axes[0].set_title(f"{name}: {case['label']}, horizon {case['horizon_used']:g}", fontsize=9, loc="left")
    axes[1].set_title("star: our default settings (auto, rtol 1e-8, atol 1e-10)", fontsize=9, loc="left")
    if not any(r["status"] == "ok" and math.isfinite(r["poincare_err"]) for r in rows):
        axes[1].text(0.5, 0.5, "no section crossing within the horizon", ha="center", va="center",
                     transform=axes[1].transAxes)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=7, loc="center right", frameon=False)
    fig.tight_layout(rect=(0, 0, 0.78, 1))
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


# ---------------------------------------------------------------------------------------------
# Docs

def _md_runs(rows):
    cols = [("solver", "solver", ""), ("method", "method", ""), ("knob", "knob", ""), ("value", "value", ".0e"),
            ("cpu_s", "CPU s", ".3g"), ("n_steps", "steps", "d"), ("n_rhs", "RHS evals", "d"),
            ("lambda1", "lambda1", ".6f"), ("lambda1_err", "lambda1 err", ".1e"),
            ("poincare_err", "section err", ".1e"), ("n_crossings", "crossings", "d"), ("status", "status", "")]
    rr = [dict(r, method=r["method"] + (" (default)" if r["default"] else "")) for r in rows]
    return bc.table([dict(r, n_steps=r["n_steps"] if r["n_steps"] >= 0 else float("nan"),
                          n_rhs=r["n_rhs"] if r["n_rhs"] >= 0 else float("nan")) for r in rr], cols, markdown=True)


def write_docs(path, cases, summaries, all_rows, refs, point_dir, meta):
    suite_cpu, jit_note = meta["suite_cpu_s"], meta["jitcode"]
    s_cols = [("case", "case", ""), ("horizon", "T", "g"), ("lambda1_ref", "lambda1(T)", ".5f"),
              ("floor_lambda1", "ref. agreement", ".0e"), ("auto_method", "auto", ""),
              ("rk45_ratio", "RK45 / ours", ".0f"), ("rk45_at_err", "at error", ".0e"),
              ("rk45_ratio_auto", "RK45 / auto", ".0f"),
              ("dop853_ratio", "DOP853 / ours", ".0f"), ("lsoda_ratio", "LSODA / ours", ".0f"),
              ("radau_ratio", "Radau / ours", ".0f"), ("jitcode_ratio", "JiTCODE / ours", ".1f"),
              ("jitcode_at_err", "at error", ".0e"),
              ("jitcode_ratio_auto", "JiTCODE / auto", ".1f"), ("default_on_front", "default on front", ""),
              ("step_over_bare", "DP5 step / 6 stages", ".2f"), ("step_over_bare_chain", "/ 6 chained", ".2f"),
              ("step_over_lean", "/ lean DP5", ".2f")]
    now = meta["date"]
    L = ["# Performance: speed against error", "",
         f"Generated by `stickslip bench work-precision --write-docs` on {now} (stickslip {meta['version']}; "
         f"{meta['machine']}{'; QUICK smoke run, not the real figures' if meta.get('quick') else ''}). "
         "Every figure here comes with the error it was bought at. The scripts are "
         "`benchmarks/point.py` and `benchmarks/work_precision.py` (their docstrings define every column); the raw "
         "numbers are in `benchmarks/out/*.csv`.", "",
         "How to read the numbers:", "",
         "* Costs are CPU seconds of one process on one core (`time.process_time`): the median over 3 passes "
         "over each ladder (interleaved, so that a burst of load from other processes does not hit every repeat "
         "of one run), with as many runs of a point as add up to 0.2 s; a run of 2 s or more is timed once. The "
         "machine is shared by several processes on 2 cores, so wall-clock time is up to 3x larger and noisy; "
         "the CSV files have both.",
         "* `ours` is the Pareto front of all our methods on the smoothed model; `auto` is the ladder of the method "
         "that `method = auto` picks for the case (`orbit.resolve_method`). A ratio `X / ours` is X's CPU time "
         "over ours at the same error, interpolated in log-log along both ladders' Pareto-optimal runs, at the "
         "geometric middle of the error range both ladders' Pareto fronts cover (`at error`; the CSV has the "
         "minimum and maximum ratio over that range); errors below twice the reference agreement count as equal. "
         "Where the ranges do not overlap, the ratio is that of the cheapest runs reaching the larger of the two "
         "smallest errors. On the sticking cases the explicit methods' steps are set by stability, not by the "
         "tolerance, so their errors are tiny at every tolerance and the comparison with them happens at those "
         "errors. `-`: the peer did not run or failed.",
         "* The error of lambda1 is that of the exponent over the horizon T from the case's start with the same "
         "initial tangent vector, against a reference (our DP5 at rtol 1e-13, cross-checked by SciPy's DOP853 at "
         "1e-13; `ref. agreement` is their difference, the floor below which errors are not resolved). This is "
         "integration error alone. The exponent of the attractor differs from lambda1(T) by a sampling error "
         "that shrinks only with T, is the same for every method and is not what is compared here; the horizons "
         "are short because the chaotic cases' references diverge from each other beyond them and because the "
         "peers are slow on the sticking cases.",
         "* Peers get our compiled RHS and Jacobian (numba) and renormalise their tangent vector every "
         f"{bc.DT_RENORM:g} time units (SciPy: the solver restarts there from its last step size; JiTCODE: one "
         "`integrate` call per interval, its documented way). Ours re-orthonormalises every step. With one "
         "tangent vector the schedule does not change lambda1; it only keeps the vector's norm in range.",
         f"* JiTCODE: {jit_note}", ""]
    L += ["## Summary (work-precision, lambda1 error)", "", bc.table(summaries, s_cols, markdown=True), ""]
    L += _floors_text(summaries)
    L += _why_text(summaries, all_rows, point_dir)
    L += _point_section(point_dir)
    L += ["## Work-precision per case", ""]
    for name, case in cases.items():
        rows = [r for r in all_rows if r["case"] == name]
        sm = next(s for s in summaries if s["case"] == name)
        ref = refs[name]
        L += [f"### {name}: {case['label']}", "",
              f"Parameters {_params_text(case)}; section "
              f"`{case['section'] or get_system(case['system']).default_section}`; "
              f"horizon T = {case['horizon_used']:g}, no transient. Reference lambda1(T) = {sm['lambda1_ref']:.10f}, "
              f"{sm['n_crossings_ref']} section points; the two references agree to {sm['floor_lambda1']:.1e} "
              f"(lambda1) and {sm['floor_poincare']:.1e} (section points)"
              + (f"; the exact model's reference lambda1(T) = {ref['exact_lambda1']:.6f}"
                 if ref.get("exact_lambda1") is not None else "") + ". Default settings: "
              + (f"{sm.get('default_cpu_s', float('nan')):.3g} s, lambda1 error "
                 f"{sm.get('default_lambda1_err', float('nan')):.1e}, "
                 + ("on the Pareto front." if sm.get("default_on_front") else
                    f"not on the Pareto front (dominated by {sm.get('dominated_by')}).")), "",
              f"![{name}](figures/wp_{name}.png)", "", "<details><summary>All runs</summary>", "",
              _md_runs(rows), "", "</details>", ""]
    L += ["## Method", "",
          "Regenerate everything (about 15 minutes of one core): `stickslip bench work-precision --write-docs` "
          "(it runs `stickslip bench point` first). A smoke run of both: `--quick` (seconds; `tests/test_bench.py`).",
          f"The work-precision suite took {suite_cpu:.0f} CPU s in this run.", ""]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(L) + "\n")
    return path


def _params_text(case):
    p = case["params"] or {}
    return ", ".join(f"{k}={v:g}" for k, v in p.items()) + (f"; x0 = {tuple(case['x0'])}" if case["x0"] else "")


def _floors_text(summaries):
    def line(ok, text):
        return f"* {'met' if ok else '**missed**'}: {text}"
    out = ["Floors (from the issues), per case:", ""]
    r = [s.get("rk45_ratio", float("nan")) for s in summaries]
    j = [s.get("jitcode_ratio", float("nan")) for s in summaries]
    st = [s.get("step_over_bare", float("nan")) for s in summaries]
    de = [bool(s.get("default_on_front")) for s in summaries]

    def cases_where(vals, pred):
        return ", ".join(f"{s['case']} ({v:.3g})" for s, v in zip(summaries, vals) if math.isfinite(v) and pred(v))
    out.append(line(all(v >= 100 for v in r if math.isfinite(v)),
                    f">= 100x SciPy RK45 at the same lambda1 error: below in "
                    f"{cases_where(r, lambda v: v < 100) or 'none'};"
                    f" at or above in {cases_where(r, lambda v: v >= 100) or 'none'}."))
    out.append(line(all(v >= 10 for v in j if math.isfinite(v)),
                    f">= 10x JiTCODE at the same lambda1 error: below in {cases_where(j, lambda v: v < 10) or 'none'};"
                    f" at or above in {cases_where(j, lambda v: v >= 10) or 'none'}."))
    sc = [s.get("step_over_bare_chain", float("nan")) for s in summaries]
    out.append(line(all(v <= 1.5 for v in st if math.isfinite(v)),
                    f"a DP5 step within 1.5x of its bare evaluations (one tangent vector, 6 independent stages): "
                    f"above in {cases_where(st, lambda v: v > 1.5) or 'none'}; within in "
                    f"{cases_where(st, lambda v: v <= 1.5) or 'none'}. Against 6 chained stages (the latency a step "
                    f"cannot avoid): above in {cases_where(sc, lambda v: v > 1.5) or 'none'}; within in "
                    f"{cases_where(sc, lambda v: v <= 1.5) or 'none'}."))
    out.append(line(all(de), "our default settings on the Pareto front: off the front in "
                    + (", ".join(s["case"] for s, d in zip(summaries, de) if not d) or "none") + "."))
    out.append("")
    return out


def _median(vals):
    v = [x for x in vals if isinstance(x, (int, float)) and math.isfinite(x)]
    return float(np.median(v)) if v else float("nan")


def _why_text(summaries, rows, point_dir):
    """Where the floors are missed, why: the measured quantities that explain each ratio."""
    import csv
    kern = []
    p = Path(point_dir) / "point_kernels.csv"
    if p.exists():
        with open(p) as fh:
            kern = [{k: (float(v) if k not in ("system",) else v) for k, v in r.items()} for r in csv.DictReader(fh)]
    rk_us = _median([s.get("rk45_us_per_step") for s in summaries])
    step_ns = _median([s.get("step_ns") for s in summaries])
    ov = _median([s.get("overhead_ms") for s in summaries])
    same = []
    for s in summaries:
        a = [r for r in rows if r["case"] == s["case"] and r["method"] == "dp5" and r["value"] == 1e-8]
        b = [r for r in rows if r["case"] == s["case"] and r["method"] == "RK45" and r["value"] == 1e-8]
        if a and b and a[0]["n_steps"] > 0 and b[0]["n_steps"] > 0:
            same.append(f"{s['case']} {a[0]['n_steps']} / {b[0]['n_steps']}")
    jr = [(s["case"], s.get("jitcode_ratio")) for s in summaries]
    stiff = [s for s in summaries if s.get("auto_method") not in ("dp5", None)]
    L = ["### Why, where a floor is missed (measured, this run)", ""]
    L.append(f"* SciPy RK45 is the same Dormand-Prince 5(4) pair with a similar controller, so at the same "
             f"tolerance it takes about the same steps (DP5 / RK45 steps at rtol 1e-8: {', '.join(same) or '-'}), "
             f"and the ratio at the same error is the ratio of the costs per step: RK45 spends a median "
             f"{rk_us:.0f} us of CPU per step (six calls from Python into the compiled RHS, array allocation, its "
             f"Python step and event logic), ours {step_ns:.0f} ns (one tangent vector). That bounds the ratio at "
             f"about {rk_us * 1e3 / step_ns:.0f}x for explicit methods on both sides; more needs fewer steps, i.e. "
             "the stiff solver where a mass sticks (the cases where `auto` is not dp5: "
             + (", ".join(f"{s['case']} ({s['auto_method']}, RK45 / ours {s.get('rk45_ratio', float('nan')):.0f}x)"
                          for s in stiff) or "none") + ").")
    L.append("* JiTCODE runs Hairer's DOPRI5 (Fortran, through SciPy's `ode`) on C code generated for the "
             "extended system: the same method as our DP5, compiled as ours is. On the same steps it costs the "
             f"same to within the per-step overheads (ns of CPU per RHS evaluation, median over the ladders: ours "
             f"{_median([s.get('dp5_ns_per_rhs') for s in summaries]):.0f}, JiTCODE "
             f"{_median([s.get('jitcode_ns_per_rhs') for s in summaries]):.0f}), so a factor 10 cannot come from "
             "the explicit step; it can only come from a better method for the problem (a stiff solver on the "
             "sticking cases). Ratios: " + (", ".join(f"{c} {v:.1f}" for c, v in jr if v is not None and
                                                       math.isfinite(v)) or "-") + ".")
    if kern:
        lz = [k for k in kern if k["system"] == "lorenz" and int(k["m"]) == 1]
        ss = [k for k in kern if k["system"] == "stickslip" and int(k["m"]) == 1]
        if lz and ss:
            def d(k):
                return (f"6 stages {k['bare_step_ns']:.0f} ns independent / {k['bare_step_chain_ns']:.0f} ns chained, "
                        f"RK arithmetic {k['arith_ns']:.0f} ns ({k['arith_vec_ns']:.0f} ns vectorisable), lean DP5 "
                        f"step {k['lean_step_ns']:.0f} ns, our driver's step {k['step_ns']:.0f} ns")
            lz, ss = lz[0], ss[0]

            def rest(k):
                return k["lean_step_ns"] - k["bare_step_ns"] - k["arith_ns"]

            def least(k):
                return (k["bare_step_ns"] + k["arith_vec_ns"] + max(rest(k), 0.0)) / k["bare_step_ns"]
            L.append(
                "* A DP5 step (one tangent vector) against its bare evaluations, point benchmark: Lorenz: " + d(lz)
                + "; the stick-slip model (Fig. 9): " + d(ss) + ". "
                + ("Chained and independent evaluations cost about the same, so the stages' dependence on each "
                   "other is not what costs. " if max(lz["bare_step_chain_ns"] / lz["bare_step_ns"],
                                                      ss["bare_step_chain_ns"] / ss["bare_step_ns"]) < 1.2 else
                   "Chained evaluations cost more than independent ones: the stages' dependence on each other "
                   "(latency) is part of the cost. ")
                + "The driver is within "
                f"{lz['step_over_lean']:.2f}x (Lorenz) and {ss['step_over_lean']:.2f}x (stick-slip) of the lean "
                "loop of the same method, so its own extras (sections, stick times, the divergence integral, "
                "segment bookkeeping) are small. The lean loop is 6 stages + RK arithmetic + a rest of "
                f"{rest(lz):.0f} ns (Lorenz) and {rest(ss):.0f} ns (stick-slip): the controller's factors, the "
                "tangent vector's norm, logarithm and division, the product J v for the next step. Even with "
                "the arithmetic vectorised a step costs at least "
                f"{least(lz):.2f}x (Lorenz) and {least(ss):.2f}x (stick-slip) of its evaluations"
                + ("" if max(least(lz), least(ss)) <= 1.5 else
                   ": where that exceeds 1.5 the floor is out of reach for an error-controlled RK step on that "
                   "RHS")
                + (", and within reach where it does not (the stick-slip model)" if least(ss) <= 1.5 < least(lz)
                   else "") + ". The arithmetic is "
                f"{lz['arith_ns'] / max(lz['arith_vec_ns'], 1e-9):.1f}x (Lorenz) and "
                f"{ss['arith_ns'] / max(ss['arith_vec_ns'], 1e-9):.1f}x (stick-slip) dearer in the benchmark's "
                "component-outer loop than stage-outer over contiguous rows of K, the order `integrators/erk.py` "
                "uses (skipping the tableau's zero coefficients); the stick-slip model's stages evaluate RHS and "
                "Jacobian together (`rhs_jac`: each arctangent once).")
    L.append(f"* Every point has a fixed cost of about {ov:.2f} ms of CPU (settings validation, the start frame's "
             "QR, one `advance` call per history segment with its allocations, the exponents' batch means), "
             "which the short horizons here make visible against the compiled peers.")
    L.append("")
    return L


def _kernel_columns():
    import point
    return point.KERNEL_COLUMNS


def _point_section(point_dir):
    import csv
    point_dir = Path(point_dir)

    def read(name):
        p = point_dir / name
        if not p.exists():
            return []
        with open(p) as fh:
            rows = list(csv.DictReader(fh))
        for r in rows:
            for k, v in r.items():
                try:
                    r[k] = int(v)
                except (TypeError, ValueError):
                    try:
                        r[k] = float(v)
                    except (TypeError, ValueError):
                        pass
        return rows
    kern, tim, rat, st, lad = (read(f"point_{n}.csv") for n in ("kernels", "time", "ratio", "startup", "ladder"))
    if not kern:
        return ["## Point benchmark", "", "(not run: `stickslip bench point`)", ""]
    L = ["## Point benchmark (`stickslip bench point`)", "",
         "The Fig. 9 point (the `stickslip` defaults, eps = 1e3) and Lorenz (sigma 16, r 40, b 4).", "",
         "Kernels: ns of CPU per evaluation, the least of 5 tight numba loops over `systems.kernels.rhs/jac` at 64 "
         "states along the orbit; a stage is what one stage of the extended system needs (RHS, and with m tangent "
         "vectors also the Jacobian, m products J v and the trace; m = 0 evaluates the RHS alone), `stage` with "
         "independent inputs (throughput), `stage chained` with each input depending on the previous output (the "
         "latency a step's stages pay, each needing the one before); `6 stages` / `6 chained` is the bare cost of "
         "a DP5 step (FSAL: 6 new stages per step); `RK arith` is the rest of a step's arithmetic (stage sums, "
         "error norm, copies) in the loop order of `integrators/erk.py`, `arith (vec)` the same in the "
         "vectorisable order (stage outer, component inner); `lean DP5 step` a minimal adaptive DP5 that takes "
         "the driver's steps to the last bit, without its sections, stick times, divergence integral and "
         "segments (`bench_common._lean_dp5`, checked bitwise by `tests/test_bench.py`); "
         "`driver step` the measured CPU time per attempted DP5 step of `integrators/driver.py`.", "",
         bc.table(kern, _kernel_columns(), markdown=True), "",
         "Time per point at the default settings (transient 500, time 2000, rtol 1e-8, atol 1e-10), CPU s:", "",
         bc.table(tim, [("case", "case", ""), ("system", "system", ""), ("method", "method", ""), ("m", "m", "d"),
                        ("cpu_s", "CPU s", ".3g"), ("n_steps", "steps", "d"), ("steps_per_s", "steps/s", ".3g"),
                        ("status", "status", "")], markdown=True), "",
         "The state alone with Poincare crossings against SciPy at the same error (final state or section points, "
         "max abs difference; reference DP5 at rtol 1e-13 cross-checked by DOP853; horizons "
         + ", ".join(f"{c} {h:g}" for c, h in sorted({(r['case'], r['horizon']) for r in lad}))
         + " time units, short because the orbits are chaotic; `ours` = dp5):", "",
         bc.table([r for r in rat if r["ours"] == "dp5"],
                  [("case", "case", ""), ("peer", "SciPy", ""), ("metric", "error of", ""),
                   ("ratio", "SciPy / dp5", ".0f"), ("ratio_min", "min", ".0f"), ("ratio_max", "max", ".0f"),
                   ("err_lo", "error from", ".0e"), ("err_hi", "to", ".0e")], markdown=True), ""]
    if st:
        L += ["Start-up, the whole process `stickslip point --time 10 --transient 0` (floor: the second run under "
              "2 s): " + "; ".join(f"run {r['run']}: {r['wall_s']:.2f} s wall" +
                                   (f", {r['cpu_s']:.2f} s CPU" if isinstance(r.get('cpu_s'), float) else "")
                                   for r in st) + ".", ""]
    if lad:
        L += ["<details><summary>Point benchmark ladders</summary>", "",
              bc.table(lad, [("case", "case", ""), ("solver", "solver", ""), ("method", "method", ""),
                             ("value", "tol / h", ".0e"), ("cpu_s", "CPU s", ".3g"), ("n_steps", "steps", "d"),
                             ("final_err", "final err", ".1e"), ("poincare_err", "section err", ".1e"),
                             ("n_crossings", "crossings", "d"), ("status", "status", "")], markdown=True),
              "", "</details>", ""]
    return L


# ---------------------------------------------------------------------------------------------

def _load_csv(path):
    import csv
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    for r in rows:
        for k, v in r.items():
            if v in ("True", "False"):
                r[k] = v == "True"
                continue
            for conv in (int, float):
                try:
                    r[k] = conv(v)
                    break
                except (TypeError, ValueError):
                    pass
            if r[k] == "":
                r[k] = float("nan")
    return rows


def docs_only(args, cases, out, point_dir):
    """Redraw the figures and rewrite docs/performance.md from an earlier run's files."""
    import json
    meta = json.loads((out / "wp_meta.json").read_text())
    rows = _load_csv(out / "wp_runs.csv")
    summaries = _load_csv(out / "wp_summary.csv")
    names = [s["case"] for s in summaries]
    cases = {n: dict(cases[n], horizon_used=next(s["horizon"] for s in summaries if s["case"] == n)) for n in names}
    refs = {n: dict(meta["cases"][n]) for n in names}
    figdir = Path(args.docs).parent / "figures"
    for n in names:
        plot_case(n, cases[n], [r for r in rows if r["case"] == n], refs[n], figdir / f"wp_{n}.png")
    p = write_docs(Path(args.docs), cases, summaries, rows, refs, point_dir, meta)
    print(f"written {p} (from {out})")
    return 0


def build_parser():
    ap = argparse.ArgumentParser(prog="stickslip bench work-precision", description=plain_text(__doc__.split("\n\n")[0]))
    ap.add_argument("--quick", action="store_true", help="two cases, short horizons and ladders (a smoke run)")
    ap.add_argument("--cases", help="comma-separated subset of the cases")
    ap.add_argument("--out", default=str(OUT), help="directory of the CSV files and figures (default benchmarks/out)")
    ap.add_argument("--repeats", type=int, default=3, help="timing repeats, the median is kept (default 3)")
    ap.add_argument("--no-jitcode", action="store_true", help="leave JiTCODE out")
    ap.add_argument("--write-docs", action="store_true",
                    help="also run the point benchmark and write docs/performance.md (figures in docs/figures/)")
    ap.add_argument("--docs", default=str(DOCS / "performance.md"), help="where --write-docs writes")
    ap.add_argument("--docs-only", action="store_true",
                    help="with --write-docs: no runs; redraw the figures and rewrite the page from the CSV files "
                         "of an earlier run in --out (and the point benchmark's there or in --point-from)")
    ap.add_argument("--point-from", metavar="DIR",
                    help="with --write-docs: take the point benchmark's CSV files from DIR instead of running it")
    return ap


def warm_up(cases):
    """Compile or load every kernel before anything is timed."""
    for case in cases.values():
        for meth in bc.our_methods():
            if meth.exact and case["system"] != "stickslip":
                continue
            v = bc.knob_ladder(meth, case["system"], get_system(case["system"]).params(case["params"]), True)[0]
            bc.run_ours(meth, case["system"], case["params"], case["x0"], 0.01, 1, case["section"], v)
        sysm = get_system(case["system"])
        z = np.concatenate([sysm.initial_state(case["x0"])] * 2)
        p = sysm.param_vector(sysm.params(case["params"]))
        bc._ext_rhs(sysm.sid, z, p, sysm.dim, 1), bc._ext_jac(sysm.sid, z, p, sysm.dim, 1)


def main(argv=None):
    args = build_parser().parse_args(argv)
    out = Path(args.out)
    c_start = time.process_time()
    cases = build_cases()
    names = args.cases.split(",") if args.cases else (list(QUICK_CASES) if args.quick else list(cases))
    unknown = [n for n in names if n not in cases]
    if unknown:
        raise SystemExit(f"unknown case(s) {', '.join(unknown)}; known: {', '.join(cases)}")
    cases = {n: dict(cases[n], horizon_used=cases[n]["quick"] if args.quick else cases[n]["horizon"]) for n in names}
    point_dir = Path(args.point_from) if args.point_from else out
    if args.docs_only:
        return docs_only(args, cases, out, point_dir)
    if args.write_docs and not args.point_from:
        import point
        point.main(["--out", str(out)] + (["--quick"] if args.quick else []))
    print(f"work-precision suite ({'quick' if args.quick else 'full'}): {', '.join(names)}; {bc.machine_note()}",
          flush=True)
    warm_up(cases)
    jit, jit_note = None, "left out (--no-jitcode)."
    if not args.no_jitcode:
        jit = {}
        for sysname in sorted({c["system"] for c in cases.values()}):
            jit[sysname] = bc.Jitcode(sysname)
        okj = [s for s, j in jit.items() if j.available]
        bad = [f"{s}: {j.why}" for s, j in jit.items() if not j.available]
        jit_note = (f"jitcode_lyap with SciPy's dopri5 (Hairer's DOPRI5), C code generated without SymPy's simplify "
                    f"(compile {', '.join(f'{s} {jit[s].compile_s:.1f} s' for s in okj)}); |w| in the friction law is "
                    "written sqrt(w^2 + 1e-300) because SymEngine cannot differentiate abs() (the same "
                    "values; derivative sgn(w), 0 at w = 0, as ours)." if okj else "")
        if bad:
            jit_note += " Not available: " + "; ".join(bad)
    all_rows, summaries, refs = [], [], {}
    for name, case in cases.items():
        c0 = time.process_time()
        rows, ref, auto = run_case(name, case, args, jit)
        s = summarise(name, case, rows, ref, auto, step_cost(case, args.quick))
        s["suite_cpu_s"] = time.process_time() - c0
        summaries.append(s)
        refs[name] = ref
        all_rows += rows
        plot_case(name, case, rows, ref, out / f"wp_{name}.png")
        if args.write_docs:
            plot_case(name, case, rows, ref, Path(args.docs).parent / "figures" / f"wp_{name}.png")
        print(f"\n{name}: {case['label']}; T = {case['horizon_used']:g}, lambda1(T) = {ref['ref']['lambda1']:.8f}, "
              f"reference agreement {ref['floor_lambda1']:.1e} (section {ref['floor_poincare']:.1e}); "
              f"{s['suite_cpu_s']:.0f} CPU s", flush=True)
        print(bc.table(rows, [("solver", "solver", ""), ("method", "method", ""), ("value", "tol/h", ".0e"),
                              ("cpu_s", "CPU s", ".2e"), ("n_steps", "steps", "d"), ("lambda1_err", "l1 err", ".1e"),
                              ("poincare_err", "sec err", ".1e"), ("n_crossings", "cross", "d"),
                              ("default", "default", ""), ("status", "status", "")]), flush=True)
    bc.write_csv(out / "wp_runs.csv", all_rows, RUN_FIELDS)
    bc.write_csv(out / "wp_summary.csv", summaries, SUMMARY_FIELDS)
    suite = time.process_time() - c_start
    print("\nsummary: CPU-time ratios at the same lambda1 error (peer / ours; ours = front of our methods)")
    print(bc.table(summaries, [("case", "case", ""), ("horizon", "T", "g"), ("floor_lambda1", "floor", ".0e"),
                               ("auto_method", "auto", ""), ("rk45_ratio", "RK45", ".0f"),
                               ("rk45_ratio_auto", "RK45/auto", ".0f"), ("dop853_ratio", "DOP853", ".0f"),
                               ("lsoda_ratio", "LSODA", ".0f"), ("radau_ratio", "Radau", ".0f"),
                               ("jitcode_ratio", "JiTCODE", ".1f"), ("jitcode_ratio_auto", "JiT/auto", ".1f"),
                               ("default_on_front", "default on front", ""), ("step_over_bare", "step/bare", ".2f")]))
    print("\n".join(_floors_text(summaries)))
    meta = dict(date=datetime.datetime.now().strftime("%Y-%m-%d %H:%M"), version=__version__,
                machine=bc.machine_note(), quick=bool(args.quick), suite_cpu_s=suite, jitcode=jit_note,
                cases={n: dict(floor_lambda1=r["floor_lambda1"], floor_poincare=r["floor_poincare"],
                               exact_lambda1=r["exact_ref"]["lambda1"] if "exact_ref" in r else None,
                               exact_floor_lambda1=r.get("exact_floor_lambda1"),
                               exact_floor_poincare=r.get("exact_floor_poincare")) for n, r in refs.items()})
    import json
    (out / "wp_meta.json").write_text(json.dumps(meta, indent=1))
    if args.write_docs:
        p = write_docs(Path(args.docs), cases, summaries, all_rows,
                       {n: dict(meta["cases"][n]) for n in refs}, point_dir, meta)
        print(f"written {p}")
    print(f"written {out}/wp_runs.csv, wp_summary.csv, wp_*.png; suite CPU {suite:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
