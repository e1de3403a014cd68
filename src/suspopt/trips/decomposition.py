"""The trip-maximising speed plan of any model from its exposure axes, with a certificate.

:func:`optimise_spec` is what :func:`suspopt.optimise_speeds` runs for every model but the
quarter car (whose convex program is :mod:`.optimise`): any
:class:`~suspopt.models.linear.LinearModel` (the half car, the full car, a user's own;
:mod:`.linear_plan`), from the model's :class:`~.plan.PlanSpec`.  A model with one wheel
input (the spec's ``power_law_exact``) on power-law roads with every w >= 2 has the
quarter car's v^(w-1) scaling and takes its convex program (:mod:`.convex_plan`).
Otherwise the scaling does not hold (a wheelbase filter), so:

* **one segment**: with fractional trips A(8)^2 = (H / 8 h) a^2(v) does not depend on the
  trip time and trips grow with v, so the plan is the fastest speed meeting every limit
  (the feasible speeds are a union of intervals); found and proven by interval bounds
  (:func:`fastest_feasible`);
* **several segments**: the Lagrangian dual decomposition with branch and bound on the
  segments' speeds of :class:`~.branch_bound.RoutePlan`: one multiplier per daily
  limit (each axis's k A(8), and with a VDV limit each axis's eVDV), a proven global
  minimisation over speed per segment, the plan from the grid LP and grid search refined
  by SLSQP on the model.

The certificate: ``lower_bound_trip_hours`` (always finite where a bound is proven: never
below the trip at the fastest speeds), ``relative_gap``, ``global`` only when that gap is
<= 1e-6 and the plan, re-evaluated by the model, meets every limit, and ``status``:
"global", "feasible" (meets the limits; optimality not certified, the reason in
``not_global_because``) or "limits not met" (:func:`~.evaluation.plan_status`).
``success`` is True when the plan meets every limit: it is then the best plan the method
knows (every grid plan its search reaches is no better). InfeasibleError (CLI exit 3) only
where no plan exists is proven; a search that finds no plan without that proof returns the
slowest admissible plan if it meets the limits, else raises SuspoptError saying so. Speeds
are searched between the spec's ``min_speed`` (1 m/s) and each segment's speed limit.
"""

from __future__ import annotations

import math

import numpy as np

from .._progress import tick as progress_tick
from ..errors import InfeasibleError, SuspoptError
from ..units import KMH
from .branch_bound import MAX_CELLS, RoutePlan, build_kinds
from .convex import GAP_TOLERANCE
from .convex_plan import convex_spec_plan, is_convex_route
from .duals import VDV_K
from .lagrangian import LagrangianResult, Problem
from .limits import Limits
from .plan import (
    LIMIT_GROUPS,
    OptimalSpeedPlan,
    PlanSpec,
    check_route,
    finish_plan,
    kinds_of,
    plan_from_mean_squares,
    spec_caps,
)

__all__ = ["optimise_spec", "dose_problem", "PlanSetup", "fastest_feasible", "certificate"]


def dose_problem(limits: Limits, hours: float, axes: int, trips=None) -> Problem:
    """The daily limits as a :class:`~.lagrangian.Problem` on the dose channels (one per
    exposure axis, in the spec's order): A(8) per axis (power 1) and, with a VDV limit,
    eVDV per axis (power 2).

    Fractional trips: H sum a_c^2 tau <= K sum tau, VDV_K H sum a_c^4 tau <= V^4 sum tau
    (K = 8 h L^2); ``trips`` = N: N sum a_c^2 tau <= K, VDV_K N sum a_c^4 tau <= V^4.
    """
    caps = [(ax, 1, limits.exposure_cap) for ax in range(axes)]
    if limits.vdv_limit is not None:
        caps += [(ax, 2, limits.vdv_cap / VDV_K) for ax in range(axes)]
    chan, power = tuple(c[0] for c in caps), tuple(c[1] for c in caps)
    if trips is None:
        return Problem(power, tuple(hours / c for *_, c in caps), (1.0,) * len(caps),
                       (0.0,) * len(caps), True, chan)
    return Problem(power, tuple(trips / c for *_, c in caps), (0.0,) * len(caps),
                   (1.0,) * len(caps), False, chan)


class PlanSetup:
    """A model (its :class:`~.plan.PlanSpec`) on a route: its responses per segment kind
    and the admissible speeds.

    ``prove`` False skips the proof's cells (a fast, uncertified plan for a design
    search).  :meth:`solve` returns a :class:`~.lagrangian.LagrangianResult` or None;
    ``proven_infeasible[trips]`` says whether None was proven.
    """

    def __init__(self, spec: PlanSpec, route, limits: Limits, prove: bool = True):
        check_route(spec, route)
        self.spec, self.route, self.limits, self.prove = spec, route, limits, bool(prove)
        self.channels, self.index = spec.channels()
        self.dose = [i for n, i in self.index.items() if n.startswith("axis_")]
        n = len(route.segments)
        v_hi = np.array([s.speed_limit for s in route.segments])
        v_min = spec.min_speed
        if np.any(v_hi <= v_min):
            bad = route.segments[int(np.argmin(v_hi))]
            raise SuspoptError(f"segment {bad.name!r}: speed limit {bad.speed_limit / KMH:g} "
                               f"km/h; {spec.who}'s plans need limits above "
                               f"{v_min / KMH:g} km/h")
        self.seg_kind, first = kinds_of(route, np.full(n, v_min))
        self.first = first
        progress_tick("responses")
        self.response = spec.response([route.segments[i].road for i in first],
                                      np.full(first.size, v_min), self.channels)
        self.caps = spec_caps(spec, limits, self.index)
        self.x_lo = np.full(first.size, math.log(v_min))
        self.x_hi = np.log(v_hi[first])
        self.seg_w = np.array([s.length / 3600.0 for s in route.segments])
        self.proven_infeasible = {}
        self.kd = None
        self._several = n > 1   # one segment: the fastest feasible speed (fastest_feasible)
        # every segment at its speed limit: the least trip time of all (each segment's time
        # L / v is least at its limit); when that plan meets every limit it is the optimum
        # and its own proof, and the proof's cells (build_kinds) are not needed
        self.x_top = self.x_hi[self.seg_kind]
        self._top_meets = {None: self._several and self.meets(self.x_top)}
        if self._several and not self._top_meets[None]:
            self._build_kinds()

    def _build_kinds(self):
        """The proof's cells of every segment kind (:func:`~.branch_bound.build_kinds`)."""
        self.kd, bad = build_kinds(self.response, self.dose, self.x_lo, self.x_hi, self.caps,
                                   m=384 if self.prove else 192, prove=self.prove)
        if self.kd is None:
            seg = self.route.segments[int(self.first[bad])]
            set_ = ", ".join(f"{n} = {getattr(self.limits, n):g}" for n in LIMIT_GROUPS
                             if getattr(self.limits, n) is not None)
            raise InfeasibleError(f"{set_} cannot be met on segment {seg.name!r} at any speed "
                                  f"from {self.spec.min_speed / KMH:g} km/h to its speed limit "
                                  f"(proven by interval bounds of {self.spec.who}'s responses)")

    def mean_squares(self, v):
        """Every plan channel's mean square per segment at speeds v [m/s] (C, n_seg)."""
        out = np.empty((len(self.channels), v.size))
        for k in range(self.first.size):
            sel = self.seg_kind == k
            out[:, sel] = self.response.evaluate(k, v[sel])[0]
        return out

    def problem(self, trips=None) -> Problem:
        return dose_problem(self.limits, self.route.driving_hours, len(self.dose), trips)

    def slowest(self):
        """ln v per segment of the slowest admissible plan."""
        if self.kd is None:
            return self.x_lo[self.seg_kind].copy()
        return np.array([iv[0][0] for iv in self.kd.intervals])[self.seg_kind]

    def meets(self, x, trips=None) -> bool:
        """Whether the plan x (ln v per segment) meets every constraint of the model."""
        ms = self.mean_squares(np.exp(x))
        _T, g = self.problem(trips).channel_residuals(self.seg_w, x, ms[self.dose])
        return bool(np.all(g <= 0) and all(np.all(ms[c] <= cap) for c, cap in self.caps.items()))

    def solve(self, trips=None):
        """The least-time plan of the fractional (``trips`` None) or N-trip problem:
        one segment by :func:`fastest_feasible`, several by the
        branch and bound of :class:`~.branch_bound.RoutePlan`.  None when no
        feasible plan was found; then the slowest admissible plan, if it meets the
        limits, is returned instead (not certified)."""
        problem = self.problem(trips)
        if trips not in self._top_meets:
            self._top_meets[trips] = self._several and self.meets(self.x_top, trips)
        if self._top_meets[trips]:
            trip = float(np.sum(self.seg_w * np.exp(-self.x_top)))
            self.proven_infeasible[trips] = False
            return LagrangianResult(
                x=self.x_top.copy(), trip=trip, lower=trip, rho=np.zeros(0),
                mu=np.zeros(len(problem.power)),
                info={"method": "every segment at its speed limit meets every limit (checked "
                      f"on {self.spec.who}'s mean squares): no plan is faster, each segment's "
                      "time being least at its limit, so this plan is the optimum (gap 0) and "
                      "no exposure or per-segment limit binds"})
        if self._several and self.kd is None:
            self._build_kinds()
        if not self._several:
            res = self._one(problem, trips)
        else:
            plan = RoutePlan(problem, self.response, self.dose, self.kd, self.seg_kind,
                             self.seg_w)
            res, self.proven_infeasible[trips] = plan.solve(prove=self.prove)
        if res is None and not self.proven_infeasible[trips]:
            x = self.slowest()
            if self.meets(x, trips):
                trip = float(np.sum(self.seg_w * np.exp(-x)))
                res = LagrangianResult(x=x, trip=trip, lower=-np.inf, rho=np.zeros(0),
                                       mu=np.zeros(len(problem.power)),
                                       info={"method_detail": "the slowest admissible plan "
                                             "(the search found no other)"})
        return res

    def plan(self, v, trips):
        """The :class:`~.plan.SpeedPlan` of speeds v [m/s] and ``trips`` a day."""
        return plan_from_mean_squares(self.spec, self.route, v / KMH, self.mean_squares(v),
                                      trips)

    def _one(self, problem, trips):
        w = float(self.seg_w[0])
        xf, xu, evals = fastest_feasible(self.response, 0, self.dose, self.caps, problem, w,
                                         float(self.x_lo[0]), float(self.x_hi[0]))
        self.proven_infeasible[trips] = bool(xu == -np.inf)
        if not np.isfinite(xf):
            return None
        return LagrangianResult(
            x=np.array([xf]), trip=w * math.exp(-xf), lower=w * math.exp(-xu),
            rho=np.zeros(0), mu=np.zeros(len(problem.power)),
            info={"method_detail": "one segment: the fastest speed meeting every limit, no "
                  f"faster one proven feasible by interval bounds of {self.spec.who}'s mean "
                  "squares on cells of ln v", "model_evaluations": int(evals)})


def fastest_feasible(response, kind, dose, caps, problem, w, x_lo, x_hi, tol=1e-11,
                     n0=256, rounds=64):
    """One segment: the fastest speed meeting every constraint (its dose limits and
    the per-segment caps) and a proven bound on any faster one (module notes).

    With one segment the constraint j reads G_j(x) = p_j a^(2 power_j)(x) - q_j -
    r_j e^x / w <= 0 (the trip time w e^-x factored out), and the least trip time is at
    the fastest feasible x.  Cells of ln v are dropped where a G's interval lower bound
    is positive, kept whole where every upper bound is <= 0, and bisected otherwise;
    the model is evaluated at the ends and midpoints.  Returns (x feasible (-inf: none
    found), x_up: no feasible speed is faster, evaluations).
    """
    chan, power = problem.channels(), problem.power
    p, q, r = (np.asarray(v, float) for v in (problem.p, problem.q, problem.r))
    need = sorted({dose[c] for c in chan} | set(caps))
    pos = {ch: i for i, ch in enumerate(need)}
    cap_rows = [(pos[c], v) for c, v in caps.items()]

    def rows(f_lo, f_hi, e_lo, e_hi):
        lo = [p[j] * f_lo[pos[dose[c]]] ** pw - q[j] - r[j] * e_hi / w
              for j, (c, pw) in enumerate(zip(chan, power, strict=True))]
        hi = [p[j] * f_hi[pos[dose[c]]] ** pw - q[j] - r[j] * e_lo / w
              for j, (c, pw) in enumerate(zip(chan, power, strict=True))]
        lo += [f_lo[i] - v for i, v in cap_rows]
        hi += [f_hi[i] - v for i, v in cap_rows]
        return np.array(lo), np.array(hi)

    evals = [0]

    def ok_at(x):
        evals[0] += x.size
        f, _ = response.evaluate(kind, np.exp(x), need)
        return np.all(rows(f, f, np.exp(x), np.exp(x))[1] <= 0.0, axis=0)

    if ok_at(np.array([x_hi]))[0]:
        return x_hi, x_hi, evals[0]
    edges = np.linspace(x_lo, x_hi, n0 + 1)
    good = ok_at(edges)
    x_feas = float(edges[good].max()) if good.any() else -np.inf
    xa, xb = edges[:-1], edges[1:]
    x_up = x_hi
    for _ in range(rounds):
        keep = xb > x_feas
        xa, xb = xa[keep], xb[keep]
        if xa.size == 0:
            x_up = x_feas
            break
        f_lo, f_hi = response.bounds(kind, np.exp(xa), np.exp(xb), channels=need)
        g_lo, g_hi = rows(f_lo, f_hi, np.exp(xa), np.exp(xb))
        live = ~np.any(g_lo > 0.0, axis=0)
        xa, xb, g_hi = xa[live], xb[live], g_hi[:, live]
        whole = np.all(g_hi <= 0.0, axis=0)
        if whole.any():
            top = np.nonzero(whole)[0]
            top = top[ok_at(xb[top])]
            if top.size:
                x_feas = max(x_feas, float(xb[top].max()))
        rest = xb > x_feas
        xa, xb = xa[rest], xb[rest]
        x_up = float(xb.max()) if xb.size else x_feas
        if x_up - x_feas <= tol or xa.size > MAX_CELLS:
            break
        mid = 0.5 * (xa + xb)
        good = ok_at(mid)
        if good.any():
            x_feas = max(x_feas, float(mid[good].max()))
        xa, xb = np.concatenate([xa, mid]), np.concatenate([mid, xb])
    return x_feas, max(x_up, x_feas), evals[0]


def _infeasible(setup: PlanSetup, trips):
    """InfeasibleError with the A(8) of the slowest admissible plan where no plan meets
    the limits (proven), SuspoptError where none was found but none is not proven."""
    v = np.exp(setup.slowest())
    hours = setup.route.driving_hours
    trip = float(np.sum(setup.seg_w / v))
    n = hours / trip if trips is None else trips
    plan = setup.plan(v, n)
    lim, who = setup.limits, setup.spec.who
    said = (f"exposure_limit = {lim.exposure_limit:g} m/s^2"
            + (f" with vdv_limit = {lim.vdv_limit:g} m/s^1.75"
               if lim.vdv_limit is not None else "")
            + "".join(f", {k} = {getattr(lim, k):g}" for k in LIMIT_GROUPS
                      if getattr(lim, k) is not None))
    if not setup.proven_infeasible.get(trips, False):
        raise SuspoptError(f"{who}'s plan search found no plan meeting {said} and "
                           "could not prove that none exists (at the slowest admissible "
                           f"speeds A(8) = {plan.exposure:.4g} m/s^2)")
    raise InfeasibleError(f"{said} cannot be met by {who}'s plans (proven by interval "
                          "bounds of its mean squares): at the slowest admissible speeds "
                          f"A(8) = {plan.exposure:.4g} m/s^2", best=plan.exposure)


def _whole(setup: PlanSetup):
    from .whole import largest_feasible, top_trip_count

    hours = setup.route.driving_hours
    v_hi = np.exp(setup.x_hi)[setup.seg_kind]
    n_top = top_trip_count(float(np.sum(setup.seg_w / v_hi)), hours)
    found = {}

    def feasible(n):
        found[n] = setup.solve(n)
        return found[n] is not None and n * found[n].trip <= hours * (1 + 1e-12)

    n, checked = largest_feasible(n_top, feasible)
    if n == 0:
        _infeasible(setup, 1)
    res = found[n]
    above = found.get(n + 1, "unchecked")
    proven = (n == n_top or (above is None and setup.proven_infeasible.get(n + 1, False))
              or (above not in (None, "unchecked") and (n + 1) * above.lower > hours))
    return res, float(n), {"candidates_checked": checked, "above_proven_infeasible": proven}


def certificate(res, hours, trips, extra):
    """The certificate of a :class:`~.lagrangian.LagrangianResult` (module notes);
    ``extra``: ``axes`` (the dose axes' names), ``vdv``, ``who``, ``method_axes`` and
    facts to add."""
    gap = max(res.trip - res.lower, 0.0)
    rel = gap / res.trip if res.trip > 0 else math.inf
    axes = extra["axes"]
    info = dict(res.info)
    detail = info.pop("method_detail", "")
    method = info.pop("method", None)   # a result that states its own proof
    stopped = info.pop("search_stopped", None)
    cert = {"global": bool(np.isfinite(res.lower) and rel <= GAP_TOLERANCE),
            "method": (f"Lagrangian dual decomposition over {extra['method_axes']} with "
                       "branch and bound on the segments' speeds: per-segment 1-D minima over "
                       f"speed proven by interval bounds of {extra['who']}'s mean squares, "
                       "multipliers of the grid LP and of the plan's KKT conditions, the "
                       "plan from the grid search refined by SLSQP on the model"
                       if len(res.x) > 1 and method is None else method or "") or detail,
            "duality_gap_hours": gap, "relative_gap": rel,
            "lower_bound_trip_hours": float(res.lower)}
    for j, mu in enumerate(res.mu):
        kind = "exposure" if j < len(axes) else "vdv"
        cert[f"multiplier_{kind}_{axes[j % len(axes)]}"] = float(mu)
    if trips is None and res.lower > 0:
        cert["trips_per_day_upper_bound"] = hours / float(res.lower)
    if len(res.x) > 1 and detail:
        cert["method_detail"] = detail
    cert.update(info)
    cert.update({k: v for k, v in extra.items()
                 if k not in ("vdv", "axes", "who", "method_axes")})
    if not cert["global"]:
        cert["not_global_because"] = (
            f"relative duality gap {rel:.3g} exceeds {GAP_TOLERANCE:g}" if np.isfinite(rel)
            else "no lower bound was proven") + (f" ({stopped})" if stopped else "")
    return cert


def optimise_spec(spec: PlanSpec, route, limits: Limits,
                  whole_trips: bool = False) -> OptimalSpeedPlan:
    """The trip-maximising plan of the spec's model under ``limits`` (module notes; the
    arguments of :func:`suspopt.optimise_speeds`).  Raises InfeasibleError when no plan
    meets them.

    A spec with ``power_law_exact`` (one wheel input) on a route of power-law roads with
    every w >= 2 takes the convex program (:func:`~.convex_plan.convex_spec_plan`); the
    decomposition only where that program's per-axis relaxation does not settle it."""
    if spec.power_law_exact and is_convex_route(route):
        plan = convex_spec_plan(spec, route, limits, whole_trips)
        if plan is not None:
            return plan
    setup = PlanSetup(spec, route, limits)
    hours = route.driving_hours
    extra = {"vdv": limits.vdv_limit is not None, "axes": list(spec.dose), "who": spec.who,
             "method_axes": spec.method_axes}
    if whole_trips:
        res, trips, more = _whole(setup)
        extra.update(more)
    else:
        res, trips = setup.solve(), None
        if res is None:
            _infeasible(setup, None)
    cert = certificate(res, hours, trips, extra)
    if whole_trips and not extra["above_proven_infeasible"]:
        cert["global"] = False
        cert["not_global_because"] = (f"{int(trips) + 1} whole trips are not proven "
                                      "infeasible (their dual bound does not exceed the day)")
    v = np.exp(res.x)
    n = hours / float(np.sum(setup.seg_w / v)) if trips is None else trips
    progress_tick("verifying")
    plan = setup.plan(v, n)
    return finish_plan(spec, plan, limits, cert, whole_trips, route)
