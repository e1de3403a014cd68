"""Batches of speed-plan optimisations: a table of cases in, a table of plans out.

The fleet-scale form of :func:`suspopt.optimise_speeds`: each row of a cases
table names a vehicle (a TOML file, or the reference car), a corner, optional
QuarterCar field overrides, a route (a TOML file, or the reference route) and
the limits; each row of the result is that case's certified plan — speeds,
trips per day, exposure, certificate, ``success`` and ``message``.  A case that
cannot be solved (bad input, a limit no plan meets, a missing file) is a row
with ``success = False`` and its message, never a crashed batch.

Cases run locally (one after the other, with a progress bar) or on a
dask.distributed cluster with the same ``scheduler`` argument as
:func:`suspopt.sweep` (see :mod:`suspopt.distributed`); rows come back in the
order of the cases either way.

Case columns (all optional; a missing or empty cell takes the default):

==========================  =======================================================
``case``                    an id for the row (default: the row number)
``vehicle``                 vehicle TOML file (default: the reference car)
``corner``                  ``"front"`` (default) or ``"rear"``
``route``                   route TOML file (default: the reference route)
``exposure_limit``          A(8) limit [m/s^2] (default 1.15, EU 2002/44/EC)
``vdv_limit``               eVDV limit [m/s^1.75]
``segment_rms_limit``       weighted rms limit per segment [m/s^2]
``tyre_force_ratio_limit``  rms tyre force / static wheel load limit [-]
``travel_rms_limit``        rms suspension travel limit [m]
``whole_trips``             true for whole trips per day
QuarterCar field names      overrides of the corner [SI], e.g. ``damping``
==========================  =======================================================
"""

from __future__ import annotations

import functools
import json
import math
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from .errors import SuspoptError
from .units import QUARTER_CAR_UNITS

__all__ = ["CASE_COLUMNS", "LIMIT_COLUMNS", "PLAN_COLUMNS", "read_cases", "solve_case",
           "optimise_speeds_batch"]

#: Limit columns of a case and their units.
LIMIT_COLUMNS = {"exposure_limit": "m/s^2", "vdv_limit": "m/s^1.75",
                 "segment_rms_limit": "m/s^2", "tyre_force_ratio_limit": "-",
                 "travel_rms_limit": "m"}
#: Every column a cases table may have.
CASE_COLUMNS = ("case", "vehicle", "corner", "route", *LIMIT_COLUMNS, "whole_trips",
                *QUARTER_CAR_UNITS)
#: Columns of the plans table, in order, with units.
PLAN_COLUMNS = {"case": "", "success": "", "status": "", "message": "",
                "trips_per_day": "1/day", "exposure_a8": "m/s^2", "vdv_estimate": "m/s^1.75",
                "trip_hours": "h", "certified_global": "", "relative_gap": "-",
                "segments": "", "speeds_kmh": "km/h (JSON list, in segment order)"}


def read_cases(source) -> pd.DataFrame:
    """A cases table from a DataFrame, a list of dicts, or a CSV / Parquet file.

    Raises
    ------
    SuspoptError
        For an unreadable file, an unknown column (named, with the allowed ones)
        or an empty table.
    """
    if isinstance(source, pd.DataFrame):
        df = source.copy()
    elif isinstance(source, (str, Path)):
        df = _read_table(Path(source))
    elif isinstance(source, (list, tuple)) and all(isinstance(r, Mapping) for r in source):
        df = pd.DataFrame(list(source))
    else:
        raise SuspoptError(f"cases = {type(source).__name__} is not a cases table; give a "
                           "DataFrame, a list of dicts or a .csv / .parquet file")
    unknown = [str(c) for c in df.columns if c not in CASE_COLUMNS]
    if unknown:
        raise SuspoptError(f"cases: unknown column(s) {', '.join(map(repr, unknown))}; "
                           f"allowed: {', '.join(CASE_COLUMNS)}")
    if len(df) == 0:
        raise SuspoptError("cases: the table has no rows; give at least one case")
    if "case" not in df.columns:
        df.insert(0, "case", np.arange(len(df)))
    return df.reset_index(drop=True)


def _read_table(path: Path) -> pd.DataFrame:
    suffix = path.suffix.lower()
    if suffix not in (".csv", ".parquet"):
        raise SuspoptError(f"cases file {str(path)!r}: unknown format {suffix!r}; "
                           "give a .csv or .parquet file")
    try:
        if suffix == ".csv":
            return pd.read_csv(path, dtype={"vehicle": str, "route": str, "corner": str})
        return pd.read_parquet(path)
    except FileNotFoundError:
        raise SuspoptError(f"cases file {str(path)!r} does not exist") from None
    except (OSError, ValueError, pd.errors.ParserError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise SuspoptError(f"cases file {str(path)!r} could not be read: {first}") from None


def _blank(value) -> bool:
    if value is None:
        return True
    if isinstance(value, str):
        return value.strip() == ""
    try:
        return bool(np.isscalar(value) and math.isnan(float(value)))
    except (TypeError, ValueError):
        return False


@functools.lru_cache(maxsize=32)
def _vehicle(path: str):
    from .vehicle import Vehicle, reference_car

    return reference_car() if path == "" else Vehicle.from_toml(path)


@functools.lru_cache(maxsize=32)
def _route(path: str):
    from .trips import Route, reference_route

    return reference_route() if path == "" else Route.from_toml(path)


def _number(name, value, unit):
    if isinstance(value, bool):
        raise SuspoptError(f"{name} = {value!r} is not a number [{unit}]")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise SuspoptError(f"{name} = {value!r} is not a number [{unit}]") from None


def _flag(name, value) -> bool:
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    text = str(value).strip().lower()
    if text in ("1", "1.0", "true", "yes"):
        return True
    if text in ("0", "0.0", "false", "no"):
        return False
    raise SuspoptError(f"{name} = {value!r} is not a yes/no value; use true or false")


def _case_arguments(case: Mapping):
    """(corner, route, keyword arguments of optimise_speeds) of one case."""
    vehicle = _vehicle("" if _blank(case.get("vehicle")) else str(case["vehicle"]))
    corner = "front" if _blank(case.get("corner")) else str(case["corner"])
    qc = vehicle.corner(corner)
    fields = {f: _number(f, case[f], u) for f, u in QUARTER_CAR_UNITS.items()
              if not _blank(case.get(f))}
    if fields:
        qc = qc.replace(**fields)
    route = _route("" if _blank(case.get("route")) else str(case["route"]))
    kwargs = {name: _number(name, case[name], unit) for name, unit in LIMIT_COLUMNS.items()
              if not _blank(case.get(name))}
    if not _blank(case.get("whole_trips")):
        kwargs["whole_trips"] = _flag("whole_trips", case["whole_trips"])
    return qc, route, kwargs


def solve_case(case: Mapping) -> dict:
    """Optimise one case's speed plan; a row of the plans table (never raises SuspoptError).

    Parameters
    ----------
    case : mapping
        One row of a cases table (see the module docstring).

    Returns
    -------
    dict
        The plan's row (:data:`PLAN_COLUMNS`): ``status`` is ``"optimal"``,
        ``"not converged"``, ``"infeasible"`` (a limit no plan meets; ``message``
        gives the best achievable value) or ``"bad input"``.
    """
    from .errors import InfeasibleError
    from .trips import optimise_speeds

    row = dict.fromkeys(PLAN_COLUMNS)
    row["case"] = case.get("case")
    try:
        qc, route, kwargs = _case_arguments(case)
        plan = optimise_speeds(qc, route, **kwargs)
    except InfeasibleError as exc:
        row.update(success=False, status="infeasible", message=str(exc))
        return row
    except (SuspoptError, OSError) as exc:
        row.update(success=False, status="bad input", message=str(exc).splitlines()[0])
        return row
    names = list(plan.speeds_kmh)
    cert = plan.certificate
    row.update(
        success=bool(plan.success), status="optimal" if plan.success else "not converged",
        message=plan.message, trips_per_day=float(plan.trips_per_day),
        exposure_a8=float(plan.exposure), vdv_estimate=float(plan.vdv_estimate),
        trip_hours=float(plan.trip_hours), certified_global=bool(cert.get("global", False)),
        relative_gap=_float_or_none(cert.get("relative_gap")),
        segments=json.dumps(names), speeds_kmh=json.dumps([float(plan.speeds_kmh[n])
                                                          for n in names]))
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


def optimise_speeds_batch(cases, scheduler=None, progress: bool = True) -> pd.DataFrame:
    """Optimise the speed plan of every case: one row per case, in the cases' order.

    Parameters
    ----------
    cases : DataFrame, list of dict, str or Path
        The cases table or a .csv / .parquet file of it (columns: module docstring).
    scheduler : None, dask.distributed.Client, str
        None: solve here, one case after the other.  A Client, a scheduler address
        ``"tcp://host:8786"`` or ``"local:N"`` (a LocalCluster of N worker
        processes, closed afterwards): solve on the cluster's workers
        (:mod:`suspopt.distributed`).
    progress : bool
        Show a progress bar (tqdm locally, the same bar over the cluster's futures).

    Returns
    -------
    pandas.DataFrame
        Columns :data:`PLAN_COLUMNS` (units in ``df.attrs["units"]``).  A case that
        cannot be solved has ``success = False`` and its message.
    """
    table = read_cases(cases)
    records = [{k: v for k, v in rec.items()} for rec in table.to_dict(orient="records")]
    if scheduler is None:
        from tqdm.auto import tqdm

        rows = [solve_case(r) for r in tqdm(records, desc="speed plans", unit="case",
                                            disable=not progress)]
    else:
        from .distributed import map_ordered

        rows = map_ordered(solve_case, records, scheduler, progress=progress,
                           desc="speed plans", unit="case")
    return _plans_frame(rows)
