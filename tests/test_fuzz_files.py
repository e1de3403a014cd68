"""Fuzz tests of the two file families read from users (issue 12: "a hypothesis-driven fuzz
test per family so the class of bug stays fixed").

* Vehicle and route TOML files: random keys, values and encodings through
  ``Vehicle.from_toml`` / ``Route.from_toml`` give either the object or one
  :class:`SuspoptError` whose message names the file.
* Measured records: random CSV shapes, separators, time columns and rates through
  ``suspopt measure`` exit 0 or 2, with one line on stderr and no traceback.
"""

import contextlib
import io
import math
import string

import numpy as np
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import suspopt as so

FUZZ = settings(max_examples=25, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])

# ---------------------------------------------------------------------- TOML files

NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -1.0, 1e-30, 1e30, 1e150, 1e300, 5e-324, 46.25, 1675.0, 2.675]),
    st.integers(min_value=-(10**30), max_value=10**30),
)


def toml_value(draw_number):
    """A TOML value as text: numbers of every size, strings, booleans, arrays, tables, dates."""
    scalar = st.one_of(
        draw_number.map(_toml_number),
        st.text(max_size=8).map(_toml_string),
        st.booleans().map(lambda b: "true" if b else "false"),
        st.just("1979-05-27T07:32:00Z"),
        st.just("2024-01-01"),
    )
    return st.one_of(scalar, st.lists(scalar, max_size=4).map(lambda v: f"[{', '.join(v)}]"),
                     st.dictionaries(st.sampled_from(["a", "severity", "damping"]), scalar,
                                     max_size=2).map(
                         lambda d: "{ " + ", ".join(f"{k} = {v}" for k, v in d.items()) + " }"))


def _toml_number(x) -> str:
    if isinstance(x, int):
        return str(x)
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return repr(float(x))


def _toml_string(s: str) -> str:
    return '"' + "".join(c if c.isprintable() and c not in '"\\' else f"\\u{ord(c):04x}"
                         for c in s if ord(c) < 0xD800 or ord(c) > 0xDFFF) + '"'


KEYS = st.one_of(st.sampled_from(["total_sprung_mass", "total_unsprung_mass", "wheelbase",
                                  "cog_to_front_axle", "tyre_stiffness", "tyre_damping",
                                  "spring_stiffness", "damping", "driving_hours", "length_km",
                                  "speed_limit_kmh", "name", "road"]),
                 st.text(string.ascii_lowercase + "_", min_size=1, max_size=10))


@st.composite
def mutated_document(draw, base: str):
    """The reference file with some lines replaced, dropped, added or garbled."""
    lines = base.splitlines()
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(lines) - 1))
        kind = draw(st.sampled_from(["value", "drop", "add", "key", "garble", "table"]))
        if kind == "value" and "=" in lines[i]:
            lines[i] = lines[i].split("=")[0] + "= " + draw(toml_value(NUMBERS))
        elif kind == "drop":
            del lines[i]
            lines = lines or [""]
        elif kind == "add":
            lines.insert(i, f"{draw(KEYS)} = {draw(toml_value(NUMBERS))}")
        elif kind == "key" and "=" in lines[i]:
            lines[i] = draw(KEYS) + " =" + lines[i].split("=", 1)[1]
        elif kind == "garble":
            lines[i] = draw(st.text(max_size=12))
        else:
            lines.insert(i, draw(st.sampled_from(["[vehicle]", "[route]", "[[route.segment]]",
                                                  "[vehicle.front]", "[other]"])))
    return "\n".join(lines) + "\n"


ENCODINGS = st.sampled_from(["utf-8", "utf-8-sig", "utf-16", "latin-1", "cp1252"])


def _write(path, text, encoding):
    try:
        data = text.encode(encoding)
    except UnicodeEncodeError:
        data = text.encode("utf-8", "surrogatepass")
    path.write_bytes(data)


def _vehicle_text():
    return so.reference_car().to_toml()


def _route_text():
    return so.reference_route().to_toml()


@FUZZ
@given(doc=mutated_document(_vehicle_text()), encoding=ENCODINGS)
def test_fuzz_vehicle_files(tmp_path, doc, encoding):
    p = tmp_path / "fuzz_car.toml"
    _write(p, doc, encoding)
    try:
        car = so.Vehicle.from_toml(p)
    except so.SuspoptError as exc:
        msg = str(exc)
        assert str(p) in msg, msg
        assert "\n" not in msg and len(msg) < 600 and "np.float64" not in msg, msg
    else:
        assert isinstance(car, so.Vehicle)
        for axle in ("front", "rear"):
            car.corner(axle) if car.cog_to_front_axle > 0 else None


@FUZZ
@given(doc=mutated_document(_route_text()), encoding=ENCODINGS)
@example(doc=_route_text().replace('name = "smooth"', "name = 0.0"), encoding="utf-8")
def test_fuzz_route_files(tmp_path, doc, encoding):
    p = tmp_path / "fuzz_route.toml"
    _write(p, doc, encoding)
    try:
        route = so.Route.from_toml(p)
    except so.SuspoptError as exc:
        msg = str(exc)
        assert str(p) in msg, msg
        assert "\n" not in msg and len(msg) < 600 and "np.float64" not in msg, msg
    else:
        assert isinstance(route, so.Route)


# ---------------------------------------------------------------------- measured records

def _measure(*args):
    from suspopt.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["measure", *map(str, args)])
    return code, out.getvalue(), err.getvalue()


CELLS = st.one_of(st.floats(-50, 50), st.sampled_from(["nan", "inf", "", "abc", "1e300",
                                                       "-1e200", "0,5", " 3 "]))


@st.composite
def record(draw):
    """A CSV text of random shape (rows, columns, separator, header, time column and unit,
    a few bad cells) and the options that fit it (half of the records are good ones)."""
    fs = draw(st.sampled_from([1.0, 50.0, 199.0, 200.0, 250.0, 500.0, 1000.0, 1e4]))
    n = draw(st.one_of(st.integers(0, 300), *[st.integers(int(fs), int(fs) + 2000)] * 3))
    unit = draw(st.sampled_from(["s", "s", "ms", "ns"]))
    t0 = draw(st.sampled_from([0.0, 1.7e9, -5.0]))
    sep = draw(st.sampled_from([",", ",", ",", ";", "\t", " "]))
    cols = draw(st.one_of(*[st.just(["time", "accel"])] * 3, st.just(["accel"]),
                          st.lists(st.sampled_from(["time", "t", "accel", "a", "x", "time"]),
                                   min_size=1, max_size=3)))
    rng = np.random.default_rng(draw(st.integers(0, 2**16)))
    scale = {"s": 1.0, "ms": 1e3, "ns": 1e9}[unit]
    body = [[f"{(t0 + k / fs) * scale:.9g}" if c in ("time", "t") else f"{rng.normal():.6f}"
             for c in cols] for k in range(n)]
    for _ in range(draw(st.sampled_from([0, 0, 0, 0, 1, 2]))):  # a few bad cells or ragged rows
        if body:
            i = draw(st.integers(0, len(body) - 1))
            body[i][draw(st.integers(0, len(cols) - 1))] = str(draw(CELLS))
            if draw(st.booleans()):
                body[i].append("9")
    header = [] if n and draw(st.integers(0, 5)) == 0 else [sep.join(cols)]
    implied = ["--time-unit", unit] if unit != "s" else []
    if not any(c in ("time", "t") for c in cols):
        implied = ["--fs", f"{fs:g}"]
    return "\n".join(header + [sep.join(r) for r in body]) + "\n", implied


OPTIONS = st.lists(st.sampled_from([
    ("--json",), ("--json",), ("--hours", "4"), ("--weighting", "Wd"),
    ("--fs", "500"), ("--fs", "0"), ("--fs", "1e300"), ("--fs", "-1"), ("--column", "1"),
    ("--column", "accel"), ("--time-column", "0"), ("--time-unit", "ms"),
    ("--time-unit", "ns"), ("--hours", "25"), ("--hours", "4"), ("--scale", "1e300"),
    ("--scale", "9.81"), ("--weighting", "Wf"), ("--weighting", "Wx"), ("--no-header",)]),
    max_size=2, unique=True)


@FUZZ
@given(rec=record(), options=OPTIONS)
def test_fuzz_measured_records(tmp_path, rec, options):
    text, implied = rec
    p = tmp_path / "fuzz_record.csv"
    p.write_text(text)
    args = [a for opt in options for a in opt]
    if not any(a in args for a in ("--fs", "--time-column", "--time-unit")):
        args += implied
    code, out, err = _measure(p, *args)
    assert code in (0, 2), (code, err)
    assert "Traceback" not in err and "Warning" not in err
    if code == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("suspopt: error:"), err
        assert "np.float64" not in lines[0] and len(lines[0]) < 800
    else:
        assert err == "" and out
        assert "nan" not in out.replace("\"nan\"", "") or "--json" in args
