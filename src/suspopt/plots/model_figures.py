"""Matplotlib figures of half-car results (drawing only: no computation of their own).

The conventions of :mod:`suspopt.plots.figures`: every function takes what its docstring
lists (arrays, DataFrames, mappings with named keys), returns a
:class:`matplotlib.figure.Figure` built without ``pyplot`` (nothing shown, no
global state changed) and raises :class:`~suspopt.errors.SuspoptError` naming
an argument of the wrong kind or without a column it needs.  The report's
half-car section (:mod:`suspopt.report.model_section`) is drawn with them::

    from suspopt import half_car_plots
    from suspopt.report.model_section import study_half_car, transfer_step
    hc, _ = study_half_car(so.reference_car())
    tf = transfer_step(hc, 80 / 3.6)
    fig = half_car_plots.transfer_figure(tf["f_hz"], tf["magnitudes"], tf["notches"])
"""

from __future__ import annotations

import textwrap
from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure

from ..errors import SuspoptError
from .bars import grouped_hbars, hbar_panel
from .style import WIDTH, plain_log_ticks, styled

__all__ = ["HALF_CAR_LABELS", "transfer_figure", "seat_plan_figure", "flat_ride_figure"]

#: output -> (what it is, the unit of its transfer function per m of road)
HALF_CAR_LABELS = {
    "heave_accel": ("heave acceleration at the centre of gravity", "(m/s²)/m"),
    "pitch_accel": ("pitch acceleration", "(rad/s²)/m"),
    "seat_accel_z": ("vertical seat acceleration", "(m/s²)/m"),
    "seat_accel_x": ("fore-aft seat acceleration", "(m/s²)/m"),
    "front_body_accel": ("body acceleration over the front axle", "(m/s²)/m"),
    "rear_body_accel": ("body acceleration over the rear axle", "(m/s²)/m"),
}
_FAMILY_STYLE = {"heave": ("C3", "v"), "pitch": ("C0", "^")}


def _frame(data, arg: str, columns):
    """``data`` as a DataFrame with ``columns``, else a SuspoptError naming ``arg``."""
    import pandas as pd

    if isinstance(data, Mapping):
        data = pd.DataFrame(dict(data))
    if not isinstance(data, pd.DataFrame):
        raise SuspoptError(f"{arg} must be a pandas DataFrame or a mapping of column name -> "
                           f"values, got {type(data).__name__}")
    missing = [c for c in columns if c not in data.columns]
    if missing:
        raise SuspoptError(f"{arg} has no column {missing[0]!r}; it needs {', '.join(columns)}")
    return data


@styled
def transfer_figure(f_hz, magnitudes: Mapping, notches, speed_kmh: float | None = None,
                    title: str | None = None) -> Figure:
    """|H| in dB of half-car outputs, one panel each, with the wheelbase-filter notches.

    Parameters
    ----------
    f_hz : array_like
        Frequencies [Hz], shape (n,).
    magnitudes : mapping output -> array
        |H| (or complex H) of each output of :data:`HALF_CAR_LABELS`, shape (n,)
        [output unit per m of road displacement at the front wheel].
    notches : DataFrame or mapping of columns
        ``output``, ``family`` ("heave" or "pitch"), ``symmetric_hz`` and ``notch_hz``
        [Hz] (:func:`suspopt.report.model_section.find_notches`): each found notch is
        marked at its minimum, each symmetric-car zero by a thin dotted line.
    speed_kmh : float, optional
        The speed [km/h], for the title.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    if not isinstance(magnitudes, Mapping) or not magnitudes:
        raise SuspoptError("magnitudes must be a non-empty mapping output -> |H| array, got "
                           f"{type(magnitudes).__name__}")
    unknown = [o for o in magnitudes if o not in HALF_CAR_LABELS]
    if unknown:
        raise SuspoptError(f"magnitudes names output {unknown[0]!r}; known: "
                           f"{', '.join(HALF_CAR_LABELS)}")
    notches = _frame(notches, "notches", ("output", "family", "symmetric_hz", "notch_hz"))
    f = np.asarray(f_hz, dtype=float)
    n = len(magnitudes)
    fig = Figure(figsize=(WIDTH, 3.3 * n + 1.8), layout="constrained")
    for k, (output, h) in enumerate(magnitudes.items()):
        ax = fig.add_subplot(n, 1, k + 1)
        mag = np.abs(np.asarray(h))
        if mag.shape != f.shape:
            raise SuspoptError(f"magnitudes[{output!r}] has shape {mag.shape}; f_hz has "
                               f"{f.shape}")
        db = 20.0 * np.log10(np.maximum(mag, 1e-300))
        ax.semilogx(f, db, color="k", lw=1.4, label="|H|")
        ax.set_ylim(max(db.min(), db.max() - 80.0) - 5.0, db.max() + 8.0)
        mine = notches[notches["output"] == output]
        for family, (color, marker) in _FAMILY_STYLE.items():
            rows = mine[mine["family"] == family]
            for j, fs in enumerate(rows["symmetric_hz"]):
                ax.axvline(fs, color=color, ls=":", lw=0.9, alpha=0.7,
                           label=f"symmetric-car {family} zero" if j == 0 else None)
            fn = rows["notch_hz"].to_numpy(dtype=float)
            if fn.size:  # at the computed minimum where the table gives |H| there
                at = (20.0 * np.log10(np.maximum(rows["gain"].to_numpy(dtype=float), 1e-300))
                      if "gain" in rows.columns else np.interp(fn, f, db))
                ax.plot(fn, np.maximum(at, ax.get_ylim()[0]), ls="none", marker=marker,
                        color=color, ms=6, clip_on=False, label=f"{family} notch (computed)")
        what, unit = HALF_CAR_LABELS[output]
        ax.set_title(f"{output}: {what}")
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(f"|H| [dB re 1 {unit}]")
        plain_log_ticks(ax.xaxis)
        ax.set_xlim(f.min(), f.max())
        ax.grid(True, which="both", alpha=0.3)
    handles = {}
    for ax in fig.axes:
        for h, lb in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(lb, h)
    fig.legend(list(handles.values()), list(handles), loc="outside lower center")
    speed = "" if speed_kmh is None else f" at {float(speed_kmh):g} km/h"
    fig.suptitle(title or f"Half car: road → heave, pitch and seat{speed}")
    return fig


@styled
def seat_plan_figure(plans, exposure_limit: float | None = 1.15,
                     title: str | None = None) -> Figure:
    """Speed plans evaluated at the seat: speeds, A(8) per axis at the seat, trips per day.

    Parameters
    ----------
    plans : DataFrame or mapping of columns
        One row per plan and segment: ``plan``, ``segment``, ``speed_kmh`` [km/h] and,
        per plan (repeated on its rows), ``plan_seat_A_z8`` and ``plan_seat_1.4A_x8``
        [m/s^2] (A_z(8) and 1.4 A_x(8) at the seat) and ``plan_trips_per_day``
        (:func:`suspopt.report.model_section.seat_plan_step`'s ``plan_table``).
    exposure_limit : float, optional
        The A(8) limit to draw [m/s^2].
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    t = _frame(plans, "plans", ("plan", "segment", "speed_kmh", "plan_seat_A_z8",
                                "plan_seat_1.4A_x8", "plan_trips_per_day"))
    labels = list(dict.fromkeys(t["plan"]))
    segments = list(dict.fromkeys(t["segment"]))
    n = len(labels)
    heights = [0.9 + 0.36 * n * len(segments), 0.9 + 0.36 * 2 * n, 0.9 + 0.42 * n]
    fig = Figure(figsize=(WIDTH, sum(heights) + 2.2), layout="constrained")
    gs = fig.add_gridspec(3, 1, height_ratios=heights)
    ax = fig.add_subplot(gs[0])
    speeds = {lb: t[t["plan"] == lb].set_index("segment")["speed_kmh"].astype(float).to_dict()
              for lb in labels}
    grouped_hbars(ax, segments, labels, speeds, "{:.1f}")
    ax.set_xlabel("speed [km/h]")
    ax.set_xlim(0, 1.25 * float(t["speed_kmh"].max()))
    ax.set_title("(a) speed per segment")
    ax.grid(True, axis="x", alpha=0.3)
    short = {p: textwrap.fill(str(p), 16) for p in labels}
    first = t.drop_duplicates("plan").set_index("plan")
    ax2 = fig.add_subplot(gs[1])
    axes = {"A_z(8) (Wk)": "plan_seat_A_z8", "1.4 A_x(8) (Wd)": "plan_seat_1.4A_x8"}
    values = {name: {short[p]: float(first.loc[p, col]) for p in labels}
              for name, col in axes.items()}
    grouped = grouped_hbars(ax2, [short[p] for p in labels], list(axes), values, "{:.3f}",
                             colors={name: "0.75" for name in axes})
    for bars, hatch in zip(grouped, ("", "//"), strict=True):
        for bar in bars:
            bar.set_hatch(hatch)
            bar.set_edgecolor("k")
    if exposure_limit is not None:
        ax2.axvline(exposure_limit, color="k", ls="--", lw=1.2,
                    label=f"limit {exposure_limit:g} m/s²")
    top = max([float(first[c].max()) for c in axes.values()] + [exposure_limit or 0.0])
    ax2.set_xlim(0, 1.3 * top)
    ax2.set_xlabel("daily exposure at the seat [m/s²]")
    ax2.set_title("(b) A(8) at the seat, per axis")
    ax2.grid(True, axis="x", alpha=0.3)
    hbar_panel(fig.add_subplot(gs[2]), [short[p] for p in labels],
                [float(first.loc[p, "plan_trips_per_day"]) for p in labels], "{:.3f}",
                "trips per day [-]", "(c) trips per day")
    handles, names = ax.get_legend_handles_labels()
    for h, lb in zip(*ax2.get_legend_handles_labels(), strict=True):
        handles.append(h)
        names.append(lb)
    fig.legend(handles, names, loc="outside lower center")
    fig.suptitle(title or "Speed plans at the seat and at the body")
    return fig


def _heat(fig, ax, front_hz, rear_hz, values, label, olley, own, best):
    """One heat map over front (x) x rear (y) ride frequency with Olley's band."""
    mesh = ax.pcolormesh(front_hz, rear_hz, np.asarray(values).T, shading="nearest",
                         cmap="viridis")
    fig.colorbar(mesh, ax=ax, label=label)
    x = np.array([front_hz.min(), front_hz.max()])
    ax.fill_between(x, olley[0] * x, olley[1] * x, facecolor="w", alpha=0.25, edgecolor="k",
                    ls="--", label=f"Olley: f_r / f_f = {olley[0]:g}-{olley[1]:g}")
    for r in olley:
        ax.plot(x, r * x, color="w", lw=1.0, ls="--")
    ax.plot(*own, ls="none", marker="o", mfc="none", mec="r", ms=9, mew=2, label="own design")
    for (fx, fy), name, marker in best:
        ax.plot(fx, fy, ls="none", marker=marker, color="orange", ms=11, mec="k", label=name,
                clip_on=False, zorder=5)
    ax.set_xlim(front_hz.min(), front_hz.max())
    ax.set_ylim(rear_hz.min(), rear_hz.max())
    ax.set_xlabel("front ride frequency f_f [Hz]")
    ax.set_ylabel("rear ride frequency f_r [Hz]")


@styled
def flat_ride_figure(front_hz, rear_hz, grid: Mapping, line, own: Mapping,
                     olley=(1.1, 1.3), title: str | None = None) -> Figure:
    """Flat ride: pitch and seat comfort over front x rear ride frequency, and along a line.

    Parameters
    ----------
    front_hz, rear_hz : array_like
        Grid axes [Hz], shapes (n,) and (m,).
    grid : mapping
        ``pitch_accel_rms`` [rad/s^2] and ``seat_value`` [m/s^2], each (n, m): rows
        front, columns rear.
    line : DataFrame or mapping of columns
        ``ratio_rear_to_front``, ``front_ride_hz``, ``rear_ride_hz``,
        ``pitch_accel_rms`` and ``seat_value`` along a line of designs.
    own : mapping
        ``front_ride_hz`` and ``rear_ride_hz`` of the car's own design [Hz].
    olley : (float, float)
        Olley's band of the ratio f_r / f_f to draw [-].
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.ticker import NullLocator

    ff, fr = np.asarray(front_hz, dtype=float), np.asarray(rear_hz, dtype=float)
    if not isinstance(grid, Mapping):
        raise SuspoptError(f"grid must be a mapping column -> (n, m) array, got "
                           f"{type(grid).__name__}")
    cols = ("pitch_accel_rms", "seat_value")
    for c in cols:
        if c not in grid or np.shape(grid[c]) != (ff.size, fr.size):
            raise SuspoptError(f"grid[{c!r}] must be an array of shape {(ff.size, fr.size)} "
                               f"(front_hz x rear_hz)")
    line = _frame(line, "line", ("ratio_rear_to_front", "front_ride_hz", "rear_ride_hz")
                  + cols)
    if not isinstance(own, Mapping) or not {"front_ride_hz", "rear_ride_hz"} <= set(own):
        raise SuspoptError("own must be a mapping with front_ride_hz and rear_ride_hz [Hz]")
    own_xy = (float(own["front_ride_hz"]), float(own["rear_ride_hz"]))
    fig = Figure(figsize=(WIDTH, 14.0), layout="constrained")
    gs = fig.add_gridspec(3, 1)
    labels = {"pitch_accel_rms": "rms pitch acceleration [rad/s²]",
              "seat_value": "seat: max(a_wz, 1.4 a_wx) [m/s²]"}
    for k, c in enumerate(cols):
        ax = fig.add_subplot(gs[k])
        g = np.asarray(grid[c])
        i, j = np.unravel_index(int(np.argmin(g)), g.shape)
        b = int(np.argmin(line[c].to_numpy()))
        best = [((ff[i], fr[j]), "grid minimum", "*"),
                ((line["front_ride_hz"].iloc[b], line["rear_ride_hz"].iloc[b]),
                 "minimum on the line", "D")]
        _heat(fig, ax, ff, fr, g, labels[c], olley, own_xy, best)
        inside = (line["front_ride_hz"] >= ff.min()) & (line["front_ride_hz"] <= ff.max())
        ax.plot(line["front_ride_hz"][inside], line["rear_ride_hz"][inside], color="r", lw=1.0,
                label="line: own mean ride frequency")
        ax.set_title(f"({'ab'[k]}) {labels[c].split(' [')[0]}")
    fig.legend(*fig.axes[0].get_legend_handles_labels(), loc="outside lower center")
    ax = fig.add_subplot(gs[2])
    r = line["ratio_rear_to_front"].to_numpy(dtype=float)
    ax.axvspan(*olley, color="0.85", label=f"Olley {olley[0]:g}-{olley[1]:g}")
    for k, c in enumerate(cols):
        v = line[c].to_numpy(dtype=float)
        rel = v / np.interp(own_xy[1] / own_xy[0], r, v)
        ax.semilogx(r, rel, color=f"C{k}", lw=1.6, label=labels[c].split(" [")[0])
        b = int(np.argmin(v))
        ax.plot(r[b], rel[b], marker="D", color=f"C{k}", mec="k")
    ax.axvline(own_xy[1] / own_xy[0], color="r", lw=1.0, ls="--", label="own ratio")
    ax.set_xlabel("rear / front ride frequency f_r / f_f [-]")
    ax.set_ylabel("relative to the own design [-]")
    ticks = [t for t in (0.5, 0.6, 0.8, 1.0, 1.2, 1.5, 2.0, 2.5)
             if r.min() * (1 - 1e-9) <= t <= r.max() * (1 + 1e-9)]
    ax.set_xticks(ticks, [f"{t:g}" for t in ticks])
    ax.xaxis.set_minor_locator(NullLocator())
    ax.set_title("(c) along the line of the own mean ride frequency")
    ax.grid(True, which="both", alpha=0.3)
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo, hi + 0.75 * (hi - lo))  # room above the curves for the legend
    ax.legend(loc="upper center")
    fig.suptitle(title or "Flat ride: front / rear ride frequencies")
    return fig
