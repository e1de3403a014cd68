"""The study's figures, drawn by :mod:`suspopt.plots.figures` from a :class:`Study`."""

from __future__ import annotations

from ..metrics.iso2631 import EXPOSURE_ACTION_VALUE, EXPOSURE_LIMIT_VALUE, VDV_LIMIT_VALUE
from ..units import KMH
from .definition import AT_LIMIT, OPTIMISED, TASK2_ROAD, TASK2_SPEED_KMH, TF_OUTPUTS
from .roll_prose import roll_figures

__all__ = ["FIGURE_NAMES", "study_figures", "iter_study_figures", "half_car_figures",
           "exact_mode_marks"]

#: The figures of the report, in order (one PNG file each).
FIGURE_NAMES = ("fig3_transfer_sprung_accel", "fig4_transfer_travel",
                "fig5_transfer_tyre_force", "fig6_response_psd", "fig7_rms_accel_vs_damping",
                "fig8_rms_tyre_force_vs_damping", "fig9_optimal_damping", "pareto_front",
                "weighted_rms_vs_speed", "speed_plans", "codesign", "half_car_transfer",
                "half_car_speed_plans", "half_car_flat_ride", "roll_seat_axes",
                "roll_anti_roll_bar")


def exact_mode_marks(modes) -> dict:
    """corner -> {"bounce_hz", "hop_hz"}: the undamped natural frequencies of the exact modes
    (the eigenvalues of A, Eq. 12; :func:`suspopt.modes`), which Figs. 3-5 mark (not the
    uncoupled estimates of Eqs. 23-24, which miss the coupled bounce by ~7 %)."""
    return {c: {"bounce_hz": m["bounce"]["natural_hz"], "hop_hz": m["hop"]["natural_hz"]}
            for c, m in modes.items()}


def _task2_figures(study, plots):
    """Report Figs. 3-9 (Tasks 1 and 2): (name, Figure), each as it is built."""
    for k, output in enumerate(TF_OUTPUTS):
        yield f"fig{3 + k}_transfer_{output}", plots.transfer_function_figure(
            study.tf_f_hz, study.transfer_functions[output], output,
            natural_frequencies=exact_mode_marks(study.modes),
            title=f"Report Fig. {3 + k}: road displacement → "
                  f"{plots.OUTPUT_LABELS[output][0]} (lines: exact modes)")
    yield "fig6_response_psd", plots.response_psd_figure(
        study.psd_f_hz, study.psds, study.task2_rms,
        title=f"Report Fig. 6: response PSDs per Hz, front corner, road Φ = "
              f"{float(TASK2_ROAD.severity):g}, w = {float(TASK2_ROAD.waviness):g} at "
              f"{TASK2_SPEED_KMH:g} km/h")
    opt = study.optimal_damping
    yield "fig7_rms_accel_vs_damping", plots.rms_vs_damping_figure(
        study.damping, study.stiffness, study.grid_rms["sprung_accel"], "sprung_accel",
        optimal_damping=opt["comfort_damping_grid"],
        title="Report Fig. 7: rms sprung-mass acceleration against damping")
    yield "fig8_rms_tyre_force_vs_damping", plots.rms_vs_damping_figure(
        study.damping, study.stiffness, study.grid_rms["tyre_force"], "tyre_force",
        optimal_damping=opt["grip_damping_grid"],
        title="Report Fig. 8: rms dynamic tyre force against damping")
    yield "fig9_optimal_damping", plots.optimal_damping_figure(
        study.stiffness, opt["comfort_damping_grid"], opt["grip_damping_grid"],
        mean_damping=opt["mean_damping_grid"], continuous=study.continuous_optima,
        title="Report Fig. 9: optimal damping against spring stiffness")


def _task3_figures(study, plots):
    """The Pareto front and Task 3's figures: (name, Figure), each as it is built."""
    yield "pareto_front", plots.pareto_figure(
        study.pareto.to_frame(), knee=study.pareto_knee, points=study.mean_optimal_points,
        cloud=study.grid_cloud(), reference=study.reference_point,
        title=f"Comfort / grip Pareto front (front corner, Task 2 road at "
              f"{TASK2_SPEED_KMH:g} km/h)")
    marks = {AT_LIMIT: study.reference_plan, OPTIMISED: study.optimised_plan}
    yield "weighted_rms_vs_speed", plots.weighted_rms_vs_speed_figure(
        study.speed_kmh, study.speed_curves, limit=EXPOSURE_LIMIT_VALUE,
        action=EXPOSURE_ACTION_VALUE, plans=marks)
    yield "speed_plans", plots.speed_plans_figure(
        study.all_plans(), exposure_limit=EXPOSURE_LIMIT_VALUE, vdv_limit=VDV_LIMIT_VALUE,
        title="Speed plans on the route: speeds, daily exposure A(8) and VDV, trips per day")
    if study.codesign:  # none on a route the co-design cannot plan (a note says so)
        yield "codesign", plots.codesign_figure(
            study.codesign_designs(), exposure_limit=EXPOSURE_LIMIT_VALUE,
            bounds={"spring_stiffness": (study.stiffness.min(), study.stiffness.max()),
                    "damping": (study.damping.min(), study.damping.max())},
            title="Suspension + speed co-design (front corner, the route)")


def iter_study_figures(study):
    """(name, matplotlib Figure) of :data:`FIGURE_NAMES` in that order, each as it is built
    (less the co-design's and the half car's plans where the route has none), so that a
    writer can start on the first while the rest are built."""
    from ..plots import figures as plots

    yield from _task2_figures(study, plots)
    yield from _task3_figures(study, plots)
    yield from half_car_figures(study.half_car).items()
    yield from roll_figures(study.roll).items()


def study_figures(study) -> dict:
    """name -> matplotlib Figure, the names of :data:`FIGURE_NAMES` in that order."""
    figs = dict(iter_study_figures(study))
    assert tuple(figs) == tuple(n for n in FIGURE_NAMES if n in figs)
    return figs


def half_car_figures(hs) -> dict:
    """The half-car section's figures (:mod:`suspopt.plots.model_figures`) of a HalfCarStudy
    (the plans' figure only where the section solved a plan at the seat)."""
    from ..plots import model_figures as hp
    from .model_section import OLLEY_RATIO

    kmh = hs.speed / KMH
    own = hs.notches[hs.notches["car"] == "own"]
    fr = hs.flat_ride
    figs = {"half_car_transfer": hp.transfer_figure(
        hs.f_hz, hs.magnitudes, own, speed_kmh=kmh,
        title=f"Half car at {kmh:g} km/h: road → heave, pitch and seat, with the "
              "wheelbase-filter notches")}
    if hs.plan_table is not None:
        figs["half_car_speed_plans"] = hp.seat_plan_figure(
            hs.plan_table, exposure_limit=EXPOSURE_LIMIT_VALUE,
            title="Speed plans at the seat: optimised at the seat against the plan optimised "
                  "at the body")
    figs["half_car_flat_ride"] = hp.flat_ride_figure(
        fr.front_hz, fr.rear_hz, fr.grid, fr.line, fr.own, olley=OLLEY_RATIO,
        title=f"Flat ride: front and rear ride frequencies (Task 2 road at {kmh:g} km/h)")
    return figs
