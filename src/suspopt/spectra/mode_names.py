"""Modes named by their shapes: any LinearModel that states its mode directions.

A model may state ``mode_directions()``: name -> a direction d_i in its coordinates q
(e.g. the full car's heave, pitch, roll, each axle's bounce and tramp, the seat).  Each
eigenvector phi of the state matrix (its displacement part) gets the mass-weighted share of
each direction,

    s_i = |d_i^T M phi|^2 / ((d_i^T M d_i) (phi^H M phi))            [-],

the part of the mode's kinetic energy in that direction (they sum to 1 when the directions
are M-orthogonal and span q; Meirovitch, *Fundamentals of Vibrations*, 2001, sec. 7.5, the
modal expansion in a mass-orthogonal basis), and the modes are named by an assignment
maximising the shares, one mode per direction (scipy's linear_sum_assignment, the
Hungarian method; Kuhn 1955), as the half car's by its coordinates
(:mod:`suspopt.models.half_car_modes`).  A complex pair lambda gives omega_n = |lambda|,
zeta = -Re lambda / |lambda|, omega_d = |Im lambda|; a direction left to two real poles
l_1, l_2 (overdamped) omega_n = sqrt(l_1 l_2), zeta = -(l_1 + l_2) / (2 omega_n), omega_d
= 0.  Not a per-frequency path: one eigen-decomposition per design (numpy).
"""

from __future__ import annotations

import numpy as np

from ..models.mode_assignment import assign_modes

__all__ = ["named_modes"]


def _shares(phi, mass, dirs):
    """(modes, directions) shares of eigenvector columns ``phi`` (n, modes)."""
    md = mass @ dirs                                   # (n, D)
    proj = np.abs(md.T @ phi) ** 2                     # (D, modes)
    norm_d = np.einsum("nd,nd->d", dirs, md)
    norm_p = np.real(np.einsum("nm,nm->m", np.conj(phi), mass @ phi))
    return (proj / np.maximum(norm_d[:, None] * norm_p[None, :], 1e-300)).T


def _one(mass, damping, stiffness, dirs):
    """(D, 4): natural, damped [rad/s], damping ratio, share per direction."""
    n = mass.shape[0]
    a = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(mass, stiffness), -np.linalg.solve(mass, damping)]])
    lam, vec = np.linalg.eig(a)
    shares = _shares(vec[:n], mass, dirs)
    return assign_modes(lam, shares, dirs.shape[1])


def named_modes(model, directions: dict) -> dict:
    """name -> ``{"natural_hz", "damped_hz", "damping_ratio", "share"}`` (module notes).

    ``directions``: name -> vector in the model's coordinates (one per mode).  Floats, or
    arrays of ``model.shape``.
    """
    m = model.matrices()
    mass, damp, stiff = (np.asarray(x, dtype=np.float64)
                         for x in (m.mass, m.damping, m.stiffness))
    shape = model.shape
    n = mass.shape[-1]
    names = list(directions)
    dirs = np.stack([np.broadcast_to(np.asarray(directions[k], dtype=np.float64), (n,))
                     for k in names], axis=1)
    table = np.zeros(shape + (len(names), 4))
    mass, damp, stiff = (np.broadcast_to(x, shape + (n, n)) for x in (mass, damp, stiff))
    for idx in np.ndindex(*shape):
        table[idx] = _one(mass[idx], damp[idx], stiff[idx], dirs)
    out = {}
    for j, name in enumerate(names):
        vals = (table[..., j, 0] / (2 * np.pi), table[..., j, 1] / (2 * np.pi),
                table[..., j, 2], table[..., j, 3])
        if shape == ():
            vals = tuple(float(v) for v in vals)
        out[name] = dict(zip(("natural_hz", "damped_hz", "damping_ratio", "share"), vals,
                             strict=True))
    return out
