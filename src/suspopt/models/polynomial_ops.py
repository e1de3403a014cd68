"""Exact polynomial arithmetic on batched coefficient arrays (the half car's transfer
polynomials, :mod:`suspopt.models.half_car`).

A polynomial is an array (..., K) of coefficients in ascending powers of s; leading axes
are the batch.  Products are exact convolutions written as one matrix product with a
0/1 tensor, so numpy computes them for concrete fields (nothing compiles) and jax.numpy
under a trace (jit/grad/vmap) with the same few array operations.
"""

from __future__ import annotations

import functools

import numpy as np

__all__ = ["PolynomialOps"]


@functools.cache
def _product_tensor(m: int, n: int) -> np.ndarray:
    """T[i n + j, k] = 1 where i + j = k: (p q)_k = sum_ij p_i q_j T_(ij)k (a convolution)."""
    t = np.zeros((m, n, m + n - 1))
    for i in range(m):
        t[i, np.arange(n), i + np.arange(n)] = 1.0
    return t.reshape(m * n, m + n - 1)


class PolynomialOps:
    """Polynomial arithmetic on coefficient arrays in the namespace ``xp`` (numpy or jax).

    A polynomial is an array (..., K) of coefficients in ascending powers; leading axes
    broadcast.  ``mul`` is an exact convolution (one matrix product per factor), ``add``
    pads to the longest, ``scale`` multiplies by a scalar or batch array, ``s2`` by s^2,
    ``const`` stacks coefficients given as scalars or batch arrays of ``shape``.
    """

    def __init__(self, xp, shape):
        self.xp, self.shape = xp, shape

    def const(self, *cs):
        """The polynomial with coefficients ``cs`` (scalars or batch arrays)."""
        xp = self.xp
        return xp.stack([xp.broadcast_to(xp.asarray(c, dtype=xp.float64), self.shape)
                         for c in cs], axis=-1)

    def mul(self, *ps):
        out = ps[0]
        for q in ps[1:]:
            m, n = out.shape[-1], q.shape[-1]
            outer = out[..., :, None] * q[..., None, :]
            out = outer.reshape(outer.shape[:-2] + (m * n,)) @ _product_tensor(m, n)
        return out

    def _pad(self, p, before, after):
        if self.xp is np:  # zeros around a copy: np.pad's values, without its overhead
            if before == after == 0:
                return p
            k = p.shape[-1]
            out = np.zeros(p.shape[:-1] + (before + k + after,), dtype=p.dtype)
            out[..., before:before + k] = p
            return out
        widths = [(0, 0)] * (p.ndim - 1) + [(before, after)]
        return self.xp.pad(p, widths)

    def add(self, *ps):
        n = max(p.shape[-1] for p in ps)
        return sum(self._pad(p, 0, n - p.shape[-1]) for p in ps[1:]) + self._pad(
            ps[0], 0, n - ps[0].shape[-1])

    def scale(self, c, p):
        return self.xp.asarray(c, dtype=self.xp.float64)[..., None] * p

    def s2(self, p):
        """s^2 p(s)."""
        return self._pad(p, 2, 0)
