"""A sweep's default rule resolves its box, and the designs it still does not resolve are
re-integrated in batches, each bit for bit as the entry point on that design alone.

The default rule of a model with delayed polynomials (the half car) is graded at the
resonances of the box's corners and a sample of its designs
(:func:`suspopt.spectra.delay_moments.sweep_rule`): on the benchmark's seated half car
(benchmarks/half_car.py) every design was flagged by the plain delay rule and refined one
at a time (139 s for 2916 designs against 114 ms when the criterion was looser).  The
designs still flagged go to the entry point as (F, 1) batches, one per value of the swept
geometry (:meth:`suspopt.sweeps.linear.LinearSweepPlan.flagged_batches`).
"""

from __future__ import annotations

import numpy as np
import pytest

import suspopt as so
from suspopt._jax import float64
from suspopt.errors import SuspoptError
from suspopt.spectra.rule_batches import SPEED_BLOCK
from suspopt.sweeps.linear import linear_sweep_plan

ROAD = so.PowerLawRoad(severity=10e-6, waviness=2.5)
SPEEDS = np.array([15.0, 25.0])
OUTPUTS = ("seat_accel_z", "front_tyre_force", "rear_travel")
SEAT = so.Seat.from_frequency(70.0, 4.0, 0.3, height=0.5)


def _flagged(plan) -> int:
    with float64():
        return sum(len(plan.kernel.finish(plan.launch(i), plan.block_range(i)[1])[1])
                   for i in range(-(-plan.n_designs // plan.block_designs)))


def _bits(x) -> np.ndarray:
    return np.asarray(x, dtype=np.float64).view(np.int64)


def test_the_default_rule_resolves_a_seated_half_cars_box():
    hc = so.reference_car().half_car(seat=SEAT)
    axes = {"front_damping": np.linspace(1000.0, 9000.0, 5),
            "rear_damping": np.linspace(1000.0, 9000.0, 5),
            "front_spring_stiffness": np.array([0.5, 1.0, 2.0]) * hc.front_spring_stiffness}
    plan = linear_sweep_plan(hc, ROAD, SPEEDS, output=OUTPUTS, **axes)
    plain = linear_sweep_plan(hc, ROAD, SPEEDS, output=OUTPUTS, grid=so.half_car_grid(
        SPEEDS, float(hc.wheelbase)), **axes)
    assert "graded at" in plan.grid.name
    assert _flagged(plain) > 0 and _flagged(plan) == 0


def test_flagged_designs_equal_the_entry_point_bit_for_bit():
    hc = so.reference_car().half_car(seat=SEAT)
    axes = {"front_damping": np.array([25.0, 70.0, 2000.0]),
            "rear_damping": np.array([35.0, 2500.0]),
            "cog_to_front_axle": np.array([1.1, 1.3])}          # a geometry axis
    grid = so.half_car_grid(SPEEDS, 2.9)        # the plain rule: light dampers flagged
    plan = linear_sweep_plan(hc, ROAD, SPEEDS, output=OUTPUTS, grid=grid, **axes)
    assert _flagged(plan) >= 4
    df = so.sweep(hc, road=ROAD, speed=SPEEDS, output=OUTPUTS, grid=grid, progress=False,
                  **axes)
    with float64():
        flags = np.concatenate([plan.kernel.finish(plan.launch(i), plan.block_range(i)[1])[1]
                                + plan.block_range(i)[0]
                                for i in range(-(-plan.n_designs // plan.block_designs))])
    names = list(axes)
    for d in flags:
        design = plan.design(int(d))
        rows = df.iloc[int(d) * SPEEDS.size:(int(d) + 1) * SPEEDS.size]
        assert [float(rows[n].iloc[0]) for n in names] == [float(getattr(design, n))
                                                           for n in names]
        for o in OUTPUTS:
            want = so.rms(design, ROAD, SPEEDS, o, grid=plan.grid)
            assert np.array_equal(_bits(rows[f"{o}_rms"]), _bits(want)), (d, o)


def test_quarter_car_flagged_designs_equal_the_entry_point_bit_for_bit():
    """The quarter car's sweep (sweeps/blocks.py) re-integrates its flagged designs as one
    (F, 1) batch per road and weighting, a design's speeds in one block of
    rule_batches.SPEED_BLOCK (benchmarks/grid.py, 2.4 M rows, 236 flagged designs: 26 s
    -> 2.9 s -> 0.48 s warm): each row bit for bit so.rms of that design alone."""
    front = so.reference_car().corner("front")
    roads = {"a": ROAD, "b": so.PowerLawRoad(severity=40e-6, waviness=2.1)}
    damping, stiffness = np.array([5.0, 40.0, 1500.0]), np.array([15000.0, 30000.0])
    df = so.sweep(front, road=roads, speed=SPEEDS, output=("sprung_accel", "tyre_force"),
                  weighting="Wk", progress=False, spring_stiffness=stiffness,
                  damping=damping)
    for (k, c, name), rows in df.groupby(["spring_stiffness", "damping", "road"], sort=False):
        if c > 100.0:
            continue                                   # light dampers: flagged, refined
        one = front.replace(spring_stiffness=float(k), damping=float(c))
        for o, w in (("sprung_accel", None), ("tyre_force", None), ("sprung_accel", "Wk")):
            want = so.rms(one, roads[name], SPEEDS, o, weighting=w)
            col = f"{o}_rms" if w is None else f"{o}_wk_rms"
            assert np.array_equal(_bits(rows[col]), _bits(want)), (k, c, name, col)


def test_a_refused_design_is_named_by_itself_not_by_the_batch():
    """A flagged design the band misses is refused with its own message (the batched
    re-integration falls back to one design a call), as a single call at the sweep's
    speeds refuses it (not "entry (k, 0) of the batch" of the flagged designs)."""
    hc = so.reference_car().half_car()
    axes = {"front_spring_stiffness": np.array([100.0, 2e4]),
            "rear_spring_stiffness": np.array([100.0, 2e4]),
            "front_damping": np.array([5.0, 1000.0])}
    with pytest.raises(SuspoptError) as got:
        so.sweep(hc, road=ROAD, speed=SPEEDS, progress=False, **axes)
    with pytest.raises(SuspoptError) as alone:
        so.rms(hc.replace(front_spring_stiffness=100.0, rear_spring_stiffness=100.0,
                          front_damping=5.0), ROAD, SPEEDS, "front_travel",
               grid=linear_sweep_plan(hc, ROAD, SPEEDS, **axes).grid)
    assert "front_spring_stiffness = 100 N/m" in str(got.value)
    assert str(got.value) == str(alone.value)


def test_a_refined_quarter_car_at_one_speed_equals_it_among_many_bit_for_bit():
    """A flagged design's speeds on one road are re-integrated together, a block of
    rule_batches.SPEED_BLOCK a kernel row (padded with copies of the last speed): each
    speed's value is the same float64 whether the design comes alone at that speed, at
    a few speeds, or at more speeds than one block holds (fails if a padded speed or the
    block's other rows reached a value)."""
    one = so.reference_car().corner("front").replace(damping=20.0)    # flagged: refined
    speeds = np.linspace(4.0, 40.0, SPEED_BLOCK + 5)
    for o, w in (("travel", None), ("sprung_accel", "Wk")):
        many = so.rms(one, ROAD, speeds, o, weighting=w)
        few = so.rms(one, ROAD, speeds[3:6], o, weighting=w)
        assert np.array_equal(_bits(few), _bits(many[3:6]))
        for j in (0, 4, SPEED_BLOCK, SPEED_BLOCK + 4):
            alone = so.rms(one, ROAD, float(speeds[j]), o, weighting=w)
            assert np.array_equal(_bits(alone), _bits(many[j])), (o, j)
