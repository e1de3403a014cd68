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


def test_half_car_takes_the_transfer_functions_from_elsewhere(monkeypatch):
    monkeypatch.setattr(model_section, "transfer_step",
                        lambda *a, **k: (_ for _ in ()).throw(AssertionError("computed here")))
    given = {"f_hz": np.ones(2), "magnitudes": {}, "notches": None}
    flat = object()
    hs = model_section.run_half_car(so.reference_car(), _measured_route(), None, notes=[],
                                    flat_ride=lambda: flat, transfer=lambda: given)
    assert hs.f_hz is given["f_hz"] and hs.flat_ride is flat


def test_roll_takes_the_full_cars_plan_from_elsewhere(monkeypatch):
    sentinel = object()
    monkeypatch.setattr(roll, "full_plan_step",
                        lambda *a: (_ for _ in ()).throw(AssertionError("computed here")))
    monkeypatch.setattr(roll, "optimise_speeds", lambda *a, **k: "half plan", raising=False)
    full, half = roll.roll_cars(so.reference_car(), roll.roll_inputs(so.reference_car()))
    r = roll.plan_step(full, half, so.reference_route(), half_plan="half plan",
                       full_plan=lambda: sentinel)
    assert r == {"full_plan": sentinel, "half_plan": "half plan"}


def test_a_failure_does_not_wait_for_the_other_threads_step(monkeypatch):
    """Task 3 fails while the second thread is inside a step: the failure is raised at
    once (an interrupt ends the run now, not after that step), and the queued steps never
    run."""
    import threading

    from suspopt.report import compute

    inside, release, ran = threading.Event(), threading.Event(), []

    def blocking_tasks(*_a):
        inside.set()
        release.wait(60)
        ran.append("tasks 1-2")
        return {}

    def task3(*_a):
        assert inside.wait(60)
        raise so.SuspoptError("task 3 failed")

    monkeypatch.setattr(compute, "_tasks_1_2", blocking_tasks)
    monkeypatch.setattr(compute, "_task3", task3)
    monkeypatch.setattr(compute, "half_car_transfer_step", lambda *_a: ran.append("transfer"))
    try:
        with np.testing.assert_raises_regex(so.SuspoptError, "task 3 failed"):
            compute._compute(so.reference_car(), so.reference_route(), None, lambda: None)
        assert not release.is_set() and ran == []   # returned while the step was running
    finally:
        release.set()


def test_steps_the_other_thread_has_not_started_are_taken_back():
    """:class:`suspopt.report.compute._Shared`: a queued step not yet started is computed
    by the caller (never by the other thread); while the other thread is inside the step
    asked for, the caller computes the steps not started (the last first), then waits."""
    import threading
    from concurrent.futures import ThreadPoolExecutor

    from suspopt.report.compute import _Shared

    inside, release, ran = threading.Event(), threading.Event(), []

    def step(name):
        def run():
            ran.append((name, threading.current_thread().name[:5]))
            if name == "a":                 # the other thread stays inside "a" ...
                inside.set()
                assert release.wait(60)
            if name == "b":                 # ... until the caller has computed "b"
                release.set()
            return name.upper()
        return run

    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="other") as pool:
        busy = pool.submit(inside.wait, 60)
        first = _Shared(pool, threading.Event(), {"x": step("x")})
        assert first.get("x") == "X" and ran == [("x", "MainT")]  # not started: taken here
        inside.set()
        assert busy.result() is True
        inside.clear()
        shared = _Shared(pool, threading.Event(), {k: step(k) for k in "abc"})
        assert inside.wait(60)
        assert shared.get("a") == "A"
        assert [shared.get(k) for k in "bc"] == ["B", "C"]
    assert ran == [("x", "MainT"), ("a", "other"), ("c", "MainT"), ("b", "MainT")]
