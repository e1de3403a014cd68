"""Exact modes (poles) of the models' characteristic polynomials, for the resolution checks.

A mean square is integrated on a rule of fixed nodes; whether the rule resolves a
design's resonance peaks, and whether they lie inside its band, is decided from
the exact poles of the characteristic polynomial Delta(s) of the design (issue 16,
section 3.1: the uncoupled estimates of the report's Eqs. 23-24 miss the peak of a
stiff damper that locks the suspension, where the whole corner bounces on the tyre).

A *mode* is a quadratic factor s^2 + 2 zeta omega_n s + omega_n^2 of Delta: a complex
pole pair p, conj(p) (omega_n = |p|, zeta = -Re p / |p| < 1), or two real poles
l_1, l_2 paired in order of magnitude (omega_n = sqrt(l_1 l_2),
zeta = -(l_1 + l_2) / (2 omega_n) >= 1), as :func:`suspopt.models.quarter_car.modes` names
them.

* :func:`quartic_modes` factors the quarter car's quartic Delta in closed form
  (Ferrari's method on the balanced polynomial, the resolvent cubic's largest real
  root, then Bairstow's Newton step on each factor), array-library agnostic, so the
  checks run inside the jitted kernels (sweep blocks, :func:`suspopt.rms`'s fast
  path) at a few hundred flops a design; a factorisation whose componentwise
  backward error exceeds :data:`FACTOR_TOLERANCE` is reported as not converged (the
  caller treats the design as flagged and classifies it on the host).
* :func:`quarter_car_undamped` gives the coupled undamped natural frequencies
  (closed form), which say whether the band holds the modes (a soft spring puts the
  bounce below it whatever the damping).
* :func:`modes_of_poles` pairs the poles of any degree (numpy; the half car's
  companion-matrix eigenvalues, :mod:`suspopt.spectra.polynomial_resolution`).

References: Abramowitz & Stegun, Handbook of Mathematical Functions, 1964, 3.8.2-3.8.3
(the cubic and the quartic's resolvent cubic); Press et al., Numerical Recipes, 3rd ed.,
2007, sec. 9.5 (Bairstow's method).
"""

from __future__ import annotations

import numpy as np

__all__ = ["quarter_car_delta", "quartic_modes", "modes_of_poles", "quarter_car_undamped",
           "mode_estimates",
           "FACTOR_TOLERANCE"]

#: Largest componentwise backward error [-] of a factorisation that :func:`quartic_modes`
#: calls converged (measured: <= 1e-15 over the whole QuarterCar range box).
FACTOR_TOLERANCE = 1e-9

_BAIRSTOW_STEPS = 2


def quarter_car_delta(qc) -> tuple:
    """(a_0, ..., a_4) of the quarter car's Delta(s) = sum_k a_k s^k (the report's Eqs. 19-22).

    Delta(s) = m_s m_u s^4 + ((m_s + m_u) d_s + m_s d_t) s^3
    + ((m_s + m_u) c_s + m_s c_t + d_s d_t) s^2 + (c_t d_s + d_t c_s) s + c_s c_t,
    the denominator of every transfer function (:func:`suspopt.models.quarter_car.gain_squared`
    in real form).  Units [N^2/m^2 s^k]; broadcasts the fields; numpy or jax.
    """
    m_s, m_u = qc.sprung_mass, qc.unsprung_mass
    c_s, d_s, c_t, d_t = qc.spring_stiffness, qc.damping, qc.tyre_stiffness, qc.tyre_damping
    big = m_s + m_u
    return (c_s * c_t, c_t * d_s + d_t * c_s, big * c_s + m_s * c_t + d_s * d_t,
            big * d_s + m_s * d_t, m_s * m_u)


def mode_estimates(qc, xp=np):
    """Uncoupled bounce and wheel-hop modes: ((omega_b, zeta_b), (omega_h, zeta_h)) [rad/s, -].

    The report's Eqs. 23-24 for the frequencies, with the damping of each
    uncoupled oscillator: bounce is m_s on the suspension (c_s, d_s) in series
    with the tyre (c_t, d_t), whose effective damping for light damping is
    d_b = d_s (c_t / (c_s + c_t))^2 + d_t (c_s / (c_s + c_t))^2; hop is m_u on
    both in parallel::

        omega_b = sqrt(k_b / m_s), k_b = c_s c_t / (c_s + c_t),  zeta_b = d_b / (2 sqrt(k_b m_s))
        omega_h = sqrt((c_s + c_t) / m_u),  zeta_h = (d_s + d_t) / (2 sqrt((c_s + c_t) m_u))

    Array-library agnostic (``xp`` is numpy or jax.numpy); broadcasts the fields.
    Estimates only: the resolution checks use the exact modes (:mod:`suspopt.spectra.poles`),
    since coupling moves them far (a 1e6 Ns/m damper: bounce zeta 0.0047 exactly,
    estimate 105).
    """
    m_s, m_u = qc.sprung_mass, qc.unsprung_mass
    c_s, d_s, c_t, d_t = qc.spring_stiffness, qc.damping, qc.tyre_stiffness, qc.tyre_damping
    c = c_s + c_t
    k_b = c_s * c_t / c
    d_b = d_s * (c_t / c) ** 2 + d_t * (c_s / c) ** 2
    bounce = (xp.sqrt(k_b / m_s), d_b / (2 * xp.sqrt(k_b * m_s)))
    hop = (xp.sqrt(c / m_u), (d_s + d_t) / (2 * xp.sqrt(c * m_u)))
    return bounce, hop


def quarter_car_undamped(qc, xp=np) -> tuple:
    """(omega_1, omega_2) [rad/s], omega_1 <= omega_2: the coupled quarter car's undamped
    natural frequencies (d_s = d_t = 0; exact, not the uncoupled Eqs. 23-24).

    They are where the springs and masses put the modes whatever the damping: the roots
    x = omega^2 of m_s m_u x^2 - ((m_s + m_u) c_s + m_s c_t) x + c_s c_t = 0 (Delta of
    :func:`quarter_car_delta` at zero damping), x_2 = (b + sqrt(b^2 - 4 a c)) / (2 a) and
    x_1 = c / (a x_2) (no cancellation; b^2 - 4 a c >= 0 for these symmetric systems).
    Broadcasts the fields; numpy or jax.
    """
    m_s, m_u, c_s, c_t = qc.sprung_mass, qc.unsprung_mass, qc.spring_stiffness, qc.tyre_stiffness
    a, b, c = m_s * m_u, (m_s + m_u) * c_s + m_s * c_t, c_s * c_t
    high = (b + xp.sqrt(xp.maximum(b * b - 4.0 * a * c, 0.0))) / (2.0 * a)
    return xp.sqrt(c / (a * high)), xp.sqrt(high)


def _resolvent_root(A, B, C, xp):
    """Largest real root y of y^3 - B y^2 + (A C - 4) y - (A^2 - 4 B + C^2) = 0 (the
    resolvent of t^4 + A t^3 + B t^2 + C t + 1), Cardano or the trigonometric form, then
    two Newton steps."""
    e2, e1, e0 = -B, A * C - 4.0, -(A * A - 4.0 * B + C * C)
    p = e1 - e2 * e2 / 3.0
    # cubes as products (jax's integer_pow does the same): numpy's x ** 3 of a negative x
    # takes libm's scalar pow, ~20x its vector loop's time
    q = 2.0 * (e2 * e2 * e2) / 27.0 - e2 * e1 / 3.0 + e0
    p3 = p / 3.0
    disc = (0.5 * q) ** 2 + p3 * p3 * p3
    sq = xp.sqrt(xp.maximum(disc, 0.0))
    u = xp.cbrt(-0.5 * q - xp.where(q >= 0, sq, -sq))
    one = xp.where(u != 0, u - p / (3.0 * xp.where(u != 0, u, 1.0)), 0.0)
    r = xp.sqrt(xp.maximum(-p / 3.0, 0.0))
    arg = xp.clip(-q / (2.0 * xp.where(r > 0, r, 1.0) ** 3), -1.0, 1.0)
    three = 2.0 * r * xp.cos(xp.arccos(arg) / 3.0)
    y = xp.where(disc > 0, one, three) - e2 / 3.0
    for _ in range(2):
        f = ((y + e2) * y + e1) * y + e0
        fp = (3.0 * y + 2.0 * e2) * y + e1
        y = y - xp.where(fp != 0, f / xp.where(fp != 0, fp, 1.0), 0.0)
    return y


def _bairstow(coeffs, u, v, xp):
    """Newton steps for the factor t^2 + u t + v of the monic quartic ``coeffs`` (descending
    powers, 1 first): the remainder of the division vanishes at the factor."""
    for _ in range(_BAIRSTOW_STEPS):
        b = [coeffs[0], coeffs[1] - u * coeffs[0]]
        for k in range(2, 5):
            b.append(coeffs[k] - u * b[k - 1] - v * b[k - 2])
        c = [b[0], b[1] - u * b[0]]
        for k in range(2, 4):
            c.append(b[k] - u * c[k - 1] - v * c[k - 2])
        det = c[2] * c[2] - c[1] * c[3]
        safe = xp.where(det != 0, det, 1.0)
        du = xp.where(det != 0, (b[3] * c[2] - b[4] * c[1]) / safe, 0.0)
        dv = xp.where(det != 0, (b[4] * c[2] - b[3] * c[3]) / safe, 0.0)
        u, v = u + du, v + dv
    return u, v


def quartic_modes(coeffs, xp=np):
    """The two modes of a quartic Delta with a_4 > 0, a_0 > 0: ((omega_1, zeta_1),
    (omega_2, zeta_2), converged), omega_1 <= omega_2 [rad/s], zeta [-] (module docstring).

    ``coeffs`` = (a_0, ..., a_4) ascending (:func:`quarter_car_delta`), arrays that
    broadcast.  With s = sigma t, sigma = (a_0 / a_4)^(1/4), the monic balanced quartic
    t^4 + A t^3 + B t^2 + C t + 1 is (t^2 + A/2 t + y/2)^2 - (alpha t + beta)^2 for the
    resolvent's largest real root y (alpha^2 = A^2/4 - B + y, beta^2 = y^2/4 - 1,
    alpha beta = A y / 4 - C / 2), so its factors are t^2 + (A/2 -+ alpha) t + (y/2 -+ beta);
    each is polished by Bairstow's Newton step.  ``converged`` is False where the factors'
    product misses a coefficient by more than :data:`FACTOR_TOLERANCE` of its terms (or
    is not finite): there the modes are not to be trusted.  Array-library agnostic.
    """
    a0, a1, a2, a3, a4 = coeffs
    sigma = (a0 / a4) ** 0.25
    A, B, C = a3 / (a4 * sigma), a2 / (a4 * sigma * sigma), a1 / (a4 * sigma ** 3)
    y = _resolvent_root(A, B, C, xp)
    alpha2, beta2, prod = 0.25 * A * A - B + y, 0.25 * y * y - 1.0, 0.25 * A * y - 0.5 * C
    by_alpha = alpha2 >= beta2
    root_a, root_b = xp.sqrt(xp.maximum(alpha2, 0.0)), xp.sqrt(xp.maximum(beta2, 0.0))
    alpha = xp.where(by_alpha, root_a, xp.where(root_b > 0, prod / xp.where(root_b > 0, root_b,
                                                                               1.0), 0.0))
    beta = xp.where(by_alpha, xp.where(root_a > 0, prod / xp.where(root_a > 0, root_a, 1.0),
                                       0.0), root_b)
    # both factors polished at once, stacked on a new first axis (one array operation
    # each, not two: the same numbers, half the operations to dispatch or compile)
    desc = (1.0, A, B, C, 1.0)
    half_a, half_y = 0.5 * A, 0.5 * y
    u, v = _bairstow(desc, xp.stack(xp.broadcast_arrays(half_a - alpha, half_a + alpha)),
                     xp.stack(xp.broadcast_arrays(half_y - beta, half_y + beta)), xp)
    (u1, u2), (v1, v2) = u, v
    terms = ((u1 + u2, xp.abs(u1) + xp.abs(u2), A),
             (v1 + v2 + u1 * u2, xp.abs(v1) + xp.abs(v2) + xp.abs(u1 * u2), B),
             (u1 * v2 + u2 * v1, xp.abs(u1 * v2) + xp.abs(u2 * v1), C),
             (v1 * v2, xp.abs(v1 * v2), 1.0))
    ok = (v1 > 0) & (v2 > 0)
    for got, size, want in terms:
        ok = ok & (xp.abs(got - want) <= FACTOR_TOLERANCE * (size + xp.abs(want)))
    root = xp.sqrt(xp.where(v > 0, v, 1.0))
    omega, zeta = sigma * root, 0.5 * u / root                  # (2, ...): factor 1, 2
    low = omega[0] <= omega[1]
    first = (xp.where(low, omega[0], omega[1]), xp.where(low, zeta[0], zeta[1]))
    second = (xp.where(low, omega[1], omega[0]), xp.where(low, zeta[1], zeta[0]))
    return first, second, ok


def modes_of_poles(poles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(omega_n [rad/s], zeta [-]) of the modes of the poles (..., K), K even, each sorted
    by omega_n: complex pairs (the pole of positive imaginary part of each) and the real
    poles paired in order of magnitude (module docstring).  Shapes (..., K / 2); numpy,
    vectorised over the batch (the half car's flags run on every design of a sweep block).
    """
    poles = np.asarray(poles, dtype=np.complex128)
    k = poles.shape[-1]
    size = np.abs(poles)
    real = np.abs(poles.imag) <= 1e-9 * size
    upper = ~real & (poles.imag > 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        w_c = np.where(upper, size, np.nan)
        z_c = np.where(upper, -poles.real / size, np.nan)
        order = np.argsort(np.where(real, size, np.inf), axis=-1)
        re = np.take_along_axis(np.where(real, poles.real, np.nan), order, axis=-1)
        l1, l2 = re[..., 0::2], re[..., 1::2]
        w_r = np.sqrt(np.abs(l1 * l2))
        z_r = np.where(w_r > 0, -(l1 + l2) / (2 * w_r), np.inf)
    omega = np.concatenate([w_c, w_r], axis=-1)
    zeta = np.concatenate([z_c, np.where(np.isnan(w_r), np.nan, z_r)], axis=-1)
    pick = np.argsort(np.where(np.isnan(omega), np.inf, omega), axis=-1)[..., : k // 2]
    return np.take_along_axis(omega, pick, axis=-1), np.take_along_axis(zeta, pick, axis=-1)


#: Most Aberth-Ehrlich sweeps of :func:`polynomial_roots` (a batch stops when every root has
#: converged; measured 2026-12-21, 1024 designs of the seated quarter car's sextic: 14 from
#: :func:`pole_starts`, 17 from the unit circle, both over damping 800-8000 N s/m and over
#: a random box of all its fields).
ROOT_SWEEPS = 60

#: Relative step [-] below which a root of :func:`polynomial_roots` has converged (as has one
#: whose residual is at the rounding of the polynomial's terms).
ROOT_STEP = 1e-14

_EPS = float(np.finfo(np.float64).eps)

#: The designs of :func:`polynomial_roots` are padded to a multiple of this (all in XLA's
#: vector loops, whatever the batch size).
_LANES = 64


def _monic_product(z):
    """Ascending coefficients (..., N + 1) of prod_k (t - z_k) of the roots z (..., N) (jax).

    One multiplication by (t - z_k) a step of a ``fori_loop``, c <- shift(c) - z_k c on
    the fixed-length coefficient array (its trailing zeros keep the degree), so one
    loop body is compiled whatever N (unrolled, N^2 / 2 complex products: measured,
    :func:`polynomial_roots` of degree 10 compiled in 1.6 s CPU that way, 0.8 s this
    way; degree 6 about the same).  Only ``ok`` reads it: the roots are unchanged."""
    import jax
    import jax.numpy as jnp

    big = z.shape[-1]
    start = jnp.zeros(z.shape[:-1] + (big + 1,), z.dtype).at[..., 0].set(1.0)

    def times(k, c):
        zk = jax.lax.dynamic_index_in_dim(z, k, axis=-1)                    # (..., 1)
        return jnp.concatenate([jnp.zeros_like(c[..., :1]), c[..., :-1]], axis=-1) - zk * c

    return jax.lax.fori_loop(0, big, times, start)


def polynomial_roots(coeffs, start=None):
    """The roots (..., N) of real polynomials sum_k a_k s^k, ascending ``coeffs`` (..., N + 1)
    with a_N != 0 and a_0 != 0, and whether each factorisation is trusted (jax, jit-able).

    Aberth-Ehrlich simultaneous iteration (Aberth, *Math. Comp.* 27, 1973, 339-344; Bini,
    *Numer. Algorithms* 13, 1996, 179-200), z_i <- z_i - w_i with
    w_i = (p / p')(z_i) / (1 - (p / p')(z_i) sum_(j != i) 1 / (z_i - z_j)), on the balanced
    polynomial of t = s / sigma, sigma = |a_0 / a_N|^(1/N), from N points on the unit
    circle (offset from the real axis: a real polynomial's conjugate symmetry would hold
    the iterates), or from ``start`` (..., N) complex, distinct and not conjugate-symmetric
    (:func:`pole_starts`: fewer sweeps where they are near the roots) [s].  Sweeps until
    every step is below :data:`ROOT_STEP` of its root (at most :data:`ROOT_SWEEPS`).
    ``ok`` is the componentwise backward error of prod (t - z_k) against the balanced
    coefficients within :data:`FACTOR_TOLERANCE` of the terms prod (t + |z_k|) (the test
    of :func:`quartic_modes`): where False the roots are not to be trusted (the caller
    computes them otherwise).  Complex (..., N), bool (...,).
    """
    import jax
    import jax.numpy as jnp

    big = coeffs.shape[-1] - 1
    batch = coeffs.shape[:-1]
    # the designs on the last axis (B): every array below is (roots..., B), each operation
    # one loop over the designs (with them in front, loops over N or N x N entries)
    c = jnp.moveaxis(jnp.reshape(coeffs, (-1, big + 1)), 0, -1)           # (N + 1, B)
    designs = c.shape[-1]

    def lanes(a):           # padded (copies of the last design): every design in XLA's
        # vector loop, so that its roots do not depend on the batch size (a remainder
        # loop rounds differently)
        return jnp.pad(a, ((0, 0), (0, -designs % _LANES)), mode="edge")

    c = lanes(c)
    lead, const = c[big], c[0]
    sigma = (jnp.abs(const) / jnp.abs(lead)) ** (1.0 / big)
    sigma = jnp.where((sigma > 0) & jnp.isfinite(sigma), sigma, 1.0)
    b = [(c[k] / (lead * sigma ** (big - k)))[None] for k in range(big + 1)]
    babs = [jnp.abs(x) for x in b]
    angle = 2 * np.pi * np.arange(big) / big + 0.4
    shape = (big, c.shape[-1])
    if start is None:
        start = (jnp.broadcast_to(jnp.cos(angle)[:, None], shape),
                 jnp.broadcast_to(jnp.sin(angle)[:, None], shape))
    else:
        z0 = lanes(jnp.moveaxis(jnp.reshape(start, (-1, big)), 0, -1)) / sigma   # (N, B)
        start = (z0.real, z0.imag)

    def sweep(state):
        (zr, zi), _live, count = state
        pr, pi_ = jnp.ones(shape), jnp.zeros(shape)
        dr, di = jnp.zeros(shape), jnp.zeros(shape)
        r = jnp.sqrt(zr * zr + zi * zi)
        size = jnp.ones(shape)
        for k in range(big - 1, -1, -1):          # Horner for p and p' (real pairs)
            dr, di = dr * zr - di * zi + pr, dr * zi + di * zr + pi_
            pr, pi_ = pr * zr - pi_ * zi + b[k], pr * zi + pi_ * zr
            size = size * r + babs[k]
        den = dr * dr + di * di
        den = jnp.where(den > 0, den, 1.0)
        qr, qi = (pr * dr + pi_ * di) / den, (pi_ * dr - pr * di) / den          # p / p'
        sr, si = _pair_sums(zr, zi)                                        # sum 1 / (z_i - z_j)
        tr, ti = 1.0 - (qr * sr - qi * si), -(qr * si + qi * sr)
        t2 = tr * tr + ti * ti
        t2 = jnp.where(t2 > 0, t2, 1.0)
        wr, wi = (qr * tr + qi * ti) / t2, (qi * tr - qr * ti) / t2
        # a root whose residual is at the rounding of p's terms, or whose step is below
        # ROOT_STEP of it, has converged: it stays
        done = (jnp.sqrt(pr * pr + pi_ * pi_) <= 8 * _EPS * size) | (
            jnp.sqrt(wr * wr + wi * wi) <= ROOT_STEP * r)
        keep = ~done & jnp.isfinite(wr) & jnp.isfinite(wi)
        return (zr - jnp.where(keep, wr, 0.0), zi - jnp.where(keep, wi, 0.0)), \
            jnp.any(~done), count + 1

    def going(state):
        _z, live, count = state
        return live & (count < ROOT_SWEEPS)

    (zr, zi), _live, _count = jax.lax.while_loop(going, sweep, (start, True, 0))
    z = (zr + 1j * zi).T[:designs]                                         # (B, N)
    b, sigma = [x[:, :designs] for x in b], sigma[:designs]
    got, size = _monic_product(jnp.stack([z, -jnp.abs(z).astype(z.dtype)]))
    want = jnp.concatenate(b, axis=0).T
    err = jnp.abs(got - want)
    ok = jnp.all(err <= FACTOR_TOLERANCE * (jnp.abs(size) + jnp.abs(want)), axis=-1)
    ok = ok & jnp.all(jnp.isfinite(z), axis=-1)
    z = sigma[:, None] * z
    return z.reshape(batch + (big,)), ok.reshape(batch)


def _pair_sums(zr, zi):
    """(Re, Im) (N, B) of sum_(j != i) 1 / (z_i - z_j) for each root z_i = zr_i + j zi_i of
    each design (lane): over the shifts d = 1 .. N - 1 of the roots along their axis,
    z_i - z_(i - d), each a (N, B) array (N - 1 elementwise terms, no (N, N, B)
    intermediates; the shifts N - d are the shifts d negated and rolled, exactly)."""
    import jax.numpy as jnp

    big = zr.shape[0]
    terms = {}
    for d in range(1, big // 2 + 1):
        er, ei = zr - jnp.roll(zr, d, axis=0), zi - jnp.roll(zi, d, axis=0)
        e2 = er * er + ei * ei
        terms[d] = (er / e2, ei / e2)
        if big - d != d:                        # 1 / (z_i - z_(i + d)) = -that of row i + d
            terms[big - d] = tuple(-jnp.roll(t, -d, axis=0) for t in terms[d])
    sr = sum(terms[d][0] for d in range(1, big))
    si = -sum(terms[d][1] for d in range(1, big))
    return sr, si


def pole_starts(free):
    """Starting points (..., 2n) of :func:`polynomial_roots` for the poles of a model from
    its undamped natural frequencies ``free`` (..., n) [rad/s] (jax): a lightly damped
    mode's pole pair lies near +-j omega_0, so each omega_0 gives one point in each
    quadrant of the left half-plane, at angles pi/2 + 0.35 and -(pi/2 + 0.55) rad and
    radii omega_0 and 1.07 omega_0 (not conjugate-symmetric: symmetric iterates could not
    split into two real poles), each radius times 1 + 0.01 k (distinct where frequencies
    coincide); a zero frequency (a free body) takes 1e-3 of the largest.  Measured on
    the seated quarter car (1024 designs, damping 800-8000 N s/m): every root converged
    in 14 sweeps instead of 17 from the unit circle (:data:`ROOT_SWEEPS`)."""
    import jax.numpy as jnp

    n = free.shape[-1]
    top = jnp.max(free, axis=-1, keepdims=True)
    r = jnp.maximum(free, 1e-3 * top)
    r = jnp.where(r > 0, r, 1.0) * (1.0 + 0.01 * jnp.arange(n))
    return jnp.concatenate([r * np.exp(1j * (np.pi / 2 + 0.35)),
                            1.07 * r * np.exp(-1j * (np.pi / 2 + 0.55))], axis=-1)


__all__ += ["polynomial_roots", "pole_starts", "ROOT_SWEEPS", "ROOT_STEP"]
