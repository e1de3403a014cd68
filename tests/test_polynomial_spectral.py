"""Half car in the one engine (issue 10): so.rms / mean_square / response_psd /
frequency_response take a HalfCar; the half-car rule's accuracy against a converged
reference; weighting per output; the seat's A(8); bad input; a fuzz test."""

import math

import numpy as np
import pytest
import scipy.integrate
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import suspopt as so
from suspopt.errors import SuspoptError
from suspopt.models.half_car import (
    HALF_CAR_OUTPUTS,
    Seat,
    half_car,
)
from suspopt.models.half_car_frequency import half_car_polynomials, half_car_response
from suspopt.spectra import polynomial as hs
from suspopt.spectra.grid import FrequencyGrid

CAR = so.reference_car()
HC = half_car(CAR)
M, A, B = CAR.total_sprung_mass, CAR.cog_to_front_axle, CAR.cog_to_rear_axle
SEAT = Seat(mass=80.0, stiffness=80 * (2 * np.pi * 4) ** 2, damping=0.5 * 80 * 2 * np.pi * 4,
            position=0.3, height=0.6)
HCS = half_car(CAR, pitch_inertia=1.1 * M * A * B, seat=SEAT)
OUTS = tuple(HALF_CAR_OUTPUTS)
SEAT_W = {"seat_accel_z": "Wk", "seat_accel_x": "Wd"}


def reference_grid(tau, phase=0.5, du=0.01, f_min=0.1, f_max=50.0):
    """Gauss-Legendre (16) on panels of <= ``phase`` rad of omega tau and <= ``du`` in ln f."""
    lo, hi = np.log(2 * np.pi * f_min), np.log(2 * np.pi * f_max)
    u = np.linspace(lo, hi, math.ceil((hi - lo) / du) + 1)
    cuts = []
    for u0, u1 in zip(u[:-1], u[1:], strict=True):
        w0, w1 = math.exp(u0), math.exp(u1)
        cuts.append(np.log(np.linspace(w0, w1, max(1, math.ceil(tau * (w1 - w0) / phase)) + 1))
                    [:-1])
    cuts = np.concatenate(cuts + [u[-1:]])
    x, wx = np.polynomial.legendre.leggauss(16)
    half, mid = 0.5 * np.diff(cuts)[:, None], 0.5 * (cuts[1:] + cuts[:-1])[:, None]
    om = np.exp((mid + half * x).ravel())
    return FrequencyGrid(om / (2 * np.pi), (half * wx).ravel() * om, band=(f_min, f_max))


# --------------------------------------------------------------------------- dynamic index 1
@pytest.mark.parametrize("speed", [1.0, 22.22, 40.0])
def test_dynamic_index_one_equals_the_quarter_car_corners(speed):
    road = so.PowerLawRoad(10e-6, 2.5)
    grid = FrequencyGrid.default()
    pairs = {"front": {"front_body_accel": "sprung_accel", "front_travel": "travel",
                       "front_tyre_force": "tyre_force"},
             "rear": {"rear_body_accel": "sprung_accel", "rear_travel": "travel",
                      "rear_tyre_force": "tyre_force"}}
    half = so.rms(HC, road, speed, OUTS[2:8], grid)
    weighted = so.rms(HC, road, speed, ("front_body_accel", "rear_body_accel"), grid, "Wk")
    for axle, names in pairs.items():
        qc = CAR.corner(axle)
        quarter = so.rms(qc, road, speed, tuple(names.values()), grid)
        for h, q in names.items():
            assert half[h] == pytest.approx(quarter[q], rel=1e-10, abs=0)
        wq = so.rms(qc, road, speed, "sprung_accel", grid, "Wk")
        assert weighted[f"{axle}_body_accel"] == pytest.approx(wq, rel=1e-10, abs=0)
    # and the half car's own default rule agrees too
    own = so.rms(HC, road, speed, "front_tyre_force")
    assert own == pytest.approx(so.rms(CAR.corner("front"), road, speed, "tyre_force"), rel=1e-9)


# --------------------------------------------------------------------------- the rule
@pytest.mark.parametrize("speed", [1.0, 5.5, 22.22, 40.0])
@pytest.mark.parametrize("waviness", [2.0, 3.0])
def test_default_rule_within_1e_6_of_a_converged_reference(speed, waviness):
    road = so.PowerLawRoad(1e-6, waviness)
    weighting = {"seat_accel_z": "Wk", "seat_accel_x": "Wd", "heave_accel": "Wk"}
    ref_grid = reference_grid(HCS.wheelbase / speed)
    for w in (None, weighting):
        got = so.mean_square(HCS, road, speed, OUTS, weighting=w)
        ref = so.mean_square(HCS, road, speed, OUTS, ref_grid, weighting=w)
        for o in OUTS:
            assert got[o] == pytest.approx(ref[o], rel=1e-6, abs=0), (o, w)


def test_reference_rule_against_scipy_quad():
    """The reference itself converged: scipy quad on the exact |H|^2 at 1 m/s (135 periods)."""
    speed, road, out = 1.0, so.PowerLawRoad(1e-6, 2.0), "rear_tyre_force"
    delta, nf, nr = half_car_polynomials(HCS, out)
    tau = HCS.wheelbase / speed

    def integrand(omega):
        s = 1j * omega
        h = (np.polyval(nf[::-1], s) + np.polyval(nr[::-1], s) * np.exp(-s * tau)) \
            / np.polyval(delta[::-1], s)
        # G_zr = v^(w-1) Phi omega^(-w) (PowerLawRoad.psd's docstring), in plain numpy
        return abs(h) ** 2 * speed ** (road.waviness - 1) * road.severity * omega ** (
            -road.waviness)

    lo, hi = 2 * np.pi * 0.1, 2 * np.pi * 50.0
    edges = np.linspace(lo, hi, 401)
    quad = sum(scipy.integrate.quad(integrand, a, b, epsabs=0, epsrel=1e-12, limit=200)[0]
               for a, b in zip(edges[:-1], edges[1:], strict=True))
    ref = so.mean_square(HCS, road, speed, out, reference_grid(tau))
    assert ref == pytest.approx(quad, rel=1e-9)
    assert so.mean_square(HCS, road, speed, out) == pytest.approx(quad, rel=1e-6)


def test_rule_grows_with_the_delay_and_is_the_default_at_speed():
    slow, fast = so.half_car_grid(1.0, 2.7), so.half_car_grid(40.0, 2.7)
    assert slow.size > fast.size >= 256 and slow.size % 64 == 0
    assert np.isclose(slow.weights.sum(), FrequencyGrid.default().weights.sum(), rtol=1e-12)


# --------------------------------------------------------------------------- weighting, psd
def test_weighting_mapping_per_output():
    road, v = so.PowerLawRoad(10e-6, 2.5), 20.0
    both = so.rms(HCS, road, v, ("seat_accel_z", "seat_accel_x", "pitch_accel"),
                  weighting=SEAT_W)
    assert both["seat_accel_z"] == pytest.approx(so.rms(HCS, road, v, "seat_accel_z",
                                                        weighting="Wk"), rel=1e-13)
    assert both["seat_accel_x"] == pytest.approx(so.rms(HCS, road, v, "seat_accel_x",
                                                        weighting="Wd"), rel=1e-13)
    assert both["pitch_accel"] == so.rms(HCS, road, v, "pitch_accel")
    # one name weights every m/s^2 output but not pitch [rad/s^2]
    one = so.rms(HCS, road, v, ("heave_accel", "pitch_accel"), weighting="Wk")
    assert one["pitch_accel"] == both["pitch_accel"]
    assert one["heave_accel"] < so.rms(HCS, road, v, "heave_accel")
    # the quarter car takes a mapping too
    qc = CAR.corner("front")
    assert so.rms(qc, road, v, "sprung_accel", weighting={"sprung_accel": "Wk"}) == \
        so.rms(qc, road, v, "sprung_accel", weighting="Wk")


def test_response_psd_integrates_to_the_mean_square():
    """On a rule that resolves every peak (no refinement) the PSD's sum is the mean square.
    The half car's own rule (384 nodes) is refined at the seat (4.1 Hz, damping ratio
    0.26, below what its panels resolve to 1e-12: spectra/peaks.py): its plain sum erred
    9.7e-11, the refined mean square agrees with a 64 000-node rule to 1e-15."""
    road, v = so.PowerLawRoad(10e-6, 2.5), 13.0
    outs = ("seat_accel_z", "front_travel")
    grid = so.FrequencyGrid.gauss_log(0.1, 50.0, 400, 16)
    psd = so.response_psd(HCS, road, v, outs, grid.freq_hz, weighting=SEAT_W)
    ms = so.mean_square(HCS, road, v, outs, grid, SEAT_W)
    own = so.mean_square(HCS, road, v, outs, so.half_car_grid(v, HCS.wheelbase), SEAT_W)
    for o in psd:
        assert np.sum(psd[o] * grid.weights) == pytest.approx(ms[o], rel=1e-12)
        assert own[o] == pytest.approx(ms[o], rel=1e-12)


def test_frequency_response_dispatch():
    f = np.geomspace(0.1, 30, 7)
    qc = CAR.corner("rear")
    from suspopt.models.quarter_car import frequency_response

    assert np.array_equal(so.frequency_response(qc, f, "travel"),
                          frequency_response(qc, f, "travel"))
    h = so.frequency_response(HCS, f, "seat_accel_z", speed=15.0)
    assert np.array_equal(h, half_car_response(HCS, f, "seat_accel_z", 15.0))
    with pytest.raises(SuspoptError, match="speed"):
        so.frequency_response(HCS, f, "seat_accel_z")


def test_batches_and_gradient():
    import jax

    from suspopt._jax import jnp, x64

    road = so.PowerLawRoad(10e-6, 2.5)
    dampers = np.array([1500.0, 2500.0, 4000.0])
    batch = so.rms(HCS.replace(front_damping=dampers), road, np.array([[10.0], [25.0]]),
                   "front_body_accel")
    assert batch.shape == (2, 3)
    assert batch[1, 2] == pytest.approx(so.rms(HCS.replace(front_damping=4000.0), road, 25.0,
                                               "front_body_accel"), rel=1e-12)
    grid = so.half_car_grid(20.0, HCS.wheelbase)

    @x64
    def grad_and_fd():
        def f(d):
            return hs.polynomial_mean_squares(HCS.replace(front_damping=d), road, 20.0,
                                            jnp.asarray(grid.omega), jnp.asarray(grid.weights),
                                            ("seat_accel_z",), ("Wk",))[0]
        g = float(jax.grad(f)(jnp.float64(2000.0)))
        fd = (float(f(2000.5)) - float(f(1999.5))) / 1.0
        return g, fd

    g, fd = grad_and_fd()
    assert g == pytest.approx(fd, rel=1e-5)


# --------------------------------------------------------------------------- the seat's A(8)
def test_seat_exposure_is_the_directive_combination():
    road, v = so.PowerLawRoad(10e-6, 2.5), 22.22
    e = so.seat_exposure(HCS, road, v)
    assert e.a_wz == pytest.approx(so.rms(HCS, road, v, "seat_accel_z", weighting="Wk"))
    assert e.a_wx == pytest.approx(so.rms(HCS, road, v, "seat_accel_x", weighting="Wd"))
    assert e.value == max(e.a_wz, 1.4 * e.a_wx)
    assert e.binding == ("x" if 1.4 * e.a_wx > e.a_wz else "z")
    four = so.seat_exposure(HCS, road, v, hours=4.0)
    assert four.value == pytest.approx(e.value * math.sqrt(0.5), rel=1e-14)
    tall = HCS.replace(seat_height=1.2, seat_position=0.0)
    batch = so.seat_exposure(tall.replace(seat_height=np.array([0.05, 1.2])), road, v)
    assert list(batch.binding) == ["z", "x"]


# --------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("call, field", [
    (lambda: so.rms(HC, so.PowerLawRoad(1e-6, 2), 10, "seat_accel_z"), "seat_accel_z"),
    (lambda: so.rms(HCS, so.PowerLawRoad(1e-6, 2), 10, "sprung_accel"), "sprung_accel"),
    (lambda: so.rms(HCS, so.PowerLawRoad(1e-6, 2), 10, "seat_accel_z",
                    weighting={"seat_z": "Wk"}), "seat_z"),
    (lambda: so.rms(HCS, so.PowerLawRoad(1e-6, 2), 10, "seat_accel_z",
                    weighting={"front_travel": "Wk"}), "front_travel"),
    (lambda: so.rms(HCS, so.PowerLawRoad(1e-6, 2), 10, "seat_accel_z",
                    weighting={"seat_accel_z": "Wq"}), "Wq"),
    (lambda: so.rms(CAR.corner("front"), so.PowerLawRoad(1e-6, 2), 10, "sprung_accel",
                    weighting={"seat_accel_z": "Wk"}), "seat_accel_z"),
    (lambda: so.rms(HCS, so.PowerLawRoad(1e-6, 2), 10, "seat_accel_z",
                    FrequencyGrid.default(0.1, math.inf)), "inf"),
    (lambda: so.rms(HCS, so.PowerLawRoad(1e-6, 2), -3.0, "seat_accel_z"), "speed"),
    (lambda: so.seat_exposure(HC, so.PowerLawRoad(1e-6, 2), 10.0), "seat_accel_z"),
])
def test_bad_input_names_the_field(call, field):
    with pytest.raises(SuspoptError, match=field):
        call()


# --------------------------------------------------------------------------- fuzz
@settings(max_examples=8, deadline=None, suppress_health_check=list(HealthCheck))
@given(kf=st.floats(15e3, 62e3), dr=st.floats(1e3, 9e3), di=st.floats(0.8, 1.2),
       v=st.floats(1.0, 40.0), w=st.floats(2.0, 3.0),
       weighting=st.sampled_from([None, "Wk", SEAT_W, {"heave_accel": "Wd"}, {"bogus": "Wk"}]))
def test_fuzz_rms_finite_or_one_error(kf, dr, di, v, w, weighting):
    hc = HCS.replace(front_spring_stiffness=kf, rear_damping=dr, pitch_inertia=di * M * A * B)
    road = so.PowerLawRoad(1e-6, w)
    try:
        r = so.rms(hc, road, v, ("heave_accel", "seat_accel_z", "rear_tyre_force"),
                   weighting=weighting)
    except SuspoptError as e:
        assert "bogus" in str(e)
        return
    assert all(np.isfinite(x) and x > 0 for x in r.values())


# --------------------------------------------------------------------------- sharp resonances
def _light(damping):
    """Dynamic index 1, no seat, no tyre damping, the given suspension damping [Ns/m]."""
    return half_car(CAR).replace(front_damping=damping, rear_damping=damping,
                                 front_tyre_damping=0.0, rear_tyre_damping=0.0)


def test_undamped_half_car_is_infinite_with_a_warning_in_rms_and_sweep():
    """Regression: with no damping at all the default rule returned a finite 8.09 m/s^2."""
    road = so.PowerLawRoad(1e-6, 2.5)
    with pytest.warns(RuntimeWarning, match="no damping"):
        assert so.rms(_light(0.0), road, 20.0, "heave_accel") == math.inf
    with pytest.warns(RuntimeWarning, match="no damping"):
        df = so.sweep(_light(1000.0), road=road, speed=20.0, output=("front_body_accel",),
                      progress=False, front_damping=[0.0, 1000.0])
    col = df["front_body_accel_rms"].to_numpy()
    assert col[0] == math.inf and math.isfinite(col[1])


def test_lightly_damped_resonances_are_refined_to_the_quarter_car():
    """1 Ns/m and no tyre damping: peaks far narrower than the rule's node gaps.  The
    half car at dynamic index 1 must still equal the quarter-car corners (whose own
    refinement is tested in test_model.py), in rms and in the sweep."""
    road, hc = so.PowerLawRoad(1e-6, 2.5), _light(1.0)
    front, rear = CAR.replace(tyre_damping=0.0).corner("front"), \
        CAR.replace(tyre_damping=0.0).corner("rear")
    got = so.rms(hc, road, 20.0, ("front_body_accel", "rear_travel"))
    assert got["front_body_accel"] == pytest.approx(
        so.rms(front.replace(damping=1.0), road, 20.0, "sprung_accel"), rel=1e-9)
    assert got["rear_travel"] == pytest.approx(
        so.rms(rear.replace(damping=1.0), road, 20.0, "travel"), rel=1e-9)
    df = so.sweep(hc, road=road, speed=20.0, output=("front_body_accel",), progress=False,
                  front_damping=[1.0, 1000.0])
    # the sweep's rule is graded at the box's resonances (delay_moments.sweep_rule), so
    # it integrates this design on other nodes than so.rms's refined rule: both within
    # their bounds (measured 4e-12 apart)
    assert df["front_body_accel_rms"].iloc[0] == pytest.approx(got["front_body_accel"],
                                                               rel=1e-10)
    assert df["front_body_accel_rms"].iloc[0] == pytest.approx(
        so.rms(front.replace(damping=1.0), road, 20.0, "sprung_accel"), rel=1e-9)
