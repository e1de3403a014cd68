"""The front's subproblems: a design box in scaled variables, solved by SLSQP on JAX gradients.

:class:`FrontProblem` evaluates the rms outputs of designs in a box and their
Jacobian (forward-mode JAX through the model's mean squares and the quadrature),
for any model: the model's part is looked up in :data:`FRONT_MODELS` by its class
(the QuarterCar's closed-form kernel, :class:`QuarterCarFront`; every other
LinearModel's, :class:`ModelFront`: its registered closed form -- the half car's -- or
its modal form).  On it:

* :func:`minimise_output` -- one rms minimised over the box (and constraints);
* :func:`anchor` -- a lexicographic single-objective optimum (an end of the front);
* :func:`pascoletti_serafini` -- the scalarised subproblem of one interior point,
  ``min t  s.t.  F(x) <= a + t r`` (Pascoletti & Serafini 1984; the inequality
  form of normal-boundary intersection, Das & Dennis 1998);
* :func:`check_feasible` -- whether each constraint can be met in the box at all.

Every solve goes through :func:`slsqp` (scipy's SLSQP, Kraft 1988) whose answer
is accepted on SLSQP's own test or a first-order (KKT) check
(:func:`kkt_residual`).
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

import numpy as np

from .._jax import jax, jit, jnp, x64
from ..errors import InfeasibleError, SuspoptError
from ..models.linear import LinearModel
from ..models.quarter_car import OUTPUTS, check_output, check_quarter_car
from ..models.vehicle import QuarterCar
from ..spectra.grid import FrequencyGrid
from ..spectra.kernel import (
    check_grid,
    check_road,
    check_speed,
    check_weighting,
    mean_squares,
    rms,
)
from ..spectra.response import mean_square as entry_mean_square
from ..units import QUARTER_CAR_UNITS
from .bounds import check_constraints, check_design_box, check_objectives
from .design import (
    ModelDesign,
    check_model_box,
    check_model_output,
    check_model_speed,
    check_model_weighting,
    model_rule,
)
from .reference_study import default_design_box, study_box
from .registry import ModelRegistry

__all__ = ["FrontSpec", "FrontProblem", "FRONT_MODELS", "QuarterCarFront", "ModelFront",
           "slsqp", "kkt_residual", "minimise_output", "anchor", "pascoletti_serafini",
           "check_feasible", "snap"]


@functools.partial(jit, static_argnames=("fields", "outputs", "weighting"))
def _rms_batch(x, qc, road, speed, omega, weights, fields, outputs, weighting):
    """rms of ``outputs`` (last axis) at designs x (..., n_fields) [SI]."""
    qc2 = dataclasses.replace(qc, **{f: x[..., i] for i, f in enumerate(fields)})
    ms = mean_squares(qc2, road, speed, omega, weights, outputs, weighting)
    return jnp.stack([jnp.sqrt(m) for m in ms], axis=-1)


@functools.partial(jit, static_argnames=("fields", "outputs", "weighting"))
def _rms_and_jacobian(x, qc, road, speed, omega, weights, fields, outputs, weighting):
    def one(xx):
        return _rms_batch(xx, qc, road, speed, omega, weights, fields, outputs, weighting)

    return one(x), jax.jacfwd(one)(x)


@dataclasses.dataclass(frozen=True, eq=False)
class FrontSpec:
    """What a front is of: the problem :func:`~.pareto.pareto_front` solved (read-only).

    Attributes
    ----------
    qc : QuarterCar, HalfCar or LinearModel
        Base design (scalar) [SI]; fields not in ``bounds`` stay as given.
    road : road
        Road spectrum.
    speed : float
        Speed [m/s].
    bounds : mapping field -> (lo, hi)
        The design box [SI], in the model's field order.
    objectives : (str, str)
        The two outputs minimised (rms).
    constraints : mapping output -> float
        Upper limits on the rms of other outputs [output's unit].
    weighting : str, mapping or None
        ISO 2631-1 weighting of ``sprung_accel`` (a HalfCar: one name for every
        m/s^2 output, or a read-only mapping output -> name).
    grid : FrequencyGrid
        Quadrature rule.
    """

    qc: Any
    road: Any
    speed: float
    bounds: Mapping[str, tuple[float, float]]
    objectives: tuple[str, str]
    constraints: Mapping[str, float]
    weighting: str | None
    grid: FrequencyGrid

    def __post_init__(self):
        object.__setattr__(self, "speed", float(self.speed))
        object.__setattr__(self, "bounds", MappingProxyType(
            {f: (float(lo), float(hi)) for f, (lo, hi) in self.bounds.items()}))
        object.__setattr__(self, "objectives", tuple(self.objectives))
        object.__setattr__(self, "constraints", MappingProxyType(
            {o: float(v) for o, v in self.constraints.items()}))
        if isinstance(self.weighting, Mapping):
            object.__setattr__(self, "weighting", MappingProxyType(dict(self.weighting)))

    def __reduce__(self):
        """Pickled as its constructor's arguments (a read-only mapping does not pickle; the
        copy wraps its mappings again), so that a front, and a study holding one, pickle."""
        def plain(m):
            return dict(m) if isinstance(m, Mapping) else m

        return (type(self), (self.qc, self.road, self.speed, plain(self.bounds),
                             self.objectives, plain(self.constraints), plain(self.weighting),
                             self.grid))


#: The model's part of a front, by model class (:mod:`.registry`): a class with
#: ``spec(model, road, speed, bounds, objectives, constraints, weighting, grid)`` (the
#: validated :class:`FrontSpec`), ``units(model)`` ((field units, output units)),
#: ``ALWAYS`` (outputs evaluated at every design) and, built from a spec, the methods
#: ``rms_values``, ``rms_jacobian``, ``model_fields``, ``extra_values`` and
#: ``design_values`` of :class:`FrontProblem` (with the fields and outputs as arguments).
FRONT_MODELS = ModelRegistry("pareto_front")


@FRONT_MODELS.register(QuarterCar)
class QuarterCarFront:
    """The QuarterCar's part of a front: the closed-form kernel (:mod:`suspopt.spectra.kernel`)."""

    ALWAYS: tuple[str, ...] = ("sprung_accel", "tyre_force", "travel")

    @staticmethod
    def units(model=None) -> tuple[Mapping[str, str], Mapping[str, str]]:
        return QUARTER_CAR_UNITS, OUTPUTS

    @staticmethod
    def spec(qc, road, speed, bounds, objectives, constraints, weighting, grid) -> FrontSpec:
        """The validated spec (``bounds`` None the study's box, objectives None
        ``("sprung_accel", "tyre_force")``)."""
        check_quarter_car(qc)
        if qc.shape != ():
            raise SuspoptError(f"pareto_front needs one base design; qc has batch shape "
                               f"{qc.shape} (give the ranges as bounds instead)")
        if bounds is None:
            bounds = default_design_box(float(qc.spring_stiffness))
        if np.ndim(speed) != 0:
            raise SuspoptError(f"speed = {speed!r} must be one value [m/s] for a front")
        check_speed(speed)
        checked = check_design_box(bounds)
        objectives = check_objectives(("sprung_accel", "tyre_force") if objectives is None
                                      else objectives, check_output, OUTPUTS)
        cons = check_constraints(constraints, objectives, check_output, OUTPUTS)
        check_road(road)
        check_weighting(weighting)
        return FrontSpec(qc, road, speed, checked, objectives, cons, weighting,
                         check_grid(grid))

    def __init__(self, spec: FrontSpec):
        self.spec = spec
        self._args = None  # device arrays, made under x64 on first use

    def _kernel_args(self) -> tuple:
        if self._args is None:
            s = self.spec
            self._args = (s.qc, s.road, jnp.float64(s.speed), jnp.asarray(s.grid.omega),
                          jnp.asarray(s.grid.weights))
        return self._args

    @x64
    def rms_values(self, X, fields, outputs) -> np.ndarray:
        return np.asarray(_rms_batch(jnp.asarray(X), *self._kernel_args(), fields, outputs,
                                     self.spec.weighting))

    @x64
    def rms_jacobian(self, x, fields, outputs) -> tuple[np.ndarray, np.ndarray]:
        v, j = _rms_and_jacobian(jnp.asarray(x), *self._kernel_args(), fields, outputs,
                                 self.spec.weighting)
        return np.asarray(v), np.asarray(j)

    def model_fields(self) -> tuple[str, ...]:
        return QuarterCar.field_names()

    def extra_values(self, X, fields, outputs) -> dict[str, np.ndarray]:
        return {}  # ALWAYS are among the outputs

    @x64
    def design_values(self, designs, outputs) -> np.ndarray:
        s = self.spec
        qc_b = s.qc.replace(**{f: np.asarray(designs[f]) for f in self.model_fields()})
        return np.stack([np.atleast_1d(rms(qc_b, s.road, s.speed, o, s.grid,
                                           s.weighting if o == "sprung_accel" else None))
                         for o in outputs], axis=-1)


@FRONT_MODELS.register(LinearModel)
class ModelFront:
    """Any LinearModel's part of a front (:class:`~suspopt.optimise.design.ModelDesign`:
    its registered closed form, else the modal form, with JAX derivatives).

    Shown with every front: the model's ``shown`` outputs
    (:meth:`~suspopt.models.linear.LinearModel.optimise_defaults`; else every output),
    their values the entry point's (:func:`suspopt.mean_square`) at the front's designs.
    """

    ALWAYS: tuple[str, ...] = ()

    @staticmethod
    def units(model) -> tuple[Mapping[str, str], Mapping[str, str]]:
        return {f: spec.unit for f, spec in model.fields.items()}, model.known_outputs()

    @staticmethod
    def spec(model, road, speed, bounds, objectives, constraints, weighting, grid
             ) -> FrontSpec:
        """The validated spec: ``bounds`` (a box of the model's fields inside their ranges)
        and ``objectives`` (two of its outputs); where not given, the model's defaults
        (``box``: the study's box of those fields, ``objectives``)."""
        if model.shape != ():
            raise SuspoptError(f"pareto_front needs one base design; {model.name} has batch "
                               f"shape {model.shape} (give the ranges as bounds instead)")
        speed = check_model_speed(model, speed)
        defaults = model.optimise_defaults()
        if bounds is None and "box" in defaults:
            bounds = study_box(model, defaults["box"])
        if bounds is None:
            raise SuspoptError(f"bounds is None: give a box of {model.name}'s fields, a dict "
                               f"field -> (lo, hi); its fields are {', '.join(model.fields)}")
        box = check_model_box(model, bounds)
        check = functools.partial(check_model_output, model)
        objectives = defaults.get("objectives") if objectives is None else objectives
        if objectives is None:
            raise SuspoptError(f"objectives is None: name two outputs of {model.name}: "
                               f"{', '.join(model.output_names)}")
        known = model.known_outputs()
        objectives = check_objectives(objectives, check, known)
        cons = check_constraints(constraints, objectives, check, known)
        check_model_weighting(model, weighting, tuple(objectives) + tuple(cons))
        check_road(road)
        return FrontSpec(model, road, speed, box, objectives, cons, weighting,
                         model_rule(model, speed, grid, box))

    def __init__(self, spec: FrontSpec):
        self.spec = spec
        model = spec.qc
        self.weightings = check_model_weighting(model, spec.weighting, model.output_names)
        self.design = ModelDesign(model, spec.road, spec.speed, spec.grid, self.weightings)

    def rms_values(self, X, fields, outputs) -> np.ndarray:
        return np.sqrt(self.design.values(X, fields, outputs))

    def rms_jacobian(self, x, fields, outputs) -> tuple[np.ndarray, np.ndarray]:
        """d rms = d E[y^2] / (2 rms)."""
        ms, j = self.design.jacobian(x, fields, outputs)
        v = np.sqrt(ms)
        return v, j / (2.0 * v[:, None])

    def model_fields(self) -> tuple[str, ...]:
        return tuple(self.spec.qc.fields)

    def extra_values(self, X, fields, outputs) -> dict[str, np.ndarray]:
        model = self.spec.qc
        shown = model.optimise_defaults().get("shown", model.output_names)
        extra = tuple(o for o in shown if o not in outputs)
        if not extra or len(X) == 0:
            return {}
        v = self._entry_rms({f: X[:, i] for i, f in enumerate(fields)}, extra)
        return {o: v[:, k] for k, o in enumerate(extra)}

    def design_values(self, designs, outputs) -> np.ndarray:
        return self._entry_rms({f: designs[f] for f in self.model_fields()}, outputs)

    @x64
    def _entry_rms(self, columns, outputs) -> np.ndarray:
        """rms (n, n_outputs) of ``outputs`` at the designs given by columns field -> values
        [SI], by the entry point (:func:`suspopt.mean_square`) on the front's rule."""
        s = self.spec
        batch = s.qc.replace(**{f: np.asarray(v, dtype=np.float64).reshape(-1)
                                for f, v in columns.items()})
        named = {o: w for o, w in self.weightings.items() if o in outputs}
        ms = entry_mean_square(batch, s.road, s.speed, tuple(outputs), s.grid, named or None)
        return np.sqrt(np.stack([np.atleast_1d(np.asarray(ms[o])) for o in outputs], axis=-1))


class FrontProblem:
    """The multi-objective problem of a :class:`FrontSpec` in scaled variables.

    u in [0, 1]^n with x = lo + u (hi - lo) per bounded field.  It evaluates
    the rms of every output involved (objectives, constrained outputs and the
    model part's ``ALWAYS``) and its Jacobian, caching the last few designs;
    ``nfev``/``njev`` count designs evaluated (values) and with gradients.
    Build a fresh one per solve.  One class for every model: the model's part
    (kernel, fields, units) is :data:`FRONT_MODELS` of the spec's model
    (:class:`QuarterCarFront`, :class:`ModelFront`).

    Attributes
    ----------
    spec : FrontSpec
    part : object
        The model's part (:data:`FRONT_MODELS`).
    fields : tuple of str
        The bounded fields, in order of u.
    lo, hi : ndarray
        Their bounds [SI].
    outputs : tuple of str
        Outputs evaluated (the columns of :meth:`values`).
    obj_idx, con_idx : list of int
        Positions of the objectives and of the constrained outputs in ``outputs``.
    limits : ndarray
        The constraints' limits, in the order of ``con_idx``.
    FIELD_UNITS, OUTPUT_UNITS : mapping
        Units of the model's fields and outputs (messages, table units).
    """

    def __init__(self, spec: FrontSpec):
        self.spec = spec
        self.qc, self.road, self.speed = spec.qc, spec.road, spec.speed
        part_type = FRONT_MODELS(spec.qc)
        self.part = part_type(spec)
        self.FIELD_UNITS, self.OUTPUT_UNITS = part_type.units(spec.qc)
        self.fields = tuple(spec.bounds)
        self.lo = np.array([spec.bounds[f][0] for f in self.fields])
        self.hi = np.array([spec.bounds[f][1] for f in self.fields])
        self.objectives = spec.objectives
        self.constraints = dict(spec.constraints)
        outs = list(self.objectives)
        for o in [*self.constraints, *part_type.ALWAYS]:
            if o not in outs:
                outs.append(o)
        self.outputs = tuple(outs)
        self.obj_idx = [self.outputs.index(o) for o in self.objectives]
        self.con_idx = [self.outputs.index(o) for o in self.constraints]
        self.limits = np.array([self.constraints[o] for o in self.constraints])
        self.weighting, self.grid = spec.weighting, spec.grid
        self.nfev = 0  # designs evaluated (values)
        self.njev = 0  # designs whose gradient was evaluated
        self._cache: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}

    def x_of(self, u):
        """Designs [SI] of scaled variables u."""
        return self.lo + np.asarray(u) * (self.hi - self.lo)

    def u_of(self, x):
        """Scaled variables of designs x [SI]."""
        return (np.asarray(x, dtype=np.float64) - self.lo) / (self.hi - self.lo)

    def rms_values(self, X) -> np.ndarray:
        """rms of every output at designs X (m, n) [SI] of the bounded fields -> (m, n_outputs)."""
        return self.part.rms_values(np.atleast_2d(X), self.fields, self.outputs)

    def rms_jacobian(self, x) -> tuple[np.ndarray, np.ndarray]:
        """(rms (n_outputs,), d rms / d x (n_outputs, n) [per SI unit]) at one design x [SI]."""
        return self.part.rms_jacobian(np.asarray(x, dtype=np.float64), self.fields,
                                      self.outputs)

    def model_fields(self) -> tuple[str, ...]:
        """Every field of the model (the columns of a front's table)."""
        return self.part.model_fields()

    def extra_values(self, X) -> dict[str, np.ndarray]:
        """rms of outputs shown with a front but not in :attr:`outputs`, at designs X [SI]."""
        return self.part.extra_values(X, self.fields, self.outputs)

    def design_values(self, designs: Mapping[str, np.ndarray]) -> np.ndarray:
        """rms of every output at the designs given by full columns field -> values [SI]
        (every :meth:`model_fields` entry) -> (n, n_outputs)."""
        return self.part.design_values(designs, self.outputs)

    @x64
    def values(self, U) -> np.ndarray:
        """rms of every output at scaled designs U (m, n) -> (m, n_outputs)."""
        U = np.atleast_2d(U)
        self.nfev += len(U)
        return self.rms_values(self.x_of(U))

    @x64
    def values_jac(self, u):
        """(rms (n_outputs,), d rms / d u (n_outputs, n)) at one scaled design (cached)."""
        u = np.asarray(u, dtype=np.float64)
        key = u.tobytes()
        hit = self._cache.get(key)
        if hit is None:
            v, j = self.rms_jacobian(self.x_of(u))
            hit = (v, j * (self.hi - self.lo)[None, :])
            self.nfev += 1
            self.njev += 1
            if len(self._cache) > 64:
                self._cache.clear()
            self._cache[key] = hit
        return hit

    def con_fun(self, u):
        """Constraint values 1 - rms / limit (>= 0 where met) at one scaled design."""
        if not self.constraints:
            return np.zeros(0)
        v, _ = self.values_jac(u)
        return 1.0 - v[self.con_idx] / self.limits

    def con_jac(self, u):
        """Jacobian of :meth:`con_fun` (n_constraints, n)."""
        _, j = self.values_jac(u)
        return -j[self.con_idx] / self.limits[:, None]

    def starts(self, k: int = 5) -> np.ndarray:
        """Start points: a k^n lattice of the box for n <= 3 fields, else k^3 random points."""
        n = len(self.fields)
        if n <= 3:
            axes = [np.linspace(0.0, 1.0, k)] * n
            return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, n)
        return np.random.default_rng(0).random((k ** 3, n))


def snap(u, tol=1e-10):
    """Clip scaled variables to [0, 1], snapping values within ``tol`` of a bound onto it."""
    u = np.clip(np.asarray(u, dtype=np.float64), 0.0, 1.0)
    return np.where(u < tol, 0.0, np.where(u > 1.0 - tol, 1.0, u))


def kkt_residual(z, jac, bounds, cons, active_tol=1e-7) -> float:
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


def slsqp(fun, jac, z0, bounds, cons, maxiter=200, ftol=1e-10, hard=None):
    """SLSQP; ``res.ok`` is True when it converged or its point passes a KKT check.

    SLSQP's exit 8 ("positive directional derivative in line search") means it
    cannot decrease further at working precision; the point is accepted when
    the first-order conditions hold to 1e-6 (:func:`kkt_residual`).  ``hard``
    (default all of ``cons``) must hold to 1e-8 for ``ok``.
    """
    from scipy.optimize import minimize

    res = minimize(fun, z0, jac=jac, method="SLSQP", bounds=bounds, constraints=cons,
                   options={"maxiter": maxiter, "ftol": ftol})
    z = np.clip(res.x, [b[0] if b[0] is not None else -np.inf for b in bounds],
                [b[1] if b[1] is not None else np.inf for b in bounds])
    feasible = all(np.all(np.atleast_1d(c["fun"](z)) >= -1e-8)
                   for c in (cons if hard is None else hard))
    res.kkt = kkt_residual(z, jac, bounds, cons)
    res.ok = bool(feasible and (res.success or (res.status == 8 and res.kkt < 1e-6)))
    return res


def minimise_output(prob: FrontProblem, idx: int, u0, extra_cons=(), scale=None,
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
    res = slsqp(fun, jac, np.clip(u0, 0, 1), [(0.0, 1.0)] * n, cons)
    return snap(res.x), res


def check_feasible(prob: FrontProblem, starts_vals):
    """Raise InfeasibleError if some constraint cannot be met anywhere in the box."""
    for c, limit in prob.constraints.items():
        i = prob.outputs.index(c)
        u0 = prob.starts()[int(np.argmin(starts_vals[:, i]))]
        u, _ = minimise_output(prob, i, u0, use_constraints=False)
        best = float(prob.values_jac(u)[0][i])
        if best > limit * (1 + 1e-9):
            unit = prob.OUTPUT_UNITS[c]
            raise InfeasibleError(
                f"constraint {c}_rms <= {limit:g} {unit} cannot be met within the bounds "
                f"({', '.join(f'{f} {lo:g}..{hi:g}' for f, lo, hi in zip(prob.fields, prob.lo, prob.hi, strict=True))}): "  # noqa: E501
                f"the lowest {c}_rms reachable is {best:.6g} {unit}", best=best)


def anchor(prob: FrontProblem, i: int, j: int, starts, starts_vals):
    """Lexicographic optimum: min objective i, then min objective j keeping objective i."""
    ii, jj = prob.obj_idx[i], prob.obj_idx[j]
    vals = starts_vals[:, ii].copy()
    if prob.constraints:
        ok = np.all(starts_vals[:, prob.con_idx] <= prob.limits, axis=1)
        vals = np.where(ok, vals, np.inf) if ok.any() else vals
    order = np.argsort(vals)[:3]
    best_u, best_f = None, np.inf
    for s in order:  # a few of the best starts, for safety against local minima
        u, res = minimise_output(prob, ii, starts[s])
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
    u2, _ = minimise_output(prob, jj, best_u, extra_cons=[keep])
    v2 = prob.values_jac(u2)[0]
    feas = (not prob.constraints) or np.all(prob.con_fun(u2) >= -1e-9)
    if feas and v2[ii] <= cap and v2[jj] <= prob.values_jac(best_u)[0][jj]:
        return u2
    return best_u


def pascoletti_serafini(prob: FrontProblem, a, r, utopia, span, u0):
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
    res = slsqp(lambda z: z[n], lambda z: e, z0, [(0.0, 1.0)] * n + [(None, None)], cons,
                hard=cons[1:])
    u = snap(res.x[:n])
    t = float(np.max((fbar(u) - a) / r))
    return u, t, res.ok
