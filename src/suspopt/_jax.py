"""JAX for the package: float64 inside, the user's global settings left alone.

suspopt computes in float64 throughout (DESIGN.md, Conventions).  It never
flips the process-wide ``jax_enable_x64`` flag, because that would silently
change the dtype, memory and speed of the user's own JAX code.  Instead every
public entry point that computes with JAX runs under the ``jax.enable_x64``
context (:func:`x64`), so its kernels are traced, compiled and executed in
float64 whatever the global flag says.
"""

import functools
import sys
import threading

import jax
import jax.numpy as jnp
import numpy as np

__all__ = ["jax", "jnp", "is_tracer", "register_pytree", "x64", "float64", "scan_in_chunks",
           "SCAN_CHUNK", "jit", "compiler_options", "supported", "FAST_COMPILE"]

#: Steps per call of :func:`scan_in_chunks`: one compiled scan serves every record length.
SCAN_CHUNK = 1024


#: XLA options the package's kernels are compiled with: on the CPU, XLA's classic
#: (LLVM IR) emitters instead of its fusion emitters, and LLVM's "less" optimisation level
#: (1; XLA's default is 2).  Measured (2 cores, jax 0.10.2, both ways in the same minutes):
#: the classic emitters, a cold report in one process, XLA compile 17.0 -> 8.0 s and CPU
#: 28.8 -> 17.0 s, kernels 0.88x-1.18x as long, the numbers equal to rounding (~1e-16
#: relative); level 1 on top (2026-12-21), the cold study's XLA compile 10.7 -> 9.5 s
#: (mean of five interleaved pairs), the report's files byte for byte the same and the
#: kernels bit for bit the same at the same speed (quarter-car, seated, full-car and
#: half-car kernels and sweeps); level 0 halves the compile but makes kernels 2.6-5x slower
#: and moves their last bits.
FAST_COMPILE = {"xla_cpu_use_fusion_emitters": False, "xla_backend_optimization_level": 1}

_LOCK = threading.RLock()
_OPTIONS: list = []


def _probe(x):
    return x + 1


#: Whether no JAX trace is active (JAX accepts ``compiler_options`` only on a jit called
#: outside any other; JAX keeps this test private: without it, every call is taken as
#: nested and compiled with XLA's defaults).
_top_level = getattr(getattr(getattr(jax, "_src", None), "core", None), "trace_state_clean",
                     lambda: False)


def supported(options: dict) -> bool:
    """Whether this JAX and XLA compile a jitted function with ``options`` (a one-line
    compile; an unknown option is an error from XLA, raised here as False)."""
    try:
        jax.jit(_probe, compiler_options=options).lower(np.float32(0.0)).compile()
    except (RuntimeError, TypeError, ValueError):
        return False
    return True


def compiler_options() -> dict:
    """:data:`FAST_COMPILE` where this XLA knows its options, else {} (XLA's defaults).

    Checked once per process (:func:`supported`), at the first kernel's first use, so
    that a JAX without the option compiles the kernels as it would by default instead
    of failing; importing the package starts no JAX backend.
    """
    with _LOCK:
        if not _OPTIONS:
            _OPTIONS.append(dict(FAST_COMPILE) if supported(FAST_COMPILE) else {})
        return dict(_OPTIONS[0])


class _Kernel:
    """``jax.jit(fn, **kwargs)`` with :func:`compiler_options`, made at its first use.

    Calls, ``lower``, ``_cache_size`` and every other attribute of the jitted function
    go to it.  ``fast_compile=False`` among ``kwargs``: compiled with XLA's default
    options instead (a kernel whose run time outweighs its compile).  A call inside
    another trace (a jit, vmap or grad) goes to a plain
    ``jax.jit`` of ``fn``: JAX takes compiler options on a top-level jit only, and
    inside another jit the kernel is compiled as part of that one.  Pickled by name (a
    module's kernel) or by the wrapped function (a worker makes its own).
    """

    def __init__(self, fn, kwargs):
        functools.update_wrapper(self, fn, updated=())   # its name and docstring
        self._jitted = self._nested = None
        self._fn, self._kwargs = fn, kwargs

    def _jit_kwargs(self) -> dict:
        return {k: v for k, v in self._kwargs.items() if k != "fast_compile"}

    def _compiled(self):
        if self._jitted is None:
            with _LOCK:
                if self._jitted is None:
                    fast = self._kwargs.get("fast_compile", True)
                    self._jitted = jax.jit(
                        self._fn, compiler_options=(compiler_options() or None) if fast else None,
                        **self._jit_kwargs())
        return self._jitted

    def __call__(self, *args, **kwargs):
        if _top_level():
            return (self._jitted or self._compiled())(*args, **kwargs)
        if self._nested is None:         # inside another jit: compiled with that one's options
            self._nested = jax.jit(self._fn, **self._jit_kwargs())
        return self._nested(*args, **kwargs)

    def _cache_size(self):
        return self._compiled()._cache_size()

    def __getattr__(self, name):
        if name.startswith("__") or name in ("_fn", "_kwargs", "_jitted", "_nested"):
            raise AttributeError(name)
        return getattr(self._compiled(), name)

    def __reduce__(self):
        owner = sys.modules.get(self.__module__)
        if owner is not None and getattr(owner, self.__qualname__, None) is self:
            return self.__qualname__                 # a module's kernel: by its name
        return (_Kernel, (self._fn, self._kwargs))


def jit(fn=None, **kwargs):
    """``jax.jit`` for the package's kernels: the same arguments, compiled with
    :func:`compiler_options` (the user's own ``jax.jit`` and JAX settings untouched), or
    with XLA's defaults where ``fast_compile=False``.  ``@jit``,
    ``@functools.partial(jit, static_argnames=...)`` or ``jit(fn, ...)``."""
    if fn is None:
        return functools.partial(jit, **kwargs)
    return _Kernel(fn, kwargs)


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
