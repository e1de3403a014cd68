"""One speed-plan type for every model, and what a model's plans measure (its :class:`PlanSpec`).

For speeds v_i per segment (lengths D_i) and N trips a day (the report's Task 3.1)::

    trip time       t = sum_i D_i / v_i                             [h]
    daily hours     T_i = N D_i / v_i                               [h]
    per axis        A_c(8) = k_c sqrt(sum_i a_wc,i^2 T_i / 8 h)     (ISO 2631-1 Annex B)
    daily exposure  A(8) = max_c A_c(8)                             (EU 2002/44/EC Annex B;
                                                                     ISO 2631-1 7.2)

a_wc,i the rms of axis c's output weighted by its ISO 2631-1 weighting on segment i and
k_c its factor (z: Wk, k = 1; x, y: Wd, k = 1.4, seated).  A quarter car has one axis, z
(its body's Wk-weighted acceleration); with an 8 h day A(8) is then the report's time
average (Eq. 27).  The eVDV of an axis is (sum_i (1.4 k_c a_wc,i)^4 T_i)^(1/4) (BS 6841;
ISO 2631-1 6.3.2; :func:`~suspopt.metrics.iso2631.estimated_vdv`), the plan's the larger.

A model other than the quarter car (whose convex program has its own evaluation,
:mod:`.evaluation`) is planned from its :class:`PlanSpec`: the exposure axes as
:class:`~.rule_response.Channel` s (factor k^2), the per-segment limits' channels (tyre
force as ratio^2 to the static wheel load, travel), a response on fixed rules
(:mod:`.rule_response`) and the lowest speed considered.  :func:`plan_spec` finds a
model's spec in a registry by type (a LinearModel's from its exposure axes and output
names: :mod:`.linear_plan`; the half car's: :mod:`.half_car_plan`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from ..errors import SuspoptError, check_positive
from ..metrics.iso2631 import REFERENCE_DURATION_HOURS, estimated_vdv
from ..units import KMH
from .plan_table import plan_frame
from .route import Route
from .segment_response import road_key

__all__ = ["SpeedPlan", "OptimalSpeedPlan", "PlanSpec", "PLAN_STATUSES", "plan_status",
           "plan_spec", "register_plan_spec", "plan_from_mean_squares", "kinds_of",
           "evaluate_spec", "spec_mean_squares", "LIMIT_GROUPS", "has_plan_spec",
           "speeds_to_array", "check_route", "VERIFY_TOLERANCE", "plan_checks", "plan_message",
           "spec_caps", "finish_plan"]

#: A plan is verified when no limit is exceeded by more than this (relative) [-].
VERIFY_TOLERANCE = 1e-6

#: What a plan's own evidence proves, in one vocabulary for every model (a certificate's
#: ``status``, the plans table's ``status`` column; see :func:`plan_status`).
PLAN_STATUSES = ("global", "feasible", "limits not met")

#: The per-segment limits of :class:`~.limits.Limits` and the kind of output each bounds.
LIMIT_GROUPS = ("segment_rms_limit", "tyre_force_ratio_limit", "travel_rms_limit")

#: Keys of :meth:`SpeedPlan.to_dict` that a quarter car's plan leaves out (its dict
#: predates them; its one axis is z: the values are in the plan's attributes).
_AXIS_KEYS = ("exposure_axes", "binding_axis", "segment_axis_rms",
              "segment_axle_tyre_force_ratio", "segment_axle_travel_rms", "vdv_axes",
              "exposure_point")


def plan_status(success: bool, certified_global: bool) -> str:
    """``"global"`` when the plan meets every limit (``success``, re-evaluated by the model)
    and its certificate proves it optimal (relative duality gap <= 1e-6); ``"feasible"``
    when it meets every limit without that proof; ``"limits not met"`` otherwise."""
    if not success:
        return "limits not met"
    return "global" if certified_global else "feasible"


@dataclasses.dataclass(frozen=True)
class SpeedPlan:
    """A speed plan on a route and what it causes (module notes), for every model.

    Attributes
    ----------
    speeds_kmh, segment_hours : dict
        Speed [km/h] and daily hours [h] per segment.
    segment_weighted_rms : dict
        max_c k_c a_wc per segment [m/s^2] (the quarter car's a_w).
    segment_tyre_force_ratio, segment_travel_rms : dict or None
        The largest rms wheel force / static wheel load [-] and rms travel [m] per
        segment over the model's tyre-force and travel outputs (None: the model has none).
    trip_hours, trips_per_day : float
        One trip [h]; trips driven a day (fractional or whole).
    exposure : float
        A(8) = max_c A_c(8) [m/s^2].
    exposure_axes : dict
        {axis: k_c A_c(8)} [m/s^2] (default {"z": exposure}).
    binding_axis : str
        The axis that gives A(8).
    segment_axis_rms : dict
        {axis: {segment: k_c a_wc}} [m/s^2].
    segment_axle_tyre_force_ratio, segment_axle_travel_rms : dict or None
        Per axle ({"front": ..., "rear": ...}) or per output, where the model has several.
    vdv_axes : dict
        eVDV per axis [m/s^1.75].
    exposure_point : str or None
        Where the exposure is measured ("seat", ...), None when the axes' outputs say it.
    model : str or None
        The model's name in the plan's dict (None: the quarter car, whose dict has no axis
        keys).
    """

    speeds_kmh: dict
    segment_weighted_rms: dict
    segment_hours: dict
    segment_tyre_force_ratio: dict | None
    segment_travel_rms: dict | None
    trip_hours: float
    trips_per_day: float
    exposure: float
    exposure_axes: dict | None = None
    binding_axis: str | None = None
    segment_axis_rms: dict | None = None
    segment_axle_tyre_force_ratio: dict | None = None
    segment_axle_travel_rms: dict | None = None
    vdv_axes: dict | None = None
    exposure_point: str | None = None
    model: str | None = None

    def __post_init__(self):
        if self.exposure_axes is None:  # one axis, z: the quarter car
            set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
            names = list(self.segment_hours)
            set_("exposure_axes", {"z": float(self.exposure)})
            set_("segment_axis_rms", {"z": dict(self.segment_weighted_rms)})
            set_("vdv_axes", {"z": estimated_vdv([self.segment_weighted_rms[n] for n in names],
                                                 [self.segment_hours[n] for n in names])})
        if self.binding_axis is None:
            object.__setattr__(self, "binding_axis",
                               max(self.exposure_axes, key=self.exposure_axes.get))

    @property
    def vdv_estimate(self) -> float:
        """The day's eVDV [m/s^1.75]: the largest axis's (EU 2002/44/EC action and limit
        values 9.1 and 21 m/s^1.75)."""
        return float(max(self.vdv_axes.values()))

    def to_frame(self):
        """One row per segment, with units (:func:`suspopt.trips.plan_table.plan_frame`)."""
        return plan_frame(self)

    def to_dict(self) -> dict:
        """Plain JSON-ready dict (``exposure`` also as ``exposure_a8``, and ``vdv_estimate``;
        with the axis keys and ``model`` for every model but the quarter car)."""
        d = dataclasses.asdict(self)
        model = d.pop("model")
        if model is None:
            for k in _AXIS_KEYS:
                d.pop(k)
        d["exposure_a8"] = d["exposure"]
        d["vdv_estimate"] = self.vdv_estimate
        if model is not None:
            d["model"] = model
        return d


@dataclasses.dataclass(frozen=True)
class OptimalSpeedPlan(SpeedPlan):
    """A speed plan found by :func:`~suspopt.trips.optimise.optimise_speeds` (a
    :class:`SpeedPlan` plus solver facts).

    Attributes
    ----------
    success : bool
        True when the plan, re-evaluated by the model, meets every limit (scipy.optimize
        style); no default.
    message : str
        What was found, or which limit the plan exceeds.
    certificate : dict
        ``global`` (True only with a proven bound within a relative gap of 1e-6 on a
        verified plan), ``status`` ("global", "feasible", "limits not met":
        :func:`plan_status`), ``method``, the optimality evidence (``duality_gap_hours``,
        ``relative_gap``, ``lower_bound_trip_hours``, multipliers), ``verified`` (the plan
        re-evaluated by the model against the limits), ``binding_axis``.
    limits : dict
        The limits the plan was solved under (None where not set).
    whole_trips : bool
        Whether ``trips_per_day`` is a whole number of trips.
    """

    success: bool = dataclasses.field(kw_only=True)
    message: str = dataclasses.field(default="", kw_only=True)
    certificate: dict = dataclasses.field(default_factory=dict, kw_only=True)
    limits: dict = dataclasses.field(default_factory=dict, kw_only=True)
    whole_trips: bool = dataclasses.field(default=False, kw_only=True)


@dataclasses.dataclass(frozen=True)
class PlanSpec:
    """What a model's plans measure and how (module notes).

    ``dose``: {axis: Channel} (factor k^2); ``limit_channels``: {name: Channel} of the
    per-segment responses (tyre force ratios, travel); ``groups``: {limit name (of
    :data:`LIMIT_GROUPS`): (channel names it caps)}; ``breakdown``: {"tyre" | "travel":
    {label: channel name}}; ``response(roads, v_lo, channels)`` ->
    :class:`~.rule_response.RuleResponse`; ``min_speed`` [m/s]; ``who``: the model in
    messages ("the half car"); ``reported_axes``: axes always in ``exposure_axes`` (0 when
    absent); ``exposure_point``, ``model``: as in :class:`SpeedPlan`; ``method_axes``: the
    axes in the certificate's method; ``reference``: optional (road, v, channel) -> the
    model's mean square on its own default rule (the certificate's
    ``default_rule_relative_difference``); ``references``: optional (road, v, channels) ->
    the same for several channels at once (one call of the model); ``design_fields``:
    the fields a codesign may design, ``default_box()``: its default box (None: bounds
    are required),
    ``check_design(field, label, value)``: SuspoptError unless value is admissible;
    ``power_law_exact``: every mean square is E[y^2](v) = v^(w-1) E[y^2](1 m/s) exactly on a
    power-law road (one wheel input: no delays; :mod:`.rule_response`), so its plans on
    roads with w >= 2 are the convex program (:mod:`.convex_plan`).
    """

    dose: dict
    limit_channels: dict
    groups: dict
    breakdown: dict
    response: Callable
    min_speed: float
    who: str
    model: str
    reported_axes: tuple = ()
    exposure_point: str | None = None
    method_axes: str = "the model's exposure axes"
    reference: Callable | None = None
    references: Callable | None = None
    design_fields: tuple = ()
    default_box: Callable | None = None
    check_design: Callable | None = None
    power_law_exact: bool = False

    def channels(self) -> tuple[list, dict]:
        """(channels, {name: index}) of every response a plan reports, doses first
        (dose channels named ``axis_<axis>``)."""
        named = {f"axis_{k}": c for k, c in self.dose.items()} | dict(self.limit_channels)
        return list(named.values()), {n: i for i, n in enumerate(named)}

    def binding_note(self, axis: str) -> str:
        """The message's note on the binding axis."""
        if self.exposure_point is not None:
            return f"; binding axis {axis} at the {self.exposure_point}"
        return f"; binding axis {axis} ({self.dose[axis].output})"


_SPECS: dict[type, Callable] = {}


def register_plan_spec(cls: type, builder: Callable) -> None:
    """Plans of models of type ``cls`` (and subclasses) use ``builder(model) -> PlanSpec``."""
    _SPECS[cls] = builder


def has_plan_spec(model) -> bool:
    """Whether a :class:`PlanSpec` builder is registered for ``model``'s type."""
    return any(cls in _SPECS for cls in type(model).__mro__)


def plan_spec(model) -> PlanSpec:
    """The :class:`PlanSpec` of ``model`` (by its type's registered builder), else
    SuspoptError naming the type."""
    for cls in type(model).__mro__:
        if cls in _SPECS:
            return _SPECS[cls](model)
    raise SuspoptError(f"no speed plan is known for a {type(model).__name__}; give a "
                       "so.LinearModel with exposure axes (or a QuarterCar / HalfCar)")


def speeds_to_array(route: Route, speeds_kmh) -> np.ndarray:
    """Speeds [km/h] by segment name or in route order -> array in route order, checked
    against each segment's speed limit."""
    if isinstance(speeds_kmh, Mapping):
        unknown = sorted(set(speeds_kmh) - set(route.names))
        if unknown:
            raise SuspoptError(f"speeds_kmh names segment {unknown[0]!r}, which is not on the "
                               f"route; segments: {', '.join(route.names)}")
        missing = [n for n in route.names if n not in speeds_kmh]
        if missing:
            raise SuspoptError(f"speeds_kmh has no speed for segment {missing[0]!r}")
        vals = [speeds_kmh[n] for n in route.names]
    elif isinstance(speeds_kmh, Sequence | np.ndarray) and not isinstance(speeds_kmh,
                                                                           str | bytes):
        try:
            vals = list(np.asarray(speeds_kmh, dtype=float).ravel())
        except (TypeError, ValueError):
            raise SuspoptError(f"speeds_kmh = {speeds_kmh!r} must hold numbers [km/h]") from None
        if len(vals) != len(route.segments):
            raise SuspoptError(f"speeds_kmh has {len(vals)} values; the route has "
                               f"{len(route.segments)} segments ({', '.join(route.names)})")
    else:
        raise SuspoptError(f"speeds_kmh = {speeds_kmh!r} must be a mapping segment -> km/h or "
                           "a sequence of numbers in route order")
    for name, v in zip(route.names, vals, strict=True):
        if isinstance(v, bool | np.bool_ | str) or np.ndim(v) != 0:
            raise SuspoptError(f"speed on segment {name!r} = {v!r} must be one number [km/h]")
        check_positive(f"speed on segment {name!r}", v, " [km/h]")
    out = np.asarray(vals, dtype=float)
    for name, v, seg in zip(route.names, out, route.segments, strict=True):
        if v > seg.speed_limit / KMH * (1 + 1e-12):
            raise SuspoptError(f"speed on segment {name!r} = {float(v)!r} km/h exceeds its "
                               f"speed limit {seg.speed_limit / KMH:g} km/h")
    return out


def kinds_of(route, v_lo):
    """(kind of each segment, first segment of each kind): equal road and speed bounds."""
    index = {}
    keys = [(road_key(s.road), float(lo), float(s.speed_limit))
            for s, lo in zip(route.segments, v_lo, strict=True)]
    kind = np.array([index.setdefault(k, len(index)) for k in keys])
    return kind, np.unique(kind, return_index=True)[1]


def _per_segment(names, values):
    return dict(zip(names, map(float, values), strict=True))


def _largest(names, rms, index, group: dict):
    """(max over the group's channels per segment, {label: per segment}) or (None, None)."""
    if not group:
        return None, None
    per = {label: rms[index[c]] for label, c in group.items()}
    top = np.max(np.stack(list(per.values())), axis=0)
    return _per_segment(names, top), {k: _per_segment(names, v) for k, v in per.items()}


def plan_from_mean_squares(spec: PlanSpec, route, v_kmh, ms, trips) -> SpeedPlan:
    """The :class:`SpeedPlan` of speeds [km/h] with the channels' mean squares ``ms``
    (C, n_seg) (:meth:`PlanSpec.channels` order) and ``trips`` a day."""
    _, index = spec.channels()
    names = route.names
    lengths = np.array([s.length for s in route.segments])
    seg_trip = lengths / (v_kmh * KMH) / 3600.0
    hours = trips * seg_trip
    rms = np.sqrt(np.maximum(ms, 0.0))
    axis_rms = {a: rms[index[f"axis_{a}"]] for a in spec.dose}
    for a in spec.reported_axes:
        axis_rms.setdefault(a, np.zeros(len(names)))
    order = list(dict.fromkeys([*spec.reported_axes, *spec.dose]))
    axes = {a: float(np.sqrt(np.sum(axis_rms[a] ** 2 * hours) / REFERENCE_DURATION_HOURS))
            for a in order}
    binding = max(order, key=lambda a: (axes[a], -order.index(a)))
    tf, tf_each = _largest(names, rms, index, spec.breakdown.get("tyre", {}))
    tr, tr_each = _largest(names, rms, index, spec.breakdown.get("travel", {}))
    return SpeedPlan(
        speeds_kmh=_per_segment(names, v_kmh),
        segment_weighted_rms=_per_segment(names, np.max(np.stack([axis_rms[a] for a in order]),
                                                        axis=0)),
        segment_hours=_per_segment(names, hours),
        segment_tyre_force_ratio=tf, segment_travel_rms=tr,
        trip_hours=float(seg_trip.sum()), trips_per_day=float(trips),
        exposure=max(axes.values()), exposure_axes=axes, binding_axis=binding,
        segment_axis_rms={a: _per_segment(names, axis_rms[a]) for a in order},
        segment_axle_tyre_force_ratio=tf_each, segment_axle_travel_rms=tr_each,
        vdv_axes={a: estimated_vdv(axis_rms[a], hours) for a in order},
        exposure_point=spec.exposure_point, model=spec.model)


def check_route(spec: PlanSpec, route) -> None:
    """A Route of scalar power-law roads whose speed limits exceed the spec's lowest speed."""
    if not isinstance(route, Route):
        raise SuspoptError(f"route must be a Route, got {type(route).__name__}")
    for s in route.segments:
        if road_key(s.road)[0] != "power":
            raise SuspoptError(f"segment {s.name!r}: {spec.who}'s speed plans need a scalar "
                               "power-law road (PowerLawRoad); tabulated roads are for the "
                               "quarter car")


def spec_mean_squares(spec: PlanSpec, route, v) -> np.ndarray:
    """Every plan channel's mean square per segment at speeds v [m/s] (C, n_seg), each
    segment on the fixed rule of its lowest speed min(min_speed, v)."""
    channels, _ = spec.channels()
    v_lo = np.minimum(spec.min_speed, v)
    kind, first = kinds_of(route, v_lo)
    resp = spec.response([route.segments[i].road for i in first], v_lo[first], channels)
    out = np.empty((len(channels), v.size))
    for k in range(first.size):
        sel = kind == k
        out[:, sel] = resp.evaluate(k, v[sel])[0]
    return out


def evaluate_spec(spec: PlanSpec, route, speeds_kmh, trips_per_day=None) -> SpeedPlan:
    """Exposure, trips and per-segment responses of a given plan of the spec's model."""
    check_route(spec, route)
    v_kmh = speeds_to_array(route, speeds_kmh)
    lengths = np.array([s.length for s in route.segments])
    trip = float(np.sum(lengths / (v_kmh * KMH))) / 3600.0
    trips = route.driving_hours / trip
    if trips_per_day is not None:
        check_positive("trips_per_day", trips_per_day)
        if trips_per_day > trips * (1 + 1e-12):
            raise SuspoptError(f"trips_per_day = {trips_per_day!r} needs more than the "
                               f"{route.driving_hours:g} h driving day (at most {trips:.4g})")
        trips = float(trips_per_day)
    ms = spec_mean_squares(spec, route, v_kmh * KMH)
    if not np.all(np.isfinite(ms)):
        raise SuspoptError(f"{spec.who}'s responses are not finite at these speeds")
    return plan_from_mean_squares(spec, route, v_kmh, ms, trips)


def plan_checks(plan, limits) -> dict:
    """{check: (value, limit)} of a plan re-evaluated by the model: A(8), each per-segment
    limit set (its largest segment), and eVDV with a VDV limit."""
    checks = {"exposure_a8": (plan.exposure, limits.exposure_limit)}
    for name, attr in (("segment_rms_limit", "segment_weighted_rms"),
                       ("tyre_force_ratio_limit", "segment_tyre_force_ratio"),
                       ("travel_rms_limit", "segment_travel_rms")):
        if getattr(limits, name) is not None:
            checks[name] = (max(getattr(plan, attr).values()), getattr(limits, name))
    if limits.vdv_limit is not None:
        checks["vdv_estimate"] = (plan.vdv_estimate, limits.vdv_limit)
    return checks


def plan_message(plan, limits, cert: dict, checks: dict) -> str:
    """The message of a plan, from its verification: what it reaches and how proven, or,
    when the re-evaluated plan exceeds a limit, which one and by how much.

    ``checks`` is {check: (value, limit)}; ``cert`` carries ``verified`` and ``global``.
    """
    evdv = f", eVDV = {plan.vdv_estimate:.4g} m/s^1.75" if limits.vdv_limit is not None else ""
    head = f"{plan.trips_per_day:.4g} trips/day at A(8) = {plan.exposure:.4g} m/s^2{evdv}"
    if not cert["verified"]:
        name, (value, lim) = max(checks.items(), key=lambda kv: kv[1][0] / kv[1][1])
        return (f"{head}: verification failed, the plan exceeds {name} = {lim:g} by "
                f"{100 * (value / lim - 1):.3g} % (re-evaluated by the model); not a valid "
                "plan")
    if cert["global"]:
        proof = "certified global optimum"
    elif "not_global_because" in cert:
        proof = f"not certified: {cert['not_global_because']}"
    else:
        proof = "best of several local optima"
    return f"{head} ({proof})"


def spec_caps(spec: PlanSpec, limits, index: dict) -> dict:
    """{channel index: mean-square cap} of the per-segment limits; SuspoptError for a limit
    whose outputs the model lacks."""
    caps = {}
    for name in LIMIT_GROUPS:
        value = getattr(limits, name)
        if value is None:
            continue
        chans = spec.groups.get(name, ())
        if not chans:
            need = {"tyre_force_ratio_limit": "a tyre force ('tyre_force' or "
                    "'<wheel>_tyre_force')", "travel_rms_limit": "a suspension travel "
                    "('travel' or '<wheel>_travel')"}.get(name, "an exposure axis")
            raise SuspoptError(f"{name} = {value:g} needs {need} output; {spec.who} has "
                               "none (give the output, or leave the limit unset)")
        for c in chans:
            caps[index[c]] = value ** 2
    return caps


def finish_plan(spec: PlanSpec, plan: SpeedPlan, limits, cert: dict, whole_trips: bool,
                route=None) -> OptimalSpeedPlan:
    """The :class:`OptimalSpeedPlan` of a spec's plan (re-evaluated by the model) and its
    certificate: ``verified`` against every limit (:func:`plan_checks`, to
    :data:`VERIFY_TOLERANCE`), ``global`` only for a verified plan, ``status``
    (:func:`plan_status`), the message; with ``route`` and the spec's ``reference``, the
    certificate's ``default_rule_relative_difference``."""
    checks = plan_checks(plan, limits)
    worst = max(val / lim - 1.0 for val, lim in checks.values())
    cert["verified"] = bool(worst <= VERIFY_TOLERANCE)
    cert["max_relative_limit_excess"] = float(worst)
    cert["plan"] = "fastest whole trips" if whole_trips else "fractional trips"
    cert["binding_axis"] = plan.binding_axis
    if plan.exposure_point is not None:
        cert["exposure_point"] = plan.exposure_point
    if spec.reference is not None and route is not None:
        cert["default_rule_relative_difference"] = _default_difference(spec, route, plan)
    cert["global"] = bool(cert["global"] and cert["verified"])
    cert["status"] = plan_status(cert["verified"], cert["global"])
    msg = plan_message(plan, limits, cert, checks) + _binding_text(spec, plan, limits)
    return OptimalSpeedPlan(**{k: getattr(plan, k) for k in plan.__dataclass_fields__},
                            success=cert["verified"], message=msg, certificate=cert,
                            limits=limits.to_dict(), whole_trips=bool(whole_trips))


def _binding_text(spec: PlanSpec, plan: SpeedPlan, limits) -> str:
    """The message's note on the binding axis: the axis when the A(8) limit binds (the
    plan's A(8) within 1e-6 of it), else that it does not (speed limits or per-segment
    limits hold the plan; the highest axis is ``plan.binding_axis``)."""
    if not plan.binding_axis:
        return ""
    limit = getattr(limits, "exposure_limit", None)
    if limit is not None and plan.exposure >= limit * (1.0 - 1e-6):
        return spec.binding_note(plan.binding_axis)
    return "; the A(8) limit does not bind"


def _default_difference(spec: PlanSpec, route, plan) -> float:
    """Largest relative difference of the plan's exposure-axis mean squares from the
    model's own default rule at the plan's speeds [-] (every axis of a segment in one call
    where the spec has ``references``)."""
    worst = 0.0
    axes = list(spec.dose)
    try:
        for s in route.segments:
            v = plan.speeds_kmh[s.name] * KMH
            chans = [spec.dose[a] for a in axes]
            refs = spec.references(s.road, v, chans) if spec.references is not None else \
                [spec.reference(s.road, v, ch) for ch in chans]
            for axis, ref in zip(axes, refs, strict=True):
                mine = plan.segment_axis_rms[axis][s.name] ** 2
                if ref > 0:
                    worst = max(worst, abs(mine - ref) / ref)
    except SuspoptError:  # pragma: no cover - a speed outside the default rule's range
        return math.nan
    return float(worst) if math.isfinite(worst) else math.inf
