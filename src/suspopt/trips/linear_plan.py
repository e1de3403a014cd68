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

A limit whose outputs the model lacks is refused with a SuspoptError naming it
(:func:`~.decomposition.optimise_spec`).  Mean squares on the fixed rules of
:mod:`.rule_response` from the model's residue form (each kind's rule the model's default
rule at its lowest speed); the certificate's ``default_rule_relative_difference``
compares them with ``so.mean_square`` on its own default rule at the plan's speeds;
speeds from 1 m/s (as the half car's) to each segment's speed limit.  A two-track model
(wheels on the "left" and "right" tracks, e.g. the full car) plans with each road's
coherence between the tracks: a number or "isotropic" (rigorous cell bounds,
:mod:`.rule_response`), a callable coherence is refused.
"""

from __future__ import annotations

import numpy as np

from .._jax import x64
from ..errors import SuspoptError
from ..models.linear import LinearModel
from ..models.vehicle import GRAVITY
from ..spectra.engine import mean_square
from .plan import PlanSpec, register_plan_spec
from .rule_response import Channel, model_response

__all__ = ["linear_model_spec", "static_loads", "tyre_outputs", "travel_outputs",
           "LINEAR_MIN_SPEED"]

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
    linear solves per design, none per frequency.
    """
    m = model.matrices()
    k = np.asarray(m.stiffness)
    try:
        u = np.linalg.solve(k, np.asarray(m.road_stiffness).sum(axis=-1))
        q_s = -GRAVITY * np.linalg.solve(k, np.asarray(m.mass) @ u)
    except np.linalg.LinAlgError:
        raise SuspoptError(f"{model.name}: the stiffness matrix is singular (a free body): "
                           "no static wheel loads for a tyre-force ratio") from None
    names = model.output_names
    rows = np.asarray(m.c_d)[[names.index(o) for o in outputs]]
    return np.abs(rows @ q_s)


def _reference(model: LinearModel):
    def reference(road, v, channel):
        return channel.factor * float(mean_square(model, road, v, channel.output,
                                                  weighting=channel.weighting))
    return reference


def _references(model: LinearModel):
    """(road, v, channels) -> each channel's factor times its mean square on the model's
    default rule, the channels' outputs in one call (each output once; one weighting)."""
    one = _reference(model)

    def references(road, v, channels):
        outputs = tuple(dict.fromkeys(ch.output for ch in channels))
        weighting = {ch.output: ch.weighting for ch in channels if ch.weighting is not None}
        if len(outputs) != len(channels) or len(outputs) == 1:
            return [one(road, v, ch) for ch in channels]
        ms = mean_square(model, road, v, outputs, weighting=weighting)
        return [ch.factor * float(ms[ch.output]) for ch in channels]
    return references


def linear_model_spec(model: LinearModel) -> PlanSpec:
    """The :class:`~.plan.PlanSpec` of one design of a LinearModel (module notes)."""
    if model.shape != ():
        raise SuspoptError(f"a speed plan needs one design of {model.name}; got a batch of "
                           f"shape {model.shape}")
    if not model.exposure:
        raise SuspoptError(f"{model.name} has no exposure axes; give exposure={{'z': "
                           "(output, 'Wk', 1.0)}} (ISO 2631-1 axis -> output, weighting, k)")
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
    return PlanSpec(
        dose=dose, limit_channels=limit_channels,
        groups={"segment_rms_limit": tuple(f"axis_{a}" for a in dose),
                "tyre_force_ratio_limit": tuple(f"{t}_ratio" for t in tyres),
                "travel_rms_limit": tuple(travels)},
        breakdown={"tyre": {t: f"{t}_ratio" for t in tyres}, "travel": {t: t for t in travels}},
        response=lambda roads, v_lo, channels: model_response(model, roads, v_lo, channels),
        min_speed=LINEAR_MIN_SPEED, who=f"the {model.name}", model=model.name,
        reference=_reference(model), references=_references(model),
        design_fields=tuple(model.fields),
        check_design=lambda field, label, value: model.fields[field].check(label, value),
        power_law_exact=len({(w.position, w.track) for w in model.wheels}) == 1)


register_plan_spec(LinearModel, linear_model_spec)
