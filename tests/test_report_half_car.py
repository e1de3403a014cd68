"""The report's half-car section (issue 10, Product -> Report): its numerics and figures.

The section inside the report (pages, summary, tables) is tested on the report run by
tests/test_report.py; here the pieces, in-process and cheap (the transfer functions and
notches one frequency-response compile per output; one seat exposure compile).
"""

import json

import numpy as np
import pandas as pd
import pytest

import suspopt as so
from suspopt._jax import float64
from suspopt.errors import SuspoptError
from suspopt.models.half_car import polynomial_coefficients
from suspopt.models.seat import Seat
from suspopt.optimise import analyses as A
from suspopt.plots import model_figures as hp
from suspopt.report import model_section as H

CAR = so.reference_car()


def _oracle_gain(hc, output, tau, f_hz):
    """|H| from the half car's exact polynomial coefficients by numpy's Horner rule, an
    evaluation independent of the engine's jitted kernel (the test's oracle)."""
    from numpy.polynomial import polynomial as P

    with float64():
        delta, nf, nr = (np.asarray(c) for c in polynomial_coefficients(hc, output))
    s = 2j * np.pi * np.asarray(f_hz, dtype=float)
    return np.abs((P.polyval(s, nf) + P.polyval(s, nr) * np.exp(-s * tau)) / P.polyval(s, delta))


@pytest.fixture(scope="module")
def own():
    hc, _ = H.study_half_car(CAR)
    return hc


@pytest.mark.parametrize("speed_kmh", [80.0, 43.0])
def test_symmetric_car_heave_and_pitch_vanish_at_the_wheelbase_notches(speed_kmh):
    """a = b, equal axles, dynamic index 1, no seat: the computed |H| of heave has zeros at
    (2k+1) v/(2L) and that of pitch at k v/L, and no notch between them (the minima
    are found by the model; the formula only names the frequencies to compare with)."""
    twin = H.symmetric_twin(CAR)
    assert float(twin.cog_to_front_axle) == float(twin.cog_to_rear_axle)
    assert float(twin.dynamic_index) == pytest.approx(1.0, rel=1e-14)
    assert twin.seat_kind == "none"
    v, L = speed_kmh / 3.6, float(twin.wheelbase)
    for output, family, first, step in (("heave_accel", "heave", v / (2 * L), v / L),
                                        ("pitch_accel", "pitch", v / L, v / L)):
        rows = pd.DataFrame(A.find_notches(twin, output, v, 0.1, 50.0))
        assert set(rows["family"]) == {family}
        expect = first + step * np.arange(len(rows))
        assert expect[-1] <= 50.0 < expect[-1] + step
        np.testing.assert_allclose(rows["notch_hz"], expect, rtol=1e-6)
        assert (rows["depth_db"] < -100.0).all(), rows
        peak = _oracle_gain(twin, output, L / v, np.geomspace(0.1, 50, 2000)).max()
        assert (rows["gain"] < 1e-5 * peak).all()


def test_asymmetric_car_notches_are_marked_where_they_are(own):
    v = 80 / 3.6
    tau = float(own.wheelbase) / v
    tf = H.transfer_step(own, v)
    nt = tf["notches"]
    assert set(nt["output"]) == set(H.TF_OUTPUTS_HALF_CAR) and set(nt["car"]) == {"own"}
    for o in H.TF_OUTPUTS_HALF_CAR:
        np.testing.assert_allclose(tf["magnitudes"][o], _oracle_gain(own, o, tau, tf["f_hz"]),
                                   rtol=1e-10)
    for _, r in nt.iterrows():
        f = np.geomspace(r["notch_hz"] * 0.98, r["notch_hz"] * 1.02, 401)
        h = _oracle_gain(own, r["output"], tau, f)
        assert r["gain"] <= h.min() * (1 + 1e-9)  # a true local minimum of |H|
        assert abs(r["notch_hz"] - r["symmetric_hz"]) < 0.25 / tau  # in its own window
        assert -100 < r["depth_db"] < 0  # shallower than a zero: the car is not symmetric
    # seat_accel_x is height x pitch_accel: the same notches
    px = nt[nt["output"] == "pitch_accel"]["notch_hz"].to_numpy()
    np.testing.assert_allclose(nt[nt["output"] == "seat_accel_x"]["notch_hz"], px, rtol=1e-9)


def test_gain_is_the_engines_frequency_response(own):
    f = np.geomspace(0.1, 50, 300)
    h = so.frequency_response(own, f, "seat_accel_z", speed=80 / 3.6)
    g = _oracle_gain(own, "seat_accel_z", float(own.wheelbase) / (80 / 3.6), f)
    np.testing.assert_allclose(g, np.abs(h), rtol=1e-10)


def test_the_study_seat_and_the_vehicles_own():
    hc, source = H.study_half_car(CAR)
    assert source == "study" and hc.seat_kind == "compliant"
    assert hc.seat.natural_frequency == pytest.approx(H.STUDY_SEAT_HZ, rel=1e-12)
    a, b = CAR.cog_to_front_axle, CAR.cog_to_rear_axle
    assert -b < hc.seat.position < a
    mine = Seat(mass=70.0, stiffness=4e4, damping=800.0, position=0.1, height=0.4)
    hc2, source2 = H.study_half_car(CAR.replace(seat=mine))
    assert source2 == "vehicle" and hc2.seat == mine


def test_ride_frequency_is_eq_23_and_its_inverse():
    masses = H.corner_sprung_masses(CAR.half_car())
    for i, axle in enumerate(("front", "rear")):
        qc = CAR.corner(axle)
        assert masses[i] == pytest.approx(float(qc.sprung_mass), rel=1e-14)
        f = H.ride_frequency(qc.spring_stiffness, masses[i], qc.tyre_stiffness)
        assert f == pytest.approx(so.natural_frequencies(qc)["bounce_hz"], rel=1e-14)
        k = H.spring_for_ride_frequency(np.array([0.8, f, 1.9]), masses[i], qc.tyre_stiffness)
        np.testing.assert_allclose(H.ride_frequency(k, masses[i], qc.tyre_stiffness),
                                   [0.8, f, 1.9], rtol=1e-12)
        assert k[1] == pytest.approx(float(qc.spring_stiffness), rel=1e-12)
    with pytest.raises(SuspoptError, match="tyre stiffness"):
        H.spring_for_ride_frequency(20.0, masses[0], CAR.tyre_stiffness)


@pytest.fixture(scope="module")
def flat(own):
    return H.flat_ride_step(own)


def test_flat_ride_grid_is_the_engines_rms(own, flat):
    fr = flat
    n = H.FLAT_RIDE_POINTS
    assert fr.grid["pitch_accel_rms"].shape == (n, n)
    c = n // 2
    assert fr.grid["front_spring_stiffness"][c, c] == CAR.front.spring_stiffness
    assert fr.front_hz[c] == pytest.approx(fr.own["front_ride_hz"], rel=1e-12)
    e = so.seat_exposure(own, H.TASK2_ROAD, 80 / 3.6)
    assert fr.grid["seat_a_wz"][c, c] == pytest.approx(e.a_wz, rel=1e-8)
    assert fr.grid["seat_a_wx"][c, c] == pytest.approx(e.a_wx, rel=1e-8)
    assert fr.grid["seat_value"][c, c] == pytest.approx(e.value, rel=1e-8)
    s = fr.summary
    for obj in H.FLAT_RIDE_OBJECTIVES:
        g = s[(s["design"] == H.GRID_BEST) & (s["objective"] == obj)].iloc[0]
        assert g[obj] == pytest.approx(fr.grid[obj].min(), rel=1e-14)
        ln = s[(s["design"] == H.LINE_BEST) & (s["objective"] == obj)].iloc[0]
        assert ln[obj] == pytest.approx(fr.line[obj].min(), rel=1e-14)
        assert ln["within_olley"] == bool(1.1 <= ln["ratio_rear_to_front"] <= 1.3)
    # the line keeps the own geometric-mean ride frequency
    np.testing.assert_allclose(fr.line["front_ride_hz"] * fr.line["rear_ride_hz"],
                               fr.own["front_ride_hz"] * fr.own["rear_ride_hz"], rtol=1e-12)
    # one figure from it (drawn, no pyplot), and it refuses a grid of the wrong shape
    fig = hp.flat_ride_figure(fr.front_hz, fr.rear_hz, fr.grid, fr.line, fr.own)
    assert len(fig.axes) >= 3 and all(ax.get_xlabel() for ax in fig.axes[:1])
    with pytest.raises(SuspoptError, match="grid\\['pitch_accel_rms'\\]"):
        hp.flat_ride_figure(fr.front_hz, fr.rear_hz,
                            {**fr.grid, "pitch_accel_rms": fr.grid["pitch_accel_rms"][1:]},
                            fr.line, fr.own)


def test_flat_ride_refuses_a_ride_frequency_no_spring_gives():
    stiff = CAR.replace(tyre_stiffness=1.0e5).half_car(seat=H.study_seat(CAR)).replace(
        front_spring_stiffness=3.0e5)
    with pytest.raises(SuspoptError, match="no spring gives it"):
        H.flat_ride_step(stiff)


def test_half_car_plots_refuse_what_they_cannot_draw():
    f = np.geomspace(0.1, 50, 10)
    notches = pd.DataFrame({"output": [], "family": [], "symmetric_hz": [], "notch_hz": []})
    with pytest.raises(SuspoptError, match="magnitudes names output 'bogus'"):
        hp.transfer_figure(f, {"bogus": np.ones(10)}, notches)
    with pytest.raises(SuspoptError, match="magnitudes\\['heave_accel'\\] has shape"):
        hp.transfer_figure(f, {"heave_accel": np.ones(9)}, notches)
    with pytest.raises(SuspoptError, match="notches has no column 'notch_hz'"):
        hp.transfer_figure(f, {"heave_accel": np.ones(10)}, notches.drop(columns="notch_hz"))
    with pytest.raises(SuspoptError, match="plans has no column 'plan_seat_A_z8'"):
        hp.seat_plan_figure(pd.DataFrame({"plan": ["a"], "segment": ["s"],
                                          "speed_kmh": [50.0]}))
    with pytest.raises(SuspoptError, match="plans must be a pandas DataFrame"):
        hp.seat_plan_figure([1, 2])
    fig = hp.transfer_figure(f, {"heave_accel": np.ones(10)}, notches, speed_kmh=80)
    assert "80 km/h" in fig.get_suptitle()


def test_a_route_the_half_car_cannot_plan_leaves_the_plan_out_and_says_so(own, flat):
    """The half car's speed plans need scalar power-law roads: on a tabulated route the
    section leaves the plan out with a note (as the tyre-ratio plan does), and its other
    parts, tables and figures stay."""
    from types import SimpleNamespace

    from suspopt.report.figures import half_car_figures
    from suspopt.report.model_prose import half_car_sections

    n = np.geomspace(0.01, 10.0, 30)
    road = so.TabulatedRoad(n, 1e-6 * (n / 0.1) ** -2.0)
    route = so.Route((so.Segment("tab", 5000.0, road, 25.0),), 8.0)
    assert not H.power_law_route(route) and H.power_law_route(so.reference_route())
    notes = []
    r = H.seat_plan_step(own, route, body_plan=None, notes=notes)
    assert r == {"seat_plan": None, "plan_table": None, "plan_at_seat": None}
    assert len(notes) == 1 and "power-law road" in notes[0]
    tf = H.transfer_step(own, 80 / 3.6, twin=H.symmetric_twin(CAR))
    hs = H.HalfCarStudy(half_car=own, seat_source="study", speed=80 / 3.6, flat_ride=flat,
                        **tf, **r)
    assert tuple(H.half_car_tables(hs)) == ("half_car_notches", "half_car_flat_ride",
                                            "half_car_flat_ride_grid")
    assert tuple(half_car_figures(hs)) == ("half_car_transfer", "half_car_flat_ride")
    files = {"half_car_transfer": "t.png", "half_car_flat_ride": "f.png"}
    secs = half_car_sections(SimpleNamespace(half_car=hs, band=(0.1, 50.0)), files)
    assert secs[1]["text"].startswith("Not solved on this route") and "figure" not in secs[1]
    assert secs[0]["figure"] == "t.png" and "symmetric twin" in secs[0]["text"]
    summary = H.half_car_summary(hs)
    assert summary["seat_plan"] is None and summary["plans_at_seat"] is None
    json.dumps(summary, allow_nan=False)  # plain JSON
