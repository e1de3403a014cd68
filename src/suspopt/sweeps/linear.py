"""Sweeps of any LinearModel: the Cartesian product of its fields x roads x speeds, in blocks.

:func:`suspopt.sweep` comes here for a :class:`~suspopt.models.linear.LinearModel`
(a model without a sweep of its own); the conventions are the quarter car's
(:mod:`suspopt.sweeps.grid`): one row per (design, road, speed), designs in the
product order of the axes (first slowest), then roads, then speeds; the axis columns,
``road`` (for a mapping), ``speed``, ``speed_kmh`` (if given) and ``<output>_rms`` /
``<output>_<weighting>_rms``; units in ``df.attrs["units"]`` from the model's fields
and outputs; fixed-size blocks behind a picklable :class:`LinearSweepPlan` (the
interface of :class:`~suspopt.sweeps.blocks.SweepPlan`, on
:class:`~suspopt.sweeps.blocks.BlockLayout`), so streaming to ``out=`` and
``scheduler=`` work unchanged.

A block is one call of :func:`suspopt.spectra.modal.column_mean_squares`: one
eigen-decomposition per design (the residue form), the modal sums per design and
node once, and for every (road, speed, weighting) column::

    E[y^2](d, r, v) = sum_i |h_d(omega_i; tau_v)|^2 G_zr,r(omega_i; v) |W_i|^2 w_i

(a one-wheel model: one matrix product of the designs' |H|^2 with the columns).  The
rule (grid=None) is :func:`~suspopt.spectra.engine.default_rule` at the slowest
speed, graded at the exact-pole resonances of a sample of the axis box (its corners
and up to :data:`POLE_SAMPLE` designs spread over the product); every block's exact
poles flag the designs it does not resolve, which are recomputed by
:func:`~suspopt.spectra.engine.mean_square` (refined, inf when undamped, refused when
a mode lies outside the band), so a row equals :func:`suspopt.rms` of its design.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from .._jax import jax, jnp, x64
from ..errors import SuspoptError
from ..models.linear import LinearModel
from ..spectra import engine, modal
from ..spectra.kernel import check_speed
from ..spectra.poles import modes_of_poles
from ..spectra.registry import normalise_weighting, weightable_outputs
from ..spectra.resolution import pole_flags
from .blocks import (
    DEFAULT_OUTPUTS,
    BlockLayout,
    axis_array,
    check_roads,
    check_speed_kmh,
    size_block,
)

__all__ = ["LinearSweepPlan", "linear_sweep_plan", "linear_block_bytes", "POLE_SAMPLE"]

#: Designs of the axis box whose exact poles grade the default rule (besides the corners).
POLE_SAMPLE = 64
#: Target (design x node) elements per block; blocks are padded to a multiple of 8 designs.
_BLOCK_ELEMENTS = 1 << 21


def _metrics(model: LinearModel, output, weighting) -> tuple:
    """(output, weighting or None) of each rms column: every output, then the weighted."""
    outputs = model.output_names if output is DEFAULT_OUTPUTS else output
    outputs, _ = engine.check_outputs(model, outputs)
    if len(set(outputs)) != len(outputs):
        dup = next(o for o in outputs if outputs.count(o) > 1)
        raise SuspoptError(f"output {dup!r} is given twice; allowed: "
                           f"{', '.join(model.output_names)}")
    metrics = [(o, None) for o in outputs]
    if weighting is None or isinstance(weighting, str):
        accel = weightable_outputs(model)
        metrics += [(o, w) for o, w in zip(outputs, normalise_weighting(weighting, outputs, model),
                                           strict=True) if w is not None and o in accel]
    else:
        named, _ = engine.check_outputs(model, tuple(getattr(weighting, "keys", list)()))
        metrics += [m for m in zip(named, normalise_weighting(weighting, named, model),
                                   strict=True) if m[1] is not None]
    return tuple(metrics)


def check_linear_axes(model: LinearModel, axes) -> tuple[dict, LinearModel]:
    """(axes as 1-D float arrays, the model of the axis box's corners): every axis a field
    of the model with finite values inside the field's bounds (checked at the corners)."""
    units = {n: f.unit for n, f in model.fields.items()}
    out = {name: axis_array(name, values, model.name, units) for name, values in axes.items()}
    for name, values in out.items():
        if np.unique(values).size > 1:      # a block is the pytree with new leaves
            model.check_traced_field(name)
    if not out:
        return out, model
    corners = np.meshgrid(*[np.array([v.min(), v.max()]) for v in out.values()], indexing="ij")
    try:
        batch = model.replace(**{n: c.reshape(-1) for n, c in zip(out, corners, strict=True)})
    except SuspoptError as e:
        raise SuspoptError(f"sweep axes: {e}") from None
    return out, batch


def linear_block_bytes(size: int, model: LinearModel, n_nodes: int, n_columns: int,
                       n_metrics: int) -> int:
    """Estimated working set of one block of ``size`` designs [bytes], 8 bytes a value: the
    modal sums' products (designs x metrics x wheels x 2n x nodes, 2 arrays), their sums
    (x metrics x wheels x nodes, 2), the power per column (x columns x metrics x nodes, 3
    for several wheels, else 1 without the columns) and the rms and host columns."""
    n, w = model.coordinates, len(model.wheels)
    per = n_nodes * n_metrics * (4 * n * w + 2 * w)
    per += n_nodes * n_metrics * (3 * n_columns if w > 1 else 1)
    per += 4 * n_columns * (n_metrics + 3) + 8 * n * n
    return 8 * size * per


@functools.partial(jax.jit, static_argnames=("size", "axis_names"))
def _block_values(counts, axis_values, base_values, size, axis_names):
    """Field values of ``size`` designs from ``counts[0]`` (product order; padded)."""
    idx = jnp.minimum(counts[0] + jnp.arange(size), counts[1] - 1)
    params = {n: jnp.broadcast_to(v, (size,)) for n, v in base_values.items()}
    stride = 1
    for name, vals in zip(reversed(axis_names), reversed(axis_values), strict=True):
        params[name] = vals[(idx // stride) % vals.shape[0]]
        stride *= vals.shape[0]
    return params


@dataclasses.dataclass(frozen=True, eq=False)
class LinearSweepPlan(BlockLayout):
    """A validated sweep of a LinearModel in fixed-size blocks (the interface of SweepPlan).

    Holds the model (its dynamics function must pickle for a cluster), numpy arrays,
    the roads, the rule and plain values.  Build it with :func:`linear_sweep_plan`.
    ``q`` (roads x speeds, metrics, N) is G_zr |W|^2 w of each column and metric.
    """

    field_units: dict
    output_units: dict
    model: LinearModel
    axis_names: tuple
    axis_values: tuple
    road_names: tuple | None
    roads: tuple
    speeds: np.ndarray
    speed_kmh: np.ndarray | None
    metrics: tuple
    grid: object
    block_designs: int
    n_designs: int
    q: np.ndarray
    gamma: np.ndarray

    @property
    def FIELD_UNITS(self) -> dict:  # noqa: N802 - BlockLayout's unit tables, per model here
        return self.field_units

    @property
    def OUTPUT_UNITS(self) -> dict:  # noqa: N802
        return self.output_units

    @property
    def block_bytes(self) -> int:
        """Working set of one block [bytes] (:func:`linear_block_bytes`, plus Q)."""
        return self.q.nbytes + linear_block_bytes(self.block_designs, self.model, self.grid.size,
                                                  self.rows_per_design, len(self.metrics))

    def _device_args(self) -> dict:
        dev = self.__dict__.get("_device")
        if dev is None:
            lag = np.array([max(w.position for w in self.model.wheels) - w.position
                            for w in self.model.wheels])
            v = np.tile(self.speeds, len(self.roads))
            dev = dict(axis_values=tuple(jnp.asarray(a) for a in self.axis_values),
                       base={k: jnp.asarray(np.ravel(v)[0]) for k, v in self.model.values.items()
                             if k not in self.axis_names},
                       omega=jnp.asarray(self.grid.omega), q=jnp.asarray(self.q),
                       tau=jnp.asarray(lag[None, :] / v[:, None]),
                       gamma=jnp.asarray(self.gamma),
                       outputs=tuple(o for o, _ in self.metrics))
            object.__setattr__(self, "_device", dev)
        return dev

    def _block_model(self, first: int) -> LinearModel:
        d = self._device_args()
        vals = _block_values(np.array([first, self.n_designs], dtype=np.int64),
                             d["axis_values"], d["base"], self.block_designs,
                             tuple(self.axis_names))
        leaves, tree = jax.tree_util.tree_flatten(self.model)
        names = tuple(self.model.fields)
        return jax.tree_util.tree_unflatten(tree, [vals[k] for k in names])

    def launch(self, i: int):
        """Start block ``i`` (asynchronous; inside ``@x64``); :meth:`finish` collects it."""
        first, _ = self.block_range(i)
        d = self._device_args()
        return modal.column_mean_squares(self._block_model(first), d["tau"], d["omega"], d["q"],
                                         d["gamma"], d["outputs"], False)

    def finish(self, i: int, pending) -> np.ndarray:
        """rms of block ``i`` (metrics, designs, roads, speeds); the designs the rule does not
        resolve (their exact poles) are recomputed by
        :func:`~suspopt.spectra.engine.mean_square`."""
        first, count = self.block_range(i)
        ms, poles, free = pending
        ms = np.asarray(ms)[:count]                           # (designs, columns, metrics)
        out = np.sqrt(np.moveaxis(ms, -1, 0)).reshape(
            len(self.metrics), count, len(self.roads), self.speeds.size)
        f = pole_flags(np.asarray(poles)[:count], self.grid, np.asarray(free)[:count],
                       engine.PEAK_GAPS)
        for d in np.flatnonzero(f["outside"] | f["undamped"] | f["sharp"]):
            one = self.design(first + int(d))
            for m, (o, w) in enumerate(self.metrics):
                for r, road in enumerate(self.roads):
                    value = engine.mean_square(one, road, self.speeds, o, self.grid,
                                               None if w is None else {o: w})
                    out[m, d, r] = np.sqrt(value)
        return out

    def design(self, d: int) -> LinearModel:
        """The model of design number ``d`` (product order)."""
        params = {}
        stride = self.n_designs
        for name, vals in zip(self.axis_names, self.axis_values, strict=True):
            stride //= vals.size
            params[name] = float(vals[(d // stride) % vals.size])
        return self.model.replace(**params)


def _sample_modes(model: LinearModel, axes: dict, corners: LinearModel, n_designs: int):
    """(omega_n, zeta) of the exact poles of the corners and up to POLE_SAMPLE designs."""
    picks = np.unique(np.linspace(0, n_designs - 1, min(POLE_SAMPLE, n_designs)).astype(int))
    params, stride = {}, n_designs
    for name, vals in axes.items():
        stride //= vals.size
        params[name] = vals[(picks // stride) % vals.size]
    sample = model.replace(**params) if params else model
    om, ze = (np.concatenate([np.reshape(a, (-1, a.shape[-1])) for a in pair])
              for pair in zip(modes_of_poles(modal.poles(sample)),
                              modes_of_poles(modal.poles(corners)), strict=True))
    return om, ze


@x64
def _track_gamma(base: LinearModel, axes, roads, speeds, omega) -> np.ndarray:
    """The road's coherence between the model's tracks per column (roads x speeds, 1, N)
    [-] (:func:`~suspopt.spectra.modal.track_coherence`; 1 for a one-track model).  The
    track separation must not change along a sweep axis (one coherence per column)."""
    if not modal.track_groups(base)[1]:
        return np.ones((1, 1, 1))
    sep = base.track_separation()
    for name, values in axes.items():
        for x in (values[0], values[values.size // 2], values[-1]):
            other = base.replace(**{name: float(x)}).track_separation()
            if (other is None) != (sep is None) or (
                    sep is not None and not np.allclose(other, sep, rtol=1e-12, atol=0.0)):
                raise SuspoptError(f"{name}: the track separation changes along this sweep "
                                   f"axis ({sep!r} m to {other!r} m), so the road's coherence "
                                   "between the tracks differs per design; sweep one value "
                                   "per call")
    gamma = [np.broadcast_to(modal.track_coherence(base, r, speeds, omega),
                             (speeds.size, omega.size)) for r in roads]
    return np.concatenate(gamma)[:, None, :]


def linear_sweep_plan(model: LinearModel, road, speed, output=DEFAULT_OUTPUTS, weighting=None,
                      grid=None, chunk_size=None, speed_kmh=None, **axes) -> LinearSweepPlan:
    """Validate a sweep of ``model`` and precompute its blocks (the arguments of
    :func:`suspopt.sweep`): ``output`` names of the model's outputs (default all);
    ``weighting`` one ISO 2631-1 name (a weighted column for every m/s^2 output) or a
    mapping output -> name; ``**axes`` field -> 1-D values."""
    if model.shape != ():
        raise SuspoptError(f"model must be one design (scalar fields), got a batch of shape "
                           f"{model.shape}; give the varying fields as sweep axes")
    axes, corners = check_linear_axes(model, axes)
    speeds = check_speed(speed, one_d=True)
    kmh = check_speed_kmh(speed_kmh, speeds)
    road_names, roads = check_roads(road)
    metrics = _metrics(model, output, weighting)
    n_designs = math.prod(a.size for a in axes.values())
    if grid is None:
        grid = engine.default_rule(model, speeds,
                                   modes=_sample_modes(model, axes, corners, n_designs))
    else:
        grid = engine.check_finite_rule(grid)
    base = model.replace(**{n: float(v[0]) for n, v in axes.items()})
    columns = len(roads) * speeds.size
    q_bytes = 8 * columns * len(metrics) * grid.size
    one = linear_block_bytes(1, model, grid.size, columns, len(metrics))
    preferred = max(8, min(-(-n_designs // 8) * 8, _BLOCK_ELEMENTS // grid.size // 8 * 8))
    size = size_block(n_designs, one, q_bytes, preferred, chunk_size,
                      f"{grid.size} nodes x {len(roads)} road(s) x {speeds.size} speed(s)")
    omega, weights = jnp.asarray(grid.omega), jnp.asarray(grid.weights)
    q = np.concatenate([np.asarray(engine.column_psd(r, speeds, omega, weights,
                                                     tuple(w for _, w in metrics)))
                        for r in roads])                     # (roads x speeds, metrics, N)
    gamma = _track_gamma(base, axes, roads, speeds, np.asarray(grid.omega))
    return LinearSweepPlan(field_units={n: f.unit for n, f in model.fields.items()},
                           output_units=model.output_units, model=base,
                           axis_names=tuple(axes), axis_values=tuple(axes.values()),
                           road_names=road_names, roads=roads, speeds=speeds, speed_kmh=kmh,
                           metrics=metrics, grid=grid, block_designs=size, n_designs=n_designs,
                           q=q, gamma=gamma)
