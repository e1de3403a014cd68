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
from typing import Any

import numpy as np

from .._jax import is_tracer, jax, register_pytree
from ..errors import SuspoptError, check_nonnegative, check_positive
from ..files.toml import read_packaged_toml, read_toml
from ..units import NONNEGATIVE_FIELDS, QUARTER_CAR_UNITS
from .seat import Seat

__all__ = ["QuarterCar", "Vehicle", "Axle", "reference_car", "GRAVITY", "QUARTER_CAR_RANGES",
           "VEHICLE_RANGES", "HALF_CAR_DATA_RANGES", "check_range", "frozen_param",
           "DYNAMIC_INDEX_RANGE", "SEAT_POSITION_SLACK", "check_dynamic_index",
           "register_vehicle_model"]

#: Standard gravity used by the reference report [m/s^2].
GRAVITY = 9.81
#: Name -> builder(vehicle, ...) of a Vehicle's models (each model module registers its own).
_BUILDERS: dict = {}


def register_vehicle_model(name: str, builder) -> None:
    """Let ``Vehicle.<name>(...)`` build a model: ``builder(vehicle, ...)``."""
    _BUILDERS[name] = builder


_QC_FIELDS = ("sprung_mass", "unsprung_mass", "spring_stiffness", "damping",
              "tyre_stiffness", "tyre_damping")

#: Admissible range [lo, hi] of each QuarterCar field (units as QUARTER_CAR_UNITS).
#: Physical bounds, wide enough for anything from a small robot's wheel to the corner
#: of a heavy truck (a passenger car: m_s ~ 250-600 kg, m_u ~ 25-60 kg, c_s ~ 15-60 kN/m,
#: d_s ~ 1-10 kNs/m, c_t ~ 150-300 kN/m, d_t ~ 0-1 kNs/m; a 40 t truck's corner carries
#: ~ 10 t on springs of ~ 1 MN/m, dampers of ~ 50 kNs/m, tyres of ~ 1-4 MN/m).  Inside
#: the box the modes are positive and finite (checked at every corner of the box,
#: tests/test_vehicle_ranges.py); far outside it (1e+-30, >= 1e150) the eigenvalues and
#: mean squares lose all their digits or overflow.
QUARTER_CAR_RANGES = {
    "sprung_mass": (1.0, 1e5),
    "unsprung_mass": (0.1, 1e4),
    "spring_stiffness": (10.0, 1e8),
    "damping": (0.0, 1e6),
    "tyre_stiffness": (100.0, 1e9),
    "tyre_damping": (0.0, 1e5),
}

#: Admissible range [lo, hi] of each whole-vehicle quantity [kg, m, N/m, Ns/m] (the
#: corner ranges of QUARTER_CAR_RANGES for four corners; wheelbase from a toy car's 0.1 m
#: to an articulated truck's 30 m).
VEHICLE_RANGES = {
    "total_sprung_mass": (4.0, 4e5),
    "total_unsprung_mass": (0.4, 4e4),
    "wheelbase": (0.1, 30.0),
    "cog_to_front_axle": (0.0, 30.0),
    "tyre_stiffness": QUARTER_CAR_RANGES["tyre_stiffness"],
    "tyre_damping": QUARTER_CAR_RANGES["tyre_damping"],
    "spring_stiffness": QUARTER_CAR_RANGES["spring_stiffness"],
    "damping": QUARTER_CAR_RANGES["damping"],
}

#: Admissible range [lo, hi] of the optional half-car data of a vehicle [kg m^2, kg, N/m,
#: Ns/m]: the whole body's pitch inertia and the seat (the ranges
#: :class:`suspopt.models.half_car.HalfCar` checks; tests/test_half_car_files.py).
HALF_CAR_DATA_RANGES = {
    "pitch_inertia": (1e-3, 1e8),
    "seat.mass": (0.1, 1e4),
    "seat.stiffness": (1.0, 1e9),
    "seat.damping": (0.0, 1e7),
    "seat.height": (-3.0, 3.0),
    "roll_inertia": (1e-3, 1e8), "front_track": (0.5, 3.0), "rear_track": (0.5, 3.0),
    "front_anti_roll_stiffness": (0.0, 1e8), "rear_anti_roll_stiffness": (0.0, 1e8),
}
#: Why seat.height is in [-3, 3] m (the seat surface above the body's pitch axis, through
#: the centre of gravity): a passenger car's centre of gravity is 0.45-0.6 m above the
#: ground and its seat cushion 0.3-0.7 m (Gillespie 1992, ch. 1 and 5), so |h| < 0.3 m; a
#: truck's or bus's driver sits up to about 1.5 m above it and even a mining truck's cab
#: is within 3 m.  A value beyond is a unit slip (600 mm typed as 600 m gives
#: seat_accel_x 1000 times too large; issue 16, section 5.4).
SEAT_HEIGHT_NOTE = "in metres above the pitch axis: 600 mm is 0.6"

#: Admissible dynamic index I / (M a b) [-] of the body's pitch inertia.  Passenger cars
#: have 0.8-1.2 (Gillespie 1992, ch. 5; Wong, Theory of Ground Vehicles, ch. 7).  With the
#: radius of gyration r (I = M r^2) it is r^2 / (a b): a uniform body exactly as long as
#: the wheelbase and centred on it has 1/3, one concentrated in the middle 87 % of the
#: wheelbase 1/4; a body 1.5 wheelbases long whose centre of gravity lies 6 % of the
#: wheelbase behind the front axle 3.3.  Outside [0.25, 4] the value is a slip of units
#: (a pitch inertia of 1e-3 kg m^2 puts the pitch mode at MHz; issue 16, section 5.4).
DYNAMIC_INDEX_RANGE = (0.25, 4.0)

#: Relative slack [-] (of the wheelbase) with which a seat counts as between the axles:
#: a seat typed at the rear axle, position = -(L - a), may differ from b = L - a by the
#: rounding of the subtraction.
SEAT_POSITION_SLACK = 1e-9


def _show(value) -> str:
    """A value for a message: a plain number, or an array's shape and range (never a repr)."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0:
        return repr(float(arr))
    return f"array of shape {arr.shape} (min {float(arr.min())!r}, max {float(arr.max())!r})"


def check_dynamic_index(pitch_inertia, sprung_mass, a, b, name: str = "pitch_inertia") -> None:
    """Raise :class:`SuspoptError` unless I / (M a b) lies in :data:`DYNAMIC_INDEX_RANGE`.

    Parameters
    ----------
    pitch_inertia, sprung_mass, a, b : float or array_like
        I [kg m^2], M [kg], a and b [m] (concrete, positive; arrays broadcast).
    name : str
        The pitch inertia's field, for the message.
    """
    mab = np.asarray(sprung_mass, dtype=np.float64) * np.asarray(a) * np.asarray(b)
    index = np.asarray(pitch_inertia, dtype=np.float64) / mab
    lo, hi = DYNAMIC_INDEX_RANGE
    bad = (index < lo) | (index > hi)
    if np.any(bad):
        k = np.unravel_index(int(np.argmax(bad)), bad.shape) if bad.ndim else ()
        one = float(np.broadcast_to(np.asarray(pitch_inertia, dtype=np.float64),
                                    bad.shape)[k])
        raise SuspoptError(
            f"{name} = {one!r} kg m^2 is a dynamic index I / (M a b) = {float(index[k]):.4g} "
            f"(M a b = {float(np.broadcast_to(mab, bad.shape)[k]):.6g} kg m^2), outside the "
            f"plausible range [{lo:g}, {hi:g}] (passenger cars 0.8-1.2; dynamic index 1 is "
            f"I = M a b); give I_yy [kg m^2] of the whole body")


def check_range(name: str, value, lo: float, hi: float, unit: str = "",
                note: str = "") -> None:
    """Raise :class:`SuspoptError` unless every element of ``value`` lies in [lo, hi].

    Parameters
    ----------
    name : str
        The field, for the message.
    value : float or array_like
        Finite numbers (check finiteness first).
    lo, hi : float
        The admissible range (inclusive).
    unit : str
        Unit for the message, e.g. ``"kg"``.
    note : str
        A hint appended to the message (e.g. the unit a value must be typed in).
    """
    arr = np.asarray(value, dtype=np.float64)
    if arr.size and (np.any(arr < lo) or np.any(arr > hi)):
        u = f" {unit}" if unit else ""
        hint = f" ({note})" if note else ""
        raise SuspoptError(f"{name} = {_show(arr)} is outside the physical range [{lo:g}, "
                           f"{hi:g}]{u}{hint}; values beyond it make the model's numbers "
                           "meaningless")


def _frozen(arr: np.ndarray) -> bool:
    """True when no writeable array can reach ``arr``'s memory (it and its bases read-only)."""
    x = arr
    while isinstance(x, np.ndarray):
        if x.flags.writeable:
            return False
        x = x.base
    return x is None


def frozen_param(value, keep=()):
    """A model's field as it is stored: the caller's array can no longer change it.

    JAX arrays (immutable) and tracers (inside jit/grad/vmap) pass through
    untouched, as do the values in ``keep`` (e.g. None); anything else becomes
    float64 numpy: a 0-d value a ``np.float64`` scalar, an array a read-only
    float64 array, copied unless it is already read-only all the way down (an
    earlier frozen field or a broadcast view of one), so a later write into the
    caller's array cannot change the model (issue 16, section 3.7).  A value that
    is not numeric is returned as it is (validation reports it).
    """
    if any(value is k for k in keep) or isinstance(value, jax.Array) or is_tracer(value):
        return value
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):
        return value  # validation reports it
    if arr.ndim == 0:
        return np.float64(arr)
    if not _frozen(arr):
        arr = arr.copy()
        arr.flags.writeable = False
    return arr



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
    object is built from concrete numbers (not inside ``jax.jit``/``jax.grad``):
    finite, of the sign stated, and inside the physical range of
    :data:`QUARTER_CAR_RANGES` (e.g. 1 kg <= m_s <= 1e5 kg).
    """

    sprung_mass: Any
    unsprung_mass: Any
    spring_stiffness: Any
    damping: Any
    tyre_stiffness: Any
    tyre_damping: Any = 0.0

    def __post_init__(self):
        concrete = []
        for name in _QC_FIELDS:
            value = frozen_param(getattr(self, name))
            object.__setattr__(self, name, value)
            if is_tracer(value):
                continue
            concrete.append((name, value))
            unit = f" [{QUARTER_CAR_UNITS[name]}]"
            if name in NONNEGATIVE_FIELDS:
                check_nonnegative(name, value, unit)
            else:
                check_positive(name, value, unit)
        for name, value in concrete:  # every sign first, then the physical ranges
            check_range(name, value, *QUARTER_CAR_RANGES[name], QUARTER_CAR_UNITS[name])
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
_SEAT_KEYS = {"mass": ("kg", "positive"), "stiffness": ("N/m", "positive"),
              "damping": ("Ns/m", "nonnegative"), "position": ("m", "finite"),
              "height": ("m", "finite"), "lateral_position": ("m", "finite")}
#: Optional whole-vehicle keys of the half car (pitch_inertia) and the full car (the rest).
_MODEL_KEYS = {"pitch_inertia": ("kg m^2", "positive"), "roll_inertia": ("kg m^2", "positive"),
               "front_track": ("m", "positive"), "rear_track": ("m", "positive"),
               "front_anti_roll_stiffness": ("N m/rad", "nonnegative"),
               "rear_anti_roll_stiffness": ("N m/rad", "nonnegative")}


def _short(value, limit: int = 60) -> str:
    """repr of a value, cut to ``limit`` characters (a 200k-element list stays one short line)."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 5] + " ...]"


def _check_scalar(field: str, value, unit: str, rule: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise SuspoptError(f"{field} = {_short(value)} is not a number; a finite real [{unit}] "
                           "is required")
    try:
        v = float(value)
    except OverflowError:  # an integer beyond float range
        v = math.inf
    if not math.isfinite(v):
        raise SuspoptError(f"{field} = {_short(v)} is not finite; a finite real [{unit}] is "
                           "required")
    if rule == "positive" and v <= 0:
        raise SuspoptError(f"{field} = {v!r} is not allowed; it must be > 0 [{unit}]")
    if rule == "nonnegative" and v < 0:
        raise SuspoptError(f"{field} = {v!r} is not allowed; it must be >= 0 [{unit}]")
    return v


def _check_value(field: str, value, unit: str, rule: str) -> float:
    """A finite number of the right sign inside :data:`VEHICLE_RANGES`."""
    v = _check_scalar(field, value, unit, rule)
    check_range(field, v, *VEHICLE_RANGES[field.rsplit(".", 1)[-1]], unit)
    return v


@dataclasses.dataclass(frozen=True)
class Vehicle:
    """A two-axle car as the reference report describes it [SI].

    Every value must lie in its physical range (:data:`VEHICLE_RANGES`).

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
    pitch_inertia : float or None
        The whole body's pitch moment of inertia I_yy [kg m^2], > 0, for the
        half car (:meth:`half_car`), with a dynamic index I / (M_s a b) inside
        :data:`DYNAMIC_INDEX_RANGE` (0.25-4); None: dynamic index 1 (I = M_s a b), in
        which the half car splits exactly into the two :meth:`corner` quarter
        cars.  Quarter-car results never use it.
    seat : Seat or None
        The driver's seat for the half car (:class:`suspopt.models.seat.Seat`; its
        position between the axles, -b <= position <= a), or None.

    Notes
    -----
    In a vehicle file the half-car data are an optional ``pitch_inertia`` key
    of ``[vehicle]`` and an optional ``[vehicle.seat]`` table (keys ``mass``
    [kg], ``stiffness`` [N/m] (left out: a rigid seat), ``damping`` [Ns/m],
    ``position``, ``height``, ``lateral_position`` [m]; :data:`HALF_CAR_DATA_RANGES`); the
    full car's (:meth:`full_car`) optional keys ``roll_inertia`` [kg m^2], ``front_track``,
    ``rear_track`` [m], ``front_anti_roll_stiffness``, ``rear_anti_roll_stiffness`` [N m/rad].
    """

    total_sprung_mass: float
    total_unsprung_mass: float
    wheelbase: float
    cog_to_front_axle: float
    tyre_stiffness: float
    tyre_damping: float
    front: Axle
    rear: Axle
    pitch_inertia: float | None = None
    seat: Seat | None = None
    roll_inertia: float | None = None
    front_track: float | None = None
    rear_track: float | None = None
    front_anti_roll_stiffness: float | None = None
    rear_anti_roll_stiffness: float | None = None

    def __post_init__(self):
        fields = [(key, getattr(self, key), unit, rule)
                  for key, (unit, rule) in _VEHICLE_KEYS.items()]
        for side in ("front", "rear"):
            axle = getattr(self, side)
            if not isinstance(axle, Axle):
                raise SuspoptError(f"{side} must be an Axle, got {_short(axle)}")
            fields += [(f"{side}.{key}", getattr(axle, key), unit, rule)
                       for key, (unit, rule) in _AXLE_KEYS.items()]
        for check in (_check_scalar, _check_value):  # every sign first, then the ranges
            for key, value, unit, rule in fields:
                v = check(key, value, unit, rule)
                if key in _VEHICLE_KEYS:
                    object.__setattr__(self, key, v)
        if not self.cog_to_front_axle < self.wheelbase:
            raise SuspoptError(
                f"cog_to_front_axle = {self.cog_to_front_axle!r} m is not inside the wheelbase; "
                f"it must satisfy 0 < cog_to_front_axle < wheelbase = {self.wheelbase!r} m")
        for side in ("front", "rear"):  # each corner's share must itself be physical
            try:
                self.corner(side)
            except SuspoptError as exc:
                raise SuspoptError(f"cog_to_front_axle = {self.cog_to_front_axle!r} m (with the "
                                   f"masses and the wheelbase) is not allowed: {exc}") from None
        self._check_half_car_data()

    def _check_half_car_data(self) -> None:
        """pitch_inertia and the seat: of the right sign, in range, the seat between the axles."""
        a, b = self.cog_to_front_axle, self.cog_to_rear_axle
        for key, (unit, rule) in _MODEL_KEYS.items():  # the full car's too
            if getattr(self, key) is not None:
                v = _check_scalar(key, getattr(self, key), unit, rule)
                check_range(key, v, *HALF_CAR_DATA_RANGES[key], unit)
                object.__setattr__(self, key, v)
        if self.pitch_inertia is not None:
            check_dynamic_index(self.pitch_inertia, self.total_sprung_mass, a, b)
        seat = self.seat
        if seat is None:
            return
        if not isinstance(seat, Seat):
            raise SuspoptError(f"seat must be a Seat or None, got {_short(seat)}")
        for key in ("mass", "stiffness", "damping", "height"):
            value = getattr(seat, key)
            if value is not None:
                check_range(f"seat.{key}", value, *HALF_CAR_DATA_RANGES[f"seat.{key}"],
                            _SEAT_KEYS[key][0], SEAT_HEIGHT_NOTE if key == "height" else "")
        slack = SEAT_POSITION_SLACK * self.wheelbase
        if not -b - slack <= seat.position <= a + slack:
            raise SuspoptError(
                f"seat.position = {seat.position!r} m is not between the axles; it must satisfy "
                f"{-b:.12g} <= seat.position <= {a:.12g} m (forward of the centre of gravity: the "
                "rear axle at cog_to_front_axle - wheelbase, the front at cog_to_front_axle)")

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
            If ``axle`` is not "front" or "rear", or the corner's values leave
            :data:`QUARTER_CAR_RANGES` (a centre of gravity almost over one axle).
        """
        if axle == "front":
            share, susp = self.cog_to_rear_axle / self.wheelbase, self.front
        elif axle == "rear":
            share, susp = self.cog_to_front_axle / self.wheelbase, self.rear
        else:
            raise SuspoptError(f"axle = {_short(axle)} is not allowed; use 'front' or 'rear'")
        try:
            return QuarterCar(
                sprung_mass=0.5 * share * self.total_sprung_mass,
                unsprung_mass=0.25 * self.total_unsprung_mass,
                spring_stiffness=susp.spring_stiffness,
                damping=susp.damping,
                tyre_stiffness=self.tyre_stiffness,
                tyre_damping=self.tyre_damping,
            )
        except SuspoptError as exc:
            raise SuspoptError(f"the {axle} corner's {exc}") from None

    def replace(self, **changes) -> Vehicle:
        """Return a copy with some fields replaced (validated again)."""
        return dataclasses.replace(self, **changes)

    def half_car(self, pitch_inertia=None, seat: Seat | None = None):
        """The pitch-plane half car of this vehicle (:func:`suspopt.models.half_car.half_car`).

        Parameters
        ----------
        pitch_inertia : float, array or None
            I_yy [kg m^2]; None: the vehicle's own :attr:`pitch_inertia`, and if
            that is None too, dynamic index 1 (I = M_s a b: the half car splits
            exactly into :meth:`corner` "front" and "rear").
        seat : Seat or None
            The driver's seat; None: the vehicle's own :attr:`seat` (which may be None: no
            seat).  Without its seat: ``vehicle.replace(seat=None).half_car()``.
        """
        return _BUILDERS["half_car"](self, pitch_inertia, seat)  # None: the vehicle's own

    def full_car(self, *args, **kwargs):
        """The full car: :func:`suspopt.models.full_car.full_car` (its arguments) of self."""
        return _BUILDERS["full_car"](self, *args, **kwargs)

    @property
    def has_half_car_data(self) -> bool:
        """True when the vehicle states a pitch inertia or a seat (data only a half car uses)."""
        return self.pitch_inertia is not None or self.seat is not None

    # ---- TOML ----------------------------------------------------------------
    @classmethod
    def from_dict(cls, data: dict, source: str = "vehicle") -> Vehicle:
        """Build from the parsed TOML mapping (the ``[vehicle]`` table's content or the
        whole document containing it).

        Raises
        ------
        SuspoptError
            On a missing, unknown or misspelt key, or a non-physical value; every
            message starts with ``source`` (the file).
        """
        try:
            body = _vehicle_body(data)
            axles = {side: _axle(body, side) for side in ("front", "rear")}
            values = {k: _check_value(f"vehicle.{k}", body[k], u, r)
                      for k, (u, r) in _VEHICLE_KEYS.items() if k in body}
            for k, (unit, rule) in _MODEL_KEYS.items():
                if k in body:
                    values[k] = _check_scalar(f"vehicle.{k}", body[k], unit, rule)
            if "seat" in body:
                values["seat"] = _seat(body["seat"])
        except SuspoptError as exc:
            raise SuspoptError(f"{source}: {exc}") from None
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
            gives the line), or holds an unknown key or a non-physical value
            (every message names the file).
        """
        return cls.from_dict(read_toml(path), source=str(path))

    def to_dict(self) -> dict:
        """The TOML mapping (``{"vehicle": {...}}``) that :meth:`from_dict` reads back."""
        body = {k: getattr(self, k) for k in _VEHICLE_KEYS}
        body["front"] = dataclasses.asdict(self.front)
        body["rear"] = dataclasses.asdict(self.rear)
        body.update({k: getattr(self, k) for k in _MODEL_KEYS if getattr(self, k) is not None})
        if self.seat is not None:
            body["seat"] = {k: getattr(self.seat, k) for k in _SEAT_KEYS if getattr(self.seat, k)
                            is not None and (k != "lateral_position" or getattr(self.seat, k))}
        return {"vehicle": body}

    def to_toml(self) -> str:
        """The vehicle as TOML text in the format :meth:`from_toml` reads."""
        v = self.to_dict()["vehicle"]
        lines = ["[vehicle]"]
        lines += [f"{k} = {float(v[k])!r}" for k in (*_VEHICLE_KEYS, *_MODEL_KEYS) if k in v]
        for side in ("front", "rear"):
            lines += ["", f"[vehicle.{side}]"]
            lines += [f"{k} = {float(v[side][k])!r}" for k in _AXLE_KEYS]
        if "seat" in v:
            lines += ["", "[vehicle.seat]"]
            lines += [f"{k} = {float(x)!r}" for k, x in v["seat"].items()]
        return "\n".join(lines) + "\n"


def _vehicle_body(data) -> dict:
    """The ``[vehicle]`` table's content, its keys checked (messages without the file)."""
    if not isinstance(data, dict):
        raise SuspoptError(f"expected a table, got {type(data).__name__}")
    if "route" in data and "vehicle" not in data:
        raise SuspoptError("this looks like a route file (it holds a [route] table), not a "
                           "vehicle file; a vehicle file holds one [vehicle] table (keys as in "
                           "reference_car.toml)")
    if "vehicle" in data:
        extra = sorted(set(data) - {"vehicle"})
        if extra:
            raise SuspoptError(f"unknown key {extra[0]!r}; the file must hold one [vehicle] "
                               "table")
        data = data["vehicle"]
        if not isinstance(data, dict):
            raise SuspoptError("[vehicle] must be a table")
    optional = {"tyre_damping", "seat", *_MODEL_KEYS}
    allowed = set(_VEHICLE_KEYS) | {"front", "rear"} | optional
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise SuspoptError(f"unknown key vehicle.{unknown[0]!r}; allowed keys: "
                           f"{', '.join(sorted(allowed))}")
    missing = sorted(k for k in allowed - optional if k not in data)
    if missing:
        raise SuspoptError(f"missing key vehicle.{missing[0]}")
    return data


def _axle(body: dict, side: str) -> Axle:
    """One ``[vehicle.<side>]`` table as an :class:`Axle` (messages without the file)."""
    table = body[side]
    if not isinstance(table, dict):
        raise SuspoptError(f"vehicle.{side} must be a table with keys spring_stiffness, damping")
    unknown = sorted(set(table) - set(_AXLE_KEYS))
    if unknown:
        raise SuspoptError(f"unknown key vehicle.{side}.{unknown[0]!r}; allowed keys: damping, "
                           "spring_stiffness")
    missing = sorted(set(_AXLE_KEYS) - set(table))
    if missing:
        raise SuspoptError(f"missing key vehicle.{side}.{missing[0]}")
    return Axle(spring_stiffness=_check_value(f"vehicle.{side}.spring_stiffness",
                                              table["spring_stiffness"], "N/m", "positive"),
                damping=_check_value(f"vehicle.{side}.damping", table["damping"], "Ns/m",
                                     "nonnegative"))


def _seat(table) -> Seat:
    """The ``[vehicle.seat]`` table as a :class:`Seat` (messages without the file)."""
    if not isinstance(table, dict):
        raise SuspoptError("vehicle.seat must be a table with keys mass [kg] and, optionally, "
                           "stiffness [N/m], damping [Ns/m], position [m], height [m]")
    unknown = sorted(set(table) - set(_SEAT_KEYS))
    if unknown:
        raise SuspoptError(f"unknown key vehicle.seat.{unknown[0]!r}; allowed keys: "
                           f"{', '.join(sorted(_SEAT_KEYS))}")
    if "mass" not in table:
        raise SuspoptError("missing key vehicle.seat.mass (seat plus driver [kg])")
    values = {k: _check_scalar(f"vehicle.seat.{k}", table[k], unit, rule)
              for k, (unit, rule) in _SEAT_KEYS.items() if k in table}
    try:
        return Seat(**values)
    except SuspoptError as exc:
        raise SuspoptError(f"vehicle.{exc}") from None


def reference_car() -> Vehicle:
    """The reference report's car (MMF062 Design Task 3; data/reference_car.toml).

    Returns
    -------
    Vehicle
        M_s = 1675 kg, M_u = 185 kg, L = 2.675 m, a = 0.4 L, c_t = 230 kN/m,
        front 30.8 kN/m / 4500 Ns/m, rear 29.9 kN/m / 3500 Ns/m per wheel.
    """
    return Vehicle.from_dict(read_packaged_toml("reference_car.toml"),
                             source="reference_car.toml")
