"""The reference study's result, :class:`Study` (no computation, no I/O).

The study's definition (roads, speeds, grids, labels) is :mod:`.definition`; its names
are re-exported here.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ..models.vehicle import Vehicle
from ..trips import Route
from .definition import (
    AT_LIMIT,
    CODESIGN_FREE,
    CODESIGN_OWN,
    CODESIGN_TRAVEL,
    CORNERS,
    HAND_PLAN_TEXT,
    HAND_PLANS,
    OPTIMISED,
    OPTIMISED_TYRE,
    OPTIMISED_VDV,
    TASK2_DAMPING,
    TASK2_ROAD,
    TASK2_SPEED_KMH,
    TASK2_STIFFNESS_FACTORS,
    TF_OUTPUTS,
    TYRE_RATIO_LIMIT,
)

__all__ = ["Study", "TASK2_ROAD", "TASK2_SPEED_KMH", "TASK2_STIFFNESS_FACTORS", "TASK2_DAMPING",
           "HAND_PLANS", "HAND_PLAN_TEXT", "AT_LIMIT", "OPTIMISED", "OPTIMISED_VDV",
           "CODESIGN_OWN", "CODESIGN_FREE", "CODESIGN_TRAVEL", "TF_OUTPUTS", "CORNERS",
           "OPTIMISED_TYRE", "TYRE_RATIO_LIMIT"]


@dataclasses.dataclass
class Study:
    """Every result of the reference study (no I/O; see :func:`suspopt.report.write_report`).

    Attributes are plain arrays, DataFrames and result objects; :meth:`figures`
    draws them with :mod:`suspopt.plots.figures`, :meth:`tables` returns the CSV tables,
    :meth:`summary` the JSON summary.
    """

    vehicle: Vehicle
    route: Route
    natural_frequencies: dict
    modes: dict
    tf_f_hz: np.ndarray
    transfer_functions: dict          # output -> {corner: complex array}
    psd_f_hz: np.ndarray
    psds: dict                        # output -> PSD array [unit^2/(rad/s)]
    task2_rms: dict                   # output -> rms, accurate default rule
    task2_rms_report_grid: dict       # output -> rms, report's Riemann rule
    stiffness: np.ndarray             # (6,) [N/m]
    damping: np.ndarray               # (81,) [Ns/m]
    grid_rms: dict                    # output -> (6, 81), report's Riemann rule
    optimal_damping: Any              # DataFrame (Table 2 + continuous optima)
    continuous_optima: Any            # DataFrame over a fine stiffness axis
    pareto: Any                       # ParetoFront
    pareto_knee: Any                  # its knee (a pandas Series)
    mean_optimal_points: Any          # DataFrame of the report's mean-optimal designs
    reference_point: dict             # the car's own front setting
    speed_kmh: np.ndarray
    speed_curves: dict                # segment -> a_w(speed) [m/s^2]
    plans: dict                       # label -> SpeedPlan
    optimised_plan: Any               # OptimalSpeedPlan under the A(8) limit value
    vdv_plan: Any                     # OptimalSpeedPlan under A(8) and the VDV limit value
    codesign: dict                    # {label: CodesignResult}; {} where the route has a
    #                                   road the co-design cannot plan (a note says so)
    codesign_travel_limit: Any        # [m] of the travel-limited co-design, or None
    band: tuple                       # (f_min, f_max) [Hz] of every rms (the default rule)
    tyre_plan: Any                    # OptimalSpeedPlan under A(8) and TYRE_RATIO_LIMIT, or None
    band_tail: Any                    # DataFrame: limited quantities in the band / whole axis
    half_car: Any                     # HalfCarStudy (suspopt.report.model_section)
    notes: list = dataclasses.field(default_factory=list)
    roll: Any = None                  # RollStudy (suspopt.report.roll), the full car's section

    # -- derived views ---------------------------------------------------------------------
    @property
    def reference_plan(self):
        """The plan with every segment at its speed limit."""
        return self.plans[AT_LIMIT]

    def figures(self) -> dict:
        """name -> matplotlib Figure, in report order (drawn by :mod:`suspopt.plots.figures`)."""
        from .figures import study_figures

        return study_figures(self)

    def tables(self) -> dict:
        """name -> pandas DataFrame (written as CSV by :func:`suspopt.report.write_report`)."""
        from .tables import study_tables

        return study_tables(self)

    def summary(self) -> dict:
        """The JSON summary (see ``summary.json``)."""
        from .tables import study_summary

        return study_summary(self)

    def grid_cloud(self):
        """The Task 2 design grid as a DataFrame: stiffness, damping, rms acceleration, force."""
        import pandas as pd

        cs, ds = np.meshgrid(self.stiffness, self.damping, indexing="ij")
        return pd.DataFrame({"spring_stiffness": cs.ravel(), "damping": ds.ravel(),
                             "sprung_accel_rms": self.grid_rms["sprung_accel"].ravel(),
                             "tyre_force_rms": self.grid_rms["tyre_force"].ravel()})

    def all_plans(self) -> dict:
        """label -> plan: the evaluated plans, then the optimised ones."""
        return {**self.plans, OPTIMISED: self.optimised_plan, OPTIMISED_VDV: self.vdv_plan}

    def codesign_designs(self) -> dict:
        """label -> {spring_stiffness, damping, speeds_kmh, trips_per_day, exposure_a8, ...}.

        The car's own front suspension with its optimised speeds first, then each co-design.
        """
        from ..io.atomic import to_jsonable
        from .tables import plan_summary

        front = self.vehicle.front
        out = {CODESIGN_OWN: {"spring_stiffness": front.spring_stiffness,
                              "damping": front.damping, **plan_summary(self.optimised_plan)}}
        for label, cd in self.codesign.items():
            d = to_jsonable(cd)
            out[label] = {**d, "spring_stiffness": float(cd.spring_stiffness),
                          "damping": float(cd.damping),
                          "trips_per_day": float(cd.trips_per_day),
                          "exposure_a8": d["exposure_a8"],
                          "speeds_kmh": to_jsonable(cd.speeds_kmh)}
        return out
