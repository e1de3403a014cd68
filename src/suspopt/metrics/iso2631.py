"""ISO 2631-1:1997 frequency weightings and the EU 2002/44/EC exposure values.

Daily exposure (ISO 2631-1 Annex B / EU Directive 2002/44/EC, Annex B)::

    A(8) = sqrt( sum_i a_wi^2 T_i / T_0 ),  T_0 = 8 h.

The weightings, the action and limit values and the validators of a weighting name
(:func:`check_weighting`) and of a daily exposure time (:func:`check_exposure_hours`, at
most 24 h) are defined in :mod:`suspopt.metrics.weightings` (what this module and the
time-signal metrics both need) and re-exported here.  The time-signal metrics (clause 6:
a_w, VDV, MTVV of a record) are in :mod:`suspopt.metrics.iso2631_time` and are
re-exported here.
"""

from __future__ import annotations

import numpy as np

from ..errors import SuspoptError, check_nonnegative, describe
from .weightings import (  # the weightings, values and validators (re-exported)
    EXPOSURE_ACTION_VALUE,
    EXPOSURE_LIMIT_VALUE,
    HOURS_PER_DAY,
    REFERENCE_DURATION_HOURS,
    VDV_ACTION_VALUE,
    VDV_LIMIT_VALUE,
    WEIGHTING_BANDS,
    WEIGHTINGS,
    check_exposure_hours,
    check_weighting,
    weighting,
    weighting_magnitude_squared,
    weighting_polynomials,
)

__all__ = ["WEIGHTINGS", "weighting", "weighting_magnitude_squared", "daily_exposure",
           "EXPOSURE_ACTION_VALUE", "EXPOSURE_LIMIT_VALUE", "VDV_ACTION_VALUE",
           "VDV_LIMIT_VALUE", "REFERENCE_DURATION_HOURS", "check_weighting",
           "check_exposure_hours", "WEIGHTING_BANDS", "HOURS_PER_DAY", "weighting_polynomials"]


def daily_exposure(a_w, hours):
    """Daily vibration exposure A(8) [m/s^2] (ISO 2631-1 Annex B; EU 2002/44/EC Annex B).

    A(8) = sqrt( sum_i a_wi^2 T_i / 8 h ).

    Parameters
    ----------
    a_w : float or array_like
        Frequency-weighted rms acceleration of each exposure period [m/s^2].
    hours : float or array_like
        Duration T_i of each period [h] (same shape as ``a_w``), each >= 0; the
        periods of one day total at most 24 h.

    Returns
    -------
    float
        A(8) [m/s^2].

    Raises
    ------
    SuspoptError
        For a negative or non-finite value, shapes that do not broadcast, or
        periods that add up to more than a day.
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
    total = float(np.sum(t))
    if total > HOURS_PER_DAY * (1.0 + 1e-12):  # the rounding of a sum of a day's periods
        raise SuspoptError(f"hours = {describe(t)} add up to {total!r} h, more than a day; "
                           f"the periods of one daily exposure (ISO 2631-1 Annex B, EU "
                           f"2002/44/EC Annex B) must total at most {HOURS_PER_DAY:g} h")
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
        Duration T_i of each period [h] (same shape as ``a_w``), each >= 0,
        totalling at most 24 h (one day).

    Returns
    -------
    float
        eVDV [m/s^1.75].
    """
    a, t = _periods(a_w, hours)
    return float(np.sum((EVDV_FACTOR * a) ** 4 * t * 3600.0) ** 0.25)

# The time-signal metrics live in iso2631_time (this module's size); they stay reachable
# here, as suspopt.metrics.iso2631.assess_record etc., for the code and readers that use them so.
from .iso2631_time import (  # noqa: E402  (iso2631_time imports .weightings, not this module)
    CREST_FACTOR_LIMIT,
    MAX_ACCELERATION,
    MIN_INTERNAL_RATE,
    MTVV_INTEGRATION_TIME,
    MTVV_RATIO_LIMIT,
    RATE_FACTOR,
    RECORD_BYTES_PER_SAMPLE,
    VDV_RATIO_LIMIT,
    RecordAssessment,
    assess_record,
    check_record_rate,
    crest_factor,
    daily_vdv,
    exposure_verdict,
    minimum_rate,
    mtvv,
    running_rms,
    vdv,
    weighted_rms,
    weighted_signal,
)

__all__ += ["weighted_signal", "weighted_rms", "running_rms", "mtvv", "vdv", "crest_factor",
            "daily_vdv", "assess_record", "RecordAssessment", "exposure_verdict",
            "CREST_FACTOR_LIMIT", "MTVV_RATIO_LIMIT", "VDV_RATIO_LIMIT",
            "MTVV_INTEGRATION_TIME", "MIN_INTERNAL_RATE", "RATE_FACTOR", "MAX_ACCELERATION",
            "RECORD_BYTES_PER_SAMPLE", "minimum_rate", "check_record_rate"]
