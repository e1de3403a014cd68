"""Whether a rule resolves a design's resonances, from its exact poles; a rule that does.

A resonance of damping ratio zeta has a peak of half-width about zeta in ln omega; a
rule integrates it to the package's tolerance only when that is at least what the rule
resolves there (:func:`~suspopt.spectra.peaks.resolvable_half_widths`: a Gauss-Legendre
panel's error bound on a Lorentzian; the quarter car's criterion,
:func:`suspopt.spectra.kernel.unresolved_designs`).  From the exact poles of
each design (the eigenvalues of its state matrix, or the roots of its characteristic
polynomial: never uncoupled estimates; issue 16, sec. 3.1), :func:`pole_flags` says
per design whether a mode lies outside the band (an undamped natural frequency, or a
resonance zeta < 1: the band misses its peak, refused), whether a resonance in the
band is undamped (zeta below :data:`~suspopt.spectra.kernel.UNDAMPED_RATIO`: infinite
mean square) and whether one is too sharp for the rule; :func:`refined_rule` is the
rule that resolves one design's sharp resonances and its delays (Gauss-Legendre
panels graded by :data:`~suspopt.spectra.grid.RESONANCE_GRADING` away from each pole,
:func:`~suspopt.spectra.grid.graded_cuts`: a Bernstein-ellipse bound of ~1e-15 a
panel).  Models with delayed polynomials (:mod:`suspopt.spectra.polynomial_resolution`) and every
:class:`~suspopt.models.linear.LinearModel` (:mod:`suspopt.spectra.modal`) use them.
"""

from __future__ import annotations

import math

import numpy as np

from .grid import FrequencyGrid, graded_cuts, rule_on_cuts
from .kernel import UNDAMPED_RATIO
from .peaks import resolvable_half_widths
from .poles import modes_of_poles

__all__ = ["pole_flags", "refined_rule", "undamped_frequencies_of", "REFINED_PHASE",
           "PANEL_RATIO", "unresolved_modes", "resolving_keys", "cuts_of_keys"]

#: Most radians of omega tau a refined panel spans (the default rule's PHASE_PER_PANEL / 2).
REFINED_PHASE = 4.0


def pole_flags(poles, grid: FrequencyGrid, free=None, gaps: float | None = None,
               modes=None) -> dict:
    """Per design: "outside", "undamped", "sharp" and the modes (omega_n, zeta).

    ``poles`` (..., K) the exact poles of each design [rad/s] (complex, K even);
    ``free`` (..., m) its undamped natural frequencies [rad/s] or None.  A mode
    (:func:`~suspopt.spectra.poles.modes_of_poles`) is outside when it is a resonance
    (zeta < 1) off the band, or an undamped frequency is; undamped when a resonance in
    the band has zeta < UNDAMPED_RATIO; sharp when its peak half-width asin(zeta) is
    below what ``grid`` resolves over its interval to its
    :attr:`~suspopt.spectra.grid.FrequencyGrid.peak_tolerance`
    (:func:`~suspopt.spectra.peaks.resolvable_half_widths`, the quarter car's criterion),
    or, where ``gaps`` is given, when zeta is below ``gaps`` local node gaps.  ``modes``:
    (omega_n, zeta) of ``poles`` where the caller has them (else computed).
    """
    omega, zeta = modes_of_poles(poles) if modes is None else modes
    lo, hi = 2 * np.pi * np.asarray(grid.band, dtype=float)
    resonant = zeta < 1.0
    in_band = (omega >= lo) & (omega <= hi)
    outside = np.any(resonant & ~in_band, axis=-1)
    if free is not None:
        outside = outside | np.any((free < lo) | (free > hi), axis=-1)
    log_omega = np.log(np.sort(grid.omega[grid.weights > 0]))
    n = log_omega.size
    with np.errstate(divide="ignore", invalid="ignore"):
        i = np.clip(np.searchsorted(log_omega, np.log(np.maximum(omega, 1e-300))), 1,
                    max(n - 1, 1))
    live = resonant & in_band
    if n < 2:
        sharp = np.zeros(omega.shape, bool)
    elif gaps is None:
        widths = (grid.peak_half_widths if np.all(grid.weights > 0)
                  else resolvable_half_widths(log_omega, grid.peak_tolerance))
        need = widths[i - 1]
        sharp = np.arcsin(np.clip(zeta, 0.0, 1.0)) < need
    else:
        sharp = zeta < gaps * (log_omega[i] - log_omega[i - 1])
    return {"outside": outside, "undamped": np.any(live & (zeta < UNDAMPED_RATIO), axis=-1),
            "sharp": np.any(live & sharp, axis=-1),
            "modes": (omega, zeta), "free": free}


def refined_rule(modes, tau: float, grid: FrequencyGrid) -> FrequencyGrid:
    """A rule over ``grid``'s band resolving one design's sharp resonances and its delays.

    Gauss-Legendre (16 nodes a panel) on panels in u = ln omega, each at most 0.25
    wide and at most :data:`REFINED_PHASE` rad of omega ``tau`` [s] (the longest
    delay), plus around each resonance of the band (``modes`` = (omega_n [rad/s],
    zeta [-]) arrays of one design) a central panel [u_n - zeta, u_n + zeta] and
    panels growing by :data:`~suspopt.spectra.grid.RESONANCE_GRADING` away from it
    (:func:`~suspopt.spectra.grid.graded_cuts`).  Padded to a power of two nodes.
    """
    lo, hi = np.log(2 * np.pi * np.asarray(grid.band, dtype=float))
    cuts = [np.linspace(lo, hi, max(2, math.ceil((hi - lo) / 0.25) + 1))]
    w_lo, w_hi = math.exp(lo), math.exp(hi)
    n_phase = math.ceil(tau * (w_hi - w_lo) / REFINED_PHASE)
    if n_phase > 0:
        cuts.append(np.log(np.linspace(w_lo, w_hi, n_phase + 1)))
    omega_n, zeta = modes
    cuts += [graded_cuts(math.log(w), z, hi - lo, UNDAMPED_RATIO)
             for w, z in zip(np.ravel(omega_n), np.ravel(zeta), strict=True)
             if np.isfinite(w) and w_lo <= w <= w_hi and z < 1.0]
    return rule_on_cuts(cuts, grid.band, f"{grid.name}, refined at the resonances")


def undamped_frequencies_of(mass, stiffness) -> np.ndarray:
    """Undamped natural frequencies [rad/s] of M q'' + K q = 0, (..., n) sorted: the
    square roots of the eigenvalues of L^-1 K L^-T with M = L L^T (Meirovitch,
    *Fundamentals of Vibrations*, 2001, sec. 7.4; numpy, batched; eigvalsh reads the lower
    triangle; negative eigenvalues of rounding clipped to 0)."""
    chol = np.linalg.cholesky(np.asarray(mass, dtype=np.float64))
    k = np.asarray(stiffness, dtype=np.float64)
    a = np.linalg.solve(chol, np.swapaxes(np.linalg.solve(chol, k), -1, -2))
    return np.sqrt(np.maximum(np.linalg.eigvalsh(a), 0.0))


#: A resonance of damping ratio zeta (a pole zeta off the real ln-omega axis) is resolved by
#: a 16-node Gauss-Legendre panel of half-width h in ln omega when zeta >= PANEL_RATIO h:
#: the Bernstein ellipse through the pole has rho >= 1 + sqrt(2) and the error falls like
#: rho^(-32) ~ 6e-13 (Trefethen, *Approximation Theory and Approximation Practice*, 2013,
#: Thm. 19.3; :mod:`suspopt.spectra.peaks` derives the same bound for a rule's nodes).
PANEL_RATIO = 1.0


def unresolved_modes(cuts, omega_n, zeta, band) -> np.ndarray:
    """True for each resonance (omega_n [rad/s], zeta [-], any shape) of the band [Hz]
    whose panel among ``cuts`` (sorted edges in ln omega) is wider than zeta /
    :data:`PANEL_RATIO` in half-width."""
    lo, hi = 2 * np.pi * np.asarray(band, dtype=float)
    omega_n, zeta = np.asarray(omega_n, dtype=float), np.asarray(zeta, dtype=float)
    live = np.isfinite(omega_n) & (omega_n >= lo) & (omega_n <= hi) & (zeta < 1.0)
    u = np.log(np.where(live, omega_n, lo))
    i = np.clip(np.searchsorted(cuts, u), 1, len(cuts) - 1)
    half = 0.5 * (cuts[i] - cuts[i - 1])
    return live & (zeta < PANEL_RATIO * half)


def resolving_keys(cuts, omega_n, zeta, band) -> tuple:
    """The distinct resonances (ln omega_n, zeta) that the panels ``cuts`` do not resolve
    (:func:`unresolved_modes`), sorted: zeta rounded down to a power of 2 and ln omega_n to
    half of that (a pole within half a central panel of its set, whose half-width is at
    most its zeta, is resolved by it).  Empty when every resonance is resolved."""
    bad = unresolved_modes(cuts, omega_n, zeta, band)
    if not bad.any():
        return ()
    z = np.maximum(np.asarray(zeta, dtype=float)[bad], UNDAMPED_RATIO)
    zq = 2.0 ** np.floor(np.log2(z))
    uq = np.round(np.log(np.asarray(omega_n, dtype=float)[bad]) / (0.5 * zq)) * (0.5 * zq)
    return tuple(sorted(set(zip(uq.tolist(), zq.tolist(), strict=True))))


def cuts_of_keys(keys, band) -> list:
    """Graded panel edges (:func:`~suspopt.spectra.grid.graded_cuts`) at each resonance of
    ``keys`` (:func:`resolving_keys`) over ``band`` [Hz]."""
    lo, hi = np.log(2 * np.pi * np.asarray(band, dtype=float))
    return [graded_cuts(u, q, hi - lo, UNDAMPED_RATIO) for u, q in keys]
