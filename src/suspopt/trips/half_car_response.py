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

import dataclasses

import numpy as np

from .._jax import jax, jnp, x64
from ..errors import SuspoptError
from ..metrics.iso2631 import weighting_magnitude_squared
from ..models.half_car import polynomial_coefficients
from ..models.vehicle import GRAVITY
from ..spectra.half_car import gain_parts, half_car_grid

#: :func:`~suspopt.spectra.half_car.gain_parts` compiled once per rule size (eagerly each of
#: its array operations compiled on its own: some 30 compiles a segment's rule).
_gain_parts_jit = jax.jit(gain_parts)

__all__ = ["Channel", "HalfCarResponse", "cos_range", "static_axle_loads",
           "HALF_CAR_MIN_SPEED", "interval_product"]

#: Lowest speed a half-car plan considers [m/s] (the default rule is validated 1-40 m/s).
HALF_CAR_MIN_SPEED = 1.0

_TWO_PI = 2.0 * np.pi
_CHUNK = 1 << 20


@dataclasses.dataclass(frozen=True)
class Channel:
    """A mean square the plan uses: ``factor`` E[y^2] of ``output`` weighted ``weighting``.

    E.g. ("seat_accel_x", "Wd", 1.96): (1.4 a_wx)^2, the directive's x axis (ISO 2631-1
    Annex B, k_x = 1.4).
    """

    output: str
    weighting: str | None
    factor: float = 1.0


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


def cos_range(lo, hi):
    """Exact (min, max) of cos on [lo, hi] (arrays, lo <= hi)."""
    c_lo, c_hi = np.cos(lo), np.cos(hi)
    mn, mx = np.minimum(c_lo, c_hi), np.maximum(c_lo, c_hi)
    # k pi, the last multiple of pi <= hi, and (k - 1) pi: the extrema of cos that may
    # lie inside (cos(k pi) = 1 for even k, -1 for odd k)
    k = np.floor(hi * (1.0 / np.pi))
    top = k * np.pi >= lo
    both = (k - 1.0) * np.pi >= lo
    even = np.floor(0.5 * k) * 2.0 == k
    return (np.where((top & ~even) | (both & even), -1.0, mn),
            np.where((top & even) | (both & ~even), 1.0, mx))


def interval_product(a_lo, a_hi, b_lo, b_hi):
    """[a] x [b] in interval arithmetic (Moore 1966): (lo, hi)."""
    p = (a_lo * b_lo, a_lo * b_hi, a_hi * b_lo, a_hi * b_hi)
    return (np.minimum(np.minimum(p[0], p[1]), np.minimum(p[2], p[3])),
            np.maximum(np.maximum(p[0], p[1]), np.maximum(p[2], p[3])))


@dataclasses.dataclass
class _Kind:
    """One segment kind's fixed rule: per node phase omega L and road factor, per channel
    the constants a_k, R_k, beta_k (module notes)."""

    phi: np.ndarray
    g: np.ndarray
    e: float
    a: np.ndarray
    r: np.ndarray
    beta: np.ndarray
    nodes: int


class HalfCarResponse:
    """Mean squares of ``channels`` of one half car per segment kind (module notes).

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
        self.channels = tuple(channels)
        L = float(hc.wheelbase)
        names = tuple(dict.fromkeys(c.output for c in self.channels))
        coefs = dict(zip(names, polynomial_coefficients(hc, names), strict=True))
        self.kinds = []
        for road, v in zip(roads, np.asarray(v_lo, float), strict=True):
            if not (getattr(road, "is_power_law", False) and np.ndim(road.waviness) == 0
                    and np.ndim(road.severity) == 0):
                raise SuspoptError("the half car's speed plan needs scalar power-law roads "
                                   f"(PowerLawRoad); got {type(road).__name__}")
            grid = half_car_grid(float(v), L, *band)
            keep = np.asarray(grid.weights) > 0
            omega = np.asarray(grid.omega)[keep]
            wts = np.asarray(grid.weights)[keep]
            w = float(road.waviness)
            g = float(road.severity) * omega ** (-w) * wts
            a, r, beta = [], [], []
            for ch in self.channels:
                av, cr, ci = (np.asarray(x) for x in _gain_parts_jit(coefs[ch.output],
                                                                     jnp.asarray(omega)))
                wsq = np.asarray(weighting_magnitude_squared(ch.weighting, omega / _TWO_PI))
                a.append(ch.factor * wsq * av)
                r.append(ch.factor * wsq * np.hypot(cr, ci))
                beta.append(np.arctan2(ci, cr))
            self.kinds.append(_Kind(omega * L, g, w - 1.0, np.array(a), np.array(r),
                                    np.array(beta), int(omega.size)))

    def nodes(self, kind: int) -> int:
        """Quadrature nodes of a kind's rule."""
        return self.kinds[kind].nodes

    def evaluate(self, kind: int, v, channels=None):
        """(E [unit^2], dE / d ln v) of the channels (indices, default all) at speeds ``v``
        [m/s] (P,): (C, P) each."""
        k = self.kinds[kind]
        v = np.asarray(v, float).ravel()
        chans = range(len(self.channels)) if channels is None else list(channels)
        val = np.zeros((len(chans), v.size))
        der = np.zeros_like(val)
        step = max(1, _CHUNK // k.nodes)
        for s in range(0, v.size, step):
            vv = v[s:s + step, None]
            theta = k.phi[None, :] / vv
            ge = k.g[None, :] * vv ** k.e
            for c, ch in enumerate(chans):
                ang = theta + k.beta[ch]
                bra = k.a[ch] + k.r[ch] * np.cos(ang)
                val[c, s:s + step] = np.sum(ge * bra, axis=1)
                der[c, s:s + step] = np.sum(ge * (k.e * bra + theta * k.r[ch] * np.sin(ang)),
                                            axis=1)
        return val, der

    def bounds(self, kind: int, va, vb, derivative: bool = False, channels=None):
        """Rigorous bounds of the channels on speed cells [va, vb] [m/s] (P,) (module notes).

        ``channels``: indices of the channels wanted (default all).  Returns (lo, hi)
        (C, P) of E, and with ``derivative`` also (dlo, dhi) of dE / d ln v.
        """
        k = self.kinds[kind]
        va, vb = np.asarray(va, float).ravel(), np.asarray(vb, float).ravel()
        chans = range(len(self.channels)) if channels is None else list(channels)
        C = len(chans)
        out = [np.zeros((C, va.size)) for _ in range(4 if derivative else 2)]
        step = max(1, _CHUNK // (4 * k.nodes))
        for s in range(0, va.size, step):
            a_, b_ = va[s:s + step, None], vb[s:s + step, None]
            t_lo, t_hi = k.phi[None, :] / b_, k.phi[None, :] / a_
            p_a, p_b = k.g[None, :] * a_ ** k.e, k.g[None, :] * b_ ** k.e
            g_lo, g_hi = np.minimum(p_a, p_b), np.maximum(p_a, p_b)
            for c, ch in enumerate(chans):
                c_lo, c_hi = cos_range(t_lo + k.beta[ch], t_hi + k.beta[ch])
                b_lo = np.maximum(k.a[ch] + k.r[ch] * c_lo, 0.0)
                b_hi = k.a[ch] + k.r[ch] * c_hi
                out[0][c, s:s + step] = np.sum(g_lo * b_lo, axis=1)
                out[1][c, s:s + step] = np.sum(g_hi * b_hi, axis=1)
                if derivative:
                    # sin(u) = cos(u - pi/2)
                    s_lo, s_hi = cos_range(t_lo + k.beta[ch] - 0.5 * np.pi,
                                           t_hi + k.beta[ch] - 0.5 * np.pi)
                    q_lo, q_hi = interval_product(t_lo * k.r[ch], t_hi * k.r[ch], s_lo, s_hi)
                    e_lo, e_hi = (k.e * b_lo, k.e * b_hi) if k.e >= 0 else (k.e * b_hi,
                                                                            k.e * b_lo)
                    d_lo, d_hi = interval_product(g_lo, g_hi, e_lo + q_lo, e_hi + q_hi)
                    out[2][c, s:s + step] = np.sum(d_lo, axis=1)
                    out[3][c, s:s + step] = np.sum(d_hi, axis=1)
        return tuple(out)
