"""Any linear model for the optimisers: mean squares as a function of design fields.

:class:`ModelDesign` is the model's part of :func:`~suspopt.optimise.damping.optimal_damping`
and :func:`~suspopt.optimise.pareto.pareto_front` for a
:class:`~suspopt.models.linear.LinearModel` (a user's own model, or any model without a
registered fast path): the mean squares of its outputs

    E[y^2] = sum_i w_i G_zr(omega_i; v) |W(omega_i)|^2 |h(j omega_i)|^2    [unit^2]

(the report's Eq. 26 with the wheels' delays and tracks, in residue form:
:func:`suspopt.spectra.modal.mean_squares`) at designs that differ from a base model
in a few fields, and their derivatives along those fields by JAX through the modal
form (``jax.grad``/``jax.jvp``/``jax.jacfwd``: exact derivatives of the quadrature).
The eigenvector derivatives of the modal form exist while the poles are distinct
(Magnus, "On differentiating eigenvalues and eigenvectors", Econometric Theory 1,
1985); where a derivative comes out not finite (repeated poles) it is replaced by a
central difference of the values with the relative step :data:`FD_STEP`
(Nocedal & Wright, *Numerical Optimization*, 2006, sec. 8.1: error O(step^2)).

:func:`model_optimal_damping` is :func:`~suspopt.optimise.damping.optimal_damping` of any
LinearModel (registered for the class; the quarter car and half car register their fast
paths): the 1-D machinery of :func:`~suspopt.optimise.damping.bracketed_minimum` on
:meth:`ModelDesign.derivatives`.

The validators here name the field, output, weighting or interval they refuse: a field
is the model's (:attr:`~suspopt.models.linear.LinearModel.fields`), an interval lies
inside the field's own range (:class:`~suspopt.models.linear.Field`), an output is one
of :attr:`~suspopt.models.linear.LinearModel.output_names`.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Mapping

import numpy as np

from .._jax import jax, jit, jnp, x64
from ..budget import check_memory
from ..errors import SuspoptError, describe
from ..metrics.iso2631 import WEIGHTINGS, weighting_magnitude_squared
from ..models.linear import LinearModel
from ..spectra import modal
from ..spectra.grid import FrequencyGrid, check_grid
from ..spectra.kernel import check_road, check_speed
from ..spectra.registry import entry_point, has_entry_point
from ..spectra.response import mean_square as entry_mean_square
from .bounds import check_count, check_pair, check_tolerance
from .damping import (
    OPTIMAL_DAMPING,
    DampingResult,
    bracketed_minimum,
    damping_result,
)
from .reference_study import study_interval

__all__ = ["FieldDesign", "ModelDesign", "model_ms_jvp", "fast_ms_jvp", "traced_replace",
           "minimise_field", "check_model_field", "check_model_output", "check_model_weighting",
           "check_field_interval", "check_model_box", "model_rule", "model_optimal_damping",
           "check_model_speed", "FD_STEP", "ACCELERATION_UNITS"]

#: Bytes per design, quadrature node and coordinate of one kernel call (three values of
#: the field, value and derivative of the modal sums) -- a bound for the memory check.
_BYTES_PER_NODE = 3 * 16 * 8

#: Relative step of the central differences that replace a derivative that is not finite.
FD_STEP = 1e-4
#: Units of the outputs a single weighting name applies to (ISO 2631-1 weights accelerations).
ACCELERATION_UNITS = ("m/s^2", "m/s2", "m s^-2")


def check_model_field(model: LinearModel, field, what: str = "field") -> str:
    """``field`` if ``model`` has it, else a SuspoptError naming it and the model's fields
    (the model's own reason, :meth:`~suspopt.models.linear.LinearModel.check_field`)."""
    try:
        field = model.check_field(field)
    except SuspoptError as exc:
        if what == "field":
            raise
        raise SuspoptError(f"{what}: {exc}") from None
    return model.check_traced_field(field)   # the optimisers trace it (traced_replace)


def check_model_output(model: LinearModel, name, what: str = "objective") -> str:
    """``name`` if ``model`` has that output, else a SuspoptError naming it and the outputs
    (the model's own reason, :meth:`~suspopt.models.linear.LinearModel.check_output`)."""
    try:
        return model.check_output(name)
    except SuspoptError as exc:
        raise SuspoptError(f"{what}: {exc}") from None


def check_model_speed(model: LinearModel, speed) -> float:
    """One speed [m/s] (> 0, finite) for an optimisation of ``model``."""
    if speed is None:
        raise SuspoptError(f"speed is None; the response of {model.name} depends on the speed "
                           "(the wheels' delays, the road's spectrum): give speed [m/s]")
    if np.ndim(speed) != 0:
        raise SuspoptError(f"speed = {describe(speed)}: {model.name} is optimised at one "
                           "speed [m/s]; call once per speed (a front needs one value)")
    return float(check_speed(speed))


def check_model_weighting(model: LinearModel, weighting, outputs) -> dict[str, str]:
    """The ISO 2631-1 weighting of each weighted output among ``outputs``: output -> name.

    ``weighting`` None (none), one name (every m/s^2 output among ``outputs``) or a mapping
    output -> name (any of the model's outputs; those not in ``outputs`` are ignored).
    """
    if weighting is None:
        return {}
    units = model.output_units
    if isinstance(weighting, str):
        if weighting not in WEIGHTINGS:
            raise SuspoptError(f"weighting = {weighting!r} is not known; allowed: None, "
                               f"{', '.join(WEIGHTINGS)} (the ISO 2631-1 weightings)")
        return {o: weighting for o in outputs if units[o] in ACCELERATION_UNITS}
    if not isinstance(weighting, Mapping):
        raise SuspoptError(f"weighting = {describe(weighting)}: give None, one ISO 2631-1 name "
                           "or a dict output -> name")
    for o, w in weighting.items():
        check_model_output(model, o, "weighting names output")
        if units[o] not in ACCELERATION_UNITS:
            accel = [n for n, u in units.items() if u in ACCELERATION_UNITS]
            raise SuspoptError(f"weighting names output {o!r} [{units[o]}]; a weighting "
                               f"applies to accelerations only: {', '.join(accel)}")
        if w is not None and w not in WEIGHTINGS:
            raise SuspoptError(f"weighting[{o!r}] = {describe(w)} is not an ISO 2631-1 "
                               f"weighting; allowed: None, {', '.join(WEIGHTINGS)}")
    return {o: weighting[o] for o in outputs if weighting.get(o) is not None}


def check_field_interval(model: LinearModel, field: str, bounds=None) -> tuple[float, float]:
    """The interval (lo, hi) searched for ``field`` [its unit].

    ``bounds`` None is the field's own range (:attr:`Field.bounds`), which must then be
    finite; given bounds must be finite with lo < hi and inside the field's range (its
    bounds, or the physical default of its unit: > 0 for masses and stiffnesses, >= 0
    for dampings).
    """
    spec = model.fields[field]
    if bounds is None and field in model.optimise_defaults().get("study_fields", ()):
        bounds = study_interval(model, field)
    if bounds is None:
        if spec.bounds is None or not all(math.isfinite(b) for b in spec.bounds) \
                or not spec.bounds[0] < spec.bounds[1]:
            raise SuspoptError(f"field {field} of {model.name} has no finite range "
                               f"(bounds = {spec.bounds!r}); give bounds=(lo, hi) "
                               f"[{spec.unit}]")
        bounds = spec.bounds
    lo, hi = check_pair(field, bounds, spec.unit)
    for end, value in (("lo", lo), ("hi", hi)):
        try:
            spec.check(field, value)
        except SuspoptError as exc:
            raise SuspoptError(f"bounds for {field}: {end} = {value!r} is outside the field's "
                               f"physical range ({exc})") from None
    return lo, hi


def check_model_box(model: LinearModel, bounds) -> dict[str, tuple[float, float]]:
    """A design box of ``model``: a non-empty mapping field -> (lo, hi), in field order.

    Names the model does not know are refused together; a known one it lacks with its
    reason (:meth:`~suspopt.models.linear.LinearModel.check_field`); each interval inside
    its field's range (:func:`check_field_interval`); and the box's corners must make a
    model (its checks between fields, e.g. a seat between the axles: each linear in a
    field, so the corners bound the box).
    """
    if not isinstance(bounds, Mapping) or not bounds:
        raise SuspoptError(f"bounds = {describe(bounds)} must be a non-empty dict field -> "
                           f"(lo, hi); fields: {', '.join(model.fields)}")
    unknown = [f for f in bounds if f not in model.known_fields()]
    if unknown:
        verb = "is not a field" if len(unknown) == 1 else "are not fields"
        raise SuspoptError(f"unknown field(s) in bounds: {', '.join(map(repr, unknown))} "
                           f"{verb} of {model.name}; allowed: {', '.join(model.fields)}")
    for f in bounds:
        check_model_field(model, f, "bounds name")
    box = {f: check_field_interval(model, f, bounds[f]) for f in model.fields if f in bounds}
    corners = np.meshgrid(*[np.array(v) for v in box.values()], indexing="ij")
    try:
        model.replace(**{f: c.reshape(-1) for f, c in zip(box, corners, strict=True)})
    except SuspoptError as exc:
        raise SuspoptError(f"bounds {', '.join(f'{f} {lo:g}..{hi:g}' for f, (lo, hi) in box.items())}"  # noqa: E501
                           f": {exc}") from None
    return box


def model_rule(model: LinearModel, speed, grid=None, box=None, points: int = 3
               ) -> FrequencyGrid:
    """The quadrature rule of an optimisation of ``model`` at ``speed`` [m/s].

    ``grid`` given: checked (a finite band).  None: the model's default rule (the
    ``default_rule`` registered for its class, :mod:`suspopt.spectra.registry`; a
    LinearModel's, :func:`suspopt.spectra.engine.default_rule`: the delay rule plus graded
    panels at every resonance it does not resolve, from the exact poles) of the designs
    the optimiser will visit, sampled as ``model`` with each field of ``box`` (field ->
    (lo, hi)) on ``points`` evenly spaced values (a lattice for several fields; every
    design of a batch at each).  Between samples resonances move little; the rms the
    optimisers report at their optima are the entry point's (:func:`suspopt.mean_square`,
    which re-integrates any design its rule does not resolve).
    """
    if grid is not None:
        grid = check_grid(grid)
        if any(grid.whole_axis):
            raise SuspoptError(f"grid '{grid.name}' reaches f = 0 or f = inf; a LinearModel "
                               "is optimised over a finite band: give one, e.g. "
                               "FrequencyGrid.default(0.01, 100), or grid=None")
        return grid
    sample = model
    if box:
        axes = np.meshgrid(*[np.linspace(lo, hi, points) for lo, hi in box.values()],
                           indexing="ij")
        lattice = {f: a.reshape((-1,) + (1,) * len(model.shape)) for f, a in
                   zip(box, axes, strict=True)}
        sample = model.replace(**lattice)
    return entry_point(sample, "default_rule")(sample, speed)


def traced_replace(model: LinearModel, changes: Mapping) -> LinearModel:
    """``model`` with some field values replaced, without the model's validation.

    Inside a jitted function every field of a model passed in is a tracer, and a model
    whose constructor needs concrete values (a structure fixed by numbers, e.g. axle
    positions that set the road delays) cannot be rebuilt by ``replace``.  The model's
    pytree (its leaves are its field values, in :attr:`LinearModel.fields` order) is
    rebuilt with the leaves of ``changes`` swapped in; its structure (dynamics, wheels,
    exposure) is kept as it was checked when the model was built.  A model whose leaves
    are not one per field is rebuilt by ``replace``.
    """
    for name in changes:
        model.check_traced_field(name)
    leaves, treedef = jax.tree_util.tree_flatten(model)
    names = tuple(model.fields)
    if len(leaves) != len(names):
        return model.replace(**changes)
    return jax.tree_util.tree_unflatten(
        treedef, [changes.get(n, leaf) for n, leaf in zip(names, leaves, strict=True)])


@functools.partial(jit, static_argnames=("fields", "outputs"))
def model_ms_jvp(x, tangents, model, road, speed, omega, weights, fields, outputs, w2,
                 coherence=1.0):
    """Mean squares at designs x and their derivatives along each tangent (pure jax, jitted).

    The designs are ``model`` with ``fields`` replaced by ``x[..., i]`` (broadcasting
    against the model's batch); E[y^2] is :func:`suspopt.spectra.modal.mean_squares`
    and d E[y^2] along tangent t is ``jax.jvp`` of it in direction t (the same t for
    every design, so independent designs get each their own derivative).

    Parameters
    ----------
    x : array (..., n_fields)
        Values of ``fields`` [SI].
    tangents : array (n_tangents, n_fields)
        Directions [SI]; the identity gives the Jacobian of one design.
    model, road, speed, omega, weights
        Base model, road, speed [m/s] and quadrature rule [rad/s].
    fields, outputs : tuple of str
    w2 : dict output -> array (N,)
        |W(omega_i)|^2 of the weighted outputs.
    coherence : float or array
        gamma between the left and right tracks at the nodes [-]
        (:func:`suspopt.spectra.modal.track_coherence`, computed outside the trace: it is
        numpy; 1.0 for a one-track model).

    Returns
    -------
    (values, derivatives)
        values (batch..., n_outputs) [unit^2]; derivatives (batch..., n_outputs,
        n_tangents) [unit^2 per SI unit of the tangent].
    """

    def at(xx):
        m = traced_replace(model, {f: xx[..., i] for i, f in enumerate(fields)})
        ms = modal.mean_squares(m, road, speed, omega, weights, outputs, w2, coherence)
        return jnp.stack([ms[o] for o in outputs], axis=-1)

    def along(t):
        return jax.jvp(at, (x,), (jnp.broadcast_to(t, x.shape),))

    return jax.vmap(along, out_axes=(None, -1))(tangents)


@functools.partial(jit, static_argnames=("fields", "outputs", "weightings", "kernel"))
def fast_ms_jvp(x, tangents, model, road, speed, omega, weights, fields, outputs, weightings,
                kernel):
    """:func:`model_ms_jvp` through a model's registered closed form (pure jax, jitted).

    ``kernel`` is the ``mean_squares_kernel`` registered for the model's class
    (:mod:`suspopt.spectra.registry`; the half car's exact transfer polynomials with the
    wheelbase delay, :func:`suspopt.spectra.polynomial.polynomial_mean_squares`), called with
    ``weightings`` one ISO 2631-1 name or None per output; arguments and result otherwise
    as :func:`model_ms_jvp` (forward-mode JAX: exact derivatives of the quadrature).
    """

    def at(xx):
        m = traced_replace(model, {f: xx[..., i] for i, f in enumerate(fields)})
        return jnp.stack(kernel(m, road, speed, omega, weights, outputs, weightings), axis=-1)

    def along(t):
        return jax.jvp(at, (x,), (jnp.broadcast_to(t, x.shape),))

    return jax.vmap(along, out_axes=(None, -1))(tangents)


class FieldDesign:
    """Mean squares as a function of design fields: what the optimisers do with a kernel.

    A subclass gives :meth:`kernel` (values and forward-mode derivatives at designs x
    along tangents) and :attr:`batch_shape` (the shape of the batch of independent
    designs of :meth:`derivatives`); the Jacobian, the values, the 1-D derivatives with
    their finite-difference fallback and the bracketing scan are written here once.
    :class:`ModelDesign` is any LinearModel's (its registered closed form where it has one).
    """

    #: Shape of the batch of independent designs (:meth:`derivatives`, :meth:`scan`).
    batch_shape: tuple[int, ...] = ()

    def kernel(self, x, tangents, fields, outputs) -> tuple[np.ndarray, np.ndarray]:
        """(values (batch..., n_outputs), derivatives (batch..., n_outputs, n_tangents)) at
        designs x (batch..., n_fields) [SI] along ``tangents`` (n_tangents, n_fields)."""
        raise NotImplementedError

    def jacobian(self, x, fields, outputs) -> tuple[np.ndarray, np.ndarray]:
        """(E[y^2] (n_outputs,), d E[y^2] / d x (n_outputs, n_fields)) at one design x [SI].

        A column that is not finite (repeated poles) is a central difference of the
        values over +-:data:`FD_STEP` relative."""
        x = np.asarray(x, dtype=np.float64)
        v, j = self.kernel(x, np.eye(len(x)), fields, outputs)
        for i in np.nonzero(~np.all(np.isfinite(j), axis=0))[0]:
            step = FD_STEP * max(abs(x[i]), 1.0)
            e = np.zeros_like(x)
            e[i] = step
            up, down = (self.kernel(y, np.eye(len(x)), fields, outputs)[0]
                        for y in (x + e, x - e))
            j[:, i] = (up - down) / (2.0 * step)
        return v, j

    def values(self, X, fields, outputs) -> np.ndarray:
        """Mean squares (m, n_outputs) [unit^2] at designs X (m, n_fields) [SI], one by one
        through the kernel of :meth:`jacobian` (compiled once for one design)."""
        X = np.atleast_2d(np.asarray(X, dtype=np.float64))
        eye = np.eye(X.shape[1])
        return np.array([self.kernel(x, eye, fields, outputs)[0] for x in X]).reshape(
            len(X), len(outputs))

    def derivatives(self, field: str, output: str, d) -> tuple[np.ndarray, ...]:
        """(f, f', f'') at ``field`` = d (size,) for each design of a flat batch of ``size``.

        f = E[output^2] [unit^2] and f' exact (forward-mode JAX); f'' only steers a
        Newton step and is the central difference of f' over +-:data:`FD_STEP` relative.
        Where f' is not finite (repeated poles) f' and f'' are central differences of f.
        """
        d = np.asarray(d, dtype=np.float64)
        step = FD_STEP * np.maximum(np.abs(d), 1.0)
        ms, der = self._three(field, output, np.stack([d, d - step, d + step]))
        g, h = der[0], (der[2] - der[1]) / (2.0 * step)
        bad = ~(np.isfinite(g) & np.isfinite(h))
        if bad.any():
            g = np.where(bad, (ms[2] - ms[1]) / (2.0 * step), g)
            h = np.where(bad, (ms[2] - 2.0 * ms[0] + ms[1]) / step ** 2, h)
        return ms[0], g, h

    def scan(self, field: str, output: str, nodes, size: int) -> np.ndarray:
        """E[output^2] (size, len(nodes)) with ``field`` at each node for every design."""
        nodes = np.asarray(nodes, dtype=np.float64)
        groups = np.resize(nodes, -(-len(nodes) // 3) * 3).reshape(-1, 3)
        cols = [self._three(field, output, np.repeat(g[:, None], size, axis=1))[0]
                for g in groups]
        return np.concatenate(cols, axis=0)[:len(nodes)].T

    def _three(self, field, output, d3):
        """(ms, f') each (3, size) at three values of ``field`` per design, d3 (3, size)."""
        x = np.asarray(d3).reshape((3,) + tuple(self.batch_shape) + (1,))
        v, der = self.kernel(x, np.ones((1, 1)), (field,), (output,))
        return v[..., 0].reshape(3, -1), der[..., 0, 0].reshape(3, -1)



class ModelDesign(FieldDesign):
    """Mean squares of a LinearModel's outputs as a function of some of its fields.

    Every evaluation goes through one jitted kernel, so a front (one design at a time) or
    a 1-D optimum (three values per design of the batch at a time) compiles it once: the
    ``mean_squares_kernel`` registered for the model's class where it has one
    (:func:`fast_ms_jvp`: a closed form, evaluated for the outputs asked for only), else
    the modal form (:func:`model_ms_jvp`).

    Parameters
    ----------
    model : LinearModel
        Base designs [SI] (a flat batch for :meth:`derivatives`; one design for the front).
    road : road
        ``psd(omega, speed)`` [m^2/(rad/s)].
    speed : float
        Speed v [m/s].
    grid : FrequencyGrid
        Quadrature rule (:func:`model_rule`).
    weightings : mapping output -> ISO 2631-1 name
        The weighted outputs (:func:`check_model_weighting`).
    """

    def __init__(self, model: LinearModel, road, speed: float, grid: FrequencyGrid,
                 weightings: Mapping[str, str]):
        self.model, self.road, self.speed, self.grid = model, road, float(speed), grid
        self.weightings = dict(weightings)
        self.batch_shape = model.shape
        self._rule = None
        #: The ``mean_squares_kernel`` registered for the model's class, or None (modal).
        self.closed_form = (entry_point(model, "mean_squares_kernel")
                            if has_entry_point(model, "mean_squares_kernel") else None)

    @x64
    def kernel(self, x, tangents, fields, outputs) -> tuple[np.ndarray, np.ndarray]:
        """The mean squares at designs x [SI] and their derivatives along ``tangents``
        (numpy in and out).

        Modal form (:func:`model_ms_jvp`): every output of the model is evaluated (each
        weighted or with |W|^2 = 1) and ``outputs`` selected, so one compiled kernel
        serves every objective, constraint and shown output of a problem (the outputs'
        sums are cheap beside the modal form).  A registered closed form
        (:func:`fast_ms_jvp`) costs per output: ``outputs`` only.
        """
        if self.closed_form is not None:
            if self._rule is None:
                self._rule = (jnp.float64(self.speed), jnp.asarray(self.grid.omega),
                              jnp.asarray(self.grid.weights))
            outputs = tuple(outputs)
            v, d = fast_ms_jvp(jnp.asarray(x, dtype=jnp.float64),
                               jnp.asarray(tangents, dtype=jnp.float64), self.model, self.road,
                               *self._rule, tuple(fields), outputs,
                               tuple(self.weightings.get(o) for o in outputs), self.closed_form)
            return np.asarray(v), np.array(d)
        names = self.model.output_names
        if self._rule is None:
            f_hz = self.grid.omega / (2.0 * np.pi)
            w2 = {o: jnp.asarray(weighting_magnitude_squared(self.weightings.get(o), f_hz))
                  for o in names}
            gamma = modal.track_coherence(self.model, self.road, self.speed, self.grid.omega)
            self._rule = (jnp.float64(self.speed), jnp.asarray(self.grid.omega),
                          jnp.asarray(self.grid.weights), w2,
                          jnp.asarray(gamma, dtype=jnp.float64))
        speed, omega, weights, w2, gamma = self._rule
        v, d = model_ms_jvp(jnp.asarray(x, dtype=jnp.float64),
                            jnp.asarray(tangents, dtype=jnp.float64), self.model, self.road,
                            speed, omega, weights, tuple(fields), names, w2, gamma)
        pick = [names.index(o) for o in outputs]
        return np.asarray(v)[..., pick], np.asarray(d)[..., pick, :]


@OPTIMAL_DAMPING.register(LinearModel)
@x64
def model_optimal_damping(model: LinearModel, road, speed, objective=None, bounds=None,
                          weighting=None, grid=None, *, n_scan: int = 17, xtol: float = 1e-9,
                          maxiter: int = 100, field=None) -> DampingResult:
    """:func:`optimal_damping` of any one field of a LinearModel (the one path of every model).

    Arguments as there; the mean squares and their derivatives are those of
    :class:`~suspopt.optimise.design.ModelDesign` (the model's registered closed form, else
    the modal form; f' and f'' by JAX, central differences where they are not finite), on
    the rule of :func:`~suspopt.optimise.design.model_rule`; the batch is the model's
    (``model.shape`` with ``field`` left out), at one speed and on one road.  What is not
    given comes from the model's :meth:`~suspopt.models.linear.LinearModel.optimise_defaults`
    (``field``; the ``objective`` of that field, else the output of the exposure axis z;
    the study's interval of a ``study_fields`` field, else the field's own range).
    """
    defaults = model.optimise_defaults()
    field = defaults.get("field") if field is None else field
    if field is None:
        raise SuspoptError(f"field is None: name the field of {model.name} to optimise; its "
                           f"fields are {', '.join(model.fields)}")
    field = check_model_field(model, field)
    if objective is None:
        objective = defaults.get("objective", {}).get(field)
    if objective is None:
        if "z" not in model.exposure:
            raise SuspoptError(f"objective is None and {model.name} has no exposure axis z; "
                               f"name one of its outputs: {', '.join(model.output_names)}")
        objective = model.exposure["z"][0]
    objective = check_model_output(model, objective)
    weightings = check_model_weighting(model, weighting, (objective,))
    lo, hi = check_field_interval(model, field, bounds)
    speed = check_model_speed(model, speed)
    check_road(road)
    n_scan = check_count("n_scan", n_scan, minimum=3)
    xtol = check_tolerance("xtol", xtol)
    maxiter = check_count("maxiter", maxiter, minimum=1)
    grid = model_rule(model, speed, grid, {field: (lo, hi)}, n_scan)
    shape = np.broadcast_shapes(*(np.shape(v) for k, v in model.values.items() if k != field))
    size = int(np.prod(shape, dtype=int))
    # the modal form's arrays grow with the coordinates; a registered closed form's do not
    per_node = _BYTES_PER_NODE * (1 if has_entry_point(model, "mean_squares_kernel")
                                  else max(model.coordinates, 1))
    check_memory(8.0 * size * n_scan + per_node * size * grid.size,
                 f"optimal_damping of {size} design(s) with n_scan = {n_scan}",
                 "use fewer scan nodes (the default 17 brackets the optimum) or fewer designs "
                 "per call")
    flat = model.replace(**{k: np.broadcast_to(lo if k == field else v, shape).reshape(size)
                            for k, v in model.values.items()})
    design = ModelDesign(flat, road, speed, grid, weightings)
    found = minimise_field(design, field, objective, (lo, hi), shape, speed, n_scan=n_scan,
                           xtol=xtol, maxiter=maxiter, weighting=weighting,
                           unit=model.fields[field].unit)
    # the reported rms is the entry point's on the same rule (a design the rule does not
    # resolve re-integrated on a refined one), so it is the value so.rms gives there
    at = model.replace(**{field: found.x})
    ms = entry_mean_square(at, road, speed, objective, grid, weightings or None)
    return dataclasses.replace(found, rms=np.sqrt(ms))


def minimise_field(design: FieldDesign, field: str, objective: str, bounds, shape, speed, *,
                   n_scan: int, xtol: float, maxiter: int, weighting, unit: str
                   ) -> DampingResult:
    """The optimum of ``field`` in ``bounds`` for every design of ``design``'s batch.

    :func:`~suspopt.optimise.damping.bracketed_minimum` (scan, bound checks, safeguarded
    Newton on f' = 0) on :meth:`FieldDesign.derivatives` and :meth:`FieldDesign.scan`;
    ``shape`` is the batch shape of the result (``design.batch_shape`` flattened is its
    size), ``speed`` [m/s] broadcasts with it (for messages).  A mean square that is not
    finite is refused by name.
    """
    lo, hi = bounds
    size = int(np.prod(shape, dtype=int))
    speeds = np.broadcast_to(np.asarray(speed, dtype=np.float64), shape).reshape(size)

    def finite(ms, d, where):
        bad = ~np.isfinite(ms)
        if bad.any():
            k = tuple(np.argwhere(bad)[0])  # (design,) or (node, design)
            raise SuspoptError(
                f"the mean square of {objective} is not finite at {field} = "
                f"{float(np.broadcast_to(d, ms.shape)[k]):g} {unit} (design {int(k[-1])} of "
                f"the batch, {where}; speed = {float(speeds[k[-1]]):g} m/s): the inputs "
                "(speed, road, design fields or bounds) are outside the range where the "
                "model's numbers mean anything")
        return ms

    def evaluate(d):
        ms, g, h = design.derivatives(field, objective, d)
        return finite(ms, d, "an iterate"), g, h

    def scan(nodes):
        ms = design.scan(field, objective, nodes, size)
        return finite(ms.T, nodes[:, None], "a node of the bracketing scan").T

    found = bracketed_minimum(evaluate, scan, lo, hi, size, n_scan, xtol, maxiter)

    def shaped(v):
        v = np.asarray(v).reshape(shape)
        return v[()] if v.ndim == 0 else v

    return damping_result(found, shaped, objective, weighting, (lo, hi), xtol, field=field,
                          unit=unit)
