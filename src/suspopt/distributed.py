"""Past one machine: sweeps and batches of speed plans on dask.distributed.

dask.distributed is an optional extra (``pip install "suspopt[dask]"``); the
rest of the package works without it, and this module imports it only when a
``scheduler`` is given.

``scheduler`` is one of

* a :class:`dask.distributed.Client` (used as it is, left open);
* a scheduler address, ``"tcp://host:8786"`` (connected, closed afterwards);
* ``"local:N"``: a :class:`dask.distributed.LocalCluster` of N worker processes
  on this machine, started for the call and closed afterwards.

How the work is organised (DESIGN.md, "Distributed"):

* A sweep is a set of fixed-size blocks of rows, each a pure function of its
  block index (:func:`suspopt.sweep_plan`, :meth:`SweepPlan.block`).  The plan
  holds only numpy arrays and plain values, so it pickles; nothing compiled is
  sent.  Each worker compiles the block kernel once per block shape (all blocks
  of a sweep share one shape; the last is padded) and reuses it;
  ``jax_compilation_cache_dir`` is passed on to the workers when given.
* With ``out=DIR`` every block is written by a worker to
  ``DIR/part-<block index>.parquet`` (a temporary name, then an atomic
  rename), so the folder is a partitioned Parquet dataset readable with
  ``pyarrow.dataset``, ``dask.dataframe.read_parquet`` or duckdb.  A worker lost
  mid-run has its blocks recomputed by the scheduler; a recomputed block writes
  the same file again, so there are never missing or duplicate rows.  Workers
  return only the row count of a block: memory is bounded by one block per
  worker thread.
* Without ``out`` the result is a lazy :class:`dask.dataframe.DataFrame`, one
  partition per block, computed on the workers when asked for.
* Workers of a ``local:N`` cluster are spawned (never forked after JAX has
  started: dask's ``distributed.worker.multiprocessing-method`` is ``spawn``),
  each with its XLA thread pool sized to its share of the cores (``XLA_FLAGS``
  set in the worker's environment before JAX starts, and the worker process
  pinned to its cores), so N workers never oversubscribe the machine.

Batches of speed plans (:func:`suspopt.batch.optimise_speeds_batch`) are rows
in, rows out on the same scheduler: :func:`map_ordered`.
"""

from __future__ import annotations

import contextlib
import os

from .errors import SuspoptError

try:  # the optional extra: this module is imported only when a scheduler is given
    from distributed.diagnostics.plugin import WorkerPlugin
except ImportError:  # pragma: no cover - the test extra installs it
    WorkerPlugin = object

__all__ = ["connect", "map_ordered", "worker_environment", "SuspoptWorkerSetup"]


def _import_distributed():
    try:
        import distributed
    except ImportError:  # pragma: no cover - the test extra installs it
        raise SuspoptError(
            "scheduler= needs dask.distributed, which is not installed; "
            'install it with: pip install "suspopt[dask]"') from None
    return distributed


def worker_environment(threads: int) -> dict[str, str]:
    """Environment of a worker process whose XLA and BLAS pools use ``threads`` threads.

    Set before JAX starts in the worker (a LocalCluster's nanny spawns the
    worker with it).  One thread: ``--xla_cpu_multi_thread_eigen=false
    intra_op_parallelism_threads=1``, XLA's CPU thread control (jax-ml/jax#743);
    more: XLA sizes its pool to the cores the worker is pinned to
    (:class:`SuspoptWorkerSetup`).
    """
    threads = max(1, int(threads))
    env = {"OMP_NUM_THREADS": str(threads), "OPENBLAS_NUM_THREADS": str(threads),
           "MKL_NUM_THREADS": str(threads)}
    flags = os.environ.get("XLA_FLAGS", "")
    if threads == 1:  # XLA reads the flags only when they start with "--"
        flags = f"{flags} --xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"
    if flags.strip():
        env["XLA_FLAGS"] = flags.strip()
    for key in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE", "SUSPOPT_MEMORY_BUDGET"):
        if key in os.environ:
            env[key] = os.environ[key]
    return env


class SuspoptWorkerSetup(WorkerPlugin):
    """dask WorkerPlugin: pin a local worker to its cores and pass on the compilation cache.

    Parameters
    ----------
    cores_per_worker : int or None
        For a ``local:N`` cluster, the number of cores each worker is pinned to
        (worker k gets cores k*c ... k*c + c - 1, wrapped); None leaves affinity alone.
    compilation_cache_dir : str or None
        Value of ``jax_compilation_cache_dir`` to set in the worker.
    """

    idempotent = True
    name = "suspopt-worker-setup"

    def __init__(self, cores_per_worker=None, compilation_cache_dir=None):
        self.cores_per_worker = cores_per_worker
        self.compilation_cache_dir = compilation_cache_dir

    def setup(self, worker):  # pragma: no cover - runs in the worker process
        if self.cores_per_worker and hasattr(os, "sched_setaffinity"):
            cores = sorted(os.sched_getaffinity(0))
            try:
                k = int(worker.name)
            except (TypeError, ValueError):
                k = 0
            c = self.cores_per_worker
            mine = {cores[(k * c + i) % len(cores)] for i in range(c)}
            with contextlib.suppress(OSError):
                os.sched_setaffinity(0, mine)
        if self.compilation_cache_dir:
            import jax

            jax.config.update("jax_compilation_cache_dir", self.compilation_cache_dir)



def _parse_local(spec: str) -> int:
    text = spec[len("local:"):]
    try:
        n = int(text)
    except ValueError:
        n = 0
    if not 1 <= n <= 1024 or str(n) != text.strip():
        raise SuspoptError(f"scheduler = {spec!r}: the number of local workers must be a "
                           "whole number from 1 to 1024, e.g. 'local:2'")
    return n


def _compilation_cache_dir():
    from ._jax import jax

    value = getattr(jax.config, "jax_compilation_cache_dir", None)
    return value or None


@contextlib.contextmanager
def connect(scheduler):
    """A :class:`dask.distributed.Client` for ``scheduler`` (see the module docstring).

    A Client given is yielded as it is and left open; an address is connected
    and the client closed afterwards; ``"local:N"`` starts a LocalCluster of N
    spawned worker processes (each pinned to its share of the cores, its XLA
    threads sized to match) and closes it afterwards.

    Raises
    ------
    SuspoptError
        For a scheduler that is none of these, or one that cannot be reached.
    """
    distributed = _import_distributed()
    if isinstance(scheduler, distributed.Client):
        _register_setup(scheduler, None)
        yield scheduler
        return
    if not isinstance(scheduler, str) or not scheduler.strip():
        raise SuspoptError(
            f"scheduler = {scheduler!r} is not a scheduler; give a dask.distributed.Client, "
            "an address such as 'tcp://host:8786', or 'local:N' for N local worker processes")
    if scheduler.startswith("local:"):
        n = _parse_local(scheduler)
        cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (
            os.cpu_count() or 1)
        per = max(1, cores // n)
        import logging

        cluster = distributed.LocalCluster(
            n_workers=n, threads_per_worker=per, processes=True, dashboard_address=":0",
            silence_logs=logging.ERROR, env=worker_environment(per))
        try:
            with distributed.Client(cluster) as client:
                _register_setup(client, per if n * per <= cores else None)
                yield client
        finally:
            cluster.close()
        return
    try:
        client = distributed.Client(scheduler, timeout="20s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise SuspoptError(f"scheduler = {scheduler!r} could not be reached: "
                           f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}"
                           ) from None
    try:
        _register_setup(client, None)
        yield client
    finally:
        client.close()


def _register_setup(client, cores_per_worker):
    plugin = SuspoptWorkerSetup(cores_per_worker, _compilation_cache_dir())
    client.register_plugin(plugin, name=SuspoptWorkerSetup.name)


def map_ordered(fn, items, scheduler, progress=True, desc="tasks", unit="task"):
    """``[fn(x) for x in items]`` computed on the cluster's workers, in order.

    Parameters
    ----------
    fn : callable
        A picklable function of one item.
    items : sequence
        Its arguments (picklable).
    scheduler : Client, str
        See the module docstring.
    progress : bool or "bar"
        True: dask's progress bar; ``"bar"``: a tqdm bar (the CLI's); False: none.
    """
    distributed = _import_distributed()
    items = list(items)
    with connect(scheduler) as client:
        futures = client.map(fn, items, pure=False)
        _follow(distributed, futures, progress, desc, unit)
        return client.gather(futures)


def _follow(distributed, futures, progress, desc, unit):
    """Wait for ``futures``, showing the chosen progress bar."""
    if progress == "bar":
        from tqdm.auto import tqdm

        with tqdm(total=len(futures), desc=desc, unit=unit) as bar:
            for _ in distributed.as_completed(futures):
                bar.update(1)
    elif progress:
        distributed.progress(futures)
    else:
        distributed.wait(futures)


# --------------------------------------------------------------------------- sweeps
def block_file_name(i: int) -> str:
    """File of block ``i`` in a sweep dataset: ``part-<i, 6 digits>.parquet`` (sorts by index)."""
    return f"part-{int(i):06d}.parquet"


def write_block(i: int, plan, folder: str) -> dict:
    """Worker task: compute block ``i`` of ``plan`` and write it to ``folder`` atomically.

    Returns the block's row count and the finite minimum of each metric with
    its row (small: blocks stay on the workers' disks).  A block computed twice
    (a lost worker's block recomputed) writes the same file again.
    """
    from pathlib import Path

    from .exports import write_table

    frame = plan.block(i)
    write_table(frame, Path(folder) / block_file_name(i), units=plan.units,
                dictionary_columns=[c for c in plan.columns if c not in plan.metric_columns])
    return {"block": int(i), "rows": len(frame), "minimum": _block_minimum(plan, frame)}


def _block_minimum(plan, frame) -> dict:
    import numpy as np

    best = {}
    for m in plan.metric_columns:
        values = frame[m].to_numpy()
        finite = np.isfinite(values)
        if not finite.any():
            best[m] = None
            continue
        k = int(np.argmin(np.where(finite, values, np.inf)))
        row = frame.iloc[k]
        where = {n: float(row[n]) for n in plan.axis_names}
        if plan.road_names is not None:
            where["road"] = str(row["road"])
        where["speed"] = float(row["speed"])
        best[m] = {"value": float(values[k]), **where}
    return best


def _merge_minimum(plan, results) -> dict:
    merged = {}
    for m in plan.metric_columns:
        found = [r["minimum"][m] for r in results if r["minimum"][m] is not None]
        merged[m] = min(found, key=lambda d: d["value"]) if found else {"value": None}
    return merged


def _identity(x):
    return x


def _block_frame(i: int, plan):
    return plan.block(i)


def run_sweep(plan, scheduler, out=None, progress=True):
    """Run a :class:`~suspopt.sweep_blocks.SweepPlan` on a dask.distributed cluster.

    Parameters
    ----------
    plan : SweepPlan
        The validated sweep (:func:`suspopt.sweep_blocks.sweep_plan`).
    scheduler : Client or str
        See the module docstring.
    out : str or Path, optional
        Folder of the partitioned Parquet dataset (one file per block).  Written
        under a temporary name beside it and renamed when every block is in
        place; an existing folder is replaced whole only when it is empty or the
        package wrote it (its ``.suspopt`` marker, :func:`suspopt._io.folder_refusal`),
        anything else is refused before the cluster is used; nothing is left on failure.
    progress : bool or "bar"
        dask's progress bar (True), a tqdm bar (``"bar"``) or none.

    Returns
    -------
    SweepSummary or dask.dataframe.DataFrame
        With ``out``: the summary (``path`` the dataset folder, rows, blocks,
        finite minimum of every metric).  Without: a lazy DataFrame, one
        partition per block, computed on the workers of ``scheduler`` (which
        must then be a Client, so that it outlives this call).
    """
    distributed = _import_distributed()
    if out is None:
        if not isinstance(scheduler, distributed.Client):
            raise SuspoptError(
                f"scheduler = {scheduler!r} without out=: a lazy DataFrame needs a cluster "
                "that outlives the call; pass a dask.distributed.Client, or give out=DIR "
                "for a Parquet dataset")
        import dask.dataframe as dd

        _register_setup(scheduler, None)
        meta = plan.block(0).iloc[:0]
        return dd.from_map(_block_frame, range(plan.n_blocks), plan=plan, meta=meta,
                           divisions=_divisions(plan), enforce_metadata=False)
    from pathlib import Path

    from ._io import atomic_directory, check_target
    from .grid_sweep import SweepSummary

    check_target(out, folder=True)
    with atomic_directory(Path(out), kind="sweep-dataset") as tmp, connect(scheduler) as client:
        shared = client.submit(_identity, plan, pure=False)  # recomputed if its holder dies
        futures = client.map(write_block, range(plan.n_blocks), plan=shared, folder=str(tmp),
                             pure=False)
        _follow(distributed, futures, progress, "sweep", "block")
        results = client.gather(futures)
        _check_dataset(tmp, plan, results)
    return SweepSummary(path=Path(out), rows=plan.n_rows, columns=tuple(plan.columns),
                        chunks=plan.n_blocks, minimum=_merge_minimum(plan, results),
                        grid=plan.grid.name)


def _divisions(plan):
    per = plan.block_designs * plan.rows_per_design
    return tuple(min(i * per, plan.n_rows - 1) if i == plan.n_blocks else i * per
                 for i in range(plan.n_blocks + 1))


def _check_dataset(folder, plan, results) -> None:
    """Every block file there exactly once, no stray temporary file, the rows all counted."""
    from pathlib import Path

    names = sorted(p.name for p in Path(folder).iterdir())
    stray = [n for n in names if not n.startswith("part-")]
    for n in stray:  # a lost worker's half-written temporary file
        Path(folder, n).unlink(missing_ok=True)
    expected = [block_file_name(i) for i in range(plan.n_blocks)]
    got = [n for n in names if n.startswith("part-")]
    if got != expected or sum(r["rows"] for r in results) != plan.n_rows:
        raise SuspoptError(f"the sweep dataset is incomplete: {len(got)} of "
                           f"{plan.n_blocks} block files")
