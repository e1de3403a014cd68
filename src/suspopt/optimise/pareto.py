"""Pareto fronts of ride comfort against road grip, traced by gradient-based scalarisation.

:func:`pareto_front` traces the comfort/grip trade-off over a box of design
fields (e.g. spring stiffness x damping) by the Pascoletti-Serafini
scalarisation (the inequality form of normal-boundary intersection, Das &
Dennis 1998) solved with scipy's SLSQP on JAX gradients, warm-started along
the front and re-spaced to equal arc length (the subproblems are in
:mod:`suspopt.optimise.front`).  :class:`ParetoFront` is the result: a table of
designs with its knee, hypervolume and :meth:`ParetoFront.to_frame`;
:func:`compare_to_front` says how far given designs are from it.

The other optimisers and tools of the study live in their own modules and are
re-exported here: :func:`~suspopt.optimise.damping.optimal_damping` and
:func:`~suspopt.optimise.damping.damping_table` (the 1-D optimum and the
report's Table 2), :func:`~suspopt.optimise.dominance.pareto_filter` and
:func:`~suspopt.optimise.dominance.hypervolume_2d` (dominance).

Everything minimises; rms values are in the output's unit (m/s^2, N, m).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd

from .._jax import x64
from ..budget import check_work
from ..errors import SuspoptError
from .bounds import check_count
from .damping import DampingResult, damping_table, optimal_damping
from .dominance import hypervolume_2d, nondominated_mask, pareto_filter, polyline_distance
from .front import (
    FRONT_MODELS,
    FrontProblem,
    FrontSpec,
    QuarterCarFront,
    anchor,
    check_feasible,
    minimise_output,
    pascoletti_serafini,
)

__all__ = ["pareto_front", "ParetoFront", "compare_to_front", "FrontSpec", "front_units",
           "problem_of", "check_front_points", "MAX_FRONT_POINTS",
           "MAX_RESPACE",
           # re-exported from their modules
           "optimal_damping", "DampingResult", "damping_table", "pareto_filter",
           "hypervolume_2d"]

#: Most points of one front (a work limit, :func:`check_front_points`): each point is an
#: SLSQP solve, repeated on each arc-length pass (41 points take about 1 s on the quarter
#: car, benchmarks/RESULTS.md; 1000 points about half a minute, longer for a half car).
MAX_FRONT_POINTS = 1000
#: Most arc-length re-spacing passes of one front (a work limit).
MAX_RESPACE = 10


def front_units(columns, model=None) -> dict[str, str]:
    """Unit of each column of a front or comparison table that has one.

    The model's fields (and ``best_<field>``) in their SI unit, ``<output>_rms``
    (and ``best_``/``_at_equal_`` variants) in the output's unit, ``*_pct`` in
    ``%``, normalised quantities (``arc_length``, ``improvement``,
    ``distance``) as ``-``.  ``model``: a QuarterCar (the default, also None),
    a HalfCar or any LinearModel (its fields and outputs).
    """
    part = QuarterCarFront if model is None else FRONT_MODELS(model)
    fields, outputs = part.units(model)
    units = {}
    for c in map(str, columns):
        base = c.removeprefix("best_")
        if base in fields:
            units[c] = fields[base]
        elif c.endswith("_pct"):
            units[c] = "%"
        elif c in ("arc_length", "improvement", "distance"):
            units[c] = "-"
        else:
            out = base.split("_rms")[0] if "_rms" in base else None
            if out in outputs:
                units[c] = outputs[out]
    return units


def problem_of(spec: FrontSpec) -> FrontProblem:
    """The subproblems of ``spec``: a :class:`FrontProblem` (one type for every model; the
    model's part is looked up by its class, :data:`~suspopt.optimise.front.FRONT_MODELS`)."""
    return FrontProblem(spec)


# --------------------------------------------------------------------------- inputs

def _check_values_finite(prob: FrontProblem, U, V) -> None:
    """Refuse model values that overflowed: the inputs are outside the model's range."""
    bad = ~np.isfinite(V)
    if not bad.any():
        return
    i, k = (int(a[0]) for a in np.nonzero(bad))
    x = prob.x_of(U[i])
    where = ", ".join(f"{f} = {v:g} {prob.FIELD_UNITS[f]}" for f, v in
                      zip(prob.fields, x, strict=True))
    raise SuspoptError(
        f"the rms of {prob.outputs[k]} is not finite at {where} (speed = {prob.speed:g} m/s): "
        "the inputs (speed, road or bounds) are outside the range where the model's numbers "
        "mean anything")


# --------------------------------------------------------------------------- the front

def _trace(prob: FrontProblem, u_a, u_b, n_points: int, respace: int, utopia, span,
           tick=lambda: None):
    """Interior points between the ends, re-spaced to equal arc length (``tick()`` after
    each point solved).

    Returns (U, ok, arc, spacing): scaled designs (n_points, n), per-point
    success, cumulative arc length and the largest/smallest gap ratio (in
    normalised objectives).
    """
    oi = prob.obj_idx
    r = np.array([1.0, 1.0])
    betas = np.linspace(0.0, 1.0, n_points)
    U_prev = None
    for _pass in range(respace + 1):
        U = np.empty((n_points, len(prob.fields)))
        ok = np.ones(n_points, dtype=bool)
        U[0], U[-1] = u_a, u_b
        for k in range(1, n_points - 1):
            a = np.array([betas[k], 1.0 - betas[k]])
            u0 = U[k - 1] if U_prev is None else U_prev[k]
            u, _t, good = pascoletti_serafini(prob, a, r, utopia, span, u0)
            if not good and U_prev is not None:  # retry from the neighbour
                u, _t, good = pascoletti_serafini(prob, a, r, utopia, span, U[k - 1])
            U[k], ok[k] = u, good
            tick()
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
    return U, ok, arc, spacing


def _one_point_verified(prob: FrontProblem, v_a, starts_vals) -> bool:
    """Whether a front of one point is true: no admissible start beats it in an objective."""
    vals = starts_vals
    if prob.constraints:
        feasible = np.all(vals[:, prob.con_idx] <= prob.limits, axis=1)
        vals = vals[feasible]
    if len(vals) == 0:
        return True
    best = vals[:, prob.obj_idx].min(axis=0)
    return bool(np.all(v_a[prob.obj_idx] <= best * (1 + 1e-9)))


def _frame(prob: FrontProblem, U: np.ndarray, V: np.ndarray) -> pd.DataFrame:
    X = prob.x_of(U)
    cols: dict[str, Any] = {}
    for f in prob.model_fields():
        if f in prob.fields:
            cols[f] = X[:, prob.fields.index(f)]
        else:
            cols[f] = np.full(len(U), float(getattr(prob.qc, f)))
    for k, o in enumerate(prob.outputs):
        cols[f"{o}_rms"] = V[:, k]
    for o, v in prob.extra_values(X).items():
        cols[f"{o}_rms"] = v
    return pd.DataFrame(cols)


def check_front_points(n_points, name: str = "n_points") -> int:
    """``n_points`` as an int: a whole number >= 2 and at most :data:`MAX_FRONT_POINTS`
    (a work limit: :class:`~suspopt.errors.ResourceLimitError` beyond it); ``name`` is the
    argument as the caller typed it."""
    n_points = check_count(name, n_points, minimum=2)
    check_work(name, n_points, MAX_FRONT_POINTS,
               "points per front; each point is a constrained optimisation (SLSQP, about "
               "6-60 ms), solved again on each arc-length re-spacing pass",
               f"give {name} <= {MAX_FRONT_POINTS} (a front of 41-100 points already shows "
               "the trade-off; compare designs to it with compare_to_front)")
    return n_points


def _front_spec(qc, road, speed, bounds, objectives, constraints, n_points, weighting, grid):
    """(the validated FrontSpec, n_points) of :func:`pareto_front`'s arguments."""
    n_points = check_front_points(n_points)
    spec = FRONT_MODELS(qc).spec(qc, road, speed, bounds, objectives, constraints, weighting,
                                 grid)
    return spec, n_points


@x64
def pareto_front(model, road, speed, bounds=None, objectives=None, constraints=None,
                 n_points: int = 41, weighting=None, grid=None, *, respace: int = 3,
                 progress="auto") -> ParetoFront:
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

    Every model is traced by the same method; its part (kernel, fields,
    outputs, defaults) is looked up by its class
    (:data:`~suspopt.optimise.front.FRONT_MODELS`).  Any
    :class:`~suspopt.models.linear.LinearModel` other than the QuarterCar (a
    :class:`~suspopt.models.half_car.HalfCar` too;
    :class:`~suspopt.optimise.front.ModelFront`): any of its fields in ``bounds``
    (inside each field's range; the box's corners must make a model), two of its
    outputs as objectives, its other outputs as constraints, the mean squares of the
    closed form registered for its class (the half car's, with the wheelbase delay at
    ``speed``) or else of its modal form, with exact JAX gradients
    (:class:`~suspopt.optimise.design.ModelDesign`); bounds, objectives and the outputs
    shown with the front default to the model's ``optimise_defaults`` (a HalfCar: the
    front axle's spring 0.5-2 x and damper 1000-9000 Ns/m, ``("front_body_accel",
    "front_tyre_force")``, every output but heave and pitch) and are required for a
    model without them (its front then shows every output).

    Parameters
    ----------
    model : QuarterCar, HalfCar or LinearModel
        Base design (scalar) [SI]; fields not in ``bounds`` stay as given.
    road : PowerLawRoad or other road
    speed : float
        Speed [m/s] (a HalfCar needs it for the delay L / v).
    bounds : dict, optional
        field -> (lo, hi) in the field's SI unit (spring_stiffness [N/m], damping
        [Ns/m], ...), inside the field's physical range
        (:data:`suspopt.models.vehicle.QUARTER_CAR_RANGES`).  Default the study's box
        (:func:`suspopt.optimise.reference_study.default_design_box`): spring stiffness
        0.5-2 x qc's and damping 1000-9000 Ns/m (the report's Task 2 ranges).
        A LinearModel: its fields [their units] (``model.fields``), default the study's
        box of its ``optimise_defaults()["box"]``
        (:func:`~suspopt.optimise.reference_study.study_box`; a HalfCar's front axle).
    objectives : (str, str), optional
        Two output names to minimise (rms); default ``("sprung_accel",
        "tyre_force")``, for a HalfCar ``("front_body_accel", "front_tyre_force")``;
        a LinearModel's are required.
    constraints : dict, optional
        Upper limits on the rms of other outputs, e.g. ``{"travel_rms": 0.02}`` [m]
        (one limit per output).
    n_points : int
        Points on the front (a whole number >= 2, at most :data:`MAX_FRONT_POINTS`).
    weighting : str or mapping, optional
        ISO 2631-1 weighting of ``sprung_accel`` (column name stays ``sprung_accel_rms``);
        for a HalfCar or LinearModel one name for every m/s^2 output or a mapping
        output -> name (e.g. ``{"seat_accel_z": "Wk"}``).
    grid : FrequencyGrid, optional
        Quadrature rule; default the package's accurate rule (a LinearModel's: the
        default rule registered for its class over the box,
        :func:`~suspopt.optimise.design.model_rule`; a HalfCar's: its delay rule of the
        speed and the box's longest wheelbase).
    respace : int
        Arc-length re-spacing passes at most (stops once the largest gap is
        within 5 % of the smallest), at most :data:`MAX_RESPACE`.

    Returns
    -------
    ParetoFront
        ``success`` is False (and ``message`` says why) if a subproblem failed
        both SLSQP's test and a first-order (KKT) check, if the final check
        (:func:`pareto_filter` on the points) finds a point dominated by another,
        or if a one-point front ("the objectives do not conflict") is beaten
        by a start point of the box.  :meth:`ParetoFront.knee` is the point
        farthest from the chord between the ends in normalised objectives.

    Raises
    ------
    SuspoptError
        Unknown fields/objectives/outputs, lo >= hi, bounds outside the physical
        ranges, a constraint given twice, a count that is not a whole number,
        or model values that are not finite (inputs outside the model's range).
    InfeasibleError
        A constraint no design in the box meets (``.best`` holds the lowest rms
        reachable).
    ResourceLimitError
        ``n_points`` over :data:`MAX_FRONT_POINTS` or ``respace`` over
        :data:`MAX_RESPACE` (work limits, checked before any work).
    """
    spec, n_points = _front_spec(model, road, speed, bounds, objectives, constraints,
                                 n_points, weighting, grid)
    respace = check_count("respace", respace, minimum=0)
    from .._progress import check_progress, progress_bar

    check_progress(progress)
    check_work("respace", respace, MAX_RESPACE, "arc-length passes; each solves every point "
               "again", f"give respace <= {MAX_RESPACE} (passes stop once the gaps are within "
               "5 % of each other, usually after 1-3)")
    prob = problem_of(spec)

    starts = prob.starts()
    starts_vals = prob.values(starts)
    _check_values_finite(prob, starts, starts_vals)
    check_feasible(prob, starts_vals)
    u_a = anchor(prob, 0, 1, starts, starts_vals)
    u_b = anchor(prob, 1, 0, starts, starts_vals)
    oi = prob.obj_idx
    fa, fb = prob.values_jac(u_a)[0][oi], prob.values_jac(u_b)[0][oi]
    utopia = np.array([fa[0], fb[1]])
    nadir = np.array([fb[0], fa[1]])
    span = nadir - utopia
    messages = []
    if np.any(span <= 1e-12 * np.abs(nadir)):
        # the ends coincide: one design is best for both (if no start beats it)
        U, ok, arc, spacing = np.array([u_a]), np.array([True]), np.zeros(1), 1.0
        V = np.array([prob.values_jac(u_a)[0]])
        if _one_point_verified(prob, V[0], starts_vals):
            messages.append("the objectives do not conflict within the bounds: the front is "
                            "one point")
        else:
            ok[0] = False
            messages.append("the two single-objective optima found coincide, but a start "
                            "point of the box is better in an objective: the solver failed "
                            "on this box (narrow the bounds)")
    else:
        with progress_bar(progress, "pareto front", unit="point") as bar:
            U, ok, arc, spacing = _trace(prob, u_a, u_b, n_points, respace, utopia, span,
                                         bar.update)
        V = np.array([prob.values_jac(u)[0] for u in U])
    _check_values_finite(prob, U, V)
    return _finish(prob, U, V, ok, arc, spacing, utopia, nadir, messages)


def _finish(prob, U, V, ok, arc, spacing, utopia, nadir, messages) -> ParetoFront:
    """The front object: points, the dominance check, success and message."""
    pts = _frame(prob, U, V)
    pts["arc_length"] = arc
    pts.attrs["units"] = front_units(pts.columns, prob.qc)
    keep = nondominated_mask(V[:, prob.obj_idx])
    n_dom = int((~keep).sum())
    success = bool(ok.all()) and n_dom == 0
    if not ok.all() and len(ok) > 1:
        messages.append(f"{int((~ok).sum())} subproblem(s) did not converge")
    if n_dom:
        messages.append(f"{n_dom} point(s) dominated by another point of the front")
    head = "front traced" if success else "front traced with problems"
    msg = f"{head}: {len(pts)} points, spacing max/min gap {spacing:.3f}, {prob.nfev} model " \
          f"evaluations ({prob.njev} with gradients)"
    if messages:
        msg += "; " + "; ".join(messages)
    return ParetoFront(pts, prob.spec, utopia, nadir, success, msg, spacing,
                       nfev=prob.nfev, njev=prob.njev)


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
    to the second's.  ``points.attrs["units"]`` maps columns to units.  A
    HalfCar's front has its present fields, ``<output>_rms`` of the objectives,
    the constrained outputs and the body, tyre and travel outputs of both
    axles (the seat's too for a car with a seat; weighted where ``weighting``
    names them).

    A front computes nothing and writes no file: to write one, use
    ``suspopt.io.tables.write_table(front.to_frame(), path)``.

    Attributes
    ----------
    points : DataFrame
    spec : FrontSpec
        What the front is of (base design, road, speed, box, objectives,
        constraints, weighting, quadrature rule); read-only.
    objectives : tuple of str
    bounds : dict field -> (lo, hi)
    constraints : dict output -> upper limit on its rms
    utopia, nadir : ndarray
        Best and worst value of each objective over the front (its ends) [units].
    scale : ndarray
        Normalisation [units]: the front's range per objective (a relative 1e-6
        of the value where the front is one point).
    success : bool
        Every subproblem converged and no point is dominated by another.
    message : str
    nfev, njev : int
        Designs evaluated (values) and of these, with gradients.
    spacing : float
        Largest / smallest gap between neighbouring points (normalised units).
    """

    def __init__(self, points: pd.DataFrame, spec: FrontSpec, utopia, nadir, success, message,
                 spacing, *, nfev: int, njev: int):
        self.points = points
        self._spec = spec
        self.objectives = spec.objectives
        self.weighting = spec.weighting
        self.bounds = {f: (float(lo), float(hi)) for f, (lo, hi) in spec.bounds.items()}
        self.constraints = dict(spec.constraints)
        self.utopia = np.asarray(utopia)
        self.nadir = np.asarray(nadir)
        span = self.nadir - self.utopia
        self.scale = np.where(span > 1e-12 * np.abs(self.nadir), span,
                              1e-6 * np.maximum(np.abs(self.utopia), 1e-300))
        self.success = bool(success)
        self.message = message
        self.nfev, self.njev = int(nfev), int(njev)
        self.spacing = float(spacing)

    @property
    def spec(self) -> FrontSpec:
        """What the front is of (read-only): see :class:`~suspopt.optimise.front.FrontSpec`."""
        return self._spec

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
        if name in ("to_csv", "to_parquet"):
            raise AttributeError(f"ParetoFront.{name} is gone (the optimisers write no files): "
                                 "use suspopt.io.tables.write_table(front.to_frame(), path)")
        return getattr(self.points, name)

    def __repr__(self):
        return (f"ParetoFront({len(self)} points, objectives={self.objectives}, "
                f"bounds={self.bounds}, constraints={self.constraints})\n{self.points!r}")

    def to_frame(self) -> pd.DataFrame:
        """A copy of the points as a DataFrame (units in ``df.attrs["units"]``)."""
        df = self.points.copy()
        df.attrs["units"] = front_units(df.columns, self._spec.qc)
        return df

    @property
    def objective_columns(self) -> list[str]:
        """The objectives' columns, ``<objective>_rms``."""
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
        return hypervolume_2d(self.normalised(), reference)

    def compare(self, designs) -> pd.DataFrame:
        """How far given designs are from the front; see :func:`compare_to_front`."""
        return compare_to_front(self, designs)


# --------------------------------------------------------------------------- comparison

def _designs_frame(designs, prob: FrontProblem) -> pd.DataFrame:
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
    for f in prob.model_fields():
        if f in df.columns:
            out[f] = df[f].to_numpy(dtype=np.float64)
        else:
            out[f] = np.full(len(df), float(getattr(prob.qc, f)))
    return pd.DataFrame(out, index=df.index)


def _best_at_equal_other(prob: FrontProblem, front: ParetoFront, V, front_u, i: int):
    """Epsilon-constraint: per design, the lowest rms of objective i any admissible design
    reaches without a worse rms of the other objective (NaN where none can)."""
    fv = front.points[front.objective_columns].to_numpy()
    j = 1 - i
    ii, jj = prob.obj_idx[i], prob.obj_idx[j]
    best = np.full(len(V), np.nan)
    for k in range(len(V)):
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
        u, _ = minimise_output(prob, ii, u0, extra_cons=[keep])
        best[k] = min(float(prob.values_jac(u)[0][ii]), float(V[k, ii]))
    return best


@x64
def compare_to_front(front: ParetoFront, designs) -> pd.DataFrame:
    """Evaluate given designs and say how far each is from the front.

    For each design d with objectives F(d), solve (same gradient method as the
    front) ``max s  s.t.  F(x) <= F(d) - s (1, 1)`` in normalised objectives
    over the front's box and constraints: ``improvement`` = s* is the largest
    equal reduction of both normalised objectives any admissible design
    achieves, and that design (on the front) is reported.  The front is only
    read (its :attr:`ParetoFront.spec` and points); the solves run on a
    problem of their own.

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
        ``df.attrs["units"]`` maps columns to units.
    """
    if not isinstance(front, ParetoFront):
        raise SuspoptError(f"front must be a ParetoFront, got {type(front).__name__}")
    prob = problem_of(front.spec)
    df = _designs_frame(designs, prob)
    V = prob.design_values({f: df[f].to_numpy() for f in prob.model_fields()})
    oi = prob.obj_idx
    r = np.array([1.0, 1.0])
    F = (V[:, oi] - front.utopia) / front.scale
    poly = front.normalised()
    front_u = prob.u_of(front.points[list(prob.fields)].to_numpy())
    rows = []
    for k in range(len(df)):
        u0 = front_u[int(np.argmin(np.hypot(*(poly - F[k]).T)))]
        u, t, _ok = pascoletti_serafini(prob, F[k], r, front.utopia, front.scale, u0)
        rows.append((u, t, prob.values_jac(u)[0]))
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
        best = np.array([v[oi[c]] for _, _, v in rows])
        out[f"best_{o}_rms"] = best
        out[f"{o}_reduction_pct"] = 100.0 * (V[:, oi[c]] - best) / V[:, oi[c]]
    out["distance"] = [polyline_distance(poly, F[k]) for k in range(len(df))]
    for i, o_i in enumerate(prob.objectives):
        o_j = prob.objectives[1 - i]
        best = _best_at_equal_other(prob, front, V, front_u, i)
        out[f"{o_i}_rms_at_equal_{o_j}"] = best
        out[f"{o_i}_gain_at_equal_{o_j}_pct"] = 100.0 * (V[:, oi[i]] - best) / V[:, oi[i]]
    out.attrs["units"] = front_units(out.columns, prob.qc)
    return out
