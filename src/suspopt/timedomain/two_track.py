"""Two-track road realisations: left and right profiles with the road's coherence.

Two independent realisations z_1, z_2 of the road's spectrum
(:func:`suspopt.timedomain.simulate.road_profile`, spectral synthesis) are combined bin by
bin in the wavenumber domain (Dodds & Robson 1973; Kamash & Robson 1978 for the
isotropic coherence)::

    Z_L(Omega_k) = Z_1(Omega_k),
    Z_R(Omega_k) = gamma_k Z_1(Omega_k) + sqrt(1 - gamma_k^2) Z_2(Omega_k),

gamma_k = gamma(n_k = Omega_k / 2 pi) (:func:`suspopt.roads.coherence.coherence_values`).
With independent uniform phases E[Z_1 conj Z_2] = 0, so both tracks have the road's PSD
and their cross spectrum is gamma G (in expectation; with "exact" amplitudes the left
track's mean square is the band's variance exactly, the right track's fluctuates by the
cross term 2 gamma sqrt(1 - gamma^2) Re(Z_1 conj Z_2)).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import SuspoptError, check_positive
from ..roads.coherence import DEFAULT_COHERENCE, coherence_values

__all__ = ["two_track_profile"]


def two_track_profile(road, length: float, dx: float, separation: float, seed=None,
                      band=None, amplitudes: str = "exact", coherence=None):
    """Left and right road profiles with the road's PSD and coherence (module docstring).

    Parameters
    ----------
    road : road
        One road with ``spatial_psd`` (as :func:`~suspopt.timedomain.simulate.road_profile`)
        and, optionally, ``coherence`` ("isotropic" by default).
    length, dx, seed, band, amplitudes
        As :func:`~suspopt.timedomain.simulate.road_profile` (the same seed gives the same
        pair).
    separation : float
        Lateral distance B between the tracks [m], > 0 (a full car: the mean track width,
        :meth:`~suspopt.models.full_car.FullCar.track_separation`).
    coherence : "isotropic", float or callable, optional
        Overrides the road's.

    Returns
    -------
    x : ndarray (N,)
        Distance along the road [m].
    z : ndarray (2, N)
        Road heights of the left (row 0) and right (row 1) tracks [m].
    """
    from .simulate import road_profile

    check_positive("separation", separation, " [m]")
    try:
        rng = np.random.default_rng(seed)      # a Generator is used as it is
    except (TypeError, ValueError):
        raise SuspoptError(f"seed = {seed!r} is not allowed; give None, a whole number >= 0 "
                           "or a numpy Generator") from None
    x, z1 = road_profile(road, length, dx, seed=rng, band=band, amplitudes=amplitudes)
    _x, z2 = road_profile(road, length, dx, seed=rng, band=band, amplitudes=amplitudes)
    n = z1.size
    spec = getattr(road, "coherence", DEFAULT_COHERENCE) if coherence is None else coherence
    wavenumber = 2 * math.pi * np.fft.rfftfreq(n, d=float(dx))        # [rad/m]
    nk = wavenumber / (2 * math.pi)
    gamma = np.ones(nk.size)
    gamma[1:] = coherence_values(spec, road, nk[1:], float(separation))
    if not np.all(np.isfinite(gamma)):
        raise SuspoptError("the road's coherence is not finite on the profile's wavenumbers")
    c1, c2 = np.fft.rfft(z1), np.fft.rfft(z2)
    right = np.fft.irfft(gamma * c1 + np.sqrt(1.0 - gamma * gamma) * c2, n=n)
    return x, np.stack([z1, right])
