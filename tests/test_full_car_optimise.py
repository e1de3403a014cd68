"""The generic optimisers on the full car (issue 18, "everything else comes from the
engine"): optimal_damping and pareto_front by output name and codesign over springs and
anti-roll bars, with the seat off the centreline, each against an independent scan of
``so.rms`` / ``so.optimise_speeds``."""

from __future__ import annotations

import json

import numpy as np
import pytest

import suspopt as so
from suspopt.cli import main
from suspopt.cli.commands.trips import plan_text

SPEED = 80.0 / 3.6    # the CLI's default road and speed (the report's Task 2)
ROAD = so.PowerLawRoad(severity=10e-6, waviness=2.5)
SEAT = so.Seat(mass=80.0, stiffness=50000.0, damping=1000.0, position=0.3, height=0.6,
               lateral_position=0.35)
BOUNDS = (500.0, 9000.0)


@pytest.fixture(scope="module")
def full(car):
    return car.full_car(roll_inertia=550.0, front_track=1.55, rear_track=1.45, seat=SEAT)


def _scan(full, field, objective, weighting, lo, hi, n):
    d = np.linspace(lo, hi, n)
    return d, np.asarray(so.rms(full.replace(**{field: d}), ROAD, SPEED, objective,
                                weighting=weighting))


@pytest.mark.parametrize("objective,weighting", [("seat_accel_z", "Wk"),
                                                 ("seat_accel_y", "Wd")])
def test_optimal_front_damping_at_the_seat_matches_a_dense_scan(full, objective, weighting):
    """The optimum of the seat's z (Wk) and y (Wd) rms over front_damping: no node of a
    dense so.rms scan is lower, and a fine scan around it has its minimum there."""
    res = so.optimal_damping(full, ROAD, SPEED, field="front_damping", objective=objective,
                             weighting=weighting, bounds=BOUNDS)
    assert res.success, res.message
    x, f = float(np.squeeze(res.x)), float(np.squeeze(res.fun))
    assert BOUNDS[0] < x < BOUNDS[1]
    d, r = _scan(full, "front_damping", objective, weighting, *BOUNDS, 81)
    assert f <= r.min() * (1.0 + 1e-12)
    # around the scan's best node: the optimiser's rms at its x, its x at the fine minimum
    # (81 nodes like the dense scan: the same padded batch, one compile of the oracle)
    i = int(np.argmin(r))
    fine, rf = _scan(full, "front_damping", objective, weighting, d[max(i - 1, 0)],
                     d[min(i + 1, len(d) - 1)], 81)
    assert float(np.squeeze(so.rms(full.replace(front_damping=x), ROAD, SPEED, objective,
                                   weighting=weighting))) == pytest.approx(f, rel=1e-10)
    assert abs(fine[np.argmin(rf)] - x) <= 2.0 * (fine[1] - fine[0])
    assert f <= rf.min() * (1.0 + 1e-12)


def test_pareto_front_of_seat_z_and_a_tyre_force_is_not_dominated_by_a_scan(full):
    """seat_accel_z (Wk) against front_left_tyre_force over the front spring and damper:
    no design of a 7 x 7 scan dominates a front point by more than 1e-6, and the front's
    values are so.rms's at its designs."""
    bounds = {"front_spring_stiffness": (15000.0, 60000.0), "front_damping": (1000.0, 9000.0)}
    objectives = ("seat_accel_z", "front_left_tyre_force")
    front = so.pareto_front(full, ROAD, SPEED, objectives=objectives, bounds=bounds,
                            n_points=5, weighting={"seat_accel_z": "Wk"}, progress=False)
    assert front.success, front.message
    pts = front.points
    cols = front.objective_columns
    a, b = (pts[c].to_numpy() for c in cols)
    assert np.all(np.diff(a) * np.diff(b) <= 1e-9 * max(a.max(), b.max()))  # a trade-off
    ks, ds = np.meshgrid(np.linspace(*bounds["front_spring_stiffness"], 7),
                         np.linspace(*bounds["front_damping"], 7), indexing="ij")
    # the front's designs and the 7 x 7 scan in one so.rms batch (one compile of the oracle)
    n = len(a)
    at = full.replace(**{k: np.concatenate([pts[k].to_numpy(), g.ravel()])
                         for k, g in zip(bounds, (ks, ds), strict=True)})
    rms = so.rms(at, ROAD, SPEED, objectives, weighting={"seat_accel_z": "Wk"})
    np.testing.assert_allclose(a, rms[objectives[0]][:n], rtol=1e-9)
    np.testing.assert_allclose(b, rms[objectives[1]][:n], rtol=1e-9)
    sa, sb = (np.asarray(rms[o])[n:] for o in objectives)
    tol = 1e-6
    for pa, pb in zip(a, b, strict=True):
        dominated = (sa < pa * (1 - tol)) & (sb < pb * (1 - tol))
        assert not dominated.any(), (pa, pb, sa[dominated], sb[dominated])
    # the ends are the single-objective optima over the box: the scan does not beat them
    assert a.min() <= sa.min() * (1 + tol) and b.min() <= sb.min() * (1 + tol)


def test_codesign_over_a_spring_and_an_anti_roll_bar_is_not_beaten_by_its_box_corners(full):
    """Front spring and front anti-roll bar, seat off the centreline (the y axis in the
    plan): the design's certified trips per day are at least every box corner's
    so.optimise_speeds plan's, and the nominal design's."""
    ref = so.reference_route()
    route = so.Route(segments=ref.segments[:2], driving_hours=ref.driving_hours)
    box = {"front_spring_stiffness": (15000.0, 60000.0),
           "front_anti_roll_stiffness": (0.0, 20000.0)}
    limit = 0.35  # the daily exposure binds (at 1.15 m/s^2 the speed limits hold)
    res = so.codesign(full, route, bounds=box, exposure_limit=limit, scan_points=2,
                      progress=False)
    assert res.plan.certificate["global"]
    for k, (lo, hi) in box.items():
        assert lo <= res.design[k] <= hi
    assert res.trips_per_day >= res.nominal_trips_per_day * (1 - 1e-9)
    for kf in box["front_spring_stiffness"]:
        for ka in box["front_anti_roll_stiffness"]:
            plan = so.optimise_speeds(full.replace(front_spring_stiffness=kf,
                                                   front_anti_roll_stiffness=ka),
                                      route, exposure_limit=limit)
            assert res.trips_per_day >= plan.trips_per_day * (1 - 1e-9), (kf, ka)
    # the plan text names the binding axis from the plan's exposure axes (z, x, y here)
    d = res.plan.to_dict()
    assert set(d["exposure_axes"]) == {"z", "x", "y"}
    text = plan_text(d, "plan")
    assert "1.4 A_y(8)" in text
    assert d["exposure"] == pytest.approx(limit, rel=1e-6)
    (binding,) = [line for line in text.splitlines() if line.startswith("binding:")]
    assert binding == f"binding: the A(8) limit; binding axis {d['binding_axis']}"


# ------------------------------------------------------------------ the command line
FULL = ("--model", "full-car", "--roll-inertia", "550", "--front-track", "1.55",
        "--rear-track", "1.45")


def cli(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_cli_damping_of_the_full_car_equals_optimal_damping(capsys, car):
    rc, out, err = cli(capsys, "damping", *FULL, "--spring-stiffness", "20000,40000",
                       "--weighting", "Wk", "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert d["success"] and d["objectives"] == {"comfort": "heave_accel",
                                                 "grip": "front_left_tyre_force"}
    fc = car.full_car(roll_inertia=550.0, front_track=1.55, rear_track=1.45)
    # every row's 161-node scan in one so.rms batch (one compile of the oracle)
    d_s = np.linspace(1000.0, 9000.0, 161)
    k_s = np.array([row["spring_stiffness"] for row in d["rows"]])
    scans = np.asarray(so.rms(fc.replace(front_spring_stiffness=np.repeat(k_s, d_s.size),
                                         front_damping=np.tile(d_s, k_s.size)),
                              ROAD, SPEED, "heave_accel", weighting="Wk")).reshape(k_s.size, -1)
    for row, r in zip(d["rows"], scans, strict=True):
        assert row["heave_accel_rms_at_comfort"] <= r.min() * (1 + 1e-12)
        assert abs(row["comfort_damping"] - d_s[np.argmin(r)]) <= d_s[1] - d_s[0]
    rc, out, err = cli(capsys, "damping", *FULL, "--method", "report")
    assert rc == 2 and out == "" and len(err.strip().splitlines()) == 1


def test_cli_pareto_and_codesign_take_the_full_car(capsys):
    rc, out, err = cli(capsys, "pareto", *FULL, "--n-points", "5", "--quiet", "--bounds",
                       "front_anti_roll_stiffness=1:20000", "--bounds",
                       "front_damping=1000:9000", "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert d["model"] == "full-car" and d["success"], d["message"]
    assert d["objectives"] == ["heave_accel", "front_left_tyre_force"]
    assert len(d["points"]) == 5 and "front_left_travel_rms" in d["points"][0]
    rc, out, err = cli(capsys, "codesign", *FULL, "--quiet", "--scan-points", "2",
                       "--bounds", "front_spring_stiffness=15000:60000",
                       "--bounds", "rear_anti_roll_stiffness=0:20000")
    assert rc == 0, err
    assert out.startswith("Codesign (full car): front_spring_stiffness = ")
    assert "rear_anti_roll_stiffness = " in out and "certificate" in out
