"""The half car for the optimisers: mean squares with exact derivatives along design fields.

:func:`half_car_ms_jvp` is the kernel of the half-car Pareto front
(:mod:`suspopt.optimise.half_car_front`) and optimal damping
(:mod:`suspopt.optimise.half_car_damping`): the mean squares of Eq. 26 with the
wheelbase delay (:func:`suspopt.spectra.half_car.half_car_mean_squares`,
the one engine's jitted, differentiable kernel) at designs that differ from a
base HalfCar in a few fields, and their directional derivatives along given
tangents by forward-mode JAX (``jax.jvp``: exact derivatives of the
quadrature, not finite differences).  The other helpers validate what the
optimisers name: outputs and their weightings, the field optimised.

Everything here is model-side arithmetic; the optimisers decide where to
evaluate it.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from .._jax import jax, jnp, x64
from ..errors import SuspoptError
from ..models.half_car import HALF_CAR_OUTPUTS, HalfCar, check_half_car_output
from ..spectra.polynomial import polynomial_mean_squares as half_car_mean_squares
from ..spectra.registry import normalise_weighting
from .design import FieldDesign

__all__ = ["HalfCarDesign", "half_car_ms_jvp", "check_half_car_objective", "weighting_of",
           "weighting_mapping", "shown_outputs", "flat_designs", "DAMPING_FIELDS",
           "SHOWN_OUTPUTS"]

#: The dampers :func:`suspopt.optimal_damping` may optimise on a HalfCar, and the
#: objective of each when none is named (the body over that axle, the seat).
DAMPING_FIELDS = {"front_damping": "front_body_accel", "rear_damping": "rear_body_accel",
                  "seat_damping": "seat_accel_z"}

#: Outputs shown with every half-car front (the seat's too for a car with a seat).
SHOWN_OUTPUTS = ("front_body_accel", "rear_body_accel", "front_tyre_force", "rear_tyre_force",
                 "front_travel", "rear_travel")


@functools.partial(jax.jit, static_argnames=("fields", "outputs", "weightings"))
def half_car_ms_jvp(x, tangents, hc, road, speed, omega, weights, fields, outputs,
                    weightings):
    """Mean squares at designs x and their derivatives along each tangent (pure jax, jitted).

    The designs are ``hc`` with ``fields`` replaced by ``x[..., i]``;
    E[y^2] = sum_i |W_i|^2 |H_y(j omega_i)|^2 G_zr(omega_i; v) w_i with the
    wheelbase delay (the report's Eq. 26; :func:`~suspopt.spectra.half_car.
    half_car_mean_squares`), and d E[y^2] along tangent t is ``jax.jvp`` of it
    in direction t (the same t for every design of the batch, so that a batch
    of independent designs gets each its own derivative).  A kernel: call it
    inside ``@x64``.

    Parameters
    ----------
    x : array (..., n_fields)
        Values of ``fields`` [SI] (a batch along the leading axes).
    tangents : array (n_tangents, n_fields)
        Directions [SI]; the identity gives the Jacobian of one design.
    hc : HalfCar
        Base design; ``road``, ``speed`` [m/s], ``omega`` [rad/s] and
        ``weights`` the road, speed and quadrature rule (as
        ``half_car_mean_squares``).
    fields, outputs, weightings : tuple of str
        Field names, checked output names and one weighting name or None each.

    Returns
    -------
    (values, derivatives)
        values (batch..., n_outputs) [unit^2]; derivatives (batch...,
        n_outputs, n_tangents) [unit^2 per SI unit of the tangent].
    """

    def mean_squares_at(xx):
        h = dataclasses.replace(hc, **{f: xx[..., i] for i, f in enumerate(fields)})
        return jnp.stack(half_car_mean_squares(h, road, speed, omega, weights, outputs,
                                               weightings), axis=-1)

    def along(t):
        return jax.jvp(mean_squares_at, (x,), (jnp.broadcast_to(t, x.shape),))

    return jax.vmap(along, out_axes=(None, -1))(tangents)


def check_half_car_objective(hc: HalfCar, name, what: str = "objective") -> str:
    """``name`` if ``hc`` has that output, else a SuspoptError naming ``what`` and why."""
    try:
        return check_half_car_output(hc, name)
    except SuspoptError as exc:
        raise SuspoptError(f"{what}: {exc}") from None


def weighting_of(hc: HalfCar, weighting, outputs) -> tuple:
    """One ISO 2631-1 weighting name or None per output (one name for every m/s^2
    output, or a mapping output -> name: :func:`~suspopt.spectra.half_car.normalise_weighting`)."""
    return normalise_weighting(weighting, tuple(outputs), hc)


def weighting_mapping(outputs, weightings) -> dict[str, str] | None:
    """The mapping output -> name of the weighted ones among ``outputs`` (None if none is)."""
    named = {o: w for o, w in zip(outputs, weightings, strict=True) if w is not None}
    return named or None


def shown_outputs(hc: HalfCar) -> tuple[str, ...]:
    """:data:`SHOWN_OUTPUTS`, and the seat's outputs for a car with a seat."""
    seat = ("seat_accel_z", "seat_accel_x") if hc.seat_kind != "none" else ()
    return tuple(o for o in HALF_CAR_OUTPUTS if o in SHOWN_OUTPUTS or o in seat)


def flat_designs(hc: HalfCar, columns) -> HalfCar:
    """``hc`` with the given fields replaced by 1-D columns field -> values [SI] (validated)."""
    return hc.replace(**{f: np.asarray(v, dtype=np.float64).reshape(-1)
                         for f, v in columns.items()})


class HalfCarDesign(FieldDesign):
    """:class:`~suspopt.optimise.design.FieldDesign` of a HalfCar: :func:`half_car_ms_jvp`.

    Parameters
    ----------
    hc : HalfCar
        Base designs [SI]; its batch with the road's and speed's is ``batch_shape``.
    road, speed, grid
        Road, speed [m/s] (may be an array broadcasting with the batch) and rule.
    weighting : str, mapping or None
        As :func:`weighting_of`.
    batch_shape : tuple
        :func:`~suspopt.spectra.half_car.half_car_batch_shape` of the designs.
    """

    def __init__(self, hc: HalfCar, road, speed, grid, weighting, batch_shape=()):
        self.hc, self.road, self.speed, self.grid = hc, road, speed, grid
        self.weighting, self.batch_shape = weighting, tuple(batch_shape)
        self._weightings: dict[tuple, tuple] = {}

    @x64
    def kernel(self, x, tangents, fields, outputs):
        outputs = tuple(outputs)
        if outputs not in self._weightings:
            self._weightings[outputs] = weighting_of(self.hc, self.weighting, outputs)
        ms, der = half_car_ms_jvp(jnp.asarray(x), jnp.asarray(tangents), self.hc, self.road,
                                  jnp.asarray(self.speed), jnp.asarray(self.grid.omega),
                                  jnp.asarray(self.grid.weights), tuple(fields), outputs,
                                  self._weightings[outputs])
        return np.asarray(ms), np.array(der)
