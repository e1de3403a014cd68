"""The reference study's definition and its result, :class:`Study` (no computation, no I/O).

The study is the reference report's three tasks done on any car and route
(see :mod:`suspopt.report`).  The only numbers written here are its
definition: the Task 2 road, speed and design grid (from
:mod:`suspopt.optimise.reference_study`) and the speeds the report chose by hand in
its Tables 4 and 5.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ..models.vehicle import Vehicle
from ..optimise.reference_study import (
    TASK2_DAMPING,
    TASK2_SEVERITY,
    TASK2_SPEED_KMH,
    TASK2_STIFFNESS_FACTORS,
    TASK2_WAVINESS,
)
from ..roads.psd import PowerLawRoad
from ..trips import Route

__all__ = ["Study", "TASK2_ROAD", "TASK2_SPEED_KMH", "TASK2_STIFFNESS_FACTORS", "TASK2_DAMPING",
           "HAND_PLANS", "HAND_PLAN_TEXT", "AT_LIMIT", "OPTIMISED", "OPTIMISED_VDV",
           "CODESIGN_OWN", "CODESIGN_FREE", "CODESIGN_TRAVEL", "TF_OUTPUTS", "CORNERS",
           "OPTIMISED_TYRE", "TYRE_RATIO_LIMIT"]

#: The report's Task 2 road (Phi = 10e-6, w = 2.5; report Task 2, Eq. 25).
TASK2_ROAD = PowerLawRoad(severity=TASK2_SEVERITY, waviness=TASK2_WAVINESS)
#: The speeds [km/h] the report chose by hand (its inputs, not its results).
HAND_PLANS = {
    "report Table 4": {"smooth": 110.0, "rough": 101.0, "very_rough": 8.9},
    "report Table 5": {"smooth": 110.0, "rough": 110.0, "very_rough": 14.5},
}
#: How the page names each hand plan.
HAND_PLAN_TEXT = {
    "report Table 4": "the report's Table 4 (every segment's a_w below 1.15 m/s², by hand)",
    "report Table 5": "the report's Table 5 (most trips found by hand)",
}
#: Label of the plan with every segment at its speed limit (the report's Table 3).
AT_LIMIT = "all at the limit"
#: Labels of the optimised plans and of the co-designs.
OPTIMISED = "optimised"
OPTIMISED_VDV = "optimised + VDV"
CODESIGN_OWN = "own suspension"
CODESIGN_FREE = "co-design"
CODESIGN_TRAVEL = "travel-limited co-design"
#: The road-holding limit of the band table's extra plan: rms dynamic tyre force / static
#: wheel load on every segment [-] (issue 9: in the band it admits more over the whole axis).
TYRE_RATIO_LIMIT = 0.3
#: Label of the plan optimised under the A(8) limit value and :data:`TYRE_RATIO_LIMIT`.
OPTIMISED_TYRE = f"optimised + tyre ratio {TYRE_RATIO_LIMIT:g}"
#: Outputs of the transfer-function figures (report Figs. 3-5) and the corners studied.
TF_OUTPUTS = ("sprung_accel", "travel", "tyre_force")
CORNERS = ("front", "rear")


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
    half_car: Any                     # HalfCarStudy (suspopt.report.half_car)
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
