"""The sweep engine: shapes, columns, streaming, speed scaling, compile count, validation, CLI."""

import json
import subprocess

import numpy as np
import pandas as pd
import pytest
from conftest import run_cli

import suspopt as so
from suspopt.errors import SuspoptError
from suspopt.sweeps import blocks as sweep_blocks
from suspopt.sweeps import grid as sweep_module

ROADS = {"smooth": so.PowerLawRoad(1e-6, 3.0), "rough": so.PowerLawRoad(10e-6, 2.5),
         "very_rough": so.PowerLawRoad(100e-6, 2.0)}
STIFF = np.linspace(15e3, 62e3, 5)
DAMP = np.linspace(1e3, 9e3, 7)
SPEEDS = np.array([5.0, 12.5, 30.0])


@pytest.fixture(scope="module")
def frame(front):
    return so.sweep(front, road=ROADS, speed=SPEEDS, weighting="Wk", progress=False,
                    spring_stiffness=STIFF, damping=DAMP)


def test_shape_columns_and_order(frame):
    assert frame.shape == (5 * 7 * 3 * 3, 8)
    assert list(frame.columns) == ["spring_stiffness", "damping", "road", "speed",
                                   "sprung_accel_rms", "tyre_force_rms", "travel_rms",
                                   "sprung_accel_wk_rms"]
    assert isinstance(frame["road"].dtype, pd.CategoricalDtype)
    assert list(frame["road"].cat.categories) == list(ROADS)
    # first axis slowest, then road, then speed fastest
    assert np.array_equal(frame["spring_stiffness"].to_numpy(), np.repeat(STIFF, 7 * 9))
    assert np.array_equal(frame["damping"].to_numpy(), np.tile(np.repeat(DAMP, 9), 5))
    assert list(frame["road"][:9]) == [r for r in ROADS for _ in SPEEDS]
    assert np.array_equal(frame["speed"].to_numpy(), np.tile(SPEEDS, 5 * 7 * 3))
    assert frame.drop(columns="road").notna().all().all()


def test_values_equal_rms(front, frame):
    """Each row equals so.rms on that design, road and speed (the spectral module)."""
    rows = frame.iloc[[0, 17, 100, 200, 314]]
    for _, r in rows.iterrows():
        qc = front.replace(spring_stiffness=r["spring_stiffness"], damping=r["damping"])
        ref = so.rms(qc, ROADS[r["road"]], r["speed"], ("sprung_accel", "tyre_force", "travel"))
        for k, v in ref.items():
            assert r[f"{k}_rms"] == pytest.approx(v, rel=1e-12)
        wk = so.rms(qc, ROADS[r["road"]], r["speed"], "sprung_accel", weighting="Wk")
        assert r["sprung_accel_wk_rms"] == pytest.approx(wk, rel=1e-12)


@pytest.mark.parametrize("axes", [
    dict(spring_stiffness=STIFF[::2], damping=DAMP[::3], sprung_mass=[300.0, 502.5]),
    dict(damping=DAMP[::3], tyre_damping=[0.0, 150.0]),  # c_t, d_t axes: the unfolded path
])
def test_every_output_on_both_kernel_paths(front, axes):
    outs = tuple(so.OUTPUTS)
    df = so.sweep(front, road=ROADS, speed=SPEEDS, output=outs, weighting="Wk", progress=False,
                  **axes)
    names = list(axes)
    grids = np.meshgrid(*[np.asarray(v, dtype=float) for v in axes.values()], indexing="ij")
    qc = front.replace(**{n: g.ravel()[:, None, None] for n, g in zip(names, grids, strict=True)})
    for r, road in enumerate(ROADS.values()):
        ref = so.rms(qc, road, SPEEDS[None, :], outs)
        ref["sprung_accel_wk"] = so.rms(qc, road, SPEEDS[None, :], "sprung_accel",
                                        weighting="Wk")
        sub = df[df["road"] == list(ROADS)[r]]
        for k, v in ref.items():
            got = sub[f"{k}_rms"].to_numpy().reshape(-1, SPEEDS.size)
            np.testing.assert_allclose(got, v.reshape(got.shape), rtol=1e-12, err_msg=k)


def test_single_road_and_scalar_speed_no_axes(front):
    df = so.sweep(front, road=ROADS["rough"], speed=22.22, output="tyre_force", progress=False)
    assert list(df.columns) == ["speed", "tyre_force_rms"]
    assert df.shape == (1, 2)
    assert df["tyre_force_rms"][0] == pytest.approx(
        so.rms(front, ROADS["rough"], 22.22, "tyre_force"), rel=1e-12)


def test_any_field_as_axis_and_grid(front, report_grid):
    m_u = np.array([35.0, 46.25, 60.0])
    c_t = np.array([2e5, 2.5e5])
    df = so.sweep(front, road=ROADS["rough"], speed=20.0, grid=report_grid, progress=False,
                  unsprung_mass=m_u, tyre_stiffness=c_t, output=("travel",))
    qc = front.replace(unsprung_mass=m_u[:, None], tyre_stiffness=c_t[None, :])
    ref = so.rms(qc, ROADS["rough"], 20.0, "travel", grid=report_grid)
    np.testing.assert_allclose(df["travel_rms"].to_numpy(), ref.ravel(), rtol=1e-12)


def test_speed_scaling_equals_full_evaluation(front):
    """Power-law roads use the v^(w-1) scaling; a TabulatedRoad sampled from the same
    power law is evaluated at every speed in full: the two must agree."""
    n = np.geomspace(1e-3, 1e2, 12)  # cycle/m; beyond it the end slopes extrapolate
    tab = {k: so.TabulatedRoad.sample(r, n, name=k) for k, r in ROADS.items()}
    assert not tab["rough"].is_power_law
    kw = dict(speed=SPEEDS, weighting="Wk", progress=False, spring_stiffness=STIFF[:3],
              damping=DAMP[:4])
    a = so.sweep(front, road=ROADS, **kw)
    b = so.sweep(front, road=tab, **kw)
    metrics = [c for c in a.columns if c.endswith("_rms")]
    np.testing.assert_allclose(b[metrics].to_numpy(), a[metrics].to_numpy(), rtol=1e-12)
    # and the scaled path is not trivially the same code: the full path evaluates
    # psd(omega, v) at each speed, which differs from v^(w-1) psd(omega, 1) only by rounding
    plan = so.sweep_plan(front, road=tab, speed=SPEEDS, output="sprung_accel",
                         damping=DAMP[:4])
    assert np.all(plan.scale == 1.0) and len(np.unique(plan.gather)) == 9


def test_tabulated_road_interpolation_and_roundtrip():
    road = so.TabulatedRoad([0.01, 0.1, 1.0], [1e-3, 1e-5, 1e-8])
    # log-log interpolation: halfway in ln n between 0.1 and 1 is the geometric mean
    assert float(road.displacement_psd(np.sqrt(0.1))) == pytest.approx(np.sqrt(1e-5 * 1e-8))
    # end slopes continue outside the table
    assert float(road.displacement_psd(10.0)) == pytest.approx(1e-11, rel=1e-12)
    assert float(road.displacement_psd(1e-3)) == pytest.approx(1e-1, rel=1e-12)
    # temporal PSD: Phi(omega / v) / v with Phi(Omega) = G_d(Omega / 2 pi) / (2 pi)
    v, omega = 20.0, 2 * np.pi * 2.0
    expect = float(road.displacement_psd(omega / v / (2 * np.pi))) / (2 * np.pi) / v
    assert float(road.psd(omega, v)) == pytest.approx(expect, rel=1e-14)
    back = so.TabulatedRoad.from_dict(road.to_dict())
    np.testing.assert_array_equal(back.psd_values, road.psd_values)
    with pytest.raises(SuspoptError, match="increasing"):
        so.TabulatedRoad([0.1, 0.05], [1.0, 2.0])
    with pytest.raises(SuspoptError, match="psd_values"):
        so.TabulatedRoad([0.1, 0.2], [1.0, -2.0])


@pytest.mark.parametrize("suffix", [".parquet", ".csv"])
def test_streaming_equals_in_memory(front, tmp_path, suffix):
    kw = dict(road=ROADS, speed=SPEEDS, weighting="Wk", progress=False,
              spring_stiffness=STIFF, damping=DAMP, chunk_size=8)  # 5 chunks, last padded
    mem = so.sweep(front, **kw)
    path = tmp_path / f"sweep{suffix}"
    summary = so.sweep(front, out=path, **kw)
    assert isinstance(summary, sweep_module.SweepSummary)
    assert summary.path == path and summary.rows == len(mem) and summary.chunks == 5
    assert list(summary.columns) == list(mem.columns)
    assert not list(tmp_path.glob(".*part"))  # no temporary file left
    if suffix == ".parquet":
        disk = pd.read_parquet(path)
    else:
        disk = pd.read_csv(path, dtype={c: float for c in mem.columns if c != "road"})
        disk["road"] = pd.Categorical(disk["road"], categories=list(ROADS))
    pd.testing.assert_frame_equal(disk, mem, check_exact=True)
    k = int(np.argmin(mem["tyre_force_rms"].to_numpy()))
    best = summary.minimum["tyre_force_rms"]
    assert best["value"] == mem["tyre_force_rms"][k]
    assert best["damping"] == mem["damping"][k] and best["road"] == mem["road"][k]


def test_failed_stream_leaves_no_file(front, tmp_path, monkeypatch):
    path = tmp_path / "x.parquet"

    def boom(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(sweep_blocks.SweepPlan, "block_columns", boom)
    with pytest.raises(KeyboardInterrupt):
        so.sweep(front, road=ROADS["rough"], speed=10.0, damping=DAMP, out=path, progress=False)
    assert list(tmp_path.iterdir()) == []


def test_compiles_once_per_shape(front):
    """Many chunks, one trace; a second sweep of the same shape with other values, none."""
    kw = dict(road=ROADS, speed=SPEEDS, progress=False, chunk_size=4)
    before = sweep_blocks.TRACE_COUNT
    so.sweep(front, spring_stiffness=STIFF, damping=DAMP, **kw)  # 9 chunks
    assert sweep_blocks.TRACE_COUNT - before == 1
    so.sweep(front, spring_stiffness=STIFF * 1.1, damping=DAMP + 50.0, **kw)
    assert sweep_blocks.TRACE_COUNT - before == 1


def test_chunking_does_not_change_values(front):
    """Only the last bits may differ (the matrix product's block shape changes the order of
    summation); the axis columns are identical."""
    kw = dict(road=ROADS, speed=SPEEDS, progress=False, spring_stiffness=STIFF, damping=DAMP)
    a = so.sweep(front, **kw)
    b = so.sweep(front, chunk_size=3, **kw)
    pd.testing.assert_frame_equal(a, b, check_exact=False, rtol=1e-14, atol=0)
    for c in ("spring_stiffness", "damping", "road", "speed"):
        assert a[c].equals(b[c])


@pytest.mark.parametrize("kwargs, match", [
    (dict(stiffness=[1e4]), "stiffness"),
    (dict(damping=[]), "damping"),
    (dict(damping=[1e3, np.nan]), "damping"),
    (dict(spring_stiffness=[1e4, np.inf]), "spring_stiffness"),
    (dict(spring_stiffness=[-1e4]), "spring_stiffness"),
    (dict(damping=[[1e3]]), "damping"),
    (dict(speed=0.0), "speed"),
    (dict(speed=[10.0, -5.0]), "speed"),
    (dict(speed=[]), "speed"),
    (dict(speed=np.nan), "speed"),
    (dict(output=("sprung_accel", "comfort")), "output"),
    (dict(output=("travel", "travel")), "output"),
    (dict(weighting="Wz"), "weighting"),
    (dict(road={}), "road"),
    (dict(road="rough"), "road"),
    (dict(out="x.txt"), "out"),
    (dict(chunk_size=0), "chunk_size"),
])
def test_bad_input_names_the_argument(front, kwargs, match):
    kw = dict(road=ROADS["rough"], speed=10.0, progress=False)
    kw.update(kwargs)
    with pytest.raises(SuspoptError, match=match):
        so.sweep(front, **kw)


def test_batched_qc_rejected(front):
    with pytest.raises(SuspoptError, match="one design"):
        so.sweep(front.replace(damping=DAMP), road=ROADS["rough"], speed=10.0)


# ------------------------------------------------------------------------------ CLI
def _cli(*args):
    return run_cli(*args)  # in process, fd-level capture (test_sweep_hostile runs a process)


def _cli_inprocess(capsys, *args):
    from suspopt.cli import main

    code = main(list(args))
    captured = capsys.readouterr()
    return subprocess.CompletedProcess(args, code, captured.out, captured.err)


def test_cli_sweep_writes_file_and_json(tmp_path):
    out = tmp_path / "s.parquet"
    p = _cli("sweep", "--spring-stiffness", "15400:61600:4", "--damping", "1000:9000:5",
             "--speed-kmh", "60,80", "--road", "rough,B", "--weighting", "Wk", "--out", str(out),
             "--json")
    assert p.returncode == 0, p.stderr
    data = json.loads(p.stdout)
    assert data["rows"] == 4 * 5 * 2 * 2 and data["path"] == str(out)
    assert "sprung_accel_wk_rms" in data["columns"]
    df = pd.read_parquet(out)
    assert len(df) == 80 and set(df["road"]) == {"rough", "B"}
    np.testing.assert_allclose(sorted(set(df["speed"])), [60 / 3.6, 80 / 3.6])
    p = _cli("sweep", "--damping", "1000,2000", "--speed-kmh", "80", "--out",
             str(tmp_path / "s.csv"))
    assert p.returncode == 0, p.stderr
    assert "rows" in p.stdout and len(pd.read_csv(tmp_path / "s.csv")) == 2


@pytest.mark.parametrize("args, subprocess_", [
    (["--damping", "1000:9000"], True),             # bad range syntax
    (["--damping", "1000,-5"], False),              # non-physical value
    (["--speed-kmh", "0"], True),                   # non-positive speed
    (["--road", "cobbles"], False),                 # unknown road
    (["--output", "comfort"], False),               # unknown output
    (["--out", "x.txt"], False),                    # unknown file type
    (["--weighting", "Wz"], False),                 # unknown weighting
])
def test_cli_sweep_bad_input(tmp_path, capsys, args, subprocess_):
    """Exit 2 and one line; two through a real process, the rest through main() (the same
    code path, without paying JAX's import per case)."""
    base = {"--damping": "1000,2000", "--speed-kmh": "80", "--out": str(tmp_path / "a.csv")}
    argv = ["sweep"]
    for k, v in base.items():
        if k not in args:
            argv += [k, v]
    p = _cli(*argv, *args) if subprocess_ else _cli_inprocess(capsys, *argv, *args)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("suspopt: error:")
    assert not any(tmp_path.iterdir())
