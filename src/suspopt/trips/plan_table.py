"""A speed plan as a table: one row per segment, with units (issue 19, section 4).

``plan.to_frame()`` of every plan type (:class:`~.evaluation.SpeedPlan`,
:class:`~.plan.OptimalSpeedPlan` of every model) is
:func:`plan_frame` of the plan.  Each row is a segment, in route order::

    segment           name                                                        [-]
    speed_kmh         v_i                                                         [km/h]
    length_km         D_i = v_i T_i / N                                           [km]
    hours             T_i = N D_i / v_i, time on the segment per day              [h]
    trip_time_share   T_i / sum_j T_j, the segment's share of each trip's time    [-]
    weighted_rms_<a>  a_w,a,i on exposure axis a (z; and x = 1.4 a_wx at a half
                      car's seat)                                                 [m/s^2]
    weighted_rms      the plan's per-segment exposure rms (max over the axes)     [m/s^2]
    dose_<a>          a_w,a,i^2 T_i / 8 h, the segment's part of A_a(8)^2         [m^2/s^4]
    dose_share        dose_<b>_i / sum_j dose_<b>_j on the axis b that gives A(8) [-]
    tyre_force_ratio  rms dynamic tyre force / static wheel load (larger axle)    [-]
    travel_rms        rms suspension travel (larger axle)                         [m]
    <axle>_tyre_force_ratio, <axle>_travel_rms   per axle, for a half car

(A(8) = sqrt(sum_i a_w,i^2 T_i / 8 h), ISO 2631-1 Annex B / EU 2002/44/EC, as the plan
computes it.)  So ``hours`` sums to ``trips_per_day * trip_hours``, ``sqrt(sum dose_<a>)``
is the axis's A(8) and ``dose_share`` sums to 1 (tests/test_plan_tables.py).  The plan's
totals are kept in ``df.attrs["plan"]`` (``trips_per_day``, ``trip_hours``,
``exposure_a8``, ``binding_axis``, ``vdv_estimate``) and the units in
``df.attrs["units"]``.  Nothing here depends on the model type: the half car's
per-axis and per-axle fields are read when the plan has them.
"""

from __future__ import annotations

import numpy as np

from ..metrics.iso2631 import REFERENCE_DURATION_HOURS

__all__ = ["plan_frame", "PLAN_TABLE_UNITS", "plan_rows", "column_unit"]

#: Unit of each column a plan table may have.
PLAN_TABLE_UNITS = {
    "segment": "-", "speed_kmh": "km/h", "length_km": "km", "hours": "h",
    "trip_time_share": "-", "weighted_rms_z": "m/s^2", "weighted_rms_x": "m/s^2",
    "weighted_rms": "m/s^2", "dose_z": "m^2/s^4", "dose_x": "m^2/s^4", "dose_share": "-",
    "tyre_force_ratio": "-", "travel_rms": "m",
    "front_tyre_force_ratio": "-", "rear_tyre_force_ratio": "-",
    "front_travel_rms": "m", "rear_travel_rms": "m",
}


def column_unit(column: str) -> str:
    """The unit of a plan-table column: :data:`PLAN_TABLE_UNITS`, or by its suffix for the
    per-axis (``weighted_rms_<axis>``, ``dose_<axis>``) and per-axle or per-output
    (``<name>_tyre_force_ratio``, ``<name>_travel_rms``) columns of any model."""
    if column in PLAN_TABLE_UNITS:
        return PLAN_TABLE_UNITS[column]
    for prefix_or_suffix, unit in (("weighted_rms_", "m/s^2"), ("dose_", "m^2/s^4")):
        if column.startswith(prefix_or_suffix):
            return unit
    return "-" if column.endswith("_tyre_force_ratio") else "m"


def _axis_rms(plan, names) -> dict:
    """{axis: array of a_w per segment}: the plan's per-axis rms, else its one z axis."""
    per_axis = getattr(plan, "segment_axis_rms", None)
    if not per_axis:
        return {"z": np.array([plan.segment_weighted_rms[n] for n in names], dtype=float)}
    return {a: np.array([v[n] for n in names], dtype=float) for a, v in per_axis.items()}


def plan_rows(plan) -> dict:
    """The columns of :func:`plan_frame` as numpy arrays (``segment`` a list), in order."""
    names = list(plan.speeds_kmh)
    v = np.array([plan.speeds_kmh[n] for n in names], dtype=float)
    hours = np.array([plan.segment_hours[n] for n in names], dtype=float)
    total = hours.sum()
    cols = {"segment": names, "speed_kmh": v,
            "length_km": v * hours / plan.trips_per_day if plan.trips_per_day > 0
            else np.full(v.shape, np.nan),
            "hours": hours,
            "trip_time_share": hours / total if total > 0 else np.full(v.shape, np.nan)}
    axes = _axis_rms(plan, names)
    for a, aw in axes.items():
        cols[f"weighted_rms_{a}"] = aw
    cols["weighted_rms"] = np.array([plan.segment_weighted_rms[n] for n in names], dtype=float)
    doses = {a: aw ** 2 * hours / REFERENCE_DURATION_HOURS for a, aw in axes.items()}
    for a, d in doses.items():
        cols[f"dose_{a}"] = d
    binding = _binding_axis(plan, doses)
    dose_total = doses[binding].sum()
    cols["dose_share"] = doses[binding] / dose_total if dose_total > 0 else \
        np.full(v.shape, np.nan)
    for col, per in (("tyre_force_ratio", plan.segment_tyre_force_ratio),
                     ("travel_rms", plan.segment_travel_rms)):
        if per is not None:  # None: the model has no such output
            cols[col] = np.array([per[n] for n in names], dtype=float)
    for key, col in (("segment_axle_tyre_force_ratio", "tyre_force_ratio"),
                     ("segment_axle_travel_rms", "travel_rms")):
        for axle, per in (getattr(plan, key, None) or {}).items():
            cols[f"{axle}_{col}"] = np.array([per[n] for n in names], dtype=float)
    return cols


def _binding_axis(plan, doses) -> str:
    axis = getattr(plan, "binding_axis", None)
    if axis in doses:
        return axis
    return max(doses, key=lambda a: doses[a].sum())


def plan_frame(plan):
    """The plan as a DataFrame, one row per segment (module notes).

    Parameters
    ----------
    plan : SpeedPlan or OptimalSpeedPlan
        Any plan of :func:`suspopt.evaluate_speeds` / :func:`suspopt.optimise_speeds`.

    Returns
    -------
    pandas.DataFrame
        Columns as in the module notes (the half car's per-axis ``_x`` and per-axle
        columns only for a plan that has them); ``attrs["units"]`` (column -> unit) and
        ``attrs["plan"]`` (the plan's totals).  Write it with
        :func:`suspopt.write_table` (units in the file) or ``suspopt trips --out``.
    """
    import pandas as pd

    cols = plan_rows(plan)
    df = pd.DataFrame(cols)
    df.attrs["units"] = {c: column_unit(c) for c in df.columns}
    axes = sorted(c[len("dose_"):] for c in cols if c.startswith("dose_") and c != "dose_share")
    df.attrs["plan"] = {
        "trips_per_day": float(plan.trips_per_day), "trip_hours": float(plan.trip_hours),
        "exposure_a8": float(plan.exposure), "vdv_estimate": float(plan.vdv_estimate),
        "binding_axis": _binding_axis(plan, {a: cols[f"dose_{a}"] for a in axes})}
    return df
