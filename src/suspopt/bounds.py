"""Design bounds and optimiser settings: one validator each.

The optimisers (:mod:`suspopt.damping_optimum`, :mod:`suspopt.pareto`, the
co-design in :mod:`suspopt.trips`) search boxes of QuarterCar fields and take
counts (scan nodes, front points, iterations) and tolerances.  Each of these
inputs is validated here, once, with messages that name the field, the value
given and what is allowed (no numpy reprs).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping

from .errors import SuspoptError
from .units import QUARTER_CAR_UNITS
from .vehicle import QUARTER_CAR_RANGES, check_range

__all__ = ["check_bounds", "check_design_box", "check_count", "check_tolerance"]


def _show(value) -> str:
    """A value for a message: plain Python numbers (never numpy reprs), at most 80 characters."""
    if isinstance(value, numbers.Integral) and not isinstance(value, bool):
        return str(int(value))
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        return repr(float(value))
    if isinstance(value, (tuple, list)) and len(value) <= 4:
        text = "(" + ", ".join(_show(v) for v in value) + ("," if len(value) == 1 else "") + ")"
    else:
        text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def check_bounds(name: str, bounds, unit: str, admissible=None) -> tuple[float, float]:
    """Validate one design interval: a pair (lo, hi) with 0 < lo < hi, both finite.

    Parameters
    ----------
    name : str
        What is bounded, for messages (e.g. ``"damping"``).
    bounds : pair of float
        (lo, hi) in ``unit``.
    unit : str
        Unit of the bounds, for messages (e.g. ``"Ns/m"``).
    admissible : (float, float), optional
        The physical range both ends must lie in (e.g.
        ``suspopt.vehicle.QUARTER_CAR_RANGES[name]``), checked by
        :func:`suspopt.vehicle.check_range`.

    Returns
    -------
    (float, float)
        (lo, hi) as Python floats.

    Raises
    ------
    SuspoptError
        Not a pair of numbers, not finite, lo <= 0 or lo >= hi.
    """
    if isinstance(bounds, (str, bytes)):
        raise SuspoptError(f"bounds for {name} = {_show(bounds)} must be a pair (lo, hi) "
                           f"[{unit}]")
    try:
        lo, hi = (float(b) for b in bounds)
    except (TypeError, ValueError):
        raise SuspoptError(f"bounds for {name} = {_show(bounds)} must be a pair (lo, hi) "
                           f"[{unit}]") from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise SuspoptError(f"bounds for {name} = ({lo!r}, {hi!r}) must be finite [{unit}]")
    if lo <= 0:
        raise SuspoptError(f"bounds for {name} = ({lo!r}, {hi!r}): the lower bound must be > 0 "
                           f"[{unit}]")
    if not lo < hi:
        raise SuspoptError(f"bounds for {name} = ({lo!r}, {hi!r}): lo must be < hi [{unit}]")
    if admissible is not None:
        check_range(f"bounds for {name}: lo", lo, *admissible, unit)
        check_range(f"bounds for {name}: hi", hi, *admissible, unit)
    return lo, hi


def check_design_box(bounds) -> dict[str, tuple[float, float]]:
    """Validate a design box: a non-empty mapping QuarterCar field -> (lo, hi) [SI].

    Each interval is checked by :func:`check_bounds` in its field's unit
    (:data:`suspopt.units.QUARTER_CAR_UNITS`) and against the field's physical
    range (:data:`suspopt.vehicle.QUARTER_CAR_RANGES`).

    Returns
    -------
    dict
        field -> (lo, hi), in the QuarterCar's field order.

    Raises
    ------
    SuspoptError
        Not a non-empty mapping, a name that is not a QuarterCar field, or a bad interval.
    """
    fields = tuple(QUARTER_CAR_UNITS)
    if not isinstance(bounds, Mapping) or not bounds:
        raise SuspoptError(f"bounds = {_show(bounds)} must be a non-empty dict field -> "
                           f"(lo, hi); fields: {', '.join(fields)}")
    unknown = [f for f in bounds if f not in QUARTER_CAR_UNITS]
    if unknown:
        raise SuspoptError(f"unknown field(s) in bounds: {', '.join(map(repr, unknown))}; "
                           f"allowed: {', '.join(fields)}")
    return {f: check_bounds(f, bounds[f], QUARTER_CAR_UNITS[f], QUARTER_CAR_RANGES[f])
            for f in fields if f in bounds}


def check_count(name: str, value, minimum: int = 1, maximum: int | None = None) -> int:
    """Validate a count (points, nodes, iterations): a whole number within [minimum, maximum].

    Integers (Python or numpy) and floats with a whole value are accepted;
    strings, booleans, fractions and non-finite values are not.

    Returns
    -------
    int
    """
    allowed = f"a whole number >= {minimum}" + ("" if maximum is None else f" and <= {maximum}")
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise SuspoptError(f"{name} = {_show(value)} is not allowed; it must be {allowed}")
    if isinstance(value, numbers.Integral):
        count = int(value)
    else:
        v = float(value)
        if not (math.isfinite(v) and v == math.floor(v)):
            raise SuspoptError(f"{name} = {v!r} is not allowed; it must be {allowed}")
        count = int(v)
    if count < minimum or (maximum is not None and count > maximum):
        raise SuspoptError(f"{name} = {count} is not allowed; it must be {allowed}")
    return count


def check_tolerance(name: str, value, maximum: float = 1.0) -> float:
    """Validate a relative tolerance: a finite real with 0 < value < maximum [-].

    Returns
    -------
    float
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise SuspoptError(f"{name} = {_show(value)} is not allowed; it must be a number "
                           f"with 0 < {name} < {maximum:g}")
    v = float(value)
    if not (math.isfinite(v) and 0.0 < v < maximum):
        raise SuspoptError(f"{name} = {v!r} is not allowed; it must be a finite number with "
                           f"0 < {name} < {maximum:g}")
    return v

