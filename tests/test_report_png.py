"""The report's PNGs are drawn once (suspopt.plots.png.save_png): the same image as
matplotlib's own savefig (the oracle), which draws a constrained-layout figure twice."""

import numpy as np
from matplotlib.figure import Figure
from matplotlib.image import imread

from suspopt.plots.png import save_png


def _figure():
    fig = Figure(figsize=(4.8, 6.0), layout="constrained")
    ax, bx = fig.subplots(2, 1)
    x = np.linspace(0.0, 10.0, 400)
    ax.plot(x, np.sin(x), label="sin")
    ax.set_title("a panel with a title long enough to matter")
    ax.set_xlabel("x [m]")
    ax.legend()
    sc = bx.scatter(x[::10], np.cos(x[::10]), c=x[::10])
    fig.colorbar(sc, ax=bx, label="x [m]")
    fig.suptitle("Two panels and a colour bar")
    return fig


def test_save_png_matches_savefig(tmp_path):
    ours, theirs = tmp_path / "ours.png", tmp_path / "theirs.png"
    save_png(_figure(), ours, 150)
    _figure().savefig(theirs, dpi=150, pil_kwargs={"compress_level": 1})
    a, b = imread(ours), imread(theirs)
    assert a.shape == b.shape == (900, 720, 4)       # 6.0 x 4.8 in at 150 dpi
    assert np.mean(np.abs(a - b)) < 1e-3             # the same layout and pixels
    assert b"Matplotlib" in ours.read_bytes()[:200]   # savefig's metadata
