"""Sweep blocks: a validated sweep cut into fixed-size blocks of designs, each a pure
function of its index.

::

    plan = sweep_plan(qc, road, speed, ..., **axes)    # validated, everything precomputed
    plan.n_blocks                                      # fixed-size blocks of designs
    plan.block(i)                                      # DataFrame of block i's rows

A :class:`SweepPlan` holds only numpy arrays, the roads, the rule and plain
values: it pickles, and nothing compiled travels with it.  ``plan.block(i)``
is a pure function of the plan and ``i``; every block has the same shapes (the
last is padded, its extra rows dropped), so the block kernel compiles once per
plan shape in each process.  :func:`suspopt.sweep` runs the same blocks
locally (:meth:`SweepPlan.launch` / :meth:`SweepPlan.finish`, pipelined); a
distributed runner maps ``plan.block`` over ``range(plan.n_blocks)``.

The kernel (one per block, the report's Eqs. 25-26 in moment form) is
described in :mod:`suspopt.sweeps.grid`.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Mapping

import numpy as np

from .._jax import jax, jit, jnp, x64
from ..budget import MAX_BLOCK_BYTES, block_budget, format_bytes
from ..errors import (
    ResourceLimitError,
    SuspoptError,
    check_finite,
    check_nonnegative,
    check_positive,
)
from ..metrics.iso2631 import weighting_magnitude_squared
from ..models.quarter_car import (
    NUMERATOR_TERMS,
    OUTPUTS,
    check_quarter_car,
    combine_moments,
    gain_node_factor,
    gain_numerator,
    gain_squared,
    inverse_delta_squared,
    moment_columns,
)
from ..models.vehicle import QUARTER_CAR_RANGES, QuarterCar, check_range
from ..spectra.grid import check_grid
from ..spectra.kernel import (
    check_road,
    check_speed,
    check_weighting,
    mean_square,
    normalise_outputs,
    quarter_car_weighting,
    road_batch_shape,
    unresolved_designs,
)
from ..spectra.registry import register_fast_path
from ..spectra.sweep_kernel import product_values, road_psd
from ..units import KMH, NONNEGATIVE_FIELDS, QUARTER_CAR_UNITS

__all__ = ["BlockLayout", "axis_array", "SweepPlan", "sweep_plan", "quarter_car_sweep_plan",
           "DEFAULT_OUTPUTS", "metric_name", "check_axes", "check_speed_kmh",
           "check_roads", "road_psd", "block_bytes", "size_block", "MAX_BLOCK_BYTES", "TRACE_COUNT"]

#: Outputs of a sweep when none are named.
DEFAULT_OUTPUTS = ("sprung_accel", "tyre_force", "travel")

#: Target number of (design x frequency) elements per block (16 MiB per float64 array;
#: measured on the 2.4 M-row grid: 2^20-2^21 elements 56-59 ms, 2^22-2^23 83 ms).
_CHUNK_ELEMENTS = 1 << 21
#: A sweep up to this many (design x frequency) elements runs as one block.
_SINGLE_CHUNK_ELEMENTS = 1 << 23
#: At most this many rows per block (bounds host memory when streaming).
_CHUNK_ROWS = 1 << 20
#: Blocks are padded to a multiple of this many designs.
_PAD = 64

#: Number of times the block kernel has been traced (compiled); read by the tests.
TRACE_COUNT = 0


def metric_name(output: str, weighting: str | None = None) -> str:
    """Column name of a metric: ``<output>_rms`` or ``<output>_<weighting>_rms`` (lower case)."""
    return f"{output}_{weighting.lower()}_rms" if weighting else f"{output}_rms"


# --------------------------------------------------------------------------- validation
def axis_array(name: str, values, model: str, units: Mapping) -> np.ndarray:
    """One sweep axis as a finite 1-D float64 array; ``units`` maps the model's fields
    (``model`` names it in messages) to their units.  Signs and ranges are the caller's."""
    if name not in units:
        raise SuspoptError(f"unknown sweep axis {name!r}; allowed: {model} fields "
                           f"{', '.join(units)}")
    unit = f" [{units[name]}]"
    try:
        arr = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise SuspoptError(f"sweep axis {name} = {values!r} is not a number list; give a "
                           f"1-D array of finite reals{unit}") from None
    if arr.ndim > 1:
        raise SuspoptError(f"sweep axis {name} has shape {arr.shape}; give a 1-D array{unit}")
    arr = arr.reshape(-1)
    if arr.size == 0:
        raise SuspoptError(f"sweep axis {name} is empty; give at least one value{unit}")
    check_finite(f"sweep axis {name}", arr, unit)
    return arr


def check_axes(axes: Mapping) -> dict[str, np.ndarray]:
    """Validate sweep axes (QuarterCar field -> 1-D values in the field's physical range)."""
    out = {}
    for name, values in axes.items():
        arr = axis_array(name, values, "QuarterCar", QUARTER_CAR_UNITS)
        unit = f" [{QUARTER_CAR_UNITS[name]}]"
        if name in NONNEGATIVE_FIELDS:
            check_nonnegative(f"sweep axis {name}", arr, unit)
        else:
            check_positive(f"sweep axis {name}", arr, unit)
        check_range(f"sweep axis {name}", arr, *QUARTER_CAR_RANGES[name],
                    QUARTER_CAR_UNITS[name])
        out[name] = arr
    return out


def check_roads(road) -> tuple[tuple[str, ...] | None, tuple]:
    """(names or None, roads) of one road or a mapping name -> road (each unbatched)."""
    if isinstance(road, Mapping):
        if not road:
            raise SuspoptError("road mapping is empty; give at least one name -> road")
        names = tuple(road)
        for n in names:
            if not isinstance(n, str) or not n:
                raise SuspoptError(f"road name {n!r} must be a non-empty string")
        roads = tuple(road[n] for n in names)
    else:
        names, roads = None, (road,)
    for n, r in zip(names or ["road"], roads, strict=True):
        check_road(r, "road" if names is None else f"road {n!r}", eager=True)  # _road_psd
        if road_batch_shape(r) != ():
            raise SuspoptError(f"road {n!r} has batched parameters (shape "
                               f"{road_batch_shape(r)}); give several roads as a mapping "
                               "name -> road")
    return names, roads


def _check_metrics(output, weighting) -> tuple[tuple[str, str | None], ...]:
    outputs, _ = normalise_outputs(output)
    seen = set()
    for o in outputs:
        if o in seen:
            raise SuspoptError(f"output {o!r} is given twice; allowed: {', '.join(OUTPUTS)}")
        seen.add(o)
    check_weighting(weighting)
    metrics = [(o, None) for o in outputs]
    if weighting is not None:
        metrics.append(("sprung_accel", weighting))
    return tuple(metrics)


def check_speed_kmh(speed_kmh, speeds) -> np.ndarray | None:
    """The typed km/h values of the speeds (for the ``speed_kmh`` column), checked."""
    if speed_kmh is None:
        return None
    kmh = check_speed(np.asarray(speed_kmh, dtype=np.float64) * KMH, "speed_kmh / 3.6",
                      one_d=True) / KMH
    if kmh.shape != speeds.shape or not np.allclose(kmh * KMH, speeds, rtol=1e-12, atol=0):
        raise SuspoptError("speed_kmh must be the speeds in km/h, one per speed (speed [m/s] "
                           "= speed_kmh / 3.6)")
    return np.asarray(speed_kmh, dtype=np.float64).reshape(-1)


# --------------------------------------------------------------------------- kernel
#: Fields whose values enter the node factors that are folded into the quadrature weights.
_NODE_FIELDS = ("tyre_stiffness", "tyre_damping")


@functools.partial(jit, static_argnames=("size", "metrics", "axis_names", "folded"))
def _block_kernel(counts, axis_values, base, x, quad, gather, scale, log_omega, widths, band,
                  size, metrics, axis_names, folded):
    """rms of ``size`` designs from ``counts[0]``: shape (metrics, size, roads, speeds),
    and per design whether the rule cannot integrate it (spectral.unresolved_designs).

    ``axis_values`` holds the 1-D values of the fields ``axis_names`` (product
    order; a tuple, since JAX sorts dict keys), ``base`` holds all six
    QuarterCar fields in field order (those of the axes are ignored);
    ``counts`` is (first design of the chunk, number of designs in the sweep);
    ``x`` is omega^2 at the nodes.  With ``folded`` (c_t, d_t not axes),
    ``quad`` is one (N, K) matrix of moment weights x^j * node factor * road
    PSD * quadrature weight (* |W|^2), metric after metric, j, then road column
    (:func:`~suspopt.models.quarter_car.gain_numerator`); otherwise one (N, columns) matrix per
    metric, applied to |H|^2 from quarter_car.gain_squared.  ``gather``
    (metrics, roads, speeds) indexes the metric-major road columns and ``scale``
    (roads, speeds) is v^(w-1) or 1.

    One elementwise pass (1 / |Delta|^2, one division per design and node) and
    one matrix product per chunk.  (Splitting the chunk into cache-sized blocks
    with ``lax.map`` helped an earlier kernel with one pass per output; with
    this one it was measured 1.3-1.6x slower, so there is none.)
    """
    global TRACE_COUNT
    TRACE_COUNT += 1
    n_road_cols = int(quad[0].shape[1]) // (sum(NUMERATOR_TERMS[o] for o, _ in metrics) if folded
                                            else 1)

    idx = jnp.minimum(counts[0] + jnp.arange(size), counts[1] - 1)
    params = {n: base[i] for i, n in enumerate(QuarterCar.field_names()) if n not in axis_names}
    stride = 1
    for name, vals in zip(reversed(axis_names), reversed(axis_values), strict=True):
        params[name] = vals[(idx // stride) % vals.shape[0]][:, None]
        stride *= vals.shape[0]
    qc = QuarterCar(**params)
    if folded:
        inv = jnp.broadcast_to(inverse_delta_squared(qc, x), (size,) + x.shape)
        moments = inv @ quad[0]  # (size, K)
        cols, k = [], 0
        for output, _w in metrics:
            n = NUMERATOR_TERMS[output]
            acc = combine_moments(gain_numerator(qc, output),
                                  [moments[:, k + j * n_road_cols:k + (j + 1) * n_road_cols]
                                   for j in range(n)])
            k += n * n_road_cols
            cols.append(jnp.broadcast_to(acc, (size, n_road_cols)))
        cols = jnp.concatenate(cols, axis=1)
    else:
        outs = tuple(dict.fromkeys(o for o, _ in metrics))
        h2 = dict(zip(outs, gain_squared(qc, jnp.sqrt(x), outs), strict=True))
        cols = jnp.concatenate([jnp.broadcast_to(h2[o], (size,) + x.shape) @ q
                                for (o, _w), q in zip(metrics, quad, strict=True)], axis=1)
    ms = jnp.sqrt(cols[:, gather] * scale)  # (size, metrics, roads, speeds)
    flags = unresolved_designs(qc, log_omega, (band[0], band[1]), xp=jnp,
                               widths=widths).reshape(-1)
    return jnp.transpose(ms, (1, 0, 2, 3)), jnp.broadcast_to(flags, (size,))


def _quadrature(base, folded, roads, speeds, metrics, grid):
    """(quad matrices, gather indices, speed scales, x = omega^2): numpy.

    Recomputed for every plan (no cache: a road's parameters are whatever its
    ``psd`` returns now; costs tens of microseconds on the default rule)."""
    omega, weights = grid.omega, grid.weights
    col_of_road = []  # per road: its column for each speed
    road_cols = []
    scale = np.ones((len(roads), speeds.size))
    for r, road in enumerate(roads):
        if getattr(road, "is_power_law", False):
            col_of_road.append([len(road_cols)] * speeds.size)
            road_cols.append(road_psd(road, omega, 1.0))
            scale[r] = speeds ** float(np.asarray(road.speed_exponent))
        else:
            cols = []
            for v in speeds:
                cols.append(len(road_cols))
                road_cols.append(road_psd(road, omega, float(v)))
            col_of_road.append(cols)
    road_cols = np.stack(road_cols, axis=1) * weights[:, None]  # (N, C)
    n_c = road_cols.shape[1]
    col_index = np.array(col_of_road)  # (R, S)
    x = omega * omega
    weighted = {w: np.asarray(weighting_magnitude_squared(w, omega / (2 * np.pi)))[:, None]
                for _, w in metrics if w is not None}
    mats = []
    for output, w in metrics:
        q = road_cols * weighted[w] if w is not None else road_cols
        if folded:
            c_t, d_t = (float(base[n]) for n in _NODE_FIELDS)
            q = q * gain_node_factor(c_t, d_t, x, output)[:, None]
            mats += moment_columns(q, x[:, None], output)
        else:
            mats.append(q)
    quad = (np.concatenate(mats, axis=1),) if folded else tuple(mats)
    gather = np.stack([m * n_c + col_index for m in range(len(metrics))])
    return quad, gather, scale, x


def block_bytes(size: int, n_nodes: int, rows_per_design: int, n_metrics: int,
                quad_columns: int = 0, gains: int = 1) -> int:
    """Estimated working set of one quarter-car block of ``size`` designs [bytes].

    Every intermediate of :func:`_block_kernel` that grows with the block, 8 bytes a
    value: the (B x N) gains (1 / |Delta|^2 when the node factors are folded, ``gains``
    = 1; else one |H|^2 per output, ``gains`` = outputs + 1) and two more (B x N)
    temporaries, the moments or products (B x ``quad_columns``), the rms, its
    transpose and the host columns (B x rows x (metrics + 3), 4 arrays).  Checked
    against XLA's own buffer assignment (``compiled.memory_analysis()``) in
    tests/test_sweep_budget.py.
    """
    return 8 * size * ((gains + 2) * n_nodes + quad_columns
                       + 4 * rows_per_design * (n_metrics + 3))


def size_block(n_designs: int, design_bytes: int, fixed_bytes: int, preferred: int,
               chunk_size, what: str) -> int:
    """Designs per block: ``chunk_size`` if given, else ``preferred``, held to the budget.

    A block of B designs needs about ``fixed_bytes + B * design_bytes`` bytes; it
    must fit :func:`~suspopt.budget.block_budget` (the memory budget, at most
    :data:`~suspopt.budget.MAX_BLOCK_BYTES`).  An explicit ``chunk_size`` beyond it is
    refused (the message gives the largest that fits); an automatic size is cut to
    fit (a multiple of 8 designs); a sweep whose one design does not fit is refused
    with :class:`~suspopt.errors.ResourceLimitError`.  ``what`` describes one design's
    work (``"576 nodes x 3 roads x 60 speeds"``).
    """
    budget = block_budget()
    fits = max(0, (budget - fixed_bytes) // max(design_bytes, 1))
    if chunk_size is not None:
        if isinstance(chunk_size, bool) or not isinstance(chunk_size, int | np.integer) \
                or chunk_size < 1:
            raise SuspoptError(f"chunk_size = {chunk_size!r} must be a whole number >= 1 "
                               "(designs per chunk) or None")
        size = int(min(chunk_size, n_designs))
        need = fixed_bytes + size * design_bytes
        if need > budget:
            raise SuspoptError(
                f"chunk_size = {chunk_size} designs per chunk needs about "
                f"{format_bytes(need)} per chunk (each design: {what}), over the cap of "
                f"{format_bytes(budget)}; give a smaller chunk_size (at most {max(1, fits)} "
                "here) or None (automatic)")
        return size
    if fits < 1:
        raise ResourceLimitError(
            f"one design of this sweep ({what}) needs about "
            f"{format_bytes(fixed_bytes + design_bytes)} per block, over the block budget of "
            f"{format_bytes(budget)}; sweep fewer roads or speeds per call (or raise the "
            "budget with SUSPOPT_MEMORY_BUDGET / suspopt.budget.set_memory_budget)")
    size = int(min(preferred, fits if fits < 8 else fits // 8 * 8))
    blocks = -(-n_designs // size)  # as many blocks, each as full as can be
    even = -(-n_designs // blocks)
    return min(size, -(-even // 8) * 8)


def _preferred_designs(n_designs: int, n_nodes: int, rows_per_design: int) -> int:
    """Designs per block for speed (every block of a sweep has this size; the last is
    padded): about :data:`_CHUNK_ELEMENTS` design-node elements, at most
    :data:`_CHUNK_ROWS` rows, one block for a small sweep."""
    size = max(_PAD, _CHUNK_ELEMENTS // max(n_nodes, 1))
    size = min(size, max(_PAD, _CHUNK_ROWS // max(rows_per_design, 1)))
    size = max(_PAD, size // _PAD * _PAD)
    if n_designs <= size or (n_designs * n_nodes <= _SINGLE_CHUNK_ELEMENTS
                             and n_designs * rows_per_design <= _CHUNK_ROWS):
        return -(-n_designs // 8) * 8  # one block, padded only to a multiple of 8 designs
    return size


# --------------------------------------------------------------------------- plan and blocks
class BlockLayout:
    """The block bookkeeping of a sweep plan (quarter car: :class:`SweepPlan`; any other
    model: :class:`~suspopt.sweeps.linear.LinearSweepPlan`): rows, columns, units, block
    ranges.

    A subclass is a frozen dataclass with ``axis_names``, ``road_names``, ``roads``,
    ``speeds``, ``speed_kmh``, ``metrics``, ``block_designs`` and ``n_designs``, and the
    unit tables ``FIELD_UNITS`` (axis field -> unit) and ``OUTPUT_UNITS`` (output -> unit),
    and the kernel calls ``launch(i)`` / ``finish(i, pending)``.  Device arrays cached on a
    plan (``_device``) are not pickled.
    """

    FIELD_UNITS = QUARTER_CAR_UNITS
    OUTPUT_UNITS = OUTPUTS

    def __getstate__(self):
        return {k: v for k, v in self.__dict__.items() if k != "_device"}

    @property
    def n_blocks(self) -> int:
        """Number of blocks."""
        return -(-self.n_designs // self.block_designs)

    def axis_values_at(self, designs) -> dict:
        """Axis field -> its values at the designs numbered ``designs`` (product order;
        :func:`~suspopt.spectra.sweep_kernel.product_values`)."""
        return product_values(dict(zip(self.axis_names, self.axis_values, strict=True)),
                              self.n_designs, designs)

    @property
    def rows_per_design(self) -> int:
        """Rows per design: roads x speeds."""
        return len(self.roads) * self.speeds.size

    @property
    def n_rows(self) -> int:
        """Rows of the whole sweep."""
        return self.n_designs * self.rows_per_design

    @property
    def metric_columns(self) -> list[str]:
        """Names of the rms columns."""
        return [metric_name(o, w) for o, w in self.metrics]

    @property
    def columns(self) -> list[str]:
        """Column names, in order: axes, road (if named), speed, speed_kmh (if given), rms."""
        return (list(self.axis_names) + (["road"] if self.road_names is not None else [])
                + ["speed"] + (["speed_kmh"] if self.speed_kmh is not None else [])
                + self.metric_columns)

    @property
    def units(self) -> dict[str, str]:
        """Unit of every column (``df.attrs["units"]``)."""
        units = {n: self.FIELD_UNITS[n] for n in self.axis_names}
        if self.road_names is not None:
            units["road"] = "-"
        units["speed"] = "m/s"
        if self.speed_kmh is not None:
            units["speed_kmh"] = "km/h"
        units.update({metric_name(o, w): self.OUTPUT_UNITS[o] for o, w in self.metrics})
        return units

    def block_range(self, i: int) -> tuple[int, int]:
        """(first design, number of designs) of block ``i``."""
        if isinstance(i, bool) or not isinstance(i, int | np.integer) \
                or not 0 <= i < self.n_blocks:
            raise SuspoptError(f"block index {i!r} must be a whole number in "
                               f"[0, {self.n_blocks - 1}]")
        first = int(i) * self.block_designs
        return first, min(self.block_designs, self.n_designs - first)

    def block_columns(self, first: int, count: int, rms) -> dict:
        """Column arrays (numpy) of the rows of designs ``first ... first + count - 1`` from their
        rms (metrics, designs, roads, speeds); ``road`` as integer codes into ``road_names``."""
        idx = np.arange(first, first + count)
        per_design = self.rows_per_design
        cols = {name: np.repeat(vals, per_design)
                for name, vals in self.axis_values_at(idx).items()}
        if self.road_names is not None:
            cols["road"] = np.tile(np.repeat(np.arange(len(self.road_names), dtype=np.int32),
                                             self.speeds.size), count)
        reps = count * len(self.roads)
        cols["speed"] = np.tile(self.speeds, reps)
        if self.speed_kmh is not None:
            cols["speed_kmh"] = np.tile(self.speed_kmh, reps)
        for m, name in enumerate(self.metric_columns):
            cols[name] = rms[m].reshape(-1)
        return cols

    @x64
    def block_values(self, i: int) -> np.ndarray:
        """rms of block ``i``: (metrics, designs of the block, roads, speeds) [SI]."""
        return self.finish(i, self.launch(i))

    @x64
    def block(self, i: int):
        """Block ``i`` as a DataFrame (its rows in sweep order; units in ``attrs``)."""
        import pandas as pd

        first, count = self.block_range(i)
        cols = self.block_columns(first, count, self.block_values(i))
        if self.road_names is not None:
            cols["road"] = pd.Categorical.from_codes(cols["road"], categories=self.road_names)
        df = pd.DataFrame(cols, columns=self.columns)
        df.index = pd.RangeIndex(first * self.rows_per_design,
                                 (first + count) * self.rows_per_design)
        df.attrs["units"] = self.units
        return df


@dataclasses.dataclass(frozen=True, eq=False)
class SweepPlan(BlockLayout):
    """A validated sweep, cut into fixed-size blocks of designs (see the module docstring).

    Holds only numpy arrays, the roads and the rule (dataclasses of numpy arrays)
    and plain values, so it pickles; compiled kernels and device arrays are made
    per process on first use.  Build it with :func:`sweep_plan`.

    Attributes
    ----------
    axis_names, axis_values : tuple
        The swept QuarterCar fields and their 1-D values [SI], in product order.
    base : ndarray (6,)
        The base design's fields in QuarterCar field order [SI].
    road_names : tuple of str or None
        Road names (a ``road`` column), or None for one unnamed road.
    roads : tuple
        The roads.
    speeds : ndarray
        Speeds [m/s]; ``speed_kmh`` the same in km/h as typed (or None).
    metrics : tuple of (output, weighting or None)
        The rms columns.
    grid : FrequencyGrid
        The quadrature rule.
    block_designs : int
        Designs per block (the last block is padded).
    n_designs : int
        Number of designs (the product of the axis lengths).
    quad, gather, scale, x : ndarrays
        The precomputed quadrature columns of the block kernel.
    """

    axis_names: tuple
    axis_values: tuple
    base: np.ndarray
    road_names: tuple | None
    roads: tuple
    speeds: np.ndarray
    speed_kmh: np.ndarray | None
    metrics: tuple
    grid: object
    block_designs: int
    n_designs: int
    folded: bool
    quad: tuple
    gather: np.ndarray
    scale: np.ndarray
    x: np.ndarray

    @property
    def block_bytes(self) -> int:
        """Working set of one block [bytes] (:func:`block_bytes`, plus the quadrature
        matrices)."""
        gains = 1 if self.folded else len({o for o, _ in self.metrics}) + 1
        return 8 * sum(q.size for q in self.quad) + block_bytes(
            self.block_designs, self.grid.size, self.rows_per_design, len(self.metrics),
            sum(q.shape[1] for q in self.quad), gains)

    def _device_args(self) -> dict:
        dev = self.__dict__.get("_device")  # this plan's own arrays, made on first use
        if dev is None:  # numpy in: jit transfers its arguments in one go
            arrays = dict(x=self.x, quad=tuple(self.quad), gather=self.gather, scale=self.scale,
                          log_omega=self.grid.log_omega, widths=self.grid.peak_half_widths,
                          band=2 * np.pi * np.array(self.grid.band, dtype=np.float64))
            if self.n_blocks > 1:  # several blocks: on the device once, in one transfer
                arrays = jax.device_put(arrays)
            dev = dict(arrays, axis_values=tuple(self.axis_values),
                       axis_names=tuple(self.axis_names), base=self.base, folded=self.folded,
                       metrics=self.metrics, size=self.block_designs)
            object.__setattr__(self, "_device", dev)
        return dev

    @x64
    def compiled_block_bytes(self) -> int:
        """What XLA allocates for one block [bytes]: temporaries, arguments and outputs of
        the compiled block kernel (``memory_analysis()``; compiles it; a check of
        :attr:`block_bytes`, which adds the host's columns)."""
        m = _block_kernel.lower(np.array([0, self.n_designs], dtype=np.int64),
                                **self._device_args()).compile().memory_analysis()
        return int(m.temp_size_in_bytes + m.argument_size_in_bytes + m.output_size_in_bytes)

    def launch(self, i: int):
        """Start block ``i`` on the device (asynchronous; call inside ``@x64``); :meth:`finish`
        collects it."""
        first, _ = self.block_range(i)
        return _block_kernel(np.array([first, self.n_designs], dtype=np.int64),
                             **self._device_args())

    def finish(self, i: int, pending) -> np.ndarray:
        """rms of block ``i`` (metrics, designs, roads, speeds) from :meth:`launch`."""
        first, count = self.block_range(i)
        ms, flags = pending
        rms = np.asarray(ms)[:, :count]
        flagged = np.flatnonzero(np.asarray(flags)[:count])
        if flagged.size:
            rms = rms.copy()
            try:
                rms[:, flagged] = self._designs_rms(first + flagged)
            except SuspoptError:       # refused: the first such design's own message
                for j in flagged:
                    rms[:, j] = self._designs_rms(first + int(j))
        return rms

    def design(self, d):
        """The QuarterCar of design number ``d`` (product order); ``d`` an array of F
        numbers: a batch of shape (F, 1) (one row per design, against the speeds)."""
        params = dict(zip(QuarterCar.field_names(), self.base.tolist(), strict=True))
        params.update((name, float(v) if np.ndim(d) == 0 else v[:, None])
                      for name, v in self.axis_values_at(d).items())
        return QuarterCar(**params)

    def _designs_rms(self, ds) -> np.ndarray:
        """rms (metrics, F, roads, speeds) of the designs numbered ``ds`` by
        spectral.mean_square on an (F, 1) batch (which refines a sharp resonance, gives inf
        for an undamped one, refuses one outside the band): a re-integrated design's values
        bit for bit those of a call on it alone (tests/test_rule_batches.py; one its exact
        modes show resolved keeps the batch kernel's value, the same to rounding), a call
        per weighting (every road at once where they are power laws of one kind,
        :func:`_stacked_roads`; else a call per road and weighting) instead of per design.
        ``ds`` one number: (metrics, roads, speeds) of that design alone (its refusal names
        no batch)."""
        qc = self.design(ds)
        out = np.empty((len(self.metrics), np.size(ds), len(self.roads), self.speeds.size))
        plain = tuple(o for o, w in self.metrics if w is None)
        stacked = _stacked_roads(self.roads) if np.ndim(ds) else None
        if stacked is not None:    # every road in one call: (F, 1, 1) x (R, 1) x (S,)
            qc = jax.tree_util.tree_map(lambda x: np.asarray(x)[..., None] if np.ndim(x)
                                        else x, qc)
        for r, road in enumerate(self.roads if stacked is None else [stacked]):
            at = slice(None) if stacked is not None else r
            ms = mean_square(qc, road, self.speeds, plain, self.grid) if plain else {}
            for m, (o, w) in enumerate(self.metrics):
                out[m, :, at] = ms[o] if w is None else mean_square(qc, road, self.speeds, o,
                                                                    self.grid, w)
        return np.sqrt(out) if np.ndim(ds) else np.sqrt(out[:, 0])


def _stacked_roads(roads):
    """Several power-law roads of one kind and coherence as one road batch, leaves (R, 1)
    (the flagged designs' mean squares in one call for every road: their exact modes
    classified and refined rules built once, not once per road), else None."""
    first = roads[0]
    if len(roads) < 2 or not all(getattr(r, "is_power_law", False) and type(r) is type(first)
                                 and r.coherence == first.coherence for r in roads):
        return None
    leaves = {k: np.stack([np.asarray(getattr(r, k), dtype=np.float64) for r in roads])[:, None]
              for k in ("severity", "waviness")}
    if any(v.shape != (len(roads), 1) for v in leaves.values()):
        return None                                   # roads with batches of their own
    return dataclasses.replace(first, **leaves)


@x64
def sweep_plan(qc: QuarterCar, road, speed, output=DEFAULT_OUTPUTS, weighting=None, grid=None,
               chunk_size=None, speed_kmh=None, **axes) -> SweepPlan:
    """Validate a sweep and precompute its blocks (the arguments of :func:`sweep`).

    Returns a :class:`SweepPlan`; ``plan.block(i)`` for ``i`` in
    ``range(plan.n_blocks)`` gives the sweep's rows block by block.
    """
    check_quarter_car(qc)
    if qc.shape != ():
        raise SuspoptError(f"qc must be one design (scalar fields), got a batch of shape "
                           f"{qc.shape}; give the varying fields as sweep axes")
    axes = check_axes(axes)
    speeds = check_speed(speed, one_d=True)
    kmh = check_speed_kmh(speed_kmh, speeds)
    road_names, roads = check_roads(road)
    metrics = _check_metrics(output, weighting)
    grid = check_grid(grid)
    n_designs = math.prod(a.size for a in axes.values())
    per_design = len(roads) * speeds.size
    base = {n: float(getattr(qc, n)) for n in QuarterCar.field_names() if n not in axes}
    folded = not set(_NODE_FIELDS) & set(axes)
    if any(grid.whole_axis):
        _check_open_band(qc, axes, roads, speeds, metrics, grid)
    quad, gather, scale, x = _quadrature(base, folded, roads, speeds, metrics, grid)
    columns = sum(q.shape[1] for q in quad)
    gains = 1 if folded else len({o for o, _ in metrics}) + 1
    size = size_block(n_designs, block_bytes(1, grid.size, per_design, len(metrics), columns,
                                             gains),
                      8 * sum(q.size for q in quad),
                      _preferred_designs(n_designs, grid.size, per_design), chunk_size,
                      f"{grid.size} nodes x {len(roads)} road(s) x {speeds.size} speed(s)")
    return SweepPlan(axis_names=tuple(axes), axis_values=tuple(axes.values()),
                     base=np.array([float(getattr(qc, n)) for n in QuarterCar.field_names()]),
                     road_names=road_names, roads=roads, speeds=speeds, speed_kmh=kmh,
                     metrics=metrics, grid=grid, block_designs=size, n_designs=n_designs,
                     folded=folded, quad=quad, gather=gather, scale=scale, x=x)



def quarter_car_sweep_plan(qc: QuarterCar, road, speed, output=DEFAULT_OUTPUTS, weighting=None,
                           *args, **kw) -> SweepPlan:
    """:func:`sweep_plan` with a weighting mapping read as the quarter car's one weighting
    (``{"sprung_accel": "Wk"}``, :func:`~suspopt.spectra.kernel.quarter_car_weighting`):
    the quarter car's ``sweep_plan`` in the spectra registry, which ``so.sweep`` asks."""
    return sweep_plan(qc, road, speed, output, quarter_car_weighting(weighting), *args, **kw)


register_fast_path(QuarterCar, sweep_plan=quarter_car_sweep_plan)


def _check_open_band(qc, axes, roads, speeds, metrics, grid) -> None:
    """On a whole-axis rule, refuse metrics that diverge there (spectral.check_whole_axis).

    The asymptotic slopes of an integrand depend on the road and on which
    dampers are zero, its tail on the magnitudes: the corners of the axis box
    (every axis at its least and greatest value) at every road and speed are
    checked through :func:`~suspopt.spectra.kernel.mean_square`, which raises.
    """
    corners = np.meshgrid(*[np.array([v.min(), v.max()]) for v in axes.values()],
                          indexing="ij")
    batch = qc.replace(**{n: c.reshape(-1, 1) for n, c in zip(axes, corners, strict=True)})
    plain = tuple(o for o, w in metrics if w is None)
    for road in roads:
        if plain:
            mean_square(batch, road, speeds[None, :], plain, grid)
        for o, w in metrics:
            if w is not None:
                mean_square(batch, road, speeds[None, :], o, grid, w)
