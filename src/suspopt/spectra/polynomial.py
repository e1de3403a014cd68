"""Mean squares, rms, PSDs and seat exposure of any model given by exact transfer polynomials
with input delays (issue 17, "one engine").

A model that registers :class:`~suspopt.models.closed_forms.DelayedPolynomials` (the half
car: :mod:`suspopt.models.half_car_modes`) states, per output y, numerators N_i(s) for its
W wheel inputs, a common characteristic polynomial Delta(s) and each input's distance x_i
behind the first; the wheel i meets the first wheel's road tau_i = x_i / v later::

    H(j omega) = sum_i N_i e^{-j omega tau_i} / Delta
    |H|^2 = (sum_i |N_i|^2 + 2 sum_{i<k} Re(N_i conj(N_k) e^{j omega (tau_k - tau_i)}))
            / |Delta|^2

(all inputs on one track, the road's profile delayed), and a mean square is the report's
Eq. 26 with that gain::

    E[y^2] = sum_i |W(omega_i)|^2 |H_y(j omega_i)|^2 G_zr(omega_i; v) w_i

The cross terms oscillate with period 2 pi / (tau_k - tau_i) in omega: at 1 m/s and
L = 2.7 m about 135 periods over 0.1-50 Hz, which the quarter car's 256-node
:meth:`~suspopt.spectra.grid.FrequencyGrid.default` cannot follow.  :func:`delay_grid`
is the default rule: the default rule's graded log panels, each cut into equal pieces in
omega so that no piece spans more than :data:`~suspopt.spectra.grid.PHASE_PER_PANEL`
radians of omega tau_max (Gauss-Legendre with 16 nodes integrates e^{j kappa x} on
[-1, 1] to ~1e-15 for kappa <= 4, i.e. 8 rad a panel; Davis & Rabinowitz, Methods of
Numerical Integration, 2nd ed., 1984, sec. 2.7), padded with zero-weight nodes to a few
compiled sizes (:func:`padded_rule`).  At high speed it is the quarter car's default rule.

Measured accuracy (the half car; tests/test_polynomial_spectral.py; the reference is a
Gauss-Legendre rule of ~25 000 nodes on panels of <= 0.5 rad phase and <= 0.01 in ln f,
checked against scipy.integrate.quad): over speeds 1-40 m/s, power-law roads 2 <= w <= 3,
every output (seat included, weighted and unweighted) and dynamic indices 0.8-1.2, no
seat, a 4 Hz seat and a lightly damped 1.5 Hz seat near the front axle, and the corners
of the front/rear spring (15-62 kN/m) and damper (1-9 kNs/m) box, the worst relative
error of the mean square is 1.7e-9 (5.26 m/s, w = 2, Wk-weighted seat_accel_z, 4 Hz
seat, dynamic index 0.8, front 62 kN/m and 1 kNs/m, rear 15 kN/m and 9 kNs/m; 512
nodes), with 1856 nodes at 1 m/s and 320 at 17-40 m/s (L = 2.68 m):
:data:`MEASURED_ERROR`, measured by benchmarks/accuracy.py (32 speeds x 5 wavinesses x
72 designs, written to benchmarks/RESULTS.md).

:func:`polynomial_mean_squares` is the jitted, differentiable kernel (batched over
designs x nodes); :func:`mean_square`, :func:`rms`, :func:`response_psd`,
:func:`frequency_response` and :func:`seat_exposure` are the entry points (registered in
:mod:`suspopt.spectra.registry` for every class with polynomials, reached through
:func:`suspopt.rms` etc.).  Designs the rule cannot resolve are handled by
:mod:`suspopt.spectra.polynomial_resolution`.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .._jax import is_tracer, jax, jit, jnp, x64
from ..budget import check_memory
from ..errors import ResourceLimitError, SuspoptError, check_positive
from ..metrics.iso2631 import check_exposure_hours, weighting_magnitude_squared
from ..models.closed_forms import polynomials_of
from ..roads.psd import check_road
from .engine import Exposure, axis_exposure, check_outputs
from .grid import (
    MAX_NODES,
    FrequencyGrid,
    check_grid,
    delay_rule,
    delay_rule_size,
    max_delay,
    round_delay_up,
)
from .kernel import batch_shape, check_speed, rms_of, road_batch_shape
from .polynomial_resolution import resolve_flagged
from .registry import normalise_weighting, register_polynomial_path
from .rule_batches import design_loop, evaluate_on_rules, pick_design, road_rows

__all__ = ["delay_grid", "half_car_grid", "polynomial_mean_squares", "mean_square", "rms",
           "response_psd", "frequency_response", "seat_exposure", "SeatExposure",
           "MEASURED_ERROR", "polynomial_rule", "gain_parts", "stacked_gain_parts",
           "stacked_gain_terms", "delta_gain_squared", "coefficients", "coefficient_kernel",
           "padded_rule", "lags", "longest_lag", "output_units", "modes", "state_space",
           "polynomial_default_rule"]

#: Worst relative error of :func:`delay_grid`'s mean squares of the half car against the
#: converged reference, over the family stated in the module docstring
#: (benchmarks/accuracy.py).
MEASURED_ERROR = 2.0e-9

#: The result of :func:`seat_exposure` (one type for every model: per-axis a_w, ``a_wz``...).
SeatExposure = Exposure


# --------------------------------------------------------------------------- the rule
def _check_rule_size(tau: float, v: float, lag: float, f_min: float, f_max: float,
                     label: str, delay: str):
    """ResourceLimitError when the rule for ``tau`` would exceed MAX_NODES nodes (module
    docstring: a mean square costs one pass per node and design)."""
    nodes = delay_rule_size(tau, f_min, f_max)
    if nodes <= MAX_NODES:
        return
    tau_max = max_delay(f_min, f_max)
    raise ResourceLimitError(
        f"speed = {v:.3g} m/s ({v * 3.6:.3g} km/h) is too slow for {label}'s rule: the "
        f"{delay} = {tau:.3g} s needs {nodes:,} nodes over "
        f"{f_min:g}-{f_max:g} Hz, more than the {MAX_NODES:,} allowed (the rule grows like "
        f"1 / v); give a speed >= {lag / tau_max:.3g} m/s "
        f"({3.6 * lag / tau_max:.3g} km/h) or a narrower band")


def delay_grid(speed, lag, f_min: float = 0.1, f_max: float = 50.0, *,
               label: str = "the model", delay: str = "wheel delay", lag_name: str = "lag",
               rule_name: str = "delay default") -> FrequencyGrid:
    """The default rule for the delays tau = lag / speed (module docstring).

    Parameters
    ----------
    speed : float or array_like
        Vehicle speed(s) [m/s]; the slowest sets the rule.
    lag : float or array_like
        The longest distance between two wheel inputs [m] (a half car's wheelbase L);
        the longest sets the rule.
    f_min, f_max : float
        The band [Hz] (finite), default the report's 0.1-50 Hz.
    label, delay, lag_name, rule_name : str
        The model, its delay and its lag in messages; the rule's name.

    Returns
    -------
    FrequencyGrid
        The default rule's panels, cut so that each spans at most
        :data:`~suspopt.spectra.grid.PHASE_PER_PANEL` rad of omega tau_max
        (:func:`~suspopt.spectra.grid.delay_rule`).  Cached per (tau, band).

    Raises
    ------
    ResourceLimitError
        The rule would have more than :data:`~suspopt.spectra.grid.MAX_NODES`
        nodes (:func:`~suspopt.spectra.grid.delay_rule_size`; below about 0.006 km/h on
        0.1-50 Hz for L = 2.7 m), checked before anything is built; the message names
        the speed and the slowest one allowed.
    """
    v = float(np.min(check_speed(speed)))
    L = np.asarray(lag, dtype=np.float64)
    check_positive(lag_name, L, " [m]")
    if not (0 < f_min < f_max < math.inf):
        raise SuspoptError(f"{label}'s band f_min = {f_min!r}, f_max = {f_max!r} Hz must "
                           "satisfy 0 < f_min < f_max < inf (the delay's oscillation has no "
                           "whole-axis rule)")
    tau = round_delay_up(float(np.max(L)) / v)
    _check_rule_size(tau, v, float(np.max(L)), float(f_min), float(f_max), label, delay)
    return delay_rule(tau, float(f_min), float(f_max), rule_name)


def half_car_grid(speed, wheelbase, f_min: float = 0.1, f_max: float = 50.0) -> FrequencyGrid:
    """:func:`delay_grid` of a half car's wheelbase L [m] (the name of DESIGN.md's public
    surface, ``so.half_car_grid``; the half car's words in its messages)."""
    return delay_grid(speed, wheelbase, f_min, f_max, label="the half car",
                      delay="wheelbase delay L / v", lag_name="wheelbase",
                      rule_name="half-car default")


def lags(model) -> tuple:
    """Each wheel input's distance [m] behind the first, from the model's polynomials."""
    return polynomials_of(model).lags(model)


def longest_lag(model) -> float:
    """The longest lag [m] of the batch (the delay of its rule)."""
    return max(float(np.max(np.asarray(x, dtype=np.float64))) for x in lags(model))


def polynomial_rule(model, speed, grid) -> FrequencyGrid:
    """``grid`` checked (finite band), or :func:`delay_grid` of the slowest speed and the
    longest lag of ``model`` when ``grid`` is None."""
    hooks = polynomials_of(model)
    if grid is None:
        return delay_grid(speed, longest_lag(model), label=hooks.label, delay=hooks.delay,
                          lag_name=hooks.lag_name, rule_name=hooks.rule_name)
    grid = check_grid(grid)
    if any(grid.whole_axis):
        raise SuspoptError(f"grid '{grid.name}' reaches f = 0 or f = inf; {hooks.label}'s "
                           "delay oscillates there without end: give a finite band, e.g. "
                           f"{hooks.rule_hint} or grid=None")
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


def stacked_gain_terms(coefficients, omega):
    """(A, ((C_re, C_im) per pair i < k)) at ``omega`` (pure jax) of several outputs of one
    batch of designs: |H|^2 = A + sum_{i<k} C_re cos(omega (tau_k - tau_i)) - C_im
    sin(omega (tau_k - tau_i)), with A = sum_i |N_i|^2 / |Delta|^2 and C = 2 N_i conj(N_k)
    / |Delta|^2 (the delays' cross terms, module docstring).  ``coefficients`` is a tuple
    of (Delta, N_1, ..., N_W), one per output, each (..., K), all of the same designs (so
    of one Delta); the results are (..., outputs, N).  The numerators are stacked
    (zero-padded in their highest powers, which is exact), so Horner's rule runs once per
    input for all outputs and once for Delta."""
    delta = coefficients[0][0]
    inputs = len(coefficients[0]) - 1
    k = max(max(x.shape[-1] for x in c[1:]) for c in coefficients)

    def stack(i):
        return jnp.stack([jnp.pad(c[i], [(0, 0)] * (c[i].ndim - 1) + [(0, k - c[i].shape[-1])])
                          for c in coefficients], axis=-2)

    dr, di = _horner(delta, omega)
    parts = [_horner(stack(i), omega) for i in range(1, inputs + 1)]
    inv = (1.0 / (dr * dr + di * di))[..., None, :]
    power = parts[0][0] * parts[0][0] + parts[0][1] * parts[0][1]
    for r, i in parts[1:]:          # left to right: (|N_1|^2 + ...) + Re^2 + Im^2
        power = power + r * r + i * i
    cross = tuple((2.0 * (fr * rr + fi * ri) * inv, 2.0 * (fi * rr - fr * ri) * inv)
                  for n, (fr, fi) in enumerate(parts) for rr, ri in parts[n + 1:])
    return power * inv, cross


def stacked_gain_parts(coefficients, omega):
    """(A, C_re, C_im) of two-input polynomials (Delta, N_1, N_2): :func:`stacked_gain_terms`
    with its one cross term, |H|^2 = A + C_re cos(omega tau) - C_im sin(omega tau)."""
    a, ((cr, ci),) = stacked_gain_terms(coefficients, omega)
    return a, cr, ci


def gain_parts(coefficients, omega):
    """(A, C_re, C_im) of one output, (..., N): :func:`stacked_gain_parts` of
    ``coefficients`` = (Delta, N_1, N_2) alone (pure jax)."""
    return tuple(x[..., 0, :] for x in stacked_gain_parts((coefficients,), omega))


def _trailing(x):
    x = jnp.asarray(x, dtype=jnp.float64)
    return x.reshape(x.shape + (1,))


def _sums(coefficients, lag, road, speed, omega, weights, weightings):
    """Mean squares from each output's coefficients and the inputs' lags [m] (the body of
    the kernels below)."""
    omega = jnp.asarray(omega, dtype=jnp.float64)
    v = _trailing(speed)
    road_e = jax.tree_util.tree_map(_trailing, road)
    q0 = road_e.psd(omega, v) * weights
    a, cross = stacked_gain_terms(coefficients, omega)
    pairs = [(i, k) for i in range(len(lag)) for k in range(i + 1, len(lag))]
    f_hz = omega / (2 * jnp.pi)
    by_name = {w: q0 if w is None else q0 * weighting_magnitude_squared(w, f_hz)
               for w in dict.fromkeys(weightings)}
    q = jnp.stack([by_name[w] for w in weightings], axis=-2)
    gain = a
    for (i, k), (cr, ci) in zip(pairs, cross, strict=True):
        dx = lag[k] if i == 0 else lag[k] - lag[i]      # the first input's lag is 0
        phase = (omega * _trailing(dx) / v)[..., None, :]
        gain = gain + cr * jnp.cos(phase) - ci * jnp.sin(phase)
    out = jnp.sum(gain * q, axis=-1)
    return tuple(out[..., i] for i in range(len(weightings)))


@functools.partial(jit, static_argnames=("outputs", "weightings"))
def polynomial_mean_squares(model, road, speed, omega, weights, outputs, weightings):
    """E[y^2] of each of ``outputs`` of a model with delayed polynomials (pure jax, jitted,
    differentiable).

    E[y^2] = sum_i |W_i|^2 (A_i + sum C_re,i cos(omega_i dtau) - C_im,i sin(omega_i dtau))
    G_zr(omega_i; v) w_i with the inputs' delays dtau = dx / v (:func:`stacked_gain_terms`;
    the report's Eq. 26 with the delays).  A kernel: call it inside ``@x64``.

    Parameters
    ----------
    model : model with :class:`~suspopt.models.closed_forms.DelayedPolynomials`
        Designs [SI] (the batch); ``road`` a road pytree; ``speed`` [m/s]
        broadcasting with the batch; ``omega``, ``weights`` (N,) the rule [rad/s].
    outputs : tuple of str
        Checked output names; ``weightings`` one ISO 2631-1 name or None per output.

    Returns
    -------
    tuple of arrays
        Mean square per output [unit^2], shaped like the broadcast batch.
    """
    hooks = polynomials_of(model)
    coeffs = hooks.coefficients(model, outputs)
    return _sums(coeffs, hooks.lags(model), road, speed, omega, weights, weightings)


_sums_jit = jit(_sums, static_argnames="weightings")


@functools.partial(jit, static_argnames="outputs")
def coefficient_kernel(model, outputs):
    """:func:`coefficients` of the tuple ``outputs``, jitted (one compile per outputs tuple
    and batch shape, for designs made on the device); a kernel, called inside ``@x64``."""
    return polynomials_of(model).coefficients(model, outputs)


def coefficients(model, outputs: tuple):
    """(Delta, N_1, ..., N_W) of each of ``outputs`` (numpy, ``model.shape + (K,)``) for
    concrete fields: exact polynomial arithmetic in numpy, nothing to compile."""
    return polynomials_of(model).coefficients(model, tuple(outputs))


# --------------------------------------------------------------------------- validation
def _prepare(model, road, speed, output, weighting):
    polynomials_of(model)
    check_road(road)
    outputs, single = check_outputs(model, output)
    weightings = normalise_weighting(weighting, outputs, model)
    speed = check_speed(speed)
    return outputs, single, weightings, speed, batch_shape(model, road, speed, "model")


def _result(values, outputs, single, shape):
    vals = [np.broadcast_to(np.asarray(v), shape) for v in values]
    vals = [float(v) if v.ndim == 0 else np.array(v) for v in vals]
    return vals[0] if single else dict(zip(outputs, vals, strict=True))


def _check_kernel_memory(model, shape, nodes: int, n_outputs: int) -> None:
    """ResourceLimitError (suspopt.budget) when the kernel's arrays would exceed the memory
    budget: about 8 + 8 per output float64 arrays of (designs, nodes) (:func:`_sums`)."""
    designs = math.prod(shape)
    check_memory(8.0 * designs * nodes * (8 + 8 * n_outputs),
                 f"{polynomials_of(model).label}'s mean squares of {designs} designs x "
                 f"{n_outputs} outputs on a rule of {nodes} nodes",
                 "give fewer designs at once (or use suspopt.sweep, which works in blocks), "
                 "or a higher speed (the rule grows like 1 / v)")


def _evaluate(model, road, speed, weightings, grid, coeffs):
    omega, weights = padded_rule(grid)
    lag = tuple(np.asarray(x) for x in lags(model))
    return _sums_jit(coeffs, lag, road, speed, omega, weights, weightings)


def _loop_sums(model, road, speed, omega, weights, weightings):
    coefficients, lag = model
    return _sums(coefficients, lag, road, speed, omega, weights, weightings)


#: :func:`_sums` of designs each on its own rule (:mod:`~suspopt.spectra.rule_batches`).
_refined_sums = design_loop(_loop_sums, "weightings")


def _refined(road, shape, weightings, outputs, rows, models, speeds, lag, rules) -> list:
    """Mean squares of the designs ``rows`` (flat indices of ``shape``; ``models`` their
    fields (F, 1), ``speeds`` (F,), ``lag`` their lags (F,)) each on its rule of ``rules``
    (:func:`~suspopt.spectra.rule_batches.evaluate_on_rules`): bit for bit those of one
    design a call, coefficients included (numpy's products of a (F, 1, K) stack are one
    vector-matrix product a design, as for one design alone; tests/test_rule_batches.py)."""
    coeffs = jax.tree_util.tree_map(lambda c: c[:, 0], coefficients(models, outputs))
    lag = tuple(lag)
    batched = road_batch_shape(road) != ()

    def one(i, omega, weights):
        picks = jax.tree_util.tree_map(lambda c: c[i], coeffs)
        return _sums_jit(picks, tuple(np.asarray(x[i]) for x in lag),
                         pick_design(road, shape, rows[i]), float(speeds[i]), omega, weights,
                         weightings)

    def chunk(sub, omega, weights, count):
        picks = jax.tree_util.tree_map(lambda c: c[sub], (coeffs, lag))
        return _refined_sums(picks, speeds[sub], *road_rows(road, batched, shape, rows[sub]),
                             omega, weights, count, weightings=weightings)

    return evaluate_on_rules([padded_rule(r) for r in rules], one, chunk)


# --------------------------------------------------------------------------- entry points
@x64
def mean_square(model, road, speed, output, grid=None, weighting=None):
    """Mean square of ``output`` on ``road`` at ``speed`` [unit^2] (Eq. 26, delayed).

    Same arguments and batching as :func:`rms`.
    """
    outputs, single, weightings, speed, shape = _prepare(model, road, speed, output, weighting)
    g = polynomial_rule(model, speed, grid)
    _check_kernel_memory(model, shape, g.size, len(outputs))
    coeffs = coefficients(model, outputs)
    values = _evaluate(model, road, speed, weightings, g, coeffs)

    def refined(rows, models, speeds, lag, rules):
        return _refined(road, shape, weightings, outputs, rows, models, speeds, lag, rules)

    values = resolve_flagged(model, road, speed, outputs, g, coeffs[0][0],
                             [np.asarray(v) for v in values], shape, refined)
    return _result(values, outputs, single, shape)


@x64
def rms(model, road, speed, output, grid=None, weighting=None):
    """Root-mean-square response to a random road, the inputs' delays included.

    rms = sqrt( sum_i |W|^2 |H(j omega_i)|^2 G_zr(omega_i; v) w_i ), H of the model's
    polynomials (module docstring; the half car:
    :func:`suspopt.models.half_car_frequency.half_car_response`, tau = L / v).

    Parameters
    ----------
    model : model with :class:`~suspopt.models.closed_forms.DelayedPolynomials`
        Parameters [SI]; any field may be an array (the result has the batch shape).
    road : road
        Road spectrum with ``psd(omega, speed)``.
    speed : float or array_like
        Vehicle speed [m/s], 0 < v <= :data:`~suspopt.spectra.kernel.MAX_SPEED`.
    output : str or tuple of str
        The model's output names (a half car's seat outputs need a seat); a tuple gives
        a dict.
    grid : FrequencyGrid, optional
        Quadrature rule over a finite band; default :func:`delay_grid` for the slowest
        speed and longest lag of the call.
    weighting : str or mapping, optional
        One ISO 2631-1 name (applied to every m/s^2 output) or a mapping output
        -> name, e.g. ``{"seat_accel_z": "Wk", "seat_accel_x": "Wd"}``.

    Returns
    -------
    float, ndarray or dict
        rms value(s) in the outputs' units.
    """
    return rms_of(mean_square(model, road, speed, output, grid, weighting))


@x64
def response_psd(model, road, speed, output, f_hz, weighting=None):
    """Response PSD G_y(omega) = |W|^2 |H|^2 G_zr [unit^2/(rad/s)] at ``f_hz`` [Hz] > 0.

    Shape: broadcast batch shape + ``np.shape(f_hz)``; a tuple of outputs
    gives a dict (like :func:`rms`); ``weighting`` as in :func:`rms`.  |H|^2 is the
    model's closed form (its polynomials' ``gain_squared``: the half car's
    :func:`suspopt.models.half_car_frequency.half_car_gain_squared`).
    """
    outputs, single, weightings, speed, shape = _prepare(model, road, speed, output, weighting)
    f = np.asarray(f_hz, dtype=np.float64) if not isinstance(f_hz, str) else None
    if f is None or not np.all(np.isfinite(f)) or np.any(f <= 0):
        check_positive("f_hz", f_hz, " [Hz]")
    extra = (1,) * f.ndim
    g_road = np.asarray(jax.tree_util.tree_map(
        lambda x: np.reshape(np.asarray(x, dtype=np.float64), np.shape(x) + extra),
        road).psd(jnp.asarray(2 * np.pi * f), jnp.asarray(speed).reshape(speed.shape + extra)))
    hooks = polynomials_of(model)
    out = []
    for name, w in zip(outputs, weightings, strict=True):
        h2 = hooks.gain_squared(model, f, name, speed.reshape(speed.shape + extra))
        out.append(np.asarray(h2 * g_road * weighting_magnitude_squared(w, f)))
    return out[0] if single else dict(zip(outputs, out, strict=True))


@x64
def frequency_response(model, f_hz, output: str, speed=None):
    """H(j omega) of the model with its inputs' delays tau_i = x_i / v (``speed`` [m/s]
    needed): the model's own response (the half car's
    :func:`~suspopt.models.half_car_frequency.half_car_response`).  Shape: the batch shape +
    ``np.shape(f_hz)``; complex."""
    hooks = polynomials_of(model)
    if speed is None:
        raise SuspoptError(f"speed is None; {hooks.label}'s response depends on the speed "
                           "(its wheels meet the road x_i / v after the first): give "
                           "speed [m/s]")
    if not is_tracer(speed):
        speed = check_speed(speed)
    return hooks.response(model, f_hz, output, speed)


# --------------------------------------------------------------------------- seat exposure
@x64
def seat_exposure(model, road, speed, grid=None, hours=None) -> Exposure:
    """a_w of each of the model's seat axes and the directive's max_axis k a_w, binding axis.

    EU 2002/44/EC Annex B and ISO 2631-1 Annex B: the daily exposure is the highest of
    A_axis(8) = k_axis a_w,axis sqrt(T / 8 h) over the axes of
    :attr:`~suspopt.models.closed_forms.DelayedPolynomials.seat_axes` (the half car: z
    from ``seat_accel_z`` Wk with k = 1, x from ``seat_accel_x`` Wd with k = 1.4; no
    lateral axis).  Arguments as :func:`rms`; ``hours`` (optional) gives A(8) [m/s^2]
    for T hours.  All axes share one evaluation.
    """
    if hours is not None:  # a day's exposure, 0 < hours <= 24, checked before the work
        hours = float(check_exposure_hours(hours, allow_zero=False))
    axes = polynomials_of(model).seat_axes
    ms = mean_square(model, road, speed, tuple(o for o, _w, _k in axes.values()), grid,
                     {o: w for o, w, _k in axes.values()})
    a_w = {axis: np.sqrt(ms[o]) for axis, (o, _w, _k) in axes.items()}
    return axis_exposure(axes, a_w, hours)


# --------------------------------------------------------------------------- the rest
def output_units(model) -> dict[str, str]:
    """Output name -> unit (the model's polynomials' ``output_units``)."""
    return polynomials_of(model).output_units(model)


def modes(model) -> dict:
    """``so.modes`` of the model (its polynomials' ``modes``)."""
    return polynomials_of(model).modes(model)


def state_space(model, output=None):
    """``so.state_space`` of the model (its polynomials' ``state_space``)."""
    return polynomials_of(model).state_space(model, output)


def polynomial_default_rule(model, speed) -> FrequencyGrid:
    """:func:`polynomial_rule` of the slowest speed and longest wheel lag of ``model``: the
    rule ``mean_square`` takes when none is given (the optimisers' default rule)."""
    return polynomial_rule(model, speed, None)


register_polynomial_path(mean_square=mean_square, response_psd=response_psd,
                         frequency_response=frequency_response, seat_exposure=seat_exposure,
                         modes=modes, state_space=state_space, output_units=output_units,
                         default_rule=polynomial_default_rule,
                         mean_squares_kernel=polynomial_mean_squares)
