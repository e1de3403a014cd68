"""One sweep plan for any LinearModel: the Cartesian product of its fields x roads x speeds.

:func:`suspopt.sweep` comes here for every :class:`~suspopt.models.linear.LinearModel`
(the half car, the full car, a user's own; the quarter car keeps its folded kernel in
:mod:`suspopt.sweeps.blocks`); the conventions are the quarter car's
(:mod:`suspopt.sweeps.grid`): one row per (design, road, speed), designs in the product
order of the axes (first slowest), then roads, then speeds; the axis columns, ``road``
(for a mapping), ``speed``, ``speed_kmh`` (if given) and ``<output>_rms`` /
``<output>_<weighting>_rms``; units in ``df.attrs["units"]`` from the model's field units
(``model.field_units``) and the registered output units; fixed-size blocks behind a
picklable :class:`LinearSweepPlan` (the interface of
:class:`~suspopt.sweeps.blocks.SweepPlan`, on :class:`~suspopt.sweeps.blocks.BlockLayout`),
so streaming to ``out=`` and ``scheduler=`` work unchanged.

A block's mean squares come from the kernel the spectra registry gives the model (entry
point ``sweep_kernel``, :mod:`suspopt.spectra.sweep_kernel`): the modal kernel of any
LinearModel, or a model's registered fast path (the half car's transfer polynomials in
moment form with the wheelbase delay, :mod:`suspopt.spectra.delay_moments`).  The kernel
picks the rule (grid=None) and the block size and flags the designs its rule does not
resolve; those are recomputed here by the model's registered ``mean_square`` (refined, inf
when undamped, refused when a mode lies outside the band), so a row equals
:func:`suspopt.rms` of its design.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from .._jax import jax, jit, jnp, x64
from ..errors import SuspoptError
from ..models.linear import LinearModel
from ..spectra import engine, registry, response  # noqa: F401 - response: every model's registered paths
from ..spectra.kernel import check_speed
from ..spectra.registry import entry_point, normalise_weighting, output_units, weightable_outputs
from .blocks import (
    DEFAULT_OUTPUTS,
    BlockLayout,
    axis_array,
    check_roads,
    check_speed_kmh,
    size_block,
)

__all__ = ["LinearSweepPlan", "linear_sweep_plan", "check_linear_axes", "sweep_kernel_of"]


def _metrics(model: LinearModel, output, weighting) -> tuple:
    """(output, weighting or None) of each rms column: every output, then the weighted."""
    outputs = model.sweep_outputs if output is DEFAULT_OUTPUTS else output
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
    of the model (``model.field_units``) with finite values inside the field's bounds
    (checked at the corners: the model checks them).  A block is the pytree with new
    leaves: an axis over a field the model keeps as structure is refused
    (:meth:`~suspopt.models.linear.LinearModel.check_traced_field`), except the model's
    geometry (:meth:`~suspopt.models.linear.LinearModel.geometry_fields`), whose delays and
    coherence the kernel takes per design."""
    units = model.field_units
    out = {name: axis_array(name, values, model.name, units) for name, values in axes.items()}
    geometry = model.geometry_fields()
    for name, values in out.items():
        if np.unique(values).size > 1 and name not in geometry:
            model.check_traced_field(name)
    if not out:
        return out, model
    corners = np.meshgrid(*[np.array([v.min(), v.max()]) for v in out.values()], indexing="ij")
    try:
        batch = model.geometry_batch(**{n: c.reshape(-1)
                                        for n, c in zip(out, corners, strict=True)})
    except SuspoptError as e:
        raise SuspoptError(f"sweep axes: {e}") from None
    return out, batch


@functools.partial(jit, static_argnames=("size", "axis_names"))
def _block_values(counts, axis_values, base_values, size, axis_names):
    """Field values of ``size`` designs from ``counts[0]`` (product order; padded)."""
    idx = jnp.minimum(counts[0] + jnp.arange(size), counts[1] - 1)
    params = {n: jnp.broadcast_to(v, (size,)) for n, v in base_values.items()}
    stride = 1
    for name, vals in zip(reversed(axis_names), reversed(axis_values), strict=True):
        params[name] = vals[(idx // stride) % vals.shape[0]]
        stride *= vals.shape[0]
    return params




def sweep_kernel_of(model: LinearModel):
    """The ``sweep_kernel`` the spectra registry gives ``model``'s class
    (:mod:`suspopt.spectra.sweep_kernel`)."""
    return entry_point(model, "sweep_kernel")


@dataclasses.dataclass(frozen=True, eq=False)
class LinearSweepPlan(BlockLayout):
    """A validated sweep of a LinearModel in fixed-size blocks (the interface of SweepPlan).

    Holds the model at the axes' first values (its dynamics function must pickle for a
    cluster), plain values and the block kernel of the model's class (numpy arrays, the
    roads and the rule; :mod:`suspopt.spectra.sweep_kernel`).  Build it with
    :func:`linear_sweep_plan`.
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
    n_designs: int
    kernel: object

    @property
    def FIELD_UNITS(self) -> dict:  # noqa: N802 - BlockLayout's unit tables, per model here
        return self.field_units

    @property
    def OUTPUT_UNITS(self) -> dict:  # noqa: N802
        return self.output_units

    @property
    def grid(self):
        """The quadrature rule (the kernel's)."""
        return self.kernel.grid

    @property
    def block_designs(self) -> int:
        """Designs per block (the last is padded)."""
        return self.kernel.block_designs

    @property
    def block_bytes(self) -> int:
        """Working set of one block [bytes] (the kernel's estimate)."""
        return self.kernel.block_bytes(self.block_designs)

    def _device_args(self) -> dict:
        dev = self.__dict__.get("_device")
        if dev is None:
            names = tuple(n for n in self.model.present_fields() if n not in self.axis_names)
            dev = dict(axis_values=tuple(jnp.asarray(a) for a in self.axis_values),
                       base={k: jnp.asarray(np.ravel(getattr(self.model, k))[0]) for k in names})
            object.__setattr__(self, "_device", dev)
        return dev

    def _block_model(self, first: int) -> LinearModel:
        """The designs of the block from design ``first`` (a padded batch of the model)."""
        d = self._device_args()
        vals = _block_values(np.array([first, self.n_designs], dtype=np.int64),
                             d["axis_values"], d["base"], self.block_designs,
                             tuple(self.axis_names))
        tree = jax.tree_util.tree_structure(self.model)
        return jax.tree_util.tree_unflatten(tree, [vals[k] for k in self.model.present_fields()])

    @x64
    def compiled_block_bytes(self) -> int:
        """What XLA allocates for one block [bytes] (the kernel's ``memory_analysis()``;
        compiles it; a check of :attr:`block_bytes`)."""
        return self.kernel.compiled_bytes(self._block_model(0))

    def launch(self, i: int):
        """Start block ``i`` (asynchronous; inside ``@x64``); :meth:`finish` collects it."""
        first, count = self.block_range(i)
        return self.kernel.launch(self._block_model(first), count)

    def finish(self, i: int, pending) -> np.ndarray:
        """rms of block ``i`` (metrics, designs, roads, speeds); the designs the kernel's rule
        does not resolve are recomputed by the model's registered ``mean_square``."""
        first, count = self.block_range(i)
        out, flagged = self.kernel.finish(pending, count)
        try:
            self._resolve(out, first + flagged, flagged)
        except SuspoptError:           # refused: the first such design's own message
            for d in flagged:
                self._resolve(out, [first + int(d)], [int(d)], one=True)
        return out

    def _resolve(self, out, designs, rows, one=False) -> None:
        """Fill ``out``'s ``rows`` with the entry point's rms of the designs numbered
        ``designs`` (:meth:`flagged_batches`; ``one``: a single design, built alone)."""
        batches = ([(self.design(int(designs[0])), np.asarray(rows))] if one
                   else self.flagged_batches(designs, rows))
        for batch, picked in batches:
            mean_square = entry_point(batch, "mean_square")
            for m, (o, w) in enumerate(self.metrics):
                for r, road in enumerate(self.roads):
                    value = mean_square(batch, road, self.speeds, o, self.grid,
                                        None if w is None else {o: w})   # (F, speeds)
                    out[m, picked, r] = np.sqrt(value)

    def flagged_batches(self, designs, rows):
        """(batch, rows): the designs numbered ``designs`` (product order) as batches of
        shape (F, 1) (against the speeds), with the block ``rows`` they fill; one batch per
        distinct value of the swept geometry fields (a batch's wheels are one design's,
        :meth:`~suspopt.models.linear.LinearModel.geometry_batch`).  An (F, 1) batch gives
        each re-integrated design's mean square bit for bit as a call on that design alone
        (tests/test_rule_batches.py, tests/test_sweep_flagged.py), in one call per metric
        and road."""
        designs, rows = np.asarray(designs, dtype=np.int64), np.asarray(rows, dtype=np.int64)
        values = self.axis_values_at(designs)
        geometry = [n for n in self.axis_names if n in set(self.model.geometry_fields())]
        keys = [tuple(float(values[n][j]) for n in geometry) for j in range(designs.size)]
        for key in dict.fromkeys(keys):
            pick = np.asarray([j for j, k in enumerate(keys) if k == key], dtype=np.int64)
            params = {n: values[n][pick][:, None] for n in self.axis_names if n not in geometry}
            params.update(zip(geometry, key, strict=True))
            yield self.model.replace(**params), rows[pick]

    def design(self, d: int) -> LinearModel:
        """The model of design number ``d`` (product order)."""
        return self.model.replace(**{name: float(v)
                                     for name, v in self.axis_values_at(d).items()})


@x64
def linear_sweep_plan(model: LinearModel, road, speed, output=DEFAULT_OUTPUTS, weighting=None,
                      grid=None, chunk_size=None, speed_kmh=None, **axes) -> LinearSweepPlan:
    """Validate a sweep of ``model`` and precompute its blocks (the arguments of
    :func:`suspopt.sweep`): ``output`` names of the model's outputs (default
    ``model.sweep_outputs``); ``weighting`` one ISO 2631-1 name (a weighted column for
    every m/s^2 output) or a mapping output -> name; ``**axes`` field -> 1-D values."""
    if model.shape != ():
        raise SuspoptError(f"model must be one design (scalar fields), got a batch of shape "
                           f"{model.shape}; give the varying fields as sweep axes")
    axes, corners = check_linear_axes(model, axes)
    speeds = check_speed(speed, one_d=True)
    kmh = check_speed_kmh(speed_kmh, speeds)
    road_names, roads = check_roads(road)
    metrics = _metrics(model, output, weighting)
    n_designs = math.prod(a.size for a in axes.values())
    base = model.replace(**{n: float(v[0]) for n, v in axes.items()})

    def sizer(design_bytes, fixed_bytes, preferred, what):
        return size_block(n_designs, design_bytes, fixed_bytes, preferred, chunk_size, what)

    kernel = sweep_kernel_of(model)(model, base, corners, axes, speeds, roads, metrics, grid,
                                    sizer)
    return LinearSweepPlan(field_units=model.field_units, output_units=output_units(model),
                           model=base, axis_names=tuple(axes), axis_values=tuple(axes.values()),
                           road_names=road_names, roads=roads, speeds=speeds, speed_kmh=kmh,
                           metrics=metrics, n_designs=n_designs, kernel=kernel)


registry.register_fast_path(LinearModel, sweep_plan=linear_sweep_plan)
