"""so.pareto_front and so.optimal_damping of a model with a registered closed form: the half
car (issue 10, its objectives and constraints by output name, any field in the box, the
wheelbase delay) through the one generic path of every LinearModel (issue 17:
optimise/design.py's ModelDesign on the ``mean_squares_kernel`` and ``default_rule``
registered for HalfCar in the spectra registry; defaults and validation from the model's
declared fields, outputs and ``optimise_defaults``).

At dynamic index 1 without a seat the half car splits into the quarter-car corners,
so its front-axle front and damping optimum are the front corner's (same rule); a car
with a seat and a dynamic index of 0.9 gives a constrained front checked against a
brute-force lattice, and its JAX Jacobian against finite differences; the same car
written as a plain LinearModel (its second-order matrices, no closed form: the modal
path) gives the same optimum."""

import numpy as np
import pytest

import suspopt as so
from suspopt.models.half_car import Seat
from suspopt.optimise.dominance import nondominated_mask
from suspopt.optimise.pareto import problem_of
from suspopt.spectra.registry import entry_point

CAR = so.reference_car()
HC = CAR.half_car()  # dynamic index 1, no seat: the two corners
ROAD = so.PowerLawRoad(10e-6, 2.5)
V = 80 / 3.6
GRID = entry_point(HC, "default_rule")(HC, V)  # the half car's default rule, for the corner
SEAT = Seat.from_frequency(80.0, 4.0, 0.25, position=0.3, height=0.6)
M, A, B = CAR.total_sprung_mass, CAR.cog_to_front_axle, CAR.cog_to_rear_axle
SEATED = CAR.half_car(pitch_inertia=0.9 * M * A * B, seat=SEAT)
SEATED_BOX = {"front_damping": (1000.0, 6000.0), "rear_damping": (1000.0, 6000.0)}
SEATED_OBJECTIVES = ("seat_accel_z", "rear_tyre_force")


@pytest.fixture(scope="module")
def split_fronts():
    half = so.pareto_front(HC, ROAD, V, n_points=5)  # defaults: the front axle's box
    quarter = so.pareto_front(CAR.corner("front"), ROAD, V, n_points=5, grid=GRID)
    return half, quarter


def _travel_limit():
    """A front_travel limit between its least and greatest value over the box (it binds)."""
    lattice = np.linspace(1000.0, 6000.0, 9)
    f, r = np.meshgrid(lattice, lattice, indexing="ij")
    batch = SEATED.replace(front_damping=f.ravel(), rear_damping=r.ravel())
    vals = so.rms(batch, ROAD, V, (*SEATED_OBJECTIVES, "front_travel"))
    travel = vals["front_travel"]
    return 0.5 * (travel.min() + travel.max()), batch, vals


@pytest.fixture(scope="module")
def seated_front():
    limit, lattice, vals = _travel_limit()
    front = so.pareto_front(SEATED, ROAD, V, bounds=SEATED_BOX, objectives=SEATED_OBJECTIVES,
                            constraints={"front_travel_rms": limit}, n_points=5)
    return front, limit, lattice, vals


# --------------------------------------------------------------------------- dynamic index 1
def test_front_of_the_split_half_car_is_the_front_corners(split_fronts):
    half, quarter = split_fronts
    assert half.success and quarter.success, (half.message, quarter.message)
    assert half.objectives == ("front_body_accel", "front_tyre_force")
    assert half.bounds == {"front_spring_stiffness": quarter.bounds["spring_stiffness"],
                           "front_damping": quarter.bounds["damping"]}
    # the same subproblems: values and exact gradients agree at every point of the front
    ph, pq = problem_of(half.spec), problem_of(quarter.spec)
    for u in ph.u_of(half.points[list(ph.fields)].to_numpy()):
        (vh, jh), (vq, jq) = ph.values_jac(u), pq.values_jac(u)
        np.testing.assert_allclose(vh, vq[pq.obj_idx], rtol=1e-12)
        np.testing.assert_allclose(jh, jq[pq.obj_idx], rtol=1e-9, atol=1e-12 * np.abs(jq).max())
    # so the same fronts, to the solver's tolerance: the grip end is a flat minimum, which
    # SLSQP's ftol of 1e-10 (and the lexicographic polish within 1e-10 of it) fixes to
    # ~1e-5 in damping and ~1e-5 in body acceleration (and the interior points with the ends)
    for h, q in (("front_body_accel_rms", "sprung_accel_rms"),
                 ("front_tyre_force_rms", "tyre_force_rms"),
                 ("front_spring_stiffness", "spring_stiffness"), ("front_damping", "damping")):
        np.testing.assert_allclose(half[h].to_numpy(), quarter[q].to_numpy(), rtol=1e-4)
    # the columns shown with the front are the model's values at the front's designs
    corner = CAR.corner("front").replace(spring_stiffness=half["front_spring_stiffness"].to_numpy(),
                                         damping=half["front_damping"].to_numpy())
    np.testing.assert_allclose(half["front_travel_rms"].to_numpy(),
                               so.rms(corner, ROAD, V, "travel", GRID), rtol=1e-9)
    rear = so.rms(CAR.corner("rear"), ROAD, V, ("sprung_accel", "travel"), GRID)
    np.testing.assert_allclose(half["rear_body_accel_rms"], rear["sprung_accel"], rtol=1e-9)
    np.testing.assert_allclose(half["rear_travel_rms"], rear["travel"], rtol=1e-9)
    assert half.points.attrs["units"]["front_damping"] == "Ns/m"
    assert half.points.attrs["units"]["front_tyre_force_rms"] == "N"
    assert not [c for c in half.points.columns if c.startswith("seat_")]  # no seat, no columns


def test_optimal_damping_of_the_split_half_car_is_the_corners():
    stiff = np.array([15e3, 30e3, 60e3])
    half = so.optimal_damping(HC.replace(front_spring_stiffness=stiff), ROAD, V)
    quarter = so.optimal_damping(CAR.corner("front").replace(spring_stiffness=stiff), ROAD, V,
                                 grid=GRID)
    assert half.success and half.objective == "front_body_accel"
    np.testing.assert_allclose(half.damping, quarter.damping, rtol=1e-9)
    np.testing.assert_allclose(half.rms, quarter.rms, rtol=1e-12)
    assert np.all(half.at_bound == quarter.at_bound)
    # exact: the derivative vanishes and neighbours are no better
    assert np.all(np.abs(half.gradient) * half.damping < 1e-7 * half.rms)
    for f in (0.999, 1.001):
        nb = so.rms(HC.replace(front_spring_stiffness=stiff, front_damping=f * half.damping),
                    ROAD, V, "front_body_accel")
        assert np.all(nb > half.rms)


# --------------------------------------------------------------------------- a coupled car
def test_constrained_front_of_a_seated_car_is_feasible_and_not_dominated(seated_front):
    front, limit, lattice, vals = seated_front
    assert front.success, front.message
    assert front.constraints == {"front_travel": limit}
    F = front.points[[f"{o}_rms" for o in SEATED_OBJECTIVES]].to_numpy()
    assert np.all(front["front_travel_rms"] <= limit * (1 + 1e-8))
    assert nondominated_mask(F).all() and len(front) == 5
    assert {"seat_accel_z_rms", "seat_accel_x_rms", "front_body_accel_rms",
            "seat_mass"} <= set(front.points.columns)
    # no feasible design of a 9 x 9 lattice of the box beats a front point in both objectives
    ok = vals["front_travel"] <= limit
    G = np.stack([vals[o][ok] for o in SEATED_OBJECTIVES], axis=-1)
    for f in F:
        assert not np.any(np.all(G < f * (1 - 1e-6), axis=1)), f
    # the front's values are the model's at its designs
    designs = SEATED.replace(front_damping=front["front_damping"].to_numpy(),
                             rear_damping=front["rear_damping"].to_numpy())
    np.testing.assert_allclose(front["seat_accel_z_rms"],
                               so.rms(designs, ROAD, V, "seat_accel_z"), rtol=1e-9)
    assert front.knee()["seat_accel_z_rms"] > 0 and 0 < front.hypervolume() < 1.21


def test_jacobian_matches_finite_differences(seated_front):
    prob = problem_of(seated_front[0].spec)
    x = np.array([2300.0, 3700.0])
    v, jac = prob.rms_jacobian(x)
    assert prob.outputs == ("seat_accel_z", "rear_tyre_force", "front_travel")
    fd = np.empty_like(jac)
    for i in range(len(x)):
        h = np.zeros_like(x)
        h[i] = 1e-4 * x[i]
        fd[:, i] = (prob.rms_values(x + h)[0] - prob.rms_values(x - h)[0]) / (2 * h[i])
    np.testing.assert_allclose(v, prob.rms_values(x)[0], rtol=1e-12)
    np.testing.assert_allclose(jac, fd, rtol=1e-6, atol=1e-9 * np.abs(jac).max())
    assert np.all(np.abs(jac) > 0)  # the seat feels both dampers (pitch couples the axles)


def test_a_constraint_no_design_meets_is_infeasible(seated_front):
    limit = seated_front[1]
    with pytest.raises(so.InfeasibleError, match="front_travel_rms <= .* cannot be met"):
        so.pareto_front(SEATED, ROAD, V, bounds=SEATED_BOX, objectives=SEATED_OBJECTIVES,
                        constraints={"front_travel_rms": 1e-3 * limit}, n_points=5)


def test_seat_damping_optimum_against_a_grid():
    res = so.optimal_damping(SEATED, ROAD, V, field="seat_damping", bounds=(50.0, 3000.0),
                             weighting="Wk")
    assert res.success and res.objective == "seat_accel_z" and res.weighting == "Wk"
    grid = np.linspace(50.0, 3000.0, 60)
    vals = so.rms(SEATED.replace(seat_damping=grid), ROAD, V, "seat_accel_z", weighting="Wk")
    assert res.at_bound == 0 and res.rms <= vals.min() * (1 + 1e-12)
    assert abs(res.damping - grid[np.argmin(vals)]) <= grid[1] - grid[0]


# --------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("kwargs, match", [
    ({"objectives": ("seat_accel_z", "front_tyre_force")}, "needs a seat"),
    ({"objectives": ("sprung_accel", "tyre_force")}, "unknown objective.*'sprung_accel'"),
    ({"objectives": ("heave_accel", "heave_accel")}, "two different outputs"),
    ({"constraints": {"seat_accel_x_rms": 1.0}}, "needs a seat"),
    ({"constraints": {"travel_rms": 0.02}}, "unknown constrained output 'travel_rms'"),
    ({"constraints": {"front_travel_rms": -1.0}}, "front_travel_rms.*> 0"),
    ({"bounds": {"damping": (1000.0, 2000.0)}}, "unknown field.*'damping'"),
    ({"bounds": {"seat_stiffness": (1e4, 2e4)}}, "does not have"),
    ({"bounds": {"front_damping": (3000.0, 2000.0)}}, "lo must be < hi"),
    ({"bounds": {"front_spring_stiffness": (1.0, 2e4)}}, "front_spring_stiffness.*physical range"),
    ({"bounds": {}}, "non-empty"),
    ({"weighting": {"front_tyre_force": "Wk"}}, "accelerations only"),
    ({"weighting": "Wq"}, "not known"),
    ({"speed": None}, "speed is None"),
    ({"speed": [10.0, 20.0]}, "one value"),
    ({"n_points": 1}, "n_points"),
])
def test_pareto_front_refuses_bad_half_car_input(kwargs, match):
    args = {"speed": V, **kwargs}
    speed = args.pop("speed")
    with pytest.raises(so.SuspoptError, match=match) as exc:
        so.pareto_front(HC, ROAD, speed, **args)
    assert "np.float64" not in str(exc.value) and "\n" not in str(exc.value)


def test_seat_bounds_must_keep_the_seat_between_the_axles():
    with pytest.raises(so.SuspoptError, match="seat_position.*between the axles"):
        so.pareto_front(SEATED, ROAD, V, bounds={"seat_position": (-0.5, 2.0)},
                        objectives=SEATED_OBJECTIVES)
    with pytest.raises(so.SuspoptError, match="one base design"):
        so.pareto_front(HC.replace(front_damping=np.array([1e3, 2e3])), ROAD, V)


@pytest.mark.parametrize("model, kwargs, match", [
    (HC, {"field": "damping"}, "'damping' is not a field of HalfCar"),
    (HC, {"field": "seat_damping"}, "needs a compliant seat"),
    (HC, {"objective": "seat_accel_z"}, "needs a seat"),
    (HC, {"objective": "tyre_force"}, "not known"),
    (HC, {"bounds": (-1.0, 2000.0)}, "front_damping: lo = -1.0 is outside"),
    (HC, {"speed": None}, "speed is None"),
    (HC, {"n_scan": 2}, "n_scan"),
    (CAR.corner("front"), {"field": "front_damping"}, "QuarterCar"),
])
def test_optimal_damping_refuses_bad_input(model, kwargs, match):
    args = {"speed": V, **kwargs}
    speed = args.pop("speed")
    with pytest.raises(so.SuspoptError, match=match):
        so.optimal_damping(model, ROAD, speed, **args)


# --------------------------------------------------------------------------- one path
def _plain(hc):
    """``hc`` as a plain LinearModel: its second-order matrices, no closed form."""
    from suspopt.models.half_car_dynamics import HALF_CAR_DYNAMICS, HALF_CAR_FIELDS, KIND_FIELDS

    fields = {k: HALF_CAR_FIELDS[k] for k in KIND_FIELDS[hc.seat_kind]}
    return so.LinearModel(HALF_CAR_DYNAMICS[hc.seat_kind], fields,
                          [so.Wheel(position=A), so.Wheel(position=-B)],
                          exposure=hc.exposure, name="plain half car",
                          values={k: hc.values[k] for k in fields})


MODAL = _plain(SEATED)


def test_the_half_car_takes_the_generic_path_on_its_registered_closed_form():
    from suspopt.optimise.front import FRONT_MODELS, ModelFront
    from suspopt.spectra.registry import has_entry_point

    assert FRONT_MODELS(HC) is ModelFront and FRONT_MODELS(MODAL) is ModelFront
    assert not has_entry_point(MODAL, "mean_squares_kernel")
    prob = problem_of(so.pareto_front(HC, ROAD, V, n_points=2).spec)
    assert prob.part.design.closed_form is entry_point(HC, "mean_squares_kernel")


def test_the_modal_path_of_the_same_car_gives_the_same_optimum():
    """Oracle: the seated car as a plain LinearModel (its matrices, no registered closed
    form): the modal form's mean squares and derivatives, on the same rule."""
    grid = entry_point(SEATED, "default_rule")(SEATED, V)
    kwargs = dict(field="seat_damping", bounds=(50.0, 3000.0), weighting="Wk", grid=grid)
    fast, modal = (so.optimal_damping(m, ROAD, V, **kwargs) for m in (SEATED, MODAL))
    assert fast.success and modal.success
    np.testing.assert_allclose(fast.x, modal.x, rtol=1e-6)
    np.testing.assert_allclose(fast.rms, modal.rms, rtol=1e-8)


def test_defaults_come_from_the_model():
    """A HalfCar's optimise_defaults: the front damper, the body over a damper's axle, the
    report's 1000-9000 Ns/m; a front's box is the study's on the front axle."""
    res = so.optimal_damping(HC, ROAD, V, field="rear_damping")
    assert res.objective == "rear_body_accel" and res.bounds == (1000.0, 9000.0)
    assert res.field == "rear_damping" and res.unit == "Ns/m"
    with pytest.raises(so.SuspoptError, match="needs a compliant seat"):
        so.pareto_front(HC, ROAD, V, bounds={"seat_damping": (100.0, 2000.0)},
                        objectives=("front_body_accel", "front_tyre_force"))
