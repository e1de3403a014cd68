"""Figures of sweeps: a metric over two swept fields with its Pareto set, one car or several.

Drawing only (as :mod:`suspopt.plots.figures`): the numbers come from
:func:`suspopt.sweep` (a tidy DataFrame, or the ``layout="dataset"`` Dataset); the
Pareto set drawn is :func:`suspopt.pareto_filter` of the slice shown.  Figures are
built with :class:`~matplotlib.figure.Figure`, never ``pyplot``::

    df = so.sweep(qc, road=roads, speed=22.2, spring_stiffness=k, damping=c)
    fig = sweep_map(df, "sprung_accel_rms", x="damping", y="spring_stiffness",
                    where={"road": "rough"})
    fig = compare_sweeps({"front": df_front, "rear": df_rear}, "tyre_force_rms",
                         x="damping", y="spring_stiffness", where={"road": "rough"})

On a power-law road the quarter car's comfort/grip Pareto set of designs is the same
at every speed (every mean square scales by v^(w-1)); the half car's is not (the
wheelbase delay L/v): see :func:`suspopt.pareto_filter`.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure

from ..errors import SuspoptError
from ..optimise.dominance import pareto_filter

__all__ = ["sweep_map", "compare_sweeps", "sweep_table"]

#: The comfort/grip objectives of a quarter-car sweep.
DEFAULT_OBJECTIVES = ("sprung_accel_rms", "tyre_force_rms")


def sweep_table(sweep):
    """The tidy DataFrame of a sweep given as a DataFrame or a labelled Dataset (units in
    ``attrs["units"]``: a Dataset's ``suspopt_unit`` attributes)."""
    import pandas as pd

    if isinstance(sweep, pd.DataFrame):
        return sweep
    if hasattr(sweep, "data_vars") and hasattr(sweep, "to_dataframe"):
        df = sweep.to_dataframe().reset_index()
        df.attrs["units"] = {n: sweep[n].attrs.get("suspopt_unit", sweep[n].attrs.get(
            "units", "")) for n in list(sweep.data_vars) + list(sweep.coords)}
        return df
    raise SuspoptError(f"sweep must be a DataFrame or an xarray Dataset of suspopt.sweep, got "
                       f"{type(sweep).__name__}")


def _slice(df, where: Mapping | None, x: str, y: str, arg: str):
    """The rows of ``df`` at ``where`` (column -> value), one per (x, y), else SuspoptError."""
    for name in (x, y):
        if name not in df.columns:
            raise SuspoptError(f"{arg} has no column {name!r}; columns: "
                               f"{', '.join(map(str, df.columns))}")
    sel = np.ones(len(df), dtype=bool)
    for col, value in (where or {}).items():
        if col not in df.columns:
            raise SuspoptError(f"where names {col!r}, which is not a column of {arg}")
        vals = df[col].to_numpy()
        hit = np.isclose(vals.astype(float), float(value), rtol=1e-12, atol=0) \
            if np.issubdtype(vals.dtype, np.number) else vals.astype(str) == str(value)
        if not hit.any():
            raise SuspoptError(f"where {col} = {value!r}: no row of {arg} has it")
        sel &= hit
    part = df[sel]
    if part.duplicated(subset=[x, y]).any():
        rest = [c for c in df.columns if c not in (x, y) and not str(c).endswith("_rms")
                and c not in (where or {}) and c != "speed_kmh" and part[c].nunique() > 1]
        raise SuspoptError(f"{arg} has several rows per ({x}, {y}); fix the other "
                           f"dimensions with where= ({', '.join(map(str, rest))})")
    return part


def _grid(part, metric, x, y):
    xs, ys = np.unique(part[x].to_numpy(float)), np.unique(part[y].to_numpy(float))
    z = np.full((ys.size, xs.size), np.nan)
    z[np.searchsorted(ys, part[y].to_numpy(float)),
      np.searchsorted(xs, part[x].to_numpy(float))] = part[metric].to_numpy(float)
    return xs, ys, z


def _label(df, name: str) -> str:
    unit = (df.attrs.get("units") or {}).get(name)
    return f"{name} [{unit}]" if unit and unit != "-" else name


def _draw_map(ax, part, metric, x, y, objectives, levels, norm):
    """One panel: filled contours of ``metric`` over (x, y), the Pareto set on top."""
    xs, ys, z = _grid(part, metric, x, y)
    if xs.size > 1 and ys.size > 1:
        filled = ax.contourf(xs, ys, z, levels=levels, norm=norm, cmap="viridis")
        ax.contour(xs, ys, z, levels=levels, colors="white", linewidths=0.4, alpha=0.6)
    else:
        filled = ax.scatter(part[x], part[y], c=part[metric], norm=norm, cmap="viridis")
    if objectives:
        front = pareto_filter(part, objectives)
        ax.plot(front[x], front[y], "o", mfc="none", mec="red", mew=1.4, ms=6, clip_on=False,
                zorder=5,
                label=f"Pareto set ({' vs '.join(objectives)}), {len(front)} designs")
        ax.legend(loc="upper right", fontsize=8, framealpha=0.85)
    ax.set_xlabel(_label(part, x))
    ax.set_ylabel(_label(part, y))
    return filled


def _check_metric(df, metric, arg):
    if metric not in df.columns:
        raise SuspoptError(f"metric {metric!r} is not a column of {arg}; columns: "
                           f"{', '.join(map(str, df.columns))}")


def sweep_map(sweep, metric: str, x: str, y: str, where: Mapping | None = None,
              objectives=DEFAULT_OBJECTIVES, levels: int = 14, title: str | None = None):
    """Filled contours of one metric over two swept fields, with the Pareto set drawn.

    Parameters
    ----------
    sweep : DataFrame or xarray.Dataset
        A sweep (:func:`suspopt.sweep`, :func:`suspopt.open_sweep`).
    metric : str
        The column coloured, e.g. ``"sprung_accel_rms"`` [its unit].
    x, y : str
        The two swept fields on the axes, e.g. ``"damping"``, ``"spring_stiffness"``.
    where : mapping, optional
        Values of the other dimensions (``{"road": "rough", "speed": 22.22}``); every
        (x, y) must be one row after it.
    objectives : sequence of str or None
        The Pareto set's objectives (minimised, :func:`suspopt.pareto_filter` of the
        slice), drawn as red rings; None draws none.
    levels : int
        Number of contour levels.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    df = sweep_table(sweep)
    _check_metric(df, metric, "sweep")
    part = _slice(df, where, x, y, "sweep")
    fig = Figure(figsize=(7.0, 5.0), layout="constrained")
    ax = fig.add_subplot()
    filled = _draw_map(ax, part, metric, x, y, objectives, levels, None)
    fig.colorbar(filled, ax=ax, label=_label(df, metric))
    ax.set_title(title or _where_text(metric, where), fontsize=10)
    return fig


def _where_text(metric, where):
    at = ", ".join(f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}"
                   for k, v in (where or {}).items())
    return metric + (f" at {at}" if at else "")


def compare_sweeps(sweeps: Mapping, metric: str, x: str, y: str, where: Mapping | None = None,
                   objectives=DEFAULT_OBJECTIVES, levels: int = 14):
    """Two or more cars or designs side by side: one :func:`sweep_map` panel each, one
    colour scale (so equal colours are equal values across the panels).

    Parameters
    ----------
    sweeps : mapping label -> DataFrame or Dataset
        The sweeps to compare (e.g. ``{"front corner": df_f, "rear corner": df_r}``),
        each with the columns ``metric``, ``x``, ``y`` (and those of ``where``).
    metric, x, y, where, objectives, levels
        As :func:`sweep_map`, the same for every panel.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.colors import Normalize

    if not isinstance(sweeps, Mapping) or not sweeps:
        raise SuspoptError("sweeps must be a non-empty mapping label -> sweep table")
    parts = {}
    for label, sweep in sweeps.items():
        df = sweep_table(sweep)
        _check_metric(df, metric, f"sweeps[{label!r}]")
        parts[label] = _slice(df, where, x, y, f"sweeps[{label!r}]")
    values = np.concatenate([p[metric].to_numpy(float) for p in parts.values()])
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        raise SuspoptError(f"metric {metric!r} has no finite value to draw")
    lo, hi = float(finite.min()), float(finite.max())
    hi = hi if hi > lo else lo + abs(lo) * 1e-9 + 1e-300
    norm, lv = Normalize(lo, hi), np.linspace(lo, hi, levels)
    n = len(parts)
    fig = Figure(figsize=(4.6 * n + 1.2, 4.6), layout="constrained")
    axes = fig.subplots(1, n, sharey=True, squeeze=False)[0]
    for ax, (label, part) in zip(axes, parts.items(), strict=True):
        filled = _draw_map(ax, part, metric, x, y, objectives, lv, norm)
        ax.set_title(str(label), fontsize=10)
    for ax in axes[1:]:
        ax.set_ylabel("")
    fig.colorbar(filled, ax=list(axes), label=_label(next(iter(parts.values())), metric))
    fig.suptitle(_where_text(metric, where), fontsize=10)
    return fig
