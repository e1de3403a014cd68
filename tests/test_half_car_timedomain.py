"""Half car in the time domain (issue 10): ``so.simulate(hc, x, z, speed)`` with the rear
wheel on the front wheel's road L / v later.  Exact against scipy.signal.lsim of the state
space with the delayed input, equal to the quarter-car corners at dynamic index 1, and its
mean squares agree with the spectral ones (half_car_gain_squared on a fine quadrature)."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy import signal
from scipy.integrate import trapezoid

import suspopt as so
from suspopt.errors import SuspoptError
from suspopt.models.half_car import HALF_CAR_OUTPUTS, Seat
from suspopt.models.half_car_frequency import half_car_gain_squared
from suspopt.models.half_car_modes import half_car_state_space
from suspopt.models.half_car_timedomain import delayed_inputs

CAR = so.reference_car()
A_COG, B_COG = CAR.cog_to_front_axle, CAR.cog_to_rear_axle
DI1 = CAR.total_sprung_mass * A_COG * B_COG
SEAT = Seat.from_frequency(80.0, 4.0, 0.25, position=0.4, height=0.6)
ROAD = so.PowerLawRoad(severity=10e-6, waviness=2.5)


def seated(index=0.8, tyre_damping=0.0, seat=SEAT):
    car = CAR.replace(tyre_damping=tyre_damping)
    return car.half_car(pitch_inertia=index * DI1, seat=seat)


# --------------------------------------------------------------------------- the oracle
def lsim_reference(hc, x, z, speed, sub):
    """scipy.signal.lsim of the state space, inputs u_front(t) = r(x0 + L + v t) and
    u_rear(t) = r(x0 + v t) of the piecewise-linear road r, on a grid dt / sub that holds
    every knot the front wheel crosses (so lsim's linear interpolation is the road)."""
    A, B, C, D = half_car_state_space(hc)
    names = list(C)
    dx = x[1] - x[0]
    L = float(hc.wheelbase)
    k_count = int(math.floor((x.size - 1) - L / dx + 1e-9)) + 1
    t = np.arange((k_count - 1) * sub + 1) * (dx / sub / speed)
    pos = x[0] + speed * t
    u = np.stack([np.interp(pos + L, x, z), np.interp(pos, x, z)], axis=1)
    Cm, Dm = np.vstack([C[n] for n in names]), np.vstack([D[n] for n in names])
    B0, B1 = B[:, :2], (B[:, 2:] if B.shape[1] == 4 else np.zeros_like(B[:, :2]))
    D0 = Dm[:, :2]
    D1 = Dm[:, 2:] if Dm.shape[1] == 4 else np.zeros_like(D0)
    # x~ = x - B1 u removes u' from the state equation: x~' = A x~ + (A B1 + B0) u
    sys = signal.StateSpace(A, A @ B1 + B0, Cm, Cm @ B1 + D0)
    x0 = -np.linalg.solve(A, B0 @ u[0])
    _, y, _ = signal.lsim(sys, u, t, X0=x0 - B1 @ u[0])
    y, ts = y[::sub], t[::sub]
    # u' at the samples: the rear on knots (mean of the adjacent slopes), the front on
    # knots or inside a segment (its slope)
    slope = np.diff(z) / dx * speed
    knot = np.gradient(z, dx) * speed
    rear_v = knot[:k_count]
    j = (pos[::sub] + L - x[0]) / dx
    on_knot = np.abs(j - np.round(j)) < 1e-6
    seg = np.minimum(np.floor(j + 1e-9).astype(int), slope.size - 1)
    front_v = np.where(on_knot, knot[np.minimum(np.round(j).astype(int), z.size - 1)],
                       slope[seg])
    y = y + np.stack([front_v, rear_v], 1) @ D1.T
    return ts, {n: y[:, i] for i, n in enumerate(names)}


@pytest.mark.parametrize("dx, sub", [(0.025, 1), (0.05, 2), (0.02, 4)],
                         ids=["L/dx whole", "phase 1/2", "phase 3/4"])
@pytest.mark.parametrize("tyre_damping", [0.0, 150.0], ids=["no tyre damping", "tyre damping"])
def test_exact_against_lsim_of_the_delayed_state_space(dx, sub, tyre_damping):
    hc = seated(tyre_damping=tyre_damping)
    x, z = so.road_profile(ROAD, 30.0, dx, seed=11)
    speed = 17.0
    df = so.simulate(hc, x, z, speed)
    t_ref, ref = lsim_reference(hc, x, z, speed, sub)
    assert len(df) == t_ref.size
    np.testing.assert_allclose(df["time"].to_numpy(), t_ref, rtol=1e-12, atol=1e-12)
    assert list(df.columns) == ["time", *HALF_CAR_OUTPUTS]
    for name, y in ref.items():
        scale = np.max(np.abs(y))
        err = np.max(np.abs(df[name].to_numpy() - y)) / scale
        assert err < 1e-9, (name, err)


def test_dynamic_index_one_is_the_two_quarter_car_corners():
    """Without a seat at I = M a b the axles decouple: each is its corner's simulation,
    the front on the record shifted by the wheelbase (L / dx whole here)."""
    hc = CAR.half_car()
    dx, speed = 0.025, 22.0
    x, z = so.road_profile(ROAD, 80.0, dx, seed=2)
    df = so.simulate(hc, x, z, speed)
    m = round(float(hc.wheelbase) / dx)
    k = len(df)
    assert k == x.size - m
    pairs = {"front": slice(m, m + k), "rear": slice(0, k)}
    for axle, sl in pairs.items():
        qc = so.simulate(CAR.corner(axle), x[sl], z[sl], speed)
        for half, quarter in ((f"{axle}_travel", "travel"),
                              (f"{axle}_body_accel", "sprung_accel"),
                              (f"{axle}_tyre_force", "tyre_force")):
            a, b = df[half].to_numpy(), qc[quarter].to_numpy()
            assert np.max(np.abs(a - b)) < 1e-9 * np.max(np.abs(b)), (half, quarter)


# --------------------------------------------------------------------------- spectral rms
FINE, BINS = 200_001, 8192  # one shape for every gain call: one compilation per output


def spectral_references(hc, road, band, speed, names, n, dx):
    """Per output: (the fine quadrature int |H(v Omega)|^2 Phi(Omega) dOmega over the band,
    a trapezoid on 200001 points; the record's bins |H_k|^2 Phi_k dOmega)."""
    fine = np.linspace(band[0], band[1], FINE)  # [rad/m]
    d_omega = 2 * np.pi / (n * dx)
    bins = np.arange(1, n // 2 + 1) * d_omega
    bins = bins[(bins >= band[0] - 1e-9 * d_omega) & (bins <= band[1] + 1e-9 * d_omega)]
    assert bins.size <= BINS
    omega = np.concatenate([fine, bins, np.full(BINS - bins.size, bins[0])])
    phi = np.asarray(road.spatial_psd(omega))
    out = {}
    for name in names:
        g = half_car_gain_squared(hc, speed * omega / (2 * np.pi), name, speed) * phi
        out[name] = (trapezoid(g[:FINE], fine), g[FINE:FINE + bins.size] * d_omega)
    return out


def test_rms_equals_spectral_on_a_whole_period():
    """Exact amplitudes, one full period of the (periodic) profile after a period of
    lead-in: no statistical error left; the time rms is the spectral rms within the
    first-order hold's error (dx = 0.02 m) and the record's bin width."""
    hc, speed, dx = seated(), 20.0, 0.02
    band = (2 * np.pi * 0.3 / speed, 2 * np.pi * 30.0 / speed)
    x, z = so.road_profile(ROAD, 400.0, dx, seed=5, band=band)
    n = x.size
    df = so.simulate(hc, np.arange(2 * n) * dx, np.tile(z, 2), speed)
    tail = df.iloc[-n:]  # one whole period, the transient long gone (20 s at 20 m/s)
    refs = spectral_references(hc, ROAD, band, speed, list(df.columns[1:]), n, dx)
    for name, (quad, power) in refs.items():
        ms = float(np.mean(tail[name].to_numpy() ** 2))
        riemann = float(np.sum(power))
        assert abs(ms / riemann - 1) < 1.5e-3, (name, ms / riemann - 1)  # measured <= 5.4e-4
        assert abs(ms / quad - 1) < 5e-3, (name, ms / quad - 1)  # measured <= 2.3e-3


@pytest.mark.parametrize("seed", [0, 1])
def test_rms_within_statistical_error_on_a_long_record(seed):
    """A 2 km Gaussian record (Rayleigh amplitudes, not periodic): each mean square is the
    spectral one within 4 standard deviations of a record's mean square, sigma^2 =
    sum_k (|H_k|^2 Phi_k dOmega)^2 / (sum_k |H_k|^2 Phi_k dOmega)^2 (one exponential
    power per bin)."""
    hc, speed, dx = seated(index=1.2), 15.0, 0.02
    road = so.iso8608_road("C")
    band = (2 * np.pi * 0.3 / speed, 2 * np.pi * 30.0 / speed)
    x, z = so.road_profile(road, 2000.0, dx, seed=seed, band=band, amplitudes="rayleigh")
    df = so.simulate(hc, x, z, speed)
    skip = int(10.0 / df.attrs["dt"])  # the start transient
    refs = spectral_references(hc, road, band, speed, list(df.columns[1:]), x.size, dx)
    for name, (quad, power) in refs.items():
        ms = float(np.mean(df[name].to_numpy()[skip:] ** 2))
        sigma = math.sqrt(np.sum(power**2)) / np.sum(power)
        assert 0.005 < sigma < 0.1
        assert abs(ms / quad - 1) < 4 * sigma, (name, (ms / quad - 1) / sigma)


# --------------------------------------------------------------------------- conventions
def test_start_when_the_rear_wheel_enters_and_attrs():
    hc = seated()
    dx, speed = 0.05, 10.0
    x = 3.0 + np.arange(200) * dx
    z = np.zeros_like(x)
    z[x >= 7.0] = 0.01  # a 1 cm step at x = 7 m
    df = so.simulate(hc, x, z, speed)
    L = float(hc.wheelbase)
    assert len(df) == math.floor(199 - L / dx) + 1
    np.testing.assert_allclose(df["time"], np.arange(len(df)) * dx / speed, rtol=1e-12)
    assert df.attrs["delay"] == pytest.approx(L / speed)
    assert df.attrs["rear_start"] == 3.0 and df.attrs["front_start"] == pytest.approx(3.0 + L)
    assert df.attrs["model"] == "half-car" and df.attrs["dt"] == pytest.approx(dx / speed)
    # at rest until the front wheel meets the step at t = (7 - 3 - L) / v
    t_front = (7.0 - 3.0 - L - dx) / speed
    quiet = df["time"] < t_front
    assert np.all(np.abs(df.loc[quiet, "heave_accel"]) < 1e-15)
    assert np.max(np.abs(df["heave_accel"])) > 0.1
    # a step between x0 and x0 + L: the front wheel starts on it, the rear wheel meets it
    # at t = (5 - 3) / v; until then the car rests in static equilibrium on both heights
    z = np.where(x >= 5.0, 0.01, 0.0)
    df = so.simulate(hc, x, z, speed)
    before = df["time"] < (5.0 - 3.0 - dx) / speed
    assert before.sum() > 30
    for name in ("heave_accel", "pitch_accel", "seat_accel_z", "front_tyre_force",
                 "rear_tyre_force"):
        assert np.all(np.abs(df.loc[before, name]) < 1e-9), name
    assert np.max(np.abs(df["rear_tyre_force"])) > 100.0


def test_batch_equals_one_design_at_a_time_and_outputs():
    hc = seated(seat=Seat(mass=70.0, position=-0.3, height=0.5))  # a rigid seat
    batch = hc.replace(front_damping=np.array([2000.0, 4500.0]),
                       rear_spring_stiffness=np.array([[25e3], [35e3]]))
    x, z = so.road_profile(ROAD, 20.0, 0.05, seed=4)
    df = so.simulate(batch, x, z, 25.0, outputs=["seat_accel_z", "rear_travel"])
    assert df.attrs["batch_shape"] == (2, 2) and list(df.columns) == [
        "design", "time", "seat_accel_z", "rear_travel"]
    k = len(df) // 4
    for i, idx in enumerate(np.ndindex(2, 2)):
        one = hc.replace(front_damping=[2000.0, 4500.0][idx[1]],
                         rear_spring_stiffness=[25e3, 35e3][idx[0]])
        ref = so.simulate(one, x, z, 25.0, outputs="seat_accel_z")
        got = df[df["design"] == i]["seat_accel_z"].to_numpy()
        np.testing.assert_allclose(got, ref["seat_accel_z"].to_numpy(), rtol=1e-11,
                                   atol=1e-14)
    assert k == len(ref)
    no_seat = so.simulate(CAR.half_car(), x, z, 25.0)
    assert "seat_accel_z" not in no_seat.columns and "heave_accel" in no_seat.columns


@pytest.mark.parametrize("call, words", [
    (lambda x, z: so.simulate(CAR.half_car(), x[:40], z[:40], 10.0), "too short"),
    (lambda x, z: so.simulate(CAR.half_car().replace(cog_to_front_axle=np.array([1.0, 1.2])),
                              x, z, 10.0), "wheelbases"),
    (lambda x, z: so.simulate(CAR.half_car(), x, z, 10.0, outputs=["seat_accel_z"]),
     "needs a seat"),
    (lambda x, z: so.simulate(CAR.half_car(), x, z, 10.0, outputs=["travel"]), "not known"),
    (lambda x, z: so.simulate(CAR.half_car(), x, z, np.array([10.0, 20.0])), "one number"),
    (lambda x, z: so.simulate(CAR.half_car(), x, z, -1.0), "speed"),
    (lambda x, z: so.simulate(CAR.half_car(), x, np.where(x > 3, np.nan, z), 10.0),
     "not finite"),
    (lambda x, z: so.simulate("car", x, z, 10.0), "QuarterCar, a HalfCar or a LinearModel"),
])
def test_bad_input(call, words):
    x, z = so.road_profile(ROAD, 10.0, 0.05, seed=1)
    with pytest.raises(SuspoptError, match=words):
        call(x, z)


def test_delayed_inputs_are_the_road_under_each_wheel():
    x, z = so.road_profile(ROAD, 20.0, 0.05, seed=3)
    inp = delayed_inputs(z, 0.05, 2.675, 10.0)
    k = inp["u"].shape[0]
    pos = np.arange(k) * 0.05
    np.testing.assert_allclose(inp["u"][:, 0], np.interp(pos + 2.675, x, z), atol=1e-15)
    np.testing.assert_array_equal(inp["u"][:, 1], z[:k])
    assert inp["lead"] == 53 and inp["phase"] == pytest.approx(0.5)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(speed=st.floats(0.5, 60.0), dx=st.sampled_from([0.02, 0.05, 0.1]),
       a=st.sampled_from([0.9, 1.07, 1.3]),
       kind=st.sampled_from(["none", "rigid", "compliant"]),
       spike=st.one_of(st.none(), st.floats(allow_nan=True, allow_infinity=True)))
def test_fuzz_simulate(speed, dx, a, kind, spike):
    """Any speed, spacing, centre of gravity, seat and one odd sample: finite columns of
    the documented length, or one SuspoptError line."""
    seat = {"none": None, "rigid": Seat(mass=70.0), "compliant": SEAT}[kind]
    hc = CAR.replace(cog_to_front_axle=a).half_car(seat=seat)
    x = np.arange(120) * dx
    z = 0.01 * np.sin(2.1 * x) + 0.003 * np.cos(7.3 * x)
    if spike is not None:
        z[60] = spike
    try:
        df = so.simulate(hc, x, z, speed)
    except SuspoptError as exc:
        assert "\n" not in str(exc) and "np." not in str(exc)
        return
    assert len(df) == math.floor(119 - float(hc.wheelbase) / dx + 1e-9) + 1
    assert np.all(np.isfinite(df.to_numpy()))


@pytest.mark.parametrize("model", [CAR.corner("front"), CAR.half_car()], ids=["quarter", "half"])
def test_track_errors_show_plain_numbers(model):
    """Regression: the messages showed np.float64(inf) and np.float64(0.05)."""
    x = np.arange(200) * 0.05
    z = np.zeros_like(x)
    z[7] = np.inf
    with pytest.raises(SuspoptError, match=r"z\[7\] = inf is not finite") as info:
        so.simulate(model, x, z, 10.0)
    x2 = x.copy()
    x2[5] += 0.01
    with pytest.raises(SuspoptError, match="not uniformly spaced") as info2:
        so.simulate(model, x2, np.zeros_like(x), 10.0)
    for exc in (info.value, info2.value):
        assert "np." not in str(exc)


def test_a_road_higher_than_any_on_earth_is_refused():
    """Regression (hypothesis, 2026-12-15): a spike of 7.8e302 m passed check_track and the
    half-car simulation returned inf columns; now one error names the sample."""
    x = np.arange(120) * 0.05
    z = 0.01 * np.sin(2.1 * x)
    z[60] = 7.816057108097027e+302
    for model in (CAR.corner("front"), CAR.half_car()):
        with pytest.raises(SuspoptError, match=r"z\[60\] = 7\.81606e\+302 m is not a road"):
            so.simulate(model, x, z, 1.0)
