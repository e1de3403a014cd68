"""The report draws its figures in a thread of its own while the study is computed
(:func:`suspopt.report.make_report`: each group of ``FIGURE_GROUPS`` as soon as its
results are ready).  Here the study is replaced by a stub that hands small figures to the
drawer (no JAX work): the PNGs written are :func:`png_bytes` of the figures, in report
order; a drawing that fails, or a study that fails while the drawer waits for its results,
fails the report and leaves no folder."""

from __future__ import annotations

import threading

import numpy as np
import pytest
from matplotlib.figure import Figure

from suspopt.report import figures, study, writer
from suspopt.report.definition import AT_LIMIT, OPTIMISED, OPTIMISED_VDV
from suspopt.report.figures import FIGURE_GROUPS, FIGURE_NAMES


def _figure(k: float) -> Figure:
    fig = Figure(figsize=(3.0, 2.0), layout="constrained")
    ax = fig.subplots()
    x = np.linspace(0.0, 1.0, 50)
    ax.plot(x, np.sin(k * x), label=f"k = {k:g}")
    ax.legend()
    return fig


class _Stop(Exception):
    pass


def _stub(monkeypatch, fail_study=False, fail_draw=False):
    """run_study: hands each group {"k": ...} to ``ready`` (the last one from another
    thread, later), returns a stub study; each group draws one figure of FIGURE_NAMES."""
    names = dict(zip(FIGURE_GROUPS, ("fig3_transfer_sprung_accel", "speed_plans",
                                     "half_car_transfer", "roll_seat_axes"), strict=True))

    def draw(group):
        def fn(inputs):
            if fail_draw and group == "half car":
                raise _Stop("drawing failed")
            return {names[group]: _figure(inputs.k)}
        return fn

    monkeypatch.setattr(writer, "FIGURE_GROUPS", {g: draw(g) for g in FIGURE_GROUPS})
    late = threading.Event()

    def run_study(vehicle, route, bar=None, ready=None):
        for i, group in enumerate(FIGURE_GROUPS):
            if group == "roll":  # its results come later (the drawer waits for them)
                ready(group, lambda: late.wait(5.0) and {"k": 4.0})
            else:
                ready(group, lambda i=i: {"k": float(i + 1)})
        if fail_study:
            late.set()
            raise _Stop("study failed")
        late.set()
        return _StubStudy()

    monkeypatch.setattr(writer, "run_study", run_study)
    return names


class _StubStudy:
    notes: list = []

    def tables(self):
        return {}

    def summary(self):
        return {"stub": True}


def test_figures_drawn_beside_the_study_are_written_in_order(tmp_path, monkeypatch):
    names = _stub(monkeypatch)
    monkeypatch.setattr(writer, "sections", lambda *a: [])
    monkeypatch.setattr(writer, "markdown_page", lambda *a: "md")
    monkeypatch.setattr(writer, "html_page", lambda *a: "html")
    _, files = writer.make_report(tmp_path / "rep")
    expected = [f"{n}.png" for n in FIGURE_NAMES if n in names.values()]
    assert files["figures"] == expected
    for k, name in enumerate(names.values()):
        got = (tmp_path / "rep" / f"{name}.png").read_bytes()
        assert got == writer.png_bytes(_figure(float(k + 1)), 150)


@pytest.mark.parametrize("where", ["study", "draw"])
def test_a_failure_leaves_no_folder(tmp_path, monkeypatch, where):
    _stub(monkeypatch, fail_study=where == "study", fail_draw=where == "draw")
    monkeypatch.setattr(writer, "sections", lambda *a: [])
    monkeypatch.setattr(writer, "markdown_page", lambda *a: "md")
    monkeypatch.setattr(writer, "html_page", lambda *a: "html")
    with pytest.raises(_Stop, match=f"{where}.* failed" if where == "study" else "drawing"):
        writer.make_report(tmp_path / "rep")
    assert list(tmp_path.iterdir()) == []


def test_groups_cover_the_figures_in_report_order():
    assert tuple(figures.FIGURE_GROUPS) == ("tasks 1-2", "task 3", "half car", "roll")
    # the study's derived views on a part of it: the same functions as the Study's
    part = study.FigureInputs(plans={AT_LIMIT: "ref"}, optimised_plan="opt", vdv_plan="vdv")
    assert part.reference_plan == "ref"
    assert part.all_plans() == {AT_LIMIT: "ref", OPTIMISED: "opt", OPTIMISED_VDV: "vdv"}
