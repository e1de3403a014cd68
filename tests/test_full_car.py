"""The full car (issue 18) on the LinearModel contract, and the two-track road coherence.

Oracles: so.HalfCar's closed-form polynomials (identical tracks, symmetric car, centred
seat), so.QuarterCar's corners (dynamic index 1, no seat), and a per-frequency numpy solve of
the 8-coordinate equations of motion written here from the energies, with the 4 x 4 input
cross-spectral matrix (delays and coherence) — independent of models.full_car and
spectra.modal.  The isotropic coherence is checked against a numerical quadrature of the
Kamash-Robson integral.
"""

import tomllib

import jax
import numpy as np
import pytest
from scipy import integrate, special

import suspopt as so
from suspopt.errors import SuspoptError
from suspopt.models.full_car import FullCar
from suspopt.roads import coherence as coh
from suspopt.roads.psd import road_from_dict, road_to_dict
from suspopt.spectra import modal

SPEED = 20.0
ROAD = so.PowerLawRoad(severity=10e-6, waviness=2.5)
SEAT = so.Seat(mass=80.0, stiffness=50000.0, damping=1000.0, position=0.3, height=0.6)
SHARED = {"heave_accel": "heave_accel", "pitch_accel": "pitch_accel",
          "seat_accel_z": "seat_accel_z", "seat_accel_x": "seat_accel_x",
          "front_left_tyre_force": "front_tyre_force", "rear_right_tyre_force":
          "rear_tyre_force", "front_right_travel": "front_travel",
          "rear_left_travel": "rear_travel"}


@pytest.fixture(scope="module")
def grid():
    return so.FrequencyGrid.default()


def _full(car, **kw):
    kw.setdefault("roll_inertia", 550.0)
    kw.setdefault("front_track", 1.5)
    kw.setdefault("rear_track", 1.5)
    return car.full_car(**kw)


# ------------------------------------------------------------------ special cases
def test_symmetric_identical_tracks_equal_half_car(car, grid):
    """Coherence 1, symmetric car, seat on the centreline: the half car's outputs (1e-8),
    no roll and no lateral seat motion (rms below 1e-7 of pitch)."""
    damping = np.array([2000.0, 4500.0, 8000.0])
    fc = _full(car, pitch_inertia=2500.0, seat=SEAT).replace(front_damping=damping)
    hc = car.half_car(pitch_inertia=2500.0, seat=SEAT).replace(front_damping=damping)
    road = so.PowerLawRoad(severity=10e-6, waviness=2.5, coherence=1.0)
    got = modal.mean_squares(fc, road, SPEED, grid.omega, grid.weights)
    ref = so.mean_square(hc, road, SPEED, tuple(SHARED.values()), grid=grid)
    for full_name, half_name in SHARED.items():
        np.testing.assert_allclose(np.asarray(got[full_name]), ref[half_name], rtol=1e-8)
    pitch = np.sqrt(np.asarray(got["pitch_accel"]))
    for name in ("roll_accel", "seat_accel_y"):
        assert np.all(np.asarray(got[name]) >= 0.0)
        assert np.all(np.sqrt(np.asarray(got[name])) < 1e-7 * pitch)


def test_dynamic_index_one_splits_into_corners(car, grid):
    """Dynamic index 1 without a seat (coherence 1): each wheel is its quarter-car corner."""
    fc = _full(car)
    assert float(fc.dynamic_index) == pytest.approx(1.0)
    got = modal.mean_squares(fc, so.PowerLawRoad(10e-6, 2.5, coherence=1.0), SPEED,
                             grid.omega, grid.weights)
    for axle in ("front", "rear"):
        ref = so.mean_square(car.corner(axle), ROAD, SPEED, ("tyre_force", "travel"), grid=grid)
        for side in ("left", "right"):
            for out in ("tyre_force", "travel"):
                np.testing.assert_allclose(float(got[f"{axle}_{side}_{out}"]), float(ref[out]),
                                           rtol=1e-8)


# ------------------------------------------------------------------ the oracle
def _oracle_matrices(p):
    """M, C, K, K_r, C_r of q = (z, theta, phi, z_FL, z_FR, z_RL, z_RR, z_seat), block form."""
    a, b, tf, tr = p["a"], p["b"], p["tf"], p["tr"]
    T = np.array([[1, a, tf / 2], [1, a, -tf / 2], [1, -b, tr / 2], [1, -b, -tr / 2]])
    ks = np.diag(np.repeat([p["kf"], p["kr"]], 2))
    D = np.array([[1, -1, 0, 0], [0, 0, 1, -1]]) / np.array([[tf], [tr]])
    ks = ks + D.T @ np.diag([p["arbf"], p["arbr"]]) @ D   # springs + bars on the deflections
    cs = np.diag(np.repeat([p["cf"], p["cr"]], 2))
    kt, ct = np.diag([p["kt"]] * 4), np.diag([p["ct"]] * 4)
    s = np.array([1.0, p["xs"], p["ys"]])                 # the seat's body point

    def assemble(susp, tyre, seat):
        m = np.zeros((8, 8))
        m[:3, :3] = T.T @ susp @ T + seat * np.outer(s, s)
        m[:3, 3:7] = -T.T @ susp
        m[3:7, :3] = -susp @ T
        m[3:7, 3:7] = susp + tyre
        m[:3, 7] = m[7, :3] = -seat * s
        m[7, 7] = seat
        return m

    K = assemble(ks, kt, p["kseat"])
    C = assemble(cs, ct, p["cseat"])
    M = np.diag([p["M"], p["Iy"], p["Ix"], p["muf"], p["muf"], p["mur"], p["mur"], p["ms"]])
    Kr, Cr = np.zeros((8, 4)), np.zeros((8, 4))
    Kr[3:7], Cr[3:7] = kt, ct
    return M, C, K, Kr, Cr, T


def _oracle_mean_squares(p, omega, weights, psd, gamma, speed):
    """E[y^2] by a solve per frequency and the 4 x 4 wheel cross-spectral matrix."""
    M, C, K, Kr, Cr, T = _oracle_matrices(p)
    x = np.array([p["a"], p["a"], -p["b"], -p["b"]])
    tau = (x.max() - x) / speed
    left = np.array([True, False, True, False])
    same = left[:, None] == left[None, :]
    out = {}
    for om, w, g_zr, gam in zip(omega, weights, psd, gamma, strict=True):
        s = 1j * om
        q = np.linalg.solve(-om * om * M + s * C + K, Kr + s * Cr)          # (8, 4)
        e = np.exp(-s * tau)
        S = g_zr * np.where(same, 1.0, gam) * np.outer(e, e.conj())         # inputs' CSD
        rows = {"heave_accel": s * s * q[0], "pitch_accel": s * s * q[1],
                "roll_accel": s * s * q[2], "seat_accel_z": s * s * q[7],
                "seat_accel_x": p["h"] * s * s * q[1], "seat_accel_y": -p["h"] * s * s * q[2]}
        for i, name in enumerate(("front_left", "front_right", "rear_left", "rear_right")):
            unit = np.eye(4)[i]
            rows[f"{name}_tyre_force"] = (p["kt"] + s * p["ct"]) * (unit - q[3 + i])
            rows[f"{name}_travel"] = q[3 + i] - T[i] @ q[:3]
        for k, h in rows.items():
            out[k] = out.get(k, 0.0) + w * np.real(h @ S @ h.conj())
    return out


ASYM = {"M": 1500.0, "Iy": 2300.0, "Ix": 480.0, "a": 1.15, "b": 1.45, "tf": 1.55, "tr": 1.48,
        "muf": 42.0, "mur": 38.0, "kf": 32000.0, "kr": 26000.0, "cf": 3200.0, "cr": 2700.0,
        "kt": 210000.0, "ct": 150.0, "arbf": 25000.0, "arbr": 9000.0, "ms": 85.0,
        "kseat": 60000.0, "cseat": 900.0, "xs": 0.25, "ys": 0.37, "h": 0.55}


def _asymmetric_car():
    p = ASYM
    return FullCar(sprung_mass=p["M"], pitch_inertia=p["Iy"], roll_inertia=p["Ix"],
                   cog_to_front_axle=p["a"], cog_to_rear_axle=p["b"], front_track=p["tf"],
                   rear_track=p["tr"], front_unsprung_mass=p["muf"],
                   rear_unsprung_mass=p["mur"], front_spring_stiffness=p["kf"],
                   rear_spring_stiffness=p["kr"], front_damping=p["cf"], rear_damping=p["cr"],
                   front_tyre_stiffness=p["kt"], rear_tyre_stiffness=p["kt"],
                   front_tyre_damping=p["ct"], rear_tyre_damping=p["ct"],
                   front_anti_roll_stiffness=p["arbf"], rear_anti_roll_stiffness=p["arbr"],
                   seat_mass=p["ms"], seat_stiffness=p["kseat"], seat_damping=p["cseat"],
                   seat_position=p["xs"], seat_lateral_position=p["ys"], seat_height=p["h"])


@pytest.mark.parametrize("coherence", ["isotropic", 0.6])
def test_mean_squares_equal_per_frequency_solve(grid, coherence):
    """Asymmetric car, bars, off-centre seat: every output = the numpy oracle (1e-9)."""
    fc = _asymmetric_car()
    road = so.PowerLawRoad(severity=10e-6, waviness=2.5, coherence=coherence)
    got = modal.mean_squares(fc, road, SPEED, grid.omega, grid.weights)
    n = grid.omega / (2 * np.pi * SPEED)
    if coherence == "isotropic":          # the closed form, separation = mean track
        x = 2 * np.pi * n * 0.5 * (ASYM["tf"] + ASYM["tr"])
        nu = 1.25
        gamma = 2.0 / special.gamma(nu) * (x / 2) ** nu * special.kv(nu, x)
    else:
        gamma = np.full(n.shape, coherence)
    ref = _oracle_mean_squares(ASYM, grid.omega, grid.weights,
                               np.asarray(road.psd(grid.omega, SPEED)), gamma, SPEED)
    assert set(ref) == set(got) == set(so.models.full_car.FULL_CAR_OUTPUTS)
    for name, value in ref.items():
        np.testing.assert_allclose(float(got[name]), value, rtol=1e-9, err_msg=name)
    assert float(got["seat_accel_y"]) > 1e-3 * float(got["seat_accel_z"])   # the y axis is seen


def test_frequency_response_and_state_space_match_the_solve():
    """H(j omega) per wheel of the residue form and python-control's state space = the solve."""
    import control

    fc = _asymmetric_car()
    omega = 2 * np.pi * np.array([0.3, 1.1, 1.7, 6.0, 11.0, 30.0])
    h = np.asarray(modal.frequency_response(fc, omega))           # (O, W, N)
    M, C, K, Kr, Cr, _T = _oracle_matrices(ASYM)
    names = fc.output_names
    o = names.index("roll_accel")
    for k, om in enumerate(omega):
        q = np.linalg.solve(-om * om * M + 1j * om * C + K, Kr + 1j * om * Cr)
        np.testing.assert_allclose(h[o, :, k], -om * om * q[2], rtol=1e-9)
    outs = ("seat_accel_y", "front_right_travel")
    a, b, c, d = modal.state_space(fc, outs)
    sys = control.ss(a, b, c, d)
    resp = np.asarray(sys(1j * omega))                             # (O, W, N)
    for j, name in enumerate(outs):
        np.testing.assert_allclose(resp[j], h[names.index(name)], rtol=1e-8)


# ------------------------------------------------------------------ coherence
@pytest.mark.parametrize("w", [2.0, 2.5, 3.0])
def test_isotropic_coherence_is_the_kamash_robson_integral(w):
    """gamma = int (1+u^2)^-(w+1)/2 cos(x u) du / int (1+u^2)^-(w+1)/2 du (quadrature)."""
    x = np.array([0.05, 0.4, 1.0, 2.5, 6.0])
    num = [integrate.quad(lambda u: (1 + u * u) ** (-(w + 1) / 2), 0, np.inf, weight="cos",
                          wvar=xi)[0] for xi in x]
    den = integrate.quad(lambda u: (1 + u * u) ** (-(w + 1) / 2), 0, np.inf)[0]
    sep = 1.3
    got = coh.isotropic_coherence(x / (2 * np.pi * sep), sep, w)
    np.testing.assert_allclose(got, np.array(num) / den, rtol=1e-7)
    if w == 2.0:   # the classic 2 pi n B K_1(2 pi n B)
        np.testing.assert_allclose(got, x * special.kv(1, x), rtol=1e-12)


def test_coherence_bounds_and_limits():
    n = np.geomspace(1e-6, 1e3, 400)
    for w in (0.5, 2.0, 3.5, 6.0):
        g = coh.isotropic_coherence(n, 1.5, w)
        assert np.all((g >= 0.0) & (g <= 1.0))
        assert np.all(np.diff(g) <= 1e-15)                        # falls with frequency
        assert g[0] == pytest.approx(1.0, abs=5e-3) and g[-1] < 1e-12   # 1 - O((n B)^w)
    assert coh.isotropic_coherence(0.0, 1.5, 2.0) == 1.0
    table = so.TabulatedRoad.sample(ROAD, np.geomspace(0.01, 10.0, 30))
    np.testing.assert_allclose(coh.local_waviness(table, np.geomspace(0.02, 5.0, 9)), 2.5,
                               rtol=1e-6)


@pytest.mark.parametrize("bad", [-0.1, 1.5, float("nan"), "uniform", [0.5],
                                 lambda n, b: 2.0 + 0 * n * b])
def test_bad_coherence_is_refused(bad):
    with pytest.raises(SuspoptError, match="coherence"):
        so.PowerLawRoad(severity=10e-6, waviness=2.5, coherence=bad)


def test_road_tables_take_coherence():
    road = road_from_dict({"iso8608": "C", "coherence": 0.5})
    assert road.coherence == 0.5 and road.waviness == 2.0
    assert road_from_dict({"severity": 1e-5, "waviness": 2.5}).coherence == "isotropic"
    assert road_from_dict({"severity": 1e-5, "waviness": 2.5,
                           "coherence": "isotropic"}).coherence == "isotropic"
    assert road_to_dict(road) == {"severity": road.severity, "waviness": 2.0, "coherence": 0.5}
    with pytest.raises(SuspoptError, match=r"route\.road\.coherence"):
        road_from_dict({"iso8608": "C", "coherence": 2.0}, "route.road")
    flat, tree = jax.tree_util.tree_flatten(so.PowerLawRoad(1e-5, 2.5, coherence=0.3))
    assert jax.tree_util.tree_unflatten(tree, flat).coherence == 0.3


# ------------------------------------------------------------------ construction, bad input
def test_structure_pytree_and_replace(car):
    fc = _full(car, seat=SEAT)
    assert isinstance(fc, so.LinearModel) and so.FullCar is FullCar
    assert fc.coordinates == 8 and _full(car).coordinates == 7
    assert fc.exposure == {"z": ("seat_accel_z", "Wk", 1.0), "x": ("seat_accel_x", "Wd", 1.4),
                           "y": ("seat_accel_y", "Wd", 1.4)}
    assert [(w.position, w.track) for w in fc.wheels] == [
        (car.cog_to_front_axle, "left"), (car.cog_to_front_axle, "right"),
        (-car.cog_to_rear_axle, "left"), (-car.cog_to_rear_axle, "right")]
    flat, tree = jax.tree_util.tree_flatten(fc)
    again = jax.tree_util.tree_unflatten(tree, flat)
    assert type(again) is FullCar and again.seat_kind == "compliant"
    batch = fc.replace(front_anti_roll_stiffness=np.array([0.0, 2e4]))
    assert type(batch) is FullCar and batch.shape == (2,)
    assert _full(car).seat_mass is None and _full(car).replace(rear_damping=3000.0).seat is None
    assert fc.seat == SEAT
    assert float(fc.track_separation()) == 1.5


@pytest.mark.parametrize("change, field", [
    ({"roll_inertia": -500.0}, "roll_inertia"),
    ({"front_track": 3.5}, "front_track"),
    ({"rear_track": 0.4}, "rear_track"),
    ({"seat_lateral_position": 0.9}, "seat_lateral_position"),
    ({"seat_position": 1.5}, "seat_position"),
    ({"front_anti_roll_stiffness": -1.0}, "front_anti_roll_stiffness"),
])
def test_bad_fields_are_refused_naming_them(car, change, field):
    fc = _full(car, seat=SEAT)
    with pytest.raises(SuspoptError, match=field):
        fc.replace(**change)


def test_missing_full_car_data_and_seatless_outputs(car, grid):
    with pytest.raises(SuspoptError, match="roll_inertia"):
        car.full_car(front_track=1.5, rear_track=1.5)
    with pytest.raises(SuspoptError, match="rear_track"):
        car.full_car(roll_inertia=500.0, front_track=1.5)
    bare = _full(car)
    with pytest.raises(SuspoptError, match="seat_accel_y.*seat"):
        bare.check_output("seat_accel_y")
    with pytest.raises(SuspoptError, match="seat_accel_y.*seat"):
        modal.mean_squares(bare, ROAD, SPEED, grid.omega, grid.weights,
                           outputs=("seat_accel_y",))


def test_vehicle_file_full_car_keys(car):
    data = car.to_dict()
    data["vehicle"].update(roll_inertia=520.0, front_track=1.52, rear_track=1.49,
                           front_anti_roll_stiffness=2e4)
    data["vehicle"]["seat"] = {"mass": 80.0, "stiffness": 5e4, "position": 0.2,
                               "height": 0.5, "lateral_position": 0.35}
    vehicle = so.Vehicle.from_dict(data)
    assert so.Vehicle.from_dict(tomllib.loads(vehicle.to_toml())) == vehicle
    fc = vehicle.full_car()
    assert float(fc.roll_inertia) == 520.0 and float(fc.front_anti_roll_stiffness) == 2e4
    assert float(fc.rear_anti_roll_stiffness) == 0.0
    assert float(fc.seat_lateral_position) == 0.35
    for key, value in (("front_track", 5.0), ("roll_inertia", -3.0)):
        bad = {**data, "vehicle": {**data["vehicle"], key: value}}
        with pytest.raises(SuspoptError, match=f"vehicle.{key}"):
            so.Vehicle.from_dict(bad, source="car.toml")


def test_two_track_profile_has_the_coherence():
    """Seed-averaged cross spectrum / auto spectra of the realisation = gamma (in bands)."""
    from suspopt.timedomain.two_track import two_track_profile

    dx, sep = 0.1, 1.5
    acc = np.zeros((3, 2501))
    for seed in range(12):
        _x, z = two_track_profile(ROAD, 500.0, dx, sep, seed=seed)
        cl, cr = np.fft.rfft(z[0]), np.fft.rfft(z[1])
        acc += [np.abs(cl) ** 2, np.abs(cr) ** 2, (cl * cr.conj()).real]
    n = np.fft.rfftfreq(z.shape[1], dx)
    est = acc[2] / np.sqrt(acc[0] * acc[1])
    want = coh.isotropic_coherence(n, sep, 2.5)
    for lo, hi in ((0.01, 0.06), (0.06, 0.2), (0.2, 0.5), (0.5, 2.0)):
        band = (n >= lo) & (n < hi)
        assert abs(est[band].mean() - want[band].mean()) < 0.05, (lo, hi)
    _x, same = two_track_profile(ROAD, 500.0, dx, sep, seed=1, coherence=1.0)
    np.testing.assert_allclose(same[1], same[0], atol=1e-12 * np.abs(same[0]).max())
    with pytest.raises(SuspoptError, match="separation"):
        two_track_profile(ROAD, 500.0, dx, -1.0)


# ------------------------------------------------------------------ through the engine (so.*)
def test_public_entry_points_take_the_full_car(car):
    """so.rms / seat_exposure on a FullCar: the modal path with the road's coherence."""
    from suspopt.metrics.iso2631 import weighting_magnitude_squared
    from suspopt.spectra.engine import default_rule

    seat = so.Seat(mass=80.0, stiffness=50000.0, damping=1000.0, position=0.3, height=0.6,
                   lateral_position=0.35)
    fc = _full(car, seat=seat, front_track=1.55, rear_track=1.53)
    v = 80 / 3.6
    got = so.rms(fc, ROAD, v, "seat_accel_y", weighting="Wd")
    rule = default_rule(fc, v)
    w2 = weighting_magnitude_squared("Wd", rule.omega / (2 * np.pi))
    ref = modal.mean_squares(fc, ROAD, v, rule.omega, rule.weights, outputs=("seat_accel_y",),
                             weight_squared={"seat_accel_y": w2})["seat_accel_y"]
    assert got == pytest.approx(np.sqrt(float(ref)), rel=1e-12) and got > 0.05
    ex = so.seat_exposure(fc, ROAD, v)
    assert ex.a_w["y"] == pytest.approx(got, rel=1e-12)
    k_a = {"z": ex.a_w["z"], "x": 1.4 * ex.a_w["x"], "y": 1.4 * ex.a_w["y"]}
    assert ex.binding == max(k_a, key=k_a.get) and ex.value == pytest.approx(max(k_a.values()))
    batch = fc.replace(front_track=np.array([1.45, 1.6]))
    speeds = np.array([15.0, 25.0])[:, None]
    grid = so.half_car_grid(15.0, float(fc.wheelbase))   # one rule for all four
    table = so.rms(batch, ROAD, speeds, "seat_accel_y", grid=grid)
    for i, s in enumerate(speeds[:, 0]):
        for j, t in enumerate((1.45, 1.6)):
            one = so.rms(fc.replace(front_track=t), ROAD, s, "seat_accel_y", grid=grid)
            assert table[i, j] == pytest.approx(one, rel=1e-12)
    with pytest.raises(SuspoptError, match="seat_accel_y.*seat"):
        so.rms(_full(car), ROAD, v, "seat_accel_y", weighting="Wd")


def test_response_psd_integrates_to_the_mean_square(car):
    """so.response_psd of a two-track model carries the road's coherence: its sum on a rule
    is so.mean_square on that rule."""
    fc = _full(car, seat=SEAT, front_track=1.55, rear_track=1.53)
    grid = so.half_car_grid(SPEED, float(fc.wheelbase))
    psd = so.response_psd(fc, ROAD, SPEED, ("roll_accel", "heave_accel"), grid.omega / (2 * np.pi))
    ms = so.mean_square(fc, ROAD, SPEED, ("roll_accel", "heave_accel"), grid=grid)
    for k in ms:
        assert float(np.sum(psd[k] * grid.weights)) == pytest.approx(ms[k], rel=1e-10)


def test_sweep_of_the_full_car_uses_the_road_coherence(car):
    """so.sweep of a two-track model: every row equals so.rms of its design on the same
    rule, with the road's coherence between the tracks (a sweep that took gamma = 1 gave
    the identical-tracks answer: no roll and no lateral seat motion); a swept track width
    takes the separation, hence gamma, per design (tests/test_geometry_sweep.py)."""
    seat = so.Seat(mass=80.0, stiffness=50000.0, damping=1000.0, position=0.3, height=0.6,
                   lateral_position=0.35)
    fc = _full(car, seat=seat, front_track=1.55, rear_track=1.53)
    grid = so.half_car_grid(15.0, float(fc.wheelbase))
    dampers = np.array([1500.0, 3000.0])
    df = so.sweep(fc, road=ROAD, speed=[15.0, 25.0], output=("seat_accel_y", "roll_accel"),
                  grid=grid, front_damping=dampers, progress=False)
    assert len(df) == 4
    for d in dampers:   # each design at both speeds in one so.rms call
        rows = df[df["front_damping"] == d]
        for out in ("seat_accel_y", "roll_accel"):
            ref = so.rms(fc.replace(front_damping=d), ROAD, rows["speed"].to_numpy(), out,
                         grid=grid)
            assert rows[f"{out}_rms"].to_numpy() == pytest.approx(ref, rel=1e-9)
            assert np.all(ref > 0)
    tracks = so.sweep(fc, road=ROAD, speed=15.0, output=("seat_accel_y",), grid=grid,
                      front_track=np.array([1.4, 1.6]), progress=False)
    for _, row in tracks.iterrows():   # the separation, hence gamma, per design
        ref = so.rms(fc.replace(front_track=row["front_track"]), ROAD, np.array([15.0]),
                     "seat_accel_y", grid=grid)   # the speed as the sweep's array
        assert row["seat_accel_y_rms"] == pytest.approx(float(ref[0]), rel=1e-12)


def test_a_full_car_pickles_by_its_fields(car):
    """A FullCar's dynamics are a jitted function, which plain pickle refuses; the car
    pickles by its fields and comes back the same car (multiprocessing, joblib, a file):
    the same fields, seat kind and rms, also for a batch and for a car without a seat."""
    import pickle

    seated = _full(car, seat=SEAT).replace(front_damping=np.array([1500.0, 3000.0]))
    for fc in (seated, _full(car)):
        back = pickle.loads(pickle.dumps(fc))
        assert isinstance(back, FullCar) and back.seat_kind == fc.seat_kind
        assert back.shape == fc.shape
        for k, v in fc.as_dict().items():
            assert (v is None and back.as_dict()[k] is None) or np.array_equal(
                back.as_dict()[k], v), k
        np.testing.assert_array_equal(so.rms(back, ROAD, SPEED, "heave_accel"),
                                      so.rms(fc, ROAD, SPEED, "heave_accel"))
