"""Benchmark: a sweep on dask.distributed workers against the single-process streamed sweep.

The README's call: 1000 stiffness (15-62 kN/m) x 500 damping (1-9 kNs/m) x 20
speeds (5-30 m/s) x the 3 reference roads = 30 M rows, 62 blocks (``--quick``: 98
damping values, 5.9 M rows in 12 blocks, the last 96 % full: as evenly shared by 2
workers as the 30 M run's 61 full blocks and one small one), three metrics, written as Parquet
(one file locally, one file per block on the workers).  Compared in one process, interleaved
(each repetition runs every configuration once, the order rotated; medians):

* **local**: ``so.sweep(..., out="grid.parquet")`` in the driver process (XLA on all cores);
* **user-made cluster**: ``LocalCluster(n_workers=2, threads_per_worker=1)`` made by
  the user, passed as ``scheduler=client``: suspopt's worker plugin sizes each
  worker's XLA pool to its dask threads before JAX starts there;
* **local:2 client**: the workers of ``suspopt.sweeps.distributed.connect("local:2")``
  (spawned, pinned, sized), reused across calls;
* **unprepared user cluster**: a user-made cluster whose workers ran JAX before the first
  sweep, so their XLA pools (one thread per core) were fixed before suspopt could size
  them (suspopt warns), and that keeps dask's fixed malloc thresholds
  (``MALLOC_MMAP_THRESHOLD_`` set by hand, which suspopt leaves alone): the workers as
  suspopt found them before its setup prepared them, i.e. what the setup saves;
* **``scheduler="local:2"`` call**: the whole call, cluster start and stop included.

Cold: the first sweep of a fresh process (local), of a fresh cluster (JAX
imported and the kernel compiled in its workers), and the ``local:2`` call.
Warm: the medians of the repetitions.  Then the same repetitions with
``--load`` CPU-bound processes (default: one per core) running beside them:
"under load".  Wall time and CPU time (driver + workers) are reported; the CPU
time measures the work done, whatever else the machine runs.

Targets (issue 16, section 4): any Client warm <= 1.3 x the local streamed sweep
on 2 cores; under load its slowdown no worse than the local sweep's (within
10 %: ratio under load <= 1.1 x the idle ratio, or <= 1.3).

Run ``python benchmarks/dask_sweep.py`` (about 5 minutes on an idle 2-core
machine; ``--quick`` about 2) ; it writes its section of RESULTS.md.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from _results import write_section  # noqa: E402

NAME = "dask_sweep"
RATIO_TARGET = 1.3
LOAD_TOLERANCE = 1.1
MEMORY_TARGET = 1.5e9

CHILD = """
import json, sys
sys.path.insert(0, {here!r})
import _dask_sweep_child as c
print("@@" + json.dumps(c.{fn}(*{args!r})))
"""

LABELS = {"local": "local, streamed (one process)", "user": "user-made cluster, 2 x 1 thread",
          "localN": "`local:2` client (reused)",
          "unsized": "user-made cluster, unprepared (JAX first, dask's malloc thresholds)",
          "call": '`scheduler="local:2"` call (start + sweep + stop)'}


def child(fn, *args):
    """Run ``_dask_sweep_child.fn(*args)`` in a fresh process; its JSON result."""
    code = CHILD.format(here=str(Path(__file__).parent), fn=fn, args=args)
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=3600)
    lines = [ln for ln in res.stdout.splitlines() if ln.startswith("@@")]
    if res.returncode != 0 or not lines:
        raise RuntimeError(f"{fn} failed:\n{res.stderr[-4000:]}")
    return json.loads(lines[-1][2:])


def size_of(path: Path) -> int:
    if path.is_file():
        return path.stat().st_size
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file())


def check_rows(path: Path, n_rows: int) -> None:
    """Row count from the Parquet metadata, and a few rows against so.rms."""
    import pyarrow.dataset as ds

    import suspopt as so

    data = ds.dataset(path, format="parquet")
    assert data.count_rows() == n_rows, (path, data.count_rows(), n_rows)
    table = data.head(5000).to_pandas()
    qc = so.reference_car().corner("front")
    roads = {s.name: s.road for s in so.reference_route().segments}
    for row in table.sample(5, random_state=1).itertuples():
        r = so.rms(qc.replace(spring_stiffness=row.spring_stiffness, damping=row.damping),
                   roads[str(row.road)], row.speed, output="tyre_force")
        assert abs(float(r) / row.tyre_force_rms - 1) < 1e-12


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="5.9 M rows instead of 30 M")
    ap.add_argument("--reps", type=int, default=3, help="interleaved repetitions (default 3)")
    ap.add_argument("--load", type=int, default=None,
                    help="CPU-bound processes beside the loaded repetitions (default: cores; 0: "
                         "none)")
    ap.add_argument("--no-write", action="store_true")
    args = ap.parse_args(argv)
    size = "quick" if args.quick else os.environ.get("SUSPOPT_BENCH_SIZE", "full")
    load = len(os.sched_getaffinity(0)) if args.load is None else args.load
    uptime = Path("/proc/loadavg").read_text().split()[:3]
    tmp = Path(tempfile.mkdtemp(prefix="suspopt-dist-"))
    try:
        cold = child("cold_local", size, str(tmp / "cold.parquet"))
        bytes_local = size_of(tmp / "cold.parquet")
        res = child("driver", size, str(tmp), args.reps, 2, load)
        for name in ("local.parquet", "user", "localN", "unsized", "call"):
            check_rows(tmp / name, res["rows"])
        res["bytes"] = {"local": bytes_local, "dataset": size_of(tmp / "user")}
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    res["cold"], res["loadavg"] = cold, uptime
    res["loadavg_after"] = Path("/proc/loadavg").read_text().split()[:3]
    body = report(res, args.quick)
    print(body)
    if not args.no_write:
        title = "dask.distributed: a user's cluster and local:N against the local streamed sweep"
        write_section(NAME, title + (" (QUICK: 5.9 M rows)" if args.quick else ""), body)
    return 0


def _median(pairs, k=0):
    return statistics.median(p[k] for p in pairs) if pairs else float("nan")


def report(res, quick) -> str:
    idle, loaded = res["idle"], res["loaded"]
    rows = res["rows"]
    li, ll = _median(idle["local"]), _median(loaded.get("local", []))
    lc = _median(idle["local"], 1)
    cold, first = res["cold"], res["first"]
    lines = [f"{rows / 1e6:.1f} M rows ({res['chunks']} blocks of "
             f"{rows / res['chunks'] / 1e3:.0f} k rows), 3 metrics, Parquet; "
             f"{len(next(iter(idle.values())))} interleaved repetitions, medians; "
             f"load average {' '.join(res['loadavg'])} before, {' '.join(res['loadavg_after'])} "
             f"after (`/proc/loadavg`); under load: {res['load']} CPU-bound processes beside "
             "the run.", "",
             "| run | warm [s] | vs local | CPU [s] | vs local | under load [s] | vs local "
             "| slowdown under load | cold [s] |",
             "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    cold_of = {"local": cold["first"], "user": first["user"], "localN": first["localN"],
               "unsized": first["unsized"], "call": None}
    for key, label in LABELS.items():
        w, c = _median(idle[key]), _median(idle[key], 1)
        lw = _median(loaded.get(key, []))
        cells = [f"{w:.2f}", f"{w / li:.2f}x"]  # the call's own workers' CPU is not read:
        cells += [f"{c:.1f}", f"{c / lc:.2f}x"] if key != "call" else ["", ""]
        if key in loaded:
            cells += [f"{lw:.2f}", f"{lw / ll:.2f}x", f"{lw / w:.2f}x"]
        else:
            cells += ["", "", ""]
        cells.append(f"{cold_of[key]:.2f}" if cold_of[key] is not None else "")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    lines += ["", "Cold: local = a fresh process's first sweep (JAX imported and the kernel "
              f"compiled; its second sweep {cold['second']:.2f} s); clusters = the first sweep on "
              "fresh workers (the workers' JAX import and compile); CPU = user + system time of "
              "the driver process (which also hosts the clusters' schedulers) and the workers; "
              f"cluster start-up not counted: user-made {res['setup']['user']:.1f} s, local:2 "
              f"{res['setup']['localN']:.1f} s. XLA pool threads per worker (tf_XLAEigen): "
              + ", ".join(f"{k} {v}" for k, v in res["pool"].items()) + "."]
    verdicts = []
    for key in ("user", "localN"):
        ratio = _median(idle[key]) / li
        ok = ratio <= RATIO_TARGET
        verdicts.append(f"* {LABELS[key]} warm / local: **{ratio:.2f}x** (target <= "
                        f"{RATIO_TARGET}x): {'PASS' if ok else 'FAIL'}")
        if key in loaded and loaded[key]:
            lr = _median(loaded[key]) / ll
            ok = lr <= max(RATIO_TARGET, LOAD_TOLERANCE * ratio)
            verdicts.append(f"* {LABELS[key]} under load / local under load: **{lr:.2f}x** "
                            f"(slowdown {_median(loaded[key]) / _median(idle[key]):.2f}x vs the "
                            f"local sweep's {ll / li:.2f}x; target <= max({RATIO_TARGET}, "
                            f"{LOAD_TOLERANCE} x idle ratio)): {'PASS' if ok else 'FAIL'}")
    peak = max(res["peaks"]["user"], res["peaks"]["localN"])
    verdicts.append(f"* worker peak RSS **{peak / 1e9:.2f} GB** (local process "
                    f"{res['peaks']['local'] / 1e9:.2f} GB; target <= {MEMORY_TARGET / 1e9:.1f} "
                    f"GB): {'PASS' if peak <= MEMORY_TARGET else 'FAIL'}")
    b = res["bytes"]
    verdicts.append(f"* on disk: {b['local'] / 1e6:.0f} MB (one file), {b['dataset'] / 1e6:.0f} "
                    f"MB (dataset); every dataset's row count checked and rows spot-checked "
                    "against `so.rms`")
    if res["warnings"]:
        verdicts.append("* warned (unprepared cluster): " + "; ".join(res["warnings"]))
    lines += [""] + verdicts
    if quick:
        lines.insert(0, f"QUICK: {rows / 1e6:.1f} M rows (1000 x 98 designs x 3 roads x 20 "
                        f"speeds), {res['chunks']} blocks, 6 per worker; the 30 M run has "
                        "61 full blocks and a small one.\n")
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
