"""The explorer's cost: server start-up, bytes sent and page-ready time in headless Chromium for
atlases of 201 x 201 to 1000 x 1000 cells (synthetic atlases written by the package's own sweep
and merge, tests/harness/synthetic.py), medians over repeats; and, given another Python with
Panel/Bokeh/hvplot installed, their import times and install size, the figures the choice of a
plain standard-library server and a canvas page rests on (docs/explore.md).

    python benchmarks/explore.py                       # 201, 501, 1000; 3 repeats
    python benchmarks/explore.py --sizes 201 --repeats 5
    python benchmarks/explore.py --compare-python /path/to/venv/bin/python

Prints a table and writes benchmarks/out/explore.csv.
"""
import argparse
import csv
import json
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from harness import browser as B, synthetic  # noqa: E402
from selenium.webdriver.support.ui import WebDriverWait  # noqa: E402


def _start_server(atlas, scenes):
    """``stickslip explore`` as a user starts it; returns (process, url, seconds to the first answer)."""
    t = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "stickslip_core.cli", "explore", str(atlas), "--no-browser",
                             "--scenes", str(scenes)], stderr=subprocess.PIPE, text=True)
    url = None
    for line in proc.stderr:
        if "token=" in line:
            url = line.strip()
            break
    base = url.split("/?")[0]
    token = url.split("token=")[1]
    with urllib.request.urlopen(f"{base}/api/atlases?token={token}", timeout=60) as r:
        r.read()
    return proc, url, time.perf_counter() - t


def _hover_bytes(url):
    base, token = url.split("/?")[0], url.split("token=")[1]
    with urllib.request.urlopen(f"{base}/api/hover?atlas=a0&token={token}", timeout=120) as r:
        return len(r.read())


def measure(sizes, repeats, out_rows):
    driver = B.start()
    try:
        with tempfile.TemporaryDirectory() as tmp:
            tmp = Path(tmp)
            for n in sizes:
                t = time.perf_counter()
                atlas = synthetic.synthetic_map(tmp / f"map{n}.nc", n)
                build_s = time.perf_counter() - t
                starts, readies = [], []
                for _ in range(repeats):
                    proc, url, start_s = _start_server(atlas, tmp / "scenes")
                    try:
                        t = time.perf_counter()
                        driver.get(url)
                        WebDriverWait(driver, 300).until(
                            lambda d: d.execute_script("return document.body.dataset.ready === '1'"))
                        readies.append(time.perf_counter() - t)
                        starts.append(start_s)
                        errors = B.console_errors(driver)
                        nbytes = _hover_bytes(url)
                    finally:
                        proc.terminate()
                        proc.wait(10)
                out_rows.append({"what": f"stickslip explore, {n} x {n} atlas", "cells": n * n,
                                 "start_s": statistics.median(starts), "page_ready_s": statistics.median(readies),
                                 "hover_bytes": nbytes, "console_errors": len(errors),
                                 "atlas_bytes": atlas.stat().st_size, "build_s": build_s, "repeats": repeats})
    finally:
        driver.quit()


IMPORTS = {"panel": "import panel", "bokeh": "import bokeh.plotting", "hvplot.xarray": "import hvplot.xarray",
           "stdlib http.server": "import http.server"}


def compare(python, repeats, out_rows):
    """Import times (median, fresh interpreter each) and install size of the alternatives."""
    code = ("import json, sys, importlib.metadata as m\n"
            "def size(d):\n"
            "    try:\n"
            "        return sum((f.size or 0) for f in (m.distribution(d).files or ()))\n"
            "    except m.PackageNotFoundError:\n"
            "        return 0\n"
            "print(json.dumps({d: size(d) for d in sys.argv[1:]}))")
    dists = ["panel", "bokeh", "holoviews", "hvplot", "param", "pyviz_comms", "tornado", "markdown", "bleach",
             "linkify-it-py", "mdit-py-plugins", "markdown-it-py", "xyzservices", "pandas", "jinja2", "colorcet"]
    sizes = json.loads(subprocess.run([python, "-c", code, *dists], capture_output=True, text=True,
                                      check=True).stdout)
    for what, stmt in IMPORTS.items():
        times = []
        for _ in range(repeats):
            t = time.perf_counter()
            subprocess.run([python, "-c", stmt], check=True, capture_output=True)
            times.append(time.perf_counter() - t)
        out_rows.append({"what": f"import {what} (another Python)", "start_s": statistics.median(times),
                         "repeats": repeats})
    out_rows.append({"what": "installed size of panel, bokeh, holoviews, hvplot and their own dependencies",
                     "atlas_bytes": sum(sizes.values())})
    t = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", "import stickslip_core.explore.server"], check=True)
        t.append(time.perf_counter() - t0)
    out_rows.append({"what": "import stickslip_core.explore.server", "start_s": statistics.median(t),
                     "repeats": repeats})
    static = ROOT / "stickslip_core" / "explore" / "static"
    out_rows.append({"what": "the explorer's page (html, js, css)",
                     "atlas_bytes": sum(p.stat().st_size for p in static.iterdir())})


COLUMNS = ("what", "cells", "start_s", "page_ready_s", "hover_bytes", "atlas_bytes", "build_s", "console_errors",
           "repeats")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="201,501,1000", help="grid sizes n (n x n atlases), comma-separated")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--compare-python", help="a Python with panel, bokeh and hvplot installed")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "out" / "explore.csv"))
    args = ap.parse_args(argv)
    rows = []
    if args.compare_python:
        compare(args.compare_python, args.repeats, rows)
    measure([int(s) for s in args.sizes.split(",")], args.repeats, rows)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(out, "w", newline="") as f:
        w = csv.DictWriter(f, COLUMNS)
        w.writeheader()
        w.writerows(rows)
    fmt = {"start_s": "{:.2f}", "page_ready_s": "{:.2f}", "build_s": "{:.1f}"}
    print(" | ".join(COLUMNS))
    for r in rows:
        print(" | ".join(fmt.get(c, "{}").format(r[c]) if r.get(c) is not None else "" for c in COLUMNS))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
