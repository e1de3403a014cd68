"""The limits a speed plan (or a co-design) is solved under: one frozen value, validated once.

* ``exposure_limit``: daily exposure A(8) [m/s^2] (ISO 2631-1 Annex B; EU 2002/44/EC
  exposure limit value 1.15, action value 0.5);
* ``vdv_limit``: the day's estimated vibration dose value eVDV [m/s^1.75] (ISO 2631-1
  6.3.2 / BS 6841; EU 2002/44/EC limit value 21, action value 9.1);
* per segment: ``segment_rms_limit`` (Wk-weighted rms sprung acceleration [m/s^2]),
  ``tyre_force_ratio_limit`` (rms dynamic tyre force / static wheel load (m_s + m_u) g
  [-]) and ``travel_rms_limit`` (rms suspension travel [m]).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..errors import SuspoptError, check_positive
from ..metrics.iso2631 import REFERENCE_DURATION_HOURS

__all__ = ["Limits", "LIMIT_UNITS", "LIMIT_RANGES", "PER_SEGMENT_LIMITS", "safe_power"]

#: Unit of each limit.
LIMIT_UNITS = {"exposure_limit": "m/s^2", "segment_rms_limit": "m/s^2",
               "tyre_force_ratio_limit": "-", "travel_rms_limit": "m", "vdv_limit": "m/s^1.75"}

#: Per-segment limits: (limit name, model output it bounds, SpeedPlan attribute).
PER_SEGMENT_LIMITS = (
    ("segment_rms_limit", "sprung_accel", "segment_weighted_rms"),
    ("tyre_force_ratio_limit", "tyre_force", "segment_tyre_force_ratio"),
    ("travel_rms_limit", "travel", "segment_travel_rms"),
)


#: Plausible range [lo, hi] of each limit (units as LIMIT_UNITS), with why:
#:
#: * A(8) and a segment's Wk-weighted rms [m/s^2]: from 0.01, below the perception
#:   threshold of Wk-weighted vertical vibration (about 0.015 m/s^2, ISO 2631-1:1997
#:   Annex C.3), to 10, far above the health guidance caution zone of ISO 2631-1 Annex B
#:   (Figure B.1: about 3-6 m/s^2 for 10 minutes) and the EU limit value 1.15;
#: * the day's eVDV [m/s^1.75]: from 0.1 (1.4 x 0.01 m/s^2 for one hour) to 250 (1.4 x
#:   10 m/s^2 for 24 hours; the EU limit value is 21, ISO 2631-1 Annex B's zone 8.5-17);
#: * rms dynamic tyre force / static wheel load [-]: from 0.001 to 1 (at a ratio of 1 a
#:   Gaussian tyre force leaves the road 16 % of the time: no linear model holds);
#: * rms suspension travel [m]: from 0.1 mm to 1 m (cars have 0.15-0.3 m of travel in
#:   all; Gillespie 1992, ch. 5).
#:
#: Beyond them the caps (L^2, V^4) under- or overflow (a limit of 1e-200 ended in
#: ZeroDivisionError; issue 16, section 5.5) and no plan means anything.
LIMIT_RANGES = {"exposure_limit": (0.01, 10.0), "segment_rms_limit": (0.01, 10.0),
                "vdv_limit": (0.1, 250.0), "tyre_force_ratio_limit": (1e-3, 1.0),
                "travel_rms_limit": (1e-4, 1.0)}
_WHY = {"exposure_limit": "below 0.01 no one perceives the vibration (ISO 2631-1 Annex C); "
                          "the EU limit value is 1.15",
        "segment_rms_limit": "below 0.01 no one perceives the vibration (ISO 2631-1 Annex C)",
        "vdv_limit": "the EU limit value is 21; 250 is 10 m/s^2 for 24 h",
        "tyre_force_ratio_limit": "at a ratio of 1 the tyre leaves the road 16 % of the time",
        "travel_rms_limit": "a car has 0.15-0.3 m of suspension travel in all"}


def safe_power(x: float, n: int) -> float:
    """x ** n for a float x >= 0, inf where it overflows (Python floats raise instead)."""
    try:
        return x ** n
    except OverflowError:
        return math.inf


def _check(name: str, value, required: bool):
    unit = LIMIT_UNITS[name]
    if value is None:
        if required:
            raise SuspoptError(f"{name} = None is not allowed; it must be > 0 [{unit}]")
        return None
    if isinstance(value, bool | np.bool_) or isinstance(value, str):
        raise SuspoptError(f"{name} = {value!r} is not a number; it must be > 0 [{unit}]")
    if np.ndim(value) != 0:
        raise SuspoptError(f"{name} must be one number > 0 [{unit}], got an array of shape "
                           f"{np.shape(value)}")
    check_positive(name, value, f" [{unit}]")
    v = float(value)
    lo, hi = LIMIT_RANGES[name]
    if not lo <= v <= hi:
        raise SuspoptError(f"{name} = {v!r} {unit} is outside the plausible range [{lo:g}, "
                           f"{hi:g}] {unit} ({_WHY[name]})")
    return v


@dataclasses.dataclass(frozen=True)
class Limits:
    """The limits of a speed plan (None: not set); each a number > 0, validated here.

    Parameters
    ----------
    exposure_limit : float
        Daily exposure A(8) limit [m/s^2] (required; default 1.15, EU 2002/44/EC).
    segment_rms_limit : float, optional
        Wk-weighted rms sprung acceleration on every segment [m/s^2].
    tyre_force_ratio_limit : float, optional
        rms dynamic tyre force / static wheel load on every segment [-].
    travel_rms_limit : float, optional
        rms suspension travel on every segment [m].
    vdv_limit : float, optional
        The day's eVDV [m/s^1.75].

    Raises
    ------
    SuspoptError
        Naming the limit, for a value that is not one finite number inside its
        plausible range (:data:`LIMIT_RANGES`).
    """

    exposure_limit: float = 1.15
    segment_rms_limit: float | None = None
    tyre_force_ratio_limit: float | None = None
    travel_rms_limit: float | None = None
    vdv_limit: float | None = None

    def __post_init__(self):
        for f in dataclasses.fields(self):
            value = _check(f.name, getattr(self, f.name), required=f.name == "exposure_limit")
            object.__setattr__(self, f.name, value)

    def to_dict(self) -> dict:
        """``{limit name: value or None}`` in a fixed order (JSON-ready)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    @property
    def exposure_cap(self) -> float:
        """K = 8 h L^2 [m^2/s^4 h]: A(8) <= L is sum a_i^2 T_i <= K (inf where it overflows)."""
        return REFERENCE_DURATION_HOURS * safe_power(self.exposure_limit, 2)

    @property
    def vdv_cap(self) -> float | None:
        """V^4 [m^4/s^7] of the VDV limit (None when not set; inf where it overflows)."""
        return None if self.vdv_limit is None else safe_power(self.vdv_limit, 4)

    def per_segment(self) -> list[tuple[str, str, float]]:
        """The per-segment limits set: [(name, model output, value)]."""
        return [(name, key, getattr(self, name)) for name, key, _attr in PER_SEGMENT_LIMITS
                if getattr(self, name) is not None]

    def mean_square_caps(self, load: float) -> dict:
        """Per-output mean-square caps ``{output: (limit name, cap)}`` of the per-segment limits.

        The tyre-force ratio r becomes (r F_static)^2 [N^2], with ``load`` the static
        wheel load F_static [N]; the others their square.
        """
        return {key: (name, safe_power(value * load, 2) if key == "tyre_force"
                      else safe_power(value, 2))
                for name, key, value in self.per_segment()}
