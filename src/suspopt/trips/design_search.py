"""Co-design of any model planned from its exposure axes: the fields in a box and the
certified speed plan (issue 10's half-car codesign, for every :class:`~.plan.PlanSpec`).

The half car designs its front and rear springs and dampers (4-D) and its seat (6-D)
(its box :func:`~suspopt.models.half_car.default_half_car_box`, the model's
:meth:`~suspopt.models.linear.LinearModel.plan_facts`); a
:class:`~suspopt.models.linear.LinearModel` any of its fields within their ranges.  The
outer problem maximises, over the design theta in a box, the optimal trip count of the
inner plan (:mod:`.decomposition`, all its limits).  It is not convex and each inner plan
costs a multiplier search, so the search is deliberately coarse:

1. a scan of the box: a full grid of ``scan_points`` per axis up to four fields, a
   scrambled Sobol sample (scipy.stats.qmc; Owen 1998) of ``samples`` designs beyond,
   each design's inner plan solved without its proof (the grid minimisation only);
2. a compass (pattern) search (Kolda, Lewis & Torczon, SIAM Review 45, 2003) from each
   of the ``starts`` best scanned designs that are local maxima of the scan (no
   neighbour on the grid better; the best designs of a Sobol sample), the step halved
   from a quarter of the box down to ``min_step`` of it, the same unproven inner plan;
   the best design found, never worse than any scanned one;
3. the final design's plan and the nominal design's plan solved and certified by
   :func:`~.decomposition.optimise_spec`.

The scan is sized before it starts: its designs count against the memory budget
(:mod:`suspopt.budget`) and at most :data:`MAX_SCAN_DESIGNS` designs are scanned (each
is one multiplier search of about a second), refused beyond with
:class:`~suspopt.errors.ResourceLimitError`.

What is proven: the final design's speed plan (``certificate["inner"]``).  The design
is a local optimum of a scan and compass searches (``certificate["global"]`` False);
``success`` needs the best compass search to end at its smallest step without
improvement and the final plan verified.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import numpy as np

from .._progress import check_progress, progress_bar
from ..budget import check_memory
from ..errors import InfeasibleError, ResourceLimitError, SuspoptError
from .decomposition import PlanSetup, optimise_spec
from .limits import Limits
from .plan import plan_spec

__all__ = ["DesignSearchResult", "codesign_spec", "covers", "MAX_SCAN_DESIGNS",
           "HalfCarCodesignResult"]

#: Most designs one codesign scan may hold [-]: each is one multiplier search of its
#: speed plan (about 0.5-4 s on a 2-core machine), so 10,000 take hours.
MAX_SCAN_DESIGNS = 10_000

@dataclasses.dataclass(frozen=True)
class DesignSearchResult:
    """A design and its certified plan (module notes).

    ``design`` {field: value [SI]}; ``plan`` the final design's
    :class:`~.plan.OptimalSpeedPlan`; ``nominal_trips_per_day``;
    ``success`` (no default), ``message``, ``certificate`` (``global`` False, ``scan``,
    ``evaluations``, ``inner`` the plan's certificate).
    """

    design: dict
    plan: object
    nominal_trips_per_day: float
    success: bool
    message: str
    certificate: dict

    @property
    def trips_per_day(self) -> float:
        """Trips per day of the design with its certified plan."""
        return self.plan.trips_per_day

    @property
    def speeds_kmh(self) -> dict:
        """Speed per segment [km/h]."""
        return self.plan.speeds_kmh

    def to_dict(self) -> dict:
        """Plain JSON-ready dict (design fields at the top level, the plan under ``plan``)."""
        plan = self.plan.to_dict()
        return {**self.design, "model": plan["model"], "speeds_kmh": plan["speeds_kmh"],
                "trips_per_day": plan["trips_per_day"], "exposure_a8": plan["exposure"],
                "binding_axis": plan["binding_axis"], "exposure_axes": plan["exposure_axes"],
                "nominal_trips_per_day": self.nominal_trips_per_day,
                "success": self.success, "message": self.message,
                "certificate": self.certificate, "plan": plan}


#: The one design-search result under issue 10's name (scripts written for it still run).
HalfCarCodesignResult = DesignSearchResult


def _check_box(spec, bounds):
    if not isinstance(bounds, Mapping) or not bounds:
        raise SuspoptError(f"bounds = {bounds!r} must be a non-empty mapping field -> (lo, hi)")
    allowed = spec.design_fields
    lo, hi = [], []
    for f, pair in bounds.items():
        if f not in allowed:
            raise SuspoptError(f"bounds names {f!r}; a {spec.model} codesign designs "
                               f"{', '.join(allowed)}")
        try:
            a, b = (float(x) for x in pair)
        except (TypeError, ValueError):
            raise SuspoptError(f"bounds[{f!r}] = {pair!r} must be a pair (lo, hi)") from None
        spec.check_design(f, f"bounds[{f!r}] lower end", a)
        spec.check_design(f, f"bounds[{f!r}] upper end", b)
        if not b > a:
            raise SuspoptError(f"bounds[{f!r}] = ({a!r}, {b!r}): hi must exceed lo")
        lo.append(a)
        hi.append(b)
    return tuple(bounds), np.array(lo), np.array(hi)


class _Trips:
    """u in [0, 1]^d -> unproven optimal trips per day (0 where infeasible), memoised."""

    def __init__(self, model, route, limits, fields, lo, hi, tick=lambda: None):
        self.model, self.route, self.limits = model, route, limits
        self.fields, self.lo, self.span = fields, lo, hi - lo
        self.memo, self.tick = {}, tick

    def design(self, u):
        return {f: float(v) for f, v in zip(self.fields, self.lo + self.span * u, strict=True)}

    def __call__(self, u):
        key = tuple(np.round(u, 12))
        if key not in self.memo:
            try:
                setup = PlanSetup(plan_spec(self.model.replace(**self.design(u))), self.route,
                                  self.limits, prove=False)
                res = setup.solve()
                trips = 0.0 if res is None else self.route.driving_hours / res.trip
            except InfeasibleError:
                trips = 0.0
            self.memo[key] = trips
            self.tick()
        return self.memo[key]


def _check_scan_size(d, scan_points, samples, label):
    """Refuse a scan beyond :data:`MAX_SCAN_DESIGNS` designs or the memory budget, before
    anything is allocated (issue 16: ``--scan-points 300`` asked for 60 GiB)."""
    if d <= 4:
        count, what, arg = float(scan_points) ** d, f"{scan_points}^{d} grid", "scan_points"
        advice = (f"use scan_points <= {int(np.floor(MAX_SCAN_DESIGNS ** (1.0 / d) + 1e-9))} "
                  f"for {d} field(s) (the default 3 is usually enough; the compass search "
                  "refines)")
    else:
        count, what, arg = float(samples), f"{samples} Sobol designs", "samples"
        advice = f"use samples <= {MAX_SCAN_DESIGNS}"
    if count > MAX_SCAN_DESIGNS:
        raise ResourceLimitError(
            f"{arg} = {scan_points if d <= 4 else samples}: a {label} codesign scan of "
            f"{what} ({count:.3g} designs) is over the limit of {MAX_SCAN_DESIGNS} designs "
            f"(each is one multiplier search of its speed plan, about a second); {advice}")
    # per design: its point and grid coordinates, its value, its memo entry (key tuple,
    # boxed floats, dict slot)
    check_memory(count * (208.0 + 56.0 * d), f"a {label} codesign scan of {what}", advice)


def _scan(fun, d, scan_points, samples, seed):
    if d <= 4:
        axes = [np.linspace(0.0, 1.0, scan_points)] * d
        pts = np.stack([m.ravel() for m in np.meshgrid(*axes, indexing="ij")], axis=1)
        how = (f"{scan_points}-point" if d == 1 else "x".join([str(scan_points)] * d)) + " grid"
    else:
        from scipy.stats import qmc

        pts = qmc.Sobol(d, scramble=True, seed=seed).random(samples)
        how = f"{samples} scrambled Sobol designs"
    vals = np.array([fun(u) for u in pts])
    return pts, vals, how


def _starts(pts, vals, d, scan_points, starts):
    """Indices of the ``starts`` best scanned designs that are local maxima of the grid
    (no neighbour better; every design of a Sobol sample counts), best first."""
    order = np.argsort(-vals, kind="stable")
    if d > 4:
        return [int(i) for i in order[:starts] if vals[i] > 0]
    grid = vals.reshape((scan_points,) * d)
    padded = np.pad(grid, 1, mode="constant", constant_values=-np.inf)
    is_max = np.ones(grid.shape, bool)
    for shift in np.ndindex(*(3,) * d):
        if any(k != 1 for k in shift):
            is_max &= grid >= padded[tuple(slice(k, k + scan_points) for k in shift)]
    return [int(i) for i in order if is_max.flat[i] and vals[i] > 0][:starts]


def _compass(fun, u, best, step=0.25, min_step=1.0 / 64, budget=120):
    """Compass search: (u, trips, converged at the smallest step within ``budget`` new
    evaluations)."""
    start = len(fun.memo)
    while step >= min_step:
        if len(fun.memo) - start > budget:
            return u, best, False
        improved = False
        for j in range(u.size):
            for sgn in (1.0, -1.0):
                trial = u.copy()
                trial[j] = np.clip(trial[j] + sgn * step, 0.0, 1.0)
                if trial[j] == u[j]:
                    continue
                val = fun(trial)
                if val > best * (1 + 1e-9):
                    u, best, improved = trial, val, True
        if not improved:
            step *= 0.5
    return u, best, True


def covers(plan, search: str, local: bool) -> str:
    """What a codesign result proves, in words: its plan's certificate, how the design was
    found (``search``) and whether its local check passed (``local``); never global."""
    inner = ("is certified optimal for it (certificate inner)"
             if plan.success and plan.certificate.get("global") is True else
             "is NOT certified (see certificate inner)")
    found = "a local optimum" if local else "NOT shown to be a local optimum"
    return (f"the speed plan of the returned design {inner}; the design is {search}: "
            f"{found}, not proven global")


def _whole(name, value, least):
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | float | np.integer
                                                            | np.floating) \
            or not np.isfinite(value) or int(value) != value or value < least:
        raise SuspoptError(f"{name} = {value!r} must be a whole number >= {least}")
    return int(value)


def codesign_spec(model, route, limits: Limits, bounds=None, scan_points=3,
                  samples=32, seed=0, min_step=1.0 / 64, starts=2,
                  progress="auto") -> DesignSearchResult:
    """The fields in ``bounds`` that, with their certified plan, give the most trips per
    day (module notes).

    Parameters
    ----------
    model : HalfCar or LinearModel
        The nominal design (scalar fields), planned by its :class:`~.plan.PlanSpec`.
    route : Route
    limits : Limits
        As :func:`suspopt.optimise_speeds`.
    bounds : mapping, optional
        {field: (lo, hi)} [SI] of the spec's ``design_fields``, each end within the
        field's range; default the spec's ``default_box`` (the half car's 4-D box; a
        LinearModel has none: give ``bounds``).
    scan_points : int
        Grid points per axis for up to four fields (default 3); at most
        :data:`MAX_SCAN_DESIGNS` designs in all.
    samples : int
        Sobol designs for more than four fields (default 32).
    seed : int
        The Sobol sample's seed.
    min_step : float
        The compass search's smallest step, a fraction of each axis's range.
    starts : int
        Compass searches, from the best scanned designs that are local maxima of the
        scan (default 2).
    progress : True, False or "auto"
        A tqdm bar on stderr of the designs evaluated (``"auto"``: after 1 s, when
        stderr is a terminal; :mod:`suspopt._progress`).

    Returns
    -------
    DesignSearchResult

    Raises
    ------
    ResourceLimitError
        The scan is over :data:`MAX_SCAN_DESIGNS` designs or the memory budget.
    """
    spec = plan_spec(model)
    scan_points = _whole("scan_points", scan_points, 2)
    samples, starts = _whole("samples", samples, 1), _whole("starts", starts, 1)
    if bounds is None:
        if spec.default_box is None:
            raise SuspoptError(f"codesign of {spec.who} needs bounds={{field: (lo, hi)}}; "
                               f"its fields: {', '.join(spec.design_fields)}")
        bounds = spec.default_box()
    fields, lo, hi = _check_box(spec, bounds)
    d = len(fields)
    _check_scan_size(d, scan_points, samples, spec.model)
    with progress_bar(check_progress(progress), "codesign", unit="design") as bar:
        fun = _Trips(model, route, limits, fields, lo, hi, bar.update)
        pts, vals, how = _scan(fun, d, scan_points, samples, seed)
        begin = _starts(pts, vals, d, scan_points, starts)
        if not begin:
            raise InfeasibleError(f"no scanned {spec.model} design meets the limits",
                                  best=None)
        u, best, converged, runs = None, -np.inf, False, []
        for i in begin:  # a search from each start (never below it); keep the best end
            u_i, best_i, conv_i = _compass(fun, pts[i].copy(), float(vals[i]),
                                           min_step=min_step)
            runs.append({"start": fun.design(pts[i]), "end": fun.design(u_i),
                         "trips_per_day": float(best_i), "converged": bool(conv_i)})
            if best_i > best:
                u, best, converged = u_i, float(best_i), bool(conv_i)
    design = fun.design(u)
    plan = optimise_spec(plan_spec(model.replace(**design)), route, limits)
    nominal = optimise_spec(spec, route, limits)
    return _result(design, plan, nominal, {
        "how": how, "starts": len(begin), "scan_best": float(vals[begin[0]]), "best": best,
        "runs": runs, "evaluations": len(fun.memo), "converged": converged,
        "at_bounds": [f for f, x in zip(fields, u, strict=True) if x <= 0 or x >= 1]})


def _result(design, plan, nominal, found) -> DesignSearchResult:
    """The result of the search ``found`` (module notes)."""
    how, n, converged = found["how"], found["starts"], found["converged"]
    ok = bool(converged and plan.success)
    cert = {"global": False,
            "covers": covers(plan, f"the best of a {how} scan of the box (unproven "
                                   f"inner plans) and {n} compass search(es)", converged),
            "method": f"scan ({how}) of the box with unproven inner plans, then a compass "
                      f"search from each of its {n} best local maxima; the final "
                      "and nominal plans certified by optimise_speeds",
            "scan_best_trips_per_day": found["scan_best"],
            "refined_trips_per_day": float(found["best"]), "compass_searches": found["runs"],
            "evaluations": found["evaluations"], "at_bounds": found["at_bounds"],
            "binding_axis": plan.binding_axis, "inner": plan.certificate}
    msg = (f"{', '.join(f'{k} = {v:.6g}' for k, v in design.items())}: "
           f"{plan.trips_per_day:.4g} trips/day (nominal design {nominal.trips_per_day:.4g}); "
           f"binding axis {plan.binding_axis}; design: best of a {how} scan and "
           f"{n} compass search(es), not proven global")
    if not converged:
        msg += "; the compass search ran out of evaluations before its smallest step"
    if not plan.success:
        msg += f"; {plan.message}"
    elif converged:
        msg += "; its speed plan certified"
    return DesignSearchResult(design=design, plan=plan,
                              nominal_trips_per_day=float(nominal.trips_per_day),
                              success=ok, message=msg, certificate=cert)
