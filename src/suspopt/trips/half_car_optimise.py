"""The half car's trip-maximising plan: :mod:`.decomposition` with the half car's
:class:`~.plan.PlanSpec` (:func:`~.half_car_plan.half_car_spec`; the names of issue 10).

The exposure is at the seat, A(8) = max(A_z(8), 1.4 A_x(8)) (EU 2002/44/EC Annex B), or at
the front body without a seat; the per-segment limits per axle; the method, certificate
and errors those of :func:`~.decomposition.optimise_spec`.
"""

from __future__ import annotations

from .decomposition import PlanSetup, certificate, dose_problem, fastest_feasible, optimise_spec
from .half_car_plan import OptimalHalfCarSpeedPlan, half_car_spec
from .limits import Limits

__all__ = ["optimise_half_car_speeds", "half_car_problem", "HalfCarSetup", "fastest_feasible"]

#: The daily limits as a Problem (issue 10's name of :func:`~.decomposition.dose_problem`).
half_car_problem = dose_problem


class HalfCarSetup(PlanSetup):
    """A half car on a route: :class:`~.decomposition.PlanSetup` of its spec."""

    def __init__(self, hc, route, limits: Limits, prove: bool = True):
        self.hc = hc
        super().__init__(half_car_spec(hc), route, limits, prove)


def optimise_half_car_speeds(hc, route, limits: Limits,
                             whole_trips: bool = False) -> OptimalHalfCarSpeedPlan:
    """The half car's trip-maximising plan under ``limits`` (the arguments of
    :func:`suspopt.optimise_speeds`).  Raises InfeasibleError when no plan meets them."""
    return optimise_spec(half_car_spec(hc), route, limits, whole_trips)


def _certificate(res, hours, trips, extra):
    """:func:`~.decomposition.certificate` with issue 10's ``axes`` count (z, then x)."""
    extra = dict(extra)
    if isinstance(extra.get("axes"), int):
        extra["axes"] = ["z", "x"][:extra["axes"]]
    extra.setdefault("who", "the half car")
    extra.setdefault("method_axes", "the seat's axes")
    return certificate(res, hours, trips, extra)
