"""The reference report's tables, computed from the model (values asserted, never used)."""

import numpy as np
import pytest

import suspopt as so

TASK2_SPEED = 80 / 3.6  # m/s


def test_table1_natural_frequencies(car):
    front = so.natural_frequencies(car.corner("front"))
    rear = so.natural_frequencies(car.corner("rear"))
    assert round(front["bounce_hz"], 4) == 1.1701
    assert round(rear["bounce_hz"], 4) == 1.4145
    assert round(front["hop_hz"], 4) == 11.9514
    assert round(rear["hop_hz"], 4) == 11.9307


def test_corner_split_matches_report(car):
    f, r = car.corner("front"), car.corner("rear")
    assert f.sprung_mass == pytest.approx(502.5, rel=1e-12)
    assert r.sprung_mass == pytest.approx(335.0, rel=1e-12)
    assert f.unsprung_mass == pytest.approx(46.25, rel=1e-12)


def test_table2_optimal_damping_on_report_grid(front, report_grid, task2_road):
    stiff = np.array([0.5, 0.75, 1.0, 1.25, 1.5, 2.0]) * 30800.0
    damp = np.arange(1000.0, 9001.0, 100.0)
    batch = front.replace(spring_stiffness=stiff[:, None], damping=damp[None, :])
    r = so.rms(batch, task2_road, TASK2_SPEED, ("sprung_accel", "tyre_force"), grid=report_grid)
    assert r["sprung_accel"].shape == (6, 81)
    comfort = damp[np.argmin(r["sprung_accel"], axis=1)]
    grip = damp[np.argmin(r["tyre_force"], axis=1)]
    table2 = np.array([[1200, 2400, 1800], [1700, 2600, 2150], [2100, 2700, 2400],
                       [2500, 3000, 2750], [3000, 3200, 3100], [3800, 3800, 3800]])
    np.testing.assert_array_equal(comfort, table2[:, 0])
    np.testing.assert_array_equal(grip, table2[:, 1])
    np.testing.assert_array_equal((comfort + grip) / 2, table2[:, 2])


@pytest.mark.parametrize("grid_name", ["report", "default"])
def test_eq27_all_at_speed_limit(front, route, report_grid, grid_name):
    grid = report_grid if grid_name == "report" else None
    plan = so.evaluate_speeds(front, route, {"smooth": 110, "rough": 110, "very_rough": 110},
                              grid=grid)
    assert round(plan.exposure, 4) == 1.5492
    assert round(plan.trips_per_day, 2) == 5.5
    assert sum(plan.segment_hours.values()) == pytest.approx(8.0, rel=1e-12)


@pytest.mark.parametrize("grid_name", ["report", "default"])
def test_table4_each_segment_below_limit(front, route, report_grid, grid_name):
    grid = report_grid if grid_name == "report" else None
    plan = so.evaluate_speeds(front, route, {"smooth": 110, "rough": 101, "very_rough": 8.9},
                              grid=grid)
    aw = plan.segment_weighted_rms
    assert round(aw["smooth"], 3) == 0.394
    assert round(aw["rough"], 3) == 1.149
    # The report prints 1.145; the model gives 1.1459 at the table's 8.9 km/h.  The
    # report's speed was itself rounded to 0.1 km/h (1.145 is reached at 8.886 km/h,
    # since a_w ~ v^0.5 on this w = 2 road), so agreement is to one unit of the speed's
    # rounding, not of the third decimal.
    assert aw["very_rough"] == pytest.approx(1.145, abs=1.0e-3)
    assert round(plan.exposure, 2) == 0.99
    # The report's "2.25" trips is 2.258 truncated.
    assert plan.trips_per_day == pytest.approx(2.25, abs=0.01)


@pytest.mark.parametrize("grid_name", ["report", "default"])
def test_table5_maximise_trips_by_hand(front, route, report_grid, grid_name):
    grid = report_grid if grid_name == "report" else None
    plan = so.evaluate_speeds(front, route, {"smooth": 110, "rough": 110, "very_rough": 14.5},
                              grid=grid)
    aw = plan.segment_weighted_rms
    assert round(aw["smooth"], 3) == 0.394
    assert round(aw["rough"], 3) == 1.225
    assert round(aw["very_rough"], 3) == 1.463
    assert round(plan.exposure, 3) == 1.147
    assert round(plan.trips_per_day, 2) == 3.02
