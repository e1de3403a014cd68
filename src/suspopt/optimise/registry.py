"""Implementations by model class: how the optimisers dispatch without type switches.

An optimiser is written once; the part that depends on the model (its mean-square
kernel, its validation, its default box) is looked up here by the model's class,
most specific class first along the method resolution order, so a model with a
registered fast path (the quarter car's and half car's closed forms) takes it and
every other :class:`~suspopt.models.linear.LinearModel` takes the generic path.
Implementations register themselves where they are defined (the optimise package
imports every such module, so the registry is complete once it is imported).
"""

from __future__ import annotations

from collections.abc import Callable

from ..errors import SuspoptError, describe

__all__ = ["ModelRegistry"]


class ModelRegistry:
    """A mapping model class -> implementation, looked up along the model's MRO.

    Parameters
    ----------
    what : str
        What is looked up, for messages (e.g. ``"optimal_damping"``).
    """

    def __init__(self, what: str):
        self.what = what
        self._impl: dict[type, Callable] = {}

    def register(self, cls: type, impl: Callable | None = None):
        """Register ``impl`` for ``cls`` (usable as a decorator: ``@reg.register(Cls)``)."""
        if impl is None:
            return lambda f: self.register(cls, f)
        self._impl[cls] = impl
        return impl

    def __call__(self, model) -> Callable:
        """The implementation for ``model``'s class; SuspoptError if there is none."""
        for cls in type(model).__mro__:
            if cls in self._impl:
                return self._impl[cls]
        names = ", ".join(c.__name__ for c in self._impl)
        raise SuspoptError(f"{self.what}: model = {describe(model)} is not a model it knows; "
                           f"give one of {names} (or an so.LinearModel)")
