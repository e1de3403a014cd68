"""Any model's mean squares per segment kind on a fixed rule, with rigorous speed-cell bounds.

On a fixed quadrature rule (nodes omega_k, weights w_k) the mean square of an output y
with weighting W of a model whose wheels meet one track with delays tau_w = d_w / v
(d_w the distance behind the foremost wheel; :mod:`suspopt.spectra.modal`) is

    E[y^2](v) = sum_k w_k |W_k|^2 G_zr(omega_k; v) |sum_w H_w(j omega_k) e^(-j omega_k tau_w)|^2

(the report's Eq. 26 with the delays).  Expanding the square over pairs of wheels,

    |sum_w H_w e^(-j omega tau_w)|^2
        = sum_w |H_w|^2 + 2 sum_(i<j) Re(H_i conj(H_j) e^(-j omega (tau_i - tau_j)))
        = A_k + sum_p R_kp cos(theta_kp + beta_kp)

with one term p per distinct wheel spacing Delta_p = d_i - d_j > 0 (pairs of equal spacing
summed: C_kp = 2 sum H_i conj(H_j), R_kp = |C_kp|, beta_kp = -arg C_kp,
theta_kp = omega_k Delta_p / v; pairs of equal position fold into A_k).  A_k, R_kp, beta_kp
do NOT depend on the speed; on a power-law road G_zr = Phi omega^(-w) v^(w-1)
(:class:`~suspopt.roads.psd.PowerLawRoad`) v enters each node only through v^(w-1) and the
phases.  The half car is the case of one spacing, the wheelbase L (its constants from its
transfer polynomials: :mod:`.half_car_response`); a one-wheel model has none and
E[y^2] = v^(w-1) E[y^2](1 m/s) exactly.

**Bounds on a speed cell** [v_a, v_b] (:meth:`RuleResponse.bounds`): theta_kp lies in
[omega_k Delta_p / v_b, omega_k Delta_p / v_a], on which cos and sin have exact ranges
(:func:`cos_range`); v^(w-1) lies between its end values; every term is the product of a
non-negative factor and B_k = A_k + sum_p R_kp cos(...) >= 0 (it is |h|^2, so its lower
bound is clipped at 0), so interval arithmetic (Moore, *Interval Analysis*, 1966) gives
lower and upper bounds of E[y^2] on the cell, and of its derivative in x = ln v,
d/dx [v^e B_k] = v^e (e B_k + sum_p theta_kp R_kp sin(theta_kp + beta_kp)).  The bounds are
of the sum as evaluated (rounding aside), not of an interpolant, and shrink linearly with
the cell.

**The rule** of a kind: the model's default rule at the kind's lowest speed
(:func:`suspopt.spectra.engine.default_rule`: the default rule's graded panels cut so
that each spans a bounded phase of omega tau_max, tau_max the longest wheel delay at that
speed, which resolves the delays' oscillation at every faster speed too, plus graded
panels at every resonance of its exact poles it does not resolve), zero-weight padding
nodes dropped; the half car's is :func:`~suspopt.spectra.half_car.half_car_grid`.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .._jax import x64
from ..errors import SuspoptError
from ..metrics.iso2631 import weighting_magnitude_squared
from ..spectra.engine import default_rule

__all__ = ["Channel", "RuleResponse", "RuleKind", "cos_range", "interval_product",
           "model_response", "check_power_law", "wheel_spacings", "road_factor"]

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


def check_power_law(road, who: str = "a speed plan") -> None:
    """SuspoptError unless ``road`` is a scalar power-law road."""
    if not (getattr(road, "is_power_law", False) and np.ndim(road.waviness) == 0
            and np.ndim(road.severity) == 0):
        raise SuspoptError(f"{who} needs scalar power-law roads (PowerLawRoad); got "
                           f"{type(road).__name__}")


@dataclasses.dataclass
class RuleKind:
    """One segment kind's fixed rule (module notes): per spacing p and node k the phase
    constant ``phi`` = omega_k Delta_p (P, N) [rad m/s]; per node the road factor ``g`` =
    Phi omega_k^(-w) w_k and the exponent ``e`` = w - 1; per channel ``a`` (C, N) and
    ``r``, ``beta`` (C, P, N)."""

    phi: np.ndarray
    g: np.ndarray
    e: float
    a: np.ndarray
    r: np.ndarray
    beta: np.ndarray
    nodes: int


def road_factor(road, omega, weights):
    """(Phi omega^(-w) w_k, w - 1) of a scalar power-law road on the rule."""
    w = float(road.waviness)
    return float(road.severity) * omega ** (-w) * weights, w - 1.0


class RuleResponse:
    """Mean squares of ``channels`` of one design per segment kind (module notes).

    Parameters
    ----------
    channels : sequence of Channel
    kinds : sequence of RuleKind
        One per segment kind, built by :func:`model_response` or a model's fast path
        (:class:`~.half_car_response.HalfCarResponse`).
    """

    def __init__(self, channels, kinds):
        self.channels = tuple(channels)
        self.kinds = list(kinds)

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
            theta = [phi[None, :] / vv for phi in k.phi]
            ge = k.g[None, :] * vv ** k.e
            for c, ch in enumerate(chans):
                bra, dq = k.a[ch], 0.0
                for p, th in enumerate(theta):
                    ang = th + k.beta[ch, p]
                    bra = bra + k.r[ch, p] * np.cos(ang)
                    dq = dq + th * k.r[ch, p] * np.sin(ang)
                val[c, s:s + step] = np.sum(ge * bra, axis=1)
                der[c, s:s + step] = np.sum(ge * (k.e * bra + dq), axis=1)
        return val, der

    def bounds(self, kind: int, va, vb, derivative: bool = False, channels=None):
        """Rigorous bounds of the channels on speed cells [va, vb] [m/s] (P,) (module notes).

        ``channels``: indices of the channels wanted (default all).  Returns (lo, hi)
        (C, P) of E, and with ``derivative`` also (dlo, dhi) of dE / d ln v.
        """
        k = self.kinds[kind]
        va, vb = np.asarray(va, float).ravel(), np.asarray(vb, float).ravel()
        chans = range(len(self.channels)) if channels is None else list(channels)
        out = [np.zeros((len(chans), va.size)) for _ in range(4 if derivative else 2)]
        step = max(1, _CHUNK // (4 * k.nodes))
        for s in range(0, va.size, step):
            a_, b_ = va[s:s + step, None], vb[s:s + step, None]
            t = [(phi[None, :] / b_, phi[None, :] / a_) for phi in k.phi]
            p_a, p_b = k.g[None, :] * a_ ** k.e, k.g[None, :] * b_ ** k.e
            g_lo, g_hi = np.minimum(p_a, p_b), np.maximum(p_a, p_b)
            for c, ch in enumerate(chans):
                sl = slice(s, s + step)
                b_lo, b_hi, q_lo, q_hi = self._bracket(k, ch, t, derivative)
                out[0][c, sl] = np.sum(g_lo * b_lo, axis=1)
                out[1][c, sl] = np.sum(g_hi * b_hi, axis=1)
                if derivative:
                    e_lo, e_hi = (k.e * b_lo, k.e * b_hi) if k.e >= 0 else (k.e * b_hi,
                                                                            k.e * b_lo)
                    d_lo, d_hi = interval_product(g_lo, g_hi, e_lo + q_lo, e_hi + q_hi)
                    out[2][c, sl] = np.sum(d_lo, axis=1)
                    out[3][c, sl] = np.sum(d_hi, axis=1)
        return tuple(out)

    @staticmethod
    def _bracket(k: RuleKind, ch: int, t, derivative: bool):
        """Intervals of B_k (clipped at 0) and of sum_p theta R sin(theta + beta)."""
        b_lo = b_hi = k.a[ch]
        q_lo = q_hi = 0.0
        for p, (t_lo, t_hi) in enumerate(t):
            beta, r = k.beta[ch, p], k.r[ch, p]
            c_lo, c_hi = cos_range(t_lo + beta, t_hi + beta)
            b_lo, b_hi = b_lo + r * c_lo, b_hi + r * c_hi
            if derivative:
                # sin(u) = cos(u - pi/2)
                s_lo, s_hi = cos_range(t_lo + beta - 0.5 * np.pi, t_hi + beta - 0.5 * np.pi)
                pl, ph = interval_product(t_lo * r, t_hi * r, s_lo, s_hi)
                q_lo, q_hi = q_lo + pl, q_hi + ph
        return np.maximum(b_lo, 0.0), b_hi, q_lo, q_hi


def wheel_spacings(model) -> np.ndarray:
    """d_w = x_front - x_w of each wheel [m] (its delay is d_w / v), single track only."""
    if any(w.track == "right" for w in model.wheels):
        raise SuspoptError(f"{model.name}: speed plans of two-track models (wheels on the "
                           "'right' track) are not supported yet; give a one-track model")
    x = np.array([w.position for w in model.wheels])
    return x.max() - x


def _pair_terms(h, d):
    """(A (C, N), C_p (C, P, N) complex, Delta_p (P,)) of gains h (C, W, N) and d (W,)."""
    a = np.sum(np.abs(h) ** 2, axis=1)
    terms = {}
    for i in range(d.size):
        for j in range(i + 1, d.size):
            hi_, hj = (h[:, i], h[:, j]) if d[i] >= d[j] else (h[:, j], h[:, i])
            gap = abs(float(d[i] - d[j]))
            c = 2.0 * hi_ * np.conj(hj)
            if gap == 0.0:
                a = a + c.real
                continue
            key = round(gap, 12)
            terms[key] = terms.get(key, 0.0) + c
    spans = np.array(sorted(terms))
    cp = np.stack([terms[s] for s in spans], axis=1) if terms else np.zeros(a.shape[:1]
                                                                             + (0,) + a.shape[1:])
    return a, cp, spans


@x64
def model_response(model, roads, v_lo, channels, band=(0.1, 50.0)) -> RuleResponse:
    """The :class:`RuleResponse` of one design of any LinearModel (module notes).

    ``roads``: the road of each kind (scalar power laws); ``v_lo`` (n_kinds,): each
    kind's lowest speed [m/s] (its rule: the model's default rule at that speed); H(j
    omega) from the model's residue form
    (:func:`suspopt.spectra.modal.frequency_response`, no solve per frequency).
    """
    from ..spectra.modal import frequency_response

    if model.shape != ():
        raise SuspoptError(f"a speed plan needs one design; got a batch of shape {model.shape}")
    d = wheel_spacings(model)
    names = model.output_names
    rows = [names.index(c.output) for c in channels]
    kinds, rules = [], {}
    for road, v in zip(roads, np.asarray(v_lo, float), strict=True):
        check_power_law(road)
        if float(v) not in rules:   # kinds of one lowest speed share the rule and H
            grid = default_rule(model, float(v), *band)
            keep = np.asarray(grid.weights) > 0
            omega = np.asarray(grid.omega)[keep]
            h = np.asarray(frequency_response(model, omega))[rows]      # (C, W, N)
            wsq = np.array([c.factor * np.asarray(weighting_magnitude_squared(
                c.weighting, omega / _TWO_PI)) for c in channels])
            rules[float(v)] = (omega, np.asarray(grid.weights)[keep], _pair_terms(h, d), wsq)
        omega, weights, (a, cp, spans), wsq = rules[float(v)]
        g, e = road_factor(road, omega, weights)
        kinds.append(RuleKind(omega[None, :] * spans[:, None], g, e, wsq * a,
                              wsq[:, None, :] * np.abs(cp), -np.angle(cp), int(omega.size)))
    return RuleResponse(channels, kinds)
