"""The measured work of benchmarks/dask_sweep.py, run in a fresh process (see there)."""

from __future__ import annotations

import time


def vmhwm() -> int:
    """Peak resident set size of this process [bytes] (VmHWM)."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
    return 0


def run(mode: str, quick: bool, path: str, chunk=None) -> dict:
    """Sweep the benchmark grid: ``local`` (one process) or ``workers:N`` (a LocalCluster)."""
    import os

    t0 = time.perf_counter()
    import suspopt as so

    stiffness, damping, speeds = _grid(quick)
    qc = so.reference_car().corner("front")
    roads = {s.name: s.road for s in so.reference_route().segments}
    kw = dict(road=roads, speed=speeds, progress=False, chunk_size=chunk,
              spring_stiffness=stiffness, damping=damping)
    if mode == "local":
        t1 = time.perf_counter()
        summary = so.sweep(qc, out=path, **kw)
        t2 = time.perf_counter()
        return dict(setup=t1 - t0, sweep=t2 - t1, rows=summary.rows, chunks=summary.chunks,
                    peak=vmhwm(), cores=len(os.sched_getaffinity(0)))
    from suspopt.distributed import connect

    n = int(mode.split(":")[1])
    with connect(f"local:{n}") as client:
        client.wait_for_workers(n, timeout=120)
        client.run(lambda: __import__("suspopt").grid_sweep)  # import suspopt in the workers
        t1 = time.perf_counter()
        summary = so.sweep(qc, out=path, scheduler=client, **kw)
        t2 = time.perf_counter()
        peaks = list(client.run(vmhwm).values())
        threads = sum(client.nthreads().values())
    return dict(setup=t1 - t0, sweep=t2 - t1, rows=summary.rows, chunks=summary.chunks,
                worker_peak=peaks, cores=threads)


def _grid(quick):
    import numpy as np

    n = 100 if quick else 1000
    return np.linspace(15e3, 62e3, n), np.linspace(1e3, 9e3, n), np.linspace(5.0, 30.0, 10)
