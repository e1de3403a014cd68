"""One engine for any linear model (issue 17): so.rms & co. on QuarterCar, HalfCar, LinearModel.

Oracles: a per-frequency numpy solve of the equations of motion (independent code),
python-control's frequency response of the state space, the closed-form models' fast
paths (the quarter car and the half car written through the contract), and a fine
Gauss-Legendre rule for the default rule's accuracy.
"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from models_for_tests import SEATED_FIELDS, seated_model, seated_quarter_car
from test_linear_model import contract_half_car, contract_quarter_car

import suspopt as so
from suspopt.errors import SuspoptError, SuspoptWarning
from suspopt.metrics.iso2631 import weighting_magnitude_squared
from suspopt.spectra import engine, modal
from suspopt.spectra.poles import modes_of_poles

#: Issue 17's user model, q = (z_u, z_s, z_c) (shared: tests/models_for_tests.py)
FIELDS = SEATED_FIELDS


ROAD = so.PowerLawRoad(severity=10e-6, waviness=2.5)
V = 80 / 3.6
SEAT_DAMPING = np.linspace(300.0, 3000.0, 10)


@pytest.fixture(scope="module")
def model():
    return seated_model()


def _solve_h(model, omega, output):
    """H (designs, N) of ``output`` by a linear solve per frequency and design (numpy)."""
    names = model.output_names
    out = []
    for j in range(int(np.prod(model.shape))):
        p = {k: float(np.broadcast_to(v, model.shape).ravel()[j]) for k, v in model.values.items()}
        so2 = model.second_order(p)
        m, c, k = (np.asarray(x, float) for x in (so2.mass, so2.damping, so2.stiffness))
        kr, cr = np.asarray(so2.road_stiffness, float), np.asarray(so2.road_damping, float)
        o = so2.outputs[names[names.index(output)]]
        rows = [np.zeros(3) if r is None else np.asarray(r, float)
                for r in (o.displacement, o.velocity, o.acceleration)]
        dd = np.zeros(1) if o.road_displacement is None else np.asarray(o.road_displacement)
        h = []
        for om in omega:
            s = 1j * om
            q = np.linalg.solve(m * s * s + c * s + k, kr + s * cr)[:, 0]
            h.append((rows[0] + s * rows[1] + s * s * rows[2]) @ q + dd[0])
        out.append(h)
    return np.array(out)


def _oracle_ms(model, output, grid, weighting=None):
    """E[y^2] on ``grid`` from the per-frequency solve (the oracle)."""
    h = _solve_h(model, grid.omega, output)
    g = np.abs(h) ** 2 * np.asarray(ROAD.psd(grid.omega, V)) * grid.weights
    if weighting is not None:
        g = g * np.asarray(weighting_magnitude_squared(weighting, grid.freq_hz))
    return g.sum(axis=-1)


def test_user_model_rms_equals_solve_oracle(model):
    batch = model.replace(seat_damping=SEAT_DAMPING)
    # the rule so.rms takes: sized by the engine's exact poles of the batch (its padded
    # kernel: the compile so.rms makes anyway, and its numbers)
    grid = engine.default_rule(batch, V, modes=modes_of_poles(engine.exact_poles(batch)[0]))
    got = so.rms(batch, ROAD, V, "seat_accel_z", weighting="Wk")
    ref = np.sqrt(_oracle_ms(batch, "seat_accel_z", grid, "Wk"))
    np.testing.assert_allclose(got, ref, rtol=1e-10)
    ms = so.mean_square(batch, ROAD, V, ("tyre_force", "travel"))
    np.testing.assert_allclose(ms["tyre_force"], _oracle_ms(batch, "tyre_force", grid), rtol=1e-10)
    np.testing.assert_allclose(ms["travel"], _oracle_ms(batch, "travel", grid), rtol=1e-10)


def test_user_model_psd_and_response_equal_oracles(model):
    import control

    f = np.geomspace(0.2, 40.0, 37)
    batch = model.replace(seat_damping=SEAT_DAMPING[:3])
    h = so.frequency_response(batch, f, "seat_accel_z")
    np.testing.assert_allclose(h, _solve_h(batch, 2 * np.pi * f, "seat_accel_z"), rtol=1e-10)
    psd = so.response_psd(batch, ROAD, V, "seat_accel_z", f, weighting="Wk")
    ref = np.abs(h) ** 2 * np.asarray(ROAD.psd(2 * np.pi * f, V)) \
        * np.asarray(weighting_magnitude_squared("Wk", f))
    np.testing.assert_allclose(psd, ref, rtol=1e-12)
    a, b, c, d = so.state_space(model, "seat_accel_z")
    ctl = control.ss(a, b, c, d).frequency_response(2 * np.pi * f).complex
    np.testing.assert_allclose(so.frequency_response(model, f, "seat_accel_z"),
                               np.ravel(ctl), rtol=1e-9)


def test_quarter_car_through_the_contract_equals_quarter_car(front):
    batch = front.replace(damping=np.array([800.0, 2000.0, 6000.0]))
    contract = contract_quarter_car(batch)
    for name in ("sprung_accel", "travel", "tyre_force"):
        w = "Wk" if name == "sprung_accel" else None
        np.testing.assert_allclose(so.rms(contract, ROAD, V, name, weighting=w),
                                   so.rms(batch, ROAD, V, name, weighting=w), rtol=1e-9)
    np.testing.assert_allclose(so.frequency_response(contract, [1.0, 10.0], "travel"),
                               so.frequency_response(batch, [1.0, 10.0], "travel"), rtol=1e-10)


def test_half_car_through_the_contract_equals_half_car(car):
    seat = so.Seat(mass=80.0, stiffness=50000.0, damping=1000.0, position=0.3, height=0.6)
    hc = car.half_car(pitch_inertia=2500.0, seat=seat)
    contract = contract_half_car(hc)
    for v in (4.0, V):
        names = ("heave_accel", "seat_accel_z", "seat_accel_x", "front_tyre_force")
        got = so.rms(contract, ROAD, v, names, weighting="Wk")
        ref = so.rms(hc, ROAD, v, names, weighting="Wk")
        for k in names:
            assert got[k] == pytest.approx(ref[k], rel=1e-8), (v, k)
    got, ref = so.seat_exposure(contract, ROAD, V), so.seat_exposure(hc, ROAD, V)
    assert got.a_wz == pytest.approx(ref.a_wz, rel=1e-8)
    assert got.a_wx == pytest.approx(ref.a_wx, rel=1e-8)
    assert got.value == pytest.approx(ref.value, rel=1e-8) and got.binding == ref.binding


def test_default_rule_accuracy_against_a_fine_rule(model):
    """The default rule (and its refinement at sharp poles) = a 16 000-node rule to 1e-9."""
    fine = so.FrequencyGrid.gauss_log(0.1, 50.0, 1000, 16)
    batch = model.replace(seat_damping=np.array([20.0, 300.0, 3000.0]),
                          damping=np.array([200.0, 1500.0, 9000.0]))
    names, w = ("seat_accel_z", "tyre_force", "travel"), {"seat_accel_z": "Wk"}
    got = so.mean_square(batch, ROAD, V, names, weighting=w)     # all three in one kernel
    ref = so.mean_square(batch, ROAD, V, names, grid=fine, weighting=w)
    for name in names:
        np.testing.assert_allclose(got[name], ref[name], rtol=1e-9)


def _check_padded_kernel(model):
    g = so.FrequencyGrid.gauss_log(0.1, 50.0, 20, 16)
    omega, w = jnp.asarray(g.omega), jnp.asarray(g.weights)
    v = np.array([V, 2 * V])
    q = engine.column_psd(ROAD, v, omega, w, (None, "Wk"))
    tau = jnp.zeros((2, 1))

    def batch(n):
        return model.replace(seat_damping=np.linspace(300.0, 3000.0, n),
                             damping=np.linspace(3000.0, 500.0, n))

    outs = ("travel", "seat_accel_z")
    got = engine.padded_kernel(batch(9), tau, omega, q, 1.0, outs, False, True)
    ref = modal.column_mean_squares(batch(9), tau, omega, q, 1.0, outs, False, True)
    assert np.shape(got[0]) == (9, 2, 2)
    for a, b in zip(got, ref, strict=True):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    size = modal.column_mean_squares._cache_size()
    engine.padded_kernel(batch(10), tau, omega, q, 1.0, outs, False, True)
    assert modal.column_mean_squares._cache_size() == size
    # other outputs of the same count share the compile (the names are traced indices) and
    # are the outputs asked for: reversed outputs and columns give the values reversed
    engine.padded_kernel(batch(10), tau, omega, q, 1.0, ("tyre_force", "body_accel"), False,
                         True)
    back = modal.column_mean_squares(batch(9), tau, omega, q[:, ::-1], 1.0, outs[::-1], False,
                                     True)
    assert modal.column_mean_squares._cache_size() == size
    np.testing.assert_allclose(np.asarray(back[0])[..., ::-1], np.asarray(ref[0]), rtol=1e-13)


def test_padded_batches_equal_the_unpadded_kernel_and_share_its_compile(model):
    """A batch padded to a fixed size (engine.padded_kernel: copies of the last design) gives
    every design's mean squares and exact poles of the unpadded kernel bit for bit (fails
    if a padded design leaked into the results or a design moved), and batches of 9 and 10
    designs, and any two outputs, share one compiled kernel (fails if the batch size or the
    output names reached the compile)."""
    with jax.enable_x64(True):
        _check_padded_kernel(model)
    assert [engine.padded_size(n) for n in (1, 4, 5, 9, 10, 11, 81)] == [1, 4, 5, 10, 10, 12, 96]


def test_a_models_dynamics_are_probed_once_per_dynamics_and_fields(monkeypatch):
    """Output names, units and size come from one trace of the dynamics per function and
    fields: a later mean square of the model or of a replaced copy (once it is validated),
    with the padded batch the engine builds, neither calls the dynamics nor traces them
    again (``jax.eval_shape``, spied on: fails if a copy traced them again, ~1.2 ms a call
    of an entry point, even where JAX's own trace cache spared the Python call)."""
    calls, traces = [], []
    real = jax.eval_shape

    def counted(p):
        calls.append(1)
        return seated_quarter_car(p)

    def spy(fn, *args, **kwargs):
        traces.append(fn)
        return real(fn, *args, **kwargs)

    model = so.LinearModel(counted, FIELDS, [so.Wheel()], name="counted").replace(
        damping=np.linspace(800.0, 8000.0, 7))
    first = so.mean_square(model, ROAD, V, "tyre_force")
    copy = model.replace(damping=np.linspace(800.0, 8000.0, 7))   # validated: its own call
    before = len(calls)
    monkeypatch.setattr(jax, "eval_shape", spy)
    assert np.array_equal(so.mean_square(model, ROAD, V, "tyre_force"), first)
    assert np.array_equal(so.mean_square(copy, ROAD, V, "tyre_force"), first)
    assert copy.output_names == model.output_names
    assert len(calls) == before and counted not in traces


def test_default_rule_is_sized_by_the_delays(car):
    seat = so.Seat(mass=80.0, stiffness=50000.0, damping=1000.0, position=0.3, height=0.6)
    contract = contract_half_car(car.half_car(pitch_inertia=2500.0, seat=seat))
    slow, fast = engine.default_rule(contract, 2.0), engine.default_rule(contract, 30.0)
    assert slow.size > fast.size and "tau = 1.34 s" in slow.name      # L / v = 2.675 / 2
    assert so.half_car_grid(2.0, 2.675).size == slow.size
    stiff = so.LinearModel(seated_quarter_car, FIELDS, [so.Wheel()]).replace(
        seat_damping=5000.0, seat_stiffness=30000.0)
    assert engine.default_rule(stiff, 2.0).size == so.FrequencyGrid.default().size
    light = stiff.replace(seat_damping=30.0)                 # a seat mode of zeta ~ 0.01
    assert "graded at 1 resonance" in engine.default_rule(light, 2.0).name


def test_undamped_and_outside_band(model):
    undamped = model.replace(damping=0.0, seat_damping=0.0)
    with pytest.warns(SuspoptWarning, match="infinite"):
        assert so.rms(undamped, ROAD, V, "travel") == np.inf
    soft = model.replace(spring_stiffness=100.0)
    with pytest.raises(SuspoptError, match="outside the band"):
        so.rms(soft, ROAD, V, "travel")


def test_modes_are_the_exact_poles(model):
    m = so.modes(model)
    assert len(m) == 3
    lam = np.linalg.eigvals(np.block([[np.zeros((3, 3)), np.eye(3)], [
        -np.linalg.solve(*(np.asarray(x, float) for x in (model.second_order().mass,
                                                           model.second_order().stiffness))),
        -np.linalg.solve(*(np.asarray(x, float) for x in (model.second_order().mass,
                                                           model.second_order().damping)))]]))
    lam = lam[lam.imag > 0]
    np.testing.assert_allclose(sorted(np.abs(lam) / (2 * np.pi)),
                               [m[f"mode_{k}"]["natural_hz"] for k in (1, 2, 3)], rtol=1e-10)


@pytest.mark.parametrize("kwargs, match", [
    (dict(output="seat_accel_y"), "seat_accel_y"),
    (dict(weighting="Wq"), "Wq"),
    (dict(weighting={"travel": "Wk"}), "travel"),
    (dict(weighting={"nope": "Wk"}), "nope"),
    (dict(speed=-1.0), "speed"),
    (dict(road="rough"), "road"),
])
def test_bad_input_names_it(model, kwargs, match):
    kw = dict(model=model, road=ROAD, speed=V, output="seat_accel_z")
    kw.update(kwargs)
    with pytest.raises(SuspoptError, match=match):
        so.rms(**kw)


def test_not_a_model_names_the_argument():
    with pytest.raises(SuspoptError, match="model"):
        so.rms("front", ROAD, V)


def test_sweep_rows_equal_rms_per_design(model):
    roads = {"A": ROAD, "B": so.PowerLawRoad(severity=40e-6, waviness=2.0)}
    df = so.sweep(model, road=roads, speed=[10.0, 30.0], seat_damping=[300.0, 1500.0],
                  seat_stiffness=[40e3, 60e3], output=("seat_accel_z", "travel"),
                  weighting="Wk", progress=False)
    assert df.shape == (16, 7)
    assert df.attrs["units"] == {"seat_damping": "N s/m", "seat_stiffness": "N/m", "road": "-",
                                 "speed": "m/s", "seat_accel_z_rms": "m/s^2", "travel_rms": "m",
                                 "seat_accel_z_wk_rms": "m/s^2"}
    assert list(df.seat_damping[:8]) == [300.0] * 8 and list(df.speed[:2]) == [10.0, 30.0]
    for k in (0, 5, 11, 15):
        r = df.iloc[k]
        one = model.replace(seat_damping=r.seat_damping, seat_stiffness=r.seat_stiffness)
        ref = so.rms(one, roads[r.road], r.speed, ("seat_accel_z", "travel"),
                     weighting={"seat_accel_z": "Wk"})
        assert r.seat_accel_z_wk_rms == pytest.approx(ref["seat_accel_z"], rel=1e-9)
        assert r.travel_rms == pytest.approx(ref["travel"], rel=1e-9)
        assert r.seat_accel_z_rms == pytest.approx(
            so.rms(one, roads[r.road], r.speed, "seat_accel_z"), rel=1e-9)


def test_sweep_in_blocks_equals_one_block(model):
    kw = dict(road=ROAD, speed=[15.0], damping=np.linspace(500.0, 5000.0, 11),
              output=("tyre_force",), progress=False)
    one = so.sweep(model, **kw)
    blocks = so.sweep(model, chunk_size=8, **kw)
    np.testing.assert_array_equal(one.tyre_force_rms, blocks.tyre_force_rms)


def test_sweep_of_a_two_wheel_model_equals_rms(car):
    seat = so.Seat(mass=80.0, stiffness=50000.0, damping=1000.0, position=0.3, height=0.6)
    contract = contract_half_car(car.half_car(pitch_inertia=2500.0, seat=seat))
    df = so.sweep(contract, road=ROAD, speed=[8.0, 25.0], front_damping=[800.0, 1600.0],
                  output=("heave_accel",), progress=False)
    for k in range(4):
        r = df.iloc[k]
        ref = so.rms(contract.replace(front_damping=r.front_damping), ROAD, r.speed,
                     "heave_accel")
        assert r.heave_accel_rms == pytest.approx(ref, rel=1e-9)


@pytest.mark.parametrize("kwargs, match", [
    (dict(seat_dampign=[1.0]), "seat_dampign"),
    (dict(seat_damping=[-5.0]), "seat_damping"),
    (dict(output=("nope",)), "nope"),
    (dict(weighting="Wq"), "Wq"),
])
def test_sweep_bad_input_names_it(model, kwargs, match):
    kw = dict(road=ROAD, speed=[10.0], progress=False)
    kw.update(kwargs)
    with pytest.raises(SuspoptError, match=match):
        so.sweep(model, **kw)


def test_to_control_named_and_exact_without_delay(model):
    sys = so.to_control(model, ("seat_accel_z", "travel"))
    assert sys.input_labels == ["road"] and sys.output_labels == ["seat_accel_z", "travel"]
    f = np.geomspace(0.2, 40.0, 25)
    h = sys.frequency_response(2 * np.pi * f, squeeze=False).complex
    np.testing.assert_allclose(h[1, 0], _solve_h(model, 2 * np.pi * f, "travel")[0], rtol=1e-9)


def test_to_control_delays_by_pade(car):
    seat = so.Seat(mass=80.0, stiffness=50000.0, damping=1000.0, position=0.3, height=0.6)
    contract = contract_half_car(car.half_car(pitch_inertia=2500.0, seat=seat))
    sys = so.to_control(contract, "heave_accel", speed=20.0, pade_order=10)
    f = np.geomspace(0.2, 10.0, 25)
    h = sys.frequency_response(2 * np.pi * f, squeeze=False).complex[0, 0]
    ref = so.frequency_response(contract, f, "heave_accel", 20.0)
    np.testing.assert_allclose(h, ref, rtol=1e-5)      # order 10: 1.1e-6 at 10 Hz, 7e-13 < 2 Hz
    with pytest.raises(SuspoptError, match="speed"):
        so.to_control(contract, "heave_accel")
    with pytest.raises(SuspoptError, match="pade_order"):
        so.to_control(contract, "heave_accel", speed=20.0, pade_order=0)


def test_to_control_without_python_control(model, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "control", None)     # import control -> ImportError
    with pytest.raises(SuspoptError, match="python-control"):
        so.to_control(model)


def test_simulate_through_the_contract_equals_the_closed_models(front, car):
    x, z = so.road_profile(ROAD, 60.0, 0.025, seed=3)
    a, b = so.simulate(front, x, z, 20.0), so.simulate(contract_quarter_car(front), x, z, 20.0)
    for k in ("sprung_accel", "travel", "tyre_force"):
        np.testing.assert_allclose(b[k], a[k], rtol=0, atol=1e-12 * np.abs(a[k]).max())
    seat = so.Seat(mass=80.0, stiffness=50000.0, damping=1000.0, position=0.3, height=0.6)
    hc = car.half_car(pitch_inertia=2500.0, seat=seat)
    a, b = so.simulate(hc, x, z, 20.0), so.simulate(contract_half_car(hc), x, z, 20.0)
    assert len(a) == len(b) and b.attrs["start"] == pytest.approx(a.attrs["front_start"])
    for k in ("heave_accel", "seat_accel_z", "front_tyre_force", "rear_travel"):
        np.testing.assert_allclose(b[k], a[k], rtol=0, atol=1e-12 * np.abs(a[k]).max())


def test_simulate_user_model_batch(model):
    x, z = so.road_profile(ROAD, 30.0, 0.05, seed=4)
    df = so.simulate(model.replace(seat_damping=[500.0, 2000.0]), x, z, 15.0,
                     outputs=("seat_accel_z",))
    assert list(df.columns) == ["design", "time", "seat_accel_z"] and len(df) == 2 * x.size
    with pytest.raises(SuspoptError, match="nope"):
        so.simulate(model, x, z, 15.0, outputs=("nope",))
