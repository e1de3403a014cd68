"""The spectral entry points of any :class:`~suspopt.models.linear.LinearModel` (the modal path).

A model without closed forms of its own is computed from its second-order dynamics in
residue form (:mod:`suspopt.spectra.modal`: one eigen-decomposition per design, exact
poles, no solve per frequency), with the wheels' delays and the two tracks' coherence.
The mean square is the report's Eq. 26 with that gain::

    E[y^2] = sum_i |W(omega_i)|^2 G_y,zr(omega_i; v) w_i          [unit^2]

The default rule (:func:`default_rule`) is the half car's (the default rule's graded log
panels cut to at most :data:`~suspopt.spectra.grid.PHASE_PER_PANEL` rad of omega tau_max
each, tau_max the longest wheel delay at the slowest speed:
:func:`~suspopt.spectra.grid.delay_rule`; with no delay, :meth:`FrequencyGrid.default`),
and each design is checked against it from its **exact poles** (the roots of its
characteristic polynomial, or the eigenvalues of its state matrix:
:func:`~suspopt.spectra.modal.exact_poles`, whose call also hands the kernel the
transfer polynomials) and its undamped natural frequencies
(:func:`~suspopt.spectra.resolution.pole_flags`, the half car's criteria): a mode
outside the band is refused (SuspoptError), a resonance in the band with damping ratio
below :data:`~suspopt.spectra.kernel.UNDAMPED_RATIO` has an infinite mean square (inf,
with a SuspoptWarning), and a design with a resonance sharper than
:data:`~suspopt.spectra.kernel.MIN_PEAK_GAPS` node gaps is re-integrated on
:func:`~suspopt.spectra.resolution.refined_rule` of its exact poles and delay. The
accuracy claim is the half car's (:data:`~suspopt.spectra.polynomial.MEASURED_ERROR` for
the designs the rule resolves; the refined rule ~1e-15 a panel), checked for the seated
quarter car against a fine uniform rule in tests/test_engine_any_model.py.

These functions are reached through :func:`suspopt.rms` and the other entry points of
:mod:`suspopt.spectra.response`; they are registered for :class:`LinearModel` here.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from .._jax import is_tracer, jax, jit, jnp, x64
from ..budget import check_memory
from ..errors import ResourceLimitError, SuspoptError, check_positive, warn
from ..metrics.iso2631 import (
    REFERENCE_DURATION_HOURS,
    check_exposure_hours,
    weighting_magnitude_squared,
)
from ..models.batched_dynamics import power_of_two_at_least
from ..models.linear import LinearModel
from ..roads.psd import check_road
from . import modal
from .grid import (
    MAX_NODES,
    FrequencyGrid,
    check_grid,
    delay_cuts,
    delay_rule,
    delay_rule_size,
    max_delay,
    round_delay_up,
    rule_on_cuts,
)
from .kernel import batch_shape, check_speed, normalise_outputs, road_batch_shape
from .poles import modes_of_poles
from .registry import normalise_weighting, register_fast_path
from .resolution import cuts_of_keys, pole_flags, refined_rule, resolving_keys

__all__ = ["default_rule", "mean_square", "response_psd", "frequency_response",
           "seat_exposure", "Exposure", "modes", "state_space", "check_outputs", "max_lag",
           "column_psd", "resolve_designs", "check_finite_rule", "PEAK_GAPS", "axis_exposure",
           "MAX_RESOLVING_NODES", "graded_delay_rule", "linear_output_units", "padded_kernel",
           "padded_size", "exact_poles", "MAX_PADDED_DESIGNS"]


def max_lag(model: LinearModel) -> float:
    """The longest distance [m] between the foremost wheel and another (0: one axle)."""
    x = [w.position for w in model.wheels]
    return float(max(x) - min(x))


#: Most nodes :func:`default_rule` adds for the batch's resonances; beyond it the designs
#: whose resonances the delay rule does not resolve are re-integrated one by one.
MAX_RESOLVING_NODES = 8192

#: Node gaps a resonance's peak half-width must span on a given rule (the refinement
#: flag of :func:`resolve_designs`): zeta >= the half-width h of its Gauss-Legendre panel
#: (:data:`~suspopt.spectra.resolution.PANEL_RATIO`) is about 5 gaps at the panel centre
#: (pi h / 16).
PEAK_GAPS = 5.0


def default_rule(model: LinearModel, speed, f_min: float = 0.1, f_max: float = 50.0,
                 modes=None) -> FrequencyGrid:
    """The default rule of ``model`` at ``speed`` [m/s] over [f_min, f_max] [Hz].

    The panels of :func:`~suspopt.spectra.grid.delay_rule` for tau_max = (longest wheel
    distance) / (slowest speed) (rounded up to 3 digits; the default rule's panels when
    the model has no delay), plus graded panels at every resonance of the batch that
    they do not resolve (:func:`~suspopt.spectra.resolution.resolving_keys` of the exact
    poles, ``modes`` = (omega_n, zeta) or computed; zeta >= half-width of its panel:
    ~6e-13 a panel), Gauss-Legendre with 16 nodes a panel.  ResourceLimitError when the
    delay rule would exceed :data:`~suspopt.spectra.grid.MAX_NODES` (checked first).
    """
    v = float(np.min(check_speed(speed)))
    lag = max_lag(model)
    tau = round_delay_up(lag / v)
    nodes = delay_rule_size(tau, f_min, f_max)
    if nodes > MAX_NODES:
        tau_max = max_delay(f_min, f_max)
        raise ResourceLimitError(
            f"speed = {v:.3g} m/s is too slow for {model.name}'s rule: the wheel delay "
            f"{lag:g} m / v = {tau:.3g} s needs {nodes:,} nodes over {f_min:g}-{f_max:g} Hz, "
            f"more than the {MAX_NODES:,} allowed; give a speed >= {lag / tau_max:.3g} m/s "
            "or a narrower band")
    if modes is None:
        modes = modes_of_poles(_poles(model))
    graded = graded_delay_rule(tau, f_min, f_max, modes, f"{model.name} default")
    if graded is not None:
        return graded
    if tau == 0.0:
        return FrequencyGrid.default(f_min, f_max)
    return delay_rule(tau, float(f_min), float(f_max), f"{model.name} default")


def graded_delay_rule(tau: float, f_min: float, f_max: float, modes, name: str,
                      bucket: int | None = None) -> FrequencyGrid | None:
    """The panels of :func:`~suspopt.spectra.grid.delay_rule` for the delay ``tau`` [s]
    over [f_min, f_max] [Hz] plus graded panels at every resonance ``modes`` = (omega_n
    [rad/s], zeta [-], arrays of one shape) that they do not resolve
    (:func:`~suspopt.spectra.resolution.resolving_keys`: zeta >= the half-width of its
    panel, ~6e-13 a panel); None when they resolve every one, or when the graded panels
    would add more than :data:`MAX_RESOLVING_NODES` nodes (the designs are then flagged
    and re-integrated on their own rules).  Padded as
    :func:`~suspopt.spectra.grid.rule_on_cuts` pads (``bucket``)."""
    keys = resolving_keys(delay_cuts(tau, f_min, f_max), *modes, (f_min, f_max))
    return _graded_rule(tau, f_min, f_max, keys, name, bucket) if keys else None


@functools.lru_cache(maxsize=256)
def _graded_rule(tau, f_min, f_max, keys, name, bucket):
    """:func:`graded_delay_rule` of the resonances ``keys`` (cached: a rule is immutable,
    and calls on one batch of designs, or on designs near it, build the same one)."""
    base = delay_cuts(tau, f_min, f_max)
    extra = cuts_of_keys(keys, (f_min, f_max))
    panels = base.size - 1 + sum(c.size for c in extra)
    if panels * 16 > MAX_RESOLVING_NODES + base.size * 16:
        return None
    return rule_on_cuts([base] + extra, (f_min, f_max),
                        f"{name}, tau = {tau:.4g} s, graded at {len(extra)} resonance(s)",
                        bucket)


def check_finite_rule(grid) -> FrequencyGrid:
    """``grid`` checked (a FrequencyGrid over a finite band), else SuspoptError."""
    grid = check_grid(grid)
    if any(grid.whole_axis):
        raise SuspoptError(f"grid '{grid.name}' reaches f = 0 or f = inf; a LinearModel is "
                           "integrated over a finite band: give one, e.g. "
                           "grid=FrequencyGrid.default(0.01, 100) or grid=None")
    return grid


def check_outputs(model: LinearModel, output) -> tuple[tuple[str, ...], bool]:
    """(checked output names, whether a single name was given) of ``model``."""
    return normalise_outputs(output, model.check_output)   # the model's own message


def _trailing(x, n=1):
    x = jnp.asarray(x, dtype=jnp.float64)
    return x.reshape(x.shape + (1,) * n)


#: Least speeds and nodes a concrete :func:`column_psd` is computed at, and most nodes
#: it pads (:func:`_padded_column_psd`).
PSD_PAD_SPEEDS, PSD_PAD_NODES, _MAX_PSD_NODES = 128, 1024, 1 << 16


def column_psd(road, speed, omega, weights, weightings):
    """q (..., O, N): G_zr(omega; v) w |W_o|^2 for each output's weighting (None: none),
    the batch of road and speed in front (pure jax; one compiled call where the road is a
    pytree of numbers, as the package's roads are; concrete calls on a padded size)."""
    leaves = jax.tree_util.tree_leaves(road)
    if leaves and all(isinstance(x, (jax.Array, np.ndarray, float, int, np.floating))
                      for x in leaves):
        padded = _padded_column_psd(road, speed, omega, weights, tuple(weightings))
        if padded is not None:
            return padded
        return _column_psd(road, jnp.asarray(speed, dtype=jnp.float64), omega, weights,
                           tuple(weightings))
    return _column_psd_eager(road, speed, omega, weights, weightings)


def _padded_column_psd(road, speed, omega, weights, weightings):
    """:func:`_column_psd` of concrete numbers on a padded size (numpy), else None: speeds
    flattened and padded to a power of two (>= :data:`PSD_PAD_SPEEDS`), nodes (and their
    weights) to >= :data:`PSD_PAD_NODES`, with copies of the last one, and a column for
    each distinct weighting (and None) in a fixed order, so that calls of many sizes and
    weightings share one compile (issue 19).  Elementwise in both axes, so each value is
    the unpadded call's bit for bit (tests/test_linear_padding.py); a road with a batch of
    its own, or traced numbers, take the unpadded call."""
    concrete = [speed, omega, weights, *jax.tree_util.tree_leaves(road)]
    if any(is_tracer(x) for x in concrete) or road_batch_shape(road) != ():
        return None
    v, om, w = (np.asarray(x, dtype=np.float64) for x in (speed, omega, weights))
    if om.ndim != 1 or w.ndim > 1 or (w.ndim == 1 and w.shape != om.shape) or v.size == 0:
        return None
    size = power_of_two_at_least(v.size, PSD_PAD_SPEEDS)
    nodes = power_of_two_at_least(om.size, PSD_PAD_NODES)
    if size > MAX_PADDED_DESIGNS or nodes > _MAX_PSD_NODES:
        return None
    # one column per distinct weighting, in one order whatever the outputs ask for (the
    # static argument of the compile), then gathered
    distinct = (None, *sorted({x for x in weightings if x is not None}))
    q = _column_psd(road, _pad_first(v.reshape(-1), size), _pad_first(om, nodes),
                    _pad_first(w, nodes) if w.ndim else w, distinct)
    q = np.asarray(q)[:v.size][:, [distinct.index(x) for x in weightings], :om.size]
    return q.reshape(v.shape + q.shape[1:])


@functools.partial(jit, static_argnames=("weightings",))
def _column_psd(road, speed, omega, weights, weightings):
    return _column_psd_eager(road, speed, omega, weights, weightings)


def _column_psd_eager(road, speed, omega, weights, weightings):
    road_e = jax.tree_util.tree_map(_trailing, road)
    q0 = road_e.psd(omega, _trailing(speed)) * weights
    f_hz = omega / (2 * jnp.pi)
    by = {w: q0 if w is None else q0 * weighting_magnitude_squared(w, f_hz)
          for w in dict.fromkeys(weightings)}
    return jnp.stack([by[w] for w in weightings], axis=-2)


def _gamma(model, road, v, omega, coherence, paired):
    """The tracks' coherence shaped for the power (..., [C,] 1, N): the road's
    (:func:`~suspopt.spectra.modal.track_coherence`) unless ``coherence`` is given."""
    if coherence is None:
        coherence = modal.track_coherence(model, road, v, np.asarray(omega), paired)
    g = (jnp if is_tracer(coherence) else np).asarray(coherence, dtype=np.float64)
    return g[..., None, :] if g.ndim else g


#: Most designs a call of the kernel pads to a fixed size (:func:`padded_size`); larger
#: batches are computed at their own size (their compile is small beside their work).
MAX_PADDED_DESIGNS = 4096


def padded_size(n: int) -> int:
    """The fixed size a batch of ``n`` designs is padded to: n up to 4, else the smallest
    of 1.25 2^k, 1.5 2^k, 1.75 2^k, 2^(k + 1) that is >= n (2^k < n), so that calls of
    many sizes share a few compiled kernels (at most 25 % more work)."""
    n = int(n)
    if n <= 4:
        return n
    k = (n - 1).bit_length() - 1                       # 2^k < n <= 2^(k + 1)
    return next(m << (k - 2) for m in (5, 6, 7, 8) if m << (k - 2) >= n)


def _pad_first(x, size):
    """``x`` padded along its first axis to ``size`` with copies of its last entry (numpy
    where ``x`` is concrete: one transfer, not a dispatch per operation)."""
    xp = jnp if is_tracer(x) else np
    x = xp.asarray(x, dtype=np.float64)
    if x.ndim == 0 or x.shape[0] >= size:
        return x
    return xp.concatenate([x, xp.broadcast_to(x[-1:], (size - x.shape[0],) + x.shape[1:])])


def _padded_model(model: LinearModel, size: int) -> LinearModel:
    """The designs of ``model`` as a flat batch padded to ``size`` with copies of the last
    one (its pytree rebuilt: the structure was checked when the model was built)."""
    shape = model.shape

    def flat_one(v):
        if not is_tracer(v) and np.ndim(v) == 0:           # a number: its copies at once
            return np.full(size, v, dtype=np.float64)
        xp = jnp if is_tracer(v) else np
        return _pad_first(xp.reshape(xp.broadcast_to(xp.asarray(v, dtype=np.float64), shape),
                                     (-1,)), size)

    flat = {k: flat_one(v) for k, v in model.values.items()}
    leaves, treedef = jax.tree_util.tree_flatten(model)
    if len(leaves) != len(flat):
        return model.replace(**flat)
    return jax.tree_util.tree_unflatten(treedef, [flat[k] for k in model.fields])


def exact_poles(model: LinearModel, transfer_polynomials: bool = False):
    """:func:`~suspopt.spectra.modal.exact_poles` on a flat batch padded to
    :func:`padded_size` (a few compiled kernels for many batch sizes).  The same poles to
    rounding, not bit for bit: for the quarter car written through the contract, 11 of 12
    batches of 7 or 13 designs (padded to 8 or 16) gave poles 6e-15 to 2.7e-13 relative
    from the unpadded call's (measured 2026-12-21); single designs matched.  With
    ``transfer_polynomials`` also the padded batch's transfer polynomials (or None), for
    :func:`padded_kernel`'s ``tf``."""
    shape = model.shape
    designs = math.prod(shape)
    if designs > MAX_PADDED_DESIGNS or designs == 0:
        return modal.exact_poles(model, transfer_polynomials)
    got = modal.exact_poles(_padded_model(model, padded_size(designs)), transfer_polynomials)
    poles = tuple(x[:designs].reshape(shape + x.shape[1:]) for x in got[:2])
    return poles + got[2:]


def _poles(model: LinearModel):
    """:func:`~suspopt.spectra.modal.poles`; a single design through :func:`exact_poles` (a
    batch of one): the same poles bit for bit (30 full-car designs checked 2026-12-21) and
    the compile that ``mean_square`` of that design uses, not one more."""
    return exact_poles(model)[0] if model.shape == () else modal.poles(model)


def padded_kernel(model, tau, omega, q, gamma, outputs, paired, checks, tf=None):
    """:func:`~suspopt.spectra.modal.column_mean_squares` on a fixed batch size: a flat
    batch of at most :data:`MAX_PADDED_DESIGNS` designs padded with copies of its last
    design (their results dropped), so that calls of many batch sizes reuse a few
    compiled kernels; each design's numbers are the unpadded call's, bit for bit (checked
    in tests/test_engine_any_model.py).  The nodes are not padded: XLA's order of
    summation along them depends on their number (zero-weight nodes change the last bit).
    ``tf``: the transfer polynomials of :func:`exact_poles` of the same model (padded as
    here), or None."""
    shape = model.shape
    designs = math.prod(shape)
    if designs > MAX_PADDED_DESIGNS or designs == 0:
        return modal.column_mean_squares(model, tau, omega, q, gamma, outputs, paired, checks,
                                         tf)
    size = padded_size(designs)
    model = _padded_model(model, size)
    if paired:
        tau, q = _pad_first(tau, size), _pad_first(q, size)
        gamma = _pad_first(gamma, size)
        rest = ()
    else:
        if jnp.ndim(gamma) > 3:                     # per design: (design..., C, 1, N)
            g = jnp.broadcast_to(gamma, shape + gamma.shape[-3:])
            gamma = _pad_first(g.reshape((designs,) + g.shape[-3:]), size)
        rest = (tau.shape[0],)
    out, poles, free = modal.column_mean_squares(model, tau, omega, q, gamma, outputs, paired,
                                                 checks, tf)
    if not is_tracer(out):                          # slices in numpy, not dispatched
        out, poles, free = (None if x is None else np.asarray(x) for x in (out, poles, free))
    out = out[:designs].reshape(shape + rest + (len(outputs),))
    if checks:
        poles, free = (x[:designs].reshape(shape + x.shape[1:]) for x in (poles, free))
    return out, poles, free


def _evaluate(model, road, speed, outputs, weightings, grid, shape, coherence=None,
              checks=True, tf=None):
    """(values (shape + (O,)), poles, free) on ``grid``: the designs against the columns of
    (road, speed) (one product for a one-wheel model), or design by design when both
    are batched (:func:`~suspopt.spectra.modal.column_mean_squares`).  ``coherence``
    None: the road's between the model's tracks; ``checks`` False: no poles (None);
    ``tf`` the model's transfer polynomials (:func:`exact_poles`) or None."""
    omega, weights = np.asarray(grid.omega), np.asarray(grid.weights)     # numpy: no dispatch
    cols = tuple(np.broadcast_shapes(np.shape(speed), road_batch_shape(road)))
    paired = model.shape != () and cols != ()
    if paired:
        v = np.broadcast_to(speed, shape).ravel()
        tau = modal.delays(model, v)                # (B, W); refuses a batch of geometries
        flat = {k: np.broadcast_to(np.asarray(v), shape).ravel() for k, v in model.values.items()}
        model = model.replace(**flat)
        road_b = jax.tree_util.tree_map(
            lambda leaf: np.broadcast_to(np.asarray(leaf), shape).ravel(), road) \
            if road_batch_shape(road) != () else road
        q = column_psd(road_b, v, omega, weights, weightings)             # (B, O, N)
        gamma = _gamma(model, road_b, v, omega, coherence, True)           # (B, 1, N)
        out, poles, free = padded_kernel(model, tau, omega, q, gamma, outputs, True, checks)
        if checks:
            poles, free = (np.asarray(x).reshape(shape + x.shape[-1:]) for x in (poles, free))
        return np.asarray(out).reshape(shape + (len(outputs),)), poles, free
    v = np.broadcast_to(speed, cols).ravel()
    road_c = road
    if road_batch_shape(road) != ():
        road_c = jax.tree_util.tree_map(
            lambda leaf: np.broadcast_to(np.asarray(leaf), cols).ravel(), road)
    q = column_psd(road_c, v, omega, weights, weightings)
    q = (jnp if is_tracer(q) else np).broadcast_to(q, (v.size,) + q.shape[-2:])  # (C, O, N)
    tau = modal.delays(model, v)                                        # (C, W)
    gamma = _gamma(model, road_c, v, omega, coherence, False)             # (..., C, 1, N)
    out, poles, free = padded_kernel(model, tau, omega, q, gamma, outputs, False, checks, tf)
    return np.asarray(out).reshape(shape + (len(outputs),)), poles, free


def _pick_model(model: LinearModel, shape, j) -> LinearModel:
    return model.replace(**{k: float(np.broadcast_to(np.asarray(v), shape).ravel()[j])
                            for k, v in model.values.items()})


def _pick(tree, shape, j):
    return jax.tree_util.tree_map(
        lambda leaf: float(np.broadcast_to(np.asarray(leaf, dtype=float), shape).ravel()[j]),
        tree)


def _outside_message(model, f, shape, grid, j) -> str:
    lo, hi = grid.band
    omega, zeta = (np.broadcast_to(x, shape + x.shape[-1:]).reshape(-1, x.shape[-1])[j]
                   for x in f["modes"])
    free = np.broadcast_to(f["free"], shape + f["free"].shape[-1:]).reshape(
        -1, f["free"].shape[-1])[j] / (2 * np.pi)
    out = [x for x in free if not lo <= x <= hi]
    if out:
        what = f"an undamped natural frequency of {out[0]:.3g} Hz"
    else:
        k = int(np.flatnonzero((zeta < 1) & ~((omega >= 2 * np.pi * lo)
                                               & (omega <= 2 * np.pi * hi)))[0])
        what = f"a resonance at {omega[k] / (2 * np.pi):.3g} Hz (damping ratio {zeta[k]:.3g})"
    n = int(np.broadcast_to(f["outside"], shape).sum())
    at = tuple(int(i) for i in np.unravel_index(j, shape))
    where = "" if math.prod(shape) == 1 else f"entry {at} of the batch {tuple(shape)} ({n} of " \
                                             f"{math.prod(shape)}): "
    values = ", ".join(f"{k} = {v:g}" for k, v in _pick(model.values, shape, j).items())
    return (f"{where}{model.name} ({values}) has {what}, which lies outside the band "
            f"{lo:g}-{hi:g} Hz and misses its peak (the rms would be underestimated); widen "
            "the band, e.g. grid=FrequencyGrid.default(0.01, 100), or change the design")


def resolve_designs(model, road, speed, outputs, weightings, grid, values, poles, free,
                    shape, coherence=None, modes=None):
    """``values`` (shape + (O,)) with the designs the rule cannot integrate replaced (module
    docstring): SuspoptError where a mode lies outside the band, inf with a
    SuspoptWarning where undamped, the refined rule of the exact poles where sharp.
    ``modes``: (omega_n, zeta) of ``poles`` where the caller has them."""
    f = pole_flags(np.asarray(poles), grid, np.asarray(free), PEAK_GAPS, modes)
    outside = np.broadcast_to(f["outside"], shape).ravel()
    if outside.any():
        raise SuspoptError(_outside_message(model, f, shape, grid,
                                            int(np.flatnonzero(outside)[0])))
    undamped = np.broadcast_to(f["undamped"], shape).ravel()
    sharp = np.broadcast_to(f["sharp"], shape).ravel() & ~undamped
    if not (undamped.any() or sharp.any()):
        return values
    values = np.array(values, dtype=np.float64).reshape(-1, len(outputs))
    if undamped.any():
        warn(f"infinite mean square: {int(undamped.sum())} of {undamped.size} designs of "
             f"{model.name} have a resonance in the band with no damping (damping ratio "
             "below 1e-9); give its dampers > 0")
        values[undamped] = math.inf
    omega_n, zeta = (np.broadcast_to(x, shape + x.shape[-1:]).reshape(-1, x.shape[-1])
                     for x in f["modes"])
    for j in np.flatnonzero(sharp):
        v_j = float(np.broadcast_to(speed, shape).ravel()[j])
        one = _pick_model(model, shape, j)
        road_j = road if road_batch_shape(road) == () else _pick(road, shape, j)
        g = refined_rule((omega_n[j], zeta[j]), max_lag(model) / v_j, grid)
        got, _p, _f = _evaluate(one, road_j, v_j, outputs, weightings, g, (), coherence)
        values[j] = got
    return values.reshape(shape + (len(outputs),))


def _check_kernel_memory(model, shape, nodes: int, n_outputs: int) -> None:
    designs = math.prod(shape)
    wheels = len(model.wheels)
    n = model.coordinates
    check_memory(8.0 * designs * nodes * (4 * n + n_outputs * (2 * wheels + 4)),
                 f"the mean squares of {designs} designs of {model.name} x {n_outputs} outputs "
                 f"on a rule of {nodes} nodes",
                 "give fewer designs at once (or use suspopt.sweep, which works in blocks)")


@x64
def mean_square(model: LinearModel, road, speed, output, grid=None, weighting=None):
    """Mean square [unit^2] of ``output`` of any LinearModel (module docstring).

    Same arguments as :func:`suspopt.rms`: ``weighting`` one ISO 2631-1 name (applied to
    every m/s^2 output) or a mapping output -> name; ``grid`` a finite-band rule or None
    (:func:`default_rule`).  The model's fields, the road and the speed broadcast.
    """
    check_road(road)
    outputs, single = check_outputs(model, output)
    weightings = normalise_weighting(weighting, outputs, model)
    speed = check_speed(speed)
    shape = batch_shape(model, road, speed, "model")
    modes = tf = None
    if grid is None:        # the exact poles once: they size the rule and check it
        poles, free, tf = exact_poles(model, transfer_polynomials=True)
        modes = modes_of_poles(poles)
        g = default_rule(model, speed, modes=modes)
    else:
        g = check_finite_rule(grid)
    _check_kernel_memory(model, shape, g.size, len(outputs))
    values, p_k, f_k = _evaluate(model, road, speed, outputs, weightings, g, shape,
                                 checks=grid is not None, tf=tf)
    if grid is not None:
        poles, free = p_k, f_k
    values = resolve_designs(model, road, speed, outputs, weightings, g, values, poles, free,
                             shape, modes=modes)
    vals = [values[..., i] for i in range(len(outputs))]
    vals = [float(v) if v.ndim == 0 else np.array(v) for v in vals]
    return vals[0] if single else dict(zip(outputs, vals, strict=True))


@x64
def frequency_response(model: LinearModel, f_hz, output: str, speed=None):
    """H(j omega) of ``output`` to the road [unit/m], complex, shape batch + np.shape(f_hz).

    A model with one wheel needs no ``speed``; with several wheels ``speed`` [m/s] gives
    their delays and H is the response to the single track (two-track models: the
    response to both tracks moving together, coherence 1).
    """
    (name,), _single = check_outputs(model, output)
    f = np.asarray(f_hz, dtype=np.float64)
    if not np.all(np.isfinite(f)) or np.any(f < 0):
        raise SuspoptError(f"f_hz = {f_hz!r} must be finite and >= 0 [Hz]")
    o = model.output_names.index(name)
    omega = jnp.asarray(2 * np.pi * f.ravel())
    if len(model.wheels) == 1:
        h = np.asarray(modal.frequency_response(model, omega))[..., o, 0, :]
    else:
        if speed is None:
            raise SuspoptError(f"speed is None; {model.name} has {len(model.wheels)} wheels "
                               "whose delays depend on the speed: give speed [m/s]")
        if not is_tracer(speed):
            speed = float(np.ravel(check_speed(speed))[0]) if np.ndim(speed) == 0 else \
                check_speed(speed)
        h = np.asarray(modal.frequency_response(model, omega, speed))[..., o, :]
    return h.reshape(h.shape[:-1] + f.shape)


@x64
def response_psd(model: LinearModel, road, speed, output, f_hz, weighting=None):
    """G_y(omega) = |W|^2 G_y,zr [unit^2/(rad/s)] at ``f_hz`` [Hz] > 0 (Eq. 25 with the
    delays and, on two tracks, the road's coherence: :func:`~suspopt.spectra.modal.
    gain_squared`); a tuple of outputs gives a dict."""
    check_road(road)
    outputs, single = check_outputs(model, output)
    weightings = normalise_weighting(weighting, outputs, model)
    speed = check_speed(speed)
    shape = batch_shape(model, road, speed, "model")
    f = np.asarray(f_hz, dtype=np.float64) if not isinstance(f_hz, str) else None
    if f is None or not np.all(np.isfinite(f)) or np.any(f <= 0):
        check_positive("f_hz", f_hz, " [Hz]")
    flat_v = np.broadcast_to(speed, shape).reshape(-1) if np.ndim(speed) else None
    out = {}
    if modal.track_groups(model)[1]:                 # two tracks: the road's coherence
        flat_v = np.broadcast_to(speed, shape).reshape(-1)
        roads = [road if road_batch_shape(road) == () else _pick(road, shape, j)
                 for j in range(flat_v.size)]
        omega = 2 * np.pi * f.ravel()
    for k, w in zip(outputs, weightings, strict=True):
        if modal.track_groups(model)[1]:
            h2 = np.stack([modal.gain_squared(_pick_model(model, shape, j), roads[j], omega,
                                              float(v), k) for j, v in enumerate(flat_v)])
            g_road = np.asarray(column_psd(road, np.asarray(speed, dtype=float),
                                           jnp.asarray(omega), 1.0, (w,)))
            g_road = g_road[..., 0, :].reshape(g_road.shape[:-2] + f.shape)
            g = h2.reshape(shape + f.shape) * g_road
            out[k] = np.array(np.broadcast_to(g, shape + f.shape))
            continue
        if flat_v is None:
            h = frequency_response(model, f, k, float(speed))
        else:                               # the delays differ per speed: one at a time
            h = np.stack([frequency_response(_pick_model(model, shape, j), f, k, v)
                          for j, v in enumerate(flat_v)]).reshape(shape + f.shape)
        g_road = np.asarray(column_psd(road, np.asarray(speed, dtype=float),
                                       jnp.asarray(2 * np.pi * f.ravel()), 1.0, (w,)))
        g_road = g_road[..., 0, :].reshape(g_road.shape[:-2] + f.shape)
        g = np.abs(h) ** 2 * g_road
        out[k] = np.array(np.broadcast_to(g, shape + f.shape))
    return out[outputs[0]] if single else out


@dataclasses.dataclass(frozen=True)
class Exposure:
    """Whole-body vibration of a model on each of its ISO 2631-1 axes (Annex B).

    Attributes
    ----------
    a_w : dict of str to float or ndarray
        Axis -> frequency-weighted rms of its output [m/s^2].
    value : float or ndarray
        max over the axes of k_axis a_w,axis [m/s^2] (times sqrt(hours / 8) for A(8)).
    binding : str or ndarray of str
        The axis that gives ``value``.
    hours : float or None
        Exposure duration [h] for A(8), or None.
    """

    a_w: dict
    value: object
    binding: object
    hours: float | None

    def __getattr__(self, name):
        if name.startswith("a_w") and len(name) == 4 and name[3] in self.__dict__["a_w"]:
            return self.__dict__["a_w"][name[3]]
        raise AttributeError(name)


@x64
def seat_exposure(model: LinearModel, road, speed, grid=None, hours=None) -> Exposure:
    """Per-axis weighted rms and the highest k a_w of the model's exposure axes (EU
    2002/44/EC Annex B; ISO 2631-1 Annex B): ``model.exposure`` axis -> (output,
    weighting, k); ``hours`` gives A(8) = k a_w sqrt(hours / 8 h)."""
    axes = model.exposure
    if not axes:
        raise SuspoptError(f"{model.name} declares no exposure axes; give exposure={{'z': "
                           "(output, 'Wk', 1.0)}} to so.LinearModel")
    if hours is not None:
        hours = float(check_exposure_hours(hours, allow_zero=False))
    a_w = {axis: np.sqrt(mean_square(model, road, speed, output, grid, {output: w}))
           for axis, (output, w, _k) in axes.items()}
    return axis_exposure(axes, a_w, hours)


def axis_exposure(axes, a_w: dict, hours) -> Exposure:
    """The :class:`Exposure` of weighted rms values ``a_w`` (axis -> [m/s^2]) on ``axes``
    (axis -> (output, weighting, k)): value = max_axis k a_w sqrt(hours / 8 h) (EU
    2002/44/EC Annex B; ISO 2631-1 Annex B), the first axis of the highest binding;
    ``hours`` checked (or None: rms terms)."""
    factor = 1.0 if hours is None else math.sqrt(hours / REFERENCE_DURATION_HOURS)
    scaled = {axis: k * a_w[axis] * factor for axis, (_o, _w, k) in axes.items()}
    names = list(scaled)
    stack = np.stack([np.asarray(scaled[a], dtype=float) for a in names])
    value = stack.max(axis=0)
    binding = np.asarray(names)[np.argmax(stack, axis=0)]
    if np.ndim(value) == 0:
        return Exposure({a: float(x) for a, x in a_w.items()}, float(value), str(binding), hours)
    return Exposure(a_w, value, binding, hours)


@x64
def modes(model: LinearModel) -> dict:
    """The exact modes of the designs from the eigenvalues of the state matrix.

    ``{"mode_1": {"natural_hz", "damped_hz", "damping_ratio"}, ...}`` sorted by natural
    frequency; a complex pair lambda gives omega_n = |lambda|, zeta = -Re lambda / |lambda|,
    omega_d = |Im lambda|; two real poles l_1, l_2 a mode of omega_n = sqrt(l_1 l_2),
    zeta >= 1, omega_d = 0 (:func:`~suspopt.spectra.poles.modes_of_poles`).  Floats, or
    arrays of ``model.shape``.  A model that states ``mode_directions()`` (name -> a
    direction in its coordinates) gets its modes by name instead, with each mode's energy
    share (:func:`suspopt.spectra.mode_names.named_modes`).
    """
    directions = getattr(model, "mode_directions", None)
    if directions is not None:
        from .mode_names import named_modes
        return named_modes(model, directions())
    lam = _poles(model)
    omega, zeta = modes_of_poles(lam)
    damped = np.where(zeta < 1.0, omega * np.sqrt(np.maximum(1.0 - zeta ** 2, 0.0)), 0.0)
    out = {}
    for k in range(omega.shape[-1]):
        vals = (omega[..., k] / (2 * np.pi), damped[..., k] / (2 * np.pi), zeta[..., k])
        if model.shape == ():
            vals = tuple(float(v) for v in vals)
        out[f"mode_{k + 1}"] = dict(zip(("natural_hz", "damped_hz", "damping_ratio"), vals,
                                        strict=True))
    return out


def state_space(model: LinearModel, output=None):
    """(A, B, C, D) of the first design (:func:`suspopt.spectra.modal.state_space`);
    ``output`` a name or a sequence of names (default all)."""
    outputs = None if output is None else check_outputs(model, output)[0]
    return modal.state_space(model, outputs)


def linear_output_units(model: LinearModel) -> dict[str, str]:
    """Output name -> unit of a LinearModel (its outputs' units)."""
    return model.output_units


register_fast_path(LinearModel, mean_square=mean_square, response_psd=response_psd,
                   frequency_response=frequency_response, seat_exposure=seat_exposure,
                   modes=modes, state_space=state_space, output_units=linear_output_units,
                   default_rule=default_rule)
