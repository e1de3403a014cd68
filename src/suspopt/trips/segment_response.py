"""The quarter car's Wk-weighted mean square per segment kind, for :mod:`.lagrangian`.

a^2(v) = sum_k w_k |W_k H_k|^2 G_zr(omega_k; v) (the report's Eq. 26 on the quadrature
nodes omega_k, weights w_k > 0), and only the road factor G_zr(omega; v) =
Phi(omega / v) / v depends on the speed.  In x = ln v each node's term is
exp(ln Phi(omega_k e^(-x)) - x): on a power-law road Phi ~ Omega^(-w) it is one
exponential e^((w - 1) x); on a log-log table (:class:`~suspopt.road.TabulatedRoad`)
an exponential on each piece, with slope -(1 + s) for the table's log-log slope s.
Hence (the promises :class:`~.lagrangian.SegmentResponse` needs):

* d ln a^2 / d ln v lies in [-(1 + s_max), -(1 + s_min)] (a positive sum of terms
  each with a slope in that range); w - 1 on a power-law road;
* between the kinks a^2 is a positive sum of exponentials; term k has a kink where
  omega_k e^(-x) / 2 pi crosses a table node n_j, at x = ln(omega_k / 2 pi n_j), and its
  slope falls there by (s_left - s_right) when that is positive (a concave node).  The
  fall of d a^2 / dx over a cell is at most the sum over those kinks of
  T_k(x_a) e^(e_hi^+ delta) (s_left - s_right): :meth:`QuarterCarResponse.drops`.
"""

from __future__ import annotations

import numpy as np

from .._jax import jax, jnp, x64
from ..spectral import mean_squares, psd_kernel

__all__ = ["QuarterCarResponse", "road_key"]

_CHUNK = 8192


@jax.jit
def _ms_slope(qc, road, x, omega, weights):
    def f(x):
        return mean_squares(qc, road, jnp.exp(x), omega, weights, ("sprung_accel",), "Wk")[0]
    return jax.jvp(f, (x,), (jnp.ones_like(x),))


@jax.jit
def _node_terms(qc, road, v, omega, weights):
    return psd_kernel(qc, road, v, omega, ("sprung_accel",), "Wk")[0] * weights


def road_key(road):
    """A hashable key equal for equal roads (power law: its two numbers; table: its data)."""
    if getattr(road, "is_power_law", False) and np.ndim(road.waviness) == 0 \
            and np.ndim(road.severity) == 0:
        return ("power", float(road.severity), float(road.waviness))
    if hasattr(road, "spatial_frequency") and hasattr(road, "psd_values"):
        return ("table", np.asarray(road.spatial_frequency).tobytes(),
                np.asarray(road.psd_values).tobytes())
    return ("object", id(road))


def _road_facts(road):
    """(e_lo, e_hi, concave node log-frequencies, their slope falls) or None."""
    key = road_key(road)
    if key[0] == "power":
        e = float(road.waviness) - 1.0
        return e, e, np.empty(0), np.empty(0)
    if key[0] == "table":
        lx = np.log(np.asarray(road.spatial_frequency, float))
        s = np.diff(np.log(np.asarray(road.psd_values, float))) / np.diff(lx)
        fall = s[:-1] - s[1:]  # interior node j: s_left - s_right
        conc = fall > 0
        return -(1.0 + s.max()), -(1.0 + s.min()), lx[1:-1][conc], fall[conc]
    return None


class QuarterCarResponse:
    """:class:`~.lagrangian.SegmentResponse` of one quarter car on a road per row.

    Parameters
    ----------
    qc : QuarterCar
        One design (scalar fields).
    roads : sequence
        The road of each row (segment kind); equal roads share model calls.
    grid : FrequencyGrid
        Quadrature rule (positive weights).
    """

    def __init__(self, qc, roads, grid):
        self.qc = qc
        keys = [road_key(r) for r in roads]
        index = {}
        self.road_of_row = np.array([index.setdefault(k, len(index)) for k in keys])
        self.roads = [None] * len(index)
        for k, r in zip(keys, roads, strict=True):
            self.roads[index[k]] = r
        self.facts = [_road_facts(r) for r in self.roads]
        self.omega = jnp.asarray(grid.omega)
        self.weights = jnp.asarray(grid.weights)
        self.log_n = np.log(np.asarray(grid.omega) / (2.0 * np.pi))
        self.positive = bool(np.all(np.asarray(grid.weights) > 0))

    @x64
    def evaluate(self, rows, x):
        """(a^2 [m^2/s^4], d a^2 / d ln v) at speeds e^x [m/s]; x (n, m), rows (n,)."""
        x = np.asarray(x, float)
        a2, da2 = np.empty_like(x), np.empty_like(x)
        roads = self.road_of_row[np.asarray(rows)]
        for r in np.unique(roads):
            sel = roads == r
            flat = x[sel].ravel()
            out_v, out_d = np.empty_like(flat), np.empty_like(flat)
            for start in range(0, flat.size, _CHUNK):
                part = flat[start:start + _CHUNK]
                size = max(256, 1 << int(np.ceil(np.log2(part.size))))
                pad = np.concatenate([part, np.full(size - part.size, part[-1])])
                v, d = _ms_slope(self.qc, self.roads[r], jnp.asarray(pad), self.omega,
                                 self.weights)
                out_v[start:start + part.size] = np.asarray(v)[:part.size]
                out_d[start:start + part.size] = np.asarray(d)[:part.size]
            a2[sel], da2[sel] = out_v.reshape(-1, x.shape[1]), out_d.reshape(-1, x.shape[1])
        return a2, da2

    def slope_range(self, rows):
        """(e_lo, e_hi) per row: bounds of d ln a^2 / d ln v; None when one is unknown."""
        facts = [self.facts[r] for r in self.road_of_row[np.asarray(rows)]]
        if not self.positive or any(f is None for f in facts):
            return None
        return np.array([f[0] for f in facts]), np.array([f[1] for f in facts])

    @x64
    def drops(self, rows, xa, xb):
        """Upper bound on the total fall of d a^2 / d ln v at the kinks in [xa, xb]."""
        rows, xa, xb = np.asarray(rows), np.asarray(xa, float), np.asarray(xb, float)
        out = np.zeros(xa.shape)
        roads = self.road_of_row[rows]
        for r in np.unique(roads):
            _lo, e_hi, lx, fall = self.facts[r]
            if lx.size == 0:
                continue
            sel = np.nonzero(roads == r)[0]
            terms = np.asarray(_node_terms(self.qc, self.roads[r], jnp.asarray(np.exp(xa[sel])),
                                           self.omega, self.weights))
            cum = np.concatenate([np.zeros((sel.size, 1)), np.cumsum(terms, axis=1)], axis=1)
            lo = np.searchsorted(self.log_n, xa[sel, None] + lx[None, :], side="left")
            hi = np.searchsorted(self.log_n, xb[sel, None] + lx[None, :], side="right")
            i = np.arange(sel.size)[:, None]
            crossed = cum[i, hi] - cum[i, lo]
            growth = np.exp(max(e_hi, 0.0) * (xb[sel] - xa[sel]))
            out[sel] = growth * np.sum(crossed * fall[None, :], axis=1)
        return out
