"""Smoke test of the speed-against-error benchmarks (``stickslip bench point`` and
``stickslip bench work-precision``) in their quick modes: they run through the CLI, write CSV
files with the expected columns, finite values where a run succeeded, the figures and the docs
page. No timing is asserted (the machine is shared); the physics checks are those of the
reference: our DP5 and SciPy's DOP853 at rtol 1e-13 agree, and every successful run of the
default method is close to the reference. Also: the registry of ``stickslip bench`` against the
scripts in the tree, and its help.
"""
import ast
import csv
import math
import re

import pytest

from stickslip_core.cli import main
from stickslip_core.cli.bench import SCRIPTS, benchmarks_dir, load, script_path, source_root

pytestmark = pytest.mark.skipif(benchmarks_dir() is None, reason="benchmarks/ is not in this tree")


def _read(path):
    with open(path, newline="") as fh:
        r = csv.DictReader(fh)
        return r.fieldnames, list(r)


def _f(v):
    return float(v) if v not in ("", None) else math.nan


def _check_columns(path, expected):
    fields, rows = _read(path)
    assert list(fields) == list(expected), path
    assert rows, f"{path} is empty"
    return rows


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    d = tmp_path_factory.mktemp("bench")
    assert main(["bench", "point", "--quick", "--out", str(d / "point")]) == 0
    docs = d / "docs" / "performance.md"
    assert main(["bench", "work-precision", "--quick", "--out", str(d / "wp"), "--write-docs", "--docs", str(docs),
                 "--point-from", str(d / "point")]) == 0
    return d


def test_point_csv(outputs):
    point = load(script_path("point"))
    d = outputs / "point"
    kern = _check_columns(d / "point_kernels.csv", point.KERNEL_FIELDS)
    for r in kern:
        for k in ("rhs_ns", "jac_ns", "stage_ns", "stage_chain_ns", "step_ns", "arith_ns", "lean_step_ns",
                  "step_over_bare"):
            assert math.isfinite(_f(r[k])) and _f(r[k]) > 0, (k, r)
    assert {r["system"] for r in kern} == {"stickslip", "lorenz"}
    tim = _check_columns(d / "point_time.csv", point.TIME_FIELDS)
    assert {r["m"] for r in tim} >= {"0", "1"}
    for r in tim:
        if r["status"] == "ok":
            assert _f(r["cpu_s"]) > 0 and int(r["n_steps"]) > 0 and math.isfinite(_f(r["steps_per_s"]))
    lad = _check_columns(d / "point_ladder.csv", point.LADDER_FIELDS)
    assert {r["method"] for r in lad if r["solver"] == "scipy"} == {"RK45", "DOP853", "LSODA"}
    dp5 = [r for r in lad if r["method"] == "dp5" and r["status"] == "ok"]
    assert dp5
    for r in dp5:
        assert math.isfinite(_f(r["final_err"])) and math.isfinite(_f(r["cpu_s"]))
        # the tighter DP5 runs agree with the reference (DP5 at 1e-13) to the tolerance's order
        if _f(r["value"]) <= 1e-8:
            assert _f(r["final_err"]) < 1e-3
    rat = _check_columns(d / "point_ratio.csv", point.RATIO_FIELDS)
    assert any(math.isfinite(_f(r["ratio"])) for r in rat if r["peer"] == "RK45" and r["ours"] == "dp5")
    st = _check_columns(d / "point_startup.csv", point.STARTUP_FIELDS)
    assert [int(r["returncode"]) for r in st] == [0, 0]


def test_work_precision_csv(outputs):
    wp = load(script_path("work-precision"))
    d = outputs / "wp"
    runs = _check_columns(d / "wp_runs.csv", wp.RUN_FIELDS)
    summ = _check_columns(d / "wp_summary.csv", wp.SUMMARY_FIELDS)
    assert {r["case"] for r in runs} == set(wp.QUICK_CASES) == {r["case"] for r in summ}
    solvers = {(r["solver"], r["method"]) for r in runs}
    from stickslip_core.integrators import METHODS
    for name in METHODS:                       # every registered method appears
        assert ("ours", name) in solvers
    for name in wp.SCIPY_METHODS:
        assert ("scipy", name) in solvers
    for r in runs:
        if r["status"] == "ok":
            assert math.isfinite(_f(r["cpu_s"])) and _f(r["cpu_s"]) > 0
            assert math.isfinite(_f(r["lambda1"])) and math.isfinite(_f(r["lambda1_err"]))
    for s in summ:
        assert math.isfinite(_f(s["lambda1_ref"]))
        # the two references (our DP5, SciPy's DOP853, both at rtol 1e-13) agree closely
        assert _f(s["floor_lambda1"]) < 1e-6
        assert math.isfinite(_f(s["rk45_ratio"])) and math.isfinite(_f(s["step_over_bare"]))
        assert s["default_on_front"] in ("True", "False")
    # the default settings' run exists and is accurate (rtol 1e-8 over a short horizon)
    for case in wp.QUICK_CASES:
        d_rows = [r for r in runs if r["case"] == case and r["default"] == "True"]
        assert len(d_rows) == 1 and d_rows[0]["status"] == "ok"
        assert _f(d_rows[0]["lambda1_err"]) < 1e-4
    for case in wp.QUICK_CASES:
        assert (d / f"wp_{case}.png").stat().st_size > 10_000


def test_docs_page(outputs):
    text = (outputs / "docs" / "performance.md").read_text()
    assert text.startswith("# Performance: speed against error")
    for needle in ("## Summary", "## Point benchmark", "Floors", "wp_lorenz.png"):
        assert needle in text
    assert (outputs / "docs" / "figures" / "wp_fig07.png").exists()


def test_cost_model_schedule_simulation_matches_the_closed_form():
    """benchmarks/cost_model.simulate on equal costs: chunks of c points on r ranks take
    c / r points' time plus the start-up, and cores / r slots run them in waves, so the
    wall time is ceil(n_chunks / slots) x (c cost / r + start-up); one slow point makes its
    chunk end with it (list scheduling inside the chunk)."""
    import numpy as np
    cost_model = load(script_path("cost-model"))
    costs = np.ones(100)
    assert cost_model.simulate(costs, 10, 4, 0.5, ranks=2) == pytest.approx(5 * (10 / 2 + 0.5))
    assert cost_model.simulate(costs, 10, 2, 0.0, ranks=1) == pytest.approx(50.0)     # two 1-rank slots
    slow = costs.copy()
    slow[0] = 20.0          # first chunk: one rank takes the slow point, the other the 9 others
    assert cost_model.simulate(slow[:10], 10, 2, 0.0, ranks=2) == pytest.approx(20.0)


# Modules of benchmarks/ that the scripts import and that are not run on their own.
HELPERS = {"bench_common.py", "rule_2026_12.py"}


def _has_main(path):
    return any(isinstance(node, ast.FunctionDef) and node.name == "main" for node in ast.parse(path.read_text()).body)


def test_the_registry_and_the_scripts_in_the_tree_agree():
    """Every registered script exists and has a top-level ``main``; every script of benchmarks/
    with one is registered (or is a helper listed above); subcommand names are the file names
    with dashes."""
    root = source_root()
    for name, script in SCRIPTS.items():
        path = root / script.path
        assert path.is_file() and _has_main(path), name
        assert name == path.stem.replace("_", "-"), name
        assert script.summary and "\n" not in script.summary and "``" not in script.summary, name
    registered = {root / s.path for s in SCRIPTS.values()}
    for path in sorted(benchmarks_dir().glob("*.py")):
        if path.name in HELPERS:
            assert not _has_main(path), f"{path.name} has a main: register it in stickslip_core/cli/bench.py"
        else:
            assert path in registered, f"{path.name} is neither registered in stickslip_core/cli/bench.py nor a helper"


def test_bench_help_is_plain_text(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["bench", "--help"])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    for markup in ("``", ":func:", ":class:", ":mod:", "**"):
        assert markup not in text, markup
    assert not re.search(r"^\s*\.\. ", text, re.M)          # no reStructuredText directive
    flat = " ".join(text.split())
    for name, script in SCRIPTS.items():
        assert name in text and " ".join(script.summary.split()) in flat, name


def test_bench_without_the_source_tree_is_a_one_line_error(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("STICKSLIP_BENCHMARKS", str(tmp_path / "absent"))
    assert main(["bench", "point", "--quick"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    assert "needs the source tree" in err and "STICKSLIP_BENCHMARKS" in err and str(tmp_path / "absent") in err


# (system, paper case or None for the system's defaults, m, T, rtol): each with rejected steps
LEAN_CASES = [("stickslip", None, 0, 20.0, 1e-8), ("stickslip", None, 4, 5.0, 1e-8),
              ("stickslip", "fig07", 1, 2.0, 1e-8), ("lorenz", None, 1, 10.0, 1e-6), ("lorenz", None, 3, 5.0, 1e-8)]


@pytest.mark.parametrize("system,case,m,T,rtol", LEAN_CASES)
def test_the_lean_dp5_loop_is_bitwise_the_driver(system, case, m, T, rtol, paper):
    """benchmarks/bench_common._lean_dp5, the plain DP5 loop the point and work-precision
    benchmarks time the driver against, takes the driver's steps to the last bit
    (``orbit.Stepper``, i.e. ``driver.advance`` with method dp5, no section, one segment): the
    same attempted steps, sum of log r_11 and final state and tangent vectors, on slip-only
    and sticking orbits (fig07: the tangent tolerance's cap at work) and through rejected
    steps. Otherwise "driver step / lean step" would compare two different integrations."""
    import numpy as np

    from stickslip_core.integrators import layout as L
    from stickslip_core.orbit import Stepper
    from stickslip_core.settings import Settings
    from stickslip_core.systems import get_system
    # bench_common as the benchmarks import it, by its own name: numba's cache records the module of
    # a compiled function, and the same file cached under another name fails to load in the next run
    bc = load(script_path("point")).bc
    sysm = get_system(system)
    params = sysm.params(paper.case(case).params if case else None)
    x0 = paper.case(case).x0 if case else None
    s = Settings(method="dp5", exponents=m, rtol=rtol, atol=rtol / 100).validated()
    st = Stepper(sysm, params, sysm.initial_state(x0), s, "dp5", m, section=None)
    code, t = st.step_to(0.0, T, True)
    assert code == L.OK and t == T
    steps, logs, z = bc.lean_dp5(system, params, x0, m, T=T, rtol=s.rtol, atol=s.atol, hmax=s.h_max)
    n = sysm.dim
    assert steps == st.stats[L.N_STEPS] and st.stats[L.N_REJECTED] > 0
    assert z.tobytes() == st.z[:n * (1 + m)].tobytes()
    if m:
        assert np.float64(logs).tobytes() == np.float64(st.acc[L.ACC_LOG0]).tobytes()


def test_plain_text_drops_restructuredtext_markup():
    from stickslip_core.formatting import plain_text
    assert plain_text("``stickslip basins`` of `Fig. 9`_ and :func:`compute_point`; run::") == \
        "stickslip basins of Fig. 9 and compute_point; run:"
    assert plain_text("no markup: a::b stays") == "no markup: a::b stays"


@pytest.mark.parametrize("name", sorted(SCRIPTS))
def test_every_benchmarks_help_reads_as_plain_text(name, capsys):
    with pytest.raises(SystemExit) as info:
        main(["bench", name, "--help"])
    assert info.value.code == 0
    text = capsys.readouterr().out
    assert text.startswith("usage:") and "``" not in text and not re.search(r"\S::\s*$", text, re.M), text
    assert not re.search(r":\w+:`", text) and "`_" not in text, text
