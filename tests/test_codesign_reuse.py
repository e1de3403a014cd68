"""codesign's reuse keywords (issue 19 §5): ``scan=`` (:func:`codesign_scan`, one scan of
the box for several limits) and ``nominal_plan=`` give the result of a codesign that
computes both itself, to the last bit; a scan or a plan of other arguments is refused."""

import dataclasses

import numpy as np
import pytest

import suspopt as so
from suspopt.errors import SuspoptError
from suspopt.trips.codesign import CodesignScan, codesign_scan

BOX = {"spring_stiffness": (15400.0, 61600.0), "damping": (1000.0, 9000.0)}
POINTS = 7


def _same(a, b):
    assert a.design == b.design
    assert a.trips_per_day == b.trips_per_day
    assert a.nominal_trips_per_day == b.nominal_trips_per_day
    assert a.plan.speeds_kmh == b.plan.speeds_kmh
    assert a.message == b.message


def test_a_reused_scan_and_nominal_plan_change_nothing(front, route):
    scan = codesign_scan(front, route, bounds=BOX, scan_points=POINTS)
    assert isinstance(scan, CodesignScan)
    assert np.asarray(scan.coef["sprung_accel"]).shape == (len(route.segments), POINTS, POINTS)
    for kw in ({}, {"travel_rms_limit": 0.012}):
        own = so.codesign(front, route, bounds=BOX, scan_points=POINTS, progress=False, **kw)
        nominal = so.optimise_speeds(front, route, exposure_limit=1.15, **kw)
        reused = so.codesign(front, route, bounds=BOX, progress=False, scan=scan,
                             nominal_plan=nominal, **kw)
        _same(own, reused)
        # the nominal plan is the starting design's own: the codesign's message says so
        assert reused.nominal_trips_per_day == nominal.trips_per_day


def test_a_scan_or_plan_of_other_arguments_is_refused(front, route):
    scan = codesign_scan(front, route, bounds=BOX, scan_points=POINTS)
    other_box = {**BOX, "damping": (1000.0, 8000.0)}
    with pytest.raises(SuspoptError, match="scan was computed for another"):
        so.codesign(front, route, bounds=other_box, scan=scan, progress=False)
    with pytest.raises(SuspoptError, match="scan was computed for another"):
        so.codesign(front.replace(damping=2000.0), route, bounds=BOX, scan=scan,
                    progress=False)
    with pytest.raises(SuspoptError, match="scan was computed for another"):
        so.codesign(front, route, bounds=BOX, scan=scan, scan_points=9, progress=False)
    with pytest.raises(SuspoptError, match="scan was computed for another"):
        so.codesign(front, dataclasses.replace(route), bounds=BOX, scan=scan, progress=False)
    with pytest.raises(SuspoptError, match="must be a CodesignScan"):
        so.codesign(front, route, bounds=BOX, scan={"coef": 1}, progress=False)
    plan = so.optimise_speeds(front, route, exposure_limit=1.15)
    with pytest.raises(SuspoptError, match="nominal_plan must be"):
        so.codesign(front, route, bounds=BOX, scan=scan, travel_rms_limit=0.012,
                    nominal_plan=plan, progress=False)
