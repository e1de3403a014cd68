"""The half car's second-order dynamics: what makes :class:`~suspopt.models.half_car.HalfCar`
a :class:`~suspopt.models.linear.LinearModel` (issue 17, "QuarterCar and HalfCar are
LinearModels themselves").

Its exact transfer polynomials (:func:`~suspopt.models.half_car.polynomial_coefficients`)
stay its registered fast path; these matrices are the generic path every model has, used
where no closed form is registered and as the closed forms' oracle
(tests/test_half_car_linear_model.py: the modal path's mean squares equal the closed
forms' to 1e-8).

Coordinates q = (z [m], theta [rad], z_uf, z_ur [m][, z_seat [m]]), the conventions of
:mod:`suspopt.models.half_car` (Gillespie, *Fundamentals of Vehicle Dynamics*, 1992, ch. 5
"pitch and bounce"; Wong, *Theory of Ground Vehicles*, 2001, ch. 7): the two wheels of an
axle run on one track and move together, so an axle is one coordinate with twice a wheel's
unsprung mass, spring, damper and tyre.  The suspension deflection of axle i at x_i (a
front, -b rear) is delta_i = z_ui - (z + x_i theta) = e_i . q; Lagrange's equations of the
quadratic forms 2 (1/2 k_i delta_i^2) and 2 (1/2 k_t,i (z_ui - z_r,i)^2) give::

    K = sum_i 2 k_i e_i e_i^T + 2 k_t,i u_i u_i^T [+ k_s e_s e_s^T]
    C = the same with c_i, c_t,i [and c_s]
    M = diag(M, I, 2 m_uf, 2 m_ur[, m_s])          K_r = 2 k_t,i u_i,  C_r = 2 c_t,i u_i

with e_s = (z + p theta) - z_seat for a compliant seat at x = p; a rigid seat is a point
mass on the body: M gains m_s b b^T with b = (1, p) on (z, theta).  Outputs (per metre of
road): heave and pitch accelerations, the body's at each axle z'' + x_i theta'', the travel
delta_i [m], the tyre force per wheel k_t (z_r - z_u) + c_t (z_r' - z_u') [N] and, with a
seat, seat_accel_z (z_seat'', or the body point's for a rigid seat) and seat_accel_x =
height theta'' (ISO 2631-1 clause 5 axes, as the closed forms).
"""

from __future__ import annotations

import numpy as np

from .._jax import jnp
from ..errors import SuspoptError, check_finite, check_nonnegative, check_positive
from .linear import Field, Output, SecondOrder
from .vehicle import (
    HALF_CAR_DATA_RANGES,
    QUARTER_CAR_RANGES,
    SEAT_HEIGHT_NOTE,
    VEHICLE_RANGES,
    check_range,
)

__all__ = ["HALF_CAR_FIELDS", "HALF_CAR_DYNAMICS", "HALF_CAR_EXPOSURE", "KIND_FIELDS",
           "SUSPENSION_FIELDS", "SEAT_DESIGN_FIELDS", "default_half_car_box",
           "half_car_plan_facts",
           "HALF_CAR_OUTPUTS", "HALF_CAR_UNITS", "check_half_car_field", "HALF_CAR_OPTIMISE",
           "check_half_car_field_name"]

#: Output names and their units (per metre of road displacement in the responses).
HALF_CAR_OUTPUTS = {
    "heave_accel": "m/s^2", "pitch_accel": "rad/s^2",
    "front_body_accel": "m/s^2", "rear_body_accel": "m/s^2",
    "front_travel": "m", "rear_travel": "m",
    "front_tyre_force": "N", "rear_tyre_force": "N",
    "seat_accel_z": "m/s^2", "seat_accel_x": "m/s^2",
}

#: Unit of each HalfCar field.
HALF_CAR_UNITS = {
    "sprung_mass": "kg", "pitch_inertia": "kg m^2", "cog_to_front_axle": "m",
    "cog_to_rear_axle": "m",
    "front_unsprung_mass": "kg", "rear_unsprung_mass": "kg",
    "front_spring_stiffness": "N/m", "rear_spring_stiffness": "N/m",
    "front_damping": "Ns/m", "rear_damping": "Ns/m",
    "front_tyre_stiffness": "N/m", "rear_tyre_stiffness": "N/m",
    "front_tyre_damping": "Ns/m", "rear_tyre_damping": "Ns/m",
    "seat_mass": "kg", "seat_stiffness": "N/m", "seat_damping": "Ns/m",
    "seat_position": "m", "seat_height": "m",
}
_NONNEG = {"front_damping", "rear_damping", "front_tyre_damping", "rear_tyre_damping",
           "seat_damping"}
_SIGNED = {"seat_position", "seat_height"}
#: Physical range of the whole-body fields (per-wheel fields use QUARTER_CAR_RANGES).
_BODY_RANGES = {"sprung_mass": VEHICLE_RANGES["total_sprung_mass"],
                "pitch_inertia": HALF_CAR_DATA_RANGES["pitch_inertia"],
                "cog_to_front_axle": (1e-3, 30.0), "cog_to_rear_axle": (1e-3, 30.0),
                "seat_mass": HALF_CAR_DATA_RANGES["seat.mass"],
                "seat_stiffness": HALF_CAR_DATA_RANGES["seat.stiffness"],
                "seat_damping": HALF_CAR_DATA_RANGES["seat.damping"],
                "seat_height": HALF_CAR_DATA_RANGES["seat.height"]}


def _wheel_range(name: str):
    """QUARTER_CAR_RANGES of a per-wheel field ("front_damping" -> "damping")."""
    return QUARTER_CAR_RANGES[name.split("_", 1)[1]]


def check_half_car_field(name: str, value) -> None:
    """One HalfCar field's sign and physical range (the seat's position: by the HalfCar)."""
    unit = HALF_CAR_UNITS[name]
    if name in _SIGNED:
        check_finite(name, value, f" [{unit}]")
    else:
        (check_nonnegative if name in _NONNEG else check_positive)(name, value, f" [{unit}]")
    if name == "seat_position":  # between the axles: the HalfCar checks it
        return
    lo_hi = _BODY_RANGES.get(name) or _wheel_range(name)
    check_range(name, value, *lo_hi, unit, SEAT_HEIGHT_NOTE if name == "seat_height" else "")



def _wheel(name, front, rear, unit, key):
    return {f"{axle}_{name}": Field(d, unit, QUARTER_CAR_RANGES[key])
            for axle, d in (("front", front), ("rear", rear))}


#: Every field with its unit and physical range (defaults: the reference car; they only
#: serve :class:`~suspopt.models.linear.LinearModel`'s probe, a HalfCar is always built
#: from its arguments).  The seat's position is checked between the axles by the HalfCar.
HALF_CAR_FIELDS = {
    "sprung_mass": Field(1675.0, "kg", VEHICLE_RANGES["total_sprung_mass"]),
    "pitch_inertia": Field(2876.0, "kg m^2", HALF_CAR_DATA_RANGES["pitch_inertia"]),
    "cog_to_front_axle": Field(1.07, "m", (1e-3, 30.0)),
    "cog_to_rear_axle": Field(1.605, "m", (1e-3, 30.0)),
    **_wheel("unsprung_mass", 46.25, 46.25, "kg", "unsprung_mass"),
    **_wheel("spring_stiffness", 30800.0, 29900.0, "N/m", "spring_stiffness"),
    **_wheel("damping", 4500.0, 3500.0, "Ns/m", "damping"),
    **_wheel("tyre_stiffness", 230000.0, 230000.0, "N/m", "tyre_stiffness"),
    **_wheel("tyre_damping", 0.0, 0.0, "Ns/m", "tyre_damping"),
    "seat_mass": Field(80.0, "kg", HALF_CAR_DATA_RANGES["seat.mass"]),
    "seat_stiffness": Field(50000.0, "N/m", HALF_CAR_DATA_RANGES["seat.stiffness"]),
    "seat_damping": Field(1000.0, "Ns/m", HALF_CAR_DATA_RANGES["seat.damping"]),
    "seat_position": Field(0.0, "m", (-30.0, 30.0)),
    "seat_height": Field(0.6, "m", HALF_CAR_DATA_RANGES["seat.height"]),
}
_SEAT = ("seat_mass", "seat_stiffness", "seat_damping", "seat_position", "seat_height")
#: The fields of each seat kind (static: the kind is the model's structure).
KIND_FIELDS = {
    "none": tuple(k for k in HALF_CAR_FIELDS if k not in _SEAT),
    "rigid": tuple(k for k in HALF_CAR_FIELDS if k not in ("seat_stiffness", "seat_damping")),
    "compliant": tuple(HALF_CAR_FIELDS),
}


def _dynamics(p, kind: str, xp=jnp) -> SecondOrder:
    """M, C, K, K_r, C_r and the outputs of one design (module docstring); ``xp`` numpy
    for concrete fields: the same operations in the same order on the host, none compiled.
    Products and sums only, each rounded as JAX's eager operation is: bitwise the numbers
    of ``xp=jnp`` (tests/test_host_dynamics.py); a division would not be (XLA's eager
    divide and numpy's differ by an ulp)."""
    n = 5 if kind == "compliant" else 4
    eye = xp.eye(n)
    xs = (p["cog_to_front_axle"], -p["cog_to_rear_axle"])

    def body(x):
        return eye[0] + x * eye[1]

    e = [eye[2 + i] - body(xs[i]) for i in range(2)]
    g = [{k: p[f"{axle}_{k}"] for k in ("spring_stiffness", "damping", "tyre_stiffness",
                                        "tyre_damping", "unsprung_mass")}
         for axle in ("front", "rear")]
    stiff = sum(2.0 * g[i]["spring_stiffness"] * xp.outer(e[i], e[i])
                + 2.0 * g[i]["tyre_stiffness"] * xp.outer(eye[2 + i], eye[2 + i])
                for i in range(2))
    damp = sum(2.0 * g[i]["damping"] * xp.outer(e[i], e[i])
               + 2.0 * g[i]["tyre_damping"] * xp.outer(eye[2 + i], eye[2 + i])
               for i in range(2))
    diag = [p["sprung_mass"], p["pitch_inertia"], 2.0 * g[0]["unsprung_mass"],
            2.0 * g[1]["unsprung_mass"]] + ([p["seat_mass"]] if kind == "compliant" else [])
    mass = xp.diag(xp.stack([xp.asarray(v, dtype=xp.float64) for v in diag]))
    seat_point = None if kind == "none" else body(p["seat_position"])
    if kind == "rigid":
        mass = mass + p["seat_mass"] * xp.outer(seat_point, seat_point)
    if kind == "compliant":
        es = seat_point - eye[4]
        stiff = stiff + p["seat_stiffness"] * xp.outer(es, es)
        damp = damp + p["seat_damping"] * xp.outer(es, es)
    kt = xp.stack([g[i]["tyre_stiffness"] for i in range(2)])
    ct = xp.stack([g[i]["tyre_damping"] for i in range(2)])
    hops = eye[2:4].T                                   # (n, 2): u_i as columns
    outputs = _outputs(kind, eye, e, xs, kt, ct, p, seat_point, xp)
    return SecondOrder(mass, damp, stiff, 2.0 * hops * kt, 2.0 * hops * ct, outputs)


def _outputs(kind, eye, e, xs, kt, ct, p, seat_point, xp) -> dict:
    wheel_eye = xp.eye(2)
    out = {"heave_accel": Output("m/s^2", acceleration=eye[0]),
           "pitch_accel": Output("rad/s^2", acceleration=eye[1])}
    for i, axle in enumerate(("front", "rear")):
        out[f"{axle}_body_accel"] = Output("m/s^2", acceleration=eye[0] + xs[i] * eye[1])
    for i, axle in enumerate(("front", "rear")):
        out[f"{axle}_travel"] = Output("m", displacement=e[i])
    for i, axle in enumerate(("front", "rear")):
        out[f"{axle}_tyre_force"] = Output("N", displacement=-kt[i] * eye[2 + i],
                                           velocity=-ct[i] * eye[2 + i],
                                           road_displacement=kt[i] * wheel_eye[i],
                                           road_velocity=ct[i] * wheel_eye[i])
    if kind != "none":
        z = eye[4] if kind == "compliant" else seat_point
        out["seat_accel_z"] = Output("m/s^2", acceleration=z)
        out["seat_accel_x"] = Output("m/s^2", acceleration=p["seat_height"] * eye[1])
    return out


def _dynamics_none(p):
    return _dynamics(p, "none")


def _dynamics_rigid(p):
    return _dynamics(p, "rigid")


def _dynamics_compliant(p):
    return _dynamics(p, "compliant")


# one design's dynamics of concrete fields, on the host (LinearModel.second_order)
_dynamics_none.host = lambda p: _dynamics(p, "none", np)
_dynamics_rigid.host = lambda p: _dynamics(p, "rigid", np)
_dynamics_compliant.host = lambda p: _dynamics(p, "compliant", np)


#: One module-level function per seat kind: the same object for every HalfCar of a kind, so
#: jitted entry points compile once per kind and batch shape, not once per car.
HALF_CAR_DYNAMICS = {"none": _dynamics_none, "rigid": _dynamics_rigid,
                     "compliant": _dynamics_compliant}
#: Exposure axes per seat kind (EU 2002/44/EC Annex B, ISO 2631-1 Annex B, seated: the
#: directive measures at the seat surface): at the seat z (Wk, k = 1.0) and x (Wd, k = 1.4);
#: without a seat, where the quarter car's front corner reads it, the body above the front
#: axle (Wk, 1.0), and the x axis is reported as 0 (:func:`half_car_plan_facts`).
HALF_CAR_EXPOSURE = {"none": {"z": ("front_body_accel", "Wk", 1.0)},
                     "rigid": {"z": ("seat_accel_z", "Wk", 1.0),
                               "x": ("seat_accel_x", "Wd", 1.4)}}
HALF_CAR_EXPOSURE["compliant"] = HALF_CAR_EXPOSURE["rigid"]

#: The 4-D design of a half car's codesign: front and rear spring [N/m] and damper [Ns/m]
#: per wheel.
SUSPENSION_FIELDS = ("front_spring_stiffness", "front_damping", "rear_spring_stiffness",
                     "rear_damping")
#: The seat's two design fields [N/m], [Ns/m] (6-D with the suspension).
SEAT_DESIGN_FIELDS = ("seat_stiffness", "seat_damping")


def default_half_car_box(hc, seat: bool = False) -> dict:
    """0.5x-2x the nominal springs, 1000-9000 Ns/m dampers (the report's box per corner);
    with ``seat`` also 0.25x-2x the seat spring and 100-3000 Ns/m seat damping [SI]."""
    box = {"front_spring_stiffness": (0.5 * float(hc.front_spring_stiffness),
                                      2.0 * float(hc.front_spring_stiffness)),
           "front_damping": (1000.0, 9000.0),
           "rear_spring_stiffness": (0.5 * float(hc.rear_spring_stiffness),
                                     2.0 * float(hc.rear_spring_stiffness)),
           "rear_damping": (1000.0, 9000.0)}
    if seat:
        box["seat_stiffness"] = (0.25 * float(hc.seat_stiffness), 2.0 * float(hc.seat_stiffness))
        box["seat_damping"] = (100.0, 3000.0)
    return box


def half_car_plan_facts(hc, kind: str) -> dict:
    """The half car's :class:`~suspopt.models.linear.PlanFacts` fields for one design of seat
    ``kind``: its plans report both seat axes (x = 0 without a seat, where the exposure is
    the front body's), a codesign designs the suspension (and a compliant seat's spring and
    damper) in :func:`default_half_car_box`."""
    return {"label": "half-car", "who": "the half car", "reported_axes": ("z", "x"),
            "exposure_point": "front body (no seat)" if kind == "none" else "seat",
            "method_axes": "the seat's axes",
            "design_fields": SUSPENSION_FIELDS + (SEAT_DESIGN_FIELDS if kind == "compliant"
                                                  else ()),
            "design_box": default_half_car_box(hc)}


#: What the optimisers take for an argument not given
#: (:meth:`~suspopt.models.linear.LinearModel.optimise_defaults`): the front damper, the
#: body over a damper's axle (the seat for its own), the front axle's spring and damper
#: and its body against its tyre, every output but heave and pitch shown with a front.
HALF_CAR_OPTIMISE = {
    "field": "front_damping",
    "objective": {"front_damping": "front_body_accel", "rear_damping": "rear_body_accel",
                  "seat_damping": "seat_accel_z"},
    "study_fields": ("front_damping", "rear_damping", "seat_damping"),
    "box": ("front_spring_stiffness", "front_damping"),
    "objectives": ("front_body_accel", "front_tyre_force"),
    "shown": {"none": tuple(o for o in HALF_CAR_OUTPUTS if o.startswith(("front", "rear")))},
}
HALF_CAR_OPTIMISE["shown"]["rigid"] = HALF_CAR_OPTIMISE["shown"]["compliant"] = tuple(
    o for o in HALF_CAR_OUTPUTS if o.startswith(("front", "rear", "seat")))


def check_half_car_field_name(name, kind: str) -> str:
    """``name`` if a half car with a seat of ``kind`` has that field, else SuspoptError
    saying why (unknown, or a seat's field the seat lacks)."""
    if not isinstance(name, str) or name not in HALF_CAR_FIELDS:
        raise SuspoptError(f"field = {name!r} is not a field of HalfCar; its fields are "
                           f"{', '.join(KIND_FIELDS[kind])}")
    if name not in KIND_FIELDS[kind]:
        need = "a compliant seat (seat_stiffness given)" if name in (
            "seat_stiffness", "seat_damping") else "a seat (seat_mass given)"
        raise SuspoptError(f"field = {name!r} needs {need}; this HalfCar does not have it "
                           f"(seat: {kind}); its fields are {', '.join(KIND_FIELDS[kind])}")
    return name
