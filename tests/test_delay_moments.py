"""The moment-form sweep kernel (spectra/delay_moments.py) for any model with delayed
transfer polynomials: a three-wheel model registers its polynomials, gets the kernel by
capability, and its rows equal the generic modal path's rms of the same dynamics (an
independent oracle: eigen-decomposition, no polynomials), with fixed lags and with a lag
swept per design."""

import numpy as np
import pytest

import suspopt as so
from suspopt._jax import float64, jnp
from suspopt.models.closed_forms import DelayedPolynomials, register_polynomials
from suspopt.models.linear import register_model
from suspopt.spectra.delay_moments import DelayMomentKernel, moment_polynomials
from suspopt.spectra.polynomial import gain_parts

ROAD = so.PowerLawRoad(4e-6, 2.5)
SPEEDS = [8.0, 20.0]
FIELDS = {"mass": so.Field(400.0, "kg"),
          **{f"k{i}": so.Field(20000.0 + 3000.0 * i, "N/m") for i in (1, 2, 3)},
          **{f"c{i}": so.Field(1200.0 + 300.0 * i, "Ns/m") for i in (1, 2, 3)},
          "lag_2": so.Field(1.1, "m", bounds=(0.1, 10.0)),
          "lag_3": so.Field(2.3, "m", bounds=(0.1, 10.0))}


def _trike(p):
    """A body (heave only) on three spring-damper wheels: m z'' + C z' + K z =
    sum_i k_i z_ri + c_i z_ri'."""
    k = jnp.stack([p["k1"], p["k2"], p["k3"]])
    c = jnp.stack([p["c1"], p["c2"], p["c3"]])
    return so.SecondOrder(mass=jnp.reshape(p["mass"], (1, 1)),
                          damping=jnp.reshape(jnp.sum(c), (1, 1)),
                          stiffness=jnp.reshape(jnp.sum(k), (1, 1)),
                          road_stiffness=k[None, :], road_damping=c[None, :],
                          outputs={"body_accel": so.Output("m/s^2", acceleration=[1.0]),
                                   "body_disp": so.Output("m", displacement=[1.0])})


class Trike(so.LinearModel):
    """The same model with its exact polynomials registered (its replace keeps the class)."""

    def replace(self, **values):
        m = super().replace(**values)
        obj = object.__new__(Trike)
        obj.__dict__.update(m.__dict__)
        return obj


register_model(Trike)


def _coefficients(m, outputs):
    """(Delta, N_1, N_2, N_3) in ascending powers of s: Delta = m s^2 + C s + K, the body
    displacement's N_i = k_i + c_i s, its acceleration's s^2 N_i."""
    v = {n: jnp.asarray(getattr(m, n), dtype=jnp.float64) for n in FIELDS}
    shape = jnp.broadcast_shapes(*(x.shape for x in v.values()))
    b = {n: jnp.broadcast_to(x, shape) for n, x in v.items()}
    zero = jnp.zeros(shape)
    delta = jnp.stack([b["k1"] + b["k2"] + b["k3"], b["c1"] + b["c2"] + b["c3"], b["mass"]],
                      axis=-1)
    out = []
    for o in outputs:
        lead = (zero, zero) if o == "body_accel" else ()
        out.append((delta,) + tuple(jnp.stack(lead + (b[f"k{i}"], b[f"c{i}"]), axis=-1)
                                    for i in (1, 2, 3)))
    return tuple(out)


def _poly(c, s):
    """sum_k c_k s^k of ascending coefficients."""
    return np.polyval(np.asarray(c)[::-1], s)


def _response(m, f_hz, output, speed):
    s = 2j * np.pi * np.asarray(f_hz)
    (delta, *nums), = _coefficients(m, (output,))
    return sum(_poly(n, s) * np.exp(-s * x / speed)
               for n, x in zip(nums, _lags(m), strict=True)) / _poly(delta, s)


def _lags(m):
    return (0.0, m.lag_2, m.lag_3)


register_polynomials(Trike, DelayedPolynomials(
    coefficients=_coefficients, lags=_lags,
    undamped_matrices=lambda m: (np.reshape(np.asarray(m.mass, dtype=float), (-1, 1, 1)),
                                 np.reshape(np.asarray(m.k1 + m.k2 + m.k3, dtype=float),
                                            (-1, 1, 1))),
    seat_axes={"z": ("body_accel", "Wk", 1.0)},
    output_units=lambda m: {"body_accel": "m/s^2", "body_disp": "m"},
    response=_response,
    gain_squared=lambda m, f, o, v: np.abs(_response(m, f, o, v)) ** 2,
    label="the trike"))


def _wheels(lag_2, lag_3):
    return [so.Wheel(position=0.0), so.Wheel(position=-lag_2), so.Wheel(position=-lag_3)]


TRIKE = Trike(_trike, FIELDS, _wheels(1.1, 2.3), name="trike")


def _oracle(row, axes, grid, output):
    """rms of the row's design through the generic modal path (a plain LinearModel)."""
    values = {n: float(row[n]) for n in axes}
    lags = (values.get("lag_2", 1.1), values.get("lag_3", 2.3))
    plain = so.LinearModel(_trike, FIELDS, _wheels(*lags), name="plain", values=values)
    return so.rms(plain, ROAD, float(row["speed"]), output, grid=grid)


@pytest.mark.parametrize("axes, fixed", [
    (dict(c1=[600.0, 2400.0], k3=[15e3, 40e3]), True),
    (dict(lag_3=[1.8, 2.9], c2=[900.0, 3000.0]), False)])
def test_three_wheel_rows_equal_the_modal_oracle(axes, fixed):
    plan = so.sweep_plan(TRIKE, ROAD, SPEEDS, **axes)
    assert isinstance(plan.kernel, DelayMomentKernel)
    assert plan.kernel.pairs == ((0, 1), (0, 2), (1, 2))
    assert plan.kernel.fixed is fixed
    df = so.sweep(TRIKE, ROAD, SPEEDS, progress=False, **axes)
    assert len(df) == 8
    for i in range(len(df)):
        row = df.iloc[i]
        for o in ("body_accel", "body_disp"):
            assert row[f"{o}_rms"] == pytest.approx(_oracle(row, axes, plan.grid, o),
                                                    rel=1e-9)


def test_moment_polynomials_equal_the_gain_at_the_nodes():
    """A + sum C cos - omega D sin of the moment polynomials in x = omega^2 equals |H|^2
    |Delta|^2 from Horner's rule (spectra.polynomial.gain_parts, two inputs) for every
    pair of a three-input output."""
    with float64():   # the package's entry points run in float64; internals called bare
        coeffs = _coefficients(TRIKE, ("body_accel",))
        a, cross = moment_polynomials(coeffs)
        omega = np.array([0.7, 3.0, 11.0, 40.0])
        x = omega ** 2
        tau = np.array([0.0, 0.13, 0.29])
        h = sum(_poly(n, 1j * omega) * np.exp(-1j * omega * t)
                for n, t in zip(coeffs[0][1:], tau, strict=True))
        pairs = ((0, 1), (0, 2), (1, 2))
        value = _poly(a[0], x)
        for (i, k), (c, d) in zip(pairs, cross, strict=True):
            dt = tau[k] - tau[i]
            value = value + _poly(c[0], x) * np.cos(omega * dt) - \
                omega * _poly(d[0], x) * np.sin(omega * dt)
        np.testing.assert_allclose(value, np.abs(h) ** 2, rtol=1e-12)
        # one pair alone: C / |Delta|^2 is gain_parts' C_re
        two = (coeffs[0][0], coeffs[0][1], coeffs[0][2])
        _, c_re, _ = gain_parts(two, jnp.asarray(omega))
        delta2 = np.abs(_poly(coeffs[0][0], 1j * omega)) ** 2
        np.testing.assert_allclose(_poly(cross[0][0][0], x) / delta2,
                                   c_re, rtol=1e-12)
