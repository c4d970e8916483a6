"""The chaos map's label error against its cost: a long-run reference set of random cells of the
chaos_xi2_gamma family, and the regime rules at several settings measured on it.

1. Reference: ``--cells`` cells at seeded uniform random positions in the map's range (xi2,
   gamma in [0.1, 2.1]; off any grid), each run from the map's initial condition and transient
   with two exponents for 4e4 time units; the decision rule (``regimes.decide``, confidence
   0.9999, 20 batches) is asked at 2e4 and at 4e4 on the same trajectory. A cell whose two
   labels (regime and period) agree and are decided is a reference cell; the others are set
   aside as ambiguous and counted. Cached in ``benchmarks/out/regimes_reference.csv``
   (``--fresh`` recomputes).
2. Candidates: each setting of ``CANDIDATES`` (the new rule: minimum and cap of the averaging
   time, confidence; the rule of 2026-12-18 at the default map's settings of that day) on every
   reference cell: the label, its CPU time (process time of the point), the averaging time.
3. Report: per candidate the share of reference cells mislabelled (a decided label that differs
   from the reference's regime or period) and undetermined, mean and median CPU per point, and
   the confusion matrix; written to ``benchmarks/out/regimes.csv`` and ``docs/regimes.md``.

Run from the repository root: ``nice .venv/bin/python benchmarks/regimes.py [--cells 240]
[--jobs 2]``.
"""
import argparse
import csv
import datetime
import os
import platform
import statistics
import sys
import time
from collections import Counter
from multiprocessing import Pool
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import rule_2026_12 as old_rule  # noqa: E402
from stickslip_core.batches import batch_stderr  # noqa: E402
from stickslip_core.formatting import plain_text  # noqa: E402
from stickslip_core.lyapunov import exponents_from_run, quantile  # noqa: E402
from stickslip_core.orbit import run_orbit  # noqa: E402
from stickslip_core.point import at_rest, compute_point  # noqa: E402
from stickslip_core.regimes import (K_REGULAR, REGIMES, TORUS_DIGITS, TORUS_DIGITS_01, birkhoff_digits,  # noqa: E402
                                    decide, zero_one_k)
from stickslip_core.settings import Settings  # noqa: E402
from stickslip_core.systems import get_system  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "benchmarks" / "out"
FAMILY = dict(xi1=0.1, beta=21, v0=0.2, alpha0=0.0045, alpha1=0.01, alpha2=0.19, beta1=0.12, beta2=0.2, eps=1e3)
X0 = [-0.1, 0.0, 0.2, 0.0]
TRANSIENT = 300.0
REFERENCE = dict(transient=TRANSIENT, time=2e4, max_time=4e4, exponents=2, n_history=200, n_batches=20,
                 confidence=0.9999)
# name -> settings; "old" runs the rule of 2026-12-18 at that day's default map settings.
CANDIDATES = {
    "old (time 400, stderr 0.01)": dict(rule="old", transient=TRANSIENT, time=400, target_stderr=0.01, exponents=2),
    "new 200..3200": dict(transient=TRANSIENT, time=200, max_time=3200, exponents=2, n_batches=20),
    "new 200..6400": dict(transient=TRANSIENT, time=200, max_time=6400, exponents=2, n_batches=20),
    "new 200..12800": dict(transient=TRANSIENT, time=200, max_time=12800, exponents=2, n_batches=20),
    "new 400..12800": dict(transient=TRANSIENT, time=400, max_time=12800, exponents=2, n_batches=20),
    "new 200..25600": dict(transient=TRANSIENT, time=200, max_time=25600, exponents=2, n_batches=20),
    "new 200..12800, 0.99": dict(transient=TRANSIENT, time=200, max_time=12800, exponents=2, n_batches=20,
                                 confidence=0.99),
}
REF_FIELDS = ("cell", "xi2", "gamma", "label", "period", "label_half", "period_half", "lambda1", "stderr1", "lambda2",
              "stderr2", "digits", "cpu_s", "reference")
FIELDS = ("candidate", "cell", "xi2", "gamma", "reference", "label", "period", "lambda1", "stderr1", "lambda2",
          "ref_lambda2", "ref_stderr2", "digits", "averaged_time", "cpu_s")


def cells(n, seed):
    rng = np.random.default_rng(seed)
    return [(i, float(a), float(b)) for i, (a, b) in enumerate(rng.uniform(0.1, 2.1, size=(n, 2)))]


def label(reg):
    return f"{reg.name}:{reg.period}" if reg.name == "periodic" else reg.name


def reference_cell(args):
    system, (i, xi2, gamma) = args
    sysm = get_system(system)
    st = Settings(**REFERENCE).validated()
    seen = []

    def stop(run):
        seen.append(decide(run, exponents_from_run(run), at_rest(run)))
        return False

    c0 = time.process_time()
    run = run_orbit(sysm, dict(FAMILY, xi2=xi2, gamma=gamma), X0, st, stop=stop)
    ex = exponents_from_run(run)
    final = decide(run, ex, at_rest(run))
    cpu = time.process_time() - c0
    half = seen[0] if seen else final
    stable = final.decided and half.decided and label(final) == label(half)
    return {"cell": i, "xi2": xi2, "gamma": gamma, "label": final.name, "period": final.period,
            "label_half": half.name, "period_half": half.period, "lambda1": ex.values[0], "stderr1": ex.stderr[0],
            "lambda2": ex.values[1], "stderr2": ex.stderr[1], "digits": final.digits, "cpu_s": cpu,
            "reference": label(final) if stable else "ambiguous"}


def candidate_cell(args):
    system, name, cell, ref, ref_lam2, ref_se2 = args
    i, xi2, gamma = cell
    kw = dict(CANDIDATES[name])
    rule = kw.pop("rule", "new")
    st = Settings(**kw).validated()
    params = dict(FAMILY, xi2=xi2, gamma=gamma)
    c0 = time.process_time()
    if rule == "old":
        run = run_orbit(system, params, X0, st, periodic=lambda pts: old_rule.find_period(pts, st))
        ex = exponents_from_run(run)
        reg, per = old_rule.classify(run, ex.values, ex.stderr) if not at_rest(run) else ("equilibrium", 0)
        lab = f"{reg}:{per}" if reg == "periodic" else reg
        lam, se, digits, T = ex.values[0], ex.stderr[0], float("nan"), run.averaged_time
        lam2 = ex.values[1]
    else:
        r = compute_point(system, params, X0, st)
        lab = f"periodic:{r.period}" if r.regime == "periodic" else r.regime
        lam, se, lam2, T = r.exponents[0], r.exponents_stderr[0], r.exponents[1], r.averaged_time
        digits = r.digits
    cpu = time.process_time() - c0
    return {"candidate": name, "cell": i, "xi2": xi2, "gamma": gamma, "reference": ref, "label": lab,
            "period": lab.split(":")[1] if ":" in lab else 0, "lambda1": lam, "stderr1": se, "lambda2": lam2,
            "ref_lambda2": ref_lam2, "ref_stderr2": ref_se2, "digits": digits,
            "averaged_time": T, "cpu_s": cpu}


TORUS_CASES = {   # the paper's tori and the issue's two weakly chaotic cells of the map
    "Fig. 24 (torus)": (dict(gamma=0.03, beta=0.77, v0=0.2, alpha0=0.0, alpha1=0.01, alpha2=0.0, beta1=0.12,
                             beta2=0.2, xi1=0.1, xi2=0.7, eps=1e3), [0.0, 0.0, 0.2, 0.0], 500.0),
    "Figs. 5/9 (torus at eps 1e3)": (dict(gamma=0.03, beta=1, v0=5, alpha0=0.01, alpha1=0, alpha2=0.03, beta1=1,
                                          beta2=0.1, xi1=1.12, xi2=1, eps=1e3), [0.4, -0.56, -0.12, 0.12], 500.0),
    "map xi2=0.2, gamma=1.2 (weak chaos)": (dict(FAMILY, xi2=0.2, gamma=1.2), X0, TRANSIENT),
    "map xi2=0.5, gamma=0.6 (chaos)": (dict(FAMILY, xi2=0.5, gamma=0.6), X0, TRANSIENT),
}
TORUS_TIMES = (500, 1000, 2000, 4000, 8000, 16000)


def torus_rows():
    """Per case and averaging time: the Birkhoff digits of the stroboscopic samples (the rule's
    test), of the section returns (the same average on the Poincare points), the 0-1 test's K,
    and lambda1 with its confidence half-width at the map's settings."""
    rows = []
    for name, (params, x0, transient) in TORUS_CASES.items():
        st = Settings(transient=transient, time=max(TORUS_TIMES), exponents=2, n_history=len(TORUS_TIMES) * 320,
                      n_batches=20, max_poincare=100000).validated()
        run = run_orbit("stickslip", params, x0, st)
        tq = quantile(st)
        for T in TORUS_TIMES:
            k = int(round(T / 2.0))
            pts = run.poincare[run.poincare[:, 0] <= transient + T]
            seg = int(round(T / st.time * len(run.seg_time)))
            logs, times = run.seg_logs[:seg, 0], run.seg_time[:seg]
            lam = float(logs.sum() / times.sum())
            se = batch_stderr(logs, times, st.n_batches)
            rows.append({"case": name, "T": T, "samples": k, "returns": len(pts),
                         "strobe": birkhoff_digits(run.samples[:k]),
                         "section": birkhoff_digits(np.delete(pts[:, 1:], 1, axis=1)),
                         "k01": zero_one_k(run.samples[:k]),
                         "lambda1": lam, "half": tq * se})
    return rows


def write_csv(path, fields, rows):
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields)
        w.writeheader()
        for r in rows:
            w.writerow({k: r[k] for k in fields})


def read_csv(path):
    with open(path) as fh:
        return list(csv.DictReader(fh))


def coarse(lab):
    """The regime of a label without its period."""
    return lab.split(":")[0]


def summary(rows):
    """name -> dict(n, wrong, undetermined, mean/median cpu, confusion Counter)."""
    out = {}
    for name in CANDIDATES:
        rs = [r for r in rows if r["candidate"] == name]
        if not rs:
            continue
        wrong = [r for r in rs if r["label"] != "undetermined" and r["label"] != r["reference"]]
        und = [r for r in rs if r["label"] == "undetermined"]
        cpu = [float(r["cpu_s"]) for r in rs]
        conf = Counter((coarse(r["reference"]), coarse(r["label"])) for r in rs)
        wrong_period = sum(1 for r in wrong if coarse(r["label"]) == coarse(r["reference"]))
        per = [r for r in rs if coarse(r["label"]) == "periodic" and coarse(r["reference"]) == "periodic"]
        dl2 = [abs(float(r["lambda2"]) - float(r["ref_lambda2"])) for r in per]
        beyond = sum(abs(float(r["lambda2"]) - float(r["ref_lambda2"])) > max(1e-3, 3 * float(r["ref_stderr2"]))
                     for r in per)
        out[name] = dict(n=len(rs), wrong=len(wrong), wrong_period=wrong_period, undetermined=len(und),
                         n_periodic=len(per), lambda2_dev=max(dl2) if dl2 else float("nan"),
                         lambda2_over=sum(d > 1e-3 for d in dl2), lambda2_beyond=beyond,
                         mean=statistics.fmean(cpu), median=statistics.median(cpu), conf=conf,
                         examples=wrong[:6])
    return out


def markdown(ref, rows, sums, args, torus=()):
    n_amb = sum(1 for r in ref if r["reference"] == "ambiguous")
    good = [r for r in ref if r["reference"] != "ambiguous"]
    counts = Counter(coarse(r["reference"]) for r in good)
    lines = [
        "# Regime labels: error against cost",
        "",
        f"Generated by `benchmarks/regimes.py --system {args.system} --cells {args.cells} --seed {args.seed}` on "
        f"{datetime.date.today().isoformat()} ({platform.machine()}, {os.cpu_count()} cores, CPU seconds of one "
        "process per point). Do not edit by hand; rerun the script.",
        "",
        "## Reference set",
        "",
        f"{len(ref)} cells of the chaos_xi2_gamma family (Fig. 12/28 parameters; "
        + ("dry friction, the exact model" if args.system == "stickslip_exact" else "the smoothed law at eps = 1e3")
        + ") at seeded uniform random "
        "positions in xi2, gamma in [0.1, 2.1], each from the map's initial condition after a transient of "
        f"{TRANSIENT:g}, averaged over 4e4 time units with two exponents; the decision rule (confidence 0.9999, 20 "
        "batches) asked at 2e4 and 4e4 on the same trajectory. "
        f"**{len(good)} reference cells** (both labels decided and equal, period included); "
        f"**{n_amb} set aside as ambiguous**. Reference regimes: "
        + ", ".join(f"{k} {v}" for k, v in sorted(counts.items(), key=lambda kv: REGIMES.index(kv[0]))) + ".",
        "",
        "## Candidates on the reference cells",
        "",
        "A label is wrong when it is decided and differs from the reference in regime or period; undetermined "
        "labels are counted apart (they are not wrong, they say the budget ran out).",
        "",
        "| candidate | cells | mislabelled | of which period only | undetermined | mean CPU s | median CPU s | "
        "periodic: max abs(lambda2 - long average); cells over 1e-3; over both 1e-3 and 3 standard errors |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for name, s in sums.items():
        lines.append(f"| {name} | {s['n']} | {s['wrong']} ({100 * s['wrong'] / s['n']:.1f}%) | {s['wrong_period']} | "
                     f"{s['undetermined']} ({100 * s['undetermined'] / s['n']:.1f}%) | {s['mean']:.3f} | "
                     f"{s['median']:.3f} | {s['lambda2_dev']:.1e}; {s['lambda2_over']}; {s['lambda2_beyond']} of "
                     f"{s['n_periodic']} |")
    lines += ["", "Settings: `time` is the first checkpoint, the second number the cap (`max_time`); the rule "
              "asks again at every doubling. Confidence 0.999 unless named. The old rule is that of 2026-12-18 "
              "(`benchmarks/rule_2026_12.py`) at that day's default map settings (time 400, target_stderr "
              "0.01).", ""]
    for name, s in sums.items():
        labs = sorted({b for _, b in s["conf"]} | {a for a, _ in s["conf"]},
                      key=lambda n: REGIMES.index(n) if n in REGIMES else 99)
        lines += [f"### Confusion: {name}", "", "| reference \\ label | " + " | ".join(labs) + " |",
                  "| --- |" + " ---: |" * len(labs)]
        for a in labs:
            if any(k[0] == a for k in s["conf"]):
                lines.append(f"| {a} | " + " | ".join(str(s["conf"].get((a, b), 0)) for b in labs) + " |")
        if s["examples"]:
            lines += ["", "Mislabelled, for example: " + "; ".join(
                f"xi2 = {float(r['xi2']):.4f}, gamma = {float(r['gamma']):.4f}: {r['label']} (reference "
                f"{r['reference']}, lambda1 = {float(r['lambda1']):.4f} +- {float(r['stderr1']):.4f})"
                for r in s["examples"]) + "."]
        lines.append("")
    if torus:
        lines += ["## Choosing the torus test", "",
                  "Weighted Birkhoff averages (Das, Saiki, Sander & Yorke 2017) of the orbit sampled every 2 time units "
                  "(`strobe`, the rule's test), the same averages over the section returns (`section`), and the 0-1 "
                  "test's K (Gottwald & Melbourne 2009, on y1 sampled every 2 time units), against the averaging "
                  "time T after the transient; lambda1 with its half-width at confidence 0.999 (20 batches). "
                  "The section of these tori is not transversal everywhere (the returns lie on arcs), so the averages "
                  "over returns converge slowly; sampled in time they converge as a torus rotation does.", "",
                  "| case | T | samples | returns | digits (strobe) | digits (section) | 0-1 K | lambda1 +- |",
                  "| --- | ---: | ---: | ---: | ---: | ---: | ---: | --- |"]
        for r in torus:
            lines.append(f"| {r['case']} | {r['T']:g} | {r['samples']:g} | {r['returns']:g} | {r['strobe']:.1f} | "
                         f"{r['section']:.1f} | {r['k01']:.2f} | {r['lambda1']:.4f} +- {r['half']:.4f} |")
        lines += ["", f"The rule's torus test (digits >= {TORUS_DIGITS}, or >= {TORUS_DIGITS_01} with K <= "
                  f"{K_REGULAR}) first passes:", ""]
        for case in dict.fromkeys(r["case"] for r in torus):
            ok = [r for r in torus if r["case"] == case and (r["strobe"] >= TORUS_DIGITS or (
                r["strobe"] >= TORUS_DIGITS_01 and r["k01"] <= K_REGULAR))]
            lines.append(f"* {case}: " + (f"at T = {ok[0]['T']:g} ({ok[0]['samples']:g} samples, "
                                          f"{ok[0]['returns']:g} section returns)" if ok else "never (as it must)"))
        lines.append("")
    dig = [(coarse(r["reference"]), float(r["digits"])) for r in good if r["digits"] not in ("", "nan")]
    lines += ["## The Birkhoff test's digits at 4e4 time units", "",
              f"Threshold `regimes.TORUS_DIGITS` = {TORUS_DIGITS}. Per reference regime: min / median / max.", "",
              "| regime | cells | min | median | max |", "| --- | ---: | ---: | ---: | ---: |"]
    for k in sorted({a for a, _ in dig}, key=lambda n: REGIMES.index(n)):
        v = [d for a, d in dig if a == k and np.isfinite(d)]
        if v:
            lines.append(f"| {k} | {len(v)} | {min(v):.1f} | {statistics.median(v):.1f} | {max(v):.1f} |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=plain_text(__doc__.split("\n\n")[0]))
    ap.add_argument("--cells", type=int, default=240)
    ap.add_argument("--seed", type=int, default=20261220)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--fresh", action="store_true", help="recompute the reference set")
    ap.add_argument("--reference-only", action="store_true")
    ap.add_argument("--candidates", default="", help="comma-separated candidate names (default: all)")
    ap.add_argument("--system", default="stickslip", choices=("stickslip", "stickslip_exact"),
                    help="the smoothed law at eps 1e3 (docs/regimes.md) or dry friction (docs/regimes_dry.md)")
    ap.add_argument("--docs", default="", help="the page to write (default: docs/regimes.md or regimes_dry.md)")
    ap.add_argument("--no-torus", action="store_true", help="leave out the torus tests' table")
    ap.add_argument("--report-only", action="store_true", help="rewrite the page from the CSV files")
    args = ap.parse_args(argv)
    cs = cells(args.cells, args.seed)
    tag = "_dry" if args.system == "stickslip_exact" else ""
    ref_path = OUT / f"regimes{tag}_reference.csv"
    part = OUT / f"regimes{tag}_reference.part.csv"
    if args.fresh:
        ref_path.unlink(missing_ok=True)
        part.unlink(missing_ok=True)
    if ref_path.exists():
        ref = read_csv(ref_path)
    else:
        # cells already computed (a killed run) are kept: rows are appended as they come
        done = read_csv(part) if part.exists() else []
        have = {int(r["cell"]) for r in done}
        ref = list(done)
        new = not part.exists()
        with Pool(args.jobs) as pool, open(part, "a", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=REF_FIELDS)
            if new:
                w.writeheader()
            for r in pool.imap_unordered(reference_cell, [(args.system, c) for c in cs if c[0] not in have]):
                w.writerow({k: r[k] for k in REF_FIELDS})
                fh.flush()
                ref.append(r)
                print(f"ref {r['cell']:4d} xi2={r['xi2']:.4f} gamma={r['gamma']:.4f} {r['reference']:<16} "
                      f"lambda1={r['lambda1']:.5f}+-{r['stderr1']:.5f} {r['cpu_s']:.1f}s", flush=True)
        ref.sort(key=lambda r: int(r["cell"]))
        write_csv(ref_path, REF_FIELDS, ref)
        part.unlink()
        ref = read_csv(ref_path)
    if args.reference_only:
        return
    good = [r for r in ref if r["reference"] != "ambiguous"]
    names = [n for n in CANDIDATES if not args.candidates or n in args.candidates.split(",")]
    jobs = [(args.system, name, (int(r["cell"]), float(r["xi2"]), float(r["gamma"])), r["reference"],
             float(r["lambda2"]), float(r["stderr2"])) for name in names for r in good]
    if args.report_only:
        rows = read_csv(OUT / f"regimes{tag}.csv")
        refs = {r["cell"]: r for r in ref}
        for r in rows:
            r.setdefault("ref_stderr2", refs[r["cell"]]["stderr2"])
    else:
        with Pool(args.jobs) as pool:
            rows = list(pool.imap(candidate_cell, jobs, chunksize=4))
        write_csv(OUT / f"regimes{tag}.csv", FIELDS, rows)
    sums = summary(rows)
    print(f"{'candidate':<26} {'cells':>5} {'wrong':>6} {'undet':>6} {'mean s':>7} {'median s':>8}")
    for name, s in sums.items():
        print(f"{name:<26} {s['n']:>5} {s['wrong']:>6} {s['undetermined']:>6} {s['mean']:>7.3f} {s['median']:>8.3f}")
    torus_csv = OUT / "regimes_torus.csv"
    if args.no_torus or tag:
        torus = ()
    elif args.report_only and torus_csv.exists():
        torus = [{k: (v if k == "case" else float(v)) for k, v in r.items()} for r in read_csv(torus_csv)]
    else:
        torus = torus_rows()
        write_csv(torus_csv, list(torus[0]), torus)
    docs = args.docs or str(ROOT / "docs" / f"regimes{tag}.md")
    Path(docs).write_text(markdown(ref, rows, sums, args, torus))


if __name__ == "__main__":
    main()
