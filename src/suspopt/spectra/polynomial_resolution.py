"""Sharp and undamped resonances of a model given by delayed polynomials: detection per
design and a rule that resolves them.

The default rule of :mod:`suspopt.spectra.polynomial` (:func:`~suspopt.spectra.polynomial.
delay_grid`) places Gauss-Legendre panels for the road, the weightings and the inputs'
delays, not for the resonances of a particular design.  A resonance of damping
ratio zeta has a peak of half-width about zeta in ln omega; the rule integrates it
only when that spans at least :data:`~suspopt.spectra.kernel.MIN_PEAK_GAPS` local node
gaps (the quarter car's criterion, :func:`suspopt.spectra.kernel.unresolved_designs`).

The poles are the roots of the characteristic polynomial Delta(s) (the
eigenvalues of its companion matrix, batched over designs; Delta is exact, the model's
:class:`~suspopt.models.closed_forms.DelayedPolynomials`), omega_n = |p| and
zeta = -Re(p) / |p| for each complex pole of the band.  A flagged design is

* refused (:class:`~suspopt.errors.SuspoptError`) when a mode lies outside the
  band: an undamped natural frequency (the roots of det(K - omega^2 M) with every damper
  at zero, :func:`undamped_frequencies`) or a resonance (a complex pole pair, zeta < 1)
  outside it; the band misses its peak (a half car's soft heave spring below 0.1 Hz: the
  front travel 27 % low).  The quarter car's rule (:func:`suspopt.spectra.kernel.resolve_flagged`);
* infinite (a RuntimeWarning says why) when a resonance in the band has zeta
  below :data:`~suspopt.spectra.kernel.UNDAMPED_RATIO`: no damper and no tyre damping
  act on it, and the mean square of a white-ish input through an undamped mode
  is infinite;
* otherwise re-integrated on :func:`refined_delay_grid`: the rule's delay
  panels plus panels graded by a factor 4 away from each sharp pole (the
  quarter car's :func:`suspopt.spectra.kernel.refined_grid`, a Bernstein-ellipse
  bound of ~1e-15 per panel).
"""

from __future__ import annotations

import math

import jax
import numpy as np

from ..errors import SuspoptError, warn
from ..models.closed_forms import polynomials_of
from .grid import FrequencyGrid
from .kernel import UNDAMPED_RATIO
from .resolution import pole_flags, refined_rule, undamped_frequencies_of
from .rule_batches import pick_design, pick_rows

__all__ = ["pole_estimates", "flagged_designs", "refined_delay_grid", "resolve_flagged",
           "undamped_frequencies"]


def _poles(delta: np.ndarray) -> np.ndarray:
    """Roots (..., K - 1) of the polynomials ``delta`` (..., K) (ascending coefficients):
    eigenvalues of the companion matrix of Delta / delta_K (numpy, batched)."""
    delta = np.asarray(delta, dtype=np.float64)
    k = delta.shape[-1] - 1
    comp = np.zeros(delta.shape[:-1] + (k, k))
    comp[..., 1:, :-1] = np.eye(k - 1)
    comp[..., :, -1] = -delta[..., :-1] / delta[..., -1:]
    return np.linalg.eigvals(comp)


def pole_estimates(delta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(omega_n [rad/s], zeta [-]) of the upper-half-plane poles of Delta, per design.

    ``delta`` (..., K) ascending coefficients; the roots are the eigenvalues of the
    companion matrix of Delta / delta_K (numpy, batched).  Real poles (overdamped
    pairs) have zeta >= 1 and are returned with zeta = 1.  Shapes (..., K - 1).
    """
    poles = _poles(delta)
    omega = np.abs(poles)
    with np.errstate(invalid="ignore", divide="ignore"):
        zeta = np.where(poles.imag > 0, -poles.real / omega, 1.0)
    return omega, np.clip(zeta, None, 1.0)


def undamped_frequencies(model) -> np.ndarray:
    """The model's undamped natural frequencies [rad/s], (model.shape + (modes,)), sorted.

    The roots of det(K - omega^2 M) = 0 (every damper at zero), where the springs and
    masses put the modes whatever the damping, with M and K of the model's polynomials'
    ``undamped_matrices`` (the half car's:
    :func:`suspopt.models.half_car_modes.undamped_matrices`): the eigenvalues of
    L^-1 K L^-T with M = L L^T (:func:`~suspopt.spectra.resolution.undamped_frequencies_of`).
    """
    return undamped_frequencies_of(*polynomials_of(model).undamped_matrices(model))


def _flags(delta, grid: FrequencyGrid, model=None) -> dict:
    """Per design (batch of ``delta``): "outside", "undamped", "sharp" (module docstring)
    and the modes (omega_n, zeta) of the poles and the undamped frequencies (or None)
    (:func:`~suspopt.spectra.resolution.pole_flags` of the roots of Delta)."""
    free = None
    if model is not None:
        free = undamped_frequencies(model)
        lead = delta.shape[:-1]
        try:
            free = np.broadcast_to(free, lead + free.shape[-1:])
        except ValueError:  # a sweep block: designs made for the whole block, count used
            free = free.reshape(-1, free.shape[-1])[: math.prod(lead)].reshape(
                lead + free.shape[-1:])
    return pole_flags(_poles(delta), grid, free)


def flagged_designs(delta, grid: FrequencyGrid, model=None):
    """(undamped, unresolved) boolean arrays of the batch (module docstring).

    ``delta`` (..., K) the characteristic polynomials of the model's coefficients;
    ``grid`` the rule the designs were integrated on (a finite band); ``model`` the
    designs (for their undamped frequencies; without it only the poles are checked).
    A design with a mode outside the band is "unresolved": its mean square
    (:func:`resolve_flagged`) refuses it.
    """
    f = _flags(delta, grid, model)
    undamped = f["undamped"] & ~f["outside"]
    return undamped, (f["sharp"] | f["outside"]) & ~undamped


def _outside_message(f: dict, shape, grid: FrequencyGrid, model) -> str:
    """The refusal of the first design with a mode outside the band (its frequency)."""
    outside = np.broadcast_to(f["outside"], shape).ravel()
    j = int(np.flatnonzero(outside)[0])
    omega, zeta = (np.broadcast_to(x, shape + x.shape[-1:]).reshape(-1, x.shape[-1])[j]
                   for x in f["modes"])
    free = np.broadcast_to(f["free"], shape + f["free"].shape[-1:]).reshape(
        -1, f["free"].shape[-1])[j]
    lo, hi = grid.band
    f_free = free / (2 * np.pi)
    out = [x for x in f_free if not lo <= x <= hi]
    if out:
        what = f"an undamped natural frequency of {out[0]:.3g} Hz"
    else:
        k = int(np.flatnonzero((zeta < 1) & ~((omega >= 2 * np.pi * lo)
                                               & (omega <= 2 * np.pi * hi)))[0])
        what = (f"a resonance at {omega[k] / (2 * np.pi):.3g} Hz (damping ratio "
                f"{zeta[k]:.3g})")
    at = tuple(int(i) for i in np.unravel_index(j, shape))
    where = "" if outside.size == 1 else f"entry {at} of the batch {tuple(shape)} " \
                                         f"({int(outside.sum())} of {outside.size}): "
    hooks = polynomials_of(model)
    named = ", ".join(f"{n} = {pick_design(getattr(model, n), shape, j):g} {u}"
                      for n, u in hooks.summary_fields)
    return (f"{where}{hooks.label}{f' ({named})' if named else ''} has {what}, which lies "
            f"outside the band {lo:g}-{hi:g} Hz and {hooks.outside_advice.format(hi=hi)}")


def refined_delay_grid(delta_one, tau: float, grid: FrequencyGrid) -> FrequencyGrid:
    """A rule over ``grid``'s band resolving one design's sharp resonances and the delay.

    Gauss-Legendre (16 nodes a panel) on panels in u = ln omega, each at most 0.25
    wide and at most 4 rad of omega ``tau`` [s], plus around each pole of the band
    (:func:`pole_estimates` of ``delta_one``, one design's (K,) coefficients) a
    central panel [u_n - zeta, u_n + zeta] and panels growing by
    :data:`~suspopt.spectra.grid.RESONANCE_GRADING` away from it
    (:func:`~suspopt.spectra.grid.graded_cuts`).  Padded to a power of two nodes.
    """
    return refined_rule(pole_estimates(delta_one), tau, grid)


def resolve_flagged(model, road, speed, outputs, grid, delta, values, shape, evaluate) -> list:
    """Mean squares ``values`` (one array per output, batch ``shape``) with the flagged
    designs replaced (module docstring): SuspoptError where a mode lies outside the
    band, inf with a RuntimeWarning where undamped, ``evaluate(rows, models, speeds, lag,
    rules)`` -> mean squares (one list a design) where unresolved: ``rows`` the designs'
    flat indices, ``models`` the model with fields (F, 1) (one row a design), ``speeds``
    (F,) [m/s], ``lag`` the inputs' lags [m] (arrays (F,)) and ``rules`` one rule a
    design (:func:`refined_delay_grid`: the poles of each design's Delta, one eigvals
    call for all)."""
    f = _flags(delta, grid, model)
    if f["outside"].any():
        raise SuspoptError(_outside_message(f, shape, grid, model))
    undamped, sharp = f["undamped"], f["sharp"] & ~f["undamped"]
    if not (undamped.any() or sharp.any()):
        return values
    undamped = np.broadcast_to(undamped, shape).ravel()
    sharp = np.broadcast_to(sharp, shape).ravel()
    values = [np.array(np.broadcast_to(v, shape), dtype=np.float64) for v in values]
    hooks = polynomials_of(model)
    if undamped.any():
        warn(f"infinite mean square: {int(undamped.sum())} of {undamped.size} "
             f"{hooks.designs} have a resonance in the band with no damping (damping "
             f"ratio below {UNDAMPED_RATIO:g}); {hooks.damping_advice}")
    for v in values:
        v.reshape(-1)[undamped] = math.inf
    rows = np.flatnonzero(sharp)
    if rows.size:
        models = jax.tree_util.tree_map(lambda leaf: leaf[:, None], pick_rows(model, shape, rows))
        speeds = pick_rows(speed, shape, rows)
        lag = [np.broadcast_to(np.asarray(x, dtype=np.float64), (rows.size, 1))[:, 0]
               for x in hooks.lags(models)]
        delta_flat = np.broadcast_to(delta, shape + delta.shape[-1:]).reshape(-1, delta.shape[-1])
        omega_n, zeta = pole_estimates(delta_flat[rows])  # one eigvals call, a design a row
        rules = [refined_rule((omega_n[i], zeta[i]), max(float(x[i]) for x in lag) / speeds[i],
                              grid) for i in range(rows.size)]
        for j, got in zip(rows, evaluate(rows, models, speeds, lag, rules), strict=True):
            for v, g in zip(values, got, strict=True):
                v.reshape(-1)[j] = g
    return values
