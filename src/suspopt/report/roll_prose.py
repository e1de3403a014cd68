"""The report's roll section: its figures, numbers and text (from a
:class:`~suspopt.report.roll.RollStudy`; the sources of its inputs in :mod:`.roll`)."""

from __future__ import annotations

import numpy as np

from ..metrics.iso2631 import EXPOSURE_LIMIT_VALUE
from .roll import BAR_MAX, BAR_SPEED_KMH, REAR_SHARE, ROAD, SPEEDS_KMH

__all__ = ["ROLL_SECTION", "ROLL_FIGURES", "roll_figures", "roll_sections"]

#: The sections' titles and their figures (file names without .png), in order.
ROLL_SECTION = ("Full car: roll and the lateral seat axis, the plan at the seat",
                "Full car: the anti-roll bar (seat y against tyre load)")
ROLL_FIGURES = ("roll_seat_axes", "roll_anti_roll_bar")
_SPEED = BAR_SPEED_KMH


def roll_figures(rs) -> dict:
    """name -> Figure of the roll section (none without a RollStudy)."""
    if rs is None:
        return {}
    from ..plots.roll import anti_roll_figure, seat_axes_figure

    full = {k: v for k, v in rs.full.items() if k != "roll"}
    return {ROLL_FIGURES[0]: seat_axes_figure(
                rs.speeds_kmh, full, rs.half, roll=rs.full.get("roll"),
                title="Seat vibration per axis, full car (seat off the centreline) and half "
                      "car, Task 2 road, isotropic tracks"),
            ROLL_FIGURES[1]: anti_roll_figure(
                rs.bars, rs.bar_y, rs.bar_tyre, rs.bar_roll_hz,
                title=f"Anti-roll bar at {_SPEED:g} km/h, Task 2 road: lateral seat "
                      "vibration against tyre load")}


def _speeds(plan) -> str:
    return " / ".join(f"{v:.1f}" for v in plan.speeds_kmh.values())


def _plan_text(rs) -> str:
    full, half = rs.full_plan, rs.half_plan
    if full is None:
        return ("The plans at the seat are left out: speed plans need a scalar power-law road "
                "on every segment.")
    cost = half.trips_per_day - full.trips_per_day
    binds = float(full.exposure) >= EXPOSURE_LIMIT_VALUE * (1 - 1e-6)
    ax = full.exposure_axes
    return (f"Planned at the seat under A(8) = max(A_z(8), 1.4 A_x(8), 1.4 A_y(8)) <= "
            f"{EXPOSURE_LIMIT_VALUE:g} m/s² (every axis a daily limit, EU 2002/44/EC Annex B) "
            f"the full car drives {_speeds(full)} km/h: {full.trips_per_day:.3f} trips per day "
            f"at A(8) = {float(full.exposure):.4f} m/s² (A_z {float(ax['z']):.3f}, 1.4 A_x "
            f"{float(ax['x']):.3f}, 1.4 A_y {float(ax['y']):.3f} m/s²), "
            + (f"the binding axis {full.binding_axis}" if binds else
               f"the limit does not bind (the speed limits hold the plan; the largest axis "
               f"is {full.binding_axis})")
            + f"; certificate status {full.certificate.get('status')}, relative gap "
            f"{float(full.certificate.get('relative_gap') or 0.0):.1e}. The half car (no roll, "
            f"no y axis, the seat on the centreline) plans {_speeds(half)} km/h, "
            f"{half.trips_per_day:.3f} trips per day at A(8) = {float(half.exposure):.4f} m/s²: "
            f"the y axis and the roll at an off-centre seat cost {cost:+.3f} trips per day "
            f"({100 * cost / half.trips_per_day:+.1f} %) on this route.")


def roll_sections(study, figure_files: dict) -> list[dict]:
    """The roll sections (dicts like :func:`suspopt.report.prose.sections`'), or none."""
    rs = getattr(study, "roll", None)
    if rs is None:
        return []
    i = int(np.argmin(np.abs(SPEEDS_KMH - _SPEED)))
    y, z = rs.full["y"][i], rs.full["z"][i]
    numbers = [(f"{key.replace('_', ' ')} [{unit}]" if unit else key.replace("_", " "),
                f"{value:g}" if isinstance(value, float) else str(value))
               for key, (value, unit, _src) in rs.inputs.items()]
    numbers += [(f"1.4 a_wy / a_wz at the seat, {_SPEED:g} km/h", f"{y:.3f} / {z:.3f} m/s²"),
                (f"half car a_wz at {_SPEED:g} km/h", f"{rs.half['z'][i]:.3f} m/s²"),
                ("roll mode, no bar / largest bar [Hz]",
                 f"{rs.bar_roll_hz[0]:.2f} / {rs.bar_roll_hz[-1]:.2f}")]
    sources = "; ".join(f"{k.replace('_', ' ')}: {src}" for k, (_v, _u, src) in
                        rs.inputs.items())
    text = (f"The car as a full car (heave, pitch, roll, four wheels, a seat; suspopt.FullCar) "
            f"on the Task 2 road (Phi = {float(ROAD.severity) / 1e-6:g}e-6, w = "
            f"{float(ROAD.waviness):g}) "
            "whose left and right tracks have Robson's isotropic coherence at the mean track "
            "width (Kamash & Robson 1978). The data the vehicle does not state are typical "
            f"values, not results: {sources}. "
            f"At {_SPEED:g} km/h the seat's lateral axis 1.4 a_wy = {y:.3f} m/s² against "
            f"a_wz = {z:.3f} m/s² (the half car's a_wz {rs.half['z'][i]:.3f} m/s²: the "
            "mean of two partly coherent tracks carries (1 + gamma) / 2 of one track's "
            "spectrum into heave, the roll their difference excites adds y, and z at the "
            "off-centre seat). "
            + _plan_text(rs))
    bar_text = (f"A front anti-roll bar from 0 to {BAR_MAX / 1e3:g} kN m/rad (rear "
            f"{REAR_SHARE:g} x front) raises the roll frequency from {rs.bar_roll_hz[0]:.2f} to "
            f"{rs.bar_roll_hz[-1]:.2f} Hz and the seat's 1.4 a_wy from {rs.bar_y[0]:.3f} to "
            f"{rs.bar_y[-1]:.3f} m/s², while the largest wheel's rms dynamic tyre force over "
            f"its static load goes from {rs.bar_tyre[0]:.4f} to {rs.bar_tyre[-1]:.4f}: on "
            "these partly coherent tracks the bar "
            + ("costs" if rs.bar_y[-1] > rs.bar_y[0] else "gains") + " lateral comfort at "
            "the seat and " + ("lowers" if rs.bar_tyre[-1] < rs.bar_tyre[0] else "raises")
            + " the worst wheel's tyre-load fluctuation.")
    finding = (f"The off-centre seat of the full car sees 1.4 a_wy = {y:.3f} m/s² at "
               f"{_SPEED:g} km/h, which the half car cannot see; "
               + ("an anti-roll bar makes it worse" if rs.bar_y[-1] > rs.bar_y[0]
                  else "an anti-roll bar reduces it") + ".")
    bar_finding = (f"A front anti-roll bar up to {BAR_MAX / 1e3:g} kN m/rad moves the seat's "
                   f"1.4 a_wy from {rs.bar_y[0]:.3f} to {rs.bar_y[-1]:.3f} m/s² and the largest "
                   f"tyre-force ratio from {rs.bar_tyre[0]:.4f} to {rs.bar_tyre[-1]:.4f}.")
    return [dict(key="roll", title=ROLL_SECTION[0], text=text, finding=finding,
                 numbers=numbers, figure=figure_files.get(ROLL_FIGURES[0])),
            dict(key="roll_bar", title=ROLL_SECTION[1], text=bar_text, finding=bar_finding,
                 figure=figure_files.get(ROLL_FIGURES[1]))]
