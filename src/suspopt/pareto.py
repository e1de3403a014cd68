"""Optimal damping and Pareto fronts of ride comfort against road grip.

Three tools replace the reference report's grid search (its Task 2.2 picks the
damping that minimises each rms on a 100 Ns/m grid, then averages the two):

* :func:`optimal_damping` -- the exact minimiser d_s* of one rms objective over
  a damping interval, for every design of a batch at once.  Each design's
  problem is one-dimensional and independent, so the batch is solved together
  by a safeguarded Newton iteration on the derivative f'(d_s) = 0, with f' and
  f'' from ``jax.grad`` through the closed-form transfer functions and the
  quadrature (:mod:`suspopt.spectral`), inside a bracket kept by bisection.
* :func:`pareto_front` -- the comfort/grip trade-off over a box of design
  fields (e.g. spring stiffness x damping), traced by a gradient-based
  scalarisation (Pascoletti-Serafini, the inequality form of normal-boundary
  intersection) solved with scipy's SLSQP on JAX gradients, warm-started along
  the front and re-spaced to equal arc length.
* :func:`pareto_filter` -- the non-dominated rows of any table (e.g. a sweep).

Everything minimises; rms values are in the output's unit (m/s^2, N, m).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from ._jax import jax, jnp
from .errors import InfeasibleError, SuspoptError, check_positive
from .quarter_car import OUTPUTS
from .spectral import FrequencyGrid, _mean_squares, check_weighting, default_grid
from .vehicle import QuarterCar

__all__ = ["optimal_damping", "DampingResult", "pareto_front", "ParetoFront", "pareto_filter",
           "damping_table", "compare_to_front"]

_FIELDS = QuarterCar.field_names()
_UNITS = {"sprung_mass": "kg", "unsprung_mass": "kg", "spring_stiffness": "N/m",
          "damping": "Ns/m", "tyre_stiffness": "N/m", "tyre_damping": "Ns/m"}


# --------------------------------------------------------------------------- helpers

def _check_grid(grid) -> FrequencyGrid:
    grid = default_grid() if grid is None else grid
    if not isinstance(grid, FrequencyGrid):
        raise SuspoptError(f"grid must be a FrequencyGrid or None, got {type(grid).__name__}")
    return grid


def _check_objective(name, what="objective") -> str:
    if not isinstance(name, str) or name not in OUTPUTS:
        raise SuspoptError(f"{what} = {name!r} is not known; allowed: {', '.join(OUTPUTS)}")
    return name


def _check_interval(name: str, bounds, unit: str) -> tuple[float, float]:
    try:
        lo, hi = (float(b) for b in bounds)
    except (TypeError, ValueError):
        raise SuspoptError(f"bounds for {name} = {bounds!r} must be a pair (lo, hi) [{unit}]"
                           ) from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise SuspoptError(f"bounds for {name} = ({lo!r}, {hi!r}) must be finite [{unit}]")
    if lo <= 0:
        raise SuspoptError(f"bounds for {name} = ({lo!r}, {hi!r}): the lower bound must be > 0 "
                           f"[{unit}]")
    if not lo < hi:
        raise SuspoptError(f"bounds for {name} = ({lo!r}, {hi!r}): lo must be < hi [{unit}]")
    return lo, hi


def _road_leaves(road):
    return [np.shape(leaf) for leaf in jax.tree_util.tree_leaves(road)]


# --------------------------------------------------------------------------- optimal damping

@functools.partial(jax.jit, static_argnames=("output", "weighting"))
def _damping_derivatives(d, qc, road, speed, omega, weights, output, weighting):
    """Mean square f(d), f'(d), f''(d) per design (the batch is separable)."""

    def total(dd):
        (ms,) = _mean_squares(dataclasses.replace(qc, damping=dd), road, speed, omega, weights,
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
        Optimal damping d_s* [Ns/m], one per design (batch shape).
    rms : ndarray
        rms of the objective at d_s* (output's unit; weighted if a weighting was given).
    gradient : ndarray
        d rms / d d_s at d_s* [unit/(Ns/m)]: ~0 inside the bounds, the sign of the
        bound's pull on a bound.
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
        (lo, hi) [Ns/m].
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

    @property
    def x(self):
        """Alias of :attr:`damping` (scipy's name)."""
        return self.damping

    @property
    def fun(self):
        """Alias of :attr:`rms`."""
        return self.rms


def optimal_damping(qc: QuarterCar, road, speed, objective: str = "sprung_accel",
                    bounds=(1000.0, 9000.0), weighting=None, grid=None, *, n_scan: int = 17,
                    xtol: float = 1e-9, maxiter: int = 100) -> DampingResult:
    """Damping that minimises one rms response, for every design of a batch.

    Minimises f(d_s) = E[y^2] (the report's Eq. 26 squared) over
    ``bounds[0] <= d_s <= bounds[1]`` separately for each design of the batch
    given by ``qc``'s other fields, ``road`` and ``speed`` (its own damping is
    ignored).  Method: a scan of ``n_scan`` evenly spaced dampings brackets the
    best node; then a safeguarded Newton iteration on f'(d_s) = 0 with f' and
    f'' from ``jax.grad``/``jax.jvp`` (exact derivatives of the quadrature),
    falling back to bisection whenever a Newton step leaves the bracket.  All
    designs are iterated together (one batched evaluation per iteration).

    An optimum on a bound (f' >= 0 at the lower bound or f' <= 0 at the upper
    one, e.g. travel, which falls monotonically with damping) is returned as
    that bound with ``at_bound`` = -1 or +1 and said in ``message``; it is a
    true (KKT) optimum of the bounded problem and counts as converged.

    Parameters
    ----------
    qc : QuarterCar
        Designs [SI]; fields other than ``damping`` may be arrays (a batch).
    road : PowerLawRoad or other road
        Road spectrum.
    speed : float or array_like
        Speed [m/s], > 0; broadcasts with the batch.
    objective : str
        "sprung_accel" [m/s^2], "tyre_force" [N], "travel" [m] (or any output name).
    bounds : (float, float)
        Damping interval [Ns/m], 0 < lo < hi.  Default the report's 1000-9000 Ns/m.
    weighting : str, optional
        ISO 2631-1 weighting of ``sprung_accel`` (e.g. "Wk").
    grid : FrequencyGrid, optional
        Quadrature rule; default the package's accurate rule.
        ``FrequencyGrid.uniform()`` is the report's 4991-point Riemann sum.
    n_scan : int
        Nodes of the bracketing scan (>= 3).
    xtol : float
        Relative step tolerance on d_s [-].
    maxiter : int
        Iteration limit.

    Returns
    -------
    DampingResult
    """
    _check_objective(objective)
    check_weighting(weighting)
    lo, hi = _check_interval("damping", bounds, "Ns/m")
    grid = _check_grid(grid)
    check_positive("speed", speed, " [m/s]")
    n_scan = int(n_scan)
    if n_scan < 3:
        raise SuspoptError(f"n_scan = {n_scan!r} must be >= 3")
    if not isinstance(qc, QuarterCar):
        raise SuspoptError(f"qc must be a QuarterCar, got {type(qc).__name__}")

    base = qc.replace(damping=lo)
    shape = tuple(np.broadcast_shapes(base.shape, np.shape(speed), *_road_leaves(road)))
    size = int(np.prod(shape, dtype=int))
    flat = {n: jnp.asarray(np.broadcast_to(np.asarray(getattr(base, n), dtype=np.float64),
                                            shape).reshape(size)) for n in _FIELDS}
    qcf = dataclasses.replace(base, **flat)
    roadf = jax.tree_util.tree_map(
        lambda leaf: jnp.asarray(np.broadcast_to(np.asarray(leaf, np.float64), shape)
                                 .reshape(size)), road)
    speedf = jnp.asarray(np.broadcast_to(np.asarray(speed, np.float64), shape).reshape(size))
    omega, weights = jnp.asarray(grid.omega), jnp.asarray(grid.weights)

    def evaluate(d):
        ms, g, h = _damping_derivatives(jnp.asarray(d), qcf, roadf, speedf, omega, weights,
                                        objective, weighting)
        return np.asarray(ms), np.asarray(g), np.asarray(h)

    # 1. bracketing scan: one batched evaluation per node (memory ~ batch x nodes of the rule)
    nodes = np.linspace(lo, hi, n_scan)
    scan_ms = np.empty((size, n_scan))
    for j, node in enumerate(nodes):
        (ms_j,) = _mean_squares(dataclasses.replace(qcf, damping=jnp.full(size, node)), roadf,
                                speedf, omega, weights, (objective,), weighting)
        scan_ms[:, j] = np.asarray(ms_j)
    k = np.argmin(scan_ms, axis=1)
    a = nodes[np.maximum(k - 1, 0)]
    b = nodes[np.minimum(k + 1, n_scan - 1)]
    nfev = n_scan

    # 2. bound checks at the scan's ends
    _, g_lo, _ = evaluate(np.full(size, lo))
    _, g_hi, _ = evaluate(np.full(size, hi))
    nfev += 2
    at_bound = np.zeros(size, dtype=np.int8)
    at_bound[(k == 0) & (g_lo >= 0)] = -1
    at_bound[(k == n_scan - 1) & (g_hi <= 0)] = 1
    x = np.where(at_bound == -1, lo, np.where(at_bound == 1, hi, nodes[k]))
    active = at_bound == 0
    converged = ~active
    # 3. safeguarded Newton on f' = 0 inside [a, b]
    nit = 0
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
    ms, g, _ = evaluate(x)
    nfev += 1
    rms = np.sqrt(ms)
    grad_rms = g / (2.0 * rms)
    n_lo, n_hi = int(np.sum(at_bound == -1)), int(np.sum(at_bound == 1))
    success = bool(converged.all())
    msg = (f"{'converged' if success else 'NOT converged'}: {int(converged.sum())}/{size} "
           f"designs to a relative step of {xtol:g} in {nit} iterations")
    if n_lo or n_hi:
        msg += (f"; optimum on a bound for {n_lo + n_hi} design(s) ({n_lo} at the lower "
                f"bound {lo:g} Ns/m, {n_hi} at the upper bound {hi:g} Ns/m): widen the bounds "
                f"to look further")

    def shaped(v):
        v = np.asarray(v).reshape(shape)
        return v[()] if v.ndim == 0 else v

    return DampingResult(damping=shaped(x), rms=shaped(rms), gradient=shaped(grad_rms),
                         at_bound=shaped(at_bound), converged=shaped(converged),
                         success=success, message=msg, nit=int(nit), nfev=int(nfev),
                         objective=objective, weighting=weighting, bounds=(lo, hi))


def damping_table(qc: QuarterCar, road, speed, spring_stiffness, bounds=(1000.0, 9000.0),
                  step: float | None = None, grid=None, weighting=None) -> pd.DataFrame:
    """The report's Table 2: comfort, grip and mean optimal damping per spring stiffness.

    Parameters
    ----------
    qc : QuarterCar
        Base corner (scalar) [SI].
    road, speed
        Road spectrum and speed [m/s].
    spring_stiffness : array_like
        Spring stiffnesses c_s [N/m] (one row each).
    bounds : (float, float)
        Damping interval [Ns/m].
    step : float, optional
        If given, the report's method: the argmin on the damping grid
        ``lo:step:hi`` [Ns/m] (Task 2.2, 100 Ns/m).  If None, the exact
        continuous optimum (:func:`optimal_damping`).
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
        comfort_at_bound / grip_at_bound (-1, 0, +1).
    """
    lo, hi = _check_interval("damping", bounds, "Ns/m")
    stiff = np.atleast_1d(np.asarray(spring_stiffness, dtype=np.float64))
    check_positive("spring_stiffness", stiff, " [N/m]")
    grid = _check_grid(grid)
    batch = qc.replace(spring_stiffness=stiff)
    if step is None:
        comfort = optimal_damping(batch, road, speed, "sprung_accel", (lo, hi), weighting, grid)
        grip = optimal_damping(batch, road, speed, "tyre_force", (lo, hi), None, grid)
        c_d, g_d = np.atleast_1d(comfort.damping), np.atleast_1d(grip.damping)
        c_b, g_b = np.atleast_1d(comfort.at_bound), np.atleast_1d(grip.at_bound)
    else:
        check_positive("step", step, " [Ns/m]")
        n = int(np.floor((hi - lo) / step + 1e-9)) + 1
        damp = lo + step * np.arange(n)
        sweep = qc.replace(spring_stiffness=stiff[:, None], damping=damp[None, :])
        r = _rms_dict(sweep, road, speed, ("sprung_accel", "tyre_force"), grid, weighting)
        ic = np.argmin(r["sprung_accel"], axis=1)
        ig = np.argmin(r["tyre_force"], axis=1)
        c_d, g_d = damp[ic], damp[ig]
        c_b = np.where(ic == 0, -1, np.where(ic == n - 1, 1, 0))
        g_b = np.where(ig == 0, -1, np.where(ig == n - 1, 1, 0))
    mean = 0.5 * (c_d + g_d)
    # one evaluation at the three dampings (weighting applies to sprung_accel only)
    three = _rms_dict(qc.replace(spring_stiffness=np.tile(stiff, 3),
                                 damping=np.concatenate([c_d, g_d, mean])), road, speed,
                      ("sprung_accel", "tyre_force", "travel"), grid, weighting)
    n_s = len(stiff)
    at_c = {k: v[:n_s] for k, v in three.items()}
    at_g = {k: v[n_s:2 * n_s] for k, v in three.items()}
    at_m = {k: v[2 * n_s:] for k, v in three.items()}
    return pd.DataFrame({
        "spring_stiffness": stiff, "comfort_damping": c_d, "grip_damping": g_d,
        "mean_damping": mean, "sprung_accel_rms_at_comfort": at_c["sprung_accel"],
        "tyre_force_rms_at_grip": at_g["tyre_force"],
        "sprung_accel_rms_at_mean": at_m["sprung_accel"],
        "tyre_force_rms_at_mean": at_m["tyre_force"], "travel_rms_at_mean": at_m["travel"],
        "comfort_at_bound": c_b.astype(int), "grip_at_bound": g_b.astype(int)})


def _rms_dict(qc, road, speed, outputs, grid, weighting):
    ms = _mean_squares(qc, road, jnp.asarray(speed, dtype=jnp.float64), jnp.asarray(grid.omega),
                       jnp.asarray(grid.weights), tuple(outputs), weighting)
    shape = np.broadcast_shapes(qc.shape, np.shape(speed), *_road_leaves(road))
    return {o: np.broadcast_to(np.sqrt(np.asarray(m)), shape) for o, m in zip(outputs, ms,
                                                                              strict=True)}


# --------------------------------------------------------------------------- pareto filter

def _objective_matrix(df: pd.DataFrame, objectives) -> tuple[np.ndarray, list[str]]:
    if isinstance(objectives, str):
        objectives = (objectives,)
    cols = []
    for name in objectives:
        if name in df.columns:
            cols.append(name)
        elif isinstance(name, str) and f"{name}_rms" in df.columns:
            cols.append(f"{name}_rms")
        else:
            raise SuspoptError(f"objective {name!r} is not a column of the table (nor "
                               f"{name}_rms); columns: {', '.join(map(str, df.columns))}")
    if not cols:
        raise SuspoptError("objectives is empty; give at least one column name")
    try:
        f = df[cols].to_numpy(dtype=np.float64)
    except (TypeError, ValueError):
        raise SuspoptError(f"objective columns {cols} must be numeric") from None
    bad = ~np.isfinite(f)
    if bad.any():
        col = cols[int(np.nonzero(bad.any(axis=0))[0][0])]
        raise SuspoptError(f"objective column {col!r} holds a non-finite value; rows with "
                           "NaN/inf cannot be ranked (drop them first)")
    return f, cols


def _nondominated_mask(f: np.ndarray, block: int = 512) -> np.ndarray:
    """Mask of the rows of ``f`` (n, k) that no other row dominates (minimisation).

    Row j dominates row i when f_j <= f_i in every column and f_j < f_i in at
    least one; identical rows do not dominate each other.
    """
    n, k = f.shape
    if n == 0:
        return np.zeros(0, dtype=bool)
    if k == 1:
        return f[:, 0] == f[:, 0].min()
    uniq, inverse = np.unique(f, axis=0, return_inverse=True)  # lexicographic order
    inverse = inverse.reshape(-1)
    m = len(uniq)
    if k == 2:
        # sorted by (f1, f2): a unique point is dominated iff an earlier one has f2 <= its f2
        prev_min = np.concatenate(([np.inf], np.minimum.accumulate(uniq[:-1, 1])))
        keep_u = uniq[:, 1] < prev_min
    else:
        # block-nested loop in order of the sum: only earlier points can dominate
        order = np.argsort(uniq.sum(axis=1), kind="stable")
        u_sorted = uniq[order]
        keep_sorted = np.zeros(m, dtype=bool)
        front = np.empty((0, k))
        for start in range(0, m, block):
            blk = u_sorted[start:start + block]
            dom = np.zeros(len(blk), dtype=bool)
            if len(front):
                le = np.all(front[None, :, :] <= blk[:, None, :], axis=2)
                lt = np.any(front[None, :, :] < blk[:, None, :], axis=2)
                dom |= np.any(le & lt, axis=1)
            le = np.all(blk[None, :, :] <= blk[:, None, :], axis=2)
            lt = np.any(blk[None, :, :] < blk[:, None, :], axis=2)
            dom |= np.any(le & lt, axis=1)
            keep_sorted[start:start + len(blk)] = ~dom
            front = np.vstack([front, blk[~dom]])
        keep_u = np.empty(m, dtype=bool)
        keep_u[order] = keep_sorted
    return keep_u[inverse]


def pareto_filter(df: pd.DataFrame, objectives=("sprung_accel", "tyre_force")) -> pd.DataFrame:
    """The non-dominated rows of a table (every objective minimised).

    Parameters
    ----------
    df : DataFrame
        Any table, e.g. from :func:`suspopt.sweep` or :func:`pareto_front`.
    objectives : sequence of str
        Column names, or output names ``x`` whose column is ``x_rms``.

    Returns
    -------
    DataFrame
        The rows that no other row dominates, in their original order and with
        their index (a row dominates another when it is no worse in every
        objective and better in one; equal rows are all kept).  Two objectives:
        one lexicographic sort and a running minimum, O(n log n); more: a
        vectorised block-nested loop in order of the objectives' sum.

    Raises
    ------
    SuspoptError
        If a name is not a column, or an objective value is not finite.
    """
    if not isinstance(df, pd.DataFrame):
        if isinstance(df, ParetoFront):
            df = df.points
        else:
            raise SuspoptError(f"pareto_filter needs a pandas DataFrame, got "
                               f"{type(df).__name__}")
    f, _ = _objective_matrix(df, objectives)
    return df[_nondominated_mask(f)]


# --------------------------------------------------------------------------- the problem

@functools.partial(jax.jit, static_argnames=("fields", "outputs", "weighting"))
def _rms_batch(x, qc, road, speed, omega, weights, fields, outputs, weighting):
    """rms of ``outputs`` (last axis) at designs x (..., n_fields) [SI]."""
    qc2 = dataclasses.replace(qc, **{f: x[..., i] for i, f in enumerate(fields)})
    ms = _mean_squares(qc2, road, speed, omega, weights, outputs, weighting)
    return jnp.stack([jnp.sqrt(m) for m in ms], axis=-1)


@functools.partial(jax.jit, static_argnames=("fields", "outputs", "weighting"))
def _rms_and_jacobian(x, qc, road, speed, omega, weights, fields, outputs, weighting):
    def one(xx):
        return _rms_batch(xx, qc, road, speed, omega, weights, fields, outputs, weighting)

    return one(x), jax.jacfwd(one)(x)


class _Problem:
    """The multi-objective problem in scaled variables u in [0, 1]^n, x = lo + u (hi - lo)."""

    def __init__(self, qc, road, speed, bounds, objectives, constraints, weighting, grid):
        self.qc, self.road, self.speed = qc, road, float(speed)
        self.fields = tuple(bounds)
        self.lo = np.array([bounds[f][0] for f in self.fields])
        self.hi = np.array([bounds[f][1] for f in self.fields])
        self.objectives = tuple(objectives)
        self.constraints = dict(constraints)
        outs = list(self.objectives)
        for o in [*self.constraints, "sprung_accel", "tyre_force", "travel"]:
            if o not in outs:
                outs.append(o)
        self.outputs = tuple(outs)
        self.obj_idx = [self.outputs.index(o) for o in self.objectives]
        self.con_idx = [self.outputs.index(o) for o in self.constraints]
        self.limits = np.array([self.constraints[o] for o in self.constraints])
        self.weighting, self.grid = weighting, grid
        self._args = (qc, road, jnp.float64(self.speed), jnp.asarray(grid.omega),
                      jnp.asarray(grid.weights))
        self.nfev = 0  # designs evaluated (values)
        self.njev = 0  # designs whose gradient was evaluated
        self._cache: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}

    def x_of(self, u):
        return self.lo + np.asarray(u) * (self.hi - self.lo)

    def u_of(self, x):
        return (np.asarray(x, dtype=np.float64) - self.lo) / (self.hi - self.lo)

    def values(self, U) -> np.ndarray:
        """rms of every output at scaled designs U (m, n) -> (m, n_outputs)."""
        U = np.atleast_2d(U)
        self.nfev += len(U)
        return np.asarray(_rms_batch(jnp.asarray(self.x_of(U)), *self._args, self.fields,
                                     self.outputs, self.weighting))

    def values_jac(self, u):
        """(rms (n_outputs,), d rms / d u (n_outputs, n)) at one scaled design (cached)."""
        u = np.asarray(u, dtype=np.float64)
        key = u.tobytes()
        hit = self._cache.get(key)
        if hit is None:
            v, j = _rms_and_jacobian(jnp.asarray(self.x_of(u)), *self._args, self.fields,
                                     self.outputs, self.weighting)
            hit = (np.asarray(v), np.asarray(j) * (self.hi - self.lo)[None, :])
            self.nfev += 1
            self.njev += 1
            if len(self._cache) > 64:
                self._cache.clear()
            self._cache[key] = hit
        return hit

    def con_fun(self, u):
        if not self.constraints:
            return np.zeros(0)
        v, _ = self.values_jac(u)
        return 1.0 - v[self.con_idx] / self.limits

    def con_jac(self, u):
        _, j = self.values_jac(u)
        return -j[self.con_idx] / self.limits[:, None]

    def starts(self, k: int = 5) -> np.ndarray:
        n = len(self.fields)
        if n <= 3:
            axes = [np.linspace(0.0, 1.0, k)] * n
            return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, n)
        return np.random.default_rng(0).random((k ** 3, n))


def _snap(u, tol=1e-10):
    """Clip scaled variables to [0, 1], snapping values within ``tol`` of a bound onto it."""
    u = np.clip(np.asarray(u, dtype=np.float64), 0.0, 1.0)
    return np.where(u < tol, 0.0, np.where(u > 1.0 - tol, 1.0, u))


def _kkt_residual(z, jac, bounds, cons, active_tol=1e-7) -> float:
    """First-order optimality residual of min f(z) s.t. c(z) >= 0, bounds, at z.

    Solves grad f = sum_i lambda_i grad c_i, lambda >= 0, over the active
    constraints and bounds by non-negative least squares; returns the relative
    residual ||A lambda - grad f|| / max(||grad f||, 1).
    """
    from scipy.optimize import nnls

    g = np.asarray(jac(z), dtype=np.float64)
    cols = []
    for c in cons:
        val = np.atleast_1d(c["fun"](z))
        jc = np.atleast_2d(c["jac"](z))
        cols += [jc[i] for i in np.nonzero(val <= active_tol)[0]]
    for j, (lo, hi) in enumerate(bounds):
        e = np.zeros_like(z)
        if lo is not None and z[j] - lo <= active_tol:
            e[j] = 1.0
            cols.append(e.copy())
        if hi is not None and hi - z[j] <= active_tol:
            e[j] = -1.0
            cols.append(e)
    if not cols:
        return float(np.linalg.norm(g) / max(np.linalg.norm(g), 1.0))
    A = np.array(cols).T
    lam, res = nnls(A, g)
    return float(res / max(np.linalg.norm(g), 1.0))


def _slsqp(fun, jac, z0, bounds, cons, maxiter=200, ftol=1e-10, hard=None):
    """SLSQP; ``res.ok`` is True when it converged or its point passes a KKT check.

    SLSQP's exit 8 ("positive directional derivative in line search") means it
    cannot decrease further at working precision; the point is accepted when
    the first-order conditions hold to 1e-6 (:func:`_kkt_residual`).  ``hard``
    (default all of ``cons``) must hold to 1e-8 for ``ok``.
    """
    from scipy.optimize import minimize

    res = minimize(fun, z0, jac=jac, method="SLSQP", bounds=bounds, constraints=cons,
                   options={"maxiter": maxiter, "ftol": ftol})
    z = np.clip(res.x, [b[0] if b[0] is not None else -np.inf for b in bounds],
                [b[1] if b[1] is not None else np.inf for b in bounds])
    feasible = all(np.all(np.atleast_1d(c["fun"](z)) >= -1e-8)
                   for c in (cons if hard is None else hard))
    res.kkt = _kkt_residual(z, jac, bounds, cons)
    res.ok = bool(feasible and (res.success or (res.status == 8 and res.kkt < 1e-6)))
    return res


def _minimise_output(prob: _Problem, idx: int, u0, extra_cons=(), scale=None,
                     use_constraints=True):
    """min rms_idx(u) over the box (and the constraints), from u0 (SLSQP, JAX gradients)."""
    n = len(prob.fields)
    scale = float(scale) if scale else max(float(prob.values_jac(u0)[0][idx]), 1e-300)

    def fun(u):
        return prob.values_jac(u)[0][idx] / scale

    def jac(u):
        return prob.values_jac(u)[1][idx] / scale

    cons = list(extra_cons)
    if prob.constraints and use_constraints:
        cons.append({"type": "ineq", "fun": prob.con_fun, "jac": prob.con_jac})
    res = _slsqp(fun, jac, np.clip(u0, 0, 1), [(0.0, 1.0)] * n, cons)
    return _snap(res.x), res


def _check_feasible(prob: _Problem, starts_vals):
    """Raise InfeasibleError if some constraint cannot be met anywhere in the box."""
    for c, limit in prob.constraints.items():
        i = prob.outputs.index(c)
        u0 = prob.starts()[int(np.argmin(starts_vals[:, i]))]
        u, _ = _minimise_output(prob, i, u0, use_constraints=False)
        best = float(prob.values_jac(u)[0][i])
        if best > limit * (1 + 1e-9):
            unit = OUTPUTS[c]
            raise InfeasibleError(
                f"constraint {c}_rms <= {limit:g} {unit} cannot be met within the bounds "
                f"({', '.join(f'{f} {lo:g}..{hi:g}' for f, lo, hi in zip(prob.fields, prob.lo, prob.hi, strict=True))}): "  # noqa: E501
                f"the lowest {c}_rms reachable is {best:.6g} {unit}", best=best)


def _anchor(prob: _Problem, i: int, j: int, starts, starts_vals):
    """Lexicographic optimum: min objective i, then min objective j keeping objective i."""
    ii, jj = prob.obj_idx[i], prob.obj_idx[j]
    vals = starts_vals[:, ii].copy()
    if prob.constraints:
        ok = np.all(starts_vals[:, prob.con_idx] <= prob.limits, axis=1)
        vals = np.where(ok, vals, np.inf) if ok.any() else vals
    order = np.argsort(vals)[:3]
    best_u, best_f = None, np.inf
    for s in order:  # a few of the best starts, for safety against local minima
        u, res = _minimise_output(prob, ii, starts[s])
        f = prob.values_jac(u)[0][ii]
        feas = (not prob.constraints) or np.all(prob.con_fun(u) >= -1e-9)
        if feas and f < best_f:
            best_u, best_f = u, f
    if best_u is None:
        raise InfeasibleError("the constraints cannot be met together within the bounds "
                              f"({', '.join(f'{c}_rms <= {v:g}' for c, v in prob.constraints.items())})")  # noqa: E501
    # polish: the other objective as low as possible without worsening this one
    cap = best_f * (1 + 1e-10)
    keep = {"type": "ineq", "fun": lambda u: np.array([1.0 - prob.values_jac(u)[0][ii] / cap]),
            "jac": lambda u: -prob.values_jac(u)[1][ii:ii + 1] / cap}
    u2, _ = _minimise_output(prob, jj, best_u, extra_cons=[keep])
    v2 = prob.values_jac(u2)[0]
    feas = (not prob.constraints) or np.all(prob.con_fun(u2) >= -1e-9)
    if feas and v2[ii] <= cap and v2[jj] <= prob.values_jac(best_u)[0][jj]:
        return u2
    return best_u


def _ps_solve(prob: _Problem, a, r, utopia, span, u0):
    """Pascoletti-Serafini: min t s.t. (F(u) - utopia)/span <= a + t r, constraints, box.

    Returns (u, t, success).  Every solution is (weakly) Pareto optimal.
    """
    n = len(prob.fields)
    oi = prob.obj_idx

    def fbar(u):
        return (prob.values_jac(u)[0][oi] - utopia) / span

    def fbar_jac(u):
        return prob.values_jac(u)[1][oi] / span[:, None]

    t0 = float(np.max((fbar(u0) - a) / r))
    z0 = np.concatenate([np.clip(u0, 0, 1), [t0]])
    cons = [{"type": "ineq", "fun": lambda z: a + z[n] * r - fbar(z[:n]),
             "jac": lambda z: np.hstack([-fbar_jac(z[:n]), r[:, None]])}]
    if prob.constraints:
        cons.append({"type": "ineq", "fun": lambda z: prob.con_fun(z[:n]),
                     "jac": lambda z: np.hstack([prob.con_jac(z[:n]),
                                                 np.zeros((len(prob.constraints), 1))])})
    e = np.zeros(n + 1)
    e[n] = 1.0
    # t is recomputed exactly below, so only the design constraints must hold strictly
    res = _slsqp(lambda z: z[n], lambda z: e, z0, [(0.0, 1.0)] * n + [(None, None)], cons,
                 hard=cons[1:])
    u = _snap(res.x[:n])
    t = float(np.max((fbar(u) - a) / r))
    return u, t, res.ok


# --------------------------------------------------------------------------- front object

class ParetoFront:
    """A comfort/grip Pareto front: a table of designs, one row per front point.

    Index it like a DataFrame (``front["damping"]``, ``front.iloc[3]``,
    ``len(front)``); :attr:`points` is the DataFrame itself.  Columns: every
    QuarterCar field [SI] (those held fixed too), ``<objective>_rms`` for each
    objective, ``sprung_accel_rms`` [m/s^2], ``tyre_force_rms`` [N] and
    ``travel_rms`` [m] always, ``<name>_rms`` for each constrained output,
    and ``arc_length`` (cumulative, in normalised objective units, 0 at the
    first objective's optimum).  Rows run from the first objective's optimum
    to the second's.

    Attributes
    ----------
    points : DataFrame
    objectives : tuple of str
    bounds : dict field -> (lo, hi)
    constraints : dict output -> upper limit on its rms
    utopia, nadir : ndarray
        Best and worst value of each objective over the front (its ends) [units].
    success : bool
        Every subproblem converged and no point is dominated by another.
    message : str
    nfev, njev : int
        Designs evaluated (values) and of these, with gradients.
    spacing : float
        Largest / smallest gap between neighbouring points (normalised units).
    """

    def __init__(self, points: pd.DataFrame, problem: _Problem, utopia, nadir, success, message,
                 spacing):
        self.points = points
        self._problem = problem
        self.objectives = problem.objectives
        self.weighting = problem.weighting
        self.bounds = {f: (float(lo), float(hi)) for f, lo, hi in
                       zip(problem.fields, problem.lo, problem.hi, strict=True)}
        self.constraints = dict(problem.constraints)
        self.utopia = np.asarray(utopia)
        self.nadir = np.asarray(nadir)
        span = self.nadir - self.utopia
        #: normalisation [units]: the front's range per objective (a relative 1e-6 of the
        #: value where the front is one point)
        self.scale = np.where(span > 1e-12 * np.abs(self.nadir), span,
                              1e-6 * np.maximum(np.abs(self.utopia), 1e-300))
        self.success = bool(success)
        self.message = message
        self.nfev, self.njev = problem.nfev, problem.njev
        self.spacing = float(spacing)

    # DataFrame-like access
    def __getitem__(self, key):
        return self.points[key]

    def __len__(self):
        return len(self.points)

    def __iter__(self):
        return iter(self.points)

    def __getattr__(self, name):
        if name.startswith("_") or name == "points":
            raise AttributeError(name)
        return getattr(self.points, name)

    def __repr__(self):
        return (f"ParetoFront({len(self)} points, objectives={self.objectives}, "
                f"bounds={self.bounds}, constraints={self.constraints})\n{self.points!r}")

    def to_frame(self) -> pd.DataFrame:
        """A copy of the points as a DataFrame."""
        return self.points.copy()

    @property
    def objective_columns(self) -> list[str]:
        return [f"{o}_rms" for o in self.objectives]

    def normalised(self, values=None) -> np.ndarray:
        """Objectives scaled so the front's ends are (0, 1) and (1, 0) [-]."""
        f = self.points[self.objective_columns].to_numpy() if values is None else \
            np.asarray(values, dtype=np.float64)
        return (f - self.utopia) / self.scale

    def knee(self) -> pd.Series:
        """The knee point: the front point farthest from the line through its ends.

        Distances are taken in normalised objectives (each scaled so the ends are
        (0, 1) and (1, 0)), where that line is f1 + f2 = 1; the knee maximises
        (1 - f1 - f2)/sqrt(2), i.e. it is where the trade-off is closest to one
        normalised unit of one objective for one of the other (Das 1999, "On
        characterizing the knee of the Pareto curve").  Returns the row (a
        Series named by its index).
        """
        fb = self.normalised()
        dist = (1.0 - fb.sum(axis=1)) / math.sqrt(2.0)
        return self.points.iloc[int(np.argmax(dist))]

    def hypervolume(self, reference=(1.1, 1.1)) -> float:
        """Area dominated by the front up to ``reference`` in normalised objectives [-]."""
        fb = self.normalised()
        return hypervolume_2d(fb, reference)

    def compare(self, designs) -> pd.DataFrame:
        """How far given designs are from the front; see :func:`compare_to_front`."""
        return compare_to_front(self, designs)

    def to_csv(self, path, **kwargs):
        """Write the points to CSV atomically (no partial file on failure)."""
        from ._io import atomic_path

        with atomic_path(path) as tmp:
            self.points.to_csv(tmp, index=False, **kwargs)
        return path

    def to_parquet(self, path, **kwargs):
        """Write the points to Parquet atomically (pyarrow)."""
        from ._io import atomic_path

        with atomic_path(path) as tmp:
            self.points.to_parquet(tmp, index=False, **kwargs)
        return path


def hypervolume_2d(points, reference) -> float:
    """Exact area dominated by 2-D points (minimisation) and bounded by ``reference``."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    ref = np.asarray(reference, dtype=np.float64)
    p = p[np.all(p < ref, axis=1)]
    if len(p) == 0:
        return 0.0
    p = p[_nondominated_mask(p)]
    p = p[np.lexsort((p[:, 1], p[:, 0]))]
    widths = np.diff(np.concatenate([p[:, 0], [ref[0]]]))
    return float(np.sum(widths * (ref[1] - p[:, 1])))


# --------------------------------------------------------------------------- pareto front

def _validate_front_inputs(qc, speed, bounds, objectives, constraints, n_points):
    if not isinstance(qc, QuarterCar):
        raise SuspoptError(f"qc must be a QuarterCar, got {type(qc).__name__}")
    if qc.shape != ():
        raise SuspoptError(f"pareto_front needs one base design; qc has batch shape {qc.shape} "
                           "(give the ranges as bounds instead)")
    if np.ndim(speed) != 0:
        raise SuspoptError(f"speed = {speed!r} must be one value [m/s] for a front")
    check_positive("speed", speed, " [m/s]")
    if not isinstance(bounds, Mapping) or not bounds:
        raise SuspoptError(f"bounds = {bounds!r} must be a non-empty dict field -> (lo, hi); "
                           f"fields: {', '.join(_FIELDS)}")
    unknown = [f for f in bounds if f not in _FIELDS]
    if unknown:
        raise SuspoptError(f"unknown field(s) in bounds: {', '.join(map(repr, unknown))}; "
                           f"allowed: {', '.join(_FIELDS)}")
    checked = {f: _check_interval(f, bounds[f], _UNITS[f]) for f in _FIELDS if f in bounds}
    if isinstance(objectives, str) or not isinstance(objectives, Sequence):
        raise SuspoptError(f"objectives = {objectives!r} must be a pair of output names")
    bad = [o for o in objectives if o not in OUTPUTS]
    if bad:
        raise SuspoptError(f"unknown objective(s) {', '.join(map(repr, bad))}; allowed: "
                           f"{', '.join(OUTPUTS)}")
    if len(objectives) != 2 or objectives[0] == objectives[1]:
        raise SuspoptError(f"objectives = {tuple(objectives)!r}: a front needs two different "
                           "outputs")
    cons = {}
    for name, limit in dict(constraints or {}).items():
        out = name[:-4] if isinstance(name, str) and name.endswith("_rms") else name
        if not isinstance(out, str) or out not in OUTPUTS:
            raise SuspoptError(f"unknown constrained output {name!r}; allowed: "
                               f"{', '.join(f'{o}_rms' for o in OUTPUTS)}")
        if out in objectives:
            raise SuspoptError(f"constraint on {name!r} is an objective; constrain other outputs")
        check_positive(f"constraint {name}", limit, f" [{OUTPUTS[out]}]")
        cons[out] = float(limit)
    n_points = int(n_points)
    if n_points < 2:
        raise SuspoptError(f"n_points = {n_points!r} must be >= 2")
    return checked, tuple(objectives), cons, n_points


def _frame(prob: _Problem, U: np.ndarray, V: np.ndarray) -> pd.DataFrame:
    X = prob.x_of(U)
    cols: dict[str, Any] = {}
    for f in _FIELDS:
        if f in prob.fields:
            cols[f] = X[:, prob.fields.index(f)]
        else:
            cols[f] = np.full(len(U), float(getattr(prob.qc, f)))
    for k, o in enumerate(prob.outputs):
        cols[f"{o}_rms"] = V[:, k]
    return pd.DataFrame(cols)


def pareto_front(qc: QuarterCar, road, speed, bounds=None,
                 objectives=("sprung_accel", "tyre_force"), constraints=None,
                 n_points: int = 41, weighting=None, grid=None, *, respace: int = 3
                 ) -> ParetoFront:
    """The Pareto front of two rms objectives over a box of design fields.

    Method (gradient-based scalarisation, not a grid search):

    1. The two ends are the single-objective optima, each found by SLSQP with
       JAX gradients from the best few of a coarse set of starts, then polished
       lexicographically (the other objective minimised while the first is held),
       so the ends are Pareto optimal and not just weakly so.
    2. With the objectives normalised so the ends are (0, 1) and (1, 0), each
       interior point solves the Pascoletti-Serafini problem
       ``min t  s.t.  F(x) <= a + t (1, 1)``, x in the box, constraints met,
       for a reference point a on the segment between the ends (the inequality
       form of normal-boundary intersection, Das & Dennis 1998; every solution is
       weakly Pareto optimal).  Points are solved in order, each warm-started
       from its neighbour.
    3. The reference points are re-placed ``respace`` times so that the front's
       points are equally spaced in arc length (normalised objectives).

    Parameters
    ----------
    qc : QuarterCar
        Base design (scalar) [SI]; fields not in ``bounds`` stay as given.
    road : PowerLawRoad or other road
    speed : float
        Speed [m/s].
    bounds : dict, optional
        field -> (lo, hi) in the field's SI unit (spring_stiffness [N/m], damping
        [Ns/m], ...).  Default: spring stiffness 0.5-2 x qc's and damping
        1000-9000 Ns/m (the report's Task 2 ranges).
    objectives : (str, str)
        Two output names to minimise (rms).
    constraints : dict, optional
        Upper limits on the rms of other outputs, e.g. ``{"travel_rms": 0.02}`` [m].
    n_points : int
        Points on the front (>= 2).
    weighting : str, optional
        ISO 2631-1 weighting of ``sprung_accel`` (column name stays ``sprung_accel_rms``).
    grid : FrequencyGrid, optional
        Quadrature rule; default the package's accurate rule.
    respace : int
        Arc-length re-spacing passes at most (stops once the largest gap is
        within 5 % of the smallest).

    Returns
    -------
    ParetoFront
        ``success`` is False (and ``message`` says why) if a subproblem failed
        both SLSQP's test and a first-order (KKT) check, or if the final check
        (:func:`pareto_filter` on the points) finds a point dominated by another.
        :meth:`ParetoFront.knee` is the point farthest from the chord between
        the ends in normalised objectives.

    Raises
    ------
    SuspoptError
        Unknown fields/objectives/outputs, lo >= hi, non-positive bounds.
    InfeasibleError
        A constraint no design in the box meets (``.best`` holds the lowest rms
        reachable).
    """
    if bounds is None and isinstance(qc, QuarterCar) and qc.shape == ():
        c0 = float(qc.spring_stiffness)
        bounds = {"spring_stiffness": (0.5 * c0, 2.0 * c0), "damping": (1000.0, 9000.0)}
    checked, objectives, cons, n_points = _validate_front_inputs(
        qc, speed, bounds, objectives, constraints, n_points)
    check_weighting(weighting)
    grid = _check_grid(grid)
    prob = _Problem(qc, road, speed, checked, objectives, cons, weighting, grid)

    starts = prob.starts()
    starts_vals = prob.values(starts)
    _check_feasible(prob, starts_vals)
    u_a = _anchor(prob, 0, 1, starts, starts_vals)
    u_b = _anchor(prob, 1, 0, starts, starts_vals)
    oi = prob.obj_idx
    fa, fb = prob.values_jac(u_a)[0][oi], prob.values_jac(u_b)[0][oi]
    utopia = np.array([fa[0], fb[1]])
    nadir = np.array([fb[0], fa[1]])
    span = nadir - utopia
    r = np.array([1.0, 1.0])
    messages = []
    if np.any(span <= 1e-12 * np.abs(nadir)):
        # the objectives do not conflict: one design is best for both
        U = np.array([u_a])
        ok = np.array([True])
        messages.append("the objectives do not conflict within the bounds: the front is one "
                        "point")
        V = np.array([prob.values_jac(u_a)[0]])
        arc = np.zeros(1)
        spacing = 1.0
    else:
        betas = np.linspace(0.0, 1.0, n_points)
        U_prev = None
        for _pass in range(respace + 1):
            U = np.empty((n_points, len(prob.fields)))
            ok = np.ones(n_points, dtype=bool)
            U[0], U[-1] = u_a, u_b
            for k in range(1, n_points - 1):
                a = np.array([betas[k], 1.0 - betas[k]])
                u0 = U[k - 1] if U_prev is None else U_prev[k]
                u, _t, good = _ps_solve(prob, a, r, utopia, span, u0)
                if not good and U_prev is not None:  # retry from the neighbour
                    u, _t, good = _ps_solve(prob, a, r, utopia, span, U[k - 1])
                U[k], ok[k] = u, good
            F = np.array([(prob.values_jac(u)[0][oi] - utopia) / span for u in U])
            gaps = np.hypot(*np.diff(F, axis=0).T)
            arc = np.concatenate([[0.0], np.cumsum(gaps)])
            spacing = float(gaps.max() / max(gaps.min(), 1e-300))
            if _pass == respace or spacing < 1.05:
                break
            # re-place the reference points at equal arc length (monotone interpolation)
            target = np.linspace(0.0, arc[-1], n_points)
            new_betas = np.interp(target, arc, betas)
            U_prev = np.array([[np.interp(s, arc, U[:, j]) for j in range(U.shape[1])]
                               for s in target])
            betas = new_betas
        V = np.array([prob.values_jac(u)[0] for u in U])
    pts = _frame(prob, U, V)
    pts["arc_length"] = arc
    keep = _nondominated_mask(V[:, oi])
    n_dom = int((~keep).sum())
    success = bool(ok.all()) and n_dom == 0
    if not ok.all():
        messages.append(f"{int((~ok).sum())} subproblem(s) did not converge")
    if n_dom:
        messages.append(f"{n_dom} point(s) dominated by another point of the front")
    head = "front traced" if success else "front traced with problems"
    msg = f"{head}: {len(pts)} points, spacing max/min gap {spacing:.3f}, {prob.nfev} model " \
          f"evaluations ({prob.njev} with gradients)"
    if messages:
        msg += "; " + "; ".join(messages)
    return ParetoFront(pts, prob, utopia, nadir, success, msg, spacing)


def _designs_frame(designs, prob: _Problem) -> pd.DataFrame:
    if isinstance(designs, ParetoFront):
        designs = designs.points
    if isinstance(designs, pd.DataFrame):
        df = designs
    elif isinstance(designs, Mapping):
        df = pd.DataFrame({k: np.atleast_1d(v) for k, v in designs.items()})
    else:
        df = pd.DataFrame(list(designs))
    missing = [f for f in prob.fields if f not in df.columns]
    if missing:
        raise SuspoptError(f"designs lack the column(s) {', '.join(missing)} [SI]")
    out = {}
    for f in _FIELDS:
        if f in df.columns:
            out[f] = df[f].to_numpy(dtype=np.float64)
        else:
            out[f] = np.full(len(df), float(getattr(prob.qc, f)))
    return pd.DataFrame(out, index=df.index)


def compare_to_front(front: ParetoFront, designs) -> pd.DataFrame:
    """Evaluate given designs and say how far each is from the front.

    For each design d with objectives F(d), solve (same gradient method as the
    front) ``max s  s.t.  F(x) <= F(d) - s (1, 1)`` in normalised objectives
    over the front's box and constraints: ``improvement`` = s* is the largest
    equal reduction of both normalised objectives any admissible design
    achieves, and that design (on the front) is reported.

    Parameters
    ----------
    front : ParetoFront
    designs : DataFrame, dict of arrays or list of dicts
        Columns with (at least) the front's bounded fields [SI]; other fields
        default to the front's base design.

    Returns
    -------
    DataFrame
        Per design: its fields, ``<objective>_rms`` and ``travel_rms``;
        ``dominated`` (True when some admissible design is better in both
        objectives, s* > 1e-6); ``improvement`` s* [normalised units: fractions of
        each objective's range over the front]; ``best_<field>`` and
        ``best_<objective>_rms`` of the dominating front design;
        ``<objective>_reduction_pct`` (its relative improvement [%]); and
        ``distance`` [normalised units], the distance from F(d) to the front's
        polyline (0 on the front); and, for objectives (a, b),
        ``a_rms_at_equal_b`` (the lowest rms of a any admissible design reaches
        without worse rms of b: an epsilon-constraint solve) and
        ``a_gain_at_equal_b_pct`` (its reduction [%]), likewise with a and b
        swapped.  Designs violating a constraint have ``feasible`` False.
    """
    prob = front._problem
    df = _designs_frame(designs, prob)
    qc_b = prob.qc.replace(**{f: df[f].to_numpy() for f in _FIELDS})
    V = np.stack([_rms_dict(qc_b, prob.road, prob.speed, (o,), prob.grid,
                            prob.weighting if o == "sprung_accel" else None)[o]
                  for o in prob.outputs], axis=-1)
    prob.nfev += len(df)
    oi = prob.obj_idx
    span = front.scale
    r = np.array([1.0, 1.0])
    F = (V[:, oi] - front.utopia) / span
    poly = front.normalised()
    rows = []
    front_u = prob.u_of(front.points[list(prob.fields)].to_numpy())
    for k in range(len(df)):
        u0 = front_u[int(np.argmin(np.hypot(*(poly - F[k]).T)))]
        u, t, _ok = _ps_solve(prob, F[k], r, front.utopia, span, u0)
        v = prob.values_jac(u)[0]
        rows.append((u, t, v))
    out = df.copy()
    for c, o in enumerate(prob.outputs):
        out[f"{o}_rms"] = V[:, c]
    out["feasible"] = np.all(V[:, prob.con_idx] <= prob.limits * (1 + 1e-9), axis=1) \
        if prob.constraints else True
    s = np.array([-t for _, t, _ in rows])
    out["improvement"] = s
    out["dominated"] = s > 1e-6
    for c, f in enumerate(prob.fields):
        out[f"best_{f}"] = np.array([prob.x_of(u)[c] for u, _, _ in rows])
    for c, o in enumerate(prob.objectives):
        best = np.array([v[prob.obj_idx[c]] for _, _, v in rows])
        out[f"best_{o}_rms"] = best
        out[f"{o}_reduction_pct"] = 100.0 * (V[:, prob.obj_idx[c]] - best) / V[:, prob.obj_idx[c]]
    out["distance"] = [_polyline_distance(poly, F[k]) for k in range(len(df))]
    # epsilon-constraint: the best of one objective without worsening the other
    fv = front.points[front.objective_columns].to_numpy()
    for i, o_i in enumerate(prob.objectives):
        j = 1 - i
        o_j = prob.objectives[j]
        ii, jj = prob.obj_idx[i], prob.obj_idx[j]
        best = np.full(len(df), np.nan)
        for k in range(len(df)):
            cap = float(V[k, jj])
            if cap < front.utopia[j] * (1 - 1e-12):
                continue  # better than any admissible design in o_j (outside the box)
            if cap >= front.nadir[j]:
                best[k] = front.utopia[i]
                continue
            ok = fv[:, j] <= cap
            u0 = front_u[np.nonzero(ok)[0][np.argmax(fv[ok, j])]]
            keep = {"type": "ineq",
                    "fun": lambda u, cap=cap, jj=jj: np.array(
                        [1.0 - prob.values_jac(u)[0][jj] / cap]),
                    "jac": lambda u, cap=cap, jj=jj: -prob.values_jac(u)[1][jj:jj + 1] / cap}
            u, _ = _minimise_output(prob, ii, u0, extra_cons=[keep])
            best[k] = min(float(prob.values_jac(u)[0][ii]), float(V[k, ii]))
        out[f"{o_i}_rms_at_equal_{o_j}"] = best
        out[f"{o_i}_gain_at_equal_{o_j}_pct"] = 100.0 * (V[:, ii] - best) / V[:, ii]
    return out


def _polyline_distance(poly: np.ndarray, p: np.ndarray) -> float:
    a, b = poly[:-1], poly[1:]
    if len(poly) == 1:
        return float(np.hypot(*(poly[0] - p)))
    ab = b - a
    t = np.clip(np.sum((p - a) * ab, axis=1) / np.maximum(np.sum(ab * ab, axis=1), 1e-300),
                0.0, 1.0)
    d = a + t[:, None] * ab - p
    return float(np.min(np.hypot(d[:, 0], d[:, 1])))
