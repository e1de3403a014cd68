"""The planner's text output and the parsers' conventions (issue 19, section 5).

No abbreviated option is read as another (``--speed 80`` is not ``--speed-kmh 80``); every
``--help`` ends with an example; "binding" names an exposure limit only when it binds,
else "speed limits bind"; an eVDV above the EU limit value 21 m/s^1.75 is flagged; a
co-design says what its certificate covers and flags a design at the edge of its box.
"""

import types

import pytest

from suspopt import cli
from suspopt.cli import main
from suspopt.cli.commands.codesign import design_line, edge_text
from suspopt.cli.commands.trips import binding_text


@pytest.mark.parametrize("argv", [["damping", "--speed", "80"], ["trips", "--exposure", "1"],
                                  ["sweep", "--damp", "1000", "--out", "x.csv"],
                                  ["report", "--ou", "R"]])
def test_abbreviations_are_refused(argv, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "unrecognized arguments" in err and argv[1] in err
    assert not (tmp_path / "R").exists() and not (tmp_path / "x.csv").exists()


@pytest.mark.parametrize("command", cli.COMMANDS)
def test_every_help_has_an_example(command, capsys):
    with pytest.raises(SystemExit) as exc:
        main([command, "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    example = out.split("example:\n", 1)[1]
    assert example.lstrip().startswith(f"suspopt {command}")


def _plan(exposure, vdv, limits, **extra):
    return {"exposure_a8": exposure, "vdv_estimate": vdv, "limits": limits, **extra}


def test_binding_wording():
    a8 = {"exposure_limit": 1.15, "vdv_limit": None}
    assert binding_text(_plan(0.9, 15.0, a8)) == (
        "binding: speed limits bind (the daily exposure limits have a margin)")
    assert binding_text(_plan(1.15, 30.0, a8)) == "binding: the A(8) limit"
    both = {"exposure_limit": 1.15, "vdv_limit": 21.0}
    assert binding_text(_plan(1.0, 21.0, both)) == "binding: the eVDV limit"
    axes = {"z": 1.0, "x": 1.15}   # a plan's exposure axes (the binding axis from them)
    assert binding_text(_plan(1.15, 21.0, both, model="half-car", binding_axis="x",
                              exposure_axes=axes)) == (
        "binding: the A(8) and eVDV limits; binding axis x")
    assert binding_text(_plan(1.15, 9.0, a8, model="FullCar", binding_axis="y",
                              exposure_axes={"z": 0.9, "x": 0.3, "y": 1.15})) == (
        "binding: the A(8) limit; binding axis y")
    # a half car whose A(8) has a margin: no axis binds
    assert "axis" not in binding_text(_plan(0.4, 9.0, a8, model="half-car", binding_axis="z",
                                            exposure_axes={"z": 0.4, "x": 0.1}))
    assert binding_text(_plan(1.15, 30.0, None)) is None  # an evaluated plan
    # a per-segment limit that holds some segments is named, not "speed limits bind"
    rms = {"smooth": 0.39, "rough": 1.15, "very_rough": 1.1499999999}
    seg = {"exposure_limit": 1.15, "vdv_limit": None, "segment_rms_limit": 1.15}
    assert binding_text(_plan(0.99, 19.3, seg, segment_weighted_rms=rms)) == (
        "binding: the per-segment limits (segment_rms_limit on rough, very_rough; the other "
        "segments at their speed limits); the daily exposure limits have a margin")
    assert binding_text(_plan(1.15, 30.0, seg, segment_weighted_rms=rms)) == (
        "binding: the A(8) limit; segment_rms_limit on rough, very_rough")


def test_trips_text_speed_limits_bind_and_evdv_flagged(capsys):
    """Under a generous A(8) limit every segment runs at its speed limit: the text says
    speed limits bind, names no binding limit, and flags the day's eVDV (43.8 > 21)."""
    assert main(["trips", "--exposure-limit", "5"]) == 0
    out = capsys.readouterr().out
    assert "binding: speed limits bind" in out and "binding axis" not in out
    assert "ABOVE the EU limit value 21" in out
    assert main(["trips"]) == 0  # the A(8) limit value binds
    out = capsys.readouterr().out
    assert "binding: the A(8) limit" in out and "speed limits bind" not in out


def test_codesign_says_what_it_covers_and_flags_the_box_edge():
    res = types.SimpleNamespace(
        success=True, message="",
        design={"spring_stiffness": 15400.0, "damping": 1702.0},
        certificate={"covers": "the speed plan of the returned design is certified optimal "
                               "for it (certificate inner); the design is the best of a 21x21 "
                               "scan: a local optimum, not proven global",
                     "at_bounds": ["spring_stiffness"]})
    box = {"spring_stiffness": (15400.0, 61600.0), "damping": (1000.0, 9000.0)}
    text = design_line(res, box)
    assert "the inner speed plan (of the returned design): certified optimal for it" in text
    assert "the design: the best of a 21x21 scan: a local optimum, not proven global" in text
    assert "AT THE EDGE of its box: spring_stiffness = 15400 (lower bound)" in text
    res.certificate["at_bounds"] = []
    assert edge_text(res, box) is None and "EDGE" not in design_line(res, box)
