"""The package's kernels are compiled with its XLA options (suspopt._jax.jit).

``jit`` is ``jax.jit`` with :data:`suspopt._jax.FAST_COMPILE` (XLA's classic CPU
emitters and LLVM level 1: about half the compile time, the same numbers to rounding) where
this XLA knows the options; a nested call compiles inside its caller; the user's own ``jax.jit``
and JAX settings are untouched.
"""

import pickle

import jax
import jax.numpy as jnp
import numpy as np
from models_for_tests import seated_model

import suspopt._jax as sj
from suspopt.spectra import modal


def _options_of(lowered) -> dict:
    """The compiler options a lowered computation will be compiled with."""
    return dict(lowered._lowering._compiler_options_kvs)


@sj.x64
def test_this_xla_has_the_option_and_the_kernels_use_it():
    assert sj.compiler_options() == sj.FAST_COMPILE
    model = seated_model()
    lowered = modal._eigen_poles.lower(model)
    assert _options_of(lowered) == sj.FAST_COMPILE
    # a plain jax.jit (the user's) compiles with XLA's defaults
    assert _options_of(jax.jit(modal._eigen_poles.__wrapped__).lower(model)) == {}
    # the transfer path: its polynomials with the package's options, its root finding
    # (marked fast_compile=False) with XLA's defaults
    assert _options_of(modal._transfer_parts.lower(model)) == sj.FAST_COMPILE
    tf, undamped, starts = modal._transfer_parts(model)
    assert _options_of(modal._transfer_roots.lower(tf.p, undamped, starts)) == {}
    assert _options_of(sj.jit(_cosine, fast_compile=False).lower(0.0)) == {}


def test_an_unknown_option_falls_back_to_the_defaults():
    assert sj.supported({"xla_cpu_no_such_option_anywhere": False}) is False
    assert sj.supported(sj.FAST_COMPILE) is True


@sj.jit
def _double(x):
    return 2.0 * x + jnp.sin(x)


@sj.x64
def test_nested_vmapped_and_differentiated_calls():
    x = np.linspace(0.0, 1.0, 7)
    want = 2.0 * x + np.sin(x)
    np.testing.assert_allclose(_double(x), want, rtol=1e-15)
    # inside another jit (JAX takes compiler options at the top level only)
    np.testing.assert_allclose(jax.jit(lambda y: _double(y) + 1.0)(x), want + 1.0, rtol=1e-15)
    np.testing.assert_allclose(sj.jit(lambda y: _double(y) + 1.0)(x), want + 1.0, rtol=1e-15)
    np.testing.assert_allclose(jax.vmap(_double)(x), want, rtol=1e-15)
    np.testing.assert_allclose(jax.grad(lambda y: _double(y))(0.3), 2.0 + np.cos(0.3),
                               rtol=1e-15)
    assert _double.__name__ == "_double" and _double._cache_size() >= 1


def _cosine(x):
    return jnp.cos(x)


@sj.x64
def test_kernels_pickle_by_name():
    assert pickle.loads(pickle.dumps(modal._eigen_poles)) is modal._eigen_poles
    copy = pickle.loads(pickle.dumps(sj.jit(_cosine)))      # by the function it wraps
    assert copy is not _cosine and float(copy(0.0)) == 1.0
    slow = pickle.loads(pickle.dumps(sj.jit(_cosine, fast_compile=False)))
    assert _options_of(slow.lower(0.0)) == {} and float(slow(0.0)) == 1.0


@sj.x64
def _both(model):
    fast = modal._eigen_poles(model)
    default = jax.jit(modal._eigen_poles.__wrapped__)(model)
    return [np.asarray(a) for a in fast], [np.asarray(a) for a in default]


def test_the_same_numbers_as_the_default_compile():
    """The eigenvalue poles of 9 seated quarter cars: the package's compile and XLA's default
    agree to rounding (the emitters differ in the order of some operations)."""
    model = seated_model().replace(damping=np.linspace(300.0, 6000.0, 9))
    fast, default = _both(model)
    for a, b in zip(fast, default, strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-12)
