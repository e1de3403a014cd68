"""The HalfCar is a LinearModel (issue 17): its second-order matrices, through the generic
modal path, give its closed forms' numbers; the closed forms stay its registered fast path."""

import numpy as np
import pytest

import suspopt as so
from suspopt.errors import SuspoptError
from suspopt.models.half_car_dynamics import HALF_CAR_DYNAMICS
from suspopt.spectra import engine, registry
from suspopt.spectra import modal as modal_path
from suspopt.spectra import polynomial as closed_form

F_HZ = np.array([0.3, 1.1, 1.7, 4.0, 11.0, 23.0])
SEATS = {"none": None,
         "rigid": so.Seat(mass=80.0, stiffness=None, damping=0.0, position=0.3, height=0.5),
         "compliant": so.Seat(mass=80.0, stiffness=50000.0, damping=900.0, position=0.3,
                              height=0.5)}


def _car(kind):
    # dynamic index != 1 and tyre damping: every coupling of the closed forms is exercised
    return so.reference_car().half_car(pitch_inertia=2500.0, seat=SEATS[kind]).replace(
        front_tyre_damping=150.0, rear_tyre_damping=90.0)


def test_half_car_is_a_linear_model_served_by_its_closed_forms():
    hc = _car("compliant")
    assert isinstance(hc, so.LinearModel)
    assert registry.entry_point(hc, "mean_square") is closed_form.mean_square
    assert registry.entry_point(hc, "frequency_response") is closed_form.frequency_response
    assert hc.wheels[0].position == pytest.approx(hc.cog_to_front_axle)
    assert hc.wheels[1].position == pytest.approx(-hc.cog_to_rear_axle)
    assert hc.exposure == {"z": ("seat_accel_z", "Wk", 1.0), "x": ("seat_accel_x", "Wd", 1.4)}
    assert _car("none").exposure == {"z": ("front_body_accel", "Wk", 1.0)}
    assert hc.coordinates == 5 and _car("rigid").coordinates == 4


@pytest.mark.parametrize("kind", ["none", "rigid", "compliant"])
def test_modal_path_equals_the_closed_forms(kind):
    hc = _car(kind)
    road = so.iso8608_road("C")
    outputs = hc.output_names
    # every output of the modal path from one call (modal.frequency_response: the matrices
    # once), the public entry point engine.frequency_response for the first and the last
    every = np.asarray(modal_path.frequency_response(hc, 2 * np.pi * F_HZ, 20.0))
    for i, o in enumerate(outputs):
        exact = so.frequency_response(hc, F_HZ, o, speed=20.0)
        modal = engine.frequency_response(hc, F_HZ, o, speed=20.0) \
            if i in (0, len(outputs) - 1) else every[i]
        np.testing.assert_allclose(modal, exact, rtol=0, atol=1e-12 * np.max(np.abs(exact)))
    exact = so.mean_square(hc, road, 20.0, outputs)
    modal = engine.mean_square(hc, road, 20.0, outputs)
    for o in outputs:
        assert modal[o] == pytest.approx(exact[o], rel=1e-8)


def test_the_same_car_through_the_user_contract():
    hc = _car("compliant")
    user = so.LinearModel(HALF_CAR_DYNAMICS["compliant"], hc.fields, hc.wheels, hc.exposure,
                          name="my half car", values=hc.values)
    road = so.iso8608_road("C")
    got = so.rms(user, road, 20.0, "seat_accel_z", weighting="Wk")
    assert got == pytest.approx(so.rms(hc, road, 20.0, "seat_accel_z", weighting="Wk"),
                                rel=1e-8)


def test_per_frequency_solve_of_the_matrices():
    """The matrices against a per-frequency solve (a test oracle, not a package path)."""
    hc = _car("rigid")
    s2 = hc.second_order()
    m, c, k = (np.asarray(x) for x in (s2.mass, s2.damping, s2.stiffness))
    kr, cr = np.asarray(s2.road_stiffness), np.asarray(s2.road_damping)
    tau = hc.wheelbase / 20.0
    for f in F_HZ:
        w = 2 * np.pi * f
        u = np.array([1.0, np.exp(-1j * w * tau)])
        q = np.linalg.solve(-w * w * m + 1j * w * c + k, (kr + 1j * w * cr) @ u)
        travel = q[2] - (q[0] + hc.cog_to_front_axle * q[1])
        exact = so.frequency_response(hc, f, "front_travel", speed=20.0)
        assert travel == pytest.approx(complex(exact), rel=1e-10)


def test_generic_path_refuses_a_geometry_batch():
    hc = _car("none").replace(cog_to_front_axle=np.array([1.0, 1.1]))
    with pytest.raises(SuspoptError, match="cog_to_front_axle"):
        hc.wheels  # noqa: B018


@pytest.mark.parametrize("kind", ["none", "rigid", "compliant"])
def test_the_two_statements_of_the_matrices_agree(kind):
    """half_car_modes' numpy matrices (state space, modes) are the LinearModel's, bit for bit."""
    from suspopt.models.half_car_modes import half_car_matrices

    hc = _car(kind)
    mats, s2 = half_car_matrices(hc), hc.second_order()
    for key, got in (("M", s2.mass), ("C", s2.damping), ("K", s2.stiffness),
                     ("F0", s2.road_stiffness), ("F1", s2.road_damping)):
        np.testing.assert_array_equal(np.asarray(got), mats[key])
