"""Benchmark: 10 M rows streamed to Parquet with bounded memory.

1000 stiffness (15-62 kN/m) x 1000 damping (1-9 kNs/m) x 10 speeds (5-30 m/s)
on one road (the Task 2 road, severity 10e-6, waviness 2.5), four metrics
(sprung-mass acceleration rms, its Wk-weighted rms, tyre force rms, travel
rms), written by ``so.sweep(..., out="file.parquet")`` in a fresh subprocess
that does only this: its peak RSS (VmHWM) is the memory figure, its wall time
the time.  The row count is then verified from the Parquet metadata, and a few
rows are checked against ``so.rms`` of the same designs.

Target: peak RSS <= 1.2 GB.
Run ``python benchmarks/stream.py`` (``--quick``: 40 x 40 x 10 rows, small chunks).
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

import baselines as B  # noqa: E402
from _results import write_section  # noqa: E402

NAME = "stream"
MEMORY_TARGET = 1.2e9
OUTPUTS = ("sprung_accel", "tyre_force", "travel")
METRICS = ("sprung_accel_rms", "sprung_accel_wk_rms", "tyre_force_rms", "travel_rms")


def axes(quick):
    n = 40 if quick else 1000
    return np.linspace(15e3, 62e3, n), np.linspace(1e3, 9e3, n), np.linspace(5.0, 30.0, 10)


def child_code(quick, path, chunk_size):
    return f"""
import json, time, sys
sys.path.insert(0, {str(Path(__file__).parent)!r})
from stream import axes, OUTPUTS
t0 = time.perf_counter()
import suspopt as so
stiffness, damping, speeds = axes({quick!r})
qc = so.reference_car().corner("front")
road = so.PowerLawRoad(severity={B.TASK2_SEVERITY!r}, waviness={B.TASK2_WAVINESS!r})
t1 = time.perf_counter()
summary = so.sweep(qc, road=road, speed=speeds, output=OUTPUTS, weighting="Wk",
                   out={str(path)!r}, progress=False, chunk_size={chunk_size!r},
                   spring_stiffness=stiffness, damping=damping)
t2 = time.perf_counter()
print(json.dumps(dict(setup=t1 - t0, sweep=t2 - t1, rows=summary.rows, chunks=summary.chunks,
                      columns=list(summary.columns))))
"""


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="tiny sizes, a few seconds (a check)")
    ap.add_argument("--no-write", action="store_true", help="do not write RESULTS.md")
    args = ap.parse_args(argv)

    import pyarrow.parquet as pq

    import suspopt as so

    stiffness, damping, speeds = axes(args.quick)
    rows = stiffness.size * damping.size * speeds.size
    if not B.have_sweep():
        print("so.sweep is not available in this checkout: nothing to stream")
        return 2
    print(f"stream: {stiffness.size} x {damping.size} x {speeds.size} = {rows:,} rows to "
          "Parquet", flush=True)
    tmp = Path(tempfile.mkdtemp(prefix="suspopt-stream-"))
    try:
        path = tmp / "sweep.parquet"
        out, peak = B.run_python(child_code(args.quick, path, 100 if args.quick else None))
        child = json.loads(out.strip().splitlines()[-1])
        meta = pq.read_metadata(path)
        size = path.stat().st_size
        leftovers = sorted(p.name for p in tmp.iterdir() if p != path)
        # spot check: a few rows of the first and last row groups against so.rms
        pf = pq.ParquetFile(path)
        names = pf.schema_arrow.names
        sample = []
        for g in sorted({0, pf.num_row_groups - 1}):
            t = pf.read_row_group(g).to_pandas()
            sample.append(t.iloc[np.linspace(0, len(t) - 1, 5).round().astype(int)])
        import pandas as pd

        sample = pd.concat(sample)
        qc = so.reference_car().corner("front").replace(
            spring_stiffness=sample["spring_stiffness"].to_numpy(),
            damping=sample["damping"].to_numpy())
        road = so.PowerLawRoad(severity=B.TASK2_SEVERITY, waviness=B.TASK2_WAVINESS)
        v = sample["speed"].to_numpy()
        r = so.rms(qc, road, v, OUTPUTS)
        r["sprung_accel_wk"] = so.rms(qc, road, v, "sprung_accel", weighting="Wk")
        err = max(B.max_rel(sample[m].to_numpy(), r[m.removesuffix("_rms")]) for m in METRICS)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    ok_rows = meta.num_rows == rows == child["rows"]
    ok_mem = peak <= MEMORY_TARGET
    ok_val = err <= 1e-12
    lines = []
    if args.quick:
        lines.append("**QUICK CHECK (`--quick`): reduced sizes, not a benchmark.**\n")
    lines += [
        f"{stiffness.size} stiffness x {damping.size} damping x {speeds.size} speeds = "
        f"{rows:,} rows, one road (severity {B.TASK2_SEVERITY:g}, waviness "
        f"{B.TASK2_WAVINESS:g}), metrics {', '.join(METRICS)}, streamed by "
        "`so.sweep(..., out=\"....parquet\")` in a fresh subprocess (default grid and chunk "
        "size" + (", chunk_size=100 in --quick" if args.quick else "") + ").",
        "",
        "| | value |",
        "| --- | ---: |",
        f"| wall time of the sweep call (compilation included) | {B.fmt_s(child['sweep'])} |",
        f"| rows per second | {rows / child['sweep']:,.0f} |",
        f"| process set-up (imports, car) | {B.fmt_s(child['setup'])} |",
        f"| chunks | {child['chunks']} |",
        f"| Parquet file | {size / 2**20:.0f} MiB, {meta.num_row_groups} row groups, "
        f"{meta.num_rows:,} rows (metadata) |",
        f"| columns | {', '.join(names)} |",
        f"| spot check of {len(sample)} rows against `so.rms` | max rel. diff. {err:.1e} |",
        f"| files left beside the output | {', '.join(leftovers) or 'none'} |",
        f"| peak RSS of the process | {peak / 2**20:.0f} MiB |",
        "",
        "| target | measured | verdict |",
        "| --- | ---: | --- |",
        f"| peak memory <= 1.2 GB | {peak / 1e9:.2f} GB | {B.verdict(ok_mem)} |",
        f"| Parquet metadata rows = {rows:,} | {meta.num_rows:,} | {B.verdict(ok_rows)} |",
        f"| rows equal so.rms (<= 1e-12) | {err:.1e} | {B.verdict(ok_val)} |",
    ]
    body = "\n".join(lines)
    print(body)
    if not args.no_write:
        write_section(NAME, "Streaming 10 M rows to Parquet", body)
    return 0 if ok_rows and ok_val else 1


if __name__ == "__main__":
    sys.exit(main())
