"""Sharp and undamped half-car resonances: detection per design and a rule that resolves them.

The half car's default rule (:func:`~suspopt.half_car_spectral.half_car_grid`)
places Gauss-Legendre panels for the road, the weightings and the wheelbase
delay, not for the resonances of a particular design.  A resonance of damping
ratio zeta has a peak of half-width about zeta in ln omega; the rule integrates it
only when that spans at least :data:`~suspopt.spectral.MIN_PEAK_GAPS` local node
gaps (the quarter car's criterion, :func:`suspopt.spectral.unresolved_designs`).

The poles are the roots of the characteristic polynomial Delta(s) (the
eigenvalues of its companion matrix, batched over designs; Delta is exact,
:func:`~suspopt.half_car.polynomial_coefficients`), omega_n = |p| and
zeta = -Re(p) / |p| for each complex pole of the band.  A flagged design is

* infinite (a RuntimeWarning says why) when a resonance in the band has zeta
  below :data:`~suspopt.spectral.UNDAMPED_RATIO`: no damper and no tyre damping
  act on it, and the mean square of a white-ish input through an undamped mode
  is infinite;
* otherwise re-integrated on :func:`refined_half_car_grid`: the rule's delay
  panels plus panels graded by a factor 4 away from each sharp pole (the
  quarter car's :func:`suspopt.spectral.refined_grid`, a Bernstein-ellipse
  bound of ~1e-15 per panel).
"""

from __future__ import annotations

import math
import warnings

import jax
import numpy as np

from .errors import SuspoptWarning
from .frequency_grid import FrequencyGrid, graded_cuts, rule_on_cuts
from .spectral import MIN_PEAK_GAPS, UNDAMPED_RATIO

__all__ = ["pole_estimates", "flagged_designs", "refined_half_car_grid", "resolve_flagged"]

#: Most radians of omega tau a refined panel spans (the default rule's PHASE_PER_PANEL / 2).
_REFINED_PHASE = 4.0


def pole_estimates(delta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(omega_n [rad/s], zeta [-]) of the upper-half-plane poles of Delta, per design.

    ``delta`` (..., K) ascending coefficients; the roots are the eigenvalues of the
    companion matrix of Delta / delta_K (numpy, batched).  Real poles (overdamped
    pairs) have zeta >= 1 and are returned with zeta = 1.  Shapes (..., K - 1).
    """
    delta = np.asarray(delta, dtype=np.float64)
    k = delta.shape[-1] - 1
    comp = np.zeros(delta.shape[:-1] + (k, k))
    comp[..., 1:, :-1] = np.eye(k - 1)
    comp[..., :, -1] = -delta[..., :-1] / delta[..., -1:]
    poles = np.linalg.eigvals(comp)
    omega = np.abs(poles)
    with np.errstate(invalid="ignore", divide="ignore"):
        zeta = np.where(poles.imag > 0, -poles.real / omega, 1.0)
    return omega, np.clip(zeta, None, 1.0)


def flagged_designs(delta, grid: FrequencyGrid):
    """(undamped, unresolved) boolean arrays of the batch (module docstring).

    ``delta`` (..., K) from :func:`~suspopt.half_car.polynomial_coefficients`;
    ``grid`` the rule the designs were integrated on (a finite band).
    """
    omega, zeta = pole_estimates(delta)
    lo, hi = 2 * np.pi * np.asarray(grid.band, dtype=float)
    in_band = (omega >= lo) & (omega <= hi) & (zeta < 1.0)
    log_omega = np.log(np.sort(grid.omega[grid.weights > 0]))
    n = log_omega.size
    with np.errstate(divide="ignore"):
        i = np.clip(np.searchsorted(log_omega, np.log(np.maximum(omega, 1e-300))), 1,
                    max(n - 1, 1))
    gap = log_omega[i] - log_omega[i - 1] if n > 1 else np.full(omega.shape, np.inf)
    undamped = np.any(in_band & (zeta < UNDAMPED_RATIO), axis=-1)
    sharp = np.any(in_band & (zeta < MIN_PEAK_GAPS * gap), axis=-1)
    return undamped, sharp & ~undamped


def refined_half_car_grid(delta_one, tau: float, grid: FrequencyGrid) -> FrequencyGrid:
    """A rule over ``grid``'s band resolving one design's sharp resonances and the delay.

    Gauss-Legendre (16 nodes a panel) on panels in u = ln omega, each at most 0.25
    wide and at most 4 rad of omega ``tau`` [s], plus around each pole of the band
    (:func:`pole_estimates` of ``delta_one``, one design's (K,) coefficients) a
    central panel [u_n - zeta, u_n + zeta] and panels growing by
    :data:`~suspopt.frequency_grid.RESONANCE_GRADING` away from it
    (:func:`~suspopt.frequency_grid.graded_cuts`).  Padded to a power of two nodes.
    """
    lo, hi = np.log(2 * np.pi * np.asarray(grid.band, dtype=float))
    cuts = [np.linspace(lo, hi, max(2, math.ceil((hi - lo) / 0.25) + 1))]
    w_lo, w_hi = math.exp(lo), math.exp(hi)
    n_phase = math.ceil(tau * (w_hi - w_lo) / _REFINED_PHASE)
    if n_phase > 0:
        cuts.append(np.log(np.linspace(w_lo, w_hi, n_phase + 1)))
    omega_n, zeta = pole_estimates(delta_one)
    cuts += [graded_cuts(math.log(w), z, hi - lo, UNDAMPED_RATIO)
             for w, z in zip(omega_n, zeta, strict=True) if w_lo <= w <= w_hi and z < 1.0]
    return rule_on_cuts(cuts, grid.band, f"{grid.name}, refined at the resonances")


def _pick(tree, shape, j):
    """Element ``j`` (flat index of the batch ``shape``) of every leaf of ``tree``."""
    return jax.tree_util.tree_map(
        lambda leaf: float(np.broadcast_to(np.asarray(leaf, dtype=float), shape).ravel()[j]),
        tree)


def resolve_flagged(hc, road, speed, outputs, grid, delta, values, shape, evaluate) -> list:
    """Mean squares ``values`` (one array per output, batch ``shape``) with the flagged
    designs replaced (module docstring): inf with a RuntimeWarning where undamped,
    ``evaluate(hc_j, road_j, v_j, refined_grid)`` -> mean squares where unresolved."""
    undamped, sharp = flagged_designs(delta, grid)
    if not (undamped.any() or sharp.any()):
        return values
    undamped = np.broadcast_to(undamped, shape).ravel()
    sharp = np.broadcast_to(sharp, shape).ravel()
    values = [np.array(np.broadcast_to(v, shape), dtype=np.float64) for v in values]
    if undamped.any():
        warnings.warn(f"infinite mean square: {int(undamped.sum())} of {undamped.size} "
                      "half-car designs have a resonance in the band with no damping (damping "
                      f"ratio below {UNDAMPED_RATIO:g}); give front_damping / rear_damping "
                      "(or tyre damping) > 0 [Ns/m]", SuspoptWarning, stacklevel=4)
    delta_flat = np.broadcast_to(delta, shape + delta.shape[-1:]).reshape(-1, delta.shape[-1])
    for j in np.flatnonzero(undamped | sharp):
        got = [math.inf] * len(outputs)
        if sharp[j]:
            hc_j, v_j = _pick(hc, shape, j), float(np.broadcast_to(speed, shape).ravel()[j])
            tau = float(hc_j.wheelbase) / v_j
            got = evaluate(hc_j, _pick(road, shape, j), v_j,
                           refined_half_car_grid(delta_flat[j], tau, grid))
        for v, g in zip(values, got, strict=True):
            v.reshape(-1)[j] = g
    return values
