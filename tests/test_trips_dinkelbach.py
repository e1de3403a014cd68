"""Dinkelbach's least daily value (trips.lagrangian.lowest_ratio): it terminates with a
bounded number of model calls, and its lower bound is proven whether or not the
iteration converged.

Oracle: a synthetic per-kind response a_k^2(v) = A_k v^e_k (exact power laws; slope
range [e_k, e_k], no drops), whose least time-weighted mean over the speed box is found
by a dense scan of the plans (one kind: R = a^2 of its one speed)."""

import numpy as np
import pytest

from suspopt.trips.lagrangian import KindGrid, lowest_ratio


class PowerLaws:
    """a_k^2(v) = A_k v^e_k; counts the speeds it evaluates and refuses past a budget
    (the unbounded bisection of a flat Lagrangian evaluated 2^k cells a round)."""

    def __init__(self, amp, exp, budget=2_000_000):
        self.amp, self.exp, self.budget, self.evaluated = (np.asarray(amp, float),
                                                           np.asarray(exp, float), budget, 0)

    def evaluate(self, rows, x):
        self.evaluated += np.size(x)
        if self.evaluated > self.budget:
            raise RuntimeError(f"{self.evaluated} speeds evaluated: the proof does not stop")
        a2 = self.amp[rows][:, None] * np.exp(self.exp[rows][:, None] * x)
        return a2, self.exp[rows][:, None] * a2

    def slope_range(self, rows):
        return self.exp[rows], self.exp[rows]

    def drops(self, rows, xa, xb):
        return np.zeros(np.shape(xa))


def _grid(resp, v_lo, v_hi, m=256):
    rows = np.arange(len(resp.amp))
    return KindGrid.build(resp, rows, np.log(np.full(rows.size, v_lo)),
                          np.log(np.full(rows.size, v_hi)), m)


@pytest.mark.parametrize("power", [1, 2])
def test_a_speed_independent_response_terminates(power):
    """a^2 independent of speed (waviness 1): at Dinkelbach's fixed point every
    Lagrangian h = e^(-x) (a^2 - R) is 0 up to rounding; the proof bisected every cell
    for 40 rounds (2^40 cells: tests/test_trips_opt.py::test_flat_road_limit_infeasible
    hung > 4 min).  Now: a few thousand model evaluations, R exact, bound within 1e-9."""
    resp = PowerLaws([0.7, 0.7], [0.0, 0.0])
    kg = _grid(resp, 0.03, 30.0)
    w = np.array([2.0, 5.0])
    _x, r, r_lo, converged = lowest_ratio(resp, kg, power, w)
    want = 0.7 ** power
    assert converged
    assert r == pytest.approx(want, rel=1e-14)
    assert want * (1 - 1e-9) <= r_lo <= want * (1 + 1e-12)
    assert resp.evaluated < 20_000


@pytest.mark.parametrize("iters", [0, 1, 2, 40])
def test_the_bound_holds_at_the_iteration_cap(iters):
    """One kind with a^2 = v^-1 on 1-30 m/s: least R = 1/30 at the top speed.  Stopped
    after ``iters`` steps, R reached is a plan's value and the lower bound is below the
    least R (the bound divided the proven F <= 0 by the longest trip, T_max: from the
    slowest plan it claimed R >= 0.75, above the least R 1/30: a false proof)."""
    resp = PowerLaws([1.0], [-1.0])
    kg = _grid(resp, 1.0, 30.0)
    _x, r, r_lo, converged = lowest_ratio(resp, kg, 1, np.array([3.0]), iters=iters)
    least = 1.0 / 30.0
    assert r >= least * (1 - 1e-12)
    assert r_lo <= least * (1 + 1e-12)
    if converged:
        assert r == pytest.approx(least, rel=1e-9) and r_lo == pytest.approx(least, rel=1e-9)


def test_two_kinds_against_a_scan():
    """Two kinds (a^2 falling and rising with speed): R reached and its proven bound
    bracket the least time-weighted mean of a dense scan of the plans."""
    resp = PowerLaws([2.0, 0.05], [-0.5, 1.5])
    kg = _grid(resp, 1.0, 30.0)
    w = np.array([10.0, 4.0])
    _x, r, r_lo, converged = lowest_ratio(resp, kg, 1, w)
    v = np.exp(np.linspace(0.0, np.log(30.0), 1201))
    v1, v2 = v[:, None], v[None, :]
    tau1, tau2 = w[0] / v1, w[1] / v2
    ratio = (tau1 * 2.0 * v1 ** -0.5 + tau2 * 0.05 * v2 ** 1.5) / (tau1 + tau2)
    scan = float(ratio.min())
    assert converged
    assert r_lo <= scan * (1 + 1e-12)
    assert r <= scan * (1 + 1e-6)
    assert r_lo >= r * (1 - 1e-8)
