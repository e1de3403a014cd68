"""``suspopt measure``: judge a measured acceleration record by ISO 2631-1 and EU 2002/44/EC."""

from __future__ import annotations

import math

from ..cli import CliError

HELP = ("judge a measured vertical acceleration record (CSV, [m/s^2]) by ISO 2631-1: weighted "
        "rms [m/s^2], VDV [m/s^1.75], MTVV [m/s^2], crest factor [-], A(8) and the day's VDV "
        "against the EU 2002/44/EC action and limit values")

#: Relative deviation of a time step from the median step that makes a record non-uniform.
TIME_STEP_TOLERANCE = 1e-3


def add_arguments(p):
    p.add_argument("record", metavar="RECORD.csv",
                   help="CSV file with a header row; one column holds the acceleration [m/s^2] "
                        "(see --scale), optionally one the time [s]")
    p.add_argument("--column", metavar="NAME|INDEX",
                   help="acceleration column [m/s^2]: a header name or a 0-based index "
                        "(default: the only column besides the time column)")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--time-column", metavar="NAME|INDEX",
                     help="time column [s] (uniform steps; the rate is 1 / step) (default: a "
                          "column named 'time' or 't' if there is one)")
    src.add_argument("--fs", metavar="HZ", type=str,
                     help="sampling rate [Hz] when the file has no time column")
    p.add_argument("--weighting", default="Wk", metavar="NAME",
                   help="ISO 2631-1 frequency weighting (Wk vertical seated [default], Wd "
                        "horizontal, Wc, We, Wj, Wf) [-]")
    p.add_argument("--hours", default="8", metavar="H",
                   help="daily exposure time the record stands for [h] (default 8): "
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


def _read_csv(path, header):
    import pandas as pd

    try:
        df = pd.read_csv(path, header=0 if header else None, skipinitialspace=True,
                         dtype=str, keep_default_na=False)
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
                   f"{', '.join(repr(c) for c in cols)} (name or 0-based index)")


def _numeric(df, col, path):
    import numpy as np
    import pandas as pd

    raw = df[col].fillna("").astype(str).str.strip()
    values = pd.to_numeric(raw, errors="coerce").to_numpy(dtype=np.float64)
    bad = ~np.isfinite(values)
    if bad.any():
        i = int(np.argmax(bad))
        what = "empty cell" if raw.iloc[i] == "" else f"{raw.iloc[i]!r} is not a finite number"
        raise CliError(f"record {path!r}, column {col!r}, data row {i + 1}: {what}; every row "
                       "needs a finite number")
    return values


def _rate_from_time(t, col, path):
    import numpy as np

    if t.size < 2:
        raise CliError(f"record {path!r}: column {col!r} has {t.size} sample; a time step needs "
                       "two")
    step = np.diff(t)
    med = float(np.median(step))
    if not med > 0:
        raise CliError(f"record {path!r}, time column {col!r}: the times do not increase "
                       f"(median step {med!r} s)")
    bad = np.abs(step - med) > TIME_STEP_TOLERANCE * med
    if bad.any():
        i = int(np.argmax(bad))
        raise CliError(f"record {path!r}, time column {col!r}, data row {i + 2}: time step "
                       f"{step[i]:.6g} s differs from the median step {med:.6g} s by more than "
                       f"{TIME_STEP_TOLERANCE:.1%}; the record must be uniformly sampled")
    return 1.0 / float((t[-1] - t[0]) / (t.size - 1))


def run(args):
    hours = _number(args.hours, "--hours", allow_zero=True)
    scale = _number(args.scale, "--scale")
    path = args.record
    df = _read_csv(path, header=not args.no_header)

    time_col = None
    if args.time_column is not None:
        time_col = _pick(df, args.time_column, "--time-column", path)
    elif args.fs is None:
        for name in ("time", "t", "Time", "T", "time_s", "t_s"):
            if name in df.columns:
                time_col = name
                break
        if time_col is None:
            raise CliError(f"record {path!r} has no column named 'time'; give --time-column "
                           "NAME|INDEX or --fs HZ")
    if args.column is not None:
        col = _pick(df, args.column, "--column", path)
    else:
        rest = [c for c in df.columns if c != time_col]
        if len(rest) != 1:
            raise CliError(f"record {path!r} has columns {', '.join(repr(c) for c in rest)} "
                           "besides the time; choose the acceleration with --column")
        col = rest[0]
    if col == time_col:
        raise CliError(f"--column {col!r} is the time column; choose the acceleration column")

    a = _numeric(df, col, path) * scale
    if time_col is not None:
        fs = _rate_from_time(_numeric(df, time_col, path), time_col, path)
    else:
        fs = _number(args.fs, "--fs")
    if a.size < max(2, round(fs)):
        raise CliError(f"record {path!r}, column {col!r}: {a.size} samples at {fs:.6g} Hz "
                       f"({a.size / fs:.4g} s) is too short; at least 1 s (the MTVV integration "
                       "time) is required")
    # the numerical core (and JAX) is imported only once the file has been read and checked
    from ..iso2631 import (
        EXPOSURE_ACTION_VALUE,
        EXPOSURE_LIMIT_VALUE,
        MTVV_RATIO_LIMIT,
        VDV_ACTION_VALUE,
        VDV_LIMIT_VALUE,
        VDV_RATIO_LIMIT,
        WEIGHTINGS,
        assess_record,
    )

    if args.weighting not in WEIGHTINGS:
        raise CliError(f"--weighting = {args.weighting!r} is not known; allowed: "
                       f"{', '.join(WEIGHTINGS)}")
    res = assess_record(a, fs, args.weighting, hours=hours)
    data = {"record": str(path), "column": col, "time_column": time_col, "scale": scale,
            **res.to_dict()}

    def verdict(v, action, limit, unit):
        return f"{v:10.4g} {unit:<9} (action {action:g}, limit {limit:g}): "

    flag = ("crest factor > 9: the basic method may underestimate the shocks; judge by the VDV"
            if res.vdv_required else "crest factor <= 9: the weighted rms is the basic measure")
    def cmp(v, limit):
        return f"{v:.4f} ({'>' if v > limit else '<='} {limit:g})"

    ratio = (f"MTVV/a_w = {cmp(res.mtvv_ratio, MTVV_RATIO_LIMIT)}, VDV/(a_w T^1/4) = "
             f"{cmp(res.vdv_ratio, VDV_RATIO_LIMIT)}: "
             + ("report MTVV and VDV beside a_w" if res.additional_methods
                else "the basic method suffices"))
    lines = [
        f"Record {path}: column {col!r}, {res.samples} samples at {res.fs:.6g} Hz "
        f"({res.duration_s:.6g} s), weighting {res.weighting} (ISO 2631-1)",
        f"  weighted rms a_w     {res.a_w:10.4g} m/s^2",
        f"  VDV                  {res.vdv:10.4g} m/s^1.75",
        f"  MTVV (1 s, linear)   {res.mtvv:10.4g} m/s^2",
        f"  crest factor         {res.crest_factor:10.4g} -   ({flag})",
        f"  ISO 2631-1 6.3.3     {ratio}",
        f"Daily exposure, the record standing for {res.hours:g} h a day (EU 2002/44/EC):",
        "  A(8)               " + verdict(res.a8, EXPOSURE_ACTION_VALUE, EXPOSURE_LIMIT_VALUE,
                                          "m/s^2") + res.a8_verdict,
        "  VDV for the day    " + verdict(res.vdv_day, VDV_ACTION_VALUE, VDV_LIMIT_VALUE,
                                          "m/s^1.75") + res.vdv_verdict,
        f"Verdict: A(8) {res.a8_verdict}; VDV {res.vdv_verdict}"
        + (" (crest factor > 9: the VDV is the measure to report)" if res.vdv_required else ""),
    ]
    return data, "\n".join(lines)
