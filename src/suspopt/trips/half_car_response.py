"""The half car's mean squares per segment kind on a fixed rule, with rigorous speed-cell bounds.

On a fixed quadrature rule (nodes omega_k, weights w_k) the half car's mean square of an
output y with weighting W (:mod:`suspopt.spectra.half_car`; the report's Eq. 26 with the
wheelbase delay tau = L / v) is

    E[y^2](v) = f sum_k w_k |W_k|^2 G_zr(omega_k; v) (A_k + C_re,k cos th_k - C_im,k sin th_k)

with th_k = theta_k = omega_k L / v and A_k, C_re,k, C_im,k of
:func:`~suspopt.spectra.half_car.gain_parts` at omega_k: numbers that do NOT depend on the
speed (the polynomials N_f, N_r, Delta are evaluated at the fixed nodes).  On a power-law
road G_zr = Phi omega^(-w) v^(w-1) (:class:`~suspopt.roads.psd.PowerLawRoad`), so v enters each
node's term only through v^(w-1) and the phase theta_k.  Write the bracket
B_k = A_k + R_k cos(theta_k + beta_k) (R_k = |C_k| <= A_k, so B_k >= 0, it is |H|^2).

**Bounds on a speed cell** [v_a, v_b] (:meth:`HalfCarResponse.bounds`): theta_k lies in
[omega_k L / v_b, omega_k L / v_a], on which cos and sin have exact ranges
(:func:`cos_range`); v^(w-1) lies between its end values; every term is the product of a
non-negative factor and B_k >= 0, so interval arithmetic (Moore, Interval Analysis, 1966)
gives lower and upper bounds of E[y^2] on the cell, and of its derivative in x = ln v,
d/dx [v^e B_k] = v^e (e B_k + theta_k R_k sin(theta_k + beta_k)).  These bounds are of
the sum as evaluated (rounding aside), not of an interpolant, and shrink linearly with
the cell.

**The rule** of a kind is :func:`~suspopt.spectra.half_car.half_car_grid` of its lowest
speed (it resolves the delay's oscillation at every faster speed too), zero-weight
padding nodes dropped; over 1-40 m/s it agrees with ``so.mean_square`` on its own
default rule to ~1e-9 relative (both within
:data:`~suspopt.spectra.half_car.MEASURED_ERROR` of the converged value;
tests/test_half_car_trips.py).
"""

from __future__ import annotations

import numpy as np

from .._jax import jax, jnp, x64
from ..metrics.iso2631 import weighting_magnitude_squared
from ..models.half_car import polynomial_coefficients
from ..models.vehicle import GRAVITY
from ..spectra.polynomial import gain_parts, half_car_grid
from .rule_response import (
    Channel,
    RuleKind,
    RuleResponse,
    check_power_law,
    cos_range,
    interval_product,
    road_factor,
)

#: :func:`~suspopt.spectra.half_car.gain_parts` compiled once per rule size (eagerly each of
#: its array operations compiled on its own: some 30 compiles a segment's rule).
_gain_parts_jit = jax.jit(gain_parts)

__all__ = ["Channel", "HalfCarResponse", "cos_range", "static_axle_loads",
           "HALF_CAR_MIN_SPEED", "interval_product"]

#: Lowest speed a half-car plan considers [m/s] (the default rule is validated 1-40 m/s).
HALF_CAR_MIN_SPEED = 1.0

_TWO_PI = 2.0 * np.pi


def static_axle_loads(hc) -> tuple[float, float]:
    """Static load of one front and one rear wheel [N] (statics of the rigid body).

    (M b / (2 L) + m_seat (b + p) / (2 L) + m_uf) g and (M a / (2 L) + m_seat (a - p) /
    (2 L) + m_ur) g: the body and seat weight shared by the axles by moments about the
    other axle, two wheels per axle.  Without a seat the front value is the quarter-car
    corner's (m_s + m_u) g (:attr:`suspopt.models.vehicle.QuarterCar.static_wheel_load`).
    """
    a, b = float(hc.cog_to_front_axle), float(hc.cog_to_rear_axle)
    L, M = a + b, float(hc.sprung_mass)
    ms = 0.0 if hc.seat_mass is None else float(hc.seat_mass)
    p = float(hc.seat_position)
    front = (M * b / (2 * L) + ms * (b + p) / (2 * L) + float(hc.front_unsprung_mass)) * GRAVITY
    rear = (M * a / (2 * L) + ms * (a - p) / (2 * L) + float(hc.rear_unsprung_mass)) * GRAVITY
    return front, rear


class HalfCarResponse(RuleResponse):
    """Mean squares of ``channels`` of one half car per segment kind (module notes): a
    :class:`~.rule_response.RuleResponse` of one wheel spacing, the wheelbase, its
    constants from the half car's transfer polynomials.

    Parameters
    ----------
    hc : HalfCar
        One design (scalar fields).
    roads : sequence of PowerLawRoad
        The road of each kind.
    v_lo : array (n_kinds,)
        Each kind's lowest speed [m/s]: its rule is ``half_car_grid(v_lo, L)``.
    channels : sequence of Channel
    band : (float, float)
        The rule's band [Hz], default the report's 0.1-50 Hz.
    """

    @x64
    def __init__(self, hc, roads, v_lo, channels, band=(0.1, 50.0)):
        channels = tuple(channels)
        L = float(hc.wheelbase)
        names = tuple(dict.fromkeys(c.output for c in channels))
        coefs = dict(zip(names, polynomial_coefficients(hc, names), strict=True))
        kinds = []
        for road, v in zip(roads, np.asarray(v_lo, float), strict=True):
            check_power_law(road, "the half car's speed plan")
            grid = half_car_grid(float(v), L, *band)
            keep = np.asarray(grid.weights) > 0
            omega = np.asarray(grid.omega)[keep]
            g, e = road_factor(road, omega, np.asarray(grid.weights)[keep])
            a, r, beta = [], [], []
            for ch in channels:
                av, cr, ci = (np.asarray(x) for x in _gain_parts_jit(coefs[ch.output],
                                                                     jnp.asarray(omega)))
                wsq = np.asarray(weighting_magnitude_squared(ch.weighting, omega / _TWO_PI))
                a.append(ch.factor * wsq * av)
                r.append(ch.factor * wsq * np.hypot(cr, ci))
                beta.append(np.arctan2(ci, cr))
            kinds.append(RuleKind((omega * L)[None, :], g, e, np.array(a),
                                  np.array(r)[:, None, :], np.array(beta)[:, None, :],
                                  int(omega.size)))
        super().__init__(channels, kinds)
