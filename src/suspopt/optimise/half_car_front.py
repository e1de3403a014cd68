"""The half car's Pareto-front subproblems: objectives and constraints by output name.

:func:`suspopt.optimise.pareto.pareto_front` traces a front of a
:class:`~suspopt.models.half_car.HalfCar` by the same method as a quarter car's
(:mod:`suspopt.optimise.front`: anchors, Pascoletti-Serafini subproblems, SLSQP
on exact JAX gradients, arc-length re-spacing); only the model's part
differs, and lives here:

* :func:`half_car_front_spec` validates the inputs: a box of HalfCar fields
  (``front_spring_stiffness``, ``rear_damping``, ``pitch_inertia``, seat
  fields, ...; :func:`~suspopt.optimise.bounds.check_half_car_box`), two objectives and
  constraints named by :data:`~suspopt.models.half_car.HALF_CAR_OUTPUTS` (a seat's
  need a seat), ``weighting`` one name or a mapping output -> name, a speed
  (the wheelbase delay L / v) and the rule (default
  :func:`~suspopt.spectra.half_car.half_car_grid` for the box's longest
  wheelbase).
* :class:`HalfCarFront` (the model's part of the one
  :class:`~suspopt.optimise.front.FrontProblem`) evaluates the rms of the objectives and
  constrained outputs and their Jacobian by forward-mode JAX
  (:func:`suspopt.optimise.half_car_design.half_car_ms_jvp`), and the outputs shown
  with every front (:func:`~suspopt.optimise.half_car_design.shown_outputs`) at its
  points only.

At dynamic index 1 without a seat the half car splits into the two
quarter-car corners (:mod:`suspopt.models.half_car`), so a front over the front
axle's spring and damper of ``front_body_accel`` against
``front_tyre_force`` is the quarter-car front of ``Vehicle.corner("front")``
(tests/test_half_car_pareto.py).
"""

from __future__ import annotations

import functools

import numpy as np

from .._jax import jnp, x64
from ..errors import SuspoptError
from ..models.half_car import (
    HALF_CAR_OUTPUTS,
    HALF_CAR_UNITS,
    HalfCar,
    check_half_car,
    check_half_car_output,
)
from ..spectra.kernel import check_road, check_speed
from ..spectra.polynomial import mean_square
from ..spectra.polynomial import polynomial_rule as half_car_rule
from .bounds import check_constraints, check_half_car_box, check_objectives
from .front import FRONT_MODELS, FrontSpec
from .half_car_design import (
    flat_designs,
    half_car_ms_jvp,
    shown_outputs,
    weighting_mapping,
    weighting_of,
)
from .reference_study import TASK2_DAMPING_BOUNDS, TASK2_STIFFNESS_FACTORS

__all__ = ["HalfCarFront", "half_car_front_spec", "default_half_car_box",
           "DEFAULT_HALF_CAR_OBJECTIVES"]

#: Most designs :meth:`HalfCarFront.rms_values` evaluates one by one.
_LOOP_DESIGNS = 256

#: Objectives of a half-car front when none are named: comfort and grip over the front axle.
DEFAULT_HALF_CAR_OBJECTIVES = ("front_body_accel", "front_tyre_force")


def default_half_car_box(hc: HalfCar, axle: str = "front") -> dict[str, tuple[float, float]]:
    """The study's box on one axle of ``hc``: its spring stiffness 0.5-2 x the car's and its
    damping 1000-9000 Ns/m (the report's Task 2 ranges, as
    :func:`~suspopt.optimise.reference_study.default_design_box` for a corner)."""
    c0 = float(getattr(hc, f"{axle}_spring_stiffness"))
    return {f"{axle}_spring_stiffness": (TASK2_STIFFNESS_FACTORS[0] * c0,
                                         TASK2_STIFFNESS_FACTORS[-1] * c0),
            f"{axle}_damping": TASK2_DAMPING_BOUNDS}


def half_car_front_spec(hc, road, speed, bounds, objectives, constraints, weighting,
                        grid) -> FrontSpec:
    """The validated :class:`~suspopt.optimise.front.FrontSpec` of a half-car front.

    ``bounds`` None is :func:`default_half_car_box` (front axle); ``objectives``
    None is :data:`DEFAULT_HALF_CAR_OBJECTIVES`.  Raises SuspoptError naming
    the field, output or value that is refused.
    """
    check_half_car(hc)
    if hc.shape != ():
        raise SuspoptError(f"pareto_front needs one base design; hc has batch shape {hc.shape} "
                           "(give the ranges as bounds instead)")
    if speed is None:
        raise SuspoptError("speed is None; a HalfCar's response depends on the speed (the rear "
                           "wheels follow the front ones L / v later): give speed [m/s]")
    if np.ndim(speed) != 0:
        raise SuspoptError(f"speed = {speed!r} must be one value [m/s] for a front")
    check_speed(speed)
    box = check_half_car_box(hc, default_half_car_box(hc) if bounds is None else bounds)

    check = functools.partial(check_half_car_output, hc)
    objectives = check_objectives(DEFAULT_HALF_CAR_OBJECTIVES if objectives is None
                                  else objectives, check, HALF_CAR_OUTPUTS)
    cons = check_constraints(constraints, objectives, check, HALF_CAR_OUTPUTS)
    weighting_of(hc, weighting, tuple(objectives) + tuple(cons))  # validates
    check_road(road)
    corners = flat_designs(hc, {f: np.array(lohi) for f, lohi in box.items()}) if set(
        box) & {"cog_to_front_axle", "cog_to_rear_axle"} else hc
    grid = half_car_rule(corners, speed, grid)
    return FrontSpec(hc, road, float(speed), box, objectives, cons, weighting, grid)


@FRONT_MODELS.register(HalfCar)
class HalfCarFront:
    """The HalfCar's part of a :class:`~suspopt.optimise.front.FrontProblem`.

    The outputs evaluated at every design are the objectives and the
    constrained outputs (no others: each output costs its share of the
    Jacobian); :meth:`extra_values` adds :func:`~suspopt.optimise.half_car_design.shown_outputs`
    at a front's points.  ``weighting`` applies as in :func:`suspopt.rms` of a
    HalfCar: one name to every m/s^2 output, or a mapping output -> name.
    """

    ALWAYS: tuple[str, ...] = ()
    spec = staticmethod(half_car_front_spec)

    @staticmethod
    def units(model=None):
        return HALF_CAR_UNITS, HALF_CAR_OUTPUTS

    def __init__(self, spec: FrontSpec):
        self.spec = spec
        self.qc, self.road, self.speed, self.grid = spec.qc, spec.road, spec.speed, spec.grid
        self._args = None
        self._weightings: dict[tuple, tuple] = {}

    def _kernel_args(self) -> tuple:
        if self._args is None:
            self._args = (self.qc, self.road, jnp.float64(self.speed),
                          jnp.asarray(self.grid.omega), jnp.asarray(self.grid.weights))
        return self._args

    def _weightings_of(self, outputs) -> tuple:
        outputs = tuple(outputs)
        if outputs not in self._weightings:
            self._weightings[outputs] = weighting_of(self.qc, self.spec.weighting, outputs)
        return self._weightings[outputs]

    def _mean_squares(self, designs: dict, outputs) -> dict:
        weighting = weighting_mapping(outputs, self._weightings_of(outputs))
        return mean_square(flat_designs(self.qc, designs), self.road, self.speed,
                           tuple(outputs), self.grid, weighting)

    @x64
    def rms_values(self, X, fields, outputs) -> np.ndarray:
        """rms of every output at designs X (m, n) [SI] -> (m, n_outputs).

        Design by design through the kernel of :meth:`rms_jacobian` (compiled once
        per problem; a few hundred designs take milliseconds each), the mean-square
        entry point for larger batches."""
        X = np.atleast_2d(X)
        if len(X) <= _LOOP_DESIGNS:
            return np.array([self.rms_jacobian(x, fields, outputs)[0] for x in X]).reshape(
                len(X), -1)
        ms = self._mean_squares({f: X[:, i] for i, f in enumerate(fields)}, outputs)
        return np.sqrt(np.stack([np.asarray(ms[o]) for o in outputs], axis=-1))

    @x64
    def rms_jacobian(self, x, fields, outputs) -> tuple[np.ndarray, np.ndarray]:
        """(rms (n_outputs,), d rms / d x (n_outputs, n) [per SI unit]) at one design x [SI]:
        d rms = d E[y^2] / (2 rms), the derivatives exact (forward-mode JAX)."""
        n = len(fields)
        ms, d = half_car_ms_jvp(jnp.asarray(x, dtype=jnp.float64), jnp.eye(n),
                                *self._kernel_args(), tuple(fields), tuple(outputs),
                                self._weightings_of(outputs))
        v = np.sqrt(np.asarray(ms))
        return v, np.asarray(d) / (2.0 * v[:, None])

    def model_fields(self) -> tuple[str, ...]:
        """The HalfCar's present fields (a seatless car's seat placeholders left out)."""
        fields = self.qc.present_fields()
        if self.qc.seat_kind == "none":
            fields = tuple(f for f in fields if not f.startswith("seat_"))
        return fields

    @x64
    def extra_values(self, X, fields, outputs) -> dict[str, np.ndarray]:
        """rms of the shown outputs not among ``outputs`` at designs X [SI]."""
        extra = tuple(o for o in shown_outputs(self.qc) if o not in outputs)
        if not extra or len(X) == 0:
            return {}
        ms = self._mean_squares({f: X[:, i] for i, f in enumerate(fields)}, extra)
        return {o: np.sqrt(np.atleast_1d(np.asarray(ms[o]))) for o in extra}

    @x64
    def design_values(self, designs, outputs) -> np.ndarray:
        """rms of every output at designs given by full columns field -> values [SI]."""
        ms = self._mean_squares(dict(designs), outputs)
        return np.sqrt(np.stack([np.atleast_1d(np.asarray(ms[o])) for o in outputs],
                                axis=-1))
