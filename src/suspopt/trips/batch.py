"""Batches of speed-plan optimisations: a table of cases in, a table of plans out.

The fleet-scale form of :func:`suspopt.optimise_speeds`: each row of a cases
table names a vehicle (a TOML file, or the reference car), the model (a quarter-car
corner or the half car), optional QuarterCar field overrides, a route (a TOML file,
or the reference route) and the limits; each row of the result is that case's
plan — speeds, trips per day, exposure, certificate, ``status``, ``success`` and
``message``.  A case that cannot be solved (bad input, a limit no plan meets, a
missing file) is a row with ``success = False`` and its message, never a crashed
batch.

Cases run locally (one after the other, with a progress bar) or on a
dask.distributed cluster with the same ``scheduler`` argument as
:func:`suspopt.sweep` (see :mod:`suspopt.sweeps.distributed`); rows come back in the
order of the cases either way.

Case columns (all optional; an empty cell or a missing column takes the default):

==========================  =======================================================
``case``                    an id for the row, read as text (``1``, ``1.0`` and
                            ``01`` are three ids); default: the row number; two
                            rows with one id are refused
``vehicle``                 vehicle TOML file (default: the reference car)
``model``                   ``"quarter-car"`` or ``"half-car"`` (default: the half
                            car when the vehicle file gives ``pitch_inertia`` or
                            a ``[vehicle.seat]``, as the CLI's ``--model``)
``corner``                  quarter car: ``"front"`` (default) or ``"rear"``
``route``                   route TOML file (default: the reference route)
``exposure_limit``          A(8) limit [m/s^2] (default 1.15, EU 2002/44/EC)
``vdv_limit``               eVDV limit [m/s^1.75]
``segment_rms_limit``       weighted rms limit per segment [m/s^2]
``tyre_force_ratio_limit``  rms tyre force / static wheel load limit [-]
``travel_rms_limit``        rms suspension travel limit [m]
``whole_trips``             true for whole trips per day
QuarterCar field names      quarter car: overrides of the corner [SI], e.g. ``damping``
==========================  =======================================================

What "not set" is: in a CSV file only an empty field (the text ``nan``, ``inf``
or any other non-number in a number column is refused, naming the row); in a
Parquet file or a list of dicts a null / None or a missing key (a float NaN is
refused); in a DataFrame pandas' missing value (NaN, None, NA: pandas has one).
Every CSV row must have one field per header column (a row with more or fewer
fields is refused, naming its line, never shifted).  ``defaults``
(:func:`optimise_speeds_batch`; the CLI's flags given with ``--cases``) fill the
cells a row leaves unset.

``status`` says what was proven (:func:`plan_status`): ``"global"`` (the plan meets
every limit and its certificate proves it optimal: relative duality gap <= 1e-6),
``"feasible"`` (the plan meets every limit; no proof that it is the best),
``"limits not met"`` (the plan returned exceeds a limit when re-evaluated),
``"infeasible"`` (no plan meets the limits; ``message`` gives the best value
reachable), ``"bad input"`` (the row cannot be solved as given: a value, a file)
or ``"error"`` (the solver failed on this row: the message names the exception).

Two forms of the result (``form=``):

* ``"cases"`` (default): one row per case, :data:`PLAN_COLUMNS`.  Its ``segments``
  and ``speeds_kmh`` cells are JSON lists (segment names, and speeds [km/h] in that
  order), kept for scripts written against earlier versions;
* ``"segments"``: the long form, one row per case x segment (what ``suspopt trips
  --cases --out`` writes): the case's columns of :data:`PLAN_COLUMNS` except those
  two JSON lists, repeated on each of its segments' rows, then the plan table's
  columns (:func:`suspopt.trips.plan_table.plan_frame`: ``segment``, ``speed_kmh``,
  ``hours``, ``trip_time_share``, ``weighted_rms``, ``dose_share``,
  ``tyre_force_ratio``, ``travel_rms`` ...; a half car's per-axis and per-axle columns,
  empty on quarter-car rows).  A case without a plan is one row with an empty
  ``segment``.  Units of every column in ``df.attrs["units"]``.
"""

from __future__ import annotations

import csv
import functools
import json
import math
import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import SuspoptError, shorten
from ..units import QUARTER_CAR_UNITS
from .evaluation import PLAN_STATUSES
from .evaluation import plan_status as status_of
from .plan_table import PLAN_TABLE_UNITS, plan_rows

__all__ = ["CASE_COLUMNS", "LIMIT_COLUMNS", "PLAN_COLUMNS", "STATUSES", "read_cases",
           "solve_case", "plan_status", "check_defaults", "optimise_speeds_batch", "FORMS",
           "cases_of"]

#: Limit columns of a case and their units.
LIMIT_COLUMNS = {"exposure_limit": "m/s^2", "vdv_limit": "m/s^1.75",
                 "segment_rms_limit": "m/s^2", "tyre_force_ratio_limit": "-",
                 "travel_rms_limit": "m"}
#: Every column a cases table may have.
CASE_COLUMNS = ("case", "vehicle", "model", "corner", "route", *LIMIT_COLUMNS, "whole_trips",
                *QUARTER_CAR_UNITS)
#: Columns of a quarter-car case only (a half-car case refuses them).
QUARTER_COLUMNS = ("corner", *QUARTER_CAR_UNITS)
#: Models a case may name.
MODELS = ("quarter-car", "half-car")
#: Columns of the plans table, in order, with units.
PLAN_COLUMNS = {"case": "", "model": "", "success": "", "status": "", "message": "",
                "trips_per_day": "1/day", "exposure_a8": "m/s^2", "vdv_estimate": "m/s^1.75",
                "trip_hours": "h", "certified_global": "", "relative_gap": "-",
                "segments": "", "speeds_kmh": "km/h (JSON list, in segment order)"}
#: The forms of a batch's result (module docstring).
FORMS = ("cases", "segments")
#: The values of the plans' ``status`` column (module docstring).
STATUSES = PLAN_STATUSES + ("infeasible", "bad input", "error")


def read_cases(source) -> pd.DataFrame:
    """A cases table from a DataFrame, a list of dicts, or a CSV / Parquet file.

    Parameters
    ----------
    source : DataFrame, list of dict, str or Path
        The cases (columns: module docstring).

    Returns
    -------
    pandas.DataFrame
        Object columns, None where unset, ``case`` as text (the row number where unset).

    Raises
    ------
    SuspoptError
        For an unreadable file, a CSV row with more or fewer fields than the header
        (naming its line), an unknown column (named, with the allowed ones), two rows
        with one case id, or an empty table.
    """
    if isinstance(source, pd.DataFrame):  # pandas' one missing value: an unset cell
        df = source.astype(object).where(source.notna(), None)
    elif isinstance(source, (str, Path)):
        df = _read_table(Path(source))
    elif isinstance(source, (list, tuple)) and all(isinstance(r, Mapping) for r in source):
        names = list(dict.fromkeys(k for r in source for k in r))
        df = pd.DataFrame([[r.get(k) for k in names] for r in source], columns=names,
                          dtype=object)
    else:
        raise SuspoptError(f"cases = {type(source).__name__} is not a cases table; give a "
                           "DataFrame, a list of dicts or a .csv / .parquet file")
    _check_columns(df.columns, "cases")
    if len(df) == 0:
        raise SuspoptError("cases: the table has no rows; give at least one case")
    df = df.reset_index(drop=True)
    if "case" not in df.columns:
        df.insert(0, "case", None)
    df["case"] = [str(k) if _blank(v) else _case_id(v) for k, v in enumerate(df["case"])]
    _check_unique(df["case"])
    return df


def _check_columns(columns, where):
    unknown = [str(c) for c in columns if c not in CASE_COLUMNS]
    if unknown:
        raise SuspoptError(f"{where}: unknown column(s) {', '.join(map(repr, unknown))}; "
                           f"allowed: {', '.join(CASE_COLUMNS)}")


def check_defaults(defaults) -> dict:
    """``defaults`` of :func:`optimise_speeds_batch` as a dict (unset values dropped), its
    columns checked."""
    if defaults is None:
        return {}
    if not isinstance(defaults, Mapping):
        raise SuspoptError(f"defaults = {defaults!r} must be a mapping {{column: value}}")
    if "case" in defaults:
        raise SuspoptError("defaults: 'case' is each row's own id; it has no default")
    _check_columns(defaults, "defaults")
    return {k: v for k, v in defaults.items() if not _blank(v)}


def _case_id(value) -> str:
    """A case id as text: a string stripped, an integer as written, anything else str()."""
    if isinstance(value, (bool, np.bool_)):
        return str(bool(value))
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    return str(value).strip()


def _check_unique(ids) -> None:
    seen = {}
    for row, key in enumerate(ids):
        if key in seen:
            raise SuspoptError(f"cases: case id {shorten(key)!r} is given twice (data rows "
                               f"{seen[key] + 1} and {row + 1}); each case needs an id of its "
                               "own (ids are text: 1, 1.0 and 01 are three)")
        seen[key] = row


def _read_table(path: Path) -> pd.DataFrame:
    suffix = path.suffix.lower()
    if suffix not in (".csv", ".parquet"):
        raise SuspoptError(f"cases file {str(path)!r}: unknown format {suffix!r}; "
                           "give a .csv or .parquet file")
    try:
        return _read_csv(path) if suffix == ".csv" else _read_parquet(path)
    except FileNotFoundError:
        raise SuspoptError(f"cases file {str(path)!r} does not exist") from None
    except UnicodeDecodeError:
        raise SuspoptError(f"cases file {str(path)!r} is not a UTF-8 text file") from None
    except SuspoptError:
        raise
    except (OSError, ValueError, csv.Error) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise SuspoptError(f"cases file {str(path)!r} could not be read: {first}") from None


def _read_csv(path: Path) -> pd.DataFrame:
    """Every field as text (None where empty); a row of another length is refused."""
    with open(path, newline="", encoding="utf-8-sig") as fh:
        reader = csv.reader(fh)
        header = next(reader, None)
        if header is None:
            raise SuspoptError(f"cases file {str(path)!r} is empty; give a header row and "
                               "one row per case")
        header = [h.strip() for h in header]
        dup = next((h for h in header if header.count(h) > 1), None)
        if dup is not None:
            raise SuspoptError(f"cases file {str(path)!r}: column {dup!r} is given twice in "
                               "the header")
        rows = []
        for row in reader:
            if not row or (len(row) == 1 and not row[0].strip()):
                continue  # a blank line
            if len(row) != len(header):
                raise SuspoptError(
                    f"cases file {str(path)!r}, line {reader.line_num}: {len(row)} "
                    f"field{'s' if len(row) != 1 else ''} "
                    f"where the header has {len(header)} ({', '.join(header)}); every row "
                    "needs one field per column (an empty field for the default)")
            rows.append([c.strip() or None for c in row])
    return pd.DataFrame(rows, columns=header, dtype=object)


def _read_parquet(path: Path) -> pd.DataFrame:
    """Null as None, NaN kept (and refused where a number is read)."""
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    return pd.DataFrame(table.to_pylist(), columns=table.column_names, dtype=object)


def _blank(value) -> bool:
    """Unset: None, pandas' NA, or an empty / blank string (never a float NaN)."""
    if value is None or value is pd.NA:
        return True
    return isinstance(value, str) and value.strip() == ""


def _file_key(path: str):
    """(path, modification time, size): a cache key that a changed file does not match."""
    if path == "":
        return ("", 0, 0)
    try:
        st = os.stat(path)
    except OSError:
        return (path, None, None)  # from_toml reports it
    return (path, st.st_mtime_ns, st.st_size)


@functools.lru_cache(maxsize=32)
def _vehicle(key):
    from ..models.vehicle import Vehicle, reference_car

    return reference_car() if key[0] == "" else Vehicle.from_toml(key[0])


@functools.lru_cache(maxsize=32)
def _route(key):
    from . import Route, reference_route

    return reference_route() if key[0] == "" else Route.from_toml(key[0])


def _number(name, value, unit):
    if isinstance(value, (bool, np.bool_)):
        raise SuspoptError(f"{name} = {value!r} is not a number [{unit}]")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise SuspoptError(f"{name} = {shorten(str(value))!r} is not a number [{unit}]") from None
    if not math.isfinite(v):
        raise SuspoptError(f"{name} = {shorten(str(value))!r} is not a finite number [{unit}]; "
                           "leave the cell empty for the default")
    return v


def _flag(name, value) -> bool:
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    text = str(value).strip().lower()
    if text in ("1", "1.0", "true", "yes"):
        return True
    if text in ("0", "0.0", "false", "no"):
        return False
    raise SuspoptError(f"{name} = {value!r} is not a yes/no value; use true or false")


def _text(case: Mapping, name: str, default: str = "") -> str:
    return default if _blank(case.get(name)) else str(case[name]).strip()


def _model(case: Mapping, defaults: Mapping):
    """(model name, the QuarterCar corner or the HalfCar) of one case; ``defaults`` of
    the quarter-car columns apply to a quarter-car case only."""
    vehicle = _vehicle(_file_key(_text(case, "vehicle")))
    model = _text(case, "model", "half-car" if vehicle.has_half_car_data else "quarter-car")
    if model not in MODELS:
        raise SuspoptError(f"model = {model!r} is not allowed; use {' or '.join(MODELS)}")
    if model == "half-car":
        given = [c for c in QUARTER_COLUMNS if not _blank(case.get(c))]
        if given:
            raise SuspoptError(f"{', '.join(given)}: a quarter-car corner's column(s), and "
                               "this case plans the half car (both axles, at the seat); give "
                               "model = quarter-car to plan one corner")
        return model, vehicle.half_car()
    case = {**{k: v for k, v in defaults.items() if k in QUARTER_COLUMNS},
            **{k: v for k, v in case.items() if not _blank(v)}}
    fields = {f: _number(f, case[f], u) for f, u in QUARTER_CAR_UNITS.items() if f in case}
    qc = vehicle.corner(_text(case, "corner", "front"))
    return model, qc.replace(**fields) if fields else qc


def _case_arguments(case: Mapping, defaults: Mapping):
    """(model name, model, route, keyword arguments of optimise_speeds) of one case."""
    case = {**{k: v for k, v in defaults.items() if k not in QUARTER_COLUMNS},
            **{k: v for k, v in case.items() if not _blank(v)}}
    model, car = _model(case, defaults)
    route = _route(_file_key(_text(case, "route")))
    kwargs = {name: _number(name, case[name], unit) for name, unit in LIMIT_COLUMNS.items()
              if not _blank(case.get(name))}
    if not _blank(case.get("whole_trips")):
        kwargs["whole_trips"] = _flag("whole_trips", case["whole_trips"])
    return model, car, route, kwargs


def plan_status(plan) -> str:
    """What a plan's own evidence proves: ``"global"`` (verified within every limit and
    certified optimal: ``certificate["global"]``, a relative duality gap <= 1e-6),
    ``"feasible"`` (verified within every limit, optimality not proven) or
    ``"limits not met"`` (``success`` False: re-evaluated, the plan exceeds a limit);
    :func:`suspopt.trips.evaluation.plan_status` of the plan's flags."""
    return status_of(bool(plan.success), plan.certificate.get("global") is True)


def solve_case(case: Mapping, defaults: Mapping | None = None) -> dict:
    """Optimise one case's speed plan; a row of the plans table (never raises for a row).

    Parameters
    ----------
    case : mapping
        One row of a cases table (see the module docstring); None or an empty string is
        an unset cell.
    defaults : mapping, optional
        {column: value} for the cells the case leaves unset (:func:`optimise_speeds_batch`).

    Returns
    -------
    dict
        The plan's row (:data:`PLAN_COLUMNS`); ``status`` one of :data:`STATUSES`
        (module docstring).
    """
    from ..errors import InfeasibleError
    from . import optimise_speeds

    defaults = check_defaults(defaults)
    row = dict.fromkeys(PLAN_COLUMNS)
    row["case"] = case.get("case")
    try:
        row["model"], car, route, kwargs = _case_arguments(case, defaults)
        plan = optimise_speeds(car, route, progress=False, **kwargs)  # the batch has its bar
    except InfeasibleError as exc:
        row.update(success=False, status="infeasible", message=str(exc))
        return row
    except (SuspoptError, OSError) as exc:
        row.update(success=False, status="bad input", message=str(exc).splitlines()[0])
        return row
    except Exception as exc:  # a failure of the solver is this row's, not the batch's
        first = str(exc).splitlines()[0] if str(exc) else ""
        row.update(success=False, status="error",
                   message=f"the solver failed on this case: {type(exc).__name__}: {first}")
        return row
    names = list(plan.speeds_kmh)
    cert = plan.certificate
    row.update(
        success=bool(plan.success), status=plan_status(plan),
        message=plan.message, trips_per_day=float(plan.trips_per_day),
        exposure_a8=float(plan.exposure), vdv_estimate=float(plan.vdv_estimate),
        trip_hours=float(plan.trip_hours), certified_global=cert.get("global") is True,
        relative_gap=_float_or_none(cert.get("relative_gap")),
        segments=json.dumps(names), speeds_kmh=json.dumps([float(plan.speeds_kmh[n])
                                                          for n in names]))
    row["segment_table"] = {k: list(v) for k, v in plan_rows(plan).items()}
    return row


def _float_or_none(x):
    return None if x is None else float(x)


def _plans_frame(rows: list[dict]) -> pd.DataFrame:
    df = pd.DataFrame(rows, columns=list(PLAN_COLUMNS))
    for col in ("trips_per_day", "exposure_a8", "vdv_estimate", "trip_hours", "relative_gap"):
        df[col] = pd.to_numeric(df[col], errors="coerce").astype("float64")
    df["success"] = df["success"].astype(bool)
    df["certified_global"] = df["certified_global"].fillna(False).astype(bool)
    df["case"] = df["case"].astype(str)
    df.attrs["units"] = {k: v for k, v in PLAN_COLUMNS.items() if v}
    return df


def _long_frame(rows: list[dict]) -> pd.DataFrame:
    """One row per case x segment (module docstring) from :func:`solve_case`'s rows."""
    cases = _plans_frame(rows).drop(columns=["segments", "speeds_kmh"])
    parts = []
    for i, row in enumerate(rows):
        seg = pd.DataFrame(row.get("segment_table") or {"segment": [None]})
        head = cases.iloc[[i] * len(seg)].reset_index(drop=True)
        parts.append(pd.concat([head, seg], axis=1))
    df = pd.concat(parts, ignore_index=True)
    plan_cols = [c for c in PLAN_TABLE_UNITS if c in df.columns]
    df = df[list(cases.columns) + plan_cols]
    for col in plan_cols[1:]:
        df[col] = df[col].astype("float64")
    df["segment"] = df["segment"].astype(object)
    units = {k: v for k, v in PLAN_COLUMNS.items() if v and k in df.columns}
    df.attrs["units"] = units | {c: PLAN_TABLE_UNITS[c] for c in plan_cols}
    return df


def cases_of(long: pd.DataFrame) -> pd.DataFrame:
    """The one-row-per-case form of a long (``form="segments"``) result, equal to what
    ``form="cases"`` gives (the ``segments`` / ``speeds_kmh`` JSON lists rebuilt)."""
    rows = []
    for _, part in long.groupby("case", sort=False):
        row = {c: part.iloc[0][c] for c in PLAN_COLUMNS if c in part.columns}
        solved = part["segment"].notna().any()
        row["segments"] = json.dumps(list(part["segment"])) if solved else None
        row["speeds_kmh"] = json.dumps([float(v) for v in part["speed_kmh"]]) if solved \
            else None
        rows.append(row)
    return _plans_frame(rows)


def optimise_speeds_batch(cases, scheduler=None, progress: bool = True,
                          defaults: Mapping | None = None, form: str = "cases") -> pd.DataFrame:
    """Optimise the speed plan of every case: one row per case, in the cases' order.

    Parameters
    ----------
    cases : DataFrame, list of dict, str or Path
        The cases table or a .csv / .parquet file of it (columns: module docstring).
    scheduler : None, dask.distributed.Client, str
        None: solve here, one case after the other.  A Client, a scheduler address
        ``"tcp://host:8786"`` or ``"local:N"`` (a LocalCluster of N worker
        processes, closed afterwards): solve on the cluster's workers
        (:mod:`suspopt.sweeps.distributed`).
    progress : bool
        Show a progress bar (tqdm locally, the same bar over the cluster's futures).
    defaults : mapping, optional
        {column: value} for every cell a row leaves unset (or a column the table
        lacks), e.g. ``{"exposure_limit": 0.8, "vehicle": "car.toml"}``; a row's own
        value wins, and ``corner`` and the QuarterCar fields apply to quarter-car rows
        only (the CLI's flags given with ``--cases``).
    form : {"cases", "segments"}
        One row per case (default) or per case x segment (module docstring).

    Returns
    -------
    pandas.DataFrame
        Columns :data:`PLAN_COLUMNS` (units in ``df.attrs["units"]``), or the long form.
        A case that cannot be solved has ``success = False``, its ``status`` and its
        message.
    """
    if not isinstance(form, str) or form not in FORMS:
        raise SuspoptError(f"form = {form!r} must be one of {', '.join(FORMS)}")
    defaults = check_defaults(defaults)
    table = read_cases(cases)
    records = table.to_dict(orient="records")
    solve = functools.partial(solve_case, defaults=defaults)
    if scheduler is None:
        from tqdm.auto import tqdm

        rows = [solve(r) for r in tqdm(records, desc="speed plans", unit="case",
                                       disable=not progress)]
    else:
        from ..sweeps.distributed import map_ordered

        rows = map_ordered(solve, records, scheduler, progress=progress,
                           desc="speed plans", unit="case")
    return _plans_frame(rows) if form == "cases" else _long_frame(rows)
