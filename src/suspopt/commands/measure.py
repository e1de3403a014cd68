"""``suspopt measure``: judge a measured acceleration record by ISO 2631-1 and EU 2002/44/EC."""

from __future__ import annotations

import math
import os

from ..cli import CliError

HELP = ("judge a measured vertical acceleration record (CSV, [m/s^2]) by ISO 2631-1: weighted "
        "rms [m/s^2], VDV [m/s^1.75], MTVV [m/s^2], crest factor [-], A(8) and the day's VDV "
        "against the EU 2002/44/EC action and limit values")

#: Relative deviation of a time step from the median step that makes a record non-uniform.
TIME_STEP_TOLERANCE = 1e-3
#: Seconds per unit of a time column (--time-unit).
TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}
#: Names of a time column found without --time-column.
TIME_NAMES = ("time", "t", "Time", "T", "time_s", "t_s")
#: Peak memory of reading a CSV record per byte of file [bytes] (pandas holds every cell as
#: a Python string first, ~ 6 x the text; the margin covers the numeric copies).
CSV_BYTES_PER_FILE_BYTE = 16


def add_arguments(p):
    p.add_argument("record", metavar="RECORD.csv",
                   help="CSV file with a header row (comma, semicolon or tab separated); one "
                        "column holds the acceleration [m/s^2] (see --scale), optionally one "
                        "the time [s] (see --time-unit)")
    p.add_argument("--column", metavar="NAME|INDEX",
                   help="acceleration column [m/s^2]: a header name or a 0-based index "
                        "(default: the only column besides the time column)")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--time-column", metavar="NAME|INDEX",
                     help="time column [s] (uniform steps; the rate is 1 / step) (default: a "
                          "column named 'time' or 't' if there is one)")
    src.add_argument("--fs", metavar="HZ", type=str,
                     help="sampling rate [Hz] when the file has no time column")
    p.add_argument("--time-unit", default="s", choices=list(TIME_UNITS),
                   help="unit of the time column: s [default], ms, us or ns (e.g. epoch "
                        "milliseconds)")
    p.add_argument("--weighting", default="Wk", metavar="NAME",
                   help="ISO 2631-1 frequency weighting (Wk vertical seated [default], Wd "
                        "horizontal, Wc, We, Wj, Wf) [-]")
    p.add_argument("--hours", default="8", metavar="H",
                   help="daily exposure time the record stands for [h], 0 to 24 (default 8): "
                        "A(8) = a_w sqrt(H / 8 h), VDV_day = VDV (H / T_record)^(1/4)")
    p.add_argument("--scale", default="1", metavar="FACTOR",
                   help="multiply the column by FACTOR to get m/s^2 (e.g. 9.81 for a record "
                        "in g) [m/s^2 per unit]")
    p.add_argument("--no-header", action="store_true",
                   help="the file has no header row (columns are then chosen by index)")
    p.add_argument("--json", action="store_true",
                   help="print one JSON document on stdout and nothing else")
    p.add_argument("--debug", action="store_true", help="show a traceback on error")


def _number(text, option, allow_zero=False):
    try:
        v = float(text)
    except (TypeError, ValueError):
        raise CliError(f"{option} = {text!r} is not a number") from None
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        need = ">= 0" if allow_zero else "> 0"
        raise CliError(f"{option} = {text!r} is not allowed; it must be finite and {need}")
    return v


def _separator(path) -> str:
    """The field separator, from the first line: ',' unless it has only ';' or tabs."""
    try:
        with open(path, encoding="utf-8", errors="replace") as fh:
            first = fh.readline(65536)
    except OSError:
        return ","  # pandas reports the problem
    if "," not in first and ";" in first:
        return ";"
    if "," not in first and "\t" in first:
        return "\t"
    return ","


def _read_csv(path, header):
    import pandas as pd

    from ..budget import check_memory

    try:
        size = os.path.getsize(path)
    except OSError:
        size = 0  # pandas reports the problem
    check_memory(CSV_BYTES_PER_FILE_BYTE * size, f"reading record {path!r} ({size} bytes)",
                 "split the record into shorter files and judge them one by one")
    sep = _separator(path)
    try:
        df = pd.read_csv(path, header=0 if header else None, skipinitialspace=True,
                         dtype=str, keep_default_na=False, sep=sep, encoding="utf-8-sig")
    except FileNotFoundError:
        raise CliError(f"record {path!r} does not exist") from None
    except IsADirectoryError:
        raise CliError(f"record {path!r} is a directory, not a CSV file") from None
    except pd.errors.EmptyDataError:
        raise CliError(f"record {path!r} is empty; a CSV file with a header row and one "
                       "column of samples is required") from None
    except pd.errors.ParserError as exc:
        msg = " ".join(str(exc).split())
        raise CliError(f"record {path!r} is not a well-formed CSV file: {msg}") from None
    except UnicodeDecodeError:
        raise CliError(f"record {path!r} is not a text CSV file") from None
    except OSError as exc:
        raise CliError(f"record {path!r} cannot be read: {exc.strerror or exc}") from None
    if df.shape[1] == 0 or df.shape[0] == 0:
        raise CliError(f"record {path!r} holds no data rows")
    df.columns = [str(c).strip() for c in df.columns]
    df.attrs["sep"] = sep
    return df


def _pick(df, spec, what, path):
    cols = list(df.columns)
    if spec in cols:
        return spec
    try:
        i = int(spec)
    except ValueError:
        i = None
    if i is not None and 0 <= i < len(cols):
        return cols[i]
    raise CliError(f"{what} {spec!r} is not in record {path!r}; its columns are "
                   f"{_names(cols)} (name or 0-based index)")


def _names(cols, limit=8) -> str:
    shown = ", ".join(repr(c) for c in cols[:limit])
    return shown + (f" and {len(cols) - limit} more" if len(cols) > limit else "")


def _numeric(df, col, path):
    import numpy as np
    import pandas as pd

    raw = df[col].fillna("").astype(str).str.strip()
    if df.attrs.get("sep") == ";":  # semicolon files write decimal commas: 0,5 = 0.5
        raw = raw.str.replace(",", ".", regex=False)
    values = pd.to_numeric(raw, errors="coerce").to_numpy(dtype=np.float64)
    bad = ~np.isfinite(values)
    if bad.any():
        i = int(np.argmax(bad))
        cell = raw.iloc[i]
        what = ("empty cell" if cell == "" else
                f"{cell if len(cell) <= 40 else cell[:37] + '...'!r} is not a finite number")
        raise CliError(f"record {path!r}, column {col!r}, data row {i + 1}: {what}; every row "
                       "needs a finite number")
    return values


def _rate_from_time(t, col, path, unit):
    """Sampling rate [Hz] of a uniformly stepping time column in ``unit``."""
    import numpy as np

    if t.size < 2:
        raise CliError(f"record {path!r}: column {col!r} has {t.size} sample; a time step needs "
                       "two")
    step = np.diff(t)
    med = float(np.median(step))
    if not med > 0:
        raise CliError(f"record {path!r}, time column {col!r}: the times do not increase "
                       f"(median step {med!r} {unit})")
    # times are known to their float64 resolution only: 10 kHz epoch seconds (1.7e9 s)
    # step by 1e-4 s, +- 2 ulp = 5e-7 s
    slack = max(TIME_STEP_TOLERANCE * med, 4 * float(np.spacing(np.max(np.abs(t)))))
    bad = np.abs(step - med) > slack
    if bad.any():
        i = int(np.argmax(bad))
        raise CliError(f"record {path!r}, time column {col!r}, data row {i + 2}: time step "
                       f"{step[i]:.6g} {unit} differs from the median step {med:.6g} {unit} by "
                       f"more than {TIME_STEP_TOLERANCE:.1%}; the record must be uniformly "
                       "sampled")
    return 1.0 / (float((t[-1] - t[0]) / (t.size - 1)) * TIME_UNITS[unit])


def _columns(df, args, path):
    """(acceleration column, time column or None) as the options and the header say."""
    time_col = None
    if args.time_column is not None:
        time_col = _pick(df, args.time_column, "--time-column", path)
    elif args.fs is None:
        time_col = next((n for n in TIME_NAMES if n in df.columns), None)
        if time_col is None:
            raise CliError(f"record {path!r} has no column named 'time' (its columns are "
                           f"{_names(list(df.columns))}); give --time-column NAME|INDEX or "
                           "--fs HZ")
    if args.column is not None:
        col = _pick(df, args.column, "--column", path)
    else:
        rest = [c for c in df.columns if c != time_col]
        if len(rest) != 1:
            found = next((n for n in TIME_NAMES if n in rest), None)
            if args.fs is not None and found is not None and len(rest) == 2:
                raise CliError(f"record {path!r} has a time column {found!r}, and --fs is for "
                               "records without one: leave out --fs (the rate comes from the "
                               "times), or choose the acceleration with --column")
            raise CliError(f"record {path!r} has columns {_names(rest)} besides the time; "
                           "choose the acceleration with --column")
        col = rest[0]
    if col == time_col:
        raise CliError(f"--column {col!r} is the time column; choose the acceleration column")
    return col, time_col


def _rate(df, args, path, time_col, weighting):
    """Sampling rate [Hz], checked against what the weighting's band needs."""
    from ..iso2631 import WEIGHTING_BANDS, minimum_rate

    if time_col is None:
        fs = _number(args.fs, "--fs")
        where = f"--fs = {args.fs}"
    else:
        fs = _rate_from_time(_numeric(df, time_col, path), time_col, path, args.time_unit)
        where = (f"record {path!r}: time column {time_col!r} (in {args.time_unit}) gives a "
                 f"rate of {fs:.6g} Hz")
    need = minimum_rate(weighting)
    if fs < need * (1 - 1e-9):
        hint = ""
        if time_col is not None:
            units = [u for u, f in TIME_UNITS.items()
                     if f < TIME_UNITS[args.time_unit] and fs * TIME_UNITS[args.time_unit] / f
                     >= need]
            if units:
                hint = f"; if the times are in {units[0]}, give --time-unit {units[0]}"
        lo, hi = WEIGHTING_BANDS[weighting]
        raise CliError(f"{where}, too low for weighting {weighting}: its band ({lo:g}-{hi:g} "
                       f"Hz, ISO 2631-1) needs a sampling rate of at least {need:g} Hz{hint}")
    return fs


def _acceleration(df, col, path, scale):
    """The column times --scale [m/s^2], each sample within the library's bound."""
    import numpy as np

    from ..iso2631 import MAX_ACCELERATION

    with np.errstate(over="ignore"):
        a = _numeric(df, col, path) * scale
    big = ~(np.abs(a) <= MAX_ACCELERATION)
    if big.any():
        i = int(np.argmax(big))
        raise CliError(f"record {path!r}, column {col!r}, data row {i + 1}: {a[i]:.4g} m/s^2 "
                       f"(after --scale {scale:g}) is beyond {MAX_ACCELERATION:g} m/s^2 (1e5 "
                       "g), which no vibration record reaches; check the unit and --scale")
    return a


def run(args):
    hours = _number(args.hours, "--hours", allow_zero=True)
    scale = _number(args.scale, "--scale")
    path = args.record
    df = _read_csv(path, header=not args.no_header)
    col, time_col = _columns(df, args, path)
    # the numerical core (and JAX) is imported only once the file has been read and checked
    from ..iso2631 import WEIGHTINGS, assess_record, check_exposure_hours

    if args.weighting not in WEIGHTINGS:
        raise CliError(f"--weighting = {args.weighting!r} is not known; allowed: "
                       f"{', '.join(WEIGHTINGS)}")
    try:
        hours = check_exposure_hours(hours, "--hours")
    except ValueError as exc:
        raise CliError(str(exc)) from None
    a = _acceleration(df, col, path, scale)
    fs = _rate(df, args, path, time_col, args.weighting)
    if a.size < max(2, round(fs)):
        raise CliError(f"record {path!r}, column {col!r}: {a.size} samples at {fs:.6g} Hz "
                       f"({a.size / fs:.4g} s) is too short; at least 1 s (the MTVV integration "
                       "time) is required")
    del df  # the text cells: the record's largest copy
    res = assess_record(a, fs, args.weighting, hours=hours)
    data = {"record": str(path), "column": col, "time_column": time_col, "scale": scale,
            **res.to_dict()}
    return data, _text(res, path, col)


def _text(res, path, col) -> str:
    """The human-readable assessment."""
    from ..iso2631 import (
        EXPOSURE_ACTION_VALUE,
        EXPOSURE_LIMIT_VALUE,
        MTVV_RATIO_LIMIT,
        VDV_ACTION_VALUE,
        VDV_LIMIT_VALUE,
        VDV_RATIO_LIMIT,
    )

    def verdict(v, action, limit, unit):
        return f"{v:10.4g} {unit:<9} (action {action:g}, limit {limit:g}): "

    still = math.isnan(res.mtvv_ratio)  # a_w = 0: no crest factor, no ratios
    flag = ("crest factor > 9: the basic method may underestimate the shocks; judge by the VDV"
            if res.vdv_required else "crest factor <= 9: the weighted rms is the basic measure")
    if still:
        flag = "the weighted record is zero: no crest factor"

    def cmp(v, limit):
        return f"{v:.4f} ({'>' if v > limit else '<='} {limit:g})"

    if still:
        ratio = "no ratios: the weighted record is zero (a constant or silent record)"
    else:
        ratio = (f"MTVV/a_w = {cmp(res.mtvv_ratio, MTVV_RATIO_LIMIT)}, VDV/(a_w T^1/4) = "
                 f"{cmp(res.vdv_ratio, VDV_RATIO_LIMIT)}: "
                 + ("report MTVV and VDV beside a_w" if res.additional_methods
                    else "the basic method suffices"))
    crest = f"{'n/a':>10}" if still else f"{res.crest_factor:10.4g}"
    lines = [
        f"Record {path}: column {col!r}, {res.samples} samples at {res.fs:.6g} Hz "
        f"({res.duration_s:.6g} s), weighting {res.weighting} (ISO 2631-1)",
        f"  weighted rms a_w     {res.a_w:10.4g} m/s^2",
        f"  VDV                  {res.vdv:10.4g} m/s^1.75",
        f"  MTVV (1 s, linear)   {res.mtvv:10.4g} m/s^2",
        f"  crest factor         {crest} -   ({flag})",
        f"  ISO 2631-1 6.3.3     {ratio}",
        f"Daily exposure, the record standing for {res.hours:g} h a day (EU 2002/44/EC):",
        "  A(8)               " + verdict(res.a8, EXPOSURE_ACTION_VALUE, EXPOSURE_LIMIT_VALUE,
                                          "m/s^2") + res.a8_verdict,
        "  VDV for the day    " + verdict(res.vdv_day, VDV_ACTION_VALUE, VDV_LIMIT_VALUE,
                                          "m/s^1.75") + res.vdv_verdict,
        f"Verdict: A(8) {res.a8_verdict}; VDV {res.vdv_verdict}"
        + (" (crest factor > 9: the VDV is the measure to report)" if res.vdv_required else ""),
    ]
    return "\n".join(lines)
