"""H(j omega) of any linear model in modal (residue) form: exact poles, no solve per frequency.

For M q'' + C q' + K q = K_r z_r + C_r z_r' (:mod:`suspopt.models.linear`) the state
x = (q, q') obeys x' = A x + B_f f with A = [[0, I], [-M^-1 K, -M^-1 C]] and
B_f = [0; M^-1].  With the eigen-decomposition A = V diag(lambda) V^-1, computed ONCE per
design, the receptance is a sum over the 2n modes (Meirovitch, *Fundamentals of
Vibrations*, 2001, sec. 7.15; Ewins, *Modal Testing*, 2000, sec. 2.7)::

    Z(s)^-1 = (M s^2 + C s + K)^-1 = sum_k l_k r_k^T / (s - lambda_k),
    l = [I 0] V  (n x 2n),   r = V^-1 B_f  (2n x n)

and its Markov parameters give the polynomial parts of s^m Z^-1 exactly
(sum_k R_k = 0, sum_k lambda_k R_k = M^-1, sum_k lambda_k^2 R_k = -M^-1 C M^-1), so
every output y = (C_d + s C_v + s^2 C_a) q + (D_d + s D_v) z_r to the road under each wheel,
q = Z^-1 (K_r + s C_r) z_r, is::

    H(s) = sum_k alpha_k beta_k^T / (s - lambda_k) + D_0 + s D_1
    alpha_k = (C_d + lambda_k C_v + lambda_k^2 C_a) l_k,   beta_k = (K_r + lambda_k C_r)^T r_k
    D_0 = D_d + C_a M^-1 K_r + C_v M^-1 C_r - C_a M^-1 C M^-1 C_r,   D_1 = D_v + C_a M^-1 C_r

(strictly proper modal sums plus the exact feed-through: no cancellation at high
frequency).  Evaluating H at N frequencies costs 2n complex divisions per node and
design plus the products with alpha and beta — no matrix is inverted per frequency.

Wheels meet the road with delays tau_w = (x_front - x_w) / v; wheels on one track see
the same profile, the left and right tracks have the real normalised cross spectrum
gamma in [0, 1] (DESIGN.md, "Two tracks"): the input cross-spectral matrix of the two
profiles is G_zr [[1, gamma], [gamma, 1]], so y = h_L z_L + h_R z_R has the PSD
G_zr (|h_L|^2 + |h_R|^2 + 2 gamma Re(h_L conj(h_R))) (Newland, *An Introduction to Random
Vibrations*, 1993, ch. 7, the multi-input response).  Writing the right track as
gamma * left + sqrt(1 - gamma^2) * (an independent profile) gives the same PSD as a sum
of squares over the two independent inputs, which can never come out negative::

    G_y = G_zr(omega; v) (|h_L + gamma h_R|^2 + (1 - gamma^2) |h_R|^2),
    h_T = sum_{w on track T} H_w(j omega) exp(-j omega tau_w)

(expanding: |h_L|^2 + 2 gamma Re(h_L conj h_R) + gamma^2 |h_R|^2 + (1 - gamma^2) |h_R|^2,
the matrix form above).  The wheels' cross spectra are G_zr c_ij exp(-j omega (tau_i -
tau_j)), c = 1 on one track and gamma across.  gamma is the road's (``road.coherence``,
:mod:`suspopt.roads.coherence`) at the spatial frequency n = omega / (2 pi v) and the
model's track separation (:meth:`~suspopt.models.linear.LinearModel.track_separation`):
:func:`track_coherence`.

(one-track models: G_y = G_zr |h|^2, the report's Eq. 25 with the delays).

Accuracy: the residue form is exact in exact arithmetic; in floating point its error
grows with the condition of V, i.e. near a *defective* A (two modes merging, e.g. a
mode at exactly critical damping); such designs are to be detected from cond(V) (not yet
done: the next step of issue 17).
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any

import numpy as np

from .._jax import is_tracer, jax, jit, jnp, register_pytree, x64
from ..models.linear import LinearModel, Matrices
from . import transfer
from .poles import pole_starts, polynomial_roots

__all__ = ["Modal", "modal_form", "delays", "track_groups", "frequency_response",
           "mean_squares", "track_coherence", "gain_squared", "column_mean_squares", "poles",
           "state_space", "state_matrix", "exact_poles", "uses_transfer", "check_one_geometry"]


@dataclasses.dataclass(frozen=True)
class Modal:
    """The residue form of a batch of designs (arrays with the batch shape in front).

    ``poles`` (..., 2n) [rad/s, complex]; ``alpha`` (..., O, 2n); ``beta`` (..., 2n, W);
    ``d0``, ``d1`` (..., O, W) the feed-through.
    """

    poles: Any
    alpha: Any
    beta: Any
    d0: Any
    d1: Any


register_pytree(Modal, tuple(f.name for f in dataclasses.fields(Modal)))


def state_matrix(m: Matrices):
    """A = [[0, I], [-M^-1 K, -M^-1 C]] of each design (module docstring)."""
    return _state_matrix(m)[0]


def _state_matrix(m: Matrices):
    """A = [[0, I], [-M^-1 K, -M^-1 C]] and M^-1 of each design."""
    n = m.mass.shape[-1]
    m_inv = jnp.linalg.inv(m.mass)
    eye = jnp.broadcast_to(jnp.eye(n), m.mass.shape)
    top = jnp.concatenate([jnp.zeros_like(eye), eye], axis=-1)
    bottom = jnp.concatenate([-m_inv @ m.stiffness, -m_inv @ m.damping], axis=-1)
    return jnp.concatenate([top, bottom], axis=-2), m_inv


def modal_form(m: Matrices) -> Modal:
    """Poles, residue factors and feed-through of every design (module docstring)."""
    a, m_inv = _state_matrix(m)
    n = m.mass.shape[-1]
    lam, v = jax.lax.linalg.eig(a, compute_left_eigenvectors=False, enable_eigvec_derivs=True)
    b_f = jnp.concatenate([jnp.zeros_like(m_inv), m_inv], axis=-2).astype(v.dtype)
    r = jnp.linalg.solve(v, b_f)                                  # (..., 2n, n)
    left = v[..., :n, :]                                          # (..., n, 2n)
    cd, cv, ca = (x.astype(v.dtype) for x in (m.c_d, m.c_v, m.c_a))
    lam_row = lam[..., None, :]
    alpha = cd @ left + lam_row * (cv @ left) + lam_row ** 2 * (ca @ left)   # (..., O, 2n)
    lam_col = lam[..., :, None]
    beta = r @ m.road_stiffness.astype(v.dtype) + lam_col * (r @ m.road_damping.astype(v.dtype))
    d0 = (m.d_d + m.c_a @ m_inv @ m.road_stiffness + m.c_v @ m_inv @ m.road_damping
          - m.c_a @ m_inv @ m.damping @ m_inv @ m.road_damping)
    d1 = m.d_v + m.c_a @ m_inv @ m.road_damping
    return Modal(lam, alpha, beta, d0, d1)


def delays(model: LinearModel, speed):
    """Delay tau_w = (x_front - x_w) / v of each wheel [s], shaped speed.shape + (W,).

    One delay per wheel for the whole batch: a batch whose wheels stand at different
    positions per design (:meth:`~suspopt.models.linear.LinearModel.geometry_batch`) is
    refused (:func:`check_one_geometry`); a sweep gives each design its own delays.
    """
    x = np.array([w.position for w in model.wheels])
    check_one_geometry(model, x)
    lag = (x.max() - x)
    if is_tracer(speed):
        return jnp.asarray(lag) / jnp.asarray(speed, dtype=jnp.float64)[..., None]
    return lag / np.asarray(speed, dtype=np.float64)[..., None]   # numpy: no eager dispatch


def check_one_geometry(model: LinearModel, x) -> None:
    """SuspoptError if the designs of a concrete batch have their wheels at other positions
    than ``x`` [m] (the model's :attr:`wheels`); traced designs are the caller's own."""
    from ..errors import SuspoptError

    if any(is_tracer(leaf) for leaf in jax.tree_util.tree_leaves(model)):
        return
    pos = np.asarray(model.wheel_positions(), dtype=np.float64)
    if pos.size and not np.array_equal(pos, np.broadcast_to(x, pos.shape)):
        far = np.unique(pos.reshape(-1, pos.shape[-1]), axis=0)
        raise SuspoptError(
            f"the designs of this batch have their wheels at different positions "
            f"({far[0].tolist()} m to {far[-1].tolist()} m), so the road reaches them with "
            "different delays; give the geometry as a sweep axis (so.sweep) or build one "
            "model per geometry")


def track_groups(model: LinearModel) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """Wheel indices on the (left or single, right) track; the right group empty on one track."""
    left = tuple(i for i, w in enumerate(model.wheels) if w.track in (None, "left"))
    right = tuple(i for i, w in enumerate(model.wheels) if w.track == "right")
    return left, right


def _modal_sums(modal: Modal, omega, outputs):
    """u_w = sum_k alpha_ok beta_kw / (j omega - lambda_k) + d0_ow + j omega d1_ow per wheel.

    Real arithmetic (re, im), each (..., O, W, N): 2n real divisions per design and node
    for the pole factors g_k = 1 / (j omega - lambda_k), the residue products
    rho_owk = alpha_ok beta_kw once per design, and the sum over the modes as one real
    matrix product per design, [Re rho, Im rho] (OW, 4n) @ [[Re g, Im g], [-Im g, Re g]]
    (4n, 2N) (XLA's complex arithmetic on the CPU is several times slower than the same
    sums written in real pairs, and a matrix product than the same sum over a broadcast
    (..., O, W, 2n, N) array).
    """
    o = jnp.asarray(outputs)
    rho = modal.alpha[..., o, None, :] * jnp.swapaxes(modal.beta, -1, -2)[..., None, :, :]
    batch, (n_out, n_wheel, n_modes) = rho.shape[:-3], rho.shape[-3:]
    rho = rho.reshape(batch + (n_out * n_wheel, n_modes))                # (..., OW, 2n)
    lr = modal.poles.real[..., :, None]
    li = modal.poles.imag[..., :, None]
    dr, di = -lr, omega - li                                             # j omega - lambda
    den = dr * dr + di * di
    gr, gi = dr / den, -di / den                                         # (..., 2n, N)
    g = jnp.concatenate([jnp.concatenate([gr, gi], axis=-1),
                         jnp.concatenate([-gi, gr], axis=-1)], axis=-2)  # (..., 4n, 2N)
    p = jnp.concatenate([rho.real, rho.imag], axis=-1)                   # (..., OW, 4n)
    u = jnp.matmul(p, g, precision=jax.lax.Precision.HIGHEST)            # (..., OW, 2N)
    u = u.reshape(batch + (n_out, n_wheel, 2, omega.shape[-1]))
    ur = u[..., 0, :] + modal.d0[..., o, :, None]
    ui = u[..., 1, :] + omega * modal.d1[..., o, :, None]
    return ur, ui


def _track_sums(u, omega, tau, wheels):
    """h_T = sum_{w in T} u_w exp(-j omega tau_w) as (re, im), each (..., O, N).

    A track with one wheel keeps that wheel's phase (it matters between two tracks).
    """
    ur, ui = u
    hr = hi = 0.0
    for w in wheels:
        c, s = jnp.cos(omega * tau[..., w, None]), -jnp.sin(omega * tau[..., w, None])
        c, s = c[..., None, :], s[..., None, :]
        hr = hr + ur[..., w, :] * c - ui[..., w, :] * s
        hi = hi + ur[..., w, :] * s + ui[..., w, :] * c
    return hr, hi


@x64
def frequency_response(model: LinearModel, omega, speed=None):
    """H of every output to every wheel at s = j omega: complex (shape, O, W, N).

    With ``speed`` [m/s] the wheels' delays are included and the result is the response
    to the (single) track: complex (shape, O, N).
    """
    omega = omega if is_tracer(omega) else np.asarray(omega, dtype=np.float64)
    tau = None if speed is None else delays(model, speed)
    hr, hi = _response_parts(model.matrices(), omega, tau, len(model.output_names),
                             len(model.wheels))
    if is_tracer(hr):
        return hr + 1j * hi
    return np.asarray(hr) + 1j * np.asarray(hi)   # on the host: no eager JAX compiles


@functools.partial(jit, static_argnames=("n_outputs", "n_wheels"))
def _response_parts(m: Matrices, omega, tau, n_outputs: int, n_wheels: int):
    """(re, im) of :func:`frequency_response`: one compiled call (``tau`` None: per wheel)."""
    u = _modal_sums(modal_form(m), omega, tuple(range(n_outputs)))
    if tau is None:
        return u
    return _track_sums(u, omega, tau, tuple(range(n_wheels)))


def track_coherence(model: LinearModel, road, speed, omega, paired: bool = False):
    """gamma between the model's left and right tracks at each node [-] (numpy).

    1.0 for a one-track model; else the road's ``coherence`` (default "isotropic") at
    n = omega / (2 pi v) [cycle/m] and the model's track separation B (module docstring).
    ``speed`` a number or an array of columns (C...): gamma is shaped
    ``np.shape(B) + np.shape(speed) + omega.shape``; ``paired`` (B and the speeds, and a
    batch of roads, one per design, of one shape): ``np.shape(speed) + omega.shape``.
    A number coherence gives ``omega.shape``.  ``speed``, ``omega``, B concrete (the
    isotropic form is scipy's K_nu).
    """
    from ..roads.coherence import DEFAULT_COHERENCE, coherence_values

    if not track_groups(model)[1]:
        return 1.0
    v = np.asarray(speed, dtype=np.float64)
    n = np.asarray(omega, dtype=np.float64) / (2.0 * np.pi * v[..., None])
    spec = getattr(road, "coherence", DEFAULT_COHERENCE)
    sep = model.track_separation()
    if sep is not None:
        sep = np.asarray(sep, dtype=np.float64)
        sep = sep[..., None] if paired else sep.reshape(sep.shape + (1,) * n.ndim)
    return coherence_values(spec, road, n, sep)


@x64
def mean_squares(model: LinearModel, road, speed, omega, weights, outputs=None,
                 weight_squared=None, coherence=None):
    """E[y^2] of each output on the quadrature rule (omega, weights) [unit^2].

    E[y^2] = sum_i w_i G_zr(omega_i; v) |W(omega_i)|^2 (|h_L + gamma h_R|^2
    + (1 - gamma^2) |h_R|^2) (module docstring; the report's Eq. 26 for one track).
    Jitted: one compile per model structure, batch shape, rule size and outputs.

    Parameters
    ----------
    model : LinearModel
        The designs (batch shape ``model.shape``).
    road : road pytree
        ``psd(omega, speed)`` [m^2/(rad/s)].
    speed : float
        Speed v [m/s].
    omega, weights : array (N,)
        Quadrature nodes [rad/s] and weights [rad/s].
    outputs : sequence of str, optional
        Output names (default all), in the order returned.
    weight_squared : mapping of str to array (N,), optional
        |W(omega_i)|^2 per output name (ISO 2631-1 weightings); others unweighted.
    coherence : float, array (N,) or (batch..., N), or None
        gamma between the left and right tracks at the nodes (ignored by one-track
        models); None: the road's (:func:`track_coherence`).

    Returns
    -------
    dict of str to array
        Mean square per output, shaped ``model.shape``.
    """
    outputs = tuple(model.output_names if outputs is None else
                    (model.check_output(k) for k in outputs))
    if coherence is None:
        coherence = track_coherence(model, road, speed, omega)
    gamma = jnp.asarray(coherence, dtype=jnp.float64)
    gamma = gamma[..., None, None, :] if gamma.ndim else gamma        # (..., C=1, O, N)
    omega = jnp.asarray(omega, dtype=jnp.float64)
    q0 = road.psd(omega, jnp.asarray(speed, dtype=jnp.float64)) * jnp.asarray(weights)
    ws = dict(weight_squared or {})
    q = jnp.stack([q0 * ws[k] if k in ws else q0 for k in outputs])[None]   # (1, O, N)
    tau = delays(model, jnp.reshape(jnp.asarray(speed, dtype=jnp.float64), (1,)))
    values, _poles, _free = column_mean_squares(model, tau, omega, q, gamma, outputs, False,
                                                False)
    return {k: values[..., 0, i] for i, k in enumerate(outputs)}


def _power(u, omega, tau, groups, coherence):
    """|h_L + gamma h_R|^2 + (1 - gamma^2) |h_R|^2 of the wheel responses ``u`` (module
    docstring); one wheel alone: |u|^2 (its delay drops out)."""
    left, right = groups
    if len(left) == 1 and not right:      # one wheel: |exp(-j omega tau)| = 1 drops out
        ur, ui = u[0][..., 0, :], u[1][..., 0, :]
        return ur * ur + ui * ui
    lr, li = _track_sums(u, omega, tau, left)
    if not right:
        return lr * lr + li * li
    rr, ri = _track_sums(u, omega, tau, right)
    sr, si = lr + coherence * rr, li + coherence * ri
    return sr * sr + si * si + (1.0 - coherence ** 2) * (rr * rr + ri * ri)


@x64
def gain_squared(model: LinearModel, road, omega, speed: float, output: str):
    """G_y / G_zr of ``output`` at the nodes for one speed [unit^2/m^2] (numpy, batch + (N,)).

    |h_L + gamma h_R|^2 + (1 - gamma^2) |h_R|^2 with the road's coherence between the
    model's tracks (module docstring); a one-track model |h|^2.  One road (not a batch).
    """
    omega = jnp.asarray(omega, dtype=jnp.float64)
    o = model.output_names.index(model.check_output(output))
    u = _modal_sums(modal_form(model.matrices()), omega, (o,))
    gamma = jnp.asarray(track_coherence(model, road, speed, np.asarray(omega)))
    gamma = gamma[..., None, :] if gamma.ndim else gamma
    power = _power(u, omega, delays(model, speed), track_groups(model), gamma)
    return np.asarray(power)[..., 0, :]


def uses_transfer(model: LinearModel) -> bool:
    """Whether ``model``'s mean squares and poles come from its transfer polynomials
    (:mod:`suspopt.spectra.transfer`: n <= MAX_COORDINATES) rather than the residue form."""
    return model.coordinates <= transfer.MAX_COORDINATES


def _free_by_eig(m: Matrices):
    """Undamped natural frequencies [rad/s] from eigvalsh of L^-1 K L^-T, M = L L^T."""
    chol = jnp.linalg.cholesky(m.mass)
    k = jax.scipy.linalg.solve_triangular(chol, m.stiffness, lower=True)
    k = jax.scipy.linalg.solve_triangular(chol, jnp.swapaxes(k, -1, -2), lower=True)
    return jnp.sqrt(jnp.maximum(jnp.linalg.eigvalsh(k), 0.0))


@jit
def _eigen_poles(model):
    """(poles, free) [rad/s]: the eigenvalues of A and of L^-1 K L^-T (the residue path)."""
    m = model.matrices()
    return jnp.linalg.eigvals(state_matrix(m)), _free_by_eig(m)


@jit
def _transfer_parts(model):
    """(the transfer polynomials of every output, det(x I - M^-1 K)'s coefficients and its
    roots' starting points) of the designs: the first of the transfer path's calls (the
    column kernel takes the polynomials instead of computing them again)."""
    m = model.matrices()
    return (transfer.transfer_polynomials(m), transfer.undamped_polynomial(m),
            transfer.undamped_starts(m))


#: XLA's default options for the root finding, the package's fast compile for the rest
#: (:func:`_transfer_parts`): measured 2026-12-22 on 1024 seated quarter cars, the sextic's
#: Aberth loop ran in 2.8 ms with XLA's defaults against 4.7 ms with the classic emitters
#: for 0.7 s more CPU to compile; the transfer polynomials gain less and compile 1 s
#: longer (all of it with XLA's defaults doubled the first so.mean_square of a batch, 3.9
#: -> 7.9 s of CPU).
@functools.partial(jit, fast_compile=False)
def _transfer_roots(p, undamped, starts):
    """(poles (..., 2n), free (..., n)) [rad/s] of each design and whether each factorisation
    is trusted (ok of the poles, ok of free; bool (...,) each): the roots of p(s)
    (ascending ``p``) and of det(x I - M^-1 K) (``undamped``, from ``starts``)
    (:func:`~suspopt.spectra.poles.polynomial_roots`; the poles from
    :func:`~suspopt.spectra.poles.pole_starts` of the undamped natural frequencies)."""
    x, ok_x = polynomial_roots(undamped, starts)
    free = jnp.sort(jnp.sqrt(jnp.maximum(x.real, 0.0)), axis=-1)
    lam, ok = polynomial_roots(p, pole_starts(free))
    return lam, free, ok, ok_x


def _exact_poles(model):
    """(poles, free, transfer polynomials or None) of the designs (jax arrays): the roots of
    the transfer path, or the eigenvalues of A and of L^-1 K L^-T (:func:`_eigen_poles`)
    for the residue path and, in the transfer path, for the designs whose factorisation
    is not trusted.  That test reads ``ok`` on the host (it waits for the roots) and the
    eigenvalues are computed only then: inside the kernel (``lax.cond``), their branch
    was compiled every time and took 1.8 s of the root finding's 4.5 s of CPU to compile
    (measured 2026-12-22)."""
    if not uses_transfer(model):
        return _eigen_poles(model) + (None,)
    tf, undamped, starts = _transfer_parts(model)
    return _trusted(model, *_transfer_roots(tf.p, undamped, starts)) + (tf,)


def _trusted(model, lam, free, ok, ok_x):
    """(poles, free) of :func:`_transfer_roots`' roots, with the eigenvalues
    (:func:`_eigen_poles`) where a factorisation is not trusted (read on the host)."""
    ok, ok_x = np.asarray(ok), np.asarray(ok_x)
    if ok.all() and ok_x.all():
        return lam, free
    lam_e, free_e = _eigen_poles(model)
    return jnp.where(ok[..., None], lam, lam_e), jnp.where(ok_x[..., None], free, free_e)


_exact_poles._cache_size = lambda: (_transfer_parts._cache_size()
                                    + _transfer_roots._cache_size() + _eigen_poles._cache_size())


@x64
def exact_poles(model: LinearModel, transfer_polynomials: bool = False):
    """(poles (shape, 2n) complex, undamped natural frequencies (shape, n)) [rad/s] of every
    design, numpy: the exact poles the rule and its checks are sized by (the roots of the
    characteristic polynomial, :func:`_transfer_roots`, or the eigenvalues of the state
    matrix, :func:`_eigen_poles`).
    With ``transfer_polynomials`` also the designs' :class:`~suspopt.spectra.transfer.
    Transfer` (jax arrays, for :func:`column_mean_squares`' ``tf``), or None where the
    model takes the residue form."""
    lam, free, tf = _exact_poles(model)
    lam, free = np.asarray(lam), np.asarray(free)
    return (lam, free, tf) if transfer_polynomials else (lam, free)


#: compiled variants of the exact poles (tests: the column kernel's checks reuse them)
exact_poles._cache_size = _exact_poles._cache_size


def _wheel_sums(model, omega, idx, tf=None):
    """(u, inv, tf): the response of the outputs at indices ``idx`` (an int array, traced:
    one compile for any outputs of one count) to each wheel on the nodes, (re, im) each
    (..., O, W, N), and the factor (..., 1, N) its power is multiplied by: the transfer
    numerators Y and 1 / |p|^2 (n <= MAX_COORDINATES; from ``tf``, the polynomials of
    every output, where given), else the modal sums and 1."""
    if not uses_transfer(model):
        return _modal_sums(modal_form(model.matrices()), omega, idx), 1.0, None
    if tf is None:
        m = model.matrices()
        rows = {k: jnp.take(getattr(m, k), idx, axis=-2) for k in ("c_d", "c_v", "c_a",
                                                                   "d_d", "d_v")}
        tf = transfer.transfer_polynomials(dataclasses.replace(m, **rows), None)
    else:
        tf = dataclasses.replace(tf, y=jnp.take(tf.y, idx, axis=-3))
    u, inv = transfer.numerator_sums(tf, omega, None)
    return u, inv, tf


def column_mean_squares(model, tau, omega, q, coherence, outputs, paired, checks=True,
                        tf=None):
    """Mean squares of ``outputs`` for the designs against columns (road, speed, weighting).

    E[b, c, o] = sum_i power_o(omega_i; tau_c)[b] q[c, o, i], with ``q`` the road's PSD
    times the rule's weights and the output's |W|^2 and ``tau`` (C, W) the wheels'
    delays of each column (:func:`delays`; or (batch, C, W) per design).  The power of
    H = Y / p is that of the
    transfer numerators Y times 1 / |p|^2 (:mod:`suspopt.spectra.transfer`, Horner per
    node) for models of up to :data:`~suspopt.spectra.transfer.MAX_COORDINATES`
    coordinates, else of the modal sums (module docstring).  ``paired``: the columns are
    the designs (``tau`` batch + (W,), ``q`` batch + (O, N)) and the result is batch +
    (O,); otherwise it is batch + (C, O) (a one-wheel model: one product of the power
    and ``q``, whatever the number of columns).  With ``checks`` also returns the exact
    poles (batch, 2n) [rad/s] and undamped natural frequencies (batch, n) [rad/s] of the
    designs (:func:`exact_poles`; the resolution checks:
    :func:`suspopt.spectra.resolution.pole_flags`), else None for both.  ``coherence``
    gamma between the tracks, broadcasting with the power (..., [C,] O, N): a number or
    e.g. (..., C, 1, N) (:func:`track_coherence` with axes added).  A kernel (call inside
    ``@x64``): the output names become index arrays of the one jitted
    :func:`_column_kernel`, compiled per model structure, shapes and number of outputs
    (not per choice of outputs); the checks are the separately jitted
    :func:`exact_poles` kernel, compiled per model structure and batch shape only (one
    compile for every rule, column set and outputs, and for :func:`exact_poles`' own
    calls).  The transfer path's checks run first and hand the kernel the transfer
    polynomials of every output (the kernel does not compute them again: 2.2 -> 1.3 ms
    for 1024 seated quarter cars on 512 nodes, measured 2026-12-22); ``tf``: those
    polynomials where the caller has them (:func:`exact_poles`), the same designs.
    """
    names = model.output_names
    unique = tuple(dict.fromkeys(outputs))         # an output weighted twice: one response
    idx = np.asarray([names.index(k) for k in unique], dtype=np.int32)
    pick = None if unique == tuple(outputs) else \
        np.asarray([unique.index(k) for k in outputs], dtype=np.int32)
    if not checks:
        return _column_kernel(model, tau, omega, q, coherence, idx, pick, paired, tf), \
            None, None
    if not uses_transfer(model):
        out = _column_kernel(model, tau, omega, q, coherence, idx, pick, paired, None)
        return (out,) + _eigen_poles(model)
    tf, undamped, starts = _transfer_parts(model)
    roots = _transfer_roots(tf.p, undamped, starts)
    out = _column_kernel(model, tau, omega, q, coherence, idx, pick, paired, tf)  # queued
    return (out,) + _trusted(model, *roots)


@functools.partial(jit, static_argnames=("paired",))
def _column_kernel(model, tau, omega, q, coherence, idx, pick, paired, tf=None):
    """:func:`column_mean_squares` with the outputs as indices ``idx`` (unique, into the
    model's outputs) and ``pick`` (into ``idx``, one per requested output; None: ``idx``
    itself), both traced; ``tf`` the transfer polynomials of every output or None."""
    u, inv, tf = _wheel_sums(model, omega, idx, tf)
    groups = track_groups(model)
    one = len(groups[0]) == 1 and not groups[1]

    def per_output(power):                          # (..., O_unique, N) -> (..., O, N)
        return power if pick is None else jnp.take(power, pick, axis=-2)

    if paired:
        power = per_output(_power(u, omega, tau, groups, coherence) * inv)  # (..., O, N)
        out = jnp.sum(power * q, axis=-1)
    elif one and q.shape[0] == 1:                   # one column: a fused multiply-sum
        power = per_output(_power(u, omega, tau, groups, coherence) * inv)  # (..., O, N)
        out = jnp.sum(power * q[0], axis=-1)[..., None, :]
    elif one:
        power = per_output(_power(u, omega, tau, groups, coherence) * inv)  # (..., O, N)
        out = jnp.einsum("...on,con->...co", power, q)
    else:
        u = tuple(x[..., None, :, :, :] for x in u)                        # (..., 1, O, W, N)
        inv = inv[..., None, :, :] if tf is not None else inv
        power = per_output(_power(u, omega, tau, groups, coherence) * inv)  # (..., C, O, N)
        out = jnp.sum(power * q, axis=-1)
    return out


#: compiled variants of the kernel (tests: a padded batch reuses the compile)
column_mean_squares._cache_size = _column_kernel._cache_size


@x64
def poles(model: LinearModel) -> np.ndarray:
    """The exact poles lambda of every design [rad/s]: complex (shape, 2n) (:func:`exact_poles`:
    the roots of the characteristic polynomial, or the eigenvalues of the state matrix)."""
    return exact_poles(model)[0]


@x64
def state_space(model: LinearModel, outputs=None):
    """(A, B, C, D) of the first design, input the road under each wheel (numpy arrays).

    The state is (q, p) with p = q' - M^-1 C_r z_r, which removes the road velocity from
    the input (Franklin, Powell & Emami-Naeini, *Feedback Control of Dynamic Systems*,
    "state-space realisation of a transfer function with input derivatives")::

        A = [[0, I], [-M^-1 K, -M^-1 C]],   B = [[M^-1 C_r], [M^-1 (K_r - C M^-1 C_r)]]
        y = C_d q + C_v q' + C_a q'' + D_d z_r + D_v z_r'

    with q' = p + M^-1 C_r z_r and q'' = -M^-1 K q - M^-1 C p + M^-1 (K_r - C M^-1 C_r) z_r
    + M^-1 C_r z_r'.  An output whose z_r' term D_1 = D_v + C_a M^-1 C_r is not zero grows
    like omega at high frequency (not proper) and has no state-space form: refused.

    Returns
    -------
    A (2n, 2n), B (2n, W), C (O, 2n), D (O, W) : numpy float64 arrays
    """
    from ..errors import SuspoptError

    names = model.output_names
    outputs = tuple(names if outputs is None else outputs)
    batch = len(model.shape)
    m = jax.tree_util.tree_map(
        lambda x: np.asarray(x).reshape((-1,) + x.shape[batch:])[0], model.matrices())
    m_inv = np.linalg.inv(m.mass)
    n = m.mass.shape[0]
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-m_inv @ m.stiffness, -m_inv @ m.damping]])
    b_q = m_inv @ m.road_damping
    b_p = m_inv @ (m.road_stiffness - m.damping @ m_inv @ m.road_damping)
    b = np.vstack([b_q, b_p])
    rows_c, rows_d = [], []
    for name in outputs:
        o = names.index(name)
        cd, cv, ca, dd, dv = m.c_d[o], m.c_v[o], m.c_a[o], m.d_d[o], m.d_v[o]
        d1 = dv + ca @ b_q
        if np.any(np.abs(d1) > 1e-12 * max(np.abs(dd).max(), 1.0)):
            raise SuspoptError(f"output {name!r} responds to the road's velocity directly "
                               f"(D_1 = {d1.tolist()}): it grows like omega and has no proper "
                               "state-space form")
        c_q = cd - ca @ m_inv @ m.stiffness
        c_p = cv - ca @ m_inv @ m.damping
        rows_c.append(np.concatenate([c_q, c_p]))
        rows_d.append(dd + cv @ b_q + ca @ b_p)
    return a, b, np.array(rows_c), np.array(rows_d)
