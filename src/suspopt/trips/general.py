"""The non-convex speed-plan path: SLSQP with JAX gradients from several starts.

Used where the convex program does not apply (power-law roads with w < 2, tabulated
roads): the full model is evaluated at every speed.  Variables x = ln v.  The doses
are separable, sum_i a_i^2(v_i) tau_i(v_i), so their gradients are diagonal per
segment: one forward-mode derivative of every segment's mean square at once
(:func:`segment_slopes`), power-law segments stacked into one batched model call.
The certificate says ``global: False`` (local optima; their spread is reported).
"""

from __future__ import annotations

import numpy as np

from .._jax import jax, jit, jnp, x64
from .._progress import tick as progress_tick
from ..errors import InfeasibleError
from ..metrics.iso2631 import REFERENCE_DURATION_HOURS
from ..spectra.kernel import default_grid, mean_square, mean_squares
from .convex import GAP_TOLERANCE
from .duals import VDV_K
from .lagrangian import GRID_NODES, KindGrid, LagrangianResult, Problem, lowest_ratio, solve_problem
from .limits import Limits
from .segment_response import QuarterCarResponse, road_key

__all__ = ["general_speed_bounds", "general_plan", "solve_general", "segment_slopes",
           "lagrangian_problem"]

#: Routes up to this many segments get an SLSQP polish where the dual gap stays open.
_POLISH_MAX_SEGMENTS = 20


@jit
def _slopes(xs, qc, roads, omega, weights):
    out = []
    for x, road in zip(xs, roads, strict=True):
        def f(x, road=road):
            return mean_squares(qc, road, jnp.exp(x), omega, weights, ("sprung_accel",),
                                "Wk")[0]
        out.append(jax.jvp(f, (x,), (jnp.ones_like(x),)))
    return out


class _Groups:
    """A route's roads as model batches: power-law segments stacked, the others alone."""

    def __init__(self, route):
        segs = route.segments
        power = [i for i, s in enumerate(segs) if getattr(s.road, "is_power_law", False)
                 and np.ndim(s.road.waviness) == 0 and np.ndim(s.road.severity) == 0]
        self.index = [np.array(power)] if power else []
        self.roads = []
        if power:
            self.roads.append(jax.tree_util.tree_map(
                lambda *xs: np.stack([np.asarray(x, float) for x in xs]),
                *[segs[i].road for i in power]))
        for i in sorted(set(range(len(segs))) - set(power)):
            self.index.append(np.array(i))
            self.roads.append(segs[i].road)
        self.roads = tuple(self.roads)
        self.n = len(segs)


@x64
def segment_slopes(groups: _Groups, x, qc, grid):
    """Weighted mean square a_i^2 [m^2/s^4] of every segment at v = exp(x) [m/s] and its
    derivative d a_i^2 / d x_i (the Jacobian of the separable doses is diagonal)."""
    xs = tuple(jnp.asarray(x[ix], dtype=jnp.float64) for ix in groups.index)
    res = _slopes(xs, qc, groups.roads, jnp.asarray(grid.omega), jnp.asarray(grid.weights))
    a2, da2 = np.empty(groups.n), np.empty(groups.n)
    for ix, (val, der) in zip(groups.index, res, strict=True):
        a2[ix], da2[ix] = np.asarray(val), np.asarray(der)
    return a2, da2


def _evaluator(groups, qc, grid, lengths_h):
    """x -> ([dose, trip, dose4], their gradients (3, n)), remembering the last point
    (SLSQP asks for the objective, the constraints and their gradients at one x in turn).

    dose = sum a_i^2 tau_i [m^2/s^4 h], trip = sum tau_i [h], dose4 = sum a_i^4 tau_i
    (the eVDV's fourth-power dose, ISO 2631-1 / BS 6841), tau_i = D_i / v_i.
    """
    memo = {}

    def ev(x):
        key = np.asarray(x, float).tobytes()
        if key not in memo:
            memo.clear()
            x = np.asarray(x, float)
            a2, da2 = segment_slopes(groups, x, qc, grid)
            tau = lengths_h * np.exp(-x)
            val = np.array([np.sum(a2 * tau), np.sum(tau), np.sum(a2 ** 2 * tau)])
            jac = np.stack([(da2 - a2) * tau, -tau, (2.0 * a2 * da2 - a2 ** 2) * tau])
            memo[key] = (val, jac)
        return memo[key]
    return ev


def _admissible_top(ms_at, vs, good, caps):
    top = int(np.nonzero(good)[0].max())
    v_hi = vs[top]
    if top < len(vs) - 1:  # bisect between the admissible and the next speed
        a, b = vs[top], vs[top + 1]
        for _ in range(40):
            m = np.sqrt(a * b)
            ok = all(float(x) <= cap for x, (_n, cap) in zip(ms_at(m), caps.values(),
                                                               strict=True))
            a, b = (m, b) if ok else (a, m)
        v_hi = a
    bot = top
    while bot > 0 and good[bot - 1]:
        bot -= 1
    return vs[bot], v_hi


@x64
def general_speed_bounds(qc, route, limits: Limits, load, grid, n_grid=48):
    """Admissible speed interval [v_lo, v_hi] per segment for any road [m/s], from a log
    grid of speeds (one batched model evaluation) refined by bisection at the top end."""
    caps = limits.mean_square_caps(load)
    lo, hi = [], []
    for seg in route.segments:
        vs = np.geomspace(seg.speed_limit * 1e-3, seg.speed_limit, n_grid)
        if not caps:
            lo.append(vs[0])
            hi.append(vs[-1])
            continue
        keys = tuple(caps)

        def ms_at(v, seg=seg, keys=keys):
            r = mean_square(qc, seg.road, v, keys, grid=grid, weighting="Wk")
            return [np.asarray(r[k]) for k in keys]

        ms = ms_at(vs)
        good = np.all([m <= cap * (1 + 1e-12) for m, (_n, cap) in
                       zip(ms, caps.values(), strict=True)], axis=0)
        if not good.any():
            worst = {n: float(np.min(np.sqrt(m) / (load if key == "tyre_force" else 1.0)))
                     for (key, (n, _c)), m in zip(caps.items(), ms, strict=True)}
            nm = min(worst, key=lambda n: worst[n] / getattr(limits, n))
            raise InfeasibleError(f"{nm} = {getattr(limits, nm):g} cannot be met on segment "
                                  f"{seg.name!r} at any speed up to its limit; the lowest "
                                  f"value reached is {worst[nm]:.4g}", best=worst[nm])
        v_lo, v_hi = _admissible_top(ms_at, vs, good, caps)
        lo.append(v_lo)
        hi.append(v_hi)
    return np.array(lo), np.array(hi)


def _parts(ev, mode, hours, kcap, trips, v4):
    """x -> (objective, gradient, [(constraint >= 0, gradient)]) of one mode."""
    ref = REFERENCE_DURATION_HOURS

    def parts(x):
        (dose, trip, d4), (gd, gt, g4) = ev(x)
        cons = []
        if mode == "fractional":
            cons.append(((kcap * trip - hours * dose) / kcap, (kcap * gt - hours * gd) / kcap))
            if v4 is not None:
                cons.append(((v4 * trip - VDV_K * hours * d4) / v4,
                             (v4 * gt - VDV_K * hours * g4) / v4))
            return trip, gt, cons
        if mode == "fastest":
            cons = [((kcap - trips * dose) / kcap, -trips * gd / kcap),
                    ((hours - trips * trip) / hours, -trips * gt / hours)]
            if v4 is not None:
                cons.append(((v4 - trips * VDV_K * d4) / v4, -trips * VDV_K * g4 / v4))
            return trip, gt, cons
        if mode == "min_vdv":
            if trips is None:
                return (VDV_K * hours * d4 / trip / v4,
                        VDV_K * hours * (g4 * trip - d4 * gt) / trip ** 2 / v4, [])
            return (trips * VDV_K * d4 / v4, trips * VDV_K * g4 / v4,
                    [((hours - trips * trip) / hours, -trips * gt / hours)])
        if trips is None:  # min_exposure, fractional
            return (hours * dose / trip / ref, hours * (gd * trip - dose * gt) / trip**2 / ref,
                    [])
        return (trips * dose / ref, trips * gd / ref,
                [((hours - trips * trip) / hours, -trips * gt / hours)])
    return parts


def solve_general(qc, route, grid, v_lo, v_hi, limits: Limits, mode, trips=None,
                  n_random=4, seed=0, groups=None):
    """Non-convex plan by SLSQP with JAX gradients from several starts.

    mode "fractional": min trip time s.t. H sum a^2 tau <= 8 L^2 sum tau; "fastest": min
    trip time s.t. N sum a^2 tau <= 8 L^2, N sum tau <= H; "min_exposure": min of A(8)^2
    (fractional when trips is None, else N trips).  With a VDV limit "fractional" and
    "fastest" also impose eVDV <= V (1.4^4 3600 N sum a^4 tau <= V^4, ISO 2631-1 /
    BS 6841), and "min_vdv" minimises eVDV^4 / V^4 (under the time budget only).
    Returns (x, value, info) with x = None when no start was feasible.
    """
    grid = default_grid() if grid is None else grid
    groups = _Groups(route) if groups is None else groups
    lengths_h = np.array([s.length / 3600.0 for s in route.segments])
    ev = _evaluator(groups, qc, grid, lengths_h)
    parts = _parts(ev, mode, route.driving_hours, limits.exposure_cap, trips, limits.vdv_cap)
    return _multistart_slsqp(parts, v_lo, v_hi, n_random, seed)


def _kkt_residual(parts, best_x, xl, xh):
    """Relative residual of grad f = sum lambda_j grad g_j + bound normals (lambda >= 0)."""
    import scipy.optimize as so_opt

    f, g, cs = parts(best_x)
    g = np.asarray(g)
    cols = [np.asarray(cj) for cv, cj in cs if cv < 1e-7]
    eye = np.eye(best_x.size)
    # x_i >= xl_i has gradient +e_i, xh_i >= x_i has -e_i
    cols += [eye[i] for i in range(best_x.size) if best_x[i] <= xl[i] + 1e-9]
    cols += [-eye[i] for i in range(best_x.size) if best_x[i] >= xh[i] - 1e-9]
    if cols:
        _, resid = so_opt.nnls(np.array(cols).T, g)
    else:
        resid = float(np.linalg.norm(g))
    return float(resid / max(np.linalg.norm(g), 1e-300))


def _multistart_slsqp(parts, v_lo, v_hi, n_random, seed, starts=None):
    """SLSQP from several starts on parts(x) -> (f, grad f, [(g_j, grad g_j)]) (g >= 0);
    the best feasible local optimum, its KKT residual and the spread of the optima."""
    import scipy.optimize as so_opt

    n_cons = len(parts(np.log(v_hi))[2])
    constraints = [{"type": "ineq", "fun": (lambda x, j=j: float(parts(x)[2][j][0])),
                    "jac": (lambda x, j=j: np.asarray(parts(x)[2][j][1]))}
                   for j in range(n_cons)]
    xl, xh = np.log(v_lo), np.log(v_hi)
    rng = np.random.default_rng(seed)
    if starts is None:
        starts = [xh, np.maximum(xh - 0.7, xl), np.maximum(xh - 2.3, xl), 0.5 * (xl + xh)]
    starts = list(starts) + [xl + (xh - xl) * rng.uniform(0.3, 1.0, xh.size)
                             for _ in range(n_random)]
    found = []
    for x0 in starts:
        progress_tick("SLSQP starts")
        res = so_opt.minimize(lambda x: float(parts(x)[0]), x0,
                              jac=lambda x: np.asarray(parts(x)[1]),
                              bounds=list(zip(xl, xh, strict=True)), constraints=constraints,
                              method="SLSQP", options={"maxiter": 300, "ftol": 1e-13})
        x = np.clip(res.x, xl, xh)
        if all(c >= -1e-9 for c, _ in parts(x)[2]):
            found.append((float(parts(x)[0]), x))
    if not found:
        return None, np.inf, {"starts": len(starts), "feasible_starts": 0}
    found.sort(key=lambda t: t[0])
    best_val, best_x = found[0]
    info = {"starts": len(starts), "feasible_starts": len(found),
            "spread_of_local_optima": float(found[-1][0] - best_val),
            "kkt_residual": _kkt_residual(parts, best_x, xl, xh)}
    return best_x, best_val, info


def _infeasible(qc, route, grid, v_lo, v_hi, limits: Limits, trips, groups):
    """Raise InfeasibleError where not even one whole trip fits under the limits (the
    dual search found no plan): the lowest A(8) (or eVDV) the local search reaches.
    Where that value meets the limit the message says so (a plan the search missed)."""
    hours, limit, vdv = route.driving_hours, limits.exposure_limit, limits.vdv_limit
    args = (qc, route, grid, v_lo, v_hi, limits)
    _, best, _ = solve_general(*args, "min_exposure", trips=trips, groups=groups)
    best = float(np.sqrt(best))
    within = f" with even one whole trip in {hours:g} h"
    if best > limit:
        raise InfeasibleError(f"exposure_limit = {limit:g} m/s^2 cannot be met{within}: the "
                              f"lowest A(8) found is {best:.4g} m/s^2 (local search, not "
                              "proven)", best=best)
    if vdv is None:
        raise InfeasibleError(f"no plan of one whole trip in {hours:g} h was found under "
                              f"exposure_limit = {limit:g} m/s^2, although the local search "
                              f"reaches A(8) = {best:.4g} m/s^2 (not proven infeasible)",
                              best=best)
    _, b4, _ = solve_general(*args, "min_vdv", trips=trips, groups=groups)
    best = float((b4 * limits.vdv_cap) ** 0.25)
    together = "" if best > vdv else f" together with exposure_limit = {limit:g} m/s^2"
    raise InfeasibleError(f"vdv_limit = {vdv:g} m/s^1.75 cannot be met{together}{within}: "
                          f"the lowest eVDV found is {best:.4g} m/s^1.75 (local search, not "
                          "proven)", best=best)


_DAILY = (("exposure_limit", "A(8)", "m/s^2"), ("vdv_limit", "eVDV", "m/s^1.75"))


def _fractional_fallback(setup, limits: Limits, hours, kg: KindGrid):
    """Fractional trips where the dual search found no plan: proven infeasibility, or a
    feasible plan from the least daily values (:func:`~.lagrangian.lowest_ratio`).

    Fractional A(8) (eVDV) depends on the plan only through the time-weighted mean R of
    a^2 (a^4): the limit can be met iff min R <= 1 / p (:func:`lagrangian_problem`).
    Raises InfeasibleError when a proven lower bound of R exceeds that; returns a
    :class:`~.lagrangian.LagrangianResult` (lower bound: the trip at the top speeds)
    otherwise, the best candidate plan even where none meets every limit (the caller's
    verification then fails; no infeasibility is claimed).  ``kg``: the kinds' grid
    (:func:`_kind_grid`).
    """
    response, rows, x_lo, x_hi, seg_kind, seg_w = setup
    problem = lagrangian_problem(limits, hours, None)
    w_kind = np.bincount(seg_kind, weights=seg_w, minlength=len(rows))
    cands, facts = [kg.x[:, 0]], []
    for j, pw in enumerate(problem.power):
        x, r, r_lo, converged = lowest_ratio(response, kg, pw, w_kind)
        name, what, unit = _DAILY[j]
        lim = getattr(limits, name)
        reached = lim * (problem.p[j] * r) ** (0.5 / pw)
        if problem.p[j] * r_lo > 1.0:
            proven = lim * (problem.p[j] * r_lo) ** (0.5 / pw)
            raise InfeasibleError(
                f"{name} = {lim:g} {unit} cannot be met: the lowest {what} over all "
                f"admissible speeds is {reached:.4g} {unit} (proven >= {proven:.4g} {unit}: "
                "Dinkelbach's iteration with a proven per-segment lower bound)", best=reached)
        proven = lim * (problem.p[j] * max(r_lo, 0.0)) ** (0.5 / pw)
        facts.append(f"lowest {what} {reached:.4g} {unit} (proven >= {proven:.4g} {unit}"
                     + ("" if converged else "; the iteration stopped at its cap") + ")")
        cands.append(x)
    scored = []
    for x in cands:
        a2 = np.asarray(response.evaluate(rows, x[:, None])[0], float)[:, 0]
        trip, g = problem.residuals(w_kind, x, a2)
        scored.append((float(np.max(g)) / trip > 1e-12, float(np.max(g)) / trip, trip, x))
    feasible = [t for t in scored if not t[0]]
    _bad, _g, _t, x = min(feasible, key=lambda t: t[2]) if feasible else \
        min(scored, key=lambda t: t[1])
    xs = x[seg_kind]
    info = {"method_fallback": "least daily values (Dinkelbach) after the dual search "
                               "found no feasible multiplier: " + ", ".join(facts)}
    if not feasible:
        info["not_global_because"] = ("no plan meeting every daily limit was found (each "
                                      "limit alone can be met; not proven infeasible)")
    return LagrangianResult(x=xs, trip=float(np.sum(seg_w * np.exp(-xs))),
                            lower=float(np.sum(seg_w * np.exp(-x_hi[seg_kind]))),
                            rho=np.zeros(len(problem.power)),
                            mu=np.zeros(len(problem.power)), info={**info, "seg_w": seg_w})


def _decomposition(qc, route, grid, v_lo, v_hi):
    """(response, kind rows, ln bounds per kind, segment kinds, segment weights [h m/s]):
    segments with equal road and speed bounds form one kind."""
    keys = [(road_key(s.road), float(lo), float(hi))
            for s, lo, hi in zip(route.segments, v_lo, v_hi, strict=True)]
    index = {}
    seg_kind = np.array([index.setdefault(k, len(index)) for k in keys])
    first = np.unique(seg_kind, return_index=True)[1]
    response = QuarterCarResponse(qc, [route.segments[i].road for i in first], grid)
    seg_w = np.array([s.length / 3600.0 for s in route.segments])
    return (response, np.arange(len(first)), np.log(v_lo[first]), np.log(v_hi[first]),
            seg_kind, seg_w)


def lagrangian_problem(limits: Limits, hours, trips=None) -> Problem:
    """The A(8) (and eVDV) constraints as a :class:`~.lagrangian.Problem`.

    Fractional trips (``trips`` None): H sum a^2 tau <= K sum tau and
    VDV_K H sum a^4 tau <= V^4 sum tau (K = 8 h L^2).  ``trips`` = N whole trips: the
    fastest plan under N sum a^2 tau <= K and VDV_K N sum a^4 tau <= V^4 (whether it
    fits the day is the caller's check).
    """
    caps = [(1, limits.exposure_cap)]
    if limits.vdv_limit is not None:
        caps.append((2, limits.vdv_cap / VDV_K))
    power = tuple(pw for pw, _ in caps)
    if trips is None:
        return Problem(power, tuple(hours / cap for _, cap in caps), (1.0,) * len(caps),
                       (0.0,) * len(caps), True)
    return Problem(power, tuple(trips / cap for _, cap in caps), (0.0,) * len(caps),
                   (1.0,) * len(caps), False)


def _polish(qc, route, grid, v_lo, v_hi, limits, trips, res, groups):
    """A short SLSQP from the dual's plan where the gap is not closed (short routes):
    the better feasible plan's log speeds."""
    if res.relative_gap <= GAP_TOLERANCE or len(route.segments) > _POLISH_MAX_SEGMENTS:
        return res.x, False
    mode = "fractional" if trips is None else "fastest"
    lengths_h = np.array([s.length / 3600.0 for s in route.segments])
    ev = _evaluator(groups, qc, grid, lengths_h)
    parts = _parts(ev, mode, route.driving_hours, limits.exposure_cap, trips, limits.vdv_cap)
    starts = [res.x]
    if "multipliers" in res.info or "method_fallback" in res.info:
        # the dual's plan sits at the slow bounds (w < 2 roads): SLSQP from there may end
        # infeasible, so the usual starts near the top speeds are added
        xl, xh = np.log(v_lo), np.log(v_hi)
        starts += [xh, np.maximum(xh - 0.7, xl), np.maximum(xh - 2.3, xl), 0.5 * (xl + xh)]
    x, val, _ = _multistart_slsqp(parts, v_lo, v_hi, 0, 0, starts=starts)
    if x is not None and val < res.trip * (1 - 1e-12):
        return x, True
    return res.x, False


def _certificate(res, hours, trips, polished, x):
    trip = float(np.sum(np.exp(-x) * res.info["seg_w"]))
    gap = max(trip - res.lower, 0.0)
    cert = {"global": bool(np.isfinite(res.lower)),
            "method": "Lagrangian dual decomposition: per-segment global 1-D minimisation "
                      "over speed with a proven lower bound, bisection on the multipliers"
                      + (", SLSQP polish" if polished else ""),
            "duality_gap_hours": gap, "relative_gap": gap / trip if trip > 0 else np.inf,
            "lower_bound_trip_hours": float(res.lower),
            "multiplier_exposure": float(res.mu[0]) if res.mu.size else 0.0}
    if res.mu.size > 1:
        cert["multiplier_vdv"] = float(res.mu[1])
    if trips is None and res.lower > 0:
        cert["trips_per_day_upper_bound"] = hours / float(res.lower)
    cert.update({k: v for k, v in res.info.items() if k != "seg_w"})
    if not np.isfinite(res.lower):
        cert["not_global_because"] = "a road without a proven slope range: no lower bound"
    return cert


def _kind_grid(setup) -> KindGrid:
    """The kinds' log-speed grid (GRID_NODES per kind) of a :func:`_decomposition`: one
    model call, shared by every :func:`_solve` of a plan (a whole-trips plan solves once
    per trip count) and the fractional fallback."""
    response, rows, x_lo, x_hi, _seg_kind, _seg_w = setup
    return KindGrid.build(response, rows, x_lo, x_hi, GRID_NODES)


def _solve(setup, limits, hours, trips, kg: KindGrid):
    response, rows, x_lo, x_hi, seg_kind, seg_w = setup
    res = solve_problem(lagrangian_problem(limits, hours, trips), response, rows, x_lo, x_hi,
                        seg_kind, seg_w, kg=kg)
    if res is not None:
        res.info["seg_w"] = seg_w
    return res


@x64
def general_plan(qc, route, grid, v_lo, v_hi, limits: Limits, whole_trips):
    """Plan on the non-convex path: (tau [h], whole trips or None, certificate).

    Lagrangian dual decomposition (:mod:`.lagrangian`) with the quarter car's segment
    responses (:mod:`.segment_response`); where its gap exceeds GAP_TOLERANCE on a short
    route, an SLSQP polish from the dual's plan.
    """
    from .whole import largest_feasible, top_trip_count

    grid = default_grid() if grid is None else grid
    lengths = np.array([s.length for s in route.segments])
    hours = route.driving_hours
    setup = _decomposition(qc, route, grid, v_lo, v_hi)
    kg = _kind_grid(setup)
    groups = _Groups(route)
    args = (qc, route, grid, v_lo, v_hi, limits)
    if not whole_trips:
        res = _solve(setup, limits, hours, None, kg)
        if res is None:
            res = _fractional_fallback(setup, limits, hours, kg)
        x, polished = _polish(*args, None, res, groups)
        return lengths / np.exp(x) / 3600.0, None, _certificate(res, hours, None, polished, x)
    n_top = top_trip_count(float(np.sum(lengths / v_hi)) / 3600.0, hours)
    found = {}

    def feasible(n):
        found[n] = _solve(setup, limits, hours, n, kg)
        return found[n] is not None and n * found[n].trip <= hours * (1 + 1e-12)

    n, checked = largest_feasible(n_top, feasible)
    if n == 0:
        _infeasible(*args, 1, groups)
    res = found[n]
    x, polished = _polish(*args, n, res, groups)
    cert = _certificate(res, hours, n, polished, x)
    cert["method"] = "largest feasible whole N, each by " + cert["method"]
    cert["candidates_checked"] = checked
    above = found.get(n + 1)
    if n < n_top and not (above is not None and (n + 1) * above.lower > hours):
        cert["global"] = False
        cert["not_global_because"] = (f"{n + 1} whole trips are not proven infeasible (their "
                                      "dual bound does not exceed the day)")
    return lengths / np.exp(x) / 3600.0, float(n), cert
