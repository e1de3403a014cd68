"""JAX for the package: float64 inside, the user's global settings left alone.

suspopt computes in float64 throughout (DESIGN.md, Conventions).  It never
flips the process-wide ``jax_enable_x64`` flag, because that would silently
change the dtype, memory and speed of the user's own JAX code.  Instead every
public entry point that computes with JAX runs under the ``jax.enable_x64``
context (:func:`x64`), so its kernels are traced, compiled and executed in
float64 whatever the global flag says.
"""

import functools

import jax
import jax.numpy as jnp

__all__ = ["jax", "jnp", "is_tracer", "register_pytree", "x64", "float64"]


def float64():
    """Context manager: JAX computes in float64 inside it (the global flag is untouched)."""
    return jax.enable_x64(True)


def x64(fn):
    """Decorate a public entry point so that it computes in float64.

    The wrapped call runs under :func:`float64`; nested calls are cheap (the
    context only sets a thread-local value).  Entry points return numpy arrays
    or Python floats where a user reads them, so results stay float64 after
    the context is left.
    """

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with jax.enable_x64(True):
            return fn(*args, **kwargs)

    return wrapper


def is_tracer(x) -> bool:
    """True when ``x`` is a JAX tracer (inside jit/grad/vmap), whose value is unknown."""
    return isinstance(x, jax.core.Tracer)


def register_pytree(cls, fields):
    """Register a frozen dataclass as a pytree whose leaves are ``fields``.

    Unflattening bypasses ``__init__`` (and so validation), because JAX
    rebuilds pytrees with tracers and placeholder objects as leaves.
    """

    def flatten(obj):
        return tuple(getattr(obj, f) for f in fields), None

    def unflatten(_aux, children):
        obj = object.__new__(cls)
        for f, v in zip(fields, children, strict=True):
            object.__setattr__(obj, f, v)
        return obj

    jax.tree_util.register_pytree_node(cls, flatten, unflatten)
    return cls
