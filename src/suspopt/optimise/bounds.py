"""Design bounds and optimiser settings: one validator each.

The optimisers (:mod:`suspopt.optimise.damping`, :mod:`suspopt.optimise.pareto`, the
co-design in :mod:`suspopt.trips`) search boxes of QuarterCar fields (any other model's:
:func:`suspopt.optimise.design.check_model_box`, from its declared fields), minimise
named outputs under limits on others and take counts (scan nodes, front points,
iterations) and tolerances.  Each of these inputs is validated here, once, with
messages that name the field, the value given and what is allowed (no numpy reprs).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping, Sequence

from ..errors import SuspoptError, check_positive
from ..models.vehicle import QUARTER_CAR_RANGES, check_range
from ..units import QUARTER_CAR_UNITS

__all__ = ["check_pair", "check_bounds", "check_design_box", "check_count", "check_tolerance",
           "check_objectives", "check_constraints"]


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
        ``suspopt.models.vehicle.QUARTER_CAR_RANGES[name]``), checked by
        :func:`suspopt.models.vehicle.check_range`.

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
    range (:data:`suspopt.models.vehicle.QUARTER_CAR_RANGES`).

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



def _check_names(names, what: str, units: Mapping[str, str], check_output, shown=None) -> None:
    """Refuse output names ``check_output`` refuses: unknown ones together (listing
    ``units``' names), a known one the model lacks (e.g. a seat's) with its reason."""
    bad = []
    for n, label in zip(names, names if shown is None else shown, strict=True):
        try:
            check_output(n)
        except (SuspoptError, TypeError) as exc:
            if isinstance(n, str) and n in units:
                raise SuspoptError(f"{what} {label!r}: {exc}") from None
            bad.append(label)
    if bad:
        raise SuspoptError(f"unknown {what} {', '.join(map(repr, bad))}; allowed: "
                           f"{', '.join(units)}")


def check_objectives(objectives, check_output, units: Mapping[str, str]) -> tuple[str, str]:
    """Validate the two objectives of a front: two different output names.

    Parameters
    ----------
    objectives : pair of str
    check_output : callable
        name -> name, raising SuspoptError for a name the model does not have.
    units : mapping
        The model's outputs -> unit (the names listed as allowed).
    """
    if isinstance(objectives, str) or not isinstance(objectives, Sequence):
        raise SuspoptError(f"objectives = {objectives!r} must be a pair of output names")
    _check_names(objectives, "objective(s)", units, check_output)
    if len(objectives) != 2 or objectives[0] == objectives[1]:
        raise SuspoptError(f"objectives = {tuple(objectives)!r}: a front needs two different "
                           "outputs")
    return tuple(objectives)


def check_constraints(constraints, objectives, check_output,
                      units: Mapping[str, str]) -> dict[str, float]:
    """Validate upper limits on rms outputs: a mapping ``output`` or ``output_rms`` -> limit.

    Each name through ``check_output`` (as :func:`check_objectives`), not an
    objective, one limit per output, each limit > 0 in the output's unit.

    Returns
    -------
    dict
        output -> limit (float).
    """
    if constraints is not None and not isinstance(constraints, Mapping):
        raise SuspoptError(f"constraints = {constraints!r} must be a dict output_rms -> limit")
    cons: dict[str, float] = {}
    given: dict[str, str] = {}
    for name, limit in dict(constraints or {}).items():
        out = name[:-4] if isinstance(name, str) and name.endswith("_rms") else name
        allowed = {f"{o}_rms": u for o, u in units.items()}
        _check_names([out], "constrained output", allowed if out not in units else units,
                     check_output, shown=[name])
        if out in objectives:
            raise SuspoptError(f"constraint on {name!r} is an objective; constrain other outputs")
        if out in cons:
            raise SuspoptError(f"constraint on {out}_rms given twice (as {given[out]!r} and "
                               f"{name!r}); give one limit per output")
        check_positive(f"constraint {name}", limit, f" [{units[out]}]")
        cons[out], given[out] = float(limit), name
    return cons


def check_pair(name: str, bounds, unit: str) -> tuple[float, float]:
    """A pair (lo, hi) of finite numbers with lo < hi (any sign) [``unit``]: the interval of
    a field that may be negative (a seat position) or of any model's field, whose physical
    range is checked by the caller."""
    try:
        if isinstance(bounds, (str, bytes)):
            raise TypeError
        lo, hi = (float(b) for b in bounds)
    except (TypeError, ValueError):
        raise SuspoptError(f"bounds for {name} = {_show(bounds)} must be a pair (lo, hi) "
                           f"[{unit}]") from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise SuspoptError(f"bounds for {name} = ({lo!r}, {hi!r}) must be finite [{unit}]")
    if not lo < hi:
        raise SuspoptError(f"bounds for {name} = ({lo!r}, {hi!r}): lo must be < hi [{unit}]")
    return lo, hi
