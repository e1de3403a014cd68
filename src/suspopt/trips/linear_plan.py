"""What a speed plan of any :class:`~suspopt.models.linear.LinearModel` measures: its PlanSpec.

* **Exposure**: the model's exposure axes, axis -> (output, weighting, k); A(8) is the
  highest k A_axis(8) (EU 2002/44/EC Annex B; ISO 2631-1 7.2), each axis a daily limit;
  with a VDV limit each axis's eVDV (1.4 k a_w per segment; ISO 2631-1 6.3.2).
  ``segment_rms_limit`` caps every axis's k a_w on every segment.
* **Tyre force**: the outputs named ``tyre_force`` or ``<wheel>_tyre_force`` (the
  package's one name for the concept), each as a ratio to its static value under gravity
  (:func:`static_loads`); ``tyre_force_ratio_limit`` caps the largest.
* **Travel**: the outputs named ``travel`` or ``<wheel>_travel``; ``travel_rms_limit``
  caps the largest.

A plan's per-wheel breakdown labels each output by the wheel or axle it names
(``front_tyre_force`` -> ``front``: :func:`wheel_label`).  A limit whose outputs the model
lacks is refused with a SuspoptError naming it (:func:`~.decomposition.optimise_spec`).
What a model states beyond its exposure axes (its name in a plan's dict, the exposure
point, axes always reported, a codesign's fields and default box) is its
:meth:`~suspopt.models.linear.LinearModel.plan_facts`; e.g. the half car measures at the
seat (z Wk, x Wd with k_x = 1.4: EU 2002/44/EC Annex B), or without a seat at the body
above the front axle (x reported as 0), and designs its axles' springs and dampers
(:mod:`suspopt.models.half_car_dynamics`).

Mean squares on the fixed rules of :mod:`.rule_response` from the model's exact transfer
polynomials where it states them (the half car's), else its residue form (each kind's rule
the model's default rule at its lowest speed); the certificate's
``default_rule_relative_difference`` compares them with ``so.mean_square`` on its own
default rule at the plan's speeds; speeds from 1 m/s to each segment's speed limit.  A
two-track model (wheels on the "left" and "right" tracks, e.g. the full car) plans with each road's
coherence between the tracks: a number or "isotropic" (rigorous cell bounds,
:mod:`.rule_response`), a callable coherence is refused.
"""

from __future__ import annotations

import numpy as np

from .._jax import x64
from ..errors import SuspoptError
from ..models.linear import LinearModel
from ..models.vehicle import GRAVITY
from ..spectra.response import mean_square
from .plan import PlanSpec, register_plan_spec
from .rule_response import Channel, model_response

__all__ = ["linear_model_spec", "static_loads", "tyre_outputs", "travel_outputs",
           "wheel_label", "LINEAR_MIN_SPEED"]

#: Lowest speed a plan of a LinearModel considers [m/s] (as the half car's).
LINEAR_MIN_SPEED = 1.0


def tyre_outputs(names) -> list[str]:
    """The outputs that are tyre forces: ``tyre_force`` or ``*_tyre_force``."""
    return [n for n in names if n == "tyre_force" or n.endswith("_tyre_force")]


def travel_outputs(names) -> list[str]:
    """The outputs that are suspension travels: ``travel`` or ``*_travel``."""
    return [n for n in names if n == "travel" or n.endswith("_travel")]


@x64
def static_loads(model: LinearModel, outputs) -> np.ndarray:
    """The static value of each output under gravity [unit] (its magnitude: a tyre's
    static wheel load [N]).

    A unit lift of the road under every wheel moves the model rigidly, u = K^-1 K_r 1 (the
    coordinates' displacement in a unit vertical translation); gravity is the force
    -g M u, so the static deflection is q_s = -g K^-1 M u and each output's static value
    C_d q_s (road at rest; Meirovitch, *Fundamentals of Vibrations*, 2001, sec. 7.2).  Two
    linear solves of the one design's :meth:`~suspopt.models.linear.LinearModel.second_order`
    (numpy), none per frequency.
    """
    so2 = model.second_order()
    k = np.asarray(so2.stiffness, dtype=np.float64)
    try:
        u = np.linalg.solve(k, np.asarray(so2.road_stiffness, dtype=np.float64).sum(axis=-1))
        q_s = -GRAVITY * np.linalg.solve(k, np.asarray(so2.mass, dtype=np.float64) @ u)
    except np.linalg.LinAlgError:
        raise SuspoptError(f"{model.name}: the stiffness matrix is singular (a free body): "
                           "no static wheel loads for a tyre-force ratio") from None
    rows = np.array([np.asarray(so2.outputs[o].rows(k.shape[0], len(model.wheels), host=True)[0])
                     for o in outputs]).reshape(len(outputs), k.shape[0])
    return np.abs(rows @ q_s)


#: (road, speed) pairs whose exposure-axis mean squares a plan's reference remembers.
_REFERENCE_MEMO = 64


def _reference(model: LinearModel):
    """``reference(road, v, channel)``: the channel's mean square on the model's default
    rule.  The exposure axes' channels of one (road, speed) come from one evaluation (the
    rule, the poles and the modal sums are the outputs' common part; each output's value
    is its own), remembered (the last :data:`_REFERENCE_MEMO`) for the other axes."""
    axes = {(out, w) for out, w, _k in model.exposure.values()}
    outputs = tuple(dict.fromkeys(out for out, _w in sorted(axes)))
    together = len(outputs) == len(axes) > 1        # one weighting per output
    memo = {}

    def reference(road, v, channel):
        key = (channel.output, channel.weighting)
        if not together or key not in axes:
            return channel.factor * float(mean_square(model, road, v, channel.output,
                                                      weighting=channel.weighting))
        at = (id(road), float(v))
        if at not in memo:
            if len(memo) >= _REFERENCE_MEMO:
                memo.pop(next(iter(memo)))              # the oldest (road, speed)
            memo[at] = (road, mean_square(model, road, float(v), outputs, weighting={
                out: w for out, w in axes if w is not None}))
        return channel.factor * float(memo[at][1][channel.output])
    return reference


def wheel_label(name: str, concept: str) -> str:
    """The wheel or axle an output of ``concept`` names: ``front_tyre_force`` -> ``front``
    (the output's own name where it names none: ``tyre_force``)."""
    suffix = f"_{concept}"
    return name[:-len(suffix)] if name.endswith(suffix) else name


def linear_model_spec(model: LinearModel) -> PlanSpec:
    """The :class:`~.plan.PlanSpec` of one design of a LinearModel (module notes), with what
    the model states about its plans (:meth:`~suspopt.models.linear.LinearModel.plan_facts`:
    its name in a plan's dict and in messages, the exposure point, the axes always reported,
    its codesign's fields and default box)."""
    if model.shape != ():
        raise SuspoptError(f"a speed plan needs one design of {model.name}; got a batch of "
                           f"shape {model.shape}")
    if not model.exposure:
        raise SuspoptError(f"{model.name} has no exposure axes; give exposure={{'z': "
                           "(output, 'Wk', 1.0)}} (ISO 2631-1 axis -> output, weighting, k)")
    facts = model.plan_facts()
    dose = {axis: Channel(out, weighting, k ** 2)
            for axis, (out, weighting, k) in model.exposure.items()}
    names = model.output_names
    tyres = tyre_outputs(names)
    loads = static_loads(model, tyres) if tyres else np.zeros(0)
    tyres = [t for t, f in zip(tyres, loads, strict=True) if np.isfinite(f) and f > 0]
    loads = [f for f in loads if np.isfinite(f) and f > 0]
    travels = travel_outputs(names)
    limit_channels = {f"{t}_ratio": Channel(t, None, 1.0 / f ** 2)
                      for t, f in zip(tyres, loads, strict=True)}
    limit_channels |= {t: Channel(t, None, 1.0) for t in travels}
    box = facts.design_box
    return PlanSpec(
        dose=dose, limit_channels=limit_channels,
        groups={"segment_rms_limit": tuple(f"axis_{a}" for a in dose),
                "tyre_force_ratio_limit": tuple(f"{t}_ratio" for t in tyres),
                "travel_rms_limit": tuple(travels)},
        breakdown={"tyre": {wheel_label(t, "tyre_force"): f"{t}_ratio" for t in tyres},
                   "travel": {wheel_label(t, "travel"): t for t in travels}},
        response=lambda roads, v_lo, channels: model_response(model, roads, v_lo, channels),
        min_speed=LINEAR_MIN_SPEED, who=facts.who or f"the {model.name}",
        model=facts.label or model.name, reported_axes=tuple(facts.reported_axes),
        exposure_point=facts.exposure_point, method_axes=facts.method_axes,
        reference=_reference(model),
        design_fields=tuple(model.fields if facts.design_fields is None
                            else facts.design_fields),
        default_box=None if box is None else lambda: dict(box),
        check_design=lambda field, label, value: model.fields[field].check(label, value),
        power_law_exact=len({(w.position, w.track) for w in model.wheels}) == 1)


register_plan_spec(LinearModel, linear_model_spec)
