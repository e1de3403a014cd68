"""Horizontal bar panels of the figures: one value label per bar, on its own line.

Vertical bars side by side put their value labels next to each other, where they
overlapped at the page's width (issue 19: the speed-plan figure's panel (a)); a
horizontal bar's label sits right of its end, one bar a line.
"""

from __future__ import annotations

import numpy as np

__all__ = ["bar_labels", "grouped_hbars", "hbar_panel"]


def bar_labels(ax, bars, fmt):
    """Each horizontal bar's value just right of its end, on a white box above the lines
    (a limit line through a label's digits made them hard to read, issue 19 section 5)."""
    for b in bars:
        w = b.get_width()
        ax.annotate(fmt.format(w), (w, b.get_y() + b.get_height() / 2),
                    textcoords="offset points", xytext=(3, 0), ha="left", va="center",
                    zorder=5, bbox={"boxstyle": "square,pad=0.1", "fc": "white",
                                    "ec": "none", "alpha": 0.85})


def grouped_hbars(ax, groups, labels, values, fmt, colors=None):
    """Horizontal bars: one group per ``groups`` entry (top to bottom), one bar per label.

    ``values[label][group]``; bars are labelled with their value (``fmt``); returns the
    bar containers.  Horizontal bars keep each value label on its own line (vertical
    bars' labels overlapped, issue 19)."""
    n = len(labels)
    height = 0.8 / max(n, 1)
    ys = np.arange(len(groups))[::-1].astype(float)
    out = []
    for j, label in enumerate(labels):
        bars = ax.barh(ys + ((n - 1) / 2 - j) * height, [values[label][g] for g in groups],
                       height, color=(colors or {}).get(label, f"C{j}"), label=label)
        bar_labels(ax, bars, fmt)
        out.append(bars)
    ax.set_yticks(ys, groups)
    return out


def hbar_panel(ax, labels, values, fmt, xlabel, title, limit=None, limit_label=None,
                headroom=1.3):
    """One bar per plan (top to bottom), value labels, an optional limit line."""
    ys = np.arange(len(labels))[::-1]
    bars = ax.barh(ys, values, color=[f"C{j}" for j in range(len(labels))])
    bar_labels(ax, bars, fmt)
    if limit is not None:
        ax.axvline(limit, color="k", ls="--", lw=1.3, label=limit_label)
    ax.set_yticks(ys, labels)
    ax.set_xlabel(xlabel)
    ax.set_xlim(0, max(list(values) + [limit or 0], default=1) * headroom)
    ax.set_title(title)
    ax.grid(True, axis="x", alpha=0.3)
