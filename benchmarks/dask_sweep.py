"""Benchmark: a 30 M-row sweep on dask.distributed workers vs the single-process stream.

1000 stiffness (15-62 kN/m) x 1000 damping (1-9 kNs/m) x 10 speeds (5-30 m/s)
x the 3 reference roads = 30 M rows, three metrics (sprung-mass acceleration,
tyre force, travel rms), each run in a fresh subprocess that does only this:

* local: ``so.sweep(..., out="grid.parquet")``, one process (XLA uses both cores);
* 1 worker and 2 workers: ``so.sweep(..., scheduler=client, out=DIR)`` on a
  LocalCluster started by :func:`suspopt.distributed.connect` ("local:N": spawned
  workers, each pinned to its share of the cores with its XLA threads sized to it),
  writing one Parquet file per block.

Reported: wall time of the sweep (cluster start-up separate), rows/s, peak RSS
of the single process and of each worker (VmHWM read in the worker), the
dataset's size on disk, and the overhead per block (a sweep of many tiny blocks
on one worker against the same sweep in one process).  Every dataset's row
count is checked, and rows are spot-checked against ``so.rms``.

Target: 2 local workers take <= 1.5 x the single-process streamed sweep, worker
peak <= 1.5 GB.  Then the scale-out estimate (cores x hours and storage for
1e10 rows) from the measured per-core rate.

Run ``python benchmarks/dask_sweep.py`` (``--quick``: 100 x 100 x 10 x 3 rows).
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from _results import write_section  # noqa: E402

NAME = "dask_sweep"
RATIO_TARGET = 1.5
MEMORY_TARGET = 1.5e9


CHILD = """
import json, os, sys, time
sys.path.insert(0, {here!r})
from _dask_sweep_child import run
print(json.dumps(run({mode!r}, {quick!r}, {path!r}, {chunk!r})))
"""


def child(mode, quick, path, chunk=None):
    here = str(Path(__file__).parent)
    code = CHILD.format(here=here, mode=mode, quick=quick, path=str(path), chunk=chunk)
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=3600)
    if res.returncode != 0:
        raise RuntimeError(f"{mode} failed:\n{res.stderr[-4000:]}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def size_of(path: Path) -> int:
    if path.is_file():
        return path.stat().st_size
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file())


def check_rows(path: Path, n_rows: int, quick: bool) -> None:
    """Row count from the Parquet metadata, and a few rows against so.rms."""
    import pyarrow.dataset as ds

    import suspopt as so

    data = ds.dataset(path, format="parquet")
    assert data.count_rows() == n_rows, (data.count_rows(), n_rows)
    table = data.head(5000).to_pandas()
    qc = so.reference_car().corner("front")
    roads = {s.name: s.road for s in so.reference_route().segments}
    for row in table.sample(5, random_state=1).itertuples():
        r = so.rms(qc.replace(spring_stiffness=row.spring_stiffness, damping=row.damping),
                   roads[str(row.road)], row.speed, output="tyre_force")
        assert abs(float(r) / row.tyre_force_rms - 1) < 1e-12


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--no-write", action="store_true")
    args = ap.parse_args(argv)
    tmp = Path(tempfile.mkdtemp(prefix="suspopt-dist-"))
    try:
        runs = {}
        for mode in ("local", "workers:1", "workers:2"):
            target = tmp / (f"{mode.replace(':', '')}" + (".parquet" if mode == "local" else ""))
            runs[mode] = child(mode, args.quick, target)
            runs[mode]["bytes"] = size_of(target)
            check_rows(target, runs[mode]["rows"], args.quick)
            shutil.rmtree(target, ignore_errors=True) if target.is_dir() else target.unlink()
        tiny = {"local": child("local", True, tmp / "tiny.parquet", chunk=64),
                "workers:1": child("workers:1", True, tmp / "tiny", chunk=64)}
        body = report(runs, tiny, args.quick)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(body)
    if not args.no_write:
        title = "dask.distributed: 30 M-row sweep on local workers vs one process"
        write_section(NAME, title + (" (QUICK CHECK)" if args.quick else ""), body)
    return 0


def report(runs, tiny, quick) -> str:
    local, one, two = runs["local"], runs["workers:1"], runs["workers:2"]
    rows = local["rows"]
    ratio = two["sweep"] / local["sweep"]
    worker_peak = max(two["worker_peak"] + one["worker_peak"])
    n_tiny = tiny["workers:1"]["chunks"]
    overhead = (tiny["workers:1"]["sweep"] - tiny["local"]["sweep"]) / n_tiny
    lines = [f"{rows / 1e6:.1f} M rows ({local['chunks']} blocks locally, {two['chunks']} on "
             "the workers), 3 metrics, Parquet; each run in a fresh process.", "",
             "| run | sweep [s] | rows/s | start-up [s] | peak RSS [GB] | on disk [MB] |",
             "| --- | --- | --- | --- | --- | --- |"]
    for name, r in (("one process, streamed", local), ("1 worker", one), ("2 workers", two)):
        peak = r.get("peak") or max(r["worker_peak"])
        lines.append(f"| {name} | {r['sweep']:.2f} | {rows / r['sweep']:.3g} | "
                     f"{r['setup']:.2f} | {peak / 1e9:.2f} | {r['bytes'] / 1e6:.0f} |")
    ok_t = ratio <= RATIO_TARGET
    ok_m = worker_peak <= MEMORY_TARGET
    per_core = rows / two["sweep"] / two["cores"]
    bytes_per_row = two["bytes"] / rows
    lines += ["", f"* 2 workers / one process: **{ratio:.2f}x** (target <= {RATIO_TARGET}x): "
              f"{'PASS' if ok_t else 'FAIL'}",
              f"* worker peak RSS: **{worker_peak / 1e9:.2f} GB** (target <= "
              f"{MEMORY_TARGET / 1e9:.1f} GB): {'PASS' if ok_m else 'FAIL'}",
              f"* overhead per block (scheduling, transfer, one file per block): "
              f"{overhead * 1e3:.1f} ms ({n_tiny} blocks of 64 designs on 1 worker vs one "
              "process)",
              f"* per-core rate on the workers: {per_core:.3g} rows/s/core; storage "
              f"{bytes_per_row:.1f} bytes/row",
              f"* scale-out estimate for 1e10 rows: {1e10 / per_core / 3600:.3g} core-hours "
              f"(e.g. {1e10 / per_core / 64 / 60:.3g} min on 64 cores, if the file system "
              f"takes {64 * per_core * bytes_per_row / 1e9:.3g} GB/s of writes), "
              f"{1e10 * bytes_per_row / 1e12:.2f} TB of Parquet at this row width; the "
              "limits are the per-core kernel rate and the shared file system's write rate"]
    if quick:
        lines.insert(0, "QUICK CHECK: tiny sizes; the timings mean nothing.\n")
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
