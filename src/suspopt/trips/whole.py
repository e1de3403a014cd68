"""Whole trips on power-law roads with w >= 2: the largest whole number N, its fastest plan.

Whether N whole trips fit is monotone in N (a plan for N trips is one for N - 1), so N
is searched, not enumerated (:func:`largest_feasible`: from the count the speed
limits allow downwards in doubling steps, then bisection).  Feasibility under A(8)
alone is the exact least dose of N trips within the day
(:func:`~.duals.min_dose_within_time`); under A(8) and eVDV a min-max convex program of
both normalised doses.  The plan returned drives those N trips in the least time.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InfeasibleError, SuspoptError
from ..metrics.iso2631 import REFERENCE_DURATION_HOURS
from .convex import GAP_TOLERANCE, cp_dose, cvxpy_solver, run_cvxpy
from .duals import (
    VDV_K,
    fastest_under_dose,
    min_dose_within_time,
    restore_feasible,
    seg_min,
    seg_min3,
)
from .limits import Limits

__all__ = ["largest_feasible", "whole_convex", "whole_convex_vdv", "top_trip_count"]

_OK = ("optimal", "optimal_inaccurate")
_MAX_TRIPS = 10 ** 12
#: Longer routes take the exact dual's fastest plan directly (cvxpy gains nothing there).
_CVXPY_MAX_SEGMENTS = 200


def top_trip_count(trip_hours: float, hours: float) -> int:
    """Whole trips of ``trip_hours`` [h] in ``hours`` [h]; InfeasibleError when not one."""
    n_top = math.floor(hours / trip_hours * (1 + 1e-12)) if trip_hours > 0 else math.inf
    if n_top < 1:
        raise InfeasibleError(f"whole_trips: one trip at the highest admissible speeds takes "
                              f"{trip_hours:.4g} h, more than the {hours:g} h driving day",
                              best=float(trip_hours))
    if not n_top <= _MAX_TRIPS:
        raise SuspoptError(f"whole_trips: one trip takes {trip_hours:.4g} h, so more than "
                           f"{_MAX_TRIPS:.0e} trips fit in the day; count fractional trips "
                           "instead")
    return int(n_top)


def largest_feasible(n_top: int, feasible) -> tuple[int, int]:
    """Largest n in 1..n_top with ``feasible(n)`` for a monotone predicate (0 if none).

    Checks n_top, n_top - 1, n_top - 2, n_top - 4, ... until one is feasible, then
    bisects the last gap: O(log n_top) checks, n_top - n + 1 when the answer is within
    two of the top.  Returns (n, number of checks).
    """
    checks, bad, step, n = 0, n_top + 1, 1, n_top
    while True:
        checks += 1
        if feasible(n):
            break
        bad = n
        if n == 1:
            return 0, checks
        n, step = max(n_top - step, 1), step * 2
    good = n
    while bad - good > 1:
        mid = (good + bad) // 2
        checks += 1
        if feasible(mid):
            good = mid
        else:
            bad = mid
    return good, checks


def _fastest(c, p, lo, hours, kcap, trips):
    """Fastest plan of ``trips`` whole trips: cvxpy's when its duality gap is within
    GAP_TOLERANCE, else (constant doses, a solver that gave up or stopped short on a long
    route) the exact 1-D dual.  Returns (tau, certificate) or (None, cert)."""
    if np.any(p < 0) and np.isfinite(kcap) and len(c) <= _CVXPY_MAX_SEGMENTS:
        out = _fastest_cvxpy(c, p, lo, hours, kcap, trips)
        if out is not None and out[1]["relative_gap"] <= GAP_TOLERANCE:
            return out
    tau, mu, gap = fastest_under_dose(c, p, lo, kcap / trips)
    if tau is None or trips * tau.sum() > hours * (1 + 1e-12):
        return None, {"solver_status": "infeasible"}
    value = float(tau.sum())
    return tau, {"duality_gap": gap, "relative_gap": gap / value,
                 "solver_status": "exact dual"}


def _fastest_cvxpy(c, p, lo, hours, kcap, trips):
    """min trip time s.t. N sum c tau^p <= 8 L^2 and N sum tau <= H (cvxpy), or None."""
    import cvxpy as cp

    tau = cp.Variable(len(c))
    expo = trips * cp_dose(cp, tau, c, p) <= kcap
    time = trips * cp.sum(tau) <= hours
    prob = cp.Problem(cp.Minimize(cp.sum(tau)), [expo, time, tau >= lo])
    status = run_cvxpy(prob)
    if status not in _OK or tau.value is None or expo.dual_value is None:
        return None
    t = np.maximum(np.asarray(tau.value, float), lo)
    snapped = np.where(t <= lo * (1 + 1e-6), lo, t)  # solver tolerance off the bounds
    if trips * snapped.sum() <= hours * (1 + 1e-12) and trips * np.sum(c * snapped ** p) \
            <= kcap * (1 + 1e-9):
        t = snapped
    if trips * np.sum(c * t ** p) > kcap:
        # restore exact feasibility (solver tolerance): slow the p < 0 segments by the
        # least factor that meets the exposure limit (their dose falls as tau grows)
        lo_s, hi_s = 1.0, 1.0 + 1e-3
        for _ in range(60):
            mid = 0.5 * (lo_s + hi_s)
            trial = np.where(p < 0, t * mid, t)
            lo_s, hi_s = (lo_s, mid) if trips * np.sum(c * trial ** p) <= kcap else (mid, hi_s)
        trial = np.where(p < 0, t * hi_s, t)
        if trips * np.sum(c * trial ** p) <= kcap and trips * trial.sum() <= hours * (1 + 1e-9):
            t = trial
    nu = float(max(time.dual_value, 0.0))
    lam = float(max(expo.dual_value, 0.0))
    _, vals = seg_min(1.0 + nu * trips, lam * trips * c, p, lo)
    lower = -lam * kcap - nu * hours + float(np.sum(vals))
    value = float(t.sum())
    gap = max(value - lower, 0.0)
    return t, {"duality_gap": gap, "relative_gap": gap / max(abs(value), 1e-300),
               "solver_status": status}


def whole_convex(c, p, lo, hours, limits: Limits):
    """Largest whole number of trips on w >= 2 roads and its fastest plan.

    Returns (tau [h], N, certificate); InfeasibleError with the lowest A(8) of one trip
    when not even one trip meets the limit.
    """
    n_top = top_trip_count(float(lo.sum()), hours)
    kcap = limits.exposure_cap

    def feasible(n):
        _, dose = min_dose_within_time(c, p, lo, hours, n)
        return dose is not None and dose <= kcap * (1 + 1e-9)

    n, checked = largest_feasible(n_top, feasible)
    if n == 0:
        _, one = min_dose_within_time(c, p, lo, hours, 1)
        best = float(np.sqrt(one / REFERENCE_DURATION_HOURS))
        raise InfeasibleError(
            f"exposure_limit = {limits.exposure_limit:g} m/s^2 cannot be met with even one "
            f"whole trip in {hours:g} h: the lowest A(8) of one trip is {best:.4g} m/s^2",
            best=best)
    tau, cert = _fastest(c, p, lo, hours, kcap, n)
    if tau is None:  # pragma: no cover - the least dose said feasible
        raise SuspoptError(f"whole_trips: the plan for {n} trips could not be solved "
                           "numerically")
    how = f"cvxpy/{cvxpy_solver()}" if cert["solver_status"] in _OK else "exact 1-D dual"
    cert = {"global": True,
            "method": f"largest feasible whole N (min-exposure convex programs for N = "
                      f"{n_top}..{n}), then the fastest plan for N ({how})",
            "candidates_checked": checked, **cert}
    return tau, float(n), cert


def _constant(expr) -> bool:
    return isinstance(expr, int | float | np.floating)


def _whole_vdv_problem(C, E, p, q, lo, hours, trips, mode):
    """The cvxpy program of :func:`solve_whole_vdv`: (problem, tau, t, constraints)."""
    import cvxpy as cp

    tau = cp.Variable(len(C))
    d1, d2 = trips * cp_dose(cp, tau, C, p), trips * cp_dose(cp, tau, E, q)
    time = trips * cp.sum(tau) <= hours
    if mode == "minmax":
        t = cp.Variable()
        prob = cp.Problem(cp.Minimize(t), [d1 <= t, d2 <= t, time, tau >= lo])
        return prob, tau, None, None, time
    c1 = None if _constant(d1) else d1 <= 1.0
    if _constant(d1) and d1 > 1.0:
        return None, tau, None, None, time
    cons = [c for c in (c1,) if c is not None]
    if mode == "fastest":
        c2 = d2 <= 1.0
        prob = cp.Problem(cp.Minimize(cp.sum(tau)), cons + [c2, time, tau >= lo])
        return prob, tau, c1, c2, time
    prob = cp.Problem(cp.Minimize(d2), cons + [time, tau >= lo])
    return prob, tau, c1, None, time


def solve_whole_vdv(C, E, p, q, lo, hours, trips, mode):
    """Fixed whole number of trips on w >= 2 roads with the A(8) and eVDV limits (cvxpy).

    Doses per trip normalised by their limits: C_i = c_i / (8 h L^2), E_i =
    1.4^4 3600 d_i / V^4.  mode "fastest": min trip time s.t. N sum C tau^p <= 1,
    N sum E tau^q <= 1, N sum tau <= H; "minmax": min t s.t. both normalised doses <= t
    and N sum tau <= H (N is feasible iff t <= 1); "min_vdv": min N sum E tau^q s.t.
    N sum C tau^p <= 1 and N sum tau <= H.  Returns (tau, value, certificate) or
    (None, None, cert) when infeasible.
    """
    prob, tau, c1, c2, time = _whole_vdv_problem(C, E, p, q, lo, hours, trips, mode)
    status = "infeasible" if prob is None else run_cvxpy(prob)
    if status in ("infeasible", "infeasible_inaccurate"):
        return None, None, {"solver_status": status}
    if status not in _OK or tau.value is None:
        raise SuspoptError(f"the plan of {trips} whole trips under the eVDV limit could not "
                           "be solved numerically (badly scaled route or limits)")
    if mode == "minmax":
        return np.asarray(tau.value, float), float(prob.value), {"solver_status": status}
    tv = np.maximum(np.asarray(tau.value, float), lo)
    snapped = np.where(tv <= lo * (1 + 1e-6), lo, tv)

    def doses(x):
        return trips * np.sum(C * x ** p), trips * np.sum(E * x ** q)

    def ok(x, slack=1e-12):
        a, b = doses(x)
        return (a <= 1.0 and (mode != "fastest" or b <= 1.0)
                and trips * x.sum() <= hours * (1 + slack))

    tv = snapped if ok(snapped) else tv
    # exact feasibility (solver tolerance): slow every segment by the least factor
    # (both doses fall as tau grows) within the 1e-9 time tolerance of the existing plans
    tv = restore_feasible(tv, lambda x: ok(x, 1e-9), lambda x, f: np.maximum(x * f, lo),
                          iters=40)
    nu = float(max(time.dual_value, 0.0))
    l1 = float(max(c1.dual_value, 0.0)) if c1 is not None else 0.0
    if mode == "fastest":
        l2 = float(max(c2.dual_value, 0.0))
        _, vals = seg_min3(1.0 + nu * trips, l1 * trips * C, p, l2 * trips * E, q, lo)
        lower = -l1 - l2 - nu * hours + float(np.sum(vals))
        value = float(tv.sum())
    else:
        l2 = 0.0
        if nu > 0:
            _, vals = seg_min3(np.full(len(C), nu * trips), l1 * trips * C, p, trips * E, q, lo)
            lower = -l1 - nu * hours + float(np.sum(vals))
        else:
            lower = -np.inf
        value = float(doses(tv)[1])
    gap = max(value - lower, 0.0)
    return tv, value, {"duality_gap": gap, "relative_gap": gap / max(abs(value), 1e-300),
                       "multiplier_exposure": l1, "multiplier_vdv": l2,
                       "multiplier_time": nu, "solver_status": status}


def whole_convex_vdv(c, p, lo, hours, limits: Limits):
    """Largest whole number of trips on w >= 2 roads under A(8) and eVDV, fastest plan.

    The A(8)-only answer (:func:`whole_convex`) is returned unchanged when it meets the
    VDV limit; otherwise N is searched below it (:func:`largest_feasible`) for the
    min-max program of both normalised doses reaching <= 1, and that N's fastest plan
    is solved.
    """
    q = 2.0 * p - 1.0
    kcap, v4, vdv = limits.exposure_cap, limits.vdv_cap, limits.vdv_limit
    C, E = c / kcap, VDV_K * c ** 2 / v4
    tau, n_a8, cert = whole_convex(c, p, lo, hours, limits)
    if n_a8 * np.sum(E * tau ** q) <= 1.0:
        return tau, n_a8, {**cert, "multiplier_vdv": 0.0}
    n_a8 = int(n_a8)

    def feasible(n):
        _, t_min, _ = solve_whole_vdv(C, E, p, q, lo, hours, n, "minmax")
        return t_min is not None and t_min <= 1.0 + 1e-9

    n, checked = largest_feasible(n_a8, feasible)
    if n > 0:
        tau, _, cert = solve_whole_vdv(C, E, p, q, lo, hours, n, "fastest")
        if tau is not None:
            return tau, float(n), {
                "global": True,
                "method": f"largest feasible whole N under A(8) and eVDV (min-max dose convex "
                          f"programs for N = {n_a8}..{n}), then the fastest plan for N "
                          f"(cvxpy/{cvxpy_solver()})",
                "candidates_checked": checked, **cert}
    # no whole trip: the lowest eVDV one trip reaches (alone, and under the A(8) limit)
    _, e_min = min_dose_within_time(E, q, lo, hours, 1)
    best = float((e_min * v4) ** 0.25)
    if best > vdv:
        raise InfeasibleError(
            f"vdv_limit = {vdv:g} m/s^1.75 cannot be met with even one whole trip in "
            f"{hours:g} h: the lowest eVDV of one trip is {best:.4g} m/s^1.75", best=best)
    _, e_a8, _ = solve_whole_vdv(C, E, p, q, lo, hours, 1, "min_vdv")  # pragma: no cover
    best = float((e_a8 * v4) ** 0.25) if e_a8 is not None else best  # pragma: no cover
    raise InfeasibleError(  # pragma: no cover - needs segments trading A(8) against VDV
        f"vdv_limit = {vdv:g} m/s^1.75 and exposure_limit = {limits.exposure_limit:g} m/s^2 "
        f"cannot be met together with even one whole trip in {hours:g} h: the lowest eVDV "
        f"of one trip with A(8) <= {limits.exposure_limit:g} is {best:.4g} m/s^1.75",
        best=best)
