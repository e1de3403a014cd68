"""The contract every linear model meets: fields, wheels, exposure axes and second-order dynamics.

A model is data plus dynamics (DESIGN.md, "Models"; issue 17).  Its dynamics are the
second-order equations of motion in n coordinates q driven by the road under each of
its wheels (Meirovitch, *Fundamentals of Vibrations*, 2001, ch. 7; Gillespie,
*Fundamentals of Vehicle Dynamics*, 1992, ch. 5)::

    M q'' + C q' + K q = K_r z_r + C_r z_r'                        [N]

with M, C, K (n x n) [kg, N s/m, N/m] and the road forcing K_r, C_r (n x wheels)
[N/m, N s/m]; and each output is a linear map of the motion and the road::

    y = C_d q + C_v q' + C_a q'' + D_d z_r + D_v z_r'              [output unit]

A user's own model is a function of its fields returning :class:`SecondOrder`,
wrapped by :class:`LinearModel` with the fields' defaults, units and bounds
(:class:`Field`), its wheels (:class:`Wheel`: longitudinal position [m] and track)
and its ISO 2631-1 exposure axes (axis -> output, weighting, k factor).  Every
field may be an array: fields broadcast against each other and the model is the
batch of designs (``model.replace(damping=np.linspace(...))``).

Validation happens once, when a model is built from concrete numbers: the fields
inside their bounds, and the dynamics at the first design of the batch: M, C and K
square and symmetric, M positive definite, the road matrices (n, wheels), every
output row of the right length, every exposure axis naming a known output and an
ISO 2631-1 weighting.  Each failure is one :class:`~suspopt.errors.SuspoptError`
naming what is wrong.
"""

from __future__ import annotations

import dataclasses
import math
import weakref
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from .._jax import is_tracer, jax, jnp, register_pytree, x64
from ..errors import SuspoptError, describe
from .batched_dynamics import arrays_builder, batched_arrays, host_arrays, padded_second_order

__all__ = ["Field", "Wheel", "Output", "SecondOrder", "LinearModel", "PlanFacts",
           "EXPOSURE_AXES", "TRACKS", "register_model", "register_simulation", "simulation_of"]

#: ISO 2631-1 axes a model may declare an exposure on (EU 2002/44/EC Annex B: x, y, z).
EXPOSURE_AXES = ("x", "y", "z")
#: Tracks a wheel may run on: None (the single track of a one-track model), left, right.
TRACKS = (None, "left", "right")
#: Output row names of :class:`Output` (the terms of y = C_d q + C_v q' + C_a q'' + D_d z_r
#: + D_v z_r').
_ROWS = ("displacement", "velocity", "acceleration", "road_displacement", "road_velocity")
#: Relative asymmetry of M, C, K tolerated as rounding [-].
_SYMMETRY_TOL = 1e-9

# units whose quantity is physically > 0 (masses, inertias, stiffnesses) or >= 0 (dampings)
_POSITIVE_UNITS = {"kg", "kg m^2", "kg m2", "N/m", "N m/rad", "Nm/rad"}
_NONNEGATIVE_UNITS = {"N s/m", "Ns/m", "N m s/rad", "Nms/rad"}


@dataclasses.dataclass(frozen=True)
class Field:
    """One field of a model: its default value, unit and admissible range.

    Parameters
    ----------
    default : float
        The value a model takes when none is given [unit].
    unit : str
        SI unit as a person reads it ("kg", "N/m", "N s/m", "m", ...).
    bounds : (float, float) or None
        Closed admissible range [lo, hi].  None: the physical default of the unit:
        > 0 for masses, inertias and stiffnesses; >= 0 for dampings; any finite value
        otherwise (positions, heights).
    """

    default: float
    unit: str
    bounds: tuple[float, float] | None = None

    def __post_init__(self):
        if self.bounds is not None:
            lo, hi = (float(b) for b in self.bounds)
            if math.isnan(lo) or math.isnan(hi) or lo > hi:
                raise SuspoptError(f"Field bounds = {self.bounds!r}: (lo, hi) with lo <= hi "
                                   "is required")
            object.__setattr__(self, "bounds", (lo, hi))

    def check(self, name: str, value) -> None:
        """Raise :class:`SuspoptError` unless every element of ``value`` is admissible."""
        arr = np.asarray(value, dtype=float)
        unit = f" [{self.unit}]"
        if not np.all(np.isfinite(arr)):
            raise SuspoptError(f"{name} = {describe(value)} is not finite; a finite real"
                               f"{unit} is required")
        if self.bounds is not None:
            lo, hi = self.bounds
            if np.any(arr < lo) or np.any(arr > hi):
                raise SuspoptError(f"{name} = {describe(value)} is outside its range "
                                   f"[{lo!r}, {hi!r}]{unit}")
        elif self.unit in _POSITIVE_UNITS and np.any(arr <= 0):
            raise SuspoptError(f"{name} = {describe(value)} is not allowed; a {self.unit} "
                               f"quantity must be > 0{unit}")
        elif self.unit in _NONNEGATIVE_UNITS and np.any(arr < 0):
            raise SuspoptError(f"{name} = {describe(value)} is not allowed; a damping must be "
                               f">= 0{unit}")


@dataclasses.dataclass(frozen=True)
class Wheel:
    """A road input of a model.

    Parameters
    ----------
    position : float
        Longitudinal position x [m], forward positive (any reference; only differences
        matter): a wheel at x meets the road (x_front - x) / v later than the foremost.
    track : None, "left" or "right"
        The wheel track it runs on; None for a model on a single track.
    """

    position: float = 0.0
    track: str | None = None

    def __post_init__(self):
        x = float(self.position)
        if not math.isfinite(x):
            raise SuspoptError(f"Wheel position = {self.position!r} is not finite; a finite "
                               "x [m] is required")
        if self.track not in TRACKS:
            raise SuspoptError(f"Wheel track = {self.track!r} is not allowed; one of None, "
                               "'left', 'right'")
        object.__setattr__(self, "position", x)


@dataclasses.dataclass(frozen=True)
class Output:
    """One output y = C_d q + C_v q' + C_a q'' + D_d z_r + D_v z_r' [unit].

    Each row is a sequence (or array, possibly traced) of length n (``displacement``,
    ``velocity``, ``acceleration``: over the coordinates) or of the number of wheels
    (``road_displacement``, ``road_velocity``); an omitted row is zero.
    """

    unit: str
    displacement: Any = None
    velocity: Any = None
    acceleration: Any = None
    road_displacement: Any = None
    road_velocity: Any = None

    def rows(self, n: int, wheels: int, host: bool = False) -> tuple:
        """The five rows as float64 arrays (zeros where omitted), checked for their lengths;
        ``host``: numpy arrays of concrete rows (a check or a host computation: no compiled
        JAX operation per row)."""
        out = []
        xp = np if host else jnp
        for name in _ROWS:
            size = wheels if name.startswith("road") else n
            row = getattr(self, name)
            row = xp.zeros(size) if row is None else xp.asarray(row, dtype=xp.float64)
            if row.shape != (size,):
                raise SuspoptError(
                    f"Output {name} has shape {row.shape}; a row of length {size} is required "
                    f"({'the number of wheels' if name.startswith('road') else 'n coordinates'})")
            out.append(row)
        return tuple(out)


@dataclasses.dataclass(frozen=True)
class SecondOrder:
    """Second-order dynamics M q'' + C q' + K q = K_r z_r + C_r z_r' and the outputs.

    Parameters
    ----------
    mass, damping, stiffness : array (n, n)
        M [kg], C [N s/m], K [N/m] (rotational coordinates: kg m^2, N m s/rad, N m/rad).
    road_stiffness, road_damping : array (n, wheels)
        K_r [N/m] and C_r [N s/m]: the force on each coordinate per unit road displacement
        and velocity under each wheel.
    outputs : mapping of str to Output
        The model's outputs by name.
    """

    mass: Any
    damping: Any
    stiffness: Any
    road_stiffness: Any
    road_damping: Any
    outputs: Mapping[str, Output]


def _flatten_output(o: Output):
    return tuple(getattr(o, r) for r in _ROWS), o.unit


def _unflatten_output(unit, rows):
    return Output(unit, *rows)


def _flatten_second_order(s: SecondOrder):
    names = tuple(s.outputs)
    return ((s.mass, s.damping, s.stiffness, s.road_stiffness, s.road_damping,
             tuple(s.outputs[k] for k in names)), names)


def _unflatten_second_order(names, children):
    *mats, outs = children
    return SecondOrder(*mats, outputs=dict(zip(names, outs, strict=True)))


jax.tree_util.register_pytree_node(Output, _flatten_output, _unflatten_output)
jax.tree_util.register_pytree_node(SecondOrder, _flatten_second_order, _unflatten_second_order)


@dataclasses.dataclass(frozen=True)
class Matrices:
    """The dynamics of a batch of designs in arrays (the engine's input).

    ``mass``, ``damping``, ``stiffness`` (..., n, n); ``road_stiffness``, ``road_damping``
    (..., n, W); ``rows`` (..., O, 5 kinds as in :class:`Output`) stacked as
    ``c_d, c_v, c_a`` (..., O, n) and ``d_d, d_v`` (..., O, W).
    """

    mass: Any
    damping: Any
    stiffness: Any
    road_stiffness: Any
    road_damping: Any
    c_d: Any
    c_v: Any
    c_a: Any
    d_d: Any
    d_v: Any


register_pytree(Matrices, tuple(f.name for f in dataclasses.fields(Matrices)))


@dataclasses.dataclass(frozen=True)
class PlanFacts:
    """What a model states about its speed plans and codesigns beyond its exposure axes
    (:mod:`suspopt.trips.linear_plan`); every field has the generic default.

    Attributes
    ----------
    label : str or None
        The model's name in a plan's dict (``"half-car"``); None: its :attr:`~LinearModel.name`.
    who : str or None
        The model in messages (``"the half car"``); None: ``"the <name>"``.
    exposure_point : str or None
        Where the exposure axes measure (``"seat"``); None: the axes' outputs say it.
    reported_axes : tuple of str
        Axes every plan reports, 0 where the model has no such axis (EU 2002/44/EC Annex B).
    method_axes : str
        The exposure axes as a certificate's method names them.
    design_fields : tuple of str or None
        The fields a codesign may design; None: every field.
    design_box : mapping or None
        A codesign's default box {field: (lo, hi)} [SI]; None: bounds are required.
    """

    label: str | None = None
    who: str | None = None
    exposure_point: str | None = None
    reported_axes: tuple = ()
    method_axes: str = "the model's exposure axes"
    design_fields: tuple | None = None
    design_box: Mapping | None = None


class LinearModel:
    """A linear vehicle model: fields, wheels, exposure axes and second-order dynamics.

    Parameters
    ----------
    dynamics : callable
        ``dynamics(p) -> SecondOrder`` with ``p`` a mapping field name -> value (scalars,
        possibly traced: the engine maps it over the batch).  Pure jax.numpy.
    fields : mapping of str to Field
        The model's fields (defaults, units, bounds).
    wheels : sequence of Wheel
        The road inputs, in the column order of ``road_stiffness`` / ``road_damping``.
    exposure : mapping of str to (str, str, float), optional
        ISO 2631-1 axis ("x", "y", "z") -> (output name, weighting "Wk"/"Wd"/..., k factor);
        the daily exposure is the highest k A_axis(8) (EU 2002/44/EC Annex B).
    name : str, optional
        What the model is called in messages.
    values : mapping of str to array, optional
        Field values (default: every field's default).
    """

    def __init__(self, dynamics: Callable, fields: Mapping[str, Field], wheels,
                 exposure: Mapping | None = None, name: str = "model",
                 values: Mapping | None = None):
        if not callable(dynamics):
            raise SuspoptError(f"dynamics = {describe(dynamics)} is not callable; a function "
                               "of the fields returning so.SecondOrder is required")
        fields = dict(fields)
        for k, f in fields.items():
            if not isinstance(f, Field):
                raise SuspoptError(f"field {k!r} = {describe(f)} is not a so.Field")
        wheels = tuple(wheels)
        if not wheels or not all(isinstance(w, Wheel) for w in wheels):
            raise SuspoptError(f"wheels = {describe(wheels)}: a non-empty sequence of so.Wheel "
                               "is required")
        self._dynamics = dynamics
        self._fields = fields
        self._wheels = wheels
        self._name = str(name)
        self._exposure = _check_exposure_shape(exposure)
        given = dict(values or {})
        unknown = sorted(set(given) - set(fields))
        if unknown:
            raise SuspoptError(f"{self._name} has no field {unknown[0]!r}; its fields are "
                               f"{', '.join(fields)}")
        self._values = {k: _as_value(given.get(k, f.default)) for k, f in fields.items()}
        self._validate()

    # ---- the data ------------------------------------------------------------------
    @property
    def fields(self) -> dict[str, Field]:
        """Field name -> :class:`Field` (defaults, units, bounds)."""
        return dict(self._fields)

    @property
    def values(self) -> dict[str, Any]:
        """Field name -> value (float64 arrays, read-only)."""
        return dict(self._values)

    @property
    def field_units(self) -> dict[str, str]:
        """Field name -> unit of every field a sweep may vary (its axis columns' units)."""
        return {n: f.unit for n, f in self._fields.items()}

    def present_fields(self) -> tuple[str, ...]:
        """Names of the pytree's leaves, in order (the fields)."""
        return tuple(self._fields)

    @property
    def wheels(self) -> tuple[Wheel, ...]:
        return self._wheels

    @property
    def exposure(self) -> dict[str, tuple[str, str, float]]:
        """ISO 2631-1 axis -> (output, weighting, k factor)."""
        return dict(self._exposure)

    @property
    def name(self) -> str:
        return self._name

    @property
    def shape(self) -> tuple[int, ...]:
        """Broadcast batch shape of the fields."""
        return tuple(np.broadcast_shapes(*(np.shape(v) for v in self._values.values())))

    def __getattr__(self, name):
        values = self.__dict__.get("_values")
        if values is not None and name in values:
            return values[name]
        raise AttributeError(f"{type(self).__name__!s} has no attribute {name!r}")

    def replace(self, **values) -> LinearModel:
        """A copy with some field values replaced (arrays broadcast: a batch)."""
        return LinearModel(self._dynamics, self._fields, self._wheels, self._exposure,
                           self._name, {**self._values, **values})

    def __repr__(self) -> str:
        return f"LinearModel({self._name!r}, shape={self.shape}, outputs={self.output_names})"

    # ---- the dynamics --------------------------------------------------------------
    @property
    def output_names(self) -> tuple[str, ...]:
        return self._probe()[0]

    @property
    def sweep_outputs(self) -> tuple[str, ...]:
        """The outputs a sweep reports when none are named (every output)."""
        return self.output_names

    @property
    def output_units(self) -> dict[str, str]:
        names, units, _n = self._probe()
        return dict(zip(names, units, strict=True))

    def check_output(self, name) -> str:
        """``name`` if the model has that output, else :class:`SuspoptError` naming it.

        A model module may override this to say why an output is missing (a seat output
        of a car without a seat)."""
        names = self.output_names
        if not isinstance(name, str) or name not in names:
            raise SuspoptError(f"output = {describe(name)} is not an output of {self._name}; "
                               f"its outputs are {', '.join(names)}")
        return name

    def check_field(self, name) -> str:
        """``name`` if the model has that field, else :class:`SuspoptError` naming it.

        A model module may override this to say why a field is missing (a seat's field
        of a car without that seat)."""
        if not isinstance(name, str) or name not in self._fields:
            raise SuspoptError(f"field = {describe(name)} is not a field of {self._name}; its "
                               f"fields are {', '.join(self._fields)}")
        return name

    def known_fields(self) -> tuple[str, ...]:
        """Every field name a model of this kind may have, present or not (a model module
        whose structure drops fields overrides it); names outside it are unknown."""
        return tuple(self._fields)

    def known_outputs(self) -> dict[str, str]:
        """Every output a model of this kind may have -> unit, present or not (a model module
        whose structure drops outputs, a seat's, overrides it)."""
        return self.output_units

    def optimise_defaults(self) -> dict:
        """What the optimisers take for an argument not given (none by default).

        Keys a model module may give: ``"field"`` (the field ``so.optimal_damping``
        varies), ``"objective"`` (field -> the output it minimises; else the output of
        the exposure axis z), ``"study_fields"`` (fields whose interval, when none is
        given, is the reference study's: :mod:`suspopt.optimise.reference_study`),
        ``"box"`` (the fields of a front's box), ``"objectives"`` (a front's two) and
        ``"shown"`` (the outputs shown with a front; else every output).
        """
        return {}

    def check_traced_field(self, name: str) -> str:
        """``name`` if the engine may vary this field across a batch it builds without the
        constructor (an optimiser's traced designs, a sweep's blocks: the pytree rebuilt
        with new leaves, the wheels and the tracks' coherence kept from the base design).

        A model module overrides this to refuse a field that sets that structure (a wheel's
        position, the tracks' separation) with a :class:`SuspoptError` naming the field.
        """
        return name

    def track_separation(self):
        """Lateral separation B [m] of the left and right wheel tracks, per design.

        None for a model on one track, or one that does not state it (its roads' coherence
        must then be a number).  A model module with track widths overrides this.
        """
        return None

    def geometry_fields(self) -> tuple[str, ...]:
        """The fields that move the wheels or the tracks' separation (none by default: a
        model's :attr:`wheels` are fixed).  A sweep may vary them (its kernel takes each
        design's :meth:`wheel_positions` and :meth:`track_separation`); an optimiser's
        traced designs may not (:meth:`check_traced_field`)."""
        return ()

    def wheel_positions(self) -> np.ndarray:
        """Longitudinal position x [m] of each wheel per design, numpy ``shape + (W,)``
        (concrete designs; default: :attr:`wheels`' positions for every design).  A model
        whose :meth:`geometry_fields` move the wheels overrides this to read them."""
        x = np.array([w.position for w in self.wheels], dtype=np.float64)
        return np.broadcast_to(x, self.shape + x.shape)

    def geometry_batch(self, **values) -> LinearModel:
        """A batch of designs with these field values (arrays broadcast), every design
        validated as the constructor validates it, for a kernel that reads each design's
        geometry (:meth:`wheel_positions`, :meth:`track_separation`): a sweep's corners and
        pole sample.  Default: :meth:`replace`.  A model whose constructor takes a geometry
        field as one number (the full car's axle positions) overrides this; its batch's
        :attr:`wheels` are then the first design's."""
        return self.replace(**values)

    def plan_facts(self) -> PlanFacts:
        """What this model states about its speed plans (:class:`PlanFacts`; the generic
        defaults).  A model module with more to say (the half car's seat) overrides this."""
        return PlanFacts()

    @property
    def coordinates(self) -> int:
        """Number n of generalised coordinates."""
        return self._probe()[2]

    def _host_path(self) -> bool:
        """Whether the dynamics are compiled (the package's models) and the fields concrete:
        then the batch is computed at a padded size on the host
        (:func:`~suspopt.models.batched_dynamics.padded_second_order`)."""
        return (hasattr(self._dynamics, "lower") and 0 < math.prod(self.shape)
                and not any(is_tracer(v) for v in self._values.values()))

    @x64
    def second_order(self, p: Mapping | None = None) -> SecondOrder:
        """The dynamics of one design (``p``: field values; default the first design)."""
        if p is None:
            if self._host_path():
                first = {k: np.reshape(np.asarray(v, dtype=np.float64), (-1,))[:1]
                         for k, v in self._values.items()}
                so2 = padded_second_order(self._dynamics, first, (1,))
                return jax.tree_util.tree_map(lambda a: jax.device_put(a[0]), so2)
            host = getattr(self._dynamics, "host", None)
            if host is not None and not any(is_tracer(v) for v in self._values.values()):
                # the dynamics' numpy twin (the half car's): the same numbers, no compile per
                # operation (~0.5-1.3 s of eager JAX operations at a process's first call)
                first = {k: np.reshape(np.asarray(v), (-1,))[0] for k, v in self._values.items()}
                return jax.tree_util.tree_map(jax.device_put, host(first))
            p = {k: jnp.reshape(jnp.asarray(v), (-1,))[0] for k, v in self._values.items()}
        return self._dynamics(dict(p))

    @x64
    def matrices(self) -> Matrices:
        """The dynamics of every design of the batch, shaped ``shape + (n, n)`` etc."""
        names, _units, n = self._probe()
        key = (self._dynamics, names, n, len(self._wheels), self.shape)
        if not hasattr(self._dynamics, "lower"):
            # a user's dynamics (often a new closure per model): op by op, each op's
            # compile shared by every model, not a compile per closure
            return Matrices(*batched_arrays(*key, self._values))
        if self._host_path():
            so2 = padded_second_order(self._dynamics, self._values, self.shape)
            return Matrices(*host_arrays(so2, names, n, len(self._wheels), self.shape, _ROWS))
        return Matrices(*arrays_builder(*key)(dict(self._values)))

    # ---- validation ----------------------------------------------------------------
    def _probe(self):
        """(output names, units, n) of the dynamics (at the defaults; cached on the model and
        per dynamics function and fields, :data:`_PROBES`: a padded or replaced copy of a
        model, rebuilt on every call of an entry point, traced it again: ~1.2 ms a call)."""
        cached = self.__dict__.get("_probed")
        if cached is not None:
            return cached
        try:
            memo = _PROBES.setdefault(self._dynamics, {})
        except TypeError:           # not weakly referable: cached on this model only
            memo = {}
        key = tuple(self._fields.items())
        cached = memo.get(key)
        if cached is None:
            defaults = {k: np.float64(f.default) for k, f in self._fields.items()}
            with jax.enable_x64(True):
                try:   # shapes only: traced, nothing compiled or run
                    so2 = jax.eval_shape(self._dynamics, defaults)
                except Exception:  # noqa: BLE001 - not traceable: called below instead
                    so2 = None
                if not isinstance(so2, SecondOrder):   # its own error, or its own value
                    so2 = self._dynamics({k: jnp.float64(v) for k, v in defaults.items()})
            if not isinstance(so2, SecondOrder):
                raise SuspoptError(f"{self._name}: dynamics returned {describe(so2)}; "
                                   "so.SecondOrder is required")
            n = int(np.shape(so2.mass)[0]) if len(np.shape(so2.mass)) == 2 else -1
            units = tuple(o.unit for o in so2.outputs.values())
            cached = memo[key] = (tuple(so2.outputs), units, n)
        self.__dict__["_probed"] = cached
        return cached

    @x64
    def _validate(self) -> None:
        for k, v in self._values.items():
            if not is_tracer(v):
                self._fields[k].check(k, v)
        try:
            self.shape  # noqa: B018 - the fields must broadcast
        except ValueError:
            shapes = {k: np.shape(v) for k, v in self._values.items()}
            raise SuspoptError(f"{self._name} fields do not broadcast together: "
                               f"shapes {shapes}") from None
        if any(is_tracer(v) for v in self._values.values()):
            return
        names, _units, _n = self._probe()
        _check_dynamics(self.second_order(), len(self._wheels), self._name)
        for axis, (output, _w, _k) in self._exposure.items():
            if output not in names:
                raise SuspoptError(f"{self._name} exposure axis {axis!r} names output "
                                   f"{output!r}, which the model does not have; its outputs "
                                   f"are {', '.join(names)}")


def _as_value(v):
    """A field value as a read-only float64 numpy array (jax arrays and tracers as they are)."""
    if isinstance(v, jax.Array) or is_tracer(v):
        return v
    try:
        arr = np.array(v, dtype=np.float64)  # a copy: the caller's array may change later
    except (TypeError, ValueError):
        raise SuspoptError(f"field value {describe(v)} is not a number") from None
    arr.setflags(write=False)
    return arr


def _check_exposure_shape(exposure) -> dict:
    from ..metrics.iso2631 import WEIGHTINGS

    out = {}
    for axis, spec in dict(exposure or {}).items():
        if axis not in EXPOSURE_AXES:
            raise SuspoptError(f"exposure axis {axis!r} is not an ISO 2631-1 axis; one of "
                               f"{', '.join(EXPOSURE_AXES)}")
        try:
            output, weighting, k = spec
            k = float(k)
        except (TypeError, ValueError):
            raise SuspoptError(f"exposure[{axis!r}] = {describe(spec)}: (output, weighting, "
                               "k factor) is required") from None
        if weighting not in WEIGHTINGS:
            raise SuspoptError(f"exposure[{axis!r}] weighting {weighting!r} is not an ISO "
                               f"2631-1 weighting; one of {', '.join(WEIGHTINGS)}")
        if not (math.isfinite(k) and k > 0):
            raise SuspoptError(f"exposure[{axis!r}] k factor = {k!r} must be finite and > 0")
        out[axis] = (str(output), weighting, k)
    return out


def _check_dynamics(so2: SecondOrder, wheels: int, name: str) -> None:
    """The first design's matrices: square, symmetric, M positive definite, road (n, W)."""
    mats = {k: np.asarray(getattr(so2, k), dtype=float)
            for k in ("mass", "damping", "stiffness", "road_stiffness", "road_damping")}
    n = mats["mass"].shape[0] if mats["mass"].ndim == 2 else 0
    for k in ("mass", "damping", "stiffness"):
        m = mats[k]
        if m.ndim != 2 or m.shape != (n, n) or n == 0:
            raise SuspoptError(f"{name}: {k} matrix has shape {m.shape}; a square (n, n) "
                               "matrix like the mass matrix is required")
        if not np.all(np.isfinite(m)):
            raise SuspoptError(f"{name}: {k} matrix is not finite at {describe(m)}")
        scale = max(np.max(np.abs(m)), np.finfo(float).tiny)
        if np.max(np.abs(m - m.T)) > _SYMMETRY_TOL * scale:
            raise SuspoptError(f"{name}: {k} matrix is not symmetric; a passive linear model's "
                               "M, C and K are symmetric")
    try:
        np.linalg.cholesky(mats["mass"])
    except np.linalg.LinAlgError:
        raise SuspoptError(f"{name}: the mass matrix is not positive definite (singular or "
                           "with a non-positive mass); every coordinate needs inertia") from None
    for k in ("road_stiffness", "road_damping"):
        if mats[k].shape != (n, wheels):
            raise SuspoptError(f"{name}: {k} has shape {mats[k].shape}; (n, wheels) = "
                               f"({n}, {wheels}) is required")
    for out_name, o in so2.outputs.items():
        try:
            o.rows(n, wheels, host=True)  # concrete (numpy above): no compile per row
        except SuspoptError as e:
            raise SuspoptError(f"{name}: output {out_name!r}: {e}") from None


#: dynamics function -> {fields: (output names, units, n)} (:meth:`LinearModel._probe`;
#: weak keys: a user's closure and its entries go when it does).
_PROBES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _flatten_model(m: LinearModel):
    keys = tuple(m._fields)
    aux = (type(m), m._dynamics, tuple(m._fields.items()), m._wheels,
           tuple(m._exposure.items()), m._name, keys)
    return tuple(m._values[k] for k in keys), aux


def _unflatten_model(aux, children):
    cls, dynamics, fields, wheels, exposure, name, keys = aux
    obj = object.__new__(cls)  # no validation: leaves may be tracers
    obj._dynamics, obj._fields, obj._wheels = dynamics, dict(fields), wheels
    obj._exposure, obj._name = dict(exposure), name
    obj._values = dict(zip(keys, children, strict=True))
    return obj


#: Model class -> its exact simulation (:func:`register_simulation`).
_SIMULATIONS: dict[type, Callable] = {}


def register_simulation(model_class: type, simulate: Callable) -> None:
    """Give ``model_class`` (and its subclasses) its own exact simulation, a fast path of
    :func:`suspopt.simulate` (a model module registers it at import): ``simulate(model, x,
    z, dx, speed, outputs, check_budget)`` with the road record (x, z) [m] and its step dx
    [m] checked, speed v [m/s] one positive number and ``check_budget(n_designs,
    n_samples, n_states, n_outputs, what)`` refusing a simulation over the memory budget
    (:func:`suspopt.timedomain.records.simulation_bytes`); returns the DataFrame.  A
    model without one takes the generic path (:mod:`suspopt.timedomain.linear`)."""
    _SIMULATIONS[model_class] = simulate


def simulation_of(model) -> Callable | None:
    """The simulation registered for ``model``'s class (nearest in its MRO), else None."""
    for cls in type(model).__mro__:
        if cls in _SIMULATIONS:
            return _SIMULATIONS[cls]
    return None


def register_model(cls: type) -> type:
    """Register a subclass of :class:`LinearModel` as a pytree (JAX registers exact types).

    A model module that subclasses LinearModel (to give its constructor named fields, or
    better messages) calls this once; flattening and unflattening are LinearModel's, the
    leaves its field values, and unflattening rebuilds an instance of ``cls`` (without
    ``__init__``: leaves may be tracers), so the subclass keeps no state of its own.
    """
    if not (isinstance(cls, type) and issubclass(cls, LinearModel)):
        raise SuspoptError(f"register_model needs a subclass of LinearModel, got {cls!r}")
    jax.tree_util.register_pytree_node(cls, _flatten_model, _unflatten_model)
    return cls


register_model(LinearModel)
