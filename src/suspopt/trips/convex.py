"""The convex speed-plan programs (power-law roads, every waviness w >= 2) in cvxpy.

The exact solution of a fractional-trip plan comes from its hand-written Lagrange dual
(:mod:`.duals`); cvxpy solves the same program as an independent cross-check whose
multipliers give a second lower bound (``cvxpy_trip_hours`` in the certificate).  When
cvxpy cannot solve a badly scaled instance the exact dual stands alone, and the
certificate says so.  Whole-trip plans are in :mod:`.whole`.
"""

from __future__ import annotations

import functools
import warnings

import numpy as np

from ..errors import SuspoptError
from .duals import (
    VDV_K,
    dual_solve,
    dual_solve_vdv,
    fractional_dual,
    restore_feasible,
    two_dual,
    vdv_residuals,
)
from .limits import Limits

__all__ = ["cvxpy_solver", "cp_dose", "run_cvxpy", "solve_fractional_convex",
           "solve_fractional_convex_vdv", "GAP_TOLERANCE"]

#: A certificate is global only with a finite relative duality gap at most this [-].
GAP_TOLERANCE = 1e-6

_OK = ("optimal", "optimal_inaccurate")


@functools.cache
def cvxpy_solver() -> str:
    """The first installed cvxpy conic solver of CLARABEL, ECOS, SCS (looked up once per
    process: cvxpy's ``installed_solvers`` tries to import every solver it knows, ~20 ms)."""
    import cvxpy as cp

    installed = cp.installed_solvers()
    for name in ("CLARABEL", "ECOS", "SCS"):
        if name in installed:
            return name
    raise SuspoptError("no cvxpy conic solver (CLARABEL, ECOS or SCS) is installed")


def cp_dose(cp, tau, coef, p):
    """sum_i coef_i tau_i^p_i as a cvxpy expression (p_i <= 0: convex).

    Segments with one exponent share one vectorised atom; p = 0 terms are a constant.
    """
    coef, p = np.asarray(coef, float), np.asarray(p, float)
    if len(coef) <= 16:
        terms, const = [], 0.0
        for i, (c, pi) in enumerate(zip(coef, p, strict=True)):
            if pi == 0:
                const += float(c)
            elif pi == -1:
                terms.append(float(c) * cp.inv_pos(tau[i]))
            else:
                terms.append(float(c) * cp.power(tau[i], float(pi)))
        return (cp.sum(cp.hstack(terms)) if terms else 0.0) + const
    terms, const = [], float(np.sum(coef[p == 0]))
    for pi in np.unique(p[p != 0]):
        idx = np.nonzero(p == pi)[0]
        atom = cp.inv_pos(tau[idx]) if pi == -1 else cp.power(tau[idx], float(pi))
        terms.append(coef[idx] @ atom)
    return (sum(terms[1:], terms[0]) if terms else 0.0) + const


def run_cvxpy(prob):
    """Solve a cvxpy problem quietly; its status, or ``"failed"`` when the solver gave up."""
    import cvxpy as cp

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            prob.solve(solver=cvxpy_solver())
        except (cp.error.SolverError, ValueError, ArithmeticError):
            return "failed"
    return prob.status


def _finite(*xs) -> bool:
    return all(np.all(np.isfinite(np.asarray(x, float))) for x in xs)


def _cross_check(alpha, p, lo, kcap):
    """cvxpy's solve of the fractional program: (status, trip hours, multiplier) or None."""
    import cvxpy as cp

    if not _finite(alpha, lo, kcap) or np.all(p == 0):
        return None
    tau = cp.Variable(len(alpha))
    expo = cp_dose(cp, tau, alpha, p) <= kcap * cp.sum(tau)
    prob = cp.Problem(cp.Minimize(cp.sum(tau)), [expo, tau >= lo])
    status = run_cvxpy(prob)
    if status not in _OK or tau.value is None or expo.dual_value is None:
        return {"status": status}
    return {"status": status, "trip_hours": float(np.sum(tau.value)),
            "lam": float(max(expo.dual_value, 0.0))}


def _method(base: str, check) -> str:
    if check is not None and "lam" in check:
        return base.format(f" (cvxpy/{cvxpy_solver()})")
    return base.format("") + " (no cvxpy cross-check: " + (
        "the instance is degenerate or not finite" if check is None
        else f"cvxpy status {check['status']!r}") + ")"


def solve_fractional_convex(c, p, lo, hours, limits: Limits):
    """Fractional-trip plan on w >= 2 roads: the exact dual, cross-checked by cvxpy.

    Returns (tau [h], certificate).
    """
    kcap = limits.exposure_cap
    alpha = hours * c
    check = _cross_check(alpha, p, lo, kcap)
    tau_x, lam_x, _ = dual_solve(alpha, p, lo, kcap)
    primal = float(tau_x.sum())
    lower = float(fractional_dual(lam_x, alpha, p, lo, kcap)) if np.isfinite(kcap) else primal
    if check is not None and "lam" in check:
        lower = max(lower, float(fractional_dual(check["lam"], alpha, p, lo, kcap)))
    # KKT residual at the refined point: stationarity with mu_i = 1 + lam g_i' on bounds
    with np.errstate(invalid="ignore"):
        gprime = alpha * p * tau_x ** (p - 1) - kcap
        stat = np.nan_to_num(1.0 + lam_x * gprime, nan=1.0)
    at_bound = tau_x <= lo * (1 + 1e-12)
    mu = np.where(at_bound, np.maximum(stat, 0.0), 0.0)
    viol = float(np.sum(alpha * tau_x ** p) - kcap * tau_x.sum())
    slack = (max(viol, 0.0) / kcap, abs(lam_x * min(viol, 0.0)) / kcap) \
        if np.isfinite(kcap) else (0.0, 0.0)  # a limit nothing reaches
    kkt = float(max(np.max(np.abs(stat - mu)), *slack, float(np.max(mu * (tau_x - lo)))))
    cert = {
        "global": True,
        "method": _method("convex program in per-trip segment times{}, refined by the exact "
                          "1-D Lagrange dual", check),
        "duality_gap_hours": max(primal - lower, 0.0),
        "relative_gap": max(primal - lower, 0.0) / primal,
        "kkt_residual": kkt,
        "multiplier_exposure": float(lam_x),
        "solver_status": check["status"] if check is not None else "not run",
    }
    if check is not None and "lam" in check:
        cert["cvxpy_trip_hours"] = check["trip_hours"]
    return tau_x, cert


def _cross_check_vdv(A, p, B, q, lo):
    """cvxpy's solve of the two-constraint program: dict with status, trip hours, duals."""
    import cvxpy as cp

    if not _finite(A, B, lo):
        return None
    tau = cp.Variable(len(A))
    expo = cp_dose(cp, tau, A, p) <= cp.sum(tau)
    vcon = cp_dose(cp, tau, B, q) <= cp.sum(tau)
    prob = cp.Problem(cp.Minimize(cp.sum(tau)), [expo, vcon, tau >= lo])
    status = run_cvxpy(prob)
    if status not in _OK or tau.value is None or any(c.dual_value is None
                                                     for c in (expo, vcon)):
        return {"status": status}
    return {"status": status, "tau": np.asarray(tau.value, float),
            "trip_hours": float(np.sum(tau.value)),
            "lam": (float(max(expo.dual_value, 0.0)), float(max(vcon.dual_value, 0.0)))}


def _kkt_vdv(tau_x, lo, A, p, B, q, l1, l2):
    """KKT residual: stationarity with mu_i = dL/dtau_i >= 0 on the bounds, feasibility,
    complementary slackness."""
    stat = (1.0 + l1 * (A * p * tau_x ** (p - 1) - 1.0) + l2 * (B * q * tau_x ** (q - 1) - 1.0))
    at_bound = tau_x <= lo * (1 + 1e-12)
    mu = np.where(at_bound, np.maximum(stat, 0.0), 0.0)
    g1, g2 = vdv_residuals(tau_x, A, p, B, q)
    return float(max(np.max(np.abs(stat - mu)), max(g1, 0.0), max(g2, 0.0),
                     abs(l1 * min(g1, 0.0)), abs(l2 * min(g2, 0.0)),
                     float(np.max(mu * (tau_x - lo)))))


def solve_fractional_convex_vdv(c, p, lo, hours, limits: Limits):
    """Fractional-trip plan on w >= 2 roads under A(8) <= limit and eVDV <= vdv.

    The A(8)-only plan (:func:`solve_fractional_convex`) is returned unchanged when it
    meets the VDV limit; otherwise the exact dual (:func:`~.duals.dual_solve_vdv`)
    solves the two-constraint program, cross-checked by cvxpy, the dual function
    giving the lower bound.
    """
    q = 2.0 * p - 1.0
    kcap, v4 = limits.exposure_cap, limits.vdv_cap
    alpha, beta = hours * c, VDV_K * hours * c ** 2
    A, B = alpha / kcap, beta / v4
    tau1, cert1 = solve_fractional_convex(c, p, lo, hours, limits)
    if vdv_residuals(tau1, A, p, B, q)[1] <= 0:
        return tau1, {**cert1, "multiplier_vdv": 0.0, "active_dose_limits":
                      ["exposure_a8"] if cert1["multiplier_exposure"] > 0 else []}
    check = _cross_check_vdv(A, p, B, q, lo)
    l_cvx = check["lam"] if check is not None and "lam" in check else None
    tau_x, lam1, lam2, _, conv, active = dual_solve_vdv(alpha, p, beta, q, lo, kcap, v4,
                                                        start=l_cvx)
    l1, l2 = float(lam1) * kcap, float(lam2) * v4
    if not bool(conv) and l_cvx is not None:  # pragma: no cover - Newton failed
        tau_x = restore_feasible(
            np.maximum(check["tau"], lo),
            lambda t: max(vdv_residuals(t, A, p, B, q)) <= 0, lambda t, f: t * f)
        l1, l2 = l_cvx
    primal = float(tau_x.sum())
    lower = float(two_dual(l1, l2, A, p, B, q, lo))
    if l_cvx is not None:
        lower = max(lower, float(two_dual(*l_cvx, A, p, B, q, lo)))
    names = {0: ["exposure_a8"], 1: ["vdv"], 2: ["exposure_a8", "vdv"]}[int(active)]
    cert = {
        "global": bool(conv) or l_cvx is not None,
        "method": _method("convex program in per-trip segment times with the A(8) and eVDV "
                          "constraints{}, refined by the exact dual (1-D duals, or Newton on "
                          "both multipliers) whose per-segment minima give the bound", check),
        "duality_gap_hours": max(primal - lower, 0.0),
        "relative_gap": max(primal - lower, 0.0) / primal,
        "kkt_residual": _kkt_vdv(tau_x, lo, A, p, B, q, l1, l2),
        "multiplier_exposure": l1 / kcap,
        "multiplier_vdv": l2 / v4,
        "active_dose_limits": names,
        "solver_status": check["status"] if check is not None else "not run",
    }
    if l_cvx is not None:
        cert["cvxpy_trip_hours"] = check["trip_hours"]
    return tau_x, cert
