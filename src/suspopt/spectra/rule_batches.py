"""Designs each integrated on a quadrature rule of its own, in few compiled calls.

The flagged designs of a batch (a resonance too sharp for the batch's rule) are
re-integrated each on its own refined rule (:func:`suspopt.spectra.kernel.refined_grid`,
:func:`suspopt.spectra.polynomial_resolution.refined_delay_grid`): Gauss-Legendre panels
padded to a power of two nodes, so that the rules of many designs share a few node
counts.  :func:`evaluate_on_rules` groups the designs by node count and evaluates a
group of at least :data:`MIN_BATCH` designs in chunks of :data:`LOOP_CAPACITY`, each
chunk one call of a :func:`design_loop` kernel; smaller groups go one design a call.

Bit for bit the values of one design a call: XLA orders a reduction over the nodes by
the shape it reduces (a (B, N) sum and a (N,) sum of the same row differ in the last
bits), so the loop kernel runs the one-design kernel itself, on (N,) rows, once per
design (a ``lax.fori_loop`` over the chunk, its count a traced argument so that a part
chunk costs only its designs); every design keeps its own rule's nodes, never padded
further (tests/test_rule_batches.py).
"""

from __future__ import annotations

import numpy as np

from .._jax import jax, jit, jnp

__all__ = ["LOOP_CAPACITY", "MIN_BATCH", "SPEED_BLOCK", "design_loop", "evaluate_on_rules",
           "pick_rows", "road_rows", "pick_design", "speed_blocks", "padded_block"]

#: Designs per call of a :func:`design_loop` kernel (one compile per node count and
#: kernel arguments; a part chunk loops over its own designs only).
LOOP_CAPACITY = 64

#: Fewest designs of one node count evaluated through the loop kernel: a smaller group
#: goes one design a call (the one-design kernel's compile, shared with unflagged calls,
#: costs less than a loop kernel's for a few designs).
MIN_BATCH = 32


#: Speeds of one evaluation of a re-integrated quarter car (:func:`speed_blocks`): the
#: speeds of one design on one road, padded with copies of the last, one (SPEED_BLOCK, N)
#: row of the kernel.  A design alone at one speed takes the same block (its value is that
#: of the design in any batch, bit for bit); a design at 20 speeds, one evaluation instead
#: of 20 (measured 2026-12-21: the 2.4 M-row grid's 236 flagged designs, 28,320 loop
#: iterations before, each ~95 us of XLA thunks on 512 nodes).
SPEED_BLOCK = 32


def speed_blocks(keys, size: int = SPEED_BLOCK) -> list[np.ndarray]:
    """The entries 0 .. len(keys) - 1 grouped by their key (a row of ``keys`` (E, K): one
    design on one rule and road), groups in order of first appearance and entries in
    order within each, each group cut into blocks of at most ``size`` entries (index
    arrays)."""
    _, first, group = np.unique(np.asarray(keys), axis=0, return_index=True,
                                return_inverse=True)
    rank = np.argsort(np.argsort(first))[np.ravel(group)]   # groups by first appearance
    order = np.argsort(rank, kind="stable")
    cuts = np.flatnonzero(np.diff(rank[order])) + 1
    return [b[s:s + size] for b in np.split(order, cuts) for s in range(0, b.size, size)]


def padded_block(values, size: int = SPEED_BLOCK) -> np.ndarray:
    """``values`` (float64, at most ``size``) padded to ``size`` with copies of the last."""
    v = np.asarray(values, dtype=np.float64).reshape(-1)
    return np.concatenate([v, np.full(size - v.size, v[-1])])


def design_loop(kernel, static_argnames=()):
    """A jitted ``run(models, speeds, roads, road, omega, weights, count, **static)``: the
    tuple of arrays (C,) of ``kernel(model_i, road_i, speeds[i], omega[i], weights[i],
    **static)`` (a tuple of scalars) for i < ``count``, zeros beyond it.

    ``models`` a pytree of arrays (C, ...) (one row a design), ``speeds`` (C,), ``roads``
    the designs' roads (leaves (C,)) or None where every design has ``road``; ``omega``,
    ``weights`` (C, N) each row a design's rule.  One ``lax.fori_loop`` over the rows:
    each runs the one-design kernel on (N,) nodes, so the values are those of one design
    a call, bit for bit (module docstring).
    """

    def run(models, speeds, roads, road, omega, weights, count, **static):
        def one(i):
            row = jax.tree_util.tree_map(lambda a: a[i], (models, roads))
            return kernel(row[0], road if roads is None else row[1], speeds[i], omega[i],
                          weights[i], **static)

        shapes = jax.eval_shape(one, 0)
        init = tuple(jnp.zeros(omega.shape[:1] + s.shape, s.dtype) for s in shapes)

        def body(i, outs):
            return tuple(o.at[i].set(v) for o, v in zip(outs, one(i), strict=True))

        return jax.lax.fori_loop(0, count, body, init)

    return jit(run, static_argnames=static_argnames)


def pick_design(tree, shape, j):
    """Element ``j`` (flat index of the batch ``shape``) of every leaf of ``tree``."""
    return jax.tree_util.tree_map(
        lambda leaf: float(np.broadcast_to(np.asarray(leaf, dtype=float), shape).ravel()[j]),
        tree)


def pick_rows(tree, shape, rows):
    """Every leaf of ``tree`` broadcast to the batch ``shape`` (float64), flattened and
    taken at the flat indices ``rows``: arrays (len(rows),)."""
    return jax.tree_util.tree_map(
        lambda leaf: np.broadcast_to(np.asarray(leaf, dtype=np.float64), shape).reshape(-1)[rows],
        tree)


def road_rows(road, batched: bool, shape, rows) -> tuple:
    """(roads, road) of a :func:`design_loop` call: the designs ``rows``' roads
    (:func:`pick_rows`) and None where the road is ``batched``, else (None, road)."""
    return (pick_rows(road, shape, rows), None) if batched else (None, road)


def evaluate_on_rules(rules, one, chunk) -> list:
    """Values of designs each on its own rule: a list (one per design) of lists of numpy
    values (float64 scalars, or arrays where a design's kernel gives arrays).

    ``rules`` one (omega [rad/s], weights) a design (arrays (N,), N of few values);
    ``one(i, omega, weights)`` the values of design i alone (a sequence of scalars or
    arrays); ``chunk(rows, omega, weights, count)`` those of the designs ``rows`` (an index
    array of :data:`LOOP_CAPACITY`, its first ``count`` real, the rest repeats) on their
    rules ``omega``, ``weights`` (C, N): a sequence of arrays (C, ...) (a
    :func:`design_loop` kernel's call).  Designs are grouped by node count (module
    docstring).
    """
    out = [None] * len(rules)
    groups: dict[int, list[int]] = {}
    for i, (omega, _) in enumerate(rules):
        groups.setdefault(omega.size, []).append(i)
    for members in groups.values():
        if len(members) < MIN_BATCH:
            for i in members:
                out[i] = [np.asarray(x, dtype=np.float64) for x in one(i, *rules[i])]
            continue
        for start in range(0, len(members), LOOP_CAPACITY):
            part = members[start:start + LOOP_CAPACITY]
            rows = np.array(part + [part[0]] * (LOOP_CAPACITY - len(part)))
            omega = np.stack([rules[i][0] for i in rows])
            weights = np.stack([rules[i][1] for i in rows])
            got = [np.asarray(v) for v in chunk(rows, omega, weights, len(part))]
            for q, i in enumerate(part):
                out[i] = [v[q] for v in got]
    return out
