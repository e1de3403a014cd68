"""``suspopt measure``: judge a measured acceleration record by ISO 2631-1 and EU 2002/44/EC."""

from __future__ import annotations

import math
import os

from ...errors import SuspoptError
from ..app import CliError

HELP = ("judge a measured vertical acceleration record (CSV, [m/s^2]) by ISO 2631-1: weighted "
        "rms [m/s^2], VDV [m/s^1.75], MTVV [m/s^2], crest factor [-], A(8) and the day's VDV "
        "against the EU 2002/44/EC action and limit values")
EXAMPLE = "suspopt measure record.csv --hours 8"

#: Largest deviation of a time step from the median step, relative to the median step,
#: that a record's time stamps may show (a data logger's time-stamp jitter): beyond it the
#: record is refused as not uniformly sampled, naming the worst step.
TIME_STEP_TOLERANCE = 0.01
#: Integer time stamps this large are epoch nanoseconds (1e17 ns is 1973; as seconds,
#: milliseconds or microseconds they would be thousands of years): read as ns unless
#: --time-unit says otherwise.
EPOCH_NS_THRESHOLD = 10**17
#: Seconds per unit of a time column (--time-unit).
TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}
#: Names of a time column found without --time-column.
TIME_NAMES = ("time", "t", "Time", "T", "time_s", "t_s")
#: Peak memory of reading a CSV record per byte of file [bytes] (pandas holds every cell as
#: a Python string first, ~ 6 x the text; the margin covers the numeric copies).
CSV_BYTES_PER_FILE_BYTE = 16
#: Bytes read at a time from a pipe or device (the whole record is read before parsing).
PIPE_CHUNK = 1 << 20


def add_arguments(p):
    p.add_argument("record", metavar="RECORD.csv",
                   help="CSV file with a header row (comma, semicolon or tab separated); one "
                        "column holds the acceleration [m/s^2] (see --scale), optionally one "
                        "the time [s] (see --time-unit); '-' or a pipe is read whole (up to "
                        "the memory budget / 16) before it is parsed")
    p.add_argument("--column", metavar="NAME|INDEX",
                   help="acceleration column [m/s^2]: a header name or a 0-based index "
                        "(default: the only column besides the time column)")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--time-column", metavar="NAME|INDEX",
                     help="time column [s] (default: a column named 'time' or 't' if there "
                          "is one); the rate is 1 / the mean step, and every step must be "
                          "within 1%% of the median step (time-stamp jitter; beyond it the "
                          "record is refused, naming the worst step)")
    src.add_argument("--fs", metavar="HZ", type=str,
                     help="sampling rate [Hz] when the file has no time column (at least "
                          "the weighting's minimum, 200 Hz for Wk, less 1%%)")
    p.add_argument("--time-unit", default=None, choices=list(TIME_UNITS),
                   help="unit of the time column: s, ms, us or ns (e.g. epoch milliseconds); "
                        "default s, except integer time stamps >= 1e17, which are epoch "
                        "nanoseconds (read exactly, as int64) and taken as ns")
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


def _separator(first: str) -> str:
    """The field separator, from the first line: ',' unless it has only ';' or tabs."""
    if "," not in first and ";" in first:
        return ";"
    if "," not in first and "\t" in first:
        return "\t"
    return ","


def _first_line(data: bytes) -> str:
    return data[:65536].decode("utf-8", errors="replace").splitlines()[0] if data else ""


def _read_capped(fh, path, cap: int) -> bytes:
    """Everything ``fh`` (a pipe, FIFO or device) gives, refused beyond ``cap`` bytes."""
    from ...budget import format_bytes, memory_budget
    from ...errors import ResourceLimitError

    chunks, total = [], 0
    while True:
        chunk = fh.read(min(PIPE_CHUNK, cap + 1 - total))
        if not chunk:
            return b"".join(chunks)
        chunks.append(chunk)
        total += len(chunk)
        if total > cap:
            raise ResourceLimitError(
                f"record {path!r} (a pipe or device) gives more than {format_bytes(cap)}: "
                f"reading a CSV record takes about {CSV_BYTES_PER_FILE_BYTE} x its size, "
                f"over the memory budget of {format_bytes(memory_budget())}; write the "
                "record to a file, or split it and judge the parts one by one (or raise the "
                "budget with SUSPOPT_MEMORY_BUDGET)")


def _source(path):
    """(what pandas reads, the first line): a regular file by its path, sized against the
    memory budget first; anything else (a pipe, ``-`` for stdin, a FIFO, a device) read
    once into memory, at most memory budget / :data:`CSV_BYTES_PER_FILE_BYTE` bytes, so
    the separator is sniffed from the same bytes pandas parses and none is lost."""
    import io
    import stat
    import sys

    from ...budget import check_memory, memory_budget

    cap = memory_budget() // CSV_BYTES_PER_FILE_BYTE
    if path == "-":
        return io.BytesIO(data := _read_capped(sys.stdin.buffer, "-", cap)), _first_line(data)
    try:
        st = os.stat(path)
        if stat.S_ISDIR(st.st_mode):
            raise IsADirectoryError
        if stat.S_ISREG(st.st_mode):
            check_memory(CSV_BYTES_PER_FILE_BYTE * st.st_size,
                         f"reading record {path!r} ({st.st_size} bytes)",
                         "split the record into shorter files and judge them one by one")
            with open(path, "rb") as fh:
                return path, _first_line(fh.read(65536))
        with open(path, "rb", buffering=0) as fh:
            data = _read_capped(fh, path, cap)
    except FileNotFoundError:
        raise CliError(f"record {path!r} does not exist") from None
    except IsADirectoryError:
        raise CliError(f"record {path!r} is a directory, not a CSV file") from None
    except OSError as exc:
        raise CliError(f"record {path!r} cannot be read: {exc.strerror or exc}") from None
    except SuspoptError:  # the memory budget's refusal (a ValueError too)
        raise
    except ValueError as exc:  # e.g. a NUL byte in the name
        raise CliError(f"record {path!r} cannot be read: {exc}") from None
    return io.BytesIO(data), _first_line(data)


def _read_csv(path, header):
    import pandas as pd

    source, first = _source(path)
    sep = _separator(first)
    try:
        df = pd.read_csv(source, header=0 if header else None, skipinitialspace=True,
                         dtype=str, keep_default_na=False, sep=sep, encoding="utf-8-sig")
    except FileNotFoundError:
        raise CliError(f"record {path!r} does not exist") from None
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


def _times(df, col, path, unit):
    """(time stamps relative to the first, in their unit, as float64; the unit; the
    stamps' float64 resolution in that unit, 0 for integers).

    Integer stamps are read as int64 and the first is subtracted exactly, so epoch
    nanoseconds (1.7e18, beyond float64's 2^53) keep every nanosecond; ``unit`` None
    means seconds, or ns for integers >= :data:`EPOCH_NS_THRESHOLD`."""
    import numpy as np
    import pandas as pd

    raw = df[col].fillna("").astype(str).str.strip()
    ints = pd.to_numeric(raw, errors="coerce") if raw.str.fullmatch(r"[+-]?\d+").all() else None
    if ints is None or ints.dtype.kind not in "iu":
        t = _numeric(df, col, path)
        return t - t[0], "s" if unit is None else unit, float(np.spacing(np.max(np.abs(t))))
    t = ints.to_numpy(dtype=np.int64)
    if unit is None:
        unit = "ns" if int(np.max(np.abs(t))) >= EPOCH_NS_THRESHOLD else "s"
    return (t - t[0]).astype(np.float64), unit, 0.0


def rate_from_time(t, col, path, unit, resolution=0.0):
    """(sampling rate [Hz], largest |step - median step| / median step) of a time column
    in ``unit`` (relative to its first stamp): the rate is 1 / the mean step, each step
    within :data:`TIME_STEP_TOLERANCE` of the median step (else refused, naming the
    worst step).  ``resolution``: the stamps' float64 spacing [unit]."""
    import numpy as np

    if t.size < 2:
        raise CliError(f"record {path!r}: column {col!r} has {t.size} sample; a time step needs "
                       "two")
    step = np.diff(t)
    med = float(np.median(step))
    if not med > 0:
        raise CliError(f"record {path!r}, time column {col!r}: the times do not increase "
                       f"(median step {med!r} {unit})")
    dev = np.abs(step - med)
    i = int(np.argmax(dev))
    jitter = float(dev[i]) / med
    # times read as float64 are known to their resolution only: 10 kHz epoch seconds
    # (1.7e9 s) step by 1e-4 s, +- 2 ulp = 5e-7 s
    if dev[i] > max(TIME_STEP_TOLERANCE * med, 4 * resolution):
        raise CliError(f"record {path!r}, time column {col!r}, data row {i + 2}: time step "
                       f"{step[i]:.6g} {unit} differs from the median step {med:.6g} {unit} by "
                       f"{jitter:.3g} of it, more than the {TIME_STEP_TOLERANCE:.0%} a time "
                       "stamp's jitter may; the record must be uniformly sampled (if the "
                       "samples are and only the stamps are coarse, give --fs HZ instead of "
                       "the time column)")
    return 1.0 / (float(t[-1] - t[0]) / (t.size - 1) * TIME_UNITS[unit]), jitter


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
    """(sampling rate [Hz], time unit, time-stamp jitter), the rate checked against what
    the weighting's band needs (less :data:`~suspopt.metrics.iso2631_time.RATE_TOLERANCE`)."""
    from ...metrics.iso2631 import WEIGHTING_BANDS, minimum_rate
    from ...metrics.iso2631_time import RATE_TOLERANCE

    unit = jitter = None
    if time_col is None:
        fs = _number(args.fs, "--fs")
        where = f"--fs = {args.fs}"
    else:
        t, unit, resolution = _times(df, time_col, path, args.time_unit)
        fs, jitter = rate_from_time(t, time_col, path, unit, resolution)
        where = (f"record {path!r}: time column {time_col!r} (in {unit}) gives a "
                 f"rate of {fs:.6g} Hz")
    need = minimum_rate(weighting)
    if not fs >= need * (1 - RATE_TOLERANCE):
        hint = ""
        if time_col is not None:
            units = [u for u, f in TIME_UNITS.items()
                     if f < TIME_UNITS[unit] and fs * TIME_UNITS[unit] / f >= need]
            if units:
                hint = f"; if the times are in {units[0]}, give --time-unit {units[0]}"
        lo, hi = WEIGHTING_BANDS[weighting]
        raise CliError(f"{where}, too low for weighting {weighting}: its band ({lo:g}-{hi:g} "
                       f"Hz, ISO 2631-1) needs a sampling rate of at least {need:g} Hz (less "
                       f"{RATE_TOLERANCE:.0%}){hint}")
    return fs, unit, jitter


def _acceleration(df, col, path, scale):
    """The column times --scale [m/s^2], each sample within the library's bound."""
    import numpy as np

    from ...metrics.iso2631 import MAX_ACCELERATION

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
    from ...metrics.iso2631 import WEIGHTINGS, assess_record, check_exposure_hours

    if args.weighting not in WEIGHTINGS:
        raise CliError(f"--weighting = {args.weighting!r} is not known; allowed: "
                       f"{', '.join(WEIGHTINGS)}")
    try:
        hours = check_exposure_hours(hours, "--hours")
    except ValueError as exc:
        raise CliError(str(exc)) from None
    a = _acceleration(df, col, path, scale)
    fs, unit, jitter = _rate(df, args, path, time_col, args.weighting)
    if a.size < max(2, round(fs)):
        raise CliError(f"record {path!r}, column {col!r}: {a.size} samples at {fs:.6g} Hz "
                       f"({a.size / fs:.4g} s) is too short; at least 1 s (the MTVV integration "
                       "time) is required")
    del df  # the text cells: the record's largest copy
    res = assess_record(a, fs, args.weighting, hours=hours)
    data = {"record": str(path), "column": col, "time_column": time_col, "time_unit": unit,
            "time_step_jitter": jitter, "time_step_tolerance": TIME_STEP_TOLERANCE,
            "scale": scale, **res.to_dict()}
    text = _text(res, path, col)
    if time_col is not None:
        text += "\n" + _time_line(args, time_col, unit, jitter)
    return data, text


def _time_line(args, time_col, unit, jitter) -> str:
    """What the rate was taken from: the time column, its unit and its steps' jitter."""
    how = (f"in {unit}" if args.time_unit is not None else
           "integer epoch nanoseconds, recognised" if unit == "ns" else "in s")
    return (f"Rate from time column {time_col!r} ({how}): 1 / the mean step; the largest "
            f"step deviates {jitter:.2%} from the median step (tolerance "
            f"{TIME_STEP_TOLERANCE:.0%}), taken as uniform sampling")


def _text(res, path, col) -> str:
    """The human-readable assessment."""
    from ...metrics.iso2631 import (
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
