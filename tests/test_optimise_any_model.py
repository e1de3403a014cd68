"""The optimisers for any LinearModel: the seated quarter car of issue 17's contract.

Oracles: dense scans of the modal mean squares (spectra.modal, on the same rule), the
quarter car's own closed-form optimiser (so.optimal_damping of so.QuarterCar) for the
quarter car written through the contract, and finite differences of the values at an
optimum.  Shapes are fixed per test group so the jitted kernels compile once.
"""

import jax.numpy as jnp
import numpy as np
import pytest
from models_for_tests import seated_model
from test_linear_model import contract_quarter_car

import suspopt as so
from suspopt.optimise.design import model_rule

V = 80 / 3.6
ROAD = so.PowerLawRoad(severity=10e-6, waviness=2.5)
WK = {"seat_accel_z": "Wk"}


#: Issue 17's contract example (shared: tests/models_for_tests.py)
MODEL = seated_model()


#: Designs per oracle evaluation (every batch padded to it: one compile for all of them).
ORACLE = 1024
#: The seat damping interval of most tests [N s/m], and its default rule (the engine's, from
#: the exact poles of the seated quarter car at 17 seat dampings across it).
SEAT_BOUNDS = (100.0, 5000.0)
RULE = model_rule(MODEL, V, None, {"seat_damping": SEAT_BOUNDS}, 17)


def modal_ms(grid=RULE, **columns):
    """Mean squares of every output of MODEL (seat Wk-weighted) at the designs given by
    columns field -> values: so.mean_square (the engine's entry point) on ``grid``."""
    n = len(next(iter(columns.values())))
    assert n <= ORACLE
    padded = {f: np.full(ORACLE, float(v)) for f, v in MODEL.values.items()}
    for f, v in columns.items():
        padded[f][:n], padded[f][n:] = v, v[-1]
    ms = so.mean_square(MODEL.replace(**padded), ROAD, V, MODEL.output_names, grid=grid,
                        weighting=WK)
    return {o: np.asarray(v)[:n] for o, v in ms.items()}


# --------------------------------------------------------------------------- optimal damping

@pytest.fixture(scope="module")
def seat_optimum():
    return so.optimal_damping(MODEL, ROAD, V, field="seat_damping", objective="seat_accel_z",
                              weighting=WK, bounds=SEAT_BOUNDS)


def test_seat_damping_optimum_beats_a_dense_scan(seat_optimum):
    res = seat_optimum
    assert res.success, res.message
    assert res.field == "seat_damping" and res.unit == "N s/m"
    scan = np.linspace(*SEAT_BOUNDS, 981)            # 5 Ns/m apart
    ms = modal_ms(seat_damping=scan)["seat_accel_z"]
    best = int(np.argmin(ms))
    assert 0 < best < len(scan) - 1                  # an interior optimum
    assert res.fun ** 2 <= ms[best] * (1 + 1e-12)    # no worse than the scan's best
    assert abs(res.x - scan[best]) <= 5.0            # and where the scan puts it
    # f'(x*) = 0: a central difference of the values (step 2e-5 relative: truncation and
    # rounding both ~1e-14 of f) vanishes
    h = 2e-5 * res.x
    f = modal_ms(seat_damping=res.x + np.array([-h, 0.0, h]))["seat_accel_z"]
    assert abs(f[2] - f[0]) / (2 * h) * res.x / f[1] < 1e-7
    np.testing.assert_allclose(res.fun ** 2, f[1], rtol=1e-13)


def test_default_bounds_are_the_fields_range(seat_optimum):
    res = so.optimal_damping(MODEL, ROAD, V, field="seat_damping", weighting=WK)
    assert res.success and res.bounds == (0.0, 1e5) and res.objective == "seat_accel_z"
    np.testing.assert_allclose(res.x, seat_optimum.x, rtol=1e-8)


@pytest.mark.parametrize("bounds, side", [((100.0, 800.0), 1), ((4000.0, 5000.0), -1)])
def test_bounds_are_respected(seat_optimum, bounds, side):
    res = so.optimal_damping(MODEL, ROAD, V, field="seat_damping", weighting=WK, bounds=bounds,
                             grid=RULE)
    assert res.success and int(res.at_bound) == side
    assert res.x == bounds[(side + 1) // 2]
    assert "on a bound" in res.message and "N s/m" in res.message


def test_batch_gives_each_designs_optimum():
    stiff = np.array([40000.0, 60000.0, 90000.0])
    res = so.optimal_damping(MODEL.replace(seat_stiffness=stiff), ROAD, V,
                             field="seat_damping", weighting=WK, bounds=SEAT_BOUNDS, grid=RULE)
    assert res.success and res.x.shape == (3,) and np.all(res.at_bound == 0)
    for k, x in zip(stiff, res.x, strict=True):
        one = so.optimal_damping(MODEL.replace(seat_stiffness=k), ROAD, V,
                                 field="seat_damping", weighting=WK, bounds=SEAT_BOUNDS,
                                 grid=RULE)
        np.testing.assert_allclose(x, one.x, rtol=1e-8)
    # the optimum moves with the seat's stiffness (critical damping grows like sqrt(k))
    assert np.all(np.diff(res.x) > 0)


@pytest.mark.parametrize("objective, weighting", [("sprung_accel", "Wk"),
                                                  ("tyre_force", None)])
def test_contract_quarter_car_has_the_quarter_cars_optimum(objective, weighting):
    qc = so.reference_car().corner("front")
    grid = so.FrequencyGrid.default()
    ref = so.optimal_damping(qc, ROAD, V, objective, weighting=weighting, grid=grid)
    model = contract_quarter_car(qc)
    got = so.optimal_damping(model, ROAD, V, field="damping", objective=objective,
                             bounds=(1000.0, 9000.0), grid=grid,
                             weighting=None if weighting is None else {objective: weighting})
    assert ref.success and got.success, (ref.message, got.message)
    # the same rule (FrequencyGrid.default), the same mean squares to ~1e-13 and the same
    # minimiser: the optima agree to its relative step xtol = 1e-9 (measured: 3e-15)
    np.testing.assert_allclose(got.x, ref.x, rtol=1e-9)
    np.testing.assert_allclose(got.fun, ref.fun, rtol=1e-12)


def _oscillators(p, n):
    """n identical, uncoupled base-excited oscillators (n > 1: every pole repeated)."""
    m, k, c = p["mass"], p["stiffness"], p["damping"]
    eye, ones = jnp.eye(n), jnp.ones((n, 1))
    first = [1.0] + [0.0] * (n - 1)
    return so.SecondOrder(mass=m * eye, damping=c * eye, stiffness=k * eye,
                          road_stiffness=k * ones, road_damping=c * ones,
                          outputs={"accel": so.Output("m/s^2", acceleration=first)})


OSCILLATOR = {"mass": so.Field(400.0, "kg"), "stiffness": so.Field(20000.0, "N/m"),
              "damping": so.Field(1500.0, "N s/m", bounds=(0.0, 1e5))}


def test_repeated_poles_fall_back_to_finite_differences():
    """Four identical oscillators (the residue form: n > transfer.MAX_COORDINATES) have every
    pole four times: JAX's eigenvector derivative is not finite there, and the central
    differences give the single oscillator's optimum.  Two (the transfer polynomials)
    have finite derivatives."""
    pair = so.LinearModel(lambda p: _oscillators(p, 2), OSCILLATOR, [so.Wheel(0.0)])
    design = so.optimise.design.ModelDesign(pair, ROAD, V, model_rule(pair, V), {})
    assert np.all(np.isfinite(design.kernel(np.array([1500.0]), np.eye(1), ("damping",),
                                            ("accel",))[1]))
    twin = so.LinearModel(lambda p: _oscillators(p, 4), OSCILLATOR, [so.Wheel(0.0)])
    single = so.LinearModel(lambda p: _oscillators(p, 1), OSCILLATOR, [so.Wheel(0.0)])
    design = so.optimise.design.ModelDesign(twin, ROAD, V, model_rule(twin, V), {})
    _, d = design.kernel(np.array([1500.0]), np.eye(1), ("damping",), ("accel",))
    assert not np.all(np.isfinite(d))                       # the case the fallback is for
    ms, jac = design.jacobian(np.array([1500.0]), ("damping",), ("accel",))
    assert np.all(np.isfinite(jac)) and jac[0, 0] != 0.0
    got, ref = (so.optimal_damping(m, ROAD, V, "accel", field="damping", bounds=(50.0, 2e4))
                for m in (twin, single))
    assert got.success and ref.success and got.at_bound == 0
    np.testing.assert_allclose(got.x, ref.x, rtol=1e-7)
    np.testing.assert_allclose(got.fun, ref.fun, rtol=1e-12)


# --------------------------------------------------------------------------- Pareto front

BOX = {"damping": (500.0, 6000.0), "seat_damping": (300.0, 3000.0)}


@pytest.fixture(scope="module")
def front():
    return so.pareto_front(MODEL, ROAD, V, objectives=("seat_accel_z", "tyre_force"),
                           bounds=BOX, weighting=WK, n_points=7)


def test_front_is_not_dominated_by_a_scan(front):
    assert front.success, front.message
    assert len(front) == 7 and front.objectives == ("seat_accel_z", "tyre_force")
    # every field and every output of the model, with units
    for f in MODEL.fields:
        assert front.points.attrs["units"][f] == MODEL.fields[f].unit
    for o in MODEL.output_names:
        assert front.points.attrs["units"][f"{o}_rms"] == MODEL.output_units[o]
    assert np.all(front["sprung_mass"] == 400.0)
    lo, hi = np.array([BOX["damping"], BOX["seat_damping"]]).T
    assert np.all(front[["damping", "seat_damping"]].to_numpy() >= lo - 1e-9)
    assert np.all(front[["damping", "seat_damping"]].to_numpy() <= hi + 1e-9)
    # a 32 x 32 scan of the box: no scan point beats a front point in both objectives
    d, s = np.meshgrid(np.linspace(*BOX["damping"], 32), np.linspace(*BOX["seat_damping"], 32))
    ms = modal_ms(front.spec.grid, damping=d.ravel(), seat_damping=s.ravel())
    scan = np.sqrt(np.stack([ms["seat_accel_z"], ms["tyre_force"]], axis=1))
    pts = front[["seat_accel_z_rms", "tyre_force_rms"]].to_numpy()
    tol = 1e-6
    for p in pts:
        assert not np.any(np.all(scan < p * (1 - tol), axis=1)), p
    # the front's values are the model's at its designs
    at = modal_ms(front.spec.grid, damping=front["damping"].to_numpy(),
                  seat_damping=front["seat_damping"].to_numpy())
    for o in MODEL.output_names:
        np.testing.assert_allclose(front[f"{o}_rms"], np.sqrt(at[o]), rtol=1e-12)
    # the ends are the single-objective optima of the scan, to the scan's resolution
    assert pts[0, 0] <= scan[:, 0].min() * (1 + 1e-12)
    assert pts[-1, 1] <= scan[:, 1].min() * (1 + 1e-12)


def test_constrained_front_meets_its_limit(front):
    travel = front["travel_rms"].to_numpy()
    limit = 0.5 * (travel.min() + travel.max())
    cons = so.pareto_front(MODEL, ROAD, V, objectives=("seat_accel_z", "tyre_force"),
                           bounds=BOX, weighting=WK, n_points=7,     # the front's 7: its
                           constraints={"travel_rms": limit})        # compiles at 7 designs
    assert cons.success, cons.message
    assert np.all(cons["travel_rms"].to_numpy() <= limit * (1 + 1e-8))
    # the limit binds somewhere: the constrained front is not the unconstrained one
    assert np.any(np.isclose(cons["travel_rms"].to_numpy(), limit, rtol=1e-6))


# --------------------------------------------------------------------------- bad input

@pytest.mark.parametrize("kwargs, match", [
    ({"field": "seat_dampng"}, "seat_dampng"),
    ({"field": None}, "field is None"),
    ({"objective": "seat_accel"}, "'seat_accel' is not an output"),
    ({"bounds": (-10.0, 500.0)}, "seat_damping: lo = -10.0 is outside"),
    ({"bounds": (10.0, 2e5)}, "seat_damping: hi = 200000.0 is outside"),
    ({"bounds": (2000.0, 1000.0)}, "lo must be < hi"),
    ({"bounds": (1000.0, 1000.0)}, "lo must be < hi"),
    ({"weighting": {"seat_acc": "Wk"}}, "'seat_acc' is not an output"),
    ({"weighting": {"seat_accel_z": "Wz"}}, "'Wz' is not an ISO 2631-1"),
    ({"speed": np.array([20.0, 30.0])}, "one speed"),
])
def test_optimal_damping_refuses_bad_input(kwargs, match):
    args = {"field": "seat_damping", "speed": V, **kwargs}
    with pytest.raises(so.SuspoptError, match=match):
        so.optimal_damping(MODEL, ROAD, args.pop("speed"), **args)


def test_a_field_without_finite_range_needs_bounds():
    with pytest.raises(so.SuspoptError, match="seat_stiffness .* no finite range"):
        so.optimal_damping(MODEL, ROAD, V, field="seat_stiffness")


@pytest.mark.parametrize("kwargs, match", [
    ({"bounds": {"seat_dampng": (300.0, 3000.0)}}, "'seat_dampng' is not a field"),
    ({"bounds": {"seat_damping": (-1.0, 3000.0)}}, "seat_damping: lo = -1.0 is outside"),
    ({"bounds": {"seat_damping": (3000.0, 300.0)}}, "lo must be < hi"),
    ({"bounds": None}, "bounds is None"),
    ({"objectives": ("seat_accel_z", "grip")}, "grip"),
    ({"objectives": None}, "objectives is None"),
    ({"constraints": {"travl_rms": 0.01}}, "travl"),
])
def test_pareto_front_refuses_bad_input(kwargs, match):
    args = {"objectives": ("seat_accel_z", "tyre_force"), "bounds": BOX, **kwargs}
    with pytest.raises(so.SuspoptError, match=match):
        so.pareto_front(MODEL, ROAD, V, weighting=WK, n_points=5, **args)
