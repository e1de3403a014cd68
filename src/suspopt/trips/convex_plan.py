"""The convex speed plan of any model whose mean squares scale as v^(w-1): one wheel input.

A model with one road input (no wheel delays; the PlanSpec's ``power_law_exact``) on a
power-law road has E[y^2](v) = v^(w-1) E[y^2](1 m/s) exactly, term by term on any fixed
rule (:mod:`.rule_response`: no spacing terms), for every output.  That is the quarter
car's structure, so its convex program in the per-trip segment times tau_i = D_i / v_i
(:mod:`.duals`; exact dual, cvxpy cross-check: :mod:`.convex`, :mod:`.whole`) plans any
such model on roads with every w_i >= 2:

* each exposure axis c is a daily limit H sum_i c_ci tau_i^p_i <= K sum_i tau_i
  (c_ci = k_c^2 E_c,i(1 m/s) (D_i / 3600)^(w_i - 1), p_i = 2 - w_i, K = 8 h L^2;
  EU 2002/44/EC Annex B: A(8) = max_c k_c A_c(8)), and with a VDV limit its eVDV;
* every per-segment limit (each axis's k a_w, each tyre-force ratio, each travel) is an
  upper bound on the speed, v_i <= (cap / E(1 m/s))^(1 / (w_i - 1)) (w_i - 1 >= 1 > 0).

One axis: the quarter car's programs unchanged (:func:`solve_convex`), fractional or whole
trips, with or without eVDV.  Several axes: each axis's program alone is a relaxation of
the joint one, so its optimum bounds the joint optimum (its dual bound is one of the
joint program's, the other axes' multipliers zero); the slowest axis's plan is the joint
optimum when it meets every other axis's limits, with that axis's certificate.  When it
does not, with fractional trips every pair of daily limits is solved at once, exactly
(:func:`~.duals.dual_solve_pair`, :func:`~.duals.dual_solve_vdv`: the pair's relaxation); a
pair's plan that meets every other limit is the joint optimum, certified by the pair's
dual bound.  Where neither settles it (whole trips with two axes active, or three limits
active at once) :func:`convex_spec_plan` returns None and the caller plans by the
Lagrangian decomposition (:mod:`.decomposition`).

Speeds are not bounded below (as the quarter car's plans): the program may drive a
segment slower than the decomposition's lowest speed (``min_speed``, 1 m/s) when that
pays.

Mean squares on the spec's fixed rule at its lowest speed (for one wheel input the
model's default rule at every speed); the plan is re-evaluated on that rule
(:func:`~.plan.plan_from_mean_squares`) and checked against every limit.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from ..errors import InfeasibleError, SuspoptError
from ..units import KMH
from .convex import GAP_TOLERANCE, solve_fractional_convex, solve_fractional_convex_vdv
from .duals import VDV_K, dual_solve_pair, dual_solve_vdv, two_dual
from .limits import Limits
from .plan import (
    OptimalSpeedPlan,
    PlanSpec,
    check_route,
    finish_plan,
    kinds_of,
    plan_from_mean_squares,
    spec_caps,
)
from .whole import whole_convex, whole_convex_vdv

__all__ = ["is_convex_route", "solve_convex", "convex_spec_plan", "SpecPowerLaw"]

#: A plan meets another axis's limit when its normalised residual is at most this [-].
_MEETS = 1e-12


def is_convex_route(route) -> bool:
    """True when every segment is a scalar power-law road with waviness >= 2."""
    return all(bool(getattr(s.road, "is_power_law", False)) and np.ndim(s.road.waviness) == 0
               and float(s.road.waviness) >= 2.0 for s in route.segments)


def solve_convex(c, p, lo, hours, limits: Limits, whole_trips: bool):
    """The convex program of one dose channel (module notes): (tau [h], trips or None,
    certificate), fractional or whole trips, with eVDV when ``limits`` has a VDV limit."""
    if limits.vdv_limit is not None:
        if not whole_trips:
            tau, cert = solve_fractional_convex_vdv(c, p, lo, hours, limits)
            return tau, None, cert
        return whole_convex_vdv(c, p, lo, hours, limits)
    if not whole_trips:
        tau, cert = solve_fractional_convex(c, p, lo, hours, limits)
        return tau, None, cert
    return whole_convex(c, p, lo, hours, limits)


class SpecPowerLaw:
    """A spec's model on a route of power-law roads: every channel's mean square at 1 m/s
    per segment (``e1`` (C, n_seg)) on the spec's rule, the segment-time bounds ``lo``
    [h] and each axis's dose coefficients ``c`` {axis: (n_seg,)} (module notes)."""

    def __init__(self, spec: PlanSpec, route, limits: Limits):
        check_route(spec, route)
        self.spec, self.route, self.limits = spec, route, limits
        self.channels, self.index = spec.channels()
        segs = route.segments
        v_rule = np.full(len(segs), spec.min_speed)
        self.kind, first = kinds_of(route, v_rule)
        self.response = spec.response([segs[i].road for i in first], v_rule[first],
                                      self.channels)
        self.e1 = np.empty((len(self.channels), len(segs)))
        for k in range(first.size):
            self.e1[:, self.kind == k] = self.response.evaluate(k, np.ones(1))[0]
        self.lengths = np.array([s.length for s in segs])
        w = np.array([float(s.road.waviness) for s in segs])
        self.p = 2.0 - w
        vmax = np.array([s.speed_limit for s in segs])
        with np.errstate(divide="ignore", over="ignore"):
            for ch, cap in spec_caps(spec, limits, self.index).items():
                vmax = np.minimum(vmax, (cap / self.e1[ch]) ** (1.0 / (w - 1.0)))
            self.c = {a: self.e1[self.index[f"axis_{a}"]] * (self.lengths / 3600.0)
                      ** (1.0 - self.p) for a in spec.dose}
        self.lo = self.lengths / vmax / 3600.0
        finite = all(np.all(np.isfinite(c)) for c in self.c.values())
        if not (finite and np.all(np.isfinite(self.lo)) and np.all(self.lo > 0)):
            raise SuspoptError("the route's doses or trip times are not representable in "
                               "floating point (a segment too long, too rough or a speed "
                               "limit too low)")

    def meets(self, axis, tau, trips) -> bool:
        """Whether segment times tau [h] (``trips`` a day, None: fractional) meet ``axis``'s
        daily limits (A(8), and eVDV with a VDV limit), to :data:`_MEETS`."""
        c, p, lim = self.c[axis], self.p, self.limits
        n = self.route.driving_hours / tau.sum() if trips is None else trips
        ok = n * np.sum(c * tau ** p) <= lim.exposure_cap * (1 + _MEETS)
        if lim.vdv_limit is not None:
            ok = ok and n * VDV_K * np.sum(c ** 2 * tau ** (2.0 * p - 1.0)) \
                <= lim.vdv_cap * (1 + _MEETS)
        return bool(ok)

    def mean_squares(self, v):
        """Every channel's mean square per segment at speeds v [m/s] on the rule (C, n)."""
        out = np.empty_like(self.e1)
        for k in range(int(self.kind.max()) + 1):
            sel = self.kind == k
            out[:, sel] = self.response.evaluate(k, v[sel])[0]
        return out


def _solve_axes(setup: SpecPowerLaw, whole_trips: bool):
    """(axis, tau, trips, cert) of the slowest axis alone, or None when that plan exceeds
    another axis's limits (module notes).  InfeasibleError where an axis alone is."""
    hours = setup.route.driving_hours
    runs = {}
    for axis, c in setup.c.items():
        runs[axis] = solve_convex(c, setup.p, setup.lo, hours, setup.limits, whole_trips)
    # fewest trips first, then the longest trip
    axis = min(runs, key=lambda a: (runs[a][1] if whole_trips else 0.0,
                                    -float(runs[a][0].sum())))
    tau, trips, cert = runs[axis]
    if not all(setup.meets(a, tau, trips) for a in runs if a != axis):
        return None
    return axis, tau, trips, cert


def _constraints(setup: SpecPowerLaw):
    """Fractional trips: every daily limit as (axis, kind, weight (n,), exponent (n,), cap)
    of sum_i weight_i tau_i^exponent_i <= cap sum_i tau_i (:mod:`.duals`' notes)."""
    hours, lim, p = setup.route.driving_hours, setup.limits, setup.p
    out = []
    for a, c in setup.c.items():
        out.append((a, "exposure", hours * c, p, lim.exposure_cap))
        if lim.vdv_limit is not None:
            out.append((a, "vdv", VDV_K * hours * c ** 2, 2.0 * p - 1.0, lim.vdv_cap))
    return out


def _solve_pairs(setup: SpecPowerLaw):
    """Fractional trips, several axes: the plan of two daily limits at once (exact:
    :func:`~.duals.dual_solve_vdv`, Newton on both multipliers) that meets every other
    limit, i.e. the joint optimum, with the pair's dual bound; None when none does."""
    cons, lo = _constraints(setup), setup.lo
    for (ai, ki, wi, pi, ci), (aj, kj, wj, pj, cj) in itertools.combinations(cons, 2):
        if ki == kj:  # the same exponents: bisection on the constraints' combination
            tau, (l1, l2), lower = dual_solve_pair(wi / ci, wj / cj, pi, lo)
            conv = np.isfinite(lower)
            l1, l2 = l1 / ci, l2 / cj
        else:
            tau, l1, l2, _gap, conv, _active = dual_solve_vdv(wi, pi, wj, pj, lo, ci, cj)
            lower = float(two_dual(float(l1) * ci, float(l2) * cj, wi / ci, pi, wj / cj, pj,
                                   lo))
        if not bool(conv) or not all(setup.meets(a, tau, None) for a in setup.c):
            continue
        primal = float(tau.sum())
        cert = {"global": True,
                "method": "convex program in per-trip segment times with every axis's daily "
                          f"limits, two at once ({ki} {ai}, {kj} {aj}): the exact dual (Newton "
                          "on both multipliers, or bisection on their ratio for two axes' "
                          "A(8)) whose per-segment minima give the bound",
                "duality_gap_hours": max(primal - lower, 0.0),
                "relative_gap": max(primal - lower, 0.0) / primal,
                "solver_status": "exact dual"}
        for a, k, *_ in cons:
            cert[f"multiplier_{k}_{a}"] = 0.0
        cert[f"multiplier_{ki}_{ai}"] = float(l1)
        cert[f"multiplier_{kj}_{aj}"] = float(l2)
        return tau, cert
    return None


def _certificate(setup: SpecPowerLaw, axis, tau, trips, cert):
    """The program's certificate with the per-axis multipliers and the trip-time bound
    (``axis`` None: a pair's certificate, its multipliers already per axis)."""
    cert = dict(cert)
    gap = cert.pop("duality_gap_hours", cert.pop("duality_gap", None))
    primal = float(tau.sum())
    lower = primal - gap if gap is not None and math.isfinite(gap) else -math.inf
    cert["duality_gap_hours"] = gap
    cert["lower_bound_trip_hours"] = float(lower)
    if trips is None and lower > 0:
        cert["trips_per_day_upper_bound"] = setup.route.driving_hours / lower
    for kind in ("exposure", "vdv"):
        mu = cert.pop(f"multiplier_{kind}", None)
        if mu is None or axis is None or (kind == "vdv" and setup.limits.vdv_limit is None):
            continue
        for a in setup.spec.dose:
            cert[f"multiplier_{kind}_{a}"] = float(mu) if a == axis else 0.0
    if len(setup.spec.dose) > 1 and axis is not None:
        cert["method"] += (f"; axis {axis} alone (each axis's program is a relaxation of the "
                           "joint one), its plan meeting every other axis's limits")
    return cert


def convex_spec_plan(spec: PlanSpec, route, limits: Limits,
                     whole_trips: bool = False) -> OptimalSpeedPlan | None:
    """The trip-maximising plan of a ``power_law_exact`` spec on a convex route (module
    notes), or None where the per-axis relaxation does not settle it.  Raises
    InfeasibleError when no plan meets the limits."""
    setup = SpecPowerLaw(spec, route, limits)
    try:
        found = _solve_axes(setup, whole_trips)
    except InfeasibleError as err:
        raise InfeasibleError(f"{spec.who}: {err}", best=err.best) from None
    if found is None and not whole_trips:
        pair = _solve_pairs(setup)
        found = None if pair is None else (None, pair[0], None, pair[1])
    if found is None:
        return None
    axis, tau, trips, cert = found
    cert = _certificate(setup, axis, tau, trips, cert)
    vlim = np.array([s.speed_limit for s in route.segments])
    v = np.minimum(setup.lengths / (tau * 3600.0), vlim)
    if not np.all(np.isfinite(v) & (v > 0)):
        raise SuspoptError("the optimal plan's speeds are not representable in floating point "
                           "(limits or route too extreme)")
    n = route.driving_hours / float(np.sum(setup.lengths / v) / 3600.0) if trips is None \
        else trips
    plan = plan_from_mean_squares(spec, route, v / KMH, setup.mean_squares(v), n)
    gap = cert.get("relative_gap")
    if cert["global"] and gap is not None and not (math.isfinite(gap) and gap <= GAP_TOLERANCE):
        cert["global"] = False
        cert["not_global_because"] = f"relative duality gap {gap:.3g} exceeds {GAP_TOLERANCE:g}"
    return finish_plan(spec, plan, limits, cert, whole_trips)
