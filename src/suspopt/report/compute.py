"""Computing the reference study: :func:`run_study`, one small function per step.

Each step calls the numerical modules once per figure where it can (batched
designs, roads and speeds).  A step that fails fails the study: an optimiser
that raises, or returns ``success=False``, raises :class:`SuspoptError` here
(nothing is turned into a note).
"""

from __future__ import annotations

import functools
import sys
from collections.abc import Mapping

import numpy as np

from .._jax import x64
from ..errors import SuspoptError
from ..metrics.iso2631 import EXPOSURE_LIMIT_VALUE, VDV_LIMIT_VALUE
from ..models.vehicle import QuarterCar, Vehicle, reference_car
from ..optimise.reference_study import default_design_box
from ..roads.psd import PowerLawRoad
from ..spectra.grid import FrequencyGrid
from ..trips import Route, evaluate_speeds, reference_route
from ..units import KMH
from .definition import (
    AT_LIMIT,
    CODESIGN_FREE,
    CODESIGN_TRAVEL,
    CORNERS,
    HAND_PLANS,
    OPTIMISED,
    OPTIMISED_TYRE,
    OPTIMISED_VDV,
    TASK2_DAMPING,
    TASK2_ROAD,
    TASK2_SPEED_KMH,
    TASK2_STIFFNESS_FACTORS,
    TF_OUTPUTS,
    TYRE_RATIO_LIMIT,
)
from .model_section import (
    HALF_CAR_STEPS,
    flat_ride_step,
    half_car_transfer_step,
    run_half_car,
    study_half_car,
)
from .roll import ROLL_STEPS, full_plan_step, response_step, roll_cars, roll_inputs, run_roll
from .study import Study

__all__ = ["STEPS", "run_study", "progress_bar", "codesign_step"]

#: The study's steps, in order (one progress-bar tick each).
STEPS = ("modes and transfer functions", "response PSDs", "damping study",
         "continuous optimal damping", "Pareto front", "weighted rms against speed",
         "speed plans", "optimised speed plan", "co-design",
         "what the band leaves out") + HALF_CAR_STEPS + ROLL_STEPS

_RMS_OUTPUTS = ("sprung_accel", "tyre_force", "travel")


def progress_bar(total: int, enabled: bool):
    """A tqdm bar on stderr of ``total`` steps (disabled unless ``enabled``)."""
    from tqdm.auto import tqdm

    return tqdm(total=total, desc="suspopt report", unit="step", file=sys.stderr,
                disable=not enabled, leave=False, dynamic_ncols=True)


def _require_success(result, what: str):
    """``result`` if its optimiser succeeded, else a SuspoptError saying what failed."""
    if not result.success:
        raise SuspoptError(f"the report's {what} failed: {result.message}")
    return result


def _stack(qcs) -> QuarterCar:
    """One batched QuarterCar of shape (len(qcs),) from scalar corners."""
    return QuarterCar(**{n: np.array([float(getattr(q, n)) for q in qcs])
                         for n in QuarterCar.field_names()})


def _task1(vehicle) -> dict:
    """Natural frequencies, modes and transfer functions of both corners (one batch of 2)."""
    from ..models.quarter_car import frequency_response, modes, natural_frequencies

    corners = {c: vehicle.corner(c) for c in CORNERS}
    tf_f = np.geomspace(0.1, 50.0, 1500)
    both = _stack([corners[c] for c in CORNERS])
    tfs = {}
    for output in TF_OUTPUTS:
        h = np.asarray(frequency_response(both, tf_f, output))
        tfs[output] = {c: h[i] for i, c in enumerate(CORNERS)}
    return dict(natural_frequencies={c: natural_frequencies(q) for c, q in corners.items()},
                modes={c: modes(q) for c, q in corners.items()},
                tf_f_hz=tf_f, transfer_functions=tfs)


def _task2_psds(qc, report_grid) -> dict:
    """Response PSDs and rms at the Task 2 speed (report Fig. 6)."""
    from ..spectra.kernel import response_psd, rms

    v2 = TASK2_SPEED_KMH * KMH
    psd_f = report_grid.freq_hz
    return dict(psd_f_hz=psd_f,
                psds=response_psd(qc, TASK2_ROAD, v2, ("sprung_accel", "tyre_force"), psd_f),
                task2_rms=rms(qc, TASK2_ROAD, v2, _RMS_OUTPUTS),
                task2_rms_report_grid=rms(qc, TASK2_ROAD, v2, _RMS_OUTPUTS, grid=report_grid))


def _damping_study(vehicle, qc, report_grid) -> dict:
    """rms against damping per stiffness on the report's rule, and its grid optima (Table 2)."""
    import pandas as pd

    from ..spectra.kernel import rms

    stiff = np.asarray(TASK2_STIFFNESS_FACTORS) * vehicle.front.spring_stiffness
    damp = TASK2_DAMPING
    batch = qc.replace(spring_stiffness=stiff[:, None], damping=damp[None, :])
    grid_rms = rms(batch, TASK2_ROAD, TASK2_SPEED_KMH * KMH, _RMS_OUTPUTS, grid=report_grid)
    comfort = damp[np.argmin(grid_rms["sprung_accel"], axis=1)]
    grip = damp[np.argmin(grid_rms["tyre_force"], axis=1)]
    opt = pd.DataFrame({"spring_stiffness": stiff, "comfort_damping_grid": comfort,
                        "grip_damping_grid": grip, "mean_damping_grid": (comfort + grip) / 2})
    return dict(stiffness=stiff, damping=damp, grid_rms=grid_rms, optimal_damping=opt)


def _continuous_optima(qc, stiffness, bounds):
    """Continuous optimal damping over a fine stiffness axis and at the grid stiffnesses."""
    import pandas as pd

    from ..optimise.pareto import optimal_damping

    fine = np.linspace(stiffness.min(), stiffness.max(), 31)
    allc = np.concatenate([fine, stiffness])
    batch = qc.replace(spring_stiffness=allc)
    res = {}
    for objective in ("sprung_accel", "tyre_force"):
        r = _require_success(optimal_damping(batch, TASK2_ROAD, TASK2_SPEED_KMH * KMH,
                                             objective=objective, bounds=bounds),
                             f"optimal damping for {objective}")
        res[objective] = np.asarray(r.damping, dtype=float).reshape(allc.shape)
    n = fine.size
    cont = pd.DataFrame({"spring_stiffness": fine, "sprung_accel": res["sprung_accel"][:n],
                         "tyre_force": res["tyre_force"][:n]})
    return cont, {k: v[n:] for k, v in res.items()}


def _pareto_step(qc, stiff, opt, task2_rms, box) -> dict:
    """The comfort/grip front, its knee, the report's mean-optimal points and the car's own."""
    import pandas as pd

    from ..optimise.pareto import pareto_front
    from ..spectra.kernel import rms

    v2 = TASK2_SPEED_KMH * KMH
    mean_damping = opt["mean_damping_grid"].to_numpy()
    r_mean = rms(qc.replace(spring_stiffness=stiff, damping=mean_damping), TASK2_ROAD, v2,
                 _RMS_OUTPUTS)
    front = _require_success(pareto_front(qc, TASK2_ROAD, v2, bounds=box,
                                          objectives=("sprung_accel", "tyre_force")),
                             "Pareto front")
    return dict(
        pareto=front, pareto_knee=front.knee(),
        mean_optimal_points=pd.DataFrame({"spring_stiffness": stiff, "damping": mean_damping,
                                          "sprung_accel_rms": r_mean["sprung_accel"],
                                          "tyre_force_rms": r_mean["tyre_force"],
                                          "travel_rms": r_mean["travel"]}),
        reference_point={"spring_stiffness": float(qc.spring_stiffness),
                         "damping": float(qc.damping),
                         "sprung_accel_rms": task2_rms["sprung_accel"],
                         "tyre_force_rms": task2_rms["tyre_force"],
                         "travel_rms": task2_rms["travel"]})


def _speed_curves(qc, route) -> dict:
    """Wk-weighted rms against speed per segment (one batched call for scalar power laws)."""
    from ..spectra.kernel import rms

    vmax = max(s.speed_limit for s in route.segments) / KMH
    speeds_kmh = np.linspace(1.0, vmax, 120)
    roads = [s.road for s in route.segments]
    if all(isinstance(r, PowerLawRoad) and np.ndim(r.severity) == 0
           and np.ndim(r.waviness) == 0 for r in roads):
        # one batched call: roads (n_seg, 1) x speeds (1, n_speed)
        batch_road = PowerLawRoad(
            severity=np.array([float(r.severity) for r in roads])[:, None],
            waviness=np.array([float(r.waviness) for r in roads])[:, None])
        aw = np.asarray(rms(qc, batch_road, (speeds_kmh * KMH)[None, :], "sprung_accel",
                            weighting="Wk"))
        curves = {s.name: aw[i] for i, s in enumerate(route.segments)}
    else:  # other road models: one call per segment
        curves = {s.name: np.asarray(rms(qc, s.road, speeds_kmh * KMH, "sprung_accel",
                                         weighting="Wk"))
                  for s in route.segments}
    return dict(speed_kmh=speeds_kmh, speed_curves=curves)


def _fits(route: Route, speeds: Mapping) -> bool:
    if set(speeds) != set(route.names):
        return False
    return all(speeds[s.name] <= s.speed_limit / KMH * (1 + 1e-12) for s in route.segments)


def _evaluated_plans(qc, route, notes) -> dict:
    """The plan at the speed limits (Eq. 27) and the report's hand plans where they fit."""
    plans = {AT_LIMIT: evaluate_speeds(
        qc, route, {s.name: s.speed_limit / KMH for s in route.segments})}
    for label, speeds in HAND_PLANS.items():
        if _fits(route, speeds):
            plans[label] = evaluate_speeds(qc, route, speeds)
    if len(plans) == 1:
        notes.append("the report's hand plans (Tables 4-5) need the reference route's "
                     "segments smooth/rough/very_rough within their limits: not shown")
    return plans


def _optimised_plans(qc, route) -> dict:
    """The optimal plans under the A(8) limit value, and under it and the VDV limit value."""
    from ..trips import optimise_speeds

    optimised = optimise_speeds(qc, route, exposure_limit=EXPOSURE_LIMIT_VALUE)
    vdv_plan = optimise_speeds(qc, route, exposure_limit=EXPOSURE_LIMIT_VALUE,
                               vdv_limit=VDV_LIMIT_VALUE)
    return dict(optimised_plan=_require_success(optimised, "optimised speed plan"),
                vdv_plan=_require_success(vdv_plan, "speed plan under the VDV limit"))


def codesign_step(vehicle, route, box, optimised, notes) -> dict:
    """The suspension + speed co-design, free and limited to the car's own worst travel.

    Solved where every segment is a power-law road with waviness w >= 2 (the co-design's
    inner speed plan is the convex program: :func:`suspopt.codesign`); on any other
    route (a measured, tabulated road; w < 2) none, with a note, and the report leaves
    the co-design's figure and table out.  A failure of the co-design fails the study.
    """
    from ..trips import codesign
    from ..trips.codesign import codesign_scan
    from ..trips.optimise import is_convex_route

    if not is_convex_route(route):
        notes.append("the suspension + speed co-design needs power-law roads with waviness "
                     "w >= 2 on every segment (its inner speed plan is the convex program); "
                     "this route has another road: the co-design is left out")
        return dict(codesign={}, codesign_travel_limit=None)
    # the travel the car's own suspension needs on its worst segment, driven at its
    # optimised speeds: the travel-limited co-design may not need more
    travel_limit = max(optimised.segment_travel_rms.values())
    # one scan of the box for both (it does not depend on the limits); the free
    # co-design's starting plan is the report's optimised plan (the same limits)
    scan = codesign_scan(vehicle, route, axle="front", bounds=box)
    designs = {}
    for label, limit, nominal in ((CODESIGN_FREE, None, optimised),
                                  (CODESIGN_TRAVEL, travel_limit, None)):
        designs[label] = _require_success(
            codesign(vehicle, route, axle="front", bounds=box,
                     exposure_limit=EXPOSURE_LIMIT_VALUE, travel_rms_limit=limit,
                     scan=scan, nominal_plan=nominal), label)
    return dict(codesign=designs, codesign_travel_limit=travel_limit)


def _tyre_plan(qc, route, notes):
    """The plan under the A(8) limit value and the tyre-force ratio :data:`TYRE_RATIO_LIMIT`.

    Solved where every segment is a power-law road with waviness w > 1 (the rms falls
    to zero with speed there, so some plan meets any ratio); elsewhere None, with a
    note.  A failure of the optimiser fails the study.
    """
    from ..trips import optimise_speeds

    if not all(isinstance(s.road, PowerLawRoad) and np.ndim(s.road.waviness) == 0
               and float(s.road.waviness) > 1.0 for s in route.segments):
        notes.append(f"the plan under the tyre-force ratio {TYRE_RATIO_LIMIT:g} is solved on "
                     "power-law roads with waviness w > 1 only (elsewhere no plan may meet "
                     "it): the band table leaves it out")
        return None
    plan = optimise_speeds(qc, route, exposure_limit=EXPOSURE_LIMIT_VALUE,
                           tyre_force_ratio_limit=TYRE_RATIO_LIMIT)
    return _require_success(plan, f"speed plan under the tyre-force ratio {TYRE_RATIO_LIMIT:g}")


def _band_step(qc, route, r, notes) -> dict:
    """Each optimised plan's limited quantities in the band and over the whole axis."""
    from .band import band_tail

    tyre = _tyre_plan(qc, route, notes)
    cases = {OPTIMISED: (qc, route, r["optimised_plan"])}
    if tyre is not None:
        cases[OPTIMISED_TYRE] = (qc, route, tyre)
    cases[OPTIMISED_VDV] = (qc, route, r["vdv_plan"])
    for label, cd in r["codesign"].items():
        cases[label] = (qc.replace(**cd.design), route, cd.plan)
    return dict(band=FrequencyGrid.default().band, tyre_plan=tyre,
                band_tail=band_tail(cases))


def _check_inputs(vehicle, route):
    vehicle = reference_car() if vehicle is None else vehicle
    route = reference_route() if route is None else route
    if not isinstance(vehicle, Vehicle):
        raise SuspoptError(f"vehicle must be a Vehicle, got {type(vehicle).__name__}")
    if not isinstance(route, Route):
        raise SuspoptError(f"route must be a Route, got {type(route).__name__}")
    return vehicle, route


def _tasks_1_2(vehicle, qc, report_grid, box, bar, stop) -> dict:
    """Tasks 1 and 2: modes, transfer functions, PSDs, the damping study, the optima, the
    Pareto front (independent of the route).  Returns what it has when ``stop`` (a
    threading.Event) is set before a step: the caller has failed or been interrupted."""
    r = {}

    def optima():
        cont, at_grid = _continuous_optima(qc, r["stiffness"], box["damping"])
        r["optimal_damping"]["comfort_damping_continuous"] = at_grid["sprung_accel"]
        r["optimal_damping"]["grip_damping_continuous"] = at_grid["tyre_force"]
        return {"continuous_optima": cont}

    for compute in (lambda: _task1(vehicle), lambda: _task2_psds(qc, report_grid),
                    lambda: _damping_study(vehicle, qc, report_grid), optima,
                    lambda: _pareto_step(qc, r["stiffness"], r["optimal_damping"],
                                         r["task2_rms"], box)):
        if stop.is_set():
            return r
        r.update(compute())
        bar.update()
    return r


def _task3(vehicle, route, qc, box, bar, step, notes) -> dict:
    """Task 3 on the route: rms against speed, the plans, the co-design and the band."""
    r = {}
    for compute in (lambda: _speed_curves(qc, route),
                    lambda: {"plans": _evaluated_plans(qc, route, notes)},
                    lambda: _optimised_plans(qc, route),
                    lambda: codesign_step(vehicle, route, box, r["optimised_plan"], notes),
                    lambda: _band_step(qc, route, r, notes)):
        step()
        r.update(compute())
        bar.update()
    return r


@x64
def _in_float64(fn):
    """``fn()`` under float64 (a worker thread's JAX context is its own)."""
    return fn()


def _unless_stopped(stop, fn):
    """``fn()`` under float64, or None when ``stop`` is set (the caller has failed)."""
    return None if stop.is_set() else _in_float64(fn)


class _Shared:
    """Steps queued in the other thread (``pool``) that this thread may take back.

    ``steps``: name -> function, in the order this thread needs them (the other thread
    runs them in that order).  :meth:`get` returns a step's result: computed here when the
    other thread has not started it (its future is cancelled, the other thread skips it);
    while the other thread is inside it, this thread computes the last step the other
    has not started, then asks again.  The same numbers whoever computes a step: each is
    deterministic and they share nothing."""

    def __init__(self, pool, stop, steps: dict):
        self.steps = dict(steps)
        self.futures = {k: pool.submit(_unless_stopped, stop, fn) for k, fn in steps.items()}
        self.results = {}

    def get(self, name: str):
        while name not in self.results:
            future = self.futures[name]
            if future.cancel():
                self.results[name] = self.steps[name]()
            elif future.done() or not self._help(name):
                return future.result()
        return self.results[name]

    def _help(self, name: str) -> bool:
        """Compute here the last step (not ``name``) the other thread has not started;
        False when there is none."""
        for k in reversed(self.futures):
            if k != name and k not in self.results and self.futures[k].cancel():
                self.results[k] = self.steps[k]()
                return True
        return False


def _compute(vehicle, route, bar, step) -> tuple[dict, list]:
    """Every step of the study: (results, notes).

    Tasks 1-2 run in a second thread beside Task 3, the half car's seat plan (which needs
    Task 3's optimised plan) and the half car's plan of the roll section.  The steps of the
    half-car and roll sections that need no other result (the half car's transfer
    functions, the flat-ride study, the full car's plan at the seat, the roll responses)
    are queued behind Tasks 1-2, and this thread takes back those the other has not
    started (:class:`_Shared`): whichever thread is free does a step, on any machine and
    load.  Most of the time is XLA compiling, which releases the GIL, so on
    two cores the threads overlap.
    Each step's numbers are those of a sequential run (each kernel is deterministic); the notes
    keep the sequential order (Task 3's, then the half car's).  Where this thread fails
    or is interrupted (a signal is handled here), that failure is raised at once: the
    other thread is not waited for (its current step ends on its own, computing nothing
    that is written) and stops before its next step.
    """
    import threading
    from concurrent.futures import ThreadPoolExecutor

    qc = vehicle.corner("front")
    report_grid = FrequencyGrid.uniform(0.1, 50.0, 0.01)
    box = default_design_box(vehicle.front.spring_stiffness)
    notes, stop, done = [], threading.Event(), False
    pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="suspopt-report")
    try:
        first = pool.submit(_in_float64, lambda: _tasks_1_2(vehicle, qc, report_grid, box,
                                                            bar, stop))
        # the steps of the half-car and roll sections that need no other result, queued
        # behind Tasks 1-2 in the order this thread needs them (_Shared)
        shared = _Shared(pool, stop, {
            "transfer": lambda: half_car_transfer_step(vehicle),
            "flat": lambda: flat_ride_step(study_half_car(vehicle)[0]),
            "full_plan": lambda: full_plan_step(roll_cars(vehicle, roll_inputs(vehicle))[0],
                                                route),
            "response": lambda: response_step(*roll_cars(vehicle, roll_inputs(vehicle)))})
        take = {k: functools.partial(shared.get, k) for k in shared.steps}
        r = _task3(vehicle, route, qc, box, bar, step, notes)
        r["half_car"] = run_half_car(
            vehicle, route, r["optimised_plan"], notes=notes,
            step=lambda name: bar.update() if name is None else step(),
            flat_ride=take["flat"], transfer=take["transfer"])
        r["roll"] = run_roll(vehicle, route, half_plan=r["half_car"].seat_plan,
                             step=lambda name: bar.update() if name is None else step(),
                             response=take["response"], full_plan=take["full_plan"])
        done = True
    finally:
        if not done:  # failed or interrupted: the other thread stops before its next step,
            stop.set()  # and this one does not wait for its current step (a Ctrl-C ends now)
        pool.shutdown(wait=done, cancel_futures=not done)
    return {**first.result(), **r}, notes


@x64
def run_study(vehicle: Vehicle | None = None, route: Route | None = None,
              progress: bool = False, bar=None) -> Study:
    """Compute the reference study on ``vehicle`` and ``route``.

    Parameters
    ----------
    vehicle : Vehicle, optional
        Default :func:`suspopt.reference_car`.
    route : Route, optional
        Default :func:`suspopt.reference_route`.
    progress : bool
        Show a tqdm bar on stderr (ignored when ``bar`` is given).
    bar : tqdm, optional
        A progress bar to advance by one per step of :data:`STEPS` (the caller's).

    Returns
    -------
    Study

    Raises
    ------
    SuspoptError
        Bad input, or a step whose optimiser fails (the study is not half done).
    """
    vehicle, route = _check_inputs(vehicle, route)
    own_bar = bar is None
    bar = progress_bar(len(STEPS), progress) if own_bar else bar
    bar.set_postfix_str("computing")
    try:
        r, notes = _compute(vehicle, route, bar, lambda: None)
    finally:
        if own_bar:
            bar.close()
    return Study(vehicle=vehicle, route=route, notes=notes, **r)
