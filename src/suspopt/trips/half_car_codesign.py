"""Co-design of a half car: front and rear springs and dampers (4-D), and the seat (6-D),
with the certified speed plan at the seat (issue 10): :mod:`.design_search` with the half
car's :class:`~.plan.PlanSpec` (its box :func:`~.half_car_plan.default_half_car_box`)."""

from __future__ import annotations

from .design_search import MAX_SCAN_DESIGNS, DesignSearchResult, codesign_spec
from .half_car_plan import (
    SEAT_DESIGN_FIELDS,
    SUSPENSION_FIELDS,
    default_half_car_box,
    half_car_spec,
)
from .limits import Limits

__all__ = ["HalfCarCodesignResult", "codesign_half_car", "default_half_car_box",
           "SUSPENSION_FIELDS", "SEAT_DESIGN_FIELDS", "MAX_SCAN_DESIGNS"]

#: The one design-search result under issue 10's name.
HalfCarCodesignResult = DesignSearchResult


def codesign_half_car(hc, route, limits: Limits, bounds=None, scan_points=3, samples=32,
                      seed=0, min_step=1.0 / 64, starts=2) -> DesignSearchResult:
    """Front/rear springs and dampers (and seat) that, with their certified plan at the
    seat, give the most trips per day (:func:`~.design_search.codesign_spec`; ``bounds``
    of :data:`SUSPENSION_FIELDS` and, for a compliant seat, :data:`SEAT_DESIGN_FIELDS`;
    default :func:`default_half_car_box`)."""
    half_car_spec(hc)  # one HalfCar design, else the error
    return codesign_spec(hc, route, limits, bounds, scan_points, samples, seed, min_step,
                         starts)
