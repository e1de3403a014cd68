"""One design's dynamics of concrete fields come from the host (numpy), bitwise the numbers
JAX's eager operations give: ``HalfCar.second_order()`` compiles nothing (it was ~30 eager
JAX operations, ~0.5-1.3 s of a process's first half-car plan or report)."""

import logging

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from suspopt.models.half_car_dynamics import HALF_CAR_DYNAMICS
from suspopt.models.seat import Seat

SEATS = {"none": None,
         "rigid": Seat(mass=80.0, stiffness=None, damping=0.0, position=0.3, height=0.6),
         "compliant": Seat(mass=80.0, stiffness=50000.0, damping=1000.0, position=0.3,
                           height=0.6)}


class _Compiles(logging.Handler):
    def __init__(self):
        super().__init__(logging.DEBUG)
        self.names = []

    def emit(self, record):
        message = record.getMessage()
        if message.startswith("Compiling "):
            self.names.append(message.split()[1])


@pytest.mark.parametrize("kind", list(SEATS))
def test_half_car_second_order_is_the_eager_jax_numbers_without_a_compile(car, kind):
    rng = np.random.default_rng(7)
    base = car.replace(seat=SEATS[kind]).half_car(pitch_inertia=2900.0)
    assert base.seat_kind == kind
    handler = _Compiles()
    logger = logging.getLogger("jax")
    logger.addHandler(handler)
    for _ in range(5):
        hc = base.replace(front_spring_stiffness=30800.0 * rng.uniform(0.6, 1.6),
                          rear_damping=2500.0 * rng.uniform(0.6, 1.6),
                          cog_to_front_axle=1.07 * rng.uniform(0.8, 1.2))
        with jax.log_compiles(True):
            host = hc.second_order()
        with jax.enable_x64(True):   # the path before: the dynamics as eager JAX operations
            p = {k: jnp.reshape(jnp.asarray(v), (-1,))[0] for k, v in hc.values.items()}
            eager = HALF_CAR_DYNAMICS[kind](p)
        got, tree = jax.tree_util.tree_flatten(host)
        want, want_tree = jax.tree_util.tree_flatten(eager)
        assert tree == want_tree
        for a, b in zip(got, want, strict=True):
            assert isinstance(a, jax.Array) and a.dtype == jnp.float64
            assert np.asarray(a).tobytes() == np.asarray(b).tobytes()
    logger.removeHandler(handler)
    assert handler.names == [], handler.names


def test_a_traced_half_car_still_takes_the_jax_dynamics(car):
    hc = car.half_car()

    @jax.jit
    def mass_trace(k):
        return hc.replace(front_spring_stiffness=k).second_order().stiffness.sum()

    with jax.enable_x64(True):
        assert float(mass_trace(30800.0)) == pytest.approx(
            float(np.asarray(hc.second_order().stiffness).sum()), rel=1e-12)
