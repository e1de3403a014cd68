"""What the frequency band leaves out: each limited quantity of a plan, in the band and beyond.

Every rms value of the report is a mean-square integral over the report's band
0.1-50 Hz (Eq. 26; :data:`suspopt.spectra.grid.DEFAULT_BAND`).  A limit met
in the band may not be met over the whole frequency axis: the response PSDs
of a power-law road do not vanish at the band's edges.  For each optimised plan
and each limit it was solved under, :func:`band_tail` evaluates the limited
quantity by the model over the band (the plan's own value) and over the whole
axis (:meth:`FrequencyGrid.default(0, math.inf)
<suspopt.spectra.grid.FrequencyGrid.default>`, the same speeds and trips), and
says how much of the limit's margin the band's tail takes::

    margin      = limit - value in the band
    tail share  = (value over the whole axis - value in the band) / margin   (margin > 0)
    excess      = value over the whole axis / limit - 1                      [%]
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from .._jax import x64
from ..errors import SuspoptError
from ..spectra.grid import FrequencyGrid
from ..trips import OptimalSpeedPlan, evaluate_speeds

__all__ = ["LIMITED_QUANTITIES", "BINDING_MARGIN", "BAND_TAIL_COLUMNS", "band_text",
           "whole_axis_grid", "limit_row", "band_tail"]


def _max(values: Mapping) -> float:
    return max(float(v) for v in values.values())


#: limit name -> (the quantity it bounds, its unit, the quantity of a SpeedPlan).
LIMITED_QUANTITIES = {
    "exposure_limit": ("A(8)", "m/s^2", lambda p: float(p.exposure)),
    "vdv_limit": ("eVDV", "m/s^1.75", lambda p: float(p.vdv_estimate)),
    "segment_rms_limit": ("max segment a_w", "m/s^2",
                          lambda p: _max(p.segment_weighted_rms)),
    "tyre_force_ratio_limit": ("max segment tyre-force ratio", "-",
                               lambda p: _max(p.segment_tyre_force_ratio)),
    "travel_rms_limit": ("max segment travel rms", "m", lambda p: _max(p.segment_travel_rms)),
}

#: A margin below this fraction of its limit counts as none: the limit binds [-]
#: (an optimum meets its binding limit to rounding, ~1e-15).
BINDING_MARGIN = 1e-9

#: Columns of the table :func:`band_tail` returns, in order.
BAND_TAIL_COLUMNS = ("plan", "limit", "quantity", "unit", "limit_value", "band_value",
                     "whole_axis_value", "margin", "tail_share_of_margin",
                     "whole_axis_excess_pct", "meets_limit_whole_axis")


def band_text(band) -> str:
    """A band (f_min, f_max) [Hz] for people: '0.1-50 Hz', '0-inf Hz'."""
    lo, hi = (float(b) for b in band)
    return f"{lo:g}-{hi:g} Hz"


def whole_axis_grid() -> FrequencyGrid:
    """The whole-axis rule, :meth:`FrequencyGrid.default(0, math.inf)`."""
    return FrequencyGrid.default(0.0, math.inf)


def limit_row(label: str, name: str, limit: float, band_value: float,
              whole_value: float) -> dict:
    """One row of :func:`band_tail`: plan ``label``, limit ``name`` of
    :data:`LIMITED_QUANTITIES`, its value ``limit`` and the quantity in the band and
    over the whole axis (all in the limit's unit)."""
    what, unit, _ = LIMITED_QUANTITIES[name]
    margin = limit - band_value
    binds = margin <= BINDING_MARGIN * limit
    return {"plan": label, "limit": name, "quantity": what, "unit": unit,
            "limit_value": limit, "band_value": band_value, "whole_axis_value": whole_value,
            "margin": 0.0 if binds else margin,
            "tail_share_of_margin": math.nan if binds else (whole_value - band_value) / margin,
            "whole_axis_excess_pct": 100.0 * (whole_value / limit - 1.0),
            "meets_limit_whole_axis": bool(whole_value <= limit)}


@x64
def band_tail(cases: Mapping, grid: FrequencyGrid | None = None):
    """Each limited quantity of each plan over its band and over the whole axis.

    Parameters
    ----------
    cases : mapping label -> (model, Route, OptimalSpeedPlan)
        The model the plan was solved for (one design; any model
        :func:`suspopt.evaluate_speeds` takes), its route and the plan
        (its ``limits`` say which quantities are limited; evaluated on the default
        rule over the report's band).
    grid : FrequencyGrid, optional
        The wider rule; default :func:`whole_axis_grid`.

    Returns
    -------
    pandas.DataFrame
        One row per plan and limit set, columns :data:`BAND_TAIL_COLUMNS`:
        ``limit_value``, ``band_value``, ``whole_axis_value`` and ``margin`` in
        ``unit`` (the margin 0 where the limit binds: limit - band value <=
        :data:`BINDING_MARGIN` x limit); ``tail_share_of_margin`` [-] (NaN where the
        limit binds); ``whole_axis_excess_pct`` [%]
        (> 0: over the limit over the whole axis); ``meets_limit_whole_axis``.
        ``df.attrs["units"]`` names the units of the numeric columns.

    Raises
    ------
    SuspoptError
        A case that is not (model, Route, OptimalSpeedPlan).
    """
    import pandas as pd

    grid = whole_axis_grid() if grid is None else grid
    rows = []
    for label, case in cases.items():
        if not (isinstance(case, tuple) and len(case) == 3
                and isinstance(case[2], OptimalSpeedPlan)):
            raise SuspoptError(f"band_tail case {label!r} must be (model, Route, "
                               f"OptimalSpeedPlan), got {type(case).__name__}")
        qc, route, plan = case
        whole = evaluate_speeds(qc, route, plan.speeds_kmh, grid=grid,
                                trips_per_day=plan.trips_per_day)
        for name, limit in plan.limits.items():
            if limit is None:
                continue
            value = LIMITED_QUANTITIES[name][2]
            rows.append(limit_row(label, name, float(limit), value(plan), value(whole)))
    df = pd.DataFrame(rows, columns=list(BAND_TAIL_COLUMNS))
    df.attrs["units"] = {"limit_value": "unit", "band_value": "unit",
                         "whole_axis_value": "unit", "margin": "unit",
                         "tail_share_of_margin": "-", "whole_axis_excess_pct": "%"}
    return df

