"""Measured road profiles -> displacement PSD, power-law fit, ISO 8608 class, coherence.

A profile is heights z_k [m] at stations x_k [m] along one wheel track (or two: left and
right).  Its one-sided displacement PSD G_d(n) [m^2/(cycle/m)] = [m^3] over spatial
frequency n [cycle/m] is estimated by Welch's method (Welch 1967; scipy.signal.welch) with
what ISO 8608:2016 asks of an FFT estimate of a displacement PSD (its informative annex
on the computation: trend removal, a tapering window, averaged overlapping segments; the
clause numbers are not repeated here because this module was written without the text of
the standard at hand): each segment has its linear trend removed (the profile's grade and offset are
not roughness), is tapered with a Hann window, and the periodograms of segments that
overlap by half are averaged; the window's loss of power is corrected (``scaling =
"density"``), so the integral of G_d over (0, 1/(2 dx)] is the profile's detrended
variance.

The spectrum is then averaged in third-octave bands (centres 10^(k/10) cycle/m; ISO 8608
presents spectra in octave or third-octave bands) and fitted by least squares in
log-log with the power law G_d(n) = G_d(n0) (n / n0)^(-w), n0 = 0.1 cycle/m, over the
bands whose centres lie in ISO 8608's range 0.011-2.83 cycle/m (wavelengths 90 m to 0.35 m).
Fitting band means, one point per band, weighs each part of the range alike (the raw
bins crowd at high n) and keeps the log of a noisy estimate from biasing the fit.

Conventions (roads/psd.py): the package's :class:`~suspopt.roads.psd.PowerLawRoad` is the
PSD per rad/m, Phi(Omega) = severity Omega^(-w), Omega = 2 pi n [rad/m], one-sided; since
Phi dOmega = G_d dn::

    severity = G_d(n0) (2 pi n0)^w / (2 pi),   waviness = w.

A :class:`~suspopt.roads.psd.TabulatedRoad` holds G_d(n) per cycle/m as estimated here
(bands below 1e-30 m^3, the least PSD a table may hold, are left out of it, and so are end
bands steeper than a table's end slope may be: ``_table``).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from ..errors import SuspoptError, describe
from .psd import (
    ISO8608_N0,
    SEVERITY_RANGE,
    TABLE_END_SLOPE,
    TABLE_PSD_RANGE,
    WAVINESS_RANGE,
    PowerLawRoad,
    TabulatedRoad,
)

__all__ = ["ProfileRoad", "road_from_profile", "iso8608_class", "uniform_profile",
           "ISO8608_FIT_BAND", "LOW_BINS", "NO_ROUGHNESS", "SPACING_TOLERANCE",
           "MIN_PROFILE_SAMPLES", "MIN_FIT_BANDS"]

#: ISO 8608:2016 spatial frequencies [cycle/m] over which the power law is fitted.
ISO8608_FIT_BAND = (0.011, 2.83)
#: Largest relative deviation |dx_k - dx| / dx [-] of a station spacing from the median
#: dx for a profile to count as evenly spaced (stations printed to 1 mm at 0.25 m spacing
#: deviate by up to 0.4 %); beyond it the profile is resampled (:func:`uniform_profile`).
SPACING_TOLERANCE = 5e-3
#: Fewest samples a profile may have [-].
MIN_PROFILE_SAMPLES = 64
#: Fewest third-octave bands inside the fit band for a power-law fit [-] (two points
#: always fit exactly; five leave three degrees of freedom for the residual).
MIN_FIT_BANDS = 5
#: Lowest Welch bin [-] used in a fit: the first bins are biased, the first low by the
#: removal of each segment's trend, the next ones high by the Hann window's main lobe
#: (4 bins wide) leaking power from below them (measured on synthetic w = 2 profiles: bins
#: 1-4 at 0.49, 1.37, 1.17, 1.14 of the true PSD, from bin 4 on within 4 %).
LOW_BINS = 4
#: Largest displacement PSD [m^3] of a profile with no roughness: a straight profile's
#: estimate is rounding noise (1e-31 measured); the smoothest ISO 8608 road (class A,
#: w = 3.5) still has 1.6e-12 m^3 at 10 cycle/m.
NO_ROUGHNESS = 1e-24


def _profile_arrays(x, z):
    """(x, z2) as float64: x (N,) strictly increasing, z2 (tracks, N); errors name the index."""
    try:
        x = np.asarray(x, dtype=np.float64)
        z = np.asarray(z, dtype=np.float64)
    except (TypeError, ValueError):
        raise SuspoptError(f"profile x = {describe(x)} and z = {describe(z)} must be arrays of "
                           "numbers [m]") from None
    if x.ndim != 1 or x.size < MIN_PROFILE_SAMPLES:
        raise SuspoptError(f"profile x has shape {x.shape}; a 1-D array of at least "
                           f"{MIN_PROFILE_SAMPLES} stations [m] is required")
    z2 = z[None, :] if z.ndim == 1 else z
    if z2.ndim != 2 or z2.shape[0] not in (1, 2) or z2.shape[1] != x.size:
        raise SuspoptError(f"profile z has shape {z.shape}; it must be ({x.size},) for one "
                           f"wheel track or (2, {x.size}) for left and right")
    for name, arr in (("x", x), ("z", z2)):
        bad = np.flatnonzero(~np.isfinite(arr.ravel()))
        if bad.size:
            k = int(bad[0]) % x.size
            raise SuspoptError(f"profile {name}[{k}] = {float(arr.ravel()[bad[0]])!r} is not "
                               "finite; fill or cut out gaps before estimating a spectrum")
    step = np.diff(x)
    bad = np.flatnonzero(step <= 0)
    if bad.size:
        k = int(bad[0])
        raise SuspoptError(f"profile x[{k + 1}] = {float(x[k + 1])!r} m does not follow "
                           f"x[{k}] = {float(x[k])!r} m; stations must strictly increase")
    return x, z2


def uniform_profile(x, z):
    """The profile on evenly spaced stations: ``(dx, z_uniform, resampled)``.

    Rule: with dx the median station spacing, a profile whose every spacing is within
    :data:`SPACING_TOLERANCE` (0.5 %) of dx is taken as it is; otherwise it is
    interpolated linearly onto x_0 + k dx, k = 0 ... floor((x_last - x_0) / dx).  Linear
    interpolation low-pass filters the profile (at most by sinc^2(n dx), i.e. -0.9 dB at
    half the Nyquist frequency), so measure evenly where you can.

    Parameters
    ----------
    x : array_like (N,)
        Stations [m], strictly increasing.
    z : array_like (N,) or (2, N)
        Heights [m].

    Returns
    -------
    dx : float
        Spacing [m].
    z : ndarray (tracks, M)
        Heights on the even stations [m].
    resampled : bool
        Whether the profile was interpolated.
    """
    x, z2 = _profile_arrays(x, z)
    step = np.diff(x)
    dx = float(np.median(step))
    if np.max(np.abs(step - dx)) <= SPACING_TOLERANCE * dx:
        return dx, z2, False
    xs = x[0] + dx * np.arange(int(math.floor((x[-1] - x[0]) / dx * (1 + 1e-12))) + 1)
    return dx, np.stack([np.interp(xs, x, zi) for zi in z2]), True


def iso8608_class(gd_n0: float) -> str:
    """ISO 8608:2016 class "A" ... "H" of a road with G_d(n0) = ``gd_n0`` [m^3], n0 = 0.1.

    Table 1's classes have geometric means 16e-6 * 4^k m^3 (k = 0 for A) and limits at
    the geometric means of neighbouring classes, 32e-6 * 4^k: A below 32e-6, B up to
    128e-6, ..., H from 8192e-6 up (the table's last limit 32768e-6 is the end of the
    scale; rougher roads are still H).
    """
    g = float(gd_n0)
    if not (math.isfinite(g) and g > 0):
        raise SuspoptError(f"G_d(n0) = {g!r} m^3 must be a finite number > 0")
    k = int(math.floor(math.log(g / 32e-6, 4.0))) + 1
    return "ABCDEFGH"[min(max(k, 0), 7)]


@dataclasses.dataclass(frozen=True)
class ProfileRoad:
    """A road estimated from a measured profile (:func:`road_from_profile`).

    Attributes
    ----------
    success : bool
        Whether the power law is a road the package accepts (waviness and severity inside
        their ranges); if not, :attr:`power_law` and :attr:`iso8608_class` are None.
    message : str
        What was estimated, or why the fit is not a road.
    tabulated : TabulatedRoad
        The third-octave band means of the Welch estimate, G_d [m^3] at the band centres
        [cycle/m] (all non-empty bands up to the Nyquist frequency 1 / (2 dx)).
    power_law : PowerLawRoad or None
        The least-squares power law over :attr:`fit_band`.
    gd_n0 : float
        Fitted G_d(n0) [m^3] at n0 = 0.1 cycle/m.
    waviness : float
        Fitted w [-].
    iso8608_class : str or None
        "A" ... "H" from :attr:`gd_n0` (:func:`iso8608_class`).
    residual : float
        Root mean square of log10(G_band / G_fit) over the fitted bands [decades].
    fit_band : (float, float)
        Spatial frequencies actually fitted [cycle/m]: ISO 8608's 0.011-2.83, narrowed to
        the frequencies the profile resolves (4 / segment length to the Nyquist frequency).
    frequency, psd : ndarray
        The raw Welch estimate: n [cycle/m] (0 left out) and G_d(n) [m^3] (for two tracks
        their mean).
    coherence_frequency, coherence : ndarray or None
        Two tracks: the band centres [cycle/m] and the measured coherence gamma(n) =
        Re G_LR / sqrt(G_LL G_RR) in each band, clipped to [0, 1] (module notes); None for
        one track.
    spacing : float
        Sample spacing dx [m] used; ``resampled`` says whether the stations were uneven.
    segment_length : float
        Welch segment length [m].
    """

    success: bool
    message: str
    tabulated: TabulatedRoad
    power_law: PowerLawRoad | None
    gd_n0: float
    waviness: float
    iso8608_class: str | None
    residual: float
    fit_band: tuple
    frequency: Any
    psd: Any
    coherence_frequency: Any
    coherence: Any
    spacing: float
    resampled: bool
    segment_length: float

    def coherence_at(self, n):
        """Measured coherence at spatial frequency n [cycle/m] (linear in ln n, ends held)."""
        if self.coherence is None:
            raise SuspoptError("this road was estimated from one wheel track; give z of shape "
                               "(2, N) (left, right) for the left/right coherence")
        return np.interp(np.log(np.asarray(n, dtype=np.float64)),
                         np.log(self.coherence_frequency), self.coherence)


def _segment_samples(n_samples: int, dx: float, n_low: float, nperseg) -> int:
    """Welch segment length: the least power of two with :data:`LOW_BINS` bins below n_low."""
    if nperseg is not None:
        if isinstance(nperseg, bool) or not isinstance(nperseg, int | np.integer) or \
                not 16 <= int(nperseg) <= n_samples:
            raise SuspoptError(f"nperseg = {nperseg!r} must be a whole number of samples in "
                               f"[16, {n_samples}] (the profile's length)")
        return int(nperseg)
    want = 2 ** int(math.ceil(math.log2(LOW_BINS / (n_low * dx))))
    return min(want, n_samples)


def _bands(n, *spectra):
    """Third-octave band centres and the band means of each spectrum (empty bands dropped)."""
    k = np.round(10.0 * np.log10(n)).astype(int)  # band index: centre 10^(k/10)
    keys, inverse, counts = np.unique(k, return_inverse=True, return_counts=True)
    # abscissa: the geometric mean of the band's bins (a band holding one or two bins at
    # low n is not centred on its nominal 10^(k/10))
    centres = np.exp(np.bincount(inverse, weights=np.log(n), minlength=keys.size) / counts)
    means = [np.bincount(inverse, weights=s, minlength=keys.size) / counts for s in spectra]
    return centres, means


def _welch(z2, dx: float, nperseg: int):
    from scipy import signal

    kw = dict(fs=1.0 / dx, window="hann", nperseg=nperseg, noverlap=nperseg // 2,
              detrend="linear", scaling="density", return_onesided=True)
    n, g = signal.welch(z2, axis=-1, **kw)
    cross = None
    if z2.shape[0] == 2:
        _, cross = signal.csd(z2[0], z2[1], **kw)
    keep = n > 0
    return n[keep], g[:, keep], None if cross is None else cross[keep]


def _table(centres, means, name: str) -> TabulatedRoad:
    """The band means as a TabulatedRoad, trimmed to what a table may hold (roads/psd.py).

    Bands below TABLE_PSD_RANGE (1e-30 m^3) are left out, then end bands are dropped while
    the first or last interval is steeper than TABLE_END_SLOPE (12; the table is
    extrapolated with it): an anti-alias filter's roll-off near the Nyquist frequency.
    """
    keep = means >= TABLE_PSD_RANGE[0]
    n, g = np.log(centres[keep]), np.log(means[keep])
    lo, hi = 0, n.size
    while hi - lo > 2 and abs((g[lo + 1] - g[lo]) / (n[lo + 1] - n[lo])) > TABLE_END_SLOPE:
        lo += 1
    while hi - lo > 2 and abs((g[hi - 1] - g[hi - 2]) / (n[hi - 1] - n[hi - 2])) > \
            TABLE_END_SLOPE:
        hi -= 1
    return TabulatedRoad(np.exp(n[lo:hi]), np.exp(g[lo:hi]), name=name)


def _fit(centres, means, band):
    """Least squares log10 G = log10 G_d(n0) - w log10(n / n0) over band centres in band."""
    sel = (centres >= band[0] * (1 - 1e-9)) & (centres <= band[1] * (1 + 1e-9)) & (means > 0)
    if np.count_nonzero(sel) < MIN_FIT_BANDS:
        raise SuspoptError(f"the profile resolves only {int(np.count_nonzero(sel))} third-octave "
                           f"bands in {band[0]:.4g}-{band[1]:.4g} cycle/m; at least "
                           f"{MIN_FIT_BANDS} are needed for a power-law fit (measure a longer "
                           "profile, or sample it more finely)")
    lx = np.log10(centres[sel] / ISO8608_N0)
    ly = np.log10(means[sel])
    slope, intercept = np.polyfit(lx, ly, 1)
    resid = ly - (intercept + slope * lx)
    return 10.0 ** intercept, -slope, float(np.sqrt(np.mean(resid ** 2)))


def road_from_profile(x, z, *, nperseg=None, fit_band=ISO8608_FIT_BAND,
                      name: str = "measured") -> ProfileRoad:
    """Estimate a road's spectrum, power law and ISO 8608 class from a measured profile.

    Parameters
    ----------
    x : array_like (N,)
        Stations along the road [m], strictly increasing; evenly spaced, or resampled by
        the rule of :func:`uniform_profile` (linear interpolation at the median spacing).
    z : array_like (N,) or (2, N)
        Heights [m] of one wheel track, or of the left and right tracks (then the PSD is
        the mean of the two and the left/right coherence is measured too).
    nperseg : int, optional
        Welch segment length [samples].  Default: the least power of two whose segment is
        at least 4 / 0.011 m long (:data:`LOW_BINS` bins below ISO 8608's lowest
        frequency; 2048 samples at dx = 0.25 m), or the whole profile if shorter.
    fit_band : (float, float)
        Spatial frequencies [cycle/m] of the power-law fit; ISO 8608's 0.011-2.83 by default.
    name : str
        Name of the tabulated road.

    Returns
    -------
    ProfileRoad
        ``.tabulated``, ``.power_law``, ``.iso8608_class``, ``.residual``, ``.coherence``, ...

    Notes
    -----
    Welch (1967) with a Hann window, segments overlapping by half and the linear trend of
    each segment removed, scaled to a one-sided density (ISO 8608:2016; module docstring):
    G_d(n) [m^3].  Power law by least squares on third-octave band means (module
    docstring); G_d(n0) -> severity = G_d(n0) (2 pi n0)^w / (2 pi) [m^2/(rad/m) at
    1 rad/m] (roads/psd.py).  Coherence of two tracks: the real part of the cross
    spectrum normalised by the two auto spectra, band by band (the coherence function of
    Bendat & Piersol, "Random Data", 4th ed. 2010, ch. 5, with the imaginary part of the
    cross spectrum dropped because the package's two-track model has a real coherence,
    DESIGN.md "Two tracks"), clipped to [0, 1]: a negative real part
    (tracks in antiphase at that wavelength, or noise) becomes 0, the uncorrelated case
    the model can represent.

    Raises
    ------
    SuspoptError
        On arrays of the wrong shape, stations that do not increase, values that are not
        finite, a flat profile, or a profile too short to resolve five bands of the fit.
    """
    dx, z2, resampled = uniform_profile(x, z)
    lo, hi = (float(v) for v in fit_band)
    if not (0 < lo < hi):
        raise SuspoptError(f"fit_band = {fit_band!r} must be (low, high) [cycle/m] with "
                           "0 < low < high")
    nseg = _segment_samples(z2.shape[1], dx, lo, nperseg)
    n, g, cross = _welch(z2, dx, nseg)
    g_mean = g.mean(axis=0)
    if not np.max(g_mean) > NO_ROUGHNESS:
        raise SuspoptError(f"profile z = {describe(z)} has no roughness left after removing "
                           "its linear trend (a flat or straight profile)")
    band = (max(lo, LOW_BINS / (nseg * dx)), min(hi, n[-1]))
    spectra = [g_mean] if cross is None else [g_mean, g[0], g[1], cross.real]
    centres, means = _bands(n, *spectra)
    tab = _table(centres, means[0], name)
    gd_n0, w, resid = _fit(centres, means[0], band)
    coh_n = coh = None
    if cross is not None:
        coh_n = centres
        den = np.sqrt(means[1] * means[2])
        coh = np.clip(np.divide(means[3], den, out=np.zeros_like(den), where=den > 0), 0.0, 1.0)
    severity = gd_n0 * (2 * math.pi * ISO8608_N0) ** w / (2 * math.pi)
    ok = bool(WAVINESS_RANGE[0] < w <= WAVINESS_RANGE[1] and
              SEVERITY_RANGE[0] <= severity <= SEVERITY_RANGE[1])
    road = PowerLawRoad(severity=severity, waviness=w) if ok else None
    cls = iso8608_class(gd_n0) if ok else None
    where = f"{band[0]:.4g}-{band[1]:.4g} cycle/m"
    if ok:
        msg = (f"power law G_d(n0) = {gd_n0:.4g} m^3, w = {w:.4g} over {where} (rms residual "
               f"{resid:.3g} decades): ISO 8608 class {cls}")
    else:
        msg = (f"the fit over {where} gives G_d(n0) = {gd_n0:.4g} m^3 and w = {w:.4g}, "
               f"outside a road's range (waviness in (0, {WAVINESS_RANGE[1]:g}], severity "
               f"in [{SEVERITY_RANGE[0]:g}, {SEVERITY_RANGE[1]:g}]); use .tabulated")
    return ProfileRoad(success=ok, message=msg, tabulated=tab, power_law=road, gd_n0=gd_n0,
                       waviness=float(w), iso8608_class=cls, residual=resid, fit_band=band,
                       frequency=n, psd=g_mean, coherence_frequency=coh_n, coherence=coh,
                       spacing=dx, resampled=resampled, segment_length=nseg * dx)

