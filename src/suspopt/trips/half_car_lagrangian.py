"""Lagrangian dual decomposition of half-car speed plans: several mean squares per segment.

The half car's daily limits dose two different mean squares (the seat's a_wz^2 and
(1.4 a_wx)^2, ISO 2631-1 Annex B), each also in the fourth power for the eVDV, so the
:class:`~.lagrangian.Problem` carries a ``channel`` per constraint and the Lagrangian of
segment kind i is (Boyd & Vandenberghe, Convex Optimization, 2004, 5.1-5.2)

    h_i(x) = e^(-x) (c0 + sum_j c_j a_(c_j),i^(2 power_j)(x)),   x = ln v,

one 1-D global minimisation per kind over its admissible speeds, the same decomposition as
:mod:`.lagrangian` with the half car's responses (:mod:`.half_car_response`).

**Admissible speeds** (:func:`admissible_sets`): the per-segment limits (seat rms, tyre
force per axle, travel per axle) need not hold on one interval of speeds (the wheelbase
filter makes the responses oscillate in v).  Cells of ln v are classified by the rigorous
cell bounds: inside (every upper bound within its cap), outside (a lower bound above a
cap) or mixed, which are bisected; the plan uses the union of the inside cells, the lower
bound the union of the inside and the remaining (tiny) mixed cells, a superset.

**Closing a gap by splitting** (:func:`solve_split`).  The problem is not convex: at
the critical multiplier a kind's minimiser may jump between two basins, and a kind with
one segment cannot be split between them (the dual's gap).  Then that kind's speeds are
split between the basins and each half solved alone; the least of their lower bounds is
again a lower bound of the whole (a spatial branch and bound; Horst & Tuy, Global
Optimization, 1996, ch. 4), and the better plan is kept.

**Proof of the 1-D minimum** (:func:`kind_lower_bound`).  On a cell [x_a, x_b] the
bounds give intervals of every a_c^2 and of d a_c^2 / dx, hence (interval arithmetic) of
h and of h'.  h >= e^(-x_b) (c0 + sum_j c_j lo_j) (first order) and h >= max(h_a + s_lo t,
h_b - s_hi (delta - t)) with [s_lo, s_hi] the interval of h' (second order near a
minimum, where the interval of h' shrinks to ~0).  Cells whose bound is not within
``rtol`` of the best value found are bisected (new model evaluations) for up to
``rounds`` rounds.  The bound is of the model as evaluated (the fixed rules of
:class:`~.half_car_response.HalfCarResponse`), rounding of its sums aside (relative
1e-12 subtracted).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .half_car_response import interval_product
from .lagrangian import (
    GOLDEN,
    LagrangianResult,
    MultiplierSearch,
    Problem,
    exchange_segments,
    hermite,
    tangent_lower_bound,
)

__all__ = ["KindData", "admissible_sets", "build_kinds", "multi_min", "kind_lower_bound",
           "solve_multi", "solve_split", "restrict_kind"]

#: Most cells a classification level or a bound round holds per kind.
_MAX_CELLS = 1 << 15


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
        if xa.size == 0 or level == levels - 1 or 2 * xa.size > _MAX_CELLS:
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


def _interp(kd, j, left, right, x):
    """Every channel's Hermite interpolant at x (n,) in node j's cells (C, n)."""
    n = np.arange(kd.x.shape[0])
    right_side = ((x > kd.x[n, j]) & (right > j)) | (left == j)
    ja = np.where(right_side, j, j - 1)
    jb = ja + 1
    return np.stack([hermite(kd.x[n, ja], kd.x[n, jb], kd.f[c][n, ja], kd.f[c][n, jb],
                             kd.d[c][n, ja], kd.d[c][n, jb], x) for c in range(kd.f.shape[0])])


def multi_min(kd: KindData, terms, chan, power, iters=40, candidates=3):
    """Minimiser of h per kind over its admissible grid: (x*, channels at x* (C, n), h).

    The ``candidates`` best local minima of the node values, each refined by golden
    section on the Hermite interpolant within its admissible interval.
    """
    c0, cj = terms
    n, m = kd.part.shape
    rows = np.arange(n)
    h = np.where(kd.part >= 0, _h(c0, cj, chan, power, kd.x, kd.f), np.inf)
    pad = np.pad(h, ((0, 0), (1, 1)), constant_values=np.inf)
    local = (h <= pad[:, :-2]) & (h <= pad[:, 2:]) & np.isfinite(h)
    order = np.argsort(np.where(local, h, np.inf), axis=1)[:, :candidates]
    best_x, best_f, best_j = kd.x[rows, order[:, 0]], h[rows, order[:, 0]], order[:, 0]
    for col in range(min(candidates, m)):
        j = order[:, col]
        jl, jr = np.maximum(j - 1, 0), np.minimum(j + 1, m - 1)
        left = np.where(kd.part[rows, jl] == kd.part[rows, j], jl, j)
        right = np.where(kd.part[rows, jr] == kd.part[rows, j], jr, j)
        a, b = kd.x[rows, left], kd.x[rows, right]

        def f(x, j=j, left=left, right=right):
            return _h(c0, cj, chan, power, x, _interp(kd, j, left, right, x))

        x1, x2 = b - GOLDEN * (b - a), a + GOLDEN * (b - a)
        f1, f2 = f(x1), f(x2)
        for _ in range(iters):
            go_left = f1 < f2
            b, a = np.where(go_left, x2, b), np.where(go_left, a, x1)
            new = np.where(go_left, b - GOLDEN * (b - a), a + GOLDEN * (b - a))
            fn = f(new)
            x1, x2 = np.where(go_left, new, x2), np.where(go_left, x1, new)
            f1, f2 = np.where(go_left, fn, f2), np.where(go_left, f1, fn)
        xs, fs = np.where(f1 < f2, x1, x2), np.minimum(f1, f2)
        node = h[rows, j]
        xs, fs = np.where(node <= fs, kd.x[rows, j], xs), np.minimum(node, fs)
        take = local[rows, j] & (fs < best_f)
        best_x, best_f = np.where(take, xs, best_x), np.where(take, fs, best_f)
        best_j = np.where(take, j, best_j)
    jl, jr = np.maximum(best_j - 1, 0), np.minimum(best_j + 1, m - 1)
    left = np.where(kd.part[rows, jl] == kd.part[rows, best_j], jl, best_j)
    right = np.where(kd.part[rows, jr] == kd.part[rows, best_j], jr, best_j)
    return best_x, _interp(kd, best_j, left, right, best_x), best_f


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
    return np.maximum(np.exp(-cl["xb"]) * acc_lo, tan), ha, hb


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


def kind_lower_bound(response, kind, dose, cells, terms, chan, power, upper, rtol=1e-9,
                     rounds=48):
    """Proven lower bound of min h of one kind (module notes); ``upper`` a value of h
    reached at an admissible speed.  Returns (lower, upper, cells bisected)."""
    c0, cj = terms
    cl, lower, split = cells, np.inf, 0
    for r in range(rounds + 1):
        if cl["xa"].size == 0:
            break
        lb, ha, hb = _cell_bound(cl, c0, cj, chan, power)
        ins = cl["inside"]
        if ins.any():
            upper = min(upper, float(np.min(np.where(ins, np.minimum(ha, hb), np.inf))))
        open_ = lb < upper * (1.0 - rtol)
        if (~open_).any():
            lower = min(lower, float(lb[~open_].min()))
        if not open_.any() or r == rounds or 2 * int(open_.sum()) > _MAX_CELLS:
            if open_.any():
                lower = min(lower, float(lb[open_].min()))
            break
        cl, mid, fm, ins_m = _split(response, kind, dose, cl, open_)
        split += int(open_.sum())
    lower = lower - 1e-12 * abs(lower)
    return min(lower, upper), upper, split


class _Search(MultiplierSearch):
    """Multiplier search on the interpolated responses (:class:`.lagrangian.MultiplierSearch`:
    nested brackets over the subsets of at most two active constraints)."""

    def __init__(self, problem: Problem, kd, w_kind):
        self.problem, self.kd, self.w = problem, kd, w_kind
        self.chan, self.power = problem.channels(), problem.power
        self.calls = 0

    def plan(self, rho):
        self.calls += 1
        c0, cj, _c, _mu = self.problem.terms(rho)
        xs, fs, _ = multi_min(self.kd, (c0, cj), self.chan, self.power)
        return (xs, fs, *self.problem.channel_residuals(self.w, xs, fs))


def _model_plan(response, kd, dose, problem, w_kind, rho):
    """Minimisers at rho with the model's own mean squares there: (xs, f (C, n), T, g)."""
    c0, cj, _c, _mu = problem.terms(rho)
    xs, _f, _ = multi_min(kd, (c0, cj), problem.channels(), problem.power)
    f = np.stack([response.evaluate(k, [np.exp(xs[k])], dose)[0][:, 0]
                  for k in range(xs.size)], axis=1)
    return (xs, f, *problem.channel_residuals(w_kind, xs, f))


def _exchange(problem, seg_kind, seg_w, hi, lo):
    """:func:`.lagrangian.exchange_segments` with each constraint's channel's values."""
    chan = problem.channels()
    return exchange_segments(problem, seg_kind, seg_w, hi, lo,
                             lambda values, j: values[chan[j]])


def _dual_bound(response, kd, dose, problem, w_kind, rho, xs, f):
    """Proven lower bound q(mu) on the least trip time at ``rho``."""
    c0, cj, const, _mu = problem.terms(rho)
    chan = problem.channels()
    h_at = _h(c0, cj, chan, problem.power, xs, f)
    total, split = const, 0
    for k in range(xs.size):
        lower, _u, s = kind_lower_bound(response, k, dose, kd.cells[k], (c0, cj), chan,
                                        problem.power, float(h_at[k]))
        total += w_kind[k] * lower
        split += s
    return float(total), split


def solve_multi(problem: Problem, response, dose, kd: KindData, seg_kind, seg_w):
    """Plan and certificate of ``problem`` (channels ``dose`` of ``response``) by Lagrangian
    dual decomposition; None when no multiplier gives a feasible plan."""
    w_kind = np.bincount(seg_kind, weights=seg_w, minlength=kd.x.shape[0])
    search = _Search(problem, kd, w_kind)
    found = search.run()
    if found is None:
        return None
    rho_lo, rho_hi, active = found
    for k in range(60):  # exact feasibility with the model's own values
        hi = _model_plan(response, kd, dose, problem, w_kind, rho_hi)
        if np.all(hi[3] <= 0):
            break
        rho_hi = rho_hi * (1.0 + 1e-12 * 2.0 ** k) + (1e-300 if not rho_hi.any() else 0.0)
    else:
        return None
    lo = _model_plan(response, kd, dose, problem, w_kind, rho_lo)
    x, moved = _exchange(problem, seg_kind, seg_w, hi[:2], lo[:2]) if active else \
        (hi[0][seg_kind], 0)
    if kd.cells[0] is None:  # no proof asked for
        lower, split = -np.inf, 0
    else:
        lower, split = _dual_bound(response, kd, dose, problem, w_kind, rho_hi, *hi[:2])
    if active and kd.cells[0] is not None:
        other, s2 = _dual_bound(response, kd, dose, problem, w_kind, rho_lo, *lo[:2])
        lower, split = max(lower, other), split + s2
    _c0, _cj, _c, mu = problem.terms(rho_hi)
    return LagrangianResult(x=x, trip=float(np.sum(seg_w * np.exp(-x))), lower=lower,
                            rho=rho_hi, mu=mu,
                            info={"kind_x": hi[0], "kind_x_lo": lo[0] if active else None,
                                  "active_constraints": list(active),
                                  "lagrangian_minimisations": search.calls,
                                  "grid_nodes_per_kind": int(kd.x.shape[1]),
                                  "kinds": int(kd.x.shape[0]), "cells_bisected": split,
                                  "segments_exchanged": moved})


def restrict_kind(kd: KindData, k: int, a: float, b: float) -> KindData:
    """``kd`` with kind k's speeds restricted to [a, b] (ln v; a and b grid nodes or
    infinite)."""
    part = kd.part.copy()
    part[k] = np.where((kd.x[k] >= a) & (kd.x[k] <= b), part[k], -1)
    cl = kd.cells[k]
    keep = (cl["xa"] >= a) & (cl["xb"] <= b)
    cells = list(kd.cells)
    cells[k] = {key: v[..., keep] for key, v in cl.items()}
    return dataclasses.replace(kd, part=part, cells=cells)


def _jump(kd, res, lo_x):
    """(kind, split node) of the kind whose minimiser jumped the most, or None."""
    if lo_x is None:
        return None
    d = np.abs(lo_x - res.info["kind_x"])
    k = int(np.argmax(d))
    if d[k] <= 1e-6:
        return None
    mid = 0.5 * (lo_x[k] + res.info["kind_x"][k])
    ok = kd.part[k] >= 0
    j = int(np.argmin(np.where(ok, np.abs(kd.x[k] - mid), np.inf)))
    return k, float(kd.x[k, j])


def solve_split(problem: Problem, response, dose, kd: KindData, seg_kind, seg_w, gap=1e-6,
                solves=7):
    """:func:`solve_multi`, then, while the relative gap exceeds ``gap``, the kind whose
    minimiser jumped split at a node between its two minimisers (module notes), at most
    ``solves`` solves in all; a part whose lower bound is not below the best plan's trip
    time is not split further.  Returns the best plan with the least lower bound of the
    parts (None when no part has a feasible plan)."""
    pending, done, count = [(kd, -np.inf)], [], 0
    while pending and count < solves:
        solved = []
        for sub, parent in pending[: solves - count]:
            res = solve_multi(problem, response, dose, sub, seg_kind, seg_w)
            count += 1
            solved.append((sub, res, parent))
        pending = pending[len(solved):]
        plans = [r for _s, r, _p in solved if r is not None] + \
            [r for r, _low in done if r is not None]
        best = min((r.trip for r in plans), default=np.inf)
        for sub, res, parent in solved:
            if res is None:
                done.append((None, -np.inf))
                continue
            cut = _jump(sub, res, res.info.get("kind_x_lo"))
            if (res.lower < best * (1.0 - gap) and res.relative_gap > gap and cut is not None
                    and count + len(pending) + 2 <= solves):
                k, x_cut = cut
                pending += [(restrict_kind(sub, k, -np.inf, x_cut), res.lower),
                            (restrict_kind(sub, k, x_cut, np.inf), res.lower)]
                done.append((res, np.inf))  # its plan stays a candidate; its parts bound
            else:
                done.append((res, max(res.lower, parent)))
    lowers = [low for _r, low in done] + [parent for _s, parent in pending]
    plans = [r for r, _ in done if r is not None]
    if not plans:
        return None
    best = min(plans, key=lambda r: r.trip)
    best.lower = float(min(lowers))
    best.info["split_solves"] = count
    best.info.pop("kind_x_lo", None)
    return best
