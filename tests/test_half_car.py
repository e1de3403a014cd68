"""Half car (issue 10): exact transfer functions against a per-frequency solve of the
equations of motion, python-control, the two quarter-car corners at dynamic index 1,
the wheelbase filter, batching and gradients, and bad input."""

import math

import control
import jax
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import suspopt as so
from suspopt.errors import SuspoptError
from suspopt.models.half_car import (
    HALF_CAR_OUTPUTS,
    HalfCar,
    Seat,
    half_car,
)
from suspopt.models.half_car_frequency import (
    half_car_gain_squared,
    half_car_polynomials,
    half_car_response,
)
from suspopt.models.half_car_modes import half_car_matrices, half_car_modes, half_car_state_space

F_HZ = np.geomspace(0.05, 80.0, 64)
OUTPUTS = tuple(HALF_CAR_OUTPUTS)


# --------------------------------------------------------------------------- the oracle
def oracle_matrices(hc):
    """M, C, K written out coordinate by coordinate (independent of half_car_modes)."""
    g = {n: float(getattr(hc, n)) for n in hc.present_fields()}
    a, b = g["cog_to_front_axle"], g["cog_to_rear_axle"]
    kind = hc.seat_kind
    n = 5 if kind == "compliant" else 4
    p = g.get("seat_position", 0.0)
    mats = []
    for spring, tyre, seat in (("spring_stiffness", "tyre_stiffness", "seat_stiffness"),
                               ("damping", "tyre_damping", "seat_damping")):
        kf, kr = 2 * g[f"front_{spring}"], 2 * g[f"rear_{spring}"]
        ktf, ktr = 2 * g[f"front_{tyre}"], 2 * g[f"rear_{tyre}"]
        ks = g[seat] if kind == "compliant" else 0.0
        K = np.zeros((n, n))
        K[0, 0] = kf + kr + ks
        K[0, 1] = K[1, 0] = a * kf - b * kr + p * ks
        K[1, 1] = a * a * kf + b * b * kr + p * p * ks
        K[0, 2] = K[2, 0] = -kf
        K[1, 2] = K[2, 1] = -a * kf
        K[0, 3] = K[3, 0] = -kr
        K[1, 3] = K[3, 1] = b * kr
        K[2, 2], K[3, 3] = kf + ktf, kr + ktr
        if n == 5:
            K[0, 4] = K[4, 0] = -ks
            K[1, 4] = K[4, 1] = -p * ks
            K[4, 4] = ks
        mats.append(K)
    M = np.diag([g["sprung_mass"], g["pitch_inertia"], 2 * g["front_unsprung_mass"],
                 2 * g["rear_unsprung_mass"]] + ([g["seat_mass"]] if n == 5 else []))
    if kind == "rigid":
        m = g["seat_mass"]
        M[:2, :2] += m * np.array([[1.0, p], [p, p * p]])
    return M, mats[1], mats[0], g


def oracle_response(hc, f_hz, output):
    """(H_front, H_rear) by numpy.linalg.solve of (-w^2 M + j w C + K) X = F per frequency."""
    M, C, K, g = oracle_matrices(hc)
    a, b = g["cog_to_front_axle"], g["cog_to_rear_axle"]
    out = np.zeros((2, len(f_hz)), complex)
    for i, f in enumerate(f_hz):
        w = 2 * math.pi * f
        s = 1j * w
        Z = -w * w * M + s * C + K
        for axle, row, side in ((0, 2, "front"), (1, 3, "rear")):
            T = {sd: g[f"{sd}_tyre_stiffness"] + s * g[f"{sd}_tyre_damping"]
                 for sd in ("front", "rear")}
            F = np.zeros(len(M), complex)
            F[row] = 2 * T[side]
            z, th, zf, zr, *rest = np.linalg.solve(Z, F)
            u = {"front": 1.0 if axle == 0 else 0.0, "rear": 1.0 if axle == 1 else 0.0}
            acc = s * s
            seat_z = (rest[0] if rest else z + g.get("seat_position", 0.0) * th)
            val = {"heave_accel": acc * z, "pitch_accel": acc * th,
                   "front_body_accel": acc * (z + a * th), "rear_body_accel": acc * (z - b * th),
                   "front_travel": zf - z - a * th, "rear_travel": zr - z + b * th,
                   "front_tyre_force": T["front"] * (u["front"] - zf),
                   "rear_tyre_force": T["rear"] * (u["rear"] - zr),
                   "seat_accel_z": acc * seat_z,
                   "seat_accel_x": acc * g.get("seat_height", 0.0) * th}[output]
            out[axle, i] = val
    return out


@st.composite
def designs(draw):
    u = lambda lo, hi: draw(st.floats(lo, hi))  # noqa: E731
    a, b = u(0.7, 1.9), u(0.7, 1.9)
    m = u(700.0, 2500.0)
    kind = draw(st.sampled_from(["none", "rigid", "compliant"]))
    seat = {}
    if kind != "none":
        sm = u(50.0, 110.0)
        height = u(0.05, 1.2) * draw(st.sampled_from([-1.0, 1.0]))
        seat = {"seat_mass": sm, "seat_position": u(-b, a), "seat_height": height}
        if kind == "compliant":
            k = sm * (2 * math.pi * u(1.0, 5.0)) ** 2
            seat |= {"seat_stiffness": k, "seat_damping": 2 * u(0.05, 0.5) * math.sqrt(k * sm)}
    wheel = {f"{side}_{name}": u(lo, hi) for side in ("front", "rear")
             for name, lo, hi in (("unsprung_mass", 25.0, 70.0),
                                  ("spring_stiffness", 12e3, 80e3), ("damping", 800.0, 7e3),
                                  ("tyre_stiffness", 140e3, 320e3), ("tyre_damping", 0.0, 600.0))}
    return HalfCar(sprung_mass=m, pitch_inertia=u(0.6, 1.4) * m * a * b, cog_to_front_axle=a,
                   cog_to_rear_axle=b, **wheel, **seat)


def outputs_of(hc):
    return [o for o in OUTPUTS if hc.seat_kind != "none" or not o.startswith("seat")]


def split_response(hc, output):
    """(H_front, H_rear) at F_HZ from the polynomial coefficients (public)."""
    delta, nf, nr = half_car_polynomials(hc, output)
    s = 2j * np.pi * F_HZ
    ev = lambda c: np.polynomial.polynomial.polyval(s, c)  # noqa: E731
    return np.stack([ev(nf) / ev(delta), ev(nr) / ev(delta)])


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(hc=designs(), speed=st.floats(1.0, 40.0), pick=st.integers(0, 2**16))
def test_oracle_agreement_drawn_output(hc, speed, pick):
    """Each example checks one output (drawn): every output is one compile per seat kind and
    function, so the examples spread the outputs instead of compiling all of them each time."""
    tau = float(hc.wheelbase) / speed
    delay = np.exp(-2j * np.pi * F_HZ * tau)
    outputs = outputs_of(hc)
    for output in (outputs[pick % len(outputs)],):
        ref = oracle_response(hc, F_HZ, output)
        got = split_response(hc, output)
        scale = np.abs(ref).max()
        # relative 1e-9 pointwise; the floor 1e-13 of the largest value is the oracle's own
        # rounding where a response vanishes (an exactly decoupled axle at dynamic index 1)
        excess = np.abs(got - ref) - (1e-9 * np.abs(ref) + 1e-13 * scale)
        assert excess.max() <= 0.0, output
        h = half_car_response(hc, F_HZ, output, speed)
        href = ref[0] + ref[1] * delay
        size = np.abs(ref[0]) + np.abs(ref[1])
        assert np.max(np.abs(h - href) / size) < 1e-9, output
        g2 = half_car_gain_squared(hc, F_HZ, output, speed)
        assert np.max(np.abs(g2 - np.abs(href) ** 2) / size ** 2) < 1e-9, output


@pytest.mark.parametrize("seat", [None, Seat(80.0, 4.5e4, 900.0, position=0.2, height=0.6),
                                  Seat(75.0, position=-0.3, height=0.5)])
def test_python_control_state_space(seat):
    car = so.reference_car().replace(tyre_damping=300.0)
    for tyre_damping in (0.0, 300.0):
        hc = half_car(car.replace(tyre_damping=tyre_damping), pitch_inertia=2400.0, seat=seat)
        A, B, C, D = half_car_state_space(hc)
        assert B.shape[1] == (4 if tyre_damping else 2)
        s = 2j * np.pi * F_HZ
        for output in outputs_of(hc):
            resp = control.ss(A, B, C[output], D[output])(s)  # (1, inputs, freqs)
            hf, hr = resp[0, 0], resp[0, 1]
            if B.shape[1] == 4:
                hf, hr = hf + s * resp[0, 2], hr + s * resp[0, 3]
            got = split_response(hc, output)
            ref = np.stack([hf, hr])
            scale = np.abs(ref).max()
            # python-control's (sI - A)^-1 on the unscaled A (entries ~1e4 next to 1) is the
            # less accurate side here (body accelerations to ~7e-9, against ~1e-12 of ours
            # from the per-frequency solve): the export is checked, not the engine.
            assert np.all(np.abs(got - ref) <= 1e-7 * np.abs(ref) + 1e-13 * scale), output


def test_dynamic_index_one_splits_into_the_report_corners():
    car = so.reference_car()
    hc = half_car(car)
    assert float(hc.dynamic_index) == pytest.approx(1.0, rel=1e-15)
    speed = 22.0
    delay = np.exp(-2j * np.pi * F_HZ * car.wheelbase / speed)
    pairs = {"front": ("front_body_accel", "front_travel", "front_tyre_force"),
             "rear": ("rear_body_accel", "rear_travel", "rear_tyre_force")}
    for axle, names in pairs.items():
        qc = car.corner(axle)
        for name, qc_name in zip(names, ("sprung_accel", "travel", "tyre_force"), strict=True):
            ref = np.asarray(so.frequency_response(qc, F_HZ, qc_name))
            h = half_car_response(hc, F_HZ, name, speed)
            expect = ref if axle == "front" else ref * delay
            assert np.max(np.abs(h - expect) / np.abs(ref)) < 1e-12, name
            _delta, nf, nr = half_car_polynomials(hc, name)
            own, other = (nf, nr) if axle == "front" else (nr, nf)
            assert np.max(np.abs(other)) <= 1e-12 * np.max(np.abs(own))  # no coupling
    modes = half_car_modes(hc)
    for axle, label in (("front", "heave"), ("rear", "pitch")):
        assert modes[label]["natural_hz"] == pytest.approx(
            so.modes(car.corner(axle))["bounce"]["natural_hz"], rel=1e-10)


def test_wheelbase_filter_notches_of_a_symmetric_car():
    hc = HalfCar(sprung_mass=1400.0, pitch_inertia=1.1 * 1400 * 1.3 ** 2, cog_to_front_axle=1.3,
                 cog_to_rear_axle=1.3, front_unsprung_mass=40.0, rear_unsprung_mass=40.0,
                 front_spring_stiffness=30e3, rear_spring_stiffness=30e3, front_damping=3e3,
                 rear_damping=3e3, front_tyre_stiffness=2e5, rear_tyre_stiffness=2e5)
    v, L = 15.0, 2.6
    k = np.arange(6)
    heave_notch = (2 * k + 1) * v / (2 * L)
    pitch_notch = (k[1:]) * v / L
    for name, notches in (("heave_accel", heave_notch), ("pitch_accel", pitch_notch)):
        at = np.abs(half_car_response(hc, notches, name, v))
        near = np.abs(half_car_response(hc, notches + 0.25 * v / L, name, v))
        assert np.all(at <= 1e-12 * near), (name, at / near)


def test_batching_and_gradient_match_finite_differences():
    hc = half_car(so.reference_car(), pitch_inertia=2600.0, seat=Seat(80.0, 5e4, 800.0, 0.1, 0.5))
    damping = np.array([2e3, 3e3, 5e3])[:, None]
    springs = np.array([2e4, 3e4, 4e4, 5e4])[None, :]
    batch = hc.replace(front_damping=damping, rear_spring_stiffness=springs)
    g2 = half_car_gain_squared(batch, F_HZ, "seat_accel_z", 20.0)
    assert g2.shape == (3, 4, len(F_HZ)) and isinstance(g2, np.ndarray)
    one = half_car_gain_squared(hc.replace(front_damping=3e3, rear_spring_stiffness=4e4), F_HZ,
                                "seat_accel_z", 20.0)
    np.testing.assert_allclose(g2[1, 2], one, rtol=1e-13)
    per_speed = half_car_response(hc, F_HZ, "pitch_accel", np.array([10.0, 30.0]))
    assert per_speed.shape == (2, len(F_HZ))

    def total(d):
        return half_car_gain_squared(hc.replace(front_damping=d), F_HZ, "seat_accel_z",
                                     20.0).sum()

    with jax.enable_x64(True):
        grad = float(jax.grad(total)(jax.numpy.float64(3000.0)))
    h = 1e-3 * 3000.0
    fd = (float(total(3000.0 + h)) - float(total(3000.0 - h))) / (2 * h)
    assert math.isfinite(grad) and grad == pytest.approx(fd, rel=1e-6)


def test_delta_roots_are_the_eigenvalues():
    hc = half_car(so.reference_car(), pitch_inertia=2200.0, seat=Seat(90.0, 3e4, 600.0, -0.2))
    delta, _nf, _nr = half_car_polynomials(hc, "heave_accel")
    roots = np.sort_complex(np.roots(delta[::-1]))
    eig = np.sort_complex(np.linalg.eigvals(half_car_state_space(hc)[0]))
    np.testing.assert_allclose(roots, eig, rtol=1e-8)
    M, C, K = (half_car_matrices(hc)[k] for k in "MCK")
    for s in (0.7j, 3j, 2.0 + 40j):  # Delta(s) = det(M s^2 + C s + K) / det(K)
        det = np.linalg.det(M * s * s + C * s + K) / np.linalg.det(K)
        np.testing.assert_allclose(np.polynomial.polynomial.polyval(s, delta), det, rtol=1e-10)


@pytest.mark.parametrize("change, field", [
    ({"pitch_inertia": -5.0}, "pitch_inertia"),
    ({"front_damping": -1.0}, "front_damping"),
    ({"seat_mass": 80.0, "seat_position": -1.7}, "seat_position"),
    ({"seat_mass": 80.0, "seat_position": 1.2}, "seat_position"),
    ({"seat_stiffness": 4e4}, "seat_stiffness"),
    ({"seat_mass": 80.0, "seat_damping": 100.0}, "seat_damping"),
    ({"rear_tyre_stiffness": math.nan}, "rear_tyre_stiffness"),
    ({"sprung_mass": np.full(3, 1400.0), "pitch_inertia": np.full(2, 2e3)}, "broadcast"),
])
def test_bad_half_car_names_the_field(change, field):
    hc = half_car(so.reference_car())  # a = 1.07, b = 1.605
    with pytest.raises(SuspoptError, match=field):
        hc.replace(**change)


def test_bad_seat_and_outputs_name_the_field():
    car = so.reference_car()
    with pytest.raises(SuspoptError, match="seat_position"):
        half_car(car, seat=Seat(80.0, position=-2.0))  # behind the rear axle
    with pytest.raises(SuspoptError, match="seat.mass"):
        Seat(-80.0)
    with pytest.raises(SuspoptError, match="seat.damping"):
        Seat(80.0, damping=100.0)
    hc = half_car(car)
    with pytest.raises(SuspoptError, match="seat_accel_z"):
        half_car_response(hc, F_HZ, "seat_accel_z", 20.0)
    with pytest.raises(SuspoptError, match="sprung_accel"):
        half_car_gain_squared(hc, F_HZ, "sprung_accel", 20.0)
    with pytest.raises(SuspoptError, match="speed"):
        half_car_response(hc, F_HZ, "heave_accel", 0.0)
    with pytest.raises(SuspoptError, match="unknown HalfCar field 'damping'"):
        hc.replace(damping=1.0)
    with pytest.raises(SuspoptError, match="batch"):
        half_car_state_space(hc.replace(front_damping=np.ones(2) * 3e3))


@settings(max_examples=25, deadline=None)
@given(field=st.sampled_from(HalfCar.field_names()),
       value=st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.just(-1.0),
                       st.text(max_size=3), st.none()))
def test_fuzz_bad_fields_raise_suspopt_error_or_build(field, value):
    hc = half_car(so.reference_car(), seat=Seat(80.0, 4e4, 500.0, 0.0, 0.4))
    try:
        new = hc.replace(**{field: value})
    except SuspoptError as exc:
        assert "\n" not in str(exc) and "np.float64" not in str(exc)
        return
    out = half_car_gain_squared(new, F_HZ[:8], outputs_of(new)[0], 20.0)
    assert np.all(np.isfinite(out))
