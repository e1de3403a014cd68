"""The LinearModel contract and its modal (residue) form against the closed-form models.

The quarter car written through the contract must give so.QuarterCar's responses and mean
squares (to 1e-9 relative), the half car so.HalfCar's (to 1e-8), and the residue form a
per-frequency linear solve of the same equations (the oracle: numpy, independent code).
"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import suspopt as so
import suspopt.metrics.iso2631
from suspopt.errors import SuspoptError
from suspopt.models.linear import Field, LinearModel, Output, SecondOrder, Wheel
from suspopt.spectra import modal


def quarter_car_dynamics(p):
    """The quarter car (report Eqs. 1-5) in q = (z_u, z_s)."""
    ms, mu = p["sprung_mass"], p["unsprung_mass"]
    k, c, kt, ct = p["spring_stiffness"], p["damping"], p["tyre_stiffness"], p["tyre_damping"]
    zero = 0.0 * ms
    return SecondOrder(
        mass=jnp.array([[mu, zero], [zero, ms]]),
        damping=jnp.array([[c + ct, -c], [-c, c]]),
        stiffness=jnp.array([[k + kt, -k], [-k, k]]),
        road_stiffness=jnp.array([[kt], [zero]]),
        road_damping=jnp.array([[ct], [zero]]),
        outputs={"sprung_accel": Output("m/s^2", acceleration=[0.0, 1.0]),
                 "travel": Output("m", displacement=[1.0, -1.0]),
                 "tyre_force": Output("N", displacement=jnp.array([-kt, zero]),
                                      velocity=jnp.array([-ct, zero]),
                                      road_displacement=jnp.array([kt]),
                                      road_velocity=jnp.array([ct])),
                 "sprung_disp": Output("m", displacement=[0.0, 1.0]),
                 "unsprung_disp": Output("m", displacement=[1.0, 0.0])})


QC_FIELDS = {"sprung_mass": Field(400.0, "kg"), "unsprung_mass": Field(45.0, "kg"),
             "spring_stiffness": Field(20000.0, "N/m"),
             "damping": Field(1500.0, "N s/m", bounds=(0.0, 1e5)),
             "tyre_stiffness": Field(230000.0, "N/m"), "tyre_damping": Field(0.0, "N s/m")}


def contract_quarter_car(qc):
    model = LinearModel(quarter_car_dynamics, QC_FIELDS, [Wheel(0.0)],
                        exposure={"z": ("sprung_accel", "Wk", 1.0)}, name="quarter car")
    return model.replace(**{k: getattr(qc, k) for k in QC_FIELDS})


def half_car_dynamics(p):
    """The half car of models.half_car in q = (z_uf, z_ur, z, theta, z_seat) (axle totals)."""
    M, Iy = p["sprung_mass"], p["pitch_inertia"]
    a, b = p["cog_to_front_axle"], p["cog_to_rear_axle"]
    muf, mur = 2 * p["front_unsprung_mass"], 2 * p["rear_unsprung_mass"]
    kf, kr = 2 * p["front_spring_stiffness"], 2 * p["rear_spring_stiffness"]
    cf, cr = 2 * p["front_damping"], 2 * p["rear_damping"]
    ktf, ktr = 2 * p["front_tyre_stiffness"], 2 * p["rear_tyre_stiffness"]
    ms, ks, cs, xs, hs = (p["seat_mass"], p["seat_stiffness"], p["seat_damping"],
                          p["seat_position"], p["seat_height"])
    # generalised displacement vectors of each spring/damper's deflection
    ef = jnp.array([1.0, 0.0, -1.0, -a, 0.0])       # z_uf - (z + a theta)
    er = jnp.array([0.0, 1.0, -1.0, b, 0.0])        # z_ur - (z - b theta)
    es = jnp.array([0.0, 0.0, 1.0, xs, -1.0])       # (z + x_s theta) - z_seat
    tf, tr = jnp.array([1.0, 0, 0, 0, 0]), jnp.array([0, 1.0, 0, 0, 0])
    stiff = kf * jnp.outer(ef, ef) + kr * jnp.outer(er, er) + ks * jnp.outer(es, es) \
        + ktf * jnp.outer(tf, tf) + ktr * jnp.outer(tr, tr)
    damp = cf * jnp.outer(ef, ef) + cr * jnp.outer(er, er) + cs * jnp.outer(es, es)
    mass = jnp.diag(jnp.stack([muf, mur, M, Iy, ms]))
    z = 0.0 * M
    road_k = jnp.array([[ktf, z], [z, ktr], [z, z], [z, z], [z, z]])
    out = {"heave_accel": Output("m/s^2", acceleration=[0, 0, 1.0, 0, 0]),
           "pitch_accel": Output("rad/s^2", acceleration=[0, 0, 0, 1.0, 0]),
           "front_travel": Output("m", displacement=ef),
           "rear_travel": Output("m", displacement=er),
           "front_tyre_force": Output("N", displacement=-0.5 * ktf * tf,
                                      road_displacement=jnp.array([0.5 * ktf, z])),
           "rear_tyre_force": Output("N", displacement=-0.5 * ktr * tr,
                                     road_displacement=jnp.array([z, 0.5 * ktr])),
           "seat_accel_z": Output("m/s^2", acceleration=[0, 0, 0, 0, 1.0]),
           "seat_accel_x": Output("m/s^2", acceleration=jnp.array([0, 0, 0, hs, 0]))}
    return SecondOrder(mass, damp, stiff, road_k, jnp.zeros((5, 2)), out)


def contract_half_car(hc):
    fields = {k: Field(float(np.ravel(getattr(hc, k))[0]), "-", bounds=(-1e12, 1e12))
              for k in ("sprung_mass", "pitch_inertia", "cog_to_front_axle", "cog_to_rear_axle",
                        "front_unsprung_mass", "rear_unsprung_mass", "front_spring_stiffness",
                        "rear_spring_stiffness", "front_damping", "rear_damping",
                        "front_tyre_stiffness", "rear_tyre_stiffness", "seat_mass",
                        "seat_stiffness", "seat_damping", "seat_position", "seat_height")}
    wheels = [Wheel(float(hc.cog_to_front_axle)), Wheel(-float(hc.cog_to_rear_axle))]
    return LinearModel(half_car_dynamics, fields, wheels,
                       exposure={"z": ("seat_accel_z", "Wk", 1.0),
                                 "x": ("seat_accel_x", "Wd", 1.4)}, name="half car")


@pytest.fixture(scope="module")
def qc():
    return so.reference_car().corner("front")


@pytest.fixture(scope="module")
def hc():
    car = so.reference_car()
    seat = so.Seat(mass=80.0, stiffness=50000.0, damping=1000.0, position=0.3, height=0.6)
    return car.half_car(pitch_inertia=2500.0, seat=seat)


def test_quarter_car_response_matches_closed_form(qc):
    batch = qc.replace(damping=np.array([500.0, 1500.0, 6000.0]), tyre_damping=100.0)
    model = contract_quarter_car(batch)
    f = np.geomspace(0.1, 50.0, 200)
    h = np.asarray(modal.frequency_response(model, 2 * np.pi * f))
    for o, name in enumerate(model.output_names):
        ref = np.asarray(so.frequency_response(batch, f, name))
        np.testing.assert_allclose(h[:, o, 0, :], ref, rtol=1e-10, atol=0)


def test_quarter_car_mean_squares_match_fast_path(qc):
    """The same rule, the same road: the contract's quarter car = so.QuarterCar to 1e-9."""
    batch = qc.replace(damping=np.linspace(800.0, 8000.0, 7))
    road = so.PowerLawRoad(severity=10e-6, waviness=2.5)
    grid = so.FrequencyGrid.default()
    model = contract_quarter_car(batch)
    wk = suspopt.metrics.iso2631.weighting_magnitude_squared("Wk", grid.omega / (2 * np.pi))
    weight = {"sprung_accel": wk}
    got = modal.mean_squares(model, road, 22.0, grid.omega, grid.weights, weight_squared=weight)
    for name in ("sprung_accel", "travel", "tyre_force"):
        ref = so.mean_square(batch, road, 22.0, name, grid=grid,
                             weighting="Wk" if name == "sprung_accel" else None)
        np.testing.assert_allclose(np.asarray(got[name]), ref, rtol=1e-9)


def test_half_car_matches_closed_form(hc):
    """The half car through the contract = so.HalfCar (responses with the delay, 1e-8)."""
    model = contract_half_car(hc)
    f = np.geomspace(0.2, 40.0, 150)
    v = 20.0
    h = np.asarray(modal.frequency_response(model, 2 * np.pi * f, speed=v))
    for o, name in enumerate(model.output_names):
        ref = np.asarray(so.frequency_response(hc, f, name, speed=v))
        np.testing.assert_allclose(h[o], ref, rtol=1e-8, atol=1e-12 * np.abs(ref).max())


def test_half_car_mean_squares_match(hc):
    model = contract_half_car(hc)
    road = so.PowerLawRoad(severity=10e-6, waviness=2.5)
    v = 80 / 3.6
    grid = so.half_car_grid(v, hc.cog_to_front_axle + hc.cog_to_rear_axle)
    got = modal.mean_squares(model, road, v, grid.omega, grid.weights)
    for name in ("heave_accel", "pitch_accel", "front_tyre_force", "rear_travel", "seat_accel_z"):
        ref = so.mean_square(hc, road, v, name, grid=grid)
        np.testing.assert_allclose(float(got[name]), float(ref), rtol=1e-8)


def _solve_oracle(so2, omega):
    """H (O, W, N) by a linear solve per frequency (numpy): the independent oracle."""
    m, c, k = (np.asarray(x, float) for x in (so2.mass, so2.damping, so2.stiffness))
    kr, cr = np.asarray(so2.road_stiffness, float), np.asarray(so2.road_damping, float)
    n, w = kr.shape
    out = []
    for o in so2.outputs.values():
        with jax.enable_x64(True):
            cd, cv, ca, dd, dv = (np.asarray(r, float) for r in o.rows(n, w))
        hs = []
        for om in omega:
            s = 1j * om
            q = np.linalg.solve(m * s * s + c * s + k, kr + s * cr)
            hs.append((cd + s * cv + s * s * ca) @ q + dd + s * dv)
        out.append(np.stack(hs, axis=-1))
    return np.stack(out)


@settings(max_examples=10, deadline=None)
@given(c=st.floats(0.0, 2e4), ct=st.floats(0.0, 2e3), k=st.floats(5e3, 2e5),
       ms=st.floats(100.0, 800.0), mu=st.floats(20.0, 80.0))
def test_residue_form_equals_solve(c, ct, k, ms, mu):
    """Any admissible quarter car: the residue form = a solve per frequency (1e-9)."""
    model = LinearModel(quarter_car_dynamics, QC_FIELDS, [Wheel(0.0)]).replace(
        sprung_mass=ms, unsprung_mass=mu, spring_stiffness=k, damping=c, tyre_damping=ct)
    omega = 2 * np.pi * np.geomspace(0.05, 200.0, 60)
    h = np.asarray(modal.frequency_response(model, omega))
    ref = _solve_oracle(model.second_order(), omega)
    scale = np.abs(ref).max(axis=-1, keepdims=True)
    np.testing.assert_allclose(h, ref, rtol=1e-9, atol=1e-12 * scale.max())


def test_poles_are_the_modes(qc):
    """The exact poles are so.modes' (natural frequency |lambda|, damping ratio -Re/|lambda|)."""
    lam = modal.poles(contract_quarter_car(qc))
    lam = lam[lam.imag > 0]                         # one of each conjugate pair
    lam = lam[np.argsort(np.abs(lam))]
    ref = so.modes(qc)
    np.testing.assert_allclose(np.abs(lam) / (2 * np.pi),
                               [ref["bounce"]["natural_hz"], ref["hop"]["natural_hz"]], rtol=1e-10)
    np.testing.assert_allclose(-lam.real / np.abs(lam),
                               [ref["bounce"]["damping_ratio"], ref["hop"]["damping_ratio"]],
                               rtol=1e-10)


def test_two_tracks_sum_of_squares():
    """Coherence 1: both tracks identical (one track's result); 0: the two add in power."""
    def two_wheels(p):
        m, k = p["m"], p["k"]
        z = 0.0 * m
        return SecondOrder(jnp.diag(jnp.stack([m, m])), jnp.array([[p["c"], z], [z, p["c"]]]),
                           jnp.array([[k, z], [z, k]]), jnp.array([[k, z], [z, k]]),
                           jnp.zeros((2, 2)),
                           {"sum": Output("m", displacement=[1.0, 1.0]),
                            "left": Output("m", displacement=[1.0, 0.0])})
    fields = {"m": Field(100.0, "kg"), "k": Field(1e4, "N/m"), "c": Field(300.0, "N s/m")}
    model = LinearModel(two_wheels, fields, [Wheel(0.0, "left"), Wheel(0.0, "right")])
    road = so.PowerLawRoad(severity=1e-6, waviness=2.0)
    grid = so.FrequencyGrid.default()
    one = modal.mean_squares(model, road, 10.0, grid.omega, grid.weights, coherence=1.0)
    none = modal.mean_squares(model, road, 10.0, grid.omega, grid.weights, coherence=0.0)
    np.testing.assert_allclose(float(one["sum"]), 4 * float(one["left"]), rtol=1e-12)
    np.testing.assert_allclose(float(none["sum"]), 2 * float(none["left"]), rtol=1e-12)
    np.testing.assert_allclose(float(one["left"]), float(none["left"]), rtol=1e-12)


@pytest.mark.parametrize("bad, match", [
    (lambda p: SecondOrder(jnp.eye(2), jnp.array([[1.0, 2.0], [0.0, 1.0]]), jnp.eye(2),
                           jnp.ones((2, 1)), jnp.zeros((2, 1)), {}), "not symmetric"),
    (lambda p: SecondOrder(jnp.diag(jnp.array([1.0, 0.0])), jnp.eye(2), jnp.eye(2),
                           jnp.ones((2, 1)), jnp.zeros((2, 1)), {}), "positive definite"),
    (lambda p: SecondOrder(jnp.eye(2), jnp.eye(2), jnp.eye(2), jnp.ones((2, 2)),
                           jnp.zeros((2, 1)), {}), "road_stiffness"),
    (lambda p: SecondOrder(jnp.eye(2), jnp.eye(2), jnp.eye(2), jnp.ones((2, 1)),
                           jnp.zeros((2, 1)), {"y": Output("m", displacement=[1.0])}),
     "length 2"),
    (lambda p: SecondOrder(jnp.eye(2), jnp.eye(3), jnp.eye(2), jnp.ones((2, 1)),
                           jnp.zeros((2, 1)), {}), "square"),
])
def test_bad_models_one_line(bad, match):
    with pytest.raises(SuspoptError, match=match):
        LinearModel(bad, {"x": Field(1.0, "m")}, [Wheel()])


def test_bad_fields_and_exposure():
    with pytest.raises(SuspoptError, match="damping"):
        contract_quarter_car(so.reference_car().corner("front")).replace(damping=-1.0)
    with pytest.raises(SuspoptError, match="range"):
        LinearModel(quarter_car_dynamics, QC_FIELDS, [Wheel()]).replace(damping=2e5)
    with pytest.raises(SuspoptError, match="does not have"):
        LinearModel(quarter_car_dynamics, QC_FIELDS, [Wheel()],
                    exposure={"z": ("seat_accel_z", "Wk", 1.0)})
    with pytest.raises(SuspoptError, match="weighting"):
        LinearModel(quarter_car_dynamics, QC_FIELDS, [Wheel()],
                    exposure={"z": ("sprung_accel", "Wq", 1.0)})
    with pytest.raises(SuspoptError, match="no field"):
        LinearModel(quarter_car_dynamics, QC_FIELDS, [Wheel()]).replace(dampign=1.0)


def test_values_are_copied():
    """A later write into the caller's array cannot change the model (issue 16 §3.7)."""
    d = np.array([1000.0, 2000.0])
    model = LinearModel(quarter_car_dynamics, QC_FIELDS, [Wheel()]).replace(damping=d)
    d[0] = np.nan
    assert np.all(np.isfinite(model.damping))
    with pytest.raises(ValueError):
        model.damping[0] = 1.0


def test_state_space_against_python_control(hc):
    """python-control (the oracle) on the generic state space = the residue form."""
    import control

    model = contract_half_car(hc)
    names = ("heave_accel", "front_tyre_force", "seat_accel_z", "rear_travel")
    a, b, c, d = modal.state_space(model, names)
    f = np.geomspace(0.2, 40.0, 80)
    ref = control.ss(a, b, c, d).frequency_response(2 * np.pi * f).complex  # (O, W, N)
    h = np.asarray(modal.frequency_response(model, 2 * np.pi * f))
    idx = [model.output_names.index(k) for k in names]
    np.testing.assert_allclose(h[idx], ref, rtol=1e-8, atol=1e-12 * np.abs(ref).max())


def test_improper_output_refused():
    """An acceleration of a mass tied to the road by a damper has no state-space form."""
    def dyn(p):
        return SecondOrder(jnp.eye(1) * 10.0, jnp.eye(1) * p["c"], jnp.eye(1) * 1e4,
                           jnp.array([[1e4]]), jnp.array([[p["c"]]]),
                           {"a": Output("m/s^2", acceleration=[1.0])})
    model = LinearModel(dyn, {"c": Field(100.0, "N s/m")}, [Wheel()])
    with pytest.raises(SuspoptError, match="velocity directly"):
        modal.state_space(model)
