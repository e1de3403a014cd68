"""The International Roughness Index: from a profile, from a spectrum, and back to a road.

The IRI (Sayers 1995, "On the calculation of International Roughness Index from
longitudinal road profile", TRR 1501; ASTM E1926-08) is the mean rectified suspension
slope of the "Golden Car" quarter car driven over the profile at 80 km/h::

    z_s'' = -k2 (z_s - z_u) - c (z_s' - z_u')
    mu z_u'' = k2 (z_s - z_u) + c (z_s' - z_u') - k1 (z_u - u)

with, per unit sprung mass, k1 = k_t/m_s = 653 s^-2, k2 = k_s/m_s = 63.3 s^-2,
c = c_s/m_s = 6.0 s^-1, mu = m_u/m_s = 0.15, and u the profile slope smoothed by a 250 mm
moving average.  Driven by the slope, the car's states are the x-derivatives of its
states under the profile (a linear, time-invariant system): z_s - z_u of the slope-driven
car is the suspension's relative velocity over v, and IRI = mean |z_s - z_u| [m/m],
x 1000 = [m/km] (ASTM E1926: RS = |Z_3 - Z_1|).

From a profile (ASTM E1926 section 8): the slope input u_i = (y_(i+k) - y_i) / (k dx),
k = max(1, round(0.25 m / dx)) (the slope of the 250 mm moving average), the state
stepped exactly over each interval dt = dx / v with u held constant:
x_(i+1) = ST x_i + PR u_i, ST = expm(A dt), PR = A^-1 (ST - I) B (computed here without
an inverse, as the corner of the exponential of the augmented matrix [[A, B], [0, 0]] dt;
Van Loan 1978), started from z_s = z_u = the slope over the first 11 m and zero
velocities.  The ST and PR published for dx = 0.25 m and 0.1 m with the IRI's reference
programs (Sayers 1995; ASTM E1926) are reproduced to their 7 digits, all but PR's first,
smallest element, published to 4 (tests/test_iri.py).

From a spectrum: the slope-driven car's z_s - z_u per unit slope input is
H(s) = -k1 s^2 / D(s), D(s) = (mu s^2 + k1)(s^2 + c s + k2) + s^2 (c s + k2) (the two
equations above), and the 250 mm moving average of the slope passes |M(n)|^2 =
4 sin^2(pi n b) / b^2 of the profile's G_d(n).  For a Gaussian profile the rectified
mean is sqrt(2/pi) times the rms (the mean of |y| for y ~ N(0, sigma^2)), so::

    IRI = 1000 sqrt(2/pi) sqrt( integral_0^inf |H(2 pi n v)|^2 |M(n)|^2 G_d(n) dn ).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import SuspoptError, check_positive
from .measured import uniform_profile
from .psd import ISO8608_N0, PowerLawRoad, TabulatedRoad

__all__ = ["GOLDEN_CAR", "IRI_SPEED", "IRI_BASE_LENGTH", "IRI_INITIAL_LENGTH", "MAX_IRI_SPACING",
           "DEFAULT_IRI_WAVINESS", "MAX_IRI", "golden_car", "golden_car_transition",
           "golden_car_response", "iri", "spectral_iri", "road_from_iri"]

#: Golden Car per unit sprung mass (Sayers 1995; ASTM E1926 section 3): k1 = k_t/m_s
#: [s^-2], k2 = k_s/m_s [s^-2], c = c_s/m_s [s^-1], mu = m_u/m_s [-].
GOLDEN_CAR = {"k1": 653.0, "k2": 63.3, "c": 6.0, "mu": 0.15}
#: Simulated speed v = 80 km/h [m/s].
IRI_SPEED = 80.0 / 3.6
#: Base length b of the moving average of the profile [m].
IRI_BASE_LENGTH = 0.25
#: Length over which the initial slope is taken [m] (ASTM E1926: 11 m, 0.5 s at 80 km/h).
IRI_INITIAL_LENGTH = 11.0
#: Coarsest sample spacing accepted [m].  The Golden Car's slope response at 80 km/h peaks
#: at wavelengths 2.3 m (wheel hop) and 15.8 m (body) and stays above half its peak from
#: 1.5 m to 24 m (golden_car_response); at 0.3 m spacing (a rule of this module: five
#: samples per 1.5 m wavelength) the shortest of them is still resolved.
MAX_IRI_SPACING = 0.3
#: Waviness of the road built from an IRI when none is given [-]: w = 2, the waviness with
#: which ISO 8608:2016 states its classes (roads/psd.py iso8608_road): a profile whose
#: slope PSD is flat, to which the IRI, a rectified slope, weighs all its wavelengths by
#: the Golden Car's response alone.
DEFAULT_IRI_WAVINESS = 2.0
#: Largest IRI accepted [m/km]: the IRI scale of Sayers, Gillespie & Paterson (1986, World
#: Bank Technical Paper 46) ends near 20 m/km with rough unpaved roads; IRI in in/mi is
#: 63.36 x the value in m/km, so a number above 50 is most likely in/mi.
MAX_IRI = 50.0

#: Spatial frequency grid of the spectral IRI [cycle/m]: log panels to 1 cycle/m, then
#: panels a quarter of the period of sin^2(pi n b) wide to 200 cycle/m (5 mm wavelength);
#: the rest, where |H|^2 G_d falls as n^(-2-w), is below 1e-6 of the total for w >= 1.
_SPECTRAL_BAND = (1e-5, 1.0, 200.0)


def golden_car():
    """(A, B, C) of the Golden Car with slope input: state [z_s, z_s', z_u, z_u'] [m/m].

    A [s^-2, s^-1], B [s^-2]; C picks z_s - z_u, the rectified slope (module docstring).
    """
    k1, k2, c, mu = (GOLDEN_CAR[k] for k in ("k1", "k2", "c", "mu"))
    a = np.array([[0.0, 1.0, 0.0, 0.0],
                  [-k2, -c, k2, c],
                  [0.0, 0.0, 0.0, 1.0],
                  [k2 / mu, c / mu, -(k1 + k2) / mu, -c / mu]])
    b = np.array([0.0, 0.0, 0.0, k1 / mu])
    return a, b, np.array([1.0, 0.0, -1.0, 0.0])


def golden_car_transition(dx: float, speed: float = IRI_SPEED):
    """``(ST, PR)``: the exact step of the Golden Car over dx [m] at ``speed`` [m/s].

    ST = expm(A dt), PR = integral_0^dt expm(A t) dt B = A^-1 (ST - I) B, dt = dx / v,
    from one exponential of the augmented matrix [[A, B], [0, 0]] dt (Van Loan 1978).
    """
    from scipy.linalg import expm

    check_positive("dx", dx, " [m]")
    a, b, _ = golden_car()
    m = np.zeros((5, 5))
    m[:4, :4], m[:4, 4] = a, b
    e = expm(m * (float(dx) / float(speed)))
    return e[:4, :4], e[:4, 4]


def golden_car_response(n, speed: float = IRI_SPEED):
    """|H| of the Golden Car's rectified-slope output per unit slope input at n [cycle/m].

    H(s) = -k1 s^2 / ((mu s^2 + k1)(s^2 + c s + k2) + s^2 (c s + k2)) at s = j 2 pi n v
    [m/m per m/m] (module docstring).
    """
    k1, k2, c, mu = (GOLDEN_CAR[k] for k in ("k1", "k2", "c", "mu"))
    s = 1j * 2 * np.pi * np.asarray(n, dtype=np.float64) * speed
    d = (mu * s * s + k1) * (s * s + c * s + k2) + s * s * (c * s + k2)
    return np.abs(k1 * s * s / d)


def _free_response(st, c, x0, steps: int):
    """C ST^i x0 for i = 1 ... steps (modal form; ST's eigenvalues are distinct)."""
    lam, vec = np.linalg.eig(st)
    coef = (c @ vec) * np.linalg.solve(vec, x0.astype(complex))
    powers = lam[None, :] ** np.arange(1, steps + 1)[:, None]
    return (powers @ coef).real


def _rectified_slope(z, dx: float, st, pr, out) -> np.ndarray:
    """RS_i = |z_s - z_u| [m/m] after each step i of the ASTM E1926 recursion."""
    from scipy import signal

    # samples per base length, a half rounded up (0.25 / 0.1 is 2.4999999999999996 in
    # floating point; Sayers' Fortran NINT of the intended 2.5 is 3)
    k = max(1, int(math.floor(IRI_BASE_LENGTH / dx + 0.5 + 1e-9)))
    u = (z[k:] - z[:-k]) / (k * dx)
    j = int(round(IRI_INITIAL_LENGTH / dx))
    s0 = (z[j] - z[0]) / (j * dx)
    x0 = np.array([s0, 0.0, s0, 0.0])
    # forced response of x_(i+1) = ST x_i + PR u_i, y_(i+1) = C x_(i+1): a 4th-order filter
    num, den = signal.ss2tf(st, pr[:, None], out[None, :], np.zeros((1, 1)))
    # C (zI - ST)^-1 PR is strictly causal (num[0][0] = 0); z times it gives y_(i+1) from
    # u_0 ... u_i, the output after the step that u_i drives
    forced = signal.lfilter(np.concatenate([num[0][1:], [0.0]]), den, u)
    return np.abs(forced + _free_response(st, out, x0, u.size))


def iri(x, z, segment_length=None) -> float | np.ndarray:
    """International Roughness Index of a longitudinal profile [m/km] (ASTM E1926).

    Parameters
    ----------
    x : array_like (N,)
        Stations [m], strictly increasing; uneven stations are resampled
        (:func:`suspopt.roads.measured.uniform_profile`); spacing at most
        :data:`MAX_IRI_SPACING` (0.3 m); the profile at least 11 m + 0.25 m long.
    z : array_like (N,) or (2, N)
        Profile heights [m] of one wheel track, or of the left and right tracks.
    segment_length : float, optional
        Report the IRI of consecutive segments of this length [m] (rounded to whole
        samples; a shorter last piece is left out), as road agencies do (100 m is usual).
        The car runs on across segment ends (its state is not reset), as in ASTM E1926.

    Returns
    -------
    float, ndarray (2,), (segments,) or (2, segments)
        IRI [m/km] (= mm/m); one per track for two tracks (their mean is the MRI), one per
        segment with ``segment_length``.

    Notes
    -----
    Golden Car at 80 km/h, 250 mm moving average, exact state transition, initial state
    from the first 11 m (module docstring; Sayers 1995; ASTM E1926-08 sections 8.1-8.4).
    """
    dx, z2, _ = uniform_profile(x, z)
    if dx > MAX_IRI_SPACING:
        raise SuspoptError(f"profile spacing dx = {dx!r} m is coarser than {MAX_IRI_SPACING} m; "
                           "the IRI needs the wavelengths down to 1.5 m resolved")
    need = IRI_INITIAL_LENGTH + max(dx, IRI_BASE_LENGTH)
    if (z2.shape[1] - 1) * dx < need:
        raise SuspoptError(f"profile length {(z2.shape[1] - 1) * dx:.4g} m is too short for "
                           f"the IRI; at least {need:g} m is required")
    st, pr = golden_car_transition(dx)
    _, _, out = golden_car()
    rs = np.stack([_rectified_slope(zi, dx, st, pr, out) for zi in z2]) * 1000.0
    if segment_length is None:
        vals = rs.mean(axis=1)
        return float(vals[0]) if np.ndim(z) == 1 else vals
    if isinstance(segment_length, bool) or np.ndim(segment_length) != 0:
        raise SuspoptError(f"segment_length = {segment_length!r} must be one number > 0 [m]")
    check_positive("segment_length", segment_length, " [m]")
    steps = int(round(float(segment_length) / dx))
    count = rs.shape[1] // steps if steps >= 1 else 0
    if count == 0:
        raise SuspoptError(f"segment_length = {float(segment_length)!r} m: the profile "
                           f"({rs.shape[1] * dx:.4g} m of IRI steps) holds no whole segment")
    vals = rs[:, :count * steps].reshape(rs.shape[0], count, steps).mean(axis=2)
    return vals[0] if np.ndim(z) == 1 else vals


def _spectral_nodes():
    """Gauss-Legendre nodes and weights on the grid :data:`_SPECTRAL_BAND` [cycle/m]."""
    t, wt = np.polynomial.legendre.leggauss(16)
    lo, mid, hi = _SPECTRAL_BAND
    edges = np.geomspace(lo, mid, 41)
    a, b = edges[:-1, None], edges[1:, None]
    nodes = [np.exp(np.log(a) + (np.log(b) - np.log(a)) * (t + 1) / 2)]
    weights = [nodes[0] * (np.log(b) - np.log(a)) / 2 * wt]
    width = 1.0 / (4 * IRI_BASE_LENGTH)
    edges = np.arange(mid, hi + width / 2, width)
    a, b = edges[:-1, None], edges[1:, None]
    nodes.append(a + (b - a) * (t + 1) / 2)
    weights.append((b - a) / 2 * wt + 0 * a)
    return np.concatenate([v.ravel() for v in nodes]), np.concatenate([v.ravel() for v in weights])


def _displacement_psd(road, n):
    if isinstance(road, TabulatedRoad):
        return np.asarray(road.displacement_psd(n))
    if not callable(getattr(road, "spatial_psd", None)):
        raise SuspoptError(f"road = {road!r} has no spatial_psd(Omega); give a PowerLawRoad, "
                           "an ISO 8608 road or a TabulatedRoad")
    return 2 * np.pi * np.asarray(road.spatial_psd(2 * np.pi * n), dtype=np.float64)


def spectral_iri(road) -> float:
    """Expected IRI [m/km] of a Gaussian profile with the road's spectrum.

    IRI = 1000 sqrt(2/pi) sqrt(integral |H|^2 |M|^2 G_d dn) (module docstring): the Golden
    Car's response ``golden_car_response``, the 250 mm moving average |M(n)|^2 =
    4 sin^2(pi n b) / b^2, G_d(n) = 2 pi Phi(2 pi n) [m^3]; E|y| = sqrt(2/pi) rms(y) for
    a Gaussian y.  Gauss-Legendre on 1e-5 ... 200 cycle/m (the rest is below 1e-6 of the
    mean square for w >= 1).

    Parameters
    ----------
    road : PowerLawRoad, TabulatedRoad or any road with ``spatial_psd``
        One road (scalar parameters).
    """
    n, wts = _spectral_nodes()
    b = IRI_BASE_LENGTH
    m2 = 4 * np.sin(np.pi * n * b) ** 2 / b ** 2
    ms = float(np.sum(wts * golden_car_response(n) ** 2 * m2 * _displacement_psd(road, n)))
    return 1000.0 * math.sqrt(2.0 / math.pi) * math.sqrt(ms)


def road_from_iri(iri_m_per_km, waviness: float = DEFAULT_IRI_WAVINESS) -> PowerLawRoad:
    """The power-law road of waviness w whose spectral IRI is ``iri_m_per_km``.

    The spectral IRI is proportional to sqrt(G_d(n0)) at fixed w, so G_d(n0) =
    G_ref (IRI / IRI_ref)^2 with IRI_ref the spectral IRI of G_ref = 1e-6 m^3;
    severity = G_d(n0) (2 pi n0)^w / (2 pi) (roads/psd.py).

    Parameters
    ----------
    iri_m_per_km : float
        IRI [m/km], in (0, :data:`MAX_IRI`].
    waviness : float
        w [-]; default :data:`DEFAULT_IRI_WAVINESS` = 2 (ISO 8608; white slope).
    """
    value = iri_m_per_km
    if isinstance(value, bool) or np.ndim(value) != 0:
        raise SuspoptError(f"iri = {value!r} must be one number > 0 [m/km]")
    check_positive("iri", value, " [m/km]")
    if float(value) > MAX_IRI:
        raise SuspoptError(f"iri = {float(value)!r} m/km is above {MAX_IRI:g} m/km, rougher "
                           "than any road; an IRI in in/mi is 63.36 x its value in m/km")
    g_ref = 1e-6
    w = float(waviness)
    to_severity = (2 * math.pi * ISO8608_N0) ** w / (2 * math.pi)
    ref = spectral_iri(PowerLawRoad(severity=g_ref * to_severity, waviness=w))
    return PowerLawRoad(severity=g_ref * (float(value) / ref) ** 2 * to_severity, waviness=w)
