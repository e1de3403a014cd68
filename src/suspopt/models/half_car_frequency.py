"""The half car's frequency response H(j omega) and |H|^2 with the wheelbase delay.

H(j omega) = (N_f(j omega) + N_r(j omega) e^{-j omega tau}) / Delta(j omega), tau = L / v
(the exact polynomials of :func:`suspopt.models.half_car.polynomial_coefficients`), each
polynomial evaluated at s = j omega by Horner's rule in real arithmetic, for every
frequency at once.
"""

from __future__ import annotations

import numpy as np

from .._jax import is_tracer, jax, jit, jnp, x64
from ..errors import SuspoptError, check_finite, check_positive
from .half_car import HalfCar, check_half_car, check_half_car_output, polynomial_coefficients

__all__ = ["half_car_polynomials", "half_car_response", "half_car_gain_squared"]


def _horner_jw(coeffs, omega):
    """Re and Im of sum_k c_k (j omega)^k: Horner in y = -omega^2 on even and odd parts.

    ``coeffs`` (..., K) broadcasting with ``omega`` after a trailing-axis insert.
    """
    y = -omega * omega
    n = coeffs.shape[-1]
    even = [coeffs[..., k] for k in range(0, n, 2)]
    odd = [coeffs[..., k] for k in range(1, n, 2)]

    def horner(cs):
        acc = jnp.zeros_like(y)
        for c in reversed(cs):
            acc = acc * y + c[..., None]
        return acc

    return horner(even), omega * horner(odd) if odd else jnp.zeros_like(y)


def _expand(x, ndim):
    x = jnp.asarray(x, dtype=jnp.float64)
    return x.reshape(x.shape + (1,) * ndim)


def _parts(coeffs, wheelbase, omega_flat, speed):
    """(Re, Im) of N_front, of N_rear exp(-j omega tau), and of Delta on a flat omega axis."""
    delta, nf, nr = coeffs
    tau = _expand(wheelbase / speed, 1)
    fr, fi = _horner_jw(nf, omega_flat)
    rr, ri = _horner_jw(nr, omega_flat)
    dr, di = _horner_jw(delta, omega_flat)
    c, s = jnp.cos(omega_flat * tau), jnp.sin(omega_flat * tau)
    return (fr, fi), (rr * c + ri * s, ri * c - rr * s), (dr, di)


@jit
def _response_kernel(coeffs, wheelbase, omega_flat, speed):
    (fr, fi), (rr, ri), (dr, di) = _parts(coeffs, wheelbase, omega_flat, speed)
    return (fr + rr + 1j * (fi + ri)) / (dr + 1j * di)


@jit
def _gain_kernel(coeffs, wheelbase, omega_flat, speed):
    (fr, fi), (rr, ri), (dr, di) = _parts(coeffs, wheelbase, omega_flat, speed)
    re, im = fr + rr, fi + ri
    return (re * re + im * im) / (dr * dr + di * di)


#: The traced (grad/vmap) path: one compiled graph rather than many eager operations.
_coefficients_jit = jit(polynomial_coefficients, static_argnames="output")


def _numpy_unless_traced(value, *trees):
    """numpy for concrete inputs; the jax value inside jit/grad (differentiable)."""
    if any(is_tracer(x) for t in trees for x in jax.tree_util.tree_leaves(t)):
        return value
    return np.asarray(value)


def _prepare(hc, f_hz, output, speed):
    """Validated (hc, omega [rad/s], speed) for the response entry points (numpy where
    concrete, jax under a trace)."""
    check_half_car(hc)
    check_half_car_output(hc, output)
    if not is_tracer(speed):
        check_positive("speed", speed, " [m/s]")
    if not is_tracer(f_hz):
        check_finite("f_hz", f_hz, " [Hz]")
        if np.any(np.asarray(f_hz) < 0):
            raise SuspoptError("f_hz must be >= 0 [Hz]")
    # numpy for concrete values: the same numbers as jax's, without an eager dispatch
    xf, xv = (jnp if is_tracer(f_hz) else np), (jnp if is_tracer(speed) else np)
    omega = 2.0 * np.pi * xf.asarray(f_hz, dtype=xf.float64)
    return hc, omega, xv.asarray(speed, dtype=xv.float64)


def _call(kernel, hc, f_hz, output, speed):
    hc, omega, v = _prepare(hc, f_hz, output, speed)
    concrete = not any(is_tracer(x) for x in jax.tree_util.tree_leaves(hc))
    coeffs = (polynomial_coefficients if concrete else _coefficients_jit)(hc, output)
    xp = np if concrete else jnp
    out = kernel(coeffs, xp.asarray(hc.wheelbase, dtype=xp.float64), omega.reshape(-1), v)
    out = out.reshape(out.shape[:-1] + omega.shape)
    return _numpy_unless_traced(out, hc, f_hz, speed)


@x64
def half_car_response(hc: HalfCar, f_hz, output: str, speed):
    """Frequency response H(j omega) of ``output`` to the road, the wheelbase delay included.

    H(s) = H_front(s) + H_rear(s) exp(-s L / v), each a ratio of polynomials
    whose coefficients (:func:`polynomial_coefficients`) are computed once per
    design and evaluated at s = j 2 pi f for all frequencies (no matrix inverse
    or solve per frequency).  Jitted, batched, differentiable (inside
    ``jax.grad``/``jit`` it returns the jax value).

    Parameters
    ----------
    hc : HalfCar
        Parameters [SI]; any field may be an array (a batch).
    f_hz : array_like
        Frequencies [Hz], >= 0.
    output : str
        One of :data:`HALF_CAR_OUTPUTS` (seat outputs need a seat).
    speed : float or array
        Vehicle speed v [m/s], > 0 (broadcasts with the batch).

    Returns
    -------
    complex ndarray, shape ``broadcast(hc.shape, speed) + np.shape(f_hz)``
        Output unit (:data:`HALF_CAR_OUTPUTS`) per metre of road displacement
        at the front wheel.
    """
    return _call(_response_kernel, hc, f_hz, output, speed)


@x64
def half_car_gain_squared(hc: HalfCar, f_hz, output: str, speed):
    """|H(j omega)|^2 of :func:`half_car_response` in real arithmetic (a mean square's kernel).

    |N_f + N_r e^{-j omega tau}|^2 / |Delta|^2 from the real and imaginary
    parts of each polynomial (Horner in -omega^2), tau = L / v; same shapes,
    arguments and differentiability as :func:`half_car_response`.  Units: the
    square of the output's per metre of road.
    """
    return _call(_gain_kernel, hc, f_hz, output, speed)


@x64
def half_car_polynomials(hc: HalfCar, output: str):
    """Coefficients (Delta, N_front, N_rear) of ``output`` as numpy arrays.

    Ascending powers of s [rad/s], shape ``hc.shape + (K,)``, all scaled so
    that Delta(0) = 1; H(s) = (N_front + N_rear exp(-s L / v)) / Delta.
    Degrees: Delta 2n with n = 4 coordinates (no or a rigid seat) or 5 (a
    compliant seat).  Computed by exact polynomial arithmetic on the factored
    forms of the module docstring (see there).
    """
    check_half_car(hc)
    check_half_car_output(hc, output)
    return tuple(np.asarray(c) for c in polynomial_coefficients(hc, output))

