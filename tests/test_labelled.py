"""Labelled sweeps (issue 19, section 1): sweep(layout="dataset"), open_sweep, pareto_filter(by=).

Oracles: the tidy DataFrame of the same sweep (every Dataset value is its row's value,
looked up by label, not by position); dominance checked pairwise by brute force; the
quarter car's exact speed scaling on a power-law road (the Pareto set of the designs
is the same at every speed) against the half car's wheelbase delay (it is not).
"""

from __future__ import annotations

import itertools

import numpy as np
import pandas as pd
import pytest

import suspopt as so
from suspopt.errors import SuspoptError
from suspopt.sweeps import labelled

xr = pytest.importorskip("xarray")

ROADS = {"smooth": so.PowerLawRoad(1e-6, 3.0), "rough": so.PowerLawRoad(10e-6, 2.5)}
SPEEDS_KMH = np.array([40.0, 80.0, 120.0])
K = np.linspace(15400.0, 61600.0, 4)
C = np.linspace(1000.0, 6000.0, 6)


@pytest.fixture(scope="module")
def qc():
    return so.reference_car().corner("front")


@pytest.fixture(scope="module")
def frame(qc):
    return so.sweep(qc, road=ROADS, speed=SPEEDS_KMH / 3.6, speed_kmh=SPEEDS_KMH,
                    weighting="Wk", spring_stiffness=K, damping=C, progress=False)


@pytest.fixture(scope="module")
def dataset(qc):
    return so.sweep(qc, road=ROADS, speed=SPEEDS_KMH / 3.6, speed_kmh=SPEEDS_KMH,
                    weighting="Wk", spring_stiffness=K, damping=C, progress=False,
                    layout="dataset")


def test_dataset_values_equal_the_frame_by_label(frame, dataset):
    assert dict(dataset.sizes) == {"spring_stiffness": 4, "damping": 6, "road": 2, "speed": 3}
    metrics = [c for c in frame.columns if c.endswith("_rms")]
    assert sorted(dataset.data_vars) == sorted(metrics)
    for row in frame.sample(25, random_state=1).itertuples(index=False):
        sel = dataset.sel(spring_stiffness=row.spring_stiffness, damping=row.damping,
                          road=row.road, speed=row.speed)
        for m in metrics:
            assert float(sel[m]) == getattr(row, m)  # bit for bit
    np.testing.assert_array_equal(dataset["speed_kmh"].values, SPEEDS_KMH)
    np.testing.assert_array_equal(dataset["speed"].values, SPEEDS_KMH / 3.6)
    assert list(dataset["road"].values) == ["smooth", "rough"]
    # the whole grid: the frame in sweep order is the C-order ravel of each variable
    for m in metrics:
        np.testing.assert_array_equal(dataset[m].values.ravel(), frame[m].to_numpy())


def test_units_and_long_names_on_every_variable_and_coordinate(frame, dataset):
    units = frame.attrs["units"]
    for name in list(dataset.data_vars) + list(dataset.coords):
        attrs = dataset[name].attrs
        assert attrs["long_name"], name
        assert attrs["suspopt_unit"] == units[name]
        assert attrs["units"] == labelled.cf_unit(units[name])
    assert dataset["damping"].attrs["units"] == "N s/m"
    assert dataset["road"].attrs["units"] == "1"
    assert dataset["speed"].attrs["units"] == "m/s"
    assert dataset["speed_kmh"].attrs["units"] == "km/h"
    assert dataset["sprung_accel_wk_rms"].attrs["long_name"] == \
        "rms sprung mass acceleration, Wk-weighted"


HC_SPEEDS = np.array([40.0, 80.0, 120.0]) / 3.6
HC_AXES = {"front_damping": np.linspace(1000, 6000, 6), "rear_damping": np.linspace(1000, 6000, 6)}


@pytest.fixture(scope="module")
def hc():
    return so.reference_car().half_car()


def _half_car_sweep(hc, **kw):
    return so.sweep(hc, road=ROADS["rough"], speed=HC_SPEEDS,
                    output=("heave_accel", "rear_tyre_force"), progress=False, **HC_AXES, **kw)


def test_half_car_sweep_as_dataset(hc):
    ds = _half_car_sweep(hc, layout="dataset")
    assert dict(ds.sizes) == {"front_damping": 6, "rear_damping": 6, "speed": 3}
    ref = so.rms(hc.replace(front_damping=3000.0, rear_damping=5000.0), ROADS["rough"],
                 HC_SPEEDS[1], "rear_tyre_force")
    got = ds["rear_tyre_force_rms"].sel(front_damping=3000.0, rear_damping=5000.0,
                                         speed=HC_SPEEDS[1])
    np.testing.assert_allclose(float(got), ref, rtol=1e-9)
    assert ds["front_damping"].attrs["units"] == "N s/m"
    assert ds["heave_accel_rms"].attrs["suspopt_unit"] == "m/s^2"


@pytest.mark.parametrize("suffix", [".parquet", ".csv", ".json"])
def test_a_streamed_sweep_opens_as_the_same_dataset(qc, dataset, tmp_path, suffix):
    path = tmp_path / f"s{suffix}"
    so.sweep(qc, road=ROADS, speed=SPEEDS_KMH / 3.6, speed_kmh=SPEEDS_KMH, weighting="Wk",
             spring_stiffness=K, damping=C, progress=False, out=path)
    opened = so.open_sweep(path)
    assert opened.identical(dataset)


def test_a_dataset_folder_opens_as_the_same_dataset(qc, dataset, tmp_path):
    """The partitioned Parquet dataset of a distributed sweep (a folder of block files,
    written here by the worker task itself)."""
    from suspopt.io.atomic import atomic_directory
    from suspopt.sweeps.distributed import write_block

    plan = so.sweep_plan(qc, ROADS, SPEEDS_KMH / 3.6, weighting="Wk", speed_kmh=SPEEDS_KMH,
                         spring_stiffness=K, damping=C)
    with atomic_directory(tmp_path / "ds", kind="sweep-dataset") as tmp:
        for i in reversed(range(plan.n_blocks)):
            write_block(i, plan, str(tmp))
    assert so.open_sweep(tmp_path / "ds").identical(dataset)


def test_a_cut_table_gets_nan_and_a_duplicate_is_refused(frame):
    part = frame[frame["damping"] != C[2]].iloc[::-1]
    ds = labelled.to_dataset(part)
    assert dict(ds.sizes)["damping"] == 5
    cut = frame.drop(index=[0])
    ds = labelled.to_dataset(cut)
    first = frame.iloc[0]
    assert np.isnan(float(ds["tyre_force_rms"].sel(
        spring_stiffness=first["spring_stiffness"], damping=first["damping"],
        road=first["road"], speed=first["speed"])))
    assert np.isfinite(ds["tyre_force_rms"].values).sum() == len(frame) - 1
    with pytest.raises(SuspoptError, match="two rows at"):
        labelled.to_dataset(pd.concat([frame, frame.iloc[:1]]))
    bare = frame.copy()
    bare.attrs = {}
    with pytest.raises(SuspoptError, match="has no unit"):
        labelled.to_dataset(bare)


def test_bad_layout_and_missing_xarray_are_one_error(qc, monkeypatch, tmp_path):
    with pytest.raises(SuspoptError, match="layout = 'grid' must be one of frame, dataset"):
        so.sweep(qc, road=ROADS["rough"], speed=20.0, damping=C, layout="grid")
    with pytest.raises(SuspoptError, match="open_sweep"):
        so.sweep(qc, road=ROADS["rough"], speed=20.0, damping=C, layout="dataset",
                 out=tmp_path / "x.parquet")
    assert not (tmp_path / "x.parquet").exists()
    import sys

    monkeypatch.setitem(sys.modules, "xarray", None)  # as if not installed
    with pytest.raises(SuspoptError, match=r'pip install "suspopt\[xarray\]"'):
        so.sweep(qc, road=ROADS["rough"], speed=20.0, damping=C, layout="dataset")


# ------------------------------------------------------------------ pareto_filter(by=)
def _brute_nondominated(f: np.ndarray) -> np.ndarray:
    n = len(f)
    keep = np.ones(n, dtype=bool)
    for i, j in itertools.product(range(n), range(n)):
        if np.all(f[j] <= f[i]) and np.any(f[j] < f[i]):
            keep[i] = False
    return keep


def test_pareto_filter_by_groups_is_the_brute_force_per_group(frame):
    got = so.pareto_filter(frame, ("sprung_accel", "tyre_force"), by=("road", "speed"))
    expected = []
    for _, g in frame.groupby(["road", "speed"], observed=True, sort=False):
        f = g[["sprung_accel_rms", "tyre_force_rms"]].to_numpy()
        expected += list(g.index[_brute_nondominated(f)])
    assert sorted(got.index) == sorted(expected)
    assert list(got.index) == sorted(got.index)  # original order kept
    whole = so.pareto_filter(frame, ("sprung_accel", "tyre_force"))
    assert len(whole) < len(got)
    with pytest.raises(SuspoptError, match="by names 'lane'"):
        so.pareto_filter(frame, ("sprung_accel", "tyre_force"), by=("road", "lane"))


def _design_sets(front, fields):
    return {v: frozenset(map(tuple, g[fields].to_numpy()))
            for v, g in front.groupby("speed")}


def test_quarter_car_pareto_set_does_not_change_with_speed(frame):
    """One wheel input on a power-law road: every mean square at v is v^(w-1) times the
    1 m/s value, so the comfort/grip set of designs is the same at every speed."""
    for objectives in (("sprung_accel", "tyre_force"), ("sprung_accel_wk", "tyre_force")):
        front = so.pareto_filter(frame, objectives, by=("road", "speed"))
        sizes = []
        for _, per_road in front.groupby("road", observed=True):
            sets = _design_sets(per_road, ["spring_stiffness", "damping"])
            assert len(sets) == 3 and len(set(sets.values())) == 1
            sizes.append(len(next(iter(sets.values()))))
        assert 1 < max(sizes) < len(K) * len(C)  # a front, not one design or all of them


def test_half_car_pareto_set_changes_with_speed(hc):
    """The rear wheel's input is the front's delayed by L/v: the set moves with speed."""
    df = _half_car_sweep(hc)
    sets = _design_sets(so.pareto_filter(df, ("heave_accel", "rear_tyre_force"), by="speed"),
                        ["front_damping", "rear_damping"])
    assert len(set(sets.values())) == 3


# ------------------------------------------------------------------ figures (drawing only)
def test_sweep_map_draws_the_metric_and_its_pareto_set(frame, dataset, tmp_path):
    from suspopt.plots.sweep_figures import compare_sweeps, sweep_map

    where = {"road": "rough", "speed": SPEEDS_KMH[1] / 3.6}
    for sweep in (frame, dataset):
        fig = sweep_map(sweep, "tyre_force_rms", "damping", "spring_stiffness", where=where)
        ax = fig.axes[0]
        rings = [ln for ln in ax.get_lines() if ln.get_marker() == "o"][0]
        part = frame[(frame["road"] == "rough") & (frame["speed"] == where["speed"])]
        front = so.pareto_filter(part, DEFAULT)
        assert sorted(zip(rings.get_xdata(), rings.get_ydata(), strict=True)) == \
            sorted(zip(front["damping"], front["spring_stiffness"], strict=True))
        assert ax.get_xlabel() == "damping [Ns/m]"
    fig.savefig(tmp_path / "map.png")
    fig = compare_sweeps({"a": frame, "b": dataset}, "tyre_force_rms", "damping",
                         "spring_stiffness", where=where)
    assert [a.get_title() for a in fig.axes[:2]] == ["a", "b"]
    with pytest.raises(SuspoptError, match="several rows per"):
        sweep_map(frame, "tyre_force_rms", "damping", "spring_stiffness")
    with pytest.raises(SuspoptError, match="no row of sweep has it"):
        sweep_map(frame, "tyre_force_rms", "damping", "spring_stiffness",
                  where={"road": "cobbles", "speed": 1.0})


DEFAULT = ("sprung_accel_rms", "tyre_force_rms")
