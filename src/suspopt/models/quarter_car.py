"""Quarter-car model: state space, closed-form transfer functions, modes.

Equations of motion (the report's Eqs. 1-5, 10-11; static loads cancel, and
the static tyre load is (m_s + m_u) g, correcting the report's Eq. 4)::

    m_s z_s'' = c_s (z_u - z_s) + d_s (z_u' - z_s')
    m_u z_u'' = c_t (z_r - z_u) + d_t (z_r' - z_u') - c_s (z_u - z_s) - d_s (z_u' - z_s')

With the Laplace variable s write P(s) = c_s + d_s s (suspension) and
T(s) = c_t + d_t s (tyre).  Eliminating Z_u, Z_s from the two equations gives
the characteristic polynomial (the determinant of (s I - A) times m_s m_u)::

    Delta(s) = m_s m_u s^4 + (m_s + m_u) P s^2 + m_s T s^2 + T P

and every output is a ratio of low-order polynomials in s (derived from
Eq. 19, H(s) = C (sI - A)^-1 B + D, in closed form)::

    unsprung_disp   Z_u / Z_r          = T (m_s s^2 + P) / Delta
    sprung_disp     Z_s / Z_r          = T P / Delta
    sprung_accel    s^2 Z_s / Z_r      = s^2 T P / Delta
    travel          (Z_u - Z_s) / Z_r  = m_s s^2 T / Delta
    tyre_force      T (Z_r - Z_u) / Z_r = s^2 T (m_s m_u s^2 + (m_s + m_u) P) / Delta

``travel`` is z_u - z_s (compression positive), as in the report's Eq. 21;
``tyre_force`` is the dynamic tyre force c_t (z_r - z_u) + d_t (z_r' - z_u')
[N], the report's Eq. 22 with the sign of its code (C = [-c_t 0 0 0], D = c_t).
"""

from __future__ import annotations

import functools

import numpy as np

from .._jax import jax, jit, jnp, x64
from ..errors import SuspoptError
from .vehicle import QuarterCar

__all__ = ["OUTPUTS", "state_space", "frequency_response", "transfer_function",
           "gain_squared", "natural_frequencies", "modes", "check_output", "NUMERATOR_TERMS",
           "inverse_delta_squared", "gain_node_factor", "gain_numerator", "moment_columns",
           "combine_moments", "model_method", "register_model_functions", "check_quarter_car"]

#: Output names and their units.
OUTPUTS = {
    "sprung_accel": "m/s^2",
    "travel": "m",
    "tyre_force": "N",
    "sprung_disp": "m",
    "unsprung_disp": "m",
}


#: Model class -> {function name -> implementation} of the model functions that another
#: model module implements (:func:`register_model_functions`).
_MODEL_FUNCTIONS: dict[type, dict] = {}


def register_model_functions(model_class: type, **functions) -> None:
    """Let ``so.natural_frequencies``, ``so.transfer_function``, ``so.state_space`` and
    ``so.modes`` take a ``model_class`` (and subclasses): ``functions`` name -> callable
    with the model as first argument (a model module registers its own at import)."""
    _MODEL_FUNCTIONS.setdefault(model_class, {}).update(functions)


def model_method(model, function: str):
    """The one dispatch point of the model functions: None for a :class:`QuarterCar`
    (this module implements them), the implementation a model module registered for the
    model's class (:func:`register_model_functions`: the half car's in
    :mod:`suspopt.models.half_car_modes`) bound to ``model``, else :class:`SuspoptError`.
    """
    if isinstance(model, QuarterCar):
        return None
    for cls in type(model).__mro__:
        impl = _MODEL_FUNCTIONS.get(cls, {}).get(function)
        if impl is not None:
            return functools.partial(impl, model)
    raise SuspoptError(f"{function} takes a QuarterCar (e.g. reference_car().corner('front')) "
                       f"or a HalfCar (reference_car().half_car()), got {type(model).__name__}")


def check_quarter_car(qc, name: str = "qc") -> QuarterCar:
    """``qc`` if it is a :class:`~suspopt.models.vehicle.QuarterCar`, else SuspoptError (the
    validator of the quarter car's own kernels: :mod:`suspopt.spectra.kernel`)."""
    if not isinstance(qc, QuarterCar):
        raise SuspoptError(f"{name} must be a QuarterCar (e.g. reference_car().corner("
                           f"'front')), got {type(qc).__name__}")
    return qc


def check_output(output: str) -> str:
    """Return ``output`` if it is a known output name, else raise :class:`SuspoptError`."""
    if not isinstance(output, str) or output not in OUTPUTS:
        raise SuspoptError(f"output = {output!r} is not known; allowed: {', '.join(OUTPUTS)}")
    return output


def transfer_function(qc: QuarterCar, s, output: str, speed=None):
    """Closed-form H(s) of ``output`` per unit road displacement, for complex ``s``.

    Pure ``jax.numpy``; broadcasts ``qc``'s fields against ``s`` (put the
    frequency axis last yourself).  See the module docstring for the formulas
    (derived from the report's Eq. 12 and 19-22).

    Parameters
    ----------
    qc : QuarterCar or HalfCar
        Parameters [SI]; fields may be arrays already shaped to broadcast with ``s``.
        A HalfCar's H(s) is :meth:`suspopt.models.half_car.HalfCar.transfer_function`.
    s : complex array
        Laplace variable [rad/s]; ``1j * omega`` for the frequency response.
    output : str
        One of :data:`OUTPUTS` (a HalfCar: :data:`suspopt.models.half_car.HALF_CAR_OUTPUTS`).
    speed : float, optional
        Vehicle speed v [m/s], > 0: required for a HalfCar (its rear wheels meet
        the road L / v later, a factor exp(-s L / v)); a quarter car has no delay
        and ignores it.

    Returns
    -------
    complex array
        H(s): [1/s^2] for sprung_accel (m/s^2 per m), [-] for displacements and
        travel, [N/m] for tyre_force.
    """
    own = model_method(qc, "transfer_function")
    if own is not None:
        if speed is None:
            raise SuspoptError("transfer_function of a HalfCar needs speed [m/s]: its rear "
                               "wheels meet the road wheelbase / speed later (a factor "
                               "exp(-s L / v) in H(s)); give speed=...")
        return own(s, output, speed)
    m_s, m_u = qc.sprung_mass, qc.unsprung_mass
    P = qc.spring_stiffness + qc.damping * s
    T = qc.tyre_stiffness + qc.tyre_damping * s
    s2 = s * s
    delta = m_s * m_u * s2 * s2 + ((m_s + m_u) * P + m_s * T) * s2 + T * P
    if output == "sprung_accel":
        num = s2 * T * P
    elif output == "travel":
        num = m_s * s2 * T
    elif output == "tyre_force":
        num = s2 * T * (m_s * m_u * s2 + (m_s + m_u) * P)
    elif output == "sprung_disp":
        num = T * P
    elif output == "unsprung_disp":
        num = T * (m_s * s2 + P)
    else:
        check_output(output)
    return num / delta


def gain_squared(qc: QuarterCar, omega, outputs):
    """|H(j omega)|^2 of several outputs in real arithmetic (one shared denominator).

    The same closed form as :func:`transfer_function`, evaluated on the
    imaginary axis without complex numbers.  With x = omega^2, P = c_s + j d_s omega,
    T = c_t + j d_t omega::

        Re Delta = m_s m_u x^2 - ((m_s + m_u) c_s + m_s c_t + d_t d_s) x + c_t c_s
        Im Delta = omega (c_t d_s + d_t c_s - ((m_s + m_u) d_s + m_s d_t) x)
        |T|^2 = c_t^2 + d_t^2 x,   |P|^2 = c_s^2 + d_s^2 x

        sprung_accel   x^2 |T|^2 |P|^2 / |Delta|^2
        travel         m_s^2 x^2 |T|^2 / |Delta|^2
        tyre_force     x^2 |T|^2 (((m_s + m_u) c_s - m_s m_u x)^2 + (m_s + m_u)^2 d_s^2 x)
                       / |Delta|^2
        sprung_disp    |T|^2 |P|^2 / |Delta|^2
        unsprung_disp  |T|^2 ((c_s - m_s x)^2 + d_s^2 x) / |Delta|^2

    Pure ``jax.numpy`` and differentiable; about three times cheaper than
    ``abs(transfer_function(qc, 1j * omega, name))**2``, which it equals to
    rounding.

    Parameters
    ----------
    qc : QuarterCar
        Parameters [SI]; fields already shaped to broadcast with ``omega``
        (put the frequency axis last yourself).
    omega : array
        Angular frequency [rad/s].
    outputs : sequence of str
        Names from :data:`OUTPUTS`.

    Returns
    -------
    tuple of arrays
        |H|^2 per output, in the order of ``outputs`` (units: the squares of
        those of :func:`transfer_function`).
    """
    m_s, m_u = qc.sprung_mass, qc.unsprung_mass
    c_s, d_s = qc.spring_stiffness, qc.damping
    c_t, d_t = qc.tyre_stiffness, qc.tyre_damping
    x = omega * omega
    m_sum = m_s + m_u
    m_prod = m_s * m_u
    inv = inverse_delta_squared(qc, x)
    t2 = c_t * c_t + d_t * d_t * x
    out = []
    for name in outputs:
        if name == "sprung_accel":
            g = (x * x) * t2 * (c_s * c_s + d_s * d_s * x)
        elif name == "travel":
            g = (m_s * m_s) * (x * x) * t2
        elif name == "tyre_force":
            k = m_sum * c_s - m_prod * x
            g = (x * x) * t2 * (k * k + (m_sum * m_sum) * (d_s * d_s) * x)
        elif name == "sprung_disp":
            g = t2 * (c_s * c_s + d_s * d_s * x)
        elif name == "unsprung_disp":
            k = c_s - m_s * x
            g = t2 * (k * k + d_s * d_s * x)
        else:
            check_output(name)
        out.append(g * inv)
    return tuple(out)


#: Number of coefficients a_j of each output's numerator N_y(x) (:func:`gain_numerator`).
NUMERATOR_TERMS = {"sprung_accel": 2, "sprung_disp": 2, "travel": 1, "tyre_force": 3,
                   "unsprung_disp": 3}


def inverse_delta_squared(qc: QuarterCar, x):
    """1 / |Delta(j omega)|^2 in real arithmetic, with x = omega^2 [rad^2/s^2].

    Re and Im of the characteristic polynomial as in :func:`gain_squared`
    (the report's Eqs. 19-22 in real form).  Units [(N/m)^-4]; array-library
    agnostic (numpy or jax), broadcasting ``qc``'s fields with ``x``.
    """
    m_s, m_u = qc.sprung_mass, qc.unsprung_mass
    c_s, d_s = qc.spring_stiffness, qc.damping
    c_t, d_t = qc.tyre_stiffness, qc.tyre_damping
    re = (m_s * m_u * x - ((m_s + m_u) * c_s + m_s * c_t + d_t * d_s)) * x + c_t * c_s
    im = c_t * d_s + d_t * c_s - ((m_s + m_u) * d_s + m_s * d_t) * x
    return 1.0 / (re * re + x * (im * im))


def gain_node_factor(tyre_stiffness, tyre_damping, x, output: str):
    """The factor n_y(x) of |H_y|^2 that involves only the tyre (c_t, d_t).

    From :func:`gain_squared`, with |T|^2 = c_t^2 + d_t^2 x: n = x^2 |T|^2 for
    sprung_accel, tyre_force and travel, n = |T|^2 for the displacements.  So
    |H_y|^2 = n_y(x) N_y(x) / |Delta|^2 (:func:`gain_numerator`).
    """
    t2 = tyre_stiffness * tyre_stiffness + tyre_damping * tyre_damping * x
    return t2 if output in ("sprung_disp", "unsprung_disp") else x * x * t2


def gain_numerator(qc: QuarterCar, output: str) -> list:
    """Coefficients a_j of N_y(x) = sum_j a_j x^j, with |H_y|^2 = n_y(x) N_y(x) / |Delta|^2.

    From :func:`gain_squared` (the report's Eqs. 19-22 in real form), with
    M = m_s + m_u, m = m_s m_u::

        sprung_accel, sprung_disp   c_s^2 + d_s^2 x                   (|P|^2)
        travel                      m_s^2
        tyre_force                  (M c_s - m x)^2 + M^2 d_s^2 x
        unsprung_disp               (c_s - m_s x)^2 + d_s^2 x

    so that a mean square is sum_j a_j S_j with the design's moments
    S_j = sum_i x_i^j n_y(x_i) q_i / |Delta(j omega_i)|^2 (q_i: road PSD times
    quadrature weight): one division per design and node, and one matrix
    product serve every output.  Returns a list of ``NUMERATOR_TERMS[output]``
    arrays shaped like ``qc``'s fields.
    """
    check_output(output)
    m_s, m_u = qc.sprung_mass, qc.unsprung_mass
    c_s, d_s = qc.spring_stiffness, qc.damping
    if output in ("sprung_accel", "sprung_disp"):
        return [c_s * c_s, d_s * d_s]
    if output == "travel":
        return [m_s * m_s]
    if output == "tyre_force":
        big, small = m_s + m_u, m_s * m_u
        return [big * big * c_s * c_s, big * big * d_s * d_s - 2 * big * small * c_s,
                small * small]
    return [c_s * c_s, d_s * d_s - 2 * m_s * c_s, m_s * m_s]  # unsprung_disp


def moment_columns(q, x, output: str) -> list:
    """The moment weights q x^j, j = 0 .. NUMERATOR_TERMS[output] - 1, of one output.

    ``q`` is the per-node weight of the output (node factor n_y(x) times road
    PSD, quadrature weight and any |W|^2), ``x`` = omega^2 [rad^2/s^2]
    broadcastable against it.  The moments S_j = sum_i q_i x_i^j / |Delta_i|^2
    combine with :func:`gain_numerator`'s coefficients as
    E[y^2] = sum_j a_j S_j (:func:`combine_moments`).  Array-library agnostic.
    """
    return [q * x ** j if j else q for j in range(NUMERATOR_TERMS[output])]


def combine_moments(coefficients, moments):
    """E[y^2] = sum_j a_j S_j: :func:`gain_numerator`'s coefficients times the moments.

    ``coefficients`` and ``moments`` are sequences of one length (numpy or jax
    arrays broadcasting together); the sum runs in the order j = 0, 1, ...
    """
    acc = 0.0
    for a, m in zip(coefficients, moments, strict=True):
        acc = acc + a * m
    return acc


def _expand(qc: QuarterCar, extra_dims: int) -> QuarterCar:
    """Append ``extra_dims`` singleton axes to every field (for a trailing frequency axis)."""
    def ex(x):
        x = jnp.asarray(x)
        return x.reshape(x.shape + (1,) * extra_dims)
    return jax.tree_util.tree_map(ex, qc)


@functools.partial(jit, static_argnames="output")
def _frequency_response(qc, omega, output):
    qc = _expand(qc, omega.ndim)
    return transfer_function(qc, 1j * omega, output)


@x64
def frequency_response(qc: QuarterCar, f_hz, output: str):
    """Frequency response H(j omega) of ``output`` to road displacement, closed form.

    Evaluates the polynomial ratio of :func:`transfer_function` at
    s = j 2 pi f (no matrix inverse per frequency), jitted and batched.

    Parameters
    ----------
    qc : QuarterCar
        Parameters [SI]; any field may be an array (a batch).
    f_hz : array_like
        Frequencies [Hz].
    output : str
        "sprung_accel", "travel", "tyre_force", "sprung_disp" or "unsprung_disp".

    Returns
    -------
    complex ndarray, shape ``qc.shape + np.shape(f_hz)``
        H(j omega) [output unit per m of road displacement] (complex128).
    """
    check_output(output)
    omega = jnp.asarray(2.0 * np.pi * np.asarray(f_hz, dtype=np.float64))  # host: no compile
    return np.asarray(_frequency_response(qc, omega, output))


def _scalar_params(qc: QuarterCar) -> dict[str, float]:
    if qc.shape != ():
        raise SuspoptError(f"state_space needs one design, got a batch of shape {qc.shape}; "
                           "index the batch first")
    return {n: float(getattr(qc, n)) for n in QuarterCar.field_names()}


def state_space(qc: QuarterCar, output: str):
    """State-space matrices (A, B, C, D) of one corner, state [z_u, z_s, z_u', z_s'].

    The report's Eq. 12 (A, B) and Eqs. 20-22 (C, D), with the state order of
    its code, x = [z_u, z_s, z_u', z_s'] (the text of Eq. 12 lists another).

    Tyre damping: with d_t = 0 the input is u = z_r and B, D have one column,
    exactly as in the report.  With d_t > 0 the road velocity enters the
    unsprung mass's equation (d_t z_r') and, for ``tyre_force``, the output
    directly; it is handled exactly by a second input: u = [z_r, z_r'],
    B[2] = [c_t/m_u, d_t/m_u], A[2,2] = -(d_s + d_t)/m_u and D = [.., d_t] for
    the tyre force.  Then H(s) = (C (sI - A)^-1 B + D) @ [1, s]^T.

    A :class:`~suspopt.models.half_car.HalfCar` gets its own
    (:meth:`suspopt.models.half_car.HalfCar.state_space`: state [q, q'], inputs the road
    under each axle, ``output`` one of its outputs).

    Parameters
    ----------
    qc : QuarterCar or HalfCar
        One design (scalar fields) [SI].
    output : str
        One of :data:`OUTPUTS` (a HalfCar: :data:`suspopt.models.half_car.HALF_CAR_OUTPUTS`).

    Returns
    -------
    A : ndarray (4, 4)
    B : ndarray (4, 1) or (4, 2)
    C : ndarray (1, 4)
    D : ndarray (1, 1) or (1, 2)
    """
    own = model_method(qc, "state_space")
    if own is not None:
        return own(output)
    check_output(output)
    p = _scalar_params(qc)
    m_s, m_u, c_s, d_s = p["sprung_mass"], p["unsprung_mass"], p["spring_stiffness"], p["damping"]
    c_t, d_t = p["tyre_stiffness"], p["tyre_damping"]
    A = np.array([
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
        [-(c_t + c_s) / m_u, c_s / m_u, -(d_s + d_t) / m_u, d_s / m_u],
        [c_s / m_s, -c_s / m_s, d_s / m_s, -d_s / m_s],
    ])
    two_inputs = d_t != 0.0
    B = np.zeros((4, 2 if two_inputs else 1))
    B[2, 0] = c_t / m_u
    if two_inputs:
        B[2, 1] = d_t / m_u
    D = np.zeros((1, B.shape[1]))
    if output == "sprung_accel":
        C = A[3:4, :].copy()
    elif output == "travel":
        C = np.array([[1.0, -1.0, 0.0, 0.0]])
    elif output == "tyre_force":
        C = np.array([[-c_t, 0.0, -d_t, 0.0]])
        D[0, 0] = c_t
        if two_inputs:
            D[0, 1] = d_t
    elif output == "sprung_disp":
        C = np.array([[0.0, 1.0, 0.0, 0.0]])
    else:  # unsprung_disp
        C = np.array([[1.0, 0.0, 0.0, 0.0]])
    return A, B, C, D


def natural_frequencies(qc: QuarterCar) -> dict:
    """Uncoupled bounce and wheel-hop natural frequencies (the report's Eqs. 23-24).

    omega_bounce = sqrt( (1 / (1/c_s + 1/c_t)) / m_s )   (springs in series)
    omega_hop    = sqrt( (c_s + c_t) / m_u )             (springs in parallel)

    A :class:`~suspopt.models.half_car.HalfCar`'s modes couple, so it gets the exact
    undamped natural frequencies of its modes by name
    (:meth:`suspopt.models.half_car.HalfCar.natural_frequencies`: ``heave_hz``,
    ``pitch_hz``, ``front_hop_hz``, ``rear_hop_hz`` and, with a compliant seat,
    ``seat_hz``).

    Parameters
    ----------
    qc : QuarterCar or HalfCar
        Parameters [SI]; may be a batch.

    Returns
    -------
    dict
        ``{"bounce_hz": f_b, "hop_hz": f_h}`` [Hz], floats or arrays of ``qc.shape``.
    """
    own = model_method(qc, "natural_frequencies")
    if own is not None:
        return own()
    c_s = np.asarray(qc.spring_stiffness, dtype=float)
    c_t = np.asarray(qc.tyre_stiffness, dtype=float)
    m_s = np.asarray(qc.sprung_mass, dtype=float)
    m_u = np.asarray(qc.unsprung_mass, dtype=float)
    bounce = np.sqrt((1.0 / (1.0 / c_s + 1.0 / c_t)) / m_s) / (2 * np.pi)
    hop = np.sqrt((c_s + c_t) / m_u) / (2 * np.pi)
    shape = qc.shape
    bounce, hop = np.broadcast_to(bounce, shape), np.broadcast_to(hop, shape)
    if shape == ():
        return {"bounce_hz": float(bounce), "hop_hz": float(hop)}
    return {"bounce_hz": np.array(bounce), "hop_hz": np.array(hop)}


def _system_matrix(qc: QuarterCar) -> np.ndarray:
    """A of Eq. 12 (with tyre damping) for every design in the batch: shape (..., 4, 4)."""
    b = qc.broadcast()
    m_s, m_u, c_s, d_s = b.sprung_mass, b.unsprung_mass, b.spring_stiffness, b.damping
    c_t, d_t = b.tyre_stiffness, b.tyre_damping
    A = np.zeros(qc.shape + (4, 4))
    A[..., 0, 2] = 1.0
    A[..., 1, 3] = 1.0
    A[..., 2, 0] = -(c_t + c_s) / m_u
    A[..., 2, 1] = c_s / m_u
    A[..., 2, 2] = -(d_s + d_t) / m_u
    A[..., 2, 3] = d_s / m_u
    A[..., 3, 0] = c_s / m_s
    A[..., 3, 1] = -c_s / m_s
    A[..., 3, 2] = d_s / m_s
    A[..., 3, 3] = -d_s / m_s
    return A


def modes(qc: QuarterCar) -> dict:
    """Exact modal data from the eigenvalues lambda of A (the report's Eq. 12).

    For a complex pair lambda = -zeta omega_n +- j omega_d: natural frequency
    omega_n = |lambda|, damped frequency omega_d = |Im lambda|, damping ratio
    zeta = -Re(lambda) / |lambda|.  An overdamped mode (two real eigenvalues
    lambda_1, lambda_2) has omega_n = sqrt(lambda_1 lambda_2),
    zeta = -(lambda_1 + lambda_2) / (2 omega_n) > 1 and omega_d = 0.  The mode
    of lower omega_n is "bounce", the other "hop".

    A :class:`~suspopt.models.half_car.HalfCar` gets its heave, pitch, wheel-hop and seat
    modes (:func:`suspopt.models.half_car_modes.half_car_modes`).

    Parameters
    ----------
    qc : QuarterCar or HalfCar
        Parameters [SI]; may be a batch.

    Returns
    -------
    dict
        ``{"bounce": {"natural_hz", "damped_hz", "damping_ratio"}, "hop": {...}}``;
        frequencies [Hz], ratio [-]; floats, or arrays of ``qc.shape``.
    """
    own = model_method(qc, "modes")
    if own is not None:
        return own()
    lam = np.linalg.eigvals(_system_matrix(qc))  # (..., 4)
    flat = lam.reshape(-1, 4)
    out = np.zeros((flat.shape[0], 2, 3))  # (design, mode, [wn, wd, zeta])
    for i, ev in enumerate(flat):
        pairs = []
        upper = sorted([e for e in ev if e.imag > 1e-9 * abs(e)], key=abs)
        real = sorted([e.real for e in ev if abs(e.imag) <= 1e-9 * abs(e)])
        for e in upper:
            wn = abs(e)
            pairs.append((wn, abs(e.imag), -e.real / wn))
        for j in range(0, len(real) - 1, 2):
            l1, l2 = real[j], real[j + 1]
            wn = np.sqrt(l1 * l2)
            pairs.append((wn, 0.0, -(l1 + l2) / (2 * wn)))
        pairs.sort(key=lambda t: t[0])
        out[i] = np.array(pairs[:2])
    out = out.reshape(qc.shape + (2, 3)) / np.array([2 * np.pi, 2 * np.pi, 1.0])
    result = {}
    for k, name in enumerate(("bounce", "hop")):
        vals = out[..., k, :]
        if qc.shape == ():
            result[name] = {"natural_hz": float(vals[0]), "damped_hz": float(vals[1]),
                            "damping_ratio": float(vals[2])}
        else:
            result[name] = {"natural_hz": vals[..., 0], "damped_hz": vals[..., 1],
                            "damping_ratio": vals[..., 2]}
    return result
