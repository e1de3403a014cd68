"""The report's Task 2 damping study and the default design box: defined once.

Source: MMF062 Design Task 3 report, Task 2 (Figs. 7-9, Table 2, Eq. 26) and
``shared/reference/reference-data.md``: damping 1000:100:9000 Ns/m (81
values), front spring stiffness [0.5, 0.75, 1, 1.25, 1.5, 2] x 30 800 N/m, a
road of severity 10e-6 and waviness 2.5, 80 km/h.
"""

from __future__ import annotations

import numpy as np

from ..errors import SuspoptError

__all__ = ["TASK2_STIFFNESS_FACTORS", "TASK2_DAMPING", "TASK2_DAMPING_BOUNDS",
           "TASK2_SEVERITY", "TASK2_WAVINESS", "TASK2_SPEED_KMH", "default_design_box",
           "study_interval", "study_box"]

#: Multiples of the car's front spring stiffness studied in Task 2 [-].
TASK2_STIFFNESS_FACTORS = (0.5, 0.75, 1.0, 1.25, 1.5, 2.0)
#: The report's damping grid, 1000:100:9000 [Ns/m].
TASK2_DAMPING = np.linspace(1000.0, 9000.0, 81)
#: Its range [Ns/m].
TASK2_DAMPING_BOUNDS = (1000.0, 9000.0)
#: Task 2 road: severity Phi (road.PowerLawRoad units) and waviness w [-].
TASK2_SEVERITY = 10e-6
TASK2_WAVINESS = 2.5
#: Task 2 speed [km/h].
TASK2_SPEED_KMH = 80.0


def default_design_box(spring_stiffness: float) -> dict[str, tuple[float, float]]:
    """The study's design box around a corner's spring stiffness c_s0 [N/m].

    ``spring_stiffness`` in [0.5, 2] x c_s0 [N/m] (Task 2's stiffness range) and
    ``damping`` in [1000, 9000] Ns/m (Task 2's damping range).
    """
    c0 = float(spring_stiffness)
    return {"spring_stiffness": (TASK2_STIFFNESS_FACTORS[0] * c0, TASK2_STIFFNESS_FACTORS[-1] * c0),
            "damping": TASK2_DAMPING_BOUNDS}


def study_interval(model, field: str) -> tuple[float, float]:
    """The study's interval of one field of any model, by its unit: a stiffness [N/m]
    0.5-2 x the model's (one) value (Task 2's stiffness range), a damping [Ns/m] the
    report's 1000-9000 Ns/m; SuspoptError for another unit."""
    unit = model.fields[field].unit
    if unit == "N/m":
        value = np.asarray(getattr(model, field), dtype=np.float64)
        if value.size != 1:
            raise SuspoptError(f"{field} has {value.size} values; the study's interval is "
                               "0.5-2 x one value: give bounds")
        c0 = float(value.reshape(-1)[0])
        return (TASK2_STIFFNESS_FACTORS[0] * c0, TASK2_STIFFNESS_FACTORS[-1] * c0)
    if unit in ("Ns/m", "N s/m"):
        return TASK2_DAMPING_BOUNDS
    raise SuspoptError(f"{field} [{unit}] has no study interval (a stiffness or a damping "
                       "has): give bounds")


def study_box(model, fields) -> dict[str, tuple[float, float]]:
    """The study's box over ``fields`` of any model (:func:`study_interval` each); e.g. an
    axle's ``("front_spring_stiffness", "front_damping")`` of a half or full car."""
    return {f: study_interval(model, f) for f in fields}
