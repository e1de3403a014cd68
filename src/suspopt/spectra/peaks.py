"""How narrow a resonance peak a quadrature rule integrates to the package's tolerance.

Near a resonance of natural frequency omega_n and damping ratio zeta < 1, |H(j omega)|^2
has the poles omega = omega_n e^(+-j theta), sin theta = zeta: in u = ln omega the
integrand of a mean square is a Lorentzian of half-width d = asin(zeta) (poles at
u_n +- j d) times a factor smooth on that scale.

**Gauss-Legendre on one panel.**  An n-node panel of half-width h in u integrates
1 / (z - t), t = (u - u_c) / h, with the error 2 Q_n(z) / P_n(z) ~ 2 pi phi(z)^-(2n+1),
phi(z) = z + sqrt(z^2 - 1) (Gautschi, *Numerical Analysis*, 2nd ed. 2012, sec. 3.2.2, the
error of Gauss quadrature for a simple pole; Trefethen, *Approximation Theory and
Approximation Practice*, 2013, Thm. 19.3: the Bernstein ellipse |phi| = rho through the
pole).  The Lorentzian d / ((u - u_n)^2 + d^2) integrates to pi, so its relative error is
2 rho^-(2n+1), rho = |phi| at the pole.  It is at most ``tol`` when

    rho >= rho* = (2 / tol)^(1 / (2n + 1)),

and the ellipse of rho* has semi-axes a = (rho* + 1/rho*) / 2, b = (rho* - 1/rho*) / 2:

* a pole over the panel (|Re t| <= 1) lies outside it when its distance is d >= b h
  (the ellipse is highest, b, at the centre: the worst place);
* a pole beyond an end of the panel lies outside it when its complex distance to that
  end is r >= b sqrt(1 - 1/a^2) h (the farthest point of the ellipse from the end,
  x = 1: from there the arc only comes nearer).

A Gauss-Legendre panel's widest node gap, at its centre, is g = pi h / (n + 1/2), so in
gaps of the rule: d >= G_over g and r >= G_beyond g with (:func:`peak_gap_counts`)

    G_over = (n + 1/2) b / pi,   G_beyond = (n + 1/2) b sqrt(1 - 1/a^2) / pi

(n = 16, tol = 1e-12: 5.08 and 3.53 gaps; a uniform or Riemann rule, n -> inf, needs
ln(2 / tol) / 2 pi = 4.51 gaps: the trapezoid rule's error 2 e^(-2 pi d / g) of a pole).

**From the nodes alone** (any rule: Gauss-Legendre panels of any size, Riemann sums,
refined rules).  Gauss-Legendre nodes cluster at the panel ends, where the local gap is
a tenth of the central one: a criterion on the local gap passes peaks at a panel end
that the panel does not resolve (a Lorentzian at a panel end of the default rule that
spans 6 local gaps errs 2e-5).  The gap of interval k is therefore taken as the widest
within half a panel, n/2 intervals, either side (:func:`gap_envelope`: a panel's centre
gap, or the local gap of a locally uniform rule), and per interval j the least half-width
a peak over it needs (:func:`resolvable_half_widths`) is D_j = G_over E_j, or more where
the pole lies inside the ellipse of a panel beside it (the default rule's wide panels at
0.5, 2.5 and 16 Hz).  A resonance over interval j is resolved to ``tol`` of its peak when
asin(min(zeta, 1)) >= D_j.  :data:`PEAK_TOLERANCE` is the package's promise (DESIGN.md,
Conventions: results agree with a float64 reference to ~1e-12 relative; README,
Accuracy: the default rule within 1.3e-12 over the design family).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["PEAK_TOLERANCE", "WHOLE_AXIS_TOLERANCE", "NODES_PER_PANEL", "peak_gap_counts",
           "gap_envelope", "resolvable_half_widths"]

#: Relative error [-] a resonance peak may add to a mean square (the package's promise of
#: ~1e-12 relative against a float64 reference: DESIGN.md, README "Accuracy and speed").
PEAK_TOLERANCE = 1e-12

#: Relative error [-] a peak may add on a whole-axis rule (``FrequencyGrid.default(0,
#: math.inf)``), the accuracy that rule promises (README "The frequency band", the default
#: rule's docstring: within 1e-6 of adaptive quadrature over the whole axis).  It has no
#: refinement: a peak it cannot integrate to this is refused.
WHOLE_AXIS_TOLERANCE = 1e-6

#: Gauss-Legendre nodes per panel the criterion assumes (the default rule's and the
#: refined rules' 16; fewer nodes a panel need more gaps, see :func:`peak_gap_counts`).
NODES_PER_PANEL = 16


def peak_gap_counts(tol: float = PEAK_TOLERANCE, n: int = NODES_PER_PANEL
                    ) -> tuple[float, float]:
    """(G_over, G_beyond): the node gaps [-] of an n-node Gauss-Legendre panel's centre a
    Lorentzian's half-width (pole over the panel) or its complex distance to the panel's
    end (pole beyond it) must span for a relative error <= ``tol`` (module docstring:
    the Bernstein ellipse rho* = (2 / tol)^(1 / (2n + 1)))."""
    a, b = _ellipse(tol, n)
    scale = (n + 0.5) / math.pi
    return scale * b, scale * b * math.sqrt(1.0 - 1.0 / (a * a))


def _ellipse(tol: float, n: int) -> tuple[float, float]:
    """Semi-axes (a, b) [-] of the Bernstein ellipse rho* = (2 / tol)^(1 / (2n + 1))."""
    rho = (2.0 / tol) ** (1.0 / (2 * n + 1))
    return 0.5 * (rho + 1.0 / rho), 0.5 * (rho - 1.0 / rho)


def gap_envelope(log_omega, half: int = NODES_PER_PANEL // 2) -> np.ndarray:
    """The widest gap [ln(rad/s)] within ``half`` intervals either side of each interval
    of the sorted ``log_omega`` (length - 1 values; a Gauss-Legendre panel's centre gap)."""
    gaps = np.diff(np.asarray(log_omega, dtype=np.float64))
    env = gaps.copy()
    for s in range(1, min(half, gaps.size - 1) + 1):
        env[s:] = np.maximum(env[s:], gaps[:-s])
        env[:-s] = np.maximum(env[:-s], gaps[s:])
    return env


def resolvable_half_widths(log_omega, tol: float = PEAK_TOLERANCE,
                           n: int = NODES_PER_PANEL) -> np.ndarray:
    """D_j [ln(rad/s)]: the least half-width asin(zeta) of a peak over interval j of the
    sorted ``log_omega`` that the rule integrates to ``tol`` (module docstring; numpy,
    once per rule: the intervals within reach of each other, O(N) per shift).

    Interval k's panel has the half-width h_k = (n + 1/2) E_k / pi (E: :func:`gap_envelope`).
    Over it a peak needs d >= b h_k; beyond it, at the distance s between the intervals,
    the pole (s, d) from the end must lie outside the ellipse of rho* centred h_k further
    on: (1 + s / h_k)^2 / a^2 + (d / h_k)^2 / b^2 >= 1, i.e.
    d >= b h_k sqrt(1 - (1 + s / h_k)^2 / a^2) (nothing once s >= (a - 1) h_k).
    """
    u = np.asarray(log_omega, dtype=np.float64)
    if u.size < 2:
        return np.full(max(u.size - 1, 0), np.inf)
    a, b = _ellipse(tol, n)
    h = (n + 0.5) / math.pi * gap_envelope(u, n // 2)
    lo, hi = u[:-1], u[1:]
    need = b * h  # over the interval's own panel (the centre: the worst place)
    top = float((a - 1.0) * h.max())

    def beyond(dist, h_k):
        return b * h_k * np.sqrt(np.maximum(1.0 - (1.0 + dist / h_k) ** 2 / (a * a), 0.0))

    for s in range(1, u.size - 1):
        dist = lo[s:] - hi[:-s]  # between interval j and interval j + s (>= 0)
        if not np.any(dist < top):
            break
        need[:-s] = np.maximum(need[:-s], beyond(dist, h[s:]))   # j + s seen from j
        need[s:] = np.maximum(need[s:], beyond(dist, h[:-s]))    # j seen from j + s
    return need
