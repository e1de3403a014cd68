"""Issue 9 defect 5 (the band stated; what its tail takes of each limit's margin) and
defect 6 (suspopt.plots.figures takes explicit inputs, no guessed attributes)."""

import inspect
import math
import re

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import suspopt as so
from suspopt.errors import SuspoptError
from suspopt.plots import figures as plots
from suspopt.report.band import (
    BAND_TAIL_COLUMNS,
    LIMITED_QUANTITIES,
    band_tail,
    band_text,
    limit_row,
)


@pytest.fixture(scope="module")
def tyre_case():
    qc = so.reference_car().corner("front")
    route = so.reference_route()
    plan = so.optimise_speeds(qc, route, exposure_limit=1.15, tyre_force_ratio_limit=0.3)
    return qc, route, plan


def test_tyre_ratio_limit_really_admits_about_031_over_the_whole_axis(tyre_case):
    """Defect 5: on the very rough road (w = 2) the whole axis gives ~3 % more rms tyre
    force, so a plan held to ratio 0.3 in the band is at ~0.31 over the whole axis."""
    df = band_tail({"tyre": tyre_case})
    assert tuple(df.columns) == BAND_TAIL_COLUMNS
    assert set(df["limit"]) == {"exposure_limit", "tyre_force_ratio_limit"}
    row = df.set_index("limit").loc["tyre_force_ratio_limit"]
    assert row["band_value"] == pytest.approx(0.3, rel=1e-9)
    assert row["whole_axis_value"] == pytest.approx(0.3099285, rel=1e-5)
    assert 3.0 < row["whole_axis_excess_pct"] < 3.6
    assert row["margin"] == 0.0 and math.isnan(row["tail_share_of_margin"])  # it binds
    assert not row["meets_limit_whole_axis"]
    # the whole-axis value is the model on FrequencyGrid.default(0, inf), same speeds/trips
    qc, route, plan = tyre_case
    whole = so.evaluate_speeds(qc, route, plan.speeds_kmh,
                               grid=so.FrequencyGrid.default(0, math.inf),
                               trips_per_day=plan.trips_per_day)
    assert row["whole_axis_value"] == max(whole.segment_tyre_force_ratio.values())


def test_band_tail_refuses_what_is_not_a_case(tyre_case):
    qc, route, plan = tyre_case
    with pytest.raises(SuspoptError, match="band_tail case 'x'"):
        band_tail({"x": (qc, route, plan.to_dict())})
    with pytest.raises(SuspoptError, match="band_tail case 'y'"):
        band_tail({"y": plan})


@settings(max_examples=60, deadline=None)
@given(limit=st.floats(1e-3, 1e3), band=st.floats(0.0, 2.0), extra=st.floats(0.0, 0.5),
       name=st.sampled_from(sorted(LIMITED_QUANTITIES)))
def test_fuzz_limit_row_is_consistent(limit, band, extra, name):
    """Fuzz: a row's margin, tail share, excess and verdict agree with each other."""
    band_value = band * limit
    whole_value = band_value * (1 + extra)
    r = limit_row("p", name, limit, band_value, whole_value)
    assert r["meets_limit_whole_axis"] == (whole_value <= limit)
    assert r["whole_axis_excess_pct"] == pytest.approx(100 * (whole_value / limit - 1),
                                                       abs=1e-9)
    if limit - band_value > 1e-9 * limit:
        assert r["margin"] == limit - band_value
        assert r["tail_share_of_margin"] == pytest.approx(
            (whole_value - band_value) / (limit - band_value))
        if r["tail_share_of_margin"] <= 1:
            assert r["meets_limit_whole_axis"] or whole_value == pytest.approx(limit)
    else:
        assert r["margin"] == 0.0 and math.isnan(r["tail_share_of_margin"])


def test_plan_table_states_the_band_and_json_does_not_change(tyre_case):
    """Defect 5: the CLI plan table (trips, codesign) states its band; --json unchanged."""
    from suspopt.cli.commands.trips import band_line, plan_text

    d = tyre_case[2].to_dict()
    text = plan_text(d, "plan")
    assert ("band: 0.1-50 Hz (the report's; FrequencyGrid.default(0, inf) for the whole axis)"
            in text.splitlines())
    assert band_line((0.5, 20.0)).startswith("band: 0.5-20 Hz (")
    assert "band" not in d and "band_hz" not in d
    assert band_text((0.1, 50.0)) == "0.1-50 Hz" and band_text((0.0, math.inf)) == "0-inf Hz"


# --------------------------------------------------------------------------- defect 6
def test_plots_guess_no_attributes():
    """Defect 6: no getattr with a default, no vars(), no attribute fallbacks in plots."""
    src = inspect.getsource(plots)
    assert not re.search(r"getattr\(", src)
    assert "vars(" not in src and "hasattr(" not in src


class _Look:
    """An object with the right attribute names but none of the documented kinds."""

    sprung_accel_rms = np.array([1.0, 2.0])
    tyre_force_rms = np.array([2.0, 1.0])
    speeds_kmh = {"a": 10.0}
    segment_weighted_rms = {"a": 1.0}
    exposure_a8 = 1.0
    trips_per_day = 1.0


def test_plots_refuse_other_kinds_naming_the_argument():
    front = pd.DataFrame({"sprung_accel_rms": [1.0, 2.0], "tyre_force_rms": [2.0, 1.0]})
    with pytest.raises(SuspoptError, match="front must be a pandas DataFrame"):
        plots.pareto_figure(_Look())
    with pytest.raises(SuspoptError, match="cloud has no column 'tyre_force_rms'"):
        plots.pareto_figure(front, cloud={"sprung_accel_rms": [1.0]})
    with pytest.raises(SuspoptError, match="reference must be"):
        plots.pareto_figure(front, reference=_Look())
    with pytest.raises(SuspoptError, match=r"knee has no column 'tyre_force_rms'"):
        plots.pareto_figure(front, knee={"sprung_accel_rms": 1.0})
    with pytest.raises(SuspoptError, match=r"plans\['p'\] must be a SpeedPlan or a mapping"):
        plots.speed_plans_figure({"p": _Look()})
    with pytest.raises(SuspoptError, match=r"plans\['p'\] has no 'exposure_a8'"):
        plots.speed_plans_figure({"p": {"speeds_kmh": {"a": 1.0}, "exposure": 1.0,
                                        "trips_per_day": 1.0}})
    with pytest.raises(SuspoptError, match=r"plans\['p'\] must be a SpeedPlan"):
        plots.weighted_rms_vs_speed_figure([1.0, 2.0], {"a": [1.0, 2.0]}, plans={"p": _Look()})
    with pytest.raises(SuspoptError, match=r"designs\['d'\] has no 'damping'"):
        plots.codesign_figure({"d": {"spring_stiffness": 1.0, "trips_per_day": 1.0,
                                     "speeds_kmh": {"a": 1.0}}})
    with pytest.raises(SuspoptError, match="continuous must be"):
        plots.optimal_damping_figure([1.0, 2.0], [1.0, 2.0], [1.0, 2.0], continuous=_Look())
    with pytest.raises(SuspoptError, match="psds must be a mapping"):
        plots.response_psd_figure([1.0, 2.0], [[1.0, 2.0]])
    with pytest.raises(SuspoptError, match="output = 'nope' has no label"):
        plots.transfer_function_figure([1.0, 2.0], {"a": [1.0, 1.0]}, "nope")


def test_plots_take_the_documented_kinds(tyre_case):
    """A ParetoFront, DataFrames, Series, mappings and SpeedPlans are drawn."""
    from matplotlib.figure import Figure

    qc, route, plan = tyre_case
    front = pd.DataFrame({"sprung_accel_rms": [1.0, 1.5, 2.0], "tyre_force_rms": [3.0, 2.0, 1.0],
                          "damping": [1000.0, 2000.0, 3000.0]})
    figs = [plots.pareto_figure(front, knee=front.iloc[1], points=front,
                                reference={"sprung_accel_rms": 1.2, "tyre_force_rms": 2.5}),
            plots.speed_plans_figure({"opt": plan, "dict": plan.to_dict()}),
            plots.weighted_rms_vs_speed_figure([10.0, 100.0],
                                               {s: [0.1, 1.0] for s in route.names},
                                               plans={"opt": plan})]
    assert all(isinstance(f, Figure) for f in figs)
