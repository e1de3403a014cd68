"""Mean squares, rms, PSDs and seat exposure of the half car (issue 10, "one engine").

The half car's responses carry the wheelbase delay tau = L / v
(:mod:`suspopt.models.half_car`)::

    H(j omega) = (N_f + N_r e^{-j omega tau}) / Delta
    |H|^2 = (|N_f|^2 + |N_r|^2 + 2 Re(N_f conj(N_r) e^{j omega tau})) / |Delta|^2

and a mean square is the report's Eq. 26 with that gain::

    E[y^2] = sum_i |W(omega_i)|^2 |H_y(j omega_i)|^2 G_zr(omega_i; v) w_i

The cross term oscillates with period 2 pi / tau in omega (v / L in f): at
1 m/s and L = 2.7 m about 135 periods over 0.1-50 Hz, which the quarter car's
256-node :meth:`~suspopt.spectra.grid.FrequencyGrid.default` cannot follow.
:func:`half_car_grid` is the half car's default rule: the default rule's
graded log panels, each cut into equal pieces in omega so that no piece spans
more than :data:`PHASE_PER_PANEL` radians of omega tau (Gauss-Legendre with 16
nodes integrates e^{j kappa x} on [-1, 1] to ~1e-15 for kappa <= 4, i.e.
8 rad a panel; Davis & Rabinowitz, Methods of Numerical Integration, 2nd ed.,
1984, sec. 2.7), padded with zero-weight nodes to a multiple of 64 (few
compiled shapes).  At high speed it is the quarter car's default rule.

Measured accuracy (tests/test_half_car_spectral.py; the reference is a
Gauss-Legendre rule of ~25 000 nodes on panels of <= 0.5 rad phase and <= 0.01
in ln f, checked against scipy.integrate.quad): over speeds 1-40 m/s, power-law
roads 2 <= w <= 3, every output (seat included, weighted and unweighted) and
dynamic indices 0.8-1.2, no seat, a 4 Hz seat and a lightly damped 1.5 Hz seat
near the front axle, and the corners of the front/rear spring (15-62 kN/m) and
damper (1-9 kNs/m) box, the worst relative error of the mean square is 1.7e-9
(5.26 m/s, w = 2, Wk-weighted seat_accel_z, 4 Hz seat, dynamic index 0.8, front
62 kN/m and 1 kNs/m, rear 15 kN/m and 9 kNs/m; 512 nodes), with 1856 nodes at
1 m/s and 320 at 17-40 m/s (L = 2.68 m): :data:`MEASURED_ERROR`, measured by
benchmarks/accuracy.py (32 speeds x 5 wavinesses x 72 designs, written to
benchmarks/RESULTS.md).

:func:`half_car_mean_squares` is the jitted, differentiable kernel (batched over
designs x nodes); :func:`mean_square`, :func:`rms`, :func:`response_psd`,
:func:`frequency_response` and :func:`seat_exposure` are the entry points (registered
for HalfCar in :mod:`suspopt.spectra.registry`, reached through :func:`suspopt.rms` etc.).
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from .._jax import is_tracer, jax, jnp, x64
from ..budget import check_memory
from ..errors import ResourceLimitError, SuspoptError, check_positive
from ..metrics.iso2631 import (
    REFERENCE_DURATION_HOURS,
    check_exposure_hours,
    weighting_magnitude_squared,
)
from ..models.half_car import (
    HALF_CAR_OUTPUTS,
    HalfCar,
    check_half_car,
    check_half_car_output,
    half_car_gain_squared,
    half_car_response,
    polynomial_coefficients,
)
from ..models.half_car_modes import half_car_modes, half_car_output_state_space
from .grid import (
    MAX_NODES,
    PHASE_PER_PANEL,
    FrequencyGrid,
    check_grid,
    delay_rule,
    delay_rule_size,
    max_delay,
    round_delay_up,
)
from .half_car_resolution import resolve_flagged
from .kernel import (
    batch_shape,
    check_road,
    check_speed,
    normalise_outputs,
    quarter_car_weighting,
    rms_of,
)
from .registry import (
    normalise_weighting,
    register_fast_path,
    weightable_outputs,
)

__all__ = ["half_car_grid", "half_car_mean_squares", "mean_square", "rms", "response_psd",
           "frequency_response", "seat_exposure", "SeatExposure", "normalise_weighting",
           "quarter_car_weighting", "weightable_outputs", "PHASE_PER_PANEL", "MEASURED_ERROR",
           "HEALTH_FACTORS", "check_half_car_outputs", "half_car_batch_shape", "half_car_rule",
           "gain_parts", "stacked_gain_parts", "delta_gain_squared", "coefficients",
           "coefficient_kernel", "half_car_rule_size", "half_car_output_units",
           "half_car_default_rule"]

#: Worst relative error of :func:`half_car_grid`'s mean squares against the converged
#: reference, over the family stated in the module docstring (benchmarks/accuracy.py).
MEASURED_ERROR = 2.0e-9

#: Health multiplying factors k of ISO 2631-1 Annex B / EU 2002/44/EC Annex B (seated).
HEALTH_FACTORS = {"z": 1.0, "x": 1.4, "y": 1.4}


# --------------------------------------------------------------------------- the rule
def half_car_rule_size(tau: float, f_min: float = 0.1, f_max: float = 50.0) -> int:
    """Nodes of :func:`half_car_grid` for the delay ``tau`` = L / v [s] over [f_min, f_max]
    [Hz], before padding (:func:`~suspopt.spectra.grid.delay_rule_size`)."""
    return delay_rule_size(tau, f_min, f_max)


def _check_rule_size(tau: float, v: float, wheelbase: float, f_min: float, f_max: float):
    """ResourceLimitError when the rule for ``tau`` would exceed MAX_NODES nodes (module
    docstring: a mean square costs one pass per node and design)."""
    nodes = delay_rule_size(tau, f_min, f_max)
    if nodes <= MAX_NODES:
        return
    tau_max = max_delay(f_min, f_max)
    raise ResourceLimitError(
        f"speed = {v:.3g} m/s ({v * 3.6:.3g} km/h) is too slow for the half car's rule: the "
        f"wheelbase delay L / v = {tau:.3g} s needs {nodes:,} nodes over "
        f"{f_min:g}-{f_max:g} Hz, more than the {MAX_NODES:,} allowed (the rule grows like "
        f"1 / v); give a speed >= {wheelbase / tau_max:.3g} m/s "
        f"({3.6 * wheelbase / tau_max:.3g} km/h) or a narrower band")


def half_car_grid(speed, wheelbase, f_min: float = 0.1, f_max: float = 50.0) -> FrequencyGrid:
    """The half car's default rule for the delays tau = wheelbase / speed (module docstring).

    Parameters
    ----------
    speed : float or array_like
        Vehicle speed(s) [m/s]; the slowest sets the rule.
    wheelbase : float or array_like
        L [m]; the longest sets the rule.
    f_min, f_max : float
        The band [Hz] (finite), default the report's 0.1-50 Hz.

    Returns
    -------
    FrequencyGrid
        The default rule's panels, cut so that each spans at most
        :data:`PHASE_PER_PANEL` rad of omega tau_max; a multiple of 64 nodes
        (zero-weight padding).  Cached per (tau, band).

    Raises
    ------
    ResourceLimitError
        The rule would have more than :data:`~suspopt.spectra.grid.MAX_NODES`
        nodes (:func:`half_car_rule_size`; below about 0.006 km/h on 0.1-50 Hz for
        L = 2.7 m), checked before anything is built; the message names the speed
        and the slowest one allowed.
    """
    v = float(np.min(check_speed(speed)))
    L = np.asarray(wheelbase, dtype=np.float64)
    check_positive("wheelbase", L, " [m]")
    if not (0 < f_min < f_max < math.inf):
        raise SuspoptError(f"the half car's band f_min = {f_min!r}, f_max = {f_max!r} Hz must "
                           "satisfy 0 < f_min < f_max < inf (the delay's oscillation has no "
                           "whole-axis rule)")
    tau = round_delay_up(float(np.max(L)) / v)
    _check_rule_size(tau, v, float(np.max(L)), float(f_min), float(f_max))
    return delay_rule(tau, float(f_min), float(f_max), "half-car default")


# --------------------------------------------------------------------------- kernel
def _horner(coeffs, omega):
    """(Re, Im) of sum_k c_k (j omega)^k; ``coeffs`` (..., K), ``omega`` (N,) -> (..., N)."""
    y = -omega * omega
    even, odd = coeffs[..., 0::2], coeffs[..., 1::2]

    def horner(cs):
        acc = jnp.zeros(cs.shape[:-1] + omega.shape)
        for k in range(cs.shape[-1] - 1, -1, -1):
            acc = acc * y + cs[..., k, None]
        return acc

    return horner(even), omega * horner(odd)


def delta_gain_squared(delta, omega):
    """|Delta(j omega)|^2 (pure jax) of coefficients (..., K) at ``omega`` (N,) -> (..., N)."""
    dr, di = _horner(delta, omega)
    return dr * dr + di * di


def stacked_gain_parts(coefficients, omega):
    """(A, C_re, C_im) at ``omega`` (pure jax) of several outputs of one batch of designs:
    |H|^2 = A + C_re cos(omega tau) - C_im sin(omega tau), with A = (|N_f|^2 + |N_r|^2) /
    |Delta|^2 and C = 2 N_f conj(N_r) / |Delta|^2 (the delay's cross term, module
    docstring).  ``coefficients`` is a tuple of (Delta, N_f, N_r) of
    :func:`~suspopt.models.half_car.polynomial_coefficients`, one per output, each (..., K),
    all of the same designs (so of one Delta); the results are (..., outputs, N).  The
    numerators are stacked (zero-padded in their highest powers, which is exact), so
    Horner's rule runs once for all outputs and once for Delta."""
    delta = coefficients[0][0]
    k = max(max(c[1].shape[-1], c[2].shape[-1]) for c in coefficients)

    def stack(i):
        return jnp.stack([jnp.pad(c[i], [(0, 0)] * (c[i].ndim - 1) + [(0, k - c[i].shape[-1])])
                          for c in coefficients], axis=-2)

    dr, di = _horner(delta, omega)
    fr, fi = _horner(stack(1), omega)
    rr, ri = _horner(stack(2), omega)
    inv = (1.0 / (dr * dr + di * di))[..., None, :]
    a = (fr * fr + fi * fi + rr * rr + ri * ri) * inv
    return a, 2.0 * (fr * rr + fi * ri) * inv, 2.0 * (fi * rr - fr * ri) * inv


def gain_parts(coefficients, omega):
    """(A, C_re, C_im) of one output, (..., N): :func:`stacked_gain_parts` of
    ``coefficients`` = (Delta, N_f, N_r) alone (pure jax)."""
    return tuple(x[..., 0, :] for x in stacked_gain_parts((coefficients,), omega))


def _trailing(x):
    x = jnp.asarray(x, dtype=jnp.float64)
    return x.reshape(x.shape + (1,))


def _sums(coefficients, wheelbase, road, speed, omega, weights, weightings):
    """Mean squares from each output's coefficients (the body of the kernels below)."""
    omega = jnp.asarray(omega, dtype=jnp.float64)
    v = _trailing(speed)
    road_e = jax.tree_util.tree_map(_trailing, road)
    q0 = road_e.psd(omega, v) * weights
    phase = (omega * _trailing(wheelbase) / v)[..., None, :]
    a, cr, ci = stacked_gain_parts(coefficients, omega)
    f_hz = omega / (2 * jnp.pi)
    by_name = {w: q0 if w is None else q0 * weighting_magnitude_squared(w, f_hz)
               for w in dict.fromkeys(weightings)}
    q = jnp.stack([by_name[w] for w in weightings], axis=-2)
    out = jnp.sum((a + cr * jnp.cos(phase) - ci * jnp.sin(phase)) * q, axis=-1)
    return tuple(out[..., i] for i in range(len(weightings)))


@functools.partial(jax.jit, static_argnames=("outputs", "weightings"))
def half_car_mean_squares(hc, road, speed, omega, weights, outputs, weightings):
    """E[y^2] of each of ``outputs`` of a half car (pure jax, jitted, differentiable).

    E[y^2] = sum_i |W_i|^2 (A_i + C_re,i cos(omega_i tau) - C_im,i sin(omega_i tau))
    G_zr(omega_i; v) w_i with tau = L / v (:func:`stacked_gain_parts`; the report's Eq. 26
    with the wheelbase delay).  A kernel: call it inside ``@x64``.

    Parameters
    ----------
    hc : HalfCar
        Designs [SI] (the batch); ``road`` a road pytree; ``speed`` [m/s]
        broadcasting with the batch; ``omega``, ``weights`` (N,) the rule [rad/s].
    outputs : tuple of str
        Checked half-car output names; ``weightings`` one ISO 2631-1 name or
        None per output.

    Returns
    -------
    tuple of arrays
        Mean square per output [unit^2], shaped like the broadcast batch.
    """
    coeffs = polynomial_coefficients(hc, outputs)
    return _sums(coeffs, hc.wheelbase, road, speed, omega, weights, weightings)


_sums_jit = jax.jit(_sums, static_argnames="weightings")


@functools.partial(jax.jit, static_argnames="outputs")
def coefficient_kernel(hc, outputs):
    """:func:`~suspopt.models.half_car.polynomial_coefficients` of the tuple ``outputs``, jitted
    (one compile per outputs tuple and batch shape, for designs made on the device); a
    kernel, called inside ``@x64``."""
    return polynomial_coefficients(hc, outputs)


def coefficients(hc: HalfCar, outputs: tuple):
    """(Delta, N_f, N_r) of each of ``outputs`` (numpy, ``hc.shape + (K,)``) for concrete
    fields: exact polynomial arithmetic in numpy, nothing to compile."""
    return polynomial_coefficients(hc, tuple(outputs))


# --------------------------------------------------------------------------- validation
def check_half_car_outputs(hc, output) -> tuple[tuple[str, ...], bool]:
    """(checked output names, whether a single name was given) for a HalfCar."""
    return normalise_outputs(output, lambda name: check_half_car_output(hc, name))


def half_car_batch_shape(hc: HalfCar, road, speed) -> tuple:
    """Broadcast batch shape of (hc, road, speed) (:func:`suspopt.spectra.kernel.batch_shape`);
    SuspoptError naming ``hc`` if they do not broadcast."""
    return batch_shape(hc, road, speed, "hc")


def _prepare(hc, road, speed, output, weighting):
    check_half_car(hc)
    check_road(road)
    outputs, single = check_half_car_outputs(hc, output)
    weightings = normalise_weighting(weighting, outputs, hc)
    speed = check_speed(speed)
    return outputs, single, weightings, speed, half_car_batch_shape(hc, road, speed)


def half_car_rule(hc: HalfCar, speed, grid) -> FrequencyGrid:
    """``grid`` checked (finite band), or :func:`half_car_grid` of the slowest speed and
    longest wheelbase of ``hc`` when ``grid`` is None."""
    if grid is None:
        return half_car_grid(speed, np.asarray(hc.wheelbase))
    grid = check_grid(grid)
    if any(grid.whole_axis):
        raise SuspoptError(f"grid '{grid.name}' reaches f = 0 or f = inf; the half car's delay "
                           "oscillates there without end: give a finite band, e.g. "
                           "half_car_grid(speed, wheelbase, 0.1, 50) or grid=None")
    return grid


def padded_rule(grid: FrequencyGrid) -> tuple[np.ndarray, np.ndarray]:
    """(omega [rad/s], weights) of ``grid`` padded with zero-weight nodes to a size of
    2^k (1 + j / 8) (at most 12.5 % more nodes), so that rules of every speed share a few
    compiled shapes (the default rule's size grows like 1 / v); the sum is unchanged."""
    n = grid.size
    step = 1 << max(n.bit_length() - 4, 0)
    size = -(-n // step) * step
    omega, weights = grid.omega, grid.weights
    if size == n:
        return omega, weights
    return (np.concatenate([omega, np.full(size - n, omega[0])]),
            np.concatenate([weights, np.zeros(size - n)]))


def _result(values, outputs, single, shape):
    vals = [np.broadcast_to(np.asarray(v), shape) for v in values]
    vals = [float(v) if v.ndim == 0 else np.array(v) for v in vals]
    return vals[0] if single else dict(zip(outputs, vals, strict=True))


# --------------------------------------------------------------------------- entry points
@x64
def mean_square(hc: HalfCar, road, speed, output, grid=None, weighting=None):
    """Mean square of half-car ``output`` on ``road`` at ``speed`` [unit^2] (Eq. 26, delayed).

    Same arguments and batching as :func:`rms`.
    """
    outputs, single, weightings, speed, shape = _prepare(hc, road, speed, output, weighting)
    g = half_car_rule(hc, speed, grid)
    _check_kernel_memory(shape, g.size, len(outputs))
    coeffs = coefficients(hc, outputs)
    values = _evaluate(hc, road, speed, weightings, g, coeffs)

    def refined(hc_j, road_j, v_j, grid_j):
        return [float(x) for x in _evaluate(hc_j, road_j, v_j, weightings, grid_j,
                                            coefficients(hc_j, outputs))]

    values = resolve_flagged(hc, road, speed, outputs, g, coeffs[0][0],
                             [np.asarray(v) for v in values], shape, refined)
    return _result(values, outputs, single, shape)


def _check_kernel_memory(shape, nodes: int, n_outputs: int) -> None:
    """ResourceLimitError (suspopt.budget) when the kernel's arrays would exceed the memory
    budget: about 8 + 8 per output float64 arrays of (designs, nodes) (:func:`_sums`)."""
    designs = math.prod(shape)
    check_memory(8.0 * designs * nodes * (8 + 8 * n_outputs),
                 f"the half car's mean squares of {designs} designs x {n_outputs} outputs on a "
                 f"rule of {nodes} nodes",
                 "give fewer designs at once (or use suspopt.sweep, which works in blocks), "
                 "or a higher speed (the rule grows like 1 / v)")


def _evaluate(hc, road, speed, weightings, grid, coeffs):
    omega, weights = padded_rule(grid)
    return _sums_jit(coeffs, np.asarray(hc.wheelbase), road, speed, omega, weights, weightings)


@x64
def rms(hc: HalfCar, road, speed, output, grid=None, weighting=None):
    """Root-mean-square response of a half car to a random road, the wheelbase delay included.

    rms = sqrt( sum_i |W|^2 |H(j omega_i)|^2 G_zr(omega_i; v) w_i ), H from
    :func:`suspopt.models.half_car.half_car_response` (tau = L / v).

    Parameters
    ----------
    hc : HalfCar
        Parameters [SI]; any field may be an array (the result has the batch shape).
    road : road
        Road spectrum with ``psd(omega, speed)``.
    speed : float or array_like
        Vehicle speed [m/s], 0 < v <= :data:`~suspopt.spectra.kernel.MAX_SPEED`.
    output : str or tuple of str
        Names of :data:`~suspopt.models.half_car.HALF_CAR_OUTPUTS` (seat outputs need a
        seat); a tuple gives a dict.
    grid : FrequencyGrid, optional
        Quadrature rule over a finite band; default :func:`half_car_grid` for
        the slowest speed and longest wheelbase of the call.
    weighting : str or mapping, optional
        One ISO 2631-1 name (applied to every m/s^2 output) or a mapping output
        -> name, e.g. ``{"seat_accel_z": "Wk", "seat_accel_x": "Wd"}``.

    Returns
    -------
    float, ndarray or dict
        rms value(s) in the outputs' units.
    """
    return rms_of(mean_square(hc, road, speed, output, grid, weighting))


@x64
def response_psd(hc: HalfCar, road, speed, output, f_hz, weighting=None):
    """Response PSD G_y(omega) = |W|^2 |H|^2 G_zr [unit^2/(rad/s)] at ``f_hz`` [Hz] > 0.

    Shape: broadcast batch shape + ``np.shape(f_hz)``; a tuple of outputs
    gives a dict (like :func:`rms`); ``weighting`` as in :func:`rms`.
    """
    outputs, single, weightings, speed, shape = _prepare(hc, road, speed, output, weighting)
    f = np.asarray(f_hz, dtype=np.float64) if not isinstance(f_hz, str) else None
    if f is None or not np.all(np.isfinite(f)) or np.any(f <= 0):
        check_positive("f_hz", f_hz, " [Hz]")
    extra = (1,) * f.ndim
    g_road = np.asarray(jax.tree_util.tree_map(
        lambda x: np.reshape(np.asarray(x, dtype=np.float64), np.shape(x) + extra),
        road).psd(jnp.asarray(2 * np.pi * f), jnp.asarray(speed).reshape(speed.shape + extra)))
    out = []
    for name, w in zip(outputs, weightings, strict=True):
        h2 = half_car_gain_squared(hc, f, name, speed.reshape(speed.shape + extra))
        out.append(np.asarray(h2 * g_road * weighting_magnitude_squared(w, f)))
    return out[0] if single else dict(zip(outputs, out, strict=True))


@x64
def frequency_response(hc: HalfCar, f_hz, output: str, speed=None):
    """H(j omega) of a HalfCar with the wheelbase delay tau = L / v (``speed`` [m/s] needed).

    :func:`~suspopt.models.half_car.half_car_response`.  Shape: the batch shape +
    ``np.shape(f_hz)``; complex.
    """
    if speed is None:
        raise SuspoptError("speed is None; a HalfCar's response depends on the speed "
                           "(the rear wheels follow the front ones L / v later): give "
                           "speed [m/s]")
    if not is_tracer(speed):
        speed = check_speed(speed)
    return half_car_response(hc, f_hz, output, speed)


# --------------------------------------------------------------------------- seat exposure
@dataclasses.dataclass(frozen=True)
class SeatExposure:
    """Whole-body vibration at the seat surface (ISO 2631-1 Annex B; EU 2002/44/EC Annex B).

    Attributes
    ----------
    a_wz, a_wx : float or ndarray
        Frequency-weighted rms of ``seat_accel_z`` (Wk) and ``seat_accel_x``
        (Wd) [m/s^2].
    value : float or ndarray
        max(k_z a_wz, k_x a_wx) with k_z = 1, k_x = 1.4 [m/s^2] (times
        sqrt(hours / 8) for the daily exposure A(8)).
    binding : str or ndarray of str
        "z" or "x": the axis that gives ``value``.
    hours : float or None
        Exposure duration [h] for A(8), or None (``value`` in rms terms).
    """

    a_wz: object
    a_wx: object
    value: object
    binding: object
    hours: float | None


@x64
def seat_exposure(hc: HalfCar, road, speed, grid=None, hours=None) -> SeatExposure:
    """a_wz (Wk), a_wx (Wd) at the seat and the directive's max(a_wz, 1.4 a_wx), binding axis.

    EU 2002/44/EC Annex B and ISO 2631-1 Annex B: the daily exposure is the
    highest of A_z(8) = a_wz sqrt(T / 8 h) and A_x(8) = 1.4 a_wx sqrt(T / 8 h)
    (the half car has no lateral axis).  Arguments as :func:`rms`; the car
    needs a seat; ``hours`` (optional) gives A(8) [m/s^2] for T hours.
    """
    if hours is not None:  # a day's exposure, 0 < hours <= 24, checked before the work
        hours = float(check_exposure_hours(hours, allow_zero=False))
    ms = mean_square(hc, road, speed, ("seat_accel_z", "seat_accel_x"), grid,
                     {"seat_accel_z": "Wk", "seat_accel_x": "Wd"})
    az, ax = np.sqrt(ms["seat_accel_z"]), np.sqrt(ms["seat_accel_x"])
    factor = 1.0
    if hours is not None:
        factor = math.sqrt(hours / REFERENCE_DURATION_HOURS)
    z, x = HEALTH_FACTORS["z"] * az * factor, HEALTH_FACTORS["x"] * ax * factor
    value = np.maximum(z, x)
    binding = np.where(x > z, "x", "z")
    if np.ndim(value) == 0:
        return SeatExposure(float(az), float(ax), float(value), str(binding),
                            None if hours is None else float(hours))
    return SeatExposure(az, ax, value, binding, None if hours is None else float(hours))


def half_car_output_units(hc: HalfCar) -> dict[str, str]:
    """Output name -> unit of a HalfCar (:data:`~suspopt.models.half_car.HALF_CAR_OUTPUTS`)."""
    return dict(HALF_CAR_OUTPUTS)


def half_car_default_rule(hc: HalfCar, speed) -> FrequencyGrid:
    """:func:`half_car_grid` of the slowest speed and longest wheelbase of ``hc``."""
    return half_car_rule(hc, speed, None)


register_fast_path(HalfCar, mean_square=mean_square, response_psd=response_psd,
                   frequency_response=frequency_response, seat_exposure=seat_exposure,
                   modes=half_car_modes, state_space=half_car_output_state_space,
                   output_units=half_car_output_units, default_rule=half_car_default_rule,
                   mean_squares_kernel=half_car_mean_squares)
