"""Co-design: the suspension (spring, damper, ...) and speed plan that together give the most
trips per day (:func:`codesign`).

The outer problem maximises, over the design theta within a box, the optimal trip count
N*(theta) of the inner convex speed plan (:mod:`.duals`):

1. a vectorised scan of the box (an n^d grid), the inner problem solved exactly for every
   design by its 1-D dual;
2. from each of the :data:`N_STARTS` best scanned designs (not only the scan's local
   minima: a narrow ridge can fall between grid points) a local search: L-BFGS-B, then
   gradient sampling (Burke, Lewis & Overton, SIAM J. Optim. 15 (2005) 751-779), with
   the exact gradient of the optimal trip time by the envelope theorem (multipliers of
   the inner program times the JAX derivatives of its coefficients k_i(theta)).  The
   trip time has kinks where a segment's binding limit or the active dose limit changes;
   along an oblique ridge of such a kink L-BFGS-B stops although the trip count still
   rises along the ridge (issue 16: 4.41005 trips/day where the ridge reaches 4.41678 at
   the box's edge), which gradient sampling follows;
3. the best design found (never worse than the best scanned one) has its plan re-solved
   and certified by :func:`~.optimise.optimise_speeds`.

What is proven: the speed plan of the returned design (``certificate["inner"]``).  The
design is a local optimum found from the scan's best points (``certificate["global"]``
False): a basin the scan does not sample among its best points can be missed.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import numpy as np

from .._jax import jax, jit, jnp, x64
from .._progress import check_progress, progress_bar
from ..errors import SuspoptError, check_positive
from ..metrics.iso2631 import REFERENCE_DURATION_HOURS
from ..models.vehicle import QuarterCar, Vehicle
from ..optimise.reference_study import default_design_box
from ..spectra.kernel import default_grid, mean_squares
from .box_scan import CodesignScan, check_scan, check_scan_points, load_scaled, scan_box
from .design_search import codesign_spec, covers
from .duals import VDV_K, dual_solve, dual_solve_vdv
from .evaluation import OUTPUTS3
from .limits import Limits
from .optimise import (
    OptimalSpeedPlan,
    is_convex_route,
    plan_under,
    power_speed_bounds,
)
from .plan import has_corner_plans, has_plan_spec, plan_spec
from .route import Route

__all__ = ["CodesignResult", "codesign", "CodesignScan", "codesign_scan", "trip_time_batch",
           "trip_time_and_gradient", "load_scaled", "covers", "N_STARTS"]

#: Starts of the outer local search: the best scanned designs, and as many of the best
#: local minima of the scan [-].
N_STARTS = 6


@dataclasses.dataclass(frozen=True)
class CodesignResult:
    """Suspension design and speed plan that together maximise trips per day.

    Attributes
    ----------
    design : dict
        The optimised QuarterCar fields (e.g. ``spring_stiffness`` [N/m], ``damping`` [Ns/m]).
    plan : OptimalSpeedPlan
        The certified optimal speed plan of that design.
    nominal_trips_per_day : float
        Trips per day of the starting design under the same limits.
    success, message, certificate
        As in scipy.optimize: ``success`` needs the best local search to end stationary
        (``certificate["local_optimum_check"]``: no descent direction steeper than 1e-5
        of the trip time per box width from gradients sampled within 1e-9 of the box's
        width, kinks and bounds included) or a tie of
        scanned designs at the speed limits, and the inner plan verified;
        ``certificate["global"]`` is False (the design is the best of a scan and local
        searches from its best points, not proven global; ``certificate["covers"]`` says
        so) and ``certificate["inner"]`` is the speed plan's own certificate.
    axle : str or None
        The Vehicle's corner designed (None for a QuarterCar).
    """

    design: dict
    plan: OptimalSpeedPlan
    nominal_trips_per_day: float
    success: bool
    message: str
    certificate: dict
    axle: str | None = None

    @property
    def spring_stiffness(self):
        """Spring stiffness of the design [N/m]."""
        return self.design.get("spring_stiffness")

    @property
    def damping(self):
        """Damping of the design [Ns/m]."""
        return self.design.get("damping")

    @property
    def speeds_kmh(self) -> dict:
        """Speed per segment [km/h]."""
        return self.plan.speeds_kmh

    @property
    def trips_per_day(self) -> float:
        """Trips per day of the design with its optimal plan."""
        return self.plan.trips_per_day

    @property
    def exposure(self) -> float:
        """Daily exposure A(8) [m/s^2]."""
        return self.plan.exposure

    def to_dict(self) -> dict:
        """Plain JSON-ready dict (design fields at the top level)."""
        plan = self.plan.to_dict()
        return {**self.design, "axle": self.axle, "speeds_kmh": plan["speeds_kmh"],
                "trips_per_day": plan["trips_per_day"], "exposure_a8": plan["exposure"],
                "segment_weighted_rms": plan["segment_weighted_rms"],
                "segment_tyre_force_ratio": plan["segment_tyre_force_ratio"],
                "segment_travel_rms": plan["segment_travel_rms"],
                "nominal_trips_per_day": self.nominal_trips_per_day,
                "success": self.success, "message": self.message,
                "certificate": self.certificate, "limits": plan["limits"]}


_COEF_FUNCS: dict = {}


def _coef_function(fields, roads, grid):
    """Jitted theta -> (mean squares at 1 m/s (n_seg, 3), Jacobian (n_seg, 3, d))."""
    key = (fields, roads, id(grid))
    if key not in _COEF_FUNCS:
        omega, weights = jnp.asarray(grid.omega), jnp.asarray(grid.weights)

        scale = jnp.array([(k == "tyre_force") * 1.0 for k in OUTPUTS3])

        def coef(theta, qc):
            q = qc.replace(**{f: theta[j] for j, f in enumerate(fields)})
            ms = jnp.stack([jnp.stack(mean_squares(q, r, 1.0, omega, weights, OUTPUTS3,
                                                   "Wk")) for r in roads])
            # the tyre force in units of qc's static load: the design's own load
            # (m_s + m_u) g where theta changes a mass (see load_scaled)
            ratio = (qc.static_wheel_load / q.static_wheel_load) ** 2
            return ms * (1.0 + scale * (ratio - 1.0))

        _COEF_FUNCS[key] = (grid, jit(lambda th, qc: (coef(th, qc),
                                                          jax.jacfwd(coef)(th, qc))))
    return _COEF_FUNCS[key][1]


def trip_time_batch(route, coef, limits: Limits, load):
    """Optimal fractional trip time [h] for a batch of coefficient sets (the exact dual).

    With a VDV limit the eVDV constraint too (:func:`~.duals.dual_solve_vdv`); ``lam``
    is then the pair (exposure, VDV multiplier).  Returns (tau, lam, vmax, c, lo, p).
    """
    lengths = np.array([s.length for s in route.segments])
    shape = (-1,) + (1,) * (coef["sprung_accel"].ndim - 1)
    vmax = power_speed_bounds(route, coef, limits, load)
    p = np.array([2.0 - float(s.road.waviness) for s in route.segments])
    c = coef["sprung_accel"] * ((lengths / 3600.0) ** (1.0 - p)).reshape(shape)
    lo = lengths.reshape(shape) / vmax / 3600.0
    kcap = limits.exposure_cap
    if limits.vdv_limit is not None:
        hours = route.driving_hours
        tau, lam1, lam2, _, _, _ = dual_solve_vdv(hours * c, p, VDV_K * hours * c ** 2,
                                                  2.0 * p - 1.0, lo, kcap, limits.vdv_cap)
        return tau, (lam1, lam2), vmax, c, lo, p
    tau, lam, _gap = dual_solve(route.driving_hours * c, p, lo, kcap)
    return tau, lam, vmax, c, lo, p


def _bound_derivatives(route, coef, limits, load, lo, e, jac):
    """d l_i / d theta of the binding per-segment speed bound l_i = D_i / v_max,i."""
    caps = limits.mean_square_caps(load)
    dlo = np.zeros((len(route.segments), jac.shape[-1]))
    for i, seg in enumerate(route.segments):
        best_v, best_key = seg.speed_limit, None
        for key, (_n, cap) in caps.items():
            v = (cap / coef[key][i]) ** (1.0 / e[i])
            if v < best_v:
                best_v, best_key = v, key
        if best_key is not None:
            j = OUTPUTS3.index(best_key)
            dlo[i] = lo[i] / (e[i] * coef[best_key][i]) * jac[i, j, :]
    return dlo


@x64
def trip_time_and_gradient(theta, qc, fields, route, limits: Limits, load, grid):
    """Optimal trip time [h] of design theta and its gradient (envelope theorem).

    ``load`` is the static wheel load [N] of ``qc``; a design that changes a mass has its
    own, (m_s + m_u) g, in its tyre-force ratio limit (:func:`load_scaled`).

    d tau*/d theta = lambda H sum_i (dc_i/dtheta) tau_i^p_i + sum_i mu_i dl_i/dtheta,
    with lambda the exposure multiplier and mu_i >= 0 those of the bounds tau_i >= l_i.
    With a VDV limit add lambda_V sum_i (dbeta_i/dtheta) tau_i^q_i,
    beta_i = 1.4^4 3600 H c_i^2 (eVDV, ISO 2631-1 / BS 6841), lambda_V the VDV multiplier.
    """
    fn = _coef_function(fields, tuple(s.road for s in route.segments), grid)
    val, jac = fn(np.asarray(theta, float), qc)
    val, jac = np.asarray(val), np.asarray(jac)
    coef = {k: val[:, j] for j, k in enumerate(OUTPUTS3)}
    tau, lam, vmax, c, lo, p = trip_time_batch(route, coef, limits, load)
    lengths = np.array([s.length for s in route.segments])
    e = 1.0 - p
    hours = route.driving_hours
    kcap = limits.exposure_cap
    dc = jac[:, 0, :] * ((lengths / 3600.0) ** e)[:, None]
    dlo = _bound_derivatives(route, coef, limits, load, lo, e, jac)
    at_bound = tau <= lo * (1 + 1e-12)
    if limits.vdv_limit is not None:
        lam1, lam2 = (float(x) for x in lam)
        q = 2.0 * p - 1.0
        beta = VDV_K * hours * c ** 2
        stat = (1.0 + lam1 * (hours * c * p * tau ** (p - 1) - kcap)
                + lam2 * (beta * q * tau ** (q - 1) - limits.vdv_cap))
        mu = np.where(at_bound, np.maximum(stat, 0.0), 0.0)
        dbeta = 2.0 * VDV_K * hours * c[:, None] * dc
        grad = (lam1 * hours * np.sum(dc * (tau ** p)[:, None], axis=0)
                + lam2 * np.sum(dbeta * (tau ** q)[:, None], axis=0)
                + np.sum(mu[:, None] * dlo, axis=0))
        return float(tau.sum()), grad
    lam = float(lam)
    mu = np.where(at_bound, np.maximum(1.0 + lam * (hours * c * p * tau ** (p - 1) - kcap),
                                       0.0), 0.0)
    grad = lam * hours * np.sum(dc * (tau ** p)[:, None], axis=0) + np.sum(mu[:, None] * dlo,
                                                                           axis=0)
    return float(tau.sum()), grad


def _corner(vehicle_or_corner, axle, route):
    if isinstance(vehicle_or_corner, Vehicle):
        if axle not in ("front", "rear"):
            raise SuspoptError(f"axle = {axle!r} is not allowed; use 'front' or 'rear'")
        qc = vehicle_or_corner.corner(axle)
    elif has_corner_plans(vehicle_or_corner):
        qc, axle = vehicle_or_corner, None
    else:
        raise SuspoptError("vehicle_or_corner must be a Vehicle or a QuarterCar, got "
                           f"{type(vehicle_or_corner).__name__}")
    if qc.shape != ():
        raise SuspoptError(f"codesign needs one design, got a batch of shape {qc.shape}")
    if not isinstance(route, Route):
        raise SuspoptError(f"route must be a Route, got {type(route).__name__}")
    if not is_convex_route(route):
        raise SuspoptError("codesign needs power-law roads with waviness >= 2 on every segment "
                           "(its inner speed plan is the convex program)")
    return qc, axle


def check_bounds(bounds) -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
    """A design box {QuarterCar field: (lo, hi)} [SI] -> (fields, lo, hi), checked."""
    if not isinstance(bounds, Mapping) or not bounds:
        raise SuspoptError(f"bounds = {bounds!r} must be a non-empty mapping field -> (lo, hi)")
    fields = tuple(bounds)
    lo_b, hi_b = [], []
    for f in fields:
        if f not in QuarterCar.field_names():
            raise SuspoptError(f"bounds names {f!r}, not a QuarterCar field; allowed: "
                               f"{', '.join(QuarterCar.field_names())}")
        try:
            a, b = (float(x) for x in bounds[f])
        except (TypeError, ValueError):
            raise SuspoptError(f"bounds[{f!r}] = {bounds[f]!r} must be a pair (lo, hi)") from None
        check_positive(f"bounds[{f!r}] lower end", a)
        check_positive(f"bounds[{f!r}] upper end", b)
        if not b > a:
            raise SuspoptError(f"bounds[{f!r}] = ({a!r}, {b!r}): hi must exceed lo")
        lo_b.append(a)
        hi_b.append(b)
    return fields, np.array(lo_b), np.array(hi_b)


@x64
def codesign_scan(vehicle_or_corner, route: Route, bounds: Mapping | None = None,
                  axle: str = "front", grid=None, scan_points: int | None = None
                  ) -> CodesignScan:
    """The scan step of :func:`codesign` (arguments as there), to pass as its ``scan``."""
    qc, _ = _corner(vehicle_or_corner, axle, route)
    fields, lo_b, hi_b = _box(qc, bounds)
    grid = default_grid() if grid is None else grid
    n = check_scan_points(scan_points, len(fields), grid)
    axes, coef = scan_box(qc, route, fields, lo_b, hi_b, n, grid)
    return CodesignScan(qc, route, fields, lo_b, hi_b, grid, axes, coef)


def _starts(trip_b):
    """Grid indices of the :data:`N_STARTS` best scanned designs and of the
    :data:`N_STARTS` best local minima of the scan (no neighbour lower: one per basin
    the scan resolves), best first, each once.  The best few and not only the minima: a
    narrow ridge (two limits trading places) can fall between grid points (issue 16)."""
    n, d = trip_b.shape[0], trip_b.ndim
    padded = np.pad(trip_b, 1, mode="constant", constant_values=np.inf)
    is_min = np.ones(trip_b.shape, bool)
    for shift in np.ndindex(*(3,) * d):
        if any(s != 1 for s in shift):
            is_min &= trip_b <= padded[tuple(slice(s, s + n) for s in shift)]
    order = np.argsort(trip_b, axis=None, kind="stable")
    minima = order[is_min.ravel()[order]][:N_STARTS]
    chosen = sorted(set(order[:N_STARTS].tolist()) | set(minima.tolist()),
                    key=lambda k: (trip_b.flat[k], k))
    return [np.array(np.unravel_index(k, trip_b.shape)) for k in chosen]


def _tie_break(route, coef, tau_b, trip_b, scan_best, d):
    """Where many scanned designs tie at the best trip count (the speed limits bind):
    the index of the one with the lowest A(8), and a note; else None."""
    n_tied = int(np.sum(trip_b <= scan_best * (1 + 1e-12)))
    if n_tied <= 1:
        return None, None
    lengths = np.array([s.length for s in route.segments])
    p_ = np.array([2.0 - float(s.road.waviness) for s in route.segments])
    shape = (-1,) + (1,) * d
    c_b = coef["sprung_accel"] * ((lengths / 3600.0) ** (1.0 - p_)).reshape(shape)
    a8 = np.sqrt(route.driving_hours / trip_b * np.sum(c_b * tau_b ** p_.reshape(shape), 0)
                 / REFERENCE_DURATION_HOURS)
    a8 = np.where(trip_b <= scan_best * (1 + 1e-12), a8, np.inf)
    ix = np.unravel_index(np.argmin(a8), a8.shape)
    return ix, (f"{n_tied} of the {trip_b.size} scanned designs reach the maximum trip count "
                "(the speed limits bind); the scanned one with the lowest A(8) is returned")


#: A design coordinate this close to its bound [fraction of the box] is on it.
_AT_BOUND = 1e-12


def _snap(u):
    """u clipped to [0, 1]^d, coordinates within :data:`_AT_BOUND` of a bound put on it."""
    u = np.clip(u, 0.0, 1.0)
    return np.where(u <= _AT_BOUND, 0.0, np.where(u >= 1.0 - _AT_BOUND, 1.0, u))


def _min_norm(grads, u, eps):
    """Least-norm element of conv(grads) + N, N the normal cone of [0, 1]^d at the bounds
    within ``eps`` of u (the eps-active bounds, as the sampled gradients are within eps).

    Its negative is a descent direction of a function whose gradients near u are
    ``grads``, kinks included, that keeps u in the box (the search direction of gradient
    sampling, Burke, Lewis & Overton, SIAM J. Optim. 15 (2005) 751-779).  A small convex
    QP in the weights of the gradients and of the active bounds' outward normals.
    """
    import scipy.optimize as so_opt

    m, d = grads.shape
    eye = np.eye(d)
    rows = [grads] + [-eye[j][None] for j in range(d) if u[j] <= eps] + \
        [eye[j][None] for j in range(d) if u[j] >= 1.0 - eps]
    a = np.vstack(rows)
    k = a.shape[0]
    ones = np.r_[np.ones(m), np.zeros(k - m)]

    def obj(x):
        v = x @ a
        return float(v @ v), 2.0 * (a @ v)

    res = so_opt.minimize(obj, ones / m, jac=True, method="SLSQP", bounds=[(0.0, None)] * k,
                          constraints=[{"type": "eq", "fun": lambda x: x @ ones - 1.0,
                                        "jac": lambda x: ones}],
                          options={"ftol": 1e-24, "maxiter": 200})
    x = np.maximum(res.x, 0.0)
    if not np.isfinite(x).all() or x[:m].sum() <= 0.0:  # pragma: no cover - QP failed
        x = ones / m
    x[:m] /= x[:m].sum()
    return x @ a


def _gradient_sampling(fun, u, t, rng, ends=(), eps=0.1, eps_min=1e-9, max_evals=1000):
    """Gradient sampling from u (Burke, Lewis & Overton 2005) within [0, 1]^d.

    The optimal trip time is smooth except where a segment's binding limit or the active
    dose limit changes: there its gradient jumps, and along an oblique ridge of such a
    kink a gradient method (L-BFGS-B) stops although the trip time still falls along the
    ridge, while every step along an axis rises (issue 16).  Each step here follows the
    least-norm element of the convex hull of the gradients sampled in the box of
    half-width ``eps`` around u (:func:`_min_norm`, with the box's bounds) with an
    Armijo line search; ``eps`` shrinks a hundredfold when that norm is below 1e-5 t
    (trip time per box width: u is eps-stationary), tenfold when no step descends.
    Returns (u, t, stationary, measure, eps, evaluations, joined): ``stationary`` when u
    is eps-stationary for ``eps`` down to ``eps_min``; ``joined`` the index of an earlier
    run's end (``ends``: (u, t) pairs) this one came within 1e-3 of without doing better
    (then it stops there), else None.
    """
    d = u.size
    tol = 1e-5 * max(t, 1e-300)
    evals, measure, step0, stationary, checked = 0, np.inf, 0.1, False, eps
    while eps >= eps_min:
        for k, (u_k, t_k) in enumerate(ends):
            if np.max(np.abs(u - u_k)) <= 1e-3 and t >= t_k:
                return u, t, False, measure, eps, evals, k
        if evals >= max_evals:
            return u, t, False, measure, eps, evals, None
        pts = np.clip(u + eps * rng.uniform(-1.0, 1.0, (2 * d, d)), 0.0, 1.0)
        grads = np.array([fun(u)[1]] + [fun(p)[1] for p in pts])
        evals += 2 * d + 1
        g = _min_norm(grads, u, eps)
        measure = float(np.linalg.norm(g))
        stationary = measure <= tol
        checked = eps
        if stationary:  # look closer: 1e-1, 1e-3, ..., 1e-9 of the box
            eps *= 0.01
            continue
        s, direction = step0, -g / measure
        while s >= eps * 1e-2:  # steps far below eps: the sampled hull says nothing there
            trial = _snap(u + s * direction)
            ft = fun(trial)[0]
            evals += 1
            # a decrease beyond the inner dual's rounding (relative 1e-13)
            if ft < t - 1e-4 * s * measure - 1e-13 * t:
                break
            s *= 0.5
        else:
            eps *= 0.1
            continue
        u, t, step0 = trial, float(ft), min(1.0, 4.0 * s)
    return u, t, stationary, measure, checked, evals, None


def _refine(fun, axes, lo_b, span, cand):
    """L-BFGS-B, then gradient sampling, from each start, best first: (best trip time, best
    u, runs, (stationary, note) of the best run)."""
    import scipy.optimize as so_opt

    d = len(axes)
    best_t, best_u, best_ok, runs, ends = np.inf, None, (False, "no refinement ran"), [], []
    for ix in cand:
        u0 = (np.array([axes[j][ix[j]] for j in range(d)]) - lo_b) / span
        t0 = float(fun(u0)[0])

        def joined(intermediate_result):  # stop where an earlier run ended better
            x, f = intermediate_result.x, intermediate_result.fun
            if any(np.max(np.abs(x - u_k)) <= 1e-3 and f >= t_k for u_k, t_k in ends):
                raise StopIteration

        # L-BFGS-B is quick on the smooth parts; at a kink it stalls (a few line searches)
        res = so_opt.minimize(fun, u0, jac=True, method="L-BFGS-B", bounds=[(0.0, 1.0)] * d,
                              callback=joined, options={"ftol": 1e-12, "gtol": 1e-10,
                                                        "maxiter": 20, "maxls": 5})
        u = _snap(res.x)
        t = float(fun(u)[0])
        if not t <= t0:
            u, t = u0, t0
        # deterministic samples: the same answer on every run of this machine
        u, t, stat, measure, eps, evals, joined = _gradient_sampling(
            fun, u, t, np.random.default_rng(0), ends)
        ends.append((u, t))
        runs.append({"start": (lo_b + span * u0).tolist(), "end": (lo_b + span * u).tolist(),
                     "trip_hours": t, "lbfgsb_evaluations": int(res.nfev),
                     "sampling_evaluations": int(evals),
                     "stationarity": measure if np.isfinite(measure) else None,
                     "radius": eps, "stationary": bool(stat), "joined_run": joined})
        if t < best_t:
            note = (f"eps-stationary (least-norm sampled gradient {measure:.2g} h within "
                    f"{eps:.0e} of the box's width)" if stat else
                    f"not stationary: least-norm sampled gradient {measure:.2g} h within "
                    f"{eps:.0e} of the box's width after {evals} evaluations")
            best_t, best_u, best_ok = t, u, (bool(stat), note)
    return best_t, best_u, runs, best_ok


def _box(qc, bounds):
    if bounds is None:
        bounds = default_design_box(float(qc.spring_stiffness))
    return check_bounds(bounds)


@x64
def codesign(vehicle_or_corner, route: Route, bounds: Mapping | None = None,
             exposure_limit: float = 1.15, tyre_force_ratio_limit: float | None = None,
             travel_rms_limit: float | None = None, segment_rms_limit: float | None = None,
             axle: str = "front", grid=None, scan_points: int | None = None,
             vdv_limit: float | None = None, progress="auto", *,
             scan: CodesignScan | None = None,
             nominal_plan: OptimalSpeedPlan | None = None) -> CodesignResult:
    """Suspension parameters and speed plan that together maximise trips per day.

    Maximises over the design theta (QuarterCar fields within ``bounds``) the optimal
    trip count N*(theta) of :func:`optimise_speeds` under the same limits.

    Parameters
    ----------
    vehicle_or_corner : Vehicle or QuarterCar
        The starting design (a Vehicle is split with ``.corner(axle)``).
    route : Route
        The route; power-law roads with waviness >= 2 (the inner plan is convex).
    bounds : mapping field -> (lo, hi), optional
        Design box in SI units (the unit of each field, e.g. [N/m] for
        ``spring_stiffness``, [Ns/m] for ``damping``); default the report's study range
        (:func:`suspopt.optimise.reference_study.default_design_box`).
    exposure_limit, tyre_force_ratio_limit, travel_rms_limit, segment_rms_limit
        As in :func:`optimise_speeds` [m/s^2, -, m, m/s^2].
    axle : {"front", "rear"}
        Corner of a Vehicle to design.
    grid : FrequencyGrid, optional
        Quadrature rule (default accurate rule).
    scan_points : int, optional
        Points per design axis of the coarse scan (default 21 for two fields); the
        scan's memory is estimated first and refused beyond the budget
        (:mod:`suspopt.budget`).
    vdv_limit : float, optional
        Limit on the day's eVDV [m/s^1.75] (EU 2002/44/EC limit value 21, action value
        9.1), as in :func:`optimise_speeds`; the scan, the envelope gradient and the
        final plan all include it.  None (default): no VDV limit.
    progress : True, False or "auto"
        A tqdm bar on stderr of the designs evaluated (``"auto"``: after 1 s, when
        stderr is a terminal; :mod:`suspopt._progress`).
    scan : CodesignScan, optional
        The box's scan from :func:`codesign_scan` of the same corner, Route object,
        ``bounds``, ``grid`` and ``scan_points`` (it does not depend on the limits):
        reused instead of scanning again.  None (default): scanned here.
    nominal_plan : OptimalSpeedPlan, optional
        The starting design's plan under the same limits and rule
        (:func:`optimise_speeds`), for ``nominal_trips_per_day``: reused instead of
        solving it again (its limits are checked).  None (default): solved here.

    Returns
    -------
    CodesignResult

    Notes
    -----
    Method in the module docstring.  The returned design is never worse than any design
    the scan evaluated.  ``success`` is False when the best local search does not end
    stationary, or when the inner plan fails its verification; the message says which,
    and always that the design is not proven global.

    A :class:`~suspopt.models.half_car.HalfCar` or a
    :class:`~suspopt.models.linear.LinearModel` with exposure axes is designed by a scan
    of the box and compass searches with its certified plan from its exposure axes
    (:func:`~suspopt.trips.design_search.codesign_spec`, which returns a
    :class:`~suspopt.trips.design_search.DesignSearchResult`): the half car over its front
    and rear springs and dampers (and seat spring and damper when ``bounds`` names them),
    a LinearModel over any of its fields (``bounds`` required); ``scan_points`` default 3
    per axis, ``axle`` and ``grid`` not used.
    """
    if has_plan_spec(vehicle_or_corner):
        if scan is not None or nominal_plan is not None:
            raise SuspoptError(f"scan and nominal_plan are for a QuarterCar's codesign, not "
                               f"{plan_spec(vehicle_or_corner).who}'s (give None)")
        if grid is not None:
            raise SuspoptError(f"grid is not used for {plan_spec(vehicle_or_corner).who}'s "
                               "plans (give grid=None)")
        limits = Limits(exposure_limit=exposure_limit, segment_rms_limit=segment_rms_limit,
                        tyre_force_ratio_limit=tyre_force_ratio_limit,
                        travel_rms_limit=travel_rms_limit, vdv_limit=vdv_limit)
        return codesign_spec(vehicle_or_corner, route, limits, bounds,
                             3 if scan_points is None else scan_points, progress=progress)
    qc, axle = _corner(vehicle_or_corner, axle, route)
    fields, lo_b, hi_b = _box(qc, bounds)
    limits = Limits(exposure_limit=exposure_limit, segment_rms_limit=segment_rms_limit,
                    tyre_force_ratio_limit=tyre_force_ratio_limit,
                    travel_rms_limit=travel_rms_limit, vdv_limit=vdv_limit)
    if scan is not None:
        grid = check_scan(scan, qc, route, fields, lo_b, hi_b, grid, scan_points).grid
    if nominal_plan is not None and not (isinstance(nominal_plan, OptimalSpeedPlan)
                                         and nominal_plan.limits == limits.to_dict()):
        raise SuspoptError("nominal_plan must be the OptimalSpeedPlan of the starting design "
                           f"under the same limits {limits.to_dict()}, got "
                           f"{getattr(nominal_plan, 'limits', type(nominal_plan).__name__)}")
    grid = default_grid() if grid is None else grid
    if scan is None:
        n = check_scan_points(scan_points, len(fields), grid)
        scan = CodesignScan(qc, route, fields, lo_b, hi_b, grid,
                            *scan_box(qc, route, fields, lo_b, hi_b, n, grid))
    with progress_bar(check_progress(progress), "codesign", unit="design") as bar:
        found = _search(qc, route, fields, lo_b, hi_b, limits, grid, scan, bar.update)
    if nominal_plan is None:
        nominal_plan = plan_under(qc, route, limits, grid=grid)
    return _result(qc, axle, route, limits, grid, fields, found, nominal_plan)


def _search(qc, route, fields, lo_b, hi_b, limits, grid, scan, tick=lambda: None) -> dict:
    """Multi-start local searches from ``scan``'s best designs, the tie rule: the design
    found (module notes); ``tick()`` after each design the local searches evaluate."""
    load = float(qc.static_wheel_load)
    d = len(fields)
    axes, coef = scan.axes, scan.coef
    n = len(axes[0])
    tau_b, *_ = trip_time_batch(route, coef, limits, load)
    trip_b = tau_b.sum(axis=0)
    cand = _starts(trip_b)
    span = hi_b - lo_b

    count, memo = [0], {}

    def fun(u):
        key = np.asarray(u, float).tobytes()
        if key not in memo:  # the searches revisit points (starts, ends, line searches)
            count[0] += 1
            th = lo_b + span * np.asarray(u, float)
            t, g = trip_time_and_gradient(th, qc, fields, route, limits, load, grid)
            memo[key] = (t, g * span)
            tick()
        return memo[key]

    best_t, best_u, runs, (local_ok, local_note) = _refine(fun, axes, lo_b, span, cand)
    scan_best = float(trip_b.min())
    if not best_t <= scan_best:  # never return less than the scan's best design
        ix = np.unravel_index(np.argmin(trip_b), trip_b.shape)
        best_u = (np.array([axes[j][ix[j]] for j in range(d)]) - lo_b) / span
        best_t = scan_best
    tie_note = None
    if best_t >= scan_best * (1 - 1e-12):
        ix, tie_note = _tie_break(route, coef, tau_b, trip_b, scan_best, d)
        if ix is not None:
            best_u = (np.array([axes[j][ix[j]] for j in range(d)]) - lo_b) / span
            best_t = float(trip_b[ix])
    return {"u": best_u, "theta": lo_b + span * best_u, "trip": best_t,
            "scan_best": scan_best, "runs": runs, "local_ok": bool(local_ok),
            "local_note": local_note, "tie": tie_note, "how": f"{'x'.join([str(n)] * d)} scan",
            "starts": len(cand), "evaluations": count[0]}


def _result(qc, axle, route, limits, grid, fields, found, nominal) -> CodesignResult:
    """The found design's certified plan, the certificate and message (``nominal``: the
    starting design's plan)."""
    design = {f: float(v) for f, v in zip(fields, found["theta"], strict=True)}
    plan = plan_under(qc.replace(**design), route, limits, grid=grid)
    how, starts = found["how"], found["starts"]
    outer_ok = found["local_ok"] or found["tie"] is not None
    cert = {"global": False,
            "covers": covers(plan, f"the best of a {how} of the box and local searches "
                                   f"from {starts} of its best designs", outer_ok),
            "method": f"vectorised {how} of the bounds with the exact inner dual, then from "
                      f"each of {starts} of its best designs L-BFGS-B and gradient sampling "
                      "(kinks where the binding limit changes) with envelope-theorem "
                      "gradients through JAX derivatives of the model; inner plan by "
                      "optimise_speeds",
            "scan_best_trips_per_day": route.driving_hours / found["scan_best"],
            "refined_trips_per_day": route.driving_hours / found["trip"],
            "local_optimum_check": found["local_ok"],
            "local_check": found["local_note"],
            "at_bounds": [f for f, u in zip(fields, found["u"], strict=True)
                          if u <= 0 or u >= 1],
            "refinements": found["runs"], "evaluations": found["evaluations"],
            "tie": found["tie"],
            "inner": plan.certificate}
    ok = bool(plan.success and outer_ok)
    msg = (f"{', '.join(f'{k} = {v:.6g}' for k, v in design.items())}: "
           f"{plan.trips_per_day:.4g} trips/day (nominal design {nominal.trips_per_day:.4g}); "
           f"design: best of a {how} and {starts} local searches, not proven global")
    if not outer_ok:
        msg += f"; the design search ended {found['local_note']}: not a local optimum"
    elif not plan.success:
        msg += f"; {plan.message}"
    else:
        msg += "; its speed plan certified"
    return CodesignResult(design=design, plan=plan,
                          nominal_trips_per_day=float(nominal.trips_per_day), success=ok,
                          message=msg, certificate=cert, axle=axle)
