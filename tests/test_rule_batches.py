"""Flagged designs re-integrated in batches give the values of one design a call, bit for bit.

The flagged (sharp) designs of a batch are each integrated on a refined rule of their own
(:func:`suspopt.spectra.kernel.refined_grid`, :func:`suspopt.spectra.polynomial_resolution.
refined_delay_grid`); :mod:`suspopt.spectra.rule_batches` evaluates those of one node
count together.  The oracle is the same design alone (a batch of one goes one design a
call): every mean square must be the same float64, not merely close, since the report's
numbers must not move.  XLA orders a sum over the nodes by the shape it reduces, so a
(B, N) reduction can differ from a (N,) one in the last bits: these tests fail when the
batched path loses that.
"""

import numpy as np
import pytest

import suspopt as so
from suspopt._jax import jax, jnp
from suspopt.spectra.kernel import refined_grid, unresolved_designs
from suspopt.spectra.polynomial import coefficients, polynomial_rule
from suspopt.spectra.polynomial_resolution import flagged_designs
from suspopt.spectra.rule_batches import LOOP_CAPACITY, MIN_BATCH, design_loop

OUT3 = ("sprung_accel", "tyre_force", "travel")
HALF = ("pitch_accel", "seat_accel_z", "seat_accel_x")


def bits(x):
    return np.asarray(x, dtype=np.float64).tobytes()


def _row_sum(model, road, speed, omega, weights):
    """A one-design kernel with a reduction over the nodes (the kernels' pattern)."""
    g = jnp.cos(omega * model[0]) ** 2 * road / (1.0 + (omega / speed) ** 2)
    return (jnp.sum(g * weights), jnp.sum(g * g * weights * model[1]))


_loop = design_loop(_row_sum)
_one = jax.jit(_row_sum)


@pytest.mark.parametrize("n", [256, 1024])
def test_the_loop_kernel_reduces_each_row_as_one_design_alone(n):
    rng = np.random.default_rng(n)
    omega = rng.uniform(0.5, 300.0, (LOOP_CAPACITY, n))
    weights = rng.uniform(0.0, 1.0, (LOOP_CAPACITY, n))
    model = (rng.uniform(0.01, 0.1, LOOP_CAPACITY), rng.uniform(1.0, 2.0, LOOP_CAPACITY))
    speeds = rng.uniform(1.0, 30.0, LOOP_CAPACITY)
    count = LOOP_CAPACITY - 5                       # a part chunk: the rest stays zero
    with jax.enable_x64(True):
        got = [np.asarray(v) for v in _loop(model, speeds, None, 0.7, omega, weights, count)]
        for i in range(count):
            alone = _one((model[0][i], model[1][i]), 0.7, speeds[i], omega[i], weights[i])
            assert [bits(v[i]) for v in got] == [bits(a) for a in alone], i
    assert all(np.all(v[count:] == 0.0) for v in got)


def _sharp_corners():
    """Quarter-car designs flagged by the default rule (soft dampers on a range of springs;
    only those: an unflagged design's value is the batch kernel's, which a batch of one
    need not reproduce)."""
    front = so.reference_car().corner("front")
    ks, ds = np.meshgrid(np.linspace(9000.0, 60000.0, 7), np.linspace(60.0, 900.0, 7),
                         indexing="ij")
    qc = front.replace(spring_stiffness=ks.ravel(), damping=ds.ravel())
    grid = so.FrequencyGrid.default()
    band = (2 * np.pi * grid.band[0], 2 * np.pi * grid.band[1])
    bad = np.asarray(unresolved_designs(qc, grid.log_omega, band,
                                        widths=grid.peak_half_widths))
    return qc.replace(spring_stiffness=ks.ravel()[bad], damping=ds.ravel()[bad])


def test_quarter_car_flagged_batch_equals_one_design_a_call():
    qc = _sharp_corners()
    sizes = [refined_grid(qc.replace(spring_stiffness=float(qc.spring_stiffness[j]),
                                     damping=float(qc.damping[j])), so.FrequencyGrid.default()
                          ).size for j in range(qc.shape[0])]
    counts = {n: sizes.count(n) for n in set(sizes)}
    assert max(counts.values()) >= MIN_BATCH  # the loop kernel's path
    road = so.reference_route().segments[0].road
    speed = np.linspace(3.0, 40.0, qc.shape[0])
    batch = so.mean_square(qc, road, speed, OUT3, weighting="Wk")
    for j in range(qc.shape[0]):
        one = so.mean_square(qc.replace(spring_stiffness=float(qc.spring_stiffness[j]),
                                        damping=float(qc.damping[j])), road, float(speed[j]),
                             OUT3, weighting="Wk")
        assert [bits(batch[k][j]) for k in OUT3] == [bits(one[k]) for k in OUT3], j


def test_quarter_car_batched_roads_equal_one_design_a_call():
    qc = _sharp_corners()
    rows = np.arange(MIN_BATCH)
    qc = qc.replace(spring_stiffness=qc.spring_stiffness[rows], damping=qc.damping[rows])
    road = so.PowerLawRoad(severity=np.linspace(1e-6, 5e-5, rows.size),
                           waviness=np.linspace(1.8, 3.0, rows.size))
    batch = so.mean_square(qc, road, 12.0, "travel")
    for j in range(rows.size):
        one = so.mean_square(qc.replace(spring_stiffness=float(qc.spring_stiffness[j]),
                                        damping=float(qc.damping[j])),
                             so.PowerLawRoad(severity=float(road.severity[j]),
                                             waviness=float(road.waviness[j])), 12.0, "travel")
        assert bits(batch[j]) == bits(one), j


def test_half_car_flagged_batch_equals_one_design_a_call():
    seated = so.reference_car().half_car(seat=so.Seat.from_frequency(70.0, 4.0, 0.3,
                                                                     height=0.5))
    kf, kr = (k.ravel() for k in np.meshgrid(np.linspace(15000.0, 60000.0, 6),
                                             np.linspace(15000.0, 60000.0, 6)))
    batch = seated.replace(front_spring_stiffness=kf, rear_spring_stiffness=kr)
    road = so.reference_route().segments[0].road
    grid = polynomial_rule(batch, 22.0, None)
    _, sharp = flagged_designs(coefficients(batch, HALF)[0][0], grid, batch)
    kf, kr = kf[sharp], kr[sharp]  # the re-integrated designs only (see _sharp_corners)
    assert kf.size >= MIN_BATCH  # the loop kernel's path
    # a (F, 1) batch: its Delta rows, whose poles place each refined rule, are those of each
    # design alone (numpy's stacked vector-matrix products), unlike a (F,) batch's
    batch = seated.replace(front_spring_stiffness=kf[:, None], rear_spring_stiffness=kr[:, None])
    weighting = {"seat_accel_z": "Wk", "seat_accel_x": "Wd"}
    many = {k: v[:, 0] for k, v in so.mean_square(batch, road, 22.0, HALF,
                                                  weighting=weighting).items()}
    for j in range(kf.size):
        one = so.mean_square(seated.replace(front_spring_stiffness=float(kf[j]),
                                            rear_spring_stiffness=float(kr[j])),
                             road, 22.0, HALF, weighting=weighting)
        assert [bits(many[k][j]) for k in HALF] == [bits(one[k]) for k in HALF], j
