"""Hostile inputs to optimal damping, Table 2 and Pareto fronts (issue 9 defect 1, issue 12).

Each test fails on the code before the fix; the fuzz tests keep the families fixed.
"""

import math
import time
import warnings

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import suspopt as so
import suspopt.models.vehicle
from suspopt.cli.commands.damping import format_number
from suspopt.optimise.bounds import check_bounds, check_count, check_design_box, check_tolerance
from suspopt.optimise.pareto import damping_table

V80 = 80 / 3.6
BOUNDS = {"spring_stiffness": (15400.0, 61600.0), "damping": (1000.0, 9000.0)}


@pytest.fixture(scope="module")
def corner(car):
    return car.corner("front")


@pytest.fixture(scope="module")
def table_road(task2_road):
    """The Task 2 road as a 12-point table (it reproduces the power law exactly)."""
    return so.TabulatedRoad.sample(task2_road, np.geomspace(0.005, 20.0, 12))


def cli(args, capsys):
    from suspopt.cli import main

    code = main(list(args))
    captured = capsys.readouterr()
    return code, captured.out, captured.err.strip().splitlines()


def one_error_line(err):
    assert len(err) == 1 and err[0].startswith("suspopt: error:"), err
    assert "Traceback" not in err[0] and "np.float64" not in err[0]
    return err[0]


# ------------------------------------------------------- issue 9 defect 1: one batch-shape rule

def test_optimal_damping_on_a_table_road_is_one_design(corner, task2_road, table_road):
    res = so.optimal_damping(corner, table_road, V80)
    assert np.ndim(res.damping) == 0 and np.ndim(res.rms) == 0  # not 12 copies
    ref = so.optimal_damping(corner, task2_road, V80)
    assert res.damping == pytest.approx(ref.damping, rel=1e-8)
    batch = so.optimal_damping(corner.replace(spring_stiffness=[15400.0, 30800.0]), table_road,
                               V80, "tyre_force")
    assert batch.damping.shape == (2,)


def test_damping_table_on_a_table_road(corner, task2_road, table_road):
    t = damping_table(corner, table_road, V80, [15400.0, 30800.0])
    ref = damping_table(corner, task2_road, V80, [15400.0, 30800.0])
    assert len(t) == 2
    np.testing.assert_allclose(t["mean_damping"], ref["mean_damping"], rtol=1e-8)
    assert t.attrs["units"]["mean_damping"] == "Ns/m"
    assert t.attrs["units"]["tyre_force_rms_at_grip"] == "N"


def test_damping_table_refuses_a_batched_speed(corner, task2_road):
    with pytest.raises(so.SuspoptError, match="one road and one speed"):
        damping_table(corner, task2_road, [10.0, 20.0, 30.0], [15400.0, 30800.0])


# ------------------------------------------------------- issue 12 item 5: no tracebacks

def test_cli_pareto_absurd_speed_is_one_line(capsys):
    code, _, err = cli(["pareto", "--speed-kmh", "1e300", "--n-points", "3"], capsys)
    assert code == 2
    assert "speed" in one_error_line(err)


def test_cli_damping_tiny_step_is_refused_before_allocating(capsys):
    t0 = time.perf_counter()
    code, _, err = cli(["damping", "--method", "report", "--step", "1e-300"], capsys)
    assert code == 2
    line = one_error_line(err)
    assert "memory budget" in line and "coarser damping step" in line
    assert time.perf_counter() - t0 < 30


def test_front_on_non_finite_model_values_is_an_error(corner, task2_road):
    # a road so severe that the mean squares overflow: an error naming the inputs
    with pytest.raises(so.SuspoptError, match="not finite"):
        so.pareto_front(corner, _overflow_road(), V80, BOUNDS, n_points=3)


def _overflow_road():
    """A road whose PSD overflows (built past the range checks, as a pytree is)."""
    road = object.__new__(so.PowerLawRoad)
    object.__setattr__(road, "severity", np.float64(1e300))
    object.__setattr__(road, "waviness", np.float64(2.5))
    return road


def test_optimal_damping_on_non_finite_model_values_is_an_error(corner):
    with pytest.raises(so.SuspoptError, match="not finite"):
        so.optimal_damping(corner, _overflow_road(), V80)
    with pytest.raises(so.SuspoptError, match="not finite"):
        damping_table(corner, _overflow_road(), V80, [30800.0], step=100.0)


# ------------------------------------------------------- issue 12 item 16: silent nonsense

def test_cli_damping_step_wider_than_bounds_is_refused(capsys):
    code, _, err = cli(["damping", "--method", "report", "--step", "1e9"], capsys)
    assert code == 2
    line = one_error_line(err)
    assert "one damping value" in line and "8000" in line


def test_damping_table_step_wider_than_bounds(corner, task2_road):
    with pytest.raises(so.SuspoptError, match="one damping value"):
        damping_table(corner, task2_road, V80, [30800.0], step=1e9)
    # the widest step that still compares two dampings is accepted
    t = damping_table(corner, task2_road, V80, [30800.0], step=8000.0)
    assert t["comfort_damping"].iloc[0] in (1000.0, 9000.0)


@pytest.mark.parametrize("xtol", [0, 0.0, math.nan, -1, math.inf, 1.5, "1e-9", None])
def test_optimal_damping_refuses_bad_xtol(corner, task2_road, xtol):
    with pytest.raises(so.SuspoptError, match="xtol"):
        so.optimal_damping(corner, task2_road, V80, xtol=xtol)


@pytest.mark.parametrize("kwargs, match", [
    ({"maxiter": 0}, "maxiter"), ({"maxiter": 2.5}, "maxiter"), ({"n_scan": 2}, "n_scan"),
    ({"n_scan": "17"}, "n_scan"), ({"n_scan": True}, "n_scan"),
])
def test_optimal_damping_refuses_bad_counts(corner, task2_road, kwargs, match):
    with pytest.raises(so.SuspoptError, match=match):
        so.optimal_damping(corner, task2_road, V80, **kwargs)


@pytest.mark.parametrize("bounds", [(1e-300, 1e300), (1.0, 1e300)])
def test_front_on_absurd_bounds_is_refused(corner, task2_road, bounds):
    # before: one point "the objectives do not conflict" (the model is NaN up there)
    with pytest.raises(so.SuspoptError, match="physical range"):
        so.pareto_front(corner, task2_road, V80, {"damping": bounds}, n_points=5)
    with pytest.raises(so.SuspoptError, match="physical range"):
        so.optimal_damping(corner, task2_road, V80, bounds=bounds)


def test_front_over_a_wide_damping_range_is_a_real_front(corner, task2_road):
    widest = suspopt.models.vehicle.QUARTER_CAR_RANGES["damping"][1]
    front = so.pareto_front(corner, task2_road, V80, {"damping": (1e-3, widest)}, n_points=3)
    assert front.success, front.message
    assert len(front) == 3 and "do not conflict" not in front.message


# ------------------------------------------------------- issue 12 item 19: runaway memory

def test_optimal_damping_huge_scan_is_refused(corner, task2_road):
    t0 = time.perf_counter()
    with pytest.raises(so.ResourceLimitError, match="n_scan = 1000000000.*fewer scan nodes"):
        so.optimal_damping(corner, task2_road, V80, n_scan=10**9)
    assert time.perf_counter() - t0 < 5


def test_cli_damping_report_grid_10000_stiffnesses_is_refused(capsys):
    t0 = time.perf_counter()
    code, _, err = cli(["damping", "--method", "report", "--spring-stiffness",
                        "15000:60000:10000"], capsys)
    assert code == 2
    line = one_error_line(err)
    assert "10000 stiffness" in line and "memory budget" in line and "fewer stiffnesses" in line
    assert time.perf_counter() - t0 < 30


def test_memory_budget_is_the_limit(corner, task2_road):
    from suspopt.budget import set_memory_budget

    try:
        set_memory_budget("1M")
        with pytest.raises(so.ResourceLimitError, match="1 MiB"):
            damping_table(corner, task2_road, V80, [15400.0, 30800.0], step=100.0,
                                    grid=so.FrequencyGrid.uniform())
    finally:
        set_memory_budget(None)


# ------------------------------------------------------- issue 12 item 6: SuspoptError only

@pytest.mark.parametrize("n_points", ["x", "41", 2.5, True, None, math.nan, [3], 1, -4])
def test_front_n_points_must_be_a_count(corner, task2_road, n_points):
    with pytest.raises(so.SuspoptError, match="n_points"):
        so.pareto_front(corner, task2_road, V80, BOUNDS, n_points=n_points)


def test_front_n_points_float_whole_is_a_count():
    assert check_count("n_points", 41.0, minimum=2) == 41
    assert check_count("n_points", np.int64(5), minimum=2) == 5


@pytest.mark.parametrize("kwargs", [
    {"objectives": (["sprung_accel"], "tyre_force")},
    {"objectives": ("sprung_accel", None)},
    {"constraints": [("travel_rms", 0.02)]},
    {"constraints": {("travel",): 0.02}},
    {"bounds": {"damping": "1000:9000"}},
    {"bounds": {"damping": (1000.0, 9000.0, 1.0)}},
    {"bounds": [("damping", (1000.0, 9000.0))]},
    {"respace": -1},
    {"road": "rough"},
    {"road": None},
])
def test_front_bad_inputs_are_suspopt_errors(corner, task2_road, kwargs):
    args = {"road": task2_road, "bounds": BOUNDS, **kwargs}
    road = args.pop("road")
    with pytest.raises(so.SuspoptError):
        so.pareto_front(corner, road, V80, n_points=3, **args)


# ------------------------------------------------------- issue 12 item 21: messages

def test_cli_repeated_constraint_is_refused(capsys):
    code, _, err = cli(["pareto", "--constraint", "travel_rms=0.02", "--constraint",
                        "travel_rms=0.03"], capsys)
    assert code == 2
    assert "given twice" in one_error_line(err)


def test_library_constraint_given_twice_is_refused(corner, task2_road):
    with pytest.raises(so.SuspoptError, match="given twice"):
        so.pareto_front(corner, task2_road, V80, BOUNDS, n_points=3,
                        constraints={"travel": 0.02, "travel_rms": 0.03})


def test_damping_prints_small_values_not_as_zero(capsys):
    # (c_s = 1e-6 N/m itself is now outside the physical range; small dampings are not)
    code, out, _ = cli(["damping", "--damping-range", "0.001:0.04", "--spring-stiffness",
                        "30800"], capsys)
    assert code == 0
    rows = [line.split() for line in out.splitlines() if line.strip()[:1].isdigit()]
    assert rows[0][:4] == ["30800", "0.04", "0.04", "0.04"]


def test_format_number():
    assert format_number(1e-6, 0) == "1e-06"
    assert format_number(15400.0, 0, 9) == "    15400"
    assert format_number(2416.63, 1) == "2416.6"
    assert format_number(0.4541, 4) == "0.4541"
    assert format_number(0.0, 1) == "0.0"
    assert format_number(3e12, 0) == "3e+12"


def test_messages_have_no_numpy_reprs(corner, task2_road):
    for bad in ((np.float64(5000.0), np.float64(100.0)), (np.float64(1.0), np.float64(1e300))):
        with pytest.raises(so.SuspoptError) as exc:
            so.optimal_damping(corner, task2_road, V80, bounds=bad)
        assert "np." not in str(exc.value)
    with pytest.raises(so.SuspoptError) as exc:
        so.pareto_front(corner, task2_road, V80, BOUNDS, n_points=np.float64(2.5))
    assert "np." not in str(exc.value)


# ------------------------------------------------------- compare_to_front reads the front only

def test_compare_does_not_mutate_the_front(corner, task2_road):
    front = so.pareto_front(corner, task2_road, V80, BOUNDS, n_points=5)
    before = (front.nfev, front.njev, front.points.copy(), dict(front.bounds))
    cmp = front.compare(pd.DataFrame({"spring_stiffness": [30800.0], "damping": [2400.0]}))
    assert (front.nfev, front.njev) == before[:2]
    pd.testing.assert_frame_equal(front.points, before[2])
    assert front.bounds == before[3]
    assert cmp.attrs["units"]["best_damping"] == "Ns/m"
    assert front.to_frame().attrs["units"]["tyre_force_rms"] == "N"
    with pytest.raises(AttributeError, match="write_table"):
        front.to_csv("x.csv")
    with pytest.raises(TypeError):
        front.spec.bounds["damping"] = (1.0, 2.0)


# ------------------------------------------------------- fuzz: the damping/pareto input family

_junk = st.one_of(st.none(), st.booleans(), st.text(max_size=4),
                  st.floats(allow_nan=True, allow_infinity=True),
                  st.integers(-10**12, 10**12), st.lists(st.floats(), max_size=3))


@settings(max_examples=40, deadline=None)
@given(lo=st.one_of(st.floats(-1e4, 2e4), st.floats()),
       hi=st.one_of(st.floats(-1e4, 2e4), st.floats()),
       n_scan=st.one_of(st.integers(-5, 40), _junk),
       xtol=st.one_of(st.floats(-1.0, 2.0), _junk),
       speed=st.one_of(st.floats(-10.0, 300.0), st.floats()),
       objective=st.sampled_from(["sprung_accel", "tyre_force", "travel", "grip", ""]))
def test_fuzz_optimal_damping(corner, task2_road, lo, hi, n_scan, xtol, speed, objective):
    """Any input gives a SuspoptError or a true, finite, bounded optimum: nothing else."""
    try:
        res = so.optimal_damping(corner, task2_road, speed, objective, bounds=(lo, hi),
                                 n_scan=n_scan, xtol=xtol)
    except so.SuspoptError as exc:
        msg = str(exc)
        assert "np.float64" not in msg and "\n" not in msg and len(msg) < 400
        return
    lo_, hi_ = res.bounds
    assert lo_ <= res.damping <= hi_
    assert np.isfinite(res.rms) and res.rms > 0
    # no damping of a fine scan beats the optimum by more than the tolerance
    d = np.linspace(lo_, hi_, 201)
    with warnings.catch_warnings(record=True) as caught:   # a scan from ~0 damping: inf
        warnings.simplefilter("always", so.SuspoptWarning)
        f = so.rms(corner.replace(damping=d), task2_road, float(speed), objective)
    warned = any(issubclass(c.category, so.SuspoptWarning) for c in caught)
    assert warned == bool(np.isinf(f).any())                # warned exactly when undamped
    assert res.rms <= f.min() * (1 + 1e-6) or not res.success


@settings(max_examples=40, deadline=None)
@given(bounds=st.one_of(_junk, st.dictionaries(st.sampled_from(
           ["damping", "spring_stiffness", "stiffness", "tyre_damping"]),
           st.one_of(_junk, st.tuples(st.floats(allow_nan=True), st.floats(allow_nan=True))),
           max_size=2)),
       n_points=st.one_of(st.none(), st.booleans(), st.text(max_size=4), st.integers(-3, 1),
                          st.floats().filter(lambda x: not (math.isfinite(x) and x == int(x)))),
       constraints=st.one_of(st.none(), _junk, st.dictionaries(
           st.sampled_from(["travel", "travel_rms", "bogus_rms", "sprung_accel_rms"]),
           st.one_of(_junk, st.floats()), max_size=2)))
def test_fuzz_front_inputs(corner, task2_road, bounds, n_points, constraints):
    """Bad front inputs (n_points is never a valid count here) raise SuspoptError, quickly."""
    t0 = time.perf_counter()
    with pytest.raises(so.SuspoptError) as exc:
        so.pareto_front(corner, task2_road, V80, bounds, constraints=constraints,
                        n_points=n_points)
    assert "np.float64" not in str(exc.value)
    assert time.perf_counter() - t0 < 2.0  # refused before any solve


@settings(max_examples=60, deadline=None)
@given(lo=st.one_of(st.floats(allow_nan=True, allow_infinity=True), _junk),
       hi=st.one_of(st.floats(allow_nan=True, allow_infinity=True), _junk))
def test_fuzz_bounds_validators(lo, hi):
    try:
        a, b = check_bounds("damping", (lo, hi), "Ns/m", (0.0, 1e6))
    except so.SuspoptError as exc:
        assert "np.float64" not in str(exc)
    else:
        assert 0 < a < b <= 1e6 and isinstance(a, float)
    try:
        box = check_design_box({"damping": (lo, hi)})
    except so.SuspoptError:
        pass
    else:
        assert box["damping"][0] < box["damping"][1]
    try:
        t = check_tolerance("xtol", lo)
    except so.SuspoptError:
        pass
    else:
        assert 0 < t < 1


def test_optimal_damping_reports_the_entry_points_rms_for_sharp_peaks(corner, task2_road):
    """Regression (hypothesis, 2026-12-15): 1-4 Ns/m with no tyre damping at 1 m/s, the
    optimum's rms came from the unrefined kernel (1.6905) while so.rms gives 1.6888 there."""
    res = so.optimal_damping(corner, task2_road, 1.0, "sprung_accel", bounds=(1.0, 4.0),
                             n_scan=3, xtol=0.5)
    assert res.damping == 4.0
    assert res.rms == pytest.approx(so.rms(corner.replace(damping=4.0), task2_road, 1.0),
                                    rel=1e-12)
