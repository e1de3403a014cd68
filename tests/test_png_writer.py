"""suspopt.plots.png.PngWriter: figures saved by a helper process and by this one, each
once, with the files this process would write, every failure raised here, nothing written
after an abort (real processes and files)."""

import threading
import time
import warnings

import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter

from suspopt.plots.png import PngWriter, save_png

HELPER = "suspopt-png"   # the feeder thread's name: a file the helper saved


DPI = 80   # small files: the test is of who saves them, not of their size


def _figure(k: int, title: str | None = None) -> Figure:
    fig = Figure(figsize=(3.0, 2.5), layout="constrained")
    ax = fig.subplots()
    x = np.geomspace(0.1, 50.0, 60)
    ax.loglog(x, 1.0 / (1.0 + (x / (k + 1.0)) ** 2), label=f"design {k}")
    ax.set_title(title or f"figure {k}")
    ax.legend()
    return fig


def _helper_saved(names, n, timeout=60.0):
    """Wait until the helper has saved ``n`` files (it starts in a fresh interpreter)."""
    t = time.monotonic()
    while sum(who == HELPER for who in names) < n:
        assert time.monotonic() - t < timeout, "the helper saved nothing"
        time.sleep(0.02)


def _recorder():
    names = []
    return names, lambda path: names.append(threading.current_thread().name)


def test_files_are_those_of_save_png_whoever_draws(tmp_path):
    names, done = _recorder()
    with PngWriter(DPI, done=done) as pngs:
        for k in range(3):
            pngs.submit(_figure(k), tmp_path / f"w{k}.png")
        _helper_saved(names, 1)
    assert len(names) == 3 and HELPER in names
    for k in range(3):
        save_png(_figure(k), tmp_path / f"s{k}.png", DPI)
        assert (tmp_path / f"w{k}.png").read_bytes() == (tmp_path / f"s{k}.png").read_bytes()


def test_without_the_helper_every_figure_is_saved_here(tmp_path):
    names, done = _recorder()
    with PngWriter(DPI, helper=False, done=done) as pngs:
        pngs.submit(_figure(0), tmp_path / "a.png")
        pngs.submit(_figure(1), tmp_path / "b.png")
    assert names == [threading.current_thread().name] * 2
    assert (tmp_path / "a.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_unpicklable_figures_are_saved_and_the_helpers_warnings_raised_here(tmp_path):
    """A figure that does not pickle (a lambda formatter) is saved here; the warnings of
    the helper's drawing (a glyph the font lacks) are raised here."""
    lam = _figure(0)
    lam.axes[0].xaxis.set_major_formatter(FuncFormatter(lambda x, _pos: f"{x:g}"))
    names, done = _recorder()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with PngWriter(DPI, done=done) as pngs:
            pngs.submit(_figure(1, title="\u4e2d"), tmp_path / "glyph.png")  # no such glyph
            _helper_saved(names, 1)
            pngs.submit(lam, tmp_path / "lambda.png")
    assert names[0] == HELPER and len(names) == 2
    assert (tmp_path / "glyph.png").exists() and (tmp_path / "lambda.png").exists()
    assert any("missing from font" in str(w.message) for w in caught)


def test_a_figure_that_fails_raises_here(tmp_path):
    """The helper cannot draw it: it comes back, and drawing it here raises its error (the
    drawing fails before any file is written)."""
    names, done = _recorder()
    with pytest.raises(ValueError, match="frac"):
        with PngWriter(DPI, done=done) as pngs:
            pngs.submit(_figure(1), tmp_path / "good.png")
            _helper_saved(names, 1)
            pngs.submit(_figure(0, title=r"$\frac{1}$"), tmp_path / "bad.png")  # no parse
    assert (tmp_path / "good.png").exists() and not (tmp_path / "bad.png").exists()


def test_an_abort_stops_the_helper_and_writes_nothing_more(tmp_path):
    names, done = _recorder()
    with pytest.raises(KeyboardInterrupt):
        with PngWriter(DPI, done=done) as pngs:
            pngs.submit(_figure(0), tmp_path / "0.png")
            _helper_saved(names, 1)
            for k in range(1, 4):
                pngs.submit(_figure(k), tmp_path / f"{k}.png")
            raise KeyboardInterrupt
    written = sorted(p.name for p in tmp_path.iterdir())
    time.sleep(0.5)
    assert sorted(p.name for p in tmp_path.iterdir()) == written   # nothing after the exit
    assert len(written) <= 2                  # the first, and at most the one in progress
    with pytest.raises(RuntimeError, match="after close"):
        pngs.submit(_figure(9), tmp_path / "9.png")
