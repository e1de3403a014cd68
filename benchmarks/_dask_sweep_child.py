"""The measured work of benchmarks/dask_sweep.py, run in a fresh process (see there).

:func:`cold_local` times a fresh process's first and second local sweeps;
:func:`driver` holds the local sweep, a user-made LocalCluster, a ``local:N``
client and an "unprepared" user cluster at once and times them interleaved.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import subprocess
import sys
import time
import warnings
from pathlib import Path


def vmhwm() -> int:
    """Peak resident set size of this process [bytes] (VmHWM)."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
    return 0


def cpu_seconds() -> float:
    """User + system CPU time of this process so far [s]."""
    t = os.times()
    return t.user + t.system


def xla_pool() -> int:
    """Threads of XLA's CPU pool in this process (named tf_XLAEigen; 0 before JAX starts)."""
    n = 0
    for tid in os.listdir("/proc/self/task"):
        with contextlib.suppress(OSError), open(f"/proc/self/task/{tid}/comm") as f:
            n += f.read().strip() == "tf_XLAEigen"
    return n


def start_jax() -> float:
    """Run a JAX computation (in a worker: JAX starts before suspopt's worker setup)."""
    import jax.numpy as jnp

    return float(jnp.ones(8).sum())


def grid(size: str):
    """Sweep arguments: 3 roads x 20 speeds x 1000 stiffness x N damping values."""
    import numpy as np

    import suspopt as so

    n = {"full": 500, "quick": 98, "tiny": 10}[size]  # quick: 12 full blocks, 6 per worker
    roads = {s.name: s.road for s in so.reference_route().segments}
    return dict(road=roads, speed=np.linspace(5.0, 30.0, 20), progress=False,
                spring_stiffness=np.linspace(15e3, 62e3, 1000), damping=np.linspace(1e3, 9e3, n))


def _sweep(path: Path, scheduler=None, size="full"):
    import suspopt as so

    shutil.rmtree(path, ignore_errors=True) if path.is_dir() else path.unlink(missing_ok=True)
    qc = so.reference_car().corner("front")
    return so.sweep(qc, out=str(path), scheduler=scheduler, **grid(size))


def cold_local(size: str, path: str) -> dict:
    """A fresh process: first sweep (compiles) and second sweep, local and streamed."""
    t0 = time.perf_counter()
    import suspopt  # noqa: F401

    t1 = time.perf_counter()
    s = _sweep(Path(path), size=size)
    t2 = time.perf_counter()
    _sweep(Path(path), size=size)
    t3 = time.perf_counter()
    return dict(import_s=t1 - t0, first=t2 - t1, second=t3 - t2, rows=s.rows, chunks=s.chunks,
                peak=vmhwm(), cores=len(os.sched_getaffinity(0)))


class _Timed:
    """One configuration: how to run a sweep and how to read its CPU time."""

    def __init__(self, name, scheduler, client=None):
        self.name, self.scheduler, self.client = name, scheduler, client
        self.file = name + (".parquet" if scheduler is None else "")  # a file, or a dataset
        self.wall, self.cpu = [], []

    def cpu_now(self) -> float:
        own = cpu_seconds()
        if self.client is None:
            return own
        return own + sum(self.client.run(cpu_seconds).values())

    def run(self, path: Path, size: str, keep: list | None = None) -> float:
        c0 = self.cpu_now()
        t0 = time.perf_counter()
        summary = _sweep(path, self.scheduler, size)
        t = time.perf_counter() - t0
        c = self.cpu_now() - c0
        if keep is not None:
            keep.append((t, c))
        self.last = summary
        return t


def _user_cluster(n: int, stack, unprepared=False):
    """A user's LocalCluster of n single-threaded workers; ``unprepared``: its workers start
    JAX before suspopt's setup comes (XLA's pool one thread per core) and keep dask's fixed
    malloc thresholds (``MALLOC_MMAP_THRESHOLD_`` set, which suspopt leaves alone): the
    workers as they were before the setup prepared them."""
    from distributed import Client, LocalCluster

    t0 = time.perf_counter()
    env = {"MALLOC_MMAP_THRESHOLD_": "131072"} if unprepared else None
    cluster = stack.enter_context(LocalCluster(n_workers=n, threads_per_worker=1, env=env,
                                               processes=True, dashboard_address=":0"))
    client = stack.enter_context(Client(cluster))
    client.wait_for_workers(n, timeout=120)
    if unprepared:
        client.run(start_jax)
    return client, time.perf_counter() - t0


def _burners(n: int) -> list:
    """n CPU-bound processes (the load of other work on the machine)."""
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]


def driver(size: str, folder: str, reps: int, n: int, load: int) -> dict:
    """Time local streamed, a user-made cluster, a local:N client, an unprepared user cluster
    and the whole ``scheduler="local:N"`` call, interleaved, idle and under load."""
    from suspopt.sweeps.distributed import connect

    tmp = Path(folder)
    out = {"setup": {}, "first": {}, "warnings": [], "pool": {}}
    with contextlib.ExitStack() as stack, warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        local = _Timed("local", None)
        out["first"]["local (this process)"] = local.run(tmp / local.file, size)
        user, out["setup"]["user"] = _user_cluster(n, stack)
        out["pool"]["user, before"] = list(user.run(xla_pool).values())
        users = _Timed("user", user, user)
        out["first"]["user"] = users.run(tmp / users.file, size)
        out["pool"]["user"] = list(user.run(xla_pool).values())
        t0 = time.perf_counter()
        ln = stack.enter_context(connect(f"local:{n}"))
        ln.wait_for_workers(n, timeout=120)
        out["setup"]["localN"] = time.perf_counter() - t0
        localn = _Timed("localN", ln, ln)
        out["first"]["localN"] = localn.run(tmp / localn.file, size)
        out["pool"]["localN"] = list(ln.run(xla_pool).values())
        unsized_client, out["setup"]["unsized"] = _user_cluster(n, stack, unprepared=True)
        unsized = _Timed("unsized", unsized_client, unsized_client)
        out["first"]["unsized"] = unsized.run(tmp / unsized.file, size)
        out["pool"]["unprepared"] = list(unsized_client.run(xla_pool).values())
        call = _Timed("call", f"local:{n}")
        configs = [local, users, localn, unsized, call]
        idle = {c.name: [] for c in configs}
        loaded = {c.name: [] for c in configs if c is not call}
        for r in range(reps):
            for c in configs[r % len(configs):] + configs[:r % len(configs)]:
                c.run(tmp / c.file, size, idle[c.name])
        out["peaks"] = {"local": vmhwm(), "user": max(user.run(vmhwm).values()),
                        "localN": max(ln.run(vmhwm).values())}
        burners = _burners(load) if load else []
        try:
            for r in range(reps if load else 0):
                four = configs[:4]
                for c in four[r % 4:] + four[:r % 4]:
                    c.run(tmp / c.file, size, loaded[c.name])
        finally:
            for p in burners:
                p.kill()
                p.wait()
        out["rows"], out["chunks"] = local.last.rows, local.last.chunks
        out["warnings"] = sorted({str(w.message)[:160] for w in caught
                                  if "suspopt" in type(w.message).__module__})
    out["idle"], out["loaded"], out["load"], out["n"] = idle, loaded, load, n
    return out
