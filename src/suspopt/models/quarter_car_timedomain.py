"""Time domain of the quarter car: its exact simulation over a sampled road (first-order hold).

A fast path of :func:`suspopt.simulate` (registered here:
:func:`~suspopt.models.linear.register_simulation`).

Simulation (:func:`simulate`)
-----------------------------
The linear model of :func:`suspopt.models.quarter_car.state_space` (the report's
Eq. 12, state x = [z_u, z_s, z_u', z_s']), x' = A x + b_1 z_r + b_2 z_r'
(b_2 = [0, 0, d_t/m_u, 0] carries the tyre damping), is discretised exactly
for a first-order hold on the road: between samples the road height is the
straight line through them, z_r(t_k + tau) = z_k + s_k tau with slope
s_k = (z_{k+1} - z_k) / dt, so the road velocity z_r' = s_k is constant on
each step.  With the augmented state [x, z_r, s] the generator is
M = [[A, b_1, b_2], [0, 0, 1], [0, 0, 0]], and expm(M dt)
(``scipy.linalg.expm``) gives the exact one-step map::

    x_{k+1} = F x_k + g_0 z_k + g_1 s_k,   F = E[:4, :4], g_0 = E[:4, 4], g_1 = E[:4, 5]

which is then iterated in float64 by ``jax.lax.scan`` (a design batch is one
scan over a stacked state).  The outputs at the sample times are exact
functions of the state: sprung_accel = A[3] x (no feed-through),
travel = z_u - z_s, sprung_disp = z_s, unsprung_disp = z_u, and
tyre_force = c_t (z_r - z_u) + d_t (z_r' - z_u'), where z_r' at a sample (a
corner of the piecewise-linear road) is taken as the mean of the slopes of the
two adjacent steps (the central difference; one-sided at the ends).

The motion starts at rest in static equilibrium on the first road height
(z_u = z_s = z_r(0), velocities 0).
"""

from __future__ import annotations

import functools

import numpy as np

from .._jax import jax, jit, jnp, scan_in_chunks, x64
from ..errors import check_positive
from .linear import register_simulation
from .quarter_car import OUTPUTS, check_output, state_space
from .vehicle import QuarterCar

__all__ = ["simulate_quarter_car", "discretise"]


def discretise(qc: QuarterCar, dt: float):
    """Exact one-step map of one design for a first-order hold on the road (module docstring).

    Parameters
    ----------
    qc : QuarterCar
        One design (scalar fields) [SI].
    dt : float
        Time step [s], > 0.

    Returns
    -------
    F : ndarray (4, 4)
        State transition expm(A dt).
    g0, g1 : ndarray (4,)
        Input vectors of the road height z_k [m] and of the step's road
        slope s_k = (z_{k+1} - z_k) / dt [m/s]: x_{k+1} = F x_k + g0 z_k + g1 s_k.
    """
    from scipy.linalg import expm

    check_positive("dt", dt, " [s]")
    A, B, _, _ = state_space(qc, "sprung_disp")
    M = np.zeros((6, 6))
    M[:4, :4] = A
    M[:4, 4] = B[:, 0]
    if B.shape[1] == 2:
        M[:4, 5] = B[:, 1]
    M[4, 5] = 1.0
    E = expm(M * float(dt))
    return E[:4, :4], E[:4, 4].copy(), E[:4, 5].copy()


@functools.partial(jit, static_argnames="unroll")
def _scan(F, g0, g1, x0, z, s, unroll=8):
    """x_{k+1} = F x_k + g0 z_k + g1 s_k for a batch: F (B,4,4), g (B,4), x0 (B,4); z, s (K,):
    (x_K, the states x_1 .. x_K)."""
    def step(x, inp):
        zk, sk = inp
        xn = jnp.einsum("bij,bj->bi", F, x) + g0 * zk + g1 * sk
        return xn, xn

    return jax.lax.scan(step, x0, (z, s), unroll=unroll)


@x64
def simulate_quarter_car(qc: QuarterCar, x, z, dx: float, speed: float, outputs,
                         check_budget):
    """The quarter car's exact simulation (module docstring; the contract of
    :func:`~suspopt.models.linear.register_simulation`: the track (x, z) [m] and its step
    dx [m] checked, speed [m/s] one positive number)."""
    import pandas as pd

    names = tuple(OUTPUTS) if outputs is None else tuple(check_output(o) for o in outputs)
    dt = dx / speed
    shape = qc.shape
    n_designs = int(np.prod(shape))
    check_budget(n_designs, x.size, 4, len(names),
                 f"a simulation of {n_designs} design(s) x {x.size} samples x {len(names)} "
                 "output(s)")
    b = qc.broadcast()
    flat = {f: np.asarray(getattr(b, f), dtype=np.float64).reshape(-1)
            for f in QuarterCar.field_names()}
    F = np.empty((n_designs, 4, 4))
    g0 = np.empty((n_designs, 4))
    g1 = np.empty((n_designs, 4))
    for i in range(n_designs):
        one = QuarterCar(**{f: flat[f][i] for f in flat})
        F[i], g0[i], g1[i] = discretise(one, dt)
    slope = np.diff(z) / dt  # road velocity on each step [m/s]
    x0 = np.zeros((n_designs, 4))
    x0[:, 0] = x0[:, 1] = z[0]
    F, g0, g1 = jnp.asarray(F), jnp.asarray(g0), jnp.asarray(g1)
    states = scan_in_chunks(lambda x, zk, sk: _scan(F, g0, g1, x, zk, sk), x0,
                            (z[:-1], slope))  # (N, B, 4)
    states = np.moveaxis(states, 1, 0)  # (B, N, 4)
    zu, zs, vu, vs = (states[..., i] for i in range(4))
    m_s, c_s, d_s = (flat[f][:, None] for f in ("sprung_mass", "spring_stiffness", "damping"))
    c_t, d_t = flat["tyre_stiffness"][:, None], flat["tyre_damping"][:, None]
    cols = {}
    for name in names:
        if name == "sprung_accel":
            cols[name] = (c_s * (zu - zs) + d_s * (vu - vs)) / m_s
        elif name == "travel":
            cols[name] = zu - zs
        elif name == "sprung_disp":
            cols[name] = zs
        elif name == "unsprung_disp":
            cols[name] = zu
        else:  # tyre_force
            zr_dot = np.empty_like(z)
            zr_dot[1:-1] = 0.5 * (slope[1:] + slope[:-1])
            zr_dot[0], zr_dot[-1] = slope[0], slope[-1]
            cols[name] = c_t * (z - zu) + d_t * (zr_dot - vu)
    time = (x - x[0]) / speed
    n = x.size
    if shape == ():
        df = pd.DataFrame({"time": time, **{k: v[0] for k, v in cols.items()}})
    else:
        df = pd.DataFrame({"design": np.repeat(np.arange(n_designs), n),
                           "time": np.tile(time, n_designs),
                           **{k: v.reshape(-1) for k, v in cols.items()}})
    df.attrs.update(batch_shape=shape, dt=dt, speed=speed)
    return df


register_simulation(QuarterCar, simulate_quarter_car)
