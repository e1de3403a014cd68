"""Models shared by several test files: one definition each, so that the jitted kernels
the files compile for them are the same XLA programs (one compile per run: the run's
persistent compilation cache, tests/conftest.py, serves the other files and workers).

A model's dynamics function is part of the jit cache key, and two functions written
differently (``0.0`` here, ``0.0 * m`` there) lower to different programs: a test file
that wants the seated quarter car takes it from here rather than writing its own.
"""

import functools

import jax.numpy as jnp

import suspopt as so

#: The seated quarter car's fields (issue 17's contract example).
SEATED_FIELDS = {"sprung_mass": so.Field(400.0, "kg"), "unsprung_mass": so.Field(45.0, "kg"),
                 "spring_stiffness": so.Field(20000.0, "N/m"),
                 "damping": so.Field(1500.0, "N s/m", bounds=(0.0, 1e5)),
                 "tyre_stiffness": so.Field(230000.0, "N/m"),
                 "seat_mass": so.Field(80.0, "kg"),
                 "seat_stiffness": so.Field(60000.0, "N/m"),
                 "seat_damping": so.Field(1200.0, "N s/m", bounds=(0.0, 1e5))}


def seated_quarter_car(p, x_row=None):
    """Issue 17's contract example, q = (z_u, z_s, z_c); ``x_row``: the row (in q'') of an
    extra fore-aft output ``seat_accel_x``."""
    ms, mu, mc = p["sprung_mass"], p["unsprung_mass"], p["seat_mass"]
    k, c, kt = p["spring_stiffness"], p["damping"], p["tyre_stiffness"]
    kc, cc = p["seat_stiffness"], p["seat_damping"]
    outputs = {"seat_accel_z": so.Output("m/s^2", acceleration=[0.0, 0.0, 1.0]),
               "body_accel": so.Output("m/s^2", acceleration=[0.0, 1.0, 0.0]),
               "travel": so.Output("m", displacement=[1.0, -1.0, 0.0]),
               "tyre_force": so.Output("N", displacement=[-kt, 0.0, 0.0],
                                       road_displacement=[kt])}
    if x_row is not None:
        outputs["seat_accel_x"] = so.Output("m/s^2", acceleration=x_row)
    return so.SecondOrder(
        mass=jnp.diag(jnp.stack([mu, ms, mc])),
        damping=jnp.array([[c, -c, 0.0], [-c, c + cc, -cc], [0.0, -cc, cc]]),
        stiffness=jnp.array([[k + kt, -k, 0.0], [-k, k + kc, -kc], [0.0, -kc, kc]]),
        road_stiffness=jnp.array([[kt], [0.0], [0.0]]),
        road_damping=jnp.zeros((3, 1)),
        outputs=outputs)


@functools.cache
def seated_with_x(x_gain: float):
    """The seated quarter car's dynamics with ``seat_accel_x`` = x_gain z_s'' (one function
    per gain: a model built from it twice has one jit cache key)."""
    return functools.partial(seated_quarter_car, x_row=[0.0, float(x_gain), 0.0])


@functools.cache
def seated_model():
    """The seated quarter car as a LinearModel, its z axis on ``seat_accel_z`` (Wk, k = 1):
    one immutable object for every file (one jit cache key)."""
    return so.LinearModel(seated_quarter_car, SEATED_FIELDS, [so.Wheel(position=0.0)],
                          exposure={"z": ("seat_accel_z", "Wk", 1.0)}, name="seated quarter car")
