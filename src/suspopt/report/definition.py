"""The reference study's definition (no computation, no I/O): its roads, speeds, grids and labels.

The study is the reference report's three tasks done on any car and route
(see :mod:`suspopt.report`).  The only numbers written here are its
definition: the Task 2 road, speed and design grid (from
:mod:`suspopt.optimise.reference_study`) and the speeds the report chose by hand in
its Tables 4 and 5.
"""

from __future__ import annotations

from ..optimise.reference_study import (
    TASK2_DAMPING,
    TASK2_SEVERITY,
    TASK2_SPEED_KMH,
    TASK2_STIFFNESS_FACTORS,
    TASK2_WAVINESS,
)
from ..roads.psd import PowerLawRoad

__all__ = ["TASK2_ROAD", "TASK2_SPEED_KMH", "TASK2_STIFFNESS_FACTORS", "TASK2_DAMPING",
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
