"""No cache returns another input's result; every block, front and simulation is sized
against the budget before it runs (issue 16 sections 3.2, 3.3 and 5.6)."""

import gc
import tracemalloc

import numpy as np
import pytest
from conftest import run_cli

import suspopt as so
from suspopt import budget
from suspopt._jax import jnp, x64
from suspopt.errors import ResourceLimitError, SuspoptError
from suspopt.sweeps.grid import any_sweep_plan
from suspopt.timedomain import simulate as td


@pytest.fixture
def small_budget():
    """Set the memory budget for one test; restored afterwards."""
    yield budget.set_memory_budget
    budget.set_memory_budget(None)


class UserRoad:
    """A user's own road class: no pytree, no ``is_power_law``; mutable.

    G_zr(omega; v) = v^(w-1) Phi omega^(-w) (compendium Eq. 5.29), written here.
    """

    def __init__(self, severity, waviness=2.5):
        self.severity, self.waviness = severity, waviness

    def psd(self, omega, speed):
        w = self.waviness
        return speed ** (w - 1.0) * self.severity * np.asarray(omega) ** (-w)


QUARTER_AXES = dict(damping=np.array([1500.0, 3000.0, 4500.0]))


def _travel(road, model=None):
    model = so.reference_car().corner("front") if model is None else model
    axes = QUARTER_AXES if model.__class__.__name__ == "QuarterCar" else \
        dict(front_damping=np.array([2000.0, 4000.0]))
    out = "travel" if model.__class__.__name__ == "QuarterCar" else "front_travel"
    df = so.sweep(model, road, [15.0, 25.0], output=out, progress=False, **axes)
    return df[f"{out}_rms"].to_numpy()


# --------------------------------------------------------------------------- 3.2 caches
def test_user_roads_of_other_severities_get_their_own_values():
    """Three road objects of one user class (made and dropped in turn, so an address
    may be reused) give three answers: each the power law's, travel proportional to
    sqrt(severity)."""
    got = []
    for s in (1e-6, 4e-6, 16e-6):
        got.append(_travel(UserRoad(s)))
        gc.collect()
        expected = _travel(so.PowerLawRoad(s, 2.5))
        np.testing.assert_allclose(got[-1], expected, rtol=1e-12)
    np.testing.assert_allclose(got[1] / got[0], 2.0, rtol=1e-12)
    np.testing.assert_allclose(got[2] / got[0], 4.0, rtol=1e-12)


@pytest.mark.parametrize("half", [False, True])
def test_a_mutated_road_is_evaluated_again(half):
    model = so.reference_car().half_car() if half else None
    road = UserRoad(1e-6)
    before = _travel(road, model)
    road.severity = 16e-6
    after = _travel(road, model)
    np.testing.assert_allclose(after, 4.0 * before, rtol=1e-12)
    np.testing.assert_allclose(after, _travel(so.PowerLawRoad(16e-6, 2.5), model), rtol=1e-12)


# --------------------------------------------------------------------------- 3.3 blocks
def _half_plan(n_roads, n_speeds, wheelbase_axis=False, weighting=None, chunk_size=None,
               seat=False):
    hc = so.reference_car().half_car()
    if seat:  # a compliant seat: the most states, the longest moment polynomials
        hc = hc.replace(seat_mass=80.0, seat_stiffness=50000.0, seat_damping=1000.0,
                        seat_position=0.3, seat_height=0.6)
    roads = {f"r{i}": so.PowerLawRoad(1e-6 * (i + 1), 2.5) for i in range(n_roads)}
    axes = dict(front_damping=np.linspace(1000.0, 5000.0, 24))
    axes.update(dict(cog_to_front_axle=np.linspace(1.0, 1.2, 3)) if wheelbase_axis
                else dict(rear_damping=np.linspace(1000.0, 5000.0, 20)))
    return any_sweep_plan(hc, roads, np.linspace(5.0, 30.0, n_speeds),
                                  weighting=weighting, chunk_size=chunk_size, **axes)


@pytest.mark.parametrize("n_roads, n_speeds, wheelbase_axis, weighting, seat", [
    (3, 6, False, None, False), (2, 30, False, "Wk", True), (1, 20, True, "Wk", False)])
def test_half_car_block_estimate_bounds_the_compiled_kernel(n_roads, n_speeds, wheelbase_axis,
                                                            weighting, seat):
    """XLA's own buffer assignment of the block kernel (temporaries, arguments,
    outputs) stays within the plan's estimate, at every roads x speeds (the kernel's
    largest arrays are designs x nodes x roads x speeds), and the estimate is not so
    loose that blocks come out needlessly small."""
    plan = _half_plan(n_roads, n_speeds, wheelbase_axis, weighting, seat=seat)
    real = plan.compiled_block_bytes()
    assert real <= plan.block_bytes <= 4 * real
    big = plan.block_designs * plan.grid.size * n_roads * n_speeds * 8  # one such array
    assert plan.block_bytes >= 2 * big


@pytest.mark.parametrize("tabulated, axes", [
    (False, dict(damping=np.linspace(1e3, 9e3, 50), spring_stiffness=[2e4, 3e4, 4e4])),
    (True, dict(damping=np.linspace(1e3, 9e3, 50), spring_stiffness=[2e4, 3e4, 4e4])),
    (True, dict(damping=np.linspace(1e3, 9e3, 50), tyre_stiffness=[2e5, 3e5]))])
def test_quarter_car_block_estimate_bounds_the_compiled_kernel(front, tabulated, axes):
    base = so.PowerLawRoad(1e-6, 2.5)
    roads = {f"r{i}": (so.TabulatedRoad.sample(so.PowerLawRoad(1e-6 * (i + 1), 2.5),
                                               np.geomspace(0.001, 10.0, 64))
                       if tabulated else base) for i in range(3)}
    plan = so.sweep_plan(front, roads, np.linspace(5.0, 30.0, 20), weighting="Wk", **axes)
    real = plan.compiled_block_bytes()
    assert real <= plan.block_bytes <= 8 * real


@pytest.mark.parametrize("half", [False, True])
def test_automatic_blocks_fit_a_small_budget(front, small_budget, half):
    """With a small budget the blocks are cut to fit it (the estimate bounds the real
    kernel, above), and the rows are those of an unconstrained sweep."""
    hc = so.reference_car().half_car()
    model, axes, limit = ((hc, dict(front_damping=np.linspace(1e3, 5e3, 8),
                                    rear_damping=np.linspace(1e3, 5e3, 6)), "8M") if half else
                          (front, dict(damping=np.linspace(1e3, 9e3, 100),
                                       spring_stiffness=np.linspace(2e4, 4e4, 30)), "24M"))
    roads = {"a": so.PowerLawRoad(1e-6, 2.5), "b": so.PowerLawRoad(4e-6, 2.0)}
    speeds = np.linspace(5.0, 30.0, 12)
    free = so.sweep(model, roads, speeds, progress=False, **axes)
    small_budget(limit)
    plan = (any_sweep_plan if half else so.sweep_plan)(model, roads, speeds, **axes)
    assert plan.block_bytes <= budget.memory_budget()
    assert plan.n_blocks > 1
    streamed = pd_concat([plan.block(i) for i in range(plan.n_blocks)])
    cols = plan.metric_columns
    np.testing.assert_allclose(streamed[cols].to_numpy(), free[cols].to_numpy(), rtol=1e-12)


def pd_concat(frames):
    import pandas as pd

    return pd.concat(frames)


@pytest.mark.parametrize("half", [False, True])
def test_one_design_over_the_budget_is_refused(front, small_budget, half):
    small_budget("1M")
    model, axes = ((so.reference_car().half_car(), dict(front_damping=[1e3, 2e3])) if half
                   else (front, dict(damping=[1e3, 2e3])))
    roads = {f"r{i}": so.TabulatedRoad.sample(so.PowerLawRoad(1e-6, 2.5),
                                              np.geomspace(0.001, 10.0, 16)) for i in range(4)}
    with pytest.raises(ResourceLimitError, match="one design of this sweep.*roads or speeds"):
        so.sweep(model, roads, np.linspace(5.0, 30.0, 60), progress=False, **axes)


@pytest.mark.parametrize("half", [False, True])
def test_explicit_chunk_size_is_capped_by_the_budget(front, small_budget, half):
    small_budget("32M")
    roads = {"a": so.PowerLawRoad(1e-6, 2.5), "b": so.PowerLawRoad(4e-6, 2.0)}
    speeds = np.linspace(5.0, 30.0, 10)
    if half:
        model, axes = so.reference_car().half_car(), dict(front_damping=np.linspace(1e3, 5e3, 400))
        build = any_sweep_plan
    else:
        model, axes = front, dict(damping=np.linspace(1e3, 9e3, 4000))
        build = so.sweep_plan
    with pytest.raises(SuspoptError, match=r"chunk_size = 4000 .*at most (\d+) here") as e:
        build(model, roads, speeds, chunk_size=4000, **axes)
    largest = int(__import__("re").search(r"at most (\d+) here", str(e.value)).group(1))
    assert 1 <= largest < 4000
    plan = build(model, roads, speeds, chunk_size=largest, **axes)
    assert plan.block_designs == min(largest, plan.n_designs)
    assert plan.block_bytes <= 32 * 2**20
    with pytest.raises(SuspoptError, match="chunk_size"):
        build(model, roads, speeds, chunk_size=largest + 8, **axes)


# --------------------------------------------------------------------------- 5.6 work
@pytest.mark.parametrize("half", [False, True])
def test_pareto_n_points_over_the_work_limit_is_refused(front, task2_road, half):
    from suspopt.optimise.pareto import MAX_FRONT_POINTS

    model = so.reference_car().half_car() if half else front
    with pytest.raises(ResourceLimitError,
                       match=rf"n_points = 1000000 is over the work limit of {MAX_FRONT_POINTS}"):
        so.pareto_front(model, task2_road, 20.0, n_points=10**6)
    with pytest.raises(ResourceLimitError, match="respace = 1000 is over the work limit"):
        so.pareto_front(model, task2_road, 20.0, n_points=5, respace=1000)


def test_cli_pareto_n_points_over_the_limit_is_one_line_exit_2():
    r = run_cli("pareto", "--n-points", "1000000")
    assert r.returncode == 2
    assert r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("suspopt: error: --n-points = 1000000")
    assert "1000" in lines[0]


def _track(n):
    x = np.arange(n) * 0.05
    return x, 0.01 * np.sin(0.7 * x) + 0.004 * np.sin(3.1 * x)


@pytest.mark.parametrize("half", [False, True])
def test_simulate_over_the_budget_is_refused_before_allocating(front, small_budget, half):
    """1e4 designs x 1e5 samples would be ~300 GB: refused at once, by the budget."""
    model = (so.reference_car().half_car().replace(front_damping=np.linspace(1e3, 5e3, 10**4))
             if half else front.replace(damping=np.linspace(1e3, 5e3, 10**4)))
    x, z = _track(10**5)
    with pytest.raises(ResourceLimitError, match="simulation of 10000 design.*memory budget"):
        so.simulate(model, x, z, 20.0)
    small_budget("4M")
    x, z = _track(20000)
    with pytest.raises(ResourceLimitError, match="simulation of 1 design"):
        so.simulate(so.reference_car().half_car() if half else front, x, z, 20.0)


@pytest.mark.parametrize("half", [False, True])
def test_simulate_estimate_bounds_host_and_xla_memory(front, half):
    """tracemalloc (numpy's host arrays) plus XLA's buffers of the scan stay within the
    estimate the budget is checked with."""
    from suspopt.models import half_car_timedomain as htd
    from suspopt.models import quarter_car_timedomain as qtd

    model = (so.reference_car().half_car().replace(front_damping=np.linspace(1e3, 4e3, 6))
             if half else front.replace(damping=np.linspace(1e3, 4e3, 6)))
    n = 30000
    x, z = _track(n)
    so.simulate(model, x, z, 20.0)  # compiled first: the measured call allocates only
    tracemalloc.start()
    try:
        df = so.simulate(model, x, z, 20.0)
        host = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    b, n_out = 6, df.shape[1] - 2
    rows = df.shape[0] // b
    n_states = 8 if half else 4

    @x64
    def scan_memory():
        if half:
            shapes = ((b, 8, 8), (b, 8, 8), (b, 8), (rows - 1, 8))
            return htd._scan.lower(*(jnp.zeros(s) for s in shapes)).compile().memory_analysis()
        shapes = ((b, 4, 4), (b, 4), (b, 4), (b, 4), (n - 1,), (n - 1,))
        return qtd._scan.lower(*(jnp.zeros(s) for s in shapes)).compile().memory_analysis()

    m = scan_memory()
    xla = m.temp_size_in_bytes + m.argument_size_in_bytes + m.output_size_in_bytes
    assert host + xla <= td.simulation_bytes(b, n, n_states, n_out) <= 3 * (host + xla)


def test_modal_block_estimate_bounds_the_compiled_kernel():
    """The modal kernel's estimate (any LinearModel without a fast path: here the half car
    with a seat written through the user contract, 10 coordinates of state) bounds XLA's
    own buffer assignment of one block and is not so loose that blocks come out tiny."""
    from suspopt.models.half_car_dynamics import HALF_CAR_DYNAMICS

    hc = so.reference_car().half_car(seat=so.Seat(mass=80.0, stiffness=5e4, damping=900.0,
                                                  position=0.3, height=0.5))
    user = so.LinearModel(HALF_CAR_DYNAMICS["compliant"], hc.fields, hc.wheels, hc.exposure,
                          name="my half car", values=hc.values)
    roads = {"a": so.PowerLawRoad(1e-6, 2.5), "b": so.PowerLawRoad(4e-6, 2.0)}
    plan = any_sweep_plan(user, roads, np.linspace(5.0, 30.0, 6), weighting="Wk",
                          front_damping=np.linspace(1e3, 5e3, 24),
                          rear_damping=np.linspace(1e3, 5e3, 20))
    assert type(plan.kernel).__name__ == "ModalSweepKernel"
    real = plan.compiled_block_bytes()
    assert real <= plan.block_bytes <= 4 * real
