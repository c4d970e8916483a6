"""The seed paper's point figures (Awrejcewicz & Olejnik 2003, Int. J. Bifurcation Chaos 13(4),
Figs. 3-7, 9-11, 15-25) recomputed: the captions' parameter sets as data, one computation per
distinct parameter set and initial condition, a summary figure per computation and a table
(``docs/paper.md``) setting our exponents beside the ones the paper prints.

Caption notation: the paper writes x1, x2 for the displacements y1, y2 and x1dot, x2dot for the
velocities; here every state is in SPEC order (y1, y1dot, y2, y2dot). eps is never given in the
captions; the paper says eps = 1e3 makes arctan almost sgn, and that is our default.

Sections. The paper records "a point of mass m2 when x1dot changes its sign", i.e. a Poincare
map of one mass is taken where the other mass's velocity vanishes. A caption's "Poincare map
x1dot(x1)" is therefore computed on the section y2dot = 0 (downward) and "x2dot(x2)" on
y1dot = 0 (downward). A parameter set whose captions show both maps is computed once on the
first caption's section, exponents included, and once more on the other section with the state
alone (no tangent vectors).

Run from the repository root: ``python reproduce/paper.py --out docs`` (figures into
docs/figures/, the table into docs/paper.md); ``--cost`` integrates each case briefly and prints
the cost per time unit. A reproduction script of the source tree, not part of the package; other
scripts import it as the module ``paper`` (``reproduce/`` on ``sys.path``).
"""
import argparse
import json
import math
import sys
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from stickslip_core import render
from stickslip_core.formatting import format_number
from stickslip_core.point import compute_point
from stickslip_core.settings import Settings
from stickslip_core.trajectory import point_trajectory
from stickslip_core.formatting import plain_text

SECTION_FOR_MAP = {"y1": "y2dot=0:-", "y2": "y1dot=0:-"}

# Parameter families that the captions share.
_FIG3 = dict(gamma=3.0, beta=1.0, v0=0.2, alpha0=0.0, alpha1=0.0, alpha2=0.0, beta1=0.1, beta2=0.1, xi1=0.1, xi2=0.1)
_FIG5 = dict(gamma=0.03, beta=1.0, v0=5.0, alpha0=0.01, alpha1=0.0, alpha2=0.03, beta1=1.0, beta2=0.1, xi1=1.12,
             xi2=1.0)
_FIG15 = dict(gamma=0.3, beta=1.7, v0=2.5, alpha0=0.0, alpha1=0.002, alpha2=0.09, beta1=0.1, beta2=1.11, xi1=1.0,
              xi2=2.4)
_FIG18 = dict(gamma=2.09, beta=0.984, v0=0.043, alpha0=0.01, alpha1=0.0, alpha2=0.015, beta1=0.31, beta2=0.108,
              xi1=0.07, xi2=2.23)
_FIG24 = dict(gamma=0.03, beta=0.77, v0=0.2, alpha0=0.0, alpha1=0.01, alpha2=0.0, beta1=0.12, beta2=0.2, xi1=0.1,
              xi2=0.7)


@dataclass(frozen=True)
class Figure:
    number: int
    shows: str                      # what the paper's figure shows, in its words (our notation)
    kind: str                       # time_history, phase, phase+poincare, poincare
    mass: str                       # y1 or y2
    paper_regime: str               # as the caption says
    paper_exponents: tuple = ()     # as printed (caption or text)
    paper_note: str = ""


@dataclass(frozen=True)
class Case:
    name: str
    params: dict
    x0: tuple                       # (y1, y1dot, y2, y2dot)
    figures: tuple
    note: str = ""                  # how the caption was read
    from_start: bool = False        # the time history shows the transient from t = 0
    window: float = 0.0             # time-history window (0: automatic)

    @property
    def section(self):
        maps = [f.mass for f in self.figures if "poincare" in f.kind] or [f.mass for f in self.figures]
        return SECTION_FOR_MAP[maps[0]]

    @property
    def other_section(self):
        maps = {SECTION_FOR_MAP[f.mass] for f in self.figures if "poincare" in f.kind}
        maps.discard(self.section)
        return maps.pop() if maps else ""


CASES = (
    Case("fig03", _FIG3, (0.0, 0.2, 0.0, 0.2),
         (Figure(3, "time history of y1, very short transient", "time_history", "y1", "periodic"),),
         "masses at rest in their springs' equilibrium, moving with the belt", from_start=True, window=40.0),
    Case("fig04", _FIG3, (1.0, 0.2, 1.0, 0.2),
         (Figure(4, "time history of y1, transient of about t = 4", "time_history", "y1", "periodic"),),
         "other parameters as Fig. 3", from_start=True, window=40.0),
    Case("fig05", _FIG5, (0.4, -0.56, -0.12, 0.12),
         (Figure(5, "chaotic time history of y2", "time_history", "y2", "chaotic"),
          Figure(9, "Poincare map y1dot(y1)", "poincare", "y1", "chaotic (hyperchaotic in the text)",
                 (0.20, 0.09, -0.10, -0.29), "text: d_L = 2.65; Fig. 14 shows the convergence")),
         "Figs. 5 and 9 have the same parameters and initial conditions (the stickslip defaults)"),
    Case("fig06", dict(_FIG3, xi1=0.5, xi2=0.5), (0.0, 0.2, 0.0, 0.2),
         (Figure(6, "phase plane y1dot(y1) of the periodic motion", "phase", "y1", "periodic"),),
         "symmetric set started on the invariant subspace y1 = y2"),
    Case("fig07", dict(_FIG3, beta=0.5, alpha0=0.1), (0.0, 0.0, 0.12, 0.0),
         (Figure(7, "phase plane y2dot(y2) during stick-slip chaos", "phase", "y2", "chaotic"),)),
    Case("fig10", dict(_FIG3, alpha0=0.1, alpha1=0.1, alpha2=0.1, beta1=0.1, beta2=0.1, xi1=1.0, xi2=1.0),
         (0.0, 0.0, 0.0, 0.0),
         (Figure(10, "phase portrait and Poincare map y1dot(y1)", "phase+poincare", "y1", "periodic"),),
         "symmetric set started on the invariant subspace y1 = y2"),
    Case("fig11", dict(_FIG3, xi1=1.0, xi2=1.0), (-0.1, 0.0, 0.2, 0.0),
         (Figure(11, "Poincare map y2dot(y2)", "poincare", "y2", "quasi-periodic"),)),
    Case("fig15", _FIG15, (-0.1, 0.0, 0.2, 0.0),
         (Figure(15, "phase portrait and Poincare map y1dot(y1)", "phase+poincare", "y1", "chaotic",
                 (0.23, -0.01, -0.15, -0.28)),
          Figure(16, "phase portrait and Poincare map y2dot(y2)", "phase+poincare", "y2", "chaotic")),
         "Fig. 16: parameters as Fig. 15"),
    Case("fig17", dict(gamma=3.0, beta=0.04, v0=0.2, alpha0=0.1, alpha1=0.03, alpha2=0.0, beta1=0.31, beta2=0.1,
                       xi1=0.12, xi2=2.0), (0.0, 0.7, 0.0, 0.0),
         (Figure(17, "phase portrait and Poincare map y2dot(y2)", "phase+poincare", "y2", "periodic",
                 (-0.01, -0.04, -0.19, -0.19)),)),
    Case("fig18", _FIG18, (0.0, 5.0, 0.0, -5.0),
         (Figure(18, "phase portrait and Poincare map y1dot(y1)", "phase+poincare", "y1", "chaotic",
                 (0.48, -0.08, -1.42, -6.31)),
          Figure(19, "phase portrait y2dot(y2)", "phase", "y2", "chaotic"),
          Figure(21, "phase portrait y2dot(y2)", "phase", "y2", "chaotic", (),
                 "caption: parameters as Fig. 18"),
          Figure(22, "phase portrait and Poincare map y2dot(y2)", "phase+poincare", "y2",
                 "chaotic (hyperchaotic in the text)", (0.36, 0.21, -0.42, -0.43),
                 "caption: as Fig. 21; text: d_L = 2.35"),
          Figure(23, "phase portrait and Poincare map y1dot(y1)", "phase+poincare", "y1", "chaotic", (),
                 "caption: as Fig. 21")),
         "the garbled initial condition of the Fig. 18 caption is read as y1 = y2 = 0, y1dot = 5, y2dot = -5; "
         "Figs. 19 and 21 say 'same as Fig. 18' and Figs. 22 and 23 'same as Fig. 21', so all five show one orbit, "
         "although the paper prints two different spectra for it (Figs. 18 and 22)"),
    Case("fig20", dict(gamma=1.0, beta=1.0, v0=0.05, alpha0=0.03, alpha1=0.03, alpha2=0.03, beta1=0.1, beta2=0.1,
                       xi1=0.12, xi2=1.0), (0.4, -0.56, -0.12, 0.12),
         (Figure(20, "phase portrait and Poincare map y2dot(y2)", "phase+poincare", "y2", "periodic",
                 (-0.16, -0.17, -0.31, -0.33)),)),
    Case("fig24", _FIG24, (0.0, 0.0, 0.2, 0.0),
         (Figure(24, "phase portrait and Poincare map y1dot(y1)", "phase+poincare", "y1", "quasi-periodic",
                 (-0.00, -0.03, -0.20, -0.20)),
          Figure(25, "phase portrait and Poincare map y2dot(y2)", "phase+poincare", "y2", "quasi-periodic")),
         "Fig. 25: parameters as Fig. 24"),
)


# (transient, time) per case where the captions' 500 + 2000 would cost too much. Measured with
# ``--cost`` (dp5, four exponents, rtol 1e-8; CPU time per unit of dimensionless time on one
# core): sticking at eps = 1e3 makes the steps 1e-5..1e-4 and the cost 30..120 ms per unit;
# the slip-only sets (Figs. 5/9, 15/16) cost 0.1 ms per unit.
BUDGET = {
    "fig03": (100.0, 400.0),     # ~117 ms/unit, periodic
    "fig04": (100.0, 400.0),     # ~111 ms/unit, periodic (same parameters as Fig. 3)
    "fig07": (200.0, 800.0),     # ~104 ms/unit
    "fig17": (200.0, 1000.0),    # ~53 ms/unit
}


def case(name):
    for c in CASES:
        if c.name == name:
            return c
    raise KeyError(name)


@dataclass
class Outcome:
    case: Case
    result: object                  # point.PointResult (exponents, first section)
    other: object = None            # point.PointResult on the other section (state alone), or None
    settings: dict = field(default_factory=dict)
    wall_s: float = 0.0
    cpu_s: float = 0.0              # CPU time of this process (the wall time counts other load too)
    figure: str = ""


def compute_case(c, settings):
    """The point of one case on its section (with exponents), and on the other section (state
    alone) when its captions show both masses' maps."""
    t0, c0 = time.perf_counter(), time.process_time()
    res = compute_point("stickslip", c.params, c.x0, replace(settings, section=c.section))
    other = None
    if c.other_section:
        other = compute_point("stickslip", c.params, c.x0, replace(settings, section=c.other_section, exponents=0))
    return Outcome(c, res, other, replace(settings, section=c.section).to_dict(), time.perf_counter() - t0,
                   time.process_time() - c0)


def render_case(out, figdir, dpi=110):
    """The summary figure of one case: time histories, phase portraits with the section points,
    the Poincare map(s) and the exponents' convergence. Returns the path written."""
    c, res = out.case, out.result
    window = c.window or None
    traj = point_trajectory(res, duration=window, from_start=c.from_start)
    title = f"Paper Figs. {', '.join(str(f.number) for f in c.figures)}"
    fig = render.make_point_summary(res, traj, other=out.other, title=title)
    path = render.save(fig, Path(figdir) / c.name, formats=("png",), dpi=dpi)[0]
    _shrink_png(path)
    out.figure = path.name
    return path


def _shrink_png(path, colors=256):
    """Re-encode a figure with an adaptive 256-colour palette (line art loses nothing visible;
    the files for the repository get about half as large)."""
    from PIL import Image
    with Image.open(path) as im:
        q = im.convert("RGB").quantize(colors=colors, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    q.save(path, optimize=True)


# --------------------------------------------------------------------------------------------
# The table

def _spec(values, stderr=None):
    if values is None or len(values) == 0:
        return "-"
    parts = []
    for k, v in enumerate(values):
        v = float(v)
        s = f"{v:+.3f}" if math.isfinite(v) else str(v)
        if stderr is not None and k < len(stderr) and math.isfinite(float(stderr[k])):
            s += f" ± {float(stderr[k]):.3f}"
        parts.append(s)
    return ", ".join(parts)


def _params_text(p):
    return ", ".join(f"{k}={format_number(v)}" for k, v in p.items())


def _regime_text(res):
    r = res.regime.replace("_", "-")
    if res.period:
        r += f", period {res.period}"
    if res.transversally_unstable:
        r += " (transversally unstable: a saddle cycle on y1 = y2)"
    if res.status != "ok":
        r += f" [{res.status}: {res.message}]"
    return r


def differences(fig, res):
    """Why our result for one figure differs from the paper's claims (a sentence or two)."""
    notes = []
    lam = np.asarray(res.exponents, float)
    se = np.asarray(res.exponents_stderr, float)
    paper = np.asarray(fig.paper_exponents, float)
    regime = res.regime
    said = fig.paper_regime.split(" ")[0]
    if said.replace("-", "_") != regime and not (said == "chaotic" and regime == "hyperchaotic"):
        notes.append(f"regime differs: the paper says {fig.paper_regime}, we find {_regime_text(res)}")
    if res.transversally_unstable:
        notes.append("periodic in the section but lambda1 > 0: a saddle cycle on the invariant subspace y1 = y2 "
                     "(symmetric parameters started symmetrically): perturbations off the subspace grow at the rate "
                     "lambda1, so the paper's periodic orbit is not an attractor of the full system")
    if lam.size and res.status == "ok":
        zero = [k for k in range(lam.size) if abs(lam[k]) <= max(4 * se[k], 5e-3)]
        at_rest = regime == "equilibrium"
        if not at_rest and not zero:
            notes.append("no exponent is zero within 4 standard errors although an orbit of an autonomous flow "
                         "off an equilibrium has one: the averaging time is too short for it")
        if paper.size:
            pz = np.sum(np.abs(paper) < 0.005)
            if pz == 0:
                notes.append("the printed spectrum has no zero exponent, which an autonomous flow off an "
                             "equilibrium must have")
            div = res.divergence_mean
            if math.isfinite(div) and abs(paper.sum() - div) > 0.05 * max(1.0, abs(div)):
                notes.append(f"the printed exponents sum to {paper.sum():+.2f}, but the sum must equal the mean "
                             f"divergence {div:+.3f} on this orbit (ours sum to {lam.sum():+.3f})")
            if paper.size == lam.size:
                dev = np.abs(paper - lam)
                big = [k + 1 for k in range(lam.size) if dev[k] > max(4 * se[k], 0.02)]
                if big:
                    notes.append("lambda_" + ",".join(map(str, big)) + (" differs" if len(big) == 1 else " differ")
                                 + " beyond 4 standard errors")
    if fig.paper_note:
        notes.append(f"paper: {fig.paper_note}")
    return "; ".join(notes) if notes else "agrees"


def write_table(outcomes, path, settings, total_s, header=""):
    lines = [
        "# The paper's point figures, recomputed",
        "",
        "Awrejcewicz & Olejnik (2003), Int. J. Bifurcation Chaos 13(4): Figs. 3-7, 9-11 and 15-25, with the "
        "parameters and initial conditions of their captions (the paper's x1, x2 = our y1, y2; its x1dot, x2dot = "
        "our y1dot, y2dot; states in the order y1, y1dot, y2, y2dot). Generated by "
        "`python reproduce/paper.py --out docs` (`reproduce/paper.py` holds the captions as data).",
        "",
        "How to read it:",
        "",
        "* eps is not given in the captions; eps = 1e3 (the paper: arctan is then almost sgn) is used throughout. "
        "The attractor type of several captions changes between eps = 1e2, 1e3 and 1e4.",
        "* beta2 > 0 is a hardening cubic spring (see docs/model.md): with the printed softening sign every caption "
        "escapes to infinity.",
        "* Sections: the paper records a point of one mass where the other mass's velocity changes sign. A caption's "
        "Poincare map y1dot(y1) is taken on y2dot = 0 (downward), y2dot(y2) on y1dot = 0 (downward); where the "
        "captions of one parameter set show both, the second map comes from a second run on the other section "
        "(state alone).",
        "* The paper's printed spectra are its claims, not targets: an orbit of an autonomous flow off an "
        "equilibrium has one zero exponent, and the sum of all four must equal the time-averaged divergence "
        "(trace of the Jacobian) on the same orbit. Several printed spectra have no zero exponent or the wrong sum.",
        "* Figs. 3, 4, 6 and 10 have symmetric parameters (xi1 = xi2, alpha1 = alpha2, beta = 1) and start on the "
        "invariant subspace y1 = y2, where the orbit stays. There it is periodic, as the paper says, but lambda1 > 0 "
        "measures its instability across the subspace: a saddle cycle, which a perturbation off y1 = y2 leaves "
        "(reported as periodic, transversally unstable).",
        "* Exponents are given with their standard error (batch means over 10 blocks of the averaging time). A "
        "second exponent of only -0.002..-0.03 (Figs. 17, 18) means the orbit approaches its cycle slowly: the "
        "section points still drift along short arcs at the end of the run. A periodic label is given only to a "
        "cycle confirmed by Newton on the return map (`cycles.cycle_of_orbit`), and its exponents are then its "
        "Floquet exponents (exact, standard error 0); a point the rule cannot decide in its time is "
        "`undetermined` (docs/regimes.md).",
        "* The bifurcation diagrams (Figs. 12, 27, 28) and the chaos map come from the workflow (`make run`, "
        "`results/<scene>/figures/`). In our Fig. 12(a) the scenario the paper describes at xi2 ~ 1.22 (a "
        "period-6 orbit, period doubling, then a jump to another attractor) appears at xi2 ~ 1.44, so the window "
        "of Fig. 12(b), xi2 in (1.1, 1.3), shows the period-6 orbit alone. The caption of Fig. 12 gives neither "
        "xi1 (0.1 as in Fig. 28 is assumed) nor eps, and its text names the initial condition twice with "
        "different values (x2 = 0.1 and 0.2; 0.2 is used): a shift of the crisis in xi2 is what an unstated "
        "parameter would give.",
        "",
        "Settings: " + ", ".join(f"{k}={v}" for k, v in settings.items()
                                 if k in ("method", "rtol", "atol", "transient", "time", "exponents", "h_max")) +
        f". Method auto chose {', '.join(sorted({o.result.method for o in outcomes}))} (`orbit.resolve_method`). "
        f"Total compute {total_s:.0f} s CPU on one core (the points alone, without figures).",
        "",
    ]
    if header:
        lines += [header, ""]
    lines += ["| Fig. | shows | caption parameters and initial condition | our figure | our exponents (± stderr) | "
              "paper's exponents | our regime | differences |",
              "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    rows = sorted(((f, out) for out in outcomes for f in out.case.figures), key=lambda r: r[0].number)
    for f, out in rows:
        c, res = out.case, out.result
        params = _params_text(c.params) + "; x0 = (" + ", ".join(_fmt_num(v) for v in c.x0) + ")"
        lines.append(
            f"| {f.number} | {f.shows} | {params} | [{out.figure}](figures/{out.figure}) | "
            f"{_spec(res.exponents, res.exponents_stderr)} | {_spec(f.paper_exponents)} | {_regime_text(res)} | "
            f"{differences(f, res)} |")
    lines += ["", "## Per parameter set", ""]
    for out in outcomes:
        c, res = out.case, out.result
        lines += [f"### {c.name}: Figs. {', '.join(str(f.number) for f in c.figures)}", "",
                  f"![{c.name}](figures/{out.figure})", ""]
        if c.note:
            lines += [f"Caption read as: {c.note}.", ""]
        lines += [
            f"* section {res.settings['section']}: {res.n_crossings} crossings; status {res.status}"
            + (f"; {res.message}" if res.message else ""),
            f"* exponents {_spec(res.exponents, res.exponents_stderr)}; sum {np.sum(res.exponents):+.4f}, mean "
            f"divergence {res.divergence_mean:+.4f}; Kaplan-Yorke dimension {res.kaplan_yorke:.3f}",
            f"* stick fractions y1: {res.stick_fraction[0]:.3f}, y2: {res.stick_fraction[1]:.3f}; "
            f"{res.n_steps} steps with {res.method}; {out.cpu_s:.1f} s CPU",
        ]
        if out.other is not None:
            o = out.other
            lines.append(f"* second run on {o.settings['section']} (state alone): {o.n_crossings} crossings, "
                         f"regime {_regime_text(o)}")
        lines.append("")
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text("\n".join(lines))
    return path


def _fmt_num(v):
    return format_number(v)


# --------------------------------------------------------------------------------------------

def cost_probe(settings, time_units=40.0, names=None, max_wall=15.0):
    """Integrate each case for ``time_units`` from its initial condition (at most ``max_wall``
    seconds each) and print steps and wall time per time unit, to size the full run."""
    rows = []
    for c in CASES:
        if names and c.name not in names:
            continue
        s = replace(settings, transient=0.0, time=time_units, section=c.section, n_history=10, max_wall=max_wall)
        t0 = time.perf_counter()
        r = compute_point("stickslip", c.params, c.x0, s)
        w = time.perf_counter() - t0
        reached = max(r.t_end, 1e-9)
        rows.append((c.name, r.method, r.n_steps / reached, w / reached, r.status))
        print(f"{c.name}: {r.method} t={r.t_end:.4g} {rows[-1][2]:.3g} steps/unit, {rows[-1][3] * 1e3:.1f} ms/unit, "
              f"status {r.status}, stick {np.round(r.stick_fraction, 2)}", flush=True)
    return rows


# Names this module's classes have had in cache files: run as a script (``__main__``), imported as
# ``paper`` or by ``stickslip bench paper``, and the package module it was before it moved here.
_CACHE_MODULE_NAMES = {"__main__", "paper", "stickslip_bench_paper", "stickslip_core.paper"}


def _load_cached(path):
    import pickle

    class _Unpickler(pickle.Unpickler):
        def find_class(self, module, name):
            return super().find_class(__name__ if module in _CACHE_MODULE_NAMES else module, name)
    try:
        with open(path, "rb") as f:
            return _Unpickler(f).load()
    except (OSError, EOFError, pickle.UnpicklingError, AttributeError, ImportError):
        return None


def _store(path, outcome):
    import pickle
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(str(path) + ".tmp")
    with open(tmp, "wb") as f:
        pickle.dump(outcome, f)
    tmp.replace(path)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python reproduce/paper.py", description=plain_text(__doc__.splitlines()[0]))
    ap.add_argument("--out", default="docs", help="docs directory: figures into OUT/figures, table into OUT/paper.md")
    ap.add_argument("--cases", help="comma-separated subset of " + ",".join(c.name for c in CASES))
    ap.add_argument("--transient", type=float, default=500.0)
    ap.add_argument("--time", type=float, default=2000.0)
    ap.add_argument("--full", action="store_true",
                    help="the captions' times for every case (default: the shorter BUDGET times where a case "
                         "is expensive)")
    ap.add_argument("--cache", help="directory of computed cases: reused when the settings match, so that "
                                    "figures and table can be remade without recomputing")
    ap.add_argument("--exponents", type=int, default=4)
    ap.add_argument("--method", default="auto")
    ap.add_argument("--cost", action="store_true", help="only measure the cost per time unit of each case")
    ap.add_argument("--dpi", type=float, default=110.0)
    ap.add_argument("--json", help="also write the results as JSON here")
    args = ap.parse_args(argv)
    settings = Settings(method=args.method, transient=args.transient, time=args.time, exponents=args.exponents)
    names = set(args.cases.split(",")) if args.cases else None
    if args.cost:
        cost_probe(settings, names=names)
        return 0
    out = Path(args.out)
    outcomes = []
    shortened = {}
    for c in CASES:
        if names and c.name not in names:
            continue
        s = settings
        if not args.full and c.name in BUDGET:
            s = replace(settings, transient=BUDGET[c.name][0], time=BUDGET[c.name][1])
            shortened[c.name] = BUDGET[c.name]
        cached = _load_cached(Path(args.cache) / f"{c.name}.pickle") if args.cache else None
        if (cached is not None and cached.settings == replace(s, section=c.section).to_dict()
                and (cached.case.params, cached.case.x0, cached.case.other_section)
                == (c.params, c.x0, c.other_section)):
            cached.case = c
            o = cached
        else:
            o = compute_case(c, s)
            if args.cache:
                _store(Path(args.cache) / f"{c.name}.pickle", o)
        render_case(o, out / "figures", dpi=args.dpi)
        outcomes.append(o)
        r = o.result
        print(f"{c.name}: {r.regime} {np.round(r.exponents, 4)} ({o.cpu_s:.1f} s CPU, {r.n_steps} steps, {r.method}, "
              f"transient {s.transient:g}, time {s.time:g})", file=sys.stderr, flush=True)
    total = sum(o.cpu_s for o in outcomes)
    header = ""
    if shortened:
        header = ("Shorter times where a point is expensive (the cost grows with the time the masses stick, "
                  "see `BUDGET` in `reproduce/paper.py`): " +
                  ", ".join(f"{k}: transient {a:g}, time {b:g}" for k, (a, b) in shortened.items()) + ".")
    write_table(outcomes, out / "paper.md", settings.to_dict(), total, header)
    if args.json:
        Path(args.json).write_text(json.dumps({o.case.name: o.result.to_dict() for o in outcomes}, indent=1))
    return 0


if __name__ == "__main__":
    # Run the importable module's main (this file as ``paper``: its directory is sys.path[0]),
    # so that the classes in the cache files are paper's, not __main__'s.
    import paper as _paper
    sys.exit(_paper.main())
