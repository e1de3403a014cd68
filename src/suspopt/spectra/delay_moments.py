"""The half car's sweep kernel: its exact transfer polynomials in moment form, with the delay.

A registered fast path (:mod:`suspopt.spectra.registry`, entry point ``sweep_kernel``; the
contract in :mod:`suspopt.spectra.sweep_kernel`): a sweep of a
:class:`~suspopt.models.half_car.HalfCar` (:mod:`suspopt.sweeps.linear`) computes its blocks
with the half car's mean square (:func:`suspopt.spectra.polynomial.polynomial_mean_squares`)
split by the delay::

    E[y^2](d, r, v) = sum_i (A_di Q_i(r, v) + C_re,di Q_i cos(omega_i tau_v)
                             - C_im,di Q_i sin(omega_i tau_v))

with A, C of the design only (:func:`~suspopt.spectra.polynomial.stacked_gain_parts`)
and Q = G_zr(omega_i; v) |W_i|^2 w_i of road, speed and weighting only.  When
the wheelbase is not an axis, tau_v = L / v is the same for every design and
a block costs the polynomial evaluations (one Horner pass per polynomial and
node) and three matrix products ``(B x N) @ (N x roads*speeds)`` per metric.
Otherwise the phase is computed per design, node and speed.  The rule is
:func:`~suspopt.spectra.polynomial.half_car_grid` of the slowest speed and the
longest wheelbase of the axis box (grid=None).  Designs with a sharp or undamped
resonance (:mod:`suspopt.spectra.polynomial_resolution`) are flagged for the plan to
recompute by the registered ``mean_square`` (refined or inf).
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from .._jax import jax, jnp, x64
from ..metrics.iso2631 import weighting_magnitude_squared
from ..models.half_car import HalfCar
from ..models.polynomial_ops import PolynomialOps
from .polynomial import coefficient_kernel, delta_gain_squared, polynomial_rule
from .polynomial_resolution import flagged_designs
from .registry import register_fast_path
from .sweep_kernel import road_psd

__all__ = ["DelayMomentKernel", "delay_moment_kernel", "moment_polynomials",
           "delay_moment_block_bytes", "TRACE_COUNT"]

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


def _preferred_size(n_designs: int, n_nodes: int, columns: int) -> int:
    """Designs per block for speed: about :data:`_BLOCK_ELEMENTS` design-node elements and
    the largest (designs x nodes x roads x speeds) array of the kernel at most
    :data:`_ARRAY_ELEMENTS` (``columns`` = roads x speeds x weightings), a multiple of 8."""
    size = max(64, _BLOCK_ELEMENTS // max(n_nodes, 1) // 64 * 64)
    size = min(size, max(8, _ARRAY_ELEMENTS // max(n_nodes * columns, 1) // 8 * 8))
    return min(size, -(-n_designs // 8) * 8)


def delay_moment_block_bytes(size: int, n_nodes: int, n_roads: int, n_speeds: int,
                             n_outputs: int, n_metrics: int, n_weightings: int,
                             fixed: bool) -> int:
    """Estimated working set of one block of ``size`` designs [bytes].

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


def moment_polynomials(coeffs):
    """(A, C, D) of every output in x = omega^2 (pure jax): coefficient arrays (..., outputs, J).

    With N(j omega) = N_e(x) + j omega N_o(x) (even and odd parts, signs of
    (j omega)^k folded in) for the front and rear numerators,
    |N_f + N_r e^(-j omega tau)|^2 = A(x) + C(x) cos(omega tau) - omega D(x) sin(omega tau)
    with A = N_ef^2 + x N_of^2 + N_er^2 + x N_or^2, C = 2 (N_ef N_er + x N_of N_or) and
    D = 2 (N_of N_er - N_ef N_or) (:func:`~suspopt.spectra.polynomial.gain_parts` in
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




@dataclasses.dataclass(frozen=True, eq=False)
class DelayMomentKernel:
    """The half car's block kernel (module docstring); holds numpy arrays, the rule and
    plain values (it pickles).  ``q0`` (metrics, N, roads, speeds) is G_zr |W|^2 w of each
    metric at the rule's nodes; ``fixed``: the wheelbase is not a sweep axis."""

    grid: object
    block_designs: int
    speeds: np.ndarray
    n_roads: int
    metrics: tuple
    fixed: bool
    q0: np.ndarray

    def __getstate__(self):
        return {k: v for k, v in self.__dict__.items() if k != "_device"}

    def block_bytes(self, size: int) -> int:
        """Working set of a block of ``size`` designs [bytes] (:func:`delay_moment_block_bytes`,
        plus Q)."""
        return self.q0.nbytes + delay_moment_block_bytes(
            size, self.grid.size, self.n_roads, self.speeds.size,
            len({o for o, _ in self.metrics}), len(self.metrics),
            len({w for _, w in self.metrics}), self.fixed)

    def _arrays(self) -> dict:
        dev = self.__dict__.get("_device")
        if dev is None:
            dev = dict(omega=jnp.asarray(self.grid.omega), q0=jnp.asarray(self.q0),
                       speeds=jnp.asarray(self.speeds),
                       outputs=tuple(dict.fromkeys(o for o, _ in self.metrics)))
            object.__setattr__(self, "_device", dev)
        return dev

    def _kernel_args(self, hc: HalfCar) -> tuple:
        """The arguments of :func:`_block_kernel` for the designs ``hc`` (a padded batch)."""
        d = self._arrays()
        coeffs = coefficient_kernel(hc, d["outputs"])
        return (coeffs, jnp.broadcast_to(hc.wheelbase, (self.block_designs,)), d["omega"],
                d["q0"], d["speeds"], d["outputs"], self.metrics, self.fixed)

    @x64
    def compiled_bytes(self, hc: HalfCar) -> int:
        """What XLA allocates for one block's integration [bytes]: temporaries, arguments
        and outputs of the compiled :func:`_block_kernel` (``memory_analysis()``; compiles
        it; a check of :meth:`block_bytes`, which adds the host's columns)."""
        m = _block_kernel.lower(*self._kernel_args(hc)).compile().memory_analysis()
        return int(m.temp_size_in_bytes + m.argument_size_in_bytes + m.output_size_in_bytes)

    def launch(self, hc: HalfCar, count: int):
        """Start the block (asynchronous; inside ``@x64``) and, while the device integrates,
        find which designs have sharp or undamped resonances."""
        args = self._kernel_args(hc)
        rms = _block_kernel(*args)
        return rms, flagged_designs(np.asarray(args[0][0][0])[:count], self.grid, hc)

    def finish(self, pending, count: int):
        """(rms (metrics, count, roads, speeds), the flagged designs) from :meth:`launch`."""
        rms, (undamped, sharp) = pending
        return np.array(np.asarray(rms)[:, :count]), np.flatnonzero(undamped | sharp)


def delay_moment_kernel(model: HalfCar, base: HalfCar, corners: HalfCar, axes: dict, speeds,
                        roads, metrics: tuple, grid, sizer) -> DelayMomentKernel:
    """The half car's kernel of a sweep (the contract of :mod:`suspopt.spectra.sweep_kernel`):
    ``grid`` None gives :func:`~suspopt.spectra.polynomial.half_car_grid` of the slowest speed
    and the longest wheelbase of the axis box (``corners``)."""
    grid = polynomial_rule(corners, speeds, grid)
    n_designs = math.prod(a.size for a in axes.values())
    fixed = not set(_WHEELBASE_FIELDS) & set(axes)
    n_w = len({w for _, w in metrics})
    one = delay_moment_block_bytes(1, grid.size, len(roads), speeds.size,
                                   len({o for o, _ in metrics}), len(metrics), n_w, fixed)
    q0_bytes = 8 * len(metrics) * grid.size * len(roads) * speeds.size
    size = sizer(one, q0_bytes, _preferred_size(n_designs, grid.size,
                                                len(roads) * speeds.size * n_w),
                 f"{grid.size} nodes x {len(roads)} road(s) x {speeds.size} speed(s) x "
                 f"{n_w} weighting(s)")
    q0 = _road_columns(roads, speeds, grid.omega, grid.weights, metrics)  # sized: make it
    return DelayMomentKernel(grid=grid, block_designs=size, speeds=speeds, n_roads=len(roads),
                             metrics=metrics, fixed=fixed, q0=q0)


register_fast_path(HalfCar, sweep_kernel=delay_moment_kernel)
