"""The whole reference study as a folder of figures, tables, a summary and a page to read.

:func:`run_study` computes (with the numerical modules; one batched call per
figure), :mod:`suspopt.plots` draws, :func:`write_report` writes.  The study is
the reference report's three tasks, done on any car and route:

* Task 1: natural frequencies and modes of the front and rear corners
  (Eqs. 23-24 and the eigenvalues of A, Eq. 12), and the three transfer
  functions road -> acceleration, travel, tyre force (Figs. 3-5);
* Task 2 (front corner, road Phi = 10e-6, w = 2.5 at 80 km/h): response PSDs
  (Fig. 6, Eq. 25), rms against damping 1000:100:9000 Ns/m for stiffnesses
  [0.5, 0.75, 1, 1.25, 1.5, 2] x the car's front stiffness (Figs. 7-8, Eq. 26, on
  the report's Riemann rule), the optimal damping per stiffness (Table 2 and
  Fig. 9, with the continuous optimiser's curve) and the comfort/grip Pareto front;
* Task 3 (front corner, the route): Wk-weighted rms against speed per road type,
  the plan with every segment at its speed limit (Eq. 27), the report's two
  hand-made plans (Tables 4 and 5, on the reference route), the optimised speed
  plan under the EU exposure limit value A(8) = 1.15 m/s^2, and the suspension +
  speed co-design.

Everything in the report is computed here from the model: the only numbers
written into this module are the study's definition (the Task 2 road, speed and
design grid, and the speeds the report chose by hand in its Tables 4 and 5).

Example
-------
>>> import suspopt as so
>>> study = so.report.run_study()              # doctest: +SKIP
>>> figs = study.figures()                     # the report's figures, as matplotlib Figures
>>> so.report.write_report(study, "my-report")  # or: suspopt report --out my-report
"""

from __future__ import annotations

import base64
import dataclasses
import html
import importlib
import importlib.util
import json
import math
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from . import __version__
from ._io import atomic_directory
from .errors import SuspoptError
from .iso2631 import EXPOSURE_ACTION_VALUE, EXPOSURE_LIMIT_VALUE, VDV_LIMIT_VALUE
from .road import PowerLawRoad
from .trips import KMH, Route, evaluate_speeds, reference_route
from .vehicle import QuarterCar, Vehicle, reference_car

__all__ = ["Study", "run_study", "write_report", "make_report", "REPORT_MARKER",
           "TASK2_ROAD", "TASK2_SPEED_KMH", "TASK2_STIFFNESS_FACTORS", "TASK2_DAMPING",
           "HAND_PLANS"]

#: File whose presence marks a folder as a suspopt report (so ``--out`` never replaces
#: a folder that is not one).
REPORT_MARKER = "summary.json"

#: The report's Task 2 road (Phi = 10e-6, w = 2.5) and speed [km/h].
TASK2_ROAD = PowerLawRoad(severity=10e-6, waviness=2.5)
TASK2_SPEED_KMH = 80.0
#: Task 2 stiffness factors applied to the car's front spring stiffness [-].
TASK2_STIFFNESS_FACTORS = (0.5, 0.75, 1.0, 1.25, 1.5, 2.0)
#: Task 2 damping grid 1000:100:9000 [Ns/m] (81 values).
TASK2_DAMPING = np.linspace(1000.0, 9000.0, 81)
#: The speeds [km/h] the report chose by hand (its inputs, not its results).
HAND_PLANS = {
    "report Table 4": {"smooth": 110.0, "rough": 101.0, "very_rough": 8.9},
    "report Table 5": {"smooth": 110.0, "rough": 110.0, "very_rough": 14.5},
}
_HAND_PLAN_TEXT = {
    "report Table 4": "the report's Table 4 (every segment's a_w below 1.15 m/s², by hand)",
    "report Table 5": "the report's Table 5 (most trips found by hand)",
}
#: Label of the plan with every segment at its speed limit (the report's Table 3).
AT_LIMIT = "all at the limit"
OPTIMISED = "optimised"
OPTIMISED_VDV = "optimised + VDV"
CODESIGN_OWN = "own suspension"
CODESIGN_FREE = "co-design"
CODESIGN_TRAVEL = "travel-limited co-design"

_TF_OUTPUTS = ("sprung_accel", "travel", "tyre_force")
_CORNERS = ("front", "rear")


#: Set by a caller's signal handler (``suspopt report`` installs one for SIGINT/SIGTERM):
#: the study stops at its next step even if the KeyboardInterrupt that the handler
#: raised was swallowed (Python ignores exceptions raised inside garbage-collector
#: callbacks, which JAX installs).
STOP_REQUESTED = {"signal": None}


def _checkpoint() -> None:
    if STOP_REQUESTED["signal"] is not None:
        raise KeyboardInterrupt(f"stopped by signal {STOP_REQUESTED['signal']}")


def _available(module: str, name: str) -> bool:
    """True when ``suspopt.<module>`` exists and defines ``name`` (pieces land over time)."""
    if importlib.util.find_spec(f"suspopt.{module}") is None:
        return False
    return hasattr(importlib.import_module(f"suspopt.{module}"), name)


def _stack(qcs) -> QuarterCar:
    """One batched QuarterCar of shape (len(qcs),) from scalar corners."""
    return QuarterCar(**{n: np.array([float(getattr(q, n)) for q in qcs])
                         for n in QuarterCar.field_names()})


def _plain(obj):
    """JSON-ready copy (numpy scalars/arrays, NaN -> None, dataclasses, DataFrames)."""
    import pandas as pd

    if isinstance(obj, pd.DataFrame):
        return _plain(obj.to_dict(orient="records"))
    if isinstance(obj, pd.Series):
        return _plain(obj.to_dict())
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        if hasattr(obj, "to_dict"):
            return _plain(obj.to_dict())
        return _plain(dataclasses.asdict(obj))
    if isinstance(obj, Mapping):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _plain(obj.tolist())
    if isinstance(obj, np.generic):
        return _plain(obj.item())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if hasattr(obj, "to_dict"):
        return _plain(obj.to_dict())
    return obj


def _get(obj, name, default=None):
    if obj is None:
        return default
    if isinstance(obj, Mapping):
        return obj.get(name, default)
    return getattr(obj, name, default)


def _plan_summary(plan, certificate=None) -> dict:
    """The summary.json form of a plan: speeds_kmh, exposure_a8, trips_per_day (+ more)."""
    d = _plain(plan)
    out = {"speeds_kmh": d["speeds_kmh"],
           "exposure_a8": d.get("exposure_a8", d.get("exposure")),
           "trips_per_day": d["trips_per_day"]}
    for k in ("vdv_estimate", "trip_hours", "segment_weighted_rms", "segment_hours",
              "segment_tyre_force_ratio", "segment_travel_rms"):
        if k in d:
            out[k] = d[k]
    if certificate is not None or "certificate" in d:
        out["certificate"] = _plain(certificate if certificate is not None else d["certificate"])
    return out


# ---------------------------------------------------------------------------------------------
@dataclasses.dataclass
class Study:
    """Every result of the reference study (no I/O; see :func:`write_report`).

    Attributes are plain arrays, DataFrames and result objects; :meth:`figures`
    draws them with :mod:`suspopt.plots`, :meth:`tables` returns the CSV tables,
    :meth:`summary` the JSON summary.
    """

    vehicle: Vehicle
    route: Route
    natural_frequencies: dict
    modes: dict
    tf_f_hz: np.ndarray
    transfer_functions: dict          # output -> {corner: complex array}
    psd_f_hz: np.ndarray
    psds: dict                        # output -> PSD array [unit^2/(rad/s)]
    task2_rms: dict                   # output -> rms, accurate default rule
    task2_rms_report_grid: dict       # output -> rms, report's Riemann rule
    stiffness: np.ndarray             # (6,) [N/m]
    damping: np.ndarray               # (81,) [Ns/m]
    grid_rms: dict                    # output -> (6, 81), report's Riemann rule
    optimal_damping: Any              # DataFrame (Table 2 + continuous optima)
    continuous_optima: Any            # DataFrame over a fine stiffness axis, or None
    pareto: Any                       # ParetoFront / DataFrame or None
    pareto_knee: Any
    mean_optimal_points: Any          # DataFrame of the report's mean-optimal designs
    reference_point: dict             # the car's own front setting
    speed_kmh: np.ndarray
    speed_curves: dict                # segment -> a_w(speed) [m/s^2]
    plans: dict                       # label -> SpeedPlan
    optimised_plan: Any = None        # optimise_speeds result or None
    vdv_plan: Any = None              # optimise_speeds with the VDV limit value too, or None
    codesign: Any = None              # {label: CodesignResult} or None
    codesign_travel_limit: float | None = None  # [m] of the travel-limited co-design
    notes: list = dataclasses.field(default_factory=list)

    # -- derived views ---------------------------------------------------------------------
    @property
    def reference_plan(self):
        """The plan with every segment at its speed limit."""
        return self.plans[AT_LIMIT]

    def figures(self) -> dict:
        """name -> matplotlib Figure, in report order (drawn by :mod:`suspopt.plots`)."""
        from . import plots

        figs = {}
        for k, output in enumerate(_TF_OUTPUTS):
            figs[f"fig{3 + k}_transfer_{output}"] = plots.transfer_function_figure(
                self.tf_f_hz, self.transfer_functions[output], output,
                natural_frequencies=self.natural_frequencies,
                title=f"Report Fig. {3 + k}: road displacement → "
                      f"{plots.OUTPUT_LABELS[output][0]}")
        figs["fig6_response_psd"] = plots.response_psd_figure(
            self.psd_f_hz, self.psds, self.task2_rms,
            title=f"Report Fig. 6: response PSDs, front corner, road Φ = "
                  f"{float(TASK2_ROAD.severity):g}, w = {float(TASK2_ROAD.waviness):g} at "
                  f"{TASK2_SPEED_KMH:g} km/h")
        opt = self.optimal_damping
        figs["fig7_rms_accel_vs_damping"] = plots.rms_vs_damping_figure(
            self.damping, self.stiffness, self.grid_rms["sprung_accel"], "sprung_accel",
            optimal_damping=opt["comfort_damping_grid"],
            title="Report Fig. 7: rms sprung-mass acceleration against damping")
        figs["fig8_rms_tyre_force_vs_damping"] = plots.rms_vs_damping_figure(
            self.damping, self.stiffness, self.grid_rms["tyre_force"], "tyre_force",
            optimal_damping=opt["grip_damping_grid"],
            title="Report Fig. 8: rms dynamic tyre force against damping")
        figs["fig9_optimal_damping"] = plots.optimal_damping_figure(
            self.stiffness, opt["comfort_damping_grid"], opt["grip_damping_grid"],
            mean_damping=opt["mean_damping_grid"], continuous=self.continuous_optima,
            title="Report Fig. 9: optimal damping against spring stiffness")
        if self.pareto is not None:
            figs["pareto_front"] = plots.pareto_figure(
                self.pareto, knee=self.pareto_knee, points=self.mean_optimal_points,
                cloud=self._grid_cloud(), reference=self.reference_point,
                title=f"Comfort / grip Pareto front (front corner, Task 2 road at "
                      f"{TASK2_SPEED_KMH:g} km/h)")
        marks = {AT_LIMIT: self.reference_plan}
        if self.optimised_plan is not None:
            marks[OPTIMISED] = self.optimised_plan
        figs["weighted_rms_vs_speed"] = plots.weighted_rms_vs_speed_figure(
            self.speed_kmh, self.speed_curves, limit=EXPOSURE_LIMIT_VALUE,
            action=EXPOSURE_ACTION_VALUE, plans=marks)
        figs["speed_plans"] = plots.speed_plans_figure(
            self._all_plans(), exposure_limit=EXPOSURE_LIMIT_VALUE, vdv_limit=VDV_LIMIT_VALUE,
            title="Speed plans on the route: speeds, daily exposure A(8) and VDV, trips per day")
        if self.codesign:
            figs["codesign"] = plots.codesign_figure(
                self._codesign_designs(), exposure_limit=EXPOSURE_LIMIT_VALUE,
                bounds={"spring_stiffness": (self.stiffness.min(), self.stiffness.max()),
                        "damping": (self.damping.min(), self.damping.max())},
                title="Suspension + speed co-design (front corner, the route)")
        return figs

    def _grid_cloud(self):
        import pandas as pd

        cs, ds = np.meshgrid(self.stiffness, self.damping, indexing="ij")
        return pd.DataFrame({"spring_stiffness": cs.ravel(), "damping": ds.ravel(),
                             "sprung_accel_rms": self.grid_rms["sprung_accel"].ravel(),
                             "tyre_force_rms": self.grid_rms["tyre_force"].ravel()})

    def _all_plans(self) -> dict:
        plans = dict(self.plans)
        if self.optimised_plan is not None:
            plans[OPTIMISED] = self.optimised_plan
        if self.vdv_plan is not None:
            plans[OPTIMISED_VDV] = self.vdv_plan
        return plans

    def _codesign_designs(self) -> dict:
        """label -> {spring_stiffness, damping, speeds_kmh, trips_per_day, exposure_a8, ...}."""
        front = self.vehicle.front
        ref = self.optimised_plan if self.optimised_plan is not None else self.reference_plan
        out = {CODESIGN_OWN: {"spring_stiffness": front.spring_stiffness,
                              "damping": front.damping, **_plan_summary(ref)}}
        for label, cd in (self.codesign or {}).items():
            d = _plain(cd)
            out[label] = {**d, "spring_stiffness": float(_get(cd, "spring_stiffness")),
                          "damping": float(_get(cd, "damping")),
                          "trips_per_day": float(_get(cd, "trips_per_day")),
                          "exposure_a8": d.get("exposure_a8", _get(cd, "exposure")),
                          "speeds_kmh": _plain(_get(cd, "speeds_kmh"))}
        return out

    def tables(self) -> dict:
        """name -> pandas DataFrame (written as CSV by :func:`write_report`)."""
        import pandas as pd

        rows = []
        for corner in _CORNERS:
            nf, md = self.natural_frequencies[corner], self.modes[corner]
            row = {"corner": corner, "bounce_hz": nf["bounce_hz"], "hop_hz": nf["hop_hz"]}
            for mode in ("bounce", "hop"):
                for key in ("natural_hz", "damped_hz", "damping_ratio"):
                    row[f"{mode}_mode_{key}"] = md[mode][key]
            rows.append(row)
        tables = {"natural_frequencies": pd.DataFrame(rows)}
        grid = self._grid_cloud()
        grid["travel_rms"] = self.grid_rms["travel"].ravel()
        tables["rms_vs_damping"] = grid
        tables["optimal_damping"] = self.optimal_damping
        if self.continuous_optima is not None:
            tables["optimal_damping_continuous"] = self.continuous_optima
        if self.pareto is not None:
            tables["pareto_front"] = _pareto_frame(self.pareto)
            tables["mean_optimal_points"] = self.mean_optimal_points
        curves = {"speed_kmh": self.speed_kmh}
        curves.update({f"{k}_weighted_rms": v for k, v in self.speed_curves.items()})
        tables["weighted_rms_vs_speed"] = pd.DataFrame(curves)
        prow = []
        for label, plan in self._all_plans().items():
            p = _plan_summary(plan)
            for seg in self.route.names:
                prow.append({"plan": label, "segment": seg,
                             "speed_kmh": p["speeds_kmh"][seg],
                             "weighted_rms": p.get("segment_weighted_rms", {}).get(seg),
                             "hours_per_day": p.get("segment_hours", {}).get(seg),
                             "tyre_force_ratio": p.get("segment_tyre_force_ratio", {}).get(seg),
                             "travel_rms": p.get("segment_travel_rms", {}).get(seg),
                             "plan_exposure_a8": p["exposure_a8"],
                             "plan_trips_per_day": p["trips_per_day"],
                             "plan_vdv_estimate": p.get("vdv_estimate")})
        tables["speed_plans"] = pd.DataFrame(prow)
        if self.codesign:
            crow = []
            for label, d in self._codesign_designs().items():
                row = {"design": label, "spring_stiffness": d["spring_stiffness"],
                       "damping": d["damping"], "trips_per_day": d["trips_per_day"],
                       "exposure_a8": d.get("exposure_a8")}
                row.update({f"speed_{k}_kmh": v for k, v in d["speeds_kmh"].items()})
                crow.append(row)
            tables["codesign"] = pd.DataFrame(crow)
        return tables

    def summary(self) -> dict:
        """The JSON summary (see ``summary.json``)."""
        opt = self.optimal_damping
        out = {
            "suspopt_version": __version__,
            "study": "suspopt reference study (report Tasks 1-3)",
            "natural_frequencies": _plain(self.natural_frequencies),
            "modes": _plain(self.modes),
            "task2": {"road": {"severity": float(TASK2_ROAD.severity),
                               "waviness": float(TASK2_ROAD.waviness)},
                      "speed_kmh": TASK2_SPEED_KMH, "corner": "front",
                      "rms": _plain(self.task2_rms),
                      "rms_report_grid": _plain(self.task2_rms_report_grid)},
            "optimal_damping": _plain(opt),
            "reference_plan": _plan_summary(self.reference_plan),
            "hand_plans": {k: _plan_summary(v) for k, v in self.plans.items()
                           if k != AT_LIMIT},
            "optimised_plan": None,
            "exposure_limit": EXPOSURE_LIMIT_VALUE,
        }
        if self.continuous_optima is not None:
            out["optimal_damping_continuous"] = _plain(self.continuous_optima)
        if self.optimised_plan is not None:
            out["optimised_plan"] = _plan_summary(self.optimised_plan,
                                                  _get(self.optimised_plan, "certificate"))
        if self.vdv_plan is not None:
            out["optimised_plan_vdv"] = {
                "vdv_limit": VDV_LIMIT_VALUE,
                **_plan_summary(self.vdv_plan, _get(self.vdv_plan, "certificate"))}
        if self.pareto is not None:
            out["pareto"] = {"n_points": int(len(_pareto_frame(self.pareto))),
                             "knee": _plain(self.pareto_knee),
                             "mean_optimal_points": _plain(self.mean_optimal_points)}
        if self.codesign:
            designs = self._codesign_designs()
            for key, label in (("codesign", CODESIGN_FREE), ("codesign_travel_limited",
                                                              CODESIGN_TRAVEL)):
                if label in designs:
                    out[key] = designs[label]
            if "codesign_travel_limited" in out:
                out["codesign_travel_limited"]["travel_rms_limit"] = self.codesign_travel_limit
        out["notes"] = list(self.notes)
        return out


def _pareto_frame(front):
    import pandas as pd

    if isinstance(front, pd.DataFrame):
        return front
    for attr in ("to_frame", "to_dataframe"):
        if hasattr(front, attr):
            return getattr(front, attr)()
    for attr in ("frame", "df", "data"):
        if isinstance(getattr(front, attr, None), pd.DataFrame):
            return getattr(front, attr)
    cols = ("spring_stiffness", "damping", "sprung_accel_rms", "tyre_force_rms", "travel_rms")
    return pd.DataFrame({c: np.asarray(front[c]) for c in cols if _has_col(front, c)})


def _has_col(front, c) -> bool:
    try:
        front[c]
        return True
    except (KeyError, TypeError, IndexError):
        return False


# ---------------------------------------------------------------------------------------------
def _progress(total, enabled):
    from tqdm.auto import tqdm

    return tqdm(total=total, desc="suspopt report", unit="step", file=sys.stderr,
                disable=not enabled, leave=False, dynamic_ncols=True)


_STEPS = ("modes and transfer functions", "response PSDs", "damping study",
          "continuous optimal damping", "Pareto front", "weighted rms against speed",
          "speed plans", "optimised speed plan", "co-design")


def run_study(vehicle: Vehicle | None = None, route: Route | None = None,
              progress: bool = False, _bar=None) -> Study:
    """Compute the reference study on ``vehicle`` and ``route``.

    Parameters
    ----------
    vehicle : Vehicle, optional
        Default :func:`suspopt.reference_car`.
    route : Route, optional
        Default :func:`suspopt.reference_route`.
    progress : bool
        Show a tqdm bar on stderr.

    Returns
    -------
    Study
    """
    import pandas as pd

    from .quarter_car import frequency_response, modes, natural_frequencies
    from .spectral import FrequencyGrid, response_psd, rms

    vehicle = reference_car() if vehicle is None else vehicle
    route = reference_route() if route is None else route
    if not isinstance(vehicle, Vehicle):
        raise SuspoptError(f"vehicle must be a Vehicle, got {type(vehicle).__name__}")
    if not isinstance(route, Route):
        raise SuspoptError(f"route must be a Route, got {type(route).__name__}")
    own_bar = _bar is None
    bar = _progress(len(_STEPS), progress) if own_bar else _bar
    notes = []

    def step(name):
        _checkpoint()
        bar.set_postfix_str(name)

    try:
        corners = {c: vehicle.corner(c) for c in _CORNERS}
        qc = corners["front"]
        report_grid = FrequencyGrid.uniform(0.1, 50.0, 0.01)

        # Task 1: natural frequencies, modes, transfer functions (one batch of 2 corners)
        step(_STEPS[0])
        nf = {c: natural_frequencies(q) for c, q in corners.items()}
        md = {c: modes(q) for c, q in corners.items()}
        tf_f = np.geomspace(0.1, 50.0, 1500)
        both = _stack([corners[c] for c in _CORNERS])
        tfs = {}
        for output in _TF_OUTPUTS:
            h = np.asarray(frequency_response(both, tf_f, output))
            tfs[output] = {c: h[i] for i, c in enumerate(_CORNERS)}
        bar.update()

        # Task 2.1: response PSDs and rms at 80 km/h
        step(_STEPS[1])
        v2 = TASK2_SPEED_KMH * KMH
        psd_f = report_grid.freq_hz
        psds = {o: response_psd(qc, TASK2_ROAD, v2, o, psd_f)
                for o in ("sprung_accel", "tyre_force")}
        r_acc = rms(qc, TASK2_ROAD, v2, ("sprung_accel", "tyre_force", "travel"))
        r_acc_grid = rms(qc, TASK2_ROAD, v2, ("sprung_accel", "tyre_force", "travel"),
                         grid=report_grid)
        bar.update()

        # Task 2.2: rms against damping, one batched call on the report's rule
        step(_STEPS[2])
        stiff = np.asarray(TASK2_STIFFNESS_FACTORS) * vehicle.front.spring_stiffness
        damp = TASK2_DAMPING
        batch = qc.replace(spring_stiffness=stiff[:, None], damping=damp[None, :])
        grid_rms = rms(batch, TASK2_ROAD, v2, ("sprung_accel", "tyre_force", "travel"),
                       grid=report_grid)
        comfort = damp[np.argmin(grid_rms["sprung_accel"], axis=1)]
        grip = damp[np.argmin(grid_rms["tyre_force"], axis=1)]
        opt = pd.DataFrame({"spring_stiffness": stiff, "comfort_damping_grid": comfort,
                            "grip_damping_grid": grip, "mean_damping_grid": (comfort + grip) / 2})
        bar.update()

        # Task 2.2: continuous optima (suspopt.pareto.optimal_damping)
        step(_STEPS[3])
        continuous = None
        if _available("pareto", "optimal_damping"):
            continuous, at_grid, msgs = _continuous_optima(qc, v2, stiff,
                                                           (damp.min(), damp.max()))
            notes.extend(msgs)
            opt["comfort_damping_continuous"] = at_grid["sprung_accel"]
            opt["grip_damping_continuous"] = at_grid["tyre_force"]
        else:
            notes.append("suspopt.pareto.optimal_damping is not available: Fig. 9 shows the "
                         "damping-grid optima only")
        bar.update()

        # Pareto front (suspopt.pareto.pareto_front) and the report's mean-optimal points
        step(_STEPS[4])
        means = qc.replace(spring_stiffness=stiff, damping=opt["mean_damping_grid"].to_numpy())
        r_mean = rms(means, TASK2_ROAD, v2, ("sprung_accel", "tyre_force", "travel"))
        mean_points = pd.DataFrame({"spring_stiffness": stiff,
                                    "damping": opt["mean_damping_grid"].to_numpy(),
                                    "sprung_accel_rms": r_mean["sprung_accel"],
                                    "tyre_force_rms": r_mean["tyre_force"],
                                    "travel_rms": r_mean["travel"]})
        reference_point = {"spring_stiffness": float(qc.spring_stiffness),
                           "damping": float(qc.damping),
                           "sprung_accel_rms": r_acc["sprung_accel"],
                           "tyre_force_rms": r_acc["tyre_force"],
                           "travel_rms": r_acc["travel"]}
        front = knee = None
        if _available("pareto", "pareto_front"):
            front, knee = _pareto(qc, v2, (stiff.min(), stiff.max()), (damp.min(), damp.max()))
            if not getattr(front, "success", True):
                notes.append(f"the Pareto front solver reports: {getattr(front, 'message', '')}")
        else:
            notes.append("suspopt.pareto.pareto_front is not available: no Pareto figure")
        bar.update()

        # Task 3: weighted rms against speed, per segment (one batched call each)
        step(_STEPS[5])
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
        bar.update()

        # Task 3.1 / 3.2: the plan at the speed limits and the report's hand plans
        step(_STEPS[6])
        plans = {AT_LIMIT: evaluate_speeds(
            qc, route, {s.name: s.speed_limit / KMH for s in route.segments})}
        for label, speeds in HAND_PLANS.items():
            if _fits(route, speeds):
                plans[label] = evaluate_speeds(qc, route, speeds)
        if len(plans) == 1:
            notes.append("the report's hand plans (Tables 4-5) need the reference route's "
                         "segments smooth/rough/very_rough within their limits: not shown")
        bar.update()

        step(_STEPS[7])
        optimised = vdv_plan = None
        if _available("trips", "optimise_speeds"):
            try:
                optimised = _optimise(qc, route)
                if not getattr(optimised, "success", True):
                    notes.append("the speed optimiser reports: "
                                 f"{getattr(optimised, 'message', '')}")
            except SuspoptError as exc:
                notes.append(f"no optimised speed plan: {exc}")
            try:
                vdv_plan = _optimise(qc, route, vdv_limit=VDV_LIMIT_VALUE)
                if not getattr(vdv_plan, "success", True):
                    notes.append("the speed optimiser (with the VDV limit) reports: "
                                 f"{getattr(vdv_plan, 'message', '')}")
            except SuspoptError as exc:
                notes.append(f"no speed plan under the VDV limit: {exc}")
        else:
            notes.append("suspopt.trips.optimise_speeds is not available: no optimised plan")
        bar.update()

        step(_STEPS[8])
        codesign, travel_limit = None, None
        if _available("trips", "codesign"):
            # the travel the car's own suspension needs on its worst segment, driven at
            # its optimised speeds: the co-design may not need more
            own = optimised if optimised is not None else plans[AT_LIMIT]
            travel_limit = max(own.segment_travel_rms.values())
            try:
                codesign = {
                    CODESIGN_FREE: _codesign(vehicle, route, (stiff.min(), stiff.max()),
                                             (damp.min(), damp.max())),
                    CODESIGN_TRAVEL: _codesign(vehicle, route, (stiff.min(), stiff.max()),
                                               (damp.min(), damp.max()),
                                               travel_rms_limit=travel_limit)}
            except SuspoptError as exc:
                codesign = None
                notes.append(f"no co-design: {exc}")
            for label, res in (codesign or {}).items():
                if not getattr(res, "success", True):
                    notes.append(f"{label}: the solver reports: {getattr(res, 'message', '')}")
        else:
            notes.append("suspopt.trips.codesign is not available: no co-design section")
        bar.update()
    finally:
        if own_bar:
            bar.close()

    return Study(
        vehicle=vehicle, route=route, natural_frequencies=nf, modes=md,
        tf_f_hz=tf_f, transfer_functions=tfs, psd_f_hz=psd_f, psds=psds,
        task2_rms=r_acc, task2_rms_report_grid=r_acc_grid,
        stiffness=stiff, damping=damp, grid_rms=grid_rms, optimal_damping=opt,
        continuous_optima=continuous, pareto=front, pareto_knee=knee,
        mean_optimal_points=mean_points, reference_point=reference_point,
        speed_kmh=speeds_kmh, speed_curves=curves, plans=plans,
        optimised_plan=optimised, vdv_plan=vdv_plan, codesign=codesign,
        codesign_travel_limit=travel_limit,
        notes=notes)


def _fits(route: Route, speeds: Mapping) -> bool:
    if set(speeds) != set(route.names):
        return False
    return all(speeds[s.name] <= s.speed_limit / KMH * (1 + 1e-12) for s in route.segments)


# -- adapters to the optimisers (their modules land separately) --------------------------------
def _continuous_optima(qc, speed, stiffness, bounds):
    """Continuous optimal damping over a fine stiffness axis and at the grid stiffnesses."""
    import pandas as pd

    from .pareto import optimal_damping

    fine = np.linspace(stiffness.min(), stiffness.max(), 31)
    allc = np.concatenate([fine, stiffness])
    batch = qc.replace(spring_stiffness=allc)
    res, msgs = {}, []
    for objective in ("sprung_accel", "tyre_force"):
        r = optimal_damping(batch, TASK2_ROAD, speed, objective=objective, bounds=bounds)
        res[objective] = np.asarray(r.damping, dtype=float).reshape(allc.shape)
        if not getattr(r, "success", True):
            msgs.append(f"optimal damping for {objective}: {getattr(r, 'message', '')}")
    n = fine.size
    cont = pd.DataFrame({"spring_stiffness": fine, "sprung_accel": res["sprung_accel"][:n],
                         "tyre_force": res["tyre_force"][:n]})
    at_grid = {k: v[n:] for k, v in res.items()}
    return cont, at_grid, msgs


def _pareto(qc, speed, stiff_bounds, damp_bounds):
    from .pareto import pareto_front

    front = pareto_front(qc, TASK2_ROAD, speed,
                         bounds={"spring_stiffness": tuple(map(float, stiff_bounds)),
                                 "damping": tuple(map(float, damp_bounds))},
                         objectives=("sprung_accel", "tyre_force"))
    knee = front.knee() if hasattr(front, "knee") else None
    return front, knee


def _optimise(qc, route, vdv_limit=None):
    from .trips import optimise_speeds

    return optimise_speeds(qc, route, exposure_limit=EXPOSURE_LIMIT_VALUE, vdv_limit=vdv_limit)


def _codesign(vehicle, route, stiff_bounds, damp_bounds, travel_rms_limit=None):
    from .trips import codesign

    return codesign(vehicle, route, axle="front",
                    bounds={"spring_stiffness": tuple(map(float, stiff_bounds)),
                            "damping": tuple(map(float, damp_bounds))},
                    exposure_limit=EXPOSURE_LIMIT_VALUE, travel_rms_limit=travel_rms_limit)


# ---------------------------------------------------------------------------------------------
def _fmt(x, digits=4):
    if x is None:
        return ""
    if isinstance(x, float | np.floating):
        if not math.isfinite(x):
            return ""
        if x == 0 or 1e-3 <= abs(x) < 1e9:
            return np.format_float_positional(x, precision=digits, unique=False,
                                              fractional=False, trim="-")
        return f"{x:.{digits}g}"
    return str(x)


def _sci(x: float) -> str:
    """1e-05 -> '1e-5', 2.5e-06 -> '2.5e-6'."""
    m, e = f"{x:.3g}".split("e") if "e" in f"{x:.3g}" else (f"{x:.3g}", None)
    return m if e is None else f"{m}e{int(e)}"


def _md_table(df, digits=5, max_rows=None) -> str:
    rows = df if max_rows is None else df.head(max_rows)
    head = "| " + " | ".join(map(str, df.columns)) + " |"
    sep = "| " + " | ".join("---" for _ in df.columns) + " |"
    body = ["| " + " | ".join(_fmt(v, digits) for v in row) + " |"
            for row in rows.itertuples(index=False)]
    more = [] if max_rows is None or len(df) <= max_rows else [
        f"\n*({len(df) - max_rows} more rows in the CSV file)*"]
    return "\n".join([head, sep, *body, *more])


def _html_table(df, digits=5, max_rows=None) -> str:
    rows = df if max_rows is None else df.head(max_rows)
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in df.columns)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(_fmt(v, digits))}</td>" for v in row)
                   + "</tr>" for row in rows.itertuples(index=False))
    more = ("" if max_rows is None or len(df) <= max_rows else
            f"<p><em>({len(df) - max_rows} more rows in the CSV file)</em></p>")
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>{more}"


def _sections(study: Study, figure_files: dict, table_files: dict) -> list[dict]:
    """Report sections: title, text (with computed numbers), figure file, table name."""
    nf, md = study.natural_frequencies, study.modes
    opt = study.optimal_damping
    ref = _plan_summary(study.reference_plan)
    secs = []
    f, r = nf["front"], nf["rear"]
    secs.append(dict(
        title="Natural frequencies and modes (Task 1.4, report Table 1)",
        text=(f"The front corner bounces at {f['bounce_hz']:.4f} Hz and hops at "
              f"{f['hop_hz']:.4f} Hz; the rear at {r['bounce_hz']:.4f} Hz and "
              f"{r['hop_hz']:.4f} Hz (uncoupled estimates, the report's Eqs. 23-24). The "
              f"exact modes from the eigenvalues of A put the front bounce at "
              f"{md['front']['bounce']['natural_hz']:.4f} Hz with damping ratio "
              f"{md['front']['bounce']['damping_ratio']:.3f} and the front wheel hop at "
              f"{md['front']['hop']['natural_hz']:.4f} Hz with damping ratio "
              f"{md['front']['hop']['damping_ratio']:.3f}."),
        table="natural_frequencies"))
    names = {"sprung_accel": "body acceleration", "travel": "suspension travel",
             "tyre_force": "dynamic tyre force"}
    for k, output in enumerate(_TF_OUTPUTS):
        parts = []
        for corner in _CORNERS:
            h = np.abs(study.transfer_functions[output][corner])
            i = int(np.argmax(h))
            fpk = float(study.tf_f_hz[i])
            near = min(("bounce", "wheel hop"), key=lambda m, c=corner, f=fpk: abs(np.log(
                f / nf[c]["bounce_hz" if m == "bounce" else "hop_hz"])))
            parts.append(f"the {corner} corner's {'magnitude peaks ' if not parts else ''}at "
                         f"{fpk:.2f} Hz ({20 * np.log10(h[i]):.1f} "
                         f"dB, nearest its {near} frequency)")
        secs.append(dict(
            title=f"Transfer function to {names[output]} (report Fig. {3 + k})",
            text=(f"Magnitude in dB of the transfer function from road displacement to "
                  f"{names[output]}, front and rear corners; dashed and dotted lines mark the "
                  f"bounce and wheel-hop frequencies of Table 1. {parts[0][0].upper()}"
                  f"{parts[0][1:]}, {parts[1]}."),
            figure=figure_files[f"fig{3 + k}_transfer_{output}"]))
    ra, rt = study.task2_rms, study.task2_rms_report_grid
    secs.append(dict(
        title="Response PSDs on the Task 2 road (report Fig. 6)",
        text=(f"At {TASK2_SPEED_KMH:g} km/h on the report's Task 2 road (Phi = "
              f"{_sci(float(TASK2_ROAD.severity))}, w = {float(TASK2_ROAD.waviness):g}) "
              f"the front corner's rms body acceleration is "
              f"{ra['sprung_accel']:.4f} m/s² and its rms dynamic tyre force "
              f"{ra['tyre_force']:.1f} N (Gauss-Legendre rule; the report's Riemann rule "
              f"gives {rt['sprung_accel']:.4f} m/s² and {rt['tyre_force']:.1f} N)."),
        figure=figure_files["fig6_response_psd"]))
    i1 = int(np.argmin(np.abs(study.stiffness - study.vehicle.front.spring_stiffness)))
    for key, output, fig_no, what in (("comfort_damping_grid", "sprung_accel", 7,
                                       "body acceleration"),
                                      ("grip_damping_grid", "tyre_force", 8, "tyre force")):
        vals = study.grid_rms[output]
        lo, hi = float(vals.min()), float(vals.max())
        unit = "m/s²" if output == "sprung_accel" else "N"
        secs.append(dict(
            title=f"rms {what} against damping (report Fig. {fig_no})",
            text=(f"One curve per spring stiffness ({study.stiffness.min():,.0f} to "
                  f"{study.stiffness.max():,.0f} N/m) over damping "
                  f"{study.damping.min():.0f}:{study.damping[1] - study.damping[0]:.0f}:"
                  f"{study.damping.max():.0f} Ns/m on the report's Riemann rule; rms {what} "
                  f"ranges from {lo:.4g} to {hi:.4g} {unit}. At the car's own stiffness "
                  f"({study.stiffness[i1]:,.0f} N/m) the minimum lies at "
                  f"{opt[key].iloc[i1]:.0f} Ns/m."),
            figure=figure_files[f"fig{fig_no}_rms_{'accel' if fig_no == 7 else 'tyre_force'}"
                                f"_vs_damping"]))
    txt = (f"Damping that minimises rms body acceleration rises from "
           f"{opt['comfort_damping_grid'].iloc[0]:.0f} to "
           f"{opt['comfort_damping_grid'].iloc[-1]:.0f} Ns/m over the stiffness range; "
           f"damping that minimises rms tyre force from {opt['grip_damping_grid'].iloc[0]:.0f} "
           f"to {opt['grip_damping_grid'].iloc[-1]:.0f} Ns/m. The green points are the "
           f"report's compromise, the mean of the two grid optima (Table 2).")
    if "comfort_damping_continuous" in opt:
        dev = float(np.max(np.abs(opt["comfort_damping_continuous"]
                                  - opt["comfort_damping_grid"])))
        dev2 = float(np.max(np.abs(opt["grip_damping_continuous"] - opt["grip_damping_grid"])))
        txt += (f" The continuous optimiser (dashed) differs from the 100 Ns/m grid by at "
                f"most {dev:.0f} Ns/m for comfort and {dev2:.0f} Ns/m for grip.")
    secs.append(dict(title="Optimal damping against spring stiffness (report Table 2, Fig. 9)",
                     text=txt, figure=figure_files["fig9_optimal_damping"],
                     table="optimal_damping"))
    if study.pareto is not None:
        pf = _pareto_frame(study.pareto)
        knee = study.pareto_knee
        txt = (f"{len(pf)} non-dominated designs trade rms body acceleration "
               f"{pf['sprung_accel_rms'].min():.4f}-{pf['sprung_accel_rms'].max():.4f} m/s² "
               f"against rms tyre force {pf['tyre_force_rms'].min():.1f}-"
               f"{pf['tyre_force_rms'].max():.1f} N.")
        if knee is not None:
            txt += (f" The knee is at c_s = {float(_get_any(knee, 'spring_stiffness')):,.0f} "
                    f"N/m, d_s = {float(_get_any(knee, 'damping')):.0f} Ns/m "
                    f"({float(_get_any(knee, 'sprung_accel_rms')):.4f} m/s², "
                    f"{float(_get_any(knee, 'tyre_force_rms')):.1f} N).")
        cs_lo, cs_hi = pf["spring_stiffness"].min(), pf["spring_stiffness"].max()
        if "travel_rms" in pf:
            on_bound = cs_hi <= study.stiffness.min() * (1 + 1e-6)
            span = (f"stays at {cs_lo:,.0f} N/m" if cs_hi - cs_lo <= 1e-6 * cs_hi
                    else f"runs {cs_lo:,.0f}-{cs_hi:,.0f} N/m")
            txt += (f" Along it the spring stiffness {span}"
                    + (" (the softest spring allowed: a softer spring helps both comfort "
                       "and grip)" if on_bound else "")
                    + f" and the damping {pf['damping'].min():.0f}-{pf['damping'].max():.0f}"
                    f" Ns/m; the price is suspension travel, {1000 * pf['travel_rms'].min():.1f}"
                    f"-{1000 * pf['travel_rms'].max():.1f} mm rms against "
                    f"{1000 * study.reference_point['travel_rms']:.1f} mm for the car's own "
                    "setting (neither objective sees the bump stops).")
        dom = _dominated_count(pf, study.mean_optimal_points)
        txt += (f" Of the report's {len(study.mean_optimal_points)} mean-optimal settings, "
                f"{dom} lie off the front (another design is better in both).")
        secs.append(dict(title="Comfort / grip Pareto front", text=txt,
                         figure=figure_files["pareto_front"], table="pareto_front"))
    worst = max(study.route.segments, key=lambda s: study.speed_curves[s.name][-1])
    secs.append(dict(
        title="Weighted rms acceleration against speed (Task 3)",
        text=(f"Wk-weighted rms body acceleration per road type against speed. At its limit "
              f"of {worst.speed_limit / KMH:.0f} km/h the {worst.name} segment reaches "
              f"{ref['segment_weighted_rms'][worst.name]:.3f} m/s², against the exposure "
              f"limit value {EXPOSURE_LIMIT_VALUE:g} m/s² (an A(8) limit: the day's average "
              f"matters, not each segment)."),
        figure=figure_files["weighted_rms_vs_speed"]))
    txt = (f"With every segment at its speed limit the car drives "
           f"{ref['trips_per_day']:.2f} trips per day at A(8) = {ref['exposure_a8']:.4f} m/s²"
           f" ({'above' if ref['exposure_a8'] > EXPOSURE_LIMIT_VALUE else 'within'} the "
           f"{EXPOSURE_LIMIT_VALUE:g} m/s² limit; the report's Eq. 27).")
    hand = {k: _plan_summary(v) for k, v in study.plans.items() if k != AT_LIMIT}
    for label, p in hand.items():
        desc = _HAND_PLAN_TEXT.get(label, label)
        txt += (f" {desc[0].upper() + desc[1:]} drives {p['trips_per_day']:.2f} trips at "
                f"A(8) = {p['exposure_a8']:.3f} m/s².")
    if study.optimised_plan is not None:
        op = _plan_summary(study.optimised_plan)
        sp = ", ".join(f"{k} {v:.1f}" for k, v in op["speeds_kmh"].items())
        txt += (f" The optimised plan ({sp} km/h) drives {op['trips_per_day']:.2f} trips per "
                f"day at A(8) = {op['exposure_a8']:.4f} m/s²")
        best_hand = max(hand.items(), key=lambda kv: kv[1]["trips_per_day"], default=None)
        if best_hand is not None:
            gain = op["trips_per_day"] - best_hand[1]["trips_per_day"]
            which = best_hand[0].replace("report", "the report's")
            txt += (f", {gain:.2f} more than {which} "
                    f"({100 * gain / best_hand[1]['trips_per_day']:+.1f} %)")
        cert = _get(study.optimised_plan, "certificate")
        if cert:
            txt += f"; it is {_proof_text(cert)}"
        txt += "."
        if op.get("vdv_estimate") is not None:
            over = op["vdv_estimate"] > VDV_LIMIT_VALUE
            txt += (f" The A(8) limit is the criterion optimised; by the directive's other "
                    f"measure the plan's estimated VDV (1.4 a_w T^(1/4), fourth-power dose) "
                    f"is {op['vdv_estimate']:.1f} m/s^1.75, "
                    + ("above" if over else "within")
                    + f" the {VDV_LIMIT_VALUE:g} m/s^1.75 VDV limit value"
                    + (": a short stretch driven fast at a high a_w is cheap in A(8) (a "
                       "second power) but not in VDV (a fourth power)." if over else "."))
    if study.vdv_plan is not None:
        vp = _plan_summary(study.vdv_plan)
        sp = ", ".join(f"{k} {v:.1f}" for k, v in vp["speeds_kmh"].items())
        proof = _proof_text(_get(study.vdv_plan, "certificate") or {})
        txt += (f" Optimised under both of the directive's daily limits (A(8) <= "
                f"{EXPOSURE_LIMIT_VALUE:g} m/s² and eVDV <= {VDV_LIMIT_VALUE:g} m/s^1.75), the "
                f"plan is {sp} km/h: {vp['trips_per_day']:.2f} trips per day at A(8) = "
                f"{vp['exposure_a8']:.3f} m/s² and eVDV = {vp['vdv_estimate']:.1f} m/s^1.75"
                f"; it is {proof}.")
    secs.append(dict(title="Speed plans (report Tables 3-5 and the optimiser)", text=txt,
                     figure=figure_files["speed_plans"], table="speed_plans"))
    if study.codesign:
        d = study._codesign_designs()
        own = d[CODESIGN_OWN]
        txt = (f"With its own front suspension ({own['spring_stiffness']:,.0f} N/m, "
               f"{own['damping']:.0f} Ns/m) and optimised speeds the car drives "
               f"{own['trips_per_day']:.3f} trips per day.")
        free = d.get(CODESIGN_FREE)
        if free is not None:
            edge = _edges(free, study.stiffness, study.damping)
            txt += (f" Choosing the suspension with the speeds (within "
                    f"{study.stiffness.min():,.0f}-{study.stiffness.max():,.0f} N/m and "
                    f"{study.damping.min():.0f}-{study.damping.max():.0f} Ns/m) gives "
                    f"c_s = {free['spring_stiffness']:,.0f} N/m, d_s = {free['damping']:.0f} "
                    f"Ns/m{edge} and {free['trips_per_day']:.3f} trips per day at A(8) = "
                    f"{free['exposure_a8']:.3f} m/s²; its worst segment needs "
                    f"{1000 * max(free['segment_travel_rms'].values()):.1f} mm rms travel"
                    + _grip_text(free, own) + ".")
        lim = d.get(CODESIGN_TRAVEL)
        if lim is not None:
            edge = _edges(lim, study.stiffness, study.damping)
            txt += (f" Allowing no more rms travel than the car's own suspension needs on its "
                    f"worst segment ({1000 * study.codesign_travel_limit:.1f} mm) gives "
                    f"c_s = {lim['spring_stiffness']:,.0f} N/m, d_s = {lim['damping']:.0f} "
                    f"Ns/m{edge} and {lim['trips_per_day']:.3f} trips per day "
                    f"({lim['trips_per_day'] - own['trips_per_day']:+.3f} against the own "
                    "suspension)" + _grip_text(lim, own) + ".")
        secs.append(dict(title="Suspension + speed co-design", text=txt,
                         figure=figure_files["codesign"], table="codesign"))
    return secs


def _proof_text(cert) -> str:
    """What a plan's certificate proves, as words for the page."""
    gap = _get(cert, "relative_gap")
    if _get(cert, "global") and gap is not None and math.isfinite(float(gap)):
        return (f"a certified global optimum (relative duality gap {float(gap):.1e}, details "
                "in summary.json)")
    if _get(cert, "global"):
        return ("reported by the solver as the global optimum of the convex program, but "
                "without a finite duality gap (see the certificate in summary.json)")
    return (f"not proven global ({_get(cert, 'method', 'see summary.json')}; certificate in "
            "summary.json)")


def _grip_text(design, own) -> str:
    """', with rms tyre force up to X of the static wheel load (own suspension: Y)'."""
    try:
        mine = max(design["segment_tyre_force_ratio"].values())
        theirs = max(own["segment_tyre_force_ratio"].values())
    except (KeyError, TypeError, ValueError):
        return ""
    return (f", with rms dynamic tyre force up to {mine:.2f} of the static wheel load "
            f"(own suspension: {theirs:.2f}; road holding "
            + ("worse" if mine > theirs * (1 + 1e-9) else "no worse") + ")")


def _edges(design, stiffness, damping) -> str:
    """' (on the lower stiffness bound, ...)' when a design sits on its search box."""
    hits = []
    for key, arr, name in (("spring_stiffness", stiffness, "stiffness"),
                           ("damping", damping, "damping")):
        v = float(design[key])
        if abs(v - arr.min()) <= 1e-6 * arr.min():
            hits.append(f"lower {name} bound")
        elif abs(v - arr.max()) <= 1e-6 * arr.max():
            hits.append(f"upper {name} bound")
    return f" (on the {' and '.join(hits)})" if hits else ""


def _get_any(obj, name):
    if isinstance(obj, Mapping):
        return obj[name]
    try:
        return obj[name]
    except (KeyError, TypeError, IndexError):
        return getattr(obj, name)


def _dominated_count(front, points) -> int:
    """How many ``points`` some design of ``front`` beats in both objectives."""
    fx, fy = front["sprung_accel_rms"].to_numpy(), front["tyre_force_rms"].to_numpy()
    n = 0
    for x, y in zip(points["sprung_accel_rms"], points["tyre_force_rms"], strict=True):
        if np.any((fx <= x) & (fy <= y) & ((fx < x) | (fy < y))):
            n += 1
    return n


_TABLE_NOTES = {
    "natural_frequencies": "natural frequencies (Eqs. 23-24) and exact modes [Hz, -]",
    "rms_vs_damping": "Task 2 design grid: rms acceleration [m/s^2], tyre force [N], travel [m]",
    "optimal_damping": "optimal damping per stiffness, grid and continuous [Ns/m]",
    "optimal_damping_continuous": "continuous optimal damping on a fine stiffness axis [Ns/m]",
    "pareto_front": "comfort/grip Pareto front [N/m, Ns/m, m/s^2, N, m]",
    "mean_optimal_points": "the report's mean-optimal settings evaluated [N/m, Ns/m, m/s^2, N, m]",
    "weighted_rms_vs_speed": "Wk-weighted rms acceleration per segment against speed [km/h, m/s^2]",
    "speed_plans": "speed plans per segment [km/h, m/s^2, h, -, m] with A(8) and trips",
    "codesign": "co-designed suspension and speeds [N/m, Ns/m, -, m/s^2, km/h]",
}


def _shown(df):
    """The columns worth showing on the page: those that vary (all of them in the CSV)."""
    keep = [c for c in df.columns
            if df[c].dtype == object or df[c].nunique(dropna=False) > 1 or len(df) == 1
            or c.endswith("_rms") or c in ("spring_stiffness", "damping")]
    return df[keep]


def _markdown(study, sections, files, tables) -> str:
    v, rt = study.vehicle, study.route
    lines = ["# suspopt report", "",
             f"suspopt {__version__}: the reference study (report Tasks 1-3) on a car with "
             f"front {v.front.spring_stiffness:,.0f} N/m / {v.front.damping:,.0f} Ns/m and rear "
             f"{v.rear.spring_stiffness:,.0f} N/m / {v.rear.damping:,.0f} Ns/m per wheel, "
             f"on a {rt.length / 1000:.0f} km route ({', '.join(rt.names)}) driven "
             f"{rt.driving_hours:g} h a day. All numbers below are computed by the model. "
             "Key results are in `summary.json`; every table is a CSV file beside this page.",
             ""]
    for s in study.notes:
        lines += [f"> Note: {s}.", ""]
    for k, sec in enumerate(sections, 1):
        lines += [f"## {k}. {sec['title']}", "", sec["text"], ""]
        if sec.get("figure"):
            lines += [f"![{sec['title']}]({sec['figure']})", ""]
        if sec.get("table"):
            name = sec["table"]
            lines += [_md_table(_shown(tables[name]), max_rows=12), "",
                      f"Table: [`{files[name]}`]({files[name]})", ""]
    lines += ["## How this was made", "",
              "Every number on this page is computed by suspopt from the car and route "
              "above: rms values by the Gauss-Legendre rule on log-spaced panels (the "
              "report's Riemann sum over 0.1:0.01:50 Hz where the page says so: Figs. 7-8 "
              "and the grid optima), speed plans by suspopt's trip optimiser (its certificate "
              "in summary.json says whether the optimum is proven global). To study "
              "another car or route:", "",
              "```", "suspopt report --vehicle car.toml --route route.toml --out DIR", "```",
              "", "## Files", ""]
    for name, fn in files.items():
        lines.append(f"- [`{fn}`]({fn}): {_TABLE_NOTES.get(name, name.replace('_', ' '))}")
    return "\n".join(lines) + "\n"


_CSS = ("body{font-family:system-ui,sans-serif;max-width:62rem;margin:2rem auto;padding:0 1rem;"
        "line-height:1.45;color:#222}img{max-width:100%;border:1px solid #ddd}"
        "table{border-collapse:collapse;font-size:.85rem;margin:.5rem 0}"
        "td,th{border:1px solid #ccc;padding:.2rem .5rem;text-align:right}"
        "th{background:#f4f4f4}.note{background:#fff7e0;padding:.4rem .8rem}")


def _html(study, sections, folder: Path, files, tables) -> str:
    out = ["<!doctype html><html><head><meta charset='utf-8'><title>suspopt report</title>",
           f"<style>{_CSS}</style></head><body><h1>suspopt report</h1>",
           f"<p>suspopt {__version__}: the reference study (report Tasks 1-3). All numbers "
           "are computed by the model; key results are in <code>summary.json</code>.</p>"]
    for s in study.notes:
        out.append(f"<p class='note'>Note: {html.escape(s)}.</p>")
    for k, sec in enumerate(sections, 1):
        out.append(f"<h2>{k}. {html.escape(sec['title'])}</h2><p>{html.escape(sec['text'])}</p>")
        if sec.get("figure"):
            data = base64.b64encode((folder / sec["figure"]).read_bytes()).decode("ascii")
            out.append(f"<img alt='{html.escape(sec['title'])}' "
                       f"src='data:image/png;base64,{data}'>")
        if sec.get("table"):
            out.append(_html_table(_shown(tables[sec["table"]]), max_rows=12))
            out.append(f"<p>Table: <a href='{files[sec['table']]}'>{files[sec['table']]}</a></p>")
    out.append("</body></html>")
    return "\n".join(out) + "\n"


def _check_out(out: Path) -> None:
    if out.exists() and not out.is_dir():
        raise SuspoptError(f"--out {str(out)!r} is a file; give a folder for the report")
    if out.is_dir() and any(out.iterdir()) and not (out / REPORT_MARKER).is_file():
        raise SuspoptError(f"--out {str(out)!r} is a folder with other content (no "
                           f"{REPORT_MARKER}); the report replaces its folder whole, so give a "
                           "new, empty or earlier report folder")


def write_report(study: Study, out, progress: bool = False, dpi: int = 150, _folder=None,
                 _bar=None) -> dict:
    """Write ``study`` into the folder ``out`` atomically; return {kind: [file names]}.

    The folder is built under a temporary name beside ``out`` and renamed into
    place when complete; an existing report folder is replaced whole, and a
    failed or interrupted run leaves ``out`` as it was and no temporary folder.

    Written: one PNG per figure (``dpi`` >= 150), one CSV per table,
    ``report.md``, a self-contained ``index.html`` and ``summary.json``.
    """
    out = Path(out)
    if _folder is None:
        _check_out(out)
        try:
            with atomic_directory(out) as tmp:
                written = write_report(study, out, progress, dpi, _folder=tmp, _bar=_bar)
        except OSError as exc:
            raise _write_error(out, exc) from None
        return written
    folder = Path(_folder)
    figs = study.figures()
    tables = study.tables()
    own_bar = _bar is None
    bar = _progress(len(figs) + len(tables) + 1, progress) if own_bar else _bar
    if not own_bar:
        bar.total = bar.n + len(figs) + len(tables) + 1
        bar.set_postfix_str("writing figures, tables and pages")
    figure_files, table_files = {}, {}
    try:
        for name, fig in figs.items():
            _checkpoint()
            fn = f"{name}.png"
            fig.savefig(folder / fn, dpi=max(int(dpi), 150))
            figure_files[name] = fn
            bar.update()
        for name, df in tables.items():
            fn = f"{name}.csv"
            df.to_csv(folder / fn, index=False)
            table_files[name] = fn
            bar.update()
        _checkpoint()
        sections = _sections(study, figure_files, table_files)
        summary = study.summary()
        summary["files"] = {"figures": list(figure_files.values()),
                            "tables": list(table_files.values()),
                            "pages": ["report.md", "index.html"], "summary": REPORT_MARKER}
        (folder / "report.md").write_text(_markdown(study, sections, table_files, tables),
                                          encoding="utf-8")
        (folder / "index.html").write_text(_html(study, sections, folder, table_files, tables),
                                           encoding="utf-8")
        (folder / REPORT_MARKER).write_text(json.dumps(_plain(summary), indent=2,
                                                       allow_nan=False) + "\n",
                                            encoding="utf-8")
        _checkpoint()
        bar.update()
    finally:
        if own_bar:
            bar.close()
    return summary["files"]


def make_report(out="suspopt-report", vehicle: Vehicle | None = None,
                route: Route | None = None, progress: bool = False, dpi: int = 150):
    """Compute the study and write the report folder ``out`` (atomically).

    The temporary folder exists from the start, so an interruption at any point
    leaves neither ``out`` changed nor a temporary folder behind.

    Returns
    -------
    (Study, dict)
        The study and {"figures", "tables", "pages", "summary"}: file names in ``out``.
    """
    out = Path(out)
    _check_out(out)
    try:
        with atomic_directory(out) as tmp:
            bar = _progress(len(_STEPS) + 1, progress)
            try:
                study = run_study(vehicle, route, _bar=bar)
                files = write_report(study, out, dpi=dpi, _folder=tmp, _bar=bar)
            finally:
                bar.close()
    except OSError as exc:
        raise _write_error(out, exc) from None
    return study, files


def _write_error(out: Path, exc: OSError) -> SuspoptError:
    why = exc.strerror or str(exc)
    where = f" ({exc.filename})" if getattr(exc, "filename", None) else ""
    return SuspoptError(f"--out {str(out)!r}: cannot write the report folder: {why}{where}; "
                        "nothing was left behind")
