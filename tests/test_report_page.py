"""The report page's HTML on narrow screens (issue 19 s5): every table cell carries its
column's header (``data-label``) so that stacked rows hide no column, each table has a
breakpoint with its stacked-rows rule, and figures never display their text under 9 pt.

Fast: html_table / page_css on small frames, no study computed (the page of the real
report is checked by tests/test_report.py with :func:`tables_of`)."""

import re
from html.parser import HTMLParser

import pandas as pd
import pytest

from suspopt.plots.style import SMALLEST, WIDTH, displayed_points
from suspopt.report import render


class _Tables(HTMLParser):
    """[(box class, [header texts], [[(data-label, cell text), ...] per row])]."""

    def __init__(self):
        super().__init__()
        self.tables, self._box, self._cell, self._attrs = [], "", None, {}

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "div" and "tbl" in (a.get("class") or "").split():
            self._box = a["class"]
        elif tag == "table":
            self.tables.append((self._box, [], []))
        elif tag == "tr" and self.tables:
            self.tables[-1][2].append([])
        elif tag in ("th", "td"):
            self._cell, self._attrs = [], a

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)

    def handle_endtag(self, tag):
        if tag in ("th", "td") and self._cell is not None:
            text = "".join(self._cell)
            if tag == "th":
                self.tables[-1][1].append(text)
            else:
                self.tables[-1][2][-1].append((self._attrs.get("data-label"), text))
            self._cell = None


def tables_of(page: str):
    """The tables of an HTML page: [(box class, headers, rows of (label, text))]."""
    p = _Tables()
    p.feed(page)
    return [(box, heads, [r for r in rows if r]) for box, heads, rows in p.tables]


def check_tables(page: str) -> int:
    """Assert that every table of ``page`` labels each cell with its column's header and
    names a breakpoint whose stacked-rows rule the page's CSS has; return the count."""
    css = page.split("<style>", 1)[1].split("</style>", 1)[0] if "<style>" in page else \
        render.page_css()
    tables = tables_of(page)
    for box, heads, rows in tables:
        assert heads and rows, box
        for row in rows:
            assert [label for label, _ in row] == heads, (heads, row)
        (n,) = re.findall(r"\bbp-(\d+)\b", box)
        assert int(n) in render._BREAKPOINTS_REM
        assert f"@media (max-width:{int(n) - 0.01}rem){{.bp-{n} table,.bp-{n} tbody" in css
        assert f".bp-{n} td::before{{content:attr(data-label)" in css
    return len(tables)


def test_every_cell_is_labelled_with_its_header_even_with_quotes():
    df = pd.DataFrame({"design": ["own 'x' <b>", "free"], "at_edge": ["no", "yes"],
                       "speed_kmh": [80.0, 110.0]})
    page = render.html_table(df)
    assert "data-label='at the box&#x27;s edge'" in page  # a quote cannot end the attribute
    (box, heads, rows), = tables_of(page)
    assert heads == ["design", "at the box's edge", "speed [km/h]"]
    assert rows[0] == [("design", "own 'x' <b>"), ("at the box's edge", "no"),
                       ("speed [km/h]", "80")]
    assert check_tables(page) == 1


def test_wider_tables_stack_at_wider_screens_and_wide_ones_leave_the_column():
    narrow = pd.DataFrame({"quantity": ["a [m]"], "value": [1.0]})
    wide = pd.DataFrame({f"plan_exposure_a8_{k}": [1.23456789] for k in range(12)})
    bp = [int(re.findall(r"bp-(\d+)", render.html_table(df))[0]) for df in (narrow, wide)]
    assert bp[0] < bp[1]
    # a 2-column table stacks only on the narrowest phones; 12 numeric columns are wider
    # than the text column (52rem) and get the rule that widens their box where it fits
    assert bp[0] <= 28 and bp[1] > render._COLUMN_REM
    assert f"@media (min-width:{bp[1]}rem){{.bp-{bp[1]}{{width:max-content" in render.page_css()
    # the estimate is an upper bound of the cells' own text width (6 px a character)
    heads = ["a", "b"]
    assert render.table_width_px(heads, [["x" * 40, "1" * 30]]) > 6 * (9 + 30)


def test_figures_never_display_text_under_9_pt_and_say_when_they_scroll():
    css = render.page_css()
    assert f"min-width:{render.FIGURE_MIN_PX}px" in css and "figure{" in css
    assert "overflow-x:auto" in css.split("figure{", 1)[1].split("}", 1)[0]
    shown = displayed_points(SMALLEST, WIDTH, render.FIGURE_MIN_PX)
    assert 9.0 <= shown == pytest.approx(render.FIGURE_MIN_PT, abs=0.05)
    # the hint shows exactly where the figure box (screen less 2 x 8 px padding and its
    # two 1 px borders) is narrower than the image's minimum width
    (below,) = re.findall(r"@media \(max-width:([\d.]+)px\)\{\.hint\{display:block\}\}", css)
    assert float(below) < render.FIGURE_MIN_PX + 18 <= float(below) + 0.05
    assert "pre{white-space:pre-wrap" in css  # the command line wraps, never widens the page
