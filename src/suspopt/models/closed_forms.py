"""A model's exact transfer polynomials with input delays: the hook :mod:`suspopt.spectra` reads.

A model whose responses are known in closed form states them here, once, for its class
(issue 17, "models as plug-ins"): every output y is driven by the road under each of
its W wheel inputs, the wheel i meeting the first wheel's road tau_i = x_i / v later
(x_i [m] its distance behind the first wheel), and::

    H_y(s) = sum_i N_y,i(s) e^{-s tau_i} / Delta(s)

with exact polynomial coefficients N_y,i and one characteristic polynomial Delta per
design (ascending powers of s).  :mod:`suspopt.spectra.polynomial` turns that into mean
squares, PSDs, seat exposures and refined rules for ANY model that registers
:class:`DelayedPolynomials` (:func:`register_polynomials`), so no spectral module is
written per model; :mod:`suspopt.spectra.registry` dispatches to it.  The half car
registers its own in :mod:`suspopt.models.half_car_modes`.

The fields other than ``coefficients``, ``lags`` and ``undamped_matrices`` are what the
spectral entry points report through the registry (``output_units``, ``modes``,
``state_space``) and the words of their messages.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping

from ..errors import SuspoptError

__all__ = ["DelayedPolynomials", "register_polynomials", "polynomials_of", "find_polynomials",
           "class_polynomials", "polynomial_classes"]


@dataclasses.dataclass(frozen=True)
class DelayedPolynomials:
    """A model class's exact transfer polynomials with input delays (module docstring).

    Attributes
    ----------
    coefficients : callable
        ``(model, outputs)`` -> one tuple ``(Delta, N_1, ..., N_W)`` per output of the
        tuple ``outputs`` (arrays of the batch shape + a trailing coefficient axis,
        ascending powers of s; numpy for concrete fields, jax under a trace; no
        validation).
    lags : callable
        ``model`` -> tuple of W distances x_i [m] of each wheel input behind the first
        (the first 0), each broadcasting with the batch (tau_i = x_i / v).
    undamped_matrices : callable
        ``model`` -> (M, K), numpy (batch + (n, n)): mass and stiffness of the
        undamped system (every damper at zero), whose natural frequencies must lie in
        the band (:mod:`suspopt.spectra.polynomial_resolution`).
    seat_axes : mapping
        ISO 2631-1 axis -> (output, weighting, k factor) of ``so.seat_exposure``.
    output_units : callable
        ``model`` -> {output name: unit} (the weighting rules follow from it).
    response, gain_squared : callable
        ``(model, f_hz, output, speed)`` -> H(j omega) (complex) and |H|^2 of the
        polynomials with the delays, batch + ``np.shape(f_hz)`` (``speed`` [m/s] shaped
        to broadcast with them).
    modes, state_space : callable, optional
        ``so.modes(model)`` and ``so.state_space(model, output)`` of the class.
    label : str
        The model in messages ("the half car").
    delay, lag_name : str
        The longest delay and its distance in messages ("wheelbase delay L / v",
        "wheelbase").
    rule_name : str
        The name of its default rule ("half-car default").
    designs : str
        Its designs in messages ("half-car designs").
    summary_fields : tuple of (str, str)
        (field, unit) named when a design's mode lies outside the band.
    outside_advice : str
        The end of that refusal: what the user may do (``{hi}``: the band's top [Hz]).
    damping_advice : str
        The end of the warning on an undamped resonance.
    rule_hint : str
        A call giving a finite rule.
    """

    coefficients: Callable
    lags: Callable
    undamped_matrices: Callable
    seat_axes: Mapping
    output_units: Callable
    response: Callable
    gain_squared: Callable
    modes: Callable | None = None
    state_space: Callable | None = None
    label: str = "the model"
    delay: str = "wheel delay"
    lag_name: str = "lag"
    rule_name: str = "delay default"
    designs: str = "designs"
    summary_fields: tuple = ()
    outside_advice: str = ("misses its peak (the rms would be underestimated); widen the "
                           "band, e.g. grid=delay_grid(speed, lag, 0.01, {hi:g})")
    damping_advice: str = "give its dampers > 0"
    rule_hint: str = "delay_grid(speed, lag, 0.1, 50)"


_HOOKS: dict[type, DelayedPolynomials] = {}


def register_polynomials(model_class: type, hooks: DelayedPolynomials) -> None:
    """Register ``hooks`` for ``model_class`` and its subclasses (its model module does, at
    import)."""
    if not isinstance(hooks, DelayedPolynomials):
        raise SuspoptError(f"register_polynomials needs a DelayedPolynomials, got {hooks!r}")
    _HOOKS[model_class] = hooks


def class_polynomials(model_class: type) -> DelayedPolynomials | None:
    """The hooks registered for exactly ``model_class`` (None: none)."""
    return _HOOKS.get(model_class)


def polynomial_classes() -> tuple[type, ...]:
    """The classes that registered polynomials."""
    return tuple(_HOOKS)


def find_polynomials(model) -> DelayedPolynomials | None:
    """The hooks of ``model``'s class (the first class of its method resolution order that
    registered some); None when it has none (the generic modal path is used)."""
    for cls in type(model).__mro__:
        hooks = _HOOKS.get(cls)
        if hooks is not None:
            return hooks
    return None


def polynomials_of(model, argument: str = "model") -> DelayedPolynomials:
    """The hooks of ``model``'s class (the first class of its method resolution order that
    registered some), else SuspoptError naming the type."""
    hooks = find_polynomials(model)
    if hooks is not None:
        return hooks
    have = ", ".join(sorted(c.__name__ for c in _HOOKS)) or "no class"
    raise SuspoptError(f"{argument} = {type(model).__name__} has no exact transfer polynomials "
                       f"with delays; a model of {have} is required")
