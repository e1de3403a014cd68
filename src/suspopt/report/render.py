"""The report's pages: numbers formatted for people, Markdown (``report.md``) and HTML.

Text that comes from the user's files (segment names) is made safe for each
format: one line, and ``|`` escaped inside Markdown table cells.
"""

from __future__ import annotations

import base64
import html
import math
import re
from pathlib import Path

import numpy as np

from .. import __version__
from ..plots.style import SMALLEST, WIDTH
from .band import band_text

#: Titles the intro names (the sections' own, :mod:`.prose`).
INPUTS_SECTION = "Inputs"
BAND_SECTION = "What the band leaves out"

__all__ = ["FIGURE_MIN_PT", "FIGURE_MIN_PX", "FIGURE_HINT", "page_css", "table_width_px",
           "table_breakpoint", "TABLE_NOTES", "COLUMN_HEADERS", "INPUTS_SECTION",
           "BAND_SECTION", "column_header",
           "format_number", "short_sci", "proof_text", "inline", "markdown_table", "html_table",
           "shown_columns", "numbers_frame", "notes", "markdown_page", "html_page"]

#: table name -> what the Files list says of it.
#: ``{band}`` is replaced by the band of the report's rms values (e.g. '0.1-50 Hz').
TABLE_NOTES = {
    "natural_frequencies": "natural frequencies (Eqs. 23-24) and exact modes [Hz, -]",
    "rms_vs_damping": "Task 2 design grid: rms acceleration [m/s^2], tyre force [N], travel [m] "
                      "over {band}",
    "optimal_damping": "optimal damping per stiffness, grid and continuous [Ns/m] (rms over "
                       "{band})",
    "optimal_damping_continuous": "continuous optimal damping on a fine stiffness axis [Ns/m] "
                                  "(rms over {band})",
    "pareto_front": "comfort/grip Pareto front [N/m, Ns/m, m/s^2, N, m] (rms over {band})",
    "mean_optimal_points": "the report's mean-optimal settings evaluated [N/m, Ns/m, m/s^2, N, m] "
                           "(rms over {band})",
    "weighted_rms_vs_speed": "Wk-weighted rms acceleration per segment against speed [km/h, m/s^2] "
                             "over {band}",
    "speed_plans": "speed plans per segment [km/h, m/s^2, h, -, m] with A(8) and trips (rms over "
                   "{band})",
    "codesign": "co-designed suspension and speeds [N/m, Ns/m, -, m/s^2, km/h] (rms over {band})",
    "band_tail": "each optimised plan's limited quantities over {band} and over the whole axis, "
                 "the margin and the share of it the tail takes [limit's unit, -, %]",
    "half_car_notches": "half car: the wheelbase-filter notches of |H| found per output, with "
                        "the symmetric-car zeros and the symmetric twin's [Hz, unit/m, dB]",
    "half_car_speed_plans": "half car: the plans optimised at the seat and at the body, each "
                            "evaluated at the seat [km/h, h, m/s^2] (rms over {band})",
    "half_car_flat_ride": "half car: flat ride, the own design and the best front/rear springs "
                          "per objective [N/m, Hz, -, rad/s^2, m/s^2] (rms over {band})",
    "half_car_flat_ride_grid": "half car: every flat-ride design, the grid and the line of the "
                               "own mean ride frequency [N/m, Hz, -, rad/s^2, m/s^2] (rms over "
                               "{band})",
}

#: The page's style: a text column at most 52rem wide; figures scale to it (never wider,
#: never narrower than :data:`FIGURE_MIN_PX`: below that their box scrolls sideways and a
#: hint says so); tables wrap their headers; a table wider than the screen (or than the
#: column) is shown as stacked rows below its breakpoint (:func:`table_breakpoint`), each
#: cell labelled with its column's header (``data-label``), so that no column is hidden.
_CSS = ("body{font-family:system-ui,sans-serif;max-width:52rem;margin:1.5rem auto;"
        "padding:0 12px;line-height:1.45;color:#222;overflow-wrap:break-word}"
        "img{display:block;max-width:100%;width:36rem;min-width:{fig_min}px;height:auto;"
        "margin:.5rem auto}"
        "figure{margin:.8rem 0;border:1px solid #ddd;overflow-x:auto}"
        "figcaption{font-size:.9rem;color:#555;padding:.2rem .5rem}"
        ".hint{display:none;margin:0;padding:.2rem .5rem;font-size:.85rem;color:#a33;"
        "position:sticky;left:0}"
        "@media (max-width:{hint_below}px){.hint{display:block}}"
        "pre{white-space:pre-wrap;overflow-wrap:anywhere}"
        ".tbl{max-width:100%;overflow-x:auto;margin:.5rem 0}"
        "table{border-collapse:collapse;font-size:.85rem}"
        "td,th{border:1px solid #ccc;padding:.2rem .45rem;text-align:right}"
        "th{background:#f4f4f4;vertical-align:bottom;min-width:4.5em;white-space:normal}"
        "td{white-space:nowrap}td:first-child,th:first-child{text-align:left}"
        "td:first-child{white-space:normal;min-width:9em}"
        ".finding{background:#eef5ff;border-left:4px solid #3a78c2;padding:.4rem .8rem}"
        ".note{background:#fff7e0;padding:.4rem .8rem}nav ol{padding-left:1.6rem}"
        "h2{margin-top:2rem}"
        "@media (max-width:30rem){body{padding:0 8px}}"
        "{breakpoints}")

#: The smallest size figure text may display at [pt] (issue 19 s5: >= 9 pt), and the
#: displayed width [CSS px] that gives it (:func:`suspopt.plots.style.displayed_points`):
#: an image is never shown narrower (its box scrolls sideways below it).
FIGURE_MIN_PT = 9.25
FIGURE_MIN_PX = math.ceil(FIGURE_MIN_PT * 96.0 * WIDTH / SMALLEST)
#: The page's side padding at most [CSS px] and the figure box's two borders.
_PAGE_PAD_PX, _FIG_BORDERS_PX = 12, 2
#: Viewport widths [rem] at which a table may switch to stacked rows (one class each).
_BREAKPOINTS_REM = (24, 28, 32, 36, 40, 44, 48, 52, 56, 64, 72, 80, 88, 96)
#: The text column's width [rem] (body max-width) and the font size of tables [px].
_COLUMN_REM, _TABLE_FONT_PX = 52, 0.85 * 16
#: Average advance of a character of the page's sans-serif font [em] (digits 0.55-0.64,
#: measured in headless Chromium); used only to choose a table's breakpoint, on the safe side.
_CHAR_EM = 0.62


def _stacked_rules(p: str) -> str:
    """The CSS that shows the tables in ``p`` as stacked rows: one block per row, each cell
    a line 'header ... value' (the header from its ``data-label``); the header row hidden
    from view but kept for screen readers."""
    return (f"{p} table,{p} tbody,{p} tr,{p} td{{display:block;width:auto}}"
            f"{p} thead{{position:absolute;width:1px;height:1px;overflow:hidden;"
            "clip:rect(0 0 0 0)}"
            f"{p} tr{{border:1px solid #ccc;margin:0 0 .5rem}}"
            f"{p} td{{border:0;border-top:1px solid #eee;display:flex;"
            "justify-content:space-between;gap:.75rem;white-space:normal;text-align:right;"
            "min-width:0;overflow-wrap:anywhere}"
            f"{p} td::before{{content:attr(data-label);text-align:left;color:#555;"
            "flex:0 1 60%}"
            f"{p} td:first-child{{background:#f4f4f4;font-weight:600;border-top:0}}")


def page_css() -> str:
    """The page's style sheet (:data:`_CSS` with its figure widths and table breakpoints)."""
    rules = []
    for n in _BREAKPOINTS_REM:
        rules.append(f"@media (max-width:{n - 0.01}rem){{{_stacked_rules(f'.bp-{n}')}}}")
        if n > _COLUMN_REM:  # wider than the text column: wider than it where the screen is
            rules.append(f"@media (min-width:{n}rem){{.bp-{n}{{width:max-content;"
                         f"max-width:min(calc(100vw - {2 * _PAGE_PAD_PX}px),{n}rem);"
                         "margin-left:50%;transform:translateX(-50%)}}")
    hint_below = FIGURE_MIN_PX + _FIG_BORDERS_PX + 2 * 8 - 0.02  # narrow padding: 8 px
    return (_CSS.replace("{fig_min}", str(FIGURE_MIN_PX))
            .replace("{hint_below}", f"{hint_below:g}").replace("{breakpoints}", "".join(rules)))


def table_width_px(headers, rows) -> float:
    """An upper estimate of the narrowest width [CSS px] at which a table of ``headers``
    and ``rows`` (cell texts) shows every column uncut (headers wrap at spaces, the first
    column's cells too, the other cells do not; :data:`_CSS`)."""
    char = _CHAR_EM * _TABLE_FONT_PX
    total = 1.0
    for j, head in enumerate(headers):
        cells = [str(r[j]) for r in rows]
        words = [len(w) for w in str(head).split()] or [0]
        need = max(max(words) * char, 4.5 * _TABLE_FONT_PX)
        if j == 0:
            cell_words = [len(w) for c in cells for w in c.split()] or [0]
            need = max(need, max(cell_words) * char, 9 * _TABLE_FONT_PX)
        else:
            need = max([need] + [len(c) * char for c in cells])
        total += need + 0.9 * _TABLE_FONT_PX + 1
    return total


def table_breakpoint(headers, rows) -> int:
    """The viewport width [rem] below which the table shows as stacked rows: the smallest
    of :data:`_BREAKPOINTS_REM` at which its estimated width and the page's padding fit."""
    need_rem = (table_width_px(headers, rows) + 2 * _PAGE_PAD_PX) / 16.0
    return next((n for n in _BREAKPOINTS_REM if n >= need_rem), _BREAKPOINTS_REM[-1])

#: column name -> the page's header, units in brackets (the CSV files keep the names).
COLUMN_HEADERS = {
    "corner": "corner", "bounce_hz": "bounce, uncoupled [Hz]", "hop_hz": "hop, uncoupled [Hz]",
    "bounce_mode_natural_hz": "bounce, exact [Hz]", "bounce_mode_damped_hz":
        "bounce, damped [Hz]", "bounce_mode_damping_ratio": "bounce damping ratio [-]",
    "hop_mode_natural_hz": "hop, exact [Hz]", "hop_mode_damped_hz": "hop, damped [Hz]",
    "hop_mode_damping_ratio": "hop damping ratio [-]",
    "spring_stiffness": "spring c_s [N/m]", "damping": "damper d_s [Ns/m]",
    "comfort_damping_grid": "comfort optimum, grid [Ns/m]",
    "grip_damping_grid": "grip optimum, grid [Ns/m]",
    "mean_damping_grid": "mean of the two (report) [Ns/m]",
    "comfort_damping_continuous": "comfort optimum, continuous [Ns/m]",
    "grip_damping_continuous": "grip optimum, continuous [Ns/m]",
    "sprung_accel_rms": "rms body accel. [m/s²]", "tyre_force_rms": "rms tyre force [N]",
    "travel_rms": "rms travel [m]", "arc_length": "arc length [-]",
    "plan": "plan", "segment": "segment", "speed_kmh": "speed [km/h]",
    "weighted_rms": "a_w (Wk) [m/s²]", "hours_per_day": "hours per day [h]",
    "tyre_force_ratio": "rms tyre force / wheel load [-]",
    "plan_exposure_a8": "plan A(8) [m/s²]", "plan_trips_per_day": "plan trips per day [-]",
    "plan_vdv_estimate": "plan eVDV [m/s^1.75]", "design": "design",
    "trips_per_day": "trips per day [-]", "exposure_a8": "A(8) [m/s²]",
    "limit": "limit", "quantity": "quantity", "unit": "unit",
    "limit_value": "limit [unit]", "band_value": "in the band [unit]",
    "whole_axis_value": "whole axis [unit]", "margin": "margin [unit]",
    "tail_share_of_margin": "tail / margin [-]", "whole_axis_excess_pct":
        "whole axis over the limit [%]", "meets_limit_whole_axis": "meets it, whole axis",
    "car": "car", "output": "output", "family": "family", "symmetric_hz": "symmetric zero [Hz]",
    "notch_hz": "notch [Hz]", "gain": "|H| at the notch [unit/m]", "depth_db": "depth [dB]",
    "seat_a_wz": "seat a_wz (Wk) [m/s²]", "seat_a_wx": "seat a_wx (Wd) [m/s²]",
    "plan_seat_A_z8": "plan A_z(8) [m/s²]", "plan_seat_1.4A_x8": "plan 1.4 A_x(8) [m/s²]",
    "plan_seat_A8": "plan A(8) [m/s²]", "plan_binding_axis": "binding axis",
    "objective": "objective", "at_edge": "at the box's edge",
    "front_spring_stiffness": "front spring [N/m]", "rear_spring_stiffness":
        "rear spring [N/m]", "front_ride_hz": "front ride [Hz]", "rear_ride_hz":
        "rear ride [Hz]", "ratio_rear_to_front": "rear / front [-]",
    "within_olley": "within Olley", "pitch_accel_rms": "rms pitch accel. [rad/s²]",
    "seat_value": "seat max(a_wz, 1.4 a_wx) [m/s²]",
}


def proof_text(cert: dict) -> str:
    """What a plan's certificate proves, as words for the page."""
    gap = cert.get("relative_gap")
    if cert.get("global") and gap is not None and math.isfinite(float(gap)):
        return (f"a certified global optimum (relative duality gap {float(gap):.1e}, details "
                "in summary.json)")
    if cert.get("global"):
        return ("reported by the solver as the global optimum of the convex program, but "
                "without a finite duality gap (see the certificate in summary.json)")
    return (f"not proven global ({cert.get('method', 'see summary.json')}; certificate in "
            "summary.json)")


def column_header(name: str) -> str:
    """The page's header of a table column: :data:`COLUMN_HEADERS`, else the name with
    its unit from its suffix (``_kmh`` [km/h], ``_hz`` [Hz], ``_rms`` of a speed [m/s²])."""
    if name in COLUMN_HEADERS:
        return COLUMN_HEADERS[name]
    if name.startswith("speed_") and name.endswith("_kmh"):
        return f"speed {name[6:-4].replace('_', ' ')} [km/h]"
    for suffix, unit in (("_kmh", "km/h"), ("_hz", "Hz"), ("_weighted_rms", "m/s²")):
        if name.endswith(suffix):
            return f"{name[:-len(suffix)].replace('_', ' ')} [{unit}]"
    return name.replace("_", " ")


def format_number(x, digits: int = 4) -> str:
    """A table cell: ``digits`` significant digits, positional in [1e-3, 1e9); '' for None/NaN."""
    if x is None:
        return ""
    if isinstance(x, float | np.floating):
        if not math.isfinite(x):
            return ""
        if x == 0 or 1e-3 <= abs(x) < 1e9:
            return np.format_float_positional(x, precision=digits, unique=False,
                                              fractional=False, trim="-")
        return f"{x:.{digits}g}"
    return str(x)


def short_sci(x: float) -> str:
    """1e-05 -> '1e-5', 2.5e-06 -> '2.5e-6'."""
    m, e = f"{x:.3g}".split("e") if "e" in f"{x:.3g}" else (f"{x:.3g}", None)
    return m if e is None else f"{m}e{int(e)}"


def inline(text) -> str:
    """``text`` on one line (line breaks of user-given names become spaces)."""
    return " ".join(str(text).splitlines())


def _md_cell(text: str) -> str:
    return inline(text).replace("|", "\\|")


def _md_header(c) -> str:
    return _md_cell(column_header(str(c)))


def markdown_table(df, digits: int = 5, max_rows: int | None = None) -> str:
    """A Markdown table of ``df`` (the first ``max_rows`` rows and a count of the rest);
    headers with units (:func:`column_header`)."""
    rows = df if max_rows is None else df.head(max_rows)
    head = "| " + " | ".join(_md_header(c) for c in df.columns) + " |"
    sep = "| " + " | ".join("---" for _ in df.columns) + " |"
    body = ["| " + " | ".join(_md_cell(format_number(v, digits)) for v in row) + " |"
            for row in rows.itertuples(index=False)]
    more = [] if max_rows is None or len(df) <= max_rows else [
        f"\n*({len(df) - max_rows} more rows in the CSV file)*"]
    return "\n".join([head, sep, *body, *more])


def html_table(df, digits: int = 5, max_rows: int | None = None) -> str:
    """An HTML table of ``df`` (the first ``max_rows`` rows and a count of the rest),
    headers with units; each cell carries its header as ``data-label``, and the box's
    class names the viewport width below which the table shows as stacked rows
    (:func:`table_breakpoint`; a table wider than the text column is wider than it where
    the screen allows)."""
    rows = df if max_rows is None else df.head(max_rows)
    heads = [column_header(str(c)) for c in df.columns]
    cells = [[format_number(v, digits) for v in row] for row in rows.itertuples(index=False)]
    head = "".join(f"<th>{html.escape(h)}</th>" for h in heads)
    labels = [html.escape(h, quote=True) for h in heads]
    body = "".join("<tr>" + "".join(f"<td data-label='{lab}'>{html.escape(c)}</td>"
                                    for lab, c in zip(labels, row, strict=True))
                   + "</tr>" for row in cells)
    more = ("" if max_rows is None or len(df) <= max_rows else
            f"<p><em>({len(df) - max_rows} more rows in the CSV file)</em></p>")
    return (f"<div class='tbl bp-{table_breakpoint(heads, cells)}'><table><thead><tr>{head}"
            f"</tr></thead><tbody>{body}</tbody></table></div>{more}")


def shown_columns(df):
    """The columns worth showing on the page: those that vary (all of them in the CSV)."""
    keep = [c for c in df.columns
            if df[c].dtype == object or df[c].nunique(dropna=False) > 1 or len(df) == 1
            or c.endswith("_rms") or c in ("spring_stiffness", "damping")]
    return df[keep]


def numbers_frame(numbers):
    """A section's key numbers [(quantity [unit], value), ...] as a two-column DataFrame."""
    import pandas as pd

    return pd.DataFrame([(inline(q), v) for q, v in numbers], columns=["quantity", "value"])


def notes(text: str) -> list[str]:
    """A section's explanation as its sentences (one bullet each on the page)."""
    # a sentence ends at . ! ? before a capital, not after "..." or "e.g." / "i.e."
    parts = re.split(r"(?<!\.\.\.)(?<!e\.g\.)(?<!i\.e\.)(?<=[.!?])\s+(?=[A-Z])",
                     inline(text).strip())
    return [p for p in parts if p]


def _intro(study) -> str:
    rt = study.route
    return (f"suspopt {__version__}: the reference study (report Tasks 1-3) and a half-car "
            f"section on the car and the {rt.length / 1000:.0f} km route listed in "
            f"'{INPUTS_SECTION}'. All numbers are computed by the model; every rms is over the "
            f"report's band {band_text(study.band)} ('{BAND_SECTION}' shows what the whole "
            "frequency axis adds). Each section opens with its finding; key results are in "
            "summary.json and every table is a CSV file beside this page.")


def _contents_md(sections) -> list[str]:
    lines = ["## Contents", ""]
    lines += [f"{k}. [{inline(sec['title'])}](#{sec['id']})"
              for k, sec in enumerate(sections, 1)]
    return lines + [f"{len(sections) + 1}. [How this was made](#how)",
                    f"{len(sections) + 2}. [Files](#files)", ""]


def _section_md(k, sec, files, tables) -> list[str]:
    lines = [f'<a id="{sec["id"]}"></a>', "", f"## {k}. {sec['title']}", ""]
    if sec.get("finding"):
        lines += [f"**Finding.** {inline(sec['finding'])}", ""]
    if sec.get("numbers"):
        lines += [markdown_table(numbers_frame(sec["numbers"])), ""]
    if sec.get("figure"):
        lines += [f"![{sec['title']}]({sec['figure']})", ""]
    if sec.get("text"):
        lines += [f"- {n}" for n in notes(sec["text"])] + [""]
    if sec.get("frame") is not None:
        lines += [markdown_table(sec["frame"]), ""]
    if sec.get("table"):
        name = sec["table"]
        lines += [markdown_table(shown_columns(tables[name]), max_rows=12), "",
                  f"Table: [`{files[name]}`]({files[name]})", ""]
    return lines


_HOW = ("Every number on this page is computed by suspopt from the inputs above: rms values "
        "over {band} by the Gauss-Legendre rule on log-spaced panels, FrequencyGrid.default "
        "(the report's Riemann sum over 0.1:0.01:50 Hz where the page says so: Figs. 7-8 and "
        "the grid optima; the whole axis of '{band_section}' by "
        "FrequencyGrid.default(0, math.inf)), speed plans by suspopt's trip optimiser (its "
        "certificate in summary.json says whether the optimum is proven global). To study "
        "another car or route:")


def markdown_page(study, sections, files, tables) -> str:
    """``report.md``: contents, then the sections (finding, numbers, figure, notes, table),
    then how it was made and the files."""
    band = band_text(study.band)
    lines = ["# suspopt report", "", _intro(study), ""]
    for s in study.notes:
        lines += [f"> Note: {inline(s)}.", ""]
    lines += _contents_md(sections)
    for k, sec in enumerate(sections, 1):
        lines += _section_md(k, sec, files, tables)
    lines += ['<a id="how"></a>', "", "## How this was made", "",
              _HOW.format(band=band, band_section=BAND_SECTION), "",
              "```", "suspopt report --vehicle car.toml --route route.toml --out DIR", "```",
              "", '<a id="files"></a>', "", "## Files", ""]
    for name, fn in files.items():
        note = TABLE_NOTES.get(name, name.replace("_", " "))
        lines.append(f"- [`{fn}`]({fn}): {note.format(band=band)}")
    return "\n".join(lines) + "\n"


#: What a figure box says where the screen is narrower than :data:`FIGURE_MIN_PX`.
FIGURE_HINT = "&#8596; wider than the screen: scroll the figure sideways"


def _section_html(k, sec, folder, files, tables) -> list[str]:
    out = [f"<section id='{sec['id']}'><h2>{k}. {html.escape(sec['title'])}</h2>"]
    if sec.get("finding"):
        out.append(f"<p class='finding'><strong>Finding.</strong> "
                   f"{html.escape(inline(sec['finding']))}</p>")
    if sec.get("numbers"):
        out.append(html_table(numbers_frame(sec["numbers"])))
    if sec.get("figure"):
        data = base64.b64encode((Path(folder) / sec["figure"]).read_bytes()).decode("ascii")
        out.append(f"<figure><p class='hint'>{FIGURE_HINT}</p>"
                   f"<img alt='{html.escape(sec['title'])}' "
                   f"src='data:image/png;base64,{data}'><figcaption>{html.escape(sec['title'])}"
                   f" ({html.escape(sec['figure'])})</figcaption></figure>")
    if sec.get("text"):
        out.append("<ul>" + "".join(f"<li>{html.escape(n)}</li>" for n in notes(sec["text"]))
                   + "</ul>")
    if sec.get("frame") is not None:
        out.append(html_table(sec["frame"]))
    if sec.get("table"):
        out.append(html_table(shown_columns(tables[sec["table"]]), max_rows=12))
        out.append(f"<p>Table: <a href='{files[sec['table']]}'>{files[sec['table']]}</a></p>")
    out.append("</section>")
    return out


def html_page(study, sections, folder: Path, files, tables) -> str:
    """``index.html``: the same page, self-contained (figures embedded as PNG data)."""
    band = band_text(study.band)
    out = ["<!doctype html><html><head><meta charset='utf-8'>",
           "<meta name='viewport' content='width=device-width, initial-scale=1'>",
           f"<title>suspopt report</title><style>{page_css()}</style></head><body>",
           f"<h1>suspopt report</h1><p>{html.escape(_intro(study))}</p>"]
    for s in study.notes:
        out.append(f"<p class='note'>Note: {html.escape(s)}.</p>")
    out.append("<nav><h2>Contents</h2><ol>" + "".join(
        f"<li><a href='#{sec['id']}'>{html.escape(sec['title'])}</a></li>" for sec in sections)
        + "<li><a href='#how'>How this was made</a></li><li><a href='#files'>Files</a></li>"
        "</ol></nav>")
    for k, sec in enumerate(sections, 1):
        out += _section_html(k, sec, folder, files, tables)
    n = len(sections)
    out.append(f"<section id='how'><h2>{n + 1}. How this was made</h2><p>"
               f"{html.escape(_HOW.format(band=band, band_section=BAND_SECTION))}</p><pre>"
               "suspopt report --vehicle car.toml --route route.toml --out DIR</pre></section>")
    out.append(f"<section id='files'><h2>{n + 2}. Files</h2><ul>" + "".join(
        f"<li><a href='{fn}'>{html.escape(fn)}</a>: "
        f"{html.escape(TABLE_NOTES.get(name, name.replace('_', ' ')).format(band=band))}</li>"
        for name, fn in files.items()) + "</ul></section>")
    out.append("</body></html>")
    return "\n".join(out) + "\n"
