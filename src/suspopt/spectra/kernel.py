"""Frequency-domain quadrature: response PSDs, mean squares and rms values.

The response PSD of an output y to the road (the report's Eq. 25, with an
optional ISO 2631-1 weighting W) is::

    G_y(omega) = |W(omega)|^2 |H(j omega)|^2 G_zr(omega; v)      [unit^2 / (rad/s)]

and its mean square is the integral over the frequency band (Eq. 26)::

    E[y^2] = integral G_y(omega) d omega  ~=  sum_i G_y(omega_i) w_i

over the nodes and weights of a :class:`~suspopt.spectra.grid.FrequencyGrid`
(default: 256 Gauss-Legendre nodes over the report's 0.1-50 Hz).

:func:`mean_squares` is the package's one mean-square kernel (jitted, moment form);
:func:`mean_square`, :func:`rms` and :func:`response_psd` are the entry points.  They
first check that the rule converges for every design, from its exact modes (the poles of
Delta, :mod:`suspopt.spectra.poles`; flagged by :func:`unresolved_designs`, classified by
:func:`resolve_flagged`): an undamped resonance in the band gives inf (with a
RuntimeWarning saying why); a mode outside a finite band is refused
(:class:`~suspopt.errors.SuspoptError`: a bounce below 0.1 Hz underestimates travel ~2x);
a peak narrower than the rule's node spacing (a few Ns/m, or a 1e6 Ns/m damper locking the
suspension on an undamped tyre) is re-integrated on a rule refined at the resonance
(:func:`refined_grid`).  On the whole axis (``FrequencyGrid.default(0, math.inf)``) an
output whose integral diverges at an open end is refused (:func:`check_whole_axis`).
"""

from __future__ import annotations

import functools
import math
import types

import numpy as np

from .._jax import jax, jit, jnp, x64
from ..errors import SuspoptError, check_positive, warn
from ..metrics.iso2631 import WEIGHTINGS, weighting_magnitude_squared
from ..models.quarter_car import (
    NUMERATOR_TERMS,
    OUTPUTS,
    check_output,
    check_quarter_car,
    combine_moments,
    gain_node_factor,
    gain_numerator,
    gain_squared,
    inverse_delta_squared,
    modes,
    moment_columns,
)
from ..models.quarter_car import frequency_response as quarter_car_response
from ..models.quarter_car import state_space as quarter_car_state_space
from ..models.vehicle import QuarterCar
from ..roads.psd import check_road  # noqa: F401 - one road validator (road.py), re-exported
from .grid import (
    DEFAULT_ZONES,
    TAIL_LIMITS,
    FrequencyGrid,
    check_grid,
    default_grid,
    resonance_rule,
)
from .peaks import peak_gap_counts, resolvable_half_widths
from .poles import mode_estimates, quarter_car_delta, quarter_car_undamped, quartic_modes
from .registry import register_fast_path, weighting_per_output
from .rule_batches import design_loop, evaluate_on_rules, padded_block, road_rows, speed_blocks

__all__ = ["rms_of", "FrequencyGrid", "response_psd", "mean_square", "rms", "normalise_outputs",
           "default_grid", "check_grid", "psd_kernel", "DEFAULT_ZONES", "mean_squares",
           "batch_shape", "road_batch_shape", "check_weighting", "check_speed", "check_road",
           "MAX_SPEED", "MIN_PEAK_GAPS", "mode_estimates",
           "unresolved_designs", "checked_mean_squares", "resolve_flagged", "refined_grid",
           "check_whole_axis", "UNDAMPED_RATIO", "FLAG_MARGIN", "quarter_car_weighting",
           "quarter_car_frequency_response", "quarter_car_output_units"]

#: Highest vehicle speed accepted [m/s] (720 km/h, above any road vehicle: beyond it the
#: model's numbers mean nothing and v^(w-1) overflows).
MAX_SPEED = 200.0

#: Node gaps of a Gauss-Legendre panel's centre a resonance's half-width asin(zeta) must
#: span (:func:`~suspopt.spectra.peaks.peak_gap_counts`: 5.08 for 16 nodes a panel and
#: 1e-12); the flags use the rule's per-interval half-widths (which count the gaps at panel
#: ends and beside a peak: :attr:`~suspopt.spectra.grid.FrequencyGrid.peak_half_widths`).
MIN_PEAK_GAPS = peak_gap_counts()[0]


# --------------------------------------------------------------------------- validators
def normalise_outputs(output, check=check_output) -> tuple[tuple[str, ...], bool]:
    """Return (tuple of checked output names, whether a single name was given).

    ``check`` validates one name (default the quarter car's
    :func:`~suspopt.models.quarter_car.check_output`; the half car passes its own)."""
    if isinstance(output, str):
        return (check(output),), True
    try:
        names = tuple(output)
    except TypeError:
        raise SuspoptError(f"output = {output!r} must be a name or a sequence of names") from None
    if not names:
        raise SuspoptError("output is empty; give at least one output name")
    return tuple(check(n) for n in names), False


def check_weighting(weighting) -> str | None:
    """Validate an ISO 2631-1 weighting name (None: no weighting)."""
    if weighting is not None and (not isinstance(weighting, str) or weighting not in WEIGHTINGS):
        raise SuspoptError(f"weighting = {weighting!r} is not known; allowed: None, "
                           f"{', '.join(WEIGHTINGS)}")
    return weighting


def check_speed(speed, name: str = "speed", one_d: bool = False) -> np.ndarray:
    """Validate vehicle speed(s) v [m/s]: finite, > 0 and <= :data:`MAX_SPEED`.

    Returns a float64 array (1-D and non-empty with ``one_d``).
    """
    try:
        arr = np.asarray(speed, dtype=np.float64)
    except (TypeError, ValueError):
        raise SuspoptError(f"{name} = {speed!r} is not a number; give speeds > 0 "
                           "[m/s]") from None
    if one_d:
        if arr.ndim > 1:
            raise SuspoptError(f"{name} has shape {arr.shape}; give a number or a 1-D array "
                               "[m/s]")
        arr = arr.reshape(-1)
        if arr.size == 0:
            raise SuspoptError(f"{name} is empty; give at least one speed > 0 [m/s]")
    check_positive(name, arr, " [m/s]")
    if np.any(arr > MAX_SPEED):
        raise SuspoptError(f"{name} = {float(arr.max()):g} m/s is not allowed; it must be <= "
                           f"{MAX_SPEED:g} m/s ({MAX_SPEED * 3.6:g} km/h)")
    return arr


# --------------------------------------------------------------------------- kernels
def _trailing(x, n=1):
    x = jnp.asarray(x, dtype=jnp.float64)
    return x.reshape(x.shape + (1,) * n)


def psd_kernel(qc, road, speed, omega, outputs, weighting):
    """Response PSDs on ``omega`` (last axis), one array per output (pure jax).

    G_y = |W|^2 |H(j omega)|^2 G_zr(omega; v) (Eq. 25), |H|^2 from
    :func:`~suspopt.models.quarter_car.gain_squared`; W of ``sprung_accel`` only."""
    qc_e, road_e = (jax.tree_util.tree_map(_trailing, x) for x in (qc, road))
    omega = jnp.asarray(omega, dtype=jnp.float64)
    g_road = road_e.psd(omega, _trailing(speed))
    out = []
    for name, h2 in zip(outputs, gain_squared(qc_e, omega, tuple(outputs)), strict=True):
        g = h2 * g_road
        if name == "sprung_accel" and weighting is not None:
            g = g * weighting_magnitude_squared(weighting, omega / (2 * jnp.pi))
        out.append(g)
    return out


#: :func:`psd_kernel` compiled once per shape (eagerly: ~20 compiles a call shape).
_psd_kernel_jit = jit(psd_kernel, static_argnames=("outputs", "weighting"))


@functools.partial(jit, static_argnames=("outputs", "weighting"))
def mean_squares(qc, road, speed, omega, weights, outputs, weighting):
    """The package's one mean-square kernel: E[y^2] of each of ``outputs`` (pure jax, jitted).

    E[y^2] = sum_i |W(omega_i)|^2 |H_y(j omega_i)|^2 G_zr(omega_i; v) w_i  (the report's
    Eq. 26), in moment form: |H_y|^2 = n_y(x) N_y(x) / |Delta|^2 with x = omega^2
    (:func:`~suspopt.models.quarter_car.gain_numerator`), so
    E[y^2] = sum_j a_j S_j with S_j = sum_i (1/|Delta_i|^2) x_i^j n_y(x_i) |W_i|^2 G_i w_i
    (:func:`~suspopt.models.quarter_car.moment_columns`,
    :func:`~suspopt.models.quarter_car.combine_moments`).
    The design batch costs one division per design and node; the sums are one
    matrix product when road, speed and tyre are not batched (the usual case),
    otherwise a broadcast reduction.  Agrees with summing :func:`psd_kernel`
    to rounding (tests/test_moment_form.py).

    A kernel (call it inside ``@x64``; jit, grad and vmap go through it): one compile per
    argument shape, ``outputs`` and ``weighting``.

    Parameters
    ----------
    qc : QuarterCar
        Designs [SI]; fields broadcast together (the batch).
    road : road pytree
        Road spectrum with ``psd(omega, speed)`` (PowerLawRoad, TabulatedRoad).
    speed : array
        Speed [m/s], broadcasting with the batch.
    omega, weights : array (N,)
        Quadrature nodes [rad/s] and weights [rad/s] (:class:`FrequencyGrid`).
    outputs : tuple of str
        Checked output names (:func:`normalise_outputs`).
    weighting : str or None
        ISO 2631-1 weighting of ``sprung_accel`` (:func:`check_weighting`).

    Returns
    -------
    tuple of arrays
        Mean square per output [unit^2], shaped like the broadcast batch.
    """
    qc_e = jax.tree_util.tree_map(_trailing, qc)
    road_e = jax.tree_util.tree_map(_trailing, road)
    omega = jnp.asarray(omega, dtype=jnp.float64)
    x = omega * omega
    q0 = road_e.psd(omega, _trailing(speed)) * weights
    inv = inverse_delta_squared(qc_e, x)
    cols = []
    for name in outputs:
        q = q0 * gain_node_factor(qc_e.tyre_stiffness, qc_e.tyre_damping, x, name)
        if name == "sprung_accel" and weighting is not None:
            q = q * weighting_magnitude_squared(weighting, omega / (2 * jnp.pi))
        cols += moment_columns(q, x, name)
    if all(c.ndim == 1 for c in cols):
        moments = inv @ jnp.stack(cols, axis=-1)
        moments = [moments[..., k] for k in range(len(cols))]
    else:
        moments = [jnp.sum(inv * c, axis=-1) for c in cols]
    out, k = [], 0
    for name in outputs:
        n = NUMERATOR_TERMS[name]
        out.append(combine_moments([jnp.asarray(a) for a in gain_numerator(qc, name)],
                                   moments[k:k + n]))
        k += n
    return tuple(out)



# --------------------------------------------------------------------------- batch shape
def road_batch_shape(road) -> tuple:
    """Batch shape of a road: its ``batch_shape`` if it has one (tables), else its leaves'.

    A :class:`~suspopt.roads.psd.TabulatedRoad` holds its table in its leaves, so the
    leaves' shapes are not its batch; it says its own ``batch_shape``.
    """
    shape = getattr(road, "batch_shape", None)
    if shape is not None:
        return tuple(shape)
    return tuple(np.broadcast_shapes(*(np.shape(leaf)
                                       for leaf in jax.tree_util.tree_leaves(road))))


def batch_shape(qc: QuarterCar, road, speed, name: str = "qc") -> tuple:
    """The batch shape of a call: designs, road and speed broadcast together.

    The one batch-shape rule of every function that takes (qc, road, speed):
    ``np.broadcast_shapes(qc.shape, np.shape(speed), road_batch_shape(road))``;
    shapes that do not broadcast raise :class:`SuspoptError` (naming the model
    argument ``name``).  A HalfCar has ``.shape`` too.
    """
    shapes = (qc.shape, np.shape(speed), road_batch_shape(road))
    try:
        return tuple(np.broadcast_shapes(*shapes))
    except ValueError:
        raise SuspoptError(f"the shapes of {name} {shapes[0]}, speed {shapes[1]} and road "
                           f"{shapes[2]} do not broadcast together") from None


# --------------------------------------------------------------------------- convergence checks
#: Relative margin [-] of the in-kernel flags (:func:`unresolved_designs`): a mode within it
#: of a band edge or of the peak criterion is flagged, and then classified on the host from
#: the eigenvalues (:func:`resolve_flagged`), so rounding in either never loses a peak.
FLAG_MARGIN = 1e-6


def _peak_flags(omega_n, zeta, log_omega, band_omega, xp, margin, widths):
    """(outside, sharp) of one mode per design: omega_n [rad/s] outside the band
    (lo, hi) [rad/s], or its peak half-width asin(min(zeta, 1)) below the least the rule
    resolves over its interval of the sorted ``log_omega`` (``widths``, one per interval:
    :func:`~suspopt.spectra.peaks.resolvable_half_widths`); ``margin`` widens both."""
    lo, hi = band_omega
    n = log_omega.shape[0]
    i = xp.clip(xp.searchsorted(log_omega, xp.log(omega_n)), 1, max(n - 1, 1))
    need = widths[i - 1] if n > 1 else xp.inf
    outside = (omega_n < lo * (1 + margin)) | (omega_n > hi * (1 - margin))
    sharp = xp.arcsin(xp.minimum(zeta, 1.0)) < need * (1 + margin) + margin
    return outside, sharp


def unresolved_designs(qc, log_omega, band_omega, xp=np, widths=None):
    """True for each design whose resonances the rule may not integrate (see resolve_flagged).

    ``log_omega`` are the rule's sorted ln(omega) [ln(rad/s)], ``band_omega`` its
    band (lo, hi) [rad/s].  From exact modes (issue 16: the uncoupled
    :func:`mode_estimates` miss a stiff damper's tyre bounce), a design is flagged
    when an undamped natural frequency (:func:`~suspopt.spectra.poles.quarter_car_undamped`)
    or a resonance (a complex pole pair of Delta, :func:`~suspopt.spectra.poles.quartic_modes`,
    closed form) lies outside the band, when a resonance's peak half-width
    asin(min(zeta, 1)) is below what the rule resolves there (``widths``, default
    :func:`~suspopt.spectra.peaks.resolvable_half_widths` of ``log_omega``; each within
    :data:`FLAG_MARGIN`), or when the factorisation did not converge.  A flag is a
    request to look: :func:`resolve_flagged` classifies each flagged design from the
    eigenvalues.  Array-library agnostic: the sweep evaluates it on the device, per
    block, and :func:`checked_mean_squares` in the same call as the mean squares.
    """
    if widths is None:
        widths = resolvable_half_widths(log_omega)
    bounce, hop, converged = quartic_modes(quarter_car_delta(qc), xp)
    # the two resonances and the two undamped frequencies in one stack (one pass of
    # _peak_flags, not four); an undamped frequency counts for the band only
    omega_n = xp.stack(xp.broadcast_arrays(bounce[0], hop[0], *quarter_car_undamped(qc, xp)))
    zeta = xp.stack(xp.broadcast_arrays(bounce[1], hop[1], 1.0, 1.0))
    outside, sharp = _peak_flags(omega_n, zeta, log_omega, band_omega, xp, FLAG_MARGIN, widths)
    resonance = (outside[:2] & (zeta[:2] < 1.0)) | sharp[:2]
    return ~converged | resonance[0] | resonance[1] | outside[2] | outside[3]


#: Below this damping ratio [-] a resonance is undamped to float64 precision (its peak is
#: narrower than the rounding of |Delta|^2 near it): the mean square is returned as inf.
UNDAMPED_RATIO = 1e-9


def _classify(p: dict, grid: FrequencyGrid, m: dict) -> tuple[str, str]:
    """(kind, why) for one flagged design (field -> value) from its exact modes ``m``
    (:func:`~suspopt.models.quarter_car.modes`, the eigenvalues): kind "outside", "undamped",
    "unresolved" or "resolved" (the in-kernel flag's margin; the rule's value stands)
    (see :func:`resolve_flagged`)."""
    lo, hi = grid.band
    undamped = [w / (2 * np.pi) for w in quarter_car_undamped(types.SimpleNamespace(**p))]
    for mode, f_0 in zip(("bounce", "hop"), undamped, strict=True):
        f, zeta = m[mode]["natural_hz"], m[mode]["damping_ratio"]
        if not lo <= f_0 <= hi or (zeta < 1.0 and not lo <= f <= hi):
            return "outside", (
                f"the {mode} resonance ({f:.3g} Hz, damping ratio {zeta:.3g}; {f_0:.3g} Hz "
                f"undamped; spring_stiffness = {p['spring_stiffness']:g} N/m, sprung_mass = "
                f"{p['sprung_mass']:g} kg) lies outside the band {lo:g}-{hi:g} Hz, which "
                "misses its peak and underestimates the rms (travel about 2x for a bounce "
                "below 0.1 Hz); widen the band, e.g. grid=FrequencyGrid.default(0, math.inf), "
                "or give a stiffer spring")
    exact = _exact_modes(m, grid)
    if any(z < UNDAMPED_RATIO for _, z in exact):
        return "undamped", (
            f"damping = {p['damping']:g} Ns/m and tyre_damping = {p['tyre_damping']:g} Ns/m: "
            f"a resonance in the band {lo:g}-{hi:g} Hz is undamped (damping ratio below "
            f"{UNDAMPED_RATIO:g}) and the mean square is infinite; give damping > 0 [Ns/m]")
    band = (2 * np.pi * lo, 2 * np.pi * hi)
    if not any(_peak_flags(w, z, grid.log_omega, band, np, 0.0, grid.peak_half_widths)[1]
               for w, z in exact):
        return "resolved", ""
    omega_n, zeta = min(exact, key=lambda m: m[1])
    return "unresolved", (
        f"a resonance at {omega_n / (2 * np.pi):.3g} Hz (damping ratio {zeta:.2g}; damping = "
        f"{p['damping']:g} Ns/m, tyre_damping = {p['tyre_damping']:g} Ns/m) is too sharp for "
        f"the rule '{grid.name}', which would be unconverged; give a finite band (the rule is "
        "refined there) or more damping on that mode")


def _exact_modes(m: dict, grid: FrequencyGrid) -> list[tuple[float, float]]:
    """(omega_n [rad/s], zeta [-]) of one design's exact modes ``m`` (:func:`~suspopt.models.
    quarter_car.modes`) inside the band."""
    lo, hi = grid.band
    return [(2 * np.pi * m[k]["natural_hz"], max(m[k]["damping_ratio"], 0.0))
            for k in ("bounce", "hop") if lo <= m[k]["natural_hz"] <= hi]


def refined_grid(qc: QuarterCar, grid: FrequencyGrid) -> FrequencyGrid:
    """A rule over ``grid``'s finite band that resolves one design's sharp resonances.

    Gauss-Legendre (16 nodes a panel) on panels in u = ln omega: at most 0.5 wide, and
    around each exact mode (:func:`~suspopt.models.quarter_car.modes`) of damping ratio
    zeta a central panel [u_n - zeta, u_n + zeta] and panels growing by a factor 4 away
    from it (a panel at distance d from a pole zeta off the axis integrates to ~1e-15,
    the Bernstein-ellipse bound).  O(log(1/zeta)) panels; padded with zero-weight nodes
    to a power of two (few compiled shapes).
    """
    return _refined_rule(modes(qc), grid)


def _refined_rule(m: dict, grid: FrequencyGrid) -> FrequencyGrid:
    """:func:`refined_grid` of a design of modes ``m`` (:func:`~suspopt.spectra.grid.
    resonance_rule`, cached)."""
    return resonance_rule(tuple(grid.band), grid.name, tuple(_exact_modes(m, grid)),
                          UNDAMPED_RATIO)


def _flagged_rule(p, m, grid, n_outputs):
    """One flagged design (fields ``p``, modes ``m``): its refined rule, its mean squares
    (inf where undamped), SuspoptError, or None where the exact modes show the rule
    resolves it (its value stands)."""
    kind, why = _classify(p, grid, m)
    if kind == "resolved":
        return None
    if kind == "outside" or (kind == "unresolved" and any(grid.whole_axis)):
        raise SuspoptError(why)
    if kind == "undamped":
        warn(f"infinite mean square: {why}")
        return [math.inf] * n_outputs
    return _refined_rule(m, grid)


#: :func:`mean_squares` of designs each on its own rule (:mod:`~suspopt.spectra.rule_batches`).
_refined_mean_squares = design_loop(mean_squares, ("outputs", "weighting"))


@functools.partial(jit, static_argnames=("outputs", "weighting"))
def checked_mean_squares(qc, road, speed, omega, weights, log_omega, band, outputs, weighting,
                         widths):
    """(:func:`mean_squares`, :func:`unresolved_designs`) in one compiled call (a kernel).

    The entry points' fast path: the mean squares and the flags of the designs the
    rule cannot integrate come back from one dispatch (no host-side mode estimates).
    ``log_omega``, ``band`` [rad/s] and ``widths`` (the rule's
    :attr:`~suspopt.spectra.grid.FrequencyGrid.peak_half_widths`) as in
    :func:`unresolved_designs`.
    """
    values = mean_squares(qc, road, speed, omega, weights, outputs, weighting)
    return values, unresolved_designs(qc, log_omega, band, xp=jnp, widths=widths)


def resolve_flagged(qc, road, speed, outputs, weighting, grid, values, shape,
                    bad=None) -> list:
    """Replace the mean squares of the designs the rule cannot integrate (the numpy arrays
    ``values``, one per output, of the batch ``shape``); return them.

    Flagged by :func:`unresolved_designs` (``bad``, when the caller has it from
    :func:`checked_mean_squares`), each design is classified from its exact modes
    (:func:`~suspopt.models.quarter_car.modes`, the eigenvalues of Eq. 12) and then

    * kept (the rule's value) when no mode is outside the band or too sharp for the rule
      (a flag within :data:`FLAG_MARGIN` of the criteria);
    * refused (:class:`SuspoptError`) when an undamped natural frequency
      (:func:`~suspopt.spectra.poles.quarter_car_undamped`) or a resonance (zeta < 1) lies
      outside a finite band (a bounce below 0.1 Hz halves the travel);
    * inf (with a RuntimeWarning) when a resonance in the band is undamped (damping ratio
      below :data:`UNDAMPED_RATIO`, e.g. damping = tyre_damping = 0);
    * otherwise re-integrated on :func:`refined_grid` (lightly damped peaks, e.g. 1-10
      Ns/m); on a whole-axis rule refused instead.
    """
    if bad is None:
        band = (2 * np.pi * grid.band[0], 2 * np.pi * grid.band[1])
        bad = unresolved_designs(qc, grid.log_omega, band, widths=grid.peak_half_widths)
    bad = np.broadcast_to(np.asarray(bad), shape).ravel()
    if not bad.any():
        return values
    values = [np.array(np.broadcast_to(v, shape), dtype=np.float64) for v in values]
    fields = {n: np.broadcast_to(np.asarray(getattr(qc, n), dtype=np.float64), shape).ravel()
              for n in QuarterCar.field_names()}
    flagged = np.flatnonzero(bad)
    table = np.stack([v[flagged] for v in fields.values()], axis=-1)  # a design at several
    designs, which = np.unique(table, axis=0, return_inverse=True)     # speeds: one rule
    found = modes(QuarterCar(**dict(zip(fields, designs.T, strict=True))))  # one eigvals call
    which, refine, rules = np.ravel(which), [], []
    order = np.argsort(which, kind="stable")                 # each design's entries, in order
    entries = np.split(flagged[order], np.flatnonzero(np.diff(which[order])) + 1)
    # the designs in order of their first flagged entry (the first refusal is that entry's)
    for u in which[np.sort(np.unique(which, return_index=True)[1])].tolist():
        mine = entries[u]
        try:
            got = _flagged_rule(dict(zip(fields, designs[u].tolist(), strict=True)),
                                {mode: {key: float(x[u]) for key, x in d.items()}
                                 for mode, d in found.items()}, grid, len(outputs))
        except SuspoptError as e:
            at = tuple(int(i) for i in np.unravel_index(int(mine[0]), shape))
            where = "" if shape == () else (f"entry {at} of the batch {tuple(shape)} "
                                            f"({int(bad.sum())} of {bad.size} flagged): ")
            raise SuspoptError(where + str(e)) from None
        if isinstance(got, FrequencyGrid):
            refine.append(mine)
            rules.append(got)
        elif got is not None:
            for v, g in zip(values, got, strict=True):
                v.reshape(-1)[mine] = g
    if refine:
        for v, got in zip(values, _refined_values(fields, road, speed, outputs, weighting,
                                                  shape, refine, rules), strict=True):
            v.reshape(-1)[np.concatenate(refine)] = got
    return values


def _refined_values(fields, road, speed, outputs, weighting, shape, refine, rules) -> list:
    """Mean squares (an array per output, in the order of ``refine``) of the entries
    ``refine`` (flat indices of ``shape``, an array per design, each on its rule of
    ``rules``): a design's speeds on one road in blocks (a kernel row each, bit for bit the
    design alone: :func:`~suspopt.spectra.rule_batches.speed_blocks`), the blocks of a node
    count in few calls (:func:`~suspopt.spectra.rule_batches.evaluate_on_rules`)."""
    speeds, batched = np.broadcast_to(speed, shape).ravel(), road_batch_shape(road) != ()
    at = np.concatenate(refine)
    rule_of = np.repeat(np.arange(len(rules)), [r.size for r in refine])
    legs = [np.broadcast_to(np.asarray(x, dtype=np.float64), shape).reshape(-1)[at]
            for x in jax.tree_util.tree_leaves(road)] if batched else []
    blocks = speed_blocks(np.stack([rule_of, *legs], axis=-1))
    first = [int(at[b[0]]) for b in blocks]

    def block_speeds(b):
        return padded_block(speeds[at[blocks[b]]])

    def one(b, omega, weights):
        road_k = road if not batched else jax.tree_util.tree_map(
            lambda leaf: np.broadcast_to(np.asarray(leaf), shape).ravel()[first[b]], road)
        return mean_squares(QuarterCar(**{n: float(v[first[b]]) for n, v in fields.items()}),
                            road_k, block_speeds(b), omega, weights, outputs, weighting)

    def chunk(rows, omega, weights, count):
        ks = np.asarray([first[b] for b in rows])
        return _refined_mean_squares(QuarterCar(**{n: v[ks] for n, v in fields.items()}),
                                     np.stack([block_speeds(b) for b in rows]),
                                     *road_rows(road, batched, shape, ks), omega, weights,
                                     count, outputs=outputs, weighting=weighting)

    got = evaluate_on_rules([(rules[rule_of[b[0]]].omega, rules[rule_of[b[0]]].weights)
                             for b in blocks], one, chunk)
    out = [np.empty(at.size) for _ in outputs]
    for members, values in zip(blocks, got, strict=True):
        for o, v in zip(out, values, strict=True):
            o[members] = np.asarray(v)[:len(members)]
    return out


#: Probe frequencies [rad/s] for the asymptotic slopes of an integrand at f -> 0 and f -> inf.
_PROBES = {"f -> 0": (1e-20, 1e-19), "f -> inf": (1e19, 1e20)}


def check_whole_axis(qc, road, speed, outputs, weighting, grid, values) -> None:
    """On a rule open at f = 0 or f = inf, refuse outputs whose integral diverges there.

    The integrand G_y falls like omega^s at each open end (s from two probe
    frequencies, :data:`_PROBES`); the integral converges at f -> 0 iff s > -1 and at
    f -> inf iff s < -1 (displacements diverge at f -> 0 on every road with
    w >= 1; tyre force with tyre damping at f -> inf when w <= 3).  A convergent
    tail beyond the rule's last node (:data:`~suspopt.spectra.grid.TAIL_LIMITS`),
    G(omega_c) omega_c / |s + 1|, must be below 1e-9 of the mean square ``values``
    (one array per output), else the integral converges too slowly to be computed.
    """
    open_lo, open_hi = grid.whole_axis
    ends = [e for e, is_open in zip(_PROBES, (open_lo, open_hi), strict=True) if is_open]
    for end in ends:
        # numpy: the slopes and tails on the host (jax arrays here dispatched a dozen
        # eager operations, each compiled once per process: issue 19)
        probes = np.asarray(_PROBES[end], dtype=np.float64)
        cap = TAIL_LIMITS[0] if end == "f -> 0" else TAIL_LIMITS[1]
        for name, g, ms in zip(outputs, _psd_kernel_jit(qc, road, speed, probes, outputs,
                                                        weighting), values, strict=True):
            g = np.asarray(g)
            with np.errstate(all="ignore"):
                s = np.log(g[..., 1] / g[..., 0]) / np.log(probes[1] / probes[0])
                tail = g[..., 0] * (cap / probes[0]) ** s * cap / np.abs(s + 1)
            zero = g[..., 0] == 0
            diverges = ~zero & ((s <= -1) if end == "f -> 0" else (s >= -1))
            slow = ~zero & ~(tail <= 1e-9 * np.abs(ms))
            if np.any(diverges | slow):
                k = int(np.argmax(np.ravel(diverges | slow)))
                slope = float(np.ravel(np.broadcast_to(s, np.shape(diverges)))[k])
                what = "diverges" if np.ravel(diverges)[k] else "converges too slowly"
                need = "above -1" if end == "f -> 0" else "below -1"
                fix = "f_min > 0" if end == "f -> 0" else "a finite f_max"
                raise SuspoptError(
                    f"output {name!r} {what} over the whole axis at {end} on this road: its "
                    f"PSD goes like f^{slope:.3g} there and the integral needs a slope {need}; "
                    f"give a band with {fix}, e.g. grid=FrequencyGrid.default(0.1, 50)")


# --------------------------------------------------------------------------- entry points
def _result(values, outputs, single, shape):
    vals = [np.broadcast_to(np.asarray(v), shape) for v in values]
    vals = [float(v) if v.ndim == 0 else np.array(v) for v in vals]
    return vals[0] if single else dict(zip(outputs, vals, strict=True))


def quarter_car_weighting(weighting) -> str | None:
    """The quarter car's one weighting (of ``sprung_accel``): a name, None, or a mapping
    output -> name (:func:`~suspopt.spectra.registry.weighting_per_output`)."""
    (w,) = weighting_per_output(weighting, ("sprung_accel",), OUTPUTS)
    return w


def _host(qc: QuarterCar) -> QuarterCar:
    """``qc`` with numpy float64 fields (for the host-side flags of :func:`mean_square`)."""
    return jax.tree_util.tree_map(lambda leaf: np.asarray(leaf, dtype=np.float64), qc)


def _prepare(qc, road, speed, output, weighting):
    """Validated (outputs, single, speed, batch shape) of an entry point's arguments."""
    check_quarter_car(qc)
    check_road(road)
    outputs, single = normalise_outputs(output)
    check_weighting(weighting)
    speed = check_speed(speed)
    return outputs, single, speed, batch_shape(qc, road, speed)


@x64
def mean_square(qc: QuarterCar, road, speed, output="sprung_accel", grid=None, weighting=None):
    """Mean square of ``output`` on ``road`` at ``speed`` (the report's Eq. 26, squared).

    Same arguments, batching and checks as :func:`rms`; returns [unit^2].  A
    :class:`~suspopt.models.half_car.HalfCar` goes to
    :func:`suspopt.spectra.polynomial.mean_square`.
    """
    weighting = quarter_car_weighting(weighting)
    outputs, single, speed, shape = _prepare(qc, road, speed, output, weighting)
    grid = check_grid(grid)
    # the flags on the host (numpy, a few hundred flops a design): compiling the closed-form
    # factorisation into every shape's kernel cost ~80 % of each compile (issue 19, section 5);
    # computed after the kernel's dispatch (overlapping it where XLA runs it asynchronously).
    # The rule's nodes go in as numpy: jit transfers them with the call (jnp.asarray first
    # was two more dispatches, ~0.1 ms)
    values = mean_squares(qc, road, speed, grid.omega, grid.weights, outputs, weighting)
    band = (2 * np.pi * grid.band[0], 2 * np.pi * grid.band[1])
    with np.errstate(all="ignore"):
        bad = unresolved_designs(_host(qc), grid.log_omega, band,
                                 widths=grid.peak_half_widths)
    values = resolve_flagged(qc, road, speed, outputs, weighting, grid,
                             [np.asarray(v) for v in values], shape, bad=np.asarray(bad))
    check_whole_axis(qc, road, speed, outputs, weighting, grid, values)
    return _result(values, outputs, single, shape)


@x64
def rms(qc: QuarterCar, road, speed, output="sprung_accel", grid=None, weighting=None):
    """Root-mean-square response of a quarter car to a random road (Eqs. 25-26).

    rms = sqrt( sum_i |W|^2 |H(j omega_i)|^2 G_zr(omega_i; v) w_i )

    Parameters
    ----------
    qc : QuarterCar
        Parameters [SI]; any field may be an array (the result has the batch shape).
    road : PowerLawRoad or other road
        Road spectrum (fields may be arrays too).
    speed : float or array_like
        Vehicle speed [m/s], 0 < v <= :data:`MAX_SPEED`; broadcasts with the batch.
    output : str or tuple of str
        "sprung_accel" [m/s^2], "travel" [m], "tyre_force" [N], "sprung_disp" [m],
        "unsprung_disp" [m]; a tuple gives a dict sharing one evaluation.
    grid : FrequencyGrid, optional
        Quadrature rule; default :meth:`FrequencyGrid.default` (0.1-50 Hz).
        ``FrequencyGrid.default(0, math.inf)`` integrates the whole axis.
    weighting : str or mapping, optional
        ISO 2631-1 weighting name (e.g. "Wk") applied to ``sprung_accel`` only, or
        a mapping output -> name (``{"sprung_accel": "Wk"}``).

    Returns
    -------
    float, ndarray or dict
        rms value(s) in the output's unit.

    Notes
    -----
    ``qc`` may be a :class:`~suspopt.models.half_car.HalfCar` (its output names,
    weighting one name for every m/s^2 output or a mapping output -> name,
    the wheelbase delay included): :func:`suspopt.spectra.polynomial.rms`.

    Raises
    ------
    SuspoptError
        Bad arguments (each names the field); a design the rule cannot
        integrate: a resonance outside the band (:func:`resolve_flagged`); an
        output that diverges on the whole axis (:func:`check_whole_axis`).
        An undamped design's mean square is inf (with a RuntimeWarning), a
        lightly damped one's is re-integrated on a refined rule.
    """
    return rms_of(mean_square(qc, road, speed, output, grid, weighting))


def rms_of(mean_squares):
    """The rms of mean square(s) as :func:`mean_square` returns them (float, array or dict
    of either): their square roots, in the same form."""
    if isinstance(mean_squares, dict):
        return {k: rms_of(v) for k, v in mean_squares.items()}
    ms = mean_squares
    return np.sqrt(ms) if isinstance(ms, np.ndarray) else float(np.sqrt(ms))


@x64
def response_psd(qc: QuarterCar, road, speed, output, f_hz, weighting=None):
    """Response PSD G_y(omega) [unit^2/(rad/s)] at frequencies ``f_hz`` [Hz] (Eq. 25).

    Shape: broadcast batch shape + ``np.shape(f_hz)``.  Weighting applies to
    ``sprung_accel`` only.  A tuple of outputs gives a dict output -> PSD
    (like :func:`rms`).  A :class:`~suspopt.models.half_car.HalfCar` goes to
    :func:`suspopt.spectra.polynomial.response_psd` (its outputs, the delay included).
    """
    weighting = quarter_car_weighting(weighting)
    outputs, single, speed, _ = _prepare(qc, road, speed, output, weighting)
    f = np.asarray(f_hz, dtype=np.float64) if not isinstance(f_hz, str) else None
    if f is None or not np.all(np.isfinite(f)) or np.any(f <= 0):
        check_positive("f_hz", f_hz, " [Hz]")
    omega = 2 * np.pi * f
    psds = [np.asarray(g) for g in _psd_kernel_jit(qc, road, speed, omega, outputs,
                                                    weighting)]   # numpy: no copy compiled
    return psds[0] if single else dict(zip(outputs, psds, strict=True))


def quarter_car_frequency_response(qc: QuarterCar, f_hz, output: str, speed=None):
    """H(j omega) of a QuarterCar (:func:`suspopt.models.quarter_car.frequency_response`,
    closed form; ``speed`` is not used: one wheel, no delay)."""
    return quarter_car_response(qc, f_hz, output)


def quarter_car_output_units(qc: QuarterCar) -> dict[str, str]:
    """Output name -> unit of a QuarterCar (:data:`~suspopt.models.quarter_car.OUTPUTS`)."""
    return dict(OUTPUTS)


register_fast_path(QuarterCar, mean_square=mean_square, response_psd=response_psd,
                   frequency_response=quarter_car_frequency_response,
                   modes=modes, state_space=quarter_car_state_space,
                   output_units=quarter_car_output_units)
