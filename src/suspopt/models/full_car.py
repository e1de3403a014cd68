"""Full car (7 degrees of freedom plus a seat): heave, pitch, roll, four wheel hops, a seat.

A :class:`~suspopt.models.linear.LinearModel` (issue 18): the model states its second-order
equations of motion and outputs, and every generic entry point (the residue form of
:mod:`suspopt.spectra.modal`, rms, exposure, sweeps, plans) takes it as it takes any model.

Conventions (issue 18; Gillespie, *Fundamentals of Vehicle Dynamics*, 1992, ch. 5 "ride";
Wong, *Theory of Ground Vehicles*, 2001, ch. 7; Jazar, *Vehicle Dynamics: Theory and
Application*, 2008, the full-car vibration model):

* Body: heave z [m], pitch theta [rad] (nose up positive), roll phi [rad] (left side up
  positive); the body's vertical motion at (x forward of the centre of gravity, y to the
  left) is z + x theta + y phi.  Whole-body values: ``sprung_mass`` M, ``pitch_inertia``
  I_yy, ``roll_inertia`` I_xx about principal axes through the centre of gravity (the
  product of inertia I_xz is neglected, as in the references).
* Wheels FL, FR, RL, RR at (a, t_f/2), (a, -t_f/2), (-b, t_r/2), (-b, -t_r/2): a =
  ``cog_to_front_axle``, b = ``cog_to_rear_axle``, t = the full track widths; left = right
  on an axle.  Coordinates q = (z, theta, phi, z_FL, z_FR, z_RL, z_RR[, z_seat]).
* Wheel i's suspension deflection (travel, compression positive, as the half car's) is
  delta_i = z_i - (z + x_i theta + y_i phi) = e_i . q; its spring k_i and damper c_i store
  1/2 k_i delta_i^2 and dissipate 1/2 c_i delta_i'^2, the tyre 1/2 k_t (z_i - z_r,i)^2 and
  1/2 c_t (z_i' - z_r,i')^2; an axle's anti-roll bar 1/2 K_arb ((delta_L - delta_R) / t)^2
  (K_arb [N m/rad]).  Lagrange's equations of these quadratic forms give the symmetric::

      K = sum_i k_i e_i e_i^T + sum_i k_t,i u_i u_i^T + sum_axles K_arb d d^T + k_s e_s e_s^T
      C = the same with c_i, c_t,i and c_s (no damping in the bars)
      M = diag(M, I_yy, I_xx, m_u,f, m_u,f, m_u,r, m_u,r[, m_s])
      K_r = k_t,i u_i (column i),   C_r = c_t,i u_i

  with u_i the unit vector of wheel i, d = (e_L - e_R) / t and, for a compliant seat of
  mass m_s on the spring k_s and damper c_s at the body point (x_s, y_s),
  e_s = (z + x_s theta + y_s phi) - z_seat.  A rigid seat (no stiffness) is a point mass
  on the body: M gains m_s b b^T with b = (1, x_s, y_s) on (z, theta, phi).
* Outputs (per metre of road): ``heave_accel``, ``pitch_accel``, ``roll_accel`` [rad/s^2],
  the four tyre forces k_t (z_r - z_i) + c_t (z_r' - z_i') [N] and travels delta_i [m]
  (``front_left_tyre_force`` ... ``rear_right_travel``) and, with a seat,
  ``seat_accel_z`` (z_seat'', or the body point's for a rigid seat), ``seat_accel_x`` =
  height theta'' and ``seat_accel_y`` = -height phi'' (kinematic: the seat surface
  ``height`` above the pitch and roll axes; ISO 2631-1 clause 5 axes).  Exposure axes
  (EU 2002/44/EC Annex B): z (seat_accel_z, Wk, 1.0), x (seat_accel_x, Wd, 1.4), y
  (seat_accel_y, Wd, 1.4); a car without a seat: z at the body's heave (Wk, 1.0).
* Two tracks: the left wheels run on the left track, the right wheels on the right; the
  tracks' coherence (:mod:`suspopt.roads.coherence`) is taken at their lateral
  separation B = (t_f + t_r) / 2, the mean of the two track widths (a modelling choice:
  the wheels of each side run in one rut; :meth:`FullCar.track_separation`).

Special cases (tests/test_full_car.py): identical tracks (coherence 1), a symmetric car
(left = right) and a seat on the centreline excite no roll, and every output shared with
:class:`~suspopt.models.half_car.HalfCar` equals its value; at dynamic index 1
(I_yy = M a b) without a seat the car splits further into the quarter-car corners.

Typical values (not defaults; a missing one is an error naming it): passenger-car track
widths 1.4-1.7 m (manufacturers' data; a heavy truck's about 2 m), roll inertia I_xx about
300-800 kg m^2 for 1000-2000 kg cars, about 0.2-0.35 of I_yy (Heydinger et al., "Measured
vehicle inertial parameters - NHTSA's data through November 1998", SAE 1999-01-1336), and
anti-roll bars of 10-60 kN m/rad per axle (Gillespie 1992, ch. 8 on roll stiffness;
Milliken & Milliken, *Race Car Vehicle Dynamics*, 1995, ch. 16 "ride and roll rates").
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._jax import is_tracer, jax, jit, jnp
from ..errors import SuspoptError, describe
from .linear import Field, LinearModel, Output, SecondOrder, Wheel, register_model
from .seat import Seat
from .vehicle import (
    HALF_CAR_DATA_RANGES,
    QUARTER_CAR_RANGES,
    SEAT_POSITION_SLACK,
    VEHICLE_RANGES,
    Vehicle,
    check_dynamic_index,
    register_vehicle_model,
)

__all__ = ["FullCar", "full_car", "FULL_CAR_OUTPUTS", "FULL_CAR_FIELDS", "TRACK_RANGE",
           "WHEELS", "ANTI_ROLL_RANGE", "GEOMETRY_FIELDS"]

#: Admissible full track width [m]: a small city car has about 1.2 m, a heavy truck 2.1 m
#: (axle width up to the 2.55 m of EU Directive 96/53/EC); 0.5 and 3 m bound anything that
#: carries a driver; beyond is a unit slip (1500 mm typed as 1500 m).
TRACK_RANGE = (0.5, 3.0)
#: Admissible anti-roll bar stiffness per axle [N m/rad] (passenger cars 10-60 kN m/rad).
ANTI_ROLL_RANGE = (0.0, 1e8)
#: The fields that set the car's geometry (wheel delays, the tracks' separation): sweep axes
#: (each design's delays and coherence, :meth:`FullCar.wheel_positions`), refused as
#: optimiser fields (:meth:`FullCar.check_traced_field`).
GEOMETRY_FIELDS = ("cog_to_front_axle", "cog_to_rear_axle", "front_track", "rear_track")
#: The wheels in the column order of the road inputs: (name, axle, track).
WHEELS = (("front_left", "front", "left"), ("front_right", "front", "right"),
          ("rear_left", "rear", "left"), ("rear_right", "rear", "right"))

#: Output name -> unit (per metre of road displacement).
FULL_CAR_OUTPUTS = {"heave_accel": "m/s^2", "pitch_accel": "rad/s^2", "roll_accel": "rad/s^2",
                    **{f"{w}_tyre_force": "N" for w, _a, _t in WHEELS},
                    **{f"{w}_travel": "m" for w, _a, _t in WHEELS},
                    "seat_accel_x": "m/s^2", "seat_accel_y": "m/s^2", "seat_accel_z": "m/s^2"}
_SEAT_OUTPUTS = ("seat_accel_x", "seat_accel_y", "seat_accel_z")


def _wheel_field(name, default, unit, key):
    return {f"{axle}_{name}": Field(d, unit, QUARTER_CAR_RANGES[key])
            for axle, d in zip(("front", "rear"), default, strict=True)}


#: Every field (defaults: the reference car with typical full-car values; they only serve
#: :class:`~suspopt.models.linear.LinearModel`'s probe, a FullCar is always built from its
#: arguments).
FULL_CAR_FIELDS = {
    "sprung_mass": Field(1675.0, "kg", VEHICLE_RANGES["total_sprung_mass"]),
    "pitch_inertia": Field(2876.0, "kg m^2", HALF_CAR_DATA_RANGES["pitch_inertia"]),
    "roll_inertia": Field(500.0, "kg m^2", HALF_CAR_DATA_RANGES["pitch_inertia"]),
    "cog_to_front_axle": Field(1.07, "m", (1e-3, 30.0)),
    "cog_to_rear_axle": Field(1.605, "m", (1e-3, 30.0)),
    "front_track": Field(1.5, "m", TRACK_RANGE), "rear_track": Field(1.5, "m", TRACK_RANGE),
    **_wheel_field("unsprung_mass", (46.25, 46.25), "kg", "unsprung_mass"),
    **_wheel_field("spring_stiffness", (30800.0, 29900.0), "N/m", "spring_stiffness"),
    **_wheel_field("damping", (4500.0, 3500.0), "N s/m", "damping"),
    **_wheel_field("tyre_stiffness", (230000.0, 230000.0), "N/m", "tyre_stiffness"),
    **_wheel_field("tyre_damping", (0.0, 0.0), "N s/m", "tyre_damping"),
    "front_anti_roll_stiffness": Field(0.0, "N m/rad", ANTI_ROLL_RANGE),
    "rear_anti_roll_stiffness": Field(0.0, "N m/rad", ANTI_ROLL_RANGE),
    "seat_mass": Field(80.0, "kg", HALF_CAR_DATA_RANGES["seat.mass"]),
    "seat_stiffness": Field(50000.0, "N/m", HALF_CAR_DATA_RANGES["seat.stiffness"]),
    "seat_damping": Field(1000.0, "N s/m", HALF_CAR_DATA_RANGES["seat.damping"]),
    "seat_position": Field(0.0, "m", (-30.0, 30.0)),
    "seat_lateral_position": Field(0.0, "m", (-1.5, 1.5)),
    "seat_height": Field(0.6, "m", HALF_CAR_DATA_RANGES["seat.height"]),
}
_SEAT_FIELDS = ("seat_mass", "seat_stiffness", "seat_damping", "seat_position",
                "seat_lateral_position", "seat_height")
_OPTIONAL = {"front_tyre_damping": 0.0, "rear_tyre_damping": 0.0,
             "front_anti_roll_stiffness": 0.0, "rear_anti_roll_stiffness": 0.0,
             "seat_mass": None, "seat_stiffness": None, "seat_damping": 0.0,
             "seat_position": 0.0, "seat_lateral_position": 0.0, "seat_height": 0.0}
#: The fields of each seat kind (static: the kind is the model's structure).
_KIND_FIELDS = {
    "none": tuple(k for k in FULL_CAR_FIELDS if k not in _SEAT_FIELDS),
    "rigid": tuple(k for k in FULL_CAR_FIELDS if k not in ("seat_stiffness", "seat_damping")),
    "compliant": tuple(FULL_CAR_FIELDS),
}


def _geometry(p):
    """x_i, y_i of the four wheels (WHEELS order) [m]."""
    a, b = p["cog_to_front_axle"], p["cog_to_rear_axle"]
    hf, hr = 0.5 * p["front_track"], 0.5 * p["rear_track"]
    return (a, a, -b, -b), (hf, -hf, hr, -hr)


def _dynamics(p, kind: str) -> SecondOrder:
    """M, C, K, K_r, C_r and the outputs of one design (module docstring)."""
    n = 8 if kind == "compliant" else 7
    eye = jnp.eye(n)
    xs, ys = _geometry(p)

    def body(x, y):
        return eye[0] + x * eye[1] + y * eye[2]

    e = [eye[3 + i] - body(xs[i], ys[i]) for i in range(4)]
    axles = [w[1] for w in WHEELS]
    g = [{k: p[f"{ax}_{k}"] for k in ("spring_stiffness", "damping", "tyre_stiffness",
                                      "tyre_damping")} for ax in axles]
    stiff = sum(g[i]["spring_stiffness"] * jnp.outer(e[i], e[i])
                + g[i]["tyre_stiffness"] * jnp.outer(eye[3 + i], eye[3 + i]) for i in range(4))
    damp = sum(g[i]["damping"] * jnp.outer(e[i], e[i])
               + g[i]["tyre_damping"] * jnp.outer(eye[3 + i], eye[3 + i]) for i in range(4))
    for axle, (left, right) in (("front", (0, 1)), ("rear", (2, 3))):
        d = (e[left] - e[right]) / p[f"{axle}_track"]
        stiff = stiff + p[f"{axle}_anti_roll_stiffness"] * jnp.outer(d, d)
    mu_f, mu_r = p["front_unsprung_mass"], p["rear_unsprung_mass"]
    diag = [p["sprung_mass"], p["pitch_inertia"], p["roll_inertia"], mu_f, mu_f, mu_r, mu_r]
    if kind == "compliant":
        diag.append(p["seat_mass"])
    mass = jnp.diag(jnp.stack([jnp.asarray(v, dtype=jnp.float64) for v in diag]))
    seat_point = None
    if kind != "none":
        seat_point = body(p["seat_position"], p["seat_lateral_position"])
    if kind == "rigid":
        mass = mass + p["seat_mass"] * jnp.outer(seat_point, seat_point)
    if kind == "compliant":
        es = seat_point - eye[7]
        stiff = stiff + p["seat_stiffness"] * jnp.outer(es, es)
        damp = damp + p["seat_damping"] * jnp.outer(es, es)
    wheel_eye = jnp.eye(4)
    kt = jnp.stack([g[i]["tyre_stiffness"] for i in range(4)])
    ct = jnp.stack([g[i]["tyre_damping"] for i in range(4)])
    hops = eye[3:7].T                                   # (n, 4): u_i as columns
    outputs = _outputs(kind, eye, e, kt, ct, wheel_eye, p, seat_point)
    return SecondOrder(mass, damp, stiff, hops * kt, hops * ct, outputs)


def _outputs(kind, eye, e, kt, ct, wheel_eye, p, seat_point) -> dict:
    out = {"heave_accel": Output("m/s^2", acceleration=eye[0]),
           "pitch_accel": Output("rad/s^2", acceleration=eye[1]),
           "roll_accel": Output("rad/s^2", acceleration=eye[2])}
    for i, (w, _axle, _track) in enumerate(WHEELS):
        out[f"{w}_tyre_force"] = Output("N", displacement=-kt[i] * eye[3 + i],
                                        velocity=-ct[i] * eye[3 + i],
                                        road_displacement=kt[i] * wheel_eye[i],
                                        road_velocity=ct[i] * wheel_eye[i])
    for i, (w, _axle, _track) in enumerate(WHEELS):
        out[f"{w}_travel"] = Output("m", displacement=e[i])
    if kind != "none":
        h = p["seat_height"]
        out["seat_accel_x"] = Output("m/s^2", acceleration=h * eye[1])
        out["seat_accel_y"] = Output("m/s^2", acceleration=-h * eye[2])
        z = eye[7] if kind == "compliant" else seat_point
        out["seat_accel_z"] = Output("m/s^2", acceleration=z)
    return out


def _dynamics_none(p):
    return _dynamics(p, "none")


def _dynamics_rigid(p):
    return _dynamics(p, "rigid")


def _dynamics_compliant(p):
    return _dynamics(p, "compliant")


#: One module-level function per seat kind: the same object for every FullCar of a kind, so
#: jitted entry points compile once per kind and batch shape, not once per car.
#: Jitted: an eager call dispatches some 200 small jnp operations (about 0.1-0.7 s a call
#: on a loaded machine; a plan or a report makes dozens), a compiled one is one dispatch.
_DYNAMICS = {"none": jit(_dynamics_none), "rigid": jit(_dynamics_rigid),
             "compliant": jit(_dynamics_compliant)}
_EXPOSURE = {"none": {"z": ("heave_accel", "Wk", 1.0)},
             "rigid": {"z": ("seat_accel_z", "Wk", 1.0), "x": ("seat_accel_x", "Wd", 1.4),
                       "y": ("seat_accel_y", "Wd", 1.4)}}
_EXPOSURE["compliant"] = _EXPOSURE["rigid"]


def _full_car_of(values: dict):
    """``FullCar(**values)`` (the unpickler of :meth:`FullCar.__reduce__`)."""
    return FullCar(**values)


def _seat_kind(values: dict) -> str:
    """"none", "rigid" or "compliant", the seat's fields checked against the kind."""
    if values["seat_mass"] is None:
        given = [k for k in _SEAT_FIELDS[1:] if values[k] is not None
                 and not is_tracer(values[k]) and np.any(np.asarray(values[k]) != 0)]
        if values["seat_stiffness"] is not None or given:
            name = "seat_stiffness" if values["seat_stiffness"] is not None else given[0]
            raise SuspoptError(f"{name} is given but seat_mass is None (no seat); give "
                               "seat_mass [kg] for a seat, or leave the seat fields out")
        return "none"
    if values["seat_stiffness"] is None:
        d = values["seat_damping"]
        if d is not None and not is_tracer(d) and np.any(np.asarray(d) != 0):
            raise SuspoptError("seat_damping must be 0 for a rigid seat (seat_stiffness None); "
                               "give seat_stiffness [N/m] for a seat with a damper")
        return "rigid"
    return "compliant"


def _axle_position(name: str, value) -> float:
    """a or b as one number: the wheels' positions are the model's structure (its delays)."""
    if value is None or is_tracer(value):
        raise SuspoptError(f"{name} = {describe(value)}: a concrete number [m] is required "
                           "(the wheels' positions set the road delays; build one FullCar "
                           "per geometry)")
    arr = np.asarray(value, dtype=np.float64)
    first = arr.reshape(-1)[0] if arr.size else np.nan
    if arr.size == 0 or not np.all(arr == first) or not np.isfinite(first):
        raise SuspoptError(f"{name} = {describe(value)}: one finite number [m] is required "
                           "(the wheels' positions set the road delays; build one FullCar "
                           "per geometry to compare geometries)")
    return float(first)


@register_model
class FullCar(LinearModel):
    """The full car as a :class:`~suspopt.models.linear.LinearModel` [SI] (module docstring).

    Parameters
    ----------
    sprung_mass : float or array
        Whole body's sprung mass M [kg].
    pitch_inertia, roll_inertia : float or array
        I_yy and I_xx about the centre of gravity [kg m^2] (I_yy with a dynamic index
        I_yy / (M a b) in [0.25, 4], as the half car's).
    cog_to_front_axle, cog_to_rear_axle : float
        a and b [m]; one number each (the wheels' positions and delays are structure;
        ``so.sweep`` takes them as axes, :meth:`geometry_batch`).
    front_track, rear_track : float or array
        Full track widths [m], in :data:`TRACK_RANGE` (0.5-3 m).
    front_unsprung_mass, ..., rear_tyre_damping : float or array
        Per wheel, as :class:`~suspopt.models.half_car.HalfCar` (tyre damping default 0).
    front_anti_roll_stiffness, rear_anti_roll_stiffness : float or array
        Anti-roll bar of each axle [N m/rad], >= 0 (default 0: none).
    seat_mass, seat_stiffness, seat_damping, seat_position, seat_lateral_position, seat_height
        The seat (:class:`~suspopt.models.seat.Seat`); ``seat_mass`` None: no seat (seat
        outputs refused), ``seat_stiffness`` None: a rigid seat.  The seat must lie inside
        the body's footprint: -b <= position <= a and |lateral_position| at most the half
        track there (linear between the axles).

    Notes
    -----
    Every field may be an array except a and b: fields broadcast into a batch of designs
    (:meth:`replace`).  Validated when built from concrete numbers; a failure is one
    :class:`~suspopt.errors.SuspoptError` naming the field.
    """

    def __init__(self, *, sprung_mass, pitch_inertia, roll_inertia, cog_to_front_axle,
                 cog_to_rear_axle, front_track, rear_track, front_unsprung_mass,
                 rear_unsprung_mass, front_spring_stiffness, rear_spring_stiffness,
                 front_damping, rear_damping, front_tyre_stiffness, rear_tyre_stiffness,
                 front_tyre_damping=0.0, rear_tyre_damping=0.0, front_anti_roll_stiffness=0.0,
                 rear_anti_roll_stiffness=0.0, seat_mass=None, seat_stiffness=None,
                 seat_damping=0.0, seat_position=0.0, seat_lateral_position=0.0,
                 seat_height=0.0):
        args = dict(locals())
        values = {k: args[k] for k in FULL_CAR_FIELDS}
        kind = _seat_kind(values)
        for k in _KIND_FIELDS[kind]:
            if values[k] is None:
                raise SuspoptError(f"{k} is None; a finite real [{FULL_CAR_FIELDS[k].unit}] "
                                   "is required")
        a = _axle_position("cog_to_front_axle", cog_to_front_axle)
        b = _axle_position("cog_to_rear_axle", cog_to_rear_axle)
        wheels = [Wheel(a if axle == "front" else -b, track) for _w, axle, track in WHEELS]
        fields = {k: FULL_CAR_FIELDS[k] for k in _KIND_FIELDS[kind]}
        LinearModel.__init__(self, _DYNAMICS[kind], fields, wheels, _EXPOSURE[kind],
                             name="FullCar", values={k: values[k] for k in fields})
        self._check_body()

    def _check_body(self) -> None:
        """Dynamic index in range; the seat inside the body's footprint."""
        v = self._values
        if any(is_tracer(x) for x in v.values()):
            return
        a, b = self._wheels[0].position, -self._wheels[2].position   # one number each
        check_dynamic_index(v["pitch_inertia"], v["sprung_mass"], a, b)
        if self.seat_kind == "none":
            return
        x, y = np.asarray(v["seat_position"]), np.asarray(v["seat_lateral_position"])
        slack = SEAT_POSITION_SLACK * (a + b)
        if np.any(x > a + slack) or np.any(x < -b - slack):
            raise SuspoptError(f"seat_position = {describe(x)} m is outside the body's "
                               f"footprint; it must satisfy -cog_to_rear_axle <= seat_position "
                               f"<= cog_to_front_axle (here {-b!r} .. {a!r} m)")
        half = 0.5 * (v["rear_track"] + (v["front_track"] - v["rear_track"]) * (x + b) / (a + b))
        if np.any(np.abs(y) > half * (1.0 + SEAT_POSITION_SLACK)):
            raise SuspoptError(f"seat_lateral_position = {describe(y)} m is outside the body's "
                               f"footprint; |seat_lateral_position| must be at most half the "
                               f"track width at the seat ({describe(half)} m, between "
                               "front_track / 2 and rear_track / 2)")

    # ---- structure -------------------------------------------------------------------
    @property
    def seat_kind(self) -> str:
        """"none", "rigid" or "compliant" (static: the model's structure)."""
        if "seat_mass" not in self._fields:
            return "none"
        return "compliant" if "seat_stiffness" in self._fields else "rigid"

    def __getattr__(self, name):
        values = self.__dict__.get("_values")
        if values is not None and name in _SEAT_FIELDS and name not in values:
            return None  # the absent seat's fields read None, as on the half car
        return LinearModel.__getattr__(self, name)

    def as_dict(self) -> dict[str, Any]:
        """Every field's value (None for an absent seat's fields)."""
        return {k: self._values.get(k) for k in FULL_CAR_FIELDS}

    def __reduce__(self):
        """Pickled by its fields, rebuilt (and validated) by the constructor: its dynamics
        are a jitted function, which does not pickle (a sweep's plan goes to dask workers
        with its model)."""
        return (_full_car_of, ({k: v for k, v in self.as_dict().items() if v is not None},))

    def replace(self, **changes) -> FullCar:
        """A copy with some fields replaced (arrays make a batch; validated again)."""
        unknown = sorted(set(changes) - set(FULL_CAR_FIELDS))
        if unknown:
            raise SuspoptError(f"unknown FullCar field {unknown[0]!r}; allowed: "
                               f"{', '.join(FULL_CAR_FIELDS)}")
        values = {**self.as_dict(), **changes}
        if self.seat_kind == "none" and "seat_mass" not in changes:
            values = {k: (_OPTIONAL[k] if k in _SEAT_FIELDS and k not in changes else x)
                      for k, x in values.items()}
        return FullCar(**values)

    @property
    def seat(self) -> Seat | None:
        """The seat as a :class:`~suspopt.models.seat.Seat` (one design), or None."""
        if self.seat_kind == "none":
            return None
        one = {k: float(np.reshape(self._values[k], (-1,))[0]) for k in self._fields
               if k.startswith("seat_")}
        return Seat(mass=one["seat_mass"], stiffness=one.get("seat_stiffness"),
                    damping=one.get("seat_damping", 0.0), position=one["seat_position"],
                    height=one["seat_height"], lateral_position=one["seat_lateral_position"])

    @property
    def wheelbase(self):
        """L = a + b [m]."""
        return self._values["cog_to_front_axle"] + self._values["cog_to_rear_axle"]

    @property
    def dynamic_index(self):
        """I_yy / (M a b) [-]: 1 without a seat splits the car into its quarter-car corners."""
        v = self._values
        return v["pitch_inertia"] / (v["sprung_mass"] * v["cog_to_front_axle"]
                                     * v["cog_to_rear_axle"])

    def track_separation(self):
        """Lateral separation B = (t_f + t_r) / 2 of the left and right tracks [m] per design.

        The coherence between the tracks is taken at this one separation: the mean of the
        two track widths (a modelling choice, issue 18; exact when t_f = t_r).
        """
        return 0.5 * (self._values["front_track"] + self._values["rear_track"])

    def mode_directions(self) -> dict:
        """Name -> direction in q of each mode (so.modes names the modes by their
        mass-weighted shares, :mod:`suspopt.spectra.mode_names`): "heave", "pitch", "roll"
        (the body's z, theta, phi), "front_hop" / "rear_hop" (the axle's wheels in phase,
        bounce), "front_tramp" / "rear_tramp" (in antiphase, axle roll) and with a
        compliant seat "seat".  M-orthogonal (left = right on an axle) and spanning q
        without a rigid seat, so the shares of a mode sum to 1."""
        n = 8 if self.seat_kind == "compliant" else 7
        eye = np.eye(n)
        out = {"heave": eye[0], "pitch": eye[1], "roll": eye[2],
               "front_hop": eye[3] + eye[4], "front_tramp": eye[3] - eye[4],
               "rear_hop": eye[5] + eye[6], "rear_tramp": eye[5] - eye[6]}
        if n == 8:
            out["seat"] = eye[7]
        return out

    def geometry_fields(self) -> tuple[str, ...]:
        """The axle positions and track widths (:data:`GEOMETRY_FIELDS`): they move the
        wheels and the tracks' separation."""
        return GEOMETRY_FIELDS

    def wheel_positions(self) -> np.ndarray:
        """x [m] of the wheels FL, FR, RL, RR per design: (a, a, -b, -b), numpy
        ``shape + (4,)`` (concrete designs; a sweep's block reads its own)."""
        a = np.asarray(self._values["cog_to_front_axle"], dtype=np.float64)
        b = np.asarray(self._values["cog_to_rear_axle"], dtype=np.float64)
        a, b = np.broadcast_to(a, self.shape), np.broadcast_to(b, self.shape)
        return np.stack([a, a, -b, -b], axis=-1)

    def geometry_batch(self, **values) -> FullCar:
        """A batch of these field values (this car one design) whose axle positions may
        vary (the constructor takes one a and b): every (a, b) pair's designs built and
        validated by the constructor, then one batch of all designs (its :attr:`wheels`
        the first pair's; :meth:`wheel_positions` and :meth:`track_separation` per
        design)."""
        axle = ("cog_to_front_axle", "cog_to_rear_axle")
        if not any(k in values and np.unique(np.asarray(values[k])).size > 1 for k in axle):
            return self.replace(**values)
        shape = np.broadcast_shapes(*(np.shape(v) for v in values.values()))
        full = {k: np.broadcast_to(np.asarray(v, dtype=np.float64), shape).reshape(-1)
                for k, v in {**{k: self._values[k] for k in axle}, **values}.items()}
        pairs = np.stack([full[k] for k in axle], axis=-1)
        first = None
        for pair in np.unique(pairs, axis=0):          # the constructor validates each
            pick = np.all(pairs == pair, axis=-1)
            one = self.replace(**{**{k: v[pick] for k, v in full.items()},
                                  **{k: float(x) for k, x in zip(axle, pair, strict=True)}})
            first = one if first is None else first
        leaves = [np.array(np.broadcast_to(full[k].reshape(shape) if k in full
                                           else first._values[k], shape), dtype=np.float64)
                  for k in first.present_fields()]
        for v in leaves:
            v.setflags(write=False)
        return jax.tree_util.tree_unflatten(jax.tree_util.tree_structure(first), leaves)

    def check_traced_field(self, name: str) -> str:
        """``name`` unless it is part of the car's geometry (:data:`GEOMETRY_FIELDS`).

        The axle positions set the wheels' delays tau_i = (x_max - x_i) / v and the track
        widths the tracks' separation B at which the road's coherence is taken: an
        optimiser's traced designs would keep the base design's (its kernels take the
        delays and the coherence as structure).  Refused with a :class:`SuspoptError`
        naming the field.  A sweep takes them (its kernel computes each design's delays and
        coherence, :meth:`wheel_positions`), as does a FullCar built per geometry
        (``fc.replace(front_track=1.6)``, a batch of track widths in ``so.rms``) and
        ``so.codesign``, which builds each design.
        """
        if name in GEOMETRY_FIELDS:
            raise SuspoptError(
                f"{name} is the FullCar's geometry: it sets the wheels' road delays and the "
                "tracks' coherence, which do not follow it across an optimiser's designs; "
                "allowed: the other fields (sweep it with so.sweep, build one FullCar per "
                f"geometry, e.g. fc.replace({name}=...), or use so.codesign)")
        return name

    def check_output(self, name) -> str:
        """``name`` if this car has that output; a seat output of a car without a seat is
        refused naming the seat (:class:`SuspoptError`)."""
        if name in _SEAT_OUTPUTS and self.seat_kind == "none":
            raise SuspoptError(f"output = {name!r} needs a seat, but this FullCar has none "
                               "(seat_mass is None); give seat=so.Seat(...) or seat_mass, or "
                               "use heave_accel / roll_accel")
        return LinearModel.check_output(self, name)

    def __repr__(self) -> str:
        return f"FullCar(shape={self.shape}, seat={self.seat_kind!r})"


def full_car(vehicle: Vehicle, pitch_inertia=None, roll_inertia=None, front_track=None,
             rear_track=None, seat: Seat | None = None, front_anti_roll_stiffness=None,
             rear_anti_roll_stiffness=None) -> FullCar:
    """The full car of a :class:`~suspopt.models.vehicle.Vehicle`.

    Parameters
    ----------
    vehicle : Vehicle
        Whole-car masses, wheelbase, centre of gravity, per-wheel axles and tyres, and
        optionally the full-car data (``roll_inertia``, tracks, anti-roll bars, seat).
    pitch_inertia : float, array or None
        I_yy [kg m^2]; None: the vehicle's own, or dynamic index 1 (I = M a b), as
        :func:`suspopt.models.half_car.half_car`.
    roll_inertia, front_track, rear_track : float, array or None
        I_xx [kg m^2] and the full track widths [m]; None: the vehicle's own.  Required:
        the reference car states none (typical values in the module docstring), and a
        missing one is an error naming it, never a silent default.
    seat : Seat or None
        The seat (with ``lateral_position``); None: the vehicle's own, or no seat.
    front_anti_roll_stiffness, rear_anti_roll_stiffness : float, array or None
        [N m/rad]; None: the vehicle's own, or 0 (no bar).

    Returns
    -------
    FullCar
        Unsprung mass M_u / 4 per wheel, the vehicle's tyre on every wheel.
    """
    if not isinstance(vehicle, Vehicle):
        raise SuspoptError(f"vehicle must be a Vehicle, got {type(vehicle).__name__}")
    given = {"roll_inertia": roll_inertia, "front_track": front_track, "rear_track": rear_track,
             "front_anti_roll_stiffness": front_anti_roll_stiffness,
             "rear_anti_roll_stiffness": rear_anti_roll_stiffness}
    data = {k: getattr(vehicle, k) if v is None else v for k, v in given.items()}
    for k, unit in (("roll_inertia", "kg m^2"), ("front_track", "m"), ("rear_track", "m")):
        if data[k] is None:
            raise SuspoptError(f"{k} is missing: the full car needs it [{unit}]; give "
                               f"full_car({k}=...) or the vehicle file's vehicle.{k} (typical "
                               "values: suspopt.models.full_car's docstring)")
    for k in ("front_anti_roll_stiffness", "rear_anti_roll_stiffness"):
        data[k] = 0.0 if data[k] is None else data[k]
    a, b, m = vehicle.cog_to_front_axle, vehicle.cog_to_rear_axle, vehicle.total_sprung_mass
    pitch_inertia = vehicle.pitch_inertia if pitch_inertia is None else pitch_inertia
    seat = vehicle.seat if seat is None else seat
    seat_fields = {}
    if seat is not None:
        if not isinstance(seat, Seat):
            raise SuspoptError(f"seat must be a Seat or None, got {type(seat).__name__}")
        seat_fields = {"seat_mass": seat.mass, "seat_stiffness": seat.stiffness,
                       "seat_damping": seat.damping, "seat_position": seat.position,
                       "seat_lateral_position": seat.lateral_position,
                       "seat_height": seat.height}
    mu = 0.25 * vehicle.total_unsprung_mass
    return FullCar(
        sprung_mass=m, pitch_inertia=m * a * b if pitch_inertia is None else pitch_inertia,
        cog_to_front_axle=a, cog_to_rear_axle=b,
        front_unsprung_mass=mu, rear_unsprung_mass=mu,
        front_spring_stiffness=vehicle.front.spring_stiffness,
        rear_spring_stiffness=vehicle.rear.spring_stiffness,
        front_damping=vehicle.front.damping, rear_damping=vehicle.rear.damping,
        front_tyre_stiffness=vehicle.tyre_stiffness, rear_tyre_stiffness=vehicle.tyre_stiffness,
        front_tyre_damping=vehicle.tyre_damping, rear_tyre_damping=vehicle.tyre_damping,
        **data, **seat_fields)


register_vehicle_model("full_car", full_car)
