"""The sweep's house-in-order items and hostile input (issue 9; issue 12, items 10, 12, 16, 19).

Blocks and plans, units, speed_kmh, the finite minimum, memory and chunk caps, and the
sweep agreeing with rms on designs the plain rule cannot integrate.
"""

import dataclasses
import json
import pickle
import subprocess
import sys
import warnings

import numpy as np
import pandas as pd
import pytest
from hypothesis import given
from hypothesis import strategies as st

import suspopt as so
from suspopt.errors import ResourceLimitError, SuspoptError

ROAD = so.PowerLawRoad(10e-6, 2.5)
KW = dict(road={"rough": ROAD, "B": so.iso8608_road("B")}, speed=np.array([10.0, 25.0]),
          weighting="Wk", progress=False)


def test_sweep_is_the_function_and_grid_sweep_the_module():
    import suspopt.sweeps.grid as module

    assert callable(so.sweep) and so.sweep is module.sweep
    assert type(module).__name__ == "module" and not callable(module)


def test_plan_blocks_pickle_and_equal_the_sweep(front):
    plan = so.sweep_plan(front, chunk_size=8, spring_stiffness=[2e4, 3e4, 4e4],
                         damping=np.linspace(1e3, 9e3, 7), **{k: v for k, v in KW.items()
                                                              if k != "progress"})
    assert plan.n_blocks == 3 and plan.block_designs == 8
    for f in dataclasses.fields(plan):  # only numpy arrays, roads, the rule, plain values
        v = getattr(plan, f.name)
        assert not any(type(x).__module__.startswith("jax") for x in np.ravel(
            np.asarray(v, dtype=object)) if not isinstance(x, np.ndarray)), f.name
    plan.block(0)  # compiles and caches device arrays in this process ...
    clone = pickle.loads(pickle.dumps(plan))  # ... which are not pickled
    assert "_device" not in clone.__dict__
    whole = so.sweep(front, chunk_size=8, spring_stiffness=[2e4, 3e4, 4e4],
                     damping=np.linspace(1e3, 9e3, 7), **KW)
    parts = pd.concat([clone.block(i) for i in range(clone.n_blocks)])
    pd.testing.assert_frame_equal(parts, whole, check_exact=True)
    with pytest.raises(SuspoptError, match="block index"):
        plan.block(3)


def test_units_in_attrs_and_speed_kmh_column(front, tmp_path):
    df = so.sweep(front, damping=[1e3, 2e3], speed_kmh=KW["speed"] * 3.6,
                  **{**KW, "speed": KW["speed"]})
    assert list(df.columns[:4]) == ["damping", "road", "speed", "speed_kmh"]
    np.testing.assert_array_equal(df["speed_kmh"].to_numpy()[:2], [36.0, 90.0])
    assert df.attrs["units"] == {"damping": "Ns/m", "road": "-", "speed": "m/s",
                                 "speed_kmh": "km/h", "sprung_accel_rms": "m/s^2",
                                 "tyre_force_rms": "N", "travel_rms": "m",
                                 "sprung_accel_wk_rms": "m/s^2"}
    with pytest.raises(SuspoptError, match="speed_kmh"):
        so.sweep(front, speed_kmh=[1.0, 2.0], **KW)
    import pyarrow.parquet as pq

    so.sweep(front, damping=[1e3, 2e3], out=tmp_path / "a.parquet", **KW)
    meta = pq.read_schema(tmp_path / "a.parquet").metadata
    assert json.loads(meta[b"units"])["tyre_force_rms"] == "N"


def test_cli_writes_speed_kmh_and_refuses_absurd_speeds(tmp_path):
    out = tmp_path / "s.csv"
    p = subprocess.run([sys.executable, "-m", "suspopt.cli", "sweep", "--damping", "1000,2000",
                        "--speed-kmh", "60,80", "--out", str(out), "--json"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert list(pd.read_csv(out, skiprows=1)["speed_kmh"]) == [60.0, 80.0, 60.0, 80.0]
    from suspopt.cli import main

    for bad in ("1e300", "721"):  # issue 12, item 12: wrote inf with exit 0
        assert main(["sweep", "--speed-kmh", bad, "--out", str(tmp_path / "x.csv")]) == 2
    assert not (tmp_path / "x.csv").exists()


class _HalfNanRoad:
    """A user's road whose spectrum is NaN above 20 m/s (not a pytree: evaluated eagerly)."""

    is_power_law = False

    def psd(self, omega, speed):
        return np.where(speed > 20.0, np.nan, 1e-6 / np.asarray(omega) ** 2)


def test_summary_reports_the_finite_minimum_and_where(front, tmp_path):
    """Issue 12, item 12: one NaN row hid the minimum ("inf at", null in JSON)."""
    s = so.sweep(front, road=_HalfNanRoad(), speed=[25.0, 10.0], output="travel",
                 damping=[1e3, 2e3, 3e3], out=tmp_path / "m.csv", progress=False)
    best = s.minimum["travel_rms"]
    frame = pd.read_csv(tmp_path / "m.csv", skiprows=1)
    finite = frame[np.isfinite(frame["travel_rms"])]
    k = finite["travel_rms"].idxmin()
    assert best["value"] == finite["travel_rms"][k] and best["speed"] == 10.0
    assert best["damping"] == finite["damping"][k]
    assert json.loads(json.dumps(s.to_dict()))["minimum"]["travel_rms"]["value"] is not None


def test_undamped_rows_are_infinite_light_ones_equal_rms(front):
    """Issue 12, item 10: the undamped corner gave a finite rms depending on the rule."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        df = so.sweep(front, road=ROAD, speed=20.0, damping=[0.0, 5.0, 1500.0], progress=False)
        ref = so.rms(front.replace(damping=np.array([0.0, 5.0, 1500.0])), ROAD, 20.0,
                     ("sprung_accel", "tyre_force", "travel"))
    assert np.all(np.isinf(df.iloc[0, 2:]))
    for k, v in ref.items():
        np.testing.assert_allclose(df[f"{k}_rms"].to_numpy()[1:], v[1:], rtol=1e-12)


def test_soft_spring_sweep_is_refused(front):
    """Issue 12, item 16: travel underestimated ~2x without a word."""
    with pytest.raises(SuspoptError, match="outside the band"):
        so.sweep(front, road=ROAD, speed=20.0, spring_stiffness=[100.0, 3e4], progress=False)


def test_in_memory_table_over_the_budget_is_refused(front):
    """Issue 12, item 19: 1e8 rows without out= allocated 4.5 GB."""
    try:
        so.budget.set_memory_budget("64M")
        with pytest.raises(ResourceLimitError, match="out="):
            so.sweep(front, road=ROAD, speed=np.linspace(5, 30, 100),
                     spring_stiffness=np.linspace(2e4, 6e4, 100),
                     damping=np.linspace(1e3, 9e3, 100), progress=False)
    finally:
        so.budget.set_memory_budget(None)


def test_huge_chunk_size_is_capped(front):
    with pytest.raises(SuspoptError, match="chunk_size.*smaller"):
        so.sweep(front, road=ROAD, speed=20.0, chunk_size=10**9,
                 spring_stiffness=np.linspace(2e4, 6e4, 2000),
                 damping=np.linspace(1e3, 9e3, 1000), progress=False)


@given(axis=st.sampled_from(["damping", "spring_stiffness", "sprung_mass", "tyre_damping"]),
       values=st.lists(st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                                 st.floats(1e-300, 1e-3), st.floats(1e50, 1e300)),
                       min_size=0, max_size=3),
       speed=st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.just(1e-300)))
def test_fuzz_sweep_finite_or_suspopt_error(front, axis, values, speed):
    """Odd axis values and speeds: every row finite (inf only for an undamped corner) or a
    SuspoptError; never a bare exception or a NaN."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            df = so.sweep(front, road=ROAD, speed=speed, output="travel", progress=False,
                          **{axis: values})
    except SuspoptError:
        return
    v = df["travel_rms"].to_numpy()
    assert not np.any(np.isnan(v)) and np.all(v >= 0)
    undamped = np.array([_undamped(front.replace(**{axis: x})) for x in df[axis].to_numpy()])
    assert np.all(np.isfinite(v) | undamped)


def _undamped(qc) -> bool:
    """The package's documented rule: a mode with damping ratio below UNDAMPED_RATIO is
    undamped (its mean square is inf, with a warning)."""
    from suspopt.spectra.kernel import UNDAMPED_RATIO

    return min(m["damping_ratio"] for m in so.modes(qc).values()) < UNDAMPED_RATIO


def test_whole_axis_sweep_refuses_divergent_outputs(front):
    whole = so.FrequencyGrid.default(0.0, float("inf"))
    with pytest.raises(SuspoptError, match="sprung_disp.*diverges"):
        so.sweep(front, road=ROAD, speed=20.0, output=("travel", "sprung_disp"), grid=whole,
                 damping=[1e3, 2e3], progress=False)
    with pytest.raises(SuspoptError, match="tyre_force.*diverges"):  # d_t > 0 at a corner
        so.sweep(front, road=so.PowerLawRoad(1e-5, 2.0), speed=20.0, output="tyre_force",
                 grid=whole, tyre_damping=[0.0, 100.0], progress=False)
    df = so.sweep(front, road=ROAD, speed=20.0, grid=whole, damping=[1e3, 2e3], progress=False)
    ref = so.rms(front.replace(damping=np.array([1e3, 2e3])), ROAD, 20.0, "travel", grid=whole)
    np.testing.assert_allclose(df["travel_rms"], ref, rtol=1e-12)
