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

# public name -> module that defines it (one physical concept per module)
_LAZY = {
    # errors
    "SuspoptError": "errors", "InfeasibleError": "errors", "ResourceLimitError": "errors",
    "SuspoptWarning": "errors",
    # resource budget
    "set_memory_budget": "budget", "memory_budget": "budget",
    # vehicle
    "Vehicle": "vehicle", "Axle": "vehicle", "QuarterCar": "vehicle",
    "reference_car": "vehicle", "GRAVITY": "vehicle",
    # model
    "state_space": "quarter_car", "frequency_response": "half_car_spectral",
    "transfer_function": "quarter_car", "natural_frequencies": "quarter_car",
    "modes": "quarter_car", "OUTPUTS": "quarter_car",
    # road
    "PowerLawRoad": "road", "iso8608_road": "road", "TabulatedRoad": "road",
    # spectral
    "FrequencyGrid": "frequency_grid", "rms": "spectral", "mean_square": "spectral",
    "response_psd": "spectral",
    # half car (issue 10)
    "seat_exposure": "half_car_spectral", "SeatExposure": "half_car_spectral",
    "half_car_grid": "half_car_spectral",
    # ISO 2631-1
    "daily_exposure": "iso2631", "weighting": "iso2631",
    # engine
    "sweep": "grid_sweep", "sweep_plan": "sweep_blocks", "SweepPlan": "sweep_blocks",
    # optimisers
    "optimal_damping": "damping_optimum", "pareto_front": "pareto",
    "pareto_filter": "dominance", "ParetoFront": "pareto",
    # trips
    "Route": "trips", "Segment": "trips", "reference_route": "trips",
    "evaluate_speeds": "trips", "SpeedPlan": "trips", "optimise_speeds": "trips",
    "codesign": "trips", "OptimalSpeedPlan": "trips", "CodesignResult": "trips",
    "Limits": "trips",
    # batches of speed plans (locally or on dask.distributed)
    "optimise_speeds_batch": "batch",
    # half car (issue 10: the model; every entry point above also takes a HalfCar)
    "HalfCarSpeedPlan": "trips.half_car_plan",
    "OptimalHalfCarSpeedPlan": "trips.half_car_plan",
    "HalfCarCodesignResult": "trips.half_car_codesign",
    "HalfCar": "half_car", "half_car_response": "half_car",
    "half_car_gain_squared": "half_car", "Seat": "seat",
    "half_car_state_space": "half_car_modes",
    # time domain
    "road_profile": "timedomain", "simulate": "timedomain",
}
_SUBMODULES = {"errors", "budget", "units", "reference_study", "vehicle", "quarter_car",
               "frequency_grid", "sweep_blocks", "exports", "half_car_spectral", "half_car_sweep",
               "road", "spectral", "iso2631", "grid_sweep", "pareto", "damping_optimum",
               "dominance", "front_problem", "bounds", "trips", "timedomain",
               "plots", "report", "cli", "batch", "distributed", "tomlfile", "iso2631_time",
               "half_car", "half_car_modes", "seat", "half_car_design", "half_car_damping",
               "half_car_front", "half_car_plots", "half_car_timedomain"}

__all__ = sorted(_LAZY) + sorted(_SUBMODULES) + ["__version__"]


def __getattr__(name: str):
    if name in _SUBMODULES:
        return importlib.import_module(f".{name}", __name__)
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'suspopt' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return __all__
