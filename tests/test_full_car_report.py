"""The report's roll section (issue 18): its inputs state where each full-car value comes
from, its cars are the full car with the seat off the centreline and the half car with it
on the centreline, its figures draw the given arrays and its text quotes them."""

import types

import numpy as np
import pytest

import suspopt as so
from suspopt.plots.roll import anti_roll_figure, seat_axes_figure
from suspopt.report import roll
from suspopt.report.roll_prose import ROLL_FIGURES, ROLL_SECTION, roll_sections


def test_inputs_are_typical_values_with_their_sources_or_the_vehicles():
    car = so.reference_car()
    inputs = roll.roll_inputs(car)
    for key in ("roll_inertia", "front_track", "rear_track"):
        value, _unit, source = inputs[key]
        assert value == roll.TYPICAL[key][0] and "typical" in source
    assert inputs["seat_lateral_position"][0] == roll.SEAT_LATERAL
    own = car.replace(roll_inertia=480.0, front_track=1.58, rear_track=1.55)
    mine = roll.roll_inputs(own)
    assert mine["roll_inertia"] == (480.0, "kg m²", "vehicle")
    full, half = roll.roll_cars(own, mine)
    assert float(full.roll_inertia) == 480.0 and float(full.front_track) == 1.58
    assert float(full.seat_lateral_position) == roll.SEAT_LATERAL
    assert float(half.seat_position) == pytest.approx(float(full.seat_position))
    assert set(full.exposure) == {"x", "y", "z"}


def _study():
    s = roll.SPEEDS_KMH
    plan = types.SimpleNamespace(speeds_kmh={"smooth": 110.0, "rough": 90.0},
                                 trips_per_day=5.0, exposure=1.15, binding_axis="y",
                                 exposure_axes={"z": 1.0, "x": 0.5, "y": 1.15},
                                 certificate={"status": "global", "relative_gap": 1e-8})
    half = types.SimpleNamespace(**{**vars(plan), "trips_per_day": 5.5, "binding_axis": "z"})
    return roll.RollStudy(
        inputs=roll.roll_inputs(so.reference_car()), speeds_kmh=s,
        full={"z": 0.01 * s, "x": 0.002 * s, "y": 0.004 * s, "roll": 0.01 * s},
        half={"z": 0.011 * s, "x": 0.002 * s}, full_plan=plan, half_plan=half,
        bars=np.linspace(0, 6e4, 7), bar_y=np.linspace(0.27, 0.36, 7),
        bar_tyre=np.linspace(0.159, 0.156, 7), bar_roll_hz=np.linspace(1.9, 2.5, 7),
        seconds=3.0)


def test_sections_quote_the_study():
    study = types.SimpleNamespace(roll=_study())
    secs = roll_sections(study, {ROLL_FIGURES[0]: "a.png", ROLL_FIGURES[1]: "b.png"})
    assert [s["title"] for s in secs] == list(ROLL_SECTION)
    text = secs[0]["text"]
    assert "Heydinger" in text and "assumption of this study" in text
    assert "cost +0.500 trips per day (+9.1 %)" in text and "binding axis y" in text
    assert "0.270 to 0.360" in secs[1]["text"] and secs[1]["figure"] == "b.png"
    assert roll_sections(types.SimpleNamespace(roll=None), {}) == []


def test_figures_draw_the_arrays():
    rs = _study()
    fig = seat_axes_figure(rs.speeds_kmh, {k: rs.full[k] for k in "zxy"}, rs.half,
                           roll=rs.full["roll"])
    ax = fig.axes[0]
    assert len(ax.lines) == 5
    np.testing.assert_allclose(ax.lines[2].get_ydata(), rs.full["y"])
    fig = anti_roll_figure(rs.bars, rs.bar_y, rs.bar_tyre, rs.bar_roll_hz)
    np.testing.assert_allclose(fig.axes[0].lines[0].get_xdata(), rs.bars / 1e3)
    np.testing.assert_allclose(fig.axes[-1].lines[0].get_ydata(), rs.bar_y)
