"""The study's CSV tables and its JSON summary (``summary.json``), built from a :class:`Study`."""

from __future__ import annotations

from .. import __version__
from ..io.atomic import to_jsonable
from ..metrics.iso2631 import EXPOSURE_LIMIT_VALUE, VDV_LIMIT_VALUE
from ..trips import OptimalSpeedPlan
from .definition import (
    AT_LIMIT,
    CODESIGN_FREE,
    CODESIGN_TRAVEL,
    CORNERS,
    TASK2_ROAD,
    TASK2_SPEED_KMH,
    TYRE_RATIO_LIMIT,
)
from .model_section import HALF_CAR_TABLES, half_car_summary, half_car_tables

__all__ = ["TABLE_NAMES", "COLUMN_UNITS", "column_unit", "with_units", "plan_summary",
           "study_tables", "study_summary", "band_summary"]

#: The tables of the report, in order (one CSV file each).
TABLE_NAMES = ("natural_frequencies", "rms_vs_damping", "optimal_damping",
               "optimal_damping_continuous", "pareto_front", "mean_optimal_points",
               "weighted_rms_vs_speed", "speed_plans", "codesign", "band_tail") + HALF_CAR_TABLES

_PLAN_EXTRAS = ("vdv_estimate", "trip_hours", "segment_weighted_rms", "segment_hours",
                "segment_tyre_force_ratio", "segment_travel_rms")


def plan_summary(plan) -> dict:
    """The summary.json form of a plan: speeds_kmh, exposure_a8, trips_per_day and the rest.

    Parameters
    ----------
    plan : SpeedPlan or OptimalSpeedPlan
        An optimised plan also carries its ``certificate``.
    """
    d = to_jsonable(plan)
    out = {"speeds_kmh": d["speeds_kmh"], "exposure_a8": d["exposure_a8"],
           "trips_per_day": d["trips_per_day"]}
    out.update({k: d[k] for k in _PLAN_EXTRAS})
    if isinstance(plan, OptimalSpeedPlan):
        out["certificate"] = d["certificate"]
    return out


def _natural_frequencies_table(study):
    import pandas as pd

    rows = []
    for corner in CORNERS:
        nf, md = study.natural_frequencies[corner], study.modes[corner]
        row = {"corner": corner, "bounce_hz": nf["bounce_hz"], "hop_hz": nf["hop_hz"]}
        for mode in ("bounce", "hop"):
            for key in ("natural_hz", "damped_hz", "damping_ratio"):
                row[f"{mode}_mode_{key}"] = md[mode][key]
        rows.append(row)
    return pd.DataFrame(rows)


def _speed_plans_table(study):
    import pandas as pd

    rows = []
    for label, plan in study.all_plans().items():
        p = plan_summary(plan)
        for seg in study.route.names:
            rows.append({"plan": label, "segment": seg,
                         "speed_kmh": p["speeds_kmh"][seg],
                         "weighted_rms": p["segment_weighted_rms"][seg],
                         "hours_per_day": p["segment_hours"][seg],
                         "tyre_force_ratio": p["segment_tyre_force_ratio"][seg],
                         "travel_rms": p["segment_travel_rms"][seg],
                         "plan_exposure_a8": p["exposure_a8"],
                         "plan_trips_per_day": p["trips_per_day"],
                         "plan_vdv_estimate": p["vdv_estimate"]})
    return pd.DataFrame(rows)


def _codesign_table(study):
    import pandas as pd

    rows = []
    for label, d in study.codesign_designs().items():
        row = {"design": label, "spring_stiffness": d["spring_stiffness"],
               "damping": d["damping"], "trips_per_day": d["trips_per_day"],
               "exposure_a8": d["exposure_a8"]}
        row.update({f"speed_{k}_kmh": v for k, v in d["speeds_kmh"].items()})
        rows.append(row)
    return pd.DataFrame(rows)


#: column -> unit of the report's CSV tables (the commented unit row that
#: :func:`suspopt.read_table` reads back; :mod:`suspopt.io.tables`).  A column not named
#: here takes its unit from its suffix (:func:`column_unit`); "" is a name or a flag.
COLUMN_UNITS = {
    "bounce_hz": "Hz", "hop_hz": "Hz", "bounce_mode_natural_hz": "Hz",
    "bounce_mode_damped_hz": "Hz", "bounce_mode_damping_ratio": "-",
    "hop_mode_natural_hz": "Hz", "hop_mode_damped_hz": "Hz", "hop_mode_damping_ratio": "-",
    "sprung_mass": "kg", "unsprung_mass": "kg", "spring_stiffness": "N/m",
    "damping": "Ns/m", "tyre_stiffness": "N/m", "tyre_damping": "Ns/m",
    "comfort_damping_grid": "Ns/m", "grip_damping_grid": "Ns/m", "mean_damping_grid": "Ns/m",
    "comfort_damping_continuous": "Ns/m", "grip_damping_continuous": "Ns/m",
    "sprung_accel_rms": "m/s^2", "tyre_force_rms": "N", "travel_rms": "m", "arc_length": "-",
    "weighted_rms": "m/s^2", "hours_per_day": "h", "tyre_force_ratio": "-",
    "plan_exposure_a8": "m/s^2", "plan_trips_per_day": "1/day",
    "plan_vdv_estimate": "m/s^1.75", "trips_per_day": "1/day", "exposure_a8": "m/s^2",
    "symmetric_hz": "Hz", "notch_hz": "Hz", "gain": "output unit/m", "depth_db": "dB",
    "seat_a_wz": "m/s^2", "seat_a_wx": "m/s^2", "plan_seat_A_z8": "m/s^2",
    "plan_seat_1.4A_x8": "m/s^2", "plan_seat_A8": "m/s^2", "front_spring_stiffness": "N/m",
    "rear_spring_stiffness": "N/m", "front_ride_hz": "Hz", "rear_ride_hz": "Hz",
    "ratio_rear_to_front": "-", "pitch_accel_rms": "rad/s^2", "seat_value": "m/s^2",
    "limit_value": "see unit", "band_value": "see unit", "whole_axis_value": "see unit",
    "margin": "see unit", "tail_share_of_margin": "-", "whole_axis_excess_pct": "%",
}
#: The continuous optima's columns are dampings named after their objective.
_OPTIMA_UNITS = {"sprung_accel": "Ns/m", "tyre_force": "Ns/m"}


def column_unit(name: str) -> str:
    """The unit of a report table's column: :data:`COLUMN_UNITS`, else from its suffix
    (``_kmh`` km/h, ``_hz`` Hz, ``_weighted_rms`` m/s^2), else "" (a name or a flag)."""
    if name in COLUMN_UNITS:
        return COLUMN_UNITS[name]
    for suffix, unit in (("_kmh", "km/h"), ("_hz", "Hz"), ("_weighted_rms", "m/s^2")):
        if name.endswith(suffix):
            return unit
    return ""


def with_units(name: str, df):
    """``df`` with ``attrs["units"]`` (column -> unit) for every column that has one."""
    df = df.copy()
    units = {c: column_unit(c) for c in df.columns}
    if name == "optimal_damping_continuous":
        units.update(_OPTIMA_UNITS)
    df.attrs["units"] = {c: u for c, u in units.items() if u}
    return df


def study_tables(study) -> dict:
    """name -> pandas DataFrame, the names of :data:`TABLE_NAMES` in that order (less the
    co-design and the half car's plans where the route has none:
    :func:`~.model_section.half_car_tables`)."""
    import pandas as pd

    grid = study.grid_cloud()
    grid["travel_rms"] = study.grid_rms["travel"].ravel()
    curves = {"speed_kmh": study.speed_kmh}
    curves.update({f"{k}_weighted_rms": v for k, v in study.speed_curves.items()})
    tables = {"natural_frequencies": _natural_frequencies_table(study),
              "rms_vs_damping": grid,
              "optimal_damping": study.optimal_damping,
              "optimal_damping_continuous": study.continuous_optima,
              "pareto_front": study.pareto.to_frame(),
              "mean_optimal_points": study.mean_optimal_points,
              "weighted_rms_vs_speed": pd.DataFrame(curves),
              "speed_plans": _speed_plans_table(study),
              "codesign": _codesign_table(study),
              "band_tail": study.band_tail, **half_car_tables(study.half_car)}
    if not study.codesign:  # none on a route the co-design cannot plan (a note says so)
        del tables["codesign"]
    assert tuple(tables) == tuple(n for n in TABLE_NAMES if n in tables)
    return {name: with_units(name, df) for name, df in tables.items()}


def study_summary(study) -> dict:
    """The JSON summary of ``study`` (the content of ``summary.json`` less its file list)."""
    out = {
        "suspopt_version": __version__,
        "study": "suspopt reference study (report Tasks 1-3)",
        "natural_frequencies": to_jsonable(study.natural_frequencies),
        "modes": to_jsonable(study.modes),
        "task2": {"road": {"severity": float(TASK2_ROAD.severity),
                           "waviness": float(TASK2_ROAD.waviness)},
                  "speed_kmh": TASK2_SPEED_KMH, "corner": "front",
                  "rms": to_jsonable(study.task2_rms),
                  "rms_report_grid": to_jsonable(study.task2_rms_report_grid)},
        "optimal_damping": to_jsonable(study.optimal_damping),
        "reference_plan": plan_summary(study.reference_plan),
        "hand_plans": {k: plan_summary(v) for k, v in study.plans.items() if k != AT_LIMIT},
        "optimised_plan": plan_summary(study.optimised_plan),
        "exposure_limit": EXPOSURE_LIMIT_VALUE,
        "optimal_damping_continuous": to_jsonable(study.continuous_optima),
        "optimised_plan_vdv": {"vdv_limit": VDV_LIMIT_VALUE, **plan_summary(study.vdv_plan)},
        "pareto": {"n_points": int(len(study.pareto.to_frame())),
                   "knee": to_jsonable(study.pareto_knee),
                   "mean_optimal_points": to_jsonable(study.mean_optimal_points)},
    }
    designs = study.codesign_designs()  # null where the route has none (a note says why)
    out["codesign"] = designs.get(CODESIGN_FREE)
    out["codesign_travel_limited"] = designs.get(CODESIGN_TRAVEL)
    if out["codesign_travel_limited"] is not None:
        out["codesign_travel_limited"]["travel_rms_limit"] = study.codesign_travel_limit
    out["notes"] = list(study.notes)
    out["band_tail"] = band_summary(study)
    out["half_car"] = half_car_summary(study.half_car)
    return out


def band_summary(study) -> dict:
    """summary.json's ``band_tail``: the band of every rms and what the whole axis adds.

    ``band_hz`` is the band [Hz] of every rms of the report; ``rows`` the table
    :func:`suspopt.report.band.band_tail` (NaN as null); ``tyre_plan`` the plan
    optimised under the A(8) limit value and the tyre-force ratio
    ``tyre_force_ratio_limit`` (null where none meets it).
    """
    return {"band_hz": list(study.band), "whole_axis": "FrequencyGrid.default(0, math.inf)",
            "tyre_force_ratio_limit": TYRE_RATIO_LIMIT,
            "tyre_plan": None if study.tyre_plan is None else plan_summary(study.tyre_plan),
            "rows": to_jsonable(study.band_tail)}
