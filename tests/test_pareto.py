"""Continuous optimal damping, Pareto fronts and the non-dominated filter."""

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import suspopt as so
import suspopt.spectra.kernel
from suspopt._jax import float64, jnp
from suspopt.io.tables import write_table
from suspopt.optimise import damping as D
from suspopt.optimise import pareto as P
from suspopt.optimise.front import FrontProblem

V80 = 80 / 3.6
STIFF = np.array([0.5, 0.75, 1.0, 1.25, 1.5, 2.0]) * 30800.0
BOUNDS = {"spring_stiffness": (15400.0, 61600.0), "damping": (1000.0, 9000.0)}


@pytest.fixture(scope="module")
def front(front_corner, task2_road):
    return so.pareto_front(front_corner, task2_road, V80, BOUNDS, n_points=21)


@pytest.fixture(scope="module")
def front_corner(car):
    return car.corner("front")


@pytest.fixture(scope="module")
def sweep(front_corner, task2_road):
    """A dense broadcast batch over stiffness x damping (an independent oracle)."""
    k = np.linspace(15400.0, 61600.0, 47)
    d = np.linspace(1000.0, 9000.0, 321)
    batch = front_corner.replace(spring_stiffness=k[:, None], damping=d[None, :])
    r = so.rms(batch, task2_road, V80, ("sprung_accel", "tyre_force", "travel"))
    kk, dd = np.meshgrid(k, d, indexing="ij")
    return pd.DataFrame({"spring_stiffness": kk.ravel(), "damping": dd.ravel(),
                         **{f"{o}_rms": v.ravel() for o, v in r.items()}})


def _dominated_by(points, others, rtol_eq=1e-9, rtol_gain=1e-7):
    """Boolean per point: some row of ``others`` is no worse in both and clearly better in one."""
    p = points[:, None, :]
    q = others[None, :, :]
    le = np.all(q <= p * (1 + rtol_eq), axis=2)
    lt = np.any(q < p * (1 - rtol_gain), axis=2)
    return np.any(le & lt, axis=1)


# ---------------------------------------------------------------- optimal damping

@pytest.mark.parametrize("objective", ["sprung_accel", "tyre_force"])
def test_optimal_damping_matches_fine_grid(front_corner, task2_road, objective):
    res = so.optimal_damping(front_corner.replace(spring_stiffness=STIFF), task2_road, V80,
                             objective)
    assert res.success and res.damping.shape == (6,)
    assert np.all(res.at_bound == 0)
    for k, d_opt, f_opt in zip(STIFF, res.damping, res.rms, strict=True):
        d = np.linspace(d_opt - 20.0, d_opt + 20.0, 801)  # 0.05 Ns/m steps
        f = so.rms(front_corner.replace(spring_stiffness=k, damping=d), task2_road, V80,
                   objective)
        assert abs(d[np.argmin(f)] - d_opt) <= 0.05
        assert f_opt <= f.min() * (1 + 1e-12)
        assert f_opt == pytest.approx(float(so.rms(front_corner.replace(
            spring_stiffness=k, damping=d_opt), task2_road, V80, objective)), rel=1e-12)
    assert np.all(np.abs(res.gradient) * res.damping / res.rms < 1e-8)


@settings(max_examples=10)
@given(st.floats(250.0, 700.0), st.floats(10e3, 80e3), st.floats(150e3, 300e3),
       st.sampled_from(["sprung_accel", "tyre_force"]))
def test_optimal_damping_random_designs_against_grid(m_s, c_s, c_t, objective):
    qc = so.QuarterCar(m_s, 46.25, c_s, 1.0, c_t)
    road = so.PowerLawRoad(10e-6, 2.5)
    res = so.optimal_damping(qc, road, V80, objective, bounds=(500.0, 12000.0))
    d = np.linspace(500.0, 12000.0, 461)  # 25 Ns/m steps
    f = so.rms(qc.replace(damping=d), road, V80, objective)
    assert res.success
    assert res.rms <= f.min() * (1 + 1e-12)
    assert abs(res.damping - d[np.argmin(f)]) <= 25.0
    if res.at_bound == 0:
        assert abs(res.gradient) * res.damping / res.rms < 1e-8


def test_optimal_damping_refines_report_grid(front_corner, task2_road, report_grid):
    d = np.arange(1000.0, 9001.0, 100.0)
    batch = front_corner.replace(spring_stiffness=STIFF[:, None], damping=d[None, :])
    for objective in ("sprung_accel", "tyre_force"):
        f = so.rms(batch, task2_road, V80, objective, grid=report_grid)
        grid_opt = d[np.argmin(f, axis=1)]
        res = so.optimal_damping(front_corner.replace(spring_stiffness=STIFF), task2_road, V80,
                                 objective, grid=report_grid)
        assert np.all(np.abs(res.damping - grid_opt) < 100.0)
        assert np.all(res.rms <= f.min(axis=1) * (1 + 1e-13))
        assert np.any(res.rms < f.min(axis=1) * (1 - 1e-9))  # a strict refinement


def test_optimal_damping_on_bounds(front_corner, task2_road, car):
    res = so.optimal_damping(front_corner.replace(spring_stiffness=STIFF), task2_road, V80,
                             "travel")
    assert np.all(res.damping == 9000.0) and np.all(res.at_bound == 1)
    assert "upper bound" in res.message and res.success
    assert np.all(res.gradient < 0)  # travel still falls at the bound
    # comfort optimum of the softest spring is ~1187 Ns/m: a 1500 Ns/m floor binds
    res = so.optimal_damping(front_corner.replace(spring_stiffness=15400.0), task2_road, V80,
                             "sprung_accel", bounds=(1500.0, 9000.0))
    assert res.damping == 1500.0 and res.at_bound == -1 and res.gradient > 0
    assert "lower bound" in res.message


def test_optimal_damping_batches_over_speed_and_weighting(front_corner, task2_road):
    speeds = np.array([10.0, 20.0, 30.0])
    res = so.optimal_damping(front_corner, task2_road, speeds, "sprung_accel", weighting="Wk")
    assert res.damping.shape == (3,)
    # a power-law road scales every mean square by v^(w-1): the optimum does not move
    np.testing.assert_allclose(res.damping, res.damping[0], rtol=1e-8)
    unweighted = so.optimal_damping(front_corner, task2_road, 20.0, "sprung_accel")
    assert abs(unweighted.damping - res.damping[1]) > 1.0


def test_damping_derivatives_against_finite_differences(front_corner, task2_road):
    grid = suspopt.spectra.kernel.default_grid()
    d = np.array([1500.0, 2500.0, 4000.0])
    qc = front_corner.replace(spring_stiffness=np.array([15400.0, 30800.0, 61600.0]))
    qc = qc.replace(damping=d).broadcast()
    with float64():
        args = (qc, task2_road, jnp.full(3, V80), jnp.asarray(grid.omega),
                jnp.asarray(grid.weights))

    def derivatives(dd, out):
        with float64():
            return [np.asarray(a) for a in D._damping_derivatives(jnp.asarray(dd), *args, out,
                                                                  None)]

    for out in ("sprung_accel", "tyre_force"):
        ms, g, h = derivatives(d, out)

        def f(dd, out=out):
            return derivatives(dd, out)[0]

        step = 1e-5 * d
        fd_g = (f(d + step) - f(d - step)) / (2 * step)
        np.testing.assert_allclose(g, fd_g, rtol=1e-6)
        step = 1e-3 * d
        fd_h = (f(d + step) - 2 * ms + f(d - step)) / step**2
        np.testing.assert_allclose(h, fd_h, rtol=1e-4)


def test_front_jacobian_against_finite_differences(front):
    prob = FrontProblem(front.spec)
    u = np.array([0.3, 0.45])
    v, j = prob.values_jac(u)
    for c in range(2):
        e = np.zeros(2)
        e[c] = 1e-6
        fd = (prob.values(u + e)[0] - prob.values(u - e)[0]) / 2e-6
        np.testing.assert_allclose(j[:, c], fd, rtol=1e-6)


def test_table2_reproduced_from_model(front_corner, task2_road, report_grid):
    t = P.damping_table(front_corner, task2_road, V80, STIFF, step=100.0, grid=report_grid)
    got = t[["comfort_damping", "grip_damping", "mean_damping"]].to_numpy()
    table2 = np.array([[1200, 2400, 1800], [1700, 2600, 2150], [2100, 2700, 2400],
                       [2500, 3000, 2750], [3000, 3200, 3100], [3800, 3800, 3800]])
    np.testing.assert_array_equal(got, table2)
    cont = P.damping_table(front_corner, task2_road, V80, STIFF, grid=report_grid)
    assert np.all(np.abs(cont["comfort_damping"] - got[:, 0]) < 100)
    assert np.all(cont["sprung_accel_rms_at_comfort"] <= t["sprung_accel_rms_at_comfort"])
    assert np.all(cont["tyre_force_rms_at_grip"] <= t["tyre_force_rms_at_grip"])


# ---------------------------------------------------------------- fronts

def test_front_columns_and_dataframe_access(front):
    for col in ("spring_stiffness", "damping", "sprung_mass", "unsprung_mass", "tyre_stiffness",
                "tyre_damping", "sprung_accel_rms", "tyre_force_rms", "travel_rms"):
        assert col in front.columns
    assert len(front) == 21 and front["damping"].shape == (21,)
    assert front.success, front.message
    assert np.all(front["sprung_mass"] == 502.5)
    assert front.spacing < 1.1


def test_a_front_pickles_whole(front):
    """A front goes through pickle (multiprocessing, dask, a saved study): its spec's
    read-only mappings come back read-only, the table and the knee the same."""
    import pickle
    from types import MappingProxyType

    back = pickle.loads(pickle.dumps(front))
    pd.testing.assert_frame_equal(back.to_frame(), front.to_frame())
    pd.testing.assert_series_equal(back.knee(), front.knee())
    assert back.success is front.success
    assert dict(back.spec.bounds) == dict(front.spec.bounds)
    assert isinstance(back.spec.bounds, MappingProxyType)
    assert back.spec.objectives == front.spec.objectives


def test_front_values_are_model_values(front, front_corner, task2_road):
    qc = front_corner.replace(spring_stiffness=front["spring_stiffness"].to_numpy(),
                              damping=front["damping"].to_numpy())
    r = so.rms(qc, task2_road, V80, ("sprung_accel", "tyre_force", "travel"))
    for o, v in r.items():
        np.testing.assert_allclose(front[f"{o}_rms"], v, rtol=1e-12)


def test_front_ends_are_single_objective_optima(front, front_corner, task2_road, sweep):
    k = np.linspace(15400.0, 61600.0, 25)
    for col, obj, row in (("sprung_accel_rms", "sprung_accel", 0),
                          ("tyre_force_rms", "tyre_force", -1)):
        best = so.optimal_damping(front_corner.replace(spring_stiffness=k), task2_road, V80,
                                  obj).rms.min()
        end = front[col].iloc[row]
        # the ends come from SLSQP at ftol 1e-10 on the objective scaled to ~1; the
        # 1-D Newton optimum is exact to xtol 1e-9 (quadratic in the objective)
        assert end <= best * (1 + 3e-10)
        assert end <= sweep[col].min() * (1 + 1e-12)
        assert end == pytest.approx(front[col].min(), rel=1e-12)


def test_front_not_dominated_by_dense_sweep(front, sweep):
    cols = ["sprung_accel_rms", "tyre_force_rms"]
    assert not _dominated_by(front[cols].to_numpy(), sweep[cols].to_numpy()).any()
    # and the front's points do not dominate each other
    assert len(so.pareto_filter(front.points, ("sprung_accel", "tyre_force"))) == len(front)
    # the sweep's own non-dominated set lies on or above the front (within grid resolution)
    nd = so.pareto_filter(sweep, cols)
    assert not _dominated_by(front[cols].to_numpy(), nd[cols].to_numpy()).any()


def test_front_evenly_spaced_and_monotone(front):
    f = front.normalised()
    gaps = np.hypot(*np.diff(f, axis=0).T)
    assert gaps.max() / gaps.min() < 1.1
    assert np.all(np.diff(front["sprung_accel_rms"]) > 0)
    assert np.all(np.diff(front["tyre_force_rms"]) < 0)


def test_knee_definition(front):
    knee = front.knee()
    f = front.normalised()
    assert knee.name == int(np.argmax(1 - f.sum(axis=1)))
    assert 0 < knee.name < len(front) - 1
    np.testing.assert_allclose(f[0], [0, 1], atol=1e-12)
    np.testing.assert_allclose(f[-1], [1, 0], atol=1e-12)


def test_constrained_front(front_corner, task2_road, sweep):
    limit = 0.013
    fr = so.pareto_front(front_corner, task2_road, V80, BOUNDS, n_points=11,
                         constraints={"travel_rms": limit})
    assert fr.success, fr.message
    assert np.all(fr["travel_rms"] <= limit * (1 + 1e-8))
    assert fr["travel_rms"].max() == pytest.approx(limit, rel=1e-6)  # the limit binds
    cols = ["sprung_accel_rms", "tyre_force_rms"]
    feasible = sweep[sweep["travel_rms"] <= limit]
    assert not _dominated_by(fr[cols].to_numpy(), feasible[cols].to_numpy()).any()


def test_infeasible_constraint_states_best(front_corner, task2_road, sweep):
    with pytest.raises(so.InfeasibleError, match="lowest travel_rms reachable") as exc:
        so.pareto_front(front_corner, task2_road, V80, BOUNDS, n_points=5,
                        constraints={"travel_rms": 0.004})
    assert exc.value.best <= sweep["travel_rms"].min() * (1 + 1e-9)
    assert exc.value.best > 0.004


@pytest.mark.parametrize("kwargs, match", [
    ({"bounds": {"stiffness": (1.0, 2.0)}}, "stiffness"),
    ({"bounds": {"damping": (3000.0, 2000.0)}}, "lo must be < hi"),
    ({"bounds": {"damping": (0.0, 2000.0)}}, "must be > 0"),
    ({"bounds": {"damping": (-5.0, 2000.0)}}, "must be > 0"),
    ({"objectives": ("sprung_accel", "grip")}, "grip"),
    ({"objectives": ("tyre_force", "tyre_force")}, "two different"),
    ({"constraints": {"bogus_rms": 1.0}}, "bogus_rms"),
    ({"constraints": {"travel_rms": -1.0}}, "travel_rms"),
    ({"n_points": 1}, "n_points"),
    ({"grid": "fine"}, "grid"),
])
def test_front_bad_inputs(front_corner, task2_road, kwargs, match):
    args = {"bounds": BOUNDS, **kwargs}
    with pytest.raises(so.SuspoptError, match=match):
        so.pareto_front(front_corner, task2_road, V80, **args)


def test_bad_inputs_optimal_damping_and_batch(front_corner, task2_road):
    with pytest.raises(so.SuspoptError, match="lo must be < hi"):
        so.optimal_damping(front_corner, task2_road, V80, bounds=(5000, 5000))
    with pytest.raises(so.SuspoptError, match="comfort"):
        so.optimal_damping(front_corner, task2_road, V80, objective="comfort")
    with pytest.raises(so.SuspoptError, match="speed"):
        so.optimal_damping(front_corner, task2_road, -1.0)
    with pytest.raises(so.SuspoptError, match="one base design"):
        so.pareto_front(front_corner.replace(damping=[1000.0, 2000.0]), task2_road, V80, BOUNDS)


def test_export_atomic(front, tmp_path):
    csv = tmp_path / "f.csv"
    write_table(front.to_frame(), csv)
    back = pd.read_csv(csv, skiprows=1)
    np.testing.assert_allclose(back["damping"], front["damping"], rtol=1e-15)
    pq = tmp_path / "f.parquet"
    write_table(front.to_frame(), pq)
    pd.testing.assert_frame_equal(pd.read_parquet(pq), front.points.reset_index(drop=True))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.csv", "f.parquet"]
    with pytest.raises(OSError):
        write_table(front.to_frame(), tmp_path / "f.csv" / "not_a_dir.csv")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.csv", "f.parquet"]


def test_report_mean_optimal_points_against_front(front, front_corner, task2_road, report_grid):
    t = P.damping_table(front_corner, task2_road, V80, STIFF, step=100.0, grid=report_grid)
    designs = pd.DataFrame({"spring_stiffness": t["spring_stiffness"],
                            "damping": t["mean_damping"]})
    cmp = front.compare(designs)
    # the softest spring's mean optimum lies on the damping-only front; stiffer ones are
    # dominated by a design of the front, more so the stiffer the spring
    assert not cmp["dominated"].iloc[0]
    assert cmp["distance"].iloc[0] < 1e-2
    assert cmp["dominated"].iloc[1:].all()
    assert np.all(np.diff(cmp["improvement"].to_numpy()) > 0)
    assert np.all(cmp["sprung_accel_reduction_pct"].iloc[1:] > 0)
    assert np.all(cmp["tyre_force_reduction_pct"].iloc[1:] > 0)
    gain_a = cmp["sprung_accel_gain_at_equal_tyre_force_pct"].to_numpy()
    gain_f = cmp["tyre_force_gain_at_equal_sprung_accel_pct"].to_numpy()
    assert abs(gain_a[0]) < 1e-6 and abs(gain_f[0]) < 1e-6
    assert np.all(gain_a[1:] > 5.0) and np.all(gain_f[1:] > 1.0)
    # at equal tyre force the front's acceleration is the front curve's value there
    f_at = np.interp(cmp["tyre_force_rms"].iloc[1], front["tyre_force_rms"].to_numpy()[::-1],
                     front["sprung_accel_rms"].to_numpy()[::-1])
    assert cmp["sprung_accel_rms_at_equal_tyre_force"].iloc[1] == pytest.approx(f_at, rel=1e-3)
    # the dominating designs really are better (model values)
    best = front_corner.replace(spring_stiffness=cmp["best_spring_stiffness"].to_numpy(),
                                damping=cmp["best_damping"].to_numpy())
    r = so.rms(best, task2_road, V80, ("sprung_accel", "tyre_force"))
    np.testing.assert_allclose(r["sprung_accel"], cmp["best_sprung_accel_rms"], rtol=1e-10)


# ---------------------------------------------------------------- pareto_filter

def _brute_force(f):
    n = len(f)
    keep = np.ones(n, dtype=bool)
    for i in range(n):
        for j in range(n):
            if i != j and np.all(f[j] <= f[i]) and np.any(f[j] < f[i]):
                keep[i] = False
                break
    return keep


@settings(max_examples=25)
@given(st.integers(1, 40), st.integers(1, 4), st.integers(0, 2**32 - 1), st.booleans())
def test_pareto_filter_against_brute_force(n, k, seed, ties):
    rng = np.random.default_rng(seed)
    f = rng.integers(0, 6, size=(n, k)).astype(float) if ties else rng.random((n, k))
    cols = [f"o{i}" for i in range(k)]
    df = pd.DataFrame(f, columns=cols, index=np.arange(n) * 10)
    got = so.pareto_filter(df, cols)
    expect = df[_brute_force(f)]
    pd.testing.assert_frame_equal(got, expect)


def test_pareto_filter_names_and_errors():
    df = pd.DataFrame({"sprung_accel_rms": [1.0, 2.0, 0.5], "tyre_force_rms": [3.0, 1.0, 4.0],
                       "x": [0, 1, 2]})
    assert len(so.pareto_filter(df, ("sprung_accel", "tyre_force"))) == 3
    df.loc[3] = [1.5, 3.5, 3]
    assert list(so.pareto_filter(df, ("sprung_accel", "tyre_force")).index) == [0, 1, 2]
    with pytest.raises(so.SuspoptError, match="grip"):
        so.pareto_filter(df, ("sprung_accel", "grip"))
    df.loc[4] = [np.nan, 1.0, 4]
    with pytest.raises(so.SuspoptError, match="non-finite"):
        so.pareto_filter(df, ("sprung_accel", "tyre_force"))


def test_hypervolume_2d():
    assert P.hypervolume_2d([[0.0, 0.0]], (1.0, 1.0)) == pytest.approx(1.0)
    assert P.hypervolume_2d([[0.0, 0.5], [0.5, 0.0], [0.6, 0.6]], (1.0, 1.0)) == \
        pytest.approx(0.75)
