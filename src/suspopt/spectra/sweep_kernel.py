"""The block kernel of a sweep: a model's mean squares for a block of designs x columns.

A sweep (:mod:`suspopt.sweeps.linear`, one plan type for every model) cuts the designs
into fixed-size blocks; this module holds what computes one block, asked of the spectra
registry (:mod:`suspopt.spectra.registry`, entry point ``sweep_kernel``) so that a model
with closed forms reaches its own fast path (the half car's transfer polynomials with the
wheelbase delay, :mod:`suspopt.spectra.delay_moments`) and every other
:class:`~suspopt.models.linear.LinearModel` the modal path here.

The contract: ``sweep_kernel(model, base, corners, axes, speeds, roads, metrics, grid,
sizer)`` (``base`` the model at the axes' first values, ``corners`` the axis box's
corners) returns a picklable kernel with ``grid`` (the rule: ``grid`` checked, or the
model's default for the axis box), ``block_designs``, ``block_bytes(size)``
[bytes], ``launch(block, count)`` (asynchronous; ``block`` the model of the block's
designs, padded, ``count`` the real ones) and ``finish(pending, count)`` -> (rms
(metrics, count, roads, speeds), indices of the designs the rule does not resolve, which
the plan recomputes by the model's ``mean_square``) and ``compiled_bytes(block)``.
``sizer(design_bytes, fixed_bytes, preferred, what)`` gives the designs per block
(:func:`suspopt.sweeps.blocks.size_block`).

The modal kernel is one call of :func:`suspopt.spectra.modal.column_mean_squares`: one
eigen-decomposition per design (the residue form), the modal sums per design and node
once, and for every (road, speed, weighting) column::

    E[y^2](d, r, v) = sum_i |h_d(omega_i; tau_v)|^2 G_zr,r(omega_i; v) |W_i|^2 w_i

(a one-wheel model: one matrix product of the designs' |H|^2 with the columns).  The
rule (grid=None) is :func:`~suspopt.spectra.engine.default_rule` at the slowest speed,
graded at the exact-pole resonances of a sample of the axis box (its corners and up to
:data:`POLE_SAMPLE` designs spread over the product); every block's exact poles flag
the designs it does not resolve (:func:`~suspopt.spectra.resolution.pole_flags`).

An axis over the model's geometry (:meth:`~suspopt.models.linear.LinearModel.geometry_fields`:
the full car's axle positions and track widths) moves the wheels and the tracks'
separation: then every block's delays tau_d,c,w = (max_i x_d,i - x_d,w) / v_c (B, C, W) and
coherence gamma_d,c(omega) (B, C, 1, N) are computed on the host from its designs
(:meth:`ModalSweepKernel.block_geometry`; scipy's K_nu for the isotropic coherence) and the
default rule is cut for the longest delay of the axis box (its corners and sample).
Without one the columns' delays and coherence are computed once, as before.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .._jax import jit, jnp, x64
from ..errors import SuspoptError
from ..models.linear import LinearModel
from . import engine, modal
from .poles import modes_of_poles
from .registry import register_fast_path
from .resolution import pole_flags

__all__ = ["ModalSweepKernel", "modal_sweep_kernel", "linear_block_bytes", "road_psd",
           "POLE_SAMPLE", "design_sample", "product_values"]

#: Designs of the axis box whose exact poles grade the default rule (besides the corners).
POLE_SAMPLE = 64
#: Target (design x node) elements per block; blocks are padded to a multiple of 8 designs.
_BLOCK_ELEMENTS = 1 << 21


@jit
def _road_psd_jit(road, omega, speed):
    return road.psd(omega, speed)


def road_psd(road, omega, speed) -> np.ndarray:
    """road.psd(omega, speed) as numpy, jitted for pytree roads (one compile per table size)."""
    try:
        g = _road_psd_jit(road, np.asarray(omega, dtype=np.float64), np.float64(speed))
    except TypeError:  # a road class that is not a pytree: evaluate eagerly
        g = road.psd(omega, speed)
    return np.asarray(g, dtype=np.float64)


def linear_block_bytes(size: int, model: LinearModel, n_nodes: int, n_columns: int,
                       n_metrics: int, per_design: bool = False) -> int:
    """Estimated working set of one block of ``size`` designs [bytes], 8 bytes a value: the
    pole factors (2n poles x 2 x 2 nodes, :func:`~suspopt.spectra.modal._modal_sums`'
    real matrix), the modal sums (metrics x wheels x 2 nodes, 3 copies: the product, its
    halves and the delayed track sums), the power per column (x columns x metrics x
    nodes, 3 for several wheels, else 1 without the columns), the residue products and
    the rms and host columns; ``per_design`` (a geometry axis): each design's delays and
    coherence (columns x (wheels + nodes)) and the phases cos, sin of every wheel
    (columns x nodes x 2 wheels)."""
    n, w = model.coordinates, len(model.wheels)
    per = n_nodes * (3 * 8 * n + 6 * n_metrics * w)
    per += n_nodes * n_metrics * (3 * n_columns if w > 1 else 1)
    per += 4 * n_columns * (n_metrics + 3) + 8 * n * n + 16 * n * n_metrics * w
    if per_design:
        per += n_columns * (w + n_nodes * (1 + 2 * w))
    return 8 * size * per


@dataclasses.dataclass(frozen=True, eq=False)
class ModalSweepKernel:
    """The modal block kernel of any LinearModel (module docstring); ``q`` (roads x speeds,
    metrics, N) is G_zr |W|^2 w of each column and metric, ``gamma`` the tracks' coherence
    per column and ``tau`` (roads x speeds, wheels) the wheels' delays [s].  With
    ``per_design`` (a geometry axis: the model's
    :meth:`~suspopt.models.linear.LinearModel.geometry_fields`) ``gamma`` and ``tau`` are
    None and every block's are computed on the host from its designs
    (:meth:`block_geometry`) from ``roads`` and ``speeds`` [m/s]."""

    model: LinearModel
    grid: object
    block_designs: int
    n_roads: int
    n_speeds: int
    metrics: tuple
    q: np.ndarray
    gamma: np.ndarray | None
    tau: np.ndarray | None
    per_design: bool = False
    roads: tuple = ()
    speeds: np.ndarray | None = None

    def __getstate__(self):
        return {k: v for k, v in self.__dict__.items() if k != "_device"}

    def block_bytes(self, size: int) -> int:
        """Working set of a block of ``size`` designs [bytes] (:func:`linear_block_bytes`,
        plus Q)."""
        return self.q.nbytes + linear_block_bytes(size, self.model, self.grid.size,
                                                  self.n_roads * self.n_speeds,
                                                  len(self.metrics), self.per_design)

    def _arrays(self) -> dict:
        dev = self.__dict__.get("_device")
        if dev is None:
            fixed = {} if self.per_design else dict(tau=jnp.asarray(self.tau),
                                                     gamma=jnp.asarray(self.gamma))
            dev = dict(omega=jnp.asarray(self.grid.omega), q=jnp.asarray(self.q),
                       outputs=tuple(o for o, _ in self.metrics), **fixed)
            object.__setattr__(self, "_device", dev)
        return dev

    def block_geometry(self, block: LinearModel) -> tuple[np.ndarray, np.ndarray]:
        """(tau (B, C, W) [s], gamma (B, C, 1, N) [-]) of the block's designs on the host:
        tau_w = (max_i x_i - x_w) / v of each design's
        :meth:`~suspopt.models.linear.LinearModel.wheel_positions` (modal module docstring)
        and the road's coherence at each design's track separation
        (:func:`~suspopt.spectra.modal.track_coherence`: scipy's K_nu for the isotropic
        form); columns road-major as ``q``."""
        x = np.asarray(block.wheel_positions(), dtype=np.float64)
        x = x.reshape(-1, x.shape[-1])                                    # (B, W)
        lag = x.max(axis=-1, keepdims=True) - x
        v = np.tile(self.speeds, self.n_roads)
        tau = lag[:, None, :] / v[None, :, None]
        if not modal.track_groups(block)[1]:
            return tau, np.ones((1, 1, 1, 1))
        omega = np.asarray(self.grid.omega)
        shape = (x.shape[0], self.n_speeds, omega.size)
        gamma = np.concatenate([np.broadcast_to(modal.track_coherence(block, r, self.speeds,
                                                                      omega), shape)
                                for r in self.roads], axis=1)
        return tau, gamma[:, :, None, :]

    def _columns(self, block: LinearModel):
        """(tau, gamma) of the block: the plan's per column, or per design."""
        d = self._arrays()
        if not self.per_design:
            return d["tau"], d["gamma"]
        return tuple(jnp.asarray(a) for a in self.block_geometry(block))

    def launch(self, block: LinearModel, count: int):
        """Start the block's mean squares and exact poles (asynchronous; inside ``@x64``)."""
        d = self._arrays()
        tau, gamma = self._columns(block)
        return modal.column_mean_squares(block, tau, d["omega"], d["q"], gamma,
                                         d["outputs"], False)

    def finish(self, pending, count: int):
        """(rms (metrics, count, roads, speeds), designs the rule does not resolve)."""
        ms, poles, free = pending
        ms = np.asarray(ms)[:count]                           # (designs, columns, metrics)
        out = np.sqrt(np.moveaxis(ms, -1, 0)).reshape(len(self.metrics), count, self.n_roads,
                                                      self.n_speeds)
        f = pole_flags(np.asarray(poles)[:count], self.grid, np.asarray(free)[:count],
                       engine.PEAK_GAPS)
        return out, np.flatnonzero(f["outside"] | f["undamped"] | f["sharp"])

    @x64
    def compiled_bytes(self, block: LinearModel) -> int:
        """What XLA allocates for one block [bytes] (``memory_analysis()``; compiles it)."""
        d = self._arrays()
        tau, gamma = self._columns(block)
        fn = jit(modal.column_mean_squares, static_argnames=("outputs", "paired"))
        m = fn.lower(block, tau, d["omega"], d["q"], gamma, outputs=d["outputs"],
                     paired=False).compile().memory_analysis()
        return int(m.temp_size_in_bytes + m.argument_size_in_bytes + m.output_size_in_bytes)


def product_values(axes: dict, n_designs: int, designs) -> dict:
    """Field -> the values (numpy, float64, shaped like ``designs``) of each axis of
    ``axes`` (field -> 1-D values) at the designs numbered ``designs`` in the sweep's
    product order (the first axis slowest) of ``n_designs`` designs."""
    designs, out, stride = np.asarray(designs, dtype=np.int64), {}, n_designs
    for name, vals in axes.items():
        stride //= vals.size
        out[name] = np.asarray(vals, dtype=np.float64)[(designs // stride) % vals.size]
    return out


def design_sample(model: LinearModel, axes: dict, n_designs: int) -> LinearModel:
    """Up to POLE_SAMPLE designs spread over the axis product (a batch,
    :meth:`~suspopt.models.linear.LinearModel.geometry_batch`)."""
    picks = np.unique(np.linspace(0, n_designs - 1, min(POLE_SAMPLE, n_designs)).astype(int))
    params = product_values(axes, n_designs, picks)
    return model.geometry_batch(**params) if params else model


def _sample_modes(sample: LinearModel, corners: LinearModel):
    """(omega_n, zeta) of the exact poles of the corners and the sample's designs."""
    om, ze = (np.concatenate([np.reshape(a, (-1, a.shape[-1])) for a in pair])
              for pair in zip(modes_of_poles(modal.poles(sample)),
                              modes_of_poles(modal.poles(corners)), strict=True))
    return om, ze


def _longest(model: LinearModel, axes: dict, batches) -> LinearModel:
    """The design of ``batches`` (the corners and the sample) whose wheels lie farthest
    apart, built by the constructor: the default rule's delay is the box's longest."""
    best, lag = model, -1.0
    for batch in batches:
        x = np.asarray(batch.wheel_positions())
        x = x.reshape(-1, x.shape[-1])
        spans = x.max(axis=-1) - x.min(axis=-1)
        i = int(np.argmax(spans))
        if spans[i] > lag:
            lag = float(spans[i])
            best = model.replace(**{n: float(np.ravel(np.broadcast_to(
                getattr(batch, n), batch.shape))[i]) for n in axes})
    return best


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


def modal_sweep_kernel(model: LinearModel, base: LinearModel, corners: LinearModel, axes: dict,
                       speeds, roads, metrics: tuple, grid, sizer) -> ModalSweepKernel:
    """The modal kernel of a sweep of ``model`` (one design; ``axes`` field -> 1-D values,
    ``base`` the model at their first values, ``corners`` the axis box's corners): the
    rule, the block size and the columns.  An axis over the model's geometry
    (:meth:`~suspopt.models.linear.LinearModel.geometry_fields`, more than one value): the
    delays and the coherence per design and block (:meth:`ModalSweepKernel.block_geometry`)
    and the default rule sized by the box's longest delay (corners and sample)."""
    n_designs = math.prod(a.size for a in axes.values())
    geometry = set(model.geometry_fields())
    per_design = any(n in geometry and np.unique(v).size > 1 for n, v in axes.items())
    if grid is None:
        sample = design_sample(model, axes, n_designs)
        rule_model = _longest(model, axes, (corners, sample)) if per_design else model
        grid = engine.default_rule(rule_model, speeds, modes=_sample_modes(sample, corners))
    else:
        grid = engine.check_finite_rule(grid)
    columns = len(roads) * speeds.size
    q_bytes = 8 * columns * len(metrics) * grid.size
    one = linear_block_bytes(1, model, grid.size, columns, len(metrics), per_design)
    preferred = max(8, min(-(-n_designs // 8) * 8, _BLOCK_ELEMENTS // grid.size // 8 * 8))
    size = sizer(one, q_bytes, preferred,
                 f"{grid.size} nodes x {len(roads)} road(s) x {speeds.size} speed(s)")
    omega, weights = jnp.asarray(grid.omega), jnp.asarray(grid.weights)
    q = np.concatenate([np.asarray(engine.column_psd(r, speeds, omega, weights,
                                                     tuple(w for _, w in metrics)))
                        for r in roads])                     # (roads x speeds, metrics, N)
    common = dict(model=base, grid=grid, block_designs=size, n_roads=len(roads),
                  n_speeds=speeds.size, metrics=metrics, q=q)
    if per_design:
        return ModalSweepKernel(**common, gamma=None, tau=None, per_design=True,
                                roads=tuple(roads), speeds=np.asarray(speeds, dtype=np.float64))
    gamma = _track_gamma(base, axes, roads, speeds, np.asarray(grid.omega))
    lag = np.array([max(w.position for w in base.wheels) - w.position for w in base.wheels])
    v = np.tile(speeds, len(roads))
    return ModalSweepKernel(**common, gamma=gamma, tau=lag[None, :] / v[:, None])


register_fast_path(LinearModel, sweep_kernel=modal_sweep_kernel)
