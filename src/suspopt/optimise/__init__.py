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

_MODULES = ("analyses", "bounds", "damping", "design", "dominance", "front", "pareto",
            "reference_study", "registry")


def __getattr__(name: str):
    if name in _MODULES:
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(_MODULES)
