"""Figures: a point's time history, phase portraits, Poincare map and exponents' convergence
(the paper's Figs. 3-25 and 13-14), and an atlas's bifurcation diagram, chaos map, regime map
and period map.

Each public function writes one figure as PNG and PDF (``formats``) and returns the paths
written; a ``make_*`` twin returns the ``matplotlib.figure.Figure`` itself (for tests and
notebooks). Figures are built on ``matplotlib.figure.Figure`` with the Agg canvas, never
through ``pyplot``: no global state, no backend switching, nothing pops up in a notebook, and
matplotlib is imported only when a figure is made, so the core modules stay light.

Axis labels use the paper's notation in mathtext: states ``y1 -> $y_1$``, ``y1dot ->
$\\dot y_1$``; parameters ``xi2 -> $\\xi_2$``, ``gamma -> $\\gamma$``, ``v0 -> $V_0$``,
``eps -> $\\varepsilon$``; exponents ``$\\lambda_i$``.
"""
import json
import math
import re
from pathlib import Path

import numpy as np

from .atlas import model_name
from .attractors import basins_dataset
from .errors import InputError
from .compare import AGREEMENT
from .formatting import format_number, format_with_error
from .regimes import REGIMES
from .sections import Section
from .systems import get_system
from .trajectory import point_trajectory

DPI = 150
FORMATS = ("png", "pdf")

# --------------------------------------------------------------------------------------------
# Names in the paper's notation

_GREEK = {"alpha", "beta", "gamma", "delta", "xi", "sigma", "rho", "mu", "nu", "omega", "tau", "theta", "lambda",
          "kappa", "zeta", "eta", "phi", "psi", "chi"}
_SPECIAL = {"eps": r"\varepsilon", "epsilon": r"\varepsilon", "v0": "V_0"}
_NAME = re.compile(r"^([A-Za-z]+?)(\d*)(dot)?$")


def _symbol(name):
    if name in _SPECIAL:
        return _SPECIAL[name]
    m = _NAME.match(name)
    if not m:
        return name.replace("_", r"\_")
    base, idx, dot = m.groups()
    base = "\\" + base if base in _GREEK else base
    if idx:
        base = f"{base}_{{{idx}}}"
    return rf"\dot {base}" if dot else base


def tex(name):
    """Mathtext for a state or parameter name: ``y1dot -> $\\dot y_{1}$``, ``xi2 -> $\\xi_{2}$``."""
    return f"${_symbol(str(name))}$"


def _param_text(params, exclude=(), width=95):
    """``$\\gamma$=3, $\\beta$=1, ...`` wrapped into lines of about ``width`` characters."""
    items = [f"{tex(k)}={format_number(v)}" for k, v in params.items() if k not in exclude]
    lines, line, n = [], [], 0
    for item in items:
        visible = len(re.sub(r"[${}\\]|dot |varepsilon|alpha|beta|gamma|xi|sigma", "x", item))
        if line and n + visible > width:
            lines.append(", ".join(line))
            line, n = [], 0
        line.append(item)
        n += visible + 2
    if line:
        lines.append(", ".join(line))
    return "\n".join(lines)


# --------------------------------------------------------------------------------------------
# Output

def _figure(width, height):
    from matplotlib.figure import Figure
    return Figure(figsize=(width, height), layout="constrained")


def save(fig, stem, formats=FORMATS, dpi=DPI):
    """Write ``fig`` as ``stem.<fmt>`` for each format; returns the paths. ``stem`` may carry a
    suffix (it is replaced)."""
    stem = Path(stem)
    if stem.suffix.lower() in (".png", ".pdf", ".svg"):
        stem = stem.with_suffix("")
    stem.parent.mkdir(parents=True, exist_ok=True)
    paths = []
    for fmt in formats:
        path = stem.with_name(f"{stem.name}.{fmt}")
        fig.savefig(path, dpi=dpi, metadata=_metadata(fmt))
        paths.append(path)
    return paths


def _metadata(fmt):
    # Reproducible files: no creation date in PDF, the software named in both.
    if fmt == "pdf":
        return {"Creator": "stickslip", "CreationDate": None}
    if fmt == "png":
        return {"Software": "stickslip"}
    return None


# --------------------------------------------------------------------------------------------
# Point figures

def phase_pairs(state_names):
    """State index pairs for phase portraits: (q, qdot) where both names exist (the masses of
    the stick-slip model), else consecutive pairs (x-y, x-z for a 3-D flow)."""
    names = list(state_names)
    pairs = [(i, names.index(q + "dot")) for i, q in enumerate(names) if q + "dot" in names]
    if pairs:
        return pairs
    n = len(names)
    if n == 3:
        return [(0, 1), (0, 2)]
    return [(i, i + 1) for i in range(0, n - 1, 2)]


def poincare_pair(state_names, section_index):
    """The pair of the Poincare map: the (q, qdot) pair without the section's coordinate (the
    paper: "when y1dot changes its sign, a point of mass m2 is recorded"), else the first two
    coordinates other than the section's."""
    pairs = phase_pairs(state_names)
    for pair in pairs:
        if section_index not in pair and len(pairs) > 1 and _is_dot_pair(state_names, pair):
            return pair
    others = [i for i in range(len(state_names)) if i != section_index]
    return (others[0], others[1])


def _is_dot_pair(names, pair):
    return names[pair[1]] == names[pair[0]] + "dot"


def _section_of(result):
    """The point's section; an empty ``settings.section`` means the system's default."""
    text = result.settings.get("section") or getattr(get_system(result.system), "default_section", "")
    try:
        return Section.parse(text, list(result.state_names))
    except InputError:
        return None


def _section_text(section, names):
    if section is None:
        return "section"
    arrow = {-1: "downward", 1: "upward", 0: "both directions"}[section.direction]
    return f"{tex(names[section.index])} = {format_number(section.value)} ({arrow})"


def _point_title(result, what):
    head = f"{result.system}: {what} - regime {result.regime.replace('_', '-')}"
    if result.period:
        head += f", period {result.period}"
    if result.transversally_unstable:
        head += " (transversally unstable)"
    if result.status not in ("ok", result.regime):
        head += f" [{result.status}]"
    return head + "\n" + _param_text(result.params, width=110)


def point_figures(result, outdir, trajectory=None, prefix="", formats=FORMATS, dpi=DPI):
    """The figures of one point (a ``point.PointResult``) in ``outdir``; returns the paths.

    time_history, phase_portraits (Poincare points as red squares) and poincare_map always;
    exponents (running estimates against time, final values with standard errors in the
    legend) when the point computed exponents. ``trajectory``: a ``trajectory.Trajectory``
    for the time history and phase portraits; by default a window continuing the point's
    orbit from its final state is integrated (``trajectory.point_trajectory``).
    """
    outdir = Path(outdir)
    traj = trajectory if trajectory is not None else point_trajectory(result)
    figs = {
        "time_history": make_time_history(result, traj),
        "phase_portraits": make_phase_portraits(result, traj),
        "poincare_map": make_poincare_map(result),
    }
    if result.history is not None and np.size(result.history):
        figs["exponents"] = make_exponents(result)
    paths = []
    for name, fig in figs.items():
        paths += save(fig, outdir / f"{prefix}{name}", formats, dpi)
    return paths


def _positions(names):
    """State indices drawn in a time history: the coordinates q of (q, qdot) pairs, else all."""
    pairs = phase_pairs(names)
    if pairs and all(_is_dot_pair(names, p) for p in pairs):
        return [p[0] for p in pairs]
    return list(range(len(names)))


def _draw_time(ax, traj, i):
    ax.plot(traj.t, traj.x[:, i], color="k", lw=0.8)
    ax.set_ylabel(tex(traj.state_names[i]))
    ax.grid(alpha=0.3)


def make_time_history(result, traj):
    names = list(traj.state_names)
    idx = _positions(names)
    fig = _figure(9, 1.2 + 1.9 * len(idx))
    axes = fig.subplots(len(idx), 1, sharex=True, squeeze=False)[:, 0]
    for ax, i in zip(axes, idx):
        _draw_time(ax, traj, i)
    axes[-1].set_xlabel("$t$")
    _trajectory_note(axes[0], traj)
    fig.suptitle(_point_title(result, "time history"), fontsize=9)
    return fig


def _trajectory_note(ax, traj):
    if traj.status != "ok":
        ax.text(0.01, 0.95, traj.message, transform=ax.transAxes, va="top", color="C3", fontsize=8)


def _poincare_points(result):
    pts = np.asarray(result.poincare, float)
    return pts[:, 1:] if pts.size else np.zeros((0, len(result.state_names)))


def _draw_phase(ax, result, traj, i, j, points_from=None):
    """Phase portrait x_j(x_i) of the sampled trajectory, with the section points of
    ``points_from`` (default ``result``) as red squares."""
    names = list(traj.state_names)
    src = points_from if points_from is not None else result
    pts = _poincare_points(src)
    ax.plot(traj.x[:, i], traj.x[:, j], color="0.25", lw=0.5, label="trajectory")
    if len(pts):
        section = _section_of(src)
        ax.plot(pts[:, i], pts[:, j], ls="none", marker="s", ms=_marker_size(pts), mfc="red", mec="darkred",
                mew=0.3, label="Poincaré points")
        # Said in the title, not a legend: a legend has no free corner on a filled portrait.
        ax.set_title(f"red: {len(pts)} section points at {_section_text(section, names)}", fontsize=8)
    ax.set_xlabel(tex(names[i]))
    ax.set_ylabel(tex(names[j]))
    ax.grid(alpha=0.3)
    _belt_line(ax, result, names, j, traj.x[:, j])


def make_phase_portraits(result, traj):
    names = list(traj.state_names)
    pairs = phase_pairs(names)
    fig = _figure(4.6 * len(pairs) + 0.4, 4.9)
    axes = fig.subplots(1, len(pairs), squeeze=False)[0]
    for ax, (i, j) in zip(axes, pairs):
        _draw_phase(ax, result, traj, i, j)
    fig.suptitle(_point_title(result, "phase portraits"), fontsize=9)
    return fig


def _belt_line(ax, result, names, j, values):
    # Sticking shows as the horizontal line qdot = V_0 (the paper's Fig. 6): mark the belt speed
    # where the orbit comes near it (elsewhere the line would only stretch the axes).
    if not (names[j].endswith("dot") and "v0" in result.params) or not np.isfinite(values).any():
        return
    v0 = result.params["v0"]
    lo, hi = np.nanmin(values), np.nanmax(values)
    if lo - 0.05 * (hi - lo) <= v0 <= hi + 0.05 * (hi - lo):
        ax.axhline(v0, color="C0", lw=0.6, ls=":", zorder=0, label=f"belt speed {tex('v0')}")


def _marker_size(pts):
    """Red squares sized by the number of distinct section points (a cycle's repeated points
    count once), large for a few, small for a cloud."""
    pts = np.asarray(pts, float)
    if pts.ndim != 2 or not len(pts):
        return 4.0
    scale = max(1.0, float(np.nanmax(np.abs(pts))))
    k = len(np.unique(np.round(pts / scale, 5), axis=0))
    return float(np.clip(12.0 / math.sqrt(max(k, 1)), 1.2, 5.0))


def _map_pair(result):
    names = list(result.state_names)
    section = _section_of(result)
    return poincare_pair(names, section.index if section else -1)


def _draw_map(ax, result):
    """The Poincare map of ``result``: its section points in the plane of the coordinates the
    section does not fix (``poincare_pair``). Returns a one-line description."""
    names = list(result.state_names)
    section = _section_of(result)
    i, j = _map_pair(result)
    pts = _poincare_points(result)
    if len(pts):
        ax.plot(pts[:, i], pts[:, j], ls="none", marker="s", ms=_marker_size(pts), mfc="red", mec="darkred",
                mew=0.3)
        _min_span(ax, pts[:, i], pts[:, j])
    else:
        ax.text(0.5, 0.5, "no section crossings", transform=ax.transAxes, ha="center")
    ax.set_xlabel(tex(names[i]))
    ax.set_ylabel(tex(names[j]))
    ax.grid(alpha=0.3)
    stored = f"{len(pts)} points" + (f" of {result.n_crossings} crossings" if result.n_crossings > len(pts) else "")
    return f"Poincaré map at {_section_text(section, names)}, {stored}"


def _min_span(ax, x, y, rel=0.05):
    """Axis limits at least ``rel`` times the points' magnitude wide: the points of a cycle
    agree to the integrator's accuracy, and autoscaling would blow that noise up to full axes."""
    for values, setter in ((x, ax.set_xlim), (y, ax.set_ylim)):
        v = np.asarray(values, float)
        v = v[np.isfinite(v)]
        if not v.size:
            continue
        lo, hi = float(v.min()), float(v.max())
        half = 0.5 * rel * max(1.0, float(np.max(np.abs(v))))
        if hi - lo < 2 * half:
            mid = 0.5 * (lo + hi)
            setter(mid - half, mid + half)
    ax.ticklabel_format(useOffset=False)


def make_poincare_map(result):
    fig = _figure(5.6, 5.2)
    ax = fig.add_subplot()
    what = _draw_map(ax, result)
    fig.suptitle(_point_title(result, what), fontsize=8)
    return fig


def make_point_summary(result, traj, other=None, title=None):
    """One figure of a point: time histories, phase portraits with section points, the
    Poincare map(s) and the exponents' convergence (the docs' paper figures).

    ``other``: a second ``PointResult`` of the same orbit on another section (e.g. y2dot = 0
    beside y1dot = 0), whose map is drawn too; each phase portrait then carries the points of
    the section that does not fix its own coordinates, as the paper's captions do."""
    names = list(traj.state_names)
    pairs = phase_pairs(names)[:2]
    pos = _positions(names)[:2]
    runs = [result] + ([other] if other is not None else [])
    has_exp = result.history is not None and np.size(result.history)
    if other is None:
        mosaic = [["t0", "p0", "m0"], ["t1", "p1", "ex" if has_exp else "m0"]]
        size = (15.5, 8.2)
    else:
        mosaic = [["t0", "p0", "p1", "ex"], ["t1", "m0", "m1", "ex"]]
        size = (19.5, 8.2)
    fig = _figure(*size)
    axd = fig.subplot_mosaic(mosaic)
    for k in range(2):
        if k < len(pos):
            _draw_time(axd[f"t{k}"], traj, pos[k])
            axd[f"t{k}"].set_xlabel("$t$")
        if k < len(pairs):
            i, j = pairs[k]
            src = result
            for r in runs:
                sec = _section_of(r)
                if sec is not None and sec.index not in (i, j):
                    src = r
                    break
            _draw_phase(axd[f"p{k}"], result, traj, i, j, points_from=src)
    _trajectory_note(axd["t0"], traj)
    axd["t0"].set_title(f"time history, $t$ = {format_number(traj.t[0])}..{format_number(traj.t[-1])}"
                        if len(traj.t) else "time history", fontsize=9)
    # Each map goes under the phase portrait of the same plane.
    slots = {tuple(p): k for k, p in enumerate(pairs)}
    used = set()
    for r in runs:
        k = slots.get(tuple(_map_pair(r)), 0)
        k = k if (other is not None and k not in used) else min(set(range(len(runs))) - used)
        used.add(k)
        axd[f"m{k}"].set_title(_draw_map(axd[f"m{k}"], r), fontsize=8)
    if has_exp:
        _draw_exponents(axd["ex"], result)
        axd["ex"].set_title("convergence of the Lyapunov exponents", fontsize=9)
    head = _point_title(result, title or "summary")
    fig.suptitle(head, fontsize=10)
    return fig


def _draw_exponents(ax, result):
    t = np.asarray(result.history_t, float)
    hist = np.asarray(result.history, float)
    for k in range(hist.shape[1]):
        lam = float(result.exponents[k])
        se = float(result.exponents_stderr[k]) if k < len(result.exponents_stderr) else float("nan")
        label = rf"$\lambda_{{{k + 1}}}$ = " + format_with_error(lam, se)
        y = hist[:, k]
        ok = np.isfinite(y)
        ax.plot(t[ok], y[ok], lw=1.2, color=f"C{k}", label=label)
    # A sticking mass contracts at rates of 1e2..1e4: on a linear axis the upper exponents would
    # be flat lines at 0. A symmetric log axis shows both, linear only below the scale of the
    # first two (exponents_linthresh), so that each of them has decades of its own.
    lam = np.asarray(result.exponents, float)
    lam = lam[np.isfinite(lam)]
    if lam.size >= 2:
        top = max(abs(lam[0]), abs(lam[1]), 0.01)
        if lam.min() < -50.0 * top:
            ax.set_yscale("symlog", linthresh=exponents_linthresh(result.exponents, result.exponents_stderr),
                          linscale=1.0)
    ax.axhline(0.0, color="k", lw=0.6, ls=":")
    ax.set_xlabel("averaging time $t$ (after the transient)")
    ax.set_ylabel(r"running estimate of $\lambda_i$")
    ax.grid(alpha=0.3)
    # The sum of the exponents equals the mean divergence only for the whole spectrum: beside a
    # part of it the two would read as a failed identity.
    parts = []
    ex = np.asarray(result.exponents, float)
    if ex.size == get_system(result.system).dim and np.all(np.isfinite(ex)):
        parts.append(f"sum = {ex.sum():.4g}, mean divergence = {result.divergence_mean:.4g}")
    if math.isfinite(result.kaplan_yorke):
        parts.append(f"$d_L$ = {result.kaplan_yorke:.3f}")
    ax.legend(title=", ".join(parts) or None, fontsize=8, title_fontsize=8, loc="best", framealpha=0.85)


def exponents_linthresh(exponents, stderr, floor=1e-3):
    """The linear band of the exponents' symlog axis: the power of ten at or below the smallest
    scale of lambda1 and lambda2, each its |value| where it is resolved (beyond two standard
    errors), else twice its standard error (its noise), and at least ``floor`` (the default
    lambda_floor). Below that band an exponent is zero within its error; above it, log decades."""
    scales = []
    for k in range(min(2, len(exponents))):
        lam = abs(float(exponents[k]))
        se = float(stderr[k]) if k < len(stderr) and math.isfinite(float(stderr[k])) else 0.0
        scales.append(lam if lam > 2.0 * se else 2.0 * se)
    s = max(min(scales, default=floor), floor)
    return 10.0 ** math.floor(math.log10(s))


def make_exponents(result):
    """Running estimates of the exponents against the averaging time: all together (as the
    paper's Figs. 13-14, final values with standard errors in the legend) and, below, one
    zoomed panel per exponent with its final value and +-1 standard error band, where the
    convergence of exponents of very different sizes can be read."""
    t = np.asarray(result.history_t, float)
    hist = np.asarray(result.history, float)
    m = hist.shape[1]
    fig = _figure(max(7.5, 2.6 * m), 6.6)
    axd = fig.subplot_mosaic([["all"] * m, [f"e{k}" for k in range(m)]], height_ratios=[2.0, 1.0])
    _draw_exponents(axd["all"], result)
    for k in range(m):
        lam = float(result.exponents[k])
        se = float(result.exponents_stderr[k]) if k < len(result.exponents_stderr) else float("nan")
        y = hist[:, k]
        ok = np.isfinite(y)
        sub = axd[f"e{k}"]
        sub.plot(t[ok], y[ok], lw=1.0, color=f"C{k}")
        if math.isfinite(lam):
            sub.axhline(lam, color="k", lw=0.6, ls="--")
            band = se if math.isfinite(se) else 0.0
            if band > 0:
                sub.axhspan(lam - band, lam + band, color=f"C{k}", alpha=0.2, lw=0)
            tail = y[ok][len(y[ok]) // 4:]
            if tail.size:
                lo, hi = min(tail.min(), lam - 2 * band), max(tail.max(), lam + 2 * band)
                pad = 0.15 * (hi - lo) if hi > lo else 0.05 * max(abs(lam), 1e-3)
                sub.set_ylim(lo - pad, hi + pad)
        sub.set_title(rf"$\lambda_{{{k + 1}}}$", fontsize=9)
        sub.tick_params(labelsize=7)
        sub.grid(alpha=0.3)
        sub.set_xlabel("$t$", fontsize=8)
    fig.suptitle(_point_title(result, "convergence of the Lyapunov exponents"), fontsize=9)
    return fig


# --------------------------------------------------------------------------------------------
# Atlas figures

_NON_PARAM_DIMS = ("branch", "crossing", "state", "multiplier", "exponent", "mass")
_BRANCH_COLOURS = {"up": "tab:blue", "down": "tab:red"}
REGIME_COLOURS = {
    "failed": "#000000", "escaped": "#7f7f7f", "equilibrium": "#9ecae1", "periodic": "#31a354",
    "quasi_periodic": "#c7e9c0", "chaotic": "#fd8d3c", "hyperchaotic": "#a50f15", "aperiodic": "#d9c99e",
    "undetermined": "#b15dc9",
}


def _open(ds):
    if ds is None or not isinstance(ds, (str, Path)):
        return ds
    import xarray as xr
    return xr.open_dataset(ds, engine="h5netcdf")   # as the atlas package: one HDF5 library per process


def swept_dims(ds):
    """The swept parameters of an atlas: the dimensions of its per-point variables other than
    branch, crossing, state, exponent and mass, in their order."""
    for name in ("regime", "lambda_max", "period", "n_crossings", "poincare"):
        if name in ds:
            return [d for d in ds[name].dims if d not in _NON_PARAM_DIMS]
    raise InputError("atlas", "no per-point variable (regime, lambda_max, period, n_crossings, poincare)",
                     "an atlas written by stickslip merge")


def fixed_params(ds, exclude=()):
    """Fixed parameters from the atlas attributes: attributes named after a parameter, a
    ``params``/``fixed_params`` JSON attribute, or ``param_<name>`` attributes."""
    try:
        names = get_system(str(ds.attrs.get("system", "stickslip"))).param_names
    except InputError:
        names = ()
    out = {}
    for key in ("fixed_params", "params", "fixed"):
        v = ds.attrs.get(key)
        if isinstance(v, str):
            try:
                v = json.loads(v)
            except ValueError:
                v = None
        if isinstance(v, dict):
            out.update({k: val for k, val in v.items() if _is_number(val)})
    for name in names:
        for key in (name, f"param_{name}", f"fixed_{name}"):
            if key in ds.attrs and _is_number(ds.attrs[key]):
                out[name] = ds.attrs[key]
    if names:
        out = {k: out[k] for k in names if k in out}
    return {k: v for k, v in out.items() if k not in exclude}


def _is_number(v):
    try:
        return np.ndim(v) == 0 and math.isfinite(float(v))
    except (TypeError, ValueError):
        return False


def _atlas_title(ds, what, swept):
    scene = ds.attrs.get("scene_name") or ds.attrs.get("scene")
    if not isinstance(scene, str) or "\n" in scene or len(scene) > 60:
        scene = ""      # the scene's YAML text, not its name
    head = f"{scene}: {what}" if isinstance(scene, str) and scene else what
    if isinstance(ds.attrs.get("slice"), str):      # stickslip render --sel: the line of a 2-D atlas
        head += f" at {ds.attrs['slice']}"
    if ds.attrs.get("system") in ("stickslip", "stickslip_exact"):
        head += f"; {model_name(ds)}"
    # eps is not a parameter of dry friction (the exact model accepts and ignores it)
    exclude = tuple(swept) + (("eps",) if ds.attrs.get("system") == "stickslip_exact" else ())
    fixed = _param_text(fixed_params(ds, exclude=exclude), width=100)
    return head + ("\n" + fixed if fixed else "")


def _section_attr(ds):
    """The section of the atlas's Poincare sets in mathtext (``$\\dot y_1$ = 0 (downward)``),
    from a ``section`` attribute or the ``settings`` JSON attribute; None if not recorded."""
    text = ds.attrs.get("section")
    if not isinstance(text, str):
        s = ds.attrs.get("settings")
        if isinstance(s, str):
            try:
                s = json.loads(s)
            except ValueError:
                s = None
        text = s.get("section") if isinstance(s, dict) else None
    if not text:
        try:
            text = get_system(str(ds.attrs.get("system", "stickslip"))).default_section
        except (InputError, AttributeError):
            return None
    names = [str(v) for v in ds["state"].values] if "state" in ds.coords else []
    try:
        return _section_text(Section.parse(text, names), names)
    except InputError:
        return text


def _branches(ds):
    if "branch" in ds.dims:
        return [str(b) for b in ds["branch"].values]
    return [None]


def _sel_branch(da, branch):
    return da if branch is None or "branch" not in da.dims else da.sel(branch=branch)


def _run_label(ds, branch, primary):
    if branch is not None:
        return f"follow, {branch}"
    mode = ds.attrs.get("mode")
    if mode == "fixed":
        return "fixed initial condition"
    if mode == "follow":
        return f"follow, {ds.attrs.get('follow_directions', '')}".rstrip(", ")
    return "fixed initial condition" if primary else "overlay"


def bifurcation_diagram(ds, outpath, coordinate="y2", overlay=None, formats=FORMATS, dpi=DPI):
    """Poincare coordinate against the swept parameter (the paper's Figs. 12, 27, 28); returns
    the paths written. ``ds``/``overlay``: atlases (Datasets or paths) of one swept parameter;
    fixed-IC runs in black, follow branches up in blue and down in red, a second fixed-IC
    atlas given as ``overlay`` in red."""
    return save(make_bifurcation(ds, coordinate, overlay), outpath, formats, dpi)


def make_bifurcation(ds, coordinate="y2", overlay=None):
    ds = _open(ds)
    overlay = _open(overlay)
    swept = swept_dims(ds)
    if len(swept) != 1:
        raise InputError("atlas", f"a bifurcation diagram needs one swept parameter, this atlas has {swept}",
                         "a 1-D atlas, or select a slice: ds.sel(name=value)")
    par = swept[0]
    runs = []
    for k, d in enumerate([ds] + ([overlay] if overlay is not None else [])):
        if "poincare" not in d:
            raise InputError("atlas", "no variable 'poincare'", "an atlas with Poincare sets")
        states = [str(s) for s in d["poincare"]["state"].values]
        if coordinate not in states:
            raise InputError("coordinate", f"unknown state {coordinate!r}", ", ".join(states))
        if k and swept_dims(d) != [par]:
            raise InputError("overlay", f"sweeps {swept_dims(d)}, the atlas sweeps {[par]}", f"an atlas over {par}")
        for branch in _branches(d):
            pts = _sel_branch(d["poincare"].sel(state=coordinate), branch).transpose(par, "crossing")
            y = np.asarray(pts.values, float)
            x = np.broadcast_to(np.asarray(d[par].values, float)[:, None], y.shape)
            ok = np.isfinite(y)
            colour = _BRANCH_COLOURS.get(branch, "k" if k == 0 else "tab:red") if branch else ("k" if k == 0
                                                                                              else "tab:red")
            runs.append((x[ok], y[ok], colour, _run_label(d, branch, k == 0)))
    total = sum(len(r[0]) for r in runs)
    fig = _figure(9, 5.6)
    ax = fig.add_subplot()
    size = float(np.clip(3e4 / max(total, 1), 0.15, 6.0))
    alpha = 0.7 if len(runs) > 1 else 1.0
    for r, (x, y, colour, label) in enumerate(runs):
        # Later runs are drawn smaller, so that coinciding points of the first stay visible as halos.
        ax.scatter(x, y, s=size * (1.0 if r == 0 else 0.45), c=colour, marker="o", linewidths=0, alpha=alpha,
                   rasterized=True, label=f"{label} ({len(x)} points)", gid="poincare")
    _mark_failed(ax, ds, par)
    ax.set_xlabel(tex(par))
    ax.set_ylabel(tex(coordinate))
    _set_xaxis(ax, ds, par)
    ax.grid(alpha=0.25)
    if runs:
        from matplotlib.collections import PathCollection
        leg = ax.legend(loc="best", fontsize=8, framealpha=0.85)
        for handle in leg.legend_handles:
            if isinstance(handle, PathCollection):
                handle.set_sizes([18.0])
                handle.set_alpha(1.0)
    section = _section_attr(ds)
    where = f" at {section}" if section else ""
    fig.suptitle(_atlas_title(ds, f"bifurcation diagram, {tex(coordinate)}{where} against {tex(par)}", [par]),
                 fontsize=9)
    return fig


_SPECIAL_MARKS = {"fold": ("o", "tab:orange", "F"), "period_doubling": ("s", "tab:purple", "PD"),
                  "neimark_sacker": ("D", "tab:green", "NS"), "stick_change": ("^", "tab:brown", "SC")}


def branch_diagram(branches, outpath, coordinate=None, overlay=None, formats=FORMATS, dpi=DPI):
    """Continued branches of cycles (``stickslip continue``: datasets or paths) against their
    parameter: each cycle's section crossings in ``coordinate``, stable solid, unstable dashed,
    special points marked and labelled (F fold, PD period doubling, NS Neimark-Sacker, SC change
    of stick pattern), over the brute-force diagram of a 1-D atlas of the same parameter
    (``overlay``) in grey. Returns the paths written."""
    return save(make_branch_diagram(branches, coordinate, overlay), outpath, formats, dpi)


def make_branch_diagram(branches, coordinate=None, overlay=None):
    from matplotlib.lines import Line2D
    branches = [_open(b) for b in (branches if isinstance(branches, (list, tuple)) else [branches])]
    if not branches:
        raise InputError("branches", "none given", "one or more branch files of stickslip continue")
    par = branches[0].attrs["continuation_parameter"]
    states = [str(v) for v in branches[0]["state"].values]
    coordinate = coordinate or ("y2" if "y2" in states else states[-1])
    if coordinate not in states:
        raise InputError("coordinate", f"unknown state {coordinate!r}", ", ".join(states))
    atlas = _open(overlay)
    if atlas is not None:
        fig = make_bifurcation(atlas, coordinate)
        ax = fig.axes[0]
        for coll in ax.collections:
            coll.set_color("0.6")
            coll.set_label(f"brute force: {coll.get_label()}")
    else:
        fig = _figure(9, 5.6)
        ax = fig.add_subplot()
        ax.set_xlabel(tex(par))
        ax.set_ylabel(tex(coordinate))
        ax.grid(alpha=0.25)
    colours = ["k", "tab:blue", "tab:red", "tab:green", "tab:olive"]
    for b, ds in enumerate(branches):
        if ds.attrs.get("continuation_parameter") != par:
            raise InputError("branches", f"continued in {ds.attrs.get('continuation_parameter')}, not {par}",
                             f"branches of one parameter ({par})")
        x = np.asarray(ds[par].values, float)
        y = np.asarray(ds.crossings.sel(state=coordinate).values, float)      # point x crossing
        stable = np.asarray(ds.stable.values, bool)
        colour = colours[b % len(colours)]
        period = int(ds.attrs["period_crossings"])
        for state, style in ((True, "-"), (False, "--")):
            for c in range(y.shape[1]):
                yy = np.where(stable == state, y[:, c], np.nan)
                # a change of stability joins both styles at the point where it happens
                edge = np.r_[False, stable[1:] != stable[:-1]] | np.r_[stable[:-1] != stable[1:], False]
                yy = np.where(edge, y[:, c], yy)
                label = (f"period {period}, {x.min():.4g}..{x.max():.4g}, {'stable' if state else 'unstable'}"
                         if c == 0 else None)
                ax.plot(x, yy, style, color=colour, lw=1.1 if state else 0.9, label=label, gid="branch")
        kinds = ds.special_kind.attrs["flag_meanings"].split()
        ys = np.asarray(ds.special_crossings.sel(state=coordinate).values, float)
        for k, p_, yv in zip(ds.special_kind.values, ds.special_param.values, ys):
            marker, mc, text = _SPECIAL_MARKS[kinds[int(k)]]
            ax.plot(np.full(yv.size, p_), yv, marker, color=mc, ms=6, mec="k", mew=0.5, ls="", gid="special")
            ax.annotate(f"{text} {p_:.5f}", (p_, np.nanmin(yv)), textcoords="offset points", xytext=(3, -9),
                        fontsize=6.5, color=mc)
    handles = [Line2D([], [], marker=m, color=c, ls="", mec="k", mew=0.5, label=f"{t}: {k.replace('_', ' ')}")
               for k, (m, c, t) in _SPECIAL_MARKS.items()]
    ax.legend(handles=ax.get_legend_handles_labels()[0] + handles, loc="best", fontsize=7, framealpha=0.85)
    d0 = branches[0]
    fig.suptitle(_atlas_title(d0, f"cycles continued in {tex(par)}, section {d0.attrs.get('section', '')}",
                              [par]), fontsize=9)
    return fig


def curves_over_map(curves, atlas, outpath, kind="chaos_map", formats=FORMATS, dpi=DPI):
    """Curves of folds and period doublings continued in two parameters (``stickslip continue
    --param2``) over a 2-D atlas's chaos map (``kind`` chaos_map) or regime map (regime_map) of
    the same two parameters. Returns the paths written."""
    return save(make_curves_over_map(curves, atlas, kind), outpath, formats, dpi)


def make_curves_over_map(curves, atlas, kind="chaos_map"):
    curves = [_open(c) for c in (curves if isinstance(curves, (list, tuple)) else [curves])]
    ds = _open(atlas)
    makers = {"chaos_map": make_chaos_map, "regime_map": make_regime_map}
    if kind not in makers:
        raise InputError("kind", f"unknown map {kind!r}", ", ".join(makers))
    fig = makers[kind](ds)
    swept = swept_dims(ds)
    if len(swept) != 2:
        raise InputError("atlas", f"curves are drawn over a 2-D map, this atlas sweeps {swept}", "a 2-D atlas")
    x, y = swept
    styles = {"fold": ("tab:orange", "-"), "period_doubling": ("tab:purple", "--")}
    seen = set()
    for c in curves:
        names = (c.attrs.get("continuation_parameter"), c.attrs.get("second_parameter"))
        if set(names) != {x, y}:
            raise InputError("curves", f"a curve in {names} over a map of ({x}, {y})", f"curves in ({x}, {y})")
        colour, ls = styles.get(c.attrs.get("curve_of"), ("k", "-"))
        label = f"{c.attrs.get('curve_of', '').replace('_', ' ')}, period {c.attrs.get('period_crossings')}"
        for ax in fig.axes[:1] if "branch" not in ds.dims else fig.axes[:-1]:
            ax.plot(c[x].values, c[y].values, ls, color=colour, lw=1.6, gid="curve",
                    label=None if label in seen else label)
        seen.add(label)
    if seen:
        fig.axes[0].legend(loc="best", fontsize=7, framealpha=0.85)
    return fig


def _set_xaxis(ax, ds, par):
    """Scale (log for a log-spaced parameter) and padded limits of a 1-D atlas's x axis."""
    v = np.asarray(ds[par].values, float)
    if _is_geometric(v):
        ax.set_xscale("log")
        lo, hi = _padded(np.log(v))
        ax.set_xlim(math.exp(lo), math.exp(hi))
    else:
        ax.set_xlim(*_padded(v))


def _padded(v):
    v = np.asarray(v, float)
    lo, hi = float(np.nanmin(v)), float(np.nanmax(v))
    pad = 0.01 * (hi - lo) if hi > lo else 0.5 * max(abs(lo), 1.0)
    return lo - pad, hi + pad


def _mark_failed(ax, ds, par):
    failed = _failed_values(ds, par)
    if len(failed):
        ax.plot(failed, np.full(len(failed), 0.02), ls="none", marker="x", color="0.35", ms=5, mew=1.0,
                transform=ax.get_xaxis_transform(), label=f"escaped or failed ({len(failed)})", gid="failed")
    return len(failed)


def _failed_values(ds, par):
    if "regime" not in ds:
        return np.zeros(0)
    codes = _regime_codes(ds)
    bad = np.isin(codes, [REGIMES.index("failed"), REGIMES.index("escaped")])
    other = tuple(i for i, d in enumerate(ds["regime"].dims) if d != par)
    if other:
        bad = bad.any(axis=other)
    return np.asarray(ds[par].values, float)[bad]


def _regime_names(ds):
    da = ds["regime"]
    meanings = da.attrs.get("flag_meanings")
    values = da.attrs.get("flag_values")
    if isinstance(meanings, str) and values is not None:
        names = meanings.split()
        vals = [int(v) for v in np.atleast_1d(values)]
        if len(names) == len(vals):
            return dict(zip(vals, names))
    return dict(enumerate(REGIMES))


def _regime_codes(ds):
    """Regime codes as ints in ``regimes.REGIMES`` order (-1 where missing), whether the atlas
    stores codes with CF flags or names."""
    v = np.asarray(ds["regime"].values)
    if v.dtype.kind in "USO":
        lookup = {n: i for i, n in enumerate(REGIMES)}
        return np.vectorize(lambda s: lookup.get(s.decode() if isinstance(s, bytes) else str(s), -1))(v)
    names = _regime_names(ds)
    lookup = {n: i for i, n in enumerate(REGIMES)}
    out = np.full(v.shape, -1, dtype=int)
    for val, name in names.items():
        out[v == val] = lookup.get(name, -1)
    return out


def _is_geometric(c):
    """Whether a coordinate is log-spaced (a ``logspace`` axis of a scene): positive, at least
    three values, constant ratios but not constant differences."""
    c = np.asarray(c, float)
    if c.size < 3 or not np.all(c > 0):
        return False
    dl = np.diff(np.log(c))
    return bool(np.allclose(dl, dl[0], rtol=1e-6) and not np.allclose(np.diff(c), c[1] - c[0], rtol=1e-6))


def _edges(c):
    """Cell edges around grid values: midpoints (geometric midpoints on a log-spaced axis)."""
    c = np.asarray(c, float)
    if c.size == 1:
        return np.array([c[0] - 0.5, c[0] + 0.5]) if c[0] <= 0 else np.array([c[0] / 1.1, c[0] * 1.1])
    if _is_geometric(c):
        return np.exp(_edges(np.log(c)))
    mid = 0.5 * (c[1:] + c[:-1])
    return np.concatenate([[2 * c[0] - mid[0]], mid, [2 * c[-1] - mid[-1]]])


def _set_scales(ax, ds, x, y=None):
    if _is_geometric(ds[x].values):
        ax.set_xscale("log")
    if y is not None and _is_geometric(ds[y].values):
        ax.set_yscale("log")


def _two_slope_ticks(norm):
    """Ticks for a colour bar of a TwoSlopeNorm: each half gets its own nice ticks (one linear
    locator over the whole range leaves the shorter half without any)."""
    from matplotlib.ticker import MaxNLocator
    neg = [t for t in MaxNLocator(3).tick_values(norm.vmin, 0.0) if norm.vmin <= t < 0.0]
    pos = [t for t in MaxNLocator(4).tick_values(0.0, norm.vmax) if 0.0 < t <= norm.vmax]
    return neg + [0.0] + pos


def _map_axes(ds, width_1d=9.0):
    swept = swept_dims(ds)
    if len(swept) not in (1, 2):
        raise InputError("atlas", f"maps need one or two swept parameters, this atlas has {swept}",
                         "a 1-D or 2-D atlas, or select a slice: ds.sel(name=value)")
    branches = _branches(ds)
    if len(swept) == 1:
        fig = _figure(width_1d, 4.4)
        axes = [fig.add_subplot()]
        return fig, axes, swept, [None]
    fig = _figure(6.2 * len(branches) + 1.3, 5.6)
    axes = list(fig.subplots(1, len(branches), squeeze=False, sharey=True)[0])
    return fig, axes, swept, branches


def _grid(da, swept, branch):
    x, y = swept
    da = _sel_branch(da, branch).transpose(y, x)
    return np.asarray(da.values, float)


def lambda1(ds):
    """The largest Lyapunov exponent of an atlas: ``lambda_max``, else the spectrum's first."""
    if "lambda_max" in ds:
        return ds["lambda_max"]
    if "spectrum" in ds:
        return ds["spectrum"].isel(exponent=0)
    raise InputError("atlas", "no variable 'lambda_max' or 'spectrum'", "an atlas with exponents")


def _units(da, default="1/time"):
    u = da.attrs.get("units")
    return u if isinstance(u, str) and u and u != "1" else default


def chaos_norm(values):
    """TwoSlopeNorm centred on 0 spanning the 1st..99th percentile of the finite values (so a
    few outliers do not wash out the map; the colour bar then shows extension arrows)."""
    from matplotlib.colors import TwoSlopeNorm
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return TwoSlopeNorm(0.0, -1.0, 1.0)
    lo, hi = np.percentile(v, [1, 99]) if v.size >= 50 else (v.min(), v.max())
    scale = max(abs(lo), abs(hi), 1e-3)
    return TwoSlopeNorm(0.0, min(lo, -1e-3 * scale), max(hi, 1e-3 * scale))


def _extend(values, norm):
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    lo, hi = (v.min() < norm.vmin, v.max() > norm.vmax) if v.size else (False, False)
    return {(False, False): "neither", (True, False): "min", (False, True): "max", (True, True): "both"}[(lo, hi)]


def chaos_map(ds, outpath, formats=FORMATS, dpi=DPI):
    """Largest Lyapunov exponent over the atlas on a diverging map centred on 0 (red: chaos,
    blue: attracting), with the edge of the cells decided chaotic; points without an exponent
    (escaped, failed) in grey. A 1-D atlas gives lambda1 against the parameter with its standard error."""
    return save(make_chaos_map(ds), outpath, formats, dpi)


def _chaotic_cells(ds, swept, branch):
    """Boolean grid of the cells whose regime is decided chaotic or hyperchaotic (None without
    a regime variable)."""
    if "regime" not in ds:
        return None
    codes = ds["regime"].copy(data=_regime_codes(ds))
    g = _grid(codes, swept, branch)
    return np.isin(g, [REGIMES.index("chaotic"), REGIMES.index("hyperchaotic")])


def make_chaos_map(ds):
    import matplotlib
    ds = _open(ds)
    lam = lambda1(ds)
    norm = chaos_norm(lam.values)
    cmap = matplotlib.colormaps["RdBu_r"].with_extremes(bad="0.75")
    fig, axes, swept, branches = _map_axes(ds)
    label = rf"$\lambda_1$ [{_units(lam)}]"
    if len(swept) == 1:
        ax = axes[0]
        par = swept[0]
        for branch in _branches(ds):
            x = np.asarray(ds[par].values, float)
            y = np.asarray(_sel_branch(lam, branch).values, float)
            colour = _BRANCH_COLOURS.get(branch, "0.3")
            ax.plot(x, y, color=colour, lw=0.8, label=None if branch is None else f"follow, {branch}")
            if "lambda_max_stderr" in ds:
                se = np.asarray(_sel_branch(ds["lambda_max_stderr"], branch).values, float)
                ax.fill_between(x, y - se, y + se, color=colour, alpha=0.25, lw=0)
            sc = ax.scatter(x, y, c=y, cmap=cmap, norm=norm, s=14, edgecolors="k", linewidths=0.2, zorder=3,
                            gid="lambda_max")
        ax.axhline(0.0, color="k", lw=0.8, ls="--")
        n_bad = _mark_failed(ax, ds, par)
        _set_xaxis(ax, ds, par)
        ax.set_xlabel(tex(par))
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        if len(_branches(ds)) > 1 or n_bad:
            ax.legend(fontsize=8)
        fig.colorbar(sc, ax=ax, label=label, extend=_extend(lam.values, norm), ticks=_two_slope_ticks(norm))
    else:
        x, y = swept
        for ax, branch in zip(axes, branches):
            c = _grid(lam, swept, branch)
            mesh = ax.pcolormesh(_edges(ds[x].values), _edges(ds[y].values), np.ma.masked_invalid(c), cmap=cmap,
                                 norm=norm, gid="lambda_max", rasterized=True)
            chaos = _chaotic_cells(ds, swept, branch)
            if chaos is not None and min(c.shape) >= 2 and 0 < chaos.sum() < chaos.size:
                # the boundary of the cells decided chaotic: a lambda1 = 0 contour of averages
                # would follow the noise of the cells whose exponent is not resolved
                ax.contour(ds[x].values, ds[y].values, chaos.astype(float), levels=[0.5], colors="k",
                           linewidths=0.9)
            _set_scales(ax, ds, x, y)
            ax.set_xlabel(tex(x))
            if branch is not None:
                ax.set_title(f"follow, {branch}", fontsize=9)
        axes[0].set_ylabel(tex(swept[1]))
        fig.colorbar(mesh, ax=axes, label=label + "  (black line: edge of the cells decided chaotic; grey: none)",
                     extend=_extend(lam.values, norm), ticks=_two_slope_ticks(norm))
    fig.suptitle(_atlas_title(ds, r"largest Lyapunov exponent $\lambda_1$", swept), fontsize=9)
    return fig


def regime_map(ds, outpath, formats=FORMATS, dpi=DPI):
    """Regime of every point (categorical colours, legend with counts)."""
    return save(make_regime_map(ds), outpath, formats, dpi)


MAX_LABELLED_CELLS = 900


def _label_periods(ax, ds, swept, branch):
    """Each periodic cell's period written in it, on grids small enough to read them."""
    if "period" not in ds:
        return
    x, y = swept
    per = _grid(ds["period"], swept, branch)
    if per.size > MAX_LABELLED_CELLS:
        return
    size = max(3.0, min(7.0, 140.0 / max(per.shape)))
    for (j, i), p in np.ndenumerate(per):
        if p > 0:
            ax.text(float(ds[x].values[i]), float(ds[y].values[j]), str(int(p)), ha="center", va="center",
                    fontsize=size, color="white", gid="period_label")


def make_regime_map(ds):
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.patches import Patch
    ds = _open(ds)
    codes = _regime_codes(ds)
    cmap = ListedColormap([REGIME_COLOURS.get(n, "#ffffff") for n in REGIMES]).with_extremes(bad="white")
    norm = BoundaryNorm(np.arange(len(REGIMES) + 1) - 0.5, len(REGIMES))
    fig, axes, swept, branches = _map_axes(ds)
    data = ds["regime"].copy(data=codes.astype(float))
    data = data.where(data >= 0)
    if len(swept) == 1:
        par = swept[0]
        rows = _branches(ds)
        ax = axes[0]
        for r, branch in enumerate(rows):
            c = np.asarray(_sel_branch(data, branch).values, float)[None, :]
            ax.pcolormesh(_edges(ds[par].values), [r, r + 0.9], np.ma.masked_invalid(c), cmap=cmap, norm=norm,
                          gid="regime")
        ax.set_yticks([r + 0.45 for r in range(len(rows))], ["fixed IC" if b is None else f"follow, {b}" for b in rows])
        ax.set_ylim(len(rows), -0.1)
        _set_scales(ax, ds, par)
        ax.set_xlabel(tex(par))
        fig.set_size_inches(9, 1.9 + 0.7 * len(rows))
    else:
        x, y = swept
        for ax, branch in zip(axes, branches):
            ax.pcolormesh(_edges(ds[x].values), _edges(ds[y].values), np.ma.masked_invalid(_grid(data, swept, branch)),
                          cmap=cmap, norm=norm, gid="regime", rasterized=True)
            _label_periods(ax, ds, swept, branch)
            _set_scales(ax, ds, x, y)
            ax.set_xlabel(tex(x))
            if branch is not None:
                ax.set_title(f"follow, {branch}", fontsize=9)
        axes[0].set_ylabel(tex(y))
    present = [(k, n) for k, n in enumerate(REGIMES) if np.any(codes == k)]
    handles = [Patch(facecolor=REGIME_COLOURS[n], edgecolor="0.4", lw=0.4,
                     label=f"{n.replace('_', '-')} ({int(np.sum(codes == k))})") for k, n in present]
    fig.legend(handles=handles, loc="outside right upper", fontsize=8, title="regime", title_fontsize=8)
    fig.suptitle(_atlas_title(ds, "regimes", swept), fontsize=9)
    return fig


AGREEMENT_COLOURS = {"agree": "#f0f0f0", "regime": "#d62728", "period": "#ff9896", "lambda1": "#1f77b4",
                     "not_comparable": "#b15dc9", "lambda1_unresolved": "#aec7e8"}


def disagreement_map(agr, outpath, formats=FORMATS, dpi=DPI):
    """Where two atlases of one grid differ (``compare.agreement``): regime, period, lambda1
    beyond its errors, not comparable (undetermined or failed on a side), agree."""
    return save(make_disagreement_map(agr), outpath, formats, dpi)


def make_disagreement_map(agr):
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.patches import Patch
    codes = np.asarray(agr.agreement.values)
    cmap = ListedColormap([AGREEMENT_COLOURS[n] for n in AGREEMENT])
    norm = BoundaryNorm(np.arange(len(AGREEMENT) + 1) - 0.5, len(AGREEMENT))
    swept = list(agr.agreement.dims)
    fig = _figure(7.5, 5.6 if len(swept) == 2 else 2.6)
    ax = fig.add_subplot()
    if len(swept) == 2:
        x, y = swept                     # as the atlas maps: the first swept parameter across
        data = agr.agreement.transpose(y, x).values.astype(float)
        ax.pcolormesh(_edges(agr[x].values), _edges(agr[y].values), data, cmap=cmap, norm=norm, gid="agreement",
                      rasterized=True)
        _set_scales(ax, agr, x, y)
        ax.set_ylabel(tex(y))
    else:
        x = swept[0]
        ax.pcolormesh(_edges(agr[x].values), [0, 1], codes[None, :].astype(float), cmap=cmap, norm=norm,
                      gid="agreement")
        ax.set_yticks([])
        _set_scales(ax, agr, x)
    ax.set_xlabel(tex(x))
    handles = [Patch(facecolor=AGREEMENT_COLOURS[n], edgecolor="0.4", lw=0.4,
                     label=f"{n.replace('_', ' ')} ({int(np.sum(codes == k))})") for k, n in enumerate(AGREEMENT)
               if np.any(codes == k)]
    fig.legend(handles=handles, loc="outside right upper", fontsize=8, title="differs in", title_fontsize=8)
    fig.suptitle(f"{agr.attrs.get('a', 'a')} against {agr.attrs.get('b', 'b')}", fontsize=9)
    return fig


def eps_convergence_map(conv, outpath, formats=FORMATS, dpi=DPI):
    """log10 of the smallest eps from which the smoothed law agrees with dry friction at every
    larger eps (``compare.eps_convergence``); white: not by the largest eps swept."""
    return save(make_eps_convergence_map(conv), outpath, formats, dpi)


def make_eps_convergence_map(conv):
    import matplotlib
    v = np.log10(np.asarray(conv.eps_converged.values, float))
    dims = list(conv.eps_converged.dims)
    eps = np.asarray(conv.eps.values, float)
    cmap = matplotlib.colormaps["viridis"].with_extremes(bad="white")
    fig = _figure(7.5, 5.6 if len(dims) == 2 else 3.0)
    ax = fig.add_subplot()
    lo, hi = float(np.log10(eps.min())), float(np.log10(eps.max()))
    if len(dims) == 2:
        x, y = dims
        data = np.log10(np.asarray(conv.eps_converged.transpose(y, x).values, float))
        mesh = ax.pcolormesh(_edges(conv[x].values), _edges(conv[y].values), np.ma.masked_invalid(data), cmap=cmap,
                             vmin=lo, vmax=hi, gid="eps_converged")
        ax.set_ylabel(tex(y))
    else:
        x = dims[0]
        mesh = ax.pcolormesh(_edges(conv[x].values), [0, 1], np.ma.masked_invalid(v[None, :]), cmap=cmap,
                             vmin=lo, vmax=hi, gid="eps_converged")
        ax.set_yticks([])
    ax.set_xlabel(tex(x))
    n_not = int(np.sum(~np.isfinite(v)))
    fig.colorbar(mesh, ax=ax, label=r"$\log_{10}\,\varepsilon$ from which smoothed = dry friction"
                 + f"  (white: not by {eps.max():g}, {n_not} cells)")
    fig.suptitle("where the smoothed law converges to dry friction", fontsize=9)
    return fig


def period_map(ds, outpath, formats=FORMATS, dpi=DPI):
    """Period (section points per period) of the periodic points; the others in grey."""
    return save(make_period_map(ds), outpath, formats, dpi)


def make_period_map(ds):
    import matplotlib
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.patches import Patch
    ds = _open(ds)
    if "period" not in ds:
        raise InputError("atlas", "no variable 'period'", "an atlas with periods")
    per = ds["period"].astype(float)
    per = per.where(per > 0)
    pmax = int(np.nanmax(per.values)) if np.any(np.isfinite(per.values)) else 1
    cmap = ListedColormap(_category_colours(pmax)).with_extremes(bad="0.85")
    norm = BoundaryNorm(np.arange(pmax + 1) + 0.5, pmax)
    fig, axes, swept, branches = _map_axes(ds)
    if len(swept) == 1:
        par = swept[0]
        ax = axes[0]
        for branch in _branches(ds):
            x = np.asarray(ds[par].values, float)
            y = np.asarray(_sel_branch(per, branch).values, float)
            mesh = ax.scatter(x, y, c=y, cmap=cmap, norm=norm, s=16, edgecolors="k", linewidths=0.2,
                              marker="o" if branch != "down" else "v", gid="period",
                              label=None if branch is None else f"follow, {branch}")
            bad = np.isin(_sel_branch(ds["regime"].copy(data=_regime_codes(ds)), branch).values,
                          [REGIMES.index("failed"), REGIMES.index("escaped")]) if "regime" in ds else False
            off = ~np.isfinite(y) & ~bad
            ax.plot(x[off], np.zeros(off.sum()), ls="none", marker="_", color="0.45", ms=7, mew=1.2)
        _mark_failed(ax, ds, par)
        _set_xaxis(ax, ds, par)
        ax.set_xlabel(tex(par))
        ax.set_ylabel("period (section points)")
        ax.set_ylim(-0.5, pmax + 0.8)
        ax.grid(alpha=0.3)
        if len(_branches(ds)) > 1:
            ax.legend(fontsize=8)
    else:
        x, y = swept
        for ax, branch in zip(axes, branches):
            mesh = ax.pcolormesh(_edges(ds[x].values), _edges(ds[y].values),
                                 np.ma.masked_invalid(_grid(per, swept, branch)), cmap=cmap, norm=norm, gid="period",
                                 rasterized=True)
            _set_scales(ax, ds, x, y)
            ax.set_xlabel(tex(x))
            if branch is not None:
                ax.set_title(f"follow, {branch}", fontsize=9)
        axes[0].set_ylabel(tex(y))
        fig.legend(handles=[Patch(facecolor="0.85", edgecolor="0.4", lw=0.4, label="not periodic")],
                   loc="outside lower right", fontsize=8)
    ticks = list(range(1, pmax + 1)) if pmax <= 20 else list(range(1, pmax + 1, max(1, pmax // 10)))
    cb = fig.colorbar(mesh, ax=axes, label="period [section points per cycle]", ticks=ticks)
    cb.ax.tick_params(labelsize=7)
    note = " (dash at 0: not periodic)" if len(swept) == 1 else ""
    fig.suptitle(_atlas_title(ds, "period of the periodic points" + note, swept), fontsize=9)
    return fig


def _category_colours(k):
    """k distinct colours without greys (grey means "not periodic"): tab10 or tab20 less their
    grey entries, viridis beyond."""
    import matplotlib
    tab10 = [c for i, c in enumerate(matplotlib.colormaps["tab10"].colors) if i != 7]
    tab20 = [c for i, c in enumerate(matplotlib.colormaps["tab20"].colors) if i not in (14, 15)]
    if k <= len(tab10):
        return tab10[:k]
    if k <= len(tab20):
        return tab20[:k]
    return matplotlib.colormaps["viridis"](np.linspace(0, 1, k))


_KIND_COLOURS = {"cycle": ("tab:blue", "tab:cyan", "tab:green", "tab:olive", "navy", "teal"),
                 "equilibrium": ("0.2",), "torus": ("tab:purple", "orchid"), "chaotic": ("tab:red", "salmon", "darkred"),
                 "aperiodic": ("tab:orange", "gold"), "escaped": ("0.85",), "failed": ("k",)}


def attractor_colours(b):
    """One colour per attractor of a ``basins_dataset``: a palette per kind, in catalogue order."""
    used, out = {}, []
    for kind in b.attractor_kind.values:
        pal = _KIND_COLOURS.get(str(kind), ("0.5",))
        k = used.get(kind, 0)
        out.append(pal[k % len(pal)])
        used[kind] = k + 1
    return out


def attractor_label(b, j, frac=None, err=None):
    """``#j kind (period p)``, and with ``frac`` its basin fraction +- ``err``."""
    kind, per = str(b.attractor_kind.values[j]), int(b.attractor_period.values[j])
    saddle = "attractor_stable" in b and not int(b.attractor_stable.values[j])
    name = f"#{j} {kind}" + (f" (period {per}{', unstable' if saddle else ''})" if kind == "cycle" else "")
    return name if frac is None else f"{name}: {frac:.3f} +- {err:.3f}"


def state_dims(ds):
    """(swept initial states, swept parameters) of an atlas, in its order."""
    states = str(ds.attrs.get("state_names", "")).split()
    swept = swept_dims(ds)
    return [d for d in swept if d in states], [d for d in swept if d not in states]


def basin_map(ds, outpath, formats=FORMATS, dpi=DPI):
    """Basins of attraction over a 2-D grid (two swept initial states, or any 2-D atlas): each
    cell coloured by its attractor (``attractors.identify``), the legend with each attractor's
    kind, period and basin fraction +- its error, the title with the basin entropy and the
    boundary basin entropy (Daza et al. 2016). Returns the paths written."""
    return save(make_basin_map(ds), outpath, formats, dpi)


def make_basin_map(ds):
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.patches import Patch
    ds = _open(ds)
    swept = swept_dims(ds)
    if len(swept) != 2 or "branch" in ds.dims:
        raise InputError("atlas", f"a basin map needs two swept axes (initial states), this atlas sweeps {swept}",
                         "a scene sweeping two states, e.g. {state: y1, ...} and {state: y2, ...}")
    b = basins_dataset(ds)
    x, y = swept
    colours = attractor_colours(b)
    m = len(colours)
    fig = _figure(7.4, 5.8)
    ax = fig.add_subplot()
    ids = np.asarray(b.attractor_id.transpose(x, y).values, float).T
    ax.pcolormesh(_edges(ds[x].values), _edges(ds[y].values), np.ma.masked_less(ids, 0),
                  cmap=ListedColormap(colours or ["w"]), norm=BoundaryNorm(np.arange(max(m, 1) + 1) - 0.5, max(m, 1)),
                  rasterized=True, gid="basins")
    ax.set_xlabel(tex(x))
    ax.set_ylabel(tex(y))
    handles = [Patch(facecolor=colours[j], edgecolor="0.4", lw=0.4,
                     label=attractor_label(b, j, float(b.fraction.values[j]), float(b.fraction_error.values[j])))
               for j in range(m)]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, framealpha=0.9)
    ent = ""
    if "basin_entropy" in b.attrs:
        ent = (f"; S_b = {b.attrs['basin_entropy']:.3f}, S_bb = {b.attrs['boundary_basin_entropy']:.3f}"
               f" ({b.attrs['entropy_box']} x {b.attrs['entropy_box']} boxes"
               + (", fractal boundary: S_bb > log 2" if b.attrs["fractal_boundary"] else "") + ")")
    fig.suptitle(_atlas_title(ds, f"basins of attraction over {tex(x)}, {tex(y)}{ent}", swept), fontsize=9)
    return fig


def basin_fractions(ds, outpath, overlay=None, coordinate="y2", formats=FORMATS, dpi=DPI):
    """Basin fractions along the one swept parameter of an atlas that also sweeps initial states
    (``attractors.identify_along``: attractors linked across the parameter), stacked, with the
    sampling error; above it, with ``overlay`` (a 1-D atlas of the same parameter, e.g. the
    follow-mode sweep), its bifurcation diagram. Returns the paths written."""
    return save(make_basin_fractions(ds, overlay, coordinate), outpath, formats, dpi)


def make_basin_fractions(ds, overlay=None, coordinate="y2"):
    ds = _open(ds)
    overlay = _open(overlay)
    states, params = state_dims(ds)
    if len(params) != 1 or not states:
        raise InputError("atlas", f"basin fractions need one swept parameter and swept initial states, this atlas "
                         f"sweeps parameters {params} and states {states}", "a scene sweeping one parameter and states")
    par = params[0]
    b = basins_dataset(ds, along=par)
    colours = attractor_colours(b)
    x = np.asarray(ds[par].values, float)
    f = np.asarray(b.fraction.values, float)            # (par, attractor)
    fig = _figure(9, 7.0 if overlay is not None else 4.6)
    axes = fig.subplots(2, 1, sharex=True, height_ratios=[1.2, 1]) if overlay is not None else [fig.add_subplot()]
    if overlay is not None:
        top = axes[0]
        for branch in _branches(overlay):
            pts = _sel_branch(overlay["poincare"].sel(state=coordinate), branch).transpose(par, "crossing")
            yv = np.asarray(pts.values, float)
            xv = np.broadcast_to(np.asarray(overlay[par].values, float)[:, None], yv.shape)
            ok = np.isfinite(yv)
            top.scatter(xv[ok], yv[ok], s=0.6, c=_BRANCH_COLOURS.get(branch, "k") if branch else "k", linewidths=0,
                        rasterized=True, label=_run_label(overlay, branch, True))
        top.set_ylabel(tex(coordinate))
        top.legend(fontsize=7, loc="best")
        top.grid(alpha=0.25)
    ax = axes[-1]
    ax.stackplot(x, f.T, colors=colours, labels=[attractor_label(b, j) for j in range(f.shape[1])], alpha=0.85)
    base = np.cumsum(f, axis=1)
    n_cells = int(np.prod([ds.sizes[d] for d in states]))
    for j in range(f.shape[1] - 1):              # the error of a cumulative share F: sqrt(F (1 - F) / N)
        err = np.sqrt(np.clip(base[:, j] * (1.0 - base[:, j]), 0.0, None) / n_cells)
        ax.fill_between(x, base[:, j] - err, base[:, j] + err, color="k", alpha=0.15, lw=0)
    ax.set_xlabel(tex(par))
    ax.set_ylabel("basin fraction")
    ax.set_ylim(0, 1)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7)
    fig.suptitle(_atlas_title(ds, f"basin fractions along {tex(par)} ({n_cells} initial states per value over "
                                  f"{', '.join(tex(d) for d in states)}; grey: +- the sampling error)", params),
                 fontsize=9)
    return fig


ATLAS_FIGURES = {"bifurcation": bifurcation_diagram, "chaos_map": chaos_map, "regime_map": regime_map,
                 "period_map": period_map, "basin_map": basin_map, "basin_fractions": basin_fractions}
