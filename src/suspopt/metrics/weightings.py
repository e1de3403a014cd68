"""ISO 2631-1:1997 frequency weightings, the EU 2002/44/EC exposure values and their validators.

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

What both the spectral metrics (:mod:`suspopt.metrics.iso2631`) and the time-signal
metrics (:mod:`suspopt.metrics.iso2631_time`) build on lives here: the weightings, the
action and limit values, and the validators of a weighting name (:func:`check_weighting`)
and of a daily exposure time (:func:`check_exposure_hours`).  Every name is also
reachable as ``suspopt.metrics.iso2631.<name>``.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from ..errors import SuspoptError, check_nonnegative, check_positive

__all__ = ["WEIGHTINGS", "weighting", "weighting_magnitude_squared",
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


#: Frequency range of each weighting [Hz] (ISO 2631-1:1997 clause 1: 0.5 to 80 Hz for
#: health, comfort and perception, 0.1 to 0.5 Hz for motion sickness).
WEIGHTING_BANDS = {"Wk": (0.5, 80.0), "Wd": (0.5, 80.0), "Wc": (0.5, 80.0), "We": (0.5, 80.0),
                   "Wj": (0.5, 80.0), "Wf": (0.1, 0.5)}

#: Hours in a day: the most a daily exposure time can be [h].
HOURS_PER_DAY = 24.0

__all__ += ["check_weighting", "check_exposure_hours", "WEIGHTING_BANDS", "HOURS_PER_DAY"]


def check_weighting(name, field: str = "weighting", allow_none: bool = False):
    """Return ``name`` if it is an ISO 2631-1 weighting (Table A.2), else raise.

    Parameters
    ----------
    name : str or None
        "Wk", "Wd", "Wc", "We", "Wj" or "Wf"; None only with ``allow_none``.
    field : str
        The argument or option, for the message.
    allow_none : bool
        Accept None (no weighting).

    Raises
    ------
    SuspoptError
        ``"<field> = <name> is not a known ISO 2631-1 weighting; allowed: ..."``.
    """
    if name is None and allow_none:
        return None
    if not isinstance(name, str) or name not in WEIGHTINGS:
        allowed = ("None, " if allow_none else "") + ", ".join(WEIGHTINGS)
        shown = repr(name) if len(repr(name)) <= 40 else f"a {type(name).__name__}"
        raise SuspoptError(f"{field} = {shown} is not a known ISO 2631-1 weighting; allowed: "
                           f"{allowed}")
    return name


def check_exposure_hours(hours, field: str = "hours", allow_zero: bool = True):
    """Return a daily exposure time [h] as a float (or float array) in [0, 24] (or (0, 24]).

    One validator for every daily duration: a record's or a route's hours a day
    (A(8) and the day's VDV refer to one day, ISO 2631-1 Annex B, EU 2002/44/EC).

    Raises
    ------
    SuspoptError
        If ``hours`` is not a finite number, is negative (or zero without
        ``allow_zero``), or is more than a day.
    """
    if allow_zero:
        check_nonnegative(field, hours, " [h]")
    else:
        check_positive(field, hours, " [h]")
    t = np.asarray(hours, dtype=float)
    if np.any(t > HOURS_PER_DAY):
        shown = repr(float(t.max()))
        raise SuspoptError(f"{field} = {shown} h is more than a day; it must be in "
                           f"{'[0' if allow_zero else '(0'}, {HOURS_PER_DAY:g}] [h]")
    return float(t) if t.ndim == 0 else t


def _params(name: str) -> dict:
    return WEIGHTINGS[check_weighting(name)]


def _user(x):
    """A result a user reads: a numpy array, unless traced (inside jit/grad/vmap)."""
    from .._jax import is_tracer

    return x if is_tracer(x) else np.asarray(x)


def _array_module(x):
    """jax.numpy for a traced ``x`` (inside jit/grad/vmap), else numpy."""
    from .._jax import is_tracer, jnp

    return jnp if is_tracer(x) else np


def _x64(fn):
    """:func:`suspopt._jax.x64` with JAX imported at the first call, not with this module:
    the time-signal metrics (``suspopt measure``) use the tables here and never need JAX."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        from .._jax import float64

        with float64():
            return fn(*args, **kwargs)

    return wrapper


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


@_x64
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
    complex ndarray, shape of ``f_hz``
        W [-] (gain applied to acceleration); a jax array inside a trace.

    Numpy outside a trace: the same formula in float64, with none of the dozen eager JAX
    operations a call made before (each compiled once per process and shape, ~0.7 s of a
    cold report's CPU, measured 2026-12-22); its values differ from those by rounding
    (~1e-15 relative).
    """
    xp = _array_module(f_hz)
    q = _params(name)
    p = 1j * 2.0 * math.pi * xp.asarray(f_hz, dtype=xp.float64)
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
    return _user(q["K"] * h)


@_x64
def weighting_magnitude_squared(name: str | None, f_hz):
    """|W(j 2 pi f)|^2 [-]; all ones when ``name`` is None (no weighting).

    A numpy array (a jax array inside a trace) of the shape of ``f_hz`` [Hz].
    """
    xp = _array_module(f_hz)
    if name is None:
        return _user(xp.ones_like(xp.asarray(f_hz, dtype=xp.float64)))
    return _user(xp.abs(xp.asarray(weighting(name, f_hz))) ** 2)

