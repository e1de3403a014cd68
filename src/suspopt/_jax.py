"""Import JAX with float64 enabled (the package computes in float64 throughout)."""

import jax
import jax.numpy as jnp

jax.config.update("jax_enable_x64", True)

__all__ = ["jax", "jnp", "is_tracer"]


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
