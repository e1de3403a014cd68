"""Exact simulation of any LinearModel over a sampled road (first-order hold on each wheel).

The state space of :func:`suspopt.spectra.modal.state_space` (state
x = (q, q' - M^-1 C_r z_r), input the road under each wheel), x' = A x + B z_r,
y = C x + D z_r, is discretised exactly for a road that is piecewise linear in time
under every wheel (:mod:`suspopt.models.quarter_car_timedomain`, the quarter car's method):
with the augmented state [x, z_r, s] and generator
G = [[A, B, 0], [0, 0, I], [0, 0, 0]] (s the wheels' road slopes on the step),
expm(G dt) (``scipy.linalg.expm``; Van Loan, "Computing integrals involving the
matrix exponential", IEEE TAC 23, 1978) gives::

    x_{k+1} = F x_k + G_0 z_k + G_1 s_k,    s_k = (z_{k+1} - z_k) / dt

iterated by ``jax.lax.scan``.  A wheel at distance l_w behind the foremost meets the
road l_w / v later: its samples are the profile at x_k - l_w, linearly interpolated
between the given samples (exact when l_w is a multiple of the step; otherwise the
hold is on the interpolated samples).  The record starts when every wheel is on the
profile, at rest in static equilibrium (K q = K_r z_r, q' = 0).  A two-track model
takes a road of two rows, left and right (its wheels on their tracks); one row drives both
tracks (identical tracks, coherence 1).
"""

from __future__ import annotations

import functools

import numpy as np

from .._jax import jax, jit, jnp, scan_in_chunks, x64
from ..budget import check_memory
from ..errors import SuspoptError, check_positive
from ..models.linear import LinearModel
from ..spectra.engine import check_outputs, max_lag
from ..spectra.modal import state_space
from .records import check_track, simulation_bytes

__all__ = ["simulate_linear", "discretise_linear"]


def discretise_linear(a, b, dt: float):
    """(F, G_0, G_1) of x' = A x + B z_r for a first-order hold of step ``dt`` [s]."""
    from scipy.linalg import expm

    n, w = b.shape
    gen = np.zeros((n + 2 * w, n + 2 * w))
    gen[:n, :n], gen[:n, n:n + w] = a, b
    gen[n:n + w, n + w:] = np.eye(w)
    e = expm(gen * float(dt))
    return e[:n, :n], e[:n, n:n + w], e[:n, n + w:]


@functools.partial(jit, static_argnames="unroll")
def _scan(f, g0, g1, x0, z, s, unroll=8):
    """x_{k+1} = F x_k + G_0 z_k + G_1 s_k for a batch: F (B, n, n), G (B, n, W), z, s (K, W):
    (x_K, the states x_1 .. x_K)."""
    def step(x, inp):
        zk, sk = inp
        xn = jnp.einsum("bij,bj->bi", f, x) + g0 @ zk + g1 @ sk
        return xn, xn

    return jax.lax.scan(step, x0, (z, s), unroll=unroll)


@x64
def simulate_linear(model: LinearModel, x, z, speed, outputs=None):
    """Simulate every design of ``model`` over the profile (x, z) at ``speed`` [m/s].

    Returns a DataFrame like :func:`suspopt.simulate`'s: ``time`` [s] (from the moment
    every wheel is on the profile) and each output [its unit]; a batch gives the long
    frame with a ``design`` column (flat C-order index, ``df.attrs["batch_shape"]``).
    """
    import pandas as pd

    check_positive("speed", speed, " [m/s]")
    if np.ndim(speed) != 0:
        raise SuspoptError("speed must be one number [m/s] (one record)")
    names = model.output_names if outputs is None else check_outputs(model, outputs)[0]
    x, tracks, dx = _tracks(model, x, z)
    speed = float(speed)
    dt = dx / speed
    lag = np.array([max(w.position for w in model.wheels) - w.position for w in model.wheels])
    start = int(np.ceil(max_lag(model) / dx - 1e-9))
    if x.size - start < 3:
        raise SuspoptError(f"the profile ({x[-1] - x[0]:g} m) is shorter than {model.name}'s "
                           f"wheel distance {max_lag(model):g} m plus 2 steps")
    xs = x[start:]
    zw = np.stack([np.interp(xs - l, x, tracks[w.track]) for l, w in
                   zip(lag, model.wheels, strict=True)], axis=-1)          # (N, W)
    shape = model.shape
    count = int(np.prod(shape))
    n2 = 2 * model.coordinates
    check_memory(simulation_bytes(count, xs.size, n2, len(names)),
                 f"a simulation of {count} design(s) x {xs.size} samples x {len(names)} "
                 "output(s)", "simulate fewer designs at a time or a shorter record")
    flat = {k: np.broadcast_to(np.asarray(v, dtype=float), shape).ravel()
            for k, v in model.values.items()}
    mats = [discretise_and_rest(model.replace(**{k: v[i] for k, v in flat.items()}), names,
                                dt, zw[0]) for i in range(count)]
    f, g0, g1, x0, c, d = (np.stack(m) for m in zip(*mats, strict=True))
    slope = np.diff(zw, axis=0) / dt
    f, g0, g1 = jnp.asarray(f), jnp.asarray(g0), jnp.asarray(g1)
    states = scan_in_chunks(lambda x, zk, sk: _scan(f, g0, g1, x, zk, sk), x0,
                            (zw[:-1], slope))                                  # (N, B, n)
    y = np.einsum("boi,nbi->bon", c, states) + np.einsum("bow,nw->bon", d, zw)
    time = (xs - xs[0]) / speed
    cols = {k: y[:, i, :] for i, k in enumerate(names)}
    if shape == ():
        df = pd.DataFrame({"time": time, **{k: v[0] for k, v in cols.items()}})
    else:
        n = xs.size
        df = pd.DataFrame({"design": np.repeat(np.arange(count), n),
                           "time": np.tile(time, count),
                           **{k: v.reshape(-1) for k, v in cols.items()}})
    df.attrs.update(batch_shape=shape, dt=dt, speed=speed, start=float(xs[0]))
    return df


def _tracks(model: LinearModel, x, z):
    """(x, track -> profile, dx): a 1-D ``z`` is every wheel's track (identical tracks);
    a two-track model also takes z (2, N), the left (row 0) and right (row 1) tracks
    (e.g. :func:`suspopt.timedomain.two_track.two_track_profile`)."""
    if np.ndim(z) == 2 and any(w.track == "right" for w in model.wheels):
        if np.shape(z)[0] != 2:
            raise SuspoptError(f"z has shape {np.shape(z)}; a two-track road is (2, N): the "
                               "left (row 0) and right (row 1) tracks [m]")
        x_l, left, dx = check_track(x, np.asarray(z)[0])
        _x, right, _dx = check_track(x, np.asarray(z)[1])
        return x_l, {None: left, "left": left, "right": right}, dx
    x, z, dx = check_track(x, z)
    return x, {None: z, "left": z, "right": z}, dx


def discretise_and_rest(one: LinearModel, names, dt: float, z0):
    """(F, G_0, G_1, x_0, C, D) of one design: the exact map, the rest state on the first
    road heights ``z0`` (K q = K_r z0, q' = 0, so p = -M^-1 C_r z0) and the output map."""
    a, b, c, d = state_space(one, names)
    f, g0, g1 = discretise_linear(a, b, dt)
    so2 = one.second_order()
    k, m = np.asarray(so2.stiffness, float), np.asarray(so2.mass, float)
    kr, cr = np.asarray(so2.road_stiffness, float), np.asarray(so2.road_damping, float)
    q0 = np.linalg.solve(k, kr @ z0)
    p0 = -np.linalg.solve(m, cr @ z0)
    return f, g0, g1, np.concatenate([q0, p0]), c, d

