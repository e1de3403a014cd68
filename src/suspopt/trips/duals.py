"""Hand-written exact Lagrange duals of the convex speed-plan programs.

Decision variables: the time of one trip spent on each segment, tau_i = D_i / v_i [h].
On a power-law road the weighted mean square is a_i^2(v) = k_i v^(w_i - 1) exactly
(road.py), k_i its value at 1 m/s, so the vibration dose of one trip on segment i is

    a_i^2 tau_i = c_i tau_i^(p_i),   c_i = k_i (D_i / 3600)^(w_i - 1),   p_i = 2 - w_i.

Fractional trips (the report's count): N = H / sum(tau), T_i = N tau_i and
A(8)^2 = N sum_i c_i tau_i^p_i / 8 h.  Maximising N is minimising the trip time, and
A(8) <= L is, multiplied by sum(tau) > 0, exactly

    minimise sum_i tau_i   s.t.   H sum_i c_i tau_i^p_i  <=  8 L^2 sum_i tau_i,
                                  tau_i >= l_i = D_i / v_max,i,

convex for every w_i >= 2 (tau^p with p <= 0 is convex on tau > 0; w_i = 2 is a
constant dose per trip).  Every per-segment limit and the speed limit is an upper
bound on v_i, i.e. the lower bound l_i.  The problem is separable with one coupling
constraint, so its Lagrange dual is one-dimensional:
tau_i(lambda) = max(l_i, (r c_i H |p_i| / K)^(1 / (1 - p_i))), K = 8 h L^2,
r = lambda K / (1 - lambda K) (:func:`dual_solve`), which gives the exact solution and a
rigorous duality gap (Boyd & Vandenberghe, Convex Optimization, 2004, Ch. 5).

The VDV limit (EU 2002/44/EC; eVDV of ISO 2631-1:1997 6.3.2 / BS 6841:1987): the day's
eVDV^4 = 1.4^4 sum_i a_i^4 T_i, T_i in seconds.  On a power-law road one trip's
fourth-power dose on segment i is d_i tau_i^(q_i), d_i = c_i^2, q_i = 2 p_i - 1 <= -1,
and eVDV <= V is sum_i beta_i tau_i^q_i <= V^4 sum_i tau_i, beta_i = 1.4^4 3600 H d_i:
the same form as the exposure constraint.  With both constraints divided by their caps
(A_i = alpha_i / K, B_i = beta_i / V^4) the Lagrangian
sum_i [(1 - l1 - l2) tau_i + l1 A_i tau_i^p_i + l2 B_i tau_i^q_i] separates per segment
(:func:`seg_min3`); the exact solution is the A(8)-only optimum (when it meets the VDV
limit), the VDV-only optimum (when it meets the A(8) limit), or both constraints active,
found by Newton's method in (ln r1, ln r2) (:func:`two_newton`).

Whole trips (a fixed number N): the least dose of N trips within the day,
min N sum c tau^p s.t. N sum tau <= H, tau >= l, is again a 1-D dual in the time
multiplier (:func:`min_dose_within_time`); N is feasible when it is <= 8 L^2.
"""

from __future__ import annotations

import numpy as np

from ..metrics.iso2631 import EVDV_FACTOR

__all__ = ["VDV_K", "seg_min", "dual_solve", "fractional_dual", "seg_min3", "vdv_residuals",
           "two_dual", "two_newton", "dual_solve_vdv", "restore_feasible",
           "min_dose_within_time", "fastest_under_dose", "dual_solve_pair"]

#: eVDV^4 = VDV_K sum_i a_i^4 T_i with T_i in [h] (1.4^4 3600 s/h; ISO 2631-1 / BS 6841).
VDV_K = EVDV_FACTOR ** 4 * 3600.0


def seg_min(a, b, p, lo):
    """min over tau >= lo of a tau + b tau^p (a > 0, b >= 0, p <= 0) -> (tau, value)."""
    a, b, p, lo = np.broadcast_arrays(*map(np.asarray, (a, b, p, lo)))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        free = np.where((p < 0) & (b > 0), (b * -p / a) ** (1.0 / (1.0 - p)), 0.0)
    tau = np.maximum(lo, np.nan_to_num(free, nan=0.0))
    return tau, a * tau + b * tau ** p


def _bracket(feasible, a_lo, a_hi, skip, widen=40):
    """Widen [a_lo, a_hi] in ln r until feasible(a_hi) and not feasible(a_lo) (monotone)."""
    for _ in range(widen):
        bad_hi = ~skip & ~feasible(a_hi)
        bad_lo = ~skip & feasible(a_lo)
        if not (np.any(bad_hi) or np.any(bad_lo)):
            break
        a_lo, a_hi = np.where(bad_hi, a_hi, a_lo), np.where(bad_hi, 2.0 * a_hi, a_hi)
        a_lo, a_hi = np.where(bad_lo, 2.0 * a_lo, a_lo), np.where(bad_lo, a_lo, a_hi)
    return a_lo, a_hi


def dual_solve(alpha, p, lo, kcap, iters=200):
    """Exact solution of min sum tau s.t. sum alpha tau^p <= kcap sum tau, tau >= lo.

    Vectorised over trailing batch axes (segments on axis 0).  Bisection on
    ln r of the dual (module notes), the bracket [-80, 80] widened where the root lies
    outside.  Returns tau (feasible side), lambda, gap [h].
    """
    alpha = np.asarray(alpha, float)
    lo = np.asarray(lo, float)
    p = np.asarray(p, float).reshape((-1,) + (1,) * (alpha.ndim - 1))
    # what the bisection's steps share, computed once (the same numbers in every step);
    # the steps below run under one errstate(over, invalid ignored): overflow to inf is
    # the bracket's far end
    with np.errstate(over="ignore", invalid="ignore"):
        negative, minus_p, power = p < 0, -p, 1.0 / (1.0 - p)

    def taus(r):
        free = np.where(negative, (r * alpha * minus_p / kcap) ** power, 0.0)
        return np.maximum(lo, free)

    def g(tau):
        return (alpha * tau ** p).sum(axis=0) - kcap * tau.sum(axis=0)

    with np.errstate(over="ignore", invalid="ignore"):
        inactive = g(lo) <= 0
    if bool(np.all(p == 0)):  # every road w = 2: sum tau = max(sum lo, sum alpha / kcap)
        total = np.maximum(lo.sum(0), alpha.sum(0) / kcap)
        tau = lo * (total / lo.sum(0))
        lam = np.where(inactive, 0.0, 1.0 / kcap)
        return tau, lam, np.zeros(np.shape(total))

    if bool(np.all(inactive)):  # the plan at the speed bounds meets the limit
        return lo, np.zeros(np.shape(inactive)), np.zeros(np.shape(inactive))

    def feasible(a):
        return g(taus(np.exp(a))) <= 0

    with np.errstate(over="ignore", invalid="ignore"):
        a_lo, a_hi = _bracket(feasible, np.full(np.shape(inactive), -80.0),
                              np.full(np.shape(inactive), 80.0), inactive)
        for _ in range(iters):
            mid = 0.5 * (a_lo + a_hi)
            feas = feasible(mid)
            a_hi = np.where(feas, mid, a_hi)
            a_lo = np.where(feas, a_lo, mid)
            if (a_hi - a_lo < 1e-15 * np.maximum(1.0, np.abs(a_hi))).all():
                break
    with np.errstate(over="ignore"):
        r = np.where(inactive, 0.0, np.exp(a_hi))
    with np.errstate(over="ignore", invalid="ignore"):
        tau = np.where(inactive, lo, taus(r))
    lam = r / (kcap * (1.0 + r))
    gap = np.sum(tau, 0) - fractional_dual(lam, alpha, p, lo, kcap)
    return tau, lam, gap


def fractional_dual(lam, alpha, p, lo, kcap):
    """Lagrange dual function of the fractional problem at multiplier lam (a lower bound)."""
    lam = np.asarray(lam, float)
    a = 1.0 - lam * kcap
    _, val = seg_min(np.maximum(a, 1e-300), lam * alpha, p, lo)
    return np.where(a > 0, np.sum(val, axis=0), -np.inf)


def seg_min3(a, b, p, d, q, lo, iters=100):
    """min over tau >= lo of a tau + b tau^p + d tau^q -> (tau, value).

    a > 0, b >= 0, d >= 0, p <= 0, q <= 0, lo > 0 (arrays, broadcast).  The function is
    convex; its derivative f = a - tb tau^(p-1) - td tau^(q-1) (tb = -b p, td = -d q) is,
    in u = ln tau, increasing and concave, so Newton's method started where f <= 0 rises
    monotonically to the root without overshooting.  The start max(lo, tau_l), tau_l the
    larger of the points where one term alone equals a, has f <= 0 unless it is lo with
    f(lo) > 0, in which case the minimum is at the bound lo.
    """
    a, b, p, d, q, lo = np.broadcast_arrays(*(np.asarray(x, float) for x in (a, b, p, d, q,
                                                                              lo)))
    tb = np.where(p < 0, b * -p, 0.0)
    td = np.where(q < 0, d * -q, 0.0)
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        xb = np.where(tb > 0, (tb / a) ** (1.0 / (1.0 - p)), 0.0)
        xd = np.where(td > 0, (td / a) ** (1.0 / (1.0 - q)), 0.0)
    tau = np.maximum(lo, np.nan_to_num(np.maximum(xb, xd), nan=0.0, posinf=0.0))
    for _ in range(iters):
        eb, ed = tb * tau ** (p - 1), td * tau ** (q - 1)
        f = a - eb - ed
        fu = (1 - p) * eb + (1 - q) * ed
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where((f < 0) & (fu > 0), -f / fu, 0.0)
        step = np.nan_to_num(step, nan=0.0, posinf=0.0)
        tau = tau * np.exp(step)
        if np.all(step <= 1e-15):
            break
    return tau, a * tau + b * tau ** p + d * tau ** q


def vdv_residuals(tau, A, p, B, q):
    """(sum A tau^p / sum tau - 1, sum B tau^q / sum tau - 1): <= 0 is feasible."""
    total = tau.sum(0)
    return np.sum(A * tau ** p, 0) / total - 1.0, np.sum(B * tau ** q, 0) / total - 1.0


def two_dual(l1, l2, A, p, B, q, lo):
    """Lagrange dual function of the normalised two-constraint fractional problem."""
    l1, l2 = np.asarray(l1, float), np.asarray(l2, float)
    a = 1.0 - l1 - l2
    _, val = seg_min3(np.maximum(a, 1e-300), l1 * A, p, l2 * B, q, lo)
    return np.where((a > 0) & (l1 >= 0) & (l2 >= 0), np.sum(val, 0), -np.inf)


def _newton_direction(tau, lo, A, p, B, q, s1, s2, g1, g2):
    """The Newton step (d1, d2) in (ln r1, ln r2) on both residuals (None where singular)."""
    r1, r2 = np.exp(s1), np.exp(s2)
    free = tau > lo * (1 + 1e-12)
    ap, bq = A * p * tau ** (p - 1), B * q * tau ** (q - 1)
    s_tau = r1 * A * p * (p - 1) * tau ** (p - 2) + r2 * B * q * (q - 1) * tau ** (q - 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        dt1 = np.where(free, -r1 * ap / s_tau, 0.0)
        dt2 = np.where(free, -r2 * bq / s_tau, 0.0)
        total = tau.sum(0)
        dg1, dg2 = (ap - (g1 + 1)) / total, (bq - (g2 + 1)) / total
        j11, j12 = np.sum(dg1 * dt1, 0), np.sum(dg1 * dt2, 0)
        j21, j22 = np.sum(dg2 * dt1, 0), np.sum(dg2 * dt2, 0)
        det = j11 * j22 - j12 * j21
        d1 = (-g1 * j22 + g2 * j12) / det
        d2 = (-j11 * g2 + j21 * g1) / det
    ok_dir = np.isfinite(d1) & np.isfinite(d2)
    d1 = np.clip(np.where(ok_dir, d1, 0.0), -20.0, 20.0)
    d2 = np.clip(np.where(ok_dir, d2, 0.0), -20.0, 20.0)
    return d1, d2, ok_dir


def two_newton(A, p, B, q, lo, s1, s2, tol=1e-14, iters=80):
    """Newton on both residuals = 0 in (s1, s2) = ln(r1, r2) (batch; module notes).

    Returns (tau, s1, s2, converged); a backtracking line search keeps
    max |residual| falling.
    """
    def at(s1, s2):
        tau, _ = seg_min3(1.0, np.exp(s1) * A, p, np.exp(s2) * B, q, lo)
        return (tau, *vdv_residuals(tau, A, p, B, q))

    tau, g1, g2 = at(s1, s2)
    for _ in range(iters):
        merit = np.maximum(np.abs(g1), np.abs(g2))
        if np.all(merit < tol):
            break
        d1, d2, ok_dir = _newton_direction(tau, lo, A, p, B, q, s1, s2, g1, g2)
        step = np.ones_like(merit)
        done = (merit < tol) | ~ok_dir
        new = (tau, s1, s2, g1, g2)
        for _k in range(60):
            t_t, g1_t, g2_t = at(s1 + step * d1, s2 + step * d2)
            good = ~done & (np.maximum(np.abs(g1_t), np.abs(g2_t)) < merit)
            new = (np.where(good, t_t, new[0]), np.where(good, s1 + step * d1, new[1]),
                   np.where(good, s2 + step * d2, new[2]), np.where(good, g1_t, new[3]),
                   np.where(good, g2_t, new[4]))
            done = done | good
            if np.all(done):
                break
            step = np.where(done, step, 0.5 * step)
        moved = np.any(new[1] != s1) or np.any(new[2] != s2)
        tau, s1, s2, g1, g2 = new
        if not moved:
            break
    merit = np.maximum(np.abs(g1), np.abs(g2))
    return tau, s1, s2, merit < 1e-10


def _both_active(A, p, B, q, lo, starts, case3):
    """Newton from each start (first converged wins, per batch element), then both r
    raised by the least factor that makes the plan exactly feasible."""
    best = None
    for s1, s2 in starts:
        t3, s1, s2, ok3 = two_newton(A, p, B, q, lo, s1, s2)
        if best is None:
            best = (t3, s1, s2, ok3)
        else:
            keep = best[3]
            best = tuple(np.where(keep, b, n) for b, n in zip(best[:3], (t3, s1, s2),
                                                              strict=True)) + (keep | ok3,)
        if np.all(best[3] | ~case3):
            break
    t3, s1, s2, ok3 = best
    r1, r2 = np.exp(s1), np.exp(s2)
    # exact feasibility: raise both r (every free tau grows, both residuals fall)
    for k in range(80):
        g1, g2 = vdv_residuals(t3, A, p, B, q)
        bad = (g1 > 0) | (g2 > 0)
        if not np.any(bad & case3):
            break
        f = np.where(bad, 1.0 + 1e-15 * 2.0 ** k, 1.0)
        r1, r2 = r1 * f, r2 * f
        t3, _ = seg_min3(1.0, r1 * A, p, r2 * B, q, lo)
    a = 1.0 / (1.0 + np.exp(s1) + np.exp(s2))
    l1, l2 = np.exp(s1) * a, np.exp(s2) * a
    return t3, l1, l2, t3.sum(0) - two_dual(l1, l2, A, p, B, q, lo), ok3


def dual_solve_vdv(alpha, p, beta, q, lo, kcap, v4, start=None):
    """Exact solution of min sum tau s.t. sum alpha tau^p <= kcap sum tau,
    sum beta tau^q <= v4 sum tau, tau >= lo (batch over trailing axes; module notes).

    ``start``: optional normalised multipliers (l1, l2) to start Newton from.  Returns
    (tau feasible, lam1, lam2 (multipliers of the constraints as written), gap [h],
    converged, active) with active 0 = exposure only, 1 = VDV only, 2 = both.
    """
    alpha, beta, lo = (np.asarray(x, float) for x in (alpha, beta, lo))
    shape = (-1,) + (1,) * (alpha.ndim - 1)
    p, q = np.asarray(p, float).reshape(shape), np.asarray(q, float).reshape(shape)
    A, B = alpha / kcap, beta / v4
    tau1, lam1, gap1 = dual_solve(alpha, p, lo, kcap)
    tau2, lam2, gap2 = dual_solve(beta, q, lo, v4)
    case1 = vdv_residuals(tau1, A, p, B, q)[1] <= 0
    case2 = ~case1 & (vdv_residuals(tau2, A, p, B, q)[0] <= 0)
    case3 = ~case1 & ~case2
    tau = np.where(case1, tau1, tau2)
    l1 = np.where(case1, lam1 * kcap, 0.0)
    l2 = np.where(case2, lam2 * v4, 0.0)
    gap = np.where(case1, gap1, gap2)
    conv = np.ones(np.shape(case1), bool)
    if np.any(case3):
        def logr(lam, k):
            lk = np.clip(lam * k, 1e-300, 1 - 1e-16)
            return np.log(lk / (1.0 - lk))

        starts = [(logr(lam1, kcap), logr(lam2, v4))]
        if start is not None:
            a0 = max(1.0 - start[0] - start[1], 1e-300)
            if start[0] > 0 and start[1] > 0:
                starts.insert(0, (np.full(np.shape(case1), np.log(start[0] / a0)),
                                  np.full(np.shape(case1), np.log(start[1] / a0))))
        t3, l1_3, l2_3, gap3, ok3 = _both_active(A, p, B, q, lo, starts, case3)
        tau = np.where(case3, t3, tau)
        l1, l2 = np.where(case3, l1_3, l1), np.where(case3, l2_3, l2)
        gap = np.where(case3, gap3, gap)
        conv = np.where(case3, ok3, conv)
    active = np.where(case1, 0, np.where(case2, 1, 2))
    return tau, l1 / kcap, l2 / v4, gap, conv, active


def restore_feasible(tau, ok, grow, iters=80):
    """The least growth factor of tau (1 + 1e-15 2^k) that makes ok(tau) True."""
    if ok(tau):
        return tau
    for k in range(iters):
        trial = grow(tau, 1.0 + 1e-15 * 2.0 ** k)
        if ok(trial):
            return trial
    return tau  # pragma: no cover - the verification reports any excess


def min_dose_within_time(c, p, lo, hours, trips, iters=200):
    """Least dose of ``trips`` whole trips within ``hours``: exact, by its 1-D dual.

    min N sum_i c_i tau_i^p_i  s.t.  N sum_i tau_i <= H, tau_i >= lo_i (c >= 0, p <= 0).
    The Lagrangian in the time multiplier nu separates: tau_i(nu) = max(lo_i,
    (c_i |p_i| / nu)^(1 / (1 - p_i))), and sum tau(nu) falls with nu, so nu is found
    by bisection on ln nu with N sum tau(nu) = H (the time budget binds whenever a
    p_i < 0 segment is free).

    Returns
    -------
    (tau, dose) or (None, None)
        The plan [h] and its dose N sum c tau^p [m^2/s^4 h]; None when N trips at the
        bounds ``lo`` do not fit in ``hours``.
    """
    c, p, lo = (np.asarray(x, float) for x in (c, p, lo))
    if trips * lo.sum() > hours * (1 + 1e-12):
        return None, None

    def taus(s):
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            free = np.where((p < 0) & (c > 0), (c * -p / np.exp(s)) ** (1.0 / (1.0 - p)),
                            0.0)
        return np.maximum(lo, np.nan_to_num(free, nan=0.0, posinf=np.inf))

    def fits(s):
        return trips * taus(s).sum() <= hours

    if not np.any((p < 0) & (c > 0)):
        tau = lo
    else:
        s_lo, s_hi = _bracket(fits, np.array(-80.0), np.array(80.0), np.array(False))
        for _ in range(iters):
            mid = 0.5 * (s_lo + s_hi)
            s_lo, s_hi = (s_lo, mid) if fits(mid) else (mid, s_hi)
            if s_hi - s_lo < 1e-15 * max(1.0, abs(float(s_hi))):
                break
        tau = taus(s_hi)
    return tau, float(trips * np.sum(c * tau ** p))


def fastest_under_dose(c, p, lo, cap, iters=200):
    """Fastest plan whose dose meets a cap: exact, by its 1-D dual.

    min sum_i tau_i  s.t.  sum_i c_i tau_i^p_i <= cap, tau_i >= lo_i (c >= 0, p <= 0).
    tau_i(mu) = max(lo_i, (mu c_i |p_i|)^(1 / (1 - p_i))) grows with the multiplier mu
    and the dose falls, so mu is found by bisection on ln mu; the dual function
    sum_i min_tau (tau + mu c_i tau^p_i) - mu cap bounds the trip time from below.

    Returns
    -------
    (tau, mu, gap) or (None, None, None)
        The plan [h], the multiplier and the duality gap [h]; None when even slow
        driving cannot meet the cap (the p = 0 segments alone exceed it).
    """
    c, p, lo = (np.asarray(x, float) for x in (c, p, lo))
    if np.sum(np.where(p == 0, c, 0.0)) > cap:
        return None, None, None
    if np.sum(c * lo ** p) <= cap:
        return lo, 0.0, 0.0

    def taus(s):
        with np.errstate(over="ignore", invalid="ignore"):
            free = np.where(p < 0, (np.exp(s) * c * -p) ** (1.0 / (1.0 - p)), 0.0)
        return np.maximum(lo, free)

    def meets(s):
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            return np.sum(c * taus(s) ** p) <= cap

    s_lo, s_hi = _bracket(meets, np.array(-80.0), np.array(80.0), np.array(False))
    for _ in range(iters):
        mid = 0.5 * (s_lo + s_hi)
        s_lo, s_hi = (s_lo, mid) if meets(mid) else (mid, s_hi)
        if s_hi - s_lo < 1e-15 * max(1.0, abs(float(s_hi))):
            break
    tau, mu = taus(s_hi), float(np.exp(s_hi))
    _, vals = seg_min(1.0, mu * c, p, lo)
    return tau, mu, max(float(tau.sum() - (np.sum(vals) - mu * cap)), 0.0)


def dual_solve_pair(A1, A2, p, lo, iters=200):
    """Exact solution of min sum tau s.t. sum A1 tau^p <= sum tau, sum A2 tau^p <= sum tau,
    tau >= lo: two constraints with the same exponents (two exposure axes).

    For theta in [0, 1] the combination theta g1 + (1 - theta) g2 <= 0 is implied by both
    constraints, so its exact 1-D program (:func:`dual_solve`, weight
    theta A1 + (1 - theta) A2) is a relaxation whose dual bound (multipliers
    lam theta, lam (1 - theta)) bounds the joint optimum; at the theta where its plan
    meets both with equality the bound is tight (strong duality; Boyd & Vandenberghe
    2004, 5.2.3).  g1 - g2 of that plan falls from theta = 0 to 1, so theta is found by
    bisection; the plan is then made exactly feasible by the least growth of tau
    (:func:`restore_feasible`: every dose per unit time falls as tau grows).

    Returns (tau, (l1, l2) multipliers, lower bound on sum tau [h]).
    """
    A1, A2, p, lo = (np.asarray(x, float) for x in (A1, A2, p, lo))

    def at(theta):
        w = theta * A1 + (1.0 - theta) * A2
        tau, lam, _ = dual_solve(w, p, lo, 1.0)
        return tau, float(lam), float(fractional_dual(lam, w, p, lo, 1.0))

    def resid(tau):
        return vdv_residuals(tau, A1, p, A2, p)

    t_lo, t_hi, lower, best = 0.0, 1.0, -np.inf, None
    for _ in range(iters):
        mid = 0.5 * (t_lo + t_hi)
        tau, lam, bound = at(mid)
        if bound > lower:
            lower, best = bound, (lam * mid, lam * (1.0 - mid))
        g1, g2 = resid(tau)
        t_lo, t_hi = (mid, t_hi) if g1 > g2 else (t_lo, mid)
        if t_hi - t_lo < 1e-16:
            break
    tau = restore_feasible(tau, lambda t: max(resid(t)) <= 0, lambda t, f: t * f)
    return tau, best, lower
