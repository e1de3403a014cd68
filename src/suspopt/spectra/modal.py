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
gamma in [0, 1] (DESIGN.md, "Two tracks").  Writing the right track as
gamma * left + sqrt(1 - gamma^2) * (an independent profile), the output PSD is a sum of
squares that can never be negative::

    G_y = G_zr(omega; v) (|h_L + gamma h_R|^2 + (1 - gamma^2) |h_R|^2),
    h_T = sum_{w on track T} H_w(j omega) exp(-j omega tau_w)

(one-track models: G_y = G_zr |h|^2, the report's Eq. 25 with the delays).

Accuracy: the residue form is exact in exact arithmetic; in floating point its error
grows with the condition of V, i.e. near a *defective* A (two modes merging, e.g. a
mode at exactly critical damping).  :func:`modal_form` returns that condition number
so a caller can detect such designs.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from .._jax import jax, jnp, x64
from ..models.linear import LinearModel, Matrices

__all__ = ["Modal", "modal_form", "delays", "track_groups", "frequency_response",
           "mean_squares", "poles"]


@dataclasses.dataclass(frozen=True)
class Modal:
    """The residue form of a batch of designs (arrays with the batch shape in front).

    ``poles`` (..., 2n) [rad/s, complex]; ``alpha`` (..., O, 2n); ``beta`` (..., 2n, W);
    ``d0``, ``d1`` (..., O, W) the feed-through; ``condition`` (...,) cond(V) [-].
    """

    poles: Any
    alpha: Any
    beta: Any
    d0: Any
    d1: Any
    condition: Any


jax.tree_util.register_pytree_node(
    Modal, lambda m: (tuple(getattr(m, f.name) for f in dataclasses.fields(m)), None),
    lambda _a, c: Modal(*c))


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
    lam, v = jnp.linalg.eig(a)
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
    cond = jnp.linalg.cond(v)
    return Modal(lam, alpha, beta, d0, d1, cond)


def delays(model: LinearModel, speed):
    """Delay tau_w = (x_front - x_w) / v of each wheel [s], shaped speed.shape + (W,)."""
    x = np.array([w.position for w in model.wheels])
    lag = (x.max() - x)
    return jnp.asarray(lag) / jnp.asarray(speed, dtype=jnp.float64)[..., None]


def track_groups(model: LinearModel) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """Wheel indices on the (left or single, right) track; the right group empty on one track."""
    left = tuple(i for i, w in enumerate(model.wheels) if w.track in (None, "left"))
    right = tuple(i for i, w in enumerate(model.wheels) if w.track == "right")
    return left, right


def _track_sums(modal: Modal, omega, tau, wheels):
    """h_T(j omega) = sum_{w in T} H_w exp(-j omega tau_w): (..., O, N) for the wheels T."""
    idx = jnp.asarray(wheels)
    s = 1j * omega                                                   # (N,)
    phase = jnp.exp(-1j * omega[..., None] * tau[..., None, idx])     # (..., N, |T|)
    beta_t = jnp.einsum("...kw,...nw->...kn", modal.beta[..., idx], phase)
    g = 1.0 / (s - modal.poles[..., :, None])                         # (..., 2n, N)
    h = jnp.einsum("...ok,...kn->...on", modal.alpha, beta_t * g)
    d = jnp.einsum("...ow,...nw->...on", modal.d0[..., idx].astype(phase.dtype), phase)
    d = d + s * jnp.einsum("...ow,...nw->...on", modal.d1[..., idx].astype(phase.dtype), phase)
    return h + d


@x64
def frequency_response(model: LinearModel, omega, speed=None):
    """H of every output to every wheel at s = j omega: complex (shape, O, W, N).

    With ``speed`` [m/s] the wheels' delays are included and the result is the response
    to the (single) track: complex (shape, O, N).
    """
    modal = modal_form(model.matrices())
    omega = jnp.asarray(omega, dtype=jnp.float64)
    if speed is None:
        s = 1j * omega
        g = 1.0 / (s - modal.poles[..., :, None])
        h = jnp.einsum("...ok,...kw,...kn->...own", modal.alpha, modal.beta, g)
        return h + modal.d0[..., None] + s * modal.d1[..., None]
    tau = delays(model, speed)
    return _track_sums(modal, omega, tau, tuple(range(len(model.wheels))))


@x64
def mean_squares(model: LinearModel, road, speed, omega, weights, outputs=None,
                 weight_squared=None, coherence=1.0):
    """E[y^2] of each output on the quadrature rule (omega, weights) [unit^2].

    E[y^2] = sum_i w_i G_zr(omega_i; v) |W(omega_i)|^2 (|h_L + gamma h_R|^2
    + (1 - gamma^2) |h_R|^2) (module docstring; the report's Eq. 26 for one track).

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
    coherence : float or array (N,)
        gamma between the left and right tracks (ignored by one-track models).

    Returns
    -------
    dict of str to array
        Mean square per output, shaped ``model.shape``.
    """
    names = model.output_names
    outputs = tuple(names if outputs is None else outputs)
    modal = modal_form(model.matrices())
    omega = jnp.asarray(omega, dtype=jnp.float64)
    tau = delays(model, speed)
    left, right = track_groups(model)
    h_l = _track_sums(modal, omega, tau, left)
    power = jnp.abs(h_l) ** 2
    if right:
        gamma = jnp.asarray(coherence, dtype=jnp.float64)
        h_r = _track_sums(modal, omega, tau, right)
        power = jnp.abs(h_l + gamma * h_r) ** 2 + (1.0 - gamma ** 2) * jnp.abs(h_r) ** 2
    q = road.psd(omega, speed) * jnp.asarray(weights, dtype=jnp.float64)
    out = {}
    for name in outputs:
        o = names.index(name)
        qo = q if not weight_squared or name not in weight_squared else q * weight_squared[name]
        out[name] = jnp.sum(power[..., o, :] * qo, axis=-1)
    return out


@x64
def poles(model: LinearModel) -> np.ndarray:
    """The exact poles lambda of every design [rad/s]: complex (shape, 2n), by eigenvalue."""
    a, _m_inv = _state_matrix(model.matrices())
    return np.asarray(jnp.linalg.eigvals(a))
