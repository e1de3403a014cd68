"""Speed plans of any LinearModel from its exposure axes (issue 17): one plan type.

Oracles: the mean squares by a per-frequency numpy solve of the second-order equations
(independent of the plan's residue-form rule response); a scan of speed combinations;
the quarter car's own convex program; the half car's own plan path.
"""

import functools
import itertools

import jax.numpy as jnp
import numpy as np
import pytest
from models_for_tests import SEATED_FIELDS, seated_quarter_car, seated_with_x
from test_linear_model import contract_half_car, contract_quarter_car

import suspopt as so
from suspopt.errors import SuspoptError
from suspopt.metrics.iso2631 import weighting_magnitude_squared
from suspopt.models.linear import Field, LinearModel, Output, SecondOrder, Wheel
from suspopt.spectra.grid import FrequencyGrid
from suspopt.trips.linear_plan import static_loads
from suspopt.trips.plan import OptimalSpeedPlan, SpeedPlan

LIMIT = 1.15
#: The seat isolates: at every speed limit A(8) = 0.89 m/s^2; this limit binds.
SEATED_LIMIT = 0.5


#: Issue 17's contract model, q = (z_u, z_s, z_c), and its fields (tests/models_for_tests.py:
#: one definition shared with the engine's and the optimisers' tests, so one compile each)
FIELDS = SEATED_FIELDS


@functools.cache
def seated(x_gain=None):
    """The seated quarter car; with ``x_gain`` an x axis (Wd, k = 1.4) on x_gain * z_s''
    (one model per gain: immutable, and one jit cache key for its kernels)."""
    if x_gain is None:
        return LinearModel(seated_quarter_car, FIELDS, [Wheel(position=0.0)],
                           exposure={"z": ("seat_accel_z", "Wk", 1.0)})
    return LinearModel(seated_with_x(x_gain), FIELDS, [Wheel(position=0.0)],
                       exposure={"z": ("seat_accel_z", "Wk", 1.0),
                                 "x": ("seat_accel_x", "Wd", 1.4)}, name="two-axis car")


def oracle_mean_square(model, road, v, output, weighting):
    """E[y^2] by a per-frequency numpy solve on the default rule (one wheel)."""
    grid = FrequencyGrid.default()
    omega, w = np.asarray(grid.omega), np.asarray(grid.weights)
    m = model.matrices()
    M, C, K = (np.asarray(x) for x in (m.mass, m.damping, m.stiffness))
    Kr, Cr = np.asarray(m.road_stiffness), np.asarray(m.road_damping)
    o = model.output_names.index(output)
    cd, cv, ca = np.asarray(m.c_d)[o], np.asarray(m.c_v)[o], np.asarray(m.c_a)[o]
    dd, dv = np.asarray(m.d_d)[o], np.asarray(m.d_v)[o]
    h = np.empty(omega.size, complex)
    for i, om in enumerate(omega):
        s = 1j * om
        q = np.linalg.solve(M * s * s + C * s + K, (Kr + s * Cr)[:, 0])
        h[i] = (cd + s * cv + s * s * ca) @ q + dd[0] + s * dv[0]
    wsq = np.asarray(weighting_magnitude_squared(weighting, omega / (2 * np.pi)))
    return float(np.sum(w * np.asarray(road.psd(omega, v)) * wsq * np.abs(h) ** 2))


def oracle_axes(model, route, speeds_kmh, trips=None):
    """{axis: k A_axis(8)} of a plan, per-frequency oracle."""
    v = np.array([speeds_kmh[s.name] for s in route.segments]) / 3.6
    lengths = np.array([s.length for s in route.segments])
    n = route.driving_hours / (np.sum(lengths / v) / 3600.0) if trips is None else trips
    hours = n * lengths / v / 3600.0
    out = {}
    for axis, (output, weighting, k) in model.exposure.items():
        ms = [oracle_mean_square(model, s.road, vi, output, weighting)
              for s, vi in zip(route.segments, v, strict=True)]
        out[axis] = k * float(np.sqrt(np.sum(np.array(ms) * hours) / 8.0))
    return out


@pytest.fixture(scope="module")
def route():
    return so.reference_route()


@pytest.fixture(scope="module")
def plan(route):
    return so.optimise_speeds(seated(), route, exposure_limit=SEATED_LIMIT)


def test_seated_plan_at_the_directive_limit_is_every_speed_limit(route):
    plan = so.optimise_speeds(seated(), route, exposure_limit=LIMIT)
    assert plan.success and plan.certificate["global"]
    assert plan.exposure <= LIMIT
    for s in route.segments:
        assert plan.speeds_kmh[s.name] == pytest.approx(s.speed_limit * 3.6, rel=1e-9)


def test_seated_plan_is_feasible_and_reproduced(plan, route):
    model = seated()
    assert isinstance(plan, OptimalSpeedPlan) and isinstance(plan, SpeedPlan)
    assert plan.success and plan.certificate["verified"]
    assert plan.exposure <= SEATED_LIMIT * (1 + 1e-6)
    assert plan.binding_axis == "z" and set(plan.exposure_axes) == {"z"}
    assert plan.exposure == pytest.approx(SEATED_LIMIT, rel=1e-6)   # the limit binds
    again = so.evaluate_speeds(model, route, speeds_kmh=plan.speeds_kmh)
    assert again.exposure == pytest.approx(plan.exposure, rel=1e-12)
    assert again.trips_per_day == pytest.approx(plan.trips_per_day, rel=1e-12)
    # and the per-frequency solve gives the same A(8)
    assert oracle_axes(model, route, plan.speeds_kmh)["z"] == pytest.approx(plan.exposure,
                                                                            rel=1e-9)


def test_seated_certificate_is_honest_against_a_scan(plan, route):
    """No scanned feasible plan beats the plan or the certificate's bound."""
    model = seated()
    lengths = np.array([s.length for s in route.segments])
    grids = [np.linspace(3.6, s.speed_limit * 3.6, 14) for s in route.segments]
    ms = np.array([[oracle_mean_square(model, s.road, v / 3.6, "seat_accel_z", "Wk")
                    for v in g] for s, g in zip(route.segments, grids, strict=True)])
    best = 0.0
    for idx in itertools.product(*(range(g.size) for g in grids)):
        v = np.array([grids[i][j] for i, j in enumerate(idx)]) / 3.6
        a2 = np.array([ms[i][j] for i, j in enumerate(idx)])
        t = lengths / v / 3600.0
        trips = route.driving_hours / t.sum()
        if np.sqrt(np.sum(a2 * trips * t) / 8.0) <= SEATED_LIMIT:
            best = max(best, trips)
    assert best > 0
    cert = plan.certificate
    assert plan.trips_per_day >= best * (1 - 1e-9)
    assert cert["trips_per_day_upper_bound"] >= plan.trips_per_day * (1 - 1e-12)
    assert cert["lower_bound_trip_hours"] <= plan.trip_hours * (1 + 1e-12)
    assert cert["global"] == (cert["relative_gap"] <= 1e-6)


def test_contract_quarter_car_gives_the_quarter_cars_trips(route):
    qc = so.reference_car().corner("front")
    ref = so.optimise_speeds(qc, route, exposure_limit=LIMIT)
    mine = so.optimise_speeds(contract_quarter_car(qc), route, exposure_limit=LIMIT)
    assert mine.success and mine.certificate["global"]
    assert mine.trips_per_day == pytest.approx(ref.trips_per_day, rel=1e-6)
    for n in route.names:   # tyre-force ratio from the static load under gravity
        assert mine.segment_tyre_force_ratio[n] == pytest.approx(
            ref.segment_tyre_force_ratio[n], rel=1e-6)
    assert float(static_loads(contract_quarter_car(qc), ["tyre_force"])[0]) == \
        pytest.approx(float(qc.static_wheel_load), rel=1e-12)


@pytest.mark.parametrize("x_gain, binding", [(0.2, "z"), (3.0, "x")])
def test_two_axis_exposure_and_binding_axis(route, x_gain, binding):
    model = seated(x_gain)
    speeds = {"smooth": 90.0, "rough": 40.0, "very_rough": 20.0}
    plan = so.evaluate_speeds(model, route, speeds_kmh=speeds)
    want = oracle_axes(model, route, speeds)
    assert plan.binding_axis == binding == max(want, key=want.get)
    for axis in ("z", "x"):
        assert plan.exposure_axes[axis] == pytest.approx(want[axis], rel=1e-9)
    assert plan.exposure == pytest.approx(max(want.values()), rel=1e-9)
    d = plan.to_dict()
    assert d["binding_axis"] == binding and d["model"] == "two-axis car"


def test_two_axis_plan_binds_on_x(route):
    plan = so.optimise_speeds(seated(3.0), route, exposure_limit=LIMIT)
    assert plan.success and plan.binding_axis == "x"
    assert plan.exposure_axes["x"] == pytest.approx(LIMIT, rel=1e-6)
    assert plan.exposure_axes["z"] < LIMIT
    assert "binding axis x" in plan.message
    assert {"multiplier_exposure_z", "multiplier_exposure_x"} <= set(plan.certificate)
    want = oracle_axes(seated(3.0), route, plan.speeds_kmh)
    assert want["x"] <= LIMIT * (1 + 1e-6)


def test_limits_need_their_outputs(route):
    no_tyre = LinearModel(
        lambda p: SecondOrder(**{k: v for k, v in vars(seated_quarter_car(p)).items()
                                 if k != "outputs"},
                              outputs={"seat_accel_z": Output("m/s^2",
                                                              acceleration=[0.0, 0.0, 1.0])}),
        FIELDS, [Wheel(0.0)], exposure={"z": ("seat_accel_z", "Wk", 1.0)})
    with pytest.raises(SuspoptError, match="tyre_force_ratio_limit.*tyre force"):
        so.optimise_speeds(no_tyre, route, tyre_force_ratio_limit=0.3)
    with pytest.raises(SuspoptError, match="travel_rms_limit.*travel"):
        so.optimise_speeds(no_tyre, route, travel_rms_limit=0.02)
    plain = LinearModel(seated_quarter_car, FIELDS, [Wheel(0.0)])
    with pytest.raises(SuspoptError, match="no exposure axes"):
        so.evaluate_speeds(plain, route, speeds_kmh=[50.0, 50.0, 10.0])
    with pytest.raises(SuspoptError, match="one design"):
        so.optimise_speeds(seated().replace(damping=np.array([1000.0, 2000.0])), route)
    with pytest.raises(SuspoptError, match="grid"):
        so.optimise_speeds(seated(), route, grid=FrequencyGrid.default())


def test_travel_and_vdv_limits_hold(plan, route):
    vdv = 0.9 * plan.vdv_estimate       # below the A(8)-only plan's eVDV: it binds
    both = so.optimise_speeds(seated(), route, exposure_limit=SEATED_LIMIT,
                              travel_rms_limit=0.012, vdv_limit=vdv)
    assert both.success and both.trips_per_day < plan.trips_per_day
    assert max(both.segment_travel_rms.values()) <= 0.012 * (1 + 1e-6)
    assert both.exposure <= SEATED_LIMIT * (1 + 1e-6)
    assert both.vdv_estimate <= vdv * (1 + 1e-6)
    assert both.vdv_estimate == pytest.approx(vdv, rel=1e-6) or \
        max(both.segment_travel_rms.values()) == pytest.approx(0.012, rel=1e-6)


def test_codesign_of_a_linear_model_never_loses_to_its_box(route):
    box = (300.0, 3000.0)
    res = so.codesign(seated(), route, bounds={"seat_damping": box},
                      exposure_limit=SEATED_LIMIT)
    assert res.success and res.plan.success and set(res.design) == {"seat_damping"}
    assert box[0] <= res.design["seat_damping"] <= box[1]
    assert res.to_dict()["model"] == "model" and res.plan.binding_axis == "z"
    assert res.trips_per_day >= res.nominal_trips_per_day * (1 - 1e-9)
    for c in (*box, 0.5 * (box[0] + box[1])):     # the scan's own designs, certified
        other = so.optimise_speeds(seated().replace(seat_damping=c), route,
                                   exposure_limit=SEATED_LIMIT)
        assert res.trips_per_day >= other.trips_per_day * (1 - 1e-6)
    with pytest.raises(SuspoptError, match="needs bounds"):
        so.codesign(seated(), route)
    with pytest.raises(SuspoptError, match="outside its range"):
        so.codesign(seated(), route, bounds={"seat_damping": (300.0, 2e5)})


def three_axle(p):
    """A rigid body in heave and pitch on three axles at x = 2, 0, -2 m (equal spacings:
    the pair terms of spacing 2 m add), q = (z_u1, z_u2, z_u3, z, theta)."""
    M, iy, mu, k, c, kt = (p["body_mass"], p["pitch_inertia"], p["axle_mass"], p["stiffness"],
                           p["damping"], p["tyre_stiffness"])
    xs = (2.0, 0.0, -2.0)
    e = [jnp.array([1.0 * (i == j) for j in range(3)] + [-1.0, -x]) for i, x in enumerate(xs)]
    t = [jnp.array([1.0 * (i == j) for j in range(3)] + [0.0, 0.0]) for i in range(3)]
    stiff = sum(k * jnp.outer(ei, ei) + kt * jnp.outer(ti, ti) for ei, ti in zip(e, t, strict=True))
    damp = sum(c * jnp.outer(ei, ei) for ei in e)
    z = 0.0 * M
    road = jnp.array([[kt, z, z], [z, kt, z], [z, z, kt], [z, z, z], [z, z, z]])
    return SecondOrder(jnp.diag(jnp.stack([mu, mu, mu, M, iy])), damp, stiff, road,
                       jnp.zeros((5, 3)),
                       {"cab_accel": Output("m/s^2", acceleration=[0, 0, 0, 1.0, 2.5]),
                        "front_travel": Output("m", displacement=e[0])})


def test_three_wheels_with_equal_spacings_against_a_per_frequency_solve(route):
    from suspopt.spectra.engine import default_rule

    fields = {"body_mass": Field(8000.0, "kg"), "pitch_inertia": Field(3e4, "kg m^2"),
              "axle_mass": Field(400.0, "kg"), "stiffness": Field(2e5, "N/m"),
              "damping": Field(1.2e4, "N s/m"), "tyre_stiffness": Field(1.5e6, "N/m")}
    model = LinearModel(three_axle, fields, [Wheel(2.0), Wheel(0.0), Wheel(-2.0)],
                        exposure={"z": ("cab_accel", "Wk", 1.0)}, name="truck")
    speeds = {"smooth": 80.0, "rough": 45.0, "very_rough": 25.0}
    plan = so.evaluate_speeds(model, route, speeds_kmh=speeds)
    m = model.matrices()
    M, C, K, Kr = (np.asarray(x) for x in (m.mass, m.damping, m.stiffness, m.road_stiffness))
    d = np.array([0.0, 2.0, 4.0])
    for s in route.segments:
        v = speeds[s.name] / 3.6
        grid = default_rule(model, min(1.0, v))
        omega, w = np.asarray(grid.omega), np.asarray(grid.weights)
        z = K[None] - omega[:, None, None] ** 2 * M[None] + 1j * omega[:, None, None] * C[None]
        f = np.exp(-1j * omega[:, None] * d[None, :] / v) @ Kr.T          # (N, n)
        q = np.linalg.solve(z, f[..., None])[..., 0]                       # a solve per node
        y = -omega ** 2 * (q[:, 3] + 2.5 * q[:, 4])
        wsq = np.asarray(weighting_magnitude_squared("Wk", omega / (2 * np.pi)))
        total = float(np.sum(w * np.asarray(s.road.psd(omega, v)) * wsq * np.abs(y) ** 2))
        assert plan.segment_axis_rms["z"][s.name] == pytest.approx(np.sqrt(total), rel=1e-9)
    assert plan.segment_tyre_force_ratio is None and plan.binding_axis == "z"


def test_two_track_model_without_a_separation_needs_a_number_coherence(route):
    """A two-track model that states no track separation: the isotropic coherence is
    refused naming the separation (a number coherence plans: tests/test_full_car_plan.py)."""
    fields = {"body_mass": Field(8000.0, "kg"), "pitch_inertia": Field(3e4, "kg m^2"),
              "axle_mass": Field(400.0, "kg"), "stiffness": Field(2e5, "N/m"),
              "damping": Field(1.2e4, "N s/m"), "tyre_stiffness": Field(1.5e6, "N/m")}
    model = LinearModel(three_axle, fields,
                        [Wheel(2.0, "left"), Wheel(0.0, "right"), Wheel(-2.0, "left")],
                        exposure={"z": ("cab_accel", "Wk", 1.0)}, name="truck")
    with pytest.raises(SuspoptError, match="separation of the tracks"):
        so.evaluate_speeds(model, route, speeds_kmh=[80.0, 45.0, 25.0])


def test_whole_trips_of_a_linear_model(plan, route):
    whole = so.optimise_speeds(seated(), route, exposure_limit=SEATED_LIMIT, whole_trips=True)
    assert whole.success and whole.whole_trips
    assert whole.trips_per_day == int(plan.trips_per_day)          # 1.96 fractional -> 1
    assert whole.exposure <= SEATED_LIMIT * (1 + 1e-6)
    assert whole.trips_per_day * whole.trip_hours <= route.driving_hours * (1 + 1e-12)


def test_contract_half_car_plans_as_the_half_car(route):
    """Two wheels, two axes: the generic plan is the half car's own (to 1e-9)."""
    hc = so.reference_car().half_car(pitch_inertia=2500.0, seat=so.Seat(
        mass=80.0, stiffness=50000.0, damping=1000.0, position=0.3, height=0.6))
    ref = so.optimise_speeds(hc, route, exposure_limit=SEATED_LIMIT)
    mine = so.optimise_speeds(contract_half_car(hc), route, exposure_limit=SEATED_LIMIT)
    assert mine.success and mine.certificate["global"] and ref.certificate["global"]
    assert mine.trips_per_day == pytest.approx(ref.trips_per_day, rel=1e-9)
    assert mine.binding_axis == ref.binding_axis
    for axis in ("z", "x"):
        assert mine.exposure_axes[axis] == pytest.approx(ref.exposure_axes[axis], rel=1e-8)
    assert mine.certificate["default_rule_relative_difference"] < 1e-8
    for n in route.names:   # per wheel: the contract's tyre forces and travels per wheel
        assert mine.segment_travel_rms[n] == pytest.approx(ref.segment_travel_rms[n],
                                                           rel=1e-7)
        assert mine.segment_tyre_force_ratio[n] == pytest.approx(
            ref.segment_tyre_force_ratio[n], rel=1e-7)
