"""Time domain of the half car: exact simulation with the wheelbase delay.

A fast path of :func:`suspopt.simulate` (registered here:
:func:`~suspopt.models.linear.register_simulation`).

The road and its delay
----------------------
The road is the piecewise-linear line through the samples (x_j, z_j), as for
the quarter car (:mod:`suspopt.timedomain.simulate`).  Both axles run on the same
track; the rear wheel meets the front wheel's road L = a + b metres later,
tau = L / v seconds later.  The record is not assumed periodic, so nothing
is invented before its start: the simulation starts when the REAR wheel is at
x_0 (the front wheel then at x_0 + L) and ends when the front wheel reaches the
last sample, so at t_k = k dt (dt = dx / v)::

    u_rear(t) = r(x_0 + v t),    u_front(t) = r(x_0 + L + v t),    0 <= t <= t_K-1

with K = floor(N - 1 - L / dx) + 1 samples of the N of the record (the first L
metres are the rear wheel's lead-in; a record needs more than L + 2 dx).  The
time column is t_k; the rear wheel is at x_k, the front at x_k + L.

Exact discretisation (first-order hold on each input)
-----------------------------------------------------
The state space of :func:`suspopt.models.half_car_modes.half_car_state_space`,
x' = A x + B_0 u + B_1 u' (u = [u_front, u_rear]; B_1 carries the tyre
damping), is exact for inputs that are straight lines in time.  The rear input
is one straight line on each step (its samples lie on the knots).  The front
wheel is at knot m + phi + k (m = floor(L / dx), phi = L / dx - m): unless
phi = 0 it crosses the knot m + k + 1 inside step k, at (1 - phi) dt.  Each
step is therefore split there into two sub-steps on which both inputs are
straight lines; on a sub-step of length h with inputs u_0 + s tau, the
augmented generator [[A, B_0, B_1], [0, 0, I], [0, 0, 0]] gives the exact map
(``scipy.linalg.expm``; Franklin, Powell and Workman, Digital Control of
Dynamic Systems, 3rd ed., 1998, sect. 6.3.2 on the triangle hold)::

    x(h) = F(h) x(0) + G_0(h) u_0 + G_1(h) s

and the two sub-steps compose into one exact step x_{k+1} = F x_k + G w_k
(F = F_2 F_1, G = [F_2 G_0,1, F_2 G_1,1, G_0,2, G_1,2], w_k the sub-steps'
start values and slopes), iterated by ``jax.lax.scan`` in float64 for the
whole batch at once.  The result is exact (to rounding) for the
piecewise-linear road, whatever L / dx is.

Outputs at the samples are y = C x + D_0 u + D_1 u' (the rows of the state
space); u' at a sample on a knot (the rear wheel, and the front when phi = 0)
is the mean of the two adjacent slopes (one-sided at the ends), as the quarter
car's tyre force.  The motion starts at rest in static equilibrium on the
first road heights under the axles: x_0 = -A^-1 B_0 u(0) (K q = F_0 u, q' = 0).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .._jax import jax, jit, jnp, scan_in_chunks, x64
from ..errors import SuspoptError, check_positive
from .half_car import HALF_CAR_OUTPUTS, HalfCar, check_half_car, check_half_car_output
from .half_car_modes import half_car_state_space
from .linear import register_simulation

__all__ = ["simulate_half_car", "discretise_half_car", "delayed_inputs"]

#: Relative tolerance below which L / dx counts as a whole number of steps.
_WHOLE = 1e-9


def _substep(A, B, h: float):
    """(F, G_0, G_1) of one sub-step of length h [s] for inputs u_0 + s tau (docstring)."""
    from scipy.linalg import expm

    n2 = A.shape[0]
    M = np.zeros((n2 + 4, n2 + 4))
    M[:n2, :n2] = A
    M[:n2, n2:n2 + B.shape[1]] = B
    M[n2:n2 + 2, n2 + 2:] = np.eye(2)
    E = expm(M * h)
    return E[:n2, :n2], E[:n2, n2:n2 + 2], E[:n2, n2 + 2:]


def discretise_half_car(hc: HalfCar, dt: float, phase: float):
    """Exact one-step map of one design for the delayed piecewise-linear road.

    Parameters
    ----------
    hc : HalfCar
        One design (scalar fields) [SI].
    dt : float
        Time step dx / v [s], > 0.
    phase : float
        phi = L / dx - floor(L / dx) in [0, 1): where inside a step the front
        wheel crosses a knot (at (1 - phi) dt); 0: on the knots.

    Returns
    -------
    F : ndarray (2n, 2n)
        x_{k+1} = F x_k + G w_k.
    G : ndarray (2n, 8)
        Input matrix of w_k = [u(t_k), s_1, u(t_k + h_1), s_2] (front, rear
        pairs [m], [m/s]; the second sub-step's columns are 0 when phi = 0).
    """
    check_positive("dt", dt, " [s]")
    A, B, _C, _D = half_car_state_space(hc)
    if B.shape[1] == 2:
        B = np.hstack([B, np.zeros_like(B)])
    if phase == 0.0:
        F, G0, G1 = _substep(A, B, dt)
        return F, np.hstack([G0, G1, np.zeros_like(G0), np.zeros_like(G1)])
    F1, G01, G11 = _substep(A, B, (1.0 - phase) * dt)
    F2, G02, G12 = _substep(A, B, phase * dt)
    return F2 @ F1, np.hstack([F2 @ G01, F2 @ G11, G02, G12])


def _knot_velocity(z, dt):
    """Road velocity at each knot: mean of the adjacent slopes, one-sided at the ends."""
    slope = np.diff(z) / dt
    v = np.empty_like(z)
    v[1:-1] = 0.5 * (slope[1:] + slope[:-1])
    v[0], v[-1] = slope[0], slope[-1]
    return v


def delayed_inputs(z, dx: float, wheelbase: float, speed: float):
    """Inputs of the delayed road on the simulation's time grid (module docstring).

    Parameters
    ----------
    z : ndarray (N,)
        Road heights at x_0 + j dx [m].
    dx, wheelbase, speed : float
        Sample spacing [m], L [m], v [m/s].

    Returns
    -------
    dict
        ``u`` (K, 2) road under [front, rear] at t_k [m], ``du`` (K, 2) their
        velocities [m/s], ``w`` (K - 1, 8) the step inputs of
        :func:`discretise_half_car`, ``phase`` phi, ``lead`` m, ``dt`` [s].
    """
    n = z.size
    ratio = wheelbase / dx
    m = math.floor(ratio + _WHOLE * max(ratio, 1.0))
    phase = max(ratio - m, 0.0)
    if phase < _WHOLE * max(ratio, 1.0):
        phase = 0.0
    k_count = (n - 1 - m) + (1 if phase == 0.0 else 0)
    if k_count < 3:
        raise SuspoptError(
            f"the record is too short for the half car: {n} samples of dx = {dx:.6g} m "
            f"({(n - 1) * dx:.6g} m) hold {max(k_count, 0)} sample(s) once the rear wheel has "
            f"entered the profile (wheelbase {wheelbase:.6g} m); at least 3 are required: "
            "give a record longer than the wheelbase plus 2 dx")
    dt = dx / speed
    k = np.arange(k_count)
    knot_v = _knot_velocity(z, dt)
    rear, rear_v = z[:k_count], knot_v[:k_count]
    if phase == 0.0:
        front, front_v = z[m:m + k_count], knot_v[m:m + k_count]
        s1 = np.diff(np.stack([front, rear], 1), axis=0) / dt
        w = np.hstack([np.stack([front[:-1], rear[:-1]], 1), s1, np.zeros((k_count - 1, 4))])
    else:
        q = m + k
        seg = (z[q + 1] - z[q]) / dt  # slope of the segment holding the front wheel
        front, front_v = z[q] + phase * (z[q + 1] - z[q]), seg
        s_r = np.diff(rear) / dt
        h1 = (1.0 - phase) * dt
        w = np.stack([front[:-1], rear[:-1], seg[:-1], s_r, z[q[:-1] + 1], rear[:-1] + s_r * h1,
                      seg[1:], s_r], axis=1)
    return {"u": np.stack([front, rear], 1), "du": np.stack([front_v, rear_v], 1), "w": w,
            "phase": phase, "lead": m, "dt": dt}


@functools.partial(jit, static_argnames="unroll")
def _scan(F, G, x0, w, unroll=8):
    """x_{k+1} = F x_k + G w_k for a batch: F (B, S, S), G (B, S, 8), x0 (B, S); w (J, 8):
    (x_J, the states x_1 .. x_J)."""
    def step(x, wk):
        xn = jnp.einsum("bij,bj->bi", F, x) + jnp.einsum("bij,j->bi", G, wk)
        return xn, xn

    return jax.lax.scan(step, x0, w, unroll=unroll)


def _designs(hc: HalfCar):
    """The batch as a list of one-design HalfCars (C order) and the wheelbase they share."""
    shape = hc.shape
    fields = {f: np.broadcast_to(np.asarray(getattr(hc, f), dtype=np.float64), shape)
              for f in hc.present_fields()}
    ones = [hc.replace(**{f: v[idx] for f, v in fields.items()}) for idx in np.ndindex(*shape)]
    wheelbase = np.asarray(hc.wheelbase, dtype=np.float64)
    lo, hi = float(wheelbase.min()), float(wheelbase.max())
    if hi - lo > 1e-12 * hi:
        raise SuspoptError(f"the batch holds wheelbases from {lo:.6g} to {hi:.6g} m; one "
                           "record is simulated for one wheelbase (the rear wheel's delay): "
                           "simulate each wheelbase on its own")
    return ones, hi


def _output_names(hc: HalfCar, outputs) -> tuple[str, ...]:
    if outputs is None:
        return tuple(o for o in HALF_CAR_OUTPUTS
                     if hc.seat_kind != "none" or not o.startswith("seat_"))
    if isinstance(outputs, str):
        outputs = (outputs,)
    return tuple(check_half_car_output(hc, o) for o in outputs)


@x64
def simulate_half_car(hc: HalfCar, x, z, dx: float, speed: float, outputs, check_budget):
    """Simulate the half car over a sampled road, the rear wheel delayed by L / v (exact).

    The contract of :func:`~suspopt.models.linear.register_simulation`: the track checked,
    ``dx`` its step [m], ``check_budget`` the memory budget's check.

    Parameters
    ----------
    hc : HalfCar
        Parameters [SI]; any field may be an array (one wheelbase for the
        whole batch): the batch is simulated at once.
    x : array_like (N,)
        Distance along the road [m], uniformly spaced, increasing.
    z : array_like (N,)
        Road height at ``x`` [m] (e.g. from :func:`suspopt.road_profile`).
    speed : float
        Constant speed v [m/s], > 0; dt = dx / v.
    outputs : str or sequence of str, optional
        Columns (default every output of :data:`suspopt.models.half_car.HALF_CAR_OUTPUTS`
        the car has: the seat outputs only with a seat).

    Returns
    -------
    pandas.DataFrame
        ``time`` [s] (t = 0 when the rear wheel is at x[0]) and one column per
        output (units of :data:`~suspopt.models.half_car.HALF_CAR_OUTPUTS`; travel
        z_u - body, compression positive; tyre force per wheel, dynamic [N]),
        K = floor(N - 1 - L / dx) + 1 rows per design (module docstring).
        A batch is a long frame with a leading ``design`` column (the C-order
        flat index into ``df.attrs["batch_shape"]``).  ``df.attrs`` also holds
        ``dt`` [s], ``speed`` [m/s], ``delay`` L / v [s], ``rear_start`` and
        ``front_start`` (x of the wheels at t = 0 [m]) and ``model``
        ("half-car").

    Raises
    ------
    SuspoptError
        On bad input, a record not longer than L + 2 dx, or a batch of
        several wheelbases.
    ResourceLimitError
        If the states and outputs would exceed the memory budget.
    """
    import pandas as pd

    check_half_car(hc)
    names = _output_names(hc, outputs)
    n_designs = int(np.prod(hc.shape))
    states = 10 if hc.seat_kind == "compliant" else 8
    check_budget(n_designs, x.size, states, len(names),
                 f"a half-car simulation of {n_designs} design(s) x {x.size} samples x "
                 f"{len(names)} output(s)")
    ones, wheelbase = _designs(hc)
    inp = delayed_inputs(z, dx, wheelbase, speed)
    systems = [half_car_state_space(one) for one in ones]
    maps = [discretise_half_car(one, inp["dt"], inp["phase"]) for one in ones]
    x0 = np.stack([-np.linalg.solve(A, B[:, :2] @ inp["u"][0]) for A, B, _, _ in systems])
    F, G = jnp.asarray(np.stack([f for f, _ in maps])), jnp.asarray(np.stack([g for _, g in maps]))
    traj = scan_in_chunks(lambda x, wk: _scan(F, G, x, wk), x0, (inp["w"],))  # (K, B, S)
    traj = np.moveaxis(traj, 1, 0)  # (B, K, S)
    feed = np.hstack([inp["u"], inp["du"]])  # (K, 4): [u_f, u_r, u_f', u_r']
    cols = {}
    for name in names:
        C = np.stack([c[name][0] for _, _, c, _ in systems])  # (B, S)
        D = np.stack([np.pad(d[name][0], (0, 4 - d[name].shape[1])) for *_, d in systems])
        cols[name] = np.einsum("bks,bs->bk", traj, C) + (feed @ D.T).T
    k_count = inp["u"].shape[0]
    time = np.arange(k_count) * inp["dt"]
    if hc.shape == ():
        df = pd.DataFrame({"time": time, **{k: v[0] for k, v in cols.items()}})
    else:
        df = pd.DataFrame({"design": np.repeat(np.arange(n_designs), k_count),
                           "time": np.tile(time, n_designs),
                           **{k: v.reshape(-1) for k, v in cols.items()}})
    df.attrs.update(batch_shape=hc.shape, dt=inp["dt"], speed=speed, delay=wheelbase / speed,
                    rear_start=float(x[0]), front_start=float(x[0]) + wheelbase,
                    model="half-car")
    return df


register_simulation(HalfCar, simulate_half_car)
