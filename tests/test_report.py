"""``suspopt report``: the folder, its figures and tables, summary.json, atomic writing.

The report runs once (module fixture, a cold ``suspopt report --json`` subprocess);
the tests read what it wrote.
"""

import json
import pickle
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import cold_env, run_cli

import suspopt as so
import suspopt.metrics.iso2631

CLI = [sys.executable, "-m", "suspopt.cli"]


def run(*args, cwd=None, timeout=300):
    return subprocess.run([*CLI, *args], capture_output=True, text=True, timeout=timeout,
                          cwd=cwd)


def _earlier_report(out):
    """A report folder an earlier run of the package wrote (through its own folder writer)."""
    from suspopt.io import atomic as _io

    with _io.atomic_directory(out, kind="report") as tmp:
        (tmp / "summary.json").write_text('{"earlier": true}\n')
        (tmp / "stale.png").write_bytes(b"from an earlier run")
        (tmp / "fig.png").write_bytes(b"earlier")


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report") / "R"
    # an earlier report folder with a stale file: the run must replace it whole (the
    # package wrote it: its .suspopt marker lists what it holds; issue 16 §5.1: a folder
    # with a summary.json of the user's is refused, tests/test_cli_holds.py)
    _earlier_report(out)
    r = run("report", "--out", str(out), "--json")
    assert r.returncode == 0, r.stderr
    return {"out": out, "stdout": r.stdout, "stderr": r.stderr,
            "summary": json.loads((out / "summary.json").read_text())}


def test_json_is_the_only_stdout_and_no_progress_bar(report):
    doc = json.loads(report["stdout"])  # exactly one document: json.loads rejects extra text
    assert doc["natural_frequencies"] == report["summary"]["natural_frequencies"]
    assert report["stderr"] == ""  # progress bar off with --json
    assert Path(doc["out"]) == report["out"]


def test_every_figure_written_and_not_blank(report):
    import matplotlib.image as mpimg
    from PIL import Image

    figs = report["summary"]["files"]["figures"]
    expected = {"fig3_transfer_sprung_accel", "fig4_transfer_travel", "fig5_transfer_tyre_force",
                "fig6_response_psd", "fig7_rms_accel_vs_damping",
                "fig8_rms_tyre_force_vs_damping", "fig9_optimal_damping",
                "weighted_rms_vs_speed", "speed_plans", "pareto_front", "codesign",
                # issue 10 added the half-car section's three figures (deliberately)
                "half_car_transfer", "half_car_speed_plans", "half_car_flat_ride",
                # issue 18 added the full car's roll sections' two figures (deliberately)
                "roll_seat_axes", "roll_anti_roll_bar"}
    assert expected == {Path(f).stem for f in figs}
    for name in figs:
        path = report["out"] / name
        img = mpimg.imread(path)
        # 4.8 in at 150 dpi (720 px), one column, legible on a phone (issue 19 s5)
        assert img.ndim == 3 and img.shape[0] > 500 and img.shape[1] >= 720, name
        gray = img[..., :3].mean(axis=2)
        assert gray.std() > 0.05, f"{name} looks blank"
        assert (gray < 0.5).mean() > 0.005, f"{name} has almost no ink"
        dpi = Image.open(path).info.get("dpi", (0, 0))
        assert min(dpi) >= 149.5, (name, dpi)


def test_every_table_written_and_readable(report):
    tables = report["summary"]["files"]["tables"]
    expected = {"natural_frequencies", "optimal_damping", "speed_plans", "rms_vs_damping",
                "weighted_rms_vs_speed", "pareto_front", "optimal_damping_continuous",
                "mean_optimal_points", "codesign",
                "band_tail",  # issue 9 defect 5 added band_tail.csv (deliberately)
                # issue 10 added the half-car section's four tables (deliberately)
                "half_car_notches", "half_car_speed_plans", "half_car_flat_ride",
                "half_car_flat_ride_grid"}
    assert expected == {Path(t).stem for t in tables}
    for name in tables:
        df = so.read_table(report["out"] / name)
        assert len(df) > 0 and df.shape[1] > 1, name
        # issue 19 section 2: every numeric column comes back with its unit
        numeric = [c for c in df.columns if df[c].dtype.kind in "fi"]
        assert numeric and set(numeric) <= set(df.attrs["units"]), (name, numeric,
                                                                     df.attrs["units"])
    assert so.read_table(report["out"] / "speed_plans.csv").attrs["units"]["speed_kmh"] == "km/h"
    grid = so.read_table(report["out"] / "rms_vs_damping.csv")
    assert len(grid) == 6 * 81
    pf = so.read_table(report["out"] / "pareto_front.csv")
    assert {"spring_stiffness", "damping", "sprung_accel_rms", "tyre_force_rms",
            "travel_rms"} <= set(pf.columns)


def test_pages_show_every_figure_and_table(report):
    md = (report["out"] / "report.md").read_text()
    html = (report["out"] / "index.html").read_text()
    files = report["summary"]["files"]
    for fig in files["figures"]:
        assert f"]({fig})" in md, fig
    for table in files["tables"]:
        assert table in md, table
    assert html.count("<img") == len(files["figures"])
    assert "src='data:image/png;base64," in html and "src='fig" not in html  # self-contained
    assert "nan" not in md.lower().replace("nanmin", "")


def test_page_structure_contents_inputs_findings_units(report, car):
    """Issue 19 s5: a table of contents naming every section; an Inputs section with the
    car, the seat and the route as given; each section's finding first; every table
    header of the page with a unit in brackets (or a name column); every figure the page
    references exists; the page's CSS keeps images and tables inside the text column."""
    import re

    from suspopt.report.render import COLUMN_HEADERS, column_header

    md = (report["out"] / "report.md").read_text(encoding="utf-8")
    html = (report["out"] / "index.html").read_text(encoding="utf-8")
    titles = re.findall(r"^## (\d+)\. (.+)$", md, flags=re.M)
    assert [int(k) for k, _ in titles] == list(range(1, len(titles) + 1))
    contents = md.split("## Contents", 1)[1].split("\n## ", 1)[0]
    for k, title in titles:
        if title != "Contents":
            assert f"{k}. [{title}](#" in contents, title
    assert titles[0][1] == "Inputs" and "<nav><h2>Contents</h2><ol>" in html
    inputs = md.split("## 1. Inputs", 1)[1].split("\n## ", 1)[0]
    assert f"| front spring per wheel [N/m] | {car.front.spring_stiffness:,.0f} |" in inputs
    assert f"| rear damper per wheel [Ns/m] | {car.rear.damping:,.0f} |" in inputs
    assert "seat stiffness [N/m]" in inputs and "speed limit [km/h]" in inputs
    for seg in so.reference_route().segments:
        assert f"| {seg.name} | {seg.length / 1000:g} |" in inputs
    # every numbered section (but the closing two) opens with its finding
    sections = re.split(r"^## \d+\. ", md, flags=re.M)[1:]
    for body in sections[:-2]:
        first = [x for x in body.splitlines()[1:] if x.strip()][0]
        assert first.startswith("**Finding.** ") and first.count(". ") <= 2, first
    # headers: every column the page shows has its header with a unit
    for name, header in COLUMN_HEADERS.items():
        assert column_header(name) == header
    import html as html_lib

    for head in map(html_lib.unescape, re.findall(r"<th>([^<]*)</th>", html)):
        assert "[" in head or head in {
            "quantity", "value", "corner", "plan", "segment", "design", "limit", "unit",
            "car", "output", "family", "objective", "road", "binding axis", "within Olley",
            "at the box's edge", "meets it, whole axis"}, head
    assert "<div class='tbl bp-" in html and ".tbl{max-width:100%;overflow-x:auto" in html
    assert "img{display:block;max-width:100%" in html and "name='viewport'" in html
    for fig in re.findall(r"!\[[^]]*\]\(([^)]+)\)", md):
        assert (report["out"] / fig).is_file(), fig
    assert "(lines: exact modes)" in md or "exact bounce and wheel-hop modes" in md


def test_every_table_cell_is_labelled_for_narrow_screens(report):
    """Issue 19 s5: every table of index.html labels each cell with its column's header
    (data-label, the stacked rows of a narrow screen) and has its breakpoint's CSS."""
    from test_report_page import check_tables

    html = (report["out"] / "index.html").read_text(encoding="utf-8")
    assert check_tables(html) == html.count("<table>") >= 10


def test_figures_are_legible_on_a_phone(report):
    """Every figure is 4.8 in wide at 150 dpi (720 px) with no text under 12 pt, so that
    scaled to a 390 px phone's text column (366 px) its text displays above 9 pt."""
    import matplotlib.image as mpimg

    from suspopt.plots.style import SMALLEST, WIDTH, displayed_points

    assert displayed_points(SMALLEST, WIDTH, 390 - 24) >= 9.0
    for fig in report["summary"]["files"]["figures"]:
        h, w = mpimg.imread(report["out"] / fig).shape[:2]
        assert w == round(WIDTH * 150), (fig, w)


def test_summary_natural_frequencies_match_the_model(report, car):
    nf = report["summary"]["natural_frequencies"]
    for corner in ("front", "rear"):
        expect = so.natural_frequencies(car.corner(corner))
        assert nf[corner]["bounce_hz"] == pytest.approx(expect["bounce_hz"], rel=1e-12)
        assert nf[corner]["hop_hz"] == pytest.approx(expect["hop_hz"], rel=1e-12)
    csv = so.read_table(report["out"] / "natural_frequencies.csv").set_index("corner")
    assert csv.loc["rear", "hop_hz"] == pytest.approx(nf["rear"]["hop_hz"], rel=1e-12)


def test_summary_optimal_damping_is_the_report_grid_argmin(report, front, report_grid,
                                                           task2_road):
    rows = pd.DataFrame(report["summary"]["optimal_damping"])
    stiff = np.array([0.5, 0.75, 1.0, 1.25, 1.5, 2.0]) * 30800.0
    np.testing.assert_allclose(rows["spring_stiffness"], stiff, rtol=1e-12)
    damp = np.arange(1000.0, 9001.0, 100.0)
    batch = front.replace(spring_stiffness=stiff[:, None], damping=damp[None, :])
    r = so.rms(batch, task2_road, 80 / 3.6, ("sprung_accel", "tyre_force"), grid=report_grid)
    np.testing.assert_array_equal(rows["comfort_damping_grid"],
                                  damp[np.argmin(r["sprung_accel"], axis=1)])
    np.testing.assert_array_equal(rows["grip_damping_grid"],
                                  damp[np.argmin(r["tyre_force"], axis=1)])
    # the report's Table 2 (asserted here, never used by the code)
    np.testing.assert_array_equal(rows["mean_damping_grid"], [1800, 2150, 2400, 2750, 3100, 3800])
    # the continuous optimum is within one grid step of the grid's argmin
    assert np.all(np.abs(rows["comfort_damping_continuous"] - rows["comfort_damping_grid"]) <= 100)
    assert np.all(np.abs(rows["grip_damping_continuous"] - rows["grip_damping_grid"]) <= 100)


def test_weighted_rms_against_speed_is_the_model(report, front, route):
    curves = so.read_table(report["out"] / "weighted_rms_vs_speed.csv")
    rows = curves.iloc[[0, len(curves) // 2, -1]]
    for seg in route.segments:
        expect = so.rms(front, seg.road, rows["speed_kmh"].to_numpy() / 3.6, "sprung_accel",
                        weighting="Wk")
        np.testing.assert_allclose(rows[f"{seg.name}_weighted_rms"], expect, rtol=1e-12)
    assert rows["speed_kmh"].iloc[-1] == pytest.approx(110.0)
    at_limit = report["summary"]["reference_plan"]["segment_weighted_rms"]
    assert rows["rough_weighted_rms"].iloc[-1] == pytest.approx(at_limit["rough"], rel=1e-12)


def test_summary_plans(report):
    s = report["summary"]
    ref = s["reference_plan"]
    assert ref["speeds_kmh"] == {"smooth": 110.0, "rough": 110.0, "very_rough": 110.0}
    assert round(ref["exposure_a8"], 4) == 1.5492  # the report's Eq. 27
    assert round(ref["trips_per_day"], 2) == 5.5
    hand = s["hand_plans"]
    assert round(hand["report Table 5"]["exposure_a8"], 3) == 1.147
    assert round(hand["report Table 5"]["trips_per_day"], 2) == 3.02
    opt = s["optimised_plan"]
    assert {"speeds_kmh", "exposure_a8", "trips_per_day", "certificate"} <= set(opt)
    assert opt["exposure_a8"] <= s["exposure_limit"] * (1 + 1e-9)
    assert opt["trips_per_day"] > hand["report Table 5"]["trips_per_day"]
    assert opt["certificate"]
    md = (report["out"] / "report.md").read_text()
    gain = opt["trips_per_day"] - hand["report Table 5"]["trips_per_day"]
    assert f"drives {opt['trips_per_day']:.2f} trips per day" in md
    assert f"{gain:.2f} more than the report's Table 5" in md


def test_summary_codesign(report):
    s = report["summary"]
    cd = s["codesign"]
    assert {"spring_stiffness", "damping", "speeds_kmh", "trips_per_day",
            "certificate"} <= set(cd)
    lim = s["codesign_travel_limited"]
    assert max(lim["segment_travel_rms"].values()) <= lim["travel_rms_limit"] * (1 + 1e-6)
    # co-design can only add trips to the car's own suspension with optimised speeds
    assert cd["trips_per_day"] >= s["optimised_plan"]["trips_per_day"] * (1 - 1e-9)
    assert lim["trips_per_day"] <= cd["trips_per_day"] * (1 + 1e-9)
    # the page states each co-design's road holding from the summary's own numbers
    md = (report["out"] / "report.md").read_text(encoding="utf-8")
    for design in (cd, lim):
        worst = max(design["segment_tyre_force_ratio"].values())
        assert f"rms dynamic tyre force up to {worst:.2f} of the static wheel load" in md


def test_plots_draw_results_without_touching_pyplot(report, front):
    """suspopt.plots.figures draws results read back from the report's own tables."""
    import matplotlib
    from matplotlib.figure import Figure

    from suspopt.plots import figures as plots

    backend, rc = matplotlib.get_backend(), dict(matplotlib.rcParams)
    out, s = report["out"], report["summary"]
    grid = so.read_table(out / "rms_vs_damping.csv")
    stiff = np.unique(grid["spring_stiffness"])
    damp = np.unique(grid["damping"])
    acc = grid.pivot(index="spring_stiffness", columns="damping",
                     values="sprung_accel_rms").to_numpy()
    opt = pd.DataFrame(s["optimal_damping"])
    curves = so.read_table(out / "weighted_rms_vs_speed.csv")
    f = np.geomspace(0.1, 50, 200)
    figs = [
        plots.transfer_function_figure(f, {"front": so.frequency_response(front, f, "travel")},
                                       "travel", {"front": so.natural_frequencies(front)}),
        plots.rms_vs_damping_figure(damp, stiff, acc, "sprung_accel",
                                    optimal_damping=opt["comfort_damping_grid"]),
        plots.optimal_damping_figure(stiff, opt["comfort_damping_grid"],
                                     opt["grip_damping_grid"], opt["mean_damping_grid"]),
        plots.weighted_rms_vs_speed_figure(
            curves["speed_kmh"], {c[:-len("_weighted_rms")]: curves[c]
                                  for c in curves.columns if c.endswith("_weighted_rms")},
            plans={"at the limit": s["reference_plan"]}),
        plots.speed_plans_figure({"at the limit": s["reference_plan"], **s["hand_plans"]}),
    ]
    pf = so.read_table(out / "pareto_front.csv")
    figs.append(plots.pareto_figure(pf, knee=pf.iloc[len(pf) // 2], cloud=grid))
    assert all(isinstance(fig, Figure) for fig in figs)
    # picklable (sent to another process, a dask worker): tick formatters at module level
    back = pickle.loads(pickle.dumps(figs[0]))
    assert back.axes[0].xaxis.get_major_formatter()(0.5, 0) == "0.5"
    assert all(fig.axes and fig.axes[0].get_xlabel() and fig.axes[0].get_ylabel()
               for fig in figs)
    # a unit on the quantity's axis (y; x for the plans' horizontal bars)
    assert all("[" in fig.axes[0].get_ylabel() or "[" in fig.axes[0].get_xlabel()
               for fig in figs)
    assert "matplotlib.pyplot" not in sys.modules or not sys.modules[
        "matplotlib.pyplot"].get_fignums()
    assert matplotlib.get_backend() == backend
    assert dict(matplotlib.rcParams) == rc
    with pytest.raises(ValueError, match="shape"):
        plots.rms_vs_damping_figure(damp, stiff, acc.T, "sprung_accel")


def test_rerun_replaced_the_earlier_folder_whole(report):
    out = report["out"]
    assert not (out / "stale.png").exists()
    assert "earlier" not in report["summary"]
    assert [p.name for p in out.parent.iterdir()] == ["R"]  # no temporary folder left


def test_refuses_to_replace_a_folder_that_is_not_a_report(tmp_path):
    keep = tmp_path / "mydata"
    keep.mkdir()
    (keep / "precious.txt").write_text("keep me")
    r = run("report", "--out", str(keep), "--quiet")
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("suspopt: error:"), r.stderr
    assert (keep / "precious.txt").read_text() == "keep me"
    # the same refusal path in-process (the process's one line and exit code: above)
    r = run_cli("report", "--out", str(keep / "precious.txt"), "--quiet")
    assert r.returncode == 2 and "is a file" in r.stderr
    r = run_cli("report", "--out", str(keep / "precious.txt" / "R"), "--quiet")  # unwritable
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and "cannot write" in lines[0], r.stderr
    assert sorted(p.name for p in keep.iterdir()) == ["precious.txt"]


@pytest.mark.parametrize("sig,existing,delay", [(signal.SIGINT, True, 1.5),
                                               (signal.SIGTERM, False, 0.2)])
def test_interrupted_run_leaves_nothing_behind(tmp_path, sig, existing, delay):
    out = tmp_path / "D"
    if existing:  # an earlier report folder must survive a failed run untouched
        _earlier_report(out)
    before = sorted(p.name for p in tmp_path.iterdir())
    p = subprocess.Popen([*CLI, "report", "--out", str(out), "--quiet"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         env=cold_env())
    try:
        deadline = time.monotonic() + 120
        while not any(q.name.startswith(".D.") for q in tmp_path.iterdir()):
            assert p.poll() is None, p.communicate()
            assert time.monotonic() < deadline, "no temporary folder appeared"
            time.sleep(0.02)
        time.sleep(delay)  # mid-way: the study is being computed into the temporary folder
        p.send_signal(sig)
        _, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 128 + sig, err  # 130 for SIGINT, 143 for SIGTERM
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("suspopt: error:"), err
    assert sorted(q.name for q in tmp_path.iterdir()) == before
    if existing:
        assert (out / "summary.json").read_text() == '{"earlier": true}\n'
        assert (out / "fig.png").read_bytes() == b"earlier"


def test_summary_plan_under_both_daily_limits(report):
    s = report["summary"]
    vp, opt = s["optimised_plan_vdv"], s["optimised_plan"]
    assert vp["vdv_limit"] == suspopt.metrics.iso2631.VDV_LIMIT_VALUE
    assert vp["vdv_estimate"] <= vp["vdv_limit"] * (1 + 1e-6)
    assert vp["exposure_a8"] <= s["exposure_limit"] * (1 + 1e-9)
    assert vp["certificate"]["global"]
    # one more limit can only cost trips; here it binds (the A(8) plan's eVDV is above 21)
    assert opt["vdv_estimate"] > vp["vdv_limit"]
    assert vp["trips_per_day"] < opt["trips_per_day"]
    md = (report["out"] / "report.md").read_text(encoding="utf-8")
    assert f"{vp['trips_per_day']:.2f} trips per day at A(8) = {vp['exposure_a8']:.3f}" in md
    plans = so.read_table(report["out"] / "speed_plans.csv")
    assert (plans["plan"] == "optimised + VDV").any()


# --------------------------------------------------------------------------- issue 9
def test_report_code_has_no_feature_detection_or_swallowed_failures():
    """Defect 6: no _available(), no guessed attributes, no optimiser error turned into a
    note, no module global for stopping; library messages name no CLI option."""
    import inspect
    import re

    import suspopt.report as rep
    from suspopt.report import (
        compute,
        figures,
        model_prose,
        model_section,
        prose,
        render,
        study,
        tables,
        writer,
    )

    text = "".join(inspect.getsource(m) for m in (rep, compute, figures, prose, render,
                                                  study, tables, writer, model_section,
                                                  model_prose))
    for banned in ("_available", "find_spec", "STOP_REQUESTED", "_pareto_frame",
                   'Error(f"--', 'Error("--'):
        assert banned not in text, banned
    assert "except" not in inspect.getsource(compute), "a failing step is caught"
    assert not re.search(r"getattr\([^()]*,[^()]*,", text), "getattr with a default"


def test_api_report_on_awkward_names_one_progress_total(tmp_path, capfd):
    """Defect 8 (one progress total from the start) and issue 12 item 21 (``|`` and a line
    break in a segment name keep report.md's tables whole), through the public API."""
    import re

    route = so.reference_route()
    names = ["a|b", "c\nd", "\u00e9t\u00e9"]
    segs = tuple(so.Segment(n, s.length, s.road, s.speed_limit)
                 for n, s in zip(names, route.segments, strict=True))
    study, files = so.report.make_report(tmp_path / "R", route=so.Route(segs, 8.0),
                                         progress=True)
    err = capfd.readouterr().err
    totals = set(re.findall(r"\d+/(\d+) \[", err))
    # 10 study steps + 11 figures + 10 tables + 1 pages; issue 9 defect 5 added one step
    # ("what the band leaves out") and one table (band_tail) to the former 30, deliberately;
    # issue 10 added the half car's 3 steps, 3 figures and 4 tables: 32 + 10 = 42; issue 18
    # the roll section's 2 steps and 2 figures: 42 + 4 = 46
    assert totals == {"46"}, totals
    md = (tmp_path / "R" / "report.md").read_text(encoding="utf-8")
    for block in re.findall(r"(?:^\|.*\|$\n?)+", md, flags=re.M):
        rows = block.strip().splitlines()
        cells = [len(re.split(r"(?<!\\)\|", r)) for r in rows]
        assert len(set(cells)) == 1, rows
    assert "a\\|b" in md and "c d" in md
    assert study.notes  # the hand plans do not fit these segment names: said so
    assert sorted(p.name for p in tmp_path.iterdir()) == ["R"]
    # a study pickles whole (its Pareto front's spec included): saved, or sent to a worker
    import pickle

    back = pickle.loads(pickle.dumps(study))
    assert back.summary() == study.summary()


def test_report_states_the_band_and_what_its_tail_takes(report):
    """Defect 5: the page states the band where it shows numbers, and a section and table
    show each limit's margin in the band and over the whole axis (the tyre-force ratio
    0.3 plan is at ~0.31 over the whole axis)."""
    s = report["summary"]
    bt = s["band_tail"]
    assert bt["band_hz"] == [0.1, 50.0]
    assert bt["tyre_force_ratio_limit"] == 0.3
    assert all(r["tail_share_of_margin"] is None for r in bt["rows"] if r["margin"] == 0)
    rows = pd.DataFrame(bt["rows"])
    assert set(rows["plan"]) == {"optimised", "optimised + tyre ratio 0.3", "optimised + VDV",
                                 "co-design", "travel-limited co-design"}
    tyre = rows[(rows["plan"] == "optimised + tyre ratio 0.3")
                & (rows["limit"] == "tyre_force_ratio_limit")].iloc[0]
    assert tyre["band_value"] == pytest.approx(0.3, rel=1e-9)
    assert tyre["whole_axis_value"] == pytest.approx(0.3099, abs=2e-4)
    assert np.isnan(tyre["tail_share_of_margin"]) and not tyre["meets_limit_whole_axis"]
    # every limit each plan was solved under has its row
    assert set(rows[rows["plan"] == "optimised + VDV"]["limit"]) == {"exposure_limit",
                                                                      "vdv_limit"}
    assert set(rows[rows["plan"] == "travel-limited co-design"]["limit"]) == {
        "exposure_limit", "travel_rms_limit"}
    vdv_a8 = rows[(rows["plan"] == "optimised + VDV") & (rows["limit"] == "exposure_limit")]
    assert 0 < vdv_a8["tail_share_of_margin"].iloc[0] < 0.01  # a margin, barely touched
    csv = so.read_table(report["out"] / "band_tail.csv")
    assert len(csv) == len(rows)
    np.testing.assert_array_equal(csv["whole_axis_value"], rows["whole_axis_value"])
    md = (report["out"] / "report.md").read_text(encoding="utf-8")
    assert "## 14. What the band leaves out" in md
    assert "the tyre-force ratio limit 0.3 really admits 0.310" in md
    assert md.count("0.1-50 Hz") >= 10  # intro, sections, table notes
    for note in ("speed_plans.csv`](speed_plans.csv): speed plans per segment",
                 "pareto_front.csv`](pareto_front.csv): comfort/grip"):
        line = next(x for x in md.splitlines() if note in x)
        assert "over 0.1-50 Hz" in line, line
    # the keys that were there before are unchanged in kind
    assert {"optimised_plan", "optimised_plan_vdv", "codesign", "notes"} <= set(s)


# --------------------------------------------------------------------------- issue 10
def test_half_car_section_states_what_the_model_computed(report):
    """The half-car section: the symmetric twin's notches are zeros at (2k+1) v/(2L) and
    k v/L (computed minima, the formula from the summary's L and v), the seat plan
    against the plan at the body (both evaluated at the seat), the binding axis, and the
    flat-ride result; the pages show the three sections."""
    s = report["summary"]
    hc = s["half_car"]
    v, L = hc["speed_kmh"] / 3.6, hc["wheelbase"]
    nt = so.read_table(report["out"] / "half_car_notches.csv")
    twin = nt[nt["car"] == "symmetric twin"]
    for output, family, formula in (("heave_accel", "heave", lambda k: (2 * k + 1) * v / (2 * L)),
                                    ("pitch_accel", "pitch", lambda k: (k + 1) * v / L)):
        rows = twin[twin["output"] == output]
        assert set(rows["family"]) == {family}  # no minimum in the other family's windows
        expect = np.array([formula(k) for k in range(len(rows))])
        assert expect[-1] <= 50.0 < formula(len(rows))  # every zero in the band is found
        np.testing.assert_allclose(rows["notch_hz"], expect, rtol=1e-6)
        assert (rows["depth_db"] < -100).all()  # a zero of |H|, not a dip
    own = nt[nt["car"] == "own"]
    assert (own["depth_db"] > -100).all() and len(own) >= 12  # the asymmetric car: no zeros
    plan, at = hc["seat_plan"], hc["plans_at_seat"]
    seat, body = at["optimised at the seat"], at["optimised at the body"]
    assert plan["exposure_a8"] <= plan["exposure_limit"] * (1 + 1e-9)
    assert seat["a8"] == pytest.approx(plan["exposure_a8"], rel=1e-6)  # re-evaluated
    assert seat["z"] == pytest.approx(plan["exposure_axes"]["z"], rel=1e-6)
    assert seat["x"] == pytest.approx(plan["exposure_axes"]["x"], rel=1e-6)
    axes = plan["exposure_axes"]
    assert plan["binding_axis"] == max(axes, key=axes.get)
    assert plan["certificate"]["global"]
    assert body["trips_per_day"] == pytest.approx(s["optimised_plan"]["trips_per_day"])
    if body["a8"] <= plan["exposure_limit"]:  # the body plan is feasible at the seat
        assert plan["trips_per_day"] >= body["trips_per_day"] * (1 - 1e-9)
    fr = pd.DataFrame(hc["flat_ride"]["summary"])
    grid = so.read_table(report["out"] / "half_car_flat_ride_grid.csv")
    for _, row in fr[fr["design"] != "own"].iterrows():
        pool = grid[grid["set"] == ("grid" if row["design"] == "grid best" else "line")]
        assert row[row["objective"]] == pytest.approx(pool[row["objective"]].min(), rel=1e-12)
    own_row = fr[fr["design"] == "own"].iloc[0]
    assert own_row["front_spring_stiffness"] == 30800.0
    md = (report["out"] / "report.md").read_text(encoding="utf-8")
    for k, title in enumerate(("Half car: transfer functions and wheelbase filtering",
                               "Half car: the speed plan at the seat",
                               "Half car: flat ride (front / rear ride frequencies)"), 15):
        assert f"## {k}. {title}" in md
    assert f"{plan['trips_per_day']:.3f} trips per day at A(8) = {plan['exposure_a8']:.4f}" in md
    assert f"ratio {own_row['ratio_rear_to_front']:.3f}" in md


def test_a_route_on_a_measured_road_is_reported_without_the_codesign(tmp_path):
    """Issue 16 5.8: ``report`` with a valid route whose rough segment is a measured
    (tabulated) road failed as a whole after 20-30 s: the co-design step called
    so.codesign, which needs power-law roads with w >= 2.  The report is written; the
    co-design is left out with a note, its section says why and has neither figure nor
    table, and summary.json's co-design entries are null (the plans are still solved)."""
    from suspopt.optimise.reference_study import default_design_box
    from suspopt.report.compute import codesign_step

    n = np.geomspace(0.01, 10.0, 30)
    ref = so.reference_route()
    segs = tuple(so.Segment(s.name, s.length, so.TabulatedRoad.sample(s.road, n, name=s.name)
                            if s.name == "rough" else s.road, s.speed_limit)
                 for s in ref.segments)
    route = so.Route(segs, ref.driving_hours)
    car = so.reference_car()
    with pytest.raises(so.SuspoptError, match="power-law roads"):
        so.codesign(car, route)  # what the step called
    notes = []
    box = default_design_box(car.front.spring_stiffness)
    assert codesign_step(car, route, box, None, notes) == {"codesign": {},
                                                           "codesign_travel_limit": None}
    assert len(notes) == 1 and "co-design is left out" in notes[0]
    study, files = so.report.make_report(tmp_path / "R", route=route)
    assert "codesign.png" not in files["figures"] and "codesign.csv" not in files["tables"]
    summary = json.loads((tmp_path / "R" / "summary.json").read_text())
    assert summary["codesign"] is None and summary["codesign_travel_limited"] is None
    assert any("co-design is left out" in s for s in summary["notes"])
    assert summary["optimised_plan"]["certificate"]["global"] is True
    md = (tmp_path / "R" / "report.md").read_text(encoding="utf-8")
    section = next(b for b in md.split("\n## ")
                   if b.split("\n", 1)[0].endswith(". Suspension + speed co-design"))
    assert "Not solved on this route" in section and "![" not in section
    assert "Table:" not in section
