"""Lagrangian dual decomposition of speed plans for any per-segment response a_i^2(v).

Decisions: the speed v_i = e^(x_i) on each segment, x_i in [ln v_lo_i, ln v_hi_i].
One trip spends tau_i = w_i e^(-x_i) [h] on segment i (w_i = D_i / 3600 [h m/s]), and
its doses are sum_i tau_i a_i^2 and sum_i tau_i a_i^4 (A(8): ISO 2631-1 Annex B; the
eVDV's fourth-power dose: ISO 2631-1 6.3.2 / BS 6841).  A :class:`Problem` minimises
the trip time T = sum_i tau_i under J <= 2 constraints

    g_j = sum_i tau_i (p_j a_i^(2j) - q_j) - r_j <= 0,

which covers the fractional-trip limits (p = H / cap, q = 1, r = 0: H dose <= cap T)
and the dose caps of a whole number of trips (p = 1 / cap, q = 0, r = 1).  For
multipliers mu >= 0 the Lagrangian separates (Boyd & Vandenberghe, Convex Optimization,
2004, 5.1-5.2): q(mu) = sum_i w_i min_x h_i(x) - sum_j mu_j r_j with

    h_i(x) = e^(-x) (c0 + c1 a_i^2(x) + c2 a_i^4(x)),  c0 = 1 - mu.q,  c_j = mu_j p_j,

one 1-D global minimisation per segment.  Every segment's a^2 is evaluated on a dense
log-speed grid in one batched model call (:class:`SegmentResponse`); the minimiser is
the grid's best node refined by golden section on the cubic Hermite interpolant.

**Proof of the 1-D minimum** (:func:`lower_bounds`).  The response promises that
d ln a^2 / dx lies in [e_lo, e_hi] and that, between the points where d a^2 / dx may
fall, a^2 is a positive sum of exponentials e^(beta x) (true of the quarter car: each
quadrature node's term is w_k |W H|^2 Phi(omega_k / v) / v, a power of v on each piece of
a log-log road table), with a bound J on the total fall of d a^2 / dx in a cell.  Then
e^(-x) a^2 and e^(-x) a^4 = (e^(-x/2) a^2)^2 are convex between those points, so on a
cell [x_a, x_b] h' falls by at most D = e^(-x_a) J (c1 + 2 c2 max a^2) and
h >= max(h_a + (h'_a - D) t, h_b - (h'_b + D)(delta - t)): a second-order bound from the
node values and derivatives.  Cells are first screened with the first-order bound
from [e_lo, e_hi]; the survivors get the tangent bound and are bisected (new model
calls) until the bound is within ``rtol`` of the best value found.  The dual bound
q(mu) <= T* then holds for the model as evaluated; the plan from the dual (made
exactly feasible, then improved by exchanging segments between the two minimisers
of the crossing multiplier) bounds T* from above: the relative gap is reported.
"""

from __future__ import annotations

import dataclasses
from typing import Protocol

import numpy as np

from .._progress import tick as progress_tick

__all__ = ["SegmentResponse", "Problem", "KindGrid", "lagrangian_min", "lower_bounds",
           "MultiplierSearch", "exchange_segments", "solve_problem", "GRID_NODES",
           "LagrangianResult", "bracket_root", "tangent_lower_bound", "hermite", "GOLDEN",
           "lowest_ratio", "MAX_OPEN_CELLS"]

_GOLD = 0.5 * (np.sqrt(5.0) - 1.0)
#: The golden-section ratio (sqrt(5) - 1) / 2.
GOLDEN = _GOLD


class SegmentResponse(Protocol):
    """What the decomposition needs of a model: one row per segment kind.

    ``evaluate(rows, x)`` -> (a^2 [m^2/s^4], d a^2 / d ln v) at speeds e^x [m/s]
    (``rows`` int (n,), ``x`` (n, m)), one batched model call; ``slope_range(rows)`` ->
    (e_lo, e_hi) (n,) bounds of d ln a^2 / d ln v (None where unknown: no proof);
    ``drops(rows, xa, xb)`` -> (n,) an upper bound on the total fall of d a^2 / d ln v
    at the points of [xa, xb] where it is not smooth (module notes).
    """

    def evaluate(self, rows, x): ...

    def slope_range(self, rows): ...

    def drops(self, rows, xa, xb): ...


#: Log-speed grid nodes per segment kind of :func:`solve_problem` (and its callers).
GRID_NODES = 256


@dataclasses.dataclass
class KindGrid:
    """The response of each segment kind on its log-speed grid (rows of ``x``)."""

    rows: np.ndarray
    x: np.ndarray
    a2: np.ndarray
    da2: np.ndarray

    @classmethod
    def build(cls, response, rows, x_lo, x_hi, m):
        """Grid of ``m`` nodes from x_lo to x_hi per kind, evaluated in one call."""
        t = np.linspace(0.0, 1.0, m)
        x = x_lo[:, None] + (x_hi - x_lo)[:, None] * t[None, :]
        x[:, -1] = x_hi
        a2, da2 = response.evaluate(rows, x)
        return cls(np.asarray(rows), x, np.asarray(a2, float), np.asarray(da2, float))


def _h(c, x, a2):
    return np.exp(-x) * (c[0] + c[1] * a2 + c[2] * a2 * a2)


def _dh(c, x, a2, da2):
    return np.exp(-x) * (-c[0] - c[1] * a2 - c[2] * a2 * a2 + c[1] * da2
                         + 2.0 * c[2] * a2 * da2)


def _hermite(xa, xb, fa, fb, ga, gb, x):
    """Cubic Hermite interpolant of values f and slopes g at xa, xb, evaluated at x."""
    d = np.where(xb > xa, xb - xa, 1.0)
    t = np.minimum(np.maximum((x - xa) / d, 0.0), 1.0)   # np.clip's values, less overhead
    t2, t3 = t * t, t * t * t
    return ((2 * t3 - 3 * t2 + 1) * fa + (t3 - 2 * t2 + t) * d * ga
            + (-2 * t3 + 3 * t2) * fb + (t3 - t2) * d * gb)


def _kinds(kg, j):
    """The kind index of each entry of ``j`` ((n,) or (n, C): C nodes per kind)."""
    return np.arange(len(kg.rows)).reshape((-1,) + (1,) * (np.ndim(j) - 1))


def _interp_a2(kg, j, x):
    """a^2 at x (n,) or (n, C) in kind n's cells j - 1 and j (x in [x_{j-1}, x_{j+1}])."""
    n = _kinds(kg, j)
    m = kg.x.shape[1]
    right = x >= kg.x[n, j]
    jl = np.minimum(np.maximum(np.where(right, j, j - 1), 0), m - 2)
    return _hermite(kg.x[n, jl], kg.x[n, jl + 1], kg.a2[n, jl], kg.a2[n, jl + 1],
                    kg.da2[n, jl], kg.da2[n, jl + 1], x)


def _golden(kg, c, j, iters):
    """Golden section on the interpolant over the cells either side of node j per kind
    (``j`` (n,), or (n, C): C nodes of each kind at once, each its own search)."""
    n = _kinds(kg, j)
    m = kg.x.shape[1]
    a, b = kg.x[n, np.maximum(j - 1, 0)], kg.x[n, np.minimum(j + 1, m - 1)]

    def f(x):
        return _h(c, x, _interp_a2(kg, j, x))

    x1, x2 = b - _GOLD * (b - a), a + _GOLD * (b - a)
    f1, f2 = f(x1), f(x2)
    for _ in range(iters):
        left = f1 < f2  # the minimum lies in [a, x2]
        b, a = np.where(left, x2, b), np.where(left, a, x1)
        new_x = np.where(left, b - _GOLD * (b - a), a + _GOLD * (b - a))
        f_new = f(new_x)
        x1, x2 = np.where(left, new_x, x2), np.where(left, x1, new_x)
        f1, f2 = np.where(left, f_new, f2), np.where(left, f1, f_new)
    xs = np.where(f1 < f2, x1, x2)
    return xs, np.minimum(f1, f2)


def lagrangian_min(kg: KindGrid, c, iters=48, candidates=3):
    """Minimiser of h (module notes) per kind: (x*, a^2(x*) interpolated, h(x*)).

    ``c`` = (c0, c1, c2), one multiplier set for every kind.  The ``candidates`` best
    local minima of the grid (near-ties between basins are ranked after refining),
    each refined by golden section on the Hermite interpolant; the best is returned.
    """
    progress_tick("dual search")
    c = [float(v) for v in c]
    h = _h(c, kg.x, kg.a2)
    n = np.arange(len(kg.rows))
    pad = np.pad(h, ((0, 0), (1, 1)), constant_values=np.inf)
    local = (h <= pad[:, :-2]) & (h <= pad[:, 2:])
    order = np.argsort(np.where(local, h, np.inf), axis=1)[:, :candidates]
    best_x, best_f = kg.x[n, order[:, 0]], h[n, order[:, 0]]
    best_j = order[:, 0]
    cols = min(candidates, h.shape[1])
    # every candidate's golden section at once (elementwise: the same numbers as one by one)
    refined = _golden(kg, c, order[:, :cols], iters)
    for col in range(cols):
        j = order[:, col]
        usable = local[n, j]
        xs, fs = refined[0][:, col], refined[1][:, col]
        node = h[n, j]
        xs, fs = np.where(node <= fs, kg.x[n, j], xs), np.minimum(node, fs)
        take = usable & (fs < best_f)
        best_x, best_f = np.where(take, xs, best_x), np.where(take, fs, best_f)
        best_j = np.where(take, j, best_j)
    return best_x, _interp_a2(kg, best_j, best_x), best_f


def _tangent_lb(xa, xb, ha, hb, ga, gb, drop):
    """min over [xa, xb] of max(ha + (ga - D) t, hb - (gb + D)(delta - t))."""
    d = xb - xa
    s1, s2 = ga - drop, gb + drop
    v0 = np.maximum(ha, hb - s2 * d)
    v1 = np.maximum(ha + s1 * d, hb)
    den = s1 - s2
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (hb - s2 * d - ha) / den
    ok = np.isfinite(t) & (t >= 0) & (t <= d)
    vc = np.where(ok, ha + s1 * np.where(ok, t, 0.0), np.inf)
    return np.minimum(np.minimum(v0, v1), vc)


def _cell_drop(response, c, rows, xa, xb, a2a, a2b, emax):
    """D: the most h' can fall on each cell (module notes).  With c0 < 0 (multipliers
    mu.q > 1, the search of :func:`solve_problem` on w < 2 roads) the term c0 e^(-x) is
    concave: its slope -c0 e^(-x) falls by |c0| (e^(-x_a) - e^(-x_b)) over the cell."""
    jump = np.asarray(response.drops(rows, xa, xb), float)
    a2max = np.maximum(a2a, a2b) * np.exp(emax * (xb - xa))
    concave = max(-c[0], 0.0) * (np.exp(-xa) - np.exp(-xb))
    return np.exp(-xa) * jump * (c[1] + 2.0 * c[2] * a2max) + concave


#: Most open cells :func:`lower_bounds` bisects in one round; beyond it the cells' tangent
#: bounds stand (valid, looser): with ``rounds`` it caps the model calls of one proof.
MAX_OPEN_CELLS = 1 << 14


def _crude_lb(c, xa, xb, fa, fb, emax):
    """First-order bound of h = e^(-x) q(a^2) on cells [xa, xb]: q = c0 + c1 a^2 + c2 a^4
    rises with a^2 (c1, c2 >= 0), a^2 >= min(a^2_a, a^2_b) e^(-emax (xb - xa)) =: m on the
    cell (|d ln a^2 / dx| <= emax), so h >= e^(-x) q(m) >= q(m) e^(-x_b) where q(m) >= 0,
    q(m) e^(-x_a) where q(m) < 0 (possible only for c0 < 0)."""
    m = np.minimum(fa, fb) * np.exp(-emax * (xb - xa))
    q = c[0] + c[1] * m + c[2] * m * m
    return q * np.exp(-np.where(q < 0, xa, xb))


def lower_bounds(response, kg: KindGrid, c, upper, rtol=1e-10, rounds=40, atol=0.0,
                 max_cells=MAX_OPEN_CELLS):
    """Proven lower bound of min_x h per kind (module notes); -inf where the response
    gives no slope range.  ``upper``: a value of h reached per kind (refined minimiser).

    A cell is closed once its bound is within ``rtol`` |upper| of the best value found,
    or within ``atol`` of the size of its terms, e^(-x_a) (|c0| + c1 a^2 + c2 a^4) at
    its largest a^2 (where the terms cancel, h ~ 0: a speed-independent a^2 with c0 =
    -a^2, Dinkelbach's fixed point, leaves every cell open to rounding otherwise).  The
    bound is valid whichever cells are closed (each cell's own bound is kept); the work
    is at most ``rounds`` rounds of ``max_cells`` model calls: past that, the open cells'
    tangent bounds stand.

    Returns (lower (n,), upper (n,) updated with every node evaluated, cells bisected).
    """
    c = [float(v) for v in c]
    n = len(kg.rows)
    rng = response.slope_range(kg.rows)
    if rng is None:
        return np.full(n, -np.inf), upper, 0
    emax = np.maximum(np.abs(rng[0]), np.abs(rng[1]))
    h = _h(c, kg.x, kg.a2)
    upper = np.minimum(upper, h.min(axis=1))
    xa, xb = kg.x[:, :-1], kg.x[:, 1:]
    crude = _crude_lb(c, xa, xb, kg.a2[:, :-1], kg.a2[:, 1:], emax[:, None])
    keep = crude < (upper - rtol * np.abs(upper))[:, None]
    lower = np.where(keep, np.inf, crude).min(axis=1)
    k, j = np.nonzero(keep)
    cells = [k, xa[k, j], xb[k, j], kg.a2[k, j], kg.a2[k, j + 1], kg.da2[k, j],
             kg.da2[k, j + 1]]
    split = 0
    for _ in range(rounds):
        if cells[0].size == 0:
            break
        progress_tick("proving minima")
        k, ca, cb, fa, fb, da, db = cells
        drop = _cell_drop(response, c, kg.rows[k], ca, cb, fa, fb, emax[k])
        lb = _tangent_lb(ca, cb, _h(c, ca, fa), _h(c, cb, fb), _dh(c, ca, fa, da),
                         _dh(c, cb, fb, db), drop)
        if c[0] < 0:  # the first-order bound is exact where the terms cancel (h ~ 0)
            lb = np.maximum(lb, _crude_lb(c, ca, cb, fa, fb, emax[k]))
        a2max = np.maximum(fa, fb) * np.exp(emax[k] * (cb - ca))
        scale = np.exp(-ca) * (abs(c[0]) + c[1] * a2max + c[2] * a2max * a2max)
        open_ = lb < upper[k] - rtol * np.abs(upper[k]) - atol * scale
        np.minimum.at(lower, k[~open_], lb[~open_])
        if not open_.any():
            cells = [np.array([], int)] + [np.array([])] * 6
            break
        if np.count_nonzero(open_) > max_cells:  # the cap: these cells' bounds stand
            cells = [v[open_] for v in cells]
            break
        k, ca, cb, fa, fb, da, db = (v[open_] for v in cells)
        mid = 0.5 * (ca + cb)
        fm, dm = (np.asarray(v, float)[:, 0] for v in
                  response.evaluate(kg.rows[k], mid[:, None]))
        np.minimum.at(upper, k, _h(c, mid, fm))
        split += k.size
        cells = [np.concatenate(p) for p in ((k, k), (ca, mid), (mid, cb), (fa, fm),
                                             (fm, fb), (da, dm), (dm, db))]
    if cells[0].size:  # cells still open after every round: their bound stands
        k, ca, cb, fa, fb, da, db = cells
        drop = _cell_drop(response, c, kg.rows[k], ca, cb, fa, fb, emax[k])
        lb = _tangent_lb(ca, cb, _h(c, ca, fa), _h(c, cb, fb), _dh(c, ca, fa, da),
                         _dh(c, cb, fb, db), drop)
        np.minimum.at(lower, k, lb)
    # rounding of the model's sums (relative 1e-12 of the terms) is not in the bound
    lower = lower - 1e-12 * np.abs(lower)
    return np.minimum(lower, upper), upper, split


@dataclasses.dataclass(frozen=True)
class Problem:
    """min sum_i tau_i s.t. g_j <= 0 (module notes); one entry per constraint j.

    ``power[j]`` is 1 (dose of a^2) or 2 (of a^4); ``fractional`` maps the search
    variables rho to multipliers mu_j = rho_j / (1 + sum rho) (so c0 > 0), else mu = rho.
    ``channel[j]`` (optional; default every constraint on channel 0) names which of
    several mean squares a_c^2 constraint j doses: g_j = sum_i tau_i (p_j a_(c_j),i^(2
    power_j) - q_j) - r_j, and the Lagrangian is h_i(x) = e^(-x) (c0 + sum_j c_j
    a_(c_j),i^(2 power_j)(x)) (:meth:`terms`, :meth:`channel_residuals`; the half car's
    two seat axes, any model's exposure axes: :mod:`.branch_bound`).  The quarter car
    uses one channel (:meth:`coefficients`, :meth:`residuals`).
    """

    power: tuple
    p: tuple
    q: tuple
    r: tuple
    fractional: bool
    channel: tuple = ()

    def channels(self) -> tuple:
        """The channel of every constraint (0 where ``channel`` is not given)."""
        return tuple(self.channel) if self.channel else (0,) * len(self.power)

    def terms(self, rho):
        """(c0, c (J,) with c_j = mu_j p_j, the constant - mu.r, mu) at ``rho``."""
        rho = np.asarray(rho, float)
        mu = rho / (1.0 + rho.sum()) if self.fractional else rho
        return (1.0 - float(np.dot(mu, self.q)), mu * np.asarray(self.p, float),
                -float(np.dot(mu, self.r)), mu)

    def channel_residuals(self, w, x, a2):
        """(T, [g_j]) of a plan: weights w [h m/s], log speeds x (n,), mean squares a2
        (channels, n)."""
        tau = w * np.exp(-x)
        g = [float(np.sum(tau * (self.p[j] * a2[ch] ** pw - self.q[j]))) - self.r[j]
             for j, (ch, pw) in enumerate(zip(self.channels(), self.power, strict=True))]
        return float(tau.sum()), np.array(g)

    def coefficients(self, rho):
        """(c0, c1, c2) and the constant - mu.r of the Lagrangian at ``rho``."""
        rho = np.asarray(rho, float)
        mu = rho / (1.0 + rho.sum()) if self.fractional else rho
        c = np.array([1.0 - float(np.dot(mu, self.q)), 0.0, 0.0])
        for j, pw in enumerate(self.power):
            c[pw] += mu[j] * self.p[j]
        return c, -float(np.dot(mu, self.r)), mu

    def residuals(self, w, x, a2):
        """(T, [g_j]) of a plan: weights w [h m/s], log speeds x, mean squares a2."""
        tau = w * np.exp(-x)
        g = [float(np.sum(tau * (self.p[j] * a2 ** pw - self.q[j]))) - self.r[j]
             for j, pw in enumerate(self.power)]
        return float(tau.sum()), np.array(g)


@dataclasses.dataclass
class LagrangianResult:
    """Plan and certificate of :func:`solve_problem` (x per segment, T, bounds)."""

    x: np.ndarray
    trip: float
    lower: float
    rho: np.ndarray
    mu: np.ndarray
    info: dict

    @property
    def relative_gap(self) -> float:
        """(T - lower) / T: the plan is within this of the optimum [-]."""
        return max(self.trip - self.lower, 0.0) / self.trip if self.trip > 0 else np.inf


def _illinois(gfun, s_lo, s_hi, g_lo, g_hi, tol=1e-13, iters=200):
    """Bracketed root of a non-increasing g (g(s_lo) > 0 >= g(s_hi)): the Illinois rule,
    every fourth step a bisection (a jump of g still shrinks the bracket)."""
    last = 0
    for it in range(iters):
        if s_hi - s_lo <= tol * max(1.0, abs(s_hi)):
            break
        s = (s_lo * g_hi - s_hi * g_lo) / (g_hi - g_lo) if g_lo != g_hi else np.nan
        if it % 4 == 3 or not (s_lo < s < s_hi):
            s = 0.5 * (s_lo + s_hi)
        g = gfun(s)
        if g <= 0:
            s_hi, g_hi = s, g
            g_lo = 0.5 * g_lo if last == 1 else g_lo
            last = 1
        else:
            s_lo, g_lo = s, g
            g_hi = 0.5 * g_hi if last == -1 else g_hi
            last = -1
    return s_lo, s_hi


def bracket_root(gfun, s0=0.0):
    """(s_lo, s_hi) bracketing the least s with a non-increasing gfun(s) <= 0 (None when
    none below 700; s_lo = -inf when gfun <= 0 everywhere below): expansion from s0, then
    the Illinois rule with every fourth step a bisection."""
    return _root(gfun, s0)


def tangent_lower_bound(xa, xb, ha, hb, ga, gb, drop=0.0):
    """Least value on [xa, xb] of max(ha + (ga - drop) t, hb - (gb + drop)(delta - t)):
    a lower bound of a function with values ha, hb at the ends whose slope lies in
    [ga - drop, gb + drop] on the cell (arrays)."""
    return _tangent_lb(xa, xb, ha, hb, ga, gb, drop)


def hermite(xa, xb, fa, fb, ga, gb, x):
    """Cubic Hermite interpolant of values f and slopes g at xa, xb, evaluated at x."""
    return _hermite(xa, xb, fa, fb, ga, gb, x)


def _root(gfun, s0=0.0):
    """(s_lo, s_hi) bracketing the least s with gfun(s) <= 0; None if none below 700."""
    lo, hi = s0 - 1.0, s0 + 1.0
    g_hi = gfun(hi)
    while g_hi > 0:
        lo, hi = hi, hi + 2.0 * (hi - s0 + 1.0)
        if hi > 700.0:
            return None
        g_hi = gfun(hi)
    g_lo = gfun(lo)
    while g_lo <= 0:
        hi, g_hi = lo, g_lo
        lo = lo - 2.0 * (s0 - lo + 1.0)
        if lo < -700.0:
            return -np.inf, hi
        g_lo = gfun(lo)
    return _illinois(gfun, lo, hi, g_lo, g_hi)


class MultiplierSearch:
    """Multiplier search on a Lagrangian's minimisers: nested brackets, one per active
    constraint, over no, one and then two active constraints (the illinois-rule roots of
    :func:`bracket_root`).  A subclass gives ``plan(rho)`` -> (x*, values, T, g) and
    ``problem`` (with ``power``, one entry per constraint); used by
    :func:`solve_problem` and :mod:`.branch_bound`."""

    problem = None

    def plan(self, rho):  # pragma: no cover - the subclasses' model
        raise NotImplementedError

    def one(self, j, other):
        """(rho_lo, rho_hi) bracketing constraint j's root, the others at ``other``."""
        def rho_of(s):
            r = np.array(other, float)
            r[j] = np.exp(s) if np.isfinite(s) else 0.0
            return r

        br = _root(lambda s: self.plan(rho_of(s))[3][j])
        return None if br is None else (rho_of(br[0]), rho_of(br[1]))

    def pair(self, i, j):
        """Constraints i and j active: outer root in rho_j, inner in rho_i."""
        inner = {}

        def g(s):
            other = np.zeros(len(self.problem.power))
            other[j] = np.exp(s)
            br = self.one(i, other)
            if br is None:
                return 1.0
            inner[s] = br
            return self.plan(br[1])[3][j]

        br = _root(g)
        if br is None or br[1] not in inner:
            return None
        return inner[br[1]]

    def run(self):
        """(rho_lo, rho_hi, active constraints), or None when no multiplier is feasible."""
        n = len(self.problem.power)
        zero = np.zeros(n)
        if np.all(self.plan(zero)[3] <= 0):
            return zero, zero, ()
        for j in range(n):
            br = self.one(j, zero)
            if br is not None and np.all(np.delete(self.plan(br[1])[3], j) <= 0):
                return br[0], br[1], (j,)
        for i in range(n):
            for j in range(i + 1, n):
                br = self.pair(i, j)
                if br is not None and np.all(np.delete(self.plan(br[1])[3], [i, j]) <= 0):
                    return br[0], br[1], (i, j)
        return None


class _Search(MultiplierSearch):
    """The multiplier search of :func:`solve_problem` on the interpolated responses."""

    def __init__(self, problem, kg, w_kind):
        self.problem, self.kg, self.w = problem, kg, w_kind
        self.calls = 0

    def plan(self, rho):
        """(x*, a^2 interpolated, T, g) of the Lagrangian's minimisers at ``rho``."""
        self.calls += 1
        c, _const, _mu = self.problem.coefficients(rho)
        xs, a2s, _ = lagrangian_min(self.kg, c)
        return (xs, a2s, *self.problem.residuals(self.w, xs, a2s))


def exchange_segments(problem, seg_kind, seg_w, hi, lo, value_of=None):
    """Segments moved from the feasible side's minimiser to the other side's while every
    constraint still holds, best time saved per constraint used first: (x per segment,
    segments moved).  ``hi``/``lo`` are (x per kind, values per kind) of the two
    minimisers; ``value_of(values, j)`` picks constraint j's mean squares per kind (default:
    ``values`` itself, the one response of :class:`Problem`)."""
    x = hi[0][seg_kind].copy()
    pick = value_of or (lambda values, _j: values)

    def parts(xk, vk):
        tau = seg_w * np.exp(-xk[seg_kind])
        return tau, np.array([tau * (problem.p[j] * pick(vk, j)[seg_kind] ** pw - problem.q[j])
                              for j, pw in enumerate(problem.power)])

    t_hi, g_hi = parts(*hi)
    t_lo, g_lo = parts(*lo)
    g = g_hi.sum(axis=1) - np.asarray(problem.r)
    d_t, d_g = t_lo - t_hi, g_lo - g_hi
    cand = np.nonzero((d_t < 0) & (np.abs(lo[0] - hi[0])[seg_kind] > 1e-12))[0]
    if cand.size == 0:
        return x, 0
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = -d_t[cand] / np.maximum(d_g[:, cand], 0.0).sum(axis=0)
    order = cand[np.lexsort((-seg_w[cand], -ratio))]
    moved = 0
    for i in order:
        if np.all(g + d_g[:, i] <= 0):
            g = g + d_g[:, i]
            x[i] = lo[0][seg_kind[i]]
            moved += 1
    return x, moved


def _model_plan(response, kg, problem, w_kind, rho):
    """Minimisers at rho with the model's own a^2 there: (xs, a2, T, g)."""
    c, _const, _mu = problem.coefficients(rho)
    xs, _a2, _ = lagrangian_min(kg, c)
    a2 = np.asarray(response.evaluate(kg.rows, xs[:, None])[0], float)[:, 0]
    return (xs, a2, *problem.residuals(w_kind, xs, a2))


def _dual_bound(response, kg, problem, w_kind, rho, xs, a2):
    """Proven lower bound q(mu) on the least trip time at ``rho`` (module notes)."""
    c, const, _mu = problem.coefficients(rho)
    lower, _upper, split = lower_bounds(response, kg, c, _h(c, xs, a2))
    return float(np.sum(w_kind * lower)) + const, split


def solve_problem(problem: Problem, response, rows, x_lo, x_hi, seg_kind, seg_w,
                  m=GRID_NODES, kg: KindGrid | None = None):
    """Plan and certificate of ``problem`` by Lagrangian dual decomposition.

    Parameters
    ----------
    problem : Problem
    response : SegmentResponse
        The model, one row per segment kind (``rows``: the kinds' rows in it).
    x_lo, x_hi : array (n_kinds,)
        ln of each kind's speed bounds [ln(m/s)].
    seg_kind : int array (n_segments,)
        Each segment's kind; ``seg_w`` its length / 3600 [h m/s].
    m : int
        Grid nodes per kind.
    kg : KindGrid, optional
        The kinds' grid, ``KindGrid.build(response, rows, x_lo, x_hi, m)``, where the
        caller already has it (a whole-trips plan solves once per trip count on one grid).

    Returns
    -------
    LagrangianResult or None
        None when no multiplier gives a feasible plan.
    """
    rows = np.asarray(rows)
    if kg is None:
        kg = KindGrid.build(response, rows, np.asarray(x_lo, float), np.asarray(x_hi, float),
                            m)
    w_kind = np.bincount(seg_kind, weights=seg_w, minlength=len(rows))
    search = _Search(problem, kg, w_kind)
    found = search.run()
    unbounded = found is None and problem.fractional
    if unbounded:
        # mu = rho / (1 + rho) keeps mu.q < 1 (c0 > 0); where the per-trip dose falls with
        # speed (power-law roads with w < 2: tau a^2 ~ tau^(2 - w)) every such Lagrangian
        # is least at the top speeds, so no plan is ever feasible.  The dual bound holds
        # for every mu >= 0 (Boyd & Vandenberghe 5.1.3): search mu = rho unbounded.
        problem = dataclasses.replace(problem, fractional=False)
        calls = search.calls
        search = _Search(problem, kg, w_kind)
        search.calls = calls
        found = search.run()
    if found is None:
        return None
    rho_lo, rho_hi, active = found
    for k in range(60):  # exact feasibility with the model's own a^2
        hi = _model_plan(response, kg, problem, w_kind, rho_hi)
        if np.all(hi[3] <= 0):
            break
        rho_hi = rho_hi * (1.0 + 1e-12 * 2.0 ** k)
    else:
        return None
    lo = _model_plan(response, kg, problem, w_kind, rho_lo)
    x, moved = exchange_segments(problem, seg_kind, seg_w, hi[:2], lo[:2]) if active else \
        (hi[0][seg_kind], 0)
    trip = float(np.sum(seg_w * np.exp(-x)))
    lower, split = _dual_bound(response, kg, problem, w_kind, rho_hi, *hi[:2])
    if active:
        other, s2 = _dual_bound(response, kg, problem, w_kind, rho_lo, *lo[:2])
        lower, split = max(lower, other), split + s2
    _c, _const, mu = problem.coefficients(rho_hi)
    return LagrangianResult(x=x, trip=trip, lower=lower, rho=rho_hi, mu=mu,
                            info={"active_constraints": list(active),
                                  "lagrangian_minimisations": search.calls,
                                  "grid_nodes_per_kind": m, "kinds": len(rows),
                                  "cells_bisected": split, "segments_exchanged": moved,
                                  **({"multipliers": "unbounded (mu.q >= 1)"} if unbounded
                                     else {})})


def lowest_ratio(response, kg: KindGrid, power, w_kind, iters=40, rtol=1e-10):
    """The least time-weighted mean R = sum_i tau_i a_i^(2 power) / sum_i tau_i over
    every plan in the kinds' speed boxes, with a proven lower bound.

    Dinkelbach's iteration (Dinkelbach, Management Science 13, 1967): from the plan at
    the slowest speeds, R_(n+1) = R(x_n), x_n the minimiser of the separable
    sum_i w_i e^(-x_i) (a_i^(2 power) - R_n) (:func:`lagrangian_min`, the model's own
    a^2 at x_n).  Each step lowers R by a relative 1e-14 at least or stops; at most
    ``iters`` steps.  Proof (whether it converged or stopped at the cap): with
    F <= min_x sum_i w_i e^(-x_i) (a_i^(2 power) - R) proven by :func:`lower_bounds`
    (closing cells within ``rtol`` of their terms; a bounded number of model calls) and
    F <= 0 (R is reached), every plan has T(x) (R(x) - R) >= F, so
    R(x) >= R + F / T(x) >= R + F / T_min, T_min = sum_i w_i e^(-x_hi,i) [h] the
    shortest trip (F <= 0: the smallest T gives the lowest bound).

    Returns (x per kind, R reached, proven lower bound of R (-inf where the response
    gives no slope range), whether the iteration converged before ``iters``).  The
    fractional-trip limit p R <= 1 (A(8): p = H / 8 L^2, power 1; eVDV:
    p = VDV_K H / V^4, power 2) can be met iff min R <= 1 / p.
    """
    rows = kg.rows

    def ratio(x, a2):
        tau = w_kind * np.exp(-x)
        return float(np.sum(tau * a2 ** power) / np.sum(tau))

    xs, a2 = kg.x[:, 0], kg.a2[:, 0]
    r, converged = ratio(xs, a2), False
    for _ in range(iters):
        c = np.zeros(3)
        c[0], c[power] = -r, 1.0
        xm, _a2, _ = lagrangian_min(kg, c)
        a2m = np.asarray(response.evaluate(rows, xm[:, None])[0], float)[:, 0]
        rm = ratio(xm, a2m)
        if not rm < r * (1.0 - 1e-14):
            converged = True
            break
        xs, a2, r = xm, a2m, rm
    c = np.zeros(3)
    c[0], c[power] = -r, 1.0
    lower, _upper, _ = lower_bounds(response, kg, c, _h(c, xs, a2), atol=rtol)
    f = min(float(np.sum(w_kind * lower)), 0.0)
    t_min = float(np.sum(w_kind * np.exp(-kg.x[:, -1])))
    return xs, r, (r + f / t_min) if np.isfinite(f) else -np.inf, converged
