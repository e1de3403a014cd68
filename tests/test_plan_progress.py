"""Progress bars of single speed plans (issue 19, section 4): so.optimise_speeds(progress=).

A plan of the half car (Lagrangian decomposition, branch and bound) or of a quarter car on a
non-convex route (Lagrangian decomposition) counts its steps on a tqdm bar on stderr:
shown with ``progress=True``, never with ``False``, and with ``"auto"`` only on a terminal
(stderr is captured here, so not); never a second bar under another one.  Oracles: the
captured stderr, the bar's own count, and the plans themselves (equal with and without
a bar).
"""

from __future__ import annotations

import pytest

import suspopt as so
from suspopt._progress import progress_bar, step_bar, tick
from suspopt.cli import main


@pytest.fixture(scope="module")
def nonconvex_route():
    """A w = 1.5 segment: the quarter car's Lagrangian path (not the convex program)."""
    return so.Route((so.Segment("a", 20000.0, so.PowerLawRoad(severity=10e-6, waviness=1.5),
                                30.0),
                     so.Segment("b", 5000.0, so.PowerLawRoad(severity=10e-6, waviness=2.5),
                                30.0)))


def test_step_bar_counts_ticks_and_stays_off_under_another_bar(capsys):
    tick("nothing open")  # no bar: nothing happens
    with step_bar(True, "plan") as bar:
        tick("a")
        tick("b", n=2)
    assert bar.n == 3
    assert "plan" in capsys.readouterr().err
    with progress_bar(True, "outer", total=2) as outer, step_bar(True, "inner") as inner:
        tick("x")
        assert inner.disable and outer.n == 0  # the outer bar is not advanced either
    err = capsys.readouterr().err
    assert "outer" in err and "inner" not in err
    with pytest.raises(so.SuspoptError, match="progress = 'yes' must be True, False"):
        with step_bar("yes", "x"):
            pass


@pytest.mark.parametrize("progress, shown", [(True, True), (False, False), ("auto", False)])
def test_a_quarter_car_plan_on_a_nonconvex_route(nonconvex_route, capsys, progress, shown):
    qc = so.reference_car().corner("front")
    plan = so.optimise_speeds(qc, nonconvex_route, progress=progress)
    err = capsys.readouterr().err
    assert ("speed plan" in err) is shown, err
    assert plan.success and plan.certificate["global"]
    if shown:
        with step_bar(True, "count") as bar:  # the steps the plan reported
            from suspopt.trips.limits import Limits
            from suspopt.trips.optimise import plan_under

            again = plan_under(qc, nonconvex_route, Limits(exposure_limit=1.15))
        assert bar.n >= 3  # the dual search's evaluations, at least
        assert again.speeds_kmh == plan.speeds_kmh


def test_a_half_car_plan_shows_its_branch_and_bound(capsys):
    hc = so.reference_car().half_car()
    route = so.reference_route()
    plan = so.optimise_speeds(hc, route, exposure_limit=0.5, progress=True)
    err = capsys.readouterr().err
    assert "speed plan" in err, err
    assert plan.success and plan.binding_axis == "z"


def test_cli_trips_quiet_and_json_have_no_bar(capsys):
    for flags in (("--quiet",), ("--json",)):
        code = main(["trips", *flags])
        out, err = capsys.readouterr()
        assert code == 0 and err == "", err
