"""Pitch-plane half car with wheelbase delay and an optional driver's seat.

Coordinates (issue 10's conventions): body heave z [m] and pitch theta [rad],
nose up positive; the body's vertical motion at x [m] forward of the centre of
gravity is z + x theta, the front axle at x = a, the rear at x = -b, wheelbase
L = a + b.  Body values are whole-car (``sprung_mass`` M, ``pitch_inertia``
I = I_yy); suspension, unsprung masses and tyres are per wheel, two wheels per
axle on one track (so an axle's spring is 2 x the wheel's), and tyre forces
are per wheel.  The rear wheels meet the front wheels' road tau = L / v later,
so every output is H(s) = H_front(s) + H_rear(s) exp(-s L / v).

Equations of motion per wheel (front; the rear with b for a and -theta), with
P = k + c s (suspension), T = k_t + c_t s (tyre), Q = m_u s^2 + T and
w = Q + P (Laplace domain; Gillespie, Fundamentals of Vehicle Dynamics, 1992,
ch. 5, "pitch and bounce"; Wong, Theory of Ground Vehicles, ch. 7)::

    w Z_u = T U + P (Z + a Theta)                              (each wheel)
    M s^2 Z = 2 P_f (Z_uf - Z - a Theta) + 2 P_r (Z_ur - Z + b Theta) + F_seat
    I s^2 Theta = 2 a P_f (Z_uf - ..) - 2 b P_r (Z_ur - ..) + p F_seat

A compliant seat (mass m, S = k_s + c_s s at x = p) adds F_seat = -e (Z + p Theta),
e = m s^2 S / D, D = m s^2 + S; a rigid seat e = m s^2 (a point mass on the
body).  Eliminating the wheels and the seat (Schur complement, then Cramer's
rule on the 2 x 2 body system) gives the characteristic polynomial, in the
frame of one axle ("own" at +a, the other at -b, seat at +p)::

    Phi = M I s^4 w_r D + s^2 [(M b^2 + I) 2P_rQ_r D + (M p^2 + I) e w_r] + (b + p)^2 2P_rQ_r e
    Psi = (M a^2 + I) s^2 w_r D + L^2 2P_rQ_r D + (a - p)^2 w_r e
    Delta = w_o Phi + 2 P_o Q_o Psi          (= det(M s^2 + C s + K) up to a constant)

and every response to the own axle's road, with X = (I - M a b) s^2 D + (p - a)(p + b) e::

    Z           2P_oT_o [I s^2 w_r D + b L 2P_rQ_r D + p (p - a) e w_r] / Delta
    Theta       2P_oT_o [a M s^2 w_r D + L 2P_rQ_r D + (a - p) e w_r] / Delta
    Z + a Theta 2P_oT_o Psi / Delta;        Z - b Theta   2P_oT_o w_r X / Delta
    travel_o    T_o Phi / Delta;            travel_r      -Q_r 2P_oT_o X / Delta
    tyre_o      T_o [(m_o s^2 + P_o) Phi + 2 m_o s^2 P_o Psi] / Delta
    tyre_r      -T_r P_r 2P_oT_o X / Delta
    Z_seat      S' 2P_oT_o [(I + M a p) s^2 w_r + L (b + p) 2P_rQ_r] / Delta

(S' = S for a compliant seat, 1 for a rigid one; D = 1, e = 0 without a seat).
The rear road's responses are the same in the rear axle's frame (a <-> b,
p -> -p, theta -> -theta).  Travel is z_u - body (compression positive) and the
tyre force T (z_road - z_u), as in :mod:`suspopt.models.quarter_car`.

Dynamic index 1 (I = M a b, the default of :func:`half_car`; Gillespie 1992
ch. 5 and Wong ch. 7 give 0.8-1.2 as typical of passenger cars, about 1 for
most modern cars): then X = 0 without a seat, the axles decouple and
Delta = L^2 Delta_front Delta_rear with the quarter-car corners of
:meth:`suspopt.models.vehicle.Vehicle.corner` (m_s = M b / (2L) and M a / (2L)); every
quarter-car result is the special case of this model (tests/test_half_car.py).

The coefficients of Delta and of each numerator are computed ONCE per design
by exact polynomial arithmetic on these factored forms (products and sums of
coefficient arrays: no interpolation, no matrix inverse), then evaluated at
s = j omega by Horner's rule in real arithmetic, for every frequency at once.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any

import numpy as np

from .._jax import is_tracer, jax, jnp
from ..errors import SuspoptError
from .half_car_dynamics import (
    HALF_CAR_DYNAMICS,
    HALF_CAR_EXPOSURE,
    HALF_CAR_FIELDS,
    HALF_CAR_OPTIMISE,
    HALF_CAR_OUTPUTS,
    HALF_CAR_UNITS,
    KIND_FIELDS,
    check_half_car_field,
    check_half_car_field_name,
    default_half_car_box,
    half_car_plan_facts,
)
from .linear import LinearModel, PlanFacts, Wheel
from .polynomial_ops import PolynomialOps
from .seat import Seat
from .vehicle import (
    SEAT_POSITION_SLACK,
    Vehicle,
    check_dynamic_index,
    frozen_param,
    register_vehicle_model,
)

__all__ = ["HalfCar", "half_car", "HALF_CAR_OUTPUTS", "HALF_CAR_UNITS", "Seat",
           "polynomial_coefficients", "check_half_car_output", "check_half_car",
           "default_half_car_box", "SWEEP_OUTPUTS"]

_FIELDS = tuple(HALF_CAR_UNITS)
_SEAT_FIELDS = ("seat_mass", "seat_stiffness", "seat_damping", "seat_position", "seat_height")
_SEAT_OUTPUTS = ("seat_accel_z", "seat_accel_x")
#: Outputs of a half-car sweep when none are named (the seat's are added for a car with one).
SWEEP_OUTPUTS = ("front_body_accel", "rear_body_accel", "front_tyre_force", "rear_tyre_force",
                 "front_travel", "rear_travel")


def _as_param(value):
    """JAX arrays, tracers and None as they are; anything else float64 numpy, read-only
    and no longer the caller's array (:func:`suspopt.models.vehicle.frozen_param`)."""
    return frozen_param(value, keep=(None,))


@dataclasses.dataclass(frozen=True)
class HalfCar(LinearModel):
    """Parameters of a pitch-plane half car [SI]; a pytree, every field may be an array.

    A :class:`~suspopt.models.linear.LinearModel` (its second-order dynamics in
    :mod:`suspopt.models.half_car_dynamics`) whose exact transfer polynomials are its
    registered fast path (:mod:`suspopt.models.half_car_modes` registers them for
    :mod:`suspopt.spectra.polynomial`).

    Parameters
    ----------
    sprung_mass : float or array
        Whole body's sprung mass M [kg]; > 0.
    pitch_inertia : float or array
        Whole body's pitch moment of inertia about the centre of gravity I_yy
        [kg m^2]; > 0, with a dynamic index I / (M a b) inside
        :data:`suspopt.models.vehicle.DYNAMIC_INDEX_RANGE` (0.25-4; I = M a b is 1).
    cog_to_front_axle, cog_to_rear_axle : float or array
        a and b [m], > 0; wheelbase L = a + b.
    front_unsprung_mass, rear_unsprung_mass : float or array
        Per wheel [kg]; > 0.
    front_spring_stiffness, rear_spring_stiffness : float or array
        Per wheel [N/m]; > 0.
    front_damping, rear_damping : float or array
        Per wheel [Ns/m]; >= 0.
    front_tyre_stiffness, rear_tyre_stiffness : float or array
        Per wheel [N/m]; > 0.
    front_tyre_damping, rear_tyre_damping : float or array
        Per wheel [Ns/m]; >= 0 (default 0).
    seat_mass : float, array or None
        Seat plus driver [kg], in addition to M; None: no seat (the seat
        outputs are then refused).
    seat_stiffness, seat_damping : float, array or None
        Seat spring [N/m] (None: a rigid seat) and damper [Ns/m] (0 if rigid).
    seat_position : float or array
        x of the seat [m] forward of the centre of gravity; -b <= x <= a.
    seat_height : float or array
        Height of the seat surface above the pitch axis [m], -3 ... 3 m
        (seat_accel_x = height * theta'').

    Notes
    -----
    Fields broadcast against each other; :attr:`shape` is the batch shape.
    The seat's kind (none, rigid, compliant) is the pytree's static structure:
    the leaves are the fields that are not None.  Values are validated when
    built from concrete numbers: finite, of the sign stated, inside the
    physical ranges (per-wheel fields as :data:`suspopt.models.vehicle.QUARTER_CAR_RANGES`),
    seat between the axles.  See the module docstring for the model.
    """

    sprung_mass: Any
    pitch_inertia: Any
    cog_to_front_axle: Any
    cog_to_rear_axle: Any
    front_unsprung_mass: Any
    rear_unsprung_mass: Any
    front_spring_stiffness: Any
    rear_spring_stiffness: Any
    front_damping: Any
    rear_damping: Any
    front_tyre_stiffness: Any
    rear_tyre_stiffness: Any
    front_tyre_damping: Any = 0.0
    rear_tyre_damping: Any = 0.0
    seat_mass: Any = None
    seat_stiffness: Any = None
    seat_damping: Any = 0.0
    seat_position: Any = 0.0
    seat_height: Any = 0.0

    def __post_init__(self):
        for name in _FIELDS:
            object.__setattr__(self, name, _as_param(getattr(self, name)))
        for name in _FIELDS:
            if getattr(self, name) is None and name not in ("seat_mass", "seat_stiffness"):
                raise SuspoptError(f"{name} is None; a finite real [{HALF_CAR_UNITS[name]}] "
                                   "is required")
        concrete = [n for n in _FIELDS if getattr(self, n) is not None
                    and not is_tracer(getattr(self, n))]
        for name in concrete:
            check_half_car_field(name, getattr(self, name))
        self._check_seat(concrete)
        try:
            self.shape  # noqa: B018 - validates that the fields broadcast
        except ValueError:
            shapes = {n: np.shape(getattr(self, n)) for n in self.present_fields()}
            raise SuspoptError(f"HalfCar fields do not broadcast together: shapes {shapes}"
                               ) from None
        need = ("pitch_inertia", "sprung_mass", "cog_to_front_axle", "cog_to_rear_axle")
        if all(n in concrete for n in need):
            check_dynamic_index(*(getattr(self, n) for n in need))

    def _check_seat(self, concrete) -> None:
        """The seat's fields agree with its kind and it sits between the axles."""
        if self.seat_mass is None:
            extra = [n for n in _SEAT_FIELDS[1:] if n in concrete and
                     (getattr(self, n) is None or np.any(np.asarray(getattr(self, n)) != 0))]
            if self.seat_stiffness is not None or extra:
                name = "seat_stiffness" if self.seat_stiffness is not None else extra[0]
                raise SuspoptError(f"{name} is given but seat_mass is None (no seat); give "
                                   "seat_mass [kg] for a seat, or leave the seat fields out")
            return
        if (self.seat_stiffness is None and "seat_damping" in concrete
                and np.any(np.asarray(self.seat_damping) != 0)):
            raise SuspoptError("seat_damping must be 0 for a rigid seat (seat_stiffness None); "
                               "give seat_stiffness [N/m] for a seat with a damper")
        need = ("seat_position", "cog_to_front_axle", "cog_to_rear_axle")
        if all(n in concrete for n in need):
            x = np.asarray(self.seat_position)
            a, b = np.asarray(self.cog_to_front_axle), np.asarray(self.cog_to_rear_axle)
            slack = SEAT_POSITION_SLACK * (a + b)  # a seat typed at an axle: rounding of b
            if np.any(x > a + slack) or np.any(x < -b - slack):
                raise SuspoptError(
                    f"seat_position = {_describe(x)} m is not between the axles; it must "
                    f"satisfy -cog_to_rear_axle <= seat_position <= cog_to_front_axle "
                    f"(here {_describe(-b)} .. {_describe(a)} m)")

    # ---- structure --------------------------------------------------------------
    @property
    def seat_kind(self) -> str:
        """"none", "rigid" or "compliant" (static: part of the pytree structure)."""
        if self.seat_mass is None:
            return "none"
        return "rigid" if self.seat_stiffness is None else "compliant"

    def present_fields(self) -> tuple[str, ...]:
        """Names of the fields that are not None (the pytree's leaves, in order)."""
        return tuple(n for n in _FIELDS if getattr(self, n) is not None)

    @property
    def shape(self) -> tuple[int, ...]:
        """Broadcast batch shape of all fields."""
        return tuple(np.broadcast_shapes(*(np.shape(getattr(self, n))
                                           for n in self.present_fields())))

    @property
    def field_units(self) -> dict[str, str]:
        """Field name -> unit of every HalfCar field (:data:`HALF_CAR_UNITS`; what a sweep
        may vary)."""
        return {n: HALF_CAR_UNITS[n] for n in _FIELDS}

    @property
    def sweep_outputs(self) -> tuple[str, ...]:
        """The outputs a sweep reports when none are named: per axle body acceleration,
        tyre force and travel (:data:`SWEEP_OUTPUTS`), and the seat's with a seat."""
        return SWEEP_OUTPUTS + (_SEAT_OUTPUTS if self.seat_kind != "none" else ())

    @property
    def wheelbase(self):
        """L = a + b [m]."""
        return self.cog_to_front_axle + self.cog_to_rear_axle

    @property
    def dynamic_index(self):
        """I / (M a b) [-]: 1 splits the half car into two quarter cars (Gillespie 1992 ch. 5)."""
        return self.pitch_inertia / (self.sprung_mass * self.cog_to_front_axle
                                     * self.cog_to_rear_axle)

    @property
    def seat(self) -> Seat | None:
        """The seat as a :class:`Seat` (one design only), or None without a seat."""
        if self.seat_mass is None:
            return None
        k = self.seat_stiffness
        return Seat(mass=self.seat_mass, stiffness=None if k is None else k,
                    damping=self.seat_damping, position=self.seat_position,
                    height=self.seat_height)

    def replace(self, **changes) -> HalfCar:
        """Return a copy with some fields replaced (arrays make a batch; validated again).

        Raises
        ------
        SuspoptError
            If a name is not a HalfCar field.
        """
        unknown = sorted(set(changes) - set(_FIELDS))
        if unknown:
            raise SuspoptError(f"unknown HalfCar field {unknown[0]!r}; allowed: "
                               f"{', '.join(_FIELDS)}")
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict[str, Any]:
        """Fields as a plain dict (None for an absent seat's fields)."""
        return {n: getattr(self, n) for n in _FIELDS}

    @staticmethod
    def field_names() -> tuple[str, ...]:
        """Names of all HalfCar fields, in order."""
        return _FIELDS

    # ---- the LinearModel contract (the generic path; the closed forms are registered) -----
    @property
    def _dynamics(self):
        return HALF_CAR_DYNAMICS[self.seat_kind]

    @property
    def _fields(self) -> dict:
        return {k: HALF_CAR_FIELDS[k] for k in KIND_FIELDS[self.seat_kind]}

    @property
    def _values(self) -> dict:
        return {k: getattr(self, k) for k in KIND_FIELDS[self.seat_kind]}

    @property
    def _exposure(self) -> dict:
        return HALF_CAR_EXPOSURE[self.seat_kind]

    @property
    def _name(self) -> str:
        return "HalfCar"

    @property
    def _wheels(self) -> tuple[Wheel, ...]:
        """Front wheel at x = a, rear at -b: one geometry (the closed forms take a batch).

        Traced (inside a compiled kernel) only the number of wheels is read: the delays
        come from the concrete car before tracing (:func:`suspopt.spectra.modal.delays`).
        """
        if is_tracer(self.cog_to_front_axle) or is_tracer(self.cog_to_rear_axle):
            return (Wheel(0.0), Wheel(0.0))
        a, b = (_one_position(n, getattr(self, n)) for n in ("cog_to_front_axle",
                                                             "cog_to_rear_axle"))
        return (Wheel(a), Wheel(-b))

    def check_output(self, name) -> str:
        """``name`` if this car has that output (:func:`check_half_car_output`)."""
        return check_half_car_output(self, name)

    def plan_facts(self) -> PlanFacts:
        """Exposure at the seat, or at the front body without one; a codesign designs the
        axles' springs and dampers (:func:`~.half_car_dynamics.half_car_plan_facts`)."""
        return PlanFacts(**half_car_plan_facts(self, self.seat_kind))

    def check_field(self, name) -> str:
        """``name`` if this car has that field (a seat's need that seat)."""
        return check_half_car_field_name(name, self.seat_kind)

    def known_fields(self) -> tuple[str, ...]:
        return _FIELDS

    def known_outputs(self) -> dict[str, str]:
        return dict(HALF_CAR_OUTPUTS)

    def geometry_fields(self) -> tuple[str, ...]:
        """The axle positions a, b: they move the wheels (the wheelbase delay)."""
        return ("cog_to_front_axle", "cog_to_rear_axle")

    def wheel_positions(self) -> np.ndarray:
        """x [m] of the front and rear wheel per design: (a, -b), numpy ``shape + (2,)``."""
        a = np.broadcast_to(np.asarray(self.cog_to_front_axle, dtype=np.float64), self.shape)
        b = np.broadcast_to(np.asarray(self.cog_to_rear_axle, dtype=np.float64), self.shape)
        return np.stack([a, -b], axis=-1)

    def optimise_defaults(self) -> dict:
        """:data:`~suspopt.models.half_car_dynamics.HALF_CAR_OPTIMISE` (the seat's outputs
        shown for a car with a seat)."""
        return {**HALF_CAR_OPTIMISE, "shown": HALF_CAR_OPTIMISE["shown"][self.seat_kind]}


def _one_position(name: str, value) -> float:
    """a or b as one number (the generic path's wheel positions and delays)."""
    arr = None if is_tracer(value) else np.asarray(value, dtype=np.float64)
    if arr is None or arr.size == 0 or not np.all(arr == arr.reshape(-1)[0]):
        raise SuspoptError(f"{name} = {_describe(value) if arr is not None else 'traced'}: "
                           "one number [m] is required for the generic (modal) path of a "
                           "HalfCar; a geometry batch goes through its closed forms")
    return float(arr.reshape(-1)[0])


def _describe(x) -> str:
    arr = np.asarray(x, dtype=float)
    if arr.ndim == 0:
        return repr(float(arr))
    return f"array of shape {arr.shape} (min {float(arr.min())!r}, max {float(arr.max())!r})"


def _flatten(hc):
    names = hc.present_fields()
    return tuple(getattr(hc, n) for n in names), names


def _unflatten(names, children):
    obj = object.__new__(HalfCar)
    values = dict(zip(names, children, strict=True))
    for n in _FIELDS:
        object.__setattr__(obj, n, values.get(n))
    return obj


jax.tree_util.register_pytree_node(HalfCar, _flatten, _unflatten)


def half_car(vehicle: Vehicle, pitch_inertia=None, seat: Seat | None = None) -> HalfCar:
    """The half car of a :class:`~suspopt.models.vehicle.Vehicle` (the report's car data).

    Parameters
    ----------
    vehicle : Vehicle
        Whole-car masses, wheelbase, centre of gravity, per-wheel axles and tyres.
    pitch_inertia : float, array or None
        I_yy [kg m^2]; None: the vehicle's own (``vehicle.pitch_inertia``, from its
        file) or, when it states none, dynamic index 1, I = M_s a b, with which the half
        car splits exactly into ``vehicle.corner("front")`` and
        ``vehicle.corner("rear")`` (each corner carries m_s = M_s b / (2L) and
        M_s a / (2L)).  Typical passenger cars: dynamic index 0.8-1.2
        (Gillespie 1992, ch. 5; Wong, Theory of Ground Vehicles, ch. 7).
    seat : Seat or None
        The driver's seat (see :mod:`suspopt.models.seat` for typical values); None: the
        vehicle's own (``vehicle.seat``), or no seat when it states none.

    Returns
    -------
    HalfCar
        Unsprung mass M_u / 4 per wheel, the vehicle's tyre on every wheel.
    """
    if not isinstance(vehicle, Vehicle):
        raise SuspoptError(f"vehicle must be a Vehicle, got {type(vehicle).__name__}")
    a, b = vehicle.cog_to_front_axle, vehicle.cog_to_rear_axle
    m = vehicle.total_sprung_mass
    pitch_inertia = vehicle.pitch_inertia if pitch_inertia is None else pitch_inertia
    seat = vehicle.seat if seat is None else seat
    inertia = m * a * b if pitch_inertia is None else pitch_inertia
    seat_fields = {}
    if seat is not None:
        if not isinstance(seat, Seat):
            raise SuspoptError(f"seat must be a Seat or None, got {type(seat).__name__}")
        if seat.lateral_position != 0.0:
            raise SuspoptError(f"seat.lateral_position = {seat.lateral_position!r} m: a half "
                               "car has no roll, so a seat off the centreline is not allowed "
                               "(0 only); use the full car (vehicle.full_car) for it, or a "
                               "seat with lateral_position = 0")
        seat_fields = {"seat_mass": seat.mass, "seat_stiffness": seat.stiffness,
                       "seat_damping": seat.damping, "seat_position": seat.position,
                       "seat_height": seat.height}
    mu = 0.25 * vehicle.total_unsprung_mass
    return HalfCar(
        sprung_mass=m, pitch_inertia=inertia, cog_to_front_axle=a, cog_to_rear_axle=b,
        front_unsprung_mass=mu, rear_unsprung_mass=mu,
        front_spring_stiffness=vehicle.front.spring_stiffness,
        rear_spring_stiffness=vehicle.rear.spring_stiffness,
        front_damping=vehicle.front.damping, rear_damping=vehicle.rear.damping,
        front_tyre_stiffness=vehicle.tyre_stiffness, rear_tyre_stiffness=vehicle.tyre_stiffness,
        front_tyre_damping=vehicle.tyre_damping, rear_tyre_damping=vehicle.tyre_damping,
        **seat_fields)


def check_half_car_output(hc: HalfCar, output: str) -> str:
    """Return ``output`` if ``hc`` has it, else raise :class:`SuspoptError` naming it."""
    if not isinstance(output, str) or output not in HALF_CAR_OUTPUTS:
        raise SuspoptError(f"output = {output!r} is not known; allowed: "
                           f"{', '.join(HALF_CAR_OUTPUTS)}")
    if output in _SEAT_OUTPUTS and hc.seat_kind == "none":
        raise SuspoptError(f"output = {output!r} needs a seat, but this HalfCar has none "
                           "(seat_mass is None); give seat_mass, or use front_body_accel "
                           "/ rear_body_accel")
    return output


def check_half_car(hc) -> HalfCar:
    """Return ``hc`` if it is a :class:`HalfCar`, else raise :class:`SuspoptError`."""
    if not isinstance(hc, HalfCar):
        raise SuspoptError(f"hc must be a HalfCar, got {type(hc).__name__}")
    return hc


def _axle(hc: HalfCar, side: str, P: PolynomialOps) -> dict:
    """Per-wheel polynomials of one axle: P, T, Q = m_u s^2 + T, w = Q + P, m_u."""
    g = functools.partial(getattr, hc)
    m_u, k, c = g(f"{side}_unsprung_mass"), g(f"{side}_spring_stiffness"), g(f"{side}_damping")
    kt, ct = g(f"{side}_tyre_stiffness"), g(f"{side}_tyre_damping")
    return {"P": P.const(k, c), "T": P.const(kt, ct), "Q": P.const(kt, ct, m_u),
            "w": P.const(k + kt, c + ct, m_u), "m": P.const(m_u)}


def _seat_polys(hc: HalfCar, P: PolynomialOps) -> dict:
    """e (seat impedance times D), D and S' of the module docstring, by seat kind."""
    kind = hc.seat_kind
    if kind == "none":
        return {"e": P.const(0.0), "D": P.const(1.0), "S": P.const(1.0)}
    m = hc.seat_mass
    if kind == "rigid":
        return {"e": P.const(0.0, 0.0, m), "D": P.const(1.0), "S": P.const(1.0)}
    S = P.const(hc.seat_stiffness, hc.seat_damping)
    return {"e": P.s2(P.scale(m, S)), "D": P.const(hc.seat_stiffness, hc.seat_damping, m),
            "S": S}


def _frame(hc: HalfCar, P: PolynomialOps, own: str, other: str, a, b, p) -> dict:
    """Numerators of the responses to the ``own`` axle's road, in its frame (docstring)."""
    o, r, st = _axle(hc, own, P), _axle(hc, other, P), _seat_polys(hc, P)
    M, inertia, L = hc.sprung_mass, hc.pitch_inertia, a + b
    mul, add, scale, s2 = P.mul, P.add, P.scale, P.s2
    e, D = st["e"], st["D"]
    wr, wD = r["w"], mul(r["w"], D)
    pq = scale(2.0, mul(r["P"], r["Q"]))
    pqD, ew = mul(pq, D), mul(e, wr)
    phi = add(s2(s2(scale(M * inertia, wD))),
              s2(add(scale(M * b * b + inertia, pqD), scale(M * p * p + inertia, ew))),
              scale((b + p) ** 2, mul(pq, e)))
    psi = add(s2(scale(M * a * a + inertia, wD)), scale(L * L, pqD), scale((a - p) ** 2, ew))
    x = add(s2(scale(inertia - M * a * b, D)), scale((p - a) * (p + b), e))
    src = scale(2.0, mul(o["P"], o["T"]))
    return {
        "delta": add(mul(o["w"], phi), scale(2.0, mul(o["P"], o["Q"], psi))),
        "z": mul(src, add(s2(scale(inertia, wD)), scale(b * L, pqD), scale(p * (p - a), ew))),
        "theta": mul(src, add(s2(scale(a * M, wD)), scale(L, pqD), scale(a - p, ew))),
        "y_own": mul(src, psi),
        "y_other": mul(src, wr, x),
        "travel_own": mul(o["T"], phi),
        "travel_other": scale(-1.0, mul(r["Q"], src, x)),
        "tyre_own": mul(o["T"], add(mul(add(s2(o["m"]), o["P"]), phi),
                                    s2(scale(2.0, mul(o["m"], o["P"], psi))))),
        "tyre_other": scale(-1.0, mul(r["T"], r["P"], src, x)),
        "seat_z": mul(st["S"], src, add(s2(scale(inertia + M * a * p, wr)),
                                        scale(L * (b + p), pq))),
    }


# output -> (key in the front frame, key in the rear frame, sign of the rear's, s^2 factor)
_OUTPUT_KEYS = {
    "heave_accel": ("z", "z", 1.0, True), "pitch_accel": ("theta", "theta", -1.0, True),
    "front_body_accel": ("y_own", "y_other", 1.0, True),
    "rear_body_accel": ("y_other", "y_own", 1.0, True),
    "front_travel": ("travel_own", "travel_other", 1.0, False),
    "rear_travel": ("travel_other", "travel_own", 1.0, False),
    "front_tyre_force": ("tyre_own", "tyre_other", 1.0, False),
    "rear_tyre_force": ("tyre_other", "tyre_own", 1.0, False),
    "seat_accel_z": ("seat_z", "seat_z", 1.0, True),
    "seat_accel_x": ("theta", "theta", -1.0, True),
}


def polynomial_coefficients(hc: HalfCar, output):
    """Coefficients (Delta, N_front, N_rear) of ``output``, ascending powers of s.

    H(s) = (N_front(s) + N_rear(s) exp(-s L / v)) / Delta(s) exactly; every array
    has the batch shape plus one trailing coefficient axis; all three are scaled
    by 1 / Delta(0) (= 1 / (4 L^2 k_f k_tf k_r k_tr [k_seat])), so Delta(0) = 1.
    numpy arrays for concrete fields (no compile), jax arrays under a trace
    (jit/grad/vmap safe); no validation.  ``output`` a tuple of names gives a
    tuple of such triples, the two axle frames computed once for all of them.
    """
    outputs = (output,) if isinstance(output, str) else tuple(output)
    leaves = jax.tree_util.tree_leaves(hc)
    xp = jnp if any(is_tracer(x) or isinstance(x, jax.Array) for x in leaves) else np
    shape = np.broadcast_shapes(*(np.shape(x) for x in leaves))
    P = PolynomialOps(xp, shape)
    a, b, p = hc.cog_to_front_axle, hc.cog_to_rear_axle, hc.seat_position
    p = 0.0 if p is None else p
    front = _frame(hc, P, "front", "rear", a, b, p)
    rear = _frame(hc, P, "rear", "front", b, a, -p)
    delta = front["delta"]
    scale = 1.0 / delta[..., :1]
    delta = delta * scale
    out = []
    for name in outputs:
        kf, kr, sign, accel = _OUTPUT_KEYS[name]
        nf, nr = front[kf], sign * rear[kr]
        if accel:
            nf, nr = P.s2(nf), P.s2(nr)
        if name == "seat_accel_x":
            nf, nr = P.scale(hc.seat_height, nf), P.scale(hc.seat_height, nr)
        out.append((delta, nf * scale, nr * scale))
    return out[0] if isinstance(output, str) else tuple(out)


register_vehicle_model("half_car", half_car)
