"""Half-car sweeps: the Cartesian product of HalfCar axes x roads x speeds, in blocks.

:func:`suspopt.sweep` dispatches here when its model is a
:class:`~suspopt.models.half_car.HalfCar`; the conventions are the quarter car's
(:mod:`suspopt.sweeps.grid`): one row per (design, road, speed), designs in
the product order of the axes (first slowest), then roads, then speeds; the
axis columns, ``road`` (for a mapping), ``speed``, ``speed_kmh`` (if given)
and ``<output>_rms`` / ``<output>_<weighting>_rms``; units in
``df.attrs["units"]``; fixed-size blocks behind a picklable
:class:`HalfCarSweepPlan` (the same interface as
:class:`~suspopt.sweeps.blocks.SweepPlan`: ``plan.block(i)``, ``launch``/``finish``),
so streaming to ``out=`` (:func:`suspopt.io.tables.write_table`) and
``scheduler=`` work unchanged.

The block kernel is the half car's mean square
(:func:`suspopt.spectra.half_car.half_car_mean_squares`) split by the delay::

    E[y^2](d, r, v) = sum_i (A_di Q_i(r, v) + C_re,di Q_i cos(omega_i tau_v)
                             - C_im,di Q_i sin(omega_i tau_v))

with A, C of the design only (:func:`~suspopt.spectra.half_car.stacked_gain_parts`)
and Q = G_zr(omega_i; v) |W_i|^2 w_i of road, speed and weighting only.  When
the wheelbase is not an axis, tau_v = L / v is the same for every design and
a block costs the polynomial evaluations (one Horner pass per polynomial and
node) and three matrix products ``(B x N) @ (N x roads*speeds)`` per metric.
Otherwise the phase is computed per design, node and speed.  The rule is
:func:`~suspopt.spectra.half_car.half_car_grid` of the slowest speed and the
longest wheelbase of the axis box (grid=None).
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from .._jax import jax, jnp, x64
from ..errors import SuspoptError
from ..metrics.iso2631 import weighting_magnitude_squared
from ..models.half_car import (
    HALF_CAR_OUTPUTS,
    HALF_CAR_UNITS,
    HalfCar,
    check_half_car,
)
from ..models.polynomial_ops import PolynomialOps
from ..spectra.engine import check_outputs as check_half_car_outputs
from ..spectra.kernel import check_speed
from ..spectra.polynomial import (
    coefficient_kernel,
    delta_gain_squared,
    mean_square,
)
from ..spectra.polynomial import polynomial_rule as half_car_rule
from ..spectra.polynomial_resolution import flagged_designs
from ..spectra.registry import normalise_weighting, weightable_outputs
from .blocks import (
    DEFAULT_OUTPUTS,
    BlockLayout,
    axis_array,
    check_roads,
    check_speed_kmh,
    road_psd,
    size_block,
)

__all__ = ["HalfCarSweepPlan", "half_car_sweep_plan", "DEFAULT_HALF_CAR_OUTPUTS",
           "moment_polynomials", "half_car_block_bytes",
           "check_half_car_axes", "TRACE_COUNT"]

#: Outputs of a half-car sweep when none are named (the seat's are added for a car with one).
DEFAULT_HALF_CAR_OUTPUTS = ("front_body_accel", "rear_body_accel", "front_tyre_force",
                            "rear_tyre_force", "front_travel", "rear_travel")
#: Target (design x node) elements per block; blocks are padded to a multiple of 8 designs.
_BLOCK_ELEMENTS = 1 << 21
#: Largest (design x node x road x speed) array of an automatic block [elements] (32 MiB).
_ARRAY_ELEMENTS = 1 << 22
#: Coefficients of a moment polynomial at most (Delta of degree <= 10 with a seat: the
#: numerators' even and odd parts squared, in x = omega^2, padded to an even count).
_MOMENT_TERMS = 12
_WHEELBASE_FIELDS = ("cog_to_front_axle", "cog_to_rear_axle")

#: Number of times the block kernel has been traced (compiled); read by the tests.
TRACE_COUNT = 0


# --------------------------------------------------------------------------- validation
def check_half_car_axes(hc: HalfCar, axes) -> tuple[dict, HalfCar]:
    """(axes as 1-D float arrays, the batch of the axis box's corners) of a half-car sweep.

    Every axis must be a HalfCar field with finite values; the corners (each
    axis at its least and greatest value) are built as one HalfCar, which checks
    signs, physical ranges and the seat between the axles (linear in the
    values, so the corners bound every design).
    """
    units = {n: HALF_CAR_UNITS[n] for n in HalfCar.field_names()}
    out = {name: axis_array(name, values, "HalfCar", units) for name, values in axes.items()}
    corners = np.meshgrid(*[np.array([v.min(), v.max()]) for v in out.values()], indexing="ij")
    try:
        batch = hc.replace(**{n: c.reshape(-1) for n, c in zip(out, corners, strict=True)})
    except SuspoptError as e:
        raise SuspoptError(f"sweep axes: {e}") from None
    return out, batch


def _metrics(batch: HalfCar, output, weighting) -> tuple:
    if output is DEFAULT_OUTPUTS:
        output = DEFAULT_HALF_CAR_OUTPUTS + (("seat_accel_z", "seat_accel_x")
                                            if batch.seat_kind != "none" else ())
    outputs, _ = check_half_car_outputs(batch, output)
    if len(set(outputs)) != len(outputs):
        dup = next(o for o in outputs if outputs.count(o) > 1)
        raise SuspoptError(f"output {dup!r} is given twice; allowed: {', '.join(HALF_CAR_OUTPUTS)}")
    metrics = [(o, None) for o in outputs]
    if isinstance(weighting, str) or weighting is None:
        accel = weightable_outputs(batch)
        for o, w in zip(outputs, normalise_weighting(weighting, outputs, batch), strict=True):
            if w is not None and o in accel:
                metrics.append((o, w))
    else:
        named, _ = check_half_car_outputs(batch, tuple(getattr(weighting, "keys", list)()))
        metrics += [m for m in zip(named, normalise_weighting(weighting, named, batch),
                                   strict=True) if m[1] is not None]
    return tuple(metrics)


def _preferred_size(n_designs: int, n_nodes: int, columns: int) -> int:
    """Designs per block for speed: about :data:`_BLOCK_ELEMENTS` design-node elements and
    the largest (designs x nodes x roads x speeds) array of the kernel at most
    :data:`_ARRAY_ELEMENTS` (``columns`` = roads x speeds x weightings), a multiple of 8."""
    size = max(64, _BLOCK_ELEMENTS // max(n_nodes, 1) // 64 * 64)
    size = min(size, max(8, _ARRAY_ELEMENTS // max(n_nodes * columns, 1) // 8 * 8))
    return min(size, -(-n_designs // 8) * 8)


def half_car_block_bytes(size: int, n_nodes: int, n_roads: int, n_speeds: int, n_outputs: int,
                         n_metrics: int, n_weightings: int, fixed: bool) -> int:
    """Estimated working set of one half-car block of ``size`` designs [bytes].

    Every intermediate of :func:`_block_kernel` that grows with the block, 8 bytes a
    value: per weighting u = Q / |Delta|^2 and its products with the delay's cos and
    sin, (B x N x roads x speeds), 3 arrays (4 when the wheelbase is an axis, with
    its phase, cos and sin of B x N x speeds); 1 / |Delta|^2 and Horner's
    temporaries (B x N, 4 arrays); the moments (B x J x roads x speeds, 3 per
    weighting) and the polynomials A, C, D (B x outputs x J), J <=
    :data:`_MOMENT_TERMS`; the rms and the host columns (B x rows x (metrics + 3), 4
    arrays).  Checked against XLA's buffer assignment (``compiled.memory_analysis()``)
    in tests/test_sweep_budget.py.
    """
    rs = n_roads * n_speeds
    per = (n_weightings * n_nodes * rs * (3 if fixed else 4)
           + (0 if fixed else 3 * n_nodes * n_speeds) + 4 * n_nodes
           + 3 * _MOMENT_TERMS * (n_weightings * rs + n_outputs)
           + 4 * rs * (n_metrics + 3))
    return 8 * size * per


# --------------------------------------------------------------------------- kernel
@functools.partial(jax.jit, static_argnames=("size", "axis_names", "base_names"))
def _block_designs(counts, axis_values, base_values, size, axis_names, base_names):
    """The HalfCar of ``size`` designs from ``counts[0]`` (fields of shape (size,))."""
    idx = jnp.minimum(counts[0] + jnp.arange(size), counts[1] - 1)
    params = {n: jnp.broadcast_to(v, (size,))
              for n, v in zip(base_names, base_values, strict=True)}
    stride = 1
    for name, vals in zip(reversed(axis_names), reversed(axis_values), strict=True):
        params[name] = vals[(idx // stride) % vals.shape[0]]
        stride *= vals.shape[0]
    return HalfCar(**params)


def moment_polynomials(coeffs):
    """(A, C, D) of every output in x = omega^2 (pure jax): coefficient arrays (..., outputs, J).

    With N(j omega) = N_e(x) + j omega N_o(x) (even and odd parts, signs of
    (j omega)^k folded in) for the front and rear numerators,
    |N_f + N_r e^(-j omega tau)|^2 = A(x) + C(x) cos(omega tau) - omega D(x) sin(omega tau)
    with A = N_ef^2 + x N_of^2 + N_er^2 + x N_or^2, C = 2 (N_ef N_er + x N_of N_or) and
    D = 2 (N_of N_er - N_ef N_or) (:func:`~suspopt.spectra.half_car.gain_parts` in
    polynomial form).  ``coeffs`` is a tuple of (Delta, N_f, N_r) per output, (..., K).
    """
    k = max(max(c[1].shape[-1], c[2].shape[-1]) for c in coeffs)
    k += k % 2

    def stack(i):
        return jnp.stack([jnp.pad(c[i], [(0, 0)] * (c[i].ndim - 1) + [(0, k - c[i].shape[-1])])
                          for c in coeffs], axis=-2)

    sign = jnp.asarray((-1.0) ** np.arange(k // 2))
    nf, nr = stack(1), stack(2)
    ef, of, er, orr = nf[..., 0::2] * sign, nf[..., 1::2] * sign, nr[..., 0::2] * sign, \
        nr[..., 1::2] * sign
    P = PolynomialOps(jnp, nf.shape[:-1])

    def times_x(p):
        return jnp.pad(p, [(0, 0)] * (p.ndim - 1) + [(1, 0)])

    a = P.add(P.mul(ef, ef), times_x(P.mul(of, of)), P.mul(er, er), times_x(P.mul(orr, orr)))
    c = 2.0 * P.add(P.mul(ef, er), times_x(P.mul(of, orr)))
    d = 2.0 * (P.mul(of, er) - P.mul(ef, orr))
    j = a.shape[-1]
    return tuple(jnp.pad(p, [(0, 0)] * (p.ndim - 1) + [(0, j - p.shape[-1])]) for p in (a, c, d))


@functools.partial(jax.jit, static_argnames=("outputs", "metrics", "fixed"))
def _block_kernel(coeffs, wheelbase, omega, q0, speeds, outputs, metrics, fixed):
    """rms (metrics, designs, roads, speeds) from each output's coefficients, in moment form.

    E[y^2] = sum_j A_j M_j + C_j M^c_j - D_j M^s_j (:func:`moment_polynomials`) with the
    moments M_j = sum_i x_i^j u_i, M^c_j = sum_i x_i^j cos(omega_i tau) u_i and
    M^s_j = sum_i omega_i x_i^j sin(omega_i tau) u_i of u_i = Q_i / |Delta_i|^2
    (the quarter car's moment form, :func:`suspopt.spectra.kernel.mean_squares`, with the
    delay).  Delta is shared by every output, so a block costs one Horner pass of Delta
    per design and node and three matrix products per weighting, road and speed; the
    outputs cost J coefficients each.  ``q0`` (metrics, N, roads, speeds) holds
    G_zr |W|^2 w per metric; with ``fixed`` (the wheelbase not an axis) the delay's
    phase is the same for every design (module docstring)."""
    global TRACE_COUNT
    TRACE_COUNT += 1
    a, c, d = moment_polynomials(coeffs)  # (designs, outputs, J)
    inv = 1.0 / delta_gain_squared(coeffs[0][0], omega)  # (designs, N)
    x = omega * omega
    powers = jnp.cumprod(jnp.concatenate([jnp.ones((1,) + x.shape),
                                          jnp.broadcast_to(x, (a.shape[-1] - 1,) + x.shape)]),
                         axis=0).T  # (N, J)
    if fixed:
        phase = omega[:, None] * wheelbase[0] / speeds[None, :]  # (N, S)
    else:
        phase = omega[None, :, None] * wheelbase[:, None, None] / speeds[None, None, :]
    cos, sin = jnp.cos(phase), omega[:, None] * jnp.sin(phase)
    index = {o: i for i, o in enumerate(outputs)}
    moments, out = {}, []
    for m, (o, w) in enumerate(metrics):
        if w not in moments:
            u = inv[:, :, None, None] * q0[m][None]  # (designs, N, R, S)
            if fixed:
                moments[w] = (jnp.einsum("dnrs,nj->djrs", u, powers),
                              jnp.einsum("dnrs,nj,ns->djrs", u, powers, cos),
                              jnp.einsum("dnrs,nj,ns->djrs", u, powers, sin))
            else:
                moments[w] = (jnp.einsum("dnrs,nj->djrs", u, powers),
                              jnp.einsum("dnrs,nj,dns->djrs", u, powers, cos),
                              jnp.einsum("dnrs,nj,dns->djrs", u, powers, sin))
        mm, mc, ms_ = moments[w]
        i = index[o]
        ms = (jnp.einsum("dj,djrs->drs", a[:, i], mm) + jnp.einsum("dj,djrs->drs", c[:, i], mc)
              - jnp.einsum("dj,djrs->drs", d[:, i], ms_))
        out.append(jnp.sqrt(ms))
    return jnp.stack(out)


def _road_columns(roads, speeds, omega, weights, metrics) -> np.ndarray:
    """Q (metrics, N, roads, speeds) = G_zr(omega; v) |W(omega)|^2 w [numpy]."""
    g = np.stack([np.stack([road_psd(r, omega, float(v)) for v in speeds], axis=-1)
                  for r in roads], axis=1)  # (N, R, S)
    g = g * weights[:, None, None]
    return np.stack([g * np.asarray(weighting_magnitude_squared(w, omega / (2 * np.pi))
                                    )[:, None, None] for _, w in metrics])


# --------------------------------------------------------------------------- plan and blocks
@dataclasses.dataclass(frozen=True, eq=False)
class HalfCarSweepPlan(BlockLayout):
    """A validated half-car sweep in fixed-size blocks (the interface of SweepPlan).

    Holds numpy arrays, the roads, the rule and plain values (it pickles).
    Build it with :func:`half_car_sweep_plan`.

    Attributes
    ----------
    axis_names, axis_values : tuple
        Swept HalfCar fields and their 1-D values [SI], in product order.
    base : dict
        The base design's present fields [SI] (those of the axes are replaced).
    road_names, roads, speeds, speed_kmh, metrics, grid, block_designs, n_designs
        As in :class:`~suspopt.sweeps.blocks.SweepPlan`.
    q0 : ndarray (metrics, N, roads, speeds)
        G_zr |W|^2 w of each metric at the rule's nodes.
    """

    FIELD_UNITS = HALF_CAR_UNITS
    OUTPUT_UNITS = HALF_CAR_OUTPUTS

    axis_names: tuple
    axis_values: tuple
    base: dict
    road_names: tuple | None
    roads: tuple
    speeds: np.ndarray
    speed_kmh: np.ndarray | None
    metrics: tuple
    grid: object
    block_designs: int
    n_designs: int
    q0: np.ndarray

    @property
    def block_bytes(self) -> int:
        """Working set of one block [bytes] (:func:`half_car_block_bytes`, plus Q)."""
        return self.q0.nbytes + half_car_block_bytes(
            self.block_designs, self.grid.size, len(self.roads), self.speeds.size,
            len({o for o, _ in self.metrics}), len(self.metrics),
            len({w for _, w in self.metrics}), not set(_WHEELBASE_FIELDS) & set(self.axis_names))

    def _device_args(self) -> dict:
        dev = self.__dict__.get("_device")
        if dev is None:
            names = tuple(n for n in self.base if n not in self.axis_names)
            dev = dict(axis_values=tuple(jnp.asarray(v) for v in self.axis_values),
                       base_values=tuple(jnp.asarray(self.base[n]) for n in names),
                       omega=jnp.asarray(self.grid.omega), q0=jnp.asarray(self.q0),
                       speeds=jnp.asarray(self.speeds), size=self.block_designs,
                       metrics=self.metrics, axis_names=tuple(self.axis_names),
                       base_names=names, outputs=tuple(dict.fromkeys(o for o, _ in self.metrics)),
                       fixed=not set(_WHEELBASE_FIELDS) & set(self.axis_names))
            object.__setattr__(self, "_device", dev)
        return dev

    def _block_car(self, first: int) -> HalfCar:
        """The designs of the block from design ``first`` (a padded HalfCar batch)."""
        d = self._device_args()
        return _block_designs(np.array([first, self.n_designs], dtype=np.int64),
                              d["axis_values"], d["base_values"], d["size"], d["axis_names"],
                              d["base_names"])

    def _kernel_args(self, first: int, hc: HalfCar | None = None) -> tuple:
        """The arguments of :func:`_block_kernel` for the block from design ``first``
        (its designs ``hc``, built when not given)."""
        d = self._device_args()
        hc = self._block_car(first) if hc is None else hc
        coeffs = coefficient_kernel(hc, d["outputs"])
        return (coeffs, jnp.broadcast_to(hc.wheelbase, (d["size"],)), d["omega"], d["q0"],
                d["speeds"], d["outputs"], d["metrics"], d["fixed"])

    @x64
    def compiled_block_bytes(self) -> int:
        """What XLA allocates for one block's integration [bytes]: temporaries, arguments
        and outputs of the compiled :func:`_block_kernel` (``memory_analysis()``; compiles
        it; a check of :attr:`block_bytes`, which adds the host's columns)."""
        m = _block_kernel.lower(*self._kernel_args(0)).compile().memory_analysis()
        return int(m.temp_size_in_bytes + m.argument_size_in_bytes + m.output_size_in_bytes)

    def launch(self, i: int):
        """Start block ``i`` (asynchronous; inside ``@x64``); :meth:`finish` collects it."""
        first, _ = self.block_range(i)
        hc = self._block_car(first)
        args = self._kernel_args(first, hc)
        coeffs = args[0]
        rms = _block_kernel(*args)
        # while the device integrates: which designs have sharp or undamped resonances
        _, count = self.block_range(i)
        flags = flagged_designs(np.asarray(coeffs[0][0])[:count], self.grid, hc)
        return rms, flags

    def finish(self, i: int, pending) -> np.ndarray:
        """rms of block ``i`` (metrics, designs, roads, speeds) from :meth:`launch`; designs
        with a sharp or undamped resonance (:mod:`suspopt.spectra.half_car_resolution`) are
        recomputed by :func:`~suspopt.spectra.half_car.mean_square` (refined or inf)."""
        first, count = self.block_range(i)
        rms, (undamped, sharp) = pending
        out = np.array(np.asarray(rms)[:, :count])
        for d in np.flatnonzero(undamped | sharp):
            one = self.design(first + int(d))
            for m, (o, w) in enumerate(self.metrics):
                for r, road in enumerate(self.roads):
                    ms = mean_square(one, road, self.speeds, o, self.grid,
                                     None if w is None else {o: w})
                    out[m, d, r] = np.sqrt(ms)
        return out

    def design(self, d: int) -> HalfCar:
        """The HalfCar of design number ``d`` (product order)."""
        params = dict(self.base)
        stride = self.n_designs
        for name, vals in zip(self.axis_names, self.axis_values, strict=True):
            stride //= vals.size
            params[name] = float(vals[(d // stride) % vals.size])
        return HalfCar(**params)


@x64
def half_car_sweep_plan(hc: HalfCar, road, speed, output=DEFAULT_OUTPUTS, weighting=None,
                        grid=None, chunk_size=None, speed_kmh=None, **axes) -> HalfCarSweepPlan:
    """Validate a half-car sweep and precompute its blocks (the arguments of :func:`suspopt.sweep`).

    ``output`` names half-car outputs (default :data:`DEFAULT_HALF_CAR_OUTPUTS`,
    plus the seat's for a car with a seat); ``weighting`` one ISO 2631-1 name
    (a weighted column for every m/s^2 output) or a mapping output -> name
    (one weighted column each); ``grid`` None gives
    :func:`~suspopt.spectra.half_car.half_car_grid` of the slowest speed and
    the longest wheelbase of the axis box; ``**axes`` HalfCar field -> 1-D values.
    """
    check_half_car(hc)
    if hc.shape != ():
        raise SuspoptError(f"hc must be one design (scalar fields), got a batch of shape "
                           f"{hc.shape}; give the varying fields as sweep axes")
    axes, corners = check_half_car_axes(hc, axes)
    speeds = check_speed(speed, one_d=True)
    kmh = check_speed_kmh(speed_kmh, speeds)
    road_names, roads = check_roads(road)
    metrics = _metrics(corners, output, weighting)
    grid = half_car_rule(corners, speeds, grid)
    n_designs = math.prod(a.size for a in axes.values())
    base = {n: float(getattr(hc, n)) for n in hc.present_fields()}
    base.update({n: float(v[0]) for n, v in axes.items()})
    n_w = len({w for _, w in metrics})
    one = half_car_block_bytes(1, grid.size, len(roads), speeds.size, len({o for o, _ in metrics}),
                               len(metrics), n_w, not set(_WHEELBASE_FIELDS) & set(axes))
    q0_bytes = 8 * len(metrics) * grid.size * len(roads) * speeds.size
    size = size_block(n_designs, one, q0_bytes,
                      _preferred_size(n_designs, grid.size, len(roads) * speeds.size * n_w),
                      chunk_size, f"{grid.size} nodes x {len(roads)} road(s) x {speeds.size} "
                      f"speed(s) x {n_w} weighting(s)")
    q0 = _road_columns(roads, speeds, grid.omega, grid.weights, metrics)  # sized: make it
    return HalfCarSweepPlan(axis_names=tuple(axes), axis_values=tuple(axes.values()),
                            base=base, road_names=road_names, roads=roads, speeds=speeds,
                            speed_kmh=kmh, metrics=metrics, grid=grid,
                            block_designs=size,
                            n_designs=n_designs, q0=q0)
