"""Trip-maximising speed plans under whole-body-vibration limits: :func:`optimise_speeds`.

On power-law roads with every waviness w_i >= 2 the plan is the convex program of
:mod:`.duals` (exact dual, cvxpy cross-check; :mod:`.convex`, :mod:`.whole`), certified
by its duality gap; otherwise the non-convex path (:mod:`.general`).  Every plan is
re-evaluated by the model (:func:`~.evaluation.evaluate_speeds`) and checked against
the limits; ``success`` and the message come from that verification.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .._jax import x64
from .._progress import step_bar
from ..errors import InfeasibleError, SuspoptError
from ..models.vehicle import QuarterCar
from ..units import KMH
from .convex import GAP_TOLERANCE
from .convex_plan import is_convex_route, solve_convex
from .decomposition import optimise_spec
from .evaluation import OUTPUTS3, evaluate_speeds, segment_mean_squares
from .general import general_plan, general_speed_bounds
from .limits import Limits
from .plan import (
    VERIFY_TOLERANCE,
    OptimalSpeedPlan,
    SpeedPlan,
    has_corner_plans,
    has_plan_spec,
    plan_checks,
    plan_message,
    plan_spec,
)
from .route import Route

__all__ = ["OptimalSpeedPlan", "optimise_speeds", "plan_under", "plan_message",
           "is_convex_route", "power_coefficients", "power_speed_bounds", "VERIFY_TOLERANCE"]

def power_coefficients(qc, route, grid) -> dict:
    """Mean squares at 1 m/s per segment: {output: array (n_seg,) + qc batch shape}."""
    return segment_mean_squares(qc, route, 1.0, OUTPUTS3, grid)


def power_speed_bounds(route, coef, limits: Limits, load):
    """Highest admissible speed per segment [m/s] on power-law roads (array, batch ok).

    A per-segment rms ~ v^((w-1)/2) bounds the speed; raises InfeasibleError where a
    limit is not met at any speed (w <= 1 roads).
    """
    caps = limits.mean_square_caps(load)
    vmax = []
    for i, seg in enumerate(route.segments):
        e = float(seg.road.waviness) - 1.0
        v = np.full(np.shape(coef["sprung_accel"][i]), seg.speed_limit)
        for key, (name, cap) in caps.items():
            k = coef[key][i]
            if e > 0:
                v = np.minimum(v, (cap / k) ** (1.0 / e))
            else:
                # rms does not grow with speed: the limit holds at all speeds or at the
                # top speed only if at all (w < 1 would need a lower bound: not supported)
                best = np.sqrt(k * seg.speed_limit ** e) / (load if key == "tyre_force" else 1)
                if np.any(k * seg.speed_limit ** e > cap * (1 + 1e-12)):
                    raise InfeasibleError(
                        f"{name} = {getattr(limits, name):g} cannot be met on segment "
                        f"{seg.name!r}: its rms does not fall with speed (waviness {e + 1:g} "
                        f"<= 1); the lowest value any speed reaches is "
                        f"{float(np.min(best)):.4g}", best=float(np.min(best)))
                if e < 0:
                    raise SuspoptError(f"segment {seg.name!r}: waviness {e + 1:g} < 1 (rms "
                                       "falls with speed) is not supported with per-segment "
                                       "limits")
        vmax.append(v)
    return np.stack(vmax)


def _convex_plan(qc, route, limits: Limits, whole_trips, grid):
    lengths = np.array([s.length for s in route.segments])
    hours = route.driving_hours
    coef = power_coefficients(qc, route, grid)
    vmax = power_speed_bounds(route, coef, limits, float(qc.static_wheel_load))
    p = np.array([2.0 - float(s.road.waviness) for s in route.segments])
    with np.errstate(over="ignore"):
        c = coef["sprung_accel"] * (lengths / 3600.0) ** (1.0 - p)
    lo = lengths / vmax / 3600.0
    if not (np.all(np.isfinite(c)) and np.all(np.isfinite(lo)) and np.all(lo > 0)):
        raise SuspoptError("the route's doses or trip times are not representable in floating "
                           "point (a segment too long, too rough or a speed limit too low)")
    return solve_convex(c, p, lo, hours, limits, whole_trips)


@x64
def optimise_speeds(qc: QuarterCar, route: Route, exposure_limit: float = 1.15,
                    segment_rms_limit: float | None = None,
                    tyre_force_ratio_limit: float | None = None,
                    travel_rms_limit: float | None = None, whole_trips: bool = False,
                    grid=None, vdv_limit: float | None = None,
                    progress="auto") -> OptimalSpeedPlan:
    """The speed plan that maximises trips per day under whole-body-vibration limits.

    Maximises N = driving_hours / trip time subject to

    * A(8) = sqrt(sum_i a_wi^2 T_i / 8 h) <= ``exposure_limit`` (ISO 2631-1 Annex B;
      EU 2002/44/EC limit value 1.15 m/s^2), T_i the daily time on segment i;
    * optionally, on every segment: Wk-weighted rms sprung acceleration <=
      ``segment_rms_limit``; rms dynamic tyre force / static wheel load
      (m_s + m_u) g <= ``tyre_force_ratio_limit``; rms suspension travel <=
      ``travel_rms_limit``;
    * optionally, the day's estimated vibration dose value
      eVDV = (sum_i (1.4 a_wi)^4 T_i)^(1/4) <= ``vdv_limit``, T_i in seconds
      (BS 6841:1987; ISO 2631-1:1997 6.3.2; :func:`suspopt.metrics.iso2631.estimated_vdv`;
      EU 2002/44/EC limit value 21 m/s^1.75, action value 9.1);
    * each segment's speed limit.

    Parameters
    ----------
    qc : QuarterCar, HalfCar or LinearModel
        One design (scalar fields).
    route : Route
        The route (segments, driving hours).
    exposure_limit : float
        Daily exposure limit A(8) [m/s^2], > 0.
    segment_rms_limit : float, optional
        Weighted rms acceleration limit on each segment [m/s^2] (the report's Table 4).
    tyre_force_ratio_limit : float, optional
        rms dynamic tyre force / static wheel load limit [-] (road holding).
    travel_rms_limit : float, optional
        rms suspension travel limit [m].
    whole_trips : bool
        False (default): fractional trips driven over the whole driving day (the
        report's count).  True: the largest whole number N of trips that can be driven
        within ``driving_hours`` under the limits; the plan returned is the one that
        drives those N trips in the least time (the rest of the day is idle, with zero
        exposure; A(8) is still over 8 h).
    grid : FrequencyGrid, optional
        Quadrature rule (default accurate rule).
    vdv_limit : float, optional
        Limit on the day's eVDV [m/s^1.75], > 0 (EU 2002/44/EC VDV limit value 21,
        action value 9.1).  None (default): no VDV limit.
    progress : True, False or "auto"
        A tqdm bar on stderr counting the plan's steps (segment kinds, proofs, branch and
        bound nodes, SLSQP starts); "auto" (default) shows it once the plan has run for
        over a second and stderr is a terminal, and never under another bar (a
        co-design's, a batch's); :mod:`suspopt._progress`.

    Returns
    -------
    OptimalSpeedPlan
        Speeds [km/h], trips, A(8) and per-segment responses re-evaluated by the model
        (:func:`evaluate_speeds`), with ``success``, ``message`` and ``certificate``.
        A limit that the plan at the speed limits already meets gives that plan.

    Raises
    ------
    InfeasibleError
        When no plan meets the limits; ``.best`` is the lowest value reachable.  With
        fractional trips on roads whose rms falls as speed falls (waviness w > 1), A(8)
        and eVDV can be made as small as wanted by driving slowly (fewer trips), so only
        a per-segment limit on a w <= 1 road can be infeasible; with ``whole_trips`` at
        least one trip must fit in the driving day, and the lowest A(8) (or eVDV
        [m/s^1.75]) of one trip is reported.
    SuspoptError
        On bad input (naming the argument).

    Notes
    -----
    Every model but the quarter car (a :class:`~suspopt.models.half_car.HalfCar`, any
    :class:`~suspopt.models.linear.LinearModel` with exposure axes) is planned from its
    exposure axes: A(8) = max_c k_c A_c(8) (EU 2002/44/EC Annex B; ISO 2631-1 7.2) with
    every axis a daily limit, the per-segment limits on every tyre-force and travel output
    (SuspoptError for a limit whose output the model lacks); the plan has
    ``exposure_axes`` and ``binding_axis`` (the half car's exposure is at the seat: its
    :meth:`~suspopt.models.linear.LinearModel.plan_facts`, :mod:`.linear_plan`).  A model
    with one wheel input on power-law roads with every w_i >= 2 takes the quarter car's
    convex program below, each axis a constraint
    (:mod:`suspopt.trips.convex_plan`); otherwise the certificate is by Lagrangian dual
    decomposition with proven per-segment minima (:mod:`suspopt.trips.decomposition`).

    On power-law roads with every waviness w_i >= 2 the problem is convex (decisions:
    per-trip segment times tau_i = D_i / v_i; :mod:`suspopt.trips.duals`), solved
    exactly by its Lagrange dual and cross-checked by cvxpy; the certificate is global
    when its relative duality gap is finite and <= 1e-6 and the plan is verified.
    Otherwise (w < 2, or roads that are not power laws) SLSQP with JAX gradients is run
    from several starts and the certificate says ``global: False``.  With
    ``vdv_limit`` the convex program gains the constraint
    sum_i beta_i tau_i^q_i <= V^4 sum_i tau_i (q_i = 3 - 2 w_i); when it does not bind,
    the A(8)-only plan is returned unchanged.
    """
    if not isinstance(whole_trips, bool | np.bool_):
        raise SuspoptError(f"whole_trips = {whole_trips!r} must be True or False")
    with step_bar(progress, "speed plan"):
        return _optimise_speeds(qc, route, exposure_limit, segment_rms_limit,
                                tyre_force_ratio_limit, travel_rms_limit, whole_trips, grid,
                                vdv_limit)


def _optimise_speeds(qc, route, exposure_limit, segment_rms_limit, tyre_force_ratio_limit,
                     travel_rms_limit, whole_trips, grid, vdv_limit) -> OptimalSpeedPlan:
    if has_plan_spec(qc):
        spec = plan_spec(qc)
        if grid is not None:
            raise SuspoptError(f"grid is not used for {spec.who}'s plans (a fixed rule per "
                               "segment kind, :mod:`suspopt.trips.rule_response`); give "
                               "grid=None")
        limits = Limits(exposure_limit=exposure_limit, segment_rms_limit=segment_rms_limit,
                        tyre_force_ratio_limit=tyre_force_ratio_limit,
                        travel_rms_limit=travel_rms_limit, vdv_limit=vdv_limit)
        return optimise_spec(spec, route, limits, bool(whole_trips))
    if not has_corner_plans(qc) or qc.shape != ():
        raise SuspoptError("optimise_speeds needs one QuarterCar, HalfCar or LinearModel "
                           "with exposure axes (scalar fields)")
    if not isinstance(route, Route):
        raise SuspoptError(f"route must be a Route, got {type(route).__name__}")
    limits = Limits(exposure_limit=exposure_limit, segment_rms_limit=segment_rms_limit,
                    tyre_force_ratio_limit=tyre_force_ratio_limit,
                    travel_rms_limit=travel_rms_limit, vdv_limit=vdv_limit)
    return plan_under(qc, route, limits, bool(whole_trips), grid)


@x64
def plan_under(qc: QuarterCar, route: Route, limits: Limits, whole_trips: bool = False,
               grid=None) -> OptimalSpeedPlan:
    """:func:`optimise_speeds` with the limits as one :class:`~.limits.Limits` value."""
    if is_convex_route(route):
        tau, trips, cert = _convex_plan(qc, route, limits, whole_trips, grid)
    else:
        v_lo, v_hi = general_speed_bounds(qc, route, limits, float(qc.static_wheel_load), grid)
        tau, trips, cert = general_plan(qc, route, grid, v_lo, v_hi, limits, whole_trips)
    lengths = np.array([s.length for s in route.segments])
    speeds = lengths / (tau * 3600.0)
    vlim = np.array([s.speed_limit for s in route.segments])
    speeds_kmh = np.minimum(speeds, vlim) / KMH
    if not np.all(np.isfinite(speeds_kmh) & (speeds_kmh > 0)):
        raise SuspoptError("the optimal plan's speeds are not representable in floating point "
                           "(limits or route too extreme)")
    plan = evaluate_speeds(qc, route, speeds_kmh, grid=grid, trips_per_day=trips)
    checks = plan_checks(plan, limits)
    worst = max(v / lim - 1.0 for v, lim in checks.values())
    cert["verified"] = bool(worst <= VERIFY_TOLERANCE)
    cert["max_relative_limit_excess"] = float(worst)
    cert["plan"] = "fastest whole trips" if whole_trips else "fractional trips"
    gap = cert.get("relative_gap")
    if cert["global"] and gap is not None and not (math.isfinite(gap) and gap <= GAP_TOLERANCE):
        cert["global"] = False
        cert["not_global_because"] = f"relative duality gap {gap:.3g} exceeds {GAP_TOLERANCE:g}"
    if cert["global"] and not cert["verified"]:
        cert["global"] = False
    return OptimalSpeedPlan(**{f.name: getattr(plan, f.name)
                               for f in dataclasses.fields(SpeedPlan)},
                            success=cert["verified"],
                            message=plan_message(plan, limits, cert, checks),
                            certificate=cert, limits=limits.to_dict(),
                            whole_trips=bool(whole_trips))
