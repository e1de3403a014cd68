"""A compiled model's dynamics on a padded batch (models/batched_dynamics.py, issue 19: one compile
for a single design and a batch of up to 8): each design's matrices and its
second-order form are bit for bit those of the unpadded compiled call."""

import jax
import numpy as np
import pytest

import suspopt as so
from suspopt.models import batched_dynamics as bd
from suspopt.models import linear

SEAT = so.Seat(mass=80.0, stiffness=50000.0, damping=1000.0, position=0.3, height=0.6,
               lateral_position=0.35)


@pytest.fixture(scope="module")
def car():
    return so.reference_car().full_car(roll_inertia=550.0, front_track=1.5, rear_track=1.5,
                                       seat=SEAT)


def _unpadded(model):
    """The matrices as main computed them: one compiled call at the batch's own shape."""
    names, _units, n = model._probe()
    key = (model._dynamics, names, n, len(model.wheels), model.shape)
    with jax.enable_x64(True):
        return linear.Matrices(*bd.arrays_builder(*key)(dict(model.values)))


def _leaves_equal(a, b):
    la, ta = jax.tree_util.tree_flatten(a)
    lb, tb = jax.tree_util.tree_flatten(b)
    assert ta == tb
    for x, y in zip(la, lb, strict=True):
        x, y = np.asarray(x), np.asarray(y)
        assert x.dtype == y.dtype == np.float64
        assert x.shape == y.shape
        assert np.array_equal(x, y), np.max(np.abs(x - y))


@pytest.mark.parametrize("shape", [(), (1,), (3,), (2, 4), (9,)])
def test_padded_matrices_equal_unpadded_bit_for_bit(car, shape):
    rng = np.random.default_rng(len(shape) + sum(shape))
    vals = {k: np.asarray(car.values[k]) * rng.uniform(0.7, 1.3, shape)
            for k in car.fields if k.endswith(("stiffness", "damping", "mass"))}
    model = car.replace(**vals)
    assert bd.dynamics_batch_size(max(int(np.prod(shape)), 1)) in (8, 16)
    _leaves_equal(model.matrices(), _unpadded(model))
    # the first design's second-order form: the dynamics called on it (as before)
    with jax.enable_x64(True):
        p = {k: jax.numpy.reshape(jax.numpy.asarray(v), (-1,))[0]
             for k, v in model.values.items()}
        direct = model._dynamics(p)
    _leaves_equal(model.second_order(), direct)


def test_padded_sizes():
    assert [bd.dynamics_batch_size(n) for n in (1, 5, 8, 9, 100, 4096, 5000)] == \
        [8, 8, 8, 16, 128, 4096, 5000]
    assert [bd.power_of_two_at_least(n, 1024) for n in (1, 1024, 1025, 4991)] == \
        [1024, 1024, 2048, 8192]
