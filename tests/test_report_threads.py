"""The report's sections take a step's result computed elsewhere (the report's second
thread): :func:`suspopt.report.roll.run_roll` (``response=``) and
:func:`suspopt.report.model_section.run_half_car` (``flat_ride=``) call the given function
in place of the step, the roll section after its plans (so the main thread waits for the
second thread's result last).  A route with a measured road: no plan is solved (fast)."""

from __future__ import annotations

import numpy as np

import suspopt as so
from suspopt.report import model_section, roll


def _measured_route():
    n = np.geomspace(0.01, 10.0, 30)
    ref = so.reference_route()
    segs = tuple(so.Segment(s.name, s.length, so.TabulatedRoad.sample(s.road, n, name=s.name)
                            if s.name == "rough" else s.road, s.speed_limit)
                 for s in ref.segments)
    return so.Route(segs, ref.driving_hours)


def test_roll_takes_the_response_from_elsewhere_after_its_plans(monkeypatch):
    calls = []
    real_plan = roll.plan_step
    monkeypatch.setattr(roll, "plan_step", lambda *a, **k: calls.append("plan") or
                        real_plan(*a, **k))
    monkeypatch.setattr(roll, "response_step",
                        lambda *a: (_ for _ in ()).throw(AssertionError("computed here")))
    given = {"full": {"z": np.ones(2)}, "half": {"z": np.ones(2)}, "bars": np.arange(3.0),
             "bar_y": np.ones(3), "bar_tyre": np.ones(3), "bar_roll_hz": np.ones(3)}
    rs = roll.run_roll(so.reference_car(), _measured_route(),
                       response=lambda: calls.append("response") or given)
    assert calls == ["plan", "response"]
    assert rs.bars is given["bars"] and rs.full is given["full"] and rs.full_plan is None


def test_half_car_takes_the_flat_ride_from_elsewhere(monkeypatch):
    monkeypatch.setattr(model_section, "flat_ride_step",
                        lambda *a, **k: (_ for _ in ()).throw(AssertionError("computed here")))
    sentinel = object()
    hs = model_section.run_half_car(so.reference_car(), _measured_route(), None,
                                    notes=[], flat_ride=lambda: sentinel)
    assert hs.flat_ride is sentinel and hs.seat_plan is None
