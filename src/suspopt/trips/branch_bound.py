"""Lagrangian dual decomposition of speed plans with several mean squares per segment.

A model's daily limits dose one mean square per exposure axis (a half car's seat: a_wz^2
and (1.4 a_wx)^2, ISO 2631-1 Annex B), each also in the fourth power for the eVDV, so the
:class:`~.lagrangian.Problem` carries a ``channel`` per constraint and the Lagrangian of
segment kind i is (Boyd & Vandenberghe, Convex Optimization, 2004, 5.1-5.2)

    h_i(x) = e^(-x) (c0 + sum_j c_j a_(c_j),i^(2 power_j)(x)),   x = ln v,

one 1-D global minimisation per kind over its admissible speeds, the same decomposition as
:mod:`.lagrangian` with any model's responses on fixed rules (:mod:`.rule_response`).

**Admissible speeds** (:func:`admissible_sets`): the per-segment limits (axis rms, tyre
force per wheel, travel per wheel) need not hold on one interval of speeds (a wheelbase
filter makes the responses oscillate in v).  Cells of ln v are classified by the rigorous
cell bounds: inside (every upper bound within its cap), outside (a lower bound above a
cap) or mixed, which are bisected; the plan uses the union of the inside cells, the lower
bound the union of the inside and the remaining (tiny) mixed cells, a superset.

**The plan on a route** (:class:`RoutePlan`).  Each node of a best-first branch and
bound (Horst & Tuy, Global Optimization, 1996, ch. 4) restricts every segment's speeds to
an interval of ln v; on it: (1) the grid LP, each segment a mix of its grid nodes (the
convex hull of the grid problem; its value is the maximum of the grid's dual, its
multipliers the dual's maximiser, HiGHS); (2) the grid search: the best pure grid plan
reached by single and pair moves from the LP's rounding and from the slowest plan, so no
plan of the grid that these moves reach beats the answer; (3) SLSQP on the model itself
from that feasible plan within its speed intervals, kept only as far as it stays
feasible; (4) the proven dual bound q(mu) at the better (by the grid's estimate) of the
LP's and the plan's KKT multipliers, never below the trip time at the node's fastest
speeds (q(0)).  A multiplier above 1 is allowed (c0 = 1 - mu.q < 0 on a road whose dose
per trip barely depends on the speed, w near 2).  Where the bound is not within the
tolerance of the best plan, the segment contributing most to the gap,
w_i (h_i(x_i) - min h_i), is split at a grid node between its plan's speed and the
Lagrangian's minimiser; a node whose grid LP is infeasible is closed only when the
phase-1 Lagrangian (no time term, the phase-1 LP's multipliers on the simplex) is
proven positive.  The lower bound returned is the least bound of the open nodes.

**One segment** (:func:`~.decomposition.fastest_feasible`): the least trip time is
at the fastest feasible speed, found by interval bounds of every constraint on cells of
ln v.

**Proof of the 1-D minimum** (:func:`kind_lower_bound`).  On a cell [x_a, x_b] the
bounds give intervals of every a_c^2 and of d a_c^2 / dx, hence (interval arithmetic) of
h and of h'.  h >= e^(-x_b) (c0 + sum_j c_j lo_j) (first order; e^(-x_a) where the bracket
may be negative) and h >= max(h_a + s_lo t,
h_b - s_hi (delta - t)) with [s_lo, s_hi] the interval of h' (second order near a
minimum, where the interval of h' shrinks to ~0).  Cells whose bound is not within
``atol`` of the best value found are bisected (new model evaluations) for up to
``rounds`` rounds.  The bound is of the model as evaluated (the fixed rules of
:class:`~.rule_response.RuleResponse`), rounding of its sums aside (relative
1e-12 subtracted).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .._progress import tick as progress_tick
from .lagrangian import LagrangianResult, Problem, tangent_lower_bound
from .rule_response import interval_product

__all__ = ["KindData", "admissible_sets", "build_kinds", "kind_lower_bound", "RoutePlan",
           "MAX_CELLS"]

#: Most cells a classification level or a bound round holds per kind.
MAX_CELLS = 1 << 15


@dataclasses.dataclass
class KindData:
    """Per kind: the admissible intervals, the grid of nodes in them and the cells.

    ``x`` (n, m) nodes (ln v), ``f``/``d`` (C, n, m) the dose channels' mean squares and
    derivatives there, ``part`` (n, m) the interval of each node (-1: padding), ``cells``
    one dict per kind (xa, xb, fa, fb, da, db, lo, hi, dlo, dhi, inside).
    """

    x: np.ndarray
    f: np.ndarray
    d: np.ndarray
    part: np.ndarray
    cells: list
    intervals: list


def admissible_sets(response, kind, x_lo, x_hi, caps, n0=128, levels=36):
    """(inside intervals [(l, u)] in ln v, mixed cells (xa, xb)) of one kind under
    ``caps`` {channel index: mean-square cap} (module notes)."""
    if not caps:
        return [(x_lo, x_hi)], (np.empty(0), np.empty(0))
    idx, cap = list(caps), np.array(list(caps.values()))[:, None]
    edges = np.linspace(x_lo, x_hi, n0 + 1)
    xa, xb = edges[:-1], edges[1:]
    inside, mixed = [], (np.empty(0), np.empty(0))
    for level in range(levels):
        lo, hi = response.bounds(kind, np.exp(xa), np.exp(xb), channels=idx)
        inn = np.all(hi <= cap, axis=0)
        mix = ~inn & ~np.any(lo > cap, axis=0)
        inside += list(zip(xa[inn], xb[inn], strict=True))
        xa, xb = xa[mix], xb[mix]
        if xa.size == 0 or level == levels - 1 or 2 * xa.size > MAX_CELLS:
            mixed = (xa, xb)
            break
        mid = 0.5 * (xa + xb)
        xa, xb = np.concatenate([xa, mid]), np.concatenate([mid, xb])
    inside.sort()
    merged = []
    for a, b in inside:
        if merged and a <= merged[-1][1]:
            merged[-1] = (merged[-1][0], max(b, merged[-1][1]))
        else:
            merged.append((a, b))
    return merged, mixed


def _grid_nodes(intervals, m):
    """Nodes (m,) over the intervals (at least both ends of each) and their interval ids."""
    total = sum(b - a for a, b in intervals)
    counts = [max(2, int(round(m * (b - a) / total))) if total > 0 else 2
              for a, b in intervals]
    xs, ids = [], []
    for j, ((a, b), c) in enumerate(zip(intervals, counts, strict=True)):
        pts = np.linspace(a, b, c) if b > a else np.array([a])
        xs.append(pts)
        ids.append(np.full(pts.size, j))
    return np.concatenate(xs), np.concatenate(ids)


def _cell_dict(response, kind, dose, xa, xb, fa, fb, da, db, inside):
    lo, hi, dlo, dhi = response.bounds(kind, np.exp(xa), np.exp(xb), True, dose)
    return {"xa": xa, "xb": xb, "fa": fa, "fb": fb, "da": da, "db": db, "lo": lo,
            "hi": hi, "dlo": dlo, "dhi": dhi, "inside": inside}


def build_kinds(response, dose, x_lo, x_hi, caps, m=384, prove=True):
    """:class:`KindData` of every kind: admissible sets, grids, cells with their bounds.

    ``dose``: the channel indices the constraints dose; ``caps`` {channel: cap} of the
    per-segment limits; ``prove`` False skips the cells' bounds (no lower bound: a fast
    plan for a design search).  Returns (KindData, None), or (None, kind) where a kind has
    no admissible speed.
    """
    nodes, parts, vals, ders, cells, ivs = [], [], [], [], [], []
    for k in range(len(x_lo)):
        progress_tick("admissible speeds")
        intervals, (ma, mb) = admissible_sets(response, k, x_lo[k], x_hi[k], caps)
        if not intervals:
            return None, k
        x, part = _grid_nodes(intervals, m)
        f, d = response.evaluate(k, np.exp(x), dose)
        same = (part[1:] == part[:-1]) & (x[1:] > x[:-1])
        i = np.nonzero(same)[0]
        xa, xb = x[i], x[i + 1]
        fa, fb, da, db, inside = f[:, i], f[:, i + 1], d[:, i], d[:, i + 1], np.ones(i.size, bool)
        if ma.size:
            f_a, d_a = response.evaluate(k, np.exp(ma), dose)
            f_b, d_b = response.evaluate(k, np.exp(mb), dose)
            xa, xb = np.concatenate([xa, ma]), np.concatenate([xb, mb])
            fa, fb = np.concatenate([fa, f_a], 1), np.concatenate([fb, f_b], 1)
            da, db = np.concatenate([da, d_a], 1), np.concatenate([db, d_b], 1)
            inside = np.concatenate([inside, np.zeros(ma.size, bool)])
        cells.append(_cell_dict(response, k, dose, xa, xb, fa, fb, da, db, inside) if prove
                     else None)
        nodes.append(x)
        parts.append(part)
        vals.append(f)
        ders.append(d)
        ivs.append(intervals)
    width = max(x.size for x in nodes)

    def pad(a, fill):
        return np.concatenate([a, np.repeat(a[..., -1:] if fill is None else
                                            np.full(a.shape[:-1] + (1,), fill),
                                            width - a.shape[-1], axis=-1)], axis=-1)

    return KindData(np.stack([pad(x, None) for x in nodes]),
                    np.stack([pad(f, None) for f in vals], axis=1),
                    np.stack([pad(d, None) for d in ders], axis=1),
                    np.stack([pad(p, -1) for p in parts]), cells, ivs), None


def _h(c0, cj, chan, power, x, f):
    """e^(-x) (c0 + sum_j c_j f[chan_j]^power_j); f (C, ...) like x."""
    acc = np.full(np.shape(x), float(c0))
    for c, ch, pw in zip(cj, chan, power, strict=True):
        if c != 0.0:
            acc = acc + c * f[ch] ** pw
    return np.exp(-x) * acc


def _cell_bound(cl, c0, cj, chan, power):
    """Lower bound of h on each cell (module notes) and h at both ends."""
    fl, fh, dl, dh = cl["lo"], cl["hi"], cl["dlo"], cl["dhi"]
    acc_lo = np.full(cl["xa"].shape, float(c0))
    i_lo, i_hi = np.full(cl["xa"].shape, -float(c0)), np.full(cl["xa"].shape, -float(c0))
    for c, ch, pw in zip(cj, chan, power, strict=True):
        if c == 0.0:
            continue
        if pw == 1:
            F_lo, F_hi, D_lo, D_hi = fl[ch], fh[ch], dl[ch], dh[ch]
        else:
            F_lo, F_hi = fl[ch] ** 2, fh[ch] ** 2
            D_lo, D_hi = interval_product(2.0 * fl[ch], 2.0 * fh[ch], dl[ch], dh[ch])
        acc_lo = acc_lo + c * F_lo
        i_lo, i_hi = i_lo - c * F_hi + c * D_lo, i_hi - c * F_lo + c * D_hi
    s_lo, s_hi = interval_product(np.exp(-cl["xb"]), np.exp(-cl["xa"]), i_lo, i_hi)
    ha = _h(c0, cj, chan, power, cl["xa"], cl["fa"])
    hb = _h(c0, cj, chan, power, cl["xb"], cl["fb"])
    tan = tangent_lower_bound(cl["xa"], cl["xb"], ha, hb, s_lo, s_hi, 0.0)
    first = np.where(acc_lo >= 0, np.exp(-cl["xb"]), np.exp(-cl["xa"])) * acc_lo
    return np.maximum(first, tan), ha, hb


def _split(response, kind, dose, cl, keep):
    """The cells ``keep`` bisected, with the model at the midpoints and the new bounds."""
    xa, xb = cl["xa"][keep], cl["xb"][keep]
    mid = 0.5 * (xa + xb)
    fm, dm = response.evaluate(kind, np.exp(mid), dose)
    inside = np.concatenate([cl["inside"][keep]] * 2)
    new = _cell_dict(response, kind, dose, np.concatenate([xa, mid]), np.concatenate([mid, xb]),
                     np.concatenate([cl["fa"][:, keep], fm], 1),
                     np.concatenate([fm, cl["fb"][:, keep]], 1),
                     np.concatenate([cl["da"][:, keep], dm], 1),
                     np.concatenate([dm, cl["db"][:, keep]], 1), inside)
    return new, mid, fm, cl["inside"][keep]


def kind_lower_bound(response, kind, dose, cells, terms, chan, power, upper, atol,
                     rounds=48):
    """Proven lower bound of min h of one kind on ``cells`` (module notes); ``upper`` a
    value of h reached there; cells whose bound is within ``atol`` of the best value
    found are closed.  Returns (lower, upper, cells bisected)."""
    c0, cj = terms
    cl, lower, split = cells, np.inf, 0
    upper = float(upper)
    for r in range(rounds + 1):
        if cl["xa"].size == 0:
            break
        lb, ha, hb = _cell_bound(cl, c0, cj, chan, power)
        ins = cl["inside"]
        if ins.any():
            upper = min(upper, float(np.min(np.where(ins, np.minimum(ha, hb), np.inf))))
        open_ = lb < upper - atol
        if (~open_).any():
            lower = min(lower, float(lb[~open_].min()))
        if not open_.any() or r == rounds or 2 * int(open_.sum()) > MAX_CELLS:
            if open_.any():
                lower = min(lower, float(lb[open_].min()))
            break
        cl, mid, fm, ins_m = _split(response, kind, dose, cl, open_)
        split += int(open_.sum())
        progress_tick("proving minima")
    lower = lower - 1e-12 * abs(lower)
    return min(lower, upper), upper, split




def _restrict_cells(cl, a, b):
    """The cells of ``cl`` that meet (a, b) (a superset of the set: a valid bound)."""
    keep = (cl["xa"] < b) & (cl["xb"] > a)
    return {key: v[..., keep] for key, v in cl.items()}


class RoutePlan:
    """The plan problem on a route's segments over the kinds' grids (module notes):
    the grid LP, the grid search, the local refinement, the proven dual bound, and the
    branch and bound (:meth:`solve`).

    ``problem`` (constraints on the dose channels), ``response`` with the channel indices
    ``dose`` it doses, ``kd`` (:func:`build_kinds`), ``seg_kind`` (n,), ``seg_w`` (n,)
    length / 3600 [h m/s].
    """

    def __init__(self, problem: Problem, response, dose, kd: KindData, seg_kind, seg_w):
        self.pb, self.resp, self.dose, self.kd = problem, response, list(dose), kd
        self.kind, self.w = np.asarray(seg_kind), np.asarray(seg_w, float)
        self.chan, self.power = problem.channels(), problem.power
        self.p, self.q, self.r = (np.asarray(v, float) for v in (problem.p, problem.q,
                                                                 problem.r))
        self.X = kd.x[self.kind]
        self.F = kd.f[:, self.kind]
        self.part = kd.part[self.kind]
        self.base = self.part >= 0
        self.cells = list(kd.cells)
        self.t = self.w[:, None] * np.exp(-self.X)
        self.G = np.stack([self.t * (self.p[j] * self.F[c] ** pw - self.q[j])
                           for j, (c, pw) in enumerate(zip(self.chan, self.power,
                                                           strict=True))])
        self.stats = {"branch_and_bound_nodes": 0, "lp_solves": 0, "dual_bounds_proven": 0,
                      "cells_bisected": 0, "local_refinements": 0}
        self._cache = {}

    # -- the model at a plan ---------------------------------------------------------
    def model(self, x):
        """(T, dT/dx, g (J,), dg/dx (J, n)) of the plan x (ln v per segment), the model's
        own mean squares (memoised)."""
        key = x.tobytes()
        if key not in self._cache:
            f, d = np.empty((len(self.dose), x.size)), np.empty((len(self.dose), x.size))
            for k in np.unique(self.kind):
                sel = self.kind == k
                f[:, sel], d[:, sel] = self.resp.evaluate(int(k), np.exp(x[sel]), self.dose)
            tau = self.w * np.exp(-x)
            g, dg = [], []
            for j, (c, pw) in enumerate(zip(self.chan, self.power, strict=True)):
                fp = f[c] ** pw
                g.append(float(np.sum(tau * (self.p[j] * fp - self.q[j]))) - self.r[j])
                dg.append(tau * (self.q[j] - self.p[j] * fp
                                 + self.p[j] * pw * f[c] ** (pw - 1) * d[c]))
            self._cache[key] = (float(tau.sum()), -tau, np.array(g), np.array(dg), f)
        return self._cache[key]

    def mask(self, node):
        a, b = node
        return self.base & (self.X >= a[:, None]) & (self.X <= b[:, None])

    # -- the grid ----------------------------------------------------------------------
    def lp(self, mask):
        """The grid LP (each segment a mix of its allowed nodes: the convex hull of the
        grid problem, whose value is the grid dual's maximum): (mix (n, m), mu) or, when
        even the mix is infeasible, (None, mu of the phase-1 LP on the simplex)."""
        from scipy.optimize import linprog

        self.stats["lp_solves"] += 1
        n = mask.shape[0]
        ii, jj = np.nonzero(mask)
        a_eq = np.zeros((n, ii.size))
        a_eq[ii, np.arange(ii.size)] = 1.0
        a_ub = self.G[:, ii, jj]
        res = linprog(self.t[ii, jj], a_ub, self.r, a_eq, np.ones(n), bounds=(0, None),
                      method="highs")
        if res.status == 0:
            mix = np.zeros(mask.shape)
            mix[ii, jj] = res.x
            return mix, np.maximum(-np.asarray(res.ineqlin.marginals), 0.0)
        cost = np.zeros(ii.size + 1)
        cost[-1] = 1.0
        ph = linprog(cost, np.hstack([a_ub, -np.ones((a_ub.shape[0], 1))]), self.r,
                     np.hstack([a_eq, np.zeros((n, 1))]), np.ones(n),
                     bounds=[(0, None)] * ii.size + [(None, None)], method="highs")
        mu = np.maximum(-np.asarray(ph.ineqlin.marginals), 0.0) if ph.status == 0 else \
            np.full(len(self.power), 1.0 / len(self.power))
        return None, mu / max(mu.sum(), 1e-300)

    def grid_search(self, mask, start):
        """Best pure grid plan reached from ``start`` (node per segment) by single and
        pair moves (first to feasibility, then to less time): (nodes, feasible)."""
        n = start.size
        rows = np.arange(n)
        cur = start.copy()
        pairs = [(i, k) for i in range(n) for k in range(i + 1, n)]
        use_pairs = len(pairs) * self.X.shape[1] ** 2 <= 4_000_000
        for _ in range(20 * n + 20):
            tc, gc = self.t[rows, cur], self.G[:, rows, cur]
            T, g = tc.sum(), gc.sum(axis=1) - self.r
            new_t = T - tc[:, None] + self.t
            new_g = g[:, None, None] - gc[:, :, None] + self.G
            if not np.all(g <= 0):
                viol = np.where(mask, np.maximum(new_g, 0.0).sum(axis=0), np.inf)
                i, j = np.unravel_index(np.argmin(viol), viol.shape)
                if not viol[i, j] < np.maximum(g, 0.0).sum():
                    return cur, False
                cur[i] = j
                continue
            score = np.where(mask & np.all(new_g <= 0, axis=0), new_t, np.inf)
            i, j = np.unravel_index(np.argmin(score), score.shape)
            best, move = score[i, j], ((i, j),)
            if use_pairs:
                for i1, i2 in pairs:
                    tt = T - tc[i1] - tc[i2] + self.t[i1][:, None] + self.t[i2][None, :]
                    gg = (g - gc[:, i1] - gc[:, i2])[:, None, None] + \
                        self.G[:, i1][:, :, None] + self.G[:, i2][:, None, :]
                    ok = mask[i1][:, None] & mask[i2][None, :] & np.all(gg <= 0, axis=0)
                    sc = np.where(ok, tt, np.inf)
                    j1, j2 = np.unravel_index(np.argmin(sc), sc.shape)
                    if sc[j1, j2] < best:
                        best, move = sc[j1, j2], ((i1, j1), (i2, j2))
            if not best < T * (1.0 - 1e-14):
                return cur, True
            for i, j in move:
                cur[i] = j
        return cur, bool(np.all(self.G[:, rows, cur].sum(axis=1) - self.r <= 0))

    def insert(self, i, x_new, x_near):
        """Add the grid node x_new (ln v) to segment i (in the admissible interval of its
        node nearest ``x_near``) and split the proof cell holding it; returns x_new."""
        k = int(self.kind[i])
        j = int(np.argmin(np.where(self.base[i], np.abs(self.X[i] - x_near), np.inf)))
        f, d = self.resp.evaluate(k, np.exp([x_new]), self.dose)
        col = np.zeros(self.kind.size, bool)
        col[i] = True
        self.X = np.concatenate([self.X, np.where(col[:, None], x_new, self.X[:, :1])], axis=1)
        new_f = np.where(col[None, :, None], f[:, None, :1], self.F[:, :, :1])
        self.F = np.concatenate([self.F, new_f], axis=2)
        self.part = np.concatenate([self.part, np.where(col, self.part[i, j], -1)[:, None]],
                                   axis=1)
        self.base = self.part >= 0
        self.t = self.w[:, None] * np.exp(-self.X)
        new_g = [self.t[:, -1] * (self.p[jj] * self.F[c][:, -1] ** pw - self.q[jj])
                 for jj, (c, pw) in enumerate(zip(self.chan, self.power, strict=True))]
        self.G = np.concatenate([self.G, np.array(new_g)[:, :, None]], axis=2)
        cl = self.cells[k]
        hit = (cl["xa"] < x_new) & (cl["xb"] > x_new)
        if hit.any():
            q = int(np.nonzero(hit)[0][0])
            keep = np.ones(cl["xa"].size, bool)
            keep[q] = False
            part = _cell_dict(self.resp, k, self.dose, np.array([cl["xa"][q], x_new]),
                              np.array([x_new, cl["xb"][q]]),
                              np.stack([cl["fa"][:, q], f[:, 0]], 1),
                              np.stack([f[:, 0], cl["fb"][:, q]], 1),
                              np.stack([cl["da"][:, q], d[:, 0]], 1),
                              np.stack([d[:, 0], cl["db"][:, q]], 1),
                              np.repeat(cl["inside"][q], 2))
            self.cells[k] = {key: np.concatenate([v[..., keep], part[key]], axis=-1)
                             for key, v in cl.items()}
        return float(x_new)

    # -- the continuous plan --------------------------------------------------------------
    def bounds_of(self, nodes, node):
        """Each segment's speed interval (ln v) around its grid node within the node."""
        a, b = node
        lo, hi = np.empty(nodes.size), np.empty(nodes.size)
        for i, j in enumerate(nodes):
            k = self.kind[i]
            left, right = self.kd.intervals[k][int(self.part[i, j])]
            lo[i], hi[i] = max(left, a[i]), min(right, b[i])
        return lo, hi

    def refine(self, x0, lo, hi):
        """SLSQP from the feasible plan x0 within [lo, hi] on the model itself, then
        the last point on the way from x0 that meets every constraint: (x, T)."""
        from scipy.optimize import minimize

        self.stats["local_refinements"] += 1
        T0 = self.model(x0)[0]
        sc = np.where(self.r != 0, 1.0, T0)
        cons = {"type": "ineq", "fun": lambda x: -self.model(x)[2] / sc,
                "jac": lambda x: -self.model(x)[3] / sc[:, None]}
        res = minimize(lambda x: self.model(x)[0] / T0, x0, jac=lambda x: self.model(x)[1] / T0,
                       bounds=list(zip(lo, hi, strict=True)), constraints=[cons],
                       method="SLSQP", options={"ftol": 1e-16, "maxiter": 200})
        x1 = np.clip(res.x, lo, hi)
        for s in (1.0, 1 - 1e-13, 1 - 1e-11, 1 - 1e-9, 1 - 1e-7, 1 - 1e-5, 1 - 1e-3, 0.9,
                  0.5):
            xs = x0 + s * (x1 - x0)
            T, _dT, g, _dg, _f = self.model(xs)
            if np.all(g <= 0) and T < T0:
                return xs, T
        return x0, T0

    def kkt_mu(self, x, lo, hi):
        """Multipliers of the KKT conditions at x (non-negative least squares over the
        free speeds and the active constraints)."""
        from scipy.optimize import nnls

        T, dT, g, dg, _f = self.model(x)
        free = (x > lo + 1e-9) & (x < hi - 1e-9)
        act = g >= -1e-7 * np.where(self.r != 0, 1.0, T)
        mu = np.zeros(g.size)
        if free.any() and act.any():
            mu[act] = nnls(dg[act][:, free].T, -dT[free])[0]
        return mu

    # -- the dual bound ---------------------------------------------------------------------
    def terms(self, mu, time=1.0):
        return time - float(mu @ self.q), mu * self.p, -float(mu @ self.r)

    def grid_dual(self, mu, mask, time=1.0):
        """(grid estimate of q(mu) (not proven), h on the grid (n, m))."""
        c0, cj, const = self.terms(mu, time)
        h = np.where(mask, _h(c0, cj, self.chan, self.power, self.X, self.F), np.inf)
        return const + float(np.sum(self.w * h.min(axis=1))), h

    def proven_dual(self, mu, node, mask, time=1.0, budget=0.0):
        """Proven lower bound q(mu) on the node's least trip time (``time`` 0: of the
        phase-1 Lagrangian, > 0 proves the node infeasible).  Each segment's minimum is
        resolved to within budget / n of its weight: the bound is within ``budget`` [h]
        of q(mu)."""
        self.stats["dual_bounds_proven"] += 1
        c0, cj, const = self.terms(mu, time)
        _est, h = self.grid_dual(mu, mask, time)
        a, b = node
        done, total = {}, const
        budget = budget / self.kind.size
        for i in range(self.kind.size):
            key = (int(self.kind[i]), float(a[i]), float(b[i]))
            if key not in done:
                k = key[0]
                cells = _restrict_cells(self.cells[k], a[i], b[i])
                up = float(h[i].min())
                low, _u, s = kind_lower_bound(self.resp, k, self.dose, cells, (c0, cj),
                                              self.chan, self.power, up, budget / self.w[i])
                self.stats["cells_bisected"] += s
                done[key] = low
            total += self.w[i] * done[key]
        return float(total)

    def fastest_time(self, node, mask):
        """Trip time at every segment's fastest speed in the node (its allowed nodes and,
        with the proof's cells, the cells of uncertain admissibility): a bound the node's
        plans cannot beat (q at mu = 0)."""
        x = np.where(mask, self.X, -np.inf).max(axis=1)
        if self.cells[0] is not None:
            for i in range(x.size):
                cl = _restrict_cells(self.cells[self.kind[i]], node[0][i], node[1][i])
                if cl["xb"].size:
                    x[i] = max(x[i], min(float(cl["xb"].max()), node[1][i]))
        return float(np.sum(self.w * np.exp(-x)))

    # -- branch and bound -----------------------------------------------------------------
    def evaluate(self, node):
        """One node: the grid LP, the grid search from its rounding and from the slowest
        plan, the refinement of the best pure plan, the candidate multipliers (the plan's
        KKT multipliers first, then the LP's) and the grid's estimate of the best bound
        (not proven: :meth:`prove`)."""
        mask = self.mask(node)
        rows = np.arange(self.kind.size)
        mix, mu = self.lp(mask)
        ev = {"node": node, "plan": None, "mu": mu, "mix": mix, "cands": [mu],
              "floor": self.fastest_time(node, mask)}
        starts = [np.argmax(mask, axis=1)] + ([] if mix is None else [np.argmax(mix, axis=1)])
        best = None
        for st in starts:
            cur, ok = self.grid_search(mask, st)
            T = float(self.t[rows, cur].sum())
            if ok and (best is None or T < best[1]):
                best = (cur, T)
        if best is None:
            ev["est"] = np.inf if mix is None else self.grid_dual(mu, mask)[0]
            return ev
        lo, hi = self.bounds_of(best[0], node)
        x, T = self.refine(self.X[rows, best[0]], lo, hi)
        ev["plan"] = (x, T)
        ev["mu"] = self.kkt_mu(x, lo, hi)
        ev["cands"] = [ev["mu"]] + ([] if mix is None else [mu])
        ev["est"] = max(self.grid_dual(m, mask)[0] for m in ev["cands"])
        c0, cj, _const = self.terms(ev["mu"])
        _e, h = self.grid_dual(ev["mu"], mask)
        hx = _h(c0, cj, self.chan, self.power, x, self.model(x)[4])
        ev["xhat"] = self.X[rows, np.argmin(h, axis=1)]
        ev["contrib"] = self.w * (hx - h.min(axis=1))
        return ev

    def prove(self, ev, target, rtol=4e-7):
        """Proven lower bound of a node (memoised): the phase-1 bound where no plan is
        known and the grid LP is infeasible (inf when positive), else the best of the
        candidates' dual bounds, resolved to what closing at ``target`` needs."""
        if "lower" in ev:
            return ev["lower"]
        node, mask = ev["node"], self.mask(ev["node"])
        low = ev["floor"]
        if ev["plan"] is None and ev["mix"] is None:
            if self.proven_dual(ev["mu"], node, mask, time=0.0,
                                budget=rtol * ev["floor"]) > 0.0:
                low = np.inf
        else:
            tight = rtol * ev["floor"]
            slack = max(tight, 0.5 * (ev["est"] - target) if np.isfinite(target) else 0.0)
            budgets = (slack, tight) if slack > 2.0 * tight else (tight,)
            for budget in budgets:  # loose first where that may be enough to close
                for m in ev["cands"]:
                    low = max(low, self.proven_dual(m, node, mask, budget=budget))
                    if low >= target:
                        break
                if low >= target:
                    break
        ev["lower"] = low
        return low

    def _split_segment(self, mix, mask):
        """(segment, cut) of the segment the grid LP mixes over the widest span of
        speeds (the convex hull's gap), cut at the allowed node nearest the middle of
        its mix's two outermost nodes; None when every mix spans at most two nodes."""
        best = None
        for i in range(mix.shape[0]):
            idx = np.nonzero(mix[i] > 1e-9)[0]
            if idx.size < 2:
                continue
            a, b = self.X[i, idx].min(), self.X[i, idx].max()
            inner = np.nonzero(mask[i] & (self.X[i] > a + 1e-12) & (self.X[i] < b - 1e-12))[0]
            if inner.size and (best is None or b - a > best[0]):
                j = inner[np.argmin(np.abs(self.X[i, inner] - 0.5 * (a + b)))]
                best = (b - a, i, self.X[i, j])
        return None if best is None else (best[1], best[2])

    def branch(self, ev):
        """Two children splitting one segment's speeds at a grid node: between the plan's
        speed and the Lagrangian's minimiser on the segment contributing most to the gap
        (or the middle of the widest segment where no plan is known); None if none."""
        node, mask = ev["node"], self.mask(ev["node"])
        cut, seg = None, None
        if ev["plan"] is None:
            cnt = mask.sum(axis=1)
            seg = int(np.argmax(cnt))
            idx = np.nonzero(mask[seg])[0]
            if idx.size >= 3:
                cut = self.X[seg, idx[idx.size // 2]]
        elif ev["mix"] is not None and (split := self._split_segment(ev["mix"], mask)):
            seg, cut = split
        else:
            x, xhat, contrib = ev["plan"][0], ev["xhat"], ev["contrib"]
            for i in np.argsort(-contrib):
                if not contrib[i] > 0:
                    break
                a, b = sorted((x[i], xhat[i]))
                idx = np.nonzero(mask[i] & (self.X[i] > a + 1e-12) & (self.X[i] < b - 1e-12))[0]
                if idx.size:
                    j = idx[np.argmin(np.abs(self.X[i, idx] - 0.5 * (a + b)))]
                    cut, seg = self.X[i, j], int(i)
                    break
                if b - a > 1e-9 and self.cells[0] is not None:  # no node between: add one
                    cut, seg = self.insert(int(i), 0.5 * (a + b), x[i]), int(i)
                    break
        if cut is None:
            return None
        left = (node[0].copy(), node[1].copy())
        right = (node[0].copy(), node[1].copy())
        left[1][seg], right[0][seg] = cut, cut
        return left, right

    def solve(self, prove=True, tol=5e-7, max_nodes=41):
        """Best-first branch and bound (Horst & Tuy 1996, ch. 4) on the segments' speeds:
        (LagrangianResult or None, proven infeasible).  Nodes are taken in the order of
        the grid's estimate of their bound; a node whose estimate reaches the best plan's
        time (1 - ``tol``) is proven and closed when its proof does, otherwise split.
        The lower bound is the least proven bound of the closed, unsplittable and open
        nodes (``prove`` False: the fastest-speed bound, q(0), no proof)."""
        import heapq

        n = self.kind.size
        best, heap, done, tick, stopped = None, [], [], 0, []

        def run(node):
            nonlocal best, tick
            self.stats["branch_and_bound_nodes"] += 1
            progress_tick("branch and bound")
            ev = self.evaluate(node)
            if ev["plan"] is not None and (best is None or ev["plan"][1] < best[1]):
                best = (*ev["plan"], ev["mu"])
            tick += 1
            heapq.heappush(heap, (ev["est"], tick, ev))

        def target():
            return best[1] * (1.0 - tol) if best is not None else np.inf

        def bound(ev):
            return self.prove(ev, target()) if prove else ev["floor"]

        run((np.full(n, -np.inf), np.full(n, np.inf)))
        while heap and prove:
            est, _t, ev = heapq.heappop(heap)
            if est >= target() and bound(ev) >= target():
                done.append(ev)
                continue
            if self.stats["branch_and_bound_nodes"] + 2 > max_nodes:
                heapq.heappush(heap, (est, _t, ev))
                stopped.append(f"the branch and bound's budget of {max_nodes} nodes was spent")
                break
            kids = self.branch(ev)
            if kids is None:
                done.append(ev)
                stopped.append("a node's gap could not be split further")
                continue
            for kid in kids:
                run(kid)
        lower = min([bound(ev) for ev in done] + [bound(h[2]) for h in heap] + [np.inf])
        if best is None:
            return None, bool(lower == np.inf)
        x, T, mu = best
        info = dict(self.stats)
        info["method_detail"] = "branch and bound on the segments' speeds"
        if stopped:
            info["search_stopped"] = stopped[-1]
        g = self.model(x)[2]
        info["active_constraints"] = [int(j) for j in np.nonzero(
            g >= -1e-9 * np.where(self.r != 0, 1.0, T))[0]]
        return LagrangianResult(x=x, trip=T, lower=float(min(lower, T)), rho=mu, mu=mu,
                                info=info), False
