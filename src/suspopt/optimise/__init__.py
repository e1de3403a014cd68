"""Optimisers: optimal damping (:mod:`.damping`), Pareto fronts (:mod:`.pareto`,
:mod:`.front`), dominance (:mod:`.dominance`), design boxes (:mod:`.bounds`) and the
report's reference design study (:mod:`.reference_study`).

Each optimiser is written once; the model's part is looked up by the model's class
(:mod:`.registry`): any :class:`~suspopt.models.linear.LinearModel` through
:mod:`.design`, the quarter car's and half car's fast paths where they are registered.
A registry imports the modules that register into it on its first look-up, so this
package imports nothing itself: ``suspopt.optimise.reference_study`` (the command line's
defaults) costs no JAX; a module is loaded on first use (``so.optimise.pareto``).
"""

import importlib


def __getattr__(name: str):
    """A submodule on first use (``so.optimise.pareto``)."""
    try:
        return importlib.import_module(f".{name}", __name__)
    except ModuleNotFoundError as exc:
        if exc.name != f"{__name__}.{name}":
            raise  # a module of ours that is there but cannot import: its own error
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
