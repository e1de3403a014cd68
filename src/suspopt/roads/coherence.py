"""Two-track roads: the coherence gamma(n) between the left and right wheel tracks.

A road's left and right profiles have the same PSD G(n) and the real cross-spectral density
G_LR(n) = gamma(n) G(n), gamma in [0, 1]: the normalised cross spectrum (not the squared
coherence of signal processing; "coherence" here, as in the road literature).  The input
cross spectra between wheels i and j are then G(omega; v) c_ij exp(-j omega (tau_i - tau_j))
with c = 1 on one track and gamma across (Dodds & Robson, "The description of road
surface roughness", J. Sound Vib. 31, 1973).  A road's ``coherence`` is

* ``"isotropic"`` (the default): Robson's isotropic surface (Kamash & Robson, "The
  application of isotropy in road surface modelling", J. Sound Vib. 57, 1978), below;
* a number in [0, 1], frequency independent: 1 identical tracks, 0 independent tracks;
* a callable ``gamma(n [cycle/m], B [m])`` for a fitted model (e.g. the Ammon-Bormann form
  fitted to 3492 records, Mucka 2021, as issue 18 cites it), validated on a grid
  (:data:`PROBE_N`, :data:`PROBE_SEPARATION`): finite and within [0, 1].

Derivation of the isotropic coherence.  An isotropic surface has a two-dimensional PSD
S(kappa) that depends only on the wavenumber's magnitude kappa = sqrt(n^2 + m^2)
[cycle/m] (n along the track, m across).  A track's one-dimensional PSD and the cross
spectrum of two parallel tracks a lateral distance B apart are its integrals over m::

    G(n)    = int S(sqrt(n^2 + m^2)) dm,
    G_LR(n) = int S(sqrt(n^2 + m^2)) cos(2 pi m B) dm          (over all m).

A power-law track PSD G(n) ~ n^-w belongs to S(kappa) = C kappa^-(w + 1); with m = n u::

    G(n)    = C n^-w int (1 + u^2)^-(w+1)/2 du = C n^-w sqrt(pi) Gamma(w/2) / Gamma((w+1)/2)
    G_LR(n) = C n^-w int (1 + u^2)^-(w+1)/2 cos(x u) du,       x = 2 pi n B,

and Basset's integral int_0^inf cos(x u) (1 + u^2)^-(nu + 1/2) du = sqrt(pi) (x/2)^nu
K_nu(x) / Gamma(nu + 1/2) (Abramowitz & Stegun 9.6.25; nu = w/2 > -1/2, x > 0) gives::

    gamma(n) = G_LR / G = (2 / Gamma(w/2)) (pi n B)^(w/2) K_(w/2)(2 pi n B)

(for w = 2 the classic 2 pi n B K_1(2 pi n B)).  It is 1 at n B -> 0 (K_nu(x) ~
Gamma(nu)/2 (x/2)^-nu) and falls monotonically to 0: long waves are common to both tracks,
short ones independent.  For a road that is not a power law (a table, a user's road) the
waviness is the local slope w(n) = -d ln Phi / d ln Omega of its spectrum at Omega = 2 pi n
(the power law through that point; exact for a power law, an approximation otherwise),
taken at least :data:`MIN_LOCAL_WAVINESS` (the isotropic integral needs w > 0).
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from ..errors import SuspoptError, describe

__all__ = ["check_coherence", "isotropic_coherence", "coherence_values", "local_waviness",
           "PROBE_N", "PROBE_SEPARATION", "MIN_LOCAL_WAVINESS", "DEFAULT_COHERENCE"]

#: The default coherence of a road: Robson's isotropic surface.
DEFAULT_COHERENCE = "isotropic"
#: Spatial frequencies [cycle/m] and separations [m] on which a callable coherence is probed.
PROBE_N = tuple(np.geomspace(1e-3, 1e2, 31).tolist())
PROBE_SEPARATION = (0.5, 1.0, 1.5, 2.0, 3.0)
#: Least local waviness [-] the isotropic coherence of a non-power-law road uses.
MIN_LOCAL_WAVINESS = 0.1
#: Relative step of the central difference for a road's local slope [-].
_SLOPE_STEP = 1e-4


def check_coherence(coherence, name: str = "coherence"):
    """``coherence`` if usable ("isotropic", a number in [0, 1], or a callable gamma(n, B)).

    A number becomes a Python float; a callable is probed on :data:`PROBE_N` x
    :data:`PROBE_SEPARATION` and must return finite values within [0, 1].

    Raises
    ------
    SuspoptError
        Naming ``name``, the value and what is allowed.
    """
    allowed = ("'isotropic', a number in [0, 1] (1 identical tracks, 0 independent), or a "
               "callable gamma(n [cycle/m], B [m]) with values in [0, 1]")
    if isinstance(coherence, str):
        if coherence != "isotropic":
            raise SuspoptError(f"{name} = {coherence!r} is not allowed; {allowed}")
        return coherence
    if isinstance(coherence, numbers.Real) and not isinstance(coherence, bool):
        g = float(coherence)
        if not (math.isfinite(g) and 0.0 <= g <= 1.0):
            raise SuspoptError(f"{name} = {coherence!r} is outside [0, 1]; {allowed}")
        return g
    if callable(coherence):
        n = np.asarray(PROBE_N)[None, :]
        b = np.asarray(PROBE_SEPARATION)[:, None]
        try:
            g = np.asarray(coherence(n, b), dtype=np.float64)
            g = np.broadcast_to(g, np.broadcast_shapes(n.shape, b.shape))
        except Exception as exc:  # noqa: BLE001 - any failure of the user's code is reported
            raise SuspoptError(f"{name} = {describe(coherence)} failed on a probe grid "
                               f"(n {PROBE_N[0]:g}-{PROBE_N[-1]:g} cycle/m, B "
                               f"{PROBE_SEPARATION[0]:g}-{PROBE_SEPARATION[-1]:g} m): "
                               f"{type(exc).__name__}: {exc}") from None
        bad = ~np.isfinite(g) | (g < 0.0) | (g > 1.0)
        if np.any(bad):
            i, j = np.argwhere(bad)[0]
            raise SuspoptError(f"{name} = {describe(coherence)} returned {float(g[i, j])!r} at "
                               f"n = {PROBE_N[j]:g} cycle/m, B = {PROBE_SEPARATION[i]:g} m, "
                               f"outside [0, 1]; {allowed}")
        return coherence
    raise SuspoptError(f"{name} = {describe(coherence)} is not allowed; {allowed}")


def isotropic_coherence(n, separation, waviness):
    """gamma(n) = (2 / Gamma(w/2)) (pi n B)^(w/2) K_(w/2)(2 pi n B) of an isotropic road [-].

    Kamash & Robson 1978 (module docstring for the derivation); numpy (scipy.special.kve:
    the exponentially scaled K, so no overflow at small and no underflow trouble at large
    arguments).

    Parameters
    ----------
    n : array_like
        Spatial frequency [cycle/m], >= 0.
    separation : array_like
        Lateral distance B between the tracks [m], >= 0.
    waviness : array_like
        w [-], > 0 (the power law's exponent, or a local slope).

    Returns
    -------
    ndarray
        gamma in [0, 1], broadcast shape of the arguments (1 where n B = 0).
    """
    from scipy.special import gammaln, kve

    nu = 0.5 * np.asarray(waviness, dtype=np.float64)
    x = 2.0 * np.pi * np.asarray(n, dtype=np.float64) * np.asarray(separation, dtype=np.float64)
    x, nu = np.broadcast_arrays(x, nu)
    safe = np.where(x > 0.0, x, 1.0)
    with np.errstate(over="ignore", under="ignore", invalid="ignore"):
        log_g = (math.log(2.0) - gammaln(nu) + nu * np.log(0.5 * safe) + np.log(kve(nu, safe))
                 - safe)
        g = np.exp(log_g)
    return np.clip(np.where(x > 0.0, np.nan_to_num(g, nan=0.0), 1.0), 0.0, 1.0)


def local_waviness(road, n):
    """w(n) = -d ln Phi / d ln Omega of ``road`` at Omega = 2 pi n [-] (module docstring).

    A road with a ``waviness`` (a power law) gives it exactly; any other its spectrum's
    central difference (Phi(Omega) = psd(Omega, v = 1), compendium Eq. 5.29), taken at
    least :data:`MIN_LOCAL_WAVINESS`.  ``n`` (..., N); a batch of power-law roads gives
    its waviness shaped (..., 1), to broadcast with ``n``'s leading axes.
    """
    n = np.asarray(n, dtype=np.float64)
    if getattr(road, "is_power_law", False) and hasattr(road, "waviness"):
        w = np.asarray(road.waviness, dtype=np.float64)   # a batch of roads: (..., 1)
        return w[..., None] if w.ndim else w
    h = _SLOPE_STEP
    omega = 2.0 * np.pi * n
    hi = np.asarray(road.psd(omega * (1.0 + h), 1.0), dtype=np.float64)
    lo = np.asarray(road.psd(omega * (1.0 - h), 1.0), dtype=np.float64)
    w = -(np.log(hi) - np.log(lo)) / (math.log1p(h) - math.log1p(-h))
    return np.maximum(np.nan_to_num(w, nan=MIN_LOCAL_WAVINESS), MIN_LOCAL_WAVINESS)


def coherence_values(coherence, road, n, separation):
    """gamma at spatial frequencies ``n`` [cycle/m] and track separation(s) B [m] [-].

    Parameters
    ----------
    coherence : "isotropic", float or callable
        As :func:`check_coherence` accepts.
    road : road
        The road (its waviness or local slope for "isotropic").
    n : array (..., N)
        Spatial frequencies [cycle/m] (concrete: e.g. a rule's nodes over the speeds).
    separation : float, array or None
        B [m], shaped to broadcast with ``n`` (the model's :meth:`track_separation` with
        axes added by the caller); None is allowed only with a numeric coherence.

    Returns
    -------
    ndarray
        gamma, the broadcast shape of ``separation`` and ``n`` (``n.shape`` for a number).
    """
    coherence = check_coherence(coherence)
    n = np.asarray(n, dtype=np.float64)
    if isinstance(coherence, float):
        return np.full(n.shape, coherence)
    if separation is None:
        raise SuspoptError(f"coherence = {describe(coherence)} needs the separation of the "
                           "tracks, which this model does not state; give the road a number "
                           "coherence in [0, 1]")
    b = np.asarray(separation, dtype=np.float64)
    if coherence == "isotropic":
        return isotropic_coherence(n, b, local_waviness(road, n))
    g = np.asarray(coherence(n, b), dtype=np.float64)
    g = np.broadcast_to(g, np.broadcast_shapes(n.shape, b.shape))
    if not np.all(np.isfinite(g) & (g >= 0.0) & (g <= 1.0)):
        raise SuspoptError(f"coherence = {describe(coherence)} returned values outside [0, 1] "
                           f"(min {float(np.nanmin(g))!r}, max {float(np.nanmax(g))!r})")
    return g
