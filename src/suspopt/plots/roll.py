"""Figures of roll and the lateral seat axis: the seat's axes against speed, the anti-roll bar.

Plain arrays in, a matplotlib Figure out (no computation): the report's roll section
(:mod:`suspopt.report.roll`) draws with these, as anyone may with their own numbers.
Panels stack at :data:`~suspopt.plots.style.WIDTH` (:mod:`.style`).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure

from .style import WIDTH, styled

__all__ = ["seat_axes_figure", "anti_roll_figure"]

_AXIS_LABEL = {"z": "a_wz (Wk)", "x": "1.4 a_wx (Wd)", "y": "1.4 a_wy (Wd)"}
_AXIS_STYLE = {"z": ("k", "o"), "x": ("tab:blue", "s"), "y": ("tab:red", "^")}


@styled
def seat_axes_figure(speeds_kmh, full: Mapping, half: Mapping, roll=None,
                     title: str | None = None) -> Figure:
    """The seat's k a_w per axis against speed, two-track car (solid) and one-track
    car (dashed), and (optionally) the rms roll acceleration.

    Parameters
    ----------
    speeds_kmh : array (S,)
        Speeds [km/h].
    full, half : mapping axis ("z", "x", "y") -> array (S,)
        k a_w [m/s^2] of the full car and of the half car (axes it lacks left out).
    roll : array (S,), optional
        The full car's rms roll acceleration [rad/s^2] (a second panel).
    title : str, optional
    """
    v = np.asarray(speeds_kmh, dtype=float)
    rows = 2 if roll is not None else 1
    fig = Figure(figsize=(WIDTH, 3.4 * rows + 1.4), layout="constrained")
    ax = fig.add_subplot(rows, 1, 1)
    for axis, values in full.items():
        color, marker = _AXIS_STYLE[axis]
        ax.plot(v, np.asarray(values, dtype=float), color=color, marker=marker,
                label=f"full car {_AXIS_LABEL[axis]}")
    for axis, values in half.items():
        color, _marker = _AXIS_STYLE[axis]
        ax.plot(v, np.asarray(values, dtype=float), color=color, ls="--",
                label=f"half car {_AXIS_LABEL[axis]}")
    ax.set_xlabel("speed [km/h]")
    ax.set_ylabel("k a_w at the seat [m/s²]")
    ax.set_title("(a) the seat's axes")
    ax.grid(True, alpha=0.3)
    ax.set_ylim(bottom=0.0)
    ax.legend(loc="upper left", fontsize=12)
    if roll is not None:
        ax2 = fig.add_subplot(rows, 1, 2)
        ax2.plot(v, np.asarray(roll, dtype=float), color="tab:purple", marker="o")
        ax2.set_xlabel("speed [km/h]")
        ax2.set_ylabel("rms roll accel. [rad/s²]")
        ax2.set_title("(b) body roll (full car)")
        ax2.grid(True, alpha=0.3)
        ax2.set_ylim(bottom=0.0)
    fig.suptitle(title or "Seat vibration per axis against speed")
    return fig


@styled
def anti_roll_figure(bars, seat_y, tyre_ratio, roll_hz=None, title: str | None = None
                     ) -> Figure:
    """The anti-roll bar's trade-off: seat 1.4 a_wy and the largest tyre-force ratio over
    the bar's stiffness, and one against the other.

    Parameters
    ----------
    bars : array (B,)
        Front bar stiffness [N m/rad] (the x axis, in kN m/rad).
    seat_y : array (B,)
        1.4 a_wy at the seat [m/s^2].
    tyre_ratio : array (B,)
        The largest wheel's rms dynamic tyre force / static load [-].
    roll_hz : array (B,), optional
        The roll mode's natural frequency [Hz] (annotated on the trade-off).
    title : str, optional
    """
    k = np.asarray(bars, dtype=float) / 1e3
    y, t = np.asarray(seat_y, dtype=float), np.asarray(tyre_ratio, dtype=float)
    fig = Figure(figsize=(WIDTH, 8.2), layout="constrained")
    ax = fig.add_subplot(2, 1, 1)
    ax.plot(k, y, color="tab:red", marker="^", label="seat 1.4 a_wy")
    ax.set_xlabel("front anti-roll bar [kN m/rad]")
    ax.set_ylabel("1.4 a_wy [m/s²]", color="tab:red")
    ax.grid(True, alpha=0.3)
    twin = ax.twinx()
    twin.plot(k, t, color="k", marker="o", label="largest F_rms / F_static")
    twin.set_ylabel("F_rms / F_static [-]")
    ax.set_title("(a) against the bar's stiffness")
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = twin.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, loc="upper center", bbox_to_anchor=(0.5, -0.22), ncol=1,
              fontsize=12)
    ax2 = fig.add_subplot(2, 1, 2)
    ax2.plot(t, y, color="0.3", marker="o")
    for i in (0, len(k) - 1):
        note = f"{k[i]:g} kN m/rad"
        if roll_hz is not None:
            note += f"\nroll {float(np.asarray(roll_hz)[i]):.2f} Hz"
        ax2.annotate(note, (t[i], y[i]), textcoords="offset points", xytext=(6, -4 if i else 6),
                     fontsize=12)
    ax2.set_xlabel("largest F_rms / F_static [-]")
    ax2.set_ylabel("1.4 a_wy [m/s²]")
    ax2.set_title("(b) the trade-off")
    ax2.grid(True, alpha=0.3)
    ax2.margins(x=0.35, y=0.15)
    fig.suptitle(title or "Anti-roll bar: lateral seat vibration against tyre load")
    return fig
