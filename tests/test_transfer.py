"""The transfer-polynomial path of the engine against a per-frequency solve and eigenvalues.

The oracle of H is numpy's solve of (M s^2 + C s + K) q = (K_r + s C_r) at each node
(independent code); of the poles, numpy's eigenvalues of the state matrix.
"""

import jax
import jax.numpy as jnp
import numpy as np
from scipy.optimize import linear_sum_assignment
from test_engine_any_model import FIELDS, seated_quarter_car

import suspopt as so
from suspopt.models.linear import LinearModel, Wheel
from suspopt.spectra import engine, modal, poles, transfer

ROAD = so.PowerLawRoad(severity=10e-6, waviness=2.5)
BOX = {"sprung_mass": (200.0, 800.0), "unsprung_mass": (20.0, 80.0),
       "spring_stiffness": (1e4, 1e5), "damping": (100.0, 2e4), "tyre_stiffness": (1e5, 5e5),
       "seat_mass": (40.0, 150.0), "seat_stiffness": (1e4, 2e5), "seat_damping": (50.0, 5000.0)}


def _designs(n=24, seed=3):
    rng = np.random.default_rng(seed)
    vals = {k: np.exp(rng.uniform(np.log(lo), np.log(hi), n)) for k, (lo, hi) in BOX.items()}
    return LinearModel(seated_quarter_car, FIELDS, [Wheel(0.0)]).replace(**vals)


def _solve_h(model, omega):
    """H (designs, O, W, N) by a linear solve per node (numpy)."""
    m = jax.tree_util.tree_map(np.asarray, model.matrices())
    s = 1j * np.asarray(omega)[None, :, None, None]
    z = m.mass[:, None] * s ** 2 + m.damping[:, None] * s + m.stiffness[:, None]
    q = np.linalg.solve(z, m.road_stiffness[:, None] + s * m.road_damping[:, None])
    s = s[..., 0]
    y = (np.einsum("dok,dnkw->donw", m.c_d, q) + s[:, None] * np.einsum("dok,dnkw->donw", m.c_v, q)
         + s[:, None] ** 2 * np.einsum("dok,dnkw->donw", m.c_a, q)
         + m.d_d[:, :, None] + s[:, None] * m.d_v[:, :, None])
    return np.moveaxis(y, 2, -1)


def test_transfer_polynomials_equal_a_solve_per_node():
    model = _designs()
    omega = 2 * np.pi * np.geomspace(0.1, 50.0, 300)
    with jax.enable_x64(True):
        tf = transfer.transfer_polynomials(model.matrices())
    powers = (1j * omega)[:, None] ** np.arange(tf.y.shape[-1])             # (N, K)
    p = np.asarray(tf.p) @ powers[:, :tf.p.shape[-1]].T                     # (D, N)
    h = (np.asarray(tf.y) @ powers.T) / p[:, None, None, :]
    ref = _solve_h(model, omega)
    peak = np.max(np.abs(ref), axis=-1, keepdims=True)
    assert np.max(np.abs(h - ref) / peak) < 1e-10
    assert np.max(np.asarray(tf.residual)) < 1e-10          # Cayley-Hamilton: B_N = 0


def test_kernel_mean_squares_equal_the_oracle_for_every_output():
    model = _designs()
    grid = so.FrequencyGrid.default()
    with jax.enable_x64(True):
        omega, w = jnp.asarray(grid.omega), jnp.asarray(grid.weights)
        q = np.asarray(ROAD.psd(omega, 20.0) * w)
        got = np.asarray(modal.column_mean_squares(
            model, jnp.zeros((1, 1)), omega, jnp.asarray(q)[None, None], 1.0,
            model.output_names, False, False)[0])[:, 0, :]
    ref = np.sum(np.abs(_solve_h(model, grid.omega)[:, :, 0, :]) ** 2 * q, axis=-1)
    np.testing.assert_allclose(got, ref, rtol=1e-9, atol=0)


def test_roots_are_the_eigenvalues_of_the_state_matrix():
    model = _designs(64, seed=5)
    lam, free = modal.exact_poles(model)
    with jax.enable_x64(True):
        a = np.asarray(modal.state_matrix(model.matrices()))
        m = jax.tree_util.tree_map(np.asarray, model.matrices())
    ref = np.linalg.eigvals(a)
    w, z = poles.modes_of_poles(lam)
    w_ref, z_ref = poles.modes_of_poles(ref)
    np.testing.assert_allclose(w, w_ref, rtol=1e-7)
    np.testing.assert_allclose(z, z_ref, rtol=1e-6, atol=1e-12)
    from suspopt.spectra.resolution import undamped_frequencies_of
    np.testing.assert_allclose(free, undamped_frequencies_of(m.mass, m.stiffness), rtol=1e-10)


def test_roots_of_every_degree_from_their_known_roots():
    """polynomial_roots returns the roots a polynomial was built from, for degrees 1, 2 and 5
    (no pair, the shift N / 2 once, odd: the pair sums' shifts; degrees 3 and 6 from
    starts are the test above), complex pairs, real roots and roots of widely different
    magnitude, on a batch that is padded to its lanes."""
    rng = np.random.default_rng(7)
    for degree in (1, 2, 5):
        pairs, real = degree // 2, degree % 2
        roots = []
        for _ in range(70):
            w = np.exp(rng.uniform(np.log(0.5), np.log(500.0), pairs))
            zeta = np.exp(rng.uniform(np.log(0.01), np.log(0.9), pairs))
            z = [-zeta * w + 1j * w * np.sqrt(1 - zeta ** 2)]
            r = [np.conj(z[0]), -np.exp(rng.uniform(np.log(0.5), np.log(500.0), real))]
            roots.append(np.concatenate(z + r))
        roots = np.array(roots)                                           # (70, degree)
        coeffs = np.real(np.array([np.poly(r)[::-1] for r in roots]))     # ascending
        with jax.enable_x64(True):
            got, ok = poles.polynomial_roots(jnp.asarray(coeffs))
        for g, want in zip(np.asarray(got), roots, strict=True):
            err = np.abs(g[:, None] - want[None, :]) / np.abs(want)[None, :]
            i, j = linear_sum_assignment(err)                         # root to root
            assert err[i, j].max() < 1e-8, (degree, g, want)
        assert bool(np.all(ok))


def test_untrusted_factorisations_take_the_eigenvalues():
    """Where polynomial_roots does not trust a factorisation (ok False), the exact poles of
    that design are the state matrix's eigenvalues and its undamped frequencies those of
    L^-1 K L^-T (modal._trusted, the host's fallback); the trusted designs keep their
    roots bit for bit."""
    model = _designs(6, seed=2)
    with jax.enable_x64(True):
        tf, undamped, starts = modal._transfer_parts(model)
        lam, free, ok, ok_x = modal._transfer_roots(tf.p, undamped, starts)
        assert bool(np.all(ok)) and bool(np.all(ok_x))
        bad = np.array([True, False, False, True, False, False])
        got_lam, got_free = modal._trusted(model, lam, free, ~bad, np.asarray(ok_x))
        eig_lam, eig_free = modal._eigen_poles(model)
        _l, got_free2 = modal._trusted(model, lam, free, np.asarray(ok), ~bad)
    got_lam, got_free, got_free2 = (np.asarray(x) for x in (got_lam, got_free, got_free2))
    np.testing.assert_array_equal(got_lam[bad], np.asarray(eig_lam)[bad])
    np.testing.assert_array_equal(got_lam[~bad], np.asarray(lam)[~bad])
    np.testing.assert_array_equal(got_free, np.asarray(free))
    np.testing.assert_array_equal(got_free2[bad], np.asarray(eig_free)[bad])
    np.testing.assert_array_equal(got_free2[~bad], np.asarray(free)[~bad])


def test_untrusted_roots_are_flagged():
    with jax.enable_x64(True):
        good = jnp.asarray([[6.0, 11.0, 6.0, 1.0]])                   # (s+1)(s+2)(s+3)
        z, ok = poles.polynomial_roots(good)
        bad = jnp.asarray([[1.0, np.nan, 1.0, 1.0]])
        _z, ok_bad = poles.polynomial_roots(bad)
    np.testing.assert_allclose(np.sort(np.asarray(z)[0].real), [-3.0, -2.0, -1.0], rtol=1e-12)
    assert bool(ok[0]) and not bool(ok_bad[0])


def test_entry_point_equals_the_residue_form():
    """so.mean_square through the transfer path (its default rule, sized by the roots of
    p) = the residue form on the rule sized by the eigenvalues."""
    model = _designs(8, seed=11)
    v = 20.0
    got = so.mean_square(model, ROAD, v, model.output_names)
    with jax.enable_x64(True):
        lam = np.linalg.eigvals(np.asarray(modal.state_matrix(model.matrices())))
    rule = engine.default_rule(model, v, modes=poles.modes_of_poles(lam))
    with jax.enable_x64(True):
        omega, w = jnp.asarray(rule.omega), jnp.asarray(rule.weights)
        q = np.asarray(ROAD.psd(omega, v) * w)
        u = modal._modal_sums(modal.modal_form(model.matrices()), omega,
                              tuple(range(len(model.output_names))))
    ref = np.sum((np.asarray(u[0]) ** 2 + np.asarray(u[1]) ** 2)[:, :, 0, :] * q, axis=-1)
    for o, k in enumerate(model.output_names):
        np.testing.assert_allclose(got[k], ref[:, o], rtol=1e-9, atol=0)


def test_checks_are_the_exact_poles_and_share_their_compile():
    """column_mean_squares' checks are exact_poles' poles and undamped frequencies bit for
    bit, and two rules and two output sets add no compile of the exact poles (fails if the
    checks were compiled into the column kernel again, or came from other arithmetic); the
    kernel given exact_poles' transfer polynomials without checks (so.mean_square's
    default rule) is the same compile and gives the same mean squares."""
    model = _designs(16, seed=7)
    lam, free, tf = modal.exact_poles(model, transfer_polynomials=True)
    size = modal.exact_poles._cache_size()
    with jax.enable_x64(True):
        for nodes, outs in ((64, ("travel",)), (96, ("tyre_force", "seat_accel_z"))):
            omega = jnp.linspace(1.0, 300.0, nodes)
            q = jnp.ones((1, len(outs), nodes))
            ms, p, f = modal.column_mean_squares(model, jnp.zeros((1, 1)), omega, q, 1.0, outs,
                                                 False, True)
            np.testing.assert_array_equal(np.asarray(p), lam)
            np.testing.assert_array_equal(np.asarray(f), free)
            kernels = modal.column_mean_squares._cache_size()
            again, p, _f = modal.column_mean_squares(model, jnp.zeros((1, 1)), omega, q, 1.0,
                                                     outs, False, False, tf)
            assert p is None
            np.testing.assert_array_equal(np.asarray(again), np.asarray(ms))
            assert modal.column_mean_squares._cache_size() == kernels   # one kernel for both
            alone, _p, _f = modal.column_mean_squares(model, jnp.zeros((1, 1)), omega, q, 1.0,
                                                      outs, False, False)   # its own polynomials
            np.testing.assert_allclose(np.asarray(alone), np.asarray(ms), rtol=1e-13)
    assert modal.exact_poles._cache_size() == size
