"""Vehicle data and the quarter-car corner model's parameters.

A :class:`Vehicle` is the whole car as the reference report states it; its
:meth:`Vehicle.corner` splits it into a :class:`QuarterCar` exactly as the
report's code does (Listing 1, lines 27-29 and 70-71):

* front sprung mass  m_s = 0.5 * (b / L) * M_s,   b = L - a
* rear sprung mass   m_s = 0.5 * (a / L) * M_s
* unsprung mass      m_u = M_u / 4

with M_s the total sprung mass [kg], M_u the total unsprung mass [kg], L the
wheelbase [m] and a the distance from the centre of gravity to the front
axle [m].

:class:`QuarterCar` is a frozen dataclass registered as a JAX pytree.  Any of
its fields may be an array; all fields broadcast against each other, so
``qc.replace(spring_stiffness=s[:, None], damping=d[None, :])`` is a 2-D batch
of designs.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ._jax import is_tracer, jax, register_pytree
from .errors import SuspoptError, check_nonnegative, check_positive

__all__ = ["QuarterCar", "Vehicle", "Axle", "reference_car", "GRAVITY"]

#: Standard gravity used by the reference report [m/s^2].
GRAVITY = 9.81

_QC_FIELDS = ("sprung_mass", "unsprung_mass", "spring_stiffness", "damping",
              "tyre_stiffness", "tyre_damping")
_QC_UNITS = {"sprung_mass": "kg", "unsprung_mass": "kg", "spring_stiffness": "N/m",
             "damping": "Ns/m", "tyre_stiffness": "N/m", "tyre_damping": "Ns/m"}
_QC_NONNEG = {"damping", "tyre_damping"}


def _as_param(value):
    """Keep JAX arrays/tracers as they are; turn everything else into float64 numpy."""
    if isinstance(value, jax.Array) or is_tracer(value):
        return value
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        return value  # validation reports it
    return arr if arr.ndim else np.float64(arr)


@dataclasses.dataclass(frozen=True)
class QuarterCar:
    """Parameters of one quarter-car corner [SI].

    Parameters
    ----------
    sprung_mass : float or array
        Sprung (body) mass carried by the corner, m_s [kg]; > 0.
    unsprung_mass : float or array
        Unsprung (wheel) mass, m_u [kg]; > 0.
    spring_stiffness : float or array
        Suspension spring stiffness, c_s [N/m]; > 0.
    damping : float or array
        Suspension damping coefficient, d_s [Ns/m]; >= 0.
    tyre_stiffness : float or array
        Tyre vertical stiffness, c_t [N/m]; > 0.
    tyre_damping : float or array
        Tyre vertical damping, d_t [Ns/m]; >= 0 (0 in the reference report).

    Notes
    -----
    Every field may be an array; all fields broadcast against each other and
    :attr:`shape` is the broadcast batch shape.  Values are validated when the
    object is built from concrete numbers (not inside ``jax.jit``/``jax.grad``).
    """

    sprung_mass: Any
    unsprung_mass: Any
    spring_stiffness: Any
    damping: Any
    tyre_stiffness: Any
    tyre_damping: Any = 0.0

    def __post_init__(self):
        for name in _QC_FIELDS:
            value = _as_param(getattr(self, name))
            object.__setattr__(self, name, value)
            if is_tracer(value):
                continue
            unit = f" [{_QC_UNITS[name]}]"
            if name in _QC_NONNEG:
                check_nonnegative(name, value, unit)
            else:
                check_positive(name, value, unit)
        try:
            self.shape  # noqa: B018 - validates that the fields broadcast
        except ValueError:
            shapes = {n: np.shape(getattr(self, n)) for n in _QC_FIELDS}
            raise SuspoptError(
                f"QuarterCar fields do not broadcast together: shapes {shapes}") from None

    @property
    def shape(self) -> tuple[int, ...]:
        """Broadcast batch shape of all fields."""
        return tuple(np.broadcast_shapes(*(np.shape(getattr(self, n)) for n in _QC_FIELDS)))

    @property
    def static_wheel_load(self):
        """Static tyre load (m_s + m_u) g [N] (the report's Eq. 4, corrected)."""
        return (self.sprung_mass + self.unsprung_mass) * GRAVITY

    def replace(self, **changes) -> QuarterCar:
        """Return a copy with some fields replaced (arrays make a batch).

        Raises
        ------
        SuspoptError
            If a name is not a QuarterCar field.
        """
        unknown = sorted(set(changes) - set(_QC_FIELDS))
        if unknown:
            raise SuspoptError(
                f"unknown QuarterCar field {unknown[0]!r}; allowed: {', '.join(_QC_FIELDS)}")
        return dataclasses.replace(self, **changes)

    def broadcast(self) -> QuarterCar:
        """Return a copy whose every field is a float64 array of the full batch shape."""
        shape = self.shape
        vals = {n: np.broadcast_to(np.asarray(getattr(self, n), dtype=np.float64), shape)
                for n in _QC_FIELDS}
        return dataclasses.replace(self, **vals)

    def as_dict(self) -> dict[str, Any]:
        """Fields as a plain dict."""
        return {n: getattr(self, n) for n in _QC_FIELDS}

    @staticmethod
    def field_names() -> tuple[str, ...]:
        """Names of the QuarterCar fields, in order."""
        return _QC_FIELDS


register_pytree(QuarterCar, _QC_FIELDS)


@dataclasses.dataclass(frozen=True)
class Axle:
    """Per-wheel suspension of one axle.

    Parameters
    ----------
    spring_stiffness : float
        Suspension stiffness per wheel [N/m]; > 0.
    damping : float
        Suspension damping per wheel [Ns/m]; >= 0.
    """

    spring_stiffness: float
    damping: float


_VEHICLE_KEYS = {
    "total_sprung_mass": ("kg", "positive"),
    "total_unsprung_mass": ("kg", "positive"),
    "wheelbase": ("m", "positive"),
    "cog_to_front_axle": ("m", "positive"),
    "tyre_stiffness": ("N/m", "positive"),
    "tyre_damping": ("Ns/m", "nonnegative"),
}
_AXLE_KEYS = {"spring_stiffness": ("N/m", "positive"), "damping": ("Ns/m", "nonnegative")}


def _check_scalar(field: str, value, unit: str, rule: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise SuspoptError(f"{field} = {value!r} is not a number; a finite real [{unit}] is "
                           f"required")
    v = float(value)
    if not math.isfinite(v):
        raise SuspoptError(f"{field} = {value!r} is not finite; a finite real [{unit}] is "
                           "required")
    if rule == "positive" and v <= 0:
        raise SuspoptError(f"{field} = {value!r} is not allowed; it must be > 0 [{unit}]")
    if rule == "nonnegative" and v < 0:
        raise SuspoptError(f"{field} = {value!r} is not allowed; it must be >= 0 [{unit}]")
    return v


@dataclasses.dataclass(frozen=True)
class Vehicle:
    """A two-axle car as the reference report describes it [SI].

    Parameters
    ----------
    total_sprung_mass : float
        Sprung mass of the whole car, M_s [kg]; > 0.
    total_unsprung_mass : float
        Unsprung mass of all four wheels, M_u [kg]; > 0.
    wheelbase : float
        Wheelbase L [m]; > 0.
    cog_to_front_axle : float
        Distance from the centre of gravity to the front axle, a [m]; 0 < a < L.
    tyre_stiffness : float
        Tyre vertical stiffness c_t [N/m]; > 0.
    tyre_damping : float
        Tyre vertical damping d_t [Ns/m]; >= 0.
    front, rear : Axle
        Per-wheel spring stiffness [N/m] and damping [Ns/m] of each axle.
    """

    total_sprung_mass: float
    total_unsprung_mass: float
    wheelbase: float
    cog_to_front_axle: float
    tyre_stiffness: float
    tyre_damping: float
    front: Axle
    rear: Axle

    def __post_init__(self):
        for key, (unit, rule) in _VEHICLE_KEYS.items():
            object.__setattr__(self, key, _check_scalar(key, getattr(self, key), unit, rule))
        for side in ("front", "rear"):
            axle = getattr(self, side)
            if not isinstance(axle, Axle):
                raise SuspoptError(f"{side} must be an Axle, got {axle!r}")
            for key, (unit, rule) in _AXLE_KEYS.items():
                _check_scalar(f"{side}.{key}", getattr(axle, key), unit, rule)
        if not self.cog_to_front_axle < self.wheelbase:
            raise SuspoptError(
                f"cog_to_front_axle = {self.cog_to_front_axle!r} m is not inside the wheelbase; "
                f"it must satisfy 0 < cog_to_front_axle < wheelbase = {self.wheelbase!r} m")

    @property
    def cog_to_rear_axle(self) -> float:
        """Distance from the centre of gravity to the rear axle, b = L - a [m]."""
        return self.wheelbase - self.cog_to_front_axle

    def corner(self, axle: str = "front") -> QuarterCar:
        """Quarter-car parameters of one wheel of ``axle`` ("front" or "rear").

        The sprung mass split follows the report's code (Listing 1, l. 27 and 70):
        m_s,front = 0.5 (b/L) M_s and m_s,rear = 0.5 (a/L) M_s; m_u = M_u / 4.

        Raises
        ------
        SuspoptError
            If ``axle`` is not "front" or "rear".
        """
        if axle == "front":
            share, susp = self.cog_to_rear_axle / self.wheelbase, self.front
        elif axle == "rear":
            share, susp = self.cog_to_front_axle / self.wheelbase, self.rear
        else:
            raise SuspoptError(f"axle = {axle!r} is not allowed; use 'front' or 'rear'")
        return QuarterCar(
            sprung_mass=0.5 * share * self.total_sprung_mass,
            unsprung_mass=0.25 * self.total_unsprung_mass,
            spring_stiffness=susp.spring_stiffness,
            damping=susp.damping,
            tyre_stiffness=self.tyre_stiffness,
            tyre_damping=self.tyre_damping,
        )

    def replace(self, **changes) -> Vehicle:
        """Return a copy with some fields replaced (validated again)."""
        return dataclasses.replace(self, **changes)

    # ---- TOML ----------------------------------------------------------------
    @classmethod
    def from_dict(cls, data: dict, source: str = "vehicle") -> Vehicle:
        """Build from the parsed TOML mapping (the ``[vehicle]`` table's content or the
        whole document containing it).

        Raises
        ------
        SuspoptError
            On a missing, unknown or misspelt key, or a non-physical value.
        """
        if not isinstance(data, dict):
            raise SuspoptError(f"{source}: expected a table, got {type(data).__name__}")
        if "vehicle" in data:
            extra = sorted(set(data) - {"vehicle"})
            if extra:
                raise SuspoptError(f"{source}: unknown key {extra[0]!r}; the file must hold one "
                                   "[vehicle] table")
            data = data["vehicle"]
            if not isinstance(data, dict):
                raise SuspoptError(f"{source}: [vehicle] must be a table")
        allowed = set(_VEHICLE_KEYS) | {"front", "rear"}
        unknown = sorted(set(data) - allowed)
        if unknown:
            raise SuspoptError(f"{source}: unknown key vehicle.{unknown[0]!r}; allowed keys: "
                               f"{', '.join(sorted(allowed))}")
        missing = sorted(k for k in allowed - {"tyre_damping"} if k not in data)
        if missing:
            raise SuspoptError(f"{source}: missing key vehicle.{missing[0]}")
        axles = {}
        for side in ("front", "rear"):
            table = data[side]
            if not isinstance(table, dict):
                raise SuspoptError(f"{source}: vehicle.{side} must be a table with keys "
                                   "spring_stiffness, damping")
            unknown = sorted(set(table) - set(_AXLE_KEYS))
            if unknown:
                raise SuspoptError(f"{source}: unknown key vehicle.{side}.{unknown[0]!r}; "
                                   "allowed keys: damping, spring_stiffness")
            missing = sorted(set(_AXLE_KEYS) - set(table))
            if missing:
                raise SuspoptError(f"{source}: missing key vehicle.{side}.{missing[0]}")
            axles[side] = Axle(
                spring_stiffness=_check_scalar(f"vehicle.{side}.spring_stiffness",
                                               table["spring_stiffness"], "N/m", "positive"),
                damping=_check_scalar(f"vehicle.{side}.damping", table["damping"], "Ns/m",
                                      "nonnegative"))
        values = {k: _check_scalar(f"vehicle.{k}", data[k], u, r)
                  for k, (u, r) in _VEHICLE_KEYS.items() if k in data}
        values.setdefault("tyre_damping", 0.0)
        try:
            return cls(**values, **axles)
        except SuspoptError as exc:
            raise SuspoptError(f"{source}: vehicle.{exc}") from None

    @classmethod
    def from_toml(cls, path) -> Vehicle:
        """Read a vehicle file (keys as in the packaged ``reference_car.toml``).

        Raises
        ------
        SuspoptError
            If the file is missing or unreadable, is malformed TOML (the message
            gives the line), or holds an unknown key or a non-physical value.
        """
        return cls.from_dict(_read_toml(path), source=str(path))

    def to_dict(self) -> dict:
        """The TOML mapping (``{"vehicle": {...}}``) that :meth:`from_dict` reads back."""
        body = {k: getattr(self, k) for k in _VEHICLE_KEYS}
        body["front"] = dataclasses.asdict(self.front)
        body["rear"] = dataclasses.asdict(self.rear)
        return {"vehicle": body}

    def to_toml(self) -> str:
        """The vehicle as TOML text in the format :meth:`from_toml` reads."""
        v = self.to_dict()["vehicle"]
        lines = ["[vehicle]"]
        lines += [f"{k} = {float(v[k])!r}" for k in _VEHICLE_KEYS]
        for side in ("front", "rear"):
            lines += ["", f"[vehicle.{side}]"]
            lines += [f"{k} = {float(v[side][k])!r}" for k in _AXLE_KEYS]
        return "\n".join(lines) + "\n"


def _read_toml(path) -> dict:
    """Read a TOML file, turning every failure into a one-line :class:`SuspoptError`."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SuspoptError(f"file {str(p)!r} does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SuspoptError(f"file {str(p)!r} cannot be read: {exc}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SuspoptError(f"{p}: malformed TOML: {exc}") from None


def _read_packaged_toml(name: str) -> dict:
    return tomllib.loads(resources.files("suspopt.data").joinpath(name).read_text("utf-8"))


def reference_car() -> Vehicle:
    """The reference report's car (MMF062 Design Task 3; data/reference_car.toml).

    Returns
    -------
    Vehicle
        M_s = 1675 kg, M_u = 185 kg, L = 2.675 m, a = 0.4 L, c_t = 230 kN/m,
        front 30.8 kN/m / 4500 Ns/m, rear 29.9 kN/m / 3500 Ns/m per wheel.
    """
    return Vehicle.from_dict(_read_packaged_toml("reference_car.toml"),
                             source="reference_car.toml")
