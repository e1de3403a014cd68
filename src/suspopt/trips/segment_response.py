"""The quarter car's Wk-weighted mean square per segment kind, for :mod:`.lagrangian`.

a^2(v) = sum_k w_k |W_k H_k|^2 G_zr(omega_k; v) (the report's Eq. 26 on the quadrature
nodes omega_k, weights w_k > 0), and only the road factor G_zr(omega; v) =
Phi(omega / v) / v depends on the speed.  In x = ln v each node's term is
exp(ln Phi(omega_k e^(-x)) - x): on a power-law road Phi ~ Omega^(-w) it is one
exponential e^((w - 1) x); on a log-log table (:class:`~suspopt.roads.psd.TabulatedRoad`)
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

from .._jax import jax, jit, jnp, x64
from ..roads.psd import PowerLawRoad, TabulatedRoad
from ..spectra.kernel import mean_squares, psd_kernel

__all__ = ["QuarterCarResponse", "road_key"]

_CHUNK = 32768


def _jvp_one(qc, road, x, omega, weights):
    def f(x):
        return mean_squares(qc, road, jnp.exp(x), omega, weights, ("sprung_accel",), "Wk")[0]
    return jax.jvp(f, (x,), (jnp.ones_like(x),))


def _pick(roads, i):
    return jax.tree_util.tree_map(lambda leaf: leaf[i], roads)


@jit
def _ms_slope(qc, roads, idx, x, omega, weights):
    """a^2 and d a^2 / d ln v, rows (road idx, x (P,)), roads stacked on axis 0."""
    return jax.vmap(lambda i, xi: _jvp_one(qc, _pick(roads, i), xi, omega, weights))(idx, x)


@jit
def _node_terms(qc, roads, idx, v, omega, weights):
    """Each quadrature node's term of a^2 at points (road idx, v) -> (P, N)."""
    return jax.vmap(lambda i, vi: psd_kernel(qc, _pick(roads, i), vi, omega,
                                             ("sprung_accel",), "Wk")[0] * weights)(idx, v)


def _pow2(n, least):
    return max(least, 1 << int(np.ceil(np.log2(max(n, 1)))))


def _stack(roads):
    return jax.tree_util.tree_map(lambda *xs: np.stack([np.asarray(v, float) for v in xs]),
                                  *roads)


def _points(idx, vals, size):
    """idx and vals padded to ``size`` with their last entry (few compiled shapes)."""
    pad = size - idx.size
    return (np.concatenate([idx, np.full(pad, idx[-1])]),
            np.concatenate([vals, np.full(pad, vals[-1])]))


def road_key(road):
    """A hashable key equal for equal roads (power law: its two numbers; table: its data)."""
    if getattr(road, "is_power_law", False) and np.ndim(road.waviness) == 0 \
            and np.ndim(road.severity) == 0:
        return ("power", float(road.severity), float(road.waviness))
    if hasattr(road, "spatial_frequency") and hasattr(road, "psd_values"):
        return ("table", np.asarray(road.spatial_frequency).tobytes(),
                np.asarray(road.psd_values).tobytes())
    return ("object", id(road))


def _unnamed(road, key):
    """The road under a fixed name (a name is static in the pytree: one compile per name)."""
    if key[0] == "power":
        return PowerLawRoad(key[1], key[2])
    if key[0] == "table":
        return TabulatedRoad(road.spatial_frequency, road.psd_values)
    return road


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
            self.roads[index[k]] = _unnamed(r, k)
        self.facts = [_road_facts(r) for r in self.roads]
        shape_key = [(type(r).__name__,) + tuple(np.shape(v) for v in
                                                 jax.tree_util.tree_leaves(r))
                     for r in self.roads]
        kinds = {}
        for r, k in enumerate(shape_key):
            kinds.setdefault(k, []).append(r)
        self.members = [np.array(m) for m in kinds.values()]
        self.stacks = [_stack([self.roads[r] for r in m]) for m in self.members]
        self.slot = np.zeros(len(self.roads), int)
        for m in self.members:
            self.slot[m] = np.arange(m.size)
        self.omega = np.asarray(grid.omega, float)  # numpy: converted under @x64
        self.weights = np.asarray(grid.weights, float)
        self.log_n = np.log(np.asarray(grid.omega) / (2.0 * np.pi))
        self.positive = bool(np.all(np.asarray(grid.weights) > 0))

    def _by_stack(self, rows):
        """For each stack of roads: (positions in rows, index of each in the stack)."""
        roads = self.road_of_row[np.asarray(rows)]
        for g, members in enumerate(self.members):
            pos = np.nonzero(np.isin(roads, members))[0]
            if pos.size:
                yield g, pos, self.slot[roads[pos]]

    @x64
    def evaluate(self, rows, x):
        """(a^2 [m^2/s^4], d a^2 / d ln v) at speeds e^x [m/s]; x (n, m), rows (n,)."""
        x = np.asarray(x, float)
        m = x.shape[1]
        a2, da2 = np.empty_like(x), np.empty_like(x)
        per = max(1, _CHUNK // m)
        for g, pos, slot in self._by_stack(rows):
            for start in range(0, pos.size, per):
                part, sl = pos[start:start + per], slot[start:start + per]
                size = _pow2(part.size, min(64, max(1, 16384 // m)))
                idx = np.concatenate([sl, np.full(size - sl.size, sl[-1])])
                xx = np.concatenate([x[part], np.repeat(x[part[-1:]], size - part.size, 0)])
                v, d = _ms_slope(self.qc, self.stacks[g], idx, xx, self.omega, self.weights)
                a2[part], da2[part] = np.asarray(v)[:part.size], np.asarray(d)[:part.size]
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
        for g, pos, slot in self._by_stack(rows):
            keep = np.array([self.facts[r][2].size > 0 for r in roads[pos]], bool)
            pos, slot = pos[keep], slot[keep]
            for start in range(0, pos.size, 1024):
                part, sl = pos[start:start + 1024], slot[start:start + 1024]
                terms = np.asarray(_node_terms(self.qc, self.stacks[g],
                                               *_points(sl, np.exp(xa[part]),
                                                        _pow2(part.size, 64)),
                                               self.omega, self.weights))[:part.size]
                out[part] = [self._fall(self.facts[roads[q]], t, xa[q], xb[q])
                             for q, t in zip(part, terms, strict=True)]
        return out

    def _fall(self, facts, terms, xa, xb):
        """The bound of :meth:`drops` on one cell from the node terms at its left end."""
        _lo, e_hi, lx, fall = facts
        cum = np.concatenate([[0.0], np.cumsum(terms)])
        lo = np.searchsorted(self.log_n, xa + lx, side="left")
        hi = np.searchsorted(self.log_n, xb + lx, side="right")
        return float(np.exp(max(e_hi, 0.0) * (xb - xa)) * np.sum((cum[hi] - cum[lo]) * fall))
