"""Optimisers: optimal damping (:mod:`.damping`), Pareto fronts (:mod:`.pareto`,
:mod:`.front`), dominance (:mod:`.dominance`), design boxes (:mod:`.bounds`) and the
report's reference design study (:mod:`.reference_study`).

Each optimiser is written once; the model's part is looked up by the model's class
(:mod:`.registry`): any :class:`~suspopt.models.linear.LinearModel` through
:mod:`.design`, the quarter car's and half car's fast paths where they are registered.
The modules that register an implementation are imported here, so the registries are
complete whenever any optimiser is imported.
"""

from . import damping, design, front  # noqa: F401 - registries
