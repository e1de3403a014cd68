"""Optimal damping of a half car: the exact 1-D minimiser of one output over one damper.

:func:`suspopt.optimal_damping` of a :class:`~suspopt.models.half_car.HalfCar`
comes here.  One damper (``field``: ``front_damping``, ``rear_damping`` or a
compliant seat's ``seat_damping``; :data:`~suspopt.optimise.half_car_design.DAMPING_FIELDS`)
is varied, every other field stays as given (fields may be arrays: a batch of
independent 1-D problems, with ``speed`` and the road broadcasting), and the
mean square of one output (Eq. 26 with the wheelbase delay) is minimised by
the method of every model (:func:`suspopt.optimise.design.minimise_field` on
:class:`~suspopt.optimise.half_car_design.HalfCarDesign`:
:func:`suspopt.optimise.damping.bracketed_minimum`'s bracketing scan, bound checks
and safeguarded Newton iteration on f'(d) = 0).  f and f' are exact (forward-mode
JAX through the closed-form coefficients and the quadrature,
:func:`~suspopt.optimise.half_car_design.half_car_ms_jvp`); f'' only steers the
Newton step and is the central difference of the exact f' over +-1e-4 relative
in d (its error moves no optimum: the iteration stops on f' = 0 within the
bracket, to the relative step ``xtol``).

At dynamic index 1 without a seat the front damper's optimum for
``front_body_accel`` (``front_tyre_force``, ``front_travel``) is the quarter
car's for ``sprung_accel`` (``tyre_force``, ``travel``) of
``Vehicle.corner("front")`` (tests/test_half_car_pareto.py).
"""

from __future__ import annotations

import numpy as np

from .._jax import x64
from ..budget import check_memory
from ..errors import SuspoptError
from ..models.half_car import HALF_CAR_UNITS, HalfCar, check_half_car
from ..spectra.kernel import batch_shape, check_road, check_speed
from ..spectra.polynomial import polynomial_rule as half_car_rule
from .bounds import check_bounds, check_count, check_tolerance
from .damping import OPTIMAL_DAMPING, REPORT_DAMPING_BOUNDS, DampingResult
from .design import FD_STEP, minimise_field
from .half_car_design import (
    DAMPING_FIELDS,
    HalfCarDesign,
    check_half_car_objective,
    weighting_of,
)

__all__ = ["half_car_optimal_damping", "RELATIVE_STEP"]

#: Relative step of the central difference of f' that gives f'' (the Newton step only).
RELATIVE_STEP = FD_STEP
#: Bytes per design and quadrature node of one evaluation (three dampings, value and
#: derivative of the coefficients and of the sums).
_BYTES_PER_NODE = 3 * 12 * 8


def _check_field(hc, field) -> str:
    if not isinstance(field, str) or field not in DAMPING_FIELDS:
        raise SuspoptError(f"field = {field!r} is not a damper of the half car; allowed: "
                           f"{', '.join(DAMPING_FIELDS)}")
    if field == "seat_damping" and hc.seat_kind != "compliant":
        raise SuspoptError(f"field = 'seat_damping' needs a compliant seat (seat_stiffness "
                           f"given); this HalfCar's seat is {hc.seat_kind}")
    return field


def _check_interval(hc, field, bounds) -> tuple[float, float]:
    """(lo, hi) [Ns/m], 0 < lo < hi, both admissible for ``field`` (the HalfCar checks it)."""
    lo, hi = check_bounds(field, bounds, HALF_CAR_UNITS[field])
    try:
        for value in (lo, hi):
            hc.replace(**{field: value})
    except SuspoptError as exc:
        raise SuspoptError(f"bounds for {field} = ({lo!r}, {hi!r}): {exc}") from None
    return lo, hi


@OPTIMAL_DAMPING.register(HalfCar)
@x64
def half_car_optimal_damping(hc, road, speed, objective=None, bounds=None,
                             weighting=None, grid=None, *, n_scan: int = 17,
                             xtol: float = 1e-9, maxiter: int = 100,
                             field: str | None = None) -> DampingResult:
    """The damping ``field`` of a HalfCar that minimises the rms of one output.

    Arguments and result as :func:`suspopt.optimal_damping` (module docstring
    for the method).  ``objective`` None is the body acceleration over the
    damper's axle (``seat_accel_z`` for ``seat_damping``); ``weighting`` one
    ISO 2631-1 name (applied if the objective is an m/s^2 output) or a mapping
    output -> name; ``grid`` None the half car's default rule
    (:func:`~suspopt.spectra.half_car.half_car_grid`); ``bounds`` None the report's
    1000-9000 Ns/m; ``field`` None "front_damping".  ``speed`` [m/s] is required
    (the wheelbase delay).

    Raises
    ------
    SuspoptError
        An unknown field or objective, a seat output or seat damper the car
        lacks, bad bounds, speed, road, counts or tolerance, or a mean square
        that is not finite.
    """
    check_half_car(hc)
    field = _check_field(hc, "front_damping" if field is None else field)
    bounds = REPORT_DAMPING_BOUNDS if bounds is None else bounds
    objective = check_half_car_objective(hc, DAMPING_FIELDS[field] if objective is None
                                         else objective)
    weighting_of(hc, weighting, (objective,))  # validates
    lo, hi = _check_interval(hc, field, bounds)
    if speed is None:
        raise SuspoptError("speed is None; a HalfCar's response depends on the speed: give "
                           "speed [m/s]")
    speed = check_speed(speed)
    check_road(road)
    n_scan = check_count("n_scan", n_scan, minimum=3)
    xtol = check_tolerance("xtol", xtol)
    maxiter = check_count("maxiter", maxiter, minimum=1)
    base = hc.replace(**{field: lo})
    shape = batch_shape(base, road, speed, "hc")
    size = int(np.prod(shape, dtype=int))
    grid = half_car_rule(hc, speed, grid)
    check_memory(8.0 * size * n_scan + _BYTES_PER_NODE * size * grid.size,
                 f"optimal_damping of {size} design(s) with n_scan = {n_scan}",
                 "use fewer scan nodes (the default 17 brackets the optimum) or fewer designs "
                 "per call")
    design = HalfCarDesign(base, road, speed, grid, weighting, shape)
    return minimise_field(design, field, objective, (lo, hi), shape, speed, n_scan=n_scan,
                          xtol=xtol, maxiter=maxiter, weighting=weighting,
                          unit=HALF_CAR_UNITS[field])
