"""A linear model's dynamics over a batch of designs, as the arrays of
:class:`~suspopt.models.linear.Matrices` (the engine's input; DESIGN.md, "Models").

Each design's second-order form M q'' + C q' + K q = K_r z_r + C_r z_r' and output rows
y = C_d q + C_v q' + C_a q'' + D_d z_r + D_v z_r' (Meirovitch, *Fundamentals of
Vibrations*, 2001, ch. 7) come from the model's ``dynamics(p)``; here they are mapped
over the flattened batch and stacked (data movement, no arithmetic of their own):

* :func:`batched_arrays` in jax (op by op for a user's dynamics, or traced), and
  :func:`arrays_builder` compiled once per jitted dynamics and batch shape;
* :func:`padded_second_order` and :func:`host_arrays` for a compiled dynamics with
  concrete fields: the batch padded to :func:`dynamics_batch_size` (a single design and up to
  8 share one compile: the full car's dynamics compiled once in the report, not three
  times; issue 19), stacked in numpy.  The dynamics are elementwise, so each design's
  numbers do not depend on the batch it is computed in (tests/test_linear_padding.py).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping

import numpy as np

from .._jax import jax, jit, jnp
from ..errors import SuspoptError

__all__ = ["MIN_PADDED", "MAX_PADDED", "power_of_two_at_least", "dynamics_batch_size",
           "stack_arrays", "batched_arrays", "arrays_builder", "padded_second_order",
           "host_arrays"]

#: Least and most designs of a padded batch (:func:`dynamics_batch_size`).
MIN_PADDED, MAX_PADDED = 8, 4096


def _f64(x):
    """``x`` as a float64 jax array."""
    return jnp.asarray(x, dtype=jnp.float64)


def stack_arrays(so2, names: tuple, n: int, wheels: int) -> tuple:
    """One design's SecondOrder as the ten arrays of Matrices (outputs in ``names`` order)."""
    rows = [so2.outputs[k].rows(n, wheels) for k in names]
    c_d, c_v, c_a, d_d, d_v = (jnp.stack([r[i] for r in rows]) for i in range(5))
    return (_f64(so2.mass), _f64(so2.damping), _f64(so2.stiffness),
            _f64(so2.road_stiffness), _f64(so2.road_damping), c_d, c_v, c_a, d_d, d_v)


def batched_arrays(dynamics, names, n, wheels, shape, values) -> tuple:
    """The arrays of every design: the dynamics mapped over the flattened batch."""
    flat = {k: jnp.reshape(jnp.broadcast_to(jnp.asarray(v, dtype=jnp.float64), shape),
                           (-1,)) for k, v in values.items()}

    def one(p):
        return stack_arrays(dynamics(p), names, n, wheels)

    mats = jax.vmap(one)(flat)
    return tuple(a.reshape(shape + a.shape[1:]) for a in mats)


@functools.lru_cache(maxsize=64)
def arrays_builder(dynamics, names, n, wheels, shape):
    """:func:`batched_arrays` of one jitted ``dynamics`` (the package's models) and batch
    shape as one compiled call (the stacking and reshaping around the dynamics are data
    movement: the same values as built op by op, without a compile per op)."""
    return jit(functools.partial(batched_arrays, dynamics, names, n, wheels, shape))


def power_of_two_at_least(n: int, least: int = 1) -> int:
    """The least power of two >= max(n, least) (padded sizes: few compiled shapes)."""
    return max(least, 1 << (max(int(n), 1) - 1).bit_length())


def dynamics_batch_size(n: int) -> int:
    """The batch size ``n`` designs are computed at by a compiled model's host path:
    :func:`power_of_two_at_least` (n, :data:`MIN_PADDED`) up to :data:`MAX_PADDED` designs,
    else n (few compiled shapes: a single design and a batch of 8 share one)."""
    return n if n > MAX_PADDED else power_of_two_at_least(n, MIN_PADDED)


@functools.lru_cache(maxsize=64)
def _vmapped_dynamics(dynamics):
    """A jitted ``dynamics`` mapped over a flat batch: one compile per batch size."""
    return jit(jax.vmap(dynamics))


def padded_second_order(dynamics, values: Mapping, shape: tuple):
    """The SecondOrder of every design of the batch ``shape`` (numpy leaves, a flat first
    axis), computed on a batch padded to :func:`dynamics_batch_size` with copies of the last
    design (their results dropped)."""
    n = math.prod(shape)
    size = dynamics_batch_size(n)

    def flat(v):
        v = np.broadcast_to(np.asarray(v, dtype=np.float64), shape).reshape(-1)
        return np.concatenate([v, np.broadcast_to(v[-1:], (size - n,))]) if size > n else v

    so2 = _vmapped_dynamics(dynamics)({k: flat(v) for k, v in values.items()})
    return jax.tree_util.tree_map(lambda a: np.asarray(a)[:n], so2)


def host_arrays(so2, names: tuple, n: int, wheels: int, shape, row_names) -> tuple:
    """:func:`batched_arrays` of a flat batch's numpy SecondOrder (:func:`padded_second_order`;
    ``row_names`` the Output rows in order): the same stacking, on the host (no compile
    per operation); device arrays by ``device_put`` (``jnp.asarray`` compiles a copy)."""
    b = np.shape(so2.mass)[0]
    rows = []
    for k in names:
        one = []
        for r in row_names:
            size = wheels if r.startswith("road") else n
            row = getattr(so2.outputs[k], r)
            row = np.zeros((b, size)) if row is None else np.asarray(row, dtype=np.float64)
            if row.shape != (b, size):
                raise SuspoptError(f"Output {r} has shape {row.shape[1:]}; a row of length "
                                   f"{size} is required")
            one.append(row)
        rows.append(one)
    parts = [so2.mass, so2.damping, so2.stiffness, so2.road_stiffness, so2.road_damping]
    parts += [np.stack([r[i] for r in rows], axis=1) for i in range(5)]
    return tuple(jax.device_put(np.asarray(a, dtype=np.float64).reshape(shape + a.shape[1:]))
                 for a in parts)
