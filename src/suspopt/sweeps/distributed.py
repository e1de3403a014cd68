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
* Every worker, of any cluster (a user's Client too), gets
  :class:`SuspoptWorkerSetup` before its first task: XLA's CPU thread pool is
  sized to the worker's dask threads (``PJRT_NPROC`` and, for one thread,
  ``XLA_FLAGS`` set in the worker before JAX starts there), so N
  single-threaded workers run N XLA threads, not N x cores, and do not
  oversubscribe the machine (measured in ``benchmarks/dask_sweep.py``).  A
  worker whose JAX had already started keeps its pool; the client warns once
  (:class:`~suspopt.errors.SuspoptWarning`) when that pool is larger than its
  dask threads.  The setup also gives back glibc's adaptive heap, which
  dask's ``MALLOC_TRIM_THRESHOLD_`` turns off (:func:`adaptive_malloc`: that
  alone made a block cost 2-3x the CPU time).  Workers of a ``local:N``
  cluster are spawned (never forked after JAX has started: dask's
  ``distributed.worker.multiprocessing-method`` is ``spawn``) with that
  environment and pinned to their share of the cores.
* A block is written as the local stream writes it (the kernel's columns
  straight to Arrow, no DataFrame between), one file and one row group per block.

Batches of speed plans (:func:`suspopt.trips.batch.optimise_speeds_batch`) are rows
in, rows out on the same scheduler: :func:`map_ordered`.
"""

from __future__ import annotations

import contextlib
import os

from ..errors import SuspoptError, SuspoptWarning, warn

try:  # the optional extra: this module is imported only when a scheduler is given
    from distributed.diagnostics.plugin import WorkerPlugin
except ImportError:  # pragma: no cover - the test extra installs it
    WorkerPlugin = object

__all__ = ["connect", "check_main_guard", "map_ordered", "worker_environment", "size_thread_pools",
           "adaptive_malloc", "worker_threads", "SuspoptWorkerSetup"]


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

    Read by JAX when it starts its CPU backend in the process (the first
    computation, not ``import jax``): ``PJRT_NPROC`` sizes XLA's intra-op
    thread pool (``tf_XLAEigen``; XLA's ``DefaultThreadPoolSize``, otherwise
    the number of schedulable cores), and one thread also turns off Eigen's
    multi-threaded kernels (``--xla_cpu_multi_thread_eigen=false
    intra_op_parallelism_threads=1``, XLA's CPU thread control, jax-ml/jax#743).
    ``OMP_NUM_THREADS``, ``OPENBLAS_NUM_THREADS`` and ``MKL_NUM_THREADS`` bound
    the BLAS pools of libraries loaded after it is set.  A ``local:N`` cluster's
    nanny spawns its workers with it; :class:`SuspoptWorkerSetup` sets it in the
    workers of any other cluster before JAX starts there.
    """
    threads = max(1, int(threads))
    env = {"PJRT_NPROC": str(threads), "OMP_NUM_THREADS": str(threads),
           "OPENBLAS_NUM_THREADS": str(threads), "MKL_NUM_THREADS": str(threads)}
    flags = os.environ.get("XLA_FLAGS", "")
    if threads == 1 and _ONE_THREAD_FLAGS not in flags:  # XLA reads flags starting "--"
        flags = f"{flags} {_ONE_THREAD_FLAGS}"
    if flags.strip():
        env["XLA_FLAGS"] = flags.strip()
    for key in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE", "SUSPOPT_MEMORY_BUDGET"):
        if key in os.environ:
            env[key] = os.environ[key]
    return env


_ONE_THREAD_FLAGS = "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"
#: Name of XLA's CPU intra-op pool threads (counted in a worker: :func:`worker_threads`).
XLA_POOL_THREAD = "tf_XLAEigen"
#: What :class:`SuspoptWorkerSetup` found and did in this (worker) process.
_SETUP_STATE: dict = {}


def _jax_started() -> bool:
    """Whether JAX has started a backend in this process (its thread pools are then fixed)."""
    import sys

    bridge = sys.modules.get("jax._src.xla_bridge")
    if bridge is None:  # jax not imported, or not yet its backend module
        return False
    started = getattr(bridge, "backends_are_initialized", None)
    if callable(started):
        return bool(started())
    return bool(getattr(bridge, "_backends", None))  # pragma: no cover - older jax


def _xla_pool_threads() -> int | None:
    """Threads of XLA's CPU pool running in this process (None where it cannot be read)."""
    task = "/proc/self/task"
    if not os.path.isdir(task):  # pragma: no cover - not Linux
        return None
    count = 0
    for tid in os.listdir(task):
        with contextlib.suppress(OSError):
            with open(os.path.join(task, tid, "comm"), encoding="utf-8") as f:
                count += f.read().strip() == XLA_POOL_THREAD
    return count


def size_thread_pools(threads: int) -> dict:
    """Size this process's XLA and BLAS thread pools to ``threads`` if JAX has not started.

    Sets :func:`worker_environment` in ``os.environ`` (only where the variable
    is unset, or is XLA_FLAGS/PJRT_NPROC, which this sizing owns) before JAX
    starts its backend; once it has started, the pools are fixed and this only
    reports them.  Returns what it found (see :func:`worker_threads`).
    """
    threads = max(1, int(threads))
    started = _jax_started()
    if not started:
        for key, value in worker_environment(threads).items():
            if key in ("PJRT_NPROC", "XLA_FLAGS") or key not in os.environ:
                os.environ[key] = value
    _SETUP_STATE.update(dask_threads=threads, jax_started_before_setup=started)
    return dict(_SETUP_STATE)


#: glibc's M_MMAP_THRESHOLD and M_TRIM_THRESHOLD (mallopt parameters).
_M_MMAP_THRESHOLD, _M_TRIM_THRESHOLD = -3, -1
#: The thresholds glibc's own adaptive rule reaches on 64-bit (DEFAULT_MMAP_THRESHOLD_MAX
#: 32 MiB, trim twice that) [bytes].
MMAP_THRESHOLD, TRIM_THRESHOLD = 32 << 20, 64 << 20


def adaptive_malloc() -> str | None:
    """Give back glibc's adaptive heap to a worker spawned with ``MALLOC_TRIM_THRESHOLD_``.

    dask's nanny spawns every worker with ``MALLOC_TRIM_THRESHOLD_=65536``
    (``distributed.nanny.pre-spawn-environ``).  Setting it turns off glibc's
    adaptive mmap threshold, so every array over 128 KiB is a fresh ``mmap``
    whose pages are faulted in and zeroed again on every block: measured, a
    sweep block then costs 2-3x the CPU time it costs in the local process.
    This sets the thresholds glibc's adaptive rule reaches by itself
    (:data:`MMAP_THRESHOLD`, :data:`TRIM_THRESHOLD`) with ``mallopt``: freed
    block arrays are reused, and at most 64 MiB of free heap stays with the
    worker.  Nothing is done without that variable, where
    ``MALLOC_MMAP_THRESHOLD_`` is set by the user, or off glibc.  Returns what
    was done (None: nothing).
    """
    import sys

    trim = os.environ.get("MALLOC_TRIM_THRESHOLD_")
    if trim is None or "MALLOC_MMAP_THRESHOLD_" in os.environ or not sys.platform.startswith(
            "linux"):
        return None
    import ctypes

    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):  # pragma: no cover - not glibc
        return None
    if not (mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD) and mallopt(_M_TRIM_THRESHOLD,
                                                                 TRIM_THRESHOLD)):
        return None  # pragma: no cover - refused by the C library
    return (f"mmap threshold {MMAP_THRESHOLD >> 20} MiB, trim threshold "
            f"{TRIM_THRESHOLD >> 20} MiB (MALLOC_TRIM_THRESHOLD_={trim} had fixed them)")


def worker_threads() -> dict:
    """Thread budget of this worker process (run in each worker with ``client.run``).

    ``dask_threads``: the worker's dask threads; ``jax_started_before_setup``:
    JAX's backend was already running when :class:`SuspoptWorkerSetup` came
    (its pools could not be sized); ``jax_started``: it is running now;
    ``xla_pool``: threads of XLA's CPU pool now (0 before JAX starts; None
    where it cannot be read); ``PJRT_NPROC`` and ``XLA_FLAGS`` as set;
    ``malloc``: what :func:`adaptive_malloc` did.
    """
    return dict(_SETUP_STATE, jax_started=_jax_started(), xla_pool=_xla_pool_threads(),
                PJRT_NPROC=os.environ.get("PJRT_NPROC"), XLA_FLAGS=os.environ.get("XLA_FLAGS"))


class SuspoptWorkerSetup(WorkerPlugin):
    """dask WorkerPlugin: size a worker's XLA threads to its dask threads, before JAX starts.

    Registered on every cluster a sweep or batch runs on (a Client given, an
    address, ``local:N``), so it reaches workers the package did not start;
    dask runs it in each worker as it joins, before any task.  It sets
    :func:`worker_environment` of the worker's dask thread count in the worker
    process (:func:`size_thread_pools`): N single-threaded workers then run N
    XLA threads, not N x cores; and it gives back glibc's adaptive heap
    (:func:`adaptive_malloc`).  A worker whose JAX had already started (it ran
    JAX work before) keeps its pool; the client warns once
    (:class:`~suspopt.errors.SuspoptWarning`) when that pool is larger than the
    worker's dask threads.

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

    def setup(self, worker):
        size_thread_pools(_dask_threads(worker))
        _SETUP_STATE["malloc"] = adaptive_malloc()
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


def _dask_threads(worker) -> int:
    state = getattr(worker, "state", None)
    threads = getattr(state, "nthreads", None) or getattr(worker, "nthreads", None)
    return int(threads) if threads else 1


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
    from .._jax import jax

    value = getattr(jax.config, "jax_compilation_cache_dir", None)
    return value or None


def _is_main_test(node) -> bool:
    """``__name__ == "__main__"`` (either order)."""
    import ast

    if not (isinstance(node, ast.Compare) and len(node.ops) == 1
            and isinstance(node.ops[0], ast.Eq)):
        return False
    sides = [node.left, node.comparators[0]]
    return (any(isinstance(x, ast.Name) and x.id == "__name__" for x in sides)
            and any(isinstance(x, ast.Constant) and x.value == "__main__" for x in sides))


def check_main_guard(scheduler: str) -> None:
    """Refuse a ``local:N`` cluster started by a script's top-level code outside
    ``if __name__ == "__main__":`` (its spawned workers import the script again and run
    it again: hundreds of lines of tracebacks, then a hang), with one line that says so.

    Only a script run as ``python script.py`` (or ``-m module``) is checked: the outermost
    frame of ``__main__`` is looked up in the script's syntax tree.  A notebook, the
    interactive prompt, ``python -c`` and a package's ``__main__`` are never refused.
    """
    import ast
    import sys

    main = sys.modules.get("__main__")
    path = getattr(main, "__file__", None)
    spec = getattr(main, "__spec__", None)
    if path is None or (spec is not None and spec.name.endswith("__main__")):
        return
    frame = sys._getframe(1)
    line = None
    while frame is not None:
        if frame.f_globals is vars(main) and frame.f_code.co_name == "<module>":
            line = frame.f_lineno
        frame = frame.f_back
    try:
        with open(path, encoding="utf-8") as fh:
            tree = ast.parse(fh.read(), filename=path)
    except (OSError, SyntaxError, ValueError):
        return
    if line is None or any(isinstance(n, ast.If) and _is_main_test(n.test)
                           and n.lineno <= line <= (n.end_lineno or n.lineno)
                           for n in ast.walk(tree)):
        return
    raise SuspoptError(
        f"scheduler = {scheduler!r} starts worker processes that import "
        f"{os.path.basename(path)} again; line {line} runs the sweep when the file is "
        "imported: put it under if __name__ == \"__main__\": (Python's multiprocessing "
        "rule for spawned processes)")


def _announce(client) -> None:
    """One line on stderr: where the cluster's dashboard is (information, so not a
    ``suspopt:`` line: those are the CLI's one error or warning lines)."""
    import sys

    link = getattr(client, "dashboard_link", None)
    if link:
        print(f"dask dashboard: {link}", file=sys.stderr, flush=True)


def _close_quietly(*closables) -> None:
    """Close a client and its cluster without the shutdown chatter of dask's loggers
    (closing comms, cancelled heartbeats, nannies that already left)."""
    import logging

    names = ("distributed", "tornado", "asyncio")
    levels = {n: logging.getLogger(n).level for n in names}
    try:
        for n in names:
            logging.getLogger(n).setLevel(logging.CRITICAL + 1)
        for thing in closables:
            with contextlib.suppress(Exception):
                thing.close()
    finally:
        for n, level in levels.items():
            logging.getLogger(n).setLevel(level)


@contextlib.contextmanager
def connect(scheduler, announce: bool = False):
    """A :class:`dask.distributed.Client` for ``scheduler`` (see the module docstring).

    A Client given is yielded as it is and left open; an address is connected
    and the client closed afterwards; ``"local:N"`` starts a LocalCluster of N
    spawned worker processes (each pinned to its share of the cores, its XLA
    threads sized to match) and closes it afterwards, quietly.  With ``announce``
    the dashboard's address of a cluster this call connects to is printed on stderr.

    Raises
    ------
    SuspoptError
        For a scheduler that is none of these, or one that cannot be reached; for
        ``local:N`` started by a script's unguarded top-level code
        (:func:`check_main_guard`).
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
        check_main_guard(scheduler)
        cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (
            os.cpu_count() or 1)
        per = max(1, cores // n)
        import logging

        cluster = distributed.LocalCluster(
            n_workers=n, threads_per_worker=per, processes=True, dashboard_address=":0",
            silence_logs=logging.ERROR, env=worker_environment(per))
        client = None
        try:
            client = distributed.Client(cluster)
            _register_setup(client, per if n * per <= cores else None)
            if announce:
                _announce(client)
            yield client
        finally:
            _close_quietly(*([client] if client is not None else []), cluster)
        return
    _check_address(distributed, scheduler)
    try:
        client = distributed.Client(scheduler, timeout="20s")
    except Exception as exc:  # noqa: BLE001 - any failure to connect is one line, never a traceback
        text = str(exc).splitlines()[0] if str(exc).strip() else ""
        raise SuspoptError(f"scheduler = {scheduler!r} could not be reached: "
                           f"{type(exc).__name__}{': ' + text if text else ''}") from None
    try:
        _register_setup(client, None)
        if announce:
            _announce(client)
        yield client
    finally:
        _close_quietly(client)


def _check_address(distributed, address: str) -> None:
    """Refuse an address dask cannot connect to as given: an unknown scheme, ``inproc://``
    (one process only), or ``tls://`` / ``wss://`` without TLS certificates configured."""
    from distributed.comm.registry import backends

    try:
        scheme, _ = distributed.comm.parse_address(address)
    except (TypeError, ValueError) as exc:
        raise SuspoptError(f"scheduler = {address!r} is not an address: {exc}") from None
    if scheme not in backends:
        raise SuspoptError(f"scheduler = {address!r}: unknown scheme {scheme!r}; give "
                           "'tcp://host:port', 'tls://host:port' or 'local:N'")
    if scheme == "inproc":
        raise SuspoptError(f"scheduler = {address!r}: an inproc:// scheduler lives inside its "
                           "own process; pass that process's dask.distributed.Client instead")
    if scheme in ("tls", "wss") and distributed.Security().get_connection_args(
            "client").get("ssl_context") is None:
        raise SuspoptError(
            f"scheduler = {address!r}: a {scheme}:// scheduler needs TLS certificates and dask's "
            "configuration has none (distributed.comm.tls.ca-file, .client.cert, .client.key); "
            "set them, or connect yourself with Client(address, security=Security(...)) and "
            "pass the Client")


def _register_setup(client, cores_per_worker):
    plugin = SuspoptWorkerSetup(cores_per_worker, _compilation_cache_dir())
    client.register_plugin(plugin, name=SuspoptWorkerSetup.name)
    _warn_oversubscribed(client.run(worker_threads))


#: Workers already warned about (one warning per worker and client process).
_WARNED: set = set()


def _warn_oversubscribed(found: dict) -> None:
    """Warn once (SuspoptWarning) about workers whose XLA pool, fixed before the setup came,
    has more threads than the worker has dask threads."""
    over = {w: r for w, r in found.items() if r.get("jax_started_before_setup")
            and (r.get("xla_pool") or 0) > r.get("dask_threads", 1)}
    new = sorted(set(over) - _WARNED)
    if not new:
        return
    _WARNED.update(new)
    first = over[new[0]]
    names = ", ".join(new[:3]) + (f" and {len(new) - 3} more" if len(new) > 3 else "")
    threads = first["dask_threads"]
    hint = f"PJRT_NPROC={threads}" + (f" XLA_FLAGS='{_ONE_THREAD_FLAGS}'" if threads == 1 else "")
    warn(SuspoptWarning(
        f"{len(new)} dask worker(s) ({names}) had started JAX before suspopt's worker setup: "
        f"XLA's CPU pool there has {first['xla_pool']} threads for {threads} dask thread(s), "
        "so the workers oversubscribe their cores and run slower; restart them "
        "(client.restart()) so that the setup sizes the pool before JAX starts, or start "
        f"them with {hint}"))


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
        True or ``"bar"``: a tqdm bar on stderr; False: none.
    """
    distributed = _import_distributed()
    items = list(items)
    with connect(scheduler, announce=bool(progress)) as client:
        futures = client.map(fn, items, pure=False)
        _follow(distributed, futures, progress, desc, unit)
        return client.gather(futures)


def _follow(distributed, futures, progress, desc, unit):
    """Wait for ``futures``, with a tqdm bar on stderr unless ``progress`` is False (True and
    ``"bar"`` alike: dask's own ``progress`` writes to stdout, which a script's output
    and ``--json`` keep for themselves)."""
    if progress:
        import sys

        from tqdm.auto import tqdm

        with tqdm(total=len(futures), desc=desc, unit=unit, file=sys.stderr) as bar:
            for _ in distributed.as_completed(futures):
                bar.update(1)
    else:
        distributed.wait(futures)


# --------------------------------------------------------------------------- sweeps
def block_file_name(i: int) -> str:
    """File of block ``i`` in a sweep dataset: ``part-<i, 6 digits>.parquet`` (sorts by index)."""
    return f"part-{int(i):06d}.parquet"


def write_block(i: int, plan, folder: str) -> dict:
    """Worker task: compute block ``i`` of ``plan`` and write it to ``folder`` atomically.

    Returns the block's row count, the finite minimum of each metric with its row
    and the distinct SuspoptWarning texts the block raised (small: blocks stay on the
    workers' disks; the client re-issues the warnings).  A block computed twice
    (a lost worker's block recomputed) writes the same file again.  The columns
    go to Parquet as they come from the kernel, as the local stream writes them
    (no DataFrame in between: building one and converting it back to Arrow
    cost as much as the kernel).
    """
    import warnings
    from pathlib import Path

    from ..files.tables import write_table

    first, count = plan.block_range(i)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", SuspoptWarning)
        cols = plan.block_columns(first, count, plan.block_values(i))
    said = []
    for w in caught:  # the package's own warnings go back to the client, the rest as before
        if issubclass(w.category, SuspoptWarning):
            said += [] if str(w.message) in said else [str(w.message)]
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    minimum = _block_minimum(plan, cols)
    if plan.road_names is not None:
        import pandas as pd

        cols["road"] = pd.Categorical.from_codes(cols["road"], categories=list(plan.road_names))
    write_table({name: cols[name] for name in plan.columns}, Path(folder) / block_file_name(i),
                units=plan.units,
                dictionary_columns=[c for c in plan.columns if c not in plan.metric_columns])
    return {"block": int(i), "rows": count * plan.rows_per_design, "minimum": minimum,
            "warnings": said}


def _warn_once(results) -> None:
    """Re-issue on the client each distinct SuspoptWarning the workers' blocks recorded
    (a worker's own warnings reach no one: the CLI shows these as one line each), at the
    caller's line (:func:`suspopt.errors.warn`)."""
    seen = []
    for r in results:
        for text in r.get("warnings", ()):
            if text not in seen:
                seen.append(text)
                warn(text)


def _block_minimum(plan, cols) -> dict:
    """Per metric, the block's smallest finite value and its row (first of equal ones)."""
    import numpy as np

    best = {}
    for m in plan.metric_columns:
        values = cols[m]
        finite = np.isfinite(values)
        if not finite.any():
            best[m] = None
            continue
        k = int(np.argmin(np.where(finite, values, np.inf)))
        where = {n: float(cols[n][k]) for n in plan.axis_names}
        if plan.road_names is not None:
            where["road"] = str(plan.road_names[int(cols["road"][k])])
        where["speed"] = float(cols["speed"][k])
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
    """Run a :class:`~suspopt.sweeps.blocks.SweepPlan` on a dask.distributed cluster.

    Parameters
    ----------
    plan : SweepPlan
        The validated sweep (:func:`suspopt.sweeps.blocks.sweep_plan`).
    scheduler : Client or str
        See the module docstring.
    out : str or Path, optional
        Folder of the partitioned Parquet dataset (one file per block).  Written
        under a temporary name beside it and renamed when every block is in
        place; an existing folder is replaced whole only when it is empty or the
        package wrote it (its ``.suspopt`` marker, :func:`suspopt.io.atomic.folder_refusal`),
        anything else is refused before the cluster is used; nothing is left on failure.
    progress : bool or "bar"
        A tqdm bar on stderr (True or ``"bar"``) or none.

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

    from ..files.atomic import atomic_directory, check_target
    from .summary import SweepSummary

    check_target(out, folder=True)
    with atomic_directory(Path(out), kind="sweep-dataset") as tmp, \
            connect(scheduler, announce=bool(progress)) as client:
        shared = client.submit(_identity, plan, pure=False)  # recomputed if its holder dies
        futures = client.map(write_block, range(plan.n_blocks), plan=shared, folder=str(tmp),
                             pure=False)
        _follow(distributed, futures, progress, "sweep", "block")
        results = client.gather(futures)
        _check_dataset(tmp, plan, results)
        _warn_once(results)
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
