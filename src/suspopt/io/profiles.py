"""Reading measured road profiles: CSV, the ERD text format, OpenCRG.

Every reader returns ``(x, z)``: stations x [m] (N,) and heights z [m], (N,) for one wheel
track or (2, N) for left and right, ready for :func:`suspopt.road_from_profile` and
:func:`suspopt.iri`.  Every failure is one :class:`~suspopt.errors.SuspoptError` naming
the file (and the line or column).

* CSV (``.csv``): a header row naming the columns ``x`` and ``z``, or ``x``, ``left`` and
  ``right`` (case-insensitive; other columns are ignored), values in metres; lines starting
  with ``#`` are comments.
* ERD (``.erd``), the text format of UMTRI's RoadRuf and FHWA's ProVAL (Sayers &
  Karamihas, "ERD file format for storage and analysis of road profiles", UMTRI): line 1
  ``ERDFILEV2.00``; line 2 comma-separated numbers of which this reader uses the 1st (the
  number of channels), the 2nd (the number of samples) and the 6th (the spacing of the
  independent variable, here distance); keyword lines (``TITLE``, ``SHORTNAM``,
  ``UNITSNAM`` the channels' units, ``XUNITS`` or ``GENUNITS`` the unit of distance); a
  line ``END``; then the samples, one row per station, one column per channel.  x starts at
  0.  Binary ERD files (data in a separate ``.bin`` file) are refused.
* OpenCRG (``.crg``), ASAM's format of road scanners and simulators, read with the PyPI
  package ``pyopencrg`` (optional: ``pip install "suspopt[crg]"``): the long sections at
  lateral positions v [m] of the grid (absolute elevation: grid + reference line +
  banking), x = the reference line's u.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np

from ..errors import SuspoptError

__all__ = ["read_profile", "read_csv_profile", "read_erd", "read_crg", "PROFILE_FORMATS",
           "LENGTH_UNITS"]

#: File suffixes :func:`read_profile` reads.
PROFILE_FORMATS = (".csv", ".erd", ".crg")
#: Length units an ERD file may state, in metres.
LENGTH_UNITS = {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "km": 1e3, "in": 0.0254, "inch": 0.0254,
                "inches": 0.0254, "ft": 0.3048, "feet": 0.3048, "mils": 2.54e-5}


def _read_text(path) -> str:
    p = Path(path)
    try:
        raw = p.read_bytes()
    except FileNotFoundError:
        raise SuspoptError(f"profile file {str(path)!r} does not exist") from None
    except IsADirectoryError:
        raise SuspoptError(f"profile file {str(path)!r} is a folder, not a file") from None
    except OSError as exc:
        raise SuspoptError(f"profile file {str(path)!r} cannot be read: "
                           f"{exc.strerror or exc}") from None
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        return raw.decode("latin-1")  # ERD headers from older tools


def read_csv_profile(path):
    """``(x, z)`` from a CSV with columns x and z, or x, left and right [m] (module notes)."""
    import io

    import pandas as pd

    text = _read_text(path)
    try:
        df = pd.read_csv(io.StringIO(text), comment="#", skipinitialspace=True)
    except (ValueError, pd.errors.ParserError) as exc:
        raise SuspoptError(f"{path}: not a readable CSV table: "
                           f"{' '.join(str(exc).split())}") from None
    cols = {str(c).strip().lower(): c for c in df.columns}
    if "x" not in cols or not ({"z"} <= set(cols) or {"left", "right"} <= set(cols)):
        raise SuspoptError(f"{path}: a profile CSV needs the columns x and z, or x, left and "
                           f"right [m]; found {', '.join(map(str, df.columns)) or 'none'}")
    names = ["z"] if "z" in cols else ["left", "right"]
    arrays = []
    for name in ["x"] + names:
        col = pd.to_numeric(df[cols[name]], errors="coerce").to_numpy(dtype=np.float64)
        bad = np.flatnonzero(~np.isfinite(col))
        if bad.size:
            k = int(bad[0])
            raise SuspoptError(f"{path}: row {k + 1}, column {name!r}: "
                               f"{df[cols[name]].iloc[k]!r} is not a finite number [m]")
        arrays.append(col)
    z = arrays[1] if len(arrays) == 2 else np.stack(arrays[1:])
    return arrays[0], z


def _erd_unit(path, word: str, what: str) -> float:
    key = word.strip().lower().rstrip(".")
    if key not in LENGTH_UNITS:
        raise SuspoptError(f"{path}: {what} unit {word!r} is not known; allowed: "
                           f"{', '.join(LENGTH_UNITS)}")
    return LENGTH_UNITS[key]


def _erd_header(path, lines):
    """(nchan, nsamp, dx, keywords, index of the first data line)."""
    if not lines or not lines[0].strip().upper().startswith("ERDFILEV"):
        raise SuspoptError(f"{path}: line 1 is not 'ERDFILEV2.00'; not an ERD file")
    fields = [f.strip() for f in lines[1].split(",") if f.strip()] if len(lines) > 1 else []
    try:
        nchan, nsamp, dx = int(fields[0]), int(fields[1]), float(fields[5])
    except (IndexError, ValueError):
        raise SuspoptError(f"{path}: line 2 must hold the number of channels, of samples, ..., "
                           f"and the spacing as its 6th value; got {lines[1:2]!r}") from None
    if nchan < 1 or nsamp < 2 or not (dx > 0 and np.isfinite(dx)):
        raise SuspoptError(f"{path}: line 2 gives {nchan} channels, {nsamp} samples and "
                           f"spacing {dx!r}; at least 1 channel, 2 samples and a spacing > 0 "
                           "are required")
    keys = {}
    for i, line in enumerate(lines[2:], start=2):
        if line.strip().upper() == "END":
            return nchan, nsamp, dx, keys, i + 1
        m = re.match(r"([A-Za-z]{1,8})(.*)", line)
        if m:
            keys.setdefault(m.group(1).upper(), m.group(2).strip())
    raise SuspoptError(f"{path}: no END line closes the ERD header")


def read_erd(path, channels=None):
    """``(x, z)`` from an ERD text file (module notes).

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    channels : sequence of int, optional
        The channel(s) to read (0-based): one for one track, two for left and right.
        Default: all channels of a file with one or two.
    """
    lines = _read_text(path).splitlines()
    nchan, nsamp, dx, keys, start = _erd_header(path, lines)
    body = " ".join(lines[start:]).replace(",", " ").split()
    if not body:
        raise SuspoptError(f"{path}: no samples after END (a binary ERD file keeps them in a "
                           ".bin file, which this reader does not read; export text)")
    try:
        values = np.array([float(v) for v in body])
    except ValueError as exc:
        raise SuspoptError(f"{path}: a sample is not a number ({exc})") from None
    if values.size != nchan * nsamp:
        raise SuspoptError(f"{path}: {values.size} values after END; the header promises "
                           f"{nchan} channels x {nsamp} samples = {nchan * nsamp}")
    data = values.reshape(nsamp, nchan).T
    if channels is None:
        if nchan > 2:
            raise SuspoptError(f"{path}: the file has {nchan} channels; choose the wheel "
                               "track(s) with channels=(i,) or (left, right)")
        channels = tuple(range(nchan))
    channels = tuple(channels)
    if len(channels) not in (1, 2) or any(not 0 <= int(c) < nchan for c in channels):
        raise SuspoptError(f"channels = {channels!r}: one or two channel numbers in "
                           f"0 ... {nchan - 1} are required")
    units = keys.get("UNITSNAM", "").split() or ["m"] * nchan
    if len(units) < nchan:
        raise SuspoptError(f"{path}: UNITSNAM names {len(units)} units for {nchan} channels")
    xunit = keys.get("XUNITS") or keys.get("GENUNITS") or "m"
    x = np.arange(nsamp) * dx * _erd_unit(path, xunit.split()[0], "distance")
    z = np.stack([data[int(c)] * _erd_unit(path, units[int(c)], f"channel {int(c)}")
                  for c in channels])
    return x, z[0] if len(channels) == 1 else z


def read_crg(path, lateral=(0.0,)):
    """``(x, z)`` from an OpenCRG file: long sections at the lateral positions v [m].

    Read with ``pyopencrg`` (grid, reference line and banking, without the file's
    modifiers); ``lateral`` = one v for one track, (v_left, v_right) for two (v > 0 is
    left of the reference line, OpenCRG's convention).  A file pyopencrg reads with
    errors (binary data cut short or re-encoded, e.g. by a line-ending conversion: it
    then returns heights of 1e38) and a long section with missing (NaN) heights are
    refused.
    """
    try:
        import pyopencrg
    except ImportError:
        raise SuspoptError(f"{path}: reading OpenCRG files needs the package pyopencrg "
                           "(pip install \"suspopt[crg]\")") from None
    if not Path(path).is_file():
        raise SuspoptError(f"profile file {str(path)!r} does not exist or is not a file")
    lateral = tuple(float(v) for v in np.atleast_1d(lateral))
    if len(lateral) not in (1, 2):
        raise SuspoptError(f"lateral = {lateral!r}: one or two positions v [m] are required")
    try:
        with warnings.catch_warnings():  # a corrupted file's casts warn; its errors are read
            warnings.simplefilter("ignore", RuntimeWarning)
            road = pyopencrg.read(str(path), apply_mods=False, check=False)
    except Exception as exc:  # noqa: BLE001 - any failure of the reader is the file's
        raise SuspoptError(f"{path}: not a readable OpenCRG file: {type(exc).__name__}: "
                           f"{' '.join(str(exc).split())[:200]}") from None
    errors = list(getattr(road, "read_errors", None) or [])
    if errors:  # e.g. binary data cut or re-encoded: pyopencrg reads it as garbage
        raise SuspoptError(f"{path}: not a readable OpenCRG file: {errors[0]}"
                           + (f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""))
    v = np.asarray(road.v, dtype=np.float64)
    for lv in lateral:
        if not v.min() - 1e-9 <= lv <= v.max() + 1e-9:
            raise SuspoptError(f"lateral position v = {lv!r} m is outside the file's grid "
                               f"[{v.min():g}, {v.max():g}] m")
    sections = [road.long_section(lv) for lv in lateral]
    x = np.asarray(sections[0][0], dtype=np.float64)
    z = np.stack([np.asarray(s[1], dtype=np.float64) for s in sections])
    for lv, zi in zip(lateral, z, strict=True):
        bad = np.flatnonzero(~np.isfinite(zi))
        if bad.size:
            raise SuspoptError(f"{path}: the long section at v = {lv:g} m has {bad.size} "
                               f"missing (NaN) heights, the first at u = {x[bad[0]]:g} m; "
                               "choose another lateral position or fill the file's holes")
    return x, z[0] if len(lateral) == 1 else z


def read_profile(path, **options):
    """``(x, z)`` [m] from a profile file; the format follows the suffix (module notes).

    Parameters
    ----------
    path : str or os.PathLike
        ``.csv``, ``.erd`` or ``.crg``.
    **options
        ``channels=`` for ERD, ``lateral=`` for OpenCRG.
    """
    suffix = Path(path).suffix.lower()
    readers = {".csv": read_csv_profile, ".erd": read_erd, ".crg": read_crg}
    if suffix not in readers:
        raise SuspoptError(f"profile file {str(path)!r}: the name must end in "
                           f"{', '.join(PROFILE_FORMATS)}")
    return readers[suffix](path, **options)
