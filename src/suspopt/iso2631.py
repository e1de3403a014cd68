"""ISO 2631-1:1997 frequency weightings and the EU 2002/44/EC exposure values.

Every weighting of ISO 2631-1 (Annex A, Table A.2; the same parameters are in
ISO 8041) is the product of four filters in p = j omega, omega_i = 2 pi f_i::

    band-limiting high pass  H_h = 1 / (1 + sqrt2 omega_1 / p + (omega_1 / p)^2)
    band-limiting low pass   H_l = 1 / (1 + sqrt2 p / omega_2 + (p / omega_2)^2)
    a-v transition           H_t = (1 + p / omega_3)
                                   / (1 + p / (Q_4 omega_4) + (p / omega_4)^2)
    upward step              H_s = (1 + p / (Q_5 omega_5) + (p / omega_5)^2)
                                   / (1 + p / (Q_6 omega_6) + (p / omega_6)^2)
                                   * (omega_5 / omega_6)^2

and W = K H_h H_l H_t H_s.  An infinite f means the stage is absent (its
factor is 1); for Wf the a-v stage has f_3 = inf, i.e. H_t = 1 / (1 + p/(Q_4
omega_4) + (p/omega_4)^2).

Daily exposure (ISO 2631-1 Annex B / EU Directive 2002/44/EC, Annex B)::

    A(8) = sqrt( sum_i a_wi^2 T_i / T_0 ),  T_0 = 8 h.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from ._jax import jnp
from .errors import SuspoptError, check_nonnegative

__all__ = ["WEIGHTINGS", "weighting", "weighting_magnitude_squared", "daily_exposure",
           "EXPOSURE_ACTION_VALUE", "EXPOSURE_LIMIT_VALUE", "VDV_ACTION_VALUE",
           "VDV_LIMIT_VALUE", "REFERENCE_DURATION_HOURS"]

#: EU 2002/44/EC Art. 3(2)(b): daily exposure action value A(8) [m/s^2].
EXPOSURE_ACTION_VALUE = 0.5
#: EU 2002/44/EC Art. 3(2)(a): daily exposure limit value A(8) [m/s^2].
EXPOSURE_LIMIT_VALUE = 1.15
#: EU 2002/44/EC Art. 3(2)(b): VDV action value [m/s^1.75].
VDV_ACTION_VALUE = 9.1
#: EU 2002/44/EC Art. 3(2)(a): VDV limit value [m/s^1.75].
VDV_LIMIT_VALUE = 21.0
#: Reference duration T_0 of A(8) [h].
REFERENCE_DURATION_HOURS = 8.0

_INF = math.inf
#: Weighting parameters (ISO 2631-1 Table A.2): f1, f2, f3, f4, Q4, f5, Q5, f6, Q6 [Hz, -], K.
WEIGHTINGS = {
    "Wk": dict(f1=0.4, f2=100.0, f3=12.5, f4=12.5, Q4=0.63, f5=2.37, Q5=0.91, f6=3.35, Q6=0.91,
               K=1.0, use="vertical, seated/standing/recumbent"),
    "Wd": dict(f1=0.4, f2=100.0, f3=2.0, f4=2.0, Q4=0.63, f5=_INF, Q5=None, f6=_INF, Q6=None,
               K=1.0, use="horizontal x/y"),
    "Wc": dict(f1=0.4, f2=100.0, f3=8.0, f4=8.0, Q4=0.63, f5=_INF, Q5=None, f6=_INF, Q6=None,
               K=1.0, use="seat-back x"),
    "We": dict(f1=0.4, f2=100.0, f3=1.0, f4=1.0, Q4=0.63, f5=_INF, Q5=None, f6=_INF, Q6=None,
               K=1.0, use="rotational"),
    "Wj": dict(f1=0.4, f2=100.0, f3=_INF, f4=_INF, Q4=None, f5=3.75, Q5=0.91, f6=5.32, Q6=0.91,
               K=1.0, use="vertical, recumbent head"),
    "Wf": dict(f1=0.08, f2=0.63, f3=_INF, f4=0.25, Q4=0.86, f5=0.0625, Q5=0.80, f6=0.10, Q6=0.80,
               K=1.0, use="motion sickness (vertical)"),
}


def _params(name: str) -> dict:
    if name not in WEIGHTINGS:
        raise SuspoptError(f"weighting = {name!r} is not known; allowed: {', '.join(WEIGHTINGS)}")
    return WEIGHTINGS[name]


def _w(f):
    return 2.0 * math.pi * f


def weighting_polynomials(name: str) -> tuple[np.ndarray, np.ndarray]:
    """Numerator and denominator of the analogue weighting W(p) (highest power first).

    Products of the four stages of ISO 2631-1 Annex A (module docstring),
    multiplied through so that num(p)/den(p) = W(p); used for digital filters
    and as a check of :func:`weighting`.
    """
    q = _params(name)
    num, den = np.array([q["K"]]), np.array([1.0])
    w1, w2 = _w(q["f1"]), _w(q["f2"])
    # high pass: p^2 / (p^2 + sqrt2 w1 p + w1^2)
    num, den = np.polymul(num, [1.0, 0.0, 0.0]), np.polymul(den, [1.0, math.sqrt(2) * w1, w1**2])
    # low pass: w2^2 / (p^2 + sqrt2 w2 p + w2^2)
    num, den = np.polymul(num, [w2**2]), np.polymul(den, [1.0, math.sqrt(2) * w2, w2**2])
    if math.isfinite(q["f4"]):
        w4 = _w(q["f4"])
        t_num = [1.0 / _w(q["f3"]), 1.0] if math.isfinite(q["f3"]) else [1.0]
        num = np.polymul(num, t_num)
        den = np.polymul(den, [1.0 / w4**2, 1.0 / (q["Q4"] * w4), 1.0])
    if math.isfinite(q["f5"]):
        w5, w6 = _w(q["f5"]), _w(q["f6"])
        gain = (w5 / w6) ** 2
        num = np.polymul(num, np.array([1.0 / w5**2, 1.0 / (q["Q5"] * w5), 1.0]) * gain)
        den = np.polymul(den, [1.0 / w6**2, 1.0 / (q["Q6"] * w6), 1.0])
    return num, den


def weighting(name: str, f_hz):
    """Complex frequency weighting W(j 2 pi f) of ISO 2631-1 Annex A.

    Parameters
    ----------
    name : str
        "Wk", "Wd", "Wc", "We", "Wj" or "Wf" (ISO 2631-1 Table A.2).
    f_hz : array_like
        Frequency [Hz], > 0.

    Returns
    -------
    complex array (jax), shape of ``f_hz``
        W [-] (gain applied to acceleration).
    """
    q = _params(name)
    p = 1j * 2.0 * math.pi * jnp.asarray(f_hz, dtype=jnp.float64)
    w1, w2 = _w(q["f1"]), _w(q["f2"])
    h = 1.0 / (1.0 + math.sqrt(2) * w1 / p + (w1 / p) ** 2)
    h = h / (1.0 + math.sqrt(2) * p / w2 + (p / w2) ** 2)
    if math.isfinite(q["f4"]):
        w4 = _w(q["f4"])
        num = 1.0 + p / _w(q["f3"]) if math.isfinite(q["f3"]) else 1.0
        h = h * num / (1.0 + p / (q["Q4"] * w4) + (p / w4) ** 2)
    if math.isfinite(q["f5"]):
        w5, w6 = _w(q["f5"]), _w(q["f6"])
        h = h * (1.0 + p / (q["Q5"] * w5) + (p / w5) ** 2) / (
            1.0 + p / (q["Q6"] * w6) + (p / w6) ** 2) * (w5 / w6) ** 2
    return q["K"] * h


def weighting_magnitude_squared(name: str | None, f_hz):
    """|W(j 2 pi f)|^2 [-]; all ones when ``name`` is None (no weighting)."""
    if name is None:
        return jnp.ones_like(jnp.asarray(f_hz, dtype=jnp.float64))
    return jnp.abs(weighting(name, f_hz)) ** 2


def daily_exposure(a_w, hours):
    """Daily vibration exposure A(8) [m/s^2] (ISO 2631-1 Annex B; EU 2002/44/EC Annex B).

    A(8) = sqrt( sum_i a_wi^2 T_i / 8 h ).

    Parameters
    ----------
    a_w : float or array_like
        Frequency-weighted rms acceleration of each exposure period [m/s^2].
    hours : float or array_like
        Duration T_i of each period [h] (same shape as ``a_w``).

    Returns
    -------
    float
        A(8) [m/s^2].
    """
    a, t = _periods(a_w, hours)
    return float(np.sqrt(np.sum(a**2 * t) / REFERENCE_DURATION_HOURS))


def _periods(a_w, hours):
    """Validated, broadcast (a_w [m/s^2], T [h]) arrays of exposure periods."""
    a = np.asarray(a_w, dtype=float)
    t = np.asarray(hours, dtype=float)
    check_nonnegative("a_w", a, " [m/s^2]")
    check_nonnegative("hours", t, " [h]")
    try:
        a, t = np.broadcast_arrays(a, t)
    except ValueError:
        raise SuspoptError(f"a_w (shape {a.shape}) and hours (shape {t.shape}) must have the "
                           "same shape") from None
    return a, t


#: Factor of the estimated VDV, eVDV = 1.4 a_w T^(1/4) (BS 6841:1987; ISO 2631-1:1997 6.3.2
#: and Annex B): the VDV of Gaussian vibration of rms a_w, whose kurtosis is 3
#: (3^(1/4) = 1.316; 1.4 allows for a modest crest factor).
EVDV_FACTOR = 1.4

__all__ += ["estimated_vdv", "EVDV_FACTOR"]


def estimated_vdv(a_w, hours):
    """Estimated vibration dose value eVDV [m/s^1.75] of exposure periods.

    eVDV = ( sum_i (1.4 a_wi)^4 T_i )^(1/4), T_i in seconds: the VDV of each period
    estimated from its weighted rms (BS 6841:1987; ISO 2631-1:1997 6.3.2 and
    Annex B), the fourth-power doses of the periods adding.  For Gaussian random
    vibration (the spectral model's assumption) the exact VDV is 3^(1/4) a_w T^(1/4),
    6 % below the estimate.  Compare with the EU 2002/44/EC VDV action and limit
    values :data:`VDV_ACTION_VALUE` and :data:`VDV_LIMIT_VALUE`.

    Parameters
    ----------
    a_w : float or array_like
        Frequency-weighted rms acceleration of each period [m/s^2].
    hours : float or array_like
        Duration T_i of each period [h] (same shape as ``a_w``).

    Returns
    -------
    float
        eVDV [m/s^1.75].
    """
    a, t = _periods(a_w, hours)
    return float(np.sum((EVDV_FACTOR * a) ** 4 * t * 3600.0) ** 0.25)


# ---------------------------------------------------------------------------
# Time-signal metrics (ISO 2631-1:1997 clause 6): weighting as a digital
# filter, weighted rms, running rms / MTVV, VDV, crest factor, daily values.
# ---------------------------------------------------------------------------

#: ISO 2631-1 6.2.1 / 6.3: above this crest factor the basic method (a_w) may
#: underestimate the effect of shocks and the VDV is to be reported.
CREST_FACTOR_LIMIT = 9.0
#: ISO 2631-1 6.3.3, Eq. (9): MTVV / a_w above which the running-rms method is needed.
MTVV_RATIO_LIMIT = 1.5
#: ISO 2631-1 6.3.3, Eq. (10): VDV / (a_w T^(1/4)) above which the VDV method is needed.
VDV_RATIO_LIMIT = 1.75
#: ISO 2631-1 6.3.1: integration time of the running rms for the MTVV [s].
MTVV_INTEGRATION_TIME = 1.0
#: The digital weighting filter runs at no less than this rate [Hz] (see weighted_signal).
MIN_INTERNAL_RATE = 8000.0

__all__ += ["weighted_signal", "weighted_rms", "running_rms", "mtvv", "vdv", "crest_factor",
            "daily_vdv", "assess_record", "RecordAssessment", "exposure_verdict",
            "CREST_FACTOR_LIMIT", "MTVV_RATIO_LIMIT", "VDV_RATIO_LIMIT",
            "MTVV_INTEGRATION_TIME", "MIN_INTERNAL_RATE", "weighting_polynomials"]


def _check_weighting_name(name, arg: str = "name"):
    if name not in WEIGHTINGS:
        raise SuspoptError(f"{arg} = {name!r} is not a known ISO 2631-1 weighting; allowed: "
                           f"{', '.join(WEIGHTINGS)}")
    return name


def _check_rate(fs) -> float:
    try:
        fs = float(fs)
    except (TypeError, ValueError):
        raise SuspoptError(f"fs = {fs!r} is not a number; a sampling rate > 0 [Hz] is "
                           "required") from None
    if not math.isfinite(fs) or fs <= 0:
        raise SuspoptError(f"fs = {fs!r} is not allowed; the sampling rate must be finite "
                           "and > 0 [Hz]")
    return fs


def _check_signal(a, arg: str = "a", min_samples: int = 2) -> np.ndarray:
    """Float64 array (time on the last axis), finite, with at least ``min_samples`` samples."""
    try:
        x = np.asarray(a, dtype=np.float64)
    except (TypeError, ValueError):
        raise SuspoptError(f"{arg} is not an array of numbers; an acceleration signal "
                           "[m/s^2] is required") from None
    if x.ndim == 0:
        raise SuspoptError(f"{arg} is a scalar; a signal (time on the last axis) is required")
    n = x.shape[-1]
    if n < min_samples:
        raise SuspoptError(f"{arg} has {n} sample(s) on its time axis; at least {min_samples} "
                           "are required")
    bad = ~np.isfinite(x)
    if bad.any():
        idx = np.unravel_index(int(np.argmax(bad)), x.shape)
        where = idx[-1] if x.ndim == 1 else idx
        raise SuspoptError(f"{arg} holds a non-finite value ({x[idx]!r}) at index {where}; "
                           "every sample must be a finite number [m/s^2]")
    return x


@functools.lru_cache(maxsize=64)
def _weighting_sos(name: str, fs_internal: float) -> np.ndarray:
    """Second-order sections of the bilinear-transformed weighting at ``fs_internal``."""
    from scipy import signal

    num, den = weighting_polynomials(name)
    z, p, k = signal.tf2zpk(num, den)
    zd, pd, kd = signal.bilinear_zpk(z, p, k, fs_internal)
    sos = signal.zpk2sos(zd, pd, kd)
    sos.setflags(write=False)
    return sos


def _internal_factor(fs: float) -> int:
    return max(1, math.ceil(MIN_INTERNAL_RATE / fs - 1e-9))


def weighted_signal(a, fs, name: str = "Wk"):
    """Frequency-weighted acceleration a_w(t): an ISO 2631-1 weighting as a digital filter.

    The analogue weighting W(p) of ISO 2631-1 Annex A (module docstring;
    :func:`weighting_polynomials`) is mapped by the bilinear transform
    (``scipy.signal.bilinear_zpk``) at an internal rate
    f_i = m fs >= :data:`MIN_INTERNAL_RATE` (8 kHz), m a whole number; the
    signal is band-limited-interpolated to f_i (``scipy.signal.resample_poly``,
    polyphase FIR with a Kaiser window, beta = 8: flat within 0.01 % to 0.16 fs
    and 1 % to 0.4 fs, images below -90 dB, linear phase), filtered (second-order
    sections, ``sosfilt``) and every m-th sample is kept.  The bilinear map
    warps frequency by tan(pi f / f_i) / (pi f / f_i) - 1 ~ (pi f / f_i)^2 / 3,
    3e-4 at 80 Hz for f_i = 8 kHz: on the Wk slope there 0.05 % in magnitude.
    So from 0.5 to 80 Hz, for fs >= 1 kHz, the magnitude matches the analogue
    |W| within 0.1 % and the phase within 0.002 rad (tested by sine fits); at
    lower rates the match holds up to about 0.4 fs (the interpolator's pass
    band).  Plain bilinear at fs = 1 kHz would be 3 % off at 80 Hz.

    Start-up: every weighting has W(0) = 0, so the record's mean is removed
    first (an accelerometer's 1 g offset changes nothing), and the filter
    starts in its steady state for the first sample (``sosfilt_zi`` times the
    first value; the interpolator extends the edges).  A signal that starts
    moving (e.g. a sine from phase 0) still gives the filter's transient over
    the first ~2 s (the 0.4 Hz band limit); leave it in or cut it, as the
    measurement requires.

    Parameters
    ----------
    a : array_like
        Unweighted acceleration [m/s^2], time on the last axis (>= 2 samples, finite).
    fs : float
        Sampling rate [Hz], > 0.
    name : str
        "Wk", "Wd", "Wc", "We", "Wj" or "Wf" (ISO 2631-1 Table A.2).

    Returns
    -------
    ndarray, shape of ``a``
        Weighted acceleration a_w [m/s^2], sampled at ``fs``.
    """
    from scipy import signal

    fs = _check_rate(fs)
    _check_weighting_name(name)
    x = _check_signal(a)
    m = _internal_factor(fs)
    sos = np.array(_weighting_sos(name, fs * m))  # sosfilt needs a writable array
    x = x - np.mean(x, axis=-1, keepdims=True)  # W(0) = 0: only the start-up changes
    u = (signal.resample_poly(x, m, 1, axis=-1, window=("kaiser", 8.0), padtype="edge")
         if m > 1 else x)
    zi = signal.sosfilt_zi(sos)  # (n_sections, 2), steady state for a unit step
    zi = zi.reshape(zi.shape[:1] + (1,) * (u.ndim - 1) + zi.shape[1:])
    zi = zi * u[..., :1][None, ..., :]  # (n_sections, ..., 2) scaled by each first value
    y, _ = signal.sosfilt(sos, u, axis=-1, zi=zi)
    return np.ascontiguousarray(y[..., ::m]) if m > 1 else y


def _weighted(a, fs, weighting, min_samples=2):
    fs = _check_rate(fs)
    if weighting is None:
        return _check_signal(a, min_samples=min_samples), fs
    _check_weighting_name(weighting, "weighting")
    x = _check_signal(a, min_samples=min_samples)
    return weighted_signal(x, fs, weighting), fs


def _as_result(v):
    v = np.asarray(v, dtype=np.float64)
    return float(v) if v.ndim == 0 else v


def weighted_rms(a, fs, weighting: str | None = "Wk"):
    """Frequency-weighted rms acceleration a_w [m/s^2] (ISO 2631-1 6.4.2, Eq. 1).

    a_w = ( (1/T) integral_0^T a_w(t)^2 dt )^(1/2), evaluated as the mean of
    the squared samples of :func:`weighted_signal`.

    Parameters
    ----------
    a : array_like
        Acceleration [m/s^2], time on the last axis.
    fs : float
        Sampling rate [Hz], > 0.
    weighting : str or None
        ISO 2631-1 weighting applied first ("Wk" default); None when ``a`` is
        already weighted.

    Returns
    -------
    float or ndarray
        a_w [m/s^2] (one value per signal).
    """
    y, _ = _weighted(a, fs, weighting)
    return _as_result(np.sqrt(np.mean(y * y, axis=-1)))


def vdv(a, fs, weighting: str | None = "Wk"):
    """Fourth-power vibration dose value VDV [m/s^1.75] (ISO 2631-1 6.3.2, Eq. 8).

    VDV = ( integral_0^T a_w(t)^4 dt )^(1/4), evaluated as
    (sum a_w,i^4 / fs)^(1/4).  For a sine of amplitude A over T (whole
    periods), VDV = A (3 T / 8)^(1/4).

    Parameters
    ----------
    a : array_like
        Acceleration [m/s^2], time on the last axis.
    fs : float
        Sampling rate [Hz], > 0.
    weighting : str or None
        Weighting applied first ("Wk"); None when ``a`` is already weighted.

    Returns
    -------
    float or ndarray
        VDV [m/s^1.75].
    """
    y, fs = _weighted(a, fs, weighting)
    return _as_result((np.sum(y**4, axis=-1) / fs) ** 0.25)


def running_rms(a, fs, weighting: str | None = "Wk", integration_time: float = 1.0,
                method: str = "linear"):
    """Running rms a_w(t_0) [m/s^2] (ISO 2631-1 6.3.1, Eqs. 6 and 7).

    ``method="linear"`` (Eq. 6): a_w(t_0) = ( (1/tau) integral_{t_0 - tau}^{t_0}
    a_w(t)^2 dt )^(1/2), a rectangular window of ``integration_time`` tau, given
    only at the times t_0 >= tau where the window lies inside the record
    (len = n - round(tau fs) + 1).  ``method="exponential"`` (Eq. 7):
    a_w(t_0) = ( (1/tau) integral_{-inf}^{t_0} a_w(t)^2 exp((t - t_0)/tau) dt )^(1/2),
    a first-order low pass on a_w^2 (exact discretisation of the exponential
    kernel, starting from rest), given at every sample from t_0 = tau on.

    Returns
    -------
    ndarray
        Running rms [m/s^2], time on the last axis.
    """
    try:
        tau = float(integration_time)
    except (TypeError, ValueError):
        tau = math.nan
    if not math.isfinite(tau) or tau <= 0:
        raise SuspoptError(f"integration_time = {integration_time!r} is not allowed; it must "
                           "be finite and > 0 [s]")
    fs = _check_rate(fs)
    w = int(round(tau * fs))
    if w < 1:
        raise SuspoptError(f"integration_time = {tau!r} s is shorter than one sample at fs = "
                           f"{fs!r} Hz")
    if method not in ("linear", "exponential"):
        raise SuspoptError(f"method = {method!r} is not known; allowed: linear, exponential")
    x = _check_signal(a)
    if x.shape[-1] < w:
        raise SuspoptError(f"a has {x.shape[-1]} samples ({x.shape[-1] / fs:.4g} s), shorter "
                           f"than the running-rms integration time {tau:g} s ({w} samples)")
    y, _ = _weighted(x, fs, weighting)
    y2 = y * y
    if method == "linear":
        c = np.cumsum(y2, axis=-1)
        c = np.concatenate([np.zeros(c.shape[:-1] + (1,)), c], axis=-1)
        ms = (c[..., w:] - c[..., :-w]) / w
        return np.sqrt(np.maximum(ms, 0.0))
    from scipy import signal

    alpha = math.exp(-1.0 / (tau * fs))
    # y2 held over each sample: exact integral of the exponential kernel over one step
    ms = signal.lfilter([1.0 - alpha], [1.0, -alpha], y2, axis=-1)
    return np.sqrt(ms[..., w - 1:])


def mtvv(a, fs, weighting: str | None = "Wk", integration_time: float = MTVV_INTEGRATION_TIME,
         method: str = "linear"):
    """Maximum transient vibration value MTVV [m/s^2] (ISO 2631-1 6.3.1, Eq. 6).

    The largest running rms (:func:`running_rms`) with integration time 1 s
    (the standard's recommendation); linear (rectangular) integration by
    default, ``method="exponential"`` for Eq. 7.  The record must be at least
    one integration time long.

    Returns
    -------
    float or ndarray
        MTVV [m/s^2].
    """
    r = running_rms(a, fs, weighting, integration_time, method)
    return _as_result(np.max(r, axis=-1))


def crest_factor(a, fs, weighting: str | None = "Wk"):
    """Crest factor: peak |a_w| / a_w,rms of the weighted signal [-] (ISO 2631-1 6.2.1).

    A sine has sqrt(2).  Above :data:`CREST_FACTOR_LIMIT` (9) the standard asks
    for the VDV (6.3) beside a_w.

    Returns
    -------
    float or ndarray
        Crest factor [-] (inf for an all-zero weighted signal).
    """
    y, _ = _weighted(a, fs, weighting)
    peak = np.max(np.abs(y), axis=-1)
    r = np.sqrt(np.mean(y * y, axis=-1))
    with np.errstate(divide="ignore", invalid="ignore"):
        cf = np.where(r > 0, peak / np.where(r > 0, r, 1.0), np.inf)
    return _as_result(cf)


def daily_vdv(vdv_measured, measured_seconds, hours=REFERENCE_DURATION_HOURS):
    """VDV for the whole day from a representative record [m/s^1.75].

    VDV_day = VDV (T_day / T_meas)^(1/4) (ISO 2631-1 6.3.2 and Annex B;
    EU 2002/44/EC Annex B: the fourth-power dose adds linearly in time).

    Parameters
    ----------
    vdv_measured : float
        VDV of the record [m/s^1.75], >= 0.
    measured_seconds : float
        Duration of the record T_meas [s], > 0.
    hours : float
        Daily exposure time T_day [h], >= 0.
    """
    check_nonnegative("vdv_measured", vdv_measured, " [m/s^1.75]")
    from .errors import check_positive

    check_positive("measured_seconds", measured_seconds, " [s]")
    check_nonnegative("hours", hours, " [h]")
    ratio = np.asarray(hours, dtype=float) * 3600.0 / np.asarray(measured_seconds, dtype=float)
    return _as_result(np.asarray(vdv_measured, dtype=float) * ratio**0.25)


def exposure_verdict(value: float, action: float, limit: float) -> str:
    """"below action value", "action value exceeded" or "limit value exceeded" (EU 2002/44/EC
    Art. 3: a value equal to the action or limit value reaches it)."""
    if value > limit:
        return "limit value exceeded"
    if value >= action:
        return "action value reached or exceeded"
    return "below action value"


@dataclasses.dataclass(frozen=True)
class RecordAssessment:
    """ISO 2631-1 / EU 2002/44/EC assessment of one measured acceleration record.

    Attributes
    ----------
    weighting : str
        Weighting applied (ISO 2631-1 Table A.2).
    samples, fs, duration_s : int, float, float
        Record length, sampling rate [Hz] and duration [s].
    a_w : float
        Weighted rms acceleration [m/s^2] (6.4.2).
    vdv : float
        Vibration dose value of the record [m/s^1.75] (6.3.2).
    mtvv : float
        Maximum transient vibration value, 1 s linear running rms [m/s^2] (6.3.1).
    crest_factor : float
        Peak / rms of the weighted signal [-] (6.2.1); nan for an all-zero record.
    mtvv_ratio, vdv_ratio : float
        MTVV / a_w and VDV / (a_w T^(1/4)) (6.3.3, Eqs. 9-10); nan when a_w = 0.
    vdv_required : bool
        True when the crest factor exceeds 9 (ISO 2631-1 6.2.1 / 6.3): the basic
        a_w may underestimate the shocks and the VDV is to be reported.
    additional_methods : bool
        True when MTVV / a_w > 1.5 or VDV / (a_w T^(1/4)) > 1.75 (6.3.3): the
        running-rms or VDV method is to be used beside the basic one.
    hours : float
        Daily exposure time assumed [h].
    a8 : float
        Daily exposure A(8) = a_w sqrt(T_day / 8 h) [m/s^2].
    vdv_day : float
        VDV for the day, VDV (T_day / T_meas)^(1/4) [m/s^1.75].
    a8_verdict, vdv_verdict : str
        Against the EU action / limit values 0.5 / 1.15 m/s^2 and 9.1 / 21 m/s^1.75.
    """

    weighting: str
    samples: int
    fs: float
    duration_s: float
    a_w: float
    vdv: float
    mtvv: float
    crest_factor: float
    mtvv_ratio: float
    vdv_ratio: float
    vdv_required: bool
    additional_methods: bool
    hours: float
    a8: float
    vdv_day: float
    a8_verdict: str
    vdv_verdict: str

    def to_dict(self) -> dict:
        """Plain dict (JSON-ready), with the EU reference values beside the results."""
        d = dataclasses.asdict(self)
        d["exposure_action_value"] = EXPOSURE_ACTION_VALUE
        d["exposure_limit_value"] = EXPOSURE_LIMIT_VALUE
        d["vdv_action_value"] = VDV_ACTION_VALUE
        d["vdv_limit_value"] = VDV_LIMIT_VALUE
        return d


def assess_record(a, fs, weighting: str = "Wk", hours=REFERENCE_DURATION_HOURS):
    """All ISO 2631-1 time-signal values of one record and the EU 2002/44/EC verdicts.

    The record is taken as representative of ``hours`` of daily exposure:
    A(8) = a_w sqrt(T_day / 8 h) (ISO 2631-1 Annex B, EU 2002/44/EC Annex B),
    VDV_day = VDV (T_day / T_meas)^(1/4).  See :class:`RecordAssessment`.

    Parameters
    ----------
    a : array_like
        1-D unweighted acceleration record [m/s^2]; at least 1 s long (the MTVV
        integration time).
    fs : float
        Sampling rate [Hz], > 0.
    weighting : str
        ISO 2631-1 weighting ("Wk" for vertical whole-body vibration, seated).
    hours : float
        Daily exposure time [h], >= 0.

    Returns
    -------
    RecordAssessment
    """
    fs = _check_rate(fs)
    _check_weighting_name(weighting, "weighting")
    check_nonnegative("hours", hours, " [h]")
    x = _check_signal(a)
    if x.ndim != 1:
        raise SuspoptError(f"a must be one record (1-D), got shape {x.shape}")
    w = int(round(MTVV_INTEGRATION_TIME * fs))
    if x.size < max(w, 2):
        raise SuspoptError(f"a has {x.size} samples ({x.size / fs:.4g} s at {fs:g} Hz); a record "
                           f"of at least {MTVV_INTEGRATION_TIME:g} s (the MTVV integration "
                           f"time, {max(w, 2)} samples) is required")
    y = weighted_signal(x, fs, weighting)
    duration = x.size / fs
    a_w = weighted_rms(y, fs, None)
    v = vdv(y, fs, None)
    m = mtvv(y, fs, None)
    cf = crest_factor(y, fs, None)
    # an all-zero weighted record has no crest factor or ratios (nan) and raises no flag
    moving = a_w > 0
    mr = m / a_w if moving else math.nan
    vr = v / (a_w * duration**0.25) if moving else math.nan
    cf = cf if moving else math.nan
    hours = float(hours)
    a8 = a_w * math.sqrt(hours / REFERENCE_DURATION_HOURS)
    vday = float(daily_vdv(v, duration, hours))
    return RecordAssessment(
        weighting=weighting, samples=int(x.size), fs=fs, duration_s=duration, a_w=a_w, vdv=v,
        mtvv=m, crest_factor=cf, mtvv_ratio=mr, vdv_ratio=vr,
        vdv_required=bool(moving and cf > CREST_FACTOR_LIMIT),
        additional_methods=bool(moving and (mr > MTVV_RATIO_LIMIT or vr > VDV_RATIO_LIMIT)),
        hours=hours, a8=a8, vdv_day=vday,
        a8_verdict=exposure_verdict(a8, EXPOSURE_ACTION_VALUE, EXPOSURE_LIMIT_VALUE),
        vdv_verdict=exposure_verdict(vday, VDV_ACTION_VALUE, VDV_LIMIT_VALUE))
