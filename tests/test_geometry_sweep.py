"""so.sweep over the full car's geometry (axle positions, track widths; issue 18).

A geometry axis moves the wheels (their road delays tau_w = (x_max - x_w) / v) or the
tracks' separation (the road's coherence between them): the modal sweep kernel computes
both per design and block on the host (spectra/sweep_kernel.py).  Oracles: so.rms of each
design built by the FullCar constructor on the same rule, the constructor's matrices, the
plain sweep (one value), and the plan after a pickle round trip (a dask worker's copy).
"""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import suspopt as so
from suspopt._jax import x64
from suspopt.cli import main
from suspopt.errors import SuspoptError
from suspopt.spectra import modal
from suspopt.spectra.grid import round_delay_up
from suspopt.sweeps.linear import check_linear_axes, linear_sweep_plan

ROAD = so.PowerLawRoad(severity=10e-6, waviness=2.5)
SPEEDS = np.array([12.0, 25.0])
GRID = so.FrequencyGrid.default(0.1, 50.0)
SEAT = so.Seat(mass=80.0, stiffness=50000.0, damping=1000.0, position=0.3, height=0.6,
               lateral_position=0.35)
OUTPUTS = ("roll_accel", "seat_accel_y", "seat_accel_z", "front_left_tyre_force",
           "rear_right_travel")
AXES = {"front_track": [1.4, 1.75], "rear_track": [1.35, 1.7],
        "cog_to_front_axle": [0.95, 1.25], "cog_to_rear_axle": [1.45, 1.75]}


@pytest.fixture(scope="module")
def full(car):
    return car.full_car(roll_inertia=550.0, front_track=1.55, rear_track=1.45, seat=SEAT)


def built(full, **changes):
    """The design built by the FullCar constructor (not a sweep block)."""
    return so.FullCar(**{**{k: v for k, v in full.as_dict().items() if v is not None},
                         **changes})


def worst_error(full, df, fields, grid) -> float:
    """Largest relative difference of the sweep's rows from so.rms of each design built by
    the constructor (both speeds in one call, an output a call: the shapes of the sweep's
    own calls for the designs it refines, whose compiled kernels these reuse) on ``grid``."""
    worst = 0.0
    for values, rows in df.groupby(list(fields), sort=False):
        one = built(full, **dict(zip(fields, map(float, values), strict=True)))
        for o in OUTPUTS:
            want = so.rms(one, ROAD, rows["speed"].to_numpy(), o, grid=grid)
            worst = max(worst, float(np.max(np.abs(rows[f"{o}_rms"] / want - 1.0))))
    return worst


@pytest.mark.parametrize("field", list(AXES))
def test_rows_over_a_geometry_axis_are_the_constructors_cars(full, field):
    """Every row equals so.rms of the car built at its values (same rule) to 1e-12, and
    the geometry changes the rms (the test sees a kernel that kept the base's)."""
    df = so.sweep(full, road=ROAD, speed=SPEEDS, output=OUTPUTS, grid=GRID, progress=False,
                  front_damping=[3000.0, 4500.0], **{field: AXES[field]})
    assert len(df) == 2 * 2 * SPEEDS.size
    assert worst_error(full, df, (field, "front_damping"), GRID) <= 1e-12
    lo, hi = (df[df[field] == v]["seat_accel_y_rms"].to_numpy() for v in AXES[field])
    assert np.all(np.abs(hi / lo - 1.0) > 1e-3)


def test_all_geometry_axes_at_once_on_the_default_rule(full):
    """Four geometry axes together (16 designs, one block) on the default rule: each row is
    so.rms of its constructor-built car on the sweep's rule, and the rule is cut for the
    box's longest delay (a_max + b_max) / v_min."""
    plan = linear_sweep_plan(full, ROAD, SPEEDS, OUTPUTS, **AXES)
    assert plan.kernel.per_design
    tau = round_delay_up((1.25 + 1.75) / SPEEDS.min())
    assert f"tau = {tau:.4g} s" in plan.grid.name, plan.grid.name
    df = so.sweep(full, road=ROAD, speed=SPEEDS, output=OUTPUTS, progress=False, **AXES)
    assert worst_error(full, df, tuple(AXES), plan.grid) <= 1e-12


def test_the_pole_sample_has_the_geometry_corners(full):
    """The axis box's corners (the rule's pole sample) are the constructor's designs."""
    axes = {"cog_to_front_axle": np.array([0.95, 1.25]), "front_track": np.array([1.4, 1.75])}
    _, corners = check_linear_axes(full, axes)
    x = corners.wheel_positions()
    assert sorted(set(x[:, 0])) == [0.95, 1.25]
    assert sorted(set(np.ravel(corners.track_separation()))) == [0.5 * (1.4 + 1.45),
                                                                   0.5 * (1.75 + 1.45)]
    poles = modal.poles(corners)
    for i in range(4):
        one = built(full, cog_to_front_axle=float(x[i, 0]),
                    front_track=float(np.ravel(corners.front_track)[i]))
        np.testing.assert_allclose(np.sort_complex(poles[i]), np.sort_complex(modal.poles(one)),
                                   rtol=1e-12)


def test_a_one_value_geometry_axis_is_the_plain_sweep(full):
    kw = dict(road=ROAD, speed=SPEEDS, output=OUTPUTS, grid=GRID, progress=False,
              front_damping=[3000.0, 4500.0])
    one = so.sweep(full, front_track=[1.55], cog_to_front_axle=[float(full.cog_to_front_axle)],
                   **kw)
    plain = so.sweep(full, **kw)
    for o in OUTPUTS:
        np.testing.assert_array_equal(one[f"{o}_rms"].to_numpy(), plain[f"{o}_rms"].to_numpy())
    plan = linear_sweep_plan(full, ROAD, SPEEDS, OUTPUTS, grid=GRID, front_track=[1.55])
    assert not plan.kernel.per_design


@x64
def test_a_block_has_the_constructors_matrices(full):
    """A block (the pytree with swept leaves) has each design's matrices as the FullCar
    constructor builds them: the dynamics follow a traced geometry field."""
    plan = linear_sweep_plan(full, ROAD, SPEEDS, OUTPUTS, grid=GRID,
                             cog_to_front_axle=[0.95, 1.25], rear_track=[1.35, 1.7],
                             front_damping=[3000.0, 4500.0])
    block = plan._block_model(0)
    mats = block.matrices()
    for d in range(plan.n_designs):
        want = plan.design(d).matrices()
        for name in ("mass", "damping", "stiffness", "road_stiffness", "c_d", "c_a"):
            np.testing.assert_allclose(np.asarray(getattr(mats, name))[d],
                                       np.asarray(getattr(want, name)), rtol=1e-14, atol=1e-12)
        np.testing.assert_array_equal(block.wheel_positions()[d],
                                      plan.design(d).wheel_positions())


@x64
def test_the_plan_pickles_with_per_design_delays(full):
    """The plan a dask worker gets (pickled) computes the same block."""
    plan = linear_sweep_plan(full, ROAD, SPEEDS, OUTPUTS, grid=GRID, front_track=[1.4, 1.75],
                             cog_to_rear_axle=[1.45, 1.75])
    copy = pickle.loads(pickle.dumps(plan))
    assert copy.kernel.per_design and copy.kernel.roads and copy.kernel.tau is None
    np.testing.assert_array_equal(copy.finish(0, copy.launch(0)), plan.finish(0, plan.launch(0)))


def test_the_block_estimate_bounds_the_compiled_geometry_block(full):
    plan = linear_sweep_plan(full, {"a": ROAD, "b": so.PowerLawRoad(4e-6, 2.0)}, SPEEDS,
                             OUTPUTS, grid=GRID, front_track=np.linspace(1.4, 1.75, 5),
                             cog_to_front_axle=[0.95, 1.25])
    real = plan.compiled_block_bytes()
    assert real <= plan.block_bytes <= 4 * real


def test_cli_sweeps_the_full_cars_geometry(capsys, tmp_path):
    """--cog-to-front-axle and several --front-track values are axes (one value stays the
    car's data, no column); each row is so.rms of the car built at it."""
    import pandas as pd

    out = tmp_path / "s.csv"
    rc = main(["sweep", "--model", "full-car", "--roll-inertia", "550", "--front-track",
               "1.45,1.7", "--rear-track", "1.45", "--cog-to-front-axle", "0.95,1.25",
               "--output", "roll_accel,heave_accel", "--speed-kmh", "60", "--road", "task2",
               "--grid", "report", "--out", str(out), "--json"])
    assert rc == 0, capsys.readouterr().err
    df = pd.read_csv(out, comment="#")
    assert list(df["cog_to_front_axle"]) == [0.95, 0.95, 1.25, 1.25]
    assert list(df["front_track"]) == [1.45, 1.7, 1.45, 1.7] and "rear_track" not in df
    bare = so.reference_car().full_car(roll_inertia=550.0, front_track=1.55, rear_track=1.45)
    for row in df.itertuples():
        one = built(bare, cog_to_front_axle=row.cog_to_front_axle, front_track=row.front_track)
        want = so.rms(one, so.PowerLawRoad(10e-6, 2.5), 60.0 / 3.6, ("roll_accel",),
                      grid=so.FrequencyGrid.uniform())
        assert row.roll_accel_rms == pytest.approx(float(want["roll_accel"]), rel=1e-12)
    assert df.roll_accel_rms[0] != pytest.approx(df.roll_accel_rms[1], rel=1e-3)


def test_a_batch_of_geometries_is_refused_outside_a_sweep():
    """A batch whose wheels stand at different positions per design (the sweep's own
    corners, ``geometry_batch``) has one delay per wheel nowhere: the entry points refuse
    it with one line instead of using the first design's delays for all."""
    fc = so.reference_car().full_car(roll_inertia=550.0, front_track=1.55, rear_track=1.53)
    batch = fc.geometry_batch(cog_to_front_axle=np.array([1.0, 1.2]))
    with pytest.raises(SuspoptError, match="wheels at different positions"):
        so.rms(batch, so.PowerLawRoad(1e-5, 2.5), 20.0, "heave_accel")
    same = fc.geometry_batch(front_damping=np.array([2e3, 4e3]))
    assert np.all(np.isfinite(so.rms(same, so.PowerLawRoad(1e-5, 2.5), 20.0, "heave_accel")))
