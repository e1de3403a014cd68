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
exact transfer polynomials: :func:`wheel_gains`); a one-wheel model has none and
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

**Two tracks** (a model with wheels on the "left" and "right" tracks, e.g. the full car):
the input cross spectrum of wheels i, j is G_zr c_ij e^(-j omega (tau_i - tau_j)) with
c = 1 on one track and c = gamma(n, B) across (n = omega / (2 pi v), B the model's
:meth:`track_separation`; :mod:`suspopt.roads.coherence`), so a pair's term is multiplied
by c_ij; pairs of equal position across the tracks (front-left / front-right) fold into A
with their factor.  B_k = sum_ij c_ij H_i conj(H_j) e^(...) stays >= 0 (the cross-spectral
matrix G [[S, gamma S], [gamma S, S]] is positive semi-definite for gamma in [0, 1]).

* A number gamma (the road's ``coherence``) is a constant factor: the same terms as one
  track.
* The isotropic gamma (Kamash & Robson 1978) of a power-law road is
  gamma(x) = (2^(1-nu) / Gamma(nu)) x^nu K_nu(x), x = 2 pi n B = omega B / v, nu = w / 2;
  it depends on the speed, so the pairs across the tracks are kept apart
  (:class:`CrossTerms`, spacing 0 included) and enter as gamma_k(v) R_kq cos(theta_kq +
  beta_kq).  With d/dx [x^nu K_nu(x)] = -x^nu K_(nu-1)(x) (Abramowitz & Stegun 9.6.28) and
  K_mu(x) = int_0^inf e^(-x cosh t) cosh(mu t) dt > 0 (A&S 9.6.24, any real mu, x > 0),
  gamma'(x) = -(2^(1-nu) / Gamma(nu)) x^nu K_(nu-1)(x) < 0: gamma is strictly decreasing
  in x, so on a speed cell it lies between its values at the cell's ends.  Its derivative
  in ln v is D(x) = -x gamma'(x) = (2^(1-nu) / Gamma(nu)) x^(nu+1) K_(nu-1)(x) >= 0
  (:func:`isotropic_gamma_slope`); x^(nu+1) increases and K_(nu-1) decreases in x (the
  integral's derivative -int cosh t e^(-x cosh t) cosh(mu t) dt < 0), so on x in
  [x_lo, x_hi] D lies in [c x_lo^(nu+1) K_(nu-1)(x_hi), c x_hi^(nu+1) K_(nu-1)(x_lo)].
  The node's derivative gains D R cos(...) + gamma theta R sin(...), bounded by interval
  products as the rest.
* A callable gamma(n, B) has no such bounds: refused (:func:`plan_coherence`).

**The rule** of a kind: the model's default rule at the kind's lowest speed
(:func:`suspopt.spectra.engine.default_rule`: the default rule's graded panels cut so
that each spans a bounded phase of omega tau_max, tau_max the longest wheel delay at that
speed, which resolves the delays' oscillation at every faster speed too, plus graded
panels at every resonance of its exact poles it does not resolve), zero-weight padding
nodes dropped.  For a half car whose poles the delay rule resolves (the reference car, with
or without its seat) these are the nodes of the half car's own default rule
(``so.half_car_grid``: the delay rule of its wheelbase); one with a lightly damped mode gets
the graded panels there too.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .._jax import x64
from ..errors import SuspoptError
from ..metrics.iso2631 import weighting_magnitude_squared
from ..models.closed_forms import find_polynomials
from ..roads.coherence import isotropic_coherence
from ..spectra.engine import default_rule

__all__ = ["Channel", "RuleResponse", "RuleKind", "CrossTerms", "cos_range",
           "interval_product", "model_response", "check_power_law", "wheel_spacings",
           "road_factor", "plan_coherence", "isotropic_gamma_slope"]

_TWO_PI = 2.0 * np.pi
_CHUNK = 1 << 20
#: Speeds x nodes per block of :meth:`RuleResponse.bounds`: its two dozen temporaries per
#: block stay in the cache (a block of _CHUNK / 4 elements took twice the time); a kind with
#: isotropic cross terms keeps blocks of _CHUNK / 4, whose coherence arrays are memoised.
_BOUNDS_CHUNK = 1 << 14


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
    # k pi, the last multiple of pi <= hi, and (k - 1) pi: the extrema of cos that may
    # lie inside (cos(k pi) = 1 for even k, -1 for odd k); (k - 1) pi >= lo implies
    # k pi >= lo (rounding is monotone), so cos reaches -1 where k pi >= lo and k is odd
    # or (k - 1) pi >= lo too, and +1 where k pi >= lo and k is even or (k - 1) pi >= lo
    k = np.floor(hi * (1.0 / np.pi))
    top = k * np.pi >= lo
    both = (k - 1.0) * np.pi >= lo
    even = np.floor(0.5 * k) * 2.0 == k
    return (np.where(top & (both | ~even), -1.0, np.minimum(c_lo, c_hi)),
            np.where(top & (both | even), 1.0, np.maximum(c_lo, c_hi)))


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
    cross: CrossTerms | None = None


@dataclasses.dataclass
class CrossTerms:
    """The wheel pairs across the tracks of a kind whose coherence depends on the speed (an
    isotropic road; module notes, "Two tracks"): per spacing q (spacing 0 included) and
    node k the phase constant ``phi`` = omega_k Delta_q (Q, N) [rad m/s], per channel
    ``r``, ``beta`` (C, Q, N); the coherence gamma(n = omega_k / (2 pi v), B) of the nodes
    ``omega`` (N,) [rad/s], the tracks' separation ``separation`` B [m] and the road's
    waviness ``waviness`` w [-] (:func:`isotropic_gamma`)."""

    phi: np.ndarray
    r: np.ndarray
    beta: np.ndarray
    omega: np.ndarray
    separation: float
    waviness: float

    def _memo(self, what, *speeds):
        """The key of a memoised coherence array (:data:`GAMMA_MEMO`), or None for a small
        one (the solver's few speeds: cheap, and kept from pushing the large ones out)."""
        if sum(np.size(v) for v in speeds) * self.omega.size < _GAMMA_MEMO_MIN:
            return None
        return (what, self.omega.tobytes(), self.separation, self.waviness,
                *((np.shape(v), np.asarray(v, np.float64).tobytes()) for v in speeds))

    def gamma(self, v):
        """(gamma, d gamma / d ln v) at speeds ``v`` (P, 1) [m/s]: (P, N) each.

        Memoised (:data:`GAMMA_MEMO`): gamma depends on the nodes, B, w and the speeds
        only, so the designs of a codesign, whose kinds share the rule and the speed grid,
        share it (two Bessel functions per node and speed were half of a plan's time)."""
        key = self._memo("gamma", v)
        got = _recall(key)
        if got is None:
            got = self._gamma(v)
            _remember(key, got)
        return got

    def _gamma(self, v):
        n = self.omega[None, :] / (_TWO_PI * v)
        return (isotropic_coherence(n, self.separation, self.waviness),
                isotropic_gamma_slope(_TWO_PI * n * self.separation, 0.5 * self.waviness))

    def gamma_bounds(self, va, vb):
        """Rigorous (g_lo, g_hi, s_lo, s_hi) of gamma and d gamma / d ln v on the cells
        [va, vb] (P, 1) (module notes): gamma is decreasing in x = omega B / v, so between
        its end values; the slope c x^(nu+1) K_(nu-1)(x) between the least power times the
        K at the largest x and the largest power times the K at the least x.  Memoised as
        :meth:`gamma`."""
        key = self._memo("bounds", va, vb)
        got = _recall(key)
        if got is None:
            got = self._gamma_bounds(va, vb)
            _remember(key, got)
        return got

    def _gamma_bounds(self, va, vb):
        # the Bessel functions once per distinct speed: neighbouring cells share their ends
        # (about half the speeds of a branch-and-bound step); the same values bit for bit
        ends, at = np.unique(np.concatenate([np.ravel(va), np.ravel(vb)]), return_inverse=True)
        a, b = np.split(np.ravel(at), 2)
        n = self.omega[None, :] / (_TWO_PI * ends[:, None])
        x = _TWO_PI * n * self.separation
        nu = 0.5 * self.waviness
        g = isotropic_coherence(n, self.separation, self.waviness)
        with np.errstate(over="ignore", under="ignore", divide="ignore", invalid="ignore"):
            k = _kve(nu - 1.0, x)
        return (np.minimum(g[a], g[b]), np.maximum(g[a], g[b]),
                isotropic_gamma_slope(x[b], nu, k_at=x[a], bessel=k[a]),
                isotropic_gamma_slope(x[a], nu, k_at=x[b], bessel=k[b]))


#: Memo of the isotropic coherence arrays of :class:`CrossTerms` (key -> arrays, read-only),
#: least recently used first; at most :data:`_GAMMA_MEMO_SIZE` entries (each up to
#: _CHUNK speeds x nodes x 2 or 4 arrays: 16-32 MiB).
GAMMA_MEMO: dict = {}
_GAMMA_MEMO_SIZE = 6
#: Speeds x nodes below which a coherence array is not memoised.
_GAMMA_MEMO_MIN = 1 << 15


def _recall(key):
    """The arrays under ``key`` (now the most recently used), or None."""
    got = None if key is None else GAMMA_MEMO.pop(key, None)
    if got is not None:
        GAMMA_MEMO[key] = got
    return got


def _remember(key, arrays) -> None:
    """Keep ``arrays`` (read-only) under ``key`` in :data:`GAMMA_MEMO` (None: not kept)."""
    if key is None:
        return
    for a in arrays:
        a.setflags(write=False)
    GAMMA_MEMO[key] = arrays
    while len(GAMMA_MEMO) > _GAMMA_MEMO_SIZE:
        GAMMA_MEMO.pop(next(iter(GAMMA_MEMO)))


def _kve(nu, x):
    """scipy.special.kve: the exponentially scaled K_nu(x) = K_nu(x) e^x."""
    from scipy.special import kve

    return kve(nu, x)


def isotropic_gamma_slope(x, nu, k_at=None, bessel=None):
    """D(x) = -x d gamma / dx = (2^(1-nu) / Gamma(nu)) x^(nu+1) K_(nu-1)(x) [-] (>= 0).

    The derivative in ln v of the isotropic coherence gamma(x = omega B / v) (module notes,
    "Two tracks"; A&S 9.6.28: d/dx [x^nu K_nu(x)] = -x^nu K_(nu-1)(x)).  With ``k_at``,
    the Bessel factor is taken at ``k_at`` instead of ``x`` (the interval bounds), and
    ``bessel`` is kve(nu - 1, k_at) where the caller has it.  scipy's exponentially scaled
    K_nu (kve), in logarithms: no overflow, underflow to 0.
    """
    from scipy.special import gammaln

    x = np.asarray(x, dtype=np.float64)
    k = x if k_at is None else np.asarray(k_at, dtype=np.float64)
    with np.errstate(over="ignore", under="ignore", divide="ignore", invalid="ignore"):
        kv = _kve(nu - 1.0, k) if bessel is None else bessel
        log_d = ((1.0 - nu) * np.log(2.0) - gammaln(nu) + (nu + 1.0) * np.log(x)
                 + np.log(kv) - k)
        d = np.exp(log_d)
    return np.where(x > 0.0, np.nan_to_num(d, nan=0.0, posinf=np.inf), 0.0)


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
        (with its exact transfer polynomials where it has them: :func:`wheel_gains`).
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
        zero_x = [] if k.cross is None else [not np.any(phi) for phi in k.cross.phi]
        for s in range(0, v.size, step):
            vv = v[s:s + step, None]
            theta = [phi[None, :] / vv for phi in k.phi]
            ge = k.g[None, :] * vv ** k.e
            x = k.cross
            if x is not None:
                gam, dgam = x.gamma(vv)
                theta_x = [phi[None, :] / vv for phi in x.phi]
            for c, ch in enumerate(chans):
                bra, dq = k.a[ch], 0.0
                for p, th in enumerate(theta):
                    ang = th + k.beta[ch, p]
                    bra = bra + k.r[ch, p] * np.cos(ang)
                    dq = dq + th * k.r[ch, p] * np.sin(ang)
                if x is not None:
                    for q, th in enumerate(theta_x):
                        if zero_x[q]:   # spacing 0 (one axle's wheels): theta = 0 exactly
                            term = x.r[ch, q] * np.cos(x.beta[ch, q])
                            bra = bra + gam * term
                            dq = dq + dgam * term
                            continue
                        ang = th + x.beta[ch, q]
                        term = x.r[ch, q] * np.cos(ang)
                        bra = bra + gam * term
                        dq = dq + dgam * term + gam * th * x.r[ch, q] * np.sin(ang)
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
        # isotropic cross terms: blocks as large as the coherence memo keeps (GAMMA_MEMO)
        step = max(1, (_CHUNK // 4 if k.cross is not None else _BOUNDS_CHUNK) // k.nodes)
        for s in range(0, va.size, step):
            a_, b_ = va[s:s + step, None], vb[s:s + step, None]
            t = [(phi[None, :] / b_, phi[None, :] / a_) for phi in k.phi]
            p_a, p_b = k.g[None, :] * a_ ** k.e, k.g[None, :] * b_ ** k.e
            g_lo, g_hi = np.minimum(p_a, p_b), np.maximum(p_a, p_b)
            cross = None
            if k.cross is not None:
                # spacing 0 (one axle's wheels): theta = 0 at every speed, one row
                cross = ([(phi[None, :], phi[None, :]) if not np.any(phi) else
                          (phi[None, :] / b_, phi[None, :] / a_) for phi in k.cross.phi],
                         k.cross.gamma_bounds(a_, b_))
            for c, ch in enumerate(chans):
                sl = slice(s, s + step)
                b_lo, b_hi, q_lo, q_hi = self._bracket(k, ch, t, derivative, cross)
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
    def _bracket(k: RuleKind, ch: int, t, derivative: bool, cross=None):
        """Intervals of B_k (clipped at 0) and of its derivative in ln v: sum_p theta R
        sin(theta + beta) plus, across isotropic tracks, the products with gamma and its
        slope (module notes)."""
        b_lo = b_hi = k.a[ch]
        q_lo = q_hi = 0.0
        for p, (t_lo, t_hi) in enumerate(t):
            c_lo, c_hi, s_lo, s_hi = _pair_range(k.beta[ch, p], k.r[ch, p], t_lo, t_hi,
                                                 derivative)
            b_lo, b_hi = b_lo + c_lo, b_hi + c_hi
            if derivative:
                q_lo, q_hi = q_lo + s_lo, q_hi + s_hi
        if cross is not None:
            tx, (g_lo, g_hi, d_lo, d_hi) = cross
            for q, (t_lo, t_hi) in enumerate(tx):
                c_lo, c_hi, s_lo, s_hi = _pair_range(k.cross.beta[ch, q], k.cross.r[ch, q],
                                                     t_lo, t_hi, derivative)
                lo, hi = interval_product(g_lo, g_hi, c_lo, c_hi)
                b_lo, b_hi = b_lo + lo, b_hi + hi
                if derivative:
                    lo, hi = interval_product(d_lo, d_hi, c_lo, c_hi)
                    lo2, hi2 = interval_product(g_lo, g_hi, s_lo, s_hi)
                    q_lo, q_hi = q_lo + lo + lo2, q_hi + hi + hi2
        return np.maximum(b_lo, 0.0), b_hi, q_lo, q_hi


def _pair_range(beta, r, t_lo, t_hi, derivative):
    """Intervals of R cos(theta + beta) and (with ``derivative``) theta R sin(theta + beta)
    for theta in [t_lo, t_hi]."""
    u_lo, u_hi = t_lo + beta, t_hi + beta
    c_lo, c_hi = cos_range(u_lo, u_hi)
    if not derivative:
        return r * c_lo, r * c_hi, 0.0, 0.0
    # sin(u) = cos(u - pi/2)
    s_lo, s_hi = cos_range(u_lo - 0.5 * np.pi, u_hi - 0.5 * np.pi)
    pl, ph = interval_product(t_lo * r, t_hi * r, s_lo, s_hi)
    return r * c_lo, r * c_hi, pl, ph


def wheel_spacings(model) -> np.ndarray:
    """d_w = x_front - x_w of each wheel [m] (its delay is d_w / v), on whichever track."""
    x = np.array([w.position for w in model.wheels])
    return x.max() - x


def plan_coherence(model, road):
    """The coherence a plan of ``model`` on ``road`` uses between the tracks: None for a
    one-track model, a float, or "isotropic" (module notes, "Two tracks").

    Raises
    ------
    SuspoptError
        For a callable coherence (no rigorous bounds on a speed cell), or a two-track model
        that states no track separation with an isotropic road.
    """
    from ..roads.coherence import DEFAULT_COHERENCE, check_coherence

    if not any(w.track == "right" for w in model.wheels):
        return None
    spec = check_coherence(getattr(road, "coherence", DEFAULT_COHERENCE), "road coherence")
    if callable(spec) and not isinstance(spec, str):
        raise SuspoptError(f"road coherence = {spec!r}: a speed plan of the two-track "
                           f"{model.name} needs a coherence it can bound on a speed cell, "
                           "'isotropic' or a number in [0, 1]; a callable gamma(n, B) has no "
                           "rigorous bounds (use so.mean_square at fixed speeds instead)")
    if spec == "isotropic" and model.track_separation() is None:
        raise SuspoptError(f"road coherence = 'isotropic' needs the separation of the tracks, "
                           f"which {model.name} does not state; give the road a number "
                           "coherence in [0, 1]")
    return spec


def _pair_terms(h, d, tracks=None, gamma=1.0):
    """(A (C, N), C_p (C, P, N) complex, Delta_p (P,), cross) of gains h (C, W, N) and d (W,).

    Pairs on one track (all pairs of a one-track model: ``tracks`` None) enter with the
    factor 1, pairs across the tracks with ``gamma``: a number (a factor, folded in) or
    None (isotropic: ``cross`` = (C_q, Delta_q) of those pairs, spacing 0 included, to be
    multiplied by gamma(v); else ``cross`` is None).
    """
    a = np.sum(np.abs(h) ** 2, axis=1)
    terms, across = {}, {}
    for i in range(d.size):
        for j in range(i + 1, d.size):
            hi_, hj = (h[:, i], h[:, j]) if d[i] >= d[j] else (h[:, j], h[:, i])
            gap = abs(float(d[i] - d[j]))
            c = 2.0 * hi_ * np.conj(hj)
            if tracks is not None and tracks[i] != tracks[j]:
                if gamma is None:
                    key = round(gap, 12)
                    across[key] = across.get(key, 0.0) + c
                    continue
                c = gamma * c
            if gap == 0.0:
                a = a + c.real
                continue
            key = round(gap, 12)
            terms[key] = terms.get(key, 0.0) + c
    spans, cp = _stack_terms(terms, a.shape)
    cross = _stack_terms(across, a.shape)[::-1] if gamma is None else None
    return a, cp, spans, cross


def _stack_terms(terms, shape):
    spans = np.array(sorted(terms))
    cp = (np.stack([terms[s] for s in spans], axis=1) if terms
          else np.zeros(shape[:1] + (0,) + shape[1:]))
    return spans, cp


def _horner_jw(coeffs, omega):
    """(Re, Im) of sum_k c_k (j omega)^k: Horner's rule in y = -omega^2 on the even and odd
    coefficients (real arithmetic); ``coeffs`` (K,), ``omega`` (N,) -> (N,) each."""
    y = -omega * omega

    def horner(cs):
        acc = np.zeros_like(omega)
        for c in cs[::-1]:
            acc = acc * y + c
        return acc

    coeffs = np.asarray(coeffs, dtype=np.float64)
    return horner(coeffs[0::2]), omega * horner(coeffs[1::2])


def wheel_gains(model, omega, channels):
    """(G (C, W, N) complex, c (C, N) real) of the channels at the nodes ``omega`` [rad/s]:
    the products of their responses to the wheels i, j are H_i conj(H_j) = c G_i conj(G_j)
    (the pair terms of the module notes are those of G, times c).

    From the model's exact transfer polynomials where its class registered them
    (:func:`suspopt.models.closed_forms.find_polynomials`, H_w = N_w / Delta):
    G_w = N_w(j omega) and c = 1 / |Delta(j omega)|^2, by Horner's rule in real arithmetic
    (the half car's form; the report's Eq. 26 with the wheelbase delay); else G = H from the
    model's residue form (:func:`suspopt.spectra.modal.frequency_response`) and c = 1.  No
    solve per frequency either way.
    """
    hooks = find_polynomials(model)
    if hooks is None:
        from ..spectra.modal import frequency_response

        rows = [model.output_names.index(c.output) for c in channels]
        h = np.asarray(frequency_response(model, omega))[rows]
        return h, np.ones((len(channels), omega.size))
    gains, scale = [], []
    for delta, *numerators in hooks.coefficients(model, tuple(c.output for c in channels)):
        dr, di = _horner_jw(delta, omega)
        scale.append(1.0 / (dr * dr + di * di))
        gains.append([re + 1j * im for re, im in (_horner_jw(n, omega) for n in numerators)])
    return np.array(gains), np.array(scale)


@x64
def model_response(model, roads, v_lo, channels, band=(0.1, 50.0)) -> RuleResponse:
    """The :class:`RuleResponse` of one design of any LinearModel (module notes).

    ``roads``: the road of each kind (scalar power laws); ``v_lo`` (n_kinds,): each
    kind's lowest speed [m/s] (its rule: the model's default rule at that speed); H(j
    omega) from the model's residue form
    (:func:`suspopt.spectra.modal.frequency_response`, no solve per frequency), or from
    its exact transfer polynomials where it has them (:func:`wheel_gains`).
    """
    if model.shape != ():
        raise SuspoptError(f"a speed plan needs one design; got a batch of shape {model.shape}")
    d = wheel_spacings(model)
    tracks = [w.track for w in model.wheels]
    kinds, rules = [], {}
    for road, v in zip(roads, np.asarray(v_lo, float), strict=True):
        check_power_law(road)
        spec = plan_coherence(model, road)
        if float(v) not in rules:   # kinds of one lowest speed share the rule and H
            grid = default_rule(model, float(v), *band)
            keep = np.asarray(grid.weights) > 0
            omega = np.asarray(grid.omega)[keep]
            h, inv = wheel_gains(model, omega, channels)
            wsq = np.array([c.factor * np.asarray(weighting_magnitude_squared(
                c.weighting, omega / _TWO_PI)) for c in channels]) * inv
            rules[float(v)] = (omega, np.asarray(grid.weights)[keep], h, wsq)
        omega, weights, h, wsq = rules[float(v)]
        g, e = road_factor(road, omega, weights)
        if spec is None:
            a, cp, spans, _ = _pair_terms(h, d)
        else:
            a, cp, spans, across = _pair_terms(h, d, tracks,
                                               None if spec == "isotropic" else spec)
        cross = None
        if spec == "isotropic":
            cq, gaps = across
            cross = CrossTerms(omega[None, :] * gaps[:, None], wsq[:, None, :] * np.abs(cq),
                               -np.angle(cq), omega,
                               float(np.asarray(model.track_separation())),
                               float(road.waviness))
        kinds.append(RuleKind(omega[None, :] * spans[:, None], g, e, wsq * a,
                              wsq[:, None, :] * np.abs(cp), -np.angle(cp), int(omega.size),
                              cross))
    return RuleResponse(channels, kinds)
