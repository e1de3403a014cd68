"""The sweep kernel of any model with delayed transfer polynomials, in moment form.

A fast path registered by capability (:func:`suspopt.spectra.registry.register_polynomial_path`,
entry point ``sweep_kernel``; the contract in :mod:`suspopt.spectra.sweep_kernel`): every
model class that registered :class:`~suspopt.models.closed_forms.DelayedPolynomials` (the
half car: :mod:`suspopt.models.half_car_modes`) sweeps (:mod:`suspopt.sweeps.linear`) with
its exact polynomials, W wheel inputs and their lags x_i [m] behind the first.  The mean
square (:func:`suspopt.spectra.polynomial.polynomial_mean_squares`) is split by the
delays dtau_ik = (x_k - x_i) / v of each pair of inputs i < k::

    E[y^2](d, r, v) = sum_n (A_dn Q_n(r, v) + sum_{i<k} (C_re,ikdn Q_n cos(omega_n dtau_ik)
                             - C_im,ikdn Q_n sin(omega_n dtau_ik)))

with A, C of the design only (:func:`~suspopt.spectra.polynomial.stacked_gain_terms`)
and Q = G_zr(omega_n; v) |W_n|^2 w_n of road, speed and weighting only.  When no sweep
axis changes a lag, every dtau is the same for every design and a block costs the
polynomial evaluations (one Horner pass per polynomial and node) and 1 + 2 P matrix
products ``(B x N) @ (N x roads*speeds)`` per metric (P = W (W - 1) / 2 pairs; the
half car: one pair, its wheelbase L).  Otherwise the phases are computed per design,
node and speed.  The rule is :func:`~suspopt.spectra.polynomial.polynomial_rule` of the
slowest speed and the longest lag of the axis box (grid=None).  Designs with a sharp or
undamped resonance (:mod:`suspopt.spectra.polynomial_resolution`) are flagged for the
plan to recompute by the registered ``mean_square`` (refined or inf).
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from .._jax import jit, jnp, x64
from ..metrics.iso2631 import weighting_magnitude_squared
from ..models.closed_forms import polynomials_of
from ..models.polynomial_ops import PolynomialOps
from .engine import graded_delay_rule
from .grid import NODE_BUCKET, round_delay_up
from .polynomial import (
    coefficient_kernel,
    coefficients,
    delta_gain_squared,
    longest_lag,
    polynomial_rule,
)
from .polynomial_resolution import flagged_designs, pole_estimates
from .registry import register_polynomial_path
from .sweep_kernel import design_sample, road_psd

__all__ = ["DelayMomentKernel", "delay_moment_kernel", "moment_polynomials",
           "delay_moment_block_bytes", "input_pairs", "lag_differences", "lags_fixed",
           "TRACE_COUNT", "sweep_rule"]

#: Target (design x node) elements per block; blocks are padded to a multiple of 8 designs.
_BLOCK_ELEMENTS = 1 << 21
#: Largest (design x node x road x speed) array of an automatic block [elements] (32 MiB).
_ARRAY_ELEMENTS = 1 << 22
#: Coefficients of a moment polynomial assumed at least by the block estimate (the half
#: car's with a seat: Delta of degree <= 10, the numerators' even and odd parts squared, in
#: x = omega^2, padded to an even count); a model with longer numerators uses its own.
_MOMENT_TERMS = 12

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
                             fixed: bool, pairs: int = 1, terms: int = _MOMENT_TERMS) -> int:
    """Estimated working set of one block of ``size`` designs [bytes].

    Every intermediate of :func:`_block_kernel` that grows with the block, 8 bytes a
    value, with P = ``pairs`` pairs of wheel inputs: per weighting u = Q / |Delta|^2
    and its products with each pair's cos and sin, (B x N x roads x speeds), 1 + 2 P
    arrays (2 + 2 P when a lag changes per design, with each pair's phase, cos and sin
    of B x N x speeds); 1 / |Delta|^2 and Horner's temporaries (B x N, 4 arrays); the
    moments (B x J x roads x speeds, 1 + 2 P per weighting) and the polynomials A and
    each pair's C, D (B x outputs x J), J = ``terms`` (at least :data:`_MOMENT_TERMS`);
    the rms and the host columns (B x rows x (metrics + 3), 4 arrays).  Checked
    against XLA's buffer assignment (``compiled.memory_analysis()``) in
    tests/test_sweep_budget.py.
    """
    rs = n_roads * n_speeds
    per = (n_weightings * n_nodes * rs * (1 + 2 * pairs if fixed else 2 + 2 * pairs)
           + (0 if fixed else 3 * pairs * n_nodes * n_speeds) + 4 * n_nodes
           + (1 + 2 * pairs) * terms * (n_weightings * rs + n_outputs)
           + 4 * rs * (n_metrics + 3))
    return 8 * size * per


def input_pairs(inputs: int) -> tuple:
    """The pairs (i, k), i < k, of ``inputs`` wheel inputs, in the order of
    :func:`~suspopt.spectra.polynomial.stacked_gain_terms`' cross terms."""
    return tuple((i, k) for i in range(inputs) for k in range(i + 1, inputs))


def moment_polynomials(coeffs):
    """(A, ((C, D) per pair of inputs i < k)) of every output in x = omega^2 (pure jax):
    coefficient arrays (..., outputs, J).

    With N_i(j omega) = E_i(x) + j omega O_i(x) (even and odd parts, signs of
    (j omega)^k folded in) for each wheel input's numerator,
    |sum_i N_i e^(-j omega tau_i)|^2 = A(x) + sum_{i<k} C_ik(x) cos(omega dtau_ik)
    - omega D_ik(x) sin(omega dtau_ik), dtau_ik = tau_k - tau_i, with
    A = sum_i E_i^2 + x O_i^2, C_ik = 2 (E_i E_k + x O_i O_k) and
    D_ik = 2 (O_i E_k - E_i O_k) (:func:`~suspopt.spectra.polynomial.stacked_gain_terms`
    in polynomial form: 2 Re(N_i conj(N_k) e^(j omega dtau_ik))).  ``coeffs`` is a tuple
    of (Delta, N_1, ..., N_W) per output, (..., K).
    """
    k = max(max(x.shape[-1] for x in c[1:]) for c in coeffs)
    k += k % 2

    def stack(i):
        return jnp.stack([jnp.pad(c[i], [(0, 0)] * (c[i].ndim - 1) + [(0, k - c[i].shape[-1])])
                          for c in coeffs], axis=-2)

    sign = jnp.asarray((-1.0) ** np.arange(k // 2))
    parts = []
    for i in range(1, len(coeffs[0])):
        n = stack(i)
        parts.append((n[..., 0::2] * sign, n[..., 1::2] * sign))
    P = PolynomialOps(jnp, parts[0][0].shape[:-1])

    def times_x(p):
        return jnp.pad(p, [(0, 0)] * (p.ndim - 1) + [(1, 0)])

    a = P.add(*[t for e, o in parts for t in (P.mul(e, e), times_x(P.mul(o, o)))])
    cross = [(2.0 * P.add(P.mul(parts[i][0], parts[k_][0]),
                          times_x(P.mul(parts[i][1], parts[k_][1]))),
              2.0 * (P.mul(parts[i][1], parts[k_][0]) - P.mul(parts[i][0], parts[k_][1])))
             for i, k_ in input_pairs(len(parts))]
    j = a.shape[-1]

    def pad(p):
        return jnp.pad(p, [(0, 0)] * (p.ndim - 1) + [(0, j - p.shape[-1])])

    return pad(a), tuple((pad(c), pad(d)) for c, d in cross)


def _pair_trig(omega, dx, speeds, fixed):
    """(cos, omega sin) of each pair's phase omega dx / v: (N, S) with ``fixed`` (one lag
    difference for every design: its first), else (designs, N, S); ``dx`` (P, designs)."""
    out = []
    for p in range(dx.shape[0]):
        if fixed:
            phase = omega[:, None] * dx[p, 0] / speeds[None, :]
        else:
            phase = omega[None, :, None] * dx[p][:, None, None] / speeds[None, None, :]
        out.append((jnp.cos(phase), omega[:, None] * jnp.sin(phase)))
    return out


@functools.partial(jit, static_argnames=("outputs", "metrics", "fixed"))
def _block_kernel(coeffs, dx, omega, q0, speeds, outputs, metrics, fixed):
    """rms (metrics, designs, roads, speeds) from each output's coefficients, in moment form.

    E[y^2] = sum_j A_j M_j + sum_{i<k} C_ik,j M^c_ik,j - D_ik,j M^s_ik,j
    (:func:`moment_polynomials`) with the moments M_j = sum_n x_n^j u_n,
    M^c_ik,j = sum_n x_n^j cos(omega_n dtau_ik) u_n and
    M^s_ik,j = sum_n omega_n x_n^j sin(omega_n dtau_ik) u_n of u_n = Q_n / |Delta_n|^2
    (the quarter car's moment form, :func:`suspopt.spectra.kernel.mean_squares`, with the
    delays).  Delta is shared by every output, so a block costs one Horner pass of Delta
    per design and node and 1 + 2 P matrix products per weighting, road and speed; the
    outputs cost J coefficients each.  ``dx`` (P, designs) holds each pair's lag
    difference x_k - x_i [m]; ``q0`` (metrics, N, roads, speeds) G_zr |W|^2 w per metric;
    with ``fixed`` (no lag changes along the sweep) the phases are the same for every
    design (module docstring)."""
    global TRACE_COUNT
    TRACE_COUNT += 1
    a, cross = moment_polynomials(coeffs)  # (designs, outputs, J)
    inv = 1.0 / delta_gain_squared(coeffs[0][0], omega)  # (designs, N)
    x = omega * omega
    powers = jnp.cumprod(jnp.concatenate([jnp.ones((1,) + x.shape),
                                          jnp.broadcast_to(x, (a.shape[-1] - 1,) + x.shape)]),
                         axis=0).T  # (N, J)
    trig = _pair_trig(omega, dx, speeds, fixed)
    spec = "dnrs,nj,ns->djrs" if fixed else "dnrs,nj,dns->djrs"
    index = {o: i for i, o in enumerate(outputs)}
    moments, out = {}, []
    for m, (o, w) in enumerate(metrics):
        if w not in moments:
            u = inv[:, :, None, None] * q0[m][None]  # (designs, N, R, S)
            moments[w] = (jnp.einsum("dnrs,nj->djrs", u, powers),
                          tuple((jnp.einsum(spec, u, powers, cos),
                                 jnp.einsum(spec, u, powers, sin)) for cos, sin in trig))
        mm, pair_moments = moments[w]
        i = index[o]
        ms = jnp.einsum("dj,djrs->drs", a[:, i], mm)
        for (c, d), (mc, ms_) in zip(cross, pair_moments, strict=True):
            ms = (ms + jnp.einsum("dj,djrs->drs", c[:, i], mc)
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


def lag_differences(model, pairs: tuple, size: int | None = None):
    """x_k - x_i [m] of each pair (i, k) of ``model``'s wheel inputs (its polynomials'
    ``lags``; the first input's lag, 0, is not subtracted): jax (P, ``size``) broadcast
    over a block of ``size`` designs, or, when ``size`` is None, a list of P flat numpy
    arrays (each the lag difference's own shape, raveled)."""
    lag = polynomials_of(model).lags(model)
    dx = [lag[k] if i == 0 else lag[k] - lag[i] for i, k in pairs]
    if size is None:
        return [np.ravel(np.asarray(x, dtype=np.float64)) for x in dx]
    if not dx:
        return jnp.zeros((0, size))
    return jnp.stack([jnp.broadcast_to(jnp.asarray(x, dtype=jnp.float64), (size,))
                      for x in dx])


def lags_fixed(base, axes: dict, corners, pairs: tuple) -> bool:
    """Whether every design of the sweep has ``base``'s lag differences: no axis changes
    them over its values (the other fields at ``base``) and the axis box's ``corners``
    have them too (lags are sums and differences of positions, so this covers the box)."""
    ref = [float(x[0]) for x in lag_differences(base, pairs)]
    batches = [base.replace(**{name: values}) for name, values in axes.items()
               if np.unique(values).size > 1] + [corners]
    return all(np.all(x == r) for b in batches
               for x, r in zip(lag_differences(b, pairs), ref, strict=True))


@dataclasses.dataclass(frozen=True, eq=False)
class DelayMomentKernel:
    """The block kernel of a model with delayed polynomials (module docstring); holds numpy
    arrays, the rule and plain values (it pickles).  ``q0`` (metrics, N, roads, speeds) is
    G_zr |W|^2 w of each metric at the rule's nodes; ``fixed``: no lag changes along the
    sweep; ``pairs`` the pairs (i, k) of wheel inputs; ``terms`` the moment polynomials'
    length assumed by the block estimate."""

    grid: object
    block_designs: int
    speeds: np.ndarray
    n_roads: int
    metrics: tuple
    fixed: bool
    q0: np.ndarray
    pairs: tuple
    terms: int

    def __getstate__(self):
        return {k: v for k, v in self.__dict__.items() if k != "_device"}

    def block_bytes(self, size: int) -> int:
        """Working set of a block of ``size`` designs [bytes] (:func:`delay_moment_block_bytes`,
        plus Q)."""
        return self.q0.nbytes + delay_moment_block_bytes(
            size, self.grid.size, self.n_roads, self.speeds.size,
            len({o for o, _ in self.metrics}), len(self.metrics),
            len({w for _, w in self.metrics}), self.fixed, len(self.pairs), self.terms)

    def _arrays(self) -> dict:
        dev = self.__dict__.get("_device")
        if dev is None:
            dev = dict(omega=jnp.asarray(self.grid.omega), q0=jnp.asarray(self.q0),
                       speeds=jnp.asarray(self.speeds),
                       outputs=tuple(dict.fromkeys(o for o, _ in self.metrics)))
            object.__setattr__(self, "_device", dev)
        return dev

    def _kernel_args(self, block) -> tuple:
        """The arguments of :func:`_block_kernel` for the designs ``block`` (a padded batch)."""
        d = self._arrays()
        coeffs = coefficient_kernel(block, d["outputs"])
        return (coeffs, lag_differences(block, self.pairs, self.block_designs), d["omega"],
                d["q0"], d["speeds"], d["outputs"], self.metrics, self.fixed)

    @x64
    def compiled_bytes(self, block) -> int:
        """What XLA allocates for one block's integration [bytes]: temporaries, arguments
        and outputs of the compiled :func:`_block_kernel` (``memory_analysis()``; compiles
        it; a check of :meth:`block_bytes`, which adds the host's columns)."""
        m = _block_kernel.lower(*self._kernel_args(block)).compile().memory_analysis()
        return int(m.temp_size_in_bytes + m.argument_size_in_bytes + m.output_size_in_bytes)

    def launch(self, block, count: int):
        """Start the block (asynchronous; inside ``@x64``) and, while the device integrates,
        find which designs have sharp or undamped resonances."""
        args = self._kernel_args(block)
        rms = _block_kernel(*args)
        return rms, flagged_designs(np.asarray(args[0][0][0])[:count], self.grid, block)

    def finish(self, pending, count: int):
        """(rms (metrics, count, roads, speeds), the flagged designs) from :meth:`launch`."""
        rms, (undamped, sharp) = pending
        return np.array(np.asarray(rms)[:, :count]), np.flatnonzero(undamped | sharp)


def _moment_terms(coeffs) -> int:
    """J of :func:`moment_polynomials` of ``coeffs`` (Delta, N_1, ..., N_W per output): the
    longest numerator's coefficient count, made even."""
    k = max(x.shape[-1] for c in coeffs for x in c[1:])
    return k + k % 2


def delay_moment_kernel(model, base, corners, axes: dict, speeds, roads, metrics: tuple, grid,
                        sizer) -> DelayMomentKernel:
    """The moment-form kernel of a sweep of a model with delayed polynomials (the contract of
    :mod:`suspopt.spectra.sweep_kernel`): ``grid`` None gives :func:`sweep_rule`."""
    n_designs = math.prod(a.size for a in axes.values())
    outputs = tuple(dict.fromkeys(o for o, _ in metrics))
    grid = (sweep_rule(model, corners, axes, speeds, n_designs, outputs[0]) if grid is None
            else polynomial_rule(corners, speeds, grid))
    coeffs = coefficients(base, outputs)  # numpy, of one design: the inputs and degrees
    pairs = input_pairs(len(coeffs[0]) - 1)
    fixed = lags_fixed(base, axes, corners, pairs)
    terms = max(_MOMENT_TERMS, _moment_terms(coeffs))
    n_w = len({w for _, w in metrics})
    one = delay_moment_block_bytes(1, grid.size, len(roads), speeds.size, len(outputs),
                                   len(metrics), n_w, fixed, len(pairs), terms)
    q0_bytes = 8 * len(metrics) * grid.size * len(roads) * speeds.size
    size = sizer(one, q0_bytes, _preferred_size(n_designs, grid.size,
                                                len(roads) * speeds.size * n_w),
                 f"{grid.size} nodes x {len(roads)} road(s) x {speeds.size} speed(s) x "
                 f"{n_w} weighting(s)")
    q0 = _road_columns(roads, speeds, grid.omega, grid.weights, metrics)  # sized: make it
    return DelayMomentKernel(grid=grid, block_designs=size, speeds=speeds, n_roads=len(roads),
                             metrics=metrics, fixed=fixed, q0=q0, pairs=pairs, terms=terms)


def sweep_rule(model, corners, axes: dict, speeds, n_designs: int, output: str):
    """The default rule of a sweep: :func:`~suspopt.spectra.polynomial.polynomial_rule` of
    the slowest speed and the longest lag of the axis box (``corners``), plus graded panels
    at the resonances of the corners and of a sample of the designs
    (:func:`~suspopt.spectra.sweep_kernel.design_sample`) that it does not resolve: the
    roots of their Delta (:func:`~suspopt.spectra.polynomial_resolution.pole_estimates`,
    exact poles), graded as the modal sweep's rule
    (:func:`~suspopt.spectra.engine.graded_delay_rule`), padded to a multiple of
    :data:`~suspopt.spectra.grid.NODE_BUCKET` nodes (one compiled shape per sweep, not a
    power of two: every node of a block costs the same).  A design the rule still does not
    resolve is flagged by its own poles in every block and re-integrated on its own rule.
    ``output``: any output of the model (Delta is every output's denominator).
    """
    plain = polynomial_rule(corners, speeds, None)
    tau = round_delay_up(longest_lag(corners) / float(np.min(speeds)))
    modes = [pole_estimates(coefficients(b, (output,))[0][0])
             for b in (corners, design_sample(model, axes, n_designs))]
    modes = [np.concatenate([m[k].reshape(-1, m[k].shape[-1]) for m in modes])
             for k in (0, 1)]
    graded = graded_delay_rule(tau, *plain.band, modes, polynomials_of(corners).rule_name,
                               NODE_BUCKET)
    return plain if graded is None else graded


register_polynomial_path(sweep_kernel=delay_moment_kernel)
