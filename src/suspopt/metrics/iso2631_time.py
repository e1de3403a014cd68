"""ISO 2631-1:1997 clause 6 on time signals: a measured record's weighted values.

The weighting of :mod:`suspopt.metrics.iso2631` as a digital filter
(:func:`weighted_signal`), the weighted rms a_w (6.4.2, Eq. 1), the running
rms and MTVV (6.3.1, Eqs. 6-7), the VDV (6.3.2, Eq. 8), the crest factor
(6.2.1), the day's values A(8) and VDV (Annex B; EU 2002/44/EC Annex B) and
one record's whole assessment (:func:`assess_record`).  Every name is also
reachable as ``suspopt.metrics.iso2631.<name>``.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from ..budget import check_memory
from ..errors import SuspoptError, check_nonnegative, check_positive
from .weightings import (
    EXPOSURE_ACTION_VALUE,
    EXPOSURE_LIMIT_VALUE,
    REFERENCE_DURATION_HOURS,
    VDV_ACTION_VALUE,
    VDV_LIMIT_VALUE,
    WEIGHTING_BANDS,
    check_exposure_hours,
    check_weighting,
    weighting_polynomials,
)

__all__ = [
    "weighted_signal",
    "weighted_rms",
    "running_rms",
    "mtvv",
    "vdv",
    "crest_factor",
    "daily_vdv",
    "assess_record",
    "RecordAssessment",
    "exposure_verdict",
    "CREST_FACTOR_LIMIT",
    "MTVV_RATIO_LIMIT",
    "VDV_RATIO_LIMIT",
    "MTVV_INTEGRATION_TIME",
    "MIN_INTERNAL_RATE",
    "RATE_FACTOR",
    "RATE_TOLERANCE",
    "MAX_ACCELERATION",
    "RECORD_BYTES_PER_SAMPLE",
    "minimum_rate",
    "check_record_rate",
]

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
#: A record's rate must be at least this many times the top of its weighting's band
#: (WEIGHTING_BANDS): the interpolator of weighted_signal is flat (1 %) up to 0.4 fs.
RATE_FACTOR = 2.5
#: A rate up to this fraction below :func:`minimum_rate` is accepted: a data logger's
#: nominal 200 Hz is 199.9 Hz by its clock or its time stamps' jitter.  At 0.99 x 200 Hz
#: the Wk weighting still matches the analogue |W| within 0.7 % at 80 Hz (within the
#: interpolator's 1 %; tests/test_measure_holds.py).
RATE_TOLERANCE = 0.01
#: Largest |acceleration| accepted in a record [m/s^2] (1e5 g, beyond any shock
#: accelerometer; whole-body vibration is below 1e2 m/s^2).
MAX_ACCELERATION = 1e6
#: Internal (upsampled) samples filtered at a time: bounds weighted_signal's memory.
_BLOCK = 1 << 18
#: Peak memory of assess_record per record sample [bytes] (tracemalloc measures ~48 B,
#: six float64 copies, at every rate: tests/test_measure_memory.py), to refuse a record
#: beyond the memory budget before anything is allocated.
RECORD_BYTES_PER_SAMPLE = 128



def minimum_rate(name: str) -> float:
    """Lowest sampling rate [Hz] a record needs for weighting ``name``: 2.5 x its band's top.

    The band is ISO 2631-1's (:data:`WEIGHTING_BANDS`: Wk reaches 80 Hz, so 200 Hz);
    :func:`weighted_signal` matches the analogue weighting within 1 % up to 0.4 fs.
    :func:`check_record_rate` accepts rates down to (1 - :data:`RATE_TOLERANCE`) x this.
    """
    return RATE_FACTOR * WEIGHTING_BANDS[check_weighting(name)][1]


def check_record_rate(fs: float, name: str, source: str = "fs") -> float:
    """Return ``fs`` [Hz] if it is high enough for weighting ``name``, else raise.

    High enough: at least :func:`minimum_rate` less :data:`RATE_TOLERANCE` (1 %), so a
    logger's nominal rate passes however its clock rounds.

    Raises
    ------
    SuspoptError
        Naming the rate found, the rate needed (:func:`minimum_rate`) and why.
    """
    need = minimum_rate(name)
    if not fs >= need * (1 - RATE_TOLERANCE):
        lo, hi = WEIGHTING_BANDS[name]
        raise SuspoptError(f"{source} = {fs:.6g} Hz is too low for weighting {name}: its band "
                           f"({lo:g}-{hi:g} Hz, ISO 2631-1) needs a sampling rate of at least "
                           f"{need:g} Hz ({RATE_FACTOR:g} x {hi:g} Hz, less "
                           f"{RATE_TOLERANCE:.0%})")
    return fs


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
        raise SuspoptError(f"{arg} holds a non-finite value ({float(x[idx])!r}) at index "
                           f"{where}; every sample must be a finite number [m/s^2]")
    big = np.abs(x) > MAX_ACCELERATION
    if big.any():
        idx = np.unravel_index(int(np.argmax(big)), x.shape)
        where = idx[-1] if x.ndim == 1 else idx
        raise SuspoptError(f"{arg} holds {float(x[idx]):.4g} m/s^2 at index {where}, beyond "
                           f"{MAX_ACCELERATION:g} m/s^2 (1e5 g); no vibration record reaches "
                           "that: check the unit or scale of the record")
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


def _upsampled_blocks(x, m: int):
    """x interpolated to m times its rate, in blocks of about :data:`_BLOCK` samples.

    The blocks joined are exactly ``resample_poly(x, m, 1, window=("kaiser", 8),
    padtype="edge")``: each block is interpolated from its own samples and
    ``reach`` neighbours on each side, more than the FIR filter's half length
    (10 m taps = 10 input samples), so no block edge shows.
    """
    from scipy import signal

    h = signal.firwin(20 * m + 1, 1.0 / m, window=("kaiser", 8.0))  # resample_poly's design
    n = x.shape[-1]
    step = max(1, _BLOCK // m)
    reach = 12
    for i0 in range(0, n, step):
        i1 = min(n, i0 + step)
        lo, hi = max(0, i0 - reach), min(n, i1 + reach)
        u = signal.resample_poly(x[..., lo:hi], m, 1, axis=-1, window=h, padtype="edge")
        yield u[..., (i0 - lo) * m:(i1 - lo) * m]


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
    band), hence the lowest rate :func:`minimum_rate` (2.5 x the band's top:
    200 Hz for Wk).  Plain bilinear at fs = 1 kHz would be 3 % off at 80 Hz.

    Memory: the interpolated signal is filtered in blocks of 2^18 samples (the
    filter's state carried from block to block, the interpolation overlapping
    by more than its FIR half length), so the result is that of one pass while
    the memory is a few copies of the record, whatever m is.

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
        Sampling rate [Hz], >= :func:`minimum_rate` of the weighting.
    name : str
        "Wk", "Wd", "Wc", "We", "Wj" or "Wf" (ISO 2631-1 Table A.2).

    Returns
    -------
    ndarray, shape of ``a``
        Weighted acceleration a_w [m/s^2], sampled at ``fs``.
    """
    from scipy import signal

    fs = _check_rate(fs)
    check_weighting(name, "name")
    check_record_rate(fs, name)
    x = _check_signal(a)
    m = _internal_factor(fs)
    sos = np.array(_weighting_sos(name, fs * m))  # sosfilt needs a writable array
    x = x - np.mean(x, axis=-1, keepdims=True)  # W(0) = 0: only the start-up changes
    blocks = _upsampled_blocks(x, m) if m > 1 else iter([x])
    out, zi = [], None
    for u in blocks:
        if zi is None:
            zi = signal.sosfilt_zi(sos)  # (n_sections, 2), steady state for a unit step
            zi = zi.reshape(zi.shape[:1] + (1,) * (u.ndim - 1) + zi.shape[1:])
            zi = zi * u[..., :1][None, ..., :]  # (n_sections, ..., 2) times each first value
        y, zi = signal.sosfilt(sos, u, axis=-1, zi=zi)
        out.append(y[..., ::m].copy() if m > 1 else y)  # a copy: a view would keep y
    return np.ascontiguousarray(np.concatenate(out, axis=-1)) if len(out) > 1 else (
        np.ascontiguousarray(out[0]))


def _weighted(a, fs, weighting, min_samples=2):
    fs = _check_rate(fs)
    if weighting is None:
        return _check_signal(a, min_samples=min_samples), fs
    check_weighting(weighting)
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
        tau = shown = float(integration_time)
    except (TypeError, ValueError):
        tau, shown = math.nan, integration_time
    if not math.isfinite(tau) or tau <= 0:
        raise SuspoptError(f"integration_time = {shown!r} is not allowed; it must "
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
    check_positive("measured_seconds", measured_seconds, " [s]")
    check_exposure_hours(hours)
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
    check_weighting(weighting)
    hours = check_exposure_hours(hours)
    check_record_rate(fs, weighting)
    if np.ndim(a) == 1:  # sized before any copy is made
        check_memory(RECORD_BYTES_PER_SAMPLE * np.shape(a)[0],
                     f"assessing a record of {np.shape(a)[0]} samples",
                     "assess a shorter record, or split it into parts and combine their "
                     "doses (daily_exposure, VDV^4 adds)")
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
