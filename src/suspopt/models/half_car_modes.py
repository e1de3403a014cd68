"""The half car's matrices, state space, modes and H(s) (numpy; one design at a time).

Coordinates q = [z, theta, z_uf, z_ur] plus z_seat for a compliant seat
(:mod:`suspopt.models.half_car` for the conventions).  The equations of motion
M q'' + C q' + K q = F_0 u + F_1 u', u = [u_front, u_rear] the road under each
axle, follow from the energies (Lagrange; Gillespie, Fundamentals of Vehicle
Dynamics, 1992, ch. 5; Wong, Theory of Ground Vehicles, ch. 7)::

    K = sum_i k_i g_i g_i^T,   C = sum_i c_i g_i g_i^T

over the axle springs (2 k_f, g = [-1, -a, 1, 0]; 2 k_r, g = [-1, b, 0, 1]),
the tyres (2 k_tf on z_uf, 2 k_tr on z_ur) and the seat (k_s, g = [-1, -p, 0,
0, 1]); M = diag(M, I, 2 m_uf, 2 m_ur[, m_seat]), plus m_seat h h^T with
h = [1, p, 0, 0] for a rigid seat (a point mass on the body at x = p).  The
unsprung rows are those of an axle (two wheels, so symmetric matrices); the
tyre forces reported are per wheel.

These are the oracle of the exact transfer functions (tests/test_half_car.py)
and the export for other tools (python-control, MATLAB).
"""

from __future__ import annotations

import numpy as np

from .._jax import is_tracer, jax, jnp
from ..errors import SuspoptError, check_positive
from .closed_forms import DelayedPolynomials, register_polynomials
from .half_car import (
    HALF_CAR_OUTPUTS,
    HalfCar,
    check_half_car,
    check_half_car_output,
    polynomial_coefficients,
)
from .half_car_dynamics import HALF_CAR_EXPOSURE
from .half_car_frequency import half_car_gain_squared, half_car_response
from .mode_assignment import assign_modes
from .quarter_car import register_model_functions

__all__ = ["half_car_matrices", "half_car_state_space", "half_car_modes", "MODE_NAMES",
           "half_car_natural_frequencies", "half_car_output_state_space",
           "half_car_transfer_function", "undamped_matrices", "HALF_CAR_POLYNOMIALS"]

#: Mode name of each coordinate (a mode is named by the coordinate of most kinetic energy).
MODE_NAMES = ("heave", "pitch", "front_hop", "rear_hop", "seat")


def _scalars(hc: HalfCar) -> dict:
    check_half_car(hc)
    if hc.shape != ():
        raise SuspoptError(f"this needs one design, got a batch of shape {hc.shape}; index "
                           "the batch first")
    return {n: float(getattr(hc, n)) for n in hc.present_fields()}


def _coupling(n, p, a, b, seat):
    """(stiffness, damping, g) of every spring/damper element; g its elongation vector."""
    def g(*entries):
        v = np.zeros(n)
        v[: len(entries)] = entries
        return v
    el = [(2 * p["front_spring_stiffness"], 2 * p["front_damping"], g(-1, -a, 1, 0)),
          (2 * p["rear_spring_stiffness"], 2 * p["rear_damping"], g(-1, b, 0, 1)),
          (2 * p["front_tyre_stiffness"], 2 * p["front_tyre_damping"], g(0, 0, 1, 0)),
          (2 * p["rear_tyre_stiffness"], 2 * p["rear_tyre_damping"], g(0, 0, 0, 1))]
    if seat == "compliant":
        el.append((p["seat_stiffness"], p["seat_damping"], g(-1, -p["seat_position"], 0, 0, 1)))
    return el


def half_car_matrices(hc: HalfCar) -> dict:
    """M, C, K and the road forcing F_0, F_1 of one design (module docstring).

    Returns
    -------
    dict
        ``M, C, K`` (n, n) [kg, kg m^2 | Ns/m | N/m], ``F0, F1`` (n, 2) [N/m,
        Ns/m per metre of road under the front and the rear axle], and
        ``coordinates`` (names: z, theta, z_uf, z_ur[, z_seat]).
    """
    p = _scalars(hc)
    seat = hc.seat_kind
    a, b = p["cog_to_front_axle"], p["cog_to_rear_axle"]
    n = 5 if seat == "compliant" else 4
    M = np.diag([p["sprung_mass"], p["pitch_inertia"], 2 * p["front_unsprung_mass"],
                 2 * p["rear_unsprung_mass"]] + ([p["seat_mass"]] if n == 5 else []))
    if seat == "rigid":
        h = np.array([1.0, p["seat_position"], 0.0, 0.0])
        M = M + p["seat_mass"] * np.outer(h, h)
    K, C = np.zeros((n, n)), np.zeros((n, n))
    for k, c, g in _coupling(n, p, a, b, seat):
        K += k * np.outer(g, g)
        C += c * np.outer(g, g)
    F0, F1 = np.zeros((n, 2)), np.zeros((n, 2))
    F0[2, 0], F0[3, 1] = 2 * p["front_tyre_stiffness"], 2 * p["rear_tyre_stiffness"]
    F1[2, 0], F1[3, 1] = 2 * p["front_tyre_damping"], 2 * p["rear_tyre_damping"]
    names = ["z", "theta", "z_uf", "z_ur"] + (["z_seat"] if n == 5 else [])
    return {"M": M, "C": C, "K": K, "F0": F0, "F1": F1, "coordinates": tuple(names)}


def _output_rows(hc: HalfCar, p: dict, n: int) -> dict:
    """Per output: (row on q, row on q', row on q'', D row on [u, u']) of y."""
    a, b = p["cog_to_front_axle"], p["cog_to_rear_axle"]
    e = np.eye(n)
    z0, u0 = np.zeros(n), np.zeros(4)
    rows = {
        "heave_accel": (z0, z0, e[0], u0), "pitch_accel": (z0, z0, e[1], u0),
        "front_body_accel": (z0, z0, e[0] + a * e[1], u0),
        "rear_body_accel": (z0, z0, e[0] - b * e[1], u0),
        "front_travel": (e[2] - e[0] - a * e[1], z0, z0, u0),
        "rear_travel": (e[3] - e[0] + b * e[1], z0, z0, u0),
    }
    for side, i, col in (("front", 2, 0), ("rear", 3, 1)):
        kt, ct = p[f"{side}_tyre_stiffness"], p[f"{side}_tyre_damping"]
        d = np.zeros(4)
        d[col], d[col + 2] = kt, ct
        rows[f"{side}_tyre_force"] = (-kt * e[i], -ct * e[i], z0, d)
    kind = hc.seat_kind
    if kind != "none":
        seat_z = e[4] if kind == "compliant" else e[0] + p["seat_position"] * e[1]
        rows["seat_accel_z"] = (z0, z0, seat_z, u0)
        rows["seat_accel_x"] = (z0, z0, p["seat_height"] * e[1], u0)
    return rows


def half_car_state_space(hc: HalfCar):
    """State space (A, B, C, D) of one design, state x = [q, q'].

    Inputs u = [u_front, u_rear] (road displacement under each axle [m]) when
    both tyre dampings are 0; otherwise the road velocities enter too (c_t u')
    and u = [u_front, u_rear, u_front', u_rear'], so that
    H_axle(s) = (C (sI - A)^-1 B + D) @ [1, s] on that axle's two columns (as
    :func:`suspopt.models.quarter_car.state_space`).  With the delay:
    H(s) = H_front(s) + H_rear(s) exp(-s L / v).

    Returns
    -------
    A : ndarray (2n, 2n)
    B : ndarray (2n, 2) or (2n, 4)
    C : dict output name -> ndarray (1, 2n)
    D : dict output name -> ndarray (1, 2) or (1, 4)
        For every output of :data:`suspopt.models.half_car.HALF_CAR_OUTPUTS` the car
        has (the seat outputs only with a seat).
    """
    mats = half_car_matrices(hc)
    p = _scalars(hc)
    n = mats["M"].shape[0]
    Minv = np.linalg.inv(mats["M"])
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-Minv @ mats["K"], -Minv @ mats["C"]]])
    B4 = np.vstack([np.zeros((n, 4)), Minv @ np.hstack([mats["F0"], mats["F1"]])])
    four = bool(np.any(mats["F1"]))
    Cs, Ds = {}, {}
    for name, (r0, r1, r2, d) in _output_rows(hc, p, n).items():
        Cs[name] = (np.concatenate([r0, r1]) + r2 @ A[n:])[None, :]
        dd = d + r2 @ B4[n:]
        Ds[name] = (dd if four else dd[:2])[None, :]
    return A, (B4 if four else B4[:, :2]), Cs, Ds


def _energy_shares(vectors, M):
    """Kinetic-energy share of each coordinate in each mode: (modes, coordinates)."""
    phi = vectors
    e = np.real(np.conj(phi) * (M @ phi)).T
    e = np.clip(e, 0.0, None)
    return e / np.maximum(e.sum(axis=1, keepdims=True), 1e-300)


def _one_design_modes(A, M, n):
    """(natural, damped [rad/s], damping ratio, share) per coordinate of one design."""
    lam, vec = np.linalg.eig(A)
    shares = _energy_shares(vec[:n], M)
    return assign_modes(lam, shares, n)


def half_car_modes(hc: HalfCar) -> dict:
    """Modes from the eigenvalues of A, each named by its dominant coordinate.

    For a complex pair lambda = -zeta omega_n +- j omega_d: omega_n = |lambda|,
    zeta = -Re(lambda) / |lambda|; an overdamped mode (two real eigenvalues)
    has omega_n = sqrt(lambda_1 lambda_2), zeta = -(lambda_1 + lambda_2) /
    (2 omega_n) (as :func:`suspopt.models.quarter_car.modes`).  Each mode is named
    by the coordinate holding most of its kinetic energy (shares
    Re(conj(phi_i) (M phi)_i) / sum), one mode per coordinate (an assignment
    maximising the shares): "heave" (z), "pitch" (theta), "front_hop",
    "rear_hop" and, with a compliant seat, "seat".  At dynamic index 1 the two
    body modes are the axles' bounce modes: the one whose node is nearer the
    centre of gravity is named pitch.

    Parameters
    ----------
    hc : HalfCar
        Parameters [SI]; may be a batch (numpy loop over the designs).

    Returns
    -------
    dict
        name -> ``{"natural_hz", "damped_hz", "damping_ratio", "share"}``;
        frequencies [Hz], ratio and energy share [-]; floats, or arrays of
        ``hc.shape``.
    """
    check_half_car(hc)
    shape = hc.shape
    names = MODE_NAMES[: 5 if hc.seat_kind == "compliant" else 4]
    table = np.zeros(shape + (len(names), 4))
    for idx in np.ndindex(*shape):
        one = hc.replace(**{f: np.broadcast_to(np.asarray(getattr(hc, f), dtype=float),
                                               shape)[idx] for f in hc.present_fields()})
        A, _B, _C, _D = half_car_state_space(one)
        table[idx] = _one_design_modes(A, half_car_matrices(one)["M"], len(names))
    table = table / np.array([2 * np.pi, 2 * np.pi, 1.0, 1.0])
    keys = ("natural_hz", "damped_hz", "damping_ratio", "share")
    if shape == ():
        return {m: {k: float(table[i, j]) for j, k in enumerate(keys)}
                for i, m in enumerate(names)}
    return {m: {k: table[..., i, j] for j, k in enumerate(keys)} for i, m in enumerate(names)}


def half_car_natural_frequencies(hc: HalfCar) -> dict:
    """Undamped natural frequencies of the half car's modes, by name [Hz].

    The quarter car's :func:`suspopt.models.quarter_car.natural_frequencies` are the
    undamped frequencies of its two modes estimated from uncoupled springs (the
    report's Eqs. 23-24).  A half car's modes couple through the pitch inertia and
    the seat, so here they are exact: sqrt of the eigenvalues of M^-1 K of the
    undamped car (every damper set to 0), each mode named by the coordinate holding
    most of its kinetic energy, as in :func:`half_car_modes`.

    Returns
    -------
    dict
        ``{"heave_hz", "pitch_hz", "front_hop_hz", "rear_hop_hz"[, "seat_hz"]}``
        [Hz]: floats, or arrays of ``hc.shape``.
    """
    check_half_car(hc)
    undamped = hc.replace(front_damping=0.0, rear_damping=0.0, front_tyre_damping=0.0,
                          rear_tyre_damping=0.0, seat_damping=0.0)
    return {f"{name}_hz": mode["natural_hz"] for name, mode in half_car_modes(undamped).items()}


def half_car_output_state_space(hc: HalfCar, output: str):
    """(A, B, C, D) of one design and one output, state x = [q, q'].

    :func:`half_car_state_space` with ``output``'s rows: A (2n, 2n), B (2n, 2) or
    (2n, 4) (inputs u = [u_front, u_rear], plus their velocities with tyre damping),
    C (1, 2n), D (1, 2) or (1, 4); H(s) = H_front(s) + H_rear(s) exp(-s L / v) from
    the two axles' columns.
    """
    check_half_car(hc)
    check_half_car_output(hc, output)
    A, B, C, D = half_car_state_space(hc)
    return A, B, C[output], D[output]


def half_car_transfer_function(hc: HalfCar, s, output: str, speed):
    """H(s) = (N_front(s) + N_rear(s) exp(-s L / v)) / Delta(s) for complex ``s``.

    The exact polynomial form of :func:`suspopt.models.half_car.polynomial_coefficients`
    (the module docstring of :mod:`suspopt.models.half_car`), evaluated by Horner's rule
    at ``s`` [rad/s], which broadcasts with the fields as in
    :func:`suspopt.models.quarter_car.transfer_function` (put the frequency axis last
    yourself); ``speed`` v [m/s] > 0 sets the wheelbase delay L / v.  Output
    units per metre of road under the front wheel (:data:`HALF_CAR_OUTPUTS`).
    numpy (complex128) for concrete inputs, jax under a trace or for jax arrays.
    """
    check_half_car(hc)
    check_half_car_output(hc, output)
    if not is_tracer(speed):
        check_positive("speed", speed, " [m/s]")
    traced = any(is_tracer(x) or isinstance(x, jax.Array)
                 for x in jax.tree_util.tree_leaves((hc, s, speed)))
    xp = jnp if traced else np
    delta, nf, nr = polynomial_coefficients(hc, output)
    s = xp.asarray(s) + 0j  # complex128 (under a trace: the trace's complex type)

    def poly(c):
        acc = xp.zeros_like(s)
        for k in range(c.shape[-1] - 1, -1, -1):
            acc = acc * s + c[..., k]
        return acc

    return (poly(nf) + poly(nr) * xp.exp(-s * hc.wheelbase / speed)) / poly(delta)


# so.natural_frequencies / modes / state_space / transfer_function of a HalfCar
# (suspopt.models.quarter_car.model_method dispatches here).
register_model_functions(HalfCar, natural_frequencies=half_car_natural_frequencies,
                         modes=half_car_modes, state_space=half_car_output_state_space,
                         transfer_function=half_car_transfer_function)


def undamped_matrices(hc: HalfCar) -> tuple[np.ndarray, np.ndarray]:
    """(M, K) of the half car with every damper at zero, batched (numpy, hc.shape + (n, n)).

    Where the springs and masses put the modes whatever the damping (the undamped natural
    frequencies solve det(K - omega^2 M) = 0).  M and K as :func:`half_car_matrices`
    states them (Lagrange; Gillespie 1992, ch. 5): K = sum_i k_i g_i g_i^T over the axle
    springs (2 k_f, g = [-1, -a, 1, 0]; 2 k_r, g = [-1, b, 0, 1]), the tyres (2 k_t on
    z_uf, z_ur) and a compliant seat (k_s, g = [-1, -p, 0, 0, 1]); M = diag(M, I, 2 m_uf,
    2 m_ur[, m_seat]) plus m_seat h h^T, h = [1, p, 0, 0], for a rigid seat
    (tests/test_resolution_poles.py checks them against half_car_matrices).
    """
    f = {n: np.asarray(getattr(hc, n), dtype=np.float64) for n in hc.present_fields()}
    shape = tuple(np.broadcast_shapes(*(x.shape for x in f.values())))
    seat = hc.seat_kind
    n = 5 if seat == "compliant" else 4
    a, b = f["cog_to_front_axle"], f["cog_to_rear_axle"]
    p = f.get("seat_position", np.zeros(()))
    one, zero = np.ones(shape), np.zeros(shape)
    elements = [(2 * f["front_spring_stiffness"], (-one, -a * one, one, zero)),
                (2 * f["rear_spring_stiffness"], (-one, b * one, zero, one)),
                (2 * f["front_tyre_stiffness"], (zero, zero, one, zero)),
                (2 * f["rear_tyre_stiffness"], (zero, zero, zero, one))]
    if seat == "compliant":
        elements = [(k, g + (zero,)) for k, g in elements]
        elements.append((f["seat_stiffness"], (-one, -p * one, zero, zero, one)))
    K = np.zeros(shape + (n, n))
    for k, g in elements:
        g = np.stack(g, axis=-1)
        K += (k * one)[..., None, None] * g[..., :, None] * g[..., None, :]
    masses = [f["sprung_mass"], f["pitch_inertia"], 2 * f["front_unsprung_mass"],
              2 * f["rear_unsprung_mass"]] + ([f["seat_mass"]] if n == 5 else [])
    M = np.zeros(shape + (n, n))
    for i, m in enumerate(masses):
        M[..., i, i] = m
    if seat == "rigid":
        h = np.stack([one, p * one, zero, zero], axis=-1)
        M += (f["seat_mass"] * one)[..., None, None] * h[..., :, None] * h[..., None, :]
    return M, K


def _lags(hc: HalfCar) -> tuple:
    """The rear wheels meet the front wheels' road L / v later (:mod:`.half_car`)."""
    return (0.0, hc.wheelbase)


#: The half car's exact polynomials (:func:`~suspopt.models.half_car.polynomial_coefficients`:
#: H = (N_f + N_r e^{-s L / v}) / Delta), computed by :mod:`suspopt.spectra.polynomial`.
HALF_CAR_POLYNOMIALS = DelayedPolynomials(
    coefficients=polynomial_coefficients, lags=_lags, undamped_matrices=undamped_matrices,
    seat_axes=HALF_CAR_EXPOSURE["rigid"], output_units=lambda hc: dict(HALF_CAR_OUTPUTS),
    response=half_car_response, gain_squared=half_car_gain_squared,
    modes=half_car_modes, state_space=half_car_output_state_space,
    label="the half car", delay="wheelbase delay L / v", lag_name="wheelbase",
    rule_name="half-car default", designs="half-car designs",
    summary_fields=(("front_spring_stiffness", "N/m"), ("rear_spring_stiffness", "N/m"),
                    ("sprung_mass", "kg")),
    outside_advice="misses its peak, which underestimates the rms (a heave at 0.087 Hz: the "
                   "front travel 27 % low); widen the band, e.g. grid=half_car_grid(speed, "
                   "wheelbase, 0.01, {hi:g}), or give stiffer springs",
    damping_advice="give front_damping / rear_damping (or tyre damping) > 0 [Ns/m]",
    rule_hint="half_car_grid(speed, wheelbase, 0.1, 50)")
register_polynomials(HalfCar, HALF_CAR_POLYNOMIALS)
