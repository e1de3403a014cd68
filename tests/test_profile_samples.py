"""Profiles from the formats' published sample files (issue 19, section 3).

Oracles: the OpenCRG binary layout decoded here by hand from the specification (header
lines up to the ``$$$$`` line, then big-endian float32 records of the ``D:`` channels:
the heading phi and the long sections, v from right to left), independent of pyopencrg;
the measured sample's own statistics as read from the full file (tests/data/SOURCES.md).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import suspopt as so
from suspopt.io.profiles import read_crg

DATA = Path(__file__).parent / "data"
CROP = DATA / "belgian_block_crop.crg"


def _decode_krbi(path):
    """(u, v, z (nu, nv)) of a straight KRBI file, by the specification's layout."""
    raw = path.read_bytes()
    end = raw.index(b"\n", raw.index(b"$$$$")) + 1
    head = raw[:end].decode("latin-1")
    keys = dict(line.split("=", 1) for line in head.splitlines()
                if "=" in line and not line.startswith(("%", "*")))
    num = {k.strip().lower(): float(v.split("!")[0]) for k, v in keys.items()
           if k.strip().lower().startswith(("reference_line_", "long_section_v"))}
    channels = [line for line in head.splitlines() if line.startswith("D:")]
    data = np.frombuffer(raw[end:], dtype=">f4")
    nu = round((num["reference_line_end_u"] - num["reference_line_start_u"])
               / num["reference_line_increment"]) + 1
    rows = data[: (data.size // len(channels)) * len(channels)].reshape(-1, len(channels))
    sections = [i for i, c in enumerate(channels) if c.startswith("D:long section")]
    u = num["reference_line_start_u"] + num["reference_line_increment"] * np.arange(nu)
    v = np.linspace(num["long_section_v_right"], num["long_section_v_left"], len(sections))
    return u, v, rows[:nu, sections].astype(np.float64)


def test_measured_opencrg_sample_is_read_as_the_specification_lays_it_out():
    pytest.importorskip("pyopencrg")
    u, v, grid = _decode_krbi(CROP)
    assert grid.shape == (301, 21) and np.all(np.isfinite(grid))
    for lateral in (0.0, 0.1, -0.05):
        x, z = read_crg(CROP, lateral=(lateral,))
        j = int(np.argmin(np.abs(v - lateral)))
        np.testing.assert_allclose(x, u, rtol=0, atol=1e-9)
        np.testing.assert_allclose(z, grid[:, j], rtol=0, atol=1e-6)  # float32 heights [m]
    x, z = read_crg(CROP, lateral=(0.0,))
    # the full published file's long section at v = 0 over u = 730-733 m
    assert float(z.mean()) == pytest.approx(2.1057780731556024, abs=1e-7)
    assert float(z.std()) == pytest.approx(0.02165679324982861, abs=1e-7)
    assert float(z.max() - z.min()) == pytest.approx(0.0732, abs=5e-4)  # cobbles: 7 cm


def test_a_corrupted_binary_crg_is_one_error_not_garbage(tmp_path):
    pytest.importorskip("pyopencrg")
    raw = CROP.read_bytes()
    end = raw.index(b"\n", raw.index(b"$$$$")) + 1
    cut = raw[:end + 400] + raw[end + 403:]  # 3 bytes lost, as a line-ending conversion does
    bad = tmp_path / "cut.crg"
    bad.write_bytes(cut)
    with pytest.raises(so.SuspoptError, match=r"cut\.crg: not a readable OpenCRG file: size "
                                              "of the binary data"):
        read_crg(bad)
