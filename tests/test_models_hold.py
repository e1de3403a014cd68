"""Models that hold what they were given, and refuse what no model can mean (issue 16,
sections 3.7-3.10, 5.4 and the tabulated roads and limits of 5.5).

Each defect has a regression test that failed before its fix, and each family a bounded
hypothesis test.
"""

import contextlib
import io
import math
import re

import jax
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import suspopt as so
from suspopt.metrics import iso2631
from suspopt.models.half_car_modes import half_car_matrices
from suspopt.models.seat import Seat
from suspopt.models.vehicle import DYNAMIC_INDEX_RANGE, HALF_CAR_DATA_RANGES
from suspopt.roads.psd import TABLE_END_SLOPE, TABLE_PSD_RANGE, check_road
from suspopt.spectra.polynomial import half_car_grid
from suspopt.trips import Limits, Route, Segment
from suspopt.trips.limits import LIMIT_RANGES
from suspopt.trips.route import MAX_SPEED_LIMIT_KMH
from suspopt.units import KMH

CAR = so.reference_car()
FRONT = CAR.corner("front")
A, B = CAR.cog_to_front_axle, CAR.cog_to_rear_axle
MAB = CAR.total_sprung_mass * A * B
SEAT = Seat(mass=80.0, stiffness=5e4, damping=1000.0, position=0.3, height=0.6)
HC = CAR.half_car(seat=SEAT)
ROAD = so.PowerLawRoad(1e-6, 2.5)
F = np.array([0.5, 1.3, 4.0, 11.0])
FEW = settings(max_examples=12, deadline=None,
               suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


def cli(*args):
    """The CLI in-process: (exit code, stdout, stderr)."""
    from suspopt.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in args])
    return code, out.getvalue(), err.getvalue()


def one_line_error(code, err, *words):
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("suspopt: error:"), err
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


# ---- 3.7: a model keeps its own copy of the caller's arrays ------------------------------

def test_quarter_car_keeps_its_own_copy():
    k = np.array([20000.0, 30000.0])
    qc = FRONT.replace(spring_stiffness=k)
    before = so.rms(qc, ROAD, 20.0, "sprung_accel")
    k[0] = np.nan  # the caller reuses its array
    after = so.rms(qc, ROAD, 20.0, "sprung_accel")
    np.testing.assert_array_equal(after, before)
    assert np.all(np.isfinite(after))
    with pytest.raises(ValueError):
        qc.spring_stiffness[0] = 1.0  # and the model's own copy is read-only


def test_half_car_and_roads_keep_their_own_copies():
    d = np.array([3000.0, 4500.0])
    hc = HC.replace(front_damping=d)
    before = so.rms(hc, ROAD, 20.0, "front_travel")
    d[:] = -1.0
    np.testing.assert_array_equal(so.rms(hc, ROAD, 20.0, "front_travel"), before)
    sev = np.array([1e-6, 4e-6])
    road = so.PowerLawRoad(sev, 2.5)
    r0 = so.rms(FRONT, road, 20.0, "travel")
    sev[0] = np.inf
    np.testing.assert_array_equal(so.rms(FRONT, road, 20.0, "travel"), r0)
    n, g = np.array([0.01, 0.1, 1.0]), np.array([1e-3, 1e-5, 1e-8])
    table = so.TabulatedRoad(n, g)
    t0 = so.rms(FRONT, table, 20.0, "travel")
    g[1], n[2] = np.nan, 0.05
    assert so.rms(FRONT, table, 20.0, "travel") == t0
    for arr in (hc.front_damping, road.severity, table.psd_values, table.spatial_frequency):
        assert not arr.flags.writeable


def test_frozen_fields_are_not_copied_twice_and_traces_pass_untouched():
    import jax

    qc = FRONT.replace(damping=np.array([1000.0, 2000.0]))
    again = qc.replace(spring_stiffness=25000.0)
    assert again.damping is qc.damping  # already read-only: shared, not copied
    # jit, vmap and grad see the fields as given (tracers pass through validation)
    from suspopt.models.quarter_car import transfer_function

    def gain(d):
        return abs(transfer_function(FRONT.replace(damping=d), 2j * np.pi * 1.5,
                                     "sprung_accel")) ** 2

    with jax.enable_x64(True):
        g = jax.grad(gain)(2000.0)
        v = jax.vmap(gain)(np.array([1000.0, 2000.0]))
        leaves, tree = jax.tree_util.tree_flatten(qc)
        back = jax.tree_util.tree_unflatten(tree, leaves)
        doubled = jax.jit(lambda q: q.damping * 2.0)(qc)
    assert np.isfinite(float(g)) and v.shape == (2,)
    assert back.damping is qc.damping
    np.testing.assert_array_equal(np.asarray(doubled), [2000.0, 4000.0])


@FEW
@given(st.sampled_from(["sprung_mass", "spring_stiffness", "damping", "tyre_stiffness"]),
       st.lists(st.floats(0.5, 2.0), min_size=1, max_size=4), st.booleans())
def test_hypothesis_no_write_reaches_a_model(field, factors, half):
    """Whatever array builds a model, writing into it afterwards changes nothing."""
    if half:
        name = {"sprung_mass": "sprung_mass", "spring_stiffness": "rear_spring_stiffness",
                "damping": "rear_damping", "tyre_stiffness": "front_tyre_stiffness"}[field]
        base = float(getattr(HC, name))
        arr = base * np.asarray(factors)
        model = HC.replace(**{name: arr})
    else:
        name, base = field, float(getattr(FRONT, field))
        arr = base * np.asarray(factors)
        model = FRONT.replace(**{name: arr})
    kept = np.array(getattr(model, name), copy=True)
    arr[...] = np.nan
    np.testing.assert_array_equal(getattr(model, name), kept)


# ---- 3.8: a road's spectrum is checked before any kernel sees it -------------------------

@jax.tree_util.register_pytree_node_class
class _Road:
    """A user's road (a pytree): psd(omega, speed) returns what ``fn`` makes of omega."""

    def __init__(self, fn, scale=1.0):
        self.fn, self.scale = fn, scale

    def psd(self, omega, speed):
        return self.fn(omega, speed)  # omega may be traced (the kernels jit the road)

    def tree_flatten(self):
        return (self.scale,), self.fn

    @classmethod
    def tree_unflatten(cls, fn, leaves):
        return cls(fn, *leaves)


class _PlainRoad:
    """A user's road that is not a pytree."""

    def psd(self, omega, speed):
        return 1e-6 * np.asarray(omega) ** -2.0


GOOD = _Road(lambda w, v: v ** 1.5 * 1e-6 * w ** -2.5)  # ROAD as a user writes it
BAD_ROADS = {
    "text": (_Road(lambda w, v: "x"), "dtype"),
    "scalar": (_Road(lambda w, v: 1e-6), "shape ()"),
    "wrong length": (_Road(lambda w, v: np.ones(3)), "shape (3,)"),
    "nan": (_Road(lambda w, v: np.full(w.shape, np.nan)), "not finite"),
    "negative": (_Road(lambda w, v: -1e-6 * w ** -2), "negative"),
    "complex": (_Road(lambda w, v: (1e-6 + 1j) * w ** -2), "complex"),
    "raises": (_Road(lambda w, v: 1 / 0), "ZeroDivisionError"),
    "not a pytree": (_PlainRoad(), "not a JAX pytree"),
}


def test_a_good_user_road_is_accepted_and_matches_the_power_law():
    assert check_road(GOOD) is GOOD
    assert so.rms(FRONT, GOOD, 20.0, "travel") == pytest.approx(
        so.rms(FRONT, ROAD, 20.0, "travel"), rel=1e-12)
    plain = _PlainRoad()  # the sweep evaluates psd outside jit: it takes a plain object
    assert check_road(plain, eager=True) is plain


@pytest.mark.parametrize("key", list(BAD_ROADS))
def test_a_bad_user_road_is_one_suspopt_error(key):
    road, word = BAD_ROADS[key]
    with pytest.raises(so.SuspoptError, match="not a usable road") as info:
        so.rms(FRONT, road, 20.0, "travel")
    assert word in str(info.value) and "road" in str(info.value)
    with pytest.raises(so.SuspoptError, match="segment 'x' road"):
        Segment("x", 1e3, road, 20.0)


@FEW
@given(st.sampled_from([(4,), (1, 4), (2, 4), (), (5,)]),
       st.sampled_from([1e-7, 0.0, -1e-9, np.nan, np.inf, 1e-3]))
def test_hypothesis_user_roads_are_accepted_or_refused_in_one_line(shape, value):
    road = _Road(lambda w, v: np.full(shape, value) if shape else value)
    try:
        check_road(road)
    except so.SuspoptError as exc:
        assert "\n" not in str(exc) and "usable road" in str(exc)
        return
    assert shape[-1:] == (4,) and np.isfinite(value) and value >= 0


# ---- 3.9: every model function takes every model ---------------------------------------

def test_half_car_natural_frequencies_are_its_undamped_modes():
    nf = so.natural_frequencies(HC)
    assert set(nf) == {"heave_hz", "pitch_hz", "front_hop_hz", "rear_hop_hz", "seat_hz"}
    m = half_car_matrices(HC)
    expect = np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(m["M"], m["K"])).real))
    np.testing.assert_allclose(np.sort(list(nf.values())), expect / (2 * np.pi), rtol=1e-10)
    bare = so.natural_frequencies(CAR.half_car())
    assert set(bare) == {"heave_hz", "pitch_hz", "front_hop_hz", "rear_hop_hz"}
    batch = so.natural_frequencies(HC.replace(front_spring_stiffness=np.array([2e4, 4e4])))
    assert batch["heave_hz"].shape == (2,) and batch["heave_hz"][0] < batch["heave_hz"][1]


def test_half_car_transfer_function_and_state_space():
    s = 2j * np.pi * F
    for out in ("front_travel", "seat_accel_x", "rear_tyre_force"):
        h = so.transfer_function(HC, s, out, speed=20.0)
        np.testing.assert_allclose(h, so.half_car_response(HC, F, out, 20.0), rtol=1e-12)
        A_, B_, C_, D_ = so.state_space(HC, out)
        tau = HC.wheelbase / 20.0
        ss = np.array([(C_ @ np.linalg.solve(si * np.eye(A_.shape[0]) - A_, B_) + D_)[0]
                       @ [1.0, np.exp(-si * tau)] for si in s])
        np.testing.assert_allclose(ss, h, rtol=1e-9)
    with pytest.raises(so.SuspoptError, match="needs speed"):
        so.transfer_function(HC, s, "front_travel")
    with pytest.raises(so.SuspoptError, match="output = 'travel' is not known"):
        so.state_space(HC, "travel")
    # the quarter car's answers are unchanged
    np.testing.assert_allclose(so.transfer_function(FRONT, s, "travel"),
                               so.frequency_response(FRONT, F, "travel"), rtol=1e-13)


def test_every_model_function_takes_a_half_car_or_says_why():
    calls = {
        "natural_frequencies": lambda m: so.natural_frequencies(m),
        "modes": lambda m: so.modes(m),
        "state_space": lambda m: so.state_space(m, "front_travel"),
        "transfer_function": lambda m: so.transfer_function(m, 1j, "front_travel", speed=20.0),
        "frequency_response": lambda m: so.frequency_response(m, F, "front_travel", speed=20.0),
        "half_car_response": lambda m: so.half_car_response(m, F, "front_travel", 20.0),
        "half_car_gain_squared": lambda m: so.half_car_gain_squared(m, F, "front_travel", 20.0),
        "half_car_state_space": lambda m: so.half_car_state_space(m),
    }
    for name, call in calls.items():
        assert call(HC) is not None, name
    for name in ("natural_frequencies", "transfer_function"):  # the two cars' closed forms
        with pytest.raises(so.SuspoptError, match="takes a QuarterCar .* or a HalfCar"):
            calls[name]({"sprung_mass": 400.0})
    for name in ("modes", "state_space"):  # every model (the engine's registry)
        with pytest.raises(so.SuspoptError, match="HalfCar, LinearModel, QuarterCar"):
            calls[name]({"sprung_mass": 400.0})


@FEW
@given(st.floats(0.8, 1.2), st.floats(2.0, 8.0), st.floats(-1.0, 1.0))
def test_hypothesis_half_car_natural_frequencies(index, seat_hz, where):
    seat = Seat.from_frequency(80.0, seat_hz, 0.3, position=where, height=0.5)
    hc = CAR.half_car(pitch_inertia=index * MAB, seat=seat)
    nf = so.natural_frequencies(hc)
    m = half_car_matrices(hc)
    expect = np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(m["M"], m["K"])).real))
    np.testing.assert_allclose(np.sort(list(nf.values())), expect / (2 * np.pi), rtol=1e-9)


# ---- 3.10: a day has 24 hours; the delay's rule rounds up ---------------------------------

def test_daily_exposure_refuses_more_than_a_day():
    with pytest.raises(so.SuspoptError, match="add up to 40.0 h, more than a day"):
        so.daily_exposure([1.0, 1.0], [20.0, 20.0])
    with pytest.raises(so.SuspoptError, match="more than a day"):
        iso2631.estimated_vdv([1.0, 1.0, 1.0], 9.0)
    assert so.daily_exposure([1.0, 1.0], [12.0, 12.0]) == pytest.approx(math.sqrt(3.0))


def test_seat_exposure_refuses_more_than_a_day_before_the_work():
    with pytest.raises(so.SuspoptError, match="hours = 100.0 h is more than a day"):
        so.seat_exposure(HC, ROAD, 20.0, hours=100.0)
    with pytest.raises(so.SuspoptError, match="hours = 0.0 .* > 0"):
        so.seat_exposure(HC, ROAD, 20.0, hours=0.0)


@FEW
@given(st.floats(1.0, 9.999), st.integers(-1, 1), st.floats(1.0, 6.0))
def test_hypothesis_the_delay_rule_rounds_tau_up(mantissa, exponent, wheelbase):
    speed = wheelbase / (mantissa * 10.0 ** exponent)
    tau = wheelbase / speed
    name = half_car_grid(speed, wheelbase).name
    used = float(re.search(r"tau = ([0-9.e+-]+) s", name).group(1))
    assert tau <= used <= tau * 1.01 + 1e-12


def test_the_delay_rule_rounds_1_0035_s_up():
    name = half_car_grid(1.0, 1.0035).name
    assert "tau = 1.01 s" in name, name


# ---- 5.4: plausible ranges of the half car's and the route's fields ---------------------

@pytest.mark.parametrize("height", [600.0, 1e300, -5.0])
def test_seat_height_outside_the_range_is_refused(height):
    with pytest.raises(so.SuspoptError, match=r"seat.height = .* physical range \[-3, 3\] m"):
        CAR.replace(seat=Seat(80.0, 5e4, 1000.0, 0.3, height))
    with pytest.raises(so.SuspoptError, match=r"seat_height = .* physical range"):
        HC.replace(seat_height=height)
    with pytest.raises(so.SuspoptError, match="sweep axes: seat_height"):
        so.sweep(HC, ROAD, 20.0, seat_height=[0.5, height], progress=False)


def test_pitch_inertia_needs_a_plausible_dynamic_index():
    with pytest.raises(so.SuspoptError, match=r"pitch_inertia = 0.001 kg m\^2 is a dynamic "
                                              r"index .* outside the plausible range"):
        CAR.replace(pitch_inertia=1e-3)
    with pytest.raises(so.SuspoptError, match="dynamic index"):
        HC.replace(pitch_inertia=1e-3)
    with pytest.raises(so.SuspoptError, match="sweep axes: pitch_inertia"):
        so.sweep(HC, ROAD, 20.0, pitch_inertia=[1e-3, 2000.0], progress=False)
    lo, hi = DYNAMIC_INDEX_RANGE
    for index in (lo, hi):
        hc = CAR.replace(pitch_inertia=index * MAB, seat=SEAT).half_car()
        assert np.all(np.isfinite(so.half_car_gain_squared(hc, F, "seat_accel_x", 20.0)))


def test_a_seat_at_either_axle_is_accepted():
    for position in (-1.605, 1.07):  # typed as a user would: -(L - a) and a
        car = CAR.replace(seat=Seat(80.0, 5e4, 1000.0, position, 0.5))
        hc = car.half_car()
        assert float(hc.seat_position) == position
    with pytest.raises(so.SuspoptError, match=r"-1.605 <= seat.position <= 1.07 m"):
        CAR.replace(seat=Seat(80.0, 5e4, 1000.0, -1.61, 0.5))


def test_speed_limit_above_any_road_is_refused(tmp_path):
    with pytest.raises(so.SuspoptError, match=r"speed_limit = .* \(1e\+06 km/h\) is above 300"):
        Segment("a", 1e3, ROAD, 1e6 * KMH)
    assert Segment("a", 1e3, ROAD, MAX_SPEED_LIMIT_KMH * KMH).speed_limit > 83.3
    text = so.reference_route().to_toml().replace("speed_limit_kmh = 110.0",
                                                  "speed_limit_kmh = 1000000.0", 1)
    path = tmp_path / "fast.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(so.SuspoptError, match=r"fast.toml: route.segment\[0\].*above 300"):
        Route.from_toml(path)
    code, _out, err = cli("trips", "--route", path)
    one_line_error(code, err, "fast.toml", "above 300 km/h")


def test_cli_refuses_a_seat_height_in_millimetres(tmp_path):
    path = tmp_path / "car.toml"
    path.write_text(CAR.replace(pitch_inertia=2900.0, seat=SEAT).to_toml()
                    .replace("height = 0.6", "height = 600.0"), encoding="utf-8")
    for command in (("sweep", "--damping", "1000,2000", "--speed-kmh", "60", "--out",
                     tmp_path / "rows.csv"), ("trips", "--exposure-limit", "0.6")):
        code, out, err = cli(*command, "--vehicle", path)
        one_line_error(code, err, "car.toml", "vehicle.seat.height = 600.0",
                       "600 mm is 0.6")
        assert out == ""


@FEW
@given(st.floats(-1e4, 1e4), st.floats(1e-4, 1e4))
def test_hypothesis_seat_height_and_dynamic_index(height, index):
    """Any seat height and pitch inertia: a half car with finite responses, or one error."""
    try:
        hc = CAR.replace(pitch_inertia=index * MAB,
                         seat=Seat(80.0, 5e4, 1000.0, 0.3, height)).half_car()
    except so.SuspoptError as exc:
        assert "\n" not in str(exc)
        lo, hi = DYNAMIC_INDEX_RANGE
        assert abs(height) > 3.0 or not lo <= index <= hi
        return
    assert np.all(np.isfinite(so.half_car_gain_squared(hc, F, "seat_accel_x", 20.0)))
    assert HALF_CAR_DATA_RANGES["seat.height"] == (-3.0, 3.0)


# ---- 5.5: tabulated roads and limits in plausible ranges --------------------------------

@pytest.mark.parametrize("g, word", [([1e-6, 1e300], r"psd_values\[1\] = 1e\+300"),
                                     ([1e-6, 5e-324], r"psd_values\[1\] = 5e-324"),
                                     ([1e-6, 1e-31], r"psd_values\[1\] = 1e-31")])
def test_tabulated_psd_outside_the_range_names_the_sample(g, word):
    with pytest.raises(so.SuspoptError, match=word + r" m\^3 \(at spatial_frequency 1.0"):
        so.TabulatedRoad([0.01, 1.0], g)


def test_tabulated_points_too_close_or_too_steep_are_refused():
    with pytest.raises(so.SuspoptError, match=r"spatial_frequency\[1\] = 0.1 and \[2\]"):
        so.TabulatedRoad([0.01, 0.1, 0.1 + 1e-9, 1.0], [1e-3, 1e-5, 1e-5, 1e-8])
    with pytest.raises(so.SuspoptError, match=r"psd_values\[1\], \[2\] .* slope .* steeper "
                                              "than 1000"):  # made trips' gap nan
        so.TabulatedRoad([0.01, 0.1, 0.1 * (1 + 1e-6), 1.0], [1e-2, 1e-4, 1e-6, 1e-8])
    with pytest.raises(so.SuspoptError, match="first interval's slope .* = -19.93 is steeper"):
        so.TabulatedRoad([0.01, 0.02, 1.0], [1e-3, 1e-9, 1e-11])
    with pytest.raises(so.SuspoptError, match="last interval's slope .* = -19.93 is steeper"):
        so.TabulatedRoad([0.01, 0.5, 1.0], [1e-5, 1e-7, 1e-13])


def test_cli_trips_on_an_extreme_table_is_one_line(tmp_path):
    path = tmp_path / "route.toml"
    path.write_text('[route]\n[[route.segment]]\nname = "m"\nlength_km = 10.0\n'
                    'speed_limit_kmh = 90.0\n'
                    'road = { spatial_frequency = [0.01, 1.0], psd_values = [1e-6, 1e300] }\n',
                    encoding="utf-8")
    code, out, err = cli("trips", "--route", path)
    one_line_error(code, err, "route.toml", "psd_values[1] = 1e+300")
    assert out == ""


@FEW
@given(st.lists(st.floats(-6.0, 3.0), min_size=2, max_size=4, unique=True),
       st.lists(st.floats(-330.0, 310.0), min_size=4, max_size=4))
def test_hypothesis_tables_are_usable_or_refused(log_n, log_g):
    n = 10.0 ** np.sort(np.asarray(log_n))
    with np.errstate(over="ignore", under="ignore"):
        g = 10.0 ** np.asarray(log_g[: n.size])
    try:
        road = so.TabulatedRoad(n, g)
    except so.SuspoptError as exc:
        assert "\n" not in str(exc) and "road" in str(exc)
        return
    assert np.all((g >= TABLE_PSD_RANGE[0]) & (g <= TABLE_PSD_RANGE[1]))
    ln, lg = np.log(n), np.log(g)
    assert abs((lg[1] - lg[0]) / (ln[1] - ln[0])) <= TABLE_END_SLOPE
    ms = so.mean_square(FRONT, road, 20.0, "travel")
    assert np.isfinite(ms) and ms >= 0


@pytest.mark.parametrize("name, value", [("exposure_limit", 1e-200), ("vdv_limit", 1e-100),
                                         ("exposure_limit", 3e6), ("vdv_limit", 1e300),
                                         ("tyre_force_ratio_limit", 5.0),
                                         ("travel_rms_limit", 1e-12),
                                         ("segment_rms_limit", 1e-9)])
def test_limits_outside_their_plausible_range_are_refused(name, value):
    kwargs = {name: value}
    with pytest.raises(so.SuspoptError, match=re.escape(f"{name} = {value!r} ") + ".* plausible"):
        Limits(**kwargs)
    lo, hi = LIMIT_RANGES[name]
    assert getattr(Limits(**{name: lo}), name) == lo and getattr(Limits(**{name: hi}), name) == hi


@pytest.mark.parametrize("flag, value", [("--exposure-limit", "1e-200"),
                                         ("--vdv-limit", "1e-100")])
def test_cli_tiny_limits_are_one_line(flag, value):
    code, out, err = cli("trips", flag, value)
    line = one_line_error(code, err, flag.lstrip("-").replace("-", "_"), "plausible range")
    assert "ZeroDivision" not in line and out == ""


@FEW
@given(st.sampled_from(sorted(LIMIT_RANGES)), st.floats(-400, 300))
def test_hypothesis_limits_in_range_give_finite_caps(name, exponent):
    value = 10.0 ** exponent
    lo, hi = LIMIT_RANGES[name]
    try:
        limits = Limits(**{name: value})
    except so.SuspoptError as exc:
        assert not lo <= value <= hi and "\n" not in str(exc)
        return
    assert lo <= value <= hi
    caps = [limits.exposure_cap, limits.vdv_cap or 1.0]
    caps += [c for _n, c in limits.mean_square_caps(FRONT.static_wheel_load).values()]
    assert all(0 < c < math.inf for c in caps)
