"""Implementations by model class: how the optimisers dispatch without type switches.

An optimiser is written once; the part that depends on the model (its mean-square
kernel, its validation, its default box) is looked up here by the model's class,
most specific class first along the method resolution order, so a model with a
registered fast path (the quarter car's and half car's closed forms) takes it and
every other :class:`~suspopt.models.linear.LinearModel` takes the generic path.
Implementations register themselves where they are defined; a registry names the
modules that register into it beyond its own (``providers``) and imports them on its
first look-up, so it is complete whenever it is used (and importing one optimiser does
not import the others).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable

from ..errors import SuspoptError, describe

__all__ = ["ModelRegistry"]


class ModelRegistry:
    """A mapping model class -> implementation, looked up along the model's MRO.

    Parameters
    ----------
    what : str
        What is looked up, for messages (e.g. ``"optimal_damping"``).
    providers : tuple of str
        Modules (absolute names) that register into this registry besides the one that
        defines it; imported on the first look-up.
    """

    def __init__(self, what: str, providers: tuple[str, ...] = ()):
        self.what = what
        self._impl: dict[type, Callable] = {}
        self._providers = tuple(providers)

    def register(self, cls: type, impl: Callable | None = None):
        """Register ``impl`` for ``cls`` (usable as a decorator: ``@reg.register(Cls)``)."""
        if impl is None:
            return lambda f: self.register(cls, f)
        self._impl[cls] = impl
        return impl

    def __call__(self, model) -> Callable:
        """The implementation for ``model``'s class; SuspoptError if there is none."""
        while self._providers:  # every implementation registered before the first look-up
            importlib.import_module(self._providers[0])
            self._providers = self._providers[1:]
        for cls in type(model).__mro__:
            if cls in self._impl:
                return self._impl[cls]
        names = ", ".join(c.__name__ for c in self._impl)
        raise SuspoptError(f"{self.what}: model = {describe(model)} is not a model it knows; "
                           f"give one of {names} (or an so.LinearModel)")
