"""The eps -> infinity study: the smoothed law at eps = 1e1 ... 1e6 against the exact model.

The smoothed law ``f(w) = (2/pi) arctan(eps w) / (1 + gamma |w|)`` tends to dry friction with
true sticking as eps grows; ``stickslip_exact`` is that Filippov limit (event-driven, saltation
matrices). For one periodic, one quasi-periodic and one chaotic case of the paper (chosen by a
survey of the exact model over the paper's captions and its Fig. 12/27/28 families; see
``CASES``) it computes, after one transient, on one section:

* the exact model (method ``exact``, rtol 1e-8, four exponents: collapsed directions are
  -inf) and once more at rtol 1e-11: their difference is the exact model's own error (for a
  chaotic orbit, the sampling error of two trajectories on one attractor);
* the smoothed model at each eps by
  ``stiff``: ``STIFF`` (the best stiff method registered), rtol 1e-8, lambda1 and lambda2;
  ``auto``: method auto at rtol 1e-6 (the method it resolves to is recorded);
  ``stick_sqrt``: ``STIFF``, state alone, with ``stick_threshold = sqrt(eps)`` (stick = |w| <
  eps^-1/2 instead of the default 10/eps, whose limit is biased: see docs/eps.md);
  ``dp5``: explicit DP5, rtol 1e-8, lambda1 and lambda2, capped at ``--dp5-budget`` steps
  (``max_steps``, which the kernel checks in every loop; a wall-clock limit is only checked
  between segments); where the cap is hit, the CPU time per time unit up to it gives the
  projected cost of the full run, and larger eps get only a ``--dp5-probe``-step probe;
  ``spectrum``: ``STIFF``, all four exponents over ``--spectrum-time`` from the stiff run's
  last state, for eps <= ``--spectrum-max-eps`` (the lower tangent vectors follow the stiff
  directions, so their cost grows with eps on any method);
* per run: lambda1, lambda2 (batch-means standard errors), the mean divergence (= the sum of
  all four exponents, so lambda3 + lambda4 = divergence - lambda1 - lambda2 is known wherever
  two are computed), the stick fraction of each mass, regime and period, the section points
  and their distance to the exact model's, CPU and wall seconds, steps.

Distance of two section sets A, B (state components, the last ``N_SECTION`` points of each):
the symmetric Hausdorff distance max(max_a d(a, B), max_b d(b, A)) (Euclidean in R^4). For a
cycle it is the largest displacement of a cycle point; for a torus or a chaotic attractor it
is bounded below by the sampling density, which the exact model's two runs measure (the
floor).

Convergence rate: each gap to the exact model is fitted by a power law c eps^-r on the
eps >= 1e3 points where the smoothed model has the exact model's regime and period and the gap
exceeds twice its floor (the combined standard errors for exponents, the exact model's own
spread for sections and stick fractions).

Writes ``benchmarks/out/eps.csv`` (one row per run), ``benchmarks/out/eps_points.npz`` (section
points for the figures), ``docs/eps.md`` (its hand-written summary above the marker line is
kept) and ``docs/figures/eps_*.png``. Run from the repository root:
``nice .venv/bin/python benchmarks/eps.py [--cases fig12_xi2_1.2,fig11] [--eps 1e1,1e2,...]
[--transient 500] [--time 2000] [--dp5-budget 2e7]`` (about 6 CPU minutes); ``--docs-only``
remakes the document and figures from benchmarks/out. Also ``stickslip bench eps``.
"""
import argparse
import csv
import math
import os
import platform
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from stickslip_core.integrators import METHODS
from stickslip_core.orbit import resolve_method
from stickslip_core.point import compute_point
from stickslip_core.settings import Settings
from stickslip_core.systems import get_system
from stickslip_core.formatting import plain_text

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "reproduce"))
from paper import case as paper_case  # noqa: E402  reproduce/paper.py: the captions as data
EPS = (1e1, 1e2, 1e3, 1e4, 1e5, 1e6)
STIFF = "rodas5p" if "rodas5p" in METHODS else "ros34pw2"
N_SECTION = 1000            # section points compared per run
N_STORE = 600               # section points kept per run for the figures

_F12 = dict(xi1=0.1, gamma=2.03, beta=21.0, v0=0.2, alpha0=0.0045, alpha1=0.01, alpha2=0.19, beta1=0.12,
            beta2=0.2)
_X12 = (-0.1, 0.0, 0.2, 0.0)


@dataclass(frozen=True)
class EpsCase:
    name: str
    kind: str                   # the exact model's regime (survey), which the study sets out to test
    params: dict
    x0: tuple
    section: str
    source: str


def _paper(name):
    c = paper_case(name)
    return c.params, c.x0, c.section


CASES = {
    "fig12_xi2_1.2": EpsCase("fig12_xi2_1.2", "periodic", dict(_F12, xi2=1.2), _X12, "y1dot=0:-",
                             "Fig. 12(b) family (scene fig12b), xi2 = 1.2: a period-6 cycle of the exact model"),
    "fig11": EpsCase("fig11", "quasi_periodic", *_paper("fig11"),
                     "Fig. 11 caption (the paper: quasi-periodic); exact model: two zero exponents"),
    "fig28_gamma_0.2": EpsCase("fig28_gamma_0.2", "chaotic", dict(_F12, xi2=0.7, gamma=0.2), _X12, "y1dot=0:-",
                               "Fig. 28 family (scene fig28), gamma = 0.2: chaotic in the exact model"),
}


def _settings(method, rtol, m, transient, T, max_steps=2_000_000_000, **kw):
    """n_history 20 (batch means over 10 blocks), all section points kept (8192)."""
    return Settings(method=method, rtol=rtol, atol=rtol * 1e-2, transient=transient, time=T, exponents=m,
                    n_history=20, n_batches=10, max_steps=int(max_steps), max_poincare=8192, **kw)


def _timed(system, params, x0, settings):
    t, c = time.perf_counter(), time.process_time()
    res = compute_point(system, params, x0, settings)
    return res, time.perf_counter() - t, time.process_time() - c


def hausdorff(a, b):
    """Symmetric Hausdorff distance of two point sets (k, d), Euclidean; nan if one is empty."""
    if len(a) == 0 or len(b) == 0:
        return float("nan")
    from scipy.spatial import cKDTree
    return float(max(cKDTree(b).query(a)[0].max(), cKDTree(a).query(b)[0].max()))


def _section_points(res):
    return np.asarray(res.poincare[-N_SECTION:, 1:], float)


def _row(case, model, eps, label, res, wall, cpu, exact=None):
    lam = np.full(4, np.nan)
    se = np.full(4, np.nan)
    k = min(4, len(res.exponents))
    lam[:k] = res.exponents[:k]
    se[:k] = res.exponents_stderr[:k]
    div = float(res.divergence_mean)
    lam34 = div - lam[0] - lam[1] if math.isfinite(div) else div
    reached = max(res.t_end, 1e-12)
    total = res.settings["transient"] + res.settings["time"]
    row = dict(case=case, model=model, eps=eps, run=label, method=res.method, rtol=res.settings["rtol"],
               exponents=res.settings["exponents"], status=res.status, t_end=res.t_end, regime=res.regime,
               period=res.period, transversally_unstable=res.transversally_unstable,
               lambda1=lam[0], lambda2=lam[1], lambda3=lam[2], lambda4=lam[3],
               se1=se[0], se2=se[1], divergence=div, lambda34=lam34,
               stick1=float(res.stick_fraction[0]), stick2=float(res.stick_fraction[1]),
               n_crossings=res.n_crossings, n_steps=res.n_steps, n_rejected=res.stats["n_rejected"],
               n_rhs=res.stats["n_rhs"], n_jac=res.stats["n_jac"], wall_s=wall, cpu_s=cpu,
               steps_per_unit=res.n_steps / reached,
               projected_cpu_s=cpu * total / reached if res.status != "ok" else cpu,
               hausdorff=float("nan"))
    if exact is not None and res.status == "ok" and res.regime != "equilibrium":
        row["hausdorff"] = hausdorff(_section_points(res), _section_points(exact))
    return row


def run_case(c, eps_list, transient, T, dp5_budget, dp5_probe, points, spectrum_max_eps=1e3, spectrum_time=100.0,
             log=lambda *a: print(*a, flush=True)):
    """All runs of one case; returns the rows and fills ``points`` (name -> section points).

    dp5_budget, dp5_probe: step caps of the dp5 runs (``max_steps`` is checked in every loop of
    the kernel; a wall-clock limit is only checked between segments, too late for a
    stability-bound explicit method)."""
    rows = []
    ex, w, cp = _timed("stickslip_exact", c.params, c.x0,
                       _settings("exact", 1e-8, 4, transient, T, section=c.section))
    ref, w2, cp2 = _timed("stickslip_exact", c.params, c.x0,
                          _settings("exact", 1e-11, 2, transient, T, section=c.section))
    rows.append(_row(c.name, "exact", math.inf, "exact", ex, w, cp, exact=ref))
    rows.append(_row(c.name, "exact", math.inf, "exact_ref", ref, w2, cp2, exact=ex))
    points[f"{c.name}/exact"] = _section_points(ex)[-N_STORE:]
    log(f"{c.name}: exact {ex.regime} P={ex.period} lam={np.round(ex.exponents, 4)} "
        f"stick={np.round(ex.stick_fraction, 3)} {cp:.2f} s; ref floor d_H={rows[-1]['hausdorff']:.2e}")
    dp5_cap = dp5_budget
    sysm = get_system("stickslip")
    for eps in eps_list:
        params = dict(c.params, eps=eps)
        full = dict(transient=transient, T=T, section=c.section)
        # label, method, rtol, exponents, x0, settings overrides
        runs = [("stiff", STIFF, 1e-8, 2, c.x0, dict(full)),
                ("auto", "auto", 1e-6, 2, c.x0, dict(full)),
                # stick fraction with |w| < eps^-1/2 instead of 10/eps (state alone)
                ("stick_sqrt", STIFF, 1e-8, 0, c.x0, dict(full, stick_threshold=math.sqrt(eps))),
                ("dp5", "dp5", 1e-8, 2, c.x0, dict(full, max_steps=dp5_cap))]
        stiff_final = None
        for label, method, rtol, m, x0, kw in runs:
            s = _settings(method, rtol, m, kw.pop("transient"), kw.pop("T"), **kw)
            res, w, cp = _timed("stickslip", params, x0, s)
            r = _row(c.name, "smoothed", eps, label, res, w, cp, exact=ex if m > 0 else None)
            r["auto_resolves_1e-8"] = resolve_method(sysm, sysm.params(params), replace(s, method="auto", rtol=1e-8,
                                                                                      exponents=2))
            rows.append(r)
            if label == "stiff":
                stiff_final = res.x_final.copy()
            if res.status == "ok" and m > 0:
                points[f"{c.name}/{eps:g}/{label}"] = _section_points(res)[-N_STORE:]
            if label == "dp5" and res.status == "max_steps":
                dp5_cap = dp5_probe          # unaffordable from here on: probes only
            _log_run(log, c.name, eps, label, res, r, cp)
        if eps <= spectrum_max_eps and stiff_final is not None and np.all(np.isfinite(stiff_final)):
            # all four exponents, from a point on the attractor (the stiff run's last state)
            s = _settings(STIFF, 1e-8, 4, 0.0, spectrum_time, section=c.section, max_steps=dp5_budget)
            res, w, cp = _timed("stickslip", params, tuple(stiff_final), s)
            r = _row(c.name, "smoothed", eps, "spectrum", res, w, cp)
            rows.append(r)
            _log_run(log, c.name, eps, "spectrum", res, r, cp)
    return rows


def _log_run(log, name, eps, label, res, r, cp):
    log(f"{name} eps={eps:g} {label:10s} {res.method:8s} {res.status:9s} {res.regime:14s} P={res.period:<3d} "
        f"lam={np.round(res.exponents, 4)} div={res.divergence_mean:.4g} "
        f"stick={np.round(res.stick_fraction, 3)} d_H={r['hausdorff']:.2e} steps={res.n_steps} "
        f"cpu={cp:.2f} s" + (f" (projected {r['projected_cpu_s']:.0f} s)" if res.status != "ok" else ""))


# ------------------------------------------------------------------------------ analysis

def _f(x, nd=4):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    if isinstance(x, float) and math.isinf(x):
        return "-inf" if x < 0 else "inf"
    return f"{x:.{nd}f}"


def _g(x, nd=2):
    if x is None or (isinstance(x, float) and (math.isnan(x))):
        return "-"
    if isinstance(x, float) and math.isinf(x):
        return "-inf" if x < 0 else "inf"
    return f"{x:.{nd}e}" if (x != 0 and (abs(x) < 1e-2 or abs(x) >= 1e4)) else f"{x:.{nd + 1}g}"


def _fit(eps, gaps, floors, same=None, eps_min=1e3):
    """Power-law rate r of gap ~ c eps^-r on the points eps >= eps_min above twice their floor
    (and, where ``same`` is given, on the same kind of attractor as the exact model)."""
    same = same if same is not None else [True] * len(eps)
    pts = [(e, g) for e, g, f, ok in zip(eps, gaps, floors, same)
           if ok and e >= eps_min and math.isfinite(g) and g > 0 and g > 2 * f]
    if len(pts) < 2:
        return None, len(pts)
    x = np.log10([p[0] for p in pts])
    y = np.log10([p[1] for p in pts])
    return float(-np.polyfit(x, y, 1)[0]), len(pts)


def convergence(rows, case):
    """Gaps of the stiff path to the exact model, their floors and fitted rates, per quantity."""
    ex = next(r for r in rows if r["case"] == case and r["run"] == "exact")
    ref = next(r for r in rows if r["case"] == case and r["run"] == "exact_ref")
    sm = sorted((r for r in rows if r["case"] == case and r["run"] == "stiff" and r["status"] == "ok"),
                key=lambda r: r["eps"])
    eps = [r["eps"] for r in sm]
    same = [r["regime"] == ex["regime"] and r["period"] == ex["period"] for r in sm]
    out = {"same": dict(zip(eps, same))}
    for q, se in (("lambda1", "se1"), ("lambda2", "se2")):
        gaps = [abs(r[q] - ex[q]) for r in sm]
        floors = [math.hypot(r[se], ex[se]) for r in sm]
        out[q] = (eps, gaps, floors, *_fit(eps, gaps, floors, same))
    gaps = [r["hausdorff"] for r in sm]
    floors = [ex["hausdorff"]] * len(sm)
    out["section"] = (eps, gaps, floors, *_fit(eps, gaps, floors, same))
    sq = {r["eps"]: r for r in rows if r["case"] == case and r["run"] == "stick_sqrt" and r["status"] == "ok"}
    for q in ("stick1", "stick2"):
        floors = [max(abs(ex[q] - ref[q]), 1e-4)] * len(sm)
        gaps = [abs(r[q] - ex[q]) for r in sm]
        out[q] = (eps, gaps, floors, *_fit(eps, gaps, floors, same))
        e2 = [e for e in eps if e in sq]
        gaps = [abs(sq[e][q] - ex[q]) for e in e2]
        out[q + "_sqrt"] = (e2, gaps, floors[:len(e2)], *_fit(e2, gaps, floors[:len(e2)],
                                                             [out["same"][e] for e in e2]))
    lam34 = [r["lambda34"] for r in sm]
    pos = [(e, -v) for e, v in zip(eps, lam34) if e >= 1e3 and v < 0]
    slope = float(np.polyfit(np.log10([p[0] for p in pos]), np.log10([p[1] for p in pos]), 1)[0]) \
        if len(pos) >= 2 else None
    out["lambda34"] = (eps, lam34, slope)
    sp = sorted((r for r in rows if r["case"] == case and r["run"] == "spectrum" and r["status"] == "ok"),
                key=lambda r: r["eps"])
    out["spectrum"] = ([r["eps"] for r in sp], [r["lambda3"] for r in sp], [r["lambda4"] for r in sp])
    return out


# ------------------------------------------------------------------------------ figures

def make_figures(rows, points, figdir, cases):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    figdir = Path(figdir)
    figdir.mkdir(parents=True, exist_ok=True)
    paths = []
    names = [c for c in cases if any(r["case"] == c for r in rows)]
    colors = {"stiff": "C0", "auto": "C1", "dp5": "C2", "stick_sqrt": "C5", "spectrum": "C4"}

    # 1. gaps to the exact model against eps
    fig, axes = plt.subplots(1, len(names), figsize=(4.6 * len(names), 3.9), squeeze=False)
    for ax, name in zip(axes[0], names):
        conv = convergence(rows, name)
        for q, mk, lab in (("lambda1", "o", r"$|\Delta\lambda_1|$"), ("lambda2", "s", r"$|\Delta\lambda_2|$"),
                           ("section", "^", r"$d_H$ section"),
                           ("stick1", "v", r"$|\Delta$ stick$_1|$, $|w|<10/\varepsilon$"),
                           ("stick2", "D", r"$|\Delta$ stick$_2|$, $|w|<10/\varepsilon$"),
                           ("stick1_sqrt", "v", r"$|\Delta$ stick$_1|$, $|w|<\varepsilon^{-1/2}$"),
                           ("stick2_sqrt", "D", r"$|\Delta$ stick$_2|$, $|w|<\varepsilon^{-1/2}$")):
            eps, gaps, floors, rate, _ = conv[q]
            g = np.array(gaps, float)
            style = dict(mfc="none", ls="--") if q.endswith("_sqrt") else dict(ls="-")
            line, = ax.loglog(eps, np.where(g > 0, g, np.nan), marker=mk, ms=4, label=lab, **style)
            if q in ("lambda1", "lambda2", "section"):
                ax.loglog(eps, floors, ":", color=line.get_color(), lw=1)
        e = np.array([1e3, 1e6])
        ax.loglog(e, 0.3 * (e / 1e3) ** -0.5, "k--", lw=1, label=r"$\propto\varepsilon^{-1/2}$")
        ax.set_ylim(1e-6, 10.0)
        ax.set_title(f"{name} ({next(c for c in cases.values() if c.name == name).kind.replace('_', '-')})",
                     fontsize=9)
        ax.set_xlabel(r"$\varepsilon$")
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_ylabel("gap to the exact model (dotted: error floor)")
    axes[0][-1].legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    p = figdir / "eps_convergence.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    paths.append(p)

    # 2. lambda1, lambda2 and -(lambda3 + lambda4) against eps
    fig, axes = plt.subplots(2, len(names), figsize=(4.6 * len(names), 6.4), squeeze=False)
    for j, name in enumerate(names):
        ex = next(r for r in rows if r["case"] == name and r["run"] == "exact")
        ax = axes[0][j]
        for q, se, mk in (("lambda1", "se1", "o"), ("lambda2", "se2", "s")):
            for lab in ("stiff", "auto", "dp5"):
                rs = sorted((r for r in rows if r["case"] == name and r["run"] == lab and r["status"] == "ok"),
                            key=lambda r: r["eps"])
                if rs:
                    ax.errorbar([r["eps"] * (1.08 if lab == "dp5" else 0.93 if lab == "auto" else 1.0) for r in rs],
                                [r[q] for r in rs], yerr=[r[se] for r in rs], fmt=mk, ms=4, color=colors[lab],
                                label=f"{q} {lab}" if j == 0 else None, capsize=2,
                                mfc="none" if q == "lambda2" else None)
            ax.axhline(ex[q], color="k", lw=1, ls="-" if q == "lambda1" else "--")
            ax.axhspan(ex[q] - 2 * ex[se], ex[q] + 2 * ex[se], color="0.8", alpha=0.5)
        ax.set_xscale("log")
        vals = [r[q] for r in rows if r["case"] == name and r["run"] in ("stiff", "auto", "dp5")
                and r["status"] == "ok" and r["eps"] >= 100 for q in ("lambda1", "lambda2")] + \
            [ex["lambda1"], ex["lambda2"]]
        lo, hi = min(vals), max(vals)
        ax.set_ylim(lo - 0.1 * (hi - lo + 1e-3), hi + 0.1 * (hi - lo + 1e-3))
        ax.set_title(f"{name}: " + r"$\lambda_1$ (filled), $\lambda_2$ (open); exact: lines" +
                     ("\n(eps = 10 off scale: an equilibrium)" if any(
                         r["case"] == name and r["eps"] == 10 and r["regime"] == "equilibrium" for r in rows) else ""),
                     fontsize=9)
        ax.grid(True, alpha=0.3)
        ax = axes[1][j]
        rs = sorted((r for r in rows if r["case"] == name and r["run"] == "stiff" and r["status"] == "ok"),
                    key=lambda r: r["eps"])
        ax.loglog([r["eps"] for r in rs], [-r["lambda34"] for r in rs], "o-", color=colors["stiff"],
                  label=r"$-(\lambda_3+\lambda_4)$ = $-$(div $-\lambda_1-\lambda_2$)")
        rd = sorted((r for r in rows if r["case"] == name and r["run"] == "spectrum" and r["status"] == "ok"),
                    key=lambda r: r["eps"])
        if rd:
            ax.loglog([r["eps"] for r in rd], [-r["lambda4"] for r in rd], "x-", color="C3", ms=7,
                      label=r"$-\lambda_4$ (4 exponents)")
            ax.loglog([r["eps"] for r in rd], [-r["lambda3"] for r in rd], "+-", color="C4", ms=8,
                      label=r"$-\lambda_3$ (4 exponents)")
        if math.isfinite(ex["lambda3"]) and ex["lambda3"] < 0:
            ax.axhline(-ex["lambda3"], color="C4", ls=":", label=r"$-\lambda_3$ exact")
        ax.set_xlabel(r"$\varepsilon$")
        ax.grid(True, which="both", alpha=0.3)
        ax.set_title("exact model: " + ("lambda3 = lambda4 = -inf" if ex["lambda3"] == -math.inf else
                                         "lambda4 = -inf" if ex["lambda4"] == -math.inf else "finite"), fontsize=9)
    axes[0][0].legend(fontsize=6, ncol=2)
    axes[1][0].legend(fontsize=7)
    fig.tight_layout()
    p = figdir / "eps_exponents.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    paths.append(p)

    # 3. cost against eps
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.9))
    for name, ls in zip(names, ("-", "--", ":", "-.")):
        for lab in ("stiff", "auto", "dp5"):
            rs = sorted((r for r in rows if r["case"] == name and r["run"] == lab), key=lambda r: r["eps"])
            if not rs:
                continue
            e = [r["eps"] for r in rs]
            meth = rs[-1]["method"]
            axes[0].loglog(e, [r["projected_cpu_s"] for r in rs], ls, marker="o", ms=3, color=colors[lab],
                           label=f"{name}: {lab}" + (f" ({meth})" if lab != "auto" else ""))
            open_ = [r for r in rs if r["status"] != "ok"]
            if open_:
                axes[0].loglog([r["eps"] for r in open_], [r["projected_cpu_s"] for r in open_], "o", mfc="w",
                               color=colors[lab], ms=6)
            axes[1].loglog(e, [r["steps_per_unit"] for r in rs], ls, marker="o", ms=3, color=colors[lab])
        ex = next(r for r in rows if r["case"] == name and r["run"] == "exact")
        for ax, v in ((axes[0], ex["cpu_s"]), (axes[1], ex["steps_per_unit"])):
            ax.axhline(v, color="k", ls=ls, lw=0.8)
    axes[0].set_ylabel("CPU s per point (open: projected)")
    axes[1].set_ylabel("steps per time unit")
    for ax in axes:
        ax.set_xlabel(r"$\varepsilon$")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=6)
    axes[0].set_title(f"cost of one point, transient + time (black: exact model; {STIFF} = stiff)", fontsize=9)
    axes[1].set_title("line style: case; colour: run (orange: auto)", fontsize=9)
    fig.tight_layout()
    p = figdir / "eps_cost.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    paths.append(p)

    # 4. section points: exact against the stiff path at three eps
    show = [e for e in (1e2, 1e3, 1e4, 1e6)]
    fig, axes = plt.subplots(1, len(names), figsize=(4.6 * len(names), 4.0), squeeze=False)
    for ax, name in zip(axes[0], names):
        c = cases[name]
        k = 2 if c.section.startswith("y1dot") else 0          # plot the other mass's map
        pts = points.get(f"{name}/exact")
        if pts is not None and len(pts):
            ax.plot(pts[:, k], pts[:, k + 1], "o", ms=6, mfc="none", color="0.3", mew=0.8, label="exact")
        for e, col in zip(show, ("C3", "C1", "C2", "C0")):
            pts = points.get(f"{name}/{e:g}/stiff")
            if pts is not None and len(pts):
                ax.plot(pts[:, k], pts[:, k + 1], ".", ms=2.5, color=col, label=f"eps={e:g}")
        names_ = ("y1", "y1dot", "y2", "y2dot")
        ax.set_xlabel(names_[k])
        ax.set_ylabel(names_[k + 1])
        ax.set_title(f"{name}: section {c.section}", fontsize=9)
        ax.legend(fontsize=7, markerscale=3)
    fig.tight_layout()
    p = figdir / "eps_sections.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    paths.append(p)
    return paths


# ------------------------------------------------------------------------------ document

RUN_TEXT = {
    "stiff": f"`{STIFF}`, rtol 1e-8, lambda1 and lambda2",
    "auto": "method `auto` at rtol 1e-6 (the method it resolved to is named), lambda1 and lambda2",
    "stick_sqrt": f"`{STIFF}`, rtol 1e-8, state alone, stick fraction with |w| < eps^-1/2 (`stick_threshold` = "
                  "sqrt(eps)) instead of the default |w| < 10/eps",
    "dp5": "explicit `dp5`, rtol 1e-8, lambda1 and lambda2, capped in steps (parentheses: projected)",
    "spectrum": f"`{STIFF}`, rtol 1e-8, all four exponents over a shorter window from the stiff run's last state",
}


def write_doc(rows, cases, meta):
    """The generated part of docs/eps.md (tables and fitted rates), as a list of lines."""
    names = [c for c in cases if any(r["case"] == c for r in rows)]
    spectrum_time = next((r["t_end"] for r in rows if r["run"] == "spectrum" and r["status"] == "ok"), float("nan"))
    L = ["## How the tables were made", "",
         f"{meta}", "",
         "Each case is computed by the exact model (method `exact`, rtol 1e-8, four exponents; once more at rtol "
         "1e-11 for its own error) and by the smoothed model at each eps, after the same transient, on the same "
         "section. Runs of the smoothed model:", ""]
    L += [f"* `{k}`: {v}" + (f" ({spectrum_time:g} time units)" if k == "spectrum" else "")
          for k, v in RUN_TEXT.items()]
    L += ["",
          "Columns: regime and period (section points per period); lambda1, lambda2 ± their batch-means standard "
          "error; lambda3, lambda4 where all four are computed (the exact model's collapsed directions are -inf); "
          "`l3+l4` = divergence - lambda1 - lambda2 (the four exponents sum to the mean divergence, so this is known "
          "wherever two are computed); stick fractions of the two masses (smoothed: time with |w| < 10/eps, or "
          "eps^-1/2 in the `stick_sqrt` row); `d_H`: Hausdorff distance of the last "
          f"{N_SECTION} section points to the exact model's (in the rtol 1e-11 row: the exact model's distance to "
          "itself, the floor set by sampling and by its own error); cost in CPU seconds of this process (the machine "
          "is shared, so wall time is noisier) and steps.", ""]
    for name in names:
        c = cases[name]
        ex = next(r for r in rows if r["case"] == name and r["run"] == "exact")
        ref = next(r for r in rows if r["case"] == name and r["run"] == "exact_ref")
        L += [f"## {name}: {c.kind.replace('_', '-')} in the exact model", "",
              f"{c.source}. Parameters: " + ", ".join(f"{k}={v:g}" for k, v in c.params.items()) +
              f"; x0 = {tuple(c.x0)}; section {c.section}.", "",
              "| eps | run | method | regime | lambda1 | lambda2 | lambda3, lambda4 | l3+l4 | stick1 | stick2 | d_H "
              "| CPU s | steps |",
              "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
        L.append(_table_row(ex, "inf (exact)"))
        L.append(_table_row(ref, "inf (rtol 1e-11)"))
        for eps in sorted({r["eps"] for r in rows if r["case"] == name and r["model"] == "smoothed"}):
            for lab in RUN_TEXT:
                r = next((r for r in rows if r["case"] == name and r["eps"] == eps and r["run"] == lab), None)
                if r is not None:
                    L.append(_table_row(r, f"{eps:.0e}"))
        conv = convergence(rows, name)
        L += ["", "Gaps of the stiff path to the exact model (power-law fit on eps >= 1e3 where the smoothed model "
              "has the exact model's kind of attractor (regime and period) and the gap exceeds twice its floor):", ""]
        for q, text in (("lambda1", "lambda1"), ("lambda2", "lambda2"), ("section", "section points (d_H)"),
                        ("stick1", "stick fraction 1 (|w| < 10/eps)"), ("stick2", "stick fraction 2 (|w| < 10/eps)"),
                        ("stick1_sqrt", "stick fraction 1 (|w| < eps^-1/2)"),
                        ("stick2_sqrt", "stick fraction 2 (|w| < eps^-1/2)")):
            eps, gaps, floors, rate, npts = conv[q]
            if not gaps:
                continue
            last = (f"gap {_g(gaps[-2])} at eps = {eps[-2]:g}, {_g(gaps[-1])} at eps = {eps[-1]:g} "
                    f"(floor {_g(floors[-1])})") if len(gaps) > 1 else ""
            if rate is None:
                L.append(f"* {text}: no fit ({npts} point(s) above twice the floor on the exact model's kind of "
                         f"attractor); {last}")
            elif rate < 0.1:
                L.append(f"* {text}: does not converge (gap ~ eps^{-rate:+.2f} over {npts} points); {last}")
            else:
                L.append(f"* {text}: gap ~ eps^-{rate:.2f} ({npts} points); {last}")
        eps, lam34, slope = conv["lambda34"]
        if slope is not None:
            L.append(f"* lambda3 + lambda4: {_g(lam34[0])} at eps = {eps[0]:g} ... {_g(lam34[-1])} at eps = "
                     f"{eps[-1]:g}, |l3+l4| ~ eps^{slope:.2f} on eps >= 1e3: no limit (exact model: "
                     f"{_f(ex['lambda34'])})")
        e3, l3, l4 = conv["spectrum"]
        if e3:
            L.append("* four exponents: " + "; ".join(f"eps = {e:g}: lambda3 = {_g(a)}, lambda4 = {_g(b)}"
                                                     for e, a, b in zip(e3, l3, l4))
                     + f" (exact model: lambda3 = {_f(ex['lambda3'])}, lambda4 = {_f(ex['lambda4'])})")
        L.append("")
    return L


def _table_row(r, eps_text):
    proj = r["status"] != "ok"
    cost = f"({r['projected_cpu_s']:.0f})" if proj else f"{r['cpu_s']:.2f}"
    steps = f"({r['steps_per_unit']:.3g}/unit)" if proj else f"{r['n_steps']}"
    method = r["method"]
    if proj:
        return (f"| {eps_text} | {r['run']} | {method} | {r['status']} at t = {r['t_end']:.3g} | - | - | - | - | - | - "
                f"| - | {cost} | {steps} |")
    reg = r["regime"].replace("_", "-") + (f" P={r['period']}" if r["period"] else "")
    if r["transversally_unstable"]:
        reg += " (transv. unstable)"
    if r["run"] == "stick_sqrt":
        reg = "(state alone)"
    lam = lambda k: f"{_f(r[f'lambda{k}'])} ± {_f(r[f'se{k}'])}" if math.isfinite(r[f"lambda{k}"]) else "-"
    l34 = f"{_g(r['lambda3'])}, {_g(r['lambda4'])}" if r["exponents"] == 4 else "-"
    dh = r["hausdorff"] if (r["run"] != "stick_sqrt" and r["regime"] != "equilibrium") else float("nan")
    return (f"| {eps_text} | {r['run']} | {method} | {reg} | {lam(1)} | {lam(2)} | {l34} | {_g(r['lambda34'])} | "
            f"{r['stick1']:.3f} | {r['stick2']:.3f} | {_g(dh)} | {cost} | {steps} |")


# ------------------------------------------------------------------------------ I/O

FIELDS = ("case", "model", "eps", "run", "method", "rtol", "exponents", "status", "t_end", "regime", "period",
          "transversally_unstable", "lambda1", "lambda2", "lambda3", "lambda4", "se1", "se2", "divergence",
          "lambda34", "stick1", "stick2", "n_crossings", "n_steps", "n_rejected", "n_rhs", "n_jac", "wall_s",
          "cpu_s", "steps_per_unit", "projected_cpu_s", "hausdorff", "auto_resolves_1e-8")
_INT = {"exponents", "period", "n_crossings", "n_steps", "n_rejected", "n_rhs", "n_jac"}
_STR = {"case", "model", "run", "method", "status", "regime", "auto_resolves_1e-8"}


def read_rows(path):
    rows = []
    with open(path) as fh:
        for r in csv.DictReader(line for line in fh if not line.startswith("#")):
            d = {}
            for k, v in r.items():
                if k in _STR:
                    d[k] = v
                elif k in _INT:
                    d[k] = int(v)
                elif k == "transversally_unstable":
                    d[k] = v == "True"
                else:
                    d[k] = float(v) if v not in ("", None) else float("nan")
            rows.append(d)
    return rows


def write_rows(rows, path, header):
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as fh:
        fh.write(f"# {header}\n")
        w = csv.DictWriter(fh, fieldnames=FIELDS, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k, "") for k in FIELDS})


def main(argv=None):
    ap = argparse.ArgumentParser(prog="benchmarks/eps.py", description=plain_text(__doc__.split("\n\n")[0]))
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--eps", default=",".join(f"{e:g}" for e in EPS))
    ap.add_argument("--transient", type=float, default=500.0)
    ap.add_argument("--time", type=float, default=2000.0)
    ap.add_argument("--dp5-budget", type=float, default=2e7, help="steps of a dp5 run before it is declared "
                    "unaffordable (its cost is then projected from its steps per time unit)")
    ap.add_argument("--dp5-probe", type=float, default=2e6, help="steps of the dp5 probes at larger eps")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "out" / "eps.csv"))
    ap.add_argument("--docs", default=str(ROOT / "docs"))
    ap.add_argument("--docs-only", action="store_true", help="remake docs/eps.md and the figures from --out")
    ap.add_argument("--spectrum-max-eps", type=float, default=1e3, help="largest eps of the four-exponent runs")
    ap.add_argument("--spectrum-time", type=float, default=100.0, help="window of the four-exponent runs")
    args = ap.parse_args(argv)
    names = [c for c in args.cases.split(",") if c]
    out = Path(args.out)
    npz = out.with_name(out.stem + "_points.npz")
    meta = ""
    if args.docs_only:
        rows = read_rows(out)
        points = dict(np.load(npz)) if npz.exists() else {}
        with open(out) as fh:
            meta = fh.readline().lstrip("# ").strip()
    else:
        eps_list = [float(e) for e in args.eps.split(",") if e]
        # compile (or load from the cache) every kernel before timing anything
        c0 = CASES[names[0]]
        for method in (STIFF, "ros34pw2", "dp5"):
            compute_point("stickslip", dict(c0.params, eps=1e3), c0.x0, _settings(method, 1e-6, 2, 0.0, 0.1))
        compute_point("stickslip_exact", c0.params, c0.x0, _settings("exact", 1e-6, 2, 0.0, 0.1))
        rows, points = [], {}
        t0 = time.process_time()
        for n in names:
            rows += run_case(CASES[n], eps_list, args.transient, args.time, args.dp5_budget, args.dp5_probe, points,
                             args.spectrum_max_eps, args.spectrum_time)
        meta = (f"transient {args.transient:g}, time {args.time:g}; dp5 budget {args.dp5_budget:.3g} steps per run; "
                f"{platform.machine()}, {os.cpu_count()} cpus (shared), python {platform.python_version()}; "
                f"total {time.process_time() - t0:.0f} s CPU.")
        write_rows(rows, out, meta)
        np.savez_compressed(npz, **points)
        print(f"wrote {out} and {npz}")
    figs = make_figures(rows, points, Path(args.docs) / "figures", CASES)
    doc = Path(args.docs) / "eps.md"
    body = write_doc(rows, CASES, meta)
    body += ["## Figures", ""] + [f"![{p.stem}](figures/{p.name})" for p in figs] + [""]
    doc.write_text(_summary(doc) + "\n".join(body))
    print(f"wrote {doc} and {', '.join(str(p) for p in figs)}")
    return 0


SUMMARY_END = "<!-- end of the summary: everything below is generated by benchmarks/eps.py -->\n"


def _summary(doc):
    """The hand-written head of docs/eps.md (title and summary) survives a regeneration."""
    try:
        text = Path(doc).read_text()
    except OSError:
        text = ""
    if SUMMARY_END in text:
        return text.split(SUMMARY_END, 1)[0] + SUMMARY_END + "\n"
    return "# The smoothed friction law as eps -> infinity\n\n" + SUMMARY_END + "\n"


if __name__ == "__main__":
    main()
