"""Routes, speed plans and the daily whole-body vibration exposure they cause.

A :class:`Route` is a list of :class:`Segment` (length, road, speed limit) driven back
and forth for ``driving_hours`` a day (:mod:`.route`); :func:`evaluate_speeds` gives a
plan's exposure A(8) (ISO 2631-1 Annex B), eVDV and per-segment responses
(:mod:`.evaluation`); :func:`optimise_speeds` finds the plan with the most trips under
A(8), eVDV and per-segment limits (:mod:`.limits`; a convex program solved by its exact
dual on power-law roads with w >= 2, :mod:`.duals`, :mod:`.convex`, :mod:`.whole`;
multi-start SLSQP with JAX gradients otherwise, :mod:`.general`), and :func:`codesign`
the spring and damper that, with their own optimal plan, give the most trips
(:mod:`.codesign`).
"""

from ..roads.psd import road_from_dict
from ..units import KMH
from .codesign import CodesignResult, codesign
from .evaluation import SpeedPlan, evaluate_speeds, segment_responses
from .limits import Limits
from .optimise import OptimalSpeedPlan, optimise_speeds
from .route import Route, Segment, reference_route

__all__ = ["Segment", "Route", "reference_route", "evaluate_speeds", "SpeedPlan",
           "road_from_dict", "optimise_speeds", "OptimalSpeedPlan", "codesign",
           "CodesignResult", "Limits", "segment_responses", "KMH"]
