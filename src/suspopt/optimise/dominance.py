"""Dominance: the non-dominated rows of a table, and the area a 2-D front dominates.

Everything minimises.  Row j dominates row i when f_j <= f_i in every
objective and f_j < f_i in at least one; identical rows do not dominate each
other (Deb, *Multi-Objective Optimization using Evolutionary Algorithms*,
2001, Def. 2.5).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..errors import SuspoptError

__all__ = ["pareto_filter", "nondominated_mask", "hypervolume_2d", "polyline_distance"]


def _objective_matrix(df: pd.DataFrame, objectives) -> tuple[np.ndarray, list[str]]:
    if isinstance(objectives, str):
        objectives = (objectives,)
    cols = []
    for name in objectives:
        if name in df.columns:
            cols.append(name)
        elif isinstance(name, str) and f"{name}_rms" in df.columns:
            cols.append(f"{name}_rms")
        else:
            raise SuspoptError(f"objective {name!r} is not a column of the table (nor "
                               f"{name}_rms); columns: {', '.join(map(str, df.columns))}")
    if not cols:
        raise SuspoptError("objectives is empty; give at least one column name")
    try:
        f = df[cols].to_numpy(dtype=np.float64)
    except (TypeError, ValueError):
        raise SuspoptError(f"objective columns {cols} must be numeric") from None
    bad = ~np.isfinite(f)
    if bad.any():
        col = cols[int(np.nonzero(bad.any(axis=0))[0][0])]
        raise SuspoptError(f"objective column {col!r} holds a non-finite value; rows with "
                           "NaN/inf cannot be ranked (drop them first)")
    return f, cols


def nondominated_mask(f: np.ndarray, block: int = 512) -> np.ndarray:
    """Mask of the rows of ``f`` (n, k) that no other row dominates (minimisation).

    Row j dominates row i when f_j <= f_i in every column and f_j < f_i in at
    least one; identical rows do not dominate each other.

    Parameters
    ----------
    f : ndarray (n, k)
        Finite objective values.
    block : int
        Rows per block of the k > 2 block-nested loop (memory ~ block^2 k).

    Returns
    -------
    ndarray of bool (n,)
        True where the row is non-dominated.
    """
    n, k = f.shape
    if n == 0:
        return np.zeros(0, dtype=bool)
    if k == 1:
        return f[:, 0] == f[:, 0].min()
    uniq, inverse = np.unique(f, axis=0, return_inverse=True)  # lexicographic order
    inverse = inverse.reshape(-1)
    m = len(uniq)
    if k == 2:
        # sorted by (f1, f2): a unique point is dominated iff an earlier one has f2 <= its f2
        prev_min = np.concatenate(([np.inf], np.minimum.accumulate(uniq[:-1, 1])))
        keep_u = uniq[:, 1] < prev_min
    else:
        # block-nested loop in order of the sum: only earlier points can dominate
        order = np.argsort(uniq.sum(axis=1), kind="stable")
        u_sorted = uniq[order]
        keep_sorted = np.zeros(m, dtype=bool)
        front = np.empty((0, k))
        for start in range(0, m, block):
            blk = u_sorted[start:start + block]
            dom = np.zeros(len(blk), dtype=bool)
            if len(front):
                le = np.all(front[None, :, :] <= blk[:, None, :], axis=2)
                lt = np.any(front[None, :, :] < blk[:, None, :], axis=2)
                dom |= np.any(le & lt, axis=1)
            le = np.all(blk[None, :, :] <= blk[:, None, :], axis=2)
            lt = np.any(blk[None, :, :] < blk[:, None, :], axis=2)
            dom |= np.any(le & lt, axis=1)
            keep_sorted[start:start + len(blk)] = ~dom
            front = np.vstack([front, blk[~dom]])
        keep_u = np.empty(m, dtype=bool)
        keep_u[order] = keep_sorted
    return keep_u[inverse]


def _group_codes(df: pd.DataFrame, by) -> np.ndarray | None:
    """One integer per row naming its group of the ``by`` columns (None: one group)."""
    if by is None:
        return None
    by = [by] if isinstance(by, str) else list(by)
    missing = [b for b in by if b not in df.columns]
    if missing:
        raise SuspoptError(f"by names {missing[0]!r}, which is not a column of the table; "
                           f"columns: {', '.join(map(str, df.columns))}")
    if not by:
        return None
    codes = [pd.factorize(df[b], sort=False)[0] for b in by]
    if any((c < 0).any() for c in codes):
        raise SuspoptError(f"a by column ({', '.join(by)}) holds a missing value")
    shape = tuple(int(c.max()) + 1 if len(c) else 1 for c in codes)
    return np.ravel_multi_index(codes, shape)


def pareto_filter(df: pd.DataFrame, objectives=("sprung_accel", "tyre_force"),
                  by=None) -> pd.DataFrame:
    """The non-dominated rows of a table (every objective minimised), per group.

    Parameters
    ----------
    df : DataFrame
        Any table, e.g. from :func:`suspopt.sweep` or :func:`pareto_front`.
    objectives : sequence of str
        Column names, or output names ``x`` whose column is ``x_rms``.
    by : str or sequence of str, optional
        Columns whose every combination is its own table, e.g. ``("road", "speed")``
        for a sweep: a row is kept when no row *of its group* dominates it.  Default:
        the whole table is one group.

    Returns
    -------
    DataFrame
        The rows that no other row (of their group) dominates, in their original order and with
        their index (a row dominates another when it is no worse in every
        objective and better in one; equal rows are all kept).  Two objectives:
        one lexicographic sort and a running minimum, O(n log n); more: a
        vectorised block-nested loop in order of the objectives' sum.

    Raises
    ------
    SuspoptError
        If a name is not a column, or an objective value is not finite.

    Notes
    -----
    On a power-law road every mean square at speed v is v^(w-1) times its value at
    1 m/s for the quarter car (one wheel input: ``roads.psd``), so every objective of
    a (road, speed) group is the 1 m/s objective times one positive factor and the
    comfort/grip Pareto set of the designs is the same at every speed.  The half car's
    rear wheel sees the front input delayed by L/v: |H|^2 then depends on v through
    cos(omega L / v), not as a factor, and the Pareto set changes with speed
    (tests/test_labelled.py checks both).
    """
    points = getattr(df, "points", None)  # a ParetoFront: its table
    if not isinstance(df, pd.DataFrame) and isinstance(points, pd.DataFrame):
        df = points
    if not isinstance(df, pd.DataFrame):
        raise SuspoptError(f"pareto_filter needs a pandas DataFrame, got {type(df).__name__}")
    f, _ = _objective_matrix(df, objectives)
    groups = _group_codes(df, by)
    if groups is None:
        return df[nondominated_mask(f)]
    keep = np.zeros(len(df), dtype=bool)
    order = np.argsort(groups, kind="stable")
    starts = np.flatnonzero(np.r_[True, np.diff(groups[order]) != 0]) if len(df) else []
    for rows in np.split(order, starts[1:]) if len(df) else []:
        keep[rows] = nondominated_mask(f[rows])
    return df[keep]


def hypervolume_2d(points, reference) -> float:
    """Exact area dominated by 2-D points (minimisation) and bounded by ``reference``.

    Parameters
    ----------
    points : array_like (n, 2)
        Objective vectors (any units; normalised objectives in :class:`ParetoFront`).
    reference : (float, float)
        The reference (worst) point; points not strictly better in both are ignored.

    Returns
    -------
    float
        The area of the union of the boxes [p, reference] over the non-dominated
        points, summed as rectangles in order of the first objective (the 2-D
        hypervolume indicator, Zitzler & Thiele 1998).
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    ref = np.asarray(reference, dtype=np.float64)
    p = p[np.all(p < ref, axis=1)]
    if len(p) == 0:
        return 0.0
    p = p[nondominated_mask(p)]
    p = p[np.lexsort((p[:, 1], p[:, 0]))]
    widths = np.diff(np.concatenate([p[:, 0], [ref[0]]]))
    return float(np.sum(widths * (ref[1] - p[:, 1])))


def polyline_distance(poly: np.ndarray, p: np.ndarray) -> float:
    """Euclidean distance from point ``p`` (2,) to the polyline through ``poly`` (n, 2).

    The minimum over the segments [a_k, a_k+1] of |a + t (b - a) - p| with t
    clipped to [0, 1] (the orthogonal projection onto each segment); a single
    point is the distance to it.
    """
    a, b = poly[:-1], poly[1:]
    if len(poly) == 1:
        return float(np.hypot(*(poly[0] - p)))
    ab = b - a
    t = np.clip(np.sum((p - a) * ab, axis=1) / np.maximum(np.sum(ab * ab, axis=1), 1e-300),
                0.0, 1.0)
    d = a + t[:, None] * ab - p
    return float(np.min(np.hypot(d[:, 0], d[:, 1])))
