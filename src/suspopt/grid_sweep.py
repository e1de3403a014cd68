"""Whole design grids at once: the Cartesian product of QuarterCar axes x roads x speeds.

:func:`sweep` evaluates every combination of the given QuarterCar field
values (``spring_stiffness=``, ``damping=``, ``unsprung_mass=`` …), roads and
speeds in one jitted, vectorised pass per fixed-size chunk of designs, and
returns a tidy :class:`pandas.DataFrame` (or streams it to a Parquet / CSV
file).

How the work is organised (all of it follows from Eqs. 25-26 of the report)::

    E[y^2](design, road, v) = sum_i |H_y(j omega_i)|^2 |W(omega_i)|^2 G_zr(omega_i; v) w_i

* |H_y|^2 depends on the design only, and the road, weighting and quadrature
  weights on the frequency only.  Better still, every |H_y|^2 is
  n(omega) * N_y(x) / |Delta(j omega)|^2 with x = omega^2, a node factor n
  that involves only the tyre (c_t, d_t), and a numerator N_y of degree <= 2
  in x with design-dependent coefficients a_j (:func:`~suspopt.quarter_car.gain_numerator`).
  So a chunk of B designs costs one elementwise pass for 1 / |Delta|^2 (one
  division per design and node) and one matrix product
  ``(B x N) @ Q (N x K)`` giving the moments S_j for every output, weighting
  and road column at once; E[y^2] = sum_j a_j S_j.  (When c_t or d_t is an
  axis, |H_y|^2 from :func:`~suspopt.quarter_car.gain_squared` is used instead,
  one product per metric.)
* On a power-law road G_zr(omega; v) = v^(w-1) G_zr(omega; 1) (road.py), so
  the mean square at every speed is v^(w-1) times its value at 1 m/s: one
  column per road, whatever the number of speeds.  Other roads
  (:class:`~suspopt.road.TabulatedRoad`, anything with ``is_power_law`` false)
  get one column per speed, evaluated in full.
* Designs are numbered in the product order of the axes (the first axis
  varies slowest); a chunk is the designs ``start … start + B - 1``, computed
  on the device from ``start`` and the axis vectors, so every chunk of a sweep
  has the same shapes and the kernel compiles once per sweep shape.  The last
  chunk is padded (its extra rows are discarded).

Rows are ordered design (axes in the order given, first slowest), then road
(mapping order), then speed (fastest).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import sys
import types
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from ._jax import jax, jnp
from .errors import SuspoptError, check_finite, check_nonnegative, check_positive
from .iso2631 import weighting_magnitude_squared
from .quarter_car import (
    NUMERATOR_TERMS,
    OUTPUTS,
    combine_moments,
    gain_node_factor,
    gain_numerator,
    gain_squared,
    inverse_delta_squared,
    moment_columns,
)
from .spectral import (
    FrequencyGrid,
    check_weighting,
    default_grid,
    normalise_outputs,
    road_batch_shape,
)
from .units import NONNEGATIVE_FIELDS, QUARTER_CAR_UNITS
from .vehicle import QuarterCar

__all__ = ["sweep", "SweepSummary", "DEFAULT_OUTPUTS", "metric_name"]

#: Outputs of a sweep when none are named.
DEFAULT_OUTPUTS = ("sprung_accel", "tyre_force", "travel")

#: Target number of (design x frequency) elements per chunk (16 MiB per float64 array;
#: measured on the 2.4 M-row grid: 2^20-2^21 elements 56-59 ms, 2^22-2^23 83 ms).
_CHUNK_ELEMENTS = 1 << 21
#: A sweep up to this many (design x frequency) elements runs as one chunk.
_SINGLE_CHUNK_ELEMENTS = 1 << 23
#: At most this many rows per chunk (bounds host memory when streaming).
_CHUNK_ROWS = 1 << 20
#: Chunks are padded to a multiple of this many designs.
_PAD = 64

#: Number of times the chunk kernel has been traced (compiled); read by the tests.
TRACE_COUNT = 0


def metric_name(output: str, weighting: str | None = None) -> str:
    """Column name of a metric: ``<output>_rms`` or ``<output>_<weighting>_rms`` (lower case)."""
    return f"{output}_{weighting.lower()}_rms" if weighting else f"{output}_rms"


@dataclasses.dataclass(frozen=True)
class SweepSummary:
    """What :func:`sweep` returns when it streams to a file.

    Attributes
    ----------
    path : Path
        The file written (Parquet or CSV).
    rows : int
        Number of rows (combinations).
    columns : tuple of str
        Column names, in file order.
    chunks : int
        Number of chunks evaluated.
    minimum : dict
        Per metric column, the row with the smallest value:
        ``{column: {"value": ..., <axis>: ..., "road": ..., "speed": ...}}`` [SI].
    grid : str
        Name of the quadrature rule used.
    """

    path: Path
    rows: int
    columns: tuple
    chunks: int
    minimum: dict
    grid: str

    def to_dict(self) -> dict:
        """Plain-Python form (for JSON)."""
        return {"path": str(self.path), "rows": self.rows, "columns": list(self.columns),
                "chunks": self.chunks, "minimum": self.minimum, "grid": self.grid}


# --------------------------------------------------------------------------- validation
def _check_axes(axes: dict) -> dict[str, np.ndarray]:
    fields = QuarterCar.field_names()
    out = {}
    for name, values in axes.items():
        if name not in fields:
            raise SuspoptError(f"unknown sweep axis {name!r}; allowed: QuarterCar fields "
                               f"{', '.join(fields)}")
        unit = f" [{QUARTER_CAR_UNITS[name]}]"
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
        if name in NONNEGATIVE_FIELDS:
            check_nonnegative(f"sweep axis {name}", arr, unit)
        else:
            check_positive(f"sweep axis {name}", arr, unit)
        out[name] = arr
    return out


def _check_speed(speed) -> np.ndarray:
    try:
        arr = np.asarray(speed, dtype=np.float64)
    except (TypeError, ValueError):
        raise SuspoptError(f"speed = {speed!r} is not a number list; give speeds > 0 "
                           "[m/s]") from None
    if arr.ndim > 1:
        raise SuspoptError(f"speed has shape {arr.shape}; give a number or a 1-D array [m/s]")
    arr = arr.reshape(-1)
    if arr.size == 0:
        raise SuspoptError("speed is empty; give at least one speed > 0 [m/s]")
    check_positive("speed", arr, " [m/s]")
    return arr


def _check_roads(road) -> tuple[list[str] | None, list]:
    if isinstance(road, Mapping):
        if not road:
            raise SuspoptError("road mapping is empty; give at least one name -> road")
        names = list(road)
        for n in names:
            if not isinstance(n, str) or not n:
                raise SuspoptError(f"road name {n!r} must be a non-empty string")
        roads = [road[n] for n in names]
    else:
        names, roads = None, [road]
    for n, r in zip(names or ["road"], roads, strict=True):
        if not callable(getattr(r, "psd", None)):
            raise SuspoptError(f"road {n!r} = {r!r} is not a road (it needs a psd(omega, speed) "
                               "method: PowerLawRoad, TabulatedRoad, iso8608_road(...))")
        if road_batch_shape(r) != ():
            raise SuspoptError(f"road {n!r} has batched parameters (shape "
                               f"{road_batch_shape(r)}); "
                               "give several roads as a mapping name -> road")
    return names, roads


def _check_outputs(output, weighting) -> tuple[tuple[str, ...], tuple[tuple[str, str | None]]]:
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
    return outputs, tuple(metrics)


# --------------------------------------------------------------------------- kernel
#: Fields whose values enter the node factors that are folded into the quadrature weights.
_NODE_FIELDS = ("tyre_stiffness", "tyre_damping")


def _node_factor(base, x, output):
    """The design-independent factor of |H|^2 (numpy, per node): quarter_car.gain_node_factor.

    It depends on c_t and d_t only, so it is folded into the quadrature weights
    while those two are not sweep axes.
    """
    c_t, d_t = (float(base[n]) for n in _NODE_FIELDS)
    return gain_node_factor(c_t, d_t, x, output)


@functools.partial(jax.jit, static_argnames=("size", "metrics", "axis_names", "folded"))
def _chunk(counts, axis_values, base, x, quad, gather, scale, size, metrics,
           axis_names, folded):
    """rms of ``size`` designs from ``counts[0]``: shape (metrics, size, roads, speeds).

    ``axis_values`` holds the 1-D values of the fields ``axis_names`` (product
    order; a tuple, since JAX sorts dict keys), ``base`` holds all six
    QuarterCar fields in field order (those of the axes are ignored);
    ``counts`` is (first design of the chunk, number of designs in the sweep);
    ``x`` is omega^2 at the nodes.  With ``folded`` (c_t, d_t not axes),
    ``quad`` is one (N, K) matrix of moment weights x^j * node factor * road
    PSD * quadrature weight (* |W|^2), metric after metric, j, then road column
    (:func:`~suspopt.quarter_car.gain_numerator`); otherwise one (N, columns) matrix per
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
    return jnp.transpose(ms, (1, 0, 2, 3))


@jax.jit
def _road_psd_jit(road, omega, speed):
    return road.psd(omega, speed)


def _road_psd(road, omega, speed) -> np.ndarray:
    """road.psd(omega, speed) as numpy, jitted for pytree roads (one compile per table size)."""
    try:
        g = _road_psd_jit(road, jnp.asarray(omega), jnp.asarray(speed, dtype=jnp.float64))
    except TypeError:  # a road class that is not a pytree: evaluate eagerly
        g = road.psd(omega, speed)
    return np.asarray(g, dtype=np.float64)


_PLANS: dict = {}
_PLANS_MAX = 8


def _plan_key(base, folded, roads, speeds, metrics, grid):
    try:
        road_key = tuple((type(r).__qualname__, tuple(np.asarray(leaf).tobytes() for leaf in
                          jax.tree_util.tree_leaves(r))) for r in roads)
    except Exception:  # pragma: no cover - an exotic road: no caching
        return None
    if any(not k[1] for k in road_key):  # not a pytree: its parameters are unknown
        return None
    node = tuple(float(base[n]) for n in _NODE_FIELDS) if folded else None
    # the grid by identity (FrequencyGrid is immutable and hashed by id): hashing its
    # nodes cost more than the rest of a small sweep's overhead
    return (road_key, speeds.tobytes(), metrics, node, grid)


def _plan(base, folded, roads, speeds, metrics, grid):
    """Quadrature columns (on the device), gather indices and speed scales; cached."""
    key = _plan_key(base, folded, roads, speeds, metrics, grid)
    if key is not None and key in _PLANS:
        return _PLANS[key]
    omega, weights = grid.omega, grid.weights
    col_of_road = []  # per road: its column for each speed
    road_cols = []
    scale = np.ones((len(roads), speeds.size))
    for r, road in enumerate(roads):
        if getattr(road, "is_power_law", False):
            col_of_road.append([len(road_cols)] * speeds.size)
            road_cols.append(_road_psd(road, omega, 1.0))
            scale[r] = speeds ** float(np.asarray(road.speed_exponent))
        else:
            cols = []
            for v in speeds:
                cols.append(len(road_cols))
                road_cols.append(_road_psd(road, omega, float(v)))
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
            q = q * _node_factor(base, x, output)[:, None]
            mats += moment_columns(q, x[:, None], output)
        else:
            mats.append(q)
    quad = (jnp.asarray(np.concatenate(mats, axis=1)),) if folded else \
        tuple(jnp.asarray(q) for q in mats)
    gather = np.stack([m * n_c + col_index for m in range(len(metrics))])
    plan = (tuple(quad), jnp.asarray(gather), jnp.asarray(scale), jnp.asarray(x))
    if key is not None:
        if len(_PLANS) >= _PLANS_MAX:
            _PLANS.pop(next(iter(_PLANS)))
        _PLANS[key] = plan
    return plan


def _chunk_designs(n_designs: int, n_nodes: int, rows_per_design: int, chunk_size) -> int:
    """Designs per chunk (every chunk of a sweep has this size; the last is padded)."""
    if chunk_size is not None:
        if isinstance(chunk_size, bool) or not isinstance(chunk_size, int | np.integer) \
                or chunk_size < 1:
            raise SuspoptError(f"chunk_size = {chunk_size!r} must be a whole number >= 1 "
                               "(designs per chunk) or None")
        return int(min(chunk_size, n_designs))
    size = max(_PAD, _CHUNK_ELEMENTS // max(n_nodes, 1))
    size = min(size, max(_PAD, _CHUNK_ROWS // max(rows_per_design, 1)))
    size = max(_PAD, size // _PAD * _PAD)
    if n_designs <= size or (n_designs * n_nodes <= _SINGLE_CHUNK_ELEMENTS
                             and n_designs * rows_per_design <= _CHUNK_ROWS):
        return -(-n_designs // 8) * 8  # one chunk, padded only to a multiple of 8 designs
    return size


# --------------------------------------------------------------------------- public
def sweep(qc: QuarterCar, road, speed, output=DEFAULT_OUTPUTS, weighting=None, grid=None,
          out=None, progress=True, chunk_size=None, **axes):
    """rms responses over the full Cartesian product of design axes, roads and speeds.

    Parameters
    ----------
    qc : QuarterCar
        The base design (one design: scalar fields) [SI]; the fields named in
        ``axes`` are replaced by each of their values.
    road : road or mapping of str -> road
        One road (no ``road`` column) or several by name (a ``road`` column,
        categorical, in mapping order).  Power-law roads use the exact speed
        scaling; other roads (:class:`~suspopt.road.TabulatedRoad`) are
        evaluated at every speed.
    speed : float or array_like
        Vehicle speed(s) v [m/s], > 0.
    output : str or sequence of str
        Outputs (:data:`~suspopt.quarter_car.OUTPUTS`); default
        sprung_accel [m/s^2], tyre_force [N], travel [m].
    weighting : str, optional
        ISO 2631-1 weighting (e.g. "Wk"): adds the weighted sprung-mass
        acceleration column ``sprung_accel_wk_rms`` [m/s^2].
    grid : FrequencyGrid, optional
        Quadrature rule; default :meth:`FrequencyGrid.default` (256 nodes,
        0.1-50 Hz).  ``FrequencyGrid.uniform()`` is the report's rule.
    out : str or path, optional
        Stream the rows to this ``.parquet`` or ``.csv`` file chunk by chunk
        (bounded memory, written atomically: a temporary name renamed at the
        end) and return a :class:`SweepSummary` instead of a DataFrame.
    progress : bool
        Show a tqdm progress bar (on stderr) when the sweep has several chunks.
    chunk_size : int, optional
        Designs per chunk (default: about 2 M design-frequency elements, at
        most 1 M rows; a sweep of up to 8 M elements runs as one chunk).
        Every chunk has this size (the last is padded), so the kernel
        compiles once per sweep shape.
    **axes : 1-D array_like
        QuarterCar field -> values, e.g. ``spring_stiffness=`` [N/m],
        ``damping=`` [Ns/m], ``sprung_mass=`` / ``unsprung_mass=`` [kg],
        ``tyre_stiffness=`` [N/m], ``tyre_damping=`` [Ns/m].

    Returns
    -------
    pandas.DataFrame or SweepSummary
        One row per combination: the axis columns, ``road`` (if a mapping was
        given), ``speed`` [m/s], then ``<output>_rms`` per output (and
        ``sprung_accel_wk_rms``).  Rows run through the axes in the order given
        (first slowest), then roads, then speeds.

    Raises
    ------
    SuspoptError
        Unknown axis names, empty, non-finite or non-physical axis values,
        non-positive speeds, unknown outputs or weightings, a bad road or file
        name.

    Examples
    --------
    >>> import numpy as np, suspopt as so
    >>> qc = so.reference_car().corner("front")
    >>> df = so.sweep(qc, road=so.PowerLawRoad(10e-6, 2.5), speed=22.22,
    ...               spring_stiffness=np.linspace(15e3, 62e3, 6),
    ...               damping=np.arange(1000, 9001, 100))
    >>> df.shape
    (486, 6)
    """
    if not isinstance(qc, QuarterCar):
        raise SuspoptError(f"qc must be a QuarterCar, got {type(qc).__name__}")
    if qc.shape != ():
        raise SuspoptError(f"qc must be one design (scalar fields), got a batch of shape "
                           f"{qc.shape}; give the varying fields as sweep axes")
    axes = _check_axes(axes)
    speeds = _check_speed(speed)
    road_names, roads = _check_roads(road)
    outputs, metrics = _check_outputs(output, weighting)
    grid = default_grid() if grid is None else grid
    if not isinstance(grid, FrequencyGrid):
        raise SuspoptError(f"grid must be a FrequencyGrid or None, got {type(grid).__name__}")
    fmt = None
    if out is not None:
        fmt = Path(out).suffix.lower()
        if fmt not in (".parquet", ".csv"):
            raise SuspoptError(f"out = {str(out)!r}: the file name must end in .parquet or .csv")

    metric_cols = [metric_name(o, w) for o, w in metrics]
    n_roads, n_speeds = len(roads), speeds.size
    lengths = [a.size for a in axes.values()]
    n_designs = math.prod(lengths)
    per_design = n_roads * n_speeds
    size = _chunk_designs(n_designs, grid.size, per_design, chunk_size)
    n_chunks = -(-n_designs // size)

    base = {n: float(getattr(qc, n)) for n in QuarterCar.field_names() if n not in axes}
    folded = not set(_NODE_FIELDS) & set(axes)
    quad, gather, scale, x = _plan(base, folded, roads, speeds, metrics, grid)
    # numpy in, not jnp.asarray: jit transfers its arguments in one go (each eager
    # jnp.asarray is a dispatch of its own, ~25 us)
    args = dict(axis_values=tuple(axes.values()), axis_names=tuple(axes),
                base=np.array([float(getattr(qc, n)) for n in QuarterCar.field_names()]),
                x=x, quad=quad, gather=gather, scale=scale, folded=folded)

    def launch(c):
        return _chunk(np.array([c * size, n_designs], dtype=np.int64), size=size, metrics=metrics,
                      **args)

    bar = None
    if progress and n_chunks > 1:
        from tqdm.auto import tqdm

        bar = tqdm(total=n_designs * per_design, unit="row", desc="sweep", leave=False)

    def results():
        """Yield (first design, number of designs, rms array) per chunk, pipelined."""
        pending = launch(0)
        for c in range(n_chunks):
            nxt = launch(c + 1) if c + 1 < n_chunks else None  # overlap device and host work
            first = c * size
            count = min(size, n_designs - first)
            yield first, count, np.asarray(pending)[:, :count]
            if bar is not None:
                bar.update(count * per_design)
            pending = nxt

    try:
        if out is None:
            return _to_frame(results(), axes, lengths, road_names, speeds, metric_cols,
                             n_designs, per_design)
        return _to_file(Path(out), fmt, results(), axes, lengths, road_names, speeds,
                        metric_cols, n_designs, per_design, n_chunks, grid.name)
    finally:
        if bar is not None:
            bar.close()


@functools.lru_cache(maxsize=64)
def _column_index(names: tuple):
    """pandas Index of column names, built once (building it costs ~40 us per call)."""
    import pandas as pd

    return pd.Index(list(names))


def _to_frame(chunks, axes, lengths, road_names, speeds, metric_cols, n_designs, per_design):
    import pandas as pd

    n_rows = n_designs * per_design
    float_cols = list(axes) + ["speed"] + metric_cols
    block = np.empty((len(float_cols), n_rows))  # pandas' own block layout: no copy later
    inner = n_rows
    for j, vals in enumerate(axes.values()):
        inner //= lengths[j]
        block[j].reshape(-1, lengths[j], inner)[:] = vals[None, :, None]
    block[len(axes)].reshape(-1, speeds.size)[:] = speeds
    m0 = len(axes) + 1
    for first, count, rms in chunks:
        sl = slice(first * per_design, (first + count) * per_design)
        block[m0:, sl] = rms.reshape(len(metric_cols), -1)
    df = pd.DataFrame(block.T, columns=_column_index(tuple(float_cols)), copy=False)
    if road_names is not None:
        codes = np.broadcast_to(np.repeat(np.arange(len(road_names), dtype=np.int8 if
                                len(road_names) < 127 else np.int32), speeds.size),
                                (n_designs, per_design)).reshape(-1)
        df.insert(len(axes), "road", pd.Categorical.from_codes(codes, categories=road_names))
    return df


def _chunk_columns(first, count, axes, lengths, road_names, speeds, metric_cols, rms,
                   per_design):
    """Column arrays of one chunk's rows (axis values from the design index)."""
    idx = np.arange(first, first + count)
    cols = {}
    stride = math.prod(lengths)
    for j, (name, vals) in enumerate(axes.items()):
        stride //= lengths[j]
        cols[name] = np.repeat(vals[(idx // stride) % lengths[j]], per_design)
    if road_names is not None:
        cols["road"] = np.tile(np.repeat(np.arange(len(road_names), dtype=np.int32),
                                         speeds.size), count)
    cols["speed"] = np.tile(speeds, count * (per_design // speeds.size))
    for m, name in enumerate(metric_cols):
        cols[name] = rms[m].reshape(-1)
    return cols


def _to_file(path, fmt, chunks, axes, lengths, road_names, speeds, metric_cols, n_designs,
             per_design, n_chunks, grid_name):
    import pyarrow as pa

    from ._io import atomic_path

    fields = [pa.field(n, pa.float64()) for n in axes]
    if road_names is not None:
        road_type = pa.dictionary(pa.int32(), pa.string()) if fmt == ".parquet" \
            else pa.string()
        fields.append(pa.field("road", road_type))
    fields += [pa.field(n, pa.float64()) for n in ["speed"] + metric_cols]
    schema = pa.schema(fields)
    names_arr = pa.array(road_names) if road_names is not None else None
    best = {m: (math.inf, None) for m in metric_cols}
    with atomic_path(path) as tmp:
        if fmt == ".parquet":
            import pyarrow.parquet as pq

            # dictionary-encode only the few-valued columns (axes, road, speed): trying it
            # on the metric columns, all distinct, made writing 2.5x slower (measured)
            writer = pq.ParquetWriter(tmp, schema, use_dictionary=[
                f.name for f in schema if f.name not in metric_cols])
        else:
            import pyarrow.csv as pacsv

            writer = pacsv.CSVWriter(tmp, schema)
        try:
            for first, count, rms in chunks:
                cols = _chunk_columns(first, count, axes, lengths, road_names, speeds,
                                      metric_cols, rms, per_design)
                arrays = []
                for f in schema:
                    v = cols[f.name]
                    if f.name == "road":
                        ind = pa.array(v, type=pa.int32())
                        arr = pa.DictionaryArray.from_arrays(ind, names_arr)
                        arrays.append(arr if fmt == ".parquet" else arr.cast(pa.string()))
                    else:
                        arrays.append(pa.array(v, type=pa.float64()))
                writer.write_table(pa.Table.from_arrays(arrays, schema=schema))
                for m in metric_cols:
                    k = int(np.argmin(cols[m]))
                    if cols[m][k] < best[m][0]:
                        row = {n: float(cols[n][k]) for n in axes}
                        if road_names is not None:
                            row["road"] = road_names[int(cols["road"][k])]
                        row["speed"] = float(cols["speed"][k])
                        best[m] = (float(cols[m][k]), row)
        finally:
            writer.close()
    minimum = {m: {"value": v, **(row or {})} for m, (v, row) in best.items()}
    return SweepSummary(path=path, rows=n_designs * per_design, columns=tuple(schema.names),
                        chunks=n_chunks, minimum=minimum, grid=grid_name)


class _CallableModule(types.ModuleType):
    """``suspopt.sweep`` is both this module and the function: calling the module calls
    :func:`sweep` (importing a submodule binds its name on the package, so the function
    name alone could not stay bound)."""

    def __call__(self, *args, **kwargs):
        return sweep(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
