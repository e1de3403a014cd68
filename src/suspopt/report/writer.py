"""Writing the report folder: figures (PNG), tables (CSV), ``report.md``, ``index.html``
and ``summary.json``, atomically (a temporary folder renamed into place when complete).

The folder carries the package's marker (``.suspopt``, :data:`suspopt.io.atomic.MARKER`); a
later run replaces only a folder with that marker and nothing the marker does not
list, or an empty one.  Any other folder (one with a ``summary.json`` of the user's
included) is refused before anything is computed."""

from __future__ import annotations

import gc
import json
from pathlib import Path

from .._jax import x64
from ..errors import SuspoptError
from ..io.atomic import MARKER, atomic_directory, check_target, folder_refusal, to_jsonable
from ..io.tables import write_table
from ..models.vehicle import Vehicle
from ..plots.png import PngWriter
from ..trips import Route
from .compute import STEPS, progress_bar, run_study
from .figures import FIGURE_NAMES, iter_study_figures
from .prose import sections
from .render import html_page, markdown_page
from .study import Study
from .tables import TABLE_NAMES

__all__ = ["REPORT_MARKER", "SUMMARY_FILE", "check_report_folder", "write_report",
           "make_report"]

#: The marker file of a folder the package wrote (:data:`suspopt.io.atomic.MARKER`): a run
#: replaces only such a folder (or an empty one), never one that merely holds a
#: ``summary.json``.
REPORT_MARKER = MARKER
#: The report's JSON summary.
SUMMARY_FILE = "summary.json"

#: Progress-bar steps of writing: one per figure and table, one for the pages.
_WRITE_STEPS = len(FIGURE_NAMES) + len(TABLE_NAMES) + 1


def check_report_folder(out) -> Path:
    """Refuse a report folder ``out`` before anything is computed; return it as a Path.

    Raises
    ------
    SuspoptError
        ``out`` is empty, the current folder or one above it, a file or link, a
        folder with content the package did not write (the report replaces its folder
        whole; see ``_io.folder_refusal``), or a place where no folder can be made
        (see ``_io.check_target``).
    """
    text = str(out)
    out = Path(out)
    if not text.strip():
        raise SuspoptError("the report folder name is empty; give a folder name")
    if out.name in ("", ".", "..") or Path.cwd().resolve().is_relative_to(out.resolve()):
        raise SuspoptError(f"the report folder {text!r} is the current folder or one above it; "
                           "the report replaces its folder whole, so give a new folder's name")
    if out.exists() and not out.is_dir():
        raise SuspoptError(f"the report folder {text!r} is a file; give a folder for the report")
    refusal = folder_refusal(out)
    if refusal is not None:
        raise SuspoptError(f"the report folder {refusal}")
    try:
        check_target(out, folder=True)
    except SuspoptError as exc:
        raise SuspoptError(f"cannot write the report folder: {exc}") from None
    return out


def _write_error(out: Path, exc: OSError) -> SuspoptError:
    why = exc.strerror or str(exc)
    where = f" ({exc.filename})" if exc.filename else ""
    return SuspoptError(f"cannot write the report folder {str(out)!r}: {why}{where}; "
                        "nothing was left behind")


def _write_files(study: Study, folder: Path, dpi: int, bar) -> dict:
    """Write every file of the report into ``folder``; one bar step per file (pages: one)."""
    bar.set_postfix_str("writing figures, tables and pages")
    figure_files, table_files = {}, {}
    # the figures are drawn by a helper process as they are built, and by this one once
    # the tables are written (PngWriter); the pages embed the PNGs, so they come last
    with PngWriter(max(int(dpi), 150), done=lambda path: bar.update()) as pngs:
        for name, fig in iter_study_figures(study):
            figure_files[name] = f"{name}.png"
            pngs.submit(fig, folder / figure_files[name])
        tables = study.tables()
        for name, df in tables.items():
            fn = f"{name}.csv"
            write_table(df, folder / fn)  # with its unit row (df.attrs["units"])
            table_files[name] = fn
            bar.update()
    secs = sections(study, figure_files, table_files)
    summary = study.summary()
    summary["files"] = {"figures": list(figure_files.values()),
                        "tables": list(table_files.values()),
                        "pages": ["report.md", "index.html"], "summary": SUMMARY_FILE}
    (folder / "report.md").write_text(markdown_page(study, secs, table_files, tables),
                                      encoding="utf-8")
    (folder / "index.html").write_text(html_page(study, secs, folder, table_files, tables),
                                       encoding="utf-8")
    (folder / SUMMARY_FILE).write_text(json.dumps(to_jsonable(summary), indent=2,
                                                   allow_nan=False) + "\n", encoding="utf-8")
    bar.update()
    return summary["files"]


def write_report(study: Study, out, progress: bool = False, dpi: int = 150) -> dict:
    """Write ``study`` into the folder ``out`` atomically; return {kind: [file names]}.

    The folder is built under a temporary name beside ``out`` and renamed into
    place when complete; an existing report folder (one the package wrote: its
    ``.suspopt`` marker lists everything in it) is replaced whole, any other
    non-empty folder refused, and a failed or interrupted run leaves ``out`` as it
    was, no temporary folder and no parent folder it created.

    Written: one PNG per figure (``dpi`` >= 150), one CSV per table,
    ``report.md``, a self-contained ``index.html`` and ``summary.json``.
    """
    out = check_report_folder(out)
    bar = progress_bar(_WRITE_STEPS, progress)
    try:
        with atomic_directory(out, kind="report") as tmp:
            return _write_files(study, tmp, dpi, bar)
    except OSError as exc:
        raise _write_error(out, exc) from None
    finally:
        bar.close()


@x64
def make_report(out="suspopt-report", vehicle: Vehicle | None = None,
                route: Route | None = None, progress: bool = False, dpi: int = 150):
    """Compute the study and write the report folder ``out`` (atomically).

    ``out`` is checked before anything is computed, and the temporary folder
    exists from the start, so an interruption at any point leaves neither
    ``out`` changed nor a temporary folder behind.  The progress bar counts the
    study's steps and the files written, one total from the start.

    Returns
    -------
    (Study, dict)
        The study and {"figures", "tables", "pages", "summary"}: file names in ``out``.
    """
    out = check_report_folder(out)
    bar = progress_bar(len(STEPS) + _WRITE_STEPS, progress)
    # what the process holds so far (the imported modules: JAX, matplotlib, pandas, cvxpy)
    # out of the collector's full passes while the study and its figures make and drop
    # their many objects: a full pass walked all of it each time (8 passes, 1.0-1.8 of a
    # warm report's ~14 CPU-s, measured 2026-12-21); given back to the collector at the end
    gc.freeze()
    thresholds = gc.get_threshold()
    gc.set_threshold(thresholds[0], thresholds[1], 1000)
    try:
        with atomic_directory(out, kind="report") as tmp:
            study = run_study(vehicle, route, bar=bar)
            files = _write_files(study, tmp, dpi, bar)
    except OSError as exc:
        raise _write_error(out, exc) from None
    finally:
        gc.set_threshold(*thresholds)
        gc.unfreeze()
        bar.close()
    return study, files
