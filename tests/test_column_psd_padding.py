"""The generic engine's road columns on a padded size (spectra/engine.py, issue 19: calls
of many speed and node counts share one compile): each value is the unpadded compiled
call's, bit for bit (the columns are elementwise in speed and frequency)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import suspopt as so
from suspopt.spectra import engine

WEIGHTINGS = ("Wk", None, "Wd", "Wd")


@pytest.mark.parametrize("speeds, nodes, scalar_weights", [
    ((88,), 1024, False), ((1,), 512, False), ((), 300, True), ((3, 5), 257, False)])
def test_padded_columns_equal_unpadded_bit_for_bit(speeds, nodes, scalar_weights):
    rng = np.random.default_rng(nodes)
    road = so.PowerLawRoad(severity=float(rng.uniform(1e-6, 1e-4)),
                           waviness=float(rng.uniform(1.5, 3.5)))
    v = rng.uniform(2.0, 45.0, speeds)
    omega = np.sort(rng.uniform(0.3, 500.0, nodes))
    weights = 1.0 if scalar_weights else rng.uniform(0.0, 2.0, nodes)
    with jax.enable_x64(True):
        got = engine.column_psd(road, v, omega, weights, WEIGHTINGS)
        want = np.asarray(engine._column_psd(road, jnp.asarray(v), omega, weights,
                                             WEIGHTINGS))
    assert isinstance(got, np.ndarray)           # the padded path was taken
    assert got.shape == want.shape == speeds + (len(WEIGHTINGS), nodes)
    assert got.dtype == np.float64
    assert np.array_equal(got, want)
