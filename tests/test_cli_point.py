"""`stickslip point`: the JSON contract and clear one-line errors for bad input."""
import json
import math
import os
import subprocess
import sys

import pytest

EXE = [sys.executable, "-m", "stickslip_core.cli"]


def _run(*args, timeout=300):
    return subprocess.run([*EXE, *args], capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, "PYTHONWARNINGS": "ignore"})


def test_point_json_contract():
    r = _run("point", "--system", "lorenz", "--exponents", "3", "--transient", "10", "--time", "50",
             "--method", "dp5", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    for key in ("exponents", "exponents_stderr", "kaplan_yorke", "divergence_mean", "regime", "period", "poincare",
                "stick_fraction", "n_steps", "status", "message", "params", "x0", "settings"):
        assert key in d, key
    assert d["status"] == "ok" and d["regime"] == "chaotic"
    assert d["exponents"] == sorted(d["exponents"], reverse=True)
    assert abs(sum(d["exponents"]) - d["divergence_mean"]) < 1e-5 * 21
    assert d["params"] == {"sigma": 16.0, "r": 40.0, "b": 4.0}
    assert d["settings"]["method"] == "dp5" and d["settings"]["time"] == 50.0
    assert len(d["poincare"]["points"]) == d["poincare"]["n_crossings"] > 5
    assert all(len(p) == 3 for p in d["poincare"]["points"])


def test_escaping_point_is_flagged_fast_without_nan():
    """The printed (softening) sign of the cubic term: the paper's Fig. 9 set escapes, and the
    process says so in its exit code (3: computed, did not end well) with its JSON intact."""
    r = _run("point", "-p", "beta2=-0.1", "--exponents", "4", "--json", "--method", "dp5")
    assert r.returncode == 3, r.stderr
    assert "status escaped" in r.stderr and "Traceback" not in r.stderr
    assert "NaN" not in r.stdout and "Infinity" not in r.stdout
    d = json.loads(r.stdout)
    assert d["status"] == "escaped" and d["regime"] == "escaped"
    assert d["n_steps"] < 10000
    assert all(v is None for v in d["exponents"])


def test_a_point_cut_off_by_max_wall_exits_3_and_a_good_point_exits_0():
    """A point stopped by its wall-clock limit still prints its result, and exits with the code
    documented in the help for a point that did not end well, not the code of a good point."""
    from stickslip_core.cli import POINT_FAILED
    cut = _run("point", "--system", "lorenz", "--exponents", "1", "--transient", "0", "--time", "1e6",
               "--method", "dp5", "--set", "max_wall=0.2", "--json")
    assert POINT_FAILED == 3 and cut.returncode == 3, cut.stderr
    assert json.loads(cut.stdout)["status"] == "max_wall"
    assert "did not end well" in cut.stderr and "max_wall" in cut.stderr
    good = _run("point", "--system", "lorenz", "--transient", "0", "--time", "5", "--method", "dp5")
    assert good.returncode == 0 and "status ok" in good.stdout, good.stderr
    assert "3" in _run("point", "--help").stdout.split("exit codes:")[1]


@pytest.mark.parametrize("args,field", [
    (["-p", "bogus=1"], "-p.bogus"),
    (["--system", "nope"], "system"),
    (["--x0", "1,2,3"], "--x0"),
    (["--x0", "1,2,nan,4"], "--x0"),
    (["-p", "xi1=0"], "-p.xi1"),
    (["-p", "xi2=-1"], "-p.xi2"),
    (["-p", "gamma=nan"], "-p.gamma"),
    (["--time", "0"], "settings.time"),
    (["--time", "-5"], "settings.time"),
    (["--transient", "-1"], "settings.transient"),
    (["--rtol", "-1e-6"], "settings.rtol"),
    (["--set", "tangent_tol_factor=nan"], "settings.tangent_tol_factor"),
    (["--atol", "0"], "settings.atol"),
    (["--method", "euler"], "settings.method"),
    (["--exponents", "7"], "settings.exponents"),
    (["--section", "q=0"], "settings.section"),
    (["--section", "y1dot=0:sideways"], "settings.section"),
    (["--set", "bogus=3"], "settings.bogus"),
])
def test_bad_input_exits_nonzero_with_one_line_naming_the_field(args, field):
    r = _run("point", *args, "--time", "1") if "--time" not in args else _run("point", *args)
    assert r.returncode != 0
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert "Traceback" not in r.stderr
    assert field in lines[0], lines[0]


def test_point_help_lists_every_registered_system_and_the_defaults():
    """`stickslip point --help` names every system of the registry with its parameters' defaults
    (docs/model.md sends readers there for them) and each option's default."""
    from stickslip_core.settings import Settings
    from stickslip_core.systems import REGISTRY
    r = _run("point", "--help", timeout=120)
    assert r.returncode == 0, r.stderr
    text = " ".join(r.stdout.split())
    for name, system in REGISTRY.items():
        assert f" {name}: {system.summary}" in text, name
        for param, value in system.defaults.items():
            assert f"{param}={value:.12g}" in text, (name, param)
    assert "xi1=1.12 xi2=1 alpha0=0.01" in text and "eps=1000;" in text and "omega=1;" in text
    d = Settings()
    for option, value in (("transient", d.transient), ("time", d.time), ("rtol", d.rtol), ("atol", d.atol),
                          ("h", d.h)):
        assert f"(default: {value:g})" in text, option
    assert "(default: auto)" in text and "(default: stickslip)" in text and "(default: None)" not in text


def test_every_subcommand_has_help():
    from stickslip_core.cli import SUBCOMMANDS, build_parser
    parser = build_parser()
    choices = parser._subparsers._group_actions[0].choices
    for name in choices:
        r = _run(name, "--help", timeout=120)
        assert r.returncode == 0 and "usage:" in r.stdout
    assert "point" in choices and set(choices) <= set(SUBCOMMANDS)


LOG_LINE = r"^\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d (DEBUG|INFO|WARNING|ERROR) stickslip_core[.\w]*: .+$"


def test_verbosity_options_go_before_or_after_the_subcommand():
    from stickslip_core.cli import build_parser
    parser = build_parser()
    for argv, verbose, quiet in ((["point"], 0, False), (["-q", "point"], 0, True), (["point", "-q"], 0, True),
                                 (["-v", "point"], 1, False), (["point", "-vv"], 2, False),
                                 (["merge", "c.nc", "--out", "a.nc", "--quiet"], 0, True)):
        args = parser.parse_args(argv)
        assert (args.verbose, args.quiet) == (verbose, quiet), argv
    with pytest.raises(SystemExit):
        parser.parse_args(["point", "-v", "-q"])


def test_log_lines_share_one_format_and_quiet_keeps_only_errors():
    import io
    import logging
    import re
    import warnings
    from stickslip_core.cli import configure_logging
    for quiet, shown in ((False, {"INFO", "WARNING", "ERROR"}), (True, {"ERROR"})):
        out = io.StringIO()
        configure_logging(quiet=quiet, stream=out)
        log = logging.getLogger("stickslip_core.test")
        log.debug("d")
        log.info("i")
        log.error("e")
        with warnings.catch_warnings():
            warnings.simplefilter("always")
            warnings.warn("w")
        lines = out.getvalue().splitlines()
        assert all(re.match(LOG_LINE.replace("stickslip_core", "(stickslip_core|py)"), ln) for ln in lines), lines
        assert {ln.split()[1] for ln in lines} == shown
    configure_logging()


def test_a_cold_cache_and_a_long_point_say_so_on_stderr_and_stdout_stays_one_json(monkeypatch, capsys):
    """The first `stickslip point` compiles for tens of seconds: it says so (INFO), a long point
    logs its progress (INFO); the JSON on stdout is untouched, and -q silences both."""
    import re
    import stickslip_core
    from stickslip_core import orbit
    from stickslip_core.cli import configure_logging, main
    monkeypatch.setattr(stickslip_core, "kernel_cache", lambda: ("/the/cache", True))
    monkeypatch.setattr(orbit, "PROGRESS_EVERY_S", -1.0)          # every segment counts as long
    argv = ["point", "--system", "harmonic", "--transient", "0", "--time", "4", "--json"]
    assert main(argv) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["system"] == "harmonic"
    lines = err.splitlines()
    assert all(re.match(LOG_LINE, ln) for ln in lines), lines
    assert any("compiling kernels (first run only, cached in /the/cache)" in ln for ln in lines)
    assert sum("harmonic point: t = " in ln for ln in lines) >= 10
    assert main(argv + ["-q"]) == 0
    out, err = capsys.readouterr()
    assert err == "" and json.loads(out)["system"] == "harmonic"
    configure_logging()                                            # the default level again


def test_a_warm_cache_reads_as_warm(tmp_path, monkeypatch):
    import stickslip_core
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "c"))
    assert stickslip_core.kernel_cache() == (str(tmp_path / "c"), True)
    (tmp_path / "c" / "m").mkdir(parents=True)
    (tmp_path / "c" / "m" / "k.nbi").write_bytes(b"")
    assert stickslip_core.kernel_cache()[1] is False
