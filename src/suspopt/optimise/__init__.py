"""Optimisers: optimal damping (:mod:`.damping`), Pareto fronts (:mod:`.pareto`,
:mod:`.front`), dominance (:mod:`.dominance`), design boxes (:mod:`.bounds`) and the
report's reference design study (:mod:`.reference_study`)."""
