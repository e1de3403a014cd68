"""suspopt: quarter-car ride comfort, road grip and travel over whole design grids,
Pareto-optimal suspension settings, and certified trip-maximising speed plans
under the ISO 2631-1 / EU 2002/44/EC whole-body-vibration limit.

Importing the package is cheap: every public name is loaded from its module on
first use.  The package computes in float64 inside (a ``jax.enable_x64``
context at its entry points) and never changes the user's global JAX settings.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

# public name -> module that defines it: the package's face, in the order data flows
_PUBLIC = {
    # errors and the resource budget
    "SuspoptError": "errors", "InfeasibleError": "errors", "ResourceLimitError": "errors",
    "SuspoptWarning": "errors", "set_memory_budget": "budget",
    # models (models/)
    "LinearModel": "models.linear", "SecondOrder": "models.linear", "Output": "models.linear",
    "Field": "models.linear", "Wheel": "models.linear",
    "Vehicle": "models.vehicle", "QuarterCar": "models.vehicle", "reference_car": "models.vehicle",
    "HalfCar": "models.half_car", "Seat": "models.seat", "FullCar": "models.full_car",
    "state_space": "spectra.response", "modes": "spectra.response",
    # roads (roads/)
    "PowerLawRoad": "roads.psd", "iso8608_road": "roads.psd", "TabulatedRoad": "roads.psd",
    "road_from_profile": "roads.measured", "iri": "roads.iri", "read_profile": "io.profiles",
    # spectra (spectra/)
    "FrequencyGrid": "spectra.grid", "frequency_response": "spectra.response",
    "response_psd": "spectra.response", "mean_square": "spectra.response",
    "rms": "spectra.response", "to_control": "spectra.interop",
    # metrics (metrics/)
    "seat_exposure": "spectra.response", "daily_exposure": "metrics.iso2631",
    "weighting": "metrics.iso2631",
    # sweeps (sweeps/)
    "sweep": "sweeps.grid",
    # optimisers (optimise/)
    "optimal_damping": "optimise.damping", "pareto_front": "optimise.pareto",
    "pareto_filter": "optimise.dominance",
    # trips (trips/)
    "Route": "trips", "Segment": "trips", "reference_route": "trips", "Limits": "trips",
    "evaluate_speeds": "trips", "optimise_speeds": "trips", "codesign": "trips",
    "SpeedPlan": "trips", "OptimalSpeedPlan": "trips", "CodesignResult": "trips",
    "optimise_speeds_batch": "trips.batch",
    # time domain (timedomain/)
    "road_profile": "timedomain.simulate", "simulate": "timedomain.simulate",
    # files (io/)
    "read_table": "io.tables", "write_plan": "io.geojson",
}
#: Names reachable as ``so.NAME`` but not part of the face (:data:`__all__`): result types
#: (returned, rarely built), the second-line helpers of a concept, and the model-specific
#: helpers of earlier versions; each lives in its model's or concept's module, where new code
#: should import it from.
_KEPT = {
    "memory_budget": "budget", "ProfileRoad": "roads.measured", "spectral_iri": "roads.iri",
    "road_from_iri": "roads.iri", "sweep_plan": "sweeps.grid", "to_dataset": "sweeps.labelled",
    "ParetoFront": "optimise.pareto", "write_table": "io.tables", "open_sweep": "io.tables",
    "plan_geojson": "io.geojson",
    "Axle": "models.vehicle", "GRAVITY": "models.vehicle",
    "transfer_function": "models.quarter_car", "natural_frequencies": "models.quarter_car",
    "OUTPUTS": "models.quarter_car",
    "half_car_response": "models.half_car_frequency",
    "half_car_gain_squared": "models.half_car_frequency",
    "half_car_state_space": "models.half_car_modes",
    "SeatExposure": "spectra.polynomial", "half_car_grid": "spectra.polynomial",
    "SweepPlan": "sweeps.blocks",
    "HalfCarSpeedPlan": "trips.plan", "OptimalHalfCarSpeedPlan": "trips.plan",
    "HalfCarCodesignResult": "trips.design_search",
}
#: Modules of earlier versions -> where they live now (``so.iso2631.weighting`` still works).
_MOVED = {
    "vehicle": "models.vehicle", "quarter_car": "models.quarter_car", "half_car": "models.half_car",
    "half_car_modes": "models.half_car_modes", "seat": "models.seat", "road": "roads.psd",
    "frequency_grid": "spectra.grid", "spectral": "spectra.kernel",
    "half_car_spectral": "spectra.polynomial", "iso2631": "metrics.iso2631",
    "iso2631_time": "metrics.iso2631_time",
    "grid_sweep": "sweeps.grid", "sweep_blocks": "sweeps.blocks",
    "distributed": "sweeps.distributed",
    "damping_optimum": "optimise.damping", "pareto": "optimise.pareto",
    "dominance": "optimise.dominance", "batch": "trips.batch", "exports": "io.tables",
    "tomlfile": "io.toml",
}
#: Subpackages, in the order data flows (``so.trips``, ``so.report`` ...; imported on first use).
_SUBPACKAGES = ("models", "roads", "spectra", "metrics", "timedomain", "sweeps", "optimise",
                "trips", "io", "plots", "report", "cli", "data", "errors", "budget", "units")

__all__ = sorted(_PUBLIC) + ["__version__"]


def __getattr__(name: str):
    if name in _SUBPACKAGES:
        return importlib.import_module(f".{name}", __name__)
    if name in _MOVED:
        return importlib.import_module(f".{_MOVED[name]}", __name__)
    module = _PUBLIC.get(name) or _KEPT.get(name)
    if module is None:
        raise AttributeError(f"module 'suspopt' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return __all__
