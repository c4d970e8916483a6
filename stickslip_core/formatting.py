"""Numbers as the package prints them: sizes, CPU times, wall-clock durations, plain values.

One place for each, so that a message, a progress line and a figure label that show the same
kind of number show it alike.
"""
import math
import re


def format_bytes(n):
    """A size in decimal units, three significant digits: ``1.64 PB``, ``400 kB``, ``0 B``."""
    n = float(n)
    for unit in ("B", "kB", "MB", "GB", "TB", "PB"):
        if n < 1000 or unit == "PB":
            return f"{n:.3g} {unit}"
        n /= 1000


def format_seconds(s):
    """A CPU time: seconds below a minute, CPU-hours up to two days, CPU-days beyond."""
    if s < 60:
        return f"{s:.2g} s"
    if s < 3600 * 48:
        return f"{s / 3600:.3g} CPU-hours"
    return f"{s / 86400:.3g} CPU-days"


def format_duration(s):
    """A wall-clock duration rounded to the second, for progress lines: ``1h02m``, ``3m05s``,
    ``7s``; ``--`` when not finite (an ETA before the first point)."""
    if not math.isfinite(s):
        return "--"
    s = int(round(s))
    h, r = divmod(s, 3600)
    m, s = divmod(r, 60)
    return f"{h}h{m:02d}m" if h else (f"{m}m{s:02d}s" if m else f"{s}s")


def format_number(v):
    """A parameter or coordinate value for labels and tables: an integer as such (below 1e5),
    anything else to four significant digits."""
    v = float(v)
    if math.isfinite(v) and v == int(v) and abs(v) < 1e5:
        return str(int(v))
    return f"{v:.4g}"


def format_with_error(value, stderr, plus_minus="±"):
    """A value with its standard error, to the digits the error justifies: the error to two
    significant digits and the value to the same decimal place (``0.1235 ± 0.0034``,
    ``1230 ± 120``). An error of 0 (an exact value) shows the value to six significant
    digits and ``± 0``; an error that is not a finite positive number shows the value alone to
    four significant digits; a value that is not finite as Python writes it."""
    value, stderr = float(value), float(stderr)
    if not math.isfinite(value):
        return str(value)
    if stderr == 0.0:
        return f"{value:.6g} {plus_minus} 0"
    if not (math.isfinite(stderr) and stderr > 0):
        return f"{value:.4g}"
    decimals = 1 - math.floor(math.log10(stderr))       # the error's second significant digit
    if decimals > 0:
        return f"{value:.{decimals}f} {plus_minus} {stderr:.{decimals}f}"
    step = 10.0 ** -decimals
    return f"{round(value / step) * step:.0f} {plus_minus} {round(stderr / step) * step:.0f}"


def plain_text(rst):
    """reStructuredText as a terminal shows it (a script's docstring as its ``--help``):
    ````literal````, ```title`_`` and ``:role:`x``` lose their markup, a paragraph's closing
    ``::`` becomes ``:``; argparse rewraps the lines."""
    text = re.sub(r":[\w-]+:`([^`]+)`", r"\1", rst)
    text = re.sub(r"``([^`]+)``", r"\1", text)
    text = re.sub(r"`([^`]+)`_{0,2}", r"\1", text)
    return re.sub(r"(\S)::[ \t]*$", r"\1:", text, flags=re.M)
