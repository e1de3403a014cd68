"""Which code computes a model's spectra: a registry of fast paths keyed by model class.

Every spectral entry point (:mod:`suspopt.spectra.response`: ``so.mean_square``,
``so.rms``, ``so.response_psd``, ``so.frequency_response``, ``so.seat_exposure``,
``so.modes``, ``so.state_space``) takes any model and asks this registry for the
implementation registered for the model's class (the first class of its method
resolution order that has one; issue 17, "models as plug-ins").  A class whose model
module registered exact transfer polynomials with input delays
(:func:`suspopt.models.closed_forms.register_polynomials`: the half car's) gets the
entry points of :mod:`suspopt.spectra.polynomial` (:func:`register_polynomial_path`); the
quarter car's closed forms are registered in :mod:`suspopt.spectra.kernel`; every
:class:`~suspopt.models.linear.LinearModel` has the generic modal path
(:mod:`suspopt.spectra.modal`).  No entry point switches on a model's type.

``sweep_kernel`` builds the block kernel of a sweep (:mod:`suspopt.spectra.sweep_kernel`:
the contract and every LinearModel's modal kernel; the moment form with the delays of
every class with delayed polynomials in :mod:`suspopt.spectra.delay_moments`), and
``sweep_plan`` the validated plan of ``so.sweep`` (registered by :mod:`suspopt.sweeps`:
the quarter car's folded plan in :mod:`suspopt.sweeps.blocks`, every LinearModel's in
:mod:`suspopt.sweeps.linear`; :mod:`suspopt.sweeps.grid` asks for it).

The registry also answers which outputs a model has and their units (the key
``output_units``), from which the weighting rules follow: an ISO 2631-1 weighting
applies to translational accelerations [m/s^2] only (ISO 2631-1:1997, sec. 6.4).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

from ..errors import SuspoptError
from ..metrics.iso2631 import WEIGHTINGS
from ..models.closed_forms import class_polynomials, polynomial_classes

__all__ = ["register_fast_path", "register_polynomial_path", "entry_point", "has_entry_point",
           "output_units", "weightable_outputs", "weighting_per_output", "normalise_weighting",
           "check_weighting_name", "ENTRY_POINTS"]

#: The names a model class may register (each a callable; see the module docstring).
#: Besides the entry points: ``default_rule(model, speed)``, the quadrature rule
#: ``mean_square`` takes when none is given (for the designs of ``model``, the slowest of
#: ``speed``); and ``mean_squares_kernel(model, road, speed, omega, weights, outputs,
#: weightings)``, a pure-jax, differentiable tuple of E[y^2] per output (``weightings``
#: one ISO 2631-1 name or None per output, static), which the optimisers differentiate
#: (a model without it is differentiated through the generic modal form); and
#: ``sweep_plan(model, road, speed, output, weighting, grid, chunk_size, speed_kmh,
#: **axes)``, the plan of ``so.sweep`` (the interface of
#: :class:`~suspopt.sweeps.blocks.SweepPlan`).
ENTRY_POINTS = ("mean_square", "response_psd", "frequency_response", "seat_exposure",
                "modes", "state_space", "output_units", "sweep_kernel", "default_rule",
                "mean_squares_kernel", "sweep_plan")

_PATHS: dict[type, dict[str, Callable]] = {}
#: The entry points of every class with delayed polynomials (:func:`register_polynomial_path`).
_POLYNOMIAL_PATH: dict[str, Callable] = {}


def register_fast_path(model_class: type, **entry_points: Callable) -> None:
    """Register ``entry_points`` (name -> callable, names of :data:`ENTRY_POINTS`) for
    ``model_class`` and its subclasses; a later registration of a name replaces it."""
    unknown = sorted(set(entry_points) - set(ENTRY_POINTS))
    if unknown:
        raise SuspoptError(f"register_fast_path: {unknown[0]!r} is not an entry point; "
                           f"allowed: {', '.join(ENTRY_POINTS)}")
    _PATHS.setdefault(model_class, {}).update(entry_points)


def register_polynomial_path(**entry_points: Callable) -> None:
    """Register ``entry_points`` (names of :data:`ENTRY_POINTS`) for every model class with
    exact transfer polynomials (:func:`suspopt.models.closed_forms.register_polynomials`):
    :mod:`suspopt.spectra.polynomial` registers its own."""
    unknown = sorted(set(entry_points) - set(ENTRY_POINTS))
    if unknown:
        raise SuspoptError(f"register_polynomial_path: {unknown[0]!r} is not an entry point; "
                           f"allowed: {', '.join(ENTRY_POINTS)}")
    _POLYNOMIAL_PATH.update(entry_points)


def _lookup(model, name: str) -> Callable | None:
    """A class's own registration first, then its polynomials' path, along the MRO."""
    for cls in type(model).__mro__:
        fn = _PATHS.get(cls, {}).get(name)
        if fn is None and class_polynomials(cls) is not None:
            fn = _POLYNOMIAL_PATH.get(name)
        if fn is not None:
            return fn
    return None


def has_entry_point(model, name: str) -> bool:
    """Whether some class of ``model`` registered ``name``."""
    return _lookup(model, name) is not None


def entry_point(model, name: str, argument: str = "model") -> Callable:
    """The callable registered as ``name`` for ``model``'s class, else SuspoptError naming
    the type and the model classes that have ``name``."""
    fn = _lookup(model, name)
    if fn is None:
        have = sorted({c.__name__ for c, d in _PATHS.items() if name in d}
                      | ({c.__name__ for c in polynomial_classes()}
                         if name in _POLYNOMIAL_PATH else set()))
        raise SuspoptError(f"{argument} = {type(model).__name__} has no {name}; a model of "
                           f"{', '.join(have) or 'no class'} (so.LinearModel for your own) "
                           "is required")
    return fn


def output_units(model) -> dict[str, str]:
    """Output name -> unit of ``model`` (its registered ``output_units``)."""
    return dict(entry_point(model, "output_units")(model))


def weightable_outputs(model) -> tuple[str, ...]:
    """The outputs a weighting may apply to: translational accelerations [m/s^2]."""
    return tuple(n for n, u in output_units(model).items() if u == "m/s^2")


def check_weighting_name(field: str, w) -> None:
    """SuspoptError unless ``w`` is None or an ISO 2631-1 weighting name."""
    if w is not None and (not isinstance(w, str) or w not in WEIGHTINGS):
        raise SuspoptError(f"{field} = {w!r} is not known; allowed: None, "
                           f"{', '.join(WEIGHTINGS)}")


def weighting_per_output(weighting, outputs, units: Mapping[str, str]) -> tuple:
    """One ISO 2631-1 weighting name or None per output of ``outputs``.

    ``weighting`` is None, one name (applied to every output of ``outputs`` whose unit
    in ``units`` is m/s^2) or a mapping output -> name (outputs not asked for are
    ignored; an unknown or non-acceleration output, or an unknown weighting, is a
    SuspoptError).
    """
    accel = tuple(n for n, u in units.items() if u == "m/s^2")
    if weighting is None or isinstance(weighting, str):
        check_weighting_name("weighting", weighting)
        return tuple(weighting if o in accel else None for o in outputs)
    if not isinstance(weighting, Mapping):
        raise SuspoptError(f"weighting = {weighting!r} must be None, a weighting name or a "
                           "mapping output -> name")
    for o, w in weighting.items():
        if o not in units:
            raise SuspoptError(f"weighting names output {o!r}, which is not known; allowed: "
                               f"{', '.join(units)}")
        if o not in accel:
            raise SuspoptError(f"weighting names output {o!r}; a weighting applies to "
                               f"accelerations only: {', '.join(accel)}")
        check_weighting_name(f"weighting[{o!r}]", w)
    return tuple(weighting.get(o) for o in outputs)


def normalise_weighting(weighting, outputs, model) -> tuple:
    """:func:`weighting_per_output` with the units of ``model``'s outputs."""
    return weighting_per_output(weighting, outputs, output_units(model))
