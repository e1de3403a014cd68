"""The moment form of the mean square (spectral.mean_squares) against the direct sum of PSDs."""
import numpy as np
from hypothesis import assume, given
from hypothesis import strategies as st

import suspopt as so
from suspopt._jax import float64, jnp
from suspopt.spectra.kernel import mean_squares, psd_kernel

OUTS = ("sprung_accel", "travel", "tyre_force", "sprung_disp", "unsprung_disp")
GRID = so.FrequencyGrid.default()
OMEGA, WEIGHTS = GRID.omega, GRID.weights  # numpy float64: the kernels run under float64()


def _direct(qc, road, speed, weighting):
    return [np.asarray(jnp.sum(g * WEIGHTS, axis=-1))
            for g in psd_kernel(qc, road, speed, OMEGA, OUTS, weighting)]


def _assert_close(qc, road, speed, weighting=None, rtol=1e-11):
    with float64():  # kernels, not entry points: the caller provides the float64 context
        got = mean_squares(qc, road, speed, OMEGA, WEIGHTS, OUTS, weighting)
        want = _direct(qc, road, speed, weighting)
    for name, g, w in zip(OUTS, got, want, strict=True):
        g = np.asarray(g)
        assert g.shape == w.shape, name
        np.testing.assert_allclose(g, w, rtol=rtol, atol=0, err_msg=name)


@given(m_s=st.floats(100.0, 1000.0), m_u=st.floats(15.0, 120.0),
       c_s=st.floats(5e3, 2e5), d_s=st.floats(0.0, 2e4), c_t=st.floats(5e4, 8e5),
       d_t=st.floats(0.0, 2e3), w=st.floats(1.5, 3.5), v=st.floats(1.0, 40.0))
def test_moment_form_equals_direct_sum(m_s, m_u, c_s, d_s, c_t, d_t, w, v):
    # With no damping at all (d_s = d_t = 0) both sums run over a pole on the axis and
    # round differently (seen: 1e-10 relative); the entry points return inf there
    # (test_model.py), so the kernels' agreement is asked of damped designs only.  Their
    # rounding differs by about 1 / zeta: at 1 N s/m of damping in all (zeta ~ 5e-4) up to
    # 1.1e-11 was seen (a hypothesis example that failed at random), at >= 10 N s/m at most
    # 1e-12 in 400 random designs, so the designs here have at least 10 N s/m.
    assume(d_s + d_t >= 10.0)
    qc = so.QuarterCar(sprung_mass=m_s, unsprung_mass=m_u, spring_stiffness=c_s, damping=d_s,
                       tyre_stiffness=c_t, tyre_damping=d_t)
    _assert_close(qc, so.PowerLawRoad(1e-5, w), v, "Wk")


def test_batched_designs_roads_speeds_and_tyre(front):
    d = np.linspace(0.0, 9000.0, 7)
    design = front.replace(spring_stiffness=np.array([15400.0, 61600.0])[:, None],
                           damping=d[None, :])
    road = so.PowerLawRoad(10e-6, 2.5)
    _assert_close(design, road, 80 / 3.6)                              # matrix-product path
    _assert_close(design, road, np.array([5.0, 30.0])[:, None], "Wk")  # batched speed
    _assert_close(design, so.PowerLawRoad(np.array([1e-6, 1e-4])[:, None],
                                          np.array([2.0, 3.0])[:, None]), 20.0)
    _assert_close(design.replace(tyre_damping=np.array([0.0, 500.0])[:, None]), road, 20.0)
    table = so.TabulatedRoad([0.01, 0.1, 1.0, 10.0], [1e-3, 1e-5, 1e-8, 1e-11])
    _assert_close(design, table, 20.0, "Wk")
