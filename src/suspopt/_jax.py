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
import numpy as np

__all__ = ["jax", "jnp", "is_tracer", "register_pytree", "x64", "float64", "scan_in_chunks",
           "SCAN_CHUNK"]

#: Steps per call of :func:`scan_in_chunks`: one compiled scan serves every record length.
SCAN_CHUNK = 1024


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


def scan_in_chunks(run, x0, inputs, chunk: int = SCAN_CHUNK):
    """Every state x_0 .. x_N of a recurrence, ``chunk`` steps per call of ``run``.

    ``run(x, *steps) -> (x_after, states)`` is a jitted scan over the leading axis of
    ``steps`` (each ``(chunk, ...)``) returning the carry after the last step and the
    states after each step.  The N steps of ``inputs`` (arrays ``(N, ...)``) are padded
    with zeros to a whole number of chunks, so one compilation serves records of every
    length; the padded steps come after the last real one and are dropped (the states
    of the record are the same numbers as one scan over all N steps).  Returns a numpy
    array ``(N + 1, *x0.shape)``, x_0 first.
    """
    n = int(np.shape(inputs[0])[0])
    out = np.empty((n + 1, *np.shape(x0)))  # the states, filled a chunk at a time
    out[0] = x0
    x = jnp.asarray(x0)
    for i in range(0, n, chunk):
        steps = [np.asarray(a[i:i + chunk]) for a in inputs]
        short = chunk - steps[0].shape[0]  # the last chunk: padded with zero steps
        if short:
            steps = [np.concatenate([a, np.zeros((short, *a.shape[1:]))]) for a in steps]
        x, xs = run(x, *(jnp.asarray(a) for a in steps))
        out[i + 1:i + 1 + chunk - short] = np.asarray(xs)[:chunk - short]
    return out
