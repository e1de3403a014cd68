"""The figures' page style: one column of panels, sized so that text stays legible on a phone.

A figure is drawn :data:`WIDTH` inches wide with no text smaller than :data:`SMALLEST`
points, so that on a page whose text column is ``D`` CSS pixels wide (the PNG scaled to
the column: CSS ``img {max-width: 100%}``) its smallest text displays at
``SMALLEST * D / (72 * WIDTH)`` CSS pixels, i.e. ``0.75`` times that in points (a CSS pixel
is 0.75 pt, CSS Values and Units Level 3, 5.2): at ``D = 360`` px (a 390 px wide phone less
the page's margins) 12 pt text in a 4.8 in figure displays at 12.5 px = 9.4 pt, above the
9 pt the report promises (issue 19, section 5).  Multi-panel figures stack their panels
vertically at that width instead of side by side.
"""

from __future__ import annotations

import functools
import textwrap

__all__ = ["WIDTH", "SMALLEST", "STYLE", "styled", "finish", "displayed_points", "plain_tick",
           "kilo_tick", "plain_log_ticks"]

#: Figure width [in].
WIDTH = 4.8
#: Smallest text in a figure [pt]: tick labels, legends, annotations.
SMALLEST = 12.0
#: matplotlib rcParams of the style (nothing smaller than :data:`SMALLEST`).
STYLE = {"font.size": SMALLEST, "axes.titlesize": 13.0, "axes.labelsize": 12.5,
         "xtick.labelsize": SMALLEST, "ytick.labelsize": SMALLEST,
         "legend.fontsize": SMALLEST, "legend.title_fontsize": SMALLEST,
         "figure.titlesize": 13.5, "legend.framealpha": 0.9}
#: Characters per line of a wrapped figure title / panel title at :data:`WIDTH` (a panel
#: with long tick labels on its y axis is narrower than the figure).
_TITLE_CHARS = 38
_PANEL_CHARS = 30


def plain_tick(x, _pos) -> str:
    """A tick label 0.1, 1, 10 (``%g``) rather than 10^-1, 10^0, 10^1: a FuncFormatter's
    function at module level, so that the figures pickle."""
    return f"{x:g}"


def plain_log_ticks(axis) -> None:
    """Label a log ``axis`` 0.1, 1, 10 rather than 10^-1, 10^0, 10^1 (:func:`plain_tick`)."""
    from matplotlib.ticker import FuncFormatter

    axis.set_major_formatter(FuncFormatter(plain_tick))


def kilo_tick(x, _pos) -> str:
    """A tick label in thousands of the axis unit (N/m on a kN/m axis; ``%g``)."""
    return f"{x / 1000:g}"


def displayed_points(font_pt: float, figure_in: float, shown_px: float) -> float:
    """Text of ``font_pt`` [pt] in a figure ``figure_in`` [in] wide shown ``shown_px`` CSS
    pixels wide, as displayed [pt]: font_pt * shown_px / (96 figure_in) (96 CSS px an inch)."""
    return font_pt * shown_px / (96.0 * figure_in)


def finish(fig):
    """Apply the style's sizes to what matplotlib creates lazily (ticks) and wrap titles."""
    for ax in fig.axes:
        ax.tick_params(labelsize=SMALLEST)
        title = ax.get_title()
        if len(title) > _PANEL_CHARS and "\n" not in title:
            ax.set_title(textwrap.fill(title, _PANEL_CHARS))
    sup = getattr(fig, "_suptitle", None)
    if sup is not None and len(sup.get_text()) > _TITLE_CHARS:
        sup.set_text(textwrap.fill(sup.get_text(), _TITLE_CHARS))
    return fig


def styled(fn):
    """Decorate a figure function: it draws under :data:`STYLE`, then :func:`finish`."""
    import matplotlib

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with matplotlib.rc_context(STYLE):
            return finish(fn(*args, **kwargs))

    return wrapper
