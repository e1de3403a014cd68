"""The report's pages: numbers formatted for people, Markdown (``report.md``) and HTML.

Text that comes from the user's files (segment names) is made safe for each
format: one line, and ``|`` escaped inside Markdown table cells.
"""

from __future__ import annotations

import base64
import html
import math
from pathlib import Path

import numpy as np

from .. import __version__
from .band import band_text

__all__ = ["TABLE_NOTES", "format_number", "short_sci", "inline", "markdown_table",
           "html_table", "shown_columns", "markdown_page", "html_page"]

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

_CSS = ("body{font-family:system-ui,sans-serif;max-width:62rem;margin:2rem auto;padding:0 1rem;"
        "line-height:1.45;color:#222}img{max-width:100%;border:1px solid #ddd}"
        "table{border-collapse:collapse;font-size:.85rem;margin:.5rem 0}"
        "td,th{border:1px solid #ccc;padding:.2rem .5rem;text-align:right}"
        "th{background:#f4f4f4}.note{background:#fff7e0;padding:.4rem .8rem}")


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


def markdown_table(df, digits: int = 5, max_rows: int | None = None) -> str:
    """A Markdown table of ``df`` (the first ``max_rows`` rows and a count of the rest)."""
    rows = df if max_rows is None else df.head(max_rows)
    head = "| " + " | ".join(_md_cell(c) for c in df.columns) + " |"
    sep = "| " + " | ".join("---" for _ in df.columns) + " |"
    body = ["| " + " | ".join(_md_cell(format_number(v, digits)) for v in row) + " |"
            for row in rows.itertuples(index=False)]
    more = [] if max_rows is None or len(df) <= max_rows else [
        f"\n*({len(df) - max_rows} more rows in the CSV file)*"]
    return "\n".join([head, sep, *body, *more])


def html_table(df, digits: int = 5, max_rows: int | None = None) -> str:
    """An HTML table of ``df`` (the first ``max_rows`` rows and a count of the rest)."""
    rows = df if max_rows is None else df.head(max_rows)
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in df.columns)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(format_number(v, digits))}</td>"
                                    for v in row)
                   + "</tr>" for row in rows.itertuples(index=False))
    more = ("" if max_rows is None or len(df) <= max_rows else
            f"<p><em>({len(df) - max_rows} more rows in the CSV file)</em></p>")
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>{more}"


def shown_columns(df):
    """The columns worth showing on the page: those that vary (all of them in the CSV)."""
    keep = [c for c in df.columns
            if df[c].dtype == object or df[c].nunique(dropna=False) > 1 or len(df) == 1
            or c.endswith("_rms") or c in ("spring_stiffness", "damping")]
    return df[keep]


def _markdown_intro(study) -> list[str]:
    v, rt = study.vehicle, study.route
    return ["# suspopt report", "",
            f"suspopt {__version__}: the reference study (report Tasks 1-3) on a car with "
            f"front {v.front.spring_stiffness:,.0f} N/m / {v.front.damping:,.0f} Ns/m and rear "
            f"{v.rear.spring_stiffness:,.0f} N/m / {v.rear.damping:,.0f} Ns/m per wheel, "
            f"on a {rt.length / 1000:.0f} km route ({', '.join(map(inline, rt.names))}) driven "
            f"{rt.driving_hours:g} h a day. All numbers below are computed by the model; every "
            f"rms is over the report's band {band_text(study.band)} (the last section shows "
            "what the whole frequency axis adds). "
            "Key results are in `summary.json`; every table is a CSV file beside this page.",
            ""]


def markdown_page(study, sections, files, tables) -> str:
    """``report.md``: the sections with their figures and tables, then how it was made."""
    lines = _markdown_intro(study)
    for s in study.notes:
        lines += [f"> Note: {inline(s)}.", ""]
    for k, sec in enumerate(sections, 1):
        lines += [f"## {k}. {sec['title']}", "", sec["text"], ""]
        if sec.get("figure"):
            lines += [f"![{sec['title']}]({sec['figure']})", ""]
        if sec.get("table"):
            name = sec["table"]
            lines += [markdown_table(shown_columns(tables[name]), max_rows=12), "",
                      f"Table: [`{files[name]}`]({files[name]})", ""]
    lines += ["## How this was made", "",
              "Every number on this page is computed by suspopt from the car and route "
              f"above: rms values over {band_text(study.band)} by the Gauss-Legendre rule on "
              "log-spaced panels, FrequencyGrid.default (the "
              "report's Riemann sum over 0.1:0.01:50 Hz where the page says so: Figs. 7-8 "
              "and the grid optima; the whole axis of the last section by "
              "FrequencyGrid.default(0, math.inf)), speed plans by suspopt's trip optimiser "
              "(its certificate in summary.json says whether the optimum is proven global). "
              "To study another car or route:", "",
              "```", "suspopt report --vehicle car.toml --route route.toml --out DIR", "```",
              "", "## Files", ""]
    for name, fn in files.items():
        note = TABLE_NOTES.get(name, name.replace("_", " "))
        lines.append(f"- [`{fn}`]({fn}): {note.format(band=band_text(study.band))}")
    return "\n".join(lines) + "\n"


def html_page(study, sections, folder: Path, files, tables) -> str:
    """``index.html``: the same page, self-contained (figures embedded as PNG data)."""
    out = ["<!doctype html><html><head><meta charset='utf-8'><title>suspopt report</title>",
           f"<style>{_CSS}</style></head><body><h1>suspopt report</h1>",
           f"<p>suspopt {__version__}: the reference study (report Tasks 1-3). All numbers "
           f"are computed by the model, every rms over the report's band "
           f"{html.escape(band_text(study.band))}; key results are in "
           "<code>summary.json</code>.</p>"]
    for s in study.notes:
        out.append(f"<p class='note'>Note: {html.escape(s)}.</p>")
    for k, sec in enumerate(sections, 1):
        out.append(f"<h2>{k}. {html.escape(sec['title'])}</h2><p>{html.escape(sec['text'])}</p>")
        if sec.get("figure"):
            data = base64.b64encode((Path(folder) / sec["figure"]).read_bytes()).decode("ascii")
            out.append(f"<img alt='{html.escape(sec['title'])}' "
                       f"src='data:image/png;base64,{data}'>")
        if sec.get("table"):
            out.append(html_table(shown_columns(tables[sec["table"]]), max_rows=12))
            out.append(f"<p>Table: <a href='{files[sec['table']]}'>{files[sec['table']]}</a></p>")
    out.append("</body></html>")
    return "\n".join(out) + "\n"
