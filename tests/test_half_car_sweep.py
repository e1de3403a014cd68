"""so.sweep of a HalfCar (issue 10): rows equal rms per design, the quarter car's
conventions (columns, units, row order), streaming, compile once, bad input, fuzz."""

import pickle

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import suspopt as so
from suspopt.errors import SuspoptError
from suspopt.models.half_car import Seat, half_car
from suspopt.spectra import delay_moments as hsw
from suspopt.sweeps.grid import any_sweep_plan

CAR = so.reference_car()
HC = half_car(CAR)
HCS = half_car(CAR, seat=Seat(mass=80.0, stiffness=50e3, damping=1000.0, position=0.3,
                              height=0.6))
ROADS = {"A": so.PowerLawRoad(1e-6, 2.5), "B": so.PowerLawRoad(4e-6, 2.0)}
OUTS = ("front_body_accel", "seat_accel_z", "rear_tyre_force", "front_travel")
W = {"seat_accel_z": "Wk", "seat_accel_x": "Wd"}


def test_rows_equal_rms_per_design_and_conventions():
    axes = dict(front_spring_stiffness=[20e3, 40e3], rear_damping=[1500.0, 3000.0, 6000.0],
                seat_stiffness=[30e3, 60e3])
    df = so.sweep(HCS, road=ROADS, speed=[10.0, 25.0], output=OUTS, weighting=W,
                  speed_kmh=[36.0, 90.0], progress=False, **axes)
    assert list(df.columns) == list(axes) + ["road", "speed", "speed_kmh"] + \
        [f"{o}_rms" for o in OUTS] + ["seat_accel_z_wk_rms", "seat_accel_x_wd_rms"]
    assert len(df) == 2 * 3 * 2 * 2 * 2
    assert df.attrs["units"]["rear_damping"] == "Ns/m"
    assert df.attrs["units"]["rear_tyre_force_rms"] == "N"
    # product order: first axis slowest, then road, then speed
    assert list(df["front_spring_stiffness"][:24]) == [20e3] * 24
    assert list(df["speed"][:4]) == [10.0, 25.0, 10.0, 25.0]
    assert list(df["road"][:4]) == ["A", "A", "B", "B"]
    # the oracle: so.rms of each row's design on the sweep's rule (the slowest speed's; the
    # rows against so.rms on each speed's own default rule: test_wheelbase_axis_delay_per_
    # design, test_fuzz_sweep_rows_equal_rms), both speeds in one call, one output a call
    plan = any_sweep_plan(HCS, ROADS, [10.0, 25.0], output=OUTS, weighting=W, **axes)
    grid, speeds = plan.grid, plan.speeds
    for i in (0, 7, 29, 46):
        row = df.iloc[i]
        hc = HCS.replace(**{n: row[n] for n in axes})
        k, road = int(np.flatnonzero(speeds == row["speed"])[0]), ROADS[row["road"]]
        for o in OUTS:
            ref = so.rms(hc, road, speeds, o, grid=grid)
            assert row[f"{o}_rms"] == pytest.approx(ref[k], rel=1e-9)
        for o, w in W.items():
            ref = so.rms(hc, road, speeds, o, grid=grid, weighting={o: w})
            assert row[f"{o}_{w.lower()}_rms"] == pytest.approx(ref[k], rel=1e-9)


def test_wheelbase_axis_delay_per_design():
    axes = dict(cog_to_front_axle=[1.0, 1.3], front_damping=[2000.0, 4000.0])
    df = so.sweep(HC, road=ROADS["A"], speed=[5.0, 30.0], output=("heave_accel", "pitch_accel"),
                  progress=False, **axes)
    for i in range(len(df)):
        row = df.iloc[i]
        hc = HC.replace(**{n: row[n] for n in axes})
        ref = so.rms(hc, ROADS["A"], row["speed"], ("heave_accel", "pitch_accel"))
        assert row["heave_accel_rms"] == pytest.approx(ref["heave_accel"], rel=1e-9)
        assert row["pitch_accel_rms"] == pytest.approx(ref["pitch_accel"], rel=1e-9)


def test_blocks_compile_once_stream_and_pickle(tmp_path):
    axes = dict(front_spring_stiffness=np.linspace(15e3, 62e3, 5),
                rear_spring_stiffness=np.linspace(15e3, 62e3, 7))
    kw = dict(road=ROADS["B"], speed=22.22, output=("front_body_accel", "rear_travel"))
    whole = so.sweep(HC, progress=False, **kw, **axes)
    before = hsw.TRACE_COUNT
    plan = any_sweep_plan(HC, chunk_size=8, **kw, **axes)
    assert plan.n_blocks == 5
    parts = pd.concat([pickle.loads(pickle.dumps(plan)).block(i) for i in range(plan.n_blocks)])
    assert hsw.TRACE_COUNT - before <= 1
    assert np.array_equal(parts.to_numpy(), whole.to_numpy())
    summary = so.sweep(HC, progress=False, out=tmp_path / "s.parquet", chunk_size=8, **kw,
                       **axes)
    back = pd.read_parquet(summary)
    assert np.array_equal(back.to_numpy(), whole.to_numpy())
    assert summary.rows == len(whole)


@pytest.mark.parametrize("hc, kw, field", [
    (HC, dict(output="seat_accel_z"), "seat_accel_z"),
    (HC, dict(output="travel"), "travel"),
    (HC, dict(front_stiffness=[1e4]), "front_stiffness"),
    (HC, dict(seat_stiffness=[3e4]), "seat_stiffness"),
    (HC, dict(front_damping=[-1.0]), "front_damping"),
    (HCS, dict(seat_position=[5.0]), "seat_position"),
    (HCS, dict(weighting={"pitch_accel": "Wk"}), "pitch_accel"),
    (HCS, dict(output=("heave_accel", "heave_accel")), "heave_accel"),
])
def test_bad_input_names_the_field(hc, kw, field):
    kw = dict({"front_damping": [2000.0]}, **kw)
    with pytest.raises(SuspoptError, match=field):
        so.sweep(hc, road=ROADS["A"], speed=20.0, progress=False, **kw)


@settings(max_examples=5, deadline=None, suppress_health_check=list(HealthCheck))
@given(d=st.lists(st.floats(500.0, 9e3), min_size=1, max_size=3),
       v=st.floats(1.0, 40.0))
def test_fuzz_sweep_rows_equal_rms(d, v):
    df = so.sweep(HC, road=ROADS["A"], speed=v, output=("front_body_accel",), progress=False,
                  rear_damping=d)
    for k, dk in enumerate(d):
        ref = so.rms(HC.replace(rear_damping=dk), ROADS["A"], v, "front_body_accel")
        assert df["front_body_accel_rms"].iloc[k] == pytest.approx(ref, rel=1e-12)


def test_registered_fast_path_equals_the_generic_modal_kernel():
    """The half car's sweep reaches its moment-form kernel through the spectra registry
    (entry point sweep_kernel); on the same rule the generic modal kernel of any
    LinearModel gives the same rows to 1e-10 (the oracle: an independent path).  (The
    seatless reference car, dynamic index 1, has nearly repeated poles; there the modal
    residue form agrees to ~4e-8 only.)"""
    import dataclasses

    from suspopt._jax import float64
    from suspopt.spectra.delay_moments import DelayMomentKernel
    from suspopt.spectra.sweep_kernel import ModalSweepKernel, modal_sweep_kernel

    axes = dict(front_damping=np.array([1500.0, 4000.0]), rear_damping=np.array([2e3, 3e3]))
    plan = any_sweep_plan(HCS, ROADS, np.array([10.0, 25.0]), output=OUTS, weighting=W, **axes)
    assert isinstance(plan.kernel, DelayMomentKernel)
    with float64():   # the package's entry points run in float64; this internal is called bare
        modal = modal_sweep_kernel(HCS, plan.model, plan.model, axes, plan.speeds, plan.roads,
                                   plan.metrics, plan.grid, lambda *a: plan.block_designs)
        assert isinstance(modal, ModalSweepKernel)
        generic = dataclasses.replace(plan, kernel=modal)
        fast, slow = plan.block_values(0), generic.block_values(0)
    np.testing.assert_allclose(fast, slow, rtol=1e-10, atol=0)


def test_public_sweep_plan_takes_any_model():
    """``so.sweep_plan`` is the plan of ``so.sweep`` for every model (it was the quarter
    car's only): a half car's plan gives, block by block, the rows of ``so.sweep``."""
    axes = dict(front_damping=np.array([1500.0, 4000.0]), rear_damping=np.array([2e3, 3e3]))
    speeds = np.array([10.0, 25.0])
    plan = so.sweep_plan(HCS, ROADS, speeds, output=OUTS, weighting=W, **axes)
    rows = pd.concat([plan.block(i) for i in range(plan.n_blocks)], ignore_index=True)
    want = so.sweep(HCS, ROADS, speeds, output=OUTS, weighting=W, **axes)
    pd.testing.assert_frame_equal(rows.reset_index(drop=True), want.reset_index(drop=True),
                                  check_exact=False, rtol=1e-13)
    with pytest.raises(SuspoptError, match="cannot be swept"):
        so.sweep_plan(object(), ROADS, speeds)
