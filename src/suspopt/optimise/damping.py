"""Optimal damping: the exact 1-D minimiser of one rms response, and the report's Table 2.

The reference report (Task 2.2) picks, per spring stiffness, the damping that
minimises each rms on a 100 Ns/m grid and averages the comfort and grip
choices (its Table 2).  :func:`optimal_damping` finds the exact minimiser
d_s* of one rms objective over a damping interval, for every design of a batch
at once: each design's problem is one-dimensional and independent, so the
batch is solved together by a safeguarded Newton iteration on the derivative
f'(d_s) = 0, with f' and f'' from ``jax.grad`` through the closed-form
transfer functions and the quadrature (:mod:`suspopt.spectra.kernel`), inside a
bracket kept by bisection.  :func:`damping_table` is Table 2, by the report's
grid method or by the exact optimum.

Everything minimises; rms values are in the output's unit (m/s^2, N, m).
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pandas as pd

from .._jax import jax, jit, jnp, x64
from ..budget import check_memory
from ..errors import SuspoptError, check_positive
from ..models.quarter_car import OUTPUTS, check_output, check_quarter_car
from ..models.vehicle import QUARTER_CAR_RANGES, QuarterCar
from ..spectra.kernel import (
    batch_shape,
    check_grid,
    check_road,
    check_speed,
    check_weighting,
    mean_square,
    mean_squares,
    rms,
    road_batch_shape,
)
from ..units import QUARTER_CAR_UNITS
from .bounds import check_bounds, check_count, check_tolerance
from .registry import ModelRegistry

__all__ = ["optimal_damping", "DampingResult", "damping_table", "DAMPING_TABLE_UNITS",
           "bracketed_minimum", "BracketedMinimum", "damping_result", "OPTIMAL_DAMPING",
           "quarter_car_optimal_damping", "REPORT_DAMPING_BOUNDS"]

_FIELDS = QuarterCar.field_names()

#: Units of the columns of :func:`damping_table`.
DAMPING_TABLE_UNITS = {
    "spring_stiffness": "N/m", "comfort_damping": "Ns/m", "grip_damping": "Ns/m",
    "mean_damping": "Ns/m", "sprung_accel_rms_at_comfort": OUTPUTS["sprung_accel"],
    "tyre_force_rms_at_grip": OUTPUTS["tyre_force"],
    "sprung_accel_rms_at_mean": OUTPUTS["sprung_accel"],
    "tyre_force_rms_at_mean": OUTPUTS["tyre_force"], "travel_rms_at_mean": OUTPUTS["travel"],
    "comfort_at_bound": "-", "grip_at_bound": "-"}

#: Bytes per design and quadrature node: a mean-square evaluation (the kernel's
#: 1/|Delta|^2 and weighted columns), and one with first and second derivatives.
_BYTES_PER_NODE_VALUE = 3 * 8
_BYTES_PER_NODE_DERIVATIVES = 8 * 8


@functools.partial(jit, static_argnames=("output", "weighting"))
def _damping_derivatives(d, qc, road, speed, omega, weights, output, weighting):
    """Mean square f(d), f'(d), f''(d) per design (the batch is separable)."""

    def total(dd):
        (ms,) = mean_squares(dataclasses.replace(qc, damping=dd), road, speed, omega, weights,
                             (output,), weighting)
        return jnp.sum(ms), ms

    grad_fn = jax.grad(total, has_aux=True)
    (g, ms), (h, _) = jax.jvp(grad_fn, (d,), (jnp.ones_like(d),))
    return ms, g, h


@dataclasses.dataclass(frozen=True)
class DampingResult:
    """Result of :func:`optimal_damping` (scipy.optimize style).

    Attributes
    ----------
    damping : ndarray
        The optimum d* of the field optimised [``unit``; Ns/m for a damper], one per
        design (batch shape); also :attr:`x`.
    rms : ndarray
        rms of the objective at d* (output's unit; weighted if a weighting was given);
        also :attr:`fun`.
    gradient : ndarray
        d rms / d d at d* [output unit / ``unit``]: ~0 inside the bounds, the sign of
        the bound's pull on a bound.
    at_bound : ndarray of int
        -1 where d_s* is the lower bound, +1 the upper bound, 0 inside.
    converged : ndarray of bool
        Per design: the Newton/bisection iteration met its tolerance.
    success : bool
        All designs converged.
    message : str
        What happened, including how many optima lie on a bound.
    nit : int
        Iterations (one batched evaluation of f, f', f'' each).
    nfev : int
        Batched model evaluations in all (the bracketing scan counts one per node).
    objective, weighting : str
        What was minimised.
    bounds : tuple
        (lo, hi) [``unit``].
    field, unit : str
        The field optimised and its unit ("damping", "Ns/m" for a QuarterCar).
    """

    damping: np.ndarray
    rms: np.ndarray
    gradient: np.ndarray
    at_bound: np.ndarray
    converged: np.ndarray
    success: bool
    message: str
    nit: int
    nfev: int
    objective: str
    weighting: str | None
    bounds: tuple[float, float]
    field: str = "damping"
    unit: str = "Ns/m"

    @property
    def x(self):
        """Alias of :attr:`damping` (scipy's name)."""
        return self.damping

    @property
    def fun(self):
        """Alias of :attr:`rms`."""
        return self.rms


def _not_finite(objective: str, damping, speed, where: str) -> SuspoptError:
    """The error for a model value that overflowed: the inputs are outside the model's range."""
    return SuspoptError(
        f"the mean square of {objective} is not finite at damping = {float(damping):g} Ns/m "
        f"({where}; speed = {float(speed):g} m/s): the inputs (speed, road, design fields or "
        "damping bounds) are outside the range where the model's numbers mean anything")


class _Batch:
    """A batch of designs flattened to one axis of ``size`` (the Newton iteration's layout)."""

    def __init__(self, qc: QuarterCar, road, speed, lo: float):
        base = qc.replace(damping=lo)
        self.shape = batch_shape(base, road, speed)
        self.size = size = int(np.prod(self.shape, dtype=int))

        def flat(v):
            return jnp.asarray(np.broadcast_to(np.asarray(v, np.float64), self.shape)
                               .reshape(size))

        self.qc = dataclasses.replace(base, **{n: flat(getattr(base, n)) for n in _FIELDS})
        # a road with a batch of its own is flattened with the designs; a table (or a
        # scalar road) is one road for every design
        self.road = jax.tree_util.tree_map(flat, road) if _road_is_batched(road) else road
        self.speed = flat(speed)

    def shaped(self, v):
        """A flat result back in the batch shape (a scalar for a single design)."""
        v = np.asarray(v).reshape(self.shape)
        return v[()] if v.ndim == 0 else v

    def speed_of(self, i: int) -> float:
        return float(np.asarray(self.speed)[i])


def _road_is_batched(road) -> bool:
    """Whether the road's leaves are the batch (a power-law road), not a table."""
    leaves = [np.shape(leaf) for leaf in jax.tree_util.tree_leaves(road)]
    return tuple(road_batch_shape(road)) == tuple(np.broadcast_shapes(*leaves))


def _scan(batch: _Batch, nodes, grid, objective, weighting):
    """Mean square at every scan node for every design -> (size, n_scan)."""
    omega, weights = jnp.asarray(grid.omega), jnp.asarray(grid.weights)
    scan_ms = np.empty((batch.size, len(nodes)))
    for j, node in enumerate(nodes):
        (ms_j,) = mean_squares(dataclasses.replace(batch.qc, damping=jnp.full(batch.size, node)),
                               batch.road, batch.speed, omega, weights, (objective,), weighting)
        scan_ms[:, j] = np.asarray(ms_j)
    bad = ~np.isfinite(scan_ms)
    if bad.any():
        i, j = (int(a[0]) for a in np.nonzero(bad))
        raise _not_finite(objective, nodes[j], batch.speed_of(i),
                          f"design {i} of the batch, a node of the bracketing scan")
    return scan_ms


def _newton(evaluate, x, a, b, active, xtol, maxiter):
    """Safeguarded Newton on f' = 0 inside [a, b] for the active designs.

    A Newton step that leaves the bracket, or meets f'' <= 0, is replaced by
    bisection; f' < 0 moves the lower end of the bracket, f' > 0 the upper.
    Returns (x, done mask, iterations, evaluations).
    """
    converged = np.zeros_like(active)
    nit = nfev = 0
    for nit in range(1, maxiter + 1):  # noqa: B007 - nit is reported
        if not active.any():
            nit -= 1
            break
        _, g, h = evaluate(x)
        nfev += 1
        a = np.where(active & (g < 0), x, a)
        b = np.where(active & (g > 0), x, b)
        with np.errstate(divide="ignore", invalid="ignore"):
            xn = x - g / h
        tol = xtol * np.maximum(np.abs(x), 1.0)
        small = np.isfinite(xn) & (h > 0) & (np.abs(xn - x) <= tol)
        bad = ~np.isfinite(xn) | (h <= 0) | (xn <= a) | (xn >= b)
        xn = np.where(small, np.clip(xn, a, b), np.where(bad, 0.5 * (a + b), xn))
        done = active & (small | (g == 0) | ((b - a) <= tol))
        x = np.where(active, xn, x)
        converged |= done
        active &= ~done
    return x, converged, nit, nfev


def _check_damping_inputs(qc, road, objective, weighting, bounds, grid, speed, n_scan, xtol,
                          maxiter):
    check_output(objective)
    check_weighting(weighting)
    lo, hi = check_bounds("damping", bounds, "Ns/m", QUARTER_CAR_RANGES["damping"])
    grid = check_grid(grid)
    check_speed(speed)
    n_scan = check_count("n_scan", n_scan, minimum=3)
    xtol = check_tolerance("xtol", xtol)
    maxiter = check_count("maxiter", maxiter, minimum=1)
    check_quarter_car(qc)
    check_road(road)
    return lo, hi, grid, n_scan, xtol, maxiter


#: Implementations of :func:`optimal_damping` by model class (:mod:`.registry`).
OPTIMAL_DAMPING = ModelRegistry("optimal_damping", providers=("suspopt.optimise.design",))
#: The damping interval searched when none is given for a QuarterCar or a HalfCar (the
#: report's Task 2 range) [Ns/m].
REPORT_DAMPING_BOUNDS = (1000.0, 9000.0)


@x64
def optimal_damping(model, road, speed, objective: str | None = None, bounds=None,
                    weighting=None, grid=None, *, n_scan: int = 17, xtol: float = 1e-9,
                    maxiter: int = 100, field: str | None = None) -> DampingResult:
    """The value of one field that minimises one rms response, for every design of a batch.

    Minimises f(d) = E[y^2] (the report's Eq. 26 squared) over
    ``bounds[0] <= d <= bounds[1]`` separately for each design of the batch
    given by the model's other fields (its own value of ``field`` is ignored),
    ``road`` and ``speed``.  Method, for every model: a scan of ``n_scan``
    evenly spaced values brackets the best node; then a safeguarded Newton
    iteration on f'(d) = 0 with f' and f'' from JAX (exact derivatives of the
    quadrature), falling back to bisection whenever a Newton step leaves the
    bracket (:func:`bracketed_minimum`); it stops when a step is below ``xtol``
    relative.  All designs are iterated together (one batched evaluation per
    iteration).  The model's part (the mean squares and their derivatives) is
    looked up by its class in :data:`OPTIMAL_DAMPING`:

    * a :class:`~suspopt.models.vehicle.QuarterCar`: its one ``damping``
      (closed-form transfer functions, :mod:`suspopt.spectra.kernel`; the batch
      shape is :func:`~suspopt.spectra.kernel.batch_shape`'s, so a tabulated road
      is one road and ``speed`` may be an array);
    * any other :class:`~suspopt.models.linear.LinearModel` (a
      :class:`~suspopt.models.half_car.HalfCar` too): any one of its fields, one
      speed (:func:`suspopt.optimise.design.model_optimal_damping`); the mean squares
      of the closed form registered for its class (the half car's, with the
      wheelbase delay), else of the modal form; what is not given from the model's
      ``optimise_defaults`` (a HalfCar: ``field`` "front_damping", the body over the
      damper's axle or the seat, the report's 1000-9000 Ns/m).

    An optimum on a bound (f' >= 0 at the lower bound or f' <= 0 at the upper
    one, e.g. travel, which falls monotonically with damping) is returned as
    that bound with ``at_bound`` = -1 or +1 and said in ``message``; it is a
    true (KKT) optimum of the bounded problem and counts as converged.

    Parameters
    ----------
    model : QuarterCar, HalfCar or LinearModel
        Designs [SI]; fields other than the one optimised may be arrays (a batch).
    road : PowerLawRoad or other road
        Road spectrum.
    speed : float or array_like
        Speed [m/s], > 0 (a QuarterCar's broadcasts with the batch).
    objective : str, optional
        Output name.  QuarterCar: "sprung_accel" [m/s^2] (the default),
        "tyre_force" [N], "travel" [m], ...; HalfCar: one of
        :data:`~suspopt.models.half_car.HALF_CAR_OUTPUTS` (default the body
        acceleration over the damper's axle, ``seat_accel_z`` for the seat's);
        LinearModel: one of its ``output_names`` (default the output of its
        exposure axis z).
    bounds : (float, float), optional
        Interval of ``field`` [its unit], lo < hi.  Default: the report's
        1000-9000 Ns/m for a QuarterCar or HalfCar (0 < lo there); for a
        LinearModel the field's own range (``model.fields[field].bounds``), and
        given bounds must lie inside it.
    weighting : str or mapping, optional
        ISO 2631-1 weighting: QuarterCar, of ``sprung_accel`` (e.g. "Wk");
        HalfCar and LinearModel, one name (applied to an m/s^2 objective) or a
        mapping output -> name (e.g. ``{"seat_accel_z": "Wk"}``).
    grid : FrequencyGrid, optional
        Quadrature rule; default the model's accurate rule (a LinearModel's:
        :func:`~suspopt.optimise.design.model_rule`, the default rule registered for
        its class, e.g. the half car's delay rule).
        ``FrequencyGrid.uniform()`` is the report's 4991-point Riemann sum.
    n_scan : int
        Nodes of the bracketing scan (a whole number >= 3).
    xtol : float
        Relative step tolerance on the optimum [-], 0 < xtol < 1.
    maxiter : int
        Iteration limit (>= 1).
    field : str, optional
        The field optimised: None or "damping" for a QuarterCar; for a HalfCar
        "front_damping" (default), "rear_damping" or "seat_damping" (a compliant
        seat); for a LinearModel any of its fields (required).

    Returns
    -------
    DampingResult
        ``x`` (alias ``damping``) the optimum per design, ``fun`` (alias
        ``rms``) the objective's rms there, ``success`` and ``message``.

    Raises
    ------
    SuspoptError
        Bad inputs (an unknown field or objective, bounds outside the field's
        range or lo >= hi, ...), a model that is none of the above, or a model
        value that is not finite (inputs outside the model's numeric range).
    ResourceLimitError
        A batch x scan (or batch x quadrature) beyond the memory budget
        (:mod:`suspopt.budget`).
    """
    implementation = OPTIMAL_DAMPING(model)
    return implementation(model, road, speed, objective, bounds, weighting, grid,
                          n_scan=n_scan, xtol=xtol, maxiter=maxiter, field=field)


@OPTIMAL_DAMPING.register(QuarterCar)
@x64
def quarter_car_optimal_damping(qc: QuarterCar, road, speed, objective=None, bounds=None,
                                weighting=None, grid=None, *, n_scan: int = 17,
                                xtol: float = 1e-9, maxiter: int = 100, field=None
                                ) -> DampingResult:
    """:func:`optimal_damping` of a QuarterCar's damping (closed-form kernel); arguments
    as there, ``bounds`` None the report's 1000-9000 Ns/m."""
    bounds = REPORT_DAMPING_BOUNDS if bounds is None else bounds
    if field not in (None, "damping"):
        raise SuspoptError(f"field = {field!r} is not allowed for a QuarterCar; it has one "
                           "damping: give field=None or 'damping'")
    objective = "sprung_accel" if objective is None else objective
    lo, hi, grid, n_scan, xtol, maxiter = _check_damping_inputs(
        qc, road, objective, weighting, bounds, grid, speed, n_scan, xtol, maxiter)
    shape = batch_shape(qc, road, speed)
    size = int(np.prod(shape, dtype=int))
    check_memory(8.0 * size * n_scan + 8.0 * n_scan + _BYTES_PER_NODE_DERIVATIVES * size
                 * grid.size, f"optimal_damping of {size} design(s) with n_scan = {n_scan}",
                 "use fewer scan nodes (the default 17 brackets the optimum) or fewer designs "
                 "per call")
    batch = _Batch(qc, road, speed, lo)
    omega, weights = jnp.asarray(grid.omega), jnp.asarray(grid.weights)

    def evaluate(d):
        ms, g, h = _damping_derivatives(jnp.asarray(d), batch.qc, batch.road, batch.speed,
                                        omega, weights, objective, weighting)
        return np.asarray(ms), np.asarray(g), np.asarray(h)

    found = bracketed_minimum(evaluate, lambda nodes: _scan(batch, nodes, grid, objective,
                                                            weighting),
                              lo, hi, size, n_scan, xtol, maxiter)
    # the reported rms is the entry point's (sharp resonances re-integrated on a refined
    # rule, spectral.resolve_flagged), so it is the value so.rms gives at the optimum
    at = qc.replace(damping=batch.shaped(found.x)) if shape else qc.replace(
        damping=float(found.x[0]))
    exact = np.broadcast_to(np.asarray(mean_square(at, road, speed, objective, grid, weighting)),
                            shape).reshape(-1)
    found = dataclasses.replace(found, f=np.array(exact, dtype=np.float64))
    return damping_result(found, batch.shaped, objective, weighting, (lo, hi), xtol)


@dataclasses.dataclass(frozen=True)
class BracketedMinimum:
    """What :func:`bracketed_minimum` found, per design of a flat batch (arrays of (size,)).

    Attributes
    ----------
    x, f, g : ndarray
        Minimiser, objective f(x) and its derivative f'(x) there.
    at_bound : ndarray of int8
        -1 / +1 where x is the lower / upper bound (a KKT optimum), 0 inside.
    converged : ndarray of bool
    nit, nfev : int
        Newton iterations and batched evaluations in all (a scan node counts one).
    """

    x: np.ndarray
    f: np.ndarray
    g: np.ndarray
    at_bound: np.ndarray
    converged: np.ndarray
    nit: int
    nfev: int


def bracketed_minimum(evaluate, scan, lo: float, hi: float, size: int, n_scan: int,
                      xtol: float, maxiter: int) -> BracketedMinimum:
    """Exact minimisers of a batch of independent 1-D problems on [lo, hi].

    The method of :func:`optimal_damping` for any model: a scan of ``n_scan``
    evenly spaced nodes brackets the best node of each design; an optimum on a
    bound (f' >= 0 at lo with the best node there, f' <= 0 at hi likewise) is
    kept as that bound; the others are found by a safeguarded Newton iteration
    on f' = 0 inside the bracket (bisection whenever a Newton step leaves it or
    meets f'' <= 0), all designs iterated together.

    Parameters
    ----------
    evaluate : callable
        x (size,) -> (f, f', f'') at x, numpy arrays (size,).
    scan : callable
        nodes (n_scan,) -> f at every node for every design, (size, n_scan).
    lo, hi : float
        The interval (lo < hi).
    size, n_scan, xtol, maxiter
        Batch size, scan nodes (>= 3), relative step tolerance, iteration limit.
    """
    # 1. bracketing scan: one batched evaluation per node
    nodes = np.linspace(lo, hi, n_scan)
    k = np.argmin(scan(nodes), axis=1)
    a = nodes[np.maximum(k - 1, 0)]
    b = nodes[np.minimum(k + 1, n_scan - 1)]
    # 2. bound checks at the scan's ends
    _, g_lo, _ = evaluate(np.full(size, lo))
    _, g_hi, _ = evaluate(np.full(size, hi))
    at_bound = np.zeros(size, dtype=np.int8)
    at_bound[(k == 0) & (g_lo >= 0)] = -1
    at_bound[(k == n_scan - 1) & (g_hi <= 0)] = 1
    x = np.where(at_bound == -1, lo, np.where(at_bound == 1, hi, nodes[k]))
    # 3. safeguarded Newton on f' = 0 inside [a, b]
    x, done, nit, n_newton = _newton(evaluate, x, a, b, at_bound == 0, xtol, maxiter)
    f, g, _ = evaluate(x)
    return BracketedMinimum(x=x, f=f, g=g, at_bound=at_bound, converged=(at_bound != 0) | done,
                            nit=int(nit), nfev=int(n_scan + 2 + n_newton + 1))


def damping_result(found: BracketedMinimum, shaped, objective: str, weighting,
                   bounds: tuple[float, float], xtol: float, field: str = "damping",
                   unit: str = "Ns/m") -> DampingResult:
    """The :class:`DampingResult` of a :func:`bracketed_minimum` of mean squares.

    ``found.f`` are mean squares [unit^2] and ``found.g`` their derivatives;
    ``shaped`` puts a flat array back in the batch shape; ``field`` [``unit``] is what
    was optimised.
    """
    lo, hi = bounds
    converged, at_bound = found.converged, found.at_bound
    rms_ = np.sqrt(found.f)
    grad_rms = found.g / (2.0 * rms_)
    n_lo, n_hi = int(np.sum(at_bound == -1)), int(np.sum(at_bound == 1))
    success = bool(converged.all())
    msg = (f"{'converged' if success else 'NOT converged'}: {int(converged.sum())}/"
           f"{converged.size} designs to a relative step of {xtol:g} in {found.nit} iterations")
    if n_lo or n_hi:
        msg += (f"; optimum on a bound for {n_lo + n_hi} design(s) ({n_lo} at the lower "
                f"bound {lo:g} {unit}, {n_hi} at the upper bound {hi:g} {unit}): widen the bounds "
                f"to look further")
    return DampingResult(damping=shaped(found.x), rms=shaped(rms_), gradient=shaped(grad_rms),
                         at_bound=shaped(at_bound), converged=shaped(converged),
                         success=success, message=msg, nit=found.nit, nfev=found.nfev,
                         objective=objective, weighting=weighting, bounds=(lo, hi),
                         field=field, unit=unit)


def _rms_checked(qc, road, speed, outputs, grid, weighting) -> dict[str, np.ndarray]:
    """rms of ``outputs`` (a dict of arrays in the batch shape); non-finite values refused."""
    r = rms(qc, road, speed, tuple(outputs), grid, weighting)
    for o, v in r.items():
        bad = ~np.isfinite(np.asarray(v))
        if bad.any():
            d = np.broadcast_to(np.asarray(qc.damping), np.shape(v))[bad].flat[0]
            s = np.broadcast_to(np.asarray(speed), np.shape(v))[bad].flat[0]
            raise _not_finite(o, d, s, "a design of the table")
    return {o: np.atleast_1d(np.asarray(v, dtype=np.float64)) for o, v in r.items()}


def _damping_grid(lo: float, hi: float, step, n_stiff: int, grid) -> np.ndarray:
    """The report's damping grid lo:step:hi [Ns/m], sized against the memory budget."""
    check_positive("step", step, " [Ns/m]")
    step = float(step)
    count = np.floor((hi - lo) / step + 1e-9) + 1.0  # a float: step may be tiny
    if count < 2:
        raise SuspoptError(f"step = {step:g} Ns/m leaves one damping value in "
                           f"{lo:g}..{hi:g} Ns/m; it must be <= {hi - lo:g} Ns/m (the width "
                           "of the damping bounds) to compare dampings")
    check_memory(_BYTES_PER_NODE_VALUE * n_stiff * count * grid.size + 8.0 * count,
                 f"a damping table of {n_stiff} stiffness(es) x {count:.6g} dampings "
                 f"(step {step:g} Ns/m) on {grid.size} quadrature nodes",
                 "use fewer stiffnesses, a coarser damping step or the continuous optimum "
                 "(step=None)")
    return lo + step * np.arange(int(count))


def _grid_optima(qc, road, speed, stiff, damp, grid, weighting):
    """Argmin of comfort and grip on the damping grid (the report's Task 2.2 method)."""
    n = len(damp)
    sweep = qc.replace(spring_stiffness=stiff[:, None], damping=damp[None, :])
    r = _rms_checked(sweep, road, speed, ("sprung_accel", "tyre_force"), grid, weighting)
    r = {o: v.reshape(len(stiff), n) for o, v in r.items()}
    ic = np.argmin(r["sprung_accel"], axis=1)
    ig = np.argmin(r["tyre_force"], axis=1)
    c_b = np.where(ic == 0, -1, np.where(ic == n - 1, 1, 0))
    g_b = np.where(ig == 0, -1, np.where(ig == n - 1, 1, 0))
    return damp[ic], damp[ig], c_b, g_b


@x64
def damping_table(qc: QuarterCar, road, speed, spring_stiffness, bounds=(1000.0, 9000.0),
                  step: float | None = None, grid=None, weighting=None) -> pd.DataFrame:
    """The report's Table 2: comfort, grip and mean optimal damping per spring stiffness.

    Parameters
    ----------
    qc : QuarterCar
        Base corner (scalar) [SI].
    road, speed
        Road spectrum and speed [m/s] (one road and one speed for the table).
    spring_stiffness : array_like
        Spring stiffnesses c_s [N/m] (one row each).
    bounds : (float, float)
        Damping interval [Ns/m].
    step : float, optional
        If given, the report's method: the argmin on the damping grid
        ``lo:step:hi`` [Ns/m] (Task 2.2, 100 Ns/m; at most the width of the
        bounds).  If None, the exact continuous optimum (:func:`optimal_damping`).
    grid : FrequencyGrid, optional
        Quadrature rule (``FrequencyGrid.uniform()`` is the report's).
    weighting : str, optional
        ISO 2631-1 weighting of the comfort objective (the report's Table 2 uses none).

    Returns
    -------
    DataFrame
        Columns spring_stiffness [N/m], comfort_damping, grip_damping, mean_damping
        [Ns/m] (mean = (comfort + grip)/2, the report's rule), sprung_accel_rms at
        the comfort optimum [m/s^2], tyre_force_rms at the grip optimum [N], both rms
        at the mean optimum, travel_rms at the mean optimum [m], and
        comfort_at_bound / grip_at_bound (-1, 0, +1).  ``df.attrs["units"]``
        maps each column to its unit (:data:`DAMPING_TABLE_UNITS`).

    Raises
    ------
    SuspoptError
        Bad inputs (a batched corner, road or speed; a step wider than the
        bounds), or model values that are not finite.
    ResourceLimitError
        A stiffness x damping grid beyond the memory budget.
    """
    lo, hi = check_bounds("damping", bounds, "Ns/m", QUARTER_CAR_RANGES["damping"])
    check_quarter_car(qc)
    check_road(road)
    stiff = np.atleast_1d(np.asarray(spring_stiffness, dtype=np.float64))
    check_positive("spring_stiffness", stiff, f" [{QUARTER_CAR_UNITS['spring_stiffness']}]")
    if stiff.ndim != 1:
        raise SuspoptError(f"spring_stiffness must be a list of values [N/m], got an array "
                           f"of shape {stiff.shape}")
    check_speed(speed)
    if batch_shape(qc, road, speed) != ():
        raise SuspoptError("damping_table needs one base corner, one road and one speed; got "
                           f"a batch of shape {batch_shape(qc, road, speed)} (give the "
                           "stiffnesses as spring_stiffness)")
    check_weighting(weighting)
    grid = check_grid(grid)
    batch = qc.replace(spring_stiffness=stiff)
    if step is None:
        comfort = optimal_damping(batch, road, speed, "sprung_accel", (lo, hi), weighting, grid)
        grip = optimal_damping(batch, road, speed, "tyre_force", (lo, hi), None, grid)
        c_d, g_d = np.atleast_1d(comfort.damping), np.atleast_1d(grip.damping)
        c_b, g_b = np.atleast_1d(comfort.at_bound), np.atleast_1d(grip.at_bound)
    else:
        damp = _damping_grid(lo, hi, step, len(stiff), grid)
        c_d, g_d, c_b, g_b = _grid_optima(qc, road, speed, stiff, damp, grid, weighting)
    mean = 0.5 * (c_d + g_d)
    # one evaluation at the three dampings (weighting applies to sprung_accel only)
    three = _rms_checked(qc.replace(spring_stiffness=np.tile(stiff, 3),
                                    damping=np.concatenate([c_d, g_d, mean])), road, speed,
                         ("sprung_accel", "tyre_force", "travel"), grid, weighting)
    n_s = len(stiff)
    at_c = {k: v[:n_s] for k, v in three.items()}
    at_g = {k: v[n_s:2 * n_s] for k, v in three.items()}
    at_m = {k: v[2 * n_s:] for k, v in three.items()}
    df = pd.DataFrame({
        "spring_stiffness": stiff, "comfort_damping": c_d, "grip_damping": g_d,
        "mean_damping": mean, "sprung_accel_rms_at_comfort": at_c["sprung_accel"],
        "tyre_force_rms_at_grip": at_g["tyre_force"],
        "sprung_accel_rms_at_mean": at_m["sprung_accel"],
        "tyre_force_rms_at_mean": at_m["tyre_force"], "travel_rms_at_mean": at_m["travel"],
        "comfort_at_bound": c_b.astype(int), "grip_at_bound": g_b.astype(int)})
    df.attrs["units"] = dict(DAMPING_TABLE_UNITS)
    return df
