"""Transfer polynomials of any linear model: H(s) = Y(s) / p(s), evaluated by Horner per node.

For M q'' + C q' + K q = K_r z_r + C_r z_r' (:mod:`suspopt.models.linear`) with the
state x = (q, q'), x' = A x + B_f f, A = [[0, I], [-M^-1 K, -M^-1 C]], B_f = [0; M^-1]
(:func:`suspopt.spectra.modal.state_matrix`), the resolvent is a ratio of polynomials,
(sI - A)^-1 = adj(sI - A) / p(s), p(s) = det(sI - A) (monic, degree N = 2n).  The
Faddeev-LeVerrier recursion gives p and the adjugate's matrix coefficients together
(Gantmacher, *The Theory of Matrices*, vol. 1, 1959, ch. IV sec. 4; Householder, *The
Theory of Matrices in Numerical Analysis*, 1964, sec. 6.3)::

    B_0 = I,   c_k = -tr(A B_(k-1)) / k,   B_k = A B_(k-1) + c_k I   (k = 1 .. N)
    p(s) = sum_k c_k s^(N-k),   adj(sI - A) = sum_(k<N) B_k s^(N-1-k)   (B_N = 0)

run on the scaled matrix A / sigma (sigma [rad/s] the rms undamped frequency
sqrt(tr(M^-1 K) / n) plus the mean damping rate tr(M^-1 C) / n, so that the scaled
poles are of order one; the coefficients are scaled back by sigma^k exactly as the
variable).  With G(s) = [I 0] adj(sI - A) B_f (the receptance times p) each output
y = (C_d + s C_v + s^2 C_a) q + (D_d + s D_v) z_r to the road under each wheel,
q = Z(s)^-1 (K_r + s C_r) z_r, is::

    H(s) = Y(s) / p(s),   Y(s) = (C_d + s C_v + s^2 C_a) G(s) (K_r + s C_r)
                                 + (D_d + s D_v) p(s)              (degree <= N + 1)

(the s^(N+2) term is C_a B_0[:n, n:] M^-1 C_r = 0 exactly: B_0 = I).  At s = j omega,
with x = omega^2, a real polynomial P(s) = sum_k a_k s^k is E(x) + j omega O(x),
E = sum_m (-1)^m a_2m x^m and O = sum_m (-1)^m a_(2m+1) x^m: Horner in x, real arithmetic,
and |H|^2 = (E_Y^2 + x O_Y^2) / (E_p^2 + x O_p^2) has no cancellation beyond that in E and
O themselves (a sum of squares).  Per node and design: about 2N multiply-adds and one
division for p, 2N for each output and wheel; per design 2N products of 2N x 2N matrices:
no eigen-decomposition and no matrix inverted per frequency.

Accuracy: Faddeev-LeVerrier loses digits as N grows (the traces of powers of A; Wilkinson,
*The Algebraic Eigenvalue Problem*, 1965, ch. 6 sec. 70); it is used for models up to
:data:`MAX_COORDINATES` coordinates, where its error against a per-frequency solve was
measured (tests/test_transfer.py); larger models use the residue form of
:mod:`suspopt.spectra.modal`.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from .._jax import jax, jnp, register_pytree
from ..models.linear import Matrices

__all__ = ["Transfer", "transfer_polynomials", "numerator_sums", "MAX_COORDINATES",
           "cayley_hamilton_residual", "undamped_polynomial", "undamped_starts",
           "faddeev_leverrier", "spd_solve"]

#: Largest number n of coordinates computed from the transfer polynomials (2n poles); the
#: modal form above it.  Measured against a per-frequency solve (max |H - H_solve| over
#: the peak |H|, 0.1-50 Hz): n = 3 (the seated quarter car over its field box) 1e-12 and
#: its mean squares 2e-12 relative; n = 5 (the contract half car with its seat) 4e-9.
MAX_COORDINATES = 3


@dataclasses.dataclass(frozen=True)
class Transfer:
    """H = Y / p of a batch of designs: ``p`` (..., N + 1) and ``y`` (..., O, W, N + 2)
    ascending coefficients in s [SI: p in (rad/s)^N, y in output unit / m (rad/s)^N];
    ``residual`` (...,) the scaled Cayley-Hamilton residual max |B_N| [-] (rounding)."""

    p: Any
    y: Any
    residual: Any


register_pytree(Transfer, ("p", "y", "residual"))


def _mm(a, b):
    """Products of (..., i, k) and (..., k, j) design by design, as elementwise multiply-adds
    (XLA fuses them; its batched dot of tiny matrices is several times slower on the CPU)."""
    acc = a[..., :, 0, None] * b[..., None, 0, :]
    for k in range(1, a.shape[-1]):
        acc = acc + a[..., :, k, None] * b[..., None, k, :]
    return acc


def _trace(a):
    return jnp.trace(a, axis1=-2, axis2=-1)


def spd_solve(a, b):
    """a^-1 b for symmetric positive definite a (..., n, n), b (..., n, r), design by design.

    Gaussian elimination without pivoting, unrolled (n small), which is backward stable
    for symmetric positive definite matrices (Higham, *Accuracy and Stability of
    Numerical Algorithms*, 2nd ed., 2002, sec. 10.1: the growth factor is 1).
    """
    n = a.shape[-1]
    rows = [a[..., i, :] for i in range(n)]
    rhs = [b[..., i, :] for i in range(n)]
    for k in range(n):
        for i in range(k + 1, n):
            f = (rows[i][..., k] / rows[k][..., k])[..., None]
            rows[i] = rows[i] - f * rows[k]
            rhs[i] = rhs[i] - f * rhs[k]
    out = [None] * n
    for i in range(n - 1, -1, -1):
        acc = rhs[i]
        for j in range(i + 1, n):
            acc = acc - rows[i][..., j, None] * out[j]
        out[i] = acc / rows[i][..., i, None]
    return jnp.stack(out, axis=-2)


def faddeev_leverrier(a):
    """(c_0 .. c_N, [B_0 .. B_(N-1)], max |B_N|) of a (..., N, N): det(tI - a) =
    sum_k c_k t^(N-k) and adj(tI - a) = sum_k B_k t^(N-1-k) (module docstring; B_N = 0 in
    exact arithmetic)."""
    big = a.shape[-1]
    eye = jnp.eye(big)
    b = jnp.broadcast_to(eye, a.shape)
    coeffs, blocks = [jnp.ones(a.shape[:-2])], [b]
    for k in range(1, big + 1):
        ab = _mm(a, b)
        c_k = -_trace(ab) / k
        b = ab + c_k[..., None, None] * eye
        coeffs.append(c_k)
        if k < big:
            blocks.append(b)
    return coeffs, blocks, jnp.max(jnp.abs(b), axis=(-2, -1))


def _second_order(m: Matrices):
    """M^-1 K, M^-1 C, M^-1 K_r, M^-1 C_r of each design and sigma [rad/s] (...,)."""
    n, w = m.mass.shape[-1], m.road_stiffness.shape[-1]
    stacked = jnp.concatenate([m.stiffness, m.damping, m.road_stiffness, m.road_damping],
                              axis=-1)
    sol = spd_solve(m.mass, stacked)
    mk, mc = sol[..., :n], sol[..., n:2 * n]
    mkr, mcr = sol[..., 2 * n:2 * n + w], sol[..., 2 * n + w:]
    sigma = jnp.sqrt(jnp.abs(_trace(mk) / n)) + jnp.abs(_trace(mc) / n)
    return mk, mc, mkr, mcr, jnp.where(sigma > 0, sigma, 1.0)


def transfer_polynomials(m: Matrices, outputs=None) -> Transfer:
    """p(s) and Y(s) of every design and of ``outputs`` (indices; default all) (module
    docstring; pure jax, batched)."""
    n = m.mass.shape[-1]
    big = 2 * n
    mk, mc, mkr, mcr, sigma = _second_order(m)
    s_ = sigma[..., None, None]
    eye = jnp.broadcast_to(jnp.eye(n), mk.shape)
    a = jnp.concatenate([jnp.concatenate([jnp.zeros_like(mk), eye / s_], axis=-1),
                         jnp.concatenate([-mk / s_, -mc / s_], axis=-1)], axis=-2)
    coeffs, blocks, residual = faddeev_leverrier(a)
    powers = [sigma ** k for k in range(big + 2)]
    # back to s: p_j = c_(N-j) sigma^(N-j); G_j = B_(N-1-j)[:n, n:] M^-1 sigma^(N-1-j), so
    # Q_j = G_j K_r + G_(j-1) C_r with the solved M^-1 K_r, M^-1 C_r
    p = [coeffs[big - j] * powers[big - j] for j in range(big + 1)]
    top = [blk[..., :n, n:] for blk in blocks]
    q = []
    for j in range(big + 1):
        term = 0.0
        if j < big:
            term = term + _mm(top[big - 1 - j], mkr) * powers[big - 1 - j][..., None, None]
        if j >= 1:
            term = term + _mm(top[big - j], mcr) * powers[big - j][..., None, None]
        q.append(term)
    rows = (m.c_d, m.c_v, m.c_a, m.d_d, m.d_v)
    if outputs is not None:
        idx = np.asarray(outputs, dtype=int)
        rows = tuple(r[..., idx, :] for r in rows)
    cd, cv, ca, dd, dv = rows
    y = []
    for j in range(big + 2):
        term = dd * p[j][..., None, None] if j <= big else 0.0
        if j >= 1:
            term = term + dv * p[j - 1][..., None, None]
        if j <= big:
            term = term + _mm(cd, q[j])
        if j >= 1:
            term = term + _mm(cv, q[j - 1])
        if j >= 2:
            term = term + _mm(ca, q[j - 2])
        y.append(term)
    return Transfer(jnp.stack(p, axis=-1), jnp.stack(y, axis=-1), residual)


def undamped_polynomial(m: Matrices):
    """Ascending coefficients (..., n + 1) of det(x I - M^-1 K) in x = omega^2 [(rad/s)^2k]:
    its roots are the squared undamped natural frequencies (Faddeev-LeVerrier on
    M^-1 K / sigma^2, scaled back)."""
    n = m.mass.shape[-1]
    mk, _mc, _kr, _cr, sigma = _second_order(m)
    s2 = sigma * sigma
    coeffs, _blocks, _res = faddeev_leverrier(mk / s2[..., None, None])
    return jnp.stack([coeffs[n - j] * s2 ** (n - j) for j in range(n + 1)], axis=-1)


def undamped_starts(m: Matrices):
    """Starting points (..., n) [(rad/s)^2, complex] of the roots x = omega^2 of
    :func:`undamped_polynomial` for :func:`~suspopt.spectra.poles.polynomial_roots`: the
    diagonal of M^-1 K (each coordinate's uncoupled omega^2, the roots where the
    coordinates do not couple), its magnitude at least 1e-3 of the largest, made distinct
    (times 1 + 0.01 k) and off the real axis (angle 0.05 (k + 1) rad).  Measured
    2026-12-22 (1024 seated quarter cars): every root converged in 3 sweeps instead of 9
    from the unit circle over damping 800-8000 N s/m, in 7 instead of 15 over a random box
    of all its fields."""
    n = m.mass.shape[-1]
    d = jnp.abs(jnp.diagonal(_second_order(m)[0], axis1=-2, axis2=-1))
    d = jnp.maximum(d, 1e-3 * jnp.max(d, axis=-1, keepdims=True))
    k = np.arange(n)
    return jnp.where(d > 0, d, 1.0) * (1.0 + 0.01 * k) * np.exp(0.05j * (k + 1))


def _even_odd(coeffs):
    """(E, O) coefficient lists in x of P(j omega) = E(x) + j omega O(x) (module docstring)."""
    k = coeffs.shape[-1]
    even = [coeffs[..., 2 * i] * (-1.0) ** i for i in range((k + 1) // 2)]
    odd = [coeffs[..., 2 * i + 1] * (-1.0) ** i for i in range(k // 2)]
    return even, odd


def _horner(coeffs, x):
    """sum_m coeffs[m] x^m by Horner (coefficients (...,) broadcasting against x (N,))."""
    acc = coeffs[-1][..., None] + 0.0 * x
    for c in coeffs[-2::-1]:
        acc = acc * x + c[..., None]
    return acc


def numerator_sums(tf: Transfer, omega, outputs):
    """(Y(j omega) as (re, im), each (..., O, W, N); 1 / |p(j omega)|^2 (..., 1, N)).

    The outputs ``outputs`` (indices) of every wheel, for :func:`suspopt.spectra.modal.
    column_mean_squares`: the power of H = Y / p is the power of Y times 1 / |p|^2.
    """
    x = omega * omega
    y = tf.y if outputs is None else tf.y[..., np.asarray(outputs, dtype=int), :, :]
    # the coefficients are per design: computed once, not inside the loop over the nodes
    # (XLA would otherwise fuse their arithmetic into it and repeat it per node)
    p, y = jax.lax.optimization_barrier((tf.p, y))
    ep, op = _even_odd(p)
    e, o = _horner(ep, x), _horner(op, x)
    inv = 1.0 / (e * e + x * (o * o))
    ey, oy = _even_odd(y)
    return (_horner(ey, x), omega * _horner(oy, x)), inv[..., None, :]


def cayley_hamilton_residual(tf: Transfer):
    """max |B_N| of the scaled recursion of each design [-]: 0 in exact arithmetic."""
    return tf.residual
